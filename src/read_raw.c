/* read_raw.c - headerless volumes: the caller gives dims, type, byte order
 * and the offset of the first voxel. */
#include "read_internal.h"

int vw__read_raw(const vw__src *src, vw_volume **out)
{
    const vw_read_opts *o = src->opts;
    if (!o->raw_dim[0] || !o->raw_dim[1] || !o->raw_dim[2])
        return vw__err(src->ctx, VW_ERR_ARG,
                       "reading %s: raw data needs its dimensions (--raw X,Y,Z:TYPE)",
                       src->name);
    if (!vw_type_size(o->raw_type))
        return vw__err(src->ctx, VW_ERR_ARG, "reading %s: raw data: unknown voxel type %d",
                       src->name, (int)o->raw_type);
    if (o->raw_offset > src->len)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: raw offset %zu is past the end of the file (%zu bytes)",
                       src->name, o->raw_offset, src->len);
    size_t count, need;
    if (!vw__mul3(o->raw_dim[0], o->raw_dim[1], o->raw_dim[2], &count) ||
        !vw__mul(count, vw_type_size(o->raw_type), &need))
        return vw__err(src->ctx, VW_ERR_LIMIT,
                       "reading %s: raw dimensions %zux%zux%zu overflow the address space",
                       src->name, o->raw_dim[0], o->raw_dim[1], o->raw_dim[2]);
    /* check the length before allocating: a wrong --raw must not allocate */
    if (src->len - o->raw_offset < need)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: raw data: %zux%zux%zu %s voxels need %zu bytes after "
                       "offset %zu, found %zu", src->name, o->raw_dim[0], o->raw_dim[1],
                       o->raw_dim[2], vw_type_name(o->raw_type), need, o->raw_offset,
                       src->len - o->raw_offset);
    int st = vw__vol_alloc(src, out, o->raw_dim, o->raw_type);
    if (st)
        return st;
    return vw__vol_fill(src, *out, src->buf + o->raw_offset, src->len - o->raw_offset,
                        o->raw_big_endian, "raw data");
}
