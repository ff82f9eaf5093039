// oiio.cpp: the one C++ file: OpenImageIO behind the C interface of image.h.
// Every exception or OIIO error becomes an ldir_err; nothing throws across the C boundary.
#include "image/image.h"

#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include <unistd.h>

extern "C" {
#include "core/alloc.h"
#include "core/fsutil.h"
}

using namespace OIIO;

static bool ends_with_ci(const char *s, const char *suf)
{
    size_t n = std::strlen(s), m = std::strlen(suf);
    return n >= m && strcasecmp(s + n - m, suf) == 0;
}

extern "C" int img_alloc(img *im, int w, int h, int nch, const char *const *names, ldir_err *e)
{
    std::memset(im, 0, sizeof *im);
    if (w < 1 || h < 1 || nch < 1 || nch > IMG_MAX_CH)
        return err_set(e, LDIR_ERANGE, NULL, 0, "bad image size %dx%dx%d", w, h, nch);
    size_t n;
    if (alloc_size3((size_t)w * (size_t)h, (size_t)nch, sizeof(float), &n))
        return err_set(e, LDIR_ERANGE, NULL, 0, "image %dx%dx%d is too large", w, h, nch);
    im->px = (float *)ldir_calloc(n, 1);
    if (!im->px) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d image", w, h);
    im->w = w;
    im->h = h;
    im->nch = nch;
    for (int c = 0; c < nch; c++)
        std::snprintf(im->ch[c], IMG_CHNAME, "%s", names ? names[c] : "");
    return 0;
}

extern "C" void img_free(img *im)
{
    ldir_free(im->px);
    im->px = nullptr;
}

extern "C" int img_channel(const img *im, const char *name)
{
    for (int c = 0; c < im->nch; c++)
        if (std::strcmp(im->ch[c], name) == 0) return c;
    return -1;
}

static int write_png(const char *tmp, const char *path, const img *im, ldir_err *e)
{
    int src[4] = {img_channel(im, "R"), img_channel(im, "G"), img_channel(im, "B"),
                  img_channel(im, "A")};
    if (src[0] < 0 || src[1] < 0 || src[2] < 0)
        return err_set(e, LDIR_EFORMAT, path, 0, "PNG needs channels R, G and B");
    int nout = src[3] >= 0 ? 4 : 3;
    size_t npx = (size_t)im->w * (size_t)im->h;
    unsigned char *buf = (unsigned char *)ldir_malloc(npx * (size_t)nout);
    if (!buf) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    for (size_t i = 0; i < npx; i++)
        for (int c = 0; c < nout; c++) {
            float v = im->px[i * (size_t)im->nch + (size_t)src[c]];
            if (!(v > 0)) v = 0; // NaN too
            if (v > 1) v = 1;
            buf[i * (size_t)nout + (size_t)c] = (unsigned char)std::lround(v * 255.0f);
        }
    ImageSpec spec(im->w, im->h, nout, TypeDesc::UINT8);
    auto out = ImageOutput::create("png");
    int rc = 0;
    if (!out || !out->open(tmp, spec) || !out->write_image(TypeDesc::UINT8, buf) || !out->close())
        rc = err_set(e, LDIR_EIO, path, 0, "cannot write PNG: %s",
                     out ? out->geterror().c_str() : OIIO::geterror().c_str());
    ldir_free(buf);
    return rc;
}

static int write_exr(const char *tmp, const char *path, const img *im, const img_write_opts *o,
                     ldir_err *e)
{
    ImageSpec spec(im->w, im->h, im->nch, TypeDesc::FLOAT);
    spec.channelnames.clear();
    for (int c = 0; c < im->nch; c++) spec.channelnames.push_back(im->ch[c]);
    spec.alpha_channel = img_channel(im, "A");
    spec.z_channel = img_channel(im, "Z");
    if (o && o->half_color) {
        spec.channelformats.assign((size_t)im->nch, TypeDesc::FLOAT);
        for (const char *n : {"R", "G", "B", "A"}) {
            int c = img_channel(im, n);
            if (c >= 0) spec.channelformats[(size_t)c] = TypeDesc::HALF;
        }
    }
    int comp = o ? o->compression : 0;
    spec.attribute("compression", comp == 1 ? "none" : comp == 2 ? "piz" : "zip");
    auto out = ImageOutput::create("openexr");
    if (!out) {
        // the plugin is built in: failing to create it means memory ran out (OIIO says nothing)
        std::string m = OIIO::geterror();
        return err_set(e, LDIR_ENOMEM, path, 0, "cannot create the OpenEXR writer: %s",
                       m.empty() ? "out of memory" : m.c_str());
    }
    if (!out->open(tmp, spec) || !out->write_image(TypeDesc::FLOAT, im->px) || !out->close())
        return err_set(e, LDIR_EIO, path, 0, "cannot write EXR: %s", out->geterror().c_str());
    return 0;
}

// OpenImageIO's messages drop errno ("File output failed"): a full disk must say so. errno is
// cleared before the write and read right after a failure, when the failing write(2) set it last.
static void disk_reason(ldir_err *e)
{
    int er = errno;
    if (!e || (er != ENOSPC && er != EDQUOT && er != EFBIG)) return;
    size_t n = std::strlen(e->msg);
    std::snprintf(e->msg + n, sizeof e->msg - n, " (%s)", std::strerror(er));
}

extern "C" int img_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e)
{
    char tmp[4096];
    if (int bad = fs_check_writable(path, e)) return bad;
    if (fs_mkdirs_for(path, e) || fs_tmp_name(path, tmp, sizeof tmp, e)) return e ? e->code : -1;
    int rc;
    errno = 0;
    try {
        if (ends_with_ci(path, ".png"))
            rc = write_png(tmp, path, im, e);
        else if (ends_with_ci(path, ".exr"))
            rc = write_exr(tmp, path, im, opts, e);
        else
            rc = err_set(e, LDIR_EUSAGE, path, 0, "unknown image format (use .exr or .png)");
    } catch (const std::exception &ex) {
        rc = err_set(e, LDIR_EIO, path, 0, "image write failed: %s", ex.what());
    }
    if (rc) {
        if (rc == LDIR_EIO) disk_reason(e);
        unlink(tmp);
        return rc;
    }
    return fs_commit(tmp, path, e);
}

// OpenEXR 3.1 allocates an attribute's declared size before checking it against the file (a
// 15-byte file made it ask for 1.9 GB: tests/fuzz/regress/exr/). Walk the header(s) ourselves
// first and refuse any attribute larger than what is left of the file.
// It also sizes its line buffers from the data window when it opens a file, before any pixel is
// read: an 840-byte file claiming a 1048584 x 4 window of 11 channels made it reserve gigabytes,
// which the sanitizers' allocator then filled on close (47 s: tests/fuzz/regress/exr/). So the
// walk also reads each dataWindow and refuses a side above EXR_MAX_SIDE (no camera of ldir is
// wider, camera.h CAM_MAX_RES) or more than max_pixels pixels (0: no such limit) before OpenEXR
// sees the file.
#define EXR_MAX_ATTRS 4096   // far more than any real header carries
#define EXR_MAX_NAME 256     // long-name files allow 255 characters
#define EXR_MAX_SIDE 16384
static int32_t exr_i32(const unsigned char *b)
{
    return (int32_t)((uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24));
}

static int exr_header_sane(const char *path, FILE *f, size_t max_pixels, ldir_err *e)
{
    int rc = 0;
    unsigned char hdr[8];
    long size = -1;
    if (std::fseek(f, 0, SEEK_END) == 0) size = std::ftell(f);
    std::rewind(f);
    if (size < 8 || std::fread(hdr, 1, 8, f) != 8) goto done; // too short to be EXR: OIIO decides
    if (!(hdr[0] == 0x76 && hdr[1] == 0x2f && hdr[2] == 0x31 && hdr[3] == 0x01)) goto done;
    {
        int multipart = (hdr[5] & 0x10) != 0; // version flags bit 12
        int nattr = 0;
        for (;;) {
            char name[EXR_MAX_NAME + 1], type[EXR_MAX_NAME + 1];
            char *fields[2] = {name, type};
            int empty_name = 0;
            for (int k = 0; k < 2; k++) {
                int n = 0, c;
                while ((c = std::fgetc(f)) > 0 && n < EXR_MAX_NAME)
                    fields[k][n++] = (c >= 32 && c < 127) ? (char)c : '?'; // printable in messages
                if (c < 0 || n >= EXR_MAX_NAME) {
                    rc = err_set(e, LDIR_EFORMAT, path, 0, "truncated or malformed EXR header");
                    goto done;
                }
                fields[k][n] = 0;
                if (k == 0 && n == 0) { empty_name = 1; break; }
            }
            if (empty_name) {
                // end of one header; a multi-part file ends its header list with a second empty name
                if (!multipart) break;
                int c = std::fgetc(f);
                if (c == 0 || c < 0) break;
                std::ungetc(c, f);
                continue;
            }
            unsigned char sz[4];
            if (std::fread(sz, 1, 4, f) != 4) {
                rc = err_set(e, LDIR_EFORMAT, path, 0, "truncated EXR header");
                goto done;
            }
            uint32_t asize = (uint32_t)sz[0] | ((uint32_t)sz[1] << 8) | ((uint32_t)sz[2] << 16) |
                             ((uint32_t)sz[3] << 24);
            long left = size - std::ftell(f);
            if ((int32_t)asize < 0 || (long)asize > left) {
                rc = err_set(e, LDIR_EFORMAT, path, 0,
                             "EXR attribute '%s' claims %u bytes, more than the file holds", name,
                             asize);
                goto done;
            }
            if (++nattr > EXR_MAX_ATTRS) {
                rc = err_set(e, LDIR_EFORMAT, path, 0, "malformed EXR header");
                goto done;
            }
            if (asize == 16 && std::strcmp(name, "dataWindow") == 0 && std::strcmp(type, "box2i") == 0) {
                unsigned char b[16];
                if (std::fread(b, 1, 16, f) != 16) {
                    rc = err_set(e, LDIR_EFORMAT, path, 0, "truncated EXR header");
                    goto done;
                }
                const int64_t w = (int64_t)exr_i32(b + 8) - exr_i32(b) + 1;
                const int64_t h = (int64_t)exr_i32(b + 12) - exr_i32(b + 4) + 1;
                // an empty or inverted window is OpenImageIO's to refuse
                if (w > 0 && h > 0 &&
                    (w > EXR_MAX_SIDE || h > EXR_MAX_SIDE || (max_pixels && (uint64_t)(w * h) > max_pixels))) {
                    rc = err_set(e, LDIR_ERANGE, path, 0, "%lldx%lld image is larger than allowed", (long long)w,
                                 (long long)h);
                    goto done;
                }
                continue;
            }
            if (std::fseek(f, (long)asize, SEEK_CUR) != 0) {
                rc = err_set(e, LDIR_EFORMAT, path, 0, "malformed EXR header");
                goto done;
            }
        }
    }
done:
    return rc;
}

// Only a regular file reaches OpenImageIO (fs_open_regular: a symlink to /dev/zero made its IFF
// reader seek forever, a FIFO blocked in open()), and only the reader its extension names: a file
// that is not what its name says fails with that reader's message instead of being offered to
// every reader OpenImageIO has.
static int open_input(const char *path, std::unique_ptr<ImageInput> &in, size_t max_pixels, ldir_err *e)
{
    FILE *f;
    if (int rc = fs_fopen_regular(path, &f, e)) return rc;
    int rc = exr_header_sane(path, f, max_pixels, e);
    std::fclose(f);
    if (rc) return rc;
    const char *slash = std::strrchr(path, '/');
    const char *dot = std::strrchr(slash ? slash + 1 : path, '.');
    if (!dot || !dot[1])
        return err_set(e, LDIR_EFORMAT, path, 0, "no file extension to name its image format");
    in = ImageInput::create(dot + 1);
    if (!in) {
        OIIO::geterror(); // clear OpenImageIO's pending message
        return err_set(e, LDIR_EFORMAT, path, 0, "unknown image format '%s'", dot);
    }
    ImageSpec spec;
    if (!in->open(path, spec)) {
        std::string m = in->geterror();
        std::string fmt = in->format_name();
        in.reset();
        return err_set(e, LDIR_EFORMAT, path, 0, "cannot read as %s: %s", fmt.c_str(),
                       m.empty() ? "not a valid file" : m.c_str());
    }
    return 0;
}

static int fill_header(const char *path, const ImageSpec &spec, img *out, ldir_err *e)
{
    std::memset(out, 0, sizeof *out);
    if (spec.width < 1 || spec.height < 1 || spec.depth != 1)
        return err_set(e, LDIR_EFORMAT, path, 0, "bad image size %dx%d", spec.width, spec.height);
    if (spec.nchannels < 1 || spec.nchannels > IMG_MAX_CH)
        return err_set(e, LDIR_EFORMAT, path, 0, "%d channels (at most %d)", spec.nchannels,
                       IMG_MAX_CH);
    if (spec.deep) return err_set(e, LDIR_EFORMAT, path, 0, "deep image where flat was expected");
    out->w = spec.width;
    out->h = spec.height;
    out->nch = spec.nchannels;
    for (int c = 0; c < spec.nchannels; c++)
        std::snprintf(out->ch[c], IMG_CHNAME, "%s", spec.channel_name(c).c_str());
    return 0;
}

extern "C" int img_probe(const char *path, img *out, ldir_err *e)
{
    try {
        std::unique_ptr<ImageInput> in;
        int rc = open_input(path, in, 0, e);
        if (rc) return rc;
        rc = fill_header(path, in->spec(), out, e);
        in->close();
        return rc;
    } catch (const std::bad_alloc &) {
        return err_set(e, LDIR_ENOMEM, path, 0, "out of memory reading the image");
    } catch (const std::exception &ex) {
        return err_set(e, LDIR_EFORMAT, path, 0, "cannot read image: %s", ex.what());
    }
}

extern "C" int img_read(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    std::memset(out, 0, sizeof *out);
    if (max_pixels == 0) max_pixels = (size_t)16384 * 16384 / 4;
    try {
        std::unique_ptr<ImageInput> in;
        int rc = open_input(path, in, max_pixels, e);
        if (rc) return rc;
        const ImageSpec &spec = in->spec();
        rc = fill_header(path, spec, out, e);
        if (rc) return rc;
        if ((size_t)spec.width * (size_t)spec.height > max_pixels)
            return err_set(e, LDIR_ERANGE, path, 0, "%dx%d image is larger than allowed",
                           spec.width, spec.height);
        size_t n;
        if (alloc_size3((size_t)spec.width * (size_t)spec.height, (size_t)spec.nchannels,
                        sizeof(float), &n))
            return err_set(e, LDIR_ERANGE, path, 0, "image too large");
        out->px = (float *)ldir_malloc(n);
        if (!out->px) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
        // Already float everywhere: ask for the native format, so OpenImageIO reads straight into
        // our buffer instead of converting through a temporary (halves a view load: 17.7 -> 9.2 ms).
        bool all_float = spec.format == TypeDesc::FLOAT;
        for (const TypeDesc &t : spec.channelformats) all_float = all_float && t == TypeDesc::FLOAT;
        TypeDesc want = all_float ? TypeDesc(TypeDesc::UNKNOWN) : TypeDesc(TypeDesc::FLOAT);
        if (!in->read_image(0, 0, 0, spec.nchannels, want, out->px)) {
            std::string m = in->geterror();
            img_free(out);
            return err_set(e, LDIR_EFORMAT, path, 0, "cannot read pixels: %s", m.c_str());
        }
        in->close();
        return 0;
    } catch (const std::bad_alloc &) {
        img_free(out);
        return err_set(e, LDIR_ENOMEM, path, 0, "out of memory reading the image");
    } catch (const std::exception &ex) {
        img_free(out);
        return err_set(e, LDIR_EFORMAT, path, 0, "cannot read image: %s", ex.what());
    }
}
