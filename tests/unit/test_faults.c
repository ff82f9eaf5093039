/* test_faults.c: allocation failure (alloc.h alloc_fail_at) in every loader and in the atomic
 * writers: for every N up to the number of allocations a small load makes, failing the N-th and
 * every later ldir_malloc returns LDIR_ENOMEM (not another code, not a crash), leaves nothing
 * allocated (LeakSanitizer checks at exit in `make test`) and, for writers, no file at all.
 * Only our allocations are injected: OpenImageIO's and assimp's own go to the system allocator
 * (docs/robustness.md). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "data/dataset.h"
#include "capture/rangemap.h"
#include "core/alloc.h"
#include "core/fsutil.h"
#include "image/image.h"
#include "prep/contour.h"
#include "prep/lookup.h"
#include "prep/params.h"
#include "prep/prep.h"
#include "data/store.h"
#include "scene/path.h"
#include "scene/scene.h"
#include "synth_dataset.h"

#define W 6
#define H 5
#define NV 2

static char tmpdir[256];
static char f_scene[512], f_path[512], f_params[512], f_ds[512], f_ad[512], f_lookup[512],
    f_rm[512], f_ppm[512], f_exr[512];

/* ---- fixtures: tiny files made with the writers under test elsewhere ---- */

static int write_text(const char *path, const char *text)
{
    ldir_err e = {0};
    return fs_write_atomic(path, text, strlen(text), &e);
}

/* Two of three pixels valid, one flat colour and depth. */
static void fill_view(dataset_pixels *px, const dataset_view *v, const void *ctx)
{
    (void)v, (void)ctx;
    for (int k = 0; k < W * H; k++)
        if (k % 3) {
            px->valid[k] = 1;
            px->rgb[3 * k] = 0.5f;
            px->depth[k] = 2.5f;
            px->pos[3 * k + 1] = 0.5f;
        }
}

static int make_dataset(const char *dir)
{
    const synth_opts o = {.nv = NV, .w = W, .h = H, .radius = 3.0, .height = 0.5, .fov = 30.0,
                          .sparse_every = 1, .fill = fill_view};
    synth_dataset_write(dir, &o); /* its assertions fail the group setup */
    return 0;
}

static int make_store(const char *dir)
{
    ldir_err e = {0};
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, STORE_FILE);
    if (fs_mkdirs(dir, &e)) return -1;
    int vw[NV] = {W, W}, vh[NV] = {H, H};
    store_writer w;
    if (store_writer_open(&w, path, NV, vw, vh, &e)) return -1;
    float rgb[3 * W * H], depth[W * H];
    uint8_t valid[W * H];
    for (int k = 0; k < W * H; k++) {
        rgb[3 * k] = rgb[3 * k + 1] = rgb[3 * k + 2] = 0.25f;
        depth[k] = 2.0f;
        valid[k] = (uint8_t)(k % 2);
    }
    for (uint32_t i = 0; i < 3; i++) {
        store_meta m = {.view = i % NV, .found_view = 0, .x0 = 1, .y0 = 0, .x1 = 4, .y1 = 3,
                        .y_min = 0.0, .y_max = 1.0};
        uint32_t id;
        if (store_writer_add(&w, &m, rgb, depth, valid, &id, &e)) {
            store_writer_abort(&w);
            return -1;
        }
    }
    return store_writer_close(&w, &e) ? -1 : 0;
}

static int make_lookup(const char *path)
{
    contour_patch p[2] = {
        {.id = 0, .ymin = 0, .ymax = 1, .seg = {-1, 0, 1, 0}, .nx = 0, .nz = 1},
        {.id = 1, .ymin = 0.5, .ymax = 1.5, .seg = {0, -1, 0, 1}, .nx = 1, .nz = 0},
    };
    contour_set c;
    lookup_set L;
    ldir_err e = {0};
    if (contour_form(p, 2, &c, &e)) return -1;
    lookup_set_init(&L, 2);
    lookup_opts o = {.radius = 2, .r_in = 2, .r_out = 4, .nr = 2, .nth = 8};
    int rc = lookup_set_add(&L, &c, &o, &e) || lookup_write(&L, path, &e);
    lookup_set_free(&L);
    contour_free(&c);
    return rc ? -1 : 0;
}

static int make_rangemap(void)
{
    ldir_err e = {0};
    rangemap rm;
    if (rangemap_alloc(&rm, H, W, &e)) return -1;
    for (int k = 0; k < W * H; k++) {
        rm.flag[k] = (unsigned char)(k % 2);
        rm.xyz[3 * k + 2] = rm.flag[k] ? 2.0f : (float)RANGEMAP_BACKGROUND_Z;
    }
    int rc = rangemap_write(f_rm, &rm, &e);
    rangemap_free(&rm);
    unsigned char rgb[3 * W * H];
    for (int k = 0; k < 3 * W * H; k++) rgb[k] = (unsigned char)k;
    if (!rc) rc = rangemap_ppm_write(f_ppm, W, H, rgb, &e);
    return rc ? -1 : 0;
}

static int make_exr(void)
{
    static const char *const names[] = {"R", "G", "B", "A", "Z"};
    ldir_err e = {0};
    img im;
    if (img_alloc(&im, W, H, 5, names, &e)) return -1;
    for (int k = 0; k < W * H * 5; k++) im.px[k] = (float)k / 100.0f;
    int rc = img_write(f_exr, &im, NULL, &e);
    img_free(&im);
    return rc ? -1 : 0;
}

static int setup(void **st)
{
    (void)st;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/ldir_test_faults_XXXXXX");
    if (!mkdtemp(tmpdir)) return -1;
    snprintf(f_scene, sizeof f_scene, "%s/s.scene", tmpdir);
    snprintf(f_path, sizeof f_path, "%s/p.path", tmpdir);
    snprintf(f_params, sizeof f_params, "%s/x.params", tmpdir);
    snprintf(f_ds, sizeof f_ds, "%s/ds", tmpdir);
    snprintf(f_ad, sizeof f_ad, "%s/ds/adaptive", tmpdir);
    snprintf(f_lookup, sizeof f_lookup, "%s/ds/adaptive/%s", tmpdir, PREP_LOOKUP);
    snprintf(f_rm, sizeof f_rm, "%s/0000.txt", tmpdir);
    snprintf(f_ppm, sizeof f_ppm, "%s/0000.ppm", tmpdir);
    snprintf(f_exr, sizeof f_exr, "%s/im.exr", tmpdir);
    if (write_text(f_scene,
                   "name t\n"
                   "material a color 0.9 0.2 0.2\n"
                   "material b color 0.1 0.9 0.1 texture checker 0.1 0.1 0.1 0.1\n"
                   "sphere center 0 0.5 0 radius 0.5 material a\n"
                   "box min -1 0 -1 max -0.5 0.5 -0.5 material b\n"
                   "rig circle radius 3 height 0.5 fov 30 res 64 48 dense 16 sparse_every 4\n"
                   "walk inner 3 outer 4\n"))
        return -1;
    if (write_text(f_path, "res 64 48\nfov 30\n"
                           "orbit radius 3 height 0.5 from 0 step 90 frames 4\n"
                           "orbit radius 4 height 0.7 from 10 step 5 frames 3\n"))
        return -1;
    if (write_text(f_params, "# two overrides\npatch_dz 0.05\nnormal_outlier_deg 20\n")) return -1;
    if (make_dataset(f_ds) || make_store(f_ad) || make_lookup(f_lookup) || make_rangemap() ||
        make_exr())
        return -1;
    return 0;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

/* ---- the injection loop ---- */

/* One complete operation: load, use, free on success; on failure it must clean up by itself. */
typedef int (*fault_op)(ldir_err *e);

/* Run op cleanly (counting its allocations), then once for every N in 1..count with the N-th and
 * every later allocation failing: each run must fail with LDIR_ENOMEM and a message. Returns the
 * clean count (0 means the op allocates nothing of ours; then it must succeed with everything
 * failing). */
static long fault_loop(const char *what, fault_op op)
{
    ldir_err e = {0};
    alloc_fail_at(0);
    int rc = op(&e);
    long calls = alloc_calls();
    if (rc) fail_msg("%s: clean run failed: %s", what, e.msg);
    for (long n = 1; n <= calls; n++) {
        ldir_err ef = {0};
        alloc_fail_at(n);
        rc = op(&ef);
        alloc_fail_at(0);
        if (rc != LDIR_ENOMEM || ef.code != LDIR_ENOMEM)
            fail_msg("%s: failing allocation %ld of %ld returned %d (%s) '%s', not LDIR_ENOMEM", what,
                     n, calls, rc, err_name(ef.code), ef.msg);
        assert_true(ef.msg[0] != 0);
    }
    /* one past the last: the run is clean again (the count is deterministic) */
    alloc_fail_at(calls + 1);
    rc = op(&e);
    alloc_fail_at(0);
    assert_int_equal(rc, 0);
    if (calls == 0) {
        alloc_fail_at(1);
        rc = op(&e);
        alloc_fail_at(0);
        assert_int_equal(rc, 0);
    }
    print_message("%s: %ld allocations, each failed once\n", what, calls);
    return calls;
}

static int op_scene(ldir_err *e)
{
    scene s;
    if (scene_load(f_scene, &s, e)) return e->code;
    int ok = s.nprims == 2 && s.nmaterials == 2;
    scene_free(&s);
    return ok ? 0 : err_set(e, LDIR_EFORMAT, f_scene, 0, "unexpected content");
}

static int op_path(ldir_err *e)
{
    campath p;
    if (path_load(f_path, &p, e)) return e->code;
    int ok = p.nframes == 7;
    path_free(&p);
    return ok ? 0 : err_set(e, LDIR_EFORMAT, f_path, 0, "unexpected content");
}

static int op_params(ldir_err *e)
{
    prep_params p;
    params_defaults(&p);
    if (params_load(f_params, &p, e)) return e->code;
    return p.patch_dz == 0.05 ? 0 : err_set(e, LDIR_EFORMAT, f_params, 0, "unexpected content");
}

static int op_dataset_open(ldir_err *e)
{
    dataset ds;
    if (dataset_open(f_ds, &ds, e)) return e->code;
    int ok = ds.nviews == NV;
    dataset_close(&ds);
    return ok ? 0 : err_set(e, LDIR_EFORMAT, f_ds, 0, "unexpected content");
}

/* Open once without injection; inject only in the per-view loads. */
static dataset g_ds;

static int op_dataset_views(ldir_err *e)
{
    for (int i = 0; i < g_ds.nviews; i++) {
        dataset_pixels px;
        if (dataset_load_view(&g_ds, i, &px, e)) return e->code;
        int ok = px.w == W && px.h == H && px.valid[1] == 1 && px.valid[0] == 0;
        dataset_pixels_free(&px);
        if (!ok) return err_set(e, LDIR_EFORMAT, f_ds, 0, "unexpected content");
    }
    return 0;
}

static int op_store(ldir_err *e)
{
    store s;
    if (store_open(f_ad, &s, e)) return e->code;
    int rc = s.npatch == 3 ? 0 : err_set(e, LDIR_EFORMAT, f_ad, 0, "unexpected content");
    for (uint32_t i = 0; i < s.npatch && !rc; i++) {
        store_patch p;
        if ((rc = store_load_patch(&s, i, &p, e))) break;
        if (p.w != 3 || p.h != 3 || p.valid[1] != 1)
            rc = err_set(e, LDIR_EFORMAT, f_ad, 0, "unexpected patch");
        store_patch_free(&p);
    }
    store_close(&s);
    return rc;
}

static int op_lookup(ldir_err *e)
{
    lookup_set L;
    if (lookup_read(f_lookup, 0, &L, e)) return e->code;
    int ok = L.npatch == 2 && L.ncircle == 1;
    lookup_set_free(&L);
    return ok ? 0 : err_set(e, LDIR_EFORMAT, f_lookup, 0, "unexpected content");
}

static int op_rangemap(ldir_err *e)
{
    rangemap rm;
    if (rangemap_read(f_rm, &rm, e)) return e->code;
    int ok = rm.rows == H && rm.cols == W && rm.flag[1] == 1;
    rangemap_free(&rm);
    if (!ok) return err_set(e, LDIR_EFORMAT, f_rm, 0, "unexpected content");
    int w, h;
    unsigned char *rgb;
    if (rangemap_ppm_read(f_ppm, &w, &h, &rgb, e)) return e->code;
    ok = w == W && h == H && rgb[7] == 7;
    ldir_free(rgb);
    return ok ? 0 : err_set(e, LDIR_EFORMAT, f_ppm, 0, "unexpected content");
}

static int op_img(ldir_err *e)
{
    img im;
    if (img_read(f_exr, &im, 0, e)) return e->code;
    int ok = im.w == W && im.h == H && im.nch == 5;
    img_free(&im);
    return ok ? 0 : err_set(e, LDIR_EFORMAT, f_exr, 0, "unexpected content");
}

static void test_scene_load(void **st) { (void)st; assert_true(fault_loop("scene_load", op_scene) > 0); }
static void test_path_load(void **st) { (void)st; assert_true(fault_loop("path_load", op_path) > 0); }
static void test_params_load(void **st) { (void)st; fault_loop("params_load", op_params); }
static void test_dataset_open(void **st)
{
    (void)st;
    assert_true(fault_loop("dataset_open", op_dataset_open) > 0);
}
static void test_dataset_load_view(void **st)
{
    (void)st;
    ldir_err e = {0};
    assert_int_equal(dataset_open(f_ds, &g_ds, &e), 0);
    assert_true(fault_loop("dataset_load_view", op_dataset_views) > 0);
    dataset_close(&g_ds);
}
static void test_store(void **st) { (void)st; assert_true(fault_loop("store_open+load_patch", op_store) > 0); }
static void test_lookup_read(void **st) { (void)st; assert_true(fault_loop("lookup_read", op_lookup) > 0); }
static void test_rangemap_read(void **st) { (void)st; assert_true(fault_loop("rangemap_read", op_rangemap) > 0); }
static void test_img_read(void **st) { (void)st; assert_true(fault_loop("img_read", op_img) > 0); }

/* ---- writers: a failed write leaves neither the final file nor a temporary one ---- */

static char w_dir[512];

/* Entries of w_dir (recursively not needed: writers here write flat). */
static int dir_entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d)))
        if (strcmp(de->d_name, ".") && strcmp(de->d_name, "..")) n++;
    closedir(d);
    return n;
}

static int op_write_exr(ldir_err *e)
{
    static const char *const names[] = {"R", "G", "B", "A", "Z"};
    char path[1024];
    snprintf(path, sizeof path, "%s/w.exr", w_dir);
    img im;
    if (img_alloc(&im, W, H, 5, names, e)) return e->code;
    int rc = img_write(path, &im, NULL, e);
    img_free(&im);
    return rc;
}

static int op_write_png(ldir_err *e)
{
    static const char *const names[] = {"R", "G", "B"};
    char path[1024];
    snprintf(path, sizeof path, "%s/w.png", w_dir);
    img im;
    if (img_alloc(&im, W, H, 3, names, e)) return e->code;
    int rc = img_write(path, &im, NULL, e);
    img_free(&im);
    return rc;
}

static int op_write_index(ldir_err *e)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/views.txt", w_dir);
    dataset ds;
    if (dataset_open(f_ds, &ds, e)) return e->code;
    /* the writer sums each view file, named relative to the index's folder: w_dir's sibling ds */
    for (int i = 0; i < ds.nviews; i++) {
        char rel[sizeof ds.views[i].file];
        memcpy(rel, ds.views[i].file, sizeof rel);
        assert_true(strlen(rel) + 6 < sizeof rel);
        memcpy(ds.views[i].file, "../ds/", 6);
        memcpy(ds.views[i].file + 6, rel, strlen(rel) + 1);
    }
    int rc = dataset_write_index(path, DATASET_MAGIC, &ds, e);
    dataset_close(&ds);
    return rc;
}

static int op_write_lookup(ldir_err *e)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/lookup.bin", w_dir);
    lookup_set L;
    if (lookup_read(f_lookup, 0, &L, e)) return e->code;
    int rc = lookup_write(&L, path, e);
    lookup_set_free(&L);
    return rc;
}

static int op_write_rangemap(ldir_err *e)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/r.txt", w_dir);
    rangemap rm;
    if (rangemap_read(f_rm, &rm, e)) return e->code;
    int rc = rangemap_write(path, &rm, e);
    rangemap_free(&rm);
    return rc;
}

/* Like fault_loop, and after every failing run the folder must be empty. */
static void writer_loop(const char *what, fault_op op)
{
    snprintf(w_dir, sizeof w_dir, "%s/w", tmpdir);
    ldir_err e = {0};
    assert_int_equal(fs_mkdirs(w_dir, &e), 0);
    alloc_fail_at(0);
    int rc = op(&e);
    long calls = alloc_calls();
    if (rc) fail_msg("%s: clean run failed: %s", what, e.msg);
    assert_true(calls > 0);
    assert_int_equal(dir_entries(w_dir), 1);
    fs_remove_tree(w_dir);
    assert_int_equal(fs_mkdirs(w_dir, &e), 0);
    for (long n = 1; n <= calls; n++) {
        ldir_err ef = {0};
        alloc_fail_at(n);
        rc = op(&ef);
        alloc_fail_at(0);
        if (rc != LDIR_ENOMEM)
            fail_msg("%s: failing allocation %ld of %ld returned %d '%s'", what, n, calls, rc,
                     ef.msg);
        if (dir_entries(w_dir) != 0) fail_msg("%s: allocation %ld: a file was left behind", what, n);
    }
    print_message("%s: %ld allocations, each failed once\n", what, calls);
    fs_remove_tree(w_dir);
}

static void test_write_exr(void **st) { (void)st; writer_loop("img_write exr", op_write_exr); }
static void test_write_png(void **st) { (void)st; writer_loop("img_write png", op_write_png); }
static void test_write_index(void **st) { (void)st; writer_loop("dataset_write_index", op_write_index); }
static void test_write_lookup(void **st) { (void)st; writer_loop("lookup_write", op_write_lookup); }
static void test_write_rangemap(void **st) { (void)st; writer_loop("rangemap_write", op_write_rangemap); }

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scene_load),      cmocka_unit_test(test_path_load),
        cmocka_unit_test(test_params_load),     cmocka_unit_test(test_dataset_open),
        cmocka_unit_test(test_dataset_load_view), cmocka_unit_test(test_store),
        cmocka_unit_test(test_lookup_read),     cmocka_unit_test(test_rangemap_read),
        cmocka_unit_test(test_img_read),        cmocka_unit_test(test_write_exr),
        cmocka_unit_test(test_write_png),       cmocka_unit_test(test_write_index),
        cmocka_unit_test(test_write_lookup),    cmocka_unit_test(test_write_rangemap),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
