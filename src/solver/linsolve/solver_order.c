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
 * instead of a multilevel partition: a small fraction of METIS's analysis
 * time (the medians by radix selection, the halves on the threads). */
#include "solver/linsolve/solver_order.h"

#include "base/alloc.h"

#include <math.h>
#include <stdatomic.h>
#include <stdint.h>
#include <string.h>

/* Subsets this small are ordered as they come: their fill is bounded by
 * their size squared, and a supernode wants them together anyway. */
#define ORDER_LEAF 8

/* Subsets from this size split their halves between OpenMP tasks (a task
 * costs microseconds, a subset this size some hundred), and from this many
 * points the threads are woken at all. */
#define ORDER_TASK_MIN 4096
#define ORDER_PAR_MIN 20000

/* A point of the subset being split: its coordinates travel with it, so
 * the scans over a subset read memory in order (float is plenty to choose
 * a cut; grid coordinates stay exact). */
typedef struct opt {
    float c[3];
    int v;
} opt;

typedef struct obox {
    float lo[3], hi[3];
} obox;

/* The halves of a split work on disjoint ranges of the buffers below, at
 * the same offsets, so they can run at once; labels are the one thing a
 * split reads outside its range (its points' neighbours), hence atomic, and
 * a label from another split never equals one of this split's, so what a
 * split decides does not depend on the others' timing. */
typedef struct order_ctx {
    const int *adjp, *adj; /* full adjacency (both triangles), CSR */
    atomic_uint *label;    /* per point: 4 stamp + its class (below), for the split of that stamp */
    atomic_uint stamp;     /* one per split, so labels never need clearing */
    unsigned char *slot;   /* per subset slot: its class, bit 2 touches the other half */
    opt *buf[2];           /* a subset in one, the scratch for its split in the other */
    int *perm;
    float reach[3];        /* the longest edge's extent along each axis */
} order_ctx;

/* A point's class against the cut value: bit 0 at or above it, bit 1
 * above it (a NaN coordinate: neither). Which half a class is in depends
 * on where the ties go: bit 0 when they go up, bit 1 when down. */
#define CLS_GE 1u
#define CLS_GT 2u
#define CLS_TOUCH 4u

/* A float's bits as an unsigned that orders like the float (negative
 * ones reversed below the positive ones), and back. */
static uint32_t okey(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u ^ (u >> 31 ? 0xffffffffu : 0x80000000u);
}

static float okey_value(uint32_t u)
{
    u ^= u >> 31 ? 0x80000000u : 0xffffffffu;
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* The k-th smallest of a[0..m), reordering them (Hoare's selection). */
static uint32_t select_key(uint32_t *a, int m, int k)
{
    int lo = 0, hi = m - 1;
    while (hi > lo) {
        uint32_t x = a[lo], y = a[lo + (hi - lo) / 2], z = a[hi];
        uint32_t p = x < y ? (y < z ? y : (x < z ? z : x)) : (x < z ? x : (y < z ? z : y));
        int i = lo, j = hi;
        while (i <= j) {
            while (a[i] < p)
                i++;
            while (a[j] > p)
                j--;
            if (i <= j) {
                uint32_t t = a[i];
                a[i] = a[j];
                a[j] = t;
                i++;
                j--;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            break;
    }
    return a[k];
}

/* Radix selection from this many points (the split's scratch, 4 words a
 * point, then holds the histogram too); fewer go to select_key. */
#define ORDER_RADIX_MIN 1024
#define ORDER_DIGIT 2048 /* histogram of 11 bits */

/* The value of the k-th smallest coordinate `axis` of s[0..m), s left as
 * it is (the halves keep its order). From ORDER_RADIX_MIN points by radix
 * selection on the keys above: a histogram of the top 11 bits, the keys of
 * the k-th's bucket kept, then the next 11 bits and the last 10 among
 * those, every pass free of the branches that Hoare's selection
 * mispredicts about every other comparison; fewer keys by select_key on
 * a copy. w holds 4m words. */
static float select_value(const opt *s, int m, int k, int axis, uint32_t *w)
{
    uint32_t *cand = w + ORDER_DIGIT, *hist = w;
    int nc = 0;
    if (m < ORDER_RADIX_MIN) {
        for (int i = 0; i < m; i++)
            w[i] = okey(s[i].c[axis]);
        return okey_value(select_key(w, m, k));
    }
    memset(hist, 0, ORDER_DIGIT * sizeof *hist);
    for (int i = 0; i < m; i++)
        hist[okey(s[i].c[axis]) >> 21]++;
    uint32_t b = 0;
    while ((int)hist[b] <= k)
        k -= (int)hist[b++];
    for (int i = 0; i < m; i++) {
        uint32_t u = okey(s[i].c[axis]);
        cand[nc] = u;
        nc += u >> 21 == b;
    }
    for (int shift = 10;; shift -= 10) {
        if (nc < ORDER_RADIX_MIN)
            return okey_value(select_key(cand, nc, k));
        uint32_t mask = shift ? ORDER_DIGIT - 1 : 1023;
        memset(hist, 0, ORDER_DIGIT * sizeof *hist);
        for (int i = 0; i < nc; i++)
            hist[(cand[i] >> shift) & mask]++;
        for (b = 0; (int)hist[b] <= k; b++)
            k -= (int)hist[b];
        if (!shift) /* the keys left share all the bits above */
            return okey_value((cand[0] & ~mask) | b);
        int n2 = 0;
        for (int i = 0; i < nc; i++) {
            uint32_t u = cand[i];
            cand[n2] = u;
            n2 += ((u >> shift) & mask) == b;
        }
        nc = n2;
    }
}

static void box_add(obox *b, const float *p)
{
    for (int a = 0; a < 3; a++) {
        b->lo[a] = p[a] < b->lo[a] ? p[a] : b->lo[a];
        b->hi[a] = p[a] > b->hi[a] ? p[a] : b->hi[a];
    }
}

static const obox box_empty = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};

/* How a subset is cut: along axis at the value med; a point's half is
 * (class >> shift) & 1. mode 1: ties go up, 2: down, 0: the points
 * coincide and the halves are by index. */
typedef struct ocut {
    float med;
    int axis, shift, mode;
    int size1; /* points in half 1 */
} ocut;

/* Choose the cut of s[0..m) (box bx) and give each point its class, in
 * slot and in its label (stamp base). Split at the median's value, not its
 * index: points on a grid line share a coordinate, and splitting a line
 * between the halves would make the separator zigzag along it. One pass
 * classifies, labels and counts. */
static ocut cut_classify(order_ctx *c, const opt *s, unsigned char *slot, int m, obox bx, unsigned base,
                         uint32_t *scratch)
{
    ocut k = {0};
    for (int a = 1; a < 3; a++)
        if (bx.hi[a] - bx.lo[a] > bx.hi[k.axis] - bx.lo[k.axis])
            k.axis = a;
    int h = m / 2, n_lo = 0, n_le = 0, n_ge = 0, n_gt = 0;
    if (bx.hi[k.axis] > bx.lo[k.axis]) {
        k.med = select_value(s, m, h, k.axis, scratch);
        for (int i = 0; i < m; i++) {
            float v = s[i].c[k.axis];
            unsigned cl = (v >= k.med ? CLS_GE : 0) | (v > k.med ? CLS_GT : 0);
            n_lo += v < k.med;
            n_le += v <= k.med;
            n_ge += (int)(cl & CLS_GE);
            n_gt += (int)(cl >> 1);
            slot[i] = (unsigned char)cl;
            atomic_store_explicit(&c->label[s[i].v], base + cl, memory_order_relaxed);
        }
        /* ties go to the side that keeps both halves non-empty and nearer
         * equal */
        k.mode = n_lo > 0 && (n_le == m || h - n_lo <= n_le - h) ? 1 : n_le < m && n_le > 0 ? 2 : 0;
        k.shift = k.mode == 2;
    }
    k.size1 = k.mode == 1 ? n_ge : n_gt;
    if (k.mode == 0) {
        /* coincident points have no widest coordinate: any halves will do,
         * the separator still comes from the edges */
        for (int i = 0; i < m; i++) {
            unsigned cl = i >= h ? CLS_GE | CLS_GT : 0;
            slot[i] = (unsigned char)cl;
            atomic_store_explicit(&c->label[s[i].v], base + cl, memory_order_relaxed);
        }
        k.size1 = m - h;
    }
    return k;
}

/* Mark CLS_TOUCH on the points of s[0..m) with a neighbour in the other
 * half, counting them per half in nb. Only a point within the longest
 * edge's reach of the cut can have a neighbour across it; the others are
 * passed without reading their edges (index halves have no such bound). */
static void cut_touching(const order_ctx *c, const opt *s, unsigned char *slot, int m, const ocut *k,
                         unsigned base, int nb[2])
{
    float reach = k->mode ? c->reach[k->axis] : INFINITY;
    for (int i = 0; i < m; i++) {
        if (!(fabsf(s[i].c[k->axis] - k->med) <= reach))
            continue;
        int v = s[i].v;
        unsigned sv = ((unsigned)slot[i] >> k->shift) & 1;
        for (int q = c->adjp[v]; q < c->adjp[v + 1]; q++) {
            unsigned l = atomic_load_explicit(&c->label[c->adj[q]], memory_order_relaxed);
            if ((l & ~3u) == base && ((l >> k->shift) & 1) != sv) {
                slot[i] |= CLS_TOUCH;
                nb[sv]++;
                break;
            }
        }
    }
}

/* Write s[0..m) to t as [half 0 without separator (n0)][half 1 without
 * separator (n1)], the separator (half sh's touching points) to perm after
 * them, and take the halves' boxes on the way. */
static void cut_scatter(const opt *s, const unsigned char *slot, int m, int shift, unsigned sh, int n0, int n1,
                        opt *t, int *perm, obox *b0, obox *b1)
{
    /* (the boxes in scalars: kept in registers) */
    float lx0 = INFINITY, ly0 = INFINITY, lz0 = INFINITY, hx0 = -INFINITY, hy0 = -INFINITY, hz0 = -INFINITY;
    float lx1 = INFINITY, ly1 = INFINITY, lz1 = INFINITY, hx1 = -INFINITY, hy1 = -INFINITY, hz1 = -INFINITY;
    int p0 = 0, p1 = n0, ps = n0 + n1;
    for (int i = 0; i < m; i++) {
        unsigned k = slot[i], hf = (k >> shift) & 1;
        const float *p = s[i].c;
        if ((k & CLS_TOUCH) && hf == sh) {
            perm[ps++] = s[i].v;
        } else if (hf) {
            lx1 = p[0] < lx1 ? p[0] : lx1, hx1 = p[0] > hx1 ? p[0] : hx1;
            ly1 = p[1] < ly1 ? p[1] : ly1, hy1 = p[1] > hy1 ? p[1] : hy1;
            lz1 = p[2] < lz1 ? p[2] : lz1, hz1 = p[2] > hz1 ? p[2] : hz1;
            t[p1++] = s[i];
        } else {
            lx0 = p[0] < lx0 ? p[0] : lx0, hx0 = p[0] > hx0 ? p[0] : hx0;
            ly0 = p[1] < ly0 ? p[1] : ly0, hy0 = p[1] > hy0 ? p[1] : hy0;
            lz0 = p[2] < lz0 ? p[2] : lz0, hz0 = p[2] > hz0 ? p[2] : hz0;
            t[p0++] = s[i];
        }
    }
    *b0 = (obox){{lx0, ly0, lz0}, {hx0, hy0, hz0}};
    *b1 = (obox){{lx1, ly1, lz1}, {hx1, hy1, hz1}};
}

/* Orders the subset buf[side][off..off+m) with bounding box bx: writes its
 * elimination order to perm[off..off+m). Recursion depth is about log2(m):
 * the halves are near equal. */
static void dissect(order_ctx *c, int side, int off, int m, obox bx)
{
    opt *s = c->buf[side] + off;
    int *perm = c->perm + off;
    if (m <= ORDER_LEAF) {
        for (int i = 0; i < m; i++)
            perm[i] = s[i].v;
        return;
    }
    unsigned char *slot = c->slot + off;
    unsigned base = 4 * (atomic_fetch_add_explicit(&c->stamp, 1, memory_order_relaxed) + 1);
    ocut k = cut_classify(c, s, slot, m, bx, base, (uint32_t *)(c->buf[!side] + off));
    /* The separator: the points of one half with a neighbour in the other;
     * of the two halves' boundaries the smaller. */
    int nb[2] = {0, 0};
    cut_touching(c, s, slot, m, &k, base, nb);
    /* the other buffer becomes [half 0 without separator][half 1 without
     * separator][separator], the separator's order written out */
    unsigned sh = nb[0] <= nb[1] ? 0 : 1; /* the separator's half */
    int n1 = k.size1 - (sh ? nb[1] : 0), n0 = m - k.size1 - (sh ? 0 : nb[0]);
    obox b0, b1;
    cut_scatter(s, slot, m, k.shift, sh, n0, n1, c->buf[!side] + off, perm, &b0, &b1);
    if (n0 >= ORDER_TASK_MIN && n1 >= ORDER_TASK_MIN) {
#pragma omp task default(none) firstprivate(c, side, off, n0, b0)
        dissect(c, !side, off, n0, b0);
    } else {
        dissect(c, !side, off, n0, b0);
    }
    dissect(c, !side, off + n0, n1, b1);
}

/* Where a part of count elements of elem bytes starts in a block of *size
 * bytes so far (aligned to 64), *size grown past it (SIZE_MAX on overflow). */
static size_t block_part(size_t *size, size_t count, size_t elem)
{
    size_t at = (*size + 63) & ~(size_t)63;
    if (at < *size || (elem && count > (SIZE_MAX - at) / elem)) {
        *size = SIZE_MAX;
        return 0;
    }
    *size = at + count * elem;
    return at;
}

int pd_graph_build(int n, const int *Ap, const int *Ai, pd_graph *g, kiri_error *err)
{
    *g = (pd_graph){n, kiri_calloc((size_t)n + 1, sizeof(int)), NULL};
    int *fill = kiri_malloc(((size_t)n + 1) * sizeof *fill);
    if (!g->p || !fill)
        goto nomem;
    int *adjp = g->p;
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++)
            if (Ai[q] != j)
                adjp[Ai[q] + 1]++, adjp[j + 1]++;
    for (int j = 0; j < n; j++)
        adjp[j + 1] += adjp[j];
    int *adj = g->i = kiri_malloc(((size_t)adjp[n] + 1) * sizeof *adj);
    if (!adj)
        goto nomem;
    memcpy(fill, adjp, (size_t)n * sizeof *fill);
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++) {
            int i = Ai[q];
            if (i != j) {
                adj[fill[i]++] = j;
                adj[fill[j]++] = i;
            }
        }
    kiri_free(fill);
    return KIRI_OK;
nomem:
    kiri_free(fill);
    pd_graph_free(g);
    return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (constraint graph)");
}

void pd_graph_free(pd_graph *g)
{
    kiri_free(g->p);
    kiri_free(g->i);
    g->p = g->i = NULL;
}

int pd_order_geometric(const pd_graph *g, const double *x, int threads, int *perm, kiri_error *err)
{
    int n = g->n;
#ifndef _OPENMP
    (void)threads; /* (read only by the pragmas) */
#endif
    if (n < 1)
        return KIRI_OK;
    /* one zeroed block, not three: each block's fresh pages are faulted in
     * (alloc.c) */
    size_t size = 0;
    size_t o_label = block_part(&size, (size_t)n, sizeof(atomic_uint));
    size_t o_pts = block_part(&size, 2 * (size_t)n, sizeof(opt));
    size_t o_slot = block_part(&size, (size_t)n, 1);
    char *blk = size == SIZE_MAX ? NULL : kiri_calloc(1, size);
    if (!blk)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (ordering)");
    opt *pts = (opt *)(blk + o_pts);
    order_ctx c = {g->p, g->i, (atomic_uint *)(blk + o_label), 0, (unsigned char *)(blk + o_slot),
                   {pts, pts + n}, perm, {0, 0, 0}};
    obox bx = box_empty;
    for (int i = 0; i < n; i++) {
        const double *p = x + 3 * (size_t)i;
        pts[i] = (opt){{(float)p[0], (float)p[1], (float)p[2]}, i};
        box_add(&bx, pts[i].c);
    }
    /* the longest edge's extent along each axis (an edge is in both of its
     * points' lists: the extent is the same either way) */
    float rx = 0, ry = 0, rz = 0;
    for (int j = 0; j < n; j++) {
        const float *pj = pts[j].c;
        for (int q = g->p[j]; q < g->p[j + 1]; q++) {
            const float *pi = pts[g->i[q]].c;
            float dx = fabsf(pj[0] - pi[0]), dy = fabsf(pj[1] - pi[1]), dz = fabsf(pj[2] - pi[2]);
            rx = dx > rx ? dx : rx, ry = dy > ry ? dy : ry, rz = dz > rz ? dz : rz;
        }
    }
    c.reach[0] = rx, c.reach[1] = ry, c.reach[2] = rz;
#pragma omp parallel num_threads(threads > 0 ? threads : 1) if (n >= ORDER_PAR_MIN && threads > 1) \
    default(none) shared(c, bx, n)
#pragma omp single
    dissect(&c, 0, 0, n, bx);
    kiri_free(blk);
    return KIRI_OK;
}
