/* rect.c: greedy rectangularisation by repeated exact largest rectangles, thesis 3.2.3. */
#include "prep/rect.h"

#include <limits.h>
#include <string.h>

#include "core/alloc.h"

/* The largest rectangle whose bottom row is j, from that row's column heights (the number of set
 * pixels ending at row j in each column). stack: w + 1 ints. The stack holds columns of strictly
 * increasing height; popping column c at column i means the rectangle of height[c] spans from
 * just after the column below c on the stack to i - 1. A sentinel of height 0 at i = w flushes it.
 * Strict '>' keeps the first maximum found: ties are deterministic. */
static long rect_row_best(const int *height, int w, int *stack, int j, rect *out)
{
    long best = 0;
    memset(out, 0, sizeof *out);
    int top = 0;
    for (int i = 0; i <= w; i++) {
        int cur = i < w ? height[i] : 0;
        while (top > 0 && height[stack[top - 1]] >= cur) {
            int c = stack[--top];
            int left = top > 0 ? stack[top - 1] + 1 : 0;
            long area = (long)height[c] * (i - left);
            if (area > best) {
                best = area;
                out->x0 = left;
                out->x1 = i;
                out->y1 = j + 1;
                out->y0 = j + 1 - height[c];
            }
        }
        stack[top++] = i;
    }
    return best;
}

long rect_largest(const uint8_t *mask, int w, int h, int *work, rect *out)
{
    LDIR_ASSERT(mask && work && out && w >= 0 && h >= 0);
    int *height = work, *stack = work + w;
    long best = 0;
    memset(out, 0, sizeof *out);
    for (int i = 0; i < w; i++) height[i] = 0;
    for (int j = 0; j < h; j++) {
        const uint8_t *row = mask + (long)j * w;
        for (int i = 0; i < w; i++) height[i] = row[i] ? height[i] + 1 : 0;
        rect r;
        long a = rect_row_best(height, w, stack, j, &r);
        if (a > best) best = a, *out = r;
    }
    return best;
}

static int rect_push(rect_list *l, rect r)
{
    size_t cap = (size_t)l->cap;
    if (l->n == INT_MAX || ldir_grow((void **)&l->r, &cap, (size_t)l->n + 1, sizeof *l->r, 256)) return -1;
    l->cap = (int)cap;
    l->r[l->n++] = r;
    return 0;
}

/* Scratch for rect_cut_at, sized for masks up to w_max * h_max. */
typedef struct rect_work {
    int *height;    /* h * w column heights, row by row */
    int *stack;     /* w + 1 */
    long *row_area; /* h: largest rectangle with its bottom on each row */
    rect *row_rect; /* h */
    uint8_t *dirty; /* h */
} rect_work;

static void rect_work_free(rect_work *wk)
{
    ldir_free(wk->height);
    ldir_free(wk->stack);
    ldir_free(wk->row_area);
    ldir_free(wk->row_rect);
    ldir_free(wk->dirty);
    memset(wk, 0, sizeof *wk);
}

static int rect_work_alloc(rect_work *wk, int w, int h, ldir_err *e)
{
    size_t nh, ns, na, nr;
    memset(wk, 0, sizeof *wk);
    if (alloc_size3((size_t)w, (size_t)h, sizeof(int), &nh) ||
        alloc_size3((size_t)w + 1, sizeof(int), 1, &ns) ||
        alloc_size3((size_t)h, sizeof(long), 1, &na) ||
        alloc_size3((size_t)h, sizeof(rect), 1, &nr))
        return err_set(e, LDIR_ERANGE, NULL, 0, "mask %dx%d is too large", w, h);
    wk->height = ldir_malloc(nh ? nh : 1);
    wk->stack = ldir_malloc(ns);
    wk->row_area = ldir_malloc(na ? na : 1);
    wk->row_rect = ldir_malloc(nr ? nr : 1);
    wk->dirty = ldir_malloc(h ? (size_t)h : 1);
    if (!wk->height || !wk->stack || !wk->row_area || !wk->row_rect || !wk->dirty) {
        rect_work_free(wk);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    }
    return 0;
}

/* Repeated largest rectangles, incrementally: the answer is the best of the per-row bests, and a
 * cut changes column heights only in its own columns, from its top row down to where the new
 * height equals the old one (below that heights depend on nothing that changed). Only rows whose
 * heights changed rerun the stack pass. Same cuts, same order as calling rect_largest on the
 * mask again after every cut (test_rect checks this), at a fraction of the cost.
 * Rectangles are shifted by (ox, oy). */
static int rect_cut_at(uint8_t *mask, int w, int h, int ox, int oy, int min_area, int patch,
                       rect_work *wk, rect_list *out, ldir_err *e)
{
    for (int j = 0; j < h; j++) {
        int *hj = wk->height + (long)j * w;
        const int *hp = j ? hj - w : NULL;
        const uint8_t *row = mask + (long)j * w;
        for (int i = 0; i < w; i++) hj[i] = row[i] ? (hp ? hp[i] : 0) + 1 : 0;
        wk->row_area[j] = rect_row_best(hj, w, wk->stack, j, &wk->row_rect[j]);
    }
    for (;;) {
        int bj = -1;
        long area = 0;
        for (int j = 0; j < h; j++)
            if (wk->row_area[j] > area) area = wk->row_area[j], bj = j;
        if (bj < 0 || area < min_area) return 0;
        rect r = wk->row_rect[bj];
        for (int j = r.y0; j < r.y1; j++) memset(mask + (long)j * w + r.x0, 0, (size_t)(r.x1 - r.x0));
        memset(wk->dirty, 0, (size_t)h);
        for (int i = r.x0; i < r.x1; i++)
            for (int j = r.y0; j < h; j++) {
                int *hj = wk->height + (long)j * w;
                int nv = mask[(long)j * w + i] ? (j ? hj[i - w] : 0) + 1 : 0;
                if (nv == hj[i] && j >= r.y1) break;
                hj[i] = nv;
                wk->dirty[j] = 1;
            }
        for (int j = r.y0; j < h; j++)
            if (wk->dirty[j])
                wk->row_area[j] = rect_row_best(wk->height + (long)j * w, w, wk->stack, j, &wk->row_rect[j]);
        r.x0 += ox;
        r.x1 += ox;
        r.y0 += oy;
        r.y1 += oy;
        r.patch = patch;
        if (rect_push(out, r))
            return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory after %d rectangles", out->n);
    }
}

int rect_cut(uint8_t *mask, int w, int h, int min_area, int patch, rect_list *out, ldir_err *e)
{
    LDIR_ASSERT(mask && out && min_area >= 1 && w >= 0 && h >= 0);
    rect_work wk;
    int rc = rect_work_alloc(&wk, w, h, e);
    if (rc) return rc;
    rc = rect_cut_at(mask, w, h, 0, 0, min_area, patch, &wk, out, e);
    rect_work_free(&wk);
    return rc;
}

int rect_patches(const patch_set *ps, const prep_params *p, rect_list *out, ldir_err *e)
{
    LDIR_ASSERT(ps && p && out);
    int rc = params_validate(p, "prep params", e);
    if (rc) return rc;
    if (ps->n == 0) return 0;
    size_t nm;
    if (alloc_size3((size_t)ps->w, (size_t)ps->h, 1, &nm))
        return err_set(e, LDIR_ERANGE, NULL, 0, "view %dx%d is too large", ps->w, ps->h);
    /* one scratch of the whole view's size serves every patch's bounding box */
    rect_work wk;
    rc = rect_work_alloc(&wk, ps->w, ps->h, e);
    if (rc) return rc;
    uint8_t *mask = ldir_malloc(nm);
    if (!mask) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
        goto cleanup;
    }
    for (int id = 0; id < ps->n && !rc; id++) {
        const patch_info *pi = &ps->p[id];
        if (pi->count < p->rect_min_area) continue; /* no rectangle can be that large */
        int bw = pi->x1 - pi->x0, bh = pi->y1 - pi->y0;
        LDIR_ASSERT(bw > 0 && bh > 0 && pi->x0 >= 0 && pi->y0 >= 0 && pi->x1 <= ps->w &&
                    pi->y1 <= ps->h);
        for (int j = 0; j < bh; j++) {
            const int *lab = ps->label + (long)(pi->y0 + j) * ps->w + pi->x0;
            uint8_t *m = mask + (long)j * bw;
            for (int i = 0; i < bw; i++) m[i] = lab[i] == id;
        }
        rc = rect_cut_at(mask, bw, bh, pi->x0, pi->y0, p->rect_min_area, id, &wk, out, e);
    }
cleanup:
    ldir_free(mask);
    rect_work_free(&wk);
    return rc;
}

void rect_list_free(rect_list *l)
{
    ldir_free(l->r);
    memset(l, 0, sizeof *l);
}

void rect_geometry(const prep_view *v, const float *nrm, const rect *r, rect_geom *g)
{
    LDIR_ASSERT(v && nrm && r && g && r->x0 >= 0 && r->y0 >= 0 && r->x1 <= v->w && r->y1 <= v->h &&
                r->x0 < r->x1 && r->y0 < r->y1);
    const int w = v->w, rows = r->y1 - r->y0;
    g->y_min = 1e300;
    g->y_max = -1e300;
    g->ax = g->az = g->bx = g->bz = 0;
    v3 sum = v3_make(0, 0, 0);
    for (int j = r->y0; j < r->y1; j++) {
        for (int i = r->x0; i < r->x1; i++) {
            const float *p = v->pos + 3 * ((long)j * w + i), *n = nrm + 3 * ((long)j * w + i);
            if (p[1] < g->y_min) g->y_min = p[1];
            if (p[1] > g->y_max) g->y_max = p[1];
            sum = v3_add(sum, v3_make(n[0], n[1], n[2]));
        }
        /* averaging the end columns over the rows keeps one noisy pixel from tilting the edge */
        const float *pa = v->pos + 3 * ((long)j * w + r->x0), *pb = v->pos + 3 * ((long)j * w + r->x1 - 1);
        g->ax += pa[0];
        g->az += pa[2];
        g->bx += pb[0];
        g->bz += pb[2];
    }
    g->ax /= rows;
    g->az /= rows;
    g->bx /= rows;
    g->bz /= rows;
    g->mean_n = v3_norm(sum);
}
