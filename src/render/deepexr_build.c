/* deepexr_build.c: the deep images deepexr.h writes, built from an LDI (in its own camera, or
 * warped into a frame's camera), and OpenEXR's "tidy" order (sorted, non-overlapping samples).
 *
 * Tidy, after OpenEXR's ImfDeepImageState.h and "Interpreting OpenEXR Deep Pixels": the samples
 * of a pixel are sorted by Z, and no two overlap. Ours are point samples (no ZBack channel, so
 * ZBack = Z), and two point samples overlap exactly when their Z are equal: those are merged by
 * that document's rule for coincident samples (alpha 1 - prod(1 - a_i); colour weighted by
 * -log(1 - a_i) / a_i; fully opaque samples among them: the mean of those alone, the rule's limit). */
#include "render/deepexr.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "render/warp.h"

#define DEEPEXR_NOPIX UINT32_MAX /* a sample that lands in no frame pixel */

/* Allocate d's arrays for w x h pixels and n samples (count zeroed); LDIR_ENOMEM / LDIR_ERANGE. */
static int deepexr_alloc(deepexr_image *d, int w, int h, size_t n, ldir_err *e)
{
    size_t npx = (size_t)w * (size_t)h, b3, b1;
    if (n > DEEPEXR_MAX_SAMPLES || alloc_size3(n ? n : 1, 3, sizeof(float), &b3) ||
        alloc_size3(n ? n : 1, 1, sizeof(float), &b1))
        return err_set(e, LDIR_ERANGE, NULL, 0, "a deep image of %zu samples is too large", n);
    d->w = w;
    d->h = h;
    d->n = n;
    d->count = ldir_calloc(npx, sizeof *d->count);
    d->off = ldir_calloc(npx + 1, sizeof *d->off);
    d->rgb = ldir_malloc(b3);
    d->a = ldir_malloc(b1);
    d->z = ldir_malloc(b1);
    if (!d->count || !d->off || !d->rgb || !d->a || !d->z) {
        deepexr_free(d);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d deep image", w, h);
    }
    return 0;
}

int deepexr_from_ldi(const ldi *L, deepexr_image *out, ldir_err *e)
{
    if (!out) return err_set(e, LDIR_EUSAGE, NULL, 0, "deepexr_from_ldi: NULL output");
    memset(out, 0, sizeof *out);
    if (!L || !L->off || L->w < 1 || L->h < 1)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "deepexr_from_ldi: no LDI");
    if (L->w > CAM_MAX_RES || L->h > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, NULL, 0, "an LDI of %dx%d is too large", L->w, L->h);
    deepexr_image d = {0};
    int rc = deepexr_alloc(&d, L->w, L->h, L->n, e);
    if (rc) return rc;
    size_t npx = (size_t)L->w * (size_t)L->h;
    for (size_t p = 0; p < npx; p++) d.count[p] = L->off[p + 1] - L->off[p];
    memcpy(d.off, L->off, (npx + 1) * sizeof *d.off);
    if (L->n) {
        memcpy(d.rgb, L->rgb, 3 * L->n * sizeof(float));
        memcpy(d.z, L->depth, L->n * sizeof(float));
    }
    for (size_t k = 0; k < L->n; k++) d.a[k] = 1.0f; /* every layer is an opaque surface */
    d.c = L->c;
    d.c.w = L->w;
    d.c.h = L->h;
    d.has_cam = 1;
    deepexr_tidy(&d);
    *out = d;
    return 0;
}

/* Frame constants of the landing test, copied out of the plan (as warp.c's kernel does). */
typedef struct deepexr_land_k {
    double t03, t13, t23, owd, ohd;
    size_t ow;
    const float *disp, *depth;
} deepexr_land_k;

/* Where sample k lands: warp.c's warp_sample step for step (eq. 3.6, one divide, the same pixel
 * test), so the pixel and the depth are bit for bit those of the point warp. */
static inline void deepexr_land(const deepexr_land_k *K, uint32_t k, double s0, double s1, double s2,
                                uint32_t *pix, float *zf)
{
    double dl = K->disp[k];
    double h0 = s0 + dl * K->t03;
    double h1 = s1 + dl * K->t13;
    double h2 = s2 + dl * K->t23;
    if (!(h2 > 0)) return; /* behind the frame camera */
    double inv = 1.0 / h2;
    double u = h0 * inv, v = h1 * inv;
    if (u >= 0 && u < K->owd && v >= 0 && v < K->ohd) {
        pix[k] = (uint32_t)((size_t)(int)v * K->ow + (size_t)(int)u);
        zf[k] = (float)((double)(float)h2 * K->depth[k]); /* warp_resolve's Z */
    }
}

#define DEEPEXR_LAND_SAMPLE(k, s0, s1, s2) deepexr_land(&K, (k), (s0), (s1), (s2), pix, zf)

int deepexr_from_frame(const ldi *L, const cam *fc, deepexr_image *out, ldir_err *e)
{
    if (!out) return err_set(e, LDIR_EUSAGE, NULL, 0, "deepexr_from_frame: NULL output");
    memset(out, 0, sizeof *out);
    if (!fc || fc->w < 1 || fc->h < 1 || fc->w > CAM_MAX_RES || fc->h > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, NULL, 0, "deepexr_from_frame: frame size out of range");
    warp_plan P;
    int rc = warp_plan_make(L, fc, &P, e);
    if (rc) return rc;
    size_t n = L->n, npx = (size_t)fc->w * (size_t)fc->h;
    uint32_t *pix = ldir_malloc((n ? n : 1) * sizeof *pix), *cur = ldir_malloc(npx * sizeof *cur);
    float *zf = ldir_malloc((n ? n : 1) * sizeof *zf);
    deepexr_image d = {0};
    if (!pix || !cur || !zf) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory warping %zu samples", n);
        goto done;
    }
    for (size_t k = 0; k < n; k++) pix[k] = DEEPEXR_NOPIX;
    const deepexr_land_k K = {.t03 = P.T[0][3], .t13 = P.T[1][3], .t23 = P.T[2][3], .owd = P.ow,
                              .ohd = P.oh, .ow = (size_t)P.ow, .disp = L->disp, .depth = L->depth};
    for (int s = 0; s < P.nsheets; s++) WARP_WALK_SHEET(&P, L, &P.sheet[s], DEEPEXR_LAND_SAMPLE);
    size_t landed = 0;
    for (size_t k = 0; k < n; k++) landed += pix[k] != DEEPEXR_NOPIX;
    if ((rc = deepexr_alloc(&d, fc->w, fc->h, landed, e))) goto done;
    for (size_t k = 0; k < n; k++)
        if (pix[k] != DEEPEXR_NOPIX) d.count[pix[k]]++;
    for (size_t p = 0; p < npx; p++) d.off[p + 1] = d.off[p] + d.count[p];
    memcpy(cur, d.off, npx * sizeof *cur);
    for (size_t k = 0; k < n; k++) { /* storage order: a pixel's samples stay in k order */
        if (pix[k] == DEEPEXR_NOPIX) continue;
        uint32_t q = cur[pix[k]]++;
        memcpy(d.rgb + 3 * (size_t)q, L->rgb + 3 * k, 3 * sizeof(float));
        d.a[q] = 1.0f; /* an opaque point: coverage 1, so the colour is its own premultiplied */
        d.z[q] = zf[k];
    }
    d.c = *fc;
    d.has_cam = 1;
    deepexr_tidy(&d);
    *out = d;
    memset(&d, 0, sizeof d);
done:
    ldir_free(pix);
    ldir_free(cur);
    ldir_free(zf);
    deepexr_free(&d);
    return rc;
}

/* Merge the coincident samples i .. j - 1 of d into sample o (o <= i). */
static void deepexr_merge(deepexr_image *d, uint32_t i, uint32_t j, uint32_t o)
{
    double op[3] = {0, 0, 0}, s[3] = {0, 0, 0}, u = 0, t = 1;
    int nop = 0;
    for (uint32_t k = i; k < j; k++) {
        double a = d->a[k];
        if (a >= 1) {
            nop++;
            for (int c = 0; c < 3; c++) op[c] += d->rgb[3 * (size_t)k + c];
            continue;
        }
        double uk = -log1p(-a), wk = a > 0 ? uk / a : 1.0; /* wk -> 1 as a -> 0 */
        t *= 1 - a;
        u += uk;
        for (int c = 0; c < 3; c++) s[c] += d->rgb[3 * (size_t)k + c] * wk;
    }
    float z = d->z[i];
    if (nop) {
        for (int c = 0; c < 3; c++) d->rgb[3 * (size_t)o + c] = (float)(op[c] / nop);
        d->a[o] = 1.0f;
    } else {
        double am = 1 - t, f = u > 0 ? am / u : 1.0;
        for (int c = 0; c < 3; c++) d->rgb[3 * (size_t)o + c] = (float)(s[c] * f);
        d->a[o] = (float)am;
    }
    d->z[o] = z;
}

static void deepexr_move(deepexr_image *d, uint32_t from, uint32_t to)
{
    if (from == to) return;
    memcpy(d->rgb + 3 * (size_t)to, d->rgb + 3 * (size_t)from, 3 * sizeof(float));
    d->a[to] = d->a[from];
    d->z[to] = d->z[from];
}

/* Insertion sort of samples k0 .. k1 - 1 by Z, stable (a pixel holds a few samples). */
static void deepexr_sort_pixel(deepexr_image *d, uint32_t k0, uint32_t k1)
{
    for (uint32_t i = k0 + 1; i < k1; i++) {
        float z = d->z[i], a = d->a[i], c[3];
        memcpy(c, d->rgb + 3 * (size_t)i, sizeof c);
        uint32_t j = i;
        for (; j > k0 && d->z[j - 1] > z; j--) deepexr_move(d, j - 1, j);
        d->z[j] = z;
        d->a[j] = a;
        memcpy(d->rgb + 3 * (size_t)j, c, sizeof c);
    }
}

void deepexr_tidy(deepexr_image *d)
{
    if (!d || !d->count) return;
    size_t npx = (size_t)d->w * (size_t)d->h;
    uint32_t o = 0; /* next output sample: merging only ever moves samples toward the front */
    for (size_t p = 0; p < npx; p++) {
        uint32_t k0 = d->off[p], k1 = d->off[p + 1], o0 = o;
        deepexr_sort_pixel(d, k0, k1);
        for (uint32_t i = k0; i < k1;) {
            uint32_t j = i + 1;
            while (j < k1 && d->z[j] == d->z[i]) j++;
            if (j - i > 1) deepexr_merge(d, i, j, o);
            else deepexr_move(d, i, o);
            o++;
            i = j;
        }
        d->off[p] = o0;
        d->count[p] = o - o0;
    }
    d->off[npx] = o;
    d->n = o;
}

long deepexr_untidy_pixel(const deepexr_image *d)
{
    size_t npx = (size_t)d->w * (size_t)d->h;
    for (size_t p = 0; p < npx; p++)
        for (uint32_t k = d->off[p] + 1; k < d->off[p + 1]; k++)
            if (!(d->z[k - 1] < d->z[k])) return (long)p; /* NaN is never tidy */
    return -1;
}
