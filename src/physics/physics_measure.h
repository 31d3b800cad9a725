/* physics_measure.h - what a solved sheet really did, whatever its material:
 * every edge's strain, every face's area change, the handles' shortfall. */
#ifndef KIRI_PHYSICS_MEASURE_H
#define KIRI_PHYSICS_MEASURE_H

#include "base/error.h"
#include "mesh/mesh.h"

#include <stddef.h>
#include <stdint.h>

/* Measures of positions x against the mesh's rest plane. Elements whose rest
 * measure is (next to) zero have no meaningful ratio: they are counted and
 * left out of the maxima. */
typedef struct physics_measure {
    double max_edge_error;      /* largest |l/L - 1| over every live edge (l now, L at rest) */
    double max_strain;          /* that edge's l/L - 1, signed (< 0: shortened) */
    double max_area_error;      /* largest |A/A0 - 1| over every live face */
    double handle_distance;     /* largest distance of a handle from its target */
    double handle_distance_rel; /* handle_distance / pull_length (0 when pull_length is 0) */
    size_t degenerate_edges;    /* rest length <= 1e-12 times the mean rest edge length */
    size_t degenerate_faces;    /* rest area <= 1e-12 times that length squared */
} physics_measure;

/* Measure x (3 per vertex slot of m; NULL: m->x) against m's rest plane.
 * handles (n_handles vertex indices, may be NULL when 0) are compared with
 * targets (3 per handle, in the same order). pull_length is the length of
 * the pull that moved the targets (for handle_distance_rel). A polygon's
 * area is the length of its vector area (half the sum of corner cross
 * products), so a bent quad counts what it covers. *out is filled on
 * success; KIRI_ERR_INVALID for a handle index outside m. */
int physics_measure_shape(const mesh *m, const double *x, const uint32_t *handles,
                          size_t n_handles, const double *targets, double pull_length,
                          physics_measure *out, kiri_error *err);

#endif
