/* read_nrrd.c - NRRD (teem.sourceforge.net/nrrd/format.html), NRRD0001 to
 * NRRD0005: attached or detached data, raw / gzip / text / hex encodings.
 *
 * The header is a magic line, then "field: value" lines (and "key:=value"
 * pairs and "#" comments, ignored) up to an empty line; attached data
 * follows it.  Axes beyond three are accepted when they have size 1 (they
 * are squeezed away); fewer than three are padded with size-1 axes. */
#include "orient.h"
#include "read_internal.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define NRRD_MAXDIM 16
#define NRRD_LINE 4096

enum { ENC_RAW, ENC_GZIP, ENC_TEXT, ENC_HEX };

typedef struct nrrd_hdr {
    int dimension;
    size_t sizes[NRRD_MAXDIM];
    int nsizes;
    double spacings[NRRD_MAXDIM];
    int nspacings;
    double dirlen[NRRD_MAXDIM]; /* length of each space direction, NAN = none */
    int axis_aligned[NRRD_MAXDIM];
    double dirvec[NRRD_MAXDIM][3]; /* first three components of each direction */
    int ndirs;
    int space_sign[3]; /* the space's axes in LPS (RAS: -1 -1 1); 0: not anatomical */
    double origin[3];  /* space origin, its first three components, 0 if none */
    vw_type type;
    int endian;       /* -1 unset, 0 little, 1 big */
    int encoding;     /* -1 unset */
    long long byte_skip;
    size_t line_skip;
    char datafile[NRRD_LINE];
} nrrd_hdr;

static const struct { const char *name; vw_type type; } nrrd_types[] = {
    { "signed char", VW_I8 }, { "int8", VW_I8 }, { "int8_t", VW_I8 },
    { "uchar", VW_U8 }, { "unsigned char", VW_U8 }, { "uint8", VW_U8 }, { "uint8_t", VW_U8 },
    { "short", VW_I16 }, { "short int", VW_I16 }, { "signed short", VW_I16 },
    { "signed short int", VW_I16 }, { "int16", VW_I16 }, { "int16_t", VW_I16 },
    { "ushort", VW_U16 }, { "unsigned short", VW_U16 }, { "unsigned short int", VW_U16 },
    { "uint16", VW_U16 }, { "uint16_t", VW_U16 },
    { "int", VW_I32 }, { "signed int", VW_I32 }, { "int32", VW_I32 }, { "int32_t", VW_I32 },
    { "uint", VW_U32 }, { "unsigned int", VW_U32 }, { "uint32", VW_U32 },
    { "uint32_t", VW_U32 },
    { "float", VW_F32 }, { "double", VW_F64 },
};

static const char *const nrrd_unsupported_types[] = {
    "longlong", "long long", "long long int", "signed long long", "signed long long int",
    "int64", "int64_t", "ulonglong", "unsigned long long", "unsigned long long int",
    "uint64", "uint64_t", "block",
};

static int bad(const vw__src *src, const char *field, const char *fmt, const char *arg)
{
    char msg[512];
    snprintf(msg, sizeof msg, fmt, arg);
    return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: %s: %s", src->name, field, msg);
}

static char *skip_ws(char *p)
{
    while (*p == ' ' || *p == '\t')
        p++;
    return p;
}

static int parse_type(const vw__src *src, const char *v, nrrd_hdr *h)
{
    for (size_t t = 0; t < sizeof nrrd_types / sizeof nrrd_types[0]; t++)
        if (vw__ieq(v, nrrd_types[t].name)) {
            h->type = nrrd_types[t].type;
            return VW_OK;
        }
    for (size_t t = 0; t < sizeof nrrd_unsupported_types / sizeof nrrd_unsupported_types[0];
         t++)
        if (vw__ieq(v, nrrd_unsupported_types[t]))
            return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                           "reading %s: type: '%s' is not supported (64-bit integers and "
                           "blocks have no voxwarp type)", src->name, v);
    return bad(src, "type", "unknown type '%s'", v);
}

static int parse_sizes(const vw__src *src, char *v, nrrd_hdr *h)
{
    h->nsizes = 0;
    for (char *p = skip_ws(v); *p; p = skip_ws(p)) {
        if (h->nsizes == NRRD_MAXDIM)
            return bad(src, "sizes", "more than %s axes", "16");
        if (*p == '-' || *p == '+' || !isdigit((unsigned char)*p)) {
            char tok[64];
            snprintf(tok, sizeof tok, "%.*s", (int)strcspn(p, " \t"), p);
            return bad(src, "sizes", "'%s' is not a size >= 1", tok);
        }
        char *end;
        errno = 0;
        unsigned long long s = strtoull(p, &end, 10);
        if (errno == ERANGE || s > SIZE_MAX || (*end && *end != ' ' && *end != '\t'))
            return bad(src, "sizes", "'%s...' is not a valid size", p);
        if (s == 0)
            return bad(src, "sizes", "an axis has size 0%s", "");
        h->sizes[h->nsizes++] = (size_t)s;
        p = end;
    }
    return VW_OK;
}

static int parse_doubles(const vw__src *src, const char *field, char *v, double *out, int *n)
{
    *n = 0;
    for (char *p = skip_ws(v); *p; p = skip_ws(p)) {
        if (*n == NRRD_MAXDIM)
            return bad(src, field, "more than %s values", "16");
        char *end;
        double d = strtod(p, &end);
        if (end == p || (*end && *end != ' ' && *end != '\t'))
            return bad(src, field, "'%s' is not a number", p);
        out[(*n)++] = d;
        p = end;
    }
    return VW_OK;
}

/* One vector "(a,b,...)" at p (at its '('): its components into c (up to
 * NRRD_MAXDIM, *nc of them); *after points past the ')'. */
static int parse_vector(const vw__src *src, const char *field, char *p, double *c, int *nc,
                        char **after)
{
    char *close = strchr(p, ')');
    if (!close)
        return bad(src, field, "missing ')' in '%s'", p);
    *close = 0;
    *nc = 0;
    for (char *q = p + 1; *nc < NRRD_MAXDIM;) {
        char *end;
        c[*nc] = strtod(q, &end);
        if (end == q)
            return bad(src, field, "bad vector component in '(%s)'", p + 1);
        end = skip_ws(end);
        (*nc)++;
        if (*end == 0)
            break;
        if (*end != ',')
            return bad(src, field, "bad vector '(%s)'", p + 1);
        q = end + 1;
    }
    *after = close + 1;
    return VW_OK;
}

/* "space directions: (a,b,c) (d,e,f) none ..." -> lengths and alignment */
static int parse_dirs(const vw__src *src, char *v, nrrd_hdr *h)
{
    h->ndirs = 0;
    for (char *p = skip_ws(v); *p; p = skip_ws(p)) {
        if (h->ndirs == NRRD_MAXDIM)
            return bad(src, "space directions", "more than %s vectors", "16");
        int a = h->ndirs++;
        if (strncmp(p, "none", 4) == 0) {
            h->dirlen[a] = NAN;
            h->axis_aligned[a] = 1;
            p += 4;
            continue;
        }
        if (*p != '(')
            return bad(src, "space directions", "expected '(' or 'none' at '%s'", p);
        double c[NRRD_MAXDIM], len2 = 0, cmax = 0;
        int nc, st = parse_vector(src, "space directions", p, c, &nc, &p);
        if (st)
            return st;
        for (int k = 0; k < nc; k++) {
            len2 += c[k] * c[k];
            if (fabs(c[k]) > cmax)
                cmax = fabs(c[k]);
        }
        int nonzero = 0;
        for (int k = 0; k < nc; k++)
            nonzero += fabs(c[k]) > 1e-6 * cmax;
        for (int k = 0; k < 3; k++)
            h->dirvec[a][k] = k < nc ? c[k] : 0;
        h->dirlen[a] = sqrt(len2);
        h->axis_aligned[a] = nonzero <= 1;
    }
    return VW_OK;
}

/* "space origin: (x,y,z)": where the first sample lies in the space.  A
 * component that is not finite (the spec's "nan" for unknown) leaves the
 * origin 0. */
static int parse_origin(const vw__src *src, char *v, nrrd_hdr *h)
{
    char *p = skip_ws(v), *after;
    double c[NRRD_MAXDIM];
    int nc, finite = 1;
    if (*p != '(')
        return bad(src, "space origin", "'%s' is not a vector '(x,y,z)'", v);
    int st = parse_vector(src, "space origin", p, c, &nc, &after);
    if (st)
        return st;
    if (*skip_ws(after))
        return bad(src, "space origin", "'%s' after the vector", skip_ws(after));
    for (int k = 0; k < nc; k++)
        finite &= isfinite(c[k]);
    for (int k = 0; k < 3; k++)
        h->origin[k] = finite && k < nc ? c[k] : 0;
    return VW_OK;
}

/* The patient spaces of the spec, as the signs that take their axes to
 * LPS; any other space (scanner-xyz, 3D-right-handed, ...) is none. */
static void space_frame(const char *v, int sign[3])
{
    static const struct { const char *name, *abbr; int sign[3]; } spaces[] = {
        { "right-anterior-superior", "RAS", { -1, -1, 1 } },
        { "left-anterior-superior", "LAS", { 1, -1, 1 } },
        { "left-posterior-superior", "LPS", { 1, 1, 1 } },
    };
    memset(sign, 0, 3 * sizeof *sign);
    for (size_t n = 0; n < sizeof spaces / sizeof spaces[0]; n++) {
        size_t ln = strlen(spaces[n].name), la = strlen(spaces[n].abbr);
        if ((strncasecmp(v, spaces[n].name, ln) == 0 &&
             (v[ln] == 0 || vw__ieq(v + ln, "-time"))) ||
            (strncasecmp(v, spaces[n].abbr, la) == 0 && (v[la] == 0 || vw__ieq(v + la, "T"))))
            memcpy(sign, spaces[n].sign, 3 * sizeof *sign);
    }
}

static int parse_field(const vw__src *src, const char *key, char *v, nrrd_hdr *h)
{
    vw_ctx *ctx = src->ctx;
    if (vw__ieq(key, "dimension")) {
        char *end;
        long d = strtol(v, &end, 10);
        if (end == v || *skip_ws(end) || d < 1 || d > NRRD_MAXDIM)
            return bad(src, "dimension", "'%s' is not a dimension in 1..16", v);
        h->dimension = (int)d;
    } else if (vw__ieq(key, "type")) {
        return parse_type(src, v, h);
    } else if (vw__ieq(key, "sizes")) {
        return parse_sizes(src, v, h);
    } else if (vw__ieq(key, "spacings")) {
        return parse_doubles(src, "spacings", v, h->spacings, &h->nspacings);
    } else if (vw__ieq(key, "space directions")) {
        return parse_dirs(src, v, h);
    } else if (vw__ieq(key, "space origin")) {
        return parse_origin(src, v, h);
    } else if (vw__ieq(key, "endian")) {
        if (vw__ieq(v, "little"))
            h->endian = 0;
        else if (vw__ieq(v, "big"))
            h->endian = 1;
        else
            return bad(src, "endian", "'%s' is neither little nor big", v);
    } else if (vw__ieq(key, "encoding")) {
        if (vw__ieq(v, "raw"))
            h->encoding = ENC_RAW;
        else if (vw__ieq(v, "gzip") || vw__ieq(v, "gz"))
            h->encoding = ENC_GZIP;
        else if (vw__ieq(v, "text") || vw__ieq(v, "txt") || vw__ieq(v, "ascii"))
            h->encoding = ENC_TEXT;
        else if (vw__ieq(v, "hex"))
            h->encoding = ENC_HEX;
        else if (vw__ieq(v, "bzip2") || vw__ieq(v, "bz2"))
            return vw__err(ctx, VW_ERR_UNSUPPORTED,
                           "reading %s: encoding: bzip2 is not supported (recompress with "
                           "'unu save -e gzip')", src->name);
        else
            return bad(src, "encoding", "unknown encoding '%s'", v);
    } else if (vw__ieq(key, "byte skip")) {
        char *end;
        errno = 0;
        long long b = strtoll(v, &end, 10);
        if (end == v || *skip_ws(end) || errno || b < -1)
            return bad(src, "byte skip", "'%s' is not -1 or a byte count", v);
        h->byte_skip = b;
    } else if (vw__ieq(key, "line skip")) {
        char *end;
        errno = 0;
        long long l = strtoll(v, &end, 10);
        if (end == v || *skip_ws(end) || errno || l < 0)
            return bad(src, "line skip", "'%s' is not a line count", v);
        h->line_skip = (size_t)l;
    } else if (vw__ieq(key, "space")) {
        vw__hint(src, "space %s", v);
        space_frame(v, h->space_sign);
    } else if (vw__ieq(key, "data file") || vw__ieq(key, "datafile")) {
        if (strncmp(v, "LIST", 4) == 0 || strchr(v, '%'))
            return vw__err(ctx, VW_ERR_UNSUPPORTED,
                           "reading %s: data file: multiple data files ('%s') are not "
                           "supported", src->name, v);
        snprintf(h->datafile, sizeof h->datafile, "%s", v);
    }
    /* other fields (kinds, labels, ...) do not affect the voxels */
    return VW_OK;
}

/* Parses the header; *data_off receives the offset just past it (== len
 * for a header without data). */
static int parse_header(const vw__src *src, nrrd_hdr *h, size_t *data_off)
{
    const char *b = (const char *)src->buf;
    size_t len = src->len, pos = 0;
    char line[NRRD_LINE];
    int first = 1;
    while (pos < len) {
        size_t next, n = vw__header_line(b, len, pos, &next);
        if (first) {
            if (n < 8 || memcmp(b + pos, "NRRD000", 7) != 0 || !isdigit((unsigned char)b[7]))
                return vw__err(src->ctx, VW_ERR_FORMAT,
                               "reading %s: not a NRRD file (magic line NRRD000N missing)",
                               src->name);
            first = 0;
            pos = next;
            continue;
        }
        if (n == 0) { /* the blank line that ends the header */
            *data_off = next;
            return VW_OK;
        }
        if (b[pos] == '#') {
            pos = next;
            continue;
        }
        if (n >= sizeof line)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: header line of %zu bytes is too long", src->name, n);
        memcpy(line, b + pos, n);
        line[n] = 0;
        if (memchr(line, 0, n))
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: header contains a NUL byte (truncated or binary?)",
                           src->name);
        pos = next;
        char *colon = strstr(line, ": ");
        char *kv = strstr(line, ":=");
        if (kv && (!colon || kv < colon))
            continue; /* key:=value pair */
        if (!colon)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: header line '%.60s' is not 'field: value'", src->name,
                           line);
        *colon = 0;
        char *v = skip_ws(colon + 2);
        for (char *e = v + strlen(v); e > v && (e[-1] == ' ' || e[-1] == '\t');)
            *--e = 0;
        int st = parse_field(src, line, v, h);
        if (st)
            return st;
    }
    if (first)
        return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: empty file", src->name);
    *data_off = len; /* a detached header may end without a blank line */
    return VW_OK;
}

/* The three axes kept: squeeze size-1 axes beyond three, pad below three. */
static int pick_axes(const vw__src *src, const nrrd_hdr *h, int axes[3])
{
    int keep[NRRD_MAXDIM], nk = 0, extra = h->dimension - 3;
    for (int a = 0; a < h->dimension; a++) {
        if (extra > 0 && h->sizes[a] == 1) {
            extra--;
            continue;
        }
        keep[nk++] = a;
    }
    if (nk > 3) {
        char dims[256] = "";
        for (int a = 0; a < h->dimension; a++)
            snprintf(dims + strlen(dims), sizeof dims - strlen(dims), "%s%zu", a ? " " : "",
                     h->sizes[a]);
        return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                       "reading %s: sizes: %d-D data (%s) has more than 3 axes of size > 1",
                       src->name, h->dimension, dims);
    }
    for (int a = 0; a < 3; a++)
        axes[a] = a < nk ? keep[a] : -1;
    return VW_OK;
}

static int check_header(const vw__src *src, const nrrd_hdr *h)
{
    vw_ctx *ctx = src->ctx;
    if (!h->dimension)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: dimension: missing", src->name);
    if (!h->type)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: type: missing", src->name);
    if (h->encoding < 0)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: encoding: missing", src->name);
    if (h->nsizes != h->dimension)
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: sizes: header says %d dimensions but sizes lists %d",
                       src->name, h->dimension, h->nsizes);
    if (h->nspacings && h->nspacings != h->dimension)
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: spacings: header says %d dimensions but spacings lists %d",
                       src->name, h->dimension, h->nspacings);
    if (h->ndirs && h->ndirs != h->dimension)
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: space directions: header says %d dimensions but %d "
                       "vectors are given", src->name, h->dimension, h->ndirs);
    if (h->endian < 0 && vw_type_size(h->type) > 1 &&
        (h->encoding == ENC_RAW || h->encoding == ENC_GZIP))
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: endian: missing (required for %s data)", src->name,
                       vw_type_name(h->type));
    if (h->byte_skip == -1 && h->encoding != ENC_RAW)
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: byte skip: -1 is only allowed with raw encoding",
                       src->name);
    return VW_OK;
}

/* Spacing of file axis a: spacings, else the direction's length, else 1. */
static int axis_spacing(const vw__src *src, const nrrd_hdr *h, int a, double *s)
{
    *s = 1.0;
    if (h->nspacings) {
        *s = h->spacings[a];
        if (h->sizes[a] == 1 && !(isfinite(*s) && *s > 0))
            *s = 1.0; /* a single sample has no meaningful spacing */
        return vw__check_spacing(src, "spacings", a, *s);
    }
    if (h->ndirs && !isnan(h->dirlen[a])) {
        *s = h->dirlen[a];
        return vw__check_spacing(src, "space directions", a, *s);
    }
    return VW_OK;
}

/* Skips `lines` newline-terminated lines of p[0..*len). */
static int skip_lines(const vw__src *src, const unsigned char **p, size_t *len, size_t lines)
{
    for (size_t l = 0; l < lines; l++) {
        const unsigned char *nl = memchr(*p, '\n', *len);
        if (!nl)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: line skip: the data has fewer than %zu lines",
                           src->name, lines);
        *len -= (size_t)(nl + 1 - *p);
        *p = nl + 1;
    }
    return VW_OK;
}

/* Stores value d in element n of the volume; integers must fit the type. */
static int put_value(vw_volume *v, size_t n, double d)
{
    static const double lo[] = { 0, 0, -128, 0, -32768, 0, -2147483648.0 };
    static const double hi[] = { 0, 255, 127, 65535, 32767, 4294967295.0, 2147483647.0 };
    if (v->type == VW_F32) {
        ((float *)v->data)[n] = (float)d;
        return 0;
    }
    if (v->type == VW_F64) {
        ((double *)v->data)[n] = d;
        return 0;
    }
    if (!(d >= lo[v->type] && d <= hi[v->type]) || d != floor(d))
        return -1;
    switch (v->type) {
    case VW_U8: ((uint8_t *)v->data)[n] = (uint8_t)d; break;
    case VW_I8: ((int8_t *)v->data)[n] = (int8_t)d; break;
    case VW_U16: ((uint16_t *)v->data)[n] = (uint16_t)d; break;
    case VW_I16: ((int16_t *)v->data)[n] = (int16_t)d; break;
    case VW_U32: ((uint32_t *)v->data)[n] = (uint32_t)d; break;
    case VW_I32: ((int32_t *)v->data)[n] = (int32_t)d; break;
    default: return -1;
    }
    return 0;
}

/* Text encoding: numbers separated by white space (or commas). */
static int read_text(const vw__src *src, vw_volume *v, const unsigned char *p, size_t len)
{
    size_t count = vw_volume_count(v), pos = 0;
    for (size_t n = 0; n < count; n++) {
        while (pos < len && (isspace(p[pos]) || p[pos] == ','))
            pos++;
        size_t t = pos;
        while (pos < len && !isspace(p[pos]) && p[pos] != ',')
            pos++;
        char tok[64], *end;
        if (pos == t)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: text data: %zu values expected, found %zu", src->name,
                           count, n);
        if (pos - t >= sizeof tok)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: text data: value %zu is not a number", src->name, n);
        memcpy(tok, p + t, pos - t);
        tok[pos - t] = 0;
        double d = strtod(tok, &end);
        if (*end || end == tok || put_value(v, n, d))
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: text data: value %zu '%s' is not a %s", src->name, n,
                           tok, vw_type_name(v->type));
    }
    return VW_OK;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    c = tolower(c);
    return c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

/* Hex encoding: two hex digits per byte, white space ignored. */
static int read_hex(const vw__src *src, vw_volume *v, const unsigned char *p, size_t len,
                    int big)
{
    size_t esize = vw_type_size(v->type), need = vw_volume_count(v) * esize, got = 0;
    unsigned char *out = v->data;
    int hiv = -1;
    for (size_t pos = 0; pos < len && got < need; pos++) {
        if (isspace(p[pos]))
            continue;
        int h = hexval(p[pos]);
        if (h < 0)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: hex data: '%c' is not a hex digit", src->name, p[pos]);
        if (hiv < 0) {
            hiv = h;
        } else {
            out[got++] = (unsigned char)(hiv << 4 | h);
            hiv = -1;
        }
    }
    if (got < need)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: hex data: expected %zu bytes, found %zu", src->name, need,
                       got);
    if (big != vw__host_big_endian())
        vw__swap(v->data, vw_volume_count(v), esize);
    return VW_OK;
}

static int read_data(const vw__src *src, const nrrd_hdr *h, vw_volume **out, const size_t dim[3],
                     const unsigned char *p, size_t len)
{
    size_t esize = vw_type_size(h->type), count, need;
    /* only a raw payload is read straight into the volume */
    int st = h->line_skip || h->encoding != ENC_RAW ? vw__src_need(src, p, len) : VW_OK;
    if (!st)
        st = skip_lines(src, &p, &len, h->line_skip);
    if (st)
        return st;
    if (!vw__mul3(dim[0], dim[1], dim[2], &count) || !vw__mul(count, esize, &need))
        return vw__err(src->ctx, VW_ERR_LIMIT,
                       "reading %s: sizes %zux%zux%zu of %s overflow the address space",
                       src->name, dim[0], dim[1], dim[2], vw_type_name(h->type));
    size_t skip = h->byte_skip > 0 ? (size_t)h->byte_skip : 0;
    if (h->encoding == ENC_RAW) {
        if (h->byte_skip == -1)
            skip = len >= need ? len - need : 0; /* the data is the file's tail */
        if (skip > len)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: byte skip: %zu is past the end of the data (%zu bytes)",
                           src->name, skip, len);
        if (len - skip < need) /* check before allocating */
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: data: %zux%zux%zu %s voxels need %zu bytes, found %zu",
                           src->name, dim[0], dim[1], dim[2], vw_type_name(h->type), need,
                           len - skip);
        st = vw__vol_alloc(src, out, dim, h->type);
        return st ? st : vw__vol_fill(src, *out, p + skip, len - skip, h->endian == 1, "data");
    }
    if (h->encoding == ENC_GZIP) {
        size_t total;
        if (!vw__add(need, skip, &total) || (st = vw__gz_plausible(src, len, total)))
            return st ? st : vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: byte skip: too large",
                                     src->name);
        if ((st = vw__vol_alloc(src, out, dim, h->type)))
            return st;
        vw__gz gz;
        if ((st = vw__gz_open(&gz, src, p, len)))
            return st;
        st = vw__gz_skip(&gz, skip, "byte skip");
        if (!st)
            st = vw__gz_read(&gz, (*out)->data, need, "gzip data");
        if (!st)
            st = vw__gz_finish(&gz, "gzip data");
        vw__gz_close(&gz);
        if (!st && h->endian != vw__host_big_endian())
            vw__swap((*out)->data, count, esize);
        return st;
    }
    if (skip > len)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: byte skip: %zu is past the end of the data", src->name, skip);
    /* text: at least one byte per value plus a separator */
    if ((len - skip) / 2 + 1 < count && h->encoding == ENC_TEXT)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: text data: %zu bytes cannot hold %zu values", src->name,
                       len - skip, count);
    if (h->encoding == ENC_HEX && (len - skip) / 2 < need)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: hex data: %zu bytes cannot hold %zu bytes", src->name,
                       len - skip, need);
    if ((st = vw__vol_alloc(src, out, dim, h->type)))
        return st;
    if (h->encoding == ENC_TEXT)
        return read_text(src, *out, p + skip, len - skip);
    return read_hex(src, *out, p + skip, len - skip, h->endian == 1);
}

/* The frame of the kept axes when the space is a patient space and each
 * kept axis has a direction (a padded axis of a 2-D image: the normal of
 * the other two); the orientation warns about an oblique one. */
static int patient_frame(const nrrd_hdr *h, const int axes[3], vw_volume *vol)
{
    double dir[3][3];
    int missing = -1;
    if (!h->space_sign[0] || !h->ndirs)
        return 0;
    for (int a = 0; a < 3; a++) {
        if (axes[a] < 0 || isnan(h->dirlen[axes[a]])) {
            if (missing >= 0)
                return 0;
            missing = a;
            continue;
        }
        for (int c = 0; c < 3; c++)
            dir[a][c] = h->space_sign[c] * h->dirvec[axes[a]][c];
    }
    if (missing >= 0) {
        const double *u = dir[(missing + 1) % 3], *w = dir[(missing + 2) % 3];
        dir[missing][0] = u[1] * w[2] - u[2] * w[1];
        dir[missing][1] = u[2] * w[0] - u[0] * w[2];
        dir[missing][2] = u[0] * w[1] - u[1] * w[0];
    }
    return vw__orient_set_dirs(vol, (const double (*)[3])dir, "NRRD space directions");
}

int vw__read_nrrd(const vw__src *src, vw_volume **out)
{
    nrrd_hdr h;
    memset(&h, 0, sizeof h);
    h.endian = -1;
    h.encoding = -1;
    size_t off = 0;
    static const char *const header_end[] = { "\n\n", "\n\r\n", NULL };
    int st = vw__src_header(src, header_end);
    if (!st)
        st = parse_header(src, &h, &off);
    if (!st)
        st = check_header(src, &h);
    int axes[3];
    if (!st)
        st = pick_axes(src, &h, axes);
    if (st)
        return st;
    size_t dim[3];
    double sp[3];
    int aligned = 1;
    for (int a = 0; a < 3; a++) {
        dim[a] = axes[a] < 0 ? 1 : h.sizes[axes[a]];
        sp[a] = 1.0;
        if (axes[a] >= 0 && (st = axis_spacing(src, &h, axes[a], &sp[a])))
            return st;
        if (axes[a] >= 0 && h.ndirs && !h.axis_aligned[axes[a]])
            aligned = 0;
    }
    if (h.datafile[0]) {
        unsigned char *data;
        size_t len;
        if ((st = vw__read_detached(src, "data file", h.datafile, &data, &len)))
            return st;
        st = read_data(src, &h, out, dim, data, len);
        vw__free(src->ctx, data);
    } else {
        if (off >= src->len && src->len && src->buf[src->len - 1] != '\n')
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: truncated header (no blank line before the data)",
                           src->name);
        st = read_data(src, &h, out, dim, src->buf + off, src->len - off);
    }
    if (!st) {
        memcpy((*out)->spacing, sp, sizeof sp);
        /* a patient space's origin goes to LPS like its directions; any
         * other space's is taken as it is */
        for (int c = 0; c < 3; c++)
            (*out)->origin[c] = (h.space_sign[0] ? h.space_sign[c] : 1) * h.origin[c];
        /* a patient frame's obliqueness is the orientation's to report */
        if (!patient_frame(&h, axes, *out) && !aligned)
            vw__warn(src->ctx, "%s: space directions are not axis-aligned; the volume is "
                     "read unrotated, with the length of each direction as spacing",
                     src->name);
    }
    return st;
}
