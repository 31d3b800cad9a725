/* svg.c - the SVG pattern reader: libxml2 tree walk, inherited style and mode,
 * shape elements to polylines through the flattening builder (svg_path.c). */
#include "svg/svg.h"

#include "base/affine2.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <libxml/parser.h>
#include <libxml/parserInternals.h>
#include <libxml/SAX2.h>
#include <libxml/tree.h>

#include "base/alloc.h"
#include "svg/svg_css.h"
#include "svg/svg_path.h"

#define SVG_NS "http://www.w3.org/2000/svg"
#define XLINK_NS "http://www.w3.org/1999/xlink"
/* <use> may nest this deep; no document draws more elements than this. */
#define SVG_MAX_USE_DEPTH 16
#define SVG_MAX_VISITS 250000
#define SVG_PI 3.14159265358979323846
#define PX_PER_MM (96.0 / 25.4)

/* ---- modes and options ----------------------------------------------- */

static const char *const mode_names[] = {"cut", "clamp", "fold", "fix", "handle", "outline"};

const char *svg_mode_name(svg_mode mode)
{
    if (mode == SVG_MODE_SKIP)
        return "ignore";
    if (mode >= SVG_MODE_CUT && mode <= SVG_MODE_OUTLINE)
        return mode_names[mode];
    return "?";
}

int svg_mode_from_name(const char *s, svg_mode *mode)
{
    if (!s)
        return -1;
    for (int k = 0; k <= SVG_MODE_OUTLINE; k++)
        if (!strcmp(s, mode_names[k])) {
            *mode = (svg_mode)k;
            return 0;
        }
    if (!strcmp(s, "ignore")) {
        *mode = SVG_MODE_SKIP;
        return 0;
    }
    return -1;
}

int svg_options_set_color(svg_options *opt, uint32_t rgb, svg_mode mode)
{
    rgb &= 0xffffff;
    for (size_t i = 0; i < opt->ncolors; i++)
        if (opt->colors[i].rgb == rgb) {
            opt->colors[i].mode = mode;
            return 0;
        }
    if (opt->ncolors >= SVG_MAX_COLOR_RULES)
        return -1;
    opt->colors[opt->ncolors].rgb = rgb;
    opt->colors[opt->ncolors].mode = mode;
    opt->ncolors++;
    return 0;
}

svg_options svg_options_default(void)
{
    svg_options o;
    memset(&o, 0, sizeof o);
    o.tolerance = 0.1;
    o.color_distance = 64.0;
    o.unmatched_mode = SVG_MODE_CUT;
    o.max_points = (size_t)1 << 22;
    svg_options_set_color(&o, 0xff0000, SVG_MODE_CUT);
    svg_options_set_color(&o, 0x000000, SVG_MODE_CUT);
    svg_options_set_color(&o, 0x0000ff, SVG_MODE_FOLD);
    svg_options_set_color(&o, 0x00ff00, SVG_MODE_FIX);
    svg_options_set_color(&o, 0x008000, SVG_MODE_FIX);
    svg_options_set_color(&o, 0xff00ff, SVG_MODE_HANDLE);
    return o;
}

int svg_options_set_color_words(svg_options *opt, const char *color, const char *mode,
                                kiri_error *err)
{
    kiri_error_clear(err);
    uint32_t rgb = 0;
    svg_mode md;
    if (!opt)
        return kiri_fail(err, KIRI_ERR_INVALID, "svg_options_set_color_words: no options");
    if (!color || svg_parse_color(color, &rgb) != SVG_PAINT_COLOR)
        return kiri_fail(err, KIRI_ERR_PARSE,
                         "'%.60s' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or "
                         "rgb(r%%,g%%,b%%))",
                         color ? color : "");
    if (svg_mode_from_name(mode, &md))
        return kiri_fail(err, KIRI_ERR_PARSE,
                         "'%.60s' is not a mode (cut, clamp, fold, fix, handle, outline or ignore)",
                         mode ? mode : "");
    if (svg_options_set_color(opt, rgb, md))
        return kiri_fail(err, KIRI_ERR_RANGE, "more than %d colour rules", SVG_MAX_COLOR_RULES);
    return KIRI_OK;
}

int svg_options_parse_color_arg(svg_options *opt, const char *arg, kiri_error *err)
{
    kiri_error_clear(err);
    const char *eq = arg ? strrchr(arg, '=') : NULL;
    if (!eq)
        return kiri_fail(err, KIRI_ERR_PARSE, "'%.60s' is not COLOR=MODE", arg ? arg : "");
    char color[128];
    size_t n = (size_t)(eq - arg);
    if (n >= sizeof color)
        return kiri_fail(err, KIRI_ERR_PARSE, "'%.60s...' is not a colour", arg);
    memcpy(color, arg, n);
    color[n] = '\0';
    return svg_options_set_color_words(opt, color, eq + 1, err);
}

static svg_mode color_mode(const svg_options *opt, uint32_t rgb)
{
    double best = INFINITY;
    svg_mode mode = opt->unmatched_mode;
    for (size_t i = 0; i < opt->ncolors && i < SVG_MAX_COLOR_RULES; i++) {
        uint32_t c = opt->colors[i].rgb;
        double dr = (double)((c >> 16) & 255) - (double)((rgb >> 16) & 255);
        double dg = (double)((c >> 8) & 255) - (double)((rgb >> 8) & 255);
        double db = (double)(c & 255) - (double)(rgb & 255);
        double d = sqrt(dr * dr + dg * dg + db * db);
        if (d < best && (d == 0.0 || d <= opt->color_distance)) {
            best = d;
            mode = opt->colors[i].mode;
        }
    }
    return mode;
}

/* ---- documents -------------------------------------------------------- */

void svg_doc_free(svg_doc **doc)
{
    if (!doc || !*doc)
        return;
    svg_doc *d = *doc;
    for (size_t i = 0; i < d->nshapes; i++) {
        kiri_free(d->shapes[i].pts);
        kiri_free(d->shapes[i].id);
    }
    kiri_free(d->shapes);
    kiri_free(d->warnings);
    kiri_free(d);
    *doc = NULL;
}

static int is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == '\f'; }

/* Printable ASCII of s, at most max bytes, "..." when cut. */
static void put_clean(char *buf, size_t size, const char *s, size_t max)
{
    size_t k = 0, i = 0;
    if (size == 0)
        return;
    for (; s[i] && i < max && k + 1 < size; i++)
        buf[k++] = (unsigned char)s[i] >= 0x20 && (unsigned char)s[i] < 0x7f ? s[i] : '?';
    buf[k] = '\0';
    if (s[i] && k + 4 < size)
        memcpy(buf + k, "...", 4);
}

char *svg_shape_label(const svg_shape *s, char *buf, size_t size)
{
    char tag[24], id[64];
    if (!buf || size == 0)
        return buf;
    put_clean(tag, sizeof tag, s && s->tag ? s->tag : "?", 16);
    if (s && s->id) {
        put_clean(id, sizeof id, s->id, 48);
        snprintf(buf, size, "<%s id=\"%s\">", tag, id);
    } else if (s && s->index) {
        snprintf(buf, size, "<%s> #%zu", tag, s->index);
    } else {
        snprintf(buf, size, "<%s>", tag);
    }
    return buf;
}

typedef struct paint {
    svg_paint_kind kind;
    uint32_t rgb;
} paint;

/* What an element inherits from its ancestors: the transform to user
 * space (the ancestors' composed), stroke and fill, and a mode set by
 * data-kiri or a class. Each element works on its own copy. */
typedef struct inh {
    double m[6];
    paint stroke, fill;
    int has_mode;
    svg_mode mode;
} inh;

typedef struct svg_id {
    char *id; /* from libxml2: xmlFree */
    xmlNode *node;
    size_t order;
} svg_id;

/* The first error libxml2 reports (warnings are ignored): its message and
 * line become the parse error, not the last one, which is often a
 * consequence of the first. */
typedef struct xml_capture {
    int have;
    long line;
    char msg[400];
} xml_capture;

/* Where an element starts: the byte offset of its '<' in the parser's
 * input and its line, recorded as the parser meets each start tag (the
 * parser's record_info gives wrong begin lines for elements with children
 * in libxml2 2.9, and a node's own line is where its start tag ends); and
 * its index among the drawable elements (svg_shape.index), 0 for others.
 * A node's _private field, libxml2's slot for the application, holds its
 * entry's number (1-based; 0: none). */
typedef struct elem_pos {
    size_t pos;  /* SIZE_MAX when unknown */
    long line;   /* 0 when unknown */
    long column; /* set by find_columns; 0 when unknown */
    size_t index;
} elem_pos;

/* What the parser's callbacks fill in (xmlParserCtxt._private). */
typedef struct parse_state {
    xml_capture cap;
    elem_pos *elems;
    size_t nelems, capelems;
    int nomem;
} parse_state;

/* One parse: the error record every step reports to, the builder all
 * shapes are flattened through, the shapes so far, and the document-wide
 * tables (class rules, ids) read before the drawing walk. */
typedef struct ctx {
    const char *name;
    parse_state *ps;
    const svg_options *opt;
    kiri_error *err;
    svgb b;
    svg_shape *shapes;
    xmlNode **nodes; /* nodes[i]: the element of shapes[i] */
    size_t nshapes, cap, capnodes;
    size_t nelem; /* elements drawn so far: the next shape's elem */
    size_t ndrawable; /* drawable elements indexed so far (elem_pos.index) */
    size_t nignored;
    svg_warning *warnings;
    size_t nwarnings, capwarnings, nwarnings_total;

    double ref_w, ref_h; /* what percentages of lengths refer to */
    xmlParserCtxtPtr pc;
    svgc_sheet css; /* class rules of every <style> element */
    svg_id *ids;    /* every element id, sorted */
    size_t nids, capids;
    int use_depth; /* <use> nesting now (a cycle shows as depth) */
    long visits;   /* elements drawn, counted against SVG_MAX_VISITS */
} ctx;

static char *get_attr(xmlNode *n, const char *name)
{
    return (char *)xmlGetNoNsProp(n, (const xmlChar *)name);
}

static elem_pos *node_pos(const ctx *c, xmlNode *n)
{
    size_t k = (size_t)(uintptr_t)n->_private;
    return k && c->ps && k <= c->ps->nelems ? &c->ps->elems[k - 1] : NULL;
}

/* The element's index among the drawable elements, 0 when it is not one. */
static size_t node_index(const ctx *c, xmlNode *n)
{
    const elem_pos *ep = node_pos(c, n);
    return ep ? ep->index : 0;
}

/* The line where element n starts (its '<'). */
static long node_line(const ctx *c, xmlNode *n)
{
    const elem_pos *ep = node_pos(c, n);
    if (ep && ep->line > 0)
        return ep->line;
    return xmlGetLineNo(n);
}

/* The column (1-based, in UTF-8 characters) of the '<' that starts n, 0
 * when unknown. */
static long node_column(const ctx *c, xmlNode *n)
{
    const elem_pos *ep = node_pos(c, n);
    return ep ? ep->column : 0;
}

/* Every element's column, in one pass over the source: the elements were
 * recorded in document order, so their offsets only grow. src is the
 * file's bytes (NULL when the parser recoded them: its offsets are not the
 * file's, and columns stay unknown). */
static void find_columns(parse_state *ps, const char *src, size_t len)
{
    size_t at = 0;
    long col = 1;
    for (size_t k = 0; src && k < ps->nelems; k++) {
        elem_pos *ep = &ps->elems[k];
        if (ep->pos == SIZE_MAX || ep->pos < at || ep->pos >= len)
            continue;
        for (; at < ep->pos; at++) {
            unsigned char ch = (unsigned char)src[at];
            if (ch == '\n')
                col = 1;
            else if ((ch & 0xc0) != 0x80)
                col++;
        }
        if (src[ep->pos] == '<')
            ep->column = col;
    }
}

/* How an error names element n: `<path id="anchor">`, or for one without
 * an id its tag, its index among the drawable elements and its first
 * coordinates as written: `<line> #212 (x1=70.7, y1=317.3)`. */
static void elem_label(const ctx *c, xmlNode *n, char *buf, size_t size)
{
    static const char *const attrs[][3] = {
        {"path", "d", NULL},       {"rect", "x", "y"},         {"circle", "cx", "cy"},
        {"ellipse", "cx", "cy"},   {"line", "x1", "y1"},       {"polyline", "points", NULL},
        {"polygon", "points", NULL}, {"use", "href", NULL},
    };
    char tag[24], v[40];
    size_t k = 0;
    put_clean(tag, sizeof tag, (const char *)n->name, 16);
    char *id = get_attr(n, "id");
    if (id) {
        put_clean(v, sizeof v, id, 32);
        snprintf(buf, size, "<%s id=\"%s\">", tag, v);
        xmlFree(id);
        return;
    }
    k = (size_t)snprintf(buf, size, "<%s>", tag);
    if (node_index(c, n) && k < size)
        k += (size_t)snprintf(buf + k, size - k, " #%zu", node_index(c, n));
    for (size_t t = 0; t < sizeof attrs / sizeof attrs[0]; t++) {
        if (strcmp(attrs[t][0], (const char *)n->name))
            continue;
        int first = 1;
        for (int a = 1; a < 3 && attrs[t][a]; a++) {
            char *val = get_attr(n, attrs[t][a]);
            if (!val)
                continue;
            const char *p = val;
            while (is_space(*p))
                p++;
            put_clean(v, sizeof v, p, 20);
            if (k < size)
                k += (size_t)snprintf(buf + k, size - k, "%s%s=%s", first ? " (" : ", ",
                                      attrs[t][a], v);
            first = 0;
            xmlFree(val);
        }
        if (!first && k < size)
            snprintf(buf + k, size - k, ")");
    }
}

/* An error about element n: its line and column, its label, then fmt. */
static int elem_error(ctx *c, xmlNode *n, int st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static int elem_error(ctx *c, xmlNode *n, int st, const char *fmt, ...)
{
    char msg[400], label[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    elem_label(c, n, label, sizeof label);
    return kiri_error_set(c->err, st, c->name, node_line(c, n), node_column(c, n), "%s: %s", label,
                          msg);
}

/* Append the builder's finished polylines as shapes of element n: one shape
 * per subpath, all with the same elem, which is how map selects with a
 * path's subpaths together (an inner one makes a hole). A SKIP shape or an
 * element that drew nothing takes no elem number. */
static int add_shapes(ctx *c, xmlNode *n, const char *tag, svg_mode mode, int explicit_mode)
{
    int st = KIRI_OK;
    size_t np = 0, i = 0;
    svgb_poly *polys = svgb_take(&c->b, &np);
    char *id = NULL;
    if (mode == SVG_MODE_SKIP)
        c->nignored += np;
    if (np == 0 || mode == SVG_MODE_SKIP)
        goto out;
    id = get_attr(n, "id");
    if (kiri_grow((void **)&c->shapes, &c->cap, c->nshapes + np, sizeof *c->shapes) ||
        kiri_grow((void **)&c->nodes, &c->capnodes, c->nshapes + np, sizeof *c->nodes)) {
        st = KIRI_ERR_NOMEM;
        goto out;
    }
    long line = node_line(c, n), column = node_column(c, n);
    for (; i < np; i++) {
        svg_shape *s = &c->shapes[c->nshapes];
        memset(s, 0, sizeof *s);
        if (id && !(s->id = kiri_strdup(id))) {
            st = KIRI_ERR_NOMEM;
            goto out;
        }
        s->mode = mode;
        s->explicit_mode = explicit_mode;
        s->closed = polys[i].closed;
        s->line = line;
        s->column = column;
        s->tag = tag;
        s->index = node_index(c, n);
        s->elem = c->nelem;
        c->nodes[c->nshapes] = n;
        s->npts = polys[i].n;
        s->pts = polys[i].pts;
        polys[i].pts = NULL;
        c->nshapes++;
    }
    c->nelem++;
out:
    if (st)
        kiri_error_set(c->err, st, c->name, node_line(c, n), 0, "out of memory");
    for (size_t k = 0; k < np; k++)
        kiri_free(polys[k].pts);
    kiri_free(polys);
    if (id)
        xmlFree(id);
    return st;
}

/* ---- style ------------------------------------------------------------ */

/* The value of a presentation property, CSS's way: the style attribute
 * beats <style> sheet class rules, which beat the presentation attribute. */
static int prop_get(const ctx *c, xmlNode *n, const char *style, const char *cls, const char *prop,
                    char *buf, size_t size)
{
    if (style && svgc_decl_get(style, prop, buf, size))
        return 1;
    if (cls && svgc_lookup(&c->css, cls, prop, buf, size))
        return 1;
    char *a = get_attr(n, prop);
    if (!a)
        return 0;
    snprintf(buf, size, "%s", a);
    xmlFree(a);
    return 1;
}

static void paint_set(paint *p, const char *v)
{
    size_t i = 0;
    while (v[i] == ' ' || v[i] == '\t')
        i++;
    if (!strcmp(v + i, "inherit"))
        return;
    p->kind = svg_parse_color(v, &p->rgb);
}

/* The first class token naming a mode ("cut" or "kiri-cut", ...). */
static int class_mode(const char *cls, svg_mode *mode)
{
    const char *p = cls;
    while (*p) {
        while (is_space(*p))
            p++;
        const char *q = p;
        while (*q && !is_space(*q))
            q++;
        char tok[32];
        size_t len = (size_t)(q - p);
        if (len > 0 && len < sizeof tok) {
            memcpy(tok, p, len);
            tok[len] = '\0';
            const char *t = strncmp(tok, "kiri-", 5) ? tok : tok + 5;
            if (!svg_mode_from_name(t, mode))
                return 1;
        }
        p = q;
    }
    return 0;
}

/* Fold element n's attributes into its inherited state. *hidden = 1 when it
 * has display:none. */
/* Fold element n's own attributes into me (a copy of what it inherits):
 * display:none hides it and all it contains (*hidden; nothing else is
 * read); stroke and fill by the cascade of prop_get; its transform is
 * applied before the inherited one (me->m = inherited * own, as SVG nests
 * coordinate systems); a mode from data-kiri, which must name one, else
 * from the first class that names one. */
static int element_style(ctx *c, xmlNode *n, inh *me, int *hidden)
{
    int st = KIRI_OK;
    char *style = get_attr(n, "style"), *cls = get_attr(n, "class"), *tr = NULL, *dk = NULL;
    char buf[160];
    *hidden = 0;
    if (prop_get(c, n, style, cls, "display", buf, sizeof buf) && !strcmp(buf, "none")) {
        *hidden = 1;
        goto out;
    }
    if (prop_get(c, n, style, cls, "stroke", buf, sizeof buf))
        paint_set(&me->stroke, buf);
    if (prop_get(c, n, style, cls, "fill", buf, sizeof buf))
        paint_set(&me->fill, buf);
    if ((tr = get_attr(n, "transform"))) {
        double m[6];
        size_t off = 0;
        char msg[200];
        st = svgp_parse_transform(tr, m, &off, msg, sizeof msg);
        if (st) {
            elem_error(c, n, st, "bad transform at offset %zu: %s", off, msg);
            goto out;
        }
        affine2_mul(me->m, me->m, m);
    }
    if ((dk = get_attr(n, "data-kiri"))) {
        char v[32];
        size_t i = 0, len;
        while (is_space(dk[i]))
            i++;
        len = strlen(dk + i);
        while (len > 0 && is_space(dk[i + len - 1]))
            len--;
        int known = 0;
        if (len < sizeof v) {
            memcpy(v, dk + i, len);
            v[len] = '\0';
            known = !svg_mode_from_name(v, &me->mode);
        }
        if (!known) {
            st = elem_error(c, n, KIRI_ERR_PARSE,
                            "unknown data-kiri value '%.40s' (expected cut, clamp, fold, fix, "
                            "handle, outline or ignore)",
                            dk);
            goto out;
        }
        me->has_mode = 1;
    } else if (cls && class_mode(cls, &me->mode)) {
        me->has_mode = 1;
    }
out:
    if (style)
        xmlFree(style);
    if (tr)
        xmlFree(tr);
    if (dk)
        xmlFree(dk);
    if (cls)
        xmlFree(cls);
    return st;
}

/* A shape's mode, the first that applies: a mode set on it or an ancestor
 * (data-kiri, class), its stroke colour, its fill colour when it has no
 * stroke (a filled outline), else the options' unmatched_mode. Colours go
 * through the options' colour table. */
static svg_mode shape_mode(const ctx *c, const inh *me)
{
    if (me->has_mode)
        return me->mode;
    if (me->stroke.kind == SVG_PAINT_COLOR)
        return color_mode(c->opt, me->stroke.rgb);
    if (me->stroke.kind == SVG_PAINT_NONE && me->fill.kind == SVG_PAINT_COLOR)
        return color_mode(c->opt, me->fill.rgb);
    return c->opt->unmatched_mode;
}

/* ---- lengths ---------------------------------------------------------- */

typedef enum len_kind { LEN_ABS, LEN_PERCENT, LEN_BAD } len_kind;

/* A length with optional unit: user units (px) in *v, or a percentage. */
static len_kind parse_length(const char *s, double *v)
{
    static const struct {
        const char *unit;
        double px;
    } units[] = {{"px", 1.0},  {"mm", PX_PER_MM},          {"cm", 10.0 * PX_PER_MM},
                 {"in", 96.0}, {"pt", 96.0 / 72.0},        {"pc", 16.0},
                 {"Q", PX_PER_MM / 4.0}};
    size_t i = 0;
    double x;
    svgp_skip_wsp(s, &i);
    if (svgp_number(s, &i, &x) != 1)
        return LEN_BAD;
    len_kind kind = LEN_ABS;
    if (s[i] == '%') {
        kind = LEN_PERCENT;
        i++;
    } else {
        for (size_t k = 0; k < sizeof units / sizeof units[0]; k++) {
            size_t ul = strlen(units[k].unit);
            if (!strncmp(s + i, units[k].unit, ul)) {
                x *= units[k].px;
                i += ul;
                break;
            }
        }
    }
    svgp_skip_wsp(s, &i);
    if (s[i] || !isfinite(x))
        return LEN_BAD;
    *v = x;
    return kind;
}

/* Read a length attribute of a shape; missing gives def. ref is what 100%
 * means. */
static int attr_length(ctx *c, xmlNode *n, const char *name, double ref, double def, double *out)
{
    int st = KIRI_OK;
    char *a = get_attr(n, name);
    *out = def;
    if (!a)
        goto out;
    size_t i = 0;
    svgp_skip_wsp(a, &i);
    if (!strncmp(a + i, "auto", 4)) { /* SVG 2 rx/ry: as if missing */
        i += 4;
        svgp_skip_wsp(a, &i);
        if (!a[i])
            goto out;
    }
    double v;
    len_kind k = parse_length(a, &v);
    if (k == LEN_BAD) {
        st = elem_error(c, n, KIRI_ERR_PARSE, "bad length in %s=\"%.40s\"", name, a);
        goto out;
    }
    *out = k == LEN_PERCENT ? v * ref / 100.0 : v;
out:
    if (a)
        xmlFree(a);
    return st;
}

/* ---- shape elements --------------------------------------------------- */

static int builder_error(ctx *c, xmlNode *n, int st)
{
    if (st == KIRI_ERR_RANGE)
        return elem_error(c, n, st, "more than %zu points: the flattening tolerance is too fine",
                          c->b.max_points);
    if (st == KIRI_ERR_NUMERIC)
        return elem_error(c, n, st, "coordinate out of range after transform");
    return kiri_error_set(c->err, st, c->name, node_line(c, n), 0, "out of memory");
}

static int do_path(ctx *c, xmlNode *n)
{
    int st = KIRI_OK;
    char *d = get_attr(n, "d");
    if (!d)
        goto out;
    size_t off = 0;
    char msg[200];
    st = svgp_parse_d(&c->b, d, &off, msg, sizeof msg);
    if (st == KIRI_ERR_PARSE || st == KIRI_ERR_NUMERIC || st == KIRI_ERR_RANGE)
        elem_error(c, n, st, "bad path data at offset %zu in d: %s", off, msg);
    else if (st)
        builder_error(c, n, st);
out:
    if (d)
        xmlFree(d);
    return st;
}

/* polyline and polygon: points is a list of numbers separated by
 * whitespace and at most one comma, taken in pairs; an odd count is an
 * error (a cut must not silently lose a point). A missing attribute draws
 * nothing. */
static int do_points(ctx *c, xmlNode *n, int closed)
{
    int st = KIRI_OK;
    char *a = get_attr(n, "points");
    if (!a)
        goto out;
    size_t i = 0, count = 0;
    double v[2];
    svgp_skip_wsp(a, &i);
    while (a[i]) {
        size_t at = i;
        int r = svgp_number(a, &i, &v[count & 1]);
        if (r != 1) {
            st = elem_error(c, n, KIRI_ERR_PARSE, "bad points at offset %zu: %s", at,
                            r < 0 ? "number out of range" : "expected a number");
            goto out;
        }
        svgp_skip_comma_wsp(a, &i);
        count++;
        if ((count & 1) == 0) {
            st = count == 2 ? svgb_move(&c->b, v[0], v[1]) : svgb_line(&c->b, v[0], v[1]);
            if (st) {
                builder_error(c, n, st);
                goto out;
            }
        }
    }
    if (count & 1) {
        st = elem_error(c, n, KIRI_ERR_PARSE, "odd number of coordinates (%zu) in points", count);
        goto out;
    }
    st = closed ? svgb_close(&c->b) : svgb_end(&c->b);
    if (st)
        builder_error(c, n, st);
out:
    if (a)
        xmlFree(a);
    return st;
}

/* rect, rounded corners included (SVG 2, 10.2): a non-positive width or
 * height draws nothing; radii are clamped to half the sides. */
static int do_rect(ctx *c, xmlNode *n)
{
    double x, y, w, h, rx, ry;
    int st;
    if ((st = attr_length(c, n, "x", c->ref_w, 0, &x)) || (st = attr_length(c, n, "y", c->ref_h, 0, &y)) ||
        (st = attr_length(c, n, "width", c->ref_w, 0, &w)) ||
        (st = attr_length(c, n, "height", c->ref_h, 0, &h)) ||
        (st = attr_length(c, n, "rx", c->ref_w, -1, &rx)) ||
        (st = attr_length(c, n, "ry", c->ref_h, -1, &ry)))
        return st;
    if (!(w > 0) || !(h > 0))
        return KIRI_OK; /* rendering disabled */
    /* SVG 2 "auto": a missing (or negative) radius takes the other one */
    if (rx < 0)
        rx = ry;
    if (ry < 0)
        ry = rx;
    if (rx < 0)
        rx = ry = 0;
    rx = fmin(rx, w / 2);
    ry = fmin(ry, h / 2);
    svgb *b = &c->b;
    if (rx == 0 || ry == 0) {
        if ((st = svgb_move(b, x, y)) || (st = svgb_line(b, x + w, y)) ||
            (st = svgb_line(b, x + w, y + h)) || (st = svgb_line(b, x, y + h)) ||
            (st = svgb_close(b)))
            return builder_error(c, n, st);
        return KIRI_OK;
    }
    /* clockwise on screen (y down), from the top edge */
    if ((st = svgb_move(b, x + rx, y)) || (st = svgb_line(b, x + w - rx, y)) ||
        (st = svgb_ellipse_arc(b, x + w - rx, y + ry, rx, ry, -SVG_PI / 2, SVG_PI / 2)) ||
        (st = svgb_line(b, x + w, y + h - ry)) ||
        (st = svgb_ellipse_arc(b, x + w - rx, y + h - ry, rx, ry, 0, SVG_PI / 2)) ||
        (st = svgb_line(b, x + rx, y + h)) ||
        (st = svgb_ellipse_arc(b, x + rx, y + h - ry, rx, ry, SVG_PI / 2, SVG_PI / 2)) ||
        (st = svgb_line(b, x, y + ry)) ||
        (st = svgb_ellipse_arc(b, x + rx, y + ry, rx, ry, SVG_PI, SVG_PI / 2)) ||
        (st = svgb_close(b)))
        return builder_error(c, n, st);
    return KIRI_OK;
}

/* circle and ellipse, one closed arc from the rightmost point. A circle's
 * r in percent refers to the viewport's normalised diagonal (SVG 1.1, 7.10). */
static int do_ellipse(ctx *c, xmlNode *n, int circle)
{
    double cx, cy, rx, ry;
    int st;
    double diag = sqrt(0.5 * (c->ref_w * c->ref_w + c->ref_h * c->ref_h));
    if ((st = attr_length(c, n, "cx", c->ref_w, 0, &cx)) ||
        (st = attr_length(c, n, "cy", c->ref_h, 0, &cy)))
        return st;
    if (circle) {
        if ((st = attr_length(c, n, "r", diag, 0, &rx)))
            return st;
        ry = rx;
    } else {
        if ((st = attr_length(c, n, "rx", c->ref_w, -1, &rx)) ||
            (st = attr_length(c, n, "ry", c->ref_h, -1, &ry)))
            return st;
        if (rx < 0)
            rx = ry;
        if (ry < 0)
            ry = rx;
    }
    if (!(rx > 0) || !(ry > 0))
        return KIRI_OK;
    svgb *b = &c->b;
    if ((st = svgb_move(b, cx + rx, cy)) || (st = svgb_ellipse_arc(b, cx, cy, rx, ry, 0, 2 * SVG_PI)) ||
        (st = svgb_close(b)))
        return builder_error(c, n, st);
    return KIRI_OK;
}

static int do_line(ctx *c, xmlNode *n)
{
    double x1, y1, x2, y2;
    int st;
    if ((st = attr_length(c, n, "x1", c->ref_w, 0, &x1)) ||
        (st = attr_length(c, n, "y1", c->ref_h, 0, &y1)) ||
        (st = attr_length(c, n, "x2", c->ref_w, 0, &x2)) ||
        (st = attr_length(c, n, "y2", c->ref_h, 0, &y2)))
        return st;
    if ((st = svgb_move(&c->b, x1, y1)) || (st = svgb_line(&c->b, x2, y2)) || (st = svgb_end(&c->b)))
        return builder_error(c, n, st);
    return KIRI_OK;
}

static const char *const shape_tags[] = {"path", "rect", "circle", "ellipse", "line", "polyline",
                                         "polygon"};

/* Draw one shape element (kind indexes shape_tags) under me's transform.
 * The subpath in progress is ended after every element, so no polyline
 * ever runs from one element into the next. */
static int do_shape(ctx *c, xmlNode *n, int kind, const inh *me)
{
    int st;
    svgb_set_matrix(&c->b, me->m);
    switch (kind) {
    case 0: st = do_path(c, n); break;
    case 1: st = do_rect(c, n); break;
    case 2: st = do_ellipse(c, n, 1); break;
    case 3: st = do_ellipse(c, n, 0); break;
    case 4: st = do_line(c, n); break;
    case 5: st = do_points(c, n, 0); break;
    default: st = do_points(c, n, 1); break;
    }
    if (st == KIRI_OK && (st = svgb_end(&c->b)))
        builder_error(c, n, st);
    if (st)
        return st;
    return add_shapes(c, n, shape_tags[kind], shape_mode(c, me), me->has_mode);
}

/* An element in the SVG namespace, or in none (hand-written files often
 * omit xmlns); sodipodi:, inkscape: and other editors' elements are not. */
static int is_svg_element(xmlNode *n)
{
    return n->type == XML_ELEMENT_NODE &&
           (!n->ns || (n->ns->href && !strcmp((const char *)n->ns->href, SVG_NS)));
}

/* ---- ids and <use> ---------------------------------------------------- */

static int id_cmp(const void *a, const void *b)
{
    const svg_id *x = a, *y = b;
    int r = strcmp(x->id, y->id);
    if (r)
        return r;
    return x->order < y->order ? -1 : x->order > y->order;
}

/* Index every SVG element's id (libxml2 registers none without a DTD). The
 * index is sorted once collected (id_cmp breaks ties by document order),
 * so find_id gives the first element of a repeated id, as browsers do. */
static int collect_ids(ctx *c, xmlNode *parent)
{
    int st = KIRI_OK;
    for (xmlNode *n = parent->children; n && !st; n = n->next) {
        if (!is_svg_element(n))
            continue;
        elem_pos *ep = node_pos(c, n);
        for (size_t k = 0; ep && k < sizeof shape_tags / sizeof shape_tags[0]; k++)
            if (!strcmp((const char *)n->name, shape_tags[k]))
                ep->index = ++c->ndrawable;
        char *id = get_attr(n, "id");
        if (id) {
            if (kiri_grow((void **)&c->ids, &c->capids, c->nids + 1, sizeof *c->ids)) {
                xmlFree(id);
                return kiri_error_set(c->err, KIRI_ERR_NOMEM, c->name, 0, 0, "out of memory");
            }
            c->ids[c->nids].id = id;
            c->ids[c->nids].node = n;
            c->ids[c->nids].order = c->nids;
            c->nids++;
        }
        st = collect_ids(c, n);
    }
    return st;
}

/* The first element with this id, or NULL. */
static xmlNode *find_id(const ctx *c, const char *id)
{
    size_t lo = 0, hi = c->nids;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (strcmp(c->ids[mid].id, id) < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < c->nids && !strcmp(c->ids[lo].id, id) ? c->ids[lo].node : NULL;
}

static int visit(ctx *c, xmlNode *n, const inh *pin, int via_use);
static int walk(ctx *c, xmlNode *parent, const inh *pin);

/* <use href="#id" x y transform>: the referenced element drawn as a child of
 * the use, under transform then translate(x, y) (SVG 2, 5.6.2), inheriting
 * the use's style. Other documents' elements are not fetched. */
static int do_use(ctx *c, xmlNode *n, const inh *me)
{
    int st = KIRI_OK;
    char *href = (char *)xmlGetNsProp(n, (const xmlChar *)"href", (const xmlChar *)XLINK_NS);
    if (!href)
        href = get_attr(n, "href");
    if (!href || href[0] != '#')
        goto out;
    xmlNode *ref = find_id(c, href + 1);
    if (!ref)
        goto out; /* a dangling reference draws nothing */
    if (c->use_depth >= SVG_MAX_USE_DEPTH) {
        st = elem_error(c, n, KIRI_ERR_PARSE,
                        "<use> nested more than %d deep (does %.60s refer to itself?)",
                            SVG_MAX_USE_DEPTH, href);
        goto out;
    }
    double x, y;
    if ((st = attr_length(c, n, "x", c->ref_w, 0, &x)) || (st = attr_length(c, n, "y", c->ref_h, 0, &y)))
        goto out;
    inh sub = *me;
    const double t[6] = {1, 0, 0, 1, x, y};
    affine2_mul(sub.m, sub.m, t);
    c->use_depth++;
    st = visit(c, ref, &sub, 1);
    c->use_depth--;
out:
    if (href)
        xmlFree(href);
    return st;
}

/* Draw element n under the inherited state pin. Containers are walked,
 * shapes drawn, <use> follows its reference; everything else (defs,
 * clipPath, mask, marker, pattern, metadata, text, ...) is skipped whole,
 * and <symbol> is drawn only through a <use> (as a group). */
static int visit(ctx *c, xmlNode *n, const inh *pin, int via_use)
{
    int st = KIRI_OK;
    const char *tag = (const char *)n->name;
    int container = !strcmp(tag, "g") || !strcmp(tag, "a") || !strcmp(tag, "svg") ||
                    !strcmp(tag, "switch") || (via_use && !strcmp(tag, "symbol"));
    int use = !strcmp(tag, "use");
    int kind = -1;
    for (int k = 0; k < (int)(sizeof shape_tags / sizeof shape_tags[0]); k++)
        if (!strcmp(tag, shape_tags[k]))
            kind = k;
    if (!container && !use && kind < 0)
        goto out;
    if (++c->visits > SVG_MAX_VISITS) {
        st = elem_error(c, n, KIRI_ERR_RANGE, "more than %d elements drawn (<use> multiplying them?)",
                        SVG_MAX_VISITS);
        goto out;
    }
    inh me = *pin;
    int hidden;
    if ((st = element_style(c, n, &me, &hidden)) || hidden)
        goto out;
    if (container)
        st = walk(c, n, &me);
    else if (use)
        st = do_use(c, n, &me);
    else
        st = do_shape(c, n, kind, &me);
out:
    return st;
}

/* Visit the SVG children of parent in document order (the shapes' order). */
static int walk(ctx *c, xmlNode *parent, const inh *pin)
{
    int st = KIRI_OK;
    for (xmlNode *n = parent->children; n && !st; n = n->next)
        if (is_svg_element(n))
            st = visit(c, n, pin, 0);
    return st;
}

/* Read the class rules of every SVG <style> element (type text/css or none),
 * wherever it is, into c->css. */
static int collect_css(ctx *c, xmlNode *parent)
{
    int st = KIRI_OK;
    for (xmlNode *n = parent->children; n && !st; n = n->next) {
        if (!is_svg_element(n))
            continue;
        if (strcmp((const char *)n->name, "style")) {
            st = collect_css(c, n);
            continue;
        }
        char *type = get_attr(n, "type");
        int css = !type || !strcmp(type, "text/css");
        if (type)
            xmlFree(type);
        char *text = css ? (char *)xmlNodeGetContent(n) : NULL;
        if (text) {
            st = svgc_parse(&c->css, text);
            xmlFree(text);
            if (st)
                kiri_error_set(c->err, st, c->name, node_line(c, n), 0, "out of memory");
        }
    }
    return st;
}

/* ---- the root viewport ------------------------------------------------ */

/* The root's viewBox (x y w h, w and h > 0) and its width and height.
 * Without a viewBox, absolute width and height stand in for one. The
 * physical size (mm) needs both absolute, or one and the viewBox's aspect.
 * Percent lengths in the document refer to the viewBox's sides, or to 100
 * user units without one. */
static int read_viewport(ctx *c, xmlNode *root, svg_doc *doc)
{
    int st = KIRI_OK;
    char *vb = get_attr(root, "viewBox"), *ws = get_attr(root, "width"), *hs = get_attr(root, "height");
    double w = 0, h = 0;
    len_kind wk = ws ? parse_length(ws, &w) : LEN_BAD;
    len_kind hk = hs ? parse_length(hs, &h) : LEN_BAD;
    int wabs = wk == LEN_ABS && w > 0, habs = hk == LEN_ABS && h > 0;
    if (vb) {
        double v[4];
        size_t i = 0;
        int k = 0;
        svgp_skip_wsp(vb, &i);
        for (; k < 4; k++) {
            if (svgp_number(vb, &i, &v[k]) != 1)
                break;
            svgp_skip_comma_wsp(vb, &i);
        }
        if (k < 4 || vb[i] || !(v[2] > 0) || !(v[3] > 0)) {
            st = elem_error(c, root, KIRI_ERR_PARSE,
                            "bad viewBox \"%.60s\": expected x y width height, width and "
                            "height > 0",
                            vb);
            goto out;
        }
        doc->vb_x = v[0], doc->vb_y = v[1], doc->vb_w = v[2], doc->vb_h = v[3];
        doc->has_viewbox = 1;
    } else if (wabs && habs) {
        doc->vb_w = w, doc->vb_h = h;
        doc->has_viewbox = 1;
    }
    if (wabs && habs) {
        doc->width_mm = w / PX_PER_MM, doc->height_mm = h / PX_PER_MM;
        doc->has_size = 1;
    } else if (doc->has_viewbox && (wabs || habs)) {
        /* one absolute side: the viewBox gives the aspect */
        double ww = wabs ? w : h * doc->vb_w / doc->vb_h;
        double hh = habs ? h : w * doc->vb_h / doc->vb_w;
        doc->width_mm = ww / PX_PER_MM, doc->height_mm = hh / PX_PER_MM;
        doc->has_size = 1;
    }
    c->ref_w = doc->has_viewbox ? doc->vb_w : 100.0;
    c->ref_h = doc->has_viewbox ? doc->vb_h : 100.0;
out:
    if (vb)
        xmlFree(vb);
    if (ws)
        xmlFree(ws);
    if (hs)
        xmlFree(hs);
    return st;
}

/* Stand-in viewBox for a document without one: its shapes' bounding box
 * (left as it is when there are no points). */
static void bounding_box(svg_doc *doc)
{
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (size_t i = 0; i < doc->nshapes; i++)
        for (size_t k = 0; k < doc->shapes[i].npts; k++) {
            double x = doc->shapes[i].pts[2 * k], y = doc->shapes[i].pts[2 * k + 1];
            x0 = fmin(x0, x), y0 = fmin(y0, y), x1 = fmax(x1, x), y1 = fmax(y1, y);
        }
    if (x0 <= x1) {
        doc->vb_x = x0, doc->vb_y = y0, doc->vb_w = x1 - x0, doc->vb_h = y1 - y0;
    }
}

/* ---- closed curves from pieces ----------------------------------------- */

static int needs_closed(svg_mode m)
{
    return m == SVG_MODE_FIX || m == SVG_MODE_HANDLE || m == SVG_MODE_OUTLINE;
}

/* Keep a warning about shape s (its element's location and label). */
static int add_warning(ctx *c, const svg_shape *s, const char *label, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static int add_warning(ctx *c, const svg_shape *s, const char *label, const char *fmt, ...)
{
    c->nwarnings_total++;
    if (c->nwarnings >= SVG_MAX_WARNINGS)
        return KIRI_OK;
    if (kiri_grow((void **)&c->warnings, &c->capwarnings, c->nwarnings + 1, sizeof *c->warnings))
        return kiri_error_set(c->err, KIRI_ERR_NOMEM, c->name, s->line, s->column, "out of memory");
    svg_warning *w = &c->warnings[c->nwarnings++];
    char msg[240];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    w->line = s->line;
    w->column = s->column;
    snprintf(w->message, sizeof w->message, "%s: %s", label, msg);
    return KIRI_OK;
}

/* One end of an open piece, in a grid of cells of the joining distance. */
typedef struct piece_end {
    double x, y;
    long long cx, cy;
    size_t piece; /* index into the pieces */
    int end;      /* 0: first point, 1: last */
} piece_end;

static int end_cmp(const void *a, const void *b)
{
    const piece_end *p = a, *q = b;
    if (p->cx != q->cx)
        return p->cx < q->cx ? -1 : 1;
    if (p->cy != q->cy)
        return p->cy < q->cy ? -1 : 1;
    return p->piece < q->piece ? -1 : p->piece > q->piece ? 1 : p->end - q->end;
}

static long long cell_of(double v, double eps)
{
    double q = floor(v / eps);
    return q < -4e18 ? (long long)-4e18 : q > 4e18 ? (long long)4e18 : (long long)q;
}

/* The first sorted end at or after cell (cx, cy). */
static size_t end_lower(const piece_end *e, size_t n, long long cx, long long cy)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (e[mid].cx < cx || (e[mid].cx == cx && e[mid].cy < cy))
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Pair each end with the nearest unpaired end of the same mode within eps
 * (another piece's,
 * or its own other end when the piece has 4 points or more, so that closing
 * it leaves a polygon). mate[k] is the sorted index of k's partner, or
 * SIZE_MAX. pos[2 * p + end] is the sorted index of that end. At most 64
 * ends are looked at per neighbouring cell, which bounds a pile-up of
 * coincident ends. */
static void pair_ends(const piece_end *e, size_t n, const svg_shape *const *pieces, double eps,
                      size_t *mate)
{
    for (size_t k = 0; k < n; k++)
        mate[k] = SIZE_MAX;
    for (size_t k = 0; k < n; k++) {
        if (mate[k] != SIZE_MAX)
            continue;
        size_t best = SIZE_MAX;
        double bestd = eps;
        for (long long dx = -1; dx <= 1; dx++) {
            size_t j = end_lower(e, n, e[k].cx + dx, e[k].cy - 1);
            for (int seen = 0; j < n && seen < 64 && e[j].cx == e[k].cx + dx && e[j].cy <= e[k].cy + 1;
                 j++, seen++) {
                if (j == k || mate[j] != SIZE_MAX)
                    continue;
                if (e[j].piece == e[k].piece && pieces[e[k].piece]->npts < 4)
                    continue;
                if (pieces[e[j].piece]->mode != pieces[e[k].piece]->mode)
                    continue; /* ends of one mode meet only ends of that mode */
                double d = hypot(e[j].x - e[k].x, e[j].y - e[k].y);
                if (d <= bestd) {
                    bestd = d;
                    best = j;
                }
            }
        }
        if (best != SIZE_MAX) {
            mate[k] = best;
            mate[best] = k;
        }
    }
}

/* A chain of pieces joined end to end (close_pieces lists them in order[],
 * each traversed reversed when rev[]). */
typedef struct chain {
    size_t first;  /* smallest shape index among its pieces */
    int closed;
    size_t npts;
    double *pts;   /* the joined polyline when closed */
} chain;

/* Join the open fix, handle and outline shapes whose ends meet (within the
 * flattening tolerance), one mode at a time. Closed chains replace their
 * pieces (at the first piece's place); open chains are an error when a
 * piece's mode was explicit, else a warning, and are dropped. Then elem is
 * renumbered: a joined shape is an element of its own. */
static int close_pieces(ctx *c)
{
    int st = KIRI_OK;
    size_t np = 0;
    for (size_t i = 0; i < c->nshapes; i++)
        np += needs_closed(c->shapes[i].mode) && !c->shapes[i].closed;
    if (np == 0)
        return KIRI_OK;
    double eps = c->opt->tolerance;
    size_t *idx = kiri_calloc(np, sizeof *idx);          /* piece -> shape index */
    const svg_shape **pieces = kiri_calloc(np, sizeof *pieces);
    piece_end *ends = kiri_calloc(2 * np, sizeof *ends);
    size_t *mate = kiri_calloc(2 * np, sizeof *mate), *pos = kiri_calloc(2 * np, sizeof *pos);
    size_t *chain_of = kiri_calloc(np, sizeof *chain_of); /* piece -> chain */
    size_t *order = kiri_calloc(np, sizeof *order);
    unsigned char *rev = kiri_calloc(np, 1), *seen = kiri_calloc(np, 1);
    chain *chains = kiri_calloc(np, sizeof *chains);
    size_t nchains = 0;
    svg_shape *out = NULL;
    xmlNode **outnodes = NULL;
    size_t nout = 0;
    if (!idx || !pieces || !ends || !mate || !pos || !chain_of || !order || !rev || !seen || !chains) {
        st = kiri_error_set(c->err, KIRI_ERR_NOMEM, c->name, 0, 0, "out of memory");
        goto out;
    }
    for (size_t i = 0, p = 0; i < c->nshapes; i++)
        if (needs_closed(c->shapes[i].mode) && !c->shapes[i].closed) {
            idx[p] = i;
            pieces[p] = &c->shapes[i];
            p++;
        }
    for (size_t p = 0; p < np; p++) {
        const svg_shape *sh = pieces[p];
        for (int e = 0; e < 2; e++) {
            piece_end *pe = &ends[2 * p + e];
            size_t k = e ? sh->npts - 1 : 0;
            pe->x = sh->pts[2 * k];
            pe->y = sh->pts[2 * k + 1];
            pe->cx = cell_of(pe->x, eps);
            pe->cy = cell_of(pe->y, eps);
            pe->piece = p;
            pe->end = e;
        }
    }
    qsort(ends, 2 * np, sizeof *ends, end_cmp);
    pair_ends(ends, 2 * np, pieces, eps, mate);
    for (size_t k = 0; k < 2 * np; k++)
        pos[2 * ends[k].piece + (size_t)ends[k].end] = k;

    for (size_t p0 = 0; p0 < np; p0++) {
        if (seen[p0])
            continue;
        /* back from p0's first end to the chain's start (or round to p0) */
        size_t p = p0;
        int entry = 0, cyc = 0;
        for (size_t steps = 0; steps <= np; steps++) {
            size_t m = mate[pos[2 * p + (size_t)entry]];
            if (m == SIZE_MAX)
                break;
            size_t q = ends[m].piece;
            int qe = 1 - ends[m].end; /* q is entered at its other end */
            if (q == p0 && qe == 0) {
                cyc = 1;
                break;
            }
            p = q;
            entry = qe;
        }
        if (cyc) {
            p = p0;
            entry = 0;
        }
        /* forward from there */
        size_t n = 0, first = idx[p], npts = 0;
        int any_explicit = 0;
        for (;;) {
            seen[p] = 1;
            order[n] = p;
            rev[n] = (unsigned char)entry;
            n++;
            chain_of[p] = nchains;
            first = idx[p] < first ? idx[p] : first;
            any_explicit |= pieces[p]->explicit_mode;
            npts += pieces[p]->npts;
            size_t m = mate[pos[2 * p + (size_t)(1 - entry)]];
            if (m == SIZE_MAX)
                break;
            size_t q = ends[m].piece;
            if (seen[q])
                break; /* back at the start: a cycle */
            p = q;
            entry = ends[m].end;
        }
        size_t mlast = mate[pos[2 * order[n - 1] + (size_t)(1 - rev[n - 1])]];
        int closed = mlast != SIZE_MAX && ends[mlast].piece == order[0] &&
                     ends[mlast].end == (int)rev[0];
        chain *ch = &chains[nchains++];
        ch->first = first;
        const svg_shape *fs = &c->shapes[first];
        char label[160];
        if (closed) {
            ch->pts = kiri_malloc(2 * npts * sizeof *ch->pts);
            if (!ch->pts) {
                st = kiri_error_set(c->err, KIRI_ERR_NOMEM, c->name, 0, 0, "out of memory");
                goto out;
            }
            size_t k = 0;
            for (size_t i = 0; i < n; i++) {
                const svg_shape *sh = pieces[order[i]];
                for (size_t j = 0; j < sh->npts; j++) {
                    size_t jj = rev[i] ? sh->npts - 1 - j : j;
                    double x = sh->pts[2 * jj], y = sh->pts[2 * jj + 1];
                    if (j == 0 && k > 0)
                        continue; /* the joint: the previous piece's last point */
                    ch->pts[2 * k] = x;
                    ch->pts[2 * k + 1] = y;
                    k++;
                }
            }
            k--; /* the last point is the first one again */
            ch->npts = k;
            ch->closed = k >= 3;
            if (!ch->closed)
                kiri_free(ch->pts), ch->pts = NULL;
        }
        if (ch->closed)
            continue;
        /* still open: the chain's two ends */
        const svg_shape *s0 = pieces[order[0]], *s1 = pieces[order[n - 1]];
        size_t k0 = rev[0] ? s0->npts - 1 : 0, k1 = rev[n - 1] ? 0 : s1->npts - 1;
        svg_shape_label(fs, label, sizeof label);
        const char *mode = svg_mode_name(fs->mode);
        char ends_msg[160];
        if (closed) /* a loop with no area: two pieces along one another */
            snprintf(ends_msg, sizeof ends_msg, "its pieces meet end to end but enclose no area");
        else
            snprintf(ends_msg, sizeof ends_msg, "it runs from (%g, %g) to (%g, %g)%s",
                     s0->pts[2 * k0], s0->pts[2 * k0 + 1], s1->pts[2 * k1], s1->pts[2 * k1 + 1],
                     n > 1 ? " through pieces joined end to end" : "");
        if (any_explicit) {
            xmlNode *node = c->nodes[first];
            st = elem_error(c, node, KIRI_ERR_PARSE,
                            "%s shape is not closed (%s): a %s shape %s a closed curve", mode,
                            ends_msg, mode,
                            fs->mode == SVG_MODE_OUTLINE ? "crops the sheet to"
                                                          : "selects the vertices inside");
            goto out;
        }
        elem_label(c, c->nodes[first], label, sizeof label);
        if ((st = add_warning(c, fs, label,
                              "%s shape (by its colour) is not closed (%s); left out", mode,
                              ends_msg)))
            goto out;
    }

    /* the new shape list: closed chains at their first piece, elem renumbered */
    if (!(out = kiri_calloc(c->nshapes, sizeof *out)) ||
        !(outnodes = kiri_calloc(c->nshapes, sizeof *outnodes))) {
        st = kiri_error_set(c->err, KIRI_ERR_NOMEM, c->name, 0, 0, "out of memory");
        goto out;
    }
    size_t elem = 0, prev_elem = SIZE_MAX;
    int prev_joined = 0;
    for (size_t i = 0, p = 0; i < c->nshapes; i++) {
        svg_shape *sh = &c->shapes[i];
        int piece = needs_closed(sh->mode) && !sh->closed;
        chain *ch = piece ? &chains[chain_of[p++]] : NULL;
        if (piece && (!ch->closed || ch->first != i)) {
            kiri_free(sh->pts);
            kiri_free(sh->id);
            continue;
        }
        svg_shape *o = &out[nout];
        *o = *sh;
        outnodes[nout] = c->nodes[i];
        if (piece) {
            kiri_free(o->pts);
            o->pts = ch->pts;
            o->npts = ch->npts;
            o->closed = 1;
            ch->pts = NULL;
        }
        if (nout == 0 || piece || prev_joined || sh->elem != prev_elem)
            elem += nout > 0;
        o->elem = elem;
        prev_elem = sh->elem;
        prev_joined = piece;
        nout++;
    }
    kiri_free(c->shapes);
    kiri_free(c->nodes);
    c->shapes = out;
    c->nodes = outnodes;
    c->cap = c->capnodes = c->nshapes;
    c->nshapes = nout;
    c->nelem = nout ? elem + 1 : 0;
    out = NULL;
    outnodes = NULL;
out:
    for (size_t k = 0; k < nchains; k++)
        kiri_free(chains[k].pts);
    kiri_free(out);
    kiri_free(outnodes);
    kiri_free(chains);
    kiri_free(seen);
    kiri_free(rev);
    kiri_free(order);
    kiri_free(chain_of);
    kiri_free(pos);
    kiri_free(mate);
    kiri_free(ends);
    kiri_free(pieces);
    kiri_free(idx);
    return st;
}

/* ---- parsing ---------------------------------------------------------- */

static void capture_error(xml_capture *cap, const xmlError *e)
{
    if (!cap || cap->have || !e || e->level < XML_ERR_ERROR)
        return;
    cap->have = 1;
    cap->line = e->line;
    snprintf(cap->msg, sizeof cap->msg, "%s", e->message ? e->message : "not well-formed XML");
    size_t len = strlen(cap->msg);
    while (len > 0 && (cap->msg[len - 1] == '\n' || cap->msg[len - 1] == ' '))
        cap->msg[--len] = '\0';
}

#if LIBXML_VERSION >= 21200
static void on_xml_error(void *data, const xmlError *e)
#else
static void on_xml_error(void *data, xmlErrorPtr e)
#endif
{
    xmlParserCtxtPtr pc = data;
    parse_state *ps = pc ? pc->_private : NULL;
    capture_error(ps ? &ps->cap : NULL, e);
}

/* SAX2's start of an element, then where the element starts: the parser
 * stands at the end of its start tag, and the last '<' before that is the
 * tag's own (XML allows no '<' in attribute values). Only for elements of
 * the document's own input (not of an entity's). */
static void on_start_element(void *data, const xmlChar *localname, const xmlChar *prefix,
                             const xmlChar *uri, int nb_namespaces, const xmlChar **namespaces,
                             int nb_attributes, int nb_defaulted, const xmlChar **attributes)
{
    xmlParserCtxtPtr pc = data;
    parse_state *ps = pc->_private;
    xmlNode *before = pc->node;
    xmlSAX2StartElementNs(data, localname, prefix, uri, nb_namespaces, namespaces, nb_attributes,
                          nb_defaulted, attributes);
    xmlNode *n = pc->node;
    if (!n || n == before || ps->nomem)
        return;
    if (kiri_grow((void **)&ps->elems, &ps->capelems, ps->nelems + 1, sizeof *ps->elems)) {
        ps->nomem = 1;
        xmlStopParser(pc);
        return;
    }
    elem_pos *ep = &ps->elems[ps->nelems++];
    ep->pos = SIZE_MAX;
    ep->line = 0;
    ep->column = 0;
    ep->index = 0;
    n->_private = (void *)(uintptr_t)ps->nelems;
    xmlParserInputPtr in = pc->input;
    if (pc->inputNr != 1 || !in || !in->cur || !in->base || in->cur < in->base)
        return;
    const xmlChar *p = in->cur;
    long nl = 0;
    while (p > in->base && *p != '<') {
        p--;
        nl += *p == '\n';
    }
    if (*p != '<')
        return;
    ep->pos = (size_t)in->consumed + (size_t)(p - in->base);
    ep->line = in->line - nl > 0 ? in->line - nl : 0;
}

static void init_doc_result(ctx *c, svg_doc *doc)
{
    doc->shapes = c->shapes;
    doc->nshapes = c->nshapes;
    c->shapes = NULL;
    c->nshapes = c->cap = 0;
    doc->warnings = c->warnings;
    doc->nwarnings = c->nwarnings;
    doc->nwarnings_total = c->nwarnings_total;
    doc->nignored = c->nignored;
    c->warnings = NULL;
    c->nwarnings = c->capwarnings = 0;
}

static void ctx_free(ctx *c)
{
    for (size_t i = 0; i < c->nshapes; i++) {
        kiri_free(c->shapes[i].pts);
        kiri_free(c->shapes[i].id);
    }
    kiri_free(c->shapes);
    c->shapes = NULL;
    c->nshapes = 0;
    kiri_free(c->nodes);
    c->nodes = NULL;
    kiri_free(c->warnings);
    c->warnings = NULL;
    svgb_free(&c->b);
    svgc_free(&c->css);
    for (size_t i = 0; i < c->nids; i++)
        xmlFree(c->ids[i].id);
    kiri_free(c->ids);
    c->ids = NULL;
    c->nids = 0;
}

int svg_parse_memory(const char *buf, size_t len, const char *name, const svg_options *opt,
                     svg_doc **out, kiri_error *err)
{
    int st = KIRI_OK;
    svg_options defaults = svg_options_default();
    xmlParserCtxtPtr pc = NULL;
    xmlDocPtr xd = NULL;
    svg_doc *doc = NULL;
    parse_state ps;
    memset(&ps, 0, sizeof ps);
    ctx c;
    memset(&c, 0, sizeof c);
    if (out)
        *out = NULL;
    kiri_error_clear(err);
    if (!opt)
        opt = &defaults;
    c.name = name;
    c.opt = opt;
    c.err = err;
    svgb_init(&c.b, opt->tolerance, opt->max_points);
    if (!out || (!buf && len)) {
        st = kiri_error_set(err, KIRI_ERR_INVALID, name, 0, 0, "svg_parse_memory: no buffer or output");
        goto out;
    }
    if (!(opt->tolerance > 0) || !isfinite(opt->tolerance)) {
        st = kiri_error_set(err, KIRI_ERR_RANGE, name, 0, 0,
                            "flattening tolerance must be a positive number, not %g", opt->tolerance);
        goto out;
    }
    if (len > INT_MAX) {
        st = kiri_error_set(err, KIRI_ERR_RANGE, name, 0, 0, "file too large (%zu bytes)", len);
        goto out;
    }
    if (len == 0) {
        st = kiri_error_set(err, KIRI_ERR_PARSE, name, 0, 0, "Document is empty");
        goto out;
    }
    xmlInitParser();
    pc = xmlCreateMemoryParserCtxt(buf, (int)len);
    if (!pc) {
        st = kiri_error_set(err, KIRI_ERR_NOMEM, name, 0, 0, "out of memory");
        goto out;
    }
    /* No network, no DTD loading, no entity substitution (no NOENT), and
     * errors reach only our handler: libxml2 prints nothing. */
    xmlCtxtUseOptions(pc, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
    pc->_private = &ps;
    c.ps = &ps;
    pc->sax->serror = on_xml_error;
    pc->sax->startElementNs = on_start_element;
    c.pc = pc;
    xmlParseDocument(pc);
    /* columns come from the file's bytes, unless the parser recoded them */
    if (!pc->input || !pc->input->buf || !pc->input->buf->encoder)
        find_columns(&ps, buf, len);
    xd = pc->myDoc;
    pc->myDoc = NULL;
    if (ps.nomem) {
        st = kiri_error_set(err, KIRI_ERR_NOMEM, name, 0, 0, "out of memory");
        goto out;
    }
    if (!ps.cap.have && (!xd || !pc->wellFormed))
        capture_error(&ps.cap, xmlCtxtGetLastError(pc));
    if (!xd || !pc->wellFormed) {
        st = kiri_error_set(err, KIRI_ERR_PARSE, name, ps.cap.have ? ps.cap.line : 0, 0, "%s",
                            ps.cap.have ? ps.cap.msg : "not well-formed XML");
        goto out;
    }
    xmlNode *root = xmlDocGetRootElement(xd);
    if (!root || !is_svg_element(root) || strcmp((const char *)root->name, "svg")) {
        st = kiri_error_set(err, KIRI_ERR_PARSE, name, root ? node_line(&c, root) : 0, 0,
                            "the root element is <%s>, not <svg>",
                            root ? (const char *)root->name : "(none)");
        goto out;
    }
    doc = kiri_calloc(1, sizeof *doc);
    if (!doc) {
        st = kiri_error_set(err, KIRI_ERR_NOMEM, name, 0, 0, "out of memory");
        goto out;
    }
    /* Document-wide tables before the drawing walk: a class rule applies
     * to elements before its <style>, and a <use> may refer forward. */
    if ((st = read_viewport(&c, root, doc)) || (st = collect_css(&c, root)) ||
        (st = collect_ids(&c, root)))
        goto out;
    if (c.nids)
        qsort(c.ids, c.nids, sizeof *c.ids, id_cmp);
    /* SVG's initial values: no stroke, black fill, identity transform */
    inh top;
    memset(&top, 0, sizeof top);
    top.m[0] = top.m[3] = 1.0;
    top.stroke.kind = SVG_PAINT_NONE;
    top.fill.kind = SVG_PAINT_COLOR;
    top.fill.rgb = 0x000000;
    /* the root's own style and mode are inherited; its transform is not read */
    int hidden = 0;
    if ((st = element_style(&c, root, &top, &hidden)))
        goto out;
    memset(top.m, 0, sizeof top.m);
    top.m[0] = top.m[3] = 1.0;
    if ((!hidden && (st = walk(&c, root, &top))) || (st = close_pieces(&c)))
        goto out;
    init_doc_result(&c, doc);
    if (!doc->has_viewbox)
        bounding_box(doc);
    *out = doc;
    doc = NULL;
out:
    svg_doc_free(&doc);
    ctx_free(&c);
    if (xd)
        xmlFreeDoc(xd);
    if (pc)
        xmlFreeParserCtxt(pc);
    kiri_free(ps.elems);
    return st;
}

int svg_parse_file(const char *path, const svg_options *opt, svg_doc **out, kiri_error *err)
{
    kiri_error_clear(err);
    int st = KIRI_OK;
    char *buf = NULL;
    size_t len = 0, cap = 0;
    FILE *f = NULL;
    if (out)
        *out = NULL;
    if (!path) {
        st = kiri_fail(err, KIRI_ERR_INVALID, "svg_parse_file: no path");
        goto out;
    }
    f = fopen(path, "rb");
    if (!f) {
        st = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot open: %s", strerror(errno));
        goto out;
    }
    for (;;) {
        if (kiri_grow((void **)&buf, &cap, len + 65536, 1)) {
            st = kiri_error_set(err, KIRI_ERR_NOMEM, path, 0, 0, "out of memory");
            goto out;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            if (ferror(f)) {
                st = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "read error: %s", strerror(errno));
                goto out;
            }
            break;
        }
    }
    st = svg_parse_memory(buf, len, path, opt, out, err);
out:
    if (f)
        fclose(f);
    kiri_free(buf);
    return st;
}

int svg_parse_path_data(const char *d, double tol, size_t max_points, svg_doc **out,
                        kiri_error *err)
{
    int st = KIRI_OK;
    svg_options opt = svg_options_default();
    svg_doc *doc = NULL;
    size_t np = 0, off = 0;
    svgb_poly *polys = NULL;
    svgb b;
    char msg[200];
    svgb_init(&b, tol, max_points ? max_points : opt.max_points);
    if (out)
        *out = NULL;
    kiri_error_clear(err);
    if (!d || !out) {
        st = kiri_fail(err, KIRI_ERR_INVALID, "svg_parse_path_data: no data or output");
        goto out;
    }
    if (!(tol > 0) || !isfinite(tol)) {
        st = kiri_fail(err, KIRI_ERR_RANGE, "flattening tolerance must be a positive number, not %g", tol);
        goto out;
    }
    st = svgp_parse_d(&b, d, &off, msg, sizeof msg);
    if (st == KIRI_ERR_PARSE || st == KIRI_ERR_NUMERIC || st == KIRI_ERR_RANGE) {
        kiri_error_set(err, st, NULL, 0, (long)off + 1, "bad path data at offset %zu in d: %s", off, msg);
        goto out;
    }
    if (st) {
        kiri_fail(err, st, "out of memory");
        goto out;
    }
    doc = kiri_calloc(1, sizeof *doc);
    polys = svgb_take(&b, &np);
    if (!doc || (np && !(doc->shapes = kiri_calloc(np, sizeof *doc->shapes)))) {
        st = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
        goto out;
    }
    for (size_t i = 0; i < np; i++) {
        svg_shape *s = &doc->shapes[i];
        s->mode = SVG_MODE_CUT;
        s->closed = polys[i].closed;
        s->tag = "path";
        s->npts = polys[i].n;
        s->pts = polys[i].pts;
        polys[i].pts = NULL;
    }
    doc->nshapes = np;
    bounding_box(doc);
    *out = doc;
    doc = NULL;
out:
    for (size_t i = 0; i < np; i++)
        kiri_free(polys[i].pts);
    kiri_free(polys);
    svg_doc_free(&doc);
    svgb_free(&b);
    return st;
}

int svg_parse_transform(const char *s, double m[6], kiri_error *err)
{
    kiri_error_clear(err);
    size_t off = 0;
    char msg[200];
    int st = svgp_parse_transform(s ? s : "", m, &off, msg, sizeof msg);
    if (st)
        kiri_error_set(err, st, NULL, 0, (long)off + 1, "bad transform at offset %zu: %s", off, msg);
    return st;
}
