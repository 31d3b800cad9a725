/* scene_mesh.c - the meshes: section of a scene: where each sheet comes from
 * (a generator's words or an OBJ file), how it is placed, and its patterns. */
#include "scene/scene_int.h"

#include "base/alloc.h"
#include "mesh/mesh_gen.h"

#include <stdio.h>
#include <string.h>

enum { M_NAME, M_GENERATE, M_OBJ, M_SIZE, M_SUBDIVIDE, M_PLACE, M_PATTERNS, M_COUNT };
static const char *const mesh_keys[M_COUNT] = {"name", "generate", "obj", "size",
                                               "subdivide", "place", "patterns"};

enum { P_FILE, P_MODE, P_FIT, P_COLORS, P_COUNT };
static const char *const pattern_keys[P_COUNT] = {"file", "mode", "fit", "colors"};

enum { PL_TRANSLATE, PL_ROTATE, PL_SCALE, PL_COUNT };
static const char *const place_keys[PL_COUNT] = {"translate", "rotate", "scale"};

static const char *const mode_words[] = {"cut", "clamp", "fold", "fix", "handle", "outline", "ignore"};

void scene_mesh_free(scene_mesh *m)
{
    kiri_free(m->name);
    kiri_free(m->obj);
    for (size_t i = 0; m->patterns && i < m->npatterns; i++)
        kiri_free(m->patterns[i].file);
    kiri_free(m->patterns);
    memset(m, 0, sizeof *m);
}

static const char *gen_name_at(const void *list, size_t i)
{
    return ((const mesh_gen_info *)list)[i].name;
}

/* A pattern's mode word into an svg_mode. */
static int read_mode(scene_ctx *c, yaml_node_t *n, svg_mode *out)
{
    int w, st = scene_word(c, n, mode_words, sizeof mode_words / sizeof *mode_words, "mode", &w);
    if (!st)
        svg_mode_from_name(mode_words[w], out);
    return st;
}

static int read_generate(scene_ctx *c, yaml_node_t *n, scene_mesh *m)
{
    size_t len;
    int st = scene_list(c, n, 1, &len);
    if (st)
        return st;
    yaml_node_t *kind = scene_item(c, n, 0);
    if (!kind)
        return c->err->status;
    size_t mark = scene_path_index(c, 0), ngen;
    const mesh_gen_info *table = mesh_gen_table(&ngen);
    const char *word = scene_scalar(kind);
    if (!word || !word[0]) {
        char got[64];
        scene_describe(kind, got, sizeof got);
        return scene_fail(c, kind, KIRI_ERR_PARSE, "expected a mesh kind (quad, hex, ...), got %s",
                          got);
    }
    const mesh_gen_info *g = mesh_gen_find(word);
    if (!g) {
        char hint[96];
        scene_suggest_text(word, gen_name_at, table, ngen, hint, sizeof hint);
        return scene_fail(c, kind, KIRI_ERR_PARSE, "unknown mesh kind '%s'%s", word, hint);
    }
    scene_path_pop(c, mark);
    if (len - 1 != g->nparams || g->nparams > SCENE_MAX_GEN_PARAMS)
        return scene_fail(c, n, KIRI_ERR_PARSE, "%s takes %zu number%s (%s), got %zu", g->name,
                          g->nparams, g->nparams == 1 ? "" : "s", g->params, len - 1);
    for (size_t i = 0; i < g->nparams; i++) {
        yaml_node_t *it = scene_item(c, n, i + 1);
        if (!it)
            return c->err->status;
        mark = scene_path_index(c, i + 1);
        if ((st = scene_integer(c, it, 0, MESH_GEN_MAX_PARAM, &m->gen_params[i])))
            return st;
        scene_path_pop(c, mark);
    }
    m->source = SCENE_SRC_GENERATE;
    m->gen_kind = g->name;
    m->gen_nparams = g->nparams;
    return KIRI_OK;
}

static int read_place(scene_ctx *c, yaml_node_t *n, scene_mesh *m)
{
    yaml_node_t *keys[PL_COUNT], *vals[PL_COUNT];
    int st = scene_map(c, n, place_keys, PL_COUNT, keys, vals);
    for (int k = 0; !st && k < PL_COUNT; k++) {
        if (!vals[k])
            continue;
        size_t mark = scene_path_key(c, place_keys[k]);
        if (k == PL_TRANSLATE)
            st = scene_numbers(c, vals[k], 3, m->translate);
        else if (k == PL_ROTATE)
            st = scene_numbers(c, vals[k], 3, m->rotate);
        else
            st = scene_positive(c, vals[k], &m->scale);
        if (!st)
            scene_path_pop(c, mark);
    }
    return st;
}

static int read_colors(scene_ctx *c, yaml_node_t *n, scene_pattern *p)
{
    if (n->type != YAML_MAPPING_NODE) {
        char got[64];
        scene_describe(n, got, sizeof got);
        return scene_fail(c, n, KIRI_ERR_PARSE, "expected a map {COLOR: MODE}, got %s", got);
    }
    size_t np = (size_t)(n->data.mapping.pairs.top - n->data.mapping.pairs.start);
    for (size_t i = 0; i < np; i++) {
        yaml_node_t *key, *val;
        int st = scene_pair(c, n, i, &key, &val);
        if (st)
            return st;
        const char *s = scene_scalar(key);
        uint32_t rgb;
        if (svg_parse_color(s, &rgb) != SVG_PAINT_COLOR)
            return scene_fail(c, key, KIRI_ERR_PARSE,
                              "'%s' is not a colour (#rrggbb, #rgb, rgb(r,g,b) or a CSS name)", s);
        if (p->ncolors == SVG_MAX_COLOR_RULES)
            return scene_fail(c, key, KIRI_ERR_RANGE, "at most %d colours", SVG_MAX_COLOR_RULES);
        size_t mark = scene_path_key(c, s);
        svg_mode mode;
        if ((st = read_mode(c, val, &mode)))
            return st;
        scene_path_pop(c, mark);
        p->colors[p->ncolors].rgb = rgb;
        p->colors[p->ncolors].mode = mode;
        p->ncolors++;
    }
    return KIRI_OK;
}

static int read_pattern(scene_ctx *c, yaml_node_t *n, scene_pattern *p)
{
    yaml_node_t *keys[P_COUNT], *vals[P_COUNT];
    int st = scene_map(c, n, pattern_keys, P_COUNT, keys, vals);
    if (st)
        return st;
    p->mode = SVG_MODE_CUT;
    p->loc = scene_loc_of(n);
    if (!vals[P_FILE])
        return scene_fail(c, n, KIRI_ERR_PARSE, "missing file: the SVG drawing of the pattern");
    for (int k = 0; k < P_COUNT; k++) {
        if (!vals[k])
            continue;
        size_t mark = scene_path_key(c, pattern_keys[k]);
        switch (k) {
        case P_FILE:
            p->loc = scene_loc_of(keys[k]);
            st = scene_resolve(c, keys[k], vals[k], 1, &p->file);
            break;
        case P_MODE: st = read_mode(c, vals[k], &p->mode); break;
        case P_FIT:
            st = scene_numbers(c, vals[k], 4, p->fit);
            if (!st && !(p->fit[0] < p->fit[2] && p->fit[1] < p->fit[3]))
                st = scene_fail(c, vals[k], KIRI_ERR_RANGE,
                                "expected [u0, v0, u1, v1] with u0 < u1 and v0 < v1");
            p->has_fit = !st;
            break;
        case P_COLORS: st = read_colors(c, vals[k], p); break;
        }
        if (st)
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

static int read_mesh(scene_ctx *c, yaml_node_t *n, size_t index, scene_mesh *m)
{
    yaml_node_t *keys[M_COUNT], *vals[M_COUNT];
    int st = scene_map(c, n, mesh_keys, M_COUNT, keys, vals);
    if (st)
        return st;
    m->loc = scene_loc_of(n);
    m->scale = 1;
    if (!vals[M_GENERATE] && !vals[M_OBJ])
        return scene_fail(c, n, KIRI_ERR_PARSE,
                          "missing generate or obj: where the mesh comes from");
    if (vals[M_GENERATE] && vals[M_OBJ])
        return scene_fail(c, keys[M_OBJ], KIRI_ERR_PARSE, "give generate or obj, not both");
    for (int k = 0; k < M_COUNT; k++) {
        if (!vals[k])
            continue;
        size_t mark = scene_path_key(c, mesh_keys[k]);
        yaml_node_t *v = vals[k];
        switch (k) {
        case M_NAME: {
            const char *s;
            if (!(st = scene_string(c, v, &s)) && !(m->name = scene_strdup(c, s)))
                st = KIRI_ERR_NOMEM;
            break;
        }
        case M_GENERATE: st = read_generate(c, v, m); break;
        case M_OBJ:
            m->source = SCENE_SRC_OBJ;
            st = scene_resolve(c, keys[k], v, 1, &m->obj);
            break;
        case M_SIZE:
            st = scene_numbers(c, v, 2, m->size);
            for (int i = 0; !st && i < 2; i++)
                if (!(m->size[i] > 0))
                    st = scene_fail(c, v, KIRI_ERR_RANGE, "a size must be > 0, got [%g, %g]",
                                    m->size[0], m->size[1]);
            m->has_size = !st;
            break;
        case M_SUBDIVIDE: st = scene_integer(c, v, 0, SCENE_MAX_SUBDIVIDE, &m->subdivide); break;
        case M_PLACE: st = read_place(c, v, m); break;
        case M_PATTERNS: {
            size_t np;
            if ((st = scene_list(c, v, 0, &np)) || !np)
                break;
            if (!(m->patterns = kiri_calloc(np, sizeof *m->patterns))) {
                st = kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
                break;
            }
            m->npatterns = np;
            for (size_t i = 0; !st && i < np; i++) {
                yaml_node_t *it = scene_item(c, v, i);
                if (!it)
                    return c->err->status;
                size_t mi = scene_path_index(c, i);
                if (!(st = read_pattern(c, it, &m->patterns[i])))
                    scene_path_pop(c, mi);
            }
            break;
        }
        }
        if (st)
            return st;
        scene_path_pop(c, mark);
    }
    if (!m->name) {
        char def[32];
        snprintf(def, sizeof def, "mesh%zu", index);
        if (!(m->name = scene_strdup(c, def)))
            return KIRI_ERR_NOMEM;
    }
    for (size_t j = 0; j < index; j++)
        if (!strcmp(c->desc->meshes[j].name, m->name))
            return scene_fail(c, vals[M_NAME] ? vals[M_NAME] : n, KIRI_ERR_PARSE,
                              "meshes[%zu] is called '%s' already", j, m->name);
    return KIRI_OK;
}

int scene_read_meshes(scene_ctx *c, yaml_node_t *val, int single)
{
    size_t n = 1;
    int st = single ? KIRI_OK : scene_list(c, val, 1, &n);
    if (st)
        return st;
    scene_desc *d = c->desc;
    if (!(d->meshes = kiri_calloc(n, sizeof *d->meshes)))
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < n; i++) {
        yaml_node_t *it = single ? val : scene_item(c, val, i);
        if (!it)
            return c->err->status;
        size_t mark = single ? c->pathlen : scene_path_index(c, i);
        d->nmeshes = i + 1; /* the meshes before it are named: selectors may see them */
        if ((st = read_mesh(c, it, i, &d->meshes[i])))
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}
