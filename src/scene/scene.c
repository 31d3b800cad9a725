/* scene.c - the scene loader's entry points: the YAML document loaded with
 * libyaml, its top-level keys read in a fixed order (meshes before the
 * selectors and names that refer to them), and the description freed. */
#include "scene/scene_int.h"

#include "base/alloc.h"
#include "physics/physics.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

enum { T_VERSION, T_MESHES, T_MESH, T_MATERIAL, T_GLUE, T_CONSTRAINTS, T_FORCES, T_SOLVE,
       T_STEPS, T_EXPORT, T_COUNT };
static const char *const top_keys[T_COUNT] = {"version", "meshes",      "mesh",   "material",
                                              "glue",    "constraints", "forces", "solve",
                                              "steps",   "export"};

enum { V_MODE, V_PRESET, V_ACCEL, V_STEPS, V_DT, V_DAMPING, V_MAX_ITERS, V_TOLERANCE, V_COUNT };
static const char *const solve_keys[V_COUNT] = {"mode", "preset",  "accel",     "steps",
                                                "dt",   "damping", "max_iters", "tolerance"};
static const char *const mode_words[] = {"static", "dynamic"};
static const char *const preset_words[] = {"draft", "normal", "exact"};
static const char *const switch_words[] = {"on", "off", "true", "false", "yes", "no"};

static const char *const force_keys[] = {"gravity", "perturb"};
static const char *const export_keys[] = {"obj", "layout"};

#define SCENE_MAX_COUNT 1000000000L

void scene_free(scene_desc **desc)
{
    if (!desc || !*desc)
        return;
    scene_desc *d = *desc;
    for (size_t i = 0; d->meshes && i < d->nmeshes; i++)
        scene_mesh_free(&d->meshes[i]);
    kiri_free(d->meshes);
    for (size_t i = 0; d->glue && i < d->nglue; i++) {
        scene_sel_free(&d->glue[i].a);
        scene_sel_free(&d->glue[i].b);
    }
    kiri_free(d->glue);
    for (size_t i = 0; d->constraints && i < d->nconstraints; i++)
        scene_constraint_free(&d->constraints[i]);
    kiri_free(d->constraints);
    for (size_t i = 0; d->steps && i < d->nsteps; i++)
        scene_step_free(&d->steps[i]);
    kiri_free(d->steps);
    kiri_free(d->material);
    kiri_free(d->export_obj);
    kiri_free(d->export_layout);
    kiri_free(d->name);
    kiri_free(d);
    *desc = NULL;
}

static const char *material_name_at(const void *list, size_t i)
{
    return ((const physics_material *)list)[i].name;
}

static int read_material(scene_ctx *c, yaml_node_t *n)
{
    const char *s;
    int st = scene_string(c, n, &s);
    if (st)
        return st;
    if (!physics_material_find(s)) {
        size_t nm;
        const physics_material *all = physics_materials(&nm);
        char hint[96];
        scene_suggest_text(s, material_name_at, all, nm, hint, sizeof hint);
        return scene_fail(c, n, KIRI_ERR_PARSE, "unknown material '%s'%s", s, hint);
    }
    c->desc->material_loc = scene_loc_of(n);
    if (!(c->desc->material = scene_strdup(c, s)))
        return KIRI_ERR_NOMEM;
    return KIRI_OK;
}

static int read_glue(scene_ctx *c, yaml_node_t *n)
{
    size_t len;
    int st = scene_list(c, n, 0, &len);
    if (st || !len)
        return st;
    scene_desc *d = c->desc;
    if (!(d->glue = kiri_calloc(len, sizeof *d->glue)))
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    d->nglue = len;
    for (size_t i = 0; i < len; i++) {
        yaml_node_t *pair = scene_item(c, n, i);
        if (!pair)
            return c->err->status;
        size_t mark = scene_path_index(c, i), two;
        d->glue[i].loc = scene_loc_of(pair);
        if (pair->type != YAML_SEQUENCE_NODE ||
            (two = (size_t)(pair->data.sequence.items.top - pair->data.sequence.items.start)) != 2) {
            char got[64];
            scene_describe(pair, got, sizeof got);
            if (pair->type == YAML_SEQUENCE_NODE)
                snprintf(got, sizeof got, "%zu selectors", two);
            return scene_fail(c, pair, KIRI_ERR_PARSE,
                              "expected a pair [SELECTOR, SELECTOR], got %s", got);
        }
        for (size_t k = 0; k < 2; k++) {
            yaml_node_t *it = scene_item(c, pair, k);
            if (!it)
                return c->err->status;
            size_t mk = scene_path_index(c, k);
            if ((st = scene_sel_parse(c, it, 0, k ? &d->glue[i].b : &d->glue[i].a)))
                return st;
            scene_path_pop(c, mk);
        }
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

static int read_forces(scene_ctx *c, yaml_node_t *n)
{
    yaml_node_t *keys[2], *vals[2];
    int st = scene_map(c, n, force_keys, 2, keys, vals);
    if (st)
        return st;
    if (vals[0]) {
        size_t mark = scene_path_key(c, "gravity");
        double *g = c->desc->gravity;
        if (vals[0]->type == YAML_SEQUENCE_NODE) {
            st = scene_numbers(c, vals[0], 3, g);
        } else {
            double v = 0;
            st = scene_number(c, vals[0], &v);
            g[2] = -v;
        }
        if (st)
            return st;
        scene_path_pop(c, mark);
    }
    if (vals[1]) {
        size_t mark = scene_path_key(c, "perturb");
        if ((st = scene_weight(c, vals[1], &c->desc->perturb)))
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

static int read_solve(scene_ctx *c, yaml_node_t *n)
{
    yaml_node_t *keys[V_COUNT], *vals[V_COUNT];
    int st = scene_map(c, n, solve_keys, V_COUNT, keys, vals), w = 0;
    scene_solve *s = &c->desc->solve;
    for (int k = 0; !st && k < V_COUNT; k++) {
        yaml_node_t *v = vals[k];
        if (!v)
            continue;
        size_t mark = scene_path_key(c, solve_keys[k]);
        switch (k) {
        case V_MODE:
            st = scene_word(c, v, mode_words, 2, "mode", &w);
            s->mode = (scene_mode)w;
            break;
        case V_PRESET:
            st = scene_word(c, v, preset_words, 3, "preset", &w);
            s->preset = (scene_preset)w;
            break;
        case V_ACCEL:
            st = scene_word(c, v, switch_words, 6, "switch", &w);
            s->accel = w % 2 == 0;
            break;
        case V_STEPS:
            st = scene_integer(c, v, 1, SCENE_MAX_COUNT, &s->steps);
            s->has_steps = 1;
            break;
        case V_DT:
            st = scene_positive(c, v, &s->dt);
            s->has_dt = 1;
            break;
        case V_DAMPING:
            st = scene_number(c, v, &s->damping);
            if (!st && !(s->damping >= 0 && s->damping <= 1))
                st = scene_fail(c, v, KIRI_ERR_RANGE, "must be between 0 and 1, got %s",
                                scene_scalar(v));
            s->has_damping = 1;
            break;
        case V_MAX_ITERS:
            st = scene_integer(c, v, 1, SCENE_MAX_COUNT, &s->max_iters);
            s->has_max_iters = 1;
            break;
        case V_TOLERANCE:
            st = scene_positive(c, v, &s->tolerance);
            s->has_tolerance = 1;
            break;
        }
        if (!st)
            scene_path_pop(c, mark);
    }
    return st;
}

static int read_export(scene_ctx *c, yaml_node_t *n)
{
    yaml_node_t *keys[2], *vals[2];
    int st = scene_map(c, n, export_keys, 2, keys, vals);
    for (int k = 0; !st && k < 2; k++) {
        if (!vals[k])
            continue;
        size_t mark = scene_path_key(c, export_keys[k]);
        st = scene_resolve(c, keys[k], vals[k], 0,
                           k ? &c->desc->export_layout : &c->desc->export_obj);
        if (!st)
            scene_path_pop(c, mark);
    }
    return st;
}

static int read_root(scene_ctx *c, yaml_node_t *root)
{
    yaml_node_t *keys[T_COUNT], *vals[T_COUNT];
    int st;
    if (root->type != YAML_MAPPING_NODE) {
        char got[64];
        scene_describe(root, got, sizeof got);
        return scene_fail(c, root, KIRI_ERR_PARSE,
                          "expected a map of scene keys (meshes, constraints, ...), got %s", got);
    }
    if ((st = scene_map(c, root, top_keys, T_COUNT, keys, vals)))
        return st;
    if (vals[T_MESHES] && vals[T_MESH])
        return scene_fail(c, keys[T_MESH], KIRI_ERR_PARSE, "give meshes: or mesh:, not both");
    if (!vals[T_MESHES] && !vals[T_MESH])
        return scene_fail(c, root, KIRI_ERR_PARSE,
                          "missing meshes: a scene needs at least one mesh (meshes: or mesh:)");
    c->desc->version = SCENE_FORMAT_VERSION;
    c->desc->solve.mode = SCENE_STATIC;
    c->desc->solve.preset = SCENE_NORMAL;
    c->desc->solve.accel = 1;
    c->desc->perturb = PHYSICS_PERTURB;
    for (int k = 0; k < T_COUNT; k++) {
        yaml_node_t *v = vals[k];
        if (!v)
            continue;
        size_t mark = scene_path_key(c, top_keys[k]);
        switch (k) {
        case T_VERSION: {
            long ver;
            st = scene_integer(c, v, 1, SCENE_FORMAT_VERSION, &ver);
            break;
        }
        case T_MESHES: st = scene_read_meshes(c, v, 0); break;
        case T_MESH: st = scene_read_meshes(c, v, 1); break;
        case T_MATERIAL: st = read_material(c, v); break;
        case T_GLUE: st = read_glue(c, v); break;
        case T_CONSTRAINTS: st = scene_read_constraints(c, v); break;
        case T_FORCES: st = read_forces(c, v); break;
        case T_SOLVE: st = read_solve(c, v); break;
        case T_STEPS: st = scene_read_steps(c, v); break;
        case T_EXPORT: st = read_export(c, v); break;
        }
        if (st)
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

/* libyaml's complaint as an error record (its marks are 0-based). */
static int yaml_problem(scene_ctx *c, const yaml_parser_t *p)
{
    if (p->error == YAML_MEMORY_ERROR)
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    const char *what = p->problem ? p->problem : "malformed YAML";
    if (p->context)
        return kiri_error_set(c->err, KIRI_ERR_PARSE, c->name, (long)p->problem_mark.line + 1,
                              (long)p->problem_mark.column + 1, "%s %s (line %ld)", what,
                              p->context, (long)p->context_mark.line + 1);
    return kiri_error_set(c->err, KIRI_ERR_PARSE, c->name, (long)p->problem_mark.line + 1,
                          (long)p->problem_mark.column + 1, "%s", what);
}

int scene_load_string(const char *text, size_t len, const char *name, scene_desc **out,
                      kiri_error *err)
{
    scene_ctx c;
    yaml_parser_t parser;
    yaml_document_t doc, extra;
    int have_parser = 0, have_doc = 0, st = KIRI_OK;
    memset(&c, 0, sizeof c);
    kiri_error_clear(err);
    c.err = &c.local;
    c.name = name ? name : "scene";
    *out = NULL;
    const char *slash = strrchr(c.name, '/');
    c.dirlen = slash ? (size_t)(slash - c.name) + 1 : 0;

    if (!yaml_parser_initialize(&parser)) {
        st = kiri_fail(c.err, KIRI_ERR_NOMEM, "out of memory");
        goto out;
    }
    have_parser = 1;
    yaml_parser_set_input_string(&parser, (const unsigned char *)text, len);
    if (!yaml_parser_load(&parser, &doc)) {
        st = yaml_problem(&c, &parser);
        goto out;
    }
    have_doc = 1;
    c.doc = &doc;
    yaml_node_t *root = yaml_document_get_root_node(&doc);
    if (!root) {
        st = kiri_error_set(c.err, KIRI_ERR_PARSE, c.name, 1, 1,
                            "the scene is empty: it needs at least one mesh (meshes: or mesh:)");
        goto out;
    }
    if (!yaml_parser_load(&parser, &extra)) {
        st = yaml_problem(&c, &parser);
        goto out;
    }
    if (yaml_document_get_root_node(&extra)) {
        st = kiri_error_set(c.err, KIRI_ERR_PARSE, c.name, (long)extra.start_mark.line + 1,
                            (long)extra.start_mark.column + 1,
                            "a scene is one YAML document; a second one starts here");
        yaml_document_delete(&extra);
        goto out;
    }
    yaml_document_delete(&extra);
    size_t nodes = (size_t)(doc.nodes.top - doc.nodes.start);
    c.budget = 16 * nodes + 1024;
    if (!(c.desc = kiri_calloc(1, sizeof *c.desc)) || !(c.desc->name = scene_strdup(&c, c.name))) {
        st = kiri_fail(c.err, KIRI_ERR_NOMEM, "out of memory");
        goto out;
    }
    st = read_root(&c, root);
out:
    if (have_doc)
        yaml_document_delete(&doc);
    if (have_parser)
        yaml_parser_delete(&parser);
    if (st) {
        scene_free(&c.desc);
        if (err)
            *err = c.local;
    } else {
        *out = c.desc;
    }
    return st;
}

int scene_load(const char *path, scene_desc **out, kiri_error *err)
{
    *out = NULL;
    kiri_error_clear(err);
    FILE *f = fopen(path, "rb");
    if (!f)
        return kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot open: %s", strerror(errno));
    char *buf = NULL;
    size_t len = 0, cap = 0;
    int st = KIRI_OK;
    for (;;) {
        if (kiri_grow((void **)&buf, &cap, len + 65536, 1)) {
            st = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
            goto out;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        st = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot read: %s", strerror(errno));
        goto out;
    }
    st = scene_load_string(buf, len, path, out, err);
out:
    kiri_free(buf);
    fclose(f);
    return st;
}
