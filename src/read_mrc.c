/* read_mrc.c - MRC2014 / CCP4 maps (electron density, cryo-EM).
 *
 * A 1024-byte header of 32-bit words: NC NR NS (columns, rows, sections:
 * the file's axes, fastest first), MODE, start indices, MX MY MZ (grid
 * sampling along x, y, z), the cell (a b c in Angstrom, alpha beta gamma in
 * degrees), MAPC MAPR MAPS (which of x=1, y=2, z=3 the columns, rows and
 * sections run along), ..., NSYMBT (extended header bytes after the 1024),
 * "MAP " at byte 208 and the machine stamp at 212 (0x44 0x4? little-endian,
 * 0x11 0x11 big-endian).  The voxels are permuted to x, y, z order; spacing
 * along x is a / MX, and so on. */
#include "read_internal.h"

#include <math.h>
#include <string.h>

#define MRC_HEADER 1024

static int32_t word(const unsigned char *p, int n, int big)
{
    return (int32_t)vw__get32(p + 4 * n, big);
}

/* A header that makes sense in byte order `big`: what the fallback
 * chooses when the machine stamp is missing or unknown. */
static int sane(const unsigned char *p, int big)
{
    for (int n = 0; n < 3; n++)
        if (word(p, n, big) < 1 || word(p, n, big) > 1 << 20)
            return 0;
    int32_t mode = word(p, 3, big);
    if (mode < 0 || mode > 12)
        return 0;
    for (int n = 16; n < 19; n++)
        if (word(p, n, big) < 0 || word(p, n, big) > 3)
            return 0;
    return 1;
}

static int byte_order(const vw__src *src, int *big)
{
    const unsigned char *st = src->buf + 212;
    if ((st[0] & 0xf0) == 0x40 && st[0] != 0x40) {
        *big = 0;
    } else if (st[0] == 0x11 && st[1] == 0x11) {
        *big = 1;
    } else if (sane(src->buf, 0)) {
        *big = 0;
    } else if (sane(src->buf, 1)) {
        *big = 1;
    } else {
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: machine stamp %02x %02x is unknown and no byte order gives "
                       "a sane header", src->name, st[0], st[1]);
    }
    return VW_OK;
}

static int mode_type(const vw__src *src, int32_t mode, vw_type *t)
{
    switch (mode) {
    case 0: *t = VW_I8; return VW_OK; /* MRC2014: signed bytes */
    case 1: *t = VW_I16; return VW_OK;
    case 2: *t = VW_F32; return VW_OK;
    case 6: *t = VW_U16; return VW_OK;
    case 3: case 4: case 12:
        return vw__err(src->ctx, VW_ERR_UNSUPPORTED,
                       "reading %s: MODE: %d (%s) is not supported (modes 0, 1, 2, 6 are)",
                       src->name, mode, mode == 12 ? "float16" : "complex");
    }
    return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: MODE: unknown mode %d", src->name,
                   mode);
}

/* Spacing along x, y, z from the cell and the grid sampling. */
static int cell_spacing(const vw__src *src, const unsigned char *p, int big,
                        const size_t dim[3], double sp[3])
{
    double cell[3], angle[3];
    int32_t m[3];
    for (int a = 0; a < 3; a++) {
        m[a] = word(p, 7 + a, big);
        cell[a] = vw__getf32(p + 4 * (10 + a), big);
        angle[a] = vw__getf32(p + 4 * (13 + a), big);
    }
    if (cell[0] == 0 && cell[1] == 0 && cell[2] == 0) {
        vw__warn(src->ctx, "%s: the cell is unset (0 0 0); spacing 1 is used", src->name);
        sp[0] = sp[1] = sp[2] = 1;
        return VW_OK;
    }
    static const char *const names[] = { "cell a / MX", "cell b / MY", "cell c / MZ" };
    for (int a = 0; a < 3; a++) {
        /* MX = 0 in some old files: the grid is then the map itself */
        double grid = m[a] > 0 ? m[a] : (double)dim[a];
        sp[a] = cell[a] / grid;
        int st = vw__check_spacing(src, names[a], a, sp[a]);
        if (st)
            return st;
    }
    for (int a = 0; a < 3; a++)
        if (isfinite(angle[a]) && angle[a] != 0 && fabs(angle[a] - 90) > 1e-3) {
            vw__warn(src->ctx, "%s: the cell is not orthogonal (angles %g %g %g); the map "
                     "is read as if it were (axis lengths only)", src->name, angle[0],
                     angle[1], angle[2]);
            break;
        }
    return VW_OK;
}

/* Where voxel (0, 0, 0) lies, in Angstrom along x, y, z: the ORIGIN words
 * (MRC2014, cryo-EM maps) when set, else the start indices (per file
 * axis, so permuted as the voxels are) times the spacing (X-ray maps,
 * whose box starts at NCSTART... of the cell's grid). */
static void map_origin(const unsigned char *p, int big, const int axis[3], const double sp[3],
                       double origin[3])
{
    int set = 0;
    for (int a = 0; a < 3; a++) {
        double o = vw__getf32(p + 4 * (49 + a), big);
        origin[a] = isfinite(o) && fabs(o) < 1e9 ? o : 0;
        set |= origin[a] != 0;
    }
    if (set)
        return;
    for (int f = 0; f < 3; f++)
        origin[axis[f]] = (double)word(p, 4 + f, big) * sp[axis[f]];
}

int vw__read_mrc(const vw__src *src, vw_volume **out)
{
    const unsigned char *p = src->buf;
    int big = 0, st;
    if (src->len < MRC_HEADER)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: truncated MRC header: %d bytes expected, found %zu",
                       src->name, MRC_HEADER, src->len);
    if (memcmp(p + 208, "MAP", 3) != 0 && !sane(p, 0) && !sane(p, 1))
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: not an MRC/CCP4 map (no \"MAP \" at byte 208)", src->name);
    if ((st = byte_order(src, &big)))
        return st;
    static const char *const nname[] = { "NX (columns)", "NY (rows)", "NZ (sections)" };
    size_t n[3];
    for (int a = 0; a < 3; a++) {
        int32_t v = word(p, a, big);
        if (v < 1)
            return vw__err(src->ctx, VW_ERR_FORMAT, "reading %s: %s: %d is not a size >= 1",
                           src->name, nname[a], v);
        n[a] = (size_t)v;
    }
    vw_type type = VW_U8;
    if ((st = mode_type(src, word(p, 3, big), &type)))
        return st;
    /* axis[f] = which of x, y, z the file's axis f (columns, rows,
     * sections) runs along; 0,0,0 (unset in some files) means 1,2,3 */
    int axis[3], seen = 0;
    int32_t mm[3];
    for (int f = 0; f < 3; f++) {
        /* no arithmetic on the raw word: it may be INT32_MIN */
        int32_t m = mm[f] = word(p, 16 + f, big);
        axis[f] = (m >= 1 && m <= 3) ? m - 1 : m == 0 ? -1 : 3;
        if (m >= 1 && m <= 3)
            seen |= 1 << (m - 1);
    }
    if (axis[0] == -1 && axis[1] == -1 && axis[2] == -1) {
        axis[0] = 0, axis[1] = 1, axis[2] = 2;
        seen = 7;
    }
    if (seen != 7)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: MAPC MAPR MAPS: %d %d %d is not a permutation of 1 2 3",
                       src->name, (int)mm[0], (int)mm[1], (int)mm[2]);
    if (axis[0] != 0 || axis[1] != 1 || axis[2] != 2)
        vw__hint(src, "MAPC/MAPR/MAPS %d %d %d (permuted to x, y, z)", axis[0] + 1, axis[1] + 1,
                 axis[2] + 1);
    vw__hint(src, "start %d %d %d", word(p, 4, big), word(p, 5, big), word(p, 6, big));
    int32_t nsymbt = word(p, 23, big);
    if (nsymbt < 0 || (size_t)nsymbt > src->len - MRC_HEADER)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: NSYMBT: %d extended header bytes, but the file has %zu "
                       "after the header", src->name, nsymbt, src->len - MRC_HEADER);
    size_t dim[3];
    for (int f = 0; f < 3; f++)
        dim[axis[f]] = n[f];
    double sp[3];
    if ((st = cell_spacing(src, p, big, dim, sp)))
        return st;
    size_t es = vw_type_size(type), count, need;
    if (!vw__mul3(n[0], n[1], n[2], &count) || !vw__mul(count, es, &need))
        return vw__err(src->ctx, VW_ERR_LIMIT,
                       "reading %s: NX NY NZ %zux%zux%zu overflow the address space", src->name,
                       n[0], n[1], n[2]);
    size_t off = MRC_HEADER + (size_t)nsymbt, avail = src->len - off;
    if (avail < need)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: data: %zux%zux%zu %s voxels need %zu bytes, found %zu",
                       src->name, n[0], n[1], n[2], vw_type_name(type), need, avail);
    if ((st = vw__vol_alloc(src, out, dim, type)))
        return st;
    vw_volume *v = *out;
    memcpy(v->spacing, sp, sizeof sp);
    map_origin(p, big, axis, sp, v->origin);
    if (axis[0] == 0 && axis[1] == 1 && axis[2] == 2) /* in x, y, z order already */
        return vw__vol_fill(src, v, p + off, avail, big, "data");
    if ((st = vw__src_need(src, p + off, need)))
        return st;
    /* Permute: file element (c, r, s) goes to the volume index whose
     * x, y, z coordinates are c, r, s placed on axis[0..2]. */
    size_t stride[3] = { 1, dim[0], dim[0] * dim[1] };
    size_t sc = stride[axis[0]], sr = stride[axis[1]], ss = stride[axis[2]];
    const unsigned char *in = p + off;
    unsigned char *dst = v->data;
    int swap = big != vw__host_big_endian();
    for (size_t s = 0; s < n[2]; s++)
        for (size_t r = 0; r < n[1]; r++)
            for (size_t c = 0; c < n[0]; c++, in += es) {
                unsigned char *d = dst + (c * sc + r * sr + s * ss) * es;
                if (swap)
                    for (size_t b = 0; b < es; b++)
                        d[b] = in[es - 1 - b];
                else
                    memcpy(d, in, es);
            }
    return VW_OK;
}
