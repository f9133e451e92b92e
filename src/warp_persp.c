/* warp_persp.c - the projective warp of a perspective view: each image
 * pixel center (x + 0.5, y + 0.5) is taken back through the inverse of
 * the factorization's homography to intermediate point (u, v) = (u' / w',
 * v' / w') and resampled bilinearly from the fixed-point intermediate
 * image (vw__fiximg, background composited, as the orthographic warp
 * reads it).  A pixel whose ray misses the written box, or meets the
 * reference plane behind the eye (w' <= 0), is the background.  A
 * transparent background (fx->alpha) resamples every lane, C and A, and
 * ends each pixel as every warp does, vw__fix_unpremultiply; its
 * background pixels are 0 (alpha 0). */
#include "camera.h"
#include "persp.h"

#include <math.h>
#include <string.h>

#define FIX_SCALE (255.0 * 128.0) /* vw__fiximg's samples: value * 255 * 128 */

typedef struct pwarp_job {
    vw_image *out;
    const vw__fiximg *fx;
    double inv[3][3]; /* image (x, y, 1) -> intermediate (u', v', w') */
    uint8_t bg8[4]; /* all 0 with a transparent background */
} pwarp_job;

static inline uint8_t to8(double s)
{
    int v = (int)(s / 128.0 + 0.5);
    return v < 0 ? 0 : v > 255 ? 255 : (uint8_t)v;
}

/* Narrows [*x0, *x1) to the x with a + b x >= 0 (strictly: > 0). */
static void half_line(double a, double b, int strict, double *x0, double *x1)
{
    if (b == 0) {
        if (strict ? !(a > 0) : !(a >= 0))
            *x1 = *x0;
        return;
    }
    double r = -a / b;
    if (b > 0)
        *x0 = fmax(*x0, r);
    else
        *x1 = fmin(*x1, r);
}

/* Pixels [x0, x1) of an output row of ncol channels: the background. */
static void fill_bg(uint8_t *row, long x0, long x1, int ncol, const uint8_t bg[4])
{
    if (x0 >= x1)
        return;
    int same = 1;
    for (int c = 1; c < ncol; c++)
        same &= bg[c] == bg[0];
    if (same) {
        memset(row + (size_t)x0 * ncol, bg[0], (size_t)(x1 - x0) * ncol);
        return;
    }
    for (long x = x0; x < x1; x++)
        memcpy(row + (size_t)x * ncol, bg, (size_t)ncol);
}

static void warp_rows(void *varg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const pwarp_job *j = varg;
    const vw__fiximg *fx = j->fx;
    const int L = fx->lanes, width = j->out->width;
    const int ncol = fx->alpha ? L : L == 4 ? 3 : 1; /* output channels */
    const double(*I)[3] = j->inv;
    for (size_t y = begin; y < end; y++) {
        uint8_t *row = (uint8_t *)j->out->data + y * j->out->stride;
        double yc = (double)y + 0.5;
        /* (u', v', w') = (a + b xc) per component, xc = x + 0.5: the pixels
         * whose footprint touches the written box, w' > 0, u in
         * [u0 - 1, u1), v in [v0 - 1, v1), are the x of one interval,
         * each bound a linear inequality in xc (times w' > 0) */
        double au = I[0][1] * yc + I[0][2], av = I[1][1] * yc + I[1][2],
               aw = I[2][1] * yc + I[2][2];
        double bu = I[0][0], bv = I[1][0], bw = I[2][0];
        double lo = 0, hi = width; /* in xc (all centers lie in [0, width)), then x */
        double ulo = fx->u0 - 1, uhi = fx->u1, vlo = fx->v0 - 1, vhi = fx->v1;
        half_line(aw, bw, 1, &lo, &hi);
        half_line(au - ulo * aw, bu - ulo * bw, 0, &lo, &hi);
        half_line(uhi * aw - au, uhi * bw - bu, 1, &lo, &hi);
        half_line(av - vlo * aw, bv - vlo * bw, 0, &lo, &hi);
        half_line(vhi * aw - av, vhi * bw - bv, 1, &lo, &hi);
        long x0 = 0, x1 = 0;
        if (lo < hi) {
            x0 = (long)vw__ceil(lo - 0.5);
            x1 = (long)vw__ceil(hi - 0.5);
            x0 = x0 < 0 ? 0 : x0 > width ? width : x0;
            x1 = x1 < x0 ? x0 : x1 > width ? width : x1;
        }
        /* the background outside [x0, x1), by whole stretches */
        fill_bg(row, 0, x0, ncol, j->bg8);
        fill_bg(row, x1, width, ncol, j->bg8);
        uint8_t *o = row + (size_t)x0 * ncol;
        for (long x = x0; x < x1; x++, o += ncol) {
            double xc = x + 0.5, w = 1 / (aw + bw * xc);
            double u = (au + bu * xc) * w, v = (av + bv * xc) * w;
            /* the bounds hold up to rounding: clamp the footprint */
            double fu = vw__floor(u), fv = vw__floor(v);
            fu = fu < ulo ? ulo : fu > uhi - 1 ? uhi - 1 : fu;
            fv = fv < vlo ? vlo : fv > vhi - 1 ? vhi - 1 : fv;
            double wu = u - fu, wv = v - fv;
            wu = wu < 0 ? 0 : wu > 1 ? 1 : wu;
            wv = wv < 0 ? 0 : wv > 1 ? 1 : wv;
            const int16_t *p = fx->fix + (size_t)((long)fv + VW__PAD) * fx->fstride +
                               (size_t)((long)fu + VW__PAD) * L;
            const int16_t *q = p + fx->fstride;
            if (fx->alpha) {
                int32_t sum[4];
                for (int c = 0; c < L; c++)
                    sum[c] = (int32_t)lrint((1 - wv) * ((1 - wu) * p[c] + wu * p[L + c]) +
                                            wv * ((1 - wu) * q[c] + wu * q[L + c]));
                vw__fix_unpremultiply(sum, L, o);
                continue;
            }
            for (int c = 0; c < ncol; c++)
                o[c] = to8((1 - wv) * ((1 - wu) * p[c] + wu * p[L + c]) +
                           wv * ((1 - wu) * q[c] + wu * q[L + c]));
        }
    }
}

int vw__warp_persp(vw_ctx *ctx, vw_image *out, vw__fiximg *fx, const vw__pfactor *f,
                   int threads)
{
    pwarp_job j = { .out = out, .fx = fx };
    double det = vw__invert3x3(j.inv, f->H);
    if (!(fabs(det) > 0) || !isfinite(det))
        return vw__err(ctx, VW_ERR_ARG, "warping: the view's homography is singular");
    for (int c = 0; c < 3 && !fx->alpha; c++) {
        /* the background as the border pixels hold it */
        double b = fx->bg[c] < 0 ? 0 : fx->bg[c] > 1 ? 1 : fx->bg[c];
        j.bg8[c] = to8((double)(int16_t)(b * FIX_SCALE + 0.5));
    }
    for (long p = 0; p < VW__PAD; p++) {
        vw__resolve_row(fx, NULL, 0, -1 - p, 0, 0);
        vw__resolve_row(fx, NULL, 0, fx->H + p, 0, 0);
    }
    return vw__parallel_for(ctx, threads, (size_t)out->height, 8, warp_rows, &j);
}
