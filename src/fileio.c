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

int vw__map_file(vw_ctx *ctx, const char *path, unsigned char **map, size_t *len)
{
    (void)ctx;
    *map = NULL;
    *len = 0;
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return VW_ERR_UNSUPPORTED;
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size <= 0 ||
        (uintmax_t)st.st_size > SIZE_MAX) {
        close(fd);
        return VW_ERR_UNSUPPORTED;
    }
    void *p = mmap(NULL, (size_t)st.st_size, PROT_READ, MAP_PRIVATE, fd, 0);
    close(fd);
    if (p == MAP_FAILED)
        return VW_ERR_UNSUPPORTED;
    *map = p;
    *len = (size_t)st.st_size;
    return VW_OK;
}

void vw__unmap_file(unsigned char *map, size_t len)
{
    if (map)
        munmap(map, len);
}

void vw__drop_pages(const unsigned char *from, const unsigned char *to)
{
    long ps = sysconf(_SC_PAGESIZE);
    if (ps <= 0)
        return;
    uintptr_t a = ((uintptr_t)from + (uintptr_t)ps - 1) & ~((uintptr_t)ps - 1);
    uintptr_t b = (uintptr_t)to & ~((uintptr_t)ps - 1);
    if (b > a)
        madvise((void *)a, b - a, MADV_DONTNEED); /* advice: failure changes nothing */
}
