/* pipeline.h - the staged run of a scene: meshes built, patterns cut,
 * meshes combined and glued, selectors evaluated, constraint sets built, the
 * sheet solved, steps run, exports written. The command line, the watcher
 * and the front end share it.
 *
 * Stages and what they produce (DESIGN: one direction, plain data):
 *   mesh         each scene mesh generated or read, subdivided, scaled
 *   patterns     each pattern file read and placed on its mesh's rest plane
 *   cut          the patterns cut into their meshes; the meshes combined
 *                into one sheet, placed in 3D, and glued
 *   select       every selector evaluated on the sheet
 *   constraints  the solver built: the material's sets and the scene's
 *   analyse, factorize, solve    the solver's own stages (counted from its
 *                report: a weight change refactors, a move only iterates)
 *   export       the OBJ and the layout SVG written
 * Every stage run is counted and timed (pipe_stats), so that tests and the
 * front end can see what a change cost.
 *
 * How the meshes become one sheet. Each mesh keeps its own rest plane;
 * place (translate, rotate in degrees about x then y then z, scale) sets its
 * start shape in 3D, and scale also scales its rest plane (the sheet's
 * size). Glue pairs two boundary runs: each selector must pick vertices
 * that form one path along the boundary; the runs are paired in order
 * (the first run along its boundary direction, the second against its
 * own, which is what keeps the glued sheet consistently oriented) and must
 * have the same number of vertices. Glue entries run in order, each on the
 * sheet the ones before it left (its selectors see the rest planes they
 * moved and the vertices they merged). Before merging, the second mesh's
 * rest plane is moved rigidly (a rotation, or a reflection when that fits
 * better, and a translation: least squares over the pairs of this entry and
 * of the later ones between the same two meshes, so that a lantern's two
 * straight seams together decide between a turn and a mirror) onto the
 * first's, so glued vertices coincide at rest; a mesh glued to itself, or
 * one already settled by an earlier glue, is not moved, and runs that then
 * still differ at rest by more than 1e-6 of the sheet's size are an error.
 *
 * Selectors are evaluated on the sheet to masks over vertices, edges and
 * faces. A leaf that picks vertices (side, near, inside, polygon, pattern,
 * component, mesh) takes the edges with both ends picked and the faces
 * with every corner picked; boundary takes the boundary vertices and edges
 * and the faces with a boundary edge; creases takes the crease edges and
 * their ends, no face; several keys intersect, any: unites, not:
 * complements, element by element. A side is the side of each mesh's own
 * rest bounding box (within 1e-9 of the sheet's size), of NAME's alone in a
 * map that also says mesh: NAME; {mesh: NAME}
 * includes vertices glued onto that mesh; {component: N} numbers the
 * sheet's components by their lowest vertex; {pattern: fix|handle} takes
 * the vertices the patterns' fix or handle shapes hold (with id: those of
 * the shapes of the element with that id, even-odd rule).
 *
 * The constraint sets: the material's (physics_material_sets; a scene set
 * of the same name replaces one) and then the scene's, in order. A scene
 * set whose selection gives its type no element is an error at its `on:`
 * (a material's set with nothing to act on, like crease without creases,
 * is left out).
 *
 * Errors: a scene that fails at any stage (an empty selection, a pattern
 * that does not cut) leaves the pipeline as it was: the previous sheet,
 * solution and exports stay. Errors found in a scene name the scene file,
 * line and column of the value at fault. */
#ifndef KIRI_PIPELINE_H
#define KIRI_PIPELINE_H

#include "base/error.h"
#include "mesh/mesh.h"
#include "mesh/mesh_layout.h"
#include "physics/physics_measure.h"
#include "physics/physics_sets.h"
#include "scene/scene.h"
#include "solver/solver.h"

#include <stdatomic.h>
#include <stddef.h>

typedef enum pipe_stage {
    PIPE_MESH,
    PIPE_PATTERNS,
    PIPE_CUT,
    PIPE_SELECT,
    PIPE_CONSTRAINTS,
    PIPE_ANALYSE,
    PIPE_FACTORIZE,
    PIPE_SOLVE,
    PIPE_EXPORT,
    PIPE_NSTAGES
} pipe_stage;

/* "mesh", "patterns", "cut", "select", "constraints", "analyse",
 * "factorize", "solve", "export". */
const char *pipe_stage_name(pipe_stage s);

typedef struct pipe_stats {
    long runs[PIPE_NSTAGES];   /* times each stage ran since pipe_new */
    double ms[PIPE_NSTAGES];   /* milliseconds spent in each, in total */
    unsigned last;             /* bit s set: stage s ran in the last call */
    double last_ms[PIPE_NSTAGES];
} pipe_stats;

/* Write the stages in mask as "mesh,patterns,cut" into buf ("none" when empty). */
void pipe_stages_text(unsigned mask, char *buf, size_t size);

/* What one mesh of the scene became. */
typedef struct pipe_mesh_info {
    const char *name;
    size_t vertices, faces, components; /* after its patterns were cut */
    size_t shapes[SVG_MODE_COUNT + 1];  /* shapes read per mode (the last: ignored) */
    size_t edges_cut, creases, crossings, relocated, corners, unresolved, missed;
    double cut_length, unresolved_length, clamp_deviation;
} pipe_mesh_info;

/* One constraint set as built. */
typedef struct pipe_set_info {
    const char *name;
    physics_set_type type;
    size_t elements;   /* terms built */
    double weight, lo, hi;
    double move[3];    /* handle: the current offset (or `to` when has_to) */
    int has_to;
    int from_material; /* 1: one of the material's sets */
    int scene_index;   /* index into scene_desc.constraints, -1 for a material's */
} pipe_set_info;

typedef struct pipeline pipeline;

/* What a progress callback is told. */
typedef struct pipe_progress {
    long step;        /* step run (0: the initial solve) */
    int iteration;
    double energy, seconds;
    double violation; /* the largest violation at the end of the last solve
                         before this one (NAN before the first): the solver
                         measures it once a solve ends, not every iteration */
    pipeline *live;   /* the pipeline being solved: pipe_live_positions(live)
                         gives this iteration's positions */
} pipe_progress;

/* How a solve runs: the scene's solve section, overridden here. */
typedef struct pipe_options {
    int preset;         /* -1: the scene's; else PD_PRESET_* */
    int accel;          /* -1: the scene's; 0 off, 1 on */
    int max_iters;      /* 0: the scene's (or the preset's); N: at most N per solve */
    int threads;        /* pd_settings.threads */
    double max_seconds; /* 0: none */
    long max_step_runs; /* -1: every step; K: only the first K step runs */
    /* Called after every solver iteration (NULL: none), see pipe_progress;
     * return nonzero to cancel. */
    int (*progress)(void *data, const struct pipe_progress *pr);
    void *progress_data;
    atomic_int *cancel; /* when non-NULL and nonzero: the solve stops at its next
                           iteration (stop: cancelled); the result so far is kept */
} pipe_options;

void pipe_options_default(pipe_options *o);

/* What a solve (the initial one or one step run) did. */
typedef struct pipe_solve_info {
    long step;        /* 0: the initial solve; k: the k-th step run */
    int iterations;   /* in this solve (all time steps of a dynamic one) */
    pd_stop stop;
    double energy, max_violation, seconds;
    unsigned stages;  /* bits of pipe_stage this solve ran */
} pipe_solve_info;

pipeline *pipe_new(kiri_error *err);
void pipe_free(pipeline **p);

/* Run a scene from scratch: build every stage, solve, run its steps (as o
 * says). The pipeline takes desc over (frees it) whatever happens. On error
 * the pipeline keeps what it had before (nothing of the failed scene). */
int pipe_run_scene(pipeline *p, scene_desc *desc, const pipe_options *o, kiri_error *err);

/* Write the scene's exports (obj_path non-NULL overrides export.obj; "-"
 * writes the OBJ to stdout). Nothing to export is fine. Each file is
 * written atomically. The OBJ carries the fixed and handle vertices the
 * sets hold and the creases (mesh_obj.h's `# kiri:` block). The layout SVG
 * (mesh_layout.h) is drawn in the first pattern's user units (the inverse of
 * its fit; in mm when the pattern's width says its user unit is 1 mm), or in
 * rest units, y flipped, when the scene has no pattern. */
int pipe_export(pipeline *p, const char *obj_path, kiri_error *err);

/* What the pipeline holds (valid until the next call that changes it). */
const scene_desc *pipe_scene(const pipeline *p);
const mesh *pipe_sheet(const pipeline *p);           /* solved positions in x */
const pd_report *pipe_report(const pipeline *p);     /* the last solve's */
const physics_measure *pipe_measure(const pipeline *p);
const pipe_stats *pipe_get_stats(const pipeline *p);
size_t pipe_nmeshes(const pipeline *p);
const pipe_mesh_info *pipe_mesh_at(const pipeline *p, size_t i);
size_t pipe_nsets(const pipeline *p);
const pipe_set_info *pipe_set_at(const pipeline *p, size_t i);
size_t pipe_nsolves(const pipeline *p);
const pipe_solve_info *pipe_solve_at(const pipeline *p, size_t i);
int pipe_constraint_count(const pipeline *p);
size_t pipe_n_fixed(const pipeline *p);
size_t pipe_n_handles(const pipeline *p);
size_t pipe_n_creases(const pipeline *p);
size_t pipe_components(const pipeline *p);
/* The patterns' warnings (an open colour-derived fix shape left out, ...):
 * file, line, column of the element and the message. */
size_t pipe_nwarnings(const pipeline *p);
const kiri_error *pipe_warning_at(const pipeline *p, size_t i);
const char *pipe_material_name(const pipeline *p); /* "none" without one */
const char *pipe_obj_written(const pipeline *p);    /* NULL before pipe_export */
const char *pipe_layout_written(const pipeline *p);
/* What the layout export drew (zeros before one). */
const mesh_layout_stats *pipe_layout_stats(const pipeline *p);

/* ---- live changes (the watcher and the front end) ------------------------
 * Each takes the shortest path through the stages (DESIGN's table) and
 * counts what it ran in pipe_stats (last: this call's stages):
 *   pipe_update with a new scene: the stages from the first one the change
 *     touches (a mesh section: all; a pattern's entry or the patterns read
 *     (changed files): patterns onward, the generated meshes reused; glue or
 *     a selector or a set's type: select onward; only weights, ranges and
 *     moves: no rebuild, the weights refactored numerically, warm-started);
 *   pipe_set_weight / pipe_set_enabled: numeric refactorization, warm start;
 *   pipe_set_range, pipe_move_handle, pipe_set_preset, pipe_set_accel:
 *     iterations only, warm-started.
 * The edits change the pipeline's copy of the scene (so pipe_scene shows
 * them) and take effect at the next pipe_solve. On error the pipeline keeps
 * its last good state (mesh, solution, exports untouched). */

/* Bring the pipeline to scene desc (taken over, freed whatever happens),
 * knowing that the files in changed[0..nchanged-1] (patterns, OBJs) may have
 * new content; then solve (not the steps). desc NULL: the current scene,
 * only the files changed. */
int pipe_update(pipeline *p, scene_desc *desc, const char *const *changed, size_t nchanged,
                const pipe_options *o, kiri_error *err);

/* Iterate the current solver from its current positions (warm start) with
 * the current settings: what the live edits below need to take effect. */
int pipe_solve(pipeline *p, const pipe_options *o, kiri_error *err);
/* Back to the start shape, then pipe_solve (the front end's `r`). */
int pipe_restart(pipeline *p, const pipe_options *o, kiri_error *err);

int pipe_set_weight(pipeline *p, size_t set, double weight, kiri_error *err);
int pipe_set_range(pipeline *p, size_t set, double lo, double hi, kiri_error *err);
/* Off: the set's terms get weight 0 (kept, so on again costs no rebuild). */
int pipe_set_enabled(pipeline *p, size_t set, int on, kiri_error *err);
int pipe_set_is_enabled(const pipeline *p, size_t set);
/* A handle set's target moved by d (added to its move, or its to). */
int pipe_move_handle(pipeline *p, size_t set, const double d[3], kiri_error *err);
/* PD_PRESET_* for the following solves; accel 0 / 1. */
void pipe_set_preset(pipeline *p, int preset);
void pipe_set_accel(pipeline *p, int on);
int pipe_preset(const pipeline *p);
int pipe_accel(const pipeline *p);

/* The files the scene reads: the scene file first, then every pattern and
 * OBJ (each once; valid until the next call that changes the scene). */
size_t pipe_nfiles(const pipeline *p);
const char *pipe_file_at(const pipeline *p, size_t i);

/* Inside a progress callback only: the solver's positions at that
 * iteration (3 per vertex of pipe_sheet), for a live preview. */
const double *pipe_live_positions(pipeline *p);

/* Shape figures of the solved sheet for reports (pipe_measure has the
 * strains): the bounding box's extents, the extent normal to the best-fit
 * plane, and the largest |corner angle - 90 degrees| over the quads whose
 * rest corners are right angles (0 without such quads). */
typedef struct pipe_shape {
    double bbox[3];
    double thickness;
    double max_right_angle_error;
} pipe_shape;
void pipe_shape_of(const pipeline *p, pipe_shape *out);

#endif
