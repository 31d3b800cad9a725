/* pipe_build.c - the build stages of a scene: each mesh generated or read,
 * subdivided, cut by its patterns and scaled; then all of them combined into
 * one sheet, placed in 3D and glued (pipeline.h says the rules). */
#include "pipeline/pipe_int.h"

#include "base/affine2.h"
#include "base/alloc.h"
#include "base/threads.h"
#include "map/map.h"
#include "mesh/mesh_edit.h"
#include "mesh/mesh_gen.h"
#include "mesh/mesh_obj.h"
#include "mesh/mesh_subdiv.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

double pipe_now_ms(void) { return 1e3 * kiri_now(); }

void pipe_count(pipe_stats *st, pipe_stage s, double t0) { pipe_count_ms(st, s, pipe_now_ms() - t0); }

void pipe_count_ms(pipe_stats *st, pipe_stage s, double ms)
{
    if (!(st->last >> s & 1))
        st->runs[s]++; /* once per call, however many meshes it spans */
    st->ms[s] += ms;
    st->last |= 1u << s;
    st->last_ms[s] += ms;
}

int pipe_scene_fail(kiri_error *err, const scene_desc *d, scene_loc loc, kiri_status st,
                    const char *fmt, ...)
{
    char msg[sizeof err->message];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return kiri_error_set(err, st, d->name, loc.line, loc.column, "%s", msg);
}

/* A callee's error moved to the scene's place, its message kept behind what
 * the scene entry was ("meshes[0] 'sheet': ..."). Errors that name a file
 * of their own (a pattern, an OBJ) keep it: the fault is there. */
static int at_scene(kiri_error *err, const scene_desc *d, scene_loc loc, int rc, const char *what)
{
    if (!err)
        return rc;
    if (err->file[0] && strcmp(err->file, d->name))
        return rc;
    char msg[sizeof err->message];
    snprintf(msg, sizeof msg, "%s", err->message);
    return kiri_error_set(err, rc, d->name, loc.line, loc.column, "%s: %s", what, msg);
}

void pipe_sheet_free(pipe_built *s)
{
    mesh_free(&s->m);
    kiri_free(s->vbits);
    kiri_free(s->mbox);
    kiri_free(s->minfo);
    for (size_t i = 0; i < s->npats; i++)
        svg_doc_free(&s->pats[i].doc);
    kiri_free(s->pats);
    kiri_free(s->warnings);
    for (size_t i = 0; s->base && i < s->nm; i++)
        mesh_free(&s->base[i]);
    kiri_free(s->base);
    memset(s, 0, sizeof *s);
}

/* ---- one mesh ------------------------------------------------------------ */

static void scale_mesh(mesh *m, double s)
{
    if (s == 1)
        return;
    for (size_t v = 0; v < m->nv; v++) {
        m->rest[2 * v] *= s, m->rest[2 * v + 1] *= s;
        for (int a = 0; a < 3; a++)
            m->x[3 * v + a] *= s;
    }
}

/* The options a pattern entry is read and placed with. */
static void pattern_options(const scene_pattern *p, map_options *o, svg_options *so)
{
    *o = map_options_default();
    if (p->has_fit) {
        o->has_fit_rect = 1;
        memcpy(o->fit_rect, p->fit, sizeof o->fit_rect);
    }
    *so = svg_options_default();
    so->unmatched_mode = p->mode;
    for (size_t k = 0; k < p->ncolors; k++)
        svg_options_set_color(so, p->colors[k].rgb, p->colors[k].mode);
}

static int same_fit(const scene_pattern *a, const scene_pattern *b)
{
    return a->has_fit == b->has_fit && (!a->has_fit || !memcmp(a->fit, b->fit, sizeof a->fit));
}

/* Append doc's warnings to the sheet's, each naming the pattern file. */
static int keep_warnings(pipe_built *s, const char *file, const svg_doc *doc, kiri_error *err)
{
    if (!doc->nwarnings)
        return KIRI_OK;
    kiri_error *w = kiri_realloc_array(s->warnings, s->nwarnings + doc->nwarnings, sizeof *w);
    if (!w)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    s->warnings = w;
    for (size_t k = 0; k < doc->nwarnings; k++) {
        const svg_warning *sw = &doc->warnings[k];
        kiri_error_set(&w[s->nwarnings++], KIRI_OK, file, sw->line, sw->column, "%s", sw->message);
    }
    return KIRI_OK;
}

/* Read mesh i's patterns into pats[first..] and cut them into m, patterns
 * with the same fit together (one map_apply), the others one after another. */
static int cut_patterns(const scene_desc *d, size_t i, mesh *m, pipe_built *s, size_t first,
                        pipe_stats *st, kiri_error *err)
{
    const scene_mesh *sm = &d->meshes[i];
    pipe_mesh_info *mi = &s->minfo[i];
    double t0 = pipe_now_ms();
    for (size_t k = 0; k < sm->npatterns; k++) {
        const scene_pattern *p = &sm->patterns[k];
        pipe_pattern *pp = &s->pats[first + k];
        map_options o;
        svg_options so;
        pattern_options(p, &o, &so);
        pp->mesh = i;
        int rc = map_read_svg(m, p->file, &so, &o, &pp->doc, err);
        if (!rc && pp->doc->nshapes)
            rc = map_fit(m, pp->doc, &o, pp->t, err);
        if (rc)
            return rc;
        s->npats = first + k + 1;
        if ((rc = keep_warnings(s, p->file, pp->doc, err)))
            return rc;
        for (size_t j = 0; j < pp->doc->nshapes; j++) {
            svg_mode md = pp->doc->shapes[j].mode;
            if (md >= 0 && md < SVG_MODE_COUNT)
                mi->shapes[md]++;
        }
        mi->shapes[SVG_MODE_COUNT] += pp->doc->nignored;
    }
    if (sm->npatterns)
        pipe_count(st, PIPE_PATTERNS, t0);
    t0 = pipe_now_ms();
    for (size_t k = 0; k < sm->npatterns;) {
        size_t n = 1;
        while (k + n < sm->npatterns && same_fit(&sm->patterns[k], &sm->patterns[k + n]))
            n++;
        const svg_doc *docs[64];
        const char *names[64];
        if (n > 64)
            n = 64;
        for (size_t j = 0; j < n; j++) {
            docs[j] = s->pats[first + k + j].doc;
            names[j] = sm->patterns[k + j].file;
        }
        map_options o;
        svg_options so;
        pattern_options(&sm->patterns[k], &o, &so);
        map_result res;
        map_result_init(&res);
        int rc = map_apply(m, docs, names, n, &o, &res, err);
        if (!rc) {
            mi->edges_cut += res.edges_cut;
            mi->creases += res.creases;
            mi->crossings += res.crossings;
            mi->relocated += res.relocated;
            mi->corners += res.corners;
            mi->unresolved += res.unresolved;
            mi->missed += res.missed;
            mi->cut_length += res.cut_length;
            mi->unresolved_length += res.unresolved_length;
            if (res.clamp_deviation > mi->clamp_deviation)
                mi->clamp_deviation = res.clamp_deviation;
        }
        map_result_free(&res);
        if (rc)
            return rc;
        k += n;
    }
    if (sm->npatterns)
        pipe_count(st, PIPE_CUT, t0);
    return KIRI_OK;
}

static int build_cut(const scene_desc *d, size_t i, mesh *m, pipe_built *s, size_t first,
                     pipe_stats *st, kiri_error *err);

/* Mesh i: generated or read, subdivided (or reuse, the same mesh built
 * before), a copy kept in s->base[i], then cut and scaled (rest and 3D). */
static int build_one(const scene_desc *d, size_t i, mesh *m, pipe_built *s, size_t first,
                     const mesh *reuse, pipe_stats *st, kiri_error *err)
{
    const scene_mesh *sm = &d->meshes[i];
    char what[96];
    snprintf(what, sizeof what, "meshes[%zu] '%s'", i, sm->name);
    double t0 = pipe_now_ms();
    int rc;
    if (reuse) { /* the same mesh section as the last build: its mesh again */
        if ((rc = mesh_copy(m, reuse, err)) || (rc = mesh_copy(&s->base[i], m, err)))
            return rc;
        return build_cut(d, i, m, s, first, st, err);
    }
    if (sm->source == SCENE_SRC_OBJ)
        rc = mesh_obj_read(sm->obj, m, err);
    else
        rc = mesh_gen_sized(sm->gen_kind, sm->gen_params, sm->gen_nparams,
                            sm->has_size ? sm->size[0] : 0, sm->has_size ? sm->size[1] : 0, m, err);
    if (rc)
        return at_scene(err, d, sm->loc, rc, what);
    if (sm->subdivide > 0) {
        mesh sub;
        mesh_init(&sub);
        rc = mesh_subdivide_loop(m, (int)sm->subdivide, &sub, err);
        if (rc)
            return at_scene(err, d, sm->loc, rc, what);
        mesh_free(m);
        *m = sub;
    }
    if ((rc = mesh_copy(&s->base[i], m, err)))
        return rc;
    pipe_count(st, PIPE_MESH, t0);
    return build_cut(d, i, m, s, first, st, err);
}

/* Mesh i from its generated (or read) mesh m on: cut, scaled. */
static int build_cut(const scene_desc *d, size_t i, mesh *m, pipe_built *s, size_t first,
                     pipe_stats *st, kiri_error *err)
{
    const scene_mesh *sm = &d->meshes[i];
    int rc;
    if ((rc = cut_patterns(d, i, m, s, first, st, err)))
        return rc;
    if (!mesh_is_compact(m) && (rc = mesh_compact(m, NULL, err)))
        return rc;
    scale_mesh(m, sm->scale);
    const double g[6] = {sm->scale, 0, 0, sm->scale, 0, 0};
    for (size_t k = 0; k < sm->npatterns; k++)
        affine2_mul(s->pats[first + k].t, g, s->pats[first + k].t);
    pipe_mesh_info *mi = &s->minfo[i];
    mi->name = sm->name;
    mi->vertices = mesh_n_vertices(m);
    mi->faces = mesh_n_faces(m);
    mi->components = mesh_count_components(m);
    return KIRI_OK;
}

/* ---- placing in 3D ------------------------------------------------------- */

/* x' = R x + T with R = Rz Ry Rx (degrees), on vertices [v0, v0 + n). */
static void place(mesh *m, size_t v0, size_t n, const scene_mesh *sm)
{
    const double deg = 3.14159265358979323846 / 180;
    double cx = cos(sm->rotate[0] * deg), sx = sin(sm->rotate[0] * deg);
    double cy = cos(sm->rotate[1] * deg), sy = sin(sm->rotate[1] * deg);
    double cz = cos(sm->rotate[2] * deg), sz = sin(sm->rotate[2] * deg);
    for (size_t v = v0; v < v0 + n; v++) {
        double *p = &m->x[3 * v];
        double a = p[0], b = cx * p[1] - sx * p[2], c = sx * p[1] + cx * p[2]; /* Rx */
        double a2 = cy * a + sy * c, c2 = -sy * a + cy * c;                  /* Ry */
        double a3 = cz * a2 - sz * b, b3 = sz * a2 + cz * b;                 /* Rz */
        p[0] = a3 + sm->translate[0];
        p[1] = b3 + sm->translate[1];
        p[2] = c2 + sm->translate[2];
    }
}

static void mesh_boxes(pipe_built *s)
{
    for (size_t i = 0; i < s->nm; i++) {
        double *b = s->mbox[i];
        b[0] = b[1] = INFINITY, b[2] = b[3] = -INFINITY;
    }
    for (uint32_t v = 0; v < s->m.nv; v++) {
        if (mesh_vertex_deleted(&s->m, v))
            continue;
        for (size_t i = 0; i < s->nm; i++)
            if (s->vbits[v] >> i & 1) {
                double *b = s->mbox[i], u = s->m.rest[2 * v], w = s->m.rest[2 * v + 1];
                b[0] = fmin(b[0], u), b[1] = fmin(b[1], w);
                b[2] = fmax(b[2], u), b[3] = fmax(b[3], w);
            }
    }
}

/* ---- glue ---------------------------------------------------------------- */

/* The selected vertices as one path along boundary halfedges, in the
 * direction of those halfedges. *path (kiri_malloc) and *n. */
static int boundary_path(const mesh *m, const unsigned char *sel, uint32_t **path, size_t *n,
                         const char *which, kiri_error *err)
{
    size_t nsel = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        nsel += sel[v] && !mesh_vertex_deleted(m, v);
    uint32_t *next = kiri_malloc((m->nv ? m->nv : 1) * sizeof *next);
    unsigned char *has_in = kiri_calloc(m->nv ? m->nv : 1, 1);
    uint32_t *p = kiri_malloc((nsel ? nsel : 1) * sizeof *p);
    int rc = KIRI_OK;
    if (!next || !has_in || !p) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory gluing");
        goto out;
    }
    for (uint32_t v = 0; v < m->nv; v++)
        next[v] = MESH_NONE;
    size_t nlinks = 0;
    for (uint32_t h = 0; h < m->nh; h++) {
        if (mesh_edge_deleted(m, h >> 1) || !mesh_he_is_boundary(m, h))
            continue;
        uint32_t a = mesh_he_from(m, h), b = m->he_to[h];
        if (!sel[a] || !sel[b])
            continue;
        if (next[a] != MESH_NONE || has_in[b]) {
            rc = kiri_fail(err, KIRI_ERR_TOPOLOGY,
                           "the %s run branches at vertex %u (a hinge or several boundaries): "
                           "select one boundary path",
                           which, next[a] != MESH_NONE ? a : b);
            goto out;
        }
        next[a] = b, has_in[b] = 1, nlinks++;
    }
    uint32_t start = MESH_NONE;
    for (uint32_t v = 0; v < m->nv && start == MESH_NONE; v++)
        if (next[v] != MESH_NONE && !has_in[v])
            start = v;
    if (start == MESH_NONE) {
        rc = kiri_fail(err, KIRI_ERR_TOPOLOGY,
                       nlinks ? "the %s run is a closed loop: select an open boundary path"
                              : "the %s run has no boundary edge: select vertices along a boundary",
                       which);
        goto out;
    }
    size_t k = 0;
    for (uint32_t v = start; v != MESH_NONE; v = next[v])
        p[k++] = v;
    if (k != nsel) {
        rc = kiri_fail(err, KIRI_ERR_TOPOLOGY,
                       "the %s run is not one boundary path: %zu of its %zu vertices follow "
                       "each other along the boundary",
                       which, k, nsel);
        goto out;
    }
    *path = p, *n = k, p = NULL;
out:
    kiri_free(next);
    kiri_free(has_in);
    kiri_free(p);
    return rc;
}

/* The lowest mesh all of path's vertices belong to, or -1. */
static int path_mesh(const pipe_built *s, const uint32_t *path, size_t n)
{
    uint64_t bits = ~(uint64_t)0;
    for (size_t k = 0; k < n; k++)
        bits &= s->vbits[path[k]];
    for (int i = 0; i < 64; i++)
        if (bits >> i & 1)
            return i;
    return -1;
}

/* The rigid map (rotation or reflection, then translation) taking the
 * points b[k] nearest to a[k] in least squares: the 2D Procrustes problem
 * (Kabsch; the reflection kept when it fits better). g in SVG order. */
static void procrustes(const double *ra, const double *rb, size_t n, double g[6])
{
    double ca[2] = {0, 0}, cb[2] = {0, 0};
    for (size_t k = 0; k < n; k++)
        for (int t = 0; t < 2; t++)
            ca[t] += ra[2 * k + t] / (double)n, cb[t] += rb[2 * k + t] / (double)n;
    /* cross-covariance of the centred points, H = sum b a^T */
    double sxx = 0, sxy = 0, syx = 0, syy = 0;
    for (size_t k = 0; k < n; k++) {
        double bx = rb[2 * k] - cb[0], by = rb[2 * k + 1] - cb[1];
        double ax = ra[2 * k] - ca[0], ay = ra[2 * k + 1] - ca[1];
        sxx += bx * ax, sxy += bx * ay, syx += by * ax, syy += by * ay;
    }
    /* rotation by th maximising trace(R H): th = atan2(sxy - syx, sxx + syy);
     * reflection [cos p, sin p; sin p, -cos p] maximising: p = atan2(sxy + syx, sxx - syy). */
    double rot = hypot(sxx + syy, sxy - syx), ref = hypot(sxx - syy, sxy + syx);
    double m00, m01, m10, m11;
    if (ref > rot * (1 + 1e-12)) {
        double p = atan2(sxy + syx, sxx - syy);
        m00 = cos(p), m01 = sin(p), m10 = sin(p), m11 = -cos(p);
    } else {
        double th = atan2(sxy - syx, sxx + syy);
        m00 = cos(th), m01 = -sin(th), m10 = sin(th), m11 = cos(th);
    }
    /* a = M (b - cb) + ca */
    g[0] = m00, g[1] = m10, g[2] = m01, g[3] = m11;
    g[4] = ca[0] - (m00 * cb[0] + m01 * cb[1]);
    g[5] = ca[1] - (m10 * cb[0] + m11 * cb[1]);
}

/* A glue entry's two runs, found before anything is merged. */
typedef struct glue_run {
    uint32_t *pa, *pb; /* pb already against its boundary: pa[k] pairs pb[k] */
    size_t n;
    int ia, ib; /* the meshes of the runs (-1: mixed) */
} glue_run;

/* Find glue entry gi's runs on the sheet as it stands. */
static int glue_find(const scene_desc *d, size_t gi, const pipe_built *s, glue_run *r,
                     kiri_error *err)
{
    const scene_glue *gl = &d->glue[gi];
    pipe_masks ma = {0}, mb = {0};
    size_t na = 0, nb = 0;
    char what[48];
    snprintf(what, sizeof what, "glue[%zu]", gi);
    int rc = pipe_select(s, d, &gl->a, &ma, err);
    if (!rc)
        rc = pipe_select(s, d, &gl->b, &mb, err);
    if (rc)
        goto out;
    if ((rc = boundary_path(&s->m, ma.v, &r->pa, &na, "first", err)) ||
        (rc = boundary_path(&s->m, mb.v, &r->pb, &nb, "second", err))) {
        rc = at_scene(err, d, gl->loc, rc, what);
        goto out;
    }
    if (na != nb) {
        rc = pipe_scene_fail(err, d, gl->loc, KIRI_ERR_RANGE,
                             "%s: the runs have %zu and %zu vertices; glue pairs them one to one",
                             what, na, nb);
        goto out;
    }
    if (na < 2) {
        rc = pipe_scene_fail(err, d, gl->loc, KIRI_ERR_RANGE, "%s: a run needs 2 vertices or more",
                             what);
        goto out;
    }
    /* the first run along its boundary, the second against its own */
    for (size_t k = 0; k < nb / 2; k++) {
        uint32_t t = r->pb[k];
        r->pb[k] = r->pb[nb - 1 - k], r->pb[nb - 1 - k] = t;
    }
    r->n = na;
    r->ia = path_mesh(s, r->pa, na);
    r->ib = path_mesh(s, r->pb, na);
out:
    pipe_masks_free(&ma);
    pipe_masks_free(&mb);
    return rc;
}

/* Move mesh ib's rest plane onto ia's, fitted over the pairs of every glue
 * entry between the two (both sides of a lantern together: straight runs
 * alone cannot tell a turn from a mirror). */
static int glue_align(pipe_built *s, const glue_run *runs, size_t nruns, int ia, int ib,
                      kiri_error *err)
{
    size_t n = 0;
    for (size_t g = 0; g < nruns; g++)
        if ((runs[g].ia == ia && runs[g].ib == ib) || (runs[g].ia == ib && runs[g].ib == ia))
            n += runs[g].n;
    double *ra = kiri_malloc(2 * n * sizeof *ra), *rb = kiri_malloc(2 * n * sizeof *rb);
    if (!ra || !rb) {
        kiri_free(ra);
        kiri_free(rb);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory gluing");
    }
    size_t k = 0;
    for (size_t g = 0; g < nruns; g++) {
        const glue_run *r = &runs[g];
        int fwd = r->ia == ia && r->ib == ib;
        if (!fwd && !(r->ia == ib && r->ib == ia))
            continue;
        for (size_t j = 0; j < r->n; j++, k++) {
            uint32_t va = fwd ? r->pa[j] : r->pb[j], vb = fwd ? r->pb[j] : r->pa[j];
            for (int t = 0; t < 2; t++)
                ra[2 * k + t] = s->m.rest[2 * va + t], rb[2 * k + t] = s->m.rest[2 * vb + t];
        }
    }
    double g6[6];
    procrustes(ra, rb, n, g6);
    kiri_free(ra);
    kiri_free(rb);
    for (uint32_t v = 0; v < s->m.nv; v++)
        if (s->vbits[v] >> ib & 1)
            affine2_apply(g6, &s->m.rest[2 * v], &s->m.rest[2 * v]);
    for (size_t j = 0; j < s->npats; j++)
        if (s->pats[j].mesh == (size_t)ib)
            affine2_mul(s->pats[j].t, g6, s->pats[j].t);
    return KIRI_OK;
}

/* Stitch glue entry gi's runs (found on the sheet as the entries before left it). */
static int glue_merge(const scene_desc *d, size_t gi, pipe_built *s, const glue_run *r,
                      kiri_error *err)
{
    const scene_glue *gl = &d->glue[gi];
    char what[48];
    snprintf(what, sizeof what, "glue[%zu]", gi);
    double lo[2], hi[2];
    mesh_rest_bbox(&s->m, lo, hi);
    double size = hypot(hi[0] - lo[0], hi[1] - lo[1]), gap = 0;
    for (size_t k = 0; k < r->n; k++) {
        const double *a = &s->m.rest[2 * r->pa[k]], *b = &s->m.rest[2 * r->pb[k]];
        gap = fmax(gap, hypot(a[0] - b[0], a[1] - b[1]));
    }
    if (gap > 1e-6 * size)
        return pipe_scene_fail(err, d, gl->loc, KIRI_ERR_RANGE,
                               "%s: the runs differ at rest by up to %g (the sheet is %g across): "
                               "glued edges must have the same rest lengths",
                               what, gap, size);
    for (size_t k = 0; k < r->n; k++) {
        s->vbits[r->pa[k]] |= s->vbits[r->pb[k]];
        s->m.vflags[r->pa[k]] |= s->m.vflags[r->pb[k]] & (MESH_VF_FIXED | MESH_VF_HANDLE);
    }
    int rc = mesh_glue(&s->m, r->pa, r->pb, r->n, err);
    return rc ? at_scene(err, d, gl->loc, rc, what) : KIRI_OK;
}

/* Every glue entry in order, each on the sheet the ones before it left (its
 * selectors see the meshes they moved and merged): its runs found; the
 * second mesh, unless already settled (it took part in an earlier glue),
 * moved rigidly onto the first, fitted over this entry's pairs and those of
 * the later entries between the same two meshes that can be found on the
 * sheet as it stands (the two sides of a lantern together: straight runs
 * alone cannot tell a turn from a mirror); then stitched. */
static int glue_all(const scene_desc *d, pipe_built *s, kiri_error *err)
{
    if (!d->nglue)
        return KIRI_OK;
    glue_run *runs = kiri_calloc(d->nglue, sizeof *runs);
    unsigned char *moved = kiri_calloc(s->nm, 1);
    int rc = KIRI_OK;
    if (!runs || !moved) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory gluing");
        goto out;
    }
    for (size_t g = 0; g < d->nglue && !rc; g++) {
        if ((rc = glue_find(d, g, s, &runs[g], err)))
            break;
        int ia = runs[g].ia, ib = runs[g].ib;
        if (ib >= 0 && ia != ib && !moved[ib]) {
            size_t n = 1;
            for (size_t h = g + 1; h < d->nglue; h++) {
                glue_run t;
                memset(&t, 0, sizeof t);
                if (glue_find(d, h, s, &t, NULL) == KIRI_OK &&
                    ((t.ia == ia && t.ib == ib) || (t.ia == ib && t.ib == ia))) {
                    runs[g + n++] = t; /* borrowed slots, freed below */
                    continue;
                }
                kiri_free(t.pa);
                kiri_free(t.pb);
            }
            rc = glue_align(s, &runs[g], n, ia, ib, err);
            for (size_t h = g + 1; h < g + n; h++) {
                kiri_free(runs[h].pa);
                kiri_free(runs[h].pb);
                memset(&runs[h], 0, sizeof runs[h]);
            }
        }
        if (ia >= 0)
            moved[ia] = 1;
        if (ib >= 0)
            moved[ib] = 1;
        if (!rc)
            rc = glue_merge(d, g, s, &runs[g], err);
        if (!rc)
            mesh_boxes(s);
    }
out:
    for (size_t g = 0; runs && g < d->nglue; g++) {
        kiri_free(runs[g].pa);
        kiri_free(runs[g].pb);
    }
    kiri_free(runs);
    kiri_free(moved);
    return rc;
}

/* Compact the sheet, carrying the vertex bits. */
static int compact_sheet(pipe_built *s, kiri_error *err)
{
    if (mesh_is_compact(&s->m))
        return KIRI_OK;
    mesh_remap map;
    size_t old = s->m.nv;
    int rc = mesh_compact(&s->m, &map, err);
    if (rc)
        return rc;
    for (size_t v = 0; v < old; v++)
        if (map.vmap[v] != MESH_NONE)
            s->vbits[map.vmap[v]] = s->vbits[v];
    mesh_remap_free(&map);
    return KIRI_OK;
}

/* ---- the whole sheet ----------------------------------------------------- */

int pipe_build_sheet(const scene_desc *d, pipe_built *s, const mesh *const *reuse, pipe_stats *st,
                     kiri_error *err)
{
    kiri_error_clear(err);
    memset(s, 0, sizeof *s);
    mesh_init(&s->m);
    if (d->nmeshes > PIPE_MAX_MESHES)
        return pipe_scene_fail(err, d, d->meshes[PIPE_MAX_MESHES].loc, KIRI_ERR_RANGE,
                               "a scene holds at most %d meshes", PIPE_MAX_MESHES);
    size_t npats = 0;
    for (size_t i = 0; i < d->nmeshes; i++)
        npats += d->meshes[i].npatterns;
    s->nm = d->nmeshes;
    s->minfo = kiri_calloc(d->nmeshes, sizeof *s->minfo);
    s->mbox = kiri_calloc(d->nmeshes, sizeof *s->mbox);
    s->pats = kiri_calloc(npats ? npats : 1, sizeof *s->pats);
    s->base = kiri_calloc(d->nmeshes, sizeof *s->base);
    mesh *parts = kiri_calloc(d->nmeshes, sizeof *parts);
    const mesh **list = kiri_calloc(d->nmeshes, sizeof *list);
    mesh_offsets *off = kiri_calloc(d->nmeshes, sizeof *off);
    int rc = KIRI_OK;
    if (!s->minfo || !s->mbox || !s->pats || !s->base || !parts || !list || !off) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building the scene");
        goto out;
    }
    for (size_t i = 0; i < d->nmeshes; i++)
        mesh_init(&parts[i]), mesh_init(&s->base[i]);
    size_t first = 0;
    for (size_t i = 0; i < d->nmeshes && !rc; i++) {
        rc = build_one(d, i, &parts[i], s, first, reuse ? reuse[i] : NULL, st, err);
        first += d->meshes[i].npatterns;
        list[i] = &parts[i];
    }
    if (rc)
        goto out;
    double t0 = pipe_now_ms();
    if ((rc = mesh_combine(list, d->nmeshes, &s->m, off, err)))
        goto out;
    s->vbits = kiri_calloc(s->m.nv ? s->m.nv : 1, sizeof *s->vbits);
    if (!s->vbits) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building the scene");
        goto out;
    }
    for (size_t i = 0; i < d->nmeshes; i++) {
        for (size_t v = 0; v < parts[i].nv; v++)
            s->vbits[off[i].v0 + v] = (uint64_t)1 << i;
        place(&s->m, off[i].v0, parts[i].nv, &d->meshes[i]);
    }
    mesh_boxes(s);
    rc = glue_all(d, s, err);
    if (!rc)
        rc = compact_sheet(s, err);
    if (!rc) {
        mesh_boxes(s);
        s->components = mesh_count_components(&s->m);
        pipe_count(st, PIPE_CUT, t0);
    }
out:
    for (size_t i = 0; parts && i < d->nmeshes; i++)
        mesh_free(&parts[i]);
    kiri_free(parts);
    kiri_free(list);
    kiri_free(off);
    if (rc)
        pipe_sheet_free(s);
    return rc;
}
