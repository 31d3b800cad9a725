/* cli_solve.c - `kiri solve IN.obj -o OUT.obj`: give a (cut) sheet a material,
 * hold and pull sides of it, run the solver and write the deformed sheet. */
#include "base/alloc.h"
#include "cli/cli.h"
#include "mesh/mesh.h"
#include "mesh/mesh_obj.h"
#include "physics/physics.h"
#include "solver/solver.h"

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
               "                  [--dynamic STEPS] [--dt H] [--damping D] [--perturb A]\n");
}

static void solve_help(FILE *f)
{
    size_t nm;
    const physics_material *mats = physics_materials(&nm);
    solve_usage_line(f);
    fprintf(f, "\nGive the sheet in IN.obj a material, fix some of its sides, move others,\n"
               "and solve for its shape with projective dynamics (the rest shape is the\n"
               "OBJ's vt plane, the start shape its v positions). Writes the result as\n"
               "OBJ (atomically) and prints key: value lines.\n\nmaterials:\n");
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
            "  --pull DX DY DZ   move every handle's target by this much\n"
            "  --gravity G       gravity of G along -z (default 0)\n"
            "  --preset P        draft, normal (default) or exact tolerances\n"
            "  --iters N         at most N iterations (default: the preset's)\n"
            "  --accel on|off    Anderson acceleration (default: on in static mode)\n"
            "  --dynamic STEPS   simulate STEPS time steps instead of a static solve\n"
            "  --dt H            time step (default 0.01), --damping D (default 0.02)\n"
            "  --perturb A       lift the start shape off the plane by up to A (a fixed\n"
            "                    smooth ripple), so a flat sheet can buckle out of plane\n\n"
            "prints: vertices, faces, material, constraints, fixed, handles, mode,\n"
            "iterations, stop (converged, max_iters, ...), energy, energy_start,\n"
            "max_violation, max_edge_error, regularised (yes when a piece held by\n"
            "nothing had to be anchored weakly), seconds, valid.\n\n"
            "exit codes: 0 solved and written; 1 bad input or a failed solve (the old\n"
            "output file is left intact); 2 usage error.\n");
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
    OPT_PRESET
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
    {NULL, 0, NULL, 0},
};

/* What a kiri solve command line says: where to read and write, and the
 * scene (mesh still to be read). */
struct solve_args {
    const char *in, *out, *material;
    physics_scene sc;
};

/* --fix SIDE, --handle SIDE, --fix-disc U V R, --handle-disc U V R: one more
 * selector (its values after the option are consumed). */
static int solve_selector(cli_args *a, int c, struct solve_args *sa)
{
    int fix = c == OPT_FIX || c == OPT_FIX_DISC;
    physics_selector sl = {"", 0, 0, 0};
    if (c == OPT_FIX_DISC || c == OPT_HANDLE_DISC) {
        const char *v = cli_args_extra(a, 0), *r = cli_args_extra(a, 1);
        if (!a->value || !r || cli_parse_double(a->value, &sl.u) || cli_parse_double(v, &sl.v) ||
            cli_parse_double(r, &sl.r) || sl.r < 0)
            return solve_usage_error("expected U V R (R >= 0) after", a->typed);
        cli_args_skip(a, 2);
    } else {
        if (!a->value || !parse_side(a->value))
            return solve_usage_error("expected left, right, bottom or top after", a->typed);
        snprintf(sl.side, sizeof sl.side, "%s", a->value);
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

/* One option that sets a number, a count or a choice of the scene. */
static int solve_setting(cli_args *a, int c, physics_scene *sc)
{
    const char *v = a->value;
    switch (c) {
    case OPT_PULL: {
        const char *y = cli_args_extra(a, 0), *z = cli_args_extra(a, 1);
        if (!v || !z || cli_parse_double(v, &sc->pull[0]) || cli_parse_double(y, &sc->pull[1]) ||
            cli_parse_double(z, &sc->pull[2]))
            return solve_usage_error("expected three numbers after", a->typed);
        cli_args_skip(a, 2);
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
            rc = solve_setting(&a, c, &sa->sc);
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

/* Read IN.obj and make it what physics_build takes: compact, not empty. */
static int solve_load(const char *in, mesh *m, kiri_error *err)
{
    int rc = mesh_obj_read(in, m, err);
    if (!rc && !mesh_is_compact(m))
        rc = mesh_compact(m, NULL, err);
    if (rc)
        return rc;
    if (m->nv == 0)
        return kiri_error_set(err, KIRI_ERR_INVALID, in, 0, 0, "the mesh has no vertices");
    return KIRI_OK;
}

/* What the solve step did: the last solve's report, and the iterations and
 * seconds of all of them (a dynamic run solves once per time step). */
struct solve_result {
    pd_report rep;
    int iterations;
    double seconds;
};

/* One static solve, or the scene's dynamic_steps time steps. */
static int solve_run(pd_solver *pd, const physics_scene *sc, struct solve_result *res,
                     kiri_error *err)
{
    pd_settings set;
    physics_scene_settings(sc, &set);
    int steps = sc->dynamic_steps > 0 ? sc->dynamic_steps : 1;
    for (int s = 0; s < steps; s++) {
        int rc = pd_solve(pd, &set, &res->rep, err);
        if (rc)
            return rc;
        res->seconds += res->rep.t_total;
        res->iterations += res->rep.iterations;
    }
    return KIRI_OK;
}

/* The key: value lines (help lists them; scripts read them by key). valid
 * and verr are mesh_validate's verdict on the written mesh. */
static void solve_report(FILE *rf, const mesh *m, const physics_scene *sc, const pd_solver *pd,
                         const struct solve_result *res, int valid, const kiri_error *verr)
{
    const pd_report *rep = &res->rep;
    fprintf(rf, "vertices: %zu\nfaces: %zu\nmaterial: %s\n", mesh_n_vertices(m), mesh_n_faces(m),
            sc->material->name);
    fprintf(rf, "constraints: %d\nfixed: %zu\nhandles: %zu\n", pd_constraint_count(pd), sc->n_fixed,
            sc->n_handles);
    fprintf(rf, "mode: %s\n", sc->dynamic_steps > 0 ? "dynamic" : "static");
    if (sc->dynamic_steps > 0)
        fprintf(rf, "steps: %d\n", sc->dynamic_steps);
    fprintf(rf, "iterations: %d\nstop: %s\n", res->iterations, pd_stop_name(rep->stop));
    fprintf(rf, "energy: %.9g\nenergy_start: %.9g\n", rep->energy, rep->energy_start);
    fprintf(rf, "max_violation: %.6g\nmax_edge_error: %.6g\n", rep->max_violation,
            rep->max_edge_error);
    fprintf(rf, "regularised: %s\naccel: %s\n", rep->regularised ? "yes" : "no",
            rep->accel ? "on" : "off");
    fprintf(rf, "seconds: %.3f\n", res->seconds);
    fprintf(rf, "valid: %s%s%s\n", valid ? "yes" : "no", valid ? "" : " ", valid ? "" : verr->message);
}

/* kiri solve, step by step: parse the command line into a scene; load the
 * mesh; select the fixed and handle vertices; build the solver; solve; put
 * the result into the mesh and write it; report. The report comes last, once
 * the OBJ is in place, so its lines always describe a file that exists; any
 * failure before prints only the error and leaves an old OUT.obj intact
 * (mesh_obj_write replaces it atomically). */
int cli_solve(int argc, char **argv)
{
    struct solve_args sa;
    int rc = solve_parse(argc, argv, &sa);
    if (rc >= 0)
        return rc;
    rc = CLI_BAD_INPUT;
    physics_scene *sc = &sa.sc;
    kiri_error err = {0}, verr = {0};
    mesh m;
    mesh_init(&m);
    pd_solver *pd = NULL;
    struct solve_result res;
    memset(&res, 0, sizeof res);

    if (solve_load(sa.in, &m, &err))
        goto fail;
    sc->mesh = &m;
    if (physics_scene_select(sc, &err))
        goto fail;
    pd = physics_build(sc, NULL, NULL, &err);
    if (!pd || solve_run(pd, sc, &res, &err))
        goto fail;
    memcpy(m.x, pd_positions(pd), 3 * m.nv * sizeof(double));
    /* The result is written even when it fails validation; the report's
     * valid: line says why. */
    int valid = mesh_validate(&m, &verr) == KIRI_OK;
    if (mesh_obj_write(&m, sa.out, &err))
        goto fail;
    /* OUT "-" sends the report to stderr, as in cut and gen; but solve
     * writes its OBJ to a file named "-", not to standard output. */
    solve_report(strcmp(sa.out, "-") ? stdout : stderr, &m, sc, pd, &res, valid, &verr);
    rc = CLI_OK;
    goto done;
fail:
    cli_print_error(&err);
done:
    pd_free(&pd);
    physics_scene_free(sc);
    mesh_free(&m);
    return rc;
}
