/* pipe_live.c - live changes to a running scene: a new version of the scene
 * or of its files compared with the last, and only the stages the change
 * touches redone (DESIGN's invalidation table); edits from the front end. */
#include "pipeline/pipe_int.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

/* ---- the files a scene reads --------------------------------------------- */

static int add_file(pipeline *p, const char *path, kiri_error *err)
{
    if (!path)
        return KIRI_OK;
    for (size_t i = 0; i < p->nfiles; i++)
        if (!strcmp(p->files[i], path))
            return KIRI_OK;
    char **grown = kiri_realloc_array(p->files, p->nfiles + 1, sizeof *grown);
    if (!grown)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    p->files = grown;
    if (!(p->files[p->nfiles] = kiri_strdup(path)))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    p->nfiles++;
    return KIRI_OK;
}

int pipe_list_files(pipeline *p, kiri_error *err)
{
    for (size_t i = 0; i < p->nfiles; i++)
        kiri_free(p->files[i]);
    kiri_free(p->files);
    p->files = NULL;
    p->nfiles = 0;
    const scene_desc *d = p->desc;
    int rc = add_file(p, d->name, err);
    for (size_t i = 0; i < d->nmeshes && !rc; i++) {
        rc = add_file(p, d->meshes[i].obj, err);
        for (size_t k = 0; k < d->meshes[i].npatterns && !rc; k++)
            rc = add_file(p, d->meshes[i].patterns[k].file, err);
    }
    return rc;
}

size_t pipe_nfiles(const pipeline *p) { return p->nfiles; }
const char *pipe_file_at(const pipeline *p, size_t i) { return i < p->nfiles ? p->files[i] : NULL; }

/* ---- comparing two versions of a scene ----------------------------------- */

static int solve_warm(pipeline *p, const pipe_options *o, kiri_error *err);

static int str_eq(const char *a, const char *b)
{
    return a == b || (a && b && !strcmp(a, b));
}

static int sel_eq(const scene_sel *a, const scene_sel *b)
{
    if (a->kind != b->kind)
        return 0;
    switch (a->kind) {
    case SCENE_SEL_SIDE: return a->u.side == b->u.side;
    case SCENE_SEL_NEAR:
        return a->u.near.u == b->u.near.u && a->u.near.v == b->u.near.v &&
               a->u.near.radius == b->u.near.radius;
    case SCENE_SEL_INSIDE: return !memcmp(a->u.box, b->u.box, sizeof a->u.box);
    case SCENE_SEL_POLYGON:
        return a->u.polygon.npts == b->u.polygon.npts &&
               !memcmp(a->u.polygon.uv, b->u.polygon.uv, 2 * a->u.polygon.npts * sizeof(double));
    case SCENE_SEL_PATTERN:
        return a->u.pattern.mode == b->u.pattern.mode && str_eq(a->u.pattern.id, b->u.pattern.id);
    case SCENE_SEL_COMPONENT: return a->u.component == b->u.component;
    case SCENE_SEL_MESH: return a->u.mesh == b->u.mesh;
    case SCENE_SEL_AND:
    case SCENE_SEL_ANY:
    case SCENE_SEL_NOT:
        if (a->u.list.n != b->u.list.n)
            return 0;
        for (size_t k = 0; k < a->u.list.n; k++)
            if (!sel_eq(&a->u.list.kids[k], &b->u.list.kids[k]))
                return 0;
        return 1;
    default: return 1; /* the words */
    }
}

/* The generated (or read) mesh: source, size, subdivision, scale. */
static int mesh_source_eq(const scene_mesh *a, const scene_mesh *b)
{
    return a->source == b->source && str_eq(a->gen_kind, b->gen_kind) &&
           a->gen_nparams == b->gen_nparams &&
           !memcmp(a->gen_params, b->gen_params, a->gen_nparams * sizeof a->gen_params[0]) &&
           str_eq(a->obj, b->obj) && a->has_size == b->has_size &&
           (!a->has_size || !memcmp(a->size, b->size, sizeof a->size)) &&
           a->subdivide == b->subdivide;
}

/* Everything after the generated mesh: patterns, scale, placement, name. */
static int mesh_rest_eq(const scene_mesh *a, const scene_mesh *b)
{
    if (!str_eq(a->name, b->name) || a->scale != b->scale ||
        memcmp(a->translate, b->translate, sizeof a->translate) ||
        memcmp(a->rotate, b->rotate, sizeof a->rotate) || a->npatterns != b->npatterns)
        return 0;
    for (size_t k = 0; k < a->npatterns; k++) {
        const scene_pattern *x = &a->patterns[k], *y = &b->patterns[k];
        if (!str_eq(x->file, y->file) || x->mode != y->mode || x->has_fit != y->has_fit ||
            (x->has_fit && memcmp(x->fit, y->fit, sizeof x->fit)) || x->ncolors != y->ncolors ||
            memcmp(x->colors, y->colors, x->ncolors * sizeof x->colors[0]))
            return 0;
    }
    return 1;
}

static int names_file(const scene_mesh *m, const char *path, int patterns)
{
    if (!patterns)
        return str_eq(m->obj, path);
    for (size_t k = 0; k < m->npatterns; k++)
        if (str_eq(m->patterns[k].file, path))
            return 1;
    return 0;
}

static int changed_has(const char *const *changed, size_t n, const scene_mesh *m, int patterns)
{
    for (size_t i = 0; i < n; i++)
        if (names_file(m, changed[i], patterns))
            return 1;
    return 0;
}

/* What the solver is built from besides the sheet: glue is the sheet's. */
static int sets_shape_eq(const scene_desc *a, const scene_desc *b)
{
    if (!str_eq(a->material, b->material) || a->nconstraints != b->nconstraints ||
        memcmp(a->gravity, b->gravity, sizeof a->gravity) || a->perturb != b->perturb ||
        a->solve.mode != b->solve.mode ||
        a->solve.has_dt != b->solve.has_dt || a->solve.dt != b->solve.dt ||
        a->solve.has_damping != b->solve.has_damping || a->solve.damping != b->solve.damping ||
        a->solve.has_steps != b->solve.has_steps || a->solve.steps != b->solve.steps)
        return 0;
    for (size_t k = 0; k < a->nconstraints; k++) {
        const scene_constraint *x = &a->constraints[k], *y = &b->constraints[k];
        if (!str_eq(x->name, y->name) || x->type != y->type || !sel_eq(&x->on, &y->on) ||
            x->has_to != y->has_to)
            return 0;
    }
    return 1;
}

static int glue_eq(const scene_desc *a, const scene_desc *b)
{
    if (a->nglue != b->nglue || a->nmeshes != b->nmeshes)
        return 0;
    for (size_t g = 0; g < a->nglue; g++)
        if (!sel_eq(&a->glue[g].a, &b->glue[g].a) || !sel_eq(&a->glue[g].b, &b->glue[g].b))
            return 0;
    return 1;
}

/* ---- updating ------------------------------------------------------------ */

/* The sets' weights, ranges and moves of desc put into the built solver
 * (same set list: sets_shape_eq held). */
static int apply_values(pipeline *p, const scene_desc *d, kiri_error *err)
{
    for (size_t i = 0; i < p->nsets; i++) {
        pipe_set_info *s = &p->sets[i];
        if (s->scene_index < 0)
            continue;
        const scene_constraint *c = &d->constraints[s->scene_index];
        s->name = c->name; /* d's strings: the old scene goes */
        int rc = KIRI_OK;
        if (c->weight != s->weight && !p->off[i])
            rc = physics_set_weight(p->pd, &p->built[i], c->weight, err);
        s->weight = c->weight;
        if (!rc && physics_set_type_has_range(s->type) && (c->range[0] != s->lo || c->range[1] != s->hi))
            rc = physics_set_range(p->pd, &p->built[i], c->range[0], c->range[1], err);
        s->lo = c->range[0], s->hi = c->range[1];
        const double *mv = c->has_to ? c->to : c->move;
        if (!rc && s->type == PHYSICS_SET_HANDLE && memcmp(mv, s->move, sizeof s->move)) {
            const double zero[3] = {0, 0, 0};
            memcpy(s->move, mv, sizeof s->move);
            rc = physics_set_target(p->pd, &p->built[i], s->has_to ? zero : s->move, s->has_to,
                                    s->has_to ? s->move : zero, err);
        }
        if (rc)
            return rc;
    }
    return KIRI_OK;
}

int pipe_update(pipeline *p, scene_desc *desc, const char *const *changed, size_t nchanged,
                const pipe_options *o, kiri_error *err)
{
    kiri_error_clear(err);
    pipe_options def;
    if (!o) {
        pipe_options_default(&def);
        o = &def;
    }
    if (!p->desc) {
        if (!desc)
            return kiri_fail(err, KIRI_ERR_INVALID, "no scene to update");
        return pipe_run_scene(p, desc, o, err);
    }
    p->stats.last = 0;
    memset(p->stats.last_ms, 0, sizeof p->stats.last_ms);
    int own = desc != NULL; /* desc is ours to free (or to keep, on success) */
    scene_desc *old = p->desc, *d = desc ? desc : old;
    int sheet = 0, reuse_any = 1;
    const mesh **reuse = kiri_calloc(d->nmeshes ? d->nmeshes : 1, sizeof *reuse);
    if (!reuse) {
        if (own)
            scene_free(&desc);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    }
    /* which meshes must be generated again, and whether the sheet changes */
    if (d->nmeshes != old->nmeshes) {
        sheet = 1, reuse_any = 0;
    } else {
        for (size_t i = 0; i < d->nmeshes; i++) {
            const scene_mesh *a = &old->meshes[i], *b = &d->meshes[i];
            int src = mesh_source_eq(a, b) && !changed_has(changed, nchanged, b, 0);
            int rest = mesh_rest_eq(a, b) && !changed_has(changed, nchanged, b, 1);
            reuse[i] = src ? &p->sheet.base[i] : NULL;
            sheet |= !src || !rest;
        }
        sheet |= !glue_eq(old, d);
    }
    int rc;
    if (sheet) {
        rc = pipe_rebuild(p, d, 0, reuse_any ? reuse : NULL, 0, o, err);
    } else if (!sets_shape_eq(old, d)) {
        rc = pipe_rebuild(p, d, 1, NULL, 0, o, err);
    } else {
        /* the same sheet and sets: the new values, warm-started */
        rc = apply_values(p, d, err);
        if (!rc) {
            if (own) {
                for (size_t i = 0; i < p->sheet.nm; i++)
                    p->sheet.minfo[i].name = d->meshes[i].name; /* d's strings */
                p->desc = d;
                own = 0;
                scene_free(&old);
                rc = pipe_list_files(p, err);
            }
            if (!rc)
                rc = solve_warm(p, o, err);
        }
        kiri_free(reuse);
        if (own)
            scene_free(&desc);
        return rc;
    }
    kiri_free(reuse);
    if (rc) {
        if (own)
            scene_free(&desc);
        return rc;
    }
    return KIRI_OK;
}

/* ---- solving and live edits ---------------------------------------------- */

/* A warm solve, its stages added to this call's. */
static int solve_warm(pipeline *p, const pipe_options *o, kiri_error *err)
{
    pipe_options def;
    if (!o) {
        pipe_options_default(&def);
        o = &def;
    }
    pipe_settings(p, o);
    int rc = pipe_solve_once(p, -1, 0, err);
    if (!rc)
        rc = pipe_finish(p, err);
    p->opt = NULL;
    return rc;
}

int pipe_solve(pipeline *p, const pipe_options *o, kiri_error *err)
{
    kiri_error_clear(err);
    if (!p->pd)
        return kiri_fail(err, KIRI_ERR_INVALID, "no scene to solve");
    p->stats.last = 0;
    memset(p->stats.last_ms, 0, sizeof p->stats.last_ms);
    return solve_warm(p, o, err);
}

int pipe_restart(pipeline *p, const pipe_options *o, kiri_error *err)
{
    kiri_error_clear(err);
    if (!p->pd)
        return kiri_fail(err, KIRI_ERR_INVALID, "no scene to solve");
    const mesh *m = &p->sheet.m;
    double *start = kiri_malloc((m->nv ? 3 * m->nv : 1) * sizeof *start);
    if (!start)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    mesh tmp = *m;
    tmp.x = p->x0; /* the ripple is taken from the placed start, as at the first solve */
    physics_start_shape(&tmp, p->desc->perturb, start);
    int rc = pd_set_positions(p->pd, start, err);
    kiri_free(start);
    return rc ? rc : pipe_solve(p, o, err);
}

static int set_ok(const pipeline *p, size_t set, kiri_error *err)
{
    if (!p->pd || set >= p->nsets)
        return kiri_fail(err, KIRI_ERR_INVALID, "no constraint set %zu", set);
    return KIRI_OK;
}

/* Keep the scene's copy in step, so a later pipe_update compares with what
 * the solver holds. */
static scene_constraint *scene_entry(pipeline *p, size_t set)
{
    int k = p->sets[set].scene_index;
    return k >= 0 ? &p->desc->constraints[k] : NULL;
}

int pipe_set_weight(pipeline *p, size_t set, double weight, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = set_ok(p, set, err);
    if (rc)
        return rc;
    if (!(weight >= 0) || !isfinite(weight))
        return kiri_fail(err, KIRI_ERR_RANGE, "a weight is a number >= 0, not %g", weight);
    if (!p->off[set] && (rc = physics_set_weight(p->pd, &p->built[set], weight, err)))
        return rc;
    p->sets[set].weight = weight;
    scene_constraint *c = scene_entry(p, set);
    if (c)
        c->weight = weight;
    return KIRI_OK;
}

int pipe_set_range(pipeline *p, size_t set, double lo, double hi, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = set_ok(p, set, err);
    if (rc)
        return rc;
    if (!physics_set_type_has_range(p->sets[set].type))
        return kiri_fail(err, KIRI_ERR_INVALID, "%s sets have no range",
                         physics_set_type_name(p->sets[set].type));
    if (!(lo >= 0) || !(hi >= lo) || !isfinite(lo))
        return kiri_fail(err, KIRI_ERR_RANGE, "a range needs 0 <= lo <= hi, not [%g, %g]", lo, hi);
    if ((rc = physics_set_range(p->pd, &p->built[set], lo, hi, err)))
        return rc;
    p->sets[set].lo = lo, p->sets[set].hi = hi;
    scene_constraint *c = scene_entry(p, set);
    if (c)
        c->range[0] = lo, c->range[1] = hi;
    return KIRI_OK;
}

int pipe_set_enabled(pipeline *p, size_t set, int on, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = set_ok(p, set, err);
    if (rc)
        return rc;
    if ((on == 0) == (p->off[set] != 0))
        return KIRI_OK;
    if ((rc = physics_set_weight(p->pd, &p->built[set], on ? p->sets[set].weight : 0, err)))
        return rc;
    p->off[set] = !on;
    return KIRI_OK;
}

int pipe_set_is_enabled(const pipeline *p, size_t set)
{
    return set < p->nsets && p->off && !p->off[set];
}

int pipe_move_handle(pipeline *p, size_t set, const double d[3], kiri_error *err)
{
    kiri_error_clear(err);
    int rc = set_ok(p, set, err);
    if (rc)
        return rc;
    pipe_set_info *s = &p->sets[set];
    if (s->type != PHYSICS_SET_HANDLE)
        return kiri_fail(err, KIRI_ERR_INVALID, "'%s' is not a handle set", s->name);
    double mv[3];
    for (int a = 0; a < 3; a++)
        mv[a] = s->move[a] + d[a];
    const double zero[3] = {0, 0, 0};
    if ((rc = physics_set_target(p->pd, &p->built[set], s->has_to ? zero : mv, s->has_to,
                                 s->has_to ? mv : zero, err)))
        return rc;
    memcpy(s->move, mv, sizeof mv);
    scene_constraint *c = scene_entry(p, set);
    if (c)
        memcpy(c->has_to ? c->to : c->move, mv, sizeof mv);
    return KIRI_OK;
}

void pipe_set_preset(pipeline *p, int preset) { p->preset_live = preset; }
void pipe_set_accel(pipeline *p, int on) { p->accel_live = on ? 1 : 0; }

int pipe_preset(const pipeline *p)
{
    if (p->preset_live >= 0)
        return p->preset_live;
    if (!p->desc)
        return PD_PRESET_NORMAL;
    return p->desc->solve.preset == SCENE_DRAFT   ? PD_PRESET_DRAFT
           : p->desc->solve.preset == SCENE_EXACT ? PD_PRESET_EXACT
                                                  : PD_PRESET_NORMAL;
}

int pipe_accel(const pipeline *p)
{
    if (p->accel_live >= 0)
        return p->accel_live;
    return p->desc ? p->desc->solve.accel != 0 : 1;
}
