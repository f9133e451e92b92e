/* slicer.h - the streaming classifier (slicer.c), private to the library:
 * the per-slab driver of the kernels of pipeline.h, used by the
 * precompute's entry (precompute.c).  A header of its own so that the
 * kernels below it cannot call back up into it. */
#ifndef VW_SLICER_H
#define VW_SLICER_H

#include "pipeline.h"

typedef struct vw__slicer vw__slicer;
/* Prepares classification of vol with p (statistics, window, gradient_max,
 * tables).  Working memory: a few slices per thread, the tables, and
 *  - with blur or resampling (whole-volume by nature), or a crop of data
 *    wider than 16 bits: the prepared f32 copy (4 bytes per voxel);
 *  - with an opacity blur: the whole classified volume.
 * vol must stay alive and unchanged until vw__slicer_free. */
int vw__slicer_new(vw_ctx *ctx, vw__slicer **out, const vw_volume *vol, const vw_params *p);
/* dims, spacing, color (1 or 3) of the classified volume it makes */
void vw__slicer_info(const vw__slicer *s, size_t dim[3], double spacing[3], int *color);
/* Classified z-slices [k0, k1) into out ((k1-k0)*dim[0]*dim[1]*(color+1)
 * bytes, layout of vw_classified.data), byte-identical to what
 * vw_classify_volume gives for those slices.  Any ranges in any order
 * work; each call windows two neighbouring slices per slab of work beyond
 * its own, so ranges of 8 slices or more are efficient.  Uses the
 * context's threads. */
int vw__slicer_slices(vw__slicer *s, size_t k0, size_t k1, uint8_t *out);
void vw__slicer_free(vw__slicer *s);

#endif
