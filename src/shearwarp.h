/* shearwarp.h - private pieces of the shear-warp renderer shared by
 * rle.c, composite.c, warp.c, shearwarp.c and the tests. */
#ifndef VW_SHEARWARP_H
#define VW_SHEARWARP_H

#include "render_common.h"

/* One principal axis's encoding.  Scanline s = k' * nj + j' (slice k',
 * row j') is a list of byte run lengths along i', alternately transparent
 * and non-transparent, starting with a transparent run (possibly of length
 * 0); a run longer than 255 is split by a zero-length run of the other
 * kind.  Its runs start at runs[run_off[s]] and its non-transparent voxels
 * (vbytes each: as in vw_classified, g,a or r,g,b,a, with the normal code's
 * two bytes before the opacity when lit) at
 * vox[vox_off[s] * vbytes], contiguous in i' order; scanline s is empty
 * when vox_off[s + 1] == vox_off[s]. */
typedef struct vw__rle_axis {
    size_t ni, nj, nk;
    uint32_t *run_off; /* nj * nk + 1 */
    uint32_t *vox_off; /* nj * nk + 1 */
    uint8_t *runs;
    uint8_t *vox;
    size_t nruns;
} vw__rle_axis;

/* A denser encoding of one principal axis (intermediate slices,
 * rle_slices.c), shared by every renderer of its vw_rle: built once, by
 * the first renderer whose view needs it, while the others wait. */
typedef struct vw__rle_dense {
    atomic_int state;   /* 0 not built, 1 being built, 2 ready (ax is set) */
    vw__rle_axis ax;
} vw__rle_dense;

struct vw_rle {
    vw_ctx *ctx;
    size_t dim[3];
    double spacing[3];
    int color;          /* 1 or 3 */
    int lit;            /* camera mode: each voxel carries its normal code */
    int vbytes;         /* color + 1, plus 2 when lit (g, n0, n1, a or
                           r, g, b, n0, n1, a: code n0 | n1 << 8) */
    int min_byte;       /* opacity bytes <= this are transparent */
    size_t nvox;        /* non-transparent voxels */
    vw__rle_axis axis[3];
    /* per principal axis and m = 2 .. VW_SLICES_MAX slices per voxel
     * slice (rle_slices.c; the renderers change them through their const
     * vw_rle, lock-free), and how many were built (for the tests) */
    vw__rle_dense dense[3][VW_SLICES_MAX - 1];
    atomic_int dense_builds;
};
/* Frees the denser encodings (vw_rle_free). */
void vw__rle_dense_free(vw_rle *rle);

/* Prefetches scanline `row` of ax (voxels of vb bytes and run lengths),
 * which both compositors call for the same line of the next slice when
 * they decode one: a band reads it about one slice of work later, far
 * from the current line in the encoding, where no hardware prefetcher
 * looks.  The voxels' first four cache lines unconditionally (most lines
 * are no longer; past the end they are the next scanline's, read soon
 * too): a loop exit mispredicted per line was a tenth of the orthographic
 * decoder's mispredictions.  The run lengths whole: a noisy CT's lines
 * hold hundreds. */
static inline void vw__prefetch_scanline(const vw__rle_axis *ax, long row, int vb)
{
    const char *p = (const char *)(ax->vox + (size_t)ax->vox_off[row] * (size_t)vb),
               *e = (const char *)(ax->vox + (size_t)ax->vox_off[row + 1] * (size_t)vb);
    __builtin_prefetch(p);
    __builtin_prefetch(p + 64);
    __builtin_prefetch(p + 128);
    __builtin_prefetch(p + 192);
    for (p += 256; p < e; p += 64)
        __builtin_prefetch(p);
    p = (const char *)(ax->runs + ax->run_off[row]);
    e = (const char *)(ax->runs + ax->run_off[row + 1]);
    for (; p < e; p += 64)
        __builtin_prefetch(p);
}

/* The warp's input (warp.c): the intermediate image with the background
 * composited, C + (1 - A) bg, as 15-bit fixed point (value * 255 * 128):
 * `lanes` samples per pixel (1 gray; 4 RGB: r, g, b, unused), VW__PAD
 * background pixels on each side, pixel (u, v) at
 * fix[(v + VW__PAD) * fstride + (u + VW__PAD) * lanes].
 * With `alpha` (a transparent background) nothing is composited: the
 * samples are the premultiplied C and A themselves, lanes 2 (g, a) or 4
 * (r, g, b, a), the border C = A = 0, and bg is 0; the warp resamples
 * them alike and divides C by A per output pixel. */
#define VW__PAD 2

/* The largest side of an intermediate image (factor.c refuses views
 * needing more): ints for its sizes, and the warp's 32.32 fixed-point
 * positions across it far inside int64. */
#define VW__SIDE_MAX 0x1p28
#define VW__ALIGN16 _Alignas(16)
typedef struct vw__fiximg {
    int16_t *fix;
    size_t fstride;
    int lanes;
    int W, H;          /* intermediate image size without the border */
    float bg[3];       /* background per output channel (gray: the mean) */
    /* bounding box of the pixels the compositor wrote, [u0, u1) x [v0, v1) */
    int32_t u0, u1, v0, v1;
    int alpha;         /* 1: premultiplied C and A, no background */
} vw__fiximg;
/* Samples vw__fiximg needs for an intermediate image of w x h. */
size_t vw__fix_samples(size_t w, size_t h);
/* Writes padded row v + VW__PAD of the fixed-point image from the
 * premultiplied intermediate row `src` (nc floats per pixel, pixel u = 0
 * first; NULL for an all-background row), whose pixels outside [lo, hi)
 * are all zero (never written: they are written as background). */
void vw__resolve_row(vw__fiximg *fx, const float *src, int nc, long v, int lo, int hi);
/* Sets fx's box of written pixels from the per-row spans [row_lo[v],
 * row_hi[v]) of an intermediate image of W x H (empty rows: lo >= hi),
 * for the warp to skip the empty rest. */
void vw__fiximg_box(vw__fiximg *fx, const int32_t *row_lo, const int32_t *row_hi, int32_t W,
                    int32_t H);

/* The compositor (composite.c).  The intermediate image is nc floats per
 * pixel (nc = 2: g, a; nc = 4: r, g, b, a; premultiplied), `stride` floats
 * per row, pixel (u, v) at img[v * stride + u * nc]. */
typedef struct vw__composite_job {
    const vw__rle_axis *ax;
    const vw_factor *f;
    int nc;
    const float *alpha, *cscale;
    const float *prem;  /* set by vw__composite: 256 x (4 multipliers, 4 addends) */
    int vb;            /* bytes per encoded voxel (vw_rle.vbytes) */
    const vw__lit *lit; /* camera mode: this view's shading, else NULL */
    double cue_d0, cue_step[3]; /* lit with a depth cue: the depth of voxel
                                   (i', j', k') is d0 + sum step[a] (i', j', k')[a] */
    float early;       /* early-termination opacity */
    float *img;
    size_t stride;
    vw__fiximg *fx;    /* each band resolves its rows into it */
    int32_t *row_lo, *row_hi; /* per row: span of pixels written */
    char *scratch;     /* per worker */
    size_t scratch_bytes;
    vw_ctx *ctx;
    int nclip;         /* clip planes: sample (i', j', k') is kept where every
                          clip[n][0] i' + clip[n][1] j' + clip[n][2] k' +
                          clip[n][3] <= 0 */
    double clip[VW_CLIP_MAX][4];
    vw__clip_cap cap[VW_CLIP_MAX]; /* capping (code 0: none), clip's units */
    int ncap;          /* planes with a cap */
} vw__composite_job;
/* Scratch bytes one worker needs for intermediate images up to width w
 * along scanlines of up to ni voxels. */
size_t vw__composite_scratch(size_t ni, size_t w);
/* Composites all slices into the intermediate image and resolves it into
 * job->fx (bounding box included); threads over bands of scanlines. */
int vw__composite(vw__composite_job *job, int threads);

/* A transparent background's output pixel (fx->alpha) from its resampled
 * 15-bit lanes s[0..lanes) (premultiplied C, then A; unclamped, as a filter
 * leaves them): alpha = A and color = C / A, rounded to nearest and clamped
 * to 0..255 (color 0 where alpha rounds to 0).  Any warp of a vw__fiximg ends so. */
void vw__fix_unpremultiply(const int32_t *s, int lanes, uint8_t *o);

/* The warp (warp.c): resamples fx into out (8 bits). */
int vw__warp(vw_ctx *ctx, vw_image *out, vw__fiximg *fx, const vw_factor *f, int filter,
             int threads);

/* The last intermediate image a renderer made (for the tests). */
const float *vw__shearwarp_intermediate(const vw_shearwarp *sw, size_t *stride, int *nc,
                                        vw_factor *f);

#endif
