/* mesh_obj.h - Wavefront OBJ in and out: positions, rest coordinates as vt, polygons.
 * Writes are atomic (temporary file + rename); reads never trust their input. */
#ifndef KIRI_MESH_OBJ_H
#define KIRI_MESH_OBJ_H

#include "base/error.h"
#include "mesh/mesh.h"

#include <stdio.h>

/* Write the live elements of m (it need not be compact): one `v x y z` per
 * live vertex, one `vt u v` with its rest coordinates in the same order,
 * then the faces grouped by connected component, each group opened by an
 * `o component_K` line (K = 0, 1, ... in order of the components' first
 * faces), each face as `f a/a b/b c/c` (1-based, vertex and vt alike).
 * Numbers are printed so that they read back to the same double.
 *
 * What a pattern marked on the sheet follows the faces as a `# kiri:` block
 * (comments to every other OBJ reader), written only when there is any:
 *
 *     # kiri: fixed 1 2 3 ...      vertices flagged MESH_VF_FIXED
 *     # kiri: handle 40 41 ...     vertices flagged MESH_VF_HANDLE
 *     # kiri: crease 7 8 8 9 ...   edges flagged MESH_EF_CREASE, as pairs of
 *                                  the vertices they join
 *
 * Numbers are the file's 1-based vertex numbers, ascending (creases in edge
 * order), at most 16 to a line; a keyword may repeat and its lines add up.
 * The reader below takes the block wherever it stands in the file.
 *
 * mesh_obj_write goes through "<path>.tmpXXXXXX" in the same directory,
 * flushed and fsync'ed, then renamed over path: a reader sees the old file
 * or the new one, never half of one, and on any error the old file is
 * left untouched and the temporary removed. A new file gets mode
 * 0666 & ~umask, a replaced one keeps its mode. Errors: KIRI_ERR_IO (with
 * the path and the system's reason), KIRI_ERR_NOMEM. */
int mesh_obj_write(const mesh *m, const char *path, kiri_error *err);
/* The same text to an open stream (stdout, a pipe); name is for errors. */
int mesh_obj_write_stream(const mesh *m, FILE *f, const char *name, kiri_error *err);

/* What a read found besides the mesh. */
typedef struct mesh_obj_stats {
    size_t lines;         /* lines in the input */
    size_t vt;            /* vt lines */
    int rest_from_vt;     /* 1: rest coordinates came from vt, 0: from (x, y) */
    size_t vt_seams;      /* vertices used with texture points that differ (first one wins) */
    size_t ignored_lines; /* lines with keywords kiri does not use (vn, o, g, s, usemtl, ...) */
    size_t fixed;         /* vertices the `# kiri:` block flagged fixed, */
    size_t handles;       /* ... handle, */
    size_t creases;       /* ... and edges it flagged creases */
} mesh_obj_stats;

/* Read an OBJ into the empty mesh out (which stays empty on error).
 * Understood: `v x y z [w ...]`, `vt u [v [w]]`, `f` with corners `v`,
 * `v/vt`, `v//vn`, `v/vt/vn`, negative (relative) indices, polygons of any
 * degree, `#` comments, blank lines, CRLF. vn, o, g, s, usemtl, mtllib, l,
 * p and any other keyword are ignored (vn indices are checked for syntax
 * only). Positive indices may point at vertices defined later in the file.
 * A `# kiri:` block (see mesh_obj_write) sets the vertex and edge flags it
 * names; every other comment is skipped. A UTF-8 byte order mark at the
 * start is skipped.
 *
 * Rest coordinates come from vt when every face corner names one; a vertex
 * used with different texture points (a texture seam) keeps the first one,
 * counted in stats->vt_seams; a vertex in no face, or every vertex when a
 * corner has no vt, gets rest = (x, y).
 *
 * Bad input gives an error with file (name) and line set and no mesh:
 * KIRI_ERR_PARSE "not an OBJ file: ..." for a line whose keyword holds a
 * control or non-ASCII byte (a PNG, a zip), or a file with no v, vt or f
 * line but some line whose keyword OBJ does not know (the first is named);
 * KIRI_ERR_PARSE for a `# kiri:` line with an unknown keyword, no numbers,
 * a number that is not a vertex of the file, an odd crease count or a
 * crease pair that is no edge of the mesh;
 * KIRI_ERR_PARSE for a malformed number or corner, a vertex with fewer than
 * 3 coordinates, a face with fewer than 3 corners, an index that is 0 or
 * out of range; KIRI_ERR_NUMERIC for a coordinate that is NaN or infinite;
 * KIRI_ERR_TOPOLOGY for a face using a vertex twice, an edge in three or
 * more faces (non-manifold) or an edge used twice in the same direction
 * (inconsistent orientation). Vertex numbers in messages are the file's
 * (1-based). Also KIRI_ERR_IO, KIRI_ERR_NOMEM. */
int mesh_obj_read(const char *path, mesh *out, kiri_error *err);
/* As mesh_obj_read from an open stream, read to its end; name is for errors. */
int mesh_obj_read_stream(FILE *f, const char *name, mesh *out, mesh_obj_stats *stats,
                         kiri_error *err);
/* As mesh_obj_read from len bytes at buf (not NUL-terminated; any bytes). */
int mesh_obj_read_memory(const char *buf, size_t len, const char *name, mesh *out,
                         kiri_error *err);
/* The same with stats (may be NULL) filled on success. */
int mesh_obj_read_memory_stats(const char *buf, size_t len, const char *name, mesh *out,
                               mesh_obj_stats *stats, kiri_error *err);

#endif
