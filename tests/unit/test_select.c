/* test_select.c: reference selection (render/select.h): window, at least two nearest, wrap-around
 * at 0/360, sparse vs dense sets, nearest circle. Datasets are made in memory (no files). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "render/select.h"

/* One or two circles of n views each (azimuth i * 360 / n), sparse every k-th. */
static void make_ds(dataset *ds, int ncirc, const double *radius, const double *height, int n, int k)
{
    ldir_err e = {0};
    assert_int_equal(dataset_alloc(ds, ncirc * n, &e), 0);
    ds->ncircles = ncirc;
    for (int c = 0; c < ncirc; c++) {
        ds->circles[c] = (dataset_circle){.radius = radius[c], .height = height[c], .dense = n,
                                          .sparse_every = k};
        for (int i = 0; i < n; i++) {
            dataset_view *v = &ds->views[c * n + i];
            v->id = c * n + i;
            v->circle = c;
            v->sparse = i % k == 0;
            v->azimuth = i * 360.0 / n;
            ds->nsparse += v->sparse;
            assert_int_equal(cam_turntable(&v->cam, radius[c], height[c], v->azimuth, 30, 8, 6, &e), 0);
        }
    }
}

static int sel(const dataset *ds, int set, double r, double h, double az, double win, int *ids)
{
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, r, h, az, 30, 8, 6, &e), 0);
    int n = -1;
    assert_int_equal(select_refs(ds, set, &c, win, ids, SELECT_MAX, &n, &e), 0);
    for (int i = 1; i < n; i++) assert_true(ids[i - 1] < ids[i]); /* ascending, no duplicates */
    return n;
}

static void test_azimuth_convention(void **st)
{
    (void)st;
    cam c;
    ldir_err e = {0};
    for (int a = 0; a < 360; a += 45) {
        assert_int_equal(cam_turntable(&c, 2, 0.3, a, 30, 8, 6, &e), 0);
        assert_true(ang_dist(select_cam_azimuth(&c), a, 360.0) < 1e-9);
    }
    assert_true(fabs(ang_dist(359, 1, 360.0) - 2) < 1e-12);
    assert_true(fabs(ang_dist(10, 190, 360.0) - 180) < 1e-12);
    assert_true(fabs(ang_dist(-30, 30, 360.0) - 60) < 1e-12);
}

static void test_window(void **st)
{
    (void)st;
    dataset ds;
    double R = 3, H = 0.5;
    make_ds(&ds, 1, &R, &H, 16, 4); /* 22.5 degrees apart */
    int ids[SELECT_MAX];
    /* at 10 degrees, window 30: views at 0 (10 away) and 22.5 (12.5); 337.5 is 32.5 away */
    int n = sel(&ds, SELECT_DENSE, R, H, 10, 30, ids);
    assert_int_equal(n, 2);
    assert_int_equal(ids[0], 0);
    assert_int_equal(ids[1], 1);
    /* window 40 adds 337.5 (32.5) and 45 (35) */
    n = sel(&ds, SELECT_DENSE, R, H, 10, 40, ids);
    assert_int_equal(n, 4);
    assert_int_equal(ids[0], 0);
    assert_int_equal(ids[1], 1);
    assert_int_equal(ids[2], 2);
    assert_int_equal(ids[3], 15);
    /* exactly on the window edge (22.5 from 0): kept */
    n = sel(&ds, SELECT_DENSE, R, H, 0, 22.5, ids);
    assert_int_equal(n, 3);
    assert_int_equal(ids[0], 0);
    assert_int_equal(ids[1], 1);
    assert_int_equal(ids[2], 15);
    /* a 180-degree window takes the whole circle */
    assert_int_equal(sel(&ds, SELECT_DENSE, R, H, 77, 180, ids), 16);
    dataset_close(&ds);
}

static void test_at_least_two(void **st)
{
    (void)st;
    dataset ds;
    double R = 3, H = 0.5;
    make_ds(&ds, 1, &R, &H, 16, 4); /* sparse: 0, 90, 180, 270 (ids 0, 4, 8, 12) */
    int ids[SELECT_MAX];
    /* at 100: only 90 is within 30; the next nearest is 180 (80 away), not 0 (100 away) */
    int n = sel(&ds, SELECT_SPARSE, R, H, 100, 30, ids);
    assert_int_equal(n, 2);
    assert_int_equal(ids[0], 4);
    assert_int_equal(ids[1], 8);
    /* a tiny window still gives two */
    n = sel(&ds, SELECT_DENSE, R, H, 50, 1, ids);
    assert_int_equal(n, 2);
    assert_int_equal(ids[0], 2); /* 45 (5 away) */
    assert_int_equal(ids[1], 3); /* 67.5 (17.5 away) */
    /* at 80: nothing within 5; nearest 90 (10), then 0 (80) beats 180 (100) */
    n = sel(&ds, SELECT_SPARSE, R, H, 80, 5, ids);
    assert_int_equal(n, 2);
    assert_int_equal(ids[0], 0);
    assert_int_equal(ids[1], 4);
    dataset_close(&ds);
}

static void test_wrap_around(void **st)
{
    (void)st;
    dataset ds;
    double R = 3, H = 0.5;
    make_ds(&ds, 1, &R, &H, 16, 4);
    int ids[SELECT_MAX];
    /* at 355: 337.5 (17.5), 0 (5), 22.5 (27.5); 315 is 40 away */
    int n = sel(&ds, SELECT_DENSE, R, H, 355, 30, ids);
    assert_int_equal(n, 3);
    assert_int_equal(ids[0], 0);
    assert_int_equal(ids[1], 1);
    assert_int_equal(ids[2], 15);
    /* at 5: the mirror image: 337.5 (27.5), 0, 22.5 (17.5) */
    n = sel(&ds, SELECT_DENSE, R, H, 5, 30, ids);
    assert_int_equal(n, 3);
    assert_int_equal(ids[2], 15);
    /* sparse at 330: 270 (60) vs 0 (30): 0 is in the window, 270 is the second nearest */
    n = sel(&ds, SELECT_SPARSE, R, H, 330, 30, ids);
    assert_int_equal(n, 2);
    assert_int_equal(ids[0], 0);
    assert_int_equal(ids[1], 12);
    dataset_close(&ds);
}

static void test_sparse_vs_dense(void **st)
{
    (void)st;
    dataset ds;
    double R = 3, H = 0.5;
    make_ds(&ds, 1, &R, &H, 16, 4);
    int ids[SELECT_MAX];
    for (double az = 0; az < 360; az += 13) {
        int n = sel(&ds, SELECT_SPARSE, R, H, az, 30, ids);
        assert_true(n >= 2);
        for (int i = 0; i < n; i++) assert_true(ds.views[ids[i]].sparse);
        int nd = sel(&ds, SELECT_DENSE, R, H, az, 30, ids);
        assert_true(nd >= n); /* the dense window holds at least as many views */
    }
    dataset_close(&ds);
}

static void test_nearest_circle(void **st)
{
    (void)st;
    dataset ds;
    double R[2] = {3, 3}, H[2] = {0.2, 1.5};
    make_ds(&ds, 2, R, H, 8, 2);
    int ids[SELECT_MAX];
    int n = sel(&ds, SELECT_DENSE, 3.5, 1.2, 0, 30, ids); /* nearer circle 1 (h 1.5) */
    assert_true(n >= 2);
    for (int i = 0; i < n; i++) assert_int_equal(ds.views[ids[i]].circle, 1);
    n = sel(&ds, SELECT_DENSE, 3.5, 0.6, 0, 30, ids);
    for (int i = 0; i < n; i++) assert_int_equal(ds.views[ids[i]].circle, 0);
    dataset_close(&ds);
}

static void test_errors(void **st)
{
    (void)st;
    dataset ds;
    double R = 3, H = 0.5;
    make_ds(&ds, 1, &R, &H, 4, 1);
    for (int i = 0; i < 4; i++) ds.views[i].sparse = 0; /* an empty sparse set */
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, R, H, 0, 30, 8, 6, &e), 0);
    int ids[SELECT_MAX], n;
    assert_int_equal(select_refs(&ds, SELECT_SPARSE, &c, 30, ids, SELECT_MAX, &n, &e), LDIR_EMISSING);
    assert_int_equal(select_refs(&ds, SELECT_DENSE, &c, 180, ids, 3, &n, &e), LDIR_ERANGE);
    assert_int_equal(select_refs(&ds, SELECT_DENSE, &c, -1, ids, SELECT_MAX, &n, &e), LDIR_EUSAGE);
    assert_int_equal(select_refs(&ds, 7, &c, 30, ids, SELECT_MAX, &n, &e), LDIR_EUSAGE);
    dataset_close(&ds);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_azimuth_convention), cmocka_unit_test(test_window),
        cmocka_unit_test(test_at_least_two),       cmocka_unit_test(test_wrap_around),
        cmocka_unit_test(test_sparse_vs_dense),    cmocka_unit_test(test_nearest_circle),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
