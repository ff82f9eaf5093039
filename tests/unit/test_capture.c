/* test_capture.c: scanner effects on synthetic G-buffers (analytic), then real captures of a tiny
 * sphere scene: stored points reproject to their pixel centres, depth is their camera depth, an
 * effect-free capture stores the raster's points bit for bit, and truth from a view's camera is
 * that view's colour. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/capture.h"
#include "data/dataset.h"
#include "core/fsutil.h"
#include "eval/truth.h"

#define GW 64
#define GH 48

static char tmpdir[256];

static int setup(void **st)
{
    (void)st;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/ldir_test_capture_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

static const scene_rig RIG = {3.0, 0.5, 30.0, GW, GH, 16, 4};

/* What a raster would deliver for camera c looking at a surface at depth(i) along the optical
 * axis: point on the pixel-centre ray, its depth, a normal facing the camera, a colour. */
static void synth_gbuf(gbuf *g, const cam *c)
{
    ldir_err e = {0};
    assert_int_equal(gbuf_alloc(g, c->w, c->h, &e), 0);
    for (int j = 0; j < c->h; j++)
        for (int i = 0; i < c->w; i++) {
            size_t k = (size_t)j * (size_t)c->w + (size_t)i;
            if (i == 0 && j == 0) continue; /* background */
            double d = 2.0 + 0.01 * i + 0.003 * j;
            v3 p = cam_unproject(c, i + 0.5, j + 0.5, d);
            v3 n = v3_scale(cam_ray_dir(c, i + 0.5, j + 0.5), -1.0);
            g->mask[k] = 1;
            g->depth[k] = (float)d;
            g->pos[3 * k] = (float)p.x;
            g->pos[3 * k + 1] = (float)p.y;
            g->pos[3 * k + 2] = (float)p.z;
            g->nrm[3 * k] = (float)n.x;
            g->nrm[3 * k + 1] = (float)n.y;
            g->nrm[3 * k + 2] = (float)n.z;
            g->rgb[3 * k] = (float)i / GW;
            g->rgb[3 * k + 1] = (float)j / GH;
            g->rgb[3 * k + 2] = 0.25f;
        }
}

static void copy_gbuf(gbuf *dst, const gbuf *src)
{
    ldir_err e = {0};
    assert_int_equal(gbuf_alloc(dst, src->w, src->h, &e), 0);
    size_t n = (size_t)src->w * (size_t)src->h;
    memcpy(dst->rgb, src->rgb, n * 3 * sizeof(float));
    memcpy(dst->pos, src->pos, n * 3 * sizeof(float));
    memcpy(dst->nrm, src->nrm, n * 3 * sizeof(float));
    memcpy(dst->depth, src->depth, n * sizeof(float));
    memcpy(dst->mask, src->mask, n);
}

static void assert_gbuf_equal(const gbuf *a, const gbuf *b)
{
    size_t n = (size_t)a->w * (size_t)a->h;
    assert_memory_equal(a->rgb, b->rgb, n * 3 * sizeof(float));
    assert_memory_equal(a->pos, b->pos, n * 3 * sizeof(float));
    assert_memory_equal(a->nrm, b->nrm, n * 3 * sizeof(float));
    assert_memory_equal(a->depth, b->depth, n * sizeof(float));
    assert_memory_equal(a->mask, b->mask, n);
}

static void test_no_effect_no_change(void **st)
{
    (void)st;
    scene_effects fx = {0};
    cam nom, act;
    ldir_err e = {0};
    assert_int_equal(capture_cameras(&RIG, &fx, 7, 3, 67.5, &nom, &act, &e), 0);
    assert_memory_equal(&nom, &act, sizeof nom);
    gbuf g, ref;
    synth_gbuf(&g, &act);
    copy_gbuf(&ref, &g);
    capture_effects(&fx, 7, 3, &nom, &act, &g);
    assert_gbuf_equal(&g, &ref);
    gbuf_free(&g);
    gbuf_free(&ref);
}

static void test_depth_noise(void **st)
{
    (void)st;
    const double sigma = 0.01;
    scene_effects fx = {.depth_noise = sigma};
    cam nom, act;
    ldir_err e = {0};
    assert_int_equal(capture_cameras(&RIG, &fx, 7, 5, 112.5, &nom, &act, &e), 0);
    assert_memory_equal(&nom, &act, sizeof nom); /* noise does not move the camera */
    gbuf g, ref, again;
    synth_gbuf(&g, &act);
    copy_gbuf(&ref, &g);
    copy_gbuf(&again, &g);
    capture_effects(&fx, 7, 5, &nom, &act, &g);
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int j = 0; j < GH; j++)
        for (int i = 0; i < GW; i++) {
            size_t k = (size_t)j * GW + (size_t)i;
            assert_int_equal(g.mask[k], ref.mask[k]);
            if (!g.mask[k]) continue;
            v3 p = v3_make(g.pos[3 * k], g.pos[3 * k + 1], g.pos[3 * k + 2]);
            double u, v;
            double d = cam_project(&nom, p, &u, &v);
            /* stays on its pixel's ray, Z is its depth */
            assert_true(fabs(u - (i + 0.5)) < 1e-3 && fabs(v - (j + 0.5)) < 1e-3);
            assert_true(fabs(d - g.depth[k]) < 1e-5 * d);
            /* displacement along the ray (distance from the camera centre) */
            v3 p0 = v3_make(ref.pos[3 * k], ref.pos[3 * k + 1], ref.pos[3 * k + 2]);
            v3 o = cam_center(&nom);
            double delta = v3_len(v3_sub(p, o)) - v3_len(v3_sub(p0, o));
            sum += delta;
            sum2 += delta * delta;
            n++;
            /* colour untouched */
            assert_true(g.rgb[3 * k] == ref.rgb[3 * k]);
        }
    double mean = sum / n, sd = sqrt(sum2 / n - mean * mean);
    /* n = 3071: the sample sd is within 4 % of sigma and the mean within 4 sd/sqrt(n) of 0,
     * with overwhelming probability; float storage adds ~1e-7 m, negligible */
    assert_true(fabs(sd - sigma) < 0.04 * sigma);
    assert_true(fabs(mean) < 4 * sigma / sqrt(n));
    /* reproducible: same seed and view give the same noise; another view other noise */
    capture_effects(&fx, 7, 5, &nom, &act, &again);
    assert_gbuf_equal(&g, &again);
    gbuf_free(&again);
    copy_gbuf(&again, &ref);
    capture_effects(&fx, 7, 6, &nom, &act, &again);
    assert_memory_not_equal(again.depth, g.depth, sizeof(float) * GW * GH);
    gbuf_free(&g);
    gbuf_free(&ref);
    gbuf_free(&again);
}

static void test_turntable_jitter(void **st)
{
    (void)st;
    scene_effects fx = {.turntable_jitter = 0.5, .lift_jitter = 0.002};
    ldir_err e = {0};
    int moved = 0;
    for (int id = 0; id < 8; id++) {
        cam nom, act, want;
        double az = id * 22.5;
        assert_int_equal(capture_cameras(&RIG, &fx, 11, id, az, &nom, &act, &e), 0);
        assert_int_equal(cam_turntable(&want, RIG.radius, RIG.height, az, RIG.fov, GW, GH, &e), 0);
        assert_memory_equal(&nom, &want, sizeof nom); /* the stored camera is the nominal one */
        v3 c = cam_center(&act);
        double daz = RAD2DEG(atan2(c.x, c.z)) - az;
        if (daz < -180) daz += 360;
        assert_true(fabs(daz) <= 0.5 + 1e-9);
        assert_true(fabs(c.y - RIG.height) <= 0.002 + 1e-12);
        moved += fabs(daz) > 1e-6;
        /* the actual camera saw P_true; stored = nominal_c2w * actual_w2c * P_true: the point
         * reprojects through the nominal camera to the pixel the actual camera saw it in */
        gbuf g;
        synth_gbuf(&g, &act);
        capture_effects(&fx, 11, id, &nom, &act, &g);
        for (int j = 0; j < GH; j += 7)
            for (int i = 0; i < GW; i += 5) {
                size_t k = (size_t)j * GW + (size_t)i;
                if (!g.mask[k]) continue;
                double u, v;
                double d = cam_project(&nom, v3_make(g.pos[3 * k], g.pos[3 * k + 1], g.pos[3 * k + 2]), &u, &v);
                assert_true(fabs(u - (i + 0.5)) < 1e-3 && fabs(v - (j + 0.5)) < 1e-3);
                assert_true(fabs(d - g.depth[k]) < 1e-5 * d);
                /* the normal still faces the nominal camera along the ray */
                v3 n = v3_make(g.nrm[3 * k], g.nrm[3 * k + 1], g.nrm[3 * k + 2]);
                v3 r = cam_ray_dir(&nom, i + 0.5, j + 0.5);
                assert_true(v3_dot(n, r) < -0.9999);
            }
        gbuf_free(&g);
    }
    assert_true(moved >= 7);
}

static void test_grazing_dropout(void **st)
{
    (void)st;
    scene_effects fx = {.grazing_dropout = 60.0};
    cam nom, act;
    ldir_err e = {0};
    assert_int_equal(capture_cameras(&RIG, &fx, 1, 0, 0.0, &nom, &act, &e), 0);
    gbuf g, ref;
    synth_gbuf(&g, &act);
    /* tilt each pixel's normal away from the ray by an angle that grows with the column:
     * theta = 2 i degrees (0..126) about an axis perpendicular to the ray */
    for (int j = 0; j < GH; j++)
        for (int i = 0; i < GW; i++) {
            size_t k = (size_t)j * GW + (size_t)i;
            v3 back = v3_scale(cam_ray_dir(&act, i + 0.5, j + 0.5), -1.0);
            v3 side = v3_norm(v3_cross(back, v3_make(0, 1, 0)));
            double t = DEG2RAD(2.0 * i + 0.5); /* never exactly at the threshold */
            v3 n = v3_add(v3_scale(back, cos(t)), v3_scale(side, sin(t)));
            g.nrm[3 * k] = (float)n.x;
            g.nrm[3 * k + 1] = (float)n.y;
            g.nrm[3 * k + 2] = (float)n.z;
        }
    copy_gbuf(&ref, &g);
    capture_effects(&fx, 1, 0, &nom, &act, &g);
    for (int j = 0; j < GH; j++)
        for (int i = 0; i < GW; i++) {
            size_t k = (size_t)j * GW + (size_t)i;
            if (!ref.mask[k]) continue;
            int oblique = 2.0 * i + 0.5 > 60.0;
            assert_int_equal(g.mask[k], !oblique);
            if (oblique) {
                assert_true(g.depth[k] == 0 && g.pos[3 * k] == 0 && g.rgb[3 * k] == 0);
            } else { /* kept pixels are untouched */
                assert_true(g.depth[k] == ref.depth[k]);
                assert_memory_equal(g.pos + 3 * k, ref.pos + 3 * k, 3 * sizeof(float));
                assert_memory_equal(g.rgb + 3 * k, ref.rgb + 3 * k, 3 * sizeof(float));
            }
        }
    gbuf_free(&g);
    gbuf_free(&ref);
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static const char *SPHERE =
    "name cap_sphere\n"
    "light 0.3 0.8 0.5\n"
    "material check color 0.9 0.9 0.9 texture checker 0.1 0.1 0.1 0.1\n"
    "sphere center 0 0.5 0 radius 0.5 material check\n"
    "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 6 sparse_every 3\n";

/* Capture SPHERE (+ extra lines) into tmpdir/name; returns the opened dataset. */
static void capture_scene(const char *name, const char *extra, dataset *ds, char *scene_path,
                          size_t n)
{
    char out[512], text[2048];
    snprintf(scene_path, n, "%s/%s.scene", tmpdir, name);
    snprintf(out, sizeof out, "%s/%s", tmpdir, name);
    snprintf(text, sizeof text, "%s%s", SPHERE, extra);
    write_file(scene_path, text);
    capture_opts o = {.analytic_normals = 1};
    capture_stats cst;
    ldir_err e = {0};
    if (capture_run(scene_path, out, &o, &cst, &e)) fail_msg("capture: %s", e.msg);
    assert_int_equal(cst.nviews, 6);
    assert_int_equal(cst.nsparse, 2);
    assert_true(cst.bytes_dense > cst.bytes_sparse && cst.bytes_sparse > 0);
    if (dataset_open(out, ds, &e)) fail_msg("open: %s", e.msg);
}

static void check_geometry(const dataset *ds)
{
    ldir_err e = {0};
    int nvalid = 0;
    for (int v = 0; v < ds->nviews; v++) {
        dataset_pixels px;
        assert_int_equal(dataset_load_view(ds, v, &px, &e), 0);
        const cam *c = &ds->views[v].cam;
        for (int j = 0; j < px.h; j++)
            for (int i = 0; i < px.w; i++) {
                size_t k = (size_t)j * (size_t)px.w + (size_t)i;
                if (!px.valid[k]) continue;
                nvalid++;
                double u, vv;
                double d = cam_project(c, v3_make(px.pos[3 * k], px.pos[3 * k + 1], px.pos[3 * k + 2]), &u, &vv);
                if (fabs(u - (i + 0.5)) > 0.01 || fabs(vv - (j + 0.5)) > 0.01)
                    fail_msg("view %d pixel (%d, %d) reprojects to (%.4f, %.4f)", v, i, j, u, vv);
                assert_true(fabs(d - px.depth[k]) <= 1e-5 * d);
            }
        dataset_pixels_free(&px);
    }
    assert_true(nvalid > 100 * ds->nviews); /* the sphere is seen */
}

static void test_capture_sphere(void **st)
{
    (void)st;
    dataset ds;
    char scene_path[512];
    capture_scene("plain", "", &ds, scene_path, sizeof scene_path);
    assert_int_equal(ds.nviews, 6);
    assert_true(ds.views[0].sparse && ds.views[3].sparse && !ds.views[1].sparse);
    for (int i = 0; i < 6; i++) assert_true(ds.views[i].azimuth == i * 60.0);
    check_geometry(&ds);
    /* no effect named: stored pixels are exactly what the raster computes for that camera;
     * and the truth renderer from a view's own camera gives that view's colour */
    scene s;
    raster *r;
    ldir_err e = {0};
    assert_int_equal(scene_load(scene_path, &s, &e), 0);
    assert_int_equal(raster_create(&r, &s, &e), 0);
    gbuf g;
    assert_int_equal(gbuf_alloc(&g, 64, 48, &e), 0);
    for (int v = 0; v < ds.nviews; v += 3) {
        dataset_pixels px;
        assert_int_equal(dataset_load_view(&ds, v, &px, &e), 0);
        assert_int_equal(raster_render(r, &ds.views[v].cam, &g, &e), 0);
        assert_memory_equal(px.valid, g.mask, 64 * 48);
        assert_memory_equal(px.pos, g.pos, 64 * 48 * 3 * sizeof(float));
        assert_memory_equal(px.depth, g.depth, 64 * 48 * sizeof(float));
        img t;
        assert_int_equal(truth_image(&g, &t, &e), 0);
        for (int k = 0; k < 64 * 48; k++) {
            assert_true(t.px[5 * k + 3] == (float)px.valid[k]);
            for (int c = 0; c < 3; c++)
                assert_true(fabsf(t.px[5 * k + c] - px.rgb[3 * k + c]) <= 2.0f / 255.0f);
            assert_true(t.px[5 * k + 4] == px.depth[k]);
        }
        img_free(&t);
        dataset_pixels_free(&px);
    }
    gbuf_free(&g);
    raster_destroy(r);
    scene_free(&s);
    /* grazing dropout removes a rim of the sphere and nothing else */
    dataset drop;
    const dataset *plainp = &ds;
    char p2[512];
    capture_scene("drop", "effect grazing_dropout 70\n", &drop, p2, sizeof p2);
    dataset_pixels a, b;
    assert_int_equal(dataset_load_view(plainp, 2, &a, &e), 0);
    assert_int_equal(dataset_load_view(&drop, 2, &b, &e), 0);
    int lost = 0;
    for (int k = 0; k < 64 * 48; k++) {
        assert_true(b.valid[k] <= a.valid[k]);
        if (!a.valid[k]) continue;
        v3 n = v3_make(a.nrm[3 * k], a.nrm[3 * k + 1], a.nrm[3 * k + 2]);
        v3 p = v3_make(a.pos[3 * k], a.pos[3 * k + 1], a.pos[3 * k + 2]);
        v3 back = v3_norm(v3_sub(cam_center(&plainp->views[2].cam), p));
        double ang = RAD2DEG(acos(fmin(1.0, v3_dot(n, back))));
        if (fabs(ang - 70) > 0.01) assert_int_equal(b.valid[k], ang <= 70);
        lost += a.valid[k] && !b.valid[k];
    }
    assert_true(lost > 0);
    dataset_pixels_free(&a);
    dataset_pixels_free(&b);
    dataset_close(&drop);
    dataset_close(&ds);
}

static void test_capture_effects(void **st)
{
    (void)st;
    dataset ds;
    char scene_path[512];
    capture_scene("jitter", "seed 42\neffect turntable_jitter 0.2\neffect lift_jitter 0.002\n"
                  "effect depth_noise 0.001\n", &ds, scene_path, sizeof scene_path);
    ldir_err e = {0};
    /* views.txt keeps the nominal cameras */
    for (int i = 0; i < ds.nviews; i++) {
        cam want;
        assert_int_equal(cam_turntable(&want, 3, 0.5, i * 60.0, 30, 64, 48, &e), 0);
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) assert_true(ds.views[i].cam.w2c.m[r][c] == want.w2c.m[r][c]);
    }
    check_geometry(&ds);
    dataset_close(&ds);
}

static void test_capture_failure_leaves_nothing(void **st)
{
    (void)st;
    char scene_path[512], out[512];
    snprintf(scene_path, sizeof scene_path, "%s/bad.scene", tmpdir);
    snprintf(out, sizeof out, "%s/bad", tmpdir);
    write_file(scene_path, "name bad\nsphere center 0 0 0 radius 1 material nope\n");
    capture_opts o = {0};
    capture_stats cst;
    ldir_err e = {0};
    assert_int_not_equal(capture_run(scene_path, out, &o, &cst, &e), 0);
    assert_false(fs_exists(out));
    /* cancelled: LDIR_EINTERRUPTED and no dataset, no temporary folder either */
    volatile sig_atomic_t cancel = 1;
    o.cancel = &cancel;
    snprintf(scene_path, sizeof scene_path, "%s/ok.scene", tmpdir);
    write_file(scene_path, SPHERE);
    assert_int_equal(capture_run(scene_path, out, &o, &cst, &e), LDIR_EINTERRUPTED);
    assert_false(fs_exists(out));
    char tmp[600];
    assert_int_equal(fs_tmp_name(out, tmp, sizeof tmp, &e), 0);
    assert_false(fs_exists(tmp));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_no_effect_no_change),
        cmocka_unit_test(test_depth_noise),
        cmocka_unit_test(test_turntable_jitter),
        cmocka_unit_test(test_grazing_dropout),
        cmocka_unit_test(test_capture_sphere),
        cmocka_unit_test(test_capture_effects),
        cmocka_unit_test(test_capture_failure_leaves_nothing),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
