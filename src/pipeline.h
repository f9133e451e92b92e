/* pipeline.h - private pieces shared by gradient.c, shade.c and classify.c. */
#ifndef VW_PIPELINE_H
#define VW_PIPELINE_H

#include "vw_internal.h"

/* The per-voxel store of section 5.1 (see vw_shaded in voxwarp.h). */
struct vw_shaded {
    vw_ctx *ctx;
    size_t dim[3];
    double spacing[3];
    int color;           /* 1 or 3: the classified volume it makes */
    int nshade;          /* bytes of S per voxel: 1, or 3 for per-channel */
    uint16_t *vg;        /* (q_f << 8) | q_g per voxel */
    uint8_t *shade;      /* S quantized, nshade per voxel */
    double shade_max;    /* S_max: the value of shade byte 255 */
    size_t ghist[256];   /* voxels per q_g */
    vw_prep_info info;
    int have_info;
};

/* Gradient of row (j, k) of an f32 volume, per axis scaled by s[a] (the
 * central difference is (f(x+1) - f(x-1)) * s[a]; at a border the one-sided
 * difference gets 2 s[a]).  s[a] = L0 / (2 h_a) gives gradient per L0. */
void vw__gradient_row(const float *f, const size_t dim[3], size_t j, size_t k,
                      const float s[3], float *gx, float *gy, float *gz);

/* Quantization of section 5.1 (documented with vw_shaded). */
static inline int vw__quant_value(float f)
{
    int q = (int)(f * 255.0f + 0.5f);
    return q < 0 ? 0 : q > 255 ? 255 : q;
}
static inline double vw__dequant_value(int q) { return q / 255.0; }
static inline double vw__dequant_grad(int q) { double t = q / 255.0; return t * t; }

#endif
