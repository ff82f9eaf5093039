/* ldi_merge.c: the merge of one LDI pixel (ldi.h, "Merging", "Exact inputs", "Centre-ray colour",
 * "Occlusion edges"; thesis 3.4.2): its raw samples sorted by depth, swept near to far into
 * layers, capped. */
#include "render/ldi_int.h"

#include <math.h>
#include <stdlib.h>

/* Below this many samples in a pixel, insertion sort beats qsort's call overhead. */
#define LDI_INSERTION_SORT_MAX 32

/* The sort's order: depth, then colour, then input order. */
static inline int ldi_key_cmp3(ldi_key x, ldi_key y, const ldi_raw *raw)
{
    if (x >> 32 != y >> 32) return x < y ? -1 : 1;
    /* equal depths: order by colour (and weight) so the result does not depend on the sort's whims */
    const ldi_raw *a = &raw[ldi_key_i(x)], *b = &raw[ldi_key_i(y)];
    if (a->r != b->r) return a->r < b->r ? -1 : 1;
    if (a->g != b->g) return a->g < b->g ? -1 : 1;
    if (a->b != b->b) return a->b < b->b ? -1 : 1;
    if (a->w != b->w) return a->w < b->w ? -1 : 1; /* the colour's weight: the sums' order too */
    return (x > y) - (x < y);
}

/* Sift s[r] down the max-heap s[0 .. n - 1] (ldi_sort). */
static void ldi_sift(ldi_key *s, size_t r, size_t n)
{
    ldi_key t = s[r];
    for (;;) {
        size_t c = 2 * r + 1;
        if (c >= n) break;
        if (c + 1 < n && s[c + 1] > s[c]) c++;
        if (s[c] <= t) break;
        s[r] = s[c];
        r = c;
    }
    s[r] = t;
}

/* Sort the k keys of one pixel into ldi_key_cmp3's order: by (depth, input index) with integer
 * compares (insertion sort up to LDI_INSERTION_SORT_MAX keys, heap sort above: no function call
 * per compare, as qsort would make), then each run of equal depths (rare) again by colour and
 * input index. */
static void ldi_sort(ldi_key *s, size_t k, const ldi_raw *raw)
{
    int ties = 0; /* may two keys have equal depths? */
    if (k > LDI_INSERTION_SORT_MAX) {
        for (size_t r = k / 2; r-- > 0;) ldi_sift(s, r, k);
        for (size_t n = k; n-- > 1;) {
            ldi_key t = s[0];
            s[0] = s[n];
            s[n] = t;
            ldi_sift(s, 0, n);
        }
        ties = 1;
    } else {
        for (size_t i = 1; i < k; i++) {
            ldi_key t = s[i];
            size_t j = i;
            while (j > 0 && s[j - 1] > t) {
                s[j] = s[j - 1];
                j--;
            }
            s[j] = t;
            /* two keys that end adjacent were neighbours when the later one went in (nothing is
             * ever removed from between them), so this sees every adjacent equal depth */
            ties |= (j > 0 && s[j - 1] >> 32 == t >> 32) || (j < i && s[j + 1] >> 32 == t >> 32);
        }
    }
    if (!ties) return;
    for (size_t a = 0; a + 1 < k;) {
        size_t b = a + 1;
        while (b < k && s[b] >> 32 == s[a] >> 32) b++;
        for (size_t i = a + 1; i < b; i++) { /* equal depths: colour, then input order */
            ldi_key t = s[i];
            size_t j = i;
            while (j > a && ldi_key_cmp3(s[j - 1], t, raw) > 0) {
                s[j] = s[j - 1];
                j--;
            }
            s[j] = t;
        }
        a = b;
    }
}

/* Where LDI pixel (qx, qy)'s centre ray meets raw sample r's surface (ldi.h, "Occlusion edges" and
 * "Centre-ray colour"): the ray meets r's tangent plane (through its point with its normal:
 * disparity affine in the LDI image about its exact landing); (*us, *vs) is that point's position in r's own source image (pixel coordinates, centres at + 1/2). 0 when the plane
 * does not meet the ray in front, or not within LDI_EDGE_DEPTH_REL of r's depth (grazing: no
 * good estimate). */
static int ldi_centre_src(const ldi *L, const ldi_view *views, const ldi_raw *r, int qx, int qy,
                          double *us, double *vs)
{
    const ldi_view *v = &views[r->view];
    const ldi_geo *G = &((const ldi_geo *)L->s->geo)[r->view];
    const cam *lc = G->lc, *c = v->c;
    /* only the point of its surface data (ldi_src_surface.P, in float as stored there): the
     * neighbours and corners are needed only for kept boxes (ldi_foot.c) */
    v3 P;
    if (v->surf) {
        const float *sp = v->surf[r->pix].P;
        P = v3_make(sp[0], sp[1], sp[2]);
    } else {
        const uint32_t w = (uint32_t)c->w;
        v3 Pd = ldi_src_point(c, r->pix % w + 0.5, r->pix / w + 0.5, v->depth[r->pix]);
        P = v3_make((float)Pd.x, (float)Pd.y, (float)Pd.z);
    }
    v3 PL = ldi_mpoint(&G->M, P);
    double xl, yl;
    if (!ldi_cam_px(lc, PL, &xl, &yl)) return 0;
    double ccx = qx + 0.5, ccy = qy + 0.5;
    double gx, gy; /* the input's own tangent plane (its normal, in the LDI camera) */
    ldi_plane_grad(G->ifx, G->ify, PL, ldi_mdir(&lc->w2c, v3_make(r->nx, r->ny, r->nz)), &gx, &gy);
    double dd = 1.0 / PL.z + gx * (ccx - xl) + gy * (ccy - yl);
    if (!(dd > 0)) return 0; /* the plane does not meet the centre ray in front (also NaN) */
    double d = 1.0 / dd;
    if (!(fabs(d - PL.z) <= LDI_EDGE_DEPTH_REL * PL.z)) return 0; /* grazing: no good estimate */
    v3 Q = v3_make((ccx - lc->cx) * G->ifx * d, (ccy - lc->cy) * G->ify * d, d);
    v3 Ps = ldi_mpoint(&G->Minv, Q);
    if (!(Ps.z > 0)) return 0;
    *us = c->fx * Ps.x / Ps.z + c->cx;
    *vs = c->fy * Ps.y / Ps.z + c->cy;
    return 1;
}

/* Does raw sample r, stored in LDI pixel (qx, qy), cover that pixel's centre (ldi.h, "Occlusion
 * edges")? The centre ray's point on r's surface (ldi_centre_src) must lie inside r's own source
 * pixel. */
static int ldi_covers_centre(const ldi *L, const ldi_view *views, const ldi_raw *r, int qx, int qy)
{
    double us, vs;
    if (!ldi_centre_src(L, views, r, qx, qy, &us, &vs)) return 0;
    const uint32_t w = (uint32_t)views[r->view].c->w;
    double i = (double)(r->pix % w) + 0.5, j = (double)(r->pix / w) + 0.5;
    return fabs(us - i) <= LDI_EDGE_CELL_HALF && fabs(vs - j) <= LDI_EDGE_CELL_HALF;
}

/* The colour of raw sample r's surface on LDI pixel (qx, qy)'s centre ray (ldi.h, "Centre-ray
 * colour"): the bilinear interpolation of r's source image at the ray's point (ldi_centre_src),
 * over the four source pixels round it that lie on r's surface (r's own, and neighbours within the
 * slope test of LDI_FOOT_MAX_SLANT_DEG per pixel step), renormalised over those present. 0 (no
 * estimate) when the point is not within one source pixel of r's own on both axes. *ox, *oy: the
 * point's offset from r's pixel centre, in source pixels. */
static int ldi_centre_colour(const ldi *L, const ldi_view *views, const ldi_raw *r, int qx, int qy,
                             float rgb[3], double *ox, double *oy)
{
    double us, vs;
    if (!ldi_centre_src(L, views, r, qx, qy, &us, &vs)) return 0;
    const ldi_view *v = &views[r->view];
    const ldi_geo *G = &((const ldi_geo *)L->s->geo)[r->view];
    const int w = v->c->w;
    const int i = (int)(r->pix % (uint32_t)w), j = (int)(r->pix / (uint32_t)w);
    double fx = us - 0.5, fy = vs - 0.5; /* in pixel-index units */
    *ox = fx - i;
    *oy = fy - j;
    if (!(fabs(*ox) < 1.0 && fabs(*oy) < 1.0)) return 0;
    const double d = v->depth[r->pix];
    int i0 = (int)floor(fx), j0 = (int)floor(fy);
    double ax = fx - i0, ay = fy - j0;
    double s[3] = {0, 0, 0}, sw = 0;
    for (int b = 0; b < 2; b++)
        for (int a = 0; a < 2; a++) {
            int ci = i0 + a, cj = j0 + b;
            double wt = (a ? ax : 1 - ax) * (b ? ay : 1 - ay);
            if (!(wt > 0)) continue;
            double dn;
            if (!(ci == i && cj == j) &&
                !ldi_neighbour(v, ci, cj, d, G->slope_x * abs(ci - i) + G->slope_y * abs(cj - j), &dn))
                continue;
            size_t p = (size_t)cj * (size_t)w + (size_t)ci;
            s[0] += wt * v->rgb[3 * p];
            s[1] += wt * v->rgb[3 * p + 1];
            s[2] += wt * v->rgb[3 * p + 2];
            sw += wt;
        }
    if (!(sw > 0)) return 0;
    for (int c = 0; c < 3; c++) rgb[c] = (float)(s[c] / sw);
    return 1;
}

/* Does one of the raw samples ks[a .. b - 1] of LDI pixel (qx, qy) cover its centre? */
static int ldi_any_covers(const ldi *L, const ldi_view *views, const ldi_key *ks, size_t a, size_t b, int qx, int qy)
{
    const ldi_raw *raw = L->s->raw;
    for (size_t t = a; t < b; t++)
        if (ldi_covers_centre(L, views, &raw[ldi_key_i(ks[t])], qx, qy)) return 1;
    return 0;
}

/* Sort, merge (3.4.2 pixels c and d) and cap the k raw samples of LDI pixel (qx, qy); append the
 * layers to L at L->n. views: non-NULL for edge_cover (ldi.h, "Occlusion edges"). */
/* The colour of the layer of inputs ks[i .. j - 1] of LDI pixel (qx, qy) on the pixel's centre ray
 * (ldi.h, "Centre-ray colour"), as weighted sums *sr, *sg, *sb over *sw: an input whose own pixel
 * centre lies on the ray is the surface there (the mean of such inputs); else each input's
 * interpolation at the ray (ldi_centre_colour) with the weight 1 / (r^2 + LDI_CENTRE_EPS2), r its
 * distance in source pixels from the input's pixel centre. Returns 0, leaving the sums alone, when
 * no input gives an estimate. */
static int ldi_layer_colour(const ldi *L, const ldi_view *views, const ldi_key *ks, size_t i, size_t j,
                            int qx, int qy, double *sr, double *sg, double *sb, double *sw)
{
    const ldi_raw *raw = L->s->raw;
    double ex[3] = {0, 0, 0}, c[3] = {0, 0, 0}, cw = 0;
    int ne = 0;
    for (size_t t = i; t < j; t++) {
        const ldi_raw *r = &raw[ldi_key_i(ks[t])];
        float rgb[3];
        double ox, oy;
        if (!ldi_centre_colour(L, views, r, qx, qy, rgb, &ox, &oy)) continue;
        if (fabs(ox) <= LDI_EXACT_TOL && fabs(oy) <= LDI_EXACT_TOL) {
            ex[0] += r->r;
            ex[1] += r->g;
            ex[2] += r->b;
            ne++;
        } else if (!ne) {
            const double wt = 1.0 / (ox * ox + oy * oy + LDI_CENTRE_EPS2);
            c[0] += wt * rgb[0];
            c[1] += wt * rgb[1];
            c[2] += wt * rgb[2];
            cw += wt;
        }
    }
    if (ne) {
        *sr = ex[0];
        *sg = ex[1];
        *sb = ex[2];
        *sw = ne;
        return 1;
    }
    if (!(cw > 0)) return 0;
    *sr = c[0];
    *sg = c[1];
    *sb = c[2];
    *sw = cw;
    return 1;
}

/* The landing-weighted mean's exception (ldi.h, "Exact inputs"): when inputs of the layer
 * ks[i .. j - 1] landed on the centre, the layer's colour is their mean (sums *sr, *sg, *sb over
 * *sw); otherwise the sums stay. */
static void ldi_layer_exact(const ldi_raw *raw, const ldi_key *ks, size_t i, size_t j, double *sr, double *sg,
                            double *sb, double *sw)
{
    double c[3] = {0, 0, 0};
    int ne = 0;
    for (size_t t = i; t < j; t++) {
        const ldi_raw *r = &raw[ldi_key_i(ks[t])];
        if (!(r->exact & LDI_RAW_POINT)) continue;
        c[0] += r->r;
        c[1] += r->g;
        c[2] += r->b;
        ne++;
    }
    if (!ne) return;
    *sr = c[0];
    *sg = c[1];
    *sb = c[2];
    *sw = ne;
}

void ldi_merge_pixel(ldi *L, ldi_key *ks, size_t k, double merge_rel, int max_layers,
                            const ldi_view *edge_views, const ldi_view *centre_views, int qx, int qy)
{
    const ldi_raw *raw = L->s->raw;
    const double ifx = 1.0 / L->c.fx, ify = 1.0 / L->c.fy;
    ldi_sort(ks, k, raw);
#define s(t) raw[ldi_key_i(ks[t])]
    /* the nearest input whose ray is the pixel's centre ray: nothing lies in front of it there */
    size_t ray = k;
    for (size_t t = 0; t < k; t++)
        if (s(t).exact & LDI_RAW_RAY) {
            ray = t;
            break;
        }
    int layers = 0;
    size_t i = 0;
    while (i < k) {
        /* running means in double: a cluster can average many inputs */
        /* depth and normal: equal weights; colour: the centre weights (ldi.h, "Merging") */
        double sw = s(i).w, sd = s(i).d, sr = sw * s(i).r, sg = sw * s(i).g, sb = sw * s(i).b, cnt = 1;
        double nx = s(i).nx, ny = s(i).ny, nz = s(i).nz;
        size_t j = i + 1;
        while (j < k && merge_rel >= 0 && fabs(s(j).d - sd / cnt) <= merge_rel * (sd / cnt)) {
            const double wj = s(j).w;
            sd += s(j).d; sr += wj * s(j).r; sg += wj * s(j).g; sb += wj * s(j).b; cnt += 1; sw += wj;
            nx += s(j).nx; ny += s(j).ny; nz += s(j).nz;
            j++;
        }
        if (j <= ray && ray < k) { /* a layer the centre ray passes through */
            L->stats.dropped_free += j - i;
            i = j;
            continue;
        }
        /* occlusion edges: a layer in front that does not cover the centre yields to one behind
         * that does (only where there is a layer behind: j < k) */
        if (edge_views && j < k && !ldi_any_covers(L, edge_views, ks, i, j, qx, qy) &&
            ldi_any_covers(L, edge_views, ks, j, k, qx, qy)) {
            L->stats.dropped_edge += j - i;
            i = j;
            continue;
        }
        if (layers == max_layers) {
            L->stats.dropped_cap += k - i; /* cap: keep the nearest layers */
            break;
        }
        L->stats.merged += j - i - 1;
        size_t o = L->n++;
        double d = sd / cnt;
        if (centre_views) ldi_layer_colour(L, centre_views, ks, i, j, qx, qy, &sr, &sg, &sb, &sw);
        else ldi_layer_exact(raw, ks, i, j, &sr, &sg, &sb, &sw);
        L->depth[o] = (float)d;
        L->disp[o] = (float)(1.0 / (double)L->depth[o]); /* disparity of the stored depth */
        L->rgb[3 * o] = (float)(sr / sw);
        L->rgb[3 * o + 1] = (float)(sg / sw);
        L->rgb[3 * o + 2] = (float)(sb / sw);
        v3 nm = ldi_norm(v3_make(nx, ny, nz)); /* opposite normals cancel to 0: keep the nearest's */
        if (!(v3_dot(nm, nm) > 0)) nm = v3_make(s(i).nx, s(i).ny, s(i).nz);
        L->nrm[3 * o] = (float)nm.x;
        L->nrm[3 * o + 1] = (float)nm.y;
        L->nrm[3 * o + 2] = (float)nm.z;
        float *fo = L->foot + LDI_FOOT_N * o; /* ldi.h: half-extents, gradient, centre offset */
        fo[0] = fo[1] = 0.5f;             /* the box: ldi_foot_refine */
        /* the disparity gradient of the layer's plane: through its point (the pixel centre's
         * ray at its depth) with its normal, once per layer instead of once per input (which
         * would read every input's surface data, scattered in memory) */
        double gx, gy;
        v3 PL = v3_make((qx + 0.5 - L->c.cx) * ifx * d, (qy + 0.5 - L->c.cy) * ify * d, d);
        ldi_plane_grad(ifx, ify, PL, ldi_mdir(&L->c.w2c, v3_make(L->nrm[3 * o], L->nrm[3 * o + 1], L->nrm[3 * o + 2])),
                       &gx, &gy);
        fo[2] = (float)gx;
        fo[3] = (float)gy;
        fo[4] = fo[5] = 0.0f;
        L->s->mref[2 * o] = (uint32_t)(ks + i - (ldi_key *)L->s->keys); /* its inputs (keys), for the box */
        L->s->mref[2 * o + 1] = (uint32_t)(j - i);
        layers++;
        i = j;
    }
#undef s
    if (layers > 0) L->stats.pixels_used++;
    if (layers > L->stats.max_layers_seen) L->stats.max_layers_seen = layers;
}
