/* test_ldi.c: LDI generation (render/ldi.h): landing pixels against cam_project, merging (thesis 3.4.2
 * pixels a, b, c, d), the layer cap, patches, the guard band and the errors. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/camera.h"
#include "render/ldi.h"
#include "render/recon.h"
#include "render/warp.h"
#include "synth_quarter.h"

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

enum { W = 6, H = 5, N = W * H };

/* A view with constant depth d and colour (r, 0, 0) at every pixel. */
typedef struct flat {
    float rgb[3 * N], depth[N];
} flat;

static void flat_fill(flat *f, float d, float r)
{
    for (int i = 0; i < N; i++) {
        f->depth[i] = d;
        f->rgb[3 * i] = r;
        f->rgb[3 * i + 1] = (float)(i % W); /* green = column, blue = row: exposes flips */
        f->rgb[3 * i + 2] = (float)(i / W);
    }
}

/* Two flat views, a at depth da with red ra and b at db with red rb (flat_fill). */
static void flat_pair(flat *a, float da, float ra, flat *b, float db, float rb)
{
    flat_fill(a, da, ra);
    flat_fill(b, db, rb);
}

static cam cam_front(int w, int h)
{
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_look_at(&c, v3_make(0, 0, 5), v3_make(0, 0, 0), 40, w, h, &e), 0);
    return c;
}

/* Thesis 3.4.2's example, all views sharing the LDI camera: b (far) then c (nearer) give two layers
 * with c in front; d, almost at c's depth, is averaged into c's layer. */
static void test_merge_example(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat b, cc, d;
    flat_fill(&b, 2.0f, 0.2f);
    flat_fill(&cc, 1.0f, 0.6f);
    flat_fill(&d, 1.004f, 0.8f); /* 0.4% behind c: within LDI_MERGE_REL */
    ldi_view v[3] = {{.c = &c, .rgb = b.rgb, .depth = b.depth},
                     {.c = &c, .rgb = cc.rgb, .depth = cc.depth},
                     {.c = &c, .rgb = d.rgb, .depth = d.depth}};
    ldi L = {0};
    assert_int_equal(ldi_build(&L, &c, v, 2, NULL, &e), 0);
    assert_int_equal(L.n, 2 * N);
    for (int p = 0; p < N; p++) {
        uint32_t k = L.off[p];
        assert_int_equal(L.off[p + 1] - k, 2);
        assert_true(fabsf(L.depth[k] - 1.0f) < 1e-6f && L.rgb[3 * k] == 0.6f);         /* c in layer 1 */
        assert_true(fabsf(L.depth[k + 1] - 2.0f) < 1e-6f && L.rgb[3 * k + 3] == 0.2f); /* b pushed back */
        assert_true(L.rgb[3 * k + 1] == (float)(p % W) && L.rgb[3 * k + 2] == (float)(p / W));
        assert_true(fabsf(L.disp[k] * L.depth[k] - 1.0f) < 1e-6f);
    }
    assert_int_equal(ldi_build(&L, &c, v, 3, NULL, &e), 0);
    assert_int_equal(L.n, 2 * N);
    assert_int_equal(L.stats.merged, N);
    for (int p = 0; p < N; p++) {
        uint32_t k = L.off[p];
        assert_true(fabsf(L.depth[k] - 1.002f) < 1e-6f);               /* mean of c and d */
        assert_true(fabsf(L.rgb[3 * k] - 0.7f) < 1e-6f);               /* mean colour */
        assert_true(L.rgb[3 * k + 1] == (float)(p % W));               /* equal channels stay equal */
        assert_true(fabsf(L.depth[k + 1] - 2.0f) < 1e-6f);
    }
    /* a tolerance below the 0.4% gap keeps d as its own layer between c and b */
    ldi_opts o = {.merge_rel = 0.001};
    assert_int_equal(ldi_build(&L, &c, v, 3, &o, &e), 0);
    assert_int_equal(L.n, 3 * N);
    for (int p = 0; p < N; p++) {
        uint32_t k = L.off[p];
        assert_true(L.depth[k] < L.depth[k + 1] && L.depth[k + 1] < L.depth[k + 2]);
        assert_true(L.rgb[3 * k] == 0.6f && L.rgb[3 * k + 3] == 0.8f && L.rgb[3 * k + 6] == 0.2f);
    }
    /* the result does not depend on the order of the inputs */
    ldi_view rv[3] = {v[2], v[0], v[1]};
    ldi R = {0};
    assert_int_equal(ldi_build(&R, &c, rv, 3, &o, &e), 0);
    assert_int_equal(R.n, L.n);
    assert_memory_equal(R.depth, L.depth, L.n * sizeof(float));
    assert_memory_equal(R.rgb, L.rgb, 3 * L.n * sizeof(float));
    ldi_free(&R);
    ldi_free(&L);
}

/* The merge's colour weights without centre_colour (ldi.h, "Merging"): a view in the LDI camera lands on
 * the pixel centres, the same view shifted by (sx, sy) pixels lands (-sx, -sy) off them; at one
 * depth both merge, depth as the plain mean, colour weighted by (1 - r^2 / 0.6)^2. The pure-green
 * view near the centre (0.0, moved by A_SHIFT: one exactly on the centre would be the colour
 * alone, "Exact inputs") against the shifted one (1.0) gives red = w / (wa + w), which checks the
 * weight itself: a box mean would give 1/2 at every shift, a nearest-sample rule 0. */
static void test_merge_weights(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H), ca = c;
    const double A_SHIFT = 0.01;
    ca.cx += A_SHIFT;
    static flat a, b;
    flat_pair(&a, 2.0f, 0.0f, &b, 2.0f, 1.0f);
    const double shift[4][2] = {{0.25, 0.0}, {0.0, -0.4}, {0.3, 0.3}, {0.45, -0.45}};
    const double wa = (1.0 - A_SHIFT * A_SHIFT / 0.6) * (1.0 - A_SHIFT * A_SHIFT / 0.6);
    double prev = 1.0;
    for (int t = 0; t < 4; t++) {
        cam cs = c; /* the same camera, its image moved: pixel i lands at LDI x = i + 1/2 - sx */
        cs.cx += shift[t][0];
        cs.cy += shift[t][1];
        ldi_view v[2] = {{.c = &ca, .rgb = a.rgb, .depth = a.depth}, {.c = &cs, .rgb = b.rgb, .depth = b.depth}};
        ldi L = {0};
        const ldi_opts mean = {0};
        assert_int_equal(ldi_build(&L, &c, v, 2, &mean, &e), 0);
        const double r2 = shift[t][0] * shift[t][0] + shift[t][1] * shift[t][1];
        const double w = (1.0 - r2 / 0.6) * (1.0 - r2 / 0.6), want = w / (wa + w);
        int checked = 0;
        for (int y = 1; y < H - 1; y++)
            for (int x = 1; x < W - 1; x++) { /* inner pixels: both views land there */
                const uint32_t k = L.off[y * W + x];
                assert_int_equal(L.off[y * W + x + 1] - k, 1); /* one layer: merged */
                assert_true(fabsf(L.depth[k] - 2.0f) < 1e-6f);
                assert_true(fabs(L.rgb[3 * k] - want) < 1e-6);
                checked++;
            }
        assert_true(checked > 0);
        assert_true(want < prev); /* farther from the centre, less weight */
        prev = want;
        ldi_free(&L);
    }
}

/* Centre-ray colour (ldi.h): a view shifted by (sx, sy) pixels lands off the LDI pixel centres, and
 * a layer's colour is the view's bilinear interpolation where the centre ray meets the surface:
 * flat_fill's green is the column and blue the row, an affine ramp, so at inner LDI pixel (x, y)
 * green = x + sx and blue = y + sy exactly (without centre_colour: the landed pixel's own column). */
static void test_centre_colour(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat b;
    flat_fill(&b, 2.0f, 0.5f);
    const double shift[3][2] = {{0.25, 0.0}, {-0.3, 0.2}, {0.45, -0.45}};
    for (int t = 0; t < 3; t++) {
        cam cs = c;
        cs.cx += shift[t][0];
        cs.cy += shift[t][1];
        ldi_view v = {.c = &cs, .rgb = b.rgb, .depth = b.depth};
        ldi L = {0};
        const ldi_opts o = {.centre_colour = 1};
        assert_int_equal(ldi_build(&L, &c, &v, 1, &o, &e), 0);
        int checked = 0;
        for (int y = 1; y < H - 1; y++)
            for (int x = 1; x < W - 1; x++) {
                const uint32_t k = L.off[y * W + x];
                assert_int_equal(L.off[y * W + x + 1] - k, 1);
                assert_true(fabs(L.rgb[3 * k] - 0.5) < 1e-6);
                assert_true(fabs(L.rgb[3 * k + 1] - (x + shift[t][0])) < 1e-5);
                assert_true(fabs(L.rgb[3 * k + 2] - (y + shift[t][1])) < 1e-5);
                checked++;
            }
        assert_true(checked == (W - 2) * (H - 2));
        ldi_free(&L);
    }
}

/* Exact inputs (ldi.h): a view on the LDI camera's grid is the surface on each centre ray, so its
 * colour comes back bit for bit however many off-grid views of the same surface merge with it (with
 * the centre-ray colour and without);
 * and nothing lies in front of its depth on those rays (the carve), while a pixel it marks
 * invalid (no surface, or a dropout) carves nothing. */
static void test_exact_inputs(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H), cs = c, cn = c;
    cs.cx += 0.3; /* the same surface, off the grid */
    cs.cy -= 0.2;
    cn.cx -= 0.35; /* a nearer surface, off the grid */
    static flat a, b, n;
    flat_fill(&a, 2.0f, 0.25f);
    flat_fill(&b, 2.0f, 0.75f);
    flat_fill(&n, 1.5f, 0.9f);
    static unsigned char va[N];
    for (int i = 0; i < N; i++) va[i] = i != 2 * W + 2; /* one pixel without a surface */
    ldi_view v[3] = {{.c = &cs, .rgb = b.rgb, .depth = b.depth},
                     {.c = &c, .rgb = a.rgb, .depth = a.depth, .valid = va},
                     {.c = &cn, .rgb = n.rgb, .depth = n.depth}};
    for (int centre = 0; centre < 2; centre++) {
    ldi L = {0};
    const ldi_opts o = {.centre_colour = centre};
    assert_int_equal(ldi_build(&L, &c, v, 3, &o, &e), 0);
    size_t carved = 0;
    for (int p = 0; p < N; p++) {
        const uint32_t k = L.off[p];
        if (p == 2 * W + 2) { /* no exact input: the nearer surface stays in front */
            assert_true(L.off[p + 1] - k >= 1 && fabsf(L.depth[k] - 1.5f) < 1e-5f);
            continue;
        }
        assert_int_equal(L.off[p + 1] - k, 1); /* the nearer surface carved, the other merged */
        assert_true(fabsf(L.depth[k] - 2.0f) < 1e-5f);
        assert_true(L.rgb[3 * k] == a.rgb[3 * p] && L.rgb[3 * k + 1] == a.rgb[3 * p + 1] &&
                    L.rgb[3 * k + 2] == a.rgb[3 * p + 2]);
        carved++;
    }
    assert_true(L.stats.dropped_free > 0 && L.stats.dropped_free <= carved);
    ldi_free(&L);
    }
}

/* Layer cap: five layers offered, three kept, the nearest ones. */
static void test_layer_cap(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat f[5];
    ldi_view v[5];
    for (int i = 0; i < 5; i++) {
        flat_fill(&f[i], 5.0f - (float)i, 0.1f * (float)(i + 1)); /* depths 5, 4, 3, 2, 1 */
        v[i] = (ldi_view){.c = &c, .rgb = f[i].rgb, .depth = f[i].depth};
    }
    ldi L = {0};
    ldi_opts o = {.max_layers = 3};
    assert_int_equal(ldi_build(&L, &c, v, 5, &o, &e), 0);
    assert_int_equal(L.n, 3 * N);
    assert_int_equal(L.stats.dropped_cap, 2 * N);
    assert_int_equal(L.stats.max_layers_seen, 3);
    for (int p = 0; p < N; p++)
        for (int l = 0; l < 3; l++) assert_true(fabsf(L.depth[L.off[p] + l] - (float)(l + 1)) < 1e-6f);
    ldi_free(&L);
}

/* Where samples land, against cam_project/cam_unproject (no merging, so every sample is kept). */
static void test_landing(void **st)
{
    (void)st;
    ldir_err e = {0};
    enum { VW = 40, VH = 30, LW = 50, LH = 36 };
    cam vc, lc;
    assert_int_equal(cam_look_at(&vc, v3_make(0.4, 0.3, 4), v3_make(0, 0, 0), 45, VW, VH, &e), 0);
    assert_int_equal(cam_look_at(&lc, v3_make(-0.5, 0.1, 4.2), v3_make(0.1, 0, 0), 50, LW, LH, &e), 0);
    static float rgb[3 * VW * VH], dep[VW * VH];
    static unsigned char valid[VW * VH];
    for (int i = 0; i < VW * VH; i++) {
        dep[i] = (float)(3.0 + 2.0 * rnd());
        valid[i] = rnd() < 0.9;
        rgb[3 * i] = (float)i;
        rgb[3 * i + 1] = rgb[3 * i + 2] = 0;
    }
    ldi_view v = {.c = &vc, .rgb = rgb, .depth = dep, .valid = valid};
    ldi L = {0};
    /* no centre-ray colour: each sample keeps its own colour (its source index), so it can be found */
    ldi_opts o = {.merge_rel = -1, .max_layers = LDI_MAX_LAYERS_LIMIT};
    assert_int_equal(ldi_build(&L, &lc, &v, 1, &o, &e), 0);
    /* expected: per LDI pixel the multiset of (LDI depth, source index) */
    static int cnt[LW * LH];
    memset(cnt, 0, sizeof cnt);
    size_t inside = 0, outside = 0, nvalid = 0;
    for (int j = 0; j < VH; j++)
        for (int i = 0; i < VW; i++) {
            int p = j * VW + i;
            if (!valid[p]) continue;
            nvalid++;
            v3 pw = cam_unproject(&vc, i + 0.5, j + 0.5, dep[p]);
            double u, vv, d = cam_project(&lc, pw, &u, &vv);
            if (!(d > 0 && u >= 0 && u < LW && vv >= 0 && vv < LH)) { outside++; continue; }
            int q = (int)vv * LW + (int)u;
            cnt[q]++;
            inside++;
            /* that pixel holds this sample (colour = source index) at depth d */
            int found = 0;
            for (uint32_t k = L.off[q]; k < L.off[q + 1]; k++)
                if (L.rgb[3 * k] == (float)p) {
                    found = 1;
                    assert_true(fabs(L.depth[k] - d) <= 1e-6 * d);
                }
            assert_true(found);
        }
    assert_true(outside > 0 && inside > 500);
    assert_int_equal(L.n, inside);
    assert_int_equal(L.stats.in_valid, nvalid);
    assert_int_equal(L.stats.dropped_outside + L.stats.dropped_behind, outside);
    for (int q = 0; q < LW * LH; q++) {
        assert_int_equal(L.off[q + 1] - L.off[q], cnt[q]);
        for (uint32_t k = L.off[q] + 1; k < L.off[q + 1]; k++) assert_true(L.depth[k - 1] <= L.depth[k]);
    }
    /* with a guard band wide enough every sample is kept, in the same rays */
    cam g;
    assert_int_equal(ldi_cam_guard(&lc, 40, &g, &e), 0);
    ldi G = {0};
    assert_int_equal(ldi_build(&G, &g, &v, 1, &o, &e), 0);
    assert_int_equal(G.n, nvalid);
    assert_int_equal(G.stats.dropped_outside, 0);
    v3 pw = v3_make(0.3, -0.2, 0.5);
    double u1, v1, u2, v2;
    assert_true(fabs(cam_project(&lc, pw, &u1, &v1) - cam_project(&g, pw, &u2, &v2)) < 1e-12);
    assert_true(fabs(u2 - u1 - 40) < 1e-9 && fabs(v2 - v1 - 40) < 1e-9);
    ldi_free(&G);
    ldi_free(&L);
}

/* A patch (rectangle) contributes only its pixels. */
static void test_patch_rect(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat f;
    flat_fill(&f, 1.5f, 1.0f);
    ldi_view v = {.c = &c, .rgb = f.rgb, .depth = f.depth, .x0 = 1, .y0 = 2, .x1 = 4, .y1 = 5};
    ldi L = {0};
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), 0);
    assert_int_equal(L.n, 3 * 3);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int p = y * W + x, in = x >= 1 && x < 4 && y >= 2 && y < 5;
            assert_int_equal(L.off[p + 1] - L.off[p], in);
            if (in) assert_true(L.rgb[3 * L.off[p] + 1] == (float)x && L.rgb[3 * L.off[p] + 2] == (float)y);
        }
    ldi_free(&L);
}

static void test_errors(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat f;
    flat_fill(&f, 1.0f, 1.0f);
    unsigned char valid[N];
    memset(valid, 1, sizeof valid);
    f.depth[2 * W + 3] = NAN;
    ldi L = {0};
    ldi_view v = {.c = &c, .rgb = f.rgb, .depth = f.depth, .valid = valid};
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "view 0 pixel (3,2)"));
    assert_int_equal(L.n, 0);
    assert_null(L.off);
    /* without a mask the NaN pixel is simply not a surface */
    v.valid = NULL;
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), 0);
    assert_int_equal(L.n, N - 1);
    f.depth[2 * W + 3] = -1.0f;
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), 0); /* rebuild frees the old one */
    assert_int_equal(L.n, N - 1);
    ldi_view bad = v;
    bad.x0 = 2; bad.x1 = 1; bad.y1 = 1;
    assert_int_equal(ldi_build(&L, &c, &bad, 1, NULL, &e), LDIR_ERANGE);
    bad = v;
    bad.x1 = W + 1; bad.y1 = H;
    assert_int_equal(ldi_build(&L, &c, &bad, 1, NULL, &e), LDIR_ERANGE);
    ldi_opts o = {.max_layers = LDI_MAX_LAYERS_LIMIT + 1};
    assert_int_equal(ldi_build(&L, &c, &v, 1, &o, &e), LDIR_ERANGE);
    o = (ldi_opts){.merge_rel = NAN};
    assert_int_equal(ldi_build(&L, &c, &v, 1, &o, &e), LDIR_ERANGE);
    assert_int_equal(ldi_build(&L, &c, NULL, 1, NULL, &e), LDIR_EUSAGE);
    bad = v;
    bad.depth = NULL;
    assert_int_equal(ldi_build(&L, &c, &bad, 1, NULL, &e), LDIR_EUSAGE);
    cam g;
    assert_int_equal(ldi_cam_guard(&c, CAM_MAX_RES, &g, &e), LDIR_ERANGE);
    assert_int_equal(ldi_cam_guard(&c, -1, &g, &e), LDIR_ERANGE);
    /* an LDI with no inputs is valid and empty */
    assert_int_equal(ldi_build(&L, &c, NULL, 0, NULL, &e), 0);
    assert_int_equal(L.n, 0);
    assert_int_equal(L.off[N], 0);
    ldi_free(&L);
}

/* Allocation failures come back as LDIR_ENOMEM with nothing leaked (ASan checks the leaks). */
static void test_alloc_failure(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat f;
    flat_fill(&f, 1.0f, 1.0f);
    ldi_view v = {.c = &c, .rgb = f.rgb, .depth = f.depth};
    int failed = 0;
    for (long n = 1; n <= 8; n++) {
        ldi L = {0};
        alloc_fail_at(n);
        int rc = ldi_build(&L, &c, &v, 1, NULL, &e);
        alloc_fail_at(0);
        if (rc == 0) {
            assert_int_equal(L.n, N);
        } else {
            assert_int_equal(rc, LDIR_ENOMEM);
            assert_null(L.off);
            failed++;
        }
        ldi_free(&L);
    }
    assert_true(failed >= 5); /* counts, offsets, raw samples and the three sample arrays */
}

/* Build after build the LDI keeps its arrays (grow only) and the content is exactly that of a
 * fresh build: nothing of the previous build leaks into the next. */
static void test_reuse(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat a, b;
    flat_pair(&a, 1.0f, 0.25f, &b, 2.0f, 0.75f);
    unsigned char half[N];
    for (int p = 0; p < N; p++) half[p] = (unsigned char)(p % 3 != 0);
    ldi_view va = {.c = &c, .rgb = a.rgb, .depth = a.depth};
    ldi_view vb[2] = {{.c = &c, .rgb = b.rgb, .depth = b.depth, .valid = half},
                      {.c = &c, .rgb = a.rgb, .depth = a.depth}};
    ldi L = {0}, F = {0};
    assert_int_equal(ldi_build(&L, &c, vb, 2, NULL, &e), 0); /* the larger one first */
    uint32_t *off = L.off;
    float *depth = L.depth, *foot = L.foot;
    assert_int_equal(ldi_build(&L, &c, &va, 1, NULL, &e), 0);
    assert_int_equal(ldi_build(&L, &c, vb, 2, NULL, &e), 0);
    assert_ptr_equal(L.off, off); /* no reallocation: same size or smaller */
    assert_ptr_equal(L.depth, depth);
    assert_ptr_equal(L.foot, foot);
    assert_int_equal(ldi_build(&F, &c, vb, 2, NULL, &e), 0);
    assert_int_equal(L.n, F.n);
    assert_memory_equal(L.off, F.off, (N + 1) * sizeof *L.off);
    assert_memory_equal(L.depth, F.depth, L.n * sizeof *L.depth);
    assert_memory_equal(L.disp, F.disp, L.n * sizeof *L.disp);
    assert_memory_equal(L.rgb, F.rgb, 3 * L.n * sizeof *L.rgb);
    assert_memory_equal(L.nrm, F.nrm, 3 * L.n * sizeof *L.nrm);
    assert_memory_equal(L.foot, F.foot, LDI_FOOT_N * L.n * sizeof *L.foot);
    assert_int_equal(memcmp(&L.stats, &F.stats, sizeof L.stats), 0);
    /* two surfaces 1 m apart where the mask is set, one elsewhere: every pixel is used */
    assert_int_equal(L.stats.pixels_used, N);
    size_t two = 0;
    for (int p = 0; p < N; p++) two += L.off[p + 1] - L.off[p] == 2;
    assert_int_equal(two, (size_t)(N - (N + 2) / 3));
    assert_true(L.serial != F.serial && L.serial != 0);
    /* a larger LDI camera grows the arrays, and the result is again a fresh build's */
    cam big;
    assert_int_equal(ldi_cam_guard(&c, 3, &big, &e), 0);
    ldi G = {0};
    assert_int_equal(ldi_build(&L, &big, vb, 2, NULL, &e), 0);
    assert_int_equal(ldi_build(&G, &big, vb, 2, NULL, &e), 0);
    assert_int_equal(L.n, G.n);
    assert_memory_equal(L.off, G.off, ((size_t)big.w * big.h + 1) * sizeof *L.off);
    assert_memory_equal(L.rgb, G.rgb, 3 * L.n * sizeof *L.rgb);
    /* an error frees everything */
    ldi_opts o = {.max_layers = -1};
    assert_int_equal(ldi_build(&L, &c, &va, 1, &o, &e), LDIR_ERANGE);
    assert_null(L.off);
    assert_int_equal(L.n, 0);
    ldi_free(&L);
    ldi_free(&F);
    ldi_free(&G);
}

/* Back-face cull (ldi.h): a pixel is dropped exactly when its normal faces away from the eye,
 * n . (eye - P) < 0, checked against the world-space definition with random normals and eyes;
 * pixels without a normal are kept; a non-finite eye is an error. */
static void test_backface_cull(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    static flat f;
    static float nrm[3 * N];
    flat_fill(&f, 2.0f, 0.5f);
    for (int round = 0; round < 20; round++) {
        size_t want = 0;
        v3 eye = v3_make(8 * rnd() - 4, 8 * rnd() - 4, 8 * rnd() - 4);
        for (int p = 0; p < N; p++) {
            v3 n = v3_norm(v3_make(2 * rnd() - 1, 2 * rnd() - 1, 2 * rnd() - 1));
            if (p % 7 == 3) n = v3_make(0, 0, 0); /* unknown normal: never culled */
            nrm[3 * p] = (float)n.x;
            nrm[3 * p + 1] = (float)n.y;
            nrm[3 * p + 2] = (float)n.z;
            v3 P = cam_unproject(&c, p % W + 0.5, p / W + 0.5, f.depth[p]);
            v3 nf = v3_make(nrm[3 * p], nrm[3 * p + 1], nrm[3 * p + 2]);
            if (v3_dot(nf, v3_sub(eye, P)) < 0) want++;
        }
        ldi_view v = {.c = &c, .rgb = f.rgb, .depth = f.depth, .normal = nrm};
        ldi_opts o = {.cull_back = 1, .eye = {eye.x, eye.y, eye.z}};
        ldi L = {0};
        assert_int_equal(ldi_build(&L, &c, &v, 1, &o, &e), 0);
        assert_int_equal(L.stats.in_valid, N);
        assert_int_equal(L.stats.dropped_back, want);
        assert_int_equal(L.n + L.stats.merged, N - want); /* every kept pixel lands (same camera) */
        ldi_opts off = {.eye = {eye.x, eye.y, eye.z}};
        assert_int_equal(ldi_build(&L, &c, &v, 1, &off, &e), 0);
        assert_int_equal(L.stats.dropped_back, 0);
        v.normal = NULL; /* no normals: nothing to cull */
        assert_int_equal(ldi_build(&L, &c, &v, 1, &o, &e), 0);
        assert_int_equal(L.stats.dropped_back, 0);
        ldi_free(&L);
    }
    /* the plane faces the camera at (0, 0, 5): seen from the front nothing goes, from behind all */
    for (int p = 0; p < N; p++) nrm[3 * p] = 0, nrm[3 * p + 1] = 0, nrm[3 * p + 2] = 1;
    ldi_view v = {.c = &c, .rgb = f.rgb, .depth = f.depth, .normal = nrm};
    ldi L = {0};
    ldi_opts front = {.cull_back = 1, .eye = {0, 0, 5}}, back = {.cull_back = 1, .eye = {0, 0, -1}};
    assert_int_equal(ldi_build(&L, &c, &v, 1, &front, &e), 0);
    assert_int_equal(L.stats.dropped_back, 0);
    assert_int_equal(ldi_build(&L, &c, &v, 1, &back, &e), 0);
    assert_int_equal(L.stats.dropped_back, N);
    assert_int_equal(L.n, 0);
    ldi_opts bad = {.cull_back = 1, .eye = {0, NAN, 0}};
    assert_int_equal(ldi_build(&L, &c, &v, 1, &bad, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "eye"));
    ldi_free(&L);
}

/* Footprint boxes (ldi.h, "Per-sample surface data") on an analytic 2x magnification: a frontal
 * plane seen by a 40x40 source and an 80x80 LDI camera with the same pose and field of view (fx
 * doubles) and the principal point moved by a quarter pixel; only source columns 10..29 valid.
 * Source pixel i spans LDI x in [2i + 1/4, 2i + 9/4] and its centre lands at 2i + 5/4, in LDI
 * pixel 2i + 1 a quarter pixel left of that pixel's centre: its box (centre + ox) +- ex must be
 * exactly its cell (ex = 1, ox = -1/4), not the old ceil'd box centred on the pixel. The columns at
 * the silhouettes (i = 10, 29) are no exception: their boxes end where the valid pixels do
 * (x = 20.25 and 60.25). Rows likewise. */
static void test_footprint_cells(void **st)
{
    (void)st;
    enum { SW = SYNTH_QSW, LW = SYNTH_QLW };
    cam lc;
    ldi L = {0};
    synth_quarter_ldi(&L, &lc);
    assert_int_equal(L.n, (size_t)20 * SW);
    for (int y = 0; y < LW; y++)
        for (int x = 0; x < LW; x++) {
            size_t p = (size_t)y * LW + (size_t)x;
            size_t k = L.off[p], cnt = L.off[p + 1] - L.off[p];
            int expect = x % 2 == 1 && y % 2 == 1 && x >= 20 && x < 60;
            assert_int_equal(cnt, (size_t)expect);
            if (!expect) continue;
            const float *f = L.foot + LDI_FOOT_N * k;
            double bx0 = x + 0.5 + f[4] - f[0], bx1 = x + 0.5 + f[4] + f[0];
            double by0 = y + 0.5 + f[5] - f[1], by1 = y + 0.5 + f[5] + f[1];
            assert_true(fabs(bx0 - (x - 0.75)) < 1e-4 && fabs(bx1 - (x + 1.25)) < 1e-4);
            assert_true(fabs(by0 - (y - 0.75)) < 1e-4 && fabs(by1 - (y + 1.25)) < 1e-4);
            assert_true(fabs(f[2]) < 1e-6 && fabs(f[3]) < 1e-6); /* frontal: constant disparity */
        }
    ldi_free(&L);
}

/* Two LDIs hold the same bits (content, not capacities or serial). */
static void assert_same_ldi(const ldi *a, const ldi *b)
{
    assert_int_equal(a->n, b->n);
    assert_int_equal(a->w, b->w);
    assert_int_equal(a->h, b->h);
    size_t np = (size_t)a->w * (size_t)a->h, n = a->n;
    assert_memory_equal(a->off, b->off, (np + 1) * sizeof *a->off);
    assert_memory_equal(a->depth, b->depth, n * sizeof(float));
    assert_memory_equal(a->disp, b->disp, n * sizeof(float));
    assert_memory_equal(a->rgb, b->rgb, 3 * n * sizeof(float));
    assert_memory_equal(a->nrm, b->nrm, 3 * n * sizeof(float));
    assert_memory_equal(a->foot, b->foot, LDI_FOOT_N * n * sizeof(float));
    assert_memory_equal(a->span, b->span, 2 * (size_t)a->h * sizeof(int32_t));
    assert_memory_equal(&a->stats, &b->stats, sizeof a->stats);
}

/* ldi_src_surface_compute (ldi.h): an LDI built with precomputed surface data is the one built
 * without, bit for bit. Rough data that takes every branch of the footprint: a slanted, bumpy
 * surface with depth jumps (neighbours too steep), invalid pixels (cells that end), isolated
 * pixels (the tangent-plane and same-depth fallbacks), normals that are given, zero or missing;
 * the views are a rectangle of one image, a patch camera (principal point moved) and a whole
 * image seen from the side, with and without the back-face cull. */
static void test_src_surface_same_bits(void **st)
{
    (void)st;
    ldir_err e = {0};
    enum { SW = 24, SH = 18, SN = SW * SH };
    static float rgb[3 * SN], depth[SN], nrm[3 * SN];
    static unsigned char valid[SN];
    rng_state = 0x1234567u;
    for (int j = 0; j < SH; j++)
        for (int i = 0; i < SW; i++) {
            int p = j * SW + i;
            double d = 2.5 + 0.03 * i + 0.02 * j + 0.01 * rnd();
            if (i >= 15 && j < 9) d += 0.8; /* a step: no shared surface across it */
            depth[p] = (float)d;
            valid[p] = (unsigned char)(rnd() > 0.15);
            if (i == 3 && j == 3) valid[p] = 1; /* isolated valid pixel */
            if ((i >= 2 && i <= 4 && j >= 2 && j <= 4) && !(i == 3 && j == 3)) valid[p] = 0;
            rgb[3 * p] = (float)rnd();
            rgb[3 * p + 1] = (float)rnd();
            rgb[3 * p + 2] = (float)rnd();
            double nx = rnd() - 0.5, ny = rnd() - 0.5, nz = 1.0;
            int none = rnd() < 0.2;
            nrm[3 * p] = none ? 0.0f : (float)nx;
            nrm[3 * p + 1] = none ? 0.0f : (float)ny;
            nrm[3 * p + 2] = none ? 0.0f : (float)nz;
        }
    cam a, b, lc;
    assert_int_equal(cam_turntable(&a, 3.0, 0.1, 0.0, 40, SW, SH, &e), 0);
    assert_int_equal(cam_turntable(&b, 3.0, 0.1, 25.0, 40, SW, SH, &e), 0);
    assert_int_equal(cam_turntable(&lc, 3.2, 0.2, 8.0, 45, 40, 30, &e), 0);
    cam pc = a; /* a patch: pixels [5, 5 + 12) x [4, 4 + 10) of a as an image of its own */
    pc.w = 12;
    pc.h = 10;
    pc.cx -= 5;
    pc.cy -= 4;
    static float prgb[3 * 120], pdepth[120], pnrm[3 * 120];
    static unsigned char pvalid[120];
    for (int y = 0; y < 10; y++)
        for (int x = 0; x < 12; x++) {
            int q = y * 12 + x, p = (y + 4) * SW + x + 5;
            pdepth[q] = depth[p];
            pvalid[q] = valid[p];
            memcpy(prgb + 3 * q, rgb + 3 * p, 3 * sizeof(float));
            memcpy(pnrm + 3 * q, nrm + 3 * p, 3 * sizeof(float));
        }
    ldi_view v[3] = {
        {.c = &a, .rgb = rgb, .depth = depth, .valid = valid, .x0 = 2, .y0 = 1, .x1 = 20, .y1 = 17},
        {.c = &pc, .rgb = prgb, .depth = pdepth, .valid = pvalid, .normal = pnrm},
        {.c = &b, .rgb = rgb, .depth = depth, .valid = NULL, .normal = nrm},
    };
    ldi_src_surface *sf[3];
    for (int k = 0; k < 3; k++) {
        size_t np = (size_t)v[k].c->w * (size_t)v[k].c->h;
        sf[k] = ldir_malloc(np * sizeof *sf[k]);
        assert_non_null(sf[k]);
        memset(sf[k], 0xab, np * sizeof *sf[k]); /* garbage where the compute writes nothing */
        assert_int_equal(ldi_src_surface_compute(&v[k], sf[k], &e), 0);
    }
    for (int cull = 0; cull < 2; cull++) {
        ldi_opts o = {.cull_back = cull, .eye = {lc.c2w.m[0][3], lc.c2w.m[1][3], lc.c2w.m[2][3]}};
        ldi L0 = {0}, L1 = {0};
        assert_int_equal(ldi_build(&L0, &lc, v, 3, &o, &e), 0);
        ldi_view w[3];
        for (int k = 0; k < 3; k++) {
            w[k] = v[k];
            w[k].surf = sf[k];
        }
        assert_int_equal(ldi_build(&L1, &lc, w, 3, &o, &e), 0);
        assert_true(L0.n > 100); /* the views do land */
        assert_same_ldi(&L0, &L1);
        size_t kept = 0; /* and some boxes are kept (the check compares real boxes) */
        for (size_t k = 0; k < L0.n; k++) kept += L0.foot[LDI_FOOT_N * k] > 0.5f || L0.foot[LDI_FOOT_N * k + 1] > 0.5f;
        assert_true(kept > 10);
        ldi_free(&L0);
        ldi_free(&L1);
    }
    /* invalid pixels are zeroed; the isolated pixel's cell is not degenerate */
    const ldi_src_surface *z = &sf[0][0 * SW + 3 * SW + 2], *iso = &sf[0][3 * SW + 3];
    assert_true(!valid[3 * SW + 2] && z->P[2] == 0 && z->q[3][0] == 0 && z->pad == 0);
    assert_true(iso->P[2] == depth[3 * SW + 3] && fabs(iso->q[3][0]) > 0 && fabs(iso->q[3][1]) > 0);
    for (int k = 0; k < 3; k++) ldir_free(sf[k]);
}

static void test_src_surface_errors(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c = cam_front(W, H);
    flat f;
    flat_fill(&f, 2.0f, 0.5f);
    unsigned char valid[N];
    memset(valid, 1, sizeof valid);
    ldi_src_surface out[N];
    ldi_view v = {.c = &c, .rgb = f.rgb, .depth = f.depth, .valid = valid};
    assert_int_equal(ldi_src_surface_compute(NULL, out, &e), LDIR_EUSAGE);
    assert_int_equal(ldi_src_surface_compute(&v, NULL, &e), LDIR_EUSAGE);
    ldi_view nd = v;
    nd.depth = NULL;
    assert_int_equal(ldi_src_surface_compute(&nd, out, &e), LDIR_EUSAGE);
    f.depth[7] = -1.0f; /* marked valid, unusable depth */
    assert_int_equal(ldi_src_surface_compute(&v, out, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "(1,1)"));
    valid[7] = 0; /* not valid any more: fine, and zeroed */
    assert_int_equal(ldi_src_surface_compute(&v, out, &e), 0);
    assert_true(out[7].P[2] == 0 && out[8].P[2] == 2.0);
    /* the stored point is the double one within the float bound of ldi.h (2^-24 relative), and a
     * frontal flat cell's corners lie in its plane, half a pixel out on both axes */
    for (int p = 8; p < N; p++) {
        if (!valid[p]) continue;
        const double d = f.depth[p], px = (p % W + 0.5 - c.cx) / c.fx * d, py = (p / W + 0.5 - c.cy) / c.fy * d;
        assert_true(fabs(out[p].P[0] - px) <= 0x1p-24 * (fabs(px) + 1e-300) * 2);
        assert_true(fabs(out[p].P[1] - py) <= 0x1p-24 * (fabs(py) + 1e-300) * 2);
        for (int k = 0; k < 4; k++) {
            assert_true(fabs(out[p].q[k][2]) <= 1e-6); /* in the plane z = d */
            assert_true(fabs(fabs(out[p].q[k][0]) - 0.5 * d / c.fx) <= 1e-6 * d / c.fx);
            assert_true(fabs(fabs(out[p].q[k][1]) - 0.5 * d / c.fy) <= 1e-6 * d / c.fy);
        }
    }
    /* built into an LDI in its own camera, a view without normals gets the cells' normal, facing
     * the camera (world +z), and each layer's disparity gradient is that of the frontal plane: 0 */
    ldi L = {0};
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), 0);
    assert_true(L.n > 0);
    for (size_t k = 0; k < L.n; k++) {
        assert_true(fabs(L.nrm[3 * k]) < 1e-6 && fabs(L.nrm[3 * k + 1]) < 1e-6 && fabs(L.nrm[3 * k + 2] - 1) < 1e-6);
        assert_true(fabs(L.foot[LDI_FOOT_N * k + 2]) < 1e-9 && fabs(L.foot[LDI_FOOT_N * k + 3]) < 1e-9);
    }
    ldi_free(&L);
}

/* Colour gradients (ldi.h, "Colour gradients"), on a 64x48 view equal to the LDI camera: a left
 * surface at depth 2 with red = 0.01 x column and green = 0.02 x row, a right surface (columns 32
 * on) at depth 1 in constant red 0.9, an isolated far pixel and a hole. Central differences inside
 * a surface, one-sided at its edges (never across the depth step), none for the isolated pixel;
 * and asking for them changes nothing else in the LDI. */
static void test_color_gradients(void **st)
{
    (void)st;
    enum { GW = 64, GH = 48, GN = GW * GH };
    ldir_err e = {0};
    cam c = cam_front(GW, GH);
    static float rgb[3 * GN], depth[GN];
    static unsigned char valid[GN];
    for (int j = 0; j < GH; j++)
        for (int i = 0; i < GW; i++) {
            int q = j * GW + i;
            valid[q] = 1;
            depth[q] = i < 32 ? 2.0f : 1.0f;
            rgb[3 * q] = i < 32 ? 0.01f * (float)i : 0.9f;
            rgb[3 * q + 1] = i < 32 ? 0.02f * (float)j : 0.3f;
            rgb[3 * q + 2] = 0.5f;
        }
    const int iso = 10 * GW + 10, hole = 20 * GW + 20;
    depth[iso] = 4.0f; /* a different surface from all four neighbours */
    valid[hole] = 0;
    ldi_view v = {.c = &c, .rgb = rgb, .depth = depth, .valid = valid};
    ldi A = {0}, B = {0};
    ldi_opts o = {.color_grad = 1};
    assert_int_equal(ldi_build(&A, &c, &v, 1, NULL, &e), 0);
    assert_null(A.cgrad);
    assert_int_equal(ldi_build(&B, &c, &v, 1, &o, &e), 0);
    assert_non_null(B.cgrad);
    assert_int_equal(A.n, B.n);
    assert_int_equal(A.n, GN - 1);
    assert_memory_equal(A.off, B.off, (GN + 1) * sizeof *A.off);
    assert_memory_equal(A.depth, B.depth, A.n * sizeof *A.depth);
    assert_memory_equal(A.rgb, B.rgb, 3 * A.n * sizeof *A.rgb);
    assert_memory_equal(A.foot, B.foot, LDI_FOOT_N * A.n * sizeof *A.foot);
    const float tol = 1e-6f;
    for (int j = 0; j < GH; j++)
        for (int i = 0; i < GW; i++) {
            int q = j * GW + i;
            if (q == hole) {
                assert_int_equal(B.off[q + 1], B.off[q]);
                continue;
            }
            assert_int_equal(B.off[q + 1] - B.off[q], 1);
            const float *g = B.cgrad + LDI_CGRAD_N * (size_t)B.off[q];
            for (int t = 0; t < LDI_CGRAD_N; t++) assert_true(isfinite(g[t]));
            if (q == iso) {
                for (int t = 0; t < LDI_CGRAD_N; t++) assert_true(g[t] == 0.0f);
                continue;
            }
            /* ldi.h, "Colour gradients": per axis the forward then the backward difference, each 0
             * where that neighbour is not on the surface (no extrapolation past an edge) */
            const float *fx = g, *bx = g + 3, *fy = g + 6, *by = g + 9;
            if (q == hole - 1 || q == hole - GW) { /* the hole is this pixel's forward neighbour */
                const float *f = q == hole - 1 ? fx : fy, *b = q == hole - 1 ? bx : by;
                const int ch = q == hole - 1 ? 0 : 1;
                assert_true(f[ch] == 0.0f && fabsf(b[ch] - (ch ? 0.02f : 0.01f)) <= tol);
                continue;
            }
            int near_iso_or_hole = 0;
            for (int d = -1; d <= 1; d += 2) {
                int a = j * GW + i + d, b = (j + d) * GW + i;
                near_iso_or_hole |= a == iso || a == hole || b == iso || b == hole;
            }
            if (near_iso_or_hole) continue;
            /* blue is constant: no gradient anywhere */
            for (int t = 0; t < 4; t++) assert_true(fabsf(g[3 * t + 2]) <= tol);
            if (i < 32) { /* the ramp: 0.01 per column, 0.02 per row, up to the depth step */
                assert_true(fabsf(fx[0] - (i < 31 ? 0.01f : 0.0f)) <= tol); /* column 31: the step ahead */
                assert_true(fabsf(bx[0] - (i > 0 ? 0.01f : 0.0f)) <= tol);
                assert_true(fabsf(fy[1] - (j < GH - 1 ? 0.02f : 0.0f)) <= tol);
                assert_true(fabsf(by[1] - (j > 0 ? 0.02f : 0.0f)) <= tol);
                assert_true(fabsf(fx[1]) <= tol && fabsf(bx[1]) <= tol && fabsf(fy[0]) <= tol && fabsf(by[0]) <= tol);
            } else { /* constant: 0, also at column 32 next to the step (a difference across it ~0.3) */
                for (int t = 0; t < LDI_CGRAD_N; t++) assert_true(fabsf(g[t]) <= tol);
            }
        }
    ldi_free(&A);
    ldi_free(&B);
}

/* A source 3x an LDI's resolution (sw x sh) seeing a near plane (depth 2, red) over LDI x < edge
 * and, with far, a far plane (depth 4, blue) beyond it (else nothing there); valid may be NULL
 * when far (every pixel valid). */
static void edge_scene(float *rgb, float *depth, unsigned char *valid, int sw, int sh, double edge, int far)
{
    for (int j = 0; j < sh; j++)
        for (int i = 0; i < sw; i++) {
            int q = j * sw + i, near = (i + 0.5) / 3.0 < edge;
            if (valid) valid[q] = (unsigned char)(near || far);
            depth[q] = near ? 2.0f : 4.0f;
            rgb[3 * q] = near ? 1.0f : 0.0f; /* red: near, blue: far */
            rgb[3 * q + 1] = 0.0f;
            rgb[3 * q + 2] = near ? 0.0f : 1.0f;
        }
}

/* Occlusion edges (ldi.h, "Occlusion edges"): a source at 3x the LDI's resolution, same pose but
 * its image moved by 0.3 source pixels (so that none of its pixel centres is on an LDI centre ray,
 * which the carve of "Exact inputs" would settle alone), sees a near plane (depth 2) over LDI
 * x < 10.3 and a far plane (depth 4) beyond it. LDI column 10 gets the near plane's last source
 * column (x = 10.07) and the far plane's first ones, but its centre (10.5) sees the far plane:
 * with edge_cover the near layer yields there, and only there (column 9 and the columns beyond
 * keep what they had). Without the far plane nothing yields (a silhouette against nothing stays
 * covered). On the LDI's grid (not moved) the source's pixel 31 is on column 10's centre ray and
 * carves the near layer away without edge_cover. */
static void test_edge_cover(void **st)
{
    (void)st;
    enum { LW = 24, LH = 8, SW = 3 * LW, SH = 3 * LH, SN = SW * SH };
    ldir_err e = {0};
    cam lc = cam_front(LW, LH), sc = cam_front(SW, SH), sg = sc;
    sc.cx += 0.3;
    static float rgb[3 * SN], depth[SN];
    static unsigned char valid[SN];
    {
        edge_scene(rgb, depth, valid, SW, SH, 10.3, 1);
        ldi_view v = {.c = &sg, .rgb = rgb, .depth = depth, .valid = valid};
        ldi G = {0};
        assert_int_equal(ldi_build(&G, &lc, &v, 1, NULL, &e), 0);
        for (int y = 0; y < LH; y++)
            for (int x = 0; x < LW; x++) {
                const uint32_t k = G.off[(size_t)y * LW + (size_t)x];
                assert_true((G.rgb[3 * k] == 1.0f) == (x < 10));
            }
        assert_int_equal(G.stats.dropped_free, 3 * LH); /* column 10's near source column */
        assert_int_equal(G.stats.dropped_edge, 0);
        ldi_free(&G);
    }
    for (int far = 1; far >= 0; far--) {
        edge_scene(rgb, depth, valid, SW, SH, 10.3, far);
        ldi_view v = {.c = &sc, .rgb = rgb, .depth = depth, .valid = valid};
        ldi A = {0}, B = {0};
        ldi_opts o = {.edge_cover = 1};
        assert_int_equal(ldi_build(&A, &lc, &v, 1, NULL, &e), 0);
        assert_int_equal(ldi_build(&B, &lc, &v, 1, &o, &e), 0);
        for (int y = 0; y < LH; y++)
            for (int x = 0; x < LW; x++) {
                size_t p = (size_t)y * LW + (size_t)x;
                uint32_t ka = A.off[p], kb = B.off[p];
                if (!far && x > 10) { /* nothing beyond the near plane */
                    assert_int_equal(A.off[p + 1] - ka, 0);
                    assert_int_equal(B.off[p + 1] - kb, 0);
                    continue;
                }
                assert_true(A.off[p + 1] > ka && B.off[p + 1] > kb);
                /* the nearest layer: near plane up to column 10 without the rule; with it, column
                 * 10 shows the far plane when there is one */
                int want_near_a = x <= 10, want_near_b = x < 10 || (x == 10 && !far);
                assert_true((A.rgb[3 * ka] == 1.0f) == want_near_a);
                assert_true((B.rgb[3 * kb] == 1.0f) == want_near_b);
                if (x != 10 || !far) { /* every other pixel is the same */
                    assert_int_equal(A.off[p + 1] - ka, B.off[p + 1] - kb);
                    assert_true(A.depth[ka] == B.depth[kb]);
                }
            }
        assert_int_equal(A.stats.dropped_edge, 0);
        if (far) assert_int_equal(B.stats.dropped_edge, 3 * LH); /* column 10: one near source column, 3 rows per LDI row */
        else assert_int_equal(B.stats.dropped_edge, 0);
        ldi_free(&A);
        ldi_free(&B);
    }
}

/* Shared pixels (ldi.h): two views cut from one image that overlap give the LDI of the image as
 * one view, bit for bit, when they name their source; each overlapping valid pixel is counted in
 * dropped_dup (and in in_valid) instead of landing twice. As rectangles of the image and as a
 * patch copy with its own camera (src_x0 its offset); a second build into the same LDI clears the
 * first's bits; without src_id the overlap is merged twice; bad sources are refused. */
static void test_shared_pixels(void **st)
{
    (void)st;
    ldir_err e = {0};
    enum { SW = 20, SH = 12, SN = SW * SH, PX0 = 8, PW = SW - PX0 };
    static float rgb[3 * SN], depth[SN], prgb[3 * PW * SH], pdepth[PW * SH];
    static unsigned char valid[SN], pvalid[PW * SH];
    rng_state = 0x5eed5u;
    for (int p = 0; p < SN; p++) {
        int i = p % SW, j = p / SW;
        depth[p] = (float)(2.5 + 0.04 * i + 0.01 * j + (i > 15 ? 0.7 : 0.0) + 0.01 * rnd());
        valid[p] = (unsigned char)(rnd() > 0.1);
        for (int c = 0; c < 3; c++) rgb[3 * p + c] = (float)rnd();
    }
    for (int j = 0; j < SH; j++)
        for (int i = 0; i < PW; i++) {
            int q = j * PW + i, p = j * SW + i + PX0;
            pdepth[q] = depth[p];
            pvalid[q] = valid[p];
            memcpy(prgb + 3 * q, rgb + 3 * p, 3 * sizeof(float));
        }
    size_t overlap = 0; /* valid pixels of columns PX0 .. 13, in both views below */
    for (int p = 0; p < SN; p++) overlap += valid[p] && p % SW >= PX0 && p % SW < 14;
    cam a, lc;
    assert_int_equal(cam_turntable(&a, 3.0, 0.1, 0.0, 40, SW, SH, &e), 0);
    assert_int_equal(cam_turntable(&lc, 3.1, 0.15, 6.0, 45, 32, 24, &e), 0);
    cam pc = a;
    pc.w = PW;
    pc.cx -= PX0;
    ldi_view whole = {.c = &a, .rgb = rgb, .depth = depth, .valid = valid};
    ldi_view rects[2] = {
        {.c = &a, .rgb = rgb, .depth = depth, .valid = valid, .x0 = 0, .y0 = 0, .x1 = 14, .y1 = SH,
         .src_id = 7, .src_w = SW, .src_h = SH},
        {.c = &a, .rgb = rgb, .depth = depth, .valid = valid, .x0 = PX0, .y0 = 0, .x1 = SW, .y1 = SH,
         .src_id = 7, .src_w = SW, .src_h = SH},
    };
    ldi_view patch[2] = {rects[0], {.c = &pc, .rgb = prgb, .depth = pdepth, .valid = pvalid, .src_id = 7,
                                    .src_x0 = PX0, .src_w = SW, .src_h = SH}};
    ldi L0 = {0}, L1 = {0};
    assert_int_equal(ldi_build(&L0, &lc, &whole, 1, NULL, &e), 0);
    assert_true(L0.n > 100 && overlap > 40);
    for (int round = 0; round < 3; round++) {
        const ldi_view *v = round == 1 ? patch : rects;
        assert_int_equal(ldi_build(&L1, &lc, v, 2, NULL, &e), 0);
        assert_int_equal(L1.stats.dropped_dup, overlap);
        assert_int_equal(L1.stats.in_valid, L0.stats.in_valid + overlap);
        L1.stats.dropped_dup = 0; /* the rest of the stats, and every array, are the whole view's */
        L1.stats.in_valid -= overlap;
        assert_same_ldi(&L0, &L1);
    }
    /* no source named: the overlap lands twice and is merged into the same samples */
    ldi_view plain[2] = {rects[0], rects[1]};
    plain[0].src_id = plain[1].src_id = 0;
    assert_int_equal(ldi_build(&L1, &lc, plain, 2, NULL, &e), 0);
    assert_int_equal(L1.stats.dropped_dup, 0);
    assert_true(L1.stats.merged >= L0.stats.merged + overlap - L0.stats.dropped_outside);
    /* bad sources */
    ldi_view bad[2] = {rects[0], patch[1]};
    bad[1].src_x0 = PX0 + 1; /* past the source's right edge */
    assert_int_equal(ldi_build(&L1, &lc, bad, 2, NULL, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "not inside its 20x12 source"));
    bad[1] = patch[1];
    bad[1].src_w = SW + 1; /* the same source, another size */
    bad[1].src_x0 = PX0;
    assert_int_equal(ldi_build(&L1, &lc, bad, 2, NULL, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "source 7 is 21x12"));
    bad[1] = patch[1];
    bad[1].src_id = LDI_SRC_ID_MAX + 1u;
    assert_int_equal(ldi_build(&L1, &lc, bad, 2, NULL, &e), LDIR_ERANGE);
    ldi_free(&L0);
    ldi_free(&L1);
}

/* Occlusion edges in the footprint (ldi.h, LDI_EDGE_INPUTS): the source at 3x the LDI's
 * resolution sees a near plane over LDI x < 10.7 and a far plane beyond. LDI column 10's centre
 * (10.5) sees the near plane, which keeps it (edge_cover), but the near surface ends 0.2 past that
 * centre: its last source column (centre 10.5, cell to 10.667) gives the side toward column 11
 * (which shows only the far plane) 0.167 instead of the LDI cell's 1/2. Its other side and every
 * other sample keep the half; without edge_cover the side is the half too. */
static void test_edge_boxes(void **st)
{
    (void)st;
    enum { LW = 24, LH = 8, SW = 3 * LW, SH = 3 * LH, SN = SW * SH };
    ldir_err e = {0};
    cam lc = cam_front(LW, LH), sc = cam_front(SW, SH);
    static float rgb[3 * SN], depth[SN];
    edge_scene(rgb, depth, NULL, SW, SH, 10.7, 1);
    ldi_view v = {.c = &sc, .rgb = rgb, .depth = depth};
    ldi A = {0}, B = {0};
    ldi_opts o = {.edge_cover = 1};
    assert_int_equal(ldi_build(&A, &lc, &v, 1, NULL, &e), 0);
    assert_int_equal(ldi_build(&B, &lc, &v, 1, &o, &e), 0);
    for (int y = 1; y < LH - 1; y++)
        for (int x = 0; x < LW; x++) {
            size_t p = (size_t)y * LW + (size_t)x;
            uint32_t ka = A.off[p], kb = B.off[p];
            assert_true(A.off[p + 1] > ka && B.off[p + 1] > kb);
            const float *fa = A.foot + LDI_FOOT_N * (size_t)ka, *fb = B.foot + LDI_FOOT_N * (size_t)kb;
            double ra = fa[0] + fa[4], la = fa[0] - fa[4], rb = fb[0] + fb[4], lb = fb[0] - fb[4];
            assert_true(fabs(la - 0.5) < 1e-4 && fabs(lb - 0.5) < 1e-4 && fa[1] == 0.5f && fb[1] == 0.5f);
            assert_true(fabs(ra - 0.5) < 1e-4);
            if (x == 10) {
                assert_true(B.rgb[3 * kb] == 1.0f); /* the near plane */
                assert_true(fabs(rb - (10.0 + 2.0 / 3.0 - 10.5)) < 1e-3);
            } else {
                assert_true(fabs(rb - 0.5) < 1e-4);
            }
        }
    /* warped (RECON_BLEND) by a camera turned so that the image moves 0.3 px left: the near edge
     * at 10.4, output pixel 10's centre past it. The near sample of LDI column 10 lands at 10.2
     * (in pixel 10) but its box ends at 10.37: pixel 10 shows the far plane, whose layer in LDI
     * column 10 covers it; the box alone would leave the pixel a hole, the containing pixel's weak
     * coverage (render/recon.h) does not take it from the far plane. Without edge_cover the near
     * sample takes it. */
    const double tx = 5.0 * 0.3 / A.c.fx;
    cam oc;
    assert_int_equal(cam_look_at(&oc, v3_make(0, 0, 5), v3_make(tx, 0, 0), 40, LW, LH, &e), 0);
    warp_out fa = {0}, fb = {0};
    assert_int_equal(warp_out_init(&fa, LW, LH, &e), 0);
    assert_int_equal(warp_out_init(&fb, LW, LH, &e), 0);
    assert_int_equal(warp_frame_recon(&A, &oc, RECON_BLEND, &fa, &e), 0);
    assert_int_equal(warp_frame_recon(&B, &oc, RECON_BLEND, &fb, &e), 0);
    for (int y = 1; y < LH - 1; y++)
        for (int x = 0; x < LW - 1; x++) {
            size_t p = (size_t)y * LW + (size_t)x;
            assert_true(fa.a[p] == 1.0f && fb.a[p] == 1.0f); /* no holes */
            int near_a = fa.rgb[3 * p] > 0.5f, near_b = fb.rgb[3 * p] > 0.5f;
            assert_int_equal(near_a, x <= 10);
            assert_int_equal(near_b, x <= 9);
        }
    warp_out_free(&fa);
    warp_out_free(&fb);
    ldi_free(&A);
    ldi_free(&B);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_merge_example), cmocka_unit_test(test_merge_weights),
        cmocka_unit_test(test_layer_cap), cmocka_unit_test(test_centre_colour),
        cmocka_unit_test(test_exact_inputs),
        cmocka_unit_test(test_landing),       cmocka_unit_test(test_patch_rect),
        cmocka_unit_test(test_errors),        cmocka_unit_test(test_alloc_failure),
        cmocka_unit_test(test_reuse), cmocka_unit_test(test_backface_cull),
        cmocka_unit_test(test_footprint_cells),
        cmocka_unit_test(test_color_gradients),
        cmocka_unit_test(test_edge_cover),
        cmocka_unit_test(test_edge_boxes),
        cmocka_unit_test(test_src_surface_same_bits),
        cmocka_unit_test(test_src_surface_errors),
        cmocka_unit_test(test_shared_pixels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
