/* warp_persp.c - the projective warp of a perspective view: each image
 * pixel center (x + 0.5, y + 0.5) is taken back through the inverse of
 * the factorization's homography to intermediate point (u, v) = (u' / w',
 * v' / w') and resampled bilinearly from the fixed-point intermediate
 * image (vw__fiximg, background composited, as the orthographic warp
 * reads it).  A pixel whose ray misses the written box, or meets the
 * reference plane behind the eye (w' <= 0), is the background. */
#include "camera.h"
#include "persp.h"

#include <math.h>

#define FIX_SCALE (255.0 * 128.0) /* vw__fiximg's samples: value * 255 * 128 */

typedef struct pwarp_job {
    vw_image *out;
    const vw__fiximg *fx;
    double inv[3][3]; /* image (x, y, 1) -> intermediate (u', v', w') */
    uint8_t bg8[3];
} pwarp_job;

static inline uint8_t to8(double s)
{
    int v = (int)(s / 128.0 + 0.5);
    return v < 0 ? 0 : v > 255 ? 255 : (uint8_t)v;
}

static void warp_rows(void *varg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const pwarp_job *j = varg;
    const vw__fiximg *fx = j->fx;
    const int L = fx->lanes, ncol = L == 4 ? 3 : 1;
    for (size_t y = begin; y < end; y++) {
        uint8_t *row = (uint8_t *)j->out->data + y * j->out->stride;
        double yc = (double)y + 0.5;
        for (int x = 0; x < j->out->width; x++) {
            uint8_t *o = row + (size_t)x * ncol;
            double xc = x + 0.5;
            double w = j->inv[2][0] * xc + j->inv[2][1] * yc + j->inv[2][2];
            double u = (j->inv[0][0] * xc + j->inv[0][1] * yc + j->inv[0][2]) / w;
            double v = (j->inv[1][0] * xc + j->inv[1][1] * yc + j->inv[1][2]) / w;
            /* the footprint [floor, floor + 1] must touch the written box */
            if (!(w > 0 && u >= fx->u0 - 1 && u < fx->u1 && v >= fx->v0 - 1 && v < fx->v1)) {
                for (int c = 0; c < ncol; c++)
                    o[c] = j->bg8[c];
                continue;
            }
            double fu = floor(u), fv = floor(v), wu = u - fu, wv = v - fv;
            const int16_t *p = fx->fix + (size_t)((long)fv + VW__PAD) * fx->fstride +
                               (size_t)((long)fu + VW__PAD) * L;
            const int16_t *q = p + fx->fstride;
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
    for (int c = 0; c < 3; c++) {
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
