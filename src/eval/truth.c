/* truth.c: ground-truth frames along a camera path (see truth.h). The scene is rasterised with
 * exactly the capture's raster and shading: differences against it are the renderer's alone. */
#include "eval/truth.h"

#include <string.h>
#include <strings.h>

#include "core/frames.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "scene/path.h"
#include "scene/scene.h"

static const char *const truth_channels[] = {"R", "G", "B", "A", "Z", "P.X", "P.Y", "P.Z"};
#define TRUTH_NCH_PLAIN 5
#define TRUTH_NCH_WORLD 8

/* nch 5: R G B A Z; 8: also the world point P.X P.Y P.Z (completeness, complete.h). */
static int truth_fill(const gbuf *g, int nch, img *out, ldir_err *e)
{
    if (img_alloc(out, g->w, g->h, nch, truth_channels, e)) return e->code;
    size_t npx = (size_t)g->w * (size_t)g->h;
    for (size_t k = 0; k < npx; k++) {
        float *o = out->px + (size_t)nch * k;
        if (!g->mask[k]) continue; /* zeroed by img_alloc */
        o[0] = g->rgb[3 * k];
        o[1] = g->rgb[3 * k + 1];
        o[2] = g->rgb[3 * k + 2];
        o[3] = 1.0f;
        o[4] = g->depth[k];
        if (nch == TRUTH_NCH_WORLD) memcpy(o + 5, g->pos + 3 * k, 3 * sizeof(float));
    }
    return 0;
}

static int truth_is_exr(const char *pattern)
{
    size_t n = strlen(pattern);
    return n >= 4 && strcasecmp(pattern + n - 4, ".exr") == 0;
}

int truth_image(const gbuf *g, img *out, ldir_err *e)
{
    return truth_fill(g, TRUTH_NCH_PLAIN, out, e);
}

int truth_image_world(const gbuf *g, img *out, ldir_err *e)
{
    return truth_fill(g, TRUTH_NCH_WORLD, out, e);
}

int truth_run(const char *scene_file, const char *path_file, const char *pattern,
              const truth_opts *o, long *nframes, ldir_err *e)
{
    *nframes = 0;
    scene s;
    campath p;
    if (scene_load(scene_file, &s, e)) return e->code;
    int rc = path_load(path_file, &p, e);
    if (rc) {
        scene_free(&s);
        return rc;
    }
    raster *r = NULL;
    gbuf g = {0};
    frame_list all = {0};
    const frame_list *fl = o->frames;
    if (!fl) {
        if ((rc = frames_all(p.nframes, &all, e))) goto cleanup;
        fl = &all;
    }
    if (fl->n && fl->k[fl->n - 1] >= p.nframes) {
        rc = err_set(e, LDIR_ERANGE, path_file, 0, "frame %ld is not within the path's frames 0-%ld",
                     fl->k[fl->n - 1], p.nframes - 1);
        goto cleanup;
    }
    if ((rc = raster_create(&r, &s, e))) goto cleanup;
    const int exr = truth_is_exr(pattern); /* PNG holds colour only */
    progress pg;
    progress_begin(&pg, "truth", fl->n);
    for (long i = 0; i < fl->n; i++) {
        long k = fl->k[i];
        if (o->cancel && *o->cancel) {
            rc = err_set(e, LDIR_EINTERRUPTED, NULL, 0, "truth interrupted");
            break;
        }
        cam c;
        char name[4096];
        img im = {0};
        if ((rc = path_camera(&p, k, o->w, o->h, &c, e))) break;
        if (g.w != c.w || g.h != c.h) {
            gbuf_free(&g);
            if ((rc = gbuf_alloc(&g, c.w, c.h, e))) break;
        }
        if ((rc = raster_render(r, &c, &g, e))) {
            if (rc == LDIR_ERANGE || rc == LDIR_EDEGENERATE) /* the path's camera: name its line */
                err_prefix(e, p.path, p.frames[k].line, "frame %ld", k);
            break;
        }
        if ((rc = (exr ? truth_image_world : truth_image)(&g, &im, e))) break;
        double wc[16], wn[16];
        img_write_opts wo = o->exr;
        cam_exr_matrices(&c, wc, wn);
        wo.world_to_camera = wc;
        wo.world_to_ndc = wn;
        if (!(rc = frames_name(pattern, k, name, sizeof name, e)))
            rc = img_write(name, &im, &wo, e);
        img_free(&im);
        if (rc) break;
        (*nframes)++;
        log_verbose("truth: frame %ld -> %s", k, name);
        progress_step(&pg, 1);
    }
    progress_end(&pg);
cleanup:
    frames_free(&all);
    gbuf_free(&g);
    if (r) raster_destroy(r);
    path_free(&p);
    scene_free(&s);
    return rc;
}
