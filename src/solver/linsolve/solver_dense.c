/* solver_dense.c - the dense work of the small fronts of kiri's multifrontal
 * factorization (solver_chol.c): the Cholesky factor of a front's columns
 * with the rows below them (LAPACK's dpotrf, then dtrsm), and the update
 * matrix its parent receives (dsyrk).
 *
 * Why not the BLAS for these: most fronts of a sheet are under 32 x 32,
 * where OpenBLAS's fixed cost per call (packing into its buffers, a lock
 * around them) is as large as the arithmetic, and in a fresh process its
 * kernels and buffers are first touched there. Larger fronts, where the
 * BLAS's packing pays, still go to it (pd_dense_max_rows).
 *
 * Everything is one register-blocked product, C -= A B^T over k columns of
 * one column-major matrix (ld apart), in blocks of 8 rows by 4 columns whose
 * 32 sums stay in 8 vector registers: one load of A's 8 rows and 4 of B per
 * 32 FMAs. The Cholesky of the panel is the left-looking (gaxpy) form of
 * Golub & Van Loan, "Matrix Computations", ch. 4, by blocks of 4 columns:
 * a block is updated by all the columns left of it with that product, then
 * factored column by column. */
#include "solver/linsolve/linsolve_int.h"

#include <math.h>

/* C (ldc) -= A B^T for a block of MR = 8 or 4 rows by NR = 1..4 columns:
 * A's rows a[0..MR), B's rows b[0..NR), each over the same k columns, ld
 * apart. With diag the block sits on C's diagonal and only its entries
 * (i, j), i >= j, are written. MR, NR and diag are constants where it is
 * inlined. */
__attribute__((always_inline)) static inline void upd_block(double *C, int ldc, const double *a,
                                                            const double *b, int ld, int k, int MR, int NR,
                                                            int diag)
{
    v4d c00 = {0}, c01 = {0}, c10 = {0}, c11 = {0}, c20 = {0}, c21 = {0}, c30 = {0}, c31 = {0};
    for (int p = 0; p < k; p++) {
        const double *ap = a + (size_t)p * ld, *bp = b + (size_t)p * ld;
        v4d a0 = load4_d(ap), a1 = {0};
        if (MR == 8)
            a1 = load4_d(ap + 4);
        double b0 = bp[0];
        c00 += a0 * b0, c01 += a1 * b0;
        if (NR > 1) {
            double b1 = bp[1];
            c10 += a0 * b1, c11 += a1 * b1;
        }
        if (NR > 2) {
            double b2 = bp[2];
            c20 += a0 * b2, c21 += a1 * b2;
        }
        if (NR > 3) {
            double b3 = bp[3];
            c30 += a0 * b3, c31 += a1 * b3;
        }
    }
    v4d acc[4][2] = {{c00, c01}, {c10, c11}, {c20, c21}, {c30, c31}};
    for (int j = 0; j < NR; j++) {
        double *Cj = C + (size_t)j * ldc;
        if (!diag) {
            store4(Cj, load4_d(Cj) - acc[j][0]);
            if (MR == 8)
                store4(Cj + 4, load4_d(Cj + 4) - acc[j][1]);
        } else {
            for (int i = j; i < MR; i++)
                Cj[i] -= acc[j][i / 4][i % 4];
        }
    }
}

/* The same for a block of 8 or 4 rows and nr = 1..4 columns, nr at run
 * time. */
__attribute__((always_inline)) static inline void upd_cols(double *C, int ldc, const double *a,
                                                           const double *b, int ld, int k, int MR, int nr,
                                                           int diag)
{
    switch (nr) {
    case 4:
        upd_block(C, ldc, a, b, ld, k, MR, 4, diag);
        break;
    case 3:
        upd_block(C, ldc, a, b, ld, k, MR, 3, diag);
        break;
    case 2:
        upd_block(C, ldc, a, b, ld, k, MR, 2, diag);
        break;
    default:
        upd_block(C, ldc, a, b, ld, k, MR, 1, diag);
        break;
    }
}

/* The last mr = 1..3 rows below the blocks, against 4 columns: each row's
 * four sums as one vector (B's 4 rows are adjacent in each column). */
__attribute__((always_inline)) static inline void upd_tail(double *C, int ldc, const double *a, const double *b,
                                                           int ld, int k, int mr)
{
    v4d r0 = {0}, r1 = {0}, r2 = {0};
    for (int p = 0; p < k; p++) {
        const double *ap = a + (size_t)p * ld;
        v4d bv = load4_d(b + (size_t)p * ld);
        r0 += ap[0] * bv;
        if (mr > 1)
            r1 += ap[1] * bv;
        if (mr > 2)
            r2 += ap[2] * bv;
    }
    v4d r[3] = {r0, r1, r2};
    for (int i = 0; i < mr; i++)
        for (int j = 0; j < 4; j++)
            C[(size_t)j * ldc + i] -= r[i][j];
}

/* Any block of up to 3 x 3 on the diagonal, one entry at a time. */
static void upd_corner(double *C, int ldc, const double *a, const double *b, int ld, int k, int nr)
{
    double acc[3][3] = {{0}};
    for (int p = 0; p < k; p++) {
        const double *ap = a + (size_t)p * ld, *bp = b + (size_t)p * ld;
        for (int j = 0; j < nr; j++)
            for (int i = j; i < nr; i++)
                acc[j][i] += ap[i] * bp[j];
    }
    for (int j = 0; j < nr; j++)
        for (int i = j; i < nr; i++)
            C[(size_t)j * ldc + i] -= acc[j][i];
}

/* C (m x n, ldc) -= A B^T, A = X's rows ra.. and B = X's rows rb.., k
 * columns, X column-major with ld. With lower, C's top n x n block is on
 * the diagonal (ra = rb, m >= n): only its lower triangle is written. */
__attribute__((always_inline)) static inline void upd(double *C, int ldc, const double *X, int ld, int ra,
                                                      int rb, int m, int n, int k, int lower)
{
    for (int j = 0; j < n; j += 4) {
        int nr = n - j < 4 ? n - j : 4;
        double *Cj = C + (size_t)j * ldc;
        const double *b = X + rb + j;
        int i = lower ? j : 0;
        if (lower) { /* the block on the diagonal */
            if (m - i >= 8)
                upd_cols(Cj + i, ldc, X + ra + i, b, ld, k, 8, nr, 1), i += 8;
            else if (m - i >= 4)
                upd_cols(Cj + i, ldc, X + ra + i, b, ld, k, 4, nr, 1), i += 4;
            else /* (then nr <= m - i < 4) */
                upd_corner(Cj + i, ldc, X + ra + i, b, ld, k, nr), i += nr;
        }
        for (; i + 8 <= m; i += 8)
            upd_cols(Cj + i, ldc, X + ra + i, b, ld, k, 8, nr, 0);
        if (i + 4 <= m)
            upd_cols(Cj + i, ldc, X + ra + i, b, ld, k, 4, nr, 0), i += 4;
        if (i < m) {
            if (nr == 4)
                upd_tail(Cj + i, ldc, X + ra + i, b, ld, k, m - i);
            else /* the corner block's rows below it */
                for (; i < m; i++)
                    for (int jj = 0; jj < nr; jj++) {
                        double v = 0;
                        for (int p = 0; p < k; p++)
                            v += X[ra + i + (size_t)p * ld] * b[jj + (size_t)p * ld];
                        Cj[(size_t)jj * ldc + i] -= v;
                    }
        }
    }
}

KIRI_CLONES int pd_dense_panel(double *X, int nr, int nc)
{
    for (int j = 0; j < nc; j += 4) {
        int w = nc - j < 4 ? nc - j : 4;
        double *Xj = X + (size_t)j * nr;
        /* columns j.. j+w-1, rows j.., less the columns left of them */
        if (j)
            upd(Xj + j, nr, X, nr, j, j, nr - j, w, j, 1);
        /* then factored one by one within the block, right-looking: each
         * column, once final, is scaled and taken from the block's later
         * columns in one pass over the rows below the block */
        for (int c = 0; c < w; c++) {
            int col = j + c, end = j + w, later = w - 1 - c;
            double *xc = X + (size_t)col * nr;
            double d = xc[col];
            if (!(d > 0))
                return col + 1;
            d = sqrt(d);
            xc[col] = d;
            double inv = 1 / d;
            for (int i = col + 1; i < end; i++) /* within the block */
                xc[i] *= inv;
            for (int c2 = c + 1; c2 < w; c2++) {
                double *x2 = X + (size_t)(j + c2) * nr, l = xc[j + c2];
                for (int i = j + c2; i < end; i++)
                    x2[i] -= xc[i] * l;
            }
            double *xa = xc + nr, *xb = xc + 2 * (size_t)nr, *xd = xc + 3 * (size_t)nr;
            double la = later > 0 ? xc[col + 1] : 0, lb = later > 1 ? xc[col + 2] : 0;
            double ld = later > 2 ? xc[col + 3] : 0;
            switch (later) { /* below the block */
            case 3:
                for (int i = end; i < nr; i++) {
                    double v = xc[i] * inv;
                    xc[i] = v, xa[i] -= v * la, xb[i] -= v * lb, xd[i] -= v * ld;
                }
                break;
            case 2:
                for (int i = end; i < nr; i++) {
                    double v = xc[i] * inv;
                    xc[i] = v, xa[i] -= v * la, xb[i] -= v * lb;
                }
                break;
            case 1:
                for (int i = end; i < nr; i++) {
                    double v = xc[i] * inv;
                    xc[i] = v, xa[i] -= v * la;
                }
                break;
            default:
                for (int i = end; i < nr; i++)
                    xc[i] *= inv;
            }
        }
    }
    return 0;
}

KIRI_CLONES void pd_dense_syrk(double *U, int m, const double *B, int ld, int k)
{
    upd(U, m, B, ld, 0, 0, m, m, k, 1);
}

/* The inverse of a lower triangle in place, row by row: row i of L^-1 is
 * (e_i - sum_k<i l_ik row_k) / l_ii, each row held as 4W values in W
 * vectors that stay in registers (W a constant where it is inlined: 4 up
 * to 16 columns, 8 up to 32). (Column by column over X, as LAPACK's dtrti2
 * goes, the loops are too short for a sheet's small blocks: rows are
 * faster.) */
__attribute__((always_inline)) static inline void trinv_rows(v4d (*R)[PD_INV_MAX_COLS / 4], const double *X,
                                                             int nr, int nc, int W)
{
    for (int i = 0; i < nc; i++) {
        /* two chains over k, so that the FMAs' latency overlaps */
        v4d a[PD_INV_MAX_COLS / 4] = {{0}}, b[PD_INV_MAX_COLS / 4] = {{0}};
        int k = 0;
        for (; k + 2 <= i; k += 2) {
            double l = X[(size_t)k * nr + i], m = X[(size_t)(k + 1) * nr + i];
#pragma GCC unroll 8
            for (int v = 0; v < W; v++)
                a[v] -= l * R[k][v], b[v] -= m * R[k + 1][v];
        }
        if (k < i) {
            double l = X[(size_t)k * nr + i];
#pragma GCC unroll 8
            for (int v = 0; v < W; v++)
                a[v] -= l * R[k][v];
        }
        double d = 1 / X[(size_t)i * nr + i];
#pragma GCC unroll 8
        for (int v = 0; v < W; v++) {
            v4d e = {4 * v == i, 4 * v + 1 == i, 4 * v + 2 == i, 4 * v + 3 == i}; /* e_i */
            R[i][v] = (e + (a[v] + b[v])) * d;
        }
    }
}

KIRI_CLONES void pd_dense_trinv(double *X, int nr, int nc)
{
    v4d R[PD_INV_MAX_COLS][PD_INV_MAX_COLS / 4];
    if (nc <= 16)
        trinv_rows(R, X, nr, nc, 4);
    else
        trinv_rows(R, X, nr, nc, PD_INV_MAX_COLS / 4);
    for (int j = 0; j < nc; j++) { /* column j: zeros above the diagonal, read by the solves */
        double *c = X + (size_t)j * nr;
        for (int i = 0; i < j; i++)
            c[i] = 0;
        for (int i = j; i < nc; i++)
            c[i] = R[i][j / 4][j % 4];
    }
}
