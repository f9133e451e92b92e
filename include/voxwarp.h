/*
 * voxwarp.h - volume rendering of surfaces from sampled 3-D data.
 *
 * This is the only public header, and it is the manual.  The pipeline
 * follows M. Levoy, "Display of Surfaces from Volume Data" (IEEE CG&A,
 * 1988) and renders with the shear-warp factorization of P. Lacroute and
 * M. Levoy (SIGGRAPH 1994):
 *
 *   file --read--> vw_volume --prep--> vw_volume (float, [0,1])
 *        --gradient/shade/classify--> vw_classified (color + opacity)
 *        --rle--> vw_rle (three run-length encodings)
 *   vw_view --camera--> object-to-image matrix
 *   vw_rle + view --shear-warp--> vw_image      (fast path)
 *   vw_classified + view --raycast--> vw_image  (reference)
 *
 * Conventions used everywhere:
 *  - Status: every function that can fail returns an int status: VW_OK (0)
 *    or a negative vw_status code.  The function that detects the problem
 *    writes one message into its context (vw_ctx_error()), starting with
 *    what was being done ("reading head.nrrd: ...").  Callers propagate the
 *    code.  Nothing in the library calls exit() or abort(); running out of
 *    memory is an error like any other (VW_ERR_NOMEM).
 *  - Ownership: every _new / _read has a _free that accepts NULL.  An
 *    object remembers its context; the context must outlive it.
 *  - Threads: a context is used by one thread at a time; finished objects
 *    (volumes, classified volumes, encodings) are read-only and may be read
 *    by several threads at once, each rendering with its own context.
 *  - Voxel index space: voxel (i, j, k), i fastest in memory, centers at
 *    integer coordinates; physical position = index * spacing.
 *  - Opacity reference length L0: a classified voxel's opacity is the
 *    opacity of a path of length L0 = the smallest voxel spacing.  A sample
 *    spacing L (physical) turns opacity a into 1 - (1 - a)^(L / L0), and
 *    the (opacity-weighted) color is scaled by the same factor.
 *  - Both renderers interpolate opacity-corrected, opacity-weighted
 *    (premultiplied) voxel values; the classified volume itself stores
 *    straight (not premultiplied) 8-bit color, which keeps the color of a
 *    faint voxel exact.
 *  - Names: functions vw_<noun>_<verb>, types vw_<noun>, macros VW_.  A
 *    function that makes an object stores it in *out and returns a
 *    status; the caller owns the object and frees it with the matching
 *    _free (vw_volume_free for every function that makes a vw_volume,
 *    whatever its name).  _new makes one from nothing or from another
 *    object, _read from a file, _wrap over the caller's memory (borrowed,
 *    never freed by the library), _open starts a file written in pieces;
 *    the stages are named after what they do (vw_prep, vw_classify_volume,
 *    vw_rle_build, vw_phantom).  Option structs have an _init that sets
 *    the defaults: call it, then set fields by name (never initialize one
 *    by position: fields may be added).
 *
 * The sections follow the pipeline, top to bottom:
 *   1. contexts, errors, version      7. run-length encodings
 *   2. the volume                     8. the view (camera)
 *   3. reading and writing volumes    9. the renderers
 *   4. preparation                   10. images and image files
 *   5. shading and classification    11. utilities
 *   6. the classified volume, the precompute and its cache
 *  12. merged visualizations (geometry, a second volume), regions, masks,
 *      probabilities, label maps
 *  13. projection modes (MIP, MinIP, average), colormaps, antialiasing
 */
#ifndef VOXWARP_H
#define VOXWARP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ================================================================== */
/* 1. Contexts, errors, version                                       */
/* ================================================================== */

/* Every call takes a context (or an object that remembers one): it holds
 * the allocator, the last error message, the thread count and the memory
 * limit.  Errors are returned as a negative vw_status; the message of the
 * function that found the problem is then in vw_ctx_error(). */

/* The version of this header; vw_version() is the library's, so a program
 * can check that the two agree. */
#define VW_VERSION_MAJOR 0
#define VW_VERSION_MINOR 1
#define VW_VERSION_PATCH 0
#define VW_VERSION_STRING "0.1.0"

/* The renderers (section 9) draw into images, defined in section 10. */
typedef struct vw_image vw_image;

typedef enum vw_status {
    VW_OK = 0,
    VW_ERR_IO = -1,          /* cannot open, read or write a file */
    VW_ERR_FORMAT = -2,      /* a file's content is malformed */
    VW_ERR_NOMEM = -3,       /* an allocation failed */
    VW_ERR_ARG = -4,         /* an invalid argument or parameter */
    VW_ERR_LIMIT = -5,       /* a size or memory limit would be exceeded */
    VW_ERR_UNSUPPORTED = -6, /* valid but not supported (or not built in) */
    VW_ERR_INTERRUPTED = -7  /* stopped by vw_ctx_interrupt() */
} vw_status;

/* Allocation hooks.  `user` is passed to every call.  The library
 * allocates only through these (libpng, zlib, stdio and thread stacks
 * allocate on their own).  NULL members fall back to the C library, except
 * that with a malloc_fn and no realloc_fn, realloc is done as malloc_fn +
 * copy + free_fn.  An arena allocator passes a free_fn that does nothing.
 * Calls may come from the context's worker threads (vw_ctx_set_threads),
 * so hooks must be thread-safe unless the context uses one thread.
 * Blocks must be aligned as malloc's are (16 bytes on x86-64: the SSE2
 * paths rely on it); a misaligned block from malloc_fn is handed back to
 * free_fn and the allocation fails with VW_ERR_ARG (realloc_fn's blocks
 * are trusted to keep the alignment their malloc_fn block had). */
typedef struct vw_allocator {
    void *(*malloc_fn)(size_t size, void *user);
    void *(*realloc_fn)(void *ptr, size_t size, void *user);
    void (*free_fn)(void *ptr, void *user);
    void *user;
} vw_allocator;

typedef struct vw_ctx vw_ctx;

/* A context: allocator, error message, thread count, memory limit.  There
 * is no global mutable state: two contexts may be used from two threads at
 * once.  One context must not be used by two threads at once.  Returns NULL
 * only if its own allocation fails.  `alloc` is copied; NULL = libc. */
vw_ctx *vw_ctx_new(const vw_allocator *alloc);
void vw_ctx_free(vw_ctx *ctx);

/* The message of the most recent error ("" if none).  Owned by ctx.
 * Messages and warnings are escaped as by vw_text_escape (they may quote a
 * file's bytes), so they are safe to print on a terminal. */
const char *vw_ctx_error(const vw_ctx *ctx);
/* The status of the most recent error (VW_OK if none). */
int vw_ctx_status(const vw_ctx *ctx);
void vw_ctx_clear_error(vw_ctx *ctx);

/* Warnings (e.g. a non-orthogonal MRC cell): by default printed to stderr
 * as "voxwarp: warning: ...".  A NULL handler silences them. */
typedef void (*vw_warn_fn)(const char *message, void *user);
void vw_ctx_set_warning_handler(vw_ctx *ctx, vw_warn_fn fn, void *user);

/* Worker threads used by the renderers and the precompute (0 = all
 * online cores, the default).  Images are bit-identical for any count. */
void vw_ctx_set_threads(vw_ctx *ctx, int threads);
int vw_ctx_threads(const vw_ctx *ctx);

/* Upper bound on the bytes the library holds allocated at once through
 * this context (0 = no limit, the default).  An allocation that would
 * exceed it fails with VW_ERR_LIMIT and a message naming the limit. */
void vw_ctx_set_max_memory(vw_ctx *ctx, size_t bytes);
size_t vw_ctx_max_memory(const vw_ctx *ctx);
/* Makes ctx's allocations count against owner's limit and in-use total as
 * well as its own, so that contexts working side by side (one per thread)
 * share one budget: owner's memory in use and peak then include theirs.
 * Call it before allocating through ctx; owner must outlive ctx.  An owner
 * that shares another's budget passes that one on (one level); NULL
 * undoes it. */
void vw_ctx_share_memory(vw_ctx *ctx, vw_ctx *owner);
/* Bytes currently allocated through the context, and the peak so far. */
size_t vw_ctx_memory_in_use(const vw_ctx *ctx);
size_t vw_ctx_memory_peak(const vw_ctx *ctx);

/* Output files (vw_png_write, vw_image_write, vw_cache_write, ...) are
 * written under a temporary name in their folder and renamed into place
 * only when complete, so an interrupted or failed write never leaves a
 * partial file.  By default each file is also fsynced before its rename
 * (on disk when the call returns).  on = 0 drops that per-file fsync for
 * this context (the rename still happens only after the complete write, so
 * an interruption never leaves a partial file; a power failure may lose
 * the latest files' data, as for most image tools): for a sequence of many
 * files, whose folder vw_sync_dir then syncs once. */
void vw_ctx_set_file_sync(vw_ctx *ctx, int on);
/* Fsyncs the folder `path` (or the folder of the file `path`): its entries,
 * i.e. the renames of the files written there.  VW_ERR_IO naming path on
 * failure. */
int vw_sync_dir(vw_ctx *ctx, const char *path);
/* Number of successful allocations (malloc + realloc) made so far. */
size_t vw_ctx_alloc_count(const vw_ctx *ctx);

/* Ask long-running work (a render, a rotation sequence) to stop at its next
 * check; it then returns VW_ERR_INTERRUPTED.  Async-signal-safe. */
void vw_ctx_interrupt(vw_ctx *ctx);
int vw_ctx_interrupted(const vw_ctx *ctx);

/* Copies the text src into dst (cap bytes, always terminated if cap > 0)
 * with every control character (C0, DEL, C1) and every byte that is not
 * part of valid UTF-8 written as \xNN (ESC is \x1b), so that text taken
 * from a file cannot send escape sequences to a terminal.  Stops before a
 * piece that does not fit.  Returns the length of dst. */
size_t vw_text_escape(char *dst, size_t cap, const char *src);

/* A short name of a status ("ok", "i/o error", "invalid argument", ...;
 * "unknown error" for another value).  A static string. */
const char *vw_status_name(int status);
/* "MAJOR.MINOR.PATCH": the version of the library linked in (VW_VERSION_STRING of the
 * header it was built with).  A static string. */
const char *vw_version(void);

/* ================================================================== */
/* 2. The volume                                                      */
/* ================================================================== */

/* The input of the pipeline: a regular 3-D grid of scalar samples f0 of
 * any of eight types (the paper's f0 at the voxel centers), with a
 * physical voxel spacing.
 * Made by the readers (section 3), by vw_volume_new (zero-filled), by
 * vw_volume_wrap (over the caller's own samples) or by vw_phantom. */

typedef enum vw_type {
    VW_U8 = 1, VW_I8, VW_U16, VW_I16, VW_U32, VW_I32, VW_F32, VW_F64
} vw_type;

size_t vw_type_size(vw_type type);      /* bytes per voxel, 0 if unknown */
const char *vw_type_name(vw_type type); /* "u8", "i16", "f32", ... */
/* Parses "u8", "uint8", "int16", "float", "f32", "double", ...; returns
 * VW_OK or VW_ERR_ARG (no message written: the caller knows the context). */
int vw_type_parse(const char *name, vw_type *out);

/* Which way the patient lies in a volume (medical files say so: NIfTI
 * sform / qform, NRRD space directions, MetaImage TransformMatrix, DICOM
 * Image Orientation).  voxwarp shows every volume in one patient frame,
 * LPS, DICOM's: +x toward the patient's left, +y posterior, +z superior.
 * The readers bring a volume into it (vw_volume_reorient) by reordering
 * its voxels, exactly: flips and axis permutations of the samples and the
 * spacing, never a resampling.  So the same head stored RAS, LAS, LPS or
 * with its axes in another order gives the same voxels, and a view
 * (section 8: up +z, azimuth 0, the viewer on the -y side) shows its face,
 * the patient's left on the picture's right.  A frame rotated off the
 * anatomical axes (oblique) cannot be reordered exactly: the voxels go to
 * the nearest anatomical frame and the rotation is not applied (a
 * warning says so).  Files without orientation (den, raw, MRC, slices,
 * phantoms) keep their index order; a view takes their axes as L, P, S.
 * Letters: the direction each index axis i, j, k increases toward, one of
 * L/R, P/A, S/I each ("RAS": i toward the patient's right, j anterior, k
 * superior; the NIfTI and DICOM sense of the letters). */
typedef struct vw_orient {
    char axes[4];    /* the voxels' frame now: "LPS" after reorienting,
                        as stored with vw_read_opts.file_order; "" unknown */
    char stored[4];  /* the frame the file stored the voxels in ("" unknown) */
    double oblique;  /* the largest angle in degrees between a stored
                        axis and its anatomical axis (0: aligned) */
    char source[40]; /* the header field it came from ("NIfTI sform",
                        "NRRD space directions", ...), "" if none */
} vw_orient;

/* A scalar volume.  Values are kept exactly as read (no conversion), in the
 * machine's byte order, i fastest: voxel (i,j,k) is element
 * (k * dim[1] + j) * dim[0] + i of `data`.  Read-only once made: several
 * threads may read one volume. */
typedef struct vw_volume {
    vw_ctx *ctx;
    size_t dim[3];      /* each >= 1 */
    double spacing[3];  /* physical size of a voxel, finite and > 0 */
    vw_type type;
    void *data;         /* the samples (see owned) */
    char format[16];    /* reader that produced it ("nrrd", ...), or "" */
    int owned;          /* 1: data is freed by vw_volume_free (every
                           function that makes a volume but
                           vw_volume_wrap); 0: borrowed from the caller */
    vw_orient orient;   /* the patient frame, all zero if unknown */
    double origin[3];   /* physical position of voxel (0, 0, 0); voxel
                           (i, j, k) lies at origin + (i, j, k) * spacing
                           (vw_grid).  MRC/CCP4 maps: Angstrom (the ORIGIN
                           words if not all 0, else NXSTART NYSTART NZSTART
                           * spacing, as ChimeraX places maps).  Oriented
                           volumes (NRRD space origin, NIfTI sform srow_*[3]
                           or qform qoffset_*, DICOM Image Position
                           (Patient) of the first slice in the stacking
                           order, MetaImage Offset): in LPS patient
                           coordinates (NIfTI's RAS x and y negated), of
                           the voxel 0 the volume has after reordering
                           (vw_volume_reorient moves it; with
                           vw_read_opts.file_order the stored voxel 0).  An
                           oblique frame's rotation is dropped about the
                           stored voxel 0, whose position stays exact.
                           0 when the file gives none. */
} vw_volume;

/* A zero-filled volume; spacing 1.  Checks dim[0]*dim[1]*dim[2]*size for
 * overflow (VW_ERR_LIMIT) and against the memory limit before allocating.
 * *out is the caller's: vw_volume_free. */
int vw_volume_new(vw_ctx *ctx, vw_volume **out, const size_t dim[3],
                  vw_type type);
/* A volume over the caller's samples (no copy): `data` holds size bytes,
 * at least dim[0]*dim[1]*dim[2] voxels of `type` in the layout above,
 * aligned for the type; spacing 1 (set vol->spacing after).  VW_ERR_ARG
 * for a NULL, misaligned or too small buffer or a bad type or dimension,
 * VW_ERR_LIMIT if the dimensions overflow.  The buffer is borrowed: it
 * must outlive the volume, the library only reads it, and vw_volume_free
 * frees the volume but not the buffer. */
int vw_volume_wrap(vw_ctx *ctx, vw_volume **out, const size_t dim[3], vw_type type,
                   void *data, size_t size);
/* Frees the volume and, if owned, its data.  Accepts NULL. */
void vw_volume_free(vw_volume *vol);
size_t vw_volume_count(const vw_volume *vol); /* number of voxels */
/* Value of voxel (i, j, k) as a double (no bounds check). */
double vw_volume_get(const vw_volume *vol, size_t i, size_t j, size_t k);
/* Value of the n-th voxel in memory order as a double. */
double vw_volume_get_index(const vw_volume *vol, size_t n);
/* Reorders the voxels and the spacing of a volume whose vol->orient.axes
 * is known into LPS (vol->orient.axes becomes "LPS"); nothing to do for an
 * unknown or LPS frame.  Flips alone are done in place; a permutation of
 * the axes makes a new buffer (then owned), so a wrapped volume's own
 * buffer is left as it was.  VW_ERR_ARG for letters that are not one of
 * L/R, P/A, S/I each, VW_ERR_NOMEM / VW_ERR_LIMIT if the copy cannot be
 * made (the volume is then unchanged).  The readers call it. */
int vw_volume_reorient(vw_volume *vol);

/* ================================================================== */
/* 3. Reading and writing volumes                                     */
/* ================================================================== */

/* Every reader makes a new vw_volume (*out, the caller's: vw_volume_free)
 * holding the file's values unconverted, with the file's spacing.  The
 * volume-file formats are parsed by the library itself; slice stacks and
 * DICOM series too for PNG and DICOM files; other image formats go through
 * OpenImageIO when it is built. */

/* ---- volume files ---- */

/* Reading a volume.  Formats (auto-detected from the magic bytes,
 * then from the file name's extension; `format` forces one):
 *   "nrrd"   NRRD .nrrd / .nhdr (attached or detached data; raw, gzip and
 *            text encodings; every scalar type except 64-bit integers)
 *   "nifti"  NIfTI-1 / NIfTI-2 .nii, .nii.gz, .hdr + .img (scl_slope /
 *            scl_inter applied -> f32, f64 beyond its range; a 4-D file
 *            gives its first volume)
 *   "meta"   MetaImage .mha / .mhd (+ data file; CompressedData = zlib)
 *   "mrc"    MRC2014 / CCP4 maps .mrc .map .ccp4 (modes 0,1,2,6; axes
 *            permuted to x, y, z order)
 *   "den"    VolPack .den (uint8)
 *   "raw"    headerless: raw_dim, raw_type, raw_big_endian, raw_offset
 * 4-D files with size-1 axes are squeezed to 3-D; 2-D files become one
 * slice.  Values are kept exactly (no conversion) except NIfTI scaling.
 * The patient frame (vw_orient): NIfTI sform (sform_code > 0), else qform
 * (qform_code > 0); NRRD space directions in a space named
 * right-anterior-superior, left-anterior-superior or
 * left-posterior-superior (or RAS, LAS, LPS; "-time" allowed); MetaImage
 * TransformMatrix (ITK's LPS directions), else AnatomicalOrientation
 * (ITK's letters, which name where each axis comes from: "RAI" = LPS).
 * Unless opts->file_order, such a volume is reordered to LPS.
 * Image formats (vw_have_oiio and the readers after it, below): a folder,
 * a glob or a printf pattern is a slice stack or DICOM series
 * (vw_stack_read); .dcm files "dicom"; .tif/.tiff "tiff" (every page a
 * slice); .vdb "vdb"; .png, .jpg and other 2-D images "stack" (one slice);
 * `format` "stack", "dicom", "tiff" or "vdb" forces one of those. */
typedef struct vw_read_opts {
    const char *format;   /* NULL = auto-detect; else one of the names above */
    size_t raw_dim[3];    /* "raw": dimensions (each >= 1) */
    vw_type raw_type;     /* "raw": voxel type */
    int raw_big_endian;   /* "raw": 1 = most significant byte first */
    size_t raw_offset;    /* "raw": bytes to skip before the data */
    double spacing[3];    /* used when spacing_set: replaces the file's */
    int spacing_set;
    int allow_detached;   /* 1 (default): NRRD / MetaImage headers may name
                             a separate data file (relative to the header);
                             0 forbids it (fuzzing, untrusted input) */
    int allow_outside;    /* 0 (default): such a file must be named by a
                             relative path inside the header's folder (no
                             absolute path, no ".." above it); 1 allows any
                             path */
    /* hints: an output, not an option.  The read never writes this struct
     * but does write the caller's buffer `hints` points to (hints_size
     * bytes), so one vw_read_opts with a hints buffer must not be used by
     * two reads at once.  NULL (the default): no notes.  The buffer
     * receives the orientation notes a file carries ("space
     * left-posterior-superior", "qform_code 1 (scanner), sform_code 4
     * (MNI)", "MAPC/MAPR/MAPS 3 1 2"), "; " between notes, always
     * terminated and truncated to fit; "" if none.  The frame the voxels
     * were brought into is in vol->orient. */
    char *hints;
    size_t hints_size;
    const char *series;   /* DICOM series UID (see vw_dicom_read), or NULL */
    int channel;          /* slices: 0 luma (default), 1..4 one channel */
    int file_order;       /* 0 (default): a volume whose file gives its
                             patient frame is reordered to LPS (section 2,
                             vw_orient); 1: its voxels stay in the file's
                             index order (vol->orient says how they lie) */
} vw_read_opts;

void vw_read_opts_init(vw_read_opts *opts); /* auto, u8 raw, detached ok */

/* Reads the volume in `path` into a new volume (*out, free with
 * vw_volume_free).  opts may be NULL (defaults).  Errors name the file and
 * the field: "reading a.nrrd: sizes: 3 values expected, found 2". */
int vw_volume_read(vw_ctx *ctx, vw_volume **out, const char *path,
                   const vw_read_opts *opts);
/* The same parsers on a buffer of len bytes (not modified, not kept).
 * `name` is used in messages and for extension-based detection (may be
 * NULL); detached data files are refused (no folder to resolve them in). */
int vw_volume_read_mem(vw_ctx *ctx, vw_volume **out, const void *buf, size_t len,
                       const char *name, const vw_read_opts *opts);
/* Parses the CLI's raw spec "X,Y,Z:TYPE[:little|big][:OFFSET]" into
 * opts (format "raw").  Returns VW_OK or VW_ERR_ARG (no message). */
int vw_read_opts_parse_raw(vw_read_opts *opts, const char *spec);
/* The name of a format detected for a buffer ("nrrd", ...), or NULL. */
const char *vw_format_detect(const void *buf, size_t len, const char *name);

/* The volume formats the readers know, i from 0: the i-th one's name (as
 * --format and vw_volume.format spell it) and a one-line description for
 * help texts; NULL for i past the last. */
const char *vw_format_name(size_t i);
const char *vw_format_about(size_t i);
/* The name of the format `name` names (a name or an alias, any case), or
 * NULL if no reader has it. */
const char *vw_format_canonical(const char *name);
/* Writes every accepted name, the aliases after each format's name
 * ("nrrd, nifti (nii), ..."), to buf (NUL-terminated, truncated to size);
 * returns the length of the whole list, like snprintf. */
size_t vw_format_list(char *buf, size_t size);

/* ---- image formats as volumes: slice stacks, multi-page TIFF, DICOM
 * series, OpenVDB ---- */

/* OpenImageIO is optional (make OIIO=0 leaves it out) and, when built,
 * lives in the plugin voxwarp-oiio.so, loaded the first time one of its
 * formats is used (looked for in $VOXWARP_PLUGIN_DIR, then the running
 * program's folder, then $(PREFIX)/lib/voxwarp).  Without it, every
 * format below that needs it fails with VW_ERR_UNSUPPORTED and a message
 * saying "built without OpenImageIO" or which plugin files were tried;
 * PNG slice stacks, DICOM series and PNG output work in both builds.
 * 1 if the OpenImageIO formats can be used (loads the plugin). */
int vw_have_oiio(void);
/* Why they cannot: "" if they can, else the message (a static string). */
const char *vw_oiio_why(void);

/* How color slices become scalars. */
#define VW_CHANNEL_LUMA 0

typedef struct vw_stack_opts {
    double spacing[3];  /* > 0: use this spacing for that axis; 0: from the
                           files' metadata if they carry it, else 1 */
    int channel;        /* VW_CHANNEL_LUMA (default): gray slices as they
                           are (an alpha channel is dropped); RGB(A) slices
                           become the Rec. 709 luma 0.2126 R + 0.7152 G +
                           0.0722 B of the stored values, rounded to the
                           nearest integer for integer types.  1..4: that
                           channel only (1 = red or gray). */
    const char *series; /* DICOM: the SeriesInstanceUID to read when a
                           folder holds several series (NULL: it must hold
                           exactly one readable series).  Not copied. */
} vw_stack_opts;

void vw_stack_opts_init(vw_stack_opts *opts); /* zero spacing, luma, NULL */

/* A stack of 2-D slices as a volume (slice k = the k-th
 * file; row 0 of each file is j = 0).  `spec` is
 *  - a folder: its image files (by extension: png, tif, tiff, jpg, jpeg,
 *    exr, bmp, pgm, ppm, pnm, tga, webp, ...; hidden files skipped),
 *  - a glob: "scan/slice*.png",
 *  - or a printf pattern with one integer conversion: "img_%03d.png",
 *    numbered from 0 (or 1 if there is no 0) up to the first gap.
 * Files are taken in natural order ("img2" before "img10").  All slices
 * must have the same size, channel count and sample type; a mismatch is
 * VW_ERR_FORMAT naming the offending file.  PNG slices are read with
 * libpng (both builds), other formats through OpenImageIO.  A folder or
 * glob whose files are DICOM (.dcm, or "DICM" at byte 128) is read as a
 * DICOM series (vw_dicom_read).  Sample types are kept (u8, u16, f32 ...).
 * opts may be NULL (defaults).  *out is owned by the caller. */
int vw_stack_read(vw_ctx *ctx, vw_volume **out, const char *spec, const vw_stack_opts *opts);

/* A multi-page image file (multi-page TIFF as written by
 * microscopes and ImageJ; any format with several subimages) as a volume,
 * page k = slice k.  Needs OpenImageIO. */
int vw_multipage_read(vw_ctx *ctx, vw_volume **out, const char *path,
                      const vw_stack_opts *opts);

/* A volume stored as a 3-D image (OpenVDB grids through
 * OpenImageIO's dense access): the first grid's first channel as f32.
 * Needs OpenImageIO. */
int vw_volume3d_read(vw_ctx *ctx, vw_volume **out, const char *path);

/* A DICOM series: a folder (every file that is DICOM), a
 * glob, or a single file.  Own parser (no OpenImageIO or DCMTK needed):
 * uncompressed little-endian transfer syntaxes only (implicit VR
 * 1.2.840.10008.1.2, explicit VR 1.2.840.10008.1.2.1); others are
 * VW_ERR_UNSUPPORTED naming the syntax.  Monochrome, 8 or 16 bits
 * allocated, one frame per file.
 *  - Slices are ordered by Image Position (Patient) projected on the
 *    slice normal (row x column of Image Orientation (Patient)), not by
 *    file name or Instance Number; without position, by Instance Number.
 *  - Spacing: Pixel Spacing (row spacing -> j, column spacing -> i) and
 *    the distance between consecutive slice positions (not Slice
 *    Thickness); unevenly spaced slices are an error.
 *  - Rescale Slope / Intercept are applied: CT values come out in
 *    Hounsfield units.  The result is i16 when every rescaled value is an
 *    integer that fits (the usual CT), else f32; without rescale the
 *    stored type (u8, u16, i16) is kept.
 *  - One series is read; files that are not an image of it (reports,
 *    structure sets, other series, compressed series) are skipped with
 *    one warning.  A problem is an error only in the series read: a
 *    compressed one is VW_ERR_UNSUPPORTED naming the transfer syntax, a
 *    slice cut short VW_ERR_FORMAT naming the file.
 *  - Several readable series (SeriesInstanceUID) and opts->series NULL:
 *    VW_ERR_ARG with a message listing each UID with its slice count,
 *    size and description.
 *  - Not supported: gantry tilt / sheared stacks (an error when the slice
 *    positions do not lie along the normal), compressed pixel data,
 *    multi-frame files, color.
 * The volume's axes are the image's: i along a row, j down the columns,
 * k along the normal in increasing position. */
int vw_dicom_read(vw_ctx *ctx, vw_volume **out, const char *spec, const vw_stack_opts *opts);

/* ---- writing a volume ---- */

/* Writes vol as NRRD0004 (attached data, spacings, the
 * machine's byte order; gzip = 1 compresses with zlib).  Atomic: the file
 * appears complete or not at all. */
int vw_volume_write_nrrd(vw_ctx *ctx, const vw_volume *vol, const char *path, int gzip);

/* ================================================================== */
/* 4. Preparation                                                     */
/* ================================================================== */

/* Data preparation f0 -> f1 (paper sections 5.2 and 6): crop, window the
 * values to [0, 1], blur, resample to finer or isotropic voxels.  Each
 * function makes a new volume (the caller's: vw_volume_free; f32 but for
 * vw_volume_crop, which keeps the type) and only reads its input; vw_prep
 * does all the steps in one call, the vw_volume_* functions one each. */

typedef enum vw_window_mode {
    VW_WINDOW_PERCENTILE = 0, /* window[] are percentiles of the values */
    VW_WINDOW_VALUE = 1,      /* window[] are data values */
    VW_WINDOW_SIGMA = 2       /* window[] are mean + window[] * stddev */
} vw_window_mode;

typedef struct vw_prep_opts {
    vw_window_mode window_mode; /* default VW_WINDOW_PERCENTILE */
    double window[2];       /* low, high: mapped to 0 and 1, clamped
                               (default 0.1, 99.9 percentiles) */
    double blur;            /* Gaussian sigma in input voxels, 0 = none */
    double supersample[3];  /* resampling factor per axis (1 = none,
                               0.1..16; e.g. 1,1,4 for thick z slices) */
    int isotropic;          /* 1: resample every axis to the smallest
                               spacing (multiplies supersample) */
    int crop;               /* 1: keep only crop_lo <= index < crop_hi */
    size_t crop_lo[3], crop_hi[3];
} vw_prep_opts;

void vw_prep_opts_init(vw_prep_opts *o);

/* What vw_prep did, so that transfer-function values given in data or
 * sigma units can be mapped to the working range. */
typedef struct vw_prep_info {
    double lo, hi;        /* the data values mapped to 0 and 1 */
    double mean, stddev;  /* of the input's finite values (all of them:
                             a crop does not change the statistics) */
} vw_prep_info;

/* f1 = clamp((f0 - lo) / (hi - lo), 0, 1) over the cropped input, then
 * blurred, then resampled (in this order: crop, window, blur, resample).
 * The statistics of a percentile or sigma window (and of transfer-function
 * values in sigma units) are those of the whole input, not of the crop
 * box: a crop is a view of the data, so it keeps every threshold.
 * The result is f32 in [0, 1] with the new spacing; non-finite input
 * values become 0.  `info` may be NULL.  Percentiles of data wider than
 * 16 bits come from a 65536-bin histogram (error < (max - min) / 131072).
 * A percentile or sigma window with lo >= hi (e.g. a constant volume) is
 * widened to hi = lo + 1, so everything maps to 0. */
int vw_prep(vw_ctx *ctx, vw_volume **out, vw_prep_info *info, const vw_volume *in,
            const vw_prep_opts *o);

/* The steps, each making a new f32 volume.  Border rules: the blur
 * extends the volume by half-sample mirroring (... f1 f0 | f0 f1 ...),
 * which keeps the sum (and so the mean) exactly; the kernel is a sampled
 * Gaussian cut at 3 sigma and normalized.  The resampling uses the
 * approximating cubic B-spline (weights (1-t)^3/6, (3t^3-6t^2+4)/6, ...;
 * no prefilter, so it smooths slightly and never rings) with antisymmetric
 * extension at the borders (f(-k) = 2 f(0) - f(k)), so constants and
 * linear ramps are reproduced exactly everywhere.  An axis of n voxels
 * and factor s becomes floor((n - 1) s + 1e-9) + 1 voxels at index
 * positions x / s, spacing / s (the end voxels keep their positions). */
int vw_volume_window(vw_ctx *ctx, vw_volume **out, const vw_volume *in, double lo, double hi);
int vw_volume_blur(vw_ctx *ctx, vw_volume **out, const vw_volume *in, double sigma);
int vw_volume_resample(vw_ctx *ctx, vw_volume **out, const vw_volume *in,
                       const double factor[3]);
/* Keeps lo[a] <= index < hi[a] (same type as the input). */
int vw_volume_crop(vw_ctx *ctx, vw_volume **out, const vw_volume *in, const size_t lo[3],
                   const size_t hi[3]);
/* ================================================================== */
/* 5. Shading and classification                                      */
/* ================================================================== */

/* Levoy's two per-voxel quantities, each a formula of the paper: the color
 * of the surface at a voxel by Phong shading of the gradient direction
 * (equation 2), and its opacity and material color by a
 * transfer function of the value and the gradient magnitude (section 4,
 * equations 3 and 4).  These functions evaluate the formulas directly;
 * section 6 applies them to every voxel.  vw_params gathers the settings
 * of sections 4 and 5; presets fill it in by name. */

/* ---- the paper's central-difference gradient ---- */

/* grad f at voxel (i, j, k) of an f32 volume, in value units per physical
 * unit: (f(i+1) - f(i-1)) / (2 h_x) inside; at a border voxel the
 * one-sided difference (f(1) - f(0)) / h_x (so a linear function is exact
 * everywhere); 0 along an axis of one voxel.  The pipeline multiplies it
 * by L0 (gradient per reference length). */
void vw_gradient_at(const vw_volume *f, size_t i, size_t j, size_t k, double g[3]);

/* ---- Phong shading, equation 2 ---- */

/* Equation 2 of the paper, per color channel lambda:
 *   c = c_p k_a + c_p / (k1 + k2 d) [k_d (N.L) + k_s (N.H)^n]
 * with N the unit surface normal, L the unit direction toward a parallel
 * light, V the unit direction toward the viewer, H = (V + L) / |V + L|,
 * d in [0, 1] the depth from the picture plane (0 at the volume's point
 * nearest the viewer, 1 at the farthest).  The pipeline stores the factor
 * S = c / c_p per voxel, so material colors can change without
 * reshading.
 * Normal: N = -grad f / |grad f|, pointing from high values to low (out of
 * bright material: the paper writes +grad f / |grad f|, which with a
 * light on the viewer's side lights the far side of a bright object).
 * One-sided lighting: N.L < 0 gives no diffuse term and no specular term,
 * (N.H)^n uses max(N.H, 0).  Two-sided: N is flipped toward the viewer
 * first (N.V < 0 -> -N), so both sides of a surface are lit as front
 * faces.  A zero gradient gives the ambient term only.
 * Reference view: lights are fixed to the volume (as in the paper: in a
 * rotation sequence the light sources travel with the data).  The
 * defaults are for the default view (section 8, vw_view_init: up +z,
 * azimuth 0, viewer on the -y side): viewer = (0, -1, 0) in object axes. */
typedef struct vw_shading {
    double ambient[3];   /* k_a per channel r, g, b (0.15); gray mode
                            uses the mean of the three, as do k_d, k_s */
    double diffuse[3];   /* k_d (0.7) */
    double specular[3];  /* k_s (0.3) */
    double shininess;    /* n (20), 1..1000 */
    double depth_cue[2]; /* k1 > 0, k2 >= 0 (1, 0: no depth cueing) */
    double light[3];     /* toward the light, object axes, need not be
                            unit; default (-1, -2, 1) = upper left,
                            in front of the reference viewer */
    double viewer[3];    /* toward the viewer, object axes (0, -1, 0) */
    int two_sided;       /* 1 (default) two-sided, 0 one-sided */
} vw_shading;

void vw_shading_init(vw_shading *s);
/* S[c] = c / c_p for unit normal n (or n = 0: no gradient) at depth d. */
void vw_shade(const vw_shading *s, const double n[3], double d, double S[3]);
/* Checks the coefficients (finite, k >= 0, k1 > 0, ...); VW_ERR_ARG with a
 * message naming the bad one. */
int vw_shading_check(vw_ctx *ctx, const vw_shading *s);

/* ---- per-view ("camera") lighting ---- */

/* Two ways to light the volume.  VW_LIGHTING_BAKED (the paper's method):
 * equation 2 is evaluated once, for the reference view, and baked into
 * the classified colors; in a rotation the lights turn with the volume.
 * VW_LIGHTING_CAMERA: the classified volume keeps the unshaded material
 * color and a quantized normal per voxel (vw_classified.normal), and each
 * render shades it for its own view with the lights of
 * vw_render_opts.lighting (a table over the normal codes per frame), so
 * lights fixed to the camera stay with the viewer. */
typedef enum vw_lighting_mode {
    VW_LIGHTING_BAKED = 0,
    VW_LIGHTING_CAMERA = 1
} vw_lighting_mode;

#define VW_MAX_LIGHTS 4

/* A directional light of the camera mode. */
typedef struct vw_light {
    double dir[3];      /* toward the light, need not be unit: eye
                           coordinates (x right, y up, z toward the viewer)
                           of every view, or with `volume` object axes */
    double color[3];    /* 0..1 (white) */
    double intensity;   /* >= 0 (1) */
    int volume;         /* 0: fixed to the camera, 1: fixed to the volume */
} vw_light;

/* The lights and equation 2's coefficients of the camera mode (the
 * coefficients mean what they mean in vw_shading).  Per channel and per
 * voxel of material color c and normal N, at depth d along this view:
 *   c (k_a + 1 / (k1 + k2 d) sum_l I_l col_l [k_d (N.L_l) + k_s (N.H_l)^n])
 * with the one- or two-sided rule of vw_shading (N flipped toward this
 * view's viewer); a voxel without gradient gets c k_a. */
typedef struct vw_lighting {
    int nlights;        /* 0..VW_MAX_LIGHTS (0: ambient only) */
    vw_light light[VW_MAX_LIGHTS];
    double ambient[3], diffuse[3], specular[3];
    double shininess;
    double depth_cue[2];
    int two_sided;
} vw_lighting;

/* One white light at eye (-1, 1, 2) (upper left, in front: the baked
 * mode's default light, but fixed to the camera) and vw_shading_init's
 * coefficients. */
void vw_lighting_init(vw_lighting *l);
/* Copies the coefficients of s (not its light or viewer) into l. */
void vw_lighting_coefficients(vw_lighting *l, const vw_shading *s);
/* Replaces the lights by a preset: "headlight" (one white light from the
 * viewer) or "three-point" (key upper left in front, fill right at 0.4,
 * back light behind above at 0.6; all fixed to the camera).  VW_ERR_ARG
 * for another name, the message lists them. */
int vw_lighting_preset(vw_ctx *ctx, vw_lighting *l, const char *name);
/* Checks the coefficients and lights; VW_ERR_ARG naming the bad one. */
int vw_lighting_check(vw_ctx *ctx, const vw_lighting *l);

/* The normal code of the camera mode: an octahedral map of the unit
 * sphere onto 256 x 256 cells (code = u | v << 8), code 0 reserved for
 * "no gradient" (its direction, -z, has three other codes); a direction
 * gets the cell nearest to its point of the map.  Angular error: median
 * 0.32 degrees, worst 0.94 (200000 random directions, tests/test_light.c). */
uint16_t vw_normal_encode(const double n[3]);
/* The unit direction of a code (0 for code 0). */
void vw_normal_decode(uint16_t code, double n[3]);

/* ---- opacity and material color (paper section 4) ---- */

/* Units of a value in a transfer function. */
typedef enum vw_unit {
    VW_UNIT_DATA = 0,   /* the data's own values (HU, density, ...) */
    VW_UNIT_WINDOW = 1, /* the working range: 0 = window low, 1 = high */
    VW_UNIT_SIGMA = 2   /* mean + x * stddev of the input data */
} vw_unit;

#define VW_MAX_ISO 8
#define VW_MAX_TISSUE 8
#define VW_MAX_RAMP 16

/* An isovalue contour surface, equation 3:
 *   alpha = alpha_v                          if |grad f| = 0 and f = f_v
 *         = alpha_v (1 - |f_v - f| / (r |grad f|))
 *                                            if |grad f| > 0 and
 *                                            |f_v - f| <= r |grad f|
 *         = 0                                otherwise,
 * with |grad f| per reference length L0 (so r is in voxels for cubic
 * voxels).  Several are combined as alpha = 1 - prod(1 - alpha_n). */
typedef struct vw_iso {
    double value;    /* f_v */
    vw_unit unit;    /* of value */
    double alpha;    /* alpha_v, 0..1 */
    double r;        /* transition thickness in voxels (L0), > 0 */
    double color[3]; /* material color, 0..1 */
} vw_iso;

/* A tissue of a region-boundary classification, equation 4: with tissue
 * values f_v1 < ... < f_vN (sorted after unit conversion), for
 * f_vn <= f <= f_vn+1:
 *   alpha = G [alpha_vn+1 (f - f_vn) + alpha_vn (f_vn+1 - f)]
 *           / (f_vn+1 - f_vn)
 * and 0 outside [f_v1, f_vN], where G = min(1, |grad f| / gradient_max).
 * The color is interpolated the same way between the tissue colors. */
typedef struct vw_tissue {
    double value;
    vw_unit unit;
    double alpha;
    double color[3];
} vw_tissue;

/* The transfer function: any of three parts, combined as
 * alpha = 1 - prod(1 - alpha_part); color = sum(alpha_part color_part) /
 * sum(alpha_part).  Part 3, the product form of VolPack and VTK:
 *   alpha = ramp_o(f) * ramp_g(|grad f| / gradient_max)
 * with piecewise-linear ramps through (x, a) points (x increasing,
 * constant beyond the ends); no gradient points = factor 1.
 * gradient_max: the |grad f| (working units per L0) that normalizes
 * gradients to [0, 1]; 0 = automatic, the 99th percentile of the nonzero
 * gradient magnitudes.  Gray mode uses the luminance 0.299 r + 0.587 g +
 * 0.114 b of the colors. */
typedef struct vw_transfer {
    int niso;
    vw_iso iso[VW_MAX_ISO];
    int ntissue;
    vw_tissue tissue[VW_MAX_TISSUE];
    int nopacity;                  /* points of ramp_o (0 = no part 3) */
    double opacity_x[VW_MAX_RAMP], opacity_a[VW_MAX_RAMP];
    vw_unit opacity_unit;          /* of opacity_x */
    int ngradient;                 /* points of ramp_g */
    double gradient_x[VW_MAX_RAMP], gradient_a[VW_MAX_RAMP];
    double ramp_color[3];          /* material color of part 3 (white) */
    double gradient_max;
} vw_transfer;

/* An empty transfer function (everything transparent). */
void vw_transfer_init(vw_transfer *t);
/* Converts every value to VW_UNIT_WINDOW using `info`, sorts the tissues,
 * checks ranges (alpha in 0..1, r > 0, ramps increasing); VW_ERR_ARG naming
 * the problem.  gradient_max stays as given. */
int vw_transfer_resolve(vw_ctx *ctx, vw_transfer *out, const vw_transfer *in,
                        const vw_prep_info *info);
/* The direct formula: opacity and color of a voxel of working value f
 * (0..1) and gradient magnitude g (per L0) under a resolved transfer
 * function whose gradient_max is > 0. */
void vw_transfer_eval(const vw_transfer *t, double f, double g, double *alpha,
                      double color[3]);

/* ---- all the settings of the precompute ---- */

typedef struct vw_params {
    vw_prep_opts prep;
    vw_shading shading;
    vw_transfer transfer;
    union {
        int channels;     /* 1 gray (default), 3 RGB */
        int color;        /* the same field under its former name */
    };
    double blur_opacity;  /* 0 = none */
    int lighting;         /* vw_lighting_mode: VW_LIGHTING_BAKED (default)
                             shades with `shading` into the colors;
                             VW_LIGHTING_CAMERA classifies unshaded colors
                             and adds the normal plane (shading unused) */
} vw_params;

/* Defaults: percentile window 0.1..99.9, default shading, gray, and the
 * default classification (a surface on CT, MRI and density maps alike):
 * the product form with ramp_o through (0.2, 0), (0.5, 0.9) in window
 * units and ramp_g through (0, 0), (0.25, 1) of gradient_max: voxels
 * brighter than the middle of the window, where the value changes. */
void vw_params_init(vw_params *p);
/* A one-line description of the parameters (stored in caches).  Returns
 * the length it needed (like snprintf). */
int vw_params_describe(const vw_params *p, char *buf, size_t size);

/* ---- named starting points ---- */

/* Sets the parts of *p that preset `name` defines (window, transfer
 * function, color mode, shading); other fields are left as they are.
 * Unknown name: VW_ERR_ARG, the message lists the valid ones. */
int vw_preset_apply(vw_ctx *ctx, vw_params *p, const char *name);
/* The i-th preset's name and one-line summary; NULL past the end. */
const char *vw_preset_name(int i);
const char *vw_preset_summary(int i);

/* ================================================================== */
/* 6. The classified volume, the precompute and its cache             */
/* ================================================================== */

/* The precompute of paper section 5.1: every voxel prepared, shaded and
 * classified once, giving the classified volume (color + opacity per
 * voxel) that both renderers read for any view.  In one call
 * (vw_classify_volume) or in two stages (vw_shaded_new once, then
 * vw_shaded_classify per transfer function, cheap).  A classified volume
 * can be saved to and loaded from a .vwc cache file. */

/* The classified volume: the output of the pipeline and the only input of
 * both renderers.  Per voxel an 8-bit straight (not premultiplied) color
 * and an 8-bit opacity: `channels` = 1 (gray; 2 bytes per voxel: g, a)
 * or 3 (RGB; 4 bytes per voxel: r, g, b, a).  Voxel (i,j,k) starts at
 * byte ((k * dim[1] + j) * dim[0] + i) * (channels + 1).  Opacity is for the
 * reference length L0 = min(spacing) (see the conventions above). */
typedef struct vw_classified {
    vw_ctx *ctx;
    size_t dim[3];
    double spacing[3];
    union {
        int channels; /* 1 (gray) or 3 (RGB) color channels */
        int color;    /* the same field under its former name */
    };
    uint8_t *data;    /* owned: freed by vw_classified_free */
    uint16_t *normal; /* camera lighting: one normal code per voxel
                         (vw_normal_encode), same order; NULL in the baked
                         mode.  Owned. */
} vw_classified;

/* A zero (transparent) classified volume; *out is the caller's. */
int vw_classified_new(vw_ctx *ctx, vw_classified **out, const size_t dim[3],
                      const double spacing[3], int channels);
/* Accepts NULL. */
void vw_classified_free(vw_classified *cv);
/* Gives cv a zero normal plane (the camera mode) if it has none. */
int vw_classified_add_normals(vw_classified *cv);

/* ---- the two-stage precompute of section 5.1 ---- */

/* Per voxel: the quantized working value, the quantized gradient magnitude
 * and the shading factor S of equation 2 (one byte per channel).  Built
 * once; reclassifying with a new transfer function is then one table
 * lookup per voxel, with no gradient or shading recomputation.
 * Quantization (the lookup table has 256 x 256 cells):
 *   value q_f = round(255 f), so f is known within 1/510 of the window;
 *   gradient q_g = round(255 sqrt(min(g, 1))) with g per L0 (interior
 *   central differences of [0, 1] data never exceed sqrt(3)/2), so the
 *   cell of q_g stands for g = (q_g / 255)^2, relative error <= 1/q_g;
 *   S = round(255 S / S_max), S_max = max over channels of
 *   k_a + (k_d + k_s) / k1.
 * A lookup-table cell holds the direct formula evaluated at its cell's
 * (f, g); the opacity is then rounded to 8 bits. */
typedef struct vw_shaded vw_shaded;

/* Shades `f1` (the f32 output of vw_prep) for `channels` = 1 (gray) or 3
 * (RGB); `info` is copied (NULL: window units are the only valid ones).
 * Threads: the context's setting.  *out is the caller's: vw_shaded_free
 * (which accepts NULL); f1 is not kept. */
int vw_shaded_new(vw_ctx *ctx, vw_shaded **out, const vw_volume *f1, const vw_prep_info *info,
                  const vw_shading *shading, int channels);
/* The same in a lighting mode (vw_params.lighting): VW_LIGHTING_CAMERA
 * keeps the unshaded material colors (S = 1) and a normal code per voxel,
 * so that vw_shaded_classify makes camera-mode volumes (with normals; the
 * bytes of vw_classify_volume with that lighting); VW_LIGHTING_BAKED is
 * vw_shaded_new. */
int vw_shaded_new_lighting(vw_ctx *ctx, vw_shaded **out, const vw_volume *f1,
                           const vw_prep_info *info, const vw_shading *shading, int channels,
                           int lighting);
void vw_shaded_free(vw_shaded *sh);
/* The automatic gradient_max of this volume (see vw_transfer). */
double vw_shaded_gradient_max(const vw_shaded *sh);

/* Classifies: builds the lookup table for `t` (any units; resolved here)
 * and maps every voxel.  If *cv is a classified volume of the same dims
 * and channels it is overwritten in place (no allocation: the fast path of a
 * transfer-function change; from a baked store the result is baked: a
 * normal plane is dropped; from a camera-mode store it gets one, zero for
 * the transparent voxels), else a new one is made (*cv must then be
 * NULL).  blur_opacity > 0: the opacities (not the colors) are then
 * blurred with that Gaussian sigma in voxels (section 5.2). */
int vw_shaded_classify(vw_ctx *ctx, vw_classified **cv, const vw_shaded *sh,
                       const vw_transfer *t, double blur_opacity);

/* ---- the whole precompute in one call ---- */

/* The same bytes as vw_prep + vw_shaded_new + vw_shaded_classify, made in
 * one streaming pass over z-slabs: no f32 copy of the prepared volume and
 * no per-voxel store, so the working memory beyond `vol` and the result is
 * the 256 x 256 table and a few slices per thread (blur, resampling or a
 * crop of data wider than 16 bits: plus the prepared f32 copy; an opacity
 * blur: plus a second classified volume).  An automatic gradient_max that
 * the transfer function reads costs a gradient-only pre-pass.  Threads:
 * the context's setting. */
int vw_classify_volume(vw_ctx *ctx, vw_classified **out, const vw_volume *vol,
                       const vw_params *p);

/* The thresholds `p` resolves to on `vol`, as vw_classify_volume computes
 * them: the window and the statistics (of the whole volume, whatever the
 * crop) into *info, and, if resolved is not NULL, the transfer function
 * with every value in window units (vw_transfer_resolve; value v in data
 * units is info->lo + v (info->hi - info->lo)).  Reads the volume once
 * (for a percentile or sigma window); classifies nothing. */
int vw_params_resolve(vw_ctx *ctx, const vw_volume *vol, const vw_params *p,
                      vw_prep_info *info, vw_transfer *resolved);

/* ---- the .vwc classified-volume cache ---- */

/* Layout (little-endian): "VWCACHE\0", u32 version (1; 2 for a volume
 * with normals, the camera mode), u32 channels, u64 dim[3], f64
 * spacing[3], u32 length of the parameter text, the text (not
 * terminated), u64 payload length, the payload (vw_classified data),
 * version 2: u64 length and the normal plane (u16 per voxel), then u32
 * CRC-32 (zlib) of everything before it.  Written atomically.
 * params: the text to store (e.g. from vw_params_describe), may be NULL. */
int vw_cache_write(vw_ctx *ctx, const char *path, const vw_classified *cv, const char *params);
/* Reads a cache; a truncated file, a wrong magic or version, inconsistent
 * sizes or a checksum mismatch are VW_ERR_FORMAT with a message naming the
 * file.  The parameter text is copied into params (size bytes, always
 * terminated, truncated if needed); params may be NULL. */
int vw_cache_read(vw_ctx *ctx, vw_classified **out, const char *path, char *params,
                  size_t size);
/* 1 if the file at path starts with the cache magic, else 0. */
int vw_cache_probe(const char *path);

/* ================================================================== */
/* 7. Run-length encodings                                            */
/* ================================================================== */

/* The shear-warp renderer's input (Lacroute and Levoy 1994):
 * the classified volume run-length encoded three times, once per
 * principal axis, so that each view streams through the slices of one of
 * them and skips transparent voxels.  Made from a classified volume
 * (vw_rle_build) or straight from a volume (vw_rle_classify, the
 * low-memory precompute). */

/* Three run-length encodings of a classified volume, one per principal
 * axis, skipping voxels with opacity <= min_opacity.  Built once, reused
 * for every view; read-only after building (may be shared by threads). */
typedef struct vw_rle vw_rle;
/* Encodes cv (only read; the encodings keep no pointer to it: it may be
 * freed after).  *out is the caller's: vw_rle_free, which accepts NULL. */
int vw_rle_build(vw_ctx *ctx, vw_rle **out, const vw_classified *cv, double min_opacity);
void vw_rle_free(vw_rle *rle);
/* The low-memory precompute: vw_classify_volume(vol, p) and vw_rle_build
 * in one pass over slabs of z-slices, giving byte for byte the encodings
 * vw_rle_build makes of vw_classify_volume's output, without ever holding
 * the dense classified volume.  Working memory beyond the encodings: a
 * few slices, one bit per voxel and 4 bytes per voxel row (plus what the
 * options need whole: the f32 copy of vw_prep for blur, resampling or a
 * crop of data wider than 16 bits; the classified volume for an opacity
 * blur).  `vol` is only read: the caller may free it once this returns.
 * For a rotation sequence from a volume file, this is the precompute:
 * use vw_classify_volume + vw_rle_build only when the dense volume is
 * wanted too (a cache file, the ray caster, reclassification). */
int vw_rle_classify(vw_ctx *ctx, vw_rle **out, const vw_volume *vol, const vw_params *p,
                    double min_opacity);
/* The classified volume an encoding stands for: dims, spacing, channels
 * (1 gray, 3 RGB: those of the images it renders).  Any argument but rle
 * may be NULL. */
void vw_rle_info(const vw_rle *rle, size_t dim[3], double spacing[3], int *channels);

/* The size of the encodings.  Bytes held by the encoding of
 * principal axis `axis` (runs, voxel data and scanline index), and the
 * number of non-transparent voxels (the same for every axis). */
size_t vw_rle_bytes(const vw_rle *rle, int axis);
size_t vw_rle_voxels(const vw_rle *rle);

/* ================================================================== */
/* 8. The view                                                        */
/* ================================================================== */

/* What the camera sees: an orthographic view given by angles, zoom, pan
 * and image size, and the object-to-image matrix both renderers derive
 * from it. */

/* An orthographic view.  Object space: the volume centered at the origin,
 * physical units (index * spacing minus the center).  The base orientation
 * puts the `up` axis of the volume on the eye's +y (screen up) and the next
 * axis in cyclic order (up = z: x; up = x: y; up = y: z) on the eye's +x
 * (screen right); the viewer looks along eye -z.  Then, in this order:
 * azimuth turns the volume about its up axis (a positive angle moves the
 * viewer toward the eye's +x side), elevation raises the viewer above the
 * horizon, roll turns the picture counterclockwise. */
typedef struct vw_view {
    double azimuth, elevation, roll; /* degrees */
    int up_axis;   /* 0 = x, 1 = y, 2 = z (default 2) */
    int up_sign;   /* +1 or -1 (default +1) */
    double zoom;   /* 1 = the bounding sphere of the voxel centers fills the
                      smaller image side; 2 = twice as large */
    double pan[2]; /* image offset in pixels, +x right, +y up */
    int width, height; /* image size in pixels */
    /* An optional extra rotation applied after the angles, about an axis
     * of the camera frame (x right, y up, z toward the viewer): orbits
     * composed of turns (over the poles, about any axis) instead of
     * azimuth and elevation, which flip at the poles.  turn_axis (0, 0, 0),
     * the default, is none; it need not be of unit length. */
    double turn_axis[3];
    double turn;   /* degrees, counterclockwise seen from the axis's tip */
    /* Perspective: the vertical field of view in degrees, in (0, 180); 0
     * (the default) is the orthographic view.  The eye looks at the volume
     * center from the distance at which the bounding sphere of the voxel
     * centers fills zoom times the smaller image side, as it does in the
     * orthographic view (a larger zoom moves the eye closer); pan shifts
     * the picture, not the eye (vw_view_perspective). */
    double fov;
} vw_view;

void vw_view_init(vw_view *view); /* 0 degrees, up +z, zoom 1, 256x256 */

/* The geometry both renderers accept (vw_view_matrix checks it, the
 * readers check the spacing of what they read):
 *  - each voxel spacing in [VW_SPACING_MIN, VW_SPACING_MAX], any unit
 *    from light years to femtometres: the squared extents of the volume
 *    stay normal doubles;
 *  - the largest spacing at most VW_SPACING_RATIO_MAX times the smallest:
 *    the ray caster's samples per ray grow with the ratio (real
 *    anisotropic data stays below ~100; beyond 1e4 a voxel is a needle);
 *  - zoom in [VW_ZOOM_MIN, VW_ZOOM_MAX] (below, the volume is a fraction
 *    of a pixel in any image; above, one voxel fills the image of a
 *    5000-voxel-wide volume) and |pan| <= VW_PAN_MAX pixels, so that image
 *    coordinates stay far inside int32 and the renderers' fixed-point
 *    positions inside int64. */
#define VW_SPACING_MIN 1e-100
#define VW_SPACING_MAX 1e100
#define VW_SPACING_RATIO_MAX 1e4
#define VW_ZOOM_MIN 1e-4
#define VW_ZOOM_MAX 1e4
#define VW_PAN_MAX 1e9

/* The object-to-image matrix M (3 rows of [R | t]) taking a voxel index
 * position (i, j, k, 1) to image coordinates (x, y, z): x to the right and
 * y down in pixels, pixel (u, v) covering [u, u+1) x [v, v+1) (center at
 * u + 0.5, v + 0.5); z toward the viewer (larger is nearer), in the same
 * pixel units.  The linear part is a rotation times the spacing times one
 * uniform scale (pixels per physical unit).  Returns VW_ERR_ARG for a bad
 * view (size < 1, zoom or pan out of the bounds above, bad up axis,
 * non-finite angle) or spacings out of the bounds above. */
int vw_view_matrix(vw_ctx *ctx, double M[3][4], const vw_view *view,
                   const size_t dim[3], const double spacing[3]);

/* Pixels per physical unit of the view (the uniform scale inside M). */
double vw_view_scale(const vw_view *view, const size_t dim[3],
                     const double spacing[3]);

/* The perspective camera of a view with fov > 0: P (3 rows) takes a voxel
 * index position (i, j, k, 1) to homogeneous image coordinates (x w, y w,
 * w), x and y in pixels as for vw_view_matrix and w the distance in front
 * of the eye along the central viewing direction (physical units, > 0 for
 * every point of the volume); eye is the eye's voxel index position.  The
 * camera turns with the view's angles as vw_view_matrix's does; its focal
 * length is height / (2 tan(fov / 2)) pixels and its distance from the
 * volume center R sqrt(1 + (2 f / (zoom side))^2), R the bounding radius
 * and side the smaller image side, so that the bounding sphere's outline
 * has radius zoom side / 2 pixels.  VW_ERR_ARG for a bad view (as
 * vw_view_matrix) or fov outside (0, 180). */
int vw_view_perspective(vw_ctx *ctx, double P[3][4], double eye[3], const vw_view *view,
                        const size_t dim[3], const double spacing[3]);

/* ================================================================== */
/* 9. The renderers                                                   */
/* ================================================================== */

/* Two renderers of the same picture: the reference ray caster (Levoy 1988,
 * section 2 and equation 1) over a classified volume, and the fast
 * shear-warp renderer (Lacroute and Levoy 1994) over its run-length
 * encodings.  Both render into a caller-provided vw_image (section 10) and
 * follow one convention, written next to vw_raycast, so that their images
 * can be compared pixel by pixel: they differ only in how they
 * interpolate. */

/* ---- rendering options shared by both renderers ---- */

/* A clip plane: a half-space both renderers keep, the points x with
 * dot(normal, x) <= offset (normal need not be unit; with a unit normal,
 * offset is the signed distance of the plane from the origin).  Frame
 * VW_CLIP_VOLUME: x in the volume's physical coordinates relative to its
 * center, (index - (dim - 1) / 2) * spacing per axis, so the cut turns
 * with the volume; VW_CLIP_CAMERA: x in the camera frame (x right, y up,
 * z toward the viewer, physical units, origin at the volume center), so
 * the cut stays fixed in the image.  A sample (of the ray caster or of a
 * shear-warp slice) is kept when its position satisfies every plane. */
#define VW_CLIP_MAX 8
typedef enum vw_clip_frame {
    VW_CLIP_VOLUME = 0,
    VW_CLIP_CAMERA = 1
} vw_clip_frame;
typedef struct vw_clip_plane {
    double normal[3];
    double offset;
    int frame;                /* vw_clip_frame */
    int cap;                  /* 1: "capping", the cut face shaded as a
                                 surface: voxels within 3 voxels (the
                                 smallest spacing) of the plane, on either
                                 side, take the plane's normal (pointing
                                 out of the kept side) for the lighting,
                                 so that every sample within a voxel of
                                 it interpolates only such voxels.
                                 Camera lighting only (an input with
                                 normals): the baked mode fixed its shading
                                 when classifying (VW_ERR_UNSUPPORTED).
                                 0: the cut shows the interior's own
                                 shading (0) */
} vw_clip_plane;

typedef struct vw_render_opts {
    double background[3];     /* opaque background color, 0..1 (black) */
    double early_termination; /* stop a ray once its opacity >= this (1.0:
                                 exact, never stop early) */
    double min_opacity;       /* voxels with opacity <= this (0..1) are
                                 transparent (0.0: exact) */
    double step;              /* ray caster: sample spacing in units of L0
                                 (default 1) */
    int rays_per_pixel;       /* ray caster: N x N rays per pixel (1) */
    int threads;              /* 0 = the context's setting */
    vw_lighting lighting;     /* camera mode (an input with normals):
                                 the lights and coefficients of every
                                 view; ignored for a baked input */
    int alpha;                /* 1: a transparent background instead of
                                 `background` (ignored): the output has
                                 an alpha channel (see vw_raycast) */
    int nclip;                /* clip planes in use, 0..VW_CLIP_MAX (0); the
                                 perspective shear-warp renderer refuses
                                 them (VW_ERR_UNSUPPORTED) */
    vw_clip_plane clip[VW_CLIP_MAX];
} vw_render_opts;

void vw_render_opts_init(vw_render_opts *opts);

/* ---- the reference ray caster (Levoy 1988) ---- */

/* Renders `view` of `cv` into `out`, which the caller provides:
 * view->width x view->height, cv->channels (1 gray or 3 RGB), depth
 * 8.  One ray per pixel center (opts->rays_per_pixel N: an N x N grid per
 * pixel, averaged), samples every opts->step * L0 along the ray,
 * trilinear interpolation, equation 1 over an opaque background.  Safe to
 * call from several threads with distinct contexts on the same cv.
 * opts NULL = the defaults of vw_render_opts_init.  Returns VW_ERR_ARG for
 * a bad image, view or option, VW_ERR_INTERRUPTED if interrupted (the
 * image is then incomplete).
 *
 * THE CONVENTION BOTH RENDERERS SHARE (so that their images can be
 * compared pixel by pixel):
 *  1. Per voxel, before any interpolation: with a = opacity / 255 and
 *     c = color / 255 (straight 8-bit values), and L the sample spacing
 *     (physical) against the reference L0 = min(spacing):
 *        a <= opts->min_opacity  ->  a' = 0, c' = 0 (fully transparent);
 *        otherwise  a' = 1 - (1 - a)^(L / L0),  c' = c * a'.
 *     (A 256-entry table per render; the ray caster's L / L0 = opts->step.)
 *     A volume with normals (the camera mode) is shaded here too, for this
 *     view: c' = c * a' * F(code, d), F of vw_lighting (section 5),
 *     from one table over the codes both renderers build alike.
 *  2. c' and a' are interpolated (trilinearly here, bilinearly within a
 *     slice in shear-warp) from the 8 (4) nearest voxels.
 *  3. Equation 1, front to back, which is the same sum as back to front:
 *        C += (1 - A) c',  A += (1 - A) a',
 *     stopping once A >= opts->early_termination (1.0 = never early).
 *  4. Pixel = C + (1 - A) * background, times 255, rounded to nearest
 *     (halves up) and clamped to 0..255.  A gray image's background is the
 *     mean of the three background components.
 * Ray caster geometry: the ray through an image point is clipped to the
 * box of the voxel centers, [0, dim - 1] per axis; samples lie on the
 * planes of image depth m * step * L0 * scale (m integer, depth 0 through
 * the volume center, scale = vw_view_scale), the same planes for every
 * ray; positions are interpolated from the 8 voxels around them.  With
 * N rays per pixel the N x N sub-pixel centers (u + (s + 0.5) / N, v +
 * (t + 0.5) / N) are averaged before rounding.  A perspective view (fov >
 * 0, vw_view_perspective): each ray leaves the eye through its image
 * point, and its samples lie step * L0 apart along it from the eye (on
 * spheres about the eye, the same for every ray).  The camera mode shades
 * a perspective view for its central viewing direction (the orthographic
 * view of the same angles), in both renderers.
 * Transparent background (opts->alpha 1): the image has one more
 * channel (2 gray + alpha, 4 RGBA), straight (not premultiplied): alpha =
 * A and color = C / A (color 0 where alpha rounds to 0), each times 255, rounded and
 * clamped as in 4.  A is the opacity point 4 composites with, early
 * termination included, so the image composited over a color B, color *
 * alpha + (1 - alpha) * B, is the image rendered with background B to
 * within one level (each of the two roundings costs at most half a level). */
int vw_raycast(vw_ctx *ctx, vw_image *out, const vw_classified *cv, const vw_view *view,
               const vw_render_opts *opts);

/* ---- the shear-warp renderer (Lacroute and Levoy 1994) ---- */

/* A shear-warp renderer over one vw_rle: holds the per-view buffers
 * (intermediate image, ...) so that rendering a sequence of views does not
 * allocate per frame.  One renderer per thread; several renderers may
 * share one vw_rle. */
typedef struct vw_shearwarp vw_shearwarp;
/* *out is the caller's: vw_shearwarp_free (accepts NULL).  The renderer
 * reads `rle` at every render: rle must outlive it. */
int vw_shearwarp_new(vw_ctx *ctx, vw_shearwarp **out, const vw_rle *rle);
void vw_shearwarp_free(vw_shearwarp *sw);
/* Renders `view` into `out` (caller-provided, as for vw_raycast; with
 * opts->alpha the same straight-alpha image: the intermediate image's
 * premultiplied color and opacity are warped and then divided).  A
 * perspective view (fov > 0) takes the perspective factorization: slices
 * scaled and translated from the eye, composited with per-pixel bilinear
 * weights and per-ray opacity correction, and one projective warp, always
 * bilinear (the filter and the supersampling below apply to orthographic
 * views); VW_ERR_ARG when the eye is within half a voxel of the box of
 * voxel centers along every axis (only at extreme zoom). */
int vw_shearwarp_render(vw_shearwarp *sw, vw_image *out, const vw_view *view,
                        const vw_render_opts *opts);

/* The warp's resampling filter: bilinear (the default), or Catmull-Rom
 * bicubic, sharper when the view magnifies the intermediate image (zoom
 * above about one pixel per voxel).  Returns VW_ERR_ARG for another value. */
typedef enum vw_warp_filter { VW_WARP_BILINEAR = 0, VW_WARP_BICUBIC = 1 } vw_warp_filter;
int vw_shearwarp_set_filter(vw_shearwarp *sw, vw_warp_filter filter);

/* Intermediate-image supersampling: several intermediate pixels per voxel
 * along a slice axis, each compositing its own bilinear samples of the
 * slices (instead of the warp interpolating between composited pixels,
 * which is not the same thing for coarse voxels or near-Nyquist data).
 * 0 (the default) = automatic, per principal axis and slice axis:
 * r = h / h_min (that axis's spacing over the smallest voxel spacing)
 * rounded, when r >= 1.5, else 1: a CT with 0.57 mm pixels and 5 mm
 * slices gets 9 rows per slice for side views and nothing for views along
 * z; isotropic volumes get nothing (same images, same speed).  -N
 * (N = 1..VW_SUPERSAMPLE_MAX) = automatic but at most N per axis (the
 * speed/quality knob for thick slices: that CT at -4 gets 4 rows per slice
 * at about half the cost of 9, and still agrees with the ray caster to
 * about 38 dB).  1 = never; 2..VW_SUPERSAMPLE_MAX forces ss x ss pixels
 * per voxel for every view.  Cost: a forced 2 x 2 frame takes about 2.1
 * to 2.6 times the instructions of a 1 x 1 one (the spans composite four
 * times the pixels, two per voxel pair at once).  VW_ERR_ARG for another
 * value. */
#define VW_SUPERSAMPLE_MAX 16
int vw_shearwarp_set_supersample(vw_shearwarp *sw, int ss);

/* Intermediate slices: m - 1 slices interpolated between each pair of
 * voxel slices, composited with the opacity correction for the 1 / m
 * step, for views whose one sample per voxel slice lies far apart along
 * the rays (up to sqrt(3) voxels at the diagonals, against the ray
 * caster's one smallest spacing).  0 = automatic: m = 2 when the
 * physical distance between a ray's samples exceeds 1.2 times the
 * smallest voxel spacing, else 1, so for cubic voxels views within about
 * 34 degrees of a principal axis are unchanged (same images, same speed);
 * 1 (the default) = never; 2..VW_SLICES_MAX forces m for every view.  Off
 * by default: a rotation sequence meets the oblique views of every axis,
 * and the automatic setting then costs about 1.45x the CPU and 1.7x (gray)
 * to 2x (RGB) the memory of a 512^2 ch2 turn.  The denser encoding of a
 * principal axis is built the first time a view needs it and kept in the
 * vw_rle, shared by all its renderers (built once, by the first; the
 * others wait while it is built): about m times that axis's encoding in
 * memory (vw_shearwarp_slice_bytes), charged to the vw_rle's context and
 * freed with it, built threaded in about 8 frames' CPU per axis for a
 * 181 x 217 x 181 head; a frame with m = 2 costs 1.7 to 1.8 times one
 * without.  Where the denser encoding would exceed the memory limit of
 * the renderer's context or the vw_rle's, the automatic setting renders
 * without slices; a forced one fails.  VW_ERR_ARG for another value. */
#define VW_SLICES_MAX 8
int vw_shearwarp_set_slices(vw_shearwarp *sw, int slices);
/* Bytes of the denser encodings the renderer uses (the vw_rle's, shared
 * with its other renderers; 0 before a view needed one). */
size_t vw_shearwarp_slice_bytes(const vw_shearwarp *sw);

/* ---- either renderer behind one object (renderer.c) ---- */

/* The shear-warp renderer (fast) or the ray caster (the reference). */
typedef enum vw_renderer_kind {
    VW_RENDERER_SHEARWARP = 0,
    VW_RENDERER_RAYCAST = 1
} vw_renderer_kind;

/* Everything a renderer of either kind reads; each kind ignores what is
 * only the other's. */
typedef struct vw_renderer_opts {
    vw_render_opts render;      /* both kinds */
    vw_warp_filter warp_filter; /* shear-warp: as vw_shearwarp_set_filter */
    int supersample;            /* shear-warp: as vw_shearwarp_set_supersample */
    int slices;                 /* shear-warp: as vw_shearwarp_set_slices */
} vw_renderer_opts;
/* vw_render_opts_init's options, bilinear warp, automatic supersampling and
 * intermediate slices. */
void vw_renderer_opts_init(vw_renderer_opts *opts);

/* A renderer holds its kind, a copy of its options and its input, and
 * renders any number of views of it; one renderer per thread (several may
 * share their input, each with its own context). */
typedef struct vw_renderer vw_renderer;
/* A renderer of `kind` over cv, which must outlive it: the ray caster
 * samples cv; shear-warp makes its run-length encodings of cv here (with
 * opts->render.min_opacity) and frees them with the renderer.  opts NULL:
 * the defaults of vw_renderer_opts_init.  Returns VW_ERR_ARG for an
 * unknown kind, no volume or a bad warp filter or supersampling. */
int vw_renderer_new(vw_ctx *ctx, vw_renderer **out, vw_renderer_kind kind,
                    const vw_renderer_opts *opts, const vw_classified *cv);
/* A shear-warp renderer over encodings made already (vw_rle_build,
 * vw_rle_classify), which must outlive it and may be shared. */
int vw_renderer_new_rle(vw_ctx *ctx, vw_renderer **out, const vw_renderer_opts *opts,
                        const vw_rle *rle);
/* Renders `view` into `out` (caller-provided: the view's size, the input's
 * channels, plus one with opts->render.alpha, 8 bits), exactly as
 * vw_shearwarp_render or vw_raycast does. */
int vw_renderer_render(vw_renderer *r, vw_image *out, const vw_view *view);
vw_renderer_kind vw_renderer_get_kind(const vw_renderer *r);
/* Accepts NULL. */
void vw_renderer_free(vw_renderer *r);

/* ================================================================== */
/* 10. Images and image files                                         */
/* ================================================================== */

/* The renderers' output, and writing it: PNG (libpng, always built), other
 * image formats and animated GIF through OpenImageIO.  Image files can
 * also be read back (vw_png_read) for comparisons. */

/* An 8- or 16-bit image, row 0 at the top, `stride` bytes between rows,
 * channels interleaved (1 gray, 2 gray+alpha, 3 RGB, 4 RGBA); 16-bit
 * samples in the machine's byte order.  A caller may fill one in with its
 * own buffer (owned = 0) and render into it. */
typedef struct vw_image {
    vw_ctx *ctx;
    int width, height;
    int channels;  /* 1..4 */
    int depth;     /* bits per sample: 8 or 16 */
    size_t stride; /* bytes per row, >= width * channels * depth / 8 */
    void *data;
    int owned;     /* 1: data is freed by vw_image_free */
} vw_image;

/* A zero-filled (black, transparent) image with rows packed (stride =
 * width * channels * depth / 8), owned = 1; *out is the caller's. */
int vw_image_new(vw_ctx *ctx, vw_image **out, int width, int height,
                 int channels, int depth);
/* Frees the image and, if owned, its data.  Accepts NULL. */
void vw_image_free(vw_image *img);

/* PNG output and input (libpng).  8- or 16-bit, 1..4 channels,
 * honouring img->stride.  `level` 0..9 is libpng's zlib level (1..3 much
 * faster than 6 at larger files); -1, the default, is the Paeth filter,
 * then zlib's Z_RLE for 8-bit gray, libdeflate level 3 for the rest (libpng
 * level 4 in a build without libdeflate): on rendered frames 3.7-5x less
 * CPU than level 6 (2-3x without libdeflate) for files within 3% (16%).
 * vw_png_write is atomic (temporary file in the same folder + rename).
 * For every file writer (PNG, other images, GIF, NRRD, cache): a symbolic
 * link is followed and its target replaced; a character device or a FIFO
 * is written in place (not replaced); the path "-" is standard output. */
int vw_png_write(vw_ctx *ctx, const char *path, const vw_image *img, int level);
/* Writes a PNG through a callback (streaming: a pipe, a socket, memory):
 * write(user, data, n) must consume all n bytes and return 0, or nonzero
 * to stop with VW_ERR_IO.  Not atomic. */
typedef int (*vw_write_fn)(void *user, const void *data, size_t n);
int vw_png_write_cb(vw_ctx *ctx, vw_write_fn write, void *user, const vw_image *img,
                    int level);
/* Reads a PNG (any libpng-supported kind: palette and < 8 bits are
 * expanded; 16-bit kept as 16-bit in machine order) into a new image
 * (*out, the caller's: vw_image_free). */
int vw_png_read(vw_ctx *ctx, vw_image **out, const char *path);

/* Writing images in other formats, by extension. */
typedef struct vw_image_write_opts {
    int quality; /* JPEG quality 1..100 (0 = 90) */
} vw_image_write_opts;

/* Writes `img` to `path`, the format chosen by the extension: .png with
 * libpng (both builds); anything else through OpenImageIO: .tif/.tiff
 * (8 or 16 bits as the image), .exr (float 0..1), .jpg/.jpeg (8 bits),
 * .bmp, .tga, .webp, ...  The file appears atomically (temporary file,
 * then rename): a failure leaves no partial file.  opts may be NULL. */
int vw_image_write(vw_ctx *ctx, const char *path, const vw_image *img,
                   const vw_image_write_opts *opts);

/* An animated GIF written frame by frame (rotation
 * sequences: `voxwarp rotate -o spin.gif --fps 24`).  Needs OpenImageIO
 * (its GIF writer: per-frame 256-color palette with dithering, loops
 * forever).  GIF stores the frame delay in 1/100 s, so the rate is
 * 100 / round(100 / fps) (24 fps -> 25 fps).  Frames must all be
 * width x height; gray frames are written as gray RGB, alpha is dropped.
 * Nothing appears at `path` until vw_gif_close succeeds. */
typedef struct vw_gif vw_gif;
int vw_gif_open(vw_ctx *ctx, vw_gif **out, const char *path, int width, int height,
                double fps);
int vw_gif_add(vw_gif *gif, const vw_image *frame);
/* *out is finished by vw_gif_close or dropped by vw_gif_free, one of the
 * two.  Finishes the file and renames it into place; frees the writer
 * whatever the outcome (on failure no file is left). */
int vw_gif_close(vw_gif *gif);
/* Discards an unfinished GIF (no file left behind); accepts NULL. */
void vw_gif_free(vw_gif *gif);

/* ================================================================== */
/* 11. Utilities                                                      */
/* ================================================================== */

/* Statistics of a volume, comparison of two images, analytic test
 * volumes, and the machine's core count. */

/* ---- statistics of a volume ---- */

typedef struct vw_stats {
    size_t count;   /* voxels */
    size_t finite;  /* voxels with a finite value (NaN / inf are skipped) */
    double min, max, mean, stddev; /* over the finite values (0 if none) */
} vw_stats;

int vw_volume_stats(vw_ctx *ctx, const vw_volume *vol, vw_stats *st);
/* Exact percentiles (p[q] in 0..100) of the finite values, linearly
 * interpolated between ranks: out[q] for each of the np entries of p.
 * Integer types up to 16 bits use a histogram (no copy); others sort a
 * double copy (8 bytes per voxel, counted against the memory limit). */
int vw_volume_percentiles(vw_ctx *ctx, const vw_volume *vol, const double *p, int np,
                          double *out);

/* ---- comparing two images ---- */

/* How two images differ, in sample units (0..255 for 8-bit images,
 * 0..65535 for 16-bit). */
typedef struct vw_image_diff {
    size_t pixels;    /* width * height */
    double rmse;      /* root mean square difference over all samples */
    double psnr;      /* 20 log10(peak / rmse) in dB; INFINITY if identical */
    double max_abs;   /* largest absolute difference of one sample */
    size_t differing; /* pixels with some channel differing by > threshold */
} vw_image_diff;

/* Compares two images of the same size, channel count and depth (anything
 * else is VW_ERR_ARG, with a message giving both shapes).  `threshold` is
 * in sample units (>= 0). */
int vw_image_compare(vw_ctx *ctx, vw_image_diff *out, const vw_image *a, const vw_image *b,
                     double threshold);

/* ---- analytic test volumes ---- */

/* An f32 volume of n x n x n voxels (n >= 2), spacing 1, sampled on
 * [-1, 1]^3 (voxel i at u = 2 i / (n - 1) - 1).  `kind`:
 *  "sphere": 1 inside radius 0.6, 0 outside, with a linear edge one voxel
 *            wide (value 0.5 on the radius);
 *  "shells": nested spheres of radii 0.8, 0.55, 0.3 adding 1/3 each (values
 *            1/3, 2/3, 1 from the outside in; one-voxel linear edges), for
 *            several isosurfaces;
 *  "slab":   1 where |u_x| < 0.5 (a slab perpendicular to x), same edges;
 *  "ramp":   u -> (u_x + 1) / 2, i.e. i / (n - 1), linear along x;
 *  "ml":     the Marschner-Lobb signal (f_M = 6, alpha = 0.25), in [0, 1].
 * Unknown kinds are VW_ERR_ARG with a message listing the valid ones. */
int vw_phantom(vw_ctx *ctx, vw_volume **out, const char *kind, size_t n);
/* The name of the i-th phantom kind, NULL past the end. */
const char *vw_phantom_name(int i);

/* ---- the machine ---- */

/* Number of online cores (at least 1). */
int vw_cpu_count(void);

/* ================================================================== */
/* 12. Merged visualizations: geometry and a second volume            */
/* ================================================================== */

/* Levoy's conclusion: to see geometry and sampled data with correct
 * visibility, scan-convert the geometry into the sampled array and merge
 * classified volumes voxel by voxel, before the encodings; either
 * renderer then draws the ensemble as one volume (a merged volume costs
 * nothing more per frame).  Everything here works on the classified
 * volume's grid: voxel (i, j, k) lies at the physical position
 * origin + (i, j, k) * spacing (vw_grid). */

/* Where a grid lies: physical position of voxel (i, j, k) = origin +
 * (i, j, k) * spacing, per axis. */
typedef struct vw_grid {
    size_t dim[3];
    double origin[3];
    double spacing[3];
} vw_grid;

/* The grid of `cv`, the classified volume vw_classify_volume(vol, p) made:
 * its dims and spacing, and the origin of vol (vw_volume.origin) moved by
 * p's crop (crop_lo * spacing); a resampling keeps the end voxels'
 * positions (vw_volume_resample), so it does not move the origin. */
void vw_classified_grid(const vw_classified *cv, const vw_volume *vol, const vw_params *p,
                        vw_grid *out);

/* ---- atomic models (PDB, mmCIF) ---- */

typedef struct vw_atom {
    double pos[3];      /* orthogonal coordinates, Angstrom */
    char element[4];    /* "C", "FE" (upper case; from the element column,
                           else from the atom name) */
    char name[8];       /* atom name ("CA") */
} vw_atom;

/* An atomic model: the first model of the file, the first alternative
 * location of each atom (blank or the first letter seen), hydrogens
 * kept.  Bonds: the file's CONECT records (PDB) if any, else distance
 * rules (see vw_molecule_bonds). */
typedef struct vw_molecule {
    vw_ctx *ctx;
    size_t natoms;
    vw_atom *atoms;
    size_t nbonds;
    size_t (*bonds)[2]; /* atom indices */
} vw_molecule;

/* Reads a PDB (ATOM / HETATM / CONECT / MODEL / ENDMDL records, fixed
 * columns) or mmCIF (_atom_site loop: Cartn_x/y/z, type_symbol,
 * label_atom_id or auth_atom_id, label_alt_id, pdbx_PDB_model_num) file;
 * which is decided by the content ("data_" / "loop_" first: mmCIF).
 * Strict: a malformed coordinate, a non-finite or absurd (|x| > 1e5 A)
 * coordinate, a line longer than 4096 bytes, more than 10,000,000 atoms
 * or a CONECT to an unknown serial is VW_ERR_FORMAT, the message naming
 * the file and line.  No atoms: VW_ERR_FORMAT.  *out is the caller's:
 * vw_molecule_free.  vw_molecule_parse reads `len` bytes in memory
 * (`name` for messages). */
int vw_molecule_read(vw_ctx *ctx, vw_molecule **out, const char *path);
int vw_molecule_parse(vw_ctx *ctx, vw_molecule **out, const char *name, const void *data,
                      size_t len);
void vw_molecule_free(vw_molecule *m);
/* Bonds by distance, replacing m's: atoms i, j are bonded when their
 * distance is above 0.4 A and below r_i + r_j + 0.4 A, r the covalent
 * radius of the element (H 0.31, C 0.76, N 0.71, O 0.66, P 1.07, S 1.05,
 * others 1.2); found through a grid of cells (linear time). */
int vw_molecule_bonds(vw_ctx *ctx, vw_molecule *m);
/* The CPK color of an element (C gray, O red, N blue, S yellow, H white,
 * P orange, others pink), r, g, b in 0..1. */
void vw_element_color(const char *element, double rgb[3]);

/* ---- triangle meshes (STL, OBJ) ---- */

typedef struct vw_mesh {
    vw_ctx *ctx;
    size_t ntris;
    float (*tris)[9];   /* three vertices x, y, z each, physical units */
} vw_mesh;

/* Reads binary STL (80-byte header, u32 count, 50 bytes a triangle: the
 * count must match the file's size exactly), ASCII STL ("solid" ...
 * "facet" ... "vertex x y z" ...) or Wavefront OBJ ("v x y z", "f a b c
 * ..." with a/b/c or negative indices; polygons are fanned; other records
 * ignored).  Strict: non-finite or absurd (> 1e7) coordinates, a face
 * index out of range, a line longer than 4096 bytes, more than 50,000,000
 * triangles, a truncated file: VW_ERR_FORMAT naming the file and line
 * (or byte offset).  vw_mesh_parse: the same on `len` bytes in memory. */
int vw_mesh_read(vw_ctx *ctx, vw_mesh **out, const char *path);
int vw_mesh_parse(vw_ctx *ctx, vw_mesh **out, const char *name, const void *data, size_t len);
void vw_mesh_free(vw_mesh *m);

/* ---- scan conversion ---- */

/* Geometry scan-converted onto a grid, antialiased as Levoy's isosurfaces
 * are: from the signed distance d to the surface (negative inside), the
 * value f = clamp(0.5 - d / h, 0, 1) with h the smallest spacing, a linear
 * edge one voxel wide (vw_phantom's edges), so the surface is the 0.5
 * isosurface of a smooth field; and per voxel the color of the nearest
 * primitive.  vw_geometry_classify makes it a classified volume. */
typedef struct vw_geometry {
    vw_volume *field;   /* f32, the grid's dims and spacing */
    uint8_t *rgb;       /* 3 bytes per voxel, the nearest primitive's color */
} vw_geometry;

void vw_geometry_free(vw_ctx *ctx, vw_geometry *g);

typedef struct vw_ballstick {
    double atom_radius;  /* sphere radius, physical units (0.4) */
    double bond_radius;  /* cylinder radius (0.15); 0 = no bonds */
} vw_ballstick;
void vw_ballstick_init(vw_ballstick *o);

/* Atoms as spheres and bonds as cylinders (each half the color of its
 * atom), CPK colors, at the atoms' coordinates on `grid` (vw_grid:
 * physical = origin + index * spacing).  Each primitive is written into
 * the voxels of its bounding box only, so the cost is the number of atoms
 * times the voxels of one atom (10,000 atoms into 256^3 in well under a
 * second).  Geometry outside the grid is clipped. */
int vw_scan_molecule(vw_ctx *ctx, vw_geometry *out, const vw_grid *grid,
                     const vw_molecule *m, const vw_ballstick *o);
/* A closed triangle mesh, in the grid's physical frame, colored `rgb`
 * (0..1): inside from the parity of crossings along each voxel row (x),
 * distance to the nearest triangle within the edge band.  An open mesh
 * gives the parity's result (a surface where the rows cross it). */
int vw_scan_mesh(vw_ctx *ctx, vw_geometry *out, const vw_grid *grid, const vw_mesh *m,
                 const double rgb[3]);
/* The classified volume of a geometry (RGB): the field classified by `p`
 * (vw_classify_volume; p->channels is taken as 3 and the window as the
 * values 0..1), each voxel's color then multiplied by the geometry's
 * color (so a white material is tinted; the specular term is tinted
 * too).  `p` NULL: an isosurface at 0.5, opacity 1, thickness 1 voxel,
 * default shading.  p->lighting camera: unshaded colors and the normals of
 * the field's gradient (the surface normal). */
int vw_geometry_classify(vw_ctx *ctx, vw_classified **out, const vw_geometry *g,
                         const vw_params *p);

/* ---- merging classified volumes ---- */

/* dst and src (same dims; gray or RGB each) merged voxel by voxel into
 * *dst: opacity 1 - (1 - a1)(1 - a2); color the premultiplied sum
 * a1 c1 + a2 c2 normalized by a1 + a2 (so each contributes in proportion
 * to its opacity, and the straight color stays within 0..1), i.e. the
 * premultiplied color (a1 c1 + a2 c2) a / (a1 + a2).  A gray volume
 * merged with an RGB one becomes RGB (*dst is then replaced).  Different
 * dims: VW_ERR_ARG. */
int vw_classified_merge(vw_ctx *ctx, vw_classified **dst, const vw_classified *src);
/* src (lying at physical origin src_origin) resampled onto `grid`:
 * trilinear interpolation of premultiplied color and opacity at each grid
 * voxel's physical position (transparent outside src), the opacity then
 * corrected from src's reference length min(src spacing) to the grid's
 * (1 - (1 - a)^(L_grid / L_src)).  *out is new (src's channels).  A
 * source with normals (camera lighting) gives one with normals: the
 * corners' unit normals weighted as their premultiplied colors,
 * renormalized and re-encoded (code 0 adds nothing; no sum: code 0). */
int vw_classified_resample(vw_ctx *ctx, vw_classified **out, const vw_classified *src,
                           const double src_origin[3], const vw_grid *grid);

/* ---- regions, masks and probabilities (combine.c) ---- */

/* Cut-aways and combined classifications act on the classified volume,
 * before the encodings, like merging: both renderers, the cache and every
 * frame of a rotation see one volume, and a region is cut exactly at
 * voxel resolution, never per ray. */

typedef enum vw_region_kind {
    VW_REGION_HALF = 1, /* the voxels p with n . (p - c) >= offset: p the
                           voxel's physical position (index * spacing), c
                           the volume's center, n the unit normal */
    VW_REGION_BOX,      /* the voxels with lo <= index <= hi on each axis */
    VW_REGION_MASK      /* the voxels where `mask` (same dims) is nonzero,
                           or equals `label` when label >= 0 */
} vw_region_kind;

typedef struct vw_region {
    vw_region_kind kind;
    double normal[3];      /* HALF: need not be unit, not zero */
    double offset;         /* HALF: along the unit normal, physical units */
    long lo[3], hi[3];     /* BOX: voxel indices, inclusive */
    const vw_volume *mask; /* MASK: borrowed */
    double label;          /* MASK: < 0 any nonzero value */
} vw_region;

/* Whether voxel (i, j, k) of a dim-sized volume with that spacing lies
 * in r (r checked by the functions below: call them first). */
int vw_region_contains(const vw_region *r, const size_t dim[3], const double spacing[3],
                       size_t i, size_t j, size_t k);
/* The voxels of *dst inside r replaced by src's (same dims: the paper's
 * figure 8, two classifications of one volume each in its own region).
 * A gray *dst with an RGB src becomes RGB (*dst is then replaced); a gray
 * src in an RGB *dst is gray in every channel.  VW_ERR_ARG: different
 * dims, a zero normal, a mask of other dims. */
int vw_classified_select(vw_ctx *ctx, vw_classified **dst, const vw_classified *src,
                         const vw_region *r);
/* Carving: the voxels of cv inside r (keep 0) or outside it (keep 1) made
 * transparent (color and opacity 0). */
int vw_classified_cut(vw_ctx *ctx, vw_classified *cv, const vw_region *r, int keep);
/* Each voxel's opacity multiplied by prob / full (a probability or
 * confidence volume of the same dims; full 1 for 0..1, 255 for 0..255;
 * 0: 255 when some value exceeds 1, else 1).  VW_ERR_ARG: other dims, a
 * value below 0, above full, or not finite. */
int vw_classified_probability(vw_ctx *ctx, vw_classified *cv, const vw_volume *prob,
                              double full);
/* vol (lying at vol->origin with vol->spacing) placed on `grid` by
 * nearest-neighbour sampling at each grid voxel's physical position (0
 * outside vol): a mask, label or probability volume of the same frame as
 * a cropped or resampled classified volume.  *out is new, vol's type. */
int vw_volume_place_nearest(vw_ctx *ctx, vw_volume **out, const vw_volume *vol,
                            const vw_grid *grid);

/* ---- label maps and their color tables (labels.c, colortable.c) ---- */

#define VW_MAX_LABEL 65535

typedef struct vw_label_color {
    int defined;       /* the table gives this label */
    double rgb[3];     /* 0..1 */
    double alpha;      /* opacity 0..1 (0: not drawn) */
    char name[64];     /* as in the file, truncated */
} vw_label_color;

typedef struct vw_color_table {
    vw_ctx *ctx;
    int max_label;          /* the largest label given */
    vw_label_color *entry;  /* max_label + 1 entries, by label */
} vw_color_table;

/* Reads a 3D Slicer color table (.ctbl / .txt: "LABEL NAME R G B A", R G
 * B A integers 0..255) or an ITK-SNAP label description file ("IDX R G B
 * A VIS MSH "NAME"", A in 0..1, VIS 0 hides the label); '#' starts a
 * comment.  Strict: a malformed or out-of-range field, a label above
 * VW_MAX_LABEL or given twice, a line over 4096 bytes, a NUL byte, the
 * two formats mixed or no label at all are VW_ERR_FORMAT naming the file
 * and line.  *out is the caller's: vw_color_table_free.
 * vw_color_table_parse: the same on len bytes (name for messages). */
int vw_color_table_read(vw_ctx *ctx, vw_color_table **out, const char *path);
int vw_color_table_parse(vw_ctx *ctx, vw_color_table **out, const char *name, const void *data,
                         size_t len);
void vw_color_table_free(vw_color_table *t);

/* A label map (integer values 0..VW_MAX_LABEL, any type) classified by a
 * color table, RGB: each label's indicator is smoothed by a Gaussian of
 * `smooth` voxels (0: none, a staircase at voxel size; 1 is a good
 * default), the surface drawn where the smoothed indicator of the drawn
 * labels (alpha > 0) crosses 0.5, shaded with its gradient by p's
 * shading (vw_geometry_classify; p NULL: the defaults), each voxel's
 * color and opacity the smoothed mean of the nearby labels'.  Labels the
 * table lacks are not drawn.  A value not an integer in range:
 * VW_ERR_ARG naming the voxel. */
int vw_classify_labels(vw_ctx *ctx, vw_classified **out, const vw_volume *labels,
                       const vw_color_table *t, double smooth, const vw_params *p);
/* Labels modulating a classification: each voxel's color multiplied by
 * its label's table color (the bone colored by its label); voxels of a
 * label the table lacks, or of label 0, keep theirs.  Same dims; a gray
 * *cv becomes RGB (replaced). */
int vw_classified_tint(vw_ctx *ctx, vw_classified **cv, const vw_volume *labels,
                       const vw_color_table *t);

/* Where the normals of a label map's surfaces come from. */
typedef enum vw_label_normals {
    VW_LABEL_NORMALS_LABEL = 0,    /* the smoothed indicator's gradient */
    VW_LABEL_NORMALS_INTENSITY = 1 /* the intensity volume's gradient (a CT's
                                      bone surface, not the segmentation's
                                      voxel steps), turned to the label
                                      surface's outside */
} vw_label_normals;

/* How vw_classify_labels_with draws a label map. */
typedef struct vw_label_opts {
    double smooth;              /* Gaussian sigma of the indicators, voxels
                                   (1; 0: the voxel staircase) */
    vw_label_normals normals;   /* VW_LABEL_NORMALS_LABEL */
    const vw_volume *intensity; /* for the intensity normals: any type, placed
                                   by origin and spacing against the labels'
                                   (its central differences blended
                                   trilinearly between voxels) */
    int interfaces;             /* 1: each drawn label its own surface, so two
                                   touching labels show the boundary between
                                   them (merged as vw_classified_merge); 0:
                                   only the surface of all drawn labels
                                   together */
} vw_label_opts;

/* smooth 1, label normals, no interfaces. */
void vw_label_opts_init(vw_label_opts *o);
/* vw_classify_labels with o's choices (NULL: vw_label_opts_init's; equal
 * to vw_classify_labels then).  p->lighting VW_LIGHTING_CAMERA gives the
 * camera mode's volume (material colors and normal codes); intensity
 * normals or interfaces in the baked mode are made in the camera mode
 * and shaded for p's reference view (vw_shade, the color times S). */
int vw_classify_labels_with(vw_ctx *ctx, vw_classified **out, const vw_volume *labels,
                            const vw_color_table *t, const vw_label_opts *o,
                            const vw_params *p);

/* ================================================================== */
/* 13. Projection modes, colormaps and antialiasing                   */
/* ================================================================== */

/* Besides compositing (sections 6-9), a ray can be reduced to one number
 * of the windowed data value f1 (vw_prep's output, 0..1): its maximum
 * (MIP), its minimum (MinIP) or its mean (average, an X-ray-like
 * picture).  Both renderers do it: a shear-warp projector (fast, over
 * 8-bit encodings of f1 per principal axis) and a reference ray caster
 * (trilinear samples every step along each ray, clipped to the box of the
 * voxel centers as in vw_raycast), on the same vw_view.  Their output is
 * two float planes, the projected value (0..1) and the coverage (the
 * fraction of the pixel whose rays meet the box of voxel centers: 0 or 1
 * per ray, fractional at the box's silhouette in shear-warp), which a
 * colormap turns into an image over a background; the coverage is also
 * the alpha a transparent background needs. */
typedef enum vw_project_mode {
    VW_PROJECT_MIP = 1,     /* maximum along the ray */
    VW_PROJECT_MINIP = 2,   /* minimum along the ray */
    VW_PROJECT_AVERAGE = 3  /* mean of the samples along the ray */
} vw_project_mode;
/* "mip", "minip", "average"; NULL for another value. */
const char *vw_project_mode_name(vw_project_mode mode);

/* The shear-warp projector over f1 (f32, values in 0..1; others are
 * clamped): builds its three encodings here (1 byte per voxel per axis,
 * plus per scanline the span of voxels that can matter to `mode`: for MIP
 * and average those above 0, for MinIP those below 1; the rest is never
 * visited).  f1 may be freed after this.  *out: vw_projector_free. */
typedef struct vw_projector vw_projector;
int vw_projector_new(vw_ctx *ctx, vw_projector **out, const vw_volume *f1,
                     vw_project_mode mode);
/* A projector over the encodings of `src` (which must outlive it), with
 * its own context and buffers: one per thread, the encodings made once. */
int vw_projector_new_shared(vw_ctx *ctx, vw_projector **out, const vw_projector *src);
void vw_projector_free(vw_projector *p);
/* Projects `view` into value[] and coverage[] (caller's, view->width *
 * view->height floats each, row 0 at the top; coverage may be NULL).
 * Value is the coverage-weighted mean of the warped intermediate value
 * where coverage > 0, and 0 where it is 0.  threads 0 = the context's.
 * Orthographic views only: VW_ERR_ARG for a perspective one (fov != 0),
 * which vw_project_raycast renders. */
int vw_projector_render(vw_projector *p, float *value, float *coverage, const vw_view *view,
                        int threads);
/* The mode a projector was made for. */
vw_project_mode vw_projector_mode(const vw_projector *p);

/* The reference: one ray per pixel center (N x N sub-pixel rays averaged,
 * value weighted by coverage), trilinear samples of f1 every step * L0 on
 * the same sample planes as vw_raycast (step 0.001..1000, 1 = L0). */
int vw_project_raycast(vw_ctx *ctx, float *value, float *coverage, const vw_volume *f1,
                       vw_project_mode mode, const vw_view *view, double step,
                       int rays_per_pixel, int threads);

/* ---- colormaps ---- */

/* A map from a value in 0..1 to a color (r, g, b, a in 0..1), piecewise
 * linear between its control points.  Named maps: "gray" (one channel),
 * "hot", "viridis", "magma", "inferno", "plasma", "cividis" (matplotlib's
 * 256-entry tables).  Files:
 *  - a text table, one control point per line, "VALUE R G B [A]" with
 *    R G B A in 0..1 (A default 1), '#' comments and blank lines allowed,
 *    VALUEs strictly increasing, at least 2 points;
 *  - ParaView's JSON colormap (the file ParaView exports: an object or an
 *    array whose first element is one), its "RGBPoints" [x, r, g, b, ...]
 *    and "ColorSpace" ("RGB", the default, or "Lab": interpolated in
 *    CIELAB).
 * The first value of a file maps to 0 and the last to 1 (as ParaView
 * rescales a map to the data range).  Errors name the file and line. */
typedef struct vw_colormap vw_colormap;
/* A named map, else the file `name_or_path` (.json: ParaView; else a text
 * table).  Unknown names that are not files list the named maps. */
int vw_colormap_new(vw_ctx *ctx, vw_colormap **out, const char *name_or_path);
/* Parses a colormap from memory (`what` names it in errors); json 1 for
 * ParaView's format, 0 for a text table. */
int vw_colormap_parse(vw_ctx *ctx, vw_colormap **out, const char *text, size_t n,
                      int json, const char *what);
void vw_colormap_free(vw_colormap *cm);
/* The i-th named map, NULL past the end. */
const char *vw_colormap_name(int i);
/* 1 for gray (the output image is gray), 3 otherwise. */
int vw_colormap_channels(const vw_colormap *cm);
/* The color at v (clamped to 0..1). */
void vw_colormap_eval(const vw_colormap *cm, double v, double rgba[4]);
/* out (caller's: width x height, vw_colormap_channels channels, 8 bits) =
 * per pixel with k = coverage * a(value): k * rgb(value) + (1 - k) *
 * background (a gray image's background is the mean of the three),
 * rounded to nearest.  coverage NULL = 1.  An image with one channel
 * more (2 gray + alpha, 4 RGBA) gets a transparent background instead:
 * straight color rgb(value) and alpha k, so that compositing it over a
 * color equals applying the map with that background (to within one
 * level); `background` is then ignored. */
int vw_colormap_apply(vw_ctx *ctx, vw_image *out, const vw_colormap *cm, const float *value,
                      const float *coverage, const double background[3]);

/* ---- antialiasing ---- */

/* Box-filters `in` (8 bits, any channels) by n x n into out (caller's,
 * in->width / n x in->height / n, same channels): each output sample is
 * the mean of its n x n input samples, rounded to nearest.  Rendering n
 * times larger and reducing is what ChimeraX's "supersample" does.  2 and
 * 4 channels are straight alpha: the alpha is the mean, the colors the
 * alpha-weighted mean (the mean of the premultiplied colors divided by
 * the mean alpha; 0 where it is 0), so that the reduced image composites
 * as the mean of the composited input does. */
int vw_image_reduce(vw_ctx *ctx, vw_image *out, const vw_image *in, int n);

#ifdef __cplusplus
}
#endif

#endif /* VOXWARP_H */
