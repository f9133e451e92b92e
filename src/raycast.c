/* raycast.c - the reference ray caster (Levoy 1988, section 2).
 *
 * It favours clarity over speed: it is the standard the shear-warp renderer
 * is checked against.  The convention it implements (per-voxel opacity
 * correction and premultiplication, then trilinear interpolation, then
 * equation 1) is written out in voxwarp.h next to vw_raycast; its tables
 * come from render_common.c, as the shear-warp renderer's do.
 *
 * Geometry: the inverse of the view's object-to-image matrix M takes an
 * image point (x, y, z) back to voxel index space, so the ray through
 * pixel position (x, y) is p(z) = p0 + z * dz with p0 the voxel position
 * of (x, y, 0) and dz the voxel displacement per unit of image depth.
 * Samples sit at the image depths z = m * zstep (m integer, depth 0 = the
 * volume center), the same sample planes for every ray of a view, so that
 * neighbouring pixels never see a different sampling phase.  Rays are
 * traced front to back (decreasing z) so that early termination can stop
 * them; without it this is exactly the back-to-front sum of equation 1.
 *
 * A perspective view's rays leave the eye (vw__persp_ray): samples sit
 * step * L0 apart along each ray, on spheres about the eye, so that every
 * sample has the spacing the opacity correction assumes. */
#include "camera.h"

#include <math.h>
#include <string.h>

/* Rays may start or end this far (in voxels) outside the box of the voxel
 * centers, so that a sample plane through the first or last slice is not
 * lost to rounding of the inverse matrix; positions are clamped into the
 * box before interpolation. */
#define RC_EPS 1e-6

/* Sample indices m along a ray stay below this in magnitude: exactly
 * representable, and far inside int64 (the spacing and zoom bounds keep
 * them below ~1e13; the test keeps a non-finite depth from the
 * conversion). */
#define RC_M_MAX 0x1p53

/* A ray looks at the interrupt flag every this many samples: one ray of a
 * needle-like volume at a small step can take seconds. */
#define RC_POLL 65536

typedef struct rc_job {
    vw_ctx *ctx;
    const vw_classified *cv;
    vw_image *out;
    int nc;                   /* color channels: 1 or 3 */
    double lim[3];            /* dim - 1 per axis */
    size_t stride[3];         /* bytes between neighbours along each axis */
    double base[3];           /* voxel position of image point (0, 0, 0) */
    double dx[3], dy[3], dz[3]; /* voxel displacement per image unit */
    double zstep;             /* image depth between samples */
    int nray;                 /* N: N x N rays per pixel */
    double et;                /* early termination opacity */
    double bg[3];             /* background per output channel (0 for alpha) */
    int transparent;          /* a transparent background: + alpha channel */
    double alpha[256];        /* corrected opacity a' per 8-bit opacity */
    double cscale[256];       /* a' / 255: straight 8-bit color -> c' */
    const vw__lit *lit;       /* camera mode: this view's shading, else NULL */
    const vw__persp *persp;   /* perspective: the camera, else NULL */
    double plen;              /* perspective: physical distance between samples */
    int nclip;                /* clip planes (vw__clip_index), index space */
    double clip[VW_CLIP_MAX][4];
    vw__clip_cap cap[VW_CLIP_MAX]; /* their capping */
    int ncap;                 /* planes with a cap */
} rc_job;

/* Inverse of the 3x3 linear part of M (a scaled rotation, never singular
 * for a valid view). */
static void invert3(double out[3][3], const double M[3][4])
{
    double a = M[0][0], b = M[0][1], c = M[0][2];
    double d = M[1][0], e = M[1][1], f = M[1][2];
    double g = M[2][0], h = M[2][1], i = M[2][2];
    double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    out[0][0] = (e * i - f * h) / det;
    out[0][1] = (c * h - b * i) / det;
    out[0][2] = (b * f - c * e) / det;
    out[1][0] = (f * g - d * i) / det;
    out[1][1] = (a * i - c * g) / det;
    out[1][2] = (c * d - a * f) / det;
    out[2][0] = (d * h - e * g) / det;
    out[2][1] = (b * g - a * h) / det;
    out[2][2] = (a * e - b * d) / det;
}

/* Index of the lower corner of the interpolation cell along one axis, its
 * fractional weight, and the byte offset to the upper neighbour (0 for an
 * axis of one voxel). */
static size_t cell(double p, double lim, size_t stride, double *frac, size_t *step)
{
    if (lim <= 0) {
        *frac = 0;
        *step = 0;
        return 0;
    }
    if (!(p >= 0)) /* and NaN */
        p = 0;
    if (p > lim)
        p = lim;
    size_t i = (size_t)p;
    if ((double)i >= lim)
        i = (size_t)lim - 1;
    *frac = p - (double)i;
    *step = stride;
    return i;
}

/* The camera mode's shading factor of a voxel of normal code `code`
 * (index position p) for channel ch (vw__lit), applied before
 * interpolation as the shear-warp compositor applies it when it decodes
 * the voxel. */
static double lit_factor(const rc_job *j, uint16_t code, const size_t p[3], int ch)
{
    const vw__lit *L = j->lit;
    const float *F = L->tab + (size_t)L->stride * code + ch * L->chstep;
    if (!L->cue)
        return F[0];
    float d = (float)(L->d0 + L->dstep[0] * (double)p[0] + L->dstep[1] * (double)p[1] +
                      L->dstep[2] * (double)p[2]);
    return L->ka[ch] + F[0] / (L->k1 + L->k2 * d);
}

/* Trilinear interpolation (paper figure 2) of the opacity-corrected,
 * premultiplied (and in the camera mode shaded) values of the eight
 * voxels around p: color into c[0..nc), opacity returned. */
static double sample(const rc_job *j, const double p[3], double c[3])
{
    double f[3];
    size_t s[3], idx[3], off = 0;
    for (int a = 0; a < 3; a++) {
        idx[a] = cell(p[a], j->lim[a], j->stride[a], &f[a], &s[a]);
        off += idx[a] * j->stride[a];
    }
    const uint8_t *v0 = j->cv->data + off;
    int nc = j->nc;
    double acc = 0;
    c[0] = c[1] = c[2] = 0;
    for (int corner = 0; corner < 8; corner++) {
        double w = 1;
        const uint8_t *v = v0;
        for (int a = 0; a < 3; a++) {
            if (corner & (1 << a)) {
                w *= f[a];
                v += s[a];
            } else {
                w *= 1 - f[a];
            }
        }
        uint8_t a8 = v[nc];
        if (j->alpha[a8] == 0 || w == 0)
            continue;
        acc += w * j->alpha[a8];
        double cw = w * j->cscale[a8];
        if (j->lit) {
            size_t q[3], n = (size_t)(v - j->cv->data) / (size_t)(nc + 1);
            for (int a = 0; a < 3; a++)
                q[a] = idx[a] + ((corner >> a & 1) && s[a] != 0);
            uint16_t code = j->cv->normal[n];
            if (j->ncap > 0) /* capping: the plane's normal near it */
                code = vw__clip_cap_code(j->clip, j->cap, j->nclip, q, code);
            for (int ch = 0; ch < nc; ch++)
                c[ch] += cw * v[ch] * lit_factor(j, code, q, ch);
        } else {
            for (int ch = 0; ch < nc; ch++)
                c[ch] += cw * v[ch];
        }
    }
    return acc;
}

/* The orthographic ray through image point (x, y): samples p0 + (m zstep)
 * dz for m in [*ml, *mh], front to back by decreasing m. */
static void ray_ortho(const rc_job *j, double x, double y, double p0[3], double dz[3],
                      double *zstep, double *ml, double *mh)
{
    double zlo = -INFINITY, zhi = INFINITY;
    for (int a = 0; a < 3; a++) {
        dz[a] = j->dz[a];
        p0[a] = j->base[a] + x * j->dx[a] + y * j->dy[a];
        double lo = -RC_EPS, hi = j->lim[a] + RC_EPS;
        if (fabs(j->dz[a]) < 1e-12) {
            if (p0[a] < lo || p0[a] > hi)
                zhi = -INFINITY; /* parallel to this slab and outside it */
            continue;
        }
        double z1 = (lo - p0[a]) / j->dz[a], z2 = (hi - p0[a]) / j->dz[a];
        if (z1 > z2) {
            double t = z1;
            z1 = z2;
            z2 = t;
        }
        if (z1 > zlo)
            zlo = z1;
        if (z2 < zhi)
            zhi = z2;
    }
    *zstep = j->zstep;
    *mh = floor(zhi / j->zstep);
    *ml = ceil(zlo / j->zstep);
}

/* One ray through image point (x, y): the composited color over the
 * background, in 0..1, into out[0..nc) (a transparent background: C, and
 * A into out[nc]). */
static void cast(const rc_job *j, double x, double y, double out[4])
{
    double p0[3], dz[3], zstep, ml, mh;
    double C[3] = { 0, 0, 0 }, A = 0;
    int64_t dm = -1; /* the front sample is mh (orthographic) or ml (perspective) */
    if (j->persp) {
        memcpy(p0, j->persp->eye, sizeof p0);
        zstep = j->plen;
        dm = 1;
        if (!vw__persp_ray(j->persp, x, y, j->lim, RC_EPS, zstep, dz, &ml, &mh))
            ml = 1, mh = 0;
    } else {
        ray_ortho(j, x, y, p0, dz, &zstep, &ml, &mh);
    }
    if (j->nclip > 0 && ml <= mh) {
        /* the kept samples are one interval of the ray's sample index */
        double d[3] = { zstep * dz[0], zstep * dz[1], zstep * dz[2] };
        vw__clip_line(j->clip, j->nclip, p0, d, &ml, &mh);
    }
    if (ml <= mh && fabs(mh) < RC_M_MAX && fabs(ml) < RC_M_MAX) {
        int64_t n = (int64_t)mh - (int64_t)ml + 1, m0 = (int64_t)(dm < 0 ? mh : ml);
        for (int64_t s = 0; s < n; s++) {
            /* from the first sample on: after an interrupt, every ray still
             * to be cast (N x N per pixel) stops at once */
            if ((s & (RC_POLL - 1)) == 0 && vw_ctx_interrupted(j->ctx))
                break;
            int64_t m = m0 + s * dm;
            double z = (double)m * zstep, p[3], c[3];
            for (int a = 0; a < 3; a++)
                p[a] = p0[a] + z * dz[a];
            double alpha = sample(j, p, c);
            if (alpha <= 0)
                continue;
            /* equation 1, front to back: the same sum as back to front */
            double t = 1 - A;
            for (int ch = 0; ch < j->nc; ch++)
                C[ch] += t * c[ch];
            A += t * alpha;
            if (A >= j->et)
                break;
        }
    }
    for (int ch = 0; ch < j->nc; ch++)
        out[ch] = C[ch] + (1 - A) * j->bg[ch];
    out[j->nc] = A;
}

static uint8_t to8(double v)
{
    v = v * 255.0 + 0.5;
    if (v <= 0)
        return 0;
    if (v >= 255)
        return 255;
    return (uint8_t)v;
}

static void render_rows(void *arg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const rc_job *j = arg;
    int N = j->nray, nc = j->nc;
    double inv = 1.0 / ((double)N * N);
    const int och = nc + j->transparent;
    for (size_t row = begin; row < end; row++) {
        if (vw_ctx_interrupted(j->ctx))
            return;
        uint8_t *dst = (uint8_t *)j->out->data + row * j->out->stride;
        for (int u = 0; u < j->out->width; u++) {
            double sum[4] = { 0, 0, 0, 0 }, c[4];
            for (int sy = 0; sy < N; sy++)
                for (int sx = 0; sx < N; sx++) {
                    cast(j, u + (sx + 0.5) / N, (double)row + (sy + 0.5) / N, c);
                    for (int ch = 0; ch < och; ch++)
                        sum[ch] += c[ch];
                }
            uint8_t *o = dst + (size_t)u * och;
            if (!j->transparent) {
                for (int ch = 0; ch < nc; ch++)
                    o[ch] = to8(sum[ch] * inv);
                continue;
            }
            /* straight alpha: the mean premultiplied color over the mean
             * opacity (the opacity the background compositing uses) */
            double A = sum[nc] * inv;
            o[nc] = to8(A);
            for (int ch = 0; ch < nc; ch++)
                o[ch] = o[nc] > 0 ? to8(sum[ch] * inv / A) : 0; /* alpha 0: color 0 */
        }
    }
}

static int check_args(vw_ctx *ctx, const vw_image *out, const vw_classified *cv,
                      const vw_view *view, const vw_render_opts *o)
{
    if (!out || !cv || !view || !cv->data || !out->data)
        return vw__err(ctx, VW_ERR_ARG, "ray casting: missing image, volume or view");
    int och = cv->color + (o->alpha != 0); /* a transparent background: + alpha */
    if (out->width != view->width || out->height != view->height || out->depth != 8 ||
        out->channels != och || out->stride < (size_t)out->width * out->channels)
        return vw__err(ctx, VW_ERR_ARG,
                       "ray casting: the image must be %dx%d with %d channel(s) of 8 bits, "
                       "not %dx%d with %d of %d bits", view->width, view->height, och,
                       out->width, out->height, out->channels, out->depth);
    if (!(o->step >= 1e-3 && o->step <= 1e3))
        return vw__err(ctx, VW_ERR_ARG, "ray casting: step %g: must be in 0.001..1000", o->step);
    if (o->rays_per_pixel < 1 || o->rays_per_pixel > 16)
        return vw__err(ctx, VW_ERR_ARG, "ray casting: %d rays per pixel: must be 1..16",
                       o->rays_per_pixel);
    return vw__render_opts_check(ctx, "ray casting", o);
}

int vw_raycast(vw_ctx *ctx, vw_image *out, const vw_classified *cv, const vw_view *view,
               const vw_render_opts *opts)
{
    vw_render_opts defaults;
    if (!opts) {
        vw_render_opts_init(&defaults);
        opts = &defaults;
    }
    int st = check_args(ctx, out, cv, view, opts);
    if (st != VW_OK)
        return st;
    double M[3][4], Ai[3][3];
    st = vw_view_matrix(ctx, M, view, cv->dim, cv->spacing);
    if (st != VW_OK)
        return vw__err_prefix(ctx, "ray casting");
    vw__persp persp;
    if (view->fov > 0 && vw__persp_init(ctx, &persp, view, cv->dim, cv->spacing) != VW_OK)
        return vw__err_prefix(ctx, "ray casting");

    rc_job j;
    memset(&j, 0, sizeof j);
    j.ctx = ctx;
    j.cv = cv;
    j.out = out;
    j.nc = cv->color;
    j.nray = opts->rays_per_pixel;
    j.et = opts->early_termination;
    invert3(Ai, M);
    st = vw__clip_index(ctx, "ray casting", opts, M, cv->dim, cv->spacing, cv->normal != NULL,
                        j.clip, j.cap, &j.nclip);
    if (st != VW_OK)
        return st;
    for (int c = 0; c < j.nclip; c++)
        j.ncap += j.cap[c].code != 0;
    size_t vb = (size_t)cv->color + 1;
    j.stride[0] = vb;
    j.stride[1] = vb * cv->dim[0];
    j.stride[2] = vb * cv->dim[0] * cv->dim[1];
    for (int a = 0; a < 3; a++) {
        j.lim[a] = (double)(cv->dim[a] - 1);
        j.dx[a] = Ai[a][0];
        j.dy[a] = Ai[a][1];
        j.dz[a] = Ai[a][2];
        j.base[a] = -(Ai[a][0] * M[0][3] + Ai[a][1] * M[1][3] + Ai[a][2] * M[2][3]);
    }
    /* The sample spacing L = step * L0 (physical); image units are pixels,
     * scale pixels per physical unit. */
    j.zstep = opts->step * vw__spacing_min(cv->spacing) *
              vw_view_scale(view, cv->dim, cv->spacing);
    if (view->fov > 0) {
        j.persp = &persp;
        j.plen = opts->step * vw__spacing_min(cv->spacing);
    }

    /* Per-voxel opacity correction for L / L0 = step, once per render. */
    vw__opacity_correct(j.alpha, j.cscale, opts->step,
                        vw__opacity_threshold(opts->min_opacity));
    j.transparent = opts->alpha != 0;
    if (j.transparent) {
        /* transparent: nothing composited, C and A kept apart */
    } else if (j.nc == 1) {
        j.bg[0] = (opts->background[0] + opts->background[1] + opts->background[2]) / 3.0;
    } else {
        for (int c = 0; c < 3; c++)
            j.bg[c] = opts->background[c];
    }

    int nt = vw__threads(ctx, opts->threads);
    vw__lit lit;
    vw__lit_buf lb = { NULL, NULL };
    if (cv->normal) {
        if ((st = vw__lit_view(ctx, &lb, "ray casting", &lit, &opts->lighting, M, cv->dim,
                               cv->spacing, cv->color, nt)) != VW_OK)
            return st;
        j.lit = &lit;
    }
    st = vw__parallel_for(ctx, nt, (size_t)out->height, 1, render_rows, &j);
    vw__lit_buf_free(ctx, &lb);
    if (st != VW_OK)
        return st;
    if (vw_ctx_interrupted(ctx))
        return vw__err(ctx, VW_ERR_INTERRUPTED, "ray casting: interrupted");
    return VW_OK;
}
