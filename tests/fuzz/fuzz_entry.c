/* fuzz_entry.c: bytes -> one ldir reader, plus the checks a fuzzer cannot see for itself (the
 * reader headers' promises on refusal and on acceptance). See fuzz_entry.h. Shared by the libFuzzer
 * harnesses and tests/unit/test_fuzz_regress.c (which #includes this file). */
#include "fuzz_entry.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "capture/colmap.h"
#include "data/dataset.h"
#include "capture/rangemap.h"
#include "capture/transforms.h"
#include "core/alloc.h"
#include "core/err.h"
#include "core/frames.h"
#include "core/fsutil.h"
#include "data/lookup_table.h"
#include "image/exr_core.h"
#include "prep/params.h"
#include "data/store.h"
#include "render/deepexr.h"
#include "scene/path.h"
#include "scene/scene.h"

int fuzz_strict = 1;

static char fuzz_dir[512];  /* scratch folder, "" until first use */
static int fuzz_exr_ready;  /* views.txt of the EXR harness written and parsed */
static dataset fuzz_exr_ds; /* its one view */

void fuzz_cleanup(void)
{
    if (fuzz_exr_ready) dataset_close(&fuzz_exr_ds);
    fuzz_exr_ready = 0;
    if (fuzz_dir[0]) fs_remove_tree(fuzz_dir);
    fuzz_dir[0] = 0;
}

/* The scratch folder, made on first use. A machine without a writable temp folder cannot run the
 * file readers at all: that is the environment, not an input, so it aborts loudly. */
static const char *fuzz_scratch(void)
{
    if (fuzz_dir[0]) return fuzz_dir;
    const char *tmp = getenv("TMPDIR");
    if (!tmp || !tmp[0]) tmp = "/tmp";
    snprintf(fuzz_dir, sizeof fuzz_dir, "%s/ldir-fuzz.XXXXXX", tmp);
    if (!mkdtemp(fuzz_dir)) {
        perror("fuzz: mkdtemp");
        abort();
    }
    atexit(fuzz_cleanup);
    return fuzz_dir;
}

/* Write the input to SCRATCH/name; path[n] receives the full path. */
static void fuzz_put(const char *name, const uint8_t *data, size_t len, char *path, size_t n)
{
    snprintf(path, n, "%s/%s", fuzz_scratch(), name);
    FILE *f = fopen(path, "wb");
    LDIR_ASSERT(f != NULL);
    LDIR_ASSERT(len == 0 || fwrite(data, 1, len, f) == len);
    LDIR_ASSERT(fclose(f) == 0);
}

/* A refusal is a code in range, the same code in e, and a message "FILE[:LINE]: what" that starts
 * with the name the reader was given (err.h). */
static void fuzz_check_refusal(int rc, const ldir_err *e, const char *file)
{
    /* LDIR_FUZZ_VERBOSE=1: print every refusal (triage, checking the "FILE[:LINE]: ..." form) */
    static int verbose = -1;
    if (verbose < 0) verbose = getenv("LDIR_FUZZ_VERBOSE") != NULL;
    if (verbose) fprintf(stderr, "refused (%s): %s\n", err_name(rc), e->msg);
    LDIR_ASSERT(rc > 0 && rc < LDIR_E_COUNT);
    LDIR_ASSERT(e->code == rc);
    LDIR_ASSERT(e->msg[0] != 0);
    LDIR_ASSERT(memchr(e->msg, 0, sizeof e->msg) != NULL);
    size_t n = strlen(file);
    int named = strncmp(e->msg, file, n) == 0 && (e->msg[n] == ':' || e->msg[n] == ' ');
    if (!named && rc == LDIR_ENOMEM) {
        /* Known and reported (docs/fuzzing.md): some out-of-memory paths pass on a message made
         * without the file name. Only the replay's injected failures reach them; say so once. */
        static int told;
        if (!told++) fprintf(stderr, "fuzz: out-of-memory message without the file name: %s\n", e->msg);
        return;
    }
    LDIR_ASSERT(named);
}

/* A text reader must refuse or accept whatever the bytes are: hand it an exact-length copy (no
 * terminating NUL), so that ASan sees any read past the end. */
static char *fuzz_copy(const uint8_t *data, size_t len)
{
    char *t = malloc(len ? len : 1);
    LDIR_ASSERT(t != NULL);
    if (len) memcpy(t, data, len);
    return t;
}

int fuzz_scene(const uint8_t *data, size_t len)
{
    char *text = fuzz_copy(data, len);
    char name[600];
    snprintf(name, sizeof name, "%s/fuzz.scene", fuzz_scratch());
    scene s;
    ldir_err e = {0};
    int rc = scene_parse(name, text, len, &s, &e);
    free(text);
    if (rc) {
        fuzz_check_refusal(rc, &e, name);
        LDIR_ASSERT(s.prims == NULL && s.materials == NULL); /* scene.h: nothing left allocated */
        scene_free(&s);
        return rc;
    }
    LDIR_ASSERT(s.nprims >= 1 && s.nprims <= SCENE_MAX_PRIMS && s.prims);
    LDIR_ASSERT(s.nmaterials >= 0 && s.nmaterials <= SCENE_MAX_MATERIALS);
    LDIR_ASSERT(s.nrigs >= 1 && s.nrigs <= SCENE_MAX_RIGS);
    LDIR_ASSERT(memchr(s.name, 0, sizeof s.name) && memchr(s.path, 0, sizeof s.path));
    for (int i = 0; i < s.nprims; i++) {
        const scene_prim *p = &s.prims[i];
        LDIR_ASSERT(p->kind >= PRIM_SPHERE && p->kind <= PRIM_MESH);
        LDIR_ASSERT(p->material >= (p->kind == PRIM_MESH ? -1 : 0) && p->material < s.nmaterials);
    }
    for (int r = 0; r < s.nrigs; r++) {
        const scene_rig *g = &s.rigs[r];
        LDIR_ASSERT(g->radius > 0 && isfinite(g->radius) && isfinite(g->height));
        LDIR_ASSERT(g->fov > 0 && g->fov < 180);
        LDIR_ASSERT(g->w >= 1 && g->h >= 1 && g->w <= CAM_MAX_RES && g->h <= CAM_MAX_RES);
        LDIR_ASSERT(g->dense >= 1 && g->dense <= SCENE_MAX_DENSE && g->sparse_every >= 1);
    }
    LDIR_ASSERT(s.ambient >= 0 && s.ambient <= 1);
    LDIR_ASSERT(s.walk.inner < s.walk.outer);
    scene_free(&s);
    scene_free(&s); /* scene.h: may be called twice */
    return 0;
}

int fuzz_path(const uint8_t *data, size_t len)
{
    char *text = fuzz_copy(data, len);
    campath p;
    ldir_err e = {0};
    int rc = path_parse("fuzz.path", text, len, &p, &e);
    free(text);
    if (rc) {
        fuzz_check_refusal(rc, &e, "fuzz.path");
        LDIR_ASSERT(p.frames == NULL && p.nframes == 0);
        return rc;
    }
    LDIR_ASSERT(p.nframes >= 1 && p.nframes <= PATH_MAX_FRAMES && p.frames);
    LDIR_ASSERT(p.w >= 1 && p.h >= 1 && p.w <= CAM_MAX_RES && p.h <= CAM_MAX_RES);
    /* path.h: every frame's camera was validated at load, so these cannot fail */
    const long ks[2] = {0, p.nframes - 1};
    for (int i = 0; i < 2; i++) {
        cam c;
        ldir_err ce = {0};
        LDIR_ASSERT(path_camera(&p, ks[i], 0, 0, &c, &ce) == 0);
        LDIR_ASSERT(c.w == p.w && c.h == p.h);
        /* one side given: the other follows the aspect ratio, which may push it past
         * CAM_MAX_RES (a bad override, path.h); otherwise it must work */
        double h7 = floor(7.0 * p.h / p.w + 0.5), w5 = floor(5.0 * p.w / p.h + 0.5);
        int rc7 = path_camera(&p, ks[i], 7, 0, &c, &ce);
        if (h7 <= CAM_MAX_RES) LDIR_ASSERT(rc7 == 0 && c.w == 7 && c.h == (h7 < 1 ? 1 : (int)h7));
        else LDIR_ASSERT(rc7 != 0);
        int rc5 = path_camera(&p, ks[i], 0, 5, &c, &ce);
        if (w5 <= CAM_MAX_RES) LDIR_ASSERT(rc5 == 0 && c.h == 5 && c.w == (w5 < 1 ? 1 : (int)w5));
        else LDIR_ASSERT(rc5 != 0);
    }
    ldir_err ce = {0};
    cam c;
    LDIR_ASSERT(path_camera(&p, p.nframes, 0, 0, &c, &ce) == LDIR_ERANGE);
    LDIR_ASSERT(path_camera(&p, -1, 0, 0, &c, &ce) == LDIR_ERANGE);
    path_free(&p);
    return 0;
}

int fuzz_params(const uint8_t *data, size_t len)
{
    char *text = fuzz_copy(data, len);
    prep_params p;
    params_defaults(&p);
    ldir_err e = {0};
    int rc = params_parse_mem("fuzz.params", text, len, &p, &e);
    free(text);
    if (rc) {
        fuzz_check_refusal(rc, &e, "fuzz.params");
        LDIR_ASSERT(rc == LDIR_ESYNTAX || rc == LDIR_ERANGE || rc == LDIR_ENOMEM ||
                    rc == LDIR_EFORMAT);
        return rc;
    }
    /* params.h: whatever the parser accepts is in range */
    ldir_err ve = {0};
    LDIR_ASSERT(params_validate(&p, "fuzz", &ve) == 0);
    return 0;
}

/* Queries on an accepted table must stay inside it: every listed id < npatch, ascending. */
static void fuzz_lookup_queries(const lookup_set *L)
{
    static const double pos[][4] = {
        /* y_lo, y_hi, r, az */
        {0, 0, 0, 0},       {-1e9, 1e9, 1e9, 7},  {0.5, 0.25, 3, -1},
        {-2, 2, 2.5, 3.14}, {1e300, 1e300, -5, 1e6}, {0, 1, 1e-300, 6.283185307179586},
    };
    for (size_t k = 0; k < sizeof pos / sizeof pos[0]; k++) {
        lookup_result q;
        lookup_query(L, pos[k][0], pos[k][1], pos[k][2], pos[k][3], &q);
        if (L->ncircle == 0) continue;
        LDIR_ASSERT(q.circle < L->ncircle);
        const lookup_table *t = &L->circles[q.circle];
        LDIR_ASSERT(q.band0 <= q.band1 && q.band1 <= t->nband);
        LDIR_ASSERT(q.ir < t->nr && q.ith < t->nth);
        for (uint32_t b = q.band0; b < q.band1; b++) {
            uint32_t n;
            const uint32_t *ids = lookup_list(L, &q, b, &n);
            for (uint32_t i = 0; i < n; i++) {
                LDIR_ASSERT(ids[i] < L->npatch);
                LDIR_ASSERT(i == 0 || ids[i] > ids[i - 1]);
            }
        }
        lookup_query_xz(L, pos[k][0], pos[k][1], pos[k][2], pos[k][3], &q);
        LDIR_ASSERT(q.circle < L->ncircle);
    }
}

int fuzz_lookup(const uint8_t *data, size_t len)
{
    lookup_set L;
    ldir_err e = {0};
    int rc = lookup_decode(data, len, "fuzz.lut", 0, &L, &e);
    /* the file reader must agree with the memory one */
    char path[600];
    fuzz_put("fuzz.lut", data, len, path, sizeof path);
    lookup_set F;
    ldir_err fe = {0};
    int frc = lookup_read(path, 0, &F, &fe);
    if (fuzz_strict) LDIR_ASSERT(frc == rc);
    if (frc) {
        fuzz_check_refusal(frc, &fe, path);
        LDIR_ASSERT(F.circles == NULL && F.ncircle == 0);
    }
    lookup_set_free(&F);
    if (rc) {
        fuzz_check_refusal(rc, &e, "fuzz.lut");
        LDIR_ASSERT(L.circles == NULL && L.ncircle == 0); /* lookup.h: left empty */
        return rc;
    }
    LDIR_ASSERT(L.ncircle >= 1 && L.ncircle <= LOOKUP_MAX_CIRCLES);
    fuzz_lookup_queries(&L);
    if (fuzz_strict) {
        /* encode -> decode -> encode: the first encoding is canonical, so it must reproduce */
        uint8_t *b1 = NULL, *b2 = NULL;
        size_t n1 = 0, n2 = 0;
        lookup_set R;
        LDIR_ASSERT(lookup_encode(&L, &b1, &n1, &e) == 0);
        LDIR_ASSERT(lookup_decode(b1, n1, "re-encoded", L.npatch, &R, &e) == 0);
        LDIR_ASSERT(lookup_encode(&R, &b2, &n2, &e) == 0);
        LDIR_ASSERT(n1 == n2 && memcmp(b1, b2, n1) == 0);
        LDIR_ASSERT(R.ncircle == L.ncircle && R.npatch == L.npatch);
        lookup_set_free(&R);
        ldir_free(b1);
        ldir_free(b2);
    }
    lookup_set_free(&L);
    lookup_set_free(&L); /* idempotent, like every _free here */
    return 0;
}

/* Two readings of an index must agree value for value (%.17g round trip, dataset.h). */
static void fuzz_same_index(const dataset *a, const dataset *b)
{
    LDIR_ASSERT(a->ncircles == b->ncircles && a->nviews == b->nviews && a->nsparse == b->nsparse);
    LDIR_ASSERT(a->has_source == b->has_source && a->views_only == b->views_only);
    for (int k = 0; a->has_source && k < 16; k++)
        LDIR_ASSERT(a->source.m[k / 4][k % 4] == b->source.m[k / 4][k % 4]);
    for (int c = 0; c < a->ncircles; c++)
        LDIR_ASSERT(memcmp(&a->circles[c], &b->circles[c], sizeof a->circles[c]) == 0 ||
                    (a->circles[c].radius == b->circles[c].radius &&
                     a->circles[c].height == b->circles[c].height &&
                     a->circles[c].dense == b->circles[c].dense &&
                     a->circles[c].sparse_every == b->circles[c].sparse_every));
    for (int i = 0; i < a->nviews; i++) {
        const dataset_view *u = &a->views[i], *v = &b->views[i];
        LDIR_ASSERT(u->id == v->id && u->circle == v->circle && u->sparse == v->sparse);
        LDIR_ASSERT(u->azimuth == v->azimuth && strcmp(u->file, v->file) == 0);
        LDIR_ASSERT(u->cam.w == v->cam.w && u->cam.h == v->cam.h && u->cam.fx == v->cam.fx &&
                    u->cam.fy == v->cam.fy && u->cam.cx == v->cam.cx && u->cam.cy == v->cam.cy);
        for (int k = 0; k < 16; k++) LDIR_ASSERT(u->cam.w2c.m[k / 4][k % 4] == v->cam.w2c.m[k / 4][k % 4]);
    }
}

int fuzz_views(const uint8_t *data, size_t len)
{
    char path[600], back[600];
    fuzz_put("views.txt", data, len, path, sizeof path);
    dataset ds;
    ldir_err e = {0};
    int rc = dataset_read_index(path, DATASET_MAGIC, &ds, &e);
    if (rc) {
        fuzz_check_refusal(rc, &e, path);
        LDIR_ASSERT(ds.views == NULL && ds.nviews == 0);
        return rc;
    }
    LDIR_ASSERT(ds.ncircles >= 1 && ds.ncircles <= SCENE_MAX_RIGS);
    LDIR_ASSERT(ds.nviews >= 1 && ds.nviews <= DATASET_MAX_VIEWS && ds.views);
    LDIR_ASSERT(ds.nsparse >= 0 && ds.nsparse <= ds.nviews);
    for (int i = 0; i < ds.nviews; i++) {
        const dataset_view *v = &ds.views[i];
        LDIR_ASSERT(v->id == i && v->circle >= 0 && v->circle < ds.ncircles);
        LDIR_ASSERT(v->azimuth >= 0 && v->azimuth < 360);
        LDIR_ASSERT(v->cam.w >= 1 && v->cam.h >= 1 && v->cam.fx > 0 && v->cam.fy > 0);
        LDIR_ASSERT(v->file[0] != '/' && strstr(v->path, v->file) != NULL);
    }
    if (fuzz_strict) {
        /* the grammar round trip, as version 1 (poses.txt's): writing views.txt sums the view
         * files, which a fuzzed index only names */
        snprintf(back, sizeof back, "%s/views-back.txt", fuzz_scratch());
        dataset rt;
        LDIR_ASSERT(dataset_write_index(back, DATASET_POSES_MAGIC, &ds, &e) == 0);
        LDIR_ASSERT(dataset_read_index(back, DATASET_POSES_MAGIC, &rt, &e) == 0);
        fuzz_same_index(&ds, &rt);
        dataset_close(&rt);
    }
    dataset_close(&ds);
    return 0;
}

int fuzz_rangemap(const uint8_t *data, size_t len)
{
    char path[600], back[600];
    fuzz_put("0000.txt", data, len, path, sizeof path);
    rangemap rm;
    ldir_err e = {0};
    int rc = rangemap_read(path, &rm, &e);
    if (rc) {
        fuzz_check_refusal(rc, &e, path);
        LDIR_ASSERT(rm.flag == NULL && rm.xyz == NULL);
        return rc;
    }
    LDIR_ASSERT(rm.rows >= 1 && rm.cols >= 1 && rm.rows <= CAM_MAX_RES && rm.cols <= CAM_MAX_RES);
    size_t npx = (size_t)rm.rows * (size_t)rm.cols;
    for (size_t k = 0; k < npx; k++) {
        LDIR_ASSERT(rm.flag[k] == 0 || rm.flag[k] == 1);
        for (int c = 0; c < 3; c++) LDIR_ASSERT(isfinite(rm.xyz[3 * k + (size_t)c]));
    }
    if (fuzz_strict) {
        /* rangemap.h: %.9g, so floats read back bit-exact */
        snprintf(back, sizeof back, "%s/back.txt", fuzz_scratch());
        rangemap rt;
        LDIR_ASSERT(rangemap_write(back, &rm, &e) == 0);
        LDIR_ASSERT(rangemap_read(back, &rt, &e) == 0);
        LDIR_ASSERT(rt.rows == rm.rows && rt.cols == rm.cols);
        LDIR_ASSERT(memcmp(rt.flag, rm.flag, npx) == 0);
        LDIR_ASSERT(memcmp(rt.xyz, rm.xyz, 3 * npx * sizeof *rm.xyz) == 0);
        rangemap_free(&rt);
    }
    rangemap_free(&rm);
    return 0;
}

int fuzz_ppm(const uint8_t *data, size_t len)
{
    char path[600], back[600];
    fuzz_put("0000.ppm", data, len, path, sizeof path);
    int w = -1, h = -1;
    unsigned char *rgb = NULL;
    ldir_err e = {0};
    int rc = rangemap_ppm_read(path, &w, &h, &rgb, &e);
    if (rc) {
        fuzz_check_refusal(rc, &e, path);
        LDIR_ASSERT(rgb == NULL);
        return rc;
    }
    LDIR_ASSERT(w >= 1 && h >= 1 && w <= CAM_MAX_RES && h <= CAM_MAX_RES && rgb);
    size_t n = (size_t)w * (size_t)h * 3;
    LDIR_ASSERT(n < len && memcmp(rgb, data + len - n, n) == 0); /* the pixels end the file */
    if (fuzz_strict) {
        snprintf(back, sizeof back, "%s/back.ppm", fuzz_scratch());
        int w2, h2;
        unsigned char *rgb2 = NULL;
        LDIR_ASSERT(rangemap_ppm_write(back, w, h, rgb, &e) == 0);
        LDIR_ASSERT(rangemap_ppm_read(back, &w2, &h2, &rgb2, &e) == 0);
        LDIR_ASSERT(w2 == w && h2 == h && memcmp(rgb, rgb2, n) == 0);
        ldir_free(rgb2);
    }
    ldir_free(rgb);
    return 0;
}

/* views.txt of the EXR harness: one circle, one FUZZ_EXR_W x FUZZ_EXR_H view at azimuth 0; version
 * 1, without checksums, so that every input reaches the decoder (a checksum would stop it). */
static void fuzz_exr_setup(void)
{
    if (fuzz_exr_ready) return;
    char path[600], dir[600];
    snprintf(dir, sizeof dir, "%s/exr/dense", fuzz_scratch());
    ldir_err e = {0};
    LDIR_ASSERT(fs_mkdirs(dir, &e) == 0);
    snprintf(path, sizeof path, "%s/exr/%s", fuzz_scratch(), DATASET_INDEX);
    char text[1024];
    snprintf(text, sizeof text,
             "%s %d\ncircles 1\ncircle 0 2 0 1 1\nviews 1\n"
             "view 0 sparse 0 0 %d %d 10 10 %g %g 1 0 0 0 0 -1 0 0 0 0 -1 2 0 0 0 1 dense/0000.exr\n",
             DATASET_MAGIC, DATASET_VERSION_MIN, FUZZ_EXR_W, FUZZ_EXR_H, FUZZ_EXR_W / 2.0,
             FUZZ_EXR_H / 2.0);
    LDIR_ASSERT(fs_write_atomic(path, text, strlen(text), &e) == 0);
    LDIR_ASSERT(dataset_read_index(path, DATASET_MAGIC, &fuzz_exr_ds, &e) == 0);
    fuzz_exr_ready = 1;
}

int fuzz_exr(const uint8_t *data, size_t len)
{
    /* the replay's allocation-failure pass runs every input once normally first, so the set-up's
     * own allocations never meet an injected failure */
    fuzz_exr_setup();
    char path[600];
    fuzz_put("exr/dense/0000.exr", data, len, path, sizeof path);
    LDIR_ASSERT(strcmp(path, fuzz_exr_ds.views[0].path) == 0);
    dataset_pixels px;
    ldir_err e = {0};
    int rc = dataset_load_view(&fuzz_exr_ds, 0, &px, &e);
    if (rc) {
        fuzz_check_refusal(rc, &e, path);
        LDIR_ASSERT(px.rgb == NULL && px.valid == NULL && px.depth == NULL && px.pos == NULL &&
                    px.nrm == NULL);
        return rc;
    }
    LDIR_ASSERT(px.w == FUZZ_EXR_W && px.h == FUZZ_EXR_H);
    for (int k = 0; k < px.w * px.h; k++) {
        LDIR_ASSERT(px.valid[k] == 0 || px.valid[k] == 1);
        if (!px.valid[k]) {
            LDIR_ASSERT(px.depth[k] == 0 && px.rgb[3 * k] == 0 && px.pos[3 * k] == 0);
            continue;
        }
        LDIR_ASSERT(px.depth[k] > 0 && isfinite(px.depth[k]));
        for (int c = 0; c < 3; c++)
            LDIR_ASSERT(isfinite(px.rgb[3 * k + c]) && isfinite(px.pos[3 * k + c]) &&
                        (!px.nrm || isfinite(px.nrm[3 * k + c])));
    }
    dataset_pixels_free(&px);
    return 0;
}

/* deepexr_read: an accepted image has consistent counts and offsets; written back (ZIPS) and read
 * again it is the same, bit for bit (FLOAT channels; HALF ones were widened exactly). */
int fuzz_deep(const uint8_t *data, size_t len)
{
    char path[600], back[600];
    fuzz_put("deep.exr", data, len, path, sizeof path);
    deepexr_image d;
    ldir_err e = {0};
    int rc = deepexr_read(path, &d, &e);
    if (rc) {
        fuzz_check_refusal(rc, &e, path);
        LDIR_ASSERT(d.count == NULL && d.off == NULL && d.rgb == NULL && d.a == NULL && d.z == NULL);
        return rc;
    }
    LDIR_ASSERT(d.w >= 1 && d.h >= 1 && d.w <= CAM_MAX_RES && d.h <= CAM_MAX_RES);
    LDIR_ASSERT(d.n <= DEEPEXR_MAX_SAMPLES);
    size_t npx = (size_t)d.w * (size_t)d.h;
    LDIR_ASSERT(d.off[0] == 0 && d.off[npx] == d.n);
    for (size_t p = 0; p < npx; p++) LDIR_ASSERT(d.off[p + 1] - d.off[p] == d.count[p]);
    if (fuzz_strict) {
        snprintf(back, sizeof back, "%s/deep-back.exr", fuzz_scratch());
        deepexr_image r;
        LDIR_ASSERT(deepexr_write(back, &d, DEEPEXR_ZIPS, &e) == 0);
        LDIR_ASSERT(deepexr_read(back, &r, &e) == 0);
        LDIR_ASSERT(r.w == d.w && r.h == d.h && r.n == d.n && r.has_cam == d.has_cam);
        LDIR_ASSERT(memcmp(r.count, d.count, npx * sizeof *d.count) == 0);
        if (d.n) {
            LDIR_ASSERT(memcmp(r.rgb, d.rgb, 3 * d.n * sizeof *d.rgb) == 0);
            LDIR_ASSERT(memcmp(r.a, d.a, d.n * sizeof *d.a) == 0);
            LDIR_ASSERT(memcmp(r.z, d.z, d.n * sizeof *d.z) == 0);
        }
        deepexr_free(&r);
    }
    deepexr_free(&d);
    return 0;
}

/* An image the core EXR reader accepted keeps exr_core.h's promises: a size within the limit,
 * 1..IMG_MAX_CH distinct non-empty channel names; the probe agrees with the read. */
static void fuzz_exrcore_accepted(const img *im, const img *probe, size_t max_pixels)
{
    LDIR_ASSERT(im->w >= 1 && im->h >= 1 && im->w <= EXRC_MAX_SIDE && im->h <= EXRC_MAX_SIDE);
    LDIR_ASSERT((size_t)im->w * (size_t)im->h <= max_pixels && im->px != NULL);
    LDIR_ASSERT(im->nch >= 1 && im->nch <= IMG_MAX_CH);
    LDIR_ASSERT(probe->w == im->w && probe->h == im->h && probe->nch == im->nch && probe->px == NULL);
    for (int c = 0; c < im->nch; c++) {
        LDIR_ASSERT(im->ch[c][0] != 0 && memchr(im->ch[c], 0, IMG_CHNAME) != NULL);
        LDIR_ASSERT(strcmp(im->ch[c], probe->ch[c]) == 0);
        for (int d = 0; d < c; d++) LDIR_ASSERT(strcmp(im->ch[c], im->ch[d]) != 0);
    }
}

/* Written back as float and read again: the same names in the same order, the same bits. */
static void fuzz_exrcore_round_trip(const img *im)
{
    char path[600];
    snprintf(path, sizeof path, "%s/exrcore/back.exr", fuzz_scratch());
    ldir_err e = {0};
    LDIR_ASSERT(exrc_write(path, im, NULL, &e) == 0);
    img back;
    LDIR_ASSERT(exrc_read(path, &back, 0, &e) == 0);
    LDIR_ASSERT(back.w == im->w && back.h == im->h && back.nch == im->nch);
    for (int c = 0; c < im->nch; c++) LDIR_ASSERT(strcmp(back.ch[c], im->ch[c]) == 0);
    LDIR_ASSERT(memcmp(back.px, im->px, (size_t)im->w * (size_t)im->h * (size_t)im->nch * sizeof(float)) == 0);
    img_free(&back);
}

#define FUZZ_EXRCORE_MAX_PIXELS 4096

int fuzz_exrcore(const uint8_t *data, size_t len)
{
    char path[600], dir[600];
    snprintf(dir, sizeof dir, "%s/exrcore", fuzz_scratch());
    ldir_err e = {0};
    LDIR_ASSERT(fs_mkdirs(dir, &e) == 0);
    fuzz_put("exrcore/in.exr", data, len, path, sizeof path);
    img probe, im;
    int rp = exrc_probe(path, &probe, &e);
    if (rp > 0) fuzz_check_refusal(rp, &e, path);
    LDIR_ASSERT(rp > 0 || rp == 0 || rp == EXRC_OTHER);
    if (rp) LDIR_ASSERT(probe.px == NULL && probe.nch == 0);
    memset(&e, 0, sizeof e);
    double m[16];
    int rm = exrc_read_matrix(path, "worldToCamera", m, &e);
    if (rm > 0) fuzz_check_refusal(rm, &e, path);
    memset(&e, 0, sizeof e);
    int rc = exrc_read(path, &im, FUZZ_EXRCORE_MAX_PIXELS, &e);
    if (rc == EXRC_OTHER) { /* left to OpenImageIO, as the probe said */
        LDIR_ASSERT(im.px == NULL && rp == EXRC_OTHER);
        return 0;
    }
    if (rc) {
        fuzz_check_refusal(rc, &e, path);
        LDIR_ASSERT(im.px == NULL);
        return rc;
    }
    LDIR_ASSERT(rp == 0);
    fuzz_exrcore_accepted(&im, &probe, FUZZ_EXRCORE_MAX_PIXELS);
    if (fuzz_strict) fuzz_exrcore_round_trip(&im);
    img_free(&im);
    return 0;
}

#define FUZZ_UNIT_TOL 1e-5 /* |n| - 1 of a decoded store normal (float), and a re-encoded one's drift */

/* Every patch of an accepted store loads or is refused cleanly; what loads keeps store.h's
 * promises. Returns how many loaded. */
static uint32_t fuzz_store_patches(const store *s, store_patch *keep, uint32_t nkeep)
{
    uint32_t ok = 0;
    for (uint32_t i = 0; i < s->npatch; i++) {
        store_patch p;
        ldir_err e = {0};
        int rc = store_load_patch(s, i, &p, &e);
        if (rc) {
            fuzz_check_refusal(rc, &e, s->path);
            LDIR_ASSERT(p.rgb == NULL && p.depth == NULL && p.valid == NULL && p.normal == NULL);
            continue;
        }
        LDIR_ASSERT((p.normal != NULL) == ((s->flags & STORE_FLAG_NORMALS) != 0));
        ok++;
        LDIR_ASSERT(p.id == i && p.view < s->nview && p.found_view < s->nview);
        LDIR_ASSERT(p.x0 >= 0 && p.x0 < p.x1 && (uint32_t)p.x1 <= s->view_w[p.view]);
        LDIR_ASSERT(p.y0 >= 0 && p.y0 < p.y1 && (uint32_t)p.y1 <= s->view_h[p.view]);
        LDIR_ASSERT(p.w == p.x1 - p.x0 && p.h == p.y1 - p.y0);
        LDIR_ASSERT(isfinite(p.y_min) && isfinite(p.y_max) && p.y_min <= p.y_max);
        for (size_t k = 0; k < (size_t)p.w * (size_t)p.h; k++) {
            LDIR_ASSERT(p.valid[k] == 0 || p.valid[k] == 1);
            for (int c = 0; c < 3; c++)
                LDIR_ASSERT(p.rgb[3 * k + (size_t)c] >= 0 && p.rgb[3 * k + (size_t)c] <= 1);
            if (p.valid[k]) LDIR_ASSERT(isfinite(p.depth[k]) && p.depth[k] > 0);
            if (!p.normal) continue;
            const float *n = p.normal + 3 * k;
            const double l = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
            LDIR_ASSERT(l == 0 || (p.valid[k] && fabs(l - 1) < FUZZ_UNIT_TOL)); /* unit, or unknown */
        }
        if (keep && i < nkeep) keep[i] = p;
        else store_patch_free(&p);
    }
    return ok;
}

/* Write the loadable patches of s again and check that they read back equal. */
static void fuzz_store_roundtrip(const store *s)
{
    uint32_t n = s->npatch < 64 ? s->npatch : 64; /* bounded work per input */
    store_patch *p = calloc(n ? n : 1, sizeof *p);
    int *vw = malloc(sizeof *vw * s->nview), *vh = malloc(sizeof *vh * s->nview);
    LDIR_ASSERT(p && vw && vh);
    for (uint32_t v = 0; v < s->nview; v++) {
        vw[v] = (int)s->view_w[v];
        vh[v] = (int)s->view_h[v];
    }
    fuzz_store_patches(s, p, n);
    char path[600];
    snprintf(path, sizeof path, "%s/back.bin", fuzz_scratch());
    store_writer w;
    ldir_err e = {0};
    LDIR_ASSERT(store_writer_open(&w, path, s->nview, vw, vh, &e) == 0);
    uint32_t nw = 0, from[64];
    for (uint32_t i = 0; i < n; i++) {
        if (!p[i].rgb) continue;
        store_meta m = {.view = p[i].view, .found_view = p[i].found_view, .flags = p[i].flags,
                        .x0 = p[i].x0, .y0 = p[i].y0, .x1 = p[i].x1, .y1 = p[i].y1,
                        .y_min = p[i].y_min, .y_max = p[i].y_max, .normal = p[i].normal};
        uint32_t id;
        LDIR_ASSERT(store_writer_add(&w, &m, p[i].rgb, p[i].depth, p[i].valid, &id, &e) == 0);
        LDIR_ASSERT(id == nw);
        from[nw++] = i;
    }
    LDIR_ASSERT(store_writer_close(&w, &e) == 0);
    store r;
    LDIR_ASSERT(store_open_file(path, &r, &e) == 0);
    LDIR_ASSERT(r.nview == s->nview && r.npatch == nw);
    for (uint32_t j = 0; j < nw; j++) {
        const store_patch *a = &p[from[j]];
        store_patch b;
        LDIR_ASSERT(store_load_patch(&r, j, &b, &e) == 0);
        LDIR_ASSERT(b.view == a->view && b.found_view == a->found_view && b.flags == a->flags);
        LDIR_ASSERT(b.x0 == a->x0 && b.y0 == a->y0 && b.x1 == a->x1 && b.y1 == a->y1);
        LDIR_ASSERT(b.y_min == a->y_min && b.y_max == a->y_max);
        size_t np = (size_t)a->w * (size_t)a->h;
        LDIR_ASSERT(memcmp(a->valid, b.valid, np) == 0);
        LDIR_ASSERT(memcmp(a->rgb, b.rgb, 3 * np * sizeof *a->rgb) == 0);
        LDIR_ASSERT(memcmp(a->depth, b.depth, np * sizeof *a->depth) == 0);
        /* normals: the writer always stores them; a decoded one encodes to the same point (on the
         * octahedron's folded seam possibly as its mirror code), unknown stays unknown */
        LDIR_ASSERT(b.normal != NULL);
        for (size_t k = 0; k < np; k++) {
            static const float none[3] = {0, 0, 0};
            const float *an = a->normal ? a->normal + 3 * k : none, *bn = b.normal + 3 * k;
            const int unknown = an[0] == 0 && an[1] == 0 && an[2] == 0;
            for (int c = 0; c < 3; c++)
                LDIR_ASSERT(unknown ? bn[c] == 0 : fabsf(an[c] - bn[c]) < FUZZ_UNIT_TOL);
        }
        store_patch_free(&b);
    }
    store_close(&r);
    for (uint32_t i = 0; i < n; i++)
        if (p[i].rgb) store_patch_free(&p[i]);
    free(p);
    free(vw);
    free(vh);
}

int fuzz_store(const uint8_t *data, size_t len)
{
    char path[600];
    fuzz_put("patches.bin", data, len, path, sizeof path);
    store s;
    ldir_err e = {0};
    int rc = store_open_file(path, &s, &e);
    if (rc) {
        fuzz_check_refusal(rc, &e, path);
        LDIR_ASSERT(s.index == NULL && s.view_w == NULL && s.npatch == 0);
        store_close(&s); /* store.h: still safe */
        return rc;
    }
    LDIR_ASSERT(s.nview >= 1 && s.nview <= STORE_MAX_VIEWS && s.npatch <= STORE_MAX_PATCHES);
    LDIR_ASSERT(s.file_size == len);
    if (fuzz_strict) fuzz_store_roundtrip(&s);
    else fuzz_store_patches(&s, NULL, 0);
    store_close(&s);
    return 0;
}

/* An accepted import set keeps import.h's promises: named views, sizes and intrinsics in range,
 * rigid poses, paths. */
static void fuzz_check_import_set_cams(const import_set *s)
{
    LDIR_ASSERT(s->n >= 1 && s->n <= DATASET_MAX_VIEWS && s->v);
    for (int i = 0; i < s->n; i++) {
        const import_view *v = &s->v[i];
        LDIR_ASSERT(v->name[0]);
        LDIR_ASSERT(v->cam.w >= 1 && v->cam.w <= CAM_MAX_RES && v->cam.h >= 1 && v->cam.h <= CAM_MAX_RES);
        LDIR_ASSERT(isfinite(v->cam.fx) && v->cam.fx > 0 && isfinite(v->cam.fy) && v->cam.fy > 0);
        LDIR_ASSERT(isfinite(v->cam.cx) && isfinite(v->cam.cy));
        const m4 *m = &v->cam.w2c;
        for (int a = 0; a < 3; a++) {
            LDIR_ASSERT(isfinite(m->m[a][3]));
            for (int b = 0; b < 3; b++) {
                double d = 0;
                for (int k = 0; k < 3; k++) d += m->m[a][k] * m->m[b][k];
                LDIR_ASSERT(fabs(d - (a == b)) < 1e-9);
            }
        }
        const m4 id = m4_mul(v->cam.w2c, v->cam.c2w);
        for (int a = 0; a < 3; a++) LDIR_ASSERT(fabs(id.m[a][a] - 1) < 1e-9);
    }
}

/* An import set also says where each view's colour and depth are. */
static void fuzz_check_import_set(const import_set *s)
{
    fuzz_check_import_set_cams(s);
    for (int i = 0; i < s->n; i++) LDIR_ASSERT(s->v[i].color[0] && s->v[i].depth[0]);
}

/* transforms.h: w and h of a frame without them (the colour image's, here always 8x4). */
static int fuzz_probe_8x4(void *ctx, const import_set *s, const import_view *v, int *w, int *h,
                          ldir_err *e)
{
    (void)ctx;
    (void)s;
    (void)v;
    (void)e;
    *w = FUZZ_EXR_W;
    *h = FUZZ_EXR_H;
    return 0;
}

int fuzz_transforms(const uint8_t *data, size_t len)
{
    char *text = fuzz_copy(data, len);
    import_set s;
    ldir_err e = {0};
    /* as a camera path first (no file fields needed), then as an import */
    int rc = transforms_parse(text, len, "fuzz/transforms.json", "fuzz", fuzz_probe_8x4, NULL,
                              TRANSFORMS_CAMERAS, &s, &e);
    if (rc) fuzz_check_refusal(rc, &e, "fuzz/transforms.json");
    else {
        fuzz_check_import_set_cams(&s);
        import_set_free(&s);
    }
    e = (ldir_err){0};
    rc = transforms_parse(text, len, "fuzz/transforms.json", "fuzz", fuzz_probe_8x4, NULL, 0, &s, &e);
    free(text);
    if (rc) {
        fuzz_check_refusal(rc, &e, "fuzz/transforms.json");
        LDIR_ASSERT(s.v == NULL && s.n == 0);
        return rc;
    }
    fuzz_check_import_set(&s);
    for (int i = 0; i < s.n; i++)
        LDIR_ASSERT(strncmp(s.v[i].color, "fuzz/", 5) == 0 || s.v[i].color[0] == '/');
    import_set_free(&s);
    return 0;
}

/* The input is cameras.txt, a line "=", then images.txt; without that line, the images.txt of
 * one camera "1 PINHOLE 8 4 4 4 4 2". */
int fuzz_colmap(const uint8_t *data, size_t len)
{
    static const char one_cam[] = "1 PINHOLE 8 4 4 4 4 2\n";
    const char *cams = one_cam, *imgs = (const char *)data;
    size_t ncams = sizeof one_cam - 1, nimgs = len;
    for (size_t k = 0; k + 3 <= len; k++)
        if ((k == 0 || data[k - 1] == '\n') && data[k] == '=' && data[k + 1] == '\n') {
            cams = (const char *)data;
            ncams = k;
            imgs = (const char *)data + k + 2;
            nimgs = len - k - 2;
            break;
        }
    char *ct = fuzz_copy((const uint8_t *)cams, ncams), *it = fuzz_copy((const uint8_t *)imgs, nimgs);
    import_set s;
    ldir_err e = {0};
    int rc = colmap_parse(ct, ncams, "fuzz/m/cameras.txt", it, nimgs, "fuzz/m/images.txt", "fuzz", &s, &e);
    free(ct);
    free(it);
    if (rc) {
        const int cam_side = strncmp(e.msg, "fuzz/m/cameras.txt", 18) == 0;
        fuzz_check_refusal(rc, &e, cam_side ? "fuzz/m/cameras.txt" : "fuzz/m/images.txt");
        LDIR_ASSERT(s.v == NULL && s.n == 0);
        return rc;
    }
    fuzz_check_import_set(&s);
    import_set_free(&s);
    return 0;
}

/* A frame spec, then after the first newline a frame pattern (frames.h): the spec parses to an
 * ascending, distinct, bounded list or is refused with a message; the pattern names every frame
 * of it (or the first thousand) or is refused. */
int fuzz_frames(const uint8_t *data, size_t len)
{
    /* frames.h takes C strings (the command line's): a NUL-terminated copy */
    char *text = malloc(len + 1);
    LDIR_ASSERT(text != NULL);
    if (len) memcpy(text, data, len);
    text[len] = 0;
    char *nl = strchr(text, '\n');
    const char *pattern = nl ? nl + 1 : "f.####.exr";
    if (nl) *nl = 0;
    frame_list L;
    ldir_err e = {0};
    int rc = frames_parse(text, &L, &e);
    if (rc) {
        fuzz_check_refusal(rc, &e, "frames");
        LDIR_ASSERT(L.k == NULL && L.n == 0);
        free(text);
        return rc;
    }
    LDIR_ASSERT(L.n >= 1 && L.n <= FRAMES_MAX_COUNT && L.k);
    for (long i = 0; i < L.n; i++) {
        LDIR_ASSERT(L.k[i] >= 0 && L.k[i] <= FRAMES_MAX_NUMBER);
        if (i) LDIR_ASSERT(L.k[i] > L.k[i - 1]);
    }
    for (long i = 0; i < L.n && i < 1000; i++) {
        char name[256];
        ldir_err ne = {0};
        if (frames_name(pattern, L.k[i], name, sizeof name, &ne) == 0) LDIR_ASSERT(memchr(name, 0, sizeof name));
        else LDIR_ASSERT(ne.code == LDIR_ERANGE && ne.msg[0]);
    }
    frames_free(&L);
    free(text);
    return 0;
}

static const fuzz_reader fuzz_table[] = {
    {"scene", fuzz_scene},       {"path", fuzz_path},         {"params", fuzz_params},
    {"lookup", fuzz_lookup},     {"views", fuzz_views},       {"rangemap", fuzz_rangemap},
    {"ppm", fuzz_ppm},           {"exr", fuzz_exr},           {"store", fuzz_store},
    {"transforms", fuzz_transforms}, {"colmap", fuzz_colmap},
    {"frames", fuzz_frames},     {"deep", fuzz_deep},
    {"exrcore", fuzz_exrcore},
};

const fuzz_reader *fuzz_readers(int *n)
{
    *n = (int)(sizeof fuzz_table / sizeof fuzz_table[0]);
    return fuzz_table;
}

const fuzz_reader *fuzz_find(const char *name)
{
    int n;
    const fuzz_reader *r = fuzz_readers(&n);
    for (int i = 0; i < n; i++)
        if (strcmp(r[i].name, name) == 0) return &r[i];
    return NULL;
}
