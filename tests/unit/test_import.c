/* test_import.c: captures in other tools' formats (capture/import.h, transforms.h, colmap.h,
 * turntable.h). A synthetic ldir capture (synth_dataset.h's rods scene) is written out as a
 * Blender-style transforms.json (Z up, shifted, turned) and as a COLMAP model with binary depth
 * maps; importing either must give back the capture's circle, cameras, points and renders. The
 * turntable fit and the parsers' refusals are checked on hand-made inputs. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "capture/colmap.h"
#include "capture/import.h"
#include "capture/srcpath.h"
#include "capture/transforms.h"
#include "capture/turntable.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "render/frame.h"
#include "synth_dataset.h"

#define NV 16
#define NV2 8           /* views of the second circle of test_two_circles */

static char tmpdir[256], dsdir[512];
static dataset orig;
static const synth_scene rods = {synth_rods_cast, synth_rods_rgb_smooth};

/* The source's world: p_src = S p_ldir (Blender-like: Z up, turned 17 degrees, shifted across
 * the axis; a shift along it cannot be told from the cameras, the import keeps the source's
 * heights). */
static m4 source_of_ldir(void)
{
    return m4_mul(m4_translate(v3_make(0.3, -0.2, 0)),
                  m4_mul(m4_rotate_x(DEG2RAD(90)), m4_rotate_y(DEG2RAD(17))));
}

static int setup(void **st)
{
    (void)st;
    if (synth_tmpdir("import", tmpdir, sizeof tmpdir, dsdir, sizeof dsdir)) return -1;
    synth_opts o = synth_rods_capture(NV, &rods);
    o.w = 48;
    o.h = 36;
    synth_dataset_write(dsdir, &o);
    ldir_err e = {0};
    if (dataset_open(dsdir, &orig, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return -1;
    }
    return 0;
}

static int teardown(void **st)
{
    (void)st;
    return synth_dataset_done(&orig, tmpdir);
}

static void expect_error(int rc, const ldir_err *e, int code, const char *part)
{
    if (rc != code || !strstr(e->msg, part))
        fprintf(stderr, "got %d '%s', expected %d with '%s'\n", rc, e->msg, code, part);
    assert_int_equal(rc, code);
    assert_non_null(strstr(e->msg, part));
}

/* ---- turntable_fit ---- */

/* The capture's cameras moved into the source world S. */
static void source_cams(const dataset *ds, m4 S, cam *out)
{
    const m4 Si = m4_rigid_inverse(S);
    for (int i = 0; i < ds->nviews; i++) {
        out[i] = ds->views[i].cam;
        cam_set_pose(&out[i], m4_mul(ds->views[i].cam.w2c, Si));
    }
}

static void assert_m4_near(m4 a, m4 b, double tol)
{
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            if (fabs(a.m[r][c] - b.m[r][c]) > tol)
                fprintf(stderr, "[%d][%d]: %.17g vs %.17g\n", r, c, a.m[r][c], b.m[r][c]);
            assert_true(fabs(a.m[r][c] - b.m[r][c]) <= tol);
        }
}

static const char *const NAMES[] = {"v0", "v1", "v2", "v3", "v4", "v5", "v6", "v7", "v8", "v9",
                                    "v10", "v11", "v12", "v13", "v14", "v15", "v16", "v17",
                                    "v18", "v19", "v20", "v21", "v22", "v23"};

/* In source order starting at view 0, the fit gives back S^-1 and the capture's own circle. */
static void test_fit_recovers_frame(void **st)
{
    (void)st;
    cam c[NV];
    const m4 S = source_of_ldir();
    source_cams(&orig, S, c);
    turntable t;
    ldir_err e = {0};
    const turntable_opts o = {.sparse_every = 4};
    assert_int_equal(turntable_fit(c, NAMES, NV, "src", &o, &t, &e), 0);
    assert_int_equal(t.ncircles, 1);
    assert_true(fabs(t.circles[0].radius - SYNTH_RODS_RADIUS) < 1e-9);
    assert_true(fabs(t.circles[0].height - SYNTH_RODS_HEIGHT) < 1e-9);
    assert_int_equal(t.circles[0].dense, NV);
    assert_m4_near(t.source, m4_rigid_inverse(S), 1e-9);
    for (int k = 0; k < NV; k++) {
        assert_int_equal(t.order[k], k);
        assert_true(fabs(t.azimuth[k] - orig.views[k].azimuth) < 1e-9);
        assert_int_equal(t.sparse[k], k % 4 == 0);
    }
    turntable_free(&t);
}

/* Shuffled and running the other way round: the views come out ordered by ldir azimuth, each
 * mapped camera on the nominal one, the first source view at azimuth 0. */
static void test_fit_orders_views(void **st)
{
    (void)st;
    cam c[NV], src[NV];
    source_cams(&orig, source_of_ldir(), src);
    for (int i = 0; i < NV; i++) c[i] = src[(5 + 3 * NV - 3 * i) % NV]; /* 5, 2, 15, 12, ... */
    turntable t;
    ldir_err e = {0};
    assert_int_equal(turntable_fit(c, NAMES, NV, "src", NULL, &t, &e), 0);
    assert_int_equal(t.circles[0].sparse_every, TURNTABLE_SPARSE_DEFAULT);
    assert_int_equal(t.order[0], 0);
    const m4 back = m4_rigid_inverse(t.source);
    for (int k = 0; k < NV; k++) {
        assert_true(fabs(t.azimuth[k] - k * 360.0 / NV) < 1e-9);
        cam want;
        assert_int_equal(cam_turntable(&want, SYNTH_RODS_RADIUS, SYNTH_RODS_HEIGHT, t.azimuth[k],
                                       SYNTH_RODS_FOV, 48, 36, &e), 0);
        assert_m4_near(m4_mul(c[t.order[k]].w2c, back), want.w2c, 1e-9);
    }
    turntable_free(&t);
}

/* Two rings at different heights (and radii), the upper one offset by 10 degrees. */
static void test_two_circles(void **st)
{
    (void)st;
    cam c[NV + NV2];
    ldir_err e = {0};
    const m4 S = source_of_ldir();
    for (int i = 0; i < NV + NV2; i++) {
        const int up = i >= NV;
        const double az = up ? 10 + (i - NV) * 360.0 / NV2 : i * 360.0 / NV;
        cam l;
        assert_int_equal(cam_turntable(&l, up ? 2.0 : 2.5, up ? 1.3 : 0.4, az, 40, 32, 24, &e), 0);
        c[(i * 7) % (NV + NV2)] = l; /* interleaved: 7 is prime to 24 */
        cam_set_pose(&c[(i * 7) % (NV + NV2)], m4_mul(l.w2c, m4_rigid_inverse(S)));
    }
    turntable t;
    assert_int_equal(turntable_fit(c, NAMES, NV + NV2, "src", NULL, &t, &e), 0);
    assert_int_equal(t.ncircles, 2);
    assert_true(fabs(t.circles[0].height - 0.4) < 1e-9 && fabs(t.circles[1].height - 1.3) < 1e-9);
    assert_true(fabs(t.circles[0].radius - 2.5) < 1e-9 && fabs(t.circles[1].radius - 2.0) < 1e-9);
    assert_int_equal(t.circles[1].dense, NV2);
    for (int k = 0; k < NV + NV2; k++) {
        assert_int_equal(t.circle[k], k >= NV);
        const double want = k < NV ? k * 360.0 / NV : 10 + (k - NV) * 360.0 / NV2;
        assert_true(fabs(t.azimuth[k] - want) < 1e-9);
    }
    turntable_free(&t);
}

/* Cameras above the object looking down at it (a tilt of 20 degrees): their up vectors lean
 * inward, the mean over the turn is still the axis. */
static void test_fit_cameras_looking_down(void **st)
{
    (void)st;
    cam c[NV];
    ldir_err e = {0};
    const m4 Si = m4_rigid_inverse(source_of_ldir());
    const double R = 2.5, H = 0.4 + R * tan(DEG2RAD(20));
    for (int i = 0; i < NV; i++) {
        const double a = DEG2RAD(i * 360.0 / NV);
        assert_int_equal(cam_look_at(&c[i], v3_make(R * sin(a), H, R * cos(a)), v3_make(0, 0.4, 0), 40,
                                     48, 36, &e), 0);
        cam_set_pose(&c[i], m4_mul(c[i].w2c, Si));
    }
    turntable t;
    assert_int_equal(turntable_fit(c, NAMES, NV, "src", NULL, &t, &e), 0);
    assert_int_equal(t.ncircles, 1);
    assert_true(fabs(t.circles[0].radius - R) < 1e-9 && fabs(t.circles[0].height - H) < 1e-9);
    assert_m4_near(t.source, Si, 1e-9);
    assert_true(t.worst_look_deg < 1e-6 && t.worst_roll_deg < 1e-6);
    turntable_free(&t);
}

typedef enum { BAD_RADIUS, BAD_HEIGHT, BAD_LOOK, BAD_ROLL, BAD_SPACING, BAD_DOUBLE } bad_kind;

/* View 6 of the capture, spoilt. */
static void spoil(cam *c, bad_kind k)
{
    ldir_err e = {0};
    const double az = 6 * 360.0 / NV;
    switch (k) {
    case BAD_RADIUS: cam_turntable(c, SYNTH_RODS_RADIUS * 1.02, SYNTH_RODS_HEIGHT, az, 40, 48, 36, &e); break;
    case BAD_HEIGHT: cam_turntable(c, SYNTH_RODS_RADIUS, SYNTH_RODS_HEIGHT + 0.05, az, 40, 48, 36, &e); break;
    case BAD_LOOK: cam_set_pose(c, m4_mul(m4_rotate_y(DEG2RAD(2)), c->w2c)); break;
    case BAD_ROLL: cam_set_pose(c, m4_mul(m4_rotate_z(DEG2RAD(2)), c->w2c)); break;
    case BAD_SPACING: cam_turntable(c, SYNTH_RODS_RADIUS, SYNTH_RODS_HEIGHT, az + 7, 40, 48, 36, &e); break;
    case BAD_DOUBLE: cam_turntable(c, SYNTH_RODS_RADIUS, SYNTH_RODS_HEIGHT, az + 22.5, 40, 48, 36, &e); break;
    }
    assert_int_equal(e.code, 0);
}

static void test_fit_refusals(void **st)
{
    (void)st;
    static const char *const want[] = {"v6 is off its circle by 1.6", "v6 is off its circle's height",
                                       "v6 does not look at the axis: 2 degrees",
                                       "v6 is rolled 1.88 degrees", "v6 is 6.77 degrees off its azimuth slot",
                                       "v6 and v7 sit at the same azimuth"};
    for (int k = BAD_RADIUS; k <= BAD_DOUBLE; k++) {
        cam c[NV];
        for (int i = 0; i < NV; i++) c[i] = orig.views[i].cam;
        spoil(&c[6], (bad_kind)k);
        turntable t;
        ldir_err e = {0};
        expect_error(turntable_fit(c, NAMES, NV, "src", NULL, &t, &e), &e, LDIR_EDEGENERATE, want[k]);
        assert_non_null(strstr(e.msg, "tolerance") ? e.msg : strstr(e.msg, "unevenly"));
        assert_null(t.order);
    }
    { /* --tolerance 3.5: the view 1.6 % off its circle passes (1.75 %), 2 degrees off the axis not */
        cam c[NV];
        for (int i = 0; i < NV; i++) c[i] = orig.views[i].cam;
        spoil(&c[6], BAD_RADIUS);
        turntable t;
        ldir_err e = {0};
        const turntable_opts o = {.tolerance = 3.5};
        assert_int_equal(turntable_fit(c, NAMES, NV, "src", &o, &t, &e), 0);
        assert_true(t.worst_radial > 0.015 && t.worst_radial < 0.0175);
        turntable_free(&t);
        c[6] = orig.views[6].cam;
        spoil(&c[6], BAD_LOOK);
        expect_error(turntable_fit(c, NAMES, NV, "src", &o, &t, &e), &e, LDIR_EDEGENERATE,
                     "v6 does not look at the axis: 2 degrees off (tolerance 1.75)");
    }
    { /* views only: the refusal is kept as a note, the views get their measured azimuths */
        cam c[NV];
        for (int i = 0; i < NV; i++) c[i] = orig.views[i].cam;
        spoil(&c[6], BAD_SPACING); /* 7 degrees on: 142 instead of 135 */
        turntable t;
        ldir_err e = {0};
        const turntable_opts o = {.views_only = 1};
        assert_int_equal(turntable_fit(c, NAMES, NV, "src", &o, &t, &e), 0);
        assert_true(t.views_only);
        assert_non_null(strstr(t.note, "v6 is 6.77 degrees off its azimuth slot"));
        for (int k = 1; k < NV; k++) assert_true(t.azimuth[k] > t.azimuth[k - 1]);
        assert_int_equal(t.order[6], 6);
        assert_true(fabs(t.azimuth[6] - t.azimuth[5] - 29.5) < 1e-9);
        assert_true(fabs(t.azimuth[7] - t.azimuth[6] - 15.5) < 1e-9);
        turntable_free(&t);
    }
    cam c[2] = {orig.views[0].cam, orig.views[1].cam};
    turntable t;
    ldir_err e = {0};
    expect_error(turntable_fit(c, NAMES, 2, "src", NULL, &t, &e), &e, LDIR_EDEGENERATE, "2 views");
}

/* ---- transforms.json ---- */

static int parse(const char *json, import_set *s, ldir_err *e)
{
    memset(e, 0, sizeof *e);
    return transforms_parse(json, strlen(json), "in/transforms.json", "in", NULL, NULL, 0, s, e);
}

#define FRAME0 "{\"file_path\": \"a\", \"depth_file_path\": \"d/a.exr\", \"transform_matrix\": "
#define IDENT "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"

static void test_transforms_fields(void **st)
{
    (void)st;
    import_set s;
    ldir_err e;
    assert_int_equal(parse("{\"camera_angle_x\": 1.0, \"w\": 40, \"h\": 30, \"frames\": [" FRAME0
                           "[[1,0,0,1],[0,1,0,2],[0,0,1,3],[0,0,0,1]]}]}", &s, &e), 0);
    assert_int_equal(s.n, 1);
    const import_view *v = &s.v[0];
    assert_true(fabs(v->cam.fx - 20 / tan(0.5)) < 1e-9 && v->cam.fy == v->cam.fx);
    assert_true(v->cam.cx == 20 && v->cam.cy == 15 && v->cam.w == 40 && v->cam.h == 30);
    assert_string_equal(v->color, "in/a");
    assert_string_equal(v->depth, "in/d/a.exr");
    /* OpenGL camera axes: the identity camera looks down world -Z with +Y up */
    const v3 f = m4_mul_dir(v->cam.c2w, v3_make(0, 0, 1)), d = m4_mul_dir(v->cam.c2w, v3_make(0, 1, 0));
    assert_true(f.z < -0.999999 && d.y < -0.999999);
    const v3 c = cam_center(&v->cam);
    assert_true(c.x == 1 && c.y == 2 && c.z == 3);
    import_set_free(&s);
    /* fl_x etc. at the top, overridden per frame */
    assert_int_equal(parse("{\"fl_x\": 50, \"fl_y\": 55, \"cx\": 19.5, \"cy\": 14, \"w\": 40, \"h\": 30,"
                           " \"camera_model\": \"OPENCV\", \"k1\": 0, \"frames\": [" FRAME0 IDENT
                           "}, {\"fl_x\": 60, \"file_path\": \"b\", \"depth_file_path\": \"b.exr\","
                           " \"transform_matrix\": " IDENT "}]}", &s, &e), 0);
    assert_int_equal(s.n, 2);
    assert_true(s.v[0].cam.fx == 50 && s.v[0].cam.fy == 55 && s.v[0].cam.cx == 19.5 && s.v[0].cam.cy == 14);
    assert_true(s.v[1].cam.fx == 60 && s.v[1].cam.fy == 55);
    import_set_free(&s);
}

static void test_transforms_refusals(void **st)
{
    (void)st;
    static const struct {
        const char *json;
        int code;
        const char *msg;
    } bad[] = {
        {"{\n  \"frames\": [\n    {\"file_path\" 1}]}", LDIR_ESYNTAX, "in/transforms.json:3:18: JSON does not parse"},
        {"[1, 2]", LDIR_EFORMAT, "expected a JSON object"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": NaN}", LDIR_ESYNTAX, ":1:26: JSON does not parse here (a NaN"},
        {"{\"fl_x\": -Infinity}", LDIR_ESYNTAX, ":1:10: JSON does not parse here (a NaN or infinite"},
        {"{\"w\": 4}", LDIR_EFORMAT, "frames: missing"},
        {"{\"frames\": []}", LDIR_EFORMAT, "frames: empty"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 3, \"frames\": [{\"file_path\": \"a\", \"transform_matrix\": " IDENT "}]}",
         LDIR_EFORMAT, "frames[0].depth_file_path: missing"},
        {"{\"frames\": [" FRAME0 IDENT "}]}", LDIR_EFORMAT, "frames[0]: no w and h"},
        {"{\"w\": 4, \"h\": 4, \"frames\": [" FRAME0 IDENT "}]}", LDIR_EFORMAT, "needs camera_angle_x or fl_x"},
        {"{\"w\": 4, \"h\": 4, \"camera_angle_x\": 4, \"frames\": [" FRAME0 IDENT "}]}", LDIR_ERANGE, "not in (0, pi)"},
        {"{\"w\": 4.5, \"h\": 4, \"fl_x\": 3, \"frames\": [" FRAME0 IDENT "}]}", LDIR_ERANGE, "w 4.5 is not a whole number"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 1e999, \"frames\": [" FRAME0 IDENT "}]}", LDIR_ERANGE, "fl_x must be a finite number"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 3, \"camera_model\": \"OPENCV_FISHEYE\", \"frames\": [" FRAME0 IDENT "}]}",
         LDIR_EFORMAT, "frames[0]: unknown camera_model 'OPENCV_FISHEYE'"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 3, \"k1\": 0.1, \"frames\": [" FRAME0 IDENT "}]}", LDIR_EFORMAT, "distortion k1"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 3, \"frames\": [" FRAME0 "[[1,0,0,0],[0,1,0,0],[0,0,1,0]]}]}",
         LDIR_EFORMAT, "frames[0].transform_matrix: expected 4 rows of 4 numbers"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 3, \"frames\": [" FRAME0 "[[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,1]]}]}",
         LDIR_EDEGENERATE, "frames[0].transform_matrix is not rigid"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 3, \"frames\": [" FRAME0 "[[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}",
         LDIR_EDEGENERATE, "or a mirror"},
        {"{\"w\": 4, \"h\": 4, \"fl_x\": 3, \"frames\": [" FRAME0 "[[1,0,0,-1e999],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}",
         LDIR_ERANGE, "entry 3 is not a finite number"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        import_set s;
        ldir_err e;
        expect_error(parse(bad[k].json, &s, &e), &e, bad[k].code, bad[k].msg);
        assert_null(s.v);
        assert_int_equal(s.n, 0);
    }
}

/* ---- whole imports against the capture ---- */

/* View i's colour (PNG for even i: sRGB, 8 bits; EXR for odd i) and depth EXR (channel named
 * after i; no surface as 0, inf, 1e10 or NaN) into folder dir as NNNN.png|exr, NNNN.depth.exr. */
static void write_view_files(const char *dir, int i, const char *depth_name)
{
    ldir_err e = {0};
    dataset_pixels px;
    assert_int_equal(dataset_load_view(&orig, i, &px, &e), 0);
    static const char *const rgba[] = {"R", "G", "B", "A"};
    const char *dn[1] = {depth_name};
    img c, d;
    assert_int_equal(img_alloc(&c, px.w, px.h, 4, rgba, &e), 0);
    assert_int_equal(img_alloc(&d, px.w, px.h, 1, dn, &e), 0);
    static const float nothing[4] = {0, INFINITY, 1e10f, NAN};
    for (int k = 0; k < px.w * px.h; k++) {
        for (int ch = 0; ch < 3; ch++)
            c.px[4 * k + ch] = px.rgb[3 * k + ch]; /* img_write encodes a PNG as sRGB */
        c.px[4 * k + 3] = 1; /* opaque: validity comes from the depth */
        d.px[k] = px.valid[k] ? px.depth[k] : nothing[(i + k) % 4];
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/%04d.%s", dir, i, i % 2 ? "exr" : "png");
    assert_int_equal(img_write(path, &c, NULL, &e), 0);
    snprintf(path, sizeof path, "%s/%04d.depth.exr", dir, i);
    assert_int_equal(img_write(path, &d, NULL, &e), 0);
    img_free(&c);
    img_free(&d);
    dataset_pixels_free(&px);
}

/* The capture as a transforms.json in src/ (source world S, source view i = capture view i). */
static void write_transforms(const char *src)
{
    ldir_err e = {0};
    assert_int_equal(fs_mkdirs(src, &e), 0);
    char path[1024];
    snprintf(path, sizeof path, "%s/transforms.json", src);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    const cam *c0 = &orig.views[0].cam;
    fprintf(f, "{\n  \"camera_angle_x\": %.17g,\n  \"w\": %d, \"h\": %d,\n  \"frames\": [\n",
            2 * atan(0.5 * c0->w / c0->fx), c0->w, c0->h);
    static const char *const depth_names[] = {"Z", "ViewLayer.Depth.Z", "V", "depth"};
    const m4 S = source_of_ldir();
    for (int i = 0; i < orig.nviews; i++) {
        write_view_files(src, i, depth_names[i % 4]);
        m4 g = m4_mul(S, orig.views[i].cam.c2w); /* ldir camera axes -> OpenGL's */
        for (int r = 0; r < 3; r++)
            for (int k = 1; k < 3; k++) g.m[r][k] = -g.m[r][k];
        fprintf(f, "    {\"file_path\": \"./%04d%s\", \"depth_file_path\": \"%04d.depth.exr\",\n"
                   "     \"transform_matrix\": [",
                i, i % 2 ? ".exr" : "", i); /* PNGs named without extension (NeRF synthetic) */
        for (int r = 0; r < 4; r++)
            fprintf(f, "[%.17g, %.17g, %.17g, %.17g]%s", g.m[r][0], g.m[r][1], g.m[r][2], g.m[r][3],
                    r < 3 ? ", " : "");
        fprintf(f, "]}%s\n", i + 1 < orig.nviews ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
    assert_int_equal(fclose(f), 0);
}

/* The imported dataset at dir equals the capture: circle, cameras, pixels. */
static void check_against_capture(const char *dir, double rgb_tol)
{
    dataset ds;
    ldir_err e = {0};
    assert_int_equal(dataset_open(dir, &ds, &e), 0);
    assert_int_equal(ds.nviews, NV);
    assert_int_equal(ds.ncircles, 1);
    assert_true(ds.has_source);
    assert_m4_near(ds.source, m4_rigid_inverse(source_of_ldir()), 1e-9);
    assert_true(fabs(ds.circles[0].radius - SYNTH_RODS_RADIUS) < 1e-9);
    assert_true(fabs(ds.circles[0].height - SYNTH_RODS_HEIGHT) < 1e-9);
    assert_int_equal(ds.circles[0].sparse_every, 4);
    size_t nvalid = 0;
    for (int i = 0; i < NV; i++) {
        const cam *a = &ds.views[i].cam, *b = &orig.views[i].cam;
        assert_true(fabs(ds.views[i].azimuth - orig.views[i].azimuth) < 1e-9);
        assert_int_equal(ds.views[i].sparse, orig.views[i].sparse);
        assert_true(fabs(a->fx - b->fx) < 1e-9 && fabs(a->cy - b->cy) < 1e-9);
        assert_m4_near(a->w2c, b->w2c, 1e-9);
        dataset_pixels p, q;
        assert_int_equal(dataset_load_view(&ds, i, &p, &e), 0);
        assert_int_equal(dataset_load_view(&orig, i, &q, &e), 0);
        for (int k = 0; k < p.w * p.h; k++) {
            assert_int_equal(p.valid[k], q.valid[k]);
            if (!q.valid[k]) continue;
            nvalid++;
            assert_true(p.depth[k] == q.depth[k]);
            for (int ch = 0; ch < 3; ch++) {
                assert_true(fabsf(p.pos[3 * k + ch] - q.pos[3 * k + ch]) < 1e-5f);
                assert_true(fabsf(p.rgb[3 * k + ch] - q.rgb[3 * k + ch]) <= (i % 2 ? 0 : rgb_tol));
            }
        }
        dataset_pixels_free(&p);
        dataset_pixels_free(&q);
    }
    assert_true(nvalid > (size_t)NV * 48 * 36 / 4); /* the test saw surfaces */
    dataset_close(&ds);
}

/* Dense-mode frames of an orbit between the views from both datasets: the same pictures. */
static void check_renders(const char *dir)
{
    dataset ds;
    ldir_err e = {0};
    assert_int_equal(dataset_open(dir, &ds, &e), 0);
    static const char *text = "res 48 36\nfov 40\norbit radius 2.7 height 0.5 from 7 step 11 frames 3\n";
    campath p;
    assert_int_equal(path_parse("t.path", text, strlen(text), &p, &e), 0);
    const frame_opts o = {.mode = FRAME_DENSE};
    frame_renderer ra, rb;
    warp_out fa = {0}, fb = {0};
    assert_int_equal(frame_init(&ra, &ds, &p, &o, &e), 0);
    assert_int_equal(frame_init(&rb, &orig, &p, &o, &e), 0);
    assert_int_equal(warp_out_init(&fa, ra.w, ra.h, &e), 0);
    assert_int_equal(warp_out_init(&fb, rb.w, rb.h, &e), 0);
    for (long k = 0; k < p.nframes; k++) {
        frame_stats sa, sb;
        assert_int_equal(frame_render(&ra, k, &fa, &sa, &e), 0);
        assert_int_equal(frame_render(&rb, k, &fb, &sb, &e), 0);
        int covered = 0, differ = 0;
        double worst = 0;
        for (int j = 0; j < fa.w * fa.h; j++) {
            covered += fb.a[j] > 0;
            if ((fa.a[j] > 0) != (fb.a[j] > 0)) differ++;
            else if (fb.a[j] > 0)
                for (int ch = 0; ch < 3; ch++)
                    worst = fmax(worst, fabs(fa.rgb[3 * j + ch] - fb.rgb[3 * j + ch]));
        }
        assert_true(covered > fa.w * fa.h / 4);
        assert_true(differ <= fa.w * fa.h / 500);
        assert_true(worst < 0.02);
    }
    warp_out_free(&fa);
    warp_out_free(&fb);
    frame_free(&ra);
    frame_free(&rb);
    path_free(&p);
    dataset_close(&ds);
}

static void test_transforms_round_trip(void **st)
{
    (void)st;
    char src[600], out[600];
    snprintf(src, sizeof src, "%s/tf", tmpdir);
    snprintf(out, sizeof out, "%s/tf_ds", tmpdir);
    write_transforms(src);
    char file[700];
    snprintf(file, sizeof file, "%s/transforms.json", src);
    import_set s;
    ldir_err e = {0};
    assert_int_equal(transforms_read(file, &s, &e), 0);
    const import_opts o = {.sparse_every = 4};
    turntable t;
    if (import_write(&s, out, &o, &t, &e)) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(e.code, 0);
    assert_true(t.worst_radial < 1e-9 && t.worst_look_deg < 1e-6 && t.worst_spacing < 1e-9);
    turntable_free(&t);
    import_set_free(&s);
    /* 8-bit sRGB: half a code is at most 0.0045 in linear terms */
    check_against_capture(out, 0.0045);
    check_renders(out);
}

/* COLMAP's binary depth map as its mvs::Mat::Write makes it: "W&H&1&", then little-endian
 * floats at index row * W + col (COLMAP's src/mvs/mat.h). */
static void write_colmap_depth(const char *path, const dataset_pixels *px)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fprintf(f, "%d&%d&1&", px->w, px->h);
    for (int y = 0; y < px->h; y++)
        for (int x = 0; x < px->w; x++) {
            const int k = y * px->w + x;
            const float d = px->valid[k] ? px->depth[k] : 0.0f;
            unsigned char b[4];
            uint32_t u;
            memcpy(&u, &d, 4);
            for (int i = 0; i < 4; i++) b[i] = (unsigned char)(u >> (8 * i));
            assert_int_equal(fwrite(b, 1, 4, f), 4);
        }
    assert_int_equal(fclose(f), 0);
}

static void test_colmap_round_trip(void **st)
{
    (void)st;
    char src[600], out[600], path[800];
    ldir_err e = {0};
    snprintf(src, sizeof src, "%s/colmap", tmpdir);
    snprintf(out, sizeof out, "%s/colmap_ds", tmpdir);
    snprintf(path, sizeof path, "%s/sparse/0", src);
    assert_int_equal(fs_mkdirs(path, &e), 0);
    snprintf(path, sizeof path, "%s/stereo/depth_maps", src);
    assert_int_equal(fs_mkdirs(path, &e), 0);
    snprintf(path, sizeof path, "%s/images", src);
    assert_int_equal(fs_mkdirs(path, &e), 0);
    const cam *c0 = &orig.views[0].cam;
    snprintf(path, sizeof path, "%s/sparse/0/cameras.txt", src);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "# Camera list\n1 PINHOLE %d %d %.17g %.17g %.17g %.17g\n2 OPENCV %d %d %.17g %.17g "
               "%.17g %.17g 0 0 0 0\n",
            c0->w, c0->h, c0->fx, c0->fy, c0->cx, c0->cy, c0->w, c0->h, c0->fx, c0->fy, c0->cx, c0->cy);
    assert_int_equal(fclose(f), 0);
    snprintf(path, sizeof path, "%s/sparse/0/images.txt", src);
    f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "# Image list with two lines of data per image:\n");
    const m4 Si = m4_rigid_inverse(source_of_ldir());
    for (int i = 0; i < orig.nviews; i++) {
        const m4 w2c = m4_mul(orig.views[i].cam.w2c, Si);
        double q[4];
        colmap_quat_of(&w2c, q);
        fprintf(f, "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %d img%02d.%s\n", i + 1, q[0], q[1],
                q[2], q[3], w2c.m[0][3], w2c.m[1][3], w2c.m[2][3], 1 + i % 2, i, i % 2 ? "exr" : "png");
        fprintf(f, i % 3 ? "1.5 2.5 -1 3 4 7\n" : "\n"); /* points, or none */
        char v[700], w[800];
        write_view_files(src, i, "Z");
        snprintf(v, sizeof v, "%s/%04d.%s", src, i, i % 2 ? "exr" : "png");
        snprintf(w, sizeof w, "%s/images/img%02d.%s", src, i, i % 2 ? "exr" : "png");
        assert_int_equal(rename(v, w), 0);
        dataset_pixels px;
        assert_int_equal(dataset_load_view(&orig, i, &px, &e), 0);
        snprintf(w, sizeof w, "%s/stereo/depth_maps/img%02d.%s.geometric.bin", src, i, i % 2 ? "exr" : "png");
        write_colmap_depth(w, &px);
        dataset_pixels_free(&px);
    }
    assert_int_equal(fclose(f), 0);
    import_set s;
    assert_int_equal(colmap_read(src, &s, &e), 0);
    assert_int_equal(s.n, NV);
    assert_int_equal(s.v[3].depth_kind, IMPORT_DEPTH_COLMAP);
    const import_opts o = {.sparse_every = 4};
    if (import_write(&s, out, &o, NULL, &e)) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(e.code, 0);
    import_set_free(&s);
    check_against_capture(out, 0.0045);
    /* a depth map that is a FIFO is refused at once (fs_fopen_regular), not waited on, and no
     * dataset is left */
    snprintf(path, sizeof path, "%s/stereo/depth_maps/img01.exr.geometric.bin", src);
    assert_int_equal(unlink(path), 0);
    assert_int_equal(mkfifo(path, 0600), 0);
    assert_int_equal(colmap_read(src, &s, &e), 0);
    snprintf(out, sizeof out, "%s/colmap_fifo_ds", tmpdir);
    e = (ldir_err){0};
    assert_int_not_equal(import_write(&s, out, &o, NULL, &e), 0);
    assert_non_null(strstr(e.msg, "not a regular file"));
    assert_false(fs_exists(out));
    import_set_free(&s);
}

static void test_colmap_refusals(void **st)
{
    (void)st;
#define IMG1 "1 1 0 0 0 0 0 0 1 a.png\n\n"
    static const struct {
        const char *cams, *imgs;
        int code;
        const char *msg;
    } bad[] = {
        {"1 OPENCV_FISHEYE 4 4 1 1 2 2 0 0 0 0\n", IMG1, LDIR_EFORMAT, "cameras.txt:1: camera 1: unknown camera model 'OPENCV_FISHEYE'"},
        {"1 SIMPLE_RADIAL 4 4 3 2 2 0.01\n", IMG1, LDIR_EFORMAT, "distortion parameter 1 is 0.01"},
        {"1 PINHOLE 4 4 3 3 2\n", IMG1, LDIR_ESYNTAX, "PINHOLE: missing values"},
        {"1 PINHOLE 4 4 3 nan 2 2\n", IMG1, LDIR_ESYNTAX, "expected a finite number"},
        {"1 PINHOLE 4 4 3 3 2 2\n1 PINHOLE 4 4 3 3 2 2\n", IMG1, LDIR_EFORMAT, "camera 1 defined twice"},
        {"", IMG1, LDIR_EFORMAT, "cameras.txt: no cameras"},
        {"1 PINHOLE 4 4 3 3 2 2\n", "", LDIR_EFORMAT, "images.txt: no images"},
        {"1 PINHOLE 4 4 3 3 2 2\n", "1 1 0 0 0 0 0 0 2 a.png\n", LDIR_EFORMAT, "images.txt:1: image 1: camera 2 is not in"},
        {"1 PINHOLE 4 4 3 3 2 2\n", "1 2 0 0 0 0 0 0 1 a.png\n", LDIR_EDEGENERATE, "image 1: quaternion length 2"},
        {"1 PINHOLE 4 4 3 3 2 2\n", "1 1 0 0 0 0 0 0 1 a.png x\n", LDIR_ESYNTAX, "unexpected 'x'"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        import_set s;
        ldir_err e = {0};
        expect_error(colmap_parse(bad[k].cams, strlen(bad[k].cams), "m/cameras.txt", bad[k].imgs,
                                  strlen(bad[k].imgs), "m/images.txt", "m", &s, &e),
                     &e, bad[k].code, bad[k].msg);
        assert_null(s.v);
    }
}

/* A missing depth map and a wrong-sized image: named, and nothing left at the dataset's place. */
static void test_import_file_errors(void **st)
{
    (void)st;
    char src[600], out[600], file[700];
    snprintf(src, sizeof src, "%s/tf", tmpdir);
    snprintf(out, sizeof out, "%s/bad_ds", tmpdir);
    snprintf(file, sizeof file, "%s/transforms.json", src);
    if (!fs_exists(file)) write_transforms(src);
    import_set s;
    ldir_err e = {0};
    assert_int_equal(transforms_read(file, &s, &e), 0);
    char keep[DATASET_PATH_MAX];
    snprintf(keep, sizeof keep, "%s", s.v[5].depth);
    snprintf(s.v[5].depth, sizeof s.v[5].depth, "%s/nope.exr", src);
    const import_opts o = {0};
    expect_error(import_write(&s, out, &o, NULL, &e), &e, LDIR_EMISSING,
                 "frames[5].depth_file_path: no such file");
    assert_false(fs_exists(out));
    snprintf(s.v[5].depth, sizeof s.v[5].depth, "%s", keep);
    s.v[2].cam.w = 40; /* the JSON's size disagrees with the image */
    expect_error(import_write(&s, out, &o, NULL, &e), &e, LDIR_EFORMAT, "image is 48x36");
    assert_non_null(strstr(e.msg, "says 40x36 (frames[2])"));
    assert_false(fs_exists(out));
    s.v[2].cam.w = 48;
    interrupt_raise_for_test(SIGINT); /* SIGINT: stop between views, nothing left */
    expect_error(import_write(&s, out, &o, NULL, &e), &e, LDIR_EINTERRUPTED, "import interrupted");
    interrupt_reset();
    assert_false(fs_exists(out));
    char keep3[DATASET_PATH_MAX];
    snprintf(keep3, sizeof keep3, "%s", s.v[3].depth);
    { /* a depth map of another size than its image */
        ldir_err we = {0};
        img d;
        const char *z[1] = {"Z"};
        assert_int_equal(img_alloc(&d, 12, 9, 1, z, &we), 0);
        snprintf(s.v[3].depth, sizeof s.v[3].depth, "%s/small.exr", src);
        assert_int_equal(img_write(s.v[3].depth, &d, NULL, &we), 0);
        img_free(&d);
    }
    expect_error(import_write(&s, out, &o, NULL, &e), &e, LDIR_EFORMAT, "small.exr: depth is 12x9");
    assert_non_null(strstr(e.msg, "says 48x36 (frames[3])"));
    assert_false(fs_exists(out));
    snprintf(s.v[3].depth, sizeof s.v[3].depth, "%s", keep3);
    { /* view 6 moved 3 % off the circle: refused, or with views_only imported and marked so,
       * which prep refuses */
        import_set moved = s;
        moved.v = malloc((size_t)s.n * sizeof *s.v);
        assert_non_null(moved.v);
        memcpy(moved.v, s.v, (size_t)s.n * sizeof *s.v);
        const v3 c6 = cam_center(&s.v[6].cam);
        m4 c2w = s.v[6].cam.c2w;
        c2w.m[0][3] = 0.3 + (c6.x - 0.3) * 1.03; /* the axis is at source (0.3, -0.2) */
        c2w.m[1][3] = -0.2 + (c6.y + 0.2) * 1.03;
        cam_set_pose(&moved.v[6].cam, m4_rigid_inverse(c2w));
        expect_error(import_write(&moved, out, &o, NULL, &e), &e, LDIR_EDEGENERATE,
                     "frames[6] is off its circle by");
        assert_false(fs_exists(out));
        const import_opts vo = {.views_only = 1};
        turntable t;
        assert_int_equal(import_write(&moved, out, &vo, &t, &e), 0);
        assert_true(t.views_only && strstr(t.note, "frames[6] is off its circle by"));
        turntable_free(&t);
        dataset ds;
        assert_int_equal(dataset_open(out, &ds, &e), 0);
        assert_true(ds.views_only);
        dataset_close(&ds);
        prep_params pp;
        params_defaults(&pp);
        prep_report r;
        expect_error(prep_run(out, &pp, NULL, &r, &e), &e, LDIR_EFORMAT, "for the view-based modes only");
        fs_remove_tree(out);
        free(moved.v);
    }
    snprintf(s.v[4].color, sizeof s.v[4].color, "%s/none", src);
    expect_error(import_write(&s, out, &o, NULL, &e), &e, LDIR_EMISSING,
                 "frames[4].file_path: no such file");
    assert_false(fs_exists(out));
    import_set_free(&s);
}

/* A camera path as a NeRF synthetic transforms_test.json: no w, h (the dataset's view 0's),
 * no files; a capture has no source transform, so the cameras are taken in ldir's world. */
static void test_srcpath_transforms(void **st)
{
    (void)st;
    char file[600];
    snprintf(file, sizeof file, "%s/cams.json", tmpdir);
    FILE *f = fopen(file, "w");
    assert_non_null(f);
    fprintf(f, "{\"camera_angle_x\": 0.5, \"frames\": [{\"file_path\": \"./test/r_0\", "
               "\"transform_matrix\": [[1, 0, 0, 0.5], [0, 1, 0, 0.4], [0, 0, 1, 3], [0, 0, 0, 1]]}]}\n");
    assert_int_equal(fclose(f), 0);
    campath p;
    ldir_err e = {0};
    assert_int_equal(srcpath_kind(file), SRCPATH_TRANSFORMS);
    assert_int_equal(srcpath_load(file, &orig, &p, &e), 0);
    assert_int_equal(p.nframes, 1);
    cam c;
    assert_int_equal(path_camera(&p, 0, 0, 0, &c, &e), 0);
    assert_int_equal(c.w, 48);
    assert_int_equal(c.h, 36);
    assert_true(fabs(c.fx - 24 / tan(0.25)) < 1e-9);
    const v3 o = cam_center(&c), fwd = m4_mul_dir(c.c2w, v3_make(0, 0, 1));
    assert_true(fabs(o.x - 0.5) < 1e-12 && fabs(o.y - 0.4) < 1e-12 && fabs(o.z - 3) < 1e-12);
    assert_true(fwd.z < -0.999999); /* OpenGL: looking down -Z */
    assert_int_equal(path_camera(&p, 0, 24, 18, &c, &e), 0); /* an override scales the intrinsics */
    assert_true(fabs(c.fx - 12 / tan(0.25)) < 1e-9 && c.cx == 12 && c.cy == 9);
    path_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fit_recovers_frame),   cmocka_unit_test(test_fit_orders_views),
        cmocka_unit_test(test_two_circles),          cmocka_unit_test(test_fit_refusals),
        cmocka_unit_test(test_fit_cameras_looking_down),
        cmocka_unit_test(test_transforms_fields),    cmocka_unit_test(test_transforms_refusals),
        cmocka_unit_test(test_transforms_round_trip), cmocka_unit_test(test_colmap_round_trip),
        cmocka_unit_test(test_colmap_refusals),      cmocka_unit_test(test_import_file_errors),
        cmocka_unit_test(test_srcpath_transforms),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
