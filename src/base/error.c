/* error.c - filling and formatting kiri_error records.
 * The one place a status turns into text; front ends print what it makes. */
#include "base/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static int error_vset(kiri_error *err, kiri_status status, const char *file, long line, long column,
                      const char *fmt, va_list ap)
{
    if (!err)
        return status;
    err->status = status;
    err->file[0] = '\0';
    if (file)
        snprintf(err->file, sizeof err->file, "%s", file);
    err->line = line;
    err->column = column;
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    return status;
}

int kiri_error_set(kiri_error *err, kiri_status status, const char *file, long line, long column,
                   const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    error_vset(err, status, file, line, column, fmt, ap);
    va_end(ap);
    return status;
}

int kiri_fail(kiri_error *err, kiri_status status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    error_vset(err, status, NULL, 0, 0, fmt, ap);
    va_end(ap);
    return status;
}

void kiri_error_clear(kiri_error *err)
{
    if (!err)
        return;
    memset(err, 0, sizeof *err);
}

int kiri_error_format(const kiri_error *err, char *buf, size_t size)
{
    if (!err)
        return snprintf(buf, size, "(no error)");
    if (err->file[0] && err->line > 0 && err->column > 0)
        return snprintf(buf, size, "%s:%ld:%ld: %s", err->file, err->line, err->column, err->message);
    if (err->file[0] && err->line > 0)
        return snprintf(buf, size, "%s:%ld: %s", err->file, err->line, err->message);
    if (err->file[0])
        return snprintf(buf, size, "%s: %s", err->file, err->message);
    return snprintf(buf, size, "%s", err->message);
}

const char *kiri_status_str(int status)
{
    switch (status) {
    case KIRI_OK: return "ok";
    case KIRI_ERR_INVALID: return "invalid argument";
    case KIRI_ERR_NOMEM: return "out of memory";
    case KIRI_ERR_IO: return "i/o error";
    case KIRI_ERR_PARSE: return "parse error";
    case KIRI_ERR_TOPOLOGY: return "bad topology";
    case KIRI_ERR_NUMERIC: return "numeric error";
    case KIRI_ERR_RANGE: return "out of range";
    }
    return "unknown error";
}
