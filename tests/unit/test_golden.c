/* test_golden.c: the golden-image regression test (tests/golden/README.md, docs/golden.md).
 *
 * Two ways to run it:
 *  - plain (the unit-test loop of tests/run.sh): checks the stored set tests/golden/ itself: the
 *    MANIFEST is well formed and complete (a truth frame for every rendered frame), every golden
 *    reads, is GOLDEN_W x GOLDEN_H with exactly the channels R G B A Z, holds no NaN or inf, and
 *    has A in {0, 1} with Z > 0 wherever A = 1; TOLERANCES parses to sane values.
 *  - LDIR_GOLDEN_FRESH=DIR (tests/cli/golden.sh, after tests/golden/render-set.sh rendered the set
 *    afresh into DIR with the optimised ldir): also compares every fresh frame with its golden:
 *    the same manifest; then, separately, resolution, channel names and non-finite values; then
 *    metrics_compare_golden (idiff-like) with the tolerances of tests/golden/TOLERANCES. And the
 *    behavioural assertions of issue 5, which need no golden (fresh frames against fresh truth,
 *    pooled over each scene's frames): adaptive holes < 0.1%, sparse holes >= 5x adaptive, splat
 *    holes < sparse, adaptive PSNR >= dense - 0.5 dB, adaptive wrong surface < 1%.
 * The tree is found from the working directory or by walking up from the executable. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "eval/metrics.h"
#include "image/image.h"

/* The golden frames' resolution (render-set.sh renders at --res 148x111). */
#define GOLDEN_W 148
#define GOLDEN_H 111
#define GOLDEN_MAX_ENTRIES 256
/* A is written as exactly 0 or 1 by render and truth; anything else is a corrupted golden. */
#define GOLDEN_A_EPS 0.0
/* Issue 5's behaviour, measured against the truth (EVAL_* definitions of metrics.h). */
#define BEHAV_ADAPTIVE_HOLES_MAX 0.001    /* adaptive holes below 0.1% */
#define BEHAV_SPARSE_HOLES_RATIO 5.0      /* sparse (no splatting) >= 5x the adaptive holes */
#define BEHAV_ADAPTIVE_PSNR_SLACK_DB 0.5  /* adaptive PSNR >= dense PSNR - 0.5 dB */
#define BEHAV_ADAPTIVE_WRONG_MAX 0.01     /* adaptive wrong surface below 1% */

typedef struct entry {
    char scene[64];
    char mode[32];
    int frame;
} entry;

typedef struct entry_list {
    entry e[GOLDEN_MAX_ENTRIES];
    int n;
} entry_list;

static char root[1024] = ".";
static const char *fresh; /* LDIR_GOLDEN_FRESH or NULL */
static const char *const RGBAZ[] = {"R", "G", "B", "A", "Z"};

static void entry_file(const char *dir, const entry *en, char *out, size_t n)
{
    snprintf(out, n, "%s/%s/%s.%04d.exr", dir, en->scene, en->mode, en->frame);
}

/* Every image is read once (OpenImageIO's set-up per read dominates under the sanitizers): the
 * cache owns them until image_cache_free (group teardown). Returns NULL and fills why on error. */
#define IMAGE_CACHE 160
static struct {
    char path[1400];
    img im;
} icache[IMAGE_CACHE];
static int nicache;

static const img *image_get(const char *path, char *why, size_t nwhy)
{
    for (int i = 0; i < nicache; i++)
        if (!strcmp(icache[i].path, path)) return &icache[i].im;
    img im = {0};
    ldir_err e = {0};
    if (img_read(path, &im, 0, &e)) {
        snprintf(why, nwhy, "%s: %s", path, e.msg);
        return NULL;
    }
    if (nicache == IMAGE_CACHE) {
        img_free(&im);
        snprintf(why, nwhy, "%s: more than %d images", path, IMAGE_CACHE);
        return NULL;
    }
    snprintf(icache[nicache].path, sizeof icache[nicache].path, "%s", path);
    icache[nicache].im = im;
    return &icache[nicache++].im;
}

static int image_cache_free(void **st)
{
    (void)st;
    for (int i = 0; i < nicache; i++) img_free(&icache[i].im);
    nicache = 0;
    return 0;
}

/* "SCENE MODE FRAME" per line; '#' comments and blank lines allowed. 0 ok, else a message. */
static int manifest_read(const char *file, entry_list *l, char *why, size_t nwhy)
{
    FILE *f = fopen(file, "r");
    l->n = 0;
    if (!f) {
        snprintf(why, nwhy, "%s: cannot open", file);
        return 1;
    }
    char line[256];
    int lineno = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '\n' || *p == 0) continue;
        entry en;
        char tail[2];
        if (sscanf(p, "%63s %31s %d %1s", en.scene, en.mode, &en.frame, tail) != 3 || en.frame < 0) {
            snprintf(why, nwhy, "%s:%d: want SCENE MODE FRAME", file, lineno);
            fclose(f);
            return 1;
        }
        if (l->n == GOLDEN_MAX_ENTRIES) {
            snprintf(why, nwhy, "%s:%d: more than %d entries", file, lineno, GOLDEN_MAX_ENTRIES);
            fclose(f);
            return 1;
        }
        l->e[l->n++] = en;
    }
    fclose(f);
    return 0;
}

static int entry_find(const entry_list *l, const char *scene, const char *mode, int frame)
{
    for (int i = 0; i < l->n; i++)
        if (!strcmp(l->e[i].scene, scene) && !strcmp(l->e[i].mode, mode) && l->e[i].frame == frame)
            return i;
    return -1;
}

/* TOLERANCES: "fail V", "fail_share V", "hard V" (V a number or A/B), each once. */
static int tolerances_read(golden_tol *t, char *why, size_t nwhy)
{
    char file[1200];
    snprintf(file, sizeof file, "%s/tests/golden/TOLERANCES", root);
    FILE *f = fopen(file, "r");
    if (!f) {
        snprintf(why, nwhy, "%s: cannot open", file);
        return 1;
    }
    int seen[3] = {0, 0, 0};
    char line[256];
    int lineno = 0, bad = 0;
    while (!bad && fgets(line, sizeof line, f)) {
        lineno++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '\n' || *p == 0) continue;
        char name[32], tail[2];
        double a, b = 1.0;
        int k = sscanf(p, "%31s %lf/%lf %1s", name, &a, &b, tail);
        if (k != 2 && k != 3) {
            bad = 1;
            break;
        }
        double v = a / b;
        int idx = !strcmp(name, "fail") ? 0 : !strcmp(name, "fail_share") ? 1 : !strcmp(name, "hard") ? 2 : -1;
        if (idx < 0 || seen[idx] || !isfinite(v) || b == 0.0) {
            bad = 1;
            break;
        }
        seen[idx] = 1;
        if (idx == 0) t->fail = v;
        if (idx == 1) t->fail_share = v;
        if (idx == 2) t->hard = v;
    }
    fclose(f);
    if (bad) {
        snprintf(why, nwhy, "%s:%d: want 'fail|fail_share|hard VALUE', each once", file, lineno);
        return 1;
    }
    if (!seen[0] || !seen[1] || !seen[2]) {
        snprintf(why, nwhy, "%s: needs fail, fail_share and hard", file);
        return 1;
    }
    return 0;
}

static void golden_list(entry_list *l)
{
    char file[1200], why[1400];
    snprintf(file, sizeof file, "%s/tests/golden/MANIFEST", root);
    if (manifest_read(file, l, why, sizeof why)) fail_msg("%s", why);
}

/* ---- the stored set ---- */

static void test_manifest_complete(void **st)
{
    (void)st;
    static entry_list l;
    golden_list(&l);
    assert_true(l.n > 0);
    for (int i = 0; i < l.n; i++) {
        const entry *en = &l.e[i];
        if (entry_find(&l, en->scene, "truth", en->frame) < 0)
            fail_msg("MANIFEST: %s %s %d has no truth frame", en->scene, en->mode, en->frame);
        for (int j = 0; j < i; j++)
            if (!strcmp(l.e[j].scene, en->scene) && !strcmp(l.e[j].mode, en->mode) &&
                l.e[j].frame == en->frame)
                fail_msg("MANIFEST: %s %s %d listed twice", en->scene, en->mode, en->frame);
        char f[1400], g[1200];
        snprintf(g, sizeof g, "%s/tests/golden", root);
        entry_file(g, en, f, sizeof f);
        if (access(f, R_OK) != 0) fail_msg("%s: listed in MANIFEST but missing", f);
    }
}

/* Size, channel set, finiteness and coverage/depth consistency of one frame; "" when fine. */
static void frame_check(const img *im, char *why, size_t n)
{
    why[0] = 0;
    if (im->w != GOLDEN_W || im->h != GOLDEN_H) {
        snprintf(why, n, "%dx%d, want %dx%d", im->w, im->h, GOLDEN_W, GOLDEN_H);
        return;
    }
    if (im->nch != 5) {
        snprintf(why, n, "%d channels, want R G B A Z", im->nch);
        return;
    }
    for (int c = 0; c < 5; c++)
        if (img_channel(im, RGBAZ[c]) < 0) {
            snprintf(why, n, "no channel %s", RGBAZ[c]);
            return;
        }
    int ca = img_channel(im, "A"), cz = img_channel(im, "Z");
    long npx = (long)im->w * im->h;
    for (long p = 0; p < npx; p++) {
        const float *v = im->px + p * im->nch;
        for (int c = 0; c < im->nch; c++)
            if (!isfinite(v[c])) {
                snprintf(why, n, "pixel (%ld, %ld) channel %s is not finite", p % im->w, p / im->w,
                         im->ch[c]);
                return;
            }
        if (fabs(v[ca]) > GOLDEN_A_EPS && fabs(v[ca] - 1.0) > GOLDEN_A_EPS) {
            snprintf(why, n, "pixel (%ld, %ld): A = %g, want 0 or 1", p % im->w, p / im->w, v[ca]);
            return;
        }
        if (v[ca] == 1.0f && !(v[cz] > 0.0f)) {
            snprintf(why, n, "pixel (%ld, %ld): covered but Z = %g", p % im->w, p / im->w, v[cz]);
            return;
        }
    }
}

static void test_stored_goldens_wellformed(void **st)
{
    (void)st;
    static entry_list l;
    golden_list(&l);
    char g[1200];
    snprintf(g, sizeof g, "%s/tests/golden", root);
    int covered_somewhere = 0;
    for (int i = 0; i < l.n; i++) {
        char f[1400], why[256];
        entry_file(g, &l.e[i], f, sizeof f);
        char rwhy[1600];
        const img *im = image_get(f, rwhy, sizeof rwhy);
        if (!im) fail_msg("%s", rwhy);
        frame_check(im, why, sizeof why);
        /* a golden of nothing would pass every comparison with an empty render */
        int ca = img_channel(im, "A");
        long ncov = 0;
        if (!why[0])
            for (long p = 0; p < (long)im->w * im->h; p++) ncov += im->px[p * im->nch + ca] > 0.5f;
        if (why[0]) fail_msg("%s: %s", f, why);
        if (ncov > 0) covered_somewhere++;
        if (ncov == 0) fail_msg("%s: covers no pixel", f);
    }
    assert_int_equal(covered_somewhere, l.n);
}

static void test_tolerances_sane(void **st)
{
    (void)st;
    golden_tol t = {0};
    char why[1400];
    if (tolerances_read(&t, why, sizeof why)) fail_msg("%s", why);
    /* the README's numbers: a few 8-bit steps, a small share, a ceiling above the step (or none) */
    assert_true(t.fail > 0.0 && t.fail < 0.1);
    assert_true(t.fail_share >= 0.0 && t.fail_share < 0.05);
    assert_true(t.hard < 0.0 || t.hard >= t.fail);
}

/* ---- fresh renders against the goldens ---- */

static void test_fresh_manifest_matches(void **st)
{
    (void)st;
    static entry_list g, f;
    golden_list(&g);
    char file[1200], why[1400];
    snprintf(file, sizeof file, "%s/MANIFEST", fresh);
    if (manifest_read(file, &f, why, sizeof why)) fail_msg("%s", why);
    for (int i = 0; i < f.n; i++)
        if (entry_find(&g, f.e[i].scene, f.e[i].mode, f.e[i].frame) < 0)
            fail_msg("%s %s %d is rendered but has no golden: run make golden (and say why in the commit)",
                     f.e[i].scene, f.e[i].mode, f.e[i].frame);
    for (int i = 0; i < g.n; i++)
        if (entry_find(&f, g.e[i].scene, g.e[i].mode, g.e[i].frame) < 0)
            fail_msg("golden %s %s %d is no longer rendered by render-set.sh", g.e[i].scene, g.e[i].mode,
                     g.e[i].frame);
}

/* For every golden: read both; kind 0 = resolution, 1 = channel names, 2 = non-finite values,
 * 3 = metrics_compare_golden. All frames are checked and every failure is printed before failing. */
static void fresh_compare(int kind)
{
    static entry_list l;
    golden_list(&l);
    golden_tol t = {0};
    char why[1400];
    if (kind == 3 && tolerances_read(&t, why, sizeof why)) fail_msg("%s", why);
    char g[1200];
    snprintf(g, sizeof g, "%s/tests/golden", root);
    int bad = 0;
    for (int i = 0; i < l.n; i++) {
        char fg[1400], ff[1400];
        entry_file(g, &l.e[i], fg, sizeof fg);
        entry_file(fresh, &l.e[i], ff, sizeof ff);
        char rwhy[1600];
        const img *pa = image_get(ff, rwhy, sizeof rwhy);
        if (!pa) {
            print_error("%s\n", rwhy);
            bad++;
            continue;
        }
        const img *pb = image_get(fg, rwhy, sizeof rwhy);
        if (!pb) fail_msg("%s", rwhy);
        const img a = *pa, b = *pb;
        golden_result r;
        int fails = 0;
        if (kind == 0 && (a.w != b.w || a.h != b.h)) {
            print_error("%s: %dx%d, the golden is %dx%d\n", ff, a.w, a.h, b.w, b.h);
            fails = 1;
        } else if (kind == 1) {
            int same = a.nch == b.nch;
            for (int c = 0; same && c < a.nch; c++) same = img_channel(&b, a.ch[c]) >= 0;
            if (!same) {
                print_error("%s: channels differ from the golden's\n", ff);
                fails = 1;
            }
        } else if (kind == 2) {
            long nonfin = 0;
            for (long p = 0; p < (long)a.w * a.h * a.nch; p++) nonfin += !isfinite(a.px[p]);
            if (nonfin) {
                print_error("%s: %ld non-finite values\n", ff, nonfin);
                fails = 1;
            }
        } else if (kind == 3) {
            fails = metrics_compare_golden(&a, &b, &t, &r) != 0;
            if (fails)
                print_error("%s: %s (failing pixels %ld = %.3f%%, max |diff| %.4g in %s at (%d, %d))\n", ff,
                            r.why, r.nfail, 100.0 * r.fail_share, r.max_diff, r.max_ch, r.max_x, r.max_y);
        }
        bad += fails;
    }
    if (bad) fail_msg("%d of %d frames differ from tests/golden/ (see above; make golden regenerates)", bad, l.n);
}

static void test_fresh_resolution(void **st) { (void)st; fresh_compare(0); }
static void test_fresh_channels(void **st) { (void)st; fresh_compare(1); }
static void test_fresh_finite(void **st) { (void)st; fresh_compare(2); }
static void test_fresh_match_goldens(void **st) { (void)st; fresh_compare(3); }

/* ---- behaviour (issue 5): fresh renders against fresh truth, pooled per scene ---- */

typedef struct pooled {
    long covered, holes, both, wrong;
    double sse_covered; /* mse_covered x covered, summed */
} pooled;

/* Pool the metrics of MODE over the fresh manifest's frames of SCENE. Fails when the mode is not
 * rendered: an assertion about a missing mode must not pass by having nothing to measure. */
static pooled pool_compute(const char *scene, const char *mode);

/* Pooled metrics are cached per (scene, mode): several assertions use the same ones. */
#define POOL_CACHE 32
static pooled pool(const char *scene, const char *mode)
{
    static struct {
        char scene[64], mode[32];
        pooled p;
    } cache[POOL_CACHE];
    static int ncache;
    for (int i = 0; i < ncache; i++)
        if (!strcmp(cache[i].scene, scene) && !strcmp(cache[i].mode, mode)) return cache[i].p;
    pooled p = pool_compute(scene, mode);
    if (ncache < POOL_CACHE) {
        snprintf(cache[ncache].scene, sizeof cache[ncache].scene, "%s", scene);
        snprintf(cache[ncache].mode, sizeof cache[ncache].mode, "%s", mode);
        cache[ncache++].p = p;
    }
    return p;
}

static pooled pool_compute(const char *scene, const char *mode)
{
    static entry_list l;
    char file[1200], why[1400];
    snprintf(file, sizeof file, "%s/MANIFEST", fresh);
    if (manifest_read(file, &l, why, sizeof why)) fail_msg("%s", why);
    pooled p = {0};
    int n = 0;
    for (int i = 0; i < l.n; i++) {
        if (strcmp(l.e[i].scene, scene) || strcmp(l.e[i].mode, mode)) continue;
        entry te = l.e[i];
        snprintf(te.mode, sizeof te.mode, "truth");
        char fr[1400], ft[1400];
        entry_file(fresh, &l.e[i], fr, sizeof fr);
        entry_file(fresh, &te, ft, sizeof ft);
        char rwhy[1600];
        const img *a = image_get(fr, rwhy, sizeof rwhy), *b = a ? image_get(ft, rwhy, sizeof rwhy) : NULL;
        if (!a || !b) fail_msg("%s", rwhy);
        metrics m;
        ldir_err e = {0};
        if (metrics_frame(a, b, &m, &e)) fail_msg("%s: %s", fr, e.msg);
        p.covered += m.n_covered;
        p.holes += m.n_holes;
        p.both += m.n_both;
        p.wrong += m.n_wrong;
        p.sse_covered += m.mse_covered * (double)m.n_covered;
        n++;
    }
    if (n == 0) fail_msg("%s: mode %s is not in the fresh set", scene, mode);
    assert_true(p.covered > 0);
    return p;
}

static double holes_of(pooled p) { return (double)p.holes / (double)p.covered; }
static double psnr_of(pooled p) { return metrics_psnr(p.sse_covered / (double)p.covered); }

static const char *const SCENES[] = {"mannequin_rods", "bear"};

/* Each assertion is evaluated on both scenes (numbers printed) before the test fails. */
static void test_behaviour_adaptive_holes(void **st)
{
    (void)st;
    int bad = 0;
    for (int s = 0; s < 2; s++) {
        double h = holes_of(pool(SCENES[s], "adaptive"));
        int ok = h < BEHAV_ADAPTIVE_HOLES_MAX;
        print_message("%s: adaptive holes %.4f%% (want < %.2f%%): %s\n", SCENES[s], 100.0 * h,
                      100.0 * BEHAV_ADAPTIVE_HOLES_MAX, ok ? "ok" : "FAIL");
        bad += !ok;
    }
    if (bad) fail_msg("adaptive holes too many in %d scene(s)", bad);
}

static void test_behaviour_sparse_holes(void **st)
{
    (void)st;
    int bad = 0;
    for (int s = 0; s < 2; s++) {
        double ha = holes_of(pool(SCENES[s], "adaptive")), hs = holes_of(pool(SCENES[s], "sparse"));
        int ok = hs >= BEHAV_SPARSE_HOLES_RATIO * ha && hs > 0.0;
        print_message("%s: sparse holes %.4f%% vs adaptive %.4f%% (want >= %.0fx): %s\n", SCENES[s],
                      100.0 * hs, 100.0 * ha, BEHAV_SPARSE_HOLES_RATIO, ok ? "ok" : "FAIL");
        bad += !ok;
    }
    if (bad) fail_msg("sparse holes not %.0fx the adaptive ones in %d scene(s)", BEHAV_SPARSE_HOLES_RATIO, bad);
}

static void test_behaviour_splat_holes(void **st)
{
    (void)st;
    int bad = 0;
    for (int s = 0; s < 2; s++) {
        double hp = holes_of(pool(SCENES[s], "splat")), hs = holes_of(pool(SCENES[s], "sparse"));
        int ok = hp < hs;
        print_message("%s: splat holes %.4f%% vs sparse %.4f%% (want fewer): %s\n", SCENES[s], 100.0 * hp,
                      100.0 * hs, ok ? "ok" : "FAIL");
        bad += !ok;
    }
    if (bad) fail_msg("splatting does not reduce holes in %d scene(s)", bad);
}

/* Per scene (the bear met it in session 7: one-sided colour steps and sub-pixel occlusion edges). */
static void behaviour_adaptive_psnr(int s)
{
    double pa = psnr_of(pool(SCENES[s], "adaptive")), pd = psnr_of(pool(SCENES[s], "dense"));
    int ok = pa >= pd - BEHAV_ADAPTIVE_PSNR_SLACK_DB;
    print_message("%s: PSNR adaptive %.2f dB vs dense %.2f dB (want >= dense - %.1f): %s\n", SCENES[s], pa, pd,
                  BEHAV_ADAPTIVE_PSNR_SLACK_DB, ok ? "ok" : "FAIL");
    if (!ok) fail_msg("%s: adaptive PSNR too low", SCENES[s]);
}

static void test_behaviour_adaptive_psnr_mannequin(void **st)
{
    (void)st;
    behaviour_adaptive_psnr(0);
}

static void test_behaviour_adaptive_psnr_bear(void **st)
{
    (void)st;
    behaviour_adaptive_psnr(1);
}

static void test_behaviour_adaptive_wrong_surface(void **st)
{
    (void)st;
    int bad = 0;
    for (int s = 0; s < 2; s++) {
        pooled p = pool(SCENES[s], "adaptive");
        assert_true(p.both > 0);
        double w = (double)p.wrong / (double)p.both;
        int ok = w < BEHAV_ADAPTIVE_WRONG_MAX;
        print_message("%s: adaptive wrong surface %.4f%% (want < %.1f%%): %s\n", SCENES[s], 100.0 * w,
                      100.0 * BEHAV_ADAPTIVE_WRONG_MAX, ok ? "ok" : "FAIL");
        bad += !ok;
    }
    if (bad) fail_msg("adaptive wrong surface too high in %d scene(s)", bad);
}

int main(int argc, char **argv)
{
    (void)argc;
    /* run from the repository root, or anywhere: then walk up from the executable's folder */
    if (access("tests/golden/MANIFEST", R_OK) != 0 && argv[0] && strchr(argv[0], '/')) {
        char probe[1300];
        snprintf(root, sizeof root, "%s", argv[0]);
        for (char *sl; (sl = strrchr(root, '/'));) {
            *sl = 0;
            snprintf(probe, sizeof probe, "%s/tests/golden/MANIFEST", root);
            if (access(probe, R_OK) == 0) break;
        }
        if (access(probe, R_OK) != 0) snprintf(root, sizeof root, ".");
    }
    fresh = getenv("LDIR_GOLDEN_FRESH");
    const struct CMUnitTest stored[] = {
        cmocka_unit_test(test_manifest_complete),
        cmocka_unit_test(test_stored_goldens_wellformed),
        cmocka_unit_test(test_tolerances_sane),
    };
    const struct CMUnitTest regression[] = {
        cmocka_unit_test(test_manifest_complete),
        cmocka_unit_test(test_stored_goldens_wellformed),
        cmocka_unit_test(test_tolerances_sane),
        cmocka_unit_test(test_fresh_manifest_matches),
        cmocka_unit_test(test_fresh_resolution),
        cmocka_unit_test(test_fresh_channels),
        cmocka_unit_test(test_fresh_finite),
        cmocka_unit_test(test_fresh_match_goldens),
    };
    /* Issue 5's behaviour checks: they run with every fresh render (make test). The bear's PSNR
     * and the wrong surface ran on demand (`make behaviour`) until session 7: the first was not met,
     * the second by too thin a margin (0.98 % against 1 %). Both hold now (bear 28.53 against the
     * 28.50 it needs, mannequin wrong surface 0.87 %), and the set renders the same pixels with
     * llvmpipe on 128-bit vectors as on this machine's native width (the capture and the truth are
     * the same bits), so CPUs that differ there do not move them. */
    const struct CMUnitTest behaviour[] = {
        cmocka_unit_test(test_behaviour_adaptive_holes),
        cmocka_unit_test(test_behaviour_sparse_holes),
        cmocka_unit_test(test_behaviour_splat_holes),
        cmocka_unit_test(test_behaviour_adaptive_psnr_mannequin),
        cmocka_unit_test(test_behaviour_adaptive_psnr_bear),
        cmocka_unit_test(test_behaviour_adaptive_wrong_surface),
    };
    if (!fresh || !*fresh) return cmocka_run_group_tests_name("golden (stored set)", stored, NULL, image_cache_free);
    /* two groups, so that the report separates "pixels changed" from "the method misbehaves" */
    int r = cmocka_run_group_tests_name("golden regression (fresh renders)", regression, NULL,
                                       image_cache_free);
    int b = cmocka_run_group_tests_name("behaviour, issue 5 (fresh renders vs truth)", behaviour, NULL,
                                        image_cache_free);
    if (r) fprintf(stderr, "test_golden: %d regression test(s) failed: pixels differ from tests/golden/\n", r);
    if (b) fprintf(stderr, "test_golden: %d behaviour assertion(s) failed (issue 5)\n", b);
    return r || b;
}
