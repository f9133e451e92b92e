/* read.c - reading volumes: format detection, dispatch, shared checks. */
#include "read_internal.h"
#include "render_common.h"
#include "vw_oiio.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

void vw_read_opts_init(vw_read_opts *o)
{
    memset(o, 0, sizeof *o);
    o->raw_type = VW_U8;
    o->spacing[0] = o->spacing[1] = o->spacing[2] = 1.0;
    o->allow_detached = 1;
}

int vw__ieq(const char *a, const char *b)
{
    return strcasecmp(a, b) == 0;
}

size_t vw__header_line(const char *b, size_t len, size_t pos, size_t *next)
{
    const char *nl = memchr(b + pos, '\n', len - pos);
    size_t n = nl ? (size_t)(nl - (b + pos)) : len - pos;
    *next = nl ? pos + n + 1 : len;
    if (n && b[pos + n - 1] == '\r')
        n--;
    return n;
}

int vw__host_big_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 0;
}

uint16_t vw__get16(const unsigned char *p, int big)
{
    return big ? (uint16_t)(p[0] << 8 | p[1]) : (uint16_t)(p[1] << 8 | p[0]);
}

uint32_t vw__get32(const unsigned char *p, int big)
{
    if (big)
        return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
    return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

float vw__getf32(const unsigned char *p, int big)
{
    uint32_t u = vw__get32(p, big);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

void vw__swap(void *data, size_t n, size_t size)
{
    unsigned char *p = data;
    if (size < 2)
        return;
    for (size_t e = 0; e < n; e++, p += size)
        for (size_t a = 0, b = size - 1; a < b; a++, b--) {
            unsigned char t = p[a];
            p[a] = p[b];
            p[b] = t;
        }
}

int vw__vol_alloc(const vw__src *src, vw_volume **out, const size_t dim[3], vw_type type)
{
    size_t count, bytes;
    *out = NULL;
    for (int a = 0; a < 3; a++)
        if (dim[a] < 1)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: dimension %d is %zu: each must be >= 1", src->name,
                           a + 1, dim[a]);
    if (!vw_type_size(type))
        return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: unknown voxel type", src->name);
    if (!vw__mul3(dim[0], dim[1], dim[2], &count) ||
        !vw__mul(count, vw_type_size(type), &bytes))
        return vw__err(src->ctx, VW_ERR_LIMIT,
                       "reading %s: dimensions %zux%zux%zu of %s overflow the address space",
                       src->name, dim[0], dim[1], dim[2], vw_type_name(type));
    int st = vw_volume_new(src->ctx, out, dim, type);
    if (st)
        return vw__err_prefix(src->ctx, "reading %s", src->name);
    return VW_OK;
}

int vw__vol_fill(const vw__src *src, vw_volume *vol, const unsigned char *data, size_t avail,
                 int big_endian, const char *where)
{
    size_t esize = vw_type_size(vol->type), n = vw_volume_count(vol);
    size_t need = n * esize; /* checked by vw__vol_alloc */
    if (avail < need)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: %s: %zux%zux%zu %s voxels need %zu bytes, found %zu",
                       src->name, where, vol->dim[0], vol->dim[1], vol->dim[2],
                       vw_type_name(vol->type), need, avail);
    if (src->mapped && data >= src->buf && data + need <= src->buf + src->len) {
        /* out of the file's map a slab at a time, each slab's pages given
         * back once copied: the file and the volume are not both resident
         * (issue 10's memory budget: a raw 256^3 f32 volume peaked at
         * twice its size) */
        const size_t slab = (size_t)4 << 20;
        for (size_t off = 0; off < need; off += slab) {
            size_t n1 = need - off < slab ? need - off : slab;
            memcpy((unsigned char *)vol->data + off, data + off, n1);
            vw__drop_pages(data + off, data + off + n1);
        }
    } else {
        memcpy(vol->data, data, need);
    }
    if (big_endian != vw__host_big_endian())
        vw__swap(vol->data, n, esize);
    return VW_OK;
}

int vw__check_spacing(const vw__src *src, const char *field, int axis, double s)
{
    if (src->opts->spacing_set)
        return VW_OK;
    if (!isfinite(s) || s <= 0)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: %s: spacing of axis %d is %g; it must be finite and > 0 "
                       "(override with --spacing)", src->name, field, axis + 1, s);
    return VW_OK;
}

int vw__read_detached(const vw__src *src, const char *field, const char *fname,
                      unsigned char **data, size_t *len)
{
    vw_ctx *ctx = src->ctx;
    *data = NULL;
    *len = 0;
    if (!src->opts->allow_detached)
        return vw__err(ctx, VW_ERR_UNSUPPORTED,
                       "reading %s: %s: names a separate data file '%s', and detached data "
                       "files are disabled", src->name, field, fname);
    if (!src->path)
        return vw__err(ctx, VW_ERR_UNSUPPORTED,
                       "reading %s: %s: names a separate data file '%s', which a header read "
                       "from memory cannot resolve", src->name, field, fname);
    if (!fname[0])
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s: empty file name", src->name, field);
    /* relative names are relative to the header's folder */
    const char *slash = strrchr(src->path, '/');
    size_t dirlen = (fname[0] == '/' || !slash) ? 0 : (size_t)(slash - src->path) + 1;
    size_t n = dirlen + strlen(fname) + 1;
    char *full = vw__malloc(ctx, n);
    if (!full)
        return ctx->status;
    memcpy(full, src->path, dirlen);
    strcpy(full + dirlen, fname);
    int st = vw__read_file(ctx, full, data, len, 0);
    if (st)
        vw__err_prefix(ctx, "reading %s: %s", src->name, field);
    vw__free(ctx, full);
    return st;
}

void vw__hint(const vw__src *src, const char *fmt, ...)
{
    char *h = src->opts->hints;
    size_t cap = src->opts->hints_size, n;
    if (!h || cap < 2)
        return;
    n = strnlen(h, cap - 1);
    if (n && n + 2 < cap) {
        memcpy(h + n, "; ", 3);
        n += 2;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(h + n, cap - n, fmt, ap);
    va_end(ap);
}

/* ---- detection ---- */

static int has_suffix(const char *name, const char *suf)
{
    size_t n = strlen(name), s = strlen(suf);
    return n >= s && strcasecmp(name + n - s, suf) == 0;
}

static int looks_nifti(const unsigned char *p, size_t len)
{
    if (len < 348)
        return 0;
    uint32_t le = vw__get32(p, 0), be = vw__get32(p, 1);
    if (le == 540 || be == 540) /* NIfTI-2: magic right after sizeof_hdr */
        return memcmp(p + 4, "n+2", 4) == 0 || memcmp(p + 4, "ni2", 4) == 0;
    return (le == 348 || be == 348) &&
           (memcmp(p + 344, "n+1", 4) == 0 || memcmp(p + 344, "ni1", 4) == 0);
}

static int looks_meta(const unsigned char *p, size_t len)
{
    static const char *const keys[] = { "ObjectType", "NDims", "DimSize", "ElementType",
                                  "Comment", "ObjectSubType", "TransformType" };
    for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
        size_t n = strlen(keys[k]);
        if (len > n && strncmp((const char *)p, keys[k], n) == 0 &&
            (p[n] == ' ' || p[n] == '=' || p[n] == '\t'))
            return 1;
    }
    return 0;
}

static int looks_den(const unsigned char *p, size_t len)
{
    if (len < 62)
        return 0;
    int big = p[0] == 0 && p[1] == 1;
    if (!big && !(p[0] == 1 && p[1] == 0))
        return 0;
    /* map_len[3] at byte 50, map_length at 58: a header that adds up */
    uint64_t prod = 1;
    for (int a = 0; a < 3; a++)
        prod *= vw__get16(p + 50 + 2 * a, big);
    return prod > 0 && prod == vw__get32(p + 58, big);
}

const char *vw_format_detect(const void *buf, size_t len, const char *name)
{
    const unsigned char *p = buf;
    if (len >= 4 && memcmp(p, "NRRD", 4) == 0)
        return "nrrd";
    if (looks_nifti(p, len))
        return "nifti";
    if (len >= 1024 && memcmp(p + 208, "MAP", 3) == 0)
        return "mrc";
    if (vw__is_gzip(p, len) && name && (has_suffix(name, ".nii.gz") || has_suffix(name, ".nii")))
        return "nifti";
    if (looks_meta(p, len))
        return "meta";
    if (looks_den(p, len))
        return "den";
    if (!name)
        return vw__is_gzip(p, len) ? "nifti" : NULL;
    static const struct { const char *suf, *fmt; } ext[] = {
        { ".nrrd", "nrrd" }, { ".nhdr", "nrrd" }, { ".nii", "nifti" }, { ".nii.gz", "nifti" },
        { ".mha", "meta" },  { ".mhd", "meta" },  { ".mrc", "mrc" },   { ".map", "mrc" },
        { ".ccp4", "mrc" },  { ".mrcs", "mrc" },  { ".rec", "mrc" },   { ".den", "den" },
    };
    for (size_t e = 0; e < sizeof ext / sizeof ext[0]; e++)
        if (has_suffix(name, ext[e].suf))
            return ext[e].fmt;
    /* a gzip stream of unknown name: NIfTI is the only gzip-wrapped format */
    return vw__is_gzip(p, len) ? "nifti" : NULL;
}

/* Every reader's result (or the --spacing override) within the geometry
 * the renderers accept, checked once here so that the message names the
 * file; *out freed on failure. */
static int check_geometry(vw_ctx *ctx, vw_volume **out, const char *name)
{
    if (vw__spacing_check(ctx, VW_ERR_FORMAT, (*out)->spacing) == VW_OK)
        return VW_OK;
    vw_volume_free(*out);
    *out = NULL;
    return vw__err_prefix(ctx, "reading %s", name);
}

typedef int (*reader_fn)(const vw__src *, vw_volume **);
static const struct { const char *name; reader_fn fn; } readers[] = {
    { "raw", vw__read_raw },   { "nrrd", vw__read_nrrd }, { "nifti", vw__read_nifti },
    { "meta", vw__read_meta }, { "mrc", vw__read_mrc },   { "den", vw__read_den },
};

static int read_src(const vw__src *src, vw_volume **out)
{
    vw_ctx *ctx = src->ctx;
    if (src->opts->hints && src->opts->hints_size)
        src->opts->hints[0] = 0;
    const char *fmt = src->opts->format;
    if (!fmt)
        fmt = vw_format_detect(src->buf, src->len, src->name);
    if (!fmt)
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: unknown format (not NRRD, NIfTI-1, MetaImage, MRC/CCP4 or "
                       "VolPack .den; use --format, or --raw for headerless data)", src->name);
    if (vw__ieq(fmt, "mhd") || vw__ieq(fmt, "mha") || vw__ieq(fmt, "metaimage"))
        fmt = "meta";
    else if (vw__ieq(fmt, "ccp4") || vw__ieq(fmt, "map"))
        fmt = "mrc";
    else if (vw__ieq(fmt, "nii"))
        fmt = "nifti";
    for (size_t r = 0; r < sizeof readers / sizeof readers[0]; r++)
        if (vw__ieq(fmt, readers[r].name)) {
            int st = readers[r].fn(src, out);
            if (st) {
                vw_volume_free(*out);
                *out = NULL;
                return st;
            }
            if (src->opts->spacing_set)
                memcpy((*out)->spacing, src->opts->spacing, sizeof (*out)->spacing);
            snprintf((*out)->format, sizeof (*out)->format, "%s", readers[r].name);
            return check_geometry(ctx, out, src->name);
        }
    return vw__err(ctx, VW_ERR_ARG,
                   "reading %s: unknown format '%s' (known: raw nrrd nifti meta mrc den)",
                   src->name, fmt);
}

static int check_opts(vw_ctx *ctx, const vw_read_opts *o, const char *name)
{
    if (o->spacing_set)
        for (int a = 0; a < 3; a++)
            if (!isfinite(o->spacing[a]) || o->spacing[a] <= 0)
                return vw__err(ctx, VW_ERR_ARG,
                               "reading %s: spacing override %g for axis %d must be finite "
                               "and > 0", name, o->spacing[a], a + 1);
    return VW_OK;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int vw_volume_read_mem(vw_ctx *ctx, vw_volume **out, const void *buf, size_t len,
                       const char *name, const vw_read_opts *opts)
{
    vw_read_opts def;
    *out = NULL;
    if (!opts) {
        vw_read_opts_init(&def);
        opts = &def;
    }
    vw__src src = { ctx, buf, len, name ? name : "<memory>", NULL, opts, 0 };
    int st = check_opts(ctx, opts, src.name);
    return st ? st : read_src(&src, out);
}

int vw_volume_read(vw_ctx *ctx, vw_volume **out, const char *path, const vw_read_opts *opts)
{
    vw_read_opts def;
    unsigned char *buf;
    size_t len;
    *out = NULL;
    if (!opts) {
        vw_read_opts_init(&def);
        opts = &def;
    }
    int st = check_opts(ctx, opts, base_name(path));
    if (st)
        return st;
    if (opts->hints && opts->hints_size)
        opts->hints[0] = 0;
    int handled = 0;
    st = vw__read_image_formats(ctx, out, path, opts, &handled); /* read_stack.c */
    if (handled)
        return st ? st : check_geometry(ctx, out, base_name(path));
    int mapped = vw__map_file(ctx, path, &buf, &len) == VW_OK;
    if (!mapped && (st = vw__read_file(ctx, path, &buf, &len, 0)))
        return st;
    vw__src src = { ctx, buf, len, base_name(path), path, opts, mapped };
    st = read_src(&src, out);
    if (mapped)
        vw__unmap_file(buf, len);
    else
        vw__free(ctx, buf);
    return st;
}

/* "X,Y,Z:TYPE[:little|big][:OFFSET]" */
int vw_read_opts_parse_raw(vw_read_opts *o, const char *spec)
{
    char buf[256], *parts[5];
    int np = 0;
    if (!spec || strlen(spec) >= sizeof buf)
        return VW_ERR_ARG;
    strcpy(buf, spec);
    for (char *p = buf; np < 5;) {
        parts[np++] = p;
        char *c = strchr(p, ':');
        if (!c)
            break;
        *c = 0;
        p = c + 1;
    }
    if (np < 2 || np > 4 || strchr(parts[np - 1], ':'))
        return VW_ERR_ARG;
    size_t dim[3];
    char *p = parts[0];
    for (int a = 0; a < 3; a++) {
        char *end;
        if (!isdigit((unsigned char)*p))
            return VW_ERR_ARG;
        errno = 0;
        unsigned long long v = strtoull(p, &end, 10);
        if (errno || v < 1 || v > SIZE_MAX || *end != (a < 2 ? ',' : '\0'))
            return VW_ERR_ARG;
        dim[a] = (size_t)v;
        p = end + 1;
    }
    vw_type type;
    if (vw_type_parse(parts[1], &type))
        return VW_ERR_ARG;
    int big = 0;
    size_t offset = 0;
    for (int k = 2; k < np; k++) {
        if (vw__ieq(parts[k], "little") || vw__ieq(parts[k], "le")) {
            big = 0;
        } else if (vw__ieq(parts[k], "big") || vw__ieq(parts[k], "be")) {
            big = 1;
        } else {
            char *end;
            if (!isdigit((unsigned char)parts[k][0]))
                return VW_ERR_ARG;
            errno = 0;
            unsigned long long v = strtoull(parts[k], &end, 10);
            if (errno || *end || v > SIZE_MAX || k != np - 1)
                return VW_ERR_ARG;
            offset = (size_t)v;
        }
    }
    memcpy(o->raw_dim, dim, sizeof dim);
    o->raw_type = type;
    o->raw_big_endian = big;
    o->raw_offset = offset;
    o->format = "raw";
    return VW_OK;
}
