/* precompute.h - the precompute's streaming object (precompute.c),
 * private to the library: the volume and parameters set up once (window,
 * shading, gradient_max, table), then classified z-slices on demand, for
 * vw_classify_volume and vw_rle_classify alike. */
#ifndef VW_PRECOMPUTE_H
#define VW_PRECOMPUTE_H

#include "vw_internal.h"

typedef struct vw__precompute vw__precompute;
/* Prepares classification of vol with p (statistics, window, gradient_max,
 * tables).  Working memory: a few slices per thread, the tables, and
 *  - with blur or resampling (whole-volume by nature), or a crop of data
 *    wider than 16 bits: the prepared f32 copy (4 bytes per voxel);
 *  - with an opacity blur: the whole classified volume.
 * vol must stay alive and unchanged until vw__precompute_free. */
int vw__precompute_new(vw_ctx *ctx, vw__precompute **out, const vw_volume *vol,
                       const vw_params *p);
/* dims, spacing, color (1 or 3) of the classified volume it makes, and
 * whether it is the camera mode's (with normals; camera may be NULL) */
void vw__precompute_info(const vw__precompute *pc, size_t dim[3], double spacing[3],
                         int *color, int *camera);
/* Classified z-slices [k0, k1), as vw__slicer_slices (any ranges, in any
 * order; the context's threads); in the camera mode nrm (if not NULL)
 * receives their normal codes. */
int vw__precompute_slices(vw__precompute *pc, size_t k0, size_t k1, uint8_t *out,
                          uint16_t *nrm);
void vw__precompute_free(vw__precompute *pc);

#endif
