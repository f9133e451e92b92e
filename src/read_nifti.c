/* read_nifti.c - NIfTI-1 and NIfTI-2 (.nii, .nii.gz, .hdr + .img).
 *
 * The header's byte order is the one in which sizeof_hdr reads 348
 * (NIfTI-1) or 540 (NIfTI-2); the field offsets are at raw_v1 / raw_v2.
 * The voxels start at vox_offset.  A 4-D file with more than one volume is read
 * as its first volume (with a warning).  A header with magic "ni1\0" (a
 * .hdr / .img pair) has its voxels in the .img file next to it, from
 * vox_offset (usually 0). */
#include "orient.h"
#include "read_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define NII_HDR 348
#define NII2_HDR 540

static int nii_type(const vw__src *src, int code, vw_type *t)
{
    switch (code) {
    case 2: *t = VW_U8; return VW_OK;
    case 4: *t = VW_I16; return VW_OK;
    case 8: *t = VW_I32; return VW_OK;
    case 16: *t = VW_F32; return VW_OK;
    case 64: *t = VW_F64; return VW_OK;
    case 256: *t = VW_I8; return VW_OK;
    case 512: *t = VW_U16; return VW_OK;
    case 768: *t = VW_U32; return VW_OK;
    case 32: case 128: case 1024: case 1280: case 1536: case 1792: case 2048: case 2304:
        return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                       "reading %s: datatype: %d (complex, RGB or 64-bit integer) is not "
                       "supported", src->name, code);
    }
    return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: datatype: unknown code %d",
                   src->name, code);
}

typedef struct nii_info {
    int big;
    size_t dim[3];
    size_t extra;   /* voxels per 3-D volume beyond the first: only the first is read */
    vw_type type;
    size_t offset;  /* vox_offset */
    double spacing[3];
    double slope, inter;
    int pair;       /* magic "ni1": voxels in the .img file */
    double dir[3][3]; /* direction of each index axis, LPS (when source) */
    double origin[3];   /* voxel 0's LPS position (when source) */
    const char *source; /* "NIfTI sform" / "NIfTI qform", NULL: none */
} nii_info;

/* The header fields voxwarp uses, as stored (NIfTI-1 or NIfTI-2). */
typedef struct nii_raw {
    int64_t dim[8];
    int datatype;
    double pixdim[4];
    double vox_offset, slope, inter;
    int qform, sform;
    double quatern[3]; /* b, c, d; pixdim[0] is qfac */
    double srow[3][4];
    double qoffset[3];
} nii_raw;

static uint64_t get64(const unsigned char *p, int big)
{
    uint64_t hi = vw__get32(p + (big ? 0 : 4), big), lo = vw__get32(p + (big ? 4 : 0), big);
    return hi << 32 | lo;
}

static double getf64(const unsigned char *p, int big)
{
    uint64_t u = get64(p, big);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

/* NIfTI-1: 348 bytes; dim int16 at 40, datatype 70, pixdim float 76,
 * vox_offset 108, scl_slope / inter 112 / 116, qform / sform 252 / 254,
 * quatern_b/c/d float 256, qoffset_x/y/z 268, srow_x/y/z float[4] 280. */
static void raw_v1(const unsigned char *h, int big, nii_raw *r)
{
    for (int a = 0; a < 8; a++)
        r->dim[a] = (int16_t)vw__get16(h + 40 + 2 * a, big);
    r->datatype = (int16_t)vw__get16(h + 70, big);
    for (int a = 0; a < 4; a++)
        r->pixdim[a] = vw__getf32(h + 76 + 4 * a, big);
    r->vox_offset = vw__getf32(h + 108, big);
    r->slope = vw__getf32(h + 112, big);
    r->inter = vw__getf32(h + 116, big);
    r->qform = (int16_t)vw__get16(h + 252, big);
    r->sform = (int16_t)vw__get16(h + 254, big);
    for (int a = 0; a < 3; a++) {
        r->quatern[a] = vw__getf32(h + 256 + 4 * a, big);
        r->qoffset[a] = vw__getf32(h + 268 + 4 * a, big);
    }
    for (int a = 0; a < 12; a++)
        r->srow[a / 4][a % 4] = vw__getf32(h + 280 + 4 * a, big);
}

/* NIfTI-2: 540 bytes; datatype int16 at 12, dim int64 at 16, pixdim
 * double at 104, vox_offset int64 at 168, scl_slope / inter double at
 * 176 / 184, qform / sform int32 at 344 / 348, quatern_b/c/d double at
 * 352, qoffset_x/y/z double at 376, srow_x/y/z double[4] at 400. */
static void raw_v2(const unsigned char *h, int big, nii_raw *r)
{
    r->datatype = (int16_t)vw__get16(h + 12, big);
    for (int a = 0; a < 8; a++)
        r->dim[a] = (int64_t)get64(h + 16 + 8 * a, big);
    for (int a = 0; a < 4; a++)
        r->pixdim[a] = getf64(h + 104 + 8 * a, big);
    r->vox_offset = (double)(int64_t)get64(h + 168, big);
    r->slope = getf64(h + 176, big);
    r->inter = getf64(h + 184, big);
    r->qform = (int32_t)vw__get32(h + 344, big);
    r->sform = (int32_t)vw__get32(h + 348, big);
    for (int a = 0; a < 3; a++) {
        r->quatern[a] = getf64(h + 352 + 8 * a, big);
        r->qoffset[a] = getf64(h + 376 + 8 * a, big);
    }
    for (int a = 0; a < 12; a++)
        r->srow[a / 4][a % 4] = getf64(h + 400 + 8 * a, big);
}

/* The patient frame the header gives (NIfTI's world is RAS: x and y are
 * negated into LPS): the sform when sform_code > 0, else the qform when
 * qform_code > 0 (the spec's methods 3 and 2); neither: none (method 1,
 * ANALYZE's index order). */
static void nii_frame(const nii_raw *r, nii_info *ni)
{
    static const double to_lps[3] = { -1, -1, 1 };
    double m[3][3]; /* m[row][a]: world component `row` of index axis a */
    double org[3];  /* world position of voxel 0 */
    if (r->sform > 0) {
        for (int row = 0; row < 3; row++) {
            for (int a = 0; a < 3; a++)
                m[row][a] = r->srow[row][a];
            org[row] = r->srow[row][3];
        }
        ni->source = "NIfTI sform";
    } else if (r->qform > 0) {
        double b = r->quatern[0], c = r->quatern[1], d = r->quatern[2];
        double a2 = 1.0 - (b * b + c * c + d * d), a = a2 > 0 ? sqrt(a2) : 0;
        double qfac = r->pixdim[0] < 0 ? -1 : 1; /* 0 means 1 */
        double R[3][3] = {
            { a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c) },
            { 2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b) },
            { 2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b },
        };
        for (int row = 0; row < 3; row++)
            for (int k = 0; k < 3; k++)
                m[row][k] = R[row][k] * (k == 2 ? qfac : 1);
        memcpy(org, r->qoffset, sizeof org);
        ni->source = "NIfTI qform";
    } else {
        ni->source = NULL;
        return;
    }
    for (int a = 0; a < 3; a++)
        for (int row = 0; row < 3; row++)
            ni->dir[a][row] = to_lps[row] * m[row][a];
    /* a non-finite offset (a damaged header) places the volume at 0 */
    int finite = isfinite(org[0]) && isfinite(org[1]) && isfinite(org[2]);
    for (int row = 0; row < 3; row++)
        ni->origin[row] = finite ? to_lps[row] * org[row] : 0;
}

/* Which NIfTI a header is: 1 or 2 (and its byte order), 0 if neither. */
static int nii_version(const unsigned char *h, int *big)
{
    for (*big = 0; *big < 2; (*big)++) {
        if (vw__get32(h, *big) == NII_HDR)
            return 1;
        if (vw__get32(h, *big) == NII2_HDR)
            return 2;
    }
    return 0;
}

static int check_raw(const vw__src *src, const nii_raw *r, size_t hdr_size, nii_info *ni)
{
    vw_ctx *ctx = src->ctx;
    int64_t nd = r->dim[0];
    if (nd < 1 || nd > 7)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: dim[0]: %lld dimensions, not 1..7",
                       src->name, (long long)nd);
    size_t more = 1;
    for (int a = 1; a <= 7; a++) {
        int64_t d = a <= nd ? r->dim[a] : 1;
        if (d < 1 || (uint64_t)d > SIZE_MAX)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: dim[%d]: %lld is not a size >= 1",
                           src->name, a, (long long)d);
        if (a <= 3)
            ni->dim[a - 1] = (size_t)d;
        else if (!vw__mul(more, (size_t)d, &more))
            return vw__err(ctx, VW_ERR_LIMIT, "reading %s: dim[4..7] overflow", src->name);
    }
    ni->extra = more;
    int st = nii_type(src, r->datatype, &ni->type);
    if (st)
        return st;
    for (int a = 0; a < 3; a++) {
        ni->spacing[a] = r->pixdim[a + 1];
        if (ni->dim[a] == 1 && !(isfinite(ni->spacing[a]) && ni->spacing[a] > 0))
            ni->spacing[a] = 1; /* a single slice: pixdim is often 0 */
        if ((st = vw__check_spacing(src, "pixdim", a, ni->spacing[a])))
            return st;
    }
    double off = r->vox_offset, least = ni->pair ? 0 : (double)hdr_size;
    if (!isfinite(off) || off < least || off != floor(off) || off > 1e15)
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: vox_offset: %g is not a byte offset >= %g", src->name, off,
                       least);
    ni->offset = (size_t)off;
    static const char *const xform[] = { "unknown", "scanner", "aligned", "Talairach", "MNI",
                                   "template" };
    vw__hint(src, "qform_code %d (%s), sform_code %d (%s)", r->qform,
             r->qform >= 0 && r->qform <= 5 ? xform[r->qform] : "invalid", r->sform,
             r->sform >= 0 && r->sform <= 5 ? xform[r->sform] : "invalid");
    nii_frame(r, ni);
    ni->slope = r->slope;
    ni->inter = r->inter;
    if (!isfinite(ni->slope) || !isfinite(ni->inter))
        ni->slope = 0; /* NaN is how some writers say "no scaling" (e.g. ch2.nii.gz) */
    return VW_OK;
}

/* h holds hdr_size bytes (348 or 540) of a header nii_version accepted. */
static int parse_header(const vw__src *src, const unsigned char *h, int version, nii_info *ni)
{
    nii_raw r;
    const unsigned char *magic = h + (version == 1 ? 344 : 4);
    ni->pair = memcmp(magic, version == 1 ? "ni1" : "ni2", 4) == 0;
    if (memcmp(magic, version == 1 ? "n+1" : "n+2", 4) != 0 && !ni->pair)
        return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: magic: neither \"n+%d\" nor "
                       "\"ni%d\"", src->name, version, version);
    if (version == 1)
        raw_v1(h, ni->big, &r);
    else
        raw_v2(h, ni->big, &r);
    return check_raw(src, &r, version == 1 ? NII_HDR : NII2_HDR, ni);
}

/* Reads the header (348 bytes, then the rest of a 540-byte NIfTI-2) from
 * the plain buffer or the gzip stream; returns its size in *size. */
static int load_header(const vw__src *src, vw__gz *gz, unsigned char h[NII2_HDR],
                       nii_info *ni, int *version, size_t *size)
{
    int st = VW_OK;
    if (gz)
        st = vw__gz_read(gz, h, NII_HDR, "NIfTI header");
    else if (src->len < NII_HDR)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: truncated NIfTI header: %d bytes expected, found %zu",
                       src->name, NII_HDR, src->len);
    else
        memcpy(h, src->buf, NII_HDR);
    if (st)
        return st;
    *version = nii_version(h, &ni->big);
    if (!*version)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: sizeof_hdr: %u is neither 348 (NIfTI-1) nor 540 (NIfTI-2)",
                       src->name, vw__get32(h, 0));
    *size = *version == 1 ? NII_HDR : NII2_HDR;
    if (*version == 1)
        return VW_OK;
    if (gz)
        return vw__gz_read(gz, h + NII_HDR, NII2_HDR - NII_HDR, "NIfTI-2 header");
    if (src->len < NII2_HDR)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: truncated NIfTI-2 header: %d bytes expected, found %zu",
                       src->name, NII2_HDR, src->len);
    memcpy(h + NII_HDR, src->buf + NII_HDR, NII2_HDR - NII_HDR);
    return VW_OK;
}

/* scl_slope != 0 and not the identity: f32 = stored * slope + inter, or
 * f64 where a finite stored value scales beyond the f32 range (u8 data
 * with scl_slope 3.4e38 would be all infinities); beyond the f64 range
 * an error. */
static int apply_scaling(const vw__src *src, vw_volume **vol, double slope, double inter)
{
    if (slope == 0 || (slope == 1 && inter == 0))
        return VW_OK;
    vw_volume *in = *vol, *f;
    size_t n = vw_volume_count(in);
    vw_type type = VW_F32;
    for (size_t i = 0; i < n; i++) {
        double v = vw_volume_get_index(in, i), x = v * slope + inter;
        if (isfinite(v) && !isfinite(x))
            return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: scl_slope %g, scl_inter %g: "
                           "the stored value %g scales to %g", src->name, slope, inter, v, x);
        if (isfinite(v) && fabs(x) > FLT_MAX)
            type = VW_F64;
    }
    int st = vw__vol_alloc(src, &f, in->dim, type);
    if (st)
        return st;
    float *d = f->data;
    double *d64 = f->data;
    for (size_t i = 0; i < n; i++) {
        double x = vw_volume_get_index(in, i) * slope + inter;
        if (type == VW_F64)
            d64[i] = x;
        else
            d[i] = (float)x;
    }
    memcpy(f->spacing, in->spacing, sizeof f->spacing);
    vw_volume_free(in);
    *vol = f;
    return VW_OK;
}

static int read_plain(const vw__src *src, const nii_info *ni, size_t need, vw_volume **out)
{
    if (ni->offset > src->len || src->len - ni->offset < need)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: data: %zux%zux%zu %s voxels at vox_offset %zu need %zu "
                       "bytes, found %zu", src->name, ni->dim[0], ni->dim[1], ni->dim[2],
                       vw_type_name(ni->type), ni->offset, need,
                       ni->offset > src->len ? (size_t)0 : src->len - ni->offset);
    int st = vw__vol_alloc(src, out, ni->dim, ni->type);
    return st ? st
              : vw__vol_fill(src, *out, src->buf + ni->offset, src->len - ni->offset, ni->big,
                             "data");
}

/* The .img beside a .hdr: same name, extension .img (case kept). */
static int read_pair(const vw__src *src, const nii_info *ni, size_t need, vw_volume **out)
{
    const char *base = src->path ? strrchr(src->path, '/') : NULL;
    base = base ? base + 1 : src->path ? src->path : src->name;
    size_t n = strlen(base);
    char img[1024];
    if (n < 4 || n >= sizeof img || base[n - 4] != '.')
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: a NIfTI .hdr/.img pair header must be named NAME.hdr",
                       src->name);
    memcpy(img, base, n + 1);
    memcpy(img + n - 3, base[n - 3] == 'H' ? "IMG" : "img", 3);
    unsigned char *data;
    size_t len;
    int st = vw__read_detached(src, "image file", img, &data, &len);
    if (st)
        return st;
    vw__src isrc = *src;
    isrc.buf = data;
    isrc.len = len;
    isrc.name = img;
    st = read_plain(&isrc, ni, need, out);
    vw__free(src->ctx, data);
    return st;
}

int vw__read_nifti(const vw__src *src, vw_volume **out)
{
    unsigned char h[NII2_HDR];
    nii_info ni;
    vw__gz gz;
    int gzip = vw__is_gzip(src->buf, src->len), version = 0, st;
    size_t hsize = NII_HDR;
    memset(&ni, 0, sizeof ni);
    if (gzip && (st = vw__gz_open(&gz, src, src->buf, src->len)))
        return st;
    st = load_header(src, gzip ? &gz : NULL, h, &ni, &version, &hsize);
    if (!st)
        st = parse_header(src, h, version, &ni);
    size_t count, need = 0;
    if (!st && (!vw__mul3(ni.dim[0], ni.dim[1], ni.dim[2], &count) ||
                !vw__mul(count, vw_type_size(ni.type), &need)))
        st = vw__err(src->ctx, VW_ERR_LIMIT,
                     "reading %s: dim %zux%zux%zu overflows the address space", src->name,
                     ni.dim[0], ni.dim[1], ni.dim[2]);
    if (!st && ni.extra > 1)
        vw__warn(src->ctx, "%s: %zu volumes (4-D or more); reading the first", src->name,
                 ni.extra);
    if (!st && gzip && ni.pair)
        st = vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                     "reading %s: a compressed .hdr/.img pair is not supported", src->name);
    if (!st && gzip) {
        size_t total;
        if (!vw__add(need, ni.offset, &total))
            st = vw__err(src->ctx, VW_ERR_LIMIT, "reading %s: vox_offset too large", src->name);
        if (!st)
            st = vw__gz_plausible(src, src->len, total);
        if (!st)
            st = vw__gz_skip(&gz, ni.offset - hsize, "bytes before vox_offset");
        if (!st)
            st = vw__vol_alloc(src, out, ni.dim, ni.type);
        if (!st)
            st = vw__gz_read(&gz, (*out)->data, need, "voxel data");
        if (!st) /* a 4-D file's further volumes follow */
            st = ni.extra > 1 ? vw__gz_finish_partial(&gz, "voxel data")
                              : vw__gz_finish(&gz, "voxel data");
        if (!st && ni.big != vw__host_big_endian())
            vw__swap((*out)->data, count, vw_type_size(ni.type));
    } else if (!st && ni.pair) {
        st = read_pair(src, &ni, need, out);
    } else if (!st) {
        st = read_plain(src, &ni, need, out);
    }
    if (gzip)
        vw__gz_close(&gz);
    if (st)
        return st;
    memcpy((*out)->spacing, ni.spacing, sizeof ni.spacing);
    if ((st = apply_scaling(src, out, ni.slope, ni.inter)))
        return st;
    if (ni.source) {
        vw__orient_set_dirs(*out, (const double (*)[3])ni.dir, ni.source);
        memcpy((*out)->origin, ni.origin, sizeof ni.origin);
    }
    return VW_OK;
}
