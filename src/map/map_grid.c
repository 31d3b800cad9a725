/* map_grid.c - the mapper's spatial index and small helpers: a uniform grid
 * of faces over the rest plane, visit stamps, vectors, point/segment geometry. */
#include "map/map_int.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

int map_vec_push(map_vec *v, uint32_t x)
{
    if (kiri_grow((void **)&v->a, &v->cap, v->n + 1, sizeof *v->a))
        return -1;
    v->a[v->n++] = x;
    return 0;
}

void map_vec_free(map_vec *v)
{
    if (!v)
        return;
    kiri_free(v->a);
    memset(v, 0, sizeof *v);
}

int map_stamp_reserve(map_stamp *st, size_t n)
{
    size_t old = st->cap;
    if (n <= old)
        return 0;
    if (kiri_grow((void **)&st->s, &st->cap, n, sizeof *st->s))
        return -1;
    /* cur starts at 1 after the first map_stamp_next, so 0 is never marked */
    memset(st->s + old, 0, (st->cap - old) * sizeof *st->s);
    return 0;
}

void map_stamp_next(map_stamp *st)
{
    if (++st->cur == 0) { /* wrapped: clear and start over */
        if (st->s)
            memset(st->s, 0, st->cap * sizeof *st->s);
        st->cur = 1;
    }
}

void map_stamp_free(map_stamp *st)
{
    if (!st)
        return;
    kiri_free(st->s);
    memset(st, 0, sizeof *st);
}

/* ---- geometry ------------------------------------------------------------ */

double map_seg_dist(const double p[2], const double a[2], const double b[2], double *u)
{
    double dx = b[0] - a[0], dy = b[1] - a[1];
    double l2 = dx * dx + dy * dy;
    double t = 0;
    if (l2 > 0) {
        t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
    }
    if (u)
        *u = t;
    return hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
}

int map_point_in_face(const mesh *m, uint32_t f, const double p[2])
{
    int in = 0;
    MESH_FOR_FACE_HE(m, f, h)
    {
        const double *a = &m->rest[2 * mesh_he_from(m, h)];
        const double *b = &m->rest[2 * m->he_to[h]];
        if ((a[1] > p[1]) != (b[1] > p[1])) {
            double x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if (p[0] < x)
                in = !in;
        }
    }
    return in;
}

double map_face_outline_dist(const mesh *m, uint32_t f, const double p[2])
{
    double best = INFINITY;
    MESH_FOR_FACE_HE(m, f, h)
    {
        double d = map_seg_dist(p, &m->rest[2 * mesh_he_from(m, h)], &m->rest[2 * m->he_to[h]],
                                NULL);
        if (d < best)
            best = d;
    }
    return best;
}

/* ---- grid ---------------------------------------------------------------- */

static long cell_of(double c, double c0, double cell)
{
    double k = floor((c - c0) / cell);
    if (k < -1e15)
        return -1000000000000000L;
    if (k > 1e15)
        return 1000000000000000L;
    return (long)k;
}

static void face_bbox(const mesh *m, uint32_t f, double lo[2], double hi[2])
{
    lo[0] = lo[1] = INFINITY;
    hi[0] = hi[1] = -INFINITY;
    MESH_FOR_FACE_HE(m, f, h)
    {
        const double *r = &m->rest[2 * m->he_to[h]];
        for (int k = 0; k < 2; k++) {
            if (r[k] < lo[k])
                lo[k] = r[k];
            if (r[k] > hi[k])
                hi[k] = r[k];
        }
    }
}

int map_grid_add_face(map_grid *g, const mesh *m, uint32_t f)
{
    double lo[2], hi[2];
    face_bbox(m, f, lo, hi);
    long ix0 = cell_of(lo[0], g->x0, g->cell), ix1 = cell_of(hi[0], g->x0, g->cell);
    long iy0 = cell_of(lo[1], g->y0, g->cell), iy1 = cell_of(hi[1], g->y0, g->cell);
    long nx = (long)g->nx, ny = (long)g->ny;
    ix0 = ix0 < 0 ? 0 : ix0;
    iy0 = iy0 < 0 ? 0 : iy0;
    ix1 = ix1 >= nx ? nx - 1 : ix1;
    iy1 = iy1 >= ny ? ny - 1 : iy1;
    for (long iy = iy0; iy <= iy1; iy++)
        for (long ix = ix0; ix <= ix1; ix++) {
            if (kiri_grow((void **)&g->ent, &g->cap, g->n + 1, sizeof *g->ent))
                return -1;
            size_t c = (size_t)iy * g->nx + (size_t)ix;
            g->ent[g->n].face = f;
            g->ent[g->n].next = g->head[c];
            g->head[c] = (uint32_t)g->n;
            g->n++;
        }
    return 0;
}

int map_grid_build(map_grid *g, const mesh *m)
{
    memset(g, 0, sizeof *g);
    double lo[2], hi[2];
    mesh_rest_bbox(m, lo, hi);
    double w = hi[0] - lo[0], h = hi[1] - lo[1];
    size_t nf = mesh_n_faces(m);
    double area = w * h;
    double cell = nf ? sqrt(area / (double)nf) : 1.0;
    double span = w > h ? w : h;
    if (!(cell > 0) || !isfinite(cell))
        cell = span > 0 ? span / (double)(nf ? nf : 1) : 1.0;
    if (!(cell > 0))
        cell = 1.0;
    /* at most about 4 nf + 64 cells, even for long thin sheets */
    for (;;) {
        double cx = floor(w / cell) + 1, cy = floor(h / cell) + 1;
        if (cx * cy <= 4.0 * (double)nf + 64.0)
            break;
        cell *= 1.5;
    }
    g->x0 = lo[0];
    g->y0 = lo[1];
    g->cell = cell;
    g->nx = (size_t)(floor(w / cell) + 1);
    g->ny = (size_t)(floor(h / cell) + 1);
    g->head = kiri_malloc(g->nx * g->ny * sizeof *g->head);
    if (!g->head)
        goto fail;
    memset(g->head, 0xff, g->nx * g->ny * sizeof *g->head);
    for (uint32_t f = 0; f < m->nf; f++)
        if (!mesh_face_deleted(m, f) && map_grid_add_face(g, m, f))
            goto fail;
    return 0;
fail:
    map_grid_free(g);
    return -1;
}

void map_grid_free(map_grid *g)
{
    if (!g)
        return;
    kiri_free(g->head);
    kiri_free(g->ent);
    memset(g, 0, sizeof *g);
}

static int collect_cell(const map_grid *g, size_t ix, size_t iy, map_stamp *fs, map_vec *out)
{
    for (uint32_t k = g->head[iy * g->nx + ix]; k != MESH_NONE; k = g->ent[k].next) {
        uint32_t f = g->ent[k].face;
        if (!map_stamp_seen(fs, f) && map_vec_push(out, f))
            return -1;
    }
    return 0;
}

int map_grid_segment_faces(const map_grid *g, const double p[2], const double q[2], double r,
                           map_stamp *fs, map_vec *out)
{
    map_stamp_next(fs);
    double xlo = fmin(p[0], q[0]) - r, xhi = fmax(p[0], q[0]) + r;
    long ix0 = cell_of(xlo, g->x0, g->cell), ix1 = cell_of(xhi, g->x0, g->cell);
    long nx = (long)g->nx, ny = (long)g->ny;
    if (ix1 < 0 || ix0 >= nx)
        return 0;
    ix0 = ix0 < 0 ? 0 : ix0;
    ix1 = ix1 >= nx ? nx - 1 : ix1;
    double dx = q[0] - p[0];
    for (long ix = ix0; ix <= ix1; ix++) {
        /* the part of the thickened segment over this column */
        double cx0 = g->x0 + (double)ix * g->cell, cx1 = cx0 + g->cell;
        double a = fmax(cx0, xlo), b = fmin(cx1, xhi);
        double ylo, yhi;
        if (fabs(dx) <= r || dx == 0) {
            ylo = fmin(p[1], q[1]);
            yhi = fmax(p[1], q[1]);
        } else {
            /* y along the segment at x = a - r .. b + r, clipped to the segment */
            double ta = (a - r - p[0]) / dx, tb = (b + r - p[0]) / dx;
            ta = ta < 0 ? 0 : ta > 1 ? 1 : ta;
            tb = tb < 0 ? 0 : tb > 1 ? 1 : tb;
            double ya = p[1] + ta * (q[1] - p[1]), yb = p[1] + tb * (q[1] - p[1]);
            ylo = fmin(ya, yb);
            yhi = fmax(ya, yb);
        }
        ylo -= r;
        yhi += r;
        long iy0 = cell_of(ylo, g->y0, g->cell), iy1 = cell_of(yhi, g->y0, g->cell);
        if (iy1 < 0 || iy0 >= ny)
            continue;
        iy0 = iy0 < 0 ? 0 : iy0;
        iy1 = iy1 >= ny ? ny - 1 : iy1;
        for (long iy = iy0; iy <= iy1; iy++)
            if (collect_cell(g, (size_t)ix, (size_t)iy, fs, out))
                return -1;
    }
    return 0;
}

/* Ring search outwards from p's cell (clamped to the grid): a cell at
 * Chebyshev ring k + 1 or beyond lies at least k cells away from p. */
uint32_t map_grid_nearest_vertex(const map_grid *g, const mesh *m, const double p[2],
                                 map_stamp *fs)
{
    map_stamp_next(fs);
    long nx = (long)g->nx, ny = (long)g->ny;
    long cx = cell_of(p[0], g->x0, g->cell), cy = cell_of(p[1], g->y0, g->cell);
    cx = cx < 0 ? 0 : cx >= nx ? nx - 1 : cx;
    cy = cy < 0 ? 0 : cy >= ny ? ny - 1 : cy;
    uint32_t best = MESH_NONE;
    double bd = INFINITY;
    long maxr = nx > ny ? nx : ny;
    for (long k = 0; k <= maxr; k++) {
        for (long iy = cy - k; iy <= cy + k; iy++) {
            if (iy < 0 || iy >= ny)
                continue;
            int edge_row = (iy == cy - k || iy == cy + k);
            for (long ix = cx - k; ix <= cx + k; ix += (edge_row || k == 0) ? 1 : 2 * k) {
                if (ix < 0 || ix >= nx)
                    continue;
                for (uint32_t e = g->head[iy * nx + ix]; e != MESH_NONE; e = g->ent[e].next) {
                    uint32_t f = g->ent[e].face;
                    if (map_stamp_seen(fs, f) || mesh_face_deleted(m, f))
                        continue;
                    MESH_FOR_FACE_HE(m, f, h)
                    {
                        uint32_t v = m->he_to[h];
                        const double *r = &m->rest[2 * v];
                        double d = hypot(r[0] - p[0], r[1] - p[1]);
                        if (d < bd || (d == bd && v < best)) {
                            bd = d;
                            best = v;
                        }
                    }
                }
            }
        }
        if (best != MESH_NONE && bd <= (double)k * g->cell)
            break;
    }
    return best;
}

uint32_t map_grid_face_at(const map_grid *g, const mesh *m, const double p[2])
{
    long ix = cell_of(p[0], g->x0, g->cell), iy = cell_of(p[1], g->y0, g->cell);
    if (ix < 0 || iy < 0 || ix >= (long)g->nx || iy >= (long)g->ny)
        return MESH_NONE;
    for (uint32_t e = g->head[(size_t)iy * g->nx + (size_t)ix]; e != MESH_NONE; e = g->ent[e].next) {
        uint32_t f = g->ent[e].face;
        if (!mesh_face_deleted(m, f) && map_point_in_face(m, f, p))
            return f;
    }
    return MESH_NONE;
}
