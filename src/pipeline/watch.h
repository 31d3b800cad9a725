/* watch.h - a set of files watched for changes (Linux inotify), with bursts
 * of events collated into one report: what `kiri watch` and the front end wait on.
 *
 * It watches the DIRECTORIES that hold the files, not the files: editors
 * replace a file rather than write it (write a temporary and rename it over;
 * vim renames a backup away and writes anew; sed -i renames), which a watch
 * on the file itself would lose. In a watched directory it reacts to a
 * watched name being closed after writing, moved in or created, and notes
 * a watched name deleted or moved away; every other name is ignored, and so
 * are editors' droppings (`*~`, `.*.swp`, `.*.swx`, vim's probe `4913`,
 * emacs' `#*#`), which watch_set_files refuses to watch.
 *
 * Files are matched by the real path of their directory and their own name,
 * so "examples/../patterns/x.svg" and "patterns/x.svg" are one file (the
 * file itself may be missing; its directory must exist).
 *
 * Debouncing: after the first event on a watched name, watch_wait waits
 * until debounce_ms pass without another (WATCH_GONE_MS, when longer, while
 * one of those files is missing: an editor between renaming it away and
 * writing it anew, slowed down), then reports once every watched file with
 * an event since the last report: a file that exists then is "changed",
 * one that does not is "gone" (so vim's rename-away and write anew reads as
 * one change, and a deleted file that came back in the same burst as a
 * change). A gone file that comes back is reported changed.
 *
 * Waking: watch_wake may be called from a signal handler or another thread;
 * the watch_wait in progress (or the next one) returns WATCH_WOKEN at once.
 *
 * Not thread safe otherwise: one thread calls the other functions.
 * Errors follow base/error.h; a failed call leaves the watcher as it was. */
#ifndef KIRI_WATCH_H
#define KIRI_WATCH_H

#include "base/error.h"

#include <stddef.h>

#define WATCH_DEBOUNCE_MS 50 /* the default collation window */
#define WATCH_GONE_MS 250    /* the window while a changed file is missing */

typedef struct watch watch;

/* What watch_wait returns besides a negative kiri_status. */
enum {
    WATCH_TIMEOUT = 0, /* timeout_ms passed without a batch (one may be pending) */
    WATCH_CHANGED = 1, /* a batch is ready: the out arrays are filled */
    WATCH_WOKEN = 2    /* watch_wake was called */
};

/* A watcher over no files. NULL on error (inotify or memory). */
watch *watch_new(kiri_error *err);
/* Free it and set *w to NULL; NULL and *w NULL are fine. */
void watch_free(watch **w);

/* Watch exactly paths[0..n-1] from now on (the set is replaced: directories
 * no longer needed stop being watched, new ones are added; a file in both
 * sets keeps any event not yet reported). The watcher copies the paths and
 * reports each file by the spelling given here (the first one, when two
 * spellings name one file). KIRI_ERR_IO when a directory is missing or
 * cannot be watched, KIRI_ERR_INVALID for a name that is an editor's
 * dropping (or empty, or ends in '/'). */
int watch_set_files(watch *w, const char *const *paths, size_t n, kiri_error *err);

size_t watch_nfiles(const watch *w);
const char *watch_file_at(const watch *w, size_t i);

/* Wait for a batch: block until a burst of events on watched names has been
 * quiet for debounce_ms (< 0: WATCH_DEBOUNCE_MS; 0: report at once; see
 * WATCH_GONE_MS), or until timeout_ms passed (< 0: no timeout; 0: only
 * look, never block), or until woken. On WATCH_CHANGED, *changed (*nchanged of them) and *gone
 * (*ngone) list the files as watch_set_files spelt them, in its order, one
 * of the two lists not empty; the arrays belong to the watcher and stay
 * valid until the next watch_wait, watch_set_files or watch_free. Otherwise
 * the out values are NULL and 0 (events seen so far stay pending). Any
 * out pointer may be NULL. */
int watch_wait(watch *w, int debounce_ms, int timeout_ms, const char *const **changed,
               size_t *nchanged, const char *const **gone, size_t *ngone, kiri_error *err);

/* Read what the kernel has queued, without blocking, and say whether an
 * event on a watched name is pending (1) or not (0); negative on error.
 * For a solve's progress callback: a save while it runs cancels it. */
int watch_pending(watch *w, kiri_error *err);

/* The inotify descriptor, readable when events came: a front end polls it
 * (with its other descriptors) and then calls watch_wait with timeout 0.
 * watch_due_ms says how long that poll may sleep: the ms until the pending
 * burst is due (0: due now), or -1 when nothing is pending. */
int watch_fd(const watch *w);
int watch_due_ms(const watch *w, int debounce_ms);

/* Make the current or next watch_wait return WATCH_WOKEN. Async-signal-safe
 * (one write(2)); NULL is fine. */
void watch_wake(watch *w);

/* Whether a file name (no directory) is an editor's dropping. */
int watch_is_dropping(const char *name);

#endif
