/* vw_internal.h - declarations shared by the library's sources only. */
#ifndef VW_INTERNAL_H
#define VW_INTERNAL_H

#include "voxwarp.h"
#include "vw_test.h" /* vw_factor, used by the renderer */

#include <stdarg.h>
#include <stdatomic.h>
#include <signal.h>
#include <stdio.h>

#define VW_ERRLEN 1024

typedef struct vw_pool vw_pool;

struct vw_ctx {
    vw_allocator alloc;
    int status;
    char err[VW_ERRLEN];
    vw_warn_fn warn;
    void *warn_user;
    int threads;
    size_t max_memory;
    /* the context whose limit and in-use total are charged as well (one
     * level: never itself shared), or NULL (vw_ctx_share_memory) */
    vw_ctx *budget;
    atomic_size_t in_use;
    atomic_size_t peak;
    atomic_size_t nalloc;
    /* set by a signal handler, read by the worker threads: a lock-free
     * atomic is both async-signal-safe and free of data races */
    atomic_int interrupted;
    vw_pool *pool;
    int no_file_sync; /* vw_ctx_set_file_sync(ctx, 0): no fsync per output file */
};

/* ---- core.c ---- */
/* Sets the context's error and returns `status` (so: return vw__err(...)).
 * The message is formatted like printf. */
int vw__err(vw_ctx *ctx, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Prefixes the context's current message with "what: ", keeping status. */
int vw__err_prefix(vw_ctx *ctx, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
void vw__warn(vw_ctx *ctx, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* Allocation through the context's hooks, with memory accounting against
 * the limit.  On failure these write the error ("out of memory allocating N
 * bytes" / "... exceeds the memory limit") and return NULL. */
void *vw__malloc(vw_ctx *ctx, size_t size);
void *vw__calloc(vw_ctx *ctx, size_t n, size_t size); /* zeroed, n*size checked */
/* vw__malloc for a block the caller can do without (it has a slower path):
 * a failure leaves the context's error and status as they were. */
void *vw__malloc_optional(vw_ctx *ctx, size_t size);
void *vw__realloc(vw_ctx *ctx, void *ptr, size_t size);
void vw__free(vw_ctx *ctx, void *ptr);
char *vw__strdup(vw_ctx *ctx, const char *s);
/* Would `size` more bytes stay within the memory limit?  Writes the error
 * (VW_ERR_LIMIT, naming `what`) and returns it if not, else VW_OK.  Use it
 * before work whose size a header promises (e.g. decompression). */
int vw__check_budget(vw_ctx *ctx, size_t size, const char *what);
/* Counts `size` bytes the library holds outside the allocator (e.g. pages
 * of an anonymous mapping) against the memory limit, or fails like
 * vw__check_budget; vw__uncharge gives them back. */
int vw__charge(vw_ctx *ctx, size_t size, const char *what);
void vw__uncharge(vw_ctx *ctx, size_t size);

/* Overflow-checked size arithmetic: return 0 on overflow. */
int vw__mul(size_t a, size_t b, size_t *out);
int vw__mul3(size_t a, size_t b, size_t c, size_t *out);
int vw__add(size_t a, size_t b, size_t *out);

/* ---- factor.c ---- */
/* The axis order of principal axis c (factor.c): perm = { i', j', k' = c },
 * i' along the scanlines, j' the rows of a slice: (c + 1, c + 2) mod 3,
 * swapped when spacing says axis c + 1 is coarser than c + 2 (j' is the
 * coarser one).  The factorization and the run-length encodings must agree
 * on it, so both ask here. */
void vw__axis_perm(int c, const double spacing[3], int perm[3]);
/* vw_factor_view with the intermediate image's pixels per voxel along
 * both slice axes set by ss as in vw_shearwarp_set_supersample (1..16
 * forced; 0 vw__supersample_auto per axis; -N the same, at most N). */
int vw__factor(vw_ctx *ctx, vw_factor *f, const double M[3][4], const size_t dim[3],
               const double spacing[3], int ss);
/* The automatic pixels per voxel of principal axis c along i' (which = 0:
 * columns) or j' (which = 1: rows): r = h / h_min (that axis's spacing
 * over the smallest of the three) rounded, when r >= 1.5, at most
 * VW_SUPERSAMPLE_MAX; else 1.  So samples are no farther apart than about
 * the finest voxel spacing, the ray caster's step. */
int vw__supersample_auto(const double spacing[3], int c, int which);
/* The pixels per voxel a setting gives (vw_shearwarp_set_supersample's
 * ss: > 0 forced, 0 automatic, -N automatic but at most N). */
int vw__supersample_pick(int ss, const double spacing[3], int c, int which);

/* ---- volume.c ---- */
/* The n-th element of an array of `type` as a double. */
double vw__sample_get(const void *data, vw_type type, size_t n);

/* ---- threads.c ---- */
/* Calls fn(arg, begin, end, worker) over [0, n) in chunks of `chunk` items
 * taken in order by up to `threads` workers (0 = the context's setting).
 * `worker` is in [0, threads) and identifies per-worker scratch.  Chunks
 * are dealt dynamically, so fn must make each item's result independent of
 * which worker computes it (that is what keeps images bit-identical).
 * Returns VW_OK: if the pool cannot start, fn runs serially on the calling
 * thread (the same result) and the context's error is left as it was. */
typedef void (*vw_range_fn)(void *arg, size_t begin, size_t end, int worker);
int vw__parallel_for(vw_ctx *ctx, int threads, size_t n, size_t chunk,
                     vw_range_fn fn, void *arg);
/* vw__parallel_for for a loop whose partial result the caller throws
 * away: once the context is interrupted no further chunk starts, and it
 * returns VW_ERR_INTERRUPTED ("interrupted", for the caller to prefix). */
int vw__parallel_for_int(vw_ctx *ctx, int threads, size_t n, size_t chunk,
                         vw_range_fn fn, void *arg);
/* Effective thread count for a request (0 = the context's setting). */
int vw__threads(const vw_ctx *ctx, int requested);
void vw__pool_free(vw_ctx *ctx);

/* ---- stats.c ---- */
/* Exact percentiles (as vw_volume_percentiles) from a histogram h of nb
 * bins, bin b holding the value b - off, n = the sum of h (> 0). */
void vw__hist_percentiles(const size_t *h, size_t nb, double off, size_t n, const double *p,
                          int np, double *out);

/* ---- fileio.c: atomic output ---- */
/* An output file.  A regular file (or a new name) is written under a short
 * temporary name in its folder and renamed over the name only by
 * vw__out_commit, so an interrupted or failed write never leaves a partial
 * file and never destroys an existing one; a symbolic link is followed and
 * its target replaced that way.  A character device (/dev/null) or a FIFO
 * is written in place, and "-" is standard output: renaming over those
 * would replace the device or pipe by a regular file. */
typedef struct vw_outfile {
    FILE *fp;     /* where the caller writes (NULL when opened by name) */
    char *path;   /* the name in messages */
    char *tmp;    /* the temporary file, NULL when writing in place */
    char *dest;   /* what tmp is renamed to (symbolic links followed) */
    FILE *direct; /* the device, FIFO or stdout written in place */
} vw_outfile;
int vw__out_open(vw_ctx *ctx, vw_outfile *out, const char *path);
/* For writers that need a file name (OpenImageIO): out->tmp is a reserved
 * empty file to write by name and out->fp is NULL.  When the destination is
 * written in place, tmp is in $TMPDIR (or /tmp) and vw__out_commit copies it
 * there. */
int vw__out_open_named(vw_ctx *ctx, vw_outfile *out, const char *path);
/* Flushes, fsyncs, closes and renames (or copies).  On any error removes
 * the temporary file and returns the error. */
int vw__out_commit(vw_ctx *ctx, vw_outfile *out);
/* Closes and removes the temporary file (no error possible). */
void vw__out_abort(vw_ctx *ctx, vw_outfile *out);

/* Reads a whole file into memory (through the context's allocator), at most
 * `max` bytes (0 = the memory limit, if any); errors name the path. */
int vw__read_file(vw_ctx *ctx, const char *path, unsigned char **data,
                  size_t *len, size_t max);
/* ---- fileio.c: input ----
 * A file to parse: buf has len bytes, of which [0, loaded) are read.
 * A regular file larger than a prefix is read lazily: buf is reserved
 * (anonymous memory, untouched pages cost nothing) and only its first
 * bytes are read; the rest is read on demand, straight into the
 * destination where possible (vw__in_pread), so the file and the volume
 * are never both resident.  Reading with read() rather than a map of the
 * file: a map turns a file truncated while it is read into SIGBUS, which
 * a library cannot handle; read() turns it into an error.  Stdin ("-"),
 * pipes and other streams are read whole.  What is read is counted
 * against the memory limit. */
typedef struct vw_infile {
    int fd;             /* open while [loaded, len) remains to be read, else -1 */
    int own_fd;         /* 0 for standard input: not closed */
    unsigned char *buf;
    size_t len, loaded;
    size_t reserved;    /* > 0: buf is an anonymous mapping of this size */
    size_t charged;     /* bytes counted against the memory limit */
    const char *name;   /* for messages */
} vw_infile;
/* Opens path ("-": standard input) and reads its first bytes (at least
 * `prefix`, all of a file no larger; a stream whole).  Errors name `name`. */
int vw__in_open(vw_ctx *ctx, vw_infile *f, const char *path, const char *name, size_t prefix);
/* Makes buf[0, end) read (end <= len).  A file that ends early is an
 * error: "the file shrank while it was read". */
int vw__in_load(vw_ctx *ctx, vw_infile *f, size_t end);
/* Reads n bytes at offset off of the file into dst, bypassing buf: the
 * bytes [off, off + n) of buf stay unread.  Needs off + n <= len. */
int vw__in_pread(vw_ctx *ctx, vw_infile *f, void *dst, size_t off, size_t n);
void vw__in_close(vw_ctx *ctx, vw_infile *f);

/* A gray classified volume as RGB (the gray value in every channel);
 * on failure the message is prefixed with `what` (merge.c). */
int vw__classified_rgb(vw_ctx *ctx, vw_classified **out, const vw_classified *g,
                       const char *what);
/* VW_OK if a and b are classified for the same lighting (both with a
 * normal plane, or neither), else VW_ERR_ARG prefixed with `what`. */
int vw__classified_same_lighting(vw_ctx *ctx, const vw_classified *a, const vw_classified *b,
                                 const char *what);

/* ---- the camera mode's normal code (vw_normal_encode) ---- */
/* The direction (not unit) of octahedral cell (u, v), 0..255 each. */
static inline void vw__normal_cell(int u, int v, float d[3])
{
    float px = (float)u * (1.0f / 127.5f) - 1.0f, py = (float)v * (1.0f / 127.5f) - 1.0f;
    float z = 1.0f - __builtin_fabsf(px) - __builtin_fabsf(py);
    if (z < 0) {
        float qx = (1.0f - __builtin_fabsf(py)) * (px < 0 ? -1.0f : 1.0f);
        float qy = (1.0f - __builtin_fabsf(px)) * (py < 0 ? -1.0f : 1.0f);
        px = qx;
        py = qy;
    }
    d[0] = px;
    d[1] = py;
    d[2] = z;
}

/* The octahedral code of the direction (x, y, z) (any length > 0; a zero
 * vector is code 0): the cell of the map nearest to its point.  (Choosing
 * the nearest direction among the four cells around the point instead
 * takes the worst error from 0.94 to 0.63 degrees, the median hardly at
 * all, but costs as much as the rest of the precompute.)  The same float
 * operations in one order everywhere, so the slicer and vw_normal_encode
 * give the same code. */
static inline uint16_t vw__normal_code(float x, float y, float z)
{
    float s = __builtin_fabsf(x) + __builtin_fabsf(y) + __builtin_fabsf(z);
    if (!(s > 1e-30f))
        return 0;
    float r = 1.0f / s, px = x * r, py = y * r;
    float qx = __builtin_copysignf(1.0f - __builtin_fabsf(py), px);
    float qy = __builtin_copysignf(1.0f - __builtin_fabsf(px), py);
    px = z < 0 ? qx : px;
    py = z < 0 ? qy : py;
    int u = (int)((px + 1.0f) * 127.5f + 0.5f), v = (int)((py + 1.0f) * 127.5f + 0.5f);
    u = u < 0 ? 0 : u > 255 ? 255 : u;
    v = v < 0 ? 0 : v > 255 ? 255 : v;
    int q = u | v << 8;
    /* code 0 is "no gradient"; its cell's direction, -z, is also code 0xffff */
    return (uint16_t)(q ? q : 0xffff);
}

#endif
