/* render_common.c - the rendering convention both renderers share (see
 * render_common.h and vw_raycast in voxwarp.h). */
#include "render_common.h"

#include <math.h>
#include <string.h>

double vw__spacing_min(const double spacing[3])
{
    double l0 = spacing[0];
    for (int a = 1; a < 3; a++)
        if (spacing[a] < l0)
            l0 = spacing[a];
    return l0;
}

int vw__spacing_check(vw_ctx *ctx, int status, const double spacing[3])
{
    int lo = 0, hi = 0;
    for (int a = 0; a < 3; a++) {
        double s = spacing[a];
        if (!(s >= VW_SPACING_MIN && s <= VW_SPACING_MAX))
            return vw__err(ctx, status, "spacing %g along %c: must be in %g .. %g", s, "xyz"[a],
                           VW_SPACING_MIN, VW_SPACING_MAX);
        if (s < spacing[lo])
            lo = a;
        if (s > spacing[hi])
            hi = a;
    }
    if (spacing[hi] / spacing[lo] > VW_SPACING_RATIO_MAX)
        return vw__err(ctx, status, "spacing %g along %c is %g times the %g along %c: at most "
                       "%g times", spacing[hi], "xyz"[hi], spacing[hi] / spacing[lo],
                       spacing[lo], "xyz"[lo], VW_SPACING_RATIO_MAX);
    return VW_OK;
}

int vw__opacity_threshold(double min_opacity)
{
    int t = -1;
    for (int a = 0; a < 256; a++)
        if (a / 255.0 <= min_opacity)
            t = a;
    return t;
}

void vw__opacity_correct(double alpha[256], double cscale[256], double ratio, int min_byte)
{
    for (int a = 0; a < 256; a++) {
        alpha[a] = a <= min_byte ? 0.0 : 1.0 - pow(1.0 - a / 255.0, ratio);
        cscale[a] = alpha[a] / 255.0;
    }
}

void vw__opacity_tables(float alpha[256], float cscale[256], double ratio, int min_byte)
{
    double ad[256], cd[256];
    vw__opacity_correct(ad, cd, ratio, min_byte);
    for (int a = 0; a < 256; a++) {
        alpha[a] = (float)ad[a];
        cscale[a] = (float)cd[a];
    }
}

void vw_render_opts_init(vw_render_opts *opts)
{
    memset(opts, 0, sizeof *opts);
    opts->early_termination = 1.0;
    opts->min_opacity = 0.0;
    opts->step = 1.0;
    opts->rays_per_pixel = 1;
}

int vw__render_opts_check(vw_ctx *ctx, const char *who, const vw_render_opts *o)
{
    if (!(o->early_termination > 0 && o->early_termination <= 1))
        return vw__err(ctx, VW_ERR_ARG, "%s: early termination %g: must be in (0, 1]", who,
                       o->early_termination);
    if (!(o->min_opacity >= 0 && o->min_opacity < 1))
        return vw__err(ctx, VW_ERR_ARG, "%s: minimum opacity %g: must be in [0, 1)", who,
                       o->min_opacity);
    for (int c = 0; c < 3; c++)
        if (!(o->background[c] >= 0 && o->background[c] <= 1))
            return vw__err(ctx, VW_ERR_ARG, "%s: background %g: must be in 0..1", who,
                           o->background[c]);
    return VW_OK;
}
