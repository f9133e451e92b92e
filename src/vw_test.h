/* vw_test.h - the library's test hooks: internals the tests (and the
 * validation tool scripts/swcheck.c) check directly, kept out of the
 * public header so that programs do not come to depend on them.  Defined
 * in the library; needs only voxwarp.h. */
#ifndef VW_TEST_H
#define VW_TEST_H

#include "voxwarp.h"

/* The shear-warp factorization of an object-to-image matrix M
 * (Lacroute and Levoy 1994, section 3).  With the principal axis c (the
 * voxel index axis most parallel to the viewing direction) and the
 * permutation i' = axis perm[0], j' = perm[1], k' = perm[2] = c, voxel
 * (i', j') of slice k' lands on the intermediate image at
 *     u = ssi * (i' + si * k' + ti),   v = ss * (j' + sj * k' + tj)
 * (every offset >= 0; ssi columns and ss rows per voxel, see
 * vw_shearwarp_set_supersample), and the image position of the voxel is
 *     x = warp[0] . (u, v, 1),  y = warp[1] . (u, v, 1),
 *     z = depth . (u, v, k', 1).
 * Slices are composited front to back from k' = kfirst in steps kstep. */
typedef struct vw_factor {
    int axis;               /* principal axis c: 0 = i, 1 = j, 2 = k */
    int perm[3];            /* i', j', k' = c (i' finer, j' coarser spacing) */
    size_t ni, nj, nk;      /* volume size along i', j', k' */
    double si, sj, ti, tj;  /* shear and translation; |si|, |sj| <= 1 */
    int width, height;      /* intermediate image size in pixels */
    double warp[2][3];      /* intermediate (u, v, 1) -> image (x, y) */
    double depth[4];        /* (u, v, k', 1) -> image z (toward viewer) */
    long kfirst, kstep;     /* front-to-back slice order: kstep = +-1 */
    double sample_length;   /* physical distance between slices along a ray */
    int ss;                 /* intermediate rows per voxel row (>= 1) */
    int ssi;                /* intermediate columns per voxel column (>= 1) */
} vw_factor;

/* Fills *f from M (see vw_view_matrix) for a volume of size dim, spacing
 * `spacing`, with the automatic supersampling.  VW_ERR_ARG if M is
 * singular. */
int vw_factor_view(vw_ctx *ctx, vw_factor *f, const double M[3][4], const size_t dim[3],
                   const double spacing[3]);

/* Decodes the encoding of `axis` back into a dense classified volume
 * (caller-provided, same size and color as the source): non-transparent
 * voxels as stored, transparent ones all zero.  For tests. */
int vw_rle_decode(const vw_rle *rle, int axis, vw_classified *out);

/* How many denser encodings (intermediate slices, one per principal axis
 * and count) the renderers of rle have built so far: each is built once
 * and shared. */
int vw_rle_slice_builds(const vw_rle *rle);

#endif /* VW_TEST_H */
