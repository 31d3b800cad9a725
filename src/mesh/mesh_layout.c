/* mesh_layout.c - the cut layout writer: boundary edges sorted into cuts and
 * outline, creases into folds, chained into polylines, printed as SVG paths. */
#include "mesh/mesh_layout.h"

#include "base/affine2.h"
#include "base/alloc.h"
#include "base/atomic.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Past this many segment ends at one point, pairing goes round the point
 * in angle order instead of trying every pair (which costs d^3). */
#define LAYOUT_PAIR_ALL_MAX 64

mesh_layout_options mesh_layout_options_default(void)
{
    mesh_layout_options o;
    memset(&o, 0, sizeof o);
    o.transform[0] = 1;
    o.transform[3] = -1;
    return o;
}

/* One straight piece: from vertex a to vertex b (their rest points). */
typedef struct lay_seg {
    uint32_t a, b;
} lay_seg;

/* The chains of every kind, CSR style: chain i has the vertices
 * pts[start[i] .. start[i+1]-1] (a closed one does not repeat its first). */
typedef struct lay_chains {
    size_t n, npts;
    size_t cap_start, cap_closed, cap_kind, cap_pts;
    size_t *start;     /* n + 1 entries once finished */
    uint8_t *closed;   /* n entries */
    uint8_t *kind;     /* n entries (mesh_layout_kind) */
    uint32_t *pts;
} lay_chains;

/* Everything the printer needs, worked out before a byte is written. */
typedef struct lay_plan {
    const mesh *m;
    double t[6];
    double vb[4];
    double stroke, scale;
    const char *unit;
    lay_chains ch;
    mesh_layout_stats st;
} lay_plan;

static void lay_chains_free(lay_chains *c)
{
    kiri_free(c->start);
    kiri_free(c->closed);
    kiri_free(c->kind);
    kiri_free(c->pts);
    memset(c, 0, sizeof *c);
}

static int rest_less(const double *p, const double *q)
{
    return p[0] < q[0] || (p[0] == q[0] && p[1] < q[1]);
}

static int rest_equal(const double *p, const double *q) { return p[0] == q[0] && p[1] == q[1]; }

/* ---- sorting the boundary edges into cuts and outline ------------------- */

/* A boundary edge keyed by its rest points, the smaller first. */
typedef struct lay_key {
    double p[4];
    uint32_t e;
} lay_key;

static int lay_key_cmp(const void *pa, const void *pb)
{
    const lay_key *a = pa, *b = pb;
    for (int i = 0; i < 4; i++)
        if (a->p[i] != b->p[i])
            return a->p[i] < b->p[i] ? -1 : 1;
    return a->e < b->e ? -1 : a->e > b->e;
}

static int u32_cmp(const void *pa, const void *pb)
{
    uint32_t a = *(const uint32_t *)pa, b = *(const uint32_t *)pb;
    return a < b ? -1 : a > b;
}

/* The edges of each kind, ascending (a cut by the first of its lips).
 * byk[k] gets a new array of cnt[k] edges. */
static int lay_classify(const mesh *m, uint32_t *byk[MESH_LAYOUT_KINDS],
                        size_t cnt[MESH_LAYOUT_KINDS])
{
    size_t ne = mesh_edge_slots(m), nb = 0;
    lay_key *keys = kiri_malloc((ne ? ne : 1) * sizeof *keys);
    for (int k = 0; k < MESH_LAYOUT_KINDS; k++) {
        byk[k] = kiri_malloc((ne ? ne : 1) * sizeof *byk[k]);
        cnt[k] = 0;
    }
    if (!keys || !byk[0] || !byk[1] || !byk[2]) {
        kiri_free(keys);
        return KIRI_ERR_NOMEM;
    }
    for (size_t e = 0; e < ne; e++) {
        if (mesh_edge_deleted(m, (uint32_t)e))
            continue;
        const double *p = &m->rest[2 * m->he_to[2 * e + 1]], *q = &m->rest[2 * m->he_to[2 * e]];
        if (rest_equal(p, q))
            continue;
        if (!mesh_edge_is_boundary(m, (uint32_t)e)) {
            if (m->eflags[e] & MESH_EF_CREASE)
                byk[MESH_LAYOUT_FOLD][cnt[MESH_LAYOUT_FOLD]++] = (uint32_t)e;
            continue;
        }
        if (rest_less(q, p)) {
            const double *s = p;
            p = q;
            q = s;
        }
        lay_key *k = &keys[nb++];
        memcpy(k->p, p, 2 * sizeof *p);
        memcpy(k->p + 2, q, 2 * sizeof *q);
        k->e = (uint32_t)e;
    }
    qsort(keys, nb, sizeof *keys, lay_key_cmp);
    for (size_t i = 0; i < nb;) {
        size_t j = i + 1;
        while (j < nb && !memcmp(keys[j].p, keys[i].p, sizeof keys[i].p))
            j++;
        int kind = j - i > 1 ? MESH_LAYOUT_CUT : MESH_LAYOUT_OUTLINE;
        byk[kind][cnt[kind]++] = keys[i].e; /* the smallest edge of the group */
        i = j;
    }
    kiri_free(keys);
    qsort(byk[MESH_LAYOUT_CUT], cnt[MESH_LAYOUT_CUT], sizeof(uint32_t), u32_cmp);
    qsort(byk[MESH_LAYOUT_OUTLINE], cnt[MESH_LAYOUT_OUTLINE], sizeof(uint32_t), u32_cmp);
    return KIRI_OK;
}

/* ---- chaining ----------------------------------------------------------- */

/* A segment end at its rest point: end i is segment i/2's a (i even) or b. */
typedef struct lay_end {
    double x, y;
    uint32_t i;
} lay_end;

static int lay_end_cmp(const void *pa, const void *pb)
{
    const lay_end *a = pa, *b = pb;
    if (a->x != b->x)
        return a->x < b->x ? -1 : 1;
    if (a->y != b->y)
        return a->y < b->y ? -1 : 1;
    return a->i < b->i ? -1 : a->i > b->i;
}

typedef struct lay_angle {
    double ang;
    uint32_t i;
} lay_angle;

static int lay_angle_cmp(const void *pa, const void *pb)
{
    const lay_angle *a = pa, *b = pb;
    if (a->ang != b->ang)
        return a->ang < b->ang ? -1 : 1;
    return a->i < b->i ? -1 : a->i > b->i;
}

static uint32_t lay_end_vertex(const lay_seg *s, uint32_t i) { return i & 1 ? s[i >> 1].b : s[i >> 1].a; }

/* Unit direction from end i's point along its segment. */
static void lay_end_dir(const mesh *m, const lay_seg *s, uint32_t i, double d[2])
{
    const double *p = &m->rest[2 * lay_end_vertex(s, i)], *q = &m->rest[2 * lay_end_vertex(s, i ^ 1u)];
    double dx = q[0] - p[0], dy = q[1] - p[1], l = hypot(dx, dy);
    d[0] = l > 0 ? dx / l : 0;
    d[1] = l > 0 ? dy / l : 0;
}

/* Pair the d ends at one point (ends[0..d-1]) into partner[]: the
 * straightest pair first (the most negative cosine; ties to the first). */
static int lay_pair_point(const mesh *m, const lay_seg *s, const uint32_t *ends, size_t d,
                          uint32_t *partner)
{
    if (d < 2)
        return KIRI_OK;
    if (d == 2) {
        partner[ends[0]] = ends[1];
        partner[ends[1]] = ends[0];
        return KIRI_OK;
    }
    if (d > LAYOUT_PAIR_ALL_MAX) {
        lay_angle *a = kiri_malloc(d * sizeof *a);
        if (!a)
            return KIRI_ERR_NOMEM;
        for (size_t k = 0; k < d; k++) {
            double dir[2];
            lay_end_dir(m, s, ends[k], dir);
            a[k].ang = atan2(dir[1], dir[0]);
            a[k].i = ends[k];
        }
        qsort(a, d, sizeof *a, lay_angle_cmp);
        for (size_t k = 0; k + 1 < d; k += 2) {
            partner[a[k].i] = a[k + 1].i;
            partner[a[k + 1].i] = a[k].i;
        }
        kiri_free(a);
        return KIRI_OK;
    }
    double dir[LAYOUT_PAIR_ALL_MAX][2];
    uint8_t used[LAYOUT_PAIR_ALL_MAX] = {0};
    for (size_t k = 0; k < d; k++)
        lay_end_dir(m, s, ends[k], dir[k]);
    for (size_t left = d; left >= 2; left -= 2) {
        size_t bi = 0, bj = 0;
        double best = 2;
        for (size_t i = 0; i < d; i++) {
            if (used[i])
                continue;
            for (size_t j = i + 1; j < d; j++) {
                if (used[j])
                    continue;
                double c = dir[i][0] * dir[j][0] + dir[i][1] * dir[j][1];
                if (c < best) {
                    best = c;
                    bi = i;
                    bj = j;
                }
            }
        }
        used[bi] = used[bj] = 1;
        partner[ends[bi]] = ends[bj];
        partner[ends[bj]] = ends[bi];
    }
    return KIRI_OK;
}

static int lay_push_pt(lay_chains *c, uint32_t v)
{
    if (kiri_grow((void **)&c->pts, &c->cap_pts, c->npts + 1, sizeof *c->pts))
        return KIRI_ERR_NOMEM;
    c->pts[c->npts++] = v;
    return KIRI_OK;
}

/* Open a new chain (its points follow with lay_push_pt). */
static int lay_open_chain(lay_chains *c, int kind)
{
    if (kiri_grow((void **)&c->start, &c->cap_start, c->n + 2, sizeof *c->start) ||
        kiri_grow((void **)&c->closed, &c->cap_closed, c->n + 1, sizeof *c->closed) ||
        kiri_grow((void **)&c->kind, &c->cap_kind, c->n + 1, sizeof *c->kind))
        return KIRI_ERR_NOMEM;
    c->start[c->n] = c->npts;
    c->closed[c->n] = 0;
    c->kind[c->n] = (uint8_t)kind;
    c->n++;
    c->start[c->n] = c->npts;
    return KIRI_OK;
}

/* Follow the chain from end `first` of its segment through partner[],
 * marking the segments seen. */
static int lay_trace(lay_chains *c, const lay_seg *s, const uint32_t *partner, uint8_t *seen,
                     uint32_t first, int kind)
{
    int rc = lay_open_chain(c, kind);
    if (rc)
        return rc;
    uint32_t cur = first;
    seen[cur >> 1] = 1;
    if ((rc = lay_push_pt(c, lay_end_vertex(s, cur))))
        return rc;
    for (;;) {
        uint32_t far = cur ^ 1u;
        uint32_t p = partner[far];
        if (p == first) { /* back at the start: a loop */
            c->closed[c->n - 1] = 1;
            break;
        }
        if ((rc = lay_push_pt(c, lay_end_vertex(s, far))))
            return rc;
        if (p == MESH_NONE || seen[p >> 1])
            break; /* a free end (seen cannot happen with a matching) */
        seen[p >> 1] = 1;
        cur = p;
    }
    c->start[c->n] = c->npts;
    return KIRI_OK;
}

/* Chain the n segments of one kind into c. */
static int lay_chain_kind(const mesh *m, const lay_seg *s, size_t n, int kind, lay_chains *c)
{
    int rc = KIRI_OK;
    size_t ne = 2 * n;
    lay_end *ends = kiri_malloc((ne ? ne : 1) * sizeof *ends);
    uint32_t *partner = kiri_malloc((ne ? ne : 1) * sizeof *partner);
    uint32_t *grp = kiri_malloc((ne ? ne : 1) * sizeof *grp);
    uint8_t *seen = kiri_calloc(n ? n : 1, 1);
    if (!ends || !partner || !grp || !seen) {
        rc = KIRI_ERR_NOMEM;
        goto out;
    }
    for (size_t i = 0; i < ne; i++) {
        const double *p = &m->rest[2 * lay_end_vertex(s, (uint32_t)i)];
        ends[i] = (lay_end){p[0], p[1], (uint32_t)i};
        partner[i] = MESH_NONE;
    }
    qsort(ends, ne, sizeof *ends, lay_end_cmp);
    for (size_t i = 0; i < ne;) {
        size_t j = i;
        while (j < ne && ends[j].x == ends[i].x && ends[j].y == ends[i].y) {
            grp[j - i] = ends[j].i;
            j++;
        }
        if ((rc = lay_pair_point(m, s, grp, j - i, partner)))
            goto out;
        i = j;
    }
    /* Open chains first, each from a free end, then the loops. */
    for (size_t i = 0; i < n; i++) {
        if (seen[i])
            continue;
        uint32_t e0 = (uint32_t)(2 * i);
        if (partner[e0] == MESH_NONE)
            rc = lay_trace(c, s, partner, seen, e0, kind);
        else if (partner[e0 + 1] == MESH_NONE)
            rc = lay_trace(c, s, partner, seen, e0 + 1, kind);
        if (rc)
            goto out;
    }
    for (size_t i = 0; i < n; i++)
        if (!seen[i] && (rc = lay_trace(c, s, partner, seen, (uint32_t)(2 * i), kind)))
            goto out;
out:
    kiri_free(ends);
    kiri_free(partner);
    kiri_free(grp);
    kiri_free(seen);
    return rc;
}

/* ---- the plan ----------------------------------------------------------- */

static int lay_check_options(const mesh_layout_options *o, kiri_error *err)
{
    static const char *const units[] = {"mm", "cm", "in", "pt", "pc", "px"};
    for (int i = 0; i < 6; i++)
        if (o->has_transform && !isfinite(o->transform[i]))
            return kiri_fail(err, KIRI_ERR_RANGE, "layout transform: entry %d is not finite", i + 1);
    if (o->has_transform) {
        const double *t = o->transform;
        double big = fmax(fmax(fabs(t[0]), fabs(t[1])), fmax(fabs(t[2]), fabs(t[3])));
        double det = t[0] * t[3] - t[1] * t[2];
        if (!(fabs(det) > 1e-14 * big * big))
            return kiri_fail(err, KIRI_ERR_INVALID,
                             "layout transform %g %g %g %g %g %g is singular", t[0], t[1], t[2],
                             t[3], t[4], t[5]);
    }
    if (o->has_viewbox) {
        for (int i = 0; i < 4; i++)
            if (!isfinite(o->viewbox[i]))
                return kiri_fail(err, KIRI_ERR_RANGE, "layout viewBox: entry %d is not finite",
                                 i + 1);
        if (!(o->viewbox[2] > 0 && o->viewbox[3] > 0))
            return kiri_fail(err, KIRI_ERR_INVALID, "layout viewBox %g x %g is empty",
                             o->viewbox[2], o->viewbox[3]);
    }
    if (!(isfinite(o->margin) && o->margin >= 0))
        return kiri_fail(err, KIRI_ERR_RANGE, "layout margin %g is not a length >= 0", o->margin);
    if (!(isfinite(o->stroke_width) && o->stroke_width >= 0))
        return kiri_fail(err, KIRI_ERR_RANGE, "layout stroke width %g is not a length >= 0",
                         o->stroke_width);
    if (o->unit && o->unit[0]) {
        for (int i = 0; i < 6; i++)
            if (!strcmp(o->unit, units[i]))
                return KIRI_OK;
        char shown[24];
        snprintf(shown, sizeof shown, "%.16s%s", o->unit, strlen(o->unit) > 16 ? "..." : "");
        return kiri_fail(err, KIRI_ERR_RANGE,
                         "layout unit '%s' is not one of mm, cm, in, pt, pc, px", shown);
    }
    return KIRI_OK;
}

static void lay_plan_free(lay_plan *p) { lay_chains_free(&p->ch); }

static int lay_plan_build(const mesh *m, const mesh_layout_options *opt, lay_plan *p,
                          kiri_error *err)
{
    mesh_layout_options def = mesh_layout_options_default();
    const mesh_layout_options *o = opt ? opt : &def;
    uint32_t *byk[MESH_LAYOUT_KINDS] = {NULL, NULL, NULL};
    size_t cnt[MESH_LAYOUT_KINDS];
    lay_seg *segs = NULL;
    int rc = lay_check_options(o, err);
    memset(p, 0, sizeof *p);
    if (rc)
        return rc;
    if (mesh_n_faces(m) == 0)
        return kiri_fail(err, KIRI_ERR_INVALID, "layout: the mesh has no faces");
    p->m = m;
    memcpy(p->t, o->has_transform ? o->transform : def.transform, sizeof p->t);
    p->unit = o->unit && o->unit[0] ? o->unit : "";

    /* viewBox */
    if (o->has_viewbox) {
        memcpy(p->vb, o->viewbox, sizeof p->vb);
    } else {
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (size_t v = 0; v < m->nv; v++) {
            if (mesh_vertex_deleted(m, (uint32_t)v))
                continue;
            double q[2];
            affine2_apply(p->t, &m->rest[2 * v], q);
            for (int k = 0; k < 2; k++) {
                lo[k] = fmin(lo[k], q[k]);
                hi[k] = fmax(hi[k], q[k]);
            }
        }
        for (int k = 0; k < 2; k++) {
            if (!(hi[k] > lo[k])) {
                lo[k] -= 0.5;
                hi[k] = lo[k] + 1;
            }
            p->vb[k] = lo[k] - o->margin;
            p->vb[2 + k] = hi[k] - lo[k] + 2 * o->margin;
        }
        if (!isfinite(p->vb[2]) || !isfinite(p->vb[3]))
            return kiri_fail(err, KIRI_ERR_RANGE, "layout: the mapped sheet is not finite");
    }
    p->scale = fmax(p->vb[2], p->vb[3]);
    p->stroke = o->stroke_width > 0 ? o->stroke_width : 1e-3 * p->scale;

    if ((rc = lay_classify(m, byk, cnt)))
        goto nomem;
    size_t most = cnt[0] > cnt[1] ? cnt[0] : cnt[1];
    most = most > cnt[2] ? most : cnt[2];
    segs = kiri_malloc((most ? most : 1) * sizeof *segs);
    if (!segs)
        goto nomem;
    for (int k = 0; k < MESH_LAYOUT_KINDS; k++) {
        for (size_t i = 0; i < cnt[k]; i++) {
            uint32_t e = byk[k][i], h = 2 * e;
            if (k == MESH_LAYOUT_OUTLINE && !mesh_he_is_boundary(m, h))
                h ^= 1u; /* along the boundary halfedge */
            segs[i].a = mesh_he_from(m, h);
            segs[i].b = m->he_to[h];
        }
        if ((rc = lay_chain_kind(m, segs, cnt[k], k, &p->ch)))
            goto nomem;
    }

    /* An outline chain that does not close would be refused by an SVG
     * reader that wants outlines closed: it becomes a cut. Stats. */
    for (size_t c = 0; c < p->ch.n; c++) {
        if (p->ch.kind[c] == MESH_LAYOUT_OUTLINE && !p->ch.closed[c]) {
            p->ch.kind[c] = MESH_LAYOUT_CUT;
            p->st.open_outlines++;
        }
        int k = p->ch.kind[c];
        size_t a = p->ch.start[c], b = p->ch.start[c + 1];
        p->st.paths[k]++;
        p->st.closed[k] += p->ch.closed[c];
        for (size_t i = a; i < b; i++) {
            if (i + 1 == b && !p->ch.closed[c])
                break;
            const double *r0 = &m->rest[2 * p->ch.pts[i]];
            const double *r1 = &m->rest[2 * p->ch.pts[i + 1 < b ? i + 1 : a]];
            double q0[2], q1[2];
            affine2_apply(p->t, r0, q0);
            affine2_apply(p->t, r1, q1);
            p->st.segments[k]++;
            p->st.rest_length[k] += hypot(r1[0] - r0[0], r1[1] - r0[1]);
            p->st.length[k] += hypot(q1[0] - q0[0], q1[1] - q0[1]);
        }
    }
    goto out;
nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory making the cut layout");
    lay_plan_free(p);
out:
    for (int k = 0; k < MESH_LAYOUT_KINDS; k++)
        kiri_free(byk[k]);
    kiri_free(segs);
    return rc;
}

/* ---- printing ----------------------------------------------------------- */

static void lay_fmt(char *buf, size_t size, double v, double scale)
{
    if (fabs(v) < 1e-12 * scale || v == 0)
        v = 0;
    snprintf(buf, size, "%.12g", v == 0 ? 0.0 : v);
}

static const char *const lay_names[MESH_LAYOUT_KINDS] = {"fold", "cut", "outline"};
static const char *const lay_groups[MESH_LAYOUT_KINDS] = {"folds", "cuts", "outline"};
static const char *const lay_colors[MESH_LAYOUT_KINDS] = {"#0000ff", "#000000", "#ff0000"};

static int lay_print(FILE *f, const lay_plan *p)
{
    char a[4][40];
    const mesh *m = p->m;
    for (int i = 0; i < 4; i++)
        lay_fmt(a[i], sizeof a[i], p->vb[i], p->scale);
    if (fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                   "<!-- kiri cut layout: %zu fold, %zu cut, %zu outline paths -->\n",
                p->st.paths[MESH_LAYOUT_FOLD], p->st.paths[MESH_LAYOUT_CUT],
                p->st.paths[MESH_LAYOUT_OUTLINE]) < 0)
        return -1;
    if (fprintf(f,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%s%s\" height=\"%s%s\" "
                "viewBox=\"%s %s %s %s\">\n",
                a[2], p->unit, a[3], p->unit, a[0], a[1], a[2], a[3]) < 0)
        return -1;
    char sw[40], dash[2][40];
    lay_fmt(sw, sizeof sw, p->stroke, p->scale);
    lay_fmt(dash[0], sizeof dash[0], 0.01 * p->scale, p->scale);
    lay_fmt(dash[1], sizeof dash[1], 0.005 * p->scale, p->scale);
    for (int k = 0; k < MESH_LAYOUT_KINDS; k++) {
        if (!p->st.paths[k])
            continue;
        if (fprintf(f, "<g id=\"%s\">\n", lay_groups[k]) < 0)
            return -1;
        for (size_t c = 0; c < p->ch.n; c++) {
            if (p->ch.kind[c] != k)
                continue;
            if (fprintf(f, "<path data-kiri=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"%s\"",
                        lay_names[k], lay_colors[k], sw) < 0)
                return -1;
            if (k == MESH_LAYOUT_FOLD &&
                fprintf(f, " stroke-dasharray=\"%s %s\"", dash[0], dash[1]) < 0)
                return -1;
            if (fputs(" d=\"", f) == EOF)
                return -1;
            for (size_t i = p->ch.start[c]; i < p->ch.start[c + 1]; i++) {
                double q[2];
                char x[40], y[40];
                affine2_apply(p->t, &m->rest[2 * p->ch.pts[i]], q);
                lay_fmt(x, sizeof x, q[0], p->scale);
                lay_fmt(y, sizeof y, q[1], p->scale);
                const char *lead = i == p->ch.start[c] ? "M " : i == p->ch.start[c] + 1 ? " L " : " ";
                if (fprintf(f, "%s%s %s", lead, x, y) < 0)
                    return -1;
            }
            if (fputs(p->ch.closed[c] ? " Z\"/>\n" : "\"/>\n", f) == EOF)
                return -1;
        }
        if (fputs("</g>\n", f) == EOF)
            return -1;
    }
    if (fputs("</svg>\n", f) == EOF)
        return -1;
    return 0;
}

static int lay_print_cb(FILE *f, const char *name, void *data, kiri_error *err)
{
    if (lay_print(f, data) < 0 || fflush(f) == EOF || ferror(f))
        return kiri_error_set(err, KIRI_ERR_IO, name, 0, 0, "cannot write: %s", strerror(errno));
    return KIRI_OK;
}

int mesh_layout_write_stream(const mesh *m, FILE *f, const char *name,
                             const mesh_layout_options *opt, mesh_layout_stats *st,
                             kiri_error *err)
{
    kiri_error_clear(err);
    lay_plan p;
    int rc = lay_plan_build(m, opt, &p, err);
    if (rc)
        return rc;
    rc = lay_print_cb(f, name ? name : "<stream>", &p, err);
    if (!rc && st)
        *st = p.st;
    lay_plan_free(&p);
    return rc;
}

int mesh_layout_write(const mesh *m, const char *path, const mesh_layout_options *opt,
                      mesh_layout_stats *st, kiri_error *err)
{
    kiri_error_clear(err);
    lay_plan p;
    int rc = lay_plan_build(m, opt, &p, err);
    if (rc) {
        if (err && !err->file[0])
            snprintf(err->file, sizeof err->file, "%s", path);
        return rc;
    }
    rc = kiri_write_atomic(path, lay_print_cb, &p, err);
    if (!rc && st)
        *st = p.st;
    lay_plan_free(&p);
    return rc;
}
