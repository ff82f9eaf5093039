/* gl_load.c: the GL code (capture/glctx.c, raster.c and render/meshmode.c, on OSMesa), loaded
 * when a command first needs it: capture, truth and the mesh render mode.
 *
 * libOSMesa pulls in LLVM (llvmpipe): linked into ldir, every invocation paid its loading and
 * relocations, a render of EXR frames and `ldir --help` included. So the `ldir` executable does
 * not link it: those three files are built as GL_PLUGIN_NAME (ldir-gl.so, beside the executable)
 * and the functions below forward to it, loading it on first use (core/plugin.h: where it is
 * looked for, how its symbols bind). Unit tests link the GL objects directly instead of this
 * file (Makefile). A missing or broken plugin is LDIR_EIO naming the file and dlerror()'s reason;
 * the functions then fail as they do when no GL context can be made. */
#include <pthread.h>
#include <stdio.h>

#include "capture/raster.h"
#include "core/plugin.h"
#include "render/meshmode.h"

#define GL_PLUGIN_NAME "ldir-gl.so"

static struct {
    int (*raster_create)(raster **, const scene *, ldir_err *);
    int (*raster_render)(raster *, const cam *, gbuf *, ldir_err *);
    void (*raster_destroy)(raster *);
    int (*meshmode_create)(meshmode **, const meshmode_opts *, ldir_err *);
    int (*meshmode_render)(meshmode *, const dataset_pixels *const *, const cam *const *, const int *,
                           int, const cam *, warp_out *, ldir_err *);
    const meshmode_stats *(*meshmode_last_stats)(const meshmode *);
    void (*meshmode_destroy)(meshmode *);
    int ok;
    char why[PLUGIN_WHY_BYTES + 64];
} gl_lib;

static pthread_once_t gl_lib_once = PTHREAD_ONCE_INIT;

static void gl_lib_load(void)
{
    char why[PLUGIN_WHY_BYTES];
    const char *f = GL_PLUGIN_NAME;
    void *h = plugin_open(f, why, sizeof why);
    if (!h) {
        snprintf(gl_lib.why, sizeof gl_lib.why, "cannot load the GL scanner: %s", why);
        return;
    }
    if (plugin_sym(h, f, "raster_create", &gl_lib.raster_create, why, sizeof why) ||
        plugin_sym(h, f, "raster_render", &gl_lib.raster_render, why, sizeof why) ||
        plugin_sym(h, f, "raster_destroy", &gl_lib.raster_destroy, why, sizeof why) ||
        plugin_sym(h, f, "meshmode_create", &gl_lib.meshmode_create, why, sizeof why) ||
        plugin_sym(h, f, "meshmode_render", &gl_lib.meshmode_render, why, sizeof why) ||
        plugin_sym(h, f, "meshmode_last_stats", &gl_lib.meshmode_last_stats, why, sizeof why) ||
        plugin_sym(h, f, "meshmode_destroy", &gl_lib.meshmode_destroy, why, sizeof why)) {
        snprintf(gl_lib.why, sizeof gl_lib.why, "%s", why);
        return;
    }
    gl_lib.ok = 1;
}

/* 0 when the plugin is loaded; else LDIR_EIO with the reason. */
static int gl_lib_open(ldir_err *e)
{
    pthread_once(&gl_lib_once, gl_lib_load);
    return gl_lib.ok ? 0 : err_set(e, LDIR_EIO, NULL, 0, "%s", gl_lib.why);
}

int raster_create(raster **out, const scene *s, ldir_err *e)
{
    *out = NULL;
    return gl_lib_open(e) ? LDIR_EIO : gl_lib.raster_create(out, s, e);
}

int raster_render(raster *r, const cam *c, gbuf *g, ldir_err *e)
{
    return gl_lib_open(e) ? LDIR_EIO : gl_lib.raster_render(r, c, g, e);
}

void raster_destroy(raster *r)
{
    if (r && gl_lib.ok) gl_lib.raster_destroy(r);
}

int meshmode_create(meshmode **m, const meshmode_opts *o, ldir_err *e)
{
    *m = NULL;
    return gl_lib_open(e) ? LDIR_EIO : gl_lib.meshmode_create(m, o, e);
}

int meshmode_render(meshmode *m, const dataset_pixels *const *views, const cam *const *cams,
                    const int *ids, int n, const cam *out, warp_out *f, ldir_err *e)
{
    return gl_lib_open(e) ? LDIR_EIO : gl_lib.meshmode_render(m, views, cams, ids, n, out, f, e);
}

const meshmode_stats *meshmode_last_stats(const meshmode *m)
{
    return gl_lib_open(NULL) ? NULL : gl_lib.meshmode_last_stats(m);
}

void meshmode_destroy(meshmode *m)
{
    if (m && gl_lib.ok) gl_lib.meshmode_destroy(m);
}
