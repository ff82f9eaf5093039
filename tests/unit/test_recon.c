/* test_recon.c: crack-free reconstruction (render/recon.h): a tilted textured square sampled at a
 * grazing angle and seen frontally (magnified up to ~2x) has no interior holes with footprints and
 * some with points; edges grow by at most one pixel, and not at all on an exact 2x magnification
 * of a frontal plane; footprints agree with their z-buffered
 * reference on random sphere scenes; boxes are well formed. RECON_BLEND: equal to RECON_FOOT on an
 * unmagnified warp wherever one box covers a pixel; a magnified constant plane stays constant
 * without holes; a magnified colour ramp is closer to the analytic ramp than RECON_FOOT's blocks;
 * occlusion agrees with the z-buffered footprints; weights are positive on the support; its row
 * spans bound the covered pixels exactly and the frame does not depend on stale frame contents. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/camera.h"
#include "render/ldi.h"
#include "render/recon.h"
#include "render/warp.h"

/* Two winners this close in depth (relative) are one surface: a tie, not an occlusion error. */
#define TIE_SAME_SURFACE_REL 0.05
/* Occlusion disagreements with the z-buffered footprints allowed per covered pixel (ties at
 * silhouettes, where a footprint of the far surface drawn later covers a near edge's pixel). */
#define MAX_WRONG_SURFACE_FRAC 0.02

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}
static double rnd_range(double a, double b) { return a + (b - a) * rnd(); }

#include "synth_square.h"
#include "synth_quarter.h"

/* Holes in the interior of the truth's coverage (pixels whose 3x3 neighbourhood is all square),
 * and frame pixels covered farther than 1 px (Chebyshev) from any truth pixel. */
static void count_holes(const dimg *truth, const warp_out *f, int *interior_holes, int *interior, int *grown,
                        int *grown2)
{
    *interior_holes = *interior = *grown = *grown2 = 0;
    for (int j = 0; j < f->h; j++)
        for (int i = 0; i < f->w; i++) {
            int all = 1, any = 0;
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++) {
                    int x = i + di, y = j + dj;
                    int t = x >= 0 && y >= 0 && x < f->w && y < f->h && truth->valid[(size_t)y * f->w + x];
                    all &= t;
                    any |= t;
                }
            size_t p = (size_t)j * f->w + i;
            if (all) {
                (*interior)++;
                if (f->a[p] == 0) (*interior_holes)++;
            }
            if (f->a[p] != 0 && !any) (*grown)++;
            int any2 = 0;
            for (int dj = -2; dj <= 2; dj++)
                for (int di = -2; di <= 2; di++) {
                    int x = i + di, y = j + dj;
                    any2 |= x >= 0 && y >= 0 && x < f->w && y < f->h && truth->valid[(size_t)y * f->w + x];
                }
            if (f->a[p] != 0 && !any2) (*grown2)++;
        }
}

/* A random sphere scene: a sphere of radius 0.8 at the origin and five of radius 0.1..0.3 around
 * it, 0.9..1.5 m from the axis (rnd draws: azimuth, distance, height, radius per sphere). */
static void random_spheres(scene *S)
{
    *S = (scene){.nsph = 6};
    S->c[0] = v3_make(0, 0, 0);
    S->r[0] = 0.8;
    for (int s = 1; s < S->nsph; s++) {
        double a = rnd_range(0, 2 * LDIR_PI), rr = rnd_range(0.9, 1.5);
        S->c[s] = v3_make(rr * sin(a), rnd_range(-0.5, 0.5), rr * cos(a));
        S->r[s] = rnd_range(0.1, 0.3);
    }
}

/* S seen from azimuths az0 -+ 12 (3 m, height 0.1, fov 45, 80 x 64) into d[0..1], both put into an
 * LDI L at az0 grown by an 8 px guard band. The caller frees d[0], d[1] and L. */
static void two_view_ldi(const scene *S, double az0, dimg d[2], ldi *L)
{
    ldir_err e = {0};
    ldi_view v[2];
    for (int i = 0; i < 2; i++) {
        cam c;
        assert_int_equal(cam_turntable(&c, 3.0, 0.1, az0 + (i ? 12 : -12), 45, 80, 64, &e), 0);
        dimg_render(&d[i], S, &c);
        v[i] = (ldi_view){.c = &d[i].c, .rgb = d[i].rgb, .depth = d[i].depth, .valid = d[i].valid};
    }
    cam base, lc;
    assert_int_equal(cam_turntable(&base, 3.0, 0.1, az0, 45, 80, 64, &e), 0);
    assert_int_equal(ldi_cam_guard(&base, 8, &lc, &e), 0);
    assert_int_equal(ldi_build(L, &lc, v, 2, NULL, &e), 0);
}

/* A random output camera near the LDI of two_view_ldi(az0): 2.6..3.3 m, height -0.2..0.4, within
 * 6 degrees of az0, fov 40..50, 80 x 64. */
static void random_out_cam(cam *oc, double az0)
{
    ldir_err e = {0};
    assert_int_equal(cam_turntable(oc, rnd_range(2.6, 3.3), rnd_range(-0.2, 0.4), az0 + rnd_range(-6, 6),
                                   rnd_range(40, 50), 80, 64, &e), 0);
}

/* One random trial: random spheres, their two-view LDI at a random azimuth (d keeps the views), a
 * random output camera near it, and two 80x64 frames to warp into. */
static void random_trial(dimg d[2], ldi *L, cam *oc, warp_out *f, warp_out *g)
{
    ldir_err e = {0};
    scene S;
    random_spheres(&S);
    double az0 = rnd_range(0, 360);
    two_view_ldi(&S, az0, d, L);
    random_out_cam(oc, az0);
    assert_int_equal(warp_out_init(f, 80, 64, &e), 0);
    assert_int_equal(warp_out_init(g, 80, 64, &e), 0);
}

/* f (McMillan-ordered) against z (z-buffered, recon_zref_frame), both 80 x 64: adds the pixels
 * whose coverage differs, those both cover, and those where f shows a farther surface (beyond a
 * same-surface tie). With `nearest`, z's depth is never more than float rounding above f's. */
static void compare_zref(const warp_out *f, const warp_out *z, int nearest, size_t *cover_diff,
                         size_t *covered, size_t *wrong)
{
    for (size_t p = 0; p < 80 * 64; p++) {
        if ((f->a[p] != 0) != (z->a[p] != 0)) (*cover_diff)++;
        if (f->a[p] == 0 || z->a[p] == 0) continue;
        (*covered)++;
        if (f->z[p] > z->z[p] * (1 + TIE_SAME_SURFACE_REL)) (*wrong)++;
        if (nearest) assert_true(f->z[p] >= z->z[p] * (1 - 1e-5)); /* the z-buffer holds the nearest */
    }
}

/* Several magnifications up to ~2x: source at 45..60 degrees, LDI at 0, outputs near 0 (and
 * closer). Footprints: zero interior holes, no growth beyond 1 px; points: holes. */
static void test_magnified_square(void **state)
{
    (void)state;
    ldir_err e = {0};
    const double src_az[] = {45, 55, 60};
    const double out_az[] = {0, -4, 3};
    const double out_r[] = {3.0, 2.8, 3.1};
    int point_holes_total = 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            square_case t;
            square_case_init(&t, 0.0, src_az[a], out_r[b], 0.05, out_az[b]);
            int hp, ip, gp, hr, ir, gr, gp2, gr2;
            assert_int_equal(warp_frame_recon(&t.L, &t.oc, RECON_POINTS, &t.f, &e), 0);
            count_holes(&t.truth, &t.f, &hp, &ip, &gp, &gp2);
            assert_int_equal(warp_frame_recon(&t.L, &t.oc, RECON_FOOT, &t.f, &e), 0);
            count_holes(&t.truth, &t.f, &hr, &ir, &gr, &gr2);
            printf("magnified square: source %g deg, out az %g r %g: interior %d px, holes points %d, foot %d; "
                   "grown >1px: points %d, foot %d; >2px: foot %d\n", src_az[a], out_az[b], out_r[b], ir, hp, hr, gp, gr, gr2);
            assert_true(ir > 1000);
            assert_int_equal(hr, 0);
            assert_int_equal(gr2, 0);
            point_holes_total += hp;
            if (src_az[a] >= 55) assert_true(hp > 0); /* the point warp cracks at >= 1.7x */
            square_case_free(&t);
        }
    assert_true(point_holes_total > 100);
}

/* A silhouette does not grow (issue 4/5: footprints at a surface's edge): the 2x magnification of
 * test_ldi's test_footprint_cells (a frontal plane, source columns 10..29 valid, LDI principal point
 * a quarter pixel off) warped to the LDI camera itself. The plane covers LDI x in [20.25, 60.25),
 * so exactly the pixels 20..59 (centres 20.5 .. 59.5) of every row must be covered, with no hole
 * inside and nothing at 19 or 60 (a box centred on its LDI pixel and rounded up to whole pixels
 * covered pixel 60); RECON_BLEND covers the same pixels. */
static void test_silhouette_not_grown(void **state)
{
    (void)state;
    ldir_err e = {0};
    enum { LW = SYNTH_QLW };
    cam lc;
    ldi L = {0};
    synth_quarter_ldi(&L, &lc);
    warp_out f;
    assert_int_equal(warp_out_init(&f, LW, LW, &e), 0);
    for (int mode = RECON_FOOT; mode <= RECON_BLEND; mode++) {
        assert_int_equal(warp_frame_recon(&L, &lc, mode, &f, &e), 0);
        for (int y = 0; y < LW; y++)
            for (int x = 0; x < LW; x++) {
                int in = x >= 20 && x < 60;
                assert_int_equal(f.a[(size_t)y * LW + (size_t)x] != 0, in);
            }
    }
    assert_int_equal(recon_zref_frame(&L, &lc, &f, &e), 0);
    for (int x = 0; x < LW; x++) assert_int_equal(f.a[(size_t)(LW / 2) * LW + (size_t)x] != 0, x >= 20 && x < 60);
    warp_out_free(&f);
    ldi_free(&L);
}

/* Footprints cover a superset of the point warp (the containing pixel is always written), and
 * the frame holds only finite values. */
static void test_superset_of_points(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc, oc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&oc, 2.5, 0.2, 8.0, 50, W, H, &e), 0);
    ldi L = {0};
    square_ldi(&L, 50, &lc);
    warp_out fp, fr;
    assert_int_equal(warp_out_init(&fp, W, H, &e), 0);
    assert_int_equal(warp_out_init(&fr, W, H, &e), 0);
    assert_int_equal(warp_frame_recon(&L, &oc, RECON_POINTS, &fp, &e), 0);
    assert_int_equal(warp_frame_recon(&L, &oc, RECON_FOOT, &fr, &e), 0);
    for (size_t p = 0; p < (size_t)W * H; p++) {
        if (fp.a[p] != 0) assert_true(fr.a[p] != 0);
        assert_true(isfinite(fr.z[p]) && isfinite(fr.rgb[3 * p]));
        if (fr.a[p] != 0) assert_true(fr.src[p] < L.n && fr.z[p] > 0);
    }
    warp_out_free(&fp);
    warp_out_free(&fr);
    ldi_free(&L);
}

/* Random sphere scenes and random nearby cameras: McMillan-ordered footprints against the same
 * footprints z-buffered. Coverage is order independent and must agree (up to boxes whose edge
 * falls on a pixel centre within the incremental warp's rounding); winners may differ only by
 * same-surface ties, and rarely by a silhouette tie. */
static void test_agrees_with_zbuffer(void **state)
{
    (void)state;
    ldir_err e = {0};
    size_t covered = 0, wrong = 0, cover_diff = 0;
    for (int trial = 0; trial < 6; trial++) {
        dimg d[2];
        ldi L = {0};
        cam oc;
        warp_out f, z;
        random_trial(d, &L, &oc, &f, &z);
        assert_int_equal(warp_frame_recon(&L, &oc, RECON_FOOT, &f, &e), 0);
        assert_int_equal(recon_zref_frame(&L, &oc, &z, &e), 0);
        compare_zref(&f, &z, 1, &cover_diff, &covered, &wrong);
        warp_out_free(&f);
        warp_out_free(&z);
        ldi_free(&L);
        dimg_free(&d[0]);
        dimg_free(&d[1]);
    }
    printf("recon vs z-buffered recon: %zu covered px, %zu farther surface (%.3f%%), %zu coverage differences\n",
           covered, wrong, 100.0 * wrong / covered, cover_diff);
    assert_true(covered > 10000);
    assert_true(cover_diff <= covered / 2000);
    assert_true(wrong <= MAX_WRONG_SURFACE_FRAC * covered);
}

/* Footprint boxes: an identity warp of a frontal square gives 1x1 boxes; magnifying by moving
 * closer grows them (about the ratio of distances); boxes never exceed RECON_MAX_FOOT. */
static void test_footprint_boxes(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc, near;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&near, 1.8, 0.0, 0.0, 40, W, H, &e), 0); /* 3 / 1.8 = 1.67x */
    ldi L = {0};
    square_ldi(&L, 0, &lc);
    assert_true(L.n > 1000);
    size_t ones = 0, n2 = 0, wide = 0;
    for (uint32_t k = 0; k < L.n; k++) {
        long b[4];
        assert_int_equal(recon_footprint(&L, &lc, k, b, &e), 0);
        if (b[1] - b[0] == 1 && b[3] - b[2] == 1) ones++;
        assert_int_equal(recon_footprint(&L, &near, k, b, &e), 0);
        assert_true(b[1] - b[0] <= RECON_MAX_FOOT && b[3] - b[2] <= RECON_MAX_FOOT);
        assert_true(b[1] > b[0] && b[3] > b[2]);
        n2++;
        if (b[1] - b[0] >= 2 || b[3] - b[2] >= 2) wide++;
    }
    assert_int_equal(ones, L.n); /* 1:1: every sample is a point */
    assert_true(wide > n2 / 2);   /* 1.67x: most footprints span two pixels on some axis */
    ldi_free(&L);
}

/* ---- RECON_BLEND ---- */

/* The ramp: colour = affine in the world point on the square (plane z = 0), so the analytic value
 * of any output pixel is known exactly. `flat` gives a constant colour instead. */
static double kink_x; /* plane_colour's kink (flat = 2) */
static void plane_colour(v3 p, int flat, float c[3])
{
    if (flat == 2) { /* a kink: red falls to 0.1 at x = kink_x and rises again */
        c[0] = (float)(0.1 + 0.8 * fabs(p.x - kink_x) / SQ);
        c[1] = (float)(0.5 + 0.4 * p.y / SQ);
        c[2] = 0.5f;
        return;
    }
    if (flat) {
        c[0] = 0.25f, c[1] = 0.5f, c[2] = 0.75f;
        return;
    }
    c[0] = (float)(0.5 + 0.4 * p.x / SQ);
    c[1] = (float)(0.5 + 0.4 * p.y / SQ);
    c[2] = (float)(0.5 + 0.2 * (p.x - p.y) / SQ);
}

/* The world point of pixel (i, j) of c on the square, 0 if it misses. */
static int plane_point(const cam *c, int i, int j, v3 *p)
{
    v3 o = cam_center(c), dir = cam_ray_dir(c, i + 0.5, j + 0.5);
    if (fabs(dir.z) < 1e-12) return 0;
    double t = -o.z / dir.z;
    *p = v3_add(o, v3_scale(dir, t));
    return t > 0 && fabs(p->x) < SQ && fabs(p->y) < SQ;
}

/* The square seen from turntable azimuth src_az, coloured by plane_colour, in an LDI at lc built
 * with o (NULL: the defaults). */
static void plane_ldi_opts(ldi *L, double src_az, const cam *lc, int flat, const ldi_opts *o)
{
    dimg d;
    square_view(&d, src_az);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            size_t q = (size_t)j * W + i;
            v3 p;
            if (d.valid[q] && plane_point(&d.c, i, j, &p)) plane_colour(p, flat, d.rgb + 3 * q);
        }
    ldir_err e = {0};
    ldi_view v = {.c = &d.c, .rgb = d.rgb, .depth = d.depth, .valid = d.valid};
    assert_int_equal(ldi_build(L, lc, &v, 1, o, &e), 0);
    dimg_free(&d);
}

static void plane_ldi(ldi *L, double src_az, const cam *lc, int flat)
{
    plane_ldi_opts(L, src_az, lc, flat, NULL);
}

/* Every pixel of a RECON_BLEND frame is finite, a is 0 or 1, and covered pixels name a sample and
 * have a positive depth (a zero weight sum on a covered pixel would show as NaN here). */
static void check_blend_frame(const warp_out *f, const ldi *L)
{
    for (size_t p = 0; p < (size_t)f->w * f->h; p++) {
        assert_true(isfinite(f->rgb[3 * p]) && isfinite(f->rgb[3 * p + 1]) && isfinite(f->rgb[3 * p + 2]));
        assert_true(isfinite(f->z[p]));
        assert_true(f->a[p] == 0 || f->a[p] == 1);
        if (f->a[p] != 0) assert_true(f->src[p] < L->n && f->z[p] > 0);
        else assert_true(f->src[p] == WARP_NONE && f->z[p] == 0);
    }
}

/* A value and the same value multiplied and divided by a weight in float: a few ulps apart. */
#define SAME_FLOAT_REL 1e-6f

/* Unmagnified warps (the LDI camera itself, and 1-3 degrees and 2 % nearer away): a pixel that
 * exactly one footprint box covers (boxes from recon_footprint) is RECON_FOOT's pixel: same src,
 * same colour and depth (up to float rounding of w c / w). Pixels no box covers are holes in both. Pixels several boxes cover are
 * averaged (the documented difference), and are few. */
static void test_blend_unmagnified_equals_foot(void **state)
{
    (void)state;
    ldir_err e = {0};
    const double out_az[] = {0, 2, -3}, out_r[] = {3.0, 3.0, 2.94};
    cam lc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    ldi L = {0};
    square_ldi(&L, 0, &lc);
    unsigned char *cnt = malloc((size_t)W * H);
    assert_non_null(cnt);
    warp_out ff, fb;
    assert_int_equal(warp_out_init(&ff, W, H, &e), 0);
    assert_int_equal(warp_out_init(&fb, W, H, &e), 0);
    for (int t = 0; t < 3; t++) {
        cam oc;
        assert_int_equal(cam_turntable(&oc, out_r[t], 0.0, out_az[t], 40, W, H, &e), 0);
        memset(cnt, 0, (size_t)W * H);
        for (uint32_t k = 0; k < L.n; k++) {
            long b[4];
            assert_int_equal(recon_footprint(&L, &oc, k, b, &e), 0);
            for (long j = b[2] < 0 ? 0 : b[2]; j < b[3] && j < H; j++)
                for (long i = b[0] < 0 ? 0 : b[0]; i < b[1] && i < W; i++)
                    if (cnt[j * W + i] < 255) cnt[j * W + i]++;
        }
        assert_int_equal(warp_frame_recon(&L, &oc, RECON_FOOT, &ff, &e), 0);
        assert_int_equal(warp_frame_recon(&L, &oc, RECON_BLEND, &fb, &e), 0);
        check_blend_frame(&fb, &L);
        size_t one = 0, multi = 0, multi_diff = 0;
        for (size_t p = 0; p < (size_t)W * H; p++) {
            if (cnt[p] == 0) {
                assert_true(ff.a[p] == 0 && fb.a[p] == 0);
            } else if (cnt[p] == 1) {
                one++;
                assert_true(fb.a[p] == 1 && ff.a[p] == 1);
                assert_int_equal(fb.src[p], ff.src[p]);
                for (int ch = 0; ch < 3; ch++) /* w c / w: one float rounding from c */
                    assert_true(fabsf(fb.rgb[3 * p + ch] - ff.rgb[3 * p + ch]) <= SAME_FLOAT_REL * ff.rgb[3 * p + ch]);
                assert_true(fabsf(fb.z[p] - ff.z[p]) <= SAME_FLOAT_REL * ff.z[p]);
            } else {
                multi++;
                assert_true(fb.a[p] == 1 && ff.a[p] == 1);
                multi_diff += fb.rgb[3 * p + 1] != ff.rgb[3 * p + 1];
            }
        }
        printf("blend vs foot, unmagnified (az %g, r %g): %zu px one box (equal), %zu px several boxes "
               "(%zu of them differ)\n", out_az[t], out_r[t], one, multi, multi_diff);
        assert_true(one > 5000);
        if (t == 0) assert_int_equal(multi, 0); /* the identity warp: every box is one pixel */
        assert_true(multi < one / 10);
    }
    warp_out_free(&ff);
    warp_out_free(&fb);
    free(cnt);
    ldi_free(&L);
}

/* Magnified plane cases: LDI frontal at 3 m, source frontal or grazing, output nearer (2x, 1.7x). */
typedef struct mag_case {
    double src_az, out_r, out_az;
} mag_case;
static const mag_case MAG[] = {{0, 1.5, 0}, {0, 1.5, 4}, {0, 1.75, -3}, {50, 1.5, 0}, {50, 2.0, 3}};
enum { NMAG = sizeof MAG / sizeof MAG[0] };

/* MAG[t]'s cameras (LDI camera frontal at 3 m; *oc the output) and its plane_ldi L (flat colour
 * or the ramp). */
static void mag_setup(int t, int flat, cam *oc, ldi *L)
{
    ldir_err e = {0};
    cam lc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(oc, MAG[t].out_r, 0.0, MAG[t].out_az, 40, W, H, &e), 0);
    plane_ldi(L, MAG[t].src_az, &lc, flat);
}

/* Interior of the square in the output (3x3 neighbourhood all on the square). */
static int plane_interior(const cam *oc, int i, int j)
{
    for (int dj = -1; dj <= 1; dj++)
        for (int di = -1; di <= 1; di++) {
            v3 p;
            int x = i + di, y = j + dj;
            if (x < 0 || y < 0 || x >= oc->w || y >= oc->h || !plane_point(oc, x, y, &p)) return 0;
        }
    return 1;
}

/* A constant colour stays that colour under blending (normalised weights), with no holes inside. */
static void test_blend_constant_plane(void **state)
{
    (void)state;
    ldir_err e = {0};
    recon_buf b = {0}; /* one scratch for every frame, as a renderer would */
    for (int t = 0; t < NMAG; t++) {
        cam oc;
        ldi L = {0};
        mag_setup(t, 1, &oc, &L);
        warp_out f;
        assert_int_equal(warp_out_init(&f, W, H, &e), 0);
        assert_int_equal(warp_frame_recon_buf(&L, &oc, RECON_BLEND, &f, &b, &e), 0);
        check_blend_frame(&f, &L);
        float c[3];
        plane_colour(v3_make(0, 0, 0), 1, c);
        int interior = 0, holes = 0;
        for (int j = 0; j < H; j++)
            for (int i = 0; i < W; i++) {
                size_t p = (size_t)j * W + i;
                if (plane_interior(&oc, i, j)) {
                    interior++;
                    holes += f.a[p] == 0;
                }
                if (f.a[p] == 0) continue;
                for (int ch = 0; ch < 3; ch++) assert_true(fabsf(f.rgb[3 * p + ch] - c[ch]) <= 1e-5f);
                /* the blended depth is the plane's (within the LDI's lateral resampling) */
                v3 q;
                if (plane_point(&oc, i, j, &q)) {
                    double u, v, z = cam_project(&oc, q, &u, &v);
                    assert_true(fabs(f.z[p] - z) <= 0.01 * z);
                }
            }
        printf("blend, constant plane: source %g deg, out r %g az %g: %d interior px, %d holes\n", MAG[t].src_az,
               MAG[t].out_r, MAG[t].out_az, interior, holes);
        assert_true(interior > 5000);
        assert_int_equal(holes, 0);
        warp_out_free(&f);
        ldi_free(&L);
    }
    recon_buf_free(&b);
}

/* Two frames of the ramp from oc: La with reconstruction ma and Lb with mb (Lb's must be
 * RECON_BLEND: checked). RMS of each against the analytic ramp over the interior pixels both cover
 * (*n of them), the largest colour difference between the two there, and whether their coverage
 * is the same everywhere. */
typedef struct ramp_pair {
    double ra, rb, dmax;
    size_t n;
    int same_cover;
} ramp_pair;

static ramp_pair ramp_frames(const ldi *La, int ma, const ldi *Lb, int mb, const cam *oc)
{
    ldir_err e = {0};
    warp_out fa, fb;
    assert_int_equal(warp_out_init(&fa, W, H, &e), 0);
    assert_int_equal(warp_out_init(&fb, W, H, &e), 0);
    assert_int_equal(warp_frame_recon(La, oc, ma, &fa, &e), 0);
    assert_int_equal(warp_frame_recon(Lb, oc, mb, &fb, &e), 0);
    check_blend_frame(&fb, Lb);
    ramp_pair r = {.same_cover = 1};
    double sa = 0, sb = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            size_t p = (size_t)j * W + i;
            r.same_cover &= fa.a[p] == fb.a[p];
            v3 q;
            if (!plane_interior(oc, i, j) || !plane_point(oc, i, j, &q) || fa.a[p] == 0 || fb.a[p] == 0) continue;
            float c[3];
            plane_colour(q, 0, c);
            for (int ch = 0; ch < 3; ch++) {
                double da = fa.rgb[3 * p + ch] - c[ch], db = fb.rgb[3 * p + ch] - c[ch];
                sa += da * da;
                sb += db * db;
                r.dmax = fmax(r.dmax, fabs(fb.rgb[3 * p + ch] - fa.rgb[3 * p + ch]));
            }
            r.n++;
        }
    r.ra = r.n ? sqrt(sa / (3.0 * r.n)) : 0;
    r.rb = r.n ? sqrt(sb / (3.0 * r.n)) : 0;
    warp_out_free(&fa);
    warp_out_free(&fb);
    return r;
}

/* The blocks RECON_FOOT draws on a magnified ramp are steps; blending interpolates between the
 * samples. RMS against the analytic ramp, over interior pixels both cover: blend at most
 * BLEND_RAMP_RATIO of foot's. Foot's step error is the ramp's slope times an offset uniform in
 * +-1 px at 2x; a bilinear interpolation of samples 2 px apart is exact on an affine ramp up to
 * perspective's curvature. The grazing source (50 degrees) adds an error both share: ldi_build
 * moves each sample up to half an LDI pixel (1 output px at 2x) to the LDI pixel's centre ray, and
 * its footprints are whole LDI pixels wider than the sample spacing; so the margin is set by it. */
#define BLEND_RAMP_RATIO 0.65
static void test_blend_ramp(void **state)
{
    (void)state;
    for (int t = 0; t < NMAG; t++) {
        cam oc;
        ldi L = {0};
        mag_setup(t, 0, &oc, &L);
        ramp_pair r = ramp_frames(&L, RECON_FOOT, &L, RECON_BLEND, &oc);
        printf("blend, ramp: source %g deg, out r %g az %g: %zu px, RMS foot %.5f, blend %.5f (%.2f)\n",
               MAG[t].src_az, MAG[t].out_r, MAG[t].out_az, r.n, r.ra, r.rb, r.rb / r.ra);
        assert_true(r.n > 5000);
        assert_true(r.rb <= BLEND_RAMP_RATIO * r.ra);
        ldi_free(&L);
    }
}

/* Occlusion through McMillan's order: random sphere scenes (as test_agrees_with_zbuffer) and a
 * sphere in front of a magnified square. Coverage is the z-buffered footprints' (same boxes), and a
 * farther surface than the z-buffer's shows on at most MAX_WRONG_SURFACE_FRAC of covered pixels. */
static void test_blend_occlusion(void **state)
{
    (void)state;
    ldir_err e = {0};
    size_t covered = 0, wrong = 0, cover_diff = 0, front_z = 0, front_b = 0;
    for (int trial = 0; trial < 7; trial++) {
        scene S;
        if (trial < 6) {
            random_spheres(&S);
        } else { /* a sphere 0.6 m before the square, both magnified ~1.7x */
            S = (scene){.square = 1, .nsph = 1};
            S.c[0] = v3_make(0.1, 0.05, 0.6);
            S.r[0] = 0.25;
        }
        double az0 = trial < 6 ? rnd_range(0, 360) : 0;
        dimg d[2];
        ldi L = {0};
        two_view_ldi(&S, az0, d, &L);
        cam oc;
        if (trial < 6)
            random_out_cam(&oc, az0);
        else
            assert_int_equal(cam_turntable(&oc, 1.8, 0.1, 2.0, 45, 80, 64, &e), 0);
        warp_out f, z;
        assert_int_equal(warp_out_init(&f, 80, 64, &e), 0);
        assert_int_equal(warp_out_init(&z, 80, 64, &e), 0);
        assert_int_equal(warp_frame_recon(&L, &oc, RECON_BLEND, &f, &e), 0);
        assert_int_equal(recon_zref_frame(&L, &oc, &z, &e), 0);
        check_blend_frame(&f, &L);
        compare_zref(&f, &z, 0, &cover_diff, &covered, &wrong);
        for (size_t p = 0; p < 80 * 64 && trial == 6; p++) {
            if (f.a[p] == 0 || z.a[p] == 0) continue;
            /* the sphere's pixels: nearer than 2.6 m, the square is at ~1.8 m + */
            int zs = z.z[p] < 0.8 * 1.8, bs = f.z[p] < 0.8 * 1.8;
            front_z += zs;
            front_b += zs && bs;
        }
        warp_out_free(&f);
        warp_out_free(&z);
        ldi_free(&L);
        dimg_free(&d[0]);
        dimg_free(&d[1]);
    }
    printf("blend vs z-buffered recon: %zu covered px, %zu farther surface (%.3f%%), %zu coverage differences; "
           "sphere before square: %zu of %zu sphere px kept\n",
           covered, wrong, 100.0 * wrong / covered, cover_diff, front_b, front_z);
    assert_true(covered > 10000);
    assert_true(cover_diff <= covered / 2000);
    assert_true(wrong <= MAX_WRONG_SURFACE_FRAC * covered);
    assert_true(front_z > 300);
    assert_true(front_b >= front_z - front_z / 50); /* the near sphere hides the square */
}

/* The weight: 1 at the centre, strictly positive over the footprint box and the containing pixel
 * (|d| <= max(h, 1/2)), falling off with distance, 0 at the tent's rim. */
/* RECON_BLEND's row spans (recon.h): b.span bounds each row's covered pixels exactly (first
 * covered, one past the last) with holes everywhere else, and the frame does not depend on what f
 * or b held before (the resolve visits only the spans and clears the rest of each row as runs). */
static void test_blend_spans(void **state)
{
    (void)state;
    ldir_err e = {0};
    rng_state = 0x5EED5EEDull;
    recon_buf b = {0};
    size_t nonempty = 0, rows_with_gap = 0;
    for (int t = 0; t < 6; t++) {
        dimg d[2];
        ldi L = {0};
        cam oc;
        warp_out f, g;
        random_trial(d, &L, &oc, &f, &g);
        size_t np = 80 * 64;
        for (size_t p = 0; p < np; p++) { /* a stale frame that looks covered everywhere */
            f.rgb[3 * p] = f.rgb[3 * p + 1] = f.rgb[3 * p + 2] = 0.3f;
            f.a[p] = 1;
            f.z[p] = 5;
            f.src[p] = 7;
        }
        /* g: fresh scratch; f: the scratch of the previous scene's frame */
        assert_int_equal(warp_frame_recon(&L, &oc, RECON_BLEND, &g, &e), 0);
        assert_int_equal(warp_frame_recon_buf(&L, &oc, RECON_BLEND, &f, &b, &e), 0);
        assert_memory_equal(f.rgb, g.rgb, 3 * np * sizeof(float));
        assert_memory_equal(f.a, g.a, np * sizeof(float));
        assert_memory_equal(f.z, g.z, np * sizeof(float));
        assert_memory_equal(f.src, g.src, np * sizeof(uint32_t));
        assert_int_equal(b.span_h, 64);
        for (int j = 0; j < 64; j++) {
            int lo = b.span[2 * j], hi = b.span[2 * j + 1];
            assert_true(lo >= 0 && lo <= hi && hi <= 80);
            if (lo == hi) assert_int_equal(lo, 0);
            else {
                nonempty++;
                assert_true(f.a[(size_t)j * 80 + (size_t)lo] == 1 && f.a[(size_t)j * 80 + (size_t)hi - 1] == 1);
            }
            int gap = 0;
            for (int i = 0; i < 80; i++) {
                size_t p = (size_t)j * 80 + (size_t)i;
                if (i >= lo && i < hi) {
                    gap |= f.a[p] == 0;
                    continue;
                }
                assert_true(f.a[p] == 0 && f.z[p] == 0 && f.src[p] == WARP_NONE);
                assert_true(f.rgb[3 * p] == 0 && f.rgb[3 * p + 1] == 0 && f.rgb[3 * p + 2] == 0);
            }
            rows_with_gap += gap;
        }
        /* another mode leaves no description behind */
        assert_int_equal(warp_frame_recon_buf(&L, &oc, RECON_FOOT, &g, &b, &e), 0);
        assert_int_equal(b.span_h, 0);
        warp_out_free(&f);
        warp_out_free(&g);
        ldi_free(&L);
        dimg_free(&d[0]);
        dimg_free(&d[1]);
    }
    recon_buf_free(&b);
    assert_true(nonempty > 100 && rows_with_gap > 10); /* spheres apart: holes inside the spans */
}

static void test_blend_weight(void **state)
{
    (void)state;
    const double hs[] = {RECON_PAD, 0.3, 0.52, RECON_BLEND_MAG_HALF, 0.76, 1.02, 1.5, 0.5 * RECON_MAX_FOOT};
    for (size_t a = 0; a < sizeof hs / sizeof hs[0]; a++)
        for (size_t b = 0; b < sizeof hs / sizeof hs[0]; b++) {
            double hu = hs[a], hv = hs[b];
            assert_true(fabs(recon_blend_weight(0, 0, hu, hv) - 1) < 1e-15);
            double mu = hu > 0.5 ? hu : 0.5, mv = hv > 0.5 ? hv : 0.5;
            double prev = 2;
            for (int s = 0; s <= 20; s++) {
                double du = mu * s / 20, dv = mv * s / 20;
                double w = recon_blend_weight(du, dv, hu, hv);
                assert_true(w > 0 && w < prev);
                assert_true(recon_blend_weight(-du, dv, hu, hv) == w && recon_blend_weight(du, -dv, hu, hv) == w);
                prev = w;
            }
            /* the rim: the tent's radius on a magnified axis reaches the neighbour's centre */
            double ru = hu > RECON_BLEND_MAG_HALF ? RECON_BLEND_SPREAD * hu : hu + 0.5;
            assert_true(fabs(recon_blend_weight(ru, 0, hu, hv)) < 1e-12);
        }
}

static void test_errors(void **state)
{
    (void)state;
    ldir_err e = {0};
    int m = -1;
    assert_int_equal(recon_mode_parse("points", &m, &e), 0);
    assert_int_equal(m, RECON_POINTS);
    assert_int_equal(recon_mode_parse("foot", &m, &e), 0);
    assert_int_equal(m, RECON_FOOT);
    assert_int_equal(recon_mode_parse("holefill", &m, &e), LDIR_EUSAGE);
    assert_non_null(strstr(e.msg, "holefill"));
    assert_string_equal(recon_mode_name(RECON_FOOT), "foot");
    assert_int_equal(recon_mode_parse("blend", &m, &e), 0);
    assert_int_equal(m, RECON_BLEND);
    assert_string_equal(recon_mode_name(RECON_BLEND), "blend");
    assert_string_equal(recon_mode_name(RECON_NMODES), "?");
    assert_int_equal(recon_mode_parse("holefill", &m, &e), LDIR_EUSAGE);
    assert_non_null(strstr(e.msg, "blend"));
    cam lc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, 16, 12, &e), 0);
    ldi L = {0};
    warp_out f;
    assert_int_equal(warp_out_init(&f, 16, 12, &e), 0);
    assert_int_equal(warp_frame_recon(&L, &lc, RECON_FOOT, &f, &e), LDIR_EUSAGE); /* not built */
    assert_int_equal(ldi_build(&L, &lc, NULL, 0, NULL, &e), 0);
    assert_int_equal(warp_frame_recon(&L, &lc, 7, &f, &e), LDIR_EUSAGE);
    assert_int_equal(warp_frame_recon(&L, &lc, RECON_FOOT, &f, &e), 0); /* empty LDI: all holes */
    for (int p = 0; p < 16 * 12; p++) assert_true(f.a[p] == 0 && f.src[p] == WARP_NONE);
    assert_int_equal(warp_frame_recon_buf(&L, &lc, RECON_BLEND, &f, NULL, &e), LDIR_EUSAGE);
    assert_non_null(strstr(e.msg, "scratch"));
    assert_int_equal(warp_frame_recon(&L, &lc, RECON_BLEND, &f, &e), 0);
    for (int p = 0; p < 16 * 12; p++) assert_true(f.a[p] == 0 && f.src[p] == WARP_NONE && f.z[p] == 0);
    /* each of RECON_BLEND's three scratch arrays failing: ENOMEM, the buffer empty, no spans */
    for (long n = 1; n <= 3; n++) {
        recon_buf b = {0};
        alloc_fail_at(n);
        assert_int_equal(warp_frame_recon_buf(&L, &lc, RECON_BLEND, &f, &b, &e), LDIR_ENOMEM);
        alloc_fail_at(0);
        assert_true(b.wmax == NULL && b.cov == NULL && b.span == NULL && b.cap == 0 && b.span_h == 0);
        recon_buf_free(&b);
    }
    warp_out g;
    assert_int_equal(warp_out_init(&g, 8, 8, &e), 0);
    assert_int_equal(recon_zref_frame(&L, &lc, &g, &e), LDIR_EUSAGE); /* wrong size */
    /* one buffer for frames of other shapes: it only grows (16 x 12, then 8 x 8 fits) */
    recon_buf b = {0};
    assert_int_equal(warp_frame_recon_buf(&L, &lc, RECON_BLEND, &f, &b, &e), 0);
    size_t cap = b.cap, rows = b.cap_rows;
    cam sc;
    assert_int_equal(cam_turntable(&sc, 3.0, 0.0, 0.0, 40, 8, 8, &e), 0);
    assert_int_equal(warp_frame_recon_buf(&L, &sc, RECON_BLEND, &g, &b, &e), 0);
    assert_true(b.cap == cap && b.cap_rows == rows && b.span_h == 8);
    cam tc; /* 4 x 20: fewer pixels, more rows */
    assert_int_equal(cam_turntable(&tc, 3.0, 0.0, 0.0, 40, 4, 20, &e), 0);
    warp_out t;
    assert_int_equal(warp_out_init(&t, 4, 20, &e), 0);
    assert_int_equal(warp_frame_recon_buf(&L, &tc, RECON_BLEND, &t, &b, &e), 0);
    assert_true(b.cap >= cap && b.cap_rows >= 20 && b.span_h == 20);
    for (int p = 0; p < 4 * 20; p++) assert_true(t.a[p] == 0 && t.src[p] == WARP_NONE);
    warp_out_free(&t);
    recon_buf_free(&b);
    warp_out_free(&g);
    warp_out_free(&f);
    ldi_free(&L);
}

/* The colour step (recon.h; ldi.h "Colour gradients"): the ramp in an LDI whose samples sit exactly
 * on their pixel centres (source camera = LDI camera), reused from cameras a fraction of a degree to
 * a few degrees away (a reuse frame: the samples land off the output pixel centres). RMS against
 * the analytic ramp over interior pixels: with the step at most CG_RAMP_RATIO of blend without it
 * (which copies each sample's colour to the pixel it lands in: an error of the slope times up to
 * half a pixel); at the LDI camera itself (a key frame) the two frames agree to float rounding. */
#define CG_RAMP_RATIO 0.35
static void test_blend_color_step(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    ldi L0 = {0}, L1 = {0};
    ldi_opts o = {.color_grad = 1};
    plane_ldi_opts(&L0, 0.0, &lc, 0, NULL);
    plane_ldi_opts(&L1, 0.0, &lc, 0, &o);
    assert_null(L0.cgrad);
    assert_non_null(L1.cgrad);
    static const double OUT[][3] = {{3.0, 0.0, 0.0}, {3.0, 0.0, 0.4}, {3.0, 0.05, 1.3}, {2.9, 0.0, -2.0}, {3.1, -0.03, 3.0}};
    for (size_t t = 0; t < sizeof OUT / sizeof OUT[0]; t++) {
        cam oc;
        assert_int_equal(cam_turntable(&oc, OUT[t][0], OUT[t][1], OUT[t][2], 40, W, H, &e), 0);
        ramp_pair r = ramp_frames(&L0, RECON_BLEND, &L1, RECON_BLEND, &oc);
        printf("colour step, ramp: out r %g h %g az %g: %zu px, RMS blend %.2e, with the step %.2e\n", OUT[t][0],
               OUT[t][1], OUT[t][2], r.n, r.ra, r.rb);
        assert_true(r.same_cover); /* the step changes colours only */
        assert_true(r.n > 5000);
        if (t == 0) {
            assert_true(r.dmax <= 1e-5); /* the key frame: the step is (almost) zero */
        } else {
            assert_true(r.rb <= CG_RAMP_RATIO * r.ra);
        }
    }
    ldi_free(&L0);
    ldi_free(&L1);
}

/* The colour step across a kink (ldi.h "Colour gradients": the difference toward the neighbour on
 * the side of the step): red is |x - x_k| on the square, with x_k on the ray of LDI pixel centre
 * 60.5 (a sample sits on the kink), the LDI samples on their centres (source = LDI camera), frames
 * from cameras moved a fraction of a pixel along the square. Every LDI interval then holds an
 * affine colour and the step, the linear interpolation between the two samples round the pixel
 * centre, is exact up to float rounding. A central difference is 0 at the kink's sample and is off
 * there by the slope times the offset (0.3-0.7 of the slope per pixel for these shifts). */
static void test_blend_color_step_kink(void **state)
{
    (void)state;
    ldir_err e = {0};
    cam lc;
    assert_int_equal(cam_turntable(&lc, 3.0, 0.0, 0.0, 40, W, H, &e), 0);
    ldi L = {0};
    ldi_opts o = {.color_grad = 1};
    const double px = 2.0 * 3.0 * tan(DEG2RAD(20.0)) / W; /* a pixel at the square, in metres */
    kink_x = 0.5 * px; /* lc's principal point is at x = W / 2: pixel centre W / 2 + 1/2 */
    dimg d;
    square_view(&d, 0.0);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            size_t q = (size_t)j * W + i;
            v3 p;
            if (d.valid[q] && plane_point(&d.c, i, j, &p)) plane_colour(p, 2, d.rgb + 3 * q);
        }
    ldi_view v = {.c = &d.c, .rgb = d.rgb, .depth = d.depth, .valid = d.valid};
    assert_int_equal(ldi_build(&L, &lc, &v, 1, &o, &e), 0);
    double slope = 0; /* red's change between neighbouring LDI samples of one row */
    for (int y = 0; y < L.h; y++)
        for (int x = 0; x + 1 < L.w; x++) {
            size_t p = (size_t)y * L.w + x;
            if (L.off[p + 1] > L.off[p] && L.off[p + 2] > L.off[p + 1])
                slope = fmax(slope, fabs(L.rgb[3 * L.off[p + 1]] - L.rgb[3 * L.off[p]]));
        }
    assert_true(slope > 0.005);
    /* the output camera moved parallel to the square by a fraction of a pixel's footprint there
     * (lc is a turntable camera at azimuth 0: at (0, 0, 3) looking at the origin), so every pixel
     * centre lands that far from the LDI's, the kink's neighbourhood included */
    static const double SHIFT[] = {0.3, -0.45, 0.7};
    for (size_t t = 0; t < sizeof SHIFT / sizeof SHIFT[0]; t++) {
        cam oc;
        const double dx = SHIFT[t] * px;
        assert_int_equal(cam_look_at(&oc, v3_make(dx, 0, 3), v3_make(dx, 0, 0), 40, W, H, &e), 0);
        warp_out f;
        assert_int_equal(warp_out_init(&f, W, H, &e), 0);
        assert_int_equal(warp_frame_recon(&L, &oc, RECON_BLEND, &f, &e), 0);
        double worst = 0;
        size_t n = 0;
        for (int j = 0; j < H; j++)
            for (int i = 0; i < W; i++) {
                size_t p = (size_t)j * W + i;
                v3 q;
                if (!plane_interior(&oc, i, j) || !plane_point(&oc, i, j, &q) || f.a[p] == 0) continue;
                float c[3];
                plane_colour(q, 2, c);
                worst = fmax(worst, fabs(f.rgb[3 * p] - c[0]));
                n++;
            }
        printf("colour step, kink: shift %g px: %zu px, worst red %.2e, LDI slope %.2e per pixel\n", SHIFT[t], n,
               worst, slope);
        assert_true(n > 5000);
        assert_true(worst <= 0.02 * slope);
        warp_out_free(&f);
    }
    dimg_free(&d);
    ldi_free(&L);
    kink_x = 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_magnified_square),
        cmocka_unit_test(test_silhouette_not_grown),
        cmocka_unit_test(test_superset_of_points),
        cmocka_unit_test(test_agrees_with_zbuffer),
        cmocka_unit_test(test_footprint_boxes),
        cmocka_unit_test(test_blend_unmagnified_equals_foot),
        cmocka_unit_test(test_blend_constant_plane),
        cmocka_unit_test(test_blend_ramp),
        cmocka_unit_test(test_blend_color_step),
        cmocka_unit_test(test_blend_color_step_kink),
        cmocka_unit_test(test_blend_occlusion),
        cmocka_unit_test(test_blend_spans),
        cmocka_unit_test(test_blend_weight),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
