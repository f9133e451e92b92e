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
#define CACHE_VERSION 1u        /* a baked classified volume */
#define CACHE_VERSION_CAMERA 2u /* + the camera mode's normal plane */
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

/* The normal plane as little-endian bytes, in pieces: CRC and write. */
static int normals_out(const uint16_t *nrm, size_t count, uLong *crc, FILE *fp)
{
    uint8_t buf[8192];
    for (size_t v = 0; v < count;) {
        size_t n = count - v < sizeof buf / 2 ? count - v : sizeof buf / 2;
        for (size_t t = 0; t < n; t++) {
            buf[2 * t] = (uint8_t)(nrm[v + t] & 255);
            buf[2 * t + 1] = (uint8_t)(nrm[v + t] >> 8);
        }
        if (crc)
            *crc = crc_update(*crc, buf, 2 * n);
        if (fp && fwrite(buf, 1, 2 * n, fp) != 2 * n)
            return -1;
        v += n;
    }
    return 0;
}

static int normals_in(uint16_t *nrm, size_t count, uLong *crc, FILE *fp)
{
    uint8_t buf[8192];
    for (size_t v = 0; v < count;) {
        size_t n = count - v < sizeof buf / 2 ? count - v : sizeof buf / 2;
        if (fread(buf, 1, 2 * n, fp) != 2 * n)
            return -1;
        *crc = crc_update(*crc, buf, 2 * n);
        for (size_t t = 0; t < n; t++)
            nrm[v + t] = (uint16_t)(buf[2 * t] | buf[2 * t + 1] << 8);
        v += n;
    }
    return 0;
}

int vw_cache_write(vw_ctx *ctx, const char *path, const vw_classified *cv, const char *params)
{
    size_t count = cv->dim[0] * cv->dim[1] * cv->dim[2];
    uint8_t ntail[8];
    put64(ntail, (uint64_t)count * 2);
    uint8_t head[HEAD_LEN], tail[8];
    size_t plen = params ? strlen(params) : 0;
    size_t bytes = cv->dim[0] * cv->dim[1] * cv->dim[2] * ((size_t)cv->color + 1);
    if (plen > MAX_PARAMS)
        plen = MAX_PARAMS;
    memcpy(head, CACHE_MAGIC, 8);
    put32(head + 8, cv->normal ? CACHE_VERSION_CAMERA : CACHE_VERSION);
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
    if (cv->normal) {
        crc = crc_update(crc, ntail, 8);
        normals_out(cv->normal, count, &crc, NULL);
    }
    uint8_t sum[4];
    put32(sum, (uint32_t)crc);

    vw_outfile out;
    int st = vw__out_open(ctx, &out, path);
    if (st)
        return st;
    if (fwrite(head, 1, sizeof head, out.fp) != sizeof head ||
        (plen && fwrite(params, 1, plen, out.fp) != plen) || fwrite(tail, 1, 8, out.fp) != 8 ||
        fwrite(cv->data, 1, bytes, out.fp) != bytes ||
        (cv->normal && (fwrite(ntail, 1, 8, out.fp) != 8 ||
                        normals_out(cv->normal, count, NULL, out.fp))) ||
        fwrite(sum, 1, 4, out.fp) != 4) {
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
    if (version != CACHE_VERSION && version != CACHE_VERSION_CAMERA) {
        fclose(fp);
        return vw__err(ctx, VW_ERR_FORMAT, "reading cache %s: version %u, this voxwarp reads "
                       "versions %u and %u (make it again with voxwarp prep)", path, version,
                       CACHE_VERSION, CACHE_VERSION_CAMERA);
    }
    int camera = version == CACHE_VERSION_CAMERA;
    if (color != 1 && color != 3)
        return bad(ctx, fp, path, "color mode is not 1 or 3");
    if (plen > MAX_PARAMS)
        return bad(ctx, fp, path, "parameter text too long");
    size_t dim[3], bytes, count, nbytes = 0;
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
    if (!vw__mul3(dim[0], dim[1], dim[2], &count) || !vw__mul(count, color + 1, &bytes) ||
        (camera && !vw__mul(count, 2, &nbytes)))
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
    uint64_t want = (uint64_t)HEAD_LEN + plen + 8 + bytes + 4 + (camera ? 8 + nbytes : 0);
    if ((uint64_t)sb.st_size != want) {
        char msg[160];
        snprintf(msg, sizeof msg, "file is %lld bytes, its header promises %llu (truncated "
                 "or damaged)", (long long)sb.st_size, (unsigned long long)want);
        return bad(ctx, fp, path, msg);
    }
    vw_classified *cv;
    int st = vw_classified_new(ctx, &cv, dim, spacing, (int)color);
    if (st) {
        fclose(fp);
        return vw__err_prefix(ctx, "reading cache %s", path);
    }
    if (camera && (st = vw_classified_add_normals(cv))) {
        fclose(fp);
        vw_classified_free(cv);
        return vw__err_prefix(ctx, "reading cache %s", path);
    }
    uint8_t ntail[8];
    int short_read = fread(cv->data, 1, bytes, fp) != bytes;
    crc = crc_update(crc, cv->data, bytes);
    if (!short_read && camera) {
        short_read = fread(ntail, 1, 8, fp) != 8 || get64(ntail) != nbytes;
        if (!short_read) {
            crc = crc_update(crc, ntail, 8);
            short_read = normals_in(cv->normal, count, &crc, fp) != 0;
        }
    }
    if (short_read || fread(sum, 1, 4, fp) != 4) {
        vw_classified_free(cv);
        return bad(ctx, fp, path, "truncated payload");
    }
    fclose(fp);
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
