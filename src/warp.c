/* warp.c - the 2-D affine warp of the intermediate image to the final
 * image (Lacroute and Levoy 1994, section 3: the "warp" factor), with the
 * opaque background composited last: pixel = C + (1 - A) * background.
 *
 * Each final pixel center is mapped back into the intermediate image and
 * resampled there: bilinear, or Catmull-Rom bicubic for magnified views.
 * The intermediate image has VW__PAD zero pixels around it, so a filter
 * footprint that straddles its edge reads transparent pixels, not memory
 * outside; pixels whose footprint misses it entirely get the background. */
#include "shearwarp.h"

#include <math.h>

typedef struct warp_job {
    vw_image *out;
    const float *img;
    size_t stride;
    int nc, filter;
    int W, H;
    double inv[2][3]; /* image (x, y, 1) -> intermediate (u, v) */
    float bg[3];
} warp_job;

static inline uint8_t to8(float x)
{
    x = x * 255.0f + 0.5f;
    return x <= 0 ? 0 : x >= 255 ? 255 : (uint8_t)x;
}

static inline void store(const warp_job *j, uint8_t *o, const float *s)
{
    int ncol = j->nc - 1;
    float a = s[ncol];
    a = a < 0 ? 0 : a > 1 ? 1 : a;
    for (int c = 0; c < ncol; c++)
        o[c] = to8(s[c] + (1 - a) * j->bg[c]);
}

/* Catmull-Rom weights for fraction t. */
static inline void cubic_w(float t, float w[4])
{
    float t2 = t * t, t3 = t2 * t;
    w[0] = 0.5f * (-t3 + 2 * t2 - t);
    w[1] = 0.5f * (3 * t3 - 5 * t2 + 2);
    w[2] = 0.5f * (-3 * t3 + 4 * t2 + t);
    w[3] = 0.5f * (t3 - t2);
}

static void warp_rows(void *varg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const warp_job *j = varg;
    const int nc = j->nc, ncol = nc - 1, width = j->out->width;
    float bgpix[4] = { 0, 0, 0, 0 };
    uint8_t bg8[3];
    store(j, bg8, bgpix);
    for (size_t y = begin; y < end; y++) {
        uint8_t *o = (uint8_t *)j->out->data + y * j->out->stride;
        double cy = (double)y + 0.5;
        double u0 = j->inv[0][0] * 0.5 + j->inv[0][1] * cy + j->inv[0][2];
        double v0 = j->inv[1][0] * 0.5 + j->inv[1][1] * cy + j->inv[1][2];
        double du = j->inv[0][0], dv = j->inv[1][0];
        for (int x = 0; x < width; x++, o += ncol) {
            double u = u0 + du * x, v = v0 + dv * x;
            double fu0 = floor(u), fv0 = floor(v);
            if (!(fu0 >= -1 && fu0 <= j->W - 1 && fv0 >= -1 && fv0 <= j->H - 1)) {
                for (int c = 0; c < ncol; c++)
                    o[c] = bg8[c];
                continue;
            }
            int iu = (int)fu0, iv = (int)fv0;
            float tu = (float)(u - fu0), tv = (float)(v - fv0);
            const float *p = j->img + (size_t)(iv + VW__PAD) * j->stride +
                             (size_t)(iu + VW__PAD) * nc;
            float s[4];
            if (j->filter == VW_WARP_BICUBIC) {
                float wu[4], wv[4];
                cubic_w(tu, wu);
                cubic_w(tv, wv);
                for (int c = 0; c < nc; c++)
                    s[c] = 0;
                p -= j->stride + nc;
                for (int r = 0; r < 4; r++) {
                    const float *q = p + (size_t)r * j->stride;
                    for (int c = 0; c < nc; c++)
                        s[c] += wv[r] * (wu[0] * q[c] + wu[1] * q[nc + c] +
                                         wu[2] * q[2 * nc + c] + wu[3] * q[3 * nc + c]);
                }
            } else {
                const float *q = p + j->stride;
                float w00 = (1 - tu) * (1 - tv), w01 = tu * (1 - tv), w10 = (1 - tu) * tv,
                      w11 = tu * tv;
                for (int c = 0; c < nc; c++)
                    s[c] = w00 * p[c] + w01 * p[nc + c] + w10 * q[c] + w11 * q[nc + c];
            }
            store(j, o, s);
        }
    }
}

int vw__warp(vw_ctx *ctx, vw_image *out, const float *img, size_t stride, int nc,
             const vw_factor *f, const double background[3], int filter, int threads)
{
    warp_job j = { .out = out, .img = img, .stride = stride, .nc = nc, .filter = filter,
                   .W = f->width, .H = f->height };
    const double(*A)[3] = f->warp;
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    if (!(fabs(det) > 0))
        return vw__err(ctx, VW_ERR_ARG, "warping: the view's warp is singular");
    j.inv[0][0] = A[1][1] / det;
    j.inv[0][1] = -A[0][1] / det;
    j.inv[1][0] = -A[1][0] / det;
    j.inv[1][1] = A[0][0] / det;
    j.inv[0][2] = -(j.inv[0][0] * A[0][2] + j.inv[0][1] * A[1][2]);
    j.inv[1][2] = -(j.inv[1][0] * A[0][2] + j.inv[1][1] * A[1][2]);
    int ncol = nc - 1;
    /* gray: the mean of the background color, as the ray caster does */
    for (int c = 0; c < 3; c++)
        j.bg[c] = (float)(ncol == 1 ? (background[0] + background[1] + background[2]) / 3.0
                                    : background[c]);
    return vw__parallel_for(ctx, threads, (size_t)out->height, 8, warp_rows, &j);
}
