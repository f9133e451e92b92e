/* gz.c - inflating gzip / zlib streams held in memory, with a hard cap.
 *
 * Defence against decompression bombs: output goes only into the caller's
 * buffer of the size the header promised, so inflation stops there; and
 * before the caller allocates that buffer, vw__gz_plausible refuses sizes
 * the compressed bytes cannot possibly produce. */
#include "read_internal.h"

#include <limits.h>
#include <string.h>

/* Deflate's best case is 258 bytes from about 2 bits, i.e. ~1032:1.  With
 * slack for headers, a stream of c bytes inflates to at most this. */
#define VW_GZ_MAX_RATIO 1040u

void *vw__zalloc(void *ctx, unsigned items, unsigned size)
{
    return vw__calloc(ctx, items, size);
}

void vw__zfree(void *ctx, void *p)
{
    vw__free(ctx, p);
}

int vw__is_gzip(const unsigned char *p, size_t len)
{
    return len >= 3 && p[0] == 0x1f && p[1] == 0x8b && p[2] == 8;
}

int vw__gz_plausible(const vw__src *src, size_t compressed, size_t expected)
{
    size_t most;
    if (!vw__mul(compressed, VW_GZ_MAX_RATIO, &most))
        return VW_OK;
    if (expected > most + 1024)
        return vw__err(src->ctx, VW_ERR_FORMAT,
                       "reading %s: %zu compressed bytes cannot hold the %zu bytes the header "
                       "promises", src->name, compressed, expected);
    return VW_OK;
}

int vw__gz_open(vw__gz *gz, const vw__src *src, const unsigned char *in, size_t len)
{
    memset(gz, 0, sizeof *gz);
    int st = vw__src_need(src, in, len); /* the compressed bytes, whole */
    if (st)
        return st;
    gz->src = *src;
    gz->src.buf = in;
    gz->src.len = len;
    gz->zs.zalloc = vw__zalloc;
    gz->zs.zfree = vw__zfree;
    gz->zs.opaque = src->ctx;
    /* 15 + 32: a 32 KiB window, zlib or gzip header detected automatically */
    int z = inflateInit2(&gz->zs, 15 + 32);
    if (z != Z_OK) {
        if (z == Z_MEM_ERROR) /* vw__zalloc wrote the message */
            return vw__err_prefix(src->ctx, "reading %s: starting zlib", src->name);
        return vw__err(src->ctx, VW_ERR_NOMEM, "reading %s: cannot start zlib (%d)",
                       src->name, z);
    }
    gz->open = 1;
    return VW_OK;
}

void vw__gz_close(vw__gz *gz)
{
    if (gz->open)
        inflateEnd(&gz->zs);
    gz->open = 0;
}

/* Inflates up to n bytes into out (NULL: into a scratch buffer, discarded);
 * *got receives how many came out. */
static int gz_pull(vw__gz *gz, unsigned char *out, size_t n, size_t *got, const char *what)
{
    unsigned char scratch[16384];
    vw_ctx *ctx = gz->src.ctx;
    *got = 0;
    while (*got < n && !gz->done) {
        size_t want = n - *got;
        if (!out && want > sizeof scratch)
            want = sizeof scratch;
        if (want > UINT_MAX)
            want = UINT_MAX;
        size_t inleft = gz->src.len - gz->in_pos;
        gz->zs.next_in = (Bytef *)(gz->src.buf + gz->in_pos);
        gz->zs.avail_in = (uInt)(inleft > UINT_MAX ? UINT_MAX : inleft);
        gz->zs.next_out = out ? out + *got : scratch;
        gz->zs.avail_out = (uInt)want;
        uInt in0 = gz->zs.avail_in;
        int z = inflate(&gz->zs, Z_NO_FLUSH);
        gz->in_pos += in0 - gz->zs.avail_in;
        *got += want - gz->zs.avail_out;
        gz->out += want - gz->zs.avail_out;
        if (z == Z_STREAM_END) {
            /* another gzip member may follow (gzip files may be concatenated) */
            if (gz->src.len - gz->in_pos >= 3 && vw__is_gzip(gz->src.buf + gz->in_pos, 3)) {
                if (inflateReset(&gz->zs) != Z_OK)
                    gz->done = 1;
            } else {
                gz->done = 1;
            }
        } else if (z == Z_BUF_ERROR && gz->in_pos >= gz->src.len) {
            return vw__err(ctx, VW_ERR_FORMAT,
                           "reading %s: %s: compressed stream ends early (truncated file?)",
                           gz->src.name, what);
        } else if (z == Z_MEM_ERROR) {
            return vw__err_prefix(ctx, "reading %s: %s: inflating", gz->src.name, what);
        } else if (z != Z_OK && z != Z_BUF_ERROR) {
            return vw__err(ctx, VW_ERR_FORMAT, "reading %s: %s: corrupt compressed data (%s)",
                           gz->src.name, what, gz->zs.msg ? gz->zs.msg : "zlib error");
        }
    }
    return VW_OK;
}

int vw__gz_read(vw__gz *gz, void *out, size_t n, const char *what)
{
    size_t got;
    int st = gz_pull(gz, out, n, &got, what);
    if (st)
        return st;
    if (got < n)
        return vw__err(gz->src.ctx, VW_ERR_FORMAT,
                       "reading %s: %s: expected %zu bytes after decompression, found %zu",
                       gz->src.name, what, n, got);
    return VW_OK;
}

int vw__gz_skip(vw__gz *gz, size_t n, const char *what)
{
    return vw__gz_read(gz, NULL, n, what);
}

int vw__gz_finish(vw__gz *gz, const char *what)
{
    size_t got, declared = gz->out;
    unsigned char extra[1];
    /* inflating on to the end of the stream makes zlib check the gzip CRC
     * (or zlib Adler-32); one byte more than declared is already too many */
    int st = gz_pull(gz, extra, 1, &got, what);
    if (!st && got)
        st = vw__err(gz->src.ctx, VW_ERR_FORMAT,
                     "reading %s: %s inflates to more than the %zu bytes the header "
                     "declares", gz->src.name, what, declared);
    return st;
}

int vw__gz_finish_partial(vw__gz *gz, const char *what)
{
    size_t got;
    return gz_pull(gz, NULL, 65536, &got, what);
}

int vw__inflate(const vw__src *src, const unsigned char *in, size_t len, void *out, size_t n,
                const char *what)
{
    vw__gz gz;
    int st = vw__gz_open(&gz, src, in, len);
    if (st)
        return st;
    st = vw__gz_read(&gz, out, n, what);
    if (!st)
        st = vw__gz_finish(&gz, what);
    vw__gz_close(&gz);
    return st;
}
