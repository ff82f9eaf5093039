/* test_exrcam.c: the standard OpenEXR camera attributes of ldir's frames (cam_exr_matrices,
 * docs/conventions.md): written, read back from the file, and used as OpenEXR defines them
 * (row vector times matrix, homogeneous divide) they reproject world points onto ldir's pixels. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "core/camera.h"
#include "core/fsutil.h"
#include "image/image.h"

/* p (x, y, z, 1) as a row vector times the row-major m: out[4]. */
static void row_times(const double p[3], const double m[16], double out[4])
{
    for (int c = 0; c < 4; c++)
        out[c] = p[0] * m[c] + p[1] * m[4 + c] + p[2] * m[8 + c] + m[12 + c];
}

static void test_matrices_reproject(void **st)
{
    (void)st;
    char dir[] = "/tmp/ldir_test_exrcam_XXXXXX";
    assert_non_null(mkdtemp(dir));
    cam c;
    ldir_err e = {0};
    /* an asymmetric camera: off-axis target, 37 degrees, 90x50 */
    assert_int_equal(cam_look_at(&c, v3_make(1.2, 0.9, 2.5), v3_make(-0.2, 0.3, 0.1), 37.0, 90, 50, &e), 0);
    double wc[16], wn[16];
    cam_exr_matrices(&c, wc, wn);
    const char *names[] = {"R", "G", "B", "A", "Z"};
    img im;
    assert_int_equal(img_alloc(&im, 90, 50, 5, names, &e), 0);
    char path[128];
    snprintf(path, sizeof path, "%s/f.exr", dir);
    img_write_opts o = {.world_to_camera = wc, .world_to_ndc = wn};
    assert_int_equal(img_write(path, &im, &o, &e), 0);
    img_free(&im);
    double fc[16], fn[16];
    assert_int_equal(img_read_matrix(path, "worldToCamera", fc, &e), 0);
    assert_int_equal(img_read_matrix(path, "worldToNDC", fn, &e), 0);
    double none[16];
    assert_int_equal(img_read_matrix(path, "worldToScreen", none, &e), LDIR_EMISSING);
    /* pixels across the frame at depths 0.5..6 m: unproject with ldir, reproject with the file's */
    for (int k = 0; k < 40; k++) {
        const double u = 0.5 + (k * 7) % 90, v = 0.5 + (k * 13) % 50, depth = 0.5 + 0.14 * k;
        v3 pw = cam_unproject(&c, u, v, depth);
        const double p[3] = {pw.x, pw.y, pw.z};
        double q[4], r[4];
        row_times(p, fn, q);
        assert_true(fabs(q[0] / q[3] - u / 90.0) < 1e-5);  /* float matrices: ~1e-7 relative */
        assert_true(fabs(q[1] / q[3] - v / 50.0) < 1e-5);
        row_times(p, fc, r);
        assert_true(fabs(r[3] - 1.0) < 1e-6);
        assert_true(fabs(r[2] - depth) < 1e-5 * depth);     /* z forward = ldir's depth */
        v3 pc = m4_mul_point(c.w2c, pw);
        assert_true(fabs(r[0] - pc.x) < 1e-5);             /* x right */
        assert_true(fabs(r[1] + pc.y) < 1e-5);             /* y up: ldir's y (down) negated */
    }
    /* the image corners are NDC (0, 0) and (1, 1) */
    v3 tl = cam_unproject(&c, 0, 0, 2.0), br = cam_unproject(&c, 90, 50, 3.0);
    double q[4];
    row_times((const double[3]){tl.x, tl.y, tl.z}, fn, q);
    assert_true(fabs(q[0] / q[3]) < 1e-5 && fabs(q[1] / q[3]) < 1e-5);
    row_times((const double[3]){br.x, br.y, br.z}, fn, q);
    assert_true(fabs(q[0] / q[3] - 1) < 1e-5 && fabs(q[1] / q[3] - 1) < 1e-5);
    /* a PNG carries none */
    snprintf(path, sizeof path, "%s/f.png", dir);
    assert_int_equal(img_alloc(&im, 4, 4, 5, names, &e), 0);
    assert_int_equal(img_write(path, &im, &o, &e), 0);
    img_free(&im);
    assert_int_equal(img_read_matrix(path, "worldToCamera", fc, &e), LDIR_EMISSING);
    fs_remove_tree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matrices_reproject),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
