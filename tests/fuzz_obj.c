/* fuzz_obj.c - libFuzzer target for the OBJ reader: any bytes must give a valid
 * mesh or an error with a message, never a memory error or a leak. */
#include "mesh/mesh.h"
#include "mesh/mesh_obj.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mesh m;
    kiri_error err;
    mesh_obj_stats st;
    mesh_init(&m);
    kiri_error_clear(&err);
    int rc = mesh_obj_read_memory_stats((const char *)data, size, "fuzz.obj", &m, &st, &err);
    if (rc == KIRI_OK) {
        /* whatever was accepted is a valid mesh */
        if (mesh_validate(&m, &err) != KIRI_OK)
            abort();
        if (mesh_n_faces(&m) && !mesh_count_components(&m))
            abort();
    } else {
        if (err.status != rc || !err.message[0] || strcmp(err.file, "fuzz.obj") != 0)
            abort();
        if (m.nv || m.nf || m.nh)
            abort();
    }
    mesh_free(&m);
    return 0;
}
