/* threads.h - threads and timing for whatever runs on OpenMP teams (the
 * solver and its global step): how many threads a setting means, this
 * thread's place in its team, a monotonic clock. Compiles with and without
 * OpenMP. */
#ifndef KIRI_BASE_THREADS_H
#define KIRI_BASE_THREADS_H

/* The most threads any stage uses (per-thread tables are this long). */
#define KIRI_MAX_THREADS 64

/* The threads a setting asks for: requested > 0 as given, 0 (or less) all
 * cores (1 without OpenMP); clamped to 1..KIRI_MAX_THREADS. */
int kiri_threads(int requested);
/* This thread's number in the current parallel team and the team's size
 * (0 and 1 outside one, or without OpenMP): the team may be smaller than
 * asked, so work is split by what it is. */
void kiri_team(int *t, int *nthr);
/* Seconds on a monotonic clock. */
double kiri_now(void);

#endif
