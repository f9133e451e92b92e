/* project_ray.c - the projection modes by ray casting: the reference the
 * shear-warp projector (project.c) is checked against.
 *
 * vw_raycast's geometry: the ray through an image point is clipped to the
 * box of the voxel centers and sampled on the image-depth planes
 * m * step * L0 * scale, trilinearly; here the samples of f1 are reduced
 * to their maximum, minimum or mean instead of composited.  A ray that
 * meets the box in at least one sample covers its pixel (coverage 1).
 * A perspective view's rays leave the eye and are sampled as vw_raycast
 * samples them (vw__persp_ray). */
#include "camera.h"

#include <math.h>
#include <string.h>

/* as raycast.c: rays may end this far outside the box (rounding of the
 * inverse), positions are clamped before interpolation */
#define PRR_EPS 1e-6
#define PRR_M_MAX 0x1p53

typedef struct prr_job {
    vw_ctx *ctx;
    const float *f;
    size_t dim[3];
    double lim[3];
    double base[3], dx[3], dy[3], dz[3];
    double zstep;
    const vw__persp *persp; /* perspective: the camera, else NULL */
    double plen;            /* perspective: physical distance between samples */
    vw_project_mode mode;
    int nray, width;
    float *value, *coverage;
} prr_job;

static double trilinear(const prr_job *j, const double p[3])
{
    size_t i[3], n[3];
    double t[3];
    for (int a = 0; a < 3; a++) {
        double q = p[a] < 0 ? 0 : p[a] > j->lim[a] ? j->lim[a] : p[a];
        i[a] = (size_t)q;
        if (i[a] + 1 >= j->dim[a])
            i[a] = j->dim[a] >= 2 ? j->dim[a] - 2 : 0;
        t[a] = j->dim[a] >= 2 ? q - (double)i[a] : 0;
        n[a] = j->dim[a] >= 2 ? 1 : 0;
    }
    size_t sy = j->dim[0], sz = j->dim[0] * j->dim[1];
    double acc = 0;
    for (int c = 0; c < 8; c++) {
        size_t x = i[0] + ((c & 1) ? n[0] : 0), y = i[1] + ((c & 2) ? n[1] : 0),
               z = i[2] + ((c & 4) ? n[2] : 0);
        double w = ((c & 1) ? t[0] : 1 - t[0]) * ((c & 2) ? t[1] : 1 - t[1]) *
                   ((c & 4) ? t[2] : 1 - t[2]);
        if (w == 0)
            continue;
        float v = j->f[x + y * sy + z * sz];
        acc += w * (v > 0 ? (v < 1 ? v : 1) : 0);
    }
    return acc;
}

/* The running maximum, minimum or sum r with sample s. */
static double reduce(const prr_job *j, double r, double s)
{
    if (j->mode == VW_PROJECT_MIP)
        return s > r ? s : r;
    if (j->mode == VW_PROJECT_MINIP)
        return s < r ? s : r;
    return r + s;
}

/* cast() for a perspective view: the samples of vw__persp_ray. */
static int cast_persp(const prr_job *j, double x, double y, double *val)
{
    double d[3], ml, mh;
    if (!vw__persp_ray(j->persp, x, y, j->lim, PRR_EPS, j->plen, d, &ml, &mh) ||
        fabs(mh) >= PRR_M_MAX)
        return 0;
    double r = j->mode == VW_PROJECT_MINIP ? 1 : 0;
    long long n = 0;
    for (long long m = (long long)ml; m <= (long long)mh; m++, n++) {
        double t = (double)m * j->plen, p[3];
        for (int a = 0; a < 3; a++)
            p[a] = j->persp->eye[a] + t * d[a];
        r = reduce(j, r, trilinear(j, p));
    }
    *val = j->mode == VW_PROJECT_AVERAGE ? r / (double)n : r;
    return 1;
}

/* One ray: the reduced value into *val, 1 if it met the box, else 0. */
static int cast(const prr_job *j, double x, double y, double *val)
{
    if (j->persp)
        return cast_persp(j, x, y, val);
    double p0[3], zlo = -INFINITY, zhi = INFINITY;
    for (int a = 0; a < 3; a++) {
        p0[a] = j->base[a] + x * j->dx[a] + y * j->dy[a];
        double lo = -PRR_EPS, hi = j->lim[a] + PRR_EPS;
        if (fabs(j->dz[a]) < 1e-12) {
            if (p0[a] < lo || p0[a] > hi)
                return 0;
            continue;
        }
        double z1 = (lo - p0[a]) / j->dz[a], z2 = (hi - p0[a]) / j->dz[a];
        zlo = fmax(zlo, fmin(z1, z2));
        zhi = fmin(zhi, fmax(z1, z2));
    }
    double mh = floor(zhi / j->zstep), ml = ceil(zlo / j->zstep);
    if (!(ml <= mh) || fabs(mh) >= PRR_M_MAX || fabs(ml) >= PRR_M_MAX)
        return 0;
    double r = j->mode == VW_PROJECT_MINIP ? 1 : 0;
    long long n = 0;
    for (long long m = (long long)mh; m >= (long long)ml; m--, n++) {
        double z = (double)m * j->zstep, p[3];
        for (int a = 0; a < 3; a++)
            p[a] = p0[a] + z * j->dz[a];
        r = reduce(j, r, trilinear(j, p));
    }
    *val = j->mode == VW_PROJECT_AVERAGE ? r / (double)n : r;
    return 1;
}

static void rows(void *arg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const prr_job *j = arg;
    int N = j->nray;
    for (size_t row = begin; row < end; row++) {
        if (vw_ctx_interrupted(j->ctx))
            return;
        for (int u = 0; u < j->width; u++) {
            double sum = 0, hits = 0, v;
            for (int sy = 0; sy < N; sy++)
                for (int sx = 0; sx < N; sx++)
                    if (cast(j, u + (sx + 0.5) / N, (double)row + (sy + 0.5) / N, &v)) {
                        sum += v;
                        hits += 1;
                    }
            size_t i = row * (size_t)j->width + (size_t)u;
            j->value[i] = hits > 0 ? (float)(sum / hits) : 0.0f;
            if (j->coverage)
                j->coverage[i] = (float)(hits / ((double)N * N));
        }
    }
}

int vw_project_raycast(vw_ctx *ctx, float *value, float *coverage, const vw_volume *f1,
                       vw_project_mode mode, const vw_view *view, double step,
                       int rays_per_pixel, int threads)
{
    if (!value || !view || !f1 || !f1->data || f1->type != VW_F32)
        return vw__err(ctx, VW_ERR_ARG, "projection ray casting: missing image or view, or "
                       "the volume is not f32 (vw_prep's output)");
    if (!vw_project_mode_name(mode))
        return vw__err(ctx, VW_ERR_ARG, "projection ray casting: unknown mode %d", (int)mode);
    if (!(step >= 1e-3 && step <= 1e3))
        return vw__err(ctx, VW_ERR_ARG, "projection ray casting: step %g: must be in "
                       "0.001..1000", step);
    if (rays_per_pixel < 1 || rays_per_pixel > 16)
        return vw__err(ctx, VW_ERR_ARG, "projection ray casting: %d rays per pixel: must be "
                       "1..16", rays_per_pixel);
    double M[3][4];
    if (vw_view_matrix(ctx, M, view, f1->dim, f1->spacing) != VW_OK)
        return vw__err_prefix(ctx, "projection ray casting");
    prr_job j;
    memset(&j, 0, sizeof j);
    j.ctx = ctx;
    j.f = f1->data;
    j.mode = mode;
    j.nray = rays_per_pixel;
    j.width = view->width;
    j.value = value;
    j.coverage = coverage;
    /* the inverse of M's linear part by cofactors (a scaled rotation) */
    double inv[3][3], det = 0;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
            inv[r][c] = M[r1][c1] * M[r2][c2] - M[r1][c2] * M[r2][c1];
        }
    for (int c = 0; c < 3; c++)
        det += M[0][c] * inv[c][0];
    for (int a = 0; a < 3; a++) {
        for (int c = 0; c < 3; c++)
            inv[a][c] /= det;
        j.dim[a] = f1->dim[a];
        j.lim[a] = (double)(f1->dim[a] - 1);
        j.dx[a] = inv[a][0];
        j.dy[a] = inv[a][1];
        j.dz[a] = inv[a][2];
        j.base[a] = -(inv[a][0] * M[0][3] + inv[a][1] * M[1][3] + inv[a][2] * M[2][3]);
    }
    j.zstep = step * vw__spacing_min(f1->spacing) * vw_view_scale(view, f1->dim, f1->spacing);
    vw__persp persp;
    if (view->fov > 0) {
        if (vw__persp_init(ctx, &persp, view, f1->dim, f1->spacing) != VW_OK)
            return vw__err_prefix(ctx, "projection ray casting");
        j.persp = &persp;
        j.plen = step * vw__spacing_min(f1->spacing);
    }
    int st = vw__parallel_for_int(ctx, vw__threads(ctx, threads), (size_t)view->height, 1,
                                  rows, &j);
    if (st != VW_OK)
        return vw__err_prefix(ctx, "projection ray casting");
    return VW_OK;
}
