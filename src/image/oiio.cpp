// oiio.cpp: the one C++ file: OpenImageIO behind the C interface of image.h.
// Every exception or OIIO error becomes an ldir_err; nothing throws across the C boundary.
#include "image/oiio.h"

#include <OpenEXR/OpenEXRConfig.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>


extern "C" {
#include "core/alloc.h"
#include "core/fsutil.h"
#include "image/exr_core.h"
}

using namespace OIIO;

static bool ends_with_ci(const char *s, const char *suf)
{
    size_t n = std::strlen(s), m = std::strlen(suf);
    return n >= m && strcasecmp(s + n - m, suf) == 0;
}

extern "C" void oiio_library_versions(char *out, size_t n)
{
    int v = openimageio_version(); // 10000 * major + 100 * minor + patch
    std::snprintf(out, n, "OpenImageIO %d.%d.%d, OpenEXR %s", v / 10000, v / 100 % 100, v % 100,
                  OPENEXR_VERSION_STRING);
}

// Encode one image with OpenImageIO's writer for fmt into memory, then write the bytes with
// fs_write_atomic (temporary name, every write, flush and close checked, rename): OpenImageIO's
// writers do not report every failed write(2) (on a full disk a PNG came out empty and an EXR
// truncated under its final name, with success reported), so nothing of theirs touches the disk.
static int encode_and_write(const char *fmt, const char *path, ImageSpec &spec, TypeDesc type,
                            const void *data, ldir_err *e)
{
    Filesystem::IOVecOutput mem;
    Filesystem::IOProxy *proxy = &mem;
    spec.attribute("oiio:ioproxy", TypeDesc::PTR, &proxy);
    auto out = ImageOutput::create(fmt);
    if (!out) { /* the writers are built in: failing to create one means memory ran out (OIIO says nothing) */
        std::string m = OIIO::geterror();
        return err_set(e, LDIR_ENOMEM, path, 0, "cannot create the %s writer: %s", fmt,
                       m.empty() ? "out of memory" : m.c_str());
    }
    if (!out->supports("ioproxy"))
        return err_set(e, LDIR_EIO, path, 0, "the %s writer cannot write to memory", fmt);
    if (!out->open(path, spec) || !out->write_image(type, data) || !out->close())
        return err_set(e, LDIR_EIO, path, 0, "cannot encode %s: %s", fmt, out->geterror().c_str());
    return fs_write_atomic(path, mem.buffer().data(), mem.buffer().size(), e);
}

// PNG: R, G, B[, A] sRGB-encoded straight colour (img_to_display) at 8 or 16 bits, tagged sRGB;
// OpenImageIO is told the alpha is already straight so it does not divide again.
static int write_png(const char *path, const img *im, const img_write_opts *o, ldir_err *e)
{
    int src[4] = {img_channel(im, "R"), img_channel(im, "G"), img_channel(im, "B"),
                  img_channel(im, "A")};
    if (src[0] < 0 || src[1] < 0 || src[2] < 0)
        return err_set(e, LDIR_EFORMAT, path, 0, "PNG needs channels R, G and B");
    int bits = o && o->png_bits ? o->png_bits : 8;
    if (bits != 8 && bits != 16)
        return err_set(e, LDIR_EUSAGE, path, 0, "PNG holds 8 or 16 bits a channel, not %d", bits);
    int nout = src[3] >= 0 ? 4 : 3;
    size_t npx = (size_t)im->w * (size_t)im->h, nb;
    if (alloc_size3(npx, (size_t)nout, (size_t)(bits / 8), &nb))
        return err_set(e, LDIR_ERANGE, path, 0, "image too large");
    void *buf = ldir_malloc(nb);
    if (!buf) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    const float scale = bits == 8 ? 255.0f : 65535.0f;
    for (size_t i = 0; i < npx; i++) {
        float v[4];
        for (int c = 0; c < nout; c++) v[c] = im->px[i * (size_t)im->nch + (size_t)src[c]];
        img_to_display(v, nout == 4);
        for (int c = 0; c < nout; c++) {
            long q = std::lround(v[c] * scale);
            if (bits == 8) ((unsigned char *)buf)[i * (size_t)nout + (size_t)c] = (unsigned char)q;
            else ((unsigned short *)buf)[i * (size_t)nout + (size_t)c] = (unsigned short)q;
        }
    }
    TypeDesc fmt = bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16;
    ImageSpec spec(im->w, im->h, nout, fmt);
    spec.attribute("oiio:ColorSpace", "sRGB");
    spec.attribute("oiio:UnassociatedAlpha", 1);
    int rc = encode_and_write("png", path, spec, fmt, buf, e);
    ldir_free(buf);
    return rc;
}

static int write_exr(const char *path, const img *im, const img_write_opts *o, ldir_err *e)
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
    for (int k = 0; o && k < 2; k++) {
        const double *src = k ? o->world_to_ndc : o->world_to_camera;
        if (!src) continue;
        float m[16];
        for (int i = 0; i < 16; i++) m[i] = (float)src[i];
        spec.attribute(k ? "worldToNDC" : "worldtocamera", TypeMatrix, m);
    }
    int comp = o ? o->compression : 0;
    spec.attribute("compression", comp == 1 ? "none" : comp == 2 ? "piz" : "zip");
    return encode_and_write("openexr", path, spec, TypeDesc::FLOAT, im->px, e);
}


extern "C" int oiio_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e)
{
    if (!fs_is_stdout(path))
        if (int bad = fs_check_writable(path, e)) return bad;
    if (fs_mkdirs_for(path, e)) return e ? e->code : LDIR_EIO;
    try {
        if (ends_with_ci(path, ".png") || fs_is_stdout(path)) return write_png(path, im, opts, e);
        if (ends_with_ci(path, ".exr")) return write_exr(path, im, opts, e);
        return err_set(e, LDIR_EUSAGE, path, 0, "unknown image format (use .exr or .png)");
    } catch (const std::exception &ex) {
        return err_set(e, LDIR_EIO, path, 0, "image write failed: %s", ex.what());
    }
}

// The header walk (exr_header_sane, exr_read.c) runs before OpenImageIO opens a file: OpenEXR 3.1
// allocates what a header declares before checking it against the file.

// Only a regular file reaches OpenImageIO (fs_open_regular: a symlink to /dev/zero made its IFF
// reader seek forever, a FIFO blocked in open()), and only the reader its extension names: a file
// that is not what its name says fails with that reader's message instead of being offered to
// every reader OpenImageIO has. straight: ask for alpha as stored (OpenImageIO otherwise
// associates it itself, in code space).
static int open_input(const char *path, std::unique_ptr<ImageInput> &in, size_t max_pixels, bool straight,
                      ldir_err *e)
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
    ImageSpec config;
    if (straight) config.attribute("oiio:UnassociatedAlpha", 1);
    in = ImageInput::create(dot + 1);
    if (!in) {
        OIIO::geterror(); // clear OpenImageIO's pending message
        return err_set(e, LDIR_EFORMAT, path, 0, "unknown image format '%s'", dot);
    }
    ImageSpec spec;
    if (!in->open(path, spec, config)) {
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

extern "C" int oiio_read_matrix(const char *path, const char *name, double m[16], ldir_err *e)
{
    try {
        std::unique_ptr<ImageInput> in;
        int rc = open_input(path, in, 0, false, e);
        if (rc) return rc;
        const ParamValue *p = in->spec().find_attribute(name);
        rc = 0;
        const bool dbl = p && p->type() == TypeDesc(TypeDesc::DOUBLE, TypeDesc::MATRIX44);
        if (!p || p->nvalues() != 1 || !(p->type() == TypeMatrix44 || dbl)) {
            rc = err_set(e, LDIR_EMISSING, path, 0, "no 4x4 matrix %s", name);
        } else {
            for (int i = 0; i < 16; i++)
                m[i] = dbl ? ((const double *)p->data())[i] : ((const float *)p->data())[i];
        }
        in->close();
        return rc;
    } catch (const std::exception &ex) {
        return err_set(e, LDIR_EFORMAT, path, 0, "cannot read image: %s", ex.what());
    }
}

extern "C" int oiio_probe(const char *path, img *out, ldir_err *e)
{
    try {
        std::unique_ptr<ImageInput> in;
        int rc = open_input(path, in, 0, false, e);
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

// An integer-coded image is display-referred unless its header says otherwise.
static bool codes_are_srgb(const ImageSpec &spec)
{
    if (spec.format.basetype == TypeDesc::FLOAT || spec.format.basetype == TypeDesc::HALF ||
        spec.format.basetype == TypeDesc::DOUBLE)
        return false;
    std::string cs = spec.get_string_attribute("oiio:ColorSpace");
    return !(Strutil::iequals(cs, "linear") || Strutil::iequals(cs, "scene_linear") ||
             Strutil::iequals(cs, "lin_srgb"));
}

static void decode_display(img *im)
{
    int r = img_channel(im, "R"), g = img_channel(im, "G"), b = img_channel(im, "B"),
        a = img_channel(im, "A");
    if (r < 0 || g < 0 || b < 0) return; // not a colour image: nothing to decode
    size_t npx = (size_t)im->w * (size_t)im->h;
    for (size_t i = 0; i < npx; i++) {
        float *p = im->px + i * (size_t)im->nch;
        float v[4] = {p[r], p[g], p[b], a >= 0 ? p[a] : 1.0f};
        img_from_display(v, a >= 0);
        p[r] = v[0];
        p[g] = v[1];
        p[b] = v[2];
    }
}

static int read_image(const char *path, img *out, size_t max_pixels, bool linear, ldir_err *e)
{
    std::memset(out, 0, sizeof *out);
    if (max_pixels == 0) max_pixels = (size_t)16384 * 16384 / 4;
    try {
        std::unique_ptr<ImageInput> in;
        int rc = open_input(path, in, max_pixels, linear, e);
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
        // our buffer instead of converting through a temporary copy of the whole image.
        bool all_float = spec.format == TypeDesc::FLOAT;
        for (const TypeDesc &t : spec.channelformats) all_float = all_float && t == TypeDesc::FLOAT;
        TypeDesc want = all_float ? TypeDesc(TypeDesc::UNKNOWN) : TypeDesc(TypeDesc::FLOAT);
        if (!in->read_image(0, 0, 0, spec.nchannels, want, out->px)) {
            std::string m = in->geterror();
            img_free(out);
            return err_set(e, LDIR_EFORMAT, path, 0, "cannot read pixels: %s", m.c_str());
        }
        if (linear && codes_are_srgb(spec)) decode_display(out);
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

extern "C" int oiio_read(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    return read_image(path, out, max_pixels, false, e);
}

extern "C" int oiio_read_linear(const char *path, img *out, size_t max_pixels, ldir_err *e)
{
    return read_image(path, out, max_pixels, true, e);
}
