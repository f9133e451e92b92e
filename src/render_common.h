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

#endif
