/* prep_debug.c: the debug drawings of `ldir prep --debug DIR`: each view's patch map and each
 * band's contours, arcs and samples. */
#include "prep/prep_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint32_t prep_colour(int id)
{
    uint32_t h = (uint32_t)id * 2654435761u;
    h ^= h >> 15;
    h *= 2246822519u;
    h ^= h >> 13;
    return h | 0x404040u;
}

int prep_debug_patch_map(const prep_ctx *c, int view, const patch_set *ps, ldir_err *e)
{
    img im = {0};
    const char *names[] = {"R", "G", "B"};
    if (img_alloc(&im, ps->w, ps->h, 3, names, e)) return e->code;
    for (long k = 0; k < (long)ps->w * ps->h; k++) {
        const int l = ps->label[k];
        const uint32_t col = l < 0 ? 0 : prep_colour(l);
        for (int ch = 0; ch < 3; ch++) im.px[3 * k + ch] = ((col >> (8 * ch)) & 255) / 255.0f;
    }
    char name[64], path[2048];
    snprintf(name, sizeof name, "patches_%04d.png", view);
    int rc = fs_join(path, sizeof path, c->debug, name, e);
    if (!rc) rc = img_write(path, &im, NULL, e);
    img_free(&im);
    return rc;
}

void prep_svg_band(const prep_ctx *c, int circle, size_t b, const contour_set *cs,
                          const sg_arc *arcs, const sg_samples *sm)
{
    char name[96], path[2048];
    ldir_err e2 = {0};
    snprintf(name, sizeof name, "band_c%d_%04zu.svg", circle, b);
    if (fs_join(path, sizeof path, c->debug, name, &e2)) return;
    if (fs_check_writable(path, &e2)) {
        log_warn("prep: %s", e2.msg);
        return;
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        log_warn("prep: cannot write %s", path);
        return;
    }
    const double R = c->ds.circles[circle].radius, S = 200.0 / (1.2 * R);
    const contour_band *bd = &cs->bands[b];
    /* top view, x to the right, z down the page */
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' viewBox='-200 -200 400 400'>\n"
               "<title>circle %d band %zu y [%.4f, %.4f)</title>\n"
               "<circle cx='0' cy='0' r='%.2f' fill='none' stroke='#bbb'/>\n",
            circle, b, bd->y0, bd->y1, R * S);
    for (size_t k = 0; k < bd->count; k++) {
        const contour_edge *ed = &cs->edges[cs->band_edges[bd->first + k]];
        const uint32_t col = prep_colour(ed->id) & 0xffffff;
        fprintf(f, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='#%06x' stroke-width='2'/>\n",
                ed->seg.x0 * S, ed->seg.z0 * S, ed->seg.x1 * S, ed->seg.z1 * S, col);
        const sg_arc a = arcs[k];
        const double len = sg_arc_length(a);
        if (len > 0) {
            const double rr = R * S * (1.0 + 0.01 * (double)(k % 16));
            fprintf(f, "<polyline fill='none' stroke='#%06x' points='", col);
            for (int q = 0; q <= 32; q++) {
                const double az = a.from_rad + len * q / 32.0;
                fprintf(f, "%.2f,%.2f ", rr * sin(az), rr * cos(az));
            }
            fprintf(f, "'/>\n");
        }
        const int vv = sm->edge_view[k];
        if (vv >= 0) {
            const double az = DEG2RAD(c->ds.views[c->circle_first[circle] + vv].azimuth);
            fprintf(f, "<circle cx='%.2f' cy='%.2f' r='4' fill='#%06x'/>\n", R * S * sin(az),
                    R * S * cos(az), col);
        }
    }
    fprintf(f, "</svg>\n");
    if (fclose(f) != 0) log_warn("prep: cannot write %s", path);
}
