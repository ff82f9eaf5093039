/* synth_dataset.h: the synthetic datasets the unit tests share (test_dataset.c, test_prep.c,
 * test_frame.c, test_adaptive.c, test_faults.c, test_vcache.c).
 *
 * A dataset is one turntable circle of nv views at w x h: views.txt plus dense/NNNN.exr, each
 * view's pixels made by a fill callback. Two kinds of callback:
 *   - hand-made pixels (test_dataset.c's view/x/y code): any function of the view;
 *   - synth_fill_raycast: a CPU ray cast through every pixel centre of the view's camera into a
 *     scene given as a cast function (nearest hit t along a unit ray, or < 0) and a colour
 *     function of the world point. synth_depth_image is the same cast into bare depth images.
 * One scene comes with it: synth_rods_cast, a box and two thin rods in front of a one-sided wall
 * (test_prep.c, test_adaptive.c), with the capture those tests use (SYNTH_RODS_*) and its two
 * colourings (sawtooth bands, or smooth gradients that LDI resampling changes little).
 *
 * Usage (include after cmocka.h; every failure is a cmocka assertion, which also fails a group
 * setup cleanly; the functions are static inline so a test using a part of them does not warn):
 *   synth_tmpdir("NAME", tmpdir, sizeof tmpdir, dsdir, sizeof dsdir);   // in the group setup
 *   static const synth_scene S = {synth_rods_cast, synth_rods_rgb_bands};
 *   synth_opts o = synth_rods_capture(16, &S);     // or fill in a synth_opts by hand
 *   synth_dataset_write(dsdir, &o);                // rm -rf dsdir, then write it; dataset_open it
 *   synth_dataset_prep(dsdir, &o, &r, &e);         // or: write it, then `ldir prep` it (defaults)
 * View i: id i, circle 0, azimuth i * 360 / az_turn + az0 degrees (az_turn 0 means nv; the
 * expression is evaluated in that order, so a test can recompute the exact double), sparse when
 * i % sparse_every == 0, camera cam_turntable(radius, height, azimuth, fov, w, h), file
 * "dense/%04d.exr"; pixels start zeroed (invalid), with normals when o.normals. */
#ifndef LDIR_TEST_SYNTH_DATASET_H
#define LDIR_TEST_SYNTH_DATASET_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "data/dataset.h"
#include "core/camera.h"
#include "core/fsutil.h"
#include "prep/prep.h"

typedef void (*synth_fill_fn)(dataset_pixels *px, const dataset_view *v, const void *ctx);
typedef double (*synth_cast_fn)(v3 o, v3 d);          /* nearest hit t > 0, or < 0: none */
typedef void (*synth_colour_fn)(v3 p, float *rgb);    /* rgb[0..2] of the world point p */

typedef struct synth_scene {
    synth_cast_fn cast;
    synth_colour_fn colour;
} synth_scene;

typedef struct synth_opts {
    int nv, w, h;
    double radius, height, fov; /* the circle; fov horizontal, degrees */
    int sparse_every;
    double az_turn, az0;        /* view i at i * 360 / az_turn + az0 degrees; az_turn 0: nv */
    int normals;                /* views carry N.X/N.Y/N.Z */
    synth_fill_fn fill;
    const void *ctx;            /* handed to fill (synth_fill_raycast: a synth_scene) */
} synth_opts;

/* A fresh folder /tmp/ldir_test_NAME_XXXXXX in tmp (the group teardown fs_remove_tree()s it) and
 * ds = tmp/ds, the dataset's place in it (not created yet). 0, or -1: the group setup fails. */
static inline int synth_tmpdir(const char *name, char *tmp, size_t ntmp, char *ds, size_t nds)
{
    int r = snprintf(tmp, ntmp, "/tmp/ldir_test_%s_XXXXXX", name);
    if (r < 0 || (size_t)r >= ntmp || !mkdtemp(tmp)) return -1;
    r = snprintf(ds, nds, "%s/ds", tmp);
    return r < 0 || (size_t)r >= nds ? -1 : 0;
}

/* The ray through pixel (i, j)'s centre: 1 with its world point and camera depth where it hits. */
static inline int synth_cast_pixel(const cam *c, synth_cast_fn cast, int i, int j, v3 *p,
                                   float *depth)
{
    const v3 o = cam_center(c), d = cam_ray_dir(c, i + 0.5, j + 0.5);
    const double t = cast(o, d);
    if (t < 0) return 0;
    double u, v;
    *p = v3_add(o, v3_scale(d, t));
    *depth = (float)cam_project(c, *p, &u, &v);
    return 1;
}

/* Depth and valid (c->w * c->h, row 0 at the top) of the scene from c; pixels that hit nothing are
 * left as they were. */
static inline void synth_depth_image(const cam *c, synth_cast_fn cast, float *depth,
                                     unsigned char *valid)
{
    for (int j = 0; j < c->h; j++)
        for (int i = 0; i < c->w; i++) {
            const int k = j * c->w + i;
            v3 p;
            if (!synth_cast_pixel(c, cast, i, j, &p, &depth[k])) continue;
            valid[k] = 1;
        }
}

/* synth_fill_fn: the scene ctx (a synth_scene) ray cast from the view's camera. */
static inline void synth_fill_raycast(dataset_pixels *px, const dataset_view *v, const void *ctx)
{
    const synth_scene *s = ctx;
    for (int j = 0; j < px->h; j++)
        for (int i = 0; i < px->w; i++) {
            const int k = j * px->w + i;
            v3 p;
            if (!synth_cast_pixel(&v->cam, s->cast, i, j, &p, &px->depth[k])) continue;
            px->valid[k] = 1;
            px->pos[3 * k] = (float)p.x;
            px->pos[3 * k + 1] = (float)p.y;
            px->pos[3 * k + 2] = (float)p.z;
            s->colour(p, px->rgb + 3 * k);
        }
}

/* Remove dir, then write the dataset o describes into it (see the top of this file). */
static inline void synth_dataset_write(const char *dir, const synth_opts *o)
{
    ldir_err e = {0};
    dataset w;
    char path[1024];
    fs_remove_tree(dir);
    assert_int_equal(fs_mkdirs(dir, &e), 0);
    assert_int_equal(dataset_alloc(&w, o->nv, &e), 0);
    w.ncircles = 1;
    w.circles[0] = (dataset_circle){.radius = o->radius, .height = o->height, .dense = o->nv,
                                    .sparse_every = o->sparse_every};
    const double turn = o->az_turn > 0 ? o->az_turn : o->nv;
    for (int i = 0; i < o->nv; i++) {
        dataset_view *v = &w.views[i];
        v->id = i;
        v->circle = 0;
        v->sparse = i % o->sparse_every == 0;
        w.nsparse += v->sparse;
        v->azimuth = i * 360.0 / turn + o->az0;
        assert_int_equal(cam_turntable(&v->cam, o->radius, o->height, v->azimuth, o->fov, o->w,
                                       o->h, &e), 0);
        snprintf(v->file, sizeof v->file, "dense/%04d.exr", i);
        assert_int_equal(fs_join(v->path, sizeof v->path, dir, v->file, &e), 0);
        dataset_pixels px;
        assert_int_equal(dataset_pixels_alloc(&px, o->w, o->h, o->normals, &e), 0);
        o->fill(&px, v, o->ctx);
        assert_int_equal(dataset_write_view(v->path, &px, NULL, &e), 0);
        dataset_pixels_free(&px);
    }
    assert_int_equal(fs_join(path, sizeof path, dir, DATASET_INDEX, &e), 0);
    assert_int_equal(dataset_write_index(path, DATASET_MAGIC, &w, &e), 0);
    dataset_close(&w);
}

/* synth_dataset_write(dir, o), then prep_run on it with params_defaults and no debug folder:
 * prep_run's status (0, or its ldir_err code with e's message), its report in *r. */
static inline int synth_dataset_prep(const char *dir, const synth_opts *o, prep_report *r,
                                     ldir_err *e)
{
    synth_dataset_write(dir, o);
    prep_params p;
    params_defaults(&p);
    return prep_run(dir, &p, NULL, r, e);
}

/* A group setup's common case: a fresh folder NAME (synth_tmpdir), the dataset o describes written
 * and prepped there (synth_dataset_prep), then opened into *ds. 0, or -1 with the message printed
 * (cmocka then fails the group). The group teardown is synth_dataset_done. */
static inline int synth_dataset_setup(const char *name, const synth_opts *o, char *tmp, size_t ntmp, char *dir,
                                      size_t ndir, dataset *ds)
{
    if (synth_tmpdir(name, tmp, ntmp, dir, ndir)) return -1;
    prep_report r;
    ldir_err e = {0};
    if (synth_dataset_prep(dir, o, &r, &e) || dataset_open(dir, ds, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return -1;
    }
    return 0;
}

/* Close ds and remove the group's folder tmp. */
static inline int synth_dataset_done(dataset *ds, const char *tmp)
{
    dataset_close(ds);
    fs_remove_tree(tmp);
    return 0;
}

/* The box-and-rods scene: a box [-0.2, 0.2] x [0, 0.4] x [-0.2, 0.2], two vertical rods of radius
 * SYNTH_ROD_R at (+-SYNTH_ROD_X, SYNTH_ROD_Z) for y in [0, 1], and a wall z = SYNTH_WALL_Z,
 * |x| <= 1.2, y in [0, 1.2], seen from its front (+Z) side only. The rods hide parts of the wall
 * from some views: the case prep's occlusion-aware view selection exists for. */
#define SYNTH_WALL_Z (-0.6)
#define SYNTH_ROD_R 0.04
#define SYNTH_ROD_Z 0.5
#define SYNTH_ROD_X 0.25
#define SYNTH_CAST_EPS 1e-15 /* a direction component this small is parallel to its slab/axis */

/* The capture of the rods scene in test_prep.c and test_adaptive.c. */
#define SYNTH_RODS_W 96
#define SYNTH_RODS_H 72
#define SYNTH_RODS_RADIUS 2.5
#define SYNTH_RODS_HEIGHT 0.4
#define SYNTH_RODS_FOV 40.0
#define SYNTH_RODS_SPARSE 4

/* synth_cast_fn of the rods scene: nearest hit of o + t d, or -1. */
static inline double synth_rods_cast(v3 o, v3 d)
{
    double best = -1;
    { /* box: slabs */
        const double lo[3] = {-0.2, 0.0, -0.2}, hi[3] = {0.2, 0.4, 0.2};
        const double oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
        double t0 = 0, t1 = 1e30;
        int ok = 1;
        for (int a = 0; a < 3 && ok; a++) {
            if (fabs(dd[a]) < SYNTH_CAST_EPS) {
                if (oo[a] < lo[a] || oo[a] > hi[a]) ok = 0;
                continue;
            }
            double ta = (lo[a] - oo[a]) / dd[a], tb = (hi[a] - oo[a]) / dd[a];
            if (ta > tb) { double s = ta; ta = tb; tb = s; }
            t0 = fmax(t0, ta);
            t1 = fmin(t1, tb);
            if (t0 > t1) ok = 0;
        }
        if (ok && t0 > 0) best = t0;
    }
    for (int k = -1; k <= 1; k += 2) { /* rods */
        const double cx = k * SYNTH_ROD_X, cz = SYNTH_ROD_Z, ox = o.x - cx, oz = o.z - cz;
        const double a = d.x * d.x + d.z * d.z, b = 2 * (ox * d.x + oz * d.z);
        const double c = ox * ox + oz * oz - SYNTH_ROD_R * SYNTH_ROD_R, disc = b * b - 4 * a * c;
        if (disc < 0 || a < SYNTH_CAST_EPS) continue;
        const double t = (-b - sqrt(disc)) / (2 * a), y = o.y + t * d.y;
        if (t > 0 && y >= 0 && y <= 1.0 && (best < 0 || t < best)) best = t;
    }
    if (d.z < 0) { /* the wall, front side */
        const double t = (SYNTH_WALL_Z - o.z) / d.z, x = o.x + t * d.x, y = o.y + t * d.y;
        if (t > 0 && fabs(x) <= 1.2 && y >= 0 && y <= 1.2 && (best < 0 || t < best)) best = t;
    }
    return best;
}

/* Sawtooth bands, 5 a metre in x and y (test_prep.c). */
static inline void synth_rods_rgb_bands(v3 p, float *rgb)
{
    rgb[0] = (float)fmod(fabs(p.x) * 5, 1.0);
    rgb[1] = (float)fmod(p.y * 5, 1.0);
    rgb[2] = 0.5f;
}

/* Smooth colours: LDI resampling by half a pixel changes them little (test_adaptive.c). */
static inline void synth_rods_rgb_smooth(v3 p, float *rgb)
{
    rgb[0] = (float)(0.5 + 0.4 * sin(3 * p.x));
    rgb[1] = (float)(0.3 + 0.5 * p.y);
    rgb[2] = (float)(0.5 + 0.4 * cos(3 * p.z));
}

/* The rods capture (SYNTH_RODS_*) of nv views, ray cast with s (which outlives the call that
 * writes the dataset). */
static inline synth_opts synth_rods_capture(int nv, const synth_scene *s)
{
    return (synth_opts){.nv = nv, .w = SYNTH_RODS_W, .h = SYNTH_RODS_H,
                        .radius = SYNTH_RODS_RADIUS, .height = SYNTH_RODS_HEIGHT,
                        .fov = SYNTH_RODS_FOV, .sparse_every = SYNTH_RODS_SPARSE,
                        .fill = synth_fill_raycast, .ctx = s};
}

#endif
