/* write_nrrd.c - writes a volume as NRRD0004 with attached data. */
#include "bytes.h"
#include "vw_internal.h"
#include "zalloc.h"

#include <errno.h>
#include <limits.h>
#include <string.h>

static const char *nrrd_type_name(vw_type t)
{
    switch (t) {
    case VW_U8: return "uint8";
    case VW_I8: return "int8";
    case VW_U16: return "uint16";
    case VW_I16: return "int16";
    case VW_U32: return "uint32";
    case VW_I32: return "int32";
    case VW_F32: return "float";
    case VW_F64: return "double";
    }
    return NULL;
}

/* Streams `n` bytes through deflate in bounded chunks (gzip wrapper). */
static int write_gzip(vw_ctx *ctx, FILE *fp, const unsigned char *data, size_t n,
                      const char *path)
{
    z_stream zs;
    unsigned char buf[65536];
    memset(&zs, 0, sizeof zs);
    zs.zalloc = vw__zalloc;
    zs.zfree = vw__zfree;
    zs.opaque = ctx;
    /* 15 + 16: gzip wrapper, as the NRRD "gzip" encoding specifies */
    if (deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        return vw__err_prefix(ctx, "writing %s: starting zlib", path);
    size_t pos = 0;
    int z;
    do {
        size_t chunk = n - pos > UINT_MAX / 2 ? UINT_MAX / 2 : n - pos;
        zs.next_in = (Bytef *)(data + pos);
        zs.avail_in = (uInt)chunk;
        int flush = pos + chunk == n ? Z_FINISH : Z_NO_FLUSH;
        do {
            zs.next_out = buf;
            zs.avail_out = sizeof buf;
            z = deflate(&zs, flush);
            size_t have = sizeof buf - zs.avail_out;
            if (z == Z_STREAM_ERROR || fwrite(buf, 1, have, fp) != have) {
                deflateEnd(&zs);
                return vw__err(ctx, VW_ERR_IO, "writing %s: %s", path,
                               errno ? strerror(errno) : "write failed");
            }
        } while (zs.avail_out == 0);
        pos += chunk;
    } while (z != Z_STREAM_END);
    deflateEnd(&zs);
    return VW_OK;
}

int vw_volume_write_nrrd(vw_ctx *ctx, const vw_volume *vol, const char *path, int gzip)
{
    const char *tname = nrrd_type_name(vol->type);
    if (!tname)
        return vw__err(ctx, VW_ERR_ARG, "writing %s: unknown voxel type %d", path,
                       (int)vol->type);
    size_t bytes;
    if (!vw__mul(vw_volume_count(vol), vw_type_size(vol->type), &bytes))
        return vw__err(ctx, VW_ERR_ARG, "writing %s: volume size overflows", path);
    vw_outfile of;
    int st = vw__out_open(ctx, &of, path);
    if (st)
        return st;
    errno = 0;
    /* %.17g keeps every double exact through the round trip */
    fprintf(of.fp,
            "NRRD0004\n"
            "# written by voxwarp %s\n"
            "type: %s\n"
            "dimension: 3\n"
            "sizes: %zu %zu %zu\n"
            "spacings: %.17g %.17g %.17g\n"
            "kinds: domain domain domain\n"
            "endian: %s\n"
            "encoding: %s\n"
            "\n",
            vw_version(), tname, vol->dim[0], vol->dim[1], vol->dim[2], vol->spacing[0],
            vol->spacing[1], vol->spacing[2], vw__host_big_endian() ? "big" : "little",
            gzip ? "gzip" : "raw");
    if (gzip)
        st = write_gzip(ctx, of.fp, vol->data, bytes, of.path);
    else if (fwrite(vol->data, 1, bytes, of.fp) != bytes)
        st = vw__err(ctx, VW_ERR_IO, "writing %s: %s", of.path,
                     errno ? strerror(errno) : "write failed");
    if (st) {
        vw__out_abort(ctx, &of);
        return st;
    }
    return vw__out_commit(ctx, &of);
}
