/* test_core.c: lexer, checked sizes, fault-injecting allocator, file helpers. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/lex.h"
#include "core/vmath.h"

static void test_lex_lines_and_comments(void **st)
{
    (void)st;
    const char *text = "# header\n\nsphere  1 2.5\t-3e2 # trailing\n   \nbox\r\n";
    lex L;
    ldir_err e = {0};
    assert_int_equal(lex_open_mem(&L, "t.scene", text, strlen(text), &e), 0);
    assert_true(lex_next(&L));
    assert_int_equal(L.line, 3);
    assert_int_equal(L.ntok, 4);
    assert_true(lex_is(&L, 0, "sphere"));
    double v;
    assert_int_equal(lex_num(&L, 3, "z", &v, &e), 0);
    assert_true(v == -300.0);
    assert_true(lex_next(&L));
    assert_int_equal(L.line, 5);
    assert_true(lex_is(&L, 0, "box"));
    assert_int_equal(L.ntok, 1);
    assert_false(lex_next(&L));
    lex_close(&L);
}

static void test_lex_rejects_bad_numbers(void **st)
{
    (void)st;
    const char *text = "a nan inf 0x10 1e999 12abc 7\n";
    lex L;
    ldir_err e = {0};
    assert_int_equal(lex_open_mem(&L, "t.path", text, strlen(text), &e), 0);
    assert_true(lex_next(&L));
    double v;
    for (int i = 1; i <= 5; i++) {
        e.code = 0;
        assert_int_equal(lex_num(&L, i, "x", &v, &e), LDIR_ESYNTAX);
        assert_true(strncmp(e.msg, "t.path:1: ", 10) == 0);
    }
    assert_int_equal(lex_num(&L, 6, "x", &v, &e), 0);
    assert_int_equal(lex_num(&L, 7, "x", &v, &e), LDIR_ESYNTAX); /* missing */
    long n;
    assert_int_equal(lex_int(&L, 6, "count", 1, 5, &n, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "count 7"));
    assert_int_equal(lex_want(&L, 3, "a", &e), LDIR_ESYNTAX);
    assert_non_null(strstr(e.msg, "unexpected '0x10'"));
    lex_close(&L);
}

static void test_lex_rejects_binary_and_missing(void **st)
{
    (void)st;
    const char text[] = "sphere\0garbage";
    lex L;
    ldir_err e = {0};
    assert_int_equal(lex_open_mem(&L, "bin.scene", text, sizeof text, &e), LDIR_EFORMAT);
    assert_int_equal(lex_open(&L, "/nonexistent/x.scene", LEX_MAX_FILE, &e), LDIR_EMISSING);
    assert_non_null(strstr(e.msg, "/nonexistent/x.scene: "));
    /* UTF-8 only: well-formed multi-byte text passes; a bad byte fails at its line */
    const char good[] = "name caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82\n";
    assert_int_equal(lex_open_mem(&L, "ok.scene", good, sizeof good - 1, &e), 0);
    lex_close(&L);
    static const char *const bad[] = {
        "a\nb \xe9\n",            /* Latin-1 */
        "a\nb \xc0\xaf\n",        /* overlong '/' */
        "a\nb \xed\xa0\x80\n",    /* a surrogate */
        "a\nb \xf4\x90\x80\x80\n", /* above U+10FFFF */
        "a\nb \xe2\x82\n",        /* cut short */
        "a\nb \x80\n",            /* a lone continuation byte */
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        memset(&e, 0, sizeof e);
        assert_int_equal(lex_open_mem(&L, "u.scene", bad[k], strlen(bad[k]), &e), LDIR_EFORMAT);
        assert_non_null(strstr(e.msg, "u.scene:2: not UTF-8 text (byte 0x"));
    }
    memset(&e, 0, sizeof e);
    assert_int_equal(lex_open_mem(&L, "n.scene", "a\n\nb\0c", 6, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "n.scene:3: not a text file (NUL byte)"));
}

/* Readers open only regular files: a FIFO (open() would block until a writer came) and a device
 * (/dev/zero never ends) are refused at once, with what they are. alarm() turns a hang into a
 * failure. */
static void test_readers_refuse_non_regular(void **st)
{
    (void)st;
    char dir[] = "/tmp/ldir_test_core_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char fifo[256], link[256];
    snprintf(fifo, sizeof fifo, "%s/fifo.scene", dir);
    snprintf(link, sizeof link, "%s/zero.scene", dir);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    assert_int_equal(symlink("/dev/zero", link), 0);
    alarm(20);
    lex L;
    ldir_err e = {0};
    assert_int_equal(lex_open(&L, fifo, LEX_MAX_FILE, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "fifo.scene: not a regular file (a FIFO)"));
    assert_int_equal(lex_open(&L, link, LEX_MAX_FILE, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "zero.scene: not a regular file (a character device)"));
    assert_int_equal(lex_open(&L, dir, LEX_MAX_FILE, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "not a regular file (a folder)"));
    int fd = -2;
    assert_int_equal(fs_open_regular(fifo, &fd, &e), LDIR_EIO);
    assert_int_equal(fd, -1);
    alarm(0);
    /* a symlink to a regular file is a regular file */
    char real[256];
    snprintf(real, sizeof real, "%s/real.scene", dir);
    assert_int_equal(fs_write_atomic(real, "name x\n", 7, &e), 0);
    assert_int_equal(unlink(link), 0);
    assert_int_equal(symlink(real, link), 0);
    assert_int_equal(lex_open(&L, link, LEX_MAX_FILE, &e), 0);
    assert_int_equal(L.len, 7);
    lex_close(&L);
    fs_remove_tree(dir);
}

/* Writers replace only regular files: a FIFO, a symlink to a device and a folder are refused
 * before anything is written, and fs_commit refuses them too (removing its temporary file). */
static void test_writers_refuse_non_regular(void **st)
{
    (void)st;
    char dir[] = "/tmp/ldir_test_core_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char fifo[256], link[256], tmp[256], sub[256];
    snprintf(fifo, sizeof fifo, "%s/out.json", dir);
    snprintf(link, sizeof link, "%s/null.json", dir);
    snprintf(sub, sizeof sub, "%s/sub", dir);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    assert_int_equal(symlink("/dev/null", link), 0);
    ldir_err e = {0};
    assert_int_equal(fs_mkdirs(sub, &e), 0);
    assert_int_equal(fs_write_atomic(fifo, "x", 1, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "out.json: not a regular file (a FIFO): refusing to replace it"));
    assert_int_equal(fs_write_atomic(link, "x", 1, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "(a character device)"));
    assert_int_equal(fs_write_atomic(sub, "x", 1, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "(a folder)"));
    snprintf(tmp, sizeof tmp, "%s/.out.tmp1.json", dir);
    assert_int_equal(fs_write_atomic(tmp, "x", 1, &e), 0);
    assert_int_equal(fs_commit(tmp, fifo, &e), LDIR_EIO);
    assert_false(fs_exists(tmp));
    struct stat sb;
    assert_int_equal(stat(fifo, &sb), 0);
    assert_true(S_ISFIFO(sb.st_mode));
    assert_int_equal(lstat(link, &sb), 0);
    assert_true(S_ISLNK(sb.st_mode));
    assert_int_equal(fs_check_writable(fifo, &e), LDIR_EIO);
    snprintf(tmp, sizeof tmp, "%s/new.json", dir);
    assert_int_equal(fs_check_writable(tmp, &e), 0); /* absent: fine */
    fs_remove_tree(dir);
}

/* err_prefix puts the input's place in front and keeps the code; a long name is elided in its
 * middle, so the reason always fits (a 5000-'#' pattern used to push it out of the message). */
static void test_err_place(void **st)
{
    (void)st;
    ldir_err e = {0};
    err_set(&e, LDIR_EDEGENERATE, NULL, 0, "warp: singular LDI camera");
    assert_int_equal(err_prefix(&e, "walk.path", 7, "frame %d", 12), LDIR_EDEGENERATE);
    assert_string_equal(e.msg, "walk.path:7: frame 12: warp: singular LDI camera");
    assert_int_equal(e.code, LDIR_EDEGENERATE);
    err_set(&e, LDIR_EFORMAT, "m.obj", 0, "cannot import mesh");
    err_prefix(&e, "a.scene", 3, NULL);
    assert_string_equal(e.msg, "a.scene:3: m.obj: cannot import mesh");
    char name[5100];
    memset(name, '#', 5000);
    strcpy(name + 5000, "END.exr");
    err_set(&e, LDIR_ERANGE, name, 0, "path too long");
    assert_true(strlen(e.msg) < sizeof e.msg - 1);
    assert_non_null(strstr(e.msg, "##...###"));
    assert_non_null(strstr(e.msg, "END.exr: path too long"));
    err_prefix(&e, name, 2, "frame %d", 1); /* twice elided: both names, and still the reason */
    assert_non_null(strstr(e.msg, "END.exr:2: frame 1: "));
    assert_non_null(strstr(e.msg, "path too long"));
    assert_string_equal(err_thread_why(EAGAIN), "out of memory or over the limit on threads");
}

static void test_lex_too_many_tokens(void **st)
{
    (void)st;
    char text[4096] = "";
    for (int i = 0; i < LEX_MAX_TOKENS + 3; i++) strcat(text, "1 ");
    lex L;
    ldir_err e = {0};
    assert_int_equal(lex_open_mem(&L, "t", text, strlen(text), &e), 0);
    assert_true(lex_next(&L));
    assert_true(lex_overflow(&L));
    assert_int_equal(lex_want(&L, 3, "x", &e), LDIR_ESYNTAX);
    lex_close(&L);
}

static void test_alloc_sizes_and_faults(void **st)
{
    (void)st;
    size_t n;
    assert_int_equal(alloc_size3(1000, 1000, 4, &n), 0);
    assert_true(n == 4000000);
    assert_int_equal(alloc_size3(SIZE_MAX / 2, 3, 1, &n), -1);
    assert_int_equal(alloc_size3(65536, 65536, 2, &n), -1); /* 8 GiB > LDIR_ALLOC_MAX */
    alloc_fail_at(2);
    void *a = ldir_malloc(10);
    void *b = ldir_malloc(10);
    assert_non_null(a);
    assert_null(b);
    alloc_fail_at(0);
    ldir_free(a);
    /* a reader under fault injection fails cleanly on every allocation */
    const char *text = "x 1\n";
    for (long k = 1; k <= 2; k++) {
        lex L;
        ldir_err e = {0};
        alloc_fail_at(k);
        int rc = lex_open_mem(&L, "t", text, strlen(text), &e);
        alloc_fail_at(0);
        if (rc == 0) lex_close(&L);
        else assert_int_equal(rc, LDIR_ENOMEM);
    }
}

static void test_grow(void **st)
{
    (void)st;
    int *a = NULL;
    size_t cap = 0;
    assert_int_equal(ldir_grow((void **)&a, &cap, 0, sizeof *a, 16), 0); /* no-op */
    assert_null(a);
    assert_int_equal(ldir_grow((void **)&a, &cap, 1, sizeof *a, 16), 0);
    assert_true(a && cap == 16);
    for (int i = 0; i < 16; i++) a[i] = i;
    assert_int_equal(ldir_grow((void **)&a, &cap, 40, sizeof *a, 16), 0); /* 16 -> 32 -> 64 */
    assert_true(cap == 64);
    for (int i = 0; i < 16; i++) assert_int_equal(a[i], i); /* content kept */
    int *old = a;
    assert_int_equal(ldir_grow((void **)&a, &cap, 64, sizeof *a, 16), 0); /* fits: no call */
    assert_ptr_equal(a, old);
    /* a size past LDIR_ALLOC_MAX, or one whose doubling would overflow, is refused untouched */
    assert_int_equal(ldir_grow((void **)&a, &cap, LDIR_ALLOC_MAX, sizeof *a, 16), LDIR_GROW_RANGE);
    assert_int_equal(ldir_grow((void **)&a, &cap, SIZE_MAX, 1, 16), LDIR_GROW_RANGE);
    assert_true(a == old && cap == 64);
    alloc_fail_at(1);
    assert_int_equal(ldir_grow((void **)&a, &cap, 65, sizeof *a, 16), LDIR_GROW_NOMEM);
    alloc_fail_at(0);
    assert_true(a == old && cap == 64);
    ldir_free(a);
}

static void test_angles(void **st)
{
    (void)st;
    const double P = 2.0 * LDIR_PI;
    /* ang_wrap: [0, p) */
    assert_true(ang_wrap(-90.0, 360.0) == 270.0);
    assert_true(ang_wrap(360.0, 360.0) == 0.0);
    assert_true(ang_wrap(725.0, 360.0) == 5.0);
    assert_true(ang_wrap(-1e-300, P) == 0.0); /* -tiny + 2 pi rounds to 2 pi: mapped to 0 */
    assert_true(ang_wrap(-1e-300, 360.0) == 0.0);
    assert_true(isnan(ang_wrap(NAN, 360.0)));
    /* ang_wrap_signed: (-p/2, p/2]; both half turns land on +p/2 */
    assert_true(ang_wrap_signed(180.0, 360.0) == 180.0);
    assert_true(ang_wrap_signed(-180.0, 360.0) == 180.0);
    assert_true(ang_wrap_signed(540.0, 360.0) == 180.0);
    assert_true(ang_wrap_signed(190.0, 360.0) == -170.0);
    assert_true(ang_wrap_signed(-190.0, 360.0) == 170.0);
    assert_true(ang_wrap_signed(-1e-300, 360.0) == -1e-300); /* exact: no rounding to 0 */
    /* ang_dist: [0, p/2], symmetric */
    assert_true(ang_dist(359.0, 1.0, 360.0) == 2.0);
    assert_true(ang_dist(1.0, 359.0, 360.0) == 2.0);
    assert_true(ang_dist(10.0, 190.0, 360.0) == 180.0);
    assert_true(ang_dist(-30.0, 30.0, 360.0) == 60.0);
    assert_true(fabs(ang_dist(0.1, P - 0.1, P) - 0.2) < 1e-12);
}

static void test_tmp_names(void **st)
{
    (void)st;
    char out[256];
    ldir_err e = {0};
    assert_int_equal(fs_tmp_name("dir/x.exr", out, sizeof out, &e), 0);
    assert_true(strncmp(out, "dir/.x.tmp", 10) == 0);
    assert_true(strcmp(out + strlen(out) - 4, ".exr") == 0);
}

static void test_atomic_write(void **st)
{
    (void)st;
    char dir[] = "/tmp/ldir_test_core_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256];
    snprintf(path, sizeof path, "%s/a/b/c.txt", dir);
    ldir_err e = {0};
    assert_int_equal(fs_write_atomic(path, "hello", 5, &e), 0);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    char buf[16] = {0};
    assert_int_equal(fread(buf, 1, sizeof buf, f), 5);
    fclose(f);
    assert_string_equal(buf, "hello");
    assert_int_equal(fs_remove_tree(dir), 0);
    assert_false(fs_exists(dir));
}

static void test_swap_dir(void **st)
{
    (void)st;
    char dir[] = "/tmp/ldir_test_swap_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char dst[256], tmp[256], f[300];
    ldir_err e = {0};
    snprintf(dst, sizeof dst, "%s/out", dir);
    snprintf(tmp, sizeof tmp, "%s/.out.tmp", dir);
    /* first time: a plain rename */
    snprintf(f, sizeof f, "%s/v.txt", tmp);
    assert_int_equal(fs_write_atomic(f, "old", 3, &e), 0);
    assert_int_equal(fs_swap_dir(tmp, dst, &e), 0);
    assert_false(fs_exists(tmp));
    /* then an exchange: dst holds the new content, the old folder is gone */
    assert_int_equal(fs_write_atomic(f, "new", 3, &e), 0);
    assert_int_equal(fs_swap_dir(tmp, dst, &e), 0);
    assert_false(fs_exists(tmp));
    snprintf(f, sizeof f, "%s/v.txt", dst);
    FILE *fp = fopen(f, "rb");
    assert_non_null(fp);
    char buf[8] = {0};
    assert_int_equal(fread(buf, 1, sizeof buf, fp), 3);
    fclose(fp);
    assert_string_equal(buf, "new");
    fs_remove_tree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lex_lines_and_comments),
        cmocka_unit_test(test_lex_rejects_bad_numbers),
        cmocka_unit_test(test_lex_rejects_binary_and_missing),
        cmocka_unit_test(test_lex_too_many_tokens),
        cmocka_unit_test(test_readers_refuse_non_regular),
        cmocka_unit_test(test_writers_refuse_non_regular),
        cmocka_unit_test(test_err_place),
        cmocka_unit_test(test_alloc_sizes_and_faults),
        cmocka_unit_test(test_grow),
        cmocka_unit_test(test_angles),
        cmocka_unit_test(test_tmp_names),
        cmocka_unit_test(test_atomic_write),
        cmocka_unit_test(test_swap_dir),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
