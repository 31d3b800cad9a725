/* atomic.c - the atomic file writer: temporary file, fsync, rename, fsync of
 * the directory. Every export (OBJ, layout SVG) goes through it. */
#include "base/atomic.h"

#include "base/alloc.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* fsync the directory holding path so the rename itself is durable. */
static void atomic_sync_dir(const char *path)
{
    const char *slash = strrchr(path, '/');
    char dir[4096];
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == path)
        snprintf(dir, sizeof dir, "/");
    else if ((size_t)(slash - path) < sizeof dir)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    else
        return;
    int fd = open(dir, O_RDONLY);
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
}

int kiri_write_atomic(const char *path, kiri_write_fn write, void *data, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK, fd = -1;
    FILE *f = NULL;
    size_t n = strlen(path);
    char *tmp = kiri_malloc(n + sizeof ".tmpXXXXXX");
    if (!tmp)
        return kiri_error_set(err, KIRI_ERR_NOMEM, path, 0, 0, "out of memory");
    memcpy(tmp, path, n);
    memcpy(tmp + n, ".tmpXXXXXX", sizeof ".tmpXXXXXX");
    fd = mkstemp(tmp);
    if (fd < 0) {
        rc = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot create a temporary file here: %s",
                            strerror(errno));
        kiri_free(tmp);
        return rc;
    }
    struct stat st;
    mode_t mode;
    if (stat(path, &st) == 0) {
        mode = st.st_mode & 07777;
    } else {
        mode_t mask = umask(022);
        umask(mask);
        mode = 0666 & ~mask;
    }
    (void)fchmod(fd, mode);
    f = fdopen(fd, "w");
    if (!f) {
        rc = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot write: %s", strerror(errno));
        close(fd);
        goto out;
    }
    rc = write(f, path, data, err);
    if (rc)
        goto out;
    if (fflush(f) == EOF || ferror(f)) {
        rc = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot write: %s", strerror(errno));
        goto out;
    }
    if (fsync(fileno(f)) != 0) {
        rc = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot write: %s", strerror(errno));
        goto out;
    }
    int cr = fclose(f);
    f = NULL;
    if (cr != 0) {
        rc = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot write: %s", strerror(errno));
        goto out;
    }
    if (rename(tmp, path) != 0) {
        rc = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot replace the file: %s",
                            strerror(errno));
        goto out;
    }
    atomic_sync_dir(path);
out:
    if (f)
        fclose(f);
    if (rc)
        unlink(tmp);
    kiri_free(tmp);
    return rc;
}
