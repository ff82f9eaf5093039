/* test_raster.c: the virtual range scanner against analytic geometry (raster.h accuracy bounds:
 * P on the surface, P reprojects to its own pixel centre, Z is P's camera depth). */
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

#include "capture/glctx.h"
#include "capture/raster.h"
#include "core/camera.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "image/image.h"

#define SURF_TOL 1e-4   /* P on the analytic surface, metres (raster.h) */
#define REPROJ_TOL 0.01 /* P reprojects to its pixel centre, pixels */
#define DEPTH_TOL 1e-5  /* Z vs P's camera depth, relative */

static double max_surf_err; /* largest measured surface error, reported at the end */

static scene_material mat_plain(float r, float g, float b)
{
    scene_material m;
    memset(&m, 0, sizeof m);
    m.color[0] = r; m.color[1] = g; m.color[2] = b;
    m.tex = TEX_NONE;
    return m;
}

static scene make_scene(scene_prim *prims, int n, scene_material *mats, int nm)
{
    scene s;
    memset(&s, 0, sizeof s);
    snprintf(s.path, sizeof s.path, "test.scene");
    s.prims = prims;
    s.nprims = n;
    s.materials = mats;
    s.nmaterials = nm;
    return s;
}

static scene_prim prim_sphere(v3 c, double r)
{
    scene_prim p;
    memset(&p, 0, sizeof p);
    p.kind = PRIM_SPHERE; p.a = c; p.radius = r; p.material = 0; p.scale = 1;
    return p;
}

/* Render s from camera c into *g (allocated here). */
static void render(const scene *s, const cam *c, gbuf *g)
{
    ldir_err e = {0};
    raster *r = NULL;
    int rc = raster_create(&r, s, &e);
    if (rc) print_error("%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(gbuf_alloc(g, c->w, c->h, &e), 0);
    rc = raster_render(r, c, g, &e);
    if (rc) print_error("%s\n", e.msg);
    assert_int_equal(rc, 0);
    raster_destroy(r);
}

/* Render with an existing raster (several views share one GL context: each costs ~0.1 s). */
static void render_with(raster *r, const cam *c, gbuf *g)
{
    ldir_err e = {0};
    assert_int_equal(gbuf_alloc(g, c->w, c->h, &e), 0);
    int rc = raster_render(r, c, g, &e);
    if (rc) print_error("%s\n", e.msg);
    assert_int_equal(rc, 0);
}

static raster *make_raster(const scene *s)
{
    ldir_err e = {0};
    raster *r = NULL;
    int rc = raster_create(&r, s, &e);
    if (rc) print_error("%s\n", e.msg);
    assert_int_equal(rc, 0);
    return r;
}

/* Every valid pixel: P reprojects to its centre, Z is P's depth; returns the valid count. */
static long check_projection(const gbuf *g, const cam *c)
{
    long n = 0;
    for (int j = 0; j < g->h; j++)
        for (int i = 0; i < g->w; i++) {
            size_t k = (size_t)j * g->w + i;
            if (!g->mask[k]) {
                assert_true(g->depth[k] == 0 && g->pos[3 * k] == 0 && g->rgb[3 * k] == 0);
                continue;
            }
            n++;
            v3 p = v3_make(g->pos[3 * k], g->pos[3 * k + 1], g->pos[3 * k + 2]);
            double u, v, d = cam_project(c, p, &u, &v);
            assert_true(d > 0);
            assert_true(fabs(u - (i + 0.5)) < REPROJ_TOL);
            assert_true(fabs(v - (j + 0.5)) < REPROJ_TOL);
            assert_true(fabs(g->depth[k] - d) <= DEPTH_TOL * d);
            v3 nn = v3_make(g->nrm[3 * k], g->nrm[3 * k + 1], g->nrm[3 * k + 2]);
            assert_true(fabs(v3_len(nn) - 1) < 1e-5);
        }
    return n;
}

static v3 gpos(const gbuf *g, size_t k) { return v3_make(g->pos[3 * k], g->pos[3 * k + 1], g->pos[3 * k + 2]); }
static void note_err(double err)
{
    if (err > max_surf_err) max_surf_err = err;
    assert_true(err < SURF_TOL);
}

static void test_sphere_exact_and_silhouette(void **st)
{
    (void)st;
    scene_material m = mat_plain(0.5f, 0.5f, 0.5f);
    v3 ctr = v3_make(0.1, 1.0, -0.2);
    double rad = 0.5;
    scene_prim p = prim_sphere(ctr, rad);
    scene s = make_scene(&p, 1, &m, 1);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3.0, 1.2, 30.0, 40.0, 160, 120, &e), 0);
    gbuf g;
    render(&s, &c, &g);
    long n = check_projection(&g, &c);
    assert_true(n > 1000);
    v3 o = cam_center(&c);
    /* analytic disc: the pixel-centre ray passes within rad of the centre */
    int *in = calloc((size_t)g.w * g.h, sizeof *in);
    for (int j = 0; j < g.h; j++)
        for (int i = 0; i < g.w; i++) {
            v3 d = cam_ray_dir(&c, i + 0.5, j + 0.5);
            double dist = v3_len(v3_cross(v3_sub(ctr, o), d));
            in[j * g.w + i] = dist < rad;
        }
    long rim_misses = 0;
    for (int j = 0; j < g.h; j++)
        for (int i = 0; i < g.w; i++) {
            size_t k = (size_t)j * g.w + i;
            if (g.mask[k]) note_err(fabs(v3_len(v3_sub(gpos(&g, k), ctr)) - rad));
            if (g.mask[k] == in[k]) continue;
            /* a mismatch is allowed only on the rim: a 4-neighbour on the other side */
            int rim = 0;
            const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
            for (int q = 0; q < 4; q++) {
                int ii = i + di[q], jj = j + dj[q];
                if (ii >= 0 && jj >= 0 && ii < g.w && jj < g.h && in[jj * g.w + ii] != in[k]) rim = 1;
            }
            assert_true(rim);
            rim_misses++;
        }
    assert_true(rim_misses < 10);
    free(in);
    gbuf_free(&g);
}

static void test_ellipsoid(void **st)
{
    (void)st;
    scene_material m = mat_plain(0.5f, 0.5f, 0.5f);
    scene_prim p = prim_sphere(v3_make(0.2, 0.9, 0.1), 0);
    p.kind = PRIM_ELLIPSOID;
    p.radii = v3_make(0.7, 0.4, 0.25);
    scene s = make_scene(&p, 1, &m, 1);
    raster *r = make_raster(&s);
    for (int view = 0; view < 3; view++) {
        cam c;
        ldir_err e = {0};
        assert_int_equal(cam_turntable(&c, 2.5, 1.6, 70.0 + 100 * view, 45.0, 128, 96, &e), 0);
        gbuf g;
        render_with(r, &c, &g);
        assert_true(check_projection(&g, &c) > 500);
        for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
            if (!g.mask[k]) continue;
            v3 q = v3_sub(gpos(&g, k), p.a);
            double f = sqrt(q.x * q.x / (0.49) + q.y * q.y / 0.16 + q.z * q.z / 0.0625);
            note_err(fabs(f - 1) * 0.25); /* level-set error times the smallest radius bounds the distance */
        }
        gbuf_free(&g);
    }
    raster_destroy(r);
}

static double seg_dist(v3 p, v3 a, v3 b, double *tax)
{
    v3 ab = v3_sub(b, a);
    double t = v3_dot(v3_sub(p, a), ab) / v3_dot(ab, ab);
    *tax = t;
    if (t < 0) t = 0;
    if (t > 1) t = 1;
    return v3_len(v3_sub(p, v3_add(a, v3_scale(ab, t))));
}

static void test_capsule_and_cylinder(void **st)
{
    (void)st;
    scene_material m = mat_plain(0.5f, 0.5f, 0.5f);
    v3 a = v3_make(-0.3, 0.5, 0.1), b = v3_make(0.4, 1.4, -0.2);
    double rad = 0.2, len = v3_len(v3_sub(b, a));
    for (int kind = PRIM_CAPSULE; kind <= PRIM_CYLINDER; kind++) {
        scene_prim p = prim_sphere(a, rad);
        p.kind = kind;
        p.b = b;
        scene s = make_scene(&p, 1, &m, 1);
        raster *r = make_raster(&s);
        long caps = 0;
        for (int view = 0; view < 4; view++) {
            cam c;
            ldir_err e = {0};
            /* views from the side, and from above/below so the ends are seen */
            v3 eye = v3_make(2.5 * sin(view * 1.7), 0.95 + (view - 1.5) * 1.2, 2.5 * cos(view * 1.7));
            assert_int_equal(cam_look_at(&c, eye, v3_make(0.05, 0.95, -0.05), 45.0, 128, 96, &e), 0);
            gbuf g;
            render_with(r, &c, &g);
            assert_true(check_projection(&g, &c) > 300);
            for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
                if (!g.mask[k]) continue;
                v3 q = gpos(&g, k);
                double tax, dseg = seg_dist(q, a, b, &tax);
                if (kind == PRIM_CAPSULE) {
                    note_err(fabs(dseg - rad));
                } else {
                    v3 w = v3_scale(v3_sub(b, a), 1 / len);
                    double y = v3_dot(v3_sub(q, a), w);
                    double radial = v3_len(v3_sub(v3_sub(q, a), v3_scale(w, y)));
                    double side = fabs(radial - rad) + fmax(0, -y) + fmax(0, y - len);
                    double cap = fmin(fabs(y), fabs(y - len)) + fmax(0, radial - rad);
                    note_err(fmin(side, cap));
                    if (cap < side) caps++;
                }
            }
            gbuf_free(&g);
        }
        if (kind == PRIM_CYLINDER) assert_true(caps > 100);
        raster_destroy(r);
    }
}

static void test_box_outside_and_inside(void **st)
{
    (void)st;
    scene_material m = mat_plain(0.5f, 0.5f, 0.5f);
    scene_prim p = prim_sphere(v3_make(-0.4, 0.2, -0.3), 0);
    p.kind = PRIM_BOX;
    p.b = v3_make(0.5, 1.1, 0.35);
    for (int inside = 0; inside < 2; inside++) {
        if (inside) { p.a = v3_make(-3, -1, -4); p.b = v3_make(3, 3, 2); }
        scene s = make_scene(&p, 1, &m, 1);
        cam c;
        ldir_err e = {0};
        assert_int_equal(cam_look_at(&c, inside ? v3_make(0.3, 1.0, 0.5) : v3_make(1.8, 1.9, 2.2),
                                     v3_make(0, 0.6, 0), 60.0, 128, 96, &e), 0);
        gbuf g;
        render(&s, &c, &g);
        long n = check_projection(&g, &c);
        if (inside) assert_int_equal(n, g.w * g.h); /* a room: every pixel sees a wall */
        else assert_true(n > 500);
        for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
            if (!g.mask[k]) continue;
            v3 q = gpos(&g, k);
            double dl[6] = {fabs(q.x - p.a.x), fabs(q.x - p.b.x), fabs(q.y - p.a.y),
                            fabs(q.y - p.b.y), fabs(q.z - p.a.z), fabs(q.z - p.b.z)};
            double best = dl[0];
            for (int f = 1; f < 6; f++) best = fmin(best, dl[f]);
            double outside = fmax(0, fmax(p.a.x - q.x, q.x - p.b.x)) + fmax(0, fmax(p.a.y - q.y, q.y - p.b.y)) +
                             fmax(0, fmax(p.a.z - q.z, q.z - p.b.z));
            note_err(best + outside);
        }
        gbuf_free(&g);
    }
}

static void test_nearer_wins(void **st)
{
    (void)st;
    scene_material m[2] = {mat_plain(1, 0, 0), mat_plain(0, 0, 1)};
    scene_prim pr[2] = {prim_sphere(v3_make(0, 1, 0.8), 0.3), prim_sphere(v3_make(0, 1, -0.8), 0.7)};
    pr[1].material = 1;
    for (int order = 0; order < 2; order++) {
        scene_prim ps[2] = {pr[order], pr[1 - order]};
        scene s = make_scene(ps, 2, m, 2);
        cam c;
        ldir_err e = {0};
        assert_int_equal(cam_turntable(&c, 3.0, 1.0, 0.0, 40.0, 96, 72, &e), 0);
        gbuf g;
        render(&s, &c, &g);
        check_projection(&g, &c);
        size_t k = (size_t)36 * 96 + 48; /* the centre pixel sees the near, small red sphere */
        assert_true(g.mask[k]);
        assert_true(fabs(v3_len(v3_sub(gpos(&g, k), pr[0].a)) - 0.3) < SURF_TOL);
        assert_true(g.rgb[3 * k] > 0.9f && g.rgb[3 * k + 2] < 0.1f);
        /* a pixel near the left edge of the big sphere's disc, outside the small one: blue */
        int blue = 0;
        for (size_t q = 0; q < (size_t)96 * 72; q++)
            if (g.mask[q] && g.rgb[3 * q + 2] > 0.9f) {
                blue++;
                assert_true(fabs(v3_len(v3_sub(gpos(&g, q), pr[1].a)) - 0.7) < SURF_TOL);
            }
        assert_true(blue > 50);
        gbuf_free(&g);
    }
}

/* Mean row and column of the valid pixels. */
static void centroid(const gbuf *g, double *ci, double *cj)
{
    double si = 0, sj = 0;
    long n = 0;
    for (int j = 0; j < g->h; j++)
        for (int i = 0; i < g->w; i++)
            if (g->mask[(size_t)j * g->w + i]) { si += i; sj += j; n++; }
    assert_true(n > 0);
    *ci = si / n;
    *cj = sj / n;
}

static void test_orientation(void **st)
{
    (void)st;
    scene_material m = mat_plain(0.5f, 0.5f, 0.5f);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 4.0, 0.0, 0.0, 50.0, 80, 60, &e), 0);
    double ci, cj;
    scene_prim up = prim_sphere(v3_make(0, 1.0, 0), 0.3);
    scene s = make_scene(&up, 1, &m, 1);
    gbuf g;
    render(&s, &c, &g);
    centroid(&g, &ci, &cj);
    assert_true(cj < 30 - 5); /* world +Y: upper rows */
    assert_true(fabs(ci - 40) < 1);
    gbuf_free(&g);
    scene_prim right = prim_sphere(v3_make(1.0, 0, 0), 0.3);
    s = make_scene(&right, 1, &m, 1);
    render(&s, &c, &g);
    centroid(&g, &ci, &cj);
    assert_true(ci > 40 + 5); /* world +X: right for a camera on +Z */
    assert_true(fabs(cj - 30) < 1);
    gbuf_free(&g);
}

static void test_lambert_shading(void **st)
{
    (void)st;
    scene_material m = mat_plain(0.8f, 0.6f, 0.4f);
    scene_prim p = prim_sphere(v3_make(0, 1, 0), 0.6);
    scene s = make_scene(&p, 1, &m, 1);
    s.has_light = 1;
    s.light = v3_norm(v3_make(0.3, 1, 0.5));
    s.ambient = 0.2;
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3.0, 1.0, 20.0, 40.0, 96, 72, &e), 0);
    gbuf g;
    render(&s, &c, &g);
    double lit = 0, dark = 1;
    for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
        if (!g.mask[k]) continue;
        v3 n = v3_make(g.nrm[3 * k], g.nrm[3 * k + 1], g.nrm[3 * k + 2]);
        double nl = v3_dot(n, s.light);
        double f = 0.2 + 0.8 * (nl > 0 ? nl : 0);
        for (int ch = 0; ch < 3; ch++) assert_true(fabs(g.rgb[3 * k + ch] - m.color[ch] * f) < 1e-4);
        if (nl > 0.8) lit = fmax(lit, g.rgb[3 * k]);
        if (nl < -0.2) dark = fmin(dark, g.rgb[3 * k]);
    }
    assert_true(lit > dark + 0.4); /* toward the light is brighter than away */
    assert_true(fabs(dark - 0.8 * 0.2) < 1e-4); /* away: ambient only */
    gbuf_free(&g);
}

static void test_checker_two_colours(void **st)
{
    (void)st;
    scene_material m = mat_plain(1, 0, 0);
    m.tex = TEX_CHECKER;
    m.tex_size = 0.25;
    m.tex_color[2] = 1; /* blue */
    scene_prim p = prim_sphere(v3_make(0, 0, 0), 0);
    p.kind = PRIM_BOX;
    p.a = v3_make(-1, -0.5, -1);
    p.b = v3_make(1, 0, 1); /* the top face lies exactly on a cell boundary plane y = 0 */
    scene s = make_scene(&p, 1, &m, 1);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_look_at(&c, v3_make(0, 2.5, 2.5), v3_make(0, 0, 0), 50.0, 96, 72, &e), 0);
    gbuf g;
    render(&s, &c, &g);
    long red = 0, blue = 0;
    for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
        if (!g.mask[k]) continue;
        const float *q = g.rgb + 3 * k;
        int is_red = q[0] == 1 && q[1] == 0 && q[2] == 0, is_blue = q[0] == 0 && q[1] == 0 && q[2] == 1;
        assert_true(is_red || is_blue);
        /* the parity rule on the top face (y = 0, a cell boundary: evaluated just inside, in
         * cell row -1), away from cell edges */
        v3 pp = gpos(&g, k);
        double fx = pp.x / 0.25, fz = pp.z / 0.25;
        int on_edge = fabs(fx - round(fx)) < 1e-3 || fabs(fz - round(fz)) < 1e-3;
        if (pp.y > -1e-6 && !on_edge) {
            long par = (long)(floor(fx) + floor(fz) - 1);
            assert_int_equal(is_blue, (par % 2 + 2) % 2 == 1);
        }
        red += is_red;
        blue += is_blue;
    }
    assert_true(red > 200 && blue > 200);
    gbuf_free(&g);
}

/* Two cameras of different resolution through one raster: the FBO follows the camera. */
static void test_resolution_change(void **st)
{
    (void)st;
    scene_material m = mat_plain(0.5f, 0.5f, 0.5f);
    scene_prim p = prim_sphere(v3_make(0, 1, 0), 0.5);
    scene s = make_scene(&p, 1, &m, 1);
    ldir_err e = {0};
    raster *r;
    assert_int_equal(raster_create(&r, &s, &e), 0);
    const int res[3][2] = {{64, 48}, {101, 37}, {64, 48}};
    for (int k = 0; k < 3; k++) {
        cam c;
        gbuf g;
        assert_int_equal(cam_turntable(&c, 3.0, 1.0, 45.0 * k, 40.0, res[k][0], res[k][1], &e), 0);
        assert_int_equal(gbuf_alloc(&g, c.w, c.h, &e), 0);
        assert_int_equal(raster_render(r, &c, &g, &e), 0);
        assert_true(check_projection(&g, &c) > 100);
        gbuf_free(&g);
    }
    /* a G-buffer of the wrong size is refused */
    cam c;
    gbuf g;
    assert_int_equal(cam_turntable(&c, 3.0, 1.0, 0, 40.0, 64, 48, &e), 0);
    assert_int_equal(gbuf_alloc(&g, 32, 48, &e), 0);
    assert_int_equal(raster_render(r, &c, &g, &e), LDIR_ERANGE);
    gbuf_free(&g);
    raster_destroy(r);
}

static const char *tmpdir;

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* A mesh with its own image texture (Windows separators in the .mtl), rendered unlit: every valid
 * pixel has the texture's colour, and P lies on the quad's plane. */
static void test_mesh_textured_quad(void **st)
{
    (void)st;
    char path[1024], dir[1024];
    snprintf(dir, sizeof dir, "%s/textures", tmpdir);
    ldir_err e = {0};
    assert_int_equal(fs_mkdirs(dir, &e), 0);
    /* a solid 4x4 texture holding the 8-bit codes 51, 153, 102 (img_write encodes sRGB; the
     * texture is read as its codes) */
    img im = {0};
    const char *names[] = {"R", "G", "B"};
    assert_int_equal(img_alloc(&im, 4, 4, 3, names, &e), 0);
    for (int k = 0; k < 16; k++) {
        im.px[3 * k] = img_srgb_decode(51 / 255.0f);
        im.px[3 * k + 1] = img_srgb_decode(153 / 255.0f);
        im.px[3 * k + 2] = img_srgb_decode(102 / 255.0f);
    }
    snprintf(path, sizeof path, "%s/textures/a.png", tmpdir);
    assert_int_equal(img_write(path, &im, NULL, &e), 0);
    img_free(&im);
    snprintf(path, sizeof path, "%s/quad.mtl", tmpdir);
    write_file(path, "newmtl tex\nKd 1 0 0\nmap_Kd textures\\a.png\n");
    snprintf(path, sizeof path, "%s/quad.obj", tmpdir);
    write_file(path, "mtllib quad.mtl\nv -1 0 0\nv 1 0 0\nv 1 2 0\nv -1 2 0\n"
                     "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl tex\nf 1/1 2/2 3/3 4/4\n");
    scene_prim p;
    memset(&p, 0, sizeof p);
    p.kind = PRIM_MESH;
    p.material = -1;
    p.scale = 1;
    snprintf(p.file, sizeof p.file, "%s", path);
    scene s = make_scene(&p, 1, NULL, 0);
    cam c;
    assert_int_equal(cam_turntable(&c, 3.0, 1.0, 25.0, 60.0, 96, 72, &e), 0);
    gbuf g;
    render(&s, &c, &g);
    assert_true(check_projection(&g, &c) > 500);
    for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
        if (!g.mask[k]) continue;
        note_err(fabs(g.pos[3 * k + 2]));
        assert_true(fabs(g.rgb[3 * k] - 0.2f) < 1e-3 && fabs(g.rgb[3 * k + 1] - 0.6f) < 1e-3 &&
                    fabs(g.rgb[3 * k + 2] - 0.4f) < 1e-3);
    }
    gbuf_free(&g);
}

/* box.obj with fit and at: rendered P lie on the placed box's faces. */
static void test_mesh_box_renders(void **st)
{
    (void)st;
    const char *f = "/usr/share/assimp/models/OBJ/box.obj";
    if (access(f, R_OK) != 0) { print_message("skipped: %s not installed\n", f); return; }
    scene_material m = mat_plain(0.3f, 0.7f, 0.2f);
    scene_prim p;
    memset(&p, 0, sizeof p);
    p.kind = PRIM_MESH;
    p.material = 0;
    p.scale = 1;
    p.fit = 1.0;
    p.has_at = 1;
    p.at = v3_make(0.2, 0.1, -0.1);
    snprintf(p.file, sizeof p.file, "%s", f);
    scene s = make_scene(&p, 1, &m, 1);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3.0, 1.5, 35.0, 40.0, 96, 72, &e), 0);
    gbuf g;
    render(&s, &c, &g);
    assert_true(check_projection(&g, &c) > 300);
    v3 lo = v3_make(-0.3, 0.1, -0.6), hi = v3_make(0.7, 1.1, 0.4);
    for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
        if (!g.mask[k]) continue;
        v3 q = gpos(&g, k);
        double best = fmin(fmin(fmin(fabs(q.x - lo.x), fabs(q.x - hi.x)), fmin(fabs(q.y - lo.y), fabs(q.y - hi.y))),
                           fmin(fabs(q.z - lo.z), fabs(q.z - hi.z)));
        note_err(best);
        assert_true(g.rgb[3 * k] == 0.3f && g.rgb[3 * k + 1] == 0.7f); /* the override material, unlit */
    }
    gbuf_free(&g);
}

/* Stripes: bands of WIDTH along world y; noise: colour times a factor in [0.55, 1] that varies. */
static void test_stripes_and_noise(void **st)
{
    (void)st;
    scene_material m[2] = {mat_plain(1, 1, 0), mat_plain(0.5f, 1.0f, 0.25f)};
    m[0].tex = TEX_STRIPES;
    m[0].tex_size = 0.1;
    m[0].tex_color[2] = 1; /* (0, 0, 1) */
    m[1].tex = TEX_NOISE;
    m[1].tex_size = 0.05;
    scene_prim ps[2] = {prim_sphere(v3_make(-0.5, 1.0, 0), 0.4), prim_sphere(v3_make(0.5, 1.0, 0), 0.4)};
    ps[1].material = 1;
    scene s = make_scene(ps, 2, m, 2);
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 3.0, 1.0, 0.0, 50.0, 128, 64, &e), 0);
    gbuf g;
    render(&s, &c, &g);
    long bands[2] = {0, 0};
    float lo = 1, hi = 0;
    for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
        if (!g.mask[k]) continue;
        v3 q = gpos(&g, k);
        const float *px = g.rgb + 3 * k;
        if (q.x < 0) {
            double b = q.y / 0.1;
            if (fabs(b - round(b)) < 1e-3) continue; /* on a band edge */
            int odd = ((long)floor(b) % 2 + 2) % 2;
            if (odd) assert_true(px[0] == 0 && px[1] == 0 && px[2] == 1);
            else assert_true(px[0] == 1 && px[1] == 1 && px[2] == 0);
            bands[odd]++;
        } else {
            double f = px[1]; /* green is 1.0 times the factor */
            assert_true(f >= 0.55 - 1e-6 && f <= 1 + 1e-6);
            assert_true(fabs(px[0] - 0.5 * f) < 1e-5 && fabs(px[2] - 0.25 * f) < 1e-5);
            lo = fminf(lo, (float)f);
            hi = fmaxf(hi, (float)f);
        }
    }
    assert_true(bands[0] > 100 && bands[1] > 100);
    assert_true(hi - lo > 0.1f); /* it is not a flat colour */
    gbuf_free(&g);
}

/* An image on a sphere (spherical projection, t down from the top): an image whose top half is
 * red and bottom half blue paints the upper hemisphere red. */
static void test_image_on_sphere(void **st)
{
    (void)st;
    char path[1024];
    img im = {0};
    const char *names[] = {"R", "G", "B"};
    ldir_err e = {0};
    assert_int_equal(img_alloc(&im, 8, 8, 3, names, &e), 0);
    for (int j = 0; j < 8; j++)
        for (int i = 0; i < 8; i++) im.px[3 * (j * 8 + i) + (j < 4 ? 0 : 2)] = 1;
    snprintf(path, sizeof path, "%s/halves.png", tmpdir);
    assert_int_equal(img_write(path, &im, NULL, &e), 0);
    img_free(&im);
    scene_material m = mat_plain(0, 1, 0);
    m.tex = TEX_IMAGE;
    snprintf(m.tex_file, sizeof m.tex_file, "%s", path);
    scene_prim p = prim_sphere(v3_make(0, 1, 0), 0.5);
    scene s = make_scene(&p, 1, &m, 1);
    cam c;
    assert_int_equal(cam_turntable(&c, 3.0, 1.0, 123.0, 40.0, 64, 64, &e), 0);
    gbuf g;
    render(&s, &c, &g);
    long up = 0, down = 0;
    for (size_t k = 0; k < (size_t)g.w * g.h; k++) {
        if (!g.mask[k]) continue;
        double y = g.pos[3 * k + 1] - 1.0;
        const float *px = g.rgb + 3 * k;
        /* away from the equator and the poles' wrap rows (bilinear blends within a texel) */
        if (y > 0.15 && y < 0.45) { assert_true(px[0] > 0.99f && px[2] < 0.01f); up++; }
        if (y < -0.15 && y > -0.45) { assert_true(px[2] > 0.99f && px[0] < 0.01f); down++; }
    }
    assert_true(up > 100 && down > 100);
    gbuf_free(&g);
}

/* GL failures are LDIR_EGL with the compiler's log. */
static void test_glctx_errors(void **st)
{
    (void)st;
    glctx *g;
    ldir_err e = {0};
    assert_int_equal(glctx_create(&g, &e), 0);
    assert_non_null(strstr(glctx_describe(g), "Core"));
    unsigned prog = 1;
    const char *vs = "#version 330 core\nvoid main() { gl_Position = vec4(0.0); }\n";
    int rc = glctx_program("broken", vs, "#version 330 core\nvoid main() { this is not glsl; }\n", &prog, &e);
    assert_int_equal(rc, LDIR_EGL);
    assert_int_equal(e.code, LDIR_EGL);
    assert_int_equal(prog, 0);
    assert_non_null(strstr(e.msg, "broken"));
    assert_non_null(strstr(e.msg, "fragment shader does not compile"));
    glctx_destroy(g);
}

static double median5(double *t)
{
    for (int i = 0; i < 5; i++)
        for (int j = i + 1; j < 5; j++)
            if (t[j] < t[i]) { double x = t[i]; t[i] = t[j]; t[j] = x; }
    return t[2];
}

/* Informational: one 296x222 G-buffer of a 20-primitive scene (the capture target is 147 views
 * in < 10 s including EXR writing). Asserts only that it renders. */
static void test_timing_20_prims(void **st)
{
    (void)st;
    scene_material m[2] = {mat_plain(0.7f, 0.6f, 0.5f), mat_plain(0.2f, 0.4f, 0.8f)};
    m[1].tex = TEX_NOISE;
    m[1].tex_size = 0.1;
    scene_prim ps[20];
    for (int k = 0; k < 20; k++) {
        double a = k * 0.7, y = 0.1 * k;
        ps[k] = prim_sphere(v3_make(0.6 * sin(a), y, 0.6 * cos(a)), 0.15 + 0.01 * k);
        ps[k].kind = k % 5;
        ps[k].material = k & 1;
        ps[k].b = v3_add(ps[k].a, v3_make(0.2, 0.3, 0.1));
        ps[k].radii = v3_make(0.2, 0.1, 0.15);
    }
    scene s = make_scene(ps, 20, m, 2);
    s.has_light = 1;
    s.light = v3_norm(v3_make(1, 1, 1));
    s.ambient = 0.25;
    ldir_err e = {0};
    raster *r;
    assert_int_equal(raster_create(&r, &s, &e), 0);
    gbuf g;
    assert_int_equal(gbuf_alloc(&g, 296, 222, &e), 0);
    double t[5];
    long valid = 0;
    for (int k = 0; k < 5; k++) {
        cam c;
        assert_int_equal(cam_turntable(&c, 3.0, 1.0, 72.0 * k, 45.0, 296, 222, &e), 0);
        double t0 = now_seconds();
        assert_int_equal(raster_render(r, &c, &g, &e), 0);
        t[k] = now_seconds() - t0;
        valid = check_projection(&g, &c);
        assert_true(valid > 1000);
    }
    print_message("raster: 296x222, 20 primitives: median %.2f ms per G-buffer\n", 1e3 * median5(t));
    gbuf_free(&g);
    raster_destroy(r);
}

static void test_report(void **st)
{
    (void)st;
    print_message("raster: largest surface error measured %.3g m\n", max_surf_err);
}

int main(void)
{
    char tmpl[] = "/tmp/ldir_test_raster.XXXXXX";
    tmpdir = mkdtemp(tmpl);
    if (!tmpdir) return 1;
    log_level = LOG_QUIET;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_exact_and_silhouette),
        cmocka_unit_test(test_ellipsoid),
        cmocka_unit_test(test_capsule_and_cylinder),
        cmocka_unit_test(test_box_outside_and_inside),
        cmocka_unit_test(test_nearer_wins),
        cmocka_unit_test(test_orientation),
        cmocka_unit_test(test_lambert_shading),
        cmocka_unit_test(test_checker_two_colours),
        cmocka_unit_test(test_stripes_and_noise),
        cmocka_unit_test(test_image_on_sphere),
        cmocka_unit_test(test_glctx_errors),
        cmocka_unit_test(test_resolution_change),
        cmocka_unit_test(test_mesh_textured_quad),
        cmocka_unit_test(test_mesh_box_renders),
        cmocka_unit_test(test_timing_20_prims),
        cmocka_unit_test(test_report),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    fs_remove_tree(tmpdir);
    return rc;
}
