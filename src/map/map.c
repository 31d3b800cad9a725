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
    if (mesh_n_vertices(m) == 0)
        return kiri_fail(err, KIRI_ERR_INVALID, "the mesh is empty");
    double lo[2], hi[2];
    mesh_rest_bbox(m, lo, hi);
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

int map_apply(mesh *m, const svg_doc *const *docs, const char *const *names, size_t ndocs,
              const map_options *opt, map_result *res, kiri_error *err)
{
    int rc = KIRI_OK;
    map_options o = opt ? *opt : map_options_default();
    mesh work;
    map_walk w;
    map_clamp_ws ws;
    map_vec cv = {0}, cut = {0};
    mesh_cut_result cr;
    shape_ref *refs = NULL;
    size_t nrefs = 0;
    uint8_t *fixmark = NULL, *handlemark = NULL;
    map_result r;
    int walk_ready = 0;
    mesh_init(&work);
    memset(&w, 0, sizeof w);
    memset(&ws, 0, sizeof ws);
    mesh_cut_result_init(&cr);
    map_result_init(&r);

    if (!(o.snap >= 0) || !isfinite(o.snap) || !(o.clamp_weight >= 0) ||
        !isfinite(o.clamp_weight) || !(o.tolerance > 0) || !isfinite(o.tolerance)) {
        rc = kiri_fail(err, KIRI_ERR_RANGE, "map options out of range: snap and clamp weight must be >= 0, "
                            "tolerance > 0, all finite");
        goto out;
    }
    if (mesh_n_faces(m) == 0) {
        rc = kiri_fail(err, KIRI_ERR_INVALID, "the mesh has no faces");
        goto out;
    }
    double L = mesh_mean_edge_rest_length(m);
    double snap = o.snap * L;
    if ((rc = make_refs(m, docs, names, ndocs, &o, &refs, &nrefs, err)))
        goto out;
    if ((rc = mesh_copy(&work, m, err)))
        goto out;
    if (map_walk_init(&w, &work, snap)) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
        goto out;
    }
    walk_ready = 1;
    snap = w.snap;

    /* 1. walk */
    for (size_t i = 0; i < nrefs; i++) {
        svg_mode md = refs[i].sh->mode;
        if (md != SVG_MODE_CUT && md != SVG_MODE_FOLD)
            continue;
        uint8_t tag = md == SVG_MODE_CUT ? MAP_TAG_CUT : MAP_TAG_FOLD;
        rc = map_walk_polyline(&w, refs[i].pts, refs[i].n, refs[i].closed, tag,
                               &refs[i].touched, err);
        if (rc) {
            rc = shape_error(err, rc, names, &refs[i], md == SVG_MODE_CUT ? "cut" : "fold");
            goto out;
        }
    }
    /* 2. clamp, on the walked mesh */
    for (size_t i = 0; i < nrefs; i++) {
        if (refs[i].sh->mode != SVG_MODE_CLAMP)
            continue;
        cv.n = 0;
        rc = map_clamp_run(&ws, &work, &w.grid, refs[i].pts, refs[i].n, refs[i].closed,
                           o.clamp_weight, &cv, err);
        if (rc) {
            rc = shape_error(err, rc, names, &refs[i], "clamp");
            goto out;
        }
        if (map_walk_sync(&w)) {
            rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
            goto out;
        }
        for (size_t k = 0; k < cv.n; k++)
            w.tags[cv.a[k]] |= MAP_TAG_CUT;
        refs[i].touched = cv.n;
    }
    /* 3. creases and the cut set */
    for (uint32_t e = 0; e < mesh_edge_slots(&work); e++) {
        if (mesh_edge_deleted(&work, e) || mesh_edge_is_boundary(&work, e))
            continue;
        uint8_t t = e < w.cap_tags ? w.tags[e] : 0;
        if (t & MAP_TAG_CUT) {
            if (map_vec_push(&cut, e)) {
                rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
                goto out;
            }
        } else if (t & MAP_TAG_FOLD) {
            work.eflags[e] |= MESH_EF_CREASE;
            r.creases++;
        }
    }
    /* 4. selections, on the walked mesh before the cut */
    fixmark = kiri_calloc(work.nv ? work.nv : 1, 1);
    handlemark = kiri_calloc(work.nv ? work.nv : 1, 1);
    if (!fixmark || !handlemark) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
        goto out;
    }
    if ((rc = run_selections(&work, refs, nrefs, SVG_MODE_FIX, snap, fixmark, names, err)) ||
        (rc = run_selections(&work, refs, nrefs, SVG_MODE_HANDLE, snap, handlemark, names, err)))
        goto out;
    /* a document none of whose shapes reaches the sheet is an error */
    for (size_t a = 0, d = 0; d < ndocs; d++) {
        size_t b = a, hitcount = 0;
        while (b < nrefs && refs[b].doc == d) {
            if (refs[b].touched)
                hitcount++;
            else
                r.missed++;
            b++;
        }
        if (b > a && hitcount == 0) {
            rc = kiri_error_set(err, KIRI_ERR_RANGE, doc_name(names, d), 0, 0,
                                "the pattern misses the sheet: none of its %zu shapes touches "
                                "the mesh (check its viewBox or the transform)",
                                b - a);
            goto out;
        }
        a = b;
    }
    /* 5. one cut, selections carried through its vertex map */
    if ((rc = mesh_cut_along(&work, cut.a, cut.n, &cr, err)))
        goto out;
    r.edges_cut = cr.n_cut;
    for (size_t i = 0; i < cr.n_cut; i++)
        r.cut_length += mesh_edge_rest_length(&work, cr.cut[i]);
    if (expand_selection(&work, &cr, fixmark, MESH_VF_FIXED, &r.fixed, &r.n_fixed) ||
        expand_selection(&work, &cr, handlemark, MESH_VF_HANDLE, &r.handles, &r.n_handles)) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
        goto out;
    }
    r.crossings = w.crossings;
    r.snapped = w.snapped;
    r.face_splits = w.face_splits;
    r.gaps = w.gaps;
    r.components = mesh_count_components(&work);
    if (r.components == 0) { /* it allocates, and says 0 when that fails */
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory placing patterns");
        goto out;
    }

    /* success: swap the worked copy in */
    {
        mesh old = *m;
        *m = work;
        work = old;
    }
    if (res) {
        map_result_free(res);
        *res = r;
        map_result_init(&r);
    }
out:
    map_result_free(&r);
    if (walk_ready)
        map_walk_free(&w);
    map_clamp_ws_free(&ws);
    map_vec_free(&cv);
    map_vec_free(&cut);
    mesh_cut_result_free(&cr);
    free_refs(refs, nrefs);
    kiri_free(fixmark);
    kiri_free(handlemark);
    mesh_free(&work);
    return rc;
}
