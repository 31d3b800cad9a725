/* solver_symbolic.c - kiri's symbolic analysis for a given ordering: the
 * elimination tree, its postorder, the column counts, supernodes (relaxed as
 * CHOLMOD relaxes them) and their row structure, built straight into a
 * CHOLMOD supernodal symbolic factor.
 *
 * cholmod_analyze_p does the same from a given permutation in 45-50 ms on
 * the N=316 sheet, a third of the time ShapeOp takes for its whole
 * initialisation; each step here is linear or nearly so in the entries of
 * K and of the supernodal structure:
 * - the elimination tree by Liu's algorithm with path compression (Liu 1986,
 *   "A compact row storage scheme for Cholesky factors");
 * - column counts by Gilbert, Ng and Peyton's skeleton-and-least-common-
 *   ancestor method (1994, "An efficient algorithm to compute row and column
 *   counts for sparse Cholesky factorization"; as presented in Davis 2006,
 *   "Direct Methods for Sparse Linear Systems", ch. 4);
 * - fundamental supernodes, then relaxed amalgamation with CHOLMOD's default
 *   rule (merge a child into the supernode right after it, its parent, while
 *   the result is small or nearly dense: at most 4 columns always, 16 with
 *   under 80 % zeros, 48 with under 10 %, any with under 5 %);
 * - each supernode's rows by walking, for every row in turn, its subtree in
 *   the supernodal tree, so the lists come out sorted without a sort.
 * The three passes over the matrix read it through its graph (the one the
 * ordering reads), relabelled as it is read (before, a permuted lower
 * triangle and its transpose were built for each: N=100 symbolic analysis
 * 1.65 -> 0.93 ms, repeated prepare, min of 200). */
#include "solver/linsolve/solver_symbolic.h"

#include "base/alloc.h"
#include "solver/linsolve/linsolve_int.h"

#include <string.h>

/* Least common ancestor bookkeeping for the column counts (Gilbert, Ng,
 * Peyton): is j a leaf of row i's subtree, and if a later one, where does
 * it meet the previous leaf. Returns the meeting node, or -1. */
static int row_leaf(int i, int j, const int *first, int *maxfirst, int *prevleaf, int *anc, int *kind)
{
    *kind = 0;
    if (i <= j || first[j] <= maxfirst[i])
        return -1;
    maxfirst[i] = first[j];
    int jprev = prevleaf[i];
    prevleaf[i] = j;
    if (jprev == -1) {
        *kind = 1;
        return i;
    }
    *kind = 2;
    int q = jprev;
    while (q != anc[q])
        q = anc[q];
    for (int s = jprev; s != q;) {
        int up = anc[s];
        anc[s] = q;
        s = up;
    }
    return q;
}

cholmod_factor *pd_symbolic(const pd_graph *g, const int *perm_in, cholmod_common *c, kiri_error *err)
{
    int n = g->n;
    const int *adjp = g->p, *adj = g->i;
    cholmod_factor *L = NULL;
    size_t nn = (size_t)n + 1;
    /* int workspace: iperm, parent, post/head, next, colcount, first,
     * maxfirst, prevleaf, anc, supernode of each column, perm; per
     * supernode data below */
    int *w = kiri_malloc(11 * nn * sizeof *w);
    int *sfirst = NULL, *snrow = NULL, *sparent = NULL, *mark = NULL;
    double *snz = NULL;
    if (!w)
        goto nomem;
    int *iperm = w, *parent = w + nn, *head = w + 2 * nn, *next = w + 3 * nn;
    int *cc = w + 4 * nn, *first = w + 5 * nn, *maxfirst = w + 6 * nn, *prevleaf = w + 7 * nn;
    int *anc = w + 8 * nn, *col_super = w + 9 * nn, *perm = w + 10 * nn;

    /* 1. the elimination tree in the given order (Liu): for each column k,
     * every neighbour i < k climbs the tree built so far to its root and
     * hangs it below k */
    for (int k = 0; k < n; k++)
        iperm[perm_in[k]] = k;
    for (int k = 0; k < n; k++)
        parent[k] = -1, anc[k] = -1, head[k] = -1;
    for (int k = 0; k < n; k++) {
        int v = perm_in[k];
        for (int q = adjp[v]; q < adjp[v + 1]; q++) {
            int i = iperm[adj[q]];
            while (i != -1 && i < k) {
                int up = anc[i];
                anc[i] = k;
                if (up == -1)
                    parent[i] = k;
                i = up;
            }
        }
    }

    /* 2. postorder it (children in ascending order), and relabel */
    for (int j = n - 1; j >= 0; j--)
        if (parent[j] >= 0) {
            next[j] = head[parent[j]];
            head[parent[j]] = j;
        }
    {
        int *stack = cc, *post = first, k = 0; /* both free until step 3 */
        for (int r = 0; r < n; r++) {
            if (parent[r] != -1)
                continue;
            int top = 0;
            stack[top++] = r;
            while (top) {
                int p = stack[top - 1], ch = head[p];
                if (ch == -1) {
                    top--;
                    post[k++] = p;
                } else {
                    head[p] = next[ch];
                    stack[top++] = ch;
                }
            }
        }
        /* new label of old node post[k] is k */
        for (int k2 = 0; k2 < n; k2++)
            anc[post[k2]] = k2;
        for (int k2 = 0; k2 < n; k2++) {
            int p = parent[post[k2]];
            head[k2] = p < 0 ? -1 : anc[p]; /* head: the new parent array */
            perm[k2] = perm_in[post[k2]];
        }
        memcpy(parent, head, (size_t)n * sizeof *parent);
    }
    for (int k = 0; k < n; k++)
        iperm[perm[k]] = k;

    /* 3. column counts (the tree is now postordered: post = identity) */
    for (int k = 0; k < n; k++)
        first[k] = -1, maxfirst[k] = -1, prevleaf[k] = -1, anc[k] = k;
    for (int k = 0; k < n; k++) {
        cc[k] = first[k] == -1; /* a leaf */
        for (int j = k; j != -1 && first[j] == -1; j = parent[j])
            first[j] = k;
    }
    for (int j = 0; j < n; j++) {
        if (parent[j] != -1)
            cc[parent[j]]--;
        int v = perm[j]; /* the rows below j of column j: its later neighbours */
        for (int q = adjp[v]; q < adjp[v + 1]; q++) {
            int kind, m = row_leaf(iperm[adj[q]], j, first, maxfirst, prevleaf, anc, &kind);
            if (kind >= 1)
                cc[j]++;
            if (kind == 2)
                cc[m]--;
        }
        if (parent[j] != -1)
            anc[j] = parent[j];
    }
    for (int j = 0; j < n; j++)
        if (parent[j] != -1)
            cc[parent[j]] += cc[j];

    /* 4. fundamental supernodes: j + 1 continues j's when it is j's parent,
     * its only child, and one row shorter */
    for (int j = 0; j < n; j++)
        head[j] = 0; /* children counts */
    for (int j = 0; j < n; j++)
        if (parent[j] != -1)
            head[parent[j]]++;
    int nf = 0;
    sfirst = kiri_malloc(nn * sizeof *sfirst);
    snrow = kiri_malloc(nn * sizeof *snrow);
    sparent = kiri_malloc(nn * sizeof *sparent);
    snz = kiri_malloc(nn * sizeof *snz);
    if (!sfirst || !snrow || !sparent || !snz)
        goto nomem;
    for (int j = 0; j < n; j++) {
        if (j > 0 && parent[j - 1] == j && head[j] == 1 && cc[j - 1] == cc[j] + 1) {
            col_super[j] = nf - 1;
            continue;
        }
        col_super[j] = nf;
        sfirst[nf] = j;
        snrow[nf] = cc[j];
        nf++;
    }
    sfirst[nf] = n;
    for (int s = 0; s < nf; s++) {
        int last = sfirst[s + 1] - 1;
        sparent[s] = parent[last] == -1 ? -1 : col_super[parent[last]];
        double ncol = sfirst[s + 1] - sfirst[s];
        snz[s] = ncol * snrow[s] - ncol * (ncol - 1) / 2; /* exact: no zeros yet */
    }

    /* 5. relaxed amalgamation: a child whose columns end where its parent's
     * begin is merged into it, from the top of the tree down */
    int *grp = next, *gfirst = prevleaf; /* merged representative; its first fundamental */
    for (int s = 0; s < nf; s++)
        grp[s] = s, gfirst[s] = s;
    for (int s = nf - 2; s >= 0; s--) {
        /* only into the next one (s + 1, whose group starts there), as
         * CHOLMOD does: a child further down the parent's group would also
         * be contiguous, but measured a larger factor */
        if (sparent[s] != s + 1)
            continue;
        int p = s + 1;
        while (grp[p] != p)
            p = grp[p];
        double c1 = sfirst[s + 1] - sfirst[s], c2 = sfirst[p + 1] - sfirst[gfirst[p]];
        double cols = c1 + c2, rows = c1 + snrow[p];
        double size = cols * rows - cols * (cols - 1) / 2;
        double z = (size - snz[s] - snz[p]) / size;
        int merge = cols <= 4 || (cols <= 16 && z < 0.8) || (cols <= 48 && z < 0.1) || z < 0.05;
        if (!merge)
            continue;
        grp[s] = p;
        gfirst[p] = gfirst[s];
        snrow[p] = (int)rows;
        snz[p] += snz[s];
    }
    /* the final supernodes: the representatives, in column order */
    int ns = 0;
    for (int s = 0; s < nf; s++)
        if (grp[s] == s)
            ns++;
    L = cholmod_allocate_factor((size_t)n, c);
    if (!L)
        goto cholmod_fail;
    L->nsuper = (size_t)ns; /* before the arrays: cholmod_free_factor frees by these sizes */
    L->super = cholmod_malloc((size_t)ns + 1, sizeof(int), c);
    L->pi = cholmod_malloc((size_t)ns + 1, sizeof(int), c);
    L->px = cholmod_malloc((size_t)ns + 1, sizeof(int), c);
    if (!L->super || !L->pi || !L->px)
        goto cholmod_fail;
    L->is_super = 1;
    L->is_ll = 1;
    int *super = L->super, *pi = L->pi, *px = L->px;
    size_t ssize = 0, xsize = 0, maxcsize = 1, maxesize = 1;
    int q = 0;
    for (int s = 0; s < nf; s++) {
        if (grp[s] != s)
            continue;
        super[q] = sfirst[gfirst[s]];
        int nc = sfirst[s + 1] - super[q], nr = snrow[s];
        pi[q] = (int)ssize;
        px[q] = (int)xsize;
        ssize += (size_t)nr;
        xsize += (size_t)nr * (size_t)nc;
        if (ssize > (size_t)2147483647 || xsize > (size_t)2147483647) {
            kiri_fail(err, KIRI_ERR_RANGE, "factor too large for 32-bit indices");
            goto fail;
        }
        size_t m = (size_t)(nr - nc);
        if (m > maxesize)
            maxesize = m;
        if (m * m > maxcsize)
            maxcsize = m * m;
        q++;
    }
    super[ns] = n;
    pi[ns] = (int)ssize;
    px[ns] = (int)xsize;
    L->ssize = ssize ? ssize : 1;
    L->xsize = xsize;
    L->maxcsize = maxcsize;
    L->maxesize = maxesize;
    L->s = cholmod_malloc(L->ssize, sizeof(int), c);
    if (!L->s)
        goto cholmod_fail;

    /* 6. the rows of each supernode: its own columns, then every row i whose
     * row subtree passes through it, appended in increasing i */
    int *Ls = L->s, *fill = first, *sup_of = col_super, *sp = sparent;
    mark = kiri_malloc(((size_t)ns + 1) * sizeof *mark);
    if (!mark)
        goto nomem;
    for (int s = 0; s < ns; s++) {
        for (int j = super[s]; j < super[s + 1]; j++) {
            sup_of[j] = s;
            Ls[pi[s] + (j - super[s])] = j;
        }
        fill[s] = pi[s] + (super[s + 1] - super[s]);
        mark[s] = -1;
    }
    for (int s = 0; s < ns; s++) {
        int last = super[s + 1] - 1;
        sp[s] = parent[last] == -1 ? -1 : sup_of[parent[last]];
    }
    /* row i's entries k < i: its earlier neighbours */
    for (int i = 0; i < n; i++) {
        int si = sup_of[i], v = perm[i];
        for (int t = adjp[v]; t < adjp[v + 1]; t++) {
            int k = iperm[adj[t]];
            if (k >= i)
                continue;
            for (int s = sup_of[k]; s != -1 && s != si && mark[s] != i; s = sp[s]) {
                mark[s] = i;
                Ls[fill[s]++] = i;
            }
        }
    }
    for (int s = 0; s < ns; s++)
        if (fill[s] != pi[s + 1]) {
            kiri_fail(err, KIRI_ERR_NUMERIC, "symbolic analysis: supernode %d has %d rows, %d expected", s, fill[s] - pi[s],
                           pi[s + 1] - pi[s]);
            goto fail;
        }
    /* the permutation and the column counts in CHOLMOD's terms */
    int *Perm = L->Perm, *ColCount = L->ColCount;
    for (int k = 0; k < n; k++)
        Perm[k] = perm[k];
    for (int s = 0; s < ns; s++)
        for (int j = super[s]; j < super[s + 1]; j++)
            ColCount[j] = (pi[s + 1] - pi[s]) - (j - super[s]);
    L->ordering = CHOLMOD_GIVEN;
    L->is_monotonic = 1;
    L->minor = (size_t)n;
    goto out;

nomem:
    kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (symbolic analysis)");
    goto fail;
cholmod_fail:
    pd_cm_status(c, 0, "symbolic factor", err);
fail:
    cholmod_free_factor(&L, c);
out:
    kiri_free(w);
    kiri_free(sfirst);
    kiri_free(snrow);
    kiri_free(sparent);
    kiri_free(snz);
    kiri_free(mark);
    return L;
}
