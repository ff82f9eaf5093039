/* exr_read.c: the OpenEXRCore reader of exr_core.h: the header walk, OpenImageIO's channel
 * order, and the pixels of single-part flat scanline or one-level tiled files. */
#include "image/exr_core.h"

#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openexr.h>

#include "core/alloc.h"
#include "core/fsutil.h"

/* OpenEXR 3.1 allocated an attribute's declared size before checking it against the file (a
 * 15-byte file made it ask for 1.9 GB: tests/fuzz/regress/exr/), and sizes its line buffers from
 * the data window when it opens a file (an 840-byte file claiming a 1048584 x 4 window of 11
 * channels: tests/fuzz/regress/exr/). So the header is walked here first. */
#define EXR_MAX_ATTRS 4096 /* far more than any real header carries */
#define EXR_MAX_NAME 256   /* long-name files allow 255 characters */

static int32_t exr_i32(const unsigned char *b)
{
    return (int32_t)((uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24));
}

static int exr_is_magic(const unsigned char *b)
{
    return b[0] == 0x76 && b[1] == 0x2f && b[2] == 0x31 && b[3] == 0x01;
}

/* One NUL-terminated header string into out (printable in messages); 1 = the empty string. */
static int walk_string(const char *path, FILE *f, char *out, ldir_err *e)
{
    int n = 0, c;
    while ((c = fgetc(f)) > 0 && n < EXR_MAX_NAME) out[n++] = (c >= 32 && c < 127) ? (char)c : '?';
    if (c < 0 || n >= EXR_MAX_NAME) return -err_set(e, LDIR_EFORMAT, path, 0, "truncated or malformed EXR header");
    out[n] = 0;
    return n == 0;
}

static int walk_window(const char *path, FILE *f, size_t max_pixels, ldir_err *e)
{
    unsigned char b[16];
    if (fread(b, 1, 16, f) != 16) return err_set(e, LDIR_EFORMAT, path, 0, "truncated EXR header");
    const int64_t w = (int64_t)exr_i32(b + 8) - exr_i32(b) + 1;
    const int64_t h = (int64_t)exr_i32(b + 12) - exr_i32(b + 4) + 1;
    /* an empty or inverted window is the reader's to refuse */
    if (w > 0 && h > 0 && (w > EXRC_MAX_SIDE || h > EXRC_MAX_SIDE || (max_pixels && (uint64_t)(w * h) > max_pixels)))
        return err_set(e, LDIR_ERANGE, path, 0, "%lldx%lld image is larger than allowed", (long long)w, (long long)h);
    return 0;
}

int exr_header_sane(const char *path, FILE *f, size_t max_pixels, ldir_err *e)
{
    unsigned char hdr[8];
    long size = -1;
    if (fseek(f, 0, SEEK_END) == 0) size = ftell(f);
    rewind(f);
    if (size < 8 || fread(hdr, 1, 8, f) != 8 || !exr_is_magic(hdr)) return 0; /* not EXR: the reader decides */
    const int multipart = (hdr[5] & 0x10) != 0;                                /* version flags bit 12 */
    for (int nattr = 0;;) {
        char name[EXR_MAX_NAME + 1], type[EXR_MAX_NAME + 1];
        int rc = walk_string(path, f, name, e);
        if (rc < 0) return -rc;
        if (rc == 1) {
            /* end of one header; a multi-part file ends its header list with a second empty name */
            if (!multipart) return 0;
            int c = fgetc(f);
            if (c <= 0) return 0;
            ungetc(c, f);
            continue;
        }
        if ((rc = walk_string(path, f, type, e)) < 0) return -rc;
        unsigned char sz[4];
        if (fread(sz, 1, 4, f) != 4) return err_set(e, LDIR_EFORMAT, path, 0, "truncated EXR header");
        const int32_t asize = exr_i32(sz);
        const long left = size - ftell(f);
        if (asize < 0 || (long)asize > left)
            return err_set(e, LDIR_EFORMAT, path, 0, "EXR attribute '%s' claims %u bytes, more than the file holds",
                           name, (unsigned)asize);
        if (++nattr > EXR_MAX_ATTRS) return err_set(e, LDIR_EFORMAT, path, 0, "malformed EXR header");
        if (asize == 16 && strcmp(name, "dataWindow") == 0 && strcmp(type, "box2i") == 0) {
            if ((rc = walk_window(path, f, max_pixels, e))) return rc;
        } else if (fseek(f, (long)asize, SEEK_CUR) != 0) {
            return err_set(e, LDIR_EFORMAT, path, 0, "malformed EXR header");
        }
    }
}

/* ---- OpenImageIO's channel order ------------------------------------------------------------ */

typedef struct chan_key {
    const char *layer; /* the name up to and including its last '.', length nlayer */
    size_t nlayer;
    const char *suffix;
    int special, index;
} chan_key;

static int special_index(const char *suffix, int xyz)
{
    static const char *const plain[] = {"R", "Red", "G", "Green", "B", "Blue", "Y", "real", "imag", "A",
                                        "Alpha", "AR", "RA", "AG", "GA", "AB", "BA", "Z", "Depth", "Zback", NULL};
    static const char *const pos[] = {"R", "Red", "G", "Green", "B", "Blue", "X", "Y", "Z", "real", "imag",
                                      "A", "Alpha", "AR", "RA", "AG", "GA", "AB", "BA", "Depth", "Zback", NULL};
    const char *const *list = xyz ? pos : plain;
    for (int i = 0; list[i]; i++)
        if (strcasecmp(suffix, list[i]) == 0) return i;
    return 10000;
}

/* byte-wise, shorter first on a common prefix (std::string_view's operator<) */
static int bytes_cmp(const char *a, size_t na, const char *b, size_t nb)
{
    int c = memcmp(a, b, na < nb ? na : nb);
    return c ? c : (na > nb) - (na < nb);
}

static int chan_key_cmp(const void *pa, const void *pb)
{
    const chan_key *a = pa, *b = pb;
    int c = bytes_cmp(a->layer, a->nlayer, b->layer, b->nlayer);
    if (c) return c;
    if (a->special != b->special) return a->special < b->special ? -1 : 1;
    return bytes_cmp(a->suffix, strlen(a->suffix), b->suffix, strlen(b->suffix));
}

static int same_layer(const chan_key *a, const chan_key *b)
{
    return a->nlayer == b->nlayer && memcmp(a->layer, b->layer, a->nlayer) == 0;
}

static int layer_has(const chan_key *k, int n, const chan_key *of, const char *suffix)
{
    for (int i = 0; i < n; i++)
        if (same_layer(&k[i], of) && strcasecmp(k[i].suffix, suffix) == 0) return 1;
    return 0;
}

void exrc_channel_order(const char *const *names, int n, int *order)
{
    chan_key k[IMG_MAX_CH];
    if (n > IMG_MAX_CH) n = IMG_MAX_CH;
    for (int i = 0; i < n; i++) {
        const char *dot = strrchr(names[i], '.');
        k[i] = (chan_key){.layer = names[i], .nlayer = dot ? (size_t)(dot + 1 - names[i]) : 0,
                          .suffix = dot ? dot + 1 : names[i], .index = i};
    }
    for (int i = 0; i < n; i++) {
        int xyz = layer_has(k, n, &k[i], "X") && (layer_has(k, n, &k[i], "Y") || layer_has(k, n, &k[i], "Z"));
        k[i].special = special_index(k[i].suffix, xyz);
    }
    qsort(k, (size_t)n, sizeof k[0], chan_key_cmp);
    for (int i = 0; i < n; i++) order[i] = k[i].index;
}

/* ---- the reader ------------------------------------------------------------------------------ */

typedef struct exrc_in {
    const char *path;
    FILE *f;
    int64_t size;
    exr_context_t ctxt;
    int order[IMG_MAX_CH]; /* file channel of each presented channel */
    int w, h, nch, x0, y0;
} exrc_in;

static _Thread_local char core_why[EXRC_WHY_BYTES];

char *exrc_why(void)
{
    return core_why;
}

void exrc_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    (void)code;
    snprintf(core_why, sizeof core_why, "%s", msg ? msg : "");
}

static int64_t in_read(exr_const_context_t ctxt, void *ud, void *buf, uint64_t sz, uint64_t off,
                       exr_stream_error_func_ptr_t error_cb)
{
    exrc_in *in = ud;
    if (off > (uint64_t)INT64_MAX || sz > (uint64_t)SSIZE_MAX) {
        error_cb(ctxt, EXR_ERR_READ_IO, "read beyond the file");
        return -1;
    }
    ssize_t got = pread(fileno(in->f), buf, (size_t)sz, (off_t)off);
    if (got < 0) error_cb(ctxt, EXR_ERR_READ_IO, "%s", strerror(errno));
    return got;
}

static int64_t in_size(exr_const_context_t ctxt, void *ud)
{
    (void)ctxt;
    return ((exrc_in *)ud)->size;
}

/* OpenEXRCore allocates through ldir_malloc (fault injection reaches it). It does not always say
 * that an allocation failed (a header attribute it could not allocate is reported as missing), so
 * a failure is recorded here, per thread, and wins over whatever the library reports. */
static _Thread_local int core_oom;

static void *core_alloc(size_t n)
{
    void *p = ldir_malloc(n);
    if (!p) core_oom = 1;
    return p;
}
static void core_free(void *p) { ldir_free(p); }

/* An OpenEXRCore failure as an ldir error: running out of memory is LDIR_ENOMEM, the rest a bad file. */
static int in_fail(exrc_in *in, exr_result_t rv, const char *what, ldir_err *e)
{
    if (rv == EXR_ERR_OUT_OF_MEMORY || core_oom)
        return err_set(e, LDIR_ENOMEM, in->path, 0, "out of memory reading the image");
    return err_set(e, LDIR_EFORMAT, in->path, 0, "%s: %s", what, core_why[0] ? core_why : exr_get_default_error_message(rv));
}

static void in_close(exrc_in *in)
{
    if (in->ctxt) exr_finish(&in->ctxt);
    if (in->f) fclose(in->f);
    in->ctxt = NULL;
    in->f = NULL;
}

/* The luminance-chroma layout (Y, RY, BY[, A]) OpenImageIO converts to RGB itself. */
static int is_luma_chroma(const exr_attr_chlist_t *cl)
{
    if (cl->num_channels < 3 || cl->num_channels > 4) return 0;
    int found = 0;
    for (int i = 0; i < cl->num_channels; i++) {
        const char *dot = strrchr(cl->entries[i].name.str, '.');
        const char *s = dot ? dot + 1 : cl->entries[i].name.str;
        found += strcasecmp(s, "Y") == 0 || strcasecmp(s, "RY") == 0 || strcasecmp(s, "BY") == 0;
    }
    return found >= 3;
}

/* The header checks: 0 when the file is one this reader handles, EXRC_OTHER, or an error. */
static int in_check(exrc_in *in, size_t max_pixels, ldir_err *e)
{
    int parts = 0;
    exr_storage_t st;
    exr_result_t rv = exr_get_count(in->ctxt, &parts);
    if (rv == EXR_ERR_SUCCESS && parts != 1) return EXRC_OTHER;
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_storage(in->ctxt, 0, &st);
    if (rv) return in_fail(in, rv, "cannot read as openexr", e);
    if (st != EXR_STORAGE_SCANLINE && st != EXR_STORAGE_TILED) return EXRC_OTHER;
    if (st == EXR_STORAGE_TILED) {
        int32_t lx = 0, ly = 0;
        if ((rv = exr_get_tile_levels(in->ctxt, 0, &lx, &ly))) return in_fail(in, rv, "cannot read as openexr", e);
        if (lx != 1 || ly != 1) return EXRC_OTHER;
    }
    const exr_attr_chlist_t *cl = NULL;
    exr_attr_box2i_t dw;
    if ((rv = exr_get_channels(in->ctxt, 0, &cl)) || (rv = exr_get_data_window(in->ctxt, 0, &dw)))
        return in_fail(in, rv, "cannot read as openexr", e);
    if (cl->num_channels < 1 || cl->num_channels > IMG_MAX_CH)
        return err_set(e, LDIR_EFORMAT, in->path, 0, "%d channels (at most %d)", cl->num_channels, IMG_MAX_CH);
    const char *names[IMG_MAX_CH];
    for (int i = 0; i < cl->num_channels; i++) {
        const exr_attr_chlist_entry_t *c = &cl->entries[i];
        if (c->pixel_type != EXR_PIXEL_HALF && c->pixel_type != EXR_PIXEL_FLOAT) return EXRC_OTHER;
        if (c->x_sampling != 1 || c->y_sampling != 1) return EXRC_OTHER;
        if (!c->name.str || c->name.length < 1 || c->name.length >= IMG_CHNAME) return EXRC_OTHER;
        names[i] = c->name.str;
    }
    if (is_luma_chroma(cl)) return EXRC_OTHER;
    const int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w < 1 || h < 1) return err_set(e, LDIR_EFORMAT, in->path, 0, "bad image size %lldx%lld", (long long)w, (long long)h);
    if (w > EXRC_MAX_SIDE || h > EXRC_MAX_SIDE || (max_pixels && (uint64_t)(w * h) > max_pixels))
        return err_set(e, LDIR_ERANGE, in->path, 0, "%lldx%lld image is larger than allowed", (long long)w, (long long)h);
    in->w = (int)w;
    in->h = (int)h;
    in->x0 = dw.min.x;
    in->y0 = dw.min.y;
    in->nch = cl->num_channels;
    exrc_channel_order(names, in->nch, in->order);
    return 0;
}

/* Open path and check its header: 0 (in open: in_close it), EXRC_OTHER or an error (closed). */
static int in_open(exrc_in *in, const char *path, size_t max_pixels, ldir_err *e)
{
    memset(in, 0, sizeof *in);
    in->path = path;
    int rc = fs_fopen_regular(path, &in->f, e);
    if (rc) return rc;
    unsigned char magic[4];
    struct stat sb;
    if (fstat(fileno(in->f), &sb) != 0) {
        rc = err_set(e, LDIR_EIO, path, 0, "cannot stat: %s", strerror(errno));
    } else if (fread(magic, 1, 4, in->f) != 4 || !exr_is_magic(magic)) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "cannot read as openexr: not an OpenEXR file");
    } else {
        in->size = (int64_t)sb.st_size;
        rc = exr_header_sane(path, in->f, max_pixels, e);
    }
    if (!rc) {
        exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
        init.error_handler_fn = exrc_on_error;
        init.alloc_fn = core_alloc;
        init.free_fn = core_free;
        init.user_data = in;
        init.read_fn = in_read;
        init.size_fn = in_size;
        init.max_image_width = init.max_image_height = EXRC_MAX_SIDE;
        core_oom = 0;
        core_why[0] = 0;
        exr_result_t rv = exr_start_read(&in->ctxt, path, &init);
        rc = rv ? in_fail(in, rv, "cannot read as openexr", e) : in_check(in, max_pixels, e);
        if (core_oom && rc != LDIR_ENOMEM) rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory reading the image");
    }
    if (rc) in_close(in);
    return rc;
}

static void in_header(const exrc_in *in, img *out)
{
    const exr_attr_chlist_t *cl = NULL;
    exr_get_channels(in->ctxt, 0, &cl);
    out->w = in->w;
    out->h = in->h;
    out->nch = in->nch;
    for (int k = 0; k < in->nch; k++) snprintf(out->ch[k], IMG_CHNAME, "%s", cl->entries[in->order[k]].name.str);
}

/* A chunk's block, from (x, y) in the data window, must lie inside it: the decoder writes
 * ci->width x ci->height pixels there. */
static int chunk_inside(const exrc_in *in, const exr_chunk_info_t *ci, int64_t x, int64_t y)
{
    return x >= 0 && y >= 0 && ci->width >= 0 && ci->height >= 0 && x + ci->width <= in->w && y + ci->height <= in->h;
}

/* Decode one chunk (a block of scanlines or a tile) into px from (x, y) of the data window,
 * every channel as float. */
static exr_result_t in_chunk(exrc_in *in, exr_decode_pipeline_t *dec, int *ready, const exr_chunk_info_t *ci,
                             int64_t x, int64_t y, float *px)
{
    if (!chunk_inside(in, ci, x, y)) {
        snprintf(core_why, sizeof core_why, "chunk %d lies outside the data window", ci->idx);
        return EXR_ERR_CORRUPT_CHUNK;
    }
    exr_result_t rv = *ready ? exr_decoding_update(in->ctxt, 0, ci, dec) : exr_decoding_initialize(in->ctxt, 0, ci, dec);
    if (rv) return rv;
    int pos[IMG_MAX_CH];
    for (int k = 0; k < in->nch; k++) pos[in->order[k]] = k;
    const size_t nch = (size_t)in->nch;
    float *at = px + ((size_t)y * (size_t)in->w + (size_t)x) * nch;
    for (int c = 0; c < dec->channel_count && c < in->nch; c++) {
        exr_coding_channel_info_t *ch = &dec->channels[c];
        ch->decode_to_ptr = (uint8_t *)(at + pos[c]);
        ch->user_pixel_stride = (int32_t)(nch * sizeof(float));
        ch->user_line_stride = (int32_t)((size_t)in->w * nch * sizeof(float));
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = (int16_t)sizeof(float);
    }
    if (!*ready && (rv = exr_decoding_choose_default_routines(in->ctxt, 0, dec))) return rv;
    *ready = 1;
    return exr_decoding_run(in->ctxt, 0, dec);
}

/* Every chunk of a scanline part, in order of y. */
static exr_result_t in_scanlines(exrc_in *in, exr_decode_pipeline_t *dec, int *ready, float *px)
{
    int32_t lines = 0;
    exr_result_t rv = exr_get_scanlines_per_chunk(in->ctxt, 0, &lines);
    if (!rv && lines < 1) rv = EXR_ERR_INVALID_ATTR;
    exr_chunk_info_t ci;
    for (int64_t y = in->y0; !rv && y < (int64_t)in->y0 + in->h; y += lines)
        if (!(rv = exr_read_scanline_chunk_info(in->ctxt, 0, (int)y, &ci)))
            rv = in_chunk(in, dec, ready, &ci, (int64_t)ci.start_x - in->x0, (int64_t)ci.start_y - in->y0, px);
    return rv;
}

/* Every tile of a one-level tiled part. */
static exr_result_t in_tiles(exrc_in *in, exr_decode_pipeline_t *dec, int *ready, float *px)
{
    uint32_t tx = 0, ty = 0;
    exr_tile_level_mode_t lm;
    exr_tile_round_mode_t rm;
    exr_result_t rv = exr_get_tile_descriptor(in->ctxt, 0, &tx, &ty, &lm, &rm);
    if (!rv && (tx < 1 || ty < 1)) rv = EXR_ERR_INVALID_ATTR;
    if (rv) return rv;
    const int64_t nx = ((int64_t)in->w + tx - 1) / tx, ny = ((int64_t)in->h + ty - 1) / ty;
    exr_chunk_info_t ci;
    for (int64_t j = 0; !rv && j < ny; j++)
        for (int64_t i = 0; !rv && i < nx; i++)
            if (!(rv = exr_read_tile_chunk_info(in->ctxt, 0, (int)i, (int)j, 0, 0, &ci)))
                rv = in_chunk(in, dec, ready, &ci, i * tx, j * ty, px); /* ci's start: the tile's index */
    return rv;
}

static int in_pixels(exrc_in *in, float *px, ldir_err *e)
{
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int ready = 0;
    exr_storage_t st = EXR_STORAGE_SCANLINE;
    exr_result_t rv = exr_get_storage(in->ctxt, 0, &st);
    if (!rv) rv = st == EXR_STORAGE_TILED ? in_tiles(in, &dec, &ready, px) : in_scanlines(in, &dec, &ready, px);
    exr_decoding_destroy(in->ctxt, &dec);
    return rv || core_oom ? in_fail(in, rv, "cannot read pixels", e) : 0;
}

int exrc_probe(const char *path, img *out, ldir_err *e)
{
    exrc_in in;
    memset(out, 0, sizeof *out);
    int rc = in_open(&in, path, 0, e);
    if (rc) return rc;
    in_header(&in, out);
    in_close(&in);
    return 0;
}

int exrc_read(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    exrc_in in;
    memset(out, 0, sizeof *out);
    if (max_pixels == 0) max_pixels = (size_t)EXRC_MAX_SIDE * EXRC_MAX_SIDE / 4;
    int rc = in_open(&in, path, max_pixels, e);
    if (rc) return rc;
    in_header(&in, out);
    size_t n;
    if (alloc_size3((size_t)in.w * (size_t)in.h, (size_t)in.nch, sizeof(float), &n)) {
        rc = err_set(e, LDIR_ERANGE, path, 0, "image too large");
    } else if (!(out->px = ldir_calloc(n, 1))) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    } else {
        rc = in_pixels(&in, out->px, e);
    }
    in_close(&in);
    if (rc) {
        img_free(out);
        memset(out, 0, sizeof *out);
    }
    return rc;
}

int exrc_read_matrix(const char *path, const char *name, double m[16], ldir_err *e)
{
    exrc_in in;
    int rc = in_open(&in, path, 0, e);
    if (rc) return rc;
    /* OpenImageIO's lookup: the name in any case; cameraTransform is its worldToCamera too */
    int32_t n = 0;
    const exr_attribute_t *hit = NULL, *alias = NULL, *a;
    exr_get_attribute_count(in.ctxt, 0, &n);
    for (int32_t i = 0; i < n && !hit; i++) {
        if (exr_get_attribute_by_index(in.ctxt, 0, EXR_ATTR_LIST_SORTED_ORDER, i, &a) || !a || !a->name) continue;
        if (strcasecmp(a->name, name) == 0) hit = a;
        else if (strcasecmp(name, "worldToCamera") == 0 && strcmp(a->name, "cameraTransform") == 0) alias = a;
    }
    if (!hit) hit = alias;
    if (hit && hit->type == EXR_ATTR_M44F) {
        for (int i = 0; i < 16; i++) m[i] = hit->m44f->m[i];
    } else if (hit && hit->type == EXR_ATTR_M44D) {
        for (int i = 0; i < 16; i++) m[i] = hit->m44d->m[i];
    } else {
        rc = err_set(e, LDIR_EMISSING, path, 0, "no 4x4 matrix %s", name);
    }
    in_close(&in);
    return rc;
}
