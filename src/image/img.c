/* img.c: the image record itself (image.h): allocation, release, channel lookup. Plain C, so that
 * every command has it without loading the image library (img_load.c). */
#include "image/image.h"

#include <stdio.h>
#include <string.h>

#include "core/alloc.h"

int img_alloc(img *im, int w, int h, int nch, const char *const *names, ldir_err *e)
{
    memset(im, 0, sizeof *im);
    if (w < 1 || h < 1 || nch < 1 || nch > IMG_MAX_CH)
        return err_set(e, LDIR_ERANGE, NULL, 0, "bad image size %dx%dx%d", w, h, nch);
    size_t n;
    if (alloc_size3((size_t)w * (size_t)h, (size_t)nch, sizeof(float), &n))
        return err_set(e, LDIR_ERANGE, NULL, 0, "image %dx%dx%d is too large", w, h, nch);
    im->px = ldir_calloc(n, 1);
    if (!im->px) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d image", w, h);
    im->w = w;
    im->h = h;
    im->nch = nch;
    for (int c = 0; c < nch; c++) snprintf(im->ch[c], IMG_CHNAME, "%s", names ? names[c] : "");
    return 0;
}

void img_free(img *im)
{
    ldir_free(im->px);
    im->px = NULL;
}

int img_channel(const img *im, const char *name)
{
    for (int c = 0; c < im->nch; c++)
        if (strcmp(im->ch[c], name) == 0) return c;
    return -1;
}
