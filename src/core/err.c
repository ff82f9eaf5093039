/* err.c: diagnostics (see err.h). */
#include "core/err.h"

#include <errno.h>
#include <string.h>

static const char *const err_names[LDIR_E_COUNT] = {
#define LDIR_ERR_NAME(name, text) text,
    LDIR_ERRORS(LDIR_ERR_NAME)
#undef LDIR_ERR_NAME
};

const char *err_name(int code)
{
    return (code >= 0 && code < LDIR_E_COUNT) ? err_names[code] : "unknown error";
}

/* "FILE[:LINE]: " into out[n] (file NULL: nothing), FILE elided in the middle past ERR_NAME_MAX
 * characters (a 5000-'#' frame pattern must not push the reason out of the message). */
static size_t err_place(char *out, size_t n, const char *file, int line)
{
    if (!file) {
        out[0] = 0;
        return 0;
    }
    const size_t len = strlen(file), head = ERR_NAME_MAX / 2, tail = ERR_NAME_MAX - head - 3;
    char name[ERR_NAME_MAX + 1];
    if (len > ERR_NAME_MAX)
        snprintf(name, sizeof name, "%.*s...%s", (int)head, file, file + len - tail);
    else
        snprintf(name, sizeof name, "%s", file);
    int r = line > 0 ? snprintf(out, n, "%s:%d: ", name, line) : snprintf(out, n, "%s: ", name);
    return r < 0 ? 0 : (size_t)r >= n ? n - 1 : (size_t)r;
}

const char *err_thread_why(int pthread_rc)
{
    if (pthread_rc == EAGAIN) return "out of memory or over the limit on threads";
    return strerror(pthread_rc);
}

int err_setv(ldir_err *e, int code, const char *file, int line, const char *fmt, va_list ap)
{
    if (!e) return code;
    e->code = code;
    size_t n = err_place(e->msg, sizeof e->msg, file, line);
    vsnprintf(e->msg + n, sizeof e->msg - n, fmt, ap);
    return code;
}

int err_prefix(ldir_err *e, const char *file, int line, const char *fmt, ...)
{
    if (!e) return 0;
    char old[sizeof e->msg];
    memcpy(old, e->msg, sizeof old);
    size_t n = err_place(e->msg, sizeof e->msg, file, line);
    if (fmt) {
        va_list ap;
        va_start(ap, fmt);
        int r = vsnprintf(e->msg + n, sizeof e->msg - n, fmt, ap);
        va_end(ap);
        n += r < 0 ? 0 : (size_t)r;
        if (n >= sizeof e->msg) n = sizeof e->msg - 1;
        n += (size_t)snprintf(e->msg + n, sizeof e->msg - n, ": ");
        if (n >= sizeof e->msg) n = sizeof e->msg - 1;
    }
    snprintf(e->msg + n, sizeof e->msg - n, "%s", old);
    return e->code;
}

int err_set(ldir_err *e, int code, const char *file, int line, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    err_setv(e, code, file, line, fmt, ap);
    va_end(ap);
    return code;
}

void ldir_assert_fail(const char *expr, const char *file, int line)
{
    fprintf(stderr, "ldir: internal error: assertion '%s' failed at %s:%d\n", expr, file, line);
    abort();
}
