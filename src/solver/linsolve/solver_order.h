/* solver_order.h - the solver's own fill-reducing ordering: nested dissection
 * of the constraint graph by coordinate bisection of the points' positions. */
#ifndef KIRI_SOLVER_ORDER_H
#define KIRI_SOLVER_ORDER_H

#include "base/error.h"

/* A symmetric pattern's graph: each point's neighbours, both triangles,
 * without the diagonal (CSR: p has n + 1 entries). The ordering and the
 * symbolic analysis both read the pattern this way; it is built once. */
typedef struct pd_graph {
    int n;
    int *p, *i;
} pd_graph;

/* The graph of the pattern whose upper triangle is the compressed columns
 * Ap (n + 1), Ai (rows; the diagonal may be present). Returns KIRI_OK, or
 * KIRI_ERR_NOMEM with g empty. */
int pd_graph_build(int n, const int *Ap, const int *Ai, pd_graph *g, kiri_error *err);
void pd_graph_free(pd_graph *g);

/* Fills perm[0..n) with an elimination order for the graph g, the points
 * at x (3n). perm[k] is the k-th point eliminated; a permutation for any
 * input, good when x embeds the graph (a sheet's rest positions). Large
 * halves are ordered on up to `threads` threads; the result does not
 * depend on how many. Returns KIRI_OK or KIRI_ERR_NOMEM. */
int pd_order_geometric(const pd_graph *g, const double *x, int threads, int *perm, kiri_error *err);

#endif
