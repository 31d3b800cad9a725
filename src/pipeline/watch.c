/* watch.c - the file watcher of watch.h on Linux inotify: one watch per
 * directory, events filtered by name, bursts collated, an eventfd to wake. */
#include "pipeline/watch.h"

#include "base/alloc.h"

#include <errno.h>
#include <limits.h>
#include <poll.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define WATCH_MASK                                                                       \
    (IN_CLOSE_WRITE | IN_MOVED_TO | IN_CREATE | IN_DELETE | IN_MOVED_FROM | IN_DELETE_SELF | \
     IN_MOVE_SELF | IN_ONLYDIR)
/* How often a directory that vanished is looked for again while waiting. */
#define WATCH_RETRY_MS 250

typedef struct wfile {
    char *given;    /* as the caller spelt it */
    char *resolved; /* realpath(directory) "/" name */
    const char *name; /* points into resolved */
    size_t dir;     /* index into dirs */
    int dirty;      /* an event since the last report */
} wfile;

typedef struct wdir {
    char *path; /* realpath */
    int wd;     /* -1: gone (looked for again while waiting) */
} wdir;

struct watch {
    int ifd, efd;
    wfile *files;
    size_t nfiles;
    wdir *dirs;
    size_t ndirs;
    const char **changed, **gone; /* nfiles each */
    int pending;
    int64_t last_ns; /* monotonic time of the newest relevant event */
};

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && !strcmp(s + n - k, suffix);
}

int watch_is_dropping(const char *name)
{
    size_t n = strlen(name);
    if (!n)
        return 0;
    if (name[n - 1] == '~' || !strcmp(name, "4913"))
        return 1;
    if (n >= 2 && name[0] == '#' && name[n - 1] == '#')
        return 1;
    if (name[0] == '.' && (ends_with(name, ".swp") || ends_with(name, ".swx") ||
                           ends_with(name, ".swo") || !strncmp(name, ".#", 2)))
        return 1;
    return 0;
}

watch *watch_new(kiri_error *err)
{
    kiri_error_clear(err);
    watch *w = kiri_calloc(1, sizeof *w);
    if (!w) {
        kiri_fail(err, KIRI_ERR_NOMEM, "out of memory for the file watcher");
        return NULL;
    }
    w->ifd = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    w->efd = w->ifd < 0 ? -1 : eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (w->ifd < 0 || w->efd < 0) {
        kiri_fail(err, KIRI_ERR_IO, "cannot start watching files (inotify): %s", strerror(errno));
        watch_free(&w);
        return NULL;
    }
    return w;
}

static void free_sets(wfile *files, size_t nfiles, wdir *dirs, size_t ndirs)
{
    for (size_t i = 0; i < nfiles; i++) {
        kiri_free(files[i].given);
        kiri_free(files[i].resolved);
    }
    for (size_t i = 0; i < ndirs; i++)
        kiri_free(dirs[i].path);
    kiri_free(files);
    kiri_free(dirs);
}

void watch_free(watch **wp)
{
    if (!wp || !*wp)
        return;
    watch *w = *wp;
    if (w->ifd >= 0)
        close(w->ifd); /* drops every watch */
    if (w->efd >= 0)
        close(w->efd);
    free_sets(w->files, w->nfiles, w->dirs, w->ndirs);
    kiri_free(w->changed);
    kiri_free(w->gone);
    kiri_free(w);
    *wp = NULL;
}

/* Split path into the real path of its directory and its name: *resolved
 * is "realdir/name", *dir_len the length of realdir in it. */
static int resolve(const char *path, char **resolved, size_t *dir_len, kiri_error *err)
{
    const char *slash = strrchr(path, '/');
    const char *name = slash ? slash + 1 : path;
    if (!*name || !strcmp(name, ".") || !strcmp(name, ".."))
        return kiri_error_set(err, KIRI_ERR_INVALID, path, 0, 0, "not a file name to watch");
    if (watch_is_dropping(name))
        return kiri_error_set(err, KIRI_ERR_INVALID, path, 0, 0,
                              "named like an editor's temporary file: not watched");
    size_t dn = slash ? (size_t)(slash - path) : 0;
    char *dir = kiri_malloc(dn + 2);
    if (!dir)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory for the file watcher");
    if (!slash)
        strcpy(dir, ".");
    else if (dn == 0)
        strcpy(dir, "/");
    else {
        memcpy(dir, path, dn);
        dir[dn] = 0;
    }
    char *real = realpath(dir, NULL);
    if (!real) {
        int e = errno;
        int st = kiri_error_set(err, KIRI_ERR_IO, path, 0, 0, "cannot watch its directory %s: %s",
                                dir, strerror(e));
        kiri_free(dir);
        return st;
    }
    kiri_free(dir);
    size_t rn = strlen(real), nn = strlen(name);
    int root = rn == 1; /* "/" */
    char *r = kiri_malloc(rn + nn + 2);
    if (!r) {
        free(real);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory for the file watcher");
    }
    memcpy(r, real, rn);
    if (!root)
        r[rn++] = '/';
    memcpy(r + rn, name, nn + 1);
    *dir_len = root ? 1 : rn - 1;
    *resolved = r;
    free(real);
    return KIRI_OK;
}

static int wd_in(const wdir *dirs, size_t n, int wd)
{
    for (size_t i = 0; i < n; i++)
        if (dirs[i].wd == wd)
            return 1;
    return 0;
}

int watch_set_files(watch *w, const char *const *paths, size_t n, kiri_error *err)
{
    kiri_error_clear(err);
    int st = KIRI_OK;
    wfile *files = n ? kiri_calloc(n, sizeof *files) : NULL;
    wdir *dirs = n ? kiri_calloc(n, sizeof *dirs) : NULL;
    const char **changed = kiri_calloc(n ? n : 1, sizeof *changed);
    const char **gone = kiri_calloc(n ? n : 1, sizeof *gone);
    size_t nf = 0, nd = 0;
    if ((n && (!files || !dirs)) || !changed || !gone) {
        st = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory for the file watcher");
        goto fail;
    }
    for (size_t i = 0; i < n; i++) {
        char *res = NULL;
        size_t dl = 0;
        if ((st = resolve(paths[i], &res, &dl, err)))
            goto fail;
        size_t k = 0;
        while (k < nf && strcmp(files[k].resolved, res))
            k++;
        if (k < nf) { /* another spelling of a file already in the set */
            kiri_free(res);
            continue;
        }
        wfile *f = &files[nf++];
        f->resolved = res;
        f->name = res + (dl == 1 ? 1 : dl + 1); /* after "realdir/", or "/" */
        if (!(f->given = kiri_strdup(paths[i]))) {
            st = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory for the file watcher");
            goto fail;
        }
        /* its directory: one already in the new set, an old one kept, or a new watch */
        size_t d = 0;
        while (d < nd && (strlen(dirs[d].path) != dl || strncmp(dirs[d].path, res, dl)))
            d++;
        if (d == nd) {
            if (!(dirs[nd].path = kiri_malloc(dl + 1))) {
                st = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory for the file watcher");
                goto fail;
            }
            memcpy(dirs[nd].path, res, dl);
            dirs[nd].path[dl] = 0;
            dirs[nd].wd = -1;
            nd++;
            for (size_t o = 0; o < w->ndirs; o++)
                if (!strcmp(w->dirs[o].path, dirs[d].path))
                    dirs[d].wd = w->dirs[o].wd;
            if (dirs[d].wd < 0) {
                dirs[d].wd = inotify_add_watch(w->ifd, dirs[d].path, WATCH_MASK);
                if (dirs[d].wd < 0) {
                    int e = errno;
                    st = kiri_error_set(err, KIRI_ERR_IO, paths[i], 0, 0,
                                        "cannot watch its directory %s: %s%s", dirs[d].path,
                                        strerror(e),
                                        e == ENOSPC ? " (the inotify watch limit, "
                                                      "fs.inotify.max_user_watches)"
                                                    : "");
                    goto fail;
                }
            }
        }
        f->dir = d;
        for (size_t o = 0; o < w->nfiles; o++)
            if (!strcmp(w->files[o].resolved, res))
                f->dirty = w->files[o].dirty;
    }
    /* the old directories no longer needed stop being watched */
    for (size_t o = 0; o < w->ndirs; o++)
        if (w->dirs[o].wd >= 0 && !wd_in(dirs, nd, w->dirs[o].wd))
            inotify_rm_watch(w->ifd, w->dirs[o].wd);
    free_sets(w->files, w->nfiles, w->dirs, w->ndirs);
    kiri_free(w->changed);
    kiri_free(w->gone);
    w->files = files, w->nfiles = nf, w->dirs = dirs, w->ndirs = nd;
    w->changed = changed, w->gone = gone;
    w->pending = 0;
    for (size_t i = 0; i < nf; i++)
        w->pending |= files[i].dirty;
    return KIRI_OK;
fail:
    /* the watches this call added go again; the old ones stay */
    for (size_t d = 0; d < nd; d++)
        if (dirs[d].wd >= 0 && !wd_in(w->dirs, w->ndirs, dirs[d].wd))
            inotify_rm_watch(w->ifd, dirs[d].wd);
    free_sets(files, nf, dirs, nd);
    kiri_free(changed);
    kiri_free(gone);
    return st;
}

size_t watch_nfiles(const watch *w)
{
    return w->nfiles;
}

const char *watch_file_at(const watch *w, size_t i)
{
    return i < w->nfiles ? w->files[i].given : NULL;
}

int watch_fd(const watch *w)
{
    return w->ifd;
}

void watch_wake(watch *w)
{
    if (!w)
        return;
    uint64_t one = 1;
    ssize_t r = write(w->efd, &one, sizeof one);
    (void)r; /* a full counter already wakes */
}

static void mark(watch *w, size_t f)
{
    w->files[f].dirty = 1;
    w->pending = 1;
    w->last_ns = now_ns();
}

static void mark_dir(watch *w, size_t d)
{
    for (size_t f = 0; f < w->nfiles; f++)
        if (w->files[f].dir == d)
            mark(w, f);
}

static void on_event(watch *w, const struct inotify_event *ev)
{
    if (ev->mask & IN_Q_OVERFLOW) { /* events were lost: everything may have changed */
        for (size_t f = 0; f < w->nfiles; f++)
            mark(w, f);
        return;
    }
    size_t d = 0;
    while (d < w->ndirs && w->dirs[d].wd != ev->wd)
        d++;
    if (d == w->ndirs) /* a directory no longer watched */
        return;
    if (ev->mask & (IN_DELETE_SELF | IN_MOVE_SELF | IN_IGNORED)) {
        /* the directory itself went: its files are gone until it comes back */
        if (!(ev->mask & IN_IGNORED))
            inotify_rm_watch(w->ifd, ev->wd);
        w->dirs[d].wd = -1;
        mark_dir(w, d);
        return;
    }
    if (!ev->len || watch_is_dropping(ev->name))
        return;
    for (size_t f = 0; f < w->nfiles; f++)
        if (w->files[f].dir == d && !strcmp(w->files[f].name, ev->name)) {
            mark(w, f);
            return;
        }
}

/* Read every event queued, without blocking. */
static int drain(watch *w, kiri_error *err)
{
    _Alignas(struct inotify_event) char buf[16 * (sizeof(struct inotify_event) + NAME_MAX + 1)];
    for (;;) {
        ssize_t r = read(w->ifd, buf, sizeof buf);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK)
                return KIRI_OK;
            return kiri_fail(err, KIRI_ERR_IO, "reading file events (inotify): %s", strerror(errno));
        }
        if (r == 0)
            return KIRI_OK;
        for (char *p = buf; p < buf + r;) {
            const struct inotify_event *ev = (const struct inotify_event *)(void *)p;
            on_event(w, ev);
            p += sizeof *ev + ev->len;
        }
    }
}

/* Directories that vanished: watched again once they are back, and their
 * files looked at (they may have come back with them). */
static int retry_dirs(watch *w)
{
    int dead = 0;
    for (size_t d = 0; d < w->ndirs; d++) {
        if (w->dirs[d].wd >= 0)
            continue;
        int wd = inotify_add_watch(w->ifd, w->dirs[d].path, WATCH_MASK);
        if (wd < 0) {
            dead = 1;
            continue;
        }
        w->dirs[d].wd = wd;
        mark_dir(w, d);
    }
    return dead;
}

int watch_due_ms(const watch *w, int debounce_ms)
{
    if (!w->pending)
        return -1;
    if (debounce_ms < 0)
        debounce_ms = WATCH_DEBOUNCE_MS;
    /* a file missing now is most often between an editor's rename away and
     * its write anew: give it WATCH_GONE_MS to come back */
    if (debounce_ms < WATCH_GONE_MS)
        for (size_t f = 0; f < w->nfiles; f++) {
            struct stat sb;
            if (w->files[f].dirty && stat(w->files[f].resolved, &sb) != 0) {
                debounce_ms = WATCH_GONE_MS;
                break;
            }
        }
    int64_t left = w->last_ns + (int64_t)debounce_ms * 1000000 - now_ns();
    return left <= 0 ? 0 : (int)((left + 999999) / 1000000);
}

int watch_pending(watch *w, kiri_error *err)
{
    kiri_error_clear(err);
    int st = drain(w, err);
    return st ? st : w->pending;
}

static void clear_out(const char *const **changed, size_t *nchanged, const char *const **gone,
                      size_t *ngone)
{
    if (changed)
        *changed = NULL;
    if (nchanged)
        *nchanged = 0;
    if (gone)
        *gone = NULL;
    if (ngone)
        *ngone = 0;
}

int watch_wait(watch *w, int debounce_ms, int timeout_ms, const char *const **changed,
               size_t *nchanged, const char *const **gone, size_t *ngone, kiri_error *err)
{
    kiri_error_clear(err);
    clear_out(changed, nchanged, gone, ngone);
    if (debounce_ms < 0)
        debounce_ms = WATCH_DEBOUNCE_MS;
    int64_t deadline = timeout_ms < 0 ? -1 : now_ns() + (int64_t)timeout_ms * 1000000;
    int dead = retry_dirs(w);
    for (;;) {
        int st = drain(w, err);
        if (st)
            return st;
        int ms = watch_due_ms(w, debounce_ms);
        if (ms == 0)
            break; /* a batch is ready */
        if (deadline >= 0) {
            int64_t left = deadline - now_ns();
            if (left <= 0)
                return WATCH_TIMEOUT;
            int lm = (int)((left + 999999) / 1000000);
            ms = ms < 0 || lm < ms ? lm : ms;
        }
        if (dead)
            ms = ms < 0 || ms > WATCH_RETRY_MS ? WATCH_RETRY_MS : ms;
        struct pollfd pfd[2] = {{w->ifd, POLLIN, 0}, {w->efd, POLLIN, 0}};
        int r = poll(pfd, 2, ms);
        if (r < 0 && errno != EINTR)
            return kiri_fail(err, KIRI_ERR_IO, "waiting for file events: %s", strerror(errno));
        if (r > 0 && pfd[1].revents) {
            uint64_t v;
            ssize_t rr = read(w->efd, &v, sizeof v);
            (void)rr;
            return WATCH_WOKEN;
        }
        if (dead)
            dead = retry_dirs(w);
    }
    size_t nc = 0, ng = 0;
    for (size_t f = 0; f < w->nfiles; f++) {
        if (!w->files[f].dirty)
            continue;
        struct stat sb;
        w->files[f].dirty = 0;
        if (stat(w->files[f].resolved, &sb) == 0)
            w->changed[nc++] = w->files[f].given;
        else
            w->gone[ng++] = w->files[f].given;
    }
    w->pending = 0;
    if (!nc && !ng) /* only files no longer in the set: nothing to say */
        return watch_wait(w, debounce_ms, timeout_ms, changed, nchanged, gone, ngone, err);
    if (changed)
        *changed = w->changed;
    if (nchanged)
        *nchanged = nc;
    if (gone)
        *gone = w->gone;
    if (ngone)
        *ngone = ng;
    return WATCH_CHANGED;
}
