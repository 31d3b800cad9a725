/* threads.c - threads and timing (threads.h). */
#include "base/threads.h"

#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

double kiri_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int kiri_threads(int requested)
{
    int t = requested;
    if (t <= 0) {
#ifdef _OPENMP
        t = omp_get_num_procs();
#else
        t = 1;
#endif
    }
    if (t < 1)
        t = 1;
    if (t > KIRI_MAX_THREADS)
        t = KIRI_MAX_THREADS;
    return t;
}

void kiri_team(int *t, int *nthr)
{
    *t = 0, *nthr = 1;
#ifdef _OPENMP
    *t = omp_get_thread_num();
    *nthr = omp_get_num_threads();
#endif
}
