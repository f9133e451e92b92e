/* persp.h - the perspective shear-warp renderer (Lacroute 1994's
 * perspective factorization, as built by Schulze et al. 2001), private to
 * the library: factor_persp.c, composite_persp.c, warp_persp.c and
 * shearwarp_persp.c, entered from vw_shearwarp_render. */
#ifndef VW_PERSP_H
#define VW_PERSP_H

#include "shearwarp.h"

/* Opacity-correction tables per view: rays leave the eye at different
 * angles to the slices, so the distance between slices along a ray
 * varies; voxels are corrected with the table of the nearest of this many
 * ratios L / L0, one per block of voxels along a line (composite_persp.c's
 * TBLOCK).  In a 60-degree view the ratio changes by about a table step
 * from one block to the next, so both roundings are about half a step:
 * a few per cent of the exponent at the corners of the widest views, and
 * images within 2 of 255 (on about 1% of the pixels) of twice as many
 * tables and half as long blocks, which cost 7-10% more instructions. */
#define VW__PERSP_TABLES 32

/* The factorization of a perspective view.  With the principal axis c
 * (among the axes the eye lies outside the slab of, the one most along
 * the line from the eye to the volume center) and i' = perm[0], j' =
 * perm[1], k' = perm[2] = c, voxel (i', j') of slice k' lands on the
 * intermediate image at
 *     u = s_k i' + ou_k,  v = s_k j' + ov_k,
 *     s_k = (kr - ek) / (k' - ek),  ou_k = ei (1 - s_k) - umin,
 *     ov_k = ej (1 - s_k) - vmin,
 * the central projection from the eye (ei, ej, ek) onto the reference
 * plane k' = kr (scale 1 there): every ray from the eye is one
 * intermediate pixel.  The reference plane is the volume's middle slice,
 * moved toward the eye if needed so that no slice is scaled by more than
 * 2.  The image position of intermediate point (u, v) is the homography
 * (x w, y w, w) = H (u, v, 1). */
typedef struct vw__pfactor {
    int axis, perm[3];
    size_t ni, nj, nk;
    double eye[3];        /* ei, ej, ek (permuted voxel index space) */
    double kr;            /* the reference plane */
    double umin, vmin;
    int width, height;    /* intermediate image size */
    double H[3][3];       /* intermediate (u, v, 1) -> image (x w, y w, w) */
    long kfirst, kstep;   /* front-to-back slice order */
    /* opacity correction: the squared ratio q = (L / L0)^2 of the ray
     * through voxel (i', j', k') is (sp_k / L0)^2 (1 + ((i' - ei)^2 sp_i^2
     * + (j' - ej)^2 sp_j^2) / ((k' - ek) sp_k)^2), in [qmin, qmax]; table
     * t holds ratio sqrt(qmin + (t + 0.5) dq) */
    double sp[3];         /* spacing along i', j', k' */
    double l0;
    double qmin, dq, qinv; /* qinv = 1 / dq (0 if dq is) */
} vw__pfactor;

/* Factors the perspective camera (P, eye) of vw_view_perspective.
 * VW_ERR_ARG "eye inside the volume" when the eye is within half a voxel
 * of the box of voxel centers along every axis; VW_ERR_LIMIT for an
 * intermediate image beyond VW__SIDE_MAX. */
int vw__factor_persp(vw_ctx *ctx, vw__pfactor *f, const double P[3][4], const double eye[3],
                     const size_t dim[3], const double spacing[3]);
/* floor and ceil of x (|x| < 2^62) without libm's calls, which the
 * compiler does not inline without SSE4.1: the compositor and the warp
 * take several per pixel. */
static inline double vw__floor(double x)
{
    double t = (double)(int64_t)x;
    /* t - (t > x), no branch: one that goes either way (a sample's
     * sign) was mispredicted half the time */
    return t - (double)(t > x);
}
static inline double vw__ceil(double x)
{
    double t = (double)(int64_t)x;
    return t + (double)(t < x);
}

/* q along voxel row j' of slice k': q = qb + qc (i' - ei)^2. */
static inline void vw__persp_line_q(const vw__pfactor *f, double j, double k, double *qb,
                                    double *qc)
{
    double b = (j - f->eye[1]) * f->sp[1], c = (k - f->eye[2]) * f->sp[2], s = f->sp[2] / f->l0;
    *qb = s * s * (1 + b * b / (c * c));
    *qc = s * s * f->sp[0] * f->sp[0] / (c * c);
}

/* The compositor: the intermediate image (nc floats per pixel,
 * premultiplied, `stride` floats per row) from all slices front to back,
 * resolved into fx (bounding box included). */
typedef struct vw__pcomposite_job {
    const vw__rle_axis *ax;
    const vw__pfactor *f;
    int nc, vb;
    /* VW__PERSP_TABLES opacity tables: table t at tab + 512 t, 256 alphas
     * then 256 color scales (alpha / 255) */
    const float *tab;
    /* the same for RGB voxels: per alpha (cscale, cscale, cscale, alpha),
     * table t at tab4 + 1024 t (16-byte aligned) */
    const float *tab4;
    /* and for gray voxels: per alpha (cscale, alpha), table t at tab2 +
     * 512 t */
    const float *tab2;
    const vw__lit *lit;          /* camera mode, else NULL */
    double cue_d0, cue_step[3];  /* lit with a depth cue, in i', j', k' */
    float early;
    float *img;
    size_t stride;
    vw__fiximg *fx;
    int32_t *row_lo, *row_hi;
    char *scratch;
    size_t scratch_bytes;
    int avx; /* set by vw__pcomposite: RGB spans with 256-bit vectors */
    vw_ctx *ctx;
} vw__pcomposite_job;
/* Scratch bytes per worker for scanlines of ni voxels and an intermediate
 * image w pixels wide. */
size_t vw__pcomposite_scratch(size_t ni, int nc, size_t w);
int vw__pcomposite(vw__pcomposite_job *job, int threads);
/* the compositor's work item (a band of rows) built with AVX2
 * (composite_persp_avx2.c), NULL where it is not */
typedef void (*vw__pband_fn)(void *job, size_t begin, size_t end, int worker);
vw__pband_fn vw__pband_avx2(void);

/* The projective warp of fx into out (bilinear). */
int vw__warp_persp(vw_ctx *ctx, vw_image *out, vw__fiximg *fx, const vw__pfactor *f,
                   int threads);

/* y[n] = 1 - exp(r x[n]) for r x[n] <= 0 (below -700 as at -700), to
 * a few units in the last place of 1, so within a few 1e-16 of -expm1(r
 * x), far below the opacity tables' float steps: their 8192 entries per
 * frame by libm's expm1 cost about 3% of a small perspective frame, this
 * about a fifth of that. */
void vw__one_minus_exp(double *y, const double *x, double r, int n);

/* The renderer's perspective state (buffers kept from frame to frame). */
typedef struct vw__swp vw__swp;
/* Renders a perspective view (view->fov > 0) of rle into out; *state is
 * made on first use. */
int vw__shearwarp_persp(vw_ctx *ctx, vw__swp **state, const vw_rle *rle, vw_image *out,
                        const vw_view *view, const vw_render_opts *opts);
void vw__swp_free(vw_ctx *ctx, vw__swp *s);

#endif
