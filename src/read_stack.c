/* read_stack.c - volumes from stacks of 2-D slices (a folder, a glob, a
 * printf pattern), from multi-page images and from 3-D images.  PNG slices
 * go through libpng (png.c) so that the minimal build reads them; every
 * other format goes through OpenImageIO (the plugin oiio.cpp, loaded by
 * oiio_load.c), or fails saying why OpenImageIO is not there. */
#include "read_internal.h"
#include "vw_oiio.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

void vw_stack_opts_init(vw_stack_opts *opts)
{
    memset(opts, 0, sizeof *opts);
    opts->channel = VW_CHANNEL_LUMA;
}

void vw__slice_free(vw_ctx *ctx, vw__slice *s)
{
    if (!s)
        return;
    vw__free(ctx, s->data);
    memset(s, 0, sizeof *s);
}

/* ---- slices ---- */

static const char *extension(const char *path)
{
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    return dot && (!slash || dot > slash) ? dot + 1 : "";
}

static int is_image_file(const char *path)
{
    static const char *const ext[] = { "png", "tif", "tiff", "jpg", "jpeg", "exr", "bmp",
                                       "pgm", "ppm", "pnm", "pbm", "tga", "webp", "jp2",
                                       "j2k", "sgi", "rgb", "dpx", "hdr", "fits", "gif",
                                       "dcm", NULL };
    const char *e = extension(path);
    for (int i = 0; ext[i]; i++)
        if (strcasecmp(e, ext[i]) == 0)
            return 1;
    return vw__is_dicom(path);
}

/* PNG through libpng (both builds), so the minimal build reads PNG
 * stacks; the image is repacked without row padding. */
static int read_png_slice(vw_ctx *ctx, const char *path, vw__slice *s)
{
    vw_image *img;
    memset(s, 0, sizeof *s);
    int st = vw_png_read(ctx, &img, path);
    if (st)
        return st;
    size_t row = (size_t)img->width * img->channels * (size_t)(img->depth / 8);
    s->data = vw__malloc(ctx, row * (size_t)img->height);
    if (!s->data) {
        vw_image_free(img);
        return vw__err_prefix(ctx, "reading %s", path);
    }
    for (int y = 0; y < img->height; y++)
        memcpy((char *)s->data + (size_t)y * row, (char *)img->data + (size_t)y * img->stride,
               row);
    s->width = img->width;
    s->height = img->height;
    s->channels = img->channels;
    s->type = img->depth == 16 ? VW_U16 : VW_U8;
    vw_image_free(img);
    return VW_OK;
}

static int read_slice(vw_ctx *ctx, const char *path, vw__slice *s)
{
    if (strcasecmp(extension(path), "png") == 0)
        return read_png_slice(ctx, path, s);
    return vw__oiio_read(ctx, path, 0, s);
}

/* Stores v rounded to the nearest integer for integer types (the luma of
 * in-range samples stays in range, so no clamping is needed). */
static void sample_set(void *d, vw_type t, size_t n, double v)
{
    switch (t) {
    case VW_U8: ((uint8_t *)d)[n] = (uint8_t)lround(v); break;
    case VW_I8: ((int8_t *)d)[n] = (int8_t)lround(v); break;
    case VW_U16: ((uint16_t *)d)[n] = (uint16_t)lround(v); break;
    case VW_I16: ((int16_t *)d)[n] = (int16_t)lround(v); break;
    case VW_U32: ((uint32_t *)d)[n] = (uint32_t)llround(v); break;
    case VW_I32: ((int32_t *)d)[n] = (int32_t)llround(v); break;
    case VW_F32: ((float *)d)[n] = (float)v; break;
    case VW_F64: ((double *)d)[n] = v; break;
    }
}

/* Reduces a slice to one channel in place: the chosen channel, or the
 * Rec. 709 luma of RGB (the stored, gamma-encoded values: what a viewer
 * shows as the gray level), or the gray of gray+alpha. */
static int slice_to_scalar(vw_ctx *ctx, const char *path, vw__slice *s, int channel)
{
    int c = s->channels;
    if (channel > c || channel < 0)
        return vw__err(ctx, VW_ERR_ARG, "reading %s: channel %d asked for, the image has %d",
                       path, channel, c);
    if (c == 1)
        return VW_OK;
    /* in place: pixel p's result goes to p, at or before its samples */
    size_t np = (size_t)s->width * (size_t)s->height;
    for (size_t p = 0; p < np; p++) {
        double v;
        if (channel > 0)
            v = vw__sample_get(s->data, s->type, p * c + channel - 1);
        else if (c < 3)
            v = vw__sample_get(s->data, s->type, p * c);
        else
            v = 0.2126 * vw__sample_get(s->data, s->type, p * c) +
                0.7152 * vw__sample_get(s->data, s->type, p * c + 1) +
                0.0722 * vw__sample_get(s->data, s->type, p * c + 2);
        sample_set(s->data, s->type, p, v);
    }
    s->channels = 1;
    return VW_OK;
}

/* The shape of the first slice, which every later slice must match. */
typedef struct stack_builder {
    vw_volume *vol;
    const char *first;
    int width, height, channels;
    vw_type type;
    double meta[3];
} stack_builder;

static int builder_add(vw_ctx *ctx, stack_builder *b, const char *path, vw__slice *s,
                       size_t k, size_t nslices, int channel)
{
    if (!b->vol) {
        size_t dim[3] = { (size_t)s->width, (size_t)s->height, nslices };
        int st = vw_volume_new(ctx, &b->vol, dim, s->type);
        if (st)
            return vw__err_prefix(ctx, "reading %s", path);
        b->first = path;
        b->width = s->width;
        b->height = s->height;
        b->channels = s->channels;
        b->type = s->type;
        memcpy(b->meta, s->spacing, sizeof b->meta);
    } else if (s->width != b->width || s->height != b->height ||
               s->channels != b->channels || s->type != b->type) {
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading slice %s: %dx%d, %d channel(s) of %s, but the first slice %s "
                       "is %dx%d, %d channel(s) of %s: all slices must match",
                       path, s->width, s->height, s->channels, vw_type_name(s->type), b->first,
                       b->width, b->height, b->channels, vw_type_name(b->type));
    }
    int st = slice_to_scalar(ctx, path, s, channel);
    if (st)
        return st;
    size_t esize = vw_type_size(s->type), bytes = (size_t)s->width * s->height * esize;
    memcpy((char *)b->vol->data + k * bytes, s->data, bytes);
    return VW_OK;
}

/* Spacing: the caller's where given, else the files' metadata, else 1. */
static void builder_spacing(vw_volume *v, const double meta[3], const vw_stack_opts *o)
{
    for (int a = 0; a < 3; a++) {
        double s = o->spacing[a] > 0 ? o->spacing[a] : meta[a];
        v->spacing[a] = isfinite(s) && s > 0 ? s : 1.0;
    }
}

static const vw_stack_opts *opts_or_default(const vw_stack_opts *opts, vw_stack_opts *def)
{
    if (opts)
        return opts;
    vw_stack_opts_init(def);
    return def;
}

int vw_stack_read(vw_ctx *ctx, vw_volume **out, const char *spec, const vw_stack_opts *opts)
{
    vw_stack_opts def;
    const vw_stack_opts *o = opts_or_default(opts, &def);
    char **paths;
    size_t n;
    *out = NULL;
    int st = vw__paths_list(ctx, spec, is_image_file, &paths, &n);
    if (st)
        return st;
    if (vw__is_dicom(paths[0])) {
        st = vw__dicom_read_list(ctx, out, spec, paths, n, o);
        vw__paths_free(ctx, paths, n);
        return st;
    }
    stack_builder b;
    memset(&b, 0, sizeof b);
    for (size_t k = 0; !st && k < n; k++) {
        vw__slice s;
        if (vw_ctx_interrupted(ctx)) {
            st = vw__err(ctx, VW_ERR_INTERRUPTED, "reading %s: interrupted", spec);
            break;
        }
        st = read_slice(ctx, paths[k], &s);
        if (!st)
            st = builder_add(ctx, &b, paths[k], &s, k, n, o->channel);
        vw__slice_free(ctx, &s);
    }
    if (!st) {
        builder_spacing(b.vol, b.meta, o);
        snprintf(b.vol->format, sizeof b.vol->format, "stack");
        *out = b.vol;
    } else {
        vw_volume_free(b.vol);
    }
    vw__paths_free(ctx, paths, n);
    return st;
}

int vw_multipage_read(vw_ctx *ctx, vw_volume **out, const char *path, const vw_stack_opts *opts)
{
    vw_stack_opts def;
    const vw_stack_opts *o = opts_or_default(opts, &def);
    int npages = 0;
    *out = NULL;
    int st = vw__oiio_pages(ctx, path, &npages);
    if (st)
        return st;
    stack_builder b;
    memset(&b, 0, sizeof b);
    b.first = "page 1";
    for (int k = 0; !st && k < npages; k++) {
        vw__slice s;
        char name[32];
        snprintf(name, sizeof name, "page %d", k + 1);
        st = vw__oiio_read(ctx, path, k, &s);
        if (!st) {
            st = builder_add(ctx, &b, name, &s, (size_t)k, (size_t)npages, o->channel);
            b.first = "page 1";
            if (st)
                vw__err_prefix(ctx, "reading %s", path);
        }
        vw__slice_free(ctx, &s);
    }
    if (!st && !b.vol) {
        vw__err(ctx, VW_ERR_FORMAT, "reading %s: no pages", path);
        st = VW_ERR_FORMAT;
    }
    if (!st) {
        builder_spacing(b.vol, b.meta, o);
        snprintf(b.vol->format, sizeof b.vol->format, "multipage");
        *out = b.vol;
    } else {
        vw_volume_free(b.vol);
    }
    return st;
}

int vw_volume3d_read(vw_ctx *ctx, vw_volume **out, const char *path)
{
    return vw__oiio_read_volume(ctx, path, out);
}

/* ---- the rows of the format registry (formats.c) ---- */

int vw__read_vdb(vw_ctx *ctx, vw_volume **out, const char *path, const vw_stack_opts *o)
{
    (void)o;
    return vw_volume3d_read(ctx, out, path);
}
