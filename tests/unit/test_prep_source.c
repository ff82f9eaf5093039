/* test_prep_source.c: adaptive/source.txt, prep's index (data/prep_source.h), on a small
 * synthetic dataset prepped in the test (synth_dataset.h's box and rods, 16 views at 96x72): it
 * binds adaptive/ to the exact views it was made from and to its own files, each refusal says
 * why, and the version 1 file of an older prep is still read. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "data/dataset.h"
#include "core/fsutil.h"
#include "prep/prep.h"
#include "data/prep_source.h"
#include "synth_dataset.h"

#define NV 16

static char tmpdir[256], dsdir[512], addir[600], srcfile[700], saved[65536];
static size_t nsaved;
static dataset ds;

static const synth_scene rods = {synth_rods_cast, synth_rods_rgb_smooth};

static int setup(void **st)
{
    (void)st;
    const synth_opts so = synth_rods_capture(NV, &rods);
    if (synth_dataset_setup("prep_source", &so, tmpdir, sizeof tmpdir, dsdir, sizeof dsdir, &ds)) return -1;
    snprintf(addir, sizeof addir, "%s/%s", dsdir, PREP_DIR);
    snprintf(srcfile, sizeof srcfile, "%s/%s", addir, PREP_SOURCE);
    FILE *f = fopen(srcfile, "rb");
    if (!f) return -1;
    nsaved = fread(saved, 1, sizeof saved - 1, f);
    fclose(f);
    return 0;
}

static int teardown(void **st)
{
    (void)st;
    return synth_dataset_done(&ds, tmpdir);
}

static void put_source(const char *text, size_t n)
{
    FILE *f = fopen(srcfile, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, n, f), n);
    fclose(f);
}

/* prep_source_check must fail with LDIR_EFORMAT and a message holding what. */
static void expect_refusal(const dataset *d, const char *what)
{
    ldir_err e = {0};
    assert_int_equal(prep_source_check(addir, d, &e), LDIR_EFORMAT);
    if (!strstr(e.msg, what)) fail_msg("'%s' does not say '%s'", e.msg, what);
}

static void test_bound_to_its_views(void **st)
{
    (void)st;
    ldir_err e = {0};
    put_source(saved, nsaved);
    assert_int_equal(prep_source_check(addir, &ds, &e), 0);
    /* the views as prep read them, against a dataset whose index now says otherwise */
    dataset d = ds;
    d.views = malloc(sizeof *d.views * (size_t)ds.nviews);
    memcpy(d.views, ds.views, sizeof *d.views * (size_t)ds.nviews);
    d.views[3].crc ^= 1u;
    expect_refusal(&d, "view 3 (dense/0003.exr) is not the one prep read");
    expect_refusal(&d, "captured or imported again after prep");
    d.views[3].crc ^= 1u;
    d.views[1].sparse = 1;
    expect_refusal(&d, "view 1 (dense/0001.exr) is sparse in views.txt, prep read it as dense");
    d.views[1].sparse = 0;
    d.nviews = NV - 1;
    expect_refusal(&d, "was prepped from 16 views, the dataset has 15");
    free(d.views);
}

static void test_own_files_and_checksum(void **st)
{
    (void)st;
    char text[sizeof saved + 64];
    /* a line after the checksum line; the checksum line changed; an edit above it */
    put_source(saved, nsaved);
    memcpy(text, saved, nsaved);
    memcpy(text + nsaved, "view 0 dense 0\n", 15);
    put_source(text, nsaved + 15);
    expect_refusal(&ds, "must be the last line");
    memcpy(text, saved, nsaved);
    char *sum = strstr(text, "\nchecksum ") + 10;
    *sum = *sum == '0' ? '1' : '0';
    put_source(text, nsaved);
    expect_refusal(&ds, "source.txt: checksum mismatch (index says");
    /* the lookup table's bytes */
    put_source(saved, nsaved);
    char lut[800];
    snprintf(lut, sizeof lut, "%s/%s", addir, PREP_LOOKUP);
    FILE *f = fopen(lut, "r+b");
    assert_non_null(f);
    int c = fgetc(f);
    rewind(f);
    fputc(c ^ 4, f);
    fclose(f);
    expect_refusal(&ds, "lookup.bin: checksum mismatch (index says");
    f = fopen(lut, "r+b");
    assert_non_null(f);
    fputc(c, f);
    fclose(f);
    ldir_err e = {0};
    assert_int_equal(prep_source_check(addir, &ds, &e), 0);
}

/* An older prep's "ldir-source 1 HEX" (the fingerprint alone) is still read; no source.txt at all
 * passes with a warning. */
static void test_older_versions(void **st)
{
    (void)st;
    ldir_err e = {0};
    uint64_t fp;
    assert_int_equal(dataset_fingerprint(&ds, &fp, &e), 0);
    char v1[64];
    int n = snprintf(v1, sizeof v1, "ldir-source 1 %016llx\n", (unsigned long long)fp);
    put_source(v1, (size_t)n);
    assert_int_equal(prep_source_check(addir, &ds, &e), 0);
    n = snprintf(v1, sizeof v1, "ldir-source 1 %016llx\n", (unsigned long long)(fp ^ 1));
    put_source(v1, (size_t)n);
    expect_refusal(&ds, "was prepped from other data");
    assert_int_equal(unlink(srcfile), 0);
    assert_int_equal(prep_source_check(addir, &ds, &e), 0);
    put_source(saved, nsaved);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bound_to_its_views),
        cmocka_unit_test(test_own_files_and_checksum),
        cmocka_unit_test(test_older_versions),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
