/* ldi.c: LDI generation (thesis 3.4.2): warp every valid reference pixel into the LDI camera
 * (eq. 3.4), then sort, merge and cap the samples of each LDI pixel. A counting sort gives
 * contiguous per-pixel ranges without linked lists: one pass over the input pixels lands each one
 * (eq. 3.4), counts it in its LDI pixel and writes its sample (depth, colour, normal, where from
 * and to) in input order, so the writes stream; a prefix sum turns counts into offsets; a second
 * pass scatters only 8-byte keys (depth, sample index) into the pixels' ranges; a third sorts each
 * pixel's keys and merges, gathering the samples through them; the last gives a box to the samples
 * that keep one (ldi_foot_refine) and computes the colour gradients. Views whose every pixel faces
 * away (ldi_cone_back) are skipped whole. Every array lives in the ldi and is reused build after
 * build (grow only): a fresh allocation per build cost ~20% of render time in page faults
 * (docs/render.md). */
#include "render/ldi.h"

#include <math.h>
#include <stdatomic.h>
#include <string.h>

#include "core/alloc.h"

/* Below this many samples in a pixel, insertion sort beats qsort's call overhead. */
#define LDI_INSERTION_SORT_MAX 32
/* ldi_cone_back's safety margin, relative to the eye's distance from the ball: the bound must say
 * "back" by more than this, far above the rounding of the per-pixel test (~1e-15 relative). */
#define LDI_CONE_MARGIN 1e-9
/* Cones wider than this cosine (~87 deg) are not worth a bound: they almost never cull. */
#define LDI_CONE_COS_MIN 0.05
/* A ray within this cosine of parallel to a tangent plane does not meet it usefully (~89.4 deg). */
#define LDI_FOOT_RAY_COS_MIN 0.01

/* One not-yet-merged sample (AoS: the merge reads it as a unit), written by the landing pass in
 * input order (view, row, column), so the writes stream; the counting sort then moves only 8-byte
 * keys (ldi_key), and the merge gathers the samples of a pixel through them. Its footprint box is
 * not here: most samples end with the 1-pixel box whatever their source cell says
 * (ldi_foot_refine), so the box is computed from (view, pix) only for the samples that keep one. */
typedef struct ldi_raw { /* 44 bytes */
    float d, r, g, b;
    float nx, ny, nz;     /* unit world normal */
    int32_t view;         /* its input: view index and pixel j * w + i */
    uint32_t pix;
    uint32_t q;           /* the LDI pixel it landed in */
    float w;              /* its colour's weight in the merge (ldi_centre_weight) */
} ldi_raw;

/* The merge's colour weight of an input landing (ox, oy) LDI pixels from its pixel's centre
 * (ldi.h, "Merging"): (1 - r^2 / R2)^2, r^2 = ox^2 + oy^2, a smooth bump round the sample's ray. A
 * landing inside the pixel has r^2 <= 1/2 < R2, so every weight is positive (>= 1/36). R2 = 0.6
 * measured best of 0.25-1.0 on the mannequin orbit (0.5-0.7 within 0.01 dB), as good as a
 * Gaussian of sigma 0.3 px without the exp. */
#define LDI_MERGE_FILTER_R2 0.6
static inline float ldi_centre_weight(double ox, double oy)
{
    double t = 1.0 - (ox * ox + oy * oy) / LDI_MERGE_FILTER_R2;
    return (float)(t * t);
}

/* Per view, what the footprints need: the source camera and the source -> LDI rigid motion. */
typedef struct ldi_geo {
    const cam *src, *lc;
    m4 M;             /* source camera space -> LDI camera space */
    double slope_x, slope_y; /* allowed |depth step| / depth between horizontal / vertical neighbours */
    double ifx, ify;         /* 1 / the LDI camera's focal lengths */
    m4 Minv;                 /* LDI camera space -> source camera space (edge_cover only) */
} ldi_geo;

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
    ldir_free(L->cnt);
    ldir_free(L->span);
    ldir_free(L->raw);
    ldir_free(L->geo);
    ldir_free(L->mref);
    ldir_free(L->keys);
    ldir_free(L->colx);
    ldir_free(L->cg_buf);
    ldir_free(L->srcmap);
    ldir_free(L->seen);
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
static int ldi_view_rect(const ldi_view *v, int idx, int r[4], ldir_err *e)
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

/* Where input pixel (i, j) at depth d lands: eq. 3.4 with the homogeneous input (u d, v d, d, 1).
 * Returns the LDI pixel index, -1 outside the image, -2 behind the LDI camera; *dl = LDI depth. */
static long ldi_land(const m4 *T, const ldi *L, int i, int j, double d, double *dl, float *w)
{
    double u = i + 0.5, v = j + 0.5;
    double x = u * d, y = v * d;
    double hx = T->m[0][0] * x + T->m[0][1] * y + T->m[0][2] * d + T->m[0][3];
    double hy = T->m[1][0] * x + T->m[1][1] * y + T->m[1][2] * d + T->m[1][3];
    double hz = T->m[2][0] * x + T->m[2][1] * y + T->m[2][2] * d + T->m[2][3];
    *dl = hz;
    if (!(hz > 0)) return -2;
    /* one divide: within an ulp of hx / hz, which moves a landing only for a point within an ulp
     * of a pixel edge */
    const double iz = 1.0 / hz;
    double ul = hx * iz, vl = hy * iz;
    /* Half-open pixel [x, x+1): the comparisons also reject NaN and inf. */
    if (!(ul >= 0 && ul < L->w && vl >= 0 && vl < L->h)) return -1;
    long qx = (long)ul, qy = (long)vl;
    *w = ldi_centre_weight(ul - (double)qx - 0.5, vl - (double)qy - 0.5);
    return qy * L->w + qx;
}

/* Is input pixel p valid? Errors if it is marked valid but its depth is unusable. */
static inline int ldi_pixel_valid(const ldi_view *v, int idx, int i, int j, int *ok, ldir_err *e)
{
    size_t p = (size_t)j * (size_t)v->c->w + (size_t)i;
    double d = v->depth[p];
    int good = isfinite(d) && d > 0;
    if (v->valid) {
        if (v->valid[p] && !good)
            return err_set(e, LDIR_ERANGE, NULL, 0,
                           "ldi_build: view %d pixel (%d,%d) is marked valid but its depth %g is not a "
                           "positive finite number", idx, i, j, d);
        *ok = v->valid[p] != 0;
    } else {
        *ok = good;
    }
    return 0;
}

/* m4_mul_dir, m4_mul_point, v3_norm without the by-value matrix copy and the call (the fill pass
 * calls them ~10 times a sample); the same operations in the same order, so the same bits. */
static inline v3 ldi_mdir(const m4 *a, v3 d)
{
    return v3_make(a->m[0][0] * d.x + a->m[0][1] * d.y + a->m[0][2] * d.z,
                   a->m[1][0] * d.x + a->m[1][1] * d.y + a->m[1][2] * d.z,
                   a->m[2][0] * d.x + a->m[2][1] * d.y + a->m[2][2] * d.z);
}

static inline v3 ldi_mpoint(const m4 *a, v3 p)
{
    return v3_make(a->m[0][0] * p.x + a->m[0][1] * p.y + a->m[0][2] * p.z + a->m[0][3],
                   a->m[1][0] * p.x + a->m[1][1] * p.y + a->m[1][2] * p.z + a->m[1][3],
                   a->m[2][0] * p.x + a->m[2][1] * p.y + a->m[2][2] * p.z + a->m[2][3]);
}

static inline v3 ldi_norm(v3 a)
{
    double l = sqrt(v3_dot(a, a));
    return l > 0 ? v3_scale(a, 1.0 / l) : a;
}

/* Source-camera-space point of pixel position (u, v) at depth d. */
static v3 ldi_src_point(const cam *c, double u, double v, double d)
{
    return v3_make((u - c->cx) / c->fx * d, (v - c->cy) / c->fy * d, d);
}

/* Is pixel (i, j) of v a usable neighbour of a pixel at depth d (valid, and a depth step no steeper
 * than LDI_FOOT_MAX_SLANT_DEG)? *dn = its depth. */
static int ldi_neighbour(const ldi_view *v, int i, int j, double d, double slope, double *dn)
{
    if (i < 0 || j < 0 || i >= v->c->w || j >= v->c->h) return 0;
    size_t p = (size_t)j * (size_t)v->c->w + (size_t)i;
    double z = v->depth[p];
    if (v->valid && !v->valid[p]) return 0;
    if (!(isfinite(z) && z > 0)) return 0;
    if (!(fabs(z - d) <= slope * d)) return 0;
    *dn = z;
    return 1;
}

/* The source cell's edge vector along axis (di, dj) (one of (1,0), (0,1)) in source camera space,
 * for the normal: the forward neighbour's point minus P, else P minus the backward neighbour's, else
 * the step to the forward ray's meeting with the tangent plane of normal nc (camera space; zero
 * vector = none), else the same depth (the plane facing the camera).
 * For the footprint, *fs and *bs are the steps toward each side: to the forward neighbour's point
 * (P to it), and from the backward one's (it to P); where a neighbour is missing the surface ends
 * in this pixel, and the step is the next ray's at the same depth, so that half of it is the pixel's
 * own half-width. */
/* The cell's two half-steps along axis (di, dj) (ldi_cell_edge): *fs forward, *bs backward; *fwd,
 * *bwd: whether those neighbours exist. */
static inline void ldi_cell_sides(const ldi_view *v, int i, int j, int di, int dj, double d, double slope,
                                  v3 P, v3 *fs, v3 *bs, int *fwd, int *bwd)
{
    const cam *c = v->c;
    double dn, db;
    *fwd = ldi_neighbour(v, i + di, j + dj, d, slope, &dn);
    *bwd = ldi_neighbour(v, i - di, j - dj, d, slope, &db);
    *fs = v3_sub(ldi_src_point(c, i + di + 0.5, j + dj + 0.5, *fwd ? dn : d), P);
    *bs = v3_sub(P, ldi_src_point(c, i - di + 0.5, j - dj + 0.5, *bwd ? db : d));
}

static v3 ldi_cell_edge(const ldi_view *v, int i, int j, int di, int dj, double d, double slope, v3 P, v3 nc,
                        v3 *fs, v3 *bs)
{
    const cam *c = v->c;
    int fwd, bwd;
    ldi_cell_sides(v, i, j, di, dj, d, slope, P, fs, bs, &fwd, &bwd);
    if (fwd) return *fs;
    if (bwd) return *bs;
    v3 r = ldi_src_point(c, i + di + 0.5, j + dj + 0.5, 1.0); /* the ray at depth 1 */
    double nr = v3_dot(nc, r), np = v3_dot(nc, P);
    if (v3_dot(nc, nc) > 0 && fabs(nr) >= LDI_FOOT_RAY_COS_MIN * sqrt(v3_dot(r, r))) {
        double t = np / nr;
        if (t > 0 && isfinite(t)) return v3_sub(v3_scale(r, t), P);
    }
    return v3_sub(v3_scale(r, d), P);
}

/* Projection of an LDI-camera-space point to LDI pixel coordinates; 0 if not in front. */
static int ldi_cam_px(const cam *lc, v3 q, double *x, double *y)
{
    if (!(q.z > 0)) return 0;
    /* one divide, not two (this runs five times per footprint box): within an ulp of dividing,
     * far below the float the box side is stored in */
    const double iz = 1.0 / q.z;
    *x = lc->fx * q.x * iz + lc->cx;
    *y = lc->fy * q.y * iz + lc->cy;
    return 1;
}

/* fmin and fmax inline (glibc's are calls: ~5% of a build): NaN in one gives the other. On a tie
 * either may be returned; every use below subtracts the result from a nonzero number or compares
 * it, so the sign of a zero cannot matter. */
static inline double ldi_fmin(double a, double b) { return b < a || a != a ? b : a; }
static inline double ldi_fmax(double a, double b) { return b > a || a != a ? b : a; }

static double ldi_clampd(double x, double lim)
{
    if (!(x <= lim)) return x != x ? 0 : lim; /* NaN -> 0 */
    if (!(x >= -lim)) return -lim;
    return x;
}

/* One side of a footprint box, measured from the LDI pixel centre: at least the LDI cell's half
 * (the point warp's pixel; lo < 1/2: down to lo, a side toward a farther surface at an occlusion
 * edge, ldi.h), at most LDI_FOOT_MAX_HALF. NaN -> 1/2. A side within
 * LDI_FOOT_SIDE_SNAP of the half is the half: the surface data's float storage (ldi.h) moves an
 * exact half pixel (a frontal cell in its own camera) by ~1e-7, which must not turn the LDI pixel
 * into a box a hair larger (the kernels' 1-pixel fast paths test for exactly 1/2). */
#define LDI_FOOT_SIDE_SNAP 1e-4
static float ldi_side(double x, double lo)
{
    if (x != x) return 0.5f;
    if (lo < 0.5 && x < 0.5 - LDI_FOOT_SIDE_SNAP) return (float)(x > lo ? x : lo); /* an occlusion edge */
    if (!(x > 0.5 + LDI_FOOT_SIDE_SNAP)) return 0.5f;
    return (float)ldi_fmin(x, LDI_FOOT_MAX_HALF);
}

/* What ldi_surface_src computes, in double: the point, the sample's world normal nw (the view's
 * normal where given, else the cell's, from its edges) and the corners. */
typedef struct ldi_src_full {
    v3 P, nw;
    v3 q[4];
} ldi_src_full;

/* The LDI-independent half of input pixel (i, j)'s normal and footprint at depth d (ldi.h,
 * "Per-sample surface data"; ldi_src_surface): its point, the cell's edges toward its source
 * neighbours, the normal from them, and the cell's corners. slope_x, slope_y: LDI_FOOT_MAX_SLANT_DEG
 * per source pixel (ldi_geo). */
static void ldi_surface_src(const ldi_view *v, int i, int j, double d, double slope_x, double slope_y,
                            ldi_src_full *o)
{
    const cam *c = v->c;
    size_t p = (size_t)j * (size_t)c->w + (size_t)i;
    v3 P = ldi_src_point(c, i + 0.5, j + 0.5, d);
    v3 nw = v3_make(0, 0, 0), nc = nw;
    if (v->normal) {
        nw = ldi_norm(v3_make(v->normal[3 * p], v->normal[3 * p + 1], v->normal[3 * p + 2]));
        if (!(v3_dot(nw, nw) > 0)) nw = v3_make(0, 0, 0); /* also NaN */
        nc = ldi_mdir(&c->w2c, nw);
    }
    v3 af, ab, bf, bb;
    v3 a = ldi_cell_edge(v, i, j, 1, 0, d, slope_x, P, nc, &af, &ab);
    v3 b = ldi_cell_edge(v, i, j, 0, 1, d, slope_y, P, nc, &bf, &bb);
    v3 N = ldi_norm(v3_cross(a, b));
    if (!(v3_dot(N, N) > 0)) N = v3_scale(ldi_norm(P), -1.0);
    if (v3_dot(N, P) > 0) N = v3_scale(N, -1.0); /* face the source camera */
    if (!(v3_dot(nw, nw) > 0)) nw = ldi_mdir(&c->c2w, N);
    o->nw = nw;
    o->P = P;
    /* The cell: P plus half a step toward each neighbour that exists, or half the pixel where the
     * surface ends (ldi_cell_edge), along both source axes: a quadrilateral with the corners
     * P +- af|ab / 2 +- bf|bb / 2. */
    for (int sa = 0; sa < 2; sa++)
        for (int sb = 0; sb < 2; sb++)
            o->q[2 * sa + sb] = v3_add(v3_scale(sa ? af : ab, sa ? 0.5 : -0.5), v3_scale(sb ? bf : bb, sb ? 0.5 : -0.5));
}

/* The disparity gradient per LDI pixel of the plane through LDI-camera-space point PL with normal
 * NL (ldi.h, "Per-sample surface data"; ifx, ify: 1 / the LDI camera's focal lengths): the plane
 * NL . X = NL . PL with X = depth K^-1 (x, y, 1) makes disparity affine in (x, y). Clamped to
 * LDI_FOOT_MAX_DGRAD / PL.z; 0 when PL is not in front. */
static void ldi_plane_grad(double ifx, double ify, v3 PL, v3 NL, double *gxo, double *gyo)
{
    *gxo = *gyo = 0;
    if (!(PL.z > 0)) return; /* as ldi_cam_px: no projection, no plane */
    double cpl = v3_dot(NL, PL), ic = 1.0 / cpl; /* one divide for both (within an ulp each) */
    double gx = NL.x * ic * ifx, gy = NL.y * ic * ify;
    /* the bound, |g| <= LDI_FOOT_MAX_DGRAD / PL.z, tested without dividing; rarely reached */
    if (!(fabs(gx) * PL.z <= LDI_FOOT_MAX_DGRAD) || !(fabs(gy) * PL.z <= LDI_FOOT_MAX_DGRAD)) {
        double lim = LDI_FOOT_MAX_DGRAD / PL.z;
        gx = ldi_clampd(gx, lim);
        gy = ldi_clampd(gy, lim);
    }
    *gxo = gx;
    *gyo = gy;
}

/* The LDI half, part 2 (only for samples that keep a box, ldi_foot_refine): the box sides
 * side[0..3] = (xlo, xhi, ylo, yhi) of pixel S landed in LDI pixel (qx, qy). */
static void ldi_surface_box(const ldi_geo *G, const ldi_src_surface *S, int qx, int qy, double lo, float side[4])
{
    v3 P = v3_make(S->P[0], S->P[1], S->P[2]);
    v3 PL = ldi_mpoint(&G->M, P);
    double x0, y0;
    side[0] = side[1] = side[2] = side[3] = 0.5f;
    if (!ldi_cam_px(G->lc, PL, &x0, &y0)) return;
    /* The cell's LDI bounding box is the footprint, measured from the centre of the LDI pixel the
     * sample is stored on (qx + 1/2, qy + 1/2) but placed around the point's exact projection:
     * boxes placed so contain their cells, so they cover the surface wherever its cells tile it,
     * with no rounding to whole pixels, and a sample at a silhouette ends where its pixel does
     * (docs/render.md, "Crack-free reconstruction"). */
    double xmin = x0, xmax = x0, ymin = y0, ymax = y0;
    int ok = 1;
    for (int k = 0; k < 4 && ok; k++) {
        v3 q = v3_make(S->q[k][0], S->q[k][1], S->q[k][2]);
        double xc = x0, yc = y0;
        ok = ldi_cam_px(G->lc, v3_add(PL, ldi_mdir(&G->M, q)), &xc, &yc);
        xmin = ldi_fmin(xmin, xc);
        xmax = ldi_fmax(xmax, xc);
        ymin = ldi_fmin(ymin, yc);
        ymax = ldi_fmax(ymax, yc);
    }
    if (ok) {
        double cx = qx + 0.5, cy = qy + 0.5;
        side[0] = ldi_side(cx - xmin, lo);
        side[1] = ldi_side(xmax - cx, lo);
        side[2] = ldi_side(cy - ymin, lo);
        side[3] = ldi_side(ymax - cy, lo);
    }
}

/* A raw sample's sort key: its depth's bits above its index in raw. A positive float's bits order
 * like its value (every landed depth is > 0 and finite, ldi_land), so one integer compare orders
 * keys by (depth, input index). Sorting these 8-byte keys instead of the 44-byte samples moves a
 * fifth of the bytes; the order is the one a stable sort of the samples by (d, r, g, b, w) gives
 * (equal depths are ordered by colour afterwards, ldi_key_cmp3), so the merged sums are the
 * same. */
typedef uint64_t ldi_key;

static inline ldi_key ldi_key_make(float d, uint32_t i)
{
    uint32_t b;
    memcpy(&b, &d, sizeof b);
    return (uint64_t)b << 32 | i;
}

static inline uint32_t ldi_key_i(ldi_key k) { return (uint32_t)k; }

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
 * compares (insertion sort up to LDI_INSERTION_SORT_MAX keys, heap sort above: no call per
 * compare, as qsort had, which was 7 % of a build), then each run of equal depths (rare) again by
 * colour and input index. */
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

/* Where a shared image's bits start in L->seen (ldi.h, "Shared pixels"), valid in the build whose
 * L->src_stamp it carries. */
typedef struct ldi_src_slot {
    uint64_t stamp;
    size_t base; /* first word */
    int w, h;
} ldi_src_slot;

/* One bitmap per distinct src_id of the views, cleared: their slots in L->srcmap. Views of one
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
    const size_t cap0 = L->cap_srcmap;
    if (ldi_grow(&L->srcmap, &L->cap_srcmap, (size_t)top + 1, sizeof(ldi_src_slot)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %u source images", top);
    ldi_src_slot *map = L->srcmap;
    /* fresh memory (the first build, or a grown map: ldi_grow does not keep the contents) holds
     * no stamp: clear it, so that no slot matches a build's stamp by chance */
    if (L->src_stamp == 0 || L->cap_srcmap != cap0) memset(map, 0, L->cap_srcmap * sizeof *map);
    const uint64_t stamp = ++L->src_stamp;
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
    if (ldi_grow((void **)&L->seen, &L->cap_seen, words, sizeof(uint64_t)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu shared-pixel words", words);
    memset(L->seen, 0, words * sizeof(uint64_t));
    return 0;
}

/* The back-face test of ldi.h in source camera space: E is the eye there, R the world -> camera
 * rotation. n . (E - P) < 0 with P = d K^-1 (u, v, 1); a zero or non-finite normal never culls. */
static int ldi_is_back(const ldi_view *v, const m4 *R, v3 E, double rx, double ry, size_t p, double d)
{
    const float *nw = v->normal + 3 * p;
    v3 n = ldi_mdir(R, v3_make(nw[0], nw[1], nw[2]));
    v3 P = v3_make(rx * d, ry * d, d); /* rx = (i + 1/2 - cx) / fx, ry likewise: the ray at depth 1 */
    return v3_dot(n, v3_sub(E, P)) < 0; /* NaN compares false: kept */
}

/* Valid pixel (i, j) of v for the cone: its camera-space point, as the cull computes it, and its
 * normal in camera space (not unit; zero without normals). */
static void ldi_cone_pixel(const ldi_view *v, int i, int j, v3 *P, v3 *n)
{
    const cam *c = v->c;
    size_t p = (size_t)j * (size_t)c->w + (size_t)i;
    double d = v->depth[p];
    *P = v3_make((i + 0.5 - c->cx) / c->fx * d, (j + 0.5 - c->cy) / c->fy * d, d);
    *n = v3_make(0, 0, 0);
    if (v->normal) {
        const float *nw = v->normal + 3 * p;
        *n = ldi_mdir(&c->w2c, v3_make(nw[0], nw[1], nw[2]));
    }
}

int ldi_cone_compute(const ldi_view *v, ldi_cone *k, ldir_err *e)
{
    if (!v || !k) return err_set(e, LDIR_EUSAGE, NULL, 0, "ldi_cone_compute: NULL view or cone");
    int r[4] = {0, 0, 0, 0}, rc = ldi_view_rect(v, 0, r, e);
    if (rc) return rc;
    memset(k, 0, sizeof *k);
    v3 sa = v3_make(0, 0, 0), sp = sa, P, n;
    int usable = v->normal != NULL;
    /* pass 1: count, validate, sum the unit normals and points */
    for (int j = r[1]; j < r[3]; j++)
        for (int i = r[0]; i < r[2]; i++) {
            int ok = 0;
            if ((rc = ldi_pixel_valid(v, 0, i, j, &ok, e))) return rc;
            if (!ok) continue;
            ldi_cone_pixel(v, i, j, &P, &n);
            k->nvalid++;
            sp = v3_add(sp, P);
            if (!usable) continue;
            double l = sqrt(v3_dot(n, n));
            if (!(l > 0) || !isfinite(l)) usable = 0; /* the cull keeps such a pixel */
            else sa = v3_add(sa, v3_scale(n, 1.0 / l));
        }
    if (!k->nvalid) return 0;
    double la = sqrt(v3_dot(sa, sa));
    if (!usable || !(la > 0)) return 0;
    v3 a = v3_scale(sa, 1.0 / la), ctr = v3_scale(sp, 1.0 / (double)k->nvalid);
    double cmin = 1.0, r2 = 0.0;
    /* pass 2: the cone's half-angle and the ball's radius (pass 1 validated every pixel) */
    for (int j = r[1]; j < r[3]; j++)
        for (int i = r[0]; i < r[2]; i++) {
            int ok = 0;
            if ((rc = ldi_pixel_valid(v, 0, i, j, &ok, e))) return rc;
            if (!ok) continue;
            ldi_cone_pixel(v, i, j, &P, &n);
            v3 q = v3_sub(P, ctr);
            double qq = v3_dot(q, q);
            if (qq > r2) r2 = qq;
            double cs = v3_dot(n, a) / sqrt(v3_dot(n, n));
            if (cs < cmin) cmin = cs;
        }
    if (!(cmin > LDI_CONE_COS_MIN)) return 0;
    k->c[0] = ctr.x;
    k->c[1] = ctr.y;
    k->c[2] = ctr.z;
    k->r = sqrt(r2) * (1.0 + LDI_CONE_MARGIN); /* the sum's rounding: every point strictly inside */
    k->a[0] = a.x;
    k->a[1] = a.y;
    k->a[2] = a.z;
    /* loosened by the margin: every normal strictly inside */
    k->cos_t = cmin - LDI_CONE_MARGIN;
    k->sin_t = sqrt(1.0 - k->cos_t * k->cos_t);
    k->usable = 1;
    return 0;
}

/* The eye against cone k (camera vc): *l = |D|, D = E - c the eye from the ball's centre in the
 * view's camera space, *cphi = cos of the angle between D and the cone's axis. 0 when there is no
 * bound: unusable, the eye inside the ball, or not finite. Both bounds below: with unit normals
 * (the test's sign does not depend on a normal's length), n . (E - P) = n . D + n . (c - P), the
 * second term within +-r, and n . D between |D| cos(phi + theta) and |D| cos(max(0, phi - theta))
 * (phi the angle between a and D, theta the cone's half-angle). */
static int ldi_cone_eye(const ldi_cone *k, const cam *vc, const double eye[3], double *l, double *cphi)
{
    if (!k || !vc || !eye || !k->usable) return 0;
    v3 E = ldi_mpoint(&vc->w2c, v3_make(eye[0], eye[1], eye[2]));
    v3 D = v3_sub(E, v3_make(k->c[0], k->c[1], k->c[2]));
    *l = sqrt(v3_dot(D, D));
    if (!(*l > k->r) || !isfinite(*l)) return 0; /* the eye inside the ball (or NaN): no bound */
    double c = v3_dot(D, v3_make(k->a[0], k->a[1], k->a[2])) / *l;
    *cphi = c > 1.0 ? 1.0 : c < -1.0 ? -1.0 : c;
    return 1;
}

int ldi_cone_back(const ldi_cone *k, const cam *vc, const double eye[3])
{
    double l, cphi;
    if (!ldi_cone_eye(k, vc, eye, &l, &cphi)) return 0;
    /* phi <= theta: some normal may point at the eye */
    if (!(cphi < k->cos_t)) return 0;
    double sphi = sqrt(1.0 - cphi * cphi);
    double cdiff = cphi * k->cos_t + sphi * k->sin_t; /* cos(phi - theta), phi - theta in (0, pi] */
    /* all back: n . (E - P) <= l cos(phi - theta) + r below zero by the margin */
    return l * cdiff + k->r < -LDI_CONE_MARGIN * (l + k->r);
}

int ldi_cone_front(const ldi_cone *k, const cam *vc, const double eye[3])
{
    double l, cphi;
    if (!ldi_cone_eye(k, vc, eye, &l, &cphi)) return 0;
    if (!(cphi > -k->cos_t)) return 0; /* phi + theta >= pi: some normal may point away */
    double sphi = sqrt(1.0 - cphi * cphi);
    double csum = cphi * k->cos_t - sphi * k->sin_t; /* cos(phi + theta), phi + theta in [0, pi) */
    /* all front: n . (E - P) >= l cos(phi + theta) - r above zero by the margin */
    return l * csum - k->r > LDI_CONE_MARGIN * (l + k->r);
}

/* Eq. 3.4's T = C_L C_i^-1 for the LDI camera lc and view camera c, each C = K4 w2c with
 * K4 = [[fx, 0, cx, 0], [0, fy, cy, 0], [0, 0, 1, 0], [0, 0, 0, 1]] (cam_proj_matrix): C_i^-1 =
 * c2w K4^-1, so T = K4_L M K4_i^-1 with M = w2c_L c2w_i, the source -> LDI rigid motion the
 * footprints use anyway (ldi_geo.M). Written out, a row and a column operation instead of a
 * general 4x4 inverse and two products per view: the per-view setup of ~1300 patches was ~3 % of
 * a frame. c's focal lengths are nonzero (checked by the caller). */
static void ldi_warp_matrix(const cam *lc, const cam *c, const m4 *M, m4 *T)
{
    m4 A; /* K4_L M */
    for (int j = 0; j < 4; j++) {
        A.m[0][j] = lc->fx * M->m[0][j] + lc->cx * M->m[2][j];
        A.m[1][j] = lc->fy * M->m[1][j] + lc->cy * M->m[2][j];
        A.m[2][j] = M->m[2][j];
        A.m[3][j] = M->m[3][j];
    }
    const double ifx = 1.0 / c->fx, ify = 1.0 / c->fy;
    for (int i = 0; i < 4; i++) { /* A K4_i^-1 */
        T->m[i][0] = A.m[i][0] * ifx;
        T->m[i][1] = A.m[i][1] * ify;
        T->m[i][2] = A.m[i][2] - A.m[i][0] * c->cx * ifx - A.m[i][1] * c->cy * ify;
        T->m[i][3] = A.m[i][3];
    }
}

/* The stored (float) form of f (ldi.h: the bound of the rounding). */
static void ldi_surface_store(const ldi_src_full *f, ldi_src_surface *o)
{
    o->P[0] = (float)f->P.x;
    o->P[1] = (float)f->P.y;
    o->P[2] = (float)f->P.z;
    for (int k = 0; k < 4; k++) {
        o->q[k][0] = (float)f->q[k].x;
        o->q[k][1] = (float)f->q[k].y;
        o->q[k][2] = (float)f->q[k].z;
    }
    o->pad = 0;
}

/* Pixel p's full surface data, computed (slopes: G's). */
static void ldi_surf_full(const ldi_view *v, const ldi_geo *G, size_t p, ldi_src_full *o)
{
    int i = (int)(p % (size_t)v->c->w), j = (int)(p / (size_t)v->c->w);
    ldi_surface_src(v, i, j, v->depth[p], G->slope_x, G->slope_y, o);
}

/* Pixel p's ldi_src_surface alone, as ldi_surface_src then ldi_surface_store give it, bit for bit:
 * the point and the corners need the neighbours and none of the normal work (slopes: G's). */
static void ldi_surf_cell(const ldi_view *v, const ldi_geo *G, size_t p, ldi_src_surface *o)
{
    int i = (int)(p % (size_t)v->c->w), j = (int)(p / (size_t)v->c->w);
    double d = v->depth[p];
    v3 P = ldi_src_point(v->c, i + 0.5, j + 0.5, d);
    v3 af, ab, bf, bb;
    int f0, b0, f1, b1;
    ldi_cell_sides(v, i, j, 1, 0, d, G->slope_x, P, &af, &ab, &f0, &b0);
    ldi_cell_sides(v, i, j, 0, 1, d, G->slope_y, P, &bf, &bb, &f1, &b1);
    ldi_src_full f = {.P = P};
    for (int sa = 0; sa < 2; sa++) /* as ldi_surface_src */
        for (int sb = 0; sb < 2; sb++)
            f.q[2 * sa + sb] = v3_add(v3_scale(sa ? af : ab, sa ? 0.5 : -0.5), v3_scale(sb ? bf : bb, sb ? 0.5 : -0.5));
    ldi_surface_store(&f, o);
}

/* Pixel p's LDI-independent surface data: the view's cached entry, else computed into *tmp (the
 * same float values either way). */
static inline const ldi_src_surface *ldi_surf_of(const ldi_view *v, const ldi_geo *G, size_t p,
                                                 ldi_src_surface *tmp)
{
    if (v->surf) return &v->surf[p];
    ldi_surf_cell(v, G, p, tmp);
    return tmp;
}

/* Landing pass (eq. 3.4) over every valid input pixel: counts per LDI pixel in L->cnt, one raw
 * sample per landed pixel in input order (*nin of them: depth, colour, normal, where from and to),
 * geo[view] for every view not dropped whole, drop statistics. Validation happens here, once. The
 * normal is the view's own, made unit as ldi_surface_src makes it, read from the 12-byte normal
 * array; only where there is none the cell's normal is computed on the spot. */
static int ldi_land_all(ldi *L, const cam *lcam, const ldi_view *views, int n, const ldi_opts *o,
                        size_t *nin, ldir_err *e)
{
    ldi_raw *raw = L->raw;
    ldi_geo *geo = L->geo;
    uint32_t *cnt = L->cnt;
    const double slant = tan(LDI_FOOT_MAX_SLANT_DEG * LDIR_PI / 180.0);
    size_t m = 0;
    for (int vi = 0; vi < n; vi++) {
        const ldi_view *v = &views[vi];
        int r[4] = {0, 0, 0, 0}, rc = ldi_view_rect(v, vi, r, e);
        if (rc) return rc;
        if (!(v->c->fx != 0 && v->c->fy != 0 && isfinite(1.0 / v->c->fx) && isfinite(1.0 / v->c->fy)))
            return err_set(e, LDIR_EDEGENERATE, NULL, 0, "ldi_build: view %d: singular camera", vi);
        int cull = o && o->cull_back && v->normal;
        if (cull && v->cone && ldi_cone_back(v->cone, v->c, o->eye)) { /* the whole view faces away */
            L->stats.in_valid += v->cone->nvalid;
            L->stats.dropped_back += v->cone->nvalid;
            continue;
        }
        /* the whole view faces the eye: the per-pixel test would keep every pixel */
        if (cull && v->cone && ldi_cone_front(v->cone, v->c, o->eye)) cull = 0;
        geo[vi] = (ldi_geo){.src = v->c, .lc = lcam, .M = m4_mul(lcam->w2c, v->c->c2w),
                            .slope_x = slant / v->c->fx, .slope_y = slant / v->c->fy,
                            .ifx = 1.0 / lcam->fx, .ify = 1.0 / lcam->fy};
        if (o && o->edge_cover) geo[vi].Minv = m4_mul(v->c->w2c, lcam->c2w);
        const ldi_geo *G = &geo[vi];
        /* shared pixels (ldi.h): this view's bits, and the offset of its rows in them */
        uint64_t *seen = NULL;
        size_t sw = 0, s0 = 0;
        if (v->src_id) {
            const ldi_src_slot *sl = &((const ldi_src_slot *)L->srcmap)[v->src_id];
            seen = L->seen + sl->base;
            sw = (size_t)sl->w;
            s0 = (size_t)v->src_y0 * sw + (size_t)v->src_x0;
        }
        m4 T;
        ldi_warp_matrix(lcam, v->c, &G->M, &T);
        const v3 E = ldi_mpoint(&v->c->w2c, v3_make(o ? o->eye[0] : 0, o ? o->eye[1] : 0,
                                                    o ? o->eye[2] : 0));
        /* the cull's rays per column and row, so no pixel divides (the same doubles as dividing
         * per pixel) */
        double *rx = L->colx - r[0];
        for (int i = r[0]; cull && i < r[2]; i++) rx[i] = (i + 0.5 - v->c->cx) / v->c->fx;
        for (int j = r[1]; j < r[3]; j++) {
            const double ry = (j + 0.5 - v->c->cy) / v->c->fy;
            for (int i = r[0]; i < r[2]; i++) {
                int ok = 0;
                if ((rc = ldi_pixel_valid(v, vi, i, j, &ok, e))) return rc;
                if (!ok) continue;
                size_t p = (size_t)j * (size_t)v->c->w + (size_t)i;
                L->stats.in_valid++;
                if (seen) {
                    const size_t b = s0 + (size_t)j * sw + (size_t)i;
                    const uint64_t bit = (uint64_t)1 << (b & 63);
                    if (seen[b >> 6] & bit) {
                        L->stats.dropped_dup++;
                        continue;
                    }
                    seen[b >> 6] |= bit;
                }
                if (cull && ldi_is_back(v, &v->c->w2c, E, rx[i], ry, p, v->depth[p])) {
                    L->stats.dropped_back++;
                    continue;
                }
                double dl;
                float wc = 0;
                long q = ldi_land(&T, L, i, j, v->depth[p], &dl, &wc);
                if (q == -1) L->stats.dropped_outside++;
                if (q == -2) L->stats.dropped_behind++;
                if (q < 0) continue;
                if (cnt[q] == UINT32_MAX - 1)
                    return err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: too many samples");
                cnt[q]++;
                ldi_raw *sm = &raw[m++];
                sm->d = (float)dl;
                sm->r = v->rgb[3 * p];
                sm->g = v->rgb[3 * p + 1];
                sm->b = v->rgb[3 * p + 2];
                v3 nw = v3_make(0, 0, 0);
                if (v->normal) nw = ldi_norm(v3_make(v->normal[3 * p], v->normal[3 * p + 1], v->normal[3 * p + 2]));
                if (v3_dot(nw, nw) > 0) {
                    sm->nx = (float)nw.x;
                    sm->ny = (float)nw.y;
                    sm->nz = (float)nw.z;
                } else { /* no normal given: the cell's (rare in adaptive data, every pixel in sparse) */
                    ldi_src_full f;
                    ldi_surf_full(v, G, p, &f);
                    sm->nx = (float)f.nw.x;
                    sm->ny = (float)f.nw.y;
                    sm->nz = (float)f.nw.z;
                }
                sm->view = vi;
                sm->pix = (uint32_t)p;
                sm->q = (uint32_t)q;
                sm->w = wc;
            }
        }
    }
    *nin = m;
    return 0;
}

/* Scatter pass (the counting sort's second half): each raw sample's key into its pixel's range;
 * cnt[q] holds q's start on entry and its end on exit. */
static void ldi_scatter(ldi *L, size_t nin)
{
    const ldi_raw *raw = L->raw;
    uint32_t *cnt = L->cnt;
    ldi_key *keys = L->keys;
    for (size_t t = 0; t < nin; t++) {
        uint32_t slot = cnt[raw[t].q]++;
        keys[slot] = ldi_key_make(raw[t].d, (uint32_t)t);
    }
}

int ldi_src_surface_compute(const ldi_view *v, ldi_src_surface *out, ldir_err *e)
{
    if (!v || !out || !v->c || !v->depth)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "ldi_src_surface_compute: NULL view, camera, depth or output");
    const cam *c = v->c;
    if (c->w <= 0 || c->h <= 0 || c->w > CAM_MAX_RES || c->h > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, NULL, 0, "ldi_src_surface_compute: resolution %dx%d out of range",
                       c->w, c->h);
    /* the slopes exactly as ldi_land_all's ldi_geo has them */
    double slant = tan(LDI_FOOT_MAX_SLANT_DEG * LDIR_PI / 180.0);
    double slope_x = slant / c->fx, slope_y = slant / c->fy;
    for (int j = 0; j < c->h; j++)
        for (int i = 0; i < c->w; i++) {
            size_t p = (size_t)j * (size_t)c->w + (size_t)i;
            int ok = 0, rc = ldi_pixel_valid(v, 0, i, j, &ok, e);
            if (rc) return rc;
            if (ok) {
                ldi_src_full f;
                ldi_surface_src(v, i, j, v->depth[p], slope_x, slope_y, &f);
                ldi_surface_store(&f, &out[p]);
            } else {
                memset(&out[p], 0, sizeof out[p]);
            }
        }
    return 0;
}

/* Does raw sample r, stored in LDI pixel (qx, qy), cover that pixel's centre (ldi.h, "Occlusion
 * edges")? The centre ray meets r's tangent plane (through its point with its normal: disparity
 * affine in the LDI image about its exact landing) at depth dc; the point there must lie inside
 * r's own source pixel. */
static int ldi_covers_centre(const ldi *L, const ldi_view *views, const ldi_raw *r, int qx, int qy)
{
    const ldi_view *v = &views[r->view];
    const ldi_geo *G = &((const ldi_geo *)L->geo)[r->view];
    const cam *lc = G->lc, *c = v->c;
    /* only the point of its surface data (ldi_src_surface.P, in float as stored there): the whole
     * of it, neighbours and corners, was a quarter of the merge at 1280x720 */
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
    double dc = 1.0 / dd;
    if (!(fabs(dc - PL.z) <= LDI_EDGE_DEPTH_REL * PL.z)) return 0; /* grazing: no good estimate */
    v3 Q = v3_make((ccx - lc->cx) * G->ifx * dc, (ccy - lc->cy) * G->ify * dc, dc);
    v3 Ps = ldi_mpoint(&G->Minv, Q);
    if (!(Ps.z > 0)) return 0;
    double us = c->fx * Ps.x / Ps.z + c->cx, vs = c->fy * Ps.y / Ps.z + c->cy;
    double i = (double)(r->pix % (uint32_t)c->w) + 0.5, j = (double)(r->pix / (uint32_t)c->w) + 0.5;
    return fabs(us - i) <= LDI_EDGE_CELL_HALF && fabs(vs - j) <= LDI_EDGE_CELL_HALF;
}

/* Does one of the raw samples ks[a .. b - 1] of LDI pixel (qx, qy) cover its centre? */
static int ldi_any_covers(const ldi *L, const ldi_view *views, const ldi_key *ks, size_t a, size_t b, int qx, int qy)
{
    const ldi_raw *raw = L->raw;
    for (size_t t = a; t < b; t++)
        if (ldi_covers_centre(L, views, &raw[ldi_key_i(ks[t])], qx, qy)) return 1;
    return 0;
}

/* Sort, merge (3.4.2 pixels c and d) and cap the k raw samples of LDI pixel (qx, qy); append the
 * layers to L at L->n. views: non-NULL for edge_cover (ldi.h, "Occlusion edges"). */
static void ldi_merge_pixel(ldi *L, ldi_key *ks, size_t k, double merge_rel, int max_layers,
                            const ldi_view *views, int qx, int qy)
{
    const ldi_raw *raw = L->raw;
    const double ifx = 1.0 / L->c.fx, ify = 1.0 / L->c.fy;
    ldi_sort(ks, k, raw);
#define s(t) raw[ldi_key_i(ks[t])]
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
        /* occlusion edges: a layer in front that does not cover the centre yields to one behind
         * that does (only where there is a layer behind: j < k) */
        if (views && j < k && !ldi_any_covers(L, views, ks, i, j, qx, qy) &&
            ldi_any_covers(L, views, ks, j, k, qx, qy)) {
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
         * ray at its depth) with its normal, once per layer instead of once per input (the
         * inputs' surface data was a fifth of a build in cache misses) */
        double gx, gy;
        v3 PL = v3_make((qx + 0.5 - L->c.cx) * ifx * d, (qy + 0.5 - L->c.cy) * ify * d, d);
        ldi_plane_grad(ifx, ify, PL, ldi_mdir(&L->c.w2c, v3_make(L->nrm[3 * o], L->nrm[3 * o + 1], L->nrm[3 * o + 2])),
                       &gx, &gy);
        fo[2] = (float)gx;
        fo[3] = (float)gy;
        fo[4] = fo[5] = 0.0f;
        L->mref[2 * o] = (uint32_t)(ks + i - (ldi_key *)L->keys); /* its inputs (keys), for the box */
        L->mref[2 * o + 1] = (uint32_t)(j - i);
        layers++;
        i = j;
    }
#undef s
    if (layers > 0) L->stats.pixels_used++;
    if (layers > L->stats.max_layers_seen) L->stats.max_layers_seen = layers;
}

/* The nearest layer of LDI pixel (x, y) on the surface of a sample at depth d, within the slope
 * allowed between neighbours: its index, or LDI_NO_NEIGHBOUR (also outside the image). */
#define LDI_NO_NEIGHBOUR UINT32_MAX
static uint32_t ldi_neighbour_at(const ldi *L, int x, int y, double d, double slope)
{
    if (x < 0 || y < 0 || x >= L->w || y >= L->h) return LDI_NO_NEIGHBOUR;
    size_t p = (size_t)y * (size_t)L->w + (size_t)x;
    for (uint32_t k = L->off[p]; k < L->off[p + 1]; k++)
        if (fabs(L->depth[k] - d) <= slope * d) return k;
    return LDI_NO_NEIGHBOUR;
}

/* Occlusion edges (ldi.h): neighbour layer n of sample k (k in LDI pixel p) on k's surface, unless
 * another layer of p lies nearer n's depth than k does (n's surface goes on in p, behind or before
 * k: the depth step between k and n is an occlusion edge, however gentle); LDI_NO_NEIGHBOUR then. */
static uint32_t ldi_own_surface(const ldi *L, size_t p, uint32_t k, uint32_t n)
{
    if (n == LDI_NO_NEIGHBOUR) return n;
    double dn = L->depth[n], dk = fabs(L->depth[k] - dn);
    for (uint32_t t = L->off[p]; t < L->off[p + 1]; t++)
        if (t != k && fabs(L->depth[t] - dn) < dk) return LDI_NO_NEIGHBOUR;
    return n;
}

/* 1 when LDI pixel (x, y) holds layers and all of them lie behind depth d. */
static int ldi_only_farther(const ldi *L, int x, int y, double d)
{
    if (x < 0 || y < 0 || x >= L->w || y >= L->h) return 0;
    size_t p = (size_t)y * (size_t)L->w + (size_t)x;
    return L->off[p] < L->off[p + 1] && L->depth[L->off[p]] > d;
}

/* Colour differences of sample k along one axis from its neighbours a (before) and b (after) on
 * its surface (ldi.h, "Colour gradients"): g[0..2] forward (b - k), g[3..5] backward (k - a), 0
 * where that neighbour is missing. */
static void ldi_cgrad_axis(const ldi *L, uint32_t k, uint32_t a, uint32_t b, float *g)
{
    const float *c = L->rgb + 3 * (size_t)k;
    const float *ca = a != LDI_NO_NEIGHBOUR ? L->rgb + 3 * (size_t)a : NULL;
    const float *cb = b != LDI_NO_NEIGHBOUR ? L->rgb + 3 * (size_t)b : NULL;
    for (int ch = 0; ch < 3; ch++) {
        float fw = cb ? cb[ch] - c[ch] : 0.0f;
        float bw = ca ? c[ch] - ca[ch] : 0.0f;
        g[ch] = fw;
        g[3 + ch] = bw;
    }
}

/* A sample whose LDI neighbours on both sides along an axis hold its surface is in a densely
 * sampled region: its LDI cell (half-extent 1/2) tiles with theirs, whatever its source cell says.
 * Only samples next to an empty LDI pixel (a crack in the LDI, or the surface's edge) keep the
 * larger extent that bridges the crack. This keeps most samples on the 1-pixel fast path, and it
 * is why the boxes are computed here and only for those samples (ldi_surface_box; the 4 corner
 * projections were ~40 % of a build when every input paid for them). A kept box is the mean of the
 * boxes of its first LDI_BOX_INPUTS inputs in merged (depth) order. Footprint sides are averaged
 * like the point they belong to: the union (max) is the safe bound for coverage but puts a merged
 * silhouette at its outermost input; measured on the mannequin orbit (docs/render.md) the mean
 * gives +0.2 dB and fewer wrong-surface pixels for 0.013 % more holes. With edges (edge_cover,
 * ldi.h "Occlusion edges") a neighbour counts only if it is on the sample's own surface
 * (ldi_own_surface), and a side toward a pixel showing only a farther surface is the union of the
 * first LDI_EDGE_INPUTS inputs' cells instead, which may be below 1/2. The same neighbour lookups
 * (before the own-surface test) give the colour gradients (cgrad, when allocated). */
static void ldi_foot_refine(ldi *L, const ldi_view *views, int edges)
{
    double slant = tan(LDI_FOOT_MAX_SLANT_DEG * LDIR_PI / 180.0);
    double sx = slant / L->c.fx, sy = slant / L->c.fy;
    const ldi_raw *raw = L->raw;
    const ldi_geo *geo = L->geo;
    const ldi_key *keys = L->keys;
    for (int y = 0; y < L->h; y++)
        for (int x = L->span[2 * y]; x <= L->span[2 * y + 1]; x++) { /* the row's non-empty span */
            size_t p = (size_t)y * (size_t)L->w + (size_t)x;
            for (uint32_t k = L->off[p]; k < L->off[p + 1]; k++) {
                double d = L->depth[k];
                uint32_t n[4] = {ldi_neighbour_at(L, x - 1, y, d, sx), ldi_neighbour_at(L, x + 1, y, d, sx),
                                 ldi_neighbour_at(L, x, y - 1, d, sy), ldi_neighbour_at(L, x, y + 1, d, sy)};
                if (L->cgrad) {
                    ldi_cgrad_axis(L, k, n[0], n[1], L->cgrad + LDI_CGRAD_N * (size_t)k);
                    ldi_cgrad_axis(L, k, n[2], n[3], L->cgrad + LDI_CGRAD_N * (size_t)k + 6);
                }
                /* occlusion edges (ldi.h): which sides face a pixel showing only a farther surface */
                int far[4] = {0, 0, 0, 0}, anyfar = 0;
                if (edges) {
                    static const int DX[4] = {-1, 1, 0, 0}, DY[4] = {0, 0, -1, 1};
                    for (int s = 0; s < 4; s++) {
                        n[s] = ldi_own_surface(L, p, k, n[s]);
                        if (n[s] == LDI_NO_NEIGHBOUR) anyfar |= far[s] = ldi_only_farther(L, x + DX[s], y + DY[s], d);
                    }
                }
                int tx = n[0] != LDI_NO_NEIGHBOUR && n[1] != LDI_NO_NEIGHBOUR;
                int ty = n[2] != LDI_NO_NEIGHBOUR && n[3] != LDI_NO_NEIGHBOUR;
                if (tx && ty) continue; /* the 1-pixel box ldi_merge_pixel left */
                /* sides (xlo, xhi, ylo, yhi): the mean of the first inputs' boxes; a side toward a
                 * farther surface the union of more inputs' cells, below 1/2 where they end */
                double sd[4] = {0, 0, 0, 0}, un[4] = {0, 0, 0, 0};
                uint32_t r0 = L->mref[2 * (size_t)k], nin = L->mref[2 * (size_t)k + 1];
                uint32_t nr = nin < LDI_BOX_INPUTS ? nin : LDI_BOX_INPUTS;
                uint32_t nu = anyfar ? (nin < LDI_EDGE_INPUTS ? nin : LDI_EDGE_INPUTS) : 0;
                for (uint32_t t = r0; t < r0 + (nr > nu ? nr : nu); t++) {
                    const ldi_raw *in = &raw[ldi_key_i(keys[t])];
                    const ldi_view *v = &views[in->view];
                    const ldi_geo *G = &geo[in->view];
                    ldi_src_surface tmp;
                    float side[4];
                    ldi_surface_box(G, ldi_surf_of(v, G, in->pix, &tmp), x, y, anyfar ? LDI_EDGE_SIDE_MIN : 0.5, side);
                    for (int s = 0; s < 4; s++) {
                        if (t < r0 + nr) sd[s] += side[s];
                        if (t < r0 + nu && side[s] > un[s]) un[s] = side[s];
                    }
                }
                for (int s = 0; s < 4; s++) {
                    sd[s] /= (double)nr;
                    if (far[s]) sd[s] = un[s];
                    else if (sd[s] < 0.5) sd[s] = 0.5; /* (only when anyfar: the inputs' raw sides) */
                }
                float *f = L->foot + LDI_FOOT_N * (size_t)k;
                if (!tx) {
                    f[0] = (float)(0.5 * (sd[0] + sd[1]));
                    f[4] = (float)(0.5 * (sd[1] - sd[0]));
                }
                if (!ty) {
                    f[1] = (float)(0.5 * (sd[2] + sd[3]));
                    f[5] = (float)(0.5 * (sd[3] - sd[2]));
                }
            }
        }
}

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
    if ((rc = ldi_seen_prepare(L, views, n, e))) goto cleanup;
    L->c = *lcam;
    L->w = lcam->w;
    L->h = lcam->h;
    np = (size_t)L->w * (size_t)L->h;
    {
        size_t cap_cnt = L->cap_px;
        void *off = L->off, *cnt = L->cnt;
        int bad = ldi_grow(&off, &L->cap_px, np + 1, sizeof(uint32_t));
        L->off = off;
        if (!bad) bad = ldi_grow(&cnt, &cap_cnt, L->cap_px, sizeof(uint32_t)); /* same capacity */
        L->cnt = cnt;
        if (bad || cap_cnt != L->cap_px) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %dx%d offsets", L->w, L->h);
            goto cleanup;
        }
        /* the raw samples (at most one per input pixel) and the per-view geometry, which the
         * landing pass writes */
        if (ldi_grow(&L->raw, &L->cap_raw, nin_max, sizeof(ldi_raw)) ||
            ldi_grow(&L->geo, &L->cap_geo, (size_t)n, sizeof(ldi_geo))) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu input pixels", nin_max);
            goto cleanup;
        }
    }
    if (ldi_grow((void **)&L->colx, &L->cap_colx, CAM_MAX_RES, sizeof(double))) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for a row of rays");
        goto cleanup;
    }
    memset(L->cnt, 0, (np + 1) * sizeof *L->cnt);
    /* pass 1: land and count */
    if ((rc = ldi_land_all(L, lcam, views, n, o, &nin, e))) goto cleanup;
    size_t total = 0;
    for (size_t p = 0; p < np; p++) {
        uint32_t c = L->cnt[p];
        L->cnt[p] = (uint32_t)total; /* cnt becomes the raw start offsets */
        total += c;
        if (total >= UINT32_MAX) {
            rc = err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: more than %u samples", UINT32_MAX - 1);
            goto cleanup;
        }
    }
    L->cnt[np] = (uint32_t)total;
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
    if (ldi_grow((void **)&L->mref, &L->cap_mref, 2 * total, sizeof(uint32_t)) ||
        ldi_grow(&L->keys, &L->cap_keys, total, sizeof(ldi_key))) {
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
            uint32_t end = L->cnt[p];
            L->off[p] = (uint32_t)L->n;
            if (end > start) {
                ldi_merge_pixel(L, (ldi_key *)L->keys + start, end - start, merge_rel, max_layers,
                                o && o->edge_cover ? views : NULL, x, y);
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
        if (ldi_grow((void **)&L->cg_buf, &L->cap_cg, L->n, LDI_CGRAD_N * sizeof(float))) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "ldi_build: out of memory for %zu colour gradients", L->n);
            goto cleanup;
        }
        L->cgrad = L->cg_buf;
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
