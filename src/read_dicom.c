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
 * UID), then after sorting, the pixel data file by file into the volume.
 *
 * A folder is rarely one series: PACS exports add scouts, reports,
 * structure sets and compressed series.  So a file's problem is not an
 * error by itself: pass one notes it with the file, files are grouped by
 * series, and only a problem in the series that is read stops the read.
 * Everything else is skipped and summed up in one warning. */
#include "orient.h"
#include "read_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* What a file is to the series reader. */
enum {
    DCM_IMAGE,    /* a slice, or meant to be one (see status) */
    DCM_OTHER,    /* parsed, no image in it: a report, a structure set */
    DCM_UNPARSED, /* a transfer syntax whose data set this parser cannot
                     read (deflate, big endian): its series is unknown */
};

/* What we keep of one file. */
typedef struct dcm_info {
    const char *path;   /* not owned */
    char uid[68];       /* SeriesInstanceUID (64 chars max) */
    char desc[68];      /* SeriesDescription, truncated */
    char sop[68];       /* SOP Class UID (data set, else file meta) */
    int kind;           /* DCM_* */
    int status;         /* VW_OK, or why it cannot be a slice: */
    char why[200];      /* the problem, without the file name */
    int cut;            /* the data set ended early: damaged file */
    int compressed;     /* encapsulated pixel data (JPEG, RLE ...) */
    size_t series;      /* DCM_IMAGE: index of its series */
    const char *const *label; /* DCM_OTHER: what it is (other_label) */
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

static int dcm_extension(const char *path)
{
    size_t n = strlen(path);
    return n > 4 && strcasecmp(path + n - 4, ".dcm") == 0;
}

int vw__is_dicom(const char *path)
{
    if (dcm_extension(path))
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

/* An Integer String value, clamped to int. */
static int get_is(const unsigned char *p, size_t len)
{
    char s[32];
    get_string(s, sizeof s, p, len);
    long v = strtol(s, NULL, 10);
    return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int)v;
}

/* Notes why file d cannot be a slice; the message is written only if the
 * file turns out to matter (see vw__dicom_read_list). */
__attribute__((format(printf, 3, 4)))
static int bad(dcm_info *d, int status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(d->why, sizeof d->why, fmt, ap);
    va_end(ap);
    d->status = status;
    return status;
}

/* Names of the transfer syntaxes a user may meet (PS3.6 Annex A). */
static const char *syntax_name(const char *uid)
{
    static const char *const t[][2] = {
        { "1.2.840.10008.1.2.1.99", "deflated explicit VR little endian" },
        { "1.2.840.10008.1.2.2", "explicit VR big endian" },
        { "1.2.840.10008.1.2.4.50", "JPEG baseline" },
        { "1.2.840.10008.1.2.4.51", "JPEG extended" },
        { "1.2.840.10008.1.2.4.57", "JPEG lossless" },
        { "1.2.840.10008.1.2.4.70", "JPEG lossless" },
        { "1.2.840.10008.1.2.4.80", "JPEG-LS lossless" },
        { "1.2.840.10008.1.2.4.81", "JPEG-LS near-lossless" },
        { "1.2.840.10008.1.2.4.90", "JPEG 2000 lossless" },
        { "1.2.840.10008.1.2.4.91", "JPEG 2000" },
        { "1.2.840.10008.1.2.4.92", "JPEG 2000 multi-component lossless" },
        { "1.2.840.10008.1.2.4.93", "JPEG 2000 multi-component" },
        { "1.2.840.10008.1.2.4.201", "HTJ2K lossless" },
        { "1.2.840.10008.1.2.4.202", "HTJ2K lossless RPCL" },
        { "1.2.840.10008.1.2.4.203", "HTJ2K" },
        { "1.2.840.10008.1.2.5", "RLE lossless" },
    };
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++)
        if (strcmp(uid, t[i][0]) == 0)
            return t[i][1];
    return strncmp(uid, "1.2.840.10008.1.2.4.", 20) == 0 ? "compressed" : NULL;
}

/* Syntaxes whose data set is explicit VR little endian and whose Pixel
 * Data alone is encapsulated (PS3.5 A.4): the header still parses. */
static int is_encapsulated_syntax(const char *uid)
{
    return strncmp(uid, "1.2.840.10008.1.2.4.", 20) == 0 ||
           strcmp(uid, "1.2.840.10008.1.2.5") == 0;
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
    uint32_t tag = (uint32_t)g << 16 | e;
    switch (tag) {
    case 0x00080016: get_string(d->sop, sizeof d->sop, v, len); break;
    case 0x0008103E: get_string(d->desc, sizeof d->desc, v, len); break;
    case 0x0020000E: get_string(d->uid, sizeof d->uid, v, len); break;
    case 0x00200013: d->instance = get_is(v, len); break;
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
    case 0x00280008: d->frames = get_is(v, len); break;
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
 * data set up to Pixel Data.  A problem is noted in d (see bad). */
static void parse(dcm_info *d, const unsigned char *buf, size_t len)
{
    cursor c = { buf, len, 0, 1 };
    unsigned g, e;
    char vr[3];
    uint32_t vlen;
    d->slope = 1.0;
    d->intercept = 0.0;
    d->spp = 1;
    d->frames = 1;
    d->kind = DCM_IMAGE;
    if (len >= 132 && memcmp(buf + 128, "DICM", 4) == 0) {
        c.pos = 132;
        while (c.len - c.pos >= 8 && vw__get16(buf + c.pos, 0) == 0x0002) {
            if (!next_element(&c, &g, &e, vr, &vlen) || vlen > c.len - c.pos) {
                d->cut = 1;
                bad(d, VW_ERR_FORMAT, "truncated file meta header (cut short?)");
                return;
            }
            if (e == 0x0010)
                get_string(d->syntax, sizeof d->syntax, buf + c.pos, vlen);
            else if (e == 0x0002)
                get_string(d->sop, sizeof d->sop, buf + c.pos, vlen);
            c.pos += vlen;
        }
    } else {
        /* no preamble (old files): implicit VR little endian from byte 0 */
        snprintf(d->syntax, sizeof d->syntax, "1.2.840.10008.1.2");
    }
    const char *name = syntax_name(d->syntax);
    if (strcmp(d->syntax, "1.2.840.10008.1.2") == 0) {
        c.explicit_vr = 0;
    } else if (strcmp(d->syntax, "1.2.840.10008.1.2.1") == 0) {
        c.explicit_vr = 1;
    } else if (is_encapsulated_syntax(d->syntax)) {
        c.explicit_vr = 1;
        d->compressed = 1;
    } else {
        d->kind = DCM_UNPARSED;
        bad(d, VW_ERR_UNSUPPORTED, "transfer syntax %s%s%s%s not supported",
            d->syntax[0] ? d->syntax : "(missing)", name ? " (" : "", name ? name : "",
            name ? ")" : "");
        return;
    }
    d->explicit_vr = c.explicit_vr;
    while (next_element(&c, &g, &e, vr, &vlen)) {
        if (vlen == 0xFFFFFFFFu) {
            if (g == 0x7FE0 && e == 0x0010) {
                /* encapsulated: the fragments are not parsed */
                d->have_pixels = 1;
                if (!d->compressed)
                    bad(d, VW_ERR_FORMAT, "encapsulated Pixel Data in the uncompressed "
                        "transfer syntax %s", d->syntax);
                return;
            }
            if (!skip_undefined(&c, 0)) {
                d->cut = 1;
                bad(d, VW_ERR_FORMAT, "unterminated sequence in element (%04X,%04X) (cut "
                    "short?)", g, e);
                return;
            }
            continue;
        }
        if (vlen > c.len - c.pos) {
            d->cut = 1;
            bad(d, VW_ERR_FORMAT, "element (%04X,%04X) of %u bytes runs past the end of the "
                "file (%zu bytes; cut short?)", g, e, (unsigned)vlen, len);
            return;
        }
        take_element(d, g, e, buf + c.pos, vlen, c.pos);
        c.pos += vlen;
        if (d->have_pixels)
            break;
    }
    if (!d->have_pixels && c.pos < c.len) {
        d->cut = 1;
        bad(d, VW_ERR_FORMAT, "the file ends inside an element header at byte %zu (cut "
            "short?)", c.pos);
    }
}

/* SOP classes of images (PS3.4 B.5: the storage classes under
 * 1.2.840.10008.5.1.4.1.1): CR, CT, MR, US, secondary capture, XA, NM,
 * VL, PET, RT Image and Dose, with their enhanced variants. */
static int image_sop_class(const char *sop)
{
    static const char root[] = "1.2.840.10008.5.1.4.1.1.";
    if (strncmp(sop, root, sizeof root - 1) != 0)
        return 0;
    char *end;
    long a = strtol(sop + sizeof root - 1, &end, 10);
    if (a == 481)
        return *end == '.' && (end[1] == '1' || end[1] == '2') && (end[2] == 0 || end[2] == '.');
    static const long img[] = { 1, 2, 3, 4, 6, 7, 12, 13, 20, 77, 128, 130 };
    for (size_t i = 0; i < sizeof img / sizeof img[0]; i++)
        if (a == img[i])
            return 1;
    return 0;
}

/* Header checks for one slice: what this reader can turn into a volume. */
static int check_slice(dcm_info *d)
{
    if (d->rows < 1 || d->cols < 1)
        return bad(d, VW_ERR_FORMAT, "Rows %d / Columns %d invalid", d->rows, d->cols);
    if (d->spp != 1)
        return bad(d, VW_ERR_UNSUPPORTED, "%d samples per pixel (color) not supported",
                   d->spp);
    if (d->frames != 1)
        return bad(d, VW_ERR_UNSUPPORTED, "multi-frame file (%d frames) not supported",
                   d->frames);
    if (d->bits_alloc != 8 && d->bits_alloc != 16)
        return bad(d, VW_ERR_UNSUPPORTED, "Bits Allocated %d not supported (8 or 16)",
                   d->bits_alloc);
    if (d->bits_stored < 1 || d->bits_stored > d->bits_alloc)
        return bad(d, VW_ERR_FORMAT, "Bits Stored %d with Bits Allocated %d", d->bits_stored,
                   d->bits_alloc);
    if (!isfinite(d->slope) || d->slope == 0 || !isfinite(d->intercept))
        return bad(d, VW_ERR_FORMAT, "Rescale Slope %g / Intercept %g invalid", d->slope,
                   d->intercept);
    /* in 64 bits: 65535 x 65535 x 2 does not fit a 32-bit size_t */
    uint64_t need = (uint64_t)d->rows * (uint64_t)d->cols * (uint64_t)(d->bits_alloc / 8);
    if ((uint64_t)d->pixel_len < need)
        return bad(d, VW_ERR_FORMAT, "Pixel Data has %zu bytes, %dx%d of %d bits need %llu",
                   d->pixel_len, d->cols, d->rows, d->bits_alloc, (unsigned long long)need);
    return VW_OK;
}

static void raw_range(dcm_info *d, const unsigned char *px);

/* What a file without an image is, by SOP class (PS3.4 annex B), for
 * the summary of skipped files: { singular, plural }. */
static const char *const *other_label(const char *sop)
{
    static const char *const t[][3] = {
        { "1.2.840.10008.1.3.10", "DICOMDIR", "DICOMDIRs" },
        { "1.2.840.10008.5.1.4.1.1.481.3", "RT Structure Set", "RT Structure Sets" },
        { "1.2.840.10008.5.1.4.1.1.481.5", "RT Plan", "RT Plans" },
        { "1.2.840.10008.5.1.4.1.1.481.8", "RT Ion Plan", "RT Ion Plans" },
        { "1.2.840.10008.5.1.4.1.1.88.59", "Key Object Selection", "Key Object Selections" },
        { "1.2.840.10008.5.1.4.1.1.88.", "Structured Report", "Structured Reports" },
        { "1.2.840.10008.5.1.4.1.1.11.", "Presentation State", "Presentation States" },
        { "1.2.840.10008.5.1.4.1.1.104.", "encapsulated document", "encapsulated documents" },
        { "1.2.840.10008.5.1.4.1.1.66", "Raw Data object", "Raw Data objects" },
        { "1.2.840.10008.5.1.4.1.1.66.1", "Spatial Registration", "Spatial Registrations" },
        { "1.2.840.10008.5.1.4.1.1.66.3", "Deformable Registration",
          "Deformable Registrations" },
        { "", "file without Pixel Data", "files without Pixel Data" },
    };
    size_t i = 0;
    for (; t[i][0][0]; i++) {
        size_t k = strlen(t[i][0]);
        /* a UID ending in '.' names a family of classes */
        if (t[i][0][k - 1] == '.' ? strncmp(sop, t[i][0], k) == 0 : strcmp(sop, t[i][0]) == 0)
            break;
    }
    return t[i] + 1;
}

/* What a folder may hold besides DICOM (a preview, a text file): the
 * stack reader hands every image file over once the first is DICOM. */
static const char *const not_dicom[2] = { "file that is not DICOM", "files that are not DICOM" };

/* Files without the PS3.10 preamble (older ones) start with their data
 * set in implicit VR: an element of the identifying group (0008), or the
 * command group's length (0000,0000), 4 bytes (zeros, as in a file cut
 * inside its preamble, are not).  Anything else is not DICOM, rather
 * than a damaged slice. */
static int bare_data_set(const unsigned char *buf, size_t len)
{
    if (len < 8)
        return 0;
    return vw__get16(buf, 0) == 0x0008 ||
           (vw__get32(buf, 0) == 0 && vw__get32(buf + 4, 0) == 4);
}

/* After parse: what a file whose header parsed is, and if it is a
 * slice, its value range. */
static void classify(dcm_info *d, const unsigned char *buf)
{
    if (d->status)
        return; /* noted by parse */
    if (d->compressed) {
        bad(d, VW_ERR_UNSUPPORTED, "transfer syntax %s (%s) not supported", d->syntax,
            syntax_name(d->syntax));
    } else if (d->have_pixels) {
        if (!check_slice(d))
            raw_range(d, buf + d->pixel_off);
    } else if (d->rows || d->cols || d->bits_alloc || image_sop_class(d->sop)) {
        /* an image without Pixel Data: cut short between two elements (a
         * cut anywhere else ends inside one, which parse notes) */
        d->cut = 1;
        bad(d, VW_ERR_FORMAT, "no Pixel Data element, though the file is an image (cut "
            "short?)");
    } else {
        d->kind = DCM_OTHER;
        d->label = other_label(d->sop);
    }
}

/* Pass one for one file: what it is, and if it is a slice, its header
 * and value range.  Only reading the file can fail here (I/O, memory);
 * what is wrong with the file itself is noted in d. */
static int read_header(vw_ctx *ctx, dcm_info *d)
{
    unsigned char *buf;
    size_t len;
    int st = vw__read_file(ctx, d->path, &buf, &len, 0);
    if (st)
        return st;
    if (vw__dicom_probe(buf, len) || bare_data_set(buf, len)) {
        parse(d, buf, len);
        classify(d, buf);
    } else if (dcm_extension(d->path)) {
        /* named as DICOM: a file cut inside its preamble, or garbage */
        d->kind = DCM_IMAGE;
        d->cut = 1;
        bad(d, VW_ERR_FORMAT, "no DICOM preamble and no data set at its start (%zu bytes; "
            "cut short?)", len);
    } else {
        d->kind = DCM_OTHER;
        d->label = not_dicom;
    }
    vw__free(ctx, buf);
    return VW_OK;
}

static int cmp_d(const void *a, const void *b)
{
    const dcm_info *x = *(dcm_info *const *)a, *y = *(dcm_info *const *)b;
    return x->d < y->d ? -1 : x->d > y->d ? 1 : 0;
}

/* A series among pass one's files. */
typedef struct dcm_series {
    const dcm_info *first; /* its first file in path order */
    const dcm_info *bad;   /* its first file that cannot be a slice, or NULL */
    size_t count;
} dcm_series;

/* Groups the image files by Series Instance UID, in path order. */
static size_t group_series(dcm_info *info, size_t n, dcm_series *ser)
{
    size_t ns = 0;
    for (size_t i = 0; i < n; i++) {
        dcm_info *d = &info[i];
        if (d->kind != DCM_IMAGE)
            continue;
        size_t g = 0;
        while (g < ns && strcmp(ser[g].first->uid, d->uid) != 0)
            g++;
        if (g == ns)
            ser[ns++].first = d;
        d->series = g;
        ser[g].count++;
        if (d->status && !ser[g].bad)
            ser[g].bad = d;
    }
    return ns;
}

/* A message built in a fixed buffer; what does not fit ends in "...". */
typedef struct text {
    char *p;
    size_t cap, n;
} text;

__attribute__((format(printf, 2, 3)))
static void text_add(text *t, const char *fmt, ...)
{
    if (t->n >= t->cap)
        return;
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(t->p + t->n, t->cap - t->n, fmt, ap);
    va_end(ap);
    if (k >= 0 && (size_t)k < t->cap - t->n) {
        t->n += (size_t)k;
    } else {
        t->n = t->cap;
        if (t->cap >= 4)
            memcpy(t->p + t->cap - 4, "...", 4);
    }
}

/* "UID (N slices of C x R, "desc")"; the size only for a readable series. */
static void series_label(text *t, const dcm_series *g)
{
    const dcm_info *f = g->first;
    text_add(t, "%s (%zu slice%s", f->uid[0] ? f->uid : "(no UID)", g->count,
             g->count == 1 ? "" : "s");
    if (!g->bad)
        text_add(t, " of %d x %d", f->cols, f->rows);
    if (f->desc[0])
        text_add(t, ", \"%s\"", f->desc);
    text_add(t, ")");
}

static void list_readable(text *t, const dcm_series *ser, size_t ns)
{
    const char *sep = "";
    for (size_t g = 0; g < ns; g++)
        if (!ser[g].bad) {
            text_add(t, "%s", sep);
            series_label(t, &ser[g]);
            sep = ", ";
        }
}

/* Everything but series `chosen` (and but the readable series unless
 * with_readable): files without an image by kind, files in a syntax this
 * parser cannot read by syntax, series that cannot be read with the
 * reason.  `lead` goes before the first item, if any. */
static void list_rest(text *t, const char *lead, const dcm_info *info, size_t n,
                        const dcm_series *ser, size_t ns, const dcm_series *chosen,
                        int with_readable)
{
    size_t items = 0;
    for (size_t i = 0; i < n; i++) {
        const dcm_info *d = &info[i];
        if (d->kind == DCM_IMAGE)
            continue;
        /* first of its kind: count the others */
        int seen = 0;
        size_t count = 0;
        for (size_t j = 0; j < n && !seen; j++) {
            const dcm_info *e = &info[j];
            int same = e->kind == d->kind && (d->kind == DCM_OTHER ? e->label == d->label
                                              : strcmp(e->syntax, d->syntax) == 0);
            seen = same && j < i;
            count += same;
        }
        if (seen)
            continue;
        text_add(t, "%s", items++ ? ", " : lead);
        if (d->kind == DCM_OTHER)
            text_add(t, "%zu %s", count, d->label[count != 1]);
        else
            text_add(t, "%zu file%s: %s", count, count == 1 ? "" : "s", d->why);
    }
    for (size_t g = 0; g < ns; g++) {
        if (&ser[g] == chosen || (!ser[g].bad && !with_readable))
            continue;
        text_add(t, "%sseries ", items++ ? ", " : lead);
        series_label(t, &ser[g]);
        const dcm_info *b = ser[g].bad;
        if (b && b->compressed)
            text_add(t, ": %s", b->why);
        else if (b)
            text_add(t, ": %s: %s", b->path, b->why);
    }
}

static const char only_syntaxes[] = "only uncompressed little endian is read: "
                                   "1.2.840.10008.1.2 and 1.2.840.10008.1.2.1";

/* The series to read: opts->series, else the only readable one.  Writes
 * the error when there is none to read, or when it cannot be read. */
static int choose_series(vw_ctx *ctx, const char *spec, const dcm_info *info, size_t n,
                         const dcm_series *ser, size_t ns, const char *want,
                         const dcm_series **pick)
{
    char msg[VW_ERRLEN];
    text t = { msg, sizeof msg, 0 };
    msg[0] = 0;
    *pick = NULL;
    for (size_t i = 0; i < n; i++)
        if (info[i].kind == DCM_IMAGE && info[i].cut && !info[i].uid[0])
            return vw__err(ctx, info[i].status, "reading %s: %s%s", info[i].path, info[i].why,
                           n > 1 ? "; it ends before its Series Instance UID, so it may be a "
                           "slice of any series" : "");
    size_t nread = 0;
    for (size_t g = 0; g < ns; g++)
        if (!ser[g].bad && nread++ == 0)
            *pick = &ser[g];
    if (want) {
        *pick = NULL;
        for (size_t g = 0; g < ns && !*pick; g++)
            if (strcmp(ser[g].first->uid, want) == 0)
                *pick = &ser[g];
        if (!*pick) {
            if (nread) {
                text_add(&t, "the readable series are: ");
                list_readable(&t, ser, ns);
            }
            list_rest(&t, nread ? "; not readable: " : "found: ", info, n, ser, ns, NULL, 0);
            return vw__err(ctx, VW_ERR_ARG, "reading %s: no series %s; %s", spec, want, msg);
        }
    } else if (nread > 1) {
        list_readable(&t, ser, ns);
        list_rest(&t, "; not readable: ", info, n, ser, ns, NULL, 0);
        return vw__err(ctx, VW_ERR_ARG, "reading %s: %zu series found, choose one with "
                       "--series UID: %s", spec, nread, msg);
    } else if (nread == 0 && ns == 1) {
        *pick = &ser[0];
    } else if (nread == 0 && ns > 1) {
        list_rest(&t, "", info, n, ser, ns, NULL, 0);
        return vw__err(ctx, ser[0].bad->status, "reading %s: no readable series: %s", spec,
                       msg);
    } else if (nread == 0) {
        int unparsed = 0;
        for (size_t i = 0; i < n; i++)
            unparsed |= info[i].kind == DCM_UNPARSED;
        if (n == 1 && unparsed)
            return vw__err(ctx, info[0].status, "reading %s: %s (%s)", info[0].path,
                           info[0].why, only_syntaxes);
        list_rest(&t, "", info, n, ser, ns, NULL, 0);
        if (unparsed)
            return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: %s; no readable image (%s)",
                           spec, msg, only_syntaxes);
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s, no image", spec, msg);
    }
    const dcm_info *b = (*pick)->bad;
    if (b && b->compressed)
        return vw__err(ctx, b->status, "reading %s: %s: compressed pixel data (%zu file%s of "
                       "series %s); decompress first, e.g. with gdcmconv --raw or dcmdjpeg",
                       b->path, b->why, (*pick)->count, (*pick)->count == 1 ? "" : "s",
                       b->uid[0] ? b->uid : "(no UID)");
    if (b)
        return vw__err(ctx, b->status, "reading %s: %s", b->path, b->why);
    return VW_OK;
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
    /* voxel 0 is the first pixel of the first slice in the stacking
     * order, at that slice's Image Position (Patient), LPS */
    if (positioned && isfinite(s[0]->pos[0]) && isfinite(s[0]->pos[1]) &&
        isfinite(s[0]->pos[2]))
        memcpy(v->origin, s[0]->pos, sizeof v->origin);
    /* DICOM patient coordinates are LPS: x runs along the rows' direction
     * cosines, y along the columns', z along the normal the slices were
     * sorted on (increasing position), so the frame is known only when
     * they were sorted by position */
    if (positioned && s[0]->has_orient) {
        const double *c = s[0]->orient;
        double dir[3][3] = { { c[0], c[1], c[2] }, { c[3], c[4], c[5] },
                             { c[1] * c[5] - c[2] * c[4], c[2] * c[3] - c[0] * c[5],
                               c[0] * c[4] - c[1] * c[3] } };
        vw__orient_set_dirs(v, dir, "DICOM Image Orientation (Patient)");
    }
    *out = v;
    return VW_OK;
}

int vw__dicom_read_list(vw_ctx *ctx, vw_volume **out, const char *spec, char **paths,
                        size_t n, const vw_stack_opts *o)
{
    *out = NULL;
    dcm_info *info = vw__calloc(ctx, n, sizeof *info);
    dcm_series *ser = vw__calloc(ctx, n, sizeof *ser);
    dcm_info **sel = vw__calloc(ctx, n, sizeof *sel);
    int st = info && ser && sel ? VW_OK : ctx->status;
    for (size_t i = 0; !st && i < n; i++) {
        info[i].path = paths[i];
        st = read_header(ctx, &info[i]);
    }
    const dcm_series *pick = NULL;
    size_t ns = st ? 0 : group_series(info, n, ser), nsel = 0;
    if (!st)
        st = choose_series(ctx, spec, info, n, ser, ns, o->series, &pick);
    if (!st) {
        for (size_t i = 0; i < n; i++)
            if (info[i].kind == DCM_IMAGE && &ser[info[i].series] == pick)
                sel[nsel++] = &info[i];
        st = build_volume(ctx, out, spec, sel, nsel, o);
    }
    if (!st && nsel < n) {
        /* one warning for all: a PACS export may hold hundreds of files */
        char msg[VW_ERRLEN];
        text t = { msg, sizeof msg, 0 };
        msg[0] = 0;
        list_rest(&t, "", info, n, ser, ns, pick, 1);
        vw__warn(ctx, "reading %s: skipped %zu of %zu files: %s", spec, n - nsel, n, msg);
    }
    vw__free(ctx, info);
    vw__free(ctx, ser);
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
