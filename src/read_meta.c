/* read_meta.c - MetaImage (ITK / VTK): .mha (header + data) and .mhd
 * (header naming a data file).
 *
 * The header is "Key = Value" lines; ElementDataFile is the last one and
 * the data follow it (LOCAL) or are in the named file, relative to the
 * header.  HeaderSize skips bytes of the data file (-1: the data are its
 * last bytes); CompressedData = True means one zlib stream. */
#include "orient.h"
#include "read_internal.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define META_LINE 4096

typedef struct meta_hdr {
    int ndims;
    size_t dim[3];
    int ndim_vals;
    double spacing[3];
    int nspacing;
    double size[3];
    int nsize;
    vw_type type;
    int big;
    int compressed;
    long long header_size; /* -2 unset */
    int channels;
    double matrix[16]; /* TransformMatrix: NDims x NDims, one axis's direction after another */
    int nmatrix;
    char anatomy[4];   /* AnatomicalOrientation, ITK's letters, or "" */
    double offset[16]; /* Offset (Origin, Position): voxel 0's position, LPS */
    int noffset;
    char datafile[META_LINE];
} meta_hdr;

static const struct { const char *name; vw_type type; } meta_types[] = {
    { "MET_UCHAR", VW_U8 }, { "MET_CHAR", VW_I8 },  { "MET_USHORT", VW_U16 },
    { "MET_SHORT", VW_I16 }, { "MET_UINT", VW_U32 }, { "MET_INT", VW_I32 },
    { "MET_ULONG", VW_U32 }, { "MET_LONG", VW_I32 }, { "MET_FLOAT", VW_F32 },
    { "MET_DOUBLE", VW_F64 },
};

static int bool_value(const char *v)
{
    return vw__ieq(v, "true") || vw__ieq(v, "1") || vw__ieq(v, "yes");
}

static int fail(const vw__src *src, const char *key, const char *what, const char *v)
{
    return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: %s: %s '%s'", src->name, key, what, v);
}

/* Up to `max` numbers; *n receives how many. */
static int numbers(const vw__src *src, const char *key, char *v, double *out, int max, int *n)
{
    *n = 0;
    for (char *p = v; *p;) {
        while (*p == ' ' || *p == '\t')
            p++;
        if (!*p)
            break;
        char *end;
        double d = strtod(p, &end);
        if (end == p || (*end && *end != ' ' && *end != '\t'))
            return fail(src, key, "not a list of numbers:", v);
        if (*n < max)
            out[*n] = d;
        (*n)++;
        p = end;
    }
    return VW_OK;
}

static int parse_dims(const vw__src *src, char *v, meta_hdr *h)
{
    double d[16];
    int n;
    int st = numbers(src, "DimSize", v, d, 16, &n);
    if (st)
        return st;
    if (n < 1 || n > 16)
        return fail(src, "DimSize", "expected 1 to 3 sizes, found", v);
    int kept = 0;
    for (int a = 0; a < n && a < 16; a++) {
        if (!(d[a] >= 1) || d[a] != floor(d[a]) || d[a] > 9e15)
            return fail(src, "DimSize", "sizes must be integers >= 1:", v);
        if (a >= 3) {
            if (d[a] != 1)
                return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                               "reading %s: DimSize: '%s' has more than 3 axes of size > 1",
                               src->name, v);
            continue;
        }
        h->dim[kept++] = (size_t)d[a];
    }
    h->ndim_vals = n;
    return VW_OK;
}

static int parse_line(const vw__src *src, char *key, char *v, meta_hdr *h)
{
    int n;
    if (vw__ieq(key, "NDims")) {
        char *end;
        long d = strtol(v, &end, 10);
        if (end == v || *end || d < 1 || d > 16)
            return fail(src, key, "not a dimension count in 1..16:", v);
        h->ndims = (int)d;
    } else if (vw__ieq(key, "DimSize")) {
        return parse_dims(src, v, h);
    } else if (vw__ieq(key, "ElementSpacing")) {
        return numbers(src, key, v, h->spacing, 3, &h->nspacing);
    } else if (vw__ieq(key, "ElementSize")) {
        return numbers(src, key, v, h->size, 3, &h->nsize);
    } else if (vw__ieq(key, "ElementType")) {
        for (size_t t = 0; t < sizeof meta_types / sizeof meta_types[0]; t++)
            if (vw__ieq(v, meta_types[t].name)) {
                h->type = meta_types[t].type;
                return VW_OK;
            }
        return vw__err(src->ctx, strstr(v, "LONG_LONG") ? VW_ERR_UNSUPPORTED : VW_ERR_FORMAT,
                       "reading %s: ElementType: '%s' is not supported (MET_UCHAR, MET_CHAR, "
                       "MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, MET_DOUBLE are)",
                       src->name, v);
    } else if (vw__ieq(key, "BinaryDataByteOrderMSB") || vw__ieq(key, "ElementByteOrderMSB")) {
        h->big = bool_value(v);
    } else if (vw__ieq(key, "CompressedData")) {
        h->compressed = bool_value(v);
    } else if (vw__ieq(key, "HeaderSize")) {
        char *end;
        errno = 0;
        long long s = strtoll(v, &end, 10);
        if (end == v || *end || errno || s < -1)
            return fail(src, key, "not -1 or a byte count:", v);
        h->header_size = s;
    } else if (vw__ieq(key, "ElementNumberOfChannels")) {
        double c;
        if (numbers(src, key, v, &c, 1, &n) || n != 1 || c != 1)
            return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                           "reading %s: ElementNumberOfChannels: '%s': only scalar (1-channel) "
                           "images are supported", src->name, v);
    } else if (vw__ieq(key, "AnatomicalOrientation")) {
        vw__hint(src, "AnatomicalOrientation %s", v);
        snprintf(h->anatomy, sizeof h->anatomy, "%.3s", strlen(v) == 3 ? v : "");
    } else if (vw__ieq(key, "TransformMatrix") || vw__ieq(key, "Orientation") ||
               vw__ieq(key, "Rotation")) {
        return numbers(src, key, v, h->matrix, 16, &h->nmatrix);
    } else if (vw__ieq(key, "Offset") || vw__ieq(key, "Origin") || vw__ieq(key, "Position")) {
        return numbers(src, key, v, h->offset, 16, &h->noffset);
    } else if (vw__ieq(key, "ElementDataFile")) {
        snprintf(h->datafile, sizeof h->datafile, "%s", v);
    } else if (vw__ieq(key, "BinaryData")) {
        if (!bool_value(v))
            return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                           "reading %s: BinaryData: ASCII MetaImage data is not supported",
                           src->name);
    }
    return VW_OK;
}

/* Parses lines up to ElementDataFile; *data_off is just past that line. */
static int parse_header(const vw__src *src, meta_hdr *h, size_t *data_off)
{
    const char *b = (const char *)src->buf;
    size_t pos = 0, len = src->len;
    char line[META_LINE];
    while (pos < len) {
        size_t next, n = vw__header_line(b, len, pos, &next);
        if (n >= sizeof line)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: header line of %zu bytes is too long", src->name, n);
        memcpy(line, b + pos, n);
        line[n] = 0;
        pos = next;
        if (strlen(line) != n)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: binary bytes in the header before ElementDataFile",
                           src->name);
        char *eq = strchr(line, '=');
        if (!eq) {
            if (line[strspn(line, " \t")] == 0)
                continue;
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: header line '%.60s' is not 'Key = Value'", src->name,
                           line);
        }
        char *k = line, *v = eq + 1;
        for (*eq = 0; eq > k && isspace((unsigned char)eq[-1]);)
            *--eq = 0;
        while (isspace((unsigned char)*k))
            k++;
        while (isspace((unsigned char)*v))
            v++;
        for (char *e = v + strlen(v); e > v && isspace((unsigned char)e[-1]);)
            *--e = 0;
        int st = parse_line(src, k, v, h);
        if (st)
            return st;
        if (vw__ieq(k, "ElementDataFile")) {
            *data_off = pos;
            return VW_OK;
        }
    }
    return vw__err(src->ctx, VW_ERR_FORMAT,
                   "reading %s: ElementDataFile: missing (truncated header?)", src->name);
}

static int check_header(const vw__src *src, meta_hdr *h)
{
    if (!h->ndims)
        return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: NDims: missing", src->name);
    if (!h->ndim_vals)
        return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: DimSize: missing", src->name);
    if (h->ndim_vals != h->ndims)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: DimSize: NDims says %d dimensions but DimSize lists %d",
                       src->name, h->ndims, h->ndim_vals);
    if (!h->type)
        return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: ElementType: missing", src->name);
    for (int a = h->ndims; a < 3; a++)
        h->dim[a] = 1;
    const char *field = h->nspacing ? "ElementSpacing" : "ElementSize";
    double *s = h->nspacing ? h->spacing : h->size;
    int ns = h->nspacing ? h->nspacing : h->nsize;
    if (ns && ns != h->ndims)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: %s: NDims says %d dimensions but %s lists %d", src->name,
                       field, h->ndims, field, ns);
    for (int a = 0; a < 3; a++) {
        double v = a < ns && a < h->ndims ? s[a] : 1;
        if (h->dim[a] == 1 && !(isfinite(v) && v > 0))
            v = 1;
        int st = vw__check_spacing(src, field, a, v);
        if (st)
            return st;
        h->spacing[a] = v;
    }
    return VW_OK;
}

static int read_data(const vw__src *src, meta_hdr *h, const unsigned char *p, size_t len,
                     vw_volume **out)
{
    size_t es = vw_type_size(h->type), count, need;
    if (!vw__mul3(h->dim[0], h->dim[1], h->dim[2], &count) || !vw__mul(count, es, &need))
        return vw__err(src->ctx, VW_ERR_LIMIT,
                       "reading %s: DimSize %zux%zux%zu overflows the address space", src->name,
                       h->dim[0], h->dim[1], h->dim[2]);
    size_t skip = h->header_size > 0 ? (size_t)h->header_size : 0;
    if (h->header_size == -1) {
        if (h->compressed)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: HeaderSize: -1 cannot be used with CompressedData",
                           src->name);
        skip = len >= need ? len - need : 0;
    }
    if (skip > len)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: HeaderSize: %zu is past the end of the data (%zu bytes)",
                       src->name, skip, len);
    int st;
    if (h->compressed) {
        if ((st = vw__gz_plausible(src, len - skip, need)) ||
            (st = vw__vol_alloc(src, out, h->dim, h->type)) ||
            (st = vw__inflate(src, p + skip, len - skip, (*out)->data, need, "CompressedData")))
            return st;
        if (h->big != vw__host_big_endian())
            vw__swap((*out)->data, count, es);
        return VW_OK;
    }
    if (len - skip < need)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: data: %zux%zux%zu %s voxels need %zu bytes, found %zu",
                       src->name, h->dim[0], h->dim[1], h->dim[2], vw_type_name(h->type), need,
                       len - skip);
    st = vw__vol_alloc(src, out, h->dim, h->type);
    return st ? st : vw__vol_fill(src, *out, p + skip, len - skip, h->big, "data");
}

/* The patient frame: TransformMatrix (ITK writes it in LPS, the direction
 * of axis 0, then of axis 1, ...) when it has NDims x NDims numbers for 2
 * or 3 dimensions, else AnatomicalOrientation, whose ITK letters name the
 * side each axis comes from ("RAI": i runs from the right to the left,
 * so "RAI" is LPS in voxwarp's letters). */
static void patient_frame(const meta_hdr *h, vw_volume *vol)
{
    int n = h->ndims;
    if ((n == 2 || n == 3) && h->nmatrix == n * n) {
        double dir[3][3] = { { 0 } };
        for (int a = 0; a < n; a++)
            for (int c = 0; c < n; c++)
                dir[a][c] = h->matrix[a * n + c];
        if (n == 2)
            dir[2][2] = 1;
        vw__orient_set_dirs(vol, (const double (*)[3])dir, "MetaImage TransformMatrix");
    } else if (h->anatomy[0]) {
        static const char from[] = "RLAPIS", to[] = "LRPASI";
        char letters[4];
        for (int a = 0; a < 4; a++) {
            const char *p = a < 3 ? strchr(from, toupper((unsigned char)h->anatomy[a])) : NULL;
            letters[a] = p ? to[p - from] : 0;
        }
        if (strlen(letters) == 3)
            vw__orient_set_letters(vol, letters, "MetaImage AnatomicalOrientation");
    }
}

int vw__read_meta(const vw__src *src, vw_volume **out)
{
    meta_hdr h;
    memset(&h, 0, sizeof h);
    h.header_size = -2;
    size_t off = 0;
    static const char *const header_end[] = { "ElementDataFile", NULL };
    int st = vw__src_header(src, header_end);
    if (!st)
        st = parse_header(src, &h, &off);
    if (!st)
        st = check_header(src, &h);
    if (st)
        return st;
    if (vw__ieq(h.datafile, "LOCAL")) {
        st = read_data(src, &h, src->buf + off, src->len - off, out);
    } else if (strncmp(h.datafile, "LIST", 4) == 0 || strchr(h.datafile, '%')) {
        return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                       "reading %s: ElementDataFile: multiple data files ('%s') are not "
                       "supported", src->name, h.datafile);
    } else {
        unsigned char *data;
        size_t len;
        if ((st = vw__read_detached(src, "ElementDataFile", h.datafile, &data, &len)))
            return st;
        st = read_data(src, &h, data, len, out);
        vw__free(src->ctx, data);
    }
    if (!st) {
        memcpy((*out)->spacing, h.spacing, sizeof h.spacing);
        /* ITK's physical space is LPS, with or without a TransformMatrix */
        for (int a = 0; a < 3 && a < h.noffset; a++)
            (*out)->origin[a] = isfinite(h.offset[a]) ? h.offset[a] : 0;
        patient_frame(&h, *out);
    }
    return st;
}
