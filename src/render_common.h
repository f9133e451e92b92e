/* render_common.h - the rendering convention the shear-warp renderer and
 * the ray caster share, private to the library: the reference sample
 * spacing L0, the opacity threshold, the opacity-correction and
 * premultiplication tables, and the validation of vw_render_opts.  Both
 * renderers ask here, so that their images agree by construction. */
#ifndef VW_RENDER_COMMON_H
#define VW_RENDER_COMMON_H

#include "vw_internal.h"

/* L0: the smallest of the three voxel spacings, the sample spacing the
 * classified opacities are defined for (and the ray caster's step 1). */
double vw__spacing_min(const double spacing[3]);

/* Checks spacing against the bounds both renderers accept
 * (VW_SPACING_MIN/MAX, VW_SPACING_RATIO_MAX in voxwarp.h); `status` is the
 * error to return (VW_ERR_FORMAT for a file's spacing, VW_ERR_ARG for a
 * caller's).  The message names the axis, the value and the bound
 * ("spacing 1e+300 along x: ..."), for the caller to prefix with the
 * file. */
int vw__spacing_check(vw_ctx *ctx, int status, const double spacing[3]);

/* The largest 8-bit opacity a with a / 255 <= min_opacity (-1 if none):
 * the one comparison both renderers and the encoder use for
 * "transparent". */
int vw__opacity_threshold(double min_opacity);

/* The per-view tables for samples `ratio` = L / L0 apart: for opacity byte
 * a, alpha[a] = 1 - (1 - a/255)^ratio and cscale[a] = alpha[a] / 255 (so a
 * straight color byte c premultiplies to c * cscale[a]); bytes <= min_byte
 * are 0.  vw__opacity_tables is the same, rounded once to float. */
void vw__opacity_correct(double alpha[256], double cscale[256], double ratio, int min_byte);
void vw__opacity_tables(float alpha[256], float cscale[256], double ratio, int min_byte);

/* Checks the options both renderers read (early termination, minimum
 * opacity, background); errors name `who` ("shear-warp: early termination
 * 2: must be in (0, 1]"). */
int vw__render_opts_check(vw_ctx *ctx, const char *who, const vw_render_opts *o);

/* The clip planes of o (checked: VW_ERR_ARG naming `who` for a bad count,
 * a zero or non-finite normal or offset, or an unknown frame) as functions
 * of the voxel index position p for the view of matrix M (vw_view_matrix)
 * of a volume of size dim and spacing sp: the kept points have
 * h[n][0] p0 + h[n][1] p1 + h[n][2] p2 + h[n][3] <= 0.  *n gets the count. */
/* cap[n]: a capping plane's normal code (0: not capped) and w, the half
 * width of its band of capped voxels (|h . (p, 1)| <= w); lit: the input
 * has normals (else a capping plane is VW_ERR_UNSUPPORTED). */
typedef struct vw__clip_cap {
    uint16_t code;
    double w;
} vw__clip_cap;
int vw__clip_index(vw_ctx *ctx, const char *who, const vw_render_opts *o,
                   const double M[3][4], const size_t dim[3], const double sp[3], int lit,
                   double h[VW_CLIP_MAX][4], vw__clip_cap cap[VW_CLIP_MAX], int *n);
/* The normal code of the voxel at index position p: the first capping
 * plane's whose band holds p, else `code`. */
uint16_t vw__clip_cap_code(const double h[][4], const vw__clip_cap *cap, int n,
                           const size_t p[3], uint16_t code);
/* The integers u in [*lo, *hi) with |a u + b| <= w, narrowing *lo, *hi. */
void vw__clip_band(double a, double b, double w, int32_t *lo, int32_t *hi);
/* Narrows the samples [*ml, *mh] (integers m, as doubles) of the line
 * p(m) = p0 + m d (index positions) to those the n planes h keep (an
 * interval: the line crosses each plane at most once); empty: *ml > *mh. */
void vw__clip_line(const double h[][4], int n, const double p0[3], const double d[3],
                   double *ml, double *mh);
/* The integers u in [*lo, *hi) with a u + b <= 0, narrowing *lo, *hi
 * (inline: capping asks once per decoded run a capping plane's band
 * reaches; the compositor's rows use composite.c's clip_span_cov, which
 * also gives the edge pixels' coverage). */
static inline void vw__clip_span(double a, double b, int32_t *lo, int32_t *hi)
{
    if (a > 0) {
        double u = __builtin_floor(-b / a) + 1;
        if (u < *hi)
            *hi = u < *lo ? *lo : (int32_t)u;
    } else if (a < 0) {
        double u = __builtin_ceil(-b / a);
        if (u > *lo)
            *lo = u > *hi ? *hi : (int32_t)u;
    } else if (b > 0) {
        *lo = *hi;
    }
}

/* The depth d of equation 2 as a linear function of the voxel index
 * position: distance from the picture plane perpendicular to the unit
 * viewer direction v, 0 at the nearest corner of the box of voxel
 * centers, 1 at the farthest: d = d0 + sum dstep[a] index[a]. */
void vw__depth_plane(const double v[3], const size_t dim[3], const double sp[3], double *d0,
                     double dstep[3]);

/* ---- the camera mode's per-view shading (vw_lighting) ----
 * A voxel of straight color c (0..255 bytes) and normal code q is shaded
 * to c * F_ch(q, d): with a constant depth cue (k2 = 0),
 * F = tab[q] = k_a + T(q) / k1; else F = k_a + tab[q] / (k1 + k2 d),
 * tab[q] = T(q), d the voxel's depth along this view.  T(q) is the sum
 * over the lights of equation 2's diffuse and specular terms for the
 * direction of code q (code 0: T = 0).  Both renderers use this table
 * (in floats), so they shade every voxel the same way: channel c of code
 * q is tab[q * stride + c * chstep]. */
#define VW__NCODES 65536
typedef struct vw__lit {
    int on;           /* the input has normals: shade per view */
    int stride;       /* floats per code: 4 for colored RGB (r, g, b, 0), else 1 */
    int chstep;       /* floats from a code's channel c to c + 1: 1, or 0 where one
                       * factor serves r, g and b (gray, or RGB under lights and
                       * coefficients without hue: a quarter of the table, which
                       * stays in cache, and a third of its build) */
    int cue;          /* k2 > 0: per-voxel depth cue */
    float *tab;       /* VW__NCODES * stride floats (the caller's buffer) */
    float ka[4], k1, k2;
    double d0, dstep[3]; /* this view's depth plane (vw__depth_plane) */
} vw__lit;
/* What the table build keeps from frame to frame (the caller's, zeroed
 * before first use, about 800 KB): the unit direction of every code
 * (x[], y[], z[]; decoding them costs twice the rest of the table) and
 * (N.H)^n for N.H = t / VW__SPEC_TAB (4097 pow() per frame would cost
 * more than the table), refilled when the exponent changes. */
#define VW__SPEC_TAB 4096
typedef struct vw__lit_cache {
    int have_dirs, valid;
    double shininess;
    float t[VW__SPEC_TAB + 1];
    float d[3 * VW__NCODES];
} vw__lit_cache;
/* Fills L (and its table, tab: VW__NCODES * (nch == 3 ? 4 : 1) floats)
 * for the view of matrix M over a volume of dim and spacing, with `nch`
 * 1 (gray: luminance of the light colors, mean coefficients) or 3.
 * Threads over the codes. */
int vw__lit_build(vw_ctx *ctx, vw__lit *L, float *tab, vw__lit_cache *cache,
                  const vw_lighting *lg, const double M[3][4], const size_t dim[3],
                  const double sp[3], int nch, int threads);

/* A renderer's table and cache for vw__lit_build, kept from frame to
 * frame (zeroed before first use, allocated by the first vw__lit_view). */
typedef struct vw__lit_buf {
    float *tab;
    vw__lit_cache *cache;
} vw__lit_buf;
/* vw__lit_build into b's buffers, allocating them on first use; errors
 * are prefixed with `who` ("shear-warp"). */
int vw__lit_view(vw_ctx *ctx, vw__lit_buf *b, const char *who, vw__lit *L,
                 const vw_lighting *lg, const double M[3][4], const size_t dim[3],
                 const double sp[3], int nch, int threads);
void vw__lit_buf_free(vw_ctx *ctx, vw__lit_buf *b);

#endif
