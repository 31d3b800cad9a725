/* ls_cm.c - what both backends share of CHOLMOD's library: its setup, its
 * allocation hooks, and its status, mapped to a kiri_status in one place
 * (pd_cm_status). Below everything else in linsolve that calls CHOLMOD. */
#include "solver/linsolve/linsolve_int.h"

#include "base/alloc.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------ */
/* Errors: the handler keeps CHOLMOD's words for the status check that
 * follows the call (pd_cm_status), which is the one place they become a
 * kiri_status; nothing outlives that check. */

static _Thread_local struct {
    int status, line;
    char text[200], file[64];
} cm_msg;
static _Atomic long cholmod_leaked;

long pd_cholmod_leaked(void) { return cholmod_leaked; }

static void cholmod_handler(int status, const char *file, int line, const char *message)
{
    if (status >= 0 || cm_msg.status < 0) /* warnings are read from the common; the first error wins */
        return;
    const char *base = file ? strrchr(file, '/') : NULL;
    cm_msg.status = status;
    cm_msg.line = line;
    snprintf(cm_msg.text, sizeof cm_msg.text, "%s", message ? message : "?");
    snprintf(cm_msg.file, sizeof cm_msg.file, "%s", base ? base + 1 : file ? file : "?");
}

int pd_cm_status(cholmod_common *c, int ok, const char *what, kiri_error *err)
{
    int st = c->status < 0 ? c->status : cm_msg.status < 0 ? cm_msg.status : 0;
    int rc = KIRI_OK;
    if (!ok || st < 0) {
        int kst = st == CHOLMOD_OUT_OF_MEMORY ? KIRI_ERR_NOMEM : KIRI_ERR_NUMERIC;
        const char *name = st == CHOLMOD_OUT_OF_MEMORY  ? "out of memory"
                           : st == CHOLMOD_TOO_LARGE    ? "problem too large"
                           : st == CHOLMOD_INVALID      ? "invalid input"
                           : st == CHOLMOD_NOT_INSTALLED ? "method not installed"
                                                         : "error";
        if (cm_msg.status < 0)
            rc = kiri_fail(err, kst, "CHOLMOD %s: %s (%s:%d)", name, cm_msg.text, cm_msg.file, cm_msg.line);
        else
            rc = kiri_fail(err, kst, "CHOLMOD %s failed (status %d)", what, st);
    }
    cm_msg.status = 0;
    return rc;
}

/* CHOLMOD allocates through kiri's allocator, so that failure injection
 * reaches it. (Its blocks may be grown with realloc, so none of them can
 * come from kiri_huge_alloc; kiri's backend keeps its factor's values in
 * blocks of its own, which do.) */
static void *ss_malloc(size_t n) { return kiri_malloc(n); }
static void *ss_calloc(size_t n, size_t size) { return kiri_calloc(n, size); }
static void *ss_realloc(void *p, size_t n) { return kiri_realloc_array(p, n, 1); }
static void ss_free(void *p) { kiri_free(p); }

/* OpenBLAS's threads spin (sched_yield) for a while after every call they
 * take part in, and after every change of their number, which slows the
 * iterations that follow on a machine with few cores. kiri's factorization
 * runs its own threads, so the BLAS gets one, once, for the whole process.
 * Found at run time: any BLAS works. */
static void blas_single_thread(void)
{
    void (*set)(int);
    int (*get)(void);
    void *a = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    void *b = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
    if (!a || !b)
        return;
    memcpy(&set, &a, sizeof set);
    memcpy(&get, &b, sizeof get);
    if (get() != 1) /* setting it even to 1 starts the thread pool */
        set(1);
    /* and its idle workers spin at first: end them (OpenBLAS starts them
     * again if a call ever asks for more threads) */
    void *c = dlsym(RTLD_DEFAULT, "blas_thread_shutdown_");
    if (c) {
        int (*shutdown)(void);
        memcpy(&shutdown, &c, sizeof shutdown);
        shutdown();
    }
}

static void library_setup(void)
{
    blas_single_thread();
    if (SuiteSparse_config.malloc_func != malloc) /* the program installed its own */
        return;
    SuiteSparse_config.malloc_func = ss_malloc;
    SuiteSparse_config.calloc_func = ss_calloc;
    SuiteSparse_config.realloc_func = ss_realloc;
    SuiteSparse_config.free_func = ss_free;
}

void pd_cm_start(cholmod_common *c)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, library_setup);
    cholmod_start(c);
    c->print = 0;
    c->error_handler = cholmod_handler;
    cm_msg.status = 0;
}

void pd_cm_finish(cholmod_common *c)
{
    cholmod_finish(c);
    cholmod_leaked = (long)c->malloc_count;
    cm_msg.status = 0;
}

cholmod_sparse pd_cm_wrap(const pd_csc *K)
{
    cholmod_sparse A = {0};
    A.nrow = A.ncol = (size_t)K->n;
    A.nzmax = (size_t)K->p[K->n];
    A.p = K->p;
    A.i = K->i;
    A.x = K->x;
    A.stype = 1;
    A.itype = CHOLMOD_INT;
    A.xtype = CHOLMOD_REAL;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    return A;
}
