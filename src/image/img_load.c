/* img_load.c: the image library (oiio.h), loaded when a command first reads or writes an image
 * that the OpenEXRCore path (img_io.c) leaves to OpenImageIO: PNG, other formats, unusual EXRs.
 *
 * OpenImageIO as Debian builds it pulls in about 250 shared libraries (GDAL, OpenCV, DCMTK,
 * ffmpeg, libheif): linked into ldir, every invocation paid half a second of dynamic linking
 * before doing anything, `ldir --help` included. So the `ldir` executable does not link it:
 * oiio.cpp is built as LDIR_IMG_PLUGIN (ldir-oiio.so, beside the executable) and these functions
 * forward to it, loading it on first use. The executable exports its own symbols (-rdynamic) for
 * the plugin's calls back into ldir (errors, allocation, files); the plugin binds its internal
 * calls to itself (-Bsymbolic-functions), so its oiio_* never reach these forwarders. Unit tests
 * and the fuzz harnesses link oiio.cpp directly instead of this file (Makefile).
 *
 * The plugin is looked for in $LDIR_LIBDIR if set, else in the executable's own folder. A
 * missing or broken plugin is LDIR_EIO naming the file and dlerror()'s reason. */
#include "image/oiio.h"

#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static struct {
    void (*versions)(char *, size_t);
    int (*write)(const char *, const img *, const img_write_opts *, ldir_err *);
    int (*read)(const char *, img *, size_t, ldir_err *);
    int (*read_linear)(const char *, img *, size_t, ldir_err *);
    int (*read_matrix)(const char *, const char *, double *, ldir_err *);
    int (*probe)(const char *, img *, ldir_err *);
    int ok;
    char why[PATH_MAX + 512];
} img_lib;

static pthread_once_t img_lib_once = PTHREAD_ONCE_INIT;

static void img_lib_load(void)
{
    char dir[PATH_MAX], path[PATH_MAX + 32];
    const char *env = getenv("LDIR_LIBDIR");
    if (env && *env) {
        snprintf(dir, sizeof dir, "%s", env);
    } else {
        ssize_t n = readlink("/proc/self/exe", dir, sizeof dir - 1);
        if (n <= 0) {
            snprintf(img_lib.why, sizeof img_lib.why, "cannot find the executable's folder (/proc/self/exe)");
            return;
        }
        dir[n] = 0;
        char *slash = strrchr(dir, '/');
        if (slash) *slash = 0;
    }
    snprintf(path, sizeof path, "%s/%s", dir, IMG_PLUGIN_NAME);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        snprintf(img_lib.why, sizeof img_lib.why, "cannot load the image library: %s", dlerror());
        return;
    }
    /* POSIX: a data pointer from dlsym converts to a function pointer */
#define IMG_SYM(field, name)                                                                        \
    do {                                                                                            \
        void *p_ = dlsym(h, name);                                                                  \
        if (!p_) {                                                                                  \
            snprintf(img_lib.why, sizeof img_lib.why, "%s: no %s", path, name);                     \
            return;                                                                                 \
        }                                                                                           \
        memcpy(&img_lib.field, &p_, sizeof p_);                                                     \
    } while (0)
    IMG_SYM(versions, "oiio_library_versions");
    IMG_SYM(write, "oiio_write");
    IMG_SYM(read, "oiio_read");
    IMG_SYM(read_linear, "oiio_read_linear");
    IMG_SYM(read_matrix, "oiio_read_matrix");
    IMG_SYM(probe, "oiio_probe");
#undef IMG_SYM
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
