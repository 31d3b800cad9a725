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

#define MAX_SELECTORS 16

/* One --fix / --handle selector: a side of the rest plane, or a disc. */
struct selector {
    const char *side; /* NULL for a disc */
    double u, v, r;
};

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

/* Append the vertices a selector picks to *list (kept a set by mark). */
static int add_selection(const mesh *m, const struct selector *sel, unsigned char *mark,
                         uint32_t *list, size_t *n, kiri_error *err)
{
    uint32_t *pick;
    size_t np;
    double tol = 1e-9 * (1 + mesh_mean_edge_rest_length(m));
    int rc = sel->side ? physics_select_side(m, sel->side, tol, &pick, &np, err)
                       : physics_select_disc(m, sel->u, sel->v, sel->r, &pick, &np, err);
    if (rc)
        return rc;
    for (size_t k = 0; k < np; k++)
        if (!mark[pick[k]]) {
            mark[pick[k]] = 1;
            list[(*n)++] = pick[k];
        }
    kiri_free(pick);
    return KIRI_OK;
}

int cli_solve(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *mat_name = "paper";
    struct selector fix_sel[MAX_SELECTORS], handle_sel[MAX_SELECTORS];
    int nfix = 0, nhandle = 0, iters = -1, accel = -1, dyn_steps = 0;
    double pull[3] = {0, 0, 0}, gravity = 0, dt = 0.01, damping = 0.02, perturb = 0;
    pd_preset preset = PD_PRESET_NORMAL;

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
            struct selector sl = {NULL, 0, 0, 0};
            if (disc) {
                if (more < 3 || cli_parse_double(argv[i + 1], &sl.u) ||
                    cli_parse_double(argv[i + 2], &sl.v) || cli_parse_double(argv[i + 3], &sl.r) ||
                    sl.r < 0)
                    return solve_usage_error("expected U V R (R >= 0) after", a);
                i += 3;
            } else {
                if (more < 1 || !parse_side(argv[i + 1]))
                    return solve_usage_error("expected left, right, bottom or top after", a);
                sl.side = argv[++i];
            }
            if ((fix ? nfix : nhandle) == MAX_SELECTORS)
                return solve_usage_error("too many", a);
            if (fix)
                fix_sel[nfix++] = sl;
            else
                handle_sel[nhandle++] = sl;
        } else if (!strcmp(a, "--pull")) {
            if (more < 3 || cli_parse_double(argv[i + 1], &pull[0]) ||
                cli_parse_double(argv[i + 2], &pull[1]) || cli_parse_double(argv[i + 3], &pull[2]))
                return solve_usage_error("expected three numbers after", a);
            i += 3;
        } else if (!strcmp(a, "--gravity") || !strcmp(a, "--dt") || !strcmp(a, "--damping") ||
                   !strcmp(a, "--perturb")) {
            double v;
            if (more < 1 || cli_parse_double(argv[i + 1], &v))
                return solve_usage_error("expected a number after", a);
            if (!strcmp(a, "--gravity"))
                gravity = v;
            else if (!strcmp(a, "--dt"))
                dt = v;
            else if (!strcmp(a, "--perturb"))
                perturb = v;
            else
                damping = v;
            i++;
        } else if (!strcmp(a, "--iters") || !strcmp(a, "--dynamic")) {
            char *end;
            long v = more ? strtol(argv[i + 1], &end, 10) : -1;
            if (!more || *end || v < 1 || v > 100000000)
                return solve_usage_error("expected a positive count after", a);
            if (a[2] == 'i')
                iters = (int)v;
            else
                dyn_steps = (int)v;
            i++;
        } else if (!strcmp(a, "--accel")) {
            if (more < 1 || (strcmp(argv[i + 1], "on") && strcmp(argv[i + 1], "off")))
                return solve_usage_error("expected on or off after", a);
            accel = !strcmp(argv[++i], "on");
        } else if (!strcmp(a, "--preset")) {
            const char *p = more ? argv[i + 1] : "";
            if (!strcmp(p, "draft"))
                preset = PD_PRESET_DRAFT;
            else if (!strcmp(p, "normal"))
                preset = PD_PRESET_NORMAL;
            else if (!strcmp(p, "exact"))
                preset = PD_PRESET_EXACT;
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
    const physics_material *mat = physics_material_find(mat_name);
    if (!mat)
        return solve_usage_error("unknown material", mat_name);
    if (!(dt > 0) || damping < 0 || damping > 1)
        return solve_usage_error("--dt must be > 0 and --damping in [0, 1]", NULL);

    int rc = CLI_BAD_INPUT;
    kiri_error err = {0};
    mesh m;
    mesh_init(&m);
    pd_solver *pd = NULL;
    unsigned char *mark = NULL;
    uint32_t *fixed = NULL, *handles = NULL;
    size_t n_fixed = 0, n_handles = 0;
    physics_counts counts;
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
    mark = kiri_calloc(m.nv, 2);
    fixed = kiri_malloc(m.nv * sizeof *fixed);
    handles = kiri_malloc(m.nv * sizeof *handles);
    if (!mark || !fixed || !handles) {
        kiri_fail(&err, KIRI_ERR_NOMEM, "out of memory");
        goto fail;
    }
    for (int s = 0; s < nfix; s++)
        if (add_selection(&m, &fix_sel[s], mark, fixed, &n_fixed, &err))
            goto fail;
    for (int s = 0; s < nhandle; s++)
        if (add_selection(&m, &handle_sel[s], mark + m.nv, handles, &n_handles, &err))
            goto fail;

    /* A flat sheet pulled in its plane stays in it by symmetry; a small
     * smooth ripple lets it find the out-of-plane shape real paper takes. */
    if (perturb != 0)
        for (size_t v = 0; v < m.nv; v++)
            m.x[3 * v + 2] += perturb * sin(1.3 * m.rest[2 * v]) * cos(1.7 * m.rest[2 * v + 1]);
    pd = physics_build(&m, mat, NULL, fixed, n_fixed, handles, n_handles, pull, NULL, &counts, &err);
    if (!pd)
        goto fail;
    pd_settings set;
    pd_settings_default(&set);
    pd_settings_preset(&set, preset);
    if (iters > 0)
        set.max_iters = iters;
    set.accel = accel;
    if (gravity != 0) {
        const double g[3] = {0, 0, -gravity};
        if (pd_set_gravity(pd, g, &err))
            goto fail;
    }
    double seconds = 0;
    int total_iters = 0;
    if (dyn_steps > 0) {
        if (pd_set_mode(pd, PD_DYNAMIC, dt, damping, &err))
            goto fail;
        for (int s = 0; s < dyn_steps; s++) {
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
            mat->name);
    fprintf(rf, "constraints: %d\nfixed: %zu\nhandles: %zu\n", pd_constraint_count(pd), n_fixed,
            n_handles);
    fprintf(rf, "mode: %s\n", dyn_steps > 0 ? "dynamic" : "static");
    if (dyn_steps > 0)
        fprintf(rf, "steps: %d\n", dyn_steps);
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
    kiri_free(mark);
    kiri_free(fixed);
    kiri_free(handles);
    mesh_free(&m);
    return rc;
}
