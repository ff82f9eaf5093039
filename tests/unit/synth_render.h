/* synth_render.h: the frame schedule (render/frame.h step 2) rebuilt from its definition, for the
 * tests that check frame_key against it (test_frame.c for the sparse and dense modes,
 * test_adaptive.c for the adaptive one; each had its own copy). Only "covers" differs by mode: the
 * test hands it in as a callback over the frames' cameras and selections it computed itself.
 *
 * Usage (include after cmocka.h; failures are cmocka assertions; static inline, so a test using a
 * part does not warn):
 *   static int covers(long m, long i, const void *ctx);   // does the LDI of frame m draw frame i?
 *   long key[N];
 *   long longest = synth_schedule_keys(N, covers, &ctx, key);   // key[k], and the longest run
 *   synth_check_keys(&r, &ds, &p, &o, key, N);   // frame_key agrees; r is frame_free()d after */
#ifndef LDIR_TEST_SYNTH_RENDER_H
#define LDIR_TEST_SYNTH_RENDER_H

#include "render/frame.h"

typedef int (*synth_covers_fn)(long m, long i, const void *ctx);

/* key[0..n-1] by the definition: a run starts at s; its key m is the last frame in
 * s..s + FRAME_LOOKAHEAD_MAX whose LDI covers every frame s..m; frames after m stay while m covers
 * them. Returns the longest run. */
static inline long synth_schedule_keys(long n, synth_covers_fn covers, const void *ctx, long *key)
{
    long s = 0, longest = 0;
    while (s < n) {
        long m = s;
        for (long j = s + 1; j < n && j - s <= FRAME_LOOKAHEAD_MAX; j++) {
            int ok = 1;
            for (long i = s; i <= j && ok; i++) ok = covers(j, i, ctx);
            if (!ok) break;
            m = j;
        }
        long t = m + 1;
        while (t < n && covers(m, t, ctx)) t++;
        for (long i = s; i < t; i++) key[i] = m;
        if (t - s > longest) longest = t - s;
        s = t;
    }
    return longest;
}

/* frame_key of r (frame_init'ed from ds, p, o) equals key[k] for every frame asked in order, and
 * on a fresh renderer asked backwards (the scan resumes only forwards). Frees r. */
static inline void synth_check_keys(frame_renderer *r, const dataset *ds, const campath *p,
                                    const frame_opts *o, const long *key, long n)
{
    ldir_err e = {0};
    for (long k = 0; k < n; k++) {
        long got;
        assert_int_equal(frame_key(r, k, &got, &e), 0);
        assert_int_equal(got, key[k]);
    }
    frame_free(r);
    assert_int_equal(frame_init(r, ds, p, o, &e), 0);
    for (long k = n - 1; k >= 0; k--) {
        long got;
        assert_int_equal(frame_key(r, k, &got, &e), 0);
        assert_int_equal(got, key[k]);
    }
    frame_free(r);
}

#endif
