/* fileio.c - atomic output files and whole-file input. */
#include "vw_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* On 32-bit Linux (armhf) the default 32-bit off_t and ino_t make stat()
 * and readdir() fail with EOVERFLOW on files over 2 GiB, on large inode
 * numbers (XFS, NFS) and on 64-bit directory offsets (ext4 under
 * qemu-user): read_stack.c would find no slices in a folder. */
_Static_assert(sizeof(off_t) >= 8 && sizeof(ino_t) >= 8,
               "build voxwarp with -D_FILE_OFFSET_BITS=64 (the Makefile does)");

/* The name a symbolic link at `path` finally points to (a relative target
 * is relative to the link's folder), or a copy of path if it is not a
 * link; a dangling link gives the name to create.  NULL with errno set
 * (ELOOP after 40 links, as the kernel) or the context's message. */
static char *follow_links(vw_ctx *ctx, const char *path)
{
    char *cur = vw__strdup(ctx, path);
    for (int hops = 0; cur; hops++) {
        struct stat st;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode))
            return cur;
        char target[PATH_MAX];
        ssize_t n = hops == 40 ? -1 : readlink(cur, target, sizeof target - 1);
        if (n < 0 || (size_t)n >= sizeof target - 1) {
            int e = hops == 40 ? ELOOP : n < 0 ? errno : ENAMETOOLONG;
            vw__free(ctx, cur);
            errno = e;
            return NULL;
        }
        target[n] = 0;
        const char *slash = strrchr(cur, '/');
        size_t dir = target[0] == '/' || !slash ? 0 : (size_t)(slash - cur) + 1;
        char *next = vw__malloc(ctx, dir + (size_t)n + 1);
        if (next) {
            memcpy(next, cur, dir);
            memcpy(next + dir, target, (size_t)n + 1);
        }
        vw__free(ctx, cur);
        cur = next;
    }
    errno = 0; /* out of memory: the context has the message */
    return NULL;
}

/* A new empty file with a short name (".vw" and six characters: a name of
 * NAME_MAX characters still leaves room) in folder `dir` of length dlen
 * (0: the current folder), made with mode 0666 so that the kernel applies
 * the umask: reading the umask takes setting it, which is not safe while
 * other threads create files (rotate's jobs).  Returns its descriptor, -1
 * (errno) or -2 (no memory). */
static int make_temp(vw_ctx *ctx, vw_outfile *out, const char *dir, size_t dlen)
{
    static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    out->tmp = vw__malloc(ctx, dlen + 11);
    if (!out->tmp)
        return -2; /* the context has the message */
    memcpy(out->tmp, dir, dlen);
    if (dlen && dir[dlen - 1] != '/')
        out->tmp[dlen++] = '/';
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t x = (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 30) ^
                 ((uint64_t)getpid() << 20) ^ (uintptr_t)out;
    int fd = -1;
    for (int tries = 0; fd < 0 && tries < 100; tries++) {
        /* splitmix64 of the time, the process, the caller's record (apart
         * for writers at the same time) and the try */
        uint64_t z = x + 0x9e3779b97f4a7c15u * (uint64_t)(tries + 1);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
        z ^= z >> 31;
        char *p = out->tmp + dlen;
        memcpy(p, ".vw", 3);
        for (int k = 0; k < 6; k++, z /= 36)
            p[3 + k] = digits[z % 36];
        p[9] = 0;
        fd = open(out->tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd < 0 && errno != EEXIST)
            break;
    }
    if (fd < 0) {
        int e = errno;
        vw__free(ctx, out->tmp);
        out->tmp = NULL;
        errno = e;
    }
    return fd;
}

static void out_release(vw_ctx *ctx, vw_outfile *out)
{
    vw__free(ctx, out->path);
    vw__free(ctx, out->tmp);
    vw__free(ctx, out->dest);
    memset(out, 0, sizeof *out);
}

/* Gives up opening: e is the reason (0: the message is already set). */
static int out_fail(vw_ctx *ctx, vw_outfile *out, int e)
{
    int st = e ? vw__err(ctx, VW_ERR_IO, "writing %s: %s", out->path, strerror(e))
               : ctx->status;
    if (out->direct && out->direct != stdout)
        fclose(out->direct);
    out_release(ctx, out);
    return st;
}

static int out_setup(vw_ctx *ctx, vw_outfile *out, const char *path, int named)
{
    memset(out, 0, sizeof *out);
    int to_stdout = strcmp(path, "-") == 0;
    out->path = vw__strdup(ctx, to_stdout ? "standard output" : path);
    if (!out->path)
        return ctx->status;
    struct stat st;
    memset(&st, 0, sizeof st);
    int have = 0;
    if (to_stdout) {
        out->direct = stdout;
    } else {
        /* stat follows the links, also the kernel's (/dev/stdout) */
        have = stat(path, &st) == 0;
        if (have && S_ISDIR(st.st_mode))
            return out_fail(ctx, out, EISDIR);
        if (have && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
            /* opening a FIFO waits for its reader, as the shell's > does */
            int fd = open(path, O_WRONLY | O_NOCTTY | O_CLOEXEC);
            if (fd < 0 || !(out->direct = fdopen(fd, "wb"))) {
                int e = errno;
                if (fd >= 0)
                    close(fd);
                return out_fail(ctx, out, e);
            }
        } else if (have && !S_ISREG(st.st_mode)) {
            vw__err(ctx, VW_ERR_IO, "writing %s: not a regular file, character device or FIFO",
                    path);
            return out_fail(ctx, out, 0);
        } else if (!(out->dest = follow_links(ctx, path))) {
            return out_fail(ctx, out, errno);
        }
    }
    if (out->direct && !named) {
        out->fp = out->direct;
        return VW_OK;
    }
    int fd;
    if (out->direct) {
        const char *dir = getenv("TMPDIR");
        if (!dir || !*dir)
            dir = "/tmp";
        fd = make_temp(ctx, out, dir, strlen(dir));
    } else {
        const char *slash = strrchr(out->dest, '/');
        fd = make_temp(ctx, out, out->dest, slash ? (size_t)(slash - out->dest) + 1 : 0);
    }
    if (fd < 0)
        return out_fail(ctx, out, fd == -2 ? 0 : errno);
    if (have && S_ISREG(st.st_mode))
        fchmod(fd, st.st_mode & 07777); /* a replaced file keeps its permissions */
    if (named) {
        close(fd);
        return VW_OK;
    }
    if (!(out->fp = fdopen(fd, "wb"))) {
        int e = errno;
        close(fd);
        unlink(out->tmp);
        return out_fail(ctx, out, e);
    }
    return VW_OK;
}

int vw__out_open(vw_ctx *ctx, vw_outfile *out, const char *path)
{
    return out_setup(ctx, out, path, 0);
}

int vw__out_open_named(vw_ctx *ctx, vw_outfile *out, const char *path)
{
    return out_setup(ctx, out, path, 1);
}

void vw__out_abort(vw_ctx *ctx, vw_outfile *out)
{
    if (out->fp && out->fp != out->direct)
        fclose(out->fp);
    if (out->direct && out->direct != stdout)
        fclose(out->direct);
    if (out->tmp)
        unlink(out->tmp);
    out_release(ctx, out);
}

/* Copies the finished temporary file into the device, FIFO or stdout. */
static int copy_out(const char *from, FILE *to)
{
    FILE *in = fopen(from, "rb");
    if (!in)
        return errno;
    char buf[65536];
    size_t n;
    int e = 0;
    while (!e && (n = fread(buf, 1, sizeof buf, in)) > 0)
        if (fwrite(buf, 1, n, to) != n)
            e = errno ? errno : EIO;
    if (!e && ferror(in))
        e = EIO;
    fclose(in);
    return e;
}

int vw__out_commit(vw_ctx *ctx, vw_outfile *out)
{
    int e = 0;
    errno = 0;
    if (out->fp) {
        if (fflush(out->fp) != 0 || ferror(out->fp))
            e = errno ? errno : EIO;
        if (out->fp != out->direct) {
            if (!e && !ctx->no_file_sync && fsync(fileno(out->fp)) != 0 && errno != EINVAL &&
                errno != EROFS)
                e = errno;
            if (fclose(out->fp) != 0 && !e)
                e = errno ? errno : EIO;
        }
        out->fp = NULL;
    }
    if (out->direct) {
        if (!e && out->tmp)
            e = copy_out(out->tmp, out->direct);
        if (out->tmp)
            unlink(out->tmp);
        if (!e && (fflush(out->direct) != 0 || ferror(out->direct)))
            e = errno ? errno : EIO;
        if (out->direct != stdout && fclose(out->direct) != 0 && !e)
            e = errno ? errno : EIO;
        out->direct = NULL;
    } else if (!e && rename(out->tmp, out->dest) != 0) {
        e = errno;
    }
    if (e) {
        if (out->tmp)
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

void vw_ctx_set_file_sync(vw_ctx *ctx, int on) { ctx->no_file_sync = !on; }

int vw_sync_dir(vw_ctx *ctx, const char *path)
{
    struct stat st;
    char *dir = NULL;
    if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode)) { /* a file (or a name): its folder */
        const char *slash = strrchr(path, '/');
        size_t n = slash ? (size_t)(slash - path) + (slash == path) : 1;
        if (!(dir = vw__malloc(ctx, n + 1)))
            return ctx->status;
        memcpy(dir, slash ? path : ".", n);
        dir[n] = 0;
    }
    /* The folder's entries (the renames) only.  A syncfs of the whole file
     * system, measured after a 120-frame rotate on a disk shared with
     * other work, waited 1 s (everyone's dirty pages): as long as the
     * per-frame fsyncs it would replace, and all of it at the end.  The
     * files' data follows with the kernel's writeback. */
    int fd = open(dir ? dir : path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    int e = fd < 0 ? errno : 0;
    if (!e && fsync(fd) != 0 && errno != EINVAL && errno != EROFS)
        e = errno;
    if (fd >= 0)
        close(fd);
    vw__free(ctx, dir);
    if (e)
        return vw__err(ctx, VW_ERR_IO, "syncing %s: %s", path, strerror(e));
    return VW_OK;
}
