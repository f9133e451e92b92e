/* read_internal.h - what the volume readers (read*.c, gz.c, formats.c)
 * share.
 *
 * Every single-file reader is a parser over a buffer of the whole file;
 * a file path is known only to resolve detached data files.  That keeps
 * one code path for files and memory (vw_volume_read_mem, fuzzing).  Of a
 * large file only the first bytes are in the buffer at first (see
 * vw__src.file): the raw payload goes through vw__vol_fill, anything else
 * past the headers through vw__src_need first.
 * Only readers of several files or of OpenImageIO formats (slice stacks,
 * DICOM series, TIFF pages, VDB) take a path. */
#ifndef VW_READ_INTERNAL_H
#define VW_READ_INTERNAL_H

#include "bytes.h"
#include "vw_internal.h"
#include "zalloc.h"

typedef struct vw__src {
    vw_ctx *ctx;
    const unsigned char *buf;
    size_t len;
    const char *name;         /* for messages ("head.nrrd") */
    const char *path;         /* NULL for memory buffers */
    const vw_read_opts *opts; /* never NULL */
    /* the file buf belongs to, or NULL (memory: all len bytes are there).
     * Bytes of the file past file->loaded are not in buf yet: a reader
     * hands a raw payload to vw__vol_fill, which reads it straight into
     * the volume, and calls vw__src_need before touching other bytes
     * there (or vw__src_header for a text header). */
    vw_infile *file;
} vw__src;

/* The readers: parse src into a new volume.  Each writes its own errors. */
int vw__read_raw(const vw__src *src, vw_volume **out);
int vw__read_nrrd(const vw__src *src, vw_volume **out);
int vw__read_nifti(const vw__src *src, vw_volume **out);
int vw__read_meta(const vw__src *src, vw_volume **out);
int vw__read_mrc(const vw__src *src, vw_volume **out);
int vw__read_den(const vw__src *src, vw_volume **out);
/* The path readers read files themselves (folders, series, pages): the
 * public vw_stack_read, vw_dicom_read, vw_multipage_read, and: */
int vw__read_vdb(vw_ctx *ctx, vw_volume **out, const char *path, const vw_stack_opts *o);

/* ---- formats.c: the registry of volume formats ----
 * One row per reader; detection, --format names, error messages and help
 * texts all come from this table, so adding a reader is its file and its
 * row.  Detection of a path: first a row flagged VW__FMT_SPEC claims a
 * folder or a glob / %d pattern that is not a file; then the path readers
 * in table order, by extension or probe; then the file's bytes go to the
 * buffer readers' probes in table order, then their extensions, then a
 * gzip stream to the VW__FMT_GZIP row. */
enum {
    VW__FMT_OIIO = 1,     /* reads only through OpenImageIO (the plugin) */
    VW__FMT_GZIP = 2,     /* a gzip stream no other row claims is this format */
    VW__FMT_SPEC = 4,     /* claims folders, globs and %d patterns */
    VW__FMT_EXISTING = 8, /* claims only files that exist (else the plain
                             file error says what is wrong) */
};
typedef struct vw__format {
    const char *name;    /* for --format and vw_volume.format */
    const char *aliases; /* other names --format accepts, space-separated */
    const char *title;   /* what it is, for messages ("NRRD") */
    const char *about;   /* one line for help texts */
    const char *exts;    /* extensions it claims, space-separated, no dots */
    /* 1 if a file's first len bytes are this format (a buffer reader's
     * probe sees the whole file, a path reader's the first 132 bytes);
     * NULL: no magic */
    int (*probe)(const unsigned char *head, size_t len);
    /* one of the two: a parser over the file's bytes (the row's name goes
     * to vw_volume.format), or a reader of a path, which names the volume
     * itself (then that name is one of the row's aliases, so that what
     * `info` prints, --format takes) */
    int (*read_buf)(const vw__src *src, vw_volume **out);
    int (*read_path)(vw_ctx *ctx, vw_volume **out, const char *path, const vw_stack_opts *o);
    unsigned flags;
} vw__format;
/* The i-th row (from 0), NULL past the last.  (A function, not an
 * exported array: the library holds no global data symbols.) */
const vw__format *vw__format_at(size_t i);
/* The row `name` names (its name or an alias, any case), or NULL. */
const vw__format *vw__format_find(const char *name);
/* "A, B or C": the titles of the formats detected by their bytes, for
 * the message about a file none of them recognizes (truncated to size). */
void vw__format_titles(char *buf, size_t size);
/* 1 if name ends in "." and one of the space-separated exts (any case). */
int vw__format_has_ext(const vw__format *f, const char *name);

/* ---- read_paths.c: file lists ---- */
/* Natural order of file names: runs of digits compare by value ("img2" <
 * "img10"), everything else bytewise.  strcmp-like result. */
int vw__natcmp(const char *a, const char *b);
/* Expands a name into file paths in natural order: a folder (its regular
 * files, hidden ones skipped, filtered by `accept` if not NULL), a glob
 * ("dir/slice*.png"), a printf pattern with one integer conversion
 * ("img_%03d.png": numbers from 0 or 1 up to the first missing one), or a
 * file.  *paths and each string are vw__malloc'd: free with
 * vw__paths_free. */
int vw__paths_list(vw_ctx *ctx, const char *spec, int (*accept)(const char *path),
                   char ***paths, size_t *n);
void vw__paths_free(vw_ctx *ctx, char **paths, size_t n);
/* 1 if s holds a printf integer conversion ("%03d"). */
int vw__path_is_pattern(const char *s);

/* ---- read_dicom.c ---- */
/* 1 if the bytes start with a DICOM preamble ("DICM" at byte 128). */
int vw__dicom_probe(const unsigned char *head, size_t len);
/* 1 if the file is named *.dcm or starts with a DICOM preamble. */
int vw__is_dicom(const char *path);
/* Reads the series among `paths` (spec names them in messages). */
int vw__dicom_read_list(vw_ctx *ctx, vw_volume **out, const char *spec, char **paths,
                        size_t n, const vw_stack_opts *opts);

/* ---- read.c: helpers ---- */
/* A new volume for a header's dims (each must be >= 1) and type, after
 * checking overflow and the memory limit; errors name src and `what`. */
int vw__vol_alloc(const vw__src *src, vw_volume **out, const size_t dim[3], vw_type type);
/* Copies the volume's bytes from data[0..avail), swapping to the machine's
 * order when `big` differs from it.  A short buffer is an error naming the
 * bytes expected and found ("data of N voxels needs M bytes, found K"). */
int vw__vol_fill(const vw__src *src, vw_volume *vol, const unsigned char *data,
                 size_t avail, int big_endian, const char *where);
/* Makes sure the bytes p[0, n) of src are in memory (a no-op for memory
 * buffers and for bytes not from src's file, e.g. detached data). */
int vw__src_need(const vw__src *src, const unsigned char *p, size_t n);
/* For a text header that ends at the first of `ends` (e.g. "\n\n"; a
 * marker that does not end in '\n' means the end of its line): makes sure
 * the whole header is in memory, reading the whole file if it does not
 * end within the part already read. */
int vw__src_header(const vw__src *src, const char *const *ends);
/* Checks spacing s of axis `axis` (finite, > 0) read from `field`; writes
 * the error if not.  Skipped (VW_OK) when the caller overrides spacing. */
int vw__check_spacing(const vw__src *src, const char *field, int axis, double s);
/* Loads a detached data file named in a header, relative to the header's
 * folder; refused when opts->allow_detached is 0 or src is memory. */
int vw__read_detached(const vw__src *src, const char *field, const char *fname,
                      unsigned char **data, size_t *len);
/* Appends a note to the caller's opts->hints buffer ("; " between notes). */
void vw__hint(const vw__src *src, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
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
    size_t out;    /* bytes inflated so far (read or skipped) */
    int open, done;
} vw__gz;
int vw__gz_open(vw__gz *gz, const vw__src *src, const unsigned char *in, size_t len);
/* Inflates exactly n bytes into out; fewer is an error naming `what`,
 * the bytes expected and found. */
int vw__gz_read(vw__gz *gz, void *out, size_t n, const char *what);
/* Inflates and discards n bytes. */
int vw__gz_skip(vw__gz *gz, size_t n, const char *what);
/* Checks the stream's end: it must end where the bytes read so far
 * (the size the header declares) do, so that zlib verifies the checksum
 * (corruption inside the data is caught, not read), and a stream that
 * inflates further is refused: "gzip data inflates to more than the N
 * bytes the header declares" (`what` = "gzip data"). */
int vw__gz_finish(vw__gz *gz, const char *what);
/* For a stream that holds more than was read (the further volumes of a
 * 4-D NIfTI): inflates on within 64 KiB, so that a small file's checksum
 * is still verified, and accepts what follows. */
int vw__gz_finish_partial(vw__gz *gz, const char *what);
void vw__gz_close(vw__gz *gz);
/* Checks that `compressed` bytes can expand to `expected` at all (deflate
 * expands at most about 1032:1): refuses a header whose promised size the
 * stream cannot hold before anything is allocated for it. */
int vw__gz_plausible(const vw__src *src, size_t compressed, size_t expected);
/* One call: inflates the stream in[0..len) into exactly n bytes of out. */
int vw__inflate(const vw__src *src, const unsigned char *in, size_t len, void *out, size_t n,
                const char *what);
int vw__is_gzip(const unsigned char *p, size_t len);

#endif
