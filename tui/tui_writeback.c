/* tui_writeback.c - `w`: the tuned weights, ranges and handle moves
 * written back into the scene file as a person would edit it: only the
 * changed scalars rewritten in place (every comment, blank line and
 * indentation kept), a missing key added to its constraint's map. The
 * result is read back before it replaces the file (atomically). */
#include "tui/tui_int.h"

#include "base/atomic.h"
#include "scene/scene.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Byte offset of 1-based line and column (libyaml counts characters). */
static long offset_of(const char *t, long line, long column)
{
    long i = 0;
    for (long l = 1; l < line; l++) {
        while (t[i] && t[i] != '\n')
            i++;
        if (!t[i])
            return -1;
        i++;
    }
    for (long c = 1; c < column; c++) {
        if (!t[i] || t[i] == '\n')
            return -1;
        i++;
        while (((unsigned char)t[i] & 0xc0) == 0x80) /* the rest of a UTF-8 character */
            i++;
    }
    return i;
}

static int replace(char **text, size_t a, size_t b, const char *with)
{
    size_t len = strlen(*text), wl = strlen(with);
    char *n = malloc(len - (b - a) + wl + 1);
    if (!n)
        return -2;
    memcpy(n, *text, a);
    memcpy(n + a, with, wl);
    memcpy(n + a + wl, *text + b, len - b + 1);
    free(*text);
    *text = n;
    return 0;
}

static size_t skip_quoted(const char *t, size_t i)
{
    char q = t[i++];
    while (t[i] && t[i] != q) {
        if (q == '"' && t[i] == '\\' && t[i + 1])
            i++;
        i++;
    }
    return t[i] ? i + 1 : i;
}

/* The end of the bracketed value at i ('[' or '{'), past its closing one. */
static size_t skip_brackets(const char *t, size_t i)
{
    int depth = 0;
    while (t[i]) {
        char ch = t[i];
        if (ch == '"' || ch == '\'') {
            i = skip_quoted(t, i);
            continue;
        }
        if (ch == '#' && i > 0 && isspace((unsigned char)t[i - 1])) {
            while (t[i] && t[i] != '\n')
                i++;
            continue;
        }
        if (ch == '[' || ch == '{')
            depth++;
        else if ((ch == ']' || ch == '}') && --depth == 0)
            return i + 1;
        i++;
    }
    return i;
}

/* The end of a value at i: bracketed, quoted, or plain up to stop
 * characters, a comment or the line's end (trailing blanks left out). */
static size_t value_end(const char *t, size_t i, const char *stops)
{
    if (t[i] == '[' || t[i] == '{')
        return skip_brackets(t, i);
    if (t[i] == '"' || t[i] == '\'')
        return skip_quoted(t, i);
    size_t j = i;
    while (t[j] && t[j] != '\n' && !strchr(stops, t[j]) &&
           !(t[j] == '#' && j > i && isspace((unsigned char)t[j - 1])))
        j++;
    while (j > i && (t[j - 1] == ' ' || t[j - 1] == '\t'))
        j--;
    return j;
}

/* A plain key at i ending in ':' (then a blank, a line end or the end):
 * whether it is key; *after set past the ':'. */
static int key_at(const char *t, size_t i, const char *key, size_t *after)
{
    size_t k = strlen(key);
    if (strncmp(t + i, key, k))
        return 0;
    size_t j = i + k;
    while (t[j] == ' ')
        j++;
    if (t[j] != ':' || !(t[j + 1] == ' ' || t[j + 1] == '\n' || t[j + 1] == 0 || t[j + 1] == '\t'))
        return 0;
    *after = j + 1;
    return 1;
}

static int flow_set(char **text, size_t off, const char *key, const char *value)
{
    const char *t = *text;
    size_t i = off + 1, close = 0, after;
    int depth = 1, expect_key = 1;
    while (t[i] && depth > 0) {
        char ch = t[i];
        if (ch == '#' && isspace((unsigned char)t[i - 1])) {
            while (t[i] && t[i] != '\n')
                i++;
            continue;
        }
        if (ch == '"' || ch == '\'') {
            i = skip_quoted(t, i);
            expect_key = 0;
            continue;
        }
        if (ch == '{' || ch == '[') {
            depth++, expect_key = 0;
        } else if (ch == '}' || ch == ']') {
            if (--depth == 0)
                close = i;
        } else if (ch == ',' && depth == 1) {
            expect_key = 1;
        } else if (!isspace((unsigned char)ch) && depth == 1 && expect_key) {
            expect_key = 0;
            if (key_at(t, i, key, &after)) {
                while (t[after] == ' ' || t[after] == '\t' || t[after] == '\n')
                    after++;
                size_t end = value_end(t, after, ",}]");
                return replace(text, after, end, value);
            }
        }
        i++;
    }
    if (depth)
        return -1;
    size_t j = close;
    while (j > off + 1 && isspace((unsigned char)t[j - 1]))
        j--;
    char add[256];
    snprintf(add, sizeof add, "%s%s: %s", j > off + 1 ? ", " : "", key, value);
    int rc = replace(text, j, j, add);
    return rc ? rc : 1;
}

static size_t line_end(const char *t, size_t i)
{
    while (t[i] && t[i] != '\n')
        i++;
    return i;
}

static int block_set(char **text, size_t off, const char *key, const char *value)
{
    const char *t = *text;
    size_t ls = off;
    while (ls > 0 && t[ls - 1] != '\n')
        ls--;
    size_t c = off - ls, i = ls, last = line_end(t, off), after;
    int first = 1;
    while (t[i]) {
        size_t le = line_end(t, i), k;
        if (first) {
            k = off;
        } else {
            size_t ind = 0;
            while (t[i + ind] == ' ')
                ind++;
            char ch = t[i + ind];
            if (ch == '\n' || ch == 0 || ch == '#') /* blank or a comment */
                goto next;
            if (ind < c || (ind == 0 && (!strncmp(t + i, "---", 3) || !strncmp(t + i, "...", 3))))
                break;
            last = le;
            if (ind > c || ch == '-') /* inside a value */
                goto next;
            k = i + ind;
        }
        if (key_at(t, k, key, &after)) {
            while (t[after] == ' ' || t[after] == '\t')
                after++;
            if (t[after] == '\n' || t[after] == 0 || t[after] == '#')
                return -1; /* a block value: not a scalar to rewrite */
            return replace(text, after, value_end(t, after, ""), value);
        }
    next:
        first = 0;
        if (!t[le])
            break;
        i = le + 1;
    }
    char add[320];
    snprintf(add, sizeof add, "\n%*s%s: %s", (int)c, "", key, value);
    int rc = replace(text, last, last, add);
    return rc ? rc : 1;
}

int tui_yaml_set(char **text, long line, long column, const char *key, const char *value)
{
    long off = offset_of(*text, line, column);
    if (off < 0)
        return -1;
    if ((*text)[off] == '{')
        return flow_set(text, (size_t)off, key, value);
    if ((*text)[off] == '[' || (*text)[off] == '-' || isspace((unsigned char)(*text)[off]))
        return -1;
    return block_set(text, (size_t)off, key, value);
}

/* ---- the write-back ---------------------------------------------------------- */

static char *read_all(const char *path, size_t *len, kiri_error *err)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t n = 0, cap = 0;
    if (!f) {
        kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot read the scene file");
        return NULL;
    }
    for (;;) {
        if (n + 4096 + 1 > cap) {
            char *b = realloc(buf, cap = 2 * cap + 8192);
            if (!b) {
                free(buf), fclose(f);
                kiri_fail(err, KIRI_ERR_NOMEM, "out of memory reading %s", path);
                return NULL;
            }
            buf = b;
        }
        size_t r = fread(buf + n, 1, 4096, f);
        n += r;
        if (r < 4096)
            break;
    }
    fclose(f);
    buf[n] = 0;
    *len = n;
    return buf;
}

static int write_text(FILE *f, const char *name, void *data, kiri_error *err)
{
    const char *t = data;
    if (fputs(t, f) < 0)
        return kiri_error_set(err, KIRI_ERR_IO, name, 0, 0, "cannot write");
    return KIRI_OK;
}

struct edit {
    long line, column;
    size_t set;
    unsigned what;
    int ci; /* index into the file's constraints */
};

static int by_line_desc(const void *a, const void *b)
{
    const struct edit *x = a, *y = b;
    if (x->line != y->line)
        return x->line < y->line ? 1 : -1;
    return (x->column < y->column) - (x->column > y->column);
}

static int differ(double a, double b)
{
    char x[40], y[40];
    snprintf(x, sizeof x, "%.6g", a);
    snprintf(y, sizeof y, "%.6g", b);
    return strcmp(x, y) != 0;
}

int tui_write_back(const char *path, const pipeline *p, char (*names)[TUI_NAME], const unsigned *what,
                   size_t n, size_t *changed, kiri_error *err)
{
    size_t len = 0;
    scene_desc *d0 = NULL, *d1 = NULL;
    struct edit *ed = NULL;
    size_t ne = 0;
    int st = KIRI_OK;
    *changed = 0;
    char *text = read_all(path, &len, err);
    if (!text)
        return err ? err->status : KIRI_ERR_IO;
    if (strlen(text) != len) {
        st = kiri_error_set(err, KIRI_ERR_PARSE, path, 0, 0, "the scene file holds a NUL byte");
        goto out;
    }
    if ((st = scene_load_string(text, len, path, &d0, err)))
        goto out;
    if (!(ed = calloc(pipe_nsets(p) + 1, sizeof *ed))) {
        st = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
        goto out;
    }
    for (size_t i = 0; i < pipe_nsets(p); i++) {
        const pipe_set_info *si = pipe_set_at(p, i);
        unsigned w = 0;
        for (size_t k = 0; k < n; k++)
            if (!strcmp(names[k], si->name))
                w = what[k];
        if (!w || si->scene_index < 0)
            continue;
        int ci = -1;
        for (size_t k = 0; k < d0->nconstraints; k++)
            if (!strcmp(d0->constraints[k].name, si->name))
                ci = (int)k;
        if (ci < 0)
            continue;
        ed[ne++] = (struct edit){d0->constraints[ci].loc.line, d0->constraints[ci].loc.column, i, w, ci};
    }
    qsort(ed, ne, sizeof *ed, by_line_desc);
    for (size_t k = 0; k < ne; k++) {
        const pipe_set_info *si = pipe_set_at(p, ed[k].set);
        const scene_constraint *c = &d0->constraints[ed[k].ci];
        const char *keys[3] = {NULL, NULL, NULL};
        char vals[3][128];
        if ((ed[k].what & 1) && differ(si->weight, c->weight)) {
            keys[0] = "weight";
            snprintf(vals[0], sizeof vals[0], "%.6g", si->weight);
        }
        if ((ed[k].what & 2) && scene_ctype_has_range(c->type) &&
            (differ(si->lo, c->range[0]) || differ(si->hi, c->range[1]))) {
            keys[1] = "range";
            snprintf(vals[1], sizeof vals[1], "[%.6g, %.6g]", si->lo, si->hi);
        }
        if ((ed[k].what & 4) && c->type == SCENE_C_HANDLE) {
            const double *old = c->has_to ? c->to : c->move;
            if (differ(si->move[0], old[0]) || differ(si->move[1], old[1]) || differ(si->move[2], old[2])) {
                keys[2] = c->has_to ? "to" : "move";
                snprintf(vals[2], sizeof vals[2], "[%.6g, %.6g, %.6g]", si->move[0] + 0.0, si->move[1] + 0.0,
                         si->move[2] + 0.0);
            }
        }
        for (int j = 0; j < 3; j++) {
            if (!keys[j])
                continue;
            int rc = tui_yaml_set(&text, ed[k].line, ed[k].column, keys[j], vals[j]);
            if (rc == -2) {
                st = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
                goto out;
            }
            if (rc < 0) {
                st = kiri_error_set(err, KIRI_ERR_PARSE, path, ed[k].line, ed[k].column,
                                    "constraints[%d]: cannot rewrite its %s in place", ed[k].ci, keys[j]);
                goto out;
            }
            (*changed)++;
        }
    }
    if (!*changed)
        goto out;
    /* what was written must read back as the values shown */
    if ((st = scene_load_string(text, strlen(text), path, &d1, err)))
        goto out;
    for (size_t k = 0; k < ne; k++) {
        const pipe_set_info *si = pipe_set_at(p, ed[k].set);
        const scene_constraint *c = &d1->constraints[ed[k].ci];
        if (((ed[k].what & 1) && differ(si->weight, c->weight)) ||
            ((ed[k].what & 2) && scene_ctype_has_range(c->type) &&
             (differ(si->lo, c->range[0]) || differ(si->hi, c->range[1])))) {
            st = kiri_error_set(err, KIRI_ERR_PARSE, path, c->loc.line, c->loc.column,
                                "constraints[%d]: the rewritten values do not read back", ed[k].ci);
            goto out;
        }
    }
    st = kiri_write_atomic(path, write_text, text, err);
out:
    if (st)
        *changed = 0;
    scene_free(&d0);
    scene_free(&d1);
    free(ed);
    free(text);
    return st;
}
