/* read.c - reading volumes: format detection, dispatch, shared checks. */
#include "read_internal.h"
#include "render_common.h"
#include "orient.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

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
         * (otherwise a raw 256^3 f32 volume peaks at twice its size) */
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

/* The error for a --format no row names: every accepted name. */
static int unknown_format(vw_ctx *ctx, const char *name, const char *fmt)
{
    char list[512];
    vw_format_list(list, sizeof list);
    return vw__err(ctx, VW_ERR_ARG, "reading %s: unknown format '%s' (known: %s)", name, fmt,
                   list);
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* Every read ends here, whatever the reader: the one place where the
 * volume goes into the patient frame (orient.c) and where its geometry is
 * checked against what the renderers accept (so that the message names
 * the file).  A --spacing override has replaced the file's spacing
 * before, in the file's axis order. */
static int finish(vw_ctx *ctx, const char *name, vw_volume **out, const vw_read_opts *o)
{
    int st = vw__orient_finish(ctx, name, *out, o);
    if (!st && vw__spacing_check(ctx, VW_ERR_FORMAT, (*out)->spacing) != VW_OK)
        st = vw__err_prefix(ctx, "reading %s", name);
    if (st) {
        vw_volume_free(*out);
        *out = NULL;
    }
    return st;
}

static int read_src(const vw__src *src, const vw__format *f, vw_volume **out)
{
    vw_ctx *ctx = src->ctx;
    if (src->opts->hints && src->opts->hints_size)
        src->opts->hints[0] = 0;
    if (!f) {
        const char *fmt = vw_format_detect(src->buf, src->len, src->name);
        if (!fmt) {
            char list[256];
            vw__format_titles(list, sizeof list);
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: unknown format (not %s; use "
                           "--format, or --raw for headerless data)", src->name, list);
        }
        f = vw__format_find(fmt);
    }
    if (!f->read_buf)
        return vw__err(ctx, VW_ERR_ARG, "reading %s: the %s reader needs a file or folder "
                       "name, not bytes in memory", src->name, f->name);
    int st = f->read_buf(src, out);
    if (st) {
        vw_volume_free(*out);
        *out = NULL;
        return st;
    }
    if (src->opts->spacing_set)
        memcpy((*out)->spacing, src->opts->spacing, sizeof (*out)->spacing);
    snprintf((*out)->format, sizeof (*out)->format, "%s", f->name);
    return finish(ctx, src->name, out, src->opts);
}

/* The --format row, or NULL to detect; an unknown name is an error. */
static int forced_format(vw_ctx *ctx, const vw_read_opts *o, const char *name,
                         const vw__format **f)
{
    *f = NULL;
    if (!o->format)
        return VW_OK;
    *f = vw__format_find(o->format);
    return *f ? VW_OK : unknown_format(ctx, name, o->format);
}

/* The path reader that claims `path` by its name, its kind (folder,
 * pattern) or its first bytes, or NULL to leave it to the buffer readers
 * (the order is the table's; see read_internal.h). */
static const vw__format *path_format(const char *path)
{
    struct stat st;
    int exists = stat(path, &st) == 0, dir = exists && S_ISDIR(st.st_mode);
    unsigned char head[132];
    size_t nhead = 0;
    int have_head = 0;
    const vw__format *f;
    for (size_t i = 0; (f = vw__format_at(i)) != NULL; i++)
        if ((f->flags & VW__FMT_SPEC) &&
            (dir || (!exists && (strpbrk(path, "*?[") || vw__path_is_pattern(path)))))
            return f;
    for (size_t i = 0; (f = vw__format_at(i)) != NULL; i++) {
        if (!f->read_path || ((f->flags & VW__FMT_EXISTING) && !exists))
            continue;
        if (vw__format_has_ext(f, path))
            return f;
        if (f->probe && exists && !dir) {
            if (!have_head) {
                FILE *fp = fopen(path, "rb");
                if (fp) {
                    nhead = fread(head, 1, sizeof head, fp);
                    fclose(fp);
                }
                have_head = 1;
            }
            if (f->probe(head, nhead))
                return f;
        }
    }
    return NULL;
}

static int read_path(vw_ctx *ctx, const vw__format *f, vw_volume **out, const char *path,
                     const vw_read_opts *ro)
{
    vw_stack_opts o;
    vw_stack_opts_init(&o);
    if (ro->spacing_set)
        memcpy(o.spacing, ro->spacing, sizeof o.spacing);
    o.series = ro->series;
    o.channel = ro->channel;
    int st = f->read_path(ctx, out, path, &o);
    if (st)
        return st;
    if (ro->spacing_set)
        memcpy((*out)->spacing, ro->spacing, sizeof (*out)->spacing);
    return finish(ctx, base_name(path), out, ro);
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
    const vw__format *f;
    int st = check_opts(ctx, opts, src.name);
    if (!st)
        st = forced_format(ctx, opts, src.name, &f);
    return st ? st : read_src(&src, f, out);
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
    const vw__format *f;
    int st = check_opts(ctx, opts, base_name(path));
    if (!st)
        st = forced_format(ctx, opts, base_name(path), &f);
    if (st)
        return st;
    if (opts->hints && opts->hints_size)
        opts->hints[0] = 0;
    if (!f)
        f = path_format(path);
    if (f && f->read_path)
        return read_path(ctx, f, out, path, opts);
    int mapped = vw__map_file(ctx, path, &buf, &len) == VW_OK;
    if (!mapped && (st = vw__read_file(ctx, path, &buf, &len, 0)))
        return st;
    vw__src src = { ctx, buf, len, base_name(path), path, opts, mapped };
    st = read_src(&src, f, out);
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
