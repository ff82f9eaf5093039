/* img_io.c: the image.h readers and writers, by file: .exr through OpenEXRCore (exr_core.h), so
 * that rendering, capturing and reading views never loads OpenImageIO; everything else, and the
 * EXR files the core path leaves alone (EXRC_OTHER), through OpenImageIO (oiio.h: the plugin in
 * the executable, oiio.cpp itself in the tests). */
#include "image/image.h"

#include <string.h>
#include <strings.h>

#include "core/fsutil.h"
#include "image/exr_core.h"
#include "image/oiio.h"

static int is_exr(const char *path)
{
    size_t n = strlen(path);
    return n >= 4 && strcasecmp(path + n - 4, ".exr") == 0 && !fs_is_stdout(path);
}

void img_library_versions(char *out, size_t n)
{
    oiio_library_versions(out, n);
}

int img_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e)
{
    return is_exr(path) ? exrc_write(path, im, opts, e) : oiio_write(path, im, opts, e);
}

int img_read(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    int rc = is_exr(path) ? exrc_read(path, out, max_pixels, e) : EXRC_OTHER;
    return rc == EXRC_OTHER ? oiio_read(path, out, max_pixels, e) : rc;
}

/* EXR holds linear light already: read as it is (image.h). */
int img_read_linear(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    int rc = is_exr(path) ? exrc_read(path, out, max_pixels, e) : EXRC_OTHER;
    return rc == EXRC_OTHER ? oiio_read_linear(path, out, max_pixels, e) : rc;
}

int img_read_matrix(const char *path, const char *name, double m[16], ldir_err *e)
{
    int rc = is_exr(path) ? exrc_read_matrix(path, name, m, e) : EXRC_OTHER;
    return rc == EXRC_OTHER ? oiio_read_matrix(path, name, m, e) : rc;
}

int img_probe(const char *path, img *out, ldir_err *e)
{
    int rc = is_exr(path) ? exrc_probe(path, out, e) : EXRC_OTHER;
    return rc == EXRC_OTHER ? oiio_probe(path, out, e) : rc;
}
