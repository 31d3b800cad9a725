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
               "                [--clamp-weight W] [--tolerance F]\n");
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
            "green fix, magenta handle):\n"
            "  cut     walk the curve: insert a vertex at each edge crossing, split faces\n"
            "  clamp   follow the existing edges closest to the curve (no new vertices)\n"
            "  fold    insert the curve's edges and mark them as creases, no cut\n"
            "  fix, handle   closed shapes selecting the vertices inside them\n"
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
            "                      (default 0.05)\n\n"
            "prints key: value lines: crossings (vertices inserted), snapped, face_splits,\n"
            "edges_cut, cut_length (rest-plane length of the edges cut), creases, fixed,\n"
            "handles, missed (shapes that touched nothing), gaps, vertices, edges, faces,\n"
            "boundary_loops, components, valid (yes, or no and why).\n\n"
            "exit codes: 0 cut and written; 1 bad input (kiri: file:line: message on\n"
            "stderr, nothing written); 2 usage error.\n");
}

static int cut_usage_error(const char *msg, const char *arg)
{
    return cli_usage_error("cut", cut_usage_line, msg, arg);
}


/* "--name VALUE" or "--name=VALUE": 1 matched (value in *val, *i advanced),
 * 0 not this option, -1 value missing. */
static int opt_value(int argc, char **argv, int *i, const char *name, const char **val)
{
    size_t n = strlen(name);
    const char *a = argv[*i];
    if (!strncmp(a, name, n) && a[n] == '=') {
        *val = a + n + 1;
        return 1;
    }
    if (strcmp(a, name))
        return 0;
    if (*i + 1 >= argc)
        return -1;
    *val = argv[++*i];
    return 1;
}

int cli_cut(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    const char **pats = NULL;
    size_t npats = 0;
    map_options o = map_options_default();
    int code = CLI_OK;
    mesh m;
    svg_doc **docs = NULL;
    map_result res;
    kiri_error err;
    mesh_init(&m);
    map_result_init(&res);
    kiri_error_clear(&err);

    pats = kiri_calloc((size_t)(argc > 0 ? argc : 1), sizeof *pats);
    if (!pats) {
        fprintf(stderr, "kiri cut: out of memory\n");
        return CLI_BAD_INPUT;
    }
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i], *val = NULL;
        int r;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            cut_help(stdout);
            goto out;
        }
        if ((r = opt_value(argc, argv, &i, "-o", &val)) ||
            (r = opt_value(argc, argv, &i, "--output", &val))) {
            if (r < 0) {
                code = cut_usage_error("missing file after", a);
                goto out;
            }
            out = val;
            continue;
        }
        double *target = NULL;
        const char *name = NULL;
        static const char *const names[] = {"--snap", "--clamp-weight", "--tolerance"};
        double *targets[] = {&o.snap, &o.clamp_weight, &o.tolerance};
        for (size_t k = 0; k < 3 && !target; k++) {
            r = opt_value(argc, argv, &i, names[k], &val);
            if (r < 0) {
                code = cut_usage_error("missing number after", a);
                goto out;
            }
            if (r) {
                target = targets[k];
                name = names[k];
            }
        }
        if (target) {
            if (cli_parse_double(val, target) || *target < 0 ||
                (target == &o.tolerance && !(*target > 0))) {
                fprintf(stderr, "kiri cut: %s wants a number %s, not '%s'\n", name,
                        target == &o.tolerance ? "> 0" : ">= 0", val);
                cut_usage_line(stderr);
                code = CLI_USAGE;
                goto out;
            }
            continue;
        }
        if (a[0] == '-' && a[1]) {
            code = cut_usage_error("unknown option", a);
            goto out;
        }
        if (!in)
            in = a;
        else
            pats[npats++] = a;
    }
    if (!in) {
        code = cut_usage_error("which mesh? (IN.obj)", NULL);
        goto out;
    }
    if (!npats) {
        code = cut_usage_error("which patterns? (one or more PATTERN.svg)", NULL);
        goto out;
    }
    if (!out) {
        code = cut_usage_error("-o OUT.obj is required (-o - writes to standard output)", NULL);
        goto out;
    }

    if (mesh_obj_read(in, &m, &err)) {
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }
    docs = kiri_calloc(npats, sizeof *docs);
    if (!docs) {
        kiri_fail(&err, KIRI_ERR_NOMEM, "out of memory");
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }
    for (size_t k = 0; k < npats; k++)
        if (map_read_svg(&m, pats[k], NULL, &o, &docs[k], &err)) {
            cli_print_error(&err);
            code = CLI_BAD_INPUT;
            goto out;
        }
    if (map_apply(&m, (const svg_doc *const *)docs, pats, npats, &o, &res, &err)) {
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }
    kiri_error verr;
    kiri_error_clear(&verr);
    int valid = mesh_validate(&m, &verr) == KIRI_OK;

    FILE *rep = strcmp(out, "-") ? stdout : stderr;
    fprintf(rep, "crossings: %zu\n", res.crossings);
    fprintf(rep, "snapped: %zu\n", res.snapped);
    fprintf(rep, "face_splits: %zu\n", res.face_splits);
    fprintf(rep, "edges_cut: %zu\n", res.edges_cut);
    fprintf(rep, "cut_length: %.12g\n", res.cut_length);
    fprintf(rep, "creases: %zu\n", res.creases);
    fprintf(rep, "fixed: %zu\n", res.n_fixed);
    fprintf(rep, "handles: %zu\n", res.n_handles);
    fprintf(rep, "missed: %zu\n", res.missed);
    fprintf(rep, "gaps: %zu\n", res.gaps);
    fprintf(rep, "vertices: %zu\n", mesh_n_vertices(&m));
    fprintf(rep, "edges: %zu\n", mesh_n_edges(&m));
    fprintf(rep, "faces: %zu\n", mesh_n_faces(&m));
    fprintf(rep, "boundary_loops: %zu\n", mesh_count_boundary_loops(&m));
    fprintf(rep, "components: %zu\n", res.components);
    if (valid) {
        fprintf(rep, "valid: yes\n");
    } else {
        /* a bug, not bad input: say so and write nothing */
        fprintf(rep, "valid: no %s\n", verr.message);
        kiri_fail(&err, KIRI_ERR_TOPOLOGY, "the cut mesh is not valid (%s); nothing written", verr.message);
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }
    fflush(rep);
    int wrc = strcmp(out, "-") ? mesh_obj_write(&m, out, &err)
                               : mesh_obj_write_stream(&m, stdout, "<stdout>", &err);
    if (wrc) {
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }
out:
    if (docs)
        for (size_t k = 0; k < npats; k++)
            svg_doc_free(&docs[k]);
    kiri_free(docs);
    kiri_free(pats);
    map_result_free(&res);
    mesh_free(&m);
    return code;
}
