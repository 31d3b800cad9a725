/* mesh_layout.h - the flat cut layout as SVG for a laser cutter or plotter: the
 * sheet's outline, its cuts and its fold creases in the rest plane, one path each. */
#ifndef KIRI_MESH_LAYOUT_H
#define KIRI_MESH_LAYOUT_H

#include "base/error.h"
#include "mesh/mesh.h"

#include <stdio.h>

/* The kinds of line, in the order the file draws them. */
typedef enum mesh_layout_kind {
    MESH_LAYOUT_FOLD = 0, /* edges flagged MESH_EF_CREASE (not boundary) */
    MESH_LAYOUT_CUT,      /* boundary edges lying on another boundary edge */
    MESH_LAYOUT_OUTLINE,  /* boundary edges lying on no other */
    MESH_LAYOUT_KINDS
} mesh_layout_kind;

/* How the rest plane lands in the file.
 *
 * transform (has_transform 1) maps a rest point (u, v) to the file's user
 * units, SVG matrix order a b c d e f: x = a u + c v + e, y = b u + d v + f.
 * The pipeline passes the inverse of the pattern's fit (map_fit), so the
 * layout overlays the designer's drawing in its own units. Without one:
 * {1, 0, 0, -1, 0, 0}, rest units with y flipped (the rest plane's y is up,
 * SVG's down). It must be finite and invertible.
 *
 * viewbox (has_viewbox 1: x y w h, w and h > 0) is the root's viewBox,
 * e.g. the pattern's own; otherwise the bounding box of the live vertices'
 * mapped points grown by margin on every side (a side of length 0 becomes 1
 * long, so the box is never empty). width and height are the viewBox's w
 * and h followed by unit, so one user unit is one unit: NULL or "" (plain
 * numbers, CSS px), or one of "mm", "cm", "in", "pt", "pc", "px".
 *
 * stroke_width is in user units; 0 picks 1/1000 of the viewBox's larger
 * side (a hairline: laser software reads the geometry, the width is only
 * for looking at the file). */
typedef struct mesh_layout_options {
    int has_transform;
    double transform[6];
    int has_viewbox;
    double viewbox[4];
    const char *unit;
    double margin;
    double stroke_width;
} mesh_layout_options;

/* No transform (rest units, y flipped), automatic viewBox, margin 0, no
 * unit, automatic stroke width. */
mesh_layout_options mesh_layout_options_default(void);

/* What a write drew, per kind (index by mesh_layout_kind). */
typedef struct mesh_layout_stats {
    size_t paths[MESH_LAYOUT_KINDS];    /* <path> elements */
    size_t closed[MESH_LAYOUT_KINDS];   /* ... of them closed (ending in Z) */
    size_t segments[MESH_LAYOUT_KINDS]; /* straight pieces (one per mesh edge, a cut's
                                           two lips counted once) */
    double length[MESH_LAYOUT_KINDS];   /* total length in user units */
    double rest_length[MESH_LAYOUT_KINDS]; /* ... and in the rest plane */
    size_t open_outlines; /* outline chains that do not close, written as cuts
                             (counted there): only on a degenerate mesh */
} mesh_layout_stats;

/* Write the layout of m's live elements (m need not be compact).
 *
 * What is drawn: every live edge that is boundary (one of its halfedges
 * has no face) and every live MESH_EF_CREASE edge that is not, as the
 * straight segment between its ends' rest points; an edge whose two rest
 * points are equal is left out. Boundary edges with the same two rest
 * points (exactly: the two lips of a cut, which mesh_cut_along gives
 * copies of the same points) make one CUT segment; a boundary edge on its
 * own is OUTLINE. So a hinged sheet (mesh_gen_hinged_quad / _hex, every
 * edge boundary, squares touching at their corners) draws its border as
 * the outline and every edge between two squares once as a cut: its hole
 * loops are zero-width cuts, and the hinges are the points where cuts meet
 * (a laser following it would cut the squares apart; the file shows where
 * the material must bridge).
 *
 * Segments of one kind are chained into maximal polylines through the
 * points they share: where exactly two meet they join; where more meet,
 * the pair that runs straightest joins first, then the straightest of the
 * rest, so that crossing cuts stay two straight paths and a T leaves the
 * bar whole (past 64 at one point they join in order round it). A chain
 * that comes back to its start is a closed path (Z). So an open slit is
 * one path, a closed cut loop one closed path, and each outline loop one
 * closed path (a hinge on the border, where the outline touches itself,
 * joins its two loops straight across into one).
 *
 * The file (UTF-8, no timestamp: the same mesh and options give the same
 * bytes): an XML declaration, then
 *   <svg xmlns=... width="Wunit" height="Hunit" viewBox="x y w h">
 *   <g id="folds">  <path data-kiri="fold" stroke="#0000ff" stroke-dasharray=.. .../> ... </g>
 *   <g id="cuts">   <path data-kiri="cut" stroke="#000000" .../> ... </g>
 *   <g id="outline"><path data-kiri="outline" stroke="#ff0000" .../> ... </g>
 * every path with fill="none" and the stroke width, d = "M x y L x y ...
 * [Z]". Folds come first (scored before anything moves), the outline last
 * (cut after the inner cuts, as laser practice wants). Paths of one kind
 * come in order of their first edge; a path starts at its first edge (an
 * open one at a free end). Numbers are printed with 12 significant digits
 * (a value under 1e-12 of the viewBox's size as 0). kiri's SVG reader
 * (svg_parse_file) reads every path back with its kind's mode (fold, cut,
 * outline) and the same points.
 *
 * opt NULL means mesh_layout_options_default(); st (may be NULL) is filled
 * on success. mesh_layout_write replaces path atomically (kiri_write_atomic:
 * on any error an existing file stays byte for byte). Errors:
 * KIRI_ERR_INVALID for a mesh with no live face, a singular transform or
 * an empty viewbox; KIRI_ERR_RANGE for a non-finite option, a negative
 * margin or stroke width, or a unit not listed; KIRI_ERR_NOMEM; KIRI_ERR_IO
 * with the path and the system's reason. */
int mesh_layout_write(const mesh *m, const char *path, const mesh_layout_options *opt,
                      mesh_layout_stats *st, kiri_error *err);
/* The same text to an open stream (stdout, a pipe); name is for errors. */
int mesh_layout_write_stream(const mesh *m, FILE *f, const char *name,
                             const mesh_layout_options *opt, mesh_layout_stats *st,
                             kiri_error *err);

#endif
