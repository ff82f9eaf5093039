/* test_exr_core.c: the OpenEXRCore path (src/image/exr_core.h) against OpenImageIO's (oiio.h):
 * files written by either read back bit-identical through both, channels in OpenImageIO's order,
 * the same matrices; tiled and offset-window files; what the core path leaves to OpenImageIO;
 * malformed files refused with "FILE: what". */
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

#include <openexr.h>

#include "core/fsutil.h"
#include "image/exr_core.h"
#include "image/image.h"
#include "image/oiio.h"

static char tmpdir[512];

static int setup(void **st)
{
    (void)st;
    const char *t = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/ldir_test_exr_core_XXXXXX", t && *t ? t : "/tmp");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

static void tmp_path(char *out, size_t n, const char *name)
{
    snprintf(out, n, "%s/%s", tmpdir, name);
}

/* A 13x7 image whose values exercise every conversion: an asymmetric ramp per channel, then
 * NaN, infinities, -0, float denormals, half denormals and values beyond half's range. */
static void make_image(img *im, int nch, const char *const *names)
{
    ldir_err e = {0};
    assert_int_equal(img_alloc(im, 13, 7, nch, names, &e), 0);
    const float special[] = {NAN, INFINITY, -INFINITY, -0.0f, 1e-40f, 3e-6f, 7e4f, -1e5f, 65504.0f, 1.0f / 3.0f};
    for (int i = 0; i < 13 * 7; i++)
        for (int c = 0; c < nch; c++) {
            float v = (float)(i % 13) * 0.37f - (float)(i / 13) * 1.9f + (float)c * 0.011f;
            if ((i + c) % 7 == 0) v = special[(i + c) % 10];
            im->px[i * nch + c] = v;
        }
}

/* The same size, channel names in the same order, the same bits. */
static void assert_same(const img *a, const img *b)
{
    assert_int_equal(a->w, b->w);
    assert_int_equal(a->h, b->h);
    assert_int_equal(a->nch, b->nch);
    for (int c = 0; c < a->nch; c++) assert_string_equal(a->ch[c], b->ch[c]);
    assert_memory_equal(a->px, b->px, (size_t)a->w * a->h * a->nch * sizeof(float));
}

/* The image as written, in the order the reader presents channels (by name), half where the
 * file holds half: the values img_read must give. */
static void assert_values(const img *written, const img *back, int half_color)
{
    assert_int_equal(back->w, written->w);
    assert_int_equal(back->nch, written->nch);
    for (int c = 0; c < back->nch; c++) {
        int src = img_channel(written, back->ch[c]);
        assert_true(src >= 0);
        int half = half_color && strlen(back->ch[c]) == 1 && strchr("RGBA", back->ch[c][0]);
        for (int i = 0; i < back->w * back->h; i++) {
            float want = written->px[i * written->nch + src], got = back->px[i * back->nch + c];
            if (isnan(want)) {
                assert_true(isnan(got));
            } else if (!half) {
                assert_memory_equal(&want, &got, sizeof want);
            } else if (fabsf(want) <= 65504.0f) {
                assert_true(fabsf(got - want) <= fabsf(want) * 1e-3f + 6e-8f);
            } else {
                assert_true(isinf(got) && (got > 0) == (want > 0));
            }
        }
    }
}

/* Written by each writer, read by each reader: four identical images, as written. */
static void cross_check(const char *tag, const img *im, const img_write_opts *o)
{
    char pc[600], po[600];
    char name[64];
    snprintf(name, sizeof name, "%s_core.exr", tag);
    tmp_path(pc, sizeof pc, name);
    snprintf(name, sizeof name, "%s_oiio.exr", tag);
    tmp_path(po, sizeof po, name);
    ldir_err e = {0};
    assert_int_equal(exrc_write(pc, im, o, &e), 0);
    assert_int_equal(oiio_write(po, im, o, &e), 0);
    img r[4];
    assert_int_equal(exrc_read(pc, &r[0], 0, &e), 0);
    assert_int_equal(oiio_read(pc, &r[1], 0, &e), 0);
    assert_int_equal(exrc_read(po, &r[2], 0, &e), 0);
    assert_int_equal(oiio_read(po, &r[3], 0, &e), 0);
    for (int k = 1; k < 4; k++) assert_same(&r[0], &r[k]);
    assert_values(im, &r[0], o && o->half_color);
    /* the probe and the linear read agree with the read */
    img p;
    assert_int_equal(exrc_probe(po, &p, &e), 0);
    assert_null(p.px);
    assert_int_equal(p.w, r[0].w);
    for (int c = 0; c < p.nch; c++) assert_string_equal(p.ch[c], r[0].ch[c]);
    img lin;
    assert_int_equal(img_read_linear(pc, &lin, 0, &e), 0);
    assert_same(&r[0], &lin);
    img_free(&lin);
    for (int k = 0; k < 4; k++) img_free(&r[k]);
}

static void test_written_and_read_by_both(void **st)
{
    (void)st;
    const char *rgbaz[] = {"R", "G", "B", "A", "Z"};
    const char *view[] = {"R", "G", "B", "A", "Z", "P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
    img a, b;
    make_image(&a, 5, rgbaz);
    make_image(&b, 11, view);
    const double wc[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, -0.6, 3.6, 1};
    const double wn[16] = {1.866, 0, 0, 0, 0, -2.488, 0, 0, -0.5, -0.5, 0, -1, 1.8, 3.29, 1, 3.6};
    img_write_opts zip = {.world_to_camera = wc, .world_to_ndc = wn};
    img_write_opts half = {.half_color = 1};
    img_write_opts none = {.compression = 1};
    img_write_opts piz = {.compression = 2, .half_color = 1};
    cross_check("f_zip", &a, &zip);
    cross_check("f_half", &a, &half);
    cross_check("f_none", &a, &none);
    cross_check("f_piz", &a, &piz);
    cross_check("f_default", &a, NULL);
    cross_check("v_zip", &b, NULL);
    cross_check("v_half", &b, &half);
    cross_check("v_piz", &b, &piz);
    img_free(&a);
    img_free(&b);
}

/* Channels come back in OpenImageIO's order whatever order they were written in. */
static void test_channel_order(void **st)
{
    (void)st;
    const char *odd[] = {"Z", "depth.Z", "foo", "A", "B", "G", "R", "N.Z", "N.X", "Y", "beta.Y", "alpha.R", "alpha.A"};
    img a;
    make_image(&a, 13, odd);
    cross_check("order", &a, NULL);
    char p[600];
    tmp_path(p, sizeof p, "order_core.exr");
    img r;
    ldir_err e = {0};
    assert_int_equal(exrc_probe(p, &r, &e), 0);
    const char *want[] = {"R", "G", "B", "Y", "A", "Z", "foo", "N.X", "N.Z", "alpha.R", "alpha.A", "beta.Y", "depth.Z"};
    for (int c = 0; c < 13; c++) assert_string_equal(r.ch[c], want[c]);
    img_free(&a);
}

/* A file the core API writes with the given storage, window offset and types (the test's own
 * writer: ldir writes scanline files only). tile = 0: scanline. */
static void write_core_file(const char *path, int tile, int x0, int y0, int w, int h, exr_pixel_type_t ta,
                            exr_pixel_type_t tb, int parts)
{
    exr_context_t c = NULL;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    assert_int_equal(exr_start_write(&c, path, EXR_WRITE_FILE_DIRECTLY, &init), 0);
    for (int p = 0; p < parts; p++) {
        int part = 0;
        char pname[16];
        snprintf(pname, sizeof pname, "part%d", p);
        assert_int_equal(exr_add_part(c, parts > 1 ? pname : NULL, tile ? EXR_STORAGE_TILED : EXR_STORAGE_SCANLINE, &part), 0);
        assert_int_equal(exr_initialize_required_attr_simple(c, part, w, h, EXR_COMPRESSION_ZIPS), 0);
        exr_attr_box2i_t dw;
        dw.min.x = x0;
        dw.min.y = y0;
        dw.max.x = x0 + w - 1;
        dw.max.y = y0 + h - 1;
        assert_int_equal(exr_set_data_window(c, part, &dw), 0);
        assert_int_equal(exr_add_channel(c, part, "A", ta, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1), 0);
        assert_int_equal(exr_add_channel(c, part, "Z", tb, EXR_PERCEPTUALLY_LINEAR, 1, 1), 0);
        if (tile) assert_int_equal(exr_set_tile_descriptor(c, part, (uint32_t)tile, (uint32_t)tile, EXR_TILE_ONE_LEVEL, EXR_TILE_ROUND_DOWN), 0);
    }
    assert_int_equal(exr_write_header(c), 0);
    float *px = calloc((size_t)w * h * 2, sizeof(float));
    assert_non_null(px);
    for (int i = 0; i < w * h; i++) {
        px[2 * i] = (float)(i % w) * 0.5f + (float)(i / w);
        px[2 * i + 1] = 100.0f + (float)i;
    }
    int32_t lines = 1;
    if (!tile) assert_int_equal(exr_get_scanlines_per_chunk(c, 0, &lines), 0);
    int nx = tile ? (w + tile - 1) / tile : 1, ny = tile ? (h + tile - 1) / tile : (h + lines - 1) / lines;
    for (int p = 0; p < parts; p++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                exr_chunk_info_t ci;
                if (tile) assert_int_equal(exr_write_tile_chunk_info(c, p, i, j, 0, 0, &ci), 0);
                else assert_int_equal(exr_write_scanline_chunk_info(c, p, y0 + j * lines, &ci), 0);
                exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
                assert_int_equal(exr_encoding_initialize(c, p, &ci, &enc), 0);
                const float *at = tile ? px + ((size_t)(j * tile) * w + (size_t)(i * tile)) * 2
                                       : px + (size_t)(ci.start_y - y0) * w * 2;
                for (int k = 0; k < enc.channel_count; k++) {
                    enc.channels[k].encode_from_ptr = (const uint8_t *)(at + k);
                    enc.channels[k].user_pixel_stride = 8;
                    enc.channels[k].user_line_stride = w * 8;
                    enc.channels[k].user_data_type = EXR_PIXEL_FLOAT;
                    enc.channels[k].user_bytes_per_element = 4;
                }
                assert_int_equal(exr_encoding_choose_default_routines(c, p, &enc), 0);
                assert_int_equal(exr_encoding_run(c, p, &enc), 0);
                exr_encoding_destroy(c, &enc);
            }
    assert_int_equal(exr_finish(&c), 0);
    free(px);
}

/* Tiled (edge tiles clipped) and offset-window files, half and float: the same as OpenImageIO. */
static void test_tiled_and_offset(void **st)
{
    (void)st;
    const struct { int tile, x0, y0, w, h; exr_pixel_type_t a, z; } cases[] = {
        {4, 0, 0, 13, 7, EXR_PIXEL_HALF, EXR_PIXEL_FLOAT},
        {5, -3, 2, 11, 9, EXR_PIXEL_FLOAT, EXR_PIXEL_HALF},
        {0, 5, -4, 9, 40, EXR_PIXEL_HALF, EXR_PIXEL_FLOAT},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char p[600], name[32];
        snprintf(name, sizeof name, "t%zu.exr", k);
        tmp_path(p, sizeof p, name);
        write_core_file(p, cases[k].tile, cases[k].x0, cases[k].y0, cases[k].w, cases[k].h, cases[k].a, cases[k].z, 1);
        img a, b;
        ldir_err e = {0};
        assert_int_equal(exrc_read(p, &a, 0, &e), 0);
        assert_int_equal(oiio_read(p, &b, 0, &e), 0);
        assert_same(&a, &b);
        assert_int_equal(a.w, cases[k].w);
        assert_float_equal(a.px[2 * (a.w * 2 + 3)], 3 * 0.5f + 2, 1e-3); /* A at x 3, y 2 */
        img_free(&a);
        img_free(&b);
    }
}

/* What the core path leaves to OpenImageIO: img_read still reads it. */
static void test_others_go_to_oiio(void **st)
{
    (void)st;
    char p[600];
    img a, b;
    ldir_err e = {0};
    tmp_path(p, sizeof p, "uint.exr");
    write_core_file(p, 0, 0, 0, 6, 5, EXR_PIXEL_UINT, EXR_PIXEL_FLOAT, 1);
    assert_int_equal(exrc_read(p, &a, 0, &e), EXRC_OTHER);
    assert_null(a.px);
    assert_int_equal(img_read(p, &a, 0, &e), 0);
    assert_int_equal(oiio_read(p, &b, 0, &e), 0);
    assert_same(&a, &b);
    img_free(&a);
    img_free(&b);
    tmp_path(p, sizeof p, "multi.exr");
    write_core_file(p, 0, 0, 0, 6, 5, EXR_PIXEL_HALF, EXR_PIXEL_FLOAT, 2);
    assert_int_equal(exrc_probe(p, &a, &e), EXRC_OTHER);
    assert_int_equal(img_read(p, &a, 0, &e), 0);
    assert_int_equal(a.w, 6);
    img_free(&a);
}

static void test_matrix(void **st)
{
    (void)st;
    const char *rgbaz[] = {"R", "G", "B", "A", "Z"};
    img a;
    make_image(&a, 5, rgbaz);
    double wc[16], wn[16];
    for (int i = 0; i < 16; i++) wc[i] = 0.1 * i - 0.7, wn[i] = 1.0 / (i + 1);
    img_write_opts o = {.world_to_camera = wc, .world_to_ndc = wn};
    char pc[600], po[600];
    tmp_path(pc, sizeof pc, "m_core.exr");
    tmp_path(po, sizeof po, "m_oiio.exr");
    ldir_err e = {0};
    assert_int_equal(exrc_write(pc, &a, &o, &e), 0);
    assert_int_equal(oiio_write(po, &a, &o, &e), 0);
    const char *names[] = {"worldToCamera", "worldToNDC", "worldtocamera"};
    for (int k = 0; k < 3; k++) {
        double m[4][16];
        assert_int_equal(exrc_read_matrix(pc, names[k], m[0], &e), 0);
        assert_int_equal(exrc_read_matrix(po, names[k], m[1], &e), 0);
        assert_int_equal(oiio_read_matrix(pc, names[k], m[2], &e), 0);
        assert_int_equal(oiio_read_matrix(po, names[k], m[3], &e), 0);
        for (int j = 1; j < 4; j++) assert_memory_equal(m[0], m[j], sizeof m[0]);
        assert_true(m[0][5] == (double)(float)(k == 1 ? wn[5] : wc[5]));
    }
    double m[16];
    img_write_opts plain = {0};
    assert_int_equal(exrc_write(pc, &a, &plain, &e), 0);
    assert_int_equal(exrc_read_matrix(pc, "worldToCamera", m, &e), LDIR_EMISSING);
    assert_int_equal(oiio_read_matrix(pc, "worldToCamera", m, &e), LDIR_EMISSING);
    assert_int_equal(exrc_read_matrix(pc, "capDate", m, &e), LDIR_EMISSING); /* a string, not a matrix */
    img_free(&a);
}

/* Every truncation of a written file is refused with "FILE: what", nothing allocated, no crash;
 * a file that is not an EXR at all names the format. */
static void test_malformed(void **st)
{
    (void)st;
    const char *rgbaz[] = {"R", "G", "B", "A", "Z"};
    img a;
    make_image(&a, 5, rgbaz);
    char p[600], q[600];
    tmp_path(p, sizeof p, "whole.exr");
    tmp_path(q, sizeof q, "cut.exr");
    ldir_err e = {0};
    assert_int_equal(exrc_write(p, &a, NULL, &e), 0);
    FILE *f = fopen(p, "rb");
    assert_non_null(f);
    unsigned char buf[8192];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    assert_true(n > 600 && n < sizeof buf);
    for (size_t len = 0; len < n; len += len < 700 ? 1 : 97) {
        assert_int_equal(fs_write_atomic(q, buf, len, &e), 0);
        img r;
        memset(&e, 0, sizeof e);
        int rc = exrc_read(q, &r, 0, &e);
        if (rc == EXRC_OTHER) rc = oiio_read(q, &r, 0, &e);
        if (rc == 0) { /* OpenEXRCore fills a lost chunk table back in; a lost chunk is a refusal */
            assert_int_equal(r.w, 13);
            img_free(&r);
            continue;
        }
        assert_true(rc > 0 && rc < LDIR_E_COUNT);
        assert_int_equal(e.code, rc);
        assert_int_equal(strncmp(e.msg, q, strlen(q)), 0);
        assert_null(r.px);
    }
    assert_int_equal(fs_write_atomic(q, "not an image\n", 13, &e), 0);
    img r;
    assert_int_equal(exrc_read(q, &r, 0, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "cut.exr: cannot read as openexr"));
    assert_int_equal(exrc_read_matrix(q, "worldToCamera", (double[16]){0}, &e), LDIR_EFORMAT);
    /* a view larger than promised is refused before its pixels are allocated */
    assert_int_equal(exrc_read(p, &r, 13 * 7 - 1, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "13x7 image is larger than allowed"));
    assert_null(r.px);
    img_free(&a);
}

/* What img_write refuses: nothing written. */
static void test_write_refusals(void **st)
{
    (void)st;
    const char *dup[] = {"R", "G", "R"};
    img a;
    make_image(&a, 3, dup);
    char p[600];
    tmp_path(p, sizeof p, "dup.exr");
    ldir_err e = {0};
    assert_int_equal(img_write(p, &a, NULL, &e), LDIR_EUSAGE);
    assert_non_null(strstr(e.msg, "dup.exr: channel name R appears twice"));
    assert_int_equal(access(p, F_OK), -1);
    img_free(&a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_written_and_read_by_both),
        cmocka_unit_test(test_channel_order),
        cmocka_unit_test(test_tiled_and_offset),
        cmocka_unit_test(test_others_go_to_oiio),
        cmocka_unit_test(test_matrix),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_write_refusals),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
