/* pipe_int.h - what the pipeline's files share: the pipeline's record, the
 * sheet being built, selector evaluation. Private to src/pipeline/. */
#ifndef KIRI_PIPE_INT_H
#define KIRI_PIPE_INT_H

#include "pipeline/pipeline.h"

#include "svg/svg.h"

#include "mesh/mesh_layout.h"

#include <stdint.h>

/* At most this many meshes in one scene (a vertex records the meshes it
 * belongs to as bits). */
#define PIPE_MAX_MESHES 64

/* A pattern read and placed: its document and the user-unit -> rest-plane
 * map it was fitted with, on mesh `mesh`. */
typedef struct pipe_pattern {
    svg_doc *doc;
    double t[6];
    size_t mesh;
} pipe_pattern;

/* The sheet as the build stages leave it. */
typedef struct pipe_built {
    mesh m;               /* combined, glued, compact */
    uint64_t *vbits;      /* nv: bit i set when the vertex belongs to mesh i */
    double (*mbox)[4];    /* per mesh: its rest box u0 v0 u1 v1 (after glue moves) */
    size_t nm;
    mesh *base;           /* per mesh: as generated or read and subdivided, before its cuts */
    pipe_mesh_info *minfo;
    pipe_pattern *pats;
    size_t npats;
    size_t components;
    kiri_error *warnings; /* the patterns' warnings (svg_doc.warnings), file = the pattern */
    size_t nwarnings;
} pipe_built;

void pipe_sheet_free(pipe_built *s);

/* Build the sheet of desc (stages mesh, patterns, cut), counting into st.
 * reuse (may be NULL, or entries NULL): per mesh, its base mesh from an
 * earlier build whose mesh section was the same (the mesh stage skipped). */
int pipe_build_sheet(const scene_desc *desc, pipe_built *out, const mesh *const *reuse,
                     pipe_stats *st, kiri_error *err);

/* Selection masks over the sheet's slots. */
typedef struct pipe_masks {
    unsigned char *v, *e, *f;
    size_t nv, ne, nf;
} pipe_masks;

int pipe_masks_alloc(pipe_masks *mk, const mesh *m, kiri_error *err);
void pipe_masks_free(pipe_masks *mk);

/* Evaluate selector sel on the sheet into mk (allocated here). */
int pipe_select(const pipe_built *s, const scene_desc *desc, const scene_sel *sel, pipe_masks *mk,
                kiri_error *err);

/* An error at a place in the scene file: file = the scene, line and column
 * of loc, the message formatted after the given prefix. */
int pipe_scene_fail(kiri_error *err, const scene_desc *d, scene_loc loc, kiri_status st,
                    const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

/* The pipeline's record (pipeline.c runs it, pipe_live.c changes it). */
struct pipeline {
    scene_desc *desc;
    pipe_built sheet;
    size_t nsets;
    pipe_set_info *sets;
    physics_set_built *built;
    pd_solver *pd;
    physics_measures rm;
    double *x0;         /* the start shape the targets refer to (unrippled) */
    pd_settings set;
    int dynamic_steps;
    pd_report rep;
    physics_measure meas;
    size_t nsolves;
    pipe_solve_info *solves;
    size_t n_fixed, n_handles, n_creases;
    char *obj_written, *layout_written;
    mesh_layout_stats layout_stats;
    pipe_stats stats;
    const pipe_options *opt; /* during a run */
    long step_now;
    unsigned char *off;      /* nsets: 1 = switched off (weight 0 in the solver) */
    int preset_live, accel_live; /* -1, or what pipe_set_preset / _accel chose */
    char **files;            /* the files the scene reads (pipe_file_at) */
    size_t nfiles;
};

/* Free what a scene built (the counters stay). */
void pipe_release(pipeline *p);
/* Build the solver for p->sheet (whose x is the placed start shape) and
 * solve it, from warm (3 per vertex; NULL: the start shape), then the
 * scene's steps when with_steps; the result into p->sheet.x. */
int pipe_run_built(pipeline *p, const pipe_options *o, const double *warm, int with_steps,
                   kiri_error *err);
/* One solve of the current solver (static, or the dynamic steps), counted
 * as step run `step` with the stages in extra besides its own. */
int pipe_solve_once(pipeline *p, long step, unsigned extra, kiri_error *err);
/* The solver settings for o and the live choices. */
void pipe_settings(pipeline *p, const pipe_options *o);
/* After solves: positions into the sheet, flags, measures. */
int pipe_finish(pipeline *p, kiri_error *err);
/* Run desc apart from p and swap it in only when everything worked: on a
 * rebuilt sheet (reuse: per mesh, an old base mesh to start from, or NULL),
 * or on p's own sheet (same_sheet) with new sets, warm-started from its
 * solution. fresh: a new scene (the live preset and accel choices and the
 * record of exports start over); else the same scene changed. On error p
 * is as it was (its counters grown by what the attempt ran) and desc is
 * still the caller's. */
int pipe_rebuild(pipeline *p, scene_desc *desc, int same_sheet, const mesh *const *reuse, int fresh,
                 const pipe_options *o, kiri_error *err);
/* Fill p->files from p->desc. */
int pipe_list_files(pipeline *p, kiri_error *err);

/* Milliseconds since an arbitrary start. */
double pipe_now_ms(void);
/* Count stage s, started at t0 (pipe_now_ms), as run in this call (its
 * runs go up once per call: st->last is cleared when a call begins). */
void pipe_count(pipe_stats *st, pipe_stage s, double t0);
/* The same with the time already known. */
void pipe_count_ms(pipe_stats *st, pipe_stage s, double ms);

#endif
