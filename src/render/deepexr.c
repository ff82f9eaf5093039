/* deepexr.c: deep images (deepexr.h) as deep scanline OpenEXR files through OpenEXR's C API
 * (OpenEXRCore), and the validating reader. One scanline per chunk; a chunk = a cumulative sample
 * count table (int32 per pixel) + the sample data, channel by channel in the file's (alphabetical)
 * channel order, each channel's samples pixel by pixel. Everything on disk is little-endian
 * (core/le.h).
 *
 * Writing ZIPS: OpenEXRCore 3.1 (Debian 12) has no deep packing in its encode pipeline (its
 * default_pack_deep refuses, and nothing there compresses a count table), so the writer codes each
 * block itself (deepexr_zip: OpenEXR's ZIP coding over zlib) and hands OpenEXRCore the finished
 * chunk (exr_write_deep_scanline_chunk). The reader decompresses through OpenEXRCore's decode
 * pipeline, so what the writer codes is checked by OpenEXR's own decoder. */
#include "render/deepexr.h"

#include <math.h>
#include <openexr.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "core/alloc.h"
#include "core/le.h"
#include "core/fsutil.h"

#define DEEPEXR_NCH 5            /* R G B A Z */
#define DEEPEXR_PART "ldi"       /* the one part's name (deep files need one) */
#define DEEPEXR_ATTR_W2C "ldirWorldToCamera" /* m44d, ldir's w2c row-major (x right, y down, z fwd) */
#define DEEPEXR_ATTR_K "ldirCamera"          /* string "fx fy cx cy" */

/* Channel order of the data in a chunk: OpenEXR sorts channels by name. */
static const char *const deepexr_write_names[DEEPEXR_NCH] = {"A", "B", "G", "R", "Z"};

/* The error callback keeps OpenEXR's own message (it would print to stderr otherwise) in the
 * deepexr_msg of the call in progress on this thread (deepexr_cur, set while a context is open).
 * OpenEXRCore calls it with the context locked, so it asks the context for nothing. */
typedef struct deepexr_msg {
    char text[512];
} deepexr_msg;

static _Thread_local deepexr_msg *deepexr_cur;

static void deepexr_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    deepexr_msg *m = deepexr_cur;
    if (!m || m->text[0]) return; /* the first message is the cause */
    snprintf(m->text, sizeof m->text, "%s", msg ? msg : exr_get_default_error_message(code));
}

static const char *deepexr_why(const deepexr_msg *m, exr_result_t rv)
{
    return m->text[0] ? m->text : exr_get_default_error_message(rv);
}

/* IEEE half -> float (subnormals, infinities and NaN included). */
static float deepexr_get_f16(const unsigned char *p)
{
    unsigned h = (unsigned)p[0] | (unsigned)p[1] << 8;
    unsigned s = h >> 15, ex = (h >> 10) & 0x1f, man = h & 0x3ff;
    float v;
    if (ex == 0) v = ldexpf((float)man, -24);
    else if (ex == 31) v = man ? NAN : INFINITY;
    else v = ldexpf((float)(man | 0x400), (int)ex - 25);
    return s ? -v : v;
}

void deepexr_free(deepexr_image *d)
{
    if (!d) return;
    ldir_free(d->count);
    ldir_free(d->off);
    ldir_free(d->rgb);
    ldir_free(d->a);
    ldir_free(d->z);
    memset(d, 0, sizeof *d);
}

/* One scanline's chunk of d: the cumulative count table into tab (4 w bytes) and the samples into
 * buf, channel blocks in the file's order A B G R Z. Returns the data bytes. */
static size_t deepexr_pack_line(const deepexr_image *d, int y, unsigned char *tab, unsigned char *buf)
{
    size_t p0 = (size_t)y * (size_t)d->w;
    uint32_t k0 = d->off[p0], k1 = d->off[p0 + (size_t)d->w], ns = k1 - k0;
    for (int x = 0; x < d->w; x++) le_put_u32(tab + 4 * (size_t)x, d->off[p0 + (size_t)x + 1] - k0);
    for (uint32_t s = 0; s < ns; s++) {
        uint32_t k = k0 + s;
        le_put_f32(buf + 4 * ((size_t)0 * ns + s), d->a[k]);
        le_put_f32(buf + 4 * ((size_t)1 * ns + s), d->rgb[3 * (size_t)k + 2]);
        le_put_f32(buf + 4 * ((size_t)2 * ns + s), d->rgb[3 * (size_t)k + 1]);
        le_put_f32(buf + 4 * ((size_t)3 * ns + s), d->rgb[3 * (size_t)k]);
        le_put_f32(buf + 4 * ((size_t)4 * ns + s), d->z[k]);
    }
    return (size_t)ns * DEEPEXR_NCH * 4;
}

/* OpenEXR's ZIP block coding (what OpenEXRCore's internal_zip.c undoes): the bytes split into the
 * even- and the odd-indexed halves, each byte replaced by its difference from the one before
 * plus 128 (mod 256), then zlib. *outn = the compressed size, or n when compression would not
 * make the block smaller: the file then holds the raw bytes, which readers tell by the size. */
static int deepexr_zip(const unsigned char *raw, size_t n, unsigned char *scratch, unsigned char *out,
                       size_t outcap, int level, size_t *outn)
{
    *outn = n;
    if (n < 2) return 0;
    size_t half = (n + 1) / 2;
    for (size_t i = 0; i < n; i++) scratch[(i & 1) ? half + i / 2 : i / 2] = raw[i];
    int prev = scratch[0];
    for (size_t i = 1; i < n; i++) {
        int cur = scratch[i];
        scratch[i] = (unsigned char)(cur - prev + 128 + 256);
        prev = cur;
    }
    uLongf got = (uLongf)outcap;
    if (compress2(out, &got, scratch, (uLong)n, level) != Z_OK) return -1;
    if ((size_t)got < n) *outn = (size_t)got; /* equal would read as raw: keep the raw bytes */
    return 0;
}

/* Scratch of the writer, sized for the largest scanline. */
typedef struct deepexr_wbuf {
    unsigned char *tab, *buf, *ztab, *zbuf, *scratch;
    size_t tabn, bufn, ztabn, zbufn;
} deepexr_wbuf;

static void deepexr_wbuf_free(deepexr_wbuf *b)
{
    ldir_free(b->tab);
    ldir_free(b->buf);
    ldir_free(b->ztab);
    ldir_free(b->zbuf);
    ldir_free(b->scratch);
    memset(b, 0, sizeof *b);
}

static int deepexr_wbuf_init(deepexr_wbuf *b, const deepexr_image *d, int zip, const char *path,
                             ldir_err *e)
{
    memset(b, 0, sizeof *b);
    size_t maxline = 0;
    for (int y = 0; y < d->h; y++) {
        size_t p0 = (size_t)y * (size_t)d->w;
        size_t ns = d->off[p0 + (size_t)d->w] - d->off[p0];
        if (ns > maxline) maxline = ns;
    }
    if (alloc_size3(maxline ? maxline : 1, DEEPEXR_NCH, 4, &b->bufn) ||
        alloc_size3((size_t)d->w, 4, 1, &b->tabn))
        return err_set(e, LDIR_ERANGE, path, 0, "a scanline of the deep image is too large");
    b->tab = ldir_malloc(b->tabn);
    b->buf = ldir_malloc(b->bufn);
    if (zip) {
        b->ztabn = compressBound((uLong)b->tabn);
        b->zbufn = compressBound((uLong)b->bufn);
        b->ztab = ldir_malloc(b->ztabn);
        b->zbuf = ldir_malloc(b->zbufn);
        b->scratch = ldir_malloc(b->bufn > b->tabn ? b->bufn : b->tabn);
    }
    if (!b->tab || !b->buf || (zip && (!b->ztab || !b->zbuf || !b->scratch))) {
        deepexr_wbuf_free(b);
        return err_set(e, LDIR_ENOMEM, path, 0, "out of memory for a deep scanline");
    }
    return 0;
}

/* Header of the one deep scanline part: size, compression, channels, camera attributes. */
static exr_result_t deepexr_write_header(exr_context_t ctx, const deepexr_image *d, int zip)
{
    int part = 0;
    exr_result_t rv = exr_add_part(ctx, DEEPEXR_PART, EXR_STORAGE_DEEP_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctx, part, d->w, d->h,
                                                 zip ? EXR_COMPRESSION_ZIPS : EXR_COMPRESSION_NONE);
    for (int c = 0; c < DEEPEXR_NCH && rv == EXR_ERR_SUCCESS; c++)
        rv = exr_add_channel(ctx, part, deepexr_write_names[c], EXR_PIXEL_FLOAT,
                             EXR_PERCEPTUALLY_LINEAR, 1, 1);
    if (rv == EXR_ERR_SUCCESS && d->has_cam) {
        exr_attr_m44d_t m;
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) m.m[r * 4 + c] = d->c.w2c.m[r][c];
        rv = exr_attr_set_m44d(ctx, part, DEEPEXR_ATTR_W2C, &m);
        char k[160];
        snprintf(k, sizeof k, "%.17g %.17g %.17g %.17g", d->c.fx, d->c.fy, d->c.cx, d->c.cy);
        if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_string(ctx, part, DEEPEXR_ATTR_K, k);
        /* the standard attributes too (cam_exr_matrices): what other tools read */
        double wm[2][16];
        cam c = d->c;
        c.w = d->w;
        c.h = d->h;
        cam_exr_matrices(&c, wm[0], wm[1]);
        for (int i = 0; i < 2 && rv == EXR_ERR_SUCCESS; i++) {
            exr_attr_m44f_t mf;
            for (int j = 0; j < 16; j++) mf.m[j] = (float)wm[i][j];
            rv = exr_attr_set_m44f(ctx, part, i ? "worldToNDC" : "worldToCamera", &mf);
        }
    }
    if (rv == EXR_ERR_SUCCESS) rv = exr_write_header(ctx);
    return rv;
}

/* Scanline y: packed, ZIP-coded when asked (table and data each on its own, as OpenEXR does),
 * then handed to OpenEXRCore as the finished chunk. */
static exr_result_t deepexr_write_line(exr_context_t ctx, const deepexr_image *d, int y, int zip,
                                       int level, deepexr_wbuf *b)
{
    size_t nb = deepexr_pack_line(d, y, b->tab, b->buf), zt = b->tabn, zd = nb;
    const unsigned char *t = b->tab, *data = b->buf;
    if (zip) {
        if (deepexr_zip(b->tab, b->tabn, b->scratch, b->ztab, b->ztabn, level, &zt) ||
            deepexr_zip(b->buf, nb, b->scratch, b->zbuf, b->zbufn, level, &zd))
            return EXR_ERR_OUT_OF_MEMORY; /* zlib's own allocation failed */
        if (zt < b->tabn) t = b->ztab;
        if (zd < nb) data = b->zbuf;
    }
    return exr_write_deep_scanline_chunk(ctx, 0, y, data, zd, nb, t, zt);
}

int deepexr_write(const char *path, const deepexr_image *d, deepexr_comp comp, ldir_err *e)
{
    if (!path || !d || !d->off || d->w < 1 || d->h < 1)
        return err_set(e, LDIR_EUSAGE, path, 0, "deepexr_write: no deep image to write");
    if (comp != DEEPEXR_ZIPS && comp != DEEPEXR_NONE)
        return err_set(e, LDIR_EUSAGE, path, 0, "deepexr_write: unknown compression %d", (int)comp);
    if (d->w > CAM_MAX_RES || d->h > CAM_MAX_RES || d->n > DEEPEXR_MAX_SAMPLES)
        return err_set(e, LDIR_ERANGE, path, 0, "deep image of %dx%d with %zu samples is too large",
                       d->w, d->h, d->n);
    const int zip = comp == DEEPEXR_ZIPS;
    deepexr_wbuf b;
    int rc = deepexr_wbuf_init(&b, d, zip, path, e);
    if (rc) return rc;
    char tmp[2048];
    exr_context_t ctx = NULL;
    deepexr_msg msg = {{0}};
    if ((rc = fs_check_writable(path, e)) || (rc = fs_mkdirs_for(path, e)) ||
        (rc = fs_tmp_name(path, tmp, sizeof tmp, e)))
        goto done;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = deepexr_on_error;
    deepexr_cur = &msg;
    exr_result_t rv = exr_start_write(&ctx, tmp, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS) rv = deepexr_write_header(ctx, d, zip);
    int level = 4;
    if (rv == EXR_ERR_SUCCESS && zip) rv = exr_get_zip_compression_level(ctx, 0, &level);
    for (int y = 0; y < d->h && rv == EXR_ERR_SUCCESS; y++) rv = deepexr_write_line(ctx, d, y, zip, level, &b);
    exr_result_t fv = ctx ? exr_finish(&ctx) : EXR_ERR_SUCCESS;
    if (rv == EXR_ERR_SUCCESS) rv = fv;
    if (rv != EXR_ERR_SUCCESS) {
        unlink(tmp);
        rc = err_set(e, rv == EXR_ERR_OUT_OF_MEMORY ? LDIR_ENOMEM : LDIR_EIO, path, 0,
                     "cannot write the deep EXR: %s", deepexr_why(&msg, rv));
        goto done;
    }
    rc = fs_commit(tmp, path, e);
done:
    deepexr_cur = NULL;
    deepexr_wbuf_free(&b);
    return rc;
}

int deepexr_write_ldi(const char *path, const ldi *L, ldir_err *e)
{
    if (!L || !L->off || L->w < 1 || L->h < 1)
        return err_set(e, LDIR_EUSAGE, path, 0, "deepexr_write_ldi: no LDI to write");
    deepexr_image d;
    int rc = deepexr_from_ldi(L, &d, e);
    if (rc) return err_prefix(e, path, 0, NULL);
    rc = deepexr_write(path, &d, DEEPEXR_ZIPS, e);
    deepexr_free(&d);
    return rc;
}

int deepexr_write_frame(const char *path, const ldi *L, const cam *fc, ldir_err *e)
{
    deepexr_image d;
    int rc = deepexr_from_frame(L, fc, &d, e);
    if (rc) return err_prefix(e, path, 0, NULL);
    rc = deepexr_write(path, &d, DEEPEXR_ZIPS, e);
    deepexr_free(&d);
    return rc;
}

/* What the reader needs of one channel. */
typedef struct deepexr_ch {
    int found;
    int half;      /* 1 = HALF, 0 = FLOAT */
    size_t order;  /* byte offset factor: sum of the sizes of the channels before it in the file */
} deepexr_ch;

/* Optional camera attributes (written by deepexr_write_ldi); absent or malformed = no camera. */
static void deepexr_read_cam(exr_const_context_t ctx, deepexr_image *d)
{
    exr_attr_m44d_t m;
    const char *k = NULL;
    int32_t klen = 0;
    if (exr_attr_get_m44d(ctx, 0, DEEPEXR_ATTR_W2C, &m) != EXR_ERR_SUCCESS ||
        exr_attr_get_string(ctx, 0, DEEPEXR_ATTR_K, &klen, &k) != EXR_ERR_SUCCESS || !k || klen <= 0 ||
        klen > 200)
        return;
    char kb[256];
    memcpy(kb, k, (size_t)klen);
    kb[klen] = 0;
    double fx, fy, cx, cy;
    if (sscanf(kb, "%lf %lf %lf %lf", &fx, &fy, &cx, &cy) != 4 || !(fx > 0) || !(fy > 0) ||
        !isfinite(fx) || !isfinite(fy) || !isfinite(cx) || !isfinite(cy))
        return;
    m4 w2c;
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            if (!isfinite(m.m[r * 4 + c])) return;
            w2c.m[r][c] = m.m[r * 4 + c];
        }
    d->c.w = d->w;
    d->c.h = d->h;
    d->c.fx = fx;
    d->c.fy = fy;
    d->c.cx = cx;
    d->c.cy = cy;
    cam_set_pose(&d->c, w2c);
    d->has_cam = 1;
}

/* Header checks: one deep scanline part, a sane data window, one line per chunk, R G B A Z as HALF
 * or FLOAT. */
static int deepexr_header(exr_const_context_t ctx, const char *path, deepexr_image *d,
                          deepexr_ch ch[DEEPEXR_NCH], size_t *sample_bytes, int *y0, int *zipped,
                          ldir_err *e)
{
    static const char *const want[DEEPEXR_NCH] = {"R", "G", "B", "A", "Z"};
    exr_storage_t st;
    exr_compression_t comp;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *cl = NULL;
    if (exr_get_storage(ctx, 0, &st) != EXR_ERR_SUCCESS || st != EXR_STORAGE_DEEP_SCANLINE)
        return err_set(e, LDIR_EFORMAT, path, 0, "not a deep scanline EXR (part 0 is not deepscanline)");
    /* one scanline per chunk: NONE, RLE and ZIPS (ZIP's 16-line chunks are not read) */
    if (exr_get_compression(ctx, 0, &comp) != EXR_ERR_SUCCESS ||
        (comp != EXR_COMPRESSION_NONE && comp != EXR_COMPRESSION_RLE && comp != EXR_COMPRESSION_ZIPS))
        return err_set(e, LDIR_EFORMAT, path, 0,
                       "compression %d is not supported (NONE, RLE or ZIPS: oiiotool --compression zips)",
                       (int)comp);
    *zipped = comp != EXR_COMPRESSION_NONE;
    if (exr_get_data_window(ctx, 0, &dw) != EXR_ERR_SUCCESS)
        return err_set(e, LDIR_EFORMAT, path, 0, "no data window");
    int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w < 1 || h < 1 || w > CAM_MAX_RES || h > CAM_MAX_RES)
        return err_set(e, LDIR_EFORMAT, path, 0, "data window %lldx%lld is not in 1..%d",
                       (long long)w, (long long)h, CAM_MAX_RES);
    d->w = (int)w;
    d->h = (int)h;
    *y0 = dw.min.y;
    if (exr_get_channels(ctx, 0, &cl) != EXR_ERR_SUCCESS || !cl)
        return err_set(e, LDIR_EFORMAT, path, 0, "no channel list");
    size_t off = 0;
    memset(ch, 0, DEEPEXR_NCH * sizeof *ch);
    for (int i = 0; i < cl->num_channels; i++) {
        const exr_attr_chlist_entry_t *c = &cl->entries[i];
        size_t sz = c->pixel_type == EXR_PIXEL_HALF ? 2 : 4;
        if (c->x_sampling != 1 || c->y_sampling != 1)
            return err_set(e, LDIR_EFORMAT, path, 0, "channel %.*s is subsampled", c->name.length,
                           c->name.str);
        for (int k = 0; k < DEEPEXR_NCH; k++)
            if (c->name.length == 1 && c->name.str[0] == want[k][0]) {
                if (c->pixel_type != EXR_PIXEL_HALF && c->pixel_type != EXR_PIXEL_FLOAT)
                    return err_set(e, LDIR_EFORMAT, path, 0, "channel %s is not HALF or FLOAT", want[k]);
                ch[k].found = 1;
                ch[k].half = c->pixel_type == EXR_PIXEL_HALF;
                ch[k].order = off;
            }
        off += sz;
    }
    for (int k = 0; k < DEEPEXR_NCH; k++)
        if (!ch[k].found) return err_set(e, LDIR_EFORMAT, path, 0, "no channel %s", want[k]);
    *sample_bytes = off;
    return 0;
}

/* Most bytes one compressed byte can stand for: deflate's limit (258 bytes a match in a 2-bit code
 * at best) is 1032:1, OpenEXR's RLE's 64:1. A chunk that claims more is corrupt: refusing it
 * keeps what the reader allocates within DEEPEXR_INFLATE_MAX times the file's size. */
#define DEEPEXR_INFLATE_MAX 1032u

/* Line y's chunk: its info, checked against what the header allows before OpenEXRCore sizes a
 * buffer from it (tabn = the raw count table's bytes). Compressed parts are stored raw when
 * compression would not shrink them, so a packed size never exceeds its unpacked size. */
static exr_result_t deepexr_chunk(exr_const_context_t ctx, int y, size_t tabn, int zipped,
                                  exr_chunk_info_t *ci)
{
    exr_result_t rv = exr_read_scanline_chunk_info(ctx, 0, y, ci);
    if (rv != EXR_ERR_SUCCESS) return rv;
    if (ci->height != 1 || ci->sample_count_table_size > tabn || ci->packed_size > ci->unpacked_size ||
        (!zipped && (ci->sample_count_table_size != tabn || ci->packed_size != ci->unpacked_size)) ||
        (zipped && (ci->sample_count_table_size == 0 ||
                    ci->unpacked_size / DEEPEXR_INFLATE_MAX > ci->packed_size)))
        return EXR_ERR_CORRUPT_CHUNK;
    return EXR_ERR_SUCCESS;
}

/* Run the decode pipeline on chunk ci without unpacking into channels: with
 * EXR_DECODE_SAMPLE_DATA_ONLY the count table (dec->sample_count_table, cumulative, native), else
 * also the raw sample bytes (dec->unpacked_buffer, ci->unpacked_size bytes, little-endian). */
static exr_result_t deepexr_decode(exr_const_context_t ctx, const exr_chunk_info_t *ci, int table_only,
                                   int *started, exr_decode_pipeline_t *dec)
{
    exr_result_t rv;
    if (!*started) {
        rv = exr_decoding_initialize(ctx, 0, ci, dec);
        if (rv != EXR_ERR_SUCCESS) return rv;
        *started = 1;
    } else if ((rv = exr_decoding_update(ctx, 0, ci, dec)) != EXR_ERR_SUCCESS) {
        return rv;
    }
    dec->decode_flags = table_only ? EXR_DECODE_SAMPLE_DATA_ONLY : 0;
    rv = exr_decoding_choose_default_routines(ctx, 0, dec);
    dec->unpack_and_convert_fn = NULL; /* the samples are taken from unpacked_buffer */
    dec->realloc_nonimage_data_fn = NULL;
    if (rv == EXR_ERR_SUCCESS) rv = exr_decoding_run(ctx, 0, dec);
    return rv;
}

/* Pass 1: every line's count table, validated, into d->count; *total the samples in all. */
static int deepexr_read_counts(exr_const_context_t ctx, const char *path, deepexr_image *d, int y0,
                               int zipped, size_t sb, const deepexr_msg *msg, exr_decode_pipeline_t *dec,
                               int *started, size_t *total, ldir_err *e)
{
    size_t tabn = (size_t)d->w * 4;
    *total = 0;
    for (int y = 0; y < d->h; y++) {
        exr_chunk_info_t ci;
        exr_result_t rv = deepexr_chunk(ctx, y0 + y, tabn, zipped, &ci);
        if (rv == EXR_ERR_SUCCESS) rv = deepexr_decode(ctx, &ci, 1, started, dec);
        if (rv != EXR_ERR_SUCCESS)
            return err_set(e, LDIR_EFORMAT, path, 0, "scanline %d: bad chunk: %s", y, deepexr_why(msg, rv));
        const int32_t *tab = dec->sample_count_table;
        uint32_t prev = 0;
        for (int x = 0; x < d->w; x++) {
            int32_t cum = tab[x];
            if (cum < 0 || (uint32_t)cum < prev || (uint32_t)cum > DEEPEXR_MAX_SAMPLES)
                return err_set(e, LDIR_EFORMAT, path, 0,
                               "scanline %d: sample count table is corrupt at pixel %d", y, x);
            d->count[(size_t)y * (size_t)d->w + (size_t)x] = (uint32_t)cum - prev;
            prev = (uint32_t)cum;
        }
        if (*total + prev > DEEPEXR_MAX_SAMPLES)
            return err_set(e, LDIR_ERANGE, path, 0, "more than %zu samples", (size_t)DEEPEXR_MAX_SAMPLES);
        if (ci.unpacked_size != (uint64_t)prev * sb || (!prev && ci.packed_size))
            return err_set(e, LDIR_EFORMAT, path, 0,
                           "scanline %d: %llu data bytes for %u samples of %zu bytes", y,
                           (unsigned long long)ci.unpacked_size, prev, sb);
        *total += prev;
    }
    return 0;
}

/* Pass 2: the samples, channel by channel; a count table that changed since pass 1 is corrupt. */
static int deepexr_read_samples(exr_const_context_t ctx, const char *path, deepexr_image *d, int y0,
                                int zipped, size_t sb, const deepexr_ch ch[DEEPEXR_NCH],
                                const deepexr_msg *msg, exr_decode_pipeline_t *dec, int *started,
                                ldir_err *e)
{
    size_t tabn = (size_t)d->w * 4;
    for (int y = 0; y < d->h; y++) {
        exr_chunk_info_t ci;
        size_t p0 = (size_t)y * (size_t)d->w;
        uint32_t k0 = d->off[p0], ns = d->off[p0 + (size_t)d->w] - k0;
        if (!ns) continue;
        exr_result_t rv = deepexr_chunk(ctx, y0 + y, tabn, zipped, &ci);
        if (rv == EXR_ERR_SUCCESS && ci.unpacked_size != (uint64_t)ns * sb) rv = EXR_ERR_CORRUPT_CHUNK;
        if (rv == EXR_ERR_SUCCESS) rv = deepexr_decode(ctx, &ci, 0, started, dec);
        if (rv == EXR_ERR_SUCCESS && dec->sample_count_table[d->w - 1] != (int32_t)ns)
            rv = EXR_ERR_CORRUPT_CHUNK;
        if (rv != EXR_ERR_SUCCESS || !dec->unpacked_buffer)
            return err_set(e, LDIR_EFORMAT, path, 0, "scanline %d: cannot read samples: %s", y,
                           deepexr_why(msg, rv));
        const unsigned char *buf = dec->unpacked_buffer;
        float *dst[DEEPEXR_NCH] = {d->rgb, d->rgb, d->rgb, d->a, d->z};
        const size_t stride[DEEPEXR_NCH] = {3, 3, 3, 1, 1}, first[DEEPEXR_NCH] = {0, 1, 2, 0, 0};
        for (int c = 0; c < DEEPEXR_NCH; c++) {
            /* a channel's block starts after the blocks of the channels before it */
            const unsigned char *src = buf + ch[c].order * ns;
            for (uint32_t s = 0; s < ns; s++) {
                float v = ch[c].half ? deepexr_get_f16(src + 2 * (size_t)s) : le_get_f32(src + 4 * (size_t)s);
                dst[c][stride[c] * (k0 + s) + first[c]] = v;
            }
        }
    }
    return 0;
}

int deepexr_read(const char *path, deepexr_image *out, ldir_err *e)
{
    if (!out) return err_set(e, LDIR_EUSAGE, path, 0, "deepexr_read: NULL output");
    memset(out, 0, sizeof *out);
    if (!path) return err_set(e, LDIR_EUSAGE, NULL, 0, "deepexr_read: NULL path");
    if (!fs_exists(path)) return err_set(e, LDIR_EMISSING, path, 0, "no such file");
    deepexr_msg msg = {{0}};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = deepexr_on_error;
    deepexr_cur = &msg;
    exr_context_t ctx = NULL;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int started = 0;
    deepexr_image d = {0};
    int rc = 0;
    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "not a readable EXR: %s", deepexr_why(&msg, rv));
        goto done;
    }
    deepexr_ch ch[DEEPEXR_NCH];
    size_t sb = 0, total = 0;
    int y0 = 0, zipped = 0;
    if ((rc = deepexr_header(ctx, path, &d, ch, &sb, &y0, &zipped, e))) goto done;
    size_t npx = (size_t)d.w * (size_t)d.h; /* the data window was bounded: no overflow */
    d.count = ldir_calloc(npx, sizeof *d.count);
    d.off = ldir_calloc(npx + 1, sizeof *d.off);
    if (!d.count || !d.off) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory for %dx%d sample counts", d.w, d.h);
        goto done;
    }
    if ((rc = deepexr_read_counts(ctx, path, &d, y0, zipped, sb, &msg, &dec, &started, &total, e)))
        goto done;
    size_t n3, n1;
    if (alloc_size3(total ? total : 1, 3, sizeof(float), &n3) ||
        alloc_size3(total ? total : 1, 1, sizeof(float), &n1)) {
        rc = err_set(e, LDIR_ERANGE, path, 0, "%zu samples are too many", total);
        goto done;
    }
    d.n = total;
    d.rgb = ldir_malloc(n3);
    d.a = ldir_malloc(n1);
    d.z = ldir_malloc(n1);
    if (!d.rgb || !d.a || !d.z) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory for %zu deep samples", total);
        goto done;
    }
    for (size_t p = 0; p < npx; p++) d.off[p + 1] = d.off[p] + d.count[p];
    if ((rc = deepexr_read_samples(ctx, path, &d, y0, zipped, sb, ch, &msg, &dec, &started, e))) goto done;
    deepexr_read_cam(ctx, &d);
    *out = d;
    memset(&d, 0, sizeof d);
done:
    if (started) exr_decoding_destroy(ctx, &dec);
    if (ctx) exr_finish(&ctx);
    deepexr_cur = NULL;
    deepexr_free(&d);
    return rc;
}
