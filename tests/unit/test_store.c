/* test_store.c: the patch store (store.h): round trip, the normal code's error bound, old files
 * without normals, and corrupt files rejected with the right code before any allocation they would
 * ask for. */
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

#include "core/fsutil.h"
#include "core/le.h"
#include "core/vmath.h"
#include "data/store.h"

static char tmpdir[256], good[512], bad[512];
static const int VW[3] = {40, 30, 20}, VH[3] = {20, 25, 10};

/* Pixels whose values encode their position, so a flip or a swap shows. */
static void fill(int w, int h, int seed, float *rgb, float *depth, uint8_t *valid)
{
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            const int k = j * w + i;
            valid[k] = (uint8_t)((i + j + seed) % 5 != 0);
            depth[k] = 1.0f + 0.01f * i + 0.1f * j + seed;
            rgb[3 * k] = (float)i / w;
            rgb[3 * k + 1] = (float)j / h;
            rgb[3 * k + 2] = (float)seed / 4;
        }
}

static void write_good(void)
{
    store_writer w;
    ldir_err e = {0};
    assert_int_equal(store_writer_open(&w, good, 3, VW, VH, &e), 0);
    float rgb[3 * 200], depth[200];
    uint8_t valid[200];
    fill(7, 5, 1, rgb, depth, valid);
    store_meta m = {.view = 1, .found_view = 2, .flags = STORE_F_MOVED, .x0 = 3, .y0 = 4, .x1 = 10,
                    .y1 = 9, .y_min = 0.25, .y_max = 0.5};
    uint32_t id;
    assert_int_equal(store_writer_add(&w, &m, rgb, depth, valid, &id, &e), 0);
    assert_int_equal(id, 0);
    fill(20, 10, 2, rgb, depth, valid);
    m = (store_meta){.view = 2, .found_view = 2, .x0 = 0, .y0 = 0, .x1 = 20, .y1 = 10,
                     .y_min = -1, .y_max = 2};
    assert_int_equal(store_writer_add(&w, &m, rgb, depth, valid, &id, &e), 0);
    assert_int_equal(id, 1);
    assert_int_equal(store_writer_close(&w, &e), 0);
}

static int setup(void **st)
{
    (void)st;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/ldir_test_store_XXXXXX");
    if (!mkdtemp(tmpdir)) return -1;
    snprintf(good, sizeof good, "%s/%s", tmpdir, STORE_FILE);
    snprintf(bad, sizeof bad, "%s/bad.bin", tmpdir);
    return 0;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

static void test_round_trip(void **st)
{
    (void)st;
    write_good();
    store s;
    ldir_err e = {0};
    assert_int_equal(store_open(tmpdir, &s, &e), 0);
    assert_int_equal(s.npatch, 2);
    assert_int_equal(s.nview, 3);
    assert_int_equal(s.view_w[2], 20);
    assert_int_equal(s.view_h[1], 25);
    store_patch p;
    assert_int_equal(store_load_patch(&s, 0, &p, &e), 0);
    assert_int_equal(p.view, 1);
    assert_int_equal(p.found_view, 2);
    assert_int_equal(p.flags, STORE_F_MOVED);
    assert_int_equal(p.x0, 3);
    assert_int_equal(p.y1, 9);
    assert_int_equal(p.w, 7);
    assert_int_equal(p.h, 5);
    assert_true(p.y_min == 0.25 && p.y_max == 0.5);
    float rgb[3 * 200], depth[200];
    uint8_t valid[200];
    fill(7, 5, 1, rgb, depth, valid);
    for (int k = 0; k < 35; k++) {
        assert_int_equal(p.valid[k], valid[k]);
        for (int c = 0; c < 3; c++) assert_true(p.normal[3 * k + c] == 0.0f); /* none written */
        if (!valid[k]) {
            assert_true(p.depth[k] == 0.0f && p.rgb[3 * k] == 0.0f);
            continue;
        }
        assert_true(p.depth[k] == depth[k]); /* float depth is exact */
        for (int c = 0; c < 3; c++) /* 8-bit colour: half a step */
            assert_true(fabsf(p.rgb[3 * k + c] - rgb[3 * k + c]) <= 0.5f / 255.0f + 1e-6f);
    }
    store_patch_free(&p);
    assert_int_equal(store_load_patch(&s, 1, &p, &e), 0);
    assert_int_equal(p.w * p.h, 200);
    store_patch_free(&p);
    assert_int_equal(store_load_patch(&s, 2, &p, &e), LDIR_EUSAGE);
    store_close(&s);
}

static long file_read(const char *path, uint8_t **buf)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    *buf = malloc((size_t)n);
    assert_int_equal(fread(*buf, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    return n;
}

static void file_write(const char *path, const uint8_t *buf, long n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(buf, 1, (size_t)n, f), (size_t)n);
    fclose(f);
}

/* The header's checksum made right for the bytes after it (FNV-1a 64, store.h), so that a test
 * of one field's check reaches that check instead of stopping at the checksum. */
static void restamp(uint8_t *b, long n)
{
    if (n < 64) return;
    uint64_t h = 14695981039346656037ULL;
    for (long i = 64; i < n; i++) h = (h ^ b[i]) * 1099511628211ULL;
    le_put_u64(b + 56, h ? h : 1);
}

/* Open a corrupted copy (checksum restamped); returns the error code and checks the message
 * names the file. */
static int open_bad(const uint8_t *buf, long n)
{
    uint8_t *c = malloc(n > 0 ? (size_t)n : 1);
    memcpy(c, buf, (size_t)n);
    restamp(c, n);
    file_write(bad, c, n);
    free(c);
    store s;
    ldir_err e = {0};
    int rc = store_open_file(bad, &s, &e);
    if (rc) assert_non_null(strstr(e.msg, "bad.bin"));
    store_close(&s);
    return rc;
}

static void test_corrupt(void **st)
{
    (void)st;
    write_good();
    uint8_t *orig, *b;
    const long n = file_read(good, &orig);
    b = malloc((size_t)n);
    const uint64_t off_index = le_get_u64(orig + 48);
    uint8_t *rec1;

    memcpy(b, orig, (size_t)n); /* unmodified copy opens */
    assert_int_equal(open_bad(b, n), 0);

    assert_int_equal(open_bad(b, n - 10), LDIR_EFORMAT);          /* truncated */
    assert_int_equal(open_bad(b, 20), LDIR_EFORMAT);              /* truncated header */
    b[0] = 'X';                                                    /* bad magic */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    memcpy(b, orig, (size_t)n);
    le_put_u32(b + 8, 2); /* version */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    memcpy(b, orig, (size_t)n);
    le_put_u32(b + 20, 0x7fffffff); /* absurd patch count */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    assert_int_equal(le_get_u32(orig + 12), STORE_FLAG_NORMALS); /* the writer always sets it */
    memcpy(b, orig, (size_t)n);
    le_put_u32(b + 12, STORE_FLAG_NORMALS | 2u); /* an unknown flag bit */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    le_put_u32(b + 12, 0x80000000u);
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    le_put_u32(b + 12, 0); /* flags 0 says 8 w h per patch, the records say 12 w h */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);

    memcpy(b, orig, (size_t)n);
    rec1 = b + off_index + STORE_RECORD_BYTES;
    le_put_u32(rec1 + 48, 0xfffffff0u); /* offset out of range */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    memcpy(b, orig, (size_t)n);
    le_put_u32(rec1 + 56, 8 * 200 + 8); /* size does not match the rectangle */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    memcpy(b, orig, (size_t)n);
    assert_int_equal(le_get_u64(rec1 + 56), 12 * 200);
    le_put_u32(rec1 + 56, 8 * 200); /* the size without normals, in a file that has them */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);

    memcpy(b, orig, (size_t)n);
    le_put_u32(rec1 + 20, 21); /* x1 = 21 > width 20 of view 2 */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    memcpy(b, orig, (size_t)n);
    le_put_u32(rec1 + 12, 20); /* x0 = x1: empty */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);

    memcpy(b, orig, (size_t)n);
    le_put_u32(rec1 + 4, 3); /* view id 3, only 3 views */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);
    memcpy(b, orig, (size_t)n);
    le_put_u32(rec1 + 8, 99); /* found view out of range */
    assert_int_equal(open_bad(b, n), LDIR_EFORMAT);

    /* a bad valid byte is caught when the patch loads */
    memcpy(b, orig, (size_t)n);
    const uint64_t off0 = le_get_u64(b + off_index + 48);
    b[off0 + 7 * 35] = 7;
    restamp(b, n);
    file_write(bad, b, n);
    store s;
    store_patch p;
    ldir_err e = {0};
    assert_int_equal(store_open_file(bad, &s, &e), 0);
    assert_int_equal(store_load_patch(&s, 0, &p, &e), LDIR_EFORMAT);
    assert_null(p.rgb);
    assert_null(p.normal);
    assert_int_equal(store_load_patch(&s, 1, &p, &e), 0);
    store_patch_free(&p);
    store_close(&s);

    /* 48 inverted bytes in a patch's pixels, the header untouched: the checksum refuses the file
     * (without it the patch loaded and rendered a different picture) */
    memcpy(b, orig, (size_t)n);
    assert_true(le_get_u64(orig + 56) != 0); /* the writer always sets it */
    for (int k = 0; k < 48; k++) b[off0 + k] ^= 0xff;
    file_write(bad, b, n);
    assert_int_equal(store_open_file(bad, &s, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "the file is damaged"));
    le_put_u64(b + 56, 0); /* a file from before the checksum: opened, not checked */
    file_write(bad, b, n);
    assert_int_equal(store_open_file(bad, &s, &e), 0);
    store_close(&s);

    /* random bit flips: rejected or loadable, never a crash (ASan build) */
    srand(7);
    for (int t = 0; t < 300; t++) {
        memcpy(b, orig, (size_t)n);
        for (int k = 0; k < 3; k++) b[rand() % n] ^= (uint8_t)(1u << (rand() % 8));
        file_write(bad, b, n);
        if (store_open_file(bad, &s, &e) == 0) {
            for (uint32_t i = 0; i < s.npatch; i++)
                if (store_load_patch(&s, i, &p, &e) == 0) store_patch_free(&p);
            store_close(&s);
        }
    }
    assert_int_equal(store_open("/nonexistent_dir_ldir", &s, &e), LDIR_EMISSING);
    free(b);
    free(orig);
}

/* Angle in degrees between the unit vector a (double) and b. */
static double angle_deg(const double a[3], const float b[3])
{
    const double b0 = b[0], b1 = b[1], b2 = b[2];
    const double cx = a[1] * b2 - a[2] * b1, cy = a[2] * b0 - a[0] * b2, cz = a[0] * b1 - a[1] * b0;
    const double dot = a[0] * b0 + a[1] * b1 + a[2] * b2;
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), dot) * 180.0 / LDIR_PI;
}

/* A uniformly distributed unit vector (Marsaglia's rejection from the cube). */
static void random_unit(double n[3])
{
    for (;;) {
        double l = 0;
        for (int c = 0; c < 3; c++) {
            n[c] = 2.0 * rand() / RAND_MAX - 1.0;
            l += n[c] * n[c];
        }
        if (l > 1e-4 && l <= 1) {
            l = sqrt(l);
            for (int c = 0; c < 3; c++) n[c] /= l;
            return;
        }
    }
}

#define UNIT_TOL 1e-6 /* |decoded| - 1: float rounding of a double unit vector */

/* The octahedral code: every unit vector comes back within STORE_NORMAL_MAX_ERR_DEG, including
 * the axes, the octahedron's edges and the folded seam z = 0; every code but "none" decodes to a
 * finite unit vector; zero and non-finite input encode to "none". */
static void test_normal_code(void **st)
{
    (void)st;
    srand(11);
    double worst = 0;
    int16_t q[2];
    float b[3];
    for (int t = 0; t < 300000; t++) {
        double a[3];
        random_unit(a);
        switch (t % 6) { /* special places: a zero component, or z tiny on either side */
        case 1: a[2] = 0; break;
        case 2: a[0] = 0; break;
        case 3: a[2] = (t % 12 < 6 ? 1 : -1) * 1e-7; break;
        default: break;
        }
        const double l = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        for (int c = 0; c < 3; c++) a[c] /= l;
        const float f[3] = {(float)a[0], (float)a[1], (float)a[2]};
        store_normal_encode(f, q);
        assert_false(q[0] == STORE_NORMAL_NONE && q[1] == STORE_NORMAL_NONE);
        store_normal_decode(q, b);
        const double err = angle_deg(a, b);
        if (err > worst) worst = err;
    }
    for (int ax = 0; ax < 6; ax++) { /* the six axis directions, and a non-unit input */
        double a[3] = {0, 0, 0};
        a[ax % 3] = ax < 3 ? 1 : -1;
        const float f[3] = {(float)(7 * a[0]), (float)(7 * a[1]), (float)(7 * a[2])};
        store_normal_encode(f, q);
        store_normal_decode(q, b);
        assert_true(angle_deg(a, b) < 1e-9);
    }
    print_message("octahedral snorm16: worst angle %.5f deg (bound %.5f)\n", worst,
                  STORE_NORMAL_MAX_ERR_DEG);
    assert_true(worst < STORE_NORMAL_MAX_ERR_DEG);
    assert_true(STORE_NORMAL_MAX_ERR_DEG < 0.01);

    const float nogood[4][3] = {{0, 0, 0}, {NAN, 0, 1}, {0, INFINITY, 0}, {-INFINITY, 1, 1}};
    for (int k = 0; k < 4; k++) {
        store_normal_encode(nogood[k], q);
        assert_true(q[0] == STORE_NORMAL_NONE && q[1] == STORE_NORMAL_NONE);
        b[0] = b[1] = b[2] = 5;
        store_normal_decode(q, b);
        assert_true(b[0] == 0 && b[1] == 0 && b[2] == 0);
    }
    /* every other code, including -32768 in one component: a finite unit vector */
    for (int32_t u = INT16_MIN; u <= INT16_MAX; u += (u < INT16_MIN + 4 || u > INT16_MAX - 4) ? 1 : 61)
        for (int32_t v = INT16_MIN; v <= INT16_MAX; v += (v < INT16_MIN + 4 || v > INT16_MAX - 4) ? 1 : 61) {
            if (u == INT16_MIN && v == INT16_MIN) continue;
            q[0] = (int16_t)u;
            q[1] = (int16_t)v;
            store_normal_decode(q, b);
            const double l = sqrt((double)b[0] * b[0] + (double)b[1] * b[1] + (double)b[2] * b[2]);
            assert_true(isfinite(l) && fabs(l - 1) < UNIT_TOL);
        }
}

/* Normals through the writer and the reader: known ones within the bound, unknown ones (zero,
 * NaN) and those of invalid pixels as (0, 0, 0); a patch written with meta.normal NULL has none. */
static void test_normals_round_trip(void **st)
{
    (void)st;
    enum { PW = 9, PH = 7, N = PW * PH };
    float rgb[3 * N], depth[N], nrm[3 * N];
    uint8_t valid[N];
    double want[3 * N];
    fill(PW, PH, 3, rgb, depth, valid);
    srand(5);
    for (int k = 0; k < N; k++) {
        random_unit(want + 3 * k);
        const float scale = k % 3 == 0 ? 1.0f : 0.5f; /* the writer normalises */
        for (int c = 0; c < 3; c++) nrm[3 * k + c] = scale * (float)want[3 * k + c];
        if (k % 7 == 2) nrm[3 * k] = nrm[3 * k + 1] = nrm[3 * k + 2] = 0.0f; /* unknown */
        if (k % 7 == 4) nrm[3 * k + 1] = NAN;                                /* unknown */
    }
    store_writer w;
    ldir_err e = {0};
    assert_int_equal(store_writer_open(&w, good, 3, VW, VH, &e), 0);
    store_meta m = {.view = 0, .found_view = 0, .x0 = 30, .y0 = 10, .x1 = 30 + PW, .y1 = 10 + PH,
                    .y_min = 0, .y_max = 1, .normal = nrm};
    assert_int_equal(store_writer_add(&w, &m, rgb, depth, valid, NULL, &e), 0);
    m.normal = NULL;
    assert_int_equal(store_writer_add(&w, &m, rgb, depth, valid, NULL, &e), 0);
    assert_int_equal(store_writer_close(&w, &e), 0);

    store s;
    store_patch p;
    assert_int_equal(store_open_file(good, &s, &e), 0);
    assert_int_equal(s.flags, STORE_FLAG_NORMALS);
    assert_int_equal(s.index[0].size, 12 * N);
    assert_int_equal(store_load_patch(&s, 0, &p, &e), 0);
    assert_non_null(p.normal);
    int known = 0, unknown = 0, invalid = 0;
    for (int k = 0; k < N; k++) {
        const float *b = p.normal + 3 * k;
        if (!valid[k] || k % 7 == 2 || k % 7 == 4) {
            assert_true(b[0] == 0 && b[1] == 0 && b[2] == 0);
            if (valid[k]) unknown++;
            else invalid++;
            continue;
        }
        assert_true(angle_deg(want + 3 * k, b) < STORE_NORMAL_MAX_ERR_DEG);
        known++;
    }
    assert_true(known > 20 && unknown > 5 && invalid > 5); /* each case really occurred */
    store_patch_free(&p);
    assert_null(p.normal);
    assert_int_equal(store_load_patch(&s, 1, &p, &e), 0);
    assert_non_null(p.normal);
    for (int k = 0; k < 3 * N; k++) assert_true(p.normal[k] == 0.0f);
    store_patch_free(&p);
    const uint64_t off0 = s.index[0].offset;
    store_close(&s);

    /* a code on an invalid pixel (a writer other than ours) is read as unknown */
    uint8_t *buf;
    const long n = file_read(good, &buf);
    int inv = 0;
    while (valid[inv]) inv++;
    le_put_u32(buf + off0 + 8 * N + 4 * inv, 0x12340567u);
    restamp(buf, n);
    file_write(bad, buf, n);
    assert_int_equal(store_open_file(bad, &s, &e), 0);
    assert_int_equal(store_load_patch(&s, 0, &p, &e), 0);
    assert_true(p.normal[3 * inv] == 0 && p.normal[3 * inv + 1] == 0 && p.normal[3 * inv + 2] == 0);
    store_patch_free(&p);
    store_close(&s);
    free(buf);
}

/* A file in the layout before normals (flags 0, 8 w h bytes a patch), built byte by byte: it
 * loads, with normal NULL; the same bytes claiming normals are refused. */
static void test_old_layout(void **st)
{
    (void)st;
    enum { PW = 3, PH = 2, N = PW * PH, DATA = 64 + 8 * N, VIEWS = DATA, INDEX = VIEWS + 8,
           SIZE = INDEX + 64 };
    uint8_t f[SIZE] = {0};
    memcpy(f, STORE_MAGIC, 8);
    le_put_u32(f + 8, STORE_VERSION);
    le_put_u32(f + 12, 0);
    le_put_u32(f + 16, 1);    /* one view */
    le_put_u32(f + 20, 1);    /* one patch */
    le_put_u64(f + 24, SIZE);
    le_put_u64(f + 32, 64);
    le_put_u64(f + 40, VIEWS);
    le_put_u64(f + 48, INDEX);
    uint8_t *px = f + 64;
    for (int k = 0; k < N; k++) {
        for (int c = 0; c < 3; c++) px[3 * k + c] = (uint8_t)(40 * k + c);
        const float d = 1.0f + k;
        uint32_t bits;
        memcpy(&bits, &d, 4);
        le_put_u32(px + 3 * N + 4 * k, bits);
        px[7 * N + k] = (uint8_t)(k != 4);
    }
    le_put_u32(f + VIEWS, 10);
    le_put_u32(f + VIEWS + 4, 8);
    uint8_t *r = f + INDEX; /* id 0, view 0, found 0, rectangle [2, 5) x [1, 3) */
    le_put_u32(r + 12, 2);
    le_put_u32(r + 16, 1);
    le_put_u32(r + 20, 2 + PW);
    le_put_u32(r + 24, 1 + PH);
    le_put_u64(r + 48, 64);
    le_put_u64(r + 56, 8 * N);
    file_write(bad, f, SIZE);
    store s;
    store_patch p;
    ldir_err e = {0};
    assert_int_equal(store_open_file(bad, &s, &e), 0);
    assert_int_equal(s.flags, 0);
    assert_int_equal(store_load_patch(&s, 0, &p, &e), 0);
    assert_null(p.normal);
    assert_int_equal(p.w, PW);
    assert_int_equal(p.x0, 2);
    for (int k = 0; k < N; k++) {
        assert_int_equal(p.valid[k], k != 4);
        if (k == 4) continue;
        assert_true(p.depth[k] == 1.0f + k);
        assert_true(fabsf(p.rgb[3 * k + 2] - (40 * k + 2) / 255.0f) < 1e-6f);
    }
    store_patch_free(&p);
    store_close(&s);
    le_put_u32(f + 12, STORE_FLAG_NORMALS); /* records of 8 w h cannot hold normals */
    assert_int_equal(open_bad(f, SIZE), LDIR_EFORMAT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_corrupt),
        cmocka_unit_test(test_normal_code),
        cmocka_unit_test(test_normals_round_trip),
        cmocka_unit_test(test_old_layout),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
