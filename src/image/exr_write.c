/* exr_write.c: the OpenEXRCore writer of exr_core.h. The file is encoded in memory and written
 * with fs_write_atomic (temporary name, every write checked, rename), as oiio.cpp does, so a full
 * disk is LDIR_EIO and no file appears under the final name. */
#include "image/exr_core.h"

#include <stdint.h>
#include <string.h>
#include <time.h>

#include <openexr.h>

#include "core/alloc.h"
#include "core/fsutil.h"

/* OpenEXR's C++ library's default zlib level (ImfHeader.cpp), which OpenImageIO writes with: the
 * same compressed bytes, and a faster write than zlib's default of 6. */
#define EXRC_ZIP_LEVEL 4

typedef struct exrc_out {
    unsigned char *buf;
    size_t len, cap;
    int nomem;
} exrc_out;


/* OpenEXRCore writes the header, the chunks, then the chunk table back at its offset. */
static int64_t out_write(exr_const_context_t ctxt, void *ud, const void *data, uint64_t sz, uint64_t off,
                         exr_stream_error_func_ptr_t error_cb)
{
    exrc_out *o = ud;
    if (off > LDIR_ALLOC_MAX || sz > LDIR_ALLOC_MAX - off) {
        error_cb(ctxt, EXR_ERR_WRITE_IO, "image too large");
        return -1;
    }
    size_t end = (size_t)(off + sz);
    if (end > o->cap) {
        size_t cap = o->cap ? o->cap : 65536;
        while (cap < end) cap = cap > LDIR_ALLOC_MAX / 2 ? end : cap * 2;
        unsigned char *p = ldir_realloc(o->buf, cap);
        if (!p) {
            o->nomem = 1;
            error_cb(ctxt, EXR_ERR_OUT_OF_MEMORY, "out of memory");
            return -1;
        }
        o->buf = p;
        o->cap = cap;
    }
    if (off > o->len) memset(o->buf + o->len, 0, (size_t)off - o->len);
    memcpy(o->buf + off, data, (size_t)sz);
    if (end > o->len) o->len = end;
    return (int64_t)sz;
}

/* OpenEXRCore allocates through ldir_malloc; a failed allocation is recorded (per thread) since
 * the library does not always report it as such. */
static _Thread_local int core_oom;

static void *core_alloc(size_t n)
{
    void *p = ldir_malloc(n);
    if (!p) core_oom = 1;
    return p;
}
static void core_free(void *p) { ldir_free(p); }

static int is_colour(const char *name)
{
    return !strcmp(name, "R") || !strcmp(name, "G") || !strcmp(name, "B") || !strcmp(name, "A");
}

/* The header: channels, the required attributes, capDate (OpenImageIO's DateTime) and the
 * camera matrices. */
static exr_result_t out_header(exr_context_t ctxt, const img *im, const img_write_opts *o)
{
    int part = 0;
    const int comp = o ? o->compression : 0;
    exr_result_t rv = exr_add_part(ctxt, NULL, EXR_STORAGE_SCANLINE, &part);
    if (!rv)
        rv = exr_initialize_required_attr_simple(ctxt, part, im->w, im->h,
                                                 comp == 1   ? EXR_COMPRESSION_NONE
                                                 : comp == 2 ? EXR_COMPRESSION_PIZ
                                                             : EXR_COMPRESSION_ZIP);
    for (int c = 0; !rv && c < im->nch; c++) {
        exr_pixel_type_t t = o && o->half_color && is_colour(im->ch[c]) ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
        int r = exr_add_channel(ctxt, part, im->ch[c], t, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
        if (r) rv = (exr_result_t)r;
    }
    char date[32];
    time_t now = time(NULL);
    struct tm tm;
    if (!rv && localtime_r(&now, &tm) && strftime(date, sizeof date, "%Y:%m:%d %H:%M:%S", &tm))
        rv = exr_attr_set_string(ctxt, part, "capDate", date);
    for (int k = 0; !rv && o && k < 2; k++) {
        const double *src = k ? o->world_to_ndc : o->world_to_camera;
        if (!src) continue;
        exr_attr_m44f_t m;
        for (int i = 0; i < 16; i++) m.m[i] = (float)src[i];
        rv = exr_attr_set_m44f(ctxt, part, k ? "worldToNDC" : "worldToCamera", &m);
    }
    return rv ? rv : exr_write_header(ctxt);
}

/* Every chunk of scanlines, each channel taken from the interleaved floats (half where the file
 * says so: OpenEXRCore rounds to nearest even, as Imath's half does). */
static exr_result_t out_pixels(exr_context_t ctxt, const img *im)
{
    int32_t lines = 0;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines);
    if (!rv && lines < 1) rv = EXR_ERR_INVALID_ATTR;
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    int ready = 0;
    const size_t nch = (size_t)im->nch;
    for (int y = 0; !rv && y < im->h; y += lines) {
        exr_chunk_info_t ci;
        if ((rv = exr_write_scanline_chunk_info(ctxt, 0, y, &ci))) break;
        rv = ready ? exr_encoding_update(ctxt, 0, &ci, &enc) : exr_encoding_initialize(ctxt, 0, &ci, &enc);
        for (int c = 0; !rv && c < enc.channel_count; c++) {
            exr_coding_channel_info_t *ch = &enc.channels[c];
            int src = img_channel(im, ch->channel_name);
            if (src < 0) {
                rv = EXR_ERR_INVALID_ARGUMENT;
                break;
            }
            ch->encode_from_ptr = (const uint8_t *)(im->px + (size_t)y * (size_t)im->w * nch + (size_t)src);
            ch->user_pixel_stride = (int32_t)(nch * sizeof(float));
            ch->user_line_stride = (int32_t)((size_t)im->w * nch * sizeof(float));
            ch->user_data_type = EXR_PIXEL_FLOAT;
            ch->user_bytes_per_element = (int16_t)sizeof(float);
        }
        if (!rv && !ready) rv = exr_encoding_choose_default_routines(ctxt, 0, &enc);
        ready = 1;
        if (!rv) rv = exr_encoding_run(ctxt, 0, &enc);
    }
    if (ready) exr_encoding_destroy(ctxt, &enc);
    return rv;
}

/* Channel names the file can hold: non-empty and distinct (EXR's channel list is a set). */
static int check_names(const char *path, const img *im, ldir_err *e)
{
    for (int c = 0; c < im->nch; c++) {
        if (!im->ch[c][0]) return err_set(e, LDIR_EUSAGE, path, 0, "channel %d has no name", c);
        for (int d = 0; d < c; d++)
            if (!strcmp(im->ch[c], im->ch[d]))
                return err_set(e, LDIR_EUSAGE, path, 0, "channel name %s appears twice", im->ch[c]);
    }
    return 0;
}

int exrc_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e)
{
    if (im->w < 1 || im->h < 1 || im->nch < 1 || im->nch > IMG_MAX_CH || !im->px)
        return err_set(e, LDIR_EUSAGE, path, 0, "bad image size %dx%dx%d", im->w, im->h, im->nch);
    int rc = check_names(path, im, e);
    if (rc || (rc = fs_check_writable(path, e))) return rc;
    if (fs_mkdirs_for(path, e)) return e ? e->code : LDIR_EIO;
    exrc_out o = {0};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exrc_on_error;
    init.alloc_fn = core_alloc;
    init.free_fn = core_free;
    init.user_data = &o;
    init.write_fn = out_write;
    init.zip_level = EXRC_ZIP_LEVEL;
    exr_context_t ctxt = NULL;
    core_oom = 0;
    exrc_why()[0] = 0;
    exr_result_t rv = exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (!rv) rv = out_header(ctxt, im, opts);
    if (!rv) rv = out_pixels(ctxt, im);
    if (ctxt) {
        exr_result_t fin = exr_finish(&ctxt); /* writes the chunk table */
        if (!rv) rv = fin;
    }
    if (rv == EXR_ERR_OUT_OF_MEMORY || o.nomem || core_oom)
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory encoding the image");
    else if (rv)
        rc = err_set(e, LDIR_EIO, path, 0, "cannot encode openexr: %s", exrc_why()[0] ? exrc_why() : exr_get_default_error_message(rv));
    else
        rc = fs_write_atomic(path, o.buf, o.len, e);
    ldir_free(o.buf);
    return rc;
}
