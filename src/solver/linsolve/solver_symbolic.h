/* solver_symbolic.h - kiri's symbolic analysis of the global matrix for a
 * given ordering, into CHOLMOD's supernodal symbolic factor (the solver's
 * files only: it speaks CHOLMOD's types). */
#ifndef KIRI_SOLVER_SYMBOLIC_H
#define KIRI_SOLVER_SYMBOLIC_H

#include "base/error.h"
#include "solver/linsolve/solver_order.h"

#include <cholmod.h>

/* The supernodal symbolic factor of P A P^T, A a symmetric matrix given by
 * its graph g (solver_order.h), perm the elimination order (perm[k] =
 * k-th eliminated). The factor's own order (L->Perm) is perm postordered;
 * supernodes are relaxed with CHOLMOD's default rule. Allocated through c:
 * free with cholmod_free_factor. NULL with err set on failure. */
cholmod_factor *pd_symbolic(const pd_graph *g, const int *perm, cholmod_common *c, kiri_error *err);

#endif
