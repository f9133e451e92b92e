/* read_nifti.c - NIfTI-1 single files (.nii), plain or gzip-compressed.
 *
 * The 348-byte header (byte order: the one in which sizeof_hdr reads 348):
 * dim[8] int16 at 40, datatype int16 at 70, pixdim[8] float at 76,
 * vox_offset float at 108, scl_slope / scl_inter float at 112 / 116,
 * qform_code / sform_code int16 at 252 / 254, magic "n+1\0" at 344.  The
 * voxels start at vox_offset.  A 4-D file with more than one volume is read
 * as its first volume (with a warning).  A header with magic "ni1\0" (a
 * .hdr / .img pair) has its voxels in the .img file next to it, from
 * vox_offset (usually 0). */
#include "read_internal.h"

#include <math.h>
#include <string.h>

#define NII_HDR 348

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
} nii_info;

static int parse_header(const vw__src *src, const unsigned char *h, nii_info *ni)
{
    vw_ctx *ctx = src->ctx;
    if (vw__get32(h, 0) == NII_HDR)
        ni->big = 0;
    else if (vw__get32(h, 1) == NII_HDR)
        ni->big = 1;
    else
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: sizeof_hdr: %u is not 348 (not a NIfTI-1 file; NIfTI-2 is "
                       "not supported)", src->name, vw__get32(h, 0));
    ni->pair = memcmp(h + 344, "ni1", 4) == 0;
    if (memcmp(h + 344, "n+1", 4) != 0 && !ni->pair)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: magic: neither \"n+1\" nor \"ni1\"",
                       src->name);
    int big = ni->big;
    int nd = (int16_t)vw__get16(h + 40, big);
    if (nd < 1 || nd > 7)
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: dim[0]: %d dimensions, not 1..7",
                       src->name, nd);
    size_t more = 1;
    for (int a = 0; a < 7; a++) {
        int d = a < nd ? (int16_t)vw__get16(h + 42 + 2 * a, big) : 1;
        if (d < 1)
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: dim[%d]: %d is not a size >= 1",
                           src->name, a + 1, d);
        if (a < 3)
            ni->dim[a] = (size_t)d;
        else
            more *= (size_t)d; /* at most 32767^4: fits in 64 bits */
    }
    ni->extra = more;
    int st = nii_type(src, (int16_t)vw__get16(h + 70, big), &ni->type);
    if (st)
        return st;
    for (int a = 0; a < 3; a++) {
        ni->spacing[a] = vw__getf32(h + 76 + 4 * (a + 1), big);
        if (ni->dim[a] == 1 && !(isfinite(ni->spacing[a]) && ni->spacing[a] > 0))
            ni->spacing[a] = 1; /* a single slice: pixdim is often 0 */
        if ((st = vw__check_spacing(src, "pixdim", a, ni->spacing[a])))
            return st;
    }
    double off = vw__getf32(h + 108, big);
    double least = ni->pair ? 0 : NII_HDR;
    if (!isfinite(off) || off < least || off != floor(off) || off > 1e15)
        return vw__err(ctx, VW_ERR_FORMAT,
                       "reading %s: vox_offset: %g is not a byte offset >= %g", src->name, off,
                       least);
    ni->offset = (size_t)off;
    static const char *xform[] = { "unknown", "scanner", "aligned", "Talairach", "MNI",
                                   "template" };
    int qc = (int16_t)vw__get16(h + 252, big), sc = (int16_t)vw__get16(h + 254, big);
    vw__hint(src, "qform_code %d (%s), sform_code %d (%s)", qc,
             qc >= 0 && qc <= 5 ? xform[qc] : "invalid", sc,
             sc >= 0 && sc <= 5 ? xform[sc] : "invalid");
    ni->slope = vw__getf32(h + 112, big);
    ni->inter = vw__getf32(h + 116, big);
    if (!isfinite(ni->slope) || !isfinite(ni->inter))
        ni->slope = 0; /* NaN is how some writers say "no scaling" (e.g. ch2.nii.gz) */
    return VW_OK;
}

/* scl_slope != 0 and not the identity: f32 = stored * slope + inter. */
static int apply_scaling(const vw__src *src, vw_volume **vol, double slope, double inter)
{
    if (slope == 0 || (slope == 1 && inter == 0))
        return VW_OK;
    vw_volume *in = *vol, *f;
    int st = vw__vol_alloc(src, &f, in->dim, VW_F32);
    if (st)
        return st;
    size_t n = vw_volume_count(in);
    float *d = f->data;
    for (size_t i = 0; i < n; i++)
        d[i] = (float)(vw_volume_get_index(in, i) * slope + inter);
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
    unsigned char h[NII_HDR];
    nii_info ni;
    vw__gz gz;
    int gzip = vw__is_gzip(src->buf, src->len), st;
    memset(&ni, 0, sizeof ni);
    if (gzip) {
        if ((st = vw__gz_open(&gz, src, src->buf, src->len)))
            return st;
        st = vw__gz_read(&gz, h, NII_HDR, "NIfTI header");
    } else if (src->len < NII_HDR) {
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: truncated NIfTI header: %d bytes expected, found %zu",
                       src->name, NII_HDR, src->len);
    } else {
        memcpy(h, src->buf, NII_HDR);
        st = VW_OK;
    }
    if (!st)
        st = parse_header(src, h, &ni);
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
            st = vw__gz_skip(&gz, ni.offset - NII_HDR, "bytes before vox_offset");
        if (!st)
            st = vw__vol_alloc(src, out, ni.dim, ni.type);
        if (!st)
            st = vw__gz_read(&gz, (*out)->data, need, "voxel data");
        if (!st)
            st = vw__gz_finish(&gz, "voxel data");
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
    return apply_scaling(src, out, ni.slope, ni.inter);
}
