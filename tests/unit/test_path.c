/* test_path.c: camera paths (docs/path-format.md): orbit azimuths, line interpolation and zoom,
 * the spline through its keys, rejections with code and line, the shipped paths. */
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

#include "core/alloc.h"
#include "scene/path.h"
#include "scene/scene.h"

#define EPS 1e-9

static char root[1024] = ".";

static int parse(const char *text, campath *p, ldir_err *e)
{
    memset(e, 0, sizeof *e);
    int rc = path_parse("t.path", text, strlen(text), p, e);
    if (rc) print_message("(%s)\n", e->msg);
    return rc;
}

static void expect_fail(const char *text, int code, int line)
{
    campath p;
    ldir_err e;
    memset(&e, 0, sizeof e);
    int rc = path_parse("t.path", text, strlen(text), &p, &e);
    char want[32];
    snprintf(want, sizeof want, "t.path:%d: ", line);
    if (rc != code || strncmp(e.msg, want, strlen(want)) != 0)
        print_error("text:\n%s\ngot %d (%s) '%s', want %d at '%s'\n", text, rc, err_name(rc), e.msg,
                    code, want);
    assert_int_equal(rc, code);
    assert_true(strncmp(e.msg, want, strlen(want)) == 0);
    assert_null(p.frames);
    assert_int_equal(p.nframes, 0);
}

static int near3(v3 a, v3 b, double eps)
{
    return fabs(a.x - b.x) < eps && fabs(a.y - b.y) < eps && fabs(a.z - b.z) < eps;
}

#define HDR "res 64 48\nfov 40\n"

static void test_orbit_azimuths(void **st)
{
    (void)st;
    campath p;
    ldir_err e;
    assert_int_equal(parse(HDR "orbit radius 2 height 0.7 from 30 step -15 frames 5\n", &p, &e), 0);
    assert_int_equal(p.w, 64);
    assert_int_equal(p.h, 48);
    assert_int_equal(p.nframes, 5);
    assert_int_equal(p.nsegments, 1);
    for (long j = 0; j < 5; j++) {
        double a = DEG2RAD(30.0 - 15.0 * (double)j);
        const path_frame *f = &p.frames[j];
        /* our azimuth convention: 0 on +Z, growing toward +X */
        assert_true(near3(f->eye, v3_make(2 * sin(a), 0.7, 2 * cos(a)), EPS));
        assert_true(near3(f->look, v3_make(0, 0.7, 0), EPS));
        assert_true(f->fov == 40);
        assert_int_equal(f->segment, 0);
        assert_int_equal(f->line, 3);
        cam c;
        assert_int_equal(path_camera(&p, j, 0, 0, &c, &e), 0);
        assert_true(near3(cam_center(&c), f->eye, EPS));
        double u, v;
        double d = cam_project(&c, v3_make(0, 0.7, 0), &u, &v);
        assert_true(fabs(d - 2) < EPS && fabs(u - 32) < EPS && fabs(v - 24) < EPS);
        assert_true(fabs(cam_fov_h_deg(&c) - 40) < EPS);
    }
    path_free(&p);

    assert_int_equal(parse(HDR "orbit radius 3 height 1 from 90 step 10 frames 2 look 0 0.5 0 fov 20\n",
                           &p, &e), 0);
    assert_true(near3(p.frames[0].eye, v3_make(3, 1, 0), EPS));
    assert_true(near3(p.frames[1].look, v3_make(0, 0.5, 0), EPS));
    /* azimuth 100 lies between +X and -Z */
    assert_true(near3(p.frames[1].eye, v3_make(3 * sin(DEG2RAD(100)), 1, 3 * cos(DEG2RAD(100))), EPS));
    assert_true(p.frames[1].eye.z < 0 && p.frames[1].eye.x > 2.9);
    assert_true(p.frames[1].fov == 20);
    path_free(&p);
}

static void test_line_and_zoom(void **st)
{
    (void)st;
    campath p;
    ldir_err e;
    assert_int_equal(parse(HDR "line from 0 0.5 4 to 2 1.5 2 frames 5 fov 30 to 10\n"
                               "line from 3 1 0 to 4 1 0 frames 1\n"
                               "line from 0 0 5 to 0 0 6 frames 3 look 1 2 3 fov 25\n",
                           &p, &e), 0);
    assert_int_equal(p.nframes, 9);
    assert_int_equal(p.nsegments, 3);
    const path_frame *f = p.frames;
    /* endpoints, and the middle frame halfway along with halfway fov */
    assert_true(near3(f[0].eye, v3_make(0, 0.5, 4), EPS));
    assert_true(near3(f[4].eye, v3_make(2, 1.5, 2), EPS));
    assert_true(near3(f[2].eye, v3_make(1, 1.0, 3), EPS));
    assert_true(fabs(f[0].fov - 30) < EPS && fabs(f[4].fov - 10) < EPS && fabs(f[2].fov - 20) < EPS);
    assert_true(fabs(f[1].fov - 25) < EPS);
    /* default look: the axis at the camera's own height */
    for (int j = 0; j < 5; j++) assert_true(near3(f[j].look, v3_make(0, f[j].eye.y, 0), EPS));
    /* one frame: t = 0 */
    assert_true(near3(f[5].eye, v3_make(3, 1, 0), EPS));
    assert_true(f[5].fov == 40);
    assert_int_equal(f[5].segment, 1);
    assert_int_equal(f[5].line, 4);
    /* look and constant fov */
    assert_true(near3(f[6].look, v3_make(1, 2, 3), EPS) && near3(f[8].look, v3_make(1, 2, 3), EPS));
    assert_true(f[8].fov == 25 && f[6].fov == 25);
    assert_true(near3(f[7].eye, v3_make(0, 0, 5.5), EPS));
    assert_int_equal(f[8].segment, 2);
    path_free(&p);
}

static void test_spline_through_keys(void **st)
{
    (void)st;
    campath p;
    ldir_err e;
    /* 4 keys, 3 spans, 4 frames per span + the last: frame 4 i is key i */
    const char *text = HDR
        "spline frames 13\n"
        "key 0 0.5 4 fov 30\n"
        "key 2 1 3 look 0 0.2 0\n"
        "key 3.5 0.3 0.5\n"
        "key 3 1.2 -2 fov 50 look 0.1 0.4 0\n"
        "orbit radius 3 height 0 from 0 step 1 frames 1\n";
    assert_int_equal(parse(text, &p, &e), 0);
    assert_int_equal(p.nframes, 14);
    assert_int_equal(p.nsegments, 2);
    static const double keys[4][3] = {{0, 0.5, 4}, {2, 1, 3}, {3.5, 0.3, 0.5}, {3, 1.2, -2}};
    static const double looks[4][3] = {{0, 0.5, 0}, {0, 0.2, 0}, {0, 0.3, 0}, {0.1, 0.4, 0}};
    static const double fovs[4] = {30, 40, 40, 50};
    for (int i = 0; i < 4; i++) {
        const path_frame *f = &p.frames[4 * i];
        assert_true(near3(f->eye, v3_make(keys[i][0], keys[i][1], keys[i][2]), 1e-12));
        assert_true(near3(f->look, v3_make(looks[i][0], looks[i][1], looks[i][2]), 1e-12));
        assert_true(fabs(f->fov - fovs[i]) < 1e-12);
        assert_int_equal(f->line, 3);
        assert_int_equal(f->segment, 0);
    }
    /* between keys it is smooth: no frame jumps far, and it is not a straight line (C-R bends) */
    for (int j = 1; j < 13; j++)
        assert_true(v3_len(v3_sub(p.frames[j].eye, p.frames[j - 1].eye)) < 1.5);
    v3 mid = v3_scale(v3_add(p.frames[4].eye, p.frames[8].eye), 0.5);
    assert_true(v3_len(v3_sub(p.frames[6].eye, mid)) > 1e-3);
    /* the uniform Catmull-Rom midpoint of span 1: (-P0 + 9 P1 + 9 P2 - P3) / 16 */
    v3 cr = v3_scale(v3_add(v3_add(v3_scale(v3_make(2, 1, 3), 9), v3_scale(v3_make(3.5, 0.3, 0.5), 9)),
                            v3_scale(v3_add(v3_make(0, 0.5, 4), v3_make(3, 1.2, -2)), -1)),
                     1.0 / 16);
    assert_true(near3(p.frames[6].eye, cr, 1e-12));
    assert_int_equal(p.frames[13].segment, 1);
    path_free(&p);

    /* two keys, one frame: the first key; keys without look stay level, aimed at the axis */
    assert_int_equal(parse(HDR "spline frames 1\nkey 1 2 3\nkey 4 5 6\n", &p, &e), 0);
    assert_int_equal(p.nframes, 1);
    assert_true(near3(p.frames[0].eye, v3_make(1, 2, 3), 1e-12));
    path_free(&p);
    assert_int_equal(parse(HDR "spline frames 21\nkey 3 0.2 0\nkey 0 0.9 3\nkey -3 0.4 0\n", &p, &e), 0);
    for (long j = 0; j < p.nframes; j++)
        assert_true(near3(p.frames[j].look, v3_make(0, p.frames[j].eye.y, 0), 1e-12));
    path_free(&p);
}

static void test_degenerate_cameras(void **st)
{
    (void)st;
    /* straight down, at the segment's line */
    expect_fail(HDR "orbit radius 3 height 1 from 0 step 1 frames 2\n"
                    "line from 0 5 0.5 to 0 5 0 frames 3 look 0 0 0\n",
                LDIR_EDEGENERATE, 4);
    expect_fail(HDR "orbit radius 3 height 1 from 0 step 1 frames 2 look 0 1 3\n", LDIR_EDEGENERATE, 3);
    /* on the axis with the default look: looks at its own position */
    expect_fail(HDR "line from 1 1 0 to -1 1 0 frames 3\n", LDIR_EDEGENERATE, 3);
    /* straight up from a spline key */
    expect_fail(HDR "spline frames 3\nkey 0 0 0 look 0 1 0\nkey 1 0 1\n", LDIR_EDEGENERATE, 3);
    campath p;
    ldir_err e;
    memset(&e, 0, sizeof e);
    const char *down = HDR "line from 0 5 0.5 to 0 5 0 frames 3 look 0 0 0\n";
    assert_int_equal(path_parse("t.path", down, strlen(down), &p, &e), LDIR_EDEGENERATE);
    assert_non_null(strstr(e.msg, "frame 2"));
    assert_non_null(strstr(e.msg, "down"));
}

typedef struct bad_case {
    const char *text;
    int code, line;
} bad_case;

static void test_rejections(void **st)
{
    (void)st;
    static const bad_case cases[] = {
        {HDR "walk 1 2 3\n", LDIR_ESYNTAX, 3},
        {HDR "orbit radius 3 height 1 from 0 step 1\n", LDIR_ESYNTAX, 3},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 2 3\n", LDIR_ESYNTAX, 3},
        {HDR "orbit radius 3 height nan from 0 step 1 frames 2\n", LDIR_ESYNTAX, 3},
        {HDR "orbit radius 3 height 1 from inf step 1 frames 2\n", LDIR_ESYNTAX, 3},
        {HDR "orbit radius -3 height 1 from 0 step 1 frames 2\n", LDIR_ERANGE, 3},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 0\n", LDIR_ERANGE, 3},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 1000001\n", LDIR_ERANGE, 3},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 1\n"
             "orbit radius 3 height 1 from 0 step 1 frames 1000000\n",
         LDIR_ERANGE, 4},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 2 fov 180\n", LDIR_ERANGE, 3},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 2 fov 20 to 30\n", LDIR_ESYNTAX, 3},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 2 look 0 0 0 look 0 0 0\n", LDIR_ESYNTAX, 3},
        {HDR "line from 0 0 4 to 0 0 3 frames 2 fov 30 to 0\n", LDIR_ERANGE, 3},
        {HDR "line from 0 0 4 to 0 0 frames 2\n", LDIR_ESYNTAX, 3},
        {HDR "line from 0 0 4 to 0 0 3 frames 2 zoom 3\n", LDIR_ESYNTAX, 3},
        {"res 0 48\nfov 40\n", LDIR_ERANGE, 1},
        {"res 64 16385\nfov 40\n", LDIR_ERANGE, 1},
        {"res 16384 16384\nfov 40\n", LDIR_ERANGE, 1}, /* more than CAM_MAX_PIXELS */
        {"res 64 48\nfov 1e-300\n", LDIR_ERANGE, 2},   /* below CAM_MIN_FOV_DEG */
        {HDR "orbit radius 1e300 height 1 from 0 step 1 frames 2\n", LDIR_ERANGE, 3},
        {HDR "orbit radius 3 height 1e300 from 0 step 1 frames 2\n", LDIR_ERANGE, 3},
        {HDR "line from 0 0 4 to 0 0 1e300 frames 2\n", LDIR_ERANGE, 3},
        {"res 64 48\n# \xff\nfov 40\n", LDIR_EFORMAT, 2}, /* not UTF-8 */
        {"res 8192 8193\nfov 40\n", LDIR_ERANGE, 1},
        {"res 64\nfov 40\n", LDIR_ESYNTAX, 1},
        {"res 64 48\nfov 0\n", LDIR_ERANGE, 2},
        {"res 64 48\nfov 40 50\n", LDIR_ESYNTAX, 2},
        {HDR "res 64 48\n", LDIR_ESYNTAX, 3},
        {"res 64 48\norbit radius 3 height 1 from 0 step 1 frames 2\n", LDIR_EMISSING, 2},
        {HDR "orbit radius 3 height 1 from 0 step 1 frames 2\nfov 30\n", LDIR_ESYNTAX, 4},
        {HDR "key 1 2 3\n", LDIR_ESYNTAX, 3},
        {HDR "spline frames 5\nkey 1 2 3\n", LDIR_ESYNTAX, 3},
        {HDR "spline frames 5\n", LDIR_ESYNTAX, 3},
        {HDR "spline frames 5\nkey 1 2 3\norbit radius 3 height 1 from 0 step 1 frames 2\n",
         LDIR_ESYNTAX, 3},
        {HDR "spline frames 0\n", LDIR_ERANGE, 3},
        {HDR "spline frames 5 6\n", LDIR_ESYNTAX, 3},
        {HDR "spline frames 5\nkey 1 2\nkey 1 2 3\n", LDIR_ESYNTAX, 4},
        {HDR "spline frames 5\nkey 1 2 3 fov 200\nkey 1 2 4\n", LDIR_ERANGE, 4},
        {"", LDIR_EMISSING, 1},
        {HDR, LDIR_EMISSING, 2},
        {"# nothing\n\n\n", LDIR_EMISSING, 3},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        expect_fail(cases[i].text, cases[i].code, cases[i].line);

    /* binary garbage: a NUL on line 2 */
    static const char bin[] = "res 64 48\nfov\0 40\x01\x02\n";
    campath p;
    ldir_err e = {0};
    assert_int_equal(path_parse("t.path", bin, sizeof bin - 1, &p, &e), LDIR_EFORMAT);
    assert_true(strncmp(e.msg, "t.path:2: ", 10) == 0);
    assert_null(p.frames);
    assert_int_equal(path_load("/nonexistent/x.path", &p, &e), LDIR_EMISSING);
}

static void test_camera_override(void **st)
{
    (void)st;
    campath p;
    ldir_err e;
    /* the largest frame: 2^26 pixels; a size derived from one side must stay within it too */
    assert_int_equal(parse("res 16384 4096\nfov 50\norbit radius 3 height 1 from 45 step 0 frames 2\n",
                           &p, &e), 0);
    cam a, b;
    assert_int_equal(path_camera(&p, 1, 0, 0, &a, &e), 0);
    assert_int_equal(path_camera(&p, 1, 0, 8192, &a, &e), LDIR_ERANGE); /* 32768 wide */
    path_free(&p);
    assert_int_equal(parse("res 200 100\nfov 50\norbit radius 3 height 1 from 45 step 0 frames 2\n",
                           &p, &e), 0);
    assert_int_equal(path_camera(&p, 1, 0, 0, &a, &e), 0);
    assert_int_equal(a.w, 200);
    assert_int_equal(a.h, 100);
    assert_int_equal(path_camera(&p, 1, 64, 48, &b, &e), 0);
    assert_int_equal(b.w, 64);
    assert_int_equal(b.h, 48);
    assert_true(fabs(cam_fov_h_deg(&b) - 50) < EPS);
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) assert_true(fabs(a.w2c.m[i][j] - b.w2c.m[i][j]) < 1e-15);
    /* one side only: the other follows the path's aspect */
    assert_int_equal(path_camera(&p, 0, 50, 0, &b, &e), 0);
    assert_int_equal(b.h, 25);
    assert_int_equal(path_camera(&p, 0, 0, 31, &b, &e), 0);
    assert_int_equal(b.w, 62);
    assert_int_equal(path_camera(&p, 2, 0, 0, &b, &e), LDIR_ERANGE);
    assert_int_equal(path_camera(&p, -1, 0, 0, &b, &e), LDIR_ERANGE);
    assert_int_equal(path_camera(&p, 0, -5, 10, &b, &e), LDIR_ERANGE);
    assert_int_equal(path_camera(&p, 0, 16385, 10, &b, &e), LDIR_ERANGE);
    path_free(&p);
}

static void test_alloc_failure(void **st)
{
    (void)st;
    const char *text = HDR "orbit radius 3 height 1 from 0 step 1 frames 100\n"
                           "spline frames 300\nkey 3 1 0\nkey 0 1 3\nkey -3 1 0\nkey 0 1 -3\nkey 3 1 0\n"
                           "key 0 1 3\nkey -3 1 0\nkey 0 1 -3\nkey 3 1 0\nkey 0 1 3\nkey -3 1 0\n"
                           "key 0 1 -3\nkey 3 1 0\nkey 0 1 3\nkey -3 1 0\nkey 0 1 -3\nkey 3 1 0\n";
    int ok = 0;
    for (long n = 1; n < 50 && !ok; n++) {
        campath p;
        ldir_err e = {0};
        alloc_fail_at(n);
        int rc = path_parse("t.path", text, strlen(text), &p, &e);
        alloc_fail_at(0);
        if (rc == 0) {
            ok = 1;
            assert_int_equal(p.nframes, 400);
            path_free(&p);
        } else {
            assert_int_equal(rc, LDIR_ENOMEM);
            assert_null(p.frames);
        }
    }
    assert_true(ok);
}

static void load_path(const char *name, campath *p)
{
    char f[1200];
    snprintf(f, sizeof f, "%s/paths/%s", root, name);
    ldir_err e = {0};
    int rc = path_load(f, p, &e);
    if (rc) print_error("%s\n", e.msg);
    assert_int_equal(rc, 0);
}

/* The shipped paths load, and the walkthroughs stay inside the mannequin's walk annulus. */
static void test_shipped_paths(void **st)
{
    (void)st;
    char f[1200];
    snprintf(f, sizeof f, "%s/scenes/mannequin_rods.scene", root);
    scene s;
    ldir_err e = {0};
    assert_int_equal(scene_load(f, &s, &e), 0);
    assert_true(s.walk.set && s.walk.has_y);
    static const char *names[] = {"orbit.path", "walk.path"};
    for (int i = 0; i < 2; i++) {
        campath p;
        load_path(names[i], &p);
        assert_int_equal(p.w, 296);
        assert_int_equal(p.h, 222);
        for (long k = 0; k < p.nframes; k++) {
            v3 o = p.frames[k].eye;
            double r = hypot(o.x, o.z);
            if (!(r >= s.walk.inner && r <= s.walk.outer && o.y >= s.walk.ymin && o.y <= s.walk.ymax))
                print_error("%s frame %ld at r %g y %g\n", names[i], k, r, o.y);
            assert_true(r >= s.walk.inner && r <= s.walk.outer);
            assert_true(o.y >= s.walk.ymin && o.y <= s.walk.ymax);
            cam c;
            assert_int_equal(path_camera(&p, k, 0, 0, &c, &e), 0);
        }
        if (i == 0) {
            /* the default: a full circle, 120 frames 3 degrees apart */
            assert_int_equal(p.nframes, 120);
            assert_true(near3(p.frames[30].eye, v3_make(3.6, 0.6, 0), 1e-9));
        } else {
            assert_true(p.nsegments >= 3 && p.nframes > 100);
            int zooms = 0;
            for (long k = 1; k < p.nframes; k++) zooms += p.frames[k].fov != p.frames[k - 1].fov;
            assert_true(zooms > 0);
        }
        path_free(&p);
    }
    scene_free(&s);
    campath p;
    load_path("tiny.path", &p);
    assert_int_equal(p.w, 64);
    assert_int_equal(p.h, 48);
    assert_true(p.nframes >= 3 && p.nframes <= 4);
    path_free(&p);
}

/* Mutated walk.path never crashes or leaks: success, or an error naming the file and a line. */
static void test_fuzz_mutations(void **st)
{
    (void)st;
    char f[1200];
    snprintf(f, sizeof f, "%s/paths/walk.path", root);
    FILE *fp = fopen(f, "rb");
    assert_non_null(fp);
    static char orig[65536];
    size_t n = fread(orig, 1, sizeof orig - 1, fp);
    fclose(fp);
    assert_true(n > 100);
    static char buf[65536];
    static const char junk[] = "0 -1e400 nan # \n\t\0 x 9999999 key spline fov to 180 \xff";
    unsigned long rng = 777;
    int ok = 0;
    for (int it = 0; it < 2000; it++) {
        memcpy(buf, orig, n);
        size_t len = n;
        int edits = 1 + it % 4;
        for (int k = 0; k < edits && len > 0; k++) {
            rng = rng * 6364136223846793005UL + 1442695040888963407UL;
            size_t at = (size_t)(rng >> 33) % len;
            int op = (int)((rng >> 20) % 3);
            if (op == 0) {
                buf[at] = junk[(rng >> 40) % (sizeof junk - 1)];
            } else if (op == 1) {
                size_t cut = 1 + (rng >> 45) % 12;
                if (at + cut > len) cut = len - at;
                memmove(buf + at, buf + at + cut, len - at - cut);
                len -= cut;
            } else {
                len = at;
            }
        }
        campath p;
        ldir_err e = {0};
        int rc = path_parse("t.path", buf, len, &p, &e);
        if (rc == 0) {
            ok++;
            assert_true(p.nframes > 0 && p.nframes <= PATH_MAX_FRAMES);
            cam c;
            assert_int_equal(path_camera(&p, p.nframes - 1, 0, 0, &c, &e), 0);
            path_free(&p);
        } else {
            assert_true(strncmp(e.msg, "t.path:", 7) == 0);
            assert_null(p.frames);
        }
    }
    assert_true(ok > 0 && ok < 2000);
}

int main(int argc, char **argv)
{
    (void)argc;
    if (access("paths/orbit.path", R_OK) != 0 && argv[0]) {
        char probe[1300] = "";
        snprintf(root, sizeof root, "%s", argv[0]);
        for (char *sl; (sl = strrchr(root, '/'));) {
            *sl = 0;
            snprintf(probe, sizeof probe, "%s/paths/orbit.path", root);
            if (access(probe, R_OK) == 0) break;
        }
        if (access(probe, R_OK) != 0) snprintf(root, sizeof root, ".");
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_orbit_azimuths),
        cmocka_unit_test(test_line_and_zoom),
        cmocka_unit_test(test_spline_through_keys),
        cmocka_unit_test(test_degenerate_cameras),
        cmocka_unit_test(test_rejections),
        cmocka_unit_test(test_camera_override),
        cmocka_unit_test(test_alloc_failure),
        cmocka_unit_test(test_shipped_paths),
        cmocka_unit_test(test_fuzz_mutations),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
