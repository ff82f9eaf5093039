/* helpers_frame.h: rendering a path frame by frame in the unit tests (test_adaptive.c,
 * test_frame.c). A shot is one rendered frame's pixels (w x h, copied out of the warp_out) and
 * what frame_render said about it; frames are compared pixel for pixel with shot_assert_same.
 *
 *   campath p;  load_path(&p, "res 40 30\nfov 30\norbit ...\n");    // path_parse, asserts success
 *   shot *s = shots_new(n, w, h);                                    // n zeroed shots
 *   render_into(&r, k, &f, &s[k]);                                   // frame_render(k), asserts
 *   shot_assert_same(&a, &b);                                        // rgb, a, z bit for bit
 *   shots_free(s, n);
 * Every failure is a cmocka assertion. */
#ifndef LDIR_TEST_HELPERS_FRAME_H
#define LDIR_TEST_HELPERS_FRAME_H

#include <stddef.h>

#include "render/frame.h"
#include "scene/path.h"

typedef struct shot {
    float *rgb, *a, *z; /* 3 * w * h, w * h, w * h */
    size_t npx;         /* w * h */
    long key;           /* frame_stats.key */
    int regen, loaded;  /* frame_stats.regenerated, .loaded */
} shot;

void load_path(campath *p, const char *text);
shot *shots_new(long n, int w, int h);
void shots_free(shot *s, long n);
void render_into(frame_renderer *r, long k, warp_out *f, shot *s);
void shot_assert_same(const shot *a, const shot *b);

#endif
