/* scene_int.h - what the scene loader's files share: the parse context, node
 * access with key paths, typed readers that report errors, did-you-mean. */
#ifndef KIRI_SCENE_INT_H
#define KIRI_SCENE_INT_H

#include "scene/scene.h"

#include <yaml.h>

typedef struct scene_ctx {
    yaml_document_t *doc;
    const char *name; /* for errors */
    size_t dirlen;
    kiri_error *err; /* always &local: the status is known even when the caller passes NULL */
    kiri_error local;
    scene_desc *desc; /* being filled (meshes and constraints as far as read) */
    size_t visits, budget; /* node visits, bounded so aliases cannot explode */
    size_t pathlen;
    char path[256]; /* key path of the value being read: "constraints[2].weight" */
} scene_ctx;

/* Path handling: push returns the old length for pop. */
size_t scene_path_key(scene_ctx *c, const char *key);
size_t scene_path_index(scene_ctx *c, size_t i);
void scene_path_pop(scene_ctx *c, size_t mark);

scene_loc scene_loc_of(const yaml_node_t *n);
/* The node with id, counted against the visit budget; NULL (error set) when
 * the budget is spent. */
yaml_node_t *scene_node(scene_ctx *c, int id);

/* Report an error at node n (NULL: 1:1) with the current path in front. */
int scene_fail(scene_ctx *c, const yaml_node_t *n, kiri_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* A short description of what n is, for "got ...": 'text', a list, a map. */
void scene_describe(const yaml_node_t *n, char *buf, size_t size);
/* The scalar text of n (NUL-terminated by libyaml), NULL when not a scalar. */
const char *scene_scalar(const yaml_node_t *n);

/* Candidate i of a list of names. */
typedef const char *(*scene_name_fn)(const void *list, size_t i);
/* The candidate nearest to word (edit distance <= 2 and below its length,
 * or word a prefix of it of 2 letters or more), NULL when none is near. */
const char *scene_suggest(const char *word, scene_name_fn name, const void *list, size_t n);
/* " (did you mean 'X'?)" or "" into buf. */
void scene_suggest_text(const char *word, scene_name_fn name, const void *list, size_t n,
                        char *buf, size_t size);
/* scene_name_fn over a const char *const[] array. */
const char *scene_name_in_array(const void *list, size_t i);

/* Check the keys of map n against names[0..count-1] (every key a known,
 * unrepeated scalar) and give each name's key and value
 * nodes (NULL when absent). */
int scene_map(scene_ctx *c, yaml_node_t *n, const char *const *names, size_t count,
              yaml_node_t **keys, yaml_node_t **vals);
/* Pair i of a map node (key and value). */
int scene_pair(scene_ctx *c, yaml_node_t *map, size_t i, yaml_node_t **key, yaml_node_t **val);

/* Typed readers of a value node; each reports wrong type or range itself. */
int scene_number(scene_ctx *c, yaml_node_t *n, double *out);
int scene_integer(scene_ctx *c, yaml_node_t *n, long lo, long hi, long *out);
int scene_string(scene_ctx *c, yaml_node_t *n, const char **out);
/* A list of exactly count numbers. */
int scene_numbers(scene_ctx *c, yaml_node_t *n, size_t count, double *out);
/* One of words[0..count-1]; *out its index. what names them in the error. */
int scene_word(scene_ctx *c, yaml_node_t *n, const char *const *words, size_t count,
               const char *what, int *out);
/* n must be a list (of at least min items); *len its length. */
int scene_list(scene_ctx *c, yaml_node_t *n, size_t min, size_t *len);
yaml_node_t *scene_item(scene_ctx *c, yaml_node_t *list, size_t i);

/* A number > 0; a number >= 0 (a weight); [lo, hi] with 0 <= lo <= hi. */
int scene_positive(scene_ctx *c, yaml_node_t *n, double *out);
int scene_weight(scene_ctx *c, yaml_node_t *n, double *out);
int scene_range(scene_ctx *c, yaml_node_t *n, double out[2]);

/* The path in val resolved against the scene's directory into *out
 * (kiri_malloc'd). must_exist: it must be a readable file, else KIRI_ERR_IO
 * at key. */
int scene_resolve(scene_ctx *c, yaml_node_t *key, yaml_node_t *val, int must_exist, char **out);

/* The sections read by their own files: meshes (scene_mesh.c; single: a
 * lone mesh: map), constraints and steps (scene_sets.c). */
int scene_read_meshes(scene_ctx *c, yaml_node_t *val, int single);
int scene_read_constraints(scene_ctx *c, yaml_node_t *val);
int scene_read_steps(scene_ctx *c, yaml_node_t *val);
void scene_mesh_free(scene_mesh *m);
void scene_constraint_free(scene_constraint *k);
void scene_step_free(scene_step *s);

/* A kiri_malloc'd copy; NULL (NOMEM reported) when memory runs out. */
char *scene_strdup(scene_ctx *c, const char *s);

/* Selectors (scene_select.c). The index of the mesh called name, or
 * (size_t)-1. */
size_t scene_mesh_index(const scene_desc *d, const char *name);
int scene_sel_parse(scene_ctx *c, yaml_node_t *n, int depth, scene_sel *out);
void scene_sel_free(scene_sel *s);

#endif
