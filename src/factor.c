/* factor.c - the shear-warp factorization of the object-to-image matrix
 * (Lacroute and Levoy, SIGGRAPH 1994, section 3, for the orthographic
 * case): M = warp * shear * permutation.
 *
 * The viewing direction in voxel index space is the d with M3 d = (0,0,1)
 * (M3 the linear part of M): the index-space vector along which image x
 * and y stay fixed.  The principal axis is the index axis with the largest
 * |d| component; after permuting it to k', rays advance (-si, -sj) voxels
 * per slice in (i', j'), so sliding slice k' by (si k', sj k') makes every
 * ray perpendicular to the slices.  What remains of M is a 2-D affine map
 * of the sheared (intermediate) image. */
#include "shearwarp.h"

#include <math.h>
#include <string.h>

/* i' is the finer of the two slice axes and j' the coarser (equal
 * spacings keep the cyclic order (c + 1, c + 2)), so that a coarse axis is
 * always the rows of the intermediate image: the compositor can
 * supersample rows, not scanlines. */
void vw__axis_perm(int c, const double spacing[3], int perm[3])
{
    int a = (c + 1) % 3, b = (c + 2) % 3;
    if (spacing[a] > spacing[b]) {
        int t = a;
        a = b;
        b = t;
    }
    perm[0] = a;
    perm[1] = b;
    perm[2] = c;
}

int vw__supersample_auto(const double spacing[3], int c, int which)
{
    int perm[3];
    vw__axis_perm(c, spacing, perm);
    double h = vw__spacing_min(spacing);
    double r = spacing[perm[which]] / h;
    if (!(r >= 1.5))
        return 1;
    return r >= VW_SUPERSAMPLE_MAX ? VW_SUPERSAMPLE_MAX : (int)floor(r + 0.5);
}

int vw__supersample_pick(int ss, const double spacing[3], int c, int which)
{
    if (ss > 0)
        return ss;
    int a = vw__supersample_auto(spacing, c, which), cap = ss < 0 ? -ss : VW_SUPERSAMPLE_MAX;
    return a < cap ? a : cap;
}

/* Pixels along one intermediate-image axis: n voxels, slice offsets up to
 * `shift`, ss pixels per voxel. */
static int extent(size_t n, double shift, int ss)
{
    return ss == 1 ? (int)n + (int)ceil(shift) + 1 : ss * (int)n + (int)ceil(ss * shift);
}

int vw_factor_view(vw_ctx *ctx, vw_factor *f, const double M[3][4], const size_t dim[3],
                   const double spacing[3])
{
    return vw__factor(ctx, f, M, dim, spacing, 0);
}

int vw__factor(vw_ctx *ctx, vw_factor *f, const double M[3][4], const size_t dim[3],
               const double spacing[3], int ss)
{
    memset(f, 0, sizeof *f);
    /* d = cross(row x, row y) is orthogonal to both image rows, so x and y
     * do not change along it (the third column of M3^-1, up to scale). */
    const double *rx = M[0], *ry = M[1];
    double d[3] = { rx[1] * ry[2] - rx[2] * ry[1], rx[2] * ry[0] - rx[0] * ry[2],
                    rx[0] * ry[1] - rx[1] * ry[0] };
    double dmax = 0;
    int c = 2;
    for (int a = 2; a >= 0; a--)
        if (fabs(d[a]) > dmax) {
            dmax = fabs(d[a]);
            c = a;
        }
    if (!(dmax > 0) || !isfinite(dmax))
        return vw__err(ctx, VW_ERR_ARG, "factoring the view: the view matrix is singular or "
                       "not finite (its image rows have no common normal)");
    int perm[3];
    vw__axis_perm(c, spacing, perm);
    int pi = perm[0], pj = perm[1], pk = perm[2];
    f->axis = c;
    f->perm[0] = pi;
    f->perm[1] = pj;
    f->perm[2] = pk;
    f->ni = dim[pi];
    f->nj = dim[pj];
    f->nk = dim[pk];
    if (ss < -VW_SUPERSAMPLE_MAX || ss > VW_SUPERSAMPLE_MAX)
        return vw__err(ctx, VW_ERR_ARG, "factoring the view: supersampling %d: must be -%d "
                       "(automatic, capped) .. %d", ss, VW_SUPERSAMPLE_MAX, VW_SUPERSAMPLE_MAX);
    f->ssi = vw__supersample_pick(ss, spacing, c, 0);
    f->ss = vw__supersample_pick(ss, spacing, c, 1);
    f->si = -d[pi] / d[pk];
    f->sj = -d[pj] / d[pk];
    double kmax = (double)(f->nk - 1);
    f->ti = f->si < 0 ? -f->si * kmax : 0.0;
    f->tj = f->sj < 0 ? -f->sj * kmax : 0.0;
    /* pixel u of the image holds slice offsets in [0, |si| kmax]: the last
     * voxel lands at most at ni - 1 + ceil(|si| kmax).  ss rows per voxel
     * row: voxel row j' of slice k' lands on row ss (j' + sj k' + tj), the
     * last at most at ss (nj - 1) + ceil(ss |sj| kmax); rows up to ss - 1
     * below it still read it (ss = 1: the unsupersampled size, one row to
     * spare).  The same for the columns with ssi. */
    if ((double)f->ssi * ((double)f->ni + kmax + 2) > VW__SIDE_MAX ||
        (double)f->ss * ((double)f->nj + kmax + 2) > VW__SIDE_MAX)
        return vw__err(ctx, VW_ERR_LIMIT, "factoring the view: the intermediate image of "
                       "%zux%zux%zu voxels (%dx%d per voxel) would be wider than %g pixels",
                       f->ni, f->nj, f->nk, f->ssi, f->ss, VW__SIDE_MAX);
    f->width = extent(f->ni, fabs(f->si) * kmax, f->ssi);
    f->height = extent(f->nj, fabs(f->sj) * kmax, f->ss);

    /* Substitute i' = u / ssi - si k' - ti, j' = v / ss - sj k' - tj into
     * M. */
    for (int r = 0; r < 2; r++) {
        f->warp[r][0] = M[r][pi] / f->ssi;
        f->warp[r][1] = M[r][pj] / f->ss;
        f->warp[r][2] = M[r][3] - M[r][pi] * f->ti - M[r][pj] * f->tj;
    }
    f->depth[0] = M[2][pi] / f->ssi;
    f->depth[1] = M[2][pj] / f->ss;
    f->depth[2] = M[2][pk] - M[2][pi] * f->si - M[2][pj] * f->sj;
    f->depth[3] = M[2][3] - M[2][pi] * f->ti - M[2][pj] * f->tj;
    /* z grows toward the viewer: if it grows with k', the last slice is the
     * front one. */
    if (f->depth[2] > 0) {
        f->kfirst = (long)f->nk - 1;
        f->kstep = -1;
    } else {
        f->kfirst = 0;
        f->kstep = 1;
    }
    double li = f->si * spacing[pi], lj = f->sj * spacing[pj], lk = spacing[pk];
    f->sample_length = sqrt(li * li + lj * lj + lk * lk);
    return VW_OK;
}
