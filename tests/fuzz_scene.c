/* fuzz_scene.c - libFuzzer target for the scene loader: any bytes must give a
 * description or an error with a message and a location, never a memory
 * error, a leak or a hang (aliases and deep nesting included). */
#include "scene/scene.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Every selector of a loaded scene is well formed. */
static void check_sel(const scene_sel *s, const scene_desc *d)
{
    switch (s->kind) {
    case SCENE_SEL_POLYGON:
        if (s->u.polygon.npts < 3 || !s->u.polygon.uv)
            abort();
        break;
    case SCENE_SEL_MESH:
        if (s->u.mesh >= d->nmeshes)
            abort();
        break;
    case SCENE_SEL_AND:
    case SCENE_SEL_ANY:
    case SCENE_SEL_NOT:
        if (!s->u.list.n || (s->kind == SCENE_SEL_NOT && s->u.list.n != 1))
            abort();
        for (size_t i = 0; i < s->u.list.n; i++)
            check_sel(&s->u.list.kids[i], d);
        break;
    default: break;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    scene_desc *d = NULL;
    kiri_error err;
    int rc = scene_load_string((const char *)data, size, "tests/scenes/fuzz.yaml", &d, &err);
    if (rc == KIRI_OK) {
        if (!d || err.status != KIRI_OK || !d->nmeshes)
            abort();
        for (size_t i = 0; i < d->nmeshes; i++)
            if (!d->meshes[i].name || (!d->meshes[i].gen_kind && !d->meshes[i].obj))
                abort();
        for (size_t i = 0; i < d->nglue; i++) {
            check_sel(&d->glue[i].a, d);
            check_sel(&d->glue[i].b, d);
        }
        for (size_t i = 0; i < d->nconstraints; i++) {
            const scene_constraint *k = &d->constraints[i];
            if (!k->name || k->weight < 0 || k->range[0] > k->range[1])
                abort();
            check_sel(&k->on, d);
        }
        for (size_t i = 0; i < d->nsteps; i++) {
            for (size_t j = 0; j < d->steps[i].nmoves; j++)
                if (d->steps[i].moves[j].set >= d->nconstraints)
                    abort();
            for (size_t j = 0; j < d->steps[i].nsets; j++)
                if (d->steps[i].sets[j].set >= d->nconstraints)
                    abort();
        }
        scene_free(&d);
    } else {
        if (d || err.status != rc || !err.message[0])
            abort();
        /* every error but out-of-memory says where */
        if (rc != KIRI_ERR_NOMEM && (strcmp(err.file, "tests/scenes/fuzz.yaml") || err.line < 1 ||
                                     err.column < 1))
            abort();
    }
    return 0;
}
