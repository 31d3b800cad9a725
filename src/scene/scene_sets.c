/* scene_sets.c - the named constraint sets of a scene and the steps that move
 * or re-weight them; names are checked here, so a later stage never meets one unknown. */
#include "scene/scene_int.h"

#include "physics/physics.h"

#include "base/alloc.h"

#include <stdio.h>
#include <string.h>

static const char *const type_words[SCENE_C_COUNT] = {
    "fixed",    "handle",    "edge-strain",   "triangle-strain", "area",
    "bending",  "rectangle", "parallelogram", "plane"};

enum { C_NAME, C_TYPE, C_WEIGHT, C_RANGE, C_ON, C_MOVE, C_TO, C_COUNT };
static const char *const constraint_keys[C_COUNT] = {"name", "type", "weight", "range",
                                                     "on",   "move", "to"};

enum { S_REPEAT, S_MOVE, S_SET, S_COUNT };
static const char *const step_keys[S_COUNT] = {"repeat", "move", "set"};

enum { W_WEIGHT, W_RANGE, W_COUNT };
static const char *const set_keys[W_COUNT] = {"weight", "range"};

#define SCENE_MAX_REPEAT 1000000L

const char *scene_ctype_name(scene_ctype t)
{
    return (unsigned)t < SCENE_C_COUNT ? type_words[t] : "?";
}

int scene_ctype_has_range(scene_ctype t)
{
    return t == SCENE_C_EDGE_STRAIN || t == SCENE_C_TRIANGLE_STRAIN || t == SCENE_C_AREA ||
           t == SCENE_C_BENDING;
}

void scene_constraint_free(scene_constraint *k)
{
    kiri_free(k->name);
    scene_sel_free(&k->on);
    memset(k, 0, sizeof *k);
}

void scene_step_free(scene_step *s)
{
    kiri_free(s->moves);
    kiri_free(s->sets);
    memset(s, 0, sizeof *s);
}

/* "a" or "an" before a type's name. */
static const char *article(scene_ctype t)
{
    return strchr("aeiou", scene_ctype_name(t)[0]) ? "an" : "a";
}

static const char *set_name_at(const void *list, size_t i)
{
    return ((const scene_desc *)list)->constraints[i].name;
}

static int read_constraint(scene_ctx *c, yaml_node_t *n, size_t index, scene_constraint *k)
{
    yaml_node_t *keys[C_COUNT], *vals[C_COUNT];
    int st = scene_map(c, n, constraint_keys, C_COUNT, keys, vals), w;
    if (st)
        return st;
    k->loc = scene_loc_of(n);
    if (!vals[C_TYPE])
        return scene_fail(c, n, KIRI_ERR_PARSE,
                          "missing type (fixed, handle, edge-strain, triangle-strain, area, "
                          "bending, rectangle, parallelogram or plane)");
    size_t mark = scene_path_key(c, "type");
    if ((st = scene_word(c, vals[C_TYPE], type_words, SCENE_C_COUNT, "constraint type", &w)))
        return st;
    scene_path_pop(c, mark);
    k->type = (scene_ctype)w;
    const char *tn = type_words[w];
    k->weight = k->type == SCENE_C_FIXED    ? PHYSICS_FIX_W
                : k->type == SCENE_C_HANDLE ? PHYSICS_HANDLE_W
                                            : 1;
    k->range[0] = k->range[1] = 1;
    if (vals[C_RANGE] && !scene_ctype_has_range(k->type))
        return scene_fail(c, keys[C_RANGE], KIRI_ERR_PARSE, "%s %s set takes no range",
                          article(k->type), tn);
    if ((vals[C_MOVE] || vals[C_TO]) && k->type != SCENE_C_HANDLE)
        return scene_fail(c, keys[vals[C_MOVE] ? C_MOVE : C_TO], KIRI_ERR_PARSE,
                          "only a handle takes %s (this set is %s)", vals[C_MOVE] ? "move" : "to",
                          tn);
    if (vals[C_MOVE] && vals[C_TO])
        return scene_fail(c, keys[C_TO], KIRI_ERR_PARSE, "give move or to, not both");
    if (!vals[C_ON] && (k->type == SCENE_C_FIXED || k->type == SCENE_C_HANDLE))
        return scene_fail(c, n, KIRI_ERR_PARSE, "missing on: which vertices the %s set takes",
                          tn);
    for (int i = 0; i < C_COUNT; i++) {
        if (!vals[i] || i == C_TYPE)
            continue;
        mark = scene_path_key(c, constraint_keys[i]);
        yaml_node_t *v = vals[i];
        switch (i) {
        case C_NAME: {
            const char *s;
            if (!(st = scene_string(c, v, &s)) && !(k->name = scene_strdup(c, s)))
                st = KIRI_ERR_NOMEM;
            break;
        }
        case C_WEIGHT: st = scene_weight(c, v, &k->weight); break;
        case C_RANGE: st = scene_range(c, v, k->range); break;
        case C_ON: st = scene_sel_parse(c, v, 0, &k->on); break;
        case C_MOVE: st = scene_numbers(c, v, 3, k->move); break;
        case C_TO:
            st = scene_numbers(c, v, 3, k->to);
            k->has_to = !st;
            break;
        }
        if (st)
            return st;
        scene_path_pop(c, mark);
    }
    if (!vals[C_ON])
        k->on.loc = k->loc; /* kind all */
    if (!k->name) {
        char def[32];
        snprintf(def, sizeof def, "set%zu", index);
        if (!(k->name = scene_strdup(c, def)))
            return KIRI_ERR_NOMEM;
    }
    for (size_t j = 0; j < index; j++)
        if (!strcmp(c->desc->constraints[j].name, k->name))
            return scene_fail(c, vals[C_NAME] ? vals[C_NAME] : n, KIRI_ERR_PARSE,
                              "constraints[%zu] is called '%s' already", j, k->name);
    return KIRI_OK;
}

int scene_read_constraints(scene_ctx *c, yaml_node_t *val)
{
    size_t n;
    int st = scene_list(c, val, 0, &n);
    if (st || !n)
        return st;
    scene_desc *d = c->desc;
    if (!(d->constraints = kiri_calloc(n, sizeof *d->constraints)))
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < n; i++) {
        yaml_node_t *it = scene_item(c, val, i);
        if (!it)
            return c->err->status;
        size_t mark = scene_path_index(c, i);
        d->nconstraints = i + 1;
        if ((st = read_constraint(c, it, i, &d->constraints[i])))
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

/* The set a step's key names: *out its index. */
static int find_set(scene_ctx *c, yaml_node_t *key, size_t *out)
{
    const char *s = scene_scalar(key);
    const scene_desc *d = c->desc;
    for (size_t i = 0; i < d->nconstraints; i++)
        if (!strcmp(d->constraints[i].name, s)) {
            *out = i;
            return KIRI_OK;
        }
    char hint[96];
    scene_suggest_text(s, set_name_at, d, d->nconstraints, hint, sizeof hint);
    return scene_fail(c, key, KIRI_ERR_PARSE, "no constraint set is called '%s'%s", s, hint);
}

/* A map of set names, each checked and read by one: move: or set:. */
static int read_named(scene_ctx *c, yaml_node_t *n, const char *what, size_t *count, void **out,
                      size_t elem)
{
    if (n->type != YAML_MAPPING_NODE) {
        char got[64];
        scene_describe(n, got, sizeof got);
        return scene_fail(c, n, KIRI_ERR_PARSE, "expected a map {SET: %s}, got %s", what, got);
    }
    size_t np = (size_t)(n->data.mapping.pairs.top - n->data.mapping.pairs.start);
    if (!np)
        return scene_fail(c, n, KIRI_ERR_PARSE, "expected a map {SET: %s}, got an empty one", what);
    if (!(*out = kiri_calloc(np, elem)))
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    *count = np;
    return KIRI_OK;
}

static int read_moves(scene_ctx *c, yaml_node_t *n, scene_step *s)
{
    void *arr;
    int st = read_named(c, n, "[dx, dy, dz]", &s->nmoves, &arr, sizeof *s->moves);
    if (st)
        return st;
    s->moves = arr;
    for (size_t i = 0; i < s->nmoves; i++) {
        yaml_node_t *key, *val;
        scene_move *m = &s->moves[i];
        if ((st = scene_pair(c, n, i, &key, &val)) || (st = find_set(c, key, &m->set)))
            return st;
        const scene_constraint *k = &c->desc->constraints[m->set];
        if (k->type != SCENE_C_HANDLE)
            return scene_fail(c, key, KIRI_ERR_PARSE, "'%s' is %s %s set; only a handle moves",
                              k->name, article(k->type), scene_ctype_name(k->type));
        for (size_t j = 0; j < i; j++)
            if (s->moves[j].set == m->set)
                return scene_fail(c, key, KIRI_ERR_PARSE, "duplicate key '%s'", k->name);
        m->loc = scene_loc_of(key);
        size_t mark = scene_path_key(c, k->name);
        if ((st = scene_numbers(c, val, 3, m->d)))
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

static int read_sets(scene_ctx *c, yaml_node_t *n, scene_step *s)
{
    void *arr;
    int st = read_named(c, n, "{weight, range}", &s->nsets, &arr, sizeof *s->sets);
    if (st)
        return st;
    s->sets = arr;
    for (size_t i = 0; i < s->nsets; i++) {
        yaml_node_t *key, *val, *keys[W_COUNT], *vals[W_COUNT];
        scene_set *e = &s->sets[i];
        if ((st = scene_pair(c, n, i, &key, &val)) || (st = find_set(c, key, &e->set)))
            return st;
        const scene_constraint *k = &c->desc->constraints[e->set];
        for (size_t j = 0; j < i; j++)
            if (s->sets[j].set == e->set)
                return scene_fail(c, key, KIRI_ERR_PARSE, "duplicate key '%s'", k->name);
        e->loc = scene_loc_of(key);
        size_t mark = scene_path_key(c, k->name);
        if ((st = scene_map(c, val, set_keys, W_COUNT, keys, vals)))
            return st;
        if (!vals[W_WEIGHT] && !vals[W_RANGE])
            return scene_fail(c, val, KIRI_ERR_PARSE, "give weight or range");
        if (vals[W_RANGE] && !scene_ctype_has_range(k->type))
            return scene_fail(c, keys[W_RANGE], KIRI_ERR_PARSE, "%s %s set takes no range",
                              article(k->type), scene_ctype_name(k->type));
        if (vals[W_WEIGHT]) {
            size_t m2 = scene_path_key(c, "weight");
            if ((st = scene_weight(c, vals[W_WEIGHT], &e->weight)))
                return st;
            e->has_weight = 1;
            scene_path_pop(c, m2);
        }
        if (vals[W_RANGE]) {
            size_t m2 = scene_path_key(c, "range");
            if ((st = scene_range(c, vals[W_RANGE], e->range)))
                return st;
            e->has_range = 1;
            scene_path_pop(c, m2);
        }
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

static int read_step(scene_ctx *c, yaml_node_t *n, scene_step *s)
{
    yaml_node_t *keys[S_COUNT], *vals[S_COUNT];
    int st = scene_map(c, n, step_keys, S_COUNT, keys, vals);
    if (st)
        return st;
    s->loc = scene_loc_of(n);
    s->repeat = 1;
    if (!vals[S_MOVE] && !vals[S_SET])
        return scene_fail(c, n, KIRI_ERR_PARSE, "a step needs move or set");
    for (int k = 0; k < S_COUNT; k++) {
        if (!vals[k])
            continue;
        size_t mark = scene_path_key(c, step_keys[k]);
        if (k == S_REPEAT)
            st = scene_integer(c, vals[k], 1, SCENE_MAX_REPEAT, &s->repeat);
        else if (k == S_MOVE)
            st = read_moves(c, vals[k], s);
        else
            st = read_sets(c, vals[k], s);
        if (st)
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

int scene_read_steps(scene_ctx *c, yaml_node_t *val)
{
    size_t n;
    int st = scene_list(c, val, 0, &n);
    if (st || !n)
        return st;
    scene_desc *d = c->desc;
    if (!(d->steps = kiri_calloc(n, sizeof *d->steps)))
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    d->nsteps = n;
    for (size_t i = 0; i < n; i++) {
        yaml_node_t *it = scene_item(c, val, i);
        if (!it)
            return c->err->status;
        size_t mark = scene_path_index(c, i);
        if ((st = read_step(c, it, &d->steps[i])))
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}
