/* error.h - the status codes and error record every kiri module reports through.
 * Library code never prints or exits: it fills a kiri_error and returns its status.
 *
 * The contract, for every library function that takes a kiri_error *err:
 * - err may be NULL: the caller wants the status only.
 * - The status is the return value (KIRI_OK or a negative kiri_status); on
 *   failure err holds the same status and a message, and on success
 *   err->status is KIRI_OK. A public entry point clears err on entry
 *   (kiri_error_clear), so a reused record never carries a stale failure
 *   into a success; static helpers may leave that to their caller.
 * - The first failure wins: a callee's record is passed up unchanged, not
 *   rewritten, unless the caller adds the file or location it alone knows.
 * - What a failed call leaves behind is said in its header (as a rule:
 *   its outputs untouched or freed, its inputs unchanged). */
#ifndef KIRI_ERROR_H
#define KIRI_ERROR_H

#include <stddef.h>

typedef enum kiri_status {
    KIRI_OK = 0,
    KIRI_ERR_INVALID = -1, /* bad argument or index, deleted element */
    KIRI_ERR_NOMEM = -2,   /* allocation failed or size would overflow */
    KIRI_ERR_IO = -3,      /* a file could not be opened, read or written */
    KIRI_ERR_PARSE = -4,   /* malformed input file (file/line/column set) */
    KIRI_ERR_TOPOLOGY = -5,/* non-manifold or inconsistent mesh input */
    KIRI_ERR_NUMERIC = -6, /* NaN/Inf input, matrix not positive definite */
    KIRI_ERR_RANGE = -7    /* parameter out of its allowed range */
} kiri_status;

typedef struct kiri_error {
    kiri_status status;
    char file[512]; /* empty when the error is not about a file */
    long line;      /* 1-based, 0 when unknown */
    long column;    /* 1-based, 0 when unknown */
    char message[512];
} kiri_error;

/* Fill err (which may be NULL) and return status, so callers can write
 * `return kiri_fail(err, KIRI_ERR_RANGE, "...", ...);`. */
int kiri_error_set(kiri_error *err, kiri_status status, const char *file, long line, long column,
                   const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;

/* The common case of kiri_error_set: no file or location, only a message.
 * `return kiri_fail(err, KIRI_ERR_RANGE, "weight %g < 0", w);` */
int kiri_fail(kiri_error *err, kiri_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

void kiri_error_clear(kiri_error *err);

/* "file:line:column: message" (parts that are unknown are left out).
 * Returns the length snprintf would have written. */
int kiri_error_format(const kiri_error *err, char *buf, size_t size);

/* Short name of a status ("out of memory", ...). */
const char *kiri_status_str(int status);

#endif
