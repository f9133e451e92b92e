/* factor_persp.c - the perspective shear-warp factorization (Lacroute
 * 1994, section 3.2 of his thesis; Schulze et al. 2001): each slice is
 * scaled and translated onto one reference plane by the central
 * projection from the eye, so that the rays from the eye become the
 * pixels of the intermediate image, and what is left of the camera is a
 * 2-D projective map (a homography) from that plane to the image. */
#include "persp.h"

#include <math.h>
#include <string.h>

/* The eye must lie this far (voxels) outside the principal axis's slab:
 * the nearest slice's scale grows as 1 / its distance from the eye. */
#define EYE_MARGIN 0.5

int vw__factor_persp(vw_ctx *ctx, vw__pfactor *f, const double P[3][4], const double eye[3],
                     const size_t dim[3], const double spacing[3])
{
    memset(f, 0, sizeof *f);
    /* The principal axis: a ray from the eye crosses every slice of an
     * axis whose slab the eye is outside of once, in the same order; of
     * those axes, the one most along the line to the center keeps the
     * rays' angle to the slices (and their spacing) the most even. */
    int c = -1;
    double best = -1;
    for (int a = 0; a < 3; a++) {
        if (!(eye[a] < -EYE_MARGIN || eye[a] > (double)dim[a] - 1 + EYE_MARGIN))
            continue;
        double d = fabs(0.5 * (double)(dim[a] - 1) - eye[a]) * spacing[a];
        if (d > best) {
            best = d;
            c = a;
        }
    }
    if (c < 0)
        return vw__err(ctx, VW_ERR_ARG, "perspective shear-warp: the eye is inside the volume "
                       "(or within half a voxel of it): zoom out");
    vw__axis_perm(c, spacing, f->perm);
    f->axis = c;
    f->ni = dim[f->perm[0]];
    f->nj = dim[f->perm[1]];
    f->nk = dim[f->perm[2]];
    for (int a = 0; a < 3; a++) {
        f->eye[a] = eye[f->perm[a]];
        f->sp[a] = spacing[f->perm[a]];
    }
    f->l0 = vw__spacing_min(spacing);
    const double ei = f->eye[0], ej = f->eye[1], ek = f->eye[2];
    double kmax = (double)(f->nk - 1);
    double kfront = ek < 0 ? 0 : kmax, kback = ek < 0 ? kmax : 0;
    f->kfirst = (long)kfront;
    f->kstep = ek < 0 ? 1 : -1;
    /* the reference plane: the middle slice (one intermediate pixel per
     * voxel there, as in the orthographic factorization), or nearer the
     * eye when the front slice would be scaled by more than 2 */
    double dfront = kfront - ek, dmid = 0.5 * kmax - ek;
    f->kr = fabs(dmid) > 2 * fabs(dfront) ? ek + 2 * dfront : 0.5 * kmax;
    double sf = (f->kr - ek) / dfront, sb = (f->kr - ek) / (kback - ek);
    /* the extent: u is linear in i' for a slice and in the scale for a
     * voxel column, so its extremes are at the front and back slices'
     * corners; one pixel of margin each side for the bilinear fade */
    double lo[2] = { INFINITY, INFINITY }, hi[2] = { -INFINITY, -INFINITY };
    const double e2[2] = { ei, ej }, n2[2] = { (double)(f->ni - 1), (double)(f->nj - 1) };
    for (int a = 0; a < 2; a++)
        for (int s = 0; s < 2; s++)
            for (int x = 0; x < 2; x++) {
                double sc = s ? sb : sf, u = e2[a] + (x * n2[a] - e2[a]) * sc;
                lo[a] = fmin(lo[a], u);
                hi[a] = fmax(hi[a], u);
            }
    if (!(hi[0] - lo[0] < VW__SIDE_MAX && hi[1] - lo[1] < VW__SIDE_MAX))
        return vw__err(ctx, VW_ERR_LIMIT, "perspective shear-warp: the intermediate image "
                       "would be wider than %g pixels", VW__SIDE_MAX);
    f->umin = floor(lo[0]) - 1;
    f->vmin = floor(lo[1]) - 1;
    f->width = (int)(ceil(hi[0]) - f->umin) + 2;
    f->height = (int)(ceil(hi[1]) - f->vmin) + 2;
    /* reference-plane point (u, v) is voxel position (u + umin, v + vmin,
     * kr) */
    const int pi = f->perm[0], pj = f->perm[1], pk = f->perm[2];
    for (int r = 0; r < 3; r++) {
        f->H[r][0] = P[r][pi];
        f->H[r][1] = P[r][pj];
        f->H[r][2] = P[r][pi] * f->umin + P[r][pj] * f->vmin + P[r][pk] * f->kr + P[r][3];
    }
    /* the range of the squared sample-spacing ratio over the box */
    double mn = 0, mx = 0;
    for (int a = 0; a < 2; a++) {
        double near = e2[a] < 0 ? -e2[a] : e2[a] > n2[a] ? e2[a] - n2[a] : 0;
        double far = fmax(fabs(e2[a]), fabs(n2[a] - e2[a]));
        mn += near * near * f->sp[a] * f->sp[a];
        mx += far * far * f->sp[a] * f->sp[a];
    }
    double s2 = f->sp[2] / f->l0, bk = (kback - ek) * f->sp[2], fk = dfront * f->sp[2];
    s2 *= s2;
    f->qmin = s2 * (1 + mn / (bk * bk));
    double qmax = s2 * (1 + mx / (fk * fk));
    f->dq = (qmax - f->qmin) / VW__PERSP_TABLES;
    f->qinv = f->dq > 0 ? 1 / f->dq : 0;
    return VW_OK;
}
