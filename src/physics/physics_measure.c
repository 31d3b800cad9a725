/* physics_measure.c - a solved sheet measured against its rest plane: edge
 * strain, face area error and handle shortfall, the same for every material. */
#include "physics/physics_measure.h"

#include "base/vec3.h"

#include <math.h>
#include <string.h>

/* The length of face f's vector area at positions x (3D) or at rest (2D). */
static double face_area(const mesh *m, uint32_t f, const double *x)
{
    double s[3] = {0, 0, 0}, rest2 = 0;
    MESH_FOR_FACE_HE(m, f, h)
    {
        uint32_t a = mesh_he_from(m, h), b = m->he_to[h];
        if (x) {
            double c[3];
            cross3(&x[3 * (size_t)a], &x[3 * (size_t)b], c);
            for (int k = 0; k < 3; k++)
                s[k] += c[k];
        } else {
            const double *ra = &m->rest[2 * (size_t)a], *rb = &m->rest[2 * (size_t)b];
            rest2 += cross2(ra[0], ra[1], rb[0], rb[1]);
        }
    }
    return x ? 0.5 * norm3(s) : 0.5 * fabs(rest2);
}

int physics_measure_shape(const mesh *m, const double *x, const uint32_t *handles,
                          size_t n_handles, const double *targets, double pull_length,
                          physics_measure *out, kiri_error *err)
{
    kiri_error_clear(err);
    physics_measure r;
    memset(&r, 0, sizeof r);
    if (!x)
        x = m->x;
    for (size_t k = 0; k < n_handles; k++)
        if (handles[k] >= m->nv || mesh_vertex_deleted(m, handles[k]))
            return kiri_fail(err, KIRI_ERR_INVALID, "handle vertex %u is not in the mesh", handles[k]);

    double mean = mesh_mean_edge_rest_length(m);
    double len_tol = 1e-12 * mean, area_tol = 1e-12 * mean * mean;
    for (uint32_t e = 0; e < mesh_edge_slots(m); e++) {
        if (mesh_edge_deleted(m, e))
            continue;
        uint32_t a = m->he_to[2 * e], b = m->he_to[2 * e + 1];
        const double *ra = &m->rest[2 * (size_t)a], *rb = &m->rest[2 * (size_t)b];
        double L = hypot(ra[0] - rb[0], ra[1] - rb[1]);
        if (!(L > len_tol)) {
            r.degenerate_edges++;
            continue;
        }
        double d[3];
        sub3(&x[3 * (size_t)a], &x[3 * (size_t)b], d);
        double strain = norm3(d) / L - 1;
        if (fabs(strain) > r.max_edge_error) {
            r.max_edge_error = fabs(strain);
            r.max_strain = strain;
        }
    }
    for (uint32_t f = 0; f < m->nf; f++) {
        if (mesh_face_deleted(m, f))
            continue;
        double A0 = face_area(m, f, NULL);
        if (!(A0 > area_tol)) {
            r.degenerate_faces++;
            continue;
        }
        double err_f = fabs(face_area(m, f, x) / A0 - 1);
        if (err_f > r.max_area_error)
            r.max_area_error = err_f;
    }
    for (size_t k = 0; k < n_handles; k++) {
        double d[3];
        sub3(&x[3 * (size_t)handles[k]], &targets[3 * k], d);
        double dist = norm3(d);
        if (dist > r.handle_distance)
            r.handle_distance = dist;
    }
    r.handle_distance_rel = pull_length > 0 ? r.handle_distance / pull_length : 0;
    *out = r;
    return KIRI_OK;
}
