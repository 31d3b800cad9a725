/* solver_kernel.h - the triangular solve kernels of solver_ksolve.c, for
 * one type of factor value: included there once for double, once for float,
 * with KT (the value type), KNAME(x) (x_d or x_f), KLOAD4 (four values as a
 * v4d) and KINV (1: the diagonal blocks of up to PD_INV_MAX_COLS columns
 * hold their inverses, as the float factor's do) defined. Not a header of
 * its own: no include guard. */

/* t (m x 3, by coordinate) = off-diagonal rows (m x nc) times z (nc x 3,
 * interleaved). With tri (a constant where inlined) off is instead the
 * diagonal block's inverse, lower triangular with zeros above (KINV; m =
 * nc): each block of rows stops at the column of its last row. */
__attribute__((always_inline)) static inline void KNAME(offmul)(const KT *off, int nr, int nc, int m, const double *z,
                                double *t0, double *t1, double *t2, int tri)
{
    int r = 0;
    for (; r + 8 <= m; r += 8) {
        v4d a0 = {0}, a1 = {0}, b0 = {0}, b1 = {0}, c0 = {0}, c1 = {0};
        for (int jj = 0; jj < (tri ? r + 8 : nc); jj++) {
            const KT *col = off + (size_t)jj * nr + r;
            v4d l0 = KLOAD4(col), l1 = KLOAD4(col + 4);
            double za = z[3 * jj], zb = z[3 * jj + 1], zc = z[3 * jj + 2];
            a0 += l0 * za, a1 += l1 * za, b0 += l0 * zb, b1 += l1 * zb;
            c0 += l0 * zc, c1 += l1 * zc;
        }
        store4(t0 + r, a0), store4(t0 + r + 4, a1), store4(t1 + r, b0);
        store4(t1 + r + 4, b1), store4(t2 + r, c0), store4(t2 + r + 4, c1);
    }
    for (; r + 4 <= m; r += 4) {
        v4d a0 = {0}, b0 = {0}, c0 = {0};
        for (int jj = 0; jj < (tri ? r + 4 : nc); jj++) {
            v4d l0 = KLOAD4(off + (size_t)jj * nr + r);
            a0 += l0 * z[3 * jj], b0 += l0 * z[3 * jj + 1], c0 += l0 * z[3 * jj + 2];
        }
        store4(t0 + r, a0), store4(t1 + r, b0), store4(t2 + r, c0);
    }
    for (; r < m; r++) {
        double a = 0, b = 0, c = 0;
        for (int jj = 0; jj < (tri ? r + 1 : nc); jj++) {
            double l = off[(size_t)jj * nr + r];
            a += l * z[3 * jj], b += l * z[3 * jj + 1], c += l * z[3 * jj + 2];
        }
        t0[r] = a, t1[r] = b, t2[r] = c;
    }
}
/* u (nc x 3, interleaved) = off-diagonal rows transposed times g (m x 3, by
 * coordinate). With tri, off is the diagonal block's inverse, as offmul's:
 * each pair of columns starts at the block of 4 rows its diagonal is in. */
__attribute__((always_inline)) static inline void KNAME(offtmul)(const KT *off, int nr, int nc, int m, const double *g0,
                                 const double *g1, const double *g2, double *u, int tri)
{
    int jj = 0, m4 = m & ~3;
    for (; jj + 2 <= nc; jj += 2) {
        const KT *p = off + (size_t)jj * nr, *q = p + nr;
        v4d a0 = {0}, b0 = {0}, c0 = {0}, a1 = {0}, b1 = {0}, c1 = {0};
        int r = tri ? jj & ~3 : 0;
        for (; r < m4; r += 4) {
            v4d x0 = load4_d(g0 + r), x1 = load4_d(g1 + r), x2 = load4_d(g2 + r);
            v4d l0 = KLOAD4(p + r), l1 = KLOAD4(q + r);
            a0 += l0 * x0, b0 += l0 * x1, c0 += l0 * x2;
            a1 += l1 * x0, b1 += l1 * x1, c1 += l1 * x2;
        }
        double sa0 = hsum4(a0), sb0 = hsum4(b0), sc0 = hsum4(c0);
        double sa1 = hsum4(a1), sb1 = hsum4(b1), sc1 = hsum4(c1);
        for (; r < m; r++) {
            double lp = p[r], lq = q[r];
            sa0 += lp * g0[r], sb0 += lp * g1[r], sc0 += lp * g2[r];
            sa1 += lq * g0[r], sb1 += lq * g1[r], sc1 += lq * g2[r];
        }
        u[3 * jj] = sa0, u[3 * jj + 1] = sb0, u[3 * jj + 2] = sc0;
        u[3 * jj + 3] = sa1, u[3 * jj + 4] = sb1, u[3 * jj + 5] = sc1;
    }
    for (; jj < nc; jj++) {
        const KT *p = off + (size_t)jj * nr;
        double sa = 0, sb = 0, sc = 0;
        for (int r = tri ? jj : 0; r < m; r++)
            sa += p[r] * g0[r], sb += p[r] * g1[r], sc += p[r] * g2[r];
        u[3 * jj] = sa, u[3 * jj + 1] = sb, u[3 * jj + 2] = sc;
    }
}
KIRI_CLONES static void KNAME(fwd)(const cholmod_factor *L, const KT *Lx, const double *dinv, int s,
                                double *y, int lim, const int *topmap, double *acc, double *ws)
{
    const int *super = L->super, *pi = L->pi, *px = L->px, *Ls = L->s;
    int k1 = super[s], nc = super[s + 1] - k1, psi = pi[s], nr = pi[s + 1] - psi, m = nr - nc;
    const KT *X = Lx + px[s];
    double *z = y + 3 * (size_t)k1;
    if (KINV && nc <= PD_INV_MAX_COLS) {
        double *t0 = ws, *t1 = ws + nc, *t2 = ws + 2 * nc;
        KNAME(offmul)(X, nr, nc, nc, z, t0, t1, t2, 1);
        for (int jj = 0; jj < nc; jj++)
            z[3 * jj] = t0[jj], z[3 * jj + 1] = t1[jj], z[3 * jj + 2] = t2[jj];
    } else {
        /* the diagonal block, a row's three coordinates in one vector */
        v4du *zv = (v4du *)(ws + 3 * (size_t)m);
        for (int jj = 0; jj < nc; jj++)
            zv[jj] = (v4d){z[3 * jj], z[3 * jj + 1], z[3 * jj + 2], 0};
        /* by rows (a row of L at stride nr), four chains: each row's sum is
         * held in registers, where by columns every entry was a load and a
         * store of the row it updates (slow on the top separator's wide
         * blocks) */
        for (int ii = 0; ii < nc; ii++) {
            const KT *row = X + ii;
            v4d a0 = zv[ii], a1 = {0, 0, 0, 0}, a2 = a1, a3 = a1;
            int jj = 0;
            for (; jj + 4 <= ii; jj += 4) {
                a0 -= (double)row[(size_t)jj * nr] * zv[jj];
                a1 -= (double)row[(size_t)(jj + 1) * nr] * zv[jj + 1];
                a2 -= (double)row[(size_t)(jj + 2) * nr] * zv[jj + 2];
                a3 -= (double)row[(size_t)(jj + 3) * nr] * zv[jj + 3];
            }
            for (; jj < ii; jj++)
                a0 -= (double)row[(size_t)jj * nr] * zv[jj];
            zv[ii] = (a0 + ((a1 + a2) + a3)) * dinv[k1 + ii];
        }
        for (int jj = 0; jj < nc; jj++)
            z[3 * jj] = zv[jj][0], z[3 * jj + 1] = zv[jj][1], z[3 * jj + 2] = zv[jj][2];
    }
    if (m == 0)
        return;
    double *t0 = ws, *t1 = ws + m, *t2 = ws + 2 * m;
    KNAME(offmul)(X + nc, nr, nc, m, z, t0, t1, t2, 0);
    const int *rows = Ls + psi + nc;
    int r = 0;
    for (; r < m && rows[r] <= lim; r++) {
        double *q = y + 3 * (size_t)rows[r];
        q[0] -= t0[r], q[1] -= t1[r], q[2] -= t2[r];
    }
    for (; r < m; r++) {
        double *q = acc + 3 * (size_t)topmap[rows[r]];
        q[0] += t0[r], q[1] += t1[r], q[2] += t2[r];
    }
}
KIRI_CLONES static void KNAME(bwd)(const cholmod_factor *L, const KT *Lx, const double *dinv, int s,
                                double *y, double *ws)
{
    const int *super = L->super, *pi = L->pi, *px = L->px, *Ls = L->s;
    int k1 = super[s], nc = super[s + 1] - k1, psi = pi[s], nr = pi[s + 1] - psi, m = nr - nc;
    const KT *X = Lx + px[s];
    double *g0 = ws, *g1 = ws + m, *g2 = ws + 2 * m, *u = ws + 3 * m;
    const int *rows = Ls + psi + nc;
    for (int r = 0; r < m; r++) {
        const double *q = y + 3 * (size_t)rows[r];
        g0[r] = q[0], g1[r] = q[1], g2[r] = q[2];
    }
    double *z = y + 3 * (size_t)k1;
    if (m)
        KNAME(offtmul)(X + nc, nr, nc, m, g0, g1, g2, u, 0);
    if (KINV && nc <= PD_INV_MAX_COLS) {
        double *h0 = u + 3 * (size_t)nc, *h1 = h0 + nc, *h2 = h1 + nc;
        for (int jj = 0; jj < nc; jj++) {
            double ua = m ? u[3 * jj] : 0, ub = m ? u[3 * jj + 1] : 0, uc = m ? u[3 * jj + 2] : 0;
            h0[jj] = z[3 * jj] - ua, h1[jj] = z[3 * jj + 1] - ub, h2[jj] = z[3 * jj + 2] - uc;
        }
        KNAME(offtmul)(X, nr, nc, nc, h0, h1, h2, z, 1);
        return;
    }
    v4du *zv = (v4du *)(ws + 3 * (size_t)m + 3 * (size_t)nc);
    for (int jj = nc - 1; jj >= 0; jj--) { /* the diagonal block, as forward */
        const KT *col = X + (size_t)jj * nr;
        v4d acc = m ? (v4d){u[3 * jj], u[3 * jj + 1], u[3 * jj + 2], 0} : (v4d){0, 0, 0, 0};
        v4d acc1 = {0, 0, 0, 0}, acc2 = acc1, acc3 = acc1; /* four chains, not one */
        int ii = jj + 1;
        for (; ii + 4 <= nc; ii += 4) {
            acc += (double)col[ii] * zv[ii], acc1 += (double)col[ii + 1] * zv[ii + 1];
            acc2 += (double)col[ii + 2] * zv[ii + 2], acc3 += (double)col[ii + 3] * zv[ii + 3];
        }
        for (; ii < nc; ii++)
            acc += (double)col[ii] * zv[ii];
        acc += (acc1 + acc2) + acc3;
        v4d zj = ((v4d){z[3 * jj], z[3 * jj + 1], z[3 * jj + 2], 0} - acc) * dinv[k1 + jj];
        zv[jj] = zj;
        z[3 * jj] = zj[0], z[3 * jj + 1] = zj[1], z[3 * jj + 2] = zj[2];
    }
}
