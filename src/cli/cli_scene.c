/* cli_scene.c - `kiri solve SCENE.yaml`: run a scene file headless through
 * the pipeline, with a progress line on a terminal, the key: value report
 * (or one JSON object), and the scene's exports. */
#include "cli/cli.h"
#include "pipeline/pipeline.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void scene_usage_line(FILE *f)
{
    fprintf(f, "usage: kiri solve SCENE.yaml [-o OUT.obj] [--preset draft|normal|exact] [--json]\n"
               "                  [--accel on|off] [--iters N] [--steps K] [--threads T]\n"
               "                  [--max-seconds S]\n");
}

static void scene_help(FILE *f)
{
    scene_usage_line(f);
    fprintf(f,
            "\nRun a scene file: build its meshes, cut its patterns, glue, build its\n"
            "constraint sets, solve, run its steps, and write its exports (export.obj,\n"
            "export.layout). docs/scenes.md describes the file.\n\n"
            "options:\n"
            "  -o, --output FILE   write the OBJ here instead of export.obj (- for stdout;\n"
            "                      the report then goes to stderr)\n"
            "  --preset P          draft, normal or exact instead of the scene's solve.preset\n"
            "  --json              print the report as one JSON object\n"
            "  --accel on|off      Anderson acceleration instead of the scene's solve.accel\n"
            "  --iters N           at most N iterations per solve\n"
            "  --steps K           run only the first K step runs (each repeat counts one)\n"
            "  --threads T         at most T threads (default: all cores)\n"
            "  --max-seconds S     stop each solve after S seconds (stop: max_seconds)\n\n"
            "On a terminal a progress line on stderr rewrites itself: step, iteration,\n"
            "energy, the largest violation when the last step ended, ms per iteration.\n"
            "Then key: value lines: scene, material,\n"
            "mesh.NAME (vertices, faces, components of each mesh after its cuts),\n"
            "vertices, faces, components (of the glued sheet), set.NAME (type, elements,\n"
            "weight, range), constraints, fixed, handles, creases, mode, stages (what\n"
            "the first solve ran), step.K (stages, iterations, stop, energy of each\n"
            "step run), steps_run, iterations (all solves), stop, energy,\n"
            "energy_start, max_violation, max_edge_error, max_strain, max_area_error,\n"
            "handle_distance, handle_distance_rel, degenerate, regularised, accel,\n"
            "bbox_size (x y z extents), thickness (extent normal to the best-fit\n"
            "plane), max_right_angle_error (degrees, quads with right-angled rest\n"
            "corners), seconds, obj, layout, valid.\n\n"
            "exit codes: 0 solved and written; 1 bad input (kiri: file:line:column:\n"
            "message on stderr; nothing written, old exports intact); 2 usage error.\n");
}

enum { OPT_PRESET = 256, OPT_JSON, OPT_STEPS, OPT_THREADS, OPT_MAX_SECONDS, OPT_ACCEL, OPT_ITERS };

static const struct option scene_options[] = {
    {"help", no_argument, NULL, 'h'},
    {"output", required_argument, NULL, 'o'},
    {"preset", required_argument, NULL, OPT_PRESET},
    {"json", no_argument, NULL, OPT_JSON},
    {"steps", required_argument, NULL, OPT_STEPS},
    {"threads", required_argument, NULL, OPT_THREADS},
    {"max-seconds", required_argument, NULL, OPT_MAX_SECONDS},
    {"accel", required_argument, NULL, OPT_ACCEL},
    {"iters", required_argument, NULL, OPT_ITERS},
    {NULL, 0, NULL, 0},
};

struct scene_args {
    const char *scene, *out;
    int json;
    pipe_options o;
};

static int scene_usage_error(const char *msg, const char *arg)
{
    return cli_usage_error("solve", scene_usage_line, msg, arg);
}

static int scene_number(const cli_args *a, double lo, double *out)
{
    if (!a->value)
        return scene_usage_error("missing number after", a->typed);
    if (cli_parse_double(a->value, out) || *out < lo) {
        fprintf(stderr, "kiri solve: %s wants a number >= %g, not '%s'\n", a->typed, lo, a->value);
        scene_usage_line(stderr);
        return CLI_USAGE;
    }
    return CLI_OK;
}

static int scene_parse(int argc, char **argv, struct scene_args *sa)
{
    int code = CLI_OK, c;
    cli_args a;
    double num;
    memset(sa, 0, sizeof *sa);
    pipe_options_default(&sa->o);
    cli_args_begin(&a, argc, argv, "ho:", scene_options,
                   CLI_ARGS_LONG_EQUALS | CLI_ARGS_SHORT_EQUALS);
    while (code == CLI_OK && (c = cli_args_next(&a)) != CLI_ARG_END) {
        switch (c) {
        case 'h': scene_help(stdout); return CLI_OK;
        case 'o':
            if (!a.value)
                code = scene_usage_error("missing file after", a.typed);
            sa->out = a.value;
            break;
        case OPT_JSON: sa->json = 1; break;
        case OPT_PRESET:
            if (!a.value)
                code = scene_usage_error("missing preset after", a.typed);
            else if (!strcmp(a.value, "draft"))
                sa->o.preset = PD_PRESET_DRAFT;
            else if (!strcmp(a.value, "normal"))
                sa->o.preset = PD_PRESET_NORMAL;
            else if (!strcmp(a.value, "exact"))
                sa->o.preset = PD_PRESET_EXACT;
            else
                code = scene_usage_error("--preset is draft, normal or exact, not", a.value);
            break;
        case OPT_STEPS:
            if (!(code = scene_number(&a, 0, &num)))
                sa->o.max_step_runs = (long)num;
            break;
        case OPT_THREADS:
            if (!(code = scene_number(&a, 0, &num)))
                sa->o.threads = (int)num;
            break;
        case OPT_MAX_SECONDS: code = scene_number(&a, 0, &sa->o.max_seconds); break;
        case OPT_ITERS:
            if (!(code = scene_number(&a, 1, &num)))
                sa->o.max_iters = num > 1e9 ? 1000000000 : (int)num;
            break;
        case OPT_ACCEL:
            if (a.value && !strcmp(a.value, "on"))
                sa->o.accel = 1;
            else if (a.value && !strcmp(a.value, "off"))
                sa->o.accel = 0;
            else
                code = scene_usage_error("--accel is on or off, not", a.value ? a.value : "nothing");
            break;
        case CLI_ARG_OPERAND:
            if (sa->scene)
                code = scene_usage_error("one scene at a time; extra", a.value);
            sa->scene = a.value;
            break;
        default: code = scene_usage_error("unknown option", a.typed);
        }
    }
    if (code != CLI_OK)
        return code;
    if (!sa->scene)
        return scene_usage_error("which scene? (SCENE.yaml)", NULL);
    return -1;
}

/* The progress line: rewritten in place on a terminal, at most 10 a second. */
struct progress {
    double last;
};

static int scene_progress(void *data, const pipe_progress *pp)
{
    struct progress *pr = data;
    if (pp->seconds - pr->last < 0.1 && pp->iteration > 1)
        return 0;
    pr->last = pp->seconds;
    fprintf(stderr, "\r\033[Kstep %ld  iteration %d  energy %.6g", pp->step, pp->iteration,
            pp->energy);
    if (isfinite(pp->violation))
        fprintf(stderr, "  violation %.3g (last step)", pp->violation);
    fprintf(stderr, "  %.3g ms/iter", pp->iteration > 0 ? 1e3 * pp->seconds / pp->iteration : 0.0);
    fflush(stderr);
    return 0;
}

/* ---- the report ---------------------------------------------------------- */

/* One report line: key: value as text, or "key": value in the JSON object. */
struct out {
    FILE *f;
    int json, first;
};

static void put_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            fprintf(f, "\\%c", ch);
        else if (ch < 0x20)
            fprintf(f, "\\u%04x", ch);
        else
            fputc(ch, f);
    }
    fputc('"', f);
}

static void key(struct out *o, const char *k)
{
    if (o->json) {
        fprintf(o->f, "%s", o->first ? "{" : ", ");
        put_json_string(o->f, k);
        fprintf(o->f, ": ");
    } else {
        fprintf(o->f, "%s: ", k);
    }
    o->first = 0;
}

static void put_str(struct out *o, const char *k, const char *v)
{
    key(o, k);
    if (o->json)
        put_json_string(o->f, v);
    else
        fprintf(o->f, "%s\n", v);
}

static void put_num(struct out *o, const char *k, double v)
{
    key(o, k);
    if (o->json && !isfinite(v))
        fprintf(o->f, "null");
    else
        fprintf(o->f, o->json ? "%.9g" : "%.9g\n", v);
}

static void put_int(struct out *o, const char *k, long v)
{
    key(o, k);
    fprintf(o->f, o->json ? "%ld" : "%ld\n", v);
}

/* A group of fields: in text one line "a=1 b=2", in JSON an object. */
static void put_fields(struct out *o, const char *k, const char *text, const char *json)
{
    key(o, k);
    fprintf(o->f, "%s%s", o->json ? json : text, o->json ? "" : "\n");
}

static void report_meshes(struct out *o, const pipeline *p)
{
    for (size_t i = 0; i < pipe_nmeshes(p); i++) {
        const pipe_mesh_info *mi = pipe_mesh_at(p, i);
        char k[160], t[256], j[256];
        snprintf(k, sizeof k, "mesh.%s", mi->name);
        snprintf(t, sizeof t, "vertices %zu faces %zu components %zu edges_cut %zu cut_length %.9g",
                 mi->vertices, mi->faces, mi->components, mi->edges_cut, mi->cut_length);
        snprintf(j, sizeof j,
                 "{\"vertices\": %zu, \"faces\": %zu, \"components\": %zu, \"edges_cut\": %zu, "
                 "\"cut_length\": %.9g}",
                 mi->vertices, mi->faces, mi->components, mi->edges_cut, mi->cut_length);
        put_fields(o, k, t, j);
    }
}

static void report_sets(struct out *o, const pipeline *p)
{
    for (size_t i = 0; i < pipe_nsets(p); i++) {
        const pipe_set_info *s = pipe_set_at(p, i);
        char k[160], t[320], j[320], range[64] = "", jrange[64] = "";
        if (physics_set_type_has_range(s->type)) {
            snprintf(range, sizeof range, " range %.6g %.6g", s->lo, s->hi);
            snprintf(jrange, sizeof jrange, ", \"range\": [%.9g, %.9g]", s->lo, s->hi);
        }
        snprintf(k, sizeof k, "set.%s", s->name);
        snprintf(t, sizeof t, "%s elements %zu weight %.6g%s%s", physics_set_type_name(s->type),
                 s->elements, s->weight, range, s->from_material ? " (material)" : "");
        snprintf(j, sizeof j,
                 "{\"type\": \"%s\", \"elements\": %zu, \"weight\": %.9g%s, \"material\": %s}",
                 physics_set_type_name(s->type), s->elements, s->weight, jrange,
                 s->from_material ? "true" : "false");
        put_fields(o, k, t, j);
    }
}

static void report_steps(struct out *o, const pipeline *p)
{
    for (size_t i = 1; i < pipe_nsolves(p); i++) {
        const pipe_solve_info *si = pipe_solve_at(p, i);
        char k[32], st[160], t[320], j[320];
        pipe_stages_text(si->stages, st, sizeof st);
        snprintf(k, sizeof k, "step.%ld", si->step);
        snprintf(t, sizeof t, "stages %s iterations %d stop %s energy %.9g", st, si->iterations,
                 pd_stop_name(si->stop), si->energy);
        snprintf(j, sizeof j,
                 "{\"stages\": \"%s\", \"iterations\": %d, \"stop\": \"%s\", \"energy\": %.9g}", st,
                 si->iterations, pd_stop_name(si->stop), si->energy);
        put_fields(o, k, t, j);
    }
}

static void scene_report(FILE *f, int json, const char *scene, const pipeline *p,
                         const kiri_error *verr)
{
    struct out o = {f, json, 1};
    const mesh *m = pipe_sheet(p);
    const pd_report *rep = pipe_report(p);
    const physics_measure *ms = pipe_measure(p);
    pipe_shape sh;
    pipe_shape_of(p, &sh);
    put_str(&o, "scene", scene);
    put_str(&o, "material", pipe_material_name(p));
    report_meshes(&o, p);
    put_int(&o, "vertices", (long)mesh_n_vertices(m));
    put_int(&o, "faces", (long)mesh_n_faces(m));
    put_int(&o, "components", (long)pipe_components(p));
    report_sets(&o, p);
    put_int(&o, "constraints", pipe_constraint_count(p));
    put_int(&o, "fixed", (long)pipe_n_fixed(p));
    put_int(&o, "handles", (long)pipe_n_handles(p));
    put_int(&o, "creases", (long)pipe_n_creases(p));
    put_str(&o, "mode", pipe_scene(p)->solve.mode == SCENE_DYNAMIC ? "dynamic" : "static");
    char st[160];
    pipe_stages_text(pipe_nsolves(p) ? pipe_solve_at(p, 0)->stages : 0, st, sizeof st);
    put_str(&o, "stages", st);
    report_steps(&o, p);
    long iters = 0;
    double secs = 0;
    for (size_t i = 0; i < pipe_nsolves(p); i++)
        iters += pipe_solve_at(p, i)->iterations, secs += pipe_solve_at(p, i)->seconds;
    put_int(&o, "steps_run", pipe_nsolves(p) ? (long)pipe_nsolves(p) - 1 : 0);
    put_int(&o, "iterations", iters);
    put_str(&o, "stop", pd_stop_name(rep->stop));
    put_num(&o, "energy", rep->energy);
    put_num(&o, "energy_start", rep->energy_start);
    put_num(&o, "max_violation", rep->max_violation);
    put_num(&o, "max_edge_error", ms->max_edge_error);
    put_num(&o, "max_strain", ms->max_strain);
    put_num(&o, "max_area_error", ms->max_area_error);
    put_num(&o, "handle_distance", ms->handle_distance);
    put_num(&o, "handle_distance_rel", ms->handle_distance_rel);
    put_int(&o, "degenerate", rep->degenerate);
    put_str(&o, "regularised", rep->regularised ? "yes" : "no");
    put_str(&o, "accel", rep->accel ? "on" : "off");
    char t[160], j[160];
    snprintf(t, sizeof t, "%.9g %.9g %.9g", sh.bbox[0], sh.bbox[1], sh.bbox[2]);
    snprintf(j, sizeof j, "[%.9g, %.9g, %.9g]", sh.bbox[0], sh.bbox[1], sh.bbox[2]);
    put_fields(&o, "bbox_size", t, j);
    put_num(&o, "thickness", sh.thickness);
    put_num(&o, "max_right_angle_error", sh.max_right_angle_error);
    key(&o, "seconds");
    fprintf(f, json ? "%.3f" : "%.3f\n", secs);
    put_str(&o, "obj", pipe_obj_written(p) ? pipe_obj_written(p) : "none");
    put_str(&o, "layout", pipe_layout_written(p) ? pipe_layout_written(p) : "none");
    if (pipe_layout_written(p)) {
        const mesh_layout_stats *ls = pipe_layout_stats(p);
        put_num(&o, "layout_cut_length", ls->length[MESH_LAYOUT_CUT]);
        put_int(&o, "layout_paths", (long)(ls->paths[MESH_LAYOUT_CUT] + ls->paths[MESH_LAYOUT_FOLD] +
                                           ls->paths[MESH_LAYOUT_OUTLINE]));
    }
    if (verr->status == KIRI_OK) {
        put_str(&o, "valid", "yes");
    } else {
        char v[600];
        snprintf(v, sizeof v, "no %s", verr->message);
        put_str(&o, "valid", v);
    }
    if (json)
        fprintf(f, "}\n");
}

int cli_solve_scene(int argc, char **argv)
{
    struct scene_args sa;
    int rc = scene_parse(argc, argv, &sa);
    if (rc >= 0)
        return rc;
    kiri_error err = {0}, verr = {0};
    scene_desc *desc = NULL;
    pipeline *p = NULL;
    struct progress pr = {-1};
    if (isatty(STDERR_FILENO)) {
        sa.o.progress = scene_progress;
        sa.o.progress_data = &pr;
    }
    rc = CLI_BAD_INPUT;
    if (scene_load(sa.scene, &desc, &err) || !(p = pipe_new(&err)))
        goto fail;
    int failed = pipe_run_scene(p, desc, &sa.o, &err) != KIRI_OK;
    if (sa.o.progress && pr.last >= 0)
        fprintf(stderr, "\r\033[K");
    if (failed)
        goto fail;
    for (size_t i = 0; i < pipe_nwarnings(p); i++) {
        char buf[1100];
        const kiri_error *w = pipe_warning_at(p, i);
        kiri_error_format(w, buf, sizeof buf);
        char *colon = strstr(buf, w->message);
        if (colon)
            *colon = 0;
        fprintf(stderr, "%swarning: %s\n", buf, w->message);
    }
    mesh_validate(pipe_sheet(p), &verr);
    if (pipe_export(p, sa.out, &err))
        goto fail;
    int to_stdout = sa.out && !strcmp(sa.out, "-");
    scene_report(to_stdout ? stderr : stdout, sa.json, sa.scene, p, &verr);
    rc = CLI_OK;
    goto done;
fail:
    cli_print_error(&err);
done:
    pipe_free(&p);
    return rc;
}
