/* bench_warp.c: the bare incremental warp loop (thesis 3.4.3, eqs. 3.6 and 3.7) in samples per
 * second, on a synthetic LDI, for `ldir bench` (bench.h). Frame renders time selection, loading
 * and LDI builds as well; this isolates the per-sample kernel the 750 M samples/s
 * reference is about. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "bench/bench.h"
#include "render/recon.h"
#include "render/warp.h"

/* The scene: a central sphere and a ring of six smaller ones in front of and beside it, so the
 * LDI holds several layers where the three views disagree about what is visible. */
#define BW_NSPH 7
#define BW_RADIUS 2.6      /* camera circle (m) */
#define BW_HEIGHT 0.2      /* views' height (m) */
#define BW_OUT_HEIGHT 0.3  /* the output camera's height: off the circle's plane as well */
#define BW_FOV 60.0
#define BW_VIEW_STEP 10.0  /* deg between the views */
#define BW_HIT_EPS 1e-6    /* ray parameter below which a hit is the ray's own origin */

typedef struct bw_sphere {
    v3 c;
    double r;
    float rgb[3];
} bw_sphere;

static void bw_scene(bw_sphere s[BW_NSPH])
{
    s[0] = (bw_sphere){{0, 0, 0}, 1.0, {0.8f, 0.7f, 0.6f}};
    for (int i = 1; i < BW_NSPH; i++) {
        /* fixed, irregular placement: ring radius 1.1..1.6, heights in [-0.6, 0.6] */
        const double a = 2.0 * LDIR_PI * (i - 1) / (BW_NSPH - 1) + 0.4;
        const double rr = 1.1 + 0.1 * (i % 6), y = 0.6 * sin(1.7 * i);
        s[i].c = v3_make(rr * sin(a), y, rr * cos(a));
        s[i].r = 0.12 + 0.04 * i;
        s[i].rgb[0] = (float)(0.2 + 0.12 * i);
        s[i].rgb[1] = (float)(0.9 - 0.1 * i);
        s[i].rgb[2] = (float)(0.3 + 0.05 * (i % 3));
    }
}

/* One view ray cast exactly through every pixel centre: rgb, depth (camera z), valid. */
static void bw_render(const bw_sphere *s, const cam *c, float *rgb, float *depth, unsigned char *valid)
{
    const v3 o = cam_center(c);
    for (int j = 0; j < c->h; j++)
        for (int i = 0; i < c->w; i++) {
            const size_t q = (size_t)j * (size_t)c->w + (size_t)i;
            const v3 dir = cam_ray_dir(c, i + 0.5, j + 0.5);
            double best = INFINITY;
            int hit = -1;
            for (int k = 0; k < BW_NSPH; k++) {
                const v3 oc = v3_sub(o, s[k].c);
                const double b = v3_dot(oc, dir), cc = v3_dot(oc, oc) - s[k].r * s[k].r;
                const double disc = b * b - cc;
                if (disc < 0) continue;
                const double t = -b - sqrt(disc);
                if (t > BW_HIT_EPS && t < best) {
                    best = t;
                    hit = k;
                }
            }
            valid[q] = hit >= 0;
            rgb[3 * q] = rgb[3 * q + 1] = rgb[3 * q + 2] = 0;
            depth[q] = 0;
            if (hit < 0) continue;
            const v3 p = v3_add(o, v3_scale(dir, best));
            double u, v;
            depth[q] = (float)cam_project(c, p, &u, &v);
            const double pat = 0.7 + 0.3 * sin(9 * p.x) * sin(9 * p.y) * sin(9 * p.z);
            for (int k = 0; k < 3; k++) rgb[3 * q + k] = (float)(s[hit].rgb[k] * pat);
        }
}

int bench_warp_ldi(int w, int h, ldi *L, ldi *E, cam *out, ldir_err *e)
{
    bw_sphere s[BW_NSPH];
    bw_scene(s);
    cam vc[BENCH_WARP_VIEWS];
    ldi_view lv[BENCH_WARP_VIEWS];
    size_t npx, bytes;
    int rc = 0;
    if (alloc_size3((size_t)w, (size_t)h, 1, &npx) ||
        alloc_size3(npx, (size_t)BENCH_WARP_VIEWS, 4 * sizeof(float) + 1, &bytes))
        return err_set(e, LDIR_ERANGE, NULL, 0, "warp bench frame %dx%d too large", w, h);
    /* one block: per view rgb (3 floats), depth (1 float), then all valid masks */
    float *buf = ldir_malloc(bytes);
    if (!buf) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the warp bench views");
    unsigned char *valid = (unsigned char *)(buf + 4 * npx * BENCH_WARP_VIEWS);
    for (int i = 0; i < BENCH_WARP_VIEWS && !rc; i++) {
        const double az = BW_VIEW_STEP * (i - (BENCH_WARP_VIEWS - 1) / 2.0);
        if ((rc = cam_turntable(&vc[i], BW_RADIUS, BW_HEIGHT, az, BW_FOV, w, h, e))) break;
        float *rgb = buf + 4 * npx * (size_t)i, *dep = rgb + 3 * npx;
        unsigned char *val = valid + npx * (size_t)i;
        bw_render(s, &vc[i], rgb, dep, val);
        lv[i] = (ldi_view){.c = &vc[i], .rgb = rgb, .depth = dep, .valid = val};
    }
    const ldi_opts o = {.merge_rel = -1}; /* keep every input sample: the loop's worst case */
    const cam *base = &vc[(BENCH_WARP_VIEWS - 1) / 2];
    if (!rc) rc = ldi_build(L, base, lv, BENCH_WARP_VIEWS, &o, e);
    if (!rc) rc = ldi_build(E, base, lv, 0, &o, e);
    if (!rc) rc = cam_turntable(out, BW_RADIUS, BW_OUT_HEIGHT, BENCH_WARP_MOVE_DEG, BW_FOV, w, h, e);
    ldir_free(buf);
    return rc;
}

static int bw_cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median and mean of t[0..n-1] (reordered). */
static void bw_stats(double *t, int n, double *median, double *mean)
{
    double sum = 0;
    for (int i = 0; i < n; i++) sum += t[i];
    qsort(t, (size_t)n, sizeof *t, bw_cmp);
    *median = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
    *mean = sum / n;
}

static double bw_msps(size_t samples, double ms)
{
    return ms > 0 && isfinite(ms) ? (double)samples / (ms * 1e-3) / 1e6 : NAN;
}

/* Kernels timed in one interleaved loop (outside load spreads over all of them). */
enum { BW_TOTAL, BW_FIXED, BW_SCATTER, BW_SCATTER_FIXED, BW_RECON, BW_RECON_FIXED, BW_NK };

int bench_warp_run(int reps, bench_warp_result *res, ldir_err *e)
{
    memset(res, 0, sizeof *res);
    if (reps <= 0) reps = BENCH_WARP_REPS;
    res->w = BENCH_WARP_W;
    res->h = BENCH_WARP_H;
    res->views = BENCH_WARP_VIEWS;
    res->reps = reps;
    res->move_deg = BENCH_WARP_MOVE_DEG;
    ldi L = {0}, E = {0};
    cam oc;
    warp_out f = {0};
    double *t = NULL;
    int rc = bench_warp_ldi(BENCH_WARP_W, BENCH_WARP_H, &L, &E, &oc, e);
    if (!rc) rc = warp_out_init(&f, oc.w, oc.h, e);
    if (!rc && !(t = ldir_malloc((size_t)BW_NK * (size_t)reps * sizeof *t)))
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %d warp bench timings", reps);
    for (int r = 0; r < reps && !rc; r++)
        for (int k = 0; k < BW_NK && !rc; k++) {
            const double a = now_seconds();
            switch (k) {
            case BW_TOTAL: rc = warp_frame(&L, &oc, &f, NULL, e); break;
            case BW_FIXED: rc = warp_frame(&E, &oc, &f, NULL, e); break;
            case BW_SCATTER: rc = warp_frame_scatter(&L, &oc, &f, NULL, e); break;
            case BW_SCATTER_FIXED: rc = warp_frame_scatter(&E, &oc, &f, NULL, e); break;
            case BW_RECON: rc = warp_frame_recon(&L, &oc, RECON_FOOT, &f, e); break;
            default: rc = warp_frame_recon(&E, &oc, RECON_FOOT, &f, e); break;
            }
            t[(size_t)k * (size_t)reps + (size_t)r] = 1e3 * (now_seconds() - a);
        }
    if (!rc) {
        double md[BW_NK], mn[BW_NK];
        for (int k = 0; k < BW_NK; k++) bw_stats(t + (size_t)k * (size_t)reps, reps, &md[k], &mn[k]);
        res->samples = L.n;
        res->ms_total = md[BW_TOTAL];
        res->ms_fixed = md[BW_FIXED];
        res->ms_recon = md[BW_RECON];
        res->ms_recon_fixed = md[BW_RECON_FIXED];
        res->ms_scatter = md[BW_SCATTER];
        res->ms_scatter_fixed = md[BW_SCATTER_FIXED];
        res->ms_loop = res->ms_scatter - res->ms_scatter_fixed;
        res->ms_resolve = res->ms_total - res->ms_fixed - res->ms_loop;
        res->mean_total = mn[BW_TOTAL];
        res->mean_fixed = mn[BW_FIXED];
        res->mean_recon = mn[BW_RECON];
        res->mean_recon_fixed = mn[BW_RECON_FIXED];
        res->mean_scatter = mn[BW_SCATTER];
        res->mean_scatter_fixed = mn[BW_SCATTER_FIXED];
        res->mean_loop = res->mean_scatter - res->mean_scatter_fixed;
        res->mean_resolve = res->mean_total - res->mean_fixed - res->mean_loop;
        res->msps_total = bw_msps(L.n, res->ms_total);
        res->msps_loop = bw_msps(L.n, res->ms_loop);
        res->msps_recon = bw_msps(L.n, res->ms_recon);
        res->msps_recon_loop = bw_msps(L.n, res->ms_recon - res->ms_recon_fixed);
        res->msps_loop_mean = bw_msps(L.n, res->mean_loop);
        res->ok = 1;
    } else {
        snprintf(res->note, sizeof res->note, "%.1000s", e && e->msg[0] ? e->msg : "failed");
    }
    ldir_free(t);
    warp_out_free(&f);
    ldi_free(&L);
    ldi_free(&E);
    return rc;
}
