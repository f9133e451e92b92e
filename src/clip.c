/* clip.c - clip planes (vw_clip_plane) as the renderers use them: each
 * plane becomes an affine function of the voxel index position, so that
 * along a ray, or along one row of a shear-warp slice, the kept samples
 * form one interval found once per line instead of testing each sample. */
#include "render_common.h"

#include <math.h>

/* capping: the half width of the band of voxels that take a plane's normal,
 * in voxels (the smallest spacing) */
#define VW__CAP_VOXELS 3.0

int vw__clip_index(vw_ctx *ctx, const char *who, const vw_render_opts *o,
                   const double M[3][4], const size_t dim[3], const double sp[3], int lit,
                   double h[VW_CLIP_MAX][4], vw__clip_cap cap[VW_CLIP_MAX], int *n)
{
    *n = 0;
    if (o->nclip < 0 || o->nclip > VW_CLIP_MAX)
        return vw__err(ctx, VW_ERR_ARG, "%s: %d clip planes: must be 0..%d", who, o->nclip,
                       VW_CLIP_MAX);
    /* pixels per physical unit: M's columns are the scale times the spacing */
    double sc = sqrt(M[0][0] * M[0][0] + M[1][0] * M[1][0] + M[2][0] * M[2][0]) / sp[0];
    const double flip[3] = { 1, -1, 1 }; /* image y runs down, the camera's y up */
    for (int c = 0; c < o->nclip; c++) {
        const vw_clip_plane *pl = &o->clip[c];
        double nn = 0;
        for (int a = 0; a < 3; a++)
            nn += pl->normal[a] * pl->normal[a];
        if (!isfinite(nn) || !(nn > 0) || !isfinite(pl->offset))
            return vw__err(ctx, VW_ERR_ARG, "%s: clip plane %d: its normal must be finite and "
                           "not zero, its offset finite", who, c + 1);
        if (pl->frame != VW_CLIP_VOLUME && pl->frame != VW_CLIP_CAMERA)
            return vw__err(ctx, VW_ERR_ARG, "%s: clip plane %d: unknown frame %d", who, c + 1,
                           pl->frame);
        if (pl->cap != 0 && pl->cap != 1)
            return vw__err(ctx, VW_ERR_ARG, "%s: clip plane %d: cap %d: must be 0 or 1", who,
                           c + 1, pl->cap);
        if (pl->cap && !lit)
            return vw__err(ctx, VW_ERR_UNSUPPORTED, "%s: clip plane %d: capping needs camera "
                           "lighting (an input with normals): the baked mode's shading is "
                           "fixed when classifying", who, c + 1);
        double *g = h[c];
        g[3] = -pl->offset;
        for (int a = 0; a < 3; a++) {
            double w = 0;
            if (pl->frame == VW_CLIP_VOLUME)
                w = pl->normal[a] * sp[a];
            else
                for (int r = 0; r < 3; r++)
                    w += pl->normal[r] * flip[r] * M[r][a] / sc;
            g[a] = w;
            g[3] -= w * 0.5 * (double)(dim[a] - 1);
        }
        /* the plane's normal in the volume's physical axes (g's index
         * coefficients over the spacing), pointing out of the kept side:
         * the cut face's outward normal; |normal| min(spacing) is one
         * voxel's distance in g's units */
        double pn[3] = { g[0] / sp[0], g[1] / sp[1], g[2] / sp[2] };
        cap[c].code = pl->cap ? vw__normal_code((float)pn[0], (float)pn[1], (float)pn[2]) : 0;
        cap[c].w = VW__CAP_VOXELS * sqrt(pn[0] * pn[0] + pn[1] * pn[1] + pn[2] * pn[2]) *
                   vw__spacing_min(sp);
    }
    *n = o->nclip;
    return VW_OK;
}

void vw__clip_line(const double h[][4], int n, const double p0[3], const double d[3],
                   double *ml, double *mh)
{
    for (int c = 0; c < n && *ml <= *mh; c++) {
        /* g(m) = g0 + m g1 <= 0 */
        double g0 = h[c][3] + h[c][0] * p0[0] + h[c][1] * p0[1] + h[c][2] * p0[2];
        double g1 = h[c][0] * d[0] + h[c][1] * d[1] + h[c][2] * d[2];
        if (g1 > 0) {
            double m = floor(-g0 / g1);
            if (m < *mh)
                *mh = m;
        } else if (g1 < 0) {
            double m = ceil(-g0 / g1);
            if (m > *ml)
                *ml = m;
        } else if (g0 > 0) {
            *ml = 1, *mh = 0;
        }
    }
}

uint16_t vw__clip_cap_code(const double h[][4], const vw__clip_cap *cap, int n,
                           const size_t p[3], uint16_t code)
{
    for (int c = 0; c < n; c++)
        if (cap[c].code && fabs(h[c][0] * (double)p[0] + h[c][1] * (double)p[1] +
                                h[c][2] * (double)p[2] + h[c][3]) <= cap[c].w)
            return cap[c].code;
    return code;
}

void vw__clip_band(double a, double b, double w, int32_t *lo, int32_t *hi)
{
    vw__clip_span(a, b - w, lo, hi);
    vw__clip_span(-a, -b - w, lo, hi);
}
