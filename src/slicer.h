/* slicer.h - the streaming classifier (slicer.c), private to the library:
 * the per-slab driver of the kernels of pipeline.h, set up and used by the
 * precompute's entry (precompute.c).  A header of its own so that the
 * kernels below it cannot call back up into it. */
#ifndef VW_SLICER_H
#define VW_SLICER_H

#include "pipeline.h"

/* What the slicer reads: the box [lo, lo + dim) of vol, windowed slice by
 * slice by wlut (integer types of at most 16 bits, vw__window_lut) or by
 * wlo and wscale; or, with in_place, vol is the prepared f32 volume
 * itself (lo 0, dim its dims), read without a copy. */
typedef struct vw__slicer_src {
    const vw_volume *vol;
    size_t lo[3], dim[3];
    const float *wlut;
    double wlo, wscale;
    int in_place;
} vw__slicer_src;

typedef struct vw__slicer vw__slicer;
/* A slicer over src shaded by sd, making classified voxels of `color` (1
 * or 3) bytes plus opacity.  Working memory: a few slices per thread (one
 * row per thread when in place).  src->vol, src->wlut and sd must stay
 * alive and unchanged until vw__slicer_free. */
int vw__slicer_new(vw_ctx *ctx, vw__slicer **out, const vw__slicer_src *src,
                   const vw__shader *sd, int color);
/* The q_g histogram of every voxel (the pre-pass of an automatic
 * gradient_max); needs no table. */
int vw__slicer_gradient_hist(vw__slicer *s, size_t hist[256]);
/* The table the slices are classified with (kept by pointer). */
void vw__slicer_set_table(vw__slicer *s, const vw__ctable *tab);
/* Classified z-slices [k0, k1) into out ((k1-k0)*dim[0]*dim[1]*(color+1)
 * bytes, layout of vw_classified.data), byte-identical to what
 * vw_classify_volume gives for those slices.  Any ranges in any order
 * work; each call windows two neighbouring slices per slab of work beyond
 * its own, so ranges of 8 slices or more are efficient.  Uses the
 * context's threads.  nrm (NULL: none) receives the normal codes of the
 * camera mode (vw_classified.normal's layout; 0 where transparent). */
int vw__slicer_slices(vw__slicer *s, size_t k0, size_t k1, uint8_t *out, uint16_t *nrm);
void vw__slicer_free(vw__slicer *s);

#endif
