/* map_svg.c - reading an SVG pattern for a given mesh: the flattening
 * tolerance follows the mesh's edge length through the fit's scale. */
#include "map/map.h"

#include <math.h>
#include <stdio.h>

/* The fit's length scale (user unit -> rest plane): sqrt |det| of its linear part. */
static double fit_scale(const double t[6]) { return sqrt(fabs(t[0] * t[3] - t[1] * t[2])); }

int map_read_svg(const mesh *m, const char *path, const svg_options *base,
                 const map_options *opt, svg_doc **out, kiri_error *err)
{
    kiri_error_clear(err);
    int rc;
    map_options o = opt ? *opt : map_options_default();
    svg_options so = base ? *base : svg_options_default();
    svg_doc *probe = NULL;
    double t[6], L = mesh_mean_edge_rest_length(m);
    *out = NULL;
    if (!(o.tolerance > 0) || !isfinite(o.tolerance))
        return kiri_error_set(err, KIRI_ERR_RANGE, path, 0, 0,
                              "the flattening tolerance must be > 0");
    if (!(L > 0))
        return kiri_fail(err, KIRI_ERR_INVALID, "the mesh has no edges to place a pattern on");
    if (!o.has_transform) {
        /* a first, coarse read to learn the viewBox; coarser again if even
         * the caller's tolerance gives too many points for that */
        rc = svg_parse_file(path, &so, &probe, err);
        if (rc == KIRI_ERR_RANGE) {
            svg_options coarse = so;
            coarse.tolerance = so.tolerance * 1000;
            rc = svg_parse_file(path, &coarse, &probe, err);
        }
        if (rc)
            return rc;
        if (probe->nshapes == 0) { /* nothing to place: no fit needed */
            *out = probe;
            return KIRI_OK;
        }
    }
    rc = map_fit(m, probe, &o, t, err);
    if (rc) {
        if (err && !err->file[0])
            snprintf(err->file, sizeof err->file, "%s", path);
        svg_doc_free(&probe);
        return rc;
    }
    so.tolerance = o.tolerance * L / fit_scale(t);
    if (!(so.tolerance > 0) || !isfinite(so.tolerance)) {
        svg_doc_free(&probe);
        return kiri_error_set(err, KIRI_ERR_RANGE, path, 0, 0,
                              "no usable flattening tolerance for this pattern on this mesh");
    }
    svg_doc_free(&probe);
    return svg_parse_file(path, &so, out, err);
}
