/* frames.c: frame patterns and frame specs (see frames.h). */
#include "core/frames.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"

/* The placeholder starting at p (if any): its length and width; 0 if none starts there. */
static size_t frames_placeholder_at(const char *p, int *width)
{
    if (*p == '@' || *p == '#') {
        size_t n = 0;
        while (p[n] == *p) n++;
        *width = *p == '#' && n == 1 ? FRAMES_HASH_DIGITS : (int)n;
        return n;
    }
    if (*p == '%') {
        size_t n = 1;
        int w = 0;
        if (p[n] == '0') n++;
        /* at most two digits of width: more is no frame number (FRAMES_MAX_NUMBER has 9) */
        for (int d = 0; d < 2 && p[n] >= '0' && p[n] <= '9'; d++) w = w * 10 + (p[n++] - '0');
        if (p[n] != 'd') return 0;
        *width = w;
        return n + 1;
    }
    return 0;
}

int frames_split(const char *pattern, frames_pat *p, ldir_err *e)
{
    memset(p, 0, sizeof *p);
    size_t len = strlen(pattern), at = 0, plen = 0;
    int width = 0;
    for (size_t i = 0; i < len;) {
        if (pattern[i] == '%' && pattern[i + 1] == '%') {
            i += 2;
            continue;
        }
        int w;
        size_t n = frames_placeholder_at(pattern + i, &w);
        if (n) {
            at = i;
            plen = n;
            width = w;
            i += n;
        } else {
            i++;
        }
    }
    if (!plen) {
        const char *slash = strrchr(pattern, '/');
        const char *dot = strrchr(slash ? slash : pattern, '.');
        at = dot ? (size_t)(dot - pattern) : len;
        width = FRAMES_HASH_DIGITS;
    }
    /* pre and suf with "%%" made '%' */
    char *dst[2] = {p->pre, p->suf};
    size_t from[2] = {0, at + plen}, to[2] = {at, len};
    for (int s = 0; s < 2; s++) {
        size_t o = 0;
        for (size_t i = from[s]; i < to[s]; i++) {
            if (pattern[i] == '%' && pattern[i + 1] == '%' && i + 1 < to[s]) i++;
            if (o + 1 >= sizeof p->pre) return err_set(e, LDIR_ERANGE, pattern, 0, "path too long");
            dst[s][o++] = pattern[i];
        }
        dst[s][o] = 0;
    }
    if (!plen) {
        /* ".####" goes before the extension: the dot belongs to the suffix, add one to pre */
        size_t o = strlen(p->pre);
        if (o + 1 >= sizeof p->pre) return err_set(e, LDIR_ERANGE, pattern, 0, "path too long");
        p->pre[o] = '.';
        p->pre[o + 1] = 0;
    }
    p->width = width;
    p->has_placeholder = plen > 0;
    return 0;
}

int frames_has_placeholder(const char *pattern)
{
    frames_pat p;
    return frames_split(pattern, &p, NULL) == 0 && p.has_placeholder;
}

int frames_name(const char *pattern, long frame, char *out, size_t n, ldir_err *e)
{
    frames_pat p;
    if (frames_split(pattern, &p, e)) return e ? e->code : LDIR_ERANGE;
    if (frame < 0 || frame > FRAMES_MAX_NUMBER)
        return err_set(e, LDIR_ERANGE, pattern, 0, "frame %ld is not in 0..%ld", frame, FRAMES_MAX_NUMBER);
    int r = snprintf(out, n, "%s%0*ld%s", p.pre, p.width, frame, p.suf);
    if (r < 0 || (size_t)r >= n) return err_set(e, LDIR_ERANGE, pattern, 0, "path too long");
    return 0;
}

/* ---- frame specs ---- */

/* A decimal at *s (no sign, no blanks), at most FRAMES_MAX_NUMBER; advances *s. */
static int frames_number(const char **s, long *v)
{
    const char *p = *s;
    long x = 0;
    if (*p < '0' || *p > '9') return -1;
    for (; *p >= '0' && *p <= '9'; p++) {
        x = x * 10 + (*p - '0');
        if (x > FRAMES_MAX_NUMBER) return -1;
    }
    *v = x;
    *s = p;
    return 0;
}

typedef struct frames_item {
    long a, b, step;
} frames_item;

/* One item "K", "A-B" or "A-BxS" from *s up to ',' or the end. */
static int frames_item_parse(const char **s, frames_item *it)
{
    if (frames_number(s, &it->a)) return -1;
    it->b = it->a;
    it->step = 1;
    if (**s == '-') {
        (*s)++;
        if (frames_number(s, &it->b) || it->b < it->a) return -1;
        if (**s == 'x') {
            (*s)++;
            if (frames_number(s, &it->step) || it->step < 1) return -1;
        }
    }
    return **s == ',' || **s == 0 ? 0 : -1;
}

static int frames_cmp(const void *x, const void *y)
{
    long a = *(const long *)x, b = *(const long *)y;
    return (a > b) - (a < b);
}

int frames_parse(const char *spec, frame_list *out, ldir_err *e)
{
    memset(out, 0, sizeof *out);
    /* pass 1: syntax and count, before any allocation */
    long total = 0;
    const char *s = spec;
    for (;;) {
        const char *item = s;
        frames_item it;
        if (frames_item_parse(&s, &it)) {
            const char *end = strchr(item, ',');
            int n = end ? (int)(end - item) : (int)strlen(item);
            return err_set(e, LDIR_EUSAGE, NULL, 0,
                           "frames '%.*s': want K, A-B or A-BxS (0 <= A <= B <= %ld, S >= 1), comma-separated",
                           n, item, FRAMES_MAX_NUMBER);
        }
        long cnt = (it.b - it.a) / it.step + 1;
        if (cnt > FRAMES_MAX_COUNT - total)
            return err_set(e, LDIR_ERANGE, NULL, 0, "frames '%s': more than %ld frames", spec, FRAMES_MAX_COUNT);
        total += cnt;
        if (*s == 0) break;
        s++;
    }
    size_t bytes;
    if (alloc_size3((size_t)total, sizeof(long), 1, &bytes) || !(out->k = ldir_malloc(bytes)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %ld frames", total);
    /* pass 2: expand (the syntax is known to be good) */
    long n = 0;
    s = spec;
    for (;;) {
        frames_item it;
        (void)frames_item_parse(&s, &it);
        for (long k = it.a; k <= it.b; k += it.step) out->k[n++] = k;
        if (*s == 0) break;
        s++;
    }
    qsort(out->k, (size_t)n, sizeof *out->k, frames_cmp);
    long m = 0;
    for (long i = 0; i < n; i++)
        if (m == 0 || out->k[i] != out->k[m - 1]) out->k[m++] = out->k[i];
    out->n = m;
    return 0;
}

int frames_all(long n, frame_list *out, ldir_err *e)
{
    memset(out, 0, sizeof *out);
    size_t bytes;
    if (n < 0 || n > FRAMES_MAX_COUNT)
        return err_set(e, LDIR_ERANGE, NULL, 0, "%ld frames: at most %ld", n, FRAMES_MAX_COUNT);
    if (alloc_size3((size_t)(n ? n : 1), sizeof(long), 1, &bytes) || !(out->k = ldir_malloc(bytes)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %ld frames", n);
    for (long k = 0; k < n; k++) out->k[k] = k;
    out->n = n;
    return 0;
}

void frames_free(frame_list *l)
{
    ldir_free(l->k);
    l->k = NULL;
    l->n = 0;
}
