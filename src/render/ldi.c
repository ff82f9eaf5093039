/* ldi.c: LDI generation (thesis 3.4.2), the build's driver: warp every valid reference pixel into
 * the LDI camera (eq. 3.4), then sort, merge and cap the samples of each LDI pixel. A counting
 * sort gives contiguous per-pixel ranges without linked lists: the landing pass (ldi_land.c) lands
 * each input pixel, counts it in its LDI pixel and writes its raw sample in input order, so the
 * writes stream; a prefix sum turns counts into offsets; a second pass scatters only 8-byte keys
 * (depth, sample index) into the pixels' ranges; a third sorts each pixel's keys and merges them
 * (ldi_merge.c); the last gives a box to the samples that keep one and computes the colour
 * gradients (ldi_foot.c). Source-pixel surface data is ldi_surf.c's, the back-face bounds
 * ldi_cone.c's. Every array lives in the ldi and is reused build after build (grow only), so a
 * renderer rebuilding its LDI pays no allocation or page faults once warm. */
#include "render/ldi_int.h"

#include <math.h>
#include <stdatomic.h>
#include <string.h>

#include "core/alloc.h"

/* Serial numbers of builds (process-unique; ldi_build is not called concurrently on one L, and
 * two threads building different LDIs only need distinct numbers). */
static _Atomic uint64_t ldi_serial_next = 1;

void ldi_free(ldi *L)
{
    if (!L) return;
    ldir_free(L->off);
    ldir_free(L->depth);
    ldir_free(L->disp);
    ldir_free(L->rgb);
    ldir_free(L->nrm);
    ldir_free(L->foot);
    ldir_free(L->span);
    if (L->s) {
        ldir_free(L->s->cnt);
        ldir_free(L->s->raw);
        ldir_free(L->s->geo);
        ldir_free(L->s->mref);
        ldir_free(L->s->keys);
        ldir_free(L->s->colx);
        ldir_free(L->s->cg_buf);
        ldir_free(L->s->srcmap);
        ldir_free(L->s->seen);
        ldir_free(L->s);
    }
    memset(L, 0, sizeof *L);
}

/* Make *p hold at least `need` elements of `size` bytes (*cap elements now). Grows by at least half
 * again so a slowly growing reference set does not reallocate every build; the old content is not
 * kept (every caller rewrites it). */
static int ldi_grow(void **p, size_t *cap, size_t need, size_t size)
{
    if (need <= *cap && *p) return 0;
    size_t n = need, bytes;
    if (*cap && *cap <= SIZE_MAX / 3 && need < *cap + *cap / 2) n = *cap + *cap / 2;
    if (n == 0) n = 1;
    if (alloc_size3(n, size, 1, &bytes)) return -1;
    ldir_free(*p);
    *p = ldir_malloc(bytes);
    *cap = *p ? n : 0;
    return *p ? 0 : -1;
}

int ldi_cam_guard(const cam *out, int g, cam *res, ldir_err *e)
{
    if (!out || !res) return err_set(e, LDIR_EUSAGE, NULL, 0, "ldi_cam_guard: NULL camera");
    if (g < 0 || out->w > CAM_MAX_RES - 2 * g || out->h > CAM_MAX_RES - 2 * g)
        return err_set(e, LDIR_ERANGE, NULL, 0, "ldi_cam_guard: guard band %d on %dx%d exceeds %d pixels",
                       g, out->w, out->h, CAM_MAX_RES);
    *res = *out;
    res->w = out->w + 2 * g;
    res->h = out->h + 2 * g;
    res->cx = out->cx + g; /* the same rays keep the same (shifted) pixels */
    res->cy = out->cy + g;
    return 0;
}

/* The view's pixel rectangle, resolved and checked. */
int ldi_view_rect(const ldi_view *v, int idx, int r[4], ldir_err *e)
{
    if (!v->c || !v->rgb || !v->depth)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "ldi_build: view %d has a NULL camera, rgb or depth", idx);
    int w = v->c->w, h = v->c->h;
    if (w <= 0 || h <= 0 || w > CAM_MAX_RES || h > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: view %d: resolution %dx%d out of range", idx, w, h);
    if (v->x0 == 0 && v->y0 == 0 && v->x1 == 0 && v->y1 == 0) {
        r[0] = 0; r[1] = 0; r[2] = w; r[3] = h;
    } else {
        r[0] = v->x0; r[1] = v->y0; r[2] = v->x1; r[3] = v->y1;
    }
    if (r[0] < 0 || r[1] < 0 || r[2] > w || r[3] > h || r[0] > r[2] || r[1] > r[3])
        return err_set(e, LDIR_ERANGE, NULL, 0,
                       "ldi_build: view %d: rectangle [%d,%d)x[%d,%d) is not inside its %dx%d image", idx,
                       r[0], r[2], r[1], r[3], w, h);
    return 0;
}

/* The views' rectangles checked, and the number of input pixels they hold (a bound on the landed
 * records). */
static int ldi_count_inputs(const ldi_view *views, int n, size_t *total, ldir_err *e)
{
    size_t t = 0;
    for (int vi = 0; vi < n; vi++) {
        int r[4] = {0, 0, 0, 0}, rc = ldi_view_rect(&views[vi], vi, r, e);
        if (rc) return rc;
        size_t a = (size_t)(r[2] - r[0]) * (size_t)(r[3] - r[1]); /* <= CAM_MAX_RES^2 */
        if (t > SIZE_MAX - a) return err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: too many input pixels");
        t += a;
    }
    *total = t;
    return 0;
}

/* One bitmap per distinct src_id of the views, cleared: their slots in L->s->srcmap. Views of one
 * src_id must agree on its size and lie inside it. */
static int ldi_seen_prepare(ldi *L, const ldi_view *views, int n, ldir_err *e)
{
    uint32_t top = 0;
    for (int vi = 0; vi < n; vi++) {
        const ldi_view *v = &views[vi];
        if (!v->src_id) continue;
        if (v->src_id > LDI_SRC_ID_MAX)
            return err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: view %d: src_id %u above %u", vi, v->src_id,
                           LDI_SRC_ID_MAX);
        if (v->src_w <= 0 || v->src_h <= 0 || v->src_w > CAM_MAX_RES || v->src_h > CAM_MAX_RES ||
            v->src_x0 < 0 || v->src_y0 < 0 || v->src_x0 > v->src_w - v->c->w || v->src_y0 > v->src_h - v->c->h)
            return err_set(e, LDIR_ERANGE, NULL, 0,
                           "ldi_build: view %d: its %dx%d pixels at (%d,%d) are not inside its %dx%d source",
                           vi, v->c->w, v->c->h, v->src_x0, v->src_y0, v->src_w, v->src_h);
        if (v->src_id > top) top = v->src_id;
    }
    if (!top) return 0;
    const size_t cap0 = L->s->cap_srcmap;
    if (ldi_grow(&L->s->srcmap, &L->s->cap_srcmap, (size_t)top + 1, sizeof(ldi_src_slot)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %u source images", top);
    ldi_src_slot *map = L->s->srcmap;
    /* fresh memory (the first build, or a grown map: ldi_grow does not keep the contents) holds
     * no stamp: clear it, so that no slot matches a build's stamp by chance */
    if (L->s->src_stamp == 0 || L->s->cap_srcmap != cap0) memset(map, 0, L->s->cap_srcmap * sizeof *map);
    const uint64_t stamp = ++L->s->src_stamp;
    size_t words = 0;
    for (int vi = 0; vi < n; vi++) {
        const ldi_view *v = &views[vi];
        if (!v->src_id) continue;
        ldi_src_slot *sl = &map[v->src_id];
        if (sl->stamp != stamp) {
            *sl = (ldi_src_slot){.stamp = stamp, .base = words, .w = v->src_w, .h = v->src_h};
            words += ((size_t)v->src_w * (size_t)v->src_h + 63) / 64; /* <= 128 views' worth a build */
        } else if (sl->w != v->src_w || sl->h != v->src_h) {
            return err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: view %d: source %u is %dx%d, not %dx%d as before",
                           vi, v->src_id, v->src_w, v->src_h, sl->w, sl->h);
        }
    }
    if (ldi_grow((void **)&L->s->seen, &L->s->cap_seen, words, sizeof(uint64_t)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu shared-pixel words", words);
    memset(L->s->seen, 0, words * sizeof(uint64_t));
    return 0;
}

/* Scatter pass (the counting sort's second half): each raw sample's key into its pixel's range;
 * cnt[q] holds q's start on entry and its end on exit. */
static void ldi_scatter(ldi *L, size_t nin)
{
    const ldi_raw *raw = L->s->raw;
    uint32_t *cnt = L->s->cnt;
    ldi_key *keys = L->s->keys;
    for (size_t t = 0; t < nin; t++) {
        uint32_t slot = cnt[raw[t].q]++;
        keys[slot] = ldi_key_make(raw[t].d, (uint32_t)t);
    }
}

/* The driver (ldi.h, "The build, stage by stage"): the checks, then each stage in order (landing,
 * counting sort, merge, footprints, spans), every one a function of its own; it stays one function because the
 * stages share its locals and its one cleanup path (on error L is emptied, its stats kept). */
int ldi_build(ldi *L, const cam *lcam, const ldi_view *views, int n, const ldi_opts *o, ldir_err *e)
{
    if (!L || !lcam || (n > 0 && !views) || n < 0)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "ldi_build: NULL LDI, camera or views");
    /* the content goes, the arrays stay */
    L->n = 0;
    L->serial = 0;
    memset(&L->stats, 0, sizeof L->stats);
    double merge_rel = o && o->merge_rel != 0 ? o->merge_rel : LDI_MERGE_REL;
    int max_layers = o && o->max_layers != 0 ? o->max_layers : LDI_MAX_LAYERS;
    int rc = 0;
    size_t np = 0, nin_max = 0, nin = 0;
    if (!isfinite(merge_rel) || max_layers < 1 || max_layers > LDI_MAX_LAYERS_LIMIT) {
        rc = err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: merge_rel %g or max_layers %d out of range",
                     merge_rel, max_layers);
        goto cleanup;
    }
    if (o && o->cull_back && !(isfinite(o->eye[0]) && isfinite(o->eye[1]) && isfinite(o->eye[2]))) {
        rc = err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: back-face cull eye is not finite");
        goto cleanup;
    }
    if (lcam->w <= 0 || lcam->h <= 0 || lcam->w > CAM_MAX_RES || lcam->h > CAM_MAX_RES) {
        rc = err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: LDI resolution %dx%d out of range", lcam->w,
                     lcam->h);
        goto cleanup;
    }
    if ((rc = ldi_count_inputs(views, n, &nin_max, e))) goto cleanup;
    if (!L->s && !(L->s = ldir_calloc(1, sizeof *L->s))) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory");
        goto cleanup;
    }
    if ((rc = ldi_seen_prepare(L, views, n, e))) goto cleanup;
    L->c = *lcam;
    L->w = lcam->w;
    L->h = lcam->h;
    np = (size_t)L->w * (size_t)L->h;
    {
        size_t cap_cnt = L->cap_px;
        void *off = L->off, *cnt = L->s->cnt;
        int bad = ldi_grow(&off, &L->cap_px, np + 1, sizeof(uint32_t));
        L->off = off;
        if (!bad) bad = ldi_grow(&cnt, &cap_cnt, L->cap_px, sizeof(uint32_t)); /* same capacity */
        L->s->cnt = cnt;
        if (bad || cap_cnt != L->cap_px) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %dx%d offsets", L->w, L->h);
            goto cleanup;
        }
        /* the raw samples (at most one per input pixel) and the per-view geometry, which the
         * landing pass writes */
        if (ldi_grow(&L->s->raw, &L->s->cap_raw, nin_max, sizeof(ldi_raw)) ||
            ldi_grow(&L->s->geo, &L->s->cap_geo, (size_t)n, sizeof(ldi_geo))) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu input pixels", nin_max);
            goto cleanup;
        }
    }
    if (ldi_grow((void **)&L->s->colx, &L->s->cap_colx, CAM_MAX_RES, sizeof(double))) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for a row of rays");
        goto cleanup;
    }
    memset(L->s->cnt, 0, (np + 1) * sizeof *L->s->cnt);
    /* pass 1: land and count */
    if ((rc = ldi_land_all(L, lcam, views, n, o, &nin, e))) goto cleanup;
    size_t total = 0;
    for (size_t p = 0; p < np; p++) {
        uint32_t c = L->s->cnt[p];
        L->s->cnt[p] = (uint32_t)total; /* cnt becomes the raw start offsets */
        total += c;
        if (total >= UINT32_MAX) {
            rc = err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: more than %u samples", UINT32_MAX - 1);
            goto cleanup;
        }
    }
    L->s->cnt[np] = (uint32_t)total;
    {
        void *d = L->depth, *di = L->disp, *c3 = L->rgb, *n3 = L->nrm, *fn = L->foot;
        size_t c1 = L->cap_n, c2 = L->cap_n, c3n = L->cap_n, c4 = L->cap_n, c5 = L->cap_n;
        int bad = ldi_grow(&d, &c1, total, sizeof(float));
        L->depth = d;
        if (!bad) bad = ldi_grow(&di, &c2, c1, sizeof(float));
        L->disp = di;
        if (!bad) bad = ldi_grow(&c3, &c3n, c1, 3 * sizeof(float));
        L->rgb = c3;
        if (!bad) bad = ldi_grow(&n3, &c4, c1, 3 * sizeof(float));
        L->nrm = n3;
        if (!bad) bad = ldi_grow(&fn, &c5, c1, LDI_FOOT_N * sizeof(float));
        L->foot = fn;
        if (bad || c2 != c1 || c3n != c1 || c4 != c1 || c5 != c1) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu samples", total);
            goto cleanup;
        }
        L->cap_n = c1;
    }
    /* per-sample input ranges (merge, refine) and keys */
    if (ldi_grow((void **)&L->s->mref, &L->s->cap_mref, 2 * total, sizeof(uint32_t)) ||
        ldi_grow(&L->s->keys, &L->s->cap_keys, total, sizeof(ldi_key))) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu samples' keys", total);
        goto cleanup;
    }
    /* pass 2: scatter the keys (the samples were validated in pass 1) */
    ldi_scatter(L, nin);
    /* pass 3: per pixel sort, merge and cap into the final arrays; after the scatter cnt[p] is p's
     * end, so p's raw samples are cnt[p - 1] .. cnt[p] - 1 */
    {
        void *sp = L->span;
        int bad = ldi_grow(&sp, &L->cap_rows, 2 * (size_t)L->h, sizeof(int32_t));
        L->span = sp;
        if (bad) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %d row spans", L->h);
            goto cleanup;
        }
    }
    L->n = 0;
    uint32_t start = 0;
    for (int y = 0; y < L->h; y++) {
        int32_t lo = L->w, hi = -1; /* the row's first and last non-empty pixel */
        for (int x = 0; x < L->w; x++) {
            size_t p = (size_t)y * (size_t)L->w + (size_t)x;
            uint32_t end = L->s->cnt[p];
            L->off[p] = (uint32_t)L->n;
            if (end > start) {
                ldi_merge_pixel(L, (ldi_key *)L->s->keys + start, end - start, merge_rel, max_layers,
                                o && o->edge_cover ? views : NULL, o && o->centre_colour ? views : NULL, x, y);
                if (lo > x) lo = x;
                hi = x;
            }
            start = end;
        }
        L->span[2 * y] = lo;
        L->span[2 * y + 1] = hi;
    }
    L->off[np] = (uint32_t)L->n;
    L->cgrad = NULL;
    if (o && o->color_grad) {
        if (ldi_grow((void **)&L->s->cg_buf, &L->s->cap_cg, L->n, LDI_CGRAD_N * sizeof(float))) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu colour gradients", L->n);
            goto cleanup;
        }
        L->cgrad = L->s->cg_buf;
    }
    ldi_foot_refine(L, views, o && o->edge_cover); /* also the colour gradients (cgrad) */
    L->serial = atomic_fetch_add(&ldi_serial_next, 1);
cleanup:
    if (rc) {
        ldi_stats keep = L->stats;
        ldi_free(L);
        L->stats = keep;
    }
    return rc;
}
