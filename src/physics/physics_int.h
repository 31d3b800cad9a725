/* physics_int.h - physics's own: the checks and set adders that physics_build
 * (physics.c) and the public set functions (physics_sets.c) share. */
#ifndef KIRI_PHYSICS_INT_H
#define KIRI_PHYSICS_INT_H

#include "physics/physics_sets.h"

/* Faces of more corners than this are left out of the face terms (their
 * fan would not fit the corner buffer): counted, never an error. */
#define PHYSICS_MAX_CORNERS 64

/* m is what the solver's points can be: compact, 1 to INT32_MAX vertices.
 * KIRI_ERR_INVALID otherwise (the messages physics_build always gave). */
int physics_check_mesh(const mesh *m, kiri_error *err);

/* physics_set_add for any type but fixed and handle, where allow_empty
 * says whether a selection giving no element is fine (a material's set on
 * a mesh without quads or interior edges: physics_build) or an error
 * (physics_set_add). For a plane, allow_empty with fewer than 3 vertices
 * builds nothing. */
int physics_set_add_terms(pd_solver *pd, const mesh *m, const physics_measures *rm,
                          const physics_set *s, const physics_selection *sel, int allow_empty,
                          physics_set_built *out, kiri_error *err);

/* A fixed or handle set over the n vertices verts (distinct, < m->nv), the
 * terms added in that order (physics_build keeps the scene's order; the
 * area sum runs in it too). n may be 0 (nothing built). */
int physics_set_add_list(pd_solver *pd, const mesh *m, const physics_measures *rm,
                         const double *x, const physics_set *s, const uint32_t *verts, size_t n,
                         physics_set_built *out, kiri_error *err);

#endif
