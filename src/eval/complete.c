/* complete.c: data completeness on a surface-voxel grid (complete.h, docs/eval.md). */
#include "eval/complete.h"

#include <math.h>
#include <string.h>

#include "core/frames.h"
#include "core/fsutil.h"
#include "eval/metrics.h"
#include "data/layout.h"
#include "data/store.h"

double compl_voxel(const dataset *ds)
{
    /* prep.c's grid (merge_voxel_scale 1): the footprint of one pixel at the sampling circle,
     * 3.2.4's "sampling resolution"; the finest circle sets it for all */
    double v = 0;
    for (int i = 0; i < ds->nviews; i++) {
        const dataset_view *dv = &ds->views[i];
        const double f = ds->circles[dv->circle].radius / dv->cam.fx;
        if (f > 0 && (v == 0 || f < v)) v = f;
    }
    return v;
}

int compl_add_truth(voxset *t, const img *truth, const char *name, ldir_err *e)
{
    static const char *const need[] = {"A", "P.X", "P.Y", "P.Z"};
    int ch[4];
    for (int k = 0; k < 4; k++)
        if ((ch[k] = img_channel(truth, need[k])) < 0)
            return err_set(e, LDIR_EFORMAT, name, 0,
                           "no channel %s (truth frames need A and P.X, P.Y, P.Z for completeness: "
                           "render them again with ldir truth to .exr)",
                           need[k]);
    const size_t n = (size_t)truth->w * (size_t)truth->h;
    for (size_t p = 0; p < n; p++) {
        const float *px = truth->px + p * (size_t)truth->nch;
        if (!(px[ch[0]] > EVAL_COVER_THRESH)) continue;
        uint64_t key;
        if (voxset_key(t, px[ch[1]], px[ch[2]], px[ch[3]], &key)) continue; /* not finite */
        if (voxset_put(t, key, NULL, e) < 0) return LDIR_ENOMEM;
    }
    return 0;
}

int compl_sampler_init(compl_sampler *s, double voxel, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    int rc = voxset_init(&s->exact, voxel, e);
    if (!rc) rc = voxset_init(&s->dilated, voxel, e);
    if (rc) compl_sampler_free(s);
    return rc;
}

int compl_sampler_add(compl_sampler *s, double x, double y, double z, ldir_err *e)
{
    s->samples++;
    uint64_t key;
    if (voxset_key(&s->exact, x, y, z, &key)) return 0;
    const int fresh = voxset_put(&s->exact, key, NULL, e);
    if (fresh < 0) return LDIR_ENOMEM;
    if (!fresh) return 0; /* its neighbourhood is in already: one dilation per voxel */
    const float p[3] = {(float)x, (float)y, (float)z};
    return voxset_add_dilated(&s->dilated, p, e);
}

void compl_sampler_free(compl_sampler *s)
{
    voxset_free(&s->exact);
    voxset_free(&s->dilated);
    s->samples = 0;
}

void compl_sampler_score(const compl_sampler *s, const voxset *t, compl_set *out)
{
    LDIR_ASSERT(s->dilated.voxel == t->voxel);
    memset(out, 0, sizeof *out);
    out->available = 1;
    out->samples = s->samples;
    out->voxels = (long)s->exact.n;
    for (size_t k = 0; k < t->cap; k++)
        if (t->keys[k] && voxset_find(&s->dilated, t->keys[k]) >= 0) out->present++;
    out->share = t->n ? (double)out->present / (double)t->n : NAN;
}

/* The stored patches, unprojected with the camera of the view each was cut from. */
static int compl_adaptive(const dataset *ds, const voxset *t, compl_set *out, ldir_err *e)
{
    char dir[DATASET_PATH_MAX + 16], file[DATASET_PATH_MAX + 32];
    memset(out, 0, sizeof *out);
    snprintf(dir, sizeof dir, "%s/%s", ds->dir, PREP_DIR);
    snprintf(file, sizeof file, "%s/%s", dir, STORE_FILE);
    if (!fs_exists(file)) return 0; /* not prepped: available = 0 */
    store st;
    int rc = store_open(dir, &st, e);
    if (rc) return rc;
    if (st.nview != (uint32_t)ds->nviews) {
        rc = err_set(e, LDIR_EFORMAT, st.path, 0, "%u views but the dataset has %d", st.nview,
                     ds->nviews);
        store_close(&st);
        return rc;
    }
    compl_sampler sm;
    if ((rc = compl_sampler_init(&sm, t->voxel, e))) {
        store_close(&st);
        return rc;
    }
    for (uint32_t i = 0; i < st.npatch && !rc; i++) {
        store_patch p;
        if ((rc = store_load_patch(&st, i, &p, e))) break;
        const cam *c = &ds->views[p.view].cam;
        for (int b = 0; b < p.h && !rc; b++)
            for (int a = 0; a < p.w && !rc; a++) {
                const size_t k = (size_t)b * (size_t)p.w + (size_t)a;
                if (!p.valid[k]) continue;
                /* pixel centres (conventions.md): the ray the renderer warps this sample along */
                const v3 w = cam_unproject(c, p.x0 + a + 0.5, p.y0 + b + 0.5, p.depth[k]);
                rc = compl_sampler_add(&sm, w.x, w.y, w.z, e);
            }
        store_patch_free(&p);
    }
    if (!rc) compl_sampler_score(&sm, t, out);
    compl_sampler_free(&sm);
    store_close(&st);
    return rc;
}

int compl_measure(const dataset *ds, const voxset *t, compl_report *r, ldir_err *e)
{
    memset(r, 0, sizeof *r);
    r->voxel = t->voxel;
    r->truth_voxels = (long)t->n;
    compl_sampler dense, sparse;
    int rc = compl_sampler_init(&dense, t->voxel, e);
    if (rc) return rc;
    if ((rc = compl_sampler_init(&sparse, t->voxel, e))) {
        compl_sampler_free(&dense);
        return rc;
    }
    for (int v = 0; v < ds->nviews && !rc; v++) {
        dataset_pixels px;
        if ((rc = dataset_load_view(ds, v, &px, e))) break;
        const size_t n = (size_t)px.w * (size_t)px.h;
        for (size_t k = 0; k < n && !rc; k++) {
            if (!px.valid[k]) continue;
            const float *q = px.pos + 3 * k;
            rc = compl_sampler_add(&dense, q[0], q[1], q[2], e);
            if (!rc && ds->views[v].sparse) rc = compl_sampler_add(&sparse, q[0], q[1], q[2], e);
        }
        dataset_pixels_free(&px);
    }
    if (!rc) {
        compl_sampler_score(&dense, t, &r->dense);
        compl_sampler_score(&sparse, t, &r->sparse);
        rc = compl_adaptive(ds, t, &r->adaptive, e);
    }
    compl_sampler_free(&dense);
    compl_sampler_free(&sparse);
    return rc;
}

int compl_run(const dataset *ds, const char *truth_pattern, const long *frames, long n,
              compl_report *r, ldir_err *e)
{
    memset(r, 0, sizeof *r);
    const double vox = compl_voxel(ds);
    if (!(vox > 0)) return err_set(e, LDIR_EFORMAT, ds->dir, 0, "dataset has no views");
    voxset t;
    int rc = voxset_init(&t, vox, e);
    if (rc) return rc;
    for (long i = 0; i < n && !rc; i++) {
        char name[DATASET_PATH_MAX];
        img im = {0};
        if ((rc = frames_name(truth_pattern, frames[i], name, sizeof name, e))) break;
        if (!(rc = img_read(name, &im, 0, e))) rc = compl_add_truth(&t, &im, name, e);
        img_free(&im);
    }
    if (!rc) rc = compl_measure(ds, &t, r, e);
    voxset_free(&t);
    return rc;
}
