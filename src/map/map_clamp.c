/* map_clamp.c - clamp mode: a curve followed along the mesh's existing edges,
 * leg by leg, by the cheapest path (A*: Dijkstra with a straight-line potential). */
#include "map/map.h"
#include "map/map_int.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

void map_clamp_ws_free(map_clamp_ws *ws)
{
    if (!ws)
        return;
    kiri_free(ws->g);
    kiri_free(ws->pred);
    map_stamp_free(&ws->seen);
    map_stamp_free(&ws->done);
    map_stamp_free(&ws->fs);
    kiri_free(ws->heap);
    memset(ws, 0, sizeof *ws);
}

static int ws_reserve(map_clamp_ws *ws, const mesh *m)
{
    if (m->nv > ws->cap_v) {
        double *g = kiri_realloc_array(ws->g, m->nv, sizeof *g);
        if (!g)
            return -1;
        ws->g = g;
        uint32_t *p = kiri_realloc_array(ws->pred, m->nv, sizeof *p);
        if (!p)
            return -1;
        ws->pred = p;
        ws->cap_v = m->nv;
    }
    if (map_stamp_reserve(&ws->seen, m->nv) || map_stamp_reserve(&ws->done, m->nv) ||
        map_stamp_reserve(&ws->fs, m->nf))
        return -1;
    return 0;
}

/* Binary min-heap of (key, vertex) with lazy deletion. */
static int heap_push(map_clamp_ws *ws, double k, uint32_t v)
{
    if (kiri_grow((void **)&ws->heap, &ws->hcap, ws->hn + 1, sizeof *ws->heap))
        return -1;
    struct map_hent *hp = ws->heap;
    size_t i = ws->hn++;
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (hp[p].k <= k)
            break;
        hp[i] = hp[p];
        i = p;
    }
    hp[i].k = k;
    hp[i].v = v;
    return 0;
}

static uint32_t heap_pop(map_clamp_ws *ws)
{
    struct map_hent *hp = ws->heap;
    uint32_t top = hp[0].v;
    struct map_hent last = hp[--ws->hn];
    size_t i = 0, n = ws->hn;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= n)
            break;
        if (c + 1 < n && hp[c + 1].k < hp[c].k)
            c++;
        if (hp[c].k >= last.k)
            break;
        hp[i] = hp[c];
        i = c;
    }
    if (n)
        hp[i] = last;
    return top;
}

/* Mean distance of edge p-q from segment a-b (Simpson's rule along the edge:
 * exact for the distance where it is linear, close enough elsewhere). */
static double edge_curve_dist(const double *p, const double *q, const double a[2],
                              const double b[2])
{
    double mid[2] = {0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])};
    return (map_seg_dist(p, a, b, NULL) + 4 * map_seg_dist(mid, a, b, NULL) +
            map_seg_dist(q, a, b, NULL)) /
           6.0;
}

/* A* from s to t; the potential |x - x_t| never exceeds the remaining cost
 * (every edge costs at least its length), and is consistent, so each vertex
 * is settled at most once. Returns 1 when t was reached, 0 when not, -1 on
 * out of memory. Idea: Hart, Nilsson and Raphael 1968. */
static int astar(map_clamp_ws *ws, const mesh *m, uint32_t s, uint32_t t, const double a[2],
                 const double b[2], double weight)
{
    map_stamp_next(&ws->seen);
    map_stamp_next(&ws->done);
    ws->hn = 0;
    const double *xt = &m->rest[2 * t];
    map_stamp_seen(&ws->seen, s);
    ws->g[s] = 0;
    ws->pred[s] = MESH_NONE;
    if (heap_push(ws, 0, s))
        return -1;
    while (ws->hn) {
        uint32_t v = heap_pop(ws);
        if (map_stamp_seen(&ws->done, v))
            continue;
        if (v == t)
            return 1;
        const double *xv = &m->rest[2 * v];
        MESH_FOR_VERTEX_OUT(m, v, h)
        {
            uint32_t u = m->he_to[h];
            if (ws->done.s[u] == ws->done.cur)
                continue;
            const double *xu = &m->rest[2 * u];
            double len = hypot(xu[0] - xv[0], xu[1] - xv[1]);
            double c = ws->g[v] + len + weight * edge_curve_dist(xv, xu, a, b);
            int fresh = !map_stamp_seen(&ws->seen, u);
            if (fresh || c < ws->g[u]) {
                ws->g[u] = c;
                ws->pred[u] = h;
                if (heap_push(ws, c + hypot(xu[0] - xt[0], xu[1] - xt[1]), u))
                    return -1;
            }
        }
    }
    return 0;
}

int map_clamp_run(map_clamp_ws *ws, const mesh *m, const map_grid *g, const double *pts,
                  size_t n, int closed, double weight, map_vec *out, kiri_error *err)
{
    int rc = KIRI_OK;
    if (n < 2 || (closed && n < 3))
        return KIRI_OK;
    if (ws_reserve(ws, m))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory clamping a curve");
    uint32_t prev = map_grid_nearest_vertex(g, m, &pts[0], &ws->fs);
    if (prev == MESH_NONE)
        return kiri_fail(err, KIRI_ERR_INVALID, "the mesh has no faces to clamp to");
    size_t nlegs = closed ? n : n - 1;
    for (size_t i = 0; i < nlegs; i++) {
        const double *a = &pts[2 * i], *b = &pts[2 * ((i + 1) % n)];
        uint32_t t = map_grid_nearest_vertex(g, m, b, &ws->fs);
        if (t == prev)
            continue;
        int found = astar(ws, m, prev, t, a, b, weight);
        if (found < 0) {
            rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory clamping a curve");
            goto out;
        }
        if (!found) {
            const double *xs = &m->rest[2 * prev], *xt = &m->rest[2 * t];
            rc = kiri_fail(err, KIRI_ERR_TOPOLOGY, "leg %zu: no path along the mesh edges from vertex %u (%g, %g) "
                                "to vertex %u (%g, %g): the curve jumps across a hole or "
                                "between separate pieces",
                                i + 1, prev, xs[0], xs[1], t, xt[0], xt[1]);
            goto out;
        }
        size_t first = out->n;
        for (uint32_t v = t; v != prev;) {
            uint32_t h = ws->pred[v];
            if (map_vec_push(out, mesh_he_edge(h))) {
                rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory clamping a curve");
                goto out;
            }
            v = mesh_he_from(m, h);
        }
        for (size_t lo = first, hi = out->n; hi > lo + 1; lo++, hi--) { /* into curve order */
            uint32_t tmp = out->a[lo];
            out->a[lo] = out->a[hi - 1];
            out->a[hi - 1] = tmp;
        }
        prev = t;
    }
out:
    return rc;
}

int map_clamp_polyline(const mesh *m, const double *pts, size_t n, int closed, double weight,
                       uint32_t **edges, size_t *nedges, kiri_error *err)
{
    kiri_error_clear(err);
    int rc;
    map_grid g;
    map_clamp_ws ws;
    map_vec out = {0};
    memset(&ws, 0, sizeof ws);
    *edges = NULL;
    *nedges = 0;
    if (map_grid_build(&g, m))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory clamping a curve");
    rc = map_clamp_run(&ws, m, &g, pts, n, closed, weight, &out, err);
    if (rc == KIRI_OK) {
        *edges = out.a;
        *nedges = out.n;
        out.a = NULL;
    }
    map_vec_free(&out);
    map_clamp_ws_free(&ws);
    map_grid_free(&g);
    return rc;
}
