/* gbuf.c: the scanner's G-buffer (raster.h), apart from the GL code so that commands which only
 * hold G-buffers need not load the GL plugin (capture/gl_load.c). */
#include "capture/raster.h"

#include <string.h>

#include "core/alloc.h"

int gbuf_alloc(gbuf *g, int w, int h, ldir_err *e)
{
    memset(g, 0, sizeof *g);
    size_t n3, n1;
    if (w < 1 || h < 1 || w > CAM_MAX_RES || h > CAM_MAX_RES ||
        alloc_size3((size_t)w, (size_t)h, 3 * sizeof(float), &n3) ||
        alloc_size3((size_t)w, (size_t)h, sizeof(float), &n1))
        return err_set(e, LDIR_ERANGE, NULL, 0, "G-buffer size %dx%d is not in 1..%d", w, h, CAM_MAX_RES);
    g->w = w;
    g->h = h;
    g->rgb = ldir_calloc(1, n3);
    g->pos = ldir_calloc(1, n3);
    g->nrm = ldir_calloc(1, n3);
    g->depth = ldir_calloc(1, n1);
    g->mask = ldir_calloc((size_t)w * (size_t)h, 1);
    if (!g->rgb || !g->pos || !g->nrm || !g->depth || !g->mask) {
        gbuf_free(g);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d G-buffer", w, h);
    }
    return 0;
}

void gbuf_free(gbuf *g)
{
    if (!g) return;
    ldir_free(g->rgb);
    ldir_free(g->pos);
    ldir_free(g->nrm);
    ldir_free(g->depth);
    ldir_free(g->mask);
    memset(g, 0, sizeof *g);
}
