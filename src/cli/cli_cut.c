/* cli_cut.c - `kiri cut IN.obj PATTERN.svg... -o OUT.obj`: place SVG patterns
 * on a mesh's rest plane, cut, and write the result with key: value lines. */
#include "base/alloc.h"
#include "cli/cli.h"
#include "map/map.h"
#include "mesh/mesh.h"
#include "mesh/mesh_obj.h"
#include "svg/svg.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void cut_usage_line(FILE *f)
{
    fprintf(f, "usage: kiri cut IN.obj PATTERN.svg [PATTERN.svg ...] -o OUT.obj [--snap F]\n"
               "                [--clamp-weight W] [--tolerance F] [--color COLOR=MODE ...]\n");
}

static void cut_help(FILE *f)
{
    cut_usage_line(f);
    fprintf(f,
            "\nPlace each SVG pattern on the mesh's rest plane (its viewBox fitted to the\n"
            "rest-plane bounding box, aspect kept, centred, SVG's y axis flipped up), then\n"
            "cut along every cut and clamp shape at once. The rest plane comes from the\n"
            "OBJ's vt coordinates, or from x and y when the file has none.\n\n"
            "Shapes by mode (class, data-kiri, or stroke colour: red/black cut, blue fold,\n"
            "green/lime fix, magenta handle; --color changes what a colour means):\n"
            "  cut     walk the curve: insert a vertex at each edge crossing, split faces\n"
            "  clamp   follow the existing edges closest to the curve (no new vertices)\n"
            "  fold    insert the curve's edges and mark them as creases, no cut\n"
            "  fix, handle   closed shapes selecting the vertices inside them\n"
            "  outline a closed shape the sheet is cropped to\n"
            "  ignore  left out\n"
            "Open fix, handle and outline pieces whose ends meet are joined into one\n"
            "closed curve. One still open is an error when its data-kiri or class says\n"
            "the mode, and a warning (file:line:column: warning: ..., the shape left\n"
            "out) when its colour does.\n"
            "The OBJ written keeps the fixed and handle vertices and the creases as\n"
            "`# kiri:` comment lines, which kiri solve takes up.\n"
            "A curve that starts or ends inside a face begins or ends at its first or\n"
            "last crossing.\n\n"
            "options:\n"
            "  -o, --output FILE   where to write the cut mesh (required; - for stdout,\n"
            "                      the report then goes to stderr)\n"
            "  --snap F            a crossing within F mean edge lengths of a vertex uses\n"
            "                      the vertex (default 0.05)\n"
            "  --clamp-weight W    clamp cost = edge length + W * distance from the curve\n"
            "                      (default 1)\n"
            "  --tolerance F       flatten curves to within F mean edge lengths\n"
            "                      (default 0.05)\n"
            "  --color COLOR=MODE  shapes of this stroke (or fill) colour take MODE (cut,\n"
            "                      clamp, fold, fix, handle, outline, ignore); COLOR is a\n"
            "                      CSS colour: a name, #rgb, #rrggbb, rgb(r,g,b) or\n"
            "                      rgb(r%%,g%%,b%%). Repeatable. A colour within 64 (RGB\n"
            "                      distance) of a table colour takes the nearest's mode.\n\n"
            "prints key: value lines: shapes (polylines read, per mode: shapes: cut=12\n"
            "fold=3, or none), crossings (vertices inserted), snapped, face_splits,\n"
            "edges_cut, cut_length (rest-plane length of the edges cut), creases, fixed,\n"
            "handles, missed (shapes that touched nothing), gaps, relocated (vertices\n"
            "moved onto a curve), corners (drawn corners given a vertex), unresolved\n"
            "and unresolved_length (pieces too short for the mesh), resolve_edge (an\n"
            "edge length that would resolve them), clamp_deviation (when clamp shapes\n"
            "were cut: the largest distance of their edge path from the drawing, in\n"
            "edge lengths), vertices, edges, faces, boundary_loops, components, valid\n"
            "(yes, or no and why).\n\n"
            "exit codes: 0 cut and written; 1 bad input (kiri: file:line: message on\n"
            "stderr, nothing written); 2 usage error.\n");
}

static int cut_usage_error(const char *msg, const char *arg)
{
    return cli_usage_error("cut", cut_usage_line, msg, arg);
}


enum { OPT_SNAP = 256, OPT_CLAMP_WEIGHT, OPT_TOLERANCE, OPT_COLOR };

static const struct option cut_options[] = {
    {"help", no_argument, NULL, 'h'},
    {"output", required_argument, NULL, 'o'},
    {"snap", required_argument, NULL, OPT_SNAP},
    {"clamp-weight", required_argument, NULL, OPT_CLAMP_WEIGHT},
    {"tolerance", required_argument, NULL, OPT_TOLERANCE},
    {"color", required_argument, NULL, OPT_COLOR},
    {NULL, 0, NULL, 0},
};

/* --snap, --clamp-weight, --tolerance: a number >= 0 (the tolerance > 0). */
static int cut_number(const cli_args *a, int c, map_options *o)
{
    double *target = c == OPT_SNAP ? &o->snap : c == OPT_CLAMP_WEIGHT ? &o->clamp_weight : &o->tolerance;
    const char *name = c == OPT_SNAP ? "--snap" : c == OPT_CLAMP_WEIGHT ? "--clamp-weight" : "--tolerance";
    if (!a->value)
        return cut_usage_error("missing number after", a->typed);
    if (cli_parse_double(a->value, target) || *target < 0 || (c == OPT_TOLERANCE && !(*target > 0))) {
        fprintf(stderr, "kiri cut: %s wants a number %s, not '%s'\n", name,
                c == OPT_TOLERANCE ? "> 0" : ">= 0", a->value);
        cut_usage_line(stderr);
        return CLI_USAGE;
    }
    return CLI_OK;
}

/* What a kiri cut command line says. pats points into argv; the array
 * itself is the caller's to kiri_free, whatever cut_parse returns. */
struct cut_args {
    const char *in, *out;
    const char **pats;
    size_t npats;
    map_options o;
    svg_options so; /* the colour table, with the --color overrides */
};

/* Read the command line into ca, in the order typed, then check that it
 * names a mesh, patterns and an output. Returns -1 to go on, or the exit
 * code (0 after --help; CLI_USAGE after a usage error, already printed). */
static int cut_parse(int argc, char **argv, struct cut_args *ca)
{
    int code = CLI_OK, c;
    cli_args a;
    memset(ca, 0, sizeof *ca);
    ca->o = map_options_default();
    ca->so = svg_options_default();
    ca->pats = kiri_calloc((size_t)(argc > 0 ? argc : 1), sizeof *ca->pats);
    if (!ca->pats) {
        fprintf(stderr, "kiri cut: out of memory\n");
        return CLI_BAD_INPUT;
    }
    /* Values may also follow an "=" (-o=FILE, --snap=0.1). */
    cli_args_begin(&a, argc, argv, "ho:", cut_options, CLI_ARGS_LONG_EQUALS | CLI_ARGS_SHORT_EQUALS);
    while (code == CLI_OK && (c = cli_args_next(&a)) != CLI_ARG_END) {
        switch (c) {
        case 'h':
            cut_help(stdout);
            return CLI_OK;
        case 'o':
            if (!a.value)
                code = cut_usage_error("missing file after", a.typed);
            ca->out = a.value;
            break;
        case CLI_ARG_UNKNOWN:
            code = cut_usage_error("unknown option", a.typed);
            break;
        case OPT_COLOR: {
            kiri_error cerr;
            if (!a.value) {
                code = cut_usage_error("missing COLOR=MODE after", a.typed);
            } else if (svg_options_parse_color_arg(&ca->so, a.value, &cerr)) {
                fprintf(stderr, "kiri cut: --color %s: %s\n", a.value, cerr.message);
                cut_usage_line(stderr);
                code = CLI_USAGE;
            }
            break;
        }
        case CLI_ARG_OPERAND: /* the mesh first, then the patterns */
            if (!ca->in)
                ca->in = a.value;
            else
                ca->pats[ca->npats++] = a.value;
            break;
        default:
            code = cut_number(&a, c, &ca->o);
        }
    }
    if (code != CLI_OK)
        return code;
    if (!ca->in)
        return cut_usage_error("which mesh? (IN.obj)", NULL);
    if (!ca->npats)
        return cut_usage_error("which patterns? (one or more PATTERN.svg)", NULL);
    if (!ca->out)
        return cut_usage_error("-o OUT.obj is required (-o - writes to standard output)", NULL);
    return -1;
}

/* Read IN.obj, then each pattern, placed on the mesh's rest plane
 * (*docs: one per pattern, the caller frees each and the array). */
static int cut_load(const struct cut_args *ca, mesh *m, svg_doc ***docs, kiri_error *err)
{
    int rc = mesh_obj_read(ca->in, m, err);
    if (rc)
        return rc;
    *docs = kiri_calloc(ca->npats, sizeof **docs);
    if (!*docs)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
    for (size_t k = 0; k < ca->npats && !rc; k++)
        rc = map_read_svg(m, ca->pats[k], &ca->so, &ca->o, &(*docs)[k], err);
    return rc;
}

/* Each pattern's warnings on stderr, as file:line:column: warning: ... */
static void cut_warnings(const struct cut_args *ca, svg_doc *const *docs)
{
    for (size_t k = 0; docs && k < ca->npats; k++) {
        const svg_doc *d = docs[k];
        if (!d)
            continue;
        for (size_t i = 0; i < d->nwarnings; i++) {
            const svg_warning *w = &d->warnings[i];
            fprintf(stderr, "%s", ca->pats[k]);
            if (w->line > 0)
                fprintf(stderr, ":%ld", w->line);
            if (w->line > 0 && w->column > 0)
                fprintf(stderr, ":%ld", w->column);
            fprintf(stderr, ": warning: %s\n", w->message);
        }
        if (d->nwarnings_total > d->nwarnings)
            fprintf(stderr, "%s: warning: %zu more warnings not shown\n", ca->pats[k],
                    d->nwarnings_total - d->nwarnings);
    }
}

/* shapes: the polylines read from every pattern, counted per mode
 * ("shapes: cut=12 fold=3 ignore=2", modes in svg_mode order, those with
 * none left out; "shapes: none" when there are none). */
static void cut_report_shapes(FILE *rep, svg_doc *const *docs, size_t ndocs)
{
    size_t count[SVG_MODE_COUNT] = {0}, ignored = 0;
    for (size_t k = 0; k < ndocs; k++) {
        for (size_t i = 0; i < docs[k]->nshapes; i++) {
            svg_mode md = docs[k]->shapes[i].mode;
            if (md >= 0 && md < SVG_MODE_COUNT)
                count[md]++;
        }
        ignored += docs[k]->nignored;
    }
    int any = 0;
    fprintf(rep, "shapes:");
    for (int md = 0; md < SVG_MODE_COUNT; md++)
        if (count[md]) {
            fprintf(rep, " %s=%zu", svg_mode_name((svg_mode)md), count[md]);
            any = 1;
        }
    if (ignored) {
        fprintf(rep, " ignore=%zu", ignored);
        any = 1;
    }
    fprintf(rep, "%s\n", any ? "" : " none");
}

/* The key: value lines but the last (valid:), in the order help gives. */
static void cut_report(FILE *rep, const mesh *m, const map_result *res)
{
    fprintf(rep, "crossings: %zu\n", res->crossings);
    fprintf(rep, "snapped: %zu\n", res->snapped);
    fprintf(rep, "face_splits: %zu\n", res->face_splits);
    fprintf(rep, "edges_cut: %zu\n", res->edges_cut);
    fprintf(rep, "cut_length: %.12g\n", res->cut_length);
    fprintf(rep, "creases: %zu\n", res->creases);
    fprintf(rep, "fixed: %zu\n", res->n_fixed);
    fprintf(rep, "handles: %zu\n", res->n_handles);
    fprintf(rep, "missed: %zu\n", res->missed);
    fprintf(rep, "relocated: %zu\n", res->relocated);
    fprintf(rep, "corners: %zu\n", res->corners);
    fprintf(rep, "unresolved: %zu\n", res->unresolved);
    fprintf(rep, "unresolved_length: %.12g\n", res->unresolved_length);
    fprintf(rep, "resolve_edge: %.12g\n", res->resolve_edge);
    if (res->clamped)
        fprintf(rep, "clamp_deviation: %.6g\n", res->clamp_deviation);
    fprintf(rep, "gaps: %zu\n", res->gaps);
    fprintf(rep, "vertices: %zu\n", mesh_n_vertices(m));
    fprintf(rep, "edges: %zu\n", mesh_n_edges(m));
    fprintf(rep, "faces: %zu\n", mesh_n_faces(m));
    fprintf(rep, "boundary_loops: %zu\n", mesh_count_boundary_loops(m));
    fprintf(rep, "components: %zu\n", res->components);
}

/* kiri cut, step by step: parse; read the mesh and the patterns; cut along
 * all of them at once (map_apply); validate; write; report. Nothing is
 * written unless every step before worked and the cut mesh is valid, and
 * the report comes once the OBJ is in place, so a failed write prints only
 * its error; an old OUT.obj stays intact (the write is atomic). The OBJ
 * carries the fix and handle selections and the creases (mesh_obj.h's
 * `# kiri:` block) for kiri solve. With -o - the OBJ goes to stdout and the
 * report to stderr. */
int cli_cut(int argc, char **argv)
{
    struct cut_args ca;
    int code = cut_parse(argc, argv, &ca);
    mesh m;
    svg_doc **docs = NULL;
    map_result res;
    kiri_error err, verr;
    mesh_init(&m);
    map_result_init(&res);
    kiri_error_clear(&err);
    kiri_error_clear(&verr);
    if (code >= 0)
        goto out;
    code = CLI_BAD_INPUT;
    int loaded = cut_load(&ca, &m, &docs, &err) == KIRI_OK;
    cut_warnings(&ca, docs);
    if (!loaded || map_apply(&m, (const svg_doc *const *)docs, ca.pats, ca.npats, &ca.o, &res, &err))
        goto fail;
    int valid = mesh_validate(&m, &verr) == KIRI_OK;

    int to_stdout = !strcmp(ca.out, "-");
    FILE *rep = to_stdout ? stderr : stdout;
    if (!valid) {
        /* a bug, not bad input: say so and write nothing */
        cut_report_shapes(rep, docs, ca.npats);
        cut_report(rep, &m, &res);
        fprintf(rep, "valid: no %s\n", verr.message);
        kiri_fail(&err, KIRI_ERR_TOPOLOGY, "the cut mesh is not valid (%s); nothing written", verr.message);
        goto fail;
    }
    /* The OBJ first: a report (valid: yes) only once the file is in place. */
    if (to_stdout ? mesh_obj_write_stream(&m, stdout, "<stdout>", &err)
                  : mesh_obj_write(&m, ca.out, &err))
        goto fail;
    cut_report_shapes(rep, docs, ca.npats);
    cut_report(rep, &m, &res);
    fprintf(rep, "valid: yes\n");
    code = CLI_OK;
    goto out;
fail:
    cli_print_error(&err);
out:
    if (docs)
        for (size_t k = 0; k < ca.npats; k++)
            svg_doc_free(&docs[k]);
    kiri_free(docs);
    kiri_free(ca.pats);
    map_result_free(&res);
    mesh_free(&m);
    return code;
}
