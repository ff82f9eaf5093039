/* test_warp.c: the incremental warp in McMillan's order (render/warp.h) against the z-buffered full
 * re-projection (render/zref.h), on ray-cast sphere scenes and tiny analytic layer cases.
 * LDIR_BENCH=1 also runs the samples-per-second benchmark (docs/render.md). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/camera.h"
#include "render/ldi.h"
#include "render/warp.h"
#include "render/zref.h"
#include "render/recon.h"
#include "render/splat.h"

/* Two samples that win one output pixel with depths this close (relative) lie on one surface: which
 * of them wins is a tie (Mark & Bishop 1997), not an occlusion error. Neighbouring samples on a
 * sphere seen at a grazing angle differ by a few percent of depth over a pixel. */
#define TIE_SAME_SURFACE_REL 0.05
/* Bound on occlusion errors (a farther surface winning over a nearer one) per covered pixel. */
#define MAX_WRONG_SURFACE_FRAC 0.005
/* Incremental and full re-projection agree within this many pixels. */
#define UV_TOL_PX 1e-3

/* ---- a tiny deterministic RNG ---- */
static uint64_t rng_state = 88172645463325252ull;
static double rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}
static double rnd_range(double a, double b) { return a + (b - a) * rnd(); }

/* ---- a scene of spheres, ray cast into depth images ---- */
typedef struct sphere {
    v3 c;
    double r;
    float rgb[3];
} sphere;

enum { NSPH = 7 };
static sphere sph[NSPH];

static void scene_make(void)
{
    sph[0] = (sphere){{0, 0, 0}, 1.0, {0.8f, 0.7f, 0.6f}};
    for (int i = 1; i < NSPH; i++) {
        double a = rnd_range(0, 2 * LDIR_PI), y = rnd_range(-0.6, 0.6), rr = rnd_range(1.1, 1.6);
        sph[i].c = v3_make(rr * sin(a), y, rr * cos(a));
        sph[i].r = rnd_range(0.12, 0.35);
        for (int k = 0; k < 3; k++) sph[i].rgb[k] = (float)rnd_range(0.1, 1.0);
    }
}

typedef struct dimg {
    cam c;
    float *rgb, *depth;
    unsigned char *valid;
} dimg;

static void dimg_render(dimg *d, const cam *c)
{
    d->c = *c;
    size_t n = (size_t)c->w * c->h;
    d->rgb = calloc(3 * n, sizeof(float));
    d->depth = calloc(n, sizeof(float));
    d->valid = calloc(n, 1);
    assert_non_null(d->rgb);
    assert_non_null(d->depth);
    assert_non_null(d->valid);
    v3 o = cam_center(c);
    for (int j = 0; j < c->h; j++)
        for (int i = 0; i < c->w; i++) {
            v3 dir = cam_ray_dir(c, i + 0.5, j + 0.5);
            double best = INFINITY;
            int hit = -1;
            for (int s = 0; s < NSPH; s++) {
                v3 oc = v3_sub(o, sph[s].c);
                double b = v3_dot(oc, dir), cc = v3_dot(oc, oc) - sph[s].r * sph[s].r, disc = b * b - cc;
                if (disc < 0) continue;
                double t = -b - sqrt(disc);
                if (t > 1e-6 && t < best) { best = t; hit = s; }
            }
            if (hit < 0) continue;
            v3 p = v3_add(o, v3_scale(dir, best));
            double u, v, z = cam_project(c, p, &u, &v);
            size_t q = (size_t)j * c->w + i;
            double pat = 0.7 + 0.3 * sin(9 * p.x) * sin(9 * p.y) * sin(9 * p.z);
            for (int k = 0; k < 3; k++) d->rgb[3 * q + k] = (float)(sph[hit].rgb[k] * pat);
            d->depth[q] = (float)z;
            d->valid[q] = 1;
        }
}

static void dimg_free(dimg *d)
{
    free(d->rgb);
    free(d->depth);
    free(d->valid);
}

/* LDI at azimuth 0 (R = 3, fov 50) with an 8-pixel guard band, from views at -15, 0, 15 degrees. */
enum { VW = 96, VH = 72, GUARD = 8 };
static void build_scene_ldi(ldi *L, cam *base)
{
    ldir_err e = {0};
    scene_make();
    dimg views[3];
    ldi_view lv[3];
    for (int i = 0; i < 3; i++) {
        cam c;
        assert_int_equal(cam_turntable(&c, 3.0, 0.2, -15.0 + 15.0 * i, 50, VW, VH, &e), 0);
        if (i == 1) *base = c;
        dimg_render(&views[i], &c);
        lv[i] = (ldi_view){.c = &views[i].c, .rgb = views[i].rgb, .depth = views[i].depth, .valid = views[i].valid};
    }
    cam lc;
    assert_int_equal(ldi_cam_guard(base, GUARD, &lc, &e), 0);
    assert_int_equal(ldi_build(L, &lc, lv, 3, NULL, &e), 0);
    assert_true(L->n > 4000); /* a few thousand samples (the carve of ldi.h "Exact inputs" drops ~3 %) */
    for (int i = 0; i < 3; i++) dimg_free(&views[i]);
}

/* Output camera whose centre projects into the LDI image at (u, v) with LDI depth d (d < 0: behind
 * the LDI camera), looking at the scene centre. */
static cam cam_with_epipole(const ldi *L, double u, double v, double d)
{
    v3 eye = cam_unproject(&L->c, u, v, d);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_look_at(&c, eye, v3_make(0, 0.1, 0), 55, 80, 64, &e), 0);
    return c;
}

/* Pixels covered in a but not in b. */
static size_t count_cov_only(const warp_out *a, const warp_out *b)
{
    size_t n = 0;
    for (size_t p = 0; p < (size_t)a->w * a->h; p++) n += a->a[p] != 0 && b->a[p] == 0;
    return n;
}

typedef struct cmp_result {
    size_t covered, cov_diff, same, ties, wrong;
} cmp_result;

static cmp_result compare_frames(const warp_out *a, const warp_out *b)
{
    cmp_result r = {0};
    for (size_t p = 0; p < (size_t)a->w * a->h; p++) {
        if (a->a[p] != b->a[p]) { r.cov_diff++; continue; }
        if (a->a[p] == 0) continue;
        r.covered++;
        if (a->src[p] == b->src[p]) {
            r.same++;
            assert_true(a->rgb[3 * p] == b->rgb[3 * p] && a->rgb[3 * p + 2] == b->rgb[3 * p + 2]);
            assert_true(fabsf(a->z[p] - b->z[p]) <= 1e-5f * b->z[p]);
        } else if (fabsf(a->z[p] - b->z[p]) <= TIE_SAME_SURFACE_REL * b->z[p]) {
            r.ties++;
        } else {
            r.wrong++;
        }
    }
    return r;
}

/* Occlusion errors summed over all cases, at the test resolution and at 4x (same fov). */
static size_t tot_cov[2], tot_wrong[2];

/* warp == zref up to ties for one output camera (at scale times its resolution); fills *st. */
static cmp_result compare_one(const ldi *L, const cam *oc0, int scale, warp_stats *st)
{
    ldir_err e = {0};
    cam c = *oc0;
    if (scale != 1) cam_set_fov(&c, cam_fov_h_deg(oc0), oc0->w * scale, oc0->h * scale);
    warp_out fw, fz;
    assert_int_equal(warp_out_init(&fw, c.w, c.h, &e), 0);
    assert_int_equal(warp_out_init(&fz, c.w, c.h, &e), 0);
    assert_int_equal(warp_frame(L, &c, &fw, st, &e), 0);
    assert_int_equal(zref_frame(L, &c, &fz, &e), 0);
    cmp_result r = compare_frames(&fw, &fz);
    assert_true(r.cov_diff <= 2); /* same samples, same pixel rule: only rounding at pixel borders */
    assert_int_equal(st->written, r.covered + count_cov_only(&fw, &fz));
    warp_out_free(&fw);
    warp_out_free(&fz);
    return r;
}

/* Occlusion errors (a clearly farther surface winning) are discretisation ties, Mark & Bishop 1997:
 * two samples from different LDI rays rounded into one output pixel. Per case they stay below
 * MAX_WRONG_CASE_FRAC; summed over all cases below MAX_WRONG_SURFACE_FRAC; and at 4x the output
 * resolution (pixels smaller than the sample spacing, so different rays rarely share a pixel)
 * they all but vanish, which an ordering bug (same-ray conflicts, resolution independent) would not. */
#define MAX_WRONG_CASE_FRAC 0.02
#define MAX_WRONG_FINE_FRAC 0.0005
static warp_stats check_against_zref(const ldi *L, const cam *oc, const char *what)
{
    warp_stats st, st8;
    cmp_result r = compare_one(L, oc, 1, &st), r8 = compare_one(L, oc, 4, &st8);
    double n = r.covered ? (double)r.covered : 1.0;
    print_message("%-22s w_e=%+.3g sheets=%d covered=%zu ties=%.2f%% wrong=%.3f%% (x4: %zu of %zu)\n", what,
                  st.ew, st.sheets, r.covered, 100.0 * r.ties / n, 100.0 * r.wrong / n, r8.wrong, r8.covered);
    assert_true(r.covered > 200); /* the view sees the scene */
    assert_true(r.wrong <= MAX_WRONG_CASE_FRAC * n);
    assert_int_equal(st.sheets, st8.sheets);
    tot_cov[0] += r.covered;
    tot_wrong[0] += r.wrong;
    tot_cov[1] += r8.covered;
    tot_wrong[1] += r8.wrong;
    return st;
}

static void test_wrong_surface_totals(void **st)
{
    (void)st;
    print_message("occlusion errors: %zu of %zu covered pixels (%.3f%%), at 4x: %zu of %zu\n", tot_wrong[0],
                  tot_cov[0], 100.0 * tot_wrong[0] / (double)tot_cov[0], tot_wrong[1], tot_cov[1]);
    assert_true(tot_cov[0] > 10000);
    assert_true(tot_wrong[0] <= MAX_WRONG_SURFACE_FRAC * tot_cov[0]);
    assert_true(tot_wrong[1] <= MAX_WRONG_FINE_FRAC * tot_cov[1]);
}

/* Every sample's incremental (u, v) equals the full re-projection within UV_TOL_PX. */
static void check_uv(const ldi *L, const cam *oc)
{
    ldir_err e = {0};
    double *uv = malloc(2 * L->n * sizeof *uv), *uvz = malloc(3 * L->n * sizeof *uvz);
    assert_non_null(uv);
    assert_non_null(uvz);
    assert_int_equal(warp_trace_uv(L, oc, uv, &e), 0);
    assert_int_equal(zref_project(L, oc, uvz, &e), 0);
    size_t checked = 0;
    for (size_t k = 0; k < L->n; k++) {
        int behind_w = isnan(uv[2 * k]), behind_z = isnan(uvz[3 * k]);
        if (behind_w || behind_z) {
            /* both must call it behind unless it sits on the output camera's plane */
            if (behind_w != behind_z) assert_true(fabs(uvz[3 * k + 2]) < 1e-9);
            continue;
        }
        /* far outside the image the absolute error grows with |u|; compare where it matters */
        if (fabs(uvz[3 * k]) > 10.0 * oc->w || fabs(uvz[3 * k + 1]) > 10.0 * oc->h) continue;
        assert_true(fabs(uv[2 * k] - uvz[3 * k]) < UV_TOL_PX);
        assert_true(fabs(uv[2 * k + 1] - uvz[3 * k + 1]) < UV_TOL_PX);
        checked++;
    }
    assert_true(checked > 0);
    free(uv);
    free(uvz);
}

static ldi scene_ldi;
static cam scene_base;

static int setup_scene(void **st)
{
    (void)st;
    build_scene_ldi(&scene_ldi, &scene_base);
    return 0;
}

static int teardown_scene(void **st)
{
    (void)st;
    ldi_free(&scene_ldi);
    return 0;
}


static void run_case(const cam *oc, const char *what, int sheets, int toward)
{
    warp_stats s = check_against_zref(&scene_ldi, oc, what);
    if (sheets) assert_int_equal(s.sheets, sheets);
    if (toward >= 0) assert_int_equal(s.toward, toward);
    check_uv(&scene_ldi, oc);
}

/* Epipole inside the image (both signs of w), outside, on corners, at infinity, 180 degrees around. */
static void test_epipole_cases(void **st)
{
    (void)st;
    const ldi *L = &scene_ldi;
    double W = L->w, H = L->h;
    cam c = cam_with_epipole(L, 0.4 * W, 0.6 * H, 1.0);
    run_case(&c, "inside, w>0", 4, 1);
    c = cam_with_epipole(L, 0.3 * W, 0.45 * H, -1.5);
    run_case(&c, "inside, w<0", 4, 0);
    c = cam_with_epipole(L, -0.8 * W, 0.5 * H, 0.8);
    run_case(&c, "outside left, w>0", 2, 1);
    c = cam_with_epipole(L, 1.5 * W, 2.0 * H, -0.5);
    run_case(&c, "outside corner, w<0", 1, 0);
    c = cam_with_epipole(L, 0, 0, 0.8);
    run_case(&c, "on corner (0,0), w>0", 1, 1);
    c = cam_with_epipole(L, W, H, -0.8);
    run_case(&c, "on corner (W,H), w<0", 1, 0);
    /* pure translation parallel to the LDI image plane: the epipole is at infinity */
    v3 right = m4_mul_dir(L->c.c2w, v3_make(1, 0, 0)), down = m4_mul_dir(L->c.c2w, v3_make(0, 1, 0));
    cam t = L->c;
    v3 eye = v3_add(cam_center(&L->c), v3_add(v3_scale(right, 0.6), v3_scale(down, 0.25)));
    m4 c2w = t.c2w;
    c2w.m[0][3] = eye.x; c2w.m[1][3] = eye.y; c2w.m[2][3] = eye.z;
    cam_set_pose(&t, m4_rigid_inverse(c2w));
    warp_stats s = check_against_zref(L, &t, "at infinity");
    assert_true(fabs(s.ew) < 1e-9);
    check_uv(L, &t);
    /* 180 degrees around the turntable: looking back at the LDI camera through the scene */
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3.0, 0.2, 180.0, 50, 80, 64, &e), 0);
    run_case(&c, "180 degrees around", 4, 1);
    /* output behind the LDI camera, looking past it at the scene */
    assert_int_equal(cam_turntable(&c, 4.5, 0.4, 3.0, 45, 80, 64, &e), 0);
    run_case(&c, "pulled back, w<0", 0, 0);
}

/* warp_frame_scatter is warp_frame before its resolve: the same src and h2 per pixel, and
 * warp_resolve on it gives warp_frame's frame bit for bit; a pixel it reached holds a sample,
 * every other pixel WARP_NONE. */
static void test_scatter_pass(void **st)
{
    (void)st;
    const ldi *L = &scene_ldi;
    ldir_err e = {0};
    cam c;
    assert_int_equal(cam_turntable(&c, 3.3, 0.3, 8.0, 50, 80, 64, &e), 0);
    warp_out a = {0}, b = {0};
    assert_int_equal(warp_out_init(&a, c.w, c.h, &e), 0);
    assert_int_equal(warp_out_init(&b, c.w, c.h, &e), 0);
    warp_stats sa, sb;
    assert_int_equal(warp_frame(L, &c, &a, &sa, &e), 0);
    for (size_t p = 0; p < (size_t)c.w * c.h; p++) b.rgb[3 * p] = b.a[p] = -7.0f; /* untouched */
    assert_int_equal(warp_frame_scatter(L, &c, &b, &sb, &e), 0);
    assert_int_equal(sb.written, 0);
    assert_int_equal(sb.sheets, sa.sheets);
    size_t hit = 0;
    for (size_t p = 0; p < (size_t)c.w * c.h; p++) {
        assert_true(b.src[p] == a.src[p]);
        assert_true(b.a[p] == -7.0f && b.rgb[3 * p] == -7.0f);
        hit += b.src[p] != WARP_NONE;
        assert_true(b.src[p] == WARP_NONE || b.src[p] < L->n);
    }
    assert_true(hit > 200);
    assert_int_equal(warp_resolve(L, &b), sa.written);
    size_t np = (size_t)c.w * c.h;
    assert_memory_equal(a.rgb, b.rgb, 3 * np * sizeof(float));
    assert_memory_equal(a.a, b.a, np * sizeof(float));
    assert_memory_equal(a.z, b.z, np * sizeof(float));
    warp_out_free(&a);
    warp_out_free(&b);
}

/* Random camera moves around the scene. */
static void test_random_moves(void **st)
{
    (void)st;
    ldir_err e = {0};
    for (int i = 0; i < 12; i++) {
        double a = rnd_range(-180, 180), r = rnd_range(2.2, 5.0), y = rnd_range(-1.5, 1.5);
        v3 eye = v3_make(r * sin(DEG2RAD(a)), y, r * cos(DEG2RAD(a)));
        cam c;
        assert_int_equal(cam_look_at(&c, eye, v3_make(rnd_range(-0.3, 0.3), 0, 0), rnd_range(30, 70), 80, 64, &e), 0);
        char what[32];
        snprintf(what, sizeof what, "random %d (az %.0f)", i, a);
        run_case(&c, what, 0, -1);
    }
}

/* The output camera equal to the (only) input view's camera gives that view back exactly. */
static void test_identity(void **st)
{
    (void)st;
    ldir_err e = {0};
    scene_make();
    cam c;
    assert_int_equal(cam_turntable(&c, 3.0, 0.2, 30.0, 50, 64, 48, &e), 0);
    dimg d;
    dimg_render(&d, &c);
    ldi_view v = {.c = &d.c, .rgb = d.rgb, .depth = d.depth, .valid = d.valid};
    ldi L = {0};
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), 0);
    warp_out f;
    assert_int_equal(warp_out_init(&f, c.w, c.h, &e), 0);
    assert_int_equal(warp_frame(&L, &c, &f, NULL, &e), 0);
    size_t nvalid = 0;
    for (size_t p = 0; p < (size_t)c.w * c.h; p++) {
        assert_true(f.a[p] == (d.valid[p] ? 1.0f : 0.0f));
        if (!d.valid[p]) continue;
        nvalid++;
        for (int k = 0; k < 3; k++) assert_true(f.rgb[3 * p + k] == d.rgb[3 * p + k]);
        assert_true(fabsf(f.z[p] - d.depth[p]) <= 4 * FLT_EPSILON * d.depth[p]);
        assert_true(f.src[p] >= L.off[p] && f.src[p] < L.off[p + 1]); /* it stayed in its pixel */
    }
    assert_true(nvalid > 500);
    assert_int_equal(L.n, nvalid);
    warp_out_free(&f);
    ldi_free(&L);
    dimg_free(&d);
}

/* Two layers on one LDI ray: the one nearer to the output camera wins, whichever way it looks. */
static void layer_case(const ldi *L, v3 eye, v3 target, float want_r)
{
    ldir_err e = {0};
    cam c;
    assert_int_equal(cam_look_at(&c, eye, target, 40, 5, 5, &e), 0);
    warp_out f;
    assert_int_equal(warp_out_init(&f, 5, 5, &e), 0);
    assert_int_equal(warp_frame(L, &c, &f, NULL, &e), 0);
    size_t centre = 2 * 5 + 2;
    assert_true(f.a[centre] == 1.0f);
    assert_true(f.rgb[3 * centre] == want_r);
    warp_out_free(&f);
}

static void test_layer_order(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c;
    /* LDI camera at z = 5 looking down -Z; planes at LDI depth 1 (red 1) and 2 (red 0.5) */
    assert_int_equal(cam_look_at(&c, v3_make(0, 0, 5), v3_make(0, 0, 0), 40, 5, 5, &e), 0);
    float rgb1[75], rgb2[75], d1[25], d2[25];
    for (int i = 0; i < 25; i++) {
        d1[i] = 1.0f; d2[i] = 2.0f;
        rgb1[3 * i] = 1.0f; rgb2[3 * i] = 0.5f;
        rgb1[3 * i + 1] = rgb1[3 * i + 2] = rgb2[3 * i + 1] = rgb2[3 * i + 2] = 0;
    }
    ldi_view v[2] = {{.c = &c, .rgb = rgb1, .depth = d1}, {.c = &c, .rgb = rgb2, .depth = d2}};
    ldi L = {0};
    assert_int_equal(ldi_build(&L, &c, v, 2, NULL, &e), 0);
    assert_int_equal(L.n, 50);
    layer_case(&L, v3_make(0, 0, 4.5), v3_make(0, 0, 0), 1.0f); /* in front, w > 0 */
    layer_case(&L, v3_make(0, 0, 6.0), v3_make(0, 0, 0), 1.0f); /* behind, w < 0 */
    layer_case(&L, v3_make(0, 0, 2.0), v3_make(0, 0, 5), 0.5f); /* beyond both, looking back */
    ldi_free(&L);
}

/* Depths from 1e-3 to 1e4 and samples on the output camera's plane (w ~ 0): only finite output. */
static void test_finite(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c;
    assert_int_equal(cam_look_at(&c, v3_make(0, 0, 0), v3_make(0, 0, -1), 60, 64, 48, &e), 0);
    enum { N = 64 * 48 };
    static float rgb[3 * N], dep[N];
    for (int i = 0; i < N; i++) {
        dep[i] = (float)pow(10.0, rnd_range(-3, 4));
        for (int k = 0; k < 3; k++) rgb[3 * i + k] = (float)rnd();
    }
    ldi_view v = {.c = &c, .rgb = rgb, .depth = dep};
    ldi L = {0};
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), 0);
    cam outs[5];
    /* same centre turned 90 degrees: the image plane contains the LDI rays (w ~ 0 for all) */
    assert_int_equal(cam_look_at(&outs[0], v3_make(0, 0, 0), v3_make(1, 0, 0), 60, 64, 48, &e), 0);
    assert_int_equal(cam_look_at(&outs[1], v3_make(0, 0, -1e-3), v3_make(1, 0, -1e-3), 60, 64, 48, &e), 0);
    assert_int_equal(cam_look_at(&outs[2], v3_make(0, 0, -2e-3), v3_make(0.3, 0.1, -1), 90, 64, 48, &e), 0);
    assert_int_equal(cam_look_at(&outs[3], v3_make(0.5, 0.2, 3), v3_make(0, 0, -1), 60, 64, 48, &e), 0);
    assert_int_equal(cam_look_at(&outs[4], v3_make(50, 0, -60), v3_make(0, 0, -20), 60, 64, 48, &e), 0);
    for (int t = 0; t < 5; t++) {
        warp_out f;
        assert_int_equal(warp_out_init(&f, 64, 48, &e), 0);
        assert_int_equal(warp_frame(&L, &outs[t], &f, NULL, &e), 0);
        for (int p = 0; p < N; p++) {
            assert_true(f.a[p] == 0.0f || f.a[p] == 1.0f);
            assert_true(isfinite(f.z[p]) && isfinite(f.rgb[3 * p]) && isfinite(f.rgb[3 * p + 1]) &&
                        isfinite(f.rgb[3 * p + 2]));
            if (f.a[p] == 1.0f) assert_true(f.z[p] >= 0.0f); else assert_true(f.z[p] == 0.0f);
        }
        warp_out_free(&f);
    }
    ldi_free(&L);
}

static void test_errors(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c, d;
    assert_int_equal(cam_look_at(&c, v3_make(0, 0, 5), v3_make(0, 0, 0), 40, 5, 5, &e), 0);
    assert_int_equal(cam_look_at(&d, v3_make(0, 0, 5), v3_make(0, 0, 0), 40, 6, 5, &e), 0);
    float rgb[75] = {0}, dep[25];
    for (int i = 0; i < 25; i++) dep[i] = 1;
    ldi_view v = {.c = &c, .rgb = rgb, .depth = dep};
    ldi L = {0};
    assert_int_equal(warp_frame(&L, &c, NULL, NULL, &e), LDIR_EUSAGE); /* not built */
    assert_int_equal(ldi_build(&L, &c, &v, 1, NULL, &e), 0);
    warp_out f;
    assert_int_equal(warp_out_init(&f, 5, 5, &e), 0);
    assert_int_equal(warp_frame(&L, &d, &f, NULL, &e), LDIR_EUSAGE); /* 6x5 camera, 5x5 frame */
    warp_out_free(&f);
    assert_int_equal(warp_out_init(&f, 0, 5, &e), LDIR_ERANGE);
    assert_null(f.src);
    assert_int_equal(warp_out_init(&f, 5, 5, &e), 0);
    assert_int_equal(warp_frame(&L, &c, &f, NULL, &e), 0);
    warp_out_free(&f);
    ldi_free(&L);
}

static double median(double *x, int n)
{
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && x[j - 1] > x[j]; j--) { double t = x[j]; x[j] = x[j - 1]; x[j - 1] = t; }
    return x[n / 2];
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Samples per second of warp_frame on one core (LDIR_BENCH=1): ~300k samples, 50 frames, median. */
/* A benchmark, not a test: `build/tests/test_warp --bench` (speed targets are met in benchmarks,
 * never in timed unit tests). */
static void bench_warp(void)
{
    ldir_err e = {0};
    scene_make();
    dimg views[3];
    ldi_view lv[3];
    cam base;
    for (int i = 0; i < 3; i++) {
        cam c;
        assert_int_equal(cam_turntable(&c, 2.6, 0.2, -10.0 + 10.0 * i, 60, 480, 360, &e), 0);
        if (i == 1) base = c;
        dimg_render(&views[i], &c);
        lv[i] = (ldi_view){.c = &views[i].c, .rgb = views[i].rgb, .depth = views[i].depth, .valid = views[i].valid};
    }
    ldi L = {0}, E = {0};
    ldi_opts o = {.merge_rel = -1}; /* keep every input sample: more samples per LDI pixel */
    assert_int_equal(ldi_build(&L, &base, lv, 3, &o, &e), 0);
    assert_int_equal(ldi_build(&E, &base, lv, 0, &o, &e), 0); /* empty: the per-frame fixed cost */
    cam oc;
    assert_int_equal(cam_turntable(&oc, 2.6, 0.3, 6.0, 60, 480, 360, &e), 0);
    warp_out f;
    assert_int_equal(warp_out_init(&f, 480, 360, &e), 0);
    enum { REPS = 50 };
    double t[REPS], t0[REPS], tz[REPS], tsc[REPS], tsc0[REPS];
    for (int r = 0; r < REPS; r++) {
        double a = now_s();
        warp_frame(&L, &oc, &f, NULL, &e);
        double b = now_s();
        warp_frame(&E, &oc, &f, NULL, &e);
        double c2 = now_s();
        warp_frame_scatter(&L, &oc, &f, NULL, &e);
        double c3 = now_s();
        warp_frame_scatter(&E, &oc, &f, NULL, &e);
        double c4 = now_s();
        t[r] = b - a;
        t0[r] = c2 - b;
        tsc[r] = c3 - c2;
        tsc0[r] = c4 - c3;
    }
    for (int r = 0; r < 5; r++) {
        double a = now_s();
        zref_frame(&L, &oc, &f, &e);
        tz[r] = now_s() - a;
    }
    double tr[REPS], ts[REPS];
    splat_lut lut = {0};
    assert_int_equal(splat_lut_update(&lut, &L, &oc, &e), 0);
    for (int r = 0; r < REPS; r++) {
        double a = now_s();
        warp_frame_recon(&L, &oc, RECON_FOOT, &f, &e);
        double b = now_s();
        splat_lut_update(&lut, &L, &oc, &e); /* per frame, as a renderer does */
        warp_frame_splat(&L, &lut, &oc, &f, &e);
        tr[r] = b - a;
        ts[r] = now_s() - b;
    }
    splat_lut_free(&lut);
    double mr = median(tr, REPS), ms = median(ts, REPS);
    printf("bench: recon foot %.3f ms = %.0f M samples/s; splat (table + warp) %.3f ms = %.0f M samples/s\n",
           1e3 * mr, L.n / mr / 1e6, 1e3 * ms, L.n / ms / 1e6);
    double mt = median(t, REPS), m0 = median(t0, REPS), mz = median(tz, 5);
    double msc = median(tsc, REPS), msc0 = median(tsc0, REPS);
    printf("bench: %zu samples, 480x360 frame: warp_frame %.3f ms = %.0f M samples/s; fixed per-frame "
                  "cost %.3f ms; total - fixed %.0f M samples/s; zref %.1f ms = %.0f M samples/s\n",
                  L.n, 1e3 * mt, L.n / mt / 1e6, 1e3 * m0, L.n / (mt - m0) / 1e6, 1e3 * mz, L.n / mz / 1e6);
    printf("bench: scatter pass %.3f ms, fixed %.3f ms: loop alone %.0f M samples/s; resolve %.3f ms\n",
           1e3 * msc, 1e3 * msc0, L.n / (msc - msc0) / 1e6, 1e3 * ((mt - m0) - (msc - msc0)));
    warp_out_free(&f);
    ldi_free(&L);
    ldi_free(&E);
    for (int i = 0; i < 3; i++) dimg_free(&views[i]);
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--bench") == 0) {
        bench_warp();
        return 0;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_epipole_cases, setup_scene, teardown_scene),
        cmocka_unit_test_setup_teardown(test_random_moves, setup_scene, teardown_scene),
        cmocka_unit_test_setup_teardown(test_scatter_pass, setup_scene, teardown_scene),
        cmocka_unit_test(test_wrong_surface_totals),
        cmocka_unit_test(test_identity),
        cmocka_unit_test(test_layer_order),
        cmocka_unit_test(test_finite),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
