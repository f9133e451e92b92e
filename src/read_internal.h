/* read_internal.h - what the volume readers (read*.c, gz.c) share.
 *
 * Every reader is a parser over a buffer holding the whole file; a file
 * path is known only to resolve detached data files.  That keeps one code
 * path for files and memory (vw_volume_read_mem, fuzzing). */
#ifndef VW_READ_INTERNAL_H
#define VW_READ_INTERNAL_H

#include "vw_internal.h"

#include <zlib.h>

typedef struct vw__src {
    vw_ctx *ctx;
    const unsigned char *buf;
    size_t len;
    const char *name;         /* for messages ("head.nrrd") */
    const char *path;         /* NULL for memory buffers */
    const vw_read_opts *opts; /* never NULL */
    int mapped;               /* buf is a read-only map of the file (vw__map_file) */
} vw__src;

/* The readers: parse src into a new volume.  Each writes its own errors. */
int vw__read_raw(const vw__src *src, vw_volume **out);
int vw__read_nrrd(const vw__src *src, vw_volume **out);
int vw__read_nifti(const vw__src *src, vw_volume **out);
int vw__read_meta(const vw__src *src, vw_volume **out);
int vw__read_mrc(const vw__src *src, vw_volume **out);
int vw__read_den(const vw__src *src, vw_volume **out);

/* ---- read.c: helpers ---- */
/* A new volume for a header's dims (each must be >= 1) and type, after
 * checking overflow and the memory limit; errors name src and `what`. */
int vw__vol_alloc(const vw__src *src, vw_volume **out, const size_t dim[3], vw_type type);
/* Copies the volume's bytes from data[0..avail), swapping to the machine's
 * order when `big` differs from it.  A short buffer is an error naming the
 * bytes expected and found ("data of N voxels needs M bytes, found K"). */
int vw__vol_fill(const vw__src *src, vw_volume *vol, const unsigned char *data,
                 size_t avail, int big_endian, const char *where);
/* Swaps n elements of `size` bytes in place (size 1: nothing). */
void vw__swap(void *data, size_t n, size_t size);
int vw__host_big_endian(void);
/* Checks spacing s of axis `axis` (finite, > 0) read from `field`; writes
 * the error if not.  Skipped (VW_OK) when the caller overrides spacing. */
int vw__check_spacing(const vw__src *src, const char *field, int axis, double s);
/* Loads a detached data file named in a header, relative to the header's
 * folder; refused when opts->allow_detached is 0 or src is memory. */
int vw__read_detached(const vw__src *src, const char *field, const char *fname,
                      unsigned char **data, size_t *len);
/* Appends a note to the caller's opts->hints buffer ("; " between notes). */
void vw__hint(const vw__src *src, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Reads unsigned / signed integers and IEEE floats from a byte buffer. */
uint16_t vw__get16(const unsigned char *p, int big);
uint32_t vw__get32(const unsigned char *p, int big);
float vw__getf32(const unsigned char *p, int big);
/* ASCII case-insensitive prefix / equality on bounded strings. */
int vw__ieq(const char *a, const char *b);
/* The text header line that starts at b[pos] (b has len bytes): returns its
 * length without the '\n' and a trailing '\r'; *next is the offset just
 * past the '\n' (len for a last line without one). */
size_t vw__header_line(const char *b, size_t len, size_t pos, size_t *next);

/* ---- gz.c: zlib / gzip inflation with a hard output cap ---- */
/* An inflating reader over an in-memory gzip or zlib stream (detected by
 * its header).  Concatenated gzip members are read as one stream.  Output
 * is only ever produced into the caller's buffer, so the output cap is the
 * size the caller expects: a stream that would expand further is never
 * inflated further.  zlib's state is allocated through the context. */
typedef struct vw__gz {
    vw__src src;
    z_stream zs;
    size_t in_pos; /* bytes of input consumed */
    int open, done;
} vw__gz;
int vw__gz_open(vw__gz *gz, const vw__src *src, const unsigned char *in, size_t len);
/* Inflates exactly n bytes into out; fewer is an error naming `what`,
 * the bytes expected and found. */
int vw__gz_read(vw__gz *gz, void *out, size_t n, const char *what);
/* Inflates and discards n bytes. */
int vw__gz_skip(vw__gz *gz, size_t n, const char *what);
/* Inflates on to the stream's end (within 64 KiB), so that zlib verifies
 * the checksum: corruption inside the data is caught, not read. */
int vw__gz_finish(vw__gz *gz, const char *what);
void vw__gz_close(vw__gz *gz);
/* Checks that `compressed` bytes can expand to `expected` at all (deflate
 * expands at most about 1032:1): refuses a header whose promised size the
 * stream cannot hold before anything is allocated for it. */
int vw__gz_plausible(const vw__src *src, size_t compressed, size_t expected);
/* One call: inflates the stream in[0..len) into exactly n bytes of out. */
int vw__inflate(const vw__src *src, const unsigned char *in, size_t len, void *out, size_t n,
                const char *what);
int vw__is_gzip(const unsigned char *p, size_t len);
/* zlib allocation hooks through the context (opaque = the vw_ctx). */
void *vw__zalloc(void *ctx, unsigned items, unsigned size);
void vw__zfree(void *ctx, void *p);

#endif
