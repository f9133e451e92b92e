/* project.c - the projection modes (MIP, MinIP, average) by shear-warp.
 *
 * The same factorization as the compositing renderer (vw__factor): slice
 * k' of the principal axis lands on the intermediate image translated by
 * (si k' + ti, sj k' + tj), so one set of bilinear weights serves a whole
 * slice row.  Instead of compositing, each intermediate pixel keeps the
 * maximum, the minimum or the sum and count of its samples; then a warp
 * resamples the value (weighted by coverage) into the image.
 *
 * Which samples: those inside the box of voxel centers of their slice
 * (0 <= i' <= ni - 1, 0 <= j' <= nj - 1), the ray caster's clipping, so
 * that a MinIP or a mean never mixes in the outside.  The warp is not
 * vw__warp: that one resamples composited colors in 15-bit fixed point;
 * a projection must interpolate the projected value before its colormap
 * (as the ray caster does per pixel) and keep the coverage, which a
 * transparent background will need as the alpha.
 *
 * Encodings: f1 quantized to 8 bits, one dense copy per principal axis in
 * that axis's slice order (i' fastest), and per scanline the span
 * [lo, hi) of voxels that can change the result: for MIP and average the
 * voxels above 0 (0 never raises a maximum and adds nothing to a sum; the
 * count of samples comes from the geometry alone), for MinIP those below
 * the largest code.  Background (air, the outside of a density map) is
 * most of a typical volume; its scanlines cost one comparison.
 *
 * 8 bits, not 16, by measurement (scripts/bench-modes.sh --banding): the
 * window is applied before the encoding, so a code step is one gray level
 * of the picture; the ray caster's MIP of 8-bit-quantized values against
 * its MIP of the float values, through a narrow window (60th..99.9th
 * percentile of ch2), is 66 dB (average: 87 dB), an error far below the
 * output's own rounding, and below shear-warp's difference from the ray
 * caster (32 and 55 dB there) by a wide margin.  16 bits would double the
 * encodings and the memory traffic for nothing visible. */
#include "render_common.h"

#include <math.h>
#include <string.h>

#include "vw_test.h"

#define CODE_MAX 255.0f

typedef struct pr_axis {
    size_t ni, nj, nk;
    uint8_t *v;         /* ni * nj * nk, scanline s = k' nj + j' */
    uint32_t *lo, *hi;   /* per scanline: the span that can matter */
} pr_axis;

struct vw_projector {
    vw_ctx *ctx;
    vw_project_mode mode;
    size_t dim[3];
    double spacing[3];
    pr_axis ax[3];
    const vw_projector *owner; /* shared encodings: the owner's ax */
    float *img;          /* intermediate: value, count per pixel */
    size_t img_cap;      /* floats */
};

const char *vw_project_mode_name(vw_project_mode mode)
{
    switch (mode) {
    case VW_PROJECT_MIP: return "mip";
    case VW_PROJECT_MINIP: return "minip";
    case VW_PROJECT_AVERAGE: return "average";
    }
    return NULL;
}

void vw_projector_free(vw_projector *p)
{
    if (!p)
        return;
    for (int a = 0; a < 3; a++) {
        vw__free(p->ctx, p->ax[a].v);
        vw__free(p->ctx, p->ax[a].lo);
        vw__free(p->ctx, p->ax[a].hi);
    }
    vw__free(p->ctx, p->img);
    vw__free(p->ctx, p);
}

static uint8_t code(float f)
{
    if (!(f > 0)) /* and NaN */
        return 0;
    if (f >= 1)
        return 255;
    return (uint8_t)(f * CODE_MAX + 0.5f);
}

typedef struct build_job {
    const float *src;
    size_t dim[3];
    pr_axis *ax;
    int perm[3];
    uint8_t neutral;
} build_job;

/* Slices [begin, end) of one axis's encoding. */
static void build_slices(void *arg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const build_job *b = arg;
    const pr_axis *ax = b->ax;
    size_t st[3] = { 1, b->dim[0], b->dim[0] * b->dim[1] };
    size_t si = st[b->perm[0]], sj = st[b->perm[1]], sk = st[b->perm[2]];
    for (size_t k = begin; k < end; k++)
        for (size_t j = 0; j < ax->nj; j++) {
            size_t s = k * ax->nj + j;
            uint8_t *row = ax->v + s * ax->ni;
            const float *in = b->src + k * sk + j * sj;
            uint32_t lo = (uint32_t)ax->ni, hi = 0;
            for (size_t i = 0; i < ax->ni; i++) {
                uint8_t c = code(in[i * si]);
                row[i] = c;
                if (c != b->neutral) {
                    if (lo > i)
                        lo = (uint32_t)i;
                    hi = (uint32_t)i + 1;
                }
            }
            ax->lo[s] = lo;
            ax->hi[s] = hi;
        }
}

int vw_projector_new_shared(vw_ctx *ctx, vw_projector **out, const vw_projector *src)
{
    *out = NULL;
    if (!src)
        return vw__err(ctx, VW_ERR_ARG, "projection: no projector to share");
    vw_projector *p = vw__calloc(ctx, 1, sizeof *p);
    if (!p)
        return vw__err_prefix(ctx, "projection");
    p->ctx = ctx;
    p->mode = src->mode;
    memcpy(p->dim, src->dim, sizeof p->dim);
    memcpy(p->spacing, src->spacing, sizeof p->spacing);
    p->owner = src->owner ? src->owner : src;
    *out = p;
    return VW_OK;
}

int vw_projector_new(vw_ctx *ctx, vw_projector **out, const vw_volume *f1,
                     vw_project_mode mode)
{
    *out = NULL;
    if (!f1 || !f1->data || f1->type != VW_F32)
        return vw__err(ctx, VW_ERR_ARG, "projection: the volume must be f32 (vw_prep's output)");
    if (!vw_project_mode_name(mode))
        return vw__err(ctx, VW_ERR_ARG, "projection: unknown mode %d", (int)mode);
    if (f1->dim[0] > UINT32_MAX)
        return vw__err(ctx, VW_ERR_LIMIT, "projection: %zu voxels per row: at most %u",
                       f1->dim[0], (unsigned)UINT32_MAX);
    if (vw__spacing_check(ctx, VW_ERR_ARG, f1->spacing) != VW_OK)
        return vw__err_prefix(ctx, "projection");
    vw_projector *p = vw__calloc(ctx, 1, sizeof *p);
    if (!p)
        return vw__err_prefix(ctx, "projection");
    p->ctx = ctx;
    p->mode = mode;
    memcpy(p->dim, f1->dim, sizeof p->dim);
    memcpy(p->spacing, f1->spacing, sizeof p->spacing);
    size_t nvox, nline;
    if (!vw__mul3(f1->dim[0], f1->dim[1], f1->dim[2], &nvox)) {
        vw_projector_free(p);
        return vw__err(ctx, VW_ERR_LIMIT, "projection: volume too large");
    }
    for (int c = 0; c < 3; c++) {
        build_job b;
        memset(&b, 0, sizeof b);
        b.src = f1->data;
        memcpy(b.dim, f1->dim, sizeof b.dim);
        vw__axis_perm(c, f1->spacing, b.perm);
        b.neutral = mode == VW_PROJECT_MINIP ? 255 : 0;
        pr_axis *ax = &p->ax[c];
        ax->ni = f1->dim[b.perm[0]];
        ax->nj = f1->dim[b.perm[1]];
        ax->nk = f1->dim[b.perm[2]];
        nline = ax->nj * ax->nk;
        ax->v = vw__calloc(ctx, nvox, sizeof *ax->v);
        ax->lo = ax->v ? vw__calloc(ctx, nline, sizeof *ax->lo) : NULL;
        ax->hi = ax->lo ? vw__calloc(ctx, nline, sizeof *ax->hi) : NULL;
        if (!ax->hi) {
            vw_projector_free(p);
            return vw__err_prefix(ctx, "projection: encoding");
        }
        b.ax = ax;
        int st = vw__parallel_for_int(ctx, 0, ax->nk, 1, build_slices, &b);
        if (st != VW_OK) {
            vw_projector_free(p);
            return vw__err_prefix(ctx, "projection: encoding");
        }
    }
    *out = p;
    return VW_OK;
}

/* ---- compositing: one intermediate row at a time, all slices ---- */

typedef struct comp_job {
    const vw_projector *p;
    const pr_axis *ax;
    const vw_factor *f;
    float *img; /* 2 floats per pixel: value, sample count */
    int W;
} comp_job;

/* A tolerance (in voxels) for the box test: a sample plane that falls on
 * the first or last voxel center is kept despite rounding. */
#define PR_EPS 1e-9

/* The interpolation cell of position p (clamped into [0, n - 1]) along
 * an axis of n voxels: the lower voxel (returned), the upper one and the
 * weight of the upper one. */
static size_t cell(double p, size_t n, size_t *upper, float *frac)
{
    double lim = (double)n - 1;
    p = p < 0 ? 0 : p > lim ? lim : p;
    size_t i = (size_t)p;
    if (i > n - 1)
        i = n - 1;
    *upper = i + 1 < n ? i + 1 : i;
    *frac = (float)(p - (double)i);
    return i;
}

/* Pixels [a, b] of an intermediate row from voxel rows r0, r1 (already
 * at pixel a's lower neighbour) with the same weights for all: the
 * compositing's inner loop, one per mode so that it stays branch-free. */
static void run(vw_project_mode mode, float *row, const uint8_t *r0, const uint8_t *r1, long a,
                long b, float fi, float fj, float sc)
{
    const float w0 = (1 - fi) * (1 - fj) * sc, w1 = fi * (1 - fj) * sc;
    const float w2 = (1 - fi) * fj * sc, w3 = fi * fj * sc;
    float *px = row + 2 * a;
    long n = b - a + 1;
#define PR_SAMPLE(i) (w0 * r0[i] + w1 * r0[(i) + 1] + w2 * r1[i] + w3 * r1[(i) + 1])
    if (mode == VW_PROJECT_MIP) {
        for (long i = 0; i < n; i++) {
            float s = PR_SAMPLE(i);
            px[2 * i] = s > px[2 * i] ? s : px[2 * i];
        }
    } else if (mode == VW_PROJECT_MINIP) {
        for (long i = 0; i < n; i++) {
            float s = PR_SAMPLE(i);
            px[2 * i] = s < px[2 * i] ? s : px[2 * i];
        }
    } else {
        for (long i = 0; i < n; i++)
            px[2 * i] += PR_SAMPLE(i);
    }
#undef PR_SAMPLE
}

static void comp_rows(void *arg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const comp_job *j = arg;
    const pr_axis *ax = j->ax;
    const vw_factor *f = j->f;
    const vw_project_mode mode = j->p->mode;
    const double ni1 = (double)ax->ni - 1, nj1 = (double)ax->nj - 1;
    const float sc = 1.0f / CODE_MAX;
    for (size_t v = begin; v < end; v++) {
        if (vw_ctx_interrupted(j->p->ctx))
            return;
        float *row = j->img + v * (size_t)j->W * 2;
        float init = mode == VW_PROJECT_MINIP ? 1.0f : 0.0f;
        for (int u = 0; u < j->W; u++) {
            row[2 * u] = init;
            row[2 * u + 1] = 0;
        }
        for (size_t k = 0; k < ax->nk; k++) {
            double jv = (double)v / f->ss - f->sj * (double)k - f->tj;
            if (jv < -PR_EPS || jv > nj1 + PR_EPS)
                continue;
            size_t j1;
            float fj;
            size_t j0 = cell(jv, ax->nj, &j1, &fj);
            double off = f->si * (double)k + f->ti; /* u = ssi (i' + off) */
            double ua = f->ssi * off, ub = f->ssi * (ni1 + off);
            long ulo = (long)ceil(ua - PR_EPS), uhi = (long)floor(ub + PR_EPS);
            if (ulo < 0)
                ulo = 0;
            if (uhi > j->W - 1)
                uhi = j->W - 1;
            if (ulo > uhi)
                continue;
            for (long u = ulo; u <= uhi; u++)
                row[2 * u + 1] += 1;
            /* the span of voxels that can matter, over both rows used */
            size_t s0 = k * ax->nj + j0, s1 = k * ax->nj + j1;
            uint32_t lo = ax->lo[s0], hi = ax->hi[s0];
            if (fj > 0) {
                if (ax->lo[s1] < lo)
                    lo = ax->lo[s1];
                if (ax->hi[s1] > hi)
                    hi = ax->hi[s1];
            }
            if (lo >= hi)
                continue;
            /* pixels whose cell touches [lo, hi): i' in (lo - 1, hi) */
            long a = (long)floor(f->ssi * ((double)lo - 1 + off)), b = (long)ceil(f->ssi * ((double)hi + off));
            if (a < ulo)
                a = ulo;
            if (b > uhi)
                b = uhi;
            const uint8_t *r0 = ax->v + s0 * ax->ni, *r1 = ax->v + s1 * ax->ni;
            long fa = b + 1, fb = b, d0 = 0;
            float fi = 0;
            if (f->ssi == 1) {
                /* one column per voxel: every pixel of the slice row has
                 * the same weights, i0 = u + d0; the interior [fa, fb]
                 * (both neighbours inside) runs without clamping */
                double ib = floor(-off);
                d0 = (long)ib;
                fi = (float)(-off - ib);
                fa = a > -d0 ? a : -d0;
                fb = b < (long)ax->ni - 2 - d0 ? b : (long)ax->ni - 2 - d0;
                if (fa <= fb)
                    run(mode, row, r0 + fa + d0, r1 + fa + d0, fa, fb, fi, fj, sc);
                else
                    fa = b + 1, fb = b;
            }
            for (long u = a; u <= b; u++) {
                if (u == fa) {
                    u = fb;
                    continue;
                }
                size_t i1;
                float fu;
                size_t i0 = cell((double)u / f->ssi - off, ax->ni, &i1, &fu);
                float w[4] = { (1 - fu) * (1 - fj) * sc, fu * (1 - fj) * sc, (1 - fu) * fj * sc,
                               fu * fj * sc };
                float s = w[0] * r0[i0] + w[1] * r0[i1] + w[2] * r1[i0] + w[3] * r1[i1];
                float *px = row + 2 * u;
                if (mode == VW_PROJECT_MIP)
                    px[0] = s > px[0] ? s : px[0];
                else if (mode == VW_PROJECT_MINIP)
                    px[0] = s < px[0] ? s : px[0];
                else
                    px[0] += s;
            }
        }
        for (int u = 0; u < j->W; u++) {
            float *px = row + 2 * u;
            if (px[1] <= 0)
                px[0] = 0;
            else if (mode == VW_PROJECT_AVERAGE)
                px[0] /= px[1];
        }
    }
}

/* ---- the warp: image pixel centers back to the intermediate image ---- */

typedef struct warp_job {
    const float *img;
    int W, H;
    int width;
    double inv[2][3]; /* image (x, y, 1) -> intermediate (u, v) */
    float *value, *coverage;
} warp_job;

static void warp_rows(void *arg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const warp_job *w = arg;
    for (size_t y = begin; y < end; y++)
        for (int x = 0; x < w->width; x++) {
            double X = x + 0.5, Y = (double)y + 0.5;
            double u = w->inv[0][0] * X + w->inv[0][1] * Y + w->inv[0][2];
            double v = w->inv[1][0] * X + w->inv[1][1] * Y + w->inv[1][2];
            double fu = floor(u), fv = floor(v);
            double tu = u - fu, tv = v - fv;
            double cov = 0, val = 0;
            if (fu > -2 && fu < w->W && fv > -2 && fv < w->H) {
                long u0 = (long)fu, v0 = (long)fv;
                for (int c = 0; c < 4; c++) {
                    long uu = u0 + (c & 1), vv = v0 + (c >> 1);
                    if (uu < 0 || uu >= w->W || vv < 0 || vv >= w->H)
                        continue;
                    const float *px = w->img + ((size_t)vv * (size_t)w->W + (size_t)uu) * 2;
                    if (px[1] <= 0)
                        continue;
                    double wt = ((c & 1) ? tu : 1 - tu) * ((c >> 1) ? tv : 1 - tv);
                    cov += wt;
                    val += wt * px[0];
                }
            }
            size_t i = y * (size_t)w->width + (size_t)x;
            w->value[i] = cov > 1e-12 ? (float)(val / cov) : 0.0f;
            if (w->coverage)
                w->coverage[i] = (float)(cov > 1 ? 1 : cov);
        }
}

int vw_projector_render(vw_projector *p, float *value, float *coverage, const vw_view *view,
                        int threads)
{
    vw_ctx *ctx = p->ctx;
    if (!value || !view)
        return vw__err(ctx, VW_ERR_ARG, "projection: missing image or view");
    if (view->fov != 0)
        return vw__err(ctx, VW_ERR_ARG, "projection: the shear-warp projector renders "
                       "orthographic views only (the ray caster renders perspective ones)");
    double M[3][4];
    if (vw_view_matrix(ctx, M, view, p->dim, p->spacing) != VW_OK)
        return vw__err_prefix(ctx, "projection");
    vw_factor f;
    if (vw__factor(ctx, &f, M, p->dim, p->spacing, 0) != VW_OK)
        return vw__err_prefix(ctx, "projection");
    size_t need;
    if (!vw__mul3((size_t)f.width, (size_t)f.height, 2, &need))
        return vw__err(ctx, VW_ERR_LIMIT, "projection: intermediate image too large");
    if (need > p->img_cap) {
        float *ni = vw__realloc(ctx, p->img, need * sizeof *ni);
        if (!ni)
            return vw__err_prefix(ctx, "projection: intermediate image");
        p->img = ni;
        p->img_cap = need;
    }
    int nt = vw__threads(ctx, threads);
    const pr_axis *axes = p->owner ? p->owner->ax : p->ax;
    comp_job cj = { p, &axes[f.axis], &f, p->img, f.width };
    int st = vw__parallel_for_int(ctx, nt, (size_t)f.height, 4, comp_rows, &cj);
    if (st != VW_OK)
        return vw__err_prefix(ctx, "projection");
    /* invert the 2x3 warp (u, v, 1) -> (x, y) */
    double a = f.warp[0][0], b = f.warp[0][1], c = f.warp[1][0], d = f.warp[1][1];
    double det = a * d - b * c;
    if (!(fabs(det) > 0))
        return vw__err(ctx, VW_ERR_ARG, "projection: the view's warp is singular");
    warp_job wj;
    wj.img = p->img;
    wj.W = f.width;
    wj.H = f.height;
    wj.width = view->width;
    wj.inv[0][0] = d / det;
    wj.inv[0][1] = -b / det;
    wj.inv[1][0] = -c / det;
    wj.inv[1][1] = a / det;
    wj.inv[0][2] = -(wj.inv[0][0] * f.warp[0][2] + wj.inv[0][1] * f.warp[1][2]);
    wj.inv[1][2] = -(wj.inv[1][0] * f.warp[0][2] + wj.inv[1][1] * f.warp[1][2]);
    wj.value = value;
    wj.coverage = coverage;
    st = vw__parallel_for_int(ctx, nt, (size_t)view->height, 8, warp_rows, &wj);
    if (st != VW_OK)
        return vw__err_prefix(ctx, "projection");
    return VW_OK;
}

vw_project_mode vw_projector_mode(const vw_projector *p) { return p->mode; }
