/* prep_cut.c: cutting and storing (prep.h, pass 2 and the coverage pass): a chosen view's pixels
 * into the patch store with their lookup points, and the pending cuts of pass 2. */
#include "prep/prep_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The lookup's points of the stored pixels rr of px (lookup.h, lookup_set_add_points): every
 * valid pixel as the renderer's back-face cull reads it (render/ldi.h, cull_back): its world point
 * unprojected from its depth through the view's camera cm (vr: the rectangle in that view), and
 * its normal as the store keeps it (store_normal_encode, then decode: the octahedral code the
 * renderer decodes). The cull drops a pixel unless n . (eye - P) >= 0 at the LDI's eye, so a
 * camera position no pixel of the patch faces gets no LDI sample from it (3.3.5's visibility
 * region of the patch as the renderer draws it). A valid pixel without a normal is never culled:
 * its patch is listed from everywhere. The y-range is the points' own, snapped outward to the voxel
 * grid (fewer bands, still holding every point). */
static int prep_lookup_points(prep_ctx *c, const dataset_pixels *px, const float *nrm,
                              const uint8_t *has_n, const rect *rr, const rect *vr, const cam *cm,
                              lookup_patch *lp, ldir_err *e)
{
    double ymin = INFINITY, ymax = -INFINITY;
    lp->first = c->nlpts;
    lp->count = 0;
    int any_unknown = 0;
    for (int j = rr->y0; j < rr->y1; j++)
        for (int i = rr->x0; i < rr->x1; i++) {
            const size_t s = (size_t)j * px->w + i;
            if (!px->valid[s]) continue;
            const v3 q = cam_unproject(cm, vr->x0 + (i - rr->x0) + 0.5, vr->y0 + (j - rr->y0) + 0.5, px->depth[s]);
            ymin = fmin(ymin, q.y);
            ymax = fmax(ymax, q.y);
            int16_t code[2];
            float n[3] = {0, 0, 0};
            if (has_n[s]) {
                store_normal_encode(nrm + 3 * s, code);
                store_normal_decode(code, n);
            }
            if (n[0] == 0 && n[1] == 0 && n[2] == 0) {
                any_unknown = 1;
                continue;
            }
            if (prep_grow((void **)&c->lpts, &c->caplpts, c->nlpts + 1, sizeof *c->lpts, e)) return e->code;
            c->lpts[c->nlpts++] = (lookup_point){q.x, q.y, q.z, n[0], n[1], n[2]};
        }
    lp->count = c->nlpts - lp->first;
    if (any_unknown) { /* a pixel the cull never drops: the patch is visible from everywhere */
        c->nlpts = lp->first;
        lp->count = 0;
    }
    if (!(ymin <= ymax)) ymin = ymax = 0; /* no valid pixel: nothing to draw, any band will do */
    lp->ymin = floor(ymin / c->voxel) * c->voxel;
    lp->ymax = ceil(ymax / c->voxel) * c->voxel;
    /* float rounding of the snap must not cut off a point */
    if (lp->ymin > ymin) lp->ymin = ymin;
    if (lp->ymax < ymax) lp->ymax = ymax;
    return 0;
}

/* Store the pixels rr of px as a patch whose rectangle in view is vr (the same as rr, or rr is
 * all of a pending copy, see prep_pending). nrm/has_n are stage 1's normals in px's layout, of the
 * same view as px: every caller takes them from prep_view_normals of that view or from the pending
 * copy made with the pixels. */
int prep_store_rect(prep_ctx *c, const dataset_pixels *px, const float *nrm,
                           const uint8_t *has_n, int view, int found, const rect *rr,
                           const rect *vr, unsigned flags, double y_min, double y_max, ldir_err *e)
{
    const int bw = rr->x1 - rr->x0, bh = rr->y1 - rr->y0;
    const size_t n = (size_t)bw * bh;
    float *rgb = ldir_malloc(3 * n * sizeof *rgb), *dep = ldir_malloc(n * sizeof *dep);
    float *nw = ldir_malloc(3 * n * sizeof *nw);
    uint8_t *val = ldir_malloc(n);
    int rc = 0;
    if (!rgb || !dep || !val || !nw) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
        goto done;
    }
    long nvalid = 0;
    for (int j = 0; j < bh; j++)
        for (int i = 0; i < bw; i++) {
            const size_t s = (size_t)(rr->y0 + j) * px->w + (rr->x0 + i), d = (size_t)j * bw + i;
            val[d] = px->valid[s];
            dep[d] = px->depth[s];
            memcpy(rgb + 3 * d, px->rgb + 3 * s, 3 * sizeof *rgb);
            /* stage 1's world normal of the same view's pixel, for the renderer's back-face cull
             * (docs/adaptive-quality.md, "Back-face cull"); (0, 0, 0) = unknown */
            if (px->valid[s] && has_n[s]) memcpy(nw + 3 * d, nrm + 3 * s, 3 * sizeof *nw);
            else nw[3 * d] = nw[3 * d + 1] = nw[3 * d + 2] = 0.0f;
            if (px->valid[s]) {
                nvalid++;
                if ((rc = voxset_add_dilated(&c->cover, px->pos + 3 * s, e))) goto done;
            }
        }
    store_meta m = {.view = (uint32_t)view, .found_view = (uint32_t)found, .flags = flags,
                    .x0 = vr->x0, .y0 = vr->y0, .x1 = vr->x1, .y1 = vr->y1,
                    .y_min = y_min, .y_max = y_max, .normal = nw};
    uint32_t id;
    if ((rc = store_writer_add(&c->sw, &m, rgb, dep, val, &id, e))) goto done;
    if ((rc = prep_grow((void **)&c->slp, &c->capstored, c->nstored + 1, sizeof *c->slp, e)))
        goto done;
    if ((rc = prep_grow((void **)&c->scircle, &c->capscircle, c->nstored + 1, sizeof *c->scircle, e)))
        goto done;
    LDIR_ASSERT(id == c->nstored);
    if ((rc = prep_lookup_points(c, px, nrm, has_n, rr, vr, &c->ds.views[view].cam, &c->slp[c->nstored], e)))
        goto done;
    c->slp[c->nstored].id = id;
    c->scircle[c->nstored] = c->ds.views[view].circle;
    c->nstored++;
    c->r->final_pixels += (long)nvalid;
done:
    ldir_free(rgb);
    ldir_free(dep);
    ldir_free(val);
    ldir_free(nw);
    return rc;
}

int prep_azimuth_in_arc(const kpatch *kp, double az_deg)
{
    return kp->has_arc && sg_arc_contains(kp->arc, DEG2RAD(az_deg));
}

void prep_pending_free(prep_pending *pd)
{
    dataset_pixels_free(&pd->px);
    ldir_free(pd->nrm);
    ldir_free(pd->has_n);
    pd->nrm = NULL;
    pd->has_n = NULL;
}

/* Stage 1's normals of view vi (px: its pixels), computed once per view in passes 2 and 3. */
int prep_view_normals(prep_ctx *c, int vi, const dataset_pixels *px, ldir_err *e)
{
    if (c->nrm_view == vi) return 0;
    const size_t n = (size_t)px->w * px->h;
    if (n > c->nrm_cap) {
        ldir_free(c->nrm);
        ldir_free(c->has_n);
        c->nrm = ldir_malloc(3 * n * sizeof *c->nrm);
        c->has_n = ldir_malloc(n);
        c->nrm_cap = c->nrm && c->has_n ? n : 0;
        if (!c->nrm_cap) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    }
    c->nrm_view = -1;
    const prep_view v = prep_view_of(&c->ds.views[vi], px);
    const double t = now_seconds();
    if (normals_compute(&v, c->p, c->nrm, c->has_n, e)) return e->code;
    c->r->t_normals += now_seconds() - t;
    c->nrm_view = vi;
    return 0;
}

int prep_pending_set(prep_pending *pd, const dataset_pixels *px, const float *nrm,
                            const uint8_t *has_n, int view, const rect *vr, double share, ldir_err *e)
{
    const int bw = vr->x1 - vr->x0, bh = vr->y1 - vr->y0;
    prep_pending_free(pd);
    pd->view = -1;
    if (dataset_pixels_alloc(&pd->px, bw, bh, 0, e)) return e->code;
    pd->nrm = ldir_malloc(3 * (size_t)bw * bh * sizeof *pd->nrm);
    pd->has_n = ldir_malloc((size_t)bw * bh);
    if (!pd->nrm || !pd->has_n) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    for (int j = 0; j < bh; j++) {
        const size_t s = (size_t)(vr->y0 + j) * px->w + vr->x0, d = (size_t)j * bw;
        memcpy(pd->px.rgb + 3 * d, px->rgb + 3 * s, 3 * (size_t)bw * sizeof(float));
        memcpy(pd->px.pos + 3 * d, px->pos + 3 * s, 3 * (size_t)bw * sizeof(float));
        memcpy(pd->px.depth + d, px->depth + s, (size_t)bw * sizeof(float));
        memcpy(pd->px.valid + d, px->valid + s, (size_t)bw);
        memcpy(pd->nrm + 3 * d, nrm + 3 * s, 3 * (size_t)bw * sizeof(float));
        memcpy(pd->has_n + d, has_n + s, (size_t)bw);
    }
    pd->view = view;
    pd->vr = *vr;
    pd->share = share;
    return 0;
}

int prep_pending_store(prep_ctx *c, const kpatch *kp, const prep_pending *pd, unsigned flags,
                              ldir_err *e)
{
    const rect all = {0, 0, pd->px.w, pd->px.h, -1};
    return prep_store_rect(c, &pd->px, pd->nrm, pd->has_n, pd->view, kp->view, &all, &pd->vr, flags,
                           kp->y_min, kp->y_max, e);
}
