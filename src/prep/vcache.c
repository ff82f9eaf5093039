/* vcache.c: compact copies of views for prep's later passes (vcache.h). Only valid pixels are
 * kept (a turntable view's object covers a minority of its frame), and every other pixel of a
 * loaded view is zero by dataset_load_view's contract, so the expansion is exact. */
#include "prep/vcache.h"

#include <string.h>

#include "core/alloc.h"

/* Per cached view beyond its pixels: the vcache_view entry and allocator slack. */
#define VCACHE_VIEW_OVERHEAD 64

size_t vcache_view_bytes(size_t n)
{
    return n * VCACHE_PIXEL_BYTES + VCACHE_VIEW_OVERHEAD;
}

int vcache_init(vcache *vc, int nviews, size_t budget_bytes, ldir_err *e)
{
    memset(vc, 0, sizeof *vc);
    LDIR_ASSERT(nviews >= 1);
    vc->v = ldir_calloc((size_t)nviews, sizeof *vc->v);
    if (!vc->v) return err_set(e, LDIR_ENOMEM, NULL, 0, "view cache: out of memory");
    vc->nviews = nviews;
    vc->budget = budget_bytes;
    return 0;
}

void vcache_free(vcache *vc)
{
    for (int k = 0; vc->v && k < vc->nviews; k++) {
        ldir_free(vc->v[k].idx);
        ldir_free(vc->v[k].data);
    }
    ldir_free(vc->v);
    memset(vc, 0, sizeof *vc);
}

int vcache_put(vcache *vc, int view, const dataset_pixels *px)
{
    LDIR_ASSERT(view >= 0 && view < vc->nviews && vc->v[view].w == 0);
    const size_t npx = (size_t)px->w * (size_t)px->h;
    size_t n = 0;
    for (size_t k = 0; k < npx; k++) n += px->valid[k] != 0;
    const size_t bytes = vcache_view_bytes(n);
    LDIR_ASSERT(vc->bytes <= vc->budget);
    if (bytes > vc->budget - vc->bytes) {
        vc->refused++;
        return 0;
    }
    vcache_view *cv = &vc->v[view];
    cv->idx = ldir_malloc((n ? n : 1) * sizeof *cv->idx);
    cv->data = ldir_malloc((n ? n : 1) * 7 * sizeof *cv->data);
    if (!cv->idx || !cv->data) {
        ldir_free(cv->idx);
        ldir_free(cv->data);
        memset(cv, 0, sizeof *cv);
        vc->refused++;
        return 0;
    }
    size_t q = 0;
    for (size_t k = 0; k < npx; k++) {
        if (!px->valid[k]) continue;
        float *d = cv->data + 7 * q;
        cv->idx[q++] = (uint32_t)k;
        memcpy(d, px->rgb + 3 * k, 3 * sizeof *d);
        d[3] = px->depth[k];
        memcpy(d + 4, px->pos + 3 * k, 3 * sizeof *d);
    }
    cv->w = px->w;
    cv->h = px->h;
    cv->n = n;
    vc->bytes += bytes;
    vc->kept++;
    return 1;
}

int vcache_get(const vcache *vc, int view, dataset_pixels *out, ldir_err *e)
{
    LDIR_ASSERT(view >= 0 && view < vc->nviews);
    memset(out, 0, sizeof *out);
    const vcache_view *cv = &vc->v[view];
    if (!cv->w) return 0;
    if (dataset_pixels_alloc(out, cv->w, cv->h, 0, e)) return -1; /* zeroed arrays */
    for (size_t q = 0; q < cv->n; q++) {
        const size_t k = cv->idx[q];
        const float *d = cv->data + 7 * q;
        out->valid[k] = 1;
        memcpy(out->rgb + 3 * k, d, 3 * sizeof *d);
        out->depth[k] = d[3];
        memcpy(out->pos + 3 * k, d + 4, 3 * sizeof *d);
    }
    return 1;
}
