/* cache.c - the .vwc file: a classified volume saved with the parameters
 * that made it, so that render and rotate skip the whole precompute (the
 * paper's "storing intermediate results", section 5.1).  Little-endian,
 * checksummed (CRC-32 of zlib) over everything before the checksum. */
#include "vw_internal.h"

#include <errno.h>
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

#define CACHE_MAGIC "VWCACHE"  /* 8 bytes with the terminating 0 */
#define CACHE_VERSION 1u
#define HEAD_LEN (8 + 4 + 4 + 24 + 24 + 4)
#define MAX_PARAMS 65536u

static void put32(uint8_t *p, uint32_t v)
{
    for (int b = 0; b < 4; b++)
        p[b] = (uint8_t)(v >> (8 * b));
}

static void put64(uint8_t *p, uint64_t v)
{
    for (int b = 0; b < 8; b++)
        p[b] = (uint8_t)(v >> (8 * b));
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint64_t get64(const uint8_t *p)
{
    return (uint64_t)get32(p) | (uint64_t)get32(p + 4) << 32;
}

static uint64_t dbits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static double bitsd(uint64_t u)
{
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

/* zlib's crc32 takes a uInt length: feed large buffers in pieces. */
static uLong crc_update(uLong crc, const uint8_t *p, size_t n)
{
    while (n) {
        uInt part = n > (1u << 30) ? (1u << 30) : (uInt)n;
        crc = crc32(crc, p, part);
        p += part;
        n -= part;
    }
    return crc;
}

int vw_cache_write(vw_ctx *ctx, const char *path, const vw_classified *cv, const char *params)
{
    uint8_t head[HEAD_LEN], tail[8];
    size_t plen = params ? strlen(params) : 0;
    size_t bytes = cv->dim[0] * cv->dim[1] * cv->dim[2] * ((size_t)cv->color + 1);
    if (plen > MAX_PARAMS)
        plen = MAX_PARAMS;
    memcpy(head, CACHE_MAGIC, 8);
    put32(head + 8, CACHE_VERSION);
    put32(head + 12, (uint32_t)cv->color);
    for (int a = 0; a < 3; a++) {
        put64(head + 16 + 8 * a, cv->dim[a]);
        put64(head + 40 + 8 * a, dbits(cv->spacing[a]));
    }
    put32(head + 64, (uint32_t)plen);
    put64(tail, bytes);
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc_update(crc, head, sizeof head);
    crc = crc_update(crc, (const uint8_t *)params, plen);
    crc = crc_update(crc, tail, 8);
    crc = crc_update(crc, cv->data, bytes);
    uint8_t sum[4];
    put32(sum, (uint32_t)crc);

    vw_outfile out;
    int st = vw__out_open(ctx, &out, path);
    if (st)
        return st;
    if (fwrite(head, 1, sizeof head, out.fp) != sizeof head ||
        (plen && fwrite(params, 1, plen, out.fp) != plen) || fwrite(tail, 1, 8, out.fp) != 8 ||
        fwrite(cv->data, 1, bytes, out.fp) != bytes || fwrite(sum, 1, 4, out.fp) != 4) {
        int e = errno;
        vw__out_abort(ctx, &out);
        return vw__err(ctx, VW_ERR_IO, "writing %s: %s", path, strerror(e));
    }
    return vw__out_commit(ctx, &out);
}

int vw_cache_probe(const char *path)
{
    char magic[8];
    struct stat sb;
    /* a FIFO's bytes would be gone for the reader that comes next */
    if (stat(path, &sb) != 0 || !S_ISREG(sb.st_mode))
        return 0;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return 0;
    size_t n = fread(magic, 1, 8, fp);
    fclose(fp);
    return n == 8 && memcmp(magic, CACHE_MAGIC, 8) == 0;
}

static int bad(vw_ctx *ctx, FILE *fp, const char *path, const char *what)
{
    fclose(fp);
    return vw__err(ctx, VW_ERR_FORMAT, "reading cache %s: %s", path, what);
}

int vw_cache_read(vw_ctx *ctx, vw_classified **out, const char *path, char *params,
                  size_t size)
{
    uint8_t head[HEAD_LEN], tail[8], sum[4];
    struct stat sb;
    *out = NULL;
    if (params && size)
        params[0] = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return vw__err(ctx, VW_ERR_IO, "reading cache %s: %s", path, strerror(errno));
    if (fstat(fileno(fp), &sb) != 0)
        return bad(ctx, fp, path, "cannot get its size");
    if (fread(head, 1, sizeof head, fp) != sizeof head)
        return bad(ctx, fp, path, "truncated header");
    if (memcmp(head, CACHE_MAGIC, 8) != 0)
        return bad(ctx, fp, path, "not a voxwarp cache (wrong magic)");
    uint32_t version = get32(head + 8), color = get32(head + 12), plen = get32(head + 64);
    if (version != CACHE_VERSION) {
        fclose(fp);
        return vw__err(ctx, VW_ERR_FORMAT, "reading cache %s: version %u, this voxwarp reads "
                       "version %u (make it again with voxwarp prep)", path, version,
                       CACHE_VERSION);
    }
    if (color != 1 && color != 3)
        return bad(ctx, fp, path, "color mode is not 1 or 3");
    if (plen > MAX_PARAMS)
        return bad(ctx, fp, path, "parameter text too long");
    size_t dim[3], bytes;
    double spacing[3];
    for (int a = 0; a < 3; a++) {
        uint64_t d = get64(head + 16 + 8 * a);
        if (d < 1 || d > ((uint64_t)1 << 32))
            return bad(ctx, fp, path, "invalid dimensions");
        dim[a] = (size_t)d;
        spacing[a] = bitsd(get64(head + 40 + 8 * a));
        if (!(spacing[a] > 0) || !isfinite(spacing[a]))
            return bad(ctx, fp, path, "invalid spacing");
    }
    if (!vw__mul3(dim[0], dim[1], dim[2], &bytes) || !vw__mul(bytes, color + 1, &bytes))
        return bad(ctx, fp, path, "dimensions overflow");
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc_update(crc, head, sizeof head);
    char ptext[4096];
    size_t keep = plen < sizeof ptext ? plen : sizeof ptext - 1;
    for (uint32_t got = 0; got < plen;) {
        uint8_t chunk[4096];
        size_t n = plen - got < sizeof chunk ? plen - got : sizeof chunk;
        if (fread(chunk, 1, n, fp) != n)
            return bad(ctx, fp, path, "truncated parameter text");
        crc = crc_update(crc, chunk, n);
        if (got < keep)
            memcpy(ptext + got, chunk, keep - got < n ? keep - got : n);
        got += (uint32_t)n;
    }
    ptext[keep] = 0;
    if (fread(tail, 1, 8, fp) != 8)
        return bad(ctx, fp, path, "truncated header");
    crc = crc_update(crc, tail, 8);
    if (get64(tail) != bytes)
        return bad(ctx, fp, path, "payload length does not match the dimensions");
    if ((uint64_t)sb.st_size != (uint64_t)HEAD_LEN + plen + 8 + bytes + 4) {
        char msg[160];
        snprintf(msg, sizeof msg, "file is %lld bytes, its header promises %llu (truncated "
                 "or damaged)", (long long)sb.st_size,
                 (unsigned long long)(HEAD_LEN + plen + 8 + (uint64_t)bytes + 4));
        return bad(ctx, fp, path, msg);
    }
    vw_classified *cv;
    int st = vw_classified_new(ctx, &cv, dim, spacing, (int)color);
    if (st) {
        fclose(fp);
        return vw__err_prefix(ctx, "reading cache %s", path);
    }
    if (fread(cv->data, 1, bytes, fp) != bytes || fread(sum, 1, 4, fp) != 4) {
        vw_classified_free(cv);
        return bad(ctx, fp, path, "truncated payload");
    }
    fclose(fp);
    crc = crc_update(crc, cv->data, bytes);
    if ((uint32_t)crc != get32(sum)) {
        vw_classified_free(cv);
        return vw__err(ctx, VW_ERR_FORMAT, "reading cache %s: checksum mismatch (the file is "
                       "damaged)", path);
    }
    if (params && size) {
        strncpy(params, ptext, size - 1);
        params[size - 1] = 0;
    }
    *out = cv;
    return VW_OK;
}
