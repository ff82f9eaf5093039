/* test_prep.c: `ldir prep` end to end on a small synthetic dataset (synth_dataset.h's box and two
 * rods in front of a wall, CPU ray cast, 16 views at 96x72), the occlusion-aware view selection,
 * and the same output whatever the number of threads and whether the view cache holds the views. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "data/dataset.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "data/lookup_table.h"
#include "prep/prep.h"
#include "prep/select_view.h"
#include "data/store.h"
#include "synth_dataset.h"

#define NV 16
#define W SYNTH_RODS_W
#define H SYNTH_RODS_H
#define RADIUS SYNTH_RODS_RADIUS
#define HEIGHT SYNTH_RODS_HEIGHT
#define FOV SYNTH_RODS_FOV

static char tmpdir[256], dsdir[512];

/* synth_dataset.h's box and rods in front of a wall, in sawtooth colour bands. */
static const synth_scene rods = {synth_rods_cast, synth_rods_rgb_bands};

static void make_dataset(const char *dir)
{
    const synth_opts o = synth_rods_capture(NV, &rods);
    synth_dataset_write(dir, &o);
}

static int setup(void **st)
{
    (void)st;
    return synth_tmpdir("prep", tmpdir, sizeof tmpdir, dsdir, sizeof dsdir);
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

/* Wall points straight behind the rod at +SYNTH_ROD_X as seen from azimuth 0 are hidden there and
 * visible from azimuth 90 - 30: the share and the decision say so. */
static void test_select_sees_behind_rods(void **st)
{
    (void)st;
    ldir_err e = {0};
    cam c0, c1;
    assert_int_equal(cam_turntable(&c0, RADIUS, HEIGHT, 0.0, FOV, W, H, &e), 0);
    assert_int_equal(cam_turntable(&c1, RADIUS, HEIGHT, 30.0, FOV, W, H, &e), 0);
    static float depth0[W * H], depth1[W * H];
    static unsigned char valid0[W * H], valid1[W * H];
    const cam *cs[2] = {&c0, &c1};
    float *ds[2] = {depth0, depth1};
    unsigned char *vs[2] = {valid0, valid1};
    for (int s = 0; s < 2; s++) synth_depth_image(cs[s], synth_rods_cast, ds[s], vs[s]);
    /* wall points on the line from camera 0 through the rod's axis, y 0.5 .. 0.7 */
    float pts[3 * 20];
    const v3 o0 = cam_center(&c0);
    for (int k = 0; k < 20; k++) {
        const double y = 0.5 + 0.01 * k;
        const v3 rod = v3_make(SYNTH_ROD_X, y, SYNTH_ROD_Z);
        const v3 d = v3_sub(rod, o0);
        const double t = (SYNTH_WALL_Z - o0.z) / d.z;
        pts[3 * k] = (float)(o0.x + t * d.x);
        pts[3 * k + 1] = (float)(o0.y + t * d.y);
        pts[3 * k + 2] = (float)SYNTH_WALL_Z;
    }
    const select_depth d0 = {W, H, depth0, valid0}, d1 = {W, H, depth1, valid1};
    const double s0 = select_visible_share(&c0, &d0, pts, 20, 0.02);
    const double s1 = select_visible_share(&c1, &d1, pts, 20, 0.02);
    assert_true(s0 < 0.05);
    assert_true(s1 > 0.95);
    select_track t;
    select_track_init(&t, 0, 0.0);
    select_track_offer(&t, 0, 0.0, s0, 1);
    select_track_offer(&t, 3, 30.0, s1, 1);
    select_track_offer(&t, 5, 50.0, 0.99, 0); /* not in the arc: never taken */
    unsigned flags;
    assert_int_equal(select_track_decide(&t, 0.9, 7, &flags), 3);
    assert_int_equal(flags, STORE_F_MOVED);
    /* nothing in the arc sees it: the view it was found in */
    select_track_init(&t, 0, 0.0);
    select_track_offer(&t, 0, 0.0, s0, 1);
    assert_int_equal(select_track_decide(&t, 0.9, 7, &flags), 7);
    assert_int_equal(flags, STORE_F_FOUND);
    rect r;
    assert_int_equal(select_rect_in_view(&c1, pts, 20, 1, &r), 0);
    for (int k = 0; k < 20; k++) {
        double u, v;
        cam_project(&c1, v3_make(pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]), &u, &v);
        assert_true(u >= r.x0 && u < r.x1 && v >= r.y0 && v < r.y1);
    }
}

/* DATASET/adaptive/NAME as a malloc'd buffer of *n bytes. */
static char *read_adaptive(const char *name, long *n)
{
    char path[700];
    snprintf(path, sizeof path, "%s/%s/%s", dsdir, PREP_DIR, name);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    *n = ftell(f);
    assert_true(*n > 0);
    rewind(f);
    char *buf = malloc((size_t)*n);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)*n, f), (size_t)*n);
    fclose(f);
    return buf;
}

/* adaptive/NAME holds exactly the n bytes of an earlier read_adaptive. */
static void assert_same_file(const char *before, long n, const char *name)
{
    long n1;
    char *now = read_adaptive(name, &n1);
    assert_int_equal(n, n1);
    assert_memory_equal(before, now, (size_t)n);
    free(now);
}

/* Every count and byte total of two reports agree (not the seconds, threads, cache or loads). */
static void assert_same_counts(const prep_report *a, const prep_report *b)
{
#define SAME(f) assert_int_equal(a->f, b->f)
    SAME(views); SAME(dense_pixels); SAME(patches); SAME(rects); SAME(merge_dropped);
    SAME(merge_whole); SAME(merge_split); SAME(kept_rects); SAME(px_redundant); SAME(px_kept);
    SAME(bands); SAME(edges); SAME(skipped_edges); SAME(empty_arcs); SAME(sample_views);
    SAME(sel_chosen); SAME(sel_moved); SAME(sel_found); SAME(sel_unsampled);
    SAME(thesis_patches); SAME(thesis_pixels); SAME(coverage_patches); SAME(coverage_pixels);
    SAME(final_patches); SAME(final_pixels); SAME(dense_voxels); SAME(bytes_store);
    SAME(bytes_lookup); SAME(lookup_bands);
#undef SAME
    assert_true(a->completeness == b->completeness);
    assert_true(a->completeness_thesis == b->completeness_thesis);
}

static long count_str(const char *hay, const char *needle)
{
    long n = 0;
    for (const char *p = hay; (p = strstr(p, needle)); p++) n++;
    return n;
}

/* prep_opts.on_checkpoint: raise SIGINT's flag at the checkpoint named by arg. */
static void raise_at_checkpoint(const char *name, void *arg)
{
    if (strcmp(name, (const char *)arg) == 0) interrupt_raise_for_test(SIGINT);
}

static void test_prep_end_to_end(void **st)
{
    (void)st;
    make_dataset(dsdir);
    prep_params p;
    params_defaults(&p);
    prep_report r, r_thesis;
    ldir_err e = {0};
    /* the thesis's selection alone (no visibility check, no coverage pass) for comparison; run
     * twice: one thread with the view cache, and two threads with a cache of 1 MB that holds only
     * some of the views (about 150 kB each), so the others are read again from their files */
    prep_params pt = p;
    pt.select_min_visible = 0.0;
    pt.coverage_pass = 0;
    const prep_opts one = {.threads = 1, .cache_mb = 256}, two_small = {.threads = 2, .cache_mb = 1};
    assert_int_equal(prep_run_ex(dsdir, &pt, NULL, &one, &r_thesis, &e), 0);
    long nstore, nlookup;
    char *store1 = read_adaptive(STORE_FILE, &nstore), *lookup1 = read_adaptive(PREP_LOOKUP, &nlookup);
    prep_report r2;
    assert_int_equal(prep_run_ex(dsdir, &pt, NULL, &two_small, &r2, &e), 0);
    assert_same_file(store1, nstore, STORE_FILE);
    assert_same_file(lookup1, nlookup, PREP_LOOKUP);
    /* the default: no view cache, one view in memory at a time: the same bytes again */
    prep_report r3;
    const prep_opts dflt = {0};
    assert_int_equal(prep_run_ex(dsdir, &pt, NULL, &dflt, &r3, &e), 0);
    assert_same_file(store1, nstore, STORE_FILE);
    assert_same_file(lookup1, nlookup, PREP_LOOKUP);
    free(store1);
    free(lookup1);
    assert_same_counts(&r_thesis, &r2);
    assert_int_equal(r_thesis.threads, 1);
    assert_int_equal(r2.threads, 2);
    /* the full cache spared the selection pass its reads: every view was decoded once; the small
     * one read the views it does not hold again, and both passes saw the same views */
    assert_int_equal(r_thesis.view_loads, NV);
    assert_int_equal(r_thesis.cache_views, NV);
    assert_true(r_thesis.cache_hits > 0);
    assert_true(r2.cache_views > 0 && r2.cache_views < NV);
    assert_true(r2.cache_bytes <= (1 << 20));
    assert_true(r2.view_loads > NV && r2.cache_hits > 0);
    assert_int_equal(r2.view_loads + r2.cache_hits, r_thesis.view_loads + r_thesis.cache_hits);
    assert_same_counts(&r_thesis, &r3);
    assert_int_equal(r3.cache_views, 0);
    assert_true(r3.view_loads > NV);
    char dbg[600];
    snprintf(dbg, sizeof dbg, "%s/debug", tmpdir);
    assert_int_equal(prep_run(dsdir, &p, dbg, &r, &e), 0);
    print_message("prep: %ld patches (%ld coverage), moved %ld, found %ld, completeness %.4f "
                  "(thesis stages %.4f; without the visibility check %.4f), store/dense %.3f\n",
                  r.final_patches, r.coverage_patches, r.sel_moved, r.sel_found, r.completeness,
                  r.completeness_thesis, r_thesis.completeness, (double)r.bytes_store / r.bytes_dense);
    assert_int_equal(r.views, NV);
    assert_true(r.final_patches > 0 && r.kept_rects > 0 && r.bands > 0);
    assert_true(r.completeness >= 0.995);
    /* the rods hide parts of the wall from some sampled views: the check moves those patches,
     * and that shows in what the thesis stages alone cover */
    assert_true(r.sel_moved + r.sel_found > 0);
    assert_true(r.completeness_thesis >= r_thesis.completeness);
    assert_true(r.bytes_store < r.bytes_dense);

    /* the store opens and every patch loads; the patches cut from a view they were moved to hold
     * their surface: most of their valid pixels lie on the wall, a rod or the box */
    store s;
    char dir[600];
    snprintf(dir, sizeof dir, "%s/%s", dsdir, PREP_DIR);
    assert_int_equal(store_open(dir, &s, &e), 0);
    assert_int_equal((long)s.npatch, r.final_patches);
    long px = 0;
    for (uint32_t i = 0; i < s.npatch; i++) {
        store_patch sp;
        assert_int_equal(store_load_patch(&s, i, &sp, &e), 0);
        assert_true(sp.view < NV && sp.x1 <= W && sp.y1 <= H);
        for (int k = 0; k < sp.w * sp.h; k++) px += sp.valid[k];
        store_patch_free(&sp);
    }
    assert_int_equal(px, r.final_pixels);
    store_close(&s);

    lookup_set L;
    char path[700];
    snprintf(path, sizeof path, "%s/%s", dir, PREP_LOOKUP);
    assert_int_equal(lookup_read(path, (uint32_t)r.final_patches, &L, &e), 0);
    assert_int_equal(L.ncircle, 1);
    /* from the front (azimuth 0, on the walk annulus) at box height, some patches are listed */
    lookup_result q;
    lookup_query(&L, 0.2, 0.2, RADIUS, 0.0, &q);
    uint32_t total = 0;
    for (uint32_t b = q.band0; b < q.band1; b++) {
        uint32_t n;
        lookup_list(&L, &q, b, &n);
        total += n;
    }
    assert_true(total > 0);
    lookup_set_free(&L);

    snprintf(path, sizeof path, "%s/%s", dir, PREP_REPORT);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    char buf[8192];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    assert_int_equal(count_str(buf, "\"completeness\""), 1);
    assert_int_equal(count_str(buf, "\"kept_rects\""), 1);
    assert_int_equal(count_str(buf, "\"seconds\""), 1);
    snprintf(path, sizeof path, "%s/patches_0000.png", dbg);
    assert_true(fs_exists(path));
    snprintf(path, sizeof path, "%s/band_c0_0000.svg", dbg);
    assert_true(fs_exists(path));

    /* a signal after the per-view pass, at each later checkpoint (the last one just before the
     * swap), still stops the run before adaptive/ is replaced: the old store is the same file */
    struct stat st0, st1;
    snprintf(path, sizeof path, "%s/%s", dir, STORE_FILE);
    assert_int_equal(stat(path, &st0), 0);
    static const char *const late[] = {"graph", "select", "write", "lookup", "commit"};
    for (size_t k = 0; k < sizeof late / sizeof late[0]; k++) {
        const prep_opts lo = {.on_checkpoint = raise_at_checkpoint, .checkpoint_arg = (void *)late[k]};
        memset(&e, 0, sizeof e);
        assert_int_equal(prep_run_ex(dsdir, &p, NULL, &lo, &r, &e), LDIR_EINTERRUPTED);
        interrupt_reset();
        char want[64];
        snprintf(want, sizeof want, "interrupted before %s", late[k]);
        assert_non_null(strstr(e.msg, want));
        assert_int_equal(stat(path, &st1), 0);
        assert_true(st1.st_ino == st0.st_ino && st1.st_mtime == st0.st_mtime);
    }
    DIR *dl = opendir(dsdir);
    assert_non_null(dl);
    for (struct dirent *de; (de = readdir(dl));) assert_null(strstr(de->d_name, ".tmp"));
    closedir(dl);

    /* a broken view file: prep fails with the file's name and the earlier adaptive/ survives */
    snprintf(path, sizeof path, "%s/dense/0000.exr", dsdir);
    f = fopen(path, "wb");
    fputs("not an exr", f);
    fclose(f);
    assert_int_not_equal(prep_run(dsdir, &p, NULL, &r, &e), 0);
    assert_non_null(strstr(e.msg, "0000.exr"));
    /* with two threads too: the first failing view in capture order names the error */
    snprintf(path, sizeof path, "%s/dense/0002.exr", dsdir);
    f = fopen(path, "wb");
    fputs("not an exr either", f);
    fclose(f);
    const prep_opts two = {.threads = 2};
    memset(&e, 0, sizeof e);
    assert_int_equal(prep_run_ex(dsdir, &p, NULL, &two, &r, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "0000.exr"));
    /* a signal: LDIR_EINTERRUPTED before the next view, no temporary folder left, adaptive/ kept */
    interrupt_raise_for_test(SIGINT);
    assert_int_equal(prep_run_ex(dsdir, &p, NULL, &two, &r, &e), LDIR_EINTERRUPTED);
    interrupt_reset();
    assert_non_null(strstr(e.msg, dsdir));
    DIR *d = opendir(dsdir);
    assert_non_null(d);
    for (struct dirent *de; (de = readdir(d));) assert_null(strstr(de->d_name, ".tmp"));
    closedir(d);
    assert_int_equal(store_open(dir, &s, &e), 0);
    store_close(&s);
}

/* The patch lookup table is conservative (issue: thin rod patches were never listed): for many
 * cameras over the walk annulus (and beyond its outer edge, where the query clamps), every stored
 * patch with a pixel that the camera sees (in its frame, the ray cast from the camera reaches
 * that very point first, and its stored normal does not face away: else the renderer culls it) is
 * listed by the lookup at the camera's cell, in the band that holds the
 * pixel's y. Brute force over every stored pixel; the listed sets stay well below all patches. */
#define CONS_EPS 1e-4 /* relative: the ray reaches the point within 0.1 mm at 1 m */
static void test_lookup_conservative_brute_force(void **st)
{
    (void)st;
    make_dataset(dsdir);
    prep_params p;
    params_defaults(&p);
    prep_report r;
    ldir_err e = {0};
    assert_int_equal(prep_run(dsdir, &p, NULL, &r, &e), 0);
    dataset ds;
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0);
    store s;
    char dir[600], path[700];
    snprintf(dir, sizeof dir, "%s/%s", dsdir, PREP_DIR);
    assert_int_equal(store_open(dir, &s, &e), 0);
    lookup_set L;
    snprintf(path, sizeof path, "%s/%s", dir, PREP_LOOKUP);
    assert_int_equal(lookup_read(path, s.npatch, &L, &e), 0);
    /* every stored pixel as a world point, with its patch */
    size_t np = 0, cap = 1024;
    double *pts = malloc(3 * cap * sizeof *pts);
    uint32_t *pid = malloc(cap * sizeof *pid);
    float *nrm = malloc(3 * cap * sizeof *nrm);
    for (uint32_t i = 0; i < s.npatch; i++) {
        store_patch sp;
        assert_int_equal(store_load_patch(&s, i, &sp, &e), 0);
        for (int b = 0; b < sp.h; b++)
            for (int a = 0; a < sp.w; a++) {
                if (!sp.valid[b * sp.w + a]) continue;
                if (np == cap) {
                    cap *= 2;
                    pts = realloc(pts, 3 * cap * sizeof *pts);
                    pid = realloc(pid, cap * sizeof *pid);
                    nrm = realloc(nrm, 3 * cap * sizeof *nrm);
                }
                v3 w = cam_unproject(&ds.views[sp.view].cam, sp.x0 + a + 0.5, sp.y0 + b + 0.5, sp.depth[b * sp.w + a]);
                pts[3 * np] = w.x, pts[3 * np + 1] = w.y, pts[3 * np + 2] = w.z;
                assert_non_null(sp.normal); /* prep stores normals (store.h) */
                memcpy(nrm + 3 * np, sp.normal + 3 * (b * sp.w + a), 3 * sizeof *nrm);
                pid[np++] = i;
            }
        store_patch_free(&sp);
    }
    unsigned char *vis = malloc(s.npatch), *lis = malloc(s.npatch);
    long nvis = 0, nlisted = 0, ncam = 0, missed = 0;
    const double radii[] = {RADIUS, 3.0, 3.7, 5.0}, heights[] = {0.1, 0.4, 0.9};
    for (int ir = 0; ir < 4; ir++)
        for (int ih = 0; ih < 3; ih++)
            for (int ia = 0; ia < 48; ia++) {
                const double az = ia * 7.5 + 1.3 * ir;
                cam c;
                assert_int_equal(cam_turntable(&c, radii[ir], heights[ih], az, FOV, W, H, &e), 0);
                const v3 o = cam_center(&c);
                memset(vis, 0, s.npatch);
                memset(lis, 0, s.npatch);
                for (size_t k = 0; k < np; k++) {
                    const v3 x = v3_make(pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]);
                    double u, v;
                    if (!(cam_project(&c, x, &u, &v) > 0) || u < 0 || v < 0 || u >= W || v >= H) continue;
                    const v3 d = v3_sub(x, o);
                    const double len = sqrt(v3_dot(d, d)), t = synth_rods_cast(o, v3_scale(d, 1.0 / len));
                    /* something else is nearer, or the point is the back of the one-sided wall */
                    if (!(fabs(t - len) <= len * CONS_EPS)) continue;
                    /* a pixel whose stored normal faces away is culled by the renderer (ldi.h,
                     * cull_back): it draws nothing, listed or not. Such pixels are on an edge
                     * shared with a face this camera sees (a box corner in a view's last column,
                     * whose one-sided normal belongs to the other face). */
                    const float *nk = nrm + 3 * k;
                    if (nk[0] * -d.x + nk[1] * -d.y + nk[2] * -d.z < 0) continue;
                    if (vis[pid[k]]) continue;
                    vis[pid[k]] = 1;
                    lookup_result q;
                    lookup_query_xz(&L, x.y, x.y, o.x, o.z, &q);
                    int found = 0;
                    for (uint32_t b = q.band0; b < q.band1 && !found; b++) {
                        uint32_t n;
                        const uint32_t *l = lookup_list(&L, &q, b, &n);
                        for (uint32_t m = 0; m < n; m++) found |= l[m] == pid[k];
                    }
                    if (!found && missed++ < 5)
                        print_message("camera r %.2f y %.2f az %.1f: patch %u (point %.3f %.3f %.3f) not listed\n",
                                      radii[ir], heights[ih], az, pid[k], x.x, x.y, x.z);
                }
                lookup_result q;
                lookup_query_xz(&L, -1e9, 1e9, o.x, o.z, &q);
                for (uint32_t b = q.band0; b < q.band1; b++) {
                    uint32_t n;
                    const uint32_t *l = lookup_list(&L, &q, b, &n);
                    for (uint32_t m = 0; m < n; m++) lis[l[m]] = 1;
                }
                for (uint32_t i = 0; i < s.npatch; i++) nvis += vis[i], nlisted += lis[i];
                ncam++;
            }
    print_message("lookup: %ld cameras, %.1f visible and %.1f listed patches per camera of %u; %ld missed\n",
                  ncam, (double)nvis / ncam, (double)nlisted / ncam, s.npatch, missed);
    assert_int_equal(missed, 0);
    assert_true(nvis > 0);
    /* conservative, not everything: the back of the scene is left out. The table lists a patch
     * only where one of its pixels' stored normals faces the cell (docs/prep-graph.md, stage 9):
     * about 59 % of this store per camera; a looser criterion than the renderer's cull lists more. */
    assert_true((double)nlisted / ncam < 0.65 * s.npatch);
    free(vis);
    free(lis);
    free(pts);
    free(pid);
    free(nrm);
    lookup_set_free(&L);
    store_close(&s);
    dataset_close(&ds);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_select_sees_behind_rods),
        cmocka_unit_test(test_prep_end_to_end),
        cmocka_unit_test(test_lookup_conservative_brute_force),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
