/* rle_slices.h - intermediate slices for oblique shear-warp views
 * (rle_slices.c), private to the library. */
#ifndef VW_RLE_SLICES_H
#define VW_RLE_SLICES_H

#include "shearwarp.h"

/* The automatic rule's bound and cap: a view gets m slices per voxel
 * slice when the physical distance between its samples along a ray, over
 * the smallest voxel spacing L0 (the ray caster's step), exceeds
 * VW__SLICES_BOUND; m = ceil(that / bound), at most VW__SLICES_AUTO_MAX.
 * For cubic voxels that ratio is sqrt(1 + si^2 + sj^2), 1 .. sqrt(3). */
#define VW__SLICES_BOUND 1.2
#define VW__SLICES_AUTO_MAX 2

/* The sample spacing along the rays of view f over the smallest of the
 * volume's voxel spacings: sqrt((si ri)^2 + (sj rj)^2 + rk^2), each r the
 * spacing of that factor axis over the smallest; exactly
 * sqrt(1 + si^2 + sj^2) for cubic voxels (r = 1). */
double vw__slices_ratio(const vw_factor *f, const double spacing[3]);

/* Slices per voxel slice for view f of a volume of voxel spacing
 * `spacing`: `setting` as vw_shearwarp_set_slices (0 automatic, 1 off, N
 * forced); 1 when f->nk < 2. */
int vw__slices_pick(int setting, const vw_factor *f, const double spacing[3]);

/* The encoding of principal axis c of rle with m - 1 slices interpolated
 * between each pair of voxel slices (nk' = m (nk - 1) + 1 slices, dense
 * slice m k holding voxel slice k's scanlines byte for byte), in the same
 * layout and voxel format.  An interpolated voxel at t = p / m between
 * voxels v0 and v1: opacity (1 - t) a0 + t a1, color the
 * opacity-weighted mean (premultiplied interpolation, as the ray caster
 * interpolates, so a transparent neighbour does not darken it), normal
 * (camera mode) the opacity-weighted mean of the unit normals,
 * renormalized and re-encoded; transparent when its opacity byte is at
 * or below the encoding's minimum.  Threads over the dense slices (0: the
 * context's setting); the same bytes for any thread count.  VW_ERR_LIMIT
 * beyond the memory limit or 32-bit offsets, VW_ERR_NOMEM when an
 * allocation fails.  Its blocks come from rle's context (charged there,
 * within ctx's limit as well); ctx's threads do the work and ctx gets the
 * error.  *out is zeroed first; free it with vw__rle_axis_free (also
 * after a failure). */
int vw__rle_slices(vw_ctx *ctx, const vw_rle *rle, int c, int m, int threads,
                   vw__rle_axis *out);
void vw__rle_axis_free(const vw_rle *rle, vw__rle_axis *ax);

/* The denser encoding of axis c with m (2..VW_SLICES_MAX) slices per
 * voxel slice that every renderer of rle shares (rle->dense): the one
 * another renderer built, or, if none did yet, built now by vw__rle_slices
 * with ctx and threads; while another renderer builds it, this waits
 * (sleeping; VW_ERR_INTERRUPTED if ctx is interrupted meanwhile).  A
 * failed build (its error in ctx) leaves it unbuilt, for the next
 * caller to try.  It stays valid until vw_rle_free. */
int vw__rle_dense_get(vw_ctx *ctx, const vw_rle *rle, int c, int m, int threads,
                      const vw__rle_axis **out);
/* Bytes of an encoding of voxels of vb bytes (as vw_rle_bytes counts). */
size_t vw__rle_axis_bytes(const vw__rle_axis *ax, int vb);

#endif
