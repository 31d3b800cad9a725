/* svg.h - the SVG pattern reader: an SVG subset (parsed with libxml2) turned into
 * flattened polylines in the root viewBox's user units, each tagged with a mode. */
#ifndef KIRI_SVG_H
#define KIRI_SVG_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"

/* What a shape does to the sheet. SVG_MODE_IGNORE (also spelt SVG_MODE_SKIP)
 * only appears in the colour table / unmatched_mode / data-kiri="ignore":
 * such shapes are not returned. */
typedef enum svg_mode {
    SVG_MODE_SKIP = -1,
    SVG_MODE_IGNORE = SVG_MODE_SKIP,
    SVG_MODE_CUT = 0, /* cut along the curve (walk mode), the default */
    SVG_MODE_CLAMP,   /* cut along the nearest existing edges */
    SVG_MODE_FOLD,    /* insert the edges, mark them as creases, no cut */
    SVG_MODE_FIX,     /* closed shape: the vertices inside are fixed */
    SVG_MODE_HANDLE,  /* closed shape: the vertices inside are a handle */
    SVG_MODE_OUTLINE  /* closed shape: the sheet is cropped to it (cut along
                         it, what lies outside dropped) */
} svg_mode;
/* The number of modes a shape can carry (CUT .. OUTLINE): a count per mode
 * fits in an array this long, indexed by the mode. */
#define SVG_MODE_COUNT (SVG_MODE_OUTLINE + 1)

/* "cut", "clamp", "fold", "fix", "handle", "outline", "ignore" (for IGNORE). */
const char *svg_mode_name(svg_mode mode);
/* Inverse of svg_mode_name; returns 0, or -1 when s names no mode. */
int svg_mode_from_name(const char *s, svg_mode *mode);

#define SVG_MAX_COLOR_RULES 32

typedef struct svg_color_rule {
    uint32_t rgb; /* 0xRRGGBB */
    svg_mode mode;
} svg_color_rule;

/* How shapes are flattened and how colours become modes.
 *
 * Mode of a shape, first rule that applies:
 *  1. the nearest element (the shape itself, then its ancestors) carrying a
 *     data-kiri="cut|clamp|fold|fix|handle|outline|ignore" attribute or a class token
 *     naming a mode ("cut" or "kiri-cut", ...; data-kiri beats class on the
 *     same element). An unknown data-kiri value is an error.
 *  2. its stroke colour, when the stroke is not none (stroke and fill inherit
 *     from parent groups; a style="stroke:..." property beats a <style>
 *     sheet class rule, which beats the stroke attribute, as in CSS);
 *  3. its fill colour, when it has no stroke (SVG's default paint is fill
 *     black, stroke none, so a bare hand-written <path d=".."/> uses black);
 *  4. unmatched_mode.
 * A colour selects the table rule with the same colour, else the rule nearest
 * in RGB (Euclidean, 0..255 per channel) within color_distance, else
 * unmatched_mode. Paints that are not colours (url(#..), currentColor) are
 * unmatched. */
typedef struct svg_options {
    /* Largest distance between a flattened polyline and its true curve
     * (points and segment midpoints), in the units of the output points:
     * root viewBox user units, after every element transform. > 0. */
    double tolerance;
    svg_color_rule colors[SVG_MAX_COLOR_RULES];
    size_t ncolors;
    double color_distance;
    svg_mode unmatched_mode;
    /* A document that would flatten to more points than this (or take more
     * than 4x as many curve subdivision steps) is refused (KIRI_ERR_RANGE):
     * guards against a tolerance far too fine for the drawing. */
    size_t max_points;
} svg_options;

/* tolerance 0.1, color_distance 64, unmatched_mode CUT, max_points 2^22,
 * colours: red #ff0000 and black #000000 cut, blue #0000ff fold,
 * lime #00ff00 and green #008000 fix, magenta #ff00ff handle. */
svg_options svg_options_default(void);
/* Add a colour rule or change the mode of an existing one. Returns 0, or -1
 * when the table is full. */
int svg_options_set_color(svg_options *opt, uint32_t rgb, svg_mode mode);
/* The same from words, as a user types them: color is a CSS colour (a name,
 * #rgb, #rrggbb, rgb(r,g,b), rgb(r%,g%,b%); svg_parse_color's forms, "none"
 * is not a colour) and mode a word svg_mode_from_name reads. The rule
 * matches as any table rule does (that colour exactly, or the nearest
 * within color_distance), so "green" does not cover lime #00ff00: name the
 * colour the file uses. KIRI_ERR_PARSE for a bad colour or mode (the
 * message quotes it), KIRI_ERR_RANGE when the table is full; opt is
 * unchanged on error. */
int svg_options_set_color_words(svg_options *opt, const char *color, const char *mode,
                                kiri_error *err);
/* "COLOR=MODE" (kiri cut --color) split at its last '=' and passed to
 * svg_options_set_color_words; no '=' is KIRI_ERR_PARSE. */
int svg_options_parse_color_arg(svg_options *opt, const char *arg, kiri_error *err);

/* One polyline. The subpaths of one element become consecutive shapes that
 * share elem, line, id and mode. Consecutive duplicate points are dropped; a
 * closed polyline does not repeat its first point (the closing segment is
 * implied), and has at least 3 points. Every shape has at least 2 points. */
typedef struct svg_shape {
    svg_mode mode;
    int closed;
    long line;       /* line of the element in the file, 0 when unknown */
    long column;     /* column of its '<' (1-based, in characters), 0 when unknown */
    char *id;        /* the element's id attribute, NULL when it has none */
    const char *tag; /* "path", "rect", "circle", ... (static storage) */
    size_t index;    /* the element among the file's drawable elements (path,
                        rect, circle, ellipse, line, polyline, polygon) in
                        document order, 1-based; 0 when unknown */
    size_t elem;     /* the source element: 0, 1, 2, ... over the elements
                        that gave shapes, in document order */
    int explicit_mode; /* 1: data-kiri or a class (on it or an ancestor) gave
                          the mode; 0: a colour or unmatched_mode did */
    size_t npts;
    double *pts;     /* 2 * npts values: x0 y0 x1 y1 ... */
} svg_shape;

/* How errors and warnings name an element: `<path id="anchor">` when it has
 * an id, else `<line> #212` (its index). Writes at most size bytes (always
 * terminated when size > 0); returns buf. */
char *svg_shape_label(const svg_shape *s, char *buf, size_t size);

/* Something the parse left out or changed and the user should hear of, at
 * an element: a colour-derived fix, handle or outline shape that is open.
 * message begins with the element (`<line> #212 (x1=70.7, y1=317.3): `). */
typedef struct svg_warning {
    long line, column; /* as in svg_shape, 0 when unknown */
    char message[320];
} svg_warning;

/* At most this many warnings are kept (svg_doc.nwarnings); the rest are
 * only counted. */
#define SVG_MAX_WARNINGS 100

/* A parsed document; owns its shapes. Free with svg_doc_free.
 * The viewBox is the root's viewBox when it has a valid one. Without one:
 * 0 0 width height when both are absolute lengths (converted to px, the user
 * unit), else the bounding box of all points (has_viewbox 0, 0 0 0 0 when
 * there are none). The physical size is known (has_size) when width and
 * height are absolute lengths (px = 1/96 in, pt, pc, mm, cm, in, unitless =
 * px), or one of them is and the viewBox gives the aspect; percentages and
 * em/ex leave it unknown. Nested <svg> elements are read as plain groups
 * (their x, y and viewBox are ignored), as are <a> and <switch>; a transform
 * on the root <svg> is ignored (points stay in viewBox units). Of <style>
 * sheets (type text/css) only lone-class rules ".name { ... }" are read, as
 * Illustrator writes them; a property's value comes from the style attribute,
 * else the last matching class rule, else the presentation attribute. */
typedef struct svg_doc {
    double vb_x, vb_y, vb_w, vb_h;
    int has_viewbox;
    double width_mm, height_mm;
    int has_size;
    size_t nshapes;
    svg_shape *shapes;
    size_t nignored;        /* polylines left out by mode ignore */
    size_t nwarnings;       /* warnings kept, <= SVG_MAX_WARNINGS */
    size_t nwarnings_total; /* warnings raised, kept or not */
    svg_warning *warnings;  /* in document order */
} svg_doc;

/* Parse an SVG document held in memory. name is used in error records (may be
 * NULL). opt NULL means svg_options_default(). On success *out is a new
 * document; on error *out is NULL and err says what and where.
 *
 * An error about an element has the line and column where the element
 * starts (its '<'; the column counts characters, so a file of one long
 * line is still navigable) and a message that begins with the element:
 * `<path id="anchor">: ` when it has an id, else its tag, its index among
 * the drawable elements and its first coordinates as written:
 * `<line> #212 (x1=70.7, y1=317.3): `. Then:
 *  - not well-formed XML: KIRI_ERR_PARSE, file, line and libxml2's message
 *    (no element);
 *  - bad path data: KIRI_ERR_PARSE, "bad path data at offset N in d: ..."
 *    with N the 0-based byte offset into the attribute value as XML
 *    delivers it (after attribute-value normalisation: a newline or tab
 *    counts as one space, character and entity references are expanded);
 *    a coordinate that overflows only after the element's transform gives
 *    KIRI_ERR_NUMERIC, same message form;
 *  - bad points / transform / length / viewBox / data-kiri: KIRI_ERR_PARSE
 *    with a message naming the attribute;
 *  - a fix, handle or outline shape that is open, when data-kiri or a class
 *    gave its mode: KIRI_ERR_PARSE "fix shape is not closed: ...";
 *  - too many points: KIRI_ERR_RANGE; out of memory: KIRI_ERR_NOMEM.
 *
 * Closed curves from pieces: open fix, handle and outline shapes (of one
 * mode) whose ends meet within the flattening tolerance are joined, as
 * tools that draw an outline as many <line> elements need; a chain that
 * comes back to its start becomes one closed shape (the element, line and
 * id of its first piece in document order, an elem of its own). A chain
 * still open is an error as above when a piece's mode was explicit, else a
 * warning in doc->warnings naming the first piece and the chain's two
 * ends, and the chain is left out. The parse never prints.
 *
 * The parse never touches the network, loads no DTD and substitutes no
 * external entities. Unknown elements and attributes are skipped, as are
 * defs, clipPath, mask, symbol, marker, pattern, metadata, style, text,
 * elements outside the SVG namespace (sodipodi:, inkscape:) and anything with
 * display:none. <use href="#id"> (or xlink:href; Inkscape's clones) draws the
 * element with that id in this document (a <symbol> as a group) under the
 * use's transform, then translate(x, y), with the use's style; each drawn
 * instance is its own elem. A use nested more than 16 deep (a cycle) is
 * KIRI_ERR_PARSE; more than 250000 elements drawn is KIRI_ERR_RANGE. */
int svg_parse_memory(const char *buf, size_t len, const char *name, const svg_options *opt,
                     svg_doc **out, kiri_error *err);
/* Read the file and parse it as svg_parse_memory does (name = path). */
int svg_parse_file(const char *path, const svg_options *opt, svg_doc **out, kiri_error *err);

/* Flatten one path's d attribute alone (identity transform, tolerance tol,
 * at most max_points points; 0 means the svg_options_default() limit).
 * The result's shapes are mode CUT, line 0, elem 0; its viewBox is the
 * bounding box (has_viewbox 0). An empty d gives a document with no shapes.
 * Errors as svg_parse_memory, with no file and line 0. */
int svg_parse_path_data(const char *d, double tol, size_t max_points, svg_doc **out,
                        kiri_error *err);

/* Parse a transform list into m = {a b c d e f} (x' = a x + c y + e,
 * y' = b x + d y + f). An empty string gives the identity. */
int svg_parse_transform(const char *s, double m[6], kiri_error *err);

typedef enum svg_paint_kind {
    SVG_PAINT_NONE = 0,  /* "none" or "transparent" */
    SVG_PAINT_COLOR = 1, /* a colour, stored in *rgb */
    SVG_PAINT_OTHER = 2  /* url(...), currentColor, unparseable */
} svg_paint_kind;

/* Read a paint value: #rgb, #rrggbb (#rgba and #rrggbbaa: alpha ignored),
 * rgb(r,g,b), rgb(r%,g%,b%), rgba(...), the CSS named colours, none. */
svg_paint_kind svg_parse_color(const char *s, uint32_t *rgb);

/* Free a document and set *doc to NULL. Accepts NULL and *doc == NULL. */
void svg_doc_free(svg_doc **doc);

#endif
