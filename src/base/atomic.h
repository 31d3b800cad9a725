/* atomic.h - replace a file all at once: write a temporary in the same folder,
 * flush and fsync it, rename it over the target. Readers see old or new, never half. */
#ifndef KIRI_ATOMIC_H
#define KIRI_ATOMIC_H

#include "base/error.h"

#include <stdio.h>

/* Writes the whole content to f (opened for writing, positioned at its
 * start); name is the final path, for error records. Returns KIRI_OK or a
 * negative kiri_status with err filled. It need not flush or close f. */
typedef int (*kiri_write_fn)(FILE *f, const char *name, void *data, kiri_error *err);

/* Write path through "<path>.tmpXXXXXX" (mkstemp, same directory): write()
 * fills it, then it is flushed, fsync'ed, closed and renamed over path, and
 * the directory is fsync'ed so the rename lasts. On any error (write's own
 * status passed up unchanged) the temporary is removed and an existing
 * file at path is left byte for byte as it was. A new file gets mode
 * 0666 & ~umask, a replaced one keeps its mode. Errors: KIRI_ERR_IO (with
 * the path and the system's reason), KIRI_ERR_NOMEM, or write's. */
int kiri_write_atomic(const char *path, kiri_write_fn write, void *data, kiri_error *err);

#endif
