/* svg_path.h - internal to the SVG reader: numbers, transform lists, path data,
 * and the builder that transforms and flattens geometry into polylines. */
#ifndef KIRI_SVG_PATH_H
#define KIRI_SVG_PATH_H

#include <stddef.h>

/* One finished polyline, in output coordinates. */
typedef struct svgb_poly {
    double *pts; /* 2 * n values, owned */
    size_t n;
    int closed;
} svgb_poly;

/* Accumulates the polylines of one element; the caller takes them with
 * svgb_take after each element. Local coordinates go through m. */
typedef struct svgb {
    double m[6];
    double tol;
    size_t max_points;
    size_t total_points; /* over the whole document */
    size_t steps;        /* cubic bisection steps over the whole document */
    svgb_poly *polys;
    size_t npolys, cappolys;
    double *cur; /* the subpath in progress */
    size_t ncur, capcur;
    int open;      /* a subpath is in progress */
    double lx, ly; /* current point, local coordinates */
} svgb;

void svgb_init(svgb *b, double tol, size_t max_points);
void svgb_free(svgb *b);
void svgb_set_matrix(svgb *b, const double m[6]);
/* The calls below return KIRI_OK, KIRI_ERR_NOMEM, KIRI_ERR_RANGE (too many
 * points) or KIRI_ERR_NUMERIC (a point is not finite after the transform). */
int svgb_move(svgb *b, double x, double y);
int svgb_line(svgb *b, double x, double y);
int svgb_cubic(svgb *b, double x1, double y1, double x2, double y2, double x, double y);
/* Endpoint-parameterised elliptic arc from the current point (SVG 1.1 F.6);
 * phi in degrees. */
int svgb_arc(svgb *b, double rx, double ry, double phi, int large, int sweep, double x, double y);
/* Arc of the ellipse centred (cx, cy), radii rx ry, rotation 0, from angle t0
 * over dt radians (the current point must be its start). */
int svgb_ellipse_arc(svgb *b, double cx, double cy, double rx, double ry, double t0, double dt);
int svgb_close(svgb *b);
/* Finish the subpath in progress (if any) as open. */
int svgb_end(svgb *b);
/* Hand the finished polylines to the caller (who frees each pts and the
 * array with kiri_free) and start an empty list. */
svgb_poly *svgb_take(svgb *b, size_t *n);

/* Scan an SVG number at s + *pos (sign, digits, fraction, exponent; no
 * leading whitespace). Returns 1 and advances *pos, 0 when there is no number
 * there, -1 when it is out of range (infinite); *pos is left unchanged on 0
 * and -1. Locale independent. */
int svgp_number(const char *s, size_t *pos, double *v);
/* Skip SVG whitespace, then at most one comma and whitespace after it. */
void svgp_skip_comma_wsp(const char *s, size_t *pos);
void svgp_skip_wsp(const char *s, size_t *pos);

/* Parse path data into b. On error returns KIRI_ERR_PARSE (bad data), or
 * KIRI_ERR_NUMERIC / KIRI_ERR_RANGE from the builder, each with *off and msg
 * set, or KIRI_ERR_NOMEM. */
int svgp_parse_d(svgb *b, const char *d, size_t *off, char *msg, size_t msgsize);
/* Parse a transform list into m. KIRI_ERR_PARSE with *off and msg on error. */
int svgp_parse_transform(const char *s, double m[6], size_t *off, char *msg, size_t msgsize);

#endif
