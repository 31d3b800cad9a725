/* solver.h - projective dynamics (ShapeOp's local-global scheme) on plain arrays:
 * constraint projections, a CHOLMOD-factored global step, Anderson acceleration.
 *
 * The solver knows nothing of meshes. It holds n points (double x[3n],
 * interleaved x0 y0 z0 x1 ...), their rest positions, and the constraints the
 * caller adds over vertex indices. Each constraint i has a weight w_i, a
 * linear map A_i of the points it touches and a projection P_i onto its
 * feasible set; a solve minimises
 *
 *     E(x) = sum_i |A_i x - P_i(A_i x)|^2
 *            [+ (x - s)^T M (x - s) / h^2   in dynamic mode]
 *            [- 2 f . x                      for external forces, static mode]
 *
 * alternating a local step (every projection, in parallel) and a global step
 * (one sparse SPD solve for x, y and z together).
 *
 * Row scaling. Rows are scaled as ShapeOp scales them, so energies compare
 * with it: an edge's row by sqrt(w / L) (energy w L (l/L - clamp)^2), a
 * triangle's strain and area rows by sqrt(w A) (w A |F - P(F)|^2), a hinge's
 * by sqrt(3 w / (A0 + A1)) (about w A kappa^2, the cotangent Laplacian being
 * A kappa), closeness and the quads' rows by sqrt(w) (w |x - t|^2). What a
 * row stands for beyond its own element is the caller's to put in w: for
 * the same shape at any resolution and in any unit, weight every term by
 * the rest measure it stands for in units of the sheet's size D, so that
 * each energy is k (A / D^2) r^2 with r dimensionless. physics does
 * (physics.h): edge w = k A_e / (D^2 L), triangle and area k / D^2,
 * bending k itself (its rows' 3 / (A0 + A1) already give k (A / D^2)
 * (kappa D)^2), closeness k (A_v / A_set) / D^2, masses A_v / D^4 with
 * gravity G D. Bending and closeness then scale alike: both as area, both
 * free of the unit. Degenerate rest elements (solver_constraint.c) are
 * judged relative to the rest bounding box too.
 *
 * Ownership: pd_new copies what it is given; pd_positions returns a pointer
 * into the solver, valid until the next call that changes it. Nothing here
 * prints or exits: errors fill a kiri_error and return a negative status. */
#ifndef KIRI_SOLVER_H
#define KIRI_SOLVER_H

#include "base/error.h"

#include <stdatomic.h>

typedef struct pd_solver pd_solver;

/* A constraint id: >= 0, returned by pd_add_*; the type is in the top bits. */
typedef int pd_id;

typedef enum pd_mode { PD_STATIC = 0, PD_DYNAMIC = 1 } pd_mode;

/* Why a solve stopped (pd_stop_name's word in quotes). */
typedef enum pd_stop {
    PD_STOP_NONE = 0,      /* "none": no solve yet */
    PD_STOP_CONVERGED = 1, /* "converged": the tests of pd_settings.tol_x / tol_e passed */
    PD_STOP_MAX_ITERS = 2, /* "max_iters": settings.max_iters reached */
    PD_STOP_TIME = 3,      /* "max_seconds": settings.max_seconds reached */
    PD_STOP_CANCELLED = 4, /* "cancelled": the cancel flag or the progress callback asked */
    PD_STOP_ERROR = 5      /* "error": the solve failed; positions are those before it */
} pd_stop;

typedef enum pd_ordering {
    PD_ORDER_AUTO = 0, /* AMD for small systems, geometric from PD_GEOMETRIC_MIN_N */
    PD_ORDER_AMD = 1,
    PD_ORDER_METIS = 2,
    PD_ORDER_NESDIS = 3, /* CHOLMOD's nested dissection (METIS + CAMD) */
    PD_ORDER_GEOMETRIC = 4 /* kiri's nested dissection by coordinate bisection
                              of the rest positions (solver_order.c) */
} pd_ordering;

/* From this many points the automatic ordering is geometric nested
 * dissection: on a large sheet its factor is as small as METIS's (and
 * smaller than AMD's) for a fraction of METIS's analysis time; below it
 * AMD's factor is as small and its analysis as quick (docs/performance.md). */
#define PD_GEOMETRIC_MIN_N 5000

typedef enum pd_backend {
    PD_SOLVE_AUTO = 0,            /* the kiri supernodal solve */
    PD_SOLVE_KIRI = 1,            /* own supernodal triangular solves, parallel subtrees */
    PD_SOLVE_CHOLMOD_SUPER = 2,   /* cholmod_solve2 on a supernodal factor */
    PD_SOLVE_CHOLMOD_SIMPLICIAL = 3 /* cholmod_solve2 on a simplicial factor */
} pd_backend;

typedef enum pd_precision {
    PD_PREC_DOUBLE = 0, /* factor values in double */
    PD_PREC_FLOAT = 1,  /* a float32 copy of the factor for the per-iteration
                           solves (kiri backend only), made in place of the
                           double one; each iteration solves for the step from
                           the residual, so the fixed point is still the exact
                           one, and a float step that raises the energy sends
                           the solver back to double */
    PD_PREC_AUTO = 2    /* the default: float for factors of 300k entries and more, else double */
} pd_precision;

/* Called after every iteration with the energy at the new positions; return
 * nonzero to cancel the solve. pd_positions gives those positions there (a
 * copy made on asking: the iteration keeps them in the solve's own order);
 * nothing else of the solver's may be called from it. */
typedef int (*pd_progress_fn)(void *data, int iteration, double energy, double seconds);

typedef struct pd_settings {
    int max_iters;         /* global steps at most (default 1000) */
    double tol_x;          /* converged when the largest vertex move of a plain step is
                              below tol_x times the rest bounding-box diagonal (1e-6) ... */
    double tol_e;          /* ... and the energy's relative change below tol_e (1e-9),
                              and the residual r = -grad E / 2 at the new point is small:
                              its Jacobi step max |r_i| / K_ii (K_ii the point's own
                              stiffness, without regularisation) below 100 tol_x times
                              the rest diagonal, and in static mode its norm at most
                              min(0.1, 1000 tol_x) of the outside forces (closeness pulls,
                              gravity, point forces) or of the starting residual, whichever
                              is larger, unless r is at rounding level. So a step made short
                              by stiffness or regularisation never passes for a fixed point
                              (stiff sheets then say max_iters, not converged) */
    double max_seconds;    /* 0: no time limit; when hit, stop is PD_STOP_TIME */
    int accel;             /* Anderson acceleration: -1 auto (on in static mode), 0 off, 1 on */
    int accel_window;      /* history length m (default 5, at most PD_ACCEL_MAX) */
    int threads;           /* 0: all cores; T: at most T. Either way a stage runs serially
                              when the problem is too small to share (the local step below
                              20000 constraint rows' work, the kiri backend's solve below
                              its factor size thresholds): a rule on sizes, never on
                              timings, so the same input and thread count give the same
                              bytes. Different thread counts may differ in the last bits
                              (a point's residual is summed in per-thread shares). */
    pd_ordering ordering;  /* fill-reducing ordering (changing it re-analyses) */
    pd_backend backend;    /* global-step implementation (changing it re-analyses) */
    pd_precision precision;
    pd_progress_fn progress;
    void *progress_data;
    atomic_int *cancel;    /* when non-NULL and nonzero between iterations: stop */
} pd_settings;

#define PD_ACCEL_MAX 20

typedef enum pd_preset { PD_PRESET_DRAFT = 0, PD_PRESET_NORMAL = 1, PD_PRESET_EXACT = 2 } pd_preset;

void pd_settings_default(pd_settings *s);
/* Tolerances, iteration limits and precision for a quality level. */
void pd_settings_preset(pd_settings *s, pd_preset preset);

typedef struct pd_report {
    pd_stop stop;             /* why the last solve stopped */
    int iterations;           /* global steps done by the last solve */
    double energy;            /* objective E at the returned positions */
    double energy_start;      /* E at the positions the solve started from */
    double constraint_energy; /* the constraints' part of E */
    double max_violation;     /* largest violation of a shape constraint relative to its
                                 rest measure (edge: |l/L - clamp|, strain: Frobenius norm
                                 of the deformation gradient's excess, bending: |H - P(H)|/|H0|) */
    pd_id max_violation_id;   /* the constraint with it (-1 when none) */
    double max_edge_error;    /* largest |l/L - clamp(l/L)| over edge-strain constraints */
    double max_closeness_dist;/* largest distance of a closeness vertex from its target */
    double rel_dx;            /* last iteration's largest vertex move / rest size */
    double rel_de;            /* last iteration's relative energy change */
    int regularised;          /* 1: some component had no anchor (no closeness constraint
                                 of positive weight) and got a weak closeness to its current
                                 positions, 1e-6 of each point's own diagonal entry (or every
                                 component, when K was not positive definite as it stood) */
    int regularised_components;
    int regularised_vertices;
    int degenerate;           /* constraints disabled at pd_add_*: a rest length below 1e-8 of
                                 the rest bounding-box diagonal, or a triangle (a hinge's
                                 too) whose height is below 1e-6 of its longest edge */
    int accel;                /* acceleration was on */
    int accel_rejected;       /* accelerated steps the energy safeguard refused */
    int analysed;             /* this solve (re)ran the symbolic analysis */
    int factorized;           /* this solve (re)ran the numeric factorization */
    int threads;              /* the threads settings.threads means (0: all cores) */
    int threads_local, threads_global; /* what the stages use (1 where the problem is small) */
    int precision_fallback;   /* a float step raised the energy: refactored in double */
    double t_analyse, t_factorize;        /* seconds, of this solve (0 if not redone) */
    double t_pattern;                     /* t_analyse's stages: K's pattern, */
    double t_ordering, t_symbolic, t_plan;/* the ordering, the symbolic factor, and kiri's
                                             solve and factorization plans */
    double t_scratch;                     /* pd_prepare: the iteration's scratch allocated
                                             and first touched (not in t_analyse) */
    double t_local, t_global, t_accel;    /* seconds in the iterations' stages */
    double t_total;
    long n_analyse, n_factorize, n_iterations; /* counters since pd_new */
    double nnz_factor;        /* entries of L (supernodal: stored, with padding) */
    double factor_bytes;      /* bytes one triangular solve reads from the factor */
    pd_ordering ordering;     /* the ordering used */
    pd_backend backend;       /* the backend used */
    pd_precision precision;
    int supernodal;
    int parallel_tasks;       /* subtrees solved in parallel by the kiri backend (0: serial) */
    double parallel_share;    /* share of the factor in those subtrees */
} pd_report;

/* A solver over n points with the given rest positions (also the starting
 * positions). NULL on error (NaN/Inf input, n < 1, out of memory). */
pd_solver *pd_new(int n, const double *rest, kiri_error *err);
void pd_free(pd_solver **pd);

int pd_count(const pd_solver *pd);                /* points */
int pd_constraint_count(const pd_solver *pd);
const double *pd_positions(const pd_solver *pd);  /* 3n, owned by the solver */
const double *pd_velocities(const pd_solver *pd); /* 3n after a dynamic step, else NULL */
/* Replace the current positions (a warm start keeps them; this restarts). */
int pd_set_positions(pd_solver *pd, const double *x, kiri_error *err);

/* Constraints. Rest measures come from the rest positions given to pd_new.
 * Each returns the new constraint's id, or a negative status. Ranges are
 * multiples of the rest measure, 0 <= min <= max (max may be +inf). */
pd_id pd_add_closeness(pd_solver *pd, int i, double weight, const double target[3],
                       kiri_error *err);
pd_id pd_add_edge_strain(pd_solver *pd, int i, int j, double weight, double min, double max,
                         kiri_error *err);
pd_id pd_add_triangle_strain(pd_solver *pd, int i, int j, int k, double weight, double min,
                             double max, kiri_error *err);
pd_id pd_add_area(pd_solver *pd, int i, int j, int k, double weight, double min, double max,
                  kiri_error *err);
/* Edge (i, j) with opposite vertices k (triangle i j k) and l (triangle j i l). */
pd_id pd_add_bending(pd_solver *pd, int i, int j, int k, int l, double weight, double min,
                     double max, kiri_error *err);
/* Four vertices in cyclic order. */
pd_id pd_add_rectangle(pd_solver *pd, const int v[4], double weight, kiri_error *err);
pd_id pd_add_parallelogram(pd_solver *pd, const int v[4], double weight, kiri_error *err);
/* count >= 3 distinct vertices onto their best-fit plane. */
pd_id pd_add_plane(pd_solver *pd, const int *v, int count, double weight, kiri_error *err);

/* Live changes. A weight change refactors numerically at the next solve (same
 * symbolic analysis); a range or target change needs no refactoring. */
int pd_set_weight(pd_solver *pd, pd_id id, double weight, kiri_error *err);
int pd_set_range(pd_solver *pd, pd_id id, double min, double max, kiri_error *err);
int pd_set_target(pd_solver *pd, pd_id id, const double target[3], kiri_error *err);
/* "closeness", "edge", "triangle", "area", "bending", "rectangle", "parallelogram", "plane" */
const char *pd_constraint_type(pd_id id);

/* Dynamic mode: time step h > 0 and damping in [0, 1] (the share of velocity
 * removed each step). Masses default to 1 per point. */
int pd_set_mode(pd_solver *pd, pd_mode mode, double h, double damping, kiri_error *err);
int pd_set_masses(pd_solver *pd, const double *mass, kiri_error *err);
/* Lumped masses: density times a third of the area of each triangle at a
 * vertex (rest shape), at least a small floor so no point is massless. */
int pd_masses_from_triangles(pd_solver *pd, const int *tri, int ntri, double density,
                             kiri_error *err);
int pd_set_gravity(pd_solver *pd, const double g[3], kiri_error *err);
/* An external force on point i (replaces the previous one). */
int pd_set_force(pd_solver *pd, int i, const double f[3], kiri_error *err);

/* Analyse and factorize now if needed (pd_solve does it on demand). */
int pd_prepare(pd_solver *pd, const pd_settings *s, pd_report *rep, kiri_error *err);
/* Static mode: iterate from the current positions until a stop criterion.
 * Dynamic mode: advance one time step. rep may be NULL. On error the
 * positions are left as they were and rep->stop is PD_STOP_ERROR. A static
 * solve with gravity or forces whose sum on some component of the
 * constraint graph is not zero while nothing anchors that component has no
 * minimum: it fails before iterating with KIRI_ERR_RANGE, the message naming
 * the component (numbered by its smallest point) and that point. */
int pd_solve(pd_solver *pd, const pd_settings *s, pd_report *rep, kiri_error *err);

/* The objective E at the current positions (one local step, no solve); NAN
 * from inside a solve's progress callback. */
double pd_energy(pd_solver *pd);

/* "none", "converged", "max_iters", "max_seconds", "cancelled", "error"
 * (the words kiri solve prints after stop:). */
const char *pd_stop_name(pd_stop stop);
const char *pd_ordering_name(pd_ordering o);
const char *pd_backend_name(pd_backend b);

#endif
