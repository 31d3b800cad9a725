/* pipe_select.c - a scene's selectors evaluated on the sheet: masks over
 * vertices, edges and faces, combined element by element (pipeline.h). */
#include "pipeline/pipe_int.h"

#include "base/affine2.h"
#include "base/alloc.h"

#include <math.h>
#include <string.h>

int pipe_masks_alloc(pipe_masks *mk, const mesh *m, kiri_error *err)
{
    mk->nv = m->nv, mk->ne = m->nh / 2, mk->nf = m->nf;
    mk->v = kiri_calloc(mk->nv ? mk->nv : 1, 1);
    mk->e = kiri_calloc(mk->ne ? mk->ne : 1, 1);
    mk->f = kiri_calloc(mk->nf ? mk->nf : 1, 1);
    if (!mk->v || !mk->e || !mk->f) {
        pipe_masks_free(mk);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory selecting");
    }
    return KIRI_OK;
}

void pipe_masks_free(pipe_masks *mk)
{
    if (!mk)
        return;
    kiri_free(mk->v);
    kiri_free(mk->e);
    kiri_free(mk->f);
    memset(mk, 0, sizeof *mk);
}

typedef struct sel_ctx {
    const pipe_built *s;
    const mesh *m;
    const scene_desc *d;
    double tol; /* for sides: 1e-9 of the sheet's size */
    uint32_t *comp; /* components, numbered by lowest vertex (lazily) */
    long scope;     /* >= 0: inside a map with mesh: NAME, sides are that mesh's */
} sel_ctx;

/* Edges with both ends picked, faces with every corner picked. */
static void derive(const mesh *m, pipe_masks *mk)
{
    for (uint32_t e = 0; e < mk->ne; e++)
        mk->e[e] = !mesh_edge_deleted(m, e) && mk->v[m->he_to[2 * e]] && mk->v[m->he_to[2 * e + 1]];
    for (uint32_t f = 0; f < mk->nf; f++) {
        unsigned char in = !mesh_face_deleted(m, f);
        if (in)
            MESH_FOR_FACE_HE(m, f, h) in = in && mk->v[m->he_to[h]];
        mk->f[f] = in;
    }
}

/* Even-odd: is p inside the polygon of n points uv? */
static int point_in_polygon(const double *uv, size_t n, const double *p)
{
    int in = 0;
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
        double xi = uv[2 * i], yi = uv[2 * i + 1], xj = uv[2 * j], yj = uv[2 * j + 1];
        if ((yi > p[1]) != (yj > p[1]) && p[0] < (xj - xi) * (p[1] - yi) / (yj - yi) + xi)
            in = !in;
    }
    return in;
}

/* Vertex v in the shapes of mode md with id (any element when id is NULL)? */
static int in_pattern(const sel_ctx *c, uint32_t v, svg_mode md, const char *id)
{
    const mesh *m = c->m;
    if (!id) {
        uint32_t flag = md == SVG_MODE_FIX ? MESH_VF_FIXED : MESH_VF_HANDLE;
        return (m->vflags[v] & flag) != 0;
    }
    for (size_t k = 0; k < c->s->npats; k++) {
        const pipe_pattern *pp = &c->s->pats[k];
        if (!(c->s->vbits[v] >> pp->mesh & 1) || !pp->doc)
            continue;
        /* the vertex in the drawing's user units */
        double inv[6], q[2];
        if (affine2_invert(pp->t, inv))
            continue;
        affine2_apply(inv, &m->rest[2 * (size_t)v], q);
        const svg_doc *doc = pp->doc;
        for (size_t a = 0; a < doc->nshapes;) {
            /* the shapes of one element together, even-odd (a hole is a subpath) */
            const svg_shape *sh = &doc->shapes[a];
            int want = sh->mode == md && sh->id && !strcmp(sh->id, id), in = 0;
            size_t b = a;
            for (; b < doc->nshapes && doc->shapes[b].elem == sh->elem; b++)
                if (want)
                    in ^= point_in_polygon(doc->shapes[b].pts, doc->shapes[b].npts, q);
            if (in)
                return 1;
            a = b;
        }
    }
    return 0;
}

static int component_of(sel_ctx *c, uint32_t v, long want, kiri_error *err, int *out)
{
    if (!c->comp) {
        const mesh *m = c->m;
        c->comp = kiri_malloc((m->nv ? m->nv : 1) * sizeof *c->comp);
        uint32_t *renum = kiri_malloc((m->nv ? m->nv : 1) * sizeof *renum);
        if (!c->comp || !renum) {
            kiri_free(renum);
            return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory selecting");
        }
        mesh_components(m, c->comp);
        /* number them by their lowest vertex */
        for (uint32_t k = 0; k < m->nv; k++)
            renum[k] = MESH_NONE;
        uint32_t next = 0;
        for (uint32_t k = 0; k < m->nv; k++)
            if (c->comp[k] != MESH_NONE) {
                if (renum[c->comp[k]] == MESH_NONE)
                    renum[c->comp[k]] = next++;
                c->comp[k] = renum[c->comp[k]];
            }
        kiri_free(renum);
    }
    *out = c->comp[v] != MESH_NONE && (long)c->comp[v] == want;
    return KIRI_OK;
}

/* A leaf that picks vertices: its test on live vertex v. */
static int vertex_leaf(sel_ctx *c, const scene_sel *sel, uint32_t v, int *in, kiri_error *err)
{
    const double *p = &c->m->rest[2 * (size_t)v];
    switch (sel->kind) {
    case SCENE_SEL_SIDE: {
        *in = 0;
        for (size_t i = 0; i < c->s->nm && !*in; i++) {
            if (!(c->s->vbits[v] >> i & 1) || (c->scope >= 0 && (long)i != c->scope))
                continue;
            const double *b = c->s->mbox[i];
            switch (sel->u.side) {
            case SCENE_SIDE_LEFT: *in = fabs(p[0] - b[0]) <= c->tol; break;
            case SCENE_SIDE_RIGHT: *in = fabs(p[0] - b[2]) <= c->tol; break;
            case SCENE_SIDE_BOTTOM: *in = fabs(p[1] - b[1]) <= c->tol; break;
            case SCENE_SIDE_TOP: *in = fabs(p[1] - b[3]) <= c->tol; break;
            }
        }
        return KIRI_OK;
    }
    case SCENE_SEL_NEAR:
        *in = hypot(p[0] - sel->u.near.u, p[1] - sel->u.near.v) <= sel->u.near.radius;
        return KIRI_OK;
    case SCENE_SEL_INSIDE:
        *in = p[0] >= sel->u.box[0] && p[0] <= sel->u.box[2] && p[1] >= sel->u.box[1] &&
              p[1] <= sel->u.box[3];
        return KIRI_OK;
    case SCENE_SEL_POLYGON:
        *in = point_in_polygon(sel->u.polygon.uv, sel->u.polygon.npts, p);
        return KIRI_OK;
    case SCENE_SEL_PATTERN:
        *in = in_pattern(c, v, sel->u.pattern.mode, sel->u.pattern.id);
        return KIRI_OK;
    case SCENE_SEL_COMPONENT: return component_of(c, v, sel->u.component, err, in);
    case SCENE_SEL_MESH: *in = (c->s->vbits[v] >> sel->u.mesh & 1) != 0; return KIRI_OK;
    default: return kiri_fail(err, KIRI_ERR_INVALID, "not a vertex selector");
    }
}

static int eval(sel_ctx *c, const scene_sel *sel, pipe_masks *mk, kiri_error *err);
static int eval_list_kids(sel_ctx *c, const scene_sel *sel, pipe_masks *mk, kiri_error *err);

/* Combine the kids of AND / ANY into mk. */
static int eval_list(sel_ctx *c, const scene_sel *sel, pipe_masks *mk, kiri_error *err)
{
    /* {mesh: a, side: right} means a's right side, even where a vertex
     * glued onto a also lies on another mesh's right side */
    long outer = c->scope;
    if (sel->kind == SCENE_SEL_AND)
        for (size_t k = 0; k < sel->u.list.n; k++)
            if (sel->u.list.kids[k].kind == SCENE_SEL_MESH)
                c->scope = (long)sel->u.list.kids[k].u.mesh;
    int rc = eval_list_kids(c, sel, mk, err);
    c->scope = outer;
    return rc;
}

static int eval_list_kids(sel_ctx *c, const scene_sel *sel, pipe_masks *mk, kiri_error *err)
{
    int rc = eval(c, &sel->u.list.kids[0], mk, err);
    for (size_t k = 1; k < sel->u.list.n && !rc; k++) {
        pipe_masks t = {0};
        if ((rc = pipe_masks_alloc(&t, c->m, err)) || (rc = eval(c, &sel->u.list.kids[k], &t, err))) {
            pipe_masks_free(&t);
            break;
        }
        int all = sel->kind == SCENE_SEL_AND;
        for (size_t i = 0; i < mk->nv; i++)
            mk->v[i] = all ? mk->v[i] && t.v[i] : mk->v[i] || t.v[i];
        for (size_t i = 0; i < mk->ne; i++)
            mk->e[i] = all ? mk->e[i] && t.e[i] : mk->e[i] || t.e[i];
        for (size_t i = 0; i < mk->nf; i++)
            mk->f[i] = all ? mk->f[i] && t.f[i] : mk->f[i] || t.f[i];
        pipe_masks_free(&t);
    }
    return rc;
}

static int eval(sel_ctx *c, const scene_sel *sel, pipe_masks *mk, kiri_error *err)
{
    const mesh *m = c->m;
    switch (sel->kind) {
    case SCENE_SEL_ALL:
        for (uint32_t v = 0; v < mk->nv; v++)
            mk->v[v] = !mesh_vertex_deleted(m, v);
        derive(m, mk);
        return KIRI_OK;
    case SCENE_SEL_BOUNDARY:
    case SCENE_SEL_INTERIOR: {
        int want = sel->kind == SCENE_SEL_BOUNDARY;
        for (uint32_t v = 0; v < mk->nv; v++)
            mk->v[v] = !mesh_vertex_deleted(m, v) && mesh_vertex_is_boundary(m, v) == want;
        for (uint32_t e = 0; e < mk->ne; e++)
            mk->e[e] = !mesh_edge_deleted(m, e) && mesh_edge_is_boundary(m, e) == want;
        for (uint32_t f = 0; f < mk->nf; f++) {
            int b = 0;
            if (mesh_face_deleted(m, f)) {
                mk->f[f] = 0;
                continue;
            }
            MESH_FOR_FACE_HE(m, f, h) b = b || mesh_he_is_boundary(m, h ^ 1u);
            mk->f[f] = b == want;
        }
        return KIRI_OK;
    }
    case SCENE_SEL_CREASES:
        memset(mk->v, 0, mk->nv);
        memset(mk->f, 0, mk->nf);
        for (uint32_t e = 0; e < mk->ne; e++) {
            mk->e[e] = !mesh_edge_deleted(m, e) && (m->eflags[e] & MESH_EF_CREASE);
            if (mk->e[e])
                mk->v[m->he_to[2 * e]] = mk->v[m->he_to[2 * e + 1]] = 1;
        }
        return KIRI_OK;
    case SCENE_SEL_AND:
    case SCENE_SEL_ANY: return eval_list(c, sel, mk, err);
    case SCENE_SEL_NOT: {
        int rc = eval(c, &sel->u.list.kids[0], mk, err);
        if (rc)
            return rc;
        for (uint32_t v = 0; v < mk->nv; v++)
            mk->v[v] = !mesh_vertex_deleted(m, v) && !mk->v[v];
        for (uint32_t e = 0; e < mk->ne; e++)
            mk->e[e] = !mesh_edge_deleted(m, e) && !mk->e[e];
        for (uint32_t f = 0; f < mk->nf; f++)
            mk->f[f] = !mesh_face_deleted(m, f) && !mk->f[f];
        return KIRI_OK;
    }
    default:
        for (uint32_t v = 0; v < mk->nv; v++) {
            int in = 0;
            if (!mesh_vertex_deleted(m, v)) {
                int rc = vertex_leaf(c, sel, v, &in, err);
                if (rc)
                    return rc;
            }
            mk->v[v] = (unsigned char)in;
        }
        derive(m, mk);
        return KIRI_OK;
    }
}

int pipe_select(const pipe_built *s, const scene_desc *d, const scene_sel *sel, pipe_masks *mk,
                kiri_error *err)
{
    kiri_error_clear(err);
    double lo[2], hi[2];
    mesh_rest_bbox(&s->m, lo, hi);
    double size = hypot(hi[0] - lo[0], hi[1] - lo[1]);
    sel_ctx c = {s, &s->m, d, 1e-9 * (size > 0 ? size : 1), NULL, -1};
    int rc = pipe_masks_alloc(mk, &s->m, err);
    if (!rc)
        rc = eval(&c, sel, mk, err);
    kiri_free(c.comp);
    if (rc)
        pipe_masks_free(mk);
    return rc;
}
