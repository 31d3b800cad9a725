/* solver_internal.h - what the solver's files share: the solver record, the
 * constraint storage, the projections (exposed for their unit tests). */
#ifndef KIRI_SOLVER_INTERNAL_H
#define KIRI_SOLVER_INTERNAL_H

#include "base/simd.h"
#include "base/threads.h"
#include "solver/solver.h"
#include "solver/linsolve/linsolve.h"

#include <stddef.h>
#include <stdint.h>

/* Constraint types, stored in the top bits of a pd_id. */
enum {
    PD_T_CLOSE = 0,
    PD_T_EDGE = 1,
    PD_T_TRI = 2,
    PD_T_AREA = 3,
    PD_T_BEND = 4,
    PD_T_RECT = 5,
    PD_T_PARA = 6,
    PD_T_PLANE = 7,
    PD_T_COUNT = 8
};
#define PD_ID_SHIFT 28
#define PD_ID_MASK ((1 << PD_ID_SHIFT) - 1)
#define PD_ID(type, index) ((pd_id)(((type) << PD_ID_SHIFT) | (index)))

typedef struct pd_close {
    int32_t v;
    double sw;   /* sqrt(weight) */
    double t[3]; /* target */
} pd_close;

/* Edge strain, field by field: the local step reads each field as vectors,
 * faster than from records, and records read beside the points' order
 * (hidx) run out of registers. */
typedef struct pd_edges {
    int32_t *v;   /* 2 per edge; the start of the one block of all fields */
    double *sw;   /* sqrt(weight) */
    double *rest; /* rest length; 0 marks a degenerate (disabled) edge */
    double *min, *max;
} pd_edges;

/* Triangle strain and area: the 2D deformation gradient F = E R of the
 * triangle's edge vectors E = [x1 - x0, x2 - x0] in its rest plane. */
typedef struct pd_tri {
    int32_t v[3];
    double sw;   /* sqrt(weight) */
    double sa;   /* sqrt(rest area); 0 marks a degenerate triangle */
    double r[4]; /* R, the inverse of the rest edges in the rest frame, column-major */
    double min, max;
} pd_tri;

typedef struct pd_bend {
    int32_t v[4];
    double sw;    /* sqrt(weight) */
    double sc;    /* sqrt(3 / (A0 + A1)); 0 marks a degenerate hinge */
    double cw[4]; /* cotangent weights: H = sum cw[k] x_k */
    double h0;    /* |H| at rest */
    double min, max;
} pd_bend;

typedef struct pd_quad {
    int32_t v[4];
    double sw;
} pd_quad;

typedef struct pd_plane {
    int32_t first, count; /* into plane_v */
    double sw;
} pd_plane;

struct pd_solver {
    int n;
    double *x;       /* 3n current positions */
    double *rest;    /* 3n rest positions */
    double *v;       /* 3n velocities (dynamic) */
    double scale;    /* rest bounding-box diagonal (> 0) */
    double xmag;     /* the rest coordinates' largest magnitude (rounding scales with it) */

    pd_close *close;
    pd_edges edge;
    pd_tri *tri;  /* strain */
    pd_tri *area;
    pd_bend *bend;
    pd_quad *rect;
    pd_quad *para;
    pd_plane *plane;
    int32_t *plane_v;
    size_t cnt[PD_T_COUNT], cap[PD_T_COUNT];
    size_t plane_v_cnt, plane_v_cap;
    int degenerate;

    /* dynamics and forces */
    pd_mode mode;
    double h, damping;
    double *mass;    /* n, NULL: 1 each */
    double *force;   /* 3n, NULL: none */
    double gravity[3];
    int has_gravity;

    /* what a change invalidated */
    int structure_dirty; /* constraints added: new pattern, re-analyse */
    int values_dirty;    /* weights, masses or time step changed: refactor */

    /* the global step: K (solver_matrix.c) and its backend (solver_global.c) */
    pd_csc K;
    int *comp;   /* n: the component of the constraint graph, for the anchoring test */
    int ncomp;
    double *reg; /* n: regularisation added to the diagonal */
    double *kdiag;    /* n: K's diagonal from the constraints alone (no masses, no regularisation) */
    double kdiag_sum; /* its sum: the scale of the energy a move of the sheet costs */
    int reg_components, reg_vertices, reg_all;
    pd_ls *ls;
    pd_ordering ls_ordering;    /* what the analysis was made with */
    int ls_factored;
    pd_precision ls_precision;  /* of the factor held */
    int float_failed;           /* a float step raised the energy: double from now on */
    double t_analyse, t_factorize; /* of the last prepare */
    double t_pattern, t_ordering, t_symbolic, t_plan;

    /* The iteration's order of the points: the factor's, so that the solve
     * works in place on r with no permutation on the way in or out (two
     * passes over the points that cost a fair share of an iteration).
     * Position k holds point
     * sperm[k] (NULL: the points' own order). hidx holds every constraint's
     * points in that order, type by type from hoff[type], as the records'
     * v fields (the planes' as plane_v). Built by pd_hot_order for the
     * structure and the analysis it was current for. */
    int *sperm;
    int32_t *hidx;
    size_t hidx_n, hoff[PD_T_COUNT];
    long hot_analyse; /* n_analyse when built */
    int hot_valid;
    long hot_builds;  /* how many times built: what a split was made for */

    /* The constraints are stored in that order too, each type sorted by its
     * first point (pd_hot_order): cpos[type][i] is the position of the one
     * with id index i, cid[type][p] the id index at position p; indices from
     * cmap_n[type] on (added since) are their own positions. */
    int32_t *cpos[PD_T_COUNT], *cid[PD_T_COUNT];
    size_t cmap_n[PD_T_COUNT];

    /* The local step's split between lsplit_threads threads (0: an even
     * share of each type), the solve's: a thread takes the constraints whose
     * first point is in rows it solves, and sums those rows, so they stay in
     * its core's cache. Its runs of type ty are [lrun[2q], lrun[2q + 1]) for
     * q from lrun_off[t * PD_T_COUNT + ty] to the next offset; vrun holds
     * runs of points (from, to, thread). Made for lsplit_asked threads and
     * the hidx of build lsplit_hot. */
    int lsplit_threads, lsplit_asked;
    long lsplit_hot;
    size_t *lrun, *lrun_off, *vrun, vrun_n;

    /* iteration scratch (3n each, allocated on first solve) */
    double *r, *s, *xprev;
    double *xs;  /* the iterate in the iteration's order during a solve */
    int x_stale; /* x lags xs: pd_positions brings it up to date */
    double *tbuf; /* residual buffers of threads 1.., (threads - 1) * 3n, kept zero */
    int tbuf_threads;   /* how many of them */
    double *lscratch;   /* per-thread projection scratch, threads * 6 * kmax */
    size_t lscratch_n;  /* its size in doubles */
    int kmax;           /* largest centred constraint (4, or the largest plane) */
    /* Anderson history */
    float *aa_df, *aa_dg;       /* m * 3n each: the last m differences */
    double *aa_f[2], *aa_g[2];  /* 3n each: the previous and the new f and g */
    int aa_m;

    long n_analyse, n_factorize, n_iterations;
};

/* ---- projections (solver_proj.c), each the closest point of its feasible
 * set to the input; pure functions. ---- */

/* A vector d onto the lengths [lo, hi]. */
void pd_proj_length(const double d[3], double lo, double hi, double out[3]);
/* A 3x2 matrix (column-major) onto singular values in [lo, hi]. */
void pd_proj_strain(const double g[6], double lo, double hi, double out[6]);
/* A 3x2 matrix onto products of singular values (area ratios) in [lo, hi]. */
void pd_proj_area(const double g[6], double lo, double hi, double out[6]);
/* k centred points (3k, sum zero) onto a plane through the origin. */
void pd_proj_plane(const double *y, int k, double *out);
/* 4 centred points onto the nearest rectangle / parallelogram (same order). */
void pd_proj_rectangle(const double y[12], double out[12]);
void pd_proj_parallelogram(const double y[12], double out[12]);
/* Symmetric 3x3 eigen-decomposition (Jacobi): values ascending, vectors as columns. */
void pd_eig3(const double a[9], double val[3], double vec[9]);

/* ---- the local step (solver_proj.c) ---- */
typedef struct pd_local_out {
    double energy;        /* sum of squared distances to the projections */
    double max_violation;
    pd_id max_violation_id;
    double max_edge_error;
    double max_close_dist;
} pd_local_out;

/* Project every constraint at x; add sum A_i^T (P_i - A_i x) into r (3n,
 * which the caller zeroed). Both are in the iteration's order (hidx).
 * Threads share the work, each with its own residual buffer (tbuf). */
void pd_local_step(pd_solver *pd, const double *x, double *r, int threads, pd_local_out *out);
/* The threads pd_local_step uses when given T: T, or 1 for work too small
 * to share (a rule on the constraint counts, never on timings). */
int pd_local_threads(const pd_solver *pd, int T);

/* Make the local step's split for T threads (solver_proj.c), after
 * pd_hot_order, from own (n: the thread that solves each position of the
 * iteration's order; NULL: the solve is not split, so neither is the local
 * step); current says whether the split is made for T and today's hidx
 * (then own is not needed). And free it. */
int pd_local_split_current(const pd_solver *pd, int T);
int pd_local_split(pd_solver *pd, int T, const unsigned char *own, kiri_error *err);
void pd_local_split_free(pd_solver *pd);
/* Points per constraint of each type in hidx (planes: their plane_v). */
extern const int pd_hot_per[PD_T_COUNT];
/* Bring sperm and hidx up to date for the order perm (n, perm[k] = the
 * point at position k; NULL: the points' own), the constraints' storage
 * sorted to it (solver_constraint.c). */
int pd_hot_order(pd_solver *pd, const int *perm, kiri_error *err);
/* The id of the constraint stored at position id pos (type and position). */
pd_id pd_public_id(const pd_solver *pd, pd_id pos);
/* x (3n, the points' order) into the iteration's order, and back. */
void pd_to_order(const pd_solver *pd, const double *x, double *xo);
void pd_from_order(const pd_solver *pd, const double *xo, double *x);

/* ---- K (solver_matrix.c): its pattern (and the components of the
 * constraint graph), then its values with the masses and the
 * regularisation of weak components (every component with reg_all). ---- */
int pd_matrix_pattern(pd_solver *pd, kiri_error *err);
/* anchored (ncomp) = 1 for each component of the constraint graph that a
 * closeness constraint of positive weight holds, else 0 (after the pattern). */
void pd_matrix_anchored(const pd_solver *pd, int *anchored);
/* Static mode with gravity or forces: KIRI_ERR_RANGE naming the first
 * component (its index and smallest point) that carries a net load and that
 * nothing holds, since E then has no minimum; else KIRI_OK. */
int pd_matrix_unbounded(const pd_solver *pd, kiri_error *err);
int pd_matrix_values(pd_solver *pd, int reg_all, kiri_error *err);
void pd_matrix_free(pd_solver *pd);
/* Debug builds: assert K's invariants (sorted rows in range, each column's
 * diagonal last, finite values, a diagonal that is not negative). */
void pd_matrix_check(const pd_solver *pd);

/* ---- the global step (solver_global.c), through linsolve.h ---- */
int pd_global_prepare(pd_solver *pd, const pd_settings *s, pd_report *rep, kiri_error *err);
/* Solve K d = r in place (r is 3n interleaved, in the iteration's order);
 * *dmax = the largest |d_i| when non-NULL. */
int pd_global_solve(pd_solver *pd, double *r, int threads, double *dmax, kiri_error *err);
/* The plain step: x += K^-1 r, r = 0 (ready for the next residual), *dmax
 * as pd_global_solve's. */
int pd_global_step(pd_solver *pd, double *r, double *x, int threads, double *dmax, kiri_error *err);
/* The order the current factor solves in when its solve takes r in that
 * order, else NULL. */
const int *pd_global_perm(const pd_solver *pd);
/* own (n) = the thread that solves each position in the current factor's
 * solve for T threads; 0 (own untouched) when that solve is not split. */
int pd_global_owner(const pd_solver *pd, int T, unsigned char *own);
void pd_global_free(pd_solver *pd);
/* A float step raised the energy: use double from the next prepare on. */
void pd_global_float_failed(pd_solver *pd);
int pd_global_is_float(const pd_solver *pd);
void pd_global_fill_report(const pd_solver *pd, pd_report *rep);

#endif
