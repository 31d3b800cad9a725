/* solver_order.c - a fill-reducing ordering from geometry: nested dissection
 * by coordinate bisection of the points' rest positions.
 *
 * The idea is George's nested dissection (George 1973, "Nested dissection of
 * a regular finite element mesh"; the coordinate form as in Heath & Raghavan
 * 1995, "A Cartesian parallel nested dissection algorithm"): split the points
 * at the median of their widest coordinate, take the points of one side that
 * touch the other as the separator, order both halves first (recursively) and
 * the separator last. A sheet's constraint graph is its mesh, so a straight
 * cut across it is a separator of about sqrt(n) points, as good as a graph
 * partitioner finds, and the split costs a median and a scan of the edges
 * instead of a multilevel partition: METIS's analysis of a 316 x 316 sheet
 * takes about half a second, this a few hundredths. */
#include "solver_order.h"

#include "alloc.h"

#include <math.h>
#include <string.h>

/* Subsets this small are ordered as they come: their fill is bounded by
 * their size squared, and a supernode wants them together anyway. */
#define ORDER_LEAF 8

/* A point of the subset being split: its coordinates travel with it, so
 * the scans over a subset read memory in order (float is plenty to choose
 * a cut; grid coordinates stay exact). */
typedef struct opt {
    float c[3];
    int v;
} opt;

typedef struct order_ctx {
    const int *adjp, *adj; /* full adjacency (both triangles), CSR */
    int *label;            /* per point: 2 stamp + half, for the subset of that stamp */
    int stamp;             /* one per split, so labels never need clearing */
    unsigned char *slot;   /* per subset slot: bit 0 its half, bit 1 touches the other */
    opt *tmp;              /* n scratch */
    float reach[3];        /* the longest edge's extent along each axis */
} order_ctx;

/* Reorders s[0..m) so that the k-th smallest coordinate sits at s[k], those
 * below it before and those above after (Hoare's selection). */
static void select_kth(opt *s, int m, int k, int axis)
{
    int lo = 0, hi = m - 1;
    while (hi > lo) {
        int mid = lo + (hi - lo) / 2;
        float a = s[lo].c[axis], b = s[mid].c[axis], d = s[hi].c[axis];
        float p = a < b ? (b < d ? b : (a < d ? d : a)) : (a < d ? a : (b < d ? d : b));
        int i = lo, j = hi;
        while (i <= j) {
            while (s[i].c[axis] < p)
                i++;
            while (s[j].c[axis] > p)
                j--;
            if (i <= j) {
                opt t = s[i];
                s[i] = s[j];
                s[j] = t;
                i++;
                j--;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            return;
    }
}

/* Orders s[0..m) in place: afterwards s lists the subset in elimination
 * order. Recursion depth is about log2(m): the halves are near equal. */
static void dissect(order_ctx *c, opt *s, int m)
{
    if (m <= ORDER_LEAF)
        return;
    float lx = INFINITY, ly = INFINITY, lz = INFINITY, hx = -INFINITY, hy = -INFINITY, hz = -INFINITY;
    for (int i = 0; i < m; i++) {
        const float *p = s[i].c;
        lx = p[0] < lx ? p[0] : lx, hx = p[0] > hx ? p[0] : hx;
        ly = p[1] < ly ? p[1] : ly, hy = p[1] > hy ? p[1] : hy;
        lz = p[2] < lz ? p[2] : lz, hz = p[2] > hz ? p[2] : hz;
    }
    float lo[3] = {lx, ly, lz}, hi[3] = {hx, hy, hz};
    int axis = 0;
    for (int a = 1; a < 3; a++)
        if (hi[a] - lo[a] > hi[axis] - lo[axis])
            axis = a;
    /* Split at the median's value, not its index: points on a grid line
     * share a coordinate, and splitting a line between the halves would make
     * the separator zigzag along it. */
    int h = m / 2, n_lo = 0, n_le = 0;
    float med = 0;
    if (hi[axis] > lo[axis]) {
        select_kth(s, m, h, axis);
        med = s[h].c[axis];
        for (int i = 0; i < m; i++) {
            n_lo += s[i].c[axis] < med;
            n_le += s[i].c[axis] <= med;
        }
    }
    /* ties go to the side that keeps both halves non-empty and nearer equal;
     * coincident points have no widest coordinate: any halves will do, the
     * separator still comes from the edges */
    int mode = n_lo > 0 && (n_le == m || h - n_lo <= n_le - h) ? 1 : n_le < m && n_le > 0 ? 2 : 0;
    int base = 2 * ++c->stamp;
    for (int i = 0; i < m; i++) {
        float v = s[i].c[axis];
        int sv = mode == 1 ? v >= med : mode == 2 ? v > med : i >= h;
        c->slot[i] = (unsigned char)sv;
        c->label[s[i].v] = base + sv;
    }
    /* The separator: the points of one half with a neighbour in the other;
     * of the two halves' boundaries the smaller. Only a point within the
     * longest edge's reach of the cut can have a neighbour across it; the
     * others are passed without reading their edges (index halves have no
     * such bound). */
    int nb[2] = {0, 0};
    float reach = mode ? c->reach[axis] : INFINITY;
    for (int i = 0; i < m; i++) {
        if (!(fabsf(s[i].c[axis] - med) <= reach))
            continue;
        int v = s[i].v, sv = c->slot[i], other = base + !sv;
        for (int q = c->adjp[v]; q < c->adjp[v + 1]; q++)
            if (c->label[c->adj[q]] == other) {
                c->slot[i] |= 2;
                nb[sv]++;
                break;
            }
    }
    /* s becomes [half 0 without separator][half 1 without separator][separator] */
    unsigned char sep = (unsigned char)(2 | (nb[0] <= nb[1] ? 0 : 1));
    opt *t = c->tmp;
    int n0 = 0, n1 = 0;
    for (int i = 0; i < m; i++) {
        unsigned char f = c->slot[i];
        n0 += f != sep && !(f & 1);
        n1 += f != sep && (f & 1);
    }
    int p0 = 0, p1 = n0, ps = n0 + n1;
    for (int i = 0; i < m; i++) {
        unsigned char f = c->slot[i];
        if (f == sep)
            t[ps++] = s[i];
        else if (f & 1)
            t[p1++] = s[i];
        else
            t[p0++] = s[i];
    }
    memcpy(s, t, (size_t)m * sizeof *s);
    dissect(c, s, n0);
    dissect(c, s + n0, n1);
}

int pd_order_geometric(int n, const int *Ap, const int *Ai, const double *x, int *perm, kiri_error *err)
{
    int rc = KIRI_OK;
    if (n < 1)
        return KIRI_OK;
    int *adjp = kiri_calloc((size_t)n + 1, sizeof *adjp);
    int *adj = NULL;
    opt *pts = kiri_malloc(2 * (size_t)n * sizeof *pts);
    int *label = kiri_calloc((size_t)n, sizeof *label);
    unsigned char *slot = kiri_malloc((size_t)n);
    size_t nz = (size_t)Ap[n];
    if (!adjp || !pts || !label || !slot || !(adj = kiri_malloc((2 * nz + 1) * sizeof *adj))) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (ordering)");
        goto out;
    }
    /* the upper triangle's pattern, both ways, without the diagonal */
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++)
            if (Ai[q] != j)
                adjp[Ai[q] + 1]++, adjp[j + 1]++;
    for (int j = 0; j < n; j++)
        adjp[j + 1] += adjp[j];
    int *fill = perm; /* as scratch until the end */
    memcpy(fill, adjp, (size_t)n * sizeof *fill);
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++)
            if (Ai[q] != j) {
                adj[fill[Ai[q]]++] = j;
                adj[fill[j]++] = Ai[q];
            }
    for (int i = 0; i < n; i++) {
        const double *p = x + 3 * (size_t)i;
        pts[i] = (opt){{(float)p[0], (float)p[1], (float)p[2]}, i};
    }
    order_ctx c = {adjp, adj, label, 0, slot, pts + n, {0, 0, 0}};
    for (int j = 0; j < n; j++)
        for (int q = adjp[j]; q < adjp[j + 1]; q++)
            for (int a = 0; a < 3; a++) {
                float d = fabsf(pts[j].c[a] - pts[adj[q]].c[a]);
                c.reach[a] = d > c.reach[a] ? d : c.reach[a];
            }
    dissect(&c, pts, n);
    for (int i = 0; i < n; i++)
        perm[i] = pts[i].v;
out:
    kiri_free(adjp);
    kiri_free(adj);
    kiri_free(pts);
    kiri_free(label);
    kiri_free(slot);
    return rc;
}
