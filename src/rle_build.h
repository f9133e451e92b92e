/* rle_build.h - the run-length encoder fed z-slice by z-slice (rle.c),
 * private to the library: vw_rle_build feeds it the slices of a dense
 * classified volume, vw_rle_classify the slices of the streaming
 * classifier, so no dense classified volume is ever needed. */
#ifndef VW_RLE_BUILD_H
#define VW_RLE_BUILD_H

#include "shearwarp.h"

/* A source of classified z-slices (layout of vw_classified.data, slice k
 * at offset k * dim[0] * dim[1] * (color + 1)).  get() is called for
 * [k0, k1) in increasing, adjacent ranges covering [0, dim[2]); it either
 * fills buf (room for k1 - k0 slices) and sets *out = buf, or, when
 * `direct` is set (buf is then NULL), points *out at slices it holds.
 * It returns VW_OK or an error status with the context's message set. */
typedef struct vw__slice_src {
    int (*get)(void *user, size_t k0, size_t k1, uint8_t *buf, const uint8_t **out);
    void *user;
    int direct;
} vw__slice_src;

/* The three encodings of the classified volume the source delivers
 * (dims, spacing and color as given), byte for byte what vw_rle_build
 * makes of the same volume.  Working memory beyond the encodings: a slab
 * of slices (unless direct), one bit per voxel and 4 bytes per voxel row;
 * no dense classified volume.  Threads: the context's setting. */
int vw__rle_stream(vw_ctx *ctx, vw_rle **out, const size_t dim[3], const double spacing[3],
                   int color, double min_opacity, const vw__slice_src *src);
/* The same with each axis's i', j', k' given (perm[c][2] == c; NULL:
 * vw__axis_perm's), so that tests reach every scanline order whatever
 * vw__axis_perm decides.  The renderer must use vw__axis_perm's. */
int vw__rle_stream_perm(vw_ctx *ctx, vw_rle **out, const size_t dim[3],
                        const double spacing[3], int color, double min_opacity,
                        const vw__slice_src *src, const int perm[3][3]);

/* The same with `lit` (the camera mode): the source's voxels are
 * color + 3 bytes, vw__rle_interleave's layout. */
int vw__rle_stream_lit(vw_ctx *ctx, vw_rle **out, const size_t dim[3], const double spacing[3],
                       int color, int lit, double min_opacity, const vw__slice_src *src,
                       const int perm[3][3]);
/* n voxels of classified bytes cls (color + 1 each) and their normal codes
 * into dst as the lit encodings hold them: the color bytes, the code's
 * low and high byte, the opacity. */
void vw__rle_interleave(uint8_t *dst, const uint8_t *cls, const uint16_t *nrm, size_t n,
                        int color);
/* Slices per source call (the streaming classifier's unit). */
#define VW__RLE_SLAB 8

#endif
