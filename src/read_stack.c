/* read_stack.c - volumes from stacks of 2-D slices (a folder, a glob, a
 * printf pattern), from multi-page images and from 3-D images.  PNG slices
 * go through libpng (png.c) so that the minimal build reads them; every
 * other format goes through OpenImageIO (the plugin oiio.cpp, loaded by
 * oiio_load.c), or fails saying why OpenImageIO is not there. */
#include "vw_oiio.h"
#include "vw_internal.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <glob.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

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

/* ---- natural order and file lists ---- */

int vw__natcmp(const char *a, const char *b)
{
    while (*a && *b) {
        if (isdigit((unsigned char)*a) && isdigit((unsigned char)*b)) {
            const char *za = a, *zb = b;
            while (*za == '0')
                za++;
            while (*zb == '0')
                zb++;
            size_t la = 0, lb = 0;
            while (isdigit((unsigned char)za[la]))
                la++;
            while (isdigit((unsigned char)zb[lb]))
                lb++;
            if (la != lb)
                return la < lb ? -1 : 1;
            int c = memcmp(za, zb, la);
            if (c)
                return c;
            /* equal values: fewer leading zeros first, then go on */
            if (za - a != zb - b)
                return (za - a) < (zb - b) ? -1 : 1;
            a = za + la;
            b = zb + lb;
            continue;
        }
        if (*a != *b)
            return (unsigned char)*a < (unsigned char)*b ? -1 : 1;
        a++;
        b++;
    }
    return (unsigned char)*a - (unsigned char)*b;
}

static int natcmp_ptr(const void *a, const void *b)
{
    return vw__natcmp(*(char *const *)a, *(char *const *)b);
}

void vw__paths_free(vw_ctx *ctx, char **paths, size_t n)
{
    if (!paths)
        return;
    for (size_t i = 0; i < n; i++)
        vw__free(ctx, paths[i]);
    vw__free(ctx, paths);
}

typedef struct pathlist {
    char **v;
    size_t n, cap;
} pathlist;

static int pathlist_add(vw_ctx *ctx, pathlist *l, const char *dir, const char *name)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 64;
        char **v = vw__realloc(ctx, l->v, cap * sizeof *v);
        if (!v)
            return ctx->status;
        l->v = v;
        l->cap = cap;
    }
    size_t len = (dir ? strlen(dir) + 1 : 0) + strlen(name) + 1;
    char *p = vw__malloc(ctx, len);
    if (!p)
        return ctx->status;
    if (dir)
        snprintf(p, len, "%s/%s", dir, name);
    else
        snprintf(p, len, "%s", name);
    l->v[l->n++] = p;
    return VW_OK;
}

static int is_regular(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int list_folder(vw_ctx *ctx, const char *dir, int (*accept)(const char *),
                       pathlist *l)
{
    DIR *d = opendir(dir);
    if (!d)
        return vw__err(ctx, VW_ERR_IO, "reading %s: %s", dir, strerror(errno));
    struct dirent *e;
    int st = VW_OK;
    while (!st && (e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        st = pathlist_add(ctx, l, dir, e->d_name);
        if (!st && (!is_regular(l->v[l->n - 1]) || (accept && !accept(l->v[l->n - 1]))))
            vw__free(ctx, l->v[--l->n]);
    }
    closedir(d);
    return st;
}

static int list_glob(vw_ctx *ctx, const char *pattern, pathlist *l)
{
    glob_t g;
    int r = glob(pattern, GLOB_NOSORT, NULL, &g);
    if (r == GLOB_NOMATCH)
        return vw__err(ctx, VW_ERR_IO, "reading %s: no file matches", pattern);
    if (r != 0)
        return vw__err(ctx, VW_ERR_IO, "reading %s: cannot expand the pattern", pattern);
    int st = VW_OK;
    for (size_t i = 0; !st && i < g.gl_pathc; i++)
        if (is_regular(g.gl_pathv[i]))
            st = pathlist_add(ctx, l, NULL, g.gl_pathv[i]);
    globfree(&g);
    return st;
}

/* A printf pattern holds exactly one %d / %i / %u conversion (flags '0',
 * '-', ' ', '+' and a width allowed) and otherwise only "%%". */
static int printf_conversions(const char *s)
{
    int n = 0;
    for (; *s; s++) {
        if (*s != '%')
            continue;
        if (s[1] == '%') {
            s++;
            continue;
        }
        s++;
        while (*s && strchr("0- +", *s))
            s++;
        while (isdigit((unsigned char)*s))
            s++;
        if (*s != 'd' && *s != 'i' && *s != 'u')
            return -1;
        n++;
    }
    return n;
}

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
static int list_pattern(vw_ctx *ctx, const char *pattern, pathlist *l)
{
    size_t len = strlen(pattern) + 32;
    char *buf = vw__malloc(ctx, len);
    if (!buf)
        return ctx->status;
    int st = VW_OK;
    /* validated above: one integer conversion, so this is safe */
    int first = 0;
    snprintf(buf, len, pattern, 0);
    if (!is_regular(buf))
        first = 1;
    for (int i = first; !st && i < 1000000000; i++) {
        snprintf(buf, len, pattern, i);
        if (!is_regular(buf))
            break;
        st = pathlist_add(ctx, l, NULL, buf);
    }
    if (!st && l->n == 0) {
        snprintf(buf, len, pattern, 1);
        st = vw__err(ctx, VW_ERR_IO, "reading %s: no file (tried numbers 0 and 1: %s)",
                     pattern, buf);
    }
    vw__free(ctx, buf);
    return st;
}
#pragma GCC diagnostic pop

int vw__stack_list(vw_ctx *ctx, const char *spec, int (*accept)(const char *), char ***paths,
                   size_t *n)
{
    pathlist l = { NULL, 0, 0 };
    struct stat st;
    int status, conv = printf_conversions(spec);
    *paths = NULL;
    *n = 0;
    if (stat(spec, &st) == 0 && S_ISDIR(st.st_mode))
        status = list_folder(ctx, spec, accept, &l);
    else if (strpbrk(spec, "*?["))
        status = list_glob(ctx, spec, &l);
    else if (conv == 1)
        status = list_pattern(ctx, spec, &l);
    else if (conv > 1 || conv < 0)
        return vw__err(ctx, VW_ERR_ARG, "reading %s: a slice pattern needs exactly one "
                       "integer conversion such as %%03d", spec);
    else if (stat(spec, &st) == 0 && S_ISREG(st.st_mode))
        status = pathlist_add(ctx, &l, NULL, spec);
    else
        return vw__err(ctx, VW_ERR_IO, "reading %s: no such file or folder", spec);
    if (!status && l.n == 0)
        status = vw__err(ctx, VW_ERR_IO, "reading %s: no image files there", spec);
    if (status) {
        vw__paths_free(ctx, l.v, l.n);
        return status;
    }
    qsort(l.v, l.n, sizeof *l.v, natcmp_ptr);
    *paths = l.v;
    *n = l.n;
    return VW_OK;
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
    int st = vw__stack_list(ctx, spec, is_image_file, &paths, &n);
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

/* ---- the hook of vw_volume_read (read.c) ---- */

static int has_conversion(const char *s)
{
    return printf_conversions(s) > 0;
}

int vw__read_image_formats(vw_ctx *ctx, vw_volume **out, const char *path,
                           const vw_read_opts *ro, int *handled)
{
    static const char *const slice_ext[] = { "png", "jpg", "jpeg", "exr", "bmp", "pgm",
                                             "ppm", "pnm", "tga", "webp", "jp2", NULL };
    const char *fmt = ro->format, *ext = extension(path);
    struct stat st;
    int exists = stat(path, &st) == 0, dir = exists && S_ISDIR(st.st_mode);
    *handled = 0;
    if (!fmt) {
        if (dir || (!exists && (strpbrk(path, "*?[") || has_conversion(path))))
            fmt = "stack";
        else if (strcasecmp(ext, "tif") == 0 || strcasecmp(ext, "tiff") == 0)
            fmt = "tiff";
        else if (strcasecmp(ext, "vdb") == 0)
            fmt = "vdb";
        else if (exists && vw__is_dicom(path))
            fmt = "dicom";
        for (int i = 0; !fmt && slice_ext[i]; i++)
            if (strcasecmp(ext, slice_ext[i]) == 0)
                fmt = "stack";
        if (!fmt)
            return VW_OK;
    }
    vw_stack_opts o;
    vw_stack_opts_init(&o);
    if (ro->spacing_set)
        memcpy(o.spacing, ro->spacing, sizeof o.spacing);
    o.series = ro->series;
    o.channel = ro->channel;
    int status;
    if (strcasecmp(fmt, "stack") == 0)
        status = vw_stack_read(ctx, out, path, &o);
    else if (strcasecmp(fmt, "dicom") == 0 || strcasecmp(fmt, "dcm") == 0)
        status = vw_dicom_read(ctx, out, path, &o);
    else if (strcasecmp(fmt, "tiff") == 0 || strcasecmp(fmt, "tif") == 0)
        status = vw_multipage_read(ctx, out, path, &o);
    else if (strcasecmp(fmt, "vdb") == 0)
        status = vw_volume3d_read(ctx, out, path);
    else
        return VW_OK;
    *handled = 1;
    if (!status && ro->spacing_set)
        memcpy((*out)->spacing, ro->spacing, sizeof (*out)->spacing);
    return status;
}
