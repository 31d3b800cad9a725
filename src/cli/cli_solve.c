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

int cli_solve(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *mat_name = "paper";
    physics_scene sc;
    physics_scene_init(&sc);

    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        int more = argc - i - 1;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            solve_help(stdout);
            return CLI_OK;
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (more < 1)
                return solve_usage_error("missing file after", a);
            out = argv[++i];
        } else if (!strcmp(a, "--material")) {
            if (more < 1)
                return solve_usage_error("missing name after", a);
            mat_name = argv[++i];
        } else if (!strcmp(a, "--fix") || !strcmp(a, "--handle") || !strcmp(a, "--fix-disc") ||
                   !strcmp(a, "--handle-disc")) {
            int fix = a[2] == 'f', disc = strstr(a, "-disc") != NULL;
            physics_selector sl = {"", 0, 0, 0};
            if (disc) {
                if (more < 3 || cli_parse_double(argv[i + 1], &sl.u) ||
                    cli_parse_double(argv[i + 2], &sl.v) || cli_parse_double(argv[i + 3], &sl.r) ||
                    sl.r < 0)
                    return solve_usage_error("expected U V R (R >= 0) after", a);
                i += 3;
            } else {
                if (more < 1 || !parse_side(argv[i + 1]))
                    return solve_usage_error("expected left, right, bottom or top after", a);
                snprintf(sl.side, sizeof sl.side, "%s", argv[++i]);
            }
            if ((fix ? sc.n_fix_sel : sc.n_handle_sel) == PHYSICS_MAX_SELECTORS)
                return solve_usage_error("too many", a);
            if (fix)
                sc.fix_sel[sc.n_fix_sel++] = sl;
            else
                sc.handle_sel[sc.n_handle_sel++] = sl;
        } else if (!strcmp(a, "--pull")) {
            if (more < 3 || cli_parse_double(argv[i + 1], &sc.pull[0]) ||
                cli_parse_double(argv[i + 2], &sc.pull[1]) || cli_parse_double(argv[i + 3], &sc.pull[2]))
                return solve_usage_error("expected three numbers after", a);
            i += 3;
        } else if (!strcmp(a, "--gravity") || !strcmp(a, "--dt") || !strcmp(a, "--damping") ||
                   !strcmp(a, "--perturb")) {
            double v;
            if (more < 1 || cli_parse_double(argv[i + 1], &v))
                return solve_usage_error("expected a number after", a);
            if (!strcmp(a, "--gravity"))
                sc.gravity = v;
            else if (!strcmp(a, "--dt"))
                sc.dt = v;
            else if (!strcmp(a, "--perturb"))
                sc.perturb = v;
            else
                sc.damping = v;
            i++;
        } else if (!strcmp(a, "--iters") || !strcmp(a, "--dynamic")) {
            char *end;
            long v = more ? strtol(argv[i + 1], &end, 10) : -1;
            if (!more || *end || v < 1 || v > 100000000)
                return solve_usage_error("expected a positive count after", a);
            if (a[2] == 'i')
                sc.max_iters = (int)v;
            else
                sc.dynamic_steps = (int)v;
            i++;
        } else if (!strcmp(a, "--accel")) {
            if (more < 1 || (strcmp(argv[i + 1], "on") && strcmp(argv[i + 1], "off")))
                return solve_usage_error("expected on or off after", a);
            sc.accel = !strcmp(argv[++i], "on");
        } else if (!strcmp(a, "--preset")) {
            const char *p = more ? argv[i + 1] : "";
            if (!strcmp(p, "draft"))
                sc.preset = PD_PRESET_DRAFT;
            else if (!strcmp(p, "normal"))
                sc.preset = PD_PRESET_NORMAL;
            else if (!strcmp(p, "exact"))
                sc.preset = PD_PRESET_EXACT;
            else
                return solve_usage_error("expected draft, normal or exact after", a);
            i++;
        } else if (a[0] == '-' && a[1]) {
            return solve_usage_error("unknown option", a);
        } else if (!in) {
            in = a;
        } else {
            return solve_usage_error("unexpected argument", a);
        }
    }
    if (!in)
        return solve_usage_error("missing input OBJ", NULL);
    if (!out)
        return solve_usage_error("missing -o OUT.obj", NULL);
    sc.material = physics_material_find(mat_name);
    if (!sc.material)
        return solve_usage_error("unknown material", mat_name);
    if (!(sc.dt > 0) || sc.damping < 0 || sc.damping > 1)
        return solve_usage_error("--dt must be > 0 and --damping in [0, 1]", NULL);

    int rc = CLI_BAD_INPUT;
    kiri_error err = {0};
    mesh m;
    mesh_init(&m);
    pd_solver *pd = NULL;
    pd_report rep;
    memset(&rep, 0, sizeof rep);

    if (mesh_obj_read(in, &m, &err))
        goto fail;
    if (!mesh_is_compact(&m) && mesh_compact(&m, NULL, &err))
        goto fail;
    if (m.nv == 0) {
        kiri_error_set(&err, KIRI_ERR_INVALID, in, 0, 0, "the mesh has no vertices");
        goto fail;
    }
    sc.mesh = &m;
    if (physics_scene_select(&sc, &err))
        goto fail;
    pd = physics_build(&sc, NULL, NULL, &err);
    if (!pd)
        goto fail;
    pd_settings set;
    physics_scene_settings(&sc, &set);
    double seconds = 0;
    int total_iters = 0;
    if (sc.dynamic_steps > 0) {
        for (int s = 0; s < sc.dynamic_steps; s++) {
            if (pd_solve(pd, &set, &rep, &err))
                goto fail;
            seconds += rep.t_total;
            total_iters += rep.iterations;
        }
    } else {
        if (pd_solve(pd, &set, &rep, &err))
            goto fail;
        seconds = rep.t_total;
        total_iters = rep.iterations;
    }
    memcpy(m.x, pd_positions(pd), 3 * m.nv * sizeof(double));
    kiri_error verr = {0};
    int valid = mesh_validate(&m, &verr) == KIRI_OK;
    if (mesh_obj_write(&m, out, &err))
        goto fail;

    FILE *rf = strcmp(out, "-") ? stdout : stderr;
    fprintf(rf, "vertices: %zu\nfaces: %zu\nmaterial: %s\n", mesh_n_vertices(&m), mesh_n_faces(&m),
            sc.material->name);
    fprintf(rf, "constraints: %d\nfixed: %zu\nhandles: %zu\n", pd_constraint_count(pd), sc.n_fixed,
            sc.n_handles);
    fprintf(rf, "mode: %s\n", sc.dynamic_steps > 0 ? "dynamic" : "static");
    if (sc.dynamic_steps > 0)
        fprintf(rf, "steps: %d\n", sc.dynamic_steps);
    fprintf(rf, "iterations: %d\nstop: %s\n", total_iters, pd_stop_name(rep.stop));
    fprintf(rf, "energy: %.9g\nenergy_start: %.9g\n", rep.energy, rep.energy_start);
    fprintf(rf, "max_violation: %.6g\nmax_edge_error: %.6g\n", rep.max_violation,
            rep.max_edge_error);
    fprintf(rf, "regularised: %s\naccel: %s\n", rep.regularised ? "yes" : "no",
            rep.accel ? "on" : "off");
    fprintf(rf, "seconds: %.3f\n", seconds);
    fprintf(rf, "valid: %s%s%s\n", valid ? "yes" : "no", valid ? "" : " ", valid ? "" : verr.message);
    rc = CLI_OK;
    goto done;
fail:
    cli_print_error(&err);
done:
    pd_free(&pd);
    physics_scene_free(&sc);
    mesh_free(&m);
    return rc;
}
