/* ldi_foot.c: the footprint boxes and colour gradients of an LDI's merged samples (ldi.h,
 * "Per-sample surface data", "Colour gradients", "Occlusion edges"), from their LDI neighbours on
 * the same surface and, for the samples that keep a box, their first inputs' source cells. */
#include "render/ldi_int.h"

#include <math.h>

/* Pixel p's LDI-independent surface data: the view's cached entry, else computed into *tmp (the
 * same float values either way). */
static inline const ldi_src_surface *ldi_surf_of(const ldi_view *v, const ldi_geo *G, size_t p,
                                                 ldi_src_surface *tmp)
{
    if (v->surf) return &v->surf[p];
    ldi_surf_cell(v, G, p, tmp);
    return tmp;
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
 * is why the boxes are computed here and only for those samples (ldi_surface_box: its 4 corner
 * projections are the dearest part of a sample's footprint). A kept box is the mean of the boxes
 * of its first LDI_BOX_INPUTS inputs in merged (depth) order. Footprint sides are averaged like
 * the point they belong to: the union (max) is the safe bound for coverage but puts a merged
 * silhouette at its outermost input (docs/decisions.md, "Footprint sides"). With edges (edge_cover,
 * ldi.h "Occlusion edges") a neighbour counts only if it is on the sample's own surface
 * (ldi_own_surface), and a side toward a pixel showing only a farther surface is the union of the
 * first LDI_EDGE_INPUTS inputs' cells instead, which may be below 1/2. The same neighbour lookups
 * (before the own-surface test) give the colour gradients (cgrad, when allocated). */
void ldi_foot_refine(ldi *L, const ldi_view *views, int edges)
{
    double slant = tan(LDI_FOOT_MAX_SLANT_DEG * LDIR_PI / 180.0);
    double sx = slant / L->c.fx, sy = slant / L->c.fy;
    const ldi_raw *raw = L->s->raw;
    const ldi_geo *geo = L->s->geo;
    const ldi_key *keys = L->s->keys;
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
                uint32_t r0 = L->s->mref[2 * (size_t)k], nin = L->s->mref[2 * (size_t)k + 1];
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
