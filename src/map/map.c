/* map.c - placing patterns: the fit of a viewBox to the sheet, fix/handle
 * selections, and map_apply, which runs walk, clamp, fold and one cut on a copy. */
#include "map/map.h"
#include "map/map_int.h"

#include "base/alloc.h"
#include "mesh/mesh_edit.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

map_options map_options_default(void)
{
    map_options o;
    memset(&o, 0, sizeof o);
    o.snap = 0.05;
    o.clamp_weight = 1.0;
    o.tolerance = 0.05;
    o.keep = 1;
    o.has_transform = 0;
    o.transform[0] = o.transform[3] = 1.0;
    return o;
}

void map_result_init(map_result *r) { memset(r, 0, sizeof *r); }

void map_result_free(map_result *r)
{
    if (!r)
        return;
    kiri_free(r->fixed);
    kiri_free(r->handles);
    memset(r, 0, sizeof *r);
}

int map_fit(const mesh *m, const svg_doc *doc, const map_options *opt, double t[6],
            kiri_error *err)
{
    kiri_error_clear(err);
    map_options o = opt ? *opt : map_options_default();
    if (o.has_transform) {
        const double *a = o.transform;
        double det = a[0] * a[3] - a[1] * a[2];
        for (int k = 0; k < 6; k++)
            if (!isfinite(a[k]))
                return kiri_fail(err, KIRI_ERR_INVALID, "the pattern transform is not finite");
        if (!(fabs(det) > 0))
            return kiri_fail(err, KIRI_ERR_INVALID, "the pattern transform is singular (determinant 0)");
        memcpy(t, a, 6 * sizeof *t);
        return KIRI_OK;
    }
    double lo[2], hi[2];
    if (o.has_fit_rect) {
        lo[0] = o.fit_rect[0], lo[1] = o.fit_rect[1], hi[0] = o.fit_rect[2], hi[1] = o.fit_rect[3];
        for (int k = 0; k < 4; k++)
            if (!isfinite(o.fit_rect[k]))
                return kiri_fail(err, KIRI_ERR_INVALID, "the pattern's fit rectangle is not finite");
    } else {
        if (mesh_n_vertices(m) == 0)
            return kiri_fail(err, KIRI_ERR_INVALID, "the mesh is empty");
        mesh_rest_bbox(m, lo, hi);
    }
    double W = hi[0] - lo[0], H = hi[1] - lo[1];
    if (!(doc->vb_w > 0) && !(doc->vb_h > 0))
        return kiri_fail(err, KIRI_ERR_INVALID, "the pattern's viewBox is empty: nothing to fit to the sheet");
    double sx = doc->vb_w > 0 ? W / doc->vb_w : INFINITY;
    double sy = doc->vb_h > 0 ? H / doc->vb_h : INFINITY;
    double s = sx < sy ? sx : sy;
    if (!(s > 0) || !isfinite(s))
        return kiri_fail(err, KIRI_ERR_INVALID, "the mesh's rest plane has no extent to fit the pattern to");
    double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
    double vx = doc->vb_x + 0.5 * doc->vb_w, vy = doc->vb_y + 0.5 * doc->vb_h;
    /* x' = s (x - vx) + cx, y' = -s (y - vy) + cy: SVG's y points down */
    t[0] = s;
    t[1] = 0;
    t[2] = 0;
    t[3] = -s;
    t[4] = cx - s * vx;
    t[5] = cy + s * vy;
    return KIRI_OK;
}

/* ---- shapes on the rest plane -------------------------------------------- */

typedef struct shape_ref {
    const svg_shape *sh;
    size_t doc;
    double *pts; /* rest plane */
    size_t n;
    int closed;
    size_t touched; /* edges tagged or vertices selected */
} shape_ref;

static const char *doc_name(const char *const *names, size_t i)
{
    return names && names[i] ? names[i] : NULL;
}

/* "path 'slit'" or "path" (static buffer use is avoided: writes into buf). */
static const char *shape_label(const svg_shape *sh, char *buf, size_t size)
{
    const char *tag = sh->tag ? sh->tag : "shape";
    if (sh->id)
        snprintf(buf, size, "%s '%s'", tag, sh->id);
    else
        snprintf(buf, size, "%s", tag);
    return buf;
}

/* Put a shape-level error in context: file, the shape's line, the message
 * prefixed with what the shape was doing. */
static int shape_error(kiri_error *err, int rc, const char *const *names, const shape_ref *r,
                       const char *what)
{
    if (!err)
        return rc;
    char label[256], msg[sizeof err->message];
    snprintf(msg, sizeof msg, "%s", err->message);
    return kiri_error_set(err, rc, doc_name(names, r->doc), r->sh->line, 0, "%s %s: %s", what,
                          shape_label(r->sh, label, sizeof label), msg);
}

static void free_refs(shape_ref *refs, size_t n)
{
    if (!refs)
        return;
    for (size_t i = 0; i < n; i++)
        kiri_free(refs[i].pts);
    kiri_free(refs);
}

static int make_refs(const mesh *m, const svg_doc *const *docs, const char *const *names,
                     size_t ndocs, const map_options *o, shape_ref **out, size_t *nout,
                     kiri_error *err)
{
    int rc = KIRI_OK;
    size_t total = 0, k = 0;
    for (size_t d = 0; d < ndocs; d++)
        total += docs[d] ? docs[d]->nshapes : 0;
    shape_ref *refs = kiri_calloc(total ? total : 1, sizeof *refs);
    if (!refs)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
    for (size_t d = 0; d < ndocs; d++) {
        const svg_doc *doc = docs[d];
        if (!doc || !doc->nshapes)
            continue;
        double t[6];
        if ((rc = map_fit(m, doc, o, t, err))) {
            if (err)
                snprintf(err->file, sizeof err->file, "%s", doc_name(names, d) ? names[d] : "");
            goto out;
        }
        for (size_t s = 0; s < doc->nshapes; s++, k++) {
            const svg_shape *sh = &doc->shapes[s];
            shape_ref *r = &refs[k];
            r->sh = sh;
            r->doc = d;
            r->n = sh->npts;
            r->closed = sh->closed;
            r->pts = kiri_malloc((sh->npts ? sh->npts : 1) * 2 * sizeof *r->pts);
            if (!r->pts) {
                rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
                goto out;
            }
            for (size_t i = 0; i < sh->npts; i++) {
                double x = sh->pts[2 * i], y = sh->pts[2 * i + 1];
                r->pts[2 * i] = t[0] * x + t[2] * y + t[4];
                r->pts[2 * i + 1] = t[1] * x + t[3] * y + t[5];
                if (!isfinite(r->pts[2 * i]) || !isfinite(r->pts[2 * i + 1])) {
                    rc = kiri_error_set(err, KIRI_ERR_NUMERIC, doc_name(names, d), sh->line, 0,
                                        "a point of the pattern is not finite on the sheet");
                    goto out;
                }
            }
            /* an open outline that returns to its start is closed */
            if (!r->closed && r->n >= 4 && r->pts[0] == r->pts[2 * r->n - 2] &&
                r->pts[1] == r->pts[2 * r->n - 1]) {
                r->closed = 1;
                r->n--;
            }
        }
    }
out:
    if (rc) {
        free_refs(refs, total);
        refs = NULL;
        total = 0;
    }
    *out = refs;
    *nout = total;
    return rc;
}

/* The vertices of m inside the closed shapes refs[a .. b-1] (one SVG
 * element), even-odd over all their outlines, or within snap of one. */
static int select_inside(const mesh *m, const shape_ref *refs, size_t a, size_t b, double snap,
                         uint8_t *mark, size_t *count)
{
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t r = a; r < b; r++)
        for (size_t i = 0; i < refs[r].n; i++)
            for (int k = 0; k < 2; k++) {
                double c = refs[r].pts[2 * i + k];
                lo[k] = c < lo[k] ? c : lo[k];
                hi[k] = c > hi[k] ? c : hi[k];
            }
    *count = 0;
    for (uint32_t v = 0; v < m->nv; v++) {
        if (mesh_vertex_deleted(m, v))
            continue;
        const double *p = &m->rest[2 * v];
        if (p[0] < lo[0] - snap || p[0] > hi[0] + snap || p[1] < lo[1] - snap ||
            p[1] > hi[1] + snap)
            continue;
        int in = 0, near = 0;
        for (size_t r = a; r < b && !near; r++) {
            const double *q = refs[r].pts;
            size_t n = refs[r].n;
            for (size_t i = 0, j = n - 1; i < n; j = i++) {
                const double *s0 = &q[2 * j], *s1 = &q[2 * i];
                if (map_seg_dist(p, s0, s1, NULL) <= snap) {
                    near = 1;
                    break;
                }
                if ((s0[1] > p[1]) != (s1[1] > p[1])) {
                    double x = s0[0] + (p[1] - s0[1]) * (s1[0] - s0[0]) / (s1[1] - s0[1]);
                    if (p[0] < x)
                        in = !in;
                }
            }
        }
        if (in || near) {
            if (!mark[v])
                (*count)++;
            mark[v] |= 1;
        }
    }
    return 0;
}

/* Run the selections of one mode; mark[v] set for the selected vertices of
 * the (pre-cut) mesh. */
static int run_selections(const mesh *m, shape_ref *refs, size_t nrefs, svg_mode mode,
                          double snap, uint8_t *mark, const char *const *names, kiri_error *err)
{
    size_t a = 0;
    while (a < nrefs) {
        if (refs[a].sh->mode != mode) {
            a++;
            continue;
        }
        size_t b = a + 1;
        while (b < nrefs && refs[b].doc == refs[a].doc && refs[b].sh->elem == refs[a].sh->elem &&
               refs[b].sh->mode == mode)
            b++;
        for (size_t r = a; r < b; r++)
            if (!refs[r].closed || refs[r].n < 3) {
                char label[256];
                return kiri_error_set(err, KIRI_ERR_INVALID, doc_name(names, refs[r].doc),
                                      refs[r].sh->line, 0,
                                      "%s shape %s is not closed: a %s shape selects the "
                                      "vertices inside it",
                                      mode == SVG_MODE_FIX ? "fix" : "handle",
                                      shape_label(refs[r].sh, label, sizeof label),
                                      mode == SVG_MODE_FIX ? "fix" : "handle");
            }
        size_t count = 0;
        select_inside(m, refs, a, b, snap, mark, &count);
        for (size_t r = a; r < b; r++)
            refs[r].touched = count;
        a = b;
    }
    return KIRI_OK;
}

/* The vertices of the cut mesh whose origin is marked, ascending. */
static int expand_selection(mesh *m, const mesh_cut_result *cr, const uint8_t *mark,
                            uint32_t flag, uint32_t **list, size_t *n)
{
    size_t cnt = 0;
    for (uint32_t v = 0; v < m->nv; v++) {
        uint32_t o = cr->origin && v < cr->n_origin ? cr->origin[v] : v;
        if (!mesh_vertex_deleted(m, v) && o != MESH_NONE && mark[o])
            cnt++;
    }
    *list = NULL;
    *n = 0;
    if (!cnt)
        return 0;
    uint32_t *l = kiri_malloc(cnt * sizeof *l);
    if (!l)
        return -1;
    size_t k = 0;
    for (uint32_t v = 0; v < m->nv; v++) {
        uint32_t o = cr->origin && v < cr->n_origin ? cr->origin[v] : v;
        if (!mesh_vertex_deleted(m, v) && o != MESH_NONE && mark[o]) {
            l[k++] = v;
            m->vflags[v] |= flag;
        }
    }
    *list = l;
    *n = cnt;
    return 0;
}

/* What the stages of map_apply share: the copy being worked on, the walk
 * over it, the clamp's workspace, the shapes on the rest plane, the cut
 * set, the selections, and the result being filled. */
typedef struct apply_ctx {
    mesh work;
    map_walk w;
    int walk_ready; /* w was initialised (map_walk_free it) */
    map_clamp_ws ws;
    map_vec cv, cut; /* one clamp's edges; every edge to cut */
    mesh_cut_result cr;
    shape_ref *refs;
    size_t nrefs;
    uint8_t *fixmark, *handlemark; /* per vertex of the walked mesh */
    map_result r;
    double snap; /* absolute */
    double unresolved_min; /* the shortest unresolved piece seen by map.c */
} apply_ctx;

static int apply_nomem(kiri_error *err)
{
    return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
}

/* The options are in range and the mesh has faces to place shapes on. */
static int apply_check(const mesh *m, const map_options *o, kiri_error *err)
{
    if (!(o->snap >= 0) || !isfinite(o->snap) || !(o->clamp_weight >= 0) ||
        !isfinite(o->clamp_weight) || !(o->tolerance > 0) || !isfinite(o->tolerance))
        return kiri_fail(err, KIRI_ERR_RANGE, "map options out of range: snap and clamp weight must be >= 0, "
                         "tolerance > 0, all finite");
    if (mesh_n_faces(m) == 0)
        return kiri_fail(err, KIRI_ERR_INVALID, "the mesh has no faces");
    return KIRI_OK;
}

/* 1. Walk every cut and fold shape in order, inserting its edges into the
 * copy and tagging them; each shape's touched count is its tagged edges. */
static int apply_walk(apply_ctx *c, const char *const *names, kiri_error *err)
{
    for (size_t i = 0; i < c->nrefs; i++) {
        shape_ref *ref = &c->refs[i];
        svg_mode md = ref->sh->mode;
        if (md != SVG_MODE_CUT && md != SVG_MODE_FOLD && md != SVG_MODE_OUTLINE)
            continue;
        uint8_t tag = md == SVG_MODE_FOLD ? MAP_TAG_FOLD : MAP_TAG_CUT;
        int rc = map_walk_polyline(&c->w, ref->pts, ref->n, ref->closed, tag, &ref->touched, err);
        if (rc)
            return shape_error(err, rc, names, ref,
                               md == SVG_MODE_CUT    ? "cut"
                               : md == SVG_MODE_FOLD ? "fold"
                                                     : "outline");
    }
    return KIRI_OK;
}

/* The Hausdorff distance (both ways, rest plane) between a clamp shape and
 * its path of edges (n of them): the path sampled at 9 points per edge, the
 * shape at steps of L / 10. */
static double clamp_hausdorff(const mesh *m, const shape_ref *ref, const uint32_t *edges,
                              size_t n, double L)
{
    double h = 0;
    size_t nseg = ref->closed ? ref->n : ref->n - 1;
    if (!n || ref->n < 2)
        return 0;
    for (size_t i = 0; i < n; i++) {
        const double *a = &m->rest[2 * m->he_to[mesh_edge_he(edges[i])]];
        const double *b = &m->rest[2 * m->he_to[mesh_edge_he(edges[i]) + 1]];
        for (int k = 0; k <= 8; k++) {
            double p[2] = {a[0] + k / 8.0 * (b[0] - a[0]), a[1] + k / 8.0 * (b[1] - a[1])};
            double d = INFINITY;
            for (size_t j = 0; j < nseg; j++) {
                double dj = map_seg_dist(p, &ref->pts[2 * j], &ref->pts[2 * ((j + 1) % ref->n)],
                                         NULL);
                d = dj < d ? dj : d;
            }
            h = d > h ? d : h;
        }
    }
    for (size_t j = 0; j < nseg; j++) {
        const double *a = &ref->pts[2 * j], *b = &ref->pts[2 * ((j + 1) % ref->n)];
        double len = hypot(b[0] - a[0], b[1] - a[1]);
        size_t steps = (size_t)ceil(len / (0.1 * L)) + 1;
        for (size_t k = 0; k <= steps; k++) {
            double p[2] = {a[0] + (double)k / (double)steps * (b[0] - a[0]),
                           a[1] + (double)k / (double)steps * (b[1] - a[1])};
            double d = INFINITY;
            for (size_t i = 0; i < n; i++) {
                double di = map_seg_dist(p, &m->rest[2 * m->he_to[mesh_edge_he(edges[i])]],
                                         &m->rest[2 * m->he_to[mesh_edge_he(edges[i]) + 1]], NULL);
                d = di < d ? di : d;
            }
            h = d > h ? d : h;
        }
    }
    return h;
}

/* 2. Clamp every clamp shape to the walked mesh's edges (so clamp paths
 * can use walked edges) and tag those edges for cutting. */
static int apply_clamp(apply_ctx *c, double weight, const char *const *names, kiri_error *err)
{
    for (size_t i = 0; i < c->nrefs; i++) {
        shape_ref *ref = &c->refs[i];
        if (ref->sh->mode != SVG_MODE_CLAMP)
            continue;
        c->cv.n = 0;
        int rc = map_clamp_run(&c->ws, &c->work, &c->w.grid, ref->pts, ref->n, ref->closed, weight, &c->cv,
                               err);
        if (rc)
            return shape_error(err, rc, names, ref, "clamp");
        if (map_walk_sync(&c->w))
            return apply_nomem(err);
        for (size_t k = 0; k < c->cv.n; k++)
            c->w.tags[c->cv.a[k]] |= MAP_TAG_CUT;
        ref->touched = c->cv.n;
        double dev = clamp_hausdorff(&c->work, ref, c->cv.a, c->cv.n, c->w.L) / c->w.L;
        c->r.clamp_deviation = dev > c->r.clamp_deviation ? dev : c->r.clamp_deviation;
        c->r.clamped++;
    }
    return KIRI_OK;
}

/* 3. Collect the interior edges tagged for cutting into c->cut, and mark
 * the interior fold edges that are not cut MESH_EF_CREASE. */
static int apply_creases(apply_ctx *c, kiri_error *err)
{
    mesh *work = &c->work;
    for (uint32_t e = 0; e < mesh_edge_slots(work); e++) {
        if (mesh_edge_deleted(work, e) || mesh_edge_is_boundary(work, e))
            continue;
        uint8_t t = e < c->w.cap_tags ? c->w.tags[e] : 0;
        if (t & MAP_TAG_CUT) {
            if (map_vec_push(&c->cut, e))
                return apply_nomem(err);
        } else if (t & MAP_TAG_FOLD) {
            work->eflags[e] |= MESH_EF_CREASE;
            c->r.creases++;
        }
    }
    return KIRI_OK;
}

/* A walked shape that touched nothing though it lies on the sheet is too
 * small for the mesh: unresolved, its size (the diagonal of its bounding
 * box) the piece to resolve. */
static void missed_on_sheet(apply_ctx *c, const shape_ref *r)
{
    svg_mode md = r->sh->mode;
    if ((md != SVG_MODE_CUT && md != SVG_MODE_FOLD) || r->n < 2 ||
        map_grid_face_at(&c->w.grid, &c->work, r->pts) == MESH_NONE)
        return;
    double len = 0, lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    size_t nseg = r->closed ? r->n : r->n - 1;
    for (size_t i = 0; i < r->n; i++)
        for (int k = 0; k < 2; k++) {
            lo[k] = r->pts[2 * i + k] < lo[k] ? r->pts[2 * i + k] : lo[k];
            hi[k] = r->pts[2 * i + k] > hi[k] ? r->pts[2 * i + k] : hi[k];
        }
    for (size_t i = 0; i < nseg; i++) {
        const double *a = &r->pts[2 * i], *b = &r->pts[2 * ((i + 1) % r->n)];
        len += hypot(b[0] - a[0], b[1] - a[1]);
    }
    double size = hypot(hi[0] - lo[0], hi[1] - lo[1]);
    c->r.unresolved++;
    c->r.unresolved_length += len;
    if (size > 0 && size < c->unresolved_min)
        c->unresolved_min = size;
}

/* 4. Select the vertices inside fix and handle shapes, on the walked mesh
 * before the cut (the cut's vertex map carries them over); then count the
 * shapes that touched nothing, and fail for a document none of whose
 * shapes reaches the sheet. */
static int apply_selections(apply_ctx *c, size_t ndocs, const char *const *names, kiri_error *err)
{
    int rc;
    mesh *work = &c->work;
    c->fixmark = kiri_calloc(work->nv ? work->nv : 1, 1);
    c->handlemark = kiri_calloc(work->nv ? work->nv : 1, 1);
    if (!c->fixmark || !c->handlemark)
        return apply_nomem(err);
    if ((rc = run_selections(work, c->refs, c->nrefs, SVG_MODE_FIX, c->snap, c->fixmark, names, err)) ||
        (rc = run_selections(work, c->refs, c->nrefs, SVG_MODE_HANDLE, c->snap, c->handlemark, names, err)))
        return rc;
    /* refs are in document order: each document's shapes stand together */
    for (size_t a = 0, d = 0; d < ndocs; d++) {
        size_t b = a, hitcount = 0;
        while (b < c->nrefs && c->refs[b].doc == d) {
            if (c->refs[b].touched)
                hitcount++;
            else {
                c->r.missed++;
                missed_on_sheet(c, &c->refs[b]);
            }
            b++;
        }
        if (b > a && hitcount == 0)
            return kiri_error_set(err, KIRI_ERR_RANGE, doc_name(names, d), 0, 0,
                                  "the pattern misses the sheet: none of its %zu shapes touches "
                                  "the mesh (check its viewBox or the transform)",
                                  b - a);
        a = b;
    }
    return KIRI_OK;
}

/* 5. Cut once along every collected edge, carry the selections through the
 * cut's vertex map (every copy of a split vertex), and fill the counts. */
static int apply_cut(apply_ctx *c, kiri_error *err)
{
    mesh *work = &c->work;
    map_result *r = &c->r;
    int rc = mesh_cut_along(work, c->cut.a, c->cut.n, &c->cr, err);
    if (rc)
        return rc;
    r->edges_cut = c->cr.n_cut;
    for (size_t i = 0; i < c->cr.n_cut; i++)
        r->cut_length += mesh_edge_rest_length(work, c->cr.cut[i]);
    if (expand_selection(work, &c->cr, c->fixmark, MESH_VF_FIXED, &r->fixed, &r->n_fixed) ||
        expand_selection(work, &c->cr, c->handlemark, MESH_VF_HANDLE, &r->handles, &r->n_handles))
        return apply_nomem(err);
    r->crossings = c->w.crossings;
    r->snapped = c->w.snapped;
    r->face_splits = c->w.face_splits;
    r->gaps = c->w.gaps;
    r->relocated = c->w.relocated;
    r->corners = c->w.corners;
    r->unresolved += c->w.unresolved;
    r->unresolved_length += c->w.unresolved_len;
    double lmin = c->w.unresolved_min < c->unresolved_min ? c->w.unresolved_min : c->unresolved_min;
    r->resolve_edge = r->unresolved && isfinite(lmin) ? lmin / MAP_KEEP_MIN_SEG : 0;
    r->components = mesh_count_components(work);
    if (r->components == 0) /* it allocates, and says 0 when that fails */
        return apply_nomem(err);
    return KIRI_OK;
}

/* 1 when p lies inside the outline shapes (even-odd over all of them). */
static int inside_outlines(const apply_ctx *c, const double p[2])
{
    int in = 0;
    for (size_t i = 0; i < c->nrefs; i++) {
        const shape_ref *ref = &c->refs[i];
        if (ref->sh->mode != SVG_MODE_OUTLINE || ref->n < 3)
            continue;
        for (size_t j = 0; j < ref->n; j++) {
            const double *a = &ref->pts[2 * j], *b = &ref->pts[2 * ((j + 1) % ref->n)];
            if ((a[1] > p[1]) != (b[1] > p[1]) &&
                p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]))
                in = !in;
        }
    }
    return in;
}

/* Keep the entries of a vertex list that survive the compaction, renumbered. */
static void remap_list(uint32_t *v, size_t *n, const mesh_remap *map)
{
    size_t k = 0;
    for (size_t i = 0; i < *n; i++)
        if (v[i] < map->nv && map->vmap[v[i]] != MESH_NONE)
            v[k++] = map->vmap[v[i]];
    *n = k;
}

/* 6. Crop to the outline shapes (walked as cuts): drop every component of
 * the cut mesh whose faces lie mostly outside them (face centroids, even-odd
 * over all outlines), then compact the mesh and renumber the selections. */
static int apply_crop(apply_ctx *c, kiri_error *err)
{
    mesh *work = &c->work;
    int any = 0;
    for (size_t i = 0; i < c->nrefs && !any; i++)
        any = c->refs[i].sh->mode == SVG_MODE_OUTLINE;
    if (!any)
        return KIRI_OK;
    int rc = KIRI_OK;
    uint32_t *comp = kiri_malloc((work->nv ? work->nv : 1) * sizeof *comp);
    long *vote = NULL;
    if (!comp)
        return apply_nomem(err);
    size_t nc = mesh_components(work, comp);
    vote = kiri_calloc(nc ? nc : 1, sizeof *vote);
    if (!vote) {
        rc = apply_nomem(err);
        goto out;
    }
    for (uint32_t f = 0; f < work->nf; f++) {
        if (mesh_face_deleted(work, f))
            continue;
        double p[2] = {0, 0};
        size_t k = 0;
        MESH_FOR_FACE_HE(work, f, h)
        {
            p[0] += work->rest[2 * work->he_to[h]];
            p[1] += work->rest[2 * work->he_to[h] + 1];
            k++;
        }
        p[0] /= (double)k;
        p[1] /= (double)k;
        uint32_t cf = comp[work->he_to[work->fhe[f]]];
        vote[cf] += inside_outlines(c, p) ? 1 : -1;
    }
    for (uint32_t f = 0; f < work->nf; f++)
        if (!mesh_face_deleted(work, f) && vote[comp[work->he_to[work->fhe[f]]]] <= 0)
            mesh_delete_face(work, f);
    for (uint32_t e = 0; e < mesh_edge_slots(work); e++)
        if (!mesh_edge_deleted(work, e) && vote[comp[work->he_to[mesh_edge_he(e)]]] <= 0)
            mesh_delete_edge(work, e);
    for (uint32_t v = 0; v < work->nv; v++)
        if (!mesh_vertex_deleted(work, v) && (comp[v] == MESH_NONE || vote[comp[v]] <= 0))
            mesh_delete_vertex(work, v);
    mesh_remap map = {0};
    if ((rc = mesh_compact(work, &map, err)))
        goto out;
    remap_list(c->r.fixed, &c->r.n_fixed, &map);
    remap_list(c->r.handles, &c->r.n_handles, &map);
    mesh_remap_free(&map);
    c->r.components = mesh_count_components(work);
out:
    kiri_free(comp);
    kiri_free(vote);
    return rc;
}

/* Free everything the stages made (the work copy too). */
static void apply_ctx_free(apply_ctx *c)
{
    map_result_free(&c->r);
    if (c->walk_ready)
        map_walk_free(&c->w);
    map_clamp_ws_free(&c->ws);
    map_vec_free(&c->cv);
    map_vec_free(&c->cut);
    mesh_cut_result_free(&c->cr);
    free_refs(c->refs, c->nrefs);
    kiri_free(c->fixmark);
    kiri_free(c->handlemark);
    mesh_free(&c->work);
}

int map_apply(mesh *m, const svg_doc *const *docs, const char *const *names, size_t ndocs,
              const map_options *opt, map_result *res, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    map_options o = opt ? *opt : map_options_default();
    apply_ctx c;
    memset(&c, 0, sizeof c);
    mesh_init(&c.work);
    mesh_cut_result_init(&c.cr);
    map_result_init(&c.r);

    if ((rc = apply_check(m, &o, err)))
        goto out;
    c.snap = o.snap * mesh_mean_edge_rest_length(m);
    c.unresolved_min = INFINITY;
    if ((rc = make_refs(m, docs, names, ndocs, &o, &c.refs, &c.nrefs, err)))
        goto out;
    if ((rc = mesh_copy(&c.work, m, err)))
        goto out;
    if (map_walk_init(&c.w, &c.work, c.snap)) {
        rc = apply_nomem(err);
        goto out;
    }
    c.walk_ready = 1;
    c.w.keep = o.keep;
    c.snap = c.w.snap;
    /* the order matters: clamps and selections see the walked mesh, and
     * the one cut comes last, after everything that reads the uncut mesh */
    if ((rc = apply_walk(&c, names, err)) || (rc = apply_clamp(&c, o.clamp_weight, names, err)) ||
        (rc = apply_creases(&c, err)) || (rc = apply_selections(&c, ndocs, names, err)) ||
        (rc = apply_cut(&c, err)) || (rc = apply_crop(&c, err)))
        goto out;

    /* success: swap the worked copy in */
    {
        mesh old = *m;
        *m = c.work;
        c.work = old;
    }
    MESH_DEBUG_CHECK(m);
    if (res) {
        map_result_free(res);
        *res = c.r;
        map_result_init(&c.r);
    }
out:
    apply_ctx_free(&c);
    return rc;
}
