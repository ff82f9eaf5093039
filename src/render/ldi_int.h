/* ldi_int.h: what the files of LDI generation share (ldi.c the build, ldi_land.c the landing pass,
 * ldi_surf.c source-pixel surface data, ldi_cone.c back-face bounds, ldi_merge.c the per-pixel
 * merge, ldi_foot.c footprints and colour gradients). Private to render/ldi*.c: render/ldi.h is
 * the manual of what they do together. */
#ifndef LDIR_LDI_INT_H
#define LDIR_LDI_INT_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "core/vmath.h"
#include "render/ldi.h"

/* The build's working memory (ldi.s): kept across builds, grown only, released by ldi_free. Capacities
 * in elements. */
struct ldi_scratch {
    size_t cap_raw;  /* unmerged samples (one per input pixel of the views) */
    uint32_t *cnt;   /* per-pixel counts, then cursors (L->cap_px entries) */
    void *raw;       /* unmerged samples (private layout) */
    size_t cap_geo;  /* per-view geometry records */
    void *geo;       /* per-view geometry (private layout) */
    size_t cap_mref; /* entries of mref */
    uint32_t *mref;  /* per sample: its merged inputs, first key and count */
    size_t cap_keys; /* sort keys */
    void *keys;      /* one per unmerged sample (private layout) */
    size_t cap_cg;   /* samples cgrad holds (kept when a build has no color_grad) */
    float *cg_buf;   /* cgrad's storage */
    size_t cap_colx; /* doubles in colx */
    double *colx;    /* CAM_MAX_RES: the back-face test's rays per column of a view */
    size_t cap_srcmap; /* entries of srcmap (src_id + 1 at most) */
    void *srcmap;      /* per src_id: its bitmap in seen, stamped by build (private layout) */
    size_t cap_seen;   /* words of seen */
    uint64_t *seen;    /* one bit per pixel of each shared image: offered already */
    uint64_t src_stamp; /* builds that used srcmap */
};

/* ldi_raw.exact: the input's point lies on its LDI pixel's centre ray (it landed on the centre),
 * and its own ray is that ray (its view is co-centred with the LDI camera: ldi_cocentred). */
enum { LDI_RAW_POINT = 1, LDI_RAW_RAY = 2 };

/* One not-yet-merged sample (AoS: the merge reads it as a unit), written by the landing pass in
 * input order (view, row, column), so the writes stream; the counting sort then moves only 8-byte
 * keys (ldi_key), and the merge gathers the samples of a pixel through them. Its footprint box is
 * not here: most samples end with the 1-pixel box whatever their source cell says
 * (ldi_foot_refine), so the box is computed from (view, pix) only for the samples that keep one. */
typedef struct ldi_raw { /* 48 bytes */
    float d, r, g, b;
    float nx, ny, nz;     /* unit world normal */
    int32_t view;         /* its input: view index and pixel j * w + i */
    uint32_t pix;
    uint32_t q;           /* the LDI pixel it landed in */
    float w;              /* its colour's weight in the merge (ldi_centre_weight) */
    int32_t exact;        /* LDI_RAW_*: on the LDI pixel's centre ray (ldi.h, "Exact inputs") */
} ldi_raw;

/* Per view, what the footprints need: the source camera and the source -> LDI rigid motion. */
typedef struct ldi_geo {
    const cam *src, *lc;
    m4 M;             /* source camera space -> LDI camera space */
    double slope_x, slope_y; /* allowed |depth step| / depth between horizontal / vertical neighbours */
    double ifx, ify;         /* 1 / the LDI camera's focal lengths */
    m4 Minv;                 /* LDI camera space -> source camera space (the centre-ray tests of ldi_merge.c) */
} ldi_geo;

/* What ldi_surface_src computes, in double: the point, the sample's world normal nw (the view's
 * normal where given, else the cell's, from its edges) and the corners. */
typedef struct ldi_src_full {
    v3 P, nw;
    v3 q[4];
} ldi_src_full;

/* A raw sample's sort key: its depth's bits above its index in raw. A positive float's bits order
 * like its value (every landed depth is > 0 and finite, ldi_land), so one integer compare orders
 * keys by (depth, input index). Sorting these 8-byte keys instead of the 48-byte samples moves a
 * sixth of the bytes; the order is the one a stable sort of the samples by (d, r, g, b, w) gives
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

/* Where a shared image's bits start in L->s->seen (ldi.h, "Shared pixels"), valid in the build whose
 * L->s->src_stamp it carries. */
typedef struct ldi_src_slot {
    uint64_t stamp;
    size_t base; /* first word */
    int w, h;
} ldi_src_slot;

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
static inline v3 ldi_src_point(const cam *c, double u, double v, double d)
{
    return v3_make((u - c->cx) / c->fx * d, (v - c->cy) / c->fy * d, d);
}

/* Is pixel (i, j) of v a usable neighbour of a pixel at depth d (valid, and a depth step no steeper
 * than LDI_FOOT_MAX_SLANT_DEG)? *dn = its depth. */
static inline int ldi_neighbour(const ldi_view *v, int i, int j, double d, double slope, double *dn)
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

/* Projection of an LDI-camera-space point to LDI pixel coordinates; 0 if not in front. */
static inline int ldi_cam_px(const cam *lc, v3 q, double *x, double *y)
{
    if (!(q.z > 0)) return 0;
    /* one divide, not two (this runs five times per footprint box): within an ulp of dividing,
     * far below the float the box side is stored in */
    const double iz = 1.0 / q.z;
    *x = lc->fx * q.x * iz + lc->cx;
    *y = lc->fy * q.y * iz + lc->cy;
    return 1;
}

/* fmin and fmax inline (glibc's are calls, in the build's innermost loops): NaN in one gives the other. On a tie
 * either may be returned; every use below subtracts the result from a nonzero number or compares
 * it, so the sign of a zero cannot matter. */
static inline double ldi_fmin(double a, double b) { return b < a || a != a ? b : a; }
static inline double ldi_fmax(double a, double b) { return b > a || a != a ? b : a; }

/* The view's pixel rectangle, resolved and checked (ldi.c). */
int ldi_view_rect(const ldi_view *v, int idx, int r[4], ldir_err *e);
/* The landing pass (ldi_land.c): every valid input pixel of the views warped into the LDI, its raw
 * sample written to L->s->raw in input order and counted in L->s->cnt; *nin of them. */
int ldi_land_all(ldi *L, const cam *lcam, const ldi_view *views, int n, const ldi_opts *o, size_t *nin,
                 ldir_err *e);
/* Source-pixel surface data (ldi_surf.c): the full record in double, the stored cell, a sample's
 * footprint box in an LDI pixel, the disparity gradient of a tangent plane. */
void ldi_surf_full(const ldi_view *v, const ldi_geo *G, size_t p, ldi_src_full *o);
void ldi_surf_cell(const ldi_view *v, const ldi_geo *G, size_t p, ldi_src_surface *o);
void ldi_surface_box(const ldi_geo *G, const ldi_src_surface *S, int qx, int qy, double lo, float side[4]);
void ldi_plane_grad(double ifx, double ify, v3 PL, v3 NL, double *gxo, double *gyo);
/* The merge of one LDI pixel's raw samples (ldi_merge.c); its layers appended at L->n. */
void ldi_merge_pixel(ldi *L, ldi_key *ks, size_t k, double merge_rel, int max_layers,
                     const ldi_view *edge_views, const ldi_view *centre_views, int qx, int qy);
/* Footprint boxes and colour gradients of the merged samples (ldi_foot.c). */
void ldi_foot_refine(ldi *L, const ldi_view *views, int edges);

#endif
