/* solver_split.h - subtrees of a postordered elimination tree for parallel
 * work: the split that kiri's factorization and its triangular solves share
 * (each weighs the nodes its own way). */
#ifndef KIRI_SOLVER_SPLIT_H
#define KIRI_SOLVER_SPLIT_H

#include "base/error.h"

/* Subtrees of a postordered tree chosen for parallel work (pd_tree_split). */
typedef struct pd_split {
    int n;          /* subtrees; 0: serial is best */
    int *root;      /* n: their roots */
    int *thread;    /* n: the thread each goes to */
    char *istop;    /* per node: above the subtrees, done after them */
    double share;   /* of the weight in the subtrees */
} pd_split;

/* Split a postordered tree (ns nodes, parents sparent, node weights w) for T
 * threads (at most KIRI_MAX_THREADS); out is empty (n = 0) when serial is
 * best. Returns KIRI_OK or KIRI_ERR_NOMEM (out empty). */
int pd_tree_split(int ns, const int *sparent, const double *w, int T, pd_split *out, kiri_error *err);
void pd_split_free(pd_split *sp);

#endif
