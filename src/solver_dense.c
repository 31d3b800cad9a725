/* solver_dense.c - the dense work of the small fronts of kiri's multifrontal
 * factorization (solver_chol.c): the Cholesky factor of a front's columns
 * with the rows below them (LAPACK's dpotrf, then dtrsm), and the update
 * matrix its parent receives (dsyrk).
 *
 * Why not the BLAS for these: the N=100 sheet has 1200 fronts, 1000 of them
 * under 32 x 32, where OpenBLAS's fixed cost per call (packing into its
 * buffers, a lock around them) is as large as the arithmetic, and in a
 * fresh process its kernels and buffers are first touched there. Measured
 * against OpenBLAS 0.3.21 on this machine (scratch benchmark, a front's
 * potrf + trsm + syrk, columns x rows): 3x faster at 4 x 16, 1x at 16 x 46,
 * 2x at 32 x 96, 1.3x at 100 x 300, 0.9x at 200 x 500; the N=100 factorization in a fresh
 * process 3.5 -> 2.5 ms (warm, again in the same process, unchanged at
 * 2.0). Larger fronts, where the BLAS's packing pays, still go to it.
 *
 * Everything is one register-blocked product, C -= A B^T over k columns of
 * one column-major matrix (ld apart), in blocks of 8 rows by 4 columns whose
 * 32 sums stay in 8 vector registers: one load of A's 8 rows and 4 of B per
 * 32 FMAs. The Cholesky of the panel is the left-looking (gaxpy) form of
 * Golub & Van Loan, "Matrix Computations", ch. 4, by blocks of 4 columns:
 * a block is updated by all the columns left of it with that product, then
 * factored column by column. */
#include "solver_factor.h"

#include <math.h>

/* C (ldc) -= A B^T for a block of MR = 8 or 4 rows by 4 columns: A's rows
 * a[0..MR), B's rows b[0..4), each over the same k columns, ld apart. With
 * diag the block sits on C's diagonal and only its entries (i, j), i >= j,
 * are written. MR and diag are constants where it is inlined. */
__attribute__((always_inline)) static inline void upd_block(double *C, int ldc, const double *a,
                                                            const double *b, int ld, int k, int MR, int diag)
{
    v4d c00 = {0}, c01 = {0}, c10 = {0}, c11 = {0}, c20 = {0}, c21 = {0}, c30 = {0}, c31 = {0};
    for (int p = 0; p < k; p++) {
        const double *ap = a + (size_t)p * ld, *bp = b + (size_t)p * ld;
        v4d a0 = load4_d(ap);
        double b0 = bp[0], b1 = bp[1], b2 = bp[2], b3 = bp[3];
        c00 += a0 * b0, c10 += a0 * b1, c20 += a0 * b2, c30 += a0 * b3;
        if (MR == 8) {
            v4d a1 = load4_d(ap + 4);
            c01 += a1 * b0, c11 += a1 * b1, c21 += a1 * b2, c31 += a1 * b3;
        }
    }
    v4d acc[4][2] = {{c00, c01}, {c10, c11}, {c20, c21}, {c30, c31}};
    for (int j = 0; j < 4; j++) {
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

/* Any block of up to 8 x 4 (mr rows, nr columns), one entry at a time;
 * with diag only its entries i >= j. */
__attribute__((always_inline)) static inline void upd_edge(double *C, int ldc, const double *a, const double *b, int ld, int k, int mr, int nr,
                     int diag)
{
    double acc[4][8] = {{0}};
    for (int p = 0; p < k; p++) {
        const double *ap = a + (size_t)p * ld, *bp = b + (size_t)p * ld;
        for (int j = 0; j < nr; j++)
            for (int i = 0; i < mr; i++)
                acc[j][i] += ap[i] * bp[j];
    }
    for (int j = 0; j < nr; j++)
        for (int i = diag ? j : 0; i < mr; i++)
            C[(size_t)j * ldc + i] -= acc[j][i];
}

/* C (m x n, ldc) -= A B^T, A = X's rows ra.. and B = X's rows rb.., k
 * columns, X column-major with ld. With lower, C is square and on the
 * diagonal (ra = rb): only its lower triangle is written. */
__attribute__((always_inline)) static inline void upd(double *C, int ldc, const double *X, int ld, int ra, int rb, int m, int n, int k, int lower)
{
    for (int j = 0; j < n; j += 4) {
        int nr = n - j < 4 ? n - j : 4;
        double *Cj = C + (size_t)j * ldc;
        const double *b = X + rb + j;
        int i = lower ? j : 0;
        if (lower && i < m) { /* the block on the diagonal */
            if (nr == 4 && m - i >= 8) {
                upd_block(Cj + i, ldc, X + ra + i, b, ld, k, 8, 1);
                i += 8;
            } else if (nr == 4 && m - i >= 4) {
                upd_block(Cj + i, ldc, X + ra + i, b, ld, k, 4, 1);
                i += 4;
            } else {
                int mr = m - i < 8 ? m - i : 8;
                upd_edge(Cj + i, ldc, X + ra + i, b, ld, k, mr, nr, 1);
                i += mr;
            }
        }
        if (nr < 4) {
            for (; i < m; i += 8)
                upd_edge(Cj + i, ldc, X + ra + i, b, ld, k, m - i < 8 ? m - i : 8, nr, 0);
            continue;
        }
        for (; i + 8 <= m; i += 8)
            upd_block(Cj + i, ldc, X + ra + i, b, ld, k, 8, 0);
        if (i + 4 <= m)
            upd_block(Cj + i, ldc, X + ra + i, b, ld, k, 4, 0), i += 4;
        if (i < m)
            upd_edge(Cj + i, ldc, X + ra + i, b, ld, k, m - i, 4, 0);
    }
}

PD_CLONES int pd_dense_panel(double *X, int nr, int nc)
{
    for (int j = 0; j < nc; j += 4) {
        int w = nc - j < 4 ? nc - j : 4;
        double *Xj = X + (size_t)j * nr;
        /* columns j.. j+w-1, rows j.., less the columns left of them */
        if (j)
            upd(Xj + j, nr, X, nr, j, j, nr - j, w, j, 1);
        /* then factored one by one within the block */
        for (int c = 0; c < w; c++) {
            int col = j + c;
            double *xc = X + (size_t)col * nr;
            for (int c2 = 0; c2 < c; c2++) {
                const double *x2 = X + (size_t)(j + c2) * nr;
                double l = x2[col];
                for (int i = col; i < nr; i++)
                    xc[i] -= x2[i] * l;
            }
            double d = xc[col];
            if (!(d > 0))
                return col + 1;
            d = sqrt(d);
            xc[col] = d;
            double inv = 1 / d;
            for (int i = col + 1; i < nr; i++)
                xc[i] *= inv;
        }
    }
    return 0;
}

PD_CLONES void pd_dense_syrk(double *U, int m, const double *B, int ld, int k)
{
    upd(U, m, B, ld, 0, 0, m, m, k, 1);
}
