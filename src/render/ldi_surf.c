/* ldi_surf.c: a source pixel's surface data (ldi.h, "Per-sample surface data"): its point, its
 * cell toward the neighbours on its surface, the normal from them, and the footprint box the
 * cell makes in an LDI pixel. */
#include "render/ldi_int.h"

#include <math.h>
#include <string.h>

/* A ray within this cosine of parallel to a tangent plane does not meet it usefully (~89.4 deg). */
#define LDI_FOOT_RAY_COS_MIN 0.01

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
    double dn = d, db = d; /* (read only where the neighbour exists) */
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
void ldi_plane_grad(double ifx, double ify, v3 PL, v3 NL, double *gxo, double *gyo)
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
void ldi_surface_box(const ldi_geo *G, const ldi_src_surface *S, int qx, int qy, double lo, float side[4])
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
void ldi_surf_full(const ldi_view *v, const ldi_geo *G, size_t p, ldi_src_full *o)
{
    int i = (int)(p % (size_t)v->c->w), j = (int)(p / (size_t)v->c->w);
    ldi_surface_src(v, i, j, v->depth[p], G->slope_x, G->slope_y, o);
}

/* Pixel p's ldi_src_surface alone, as ldi_surface_src then ldi_surface_store give it, bit for bit:
 * the point and the corners need the neighbours and none of the normal work (slopes: G's). */
void ldi_surf_cell(const ldi_view *v, const ldi_geo *G, size_t p, ldi_src_surface *o)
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
