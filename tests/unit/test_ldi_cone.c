/* test_ldi_cone.c: the whole-view back-face bound of render/ldi.h (ldi_cone_compute,
 * ldi_cone_back, ldi_view.cone): sound against the per-pixel test on random views and eyes, tight
 * enough to drop views that plainly face away, and invisible in the LDI it builds. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "core/vmath.h"
#include "render/ldi.h"

#define CW 24
#define CH 18
#define CN (CW * CH)

/* A view of part of a sphere (centre s, radius rad) from camera c: depth, colour, world normals;
 * pixels that miss are invalid. Returns the valid count. */
static int sphere_view(const cam *c, v3 s, double rad, float *depth, float *rgb, float *nrm, unsigned char *valid)
{
    int nv = 0;
    v3 o = cam_center(c);
    for (int j = 0; j < CH; j++)
        for (int i = 0; i < CW; i++) {
            int p = j * CW + i;
            v3 d = cam_ray_dir(c, i + 0.5, j + 0.5);
            v3 oc = v3_sub(o, s);
            double b = v3_dot(oc, d), cc = v3_dot(oc, oc) - rad * rad, disc = b * b - cc;
            valid[p] = 0;
            depth[p] = 0;
            nrm[3 * p] = nrm[3 * p + 1] = nrm[3 * p + 2] = 0;
            rgb[3 * p] = rgb[3 * p + 1] = rgb[3 * p + 2] = 0.5f;
            if (disc <= 0) continue;
            double t = -b - sqrt(disc);
            if (t <= 0) continue;
            v3 P = v3_add(o, v3_scale(d, t));
            double u, v, z = cam_project(c, P, &u, &v);
            if (!(z > 0)) continue;
            v3 n = v3_scale(v3_sub(P, s), 1.0 / rad);
            depth[p] = (float)z;
            nrm[3 * p] = (float)n.x;
            nrm[3 * p + 1] = (float)n.y;
            nrm[3 * p + 2] = (float)n.z;
            valid[p] = 1;
            nv++;
        }
    return nv;
}

/* The per-pixel test of ldi.h's cull, written independently in world space. */
static int pixel_back(const cam *c, int i, int j, float d, const float *nw, v3 eye)
{
    v3 P = cam_unproject(c, i + 0.5, j + 0.5, d);
    v3 n = v3_make(nw[0], nw[1], nw[2]);
    return v3_dot(n, v3_sub(eye, P)) < 0;
}

static double urand(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return ((*s >> 8) & 0xffffff) / (double)0x1000000;
}

/* A random sphere cap seen from a random turntable camera *c into the arrays, and its cone *k;
 * 0 when fewer than 10 pixels see the sphere or the cone is unusable. */
static int random_cap(unsigned *seed, cam *c, float *depth, float *rgb, float *nrm, unsigned char *valid, ldi_cone *k)
{
    ldir_err e = {0};
    double az = 360.0 * urand(seed), fov = 4.0 + 20.0 * urand(seed);
    assert_int_equal(cam_turntable(c, 2.0 + urand(seed), 0.3 * urand(seed), az, fov, CW, CH, &e), 0);
    v3 s = v3_make(0.1 * (urand(seed) - 0.5), 0.2 * (urand(seed) - 0.5), 0.1 * (urand(seed) - 0.5));
    double rad = 0.3 + 0.5 * urand(seed);
    if (sphere_view(c, s, rad, depth, rgb, nrm, valid) < 10) return 0;
    ldi_view v = {.c = c, .rgb = rgb, .depth = depth, .valid = valid, .normal = nrm};
    assert_int_equal(ldi_cone_compute(&v, k, &e), 0);
    assert_true(k->nvalid >= 10);
    return k->usable;
}

/* Random sphere caps seen from random cameras, random eyes: whenever the bound says "all back",
 * every valid pixel is back-facing by the per-pixel test; and the bound does say so for a fair
 * share of the eyes that see only back faces (it is not trivially 0). */
static void test_cone_sound(void **st)
{
    (void)st;
    unsigned seed = 7;
    static float depth[CN], rgb[3 * CN], nrm[3 * CN];
    static unsigned char valid[CN];
    int culled = 0, all_back = 0, trials = 0;
    for (int t = 0; t < 60; t++) {
        cam c;
        ldi_cone k;
        if (!random_cap(&seed, &c, depth, rgb, nrm, valid, &k)) continue;
        for (int q = 0; q < 200; q++) {
            /* eyes all around, near and far */
            double a = 2 * LDIR_PI * urand(&seed), el = LDIR_PI * (urand(&seed) - 0.5), r = 0.5 + 6.0 * urand(&seed);
            v3 eye = v3_make(r * cos(el) * sin(a), r * sin(el), r * cos(el) * cos(a));
            double ew[3] = {eye.x, eye.y, eye.z};
            int every = 1;
            for (int p = 0; p < CN && every; p++)
                if (valid[p]) every = pixel_back(&c, p % CW, p / CW, depth[p], nrm + 3 * p, eye);
            int b = ldi_cone_back(&k, &c, ew);
            trials++;
            if (b) {
                assert_true(every); /* sound: never drops a pixel the per-pixel test keeps */
                culled++;
            }
            all_back += every;
        }
    }
    assert_true(trials > 1000);
    assert_true(all_back > 100);
    assert_true(culled > all_back / 4); /* useful: catches a good part of the back-facing cases */
}

/* ldi_cone_front, the mirror: whenever it says "all front", no valid pixel is back-facing by the
 * per-pixel test (so the build may skip that test), and it says so for a fair share of the eyes
 * that see only front faces. */
static void test_cone_front_sound(void **st)
{
    (void)st;
    unsigned seed = 11;
    static float depth[CN], rgb[3 * CN], nrm[3 * CN];
    static unsigned char valid[CN];
    int said = 0, all_front = 0, trials = 0;
    for (int t = 0; t < 60; t++) {
        cam c;
        ldi_cone k;
        if (!random_cap(&seed, &c, depth, rgb, nrm, valid, &k)) continue;
        v3 o = cam_center(&c);
        for (int q = 0; q < 200; q++) {
            /* eyes round the camera, near and far: many see the cap's front only */
            double a = 2 * LDIR_PI * urand(&seed), el = LDIR_PI * (urand(&seed) - 0.5), r = 3.0 * urand(&seed);
            v3 eye = v3_add(o, v3_make(r * cos(el) * sin(a), r * sin(el), r * cos(el) * cos(a)));
            double ew[3] = {eye.x, eye.y, eye.z};
            int every = 1;
            for (int p = 0; p < CN && every; p++)
                if (valid[p]) {
                    v3 P = cam_unproject(&c, p % CW + 0.5, p / CW + 0.5, depth[p]);
                    every = v3_dot(v3_make(nrm[3 * p], nrm[3 * p + 1], nrm[3 * p + 2]), v3_sub(eye, P)) > 0;
                }
            int f = ldi_cone_front(&k, &c, ew);
            trials++;
            if (f) {
                assert_true(every); /* sound: never skips the test for a pixel it would drop */
                assert_int_equal(ldi_cone_back(&k, &c, ew), 0);
                said++;
            }
            all_front += every;
        }
    }
    assert_true(trials > 1000);
    assert_true(all_front > 100);
    assert_true(said > all_front / 4);
}

/* A plane facing the camera: an eye behind it is "all back", the camera itself is not; one pixel
 * without a normal (which the cull keeps) or no normals at all make the bound unusable. */
static void test_cone_plane(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c;
    assert_int_equal(cam_turntable(&c, 3.0, 0.0, 0.0, 20.0, CW, CH, &e), 0);
    static float depth[CN], rgb[3 * CN], nrm[3 * CN];
    static unsigned char valid[CN];
    for (int p = 0; p < CN; p++) {
        depth[p] = 3.0f;
        valid[p] = 1;
        nrm[3 * p] = 0;
        nrm[3 * p + 1] = 0;
        nrm[3 * p + 2] = 1; /* world +z: toward the camera at azimuth 0 */
        rgb[3 * p] = rgb[3 * p + 1] = rgb[3 * p + 2] = 0.2f;
    }
    ldi_view v = {.c = &c, .rgb = rgb, .depth = depth, .valid = valid, .normal = nrm};
    ldi_cone k;
    assert_int_equal(ldi_cone_compute(&v, &k, &e), 0);
    assert_true(k.usable);
    assert_int_equal(k.nvalid, CN);
    const double behind[3] = {0.0, 0.0, -4.0}, front[3] = {c.c2w.m[0][3], c.c2w.m[1][3], c.c2w.m[2][3]};
    const double grazing[3] = {5.0, 0.0, 0.0}; /* in the plane z = 0: not strictly behind */
    assert_int_equal(ldi_cone_back(&k, &c, behind), 1);
    assert_int_equal(ldi_cone_back(&k, &c, front), 0);
    assert_int_equal(ldi_cone_back(&k, &c, grazing), 0);
    /* a rectangle counts only its own pixels */
    ldi_view r = v;
    r.x0 = 3, r.y0 = 2, r.x1 = 10, r.y1 = 6;
    assert_int_equal(ldi_cone_compute(&r, &k, &e), 0);
    assert_int_equal(k.nvalid, 7 * 4);
    /* one pixel with no normal: no bound */
    nrm[3 * 40] = nrm[3 * 40 + 1] = nrm[3 * 40 + 2] = 0;
    assert_int_equal(ldi_cone_compute(&v, &k, &e), 0);
    assert_false(k.usable);
    assert_int_equal(ldi_cone_back(&k, &c, behind), 0);
    ldi_view nn = v;
    nn.normal = NULL;
    assert_int_equal(ldi_cone_compute(&nn, &k, &e), 0);
    assert_false(k.usable);
    /* bad input */
    assert_int_equal(ldi_cone_compute(NULL, &k, &e), LDIR_EUSAGE);
    depth[5] = -1.0f; /* marked valid, unusable depth */
    assert_int_equal(ldi_cone_compute(&v, &k, &e), LDIR_ERANGE);
    r.x1 = CW + 1;
    assert_int_equal(ldi_cone_compute(&r, &k, &e), LDIR_ERANGE);
}

/* Views with their cones build the LDI the views without them build, bit for bit, statistics
 * included, while some views are dropped whole (the bound does work here). */
static void test_cone_same_ldi(void **st)
{
    (void)st;
    ldir_err e = {0};
    enum { NV = 6 };
    static float depth[NV][CN], rgb[NV][3 * CN], nrm[NV][3 * CN];
    static unsigned char valid[NV][CN];
    cam c[NV], lc;
    ldi_view v[NV], w[NV];
    ldi_cone k[NV];
    for (int i = 0; i < NV; i++) {
        /* view NV - 1: near the LDI camera, only the middle of the sphere (a patch) */
        assert_int_equal(cam_turntable(&c[i], 2.5, 0.1, i == NV - 1 ? 12.0 : 60.0 * i, 30.0, CW, CH, &e), 0);
        assert_true(sphere_view(&c[i], v3_make(0, 0.1, 0), 0.5, depth[i], rgb[i], nrm[i], valid[i]) > 50);
        v[i] = (ldi_view){.c = &c[i], .rgb = rgb[i], .depth = depth[i], .valid = valid[i], .normal = nrm[i]};
        if (i == NV - 1) {
            v[i].x0 = CW / 2 - 3;
            v[i].x1 = CW / 2 + 3;
            v[i].y0 = CH / 2 - 3;
            v[i].y1 = CH / 2 + 3;
        }
        assert_int_equal(ldi_cone_compute(&v[i], &k[i], &e), 0);
        w[i] = v[i];
        w[i].cone = &k[i];
    }
    assert_int_equal(cam_turntable(&lc, 2.5, 0.1, 10.0, 40.0, 2 * CW, 2 * CH, &e), 0);
    ldi_opts o = {.cull_back = 1, .eye = {lc.c2w.m[0][3], lc.c2w.m[1][3], lc.c2w.m[2][3]}};
    int dropped = 0;
    for (int i = 0; i < NV; i++) dropped += ldi_cone_back(&k[i], &c[i], o.eye);
    assert_true(dropped >= 1); /* the views from behind the sphere */
    int fronts = 0;
    for (int i = 0; i < NV; i++) fronts += ldi_cone_front(&k[i], &c[i], o.eye);
    assert_true(fronts >= 1); /* the rectangle seen from near the LDI camera: no per-pixel test */
    ldi A = {0}, B = {0};
    assert_int_equal(ldi_build(&A, &lc, v, NV, &o, &e), 0);
    assert_int_equal(ldi_build(&B, &lc, w, NV, &o, &e), 0);
    assert_true(A.n > 100);
    assert_int_equal(A.n, B.n);
    size_t np = (size_t)A.w * (size_t)A.h;
    assert_memory_equal(A.off, B.off, (np + 1) * sizeof *A.off);
    assert_memory_equal(A.depth, B.depth, A.n * sizeof(float));
    assert_memory_equal(A.rgb, B.rgb, 3 * A.n * sizeof(float));
    assert_memory_equal(A.nrm, B.nrm, 3 * A.n * sizeof(float));
    assert_memory_equal(A.foot, B.foot, LDI_FOOT_N * A.n * sizeof(float));
    assert_memory_equal(&A.stats, &B.stats, sizeof A.stats);
    assert_true(A.stats.dropped_back > 0);
    /* without the cull the cone is ignored */
    o.cull_back = 0;
    assert_int_equal(ldi_build(&A, &lc, v, NV, &o, &e), 0);
    assert_int_equal(ldi_build(&B, &lc, w, NV, &o, &e), 0);
    assert_int_equal(A.n, B.n);
    assert_memory_equal(&A.stats, &B.stats, sizeof A.stats);
    assert_int_equal(B.stats.dropped_back, 0);
    ldi_free(&A);
    ldi_free(&B);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cone_sound),
        cmocka_unit_test(test_cone_front_sound),
        cmocka_unit_test(test_cone_plane),
        cmocka_unit_test(test_cone_same_ldi),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
