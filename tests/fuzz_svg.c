/* fuzz_svg.c - libFuzzer target for the SVG reader and the path data parser:
 * any bytes give a document whose points are finite, or an error, never a crash. */
#include "svg/svg.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* What any successful parse must satisfy: finite points, no duplicates,
 * fix/handle/outline shapes closed, elements numbered in order, warnings
 * within their bound and each with a message. */
static void check_doc(const svg_doc *d)
{
    for (size_t i = 0; i < d->nshapes; i++) {
        const svg_shape *s = &d->shapes[i];
        if (s->npts < 2 || (s->closed && s->npts < 3) || !s->pts || !s->tag)
            abort();
        if (s->mode < SVG_MODE_CUT || s->mode >= SVG_MODE_COUNT)
            abort();
        if ((s->mode == SVG_MODE_FIX || s->mode == SVG_MODE_HANDLE || s->mode == SVG_MODE_OUTLINE) &&
            !s->closed)
            abort();
        if (i > 0 && s->elem != d->shapes[i - 1].elem && s->elem != d->shapes[i - 1].elem + 1)
            abort();
        if ((i == 0 && s->elem != 0) || s->line < 0 || s->column < 0)
            abort();
        for (size_t k = 0; k < 2 * s->npts; k++)
            if (!isfinite(s->pts[k]))
                abort();
        for (size_t k = 1; k < s->npts; k++)
            if (s->pts[2 * k] == s->pts[2 * k - 2] && s->pts[2 * k + 1] == s->pts[2 * k - 1])
                abort(); /* consecutive duplicates are dropped */
    }
    if (!isfinite(d->vb_x) || !isfinite(d->vb_y) || !(d->vb_w >= 0) || !(d->vb_h >= 0))
        abort();
    if (d->nwarnings > SVG_MAX_WARNINGS || d->nwarnings > d->nwarnings_total ||
        (d->nwarnings < d->nwarnings_total && d->nwarnings != SVG_MAX_WARNINGS))
        abort();
    for (size_t i = 0; i < d->nwarnings; i++)
        if (!d->warnings[i].message[0] || !memchr(d->warnings[i].message, '\0', sizeof d->warnings[i].message))
            abort();
}

/* An even first byte (every '<'-led SVG file) feeds the whole input to the
 * SVG reader; an odd one feeds the rest, as a string, to the path parser.
 * tests/test_svg.c replays tests/regress/svg/ the same way. */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    svg_doc *d = NULL;
    kiri_error e;
    int rc;
    svg_options o = svg_options_default();
    o.max_points = 1 << 14; /* keep each input fast */
    if (size > 1 && (data[size - 1] & 2)) { /* the last byte picks another colour table */
        svg_options_parse_color_arg(&o, "red=outline", NULL);
        svg_options_parse_color_arg(&o, "rgb(0,255,0)=ignore", NULL);
        svg_options_parse_color_arg(&o, "blue=handle", NULL);
        svg_options_parse_color_arg(&o, "black=fix", NULL);
    }
    if (size == 0 || (data[0] & 1) == 0) {
        rc = svg_parse_memory((const char *)data, size, "fuzz.svg", &o, &d, &e);
    } else {
        char *s = malloc(size);
        if (!s)
            return 0;
        memcpy(s, data + 1, size - 1);
        s[size - 1] = '\0';
        rc = svg_parse_path_data(s, 0.05, 1 << 14, &d, &e);
        free(s);
    }
    if (rc == KIRI_OK) {
        if (!d)
            abort();
        check_doc(d);
    } else if (d || e.status != rc || !e.message[0]) {
        abort();
    }
    svg_doc_free(&d);
    return 0;
}
