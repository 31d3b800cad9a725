/* fixtures.c - tiny hand-built meshes shared by the tests, and their random numbers.
 * Built through mesh_build, so they exercise the same path as real input. */
#include "fixtures.h"

#include "base/alloc.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int fixture_quad_grid(mesh *m, int nx, int ny)
{
    int rc = KIRI_ERR_NOMEM;
    size_t nv = (size_t)(nx + 1) * (size_t)(ny + 1), nf = (size_t)nx * (size_t)ny;
    double *x = kiri_malloc(3 * nv * sizeof *x);
    size_t *start = kiri_malloc((nf + 1) * sizeof *start);
    uint32_t *fv = kiri_malloc(4 * nf * sizeof *fv);
    if (!x || !start || !fv)
        goto out;
    for (int j = 0; j <= ny; j++)
        for (int i = 0; i <= nx; i++) {
            size_t v = (size_t)j * (size_t)(nx + 1) + (size_t)i;
            x[3 * v] = i;
            x[3 * v + 1] = j;
            x[3 * v + 2] = 0;
        }
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            size_t f = (size_t)j * (size_t)nx + (size_t)i;
            uint32_t v0 = (uint32_t)(j * (nx + 1) + i);
            start[f] = 4 * f;
            fv[4 * f] = v0;
            fv[4 * f + 1] = v0 + 1;
            fv[4 * f + 2] = v0 + 1 + (uint32_t)(nx + 1);
            fv[4 * f + 3] = v0 + (uint32_t)(nx + 1);
        }
    start[nf] = 4 * nf;
    rc = mesh_build(m, nv, x, NULL, nf, start, fv, NULL);
out:
    kiri_free(x);
    kiri_free(start);
    kiri_free(fv);
    return rc;
}

int fixture_hinged_fans(mesh *m)
{
    static const double x[] = {0, 0, 0,   1, 0, 0,   1, 1, 0, 0, 1, 0,   0.5, 0.5, 0,
                               2, 1, 0,   2, 2, 0,   1, 2, 0, 1.5, 1.5, 0};
    static const uint32_t fv[] = {0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4,
                                  2, 5, 8, 5, 6, 8, 6, 7, 8, 7, 2, 8};
    static const size_t start[] = {0, 3, 6, 9, 12, 15, 18, 21, 24};
    return mesh_build(m, 9, x, NULL, 8, start, fv, NULL);
}

double fixture_urand(uint64_t *state)
{
    uint64_t x = *state;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    *state = x;
    return (double)(x >> 11) / 9007199254740992.0;
}

int fixture_tmpdir(char *buf, size_t size, const char *tag)
{
    int n = snprintf(buf, size, "/tmp/kiri_test_%s_XXXXXX", tag);
    return n > 0 && (size_t)n < size && mkdtemp(buf) ? 0 : -1;
}

void fixture_rmdir(const char *dir)
{
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *e;
        char p[1024];
        while ((e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
                snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
                unlink(p);
            }
        closedir(d);
    }
    rmdir(dir);
}

long fixture_count_files(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    long n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

char *fixture_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    while (buf) {
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap)
            break;
        char *grown = realloc(buf, 2 * cap + 1);
        if (!grown) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = grown, cap *= 2;
    }
    int bad = ferror(f);
    fclose(f);
    if (!buf || bad) {
        free(buf);
        return NULL;
    }
    buf[n] = 0;
    *len = n;
    return buf;
}
