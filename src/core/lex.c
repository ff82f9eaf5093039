/* lex.c: line-oriented tokenizer (see lex.h). */
#include "core/lex.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"



int parse_double(const char *s, double *out)
{
    if (!s || !*s) return -1;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (*end || errno == ERANGE || !isfinite(v)) return -1;
    /* strtod accepts "nan", "inf", hex floats: only plain decimals are numbers here. */
    for (const char *p = s; *p; p++)
        if (!strchr("0123456789+-.eE", *p)) return -1;
    *out = v;
    return 0;
}

int parse_long(const char *s, long *out)
{
    if (!s || !*s) return -1;
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*end || errno == ERANGE) return -1;
    *out = v;
    return 0;
}

/* Length of the well-formed UTF-8 sequence at s (n bytes left), or 0 if it is not one
 * (RFC 3629: the lead byte's range bounds the second byte, so overlongs and surrogates fail). */
static size_t lex_utf8_len(const unsigned char *s, size_t n)
{
    const unsigned c = s[0];
    if (c < 0x80) return 1;
    size_t k;
    unsigned lo = 0x80, hi = 0xbf;
    if (c >= 0xc2 && c <= 0xdf) k = 2;
    else if (c >= 0xe0 && c <= 0xef) {
        k = 3;
        if (c == 0xe0) lo = 0xa0;      /* overlong below U+0800 */
        else if (c == 0xed) hi = 0x9f; /* U+D800..U+DFFF: surrogates */
    } else if (c >= 0xf0 && c <= 0xf4) {
        k = 4;
        if (c == 0xf0) lo = 0x90;      /* overlong below U+10000 */
        else if (c == 0xf4) hi = 0x8f; /* above U+10FFFF */
    } else
        return 0;
    if (n < k || s[1] < lo || s[1] > hi) return 0;
    for (size_t i = 2; i < k; i++)
        if (s[i] < 0x80 || s[i] > 0xbf) return 0;
    return k;
}

int lex_check_text(const char *path, const char *text, size_t len, ldir_err *e)
{
    const unsigned char *s = (const unsigned char *)text;
    int line = 1;
    for (size_t i = 0; i < len;) {
        if (s[i] == 0) return err_set(e, LDIR_EFORMAT, path, line, "not a text file (NUL byte)");
        size_t k = lex_utf8_len(s + i, len - i);
        if (!k) return err_set(e, LDIR_EFORMAT, path, line, "not UTF-8 text (byte 0x%02x)", s[i]);
        line += s[i] == '\n';
        i += k;
    }
    return 0;
}

int lex_open_mem(lex *L, const char *path, const char *text, size_t len, ldir_err *e)
{
    memset(L, 0, sizeof *L);
    L->path = path;
    int rc = lex_check_text(path, text, len, e);
    if (rc) return rc;
    L->buf = ldir_malloc(len + 1);
    if (!L->buf) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory reading %zu bytes", len);
    memcpy(L->buf, text, len);
    L->buf[len] = 0;
    L->len = len;
    return 0;
}

int lex_open(lex *L, const char *path, size_t max_bytes, ldir_err *e)
{
    memset(L, 0, sizeof *L);
    L->path = path;
    FILE *f;
    int rc = fs_fopen_regular(path, &f, e);
    if (rc) return rc;
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len == cap) {
            if (cap >= max_bytes) {
                rc = err_set(e, LDIR_ERANGE, path, 0, "file is larger than %zu bytes", max_bytes);
                goto cleanup;
            }
            size_t ncap = cap ? cap * 2 : 4096;
            if (ncap > max_bytes) ncap = max_bytes;
            char *nb = ldir_realloc(buf, ncap + 1);
            if (!nb) {
                rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
                goto cleanup;
            }
            buf = nb;
            cap = ncap;
        }
        size_t n = fread(buf + len, 1, cap - len, f);
        len += n;
        if (n == 0) break;
    }
    if (ferror(f)) {
        rc = err_set(e, LDIR_EIO, path, 0, "read error");
        goto cleanup;
    }
    if (buf && (rc = lex_check_text(path, buf, len, e))) goto cleanup;
    if (!buf) {
        buf = ldir_malloc(1);
        if (!buf) {
            rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
            goto cleanup;
        }
    }
    buf[len] = 0;
    L->buf = buf;
    L->len = len;
    buf = NULL;
cleanup:
    ldir_free(buf);
    fclose(f);
    return rc;
}

void lex_close(lex *L)
{
    ldir_free(L->buf);
    L->buf = NULL;
}

int lex_next(lex *L)
{

    while (L->pos < L->len) {
        char *s = L->buf + L->pos;
        char *nl = strchr(s, '\n');
        size_t n = nl ? (size_t)(nl - s) : strlen(s);
        L->pos += n + (nl ? 1 : 0);
        L->line++;
        s[n] = 0;
        char *hash = strchr(s, '#');
        if (hash) *hash = 0;
        L->ntok = 0;
        char *save = NULL;
        for (char *t = strtok_r(s, " \t\r\v\f", &save); t; t = strtok_r(NULL, " \t\r\v\f", &save)) {
            if (L->ntok == LEX_MAX_TOKENS) {
                L->ntok = LEX_MAX_TOKENS + 1; /* overflow marker */
                break;
            }
            L->tok[L->ntok++] = t;
        }
        if (L->ntok > 0) return 1;
    }
    L->ntok = 0;
    return 0;
}

int lex_overflow(const lex *L) { return L->ntok > LEX_MAX_TOKENS; }

int lex_is(const lex *L, int i, const char *word)
{
    return i < L->ntok && i < LEX_MAX_TOKENS && strcmp(L->tok[i], word) == 0;
}

int lex_err(const lex *L, ldir_err *e, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    err_setv(e, code, L->path, L->line, fmt, ap);
    va_end(ap);
    return code;
}

int lex_num(const lex *L, int i, const char *what, double *out, ldir_err *e)
{
    if (i >= L->ntok || i >= LEX_MAX_TOKENS)
        return lex_err(L, e, LDIR_ESYNTAX, "missing number for %s", what);
    if (parse_double(L->tok[i], out))
        return lex_err(L, e, LDIR_ESYNTAX, "expected a finite number for %s, got '%s'", what,
                       L->tok[i]);
    return 0;
}

int lex_num_in(const lex *L, int i, const char *what, double lo, double hi, double *out, ldir_err *e)
{
    int rc = lex_num(L, i, what, out, e);
    if (rc) return rc;
    if (!(*out >= lo && *out <= hi))
        return lex_err(L, e, LDIR_ERANGE, "%s %g is not in %g..%g", what, *out, lo, hi);
    return 0;
}

int lex_int(const lex *L, int i, const char *what, long lo, long hi, long *out, ldir_err *e)
{
    if (i >= L->ntok || i >= LEX_MAX_TOKENS)
        return lex_err(L, e, LDIR_ESYNTAX, "missing integer for %s", what);
    long v;
    if (parse_long(L->tok[i], &v))
        return lex_err(L, e, LDIR_ESYNTAX, "expected an integer for %s, got '%s'", what, L->tok[i]);
    if (v < lo || v > hi)
        return lex_err(L, e, LDIR_ERANGE, "%s %ld is not in %ld..%ld", what, v, lo, hi);
    *out = v;
    return 0;
}

int lex_want(const lex *L, int n, const char *what, ldir_err *e)
{
    if (L->ntok > LEX_MAX_TOKENS)
        return lex_err(L, e, LDIR_ESYNTAX, "too many values on one line");
    if (L->ntok < n) return lex_err(L, e, LDIR_ESYNTAX, "%s: missing values (expected %d)", what, n - 1);
    if (L->ntok > n)
        return lex_err(L, e, LDIR_ESYNTAX, "%s: unexpected '%s' (expected %d values)", what,
                       L->tok[n], n - 1);
    return 0;
}
