/* solver_split.c - the split of a postordered elimination tree into
 * subtrees for the threads (solver_split.h): greedy splitting of the
 * heaviest subtree, its children placed by longest-processing-time first. */
#include "solver/linsolve/solver_split.h"

#include "base/alloc.h"
#include "base/threads.h"

#include <stdlib.h>
#include <string.h>

typedef struct cand {
    int s;
    double w;
} cand;

static int cand_cmp(const void *a, const void *b)
{
    double x = ((const cand *)a)->w, y = ((const cand *)b)->w;
    return x < y ? 1 : x > y ? -1 : 0;
}

/* Each node's subtree weight in sub, and its children as lists (head,
 * next); returns the whole tree's weight. */
static double tree_weights(int ns, const int *sparent, const double *w, double *sub, int *head, int *next)
{
    double total = 0;
    for (int s = 0; s < ns; s++)
        head[s] = -1, sub[s] = w[s], total += w[s];
    for (int s = 0; s < ns; s++) {
        int p = sparent[s];
        if (p >= 0) {
            sub[p] += sub[s];
            next[s] = head[p];
            head[p] = s;
        }
    }
    return total;
}

/* The most loaded of T threads when the nf subtrees fr (heaviest first) are
 * placed longest-processing-time first; with thread set, where each went. */
static double lpt_place(const cand *fr, int nf, int T, int *thread)
{
    double bins[KIRI_MAX_THREADS] = {0}, mx = 0;
    for (int q = 0; q < nf; q++) {
        int b = 0;
        for (int t = 1; t < T; t++)
            if (bins[t] < bins[b])
                b = t;
        bins[b] += fr[q].w;
        if (thread)
            thread[q] = b;
    }
    for (int t = 0; t < T; t++)
        if (bins[t] > mx)
            mx = bins[t];
    return mx;
}

/* Replace the heaviest subtree fr[0] (of *nf, heaviest first) by its
 * children, each inserted at its place. */
static void split_heaviest(cand *fr, int *nf, const double *sub, const int *head, const int *next)
{
    int s = fr[0].s;
    memmove(fr, fr + 1, (size_t)(--*nf) * sizeof *fr);
    for (int c = head[s]; c >= 0; c = next[c]) {
        int at = (*nf)++;
        while (at > 0 && fr[at - 1].w < sub[c]) {
            fr[at] = fr[at - 1];
            at--;
        }
        fr[at] = (cand){c, sub[c]};
    }
}

/* Choose subtrees for T threads: split the heaviest subtree at its root
 * until the estimated time (serial top part + the most loaded thread) stops
 * improving; keep the best split seen. The tree must be postordered. */
int pd_tree_split(int ns, const int *sparent, const double *w, int T, pd_split *out, kiri_error *err)
{
    memset(out, 0, sizeof *out);
    if (T <= 1 || ns < 2)
        return KIRI_OK;
    double *sub = kiri_malloc((size_t)ns * sizeof(double));
    int *head = kiri_malloc((size_t)ns * sizeof(int)), *next = kiri_malloc((size_t)ns * sizeof(int));
    cand *fr = kiri_malloc((size_t)ns * sizeof(cand));
    cand *best_fr = kiri_malloc((size_t)ns * sizeof(cand));
    int *split = kiri_malloc(256 * sizeof(int)); /* the nodes split, in turn */
    out->istop = kiri_calloc((size_t)ns, 1);
    int rc = KIRI_OK;
    if (!sub || !head || !next || !fr || !best_fr || !split || !out->istop) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (tree partition)");
        goto done;
    }
    double total = tree_weights(ns, sparent, w, sub, head, next);
    int nf = 0;
    for (int s = 0; s < ns; s++)
        if (sparent[s] < 0)
            fr[nf++] = (cand){s, sub[s]};
    double topw = 0, best = total;
    int best_nf = 0, best_split = 0;
    qsort(fr, (size_t)nf, sizeof *fr, cand_cmp);
    for (int it = 0; it < 256 && nf > 0; it++) {
        /* no split from here on can do better: the cost is at least the
         * top's weight plus the rest shared evenly, and the top only grows */
        if (topw + (total - topw) / T >= best * 0.999)
            break;
        /* nor this one, with its heaviest subtree on one thread */
        int hopeless = topw + fr[0].w >= best * 0.999;
        double cost = hopeless ? 0 : topw + lpt_place(fr, nf, T, NULL);
        if (!hopeless && cost < best * 0.999) {
            best = cost;
            best_nf = nf;
            best_split = it; /* the first it splits are above */
            memcpy(best_fr, fr, (size_t)nf * sizeof *fr);
        }
        if (head[fr[0].s] < 0)
            break;
        split[it] = fr[0].s;
        topw += w[fr[0].s];
        split_heaviest(fr, &nf, sub, head, next);
    }
    if (best_nf == 0)
        goto done; /* serial is best */
    for (int q = 0; q < best_split; q++)
        out->istop[split[q]] = 1;
    out->root = kiri_malloc((size_t)best_nf * sizeof(int));
    out->thread = kiri_malloc((size_t)best_nf * sizeof(int));
    if (!out->root || !out->thread) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (tree partition)");
        goto done;
    }
    /* assign (LPT again, the placement the cost above was for) */
    lpt_place(best_fr, best_nf, T, out->thread);
    double par = 0;
    for (int q = 0; q < best_nf; q++) {
        par += best_fr[q].w;
        out->root[q] = best_fr[q].s;
    }
    out->n = best_nf;
    out->share = total > 0 ? par / total : 0;
done:
    kiri_free(sub);
    kiri_free(head);
    kiri_free(next);
    kiri_free(fr);
    kiri_free(best_fr);
    kiri_free(split);
    if (rc || out->n == 0)
        pd_split_free(out);
    return rc;
}

void pd_split_free(pd_split *sp)
{
    kiri_free(sp->istop);
    kiri_free(sp->root);
    kiri_free(sp->thread);
    memset(sp, 0, sizeof *sp);
}
