/* lex.h: the lexical rules every ldir text format shares (scene, path, params, views.txt):
 * one directive per line, tokens separated by blanks, `#` starts a comment, UTF-8 text without NUL.
 *
 *     lex L;
 *     if (lex_open(&L, path, LEX_MAX_FILE, &e)) return e.code;
 *     while (lex_next(&L)) {            // skips blank and comment-only lines
 *         if (lex_is(&L, 0, "sphere")) { double r; if (lex_num(&L, 1, "radius", &r, &e)) ... }
 *     }
 *     lex_close(&L);
 * Errors come back as "FILE:LINE: ..." with the current line.
 */
#ifndef LDIR_LEX_H
#define LDIR_LEX_H

#include <stddef.h>

#include "core/err.h"

#define LEX_MAX_TOKENS 64
#define LEX_MAX_FILE ((size_t)64 << 20) /* text inputs above 64 MiB are refused */

typedef struct lex {
    const char *path;
    char *buf;       /* whole file, tokens are cut in place */
    size_t len, pos;
    int line;        /* 1-based number of the current line */
    int ntok;
    char *tok[LEX_MAX_TOKENS];
} lex;

/* LDIR_EFORMAT unless text[0..len) is text: no NUL byte and well-formed UTF-8 (no overlong form,
 * no surrogate, nothing above U+10FFFF); the message names path and the line of the first bad
 * byte ("FILE:LINE: not UTF-8 text (byte 0xff)"). */
int lex_check_text(const char *path, const char *text, size_t len, ldir_err *e);
/* Read the file (at most max_bytes) and lex_check_text it. */
int lex_open(lex *L, const char *path, size_t max_bytes, ldir_err *e);
/* Lex from memory (copied); path is used in messages. */
int lex_open_mem(lex *L, const char *path, const char *text, size_t len, ldir_err *e);
void lex_close(lex *L);
/* Advance to the next line that has tokens; 0 at end of file. A line with more than
 * LEX_MAX_TOKENS tokens sets lex_overflow(). */
int lex_next(lex *L);
int lex_is(const lex *L, int i, const char *word);
/* Token i as a finite double / an int in [lo, hi]; what names the value in the message. */
int lex_num(const lex *L, int i, const char *what, double *out, ldir_err *e);
int lex_int(const lex *L, int i, const char *what, long lo, long hi, long *out, ldir_err *e);
/* Token i as a finite double in [lo, hi] (LDIR_ERANGE outside, "what 1e+308 is not in lo..hi"). */
int lex_num_in(const lex *L, int i, const char *what, double lo, double hi, double *out, ldir_err *e);
/* Error at the current line. */
int lex_err(const lex *L, ldir_err *e, int code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Fail unless the line has exactly n tokens (what names the directive). */
int lex_want(const lex *L, int n, const char *what, ldir_err *e);
/* 1 if the last lex_next stopped at a line with too many tokens. */
int lex_overflow(const lex *L);

/* Parse a whole string as a finite double / long (no trailing junk). 0 on success. */
int parse_double(const char *s, double *out);
int parse_long(const char *s, long *out);

#endif
