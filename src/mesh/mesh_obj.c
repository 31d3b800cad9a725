/* mesh_obj.c - Wavefront OBJ reader (any bytes in, a mesh or file:line error out)
 * and writer (atomic through base/atomic.h: temporary file, fsync, rename). */
#include "mesh/mesh_obj.h"

#include "base/alloc.h"
#include "base/atomic.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ======================================================================
 * Writing
 * ====================================================================== */

/* %.15g when that reads back to the same double (short numbers stay
 * short: 0.1, 2.5), else %.17g, which always does. Trying %.16g in between
 * would save a digit now and then for another snprintf and strtod on most
 * numbers of a solved sheet: formatting is most of a live export's time. */
static void obj_fmt_double(char *buf, size_t size, double v)
{
    /* Whole numbers (most of a generated grid) the quick way. */
    if (v == 0.0) {
        snprintf(buf, size, signbit(v) ? "-0" : "0");
        return;
    }
    if (fabs(v) < 1e15 && v == (double)(long long)v) {
        snprintf(buf, size, "%lld", (long long)v);
        return;
    }
    snprintf(buf, size, "%.15g", v);
    if (strtod(buf, NULL) != v)
        snprintf(buf, size, "%.17g", v);
}

#define OBJ_CHECK(call)                                                                            \
    do {                                                                                           \
        if ((call) < 0) {                                                                          \
            rc = kiri_error_set(err, KIRI_ERR_IO, name, 0, 0, "cannot write: %s", strerror(errno)); \
            goto out;                                                                              \
        }                                                                                          \
    } while (0)

/* One `# kiri: KEY ...` line per 16 of the count numbers (the file's
 * 1-based vertex numbers). -1 when a write fails (errno says why). */
static int obj_write_kiri_list(FILE *f, const char *key, const uint32_t *num, size_t count)
{
    for (size_t i = 0; i < count; i += 16) {
        if (fprintf(f, "# kiri: %s", key) < 0)
            return -1;
        for (size_t k = i; k < count && k < i + 16; k++)
            if (fprintf(f, " %u", num[k]) < 0)
                return -1;
        if (fputc('\n', f) == EOF)
            return -1;
    }
    return 0;
}

/* The `# kiri:` block (mesh_obj.h): fixed and handle vertices, crease edges
 * as vertex pairs, numbered by vmap; nothing when no flag is set.
 * 0 done, -1 a write failed (errno), 1 out of memory. */
static int obj_write_kiri_block(const mesh *m, FILE *f, const uint32_t *vmap)
{
    size_t nfix = 0, nhan = 0, ncr = 0, ne = mesh_edge_slots(m);
    for (size_t v = 0; v < m->nv; v++)
        if (vmap[v] != MESH_NONE) {
            nfix += (m->vflags[v] & MESH_VF_FIXED) != 0;
            nhan += (m->vflags[v] & MESH_VF_HANDLE) != 0;
        }
    for (size_t e = 0; e < ne; e++)
        ncr += !mesh_edge_deleted(m, (uint32_t)e) && (m->eflags[e] & MESH_EF_CREASE);
    if (!nfix && !nhan && !ncr)
        return 0;
    size_t most = nfix > nhan ? nfix : nhan;
    most = most > 2 * ncr ? most : 2 * ncr;
    uint32_t *num = kiri_malloc(most * sizeof *num);
    if (!num)
        return 1;
    int rc = 0;
    for (int kind = 0; kind < 3 && !rc; kind++) {
        size_t n = 0;
        if (kind < 2) {
            uint32_t bit = kind == 0 ? MESH_VF_FIXED : MESH_VF_HANDLE;
            for (size_t v = 0; v < m->nv; v++)
                if (vmap[v] != MESH_NONE && (m->vflags[v] & bit))
                    num[n++] = vmap[v];
        } else {
            for (size_t e = 0; e < ne; e++)
                if (!mesh_edge_deleted(m, (uint32_t)e) && (m->eflags[e] & MESH_EF_CREASE)) {
                    num[n++] = vmap[m->he_to[2 * e + 1]];
                    num[n++] = vmap[m->he_to[2 * e]];
                }
        }
        rc = obj_write_kiri_list(f, kind == 0 ? "fixed" : kind == 1 ? "handle" : "crease", num, n);
    }
    kiri_free(num);
    return rc;
}

int mesh_obj_write_stream(const mesh *m, FILE *f, const char *name, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    uint32_t *vmap = NULL, *comp = NULL, *cmap = NULL, *order = NULL;
    size_t *cstart = NULL;
    size_t ncomp = 0, nlive = 0, nfl = 0;
    char a[40], b[40], c[40];

    vmap = kiri_malloc((m->nv ? m->nv : 1) * sizeof *vmap);
    comp = kiri_malloc((m->nv ? m->nv : 1) * sizeof *comp);
    order = kiri_malloc((m->nf ? m->nf : 1) * sizeof *order);
    if (!vmap || !comp || !order)
        goto nomem;
    for (size_t v = 0; v < m->nv; v++)
        vmap[v] = mesh_vertex_deleted(m, (uint32_t)v) ? MESH_NONE : (uint32_t)(++nlive);
    ncomp = mesh_components(m, comp);
    if (nlive && !ncomp)
        goto nomem;
    /* Number the components in order of their first live face, then sort
     * the faces by component (counting sort, keeping file order inside). */
    cmap = kiri_malloc((ncomp ? ncomp : 1) * sizeof *cmap);
    cstart = kiri_calloc(ncomp + 2, sizeof *cstart);
    if (!cmap || !cstart)
        goto nomem;
    for (size_t i = 0; i < ncomp; i++)
        cmap[i] = MESH_NONE;
    size_t nused = 0;
    for (size_t fi = 0; fi < m->nf; fi++) {
        if (mesh_face_deleted(m, (uint32_t)fi))
            continue;
        uint32_t k = comp[m->he_to[m->fhe[fi]]];
        if (k >= ncomp) {
            rc = kiri_error_set(err, KIRI_ERR_INVALID, name, 0, 0,
                                "face %zu has a vertex outside every component", fi);
            goto out;
        }
        if (cmap[k] == MESH_NONE)
            cmap[k] = (uint32_t)nused++;
        cstart[cmap[k] + 2]++;
        nfl++;
    }
    for (size_t i = 2; i < nused + 2; i++)
        cstart[i] += cstart[i - 1];
    for (size_t fi = 0; fi < m->nf; fi++)
        if (!mesh_face_deleted(m, (uint32_t)fi))
            order[cstart[cmap[comp[m->he_to[m->fhe[fi]]]] + 1]++] = (uint32_t)fi;

    OBJ_CHECK(fprintf(f, "# kiri mesh: %zu vertices, %zu faces, %zu component%s\n", nlive, nfl,
                      ncomp, ncomp == 1 ? "" : "s"));
    for (size_t v = 0; v < m->nv; v++) {
        if (vmap[v] == MESH_NONE)
            continue;
        obj_fmt_double(a, sizeof a, m->x[3 * v]);
        obj_fmt_double(b, sizeof b, m->x[3 * v + 1]);
        obj_fmt_double(c, sizeof c, m->x[3 * v + 2]);
        OBJ_CHECK(fprintf(f, "v %s %s %s\n", a, b, c));
    }
    for (size_t v = 0; v < m->nv; v++) {
        if (vmap[v] == MESH_NONE)
            continue;
        obj_fmt_double(a, sizeof a, m->rest[2 * v]);
        obj_fmt_double(b, sizeof b, m->rest[2 * v + 1]);
        OBJ_CHECK(fprintf(f, "vt %s %s\n", a, b));
    }
    for (size_t k = 0; k < nused; k++) {
        OBJ_CHECK(fprintf(f, "o component_%zu\n", k));
        for (size_t i = cstart[k]; i < cstart[k + 1]; i++) {
            uint32_t fi = order[i];
            OBJ_CHECK(fputc('f', f) == EOF ? -1 : 0);
            MESH_FOR_FACE_HE(m, fi, h)
            {
                uint32_t v = vmap[mesh_he_from(m, h)];
                OBJ_CHECK(fprintf(f, " %u/%u", v, v));
            }
            OBJ_CHECK(fputc('\n', f) == EOF ? -1 : 0);
        }
    }
    int brc = obj_write_kiri_block(m, f, vmap);
    if (brc > 0)
        goto nomem;
    OBJ_CHECK(brc);
    OBJ_CHECK(fflush(f) == EOF ? -1 : 0);
    if (ferror(f))
        rc = kiri_error_set(err, KIRI_ERR_IO, name, 0, 0, "cannot write");
    goto out;
nomem:
    rc = kiri_error_set(err, KIRI_ERR_NOMEM, name, 0, 0, "out of memory writing OBJ");
out:
    kiri_free(vmap);
    kiri_free(comp);
    kiri_free(cmap);
    kiri_free(cstart);
    kiri_free(order);
    return rc;
}

/* kiri_write_atomic's callback: the mesh is the data. */
static int obj_write_cb(FILE *f, const char *name, void *data, kiri_error *err)
{
    return mesh_obj_write_stream(data, f, name, err);
}

int mesh_obj_write(const mesh *m, const char *path, kiri_error *err)
{
    return kiri_write_atomic(path, obj_write_cb, (void *)m, err);
}

/* ======================================================================
 * Reading
 * ====================================================================== */

/* One vertex (fixed, handle) or edge (crease: a to b) of a `# kiri:` line,
 * as written (1-based). */
enum { OBJ_MARK_FIXED, OBJ_MARK_HANDLE, OBJ_MARK_CREASE };
struct obj_mark {
    int64_t a, b;
    long line;
    int kind;
};

typedef struct obj_reader {
    const char *name;
    long line;
    double *v;   /* 3 per vertex */
    double *vt;  /* 2 per texture point */
    size_t nv, cap_v, nvt, cap_vt, nvn;
    size_t *fs;  /* face starts, nf + 1 */
    long *fline; /* line of each face */
    size_t nf, cap_fs, cap_fl;
    uint32_t *fv, *ft; /* vertex and texture point of each corner (ft MESH_NONE: none) */
    size_t nc, cap_fv, cap_ft;
    int64_t *raw; /* per corner while reading: the vertex index as written, resolved at the end */
    int64_t *rawt;
    size_t cap_raw, cap_rawt;
    char *buf; /* the current line, NUL-terminated */
    size_t cap_buf;
    char **tok; /* its tokens */
    size_t cap_tok;
    size_t ignored;
    struct obj_mark *marks; /* the `# kiri:` block, checked and applied at the end */
    size_t nmarks, cap_marks;
    long unknown_line; /* the first line with a keyword OBJ does not know (0: none) */
    char unknown[48];  /* that keyword, shown */
    kiri_error *err;
} obj_reader;

static int obj_err(obj_reader *r, int status, const char *fmt, const char *arg)
{
    /* every message has at most one %s argument */
    char msg[400];
    snprintf(msg, sizeof msg, fmt, arg ? arg : "");
    return kiri_error_set(r->err, status, r->name, r->line, 0, "%s", msg);
}

static int obj_nomem(obj_reader *r)
{
    return kiri_error_set(r->err, KIRI_ERR_NOMEM, r->name, r->line, 0, "out of memory reading OBJ");
}

static int obj_is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/* Split r->buf into tokens in place, into r->tok. Returns the count, or
 * (size_t)-1 when memory runs out. */
static size_t obj_tokens(obj_reader *r)
{
    size_t n = 0;
    char *s = r->buf;
    while (*s) {
        while (obj_is_space(*s))
            s++;
        if (!*s)
            break;
        if (kiri_grow((void **)&r->tok, &r->cap_tok, n + 1, sizeof *r->tok))
            return (size_t)-1;
        r->tok[n++] = s;
        while (*s && !obj_is_space(*s))
            s++;
        if (*s)
            *s++ = '\0';
    }
    return n;
}

/* Parse a whole token as a finite double. */
static int obj_number(obj_reader *r, const char *tok, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(tok, &end);
    if (end == tok || *end) {
        char shown[40];
        snprintf(shown, sizeof shown, "%.32s%s", tok, strlen(tok) > 32 ? "..." : "");
        return obj_err(r, KIRI_ERR_PARSE, "malformed number '%s'", shown);
    }
    if (!isfinite(d))
        return obj_err(r, KIRI_ERR_NUMERIC, "coordinate '%s' is not a finite number", tok);
    *out = d;
    return KIRI_OK;
}

/* An OBJ index: [+-]digits. Values beyond int64 saturate (they are out of
 * range anyway). Returns 0 on success. */
static int obj_index(const char *s, size_t len, int64_t *out)
{
    size_t i = 0;
    int neg = 0;
    if (i < len && (s[i] == '-' || s[i] == '+'))
        neg = s[i++] == '-';
    if (i == len)
        return -1;
    int64_t v = 0;
    for (; i < len; i++) {
        if (s[i] < '0' || s[i] > '9')
            return -1;
        v = v <= (INT64_MAX - 9) / 10 ? v * 10 + (s[i] - '0') : INT64_MAX;
    }
    *out = neg ? -v : v;
    return 0;
}

static int obj_push_v(obj_reader *r, char **tok, size_t n)
{
    double c[3];
    if (n < 4)
        return obj_err(r, KIRI_ERR_PARSE, "a vertex needs 3 coordinates (x y z)", NULL);
    for (size_t i = 1; i < n; i++) {
        double d;
        int rc = obj_number(r, tok[i], &d);
        if (rc)
            return rc;
        if (i <= 3)
            c[i - 1] = d;
    }
    if (r->nv >= (size_t)MESH_NONE - 1)
        return obj_err(r, KIRI_ERR_RANGE, "too many vertices", NULL);
    if (kiri_grow((void **)&r->v, &r->cap_v, 3 * (r->nv + 1), sizeof *r->v))
        return obj_nomem(r);
    memcpy(&r->v[3 * r->nv], c, sizeof c);
    r->nv++;
    return KIRI_OK;
}

static int obj_push_vt(obj_reader *r, char **tok, size_t n)
{
    double c[2] = {0, 0};
    if (n < 2)
        return obj_err(r, KIRI_ERR_PARSE, "a texture point needs at least 1 coordinate (u [v [w]])",
                       NULL);
    if (n > 4)
        return obj_err(r, KIRI_ERR_PARSE, "a texture point has at most 3 coordinates (u [v [w]])",
                       NULL);
    for (size_t i = 1; i < n; i++) {
        double d;
        int rc = obj_number(r, tok[i], &d);
        if (rc)
            return rc;
        if (i <= 2)
            c[i - 1] = d;
    }
    if (r->nvt >= (size_t)MESH_NONE - 1)
        return obj_err(r, KIRI_ERR_RANGE, "too many texture points", NULL);
    if (kiri_grow((void **)&r->vt, &r->cap_vt, 2 * (r->nvt + 1), sizeof *r->vt))
        return obj_nomem(r);
    memcpy(&r->vt[2 * r->nvt], c, sizeof c);
    r->nvt++;
    return KIRI_OK;
}

/* Resolve a relative index now (against the count so far); keep positive
 * ones as written, to be checked once the whole file is read. */
static int obj_resolve_rel(obj_reader *r, int64_t idx, size_t count, const char *what,
                           int64_t *out)
{
    char msg[160];
    if (idx == 0)
        return obj_err(r, KIRI_ERR_PARSE, "%s index 0 is not valid (OBJ indices start at 1)", what);
    if (idx < 0) {
        if ((uint64_t)(-idx) > count) {
            snprintf(msg, sizeof msg, "%s index %lld out of range (%zu defined so far)", what,
                     (long long)idx, count);
            return obj_err(r, KIRI_ERR_PARSE, "%s", msg);
        }
        *out = (int64_t)count + idx + 1; /* as a positive, 1-based index */
    } else {
        *out = idx;
    }
    return KIRI_OK;
}

static int obj_push_f(obj_reader *r, char **tok, size_t n)
{
    int rc;
    size_t corners = n - 1;
    if (corners < 3) {
        char num[24];
        snprintf(num, sizeof num, "%zu", corners);
        return obj_err(r, KIRI_ERR_PARSE, "a face needs at least 3 vertices (got %s)", num);
    }
    if (r->nf >= (size_t)MESH_NONE - 1 || r->nc + corners >= (size_t)MESH_NONE)
        return obj_err(r, KIRI_ERR_RANGE, "too many faces", NULL);
    size_t need = r->nc + corners;
    if (kiri_grow((void **)&r->raw, &r->cap_raw, need, sizeof *r->raw) ||
        kiri_grow((void **)&r->rawt, &r->cap_rawt, need, sizeof *r->rawt) ||
        kiri_grow((void **)&r->fs, &r->cap_fs, r->nf + 2, sizeof *r->fs) ||
        kiri_grow((void **)&r->fline, &r->cap_fl, r->nf + 1, sizeof *r->fline))
        return obj_nomem(r);
    for (size_t i = 1; i < n; i++) {
        const char *t = tok[i];
        const char *s1 = strchr(t, '/');
        const char *s2 = s1 ? strchr(s1 + 1, '/') : NULL;
        size_t lv = s1 ? (size_t)(s1 - t) : strlen(t);
        int64_t iv, it = 0, in = 0;
        if ((s2 && strchr(s2 + 1, '/')) || obj_index(t, lv, &iv))
            return obj_err(r, KIRI_ERR_PARSE, "malformed face corner '%s'", t);
        if (s1) {
            size_t lt = s2 ? (size_t)(s2 - s1 - 1) : strlen(s1 + 1);
            if (lt && obj_index(s1 + 1, lt, &it))
                return obj_err(r, KIRI_ERR_PARSE, "malformed face corner '%s'", t);
            if (!lt && !s2) /* "3/" */
                return obj_err(r, KIRI_ERR_PARSE, "malformed face corner '%s'", t);
            if (s2 && obj_index(s2 + 1, strlen(s2 + 1), &in))
                return obj_err(r, KIRI_ERR_PARSE, "malformed face corner '%s'", t);
            if (s2 && in == 0)
                return obj_err(r, KIRI_ERR_PARSE, "normal index 0 is not valid (OBJ indices start at 1)",
                               NULL);
        }
        rc = obj_resolve_rel(r, iv, r->nv, "vertex", &r->raw[r->nc]);
        if (rc)
            return rc;
        r->rawt[r->nc] = 0;
        if (s1 && it != 0) {
            rc = obj_resolve_rel(r, it, r->nvt, "texture", &r->rawt[r->nc]);
            if (rc)
                return rc;
        } else if (s1 && s1[1] != '/' && it == 0) {
            return obj_err(r, KIRI_ERR_PARSE, "texture index 0 is not valid (OBJ indices start at 1)",
                           NULL);
        }
        r->nc++;
    }
    if (r->nf == 0)
        r->fs[0] = 0;
    r->fline[r->nf] = r->line;
    r->fs[++r->nf] = r->nc;
    return KIRI_OK;
}

/* "# kiri: KEY N ..." (p at the '#', len to the line's end): one mark per
 * vertex number, or per pair for crease. */
static int obj_kiri_line(obj_reader *r, const char *p, size_t len)
{
    if (kiri_grow((void **)&r->buf, &r->cap_buf, len + 1, 1))
        return obj_nomem(r);
    size_t k = 0;
    for (size_t i = sizeof "# kiri:" - 1; i < len; i++)
        r->buf[k++] = p[i] ? p[i] : '\x01';
    r->buf[k] = '\0';
    size_t n = obj_tokens(r);
    if (n == (size_t)-1)
        return obj_nomem(r);
    char **tok = r->tok;
    int kind = n == 0                        ? -1
               : !strcmp(tok[0], "fixed")  ? OBJ_MARK_FIXED
               : !strcmp(tok[0], "handle") ? OBJ_MARK_HANDLE
               : !strcmp(tok[0], "crease") ? OBJ_MARK_CREASE
                                           : -1;
    if (kind < 0)
        return obj_err(r, KIRI_ERR_PARSE, "'# kiri:' wants fixed, handle or crease, not '%s'",
                       n ? tok[0] : "");
    if (n < 2)
        return obj_err(r, KIRI_ERR_PARSE, "'# kiri: %s' wants vertex numbers", tok[0]);
    if (kind == OBJ_MARK_CREASE && (n - 1) % 2)
        return obj_err(r, KIRI_ERR_PARSE, "%s",
                       "'# kiri: crease' wants pairs of vertex numbers (one pair per edge)");
    size_t step = kind == OBJ_MARK_CREASE ? 2 : 1;
    for (size_t i = 1; i < n; i += step) {
        int64_t a = 0, b = 0;
        for (size_t j = i; j < i + step; j++) {
            int64_t *dst = j == i ? &a : &b;
            if (obj_index(tok[j], strlen(tok[j]), dst) || *dst < 1) {
                char shown[40];
                snprintf(shown, sizeof shown, "%.32s%s", tok[j], strlen(tok[j]) > 32 ? "..." : "");
                return obj_err(r, KIRI_ERR_PARSE,
                               "malformed vertex number '%s' in a '# kiri:' line", shown);
            }
        }
        if (kiri_grow((void **)&r->marks, &r->cap_marks, r->nmarks + 1, sizeof *r->marks))
            return obj_nomem(r);
        r->marks[r->nmarks++] = (struct obj_mark){a, b, r->line, kind};
    }
    return KIRI_OK;
}

/* A keyword no OBJ file has: with a control or non-ASCII byte in it, the
 * file is not an OBJ (an image, an archive) and this line says so; a
 * printable one is remembered, an error at the end if nothing else was read. */
static int obj_unknown_keyword(obj_reader *r, const char *kw)
{
    static const char *const known[] = {"vn", "vp", "o", "g", "s", "usemtl", "mtllib", "l", "p",
                                        "cstype", "deg", "curv", "curv2", "surf", "parm", "trim",
                                        "hole", "scrv", "sp", "end", "con", "mg", "lod", "bevel",
                                        "c_interp", "d_interp", "shadow_obj", "trace_obj"};
    char shown[48];
    size_t k = 0;
    int binary = 0;
    for (const unsigned char *c = (const unsigned char *)kw; *c && k + 5 < sizeof shown; c++) {
        if (*c < 0x20 || *c >= 0x7f) {
            binary = 1;
            k += (size_t)snprintf(shown + k, sizeof shown - k, "\\x%02x", *c);
        } else {
            shown[k++] = (char)*c;
        }
    }
    shown[k] = '\0';
    if (binary)
        return obj_err(r, KIRI_ERR_PARSE, "not an OBJ file: a line starts with '%s'", shown);
    for (size_t i = 0; i < sizeof known / sizeof *known; i++)
        if (!strcmp(kw, known[i]))
            return KIRI_OK;
    if (!r->unknown_line) {
        r->unknown_line = r->line;
        snprintf(r->unknown, sizeof r->unknown, "%s", shown);
    }
    return KIRI_OK;
}

static int obj_line(obj_reader *r, const char *p, size_t len)
{
    size_t lead = 0;
    while (lead < len && obj_is_space(p[lead]))
        lead++;
    if (len - lead >= sizeof "# kiri:" - 1 && !memcmp(p + lead, "# kiri:", sizeof "# kiri:" - 1))
        return obj_kiri_line(r, p + lead, len - lead);

    if (kiri_grow((void **)&r->buf, &r->cap_buf, len + 1, 1))
        return obj_nomem(r);
    size_t k = 0;
    for (size_t i = 0; i < len; i++) {
        char c = p[i];
        if (c == '#')
            break;
        r->buf[k++] = c ? c : '\x01'; /* a NUL byte is just a bad character */
    }
    r->buf[k] = '\0';
    size_t n = obj_tokens(r);
    if (n == (size_t)-1)
        return obj_nomem(r);
    if (n == 0)
        return KIRI_OK;
    char **tok = r->tok;
    int rc = KIRI_OK;
    if (!strcmp(tok[0], "v"))
        rc = obj_push_v(r, tok, n);
    else if (!strcmp(tok[0], "vt"))
        rc = obj_push_vt(r, tok, n);
    else if (!strcmp(tok[0], "f"))
        rc = obj_push_f(r, tok, n);
    else if (!strcmp(tok[0], "vn"))
        r->nvn++, r->ignored++;
    else if (!(rc = obj_unknown_keyword(r, tok[0])))
        r->ignored++; /* o, g, s, usemtl, mtllib, l, p, anything else */
    return rc;
}

static void obj_reader_free(obj_reader *r)
{
    kiri_free(r->v);
    kiri_free(r->vt);
    kiri_free(r->fs);
    kiri_free(r->fline);
    kiri_free(r->fv);
    kiri_free(r->ft);
    kiri_free(r->raw);
    kiri_free(r->rawt);
    kiri_free(r->buf);
    kiri_free(r->tok);
    kiri_free(r->marks);
}

/* One directed edge of a face, for the manifold and orientation checks. */
struct obj_dedge {
    uint32_t lo, hi, from;
    uint32_t face;
};

static int obj_dedge_cmp(const void *pa, const void *pb)
{
    const struct obj_dedge *a = pa, *b = pb;
    if (a->lo != b->lo)
        return a->lo < b->lo ? -1 : 1;
    if (a->hi != b->hi)
        return a->hi < b->hi ? -1 : 1;
    return a->face < b->face ? -1 : a->face > b->face;
}

/* Check what mesh_build would refuse, so the error names the file's line
 * and 1-based vertices. */
static int obj_check_topology(obj_reader *r)
{
    int rc = KIRI_OK;
    uint32_t *stamp = kiri_calloc(r->nv ? r->nv : 1, sizeof *stamp);
    struct obj_dedge *de = kiri_malloc((r->nc ? r->nc : 1) * sizeof *de);
    char msg[200];
    if (!stamp || !de) {
        rc = obj_nomem(r);
        goto out;
    }
    for (size_t f = 0; f < r->nf; f++) {
        for (size_t c = r->fs[f]; c < r->fs[f + 1]; c++) {
            uint32_t v = r->fv[c];
            if (stamp[v] == f + 1) {
                r->line = r->fline[f];
                snprintf(msg, sizeof msg, "face uses vertex %u twice", v + 1);
                rc = obj_err(r, KIRI_ERR_TOPOLOGY, "%s", msg);
                goto out;
            }
            stamp[v] = (uint32_t)(f + 1);
            uint32_t w = r->fv[c + 1 < r->fs[f + 1] ? c + 1 : r->fs[f]];
            de[c].lo = v < w ? v : w;
            de[c].hi = v < w ? w : v;
            de[c].from = v;
            de[c].face = (uint32_t)f;
        }
    }
    qsort(de, r->nc, sizeof *de, obj_dedge_cmp);
    for (size_t i = 0; i < r->nc;) {
        size_t j = i + 1;
        while (j < r->nc && de[j].lo == de[i].lo && de[j].hi == de[i].hi)
            j++;
        if (j - i > 2) {
            r->line = r->fline[de[i + 2].face];
            snprintf(msg, sizeof msg,
                     "edge %u-%u is shared by more than two faces (non-manifold edge)",
                     de[i].lo + 1, de[i].hi + 1);
            rc = obj_err(r, KIRI_ERR_TOPOLOGY, "%s", msg);
            goto out;
        }
        if (j - i == 2 && de[i].from == de[i + 1].from) {
            uint32_t a = de[i].from, b = a == de[i].lo ? de[i].hi : de[i].lo;
            r->line = r->fline[de[i + 1].face];
            snprintf(msg, sizeof msg,
                     "edge %u-%u runs the same way as in the face on line %ld "
                     "(inconsistent orientation)",
                     a + 1, b + 1, r->fline[de[i].face]);
            rc = obj_err(r, KIRI_ERR_TOPOLOGY, "%s", msg);
            goto out;
        }
        i = j;
    }
out:
    kiri_free(stamp);
    kiri_free(de);
    return rc;
}

/* Check the `# kiri:` marks against the file's vertices (before building). */
static int obj_check_marks(obj_reader *r)
{
    char msg[160];
    for (size_t i = 0; i < r->nmarks; i++) {
        const struct obj_mark *k = &r->marks[i];
        int64_t bad = (uint64_t)k->a > r->nv ? k->a : k->kind == OBJ_MARK_CREASE && (uint64_t)k->b > r->nv ? k->b : 0;
        if (bad) {
            r->line = k->line;
            snprintf(msg, sizeof msg, "vertex %lld of a '# kiri:' line is out of range (%zu vertices)",
                     (long long)bad, r->nv);
            return obj_err(r, KIRI_ERR_PARSE, "%s", msg);
        }
    }
    return KIRI_OK;
}

/* Set the flags the `# kiri:` marks name on the built mesh m; a crease
 * whose vertices share no edge is an error at its line. */
static int obj_apply_marks(obj_reader *r, mesh *m, mesh_obj_stats *stats)
{
    char msg[160];
    size_t nfix = 0, nhan = 0, ncr = 0;
    for (size_t i = 0; i < r->nmarks; i++) {
        const struct obj_mark *k = &r->marks[i];
        uint32_t a = (uint32_t)(k->a - 1);
        if (k->kind != OBJ_MARK_CREASE) {
            uint32_t bit = k->kind == OBJ_MARK_FIXED ? MESH_VF_FIXED : MESH_VF_HANDLE;
            if (!(m->vflags[a] & bit))
                *(k->kind == OBJ_MARK_FIXED ? &nfix : &nhan) += 1;
            m->vflags[a] |= bit;
            continue;
        }
        uint32_t b = (uint32_t)(k->b - 1), e = MESH_NONE;
        if (a != b && m->vhe[a] != MESH_NONE) {
            MESH_FOR_VERTEX_OUT(m, a, h)
            {
                if (m->he_to[h] == b) {
                    e = mesh_he_edge(h);
                    break;
                }
            }
        }
        if (e == MESH_NONE) {
            r->line = k->line;
            snprintf(msg, sizeof msg, "crease %lld-%lld of a '# kiri:' line is not an edge of the mesh",
                     (long long)k->a, (long long)k->b);
            return obj_err(r, KIRI_ERR_PARSE, "%s", msg);
        }
        if (!(m->eflags[e] & MESH_EF_CREASE))
            ncr++;
        m->eflags[e] |= MESH_EF_CREASE;
    }
    if (stats) {
        stats->fixed = nfix;
        stats->handles = nhan;
        stats->creases = ncr;
    }
    return KIRI_OK;
}

/* Resolve indices, check the topology, pick rest coordinates, build. */
static int obj_finish(obj_reader *r, mesh *out, mesh_obj_stats *stats)
{
    int rc = KIRI_OK;
    double *rest = NULL;
    uint32_t *first_vt = NULL;
    char msg[160];
    int all_vt = r->nc > 0;

    if (!r->nv && !r->nvt && !r->nf && r->unknown_line) {
        r->line = r->unknown_line;
        return obj_err(r, KIRI_ERR_PARSE,
                       "not an OBJ file: '%s' is no OBJ keyword, and no line is v, vt or f",
                       r->unknown);
    }

    r->fv = kiri_malloc((r->nc ? r->nc : 1) * sizeof *r->fv);
    r->ft = kiri_malloc((r->nc ? r->nc : 1) * sizeof *r->ft);
    if (!r->fv || !r->ft) {
        rc = obj_nomem(r);
        goto out;
    }
    for (size_t f = 0; f < r->nf; f++)
        for (size_t c = r->fs[f]; c < r->fs[f + 1]; c++) {
            r->line = r->fline[f];
            if ((uint64_t)r->raw[c] > r->nv) {
                snprintf(msg, sizeof msg, "vertex index %lld out of range (%zu vertices)",
                         (long long)r->raw[c], r->nv);
                rc = obj_err(r, KIRI_ERR_PARSE, "%s", msg);
                goto out;
            }
            r->fv[c] = (uint32_t)(r->raw[c] - 1);
            if (r->rawt[c] == 0) {
                r->ft[c] = MESH_NONE;
                all_vt = 0;
            } else if ((uint64_t)r->rawt[c] > r->nvt) {
                snprintf(msg, sizeof msg, "texture index %lld out of range (%zu texture points)",
                         (long long)r->rawt[c], r->nvt);
                rc = obj_err(r, KIRI_ERR_PARSE, "%s", msg);
                goto out;
            } else {
                r->ft[c] = (uint32_t)(r->rawt[c] - 1);
            }
        }
    rc = obj_check_topology(r);
    if (!rc)
        rc = obj_check_marks(r);
    if (rc)
        goto out;

    size_t seams = 0;
    if (all_vt) {
        rest = kiri_malloc((r->nv ? 2 * r->nv : 1) * sizeof *rest);
        first_vt = kiri_malloc((r->nv ? r->nv : 1) * sizeof *first_vt);
        if (!rest || !first_vt) {
            rc = obj_nomem(r);
            goto out;
        }
        for (size_t v = 0; v < r->nv; v++) {
            first_vt[v] = MESH_NONE;
            rest[2 * v] = r->v[3 * v];
            rest[2 * v + 1] = r->v[3 * v + 1];
        }
        for (size_t c = 0; c < r->nc; c++) {
            uint32_t v = r->fv[c], t = r->ft[c];
            if (first_vt[v] == MESH_NONE) {
                first_vt[v] = t;
                rest[2 * v] = r->vt[2 * t];
                rest[2 * v + 1] = r->vt[2 * t + 1];
            } else if (first_vt[v] != t && first_vt[v] != MESH_NONE - 1 &&
                       (r->vt[2 * t] != rest[2 * v] || r->vt[2 * t + 1] != rest[2 * v + 1])) {
                first_vt[v] = MESH_NONE - 1; /* count each seam vertex once */
                seams++;
            }
        }
    }
    r->line = 0;
    rc = mesh_build(out, r->nv, r->v, rest, r->nf, r->fs, r->fv, r->err);
    if (rc && r->err) {
        /* Anything left that mesh_build refuses: point at the face's line. */
        size_t f;
        if (sscanf(r->err->message, "face %zu", &f) == 1 && f < r->nf) {
            char m2[sizeof r->err->message];
            snprintf(m2, sizeof m2, "%s", r->err->message);
            kiri_error_set(r->err, (kiri_status)rc, r->name, r->fline[f], 0, "%s", m2);
        } else if (!r->err->file[0]) {
            snprintf(r->err->file, sizeof r->err->file, "%s", r->name);
        }
    }
    if (!rc && (rc = obj_apply_marks(r, out, stats)))
        mesh_free(out);
    if (!rc && stats) {
        stats->vt = r->nvt;
        stats->rest_from_vt = all_vt;
        stats->vt_seams = seams;
        stats->ignored_lines = r->ignored;
    }
out:
    kiri_free(rest);
    kiri_free(first_vt);
    return rc;
}

int mesh_obj_read_memory_stats(const char *buf, size_t len, const char *name, mesh *out,
                               mesh_obj_stats *stats, kiri_error *err)
{
    kiri_error_clear(err);
    obj_reader r;
    int rc = KIRI_OK;
    memset(&r, 0, sizeof r);
    r.name = name ? name : "<memory>";
    r.err = err;
    if (out->nv || out->nf || out->nh)
        return kiri_error_set(err, KIRI_ERR_INVALID, r.name, 0, 0, "reading OBJ needs an empty mesh");
    size_t i = len >= 3 && !memcmp(buf, "\xef\xbb\xbf", 3) ? 3 : 0; /* a UTF-8 BOM */
    while (i < len) {
        const char *nl = memchr(buf + i, '\n', len - i);
        size_t end = nl ? (size_t)(nl - buf) : len;
        r.line++;
        rc = obj_line(&r, buf + i, end - i);
        if (rc)
            goto out;
        i = end + 1;
    }
    long lines = r.line;
    rc = obj_finish(&r, out, stats);
    if (!rc && stats)
        stats->lines = (size_t)lines;
out:
    obj_reader_free(&r);
    return rc;
}

int mesh_obj_read_memory(const char *buf, size_t len, const char *name, mesh *out,
                         kiri_error *err)
{
    kiri_error_clear(err);
    return mesh_obj_read_memory_stats(buf, len, name, out, NULL, err);
}

int mesh_obj_read_stream(FILE *f, const char *name, mesh *out, mesh_obj_stats *stats,
                         kiri_error *err)
{
    kiri_error_clear(err);
    char *buf = NULL;
    size_t len = 0, cap = 0;
    int rc = KIRI_OK;
    for (;;) {
        if (kiri_grow((void **)&buf, &cap, len + 65536, 1)) {
            rc = kiri_error_set(err, KIRI_ERR_NOMEM, name, 0, 0, "out of memory reading the file");
            goto out;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            if (ferror(f)) {
                rc = kiri_error_set(err, KIRI_ERR_IO, name, 0, 0, "cannot read: %s",
                                    strerror(errno));
                goto out;
            }
            break;
        }
    }
    rc = mesh_obj_read_memory_stats(buf, len, name, out, stats, err);
out:
    kiri_free(buf);
    return rc;
}

int mesh_obj_read(const char *path, mesh *out, kiri_error *err)
{
    kiri_error_clear(err);
    FILE *f = fopen(path, "rb");
    if (!f)
        return kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot open: %s", strerror(errno));
    int rc = mesh_obj_read_stream(f, path, out, NULL, err);
    fclose(f);
    return rc;
}
