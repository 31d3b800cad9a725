/* svg_css.h - internal to the SVG reader: the small part of CSS that SVG files
 * use for paint (Illustrator's <style>.cls-1{stroke:#f00}</style>), and style declarations. */
#ifndef KIRI_SVG_CSS_H
#define KIRI_SVG_CSS_H

#include <stddef.h>

/* One rule ".name { declarations }"; a selector list makes one rule each. */
typedef struct svgc_rule {
    char *cls;
    char *decls;
} svgc_rule;

typedef struct svgc_sheet {
    svgc_rule *rules; /* in source order */
    size_t n, cap;
} svgc_sheet;

/* Add the class rules of a style sheet's text to sh. Other selectors,
 * @-rules and comments are skipped; malformed text is skipped, not an
 * error. Returns KIRI_OK or KIRI_ERR_NOMEM. */
int svgc_parse(svgc_sheet *sh, const char *text);
void svgc_free(svgc_sheet *sh);

/* The value of the last `prop: value` declaration in decls ("a:b; c:d"),
 * trimmed, !important dropped, copied (truncated) into buf. Returns 1 when
 * found. */
int svgc_decl_get(const char *decls, const char *prop, char *buf, size_t size);

/* The value of prop from the last rule (in source order) whose class is one
 * of the whitespace-separated tokens of cls. Returns 1 when found. */
int svgc_lookup(const svgc_sheet *sh, const char *cls, const char *prop, char *buf, size_t size);

#endif
