/* test_store_prep.c: the normals `ldir prep` stores per patch pixel (store.h, STORE_FLAG_NORMALS)
 * are the surface's, on ray-cast scenes (synth_dataset.h):
 *   - a sphere: every stored normal of a valid pixel is a unit vector close to the analytic
 *     (P - centre) / r of the pixel's unprojected point;
 *   - the box and rods in front of a wall (occlusion: patches moved to another view, or cut where
 *     they were found, take the pending-copy path of prep.c): the same on the flat faces, and
 *     every normal faces the camera of the view its pixels were cut from (stage 1 orients each
 *     view's normals toward that view's camera, so normals of another view would not). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "data/dataset.h"
#include "core/fsutil.h"
#include "core/vmath.h"
#include "prep/prep.h"
#include "data/store.h"
#include "synth_dataset.h"

#define NV 16
#define W 80
#define H 60
#define SPH_Y 0.4  /* centre (0, SPH_Y, 0), at the cameras' height */
#define SPH_R 0.5
#define MAX_ANGLE_DEG 10.0 /* the brief's bound: prep's normals come from 3x3 range neighbourhoods */
#define UNIT_TOL 1e-5      /* |n| - 1 of a decoded normal (float) */
#define MIN_KNOWN 0.8      /* share of valid stored pixels with a normal: all but silhouettes */
#define ON_SURF 1e-3       /* metres: an unprojected point this close to a plane lies on it */
#define EDGE_CLEAR 0.03    /* metres: points this close to a box edge may mix two faces' normals */

static char tmpdir[256], dsdir[512];

/* synth_cast_fn: nearest hit of o + t d (d unit) on the sphere, or -1. */
static double sphere_cast(v3 o, v3 d)
{
    const v3 oc = v3_sub(o, v3_make(0, SPH_Y, 0));
    const double b = v3_dot(oc, d), c = v3_dot(oc, oc) - SPH_R * SPH_R, disc = b * b - c;
    if (disc < 0) return -1;
    const double t = -b - sqrt(disc);
    return t > 0 ? t : -1;
}

/* Smooth colour: its values do not matter here. */
static void sphere_rgb(v3 p, float *rgb)
{
    rgb[0] = (float)(0.5 + 0.4 * p.x);
    rgb[1] = (float)(0.5 + 0.4 * (p.y - SPH_Y));
    rgb[2] = (float)(0.5 + 0.4 * p.z);
}

static const synth_scene sphere = {sphere_cast, sphere_rgb};

/* The analytic normal of the rods scene's flat faces at P: 1 for the wall or a box face at least
 * EDGE_CLEAR from its edges, 0 for the rods, the box's edges and anything else. */
static int rods_flat_normal(v3 P, v3 *n)
{
    if (fabs(P.z - SYNTH_WALL_Z) < ON_SURF) {
        *n = v3_make(0, 0, 1);
        return 1;
    }
    const double lo[3] = {-0.2, 0.0, -0.2}, hi[3] = {0.2, 0.4, 0.2}, q[3] = {P.x, P.y, P.z};
    for (int a = 0; a < 3; a++)
        for (int side = 0; side < 2; side++) {
            if (fabs(q[a] - (side ? hi[a] : lo[a])) >= ON_SURF) continue;
            int inner = 1;
            for (int b = 0; b < 3; b++)
                if (b != a && !(q[b] > lo[b] + EDGE_CLEAR && q[b] < hi[b] - EDGE_CLEAR)) inner = 0;
            if (!inner) return 0;
            double m[3] = {0, 0, 0};
            m[a] = side ? 1 : -1;
            *n = v3_make(m[0], m[1], m[2]);
            return 1;
        }
    return 0;
}

static int setup(void **st)
{
    (void)st;
    return synth_tmpdir("store_prep", tmpdir, sizeof tmpdir, dsdir, sizeof dsdir);
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

/* Write the dataset o describes, `ldir prep` it (defaults; its report in *r), and open the dataset
 * and the store prep wrote: the caller store_close()s and dataset_close()s them. */
static void prep_and_open(const synth_opts *o, prep_report *r, dataset *ds, store *s)
{
    ldir_err e = {0};
    assert_int_equal(synth_dataset_prep(dsdir, o, r, &e), 0);
    assert_int_equal(dataset_open(dsdir, ds, &e), 0);
    char dir[600];
    snprintf(dir, sizeof dir, "%s/%s", dsdir, PREP_DIR);
    assert_int_equal(store_open(dir, s, &e), 0);
}

static void test_prep_stores_sphere_normals(void **st)
{
    (void)st;
    const synth_opts o = {.nv = NV, .w = W, .h = H, .radius = 2.5, .height = SPH_Y, .fov = 40.0,
                          .sparse_every = 4, .fill = synth_fill_raycast, .ctx = &sphere};
    prep_report r;
    dataset ds;
    store s;
    prep_and_open(&o, &r, &ds, &s);
    ldir_err e = {0};
    assert_int_equal(s.flags, STORE_FLAG_NORMALS);
    assert_true(s.npatch > 0);
    long nvalid = 0, known = 0, coverage_known = 0;
    double worst = 0;
    for (uint32_t i = 0; i < s.npatch; i++) {
        store_patch sp;
        assert_int_equal(store_load_patch(&s, i, &sp, &e), 0);
        assert_non_null(sp.normal);
        const cam *c = &ds.views[sp.view].cam;
        for (int b = 0; b < sp.h; b++)
            for (int a = 0; a < sp.w; a++) {
                const size_t k = (size_t)b * sp.w + a;
                const float *n = sp.normal + 3 * k;
                const double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
                if (!sp.valid[k]) {
                    assert_true(len == 0);
                    continue;
                }
                nvalid++;
                if (len == 0) continue; /* unknown (stage 1 found too few neighbours) */
                assert_true(fabs(len - 1) < UNIT_TOL);
                /* the pixel's world point, from the camera of the view it was cut from */
                const v3 P = cam_unproject(c, sp.x0 + a + 0.5, sp.y0 + b + 0.5, sp.depth[k]);
                const v3 g = v3_scale(v3_sub(P, v3_make(0, SPH_Y, 0)), 1.0 / SPH_R);
                const double cosang = (g.x * n[0] + g.y * n[1] + g.z * n[2]) / v3_len(g);
                const double ang = acos(fmin(1.0, cosang)) * 180.0 / LDIR_PI;
                if (ang > worst) worst = ang;
                assert_true(ang < MAX_ANGLE_DEG);
                known++;
                if (sp.flags & STORE_F_COVERAGE) coverage_known++;
            }
        store_patch_free(&sp);
    }
    print_message("sphere: %u patches, %ld valid stored pixels, %ld with a normal (%ld in coverage "
                  "patches), worst %.2f deg from the analytic normal\n",
                  s.npatch, nvalid, known, coverage_known, worst);
    assert_true(nvalid > 0);
    assert_true((double)known >= MIN_KNOWN * (double)nvalid);
    store_close(&s);
    dataset_close(&ds);
}

static void test_prep_rods_normals_every_path(void **st)
{
    (void)st;
    static const synth_scene rods = {synth_rods_cast, synth_rods_rgb_bands};
    const synth_opts o = synth_rods_capture(NV, &rods);
    prep_report r;
    dataset ds;
    store s;
    prep_and_open(&o, &r, &ds, &s);
    assert_true(r.sel_moved + r.sel_found > 0 && r.coverage_patches > 0); /* every path ran */
    ldir_err e = {0};
    long nvalid = 0, known = 0, flat = 0, path_checked[3] = {0, 0, 0};
    double worst = 0;
    for (uint32_t i = 0; i < s.npatch; i++) {
        store_patch sp;
        assert_int_equal(store_load_patch(&s, i, &sp, &e), 0);
        const cam *c = &ds.views[sp.view].cam;
        const v3 eye = cam_center(c);
        const int path = sp.flags & (STORE_F_MOVED | STORE_F_FOUND) ? 1
                         : sp.flags & STORE_F_COVERAGE              ? 2
                                                                    : 0;
        for (int b = 0; b < sp.h; b++)
            for (int a = 0; a < sp.w; a++) {
                const size_t k = (size_t)b * sp.w + a;
                const float *nf = sp.normal + 3 * k;
                const v3 n = v3_make(nf[0], nf[1], nf[2]);
                if (!sp.valid[k]) {
                    assert_true(v3_len(n) == 0);
                    continue;
                }
                nvalid++;
                if (v3_len(n) == 0) continue;
                assert_true(fabs(v3_len(n) - 1) < UNIT_TOL);
                known++;
                const v3 P = cam_unproject(c, sp.x0 + a + 0.5, sp.y0 + b + 0.5, sp.depth[k]);
                assert_true(v3_dot(n, v3_sub(eye, P)) > 0); /* faces its own view's camera */
                v3 g;
                if (!rods_flat_normal(P, &g)) continue;
                const double ang = acos(fmin(1.0, v3_dot(g, n))) * 180.0 / LDIR_PI;
                if (ang > worst) worst = ang;
                assert_true(ang < MAX_ANGLE_DEG);
                flat++;
                path_checked[path]++;
            }
        store_patch_free(&sp);
    }
    print_message("rods: %u patches (%ld moved/found, %ld coverage), %ld valid stored pixels, %ld "
                  "with a normal, %ld on flat faces checked (chosen %ld, moved/found %ld, coverage "
                  "%ld), worst %.2f deg\n", s.npatch, r.sel_moved + r.sel_found, r.coverage_patches,
                  nvalid, known, flat, path_checked[0], path_checked[1], path_checked[2], worst);
    assert_true((double)known >= MIN_KNOWN * (double)nvalid);
    for (int k = 0; k < 3; k++) assert_true(path_checked[k] > 0);
    store_close(&s);
    dataset_close(&ds);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prep_stores_sphere_normals),
        cmocka_unit_test(test_prep_rods_normals_every_path),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
