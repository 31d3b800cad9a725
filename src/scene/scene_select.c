/* scene_select.c - selectors (`on:`, glue sides) read into a small tree:
 * words, keyed leaves, several keys intersected, any: and not: combined. */
#include "scene/scene_int.h"

#include "base/alloc.h"

#include <limits.h>
#include <string.h>

static const char *const sel_words[] = {"all", "boundary", "interior", "creases"};
static const scene_sel_kind sel_word_kind[] = {SCENE_SEL_ALL, SCENE_SEL_BOUNDARY,
                                               SCENE_SEL_INTERIOR, SCENE_SEL_CREASES};

/* The keys of a selector map; radius and id qualify near and pattern. */
enum { K_SIDE, K_NEAR, K_INSIDE, K_POLYGON, K_PATTERN, K_COMPONENT, K_MESH, K_ANY, K_NOT,
       K_RADIUS, K_ID, K_COUNT };
static const char *const sel_keys[K_COUNT] = {"side",      "near", "inside", "polygon",
                                              "pattern",   "component", "mesh", "any",
                                              "not",       "radius", "id"};
#define K_PRIMARY K_RADIUS

static const char *const side_words[] = {"left", "right", "bottom", "top"};
static const char *const pattern_words[] = {"fix", "handle"};

static const char *mesh_name_at(const void *list, size_t i)
{
    return ((const scene_desc *)list)->meshes[i].name;
}

size_t scene_mesh_index(const scene_desc *d, const char *name)
{
    for (size_t i = 0; i < d->nmeshes; i++)
        if (d->meshes[i].name && !strcmp(d->meshes[i].name, name))
            return i;
    return (size_t)-1;
}

void scene_sel_free(scene_sel *s)
{
    if (!s)
        return;
    switch (s->kind) {
    case SCENE_SEL_POLYGON: kiri_free(s->u.polygon.uv); break;
    case SCENE_SEL_PATTERN: kiri_free(s->u.pattern.id); break;
    case SCENE_SEL_AND:
    case SCENE_SEL_ANY:
    case SCENE_SEL_NOT:
        for (size_t i = 0; s->u.list.kids && i < s->u.list.n; i++)
            scene_sel_free(&s->u.list.kids[i]);
        kiri_free(s->u.list.kids);
        break;
    default: break;
    }
    memset(s, 0, sizeof *s);
}

static int sel_kids(scene_ctx *c, scene_sel *out, scene_sel_kind kind, size_t n)
{
    out->kind = kind;
    out->u.list.kids = kiri_calloc(n, sizeof *out->u.list.kids);
    if (!out->u.list.kids)
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    out->u.list.n = n;
    return KIRI_OK;
}

/* One primary key k of a selector map into out. */
static int sel_key(scene_ctx *c, int k, yaml_node_t *key, yaml_node_t *val, yaml_node_t **vals,
                   size_t base, int depth, scene_sel *out)
{
    int st = KIRI_OK, w;
    out->loc = scene_loc_of(key);
    switch (k) {
    case K_SIDE:
        if ((st = scene_word(c, val, side_words, 4, "side", &w)))
            return st;
        out->kind = SCENE_SEL_SIDE;
        out->u.side = (scene_side)w;
        return KIRI_OK;
    case K_NEAR: {
        double uv[2], r;
        if ((st = scene_numbers(c, val, 2, uv)))
            return st;
        if (!vals[K_RADIUS])
            return scene_fail(c, key, KIRI_ERR_PARSE, "near needs a radius: {near: [u, v], radius: r}");
        scene_path_pop(c, base);
        scene_path_key(c, "radius");
        if ((st = scene_number(c, vals[K_RADIUS], &r)))
            return st;
        if (!(r > 0))
            return scene_fail(c, vals[K_RADIUS], KIRI_ERR_RANGE, "must be > 0, got %g", r);
        out->kind = SCENE_SEL_NEAR;
        out->u.near.u = uv[0];
        out->u.near.v = uv[1];
        out->u.near.radius = r;
        return KIRI_OK;
    }
    case K_INSIDE: {
        double b[4];
        if ((st = scene_numbers(c, val, 4, b)))
            return st;
        if (b[0] > b[2] || b[1] > b[3])
            return scene_fail(c, val, KIRI_ERR_RANGE,
                              "expected [u0, v0, u1, v1] with u0 <= u1 and v0 <= v1");
        out->kind = SCENE_SEL_INSIDE;
        memcpy(out->u.box, b, sizeof b);
        return KIRI_OK;
    }
    case K_POLYGON: {
        size_t n;
        if ((st = scene_list(c, val, 3, &n)))
            return st;
        out->kind = SCENE_SEL_POLYGON;
        out->u.polygon.uv = kiri_calloc(n, 2 * sizeof(double));
        if (!out->u.polygon.uv)
            return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
        out->u.polygon.npts = n;
        for (size_t i = 0; i < n; i++) {
            yaml_node_t *it = scene_item(c, val, i);
            if (!it)
                return c->err->status;
            size_t mark = scene_path_index(c, i);
            if ((st = scene_numbers(c, it, 2, out->u.polygon.uv + 2 * i)))
                return st;
            scene_path_pop(c, mark);
        }
        return KIRI_OK;
    }
    case K_PATTERN: {
        if ((st = scene_word(c, val, pattern_words, 2, "pattern mode", &w)))
            return st;
        out->kind = SCENE_SEL_PATTERN;
        out->u.pattern.mode = w ? SVG_MODE_HANDLE : SVG_MODE_FIX;
        if (vals[K_ID]) {
            const char *id;
            scene_path_pop(c, base);
            scene_path_key(c, "id");
            if ((st = scene_string(c, vals[K_ID], &id)))
                return st;
            if (!(out->u.pattern.id = scene_strdup(c, id)))
                return KIRI_ERR_NOMEM;
        }
        return KIRI_OK;
    }
    case K_COMPONENT:
        if ((st = scene_integer(c, val, 0, LONG_MAX, &out->u.component)))
            return st;
        out->kind = SCENE_SEL_COMPONENT;
        return KIRI_OK;
    case K_MESH: {
        const char *name;
        if ((st = scene_string(c, val, &name)))
            return st;
        size_t i = scene_mesh_index(c->desc, name);
        if (i == (size_t)-1) {
            char hint[96];
            scene_suggest_text(name, mesh_name_at, c->desc, c->desc->nmeshes, hint, sizeof hint);
            return scene_fail(c, val, KIRI_ERR_PARSE, "no mesh is called '%s'%s", name, hint);
        }
        out->kind = SCENE_SEL_MESH;
        out->u.mesh = i;
        return KIRI_OK;
    }
    case K_ANY: {
        size_t n;
        if ((st = scene_list(c, val, 1, &n)) || (st = sel_kids(c, out, SCENE_SEL_ANY, n)))
            return st;
        for (size_t i = 0; i < n; i++) {
            yaml_node_t *it = scene_item(c, val, i);
            if (!it)
                return c->err->status;
            size_t mark = scene_path_index(c, i);
            if ((st = scene_sel_parse(c, it, depth + 1, &out->u.list.kids[i])))
                return st;
            scene_path_pop(c, mark);
        }
        return KIRI_OK;
    }
    case K_NOT:
        if ((st = sel_kids(c, out, SCENE_SEL_NOT, 1)))
            return st;
        return scene_sel_parse(c, val, depth + 1, &out->u.list.kids[0]);
    }
    return st;
}

static int sel_map(scene_ctx *c, yaml_node_t *n, int depth, scene_sel *out)
{
    yaml_node_t *keys[K_COUNT], *vals[K_COUNT];
    int st = scene_map(c, n, sel_keys, K_COUNT, keys, vals);
    if (st)
        return st;
    if (keys[K_RADIUS] && !keys[K_NEAR])
        return scene_fail(c, keys[K_RADIUS], KIRI_ERR_PARSE, "radius goes with near: {near: [u, v], radius: r}");
    if (keys[K_ID] && !keys[K_PATTERN])
        return scene_fail(c, keys[K_ID], KIRI_ERR_PARSE, "id goes with pattern: {pattern: fix, id: NAME}");
    size_t nprim = 0;
    for (int k = 0; k < K_PRIMARY; k++)
        nprim += keys[k] != NULL;
    if (nprim == 0)
        return scene_fail(c, n, KIRI_ERR_PARSE, "an empty selector: give all, boundary, interior, creases or a key (side, near, inside, polygon, pattern, component, mesh, any, not)");
    scene_sel *dst = out;
    if (nprim > 1) {
        if ((st = sel_kids(c, out, SCENE_SEL_AND, nprim)))
            return st;
        out->loc = scene_loc_of(n);
        dst = out->u.list.kids;
    }
    for (int k = 0; k < K_PRIMARY; k++) {
        if (!keys[k])
            continue;
        size_t mark = scene_path_key(c, sel_keys[k]);
        if ((st = sel_key(c, k, keys[k], vals[k], vals, mark, depth, dst++)))
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

int scene_sel_parse(scene_ctx *c, yaml_node_t *n, int depth, scene_sel *out)
{
    int st;
    memset(out, 0, sizeof *out);
    out->loc = scene_loc_of(n);
    if (depth > SCENE_MAX_DEPTH)
        return scene_fail(c, n, KIRI_ERR_RANGE, "selectors nest more than %d deep", SCENE_MAX_DEPTH);
    if (n->type == YAML_SCALAR_NODE) {
        int w;
        if ((st = scene_word(c, n, sel_words, 4, "selector", &w)))
            return st;
        out->kind = sel_word_kind[w];
        return KIRI_OK;
    }
    if (n->type == YAML_SEQUENCE_NODE)
        return scene_fail(c, n, KIRI_ERR_PARSE,
                          "expected a selector (a word or a map), got a list; {any: [...]} joins several");
    st = sel_map(c, n, depth, out);
    if (st)
        scene_sel_free(out);
    return st;
}
