/* fileio.c - atomic output files and whole-file input. */
#include "vw_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

/* On 32-bit Linux (armhf) the default 32-bit off_t and ino_t make stat()
 * and readdir() fail with EOVERFLOW on files over 2 GiB, on large inode
 * numbers (XFS, NFS) and on 64-bit directory offsets (ext4 under
 * qemu-user): read_stack.c would find no slices in a folder. */
_Static_assert(sizeof(off_t) >= 8 && sizeof(ino_t) >= 8,
               "build voxwarp with -D_FILE_OFFSET_BITS=64 (the Makefile does)");

int vw__out_open(vw_ctx *ctx, vw_outfile *out, const char *path)
{
    size_t n = strlen(path);
    memset(out, 0, sizeof *out);
    out->path = vw__strdup(ctx, path);
    out->tmp = vw__malloc(ctx, n + 16);
    if (!out->path || !out->tmp) {
        vw__free(ctx, out->path);
        vw__free(ctx, out->tmp);
        return ctx->status;
    }
    snprintf(out->tmp, n + 16, "%s.XXXXXX", path);
    int fd = mkstemp(out->tmp);
    if (fd < 0) {
        int e = errno;
        vw__free(ctx, out->path);
        vw__free(ctx, out->tmp);
        out->path = out->tmp = NULL;
        return vw__err(ctx, VW_ERR_IO, "writing %s: %s", path, strerror(e));
    }
    /* mkstemp makes 0600; give the file the usual permissions. */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    out->fp = fdopen(fd, "wb");
    if (!out->fp) {
        int e = errno;
        close(fd);
        unlink(out->tmp);
        vw__free(ctx, out->path);
        vw__free(ctx, out->tmp);
        out->path = out->tmp = NULL;
        return vw__err(ctx, VW_ERR_IO, "writing %s: %s", path, strerror(e));
    }
    return VW_OK;
}

static void out_release(vw_ctx *ctx, vw_outfile *out)
{
    vw__free(ctx, out->path);
    vw__free(ctx, out->tmp);
    memset(out, 0, sizeof *out);
}

void vw__out_abort(vw_ctx *ctx, vw_outfile *out)
{
    if (out->fp)
        fclose(out->fp);
    if (out->tmp)
        unlink(out->tmp);
    out_release(ctx, out);
}

int vw__out_commit(vw_ctx *ctx, vw_outfile *out)
{
    int e = 0;
    if (fflush(out->fp) != 0 || ferror(out->fp))
        e = errno ? errno : EIO;
    if (!e && fsync(fileno(out->fp)) != 0 && errno != EINVAL && errno != EROFS)
        e = errno;
    if (fclose(out->fp) != 0 && !e)
        e = errno ? errno : EIO;
    out->fp = NULL;
    if (!e && rename(out->tmp, out->path) != 0)
        e = errno;
    if (e) {
        unlink(out->tmp);
        vw__err(ctx, VW_ERR_IO, "writing %s: %s", out->path, strerror(e));
        out_release(ctx, out);
        return VW_ERR_IO;
    }
    out_release(ctx, out);
    return VW_OK;
}

int vw__read_file(vw_ctx *ctx, const char *path, unsigned char **data, size_t *len, size_t max)
{
    *data = NULL;
    *len = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return vw__err(ctx, VW_ERR_IO, "reading %s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(fp);
        return vw__err(ctx, VW_ERR_IO, "reading %s: not a regular file", path);
    }
    size_t size = (size_t)st.st_size;
    if (max && size > max) {
        fclose(fp);
        return vw__err(ctx, VW_ERR_LIMIT, "reading %s: file of %zu bytes exceeds the limit of %zu",
                       path, size, max);
    }
    unsigned char *buf = vw__malloc(ctx, size ? size : 1);
    if (!buf) {
        fclose(fp);
        return vw__err_prefix(ctx, "reading %s", path);
    }
    size_t got = fread(buf, 1, size, fp);
    int bad = ferror(fp);
    fclose(fp);
    if (bad || got != size) {
        vw__free(ctx, buf);
        return vw__err(ctx, VW_ERR_IO, "reading %s: read %zu of %zu bytes", path, got, size);
    }
    *data = buf;
    *len = size;
    return VW_OK;
}

/* ---- input ---- */

/* Reads n bytes at offset off (off < 0: from the stream's position) into
 * dst; *got is how many came before the end of the file.  A signal that
 * interrupts the read is retried unless it interrupted the context. */
static int read_fd(vw_ctx *ctx, int fd, unsigned char *dst, size_t n, off_t off, size_t *got,
                   const char *name)
{
    *got = 0;
    while (*got < n) {
        size_t want = n - *got > ((size_t)1 << 30) ? (size_t)1 << 30 : n - *got;
        ssize_t r = off < 0 ? read(fd, dst + *got, want)
                            : pread(fd, dst + *got, want, off + (off_t)*got);
        if (r == 0)
            break;
        if (r < 0) {
            if (errno == EINTR && !vw_ctx_interrupted(ctx))
                continue;
            if (errno == EINTR)
                return vw__err(ctx, VW_ERR_INTERRUPTED, "reading %s: interrupted", name);
            return vw__err(ctx, VW_ERR_IO, "reading %s: %s", name, strerror(errno));
        }
        *got += (size_t)r;
    }
    return VW_OK;
}

static void close_fd(vw_infile *f)
{
    if (f->fd >= 0 && f->own_fd)
        close(f->fd);
    f->fd = -1;
}

static int shrank(vw_ctx *ctx, const vw_infile *f, size_t at)
{
    return vw__err(ctx, VW_ERR_IO, "reading %s: the file shrank while it was read (it had %zu "
                   "bytes, it ends at %zu)", f->name, f->len, at);
}

/* A stream (stdin, a pipe, a device) read to its end into a growing,
 * counted buffer. */
static int read_stream(vw_ctx *ctx, vw_infile *f)
{
    size_t cap = 0;
    for (;;) {
        if (f->len == cap) {
            size_t ncap = cap ? cap * 2 : (size_t)1 << 20;
            if (ncap < cap)
                return vw__err(ctx, VW_ERR_LIMIT, "reading %s: too large", f->name);
            unsigned char *nb = vw__realloc(ctx, f->buf, ncap);
            if (!nb)
                return vw__err_prefix(ctx, "reading %s", f->name);
            f->buf = nb;
            cap = ncap;
        }
        size_t got;
        int st = read_fd(ctx, f->fd, f->buf + f->len, cap - f->len, -1, &got, f->name);
        if (st)
            return st;
        if (got == 0)
            break;
        f->len += got;
    }
    f->loaded = f->len;
    return VW_OK;
}

int vw__in_open(vw_ctx *ctx, vw_infile *f, const char *path, const char *name, size_t prefix)
{
    memset(f, 0, sizeof *f);
    f->name = name;
    int is_stdin = strcmp(path, "-") == 0;
    f->fd = is_stdin ? STDIN_FILENO : open(path, O_RDONLY);
    f->own_fd = !is_stdin;
    if (f->fd < 0) {
        f->fd = -1; /* the path as given: which file was not found matters */
        return vw__err(ctx, VW_ERR_IO, "reading %s: %s", path, strerror(errno));
    }
    struct stat st;
    int rc;
    if (fstat(f->fd, &st) != 0) {
        rc = vw__err(ctx, VW_ERR_IO, "reading %s: %s", name, strerror(errno));
    } else if (S_ISDIR(st.st_mode)) {
        rc = vw__err(ctx, VW_ERR_IO, "reading %s: is a folder", name);
    } else if (!S_ISREG(st.st_mode)) {
        rc = read_stream(ctx, f);
    } else if ((uintmax_t)st.st_size > SIZE_MAX / 2) {
        rc = vw__err(ctx, VW_ERR_LIMIT, "reading %s: file of %jd bytes is too large", name,
                     (intmax_t)st.st_size);
    } else {
        f->len = (size_t)st.st_size;
        if (f->len <= prefix) {
            f->buf = vw__malloc(ctx, f->len ? f->len : 1);
        } else {
            /* untouched pages of the reservation are neither memory nor
             * swap; only what is read is counted */
            void *p = mmap(NULL, f->len, PROT_READ | PROT_WRITE,
                           MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
            if (p != MAP_FAILED) {
                f->buf = p;
                f->reserved = f->len;
            } else {
                vw__err(ctx, VW_ERR_NOMEM, "cannot reserve %zu bytes of address space",
                        f->len);
            }
        }
        rc = f->buf ? vw__in_load(ctx, f, f->len < prefix ? f->len : prefix)
                    : vw__err_prefix(ctx, "reading %s", name);
    }
    if (rc)
        vw__in_close(ctx, f);
    else if (f->loaded == f->len)
        close_fd(f);
    return rc;
}

int vw__in_load(vw_ctx *ctx, vw_infile *f, size_t end)
{
    if (end <= f->loaded)
        return VW_OK;
    size_t n = end - f->loaded, got;
    if (f->reserved) {
        if (vw__charge(ctx, n, "reading the file"))
            return vw__err_prefix(ctx, "reading %s", f->name);
        f->charged += n;
    }
    int st = read_fd(ctx, f->fd, f->buf + f->loaded, n, (off_t)f->loaded, &got, f->name);
    if (!st && got < n)
        st = shrank(ctx, f, f->loaded + got);
    if (st)
        return st;
    f->loaded = end;
    if (f->loaded == f->len)
        close_fd(f);
    return VW_OK;
}

int vw__in_pread(vw_ctx *ctx, vw_infile *f, void *dst, size_t off, size_t n)
{
    size_t got;
    int st = read_fd(ctx, f->fd, dst, n, (off_t)off, &got, f->name);
    return st ? st : got < n ? shrank(ctx, f, off + got) : VW_OK;
}

void vw__in_close(vw_ctx *ctx, vw_infile *f)
{
    close_fd(f);
    if (f->reserved)
        munmap(f->buf, f->reserved);
    else
        vw__free(ctx, f->buf);
    vw__uncharge(ctx, f->charged);
    memset(f, 0, sizeof *f);
    f->fd = -1;
}
