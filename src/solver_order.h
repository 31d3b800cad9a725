/* solver_order.h - the solver's own fill-reducing ordering: nested dissection
 * of the constraint graph by coordinate bisection of the points' positions. */
#ifndef KIRI_SOLVER_ORDER_H
#define KIRI_SOLVER_ORDER_H

#include "error.h"

/* Fills perm[0..n) with an elimination order for the symmetric pattern whose
 * upper triangle is the compressed columns Ap (n + 1), Ai (rows, the diagonal
 * may be present), the points at x (3n). perm[k] is the k-th point
 * eliminated; a permutation for any input, good when x embeds the graph
 * (a sheet's rest positions). Large halves are ordered on up to `threads`
 * threads; the result does not depend on how many. Returns KIRI_OK or
 * KIRI_ERR_NOMEM. */
int pd_order_geometric(int n, const int *Ap, const int *Ai, const double *x, int threads, int *perm,
                       kiri_error *err);

#endif
