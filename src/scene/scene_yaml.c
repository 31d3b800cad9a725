/* scene_yaml.c - the scene loader's view of a libyaml document: nodes with key
 * paths and marks, typed values that report what is wrong, did-you-mean. */
#include "scene/scene_int.h"

#include "base/alloc.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

size_t scene_path_key(scene_ctx *c, const char *key)
{
    size_t mark = c->pathlen;
    int n = snprintf(c->path + c->pathlen, sizeof c->path - c->pathlen, "%s%s",
                     c->pathlen ? "." : "", key);
    if (n > 0)
        c->pathlen += (size_t)n < sizeof c->path - c->pathlen ? (size_t)n
                                                               : sizeof c->path - 1 - c->pathlen;
    return mark;
}

size_t scene_path_index(scene_ctx *c, size_t i)
{
    size_t mark = c->pathlen;
    int n = snprintf(c->path + c->pathlen, sizeof c->path - c->pathlen, "[%zu]", i);
    if (n > 0)
        c->pathlen += (size_t)n < sizeof c->path - c->pathlen ? (size_t)n
                                                               : sizeof c->path - 1 - c->pathlen;
    return mark;
}

void scene_path_pop(scene_ctx *c, size_t mark)
{
    c->pathlen = mark;
    c->path[mark] = '\0';
}

scene_loc scene_loc_of(const yaml_node_t *n)
{
    scene_loc l = {1, 1};
    if (n) {
        l.line = (long)n->start_mark.line + 1;
        l.column = (long)n->start_mark.column + 1;
    }
    return l;
}

int scene_fail(scene_ctx *c, const yaml_node_t *n, kiri_status st, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    scene_loc l = scene_loc_of(n);
    if (c->pathlen)
        return kiri_error_set(c->err, st, c->name, l.line, l.column, "%s: %s", c->path, msg);
    return kiri_error_set(c->err, st, c->name, l.line, l.column, "%s", msg);
}

yaml_node_t *scene_node(scene_ctx *c, int id)
{
    yaml_node_t *n = yaml_document_get_node(c->doc, id);
    if (++c->visits > c->budget) {
        scene_fail(c, n, KIRI_ERR_RANGE, "the scene expands to more than %zu nodes (aliases?)",
                   c->budget);
        return NULL;
    }
    return n;
}

const char *scene_scalar(const yaml_node_t *n)
{
    return n && n->type == YAML_SCALAR_NODE ? (const char *)n->data.scalar.value : NULL;
}

void scene_describe(const yaml_node_t *n, char *buf, size_t size)
{
    const char *s = scene_scalar(n);
    if (!n)
        snprintf(buf, size, "nothing");
    else if (n->type == YAML_SEQUENCE_NODE)
        snprintf(buf, size, "a list");
    else if (n->type == YAML_MAPPING_NODE)
        snprintf(buf, size, "a map");
    else if (!s[0] && n->data.scalar.style == YAML_PLAIN_SCALAR_STYLE)
        snprintf(buf, size, "nothing");
    else if (strlen(s) > 40)
        snprintf(buf, size, "'%.40s...'", s);
    else
        snprintf(buf, size, "'%s'", s);
}

/* Edit distance with adjacent transpositions (optimal string alignment),
 * case-insensitive; words longer than 63 letters are never near. */
static size_t edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > 63 || lb > 63)
        return 99;
    size_t d[64][64];
    for (size_t i = 0; i <= la; i++)
        d[i][0] = i;
    for (size_t j = 0; j <= lb; j++)
        d[0][j] = j;
    for (size_t i = 1; i <= la; i++)
        for (size_t j = 1; j <= lb; j++) {
            int ca = a[i - 1] | 0x20, cb = b[j - 1] | 0x20;
            size_t best = d[i - 1][j - 1] + (ca != cb);
            if (d[i - 1][j] + 1 < best)
                best = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < best)
                best = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && ca == (b[j - 2] | 0x20) && (a[i - 2] | 0x20) == cb &&
                d[i - 2][j - 2] + 1 < best)
                best = d[i - 2][j - 2] + 1;
            d[i][j] = best;
        }
    return d[la][lb];
}

const char *scene_name_in_array(const void *list, size_t i)
{
    return ((const char *const *)list)[i];
}

const char *scene_suggest(const char *word, scene_name_fn name, const void *list, size_t n)
{
    const char *best = NULL;
    size_t bestd = 3, len = strlen(word);
    for (size_t i = 0; i < n; i++) {
        const char *cand = name(list, i);
        size_t d = edit_distance(word, cand);
        if (d < bestd && d < len) {
            best = cand;
            bestd = d;
        }
    }
    if (best || len < 2)
        return best;
    for (size_t i = 0; i < n; i++) {
        const char *cand = name(list, i);
        if (!strncmp(word, cand, len))
            return cand;
    }
    return NULL;
}

void scene_suggest_text(const char *word, scene_name_fn name, const void *list, size_t n,
                        char *buf, size_t size)
{
    const char *s = scene_suggest(word, name, list, n);
    if (s)
        snprintf(buf, size, " (did you mean '%s'?)", s);
    else if (size)
        buf[0] = '\0';
}

int scene_pair(scene_ctx *c, yaml_node_t *map, size_t i, yaml_node_t **key, yaml_node_t **val)
{
    yaml_node_pair_t *p = map->data.mapping.pairs.start + i;
    *key = scene_node(c, p->key);
    if (!*key)
        return c->err->status;
    *val = scene_node(c, p->value);
    if (!*val)
        return c->err->status;
    if ((*key)->type != YAML_SCALAR_NODE) {
        char got[64];
        scene_describe(*key, got, sizeof got);
        return scene_fail(c, *key, KIRI_ERR_PARSE, "a key must be a word, got %s", got);
    }
    return KIRI_OK;
}

int scene_map(scene_ctx *c, yaml_node_t *n, const char *const *names, size_t count,
              yaml_node_t **keys, yaml_node_t **vals)
{
    for (size_t k = 0; k < count; k++)
        keys[k] = vals[k] = NULL;
    if (n->type != YAML_MAPPING_NODE) {
        char got[64];
        scene_describe(n, got, sizeof got);
        return scene_fail(c, n, KIRI_ERR_PARSE, "expected a map, got %s", got);
    }
    size_t np = (size_t)(n->data.mapping.pairs.top - n->data.mapping.pairs.start);
    for (size_t i = 0; i < np; i++) {
        yaml_node_t *key, *val;
        int st = scene_pair(c, n, i, &key, &val);
        if (st)
            return st;
        const char *s = scene_scalar(key);
        size_t k = 0;
        while (k < count && strcmp(s, names[k]))
            k++;
        if (k == count) {
            char hint[96];
            scene_suggest_text(s, scene_name_in_array, names, count, hint, sizeof hint);
            return scene_fail(c, key, KIRI_ERR_PARSE, "unknown key '%s'%s", s, hint);
        }
        if (keys[k])
            return scene_fail(c, key, KIRI_ERR_PARSE, "duplicate key '%s' (first at line %ld)", s,
                              scene_loc_of(keys[k]).line);
        keys[k] = key;
        vals[k] = val;
    }
    return KIRI_OK;
}

static int expected(scene_ctx *c, yaml_node_t *n, const char *what)
{
    char got[64];
    scene_describe(n, got, sizeof got);
    return scene_fail(c, n, KIRI_ERR_PARSE, "expected %s, got %s", what, got);
}

int scene_number(scene_ctx *c, yaml_node_t *n, double *out)
{
    const char *s = scene_scalar(n);
    if (!s || !s[0] || n->data.scalar.style != YAML_PLAIN_SCALAR_STYLE)
        return expected(c, n, "a number");
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || !isfinite(v))
        return expected(c, n, "a number");
    *out = v;
    return KIRI_OK;
}

int scene_integer(scene_ctx *c, yaml_node_t *n, long lo, long hi, long *out)
{
    double v;
    int st = scene_number(c, n, &v);
    if (st)
        return st;
    if (v != floor(v) || fabs(v) > 1e15)
        return expected(c, n, "a whole number");
    if (v < (double)lo)
        return scene_fail(c, n, KIRI_ERR_RANGE, "must be at least %ld, got %s", lo, scene_scalar(n));
    if (v > (double)hi)
        return scene_fail(c, n, KIRI_ERR_RANGE, "must be at most %ld, got %s", hi, scene_scalar(n));
    *out = (long)v;
    return KIRI_OK;
}

int scene_string(scene_ctx *c, yaml_node_t *n, const char **out)
{
    const char *s = scene_scalar(n);
    if (!s || !s[0])
        return expected(c, n, "text");
    if (strlen(s) != n->data.scalar.length)
        return scene_fail(c, n, KIRI_ERR_PARSE, "text holds a NUL character");
    *out = s;
    return KIRI_OK;
}

int scene_list(scene_ctx *c, yaml_node_t *n, size_t min, size_t *len)
{
    if (n->type != YAML_SEQUENCE_NODE)
        return expected(c, n, "a list");
    *len = (size_t)(n->data.sequence.items.top - n->data.sequence.items.start);
    if (*len < min)
        return scene_fail(c, n, KIRI_ERR_RANGE, "expected at least %zu item%s, got %zu", min,
                          min == 1 ? "" : "s", *len);
    return KIRI_OK;
}

yaml_node_t *scene_item(scene_ctx *c, yaml_node_t *list, size_t i)
{
    return scene_node(c, list->data.sequence.items.start[i]);
}

int scene_numbers(scene_ctx *c, yaml_node_t *n, size_t count, double *out)
{
    if (n->type != YAML_SEQUENCE_NODE) {
        char what[32];
        snprintf(what, sizeof what, "a list of %zu numbers", count);
        return expected(c, n, what);
    }
    size_t len = (size_t)(n->data.sequence.items.top - n->data.sequence.items.start);
    if (len != count)
        return scene_fail(c, n, KIRI_ERR_PARSE, "expected %zu numbers, got %zu", count, len);
    for (size_t i = 0; i < count; i++) {
        yaml_node_t *it = scene_item(c, n, i);
        if (!it)
            return c->err->status;
        size_t mark = scene_path_index(c, i);
        int st = scene_number(c, it, &out[i]);
        if (st)
            return st;
        scene_path_pop(c, mark);
    }
    return KIRI_OK;
}

int scene_word(scene_ctx *c, yaml_node_t *n, const char *const *words, size_t count,
               const char *what, int *out)
{
    const char *s = scene_scalar(n);
    if (!s || !s[0]) {
        char exp[64];
        snprintf(exp, sizeof exp, "a%s %s", strchr("aeiou", what[0]) ? "n" : "", what);
        return expected(c, n, exp);
    }
    for (size_t k = 0; k < count; k++)
        if (!strcmp(s, words[k])) {
            *out = (int)k;
            return KIRI_OK;
        }
    char hint[200];
    scene_suggest_text(s, scene_name_in_array, words, count, hint, sizeof hint);
    if (!hint[0]) {
        size_t at = (size_t)snprintf(hint, sizeof hint, " (one of");
        for (size_t k = 0; k < count && at < sizeof hint; k++)
            at += (size_t)snprintf(hint + at, sizeof hint - at, "%s %s", k ? "," : ":", words[k]);
        if (at < sizeof hint)
            snprintf(hint + at, sizeof hint - at, ")");
    }
    return scene_fail(c, n, KIRI_ERR_PARSE, "unknown %s '%s'%s", what, s, hint);
}

char *scene_strdup(scene_ctx *c, const char *s)
{
    char *p = kiri_strdup(s);
    if (!p)
        kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    return p;
}

int scene_positive(scene_ctx *c, yaml_node_t *n, double *out)
{
    int st = scene_number(c, n, out);
    if (!st && !(*out > 0))
        st = scene_fail(c, n, KIRI_ERR_RANGE, "must be > 0, got %s", scene_scalar(n));
    return st;
}

int scene_weight(scene_ctx *c, yaml_node_t *n, double *out)
{
    int st = scene_number(c, n, out);
    if (!st && *out < 0)
        st = scene_fail(c, n, KIRI_ERR_RANGE, "a weight must be >= 0, got %s", scene_scalar(n));
    return st;
}

int scene_range(scene_ctx *c, yaml_node_t *n, double out[2])
{
    int st = scene_numbers(c, n, 2, out);
    if (st)
        return st;
    if (out[0] < 0)
        return scene_fail(c, n, KIRI_ERR_RANGE, "[lo, hi] needs lo >= 0, got lo %g", out[0]);
    if (out[0] > out[1])
        return scene_fail(c, n, KIRI_ERR_RANGE, "[lo, hi] needs lo <= hi, got [%g, %g]", out[0],
                          out[1]);
    return KIRI_OK;
}

int scene_resolve(scene_ctx *c, yaml_node_t *key, yaml_node_t *val, int must_exist, char **out)
{
    const char *s;
    int st = scene_string(c, val, &s);
    if (st)
        return st;
    size_t pre = s[0] == '/' ? 0 : c->dirlen, len = strlen(s);
    char *p = kiri_malloc(pre + len + 1);
    if (!p)
        return kiri_fail(c->err, KIRI_ERR_NOMEM, "out of memory");
    memcpy(p, c->name, pre);
    memcpy(p + pre, s, len + 1);
    if (must_exist) {
        struct stat sb;
        if (stat(p, &sb) || access(p, R_OK)) {
            st = scene_fail(c, key, KIRI_ERR_IO, "cannot read '%s': %s", p, strerror(errno));
            kiri_free(p);
            return st;
        }
        if (!S_ISREG(sb.st_mode)) {
            st = scene_fail(c, key, KIRI_ERR_IO, "'%s' is not a file", p);
            kiri_free(p);
            return st;
        }
    }
    *out = p;
    return KIRI_OK;
}
