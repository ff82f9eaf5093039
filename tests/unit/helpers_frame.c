/* helpers_frame.c: rendering a path frame by frame in the unit tests (helpers_frame.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "helpers_frame.h"

void load_path(campath *p, const char *text)
{
    ldir_err e = {0};
    if (path_parse("test.path", text, strlen(text), p, &e)) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(e.code, 0);
}

shot *shots_new(long n, int w, int h)
{
    shot *s = calloc((size_t)n, sizeof *s);
    assert_non_null(s);
    const size_t npx = (size_t)w * (size_t)h;
    for (long k = 0; k < n; k++) {
        s[k].npx = npx;
        s[k].rgb = calloc(3 * npx, sizeof(float));
        s[k].a = calloc(npx, sizeof(float));
        s[k].z = calloc(npx, sizeof(float));
        assert_true(s[k].rgb && s[k].a && s[k].z);
    }
    return s;
}

void shots_free(shot *s, long n)
{
    if (!s) return;
    for (long k = 0; k < n; k++) {
        free(s[k].rgb);
        free(s[k].a);
        free(s[k].z);
    }
    free(s);
}

void render_into(frame_renderer *r, long k, warp_out *f, shot *s)
{
    ldir_err e = {0};
    frame_stats st;
    if (frame_render(r, k, f, &st, &e)) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(e.code, 0);
    assert_int_equal((size_t)f->w * (size_t)f->h, s->npx);
    memcpy(s->rgb, f->rgb, 3 * s->npx * sizeof(float));
    memcpy(s->a, f->a, s->npx * sizeof(float));
    memcpy(s->z, f->z, s->npx * sizeof(float));
    s->key = st.key;
    s->regen = st.regenerated;
    s->loaded = st.loaded;
}

void shot_assert_same(const shot *a, const shot *b)
{
    assert_int_equal(a->npx, b->npx);
    assert_memory_equal(a->rgb, b->rgb, 3 * a->npx * sizeof(float));
    assert_memory_equal(a->a, b->a, a->npx * sizeof(float));
    assert_memory_equal(a->z, b->z, a->npx * sizeof(float));
}
