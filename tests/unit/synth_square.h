/* synth_square.h: the ray-cast test scenes the render kernel tests share (test_recon.c,
 * test_splat.c): a textured square in the plane z = 0 (|x|, |y| < SQ) and/or spheres, rendered
 * exactly per pixel centre into a depth image, and square_ldi(): the square seen from a grazing
 * azimuth put into an LDI (the magnification case). Include after cmocka.h and render/ldi.h.
 *   square_view(&d, src_az); ...recolour d...; dimg_ldi(&L, &lc, &d); dimg_free(&d);  // square_ldi's parts
 *   square_case t; square_case_init(&t, lc_az, src_az, out_r, out_h, out_az);  // the whole case:
 *   ... t.L, t.truth (exact render from t.oc), t.f (a W x H frame) ...; square_case_free(&t); */
#ifndef LDIR_TEST_SYNTH_SQUARE_H
#define LDIR_TEST_SYNTH_SQUARE_H

#include <math.h>
#include <stdlib.h>

#include "core/camera.h"
#include "render/ldi.h"
#include "render/warp.h"

#define SQ 0.7
enum { MAXSPH = 8 };
typedef struct scene {
    int square;
    int nsph;
    v3 c[MAXSPH];
    double r[MAXSPH];
} scene;

typedef struct dimg {
    cam c;
    float *rgb, *depth;
    unsigned char *valid;
} dimg;

static int scene_hit(const scene *S, v3 o, v3 dir, double *tbest, int *id)
{
    *tbest = INFINITY;
    *id = -1;
    if (S->square && fabs(dir.z) > 1e-12) {
        double t = -o.z / dir.z;
        v3 p = v3_add(o, v3_scale(dir, t));
        if (t > 1e-6 && fabs(p.x) < SQ && fabs(p.y) < SQ) { *tbest = t; *id = 0; }
    }
    for (int s = 0; s < S->nsph; s++) {
        v3 oc = v3_sub(o, S->c[s]);
        double b = v3_dot(oc, dir), cc = v3_dot(oc, oc) - S->r[s] * S->r[s], disc = b * b - cc;
        if (disc < 0) continue;
        double t = -b - sqrt(disc);
        if (t > 1e-6 && t < *tbest) { *tbest = t; *id = s + 1; }
    }
    return *id >= 0;
}

static void dimg_render(dimg *d, const scene *S, const cam *c)
{
    d->c = *c;
    size_t n = (size_t)c->w * c->h;
    d->rgb = calloc(3 * n, sizeof(float));
    d->depth = calloc(n, sizeof(float));
    d->valid = calloc(n, 1);
    assert_true(d->rgb && d->depth && d->valid);
    v3 o = cam_center(c);
    for (int j = 0; j < c->h; j++)
        for (int i = 0; i < c->w; i++) {
            v3 dir = cam_ray_dir(c, i + 0.5, j + 0.5);
            double t;
            int id;
            if (!scene_hit(S, o, dir, &t, &id)) continue;
            v3 p = v3_add(o, v3_scale(dir, t));
            double u, v, z = cam_project(c, p, &u, &v);
            size_t q = (size_t)j * c->w + i;
            double pat = 0.6 + 0.4 * sin(13 * p.x) * sin(11 * p.y);
            d->rgb[3 * q] = (float)(pat * (0.3 + 0.1 * id));
            d->rgb[3 * q + 1] = (float)pat;
            d->rgb[3 * q + 2] = (float)(0.2 * id);
            d->depth[q] = (float)z;
            d->valid[q] = 1;
        }
}

static void dimg_free(dimg *d)
{
    free(d->rgb);
    free(d->depth);
    free(d->valid);
}

/* The magnification case: the square seen from azimuth src_az (grazing), put into an LDI at
 * azimuth 0 (frontal), drawn from `out`. */
enum { W = 120, H = 96 };
/* The square alone seen from turntable azimuth src_az (3 m, height 0, fov 40, W x H), into d. */
static inline void square_view(dimg *d, double src_az)
{
    ldir_err e = {0};
    scene S = {.square = 1};
    cam sc;
    assert_int_equal(cam_turntable(&sc, 3.0, 0.0, src_az, 40, W, H, &e), 0);
    dimg_render(d, &S, &sc);
}

/* L (ldi_build: empty or built before) := the LDI at lc of the one view d. */
static inline void dimg_ldi(ldi *L, const cam *lc, const dimg *d)
{
    ldir_err e = {0};
    ldi_view v = {.c = &d->c, .rgb = d->rgb, .depth = d->depth, .valid = d->valid};
    assert_int_equal(ldi_build(L, lc, &v, 1, NULL, &e), 0);
}

static void square_ldi(ldi *L, double src_az, const cam *lc)
{
    dimg d;
    square_view(&d, src_az);
    dimg_ldi(L, lc, &d);
    dimg_free(&d);
}

/* The magnification case with its truth: LDI camera lc at turntable azimuth lc_az (3 m, height 0),
 * output camera oc at (out_r, out_h, out_az), both fov 40 and W x H; L = square_ldi(src_az) at lc,
 * truth = the square rendered exactly from oc, f = an output frame (warp_out_init, W x H). */
typedef struct square_case {
    cam lc, oc;
    ldi L;
    dimg truth;
    warp_out f;
} square_case;

static inline void square_case_init(square_case *t, double lc_az, double src_az, double out_r,
                                    double out_h, double out_az)
{
    ldir_err e = {0};
    *t = (square_case){0};
    assert_int_equal(cam_turntable(&t->lc, 3.0, 0.0, lc_az, 40, W, H, &e), 0);
    assert_int_equal(cam_turntable(&t->oc, out_r, out_h, out_az, 40, W, H, &e), 0);
    square_ldi(&t->L, src_az, &t->lc);
    scene S = {.square = 1};
    dimg_render(&t->truth, &S, &t->oc);
    assert_int_equal(warp_out_init(&t->f, W, H, &e), 0);
}

static inline void square_case_free(square_case *t)
{
    warp_out_free(&t->f);
    dimg_free(&t->truth);
    ldi_free(&t->L);
}

#endif
