/* test_patch.c: prep stage 2 (thesis 3.2.2): region growing under constraints a-d, on CPU
 * ray-cast views of analytic shapes with normals from stage 1. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/camera.h"
#include "helpers_raycast.h"
#include "prep/normals.h"
#include "prep/patch.h"
#include "prep/rect.h"
#include <time.h>

/* ---- views ray-cast through helpers_raycast.h ---- */

typedef struct view_buf {
    prep_view v;
    float *pos, *depth, *nrm;
    uint8_t *valid, *has_n;
    int *face;        /* rc_shape * 8 + face (boxes: 0..5 by axis and sign), -1 background */
} view_buf;

static void view_make(view_buf *vb, const cam *c, const rc_shape *sh, int nsh, const prep_params *p)
{
    int w = c->w, h = c->h;
    memset(vb, 0, sizeof *vb);
    vb->pos = calloc((size_t)w * h * 3, sizeof(float));
    vb->nrm = calloc((size_t)w * h * 3, sizeof(float));
    vb->depth = calloc((size_t)w * h, sizeof(float));
    vb->valid = calloc((size_t)w * h, 1);
    vb->has_n = calloc((size_t)w * h, 1);
    vb->face = calloc((size_t)w * h, sizeof(int));
    assert_true(vb->pos && vb->nrm && vb->depth && vb->valid && vb->has_n && vb->face);
    v3 o = cam_center(c);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            int idx = j * w + i, id = -1;
            v3 d = cam_ray_dir(c, i + 0.5, j + 0.5);
            double best = 0;
            v3 n;
            int f;
            int k = rc_cast(sh, nsh, o, d, &best, &n, &f);
            if (k >= 0) id = k * 8 + f;
            vb->face[idx] = id;
            if (id < 0) continue;
            v3 q = v3_add(o, v3_scale(d, best));
            vb->pos[3 * idx] = (float)q.x;
            vb->pos[3 * idx + 1] = (float)q.y;
            vb->pos[3 * idx + 2] = (float)q.z;
            vb->depth[idx] = (float)m4_mul_point(c->w2c, q).z;
            vb->valid[idx] = 1;
        }
    vb->v = (prep_view){.w = w, .h = h, .c = *c, .pos = vb->pos, .valid = vb->valid, .depth = vb->depth};
    ldir_err e = {0};
    assert_int_equal(normals_compute(&vb->v, p, vb->nrm, vb->has_n, &e), 0);
}

static void view_free(view_buf *vb)
{
    free(vb->pos);
    free(vb->depth);
    free(vb->nrm);
    free(vb->valid);
    free(vb->has_n);
    free(vb->face);
}

#define W 296
#define H 222
#define RADIUS 3.0
#define FOV 30.0
#define SLACK 1e-4 /* metres: float positions against double bounds */

static void categorise(view_buf *vb, const prep_params *p, patch_set *ps)
{
    ldir_err e = {0};
    assert_int_equal(patch_categorise(&vb->v, vb->nrm, vb->has_n, p, ps, &e), 0);
}

/* Every pixel with a normal is in exactly one patch, the others in none; stats match labels. */
static void check_consistent(const view_buf *vb, const patch_set *ps)
{
    int n = ps->n;
    int *count = calloc((size_t)n + 1, sizeof(int));
    assert_non_null(count);
    for (int k = 0; k < W * H; k++) {
        int l = ps->label[k];
        assert_int_equal(l >= 0, vb->has_n[k] != 0);
        if (l < 0) continue;
        assert_true(l < n);
        count[l]++;
        const patch_info *pi = &ps->p[l];
        int i = k % W, j = k / W;
        assert_true(i >= pi->x0 && i < pi->x1 && j >= pi->y0 && j < pi->y1);
        assert_true(vb->pos[3 * k + 1] >= pi->y_min - 1e-6 && vb->pos[3 * k + 1] <= pi->y_max + 1e-6);
    }
    for (int l = 0; l < n; l++) {
        assert_int_equal(count[l], ps->p[l].count);
        assert_int_equal(ps->label[ps->p[l].seed], l);
        assert_true(fabs(v3_len(ps->p[l].mean_n) - 1) < 1e-9);
    }
    free(count);
}

/* A box seen at azimuth 45: one patch per visible face (2 from the side, 3 with the top). */
static void box_faces(const cam *c, int nfaces)
{
    prep_params p;
    params_defaults(&p);
    rc_shape box = {.kind = RC_BOX, .a = {-0.2, -0.2, -0.2}, .b = {0.2, 0.2, 0.2}};
    view_buf vb;
    view_make(&vb, c, &box, 1, &p);
    patch_set ps;
    categorise(&vb, &p, &ps);
    check_consistent(&vb, &ps);
    int faces[6] = {0}, total = 0;
    for (int k = 0; k < W * H; k++)
        if (vb.face[k] >= 0) faces[vb.face[k]]++, total++;
    int seen = 0, dom_ids[6];
    for (int f = 0; f < 6; f++) {
        if (faces[f] < total / 50) continue; /* a face seen at a sliver is not "visible" */
        /* the patch holding most of this face's pixels holds >= 95% of them */
        int *hist = calloc((size_t)ps.n, sizeof(int));
        assert_non_null(hist);
        for (int k = 0; k < W * H; k++)
            if (vb.face[k] == f && ps.label[k] >= 0) hist[ps.label[k]]++;
        int dom = 0;
        for (int l = 1; l < ps.n; l++)
            if (hist[l] > hist[dom]) dom = l;
        print_message("face %d: %d px, patch %d holds %d\n", f, faces[f], dom, hist[dom]);
        assert_true(hist[dom] >= 0.95 * faces[f]);
        /* and almost nothing else */
        assert_true(ps.p[dom].count <= 1.05 * faces[f]);
        for (int s = 0; s < seen; s++) assert_int_not_equal(dom_ids[s], dom);
        dom_ids[seen++] = dom;
        free(hist);
    }
    assert_int_equal(seen, nfaces);
    int big = 0;
    for (int l = 0; l < ps.n; l++) big += ps.p[l].count >= total / 50;
    print_message("%d patches, %d of them with >= 2%% of the box\n", ps.n, big);
    assert_int_equal(big, nfaces);
    patch_set_free(&ps);
    view_free(&vb);
}

static void test_box_side(void **st)
{
    (void)st;
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, 0.0, 45.0, FOV, W, H, &e), 0);
    box_faces(&c, 2);
}

static void test_box_top(void **st)
{
    (void)st;
    cam c;
    ldir_err e = {0};
    double a = DEG2RAD(45.0);
    assert_int_equal(cam_look_at(&c, v3_make(RADIUS * sin(a), 1.2, RADIUS * cos(a)), v3_make(0, 0, 0), FOV, W, H, &e), 0);
    box_faces(&c, 3);
}

/* Top-view length of the row edges of every patch, and their bound from an independent D:
 * returns the largest edge / bound ratio; asserts all <= 1. dfun gives D for a midpoint. */
typedef double (*dist_fn)(double mx, double mz, double ex, double ez);

static double check_rows(const view_buf *vb, const patch_set *ps, double tan_h, dist_fn D)
{
    double worst = 0;
    for (int l = 0; l < ps->n; l++)
        for (int j = ps->p[l].y0; j < ps->p[l].y1; j++) {
            int lo = -1, hi = -1;
            for (int i = ps->p[l].x0; i < ps->p[l].x1; i++)
                if (ps->label[j * W + i] == l) {
                    if (lo < 0) lo = i;
                    hi = i;
                }
            if (lo < 0 || lo == hi) continue;
            const float *a = vb->pos + 3 * (j * W + lo), *b = vb->pos + 3 * (j * W + hi);
            double ex = b[0] - a[0], ez = b[2] - a[2], len = sqrt(ex * ex + ez * ez);
            double bound = 2 * D(0.5 * (a[0] + b[0]), 0.5 * (a[2] + b[2]), ex, ez) * tan_h;
            assert_true(len <= bound + SLACK);
            if (len / bound > worst) worst = len / bound;
        }
    return worst;
}

/* Chords of a cylinder coaxial with the sampling circle: the bisector is radial, D = R - |m|. */
static double cyl_dist(double mx, double mz, double ex, double ez)
{
    (void)ex;
    (void)ez;
    return RADIUS - sqrt(mx * mx + mz * mz);
}

/* A cylinder r = 0.3 on the axis, 1 m tall, with a 10 degree walk-through fov: eq. 3.1 allows
 * d = 2 (R - r cos) tan 5 deg ~ 0.47 m, less than the 0.6 m it shows, so the bound must split it
 * and no patch's row is longer than d; the y-range stays below 2 (R - r) tan 5 deg. */
static void test_cylinder_size_bound(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    p.patch_fov_h_deg = 10;
    p.patch_fov_v_deg = 10;
    p.patch_spread_theta_deg = 180; /* only (d) may split it */
    p.patch_spread_phi_deg = 360;
    rc_shape cyl = {.kind = RC_CYL, .a = {0, -0.5, 0}, .b = {0, 0.5, 0}, .r = 0.3};
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, 0.0, 20.0, FOV, W, H, &e), 0);
    view_buf vb;
    view_make(&vb, &c, &cyl, 1, &p);
    patch_set ps;
    categorise(&vb, &p, &ps);
    check_consistent(&vb, &ps);
    double tan5 = tan(DEG2RAD(5.0));
    double worst = check_rows(&vb, &ps, tan5, cyl_dist);
    int big = 0;
    for (int l = 0; l < ps.n; l++) {
        assert_true(ps.p[l].y_max - ps.p[l].y_min <= 2 * (RADIUS - 0.3) * tan5 + SLACK);
        big += ps.p[l].count > 500;
    }
    print_message("cylinder: %d patches (%d large), longest row edge %.3f of its bound\n", ps.n, big, worst);
    assert_true(big >= 4);     /* split both ways: at least 2 x 2 */
    assert_true(worst > 0.9);  /* and the patches do reach the bound: it is what splits them */
    patch_set_free(&ps);
    /* with the camera's own 30 degree fov the visible half fits one patch horizontally */
    params_defaults(&p);
    p.patch_spread_theta_deg = 180;
    p.patch_spread_phi_deg = 360;
    categorise(&vb, &p, &ps);
    int max_count = 0;
    for (int l = 0; l < ps.n; l++)
        if (ps.p[l].count > max_count) max_count = ps.p[l].count;
    int n_valid = 0;
    for (int k = 0; k < W * H; k++) n_valid += vb.has_n[k];
    assert_true(max_count > 0.9 * n_valid);
    patch_set_free(&ps);
    view_free(&vb);
}

/* Oblique plane through the origin, normal at 60 degrees from the camera direction: its visible
 * part is ~4 m wide, and eq. 3.1 (D measured along the plane normal to the circle) allows ~1.6 m,
 * so one constant normal still yields several patches, each within the bound. */
static v3 plane_n;
static double plane_dist(double mx, double mz, double ex, double ez)
{
    (void)ex;
    (void)ez;
    /* ray from m along the horizontal plane normal (toward the camera at +Z) to the circle */
    double bx = plane_n.x, bz = plane_n.z, l = sqrt(bx * bx + bz * bz);
    bx /= l, bz /= l;
    double mb = mx * bx + mz * bz, c = mx * mx + mz * mz - RADIUS * RADIUS;
    return -mb + sqrt(mb * mb - c);
}

static void test_plane_splits(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    double a = DEG2RAD(60.0);
    plane_n = v3_make(sin(a), 0, cos(a));
    rc_shape pl = rc_rect(v3_make(0, 0, 0), plane_n, v3_make(0, 1, 0), 0.4, 6.0);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, 0.0, 0.0, FOV, W, H, &e), 0);
    view_buf vb;
    view_make(&vb, &c, &pl, 1, &p);
    patch_set ps;
    categorise(&vb, &p, &ps);
    check_consistent(&vb, &ps);
    double worst = check_rows(&vb, &ps, tan(DEG2RAD(FOV / 2)), plane_dist);
    int big = 0;
    for (int l = 0; l < ps.n; l++) big += ps.p[l].count > 1000;
    print_message("oblique plane: %d patches (%d large), longest row edge %.3f of its bound\n", ps.n,
                  big, worst);
    assert_true(big >= 2);
    assert_true(worst > 0.9);
    patch_set_free(&ps);
    view_free(&vb);
}

/* (c): two fronto-parallel panels, one 0.3 m in front of the other, overlapping in the image:
 * same normal, smooth to (a) and (b), but never one patch. */
static void test_depth_step_separates(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    rc_shape sh[2] = {rc_rect(v3_make(-0.1, 0, 0), v3_make(0, 0, 1), v3_make(1, 0, 0), 0.25, 0.25),
                   rc_rect(v3_make(0.15, 0, 0.3), v3_make(0, 0, 1), v3_make(1, 0, 0), 0.2, 0.2)};
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, 0.0, 0.0, FOV, W, H, &e), 0);
    view_buf vb;
    view_make(&vb, &c, sh, 2, &p);
    patch_set ps;
    categorise(&vb, &p, &ps);
    check_consistent(&vb, &ps);
    int *owner = malloc((size_t)ps.n * sizeof(int));
    assert_non_null(owner);
    for (int l = 0; l < ps.n; l++) owner[l] = -1;
    for (int k = 0; k < W * H; k++) {
        int l = ps.label[k];
        if (l < 0) continue;
        if (owner[l] < 0) owner[l] = vb.face[k];
        assert_int_equal(owner[l], vb.face[k]);
    }
    /* and each panel is essentially one patch */
    int big = 0;
    for (int l = 0; l < ps.n; l++) big += ps.p[l].count > 2000;
    assert_int_equal(big, 2);
    free(owner);
    /* with (c) switched off the two panels merge */
    patch_set_free(&ps);
    p.patch_dz = 10;
    categorise(&vb, &p, &ps);
    big = 0;
    for (int l = 0; l < ps.n; l++) big += ps.p[l].count > 2000;
    assert_int_equal(big, 1);
    patch_set_free(&ps);
    view_free(&vb);
}

/* (b) on a sphere, whose normals turn both ways: every patch's polar-angle range and its range
 * of (azimuth - seed azimuth) * sin(polar) stay within the spreads, and the sphere needs several. */
static void test_normal_spread(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    p.patch_spread_theta_deg = 20;
    p.patch_spread_phi_deg = 25;
    rc_shape sph = {.kind = RC_SPHERE, .a = {0, 0, 0}, .r = 0.4};
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, 0.1, 30.0, FOV, W, H, &e), 0);
    view_buf vb;
    view_make(&vb, &c, &sph, 1, &p);
    patch_set ps;
    categorise(&vb, &p, &ps);
    check_consistent(&vb, &ps);
    for (int l = 0; l < ps.n; l++) {
        double flo = 1e9, fhi = -1e9, tlo = 1e9, thi = -1e9;
        const float *s = vb.nrm + 3 * ps.p[l].seed;
        double phis = RAD2DEG(atan2(s[0], s[2]));
        for (int k = 0; k < W * H; k++) {
            if (ps.label[k] != l) continue;
            const float *n = vb.nrm + 3 * k;
            double t = RAD2DEG(acos(n[1] > 1 ? 1 : n[1]));
            double d = RAD2DEG(atan2(n[0], n[2])) - phis;
            while (d > 180) d -= 360;
            while (d < -180) d += 360;
            d *= sin(DEG2RAD(t));
            if (d < flo) flo = d;
            if (d > fhi) fhi = d;
            if (t < tlo) tlo = t;
            if (t > thi) thi = t;
        }
        assert_true(thi - tlo <= p.patch_spread_theta_deg + 1e-3);
        assert_true(fhi - flo <= p.patch_spread_phi_deg + 1e-3);
    }
    int big = 0;
    for (int l = 0; l < ps.n; l++) big += ps.p[l].count > 300;
    print_message("sphere with 20/25 deg spreads: %d patches, %d large\n", ps.n, big);
    assert_true(big >= 6); /* ~170 x 170 degrees of normals in 20 x 25 degree pieces */
    patch_set_free(&ps);
    view_free(&vb);
}

static double ms_since(const struct timespec *t0)
{
    struct timespec t1;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    return (t1.tv_sec - t0->tv_sec) * 1e3 + (t1.tv_nsec - t0->tv_nsec) * 1e-6;
}

/* Stages 1-3 on one 296x222 view of several shapes: rectangles lie inside their own patch, and
 * the timings are reported (they are not asserted: machines differ). */
static void test_stages_1_to_3(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    p.patch_spread_theta_deg = 20;
    p.patch_spread_phi_deg = 20;
    rc_shape sh[4] = {{.kind = RC_SPHERE, .a = {-0.45, 0.1, 0.2}, .r = 0.3},
                   {.kind = RC_BOX, .a = {0.2, -0.4, -0.1}, .b = {0.6, 0.0, 0.3}},
                   {.kind = RC_CYL, .a = {0.35, 0.0, 0.1}, .b = {0.35, 0.5, 0.1}, .r = 0.15},
                   rc_rect(v3_make(0, 0, -0.8), v3_make(0.2, 0, 1), v3_make(0, 1, 0), 2, 2)};
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, 0.0, 10.0, FOV, W, H, &e), 0);
    view_buf vb;
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    view_make(&vb, &c, sh, 4, &p); /* ray casting + normals */
    double t_view = ms_since(&t0);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    assert_int_equal(normals_compute(&vb.v, &p, vb.nrm, vb.has_n, &e), 0);
    double t_n = ms_since(&t0);
    patch_set ps;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    categorise(&vb, &p, &ps);
    double t_p = ms_since(&t0);
    check_consistent(&vb, &ps);
    rect_list rl = {0};
    clock_gettime(CLOCK_MONOTONIC, &t0);
    assert_int_equal(rect_patches(&ps, &p, &rl, &e), 0);
    double t_r = ms_since(&t0);
    long covered = 0, labelled = 0;
    for (int k = 0; k < rl.n; k++)
        for (int j = rl.r[k].y0; j < rl.r[k].y1; j++)
            for (int i = rl.r[k].x0; i < rl.r[k].x1; i++) {
                assert_int_equal(ps.label[j * W + i], rl.r[k].patch);
                covered++;
            }
    for (int k = 0; k < W * H; k++) labelled += ps.label[k] >= 0;
    print_message("view %.1f ms; normals %.2f ms, %d patches %.2f ms, %d rectangles (%.1f%% of "
                  "patch pixels) %.2f ms\n", t_view, t_n, ps.n, t_p, rl.n, 100.0 * covered / labelled, t_r);
    assert_true(rl.n >= 10);
    assert_true(covered > labelled / 2);
    rect_list_free(&rl);
    patch_set_free(&ps);
    view_free(&vb);
}

static void test_circle_distance(void **st)
{
    (void)st;
    /* from the centre any direction gives r; from (1, 0) toward +x, r - 1; toward -x, r + 1 */
    assert_true(fabs(patch_circle_distance(0, 0, 0.3, -0.4, 3) - 3) < 1e-12);
    assert_true(fabs(patch_circle_distance(1, 0, 2, 0, 3) - 2) < 1e-12);
    assert_true(fabs(patch_circle_distance(1, 0, -5, 0, 3) - 4) < 1e-12);
    /* outside the circle, looking away: no intersection */
    assert_true(patch_circle_distance(4, 0, 1, 0, 3) < 0);
}

static void test_bad_input(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3, 0, 0, 30, 4, 4, &e), 0);
    float pos[48] = {0}, depth[16] = {0}, n[48] = {0};
    uint8_t valid[16] = {0}, has[16] = {0};
    prep_view v = {.w = 4, .h = 5, .c = c, .pos = pos, .valid = valid, .depth = depth};
    patch_set ps;
    assert_int_equal(patch_categorise(&v, n, has, &p, &ps, &e), LDIR_EFORMAT);
    assert_null(ps.label);
    v.h = 4;
    p.patch_dz = -1;
    assert_int_equal(patch_categorise(&v, n, has, &p, &ps, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "patch_dz"));
    /* nothing with a normal: no patches, all labels -1 */
    params_defaults(&p);
    assert_int_equal(patch_categorise(&v, n, has, &p, &ps, &e), 0);
    assert_int_equal(ps.n, 0);
    for (int k = 0; k < 16; k++) assert_int_equal(ps.label[k], -1);
    patch_set_free(&ps);
}

/* Fault injection: every allocation of stages 2 and 3 may fail; each failure is LDIR_ENOMEM with
 * nothing leaked (ASan's leak checker would say) and nothing half-returned. */
static void test_out_of_memory(void **st)
{
    (void)st;
    prep_params p;
    params_defaults(&p);
    rc_shape box = {.kind = RC_BOX, .a = {-0.2, -0.2, -0.2}, .b = {0.2, 0.2, 0.2}};
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, RADIUS, 0.0, 45.0, FOV, W, H, &e), 0);
    view_buf vb;
    view_make(&vb, &c, &box, 1, &p);
    int failures = 0;
    for (long n = 1; n < 64; n++) {
        patch_set ps;
        alloc_fail_at(n);
        int rc = patch_categorise(&vb.v, vb.nrm, vb.has_n, &p, &ps, &e);
        if (rc == 0) {
            rect_list rl = {0};
            rc = rect_patches(&ps, &p, &rl, &e);
            alloc_fail_at(0);
            rect_list_free(&rl);
            patch_set_free(&ps);
            if (rc == 0) break; /* n is past the last allocation */
        }
        alloc_fail_at(0);
        assert_int_equal(rc, LDIR_ENOMEM);
        failures++;
    }
    assert_true(failures >= 8);
    view_free(&vb);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_box_side),
        cmocka_unit_test(test_box_top),
        cmocka_unit_test(test_cylinder_size_bound),
        cmocka_unit_test(test_plane_splits),
        cmocka_unit_test(test_depth_step_separates),
        cmocka_unit_test(test_normal_spread),
        cmocka_unit_test(test_stages_1_to_3),
        cmocka_unit_test(test_circle_distance),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_out_of_memory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
