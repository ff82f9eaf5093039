/* merge.c: patch merging (thesis 3.2.4) against a hash set of surface voxels (merge.h). */
#include "prep/merge.h"

#include <limits.h>
#include <math.h>
#include <string.h>

#include "core/alloc.h"

/* States of a view pixel during merge_view. */
enum { MERGE_PX_OUT = 0, /* in none of the view's rectangles */
       MERGE_PX_HELD,    /* in a rectangle, redundant */
       MERGE_PX_NEW,     /* in a rectangle, not held: kept by 3.2.4 */
       MERGE_PX_GROWN }; /* held, but reached by the overlap: kept too */

#define MERGE_SQRT2 1.4142135623730951 /* pixel distance of a diagonal step */

static int merge_append(rect_list *l, rect r, ldir_err *e)
{
    size_t cap = (size_t)l->cap;
    if (l->n == INT_MAX || ldir_grow((void **)&l->r, &cap, (size_t)l->n + 1, sizeof *l->r, 64))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "merge: out of memory");
    l->cap = (int)cap;
    l->r[l->n++] = r;
    return 0;
}

/* The overlap (merge.h): a breadth-first growth of the kept pixels, one ring per step, so after k
 * steps it has reached every pixel within Chebyshev distance k along the surface. Each pixel is
 * queued at most once (it is marked when queued), so queue holds w*h entries at most.
 *
 * The growth runs over the whole view, not rectangle by rectangle: a seam is a property of the
 * surface, not of how this view's patches were cut, and a kept pixel on a rectangle's edge often
 * borders a fully redundant rectangle of the same view behind which the earlier view's samples
 * start 1-3 voxels away. Growing into that rectangle closes the gap; such a rectangle is then no
 * longer dropped but cut down to its grown part. The growth stops at pixels in none of the view's
 * rectangles (slivers, pixels without a normal): a kept pixel must belong to a rectangle of a
 * patch, whose id and normals the later stages read. The depth test is patch.c's (c), relative to
 * the pixel grown from, times the step length because a tilted surface's depth step grows with
 * the pixel distance. */
static void merge_grow_kept(const prep_view *v, uint8_t *state, int32_t *queue, int steps, double dz)
{
    static const int nb[8][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
    const int w = v->w, h = v->h;
    size_t head = 0, tail = 0;
    for (int k = 0; k < w * h; k++)
        if (state[k] == MERGE_PX_NEW) queue[tail++] = k;
    for (int step = 0; step < steps && head < tail; step++) {
        const size_t end = tail; /* this ring: the pixels queued by the previous step */
        for (; head < end; head++) {
            const int k = queue[head], i = k % w, j = k / w;
            const double zp = v->depth[k];
            for (int d = 0; d < 8; d++) {
                const int i1 = i + nb[d][0], j1 = j + nb[d][1];
                if (i1 < 0 || j1 < 0 || i1 >= w || j1 >= h) continue;
                const int q = j1 * w + i1;
                if (state[q] != MERGE_PX_HELD || !v->valid[q]) continue;
                const double s = (nb[d][0] && nb[d][1]) ? MERGE_SQRT2 : 1.0;
                /* written so that a NaN depth fails */
                if (!(fabs((double)v->depth[q] - zp) <= dz * s * zp)) continue;
                state[q] = MERGE_PX_GROWN;
                queue[tail++] = q;
            }
        }
    }
}

/* 3.2.4: "redundant patch areas can be found and dropped ... the section of the patch that is not
 * redundant ... can be merged": the non-redundant part (grown by the overlap) is re-rectangularised
 * here, so what is kept still consists of the rectangles the later stages expect. */
int merge_view(const prep_view *v, const rect_list *rects, voxset *held, const prep_params *p,
               rect_list *kept, merge_stats *st, ldir_err *e)
{
    LDIR_ASSERT(v && rects && held && p && kept && p->rect_min_area >= 1);
    LDIR_ASSERT(p->merge_overlap_px >= 0 && p->patch_dz >= 0 && v->w > 0 && v->h > 0);
    merge_stats local = {0};
    const int first_new = kept->n;
    const int w = v->w;
    uint8_t *mask = NULL;
    size_t mask_cap = 0;
    int32_t *queue = NULL;
    int rc = 0;
    size_t npx;
    if (alloc_size3((size_t)v->w, (size_t)v->h, 1, &npx) || npx > INT32_MAX)
        return err_set(e, LDIR_ERANGE, NULL, 0, "merge: view of %d x %d pixels is too large", v->w,
                       v->h);
    uint8_t *state = ldir_calloc(npx, 1);
    if (!state) return err_set(e, LDIR_ENOMEM, NULL, 0, "merge: out of memory");
    /* the redundancy test, every rectangle against what earlier views kept */
    for (int k = 0; k < rects->n; k++) {
        const rect *r = &rects->r[k];
        LDIR_ASSERT(r->x1 > r->x0 && r->y1 > r->y0 && r->x0 >= 0 && r->y0 >= 0 && r->x1 <= v->w &&
                    r->y1 <= v->h);
        for (int j = r->y0; j < r->y1; j++)
            for (int i = r->x0; i < r->x1; i++) {
                const size_t q = (size_t)j * w + i;
                LDIR_ASSERT(state[q] == MERGE_PX_OUT); /* rectangles of one view are disjoint */
                const int h = voxset_has_point(held, v->pos + 3 * q);
                state[q] = h ? MERGE_PX_HELD : MERGE_PX_NEW;
                local.px_redundant += h;
            }
        local.rects_in++;
        local.px_in += (long)(r->x1 - r->x0) * (r->y1 - r->y0);
    }
    if (p->merge_overlap_px > 0) {
        queue = ldir_malloc(npx * sizeof *queue);
        if (!queue) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "merge: out of memory");
            goto done;
        }
        merge_grow_kept(v, state, queue, p->merge_overlap_px, p->patch_dz);
    }
    for (int k = 0; k < rects->n; k++) {
        const rect *r = &rects->r[k];
        const int bw = r->x1 - r->x0, bh = r->y1 - r->y0;
        const size_t area = (size_t)bw * (size_t)bh;
        if (area > mask_cap) {
            uint8_t *nm = ldir_realloc(mask, area);
            if (!nm) {
                rc = err_set(e, LDIR_ENOMEM, NULL, 0, "merge: out of memory");
                goto done;
            }
            mask = nm;
            mask_cap = area;
        }
        size_t nkeep = 0;
        for (int j = 0; j < bh; j++)
            for (int i = 0; i < bw; i++) {
                const int keep = state[(size_t)(r->y0 + j) * w + (r->x0 + i)] >= MERGE_PX_NEW;
                mask[(size_t)j * bw + i] = (uint8_t)keep;
                nkeep += (size_t)keep;
            }
        if (nkeep == 0) {
            local.rects_dropped++;
            continue;
        }
        if (nkeep == area) {
            if ((rc = merge_append(kept, *r, e))) goto done;
            local.rects_whole++;
            continue;
        }
        local.rects_split++;
        const int before = kept->n;
        if ((rc = rect_cut(mask, bw, bh, p->rect_min_area, r->patch, kept, e))) goto done;
        for (int q = before; q < kept->n; q++) { /* rect_cut works in the box's coordinates */
            kept->r[q].x0 += r->x0;
            kept->r[q].x1 += r->x0;
            kept->r[q].y0 += r->y0;
            kept->r[q].y1 += r->y0;
        }
    }
    /* The view's kept surface becomes "held" only now: rectangles of one view never overlap, and a
     * view's own neighbouring pixels must not make each other redundant. Every stored pixel goes in,
     * the overlap too: held then means "a stored sample lies within about one footprint", whatever
     * made it stored, and the overlap pixels are real stored samples that represent their surface
     * for later views as well as any other. (They were held already, so this adds little.) */
    for (int q = first_new; q < kept->n; q++) {
        const rect *r = &kept->r[q];
        local.rects_out++;
        local.px_kept += (long)(r->x1 - r->x0) * (r->y1 - r->y0);
        for (int j = r->y0; j < r->y1; j++)
            for (int i = r->x0; i < r->x1; i++) {
                const size_t k = (size_t)j * w + i;
                local.px_overlap += state[k] == MERGE_PX_GROWN;
                if ((rc = voxset_add_dilated(held, v->pos + 3 * k, e))) goto done;
            }
    }
done:
    ldir_free(mask);
    ldir_free(queue);
    ldir_free(state);
    if (st) {
        st->rects_in += local.rects_in;
        st->rects_dropped += local.rects_dropped;
        st->rects_whole += local.rects_whole;
        st->rects_split += local.rects_split;
        st->rects_out += local.rects_out;
        st->px_in += local.px_in;
        st->px_redundant += local.px_redundant;
        st->px_kept += local.px_kept;
        st->px_overlap += local.px_overlap;
    }
    return rc;
}
