/* test_normals.c: prep stage 1 (thesis 4.3.2) against analytic normals of CPU ray-cast shapes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/camera.h"
#include "helpers_raycast.h"
#include "prep/normals.h"

/* ---- views ray-cast through helpers_raycast.h ---- */

typedef struct view_buf {
    prep_view v;
    float *pos, *depth, *truth; /* truth: analytic unit normal per pixel */
    uint8_t *valid;
    int *shape_id;              /* -1 = background */
} view_buf;

static uint64_t rng_state = 88172645463325252ull;
static double rng_uniform(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return ((rng_state >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}
static double rng_gauss(void)
{
    return sqrt(-2 * log(rng_uniform())) * cos(2 * LDIR_PI * rng_uniform());
}

/* Ray-cast shapes through camera c; sigma > 0 moves each hit along its ray by N(0, sigma). */
static void view_make(view_buf *vb, const cam *c, const rc_shape *sh, int nsh, double sigma)
{
    int w = c->w, h = c->h;
    memset(vb, 0, sizeof *vb);
    vb->pos = calloc((size_t)w * h * 3, sizeof(float));
    vb->truth = calloc((size_t)w * h * 3, sizeof(float));
    vb->depth = calloc((size_t)w * h, sizeof(float));
    vb->valid = calloc((size_t)w * h, 1);
    vb->shape_id = calloc((size_t)w * h, sizeof(int));
    assert_non_null(vb->pos);
    assert_non_null(vb->truth);
    assert_non_null(vb->depth);
    assert_non_null(vb->valid);
    assert_non_null(vb->shape_id);
    v3 o = cam_center(c);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            int idx = j * w + i;
            v3 d = cam_ray_dir(c, i + 0.5, j + 0.5);
            double best = 0;
            v3 bn = {0, 0, 0};
            int face;
            int id = rc_cast(sh, nsh, o, d, &best, &bn, &face);
            vb->shape_id[idx] = id;
            if (id < 0) continue;
            if (sigma > 0) best += sigma * rng_gauss();
            v3 p = v3_add(o, v3_scale(d, best));
            vb->pos[3 * idx] = (float)p.x;
            vb->pos[3 * idx + 1] = (float)p.y;
            vb->pos[3 * idx + 2] = (float)p.z;
            vb->depth[idx] = (float)m4_mul_point(c->w2c, p).z;
            vb->truth[3 * idx] = (float)bn.x;
            vb->truth[3 * idx + 1] = (float)bn.y;
            vb->truth[3 * idx + 2] = (float)bn.z;
            vb->valid[idx] = 1;
        }
    vb->v = (prep_view){.w = w, .h = h, .c = *c, .pos = vb->pos, .valid = vb->valid, .depth = vb->depth};
}

static void view_free(view_buf *vb)
{
    free(vb->pos);
    free(vb->depth);
    free(vb->truth);
    free(vb->valid);
    free(vb->shape_id);
}

/* ---- helpers ---- */

static double angle_deg(const float *a, const float *b)
{
    double d = (double)a[0] * b[0] + (double)a[1] * b[1] + (double)a[2] * b[2];
    double la = sqrt((double)a[0] * a[0] + (double)a[1] * a[1] + (double)a[2] * a[2]);
    double lb = sqrt((double)b[0] * b[0] + (double)b[1] * b[1] + (double)b[2] * b[2]);
    d /= la * lb;
    if (d > 1) d = 1;
    if (d < -1) d = -1;
    return RAD2DEG(acos(d));
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

typedef struct nres {
    float *n;
    uint8_t *has;
    double median, frac; /* median error over pixels with a normal; share of valid pixels with one */
} nres;

static void run_normals(view_buf *vb, const prep_params *p, nres *r)
{
    int np = vb->v.w * vb->v.h;
    r->n = malloc((size_t)np * 3 * sizeof(float));
    r->has = malloc((size_t)np);
    assert_non_null(r->n);
    assert_non_null(r->has);
    ldir_err e = {0};
    assert_int_equal(normals_compute(&vb->v, p, r->n, r->has, &e), 0);
    double *err = malloc((size_t)np * sizeof(double));
    assert_non_null(err);
    int m = 0, nvalid = 0;
    for (int k = 0; k < np; k++) {
        if (vb->valid[k]) nvalid++;
        if (!r->has[k]) continue;
        assert_true(vb->valid[k]);
        err[m++] = angle_deg(r->n + 3 * k, vb->truth + 3 * k);
    }
    qsort(err, (size_t)m, sizeof *err, cmp_double);
    r->median = m ? err[m / 2] : NAN;
    r->frac = (double)m / nvalid;
    free(err);
}

static void nres_free(nres *r)
{
    free(r->n);
    free(r->has);
}

#define W 296
#define H 222
#define RADIUS 3.0
#define FOV 30.0

static cam turntable(double height, double az)
{
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, height, az, FOV, W, H, &e), 0);
    return c;
}

static void scene_sphere(rc_shape *s) { *s = (rc_shape){.kind = RC_SPHERE, .a = {0, 0, 0}, .r = 0.3}; }
static void scene_box(rc_shape *s) { *s = (rc_shape){.kind = RC_BOX, .a = {-0.2, -0.2, -0.2}, .b = {0.2, 0.2, 0.2}}; }
static void scene_capsule(rc_shape *s)
{
    *s = (rc_shape){.kind = RC_CAPSULE, .a = {-0.15, -0.35, -0.05}, .b = {0.1, 0.3, 0.1}, .r = 0.18};
}

/* ---- tests ---- */

/* Clean range data: median error under 2 degrees on sphere, box (three faces) and capsule. */
static void test_clean_shapes(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    void (*mk[3])(rc_shape *) = {scene_sphere, scene_box, scene_capsule};
    const char *names[3] = {"sphere", "box", "capsule"};
    for (int s = 0; s < 3; s++) {
        rc_shape sh;
        mk[s](&sh);
        cam c = turntable(0.45, 37.0); /* above the box top: its three faces show */
        view_buf vb;
        view_make(&vb, &c, &sh, 1, 0);
        nres r;
        run_normals(&vb, &p, &r);
        print_message("clean %-8s median error %.3f deg, %.1f%% of pixels have a normal\n", names[s],
                      r.median, 100 * r.frac);
        assert_true(r.median < 2.0);
        assert_true(r.frac > 0.95);
        /* every normal faces the camera */
        v3 eye = cam_center(&c);
        for (int k = 0; k < W * H; k++)
            if (r.has[k]) {
                v3 n = v3_make(r.n[3 * k], r.n[3 * k + 1], r.n[3 * k + 2]);
                v3 x = v3_make(vb.pos[3 * k], vb.pos[3 * k + 1], vb.pos[3 * k + 2]);
                assert_true(v3_dot(n, v3_sub(eye, x)) > 0);
                assert_true(fabs(v3_len(n) - 1) < 1e-5);
            }
        nres_free(&r);
        view_free(&vb);
    }
}

/* Gaussian depth noise along the ray, sigma 0.5 mm and 1 mm at ~3 m: median under 5 degrees. */
static void test_noisy_shapes(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    void (*mk[3])(rc_shape *) = {scene_sphere, scene_box, scene_capsule};
    const char *names[3] = {"sphere", "box", "capsule"};
    const double sigmas[2] = {0.0005, 0.001};
    for (int q = 0; q < 2; q++)
        for (int s = 0; s < 3; s++) {
            rc_shape sh;
            mk[s](&sh);
            cam c = turntable(0.45, 37.0);
            view_buf vb;
            view_make(&vb, &c, &sh, 1, sigmas[q]);
            nres r;
            run_normals(&vb, &p, &r);
            print_message("sigma %.1f mm %-8s median error %.3f deg, %.1f%% with a normal\n",
                          sigmas[q] * 1000, names[s], r.median, 100 * r.frac);
            assert_true(r.median < 5.0);
            assert_true(r.frac > 0.9);
            nres_free(&r);
            view_free(&vb);
        }
}

/* World-position route == camera-space route + eq. 4.1. */
static void test_eq41_equivalence(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    rc_shape sh;
    scene_capsule(&sh);
    cam c = turntable(0.2, 123.0);
    view_buf vb;
    view_make(&vb, &c, &sh, 1, 0.0005);
    nres r;
    run_normals(&vb, &p, &r);
    /* the same range data in camera coordinates, with a camera at the origin looking along +z */
    view_buf cs = vb;
    cs.pos = malloc((size_t)W * H * 3 * sizeof(float));
    assert_non_null(cs.pos);
    for (int k = 0; k < W * H; k++) {
        v3 pc = m4_mul_point(c.w2c, v3_make(vb.pos[3 * k], vb.pos[3 * k + 1], vb.pos[3 * k + 2]));
        cs.pos[3 * k] = (float)pc.x;
        cs.pos[3 * k + 1] = (float)pc.y;
        cs.pos[3 * k + 2] = (float)pc.z;
    }
    cs.v.pos = cs.pos;
    cam_set_pose(&cs.v.c, m4_identity());
    nres rs;
    run_normals(&cs, &p, &rs);
    int compared = 0;
    for (int k = 0; k < W * H; k++) {
        assert_int_equal(r.has[k], rs.has[k]);
        if (!r.has[k]) continue;
        v3 nw = normals_to_world(&c, v3_make(rs.n[3 * k], rs.n[3 * k + 1], rs.n[3 * k + 2]));
        float f[3] = {(float)nw.x, (float)nw.y, (float)nw.z};
        assert_true(angle_deg(f, r.n + 3 * k) < 0.05); /* float positions round differently */
        compared++;
    }
    assert_true(compared > 1000);
    /* eq. 4.1 alone: the camera's optical axis (0,0,1) in world is the direction it looks in */
    v3 fwd = normals_to_world(&c, v3_make(0, 0, 1));
    v3 expect = v3_norm(v3_sub(v3_make(0, 0.2, 0), cam_center(&c)));
    assert_true(v3_len(v3_sub(fwd, expect)) < 1e-12);
    free(cs.pos);
    nres_free(&rs);
    nres_free(&r);
    view_free(&vb);
}

/* A sphere 0.6 m in front of a wall: silhouette pixels are not blended with the wall. */
static void test_depth_discontinuity(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    rc_shape sh[2];
    scene_sphere(&sh[0]);
    sh[1] = rc_rect(v3_make(0, 0, -0.6), v3_make(0, 0, 1), v3_make(1, 0, 0), 3, 3);
    cam c = turntable(0.0, 0.0);
    view_buf vb;
    view_make(&vb, &c, sh, 2, 0);
    nres r;
    run_normals(&vb, &p, &r);
    double worst_sphere = 0, worst_wall = 0;
    int n_sphere = 0, n_wall = 0, flagged = 0;
    for (int j = 1; j < H - 1; j++)
        for (int i = 1; i < W - 1; i++) {
            int k = j * W + i, other = 0;
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++)
                    if (vb.shape_id[k + dj * W + di] != vb.shape_id[k]) other = 1;
            if (!other) continue;
            if (!r.has[k]) {
                flagged++;
                continue;
            }
            double a = angle_deg(r.n + 3 * k, vb.truth + 3 * k);
            if (vb.shape_id[k] == 0) {
                n_sphere++;
                if (a > worst_sphere) worst_sphere = a;
            } else {
                n_wall++;
                if (a > worst_wall) worst_wall = a;
            }
        }
    print_message("silhouette: %d sphere px worst %.2f deg, %d wall px worst %.2f deg, %d flagged\n",
                  n_sphere, worst_sphere, n_wall, worst_wall, flagged);
    /* the wall keeps its own normal right next to the sphere (blending would tilt it by tens of
     * degrees toward the sphere's grazing rim) */
    assert_true(n_wall > 100);
    assert_true(worst_wall < 1.0);
    /* the rim's normals are nearly perpendicular to the view and the wall faces the camera:
     * a blend would be ~40 degrees off; one-sided differences stay within the rim's curvature */
    assert_true(n_sphere > 100);
    assert_true(worst_sphere < 25.0);
    nres_free(&r);
    view_free(&vb);
}

/* Grazing planes: up to 80 degrees between view ray and normal the normals are accurate; beyond
 * the slope limit (normal_max_slope_deg = 84; tested from 87) the depth steps count as
 * discontinuities and the pixels get no normal rather than a wrong one. */
static void test_grazing(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    cam c = turntable(0.0, 0.0); /* looks along -Z */
    v3 eye = cam_center(&c);
    const double tilts[2] = {75.0, 88.5};
    int steep = 0, steep_with = 0, mild = 0, mild_with = 0;
    for (int q = 0; q < 2; q++) {
        double a = DEG2RAD(tilts[q]);
        /* normal tilted about the vertical axis by `tilt` from the camera direction +Z; the rect
         * stays 2 m or more from the camera */
        v3 n = v3_make(sin(a), 0, cos(a));
        rc_shape sh = rc_rect(v3_make(0, 0, 0), n, v3_make(0, 1, 0), 0.3, 1.0);
        view_buf vb;
        view_make(&vb, &c, &sh, 1, 0);
        nres r;
        run_normals(&vb, &p, &r);
        print_message("grazing %.1f deg: median error %.3f deg, %.1f%% with a normal\n", tilts[q],
                      r.median, 100 * r.frac);
        if (q == 0) assert_true(r.median < 2.0);
        for (int j = 1; j < H - 1; j++)
            for (int i = 1; i < W - 1; i++) {
                int k = j * W + i, edge = 0;
                for (int dj = -1; dj <= 1; dj++)
                    for (int di = -1; di <= 1; di++) edge |= !vb.valid[k + dj * W + di];
                if (edge) continue; /* rect border: a real discontinuity */
                v3 x = v3_make(vb.pos[3 * k], vb.pos[3 * k + 1], vb.pos[3 * k + 2]);
                double inc = RAD2DEG(acos(fabs(v3_dot(v3_norm(v3_sub(x, eye)), n))));
                if (inc >= 87.0) steep++, steep_with += r.has[k];
                if (inc <= 80.0) mild++, mild_with += r.has[k];
            }
        nres_free(&r);
        view_free(&vb);
    }
    print_message("incidence <= 80: %d px, %d with a normal; >= 87: %d px, %d with one\n", mild,
                  mild_with, steep, steep_with);
    assert_true(mild > 1000 && steep > 200);
    assert_true(mild_with == mild);
    assert_true(steep_with < steep / 20);
}

/* Isolated pixels and a one-pixel-wide line have too few triangles: no normal. */
static void test_too_few_neighbours(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3, 0, 0, 30, 8, 6, &e), 0);
    float pos[8 * 6 * 3], depth[8 * 6], n[8 * 6 * 3];
    uint8_t valid[8 * 6], has[8 * 6];
    memset(valid, 0, sizeof valid);
    for (int k = 0; k < 48; k++) {
        v3 q = cam_unproject(&c, k % 8 + 0.5, k / 8 + 0.5, 3.0);
        pos[3 * k] = (float)q.x;
        pos[3 * k + 1] = (float)q.y;
        pos[3 * k + 2] = (float)q.z;
        depth[k] = 3.0f;
    }
    valid[1 * 8 + 1] = 1;                                     /* isolated */
    for (int i = 1; i < 7; i++) valid[4 * 8 + i] = 1;         /* a line: collinear triangles */
    prep_view v = {.w = 8, .h = 6, .c = c, .pos = pos, .valid = valid, .depth = depth};
    assert_int_equal(normals_compute(&v, &p, n, has, &e), 0);
    for (int k = 0; k < 48; k++) assert_int_equal(has[k], 0);
    /* (1,1) with its right and down-right neighbours: exactly one full triangle... */
    valid[1 * 8 + 2] = valid[2 * 8 + 2] = 1;
    assert_int_equal(normals_compute(&v, &p, n, has, &e), 0);
    assert_int_equal(has[1 * 8 + 1], 0); /* ...below normal_min_triangles = 2 */
    p.normal_min_triangles = 1;
    assert_int_equal(normals_compute(&v, &p, n, has, &e), 0);
    assert_int_equal(has[1 * 8 + 1], 1);
    /* fronto-parallel plane: the normal is the reversed optical axis */
    v3 fwd = normals_to_world(&c, v3_make(0, 0, -1));
    assert_true(fabs(n[3 * 9] - fwd.x) < 1e-5 && fabs(n[3 * 9 + 1] - fwd.y) < 1e-5 &&
                fabs(n[3 * 9 + 2] - fwd.z) < 1e-5);
}

static void test_bad_input(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3, 0, 0, 30, 4, 4, &e), 0);
    float pos[48] = {0}, depth[16] = {0}, n[48];
    uint8_t valid[16] = {0}, has[16];
    prep_view v = {.w = 4, .h = 3, .c = c, .pos = pos, .valid = valid, .depth = depth};
    assert_int_equal(normals_compute(&v, &p, n, has, &e), LDIR_EFORMAT);
    v.h = 4;
    p.normal_outlier_deg = 0; /* below its range */
    assert_int_equal(normals_compute(&v, &p, n, has, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "normal_outlier_deg"));
    params_defaults(&p);
    /* NaN positions on a valid pixel are treated as no data, never spread */
    for (int k = 0; k < 16; k++) valid[k] = 1, depth[k] = 3;
    pos[3 * 5] = NAN;
    assert_int_equal(normals_compute(&v, &p, n, has, &e), 0);
    for (int k = 0; k < 48; k++) assert_false(isnan(n[k]));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clean_shapes),
        cmocka_unit_test(test_noisy_shapes),
        cmocka_unit_test(test_eq41_equivalence),
        cmocka_unit_test(test_depth_discontinuity),
        cmocka_unit_test(test_grazing),
        cmocka_unit_test(test_too_few_neighbours),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
