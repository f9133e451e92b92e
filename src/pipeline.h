/* pipeline.h - private pieces shared by stats.c, prep.c, gradient.c,
 * shade.c, classify.c and slicer.c: the per-row kernels of the precompute
 * (one implementation, used by the two-stage path of section 5.1 and by
 * the streaming slicer alike, so both give the same bytes by
 * construction).  The kernels know nothing of the slicer or of the
 * precompute's entry (precompute.c), which sit above them. */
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
    uint16_t *normal;    /* camera mode: the normal code per voxel, unmasked
                            (vw_shaded_classify zeroes the transparent ones);
                            NULL: baked */
};

/* ---- stats.c: the statistics of a window ---- */

/* Integer types of at most 16 bits, whose statistics and window go by a
 * table of every possible value: the number of values (256 or 65536; 0
 * for other types) and the first one. */
size_t vw__value_bins(vw_type type, double *first);
/* Statistics of the box [lo, lo + dim) of v (the whole volume unless v is
 * of such an integer type) into *s: count, finite, min, max, and mean and
 * stddev unless `moments` is 0 (then they may be left 0).  With pct (two
 * percentiles 0..100) also the values at them into q, in the convention
 * of vw_volume_percentiles: exact for those integer types, else to half a
 * bin of 65536 between min and max.  The one way the library computes
 * statistics: vw_volume_stats and the window of vw_prep and of the
 * streaming classifier both come here. */
int vw__stats_box(vw_ctx *ctx, const vw_volume *v, const size_t lo[3], const size_t dim[3],
                  int moments, const double *pct, vw_stats *s, double q[2]);

/* ---- prep.c ---- */

/* The window of vw_volume_window for one value: clamp((v - lo) scale). */
static inline float vw__window_value(double v, double lo, double scale)
{
    double t = (v - lo) * scale;
    if (!(t > 0)) /* also NaN */
        return 0.0f;
    return t >= 1 ? 1.0f : (float)t;
}

/* The window table of such a type (vw__free it): entry n = window of
 * value n + first (vw__value_bins). */
float *vw__window_lut(vw_ctx *ctx, vw_type type, double lo, double hi);
/* n voxels of `in` from linear index start, windowed into out: by the
 * table for integer types of at most 16 bits, else by lo and scale. */
void vw__window_span(const vw_volume *in, size_t start, size_t n, const float *lut, double lo,
                     double scale, float *out);
/* Checks o; computes the window and the statistics of `in` exactly as
 * vw_prep does: of the whole volume, also when o crops it.
 * moments = 0: mean and stddev are not needed (left 0), so a value window
 * reads no voxel. */
int vw__prep_check(vw_ctx *ctx, const vw_prep_opts *o);
int vw__prep_window(vw_ctx *ctx, const vw_volume *in, const vw_prep_opts *o,
                    vw_prep_info *info, int moments);
/* Whether vw_prep would do more than crop and window (blur, resample). */
int vw__prep_is_whole_volume(const vw_prep_opts *o, const double spacing[3]);

/* ---- gradient.c ---- */

/* Gradient of row j of slice z0 (nx * ny floats), per axis scaled by s[a]
 * (the central difference is (f(x+1) - f(x-1)) * s[a]; at a border the
 * one-sided difference gets 2 s[a]).  zm and zp are the slices before and
 * after (z0 itself at a border of z) and cz their scale (s[2], or 2 s[2]
 * at a border).  s[a] = L0 / (2 h_a) gives the gradient per L0. */
void vw__gradient_row(const float *zm, const float *z0, const float *zp, float cz, size_t nx,
                      size_t ny, size_t j, const float s[3], float *gx, float *gy, float *gz);

/* ---- shade.c: equation 2 for rows of voxels ---- */

#define VW__SPEC_N 4096

typedef struct vw__shader {
    float gs[3];              /* gradient scales L0 / (2 h) */
    float l[3], v[3], h[3];
    float ka[3], kd[3], ks[3];
    float k1, k2;
    float d0, dstep[3];       /* depth d = d0 + sum dstep[a] * index[a] */
    float to_byte;            /* 255 / S_max */
    int nch;                  /* shading channels computed: 1 or 3 */
    int two_sided;
    double shade_max;         /* S_max */
    float spec[VW__SPEC_N + 1]; /* x^n for x = t / SPEC_N */
} vw__shader;

/* The camera mode's classification shading: s with S = 1 (k_a = 1, no
 * diffuse or specular term, no depth cue), so the colors stay the
 * unshaded material colors that each view then shades. */
void vw__shading_unlit(const vw_shading *s, vw_shading *out);
/* Checks s and sets up the shading of a volume of these dims and spacing
 * for `color` 1 or 3. */
int vw__shader_init(vw_ctx *ctx, vw__shader *sd, const vw_shading *s, int color,
                    const size_t dim[3], const double spacing[3]);
/* Depth of row (j, k) at i = 0. */
static inline float vw__shader_depth(const vw__shader *sd, size_t j, size_t k)
{
    return sd->d0 + sd->dstep[1] * (float)j + sd->dstep[2] * (float)k;
}
typedef struct vw__ctable vw__ctable;
/* One row: quantized value and gradient index into vg, S bytes (nch per
 * voxel) into out, q_g counted in hist (may be NULL).  With a table tab,
 * voxels whose cell has color 0 (classified color 0 whatever S is) get
 * S = 0 without shading, and voxels below their row's zero_m2 get S = 0
 * and q_g = 0 without the gradient's magnitude (unless hist is given):
 * for callers that only classify the row, whose classified bytes are the
 * same as with the exact q_g and S. */
void vw__shade_row(const vw__shader *sd, const float *gx, const float *gy, const float *gz,
                   const float *row, size_t nx, float drow, uint16_t *vg, uint8_t *out,
                   size_t *hist, const vw__ctable *tab);
/* The same, one voxel at a time (the reference of the SIMD path). */
void vw__shade_row_ref(const vw__shader *sd, const float *gx, const float *gy, const float *gz,
                       const float *row, size_t nx, float drow, uint16_t *vg, uint8_t *out,
                       size_t *hist);
/* Only the q_g histogram of a row (the pre-pass of an automatic
 * gradient_max): the same q_g as vw__shade_row, counted into 4 x 256
 * counters (hist[256 t + q] for some t in 0..3: sum the four). */
void vw__gradient_hist_row(const float *gx, const float *gy, const float *gz, size_t nx,
                           size_t *hist);
/* The automatic gradient_max from a q_g histogram (see vw_transfer). */
double vw__gradient_max(const size_t hist[256]);

/* ---- classify.c: the table of section 5.1 ---- */

struct vw__ctable {
    uint32_t *lut1;  /* gray: (K << 8) | alpha */
    uint64_t *lut3;  /* RGB: Kb << 40 | Kg << 24 | Kr << 8 | alpha */
    uint8_t *colored; /* bit per cell: color K != 0 (8 KB, stays in L1) */
    int nshade;      /* S bytes per voxel: 1 or 3 */
    /* Row q_f is 0 (no color, alpha 0) in every cell with q_g <
     * zero_g[q_f] (256: the whole row), so such a voxel classifies to 0
     * whatever its shading.  zero_m2[q_f]: a squared gradient magnitude
     * below which q_g < zero_g[q_f] for certain (0: none), so that the
     * shader can tell without the square roots.  All 0: no shortcut. */
    uint16_t zero_g[256];
    float zero_m2[256];
    /* Whether some cell at or above its row's zero_g has color 0, i.e.
     * whether `colored` can tell the shader more than zero_g does. */
    int dark;
};

/* Whether the cell has color 0, so its classified color is 0 whatever S
 * is. */
static inline unsigned vw__bit(const uint8_t *bits, unsigned n)
{
    return (unsigned)bits[n >> 3] >> (n & 7) & 1u;
}
static inline int vw__ctable_colorless(const vw__ctable *t, unsigned cell)
{
    return !vw__bit(t->colored, cell);
}

/* Table for a transfer function already resolved and with gradient_max > 0
 * when it needs one. */
int vw__ctable_new(vw_ctx *ctx, vw__ctable *t, const vw_transfer *resolved,
                   double shade_max, int color, int nshade);
void vw__ctable_free(vw_ctx *ctx, vw__ctable *t);
/* Whether every voxel of the row (n working values) has a table row that
 * is 0 throughout, so that it classifies to 0 bytes whatever its gradient
 * and shading. */
int vw__ctable_row_zero(const vw__ctable *t, const float *f, size_t n);
/* n voxels: classified bytes (color + 1 per voxel) into out. */
void vw__classify_span(const vw__ctable *t, const uint16_t *vg, const uint8_t *S, size_t n,
                       uint8_t *out);
/* Whether any of its values is in sigma units (so needs mean, stddev). */
int vw__transfer_uses_sigma(const vw_transfer *t);
/* Whether the transfer function reads G (so needs gradient_max). */
int vw__transfer_uses_gmax(const vw_transfer *t);
/* Resolves tin for the info and checks the opacity blur. */
int vw__transfer_prepare(vw_ctx *ctx, vw_transfer *t, const vw_transfer *tin,
                         const vw_prep_info *info, double blur);
/* Section 5.2: blur the opacities of cv only. */
int vw__blur_opacity(vw_ctx *ctx, vw_classified *cv, double sigma);

/* Quantization of section 5.1 (documented with vw_shaded). */
static inline int vw__quant_value(float f)
{
    int q = (int)(f * 255.0f + 0.5f);
    return q < 0 ? 0 : q > 255 ? 255 : q;
}
static inline double vw__dequant_value(int q) { return q / 255.0; }
static inline double vw__dequant_grad(int q) { double t = q / 255.0; return t * t; }

#endif
