/* test_contour.c: top-view segment fitting and the y-band sweep (thesis 3.3.1, Algorithm 3.1). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/vmath.h"
#include "prep/contour.h"

#define EPS 1e-12

/* The four side faces of an axis-aligned box of half-size h over [y0, y1], ids id0 .. id0 + 3:
 * +Z, +X, -Z, -X faces, each with its outward normal. */
static void box_faces(contour_patch *p, int id0, double h, double y0, double y1)
{
    const double f[4][6] = {
        {-h, h, h, h, 0, 1}, {h, h, h, -h, 1, 0}, {h, -h, -h, -h, 0, -1}, {-h, -h, -h, h, -1, 0}};
    for (int k = 0; k < 4; k++) {
        p[k].id = id0 + k;
        p[k].ymin = y0;
        p[k].ymax = y1;
        p[k].seg = (contour_seg){f[k][0], f[k][1], f[k][2], f[k][3]};
        p[k].nx = f[k][4];
        p[k].nz = f[k][5];
    }
}

static void assert_band(const contour_set *c, size_t b, double y0, double y1, const int *ids, size_t n)
{
    assert_true(b < c->nband);
    const contour_band *B = &c->bands[b];
    assert_true(fabs(B->y0 - y0) < EPS && fabs(B->y1 - y1) < EPS);
    assert_int_equal(B->count, n);
    for (size_t k = 0; k < n; k++) assert_int_equal(c->edges[c->band_edges[B->first + k]].id, ids[k]);
}

static void test_three_stacked_boxes(void **st)
{
    (void)st;
    contour_patch p[13];
    box_faces(p, 0, 1.0, 0.0, 1.0);   /* bottom box */
    box_faces(p + 4, 10, 0.5, 1.0, 2.0);
    box_faces(p + 8, 20, 0.25, 2.0, 2.5);
    /* a pole in front of all three, from the ground to the top: in every band */
    p[12] = (contour_patch){.id = 30, .ymin = 0.0, .ymax = 2.5, .seg = {-0.1, 3, 0.1, 3}, .nx = 0, .nz = 1};
    contour_set c;
    ldir_err e = {0};
    assert_int_equal(contour_form(p, 13, &c, &e), 0);
    assert_int_equal(c.nband, 3);
    assert_int_equal(c.nskip, 0);
    assert_int_equal(c.nedge, 13);
    const int b0[] = {0, 1, 2, 3, 30}, b1[] = {10, 11, 12, 13, 30}, b2[] = {20, 21, 22, 23, 30};
    assert_band(&c, 0, 0.0, 1.0, b0, 5);
    assert_band(&c, 1, 1.0, 2.0, b1, 5);
    assert_band(&c, 2, 2.0, 2.5, b2, 5);
    /* every edge's normal is unit, perpendicular to its segment and points away from the axis */
    for (size_t k = 0; k < c.nedge; k++) {
        const contour_edge *ed = &c.edges[k];
        double dx = ed->seg.x1 - ed->seg.x0, dz = ed->seg.z1 - ed->seg.z0;
        double mx = 0.5 * (ed->seg.x0 + ed->seg.x1), mz = 0.5 * (ed->seg.z0 + ed->seg.z1);
        assert_true(fabs(hypot(ed->nx, ed->nz) - 1) < EPS);
        assert_true(fabs(dx * ed->nx + dz * ed->nz) < EPS);
        assert_true(mx * ed->nx + mz * ed->nz > 0);
        assert_int_equal(ed->patch, k);
    }
    contour_free(&c);
}

static void test_overlap_gap_and_order(void **st)
{
    (void)st;
    /* Input order scrambled; patch 5 overlaps the two halves; a gap between 2 and 3 is dropped. */
    contour_patch p[4] = {
        {.id = 7, .ymin = 3.0, .ymax = 4.0, .seg = {0, 1, 1, 1}, .nz = 1},
        {.id = 2, .ymin = 1.0, .ymax = 2.0, .seg = {0, 1, 1, 1}, .nz = 1},
        {.id = 1, .ymin = 0.0, .ymax = 1.0, .seg = {0, 1, 1, 1}, .nz = 1},
        {.id = 5, .ymin = 0.5, .ymax = 1.5, .seg = {0, 2, 1, 2}, .nz = 1},
    };
    contour_set c;
    ldir_err e = {0};
    assert_int_equal(contour_form(p, 4, &c, &e), 0);
    /* [0,.5) {1}, [.5,1) {1,5}, [1,1.5) {2,5}, [1.5,2) {2}, [3,4) {7}; edges listed in input order */
    assert_int_equal(c.nband, 5);
    const int a[] = {1}, b[] = {1, 5}, d[] = {2, 5}, f[] = {2}, g[] = {7};
    assert_band(&c, 0, 0.0, 0.5, a, 1);
    assert_band(&c, 1, 0.5, 1.0, b, 2);
    assert_band(&c, 2, 1.0, 1.5, d, 2);
    assert_band(&c, 3, 1.5, 2.0, f, 1);
    assert_band(&c, 4, 3.0, 4.0, g, 1);
    contour_free(&c);
}

static void test_near_equal_demarcations_merge(void **st)
{
    (void)st;
    /* Two faces of one box whose tops differ by float noise: one band, no sliver. */
    contour_patch p[2] = {
        {.id = 0, .ymin = 0.0, .ymax = 1.0, .seg = {0, 1, 1, 1}, .nz = 1},
        {.id = 1, .ymin = 1e-12, .ymax = 1.0 + 1e-12, .seg = {1, 1, 1, 0}, .nx = 1},
    };
    contour_set c;
    ldir_err e = {0};
    assert_int_equal(contour_form(p, 2, &c, &e), 0);
    assert_int_equal(c.nband, 1);
    assert_int_equal(c.bands[0].count, 2);
    contour_free(&c);
}

static void test_skips_and_errors(void **st)
{
    (void)st;
    contour_patch p[4] = {
        {.id = 0, .ymin = 0.0, .ymax = 1.0, .seg = {0, 1, 1, 1}, .nx = 0.3, .nz = 2}, /* oblique facing */
        {.id = 1, .ymin = 0.5, .ymax = 0.5, .seg = {0, 0, 1, 0}, .nz = 1},            /* flat: a top */
        {.id = 2, .ymin = 0.0, .ymax = 1.0, .seg = {0, 0, 1, 0}, .nx = 1},            /* faces along itself */
        {.id = 3, .ymin = 0.0, .ymax = 1.0, .seg = {2, 2, 2, 2}, .nz = 1},            /* no length */
    };
    contour_set c;
    ldir_err e = {0};
    assert_int_equal(contour_form(p, 4, &c, &e), 0);
    assert_int_equal(c.nedge, 1);
    assert_int_equal(c.nband, 1);
    assert_int_equal(c.nskip, 3);
    assert_int_equal(c.skipped[0], 1);
    assert_int_equal(c.skip_reason[0], CONTOUR_SKIP_FLAT);
    assert_int_equal(c.skipped[1], 2);
    assert_int_equal(c.skip_reason[1], CONTOUR_SKIP_NOEDGE);
    assert_int_equal(c.skipped[2], 3);
    assert_int_equal(c.skip_reason[2], CONTOUR_SKIP_NOEDGE);
    /* the oblique facing direction becomes the segment's unit normal on the same side */
    assert_true(fabs(c.edges[0].nx) < EPS && fabs(c.edges[0].nz - 1) < EPS);
    contour_free(&c);

    contour_patch bad = {.id = 4, .ymin = 2.0, .ymax = 1.0, .seg = {0, 1, 1, 1}, .nz = 1};
    assert_int_equal(contour_form(&bad, 1, &c, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "patch 4"));
    bad.ymax = NAN;
    assert_int_equal(contour_form(&bad, 1, &c, &e), LDIR_ERANGE);
    bad = (contour_patch){.id = -1, .ymin = 0, .ymax = 1, .seg = {0, 1, 1, 1}, .nz = 1};
    assert_int_equal(contour_form(&bad, 1, &c, &e), LDIR_ERANGE);
    /* no patches: no bands, no error */
    assert_int_equal(contour_form(NULL, 0, &c, &e), 0);
    assert_int_equal(c.nband, 0);
    contour_free(&c);
}

/* Deterministic uniform in [-1, 1). */
static double rnd(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (double)(*s >> 8) / (double)(1u << 23) - 1.0;
}

static void test_fit_noisy_collinear(void **st)
{
    (void)st;
    /* Points on the line through (1, 2) with direction 30 degrees, t in [-2, 3], perpendicular
     * noise up to 0.01, shuffled along t. */
    enum { N = 200 };
    double xz[2 * N];
    const double ux = cos(LDIR_PI / 6), uz = sin(LDIR_PI / 6), noise = 0.01;
    uint32_t s = 12345;
    for (int i = 0; i < N; i++) {
        double t = i == 0 ? -2.0 : i == 1 ? 3.0 : 0.5 + 2.5 * rnd(&s);
        double w = noise * rnd(&s);
        xz[2 * i] = 1 + t * ux - w * uz;
        xz[2 * i + 1] = 2 + t * uz + w * ux;
    }
    contour_seg g;
    ldir_err e = {0};
    assert_int_equal(contour_fit_segment(xz, N, &g, &e), 0);
    /* the ends may come out in either order */
    double ex0 = 1 - 2 * ux, ez0 = 2 - 2 * uz, ex1 = 1 + 3 * ux, ez1 = 2 + 3 * uz;
    if (hypot(g.x0 - ex0, g.z0 - ez0) > hypot(g.x1 - ex0, g.z1 - ez0)) {
        contour_seg r = {g.x1, g.z1, g.x0, g.z0};
        g = r;
    }
    assert_true(hypot(g.x0 - ex0, g.z0 - ez0) < 3 * noise);
    assert_true(hypot(g.x1 - ex1, g.z1 - ez1) < 3 * noise);
    double dx = g.x1 - g.x0, dz = g.z1 - g.z0, L = hypot(dx, dz);
    assert_true(fabs(dx / L * uz - dz / L * ux) < 3 * noise / 5.0); /* sin of the angle error */

    /* exact collinear points give the exact extreme points */
    double line[] = {0, 0, 2, 2, 1, 1, -1, -1};
    assert_int_equal(contour_fit_segment(line, 4, &g, &e), 0);
    double lo = fmin(g.x0, g.x1), hi = fmax(g.x0, g.x1);
    assert_true(fabs(lo + 1) < 1e-12 && fabs(hi - 2) < 1e-12);
    assert_true(fabs(g.x0 - g.z0) < 1e-12 && fabs(g.x1 - g.z1) < 1e-12);
}

static void test_fit_degenerate(void **st)
{
    (void)st;
    contour_seg g;
    ldir_err e = {0};
    double one[] = {1, 2};
    assert_int_equal(contour_fit_segment(one, 1, &g, &e), LDIR_EDEGENERATE);
    double same[] = {1, 2, 1, 2, 1, 2};
    assert_int_equal(contour_fit_segment(same, 3, &g, &e), LDIR_EDEGENERATE);
    double nan[] = {1, 2, NAN, 2};
    assert_int_equal(contour_fit_segment(nan, 2, &g, &e), LDIR_ERANGE);
}

static void test_alloc_failures(void **st)
{
    (void)st;
    contour_patch p[12];
    box_faces(p, 0, 1.0, 0.0, 1.0);
    box_faces(p + 4, 10, 0.5, 0.5, 2.0);
    box_faces(p + 8, 20, 0.25, 2.0, 2.5);
    int failed = 0;
    for (long n = 1; n < 200; n++) {
        contour_set c;
        ldir_err e = {0};
        alloc_fail_at(n);
        int rc = contour_form(p, 12, &c, &e);
        alloc_fail_at(0);
        if (rc == 0) { contour_free(&c); break; }
        assert_int_equal(rc, LDIR_ENOMEM);
        assert_int_equal(c.nband, 0);
        failed++;
    }
    assert_true(failed > 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_three_stacked_boxes),
        cmocka_unit_test(test_overlap_gap_and_order),
        cmocka_unit_test(test_near_equal_demarcations_merge),
        cmocka_unit_test(test_skips_and_errors),
        cmocka_unit_test(test_fit_noisy_collinear),
        cmocka_unit_test(test_fit_degenerate),
        cmocka_unit_test(test_alloc_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
