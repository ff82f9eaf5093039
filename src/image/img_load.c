/* img_load.c: the image library (oiio.h), loaded when a command first reads or writes an image
 * that the OpenEXRCore path (img_io.c) leaves to OpenImageIO: PNG, other formats, unusual EXRs.
 *
 * OpenImageIO as Debian builds it pulls in about 250 shared libraries (GDAL, OpenCV, DCMTK,
 * ffmpeg, libheif): linked into ldir, every invocation paid half a second of dynamic linking
 * before doing anything, `ldir --help` included. So the `ldir` executable does not link it:
 * oiio.cpp is built as LDIR_IMG_PLUGIN (ldir-oiio.so, beside the executable) and these functions
 * forward to it, loading it on first use (core/plugin.h: where it is looked for, how its symbols
 * bind). Unit tests and the fuzz harnesses link oiio.cpp directly instead of this file (Makefile).
 * A missing or broken plugin is LDIR_EIO naming the file and dlerror()'s reason. */
#include "image/oiio.h"

#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/plugin.h"

static struct {
    void (*versions)(char *, size_t);
    int (*write)(const char *, const img *, const img_write_opts *, ldir_err *);
    int (*read)(const char *, img *, size_t, ldir_err *);
    int (*read_linear)(const char *, img *, size_t, ldir_err *);
    int (*read_matrix)(const char *, const char *, double *, ldir_err *);
    int (*probe)(const char *, img *, ldir_err *);
    int ok;
    char why[PLUGIN_WHY_BYTES + 64];
} img_lib;

static pthread_once_t img_lib_once = PTHREAD_ONCE_INIT;

static void img_lib_load(void)
{
    char why[PLUGIN_WHY_BYTES];
    void *h = plugin_open(IMG_PLUGIN_NAME, why, sizeof why);
    if (!h) {
        snprintf(img_lib.why, sizeof img_lib.why, "cannot load the image library: %s", why);
        return;
    }
    if (plugin_sym(h, IMG_PLUGIN_NAME, "oiio_library_versions", &img_lib.versions, why, sizeof why) ||
        plugin_sym(h, IMG_PLUGIN_NAME, "oiio_write", &img_lib.write, why, sizeof why) ||
        plugin_sym(h, IMG_PLUGIN_NAME, "oiio_read", &img_lib.read, why, sizeof why) ||
        plugin_sym(h, IMG_PLUGIN_NAME, "oiio_read_linear", &img_lib.read_linear, why, sizeof why) ||
        plugin_sym(h, IMG_PLUGIN_NAME, "oiio_read_matrix", &img_lib.read_matrix, why, sizeof why) ||
        plugin_sym(h, IMG_PLUGIN_NAME, "oiio_probe", &img_lib.probe, why, sizeof why)) {
        snprintf(img_lib.why, sizeof img_lib.why, "%s", why);
        return;
    }
    img_lib.ok = 1;
}

/* 0 when the library is loaded; else LDIR_EIO with the reason (path: the file being handled). */
static int img_lib_open(const char *path, ldir_err *e)
{
    pthread_once(&img_lib_once, img_lib_load);
    if (img_lib.ok) return 0;
    return err_set(e, LDIR_EIO, path, 0, "%s", img_lib.why);
}

void oiio_library_versions(char *out, size_t n)
{
    if (img_lib_open(NULL, NULL)) {
        snprintf(out, n, "OpenImageIO not loaded (%s)", img_lib.why);
        return;
    }
    img_lib.versions(out, n);
}

int oiio_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e)
{
    return img_lib_open(path, e) ? LDIR_EIO : img_lib.write(path, im, opts, e);
}

int oiio_read(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    if (img_lib_open(path, e)) {
        memset(out, 0, sizeof *out);
        return LDIR_EIO;
    }
    return img_lib.read(path, out, max_pixels, e);
}

int oiio_read_linear(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    if (img_lib_open(path, e)) {
        memset(out, 0, sizeof *out);
        return LDIR_EIO;
    }
    return img_lib.read_linear(path, out, max_pixels, e);
}

int oiio_read_matrix(const char *path, const char *name, double m[16], ldir_err *e)
{
    return img_lib_open(path, e) ? LDIR_EIO : img_lib.read_matrix(path, name, m, e);
}

int oiio_probe(const char *path, img *out, ldir_err *e)
{
    if (img_lib_open(path, e)) {
        memset(out, 0, sizeof *out);
        return LDIR_EIO;
    }
    return img_lib.probe(path, out, e);
}
