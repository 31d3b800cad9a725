/* cli_watch.c - `kiri watch SCENE.yaml`: solve and export a scene, then
 * re-solve (only what changed) and export again each time the scene file or
 * a file it reads is saved, one line on stdout per re-solve. */
#include "base/alloc.h"
#include "cli/cli.h"
#include "pipeline/pipeline.h"
#include "pipeline/watch.h"

#include <errno.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void watch_usage_line(FILE *f)
{
    fprintf(f, "usage: kiri watch SCENE.yaml [-o OUT.obj] [--debounce MS] [--preset draft|normal|exact]\n"
               "                  [--iters N] [--threads T] [--once-after N]\n");
}

static void watch_help(FILE *f)
{
    watch_usage_line(f);
    fprintf(f,
            "\nSolve a scene and write its exports (as kiri solve does), then wait: each\n"
            "time the scene file, one of its patterns or an OBJ it reads is saved, redo\n"
            "only the stages the change touches, solve again from the last result, and\n"
            "write the exports again. Editors that replace the file (a temporary renamed\n"
            "over it, vim's backup and write anew, sed -i) are fine; their temporary\n"
            "files are ignored; a burst of saves is one re-solve.\n\n"
            "options:\n"
            "  -o, --output FILE   write the OBJ here instead of export.obj\n"
            "  --debounce MS       collate saves until MS milliseconds pass without one\n"
            "                      (default %d)\n"
            "  --preset P          draft, normal or exact instead of the scene's solve.preset\n"
            "  --iters N           at most N iterations per solve\n"
            "  --threads T         at most T threads (default: all cores)\n"
            "  --once-after N      exit (status 0) after N lines following the first\n"
            "                      (for scripts and tests)\n\n"
            "One line on stdout per solve, at once (line-buffered):\n"
            "  solved FILES stages STAGE=MS,... ms TOTAL iterations N stop WHY energy E\n"
            "      max_violation V vertices N cut_length L obj PATH layout PATH\n"
            "    FILES: what changed, comma-separated (the scene file for the first\n"
            "    solve); STAGE=MS: each stage run and its milliseconds (export included);\n"
            "    obj and layout: the exports written (none without one).\n"
            "  error FILE:LINE:COLUMN: message\n"
            "    the change could not be applied: the last result and its exports stay\n"
            "    as they were, byte for byte; saving the file fixed resumes.\n"
            "  error FILE: gone (keeping the last result)\n"
            "    a file was deleted or moved away; when it comes back it is picked up.\n"
            "  cancelled FILES: a newer save came\n"
            "    a solve stopped for newer content; its re-solve follows.\n"
            "A scene save that names other patterns watches those from then on.\n"
            "SIGINT (Ctrl-C) or SIGTERM ends it: exit 0, no export left half-written.\n\n"
            "exit codes: 0 stopped by a signal or --once-after; 1 the scene file is missing\n"
            "or files cannot be watched; 2 usage error.\n",
            WATCH_DEBOUNCE_MS);
}

enum { OPT_PRESET = 256, OPT_DEBOUNCE, OPT_ITERS, OPT_THREADS, OPT_ONCE_AFTER };

static const struct option watch_options[] = {
    {"help", no_argument, NULL, 'h'},
    {"output", required_argument, NULL, 'o'},
    {"debounce", required_argument, NULL, OPT_DEBOUNCE},
    {"preset", required_argument, NULL, OPT_PRESET},
    {"iters", required_argument, NULL, OPT_ITERS},
    {"threads", required_argument, NULL, OPT_THREADS},
    {"once-after", required_argument, NULL, OPT_ONCE_AFTER},
    {NULL, 0, NULL, 0},
};

struct watch_args {
    const char *scene, *out;
    int debounce;
    long once_after; /* 0: never */
    pipe_options o;
};

static int watch_usage_error(const char *msg, const char *arg)
{
    return cli_usage_error("watch", watch_usage_line, msg, arg);
}

static int watch_number(const cli_args *a, double lo, double hi, double *out)
{
    if (!a->value)
        return watch_usage_error("missing number after", a->typed);
    if (cli_parse_double(a->value, out) || *out < lo || *out > hi || *out != (long)*out) {
        fprintf(stderr, "kiri watch: %s wants a whole number from %g to %g, not '%s'\n", a->typed,
                lo, hi, a->value);
        watch_usage_line(stderr);
        return CLI_USAGE;
    }
    return CLI_OK;
}

static int watch_parse(int argc, char **argv, struct watch_args *wa)
{
    int code = CLI_OK, c;
    cli_args a;
    double num;
    memset(wa, 0, sizeof *wa);
    wa->debounce = WATCH_DEBOUNCE_MS;
    pipe_options_default(&wa->o);
    cli_args_begin(&a, argc, argv, "ho:", watch_options,
                   CLI_ARGS_LONG_EQUALS | CLI_ARGS_SHORT_EQUALS);
    while (code == CLI_OK && (c = cli_args_next(&a)) != CLI_ARG_END) {
        switch (c) {
        case 'h': watch_help(stdout); return CLI_OK;
        case 'o':
            if (!a.value)
                code = watch_usage_error("missing file after", a.typed);
            else if (!strcmp(a.value, "-"))
                code = watch_usage_error("the OBJ cannot go to stdout (the solve lines do):",
                                         a.value);
            wa->out = a.value;
            break;
        case OPT_DEBOUNCE:
            if (!(code = watch_number(&a, 0, 60000, &num)))
                wa->debounce = (int)num;
            break;
        case OPT_PRESET:
            if (!a.value)
                code = watch_usage_error("missing preset after", a.typed);
            else if (!strcmp(a.value, "draft"))
                wa->o.preset = PD_PRESET_DRAFT;
            else if (!strcmp(a.value, "normal"))
                wa->o.preset = PD_PRESET_NORMAL;
            else if (!strcmp(a.value, "exact"))
                wa->o.preset = PD_PRESET_EXACT;
            else
                code = watch_usage_error("--preset is draft, normal or exact, not", a.value);
            break;
        case OPT_ITERS:
            if (!(code = watch_number(&a, 1, 1e9, &num)))
                wa->o.max_iters = (int)num;
            break;
        case OPT_THREADS:
            if (!(code = watch_number(&a, 0, 4096, &num)))
                wa->o.threads = (int)num;
            break;
        case OPT_ONCE_AFTER:
            if (!(code = watch_number(&a, 1, 1e9, &num)))
                wa->once_after = (long)num;
            break;
        case CLI_ARG_OPERAND:
            if (wa->scene)
                code = watch_usage_error("one scene at a time; extra", a.value);
            wa->scene = a.value;
            break;
        default: code = watch_usage_error("unknown option", a.typed);
        }
    }
    if (code != CLI_OK)
        return code;
    if (!wa->scene)
        return watch_usage_error("which scene? (SCENE.yaml)", NULL);
    return -1;
}

/* ---- signals ---------------------------------------------------------------- */

static volatile sig_atomic_t g_stop;
static atomic_int g_cancel;
static watch *g_watch;

/* Stop: the loop checks the flag, a running solve stops at its next
 * iteration, a wait returns at once. */
static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
    atomic_store(&g_cancel, 1);
    watch_wake(g_watch);
}

static void catch_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: a blocking call returns */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* A save while a solve runs cancels it: the content it solves is stale. */
struct live {
    watch *w;
    int newer;
    double checked; /* solve seconds at the last look */
};

static int live_progress(void *data, const pipe_progress *pr)
{
    struct live *l = data;
    if (g_stop)
        return 1;
    if (pr->seconds - l->checked < 0.002 && pr->seconds >= l->checked)
        return 0;
    l->checked = pr->seconds;
    if (watch_pending(l->w, NULL) > 0) {
        l->newer = 1;
        return 1;
    }
    return 0;
}

/* ---- a small list of owned strings ----------------------------------------- */

struct names {
    char **s;
    size_t n, cap;
};

static int names_has(const struct names *l, const char *s)
{
    for (size_t i = 0; i < l->n; i++)
        if (!strcmp(l->s[i], s))
            return 1;
    return 0;
}

static int names_add(struct names *l, const char *s)
{
    if (!s || names_has(l, s))
        return KIRI_OK;
    if (kiri_grow((void **)&l->s, &l->cap, l->n + 1, sizeof *l->s))
        return KIRI_ERR_NOMEM;
    size_t k = strlen(s) + 1;
    if (!(l->s[l->n] = kiri_malloc(k)))
        return KIRI_ERR_NOMEM;
    memcpy(l->s[l->n++], s, k);
    return KIRI_OK;
}

static void names_clear(struct names *l)
{
    for (size_t i = 0; i < l->n; i++)
        kiri_free(l->s[i]);
    l->n = 0;
}

static void names_free(struct names *l)
{
    names_clear(l);
    kiri_free(l->s);
    l->s = NULL;
    l->cap = 0;
}

/* The files a scene description reads, as pipe_nfiles lists them. */
static int names_of_scene(struct names *l, const scene_desc *d)
{
    int rc = names_add(l, d->name);
    for (size_t i = 0; i < d->nmeshes && !rc; i++) {
        rc = names_add(l, d->meshes[i].obj);
        for (size_t k = 0; k < d->meshes[i].npatterns && !rc; k++)
            rc = names_add(l, d->meshes[i].patterns[k].file);
    }
    return rc;
}

/* ---- the lines ---------------------------------------------------------------- */

static void print_error_line(const kiri_error *err)
{
    char buf[1200];
    kiri_error_format(err, buf, sizeof buf);
    printf("error %s\n", buf);
}

static void print_list(const char *const *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        printf("%s%s", i ? "," : "", s[i]);
}

static void print_solved(const pipeline *p, const char *const *what, size_t nwhat, long iterations)
{
    const pipe_stats *st = pipe_get_stats(p);
    const pd_report *rep = pipe_report(p);
    printf("solved ");
    print_list(what, nwhat);
    printf(" stages ");
    double total = 0;
    int any = 0;
    for (int s = 0; s < PIPE_NSTAGES; s++) {
        if (!(st->last >> s & 1))
            continue;
        printf("%s%s=%.3g", any ? "," : "", pipe_stage_name((pipe_stage)s), st->last_ms[s]);
        total += st->last_ms[s];
        any = 1;
    }
    double cut = 0;
    for (size_t i = 0; i < pipe_nmeshes(p); i++)
        cut += pipe_mesh_at(p, i)->cut_length;
    printf("%s ms %.3g iterations %ld stop %s energy %.9g max_violation %.9g vertices %zu "
           "cut_length %.9g obj %s layout %s\n",
           any ? "" : "none", total, iterations, pd_stop_name(rep->stop), rep->energy,
           rep->max_violation, mesh_n_vertices(pipe_sheet(p)),
           cut, pipe_obj_written(p) ? pipe_obj_written(p) : "none",
           pipe_layout_written(p) ? pipe_layout_written(p) : "none");
}

/* ---- the loop ----------------------------------------------------------------- */

struct session {
    struct watch_args *wa;
    pipeline *p;
    watch *w;
    struct live live;
    int ready;           /* the pipeline holds a scene */
    int reload;          /* read the scene file again at the next change */
    struct names retry;  /* files of a change that failed: sent again with the next */
    struct names extra;  /* files of a scene that loaded but failed: watched too */
    long lines;
};

/* Watch the pipeline's files (or, before a scene ran, the scene file) and
 * those of a scene that failed. */
static int session_watch_files(struct session *s, kiri_error *err)
{
    struct names all = {0};
    int rc = KIRI_OK;
    if (s->ready)
        for (size_t i = 0; i < pipe_nfiles(s->p) && !rc; i++)
            rc = names_add(&all, pipe_file_at(s->p, i));
    else
        rc = names_add(&all, s->wa->scene);
    for (size_t i = 0; i < s->extra.n && !rc; i++)
        rc = names_add(&all, s->extra.s[i]);
    if (rc)
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    else
        rc = watch_set_files(s->w, (const char *const *)all.s, all.n, err);
    names_free(&all);
    return rc;
}

/* Apply one change: the scene read again when it (or an earlier failure)
 * asks, pipe_update, the exports; one line. */
static void session_apply(struct session *s, const char *const *changed, size_t nchanged)
{
    kiri_error err = {0};
    struct names what = {0};
    int rc = KIRI_OK;
    for (size_t i = 0; i < nchanged && !rc; i++)
        rc = names_add(&what, changed[i]);
    size_t nwhat = what.n; /* what the line names: this change */
    for (size_t i = 0; i < s->retry.n && !rc; i++)
        rc = names_add(&what, s->retry.s[i]);
    if (rc) {
        kiri_fail(&err, KIRI_ERR_NOMEM, "out of memory");
        goto failed;
    }
    int scene_changed = names_has(&what, s->wa->scene) || !s->ready || s->reload;
    scene_desc *desc = NULL;
    if (scene_changed) {
        if (scene_load(s->wa->scene, &desc, &err))
            goto failed;
        names_clear(&s->extra);
        if (names_of_scene(&s->extra, desc)) {
            scene_free(&desc);
            kiri_fail(&err, KIRI_ERR_NOMEM, "out of memory");
            goto failed;
        }
    }
    s->live.newer = 0;
    s->live.checked = -1;
    int first = !s->ready;
    rc = pipe_update(s->p, desc, (const char *const *)what.s, what.n, &s->wa->o, &err);
    if (g_stop)
        goto done;
    if (rc)
        goto failed;
    s->ready = 1;
    names_clear(&s->extra);
    if (s->live.newer) { /* a newer save: solve that instead, exports untouched */
        printf("cancelled ");
        print_list((const char *const *)what.s, nwhat);
        printf(": a newer save came\n");
        goto keep;
    }
    if (pipe_export(s->p, s->wa->out, &err))
        goto failed;
    /* the first run: its solve and its steps; a change: its one solve */
    long iters = pipe_report(s->p)->iterations;
    if (first) {
        iters = 0;
        for (size_t i = 0; i < pipe_nsolves(s->p); i++)
            iters += pipe_solve_at(s->p, i)->iterations;
    }
    print_solved(s->p, (const char *const *)what.s, nwhat ? nwhat : what.n, iters);
    names_clear(&s->retry);
    s->reload = 0;
    goto done;
failed:
    print_error_line(&err);
keep:
    /* sent again with the next change: the pipeline may not hold their content */
    for (size_t i = 0; i < what.n; i++)
        if (names_add(&s->retry, what.s[i]))
            break;
    s->reload = 1;
done:
    s->lines++;
    names_free(&what);
}

static int session_run(struct session *s)
{
    kiri_error err = {0};
    /* the first solve, its scene's files watched before it starts */
    s->reload = 1;
    if (session_watch_files(s, &err))
        goto fatal;
    {
        scene_desc *d = NULL;
        if (!scene_load(s->wa->scene, &d, NULL)) {
            names_of_scene(&s->extra, d);
            scene_free(&d);
            if (session_watch_files(s, &err))
                goto fatal;
        }
    }
    const char *scene = s->wa->scene;
    session_apply(s, &scene, 1);
    s->lines = 0;
    if (!g_stop && session_watch_files(s, &err))
        print_error_line(&err);
    while (!g_stop && (!s->wa->once_after || s->lines < s->wa->once_after)) {
        const char *const *ch, *const *gone;
        size_t nch, ngone;
        int st = watch_wait(s->w, s->wa->debounce, -1, &ch, &nch, &gone, &ngone, &err);
        if (st == WATCH_WOKEN)
            continue;
        if (st < 0)
            goto fatal;
        for (size_t i = 0; i < ngone && !g_stop; i++) {
            printf("error %s: gone (keeping the last result)\n", gone[i]);
            s->lines++;
        }
        if (!nch || g_stop)
            continue;
        session_apply(s, ch, nch);
        /* the scene may name other files now; a directory that cannot be
         * watched is said once, and the set stays as it was */
        if (!g_stop && session_watch_files(s, &err)) {
            print_error_line(&err);
            s->lines++;
        }
    }
    return CLI_OK;
fatal:
    cli_print_error(&err);
    return CLI_BAD_INPUT;
}

int cli_watch(int argc, char **argv)
{
    struct watch_args wa;
    int rc = watch_parse(argc, argv, &wa);
    if (rc >= 0)
        return rc;
    setvbuf(stdout, NULL, _IOLBF, 0);
    kiri_error err = {0};
    if (access(wa.scene, R_OK)) {
        kiri_error_set(&err, KIRI_ERR_IO, wa.scene, 0, 0, "cannot read the scene: %s",
                       strerror(errno));
        cli_print_error(&err);
        return CLI_BAD_INPUT;
    }
    struct session s;
    memset(&s, 0, sizeof s);
    s.wa = &wa;
    if (!(s.w = watch_new(&err)) || !(s.p = pipe_new(&err))) {
        cli_print_error(&err);
        watch_free(&s.w);
        return CLI_BAD_INPUT;
    }
    g_watch = s.w;
    g_stop = 0;
    atomic_store(&g_cancel, 0);
    catch_signals();
    s.live.w = s.w;
    wa.o.progress = live_progress;
    wa.o.progress_data = &s.live;
    wa.o.cancel = &g_cancel;
    rc = session_run(&s);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    g_watch = NULL;
    names_free(&s.retry);
    names_free(&s.extra);
    pipe_free(&s.p);
    watch_free(&s.w);
    fflush(stdout);
    return rc;
}
