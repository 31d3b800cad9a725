/* tui_int.h - what the front end's files share: the snapshot the worker
 * thread publishes for the screen, the command queue the keys feed, and the
 * application state. Only tui/ includes it.
 *
 * Threads: the worker (tui_worker.c) alone calls the pipeline, holding
 * pipe_mu throughout; the UI thread (tui.c) never touches the pipeline. It
 * pushes commands (tui_push) and reads the snapshot under snap_mu, which
 * the worker rewrites after every job and the solver's progress callback
 * refreshes (positions, iteration, energy) as the solve converges. */
#ifndef KIRI_TUI_INT_H
#define KIRI_TUI_INT_H

#include "base/error.h"
#include "physics/physics_sets.h"
#include "pipeline/pipeline.h"
#include "solver/solver.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#define TUI_NAME 64
#define TUI_PATH 512

typedef struct tui_mesh_row {
    char name[TUI_NAME];
    size_t vertices, faces, components;
} tui_mesh_row;

typedef struct tui_pattern_row {
    char file[TUI_PATH]; /* resolved path */
    char mesh[TUI_NAME];
    svg_mode mode;
} tui_pattern_row;

typedef struct tui_set_row {
    char name[TUI_NAME];
    physics_set_type type;
    size_t elements;
    double weight, lo, hi, move[3];
    int has_to, enabled, scene_index;
} tui_set_row;

/* Everything the screen shows, copied out of the pipeline. */
typedef struct tui_snap {
    unsigned long gen; /* bumped on every change: the screen redraws */
    int loaded;        /* a scene ran once (else only the error is shown) */
    int busy;          /* the worker is running a job */
    size_t nmeshes, npatterns, nsets, nfiles;
    tui_mesh_row *meshes;
    tui_pattern_row *patterns;
    tui_set_row *sets;
    char (*files)[TUI_PATH]; /* what the scene reads, the scene file first */
    /* status */
    int dynamic, preset, accel;
    long solves; /* solves finished since start */
    int iteration;
    double energy, max_violation, ms_per_iter;
    pd_stop stop;
    char last_stages[160];
    double last_ms;
    /* newest error ("" none) and the file it names */
    char error[1200];
    char error_file[TUI_PATH];
    char note[256]; /* what the last e / w did */
    /* the scene file as the last w left it (its own write is no outside change) */
    unsigned long written_ino;
    long long written_mtime_ns;
    /* the preview: positions (3 per vertex), edges (2 per), flags */
    size_t nv, ne;
    double *x;
    uint32_t *edges;
    uint8_t *eboundary; /* 1 per edge: a boundary (cut) edge */
    uint8_t *vmark;     /* 1 per vertex: 1 fixed, 2 handle */
    double size;        /* the sheet's largest rest extent (handle steps) */
} tui_snap;

typedef enum tui_cmd_kind {
    TUI_CMD_LOAD,    /* the first run of the scene (path) */
    TUI_CMD_WEIGHT,  /* set: weight times v[0] */
    TUI_CMD_RANGE,   /* set: range widened by v[0] (negative: shrunk) */
    TUI_CMD_TOGGLE,  /* set: on <-> off */
    TUI_CMD_MOVE,    /* set: handle moved by v[0..2] */
    TUI_CMD_PRESET,  /* the next preset */
    TUI_CMD_ACCEL,   /* acceleration on <-> off */
    TUI_CMD_RESTART, /* from the rest shape */
    TUI_CMD_EXPORT,
    TUI_CMD_WRITE, /* tuned values back into the scene file */
    TUI_CMD_FILES  /* files (path) changed on disk */
} tui_cmd_kind;

typedef struct tui_cmd {
    tui_cmd_kind kind;
    size_t set;
    double v[3];
    char path[TUI_PATH];
} tui_cmd;

typedef struct tui_app {
    const char *scene_path;
    pipeline *p;
    pthread_mutex_t pipe_mu; /* the pipeline: held by the worker while it runs a job */
    pthread_mutex_t snap_mu; /* snap */
    tui_snap snap;
    /* the queue */
    pthread_mutex_t q_mu;
    pthread_cond_t q_cv;
    tui_cmd *q;
    size_t nq, capq;
    int quit;
    atomic_int cancel;
    int wake_fd[2]; /* the worker writes a byte when the snapshot changed */
    pthread_t worker;
    /* worker-only */
    double last_progress;
    int need_solve;
    char (*touched)[TUI_NAME]; /* sets the user tuned (by name), for w */
    unsigned *touched_what;    /* bits: 1 weight, 2 range, 4 move */
    size_t ntouched;
} tui_app;

/* tui_worker.c */
int tui_worker_start(tui_app *a, kiri_error *err);
void tui_worker_stop(tui_app *a);
/* Queue a command (cancels the solve running, if one is). */
void tui_push(tui_app *a, const tui_cmd *c);
void tui_snap_free(tui_snap *s);

/* tui_writeback.c: set key: value in the YAML map (a constraint) that
 * starts at line, column (1-based) of text: the value's text replaced in
 * place when the key is there, else the pair added to the map (a flow
 * map's `, key: value` before its `}`, a block map's line after its last).
 * *text (malloc'd, NUL-terminated) is replaced on success. Returns 0
 * replaced, 1 added, -1 not found or not a shape this can edit, -2 out of
 * memory. */
int tui_yaml_set(char **text, long line, long column, const char *key, const char *value);
/* Write the tuned values of the sets in want (names, what bits) of p back
 * into the scene file at path, keeping every other byte; n written into
 * *changed. Returns KIRI_OK or an error (the file untouched). */
int tui_write_back(const char *path, const pipeline *p, char (*names)[TUI_NAME], const unsigned *what,
                   size_t n, size_t *changed, kiri_error *err);

/* tui_draw.c */
typedef struct tui_view {
    int focus; /* 0 meshes, 1 patterns, 2 sets */
    size_t sel[3];
    size_t top[3];
    double yaw, pitch, zoom;
    int help;
    int colors, utf8;
} tui_view;
void tui_draw(const tui_snap *s, tui_view *v, const char *scene_path);

/* tui_braille.c: a braille canvas, 2 x 4 dots a cell, each cell with the
 * strongest class drawn into it. */
typedef struct tui_canvas {
    int w, h;      /* cells */
    uint8_t *bits; /* w * h dot masks */
    uint8_t *cls;  /* w * h */
} tui_canvas;
int tui_canvas_init(tui_canvas *c, int w, int h);
void tui_canvas_free(tui_canvas *c);
/* A line between dot coordinates (clipped to the canvas). */
void tui_canvas_line(tui_canvas *c, double x0, double y0, double x1, double y1, uint8_t cls);
void tui_canvas_dot(tui_canvas *c, double x, double y, uint8_t cls);
/* A cell's character as UTF-8 (U+2800 + its dots) into out[4]; returns the length. */
int tui_braille_utf8(uint8_t bits, char out[4]);

#endif
