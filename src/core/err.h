/* err.h: the two kinds of failure (STYLE.md): bad input or environment returns a status plus a
 * message that names FILE[:LINE] and what is wrong; a broken invariant is a bug and asserts.
 *
 * Usage:
 *     ldir_err e = {0};
 *     if (scene_load("a.scene", &s, &e)) { fprintf(stderr, "%s\n", e.msg); return 1; }
 *     // e.code says which kind of error came back (tests check it), e.msg is "a.scene:3: ..."
 * Library code never prints or exits; only main decides.
 */
#ifndef LDIR_ERR_H
#define LDIR_ERR_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Every diagnostic kind is defined once (sokol-style X-macro). */
#define LDIR_ERRORS(X)                                            \
    X(OK, "ok")                                                   \
    X(USAGE, "usage error")                                       \
    X(IO, "input/output error")                                   \
    X(SYNTAX, "syntax error")                                     \
    X(RANGE, "value out of range")                                \
    X(FORMAT, "bad file format")                                  \
    X(MISSING, "missing file or item")                            \
    X(NOMEM, "out of memory")                                     \
    X(GL, "OpenGL error")                                         \
    X(DEGENERATE, "degenerate input")                             \
    X(INTERRUPTED, "interrupted")

enum {
#define LDIR_ERR_ENUM(name, text) LDIR_E##name,
    LDIR_ERRORS(LDIR_ERR_ENUM)
#undef LDIR_ERR_ENUM
    LDIR_E_COUNT
};

typedef struct ldir_err {
    int code;       /* LDIR_E*; 0 = no error */
    char msg[1024]; /* "FILE[:LINE]: what is wrong" */
} ldir_err;

/* Set *e (if non-NULL) and return code. file may be NULL; line <= 0 omits the line. */
int err_set(ldir_err *e, int code, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
int err_setv(ldir_err *e, int code, const char *file, int line, const char *fmt, va_list ap);
/* Put the input's place in front of an error that came back from deeper down, keeping its code:
 * "FILE[:LINE]: WHAT: " + the old message (WHAT may be NULL). Returns e->code.
 *     if (mesh_load(p, &m, e)) return err_prefix(e, scene_path, p->line, "mesh");
 * In every message a FILE longer than ERR_NAME_MAX characters keeps its start and its end with
 * "..." between, so that what is wrong always fits after it. */
int err_prefix(ldir_err *e, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
#define ERR_NAME_MAX 240
const char *err_name(int code);
/* Why pthread_create failed (its return value), for a message: EAGAIN means memory or the
 * process's thread limit ran out, which strerror's "Resource temporarily unavailable" hides. */
const char *err_thread_why(int pthread_rc);

/* Bugs: print the expression, file and line, then abort (Redis serverAssert). Always on. */
#define LDIR_ASSERT(x) \
    ((x) ? (void)0 : ldir_assert_fail(#x, __FILE__, __LINE__))
void ldir_assert_fail(const char *expr, const char *file, int line) __attribute__((noreturn));

#ifdef __cplusplus
}
#endif

#endif
