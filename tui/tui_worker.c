/* tui_worker.c - the front end's worker thread: the one caller of the
 * pipeline. It takes the queued commands in batches, applies the edits
 * (each the pipeline's shortest path), runs one solve for the lot, and
 * publishes a snapshot for the screen; a command queued meanwhile cancels
 * the solve running, which the next batch resumes warm. */
#include "tui/tui_int.h"

#include "base/threads.h"
#include "mesh/mesh.h"
#include "scene/scene.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void wake(tui_app *a)
{
    char b = 1;
    ssize_t r = write(a->wake_fd[1], &b, 1); /* a full pipe already wakes the screen */
    (void)r;
}

void tui_snap_free(tui_snap *s)
{
    free(s->meshes);
    free(s->patterns);
    free(s->sets);
    free(s->files);
    free(s->x);
    free(s->edges);
    free(s->eboundary);
    free(s->vmark);
    s->meshes = NULL, s->patterns = NULL, s->sets = NULL, s->files = NULL;
    s->x = NULL, s->edges = NULL, s->eboundary = NULL, s->vmark = NULL;
    s->nmeshes = s->npatterns = s->nsets = s->nfiles = s->nv = s->ne = 0;
}

void tui_push(tui_app *a, const tui_cmd *c)
{
    pthread_mutex_lock(&a->q_mu);
    if (a->nq == a->capq) {
        size_t cap = a->capq ? 2 * a->capq : 16;
        tui_cmd *q = realloc(a->q, cap * sizeof *q);
        if (!q) {
            pthread_mutex_unlock(&a->q_mu);
            return;
        }
        a->q = q, a->capq = cap;
    }
    a->q[a->nq++] = *c;
    atomic_store(&a->cancel, 1);
    pthread_cond_signal(&a->q_cv);
    pthread_mutex_unlock(&a->q_mu);
}

/* ---- the snapshot ----------------------------------------------------------- */

static void copy_str(char *dst, size_t size, const char *src) { snprintf(dst, size, "%s", src ? src : ""); }

/* Copy what the pipeline holds into a fresh snapshot, then swap it in. */
static void snap_publish(tui_app *a, const kiri_error *err, const char *note)
{
    const pipeline *p = a->p;
    tui_snap n = {0};
    const scene_desc *d = pipe_scene(p);
    const mesh *m = pipe_sheet(p);
    int ok = 1;
    n.loaded = d != NULL && m && m->nv > 0;
    if (n.loaded) {
        n.nmeshes = pipe_nmeshes(p);
        n.nsets = pipe_nsets(p);
        for (size_t i = 0; i < d->nmeshes; i++)
            n.npatterns += d->meshes[i].npatterns;
        n.nfiles = pipe_nfiles(p);
        n.meshes = calloc(n.nmeshes + 1, sizeof *n.meshes);
        n.patterns = calloc(n.npatterns + 1, sizeof *n.patterns);
        n.sets = calloc(n.nsets + 1, sizeof *n.sets);
        n.files = calloc(n.nfiles + 1, sizeof *n.files);
        size_t ne = 0;
        for (size_t e = 0; e < mesh_edge_slots(m); e++)
            ne += !mesh_edge_deleted(m, (uint32_t)e);
        n.nv = m->nv, n.ne = ne;
        n.x = malloc((3 * n.nv + 1) * sizeof *n.x);
        n.edges = malloc((2 * ne + 1) * sizeof *n.edges);
        n.eboundary = malloc(ne + 1);
        n.vmark = calloc(n.nv + 1, 1);
        ok = n.meshes && n.patterns && n.sets && n.files && n.x && n.edges && n.eboundary && n.vmark;
    }
    if (n.loaded && ok) {
        for (size_t i = 0; i < n.nmeshes; i++) {
            const pipe_mesh_info *mi = pipe_mesh_at(p, i);
            copy_str(n.meshes[i].name, TUI_NAME, mi->name);
            n.meshes[i].vertices = mi->vertices;
            n.meshes[i].faces = mi->faces;
            n.meshes[i].components = mi->components;
        }
        size_t k = 0;
        for (size_t i = 0; i < d->nmeshes; i++)
            for (size_t j = 0; j < d->meshes[i].npatterns; j++, k++) {
                copy_str(n.patterns[k].file, TUI_PATH, d->meshes[i].patterns[j].file);
                copy_str(n.patterns[k].mesh, TUI_NAME, d->meshes[i].name);
                n.patterns[k].mode = d->meshes[i].patterns[j].mode;
            }
        for (size_t i = 0; i < n.nsets; i++) {
            const pipe_set_info *si = pipe_set_at(p, i);
            tui_set_row *r = &n.sets[i];
            copy_str(r->name, TUI_NAME, si->name);
            r->type = si->type;
            r->elements = si->elements;
            r->weight = si->weight, r->lo = si->lo, r->hi = si->hi;
            memcpy(r->move, si->move, sizeof r->move);
            r->has_to = si->has_to;
            r->enabled = pipe_set_is_enabled(p, i);
            r->scene_index = si->scene_index;
        }
        for (size_t i = 0; i < n.nfiles; i++)
            copy_str(n.files[i], TUI_PATH, pipe_file_at(p, i));
        memcpy(n.x, m->x, 3 * n.nv * sizeof *n.x);
        size_t j = 0;
        for (size_t e = 0; e < mesh_edge_slots(m); e++) {
            if (mesh_edge_deleted(m, (uint32_t)e))
                continue;
            n.edges[2 * j] = m->he_to[2 * e];
            n.edges[2 * j + 1] = m->he_to[2 * e + 1];
            n.eboundary[j] = (uint8_t)mesh_edge_is_boundary(m, (uint32_t)e);
            j++;
        }
        for (size_t v = 0; v < n.nv; v++)
            n.vmark[v] = (m->vflags[v] & MESH_VF_FIXED) ? 1 : (m->vflags[v] & MESH_VF_HANDLE) ? 2 : 0;
        double lo[2], hi[2];
        mesh_rest_bbox(m, lo, hi);
        n.size = fmax(hi[0] - lo[0], hi[1] - lo[1]);
        if (!(n.size > 0))
            n.size = 1;
        const pd_report *rep = pipe_report(p);
        n.dynamic = d->solve.mode == SCENE_DYNAMIC;
        n.iteration = rep->iterations;
        n.energy = rep->energy;
        n.max_violation = rep->max_violation;
        n.ms_per_iter = rep->iterations > 0 ? 1e3 * rep->t_total / rep->iterations : 0;
        n.stop = rep->stop;
    } else if (n.loaded) {
        tui_snap_free(&n);
        n.loaded = 0;
    }
    n.preset = pipe_preset(p);
    n.accel = pipe_accel(p);
    const pipe_stats *st = pipe_get_stats(p);
    pipe_stages_text(st->last, n.last_stages, sizeof n.last_stages);
    for (int s = 0; s < PIPE_NSTAGES; s++)
        if (st->last & (1u << s))
            n.last_ms += st->last_ms[s];

    pthread_mutex_lock(&a->snap_mu);
    tui_snap *s = &a->snap;
    n.gen = s->gen + 1;
    n.solves = s->solves;
    n.written_ino = s->written_ino;
    n.written_mtime_ns = s->written_mtime_ns;
    if (!n.loaded) { /* keep the last good state on screen */
        tui_snap keep = *s;
        keep.gen = n.gen;
        keep.preset = n.preset, keep.accel = n.accel;
        n = keep;
    } else {
        tui_snap_free(s);
    }
    n.busy = 0;
    if (err && err->status != KIRI_OK) {
        kiri_error_format(err, n.error, sizeof n.error);
        copy_str(n.error_file, TUI_PATH, err->file);
    } else if (err) {
        n.error[0] = n.error_file[0] = 0;
    } else {
        copy_str(n.error, sizeof n.error, s->error);
        copy_str(n.error_file, TUI_PATH, s->error_file);
    }
    if (note)
        copy_str(n.note, sizeof n.note, note);
    else
        copy_str(n.note, sizeof n.note, s->note);
    *s = n;
    pthread_mutex_unlock(&a->snap_mu);
    wake(a);
}

static void snap_busy(tui_app *a, int busy, int solved)
{
    pthread_mutex_lock(&a->snap_mu);
    a->snap.busy = busy;
    a->snap.solves += solved;
    a->snap.gen++;
    pthread_mutex_unlock(&a->snap_mu);
    wake(a);
}

/* The solver's progress: positions and figures for the preview, at most
 * about 30 times a second; never waits for the screen. */
static int on_progress(void *data, const pipe_progress *pr)
{
    tui_app *a = data;
    int iteration = pr->iteration;
    double energy = pr->energy, seconds = pr->seconds;
    if (iteration > 1 && seconds - a->last_progress < 0.03 && seconds >= a->last_progress)
        return 0;
    a->last_progress = seconds;
    const double *x = pipe_live_positions(pr->live ? pr->live : a->p);
    const mesh *m = pipe_sheet(a->p);
    if (pthread_mutex_trylock(&a->snap_mu) != 0)
        return 0;
    tui_snap *s = &a->snap;
    s->iteration = iteration;
    s->energy = energy;
    s->ms_per_iter = iteration > 0 ? 1e3 * seconds / iteration : 0;
    if (x && s->x && m && m->nv == s->nv)
        memcpy(s->x, x, 3 * s->nv * sizeof *s->x);
    s->gen++;
    pthread_mutex_unlock(&a->snap_mu);
    wake(a);
    return 0;
}

/* ---- commands ----------------------------------------------------------------- */

static void touch(tui_app *a, size_t set, unsigned what)
{
    if (set >= pipe_nsets(a->p))
        return;
    const char *name = pipe_set_at(a->p, set)->name;
    for (size_t i = 0; i < a->ntouched; i++)
        if (!strcmp(a->touched[i], name)) {
            a->touched_what[i] |= what;
            return;
        }
    char(*t)[TUI_NAME] = realloc(a->touched, (a->ntouched + 1) * sizeof *t);
    if (!t)
        return;
    a->touched = t;
    unsigned *w = realloc(a->touched_what, (a->ntouched + 1) * sizeof *w);
    if (!w)
        return;
    a->touched_what = w;
    copy_str(a->touched[a->ntouched], TUI_NAME, name);
    a->touched_what[a->ntouched++] = what;
}

/* Three significant digits, so that weights stay readable and written back as shown. */
static double round3(double w)
{
    if (!(w > 0) || !isfinite(w))
        return w;
    double e = pow(10, floor(log10(w)) - 2);
    return round(w / e) * e;
}

struct batch {
    int solve, restart, export, write, load;
    char load_path[TUI_PATH];
    char **changed;
    size_t nchanged;
    char note[256];
};

static void add_changed(struct batch *b, const char *paths)
{
    const char *s = paths;
    while (*s) {
        const char *e = strchr(s, '\n');
        size_t len = e ? (size_t)(e - s) : strlen(s);
        if (len) {
            int dup = 0;
            for (size_t i = 0; i < b->nchanged; i++)
                dup |= strlen(b->changed[i]) == len && !strncmp(b->changed[i], s, len);
            char **c = dup ? b->changed : realloc(b->changed, (b->nchanged + 1) * sizeof *c);
            if (!dup && c) {
                b->changed = c;
                if ((c[b->nchanged] = malloc(len + 1))) {
                    memcpy(c[b->nchanged], s, len);
                    c[b->nchanged++][len] = 0;
                }
            }
        }
        s += len + (e != NULL);
    }
}

/* Apply one edit; the first failure is kept in err. */
static void apply(tui_app *a, const tui_cmd *c, struct batch *b, kiri_error *err)
{
    pipeline *p = a->p;
    kiri_error e = {0};
    int st = KIRI_OK;
    const pipe_set_info *si = c->set < pipe_nsets(p) ? pipe_set_at(p, c->set) : NULL;
    switch (c->kind) {
    case TUI_CMD_LOAD:
        b->load = 1;
        copy_str(b->load_path, TUI_PATH, c->path);
        return;
    case TUI_CMD_FILES: add_changed(b, c->path); return;
    case TUI_CMD_PRESET:
        pipe_set_preset(p, (pipe_preset(p) + 1) % 3);
        b->solve = 1;
        return;
    case TUI_CMD_ACCEL:
        pipe_set_accel(p, !pipe_accel(p));
        b->solve = 1;
        return;
    case TUI_CMD_RESTART: b->restart = 1; return;
    case TUI_CMD_EXPORT: b->export = 1; return;
    case TUI_CMD_WRITE: b->write = 1; return;
    default: break;
    }
    if (!si)
        return;
    switch (c->kind) {
    case TUI_CMD_WEIGHT: {
        double w = si->weight > 0 ? round3(si->weight * c->v[0]) : (c->v[0] > 1 ? 1 : 0);
        st = pipe_set_weight(p, c->set, w, &e);
        touch(a, c->set, 1);
        break;
    }
    case TUI_CMD_RANGE: {
        if (!physics_set_type_has_range(si->type)) {
            snprintf(b->note, sizeof b->note, "%s takes no range", si->name);
            return;
        }
        double lo = si->lo - c->v[0], hi = si->hi + c->v[0];
        if (lo < 0)
            lo = 0;
        if (lo > hi) /* shrunk past its middle: a point */
            lo = hi = 0.5 * (si->lo + si->hi);
        lo = round(lo * 1e6) / 1e6, hi = round(hi * 1e6) / 1e6;
        st = pipe_set_range(p, c->set, lo, hi, &e);
        touch(a, c->set, 2);
        break;
    }
    case TUI_CMD_TOGGLE: st = pipe_set_enabled(p, c->set, !pipe_set_is_enabled(p, c->set), &e); break;
    case TUI_CMD_MOVE:
        if (si->type != PHYSICS_SET_HANDLE) {
            snprintf(b->note, sizeof b->note, "%s is not a handle set", si->name);
            return;
        }
        st = pipe_move_handle(p, c->set, c->v, &e);
        touch(a, c->set, 4);
        break;
    default: return;
    }
    if (st != KIRI_OK && err->status == KIRI_OK)
        *err = e;
    b->solve = 1;
}

static int is_scene_file(const tui_app *a, const char *path) { return !strcmp(path, a->scene_path); }

/* Run a batch: load, or the update for changed files, or a restart, or a
 * solve; then export and write as asked. */
static void run_batch(tui_app *a, struct batch *b)
{
    kiri_error err = {0}, e2 = {0};
    pipe_options o;
    pipe_options_default(&o);
    o.progress = on_progress;
    o.progress_data = a;
    o.cancel = &a->cancel;
    a->last_progress = -1;
    int solved = 0, loaded = pipe_scene(a->p) != NULL;
    char note[300] = "";
    if (b->note[0])
        copy_str(note, sizeof note, b->note);
    if (!loaded && (b->load || b->nchanged)) {
        scene_desc *d = NULL;
        snap_busy(a, 1, 0);
        if (!scene_load(a->scene_path, &d, &err) && !pipe_run_scene(a->p, d, &o, &err))
            solved = 1;
    } else if (loaded && b->nchanged) {
        scene_desc *d = NULL;
        int scene_changed = 0;
        for (size_t i = 0; i < b->nchanged; i++)
            scene_changed |= is_scene_file(a, b->changed[i]);
        snap_busy(a, 1, 0);
        if (!scene_changed || !scene_load(a->scene_path, &d, &err)) {
            if (!pipe_update(a->p, d, (const char *const *)b->changed, b->nchanged, &o, &err))
                solved = 1;
        }
    } else if (loaded && b->restart) {
        snap_busy(a, 1, 0);
        solved = !pipe_restart(a->p, &o, &err);
    } else if (loaded && (b->solve || a->need_solve)) {
        snap_busy(a, 1, 0);
        solved = !pipe_solve(a->p, &o, &err);
    }
    if (solved)
        a->need_solve = pipe_report(a->p)->stop == PD_STOP_CANCELLED;
    else if (err.status != KIRI_OK)
        a->need_solve = 0;
    if (b->export && pipe_scene(a->p)) {
        if (pipe_export(a->p, NULL, &e2) && err.status == KIRI_OK)
            err = e2;
        else if (e2.status == KIRI_OK)
            snprintf(note, sizeof note, "exported %s%s%s",
                     pipe_obj_written(a->p) ? pipe_obj_written(a->p) : "nothing",
                     pipe_layout_written(a->p) ? " and " : "",
                     pipe_layout_written(a->p) ? pipe_layout_written(a->p) : "");
    }
    if (b->write && pipe_scene(a->p)) {
        size_t n = 0;
        kiri_error_clear(&e2);
        if (tui_write_back(a->scene_path, a->p, a->touched, a->touched_what, a->ntouched, &n, &e2)) {
            if (err.status == KIRI_OK)
                err = e2;
        } else {
            snprintf(note, sizeof note, "wrote %zu value%s to %s", n, n == 1 ? "" : "s", a->scene_path);
            struct stat sb;
            if (n && !stat(a->scene_path, &sb)) {
                pthread_mutex_lock(&a->snap_mu);
                a->snap.written_ino = (unsigned long)sb.st_ino;
                a->snap.written_mtime_ns = (long long)sb.st_mtim.tv_sec * 1000000000LL + sb.st_mtim.tv_nsec;
                pthread_mutex_unlock(&a->snap_mu);
            }
        }
    }
    if (solved)
        snap_busy(a, 1, 1);
    int any = b->load || b->nchanged || b->restart || b->solve || b->export || b->write || solved ||
              err.status != KIRI_OK;
    if (any)
        snap_publish(a, (b->load || b->nchanged || err.status) ? &err : NULL, note[0] ? note : NULL);
}

static void *worker_main(void *data)
{
    tui_app *a = data;
    for (;;) {
        pthread_mutex_lock(&a->q_mu);
        while (!a->nq && !a->need_solve && !a->quit)
            pthread_cond_wait(&a->q_cv, &a->q_mu);
        if (a->quit) {
            pthread_mutex_unlock(&a->q_mu);
            break;
        }
        size_t n = a->nq;
        tui_cmd *cmds = NULL;
        if (n && (cmds = malloc(n * sizeof *cmds)))
            memcpy(cmds, a->q, n * sizeof *cmds);
        a->nq = 0;
        atomic_store(&a->cancel, 0);
        pthread_mutex_unlock(&a->q_mu);

        pthread_mutex_lock(&a->pipe_mu);
        struct batch b = {0};
        kiri_error err = {0};
        for (size_t i = 0; cmds && i < n; i++)
            apply(a, &cmds[i], &b, &err);
        run_batch(a, &b);
        if (err.status != KIRI_OK)
            snap_publish(a, &err, NULL);
        pthread_mutex_unlock(&a->pipe_mu);
        for (size_t i = 0; i < b.nchanged; i++)
            free(b.changed[i]);
        free(b.changed);
        free(cmds);
    }
    return NULL;
}

int tui_worker_start(tui_app *a, kiri_error *err)
{
    sigset_t all, old;
    sigfillset(&all);
    /* the screen's thread takes SIGWINCH and SIGINT; the worker (and the
     * solver's threads it starts) none */
    pthread_sigmask(SIG_SETMASK, &all, &old);
    int rc = pthread_create(&a->worker, NULL, worker_main, a);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (rc)
        return kiri_fail(err, KIRI_ERR_NOMEM, "cannot start the worker thread");
    return KIRI_OK;
}

void tui_worker_stop(tui_app *a)
{
    pthread_mutex_lock(&a->q_mu);
    a->quit = 1;
    atomic_store(&a->cancel, 1);
    pthread_cond_signal(&a->q_cv);
    pthread_mutex_unlock(&a->q_mu);
    pthread_join(a->worker, NULL);
}
