/* read_den.c - VolPack .den files (the format of VolPack's brainsmall.den).
 *
 * A 62-byte header of 16-bit integers: map_version (1; read as 0x0100 it
 * means the other byte order), then orig/extr/map min, max and len for
 * each axis (27 values), map_warps, and the 32-bit map_length (the voxel
 * count); then map_len[0] x map_len[1] x map_len[2] uint8 voxels, x
 * fastest.  The format stores no spacing: it is 1 unless overridden. */
#include "read_internal.h"

#define DEN_HEADER 62
#define DEN_MAP_LEN 50    /* byte offset of map_len[3] */
#define DEN_MAP_LENGTH 58 /* byte offset of map_length */

int vw__read_den(const vw__src *src, vw_volume **out)
{
    const unsigned char *p = src->buf;
    if (src->len < DEN_HEADER)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: truncated .den header: %d bytes expected, found %zu",
                       src->name, DEN_HEADER, src->len);
    int big;
    if (p[0] == 0 && p[1] == 1)
        big = 1;
    else if (p[0] == 1 && p[1] == 0)
        big = 0;
    else
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: map_version: %u is not 1 (not a VolPack .den file)",
                       src->name, vw__get16(p, 1));
    size_t dim[3], count = 1;
    for (int a = 0; a < 3; a++) {
        int16_t len = (int16_t)vw__get16(p + DEN_MAP_LEN + 2 * a, big);
        if (len < 1)
            return vw__err(src->ctx, VW_ERR_FORMAT,
                           "reading %s: map_len[%d]: %d is not a size >= 1", src->name, a,
                           len);
        dim[a] = (size_t)len;
        count *= dim[a]; /* at most 32767^3 < 2^45: cannot overflow size_t on 64 bits */
    }
    uint32_t length = vw__get32(p + DEN_MAP_LENGTH, big);
    if (length != count)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: map_length: %u disagrees with map_len %zux%zux%zu = %zu",
                       src->name, length, dim[0], dim[1], dim[2], count);
    if (src->len - DEN_HEADER < count)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: data: %zux%zux%zu u8 voxels need %zu bytes, found %zu",
                       src->name, dim[0], dim[1], dim[2], count, src->len - DEN_HEADER);
    int st = vw__vol_alloc(src, out, dim, VW_U8);
    return st ? st : vw__vol_fill(src, *out, p + DEN_HEADER, src->len - DEN_HEADER, 0, "data");
}
