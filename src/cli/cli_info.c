/* cli_info.c - `kiri info FILE.obj`: counts, bounding boxes, areas and validity
 * of a mesh as key: value lines that scripts can read. */
#include "base/alloc.h"
#include "cli/cli.h"
#include "mesh/mesh.h"
#include "mesh/mesh_obj.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void info_usage_line(FILE *f) { fprintf(f, "usage: kiri info FILE.obj   (- reads standard input)\n"); }

static void info_help(FILE *f)
{
    info_usage_line(f);
    fprintf(f, "\nRead an OBJ and print one key: value line each:\n"
               "  vertices, edges, faces, boundary_loops, components (through shared\n"
               "  vertices, so a hinged sheet is one), euler (V - E + F),\n"
               "  bbox: xmin ymin zmin xmax ymax zmax,\n"
               "  valid: yes, or no followed by the first broken invariant,\n"
               "  rest_bbox: umin vmin umax vmax, total_area, rest_area,\n"
               "  boundary_edges, hinge_vertices (where two or more fans of faces meet),\n"
               "  isolated_vertices, face_degrees (degree:count ...), mean_edge_length,\n"
               "  rest_from (vt or xy), vt_seams,\n"
               "  fixed, handles, creases (what the file's `# kiri:` lines mark: the\n"
               "  selections and folds kiri cut wrote, which kiri solve takes up).\n\n"
               "exit codes: 0 printed (also when valid: no); 1 the file could not be\n"
               "read or is not a mesh kiri accepts (kiri: file:line: message on\n"
               "stderr); 2 usage error.\n");
}

static int info_deg_cmp(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return x < y ? -1 : x > y;
}

/* "3:54 4:2": face degrees and how many faces have each. */
static void info_face_degrees(const mesh *m, FILE *out)
{
    size_t n = 0, *deg = kiri_malloc((m->nf ? m->nf : 1) * sizeof *deg);
    fprintf(out, "face_degrees:");
    if (!deg) {
        fprintf(out, " (out of memory)\n");
        return;
    }
    for (uint32_t f = 0; f < m->nf; f++)
        if (!mesh_face_deleted(m, f))
            deg[n++] = mesh_face_degree(m, f);
    qsort(deg, n, sizeof *deg, info_deg_cmp);
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j < n && deg[j] == deg[i])
            j++;
        fprintf(out, " %zu:%zu", deg[i], j - i);
        i = j;
    }
    fprintf(out, "\n");
    kiri_free(deg);
}

static const struct option info_options[] = {
    {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0},
};

static int info_usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "kiri info: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n");
    info_usage_line(stderr);
    return CLI_USAGE;
}

/* The one FILE.obj of the command line in *path. Returns -1 to go on, or
 * the exit code (0 after --help, CLI_USAGE after a usage error). */
static int info_parse(int argc, char **argv, const char **path)
{
    cli_args a;
    int c;
    *path = NULL;
    cli_args_begin(&a, argc, argv, "h", info_options, 0);
    while ((c = cli_args_next(&a)) != CLI_ARG_END) {
        if (c == 'h') {
            info_help(stdout);
            return CLI_OK;
        }
        if (c == CLI_ARG_UNKNOWN)
            return info_usage_error("unknown option '%s'", a.typed);
        if (*path)
            return info_usage_error("%s", "one file at a time");
        *path = a.value;
    }
    if (!*path)
        return info_usage_error("%s", "which file?");
    return -1;
}

/* kiri info, step by step: parse; read the OBJ (a file, or stdin for -);
 * measure; validate; print. A mesh that reads but breaks an invariant is
 * still reported, with "valid: no" and exit 0: info is how one looks at a
 * broken mesh. Only a file that cannot be read as a mesh exits 1. */
int cli_info(int argc, char **argv)
{
    const char *path;
    int prc = info_parse(argc, argv, &path);
    if (prc >= 0)
        return prc;

    int code = CLI_OK;
    mesh m;
    kiri_error err;
    mesh_obj_stats st;
    mesh_init(&m);
    kiri_error_clear(&err);
    memset(&st, 0, sizeof st);
    int from_stdin = !strcmp(path, "-");
    const char *name = from_stdin ? "<stdin>" : path;
    FILE *f = from_stdin ? stdin : fopen(path, "rb");
    if (!f) {
        kiri_error_set(&err, KIRI_ERR_IO, path, 0, 0, "cannot open: %s", strerror(errno));
        cli_print_error(&err);
        return CLI_BAD_INPUT;
    }
    int rc = mesh_obj_read_stream(f, name, &m, &st, &err);
    if (!from_stdin)
        fclose(f);
    if (rc) {
        cli_print_error(&err);
        code = CLI_BAD_INPUT;
        goto out;
    }

    /* Hinges are vertices where two or more fans of faces meet at a single
     * point (hinged tessellations); isolated ones belong to no face. */
    double lo[3], hi[3], rlo[2], rhi[2];
    mesh_bbox(&m, lo, hi);
    mesh_rest_bbox(&m, rlo, rhi);
    size_t hinges = 0, isolated = 0, bedges = 0;
    double len = 0;
    for (uint32_t v = 0; v < m.nv; v++) {
        if (mesh_vertex_deleted(&m, v))
            continue;
        if (m.vhe[v] == MESH_NONE)
            isolated++;
        else if (mesh_vertex_fans(&m, v) >= 2)
            hinges++;
    }
    for (uint32_t e = 0; e < mesh_edge_slots(&m); e++) {
        if (mesh_edge_deleted(&m, e))
            continue;
        bedges += (size_t)mesh_edge_is_boundary(&m, e);
        len += mesh_edge_length(&m, e);
    }
    kiri_error verr;
    kiri_error_clear(&verr);
    int valid = mesh_validate(&m, &verr) == KIRI_OK;

    /* One line per key, in help's order: scripts read them by key. */
    printf("file: %s\n", name);
    printf("vertices: %zu\n", mesh_n_vertices(&m));
    printf("edges: %zu\n", mesh_n_edges(&m));
    printf("faces: %zu\n", mesh_n_faces(&m));
    printf("boundary_loops: %zu\n", mesh_count_boundary_loops(&m));
    printf("components: %zu\n", mesh_count_components(&m));
    printf("euler: %ld\n", mesh_euler(&m));
    printf("bbox: %.12g %.12g %.12g %.12g %.12g %.12g\n", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    if (valid)
        printf("valid: yes\n");
    else
        printf("valid: no %s\n", verr.message);
    printf("rest_bbox: %.12g %.12g %.12g %.12g\n", rlo[0], rlo[1], rhi[0], rhi[1]);
    printf("total_area: %.12g\n", mesh_total_area(&m));
    printf("rest_area: %.12g\n", mesh_total_rest_area(&m));
    printf("boundary_edges: %zu\n", bedges);
    printf("hinge_vertices: %zu\n", hinges);
    printf("isolated_vertices: %zu\n", isolated);
    info_face_degrees(&m, stdout);
    printf("mean_edge_length: %.12g\n", mesh_n_edges(&m) ? len / (double)mesh_n_edges(&m) : 0.0);
    printf("rest_from: %s\n", st.rest_from_vt ? "vt" : "xy");
    printf("vt_seams: %zu\n", st.vt_seams);
    printf("fixed: %zu\nhandles: %zu\ncreases: %zu\n", st.fixed, st.handles, st.creases);
out:
    mesh_free(&m);
    return code;
}
