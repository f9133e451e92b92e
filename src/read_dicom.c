/* read_dicom.c - DICOM series (one file per slice) as a volume.
 *
 * Why our own parser: Debian 12's OpenImageIO 2.4 reads DICOM through
 * DCMTK, but it hands out the *rendered* pixel values (DicomImage output
 * data, rescaled to the output range, with an odd 18-bit depth for 16-bit
 * CT) and drops every DS element, so Image Position (Patient), Image
 * Orientation (Patient), Pixel Spacing and Rescale Slope / Intercept are
 * not available through it.  Ordering slices and getting Hounsfield units
 * needs exactly those.  The uncompressed little-endian encodings are a
 * small, well-documented part of DICOM PS3.5 (sections 7.1 and A.1-A.2),
 * so this file parses them directly and needs no dependency; compressed
 * transfer syntaxes are refused by name.
 *
 * Two passes: headers of every file first (kept small: numbers and the
 * UID), then after sorting, the pixel data file by file into the volume. */
#include "read_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* What we keep of one file. */
typedef struct dcm_info {
    const char *path;   /* not owned */
    char uid[68];       /* SeriesInstanceUID (64 chars max) */
    char desc[68];      /* SeriesDescription, truncated */
    int explicit_vr;
    int rows, cols, bits_alloc, bits_stored, is_signed, spp, frames;
    int has_pos, has_orient, has_spacing, instance;
    double pos[3], orient[6], spacing[2], slope, intercept;
    double d;           /* position along the slice normal */
    size_t pixel_off, pixel_len;
    int have_pixels;
    long raw_min, raw_max; /* range of the stored values (pass one) */
    char syntax[68];    /* TransferSyntaxUID */
} dcm_info;

int vw__is_dicom(const char *path)
{
    size_t n = strlen(path);
    if (n > 4 && strcasecmp(path + n - 4, ".dcm") == 0)
        return 1;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return 0;
    unsigned char b[132];
    size_t got = fread(b, 1, sizeof b, fp);
    fclose(fp);
    return vw__dicom_probe(b, got);
}

int vw__dicom_probe(const unsigned char *head, size_t len)
{
    return len >= 132 && memcmp(head + 128, "DICM", 4) == 0;
}

/* VRs whose explicit encoding has 2 reserved bytes and a 32-bit length
 * (PS3.5 7.1.2). */
static int long_vr(const unsigned char *vr)
{
    static const char *const v[] = { "OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV",
                                     "UC", "UN", "UR", "UT", "UV", NULL };
    for (int i = 0; v[i]; i++)
        if (vr[0] == (unsigned char)v[i][0] && vr[1] == (unsigned char)v[i][1])
            return 1;
    return 0;
}

/* A string value without its padding (space or NUL). */
static void get_string(char *dst, size_t cap, const unsigned char *p, size_t len)
{
    size_t n = len < cap - 1 ? len : cap - 1;
    memcpy(dst, p, n);
    dst[n] = 0;
    while (n > 0 && (dst[n - 1] == ' ' || dst[n - 1] == 0))
        dst[--n] = 0;
    size_t s = 0;
    while (dst[s] == ' ')
        s++;
    memmove(dst, dst + s, n - s + 1);
}

/* Decimal String values separated by backslashes: returns how many of the
 * `want` values were read (all must parse and be finite). */
static int get_ds(const unsigned char *p, size_t len, double *out, int want)
{
    char buf[256];
    get_string(buf, sizeof buf, p, len);
    char *s = buf;
    int n = 0;
    while (n < want) {
        char *end;
        double v = strtod(s, &end);
        if (end == s || !isfinite(v))
            return n;
        while (*end == ' ')
            end++;
        out[n++] = v;
        if (*end != '\\')
            break;
        s = end + 1;
    }
    return n;
}

typedef struct cursor {
    const unsigned char *buf;
    size_t len, pos;
    int explicit_vr;
} cursor;

/* One element header: tag, VR (explicit only) and value length. */
static int next_element(cursor *c, unsigned *group, unsigned *elem, char vr[3], uint32_t *vlen)
{
    if (c->len - c->pos < 8)
        return 0;
    const unsigned char *p = c->buf + c->pos;
    *group = vw__get16(p, 0);
    *elem = vw__get16(p + 2, 0);
    vr[0] = vr[1] = vr[2] = 0;
    /* item and delimitation tags never carry a VR (PS3.5 7.5) */
    if (c->explicit_vr && *group != 0xFFFE) {
        vr[0] = (char)p[4];
        vr[1] = (char)p[5];
        if (long_vr(p + 4)) {
            if (c->len - c->pos < 12)
                return 0;
            *vlen = vw__get32(p + 8, 0);
            c->pos += 12;
        } else {
            *vlen = vw__get16(p + 6, 0);
            c->pos += 8;
        }
    } else {
        *vlen = vw__get32(p + 4, 0);
        c->pos += 8;
    }
    return 1;
}

/* Skips a value of undefined length: a sequence of items (each of defined
 * or undefined length) up to its delimitation item.  `depth` bounds the
 * nesting so that a hostile file cannot exhaust the stack. */
static int skip_undefined(cursor *c, int depth)
{
    if (depth > 16)
        return 0;
    unsigned g, e;
    char vr[3];
    uint32_t len;
    while (next_element(c, &g, &e, vr, &len)) {
        if (g == 0xFFFE && (e == 0xE0DD || e == 0xE00D))
            return 1; /* end of this sequence or item */
        if (len == 0xFFFFFFFFu) {
            if (!skip_undefined(c, depth + 1))
                return 0;
        } else {
            if (g == 0xFFFE && e == 0xE000)
                continue; /* a defined-length item: walk into its elements */
            if (len > c->len - c->pos)
                return 0;
            c->pos += len;
        }
    }
    return 0;
}

static void take_element(dcm_info *d, unsigned g, unsigned e, const unsigned char *v,
                         uint32_t len, size_t off)
{
    double x[6];
    char s[32];
    uint32_t tag = (uint32_t)g << 16 | e;
    switch (tag) {
    case 0x0008103E: get_string(d->desc, sizeof d->desc, v, len); break;
    case 0x0020000E: get_string(d->uid, sizeof d->uid, v, len); break;
    case 0x00200013:
        get_string(s, sizeof s, v, len);
        d->instance = atoi(s);
        break;
    case 0x00200032:
        if (get_ds(v, len, x, 3) == 3) {
            memcpy(d->pos, x, sizeof d->pos);
            d->has_pos = 1;
        }
        break;
    case 0x00200037:
        if (get_ds(v, len, x, 6) == 6) {
            memcpy(d->orient, x, sizeof d->orient);
            d->has_orient = 1;
        }
        break;
    case 0x00280002: if (len >= 2) d->spp = (int)vw__get16(v, 0); break;
    case 0x00280008:
        get_string(s, sizeof s, v, len);
        d->frames = atoi(s);
        break;
    case 0x00280010: if (len >= 2) d->rows = (int)vw__get16(v, 0); break;
    case 0x00280011: if (len >= 2) d->cols = (int)vw__get16(v, 0); break;
    case 0x00280030:
        if (get_ds(v, len, x, 2) == 2 && x[0] > 0 && x[1] > 0) {
            d->spacing[0] = x[0];
            d->spacing[1] = x[1];
            d->has_spacing = 1;
        }
        break;
    case 0x00280100: if (len >= 2) d->bits_alloc = (int)vw__get16(v, 0); break;
    case 0x00280101: if (len >= 2) d->bits_stored = (int)vw__get16(v, 0); break;
    case 0x00280103: if (len >= 2) d->is_signed = vw__get16(v, 0) == 1; break;
    case 0x00281052: if (get_ds(v, len, x, 1) == 1) d->intercept = x[0]; break;
    case 0x00281053: if (get_ds(v, len, x, 1) == 1) d->slope = x[0]; break;
    case 0x7FE00010:
        d->pixel_off = off;
        d->pixel_len = len;
        d->have_pixels = 1;
        break;
    default: break;
    }
}

/* Parses the file meta group (always explicit VR little endian) and the
 * data set.  Writes one message naming the file on failure. */
static int parse(vw_ctx *ctx, dcm_info *d, const unsigned char *buf, size_t len)
{
    cursor c = { buf, len, 0, 1 };
    unsigned g, e;
    char vr[3];
    uint32_t vlen;
    d->slope = 1.0;
    d->intercept = 0.0;
    d->spp = 1;
    d->frames = 1;
    if (len >= 132 && memcmp(buf + 128, "DICM", 4) == 0) {
        c.pos = 132;
        while (c.len - c.pos >= 8 && vw__get16(buf + c.pos, 0) == 0x0002) {
            if (!next_element(&c, &g, &e, vr, &vlen) || vlen > c.len - c.pos)
                return vw__err(ctx, VW_ERR_FORMAT, "reading %s: truncated file meta header",
                               d->path);
            if (e == 0x0010)
                get_string(d->syntax, sizeof d->syntax, buf + c.pos, vlen);
            c.pos += vlen;
        }
    } else {
        /* no preamble (old files): implicit VR little endian from byte 0 */
        snprintf(d->syntax, sizeof d->syntax, "1.2.840.10008.1.2");
    }
    if (strcmp(d->syntax, "1.2.840.10008.1.2") == 0)
        c.explicit_vr = 0;
    else if (strcmp(d->syntax, "1.2.840.10008.1.2.1") == 0)
        c.explicit_vr = 1;
    else
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: transfer syntax %s not supported "
                       "(only uncompressed little endian: 1.2.840.10008.1.2 and .1.2.1)",
                       d->path, d->syntax[0] ? d->syntax : "(missing)");
    d->explicit_vr = c.explicit_vr;
    while (next_element(&c, &g, &e, vr, &vlen)) {
        if (vlen == 0xFFFFFFFFu) {
            if (g == 0x7FE0 && e == 0x0010)
                return vw__err(ctx, VW_ERR_UNSUPPORTED,
                               "reading %s: encapsulated pixel data not supported", d->path);
            if (!skip_undefined(&c, 0))
                return vw__err(ctx, VW_ERR_FORMAT, "reading %s: unterminated sequence in "
                               "element (%04X,%04X)", d->path, g, e);
            continue;
        }
        if (vlen > c.len - c.pos)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: element (%04X,%04X) of %u bytes "
                           "runs past the end of the file (%zu bytes)", d->path, g, e,
                           (unsigned)vlen, len);
        take_element(d, g, e, buf + c.pos, vlen, c.pos);
        c.pos += vlen;
        if (d->have_pixels)
            break;
    }
    return VW_OK;
}

/* Header checks for one slice: what this reader can turn into a volume. */
static int check_slice(vw_ctx *ctx, const dcm_info *d)
{
    if (!d->have_pixels)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: no Pixel Data element", d->path);
    if (d->rows < 1 || d->cols < 1)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: Rows %d / Columns %d invalid", d->path,
                       d->rows, d->cols);
    if (d->spp != 1)
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: %d samples per pixel (color) not "
                       "supported", d->path, d->spp);
    if (d->frames != 1)
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: multi-frame file (%d frames) not "
                       "supported", d->path, d->frames);
    if (d->bits_alloc != 8 && d->bits_alloc != 16)
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: Bits Allocated %d not supported "
                       "(8 or 16)", d->path, d->bits_alloc);
    if (d->bits_stored < 1 || d->bits_stored > d->bits_alloc)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: Bits Stored %d with Bits Allocated %d",
                       d->path, d->bits_stored, d->bits_alloc);
    if (!isfinite(d->slope) || d->slope == 0 || !isfinite(d->intercept))
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: Rescale Slope %g / Intercept %g "
                       "invalid", d->path, d->slope, d->intercept);
    size_t need = (size_t)d->rows * (size_t)d->cols * (size_t)(d->bits_alloc / 8);
    if (d->pixel_len < need)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: Pixel Data has %zu bytes, %dx%d of %d "
                       "bits need %zu", d->path, d->pixel_len, d->cols, d->rows,
                       d->bits_alloc, need);
    return VW_OK;
}

static void raw_range(dcm_info *d, const unsigned char *px);

static int read_header(vw_ctx *ctx, dcm_info *d)
{
    unsigned char *buf;
    size_t len;
    int st = vw__read_file(ctx, d->path, &buf, &len, 0);
    if (st)
        return st;
    st = parse(ctx, d, buf, len);
    if (!st && d->have_pixels) {
        st = check_slice(ctx, d);
        if (!st)
            raw_range(d, buf + d->pixel_off);
    }
    vw__free(ctx, buf);
    return st;
}

static int cmp_d(const void *a, const void *b)
{
    const dcm_info *x = *(dcm_info *const *)a, *y = *(dcm_info *const *)b;
    return x->d < y->d ? -1 : x->d > y->d ? 1 : 0;
}

/* "found 2 series in DIR: UID (N slices, "desc"), ...": VW_ERR_ARG. */
static int series_error(vw_ctx *ctx, const char *spec, dcm_info *info, size_t n,
                        const char *wanted)
{
    char msg[VW_ERRLEN];
    size_t used = 0, nseries = 0;
    msg[0] = 0;
    for (size_t i = 0; i < n; i++) {
        int seen = !info[i].have_pixels;
        for (size_t j = 0; j < i && !seen; j++)
            seen = strcmp(info[j].uid, info[i].uid) == 0;
        if (seen)
            continue;
        size_t count = 0;
        for (size_t j = i; j < n; j++)
            count += info[j].have_pixels && strcmp(info[j].uid, info[i].uid) == 0;
        nseries++;
        if (used < sizeof msg - 1)
            used += (size_t)snprintf(msg + used, sizeof msg - used, "%s%s (%zu slice%s%s%s%s)",
                                     nseries > 1 ? ", " : "", info[i].uid[0] ? info[i].uid
                                     : "(no UID)", count, count == 1 ? "" : "s",
                                     info[i].desc[0] ? ", \"" : "", info[i].desc,
                                     info[i].desc[0] ? "\"" : "");
    }
    if (wanted)
        return vw__err(ctx, VW_ERR_ARG, "reading %s: no series %s; the series are: %s", spec,
                       wanted, msg);
    return vw__err(ctx, VW_ERR_ARG, "reading %s: %zu series found, choose one with --series "
                   "UID: %s", spec, nseries, msg);
}

/* Orders the slices along the normal n = row x column direction and
 * derives the slice spacing; refuses what it cannot represent as a
 * regular grid (tilted / sheared stacks, duplicate or uneven positions). */
static int order_slices(vw_ctx *ctx, const char *spec, dcm_info **s, size_t n, double *dz)
{
    const double *o = s[0]->orient;
    double nrm[3] = { o[1] * o[5] - o[2] * o[4], o[2] * o[3] - o[0] * o[5],
                      o[0] * o[4] - o[1] * o[3] };
    double len = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    *dz = 0;
    if (!s[0]->has_orient || len < 1e-6) {
        nrm[0] = nrm[1] = 0;
        nrm[2] = len = 1;
    }
    for (int a = 0; a < 3; a++)
        nrm[a] /= len;
    for (size_t k = 0; k < n; k++) {
        for (int a = 0; a < 6 && s[k]->has_orient && s[0]->has_orient; a++)
            if (fabs(s[k]->orient[a] - o[a]) > 1e-4)
                return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: slices %s and %s have "
                               "different Image Orientation (Patient)", spec, s[0]->path,
                               s[k]->path);
        s[k]->d = s[k]->pos[0] * nrm[0] + s[k]->pos[1] * nrm[1] + s[k]->pos[2] * nrm[2];
    }
    qsort(s, n, sizeof *s, cmp_d);
    if (n < 2)
        return VW_OK;
    double mean = (s[n - 1]->d - s[0]->d) / (double)(n - 1);
    for (size_t k = 1; k < n; k++) {
        double step = s[k]->d - s[k - 1]->d;
        if (step < 1e-6 * (1 + fabs(mean)))
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: slices %s and %s are at the same "
                           "position (several acquisitions in one series?)", spec,
                           s[k - 1]->path, s[k]->path);
        if (fabs(step - mean) > 0.01 * mean + 1e-4)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: uneven slice spacing: %g between "
                           "%s and %s, %g on average (missing slice?)", spec, step,
                           s[k - 1]->path, s[k]->path, mean);
        /* the offset across the normal must not grow: no gantry tilt */
        double off[3], across = 0;
        for (int a = 0; a < 3; a++) {
            off[a] = s[k]->pos[a] - s[0]->pos[a] - (s[k]->d - s[0]->d) * nrm[a];
            across += off[a] * off[a];
        }
        if (sqrt(across) > 0.01 * mean * (double)k + 1e-3)
            return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: slice positions do not lie "
                           "along the slice normal (gantry tilt or sheared stack; no tilt "
                           "correction): %s is %g off the line", spec, s[k]->path,
                           sqrt(across));
    }
    *dz = mean;
    return VW_OK;
}

static int cmp_instance(const void *a, const void *b)
{
    const dcm_info *x = *(dcm_info *const *)a, *y = *(dcm_info *const *)b;
    return (x->instance > y->instance) - (x->instance < y->instance);
}

/* Stored value p of a slice: masked to Bits Stored (the bits above may
 * hold an overlay) and sign-extended when Pixel Representation is 1. */
static long raw_sample(const dcm_info *d, const unsigned char *px, size_t p)
{
    int b = d->bits_stored;
    long raw = d->bits_alloc == 8 ? px[p] : (long)vw__get16(px + 2 * p, 0);
    raw &= b >= 16 ? 0xFFFFL : (1L << b) - 1;
    if (d->is_signed && (raw & (1L << (b - 1))))
        raw -= 1L << b;
    return raw;
}

/* The range of the stored values (what decides the output type). */
static void raw_range(dcm_info *d, const unsigned char *px)
{
    size_t np = (size_t)d->rows * (size_t)d->cols;
    d->raw_min = d->raw_max = raw_sample(d, px, 0);
    for (size_t p = 1; p < np; p++) {
        long v = raw_sample(d, px, p);
        if (v < d->raw_min)
            d->raw_min = v;
        if (v > d->raw_max)
            d->raw_max = v;
    }
}

/* Copies one slice's stored values into the volume as rescaled values of
 * the output type (the stored values themselves without rescale). */
static void copy_pixels(const dcm_info *d, const unsigned char *px, vw_volume *v, size_t k)
{
    size_t np = (size_t)d->rows * (size_t)d->cols;
    for (size_t p = 0; p < np; p++) {
        long raw = raw_sample(d, px, p);
        double val = d->slope * (double)raw + d->intercept;
        size_t n = k * np + p;
        switch (v->type) {
        case VW_U8: ((uint8_t *)v->data)[n] = (uint8_t)raw; break;
        case VW_I8: ((int8_t *)v->data)[n] = (int8_t)raw; break;
        case VW_U16: ((uint16_t *)v->data)[n] = (uint16_t)raw; break;
        case VW_I16: ((int16_t *)v->data)[n] = (int16_t)lround(val); break;
        default: ((float *)v->data)[n] = (float)val; break;
        }
    }
}

/* The output type: the stored type without rescale; i16 when every
 * rescaled stored value is an integer within int16 (CT: slope 1,
 * intercept -1024); else f32. */
static vw_type output_type(dcm_info **s, size_t n)
{
    int rescaled = 0, integral = 1;
    double lo = 0, hi = 0;
    for (size_t k = 0; k < n; k++) {
        const dcm_info *d = s[k];
        double a = d->slope * (double)d->raw_min + d->intercept;
        double b = d->slope * (double)d->raw_max + d->intercept;
        if (k == 0 || fmin(a, b) < lo)
            lo = fmin(a, b);
        if (k == 0 || fmax(a, b) > hi)
            hi = fmax(a, b);
        rescaled |= d->slope != 1 || d->intercept != 0;
        integral &= d->slope == floor(d->slope) && d->intercept == floor(d->intercept);
    }
    if (!rescaled) {
        if (s[0]->bits_alloc == 8)
            return s[0]->is_signed ? VW_I8 : VW_U8;
        return s[0]->is_signed ? VW_I16 : VW_U16;
    }
    return integral && lo >= -32768 && hi <= 32767 ? VW_I16 : VW_F32;
}

static int same_shape(vw_ctx *ctx, const char *spec, dcm_info **s, size_t n)
{
    for (size_t k = 1; k < n; k++)
        if (s[k]->rows != s[0]->rows || s[k]->cols != s[0]->cols ||
            s[k]->bits_alloc != s[0]->bits_alloc || s[k]->is_signed != s[0]->is_signed)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: slice %s is %dx%d of %d bits%s, "
                           "but %s is %dx%d of %d bits%s: all slices must match", spec,
                           s[k]->path, s[k]->cols, s[k]->rows, s[k]->bits_alloc,
                           s[k]->is_signed ? " signed" : "", s[0]->path, s[0]->cols,
                           s[0]->rows, s[0]->bits_alloc, s[0]->is_signed ? " signed" : "");
    return VW_OK;
}

static int build_volume(vw_ctx *ctx, vw_volume **out, const char *spec, dcm_info **s,
                        size_t n, const vw_stack_opts *o)
{
    double dz = 0;
    int st = same_shape(ctx, spec, s, n);
    int positioned = 1;
    for (size_t k = 0; k < n; k++)
        positioned &= s[k]->has_pos;
    if (!st && positioned) {
        st = order_slices(ctx, spec, s, n, &dz);
    } else if (!st) {
        qsort(s, n, sizeof *s, cmp_instance);
        if (n > 1 && !(o->spacing[2] > 0))
            vw__warn(ctx, "reading %s: no Image Position (Patient): slices ordered by "
                     "Instance Number, slice spacing 1 (give the spacing to override)", spec);
    }
    if (st)
        return st;
    size_t dim[3] = { (size_t)s[0]->cols, (size_t)s[0]->rows, n };
    vw_volume *v;
    st = vw_volume_new(ctx, &v, dim, output_type(s, n));
    if (st)
        return vw__err_prefix(ctx, "reading %s", spec);
    for (size_t k = 0; !st && k < n; k++) {
        unsigned char *buf;
        size_t len;
        st = vw__read_file(ctx, s[k]->path, &buf, &len, 0);
        if (st)
            break;
        /* the file was parsed in pass one; it must not have changed since */
        if (s[k]->pixel_off + s[k]->pixel_len > len)
            st = vw__err(ctx, VW_ERR_IO, "reading %s: file changed while reading", s[k]->path);
        else
            copy_pixels(s[k], buf + s[k]->pixel_off, v, k);
        vw__free(ctx, buf);
    }
    if (st) {
        vw_volume_free(v);
        return st;
    }
    double meta[3] = { s[0]->has_spacing ? s[0]->spacing[1] : 1.0,
                       s[0]->has_spacing ? s[0]->spacing[0] : 1.0, dz > 0 ? dz : 1.0 };
    for (int a = 0; a < 3; a++)
        v->spacing[a] = o->spacing[a] > 0 ? o->spacing[a] : meta[a];
    snprintf(v->format, sizeof v->format, "dicom");
    *out = v;
    return VW_OK;
}

int vw__dicom_read_list(vw_ctx *ctx, vw_volume **out, const char *spec, char **paths,
                        size_t n, const vw_stack_opts *o)
{
    *out = NULL;
    dcm_info *info = vw__calloc(ctx, n, sizeof *info);
    dcm_info **sel = vw__calloc(ctx, n, sizeof *sel);
    int st = info && sel ? VW_OK : ctx->status;
    for (size_t i = 0; !st && i < n; i++) {
        info[i].path = paths[i];
        st = read_header(ctx, &info[i]);
    }
    size_t ns = 0;
    if (!st) {
        const char *want = o->series;
        for (size_t i = 0; !want && i < n; i++)
            if (info[i].have_pixels)
                want = info[i].uid;
        if (!want)
            want = info[0].uid;
        size_t nimg = 0;
        /* files without pixel data (DICOMDIR, reports) are not slices */
        for (size_t i = 0; i < n; i++) {
            nimg += info[i].have_pixels;
            if (info[i].have_pixels && strcmp(info[i].uid, want) == 0)
                sel[ns++] = &info[i];
        }
        if (ns == 0 || (!o->series && ns != nimg))
            st = series_error(ctx, spec, info, n, o->series);
    }
    if (!st)
        st = build_volume(ctx, out, spec, sel, ns, o);
    vw__free(ctx, info);
    vw__free(ctx, sel);
    return st;
}

int vw_dicom_read(vw_ctx *ctx, vw_volume **out, const char *spec, const vw_stack_opts *opts)
{
    vw_stack_opts def;
    char **paths;
    size_t n;
    *out = NULL;
    if (!opts) {
        vw_stack_opts_init(&def);
        opts = &def;
    }
    int st = vw__paths_list(ctx, spec, vw__is_dicom, &paths, &n);
    if (st)
        return st;
    st = vw__dicom_read_list(ctx, out, spec, paths, n, opts);
    vw__paths_free(ctx, paths, n);
    return st;
}
