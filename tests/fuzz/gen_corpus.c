/* gen_corpus.c: writes the binary and generated seed files of tests/fuzz/corpus/ with ldir's own
 * writers (so seeds are what ldir really writes): `scripts/fuzz.sh --seeds` builds and runs it.
 * The hand-written text seeds (scenes, paths) are copied by the script, not made here.
 *     gen_corpus CORPUS_DIR
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "data/dataset.h"
#include "capture/rangemap.h"
#include "core/alloc.h"
#include "core/camera.h"
#include "core/fsutil.h"
#include "core/le.h"
#include "fuzz_entry.h"
#include "prep/params.h"
#include "data/store.h"
#include "render/deepexr.h"

static const char *gen_root;

static int gen_path(char *out, size_t n, const char *reader, const char *name)
{
    snprintf(out, n, "%s/%s/%s", gen_root, reader, name);
    ldir_err e = {0};
    return fs_mkdirs_for(out, &e);
}

static int gen_bytes(const char *reader, const char *name, const void *data, size_t len)
{
    char p[1024];
    ldir_err e = {0};
    if (gen_path(p, sizeof p, reader, name) || fs_write_atomic(p, data, len, &e)) {
        fprintf(stderr, "gen_corpus: %s/%s: %s\n", reader, name, e.msg);
        return 1;
    }
    return 0;
}

/* params: every parameter at its default, and a short file. */
static int gen_params(void)
{
    char buf[8192];
    size_t n = 0;
    for (int i = 0; i < params_count(); i++)
        n += (size_t)snprintf(buf + n, sizeof buf - n, "%s %.17g # %d\n", params_name(i),
                              params_default(i), i);
    const char small[] = "# a comment\n\nnormal_outlier_deg 12.5\nrect_min_area 4\n";
    return gen_bytes("params", "all.params", buf, n) || gen_bytes("params", "small.params", small,
                                                                  sizeof small - 1);
}

/* lookup: ncircle circles of 2 bands x 2 x 3 cells, lists {}, {1}, {0, 2, 4} over 5 patches,
 * laid out as lookup.h's format says (header, records, then each circle's four blocks). */
static int gen_lookup(uint32_t ncircle, const char *name)
{
    enum { NB = 2, NR = 2, NTH = 3, NLIST = 3, NIDS = 4 };
    static const uint32_t list_off[NLIST + 1] = {0, 0, 1, 4}, ids[NIDS] = {1, 0, 2, 4};
    size_t per = 16 * NB + 4 * NB * NR * NTH + 4 * (NLIST + 1) + 4 * NIDS;
    size_t len = 32 + 88 * ncircle + per * ncircle;
    uint8_t buf[4096];
    if (len > sizeof buf) return 1;
    memset(buf, 0, len);
    memcpy(buf, "LDIRLUT", 8);
    le_put_u32(buf + 8, 1);
    le_put_u32(buf + 12, 5);
    le_put_u32(buf + 16, ncircle);
    le_put_u64(buf + 24, len);
    size_t off = 32 + 88 * (size_t)ncircle;
    for (uint32_t c = 0; c < ncircle; c++) {
        uint8_t *r = buf + 32 + 88 * c;
        le_put_f64(r, 2.5 + c);
        le_put_f64(r + 8, 2.5 + c);
        le_put_f64(r + 16, 6 + c);
        le_put_u32(r + 24, NB);
        le_put_u32(r + 28, NR);
        le_put_u32(r + 32, NTH);
        le_put_u32(r + 36, NLIST);
        le_put_u64(r + 40, NIDS);
        le_put_u64(r + 48, off);
        for (int b = 0; b < NB; b++) {
            le_put_f64(buf + off, -0.5 + b);
            le_put_f64(buf + off + 8, 0.5 + b);
            off += 16;
        }
        le_put_u64(r + 56, off);
        for (int k = 0; k < NB * NR * NTH; k++, off += 4) le_put_u32(buf + off, (uint32_t)(k % NLIST));
        le_put_u64(r + 64, off);
        for (int k = 0; k <= NLIST; k++, off += 4) le_put_u32(buf + off, list_off[k]);
        le_put_u64(r + 72, off);
        for (int k = 0; k < NIDS; k++, off += 4) le_put_u32(buf + off, ids[k]);
    }
    return gen_bytes("lookup", name, buf, len);
}

/* views: circles of turntable views (cam_turntable, every 2nd sparse). */
static int gen_views(int ncircles, int dense, const char *name)
{
    dataset ds;
    ldir_err e = {0};
    if (dataset_alloc(&ds, ncircles * dense, &e)) return 1;
    ds.ncircles = ncircles;
    int id = 0;
    for (int c = 0; c < ncircles; c++) {
        ds.circles[c] = (dataset_circle){.radius = 3 + c, .height = 0.25 * c, .dense = dense,
                                         .sparse_every = 2};
        for (int i = 0; i < dense; i++, id++) {
            dataset_view *v = &ds.views[id];
            v->id = id;
            v->circle = c;
            v->sparse = i % 2 == 0;
            v->azimuth = 360.0 * i / dense;
            ds.nsparse += v->sparse;
            if (cam_turntable(&v->cam, 3 + c, 0.25 * c, v->azimuth, 30, 8, 4, &e)) return 1;
            snprintf(v->file, sizeof v->file, "dense/%04d.exr", id);
        }
    }
    /* views.txt sums the files it names: written beside empty view files in a scratch folder,
     * then copied into the corpus alone */
    char p[1024], tmp[] = "/tmp/ldir_gen_views_XXXXXX", idx[1100], f[1100];
    int rc = !mkdtemp(tmp);
    for (int i = 0; i < ds.nviews && !rc; i++)
        rc = snprintf(f, sizeof f, "%s/%s", tmp, ds.views[i].file) >= (int)sizeof f ||
             fs_mkdirs_for(f, &e) || fs_write_atomic(f, "", 0, &e);
    snprintf(idx, sizeof idx, "%s/%s", tmp, DATASET_INDEX);
    rc = rc || dataset_write_index(idx, DATASET_MAGIC, &ds, &e) || gen_path(p, sizeof p, "views", name) ||
         dataset_copy_file(idx, p, &e);
    fs_remove_tree(tmp);
    dataset_close(&ds);
    return rc;
}

/* A FUZZ_EXR_W x FUZZ_EXR_H view whose values encode x and y; the last column is empty. */
static int gen_pixels(dataset_pixels *px, int w, int h, int normals)
{
    ldir_err e = {0};
    if (dataset_pixels_alloc(px, w, h, normals, &e)) return 1;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w - 1; x++) {
            size_t k = (size_t)y * (size_t)w + (size_t)x;
            px->valid[k] = 1;
            px->depth[k] = 2.0f + 0.125f * (float)x;
            for (int c = 0; c < 3; c++) {
                px->rgb[3 * k + (size_t)c] = (float)(x + y + c) / (float)(w + h + 3);
                px->pos[3 * k + (size_t)c] = (float)(c == 0 ? x : c == 1 ? -y : 1);
                if (normals) px->nrm[3 * k + (size_t)c] = c == 2 ? 1.0f : 0.0f;
            }
        }
    return 0;
}

static int gen_exr(const char *name, int w, int h, int normals, img_write_opts o)
{
    dataset_pixels px;
    char p[1024];
    ldir_err e = {0};
    if (gen_pixels(&px, w, h, normals)) return 1;
    int rc = gen_path(p, sizeof p, "exr", name) || dataset_write_view(p, &px, &o, &e);
    if (rc) fprintf(stderr, "gen_corpus: %s: %s\n", name, e.msg);
    dataset_pixels_free(&px);
    return rc;
}

static int gen_rangemap(void)
{
    rangemap rm;
    ldir_err e = {0};
    char p[1024];
    if (rangemap_alloc(&rm, 2, 3, &e)) return 1;
    for (int k = 0; k < 6; k++) {
        rm.flag[k] = k != 4;
        rm.xyz[3 * k] = 0.1f * (float)(k % 3);
        rm.xyz[3 * k + 1] = -0.2f * (float)(k / 3);
        rm.xyz[3 * k + 2] = k == 4 ? (float)RANGEMAP_BACKGROUND_Z : 2.5f;
    }
    int rc = gen_path(p, sizeof p, "rangemap", "2x3.txt") || rangemap_write(p, &rm, &e);
    rangemap_free(&rm);
    unsigned char rgb[2 * 3 * 3];
    for (int k = 0; k < 18; k++) rgb[k] = (unsigned char)(k * 14);
    rc = rc || gen_path(p, sizeof p, "ppm", "3x2.ppm") || rangemap_ppm_write(p, 3, 2, rgb, &e);
    const char comment[] = "P6\n# made by hand\n1 1\n255\n\x10\x20\x30";
    return rc || gen_bytes("ppm", "comment.ppm", comment, sizeof comment - 1);
}

/* store: two views (8x4, 5x3) and three patches, one with an invalid pixel; normals on the
 * first two (one pixel unknown, the others on both octahedron halves), none on the third. */
static const float gen_store_nrm[3 * 6] = {0, 0, 1,  0.6f, 0, -0.8f,  0, 0, 0,
                                          0, 1, 0,  -0.48f, 0.6f, -0.64f,  -1, 0, 0};
static int gen_store(void)
{
    static const int vw[2] = {8, 5}, vh[2] = {4, 3};
    static const store_meta m[3] = {
        {.view = 0, .found_view = 0, .x0 = 0, .y0 = 0, .x1 = 2, .y1 = 2, .y_min = 0, .y_max = 0.5,
         .normal = gen_store_nrm},
        {.view = 1, .found_view = 0, .flags = STORE_F_MOVED, .x0 = 1, .y0 = 1, .x1 = 4, .y1 = 3,
         .y_min = -0.25, .y_max = 0.25, .normal = gen_store_nrm},
        {.view = 0, .found_view = 1, .flags = STORE_F_COVERAGE, .x0 = 7, .y0 = 3, .x1 = 8, .y1 = 4,
         .y_min = 1, .y_max = 1},
    };
    float rgb[3 * 6], depth[6];
    uint8_t valid[6];
    for (int k = 0; k < 6; k++) {
        valid[k] = k != 3;
        depth[k] = 1.5f + 0.25f * (float)k;
        for (int c = 0; c < 3; c++) rgb[3 * k + c] = (float)(10 * k + 70 * c) / 255.0f;
    }
    char p[1024];
    ldir_err e = {0};
    store_writer w;
    if (gen_path(p, sizeof p, "store", STORE_FILE) || store_writer_open(&w, p, 2, vw, vh, &e))
        return 1;
    for (int i = 0; i < 3; i++)
        if (store_writer_add(&w, &m[i], rgb, depth, valid, NULL, &e)) {
            store_writer_abort(&w);
            return 1;
        }
    return store_writer_close(&w, &e) != 0;
}

/* deep: a 6x3 deep image with 0..2 samples a pixel (tidy, opaque and not) and a camera, ZIPS and
 * uncompressed. */
static int gen_deep(void)
{
    enum { W = 6, H = 3 };
    uint32_t count[W * H], off[W * H + 1] = {0};
    float rgb[3 * 2 * W * H], a[2 * W * H], z[2 * W * H];
    for (int p = 0; p < W * H; p++) {
        count[p] = (uint32_t)((p * 5) % 3);
        off[p + 1] = off[p] + count[p];
        for (uint32_t k = off[p]; k < off[p + 1]; k++) {
            z[k] = 1.5f + 0.25f * (float)(k - off[p]) + 0.01f * (float)p;
            a[k] = k == off[p] ? 1.0f : 0.5f;
            for (int c = 0; c < 3; c++) rgb[3 * k + (uint32_t)c] = a[k] * (float)(p + c) / 24.0f;
        }
    }
    deepexr_image d = {.w = W, .h = H, .n = off[W * H], .count = count, .off = off, .rgb = rgb,
                       .a = a, .z = z, .has_cam = 1};
    char p[1024];
    ldir_err e = {0};
    if (cam_turntable(&d.c, 2.5, 0.25, 30.0, 50.0, W, H, &e)) return 1;
    int rc = gen_path(p, sizeof p, "deep", "zips.exr") || deepexr_write(p, &d, DEEPEXR_ZIPS, &e) ||
             gen_path(p, sizeof p, "deep", "none.exr") || deepexr_write(p, &d, DEEPEXR_NONE, &e);
    if (rc) fprintf(stderr, "gen_corpus: deep: %s\n", e.msg);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_corpus CORPUS_DIR\n");
        return 2;
    }
    gen_root = argv[1];
    img_write_opts zip = {0}, half = {.half_color = 1}, none = {.compression = 1},
                   piz = {.compression = 2};
    int rc = gen_params() || gen_lookup(1, "one.lut") || gen_lookup(2, "two.lut") ||
             gen_store() || gen_views(1, 4, "one.txt") || gen_views(2, 3, "two.txt") ||
             gen_exr("zip.exr", FUZZ_EXR_W, FUZZ_EXR_H, 0, zip) ||
             gen_exr("normals.exr", FUZZ_EXR_W, FUZZ_EXR_H, 1, none) ||
             gen_exr("half.exr", FUZZ_EXR_W, FUZZ_EXR_H, 0, half) ||
             gen_exr("piz.exr", FUZZ_EXR_W, FUZZ_EXR_H, 1, piz) || gen_rangemap() || gen_deep();
    return rc ? 1 : 0;
}
