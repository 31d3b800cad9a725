/* solver_symbolic.c - kiri's symbolic analysis for a given ordering: the
 * elimination tree, its postorder, the column counts, supernodes (relaxed as
 * CHOLMOD relaxes them) and their row structure, built straight into a
 * CHOLMOD supernodal symbolic factor.
 *
 * cholmod_analyze_p does the same from a given permutation, much more
 * slowly on large sheets; each step here is linear or nearly so in the entries of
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
 * ordering reads), relabelled as it is read, rather than a permuted lower
 * triangle and its transpose built for each. */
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

/* The analysis's int workspace: one array of n + 1 each, some reused by
 * later steps under other names (said where). */
typedef struct sym_ws {
    int n;
    const int *adjp, *adj; /* the graph */
    int *iperm, *parent, *head, *next, *cc, *first, *maxfirst, *prevleaf, *anc, *col_super, *perm;
} sym_ws;

/* The per-supernode data: first column, rows, parent, entries. */
typedef struct sym_super {
    int *sfirst, *snrow, *sparent;
    double *snz;
} sym_super;

/* 1. The elimination tree in the given order (Liu): for each column k,
 * every neighbour i < k climbs the tree built so far to its root and hangs
 * it below k. */
static void sym_etree(sym_ws *w, const int *perm_in)
{
    int n = w->n, *iperm = w->iperm, *parent = w->parent, *anc = w->anc;
    for (int k = 0; k < n; k++)
        iperm[perm_in[k]] = k;
    for (int k = 0; k < n; k++)
        parent[k] = -1, anc[k] = -1, w->head[k] = -1;
    for (int k = 0; k < n; k++) {
        int v = perm_in[k];
        for (int q = w->adjp[v]; q < w->adjp[v + 1]; q++) {
            int i = iperm[w->adj[q]];
            while (i != -1 && i < k) {
                int up = anc[i];
                anc[i] = k;
                if (up == -1)
                    parent[i] = k;
                i = up;
            }
        }
    }
}

/* 2. Postorder the tree (children in ascending order) and relabel it: perm
 * becomes perm_in postordered, parent the postordered tree. */
static void sym_postorder(sym_ws *w, const int *perm_in)
{
    int n = w->n, *parent = w->parent, *head = w->head, *next = w->next;
    for (int j = n - 1; j >= 0; j--)
        if (parent[j] >= 0) {
            next[j] = head[parent[j]];
            head[parent[j]] = j;
        }
    int *stack = w->cc, *post = w->first, k = 0; /* both free until step 3 */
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
        w->anc[post[k2]] = k2;
    for (int k2 = 0; k2 < n; k2++) {
        int p = parent[post[k2]];
        head[k2] = p < 0 ? -1 : w->anc[p]; /* head: the new parent array */
        w->perm[k2] = perm_in[post[k2]];
    }
    memcpy(parent, head, (size_t)n * sizeof *parent);
    for (int k2 = 0; k2 < n; k2++)
        w->iperm[w->perm[k2]] = k2;
}

/* 3. Column counts into cc (the tree is postordered: post = identity). */
static void sym_counts(sym_ws *w)
{
    int n = w->n, *parent = w->parent, *cc = w->cc, *first = w->first;
    for (int k = 0; k < n; k++)
        first[k] = -1, w->maxfirst[k] = -1, w->prevleaf[k] = -1, w->anc[k] = k;
    for (int k = 0; k < n; k++) {
        cc[k] = first[k] == -1; /* a leaf */
        for (int j = k; j != -1 && first[j] == -1; j = parent[j])
            first[j] = k;
    }
    for (int j = 0; j < n; j++) {
        if (parent[j] != -1)
            cc[parent[j]]--;
        int v = w->perm[j]; /* the rows below j of column j: its later neighbours */
        for (int q = w->adjp[v]; q < w->adjp[v + 1]; q++) {
            int kind, m = row_leaf(w->iperm[w->adj[q]], j, first, w->maxfirst, w->prevleaf, w->anc, &kind);
            if (kind >= 1)
                cc[j]++;
            if (kind == 2)
                cc[m]--;
        }
        if (parent[j] != -1)
            w->anc[j] = parent[j];
    }
    for (int j = 0; j < n; j++)
        if (parent[j] != -1)
            cc[parent[j]] += cc[j];
}

/* 4. Fundamental supernodes: j + 1 continues j's when it is j's parent, its
 * only child, and one row shorter. Returns their count. */
static int sym_fundamental(sym_ws *w, sym_super *sp)
{
    int n = w->n, *parent = w->parent, *head = w->head, *cc = w->cc, *col_super = w->col_super;
    for (int j = 0; j < n; j++)
        head[j] = 0; /* children counts */
    for (int j = 0; j < n; j++)
        if (parent[j] != -1)
            head[parent[j]]++;
    int nf = 0;
    for (int j = 0; j < n; j++) {
        if (j > 0 && parent[j - 1] == j && head[j] == 1 && cc[j - 1] == cc[j] + 1) {
            col_super[j] = nf - 1;
            continue;
        }
        col_super[j] = nf;
        sp->sfirst[nf] = j;
        sp->snrow[nf] = cc[j];
        nf++;
    }
    sp->sfirst[nf] = n;
    for (int s = 0; s < nf; s++) {
        int last = sp->sfirst[s + 1] - 1;
        sp->sparent[s] = parent[last] == -1 ? -1 : col_super[parent[last]];
        double ncol = sp->sfirst[s + 1] - sp->sfirst[s];
        sp->snz[s] = ncol * sp->snrow[s] - ncol * (ncol - 1) / 2; /* exact: no zeros yet */
    }
    return nf;
}

/* 5. Relaxed amalgamation: a child whose columns end where its parent's
 * begin is merged into it, from the top of the tree down. grp (in next)
 * holds each fundamental supernode's representative, gfirst (in prevleaf)
 * a representative's first fundamental. Returns the supernodes left. */
static int sym_amalgamate(sym_ws *w, int nf, sym_super *sp)
{
    int *grp = w->next, *gfirst = w->prevleaf;
    const int *sfirst = sp->sfirst;
    for (int s = 0; s < nf; s++)
        grp[s] = s, gfirst[s] = s;
    for (int s = nf - 2; s >= 0; s--) {
        /* only into the next one (s + 1, whose group starts there), as
         * CHOLMOD does: a child further down the parent's group would also
         * be contiguous, but measured a larger factor */
        if (sp->sparent[s] != s + 1)
            continue;
        int p = s + 1;
        while (grp[p] != p)
            p = grp[p];
        double c1 = sfirst[s + 1] - sfirst[s], c2 = sfirst[p + 1] - sfirst[gfirst[p]];
        double cols = c1 + c2, rows = c1 + sp->snrow[p];
        double size = cols * rows - cols * (cols - 1) / 2;
        double z = (size - sp->snz[s] - sp->snz[p]) / size;
        int merge = cols <= 4 || (cols <= 16 && z < 0.8) || (cols <= 48 && z < 0.1) || z < 0.05;
        if (!merge)
            continue;
        grp[s] = p;
        gfirst[p] = gfirst[s];
        sp->snrow[p] = (int)rows;
        sp->snz[p] += sp->snz[s];
    }
    int ns = 0;
    for (int s = 0; s < nf; s++)
        ns += grp[s] == s;
    return ns;
}

/* The factor's supernodes (the representatives, in column order) and its
 * sizes; L->s allocated, not filled. Returns KIRI_OK or a failure. */
static int sym_layout(const sym_ws *w, int nf, int ns, const sym_super *sp, cholmod_factor *L, cholmod_common *c,
                      kiri_error *err)
{
    const int *grp = w->next, *gfirst = w->prevleaf;
    L->nsuper = (size_t)ns; /* before the arrays: cholmod_free_factor frees by these sizes */
    L->super = cholmod_malloc((size_t)ns + 1, sizeof(int), c);
    L->pi = cholmod_malloc((size_t)ns + 1, sizeof(int), c);
    L->px = cholmod_malloc((size_t)ns + 1, sizeof(int), c);
    if (!L->super || !L->pi || !L->px)
        return pd_cm_status(c, 0, "symbolic factor", err);
    L->is_super = 1;
    L->is_ll = 1;
    int *super = L->super, *pi = L->pi, *px = L->px;
    size_t ssize = 0, xsize = 0, maxcsize = 1, maxesize = 1;
    int q = 0;
    for (int s = 0; s < nf; s++) {
        if (grp[s] != s)
            continue;
        super[q] = sp->sfirst[gfirst[s]];
        int nc = sp->sfirst[s + 1] - super[q], nr = sp->snrow[s];
        pi[q] = (int)ssize;
        px[q] = (int)xsize;
        ssize += (size_t)nr;
        xsize += (size_t)nr * (size_t)nc;
        if (ssize > (size_t)2147483647 || xsize > (size_t)2147483647)
            return kiri_fail(err, KIRI_ERR_RANGE, "factor too large for 32-bit indices");
        size_t m = (size_t)(nr - nc);
        maxesize = m > maxesize ? m : maxesize;
        maxcsize = m * m > maxcsize ? m * m : maxcsize;
        q++;
    }
    super[ns] = w->n;
    pi[ns] = (int)ssize;
    px[ns] = (int)xsize;
    L->ssize = ssize ? ssize : 1;
    L->xsize = xsize;
    L->maxcsize = maxcsize;
    L->maxesize = maxesize;
    L->s = cholmod_malloc(L->ssize, sizeof(int), c);
    return L->s ? KIRI_OK : pd_cm_status(c, 0, "symbolic factor", err);
}

/* 6. The rows of each supernode: its own columns, then every row i whose
 * row subtree passes through it, appended in increasing i. mark is ns + 1
 * ints of scratch. */
static int sym_rows(sym_ws *w, cholmod_factor *L, int *mark, kiri_error *err)
{
    int n = w->n, ns = (int)L->nsuper;
    const int *super = L->super, *pi = L->pi, *parent = w->parent;
    int *Ls = L->s, *fill = w->first, *sup_of = w->col_super, *sp = w->next;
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
        int si = sup_of[i], v = w->perm[i];
        for (int t = w->adjp[v]; t < w->adjp[v + 1]; t++) {
            int k = w->iperm[w->adj[t]];
            if (k >= i)
                continue;
            for (int s = sup_of[k]; s != -1 && s != si && mark[s] != i; s = sp[s]) {
                mark[s] = i;
                Ls[fill[s]++] = i;
            }
        }
    }
    for (int s = 0; s < ns; s++)
        if (fill[s] != pi[s + 1])
            return kiri_fail(err, KIRI_ERR_NUMERIC, "symbolic analysis: supernode %d has %d rows, %d expected", s,
                             fill[s] - pi[s], pi[s + 1] - pi[s]);
    return KIRI_OK;
}

cholmod_factor *pd_symbolic(const pd_graph *g, const int *perm_in, cholmod_common *c, kiri_error *err)
{
    int n = g->n;
    cholmod_factor *L = NULL;
    size_t nn = (size_t)n + 1;
    int *wb = kiri_malloc(11 * nn * sizeof *wb), *mark = NULL;
    sym_super sp = {kiri_malloc(nn * sizeof(int)), kiri_malloc(nn * sizeof(int)), kiri_malloc(nn * sizeof(int)),
                    kiri_malloc(nn * sizeof(double))};
    if (!wb || !sp.sfirst || !sp.snrow || !sp.sparent || !sp.snz)
        goto nomem;
    sym_ws w = {n, g->p, g->i, wb, wb + nn, wb + 2 * nn, wb + 3 * nn, wb + 4 * nn, wb + 5 * nn, wb + 6 * nn,
                wb + 7 * nn, wb + 8 * nn, wb + 9 * nn, wb + 10 * nn};
    sym_etree(&w, perm_in);
    sym_postorder(&w, perm_in);
    sym_counts(&w);
    int nf = sym_fundamental(&w, &sp);
    int ns = sym_amalgamate(&w, nf, &sp);
    L = cholmod_allocate_factor((size_t)n, c);
    if (!L) {
        pd_cm_status(c, 0, "symbolic factor", err);
        goto out;
    }
    if (sym_layout(&w, nf, ns, &sp, L, c, err))
        goto fail;
    if (!(mark = kiri_malloc(((size_t)ns + 1) * sizeof *mark)))
        goto nomem;
    if (sym_rows(&w, L, mark, err))
        goto fail;
    /* the permutation and the column counts in CHOLMOD's terms */
    int *Perm = L->Perm, *ColCount = L->ColCount;
    const int *super = L->super, *pi = L->pi;
    for (int k = 0; k < n; k++)
        Perm[k] = w.perm[k];
    for (int s = 0; s < ns; s++)
        for (int j = super[s]; j < super[s + 1]; j++)
            ColCount[j] = (pi[s + 1] - pi[s]) - (j - super[s]);
    L->ordering = CHOLMOD_GIVEN;
    L->is_monotonic = 1;
    L->minor = (size_t)n;
    goto out;
nomem:
    kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (symbolic analysis)");
fail:
    cholmod_free_factor(&L, c);
out:
    kiri_free(wb);
    kiri_free(sp.sfirst);
    kiri_free(sp.snrow);
    kiri_free(sp.sparent);
    kiri_free(sp.snz);
    kiri_free(mark);
    return L;
}
