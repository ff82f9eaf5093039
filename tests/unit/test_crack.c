/* test_crack.c: the crack fill's rules (render/crack.h) on small frames built by hand, the
 * row-ring kernel against a plain reference that reads every decision from a copy of the input, and
 * crack_fill_rows (given the frame's row spans) against crack_fill, with poisoned scratch. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "render/crack.h"

#define W 7
#define H 5

/* rgb of a plane pixel encodes its position (linear in i, j), so the average of any symmetric pair
 * of neighbours is the pixel's own code: a filled pixel must come out as col(i, j). */
static float col_r(int i) { return 0.1f * (float)i; }
static float col_g(int j) { return 0.05f * (float)j; }
#define COL_B 0.5f

static void frame_new(warp_out *f, int w, int h)
{
    ldir_err e = {0};
    assert_int_equal(warp_out_init(f, w, h, &e), 0);
    size_t n = (size_t)w * (size_t)h;
    memset(f->rgb, 0, 3 * n * sizeof(float));
    memset(f->a, 0, n * sizeof(float));
    memset(f->z, 0, n * sizeof(float));
    for (size_t p = 0; p < n; p++) f->src[p] = WARP_NONE;
}

static void px_set(warp_out *f, int i, int j, float z)
{
    size_t p = (size_t)j * (size_t)f->w + (size_t)i;
    f->rgb[3 * p] = col_r(i);
    f->rgb[3 * p + 1] = col_g(j);
    f->rgb[3 * p + 2] = COL_B;
    f->a[p] = 1;
    f->z[p] = z;
    f->src[p] = (uint32_t)p;
}

static void px_hole(warp_out *f, int i, int j)
{
    size_t p = (size_t)j * (size_t)f->w + (size_t)i;
    f->rgb[3 * p] = f->rgb[3 * p + 1] = f->rgb[3 * p + 2] = 0;
    f->a[p] = 0;
    f->z[p] = 0;
    f->src[p] = WARP_NONE;
}

/* A w x h plane at depth z. */
static void plane(warp_out *f, int w, int h, float z)
{
    frame_new(f, w, h);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) px_set(f, i, j, z);
}

static void run(warp_out *f, double tol, crack_stats *st)
{
    crack_buf b = {0};
    ldir_err e = {0};
    assert_int_equal(crack_buf_init(&b, f->w, &e), 0);
    crack_fill(f, &b, tol, st);
    crack_buf_free(&b);
}

static size_t idx(const warp_out *f, int i, int j) { return (size_t)j * (size_t)f->w + (size_t)i; }

/* Pixel (i, j) is the plane's own value at depth z. */
static void assert_plane_px(const warp_out *f, int i, int j, float z)
{
    size_t p = idx(f, i, j);
    assert_true(f->a[p] == 1);
    assert_true(fabsf(f->z[p] - z) <= 1e-6f * z);
    assert_true(fabsf(f->rgb[3 * p] - col_r(i)) < 1e-6f);
    assert_true(fabsf(f->rgb[3 * p + 1] - col_g(j)) < 1e-6f);
    assert_true(fabsf(f->rgb[3 * p + 2] - COL_B) < 1e-6f);
}

/* Frames equal bit for bit. */
static int frame_eq(const warp_out *x, const warp_out *y)
{
    size_t n = (size_t)x->w * (size_t)x->h;
    return x->w == y->w && x->h == y->h && !memcmp(x->rgb, y->rgb, 3 * n * sizeof(float)) &&
           !memcmp(x->a, y->a, n * sizeof(float)) && !memcmp(x->z, y->z, n * sizeof(float)) &&
           !memcmp(x->src, y->src, n * sizeof(uint32_t));
}

static void frame_copy(warp_out *dst, const warp_out *s)
{
    frame_new(dst, s->w, s->h);
    size_t n = (size_t)s->w * (size_t)s->h;
    memcpy(dst->rgb, s->rgb, 3 * n * sizeof(float));
    memcpy(dst->a, s->a, n * sizeof(float));
    memcpy(dst->z, s->z, n * sizeof(float));
    memcpy(dst->src, s->src, n * sizeof(uint32_t));
}

static void test_vertical_crack_filled(void **state)
{
    (void)state;
    warp_out f;
    plane(&f, W, H, 2.0f);
    for (int j = 0; j < H; j++) px_hole(&f, 3, j);
    warp_out in;
    frame_copy(&in, &f);
    crack_stats st = {99, 99};
    run(&f, 0, &st);
    assert_int_equal(st.filled, H);
    assert_int_equal(st.replaced, 0);
    for (int j = 0; j < H; j++) {
        assert_plane_px(&f, 3, j, 2.0f); /* average of (2, j) and (4, j): the code of (3, j) */
        /* equal depths: the smaller src, i.e. the left neighbour's */
        assert_int_equal(f.src[idx(&f, 3, j)], idx(&f, 2, j));
        for (int i = 0; i < W; i++) {
            if (i == 3) continue;
            size_t p = idx(&f, i, j);
            assert_true(f.a[p] == in.a[p] && f.z[p] == in.z[p] && f.src[p] == in.src[p]);
            assert_memory_equal(f.rgb + 3 * p, in.rgb + 3 * p, 3 * sizeof(float));
        }
    }
    warp_out_free(&in);
    warp_out_free(&f);
}

/* A sloped surface: depth grows 0.9 % of 2 m per pixel along x, so the left/right pair across a
 * crack differs by 1.8 % of 2 m (1.77 % of the nearer depth): within the 2 % tolerance. */
static void test_sloped_crack_takes_nearer_src(void **state)
{
    (void)state;
    warp_out f;
    frame_new(&f, W, H);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) px_set(&f, i, j, 2.0f * (1.0f + 0.009f * (float)i));
    px_hole(&f, 3, 2);
    crack_stats st;
    run(&f, 0, &st);
    assert_int_equal(st.filled, 1);
    size_t p = idx(&f, 3, 2);
    assert_true(f.a[p] == 1);
    assert_true(fabsf(f.z[p] - 2.0f * (1.0f + 0.009f * 3)) < 1e-6f);
    /* the up/down pair agrees too, with no depth difference at all: it beats the sloped left/right
     * pair, and its src is the smaller one (equal depths) */
    assert_int_equal(f.src[p], idx(&f, 3, 1));
    warp_out_free(&f);

    /* only the left/right pair exists (the pixels above and below are holes): the nearer one's src */
    frame_new(&f, W, H);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) px_set(&f, i, j, 2.0f * (1.0f + 0.009f * (float)(W - 1 - i)));
    px_hole(&f, 3, 2);
    px_hole(&f, 3, 1);
    px_hole(&f, 3, 3);
    px_hole(&f, 2, 1); /* kill both diagonals */
    px_hole(&f, 2, 3);
    run(&f, 0, &st);
    p = idx(&f, 3, 2);
    assert_true(f.a[p] == 1);
    assert_int_equal(f.src[p], idx(&f, 4, 2)); /* depth falls with i here: the right one is nearer */
    warp_out_free(&f);
}

static void test_two_surfaces_not_joined(void **state)
{
    (void)state;
    warp_out f;
    frame_new(&f, W, H);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) px_set(&f, i, j, i < 3 ? 2.0f : 3.0f);
    for (int j = 0; j < H; j++) px_hole(&f, 3, j);
    warp_out in;
    frame_copy(&in, &f);
    crack_stats st;
    run(&f, 0, &st);
    assert_int_equal(st.filled, 0);
    assert_int_equal(st.replaced, 0);
    assert_true(frame_eq(&f, &in));
    /* just outside the default tolerance: 2 vs 2.05 (2.5 %) stays open, 2 vs 2.03 (1.5 %) closes */
    for (int pass = 0; pass < 2; pass++) {
        warp_out g;
        float zr = pass ? 2.03f : 2.05f;
        frame_new(&g, W, H);
        for (int j = 0; j < H; j++)
            for (int i = 0; i < W; i++) px_set(&g, i, j, i < 3 ? 2.0f : zr);
        for (int j = 0; j < H; j++) px_hole(&g, 3, j);
        run(&g, 0, &st);
        assert_int_equal(st.filled, pass ? H : 0);
        warp_out_free(&g);
    }
    /* an explicit rel_tol is used: 2 vs 3 agree within 60 % */
    run(&f, 0.6, &st);
    assert_int_equal(st.filled, H);
    assert_true(fabsf(f.z[idx(&f, 3, 1)] - 2.5f) < 1e-6f);
    warp_out_free(&in);
    warp_out_free(&f);
}

static void test_wide_gap_stays(void **state)
{
    (void)state;
    /* columns 3 and 4 missing: a scan-order fill would close 4 from a filled 3 */
    warp_out f, in;
    plane(&f, W, H, 2.0f);
    for (int j = 0; j < H; j++) {
        px_hole(&f, 3, j);
        px_hole(&f, 4, j);
    }
    frame_copy(&in, &f);
    crack_stats st;
    run(&f, 0, &st);
    assert_int_equal(st.filled, 0);
    assert_true(frame_eq(&f, &in));
    warp_out_free(&f);
    warp_out_free(&in);
    /* holes at (3,1) (2,2) (3,2) (4,3) (2,3): every one but (3,2) closes from the input. (3,2) has
     * a covered pair only once (3,1) or (2,2) is filled, which a pass writing in place (row above,
     * or left neighbour) would use; and its transpose */
    for (int tr = 0; tr < 2; tr++) {
        static const int hx[5] = {3, 2, 3, 4, 2}, hy[5] = {1, 2, 2, 3, 3};
        plane(&f, 6, 6, 2.0f);
        for (int k = 0; k < 5; k++) px_hole(&f, tr ? hy[k] : hx[k], tr ? hx[k] : hy[k]);
        run(&f, 0, &st);
        assert_int_equal(st.filled, 4);
        assert_true(f.a[idx(&f, tr ? 2 : 3, tr ? 3 : 2)] == 0);
        for (int k = 0; k < 5; k++)
            if (k != 2) assert_true(f.a[idx(&f, tr ? hy[k] : hx[k], tr ? hx[k] : hy[k])] == 1);
        warp_out_free(&f);
    }
    /* a 2 x 2 hole inside a plane: along one diagonal each of its pixels is a 1-pixel gap (the
     * other diagonal runs through the block), so all four close, each from that diagonal pair */
    plane(&f, W, H, 2.0f);
    px_hole(&f, 3, 2);
    px_hole(&f, 4, 2);
    px_hole(&f, 3, 3);
    px_hole(&f, 4, 3);
    run(&f, 0, &st);
    assert_int_equal(st.filled, 4);
    assert_int_equal(f.src[idx(&f, 3, 2)], idx(&f, 4, 1)); /* up-right / down-left: smaller src */
    assert_int_equal(f.src[idx(&f, 4, 2)], idx(&f, 3, 1)); /* up-left / down-right */
    for (int j = 2; j < 4; j++)
        for (int i = 3; i < 5; i++) assert_plane_px(&f, i, j, 2.0f);
    warp_out_free(&f);
    /* a 3 x 3 hole: only its corners are 1-pixel gaps (along the diagonal that leaves the block);
     * the edge middles and the centre stay open */
    plane(&f, W, H, 2.0f);
    for (int j = 1; j < 4; j++)
        for (int i = 2; i < 5; i++) px_hole(&f, i, j);
    run(&f, 0, &st);
    assert_int_equal(st.filled, 4);
    for (int j = 1; j < 4; j++)
        for (int i = 2; i < 5; i++)
            assert_true((f.a[idx(&f, i, j)] != 0) == (i != 3 && j != 2));
    warp_out_free(&f);
}

static void test_far_replaced_near_kept(void **state)
{
    (void)state;
    warp_out f, in;
    plane(&f, W, H, 2.0f);
    px_set(&f, 3, 2, 5.0f); /* background through a crack */
    px_set(&f, 1, 1, 1.0f); /* a near speck: legitimate */
    px_set(&f, 5, 3, 2.03f); /* 1.5 % farther: the same surface, kept */
    frame_copy(&in, &f);
    crack_stats st;
    run(&f, 0, &st);
    assert_int_equal(st.filled, 0);
    assert_int_equal(st.replaced, 1);
    assert_plane_px(&f, 3, 2, 2.0f);
    assert_int_equal(f.src[idx(&f, 3, 2)], idx(&f, 2, 2));
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            if (i == 3 && j == 2) continue;
            size_t p = idx(&f, i, j);
            assert_true(f.z[p] == in.z[p] && f.src[p] == in.src[p]);
        }
    warp_out_free(&f);
    warp_out_free(&in);

    /* a 1-px near rod across a plane stays; a 1-px far line through a near plane is replaced */
    plane(&f, W, H, 2.0f);
    for (int j = 0; j < H; j++) px_set(&f, 3, j, 1.0f);
    frame_copy(&in, &f);
    run(&f, 0, &st);
    assert_int_equal(st.replaced, 0);
    assert_true(frame_eq(&f, &in));
    warp_out_free(&f);
    warp_out_free(&in);
    plane(&f, W, H, 2.0f);
    for (int j = 0; j < H; j++) px_set(&f, 3, j, 4.0f);
    run(&f, 0, &st);
    assert_int_equal(st.replaced, H);
    for (int j = 0; j < H; j++) assert_plane_px(&f, 3, j, 2.0f);
    warp_out_free(&f);
}

static void test_border(void **state)
{
    (void)state;
    warp_out f;
    plane(&f, W, H, 2.0f);
    px_hole(&f, 0, 0);     /* corner: no pair inside */
    px_hole(&f, 0, 2);     /* left column: up/down only */
    px_hole(&f, 3, 0);     /* top row: left/right only */
    px_hole(&f, W - 1, H - 1);
    px_set(&f, W - 1, 2, 6.0f); /* far on the right column: replaced from up/down */
    px_set(&f, 0, H - 1, 6.0f); /* far in a corner: no pair */
    crack_stats st;
    run(&f, 0, &st);
    assert_int_equal(st.filled, 2);
    assert_int_equal(st.replaced, 1);
    assert_true(f.a[idx(&f, 0, 0)] == 0 && f.a[idx(&f, W - 1, H - 1)] == 0);
    assert_plane_px(&f, 0, 2, 2.0f);
    assert_int_equal(f.src[idx(&f, 0, 2)], idx(&f, 0, 1));
    assert_plane_px(&f, 3, 0, 2.0f);
    assert_plane_px(&f, W - 1, 2, 2.0f);
    assert_true(f.z[idx(&f, 0, H - 1)] == 6.0f);
    warp_out_free(&f);

    /* one-pixel-wide and one-pixel-high frames */
    plane(&f, 1, 5, 3.0f);
    px_hole(&f, 0, 2);
    px_hole(&f, 0, 4);
    run(&f, 0, &st);
    assert_int_equal(st.filled, 1);
    assert_plane_px(&f, 0, 2, 3.0f);
    assert_true(f.a[4] == 0);
    warp_out_free(&f);
    plane(&f, 5, 1, 3.0f);
    px_set(&f, 2, 0, 9.0f);
    px_hole(&f, 0, 0);
    run(&f, 0, &st);
    assert_int_equal(st.filled, 0);
    assert_int_equal(st.replaced, 1);
    assert_plane_px(&f, 2, 0, 3.0f);
    warp_out_free(&f);
    plane(&f, 1, 1, 3.0f);
    run(&f, 0, &st);
    assert_int_equal(st.filled + st.replaced, 0);
    warp_out_free(&f);
}

/* --- random frames: reference, transpose, finiteness ------------------------------------------ */

static uint64_t rng_state;
static double rnd(void)
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

/* Holes with probability ph; depth from one of three surfaces (2, 2.6, 3.5 m) with +-1.5 % noise. */
static void random_frame(warp_out *f, int w, int h, double ph)
{
    frame_new(f, w, h);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            size_t p = idx(f, i, j);
            if (rnd() < ph) continue;
            static const float base[3] = {2.0f, 2.6f, 3.5f};
            int s = (int)(rnd() * 3) % 3;
            f->z[p] = base[s] * (float)(1.0 + 0.03 * (rnd() - 0.5));
            f->a[p] = 1;
            for (int c = 0; c < 3; c++) f->rgb[3 * p + c] = (float)rnd();
            f->src[p] = (uint32_t)(rnd() * 1e6);
        }
}

/* The rules written the plain way: every neighbour read from an untouched copy of the input. */
static void reference(warp_out *f, float tol)
{
    warp_out in;
    frame_copy(&in, f);
    static const int pairs[4][4] = {{-1, 0, 1, 0}, {0, -1, 0, 1}, {-1, -1, 1, 1}, {1, -1, -1, 1}};
    for (int j = 0; j < f->h; j++)
        for (int i = 0; i < f->w; i++) {
            size_t p = idx(f, i, j);
            int hole = in.a[p] == 0, best = -1;
            double bestrel = 0;
            for (int k = 0; k < 4; k++) {
                int i1 = i + pairs[k][0], j1 = j + pairs[k][1], i2 = i + pairs[k][2], j2 = j + pairs[k][3];
                if (i1 < 0 || i2 < 0 || j1 < 0 || j2 < 0 || i1 >= f->w || i2 >= f->w || j1 >= f->h ||
                    j2 >= f->h)
                    continue;
                size_t p1 = idx(f, i1, j1), p2 = idx(f, i2, j2);
                if (in.a[p1] == 0 || in.a[p2] == 0) continue;
                float z1 = in.z[p1], z2 = in.z[p2], lo = fminf(z1, z2), hi = fmaxf(z1, z2);
                if (!(lo > 0) || hi - lo > tol * lo) continue;
                if (!hole && !(in.z[p] > hi * (1.0f + tol))) continue;
                double rel = (double)(hi - lo) / lo;
                if (best < 0 || rel < bestrel) {
                    best = k;
                    bestrel = rel;
                }
            }
            if (best < 0) continue;
            size_t p1 = idx(f, i + pairs[best][0], j + pairs[best][1]);
            size_t p2 = idx(f, i + pairs[best][2], j + pairs[best][3]);
            for (int c = 0; c < 3; c++) f->rgb[3 * p + c] = 0.5f * (in.rgb[3 * p1 + c] + in.rgb[3 * p2 + c]);
            f->z[p] = 0.5f * (in.z[p1] + in.z[p2]);
            f->a[p] = 1;
            f->src[p] = in.z[p1] < in.z[p2] ? in.src[p1] : in.z[p2] < in.z[p1] ? in.src[p2]
                        : in.src[p1] < in.src[p2] ? in.src[p1] : in.src[p2];
        }
    warp_out_free(&in);
}

static void transpose(const warp_out *s, warp_out *t)
{
    frame_new(t, s->h, s->w);
    for (int j = 0; j < s->h; j++)
        for (int i = 0; i < s->w; i++) {
            size_t p = idx(s, i, j), q = idx(t, j, i);
            memcpy(t->rgb + 3 * q, s->rgb + 3 * p, 3 * sizeof(float));
            t->a[q] = s->a[p];
            t->z[q] = s->z[p];
            t->src[q] = s->src[p];
        }
}

static void test_matches_reference(void **state)
{
    (void)state;
    rng_state = 12345;
    static const int sizes[][2] = {{23, 17}, {1, 9}, {9, 1}, {2, 2}, {2, 7}, {64, 3}, {40, 40}};
    size_t total_filled = 0, total_replaced = 0;
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (int rep = 0; rep < 6; rep++) {
            warp_out f, g;
            random_frame(&f, sizes[s][0], sizes[s][1], 0.1 + 0.1 * rep);
            frame_copy(&g, &f);
            crack_buf b = {0};
            ldir_err e = {0};
            /* a buffer wider than the frame serves it too */
            assert_int_equal(crack_buf_init(&b, f.w + rep, &e), 0);
            crack_stats st;
            crack_fill(&f, &b, 0, &st);
            crack_buf_free(&b);
            reference(&g, (float)CRACK_REL_TOL);
            assert_true(frame_eq(&f, &g));
            total_filled += st.filled;
            total_replaced += st.replaced;
            warp_out_free(&f);
            warp_out_free(&g);
        }
    /* the random frames exercise both rules */
    assert_true(total_filled > 100 && total_replaced > 100);
}

static void test_transpose_invariant(void **state)
{
    (void)state;
    rng_state = 777;
    for (int rep = 0; rep < 5; rep++) {
        warp_out f, t, ft;
        random_frame(&f, 31, 19, 0.15 * (rep + 1));
        transpose(&f, &t);
        crack_stats s1, s2;
        run(&f, 0, &s1);
        run(&t, 0, &s2);
        transpose(&f, &ft);
        /* random depths: no two pairs tie, so the tie order (left/right before up/down) is moot */
        assert_true(frame_eq(&ft, &t));
        assert_int_equal(s1.filled, s2.filled);
        assert_int_equal(s1.replaced, s2.replaced);
        warp_out_free(&f);
        warp_out_free(&t);
        warp_out_free(&ft);
    }
}

static void test_counts_and_finite(void **state)
{
    (void)state;
    rng_state = 4242;
    for (int rep = 0; rep < 4; rep++) {
        warp_out f;
        random_frame(&f, 37, 29, 0.2 * (rep + 1));
        size_t n = (size_t)f.w * f.h, before = 0, after = 0, zchanged = 0;
        for (size_t p = 0; p < n; p++) before += f.a[p] != 0;
        warp_out in;
        frame_copy(&in, &f);
        crack_stats st;
        run(&f, 0, &st);
        for (size_t p = 0; p < n; p++) {
            after += f.a[p] != 0;
            zchanged += in.a[p] != 0 && f.z[p] != in.z[p];
            assert_true(isfinite(f.z[p]) && isfinite(f.a[p]));
            for (int c = 0; c < 3; c++) assert_true(isfinite(f.rgb[3 * p + c]));
            assert_true((f.a[p] != 0) == (f.src[p] != WARP_NONE));
        }
        assert_int_equal(after - before, st.filled);
        assert_int_equal(zchanged, st.replaced); /* a replaced pixel always gets a nearer depth */
        warp_out_free(&f);
        warp_out_free(&in);
    }
    /* st may be NULL */
    warp_out f;
    plane(&f, W, H, 2.0f);
    px_hole(&f, 3, 2);
    run(&f, 0, NULL);
    assert_true(f.a[idx(&f, 3, 2)] == 1);
    warp_out_free(&f);
}

/* --- row spans: crack_fill_rows against crack_fill ---------------------------------------------- */

/* A frame whose coverage lies in one random interval per row (some rows empty), with holes inside;
 * span gets the intervals: tight (first covered .. last + 1) when tight, else the generating
 * intervals widened by up to 3 (possibly past the frame), empty rows as (w, 0) or (0, 0). */
static void random_span_frame(warp_out *f, int w, int h, double ph, int tight, int32_t *span)
{
    frame_new(f, w, h);
    for (int j = 0; j < h; j++) {
        int lo = 0, hi = 0;
        if (rnd() >= 0.3) {
            lo = (int)(rnd() * w);
            hi = lo + 1 + (int)(rnd() * (w - lo));
        }
        int c0 = w, c1 = 0;
        for (int i = lo; i < hi; i++) {
            if (rnd() < ph) continue;
            size_t p = idx(f, i, j);
            static const float base[2] = {2.0f, 3.0f};
            f->z[p] = base[(int)(rnd() * 2) % 2] * (float)(1.0 + 0.02 * (rnd() - 0.5));
            f->a[p] = 1;
            for (int c = 0; c < 3; c++) f->rgb[3 * p + c] = (float)rnd();
            f->src[p] = (uint32_t)(rnd() * 1e6);
            if (i < c0) c0 = i;
            c1 = i + 1;
        }
        if (tight) {
            span[2 * j] = c0 < c1 ? c0 : 0;
            span[2 * j + 1] = c0 < c1 ? c1 : 0;
        } else if (lo < hi) {
            span[2 * j] = lo - (int)(rnd() * 4);
            span[2 * j + 1] = hi + (int)(rnd() * 4);
        } else {
            span[2 * j] = rnd() < 0.5 ? w : 0;
            span[2 * j + 1] = 0;
        }
    }
}

/* Scratch rows full of values that look covered and agreeing: a read of a slot entry the pass did
 * not copy this frame would fill or replace pixels crack_fill leaves alone. */
static void poison(crack_buf *b)
{
    size_t w = (size_t)b->w;
    for (int s = 0; s < 2; s++) {
        float *r = b->f + 5 * w * (size_t)s;
        for (size_t i = 0; i < 5 * w; i++) r[i] = i >= 3 * w && i < 4 * w ? 1.0f : 2.0f;
        for (size_t i = 0; i < w; i++) b->src[w * (size_t)s + i] = 7;
    }
}

static void test_rows_match_whole(void **state)
{
    (void)state;
    rng_state = 99;
    static const int sizes[][2] = {{23, 17}, {1, 9}, {9, 1}, {2, 2}, {3, 7}, {64, 5}, {40, 40}};
    size_t total = 0;
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (int rep = 0; rep < 8; rep++) {
            int w = sizes[s][0], h = sizes[s][1];
            int32_t *span = ldir_malloc(2 * (size_t)h * sizeof *span);
            assert_non_null(span);
            warp_out f, g;
            random_span_frame(&f, w, h, 0.1 + 0.08 * rep, rep % 2, span);
            frame_copy(&g, &f);
            crack_buf b = {0}, bg = {0};
            ldir_err e = {0};
            assert_int_equal(crack_buf_init(&b, w + 2, &e), 0);
            assert_int_equal(crack_buf_init(&bg, w, &e), 0);
            poison(&b);
            crack_stats st, sg;
            warp_out in;
            frame_copy(&in, &f);
            crack_fill_rows(&f, &b, 0, span, &st);
            crack_fill(&g, &bg, 0, &sg);
            assert_true(frame_eq(&f, &g));
            /* crack_rows_reach holds every pixel covered after the fill and every changed one */
            for (int j = 0; j < h; j++) {
                int x0, x1;
                crack_rows_reach(span, w, h, j, &x0, &x1);
                for (int i = 0; i < w; i++) {
                    if (i >= x0 && i < x1) continue;
                    size_t q = idx(&f, i, j);
                    assert_true(f.a[q] == 0 && in.a[q] == 0 && f.src[q] == WARP_NONE);
                }
            }
            warp_out_free(&in);
            assert_int_equal(st.filled, sg.filled);
            assert_int_equal(st.replaced, sg.replaced);
            total += sg.filled + sg.replaced;
            crack_buf_free(&b);
            crack_buf_free(&bg);
            warp_out_free(&f);
            warp_out_free(&g);
            ldir_free(span);
        }
    assert_true(total > 200); /* the frames do exercise the rules */
}

/* A hole row with an empty span between two covered rows closes: its pixels lie outside their own
 * span but within the neighbours' (crack.h), so the row pass must visit them. */
static void test_rows_fill_outside_own_span(void **state)
{
    (void)state;
    warp_out f, g;
    plane(&f, W, 3, 2.0f);
    for (int i = 0; i < W; i++) px_hole(&f, i, 1);
    px_hole(&f, 0, 2); /* row 2 covers 1 .. W - 1 only */
    frame_copy(&g, &f);
    int32_t span[6] = {0, W, W, 0, 1, W};
    crack_buf b = {0};
    ldir_err e = {0};
    assert_int_equal(crack_buf_init(&b, W, &e), 0);
    poison(&b);
    crack_stats st, sg;
    crack_fill_rows(&f, &b, 0, span, &st);
    poison(&b);
    crack_fill_rows(&g, &b, 0, NULL, &sg);
    crack_buf_free(&b);
    assert_true(frame_eq(&f, &g));
    /* (0, 1), a border column, has only the up/down pair, which the hole (0, 2) breaks; the rest close */
    assert_int_equal(st.filled, W - 1);
    assert_int_equal(sg.filled, W - 1);
    assert_true(f.a[idx(&f, 0, 1)] == 0);
    for (int i = 1; i < W; i++) assert_plane_px(&f, i, 1, 2.0f);
    int x0, x1; /* the reach: the two neighbours' spans widened by one, intersected */
    crack_rows_reach(span, W, 3, 1, &x0, &x1);
    assert_int_equal(x0, 0);
    assert_int_equal(x1, W);
    crack_rows_reach(span, W, 3, 2, &x0, &x1); /* the last row: its own span only */
    assert_int_equal(x0, 1);
    assert_int_equal(x1, W);
    crack_rows_reach(NULL, W, 3, 0, &x0, &x1);
    assert_int_equal(x0, 0);
    assert_int_equal(x1, W);
    warp_out_free(&f);
    warp_out_free(&g);
}

static void test_buf_errors(void **state)
{
    (void)state;
    crack_buf b;
    ldir_err e = {0};
    assert_int_equal(crack_buf_init(&b, 0, &e), LDIR_ERANGE);
    assert_int_equal(crack_buf_init(&b, CAM_MAX_RES + 1, &e), LDIR_ERANGE);
    alloc_fail_at(1);
    assert_int_equal(crack_buf_init(&b, 100, &e), LDIR_ENOMEM);
    alloc_fail_at(2);
    assert_int_equal(crack_buf_init(&b, 100, &e), LDIR_ENOMEM);
    alloc_fail_at(3);
    assert_int_equal(crack_buf_init(&b, 100, &e), LDIR_ENOMEM);
    alloc_fail_at(0);
    assert_true(b.f == NULL && b.src == NULL && b.flag == NULL);
    crack_buf_free(&b);
    crack_buf_free(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vertical_crack_filled),
        cmocka_unit_test(test_sloped_crack_takes_nearer_src),
        cmocka_unit_test(test_two_surfaces_not_joined),
        cmocka_unit_test(test_wide_gap_stays),
        cmocka_unit_test(test_far_replaced_near_kept),
        cmocka_unit_test(test_border),
        cmocka_unit_test(test_matches_reference),
        cmocka_unit_test(test_transpose_invariant),
        cmocka_unit_test(test_counts_and_finite),
        cmocka_unit_test(test_rows_match_whole),
        cmocka_unit_test(test_rows_fill_outside_own_span),
        cmocka_unit_test(test_buf_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
