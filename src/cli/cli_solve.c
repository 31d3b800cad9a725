/* cli_solve.c - `kiri solve IN.obj -o OUT.obj`: give a (cut) sheet a material,
 * hold and pull sides of it, run the solver and write the deformed sheet. */
#include "base/alloc.h"
#include "cli/cli.h"
#include "mesh/mesh.h"
#include "mesh/mesh_obj.h"
#include "physics/physics.h"
#include "physics/physics_measure.h"
#include "solver/solver.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void solve_usage_line(FILE *f)
{
    fprintf(f, "usage: kiri solve IN.obj -o OUT.obj [--material NAME] [--fix SIDE]...\n"
               "                  [--handle SIDE]... [--fix-disc U V R]... [--handle-disc U V R]...\n"
               "                  [--pull DX DY DZ] [--gravity G]\n"
               "                  [--preset draft|normal|exact] [--iters N] [--accel on|off]\n"
               "                  [--max-seconds S] [--threads N]\n"
               "                  [--dynamic STEPS] [--dt H] [--damping D] [--perturb A]\n"
               "       kiri solve SCENE.yaml [-o OUT.obj] [--preset P] [--json] ...\n"
               "                  (a whole scene file: kiri solve SCENE.yaml --help)\n");
}

static void solve_help(FILE *f)
{
    size_t nm;
    const physics_material *mats = physics_materials(&nm);
    solve_usage_line(f);
    fprintf(f, "\nGive the sheet in IN.obj a material, fix some of its sides, move others,\n"
               "and solve for its shape with projective dynamics (the rest shape is the\n"
               "OBJ's vt plane, the start shape its v positions). Writes the result as\n"
               "OBJ (atomically) and prints key: value lines. The fixed and handle vertices\n"
               "and the creases `kiri cut` marked (the OBJ's `# kiri:` lines) are used\n"
               "unless a --fix or --handle option replaces that kind; the OBJ written\n"
               "records the sets this solve used.\n\nmaterials:\n");
    for (size_t i = 0; i < nm; i++)
        fprintf(f, "  %-8s %s\n", mats[i].name, mats[i].summary);
    fprintf(f,
            "\noptions:\n"
            "  --material NAME   default paper\n"
            "  --fix SIDE        hold the vertices on a side of the rest plane in place:\n"
            "                    left, right, bottom or top (repeatable)\n"
            "  --handle SIDE     make a side's vertices handles (repeatable)\n"
            "  --fix-disc U V R, --handle-disc U V R\n"
            "                    the same for the vertices within R of (U, V) in the\n"
            "                    rest plane (repeatable)\n"
            "  --pull DX DY DZ   move every handle's target by this much (needs handles)\n"
            "  --gravity G       gravity of G along -z, in sheet sizes (the rest\n"
            "                    diagonal) per unit time squared (default 0)\n"
            "  --preset P        draft, normal (default) or exact tolerances\n"
            "  --iters N         at most N iterations (default: the preset's)\n"
            "  --accel on|off    Anderson acceleration (default: on in static mode)\n"
            "  --max-seconds S   stop solving after S seconds (in dynamic mode: all\n"
            "                    steps together); stop then says max_seconds\n"
            "  --threads N       use N threads (default 0: the solver chooses)\n"
            "  --dynamic STEPS   simulate STEPS time steps instead of a static solve\n"
            "  --dt H            time step (default 0.01), --damping D (default 0.02)\n"
            "  --perturb A       lift a flat start shape off its plane by up to A times\n"
            "                    the sheet's size (a fixed smooth ripple), so it can\n"
            "                    buckle out of plane (default 1e-4; 0: none)\n"
            "  -o, --output FILE where to write (- for standard output; the report then\n"
            "                    goes to standard error)\n\n"
            "prints: vertices, faces, material, constraints, fixed, handles, creases,\n"
            "fixed_from_file, handles_from_file, creases_from_file (how many of those\n"
            "came from IN.obj), mode, steps and steps_at_limit (dynamic mode: the\n"
            "steps asked for and those that stopped short of converging), iterations,\n"
            "stop (converged, max_iters, max_seconds, cancelled or error; in dynamic\n"
            "mode the last step's), energy, energy_start, max_violation,\n"
            "max_edge_error (largest |l/L - 1| over every edge, whatever the material),\n"
            "max_strain (that edge's l/L - 1, signed), max_area_error (largest\n"
            "|A/A0 - 1| over the faces), handle_distance (largest distance of a handle\n"
            "from its target) and handle_distance_rel (that over the pull's length),\n"
            "degenerate (constraints left out: zero rest length or area), regularised\n"
            "(yes when a piece held by nothing had to be anchored weakly), accel,\n"
            "seconds, valid. The report is printed once the OBJ is in place.\n\n"
            "exit codes: 0 solved and written; 1 bad input, a selection that selects\n"
            "nothing, or a failed solve (the old output file is left intact); 2 usage\n"
            "error (also --pull with no handle to pull).\n");
}

static int solve_usage_error(const char *msg, const char *arg)
{
    return cli_usage_error("solve", solve_usage_line, msg, arg);
}

static int parse_side(const char *s)
{
    return !strcmp(s, "left") || !strcmp(s, "right") || !strcmp(s, "bottom") || !strcmp(s, "top");
}

enum {
    OPT_MATERIAL = 256,
    OPT_FIX,
    OPT_HANDLE,
    OPT_FIX_DISC,
    OPT_HANDLE_DISC,
    OPT_PULL,
    OPT_GRAVITY,
    OPT_DT,
    OPT_DAMPING,
    OPT_PERTURB,
    OPT_ITERS,
    OPT_DYNAMIC,
    OPT_ACCEL,
    OPT_PRESET,
    OPT_MAX_SECONDS,
    OPT_THREADS
};

static const struct option solve_options[] = {
    {"help", no_argument, NULL, 'h'},
    {"output", required_argument, NULL, 'o'},
    {"material", required_argument, NULL, OPT_MATERIAL},
    {"fix", required_argument, NULL, OPT_FIX},
    {"handle", required_argument, NULL, OPT_HANDLE},
    {"fix-disc", required_argument, NULL, OPT_FIX_DISC},
    {"handle-disc", required_argument, NULL, OPT_HANDLE_DISC},
    {"pull", required_argument, NULL, OPT_PULL},
    {"gravity", required_argument, NULL, OPT_GRAVITY},
    {"dt", required_argument, NULL, OPT_DT},
    {"damping", required_argument, NULL, OPT_DAMPING},
    {"perturb", required_argument, NULL, OPT_PERTURB},
    {"iters", required_argument, NULL, OPT_ITERS},
    {"dynamic", required_argument, NULL, OPT_DYNAMIC},
    {"accel", required_argument, NULL, OPT_ACCEL},
    {"preset", required_argument, NULL, OPT_PRESET},
    {"max-seconds", required_argument, NULL, OPT_MAX_SECONDS},
    {"threads", required_argument, NULL, OPT_THREADS},
    {NULL, 0, NULL, 0},
};

/* What a kiri solve command line says: where to read and write, and the
 * scene (mesh still to be read). */
struct solve_args {
    const char *in, *out, *material;
    int pull_given;     /* --pull was typed (it then needs handles) */
    double max_seconds; /* --max-seconds (0: none) */
    int threads;        /* --threads (0: the solver's choice) */
    physics_scene sc;
};

/* --fix SIDE, --handle SIDE, --fix-disc U V R, --handle-disc U V R: one more
 * selector (its values after the option are consumed). */
static int solve_selector(cli_args *a, int c, struct solve_args *sa)
{
    int fix = c == OPT_FIX || c == OPT_FIX_DISC;
    physics_selector sl;
    memset(&sl, 0, sizeof sl);
    if (c == OPT_FIX_DISC || c == OPT_HANDLE_DISC) {
        const char *v = cli_args_extra(a, 0), *r = cli_args_extra(a, 1);
        if (!a->value || !r || cli_parse_double(a->value, &sl.u) || cli_parse_double(v, &sl.v) ||
            cli_parse_double(r, &sl.r) || sl.r < 0)
            return solve_usage_error("expected U V R (R >= 0) after", a->typed);
        /* messages name the selector as typed */
        snprintf(sl.label, sizeof sl.label, "%.20s %.12s %.12s %.12s", a->typed, a->value, v, r);
        cli_args_skip(a, 2);
    } else {
        if (!a->value || !parse_side(a->value))
            return solve_usage_error("expected left, right, bottom or top after", a->typed);
        snprintf(sl.side, sizeof sl.side, "%s", a->value);
        snprintf(sl.label, sizeof sl.label, "%.20s %s", a->typed, a->value);
    }
    physics_scene *sc = &sa->sc;
    if ((fix ? sc->n_fix_sel : sc->n_handle_sel) == PHYSICS_MAX_SELECTORS)
        return solve_usage_error("too many", a->typed);
    if (fix)
        sc->fix_sel[sc->n_fix_sel++] = sl;
    else
        sc->handle_sel[sc->n_handle_sel++] = sl;
    return CLI_OK;
}

/* One option that sets a number, a count or a choice of the scene (or of
 * the solve: --max-seconds, --threads). */
static int solve_setting(cli_args *a, int c, struct solve_args *sa)
{
    physics_scene *sc = &sa->sc;
    const char *v = a->value;
    switch (c) {
    case OPT_PULL: {
        const char *y = cli_args_extra(a, 0), *z = cli_args_extra(a, 1);
        if (!v || !z || cli_parse_double(v, &sc->pull[0]) || cli_parse_double(y, &sc->pull[1]) ||
            cli_parse_double(z, &sc->pull[2]))
            return solve_usage_error("expected three numbers after", a->typed);
        cli_args_skip(a, 2);
        sa->pull_given = 1;
        return CLI_OK;
    }
    case OPT_MAX_SECONDS:
        if (!v || cli_parse_double(v, &sa->max_seconds) || !(sa->max_seconds > 0))
            return solve_usage_error("expected a number of seconds > 0 after", a->typed);
        return CLI_OK;
    case OPT_THREADS: {
        char *end;
        long n = v ? strtol(v, &end, 10) : -1;
        if (!v || *end || n < 0 || n > 1024)
            return solve_usage_error("expected a thread count (0 to 1024) after", a->typed);
        sa->threads = (int)n;
        return CLI_OK;
    }
    case OPT_GRAVITY:
    case OPT_DT:
    case OPT_DAMPING:
    case OPT_PERTURB: {
        double d;
        if (!v || cli_parse_double(v, &d))
            return solve_usage_error("expected a number after", a->typed);
        *(c == OPT_GRAVITY ? &sc->gravity
          : c == OPT_DT    ? &sc->dt
          : c == OPT_PERTURB ? &sc->perturb
                             : &sc->damping) = d;
        return CLI_OK;
    }
    case OPT_ITERS:
    case OPT_DYNAMIC: {
        char *end;
        long n = v ? strtol(v, &end, 10) : -1;
        if (!v || *end || n < 1 || n > 100000000)
            return solve_usage_error("expected a positive count after", a->typed);
        *(c == OPT_ITERS ? &sc->max_iters : &sc->dynamic_steps) = (int)n;
        return CLI_OK;
    }
    case OPT_ACCEL:
        if (!v || (strcmp(v, "on") && strcmp(v, "off")))
            return solve_usage_error("expected on or off after", a->typed);
        sc->accel = !strcmp(v, "on");
        return CLI_OK;
    default: /* OPT_PRESET */
        if (v && !strcmp(v, "draft"))
            sc->preset = PD_PRESET_DRAFT;
        else if (v && !strcmp(v, "normal"))
            sc->preset = PD_PRESET_NORMAL;
        else if (v && !strcmp(v, "exact"))
            sc->preset = PD_PRESET_EXACT;
        else
            return solve_usage_error("expected draft, normal or exact after", a->typed);
        return CLI_OK;
    }
}

/* Read the command line into sa, in the order typed, then check what only
 * the whole line can say (both paths given, a known material, dt and
 * damping in range). Returns -1 to go on, or the exit code: 0 after --help,
 * CLI_USAGE after a usage error (already printed). */
static int solve_parse(int argc, char **argv, struct solve_args *sa)
{
    cli_args a;
    int c, rc = CLI_OK;
    sa->in = sa->out = NULL;
    sa->material = "paper";
    sa->pull_given = 0;
    sa->max_seconds = 0;
    sa->threads = 0;
    physics_scene_init(&sa->sc);
    cli_args_begin(&a, argc, argv, "ho:", solve_options, 0);
    while (rc == CLI_OK && (c = cli_args_next(&a)) != CLI_ARG_END) {
        switch (c) {
        case 'h':
            solve_help(stdout);
            return CLI_OK;
        case 'o':
            if (!a.value)
                return solve_usage_error("missing file after", a.typed);
            sa->out = a.value;
            break;
        case OPT_MATERIAL:
            if (!a.value)
                return solve_usage_error("missing name after", a.typed);
            sa->material = a.value;
            break;
        case OPT_FIX:
        case OPT_HANDLE:
        case OPT_FIX_DISC:
        case OPT_HANDLE_DISC:
            rc = solve_selector(&a, c, sa);
            break;
        case CLI_ARG_UNKNOWN:
            return solve_usage_error("unknown option", a.typed);
        case CLI_ARG_OPERAND:
            if (sa->in)
                return solve_usage_error("unexpected argument", a.typed);
            sa->in = a.value;
            break;
        default:
            rc = solve_setting(&a, c, sa);
        }
    }
    if (rc != CLI_OK)
        return rc;
    if (!sa->in)
        return solve_usage_error("missing input OBJ", NULL);
    if (!sa->out)
        return solve_usage_error("missing -o OUT.obj", NULL);
    sa->sc.material = physics_material_find(sa->material);
    if (!sa->sc.material)
        return solve_usage_error("unknown material", sa->material);
    if (!(sa->sc.dt > 0) || sa->sc.damping < 0 || sa->sc.damping > 1)
        return solve_usage_error("--dt must be > 0 and --damping in [0, 1]", NULL);
    return -1;
}

/* Read IN.obj (a file, or - for standard input) and make it what
 * physics_build takes: compact, not empty. st: what the file marked. */
static int solve_load(const char *in, mesh *m, mesh_obj_stats *st, kiri_error *err)
{
    memset(st, 0, sizeof *st);
    int from_stdin = !strcmp(in, "-");
    FILE *f = from_stdin ? stdin : fopen(in, "rb");
    if (!f)
        return kiri_error_set(err, KIRI_ERR_IO, in, 0, 0, "cannot open: %s", strerror(errno));
    int rc = mesh_obj_read_stream(f, from_stdin ? "<stdin>" : in, m, st, err);
    if (!from_stdin)
        fclose(f);
    if (!rc && !mesh_is_compact(m))
        rc = mesh_compact(m, NULL, err);
    if (rc)
        return rc;
    if (m->nv == 0)
        return kiri_error_set(err, KIRI_ERR_INVALID, in, 0, 0, "the mesh has no vertices");
    return KIRI_OK;
}

/* The vertices of m flagged bit, as a new array (kiri_free) in *out. */
static int solve_flagged(const mesh *m, uint32_t bit, uint32_t **out, size_t *n, kiri_error *err)
{
    *n = 0;
    *out = kiri_malloc((m->nv ? m->nv : 1) * sizeof **out);
    if (!*out)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    for (uint32_t v = 0; v < m->nv; v++)
        if (m->vflags[v] & bit)
            (*out)[(*n)++] = v;
    return KIRI_OK;
}

/* How many of the scene's sets came from the file. */
struct solve_from_file {
    size_t fixed, handles, creases;
};

/* The fixed and handle sets: the selectors the command line gave, and for
 * a kind it gave none of, the vertices the file flagged. */
static int solve_select(physics_scene *sc, const mesh *m, struct solve_from_file *ff,
                        kiri_error *err)
{
    memset(ff, 0, sizeof *ff);
    int rc = physics_scene_select(sc, err);
    if (!rc && sc->n_fix_sel == 0) {
        kiri_free(sc->fixed);
        rc = solve_flagged(m, MESH_VF_FIXED, &sc->fixed, &sc->n_fixed, err);
        ff->fixed = sc->n_fixed;
    }
    if (!rc && sc->n_handle_sel == 0) {
        kiri_free(sc->handles);
        rc = solve_flagged(m, MESH_VF_HANDLE, &sc->handles, &sc->n_handles, err);
        ff->handles = sc->n_handles;
    }
    for (size_t e = 0; e < mesh_edge_slots(m); e++)
        ff->creases += (m->eflags[e] & MESH_EF_CREASE) != 0;
    if (rc)
        physics_scene_free(sc);
    return rc;
}

/* What the solve step did: the last solve's report, the iterations and
 * seconds of all of them (a dynamic run solves once per time step), and
 * the steps that stopped short of converging. */
struct solve_result {
    pd_report rep;
    int iterations;
    double seconds;
    int steps_done, steps_at_limit;
};

/* One static solve, or the scene's dynamic_steps time steps; max_seconds
 * (0: none) bounds them all together. */
static int solve_run(pd_solver *pd, const struct solve_args *sa, struct solve_result *res,
                     kiri_error *err)
{
    const physics_scene *sc = &sa->sc;
    pd_settings set;
    physics_scene_settings(sc, &set);
    set.threads = sa->threads;
    int steps = sc->dynamic_steps > 0 ? sc->dynamic_steps : 1;
    for (int s = 0; s < steps; s++) {
        if (sa->max_seconds > 0) {
            set.max_seconds = sa->max_seconds - res->seconds;
            if (!(set.max_seconds > 0)) {
                res->rep.stop = PD_STOP_TIME;
                break;
            }
        }
        int rc = pd_solve(pd, &set, &res->rep, err);
        if (rc)
            return rc;
        res->seconds += res->rep.t_total;
        res->iterations += res->rep.iterations;
        res->steps_done++;
        res->steps_at_limit += res->rep.stop != PD_STOP_CONVERGED;
    }
    return KIRI_OK;
}

/* Everything the report says besides the solver's own record. */
struct solve_facts {
    struct solve_from_file ff;
    physics_measure meas;
    int valid;
    const kiri_error *verr; /* why not valid */
};

/* The key: value lines (help lists them; scripts read them by key). */
static void solve_report(FILE *rf, const mesh *m, const struct solve_args *sa, const pd_solver *pd,
                         const struct solve_result *res, const struct solve_facts *fa)
{
    const physics_scene *sc = &sa->sc;
    const pd_report *rep = &res->rep;
    const physics_measure *ms = &fa->meas;
    fprintf(rf, "vertices: %zu\nfaces: %zu\nmaterial: %s\n", mesh_n_vertices(m), mesh_n_faces(m),
            sc->material->name);
    fprintf(rf, "constraints: %d\nfixed: %zu\nhandles: %zu\ncreases: %zu\n", pd_constraint_count(pd),
            sc->n_fixed, sc->n_handles, fa->ff.creases);
    fprintf(rf, "fixed_from_file: %zu\nhandles_from_file: %zu\ncreases_from_file: %zu\n",
            fa->ff.fixed, fa->ff.handles, fa->ff.creases);
    fprintf(rf, "mode: %s\n", sc->dynamic_steps > 0 ? "dynamic" : "static");
    if (sc->dynamic_steps > 0)
        fprintf(rf, "steps: %d\nsteps_done: %d\nsteps_at_limit: %d\n", sc->dynamic_steps,
                res->steps_done, res->steps_at_limit);
    fprintf(rf, "iterations: %d\nstop: %s\n", res->iterations, pd_stop_name(rep->stop));
    if (sa->max_seconds > 0)
        fprintf(rf, "max_seconds: %.9g\n", sa->max_seconds);
    fprintf(rf, "energy: %.9g\nenergy_start: %.9g\n", rep->energy, rep->energy_start);
    fprintf(rf, "max_violation: %.6g\nmax_edge_error: %.6g\nmax_strain: %.6g\n", rep->max_violation,
            ms->max_edge_error, ms->max_strain);
    fprintf(rf, "max_area_error: %.6g\nhandle_distance: %.6g\nhandle_distance_rel: %.6g\n",
            ms->max_area_error, ms->handle_distance, ms->handle_distance_rel);
    fprintf(rf, "degenerate: %d\n", rep->degenerate);
    fprintf(rf, "regularised: %s\naccel: %s\n", rep->regularised ? "yes" : "no",
            rep->accel ? "on" : "off");
    fprintf(rf, "seconds: %.3f\n", res->seconds);
    fprintf(rf, "valid: %s%s%s\n", fa->valid ? "yes" : "no", fa->valid ? "" : " ",
            fa->valid ? "" : fa->verr->message);
}

/* The handles' targets as physics_build set them: where the solver started
 * them (pd_positions before the first solve, ripple included) plus the pull.
 * A new array of 3 per handle (kiri_free), NULL when out of memory. */
static double *solve_targets(const pd_solver *pd, const physics_scene *sc)
{
    double *t = kiri_malloc((sc->n_handles ? 3 * sc->n_handles : 1) * sizeof *t);
    const double *x = pd_positions(pd);
    if (t)
        for (size_t k = 0; k < sc->n_handles; k++)
            for (int a = 0; a < 3; a++)
                t[3 * k + a] = x[3 * (size_t)sc->handles[k] + a] + sc->pull[a];
    return t;
}

/* Flag in m the fixed and handle sets the solve used, so that the OBJ
 * written records them (creases stay as they are). */
static void solve_mark(mesh *m, const physics_scene *sc)
{
    for (uint32_t v = 0; v < m->nv; v++)
        m->vflags[v] &= ~(uint32_t)(MESH_VF_FIXED | MESH_VF_HANDLE);
    for (size_t k = 0; k < sc->n_fixed; k++)
        m->vflags[sc->fixed[k]] |= MESH_VF_FIXED;
    for (size_t k = 0; k < sc->n_handles; k++)
        m->vflags[sc->handles[k]] |= MESH_VF_HANDLE;
}

/* kiri solve, step by step: parse the command line into a scene; load the
 * mesh; select the fixed and handle vertices (from the options, else from
 * the file); build the solver; solve; put the result into the mesh, measure
 * it and write it; report. The report comes last, once the OBJ is in place,
 * so its lines always describe a file that exists; any failure before
 * prints only the error and leaves an old OUT.obj intact (mesh_obj_write
 * replaces it atomically). With -o - the OBJ goes to standard output and
 * the report to standard error, as in gen and cut. */
/* Does argument a name a scene file (SCENE.yaml or .yml)? */
static int is_scene(const char *a)
{
    size_t n = strlen(a);
    return a[0] != '-' && ((n > 5 && !strcmp(a + n - 5, ".yaml")) || (n > 4 && !strcmp(a + n - 4, ".yml")));
}

int cli_solve(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (is_scene(argv[i]))
            return cli_solve_scene(argc, argv);
    struct solve_args sa;
    int rc = solve_parse(argc, argv, &sa);
    if (rc >= 0)
        return rc;
    rc = CLI_BAD_INPUT;
    physics_scene *sc = &sa.sc;
    kiri_error err = {0}, verr = {0};
    mesh m;
    mesh_init(&m);
    mesh_obj_stats st;
    pd_solver *pd = NULL;
    double *targets = NULL;
    struct solve_result res;
    struct solve_facts fa;
    memset(&res, 0, sizeof res);
    memset(&fa, 0, sizeof fa);
    int to_stdout = !strcmp(sa.out, "-");

    if (solve_load(sa.in, &m, &st, &err))
        goto fail;
    sc->mesh = &m;
    if (solve_select(sc, &m, &fa.ff, &err))
        goto fail;
    if (sa.pull_given && sc->n_handles == 0) {
        rc = solve_usage_error("--pull moves handles: give --handle or --handle-disc; there "
                               "are none in",
                               sa.in);
        goto done;
    }
    pd = physics_build(sc, NULL, NULL, &err);
    if (!pd)
        goto fail;
    targets = solve_targets(pd, sc);
    if (!targets) {
        kiri_fail(&err, KIRI_ERR_NOMEM, "out of memory");
        goto fail;
    }
    if (solve_run(pd, &sa, &res, &err))
        goto fail;
    memcpy(m.x, pd_positions(pd), 3 * m.nv * sizeof(double));
    solve_mark(&m, sc);
    double pull_len = sqrt(sc->pull[0] * sc->pull[0] + sc->pull[1] * sc->pull[1] +
                           sc->pull[2] * sc->pull[2]);
    if (physics_measure_shape(&m, NULL, sc->handles, sc->n_handles, targets, pull_len, &fa.meas,
                              &err))
        goto fail;
    /* The result is written even when it fails validation; the report's
     * valid: line says why. */
    fa.valid = mesh_validate(&m, &verr) == KIRI_OK;
    fa.verr = &verr;
    if (to_stdout ? mesh_obj_write_stream(&m, stdout, "<stdout>", &err)
                  : mesh_obj_write(&m, sa.out, &err))
        goto fail;
    solve_report(to_stdout ? stderr : stdout, &m, &sa, pd, &res, &fa);
    rc = CLI_OK;
    goto done;
fail:
    cli_print_error(&err);
done:
    kiri_free(targets);
    pd_free(&pd);
    physics_scene_free(sc);
    mesh_free(&m);
    return rc;
}
