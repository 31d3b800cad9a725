/* scene.h - the scene loader: a YAML scene file (format version 1) read into a
 * plain description of meshes, patterns, glue, constraint sets, solve settings,
 * steps and exports. Nothing is built here; a later stage turns it into meshes
 * and constraints.
 *
 * Format version 1 (the key names are an interface: add keys, rename none):
 *   version: 1                                  optional; 1 is the only version
 *   meshes: [MESH, ...]   or   mesh: MESH       one or more, never both keys
 *     MESH: {name, generate: [KIND, N...] | obj: PATH, size: [sx, sy],
 *            subdivide: LEVELS, place: {translate: [x,y,z], rotate: [x,y,z]
 *            (degrees about x, y, z), scale: s},
 *            patterns: [{file: PATH, mode: MODE, fit: [u0,v0,u1,v1],
 *                        colors: {COLOR: MODE}}]}
 *   glue: [[SELECTOR, SELECTOR], ...]
 *   material: paper|cloth|rubber|shrink          (physics_materials())
 *   constraints: [{name, type, weight, range: [lo, hi], on: SELECTOR,
 *                  move: [dx,dy,dz] | to: [x,y,z]}]
 *   forces: {gravity: g | [gx, gy, gz], perturb: a}
 *   solve: {mode: static|dynamic, preset: draft|normal|exact, accel: on|off,
 *           steps, dt, damping, max_iters, tolerance}
 *   steps: [{repeat: n, move: {SET: [dx,dy,dz]}, set: {SET: {weight, range}}}]
 *   export: {obj: PATH, layout: PATH}
 * Every relative PATH is resolved against the scene file's directory and
 * stored resolved; pattern and OBJ inputs must exist when the scene loads.
 *
 * Ownership: scene_load and scene_load_string return a new scene_desc that
 * owns every array and string reachable from it (all from kiri_malloc, none
 * shared with the YAML parser); scene_free frees it all and sets the pointer
 * to NULL. Strings marked "static storage" belong to kiri's tables.
 *
 * Errors: on failure *out is NULL, nothing stays allocated, no file is
 * written, and err (when not NULL) holds the status, the scene's name as
 * file, the 1-based line and column of the offending YAML node, and a message
 * that starts with the key path ("constraints[2].weight: expected a number,
 * got 'heavy'"); a near-miss key or name adds "(did you mean 'X'?)".
 *   KIRI_ERR_PARSE  YAML syntax, unknown or duplicate key, wrong type,
 *                   missing required value, unknown name
 *   KIRI_ERR_RANGE  a value out of its range (negative weight, lo > hi, ...)
 *   KIRI_ERR_IO     the scene, or a pattern / OBJ file it names, is missing
 *                   (for an input file: at the line of its file:/obj: key)
 *   KIRI_ERR_NOMEM  out of memory
 * On success err is cleared. */
#ifndef KIRI_SCENE_H
#define KIRI_SCENE_H

#include "base/error.h"
#include "svg/svg.h"

#include <stddef.h>
#include <stdint.h>

#define SCENE_FORMAT_VERSION 1
#define SCENE_MAX_GEN_PARAMS 8
#define SCENE_MAX_SUBDIVIDE 8
#define SCENE_MAX_DEPTH 32 /* selectors nested deeper are refused */

/* Where a value stands in the scene file (1-based), for errors found later
 * (an empty selection, a pattern that fails to cut). */
typedef struct scene_loc {
    long line, column;
} scene_loc;

typedef enum scene_side {
    SCENE_SIDE_LEFT,   /* rest u minimum */
    SCENE_SIDE_RIGHT,  /* rest u maximum */
    SCENE_SIDE_BOTTOM, /* rest v minimum */
    SCENE_SIDE_TOP     /* rest v maximum */
} scene_side;

typedef enum scene_sel_kind {
    SCENE_SEL_ALL,
    SCENE_SEL_BOUNDARY,
    SCENE_SEL_INTERIOR,
    SCENE_SEL_CREASES,
    SCENE_SEL_SIDE,      /* side */
    SCENE_SEL_NEAR,      /* near: rest (u, v) within radius */
    SCENE_SEL_INSIDE,    /* box: u0 v0 u1 v1, u0 <= u1, v0 <= v1 */
    SCENE_SEL_POLYGON,   /* polygon: npts >= 3 points u v */
    SCENE_SEL_PATTERN,   /* pattern: SVG_MODE_FIX or SVG_MODE_HANDLE, id or NULL */
    SCENE_SEL_COMPONENT, /* component >= 0 */
    SCENE_SEL_MESH,      /* mesh: index into scene_desc.meshes */
    SCENE_SEL_AND,       /* several keys of one map: every kid */
    SCENE_SEL_ANY,       /* any: [...]: some kid */
    SCENE_SEL_NOT        /* not: the one kid's complement */
} scene_sel_kind;

/* A selector: a small tree. The word selectors are leaves without data. */
typedef struct scene_sel {
    scene_sel_kind kind;
    scene_loc loc;
    union {
        scene_side side;
        struct {
            double u, v, radius; /* radius > 0 */
        } near;
        double box[4];
        struct {
            size_t npts;
            double *uv; /* 2 * npts */
        } polygon;
        struct {
            svg_mode mode;
            char *id;
        } pattern;
        long component;
        size_t mesh;
        struct {
            size_t n; /* AND, ANY: >= 1; NOT: 1 */
            struct scene_sel *kids;
        } list;
    } u;
} scene_sel;

typedef struct scene_pattern {
    char *file;        /* resolved path */
    scene_loc loc;     /* of the file: key */
    svg_mode mode;     /* for shapes that carry no mode of their own; default cut */
    int has_fit;       /* 0: the sheet's rest box, aspect kept */
    double fit[4];     /* u0 v0 u1 v1, u0 < u1, v0 < v1 */
    size_t ncolors;    /* colours: overrides of svg_options_default's table */
    svg_color_rule colors[SVG_MAX_COLOR_RULES];
} scene_pattern;

typedef enum scene_source {
    SCENE_SRC_GENERATE, /* gen_kind, gen_params */
    SCENE_SRC_OBJ       /* obj */
} scene_source;

typedef struct scene_mesh {
    char *name; /* default mesh0, mesh1, ... (by position) */
    scene_loc loc;
    scene_source source;
    const char *gen_kind; /* static storage (mesh_gen_table), NULL for OBJ */
    size_t gen_nparams;   /* exactly what the kind takes */
    long gen_params[SCENE_MAX_GEN_PARAMS];
    char *obj;            /* resolved path, NULL when generated */
    int has_size;
    double size[2];       /* > 0 */
    long subdivide;       /* 0 .. SCENE_MAX_SUBDIVIDE, default 0 */
    double translate[3];  /* default 0 0 0 */
    double rotate[3];     /* degrees about x, y, z; default 0 0 0 */
    double scale;         /* > 0, default 1 */
    size_t npatterns;
    scene_pattern *patterns;
} scene_mesh;

typedef struct scene_glue {
    scene_loc loc;
    scene_sel a, b; /* the two boundary runs, paired in order */
} scene_glue;

typedef enum scene_ctype {
    SCENE_C_FIXED,
    SCENE_C_HANDLE,
    SCENE_C_EDGE_STRAIN,
    SCENE_C_TRIANGLE_STRAIN,
    SCENE_C_AREA,
    SCENE_C_BENDING,
    SCENE_C_RECTANGLE,
    SCENE_C_PARALLELOGRAM,
    SCENE_C_PLANE,
    SCENE_C_COUNT
} scene_ctype;

/* "fixed", "handle", "edge-strain", ... (static storage). */
const char *scene_ctype_name(scene_ctype t);
/* Whether the type takes a range (edge-strain, triangle-strain, area, bending). */
int scene_ctype_has_range(scene_ctype t);

typedef struct scene_constraint {
    char *name; /* unique among the sets; default set0, set1, ... (by position) */
    scene_loc loc;
    scene_ctype type;
    double weight;   /* >= 0; default PHYSICS_FIX_W (1e6) fixed, PHYSICS_HANDLE_W
                        (1e2) handle, 1 otherwise: physics.h's k */
    double range[2]; /* 0 <= lo <= hi; default 1 1; only types with a range */
    scene_sel on;    /* default all; fixed and handle must say */
    int has_to;      /* handle: 1 target position to, 0 offset move (default 0 0 0) */
    double move[3], to[3];
} scene_constraint;

typedef enum scene_mode { SCENE_STATIC, SCENE_DYNAMIC } scene_mode;
typedef enum scene_preset { SCENE_DRAFT, SCENE_NORMAL, SCENE_EXACT } scene_preset;

/* has_* 0: the preset (or the solver) decides. */
typedef struct scene_solve {
    scene_mode mode;     /* default static */
    scene_preset preset; /* default normal */
    int accel;           /* default 1 */
    int has_steps, has_dt, has_damping, has_max_iters, has_tolerance;
    long steps;          /* dynamic time steps, >= 1 */
    double dt;           /* > 0 */
    double damping;      /* 0 .. 1 */
    long max_iters;      /* >= 1 */
    double tolerance;    /* > 0 */
} scene_solve;

typedef struct scene_move {
    size_t set; /* index into constraints, a handle */
    scene_loc loc;
    double d[3];
} scene_move;

typedef struct scene_set {
    size_t set; /* index into constraints */
    scene_loc loc;
    int has_weight, has_range;
    double weight, range[2]; /* as in scene_constraint */
} scene_set;

typedef struct scene_step {
    scene_loc loc;
    long repeat; /* >= 1, default 1 */
    size_t nmoves;
    scene_move *moves;
    size_t nsets;
    scene_set *sets;
} scene_step;

typedef struct scene_desc {
    char *name; /* the name errors say (the path for scene_load) */
    int version;
    size_t nmeshes; /* >= 1 */
    scene_mesh *meshes;
    size_t nglue;
    scene_glue *glue;
    char *material; /* a built-in material's name, NULL when none */
    scene_loc material_loc;
    size_t nconstraints;
    scene_constraint *constraints;
    double gravity[3]; /* gravity: g means (0, 0, -g); default 0 0 0 */
    double perturb;    /* >= 0: a flat start lifted by a ripple a * D high (physics.h);
                          default PHYSICS_PERTURB */
    scene_solve solve;
    size_t nsteps;
    scene_step *steps;
    char *export_obj;    /* resolved, NULL when absent */
    char *export_layout; /* resolved, NULL when absent */
} scene_desc;

/* Read and check the scene file at path. */
int scene_load(const char *path, scene_desc **out, kiri_error *err);
/* The same from memory: name is what errors say, and its directory (the part
 * up to its last '/', none without one) is what relative paths resolve
 * against. text need not be NUL-terminated. */
int scene_load_string(const char *text, size_t len, const char *name, scene_desc **out,
                      kiri_error *err);
/* Free a description and set *desc to NULL; NULL and *desc NULL are fine. */
void scene_free(scene_desc **desc);

#endif
