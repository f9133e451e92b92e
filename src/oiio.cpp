// oiio.cpp - the one adaptor between voxwarp and OpenImageIO (C++).
//
// Everything OpenImageIO-specific stays in this file; the rest of the
// library sees only the C functions of vw_oiio.h.  Each entry point
// catches every exception (std::bad_alloc from OpenImageIO's own
// allocations included) and turns it into a status and one message, so no
// exception crosses the C boundary.  Pixel buffers handed back to C are
// allocated with vw__malloc (counted against the context's memory limit);
// OpenImageIO's internal buffers are not counted.
//
// This file is built alone into the plugin voxwarp-oiio.so (see
// oiio_load.c for why and how it is loaded), compiled with
// -fvisibility=hidden: its one exported symbol is vw_oiio_plugin_v1 at the
// end.  It does not link libvoxwarp.a; the few core functions it calls
// (vw__err, vw__malloc, ...) are forwarders, defined here, to the ones of
// the program that loaded it.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "vw_oiio.h"

using namespace OIIO;

namespace {

// OpenImageIO keeps its last error per object and a global one for
// failures to open; both are cleared by reading them.
std::string oiio_message(ImageInput *in)
{
    std::string m = in ? in->geterror() : std::string();
    if (m.empty())
        m = OIIO::geterror();
    if (m.empty())
        m = "OpenImageIO gave no reason";
    return m;
}

std::string oiio_message(ImageOutput *out)
{
    std::string m = out ? out->geterror() : std::string();
    if (m.empty())
        m = OIIO::geterror();
    if (m.empty())
        m = "OpenImageIO gave no reason";
    return m;
}

// The voxwarp type for an OpenImageIO sample type, and the type to ask
// OpenImageIO for (half is widened to float: voxwarp has no half).
bool map_type(TypeDesc t, vw_type *vt, TypeDesc *want)
{
    switch (t.basetype) {
    case TypeDesc::UINT8: *vt = VW_U8; *want = TypeDesc::UINT8; return true;
    case TypeDesc::INT8: *vt = VW_I8; *want = TypeDesc::INT8; return true;
    case TypeDesc::UINT16: *vt = VW_U16; *want = TypeDesc::UINT16; return true;
    case TypeDesc::INT16: *vt = VW_I16; *want = TypeDesc::INT16; return true;
    case TypeDesc::UINT32: *vt = VW_U32; *want = TypeDesc::UINT32; return true;
    case TypeDesc::INT32: *vt = VW_I32; *want = TypeDesc::INT32; return true;
    case TypeDesc::HALF:
    case TypeDesc::FLOAT: *vt = VW_F32; *want = TypeDesc::FLOAT; return true;
    case TypeDesc::DOUBLE: *vt = VW_F64; *want = TypeDesc::DOUBLE; return true;
    default: return false;
    }
}

// Pixel size in mm from TIFF-style resolution metadata (pixels per inch
// or per cm); ImageJ hyperstacks also give the distance between pages
// ("spacing=" in ImageDescription, in ImageJ's unit, with the resolution
// in pixels per that unit).
void metadata_spacing(const ImageSpec &spec, double sp[3])
{
    sp[0] = sp[1] = sp[2] = 0;
    float xr = spec.get_float_attribute("XResolution", 0.0f);
    float yr = spec.get_float_attribute("YResolution", 0.0f);
    std::string unit = spec.get_string_attribute("ResolutionUnit", "");
    std::string desc = spec.get_string_attribute("ImageDescription", "");
    double mm = 0;
    if (unit == "in" || unit == "inch")
        mm = 25.4;
    else if (unit == "cm")
        mm = 10.0;
    if (desc.compare(0, 7, "ImageJ=") == 0) {
        size_t p = desc.find("\nspacing=");
        double z = p == std::string::npos ? 0 : std::atof(desc.c_str() + p + 9);
        if (z > 0 && xr > 0 && yr > 0 && mm == 0) {
            sp[0] = 1.0 / xr;
            sp[1] = 1.0 / yr;
            sp[2] = z;
            return;
        }
    }
    // 72 dpi is what most writers put when they know nothing.
    if (mm > 0 && xr > 0 && yr > 0 && !(unit != "cm" && xr == 72.0f && yr == 72.0f)) {
        sp[0] = mm / xr;
        sp[1] = mm / yr;
    }
}

int read_page(vw_ctx *ctx, const char *path, int page, vw__slice *out)
{
    std::memset(out, 0, sizeof *out);
    auto in = ImageInput::open(path);
    if (!in)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s", path,
                       oiio_message((ImageInput *)nullptr).c_str());
    if (page > 0 && !in->seek_subimage(page, 0))
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: no page %d: %s", path, page + 1,
                       oiio_message(in.get()).c_str());
    const ImageSpec &spec = in->spec();
    if (spec.depth > 1)
        return vw__err(ctx, VW_ERR_UNSUPPORTED,
                       "reading %s: page %d is a 3-D image, not a slice", path, page + 1);
    vw_type vt;
    TypeDesc want;
    if (!map_type(spec.format, &vt, &want))
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: sample type %s not supported",
                       path, spec.format.c_str());
    if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: image of %dx%d with %d channels",
                       path, spec.width, spec.height, spec.nchannels);
    size_t n, bytes;
    if (!vw__mul3((size_t)spec.width, (size_t)spec.height, (size_t)spec.nchannels, &n) ||
        !vw__mul3(n, vw_type_size(vt), 1, &bytes))
        return vw__err(ctx, VW_ERR_LIMIT, "reading %s: image of %dx%d is too large", path,
                       spec.width, spec.height);
    void *data = vw__malloc(ctx, bytes);
    if (!data)
        return vw_ctx_status(ctx);
    if (!in->read_image(page, 0, 0, spec.nchannels, want, data)) {
        vw__free(ctx, data);
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s", path,
                       oiio_message(in.get()).c_str());
    }
    out->width = spec.width;
    out->height = spec.height;
    out->channels = spec.nchannels;
    out->type = vt;
    out->data = data;
    metadata_spacing(spec, out->spacing);
    return VW_OK;
}

int write_image(vw_ctx *ctx, const char *path, const char *ext, const vw_image *img,
                int quality)
{
    auto out = ImageOutput::create(ext);
    if (!out)
        return vw__err(ctx, VW_ERR_UNSUPPORTED,
                       "writing %s: OpenImageIO has no writer for .%s files", path, ext);
    TypeDesc src = img->depth == 16 ? TypeDesc::UINT16 : TypeDesc::UINT8;
    TypeDesc dst = src;
    std::string fmt = out->format_name();
    if (fmt == "openexr")
        dst = TypeDesc::FLOAT; // 0..1: OpenImageIO normalizes integer samples
    ImageSpec spec(img->width, img->height, img->channels, dst);
    const bool alpha = img->channels == 2 || img->channels == 4;
    if (alpha && !out->supports("alpha"))
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "writing %s: .%s has no alpha channel (a "
                       "transparent background): use .png, .tif or .exr", path, ext);
    std::vector<float> prem;
    if (alpha) {
        spec.alpha_channel = img->channels - 1;
        if (fmt == "openexr") {
            // OpenEXR's colors are premultiplied by definition: convert
            const int nc = img->channels;
            const float top = img->depth == 16 ? 65535.0f : 255.0f;
            prem.resize((size_t)img->width * (size_t)img->height * (size_t)nc);
            for (int y = 0; y < img->height; y++) {
                const uint8_t *r8 = (const uint8_t *)img->data + (size_t)y * img->stride;
                const uint16_t *r16 = (const uint16_t *)(const void *)r8;
                float *o = prem.data() + (size_t)y * (size_t)img->width * (size_t)nc;
                for (int x = 0; x < img->width; x++, o += nc) {
                    size_t i = (size_t)x * (size_t)nc;
                    float a = (img->depth == 16 ? r16[i + nc - 1] : r8[i + nc - 1]) / top;
                    for (int c = 0; c < nc - 1; c++)
                        o[c] = (img->depth == 16 ? r16[i + c] : r8[i + c]) / top * a;
                    o[nc - 1] = a;
                }
            }
        } else {
            // straight alpha, as PNG holds it (TIFF: "unassociated")
            spec.attribute("oiio:UnassociatedAlpha", 1);
        }
    }
    if (fmt == "jpeg" && quality > 0)
        spec.attribute("Compression", "jpeg:" + std::to_string(quality));
    if (!out->open(path, spec))
        return vw__err(ctx, VW_ERR_IO, "writing %s: %s", path,
                       oiio_message(out.get()).c_str());
    bool ok = prem.empty() ? out->write_image(src, img->data, AutoStride, (stride_t)img->stride)
                           : out->write_image(TypeDesc::FLOAT, prem.data());
    std::string m = ok ? std::string() : oiio_message(out.get());
    if (!out->close() && ok) {
        ok = false;
        m = oiio_message(out.get());
    }
    if (!ok)
        return vw__err(ctx, VW_ERR_IO, "writing %s: %s", path, m.c_str());
    return VW_OK;
}

} // namespace

struct vw__oiio_gif {
    std::unique_ptr<ImageOutput> out;
    ImageSpec spec;
    std::string path;
    int frames = 0;
};

extern "C" {

int vw__oiio_pages(vw_ctx *ctx, const char *path, int *npages)
{
    *npages = 0;
    try {
        auto in = ImageInput::open(path);
        if (!in)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s", path,
                           oiio_message((ImageInput *)nullptr).c_str());
        int n = 1;
        while (n < (1 << 20) && in->seek_subimage(n, 0))
            n++;
        in->geterror(); // the failed seek that ended the count is no error
        *npages = n;
        return VW_OK;
    } catch (const std::bad_alloc &) {
        return vw__err(ctx, VW_ERR_NOMEM, "reading %s: out of memory in OpenImageIO", path);
    } catch (const std::exception &e) {
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: OpenImageIO: %s", path, e.what());
    } catch (...) {
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: OpenImageIO failed", path);
    }
}

int vw__oiio_read(vw_ctx *ctx, const char *path, int page, vw__slice *out)
{
    try {
        return read_page(ctx, path, page, out);
    } catch (const std::bad_alloc &) {
        return vw__err(ctx, VW_ERR_NOMEM, "reading %s: out of memory in OpenImageIO", path);
    } catch (const std::exception &e) {
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: OpenImageIO: %s", path, e.what());
    } catch (...) {
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: OpenImageIO failed", path);
    }
}

int vw__oiio_read_volume(vw_ctx *ctx, const char *path, vw_volume **out)
{
    *out = nullptr;
    vw_volume *v = nullptr;
    try {
        auto in = ImageInput::open(path);
        if (!in)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s", path,
                           oiio_message((ImageInput *)nullptr).c_str());
        const ImageSpec &spec = in->spec();
        if (spec.depth <= 1)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: a 2-D image, not a volume", path);
        // OpenVDB through OpenImageIO: the data window is the grid's
        // active bounding box padded to whole leaf tiles; the full window
        // is the bounding box itself.  Read the data window densely and
        // keep the part inside the full window.
        int lo[3] = { std::max(spec.full_x, spec.x), std::max(spec.full_y, spec.y),
                      std::max(spec.full_z, spec.z) };
        int hi[3] = { std::min(spec.full_x + spec.full_width, spec.x + spec.width),
                      std::min(spec.full_y + spec.full_height, spec.y + spec.height),
                      std::min(spec.full_z + spec.full_depth, spec.z + spec.depth) };
        if (spec.full_width < 1 || spec.full_height < 1 || spec.full_depth < 1)
            for (int a = 0; a < 3; a++) {
                lo[a] = a == 0 ? spec.x : a == 1 ? spec.y : spec.z;
                hi[a] = lo[a] + (a == 0 ? spec.width : a == 1 ? spec.height : spec.depth);
            }
        if (hi[0] <= lo[0] || hi[1] <= lo[1] || hi[2] <= lo[2])
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: empty volume", path);
        size_t dim[3] = { (size_t)(hi[0] - lo[0]), (size_t)(hi[1] - lo[1]),
                          (size_t)(hi[2] - lo[2]) };
        size_t n, bytes;
        if (!vw__mul3((size_t)spec.width, (size_t)spec.height, (size_t)spec.depth, &n) ||
            !vw__mul3(n, sizeof(float), 1, &bytes))
            return vw__err(ctx, VW_ERR_LIMIT, "reading %s: volume too large", path);
        int st = vw_volume_new(ctx, &v, dim, VW_F32);
        if (st)
            return st;
        float *all = (float *)vw__malloc(ctx, bytes);
        if (!all) {
            vw_volume_free(v);
            return vw_ctx_status(ctx);
        }
        if (!in->read_image(0, 0, 0, 1, TypeDesc::FLOAT, all)) {
            vw__free(ctx, all);
            vw_volume_free(v);
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s", path,
                           oiio_message(in.get()).c_str());
        }
        float *dst = (float *)v->data;
        for (size_t k = 0; k < dim[2]; k++)
            for (size_t j = 0; j < dim[1]; j++) {
                size_t sz = k + (size_t)(lo[2] - spec.z), sy = j + (size_t)(lo[1] - spec.y);
                const float *src = all + (sz * spec.height + sy) * spec.width +
                                   (size_t)(lo[0] - spec.x);
                std::memcpy(dst + (k * dim[1] + j) * dim[0], src, dim[0] * sizeof(float));
            }
        vw__free(ctx, all);
        // voxel size: lengths of the index-to-world matrix's axis rows
        double x[16];
        float xf[16];
        bool have = spec.getattribute("openvdb:indextoworld", TypeDesc(TypeDesc::DOUBLE, 16), x);
        if (!have && spec.getattribute("openvdb:indextoworld", TypeMatrix44, xf)) {
            std::copy(xf, xf + 16, x);
            have = true;
        }
        if (have)
            for (int a = 0; a < 3; a++) {
                double l = std::sqrt(x[4 * a] * x[4 * a] + x[4 * a + 1] * x[4 * a + 1] +
                                     x[4 * a + 2] * x[4 * a + 2]);
                if (std::isfinite(l) && l > 0)
                    v->spacing[a] = l;
            }
        std::snprintf(v->format, sizeof v->format, "%s", in->format_name());
        *out = v;
        return VW_OK;
    } catch (const std::bad_alloc &) {
        vw_volume_free(v);
        return vw__err(ctx, VW_ERR_NOMEM, "reading %s: out of memory in OpenImageIO", path);
    } catch (const std::exception &e) {
        vw_volume_free(v);
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: OpenImageIO: %s", path, e.what());
    } catch (...) {
        vw_volume_free(v);
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: OpenImageIO failed", path);
    }
}

int vw__oiio_write(vw_ctx *ctx, const char *path, const char *ext, const vw_image *img,
                   int quality)
{
    try {
        return write_image(ctx, path, ext, img, quality);
    } catch (const std::bad_alloc &) {
        return vw__err(ctx, VW_ERR_NOMEM, "writing %s: out of memory in OpenImageIO", path);
    } catch (const std::exception &e) {
        return vw__err(ctx, VW_ERR_IO, "writing %s: OpenImageIO: %s", path, e.what());
    } catch (...) {
        return vw__err(ctx, VW_ERR_IO, "writing %s: OpenImageIO failed", path);
    }
}

int vw__oiio_gif_open(vw_ctx *ctx, vw__oiio_gif **out, const char *path, int width,
                      int height, double fps)
{
    *out = nullptr;
    try {
        std::unique_ptr<vw__oiio_gif> g(new vw__oiio_gif);
        g->out = ImageOutput::create("gif");
        if (!g->out)
            return vw__err(ctx, VW_ERR_UNSUPPORTED,
                           "writing %s: this OpenImageIO has no GIF writer", path);
        g->spec = ImageSpec(width, height, 3, TypeDesc::UINT8);
        g->spec.attribute("FramesPerSecond", (float)fps);
        g->spec.attribute("gif:LoopCount", 0); // loop forever
        g->path = path;
        *out = g.release();
        return VW_OK;
    } catch (const std::bad_alloc &) {
        return vw__err(ctx, VW_ERR_NOMEM, "writing %s: out of memory in OpenImageIO", path);
    } catch (...) {
        return vw__err(ctx, VW_ERR_IO, "writing %s: OpenImageIO failed", path);
    }
}

int vw__oiio_gif_add(vw_ctx *ctx, vw__oiio_gif *g, const uint8_t *rgb)
{
    try {
        ImageOutput::OpenMode mode = g->frames ? ImageOutput::AppendSubimage
                                               : ImageOutput::Create;
        if (!g->out->open(g->path, g->spec, mode) ||
            !g->out->write_image(TypeDesc::UINT8, rgb))
            return vw__err(ctx, VW_ERR_IO, "writing %s: frame %d: %s", g->path.c_str(),
                           g->frames, oiio_message(g->out.get()).c_str());
        g->frames++;
        return VW_OK;
    } catch (const std::bad_alloc &) {
        return vw__err(ctx, VW_ERR_NOMEM, "writing %s: out of memory in OpenImageIO",
                       g->path.c_str());
    } catch (...) {
        return vw__err(ctx, VW_ERR_IO, "writing %s: OpenImageIO failed", g->path.c_str());
    }
}

int vw__oiio_gif_close(vw_ctx *ctx, vw__oiio_gif *g)
{
    if (!g)
        return VW_OK;
    int st = VW_OK;
    try {
        if (g->frames && !g->out->close())
            st = vw__err(ctx, VW_ERR_IO, "writing %s: %s", g->path.c_str(),
                         oiio_message(g->out.get()).c_str());
    } catch (...) {
        st = vw__err(ctx, VW_ERR_IO, "writing %s: OpenImageIO failed", g->path.c_str());
    }
    delete g;
    return st;
}

// ---- the plugin's side of the interface (vw_oiio.h) ----

// The loading program's core functions.  Set once, by the entry point,
// which oiio_load.c calls exactly once (under pthread_once) before any
// other function of this file; read-only afterwards.
static const vw__oiio_host *host;

int vw__err(vw_ctx *ctx, int status, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return host->err(ctx, status, "%s", msg);
}

void *vw__malloc(vw_ctx *ctx, size_t size) { return host->malloc(ctx, size); }
void vw__free(vw_ctx *ctx, void *ptr) { host->free(ctx, ptr); }
int vw__mul3(size_t a, size_t b, size_t c, size_t *out) { return host->mul3(a, b, c, out); }
int vw_volume_new(vw_ctx *ctx, vw_volume **out, const size_t dim[3], vw_type type)
{
    return host->volume_new(ctx, out, dim, type);
}
void vw_volume_free(vw_volume *v) { host->volume_free(v); }
int vw_ctx_status(const vw_ctx *ctx) { return host->ctx_status(ctx); }
size_t vw_type_size(vw_type type) { return host->type_size(type); }

__attribute__((visibility("default"))) const vw__oiio_plugin *
vw_oiio_plugin_v1(const vw__oiio_host *h)
{
    static const vw__oiio_plugin table = {
        VW_OIIO_PLUGIN_VERSION, vw__oiio_pages,    vw__oiio_read,    vw__oiio_read_volume,
        vw__oiio_write,         vw__oiio_gif_open, vw__oiio_gif_add, vw__oiio_gif_close,
    };
    if (!h || h->version != VW_OIIO_PLUGIN_VERSION)
        return nullptr;
    host = h;
    return &table;
}

} // extern "C"
