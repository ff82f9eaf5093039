/* test_merge.c: patch merging (3.2.4) against the surface voxel index (merge.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/camera.h"
#include "prep/merge.h"
#include "prep/params.h"

#define W 64
#define H 48

/* A fronto-parallel plane z = 0 seen from (0, 0, 3): world positions by ray casting. */
static void plane_view(prep_view *v, float *pos, uint8_t *valid, float *depth)
{
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&v->c, 3.0, 0.0, 0.0, 40.0, W, H, &e), 0);
    v->w = W;
    v->h = H;
    const v3 o = cam_center(&v->c);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            v3 d = cam_ray_dir(&v->c, i + 0.5, j + 0.5);
            double t = -o.z / d.z;
            v3 p = v3_add(o, v3_scale(d, t));
            pos[3 * (j * W + i)] = (float)p.x;
            pos[3 * (j * W + i) + 1] = (float)p.y;
            pos[3 * (j * W + i) + 2] = (float)p.z;
            valid[j * W + i] = 1;
            double u, vv;
            depth[j * W + i] = (float)cam_project(&v->c, p, &u, &vv);
        }
    v->pos = pos;
    v->valid = valid;
    v->depth = depth;
    v->rgb = NULL;
}

static rect_list one_rect(int x0, int y0, int x1, int y1)
{
    rect_list l = {0};
    l.r = ldir_malloc(sizeof *l.r);
    l.r[0] = (rect){x0, y0, x1, y1, 0};
    l.n = l.cap = 1;
    return l;
}

static void test_index_put_find_grow(void **st)
{
    (void)st;
    voxset m;
    ldir_err e = {0};
    assert_int_equal(voxset_init(&m, 0.01, &e), 0);
    for (int k = 0; k < 20000; k++) {
        uint64_t key;
        assert_int_equal(voxset_key(&m, k * 0.01 + 0.005, -0.3, 0.7, &key), 0);
        assert_int_equal(voxset_put(&m, key, NULL, &e), 1);
    }
    assert_int_equal((long)m.n, 20000);
    uint64_t key;
    assert_int_equal(voxset_key(&m, 12.345 + 0.001, -0.3, 0.7, &key), 0);
    assert_true(voxset_find(&m, key) >= 0);
    assert_int_equal(voxset_put(&m, key, NULL, &e), 0); /* already present */
    assert_int_equal(voxset_key(&m, 0.005, -0.31, 0.7, &key), 0); /* another y voxel */
    assert_true(voxset_find(&m, key) < 0);
    assert_int_equal(voxset_key(&m, NAN, 0, 0, &key), -1);
    assert_int_equal(voxset_key(&m, 1e9, 0, 0, &key), -1);
    assert_int_equal(voxset_init(&(voxset){0}, 0.0, &e), LDIR_ERANGE);
    voxset_free(&m);
}

/* A rectangle fully seen by an earlier view is dropped; one half seen keeps only its new part,
 * as one rectangle. */
static void test_drop_and_keep_new_part(void **st)
{
    (void)st;
    static float pos[3 * W * H], depth[W * H];
    static uint8_t valid[W * H];
    prep_view v;
    plane_view(&v, pos, valid, depth);
    voxset held;
    ldir_err e = {0};
    /* voxel = the pixel footprint on the plane */
    assert_int_equal(voxset_init(&held, 3.0 / v.c.fx, &e), 0);

    prep_params pp;
    params_defaults(&pp);
    pp.merge_overlap_px = 0; /* the plain 3.2.4 merge */
    pp.rect_min_area = 16;
    rect_list first = one_rect(10, 10, 30, 30), kept = {0};
    merge_stats ms = {0};
    assert_int_equal(merge_view(&v, &first, &held, &pp, &kept, &ms, &e), 0);
    assert_int_equal(kept.n, 1); /* nothing held yet: kept whole */
    assert_memory_equal(&kept.r[0], &first.r[0], sizeof(rect));
    assert_int_equal(ms.rects_whole, 1);

    /* the same surface again (a second view with the same samples): dropped */
    rect_list again = one_rect(12, 12, 28, 28), k2 = {0};
    memset(&ms, 0, sizeof ms);
    assert_int_equal(merge_view(&v, &again, &held, &pp, &k2, &ms, &e), 0);
    assert_int_equal(k2.n, 0);
    assert_int_equal(ms.rects_dropped, 1);
    assert_int_equal(ms.px_redundant, 16 * 16);

    /* columns 20..29 seen before, 30..49 new: the kept part is a rectangle that starts within
     * the dilation (one voxel, about one pixel) of the old edge and holds every new column */
    rect_list part = one_rect(20, 10, 50, 30), k3 = {0};
    memset(&ms, 0, sizeof ms);
    assert_int_equal(merge_view(&v, &part, &held, &pp, &k3, &ms, &e), 0);
    assert_int_equal(ms.rects_split, 1);
    assert_int_equal(k3.n, 1);
    assert_true(k3.r[0].x0 >= 30 && k3.r[0].x0 <= 32);
    assert_int_equal(k3.r[0].x1, 50);
    assert_int_equal(k3.r[0].y0, 10);
    assert_int_equal(k3.r[0].y1, 30);
    /* and now that part is held too */
    rect_list k4 = {0};
    assert_int_equal(merge_view(&v, &part, &held, &pp, &k4, NULL, &e), 0);
    assert_int_equal(k4.n, 0);

    /* a new part smaller than rect_min_area is not kept */
    rect_list sliver = one_rect(48, 10, 52, 13), k5 = {0}; /* columns 50, 51 x 3 rows new */
    assert_int_equal(merge_view(&v, &sliver, &held, &pp, &k5, NULL, &e), 0);
    assert_int_equal(k5.n, 0);

    rect_list_free(&first);
    rect_list_free(&again);
    rect_list_free(&part);
    rect_list_free(&sliver);
    rect_list_free(&kept);
    rect_list_free(&k2);
    rect_list_free(&k3);
    rect_list_free(&k4);
    rect_list_free(&k5);
    voxset_free(&held);
}

/* ---- the overlap (merge_overlap_px) ---- */

#define VOX 0.01

/* A synthetic view in which pixel (i, j) is the centre of voxel (i, j, 0): every pixel has its own
 * voxel, so the held set is exactly the pixels the test puts in, with no rounding at its edge.
 * Depth 1 and valid everywhere unless a test changes it. */
static void grid_view(prep_view *v, float *pos, uint8_t *valid, float *depth)
{
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&v->c, 3.0, 0.0, 0.0, 40.0, W, H, &e), 0);
    v->w = W;
    v->h = H;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            pos[3 * (j * W + i)] = (float)((i + 0.5) * VOX);
            pos[3 * (j * W + i) + 1] = (float)((j + 0.5) * VOX);
            pos[3 * (j * W + i) + 2] = (float)(0.5 * VOX);
            valid[j * W + i] = 1;
            depth[j * W + i] = 1.0f;
        }
    v->pos = pos;
    v->valid = valid;
    v->depth = depth;
    v->rgb = NULL;
}

/* Hold exactly pixel (i, j)'s voxel (no 26-neighbour dilation). */
static void hold_px(voxset *m, const prep_view *v, int i, int j)
{
    ldir_err e = {0};
    const float *q = v->pos + 3 * (j * W + i);
    uint64_t key;
    assert_int_equal(voxset_key(m, q[0], q[1], q[2], &key), 0);
    assert_true(voxset_put(m, key, NULL, &e) >= 0);
}

static rect_list rects_of(const rect *r, int n)
{
    rect_list l = {0};
    l.r = ldir_malloc((size_t)n * sizeof *l.r);
    memcpy(l.r, r, (size_t)n * sizeof *l.r);
    l.n = l.cap = n;
    return l;
}

/* Run merge_view with rect_min_area 1 (rect_cut then cuts every kept pixel, so the union of the
 * output is the kept mask itself) and paint the output into out (W*H, 1 = kept). Checks the
 * stats against the output: px_kept is its pixel count, px_overlap the held pixels among them,
 * and each pixel is in at most one output rectangle, of the patch of the input rectangle it lies
 * in. held_before (W*H) says which pixels were held before the call. */
static void run_overlap(const prep_view *v, const rect_list *in, voxset *held, int k,
                        uint8_t *out, merge_stats *ms)
{
    static uint8_t held_before[W * H];
    for (int q = 0; q < W * H; q++) held_before[q] = (uint8_t)voxset_has_point(held, v->pos + 3 * q);
    prep_params pp;
    params_defaults(&pp);
    pp.merge_overlap_px = k;
    pp.rect_min_area = 1;
    rect_list kept = {0};
    ldir_err e = {0};
    memset(ms, 0, sizeof *ms);
    assert_int_equal(merge_view(v, in, held, &pp, &kept, ms, &e), 0);
    memset(out, 0, W * H);
    long npx = 0, nover = 0;
    for (int r = 0; r < kept.n; r++) {
        const rect *o = &kept.r[r];
        int inside = 0;
        for (int t = 0; t < in->n; t++) {
            const rect *a = &in->r[t];
            if (o->x0 >= a->x0 && o->x1 <= a->x1 && o->y0 >= a->y0 && o->y1 <= a->y1 &&
                o->patch == a->patch)
                inside = 1;
        }
        assert_true(inside);
        for (int j = o->y0; j < o->y1; j++)
            for (int i = o->x0; i < o->x1; i++) {
                assert_int_equal(out[j * W + i], 0);
                out[j * W + i] = 1;
                npx++;
                nover += held_before[j * W + i];
            }
    }
    assert_int_equal(ms->rects_out, kept.n);
    assert_int_equal(ms->px_kept, npx);
    assert_int_equal(ms->px_overlap, nover);
    assert_true(ms->px_kept - ms->px_overlap <= ms->px_in - ms->px_redundant);
    assert_int_equal(ms->rects_in, in->n);
    assert_int_equal(ms->rects_dropped + ms->rects_whole + ms->rects_split, in->n);
    rect_list_free(&kept);
}

static int cheb(int i0, int j0, int i1, int j1)
{
    int di = abs(i1 - i0), dj = abs(j1 - j0);
    return di > dj ? di : dj;
}

/* On one surface the kept region grows by exactly k pixels (Chebyshev: a square grows into a
 * square) into held pixels, for k = 0..4; the held ones it reaches are counted as overlap. The
 * surface is flat, then tilted so that depth changes by 1.26 % per pixel along rows and along
 * columns: a diagonal step is then 2.5 %, more than patch_dz (2 %) but within patch_dz * sqrt 2,
 * which is the same surface tilt. */
static void test_overlap_grows_k_pixels(void **st)
{
    (void)st;
    static float pos[3 * W * H], depth[W * H];
    static uint8_t valid[W * H], out[W * H];
    prep_view v;
    grid_view(&v, pos, valid, depth);
    const rect box = {0, 0, 40, 30, 7};
    rect_list in = rects_of(&box, 1);
    for (int t = 0; t < 10; t++) {
        const int k = t % 5, tilted = t >= 5;
        if (tilted)
            for (int j = 0; j < H; j++)
                for (int i = 0; i < W; i++) depth[j * W + i] = (float)exp(0.0125 * (i + j));
        /* everything held except the 4x4 block at columns 12..15, rows 10..13 */
        voxset held;
        ldir_err e = {0};
        assert_int_equal(voxset_init(&held, VOX, &e), 0);
        for (int j = 0; j < 30; j++)
            for (int i = 0; i < 40; i++)
                if (!(i >= 12 && i < 16 && j >= 10 && j < 14)) hold_px(&held, &v, i, j);
        merge_stats ms;
        run_overlap(&v, &in, &held, k, out, &ms);
        long expect = 0;
        for (int j = 0; j < H; j++)
            for (int i = 0; i < W; i++) {
                int dmin = 1 << 20; /* Chebyshev distance to the block */
                for (int bj = 10; bj < 14; bj++)
                    for (int bi = 12; bi < 16; bi++) {
                        int d = cheb(i, j, bi, bj);
                        if (d < dmin) dmin = d;
                    }
                const int want = dmin <= k;
                expect += want;
                assert_int_equal(out[j * W + i], want);
            }
        assert_int_equal(expect, (4 + 2 * k) * (4 + 2 * k));
        assert_int_equal(ms.px_redundant, 40 * 30 - 16);
        assert_int_equal(ms.px_overlap, expect - 16);
        assert_int_equal(ms.rects_split, 1);
        voxset_free(&held);
    }
    rect_list_free(&in);
}

/* The growth stops at a depth jump (larger than patch_dz), passes a smooth depth ramp (steps
 * below patch_dz), and never steps onto an invalid pixel. */
static void test_overlap_stops_at_depth_jump_and_invalid(void **st)
{
    (void)st;
    static float pos[3 * W * H], depth[W * H];
    static uint8_t valid[W * H], out[W * H];
    prep_view v;
    const rect box = {0, 0, 40, 20, 0};
    rect_list in = rects_of(&box, 1);
    for (int variant = 0; variant < 3; variant++) {
        grid_view(&v, pos, valid, depth);
        /* held: columns 0..19 of the rectangle; new: columns 20..39 */
        voxset held;
        ldir_err e = {0};
        assert_int_equal(voxset_init(&held, VOX, &e), 0);
        for (int j = 0; j < 20; j++)
            for (int i = 0; i < 20; i++) hold_px(&held, &v, i, j);
        int first; /* leftmost column the overlap of 8 may reach */
        if (variant == 0) {
            /* a 5 % step between columns 14 and 15: another surface behind */
            for (int j = 0; j < H; j++)
                for (int i = 0; i < 15; i++) depth[j * W + i] = 1.05f;
            first = 15;
        } else if (variant == 1) {
            /* a tilted surface: 1.5 % per column (below patch_dz = 2 %) is still one surface */
            for (int j = 0; j < H; j++)
                for (int i = 0; i < W; i++) depth[j * W + i] = (float)(1.0 + 0.015 * (40 - i));
            first = 12;
        } else {
            /* column 16 invalid */
            for (int j = 0; j < H; j++) valid[j * W + 16] = 0;
            first = 17;
        }
        merge_stats ms;
        run_overlap(&v, &in, &held, 8, out, &ms);
        for (int j = 0; j < H; j++)
            for (int i = 0; i < W; i++)
                assert_int_equal(out[j * W + i], j < 20 && i >= first && i < 40);
        assert_int_equal(ms.px_overlap, 20 * (20 - first));
        voxset_free(&held);
    }
    rect_list_free(&in);
}

/* The growth reaches into a fully redundant rectangle of the same view that borders a kept one
 * (which is then cut down to the grown part, with its own patch id), but not through pixels in
 * none of the view's rectangles (a 2-column gap before a narrower B), and a fully redundant
 * rectangle it does not reach stays dropped. */
static void test_overlap_across_rectangles(void **st)
{
    (void)st;
    static float pos[3 * W * H], depth[W * H];
    static uint8_t valid[W * H], out[W * H];
    prep_view v;
    grid_view(&v, pos, valid, depth);
    for (int gap = 0; gap <= 1; gap++) {
        const rect set[3] = {
            {20, 0, 40, 20, 1},              /* A: new */
            {0, 0, gap ? 18 : 20, 20, 2},    /* B: held, borders A or lies 2 columns away */
            {0, 30, 30, 40, 3},              /* C: held, far from A */
        };
        voxset held;
        ldir_err e = {0};
        assert_int_equal(voxset_init(&held, VOX, &e), 0);
        for (int j = 0; j < H; j++)
            for (int i = 0; i < 20; i++) hold_px(&held, &v, i, j); /* all left of A */
        for (int j = 30; j < 40; j++)
            for (int i = 0; i < 30; i++) hold_px(&held, &v, i, j);
        rect_list in = rects_of(set, 3);
        merge_stats ms;
        run_overlap(&v, &in, &held, 4, out, &ms);
        for (int j = 0; j < H; j++)
            for (int i = 0; i < W; i++)
                assert_int_equal(out[j * W + i], j < 20 && i >= (gap ? 20 : 16) && i < 40);
        assert_int_equal(ms.rects_whole, 1);               /* A */
        assert_int_equal(ms.rects_split, gap ? 0 : 1);     /* B, cut to its grown part */
        assert_int_equal(ms.rects_dropped, gap ? 2 : 1);   /* C, and B behind the gap */
        assert_int_equal(ms.px_overlap, gap ? 0 : 4 * 20);
        rect_list_free(&in);
        voxset_free(&held);
    }
}

/* The merge as it was before the overlap, written out from its definition (3.2.4): per rectangle,
 * held pixels are redundant; none left: dropped; none held: kept; else rect_cut. Then the kept
 * pixels go into held, dilated. */
static void reference_merge(const prep_view *v, const rect_list *rects, voxset *held,
                            int min_area, rect_list *kept)
{
    static uint8_t mask[W * H];
    ldir_err e = {0};
    const int first = kept->n;
    for (int k = 0; k < rects->n; k++) {
        const rect *r = &rects->r[k];
        const int bw = r->x1 - r->x0, bh = r->y1 - r->y0;
        int nheld = 0;
        for (int j = 0; j < bh; j++)
            for (int i = 0; i < bw; i++) {
                int h = voxset_has_point(held, v->pos + 3 * ((r->y0 + j) * W + r->x0 + i));
                mask[j * bw + i] = (uint8_t)!h;
                nheld += h;
            }
        if (nheld == bw * bh) continue;
        const int before = kept->n;
        if (nheld == 0) {
            kept->r = ldir_realloc(kept->r, (size_t)(kept->n + 1) * sizeof *kept->r);
            kept->r[kept->n++] = *r;
            continue;
        }
        assert_int_equal(rect_cut(mask, bw, bh, min_area, r->patch, kept, &e), 0);
        for (int q = before; q < kept->n; q++) {
            kept->r[q].x0 += r->x0;
            kept->r[q].x1 += r->x0;
            kept->r[q].y0 += r->y0;
            kept->r[q].y1 += r->y0;
        }
    }
    for (int q = first; q < kept->n; q++)
        for (int j = kept->r[q].y0; j < kept->r[q].y1; j++)
            for (int i = kept->r[q].x0; i < kept->r[q].x1; i++)
                assert_int_equal(voxset_add_dilated(held, v->pos + 3 * (j * W + i), &e), 0);
}

/* merge_overlap_px 0 is the old merge exactly: three views of a plane from azimuths 0, 3 and 6
 * degrees and heights 0, 0.25 and 0.5 m, each tiled by 12 rectangles, give the same kept rectangles and the same held set as the
 * reference. With an overlap of 2 the second view keeps more pixels, the extra ones counted as
 * overlap. */
static void test_overlap0_is_the_plain_merge(void **st)
{
    (void)st;
    static float pos[3][3 * W * H], depth[3][W * H];
    static uint8_t valid[3][W * H];
    prep_view views[3];
    for (int t = 0; t < 3; t++) {
        plane_view(&views[t], pos[t], valid[t], depth[t]);
        ldir_err e = {0};
        /* move: the same plane z = 0 from azimuth 3t degrees, 0.25t m higher (about 7t pixels) */
        assert_int_equal(cam_turntable(&views[t].c, 3.0, 0.25 * t, 3.0 * t, 40.0, W, H, &e), 0);
        const v3 o = cam_center(&views[t].c);
        for (int j = 0; j < H; j++)
            for (int i = 0; i < W; i++) {
                v3 d = cam_ray_dir(&views[t].c, i + 0.5, j + 0.5);
                v3 q = v3_add(o, v3_scale(d, -o.z / d.z));
                pos[t][3 * (j * W + i)] = (float)q.x;
                pos[t][3 * (j * W + i) + 1] = (float)q.y;
                pos[t][3 * (j * W + i) + 2] = (float)q.z;
                double u, vv;
                depth[t][j * W + i] = (float)cam_project(&views[t].c, q, &u, &vv);
            }
    }
    rect tiles[12];
    for (int b = 0; b < 3; b++)
        for (int a = 0; a < 4; a++)
            tiles[b * 4 + a] = (rect){a * 16, b * 16, a * 16 + 16, b * 16 + 16, b * 4 + a};
    rect_list in = rects_of(tiles, 12);
    const double vox = 3.0 / views[0].c.fx;
    voxset h_new, h_ref, h_two;
    ldir_err e = {0};
    assert_int_equal(voxset_init(&h_new, vox, &e), 0);
    assert_int_equal(voxset_init(&h_ref, vox, &e), 0);
    assert_int_equal(voxset_init(&h_two, vox, &e), 0);
    prep_params p0, p2;
    params_defaults(&p0);
    p0.merge_overlap_px = 0;
    p2 = p0;
    p2.merge_overlap_px = 2;
    long kept0_view1 = 0;
    for (int t = 0; t < 3; t++) {
        rect_list k_new = {0}, k_ref = {0}, k_two = {0};
        merge_stats ms = {0}, m2 = {0};
        assert_int_equal(merge_view(&views[t], &in, &h_new, &p0, &k_new, &ms, &e), 0);
        reference_merge(&views[t], &in, &h_ref, p0.rect_min_area, &k_ref);
        assert_int_equal(k_new.n, k_ref.n);
        if (k_new.n) assert_memory_equal(k_new.r, k_ref.r, (size_t)k_new.n * sizeof *k_new.r);
        assert_int_equal((long)h_new.n, (long)h_ref.n);
        for (size_t s = 0; s < h_ref.cap; s++)
            if (h_ref.keys[s]) assert_true(voxset_find(&h_new, h_ref.keys[s]) >= 0);
        assert_int_equal(ms.px_overlap, 0);
        if (t == 1) {
            assert_true(ms.rects_split > 0); /* the case the overlap is for */
            kept0_view1 = ms.px_kept;
        }
        /* the same sequence with an overlap of 2 */
        assert_int_equal(merge_view(&views[t], &in, &h_two, &p2, &k_two, &m2, &e), 0);
        if (t == 0) assert_int_equal(m2.px_overlap, 0); /* nothing held yet */
        if (t == 1) {
            assert_true(m2.px_overlap > 0);
            assert_true(m2.px_kept > kept0_view1);
        }
        rect_list_free(&k_new);
        rect_list_free(&k_ref);
        rect_list_free(&k_two);
    }
    rect_list_free(&in);
    voxset_free(&h_new);
    voxset_free(&h_ref);
    voxset_free(&h_two);
}

/* The parameter: default 2, range 0..8 (one NAME VALUE line in a params file). */
static void test_overlap_param(void **st)
{
    (void)st;
    prep_params p;
    ldir_err e = {0};
    params_defaults(&p);
    assert_int_equal(p.merge_overlap_px, 2);
    const char *ok = "merge_overlap_px 0\n", *hi = "merge_overlap_px 9\n", *lo = "merge_overlap_px -1\n";
    assert_int_equal(params_parse_mem("o.params", ok, strlen(ok), &p, &e), 0);
    assert_int_equal(p.merge_overlap_px, 0);
    assert_int_equal(params_parse_mem("o.params", hi, strlen(hi), &p, &e), LDIR_ERANGE);
    assert_int_equal(params_parse_mem("o.params", lo, strlen(lo), &p, &e), LDIR_ERANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_index_put_find_grow),
        cmocka_unit_test(test_drop_and_keep_new_part),
        cmocka_unit_test(test_overlap_grows_k_pixels),
        cmocka_unit_test(test_overlap_stops_at_depth_jump_and_invalid),
        cmocka_unit_test(test_overlap_across_rectangles),
        cmocka_unit_test(test_overlap0_is_the_plain_merge),
        cmocka_unit_test(test_overlap_param),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
