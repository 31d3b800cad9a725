/* cli_gen.c - `kiri gen KIND PARAMS... -o OUT.obj`: run a generator, write OBJ.
 * The generator list and parameter names come from the mesh_gen table. */
#include "cli/cli.h"
#include "mesh/mesh.h"
#include "mesh/mesh_gen.h"
#include "mesh/mesh_obj.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GEN_MAX_ARGS 8

static void gen_usage_line(FILE *f)
{
    fprintf(f, "usage: kiri gen KIND PARAMS... [--size SX SY] -o OUT.obj [-v]   (kiri gen --help lists KINDs)\n");
}

static void gen_help(FILE *f)
{
    size_t n;
    const mesh_gen_info *t = mesh_gen_table(&n);
    fprintf(f, "usage: kiri gen KIND PARAMS... [--size SX SY] -o OUT.obj [-v]\n\n"
               "Generate a sheet with its rest (pattern-plane) coordinates and write it as\n"
               "OBJ: v lines (3D), vt lines (rest plane), f v/vt lines, an o line per\n"
               "connected component. Lengths are in edge units unless --size gives the\n"
               "sheet's physical size; flat sheets lie in z = 0.\n\n"
               "kinds:\n");
    for (size_t i = 0; i < n; i++) {
        char head[40];
        snprintf(head, sizeof head, "%s %s", t[i].name, t[i].params);
        fprintf(f, "  %-16s %s\n", head, t[i].summary);
    }
    fprintf(f, "\n"
               "  trisquare: the diagonal of cell (i,j) runs from (i,j) to (i+1,j+1) when\n"
               "    i+j is even, else from (i+1,j) to (i,j+1): symmetric about both\n"
               "    diagonals, and about both axes when N is even.\n"
               "  trirect: rows of triangles of base 1 and height 1, alternate rows shifted\n"
               "    by 1/2, a right half-triangle at each row end; exactly [0,W] x [0,H].\n"
               "  tube: radius 1/(2 sin(pi/N)) so each triangle is congruent to its rest\n"
               "    triangle; the rest plane is the unrolled strip [0,N] x [0,M], so the\n"
               "    tube is slit along its seam: (N+1)(M+1) vertices, columns 0 and N\n"
               "    coincide in 3D but are not joined (a disk, one boundary loop).\n"
               "  hinged-*: neighbouring faces share exactly one corner (rotating squares\n"
               "    or triangles); every edge is a boundary edge; one component.\n"
               "  At most %ld faces.\n\n"
               "options:\n"
               "  --size SX SY        the sheet's size, independent of its resolution: the\n"
               "                      rest plane's bounding box spans SX x SY (quad 100 100\n"
               "                      --size 40 40 is [0,40] x [0,40] in cells of 0.4);\n"
               "                      default: the kind's own size in edge units, above\n"
               "  -o, --output FILE   where to write; required; - for standard output.\n"
               "                      A file is replaced atomically (temporary + rename).\n"
               "  -v, --verbose       print vertices/edges/faces/... as key: value lines\n"
               "                      (on stdout, or stderr when the OBJ goes to stdout)\n"
               "  -h, --help          this text\n\n"
               "example: kiri gen quad 10 10 -o grid.obj\n"
               "         kiri gen quad 100 100 --size 40 40 -o fine.obj\n\n"
               "exit codes: 0 written; 1 a parameter out of range or the file could not be\n"
               "written (the old file is left intact); 2 usage error.\n",
            (long)MESH_GEN_MAX_FACES);
}

static int gen_usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "kiri gen: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n");
    gen_usage_line(stderr);
    return CLI_USAGE;
}

/* A whole argument as a decimal integer; out-of-range values saturate so
 * the generator reports them as too large or too small. */
static int gen_parse_long(const char *s, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end)
        return -1;
    *out = v;
    return 0;
}

static const struct option gen_options[] = {
    {"help", no_argument, NULL, 'h'},
    {"verbose", no_argument, NULL, 'v'},
    {"output", required_argument, NULL, 'o'},
    {"size", required_argument, NULL, 'S'},
    {NULL, 0, NULL, 0},
};

/* kiri gen, step by step: read the options (--size takes two values) and
 * the operands (KIND and its parameters); look the kind up, then check its parameters against it, so
 * that a message can name them; generate; write; with -v, report. The report
 * follows the write so that it describes a file that exists: a failed write
 * prints only the error and leaves an old file intact (the write is
 * atomic). */
int cli_gen(int argc, char **argv)
{
    const char *pos[GEN_MAX_ARGS + 1], *outpath = NULL;
    size_t npos = 0;
    int verbose = 0, c;
    double size[2] = {0, 0};
    cli_args a;

    /* Negative numbers are parameters (kiri gen quad -1 1 is a range error,
     * not an unknown option); after "--" everything is. */
    cli_args_begin(&a, argc, argv, "hvo:", gen_options,
                   CLI_ARGS_LONG_EQUALS | CLI_ARGS_NUMBERS | CLI_ARGS_DASHDASH);
    while ((c = cli_args_next(&a)) != CLI_ARG_END) {
        switch (c) {
        case 'h':
            gen_help(stdout);
            return CLI_OK;
        case 'v':
            verbose = 1;
            break;
        case 'o':
            if (!a.value)
                return gen_usage_error("%s needs a file name", a.typed);
            outpath = a.value;
            break;
        case 'S': {
            const char *sy = cli_args_extra(&a, 0);
            if (!a.value || !sy || cli_parse_double(a.value, &size[0]) ||
                cli_parse_double(sy, &size[1]) || !(size[0] > 0) || !(size[1] > 0))
                return gen_usage_error("%s needs two sizes > 0 (SX SY)", a.typed);
            cli_args_skip(&a, 1);
            break;
        }
        case CLI_ARG_UNKNOWN:
            return gen_usage_error("unknown option '%s'", a.typed);
        default: /* CLI_ARG_OPERAND */
            if (npos > GEN_MAX_ARGS)
                return gen_usage_error("too many arguments (at '%s')", a.value);
            pos[npos++] = a.value;
        }
    }
    if (npos == 0)
        return gen_usage_error("%s", "which kind of mesh? (kiri gen --help lists them)");
    const mesh_gen_info *g = mesh_gen_find(pos[0]);
    if (!g)
        return gen_usage_error("unknown kind '%s' (kiri gen --help lists them)", pos[0]);
    if (npos - 1 != g->nparams) {
        fprintf(stderr, "kiri gen: %s takes %zu parameter%s (%s), got %zu\n", g->name, g->nparams,
                g->nparams == 1 ? "" : "s", g->params, npos - 1);
        fprintf(stderr, "usage: kiri gen %s %s -o OUT.obj\n", g->name, g->params);
        return CLI_USAGE;
    }
    long params[GEN_MAX_ARGS];
    for (size_t i = 1; i < npos; i++)
        if (gen_parse_long(pos[i], &params[i - 1])) {
            fprintf(stderr, "kiri gen: %s: parameter %zu (%s) must be an integer, got '%s'\n",
                    g->name, i, g->params, pos[i]);
            fprintf(stderr, "usage: kiri gen %s %s -o OUT.obj\n", g->name, g->params);
            return CLI_USAGE;
        }
    /* Generators check their own ranges (exit 1, not 2): "quad 0 3" is a
     * well-formed request for an impossible sheet. */
    if (!outpath || !outpath[0])
        return gen_usage_error("%s", "-o OUT.obj is required (-o - writes to standard output)");

    int code = CLI_OK;
    mesh m;
    kiri_error err;
    mesh_init(&m);
    kiri_error_clear(&err);
    if (mesh_gen_sized(g->name, params, g->nparams, size[0], size[1], &m, &err)) {
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }
    int to_stdout = !strcmp(outpath, "-");
    int rc = to_stdout ? mesh_obj_write_stream(&m, stdout, "<stdout>", &err)
                       : mesh_obj_write(&m, outpath, &err);
    if (rc) {
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }
    if (verbose) { /* on stderr when the OBJ took stdout */
        FILE *f = to_stdout ? stderr : stdout;
        fprintf(f, "kind: %s\n", g->name);
        fprintf(f, "vertices: %zu\nedges: %zu\nfaces: %zu\n", mesh_n_vertices(&m),
                mesh_n_edges(&m), mesh_n_faces(&m));
        fprintf(f, "boundary_loops: %zu\ncomponents: %zu\neuler: %ld\n",
                mesh_count_boundary_loops(&m), mesh_count_components(&m), mesh_euler(&m));
        fprintf(f, "output: %s\n", to_stdout ? "-" : outpath);
    }
out:
    mesh_free(&m);
    return code;
}
