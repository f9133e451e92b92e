/* vw_oiio.h - the C interface of src/oiio.cpp (the only file that sees
 * OpenImageIO), used by read_stack.c (slices, pages, VDB) and
 * write_image.c (images, GIF).  Library-private.
 *
 * oiio.cpp is not in libvoxwarp.a: it is the plugin voxwarp-oiio.so,
 * which oiio_load.c dlopen()s the first time an OpenImageIO format is used
 * (linking OpenImageIO into every program costs ~260 shared libraries,
 * 0.7 s and 130 MB at each start).  Every vw__oiio_* function below is
 * defined in oiio_load.c in all builds and forwards to the plugin's table;
 * without the plugin (make OIIO=0, or not found) it returns
 * VW_ERR_UNSUPPORTED with vw__oiio_why().  No C++ exception crosses this
 * interface: oiio.cpp catches everything and turns it into a status and a
 * message. */
#ifndef VW_OIIO_H
#define VW_OIIO_H

#include "voxwarp.h"

#ifdef __cplusplus
extern "C" {
/* vw_internal.h uses <stdatomic.h>, which C++17 cannot include: the few
 * core helpers oiio.cpp needs are declared again here (same signatures). */
int vw__err(vw_ctx *ctx, int status, const char *fmt, ...);
void *vw__malloc(vw_ctx *ctx, size_t size);
void vw__free(vw_ctx *ctx, void *ptr);
int vw__mul3(size_t a, size_t b, size_t c, size_t *out);
#endif

/* One 2-D image: channels interleaved, row 0 first, no padding.  `data`
 * is allocated with vw__malloc (free with vw__slice_free). */
typedef struct vw__slice {
    int width, height, channels;
    vw_type type;
    void *data;
    double spacing[3]; /* physical pixel size from the file's metadata, in
                          mm (x, y; z = distance between pages for an
                          ImageJ stack); 0 where unknown */
} vw__slice;

void vw__slice_free(vw_ctx *ctx, vw__slice *s);

/* Number of pages (subimages) of an image file, or a negative status. */
int vw__oiio_pages(vw_ctx *ctx, const char *path, int *npages);
/* Reads page `page` (0-based) of an image file, in its native sample type
 * (half is widened to f32).  A volume page (depth > 1, e.g. OpenVDB) is
 * refused here; see vw__oiio_read_volume. */
int vw__oiio_read(vw_ctx *ctx, const char *path, int page, vw__slice *out);
/* Reads a file whose first page is itself a 3-D image (depth > 1: OpenVDB
 * grids through OpenImageIO's dense volume access) as f32, channel 0. */
int vw__oiio_read_volume(vw_ctx *ctx, const char *path, vw_volume **out);

/* Writes `img` to `path` in the format named by `ext` ("tif", "exr",
 * "jpg", ...; OpenImageIO's choice by extension).  `path` is usually a
 * temporary name; the caller renames it.  exr: samples are written as
 * float in 0..1.  quality: JPEG quality 1..100. */
int vw__oiio_write(vw_ctx *ctx, const char *path, const char *ext, const vw_image *img,
                   int quality);

/* An animated GIF being written frame by frame (OpenImageIO's GIF writer,
 * subimages appended; 3-channel 8-bit frames). */
typedef struct vw__oiio_gif vw__oiio_gif;
int vw__oiio_gif_open(vw_ctx *ctx, vw__oiio_gif **out, const char *path, int width,
                      int height, double fps);
int vw__oiio_gif_add(vw_ctx *ctx, vw__oiio_gif *g, const uint8_t *rgb);
/* Finishes the file (commit = 1) or just releases everything. */
int vw__oiio_gif_close(vw_ctx *ctx, vw__oiio_gif *g);

/* ---- the plugin interface: oiio_load.c (host) <-> oiio.cpp (plugin) ---- */
#define VW_OIIO_PLUGIN_FILE "voxwarp-oiio.so"
#define VW_OIIO_PLUGIN_ENTRY "vw_oiio_plugin_v1"
#define VW_OIIO_PLUGIN_VERSION 1

/* The core functions the plugin calls, handed to it by the loader (the
 * plugin does not link libvoxwarp.a: one copy of the memory accounting and
 * error state, in the program). */
typedef struct vw__oiio_host {
    int version;
    int (*err)(vw_ctx *ctx, int status, const char *fmt, ...);
    void *(*malloc)(vw_ctx *ctx, size_t size);
    void (*free)(vw_ctx *ctx, void *ptr);
    int (*volume_new)(vw_ctx *ctx, vw_volume **out, const size_t dim[3], vw_type type);
    void (*volume_free)(vw_volume *v);
    int (*ctx_status)(const vw_ctx *ctx);
    int (*mul3)(size_t a, size_t b, size_t c, size_t *out);
    size_t (*type_size)(vw_type type);
} vw__oiio_host;

/* The plugin's entry points: the vw__oiio_* functions above. */
typedef struct vw__oiio_plugin {
    int version; /* VW_OIIO_PLUGIN_VERSION */
    int (*pages)(vw_ctx *ctx, const char *path, int *npages);
    int (*read)(vw_ctx *ctx, const char *path, int page, vw__slice *out);
    int (*read_volume)(vw_ctx *ctx, const char *path, vw_volume **out);
    int (*write)(vw_ctx *ctx, const char *path, const char *ext, const vw_image *img,
                 int quality);
    int (*gif_open)(vw_ctx *ctx, vw__oiio_gif **out, const char *path, int width, int height,
                    double fps);
    int (*gif_add)(vw_ctx *ctx, vw__oiio_gif *g, const uint8_t *rgb);
    int (*gif_close)(vw_ctx *ctx, vw__oiio_gif *g);
} vw__oiio_plugin;

/* The one symbol the plugin exports (VW_OIIO_PLUGIN_ENTRY): keeps `host`
 * and returns its table, or NULL if host->version is not its own. */
typedef const vw__oiio_plugin *(*vw__oiio_plugin_fn)(const vw__oiio_host *host);

/* NULL if the OpenImageIO formats are available (loading the plugin on the
 * first call), else why not: "built without OpenImageIO" or which plugin
 * files were tried and dlerror() for each. */
const char *vw__oiio_why(void);

#ifdef __cplusplus
}
#endif

#endif
