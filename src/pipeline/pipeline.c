/* pipeline.c - a scene run end to end: the sheet built (pipe_build.c), its
 * constraint sets selected and built, solved, its steps run, exported. */
#include "pipeline/pipe_int.h"

#include "base/affine2.h"
#include "base/alloc.h"
#include "mesh/mesh_layout.h"
#include "mesh/mesh_obj.h"

#include <math.h>
#include <stdio.h>
#include <string.h>



static const char *const stage_names[PIPE_NSTAGES] = {
    "mesh", "patterns", "cut", "select", "constraints", "analyse", "factorize", "solve", "export"};

const char *pipe_stage_name(pipe_stage s)
{
    return s >= 0 && s < PIPE_NSTAGES ? stage_names[s] : "?";
}

void pipe_stages_text(unsigned mask, char *buf, size_t size)
{
    size_t len = 0;
    if (size)
        buf[0] = 0;
    for (int s = 0; s < PIPE_NSTAGES; s++)
        if (mask >> s & 1) {
            int w = snprintf(buf + len, len < size ? size - len : 0, "%s%s", len ? "," : "",
                             stage_names[s]);
            if (w > 0)
                len += (size_t)w;
        }
    if (!len && size)
        snprintf(buf, size, "none");
}

void pipe_options_default(pipe_options *o)
{
    memset(o, 0, sizeof *o);
    o->preset = -1;
    o->accel = -1;
    o->max_step_runs = -1;
}

pipeline *pipe_new(kiri_error *err)
{
    kiri_error_clear(err);
    pipeline *p = kiri_calloc(1, sizeof *p);
    if (!p)
        kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    else
        p->preset_live = p->accel_live = -1;
    return p;
}

/* Everything a scene built (not the counters). */
void pipe_release(pipeline *p)
{
    scene_free(&p->desc);
    pipe_sheet_free(&p->sheet);
    for (size_t i = 0; i < p->nsets; i++)
        physics_set_built_free(&p->built[i]);
    kiri_free(p->built);
    kiri_free(p->sets);
    pd_free(&p->pd);
    physics_measures_free(&p->rm);
    kiri_free(p->x0);
    kiri_free(p->solves);
    kiri_free(p->obj_written);
    kiri_free(p->layout_written);
    kiri_free(p->off);
    for (size_t i = 0; i < p->nfiles; i++)
        kiri_free(p->files[i]);
    kiri_free(p->files);
    pipe_stats st = p->stats;
    int preset = p->preset_live, accel = p->accel_live;
    memset(p, 0, sizeof *p);
    p->stats = st;
    p->preset_live = preset, p->accel_live = accel;
}

void pipe_free(pipeline **pp)
{
    if (!pp || !*pp)
        return;
    pipe_release(*pp);
    kiri_free(*pp);
    *pp = NULL;
}

/* ---- constraint sets ----------------------------------------------------- */

static physics_set_type set_type(scene_ctype t)
{
    switch (t) {
    case SCENE_C_FIXED: return PHYSICS_SET_FIXED;
    case SCENE_C_HANDLE: return PHYSICS_SET_HANDLE;
    case SCENE_C_EDGE_STRAIN: return PHYSICS_SET_EDGE_STRAIN;
    case SCENE_C_TRIANGLE_STRAIN: return PHYSICS_SET_TRIANGLE_STRAIN;
    case SCENE_C_AREA: return PHYSICS_SET_AREA;
    case SCENE_C_BENDING: return PHYSICS_SET_BENDING;
    case SCENE_C_RECTANGLE: return PHYSICS_SET_RECTANGLE;
    case SCENE_C_PARALLELOGRAM: return PHYSICS_SET_PARALLELOGRAM;
    default: return PHYSICS_SET_PLANE;
    }
}

/* Masks for a material set's `where`. */
static int material_masks(const mesh *m, physics_where w, pipe_masks *mk, kiri_error *err)
{
    int rc = pipe_masks_alloc(mk, m, err);
    if (rc)
        return rc;
    for (uint32_t v = 0; v < m->nv; v++)
        mk->v[v] = !mesh_vertex_deleted(m, v);
    for (uint32_t f = 0; f < m->nf; f++)
        mk->f[f] = !mesh_face_deleted(m, f);
    for (uint32_t e = 0; e < mk->ne; e++) {
        int crease = (m->eflags[e] & MESH_EF_CREASE) != 0;
        mk->e[e] = !mesh_edge_deleted(m, e) &&
                   (w == PHYSICS_ON_ALL || (w == PHYSICS_ON_CREASES) == crease);
    }
    return KIRI_OK;
}

/* The constraint set list: the material's (unless the scene replaces one by
 * name), then the scene's. Fills p->sets (info only, no elements yet) and
 * returns the material sets' where in mwhere. */
static int list_sets(pipeline *p, const physics_material_set *ms, size_t nms, kiri_error *err)
{
    const scene_desc *d = p->desc;
    p->sets = kiri_calloc(nms + d->nconstraints + 1, sizeof *p->sets);
    p->built = kiri_calloc(nms + d->nconstraints + 1, sizeof *p->built);
    if (!p->sets || !p->built)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    size_t n = 0;
    for (size_t i = 0; i < nms; i++) {
        int replaced = 0;
        for (size_t k = 0; k < d->nconstraints; k++)
            replaced |= !strcmp(d->constraints[k].name, ms[i].name);
        if (replaced)
            continue;
        pipe_set_info *s = &p->sets[n++];
        s->name = ms[i].name;
        s->type = ms[i].set.type;
        s->weight = ms[i].set.weight, s->lo = ms[i].set.lo, s->hi = ms[i].set.hi;
        s->from_material = 1;
        s->scene_index = -(int)i - 1; /* material set i, decoded in build_sets */
    }
    for (size_t k = 0; k < d->nconstraints; k++) {
        const scene_constraint *c = &d->constraints[k];
        pipe_set_info *s = &p->sets[n++];
        s->name = c->name;
        s->type = set_type(c->type);
        s->weight = c->weight, s->lo = c->range[0], s->hi = c->range[1];
        s->has_to = c->has_to;
        memcpy(s->move, c->has_to ? c->to : c->move, sizeof s->move);
        s->scene_index = (int)k;
    }
    p->nsets = n;
    return KIRI_OK;
}

static void set_of(const pipe_set_info *s, physics_set *ps)
{
    memset(ps, 0, sizeof *ps);
    ps->type = s->type;
    ps->weight = s->weight, ps->lo = s->lo, ps->hi = s->hi;
    ps->has_to = s->has_to;
    if (s->has_to)
        memcpy(ps->to, s->move, sizeof ps->to);
    else
        memcpy(ps->move, s->move, sizeof ps->move);
}

/* Select and build every set on p->pd. */
static int build_sets(pipeline *p, const physics_material_set *ms, kiri_error *err)
{
    const scene_desc *d = p->desc;
    const mesh *m = &p->sheet.m;
    int rc = KIRI_OK;
    size_t keep = 0;
    for (size_t i = 0; i < p->nsets && !rc; i++) {
        pipe_set_info *s = &p->sets[i];
        pipe_masks mk = {0};
        double t0 = pipe_now_ms();
        const scene_constraint *c = s->scene_index >= 0 ? &d->constraints[s->scene_index] : NULL;
        rc = c ? pipe_select(&p->sheet, d, &c->on, &mk, err)
               : material_masks(m, ms[-s->scene_index - 1].where, &mk, err);
        pipe_count(&p->stats, PIPE_SELECT, t0);
        if (rc)
            break;
        t0 = pipe_now_ms();
        physics_set ps;
        set_of(s, &ps);
        physics_selection sel = {mk.v, mk.e, mk.f};
        physics_set_built b;
        memset(&b, 0, sizeof b);
        rc = physics_set_add(p->pd, m, &p->rm, p->x0, &ps, &sel, &b, err);
        pipe_masks_free(&mk);
        pipe_count(&p->stats, PIPE_CONSTRAINTS, t0);
        if (rc == KIRI_ERR_RANGE && !c) { /* a material set with nothing to act on */
            rc = KIRI_OK;
            continue;
        }
        if (rc) {
            char msg[sizeof err->message];
            snprintf(msg, sizeof msg, "%s", err ? err->message : "");
            rc = pipe_scene_fail(err, d, c->on.loc, (kiri_status)rc, "constraints[%d] '%s': %s",
                                 s->scene_index, s->name, msg);
            break;
        }
        s->elements = b.n;
        p->sets[keep] = *s;
        p->built[keep++] = b;
    }
    p->nsets = rc ? p->nsets : keep;
    if (rc) /* what was built is freed with the failed pipeline */
        p->nsets = keep;
    return rc;
}

/* ---- solving ------------------------------------------------------------- */

static int progress_cb(void *data, int iteration, double energy, double seconds)
{
    pipeline *p = data;
    if (!p->opt || !p->opt->progress)
        return 0;
    pipe_progress pr = {p->step_now, iteration, energy, seconds,
                        p->nsolves ? p->solves[p->nsolves - 1].max_violation : NAN, p};
    return p->opt->progress(p->opt->progress_data, &pr);
}

const double *pipe_live_positions(pipeline *p) { return p->pd ? pd_positions(p->pd) : NULL; }

void pipe_settings(pipeline *p, const pipe_options *o)
{
    const scene_solve *ss = &p->desc->solve;
    pd_settings *s = &p->set;
    pd_settings_default(s);
    int preset = p->preset_live >= 0 ? p->preset_live
                 : o->preset >= 0            ? o->preset
                 : ss->preset == SCENE_DRAFT ? PD_PRESET_DRAFT
                 : ss->preset == SCENE_EXACT ? PD_PRESET_EXACT
                                             : PD_PRESET_NORMAL;
    pd_settings_preset(s, (pd_preset)preset);
    if (ss->has_max_iters)
        s->max_iters = (int)ss->max_iters;
    if (ss->has_tolerance)
        s->tol_x = ss->tolerance;
    if (o->max_iters > 0)
        s->max_iters = o->max_iters;
    s->accel = p->accel_live >= 0 ? p->accel_live : o->accel >= 0 ? o->accel : ss->accel ? 1 : 0;
    s->cancel = o->cancel;
    p->opt = o;
    s->threads = o->threads;
    s->max_seconds = o->max_seconds;
    s->progress = progress_cb;
    s->progress_data = p;
    p->dynamic_steps = ss->mode == SCENE_DYNAMIC ? (ss->has_steps ? (int)ss->steps : 100) : 0;
}

/* One solve: static, or the dynamic mode's time steps. */
int pipe_solve_once(pipeline *p, long step, unsigned extra, kiri_error *err)
{
    pipe_solve_info info;
    memset(&info, 0, sizeof info);
    info.step = step;
    p->step_now = step;
    int n = p->dynamic_steps > 0 ? p->dynamic_steps : 1;
    double t0 = pipe_now_ms(), prep_ms = 0;
    for (int k = 0; k < n; k++) {
        int rc = pd_solve(p->pd, &p->set, &p->rep, err);
        if (rc)
            return rc;
        info.iterations += p->rep.iterations;
        info.seconds += p->rep.t_total;
        if (p->rep.analysed) {
            pipe_count_ms(&p->stats, PIPE_ANALYSE, 1e3 * p->rep.t_analyse);
            info.stages |= 1u << PIPE_ANALYSE;
            prep_ms += 1e3 * p->rep.t_analyse;
        }
        if (p->rep.factorized) {
            pipe_count_ms(&p->stats, PIPE_FACTORIZE, 1e3 * p->rep.t_factorize);
            info.stages |= 1u << PIPE_FACTORIZE;
            prep_ms += 1e3 * p->rep.t_factorize;
        }
        if (p->rep.stop == PD_STOP_CANCELLED || p->rep.stop == PD_STOP_TIME)
            break;
    }
    /* the iterations' time: the analysis and factorization are counted apart */
    pipe_count_ms(&p->stats, PIPE_SOLVE, fmax(0, pipe_now_ms() - t0 - prep_ms));
    info.stages |= extra | 1u << PIPE_SOLVE;
    info.stop = p->rep.stop;
    info.energy = p->rep.energy;
    info.max_violation = p->rep.max_violation;
    pipe_solve_info *grown = kiri_realloc_array(p->solves, p->nsolves + 1, sizeof *grown);
    if (!grown)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    p->solves = grown;
    p->solves[p->nsolves++] = info;
    return KIRI_OK;
}

/* The set a step entry names (scene constraint k). */
static size_t set_index(const pipeline *p, size_t k)
{
    for (size_t i = 0; i < p->nsets; i++)
        if (p->sets[i].scene_index == (int)k)
            return i;
    return (size_t)-1;
}

static int run_steps(pipeline *p, const pipe_options *o, kiri_error *err)
{
    const scene_desc *d = p->desc;
    long runs = 0;
    for (size_t k = 0; k < d->nsteps; k++) {
        const scene_step *st = &d->steps[k];
        for (long r = 0; r < st->repeat; r++) {
            if (o->max_step_runs >= 0 && runs >= o->max_step_runs)
                return KIRI_OK;
            unsigned extra = 0;
            int rc = KIRI_OK;
            for (size_t j = 0; j < st->nmoves && !rc; j++) {
                size_t i = set_index(p, st->moves[j].set);
                if (i == (size_t)-1)
                    return pipe_scene_fail(err, d, st->moves[j].loc, KIRI_ERR_INVALID,
                                           "steps[%zu]: that set was not built", k);
                pipe_set_info *s = &p->sets[i];
                for (int a = 0; a < 3; a++)
                    s->move[a] += st->moves[j].d[a];
                double zero[3] = {0, 0, 0};
                rc = physics_set_target(p->pd, &p->built[i], s->has_to ? zero : s->move, s->has_to,
                                        s->has_to ? s->move : zero, err);
            }
            for (size_t j = 0; j < st->nsets && !rc; j++) {
                const scene_set *e = &st->sets[j];
                size_t i = set_index(p, e->set);
                if (i == (size_t)-1)
                    return pipe_scene_fail(err, d, e->loc, KIRI_ERR_INVALID,
                                           "steps[%zu]: that set was not built", k);
                pipe_set_info *s = &p->sets[i];
                if (e->has_weight && !(rc = physics_set_weight(p->pd, &p->built[i], e->weight, err)))
                    s->weight = e->weight;
                if (!rc && e->has_range &&
                    !(rc = physics_set_range(p->pd, &p->built[i], e->range[0], e->range[1], err)))
                    s->lo = e->range[0], s->hi = e->range[1];
            }
            if (rc || (rc = pipe_solve_once(p, ++runs, extra, err)))
                return rc;
            if (p->rep.stop == PD_STOP_CANCELLED)
                return KIRI_OK;
        }
    }
    return KIRI_OK;
}

/* The handles' vertices and targets, for the measures. */
static int measure(pipeline *p, kiri_error *err)
{
    size_t n = 0;
    for (size_t i = 0; i < p->nsets; i++)
        if (p->sets[i].type == PHYSICS_SET_HANDLE)
            n += p->built[i].nverts;
    uint32_t *h = kiri_malloc((n ? n : 1) * sizeof *h);
    double *t = kiri_malloc((n ? 3 * n : 1) * sizeof *t);
    if (!h || !t) {
        kiri_free(h);
        kiri_free(t);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    }
    size_t k = 0;
    double pull = 0;
    for (size_t i = 0; i < p->nsets; i++) {
        const pipe_set_info *s = &p->sets[i];
        const physics_set_built *b = &p->built[i];
        if (s->type != PHYSICS_SET_HANDLE)
            continue;
        double off[3];
        for (int a = 0; a < 3; a++)
            off[a] = s->has_to ? s->move[a] - b->centroid[a] : s->move[a];
        pull = fmax(pull, sqrt(off[0] * off[0] + off[1] * off[1] + off[2] * off[2]));
        for (size_t j = 0; j < b->nverts; j++, k++) {
            h[k] = b->verts[j];
            for (int a = 0; a < 3; a++)
                t[3 * k + a] = b->start[3 * j + a] + off[a];
        }
    }
    int rc = physics_measure_shape(&p->sheet.m, NULL, h, n, t, pull, &p->meas, err);
    kiri_free(h);
    kiri_free(t);
    return rc;
}

/* Flag the fixed and handle vertices the sets hold, for the OBJ. */
static void mark(pipeline *p)
{
    mesh *m = &p->sheet.m;
    for (uint32_t v = 0; v < m->nv; v++)
        m->vflags[v] &= ~(uint32_t)(MESH_VF_FIXED | MESH_VF_HANDLE);
    p->n_fixed = p->n_handles = 0;
    for (size_t i = 0; i < p->nsets; i++) {
        const physics_set_built *b = &p->built[i];
        uint32_t flag = b->type == PHYSICS_SET_FIXED    ? MESH_VF_FIXED
                        : b->type == PHYSICS_SET_HANDLE ? MESH_VF_HANDLE
                                                        : 0;
        if (!flag)
            continue;
        for (size_t j = 0; j < b->nverts; j++) {
            uint32_t v = b->verts[j];
            if (!(m->vflags[v] & flag)) {
                m->vflags[v] |= flag;
                if (flag == MESH_VF_FIXED)
                    p->n_fixed++;
                else
                    p->n_handles++;
            }
        }
    }
    p->n_creases = 0;
    for (size_t e = 0; e < m->nh / 2; e++)
        p->n_creases += !mesh_edge_deleted(m, (uint32_t)e) && (m->eflags[e] & MESH_EF_CREASE);
}

int pipe_run_built(pipeline *p, const pipe_options *o, const double *warm, int with_steps,
                   kiri_error *err)
{
    const scene_desc *d = p->desc;
    mesh *m = &p->sheet.m;
    int rc;
    double t0 = pipe_now_ms();
    physics_material_set ms[PHYSICS_MAX_MATERIAL_SETS];
    size_t nms = 0;
    if (d->material) {
        const physics_material *mat = physics_material_find(d->material);
        if (!mat)
            return pipe_scene_fail(err, d, d->material_loc, KIRI_ERR_PARSE, "unknown material '%s'",
                                   d->material);
        physics_material_sets(mat, ms, &nms);
    }
    if ((rc = list_sets(p, ms, nms, err)))
        return rc;
    p->x0 = kiri_malloc((m->nv ? 3 * m->nv : 1) * sizeof *p->x0);
    double *start = kiri_malloc((m->nv ? 3 * m->nv : 1) * sizeof *start);
    if (!p->x0 || !start) {
        kiri_free(start);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    }
    memcpy(p->x0, m->x, 3 * m->nv * sizeof *p->x0);
    physics_start_shape(m, d->perturb, start);
    if ((rc = physics_measures_init(&p->rm, m, err))) {
        kiri_free(start);
        return rc;
    }
    p->pd = physics_solver_new(m, warm ? warm : start, err);
    kiri_free(start);
    if (!p->pd)
        return err ? err->status : KIRI_ERR_NOMEM;
    p->off = kiri_calloc(p->nsets ? p->nsets : 1, 1);
    if (!p->off)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    pipe_count(&p->stats, PIPE_CONSTRAINTS, t0);
    if ((rc = build_sets(p, ms, err)))
        return rc;
    pipe_settings(p, o);
    t0 = pipe_now_ms();
    double g[3] = {d->gravity[0], d->gravity[1], d->gravity[2]};
    int has_g = g[0] != 0 || g[1] != 0 || g[2] != 0;
    if (has_g || p->dynamic_steps > 0) {
        if ((rc = physics_add_masses(p->pd, m, &p->rm, has_g ? g : NULL, err)))
            return rc;
    }
    if (p->dynamic_steps > 0) {
        double dt = d->solve.has_dt ? d->solve.dt : 0.01;
        double damping = d->solve.has_damping ? d->solve.damping : 0.02;
        if ((rc = pd_set_mode(p->pd, PD_DYNAMIC, dt, damping, err)))
            return rc;
    }
    pipe_count(&p->stats, PIPE_CONSTRAINTS, t0);
    if ((rc = pipe_solve_once(p, 0, p->stats.last & ((1u << PIPE_ANALYSE) - 1), err)))
        return rc;
    if (with_steps && p->rep.stop != PD_STOP_CANCELLED && (rc = run_steps(p, o, err)))
        return rc;
    return pipe_finish(p, err);
}

int pipe_finish(pipeline *p, kiri_error *err)
{
    mesh *m = &p->sheet.m;
    memcpy(m->x, pd_positions(p->pd), 3 * m->nv * sizeof *m->x);
    mark(p);
    return measure(p, err);
}

int pipe_rebuild(pipeline *p, scene_desc *desc, int same_sheet, const mesh *const *reuse, int fresh,
                 const pipe_options *o, kiri_error *err)
{
    pipeline next;
    memset(&next, 0, sizeof next);
    next.desc = desc;
    next.stats = p->stats;
    next.preset_live = fresh ? -1 : p->preset_live;
    next.accel_live = fresh ? -1 : p->accel_live;
    int rc = KIRI_OK;
    double *warm = NULL;
    if (same_sheet) {
        /* the same sheet, back at its placed start, the old solution as the warm start */
        const mesh *m = &p->sheet.m;
        warm = kiri_malloc((m->nv ? 3 * m->nv : 1) * sizeof *warm);
        if (!warm)
            rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
        else
            memcpy(warm, m->x, 3 * m->nv * sizeof *warm);
        next.sheet = p->sheet;
        memset(&p->sheet, 0, sizeof p->sheet);
        mesh_init(&p->sheet.m);
        if (!rc)
            memcpy(next.sheet.m.x, p->x0, 3 * next.sheet.m.nv * sizeof *p->x0);
    } else {
        rc = pipe_build_sheet(desc, &next.sheet, reuse, &next.stats, err);
    }
    if (!rc)
        rc = pipe_run_built(&next, o, warm, !same_sheet, err);
    if (!rc)
        rc = pipe_list_files(&next, err);
    next.opt = NULL;
    if (rc) {
        if (same_sheet) { /* hand the sheet back as it was, its solution too */
            p->sheet = next.sheet;
            memset(&next.sheet, 0, sizeof next.sheet);
            mesh_init(&next.sheet.m);
            if (warm)
                memcpy(p->sheet.m.x, warm, 3 * p->sheet.m.nv * sizeof *warm);
        }
        kiri_free(warm);
        p->stats = next.stats;
        next.desc = NULL; /* the caller's to free */
        pipe_release(&next);
        return rc;
    }
    kiri_free(warm);
    if (p->desc == desc)
        p->desc = NULL; /* the same scene goes on in next */
    if (!fresh) { /* the same scene's exports are still the last written */
        next.obj_written = p->obj_written, p->obj_written = NULL;
        next.layout_written = p->layout_written, p->layout_written = NULL;
        next.layout_stats = p->layout_stats;
    }
    pipe_release(p);
    *p = next;
    return KIRI_OK;
}

int pipe_run_scene(pipeline *p, scene_desc *desc, const pipe_options *o, kiri_error *err)
{
    kiri_error_clear(err);
    pipe_options def;
    if (!o) {
        pipe_options_default(&def);
        o = &def;
    }
    p->stats.last = 0;
    memset(p->stats.last_ms, 0, sizeof p->stats.last_ms);
    int rc = pipe_rebuild(p, desc, 0, NULL, 1, o, err);
    if (rc)
        scene_free(&desc);
    return rc;
}

/* ---- exports ------------------------------------------------------------- */

int pipe_export(pipeline *p, const char *obj_path, kiri_error *err)
{
    kiri_error_clear(err);
    if (!p->desc)
        return kiri_fail(err, KIRI_ERR_INVALID, "nothing to export: no scene has run");
    double t0 = pipe_now_ms();
    p->stats.last &= ~(1u << PIPE_EXPORT);
    p->stats.last_ms[PIPE_EXPORT] = 0;
    const char *obj = obj_path ? obj_path : p->desc->export_obj;
    int rc = KIRI_OK;
    if (obj) {
        rc = !strcmp(obj, "-") ? mesh_obj_write_stream(&p->sheet.m, stdout, "<stdout>", err)
                               : mesh_obj_write(&p->sheet.m, obj, err);
        if (!rc) {
            kiri_free(p->obj_written);
            p->obj_written = kiri_strdup(obj);
        }
    }
    const char *layout = p->desc->export_layout;
    if (!rc && layout) {
        mesh_layout_options lo = mesh_layout_options_default();
        /* in the first pattern's units: the inverse of its fit */
        const pipe_pattern *pp = p->sheet.npats ? &p->sheet.pats[0] : NULL;
        if (pp && pp->doc && pp->doc->nshapes) {
            if (!affine2_invert(pp->t, lo.transform)) {
                lo.has_transform = 1;
                const svg_doc *doc = pp->doc;
                if (doc->width_mm > 0 && doc->vb_w > 0 && fabs(doc->width_mm - doc->vb_w) <= 1e-9 * doc->vb_w)
                    lo.unit = "mm";
            }
        }
        rc = mesh_layout_write(&p->sheet.m, layout, &lo, &p->layout_stats, err);
        if (!rc) {
            kiri_free(p->layout_written);
            p->layout_written = kiri_strdup(layout);
        }
    }
    pipe_count(&p->stats, PIPE_EXPORT, t0);
    return rc;
}

/* ---- what it holds ------------------------------------------------------- */

const scene_desc *pipe_scene(const pipeline *p) { return p->desc; }
const mesh *pipe_sheet(const pipeline *p) { return &p->sheet.m; }
const pd_report *pipe_report(const pipeline *p) { return &p->rep; }
const physics_measure *pipe_measure(const pipeline *p) { return &p->meas; }
const pipe_stats *pipe_get_stats(const pipeline *p) { return &p->stats; }
size_t pipe_nmeshes(const pipeline *p) { return p->sheet.nm; }
const pipe_mesh_info *pipe_mesh_at(const pipeline *p, size_t i) { return &p->sheet.minfo[i]; }
size_t pipe_nsets(const pipeline *p) { return p->nsets; }
const pipe_set_info *pipe_set_at(const pipeline *p, size_t i) { return &p->sets[i]; }
size_t pipe_nsolves(const pipeline *p) { return p->nsolves; }
const pipe_solve_info *pipe_solve_at(const pipeline *p, size_t i) { return &p->solves[i]; }
int pipe_constraint_count(const pipeline *p) { return p->pd ? pd_constraint_count(p->pd) : 0; }
size_t pipe_n_fixed(const pipeline *p) { return p->n_fixed; }
size_t pipe_n_handles(const pipeline *p) { return p->n_handles; }
size_t pipe_n_creases(const pipeline *p) { return p->n_creases; }
size_t pipe_components(const pipeline *p) { return p->sheet.components; }
size_t pipe_nwarnings(const pipeline *p) { return p->sheet.nwarnings; }
const kiri_error *pipe_warning_at(const pipeline *p, size_t i) { return &p->sheet.warnings[i]; }
const char *pipe_material_name(const pipeline *p)
{
    return p->desc && p->desc->material ? p->desc->material : "none";
}
const char *pipe_obj_written(const pipeline *p) { return p->obj_written; }
const char *pipe_layout_written(const pipeline *p) { return p->layout_written; }
const mesh_layout_stats *pipe_layout_stats(const pipeline *p) { return &p->layout_stats; }

/* ---- shape figures ------------------------------------------------------- */

/* The smallest eigenvalue's eigenvector of a symmetric 3x3 (Jacobi sweeps). */
static void smallest_axis(double a[3][3], double n[3])
{
    double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int sweep = 0; sweep < 50; sweep++) {
        double off = fabs(a[0][1]) + fabs(a[0][2]) + fabs(a[1][2]);
        if (off < 1e-300)
            break;
        for (int pi = 0; pi < 2; pi++)
            for (int q = pi + 1; q < 3; q++) {
                if (fabs(a[pi][q]) < 1e-300)
                    continue;
                double th = 0.5 * atan2(2 * a[pi][q], a[q][q] - a[pi][pi]);
                double c = cos(th), s = sin(th);
                for (int k = 0; k < 3; k++) { /* A = J^T A J */
                    double akp = a[k][pi], akq = a[k][q];
                    a[k][pi] = c * akp - s * akq, a[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = a[pi][k], aqk = a[q][k];
                    a[pi][k] = c * apk - s * aqk, a[q][k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = v[k][pi], vkq = v[k][q];
                    v[k][pi] = c * vkp - s * vkq, v[k][q] = s * vkp + c * vkq;
                }
            }
    }
    int best = 0;
    for (int k = 1; k < 3; k++)
        if (a[k][k] < a[best][best])
            best = k;
    for (int k = 0; k < 3; k++)
        n[k] = v[k][best];
}

void pipe_shape_of(const pipeline *p, pipe_shape *out)
{
    memset(out, 0, sizeof *out);
    const mesh *m = &p->sheet.m;
    if (!m->nv)
        return;
    double lo[3], hi[3], c[3] = {0, 0, 0};
    mesh_bbox(m, lo, hi);
    for (int a = 0; a < 3; a++)
        out->bbox[a] = hi[a] - lo[a];
    for (size_t v = 0; v < m->nv; v++)
        for (int a = 0; a < 3; a++)
            c[a] += m->x[3 * v + a] / (double)m->nv;
    double cov[3][3] = {{0}};
    for (size_t v = 0; v < m->nv; v++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                cov[a][b] += (m->x[3 * v + a] - c[a]) * (m->x[3 * v + b] - c[b]);
    double n[3];
    smallest_axis(cov, n);
    double dmin = INFINITY, dmax = -INFINITY;
    for (size_t v = 0; v < m->nv; v++) {
        double d = 0;
        for (int a = 0; a < 3; a++)
            d += (m->x[3 * v + a] - c[a]) * n[a];
        dmin = fmin(dmin, d), dmax = fmax(dmax, d);
    }
    out->thickness = dmax - dmin;
    /* quads whose rest corners are right angles: their corners now */
    const double deg = 180 / 3.14159265358979323846;
    for (uint32_t f = 0; f < m->nf; f++) {
        if (mesh_face_deleted(m, f) || mesh_face_degree(m, f) != 4)
            continue;
        uint32_t vs[4];
        int k = 0;
        MESH_FOR_FACE_HE(m, f, h) vs[k++] = m->he_to[h];
        int right = 1;
        double worst = 0;
        for (int i = 0; i < 4 && right; i++) {
            uint32_t a = vs[(i + 3) % 4], b = vs[i], cc = vs[(i + 1) % 4];
            const double *ra = &m->rest[2 * a], *rb = &m->rest[2 * b], *rc = &m->rest[2 * cc];
            double u0 = ra[0] - rb[0], u1 = ra[1] - rb[1], w0 = rc[0] - rb[0], w1 = rc[1] - rb[1];
            double cr = fabs(u0 * w0 + u1 * w1) / (hypot(u0, u1) * hypot(w0, w1));
            right = cr < 1e-6;
            double p3[3], q3[3];
            for (int t = 0; t < 3; t++)
                p3[t] = m->x[3 * a + t] - m->x[3 * b + t], q3[t] = m->x[3 * cc + t] - m->x[3 * b + t];
            double dot = p3[0] * q3[0] + p3[1] * q3[1] + p3[2] * q3[2];
            double np = sqrt(p3[0] * p3[0] + p3[1] * p3[1] + p3[2] * p3[2]);
            double nq = sqrt(q3[0] * q3[0] + q3[1] * q3[1] + q3[2] * q3[2]);
            if (np > 0 && nq > 0)
                worst = fmax(worst, fabs(acos(fmax(-1, fmin(1, dot / (np * nq)))) * deg - 90));
        }
        if (right)
            out->max_right_angle_error = fmax(out->max_right_angle_error, worst);
    }
}
