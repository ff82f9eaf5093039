/* test_splat.c: Shade et al.'s splatting (render/splat.h): the table against the direct size
 * formula, sizes growing with magnification, splats closing the cracks of a magnified warp, and a
 * stale table refused; the density factor closing the cracks of an LDI fed from an oblique view;
 * the footprint (a box of the size's side) tiling any spacing, closing the cracks of a near-1:1
 * warp, and the square's side covering the longer axis of an anisotropic footprint. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/camera.h"
#include "render/ldi.h"
#include "render/recon.h"
#include "render/splat.h"
#include "render/warp.h"

/* Table vs direct formula near the image centre: depth bins (<= 3.7% for 1:10, the square's range
 * is far smaller), normal bins of 1/8 in nx and ny (cos error ~ 6% at 45 deg), phi for theta. */
#define LUT_REL_TOL 0.12

#include "synth_square.h"


static int count_holes_in(const dimg *truth, const warp_out *f)
{
    int holes = 0;
    for (int j = 1; j + 1 < f->h; j++)
        for (int i = 1; i + 1 < f->w; i++) {
            int all = 1;
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++) all &= truth->valid[(size_t)(j + dj) * f->w + i + di] != 0;
            if (all && f->a[(size_t)j * f->w + i] == 0) holes++;
        }
    return holes;
}

/* The point warp of t's LDI to t->oc into t->f: its interior holes against t->truth. */
static int point_holes(square_case *t)
{
    ldir_err e = {0};
    assert_int_equal(warp_frame(&t->L, &t->oc, &t->f, NULL, &e), 0);
    return count_holes_in(&t->truth, &t->f);
}

/* The splat warp of t's LDI to t->oc with lut (updated for them) into t->f: its interior holes. */
static int splat_holes(square_case *t, const splat_lut *lut)
{
    ldir_err e = {0};
    assert_int_equal(warp_frame_splat(&t->L, lut, &t->oc, &t->f, &e), 0);
    return count_holes_in(&t->truth, &t->f);
}

/* lut's size (updated for L and oc) of the first sample of L's centre pixel. */
static double centre_size(const ldi *L, const splat_lut *lut, const cam *oc)
{
    uint32_t k = L->off[(size_t)(H / 2) * W + W / 2];
    v3 P = cam_unproject(&L->c, W / 2 + 0.5, H / 2 + 0.5, L->depth[k]);
    double u, v, z2 = cam_project(oc, P, &u, &v);
    return splat_size_lut(lut, k, z2);
}

static void test_lut_matches_direct(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc, oc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&oc, 2.2, 0.1, 20.0, 45, W, H, &e), 0);
    ldi L = {0};
    square_ldi(&L, 30, &lc);
    splat_lut lut = {0};
    assert_int_equal(splat_lut_update(&lut, &L, &oc, &e), 0);
    m4 Linv;
    assert_int_equal(m4_inverse(cam_proj_matrix(&L.c), &Linv), 0);
    int checked = 0;
    for (int y = H / 2 - 4; y < H / 2 + 4; y++)
        for (int x = W / 2 - 4; x < W / 2 + 4; x++) {
            size_t p = (size_t)y * W + x;
            for (uint32_t k = L.off[p]; k < L.off[p + 1]; k++) {
                v3 P = cam_unproject(&L.c, x + 0.5, y + 0.5, L.depth[k]);
                double u, v, z2 = cam_project(&oc, P, &u, &v);
                double direct = splat_size_direct(&L.c, &oc, P, v3_make(0, 0, 1)); /* the plane's normal */
                double tab = splat_size_lut(&lut, k, z2);
                assert_true(fabs(tab - direct) <= LUT_REL_TOL * direct);
                checked++;
            }
        }
    assert_true(checked > 20);
    /* the direct formula itself: frontal at equal distance and focal length is 1; half the
     * distance is 2; a surface at 60 degrees to the LDI seen frontally spans 1 / cos 60 = 2 output
     * pixels along its tilt (the square's side is that longer axis), and 1 the other way round */
    cam a, b;
    assert_int_equal(cam_turntable(&a, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&b, 1.5, 0.0, 0.0, 40, W, H, &e), 0);
    assert_true(fabs(splat_size_direct(&a, &a, v3_make(0, 0, 0), v3_make(0, 0, 1)) - 1) < 1e-12);
    assert_true(fabs(splat_size_direct(&a, &b, v3_make(0, 0, 0), v3_make(0, 0, 1)) - 2) < 1e-12);
    v3 n60 = v3_make(sin(LDIR_PI / 3), 0, cos(LDIR_PI / 3));
    cam c60;
    assert_int_equal(cam_turntable(&c60, 3.0, 0.0, 60.0, 40, W, H, &e), 0);
    assert_true(fabs(splat_size_direct(&a, &c60, v3_make(0, 0, 0), n60) - 2.0) < 1e-9);
    assert_true(fabs(splat_size_direct(&c60, &a, v3_make(0, 0, 0), n60) - 1.0) < 1e-9);
    splat_lut_free(&lut);
    ldi_free(&L);
}

/* The footprint along one axis (splat.h): half = 1/2 is the point warp's pixel; samples spaced s
 * apart with half-widths s / 2 cover every pixel between them, whatever their phase; half-widths a
 * little smaller leave some pixel uncovered (so the tiling is tight, not padded). */
static void test_span_tiles(void **state)
{
    (void)state;
    int i0, i1;
    const double us[] = {0.0, 0.25, 0.5, 0.999, 7.0, 7.5, -0.25};
    for (size_t i = 0; i < sizeof us / sizeof us[0]; i++) {
        assert_int_equal(splat_span(us[i], 0.5, &i0, &i1), 1);
        assert_int_equal(i0, (int)floor(us[i]));
        assert_int_equal(i1, i0);
        assert_int_equal(splat_span(us[i], 0.2, &i0, &i1), 1); /* below 1/2: still that pixel */
        assert_int_equal(i0, (int)floor(us[i]));
    }
    assert_int_equal(splat_span(10.5, 1.0, &i0, &i1), 2); /* centres 9.5 .. 11.5 in (9.5, 11.5] */
    assert_int_equal(i0, 10);
    assert_int_equal(splat_span(10.5, 100.0, &i0, &i1), 5); /* capped at Shade's largest, 5 */
    assert_int_equal(splat_span(NAN, 1.0, &i0, &i1), 0);
    assert_int_equal(splat_span(1e300, 1.0, &i0, &i1), 0);
    assert_int_equal(splat_span(-3.25, 1.0, &i0, &i1), 2); /* centres -3.5, -2.5 in (-4.25, -2.25] */
    assert_int_equal(i0, -4);
    const double sp[] = {1.0, 1.04, 1.3, 2.0, 2.7};
    for (size_t a = 0; a < sizeof sp / sizeof sp[0]; a++) {
        int missed_tight = 0;
        for (int ph = 0; ph < 50; ph++) {
            double u0 = 0.0173 * ph + 0.01;
            unsigned char cov[64] = {0}, cov_small[64] = {0};
            for (int k = 0; k < 64; k++) {
                double u = u0 + k * sp[a];
                if (u > 60) break;
                splat_span(u, 0.5 * sp[a], &i0, &i1);
                for (int i = i0; i <= i1; i++)
                    if (i >= 0 && i < 64) cov[i] = 1;
                splat_span(u, 0.5 * sp[a] - 0.02, &i0, &i1);
                for (int i = i0; i <= i1; i++)
                    if (i >= 0 && i < 64) cov_small[i] = 1;
            }
            for (int i = 2; i < 50; i++) {
                assert_true(cov[i]);
                missed_tight += !cov_small[i];
            }
        }
        if (sp[a] > 1.0) assert_true(missed_tight > 0);
    }
}

/* A 1.034x magnification (camera 3 % closer than the LDI's): Shade's size is ~1.03 and the point
 * warp leaves a line of cracks about every 30 pixels; footprints of the size's own side close
 * every one (rounding the size to whole sides of 1 below 1.25 closed none: the golden frames). */
static void test_near_unit_closes_cracks(void **state)
{
    (void)state;
    ldir_err e = {0};
    square_case t;
    square_case_init(&t, 0.0, 0, 2.9, 0.0, 0.0);
    int hp = point_holes(&t);
    splat_lut lut = {0};
    assert_int_equal(splat_lut_update(&lut, &t.L, &t.oc, &e), 0);
    double s = centre_size(&t.L, &lut, &t.oc);
    assert_true(s > 1.0 && s < 1.25);
    int hs = splat_holes(&t, &lut);
    printf("magnified 1.034x: interior holes points %d, splat %d\n", hp, hs);
    assert_true(hp > 50);
    assert_int_equal(hs, 0);
    splat_lut_free(&lut);
    square_case_free(&t);
}

/* The square's side is the footprint's longer axis (splat.h): the square seen at 45 degrees by the
 * LDI (resampled from a view at 40) and at 50 by the output is compressed along its tilt (x) but
 * not across it (y). Shade's square root of the area, the axes' geometric mean sqrt(cos 50 / cos
 * 45) = 0.95, is shorter than the y spacing of the samples (~1); the longer axis is not, for every
 * pair of LDI neighbours on either axis, and the splats leave no interior hole. */
static void test_side_covers_longer_axis(void **state)
{
    (void)state;
    ldir_err e = {0};
    square_case t;
    square_case_init(&t, 45.0, 40.0, 3.0, 0.0, 50.0);
    const ldi *L = &t.L;
    const cam *oc = &t.oc;
    splat_lut lut = {0};
    assert_int_equal(splat_lut_update(&lut, L, oc, &e), 0);
    double *uv = malloc(2 * L->n * sizeof *uv);
    assert_non_null(uv);
    assert_int_equal(warp_trace_uv(L, oc, uv, &e), 0);
    int pairs = 0, short_sqrt = 0;
    double worst = 0;
    for (int y = 0; y + 1 < H; y++)
        for (int x = 0; x + 1 < W; x++) {
            size_t p = (size_t)y * W + x;
            if (L->off[p + 1] != L->off[p] + 1) continue; /* one layer: the square */
            uint32_t k = L->off[p];
            v3 P = cam_unproject(&L->c, x + 0.5, y + 0.5, L->depth[k]);
            double u, v, z2 = cam_project(oc, P, &u, &v);
            double s = splat_size_lut(&lut, k, z2);
            double g = sqrt(cos(50 * LDIR_PI / 180) / cos(45 * LDIR_PI / 180)) * s; /* Shade's mean */
            const size_t nb[2] = {p + 1, p + W};
            for (int a = 0; a < 2; a++) {
                if (L->off[nb[a] + 1] != L->off[nb[a]] + 1) continue;
                uint32_t q = L->off[nb[a]];
                double d = fabs(uv[2 * q + a] - uv[2 * k + a]);
                worst = fmax(worst, d / s);
                assert_true(d <= s * SPLAT_SIZE_SLACK); /* the drawn side covers both axes */
                short_sqrt += a == 1 && d > g * SPLAT_SIZE_SLACK; /* beyond the slack */
                pairs++;
            }
        }
    assert_true(pairs > 1000);
    assert_true(short_sqrt > pairs / 4);
    int hp = point_holes(&t);
    int hs = splat_holes(&t, &lut);
    printf("45-degree square seen at 50: interior holes points %d, splat %d; spacing / size at most %.4f, "
           "%d of %d spacings exceed the area's square root\n", hp, hs, worst, short_sqrt, pairs);
    assert_true(hp > 10);
    assert_int_equal(hs, 0);
    free(uv);
    splat_lut_free(&lut);
    square_case_free(&t);
}

/* Closer output cameras magnify: the table's sizes grow about as the distance ratio. */
static void test_sizes_grow(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    ldi L = {0};
    square_ldi(&L, 0, &lc);
    splat_lut lut = {0};
    const double R[] = {3.0, 2.0, 1.2};
    double prev = 0;
    for (int r = 0; r < 3; r++) {
        cam oc;
        assert_int_equal(cam_turntable(&oc, R[r], 0.0, 0.0, 40, W, H, &e), 0);
        assert_int_equal(splat_lut_update(&lut, &L, &oc, &e), 0);
        double s = centre_size(&L, &lut, &oc);
        assert_true(fabs(s - 3.0 / R[r]) <= LUT_REL_TOL * (3.0 / R[r]));
        assert_true(s > prev);
        prev = s;
    }
    splat_lut_free(&lut);
    ldi_free(&L);
}

/* A magnified warp: splats close every interior hole of the point warp. */
static void test_fills_cracks(void **state)
{
    (void)state;
    ldir_err e = {0};
    square_case t;
    square_case_init(&t, 0.0, 0, 1.8, 0.0, 2.0); /* 1.67x closer */
    const ldi *L = &t.L;
    int hp = point_holes(&t);
    splat_lut lut = {0};
    assert_int_equal(warp_frame_splat(L, &lut, &t.oc, &t.f, &e), LDIR_EUSAGE); /* not updated */
    assert_int_equal(splat_lut_update(&lut, L, &t.oc, &e), 0);
    int hs = splat_holes(&t, &lut);
    printf("magnified 1.67x: interior holes points %d, splat %d\n", hp, hs);
    assert_true(hp > 100);
    assert_int_equal(hs, 0); /* 94 without SPLAT_SIZE_SLACK: the camera is 2 degrees off axis */
    for (size_t p = 0; p < (size_t)W * H; p++) assert_true(isfinite(t.f.z[p]) && (t.f.a[p] == 0 || t.f.src[p] < L->n));
    cam other;
    assert_int_equal(cam_turntable(&other, 2.0, 0.0, 2.0, 40, W, H, &e), 0);
    assert_int_equal(warp_frame_splat(L, &lut, &other, &t.f, &e), LDIR_EUSAGE); /* table for oc */
    ldi L2 = {0};
    square_ldi(&L2, 0, &t.lc);
    assert_int_equal(warp_frame_splat(&L2, &lut, &t.oc, &t.f, &e), LDIR_EUSAGE); /* another LDI */
    ldi_free(&L2);
    splat_lut_free(&lut);
    square_case_free(&t);
}

/* The square seen at 60 degrees (each source pixel spans two LDI pixels across) put into a
 * frontal LDI and drawn from the LDI camera itself: Shade's size is 1 there, so only the density
 * factor (splat.h) can close the LDI's cracks. A frontal source gives factor 1 everywhere. */
static void test_density_closes_ldi_cracks(void **state)
{
    (void)state;
    ldir_err e = {0};
    square_case t; /* oc is the LDI camera itself: the same turntable pose as lc */
    square_case_init(&t, 0.0, 0, 3.0, 0.0, 0.0);
    const ldi *L = &t.L;
    const cam *lc = &t.oc;
    splat_lut lut = {0};
    assert_int_equal(splat_lut_update(&lut, L, lc, &e), 0);
    for (uint32_t k = 0; k < L->n; k++) /* a frontal source: every sample is its LDI pixel */
        assert_true(lut.box[4 * k] == 0.5f && lut.box[4 * k + 1] == 0.5f && lut.box[4 * k + 2] == 0.0f &&
                    lut.box[4 * k + 3] == 0.0f);
    square_ldi(&t.L, 60, &t.lc);
    int hp = point_holes(&t);
    assert_int_equal(splat_lut_update(&lut, L, lc, &e), 0);
    int big = 0;
    for (uint32_t k = 0; k < L->n; k++) {
        const float *b = lut.box + 4 * k; /* each side within [1/2, 3/2] LDI px of the centre */
        for (int a = 0; a < 2; a++) {
            assert_true(b[a] - fabsf(b[a + 2]) >= 0.5f - 1e-6f);
            assert_true(b[a] + fabsf(b[a + 2]) <= 1.5f + 1e-6f);
        }
        big += b[0] > 0.5f || b[1] > 0.5f;
    }
    assert_true(big > 0);
    int hs = splat_holes(&t, &lut);
    printf("60-degree source in a frontal LDI: interior holes points %d, splat %d\n", hp, hs);
    assert_true(hp > 100);
    assert_true(hs < hp / 10);
    splat_lut_free(&lut);
    square_case_free(&t);
}

/* A splat's fringe does not cover a nearer sample: a near sphere in front of the square, both
 * from one frontal view, magnified 1.67x; wherever the point warp shows the sphere (its centre
 * pixels always win), the splat render shows it too. */
static void test_fringe_keeps_nearer(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc, oc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&oc, 1.8, 0.0, 2.0, 40, W, H, &e), 0);
    scene S = {.square = 1, .nsph = 1, .c = {{0.1, 0.05, 0.6}}, .r = {0.25}};
    dimg d;
    dimg_render(&d, &S, &lc);
    ldi L = {0};
    ldi_view v = {.c = &d.c, .rgb = d.rgb, .depth = d.depth, .valid = d.valid};
    assert_int_equal(ldi_build(&L, &lc, &v, 1, NULL, &e), 0);
    warp_out fp, fs;
    assert_int_equal(warp_out_init(&fp, W, H, &e), 0);
    assert_int_equal(warp_out_init(&fs, W, H, &e), 0);
    assert_int_equal(warp_frame(&L, &oc, &fp, NULL, &e), 0);
    splat_lut lut = {0};
    assert_int_equal(splat_lut_update(&lut, &L, &oc, &e), 0);
    assert_int_equal(warp_frame_splat(&L, &lut, &oc, &fs, &e), 0);
    int sphere = 0;
    for (size_t p = 0; p < (size_t)W * H; p++) {
        if (!(fp.a[p] > 0) || !(fp.z[p] < 2.0f)) continue; /* the sphere is nearer than 2 m, the square farther */
        sphere++;
        assert_true(fs.a[p] > 0 && fs.z[p] < 2.0f);
    }
    assert_true(sphere > 100);
    splat_lut_free(&lut);
    warp_out_free(&fp);
    warp_out_free(&fs);
    dimg_free(&d);
    ldi_free(&L);
}

/* Row spans (ldi.h): each row's span is exactly its first and last non-empty pixel, and the three
 * kernels draw the same frames with the spans as walking every pixel (span = NULL). Starting a row
 * at the span moves where the incremental sums begin, so u, v may differ in the last bits: at most
 * a pixel in a thousand may change. */
static size_t frame_diff(const warp_out *a, const warp_out *b)
{
    size_t d = 0;
    for (size_t p = 0; p < (size_t)a->w * a->h; p++)
        d += a->a[p] != b->a[p] || a->z[p] != b->z[p] || a->rgb[3 * p] != b->rgb[3 * p];
    return d;
}

static void test_row_spans(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc, oc, sc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&oc, 2.4, 0.1, 4.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&sc, 3.0, 0.0, 30.0, 40, W, H, &e), 0);
    scene S = {.square = 1, .nsph = 1, .c = {{0.1, 0.05, 0.6}}, .r = {0.25}};
    dimg d;
    dimg_render(&d, &S, &sc);
    ldi L = {0};
    ldi_view v = {.c = &d.c, .rgb = d.rgb, .depth = d.depth, .valid = d.valid};
    cam g;
    assert_int_equal(ldi_cam_guard(&lc, 8, &g, &e), 0);
    assert_int_equal(ldi_build(&L, &g, &v, 1, NULL, &e), 0);
    assert_non_null(L.span);
    int empty_rows = 0;
    for (int y = 0; y < L.h; y++) {
        int lo = L.w, hi = -1;
        for (int x = 0; x < L.w; x++) {
            size_t p = (size_t)y * L.w + x;
            if (L.off[p + 1] > L.off[p]) { if (lo > x) lo = x; hi = x; }
        }
        assert_int_equal(L.span[2 * y], lo);
        assert_int_equal(L.span[2 * y + 1], hi);
        empty_rows += hi < lo;
    }
    assert_true(empty_rows > 0); /* the guard band's rows are empty: the test covers skipping */
    warp_out f1, f2;
    assert_int_equal(warp_out_init(&f1, W, H, &e), 0);
    assert_int_equal(warp_out_init(&f2, W, H, &e), 0);
    splat_lut lut = {0};
    assert_int_equal(splat_lut_update(&lut, &L, &oc, &e), 0);
    int32_t *span = L.span;
    for (int kernel = 0; kernel < 3; kernel++) {
        for (int t = 0; t < 2; t++) {
            warp_out *f = t ? &f2 : &f1;
            L.span = t ? NULL : span;
            if (kernel == 0) assert_int_equal(warp_frame(&L, &oc, f, NULL, &e), 0);
            if (kernel == 1) assert_int_equal(warp_frame_recon(&L, &oc, RECON_FOOT, f, &e), 0);
            if (kernel == 2) assert_int_equal(warp_frame_splat(&L, &lut, &oc, f, &e), 0);
        }
        L.span = span;
        size_t cov = 0;
        for (size_t p = 0; p < (size_t)W * H; p++) cov += f1.a[p] > 0;
        assert_true(cov > (size_t)W * H / 10);
        assert_true(frame_diff(&f1, &f2) <= (size_t)W * H / 1000);
    }
    splat_lut_free(&lut);
    warp_out_free(&f1);
    warp_out_free(&f2);
    dimg_free(&d);
    ldi_free(&L);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lut_matches_direct),
        cmocka_unit_test(test_sizes_grow),
        cmocka_unit_test(test_fills_cracks),
        cmocka_unit_test(test_density_closes_ldi_cracks),
        cmocka_unit_test(test_fringe_keeps_nearer),
        cmocka_unit_test(test_row_spans),
        cmocka_unit_test(test_span_tiles),
        cmocka_unit_test(test_near_unit_closes_cracks),
        cmocka_unit_test(test_side_covers_longer_axis),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
