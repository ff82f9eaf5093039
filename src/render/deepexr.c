/* deepexr.c: LDIs as deep scanline OpenEXR files through OpenEXR's C API (OpenEXRCore), and the
 * validating reader (deepexr.h). Chunks are written and read raw (compression NONE): one scanline
 * per chunk, the chunk = a cumulative sample count table (int32 per pixel) + the sample data, channel
 * by channel in the file's (alphabetical) channel order, each channel's samples pixel by pixel.
 * Everything on disk is little-endian; the byte helpers below make that explicit. */
#include "render/deepexr.h"

#include <math.h>
#include <openexr.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/fsutil.h"

#define DEEPEXR_NCH 5            /* R G B A Z */
#define DEEPEXR_PART "ldi"       /* the one part's name (deep files need one) */
#define DEEPEXR_ATTR_W2C "ldirWorldToCamera" /* m44d, ldir's w2c row-major (x right, y down, z fwd) */
#define DEEPEXR_ATTR_K "ldirCamera"          /* string "fx fy cx cy" */

/* Channel order of the data in a chunk: OpenEXR sorts channels by name. */
static const char *const deepexr_write_names[DEEPEXR_NCH] = {"A", "B", "G", "R", "Z"};

/* The error callback keeps OpenEXR's own message (it would print to stderr otherwise). */
typedef struct deepexr_msg {
    char text[512];
} deepexr_msg;

static void deepexr_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    void *ud = NULL;
    if (exr_get_user_data(ctxt, &ud) != EXR_ERR_SUCCESS || !ud) return;
    deepexr_msg *m = ud;
    if (m->text[0]) return; /* the first message is the cause */
    snprintf(m->text, sizeof m->text, "%s", msg ? msg : exr_get_default_error_message(code));
}

static const char *deepexr_why(const deepexr_msg *m, exr_result_t rv)
{
    return m->text[0] ? m->text : exr_get_default_error_message(rv);
}

static void deepexr_put_u32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16);
    p[3] = (unsigned char)(v >> 24);
}

static uint32_t deepexr_get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void deepexr_put_f32(unsigned char *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    deepexr_put_u32(p, v);
}

static float deepexr_get_f32(const unsigned char *p)
{
    uint32_t v = deepexr_get_u32(p);
    float f;
    memcpy(&f, &v, sizeof f);
    return f;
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

/* One scanline's chunk of L: the count table into tab (4 w bytes) and the samples into buf. */
static size_t deepexr_pack_line(const ldi *L, int y, unsigned char *tab, unsigned char *buf)
{
    size_t p0 = (size_t)y * (size_t)L->w;
    uint32_t k0 = L->off[p0], k1 = L->off[p0 + (size_t)L->w], ns = k1 - k0;
    for (int x = 0; x < L->w; x++) deepexr_put_u32(tab + 4 * (size_t)x, L->off[p0 + (size_t)x + 1] - k0);
    for (uint32_t s = 0; s < ns; s++) {
        uint32_t k = k0 + s;
        /* A B G R Z, each channel's samples contiguous */
        deepexr_put_f32(buf + 4 * ((size_t)0 * ns + s), 1.0f);
        deepexr_put_f32(buf + 4 * ((size_t)1 * ns + s), L->rgb[3 * (size_t)k + 2]);
        deepexr_put_f32(buf + 4 * ((size_t)2 * ns + s), L->rgb[3 * (size_t)k + 1]);
        deepexr_put_f32(buf + 4 * ((size_t)3 * ns + s), L->rgb[3 * (size_t)k]);
        deepexr_put_f32(buf + 4 * ((size_t)4 * ns + s), L->depth[k]);
    }
    return (size_t)ns * DEEPEXR_NCH * 4;
}

int deepexr_write_ldi(const char *path, const ldi *L, ldir_err *e)
{
    if (!path || !L || !L->off || L->w < 1 || L->h < 1)
        return err_set(e, LDIR_EUSAGE, path, 0, "deepexr_write_ldi: no LDI to write");
    if (L->w > CAM_MAX_RES || L->h > CAM_MAX_RES || L->n > DEEPEXR_MAX_SAMPLES)
        return err_set(e, LDIR_ERANGE, path, 0, "LDI of %dx%d with %zu samples is too large", L->w,
                       L->h, L->n);
    /* the largest line decides the scratch size */
    size_t maxline = 0;
    for (int y = 0; y < L->h; y++) {
        size_t p0 = (size_t)y * (size_t)L->w;
        size_t ns = L->off[p0 + (size_t)L->w] - L->off[p0];
        if (ns > maxline) maxline = ns;
    }
    size_t bufn, tabn;
    if (alloc_size3(maxline ? maxline : 1, DEEPEXR_NCH, 4, &bufn) ||
        alloc_size3((size_t)L->w, 4, 1, &tabn))
        return err_set(e, LDIR_ERANGE, path, 0, "a scanline of the LDI is too large");
    unsigned char *buf = ldir_malloc(bufn), *tab = ldir_malloc(tabn);
    char tmp[2048];
    int rc = 0;
    exr_context_t ctx = NULL;
    deepexr_msg msg = {{0}};
    if (!buf || !tab) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory for a deep scanline");
        goto done;
    }
    if ((rc = fs_check_writable(path, e)) || (rc = fs_mkdirs_for(path, e)) ||
        (rc = fs_tmp_name(path, tmp, sizeof tmp, e)))
        goto done;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = deepexr_on_error;
    init.user_data = &msg;
    exr_result_t rv = exr_start_write(&ctx, tmp, EXR_WRITE_FILE_DIRECTLY, &init);
    int part = 0;
    if (rv == EXR_ERR_SUCCESS) rv = exr_add_part(ctx, DEEPEXR_PART, EXR_STORAGE_DEEP_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctx, part, L->w, L->h, EXR_COMPRESSION_NONE);
    for (int c = 0; c < DEEPEXR_NCH && rv == EXR_ERR_SUCCESS; c++)
        rv = exr_add_channel(ctx, part, deepexr_write_names[c], EXR_PIXEL_FLOAT,
                             EXR_PERCEPTUALLY_LINEAR, 1, 1);
    if (rv == EXR_ERR_SUCCESS) {
        exr_attr_m44d_t m;
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) m.m[r * 4 + c] = L->c.w2c.m[r][c];
        rv = exr_attr_set_m44d(ctx, part, DEEPEXR_ATTR_W2C, &m);
    }
    if (rv == EXR_ERR_SUCCESS) {
        char k[160];
        snprintf(k, sizeof k, "%.17g %.17g %.17g %.17g", L->c.fx, L->c.fy, L->c.cx, L->c.cy);
        rv = exr_attr_set_string(ctx, part, DEEPEXR_ATTR_K, k);
    }
    /* the standard attributes too (cam_exr_matrices): what other tools read */
    double wm[2][16];
    cam_exr_matrices(&L->c, wm[0], wm[1]);
    for (int k = 0; k < 2 && rv == EXR_ERR_SUCCESS; k++) {
        exr_attr_m44f_t m;
        for (int i = 0; i < 16; i++) m.m[i] = (float)wm[k][i];
        rv = exr_attr_set_m44f(ctx, part, k ? "worldToNDC" : "worldToCamera", &m);
    }
    if (rv == EXR_ERR_SUCCESS) rv = exr_write_header(ctx);
    for (int y = 0; y < L->h && rv == EXR_ERR_SUCCESS; y++) {
        size_t nb = deepexr_pack_line(L, y, tab, buf);
        rv = exr_write_deep_scanline_chunk(ctx, part, y, buf, nb, nb, tab, tabn);
    }
    exr_result_t fv = ctx ? exr_finish(&ctx) : EXR_ERR_SUCCESS;
    if (rv == EXR_ERR_SUCCESS) rv = fv;
    if (rv != EXR_ERR_SUCCESS) {
        unlink(tmp);
        rc = err_set(e, LDIR_EIO, path, 0, "cannot write the deep EXR: %s", deepexr_why(&msg, rv));
        goto done;
    }
    rc = fs_commit(tmp, path, e);
done:
    ldir_free(buf);
    ldir_free(tab);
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

/* Header checks: one deep scanline part, a sane data window, NONE, R G B A Z as HALF or FLOAT. */
static int deepexr_header(exr_const_context_t ctx, const char *path, deepexr_image *d,
                          deepexr_ch ch[DEEPEXR_NCH], size_t *sample_bytes, int *y0, ldir_err *e)
{
    static const char *const want[DEEPEXR_NCH] = {"R", "G", "B", "A", "Z"};
    exr_storage_t st;
    exr_compression_t comp;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *cl = NULL;
    if (exr_get_storage(ctx, 0, &st) != EXR_ERR_SUCCESS || st != EXR_STORAGE_DEEP_SCANLINE)
        return err_set(e, LDIR_EFORMAT, path, 0, "not a deep scanline EXR (part 0 is not deepscanline)");
    if (exr_get_compression(ctx, 0, &comp) != EXR_ERR_SUCCESS || comp != EXR_COMPRESSION_NONE)
        return err_set(e, LDIR_EFORMAT, path, 0,
                       "compression %d is not supported (only NONE: oiiotool --compression none)",
                       (int)comp);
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

int deepexr_read(const char *path, deepexr_image *out, ldir_err *e)
{
    if (!out) return err_set(e, LDIR_EUSAGE, path, 0, "deepexr_read: NULL output");
    memset(out, 0, sizeof *out);
    if (!path) return err_set(e, LDIR_EUSAGE, NULL, 0, "deepexr_read: NULL path");
    if (!fs_exists(path)) return err_set(e, LDIR_EMISSING, path, 0, "no such file");
    deepexr_msg msg = {{0}};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = deepexr_on_error;
    init.user_data = &msg;
    exr_context_t ctx = NULL;
    deepexr_image d = {0};
    unsigned char *tab = NULL, *buf = NULL;
    int rc = 0;
    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "not a readable EXR: %s", deepexr_why(&msg, rv));
        goto done;
    }
    deepexr_ch ch[DEEPEXR_NCH];
    size_t sb = 0;
    int y0 = 0;
    if ((rc = deepexr_header(ctx, path, &d, ch, &sb, &y0, e))) goto done;
    size_t npx = (size_t)d.w * (size_t)d.h, tabn;
    /* the data window was bounded above, so these sizes cannot overflow */
    tabn = (size_t)d.w * 4;
    d.count = ldir_calloc(npx, sizeof *d.count);
    d.off = ldir_calloc(npx + 1, sizeof *d.off);
    tab = ldir_malloc(tabn);
    if (!d.count || !d.off || !tab) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory for %dx%d sample counts", d.w, d.h);
        goto done;
    }
    /* pass 1: every line's count table, validated, before any sample memory */
    size_t total = 0, maxline = 0;
    for (int y = 0; y < d.h; y++) {
        exr_chunk_info_t ci;
        rv = exr_read_scanline_chunk_info(ctx, 0, y0 + y, &ci);
        if (rv == EXR_ERR_SUCCESS && ci.sample_count_table_size != tabn) rv = EXR_ERR_CORRUPT_CHUNK;
        if (rv == EXR_ERR_SUCCESS) rv = exr_read_deep_chunk(ctx, 0, &ci, NULL, tab);
        if (rv != EXR_ERR_SUCCESS) {
            rc = err_set(e, LDIR_EFORMAT, path, 0, "scanline %d: bad chunk: %s", y,
                         deepexr_why(&msg, rv));
            goto done;
        }
        uint32_t prev = 0;
        for (int x = 0; x < d.w; x++) {
            uint32_t cum = deepexr_get_u32(tab + 4 * (size_t)x);
            if (cum < prev || cum > DEEPEXR_MAX_SAMPLES) {
                rc = err_set(e, LDIR_EFORMAT, path, 0,
                             "scanline %d: sample count table is corrupt at pixel %d", y, x);
                goto done;
            }
            d.count[(size_t)y * (size_t)d.w + (size_t)x] = cum - prev;
            prev = cum;
        }
        if (total + prev > DEEPEXR_MAX_SAMPLES) {
            rc = err_set(e, LDIR_ERANGE, path, 0, "more than %zu samples", (size_t)DEEPEXR_MAX_SAMPLES);
            goto done;
        }
        if (ci.packed_size != (uint64_t)prev * sb || ci.unpacked_size != ci.packed_size) {
            rc = err_set(e, LDIR_EFORMAT, path, 0,
                         "scanline %d: %llu data bytes for %u samples of %zu bytes", y,
                         (unsigned long long)ci.packed_size, prev, sb);
            goto done;
        }
        total += prev;
        if (prev > maxline) maxline = prev;
    }
    size_t n3, n1, bufn;
    if (alloc_size3(total ? total : 1, 3, sizeof(float), &n3) ||
        alloc_size3(total ? total : 1, 1, sizeof(float), &n1) ||
        alloc_size3(maxline ? maxline : 1, sb, 1, &bufn)) {
        rc = err_set(e, LDIR_ERANGE, path, 0, "%zu samples are too many", total);
        goto done;
    }
    d.n = total;
    d.rgb = ldir_malloc(n3);
    d.a = ldir_malloc(n1);
    d.z = ldir_malloc(n1);
    buf = ldir_malloc(bufn);
    if (!d.rgb || !d.a || !d.z || !buf) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory for %zu deep samples", total);
        goto done;
    }
    for (size_t p = 0; p < npx; p++) d.off[p + 1] = d.off[p] + d.count[p];
    /* pass 2: the samples; a count table that changed since pass 1 is corruption too */
    for (int y = 0; y < d.h; y++) {
        exr_chunk_info_t ci;
        size_t p0 = (size_t)y * (size_t)d.w;
        uint32_t k0 = d.off[p0], ns = d.off[p0 + (size_t)d.w] - k0;
        rv = exr_read_scanline_chunk_info(ctx, 0, y0 + y, &ci);
        if (rv == EXR_ERR_SUCCESS && ci.packed_size != (uint64_t)ns * sb) rv = EXR_ERR_CORRUPT_CHUNK;
        if (rv == EXR_ERR_SUCCESS && ns) rv = exr_read_deep_chunk(ctx, 0, &ci, buf, NULL);
        if (rv != EXR_ERR_SUCCESS) {
            rc = err_set(e, LDIR_EFORMAT, path, 0, "scanline %d: cannot read samples: %s", y,
                         deepexr_why(&msg, rv));
            goto done;
        }
        float *dst[DEEPEXR_NCH] = {d.rgb, d.rgb, d.rgb, d.a, d.z};
        const size_t stride[DEEPEXR_NCH] = {3, 3, 3, 1, 1}, first[DEEPEXR_NCH] = {0, 1, 2, 0, 0};
        for (int c = 0; c < DEEPEXR_NCH; c++) {
            /* a channel's block starts after the blocks of the channels before it */
            const unsigned char *src = buf + ch[c].order * ns;
            for (uint32_t s = 0; s < ns; s++) {
                float v = ch[c].half ? deepexr_get_f16(src + 2 * (size_t)s) : deepexr_get_f32(src + 4 * (size_t)s);
                dst[c][stride[c] * (k0 + s) + first[c]] = v;
            }
        }
    }
    deepexr_read_cam(ctx, &d);
    *out = d;
    memset(&d, 0, sizeof d);
done:
    if (ctx) exr_finish(&ctx);
    ldir_free(tab);
    ldir_free(buf);
    deepexr_free(&d);
    return rc;
}
