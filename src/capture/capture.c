/* capture.c: the capture loop and the scanner effects (see capture.h; thesis 4.1, 4.3.3). */
#include "capture/capture.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "data/dataset.h"
#include "capture/rangemap.h"
#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "core/log.h"

/* splitmix64 (Steele, Lea, Flood 2014): tiny, full period, good enough for scanner noise. */
uint64_t capture_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

uint64_t capture_seed(unsigned long scene_seed, int view_id, int stream)
{
    /* Mix each input through the generator so nearby seeds give unrelated streams. */
    uint64_t s = (uint64_t)scene_seed;
    uint64_t a = capture_next(&s);
    s = a ^ ((uint64_t)(unsigned)view_id * 0xD1B54A32D192ED03ull);
    uint64_t b = capture_next(&s);
    s = b ^ ((uint64_t)(unsigned)stream * 0x8CB92BA72F3D8DD7ull);
    return capture_next(&s);
}

double capture_uniform(uint64_t *state) { return (double)(capture_next(state) >> 11) * 0x1.0p-53; }

double capture_gauss(uint64_t *state)
{
    double u1 = 1.0 - capture_uniform(state); /* (0, 1]: log is finite */
    double u2 = capture_uniform(state);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * LDIR_PI * u2);
}

int capture_cameras(const scene_rig *rig, const scene_effects *fx, unsigned long seed, int view_id,
                    double az, cam *nominal, cam *actual, ldir_err *e)
{
    if (cam_turntable(nominal, rig->radius, rig->height, az, rig->fov, rig->w, rig->h, e))
        return e->code;
    double daz = 0, dy = 0;
    if (fx->turntable_jitter > 0) { /* thesis 4.1: turntable precision +-0.2 deg */
        uint64_t s = capture_seed(seed, view_id, CAPTURE_STREAM_TURN);
        daz = (2.0 * capture_uniform(&s) - 1.0) * fx->turntable_jitter;
    }
    if (fx->lift_jitter > 0) { /* thesis 4.1: vertical precision +-0.2 cm */
        uint64_t s = capture_seed(seed, view_id, CAPTURE_STREAM_LIFT);
        dy = (2.0 * capture_uniform(&s) - 1.0) * fx->lift_jitter;
    }
    if (daz == 0 && dy == 0) {
        *actual = *nominal;
        return 0;
    }
    return cam_turntable(actual, rig->radius, rig->height + dy, az + daz, rig->fov, rig->w, rig->h,
                         e);
}

static void capture_drop(gbuf *g, size_t k)
{
    g->mask[k] = 0;
    g->depth[k] = 0;
    for (int c = 0; c < 3; c++) g->rgb[3 * k + c] = g->pos[3 * k + c] = g->nrm[3 * k + c] = 0;
}

void capture_effects(const scene_effects *fx, unsigned long seed, int view_id, const cam *nominal,
                     const cam *actual, gbuf *g)
{
    LDIR_ASSERT(g->w == actual->w && g->h == actual->h);
    int jitter = fx->turntable_jitter > 0 || fx->lift_jitter > 0;
    if (!(fx->grazing_dropout > 0) && !(fx->depth_noise > 0) && !jitter) return;
    size_t npx = (size_t)g->w * (size_t)g->h;
    v3 eye = cam_center(actual);
    double cos_max = cos(DEG2RAD(fx->grazing_dropout));
    uint64_t rng = capture_seed(seed, view_id, CAPTURE_STREAM_NOISE);
    /* The error of the turntable is in the data: points seen by the actual camera are stored as
     * if the nominal camera had seen them (same camera coordinates, other world frame). */
    m4 to_nominal = m4_mul(nominal->c2w, actual->w2c);
    for (size_t k = 0; k < npx; k++) {
        if (!g->mask[k]) continue;
        v3 p = v3_make(g->pos[3 * k], g->pos[3 * k + 1], g->pos[3 * k + 2]);
        v3 ray = v3_norm(v3_sub(p, eye));
        if (fx->grazing_dropout > 0) {
            v3 n = v3_make(g->nrm[3 * k], g->nrm[3 * k + 1], g->nrm[3 * k + 2]);
            /* angle between the normal and the ray back to the scanner; back faces drop too */
            if (v3_dot(n, v3_scale(ray, -1.0)) < cos_max) {
                capture_drop(g, k);
                continue;
            }
        }
        if (fx->depth_noise > 0) {
            /* one draw per valid pixel in scan order: a view's noise is its own */
            p = v3_add(p, v3_scale(ray, fx->depth_noise * capture_gauss(&rng)));
            g->depth[k] = (float)m4_mul_point(actual->w2c, p).z;
        }
        if (jitter) {
            v3 n = v3_make(g->nrm[3 * k], g->nrm[3 * k + 1], g->nrm[3 * k + 2]);
            p = m4_mul_point(to_nominal, p);
            n = m4_mul_dir(to_nominal, n);
            g->nrm[3 * k] = (float)n.x;
            g->nrm[3 * k + 1] = (float)n.y;
            g->nrm[3 * k + 2] = (float)n.z;
        }
        g->pos[3 * k] = (float)p.x;
        g->pos[3 * k + 1] = (float)p.y;
        g->pos[3 * k + 2] = (float)p.z;
    }
}

/* The G-buffer already has the dataset's memory layout: view it without copying. */
static dataset_pixels capture_as_pixels(const gbuf *g, int with_normals)
{
    dataset_pixels px = {g->w, g->h, g->rgb, g->mask, g->depth, g->pos, with_normals ? g->nrm : NULL};
    return px;
}

static int capture_total_views(const scene *s, ldir_err *e)
{
    if (s->nrigs < 1) return -err_set(e, LDIR_EMISSING, s->path, 0, "scene has no rig to capture with");
    long n = 0;
    for (int c = 0; c < s->nrigs; c++) n += s->rigs[c].dense;
    if (n > DATASET_MAX_VIEWS)
        return -err_set(e, LDIR_ERANGE, s->path, 0, "%ld views (at most %ld)", n, DATASET_MAX_VIEWS);
    return (int)n;
}

/* The view loop: render, effects, write; fills ds->views. */
/* Every view of every rig into tmp; *seen counts the surface pixels of all of them. */
static int capture_views(const scene *s, raster *r, const char *tmp, const capture_opts *o,
                         dataset *ds, capture_stats *st, long *seen, ldir_err *e)
{
    int rc = 0, id = 0;
    *seen = 0;
    progress pg;
    progress_begin(&pg, "capture", ds->nviews);
    for (int c = 0; c < s->nrigs && !rc; c++) {
        const scene_rig *rig = &s->rigs[c];
        gbuf g = {0};
        if ((rc = gbuf_alloc(&g, rig->w, rig->h, e))) break;
        for (int i = 0; i < rig->dense; i++, id++) {
            /* between two views: every view file so far is complete, the folder is temporary */
            if ((o->cancel && *o->cancel) || interrupt_pending()) {
                rc = err_set(e, LDIR_EINTERRUPTED, NULL, 0, "capture interrupted");
                break;
            }
            dataset_view *v = &ds->views[id];
            v->id = id;
            v->circle = c;
            v->sparse = i % rig->sparse_every == 0;
            v->azimuth = i * 360.0 / rig->dense;
            cam actual;
            if ((rc = capture_cameras(rig, &s->fx, s->seed, id, v->azimuth, &v->cam, &actual, e)))
                break;
            double t0 = now_seconds();
            if ((rc = raster_render(r, &actual, &g, e))) break;
            double t1 = now_seconds();
            capture_effects(&s->fx, s->seed, id, &v->cam, &actual, &g);
            for (size_t k = 0, np = (size_t)g.w * (size_t)g.h; k < np; k++) *seen += g.mask[k] != 0;
            double t2 = now_seconds();
            snprintf(v->file, sizeof v->file, "dense/%04d.exr", id);
            if ((rc = fs_join(v->path, sizeof v->path, tmp, v->file, e))) break;
            dataset_pixels px = capture_as_pixels(&g, o->analytic_normals);
            if ((rc = dataset_write_view(v->path, &px, &o->exr, e))) break;
            if (o->export_rangemap &&
                (rc = rangemap_export_view(o->export_rangemap, id, &px, &v->cam, e)))
                break;
            double t3 = now_seconds();
            st->t_render += t1 - t0;
            st->t_effects += t2 - t1;
            st->t_write += t3 - t2;
            progress_step(&pg, 1);
        }
        gbuf_free(&g);
    }
    progress_end(&pg);
    return rc;
}

int capture_run(const char *scene_file, const char *out_dir, const capture_opts *o,
                capture_stats *st, ldir_err *e)
{
    double t_start = now_seconds();
    memset(st, 0, sizeof *st);
    scene s;
    if (scene_load(scene_file, &s, e)) return e->code;
    dataset ds = {0};
    raster *r = NULL;
    char tmp[DATASET_PATH_MAX] = "", file[DATASET_PATH_MAX];
    int rc, n = capture_total_views(&s, e);
    if (n < 0) {
        rc = -n;
        goto cleanup;
    }
    if ((rc = dataset_alloc(&ds, n, e))) goto cleanup;
    ds.ncircles = s.nrigs;
    for (int c = 0; c < s.nrigs; c++) {
        ds.circles[c].radius = s.rigs[c].radius;
        ds.circles[c].height = s.rigs[c].height;
        ds.circles[c].dense = s.rigs[c].dense;
        ds.circles[c].sparse_every = s.rigs[c].sparse_every;
    }
    if ((rc = dataset_begin(out_dir, o->force, tmp, sizeof tmp, e))) {
        tmp[0] = 0; /* nothing of ours to remove */
        goto cleanup;
    }
    if (o->export_rangemap && (rc = fs_mkdirs(o->export_rangemap, e))) goto cleanup;
    if ((rc = raster_create(&r, &s, e))) goto cleanup;
    long seen;
    if ((rc = capture_views(&s, r, tmp, o, &ds, st, &seen, e))) goto cleanup;
    if (seen == 0) {
        /* a scene outside every rig's view (too small, too far, too large to fit in float) would
         * make a dataset of empty views and a prep of 0 patches */
        rc = err_set(e, LDIR_EDEGENERATE, scene_file, 0,
                     "no view sees anything: every pixel of all %d views is background (is the scene "
                     "inside the rigs' field of view?)", ds.nviews);
        goto cleanup;
    }
    if ((rc = fs_join(file, sizeof file, tmp, DATASET_SCENE, e)) ||
        (rc = dataset_copy_file(scene_file, file, e)))
        goto cleanup;
    if ((rc = fs_join(file, sizeof file, tmp, DATASET_INDEX, e)) ||
        (rc = dataset_write_index(file, DATASET_MAGIC, &ds, e)))
        goto cleanup;
    if (o->export_rangemap) {
        /* poses.txt last: a range-map folder without it is incomplete */
        dataset poses = ds;
        poses.views = ldir_calloc((size_t)ds.nviews, sizeof *poses.views);
        if (!poses.views) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
            goto cleanup;
        }
        for (int i = 0; i < ds.nviews; i++) {
            poses.views[i] = ds.views[i];
            snprintf(poses.views[i].file, sizeof poses.views[i].file, "%04d", i);
        }
        rc = fs_join(file, sizeof file, o->export_rangemap, RANGEMAP_POSES, e);
        if (!rc) rc = dataset_write_index(file, DATASET_POSES_MAGIC, &poses, e);
        ldir_free(poses.views);
        if (rc) goto cleanup;
    }
    st->nviews = ds.nviews;
    for (int i = 0; i < ds.nviews; i++) st->nsparse += ds.views[i].sparse;
    st->bytes_dense = dataset_bytes(&ds, 0);
    st->bytes_sparse = dataset_bytes(&ds, 1);
    /* the commit point: a signal during the last view or the index stops here, before the swap */
    if ((o->cancel && *o->cancel) || interrupt_pending()) {
        rc = err_set(e, LDIR_EINTERRUPTED, NULL, 0, "capture interrupted");
        goto cleanup;
    }
    if ((rc = dataset_commit(tmp, out_dir, o->force, e))) goto cleanup;
    tmp[0] = 0;
cleanup:
    if (tmp[0]) dataset_abort(tmp);
    if (r) raster_destroy(r);
    dataset_close(&ds);
    scene_free(&s);
    st->seconds = now_seconds() - t_start;
    return rc;
}
