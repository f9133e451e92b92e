/* composite.c - slice compositing into the intermediate image (Lacroute
 * and Levoy 1994, section 4): equation 1 of Levoy 1988 evaluated front to
 * back, C += (1 - A) c', A += (1 - A) a', over the sheared slices.
 *
 * Each slice is translated by (si k + ti, sj k + tj), so all its voxels
 * share one set of bilinear weights; intermediate row v gathers from the
 * two voxel rows j' = v - floor(offset) - {0, 1}.  Work is split into
 * bands of intermediate rows; a band runs through all slices front to
 * back, so its rows stay in cache, the voxel row shared by rows v and
 * v + 1 is decoded once, and each pixel's value depends on nothing but
 * the pixel (the same for any thread count).
 *
 * Per voxel row, only the non-transparent runs are decoded (premultiplied
 * with the per-view opacity table) into a zero-padded float buffer, and
 * only the pixels those runs touch are visited.  Pixels that reached the
 * early-termination opacity are skipped by a bit per pixel and row, set
 * while the pixel is live: the next live pixel is a count of trailing
 * zeros away (the role of Lacroute's opaque-pixel links, whose walks
 * are chains of dependent loads of a length the CPU cannot predict). */
#include "shearwarp.h"
#include "composite_span.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#define VW_SSE2 1
#endif

#define BAND 24 /* intermediate rows per work item (16: 1.7 % more CPU time, one thread) */

/* The decoder's pieces are shared by decode() and decode_rows(): with two
 * callers the compiler would stop inlining them into the hot loops. */
#if defined(__GNUC__)
#define DECODE_INLINE inline __attribute__((always_inline))
#else
#define DECODE_INLINE inline
#endif
/* Transparent gaps of up to GAP voxels between decoded runs of a line are
 * taken into its decoded intervals (they hold zeros): fewer intervals to
 * merge and fewer spans, for a few pixels composited with zero (callgrind,
 * ch2 RGB 1/0: 0 -> 6 saves 3% of the instructions, 25% of the mispredicted
 * branches; 10000, one interval per line, costs 20% more).  6 -> 16, once
 * a line's intervals were cleared with one memset: 0.983x the CPU time
 * (alternating runs, 32 benchmark rows; gray rows most, RGB 1.00x). */
#define GAP 16

typedef struct line {
    float *buf;   /* (ni + 2) * nc: voxel i at (i + 1) * nc, zero elsewhere */
    int32_t *iv;  /* decoded voxel intervals [iv[2n], iv[2n+1]) */
    int niv;
    int32_t gap;  /* voxels between the intervals */
    long row;     /* scanline index held (-1 none) */
    const uint8_t *vend; /* the end of the axis' voxels */
} line;

typedef struct scratch {
    line ln[2];
    float *zero;  /* an always-zero line buffer */
    int32_t *piv; /* merged pixel intervals */
    uint64_t *live; /* BAND rows of live-pixel bits, vw__live_words(width) each */
} scratch;

static size_t al16(size_t n) { return (n + 15) & ~(size_t)15; }

#ifndef VW_COMPOSITE_AVX2_BUILD
size_t vw__composite_scratch(size_t ni, size_t w)
{
    size_t fl = al16((ni + 2) * 4 * sizeof(float));
    size_t iv = al16((ni + 4) * sizeof(int32_t));
    return 3 * fl + 2 * iv + al16(2 * (ni + 4) * sizeof(int32_t)) +
           BAND * vw__live_words(w) * sizeof(uint64_t) + 64;
}
#endif

static void scratch_map(scratch *s, char *mem, size_t ni)
{
    size_t fl = al16((ni + 2) * 4 * sizeof(float));
    size_t iv = al16((ni + 4) * sizeof(int32_t));
    char *p = (char *)(((uintptr_t)mem + 15) & ~(uintptr_t)15);
    for (int n = 0; n < 2; n++) {
        s->ln[n].buf = (float *)p;
        p += fl;
        s->ln[n].iv = (int32_t *)p;
        p += iv;
    }
    s->zero = (float *)p;
    p += fl;
    s->piv = (int32_t *)p;
    p += al16(2 * (ni + 4) * sizeof(int32_t));
    s->live = (uint64_t *)(void *)p;
}


#define next_live vw__next_live

/* vw__next_live for the union of two rows' live pixels: the first pixel
 * at or after p live in row a or row b (W at the latest) */
static inline int32_t next_live2(const uint64_t *a, const uint64_t *b, int32_t p)
{
    size_t t = (size_t)p >> 6;
    uint64_t x = (a[t] | b[t]) & (~UINT64_C(0) << (p & 63));
    while (!x) {
        t++;
        x = a[t] | b[t];
    }
    return (int32_t)(t * 64 + (size_t)__builtin_ctzll(x));
}

/* Premultiplies n voxels (opacity corrected) into d. */
static DECODE_INLINE void premultiply(const vw__composite_job *job, float *d, const uint8_t *vox,
                               int32_t n, const uint8_t *vend)
{
    if (job->nc == 4) {
#ifdef VW_SSE2
        const __m128i z = _mm_setzero_si128();
        const float *prem = job->prem;
        int32_t m = 0;
        /* two voxels per iteration from one 8-byte load; d is 16-byte
         * aligned (voxel i lives at float (i + 1) * 4 of a line buffer) */
        for (; m + 2 <= n; m += 2, vox += 8, d += 8) {
            __m128i b = _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)(const void *)vox), z);
            const float *t0 = prem + 8 * vox[3], *t1 = prem + 8 * vox[7];
            __m128 x0 = _mm_cvtepi32_ps(_mm_unpacklo_epi16(b, z));
            __m128 x1 = _mm_cvtepi32_ps(_mm_unpackhi_epi16(b, z));
            _mm_store_ps(d, _mm_add_ps(_mm_mul_ps(x0, _mm_load_ps(t0)), _mm_load_ps(t0 + 4)));
            _mm_store_ps(d + 4, _mm_add_ps(_mm_mul_ps(x1, _mm_load_ps(t1)), _mm_load_ps(t1 + 4)));
        }
        for (; m < n; m++, vox += 4, d += 4) {
            uint32_t w;
            memcpy(&w, vox, 4);
            __m128i x = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128((int)w), z), z);
            const float *t = job->prem + 8 * vox[3];
            __m128 f = _mm_add_ps(_mm_mul_ps(_mm_cvtepi32_ps(x), _mm_load_ps(t)),
                                  _mm_load_ps(t + 4));
            _mm_storeu_ps(d, f);
        }
#else
        for (int32_t m = 0; m < n; m++, vox += 4, d += 4) {
            const float *t = job->prem + 8 * vox[3];
            for (int c = 0; c < 4; c++)
                d[c] = vox[c] * t[c] + t[4 + c];
        }
#endif
    } else {
        /* the table's gray entries are (cscale, 0) and (0, alpha): adding
         * +0 to a product >= 0 and multiplying by 0 change nothing, so
         * this is the same arithmetic without the dead operations */
        const float *cs = job->cscale, *al = job->alpha;
        int32_t m = 0;
#ifdef VW_SSE2
        /* Four voxels per iteration, the last group whole too where the
         * voxels do not end within it (vend): the voxels after the run
         * land in the buffer's voxels n .. n + 3, zeroed again below.
         * Those are zero before (later runs of the line are decoded
         * after this one) and lie within the buffer (sized for four
         * floats per voxel), so there is no loop over a last one to
         * three voxels, whose exit was mispredicted once per run. */
        float *const d0 = d;
        const int32_t ng = vox + 8 * (size_t)((n + 3) >> 2) <= vend ? (n + 3) >> 2 : n >> 2;
        const __m128i z = _mm_setzero_si128(), lo16 = _mm_set1_epi32(0xffff);
        for (int32_t g = 0; g < ng; g++, m += 4, vox += 8, d += 8) {
            __m128i x = _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)(const void *)vox), z);
            __m128 g = _mm_cvtepi32_ps(_mm_and_si128(x, lo16));
            __m128 c = _mm_mul_ps(g, _mm_setr_ps(cs[vox[1]], cs[vox[3]], cs[vox[5]], cs[vox[7]]));
            __m128 a = _mm_setr_ps(al[vox[1]], al[vox[3]], al[vox[5]], al[vox[7]]);
            _mm_storeu_ps(d, _mm_unpacklo_ps(c, a));
            _mm_storeu_ps(d + 4, _mm_unpackhi_ps(c, a));
        }
#endif
        for (; m < n; m++, vox += 2, d += 2) {
            d[0] = (float)vox[0] * cs[vox[1]];
            d[1] = al[vox[1]];
        }
#ifdef VW_SSE2
        _mm_storeu_ps(d0 + 2 * (size_t)n, _mm_setzero_ps());
        _mm_storeu_ps(d0 + 2 * (size_t)n + 4, _mm_setzero_ps());
#endif
        (void)vend;
    }
}

#ifdef VW_SSE2
/* The camera mode's RGB premultiply without depth cue, SSE2: (r, g, b, n0)
 * x (cscale, cscale, cscale, 0) x (F_r, F_g, F_b, 0) + (0, 0, 0, alpha), the
 * middle factor from the premultiplication table, the last from the
 * shading table: one float per code where it serves the three channels
 * (`mono`, a constant in each caller), else (r, g, b, 0).  Returns the
 * voxels done. */
static inline __attribute__((always_inline)) int32_t
lit_rgb_sse2(const vw__composite_job *job, float *d, const uint8_t *vox, int32_t n, int mono)
{
    const __m128i z = _mm_setzero_si128();
    const float *prem = job->prem, *T = job->lit->tab;
#define LIT_F(q) (mono ? _mm_set1_ps(T[q]) : _mm_loadu_ps(T + 4 * (size_t)(q)))
    int32_t m = 0;
    /* two voxels per iteration, as the baked mode's premultiply: both
     * voxels' (r, g, b, n0) widened together */
    for (; m + 2 <= n; m += 2, vox += 12, d += 8) {
        uint32_t w0, w1;
        memcpy(&w0, vox, 4);
        memcpy(&w1, vox + 6, 4);
        __m128i b = _mm_unpacklo_epi8(
            _mm_unpacklo_epi32(_mm_cvtsi32_si128((int)w0), _mm_cvtsi32_si128((int)w1)), z);
        const float *t0 = prem + 8 * vox[5], *t1 = prem + 8 * vox[11];
        __m128 f0 = _mm_mul_ps(_mm_mul_ps(_mm_cvtepi32_ps(_mm_unpacklo_epi16(b, z)),
                                          _mm_load_ps(t0)),
                               LIT_F(vox[3] | vox[4] << 8));
        __m128 f1 = _mm_mul_ps(_mm_mul_ps(_mm_cvtepi32_ps(_mm_unpackhi_epi16(b, z)),
                                          _mm_load_ps(t1)),
                               LIT_F(vox[9] | vox[10] << 8));
        _mm_store_ps(d, _mm_add_ps(f0, _mm_load_ps(t0 + 4)));
        _mm_store_ps(d + 4, _mm_add_ps(f1, _mm_load_ps(t1 + 4)));
    }
    for (; m < n; m++, vox += 6, d += 4) {
        uint32_t w;
        memcpy(&w, vox, 4);
        __m128i x = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128((int)w), z), z);
        const float *t = prem + 8 * vox[5];
        __m128 f = _mm_mul_ps(_mm_mul_ps(_mm_cvtepi32_ps(x), _mm_load_ps(t)),
                              LIT_F(vox[3] | vox[4] << 8));
        _mm_storeu_ps(d, _mm_add_ps(f, _mm_load_ps(t + 4)));
    }
#undef LIT_F
    return m;
}
#endif

/* The camera mode's premultiply: n voxels from voxel i of scanline
 * `row`, each shaded for this view (vw__lit: c' = c cscale[a] F(code, d))
 * as it is decoded, so that each voxel row is shaded once however many
 * intermediate rows read it. */
static void premultiply_lit(const vw__composite_job *job, float *d, const uint8_t *vox,
                            int32_t n, int32_t i, long row)
{
    const vw__lit *L = job->lit;
    const float *cs = job->cscale, *al = job->alpha, *T = L->tab;
    const int vb = job->vb, cst = L->chstep;
    if (!L->cue) {
        int32_t m = 0;
        if (job->nc == 2) {
#ifdef VW_SSE2
            const __m128i lo8 = _mm_set1_epi32(0xff);
            for (; m + 4 <= n; m += 4, vox += 16, d += 8) {
                __m128 g = _mm_cvtepi32_ps(
                    _mm_and_si128(_mm_loadu_si128((const __m128i *)(const void *)vox), lo8));
                __m128 c = _mm_mul_ps(_mm_mul_ps(g, _mm_setr_ps(cs[vox[3]], cs[vox[7]],
                                                                cs[vox[11]], cs[vox[15]])),
                                      _mm_setr_ps(T[vox[1] | vox[2] << 8], T[vox[5] | vox[6] << 8],
                                                  T[vox[9] | vox[10] << 8],
                                                  T[vox[13] | vox[14] << 8]));
                __m128 a = _mm_setr_ps(al[vox[3]], al[vox[7]], al[vox[11]], al[vox[15]]);
                _mm_storeu_ps(d, _mm_unpacklo_ps(c, a));
                _mm_storeu_ps(d + 4, _mm_unpackhi_ps(c, a));
            }
#endif
            for (; m < n; m++, vox += 4, d += 2) {
                unsigned a = vox[3];
                d[0] = (float)vox[0] * cs[a] * T[vox[1] | vox[2] << 8];
                d[1] = al[a];
            }
        } else {
#ifdef VW_SSE2
            m = cst ? lit_rgb_sse2(job, d, vox, n, 0) : lit_rgb_sse2(job, d, vox, n, 1);
            vox += (size_t)m * 6;
            d += (size_t)m * 4;
#endif
            for (; m < n; m++, vox += 6, d += 4) {
                unsigned a = vox[5];
                const float *F = T + (size_t)L->stride * (vox[3] | vox[4] << 8);
                float k = cs[a];
                d[0] = (float)vox[0] * k * F[0];
                d[1] = (float)vox[1] * k * F[cst];
                d[2] = (float)vox[2] * k * F[2 * cst];
                d[3] = al[a];
            }
        }
        return;
    }
    /* depth along this view, linear in the voxel position */
    const size_t nj = job->ax->nj;
    const float d0 = (float)(job->cue_d0 + job->cue_step[1] * (double)((size_t)row % nj) +
                             job->cue_step[2] * (double)((size_t)row / nj));
    const float di = (float)job->cue_step[0], k1 = L->k1, k2 = L->k2;
    const int nch = job->nc == 2 ? 1 : 3, st = L->stride;
    for (int32_t m = 0; m < n; m++, vox += vb, d += job->nc) {
        unsigned a = vox[vb - 1];
        const float *F = T + st * (vox[nch] | vox[nch + 1] << 8);
        float cue = 1.0f / (k1 + k2 * (d0 + di * (float)(i + m)));
        float k = cs[a];
        for (int c = 0; c < nch; c++)
            d[c] = (float)vox[c] * k * (L->ka[c] + cue * F[c * cst]);
        d[nch] = al[a];
    }
}

/* Clears slot `l` (its decoded intervals back to zero) for scanline
 * `row`, whose runs and voxels start at *run and *vox. */
static DECODE_INLINE void line_start(const vw__composite_job *job, line *l, long row, const uint8_t **run,
                       const uint8_t **vox)
{
    const int nc = job->nc;
    vw__line_zero(l->buf, l->iv, l->niv, l->gap, nc);
    l->niv = 0;
    l->gap = 0;
    l->row = row;
    const vw__rle_axis *ax = job->ax;
    *run = ax->runs + ax->run_off[row];
    *vox = ax->vox + (size_t)ax->vox_off[row] * (size_t)job->vb;
    /* The same scanline of the next slice is decoded about one band's
     * slice later: waiting for its voxels was a third of decode()'s time.
     * Fetched now, they arrive while this slice is composited. */
    const long step = job->f->kstep * (long)ax->nj, nrows = (long)(ax->nj * ax->nk);
    long nrow = row + step;
    if (nrow >= 0 && nrow < nrows) {
        vw__prefetch_scanline(ax, nrow, job->vb);
        /* the offsets this needs next time, one slice further */
        if (nrow + step >= 0 && nrow + step < nrows) {
            __builtin_prefetch(ax->vox_off + nrow + step);
            __builtin_prefetch(ax->run_off + nrow + step);
        }
    }
}

/* Steps *i past a line's next transparent run (and zero-length voxel
 * runs, which split long transparent ones) and returns the length of the
 * voxel run after it, or -1 if the transparent run ends the line.  (A
 * line's last pair may be (transparent tail, 0): stopping at its end
 * first leaves the zero-length test to the rare split.) */
static DECODE_INLINE int32_t next_run(const uint8_t **run, int32_t *i, int32_t ni)
{
    for (;;) {
        *i += *(*run)++;
        if (*i >= ni)
            return -1;
        int32_t len = *(*run)++;
        if (len > 0)
            return len;
    }
}

/* Capping: the voxels of [i, i + len) in slot l's scanline within a
 * capping plane's band decoded again with the plane's normal code in
 * place of theirs (premultiply_lit on a copy), the planes from the last
 * to the first so that the first one's code stays, as in the ray
 * caster's vw__clip_cap_code. */
static void cap_run(const vw__composite_job *job, line *l, int32_t i, int32_t len,
                    const uint8_t *vox)
{
    const int vb = job->vb, nc = job->nc, at = nc == 2 ? 1 : 3; /* the code's bytes */
    const size_t nj = job->ax->nj;
    const double j = (double)((size_t)l->row % nj), k = (double)((size_t)l->row / nj);
    for (int c = job->nclip - 1; c >= 0; c--) {
        const vw__clip_cap *cp = &job->cap[c];
        if (!cp->code)
            continue;
        const double *h = job->clip[c];
        int32_t lo = i, hi = i + len;
        vw__clip_band(h[0], h[1] * j + h[2] * k + h[3], cp->w, &lo, &hi);
        uint8_t tmp[64 * 6];
        for (int32_t m = lo; m < hi; m += 64) {
            int32_t cnt = hi - m < 64 ? hi - m : 64;
            memcpy(tmp, vox + (size_t)(m - i) * vb, (size_t)cnt * vb);
            for (int32_t t = 0; t < cnt; t++) {
                tmp[t * vb + at] = (uint8_t)(cp->code & 255);
                tmp[t * vb + at + 1] = (uint8_t)(cp->code >> 8);
            }
            premultiply_lit(job, l->buf + (size_t)(m + 1) * nc, tmp, cnt, m, l->row);
        }
    }
}

/* Decodes the run of voxels [i, i + len) into slot `l` (clipped: the
 * job's clip planes are in use in this slice, capping among them; vend:
 * the end of the axis' voxels). */
static DECODE_INLINE void keep_run(const vw__composite_job *job, line *l, int32_t i, int32_t len,
                                   const uint8_t *vox, const uint8_t *vend, const int clipped)
{
    /* a run split by a 0-length gap, or a short gap: one interval */
    vw__line_add(l->iv, &l->niv, &l->gap, i, len, GAP);
    if (job->lit)
        premultiply_lit(job, l->buf + (size_t)(i + 1) * job->nc, vox, len, i, l->row);
    else
        premultiply(job, l->buf + (size_t)(i + 1) * job->nc, vox, len, vend);
    if (clipped && job->ncap > 0)
        cap_run(job, l, i, len, vox);
}

/* After the rejected run [*i, *i + len): steps past it and past the runs
 * that end at or before voxel `stop` (< ni) with a bare run-length walk
 * (on opaque stretches of noisy data, most runs). */
static DECODE_INLINE void skip_runs(const uint8_t **run, const uint8_t **vox, int32_t *i, int32_t len,
                             int32_t stop, int32_t ni, int vb)
{
    const uint8_t *r = *run;
    int32_t at = *i + len, nv = len; /* voxels skipped */
    /* stop < ni, so after one step at < ni: a next pair exists */
    if (at < ni)
        for (int32_t e; (e = at + r[0] + r[1]) <= stop; r += 2) {
            at = e;
            nv += r[1];
        }
    *run = r;
    *vox += (size_t)nv * vb;
    *i = at;
}

/* Decodes scanline `row` into slot `l`: only its runs that reach a live
 * (not yet opaque) pixel of the rows whose live bits are lvA / lvB (the
 * rows that read this line with the horizontal offset iu; NULL = not in
 * this band).  A run left out only feeds pixels that are opaque in both
 * rows, which are never visited again, so its voxels are never touched:
 * opaque regions cost a walk over the run lengths, as with Lacroute's
 * opaque-pixel links. */
static DECODE_INLINE void decode_body(const vw__composite_job *job, line *l, long row,
                                      const uint64_t *lvA, const uint64_t *lvB, int32_t iu,
                                      const int32_t clip[2], const int clipped)
{
    const vw__rle_axis *ax = job->ax;
    const int vb = job->vb;
    const uint8_t *run, *vox;
    line_start(job, l, row, &run, &vox);
    const uint8_t *vend = l->vend;
    int32_t i = 0, ni = (int32_t)ax->ni;
    /* The runs and the two rows' live pixels are walked together: `first`
     * is the first pixel live in either row at or after some earlier
     * run's start, so while it is >= this run's start it is still the
     * answer (no pixel changes during a decode); a long opaque stretch
     * costs one search, not one per run.  Once it is past the row's end,
     * no later run can reach a live pixel. */
    const int32_t W = (int32_t)ax->ni + iu + 1;
    /* With clip planes, the pixels the readers keep are [clip[0], clip[1]):
     * the others never turn opaque, so past clip[1] counts as the end */
    const int32_t Wk = clipped && clip[1] < W ? clip[1] : W;
    /* a row not in this band: the other one twice (at least one is) */
    const uint64_t *ra = lvA ? lvA : lvB, *rb = lvB ? lvB : lvA;
    int32_t first = -1;
    while (i < ni) {
        int32_t len = next_run(&run, &i, ni);
        if (len < 0)
            break;
        int32_t p = i + iu, q = i + len + iu + 1;
        int32_t a = i, b = i + len; /* the voxels decoded if the run is kept */
        if (clipped) {
            /* a run whose pixels the clip planes remove in every reader */
            if (p >= clip[1])
                break;
            if (q <= clip[0]) {
                vox += (size_t)len * vb;
                i += len;
                continue;
            }
            /* else only its part that reaches kept pixels (pixel u reads
             * voxels u - iu - 1 and u - iu) is tested and decoded */
            a = clip[0] - iu - 1 > i ? clip[0] - iu - 1 : i;
            b = clip[1] - iu < b ? clip[1] - iu : b;
            p = p < clip[0] ? clip[0] : p;
            q = q > clip[1] ? clip[1] : q;
        }
        if (first < p) {
            first = next_live2(ra, rb, p);
            if (first >= Wk)
                break;
        }
        if (first >= q) {
            /* no live pixel before `first` in either row: skip the runs
             * that end before it */
            skip_runs(&run, &vox, &i, len, first - iu - 1, ni, vb);
            continue;
        }
        keep_run(job, l, a, b - a, vox + (size_t)(a - i) * vb, vend, clipped);
        vox += (size_t)len * vb;
        i += len;
    }
}

/* The rows of a band that read a line (supersampled: up to 2 ss - 1 of
 * them): rows [r0, r1), their live bits at live + r * stride. */
typedef struct readers {
    const uint64_t *live;
    size_t stride;
    int r0, r1;
    int ssi; /* pixels per voxel along the scanline */
} readers;

/* floor(a / b) for b > 0 */
static inline int32_t floordiv32(int32_t a, int32_t b)
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/* decode() for the rows `rd`: a run is decoded if some pixel it reaches
 * is live in one of them.  first[r] plays la / lb's part for each row. */
static DECODE_INLINE void decode_rows_body(const vw__composite_job *job, line *l, long row,
                                           const readers *rd, int32_t iu,
                                           const int32_t clip[2], const int clipped)
{
    const vw__rle_axis *ax = job->ax;
    const int vb = job->vb;
    const uint8_t *run, *vox;
    line_start(job, l, row, &run, &vox);
    const uint8_t *vend = l->vend;
    int32_t i = 0, ni = (int32_t)ax->ni;
    /* voxels [a, b) reach pixels [iu + (a - 1) ssi + 1, iu + b ssi + 1)
     * (ssi = 1: [a + iu, b + iu + 1), as in decode) */
    const int32_t ssi = rd->ssi, W = iu + ni * ssi + 1;
    const int32_t Wk = clipped && clip[1] < W ? clip[1] : W; /* as in decode() */
    /* the voxels that reach the kept pixels [clip[0], clip[1]) */
    const int32_t va = clipped ? floordiv32(clip[0] - iu - 1, ssi) : 0,
                  vb_ = clipped ? -floordiv32(-(clip[1] - iu - 1), ssi) + 1 : ni;
    int32_t first[BAND];
    for (int r = rd->r0; r < rd->r1; r++)
        first[r] = -1;
    while (i < ni) {
        int32_t len = next_run(&run, &i, ni);
        if (len < 0)
            break;
        int32_t p = iu + (i - 1) * ssi + 1, q = iu + (i + len) * ssi + 1, lo = INT32_MAX;
        p = p < 0 ? 0 : p;
        int32_t a = i, b = i + len; /* the voxels decoded if the run is kept */
        if (clipped) {
            if (p >= clip[1])
                break;
            if (q <= clip[0]) {
                vox += (size_t)len * vb;
                i += len;
                continue;
            }
            a = va > i ? va : i;
            b = vb_ < b ? vb_ : b;
            p = p < clip[0] ? clip[0] : p;
            q = q > clip[1] ? clip[1] : q;
        }
        int keep = 0;
        for (int r = rd->r0; r < rd->r1 && !keep; r++) {
            if (first[r] < p)
                first[r] = next_live(rd->live + (size_t)r * rd->stride, p);
            keep = first[r] < q;
            lo = first[r] < lo ? first[r] : lo;
        }
        if (keep) {
            keep_run(job, l, a, b - a, vox + (size_t)(a - i) * vb, vend, clipped);
            vox += (size_t)len * vb;
            i += len;
        } else if (lo >= Wk) {
            break; /* every reader is opaque to the end */
        } else {
            /* runs ending at e <= (lo - iu - 1) / ssi reach no pixel >= lo */
            skip_runs(&run, &vox, &i, len, floordiv32(lo - iu - 1, ssi), ni, vb);
        }
    }
}

/* decode() and decode_rows() with and without clip planes: one source,
 * the planes' tests compiled out of the variants that have none (clip:
 * the pixels [clip[0], clip[1]) of the line's readers the planes keep). */
static void decode(const vw__composite_job *job, line *l, long row, const uint64_t *lvA,
                   const uint64_t *lvB, int32_t iu)
{
    decode_body(job, l, row, lvA, lvB, iu, NULL, 0);
}

static void decode_clip(const vw__composite_job *job, line *l, long row,
                        const uint64_t *lvA, const uint64_t *lvB, int32_t iu,
                        const int32_t clip[2])
{
    decode_body(job, l, row, lvA, lvB, iu, clip, 1);
}

static void decode_rows(const vw__composite_job *job, line *l, long row, const readers *rd,
                        int32_t iu)
{
    decode_rows_body(job, l, row, rd, iu, NULL, 0);
}

static void decode_rows_clip(const vw__composite_job *job, line *l, long row,
                             const readers *rd, int32_t iu, const int32_t clip[2])
{
    decode_rows_body(job, l, row, rd, iu, clip, 1);
}

/* Union of the pixel intervals touched by two lines' decoded voxel
 * intervals (voxel [a, b) reaches pixels [iu + (a - 1) ssi + 1,
 * iu + b ssi + 1): [a + iu, b + iu + 1) without supersampling).  Each
 * line's intervals end with a start of INT32_MAX (get_line), which is
 * never taken before a real one: one comparison picks the next interval. */
static DECODE_INLINE int merge(int32_t *out, const line *a, const line *b, int32_t iu, int32_t ssi)
{
    static const int32_t none[2] = { INT32_MAX, INT32_MAX };
    const int32_t *pa = a ? a->iv : none, *pb = b ? b->iv : none;
    const int cnt = (a ? a->niv : 0) + (b ? b->niv : 0);
    int n = 0;
    int32_t last = INT32_MIN; /* the end of the last output interval (lo >= 0) */
    for (int k = 0; k < cnt; k++) {
        const int32_t *t;
        if (pa[0] <= pb[0]) {
            t = pa;
            pa += 2;
        } else {
            t = pb;
            pb += 2;
        }
        int32_t lo = t[0], hi = t[1];
        if (ssi == 1) {
            lo += iu;
            hi += iu + 1;
        } else {
            lo = iu + (lo - 1) * ssi + 1;
            lo = lo < 0 ? 0 : lo; /* voxel 0 reaches back past pixel 0 */
            hi = iu + hi * ssi + 1;
        }
        if (lo <= last) {
            if (hi > last)
                out[2 * n - 1] = last = hi;
        } else {
            out[2 * n] = lo;
            out[2 * n + 1] = last = hi;
            n++;
        }
    }
    return n;
}

#ifndef VW_COMPOSITE_AVX2_BUILD /* the baseline's kernels and their choice */
#ifdef VW_SSE2
/* The baseline kernels (composite_span.h): RGB one pixel per vector, gray
 * two. */
#define SPAN_V __m128
#define SPAN_VW 4
#define SPAN_SET1 _mm_set1_ps
#define SPAN_ADD _mm_add_ps
#define SPAN_MUL _mm_mul_ps
#define SPAN_SUB _mm_sub_ps
#define SPAN_STORE _mm_storeu_ps
#define SPAN_LO(x) (x)

/* RGB: A, B and the image are 16-byte aligned (aligned loads fold into
 * the multiplies) */
#define SPAN_NAME span_rgb
#define SPAN_NC 4
#define SPAN_LOAD _mm_load_ps
#define SPAN_ALPHA(c) _mm_shuffle_ps(c, c, 0xff)
#define SPAN_MASK(c, e) ((unsigned)_mm_movemask_ps(_mm_cmpge_ps(c, e)))
#define SPAN_ALPHA_LANES 0x8u
#define SPAN_OPAQUE(m) ((m) >> 3)
#include "composite_span.h"
#undef SPAN_NAME
#undef SPAN_NC
#undef SPAN_LOAD
#undef SPAN_ALPHA
#undef SPAN_OPAQUE
#undef SPAN_ALPHA_LANES

#define SPAN_NAME span_gray
#define SPAN_NC 2
#define SPAN_LOAD _mm_loadu_ps
#define SPAN_ALPHA(c) _mm_shuffle_ps(c, c, 0xf5)
#define SPAN_ALPHA_LANES 0xau
#define SPAN_OPAQUE(m) vw__opaque2(m)
static inline unsigned vw__opaque2(unsigned m)
{
    return (m >> 1 & 1) | (m >> 2 & 2); /* lanes 1 and 3 */
}
#include "composite_span.h"
#else
/* Composites pixels [p, q) of one row from lines A (weight fv) and B
 * (weight 1 - fv), skipping opaque pixels by their live bits. */
static void span_nc(float *px, uint64_t *live, const float *A, const float *B, int32_t p,
                    int32_t q, int32_t iu, const float w[4], float early, int nc)
{
    for (int32_t u = p; u < q; u++) {
        u = vw__live_from(live, u);
        if (u >= q)
            break;
        const float *a = A + (size_t)(u - iu) * nc, *b = B + (size_t)(u - iu) * nc;
        float *d = px + (size_t)u * nc, t = 1.0f - d[nc - 1];
        for (int c = 0; c < nc; c++) {
            float v = w[0] * a[c] + w[1] * a[nc + c] + w[2] * b[c] + w[3] * b[nc + c];
            d[c] += t * v;
        }
        vw__live_clear(live, u, d[nc - 1] >= early);
    }
}

static void span_rgb(float *px, uint64_t *live, const float *A, const float *B, int32_t p,
                     int32_t q, int32_t iu, const float w[4], float early)
{
    span_nc(px, live, A, B, p, q, iu, w, early, 4);
}

static void span_gray(float *px, uint64_t *live, const float *A, const float *B, int32_t p,
                      int32_t q, int32_t iu, const float w[4], float early)
{
    span_nc(px, live, A, B, p, q, iu, w, early, 2);
}
#endif

#define SPAN_RGB span_rgb
#define SPAN_GRAY span_gray


/* span_rgb / span_gray for ssi pixels per voxel along the scanline
 * (vw__span_ss_fn in composite_span.h): pixel u (m = u - iu = q ssi + p,
 * m >= 0) samples between voxels i0 = q (p >= 1) or q - 1 (p = 0) and
 * i0 + 1, with the weights wt[p] of its phase (line A's lower voxel, A's
 * upper, B's lower, B's upper).  SPAN_SS names this build's: the
 * baseline's here, the AVX2 build's in composite_avx2.c. */
#ifdef VW_SSE2
/* The baseline: a pixel per vector, and with ssi = 2 two pixels (phases
 * 1 and 0 of one voxel pair) per group: gray in one vector, RGB in two
 * from the same four loads. */
#undef SPAN_NAME
#define SS_V __m128
#define SS_SET1 _mm_set1_ps

/* lanes (phase 1, phase 0) x (value, alpha) */
static inline void ss_weights_gray(__m128 *gw, const float (*wt)[4])
{
    for (int j = 0; j < 4; j++)
        gw[j] = _mm_setr_ps(wt[1][j], wt[1][j], wt[0][j], wt[0][j]);
}

static inline unsigned ss_group_gray(float *d, const float *a, const float *b, const __m128 *gw,
                                     __m128 one, __m128 e)
{
    __m128 x = _mm_loadu_ps(a), y = _mm_loadu_ps(b);
    __m128 v = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(gw[0], _mm_movelh_ps(x, x)),
                                                _mm_mul_ps(gw[1], _mm_movehl_ps(x, x))),
                                     _mm_mul_ps(gw[2], _mm_movelh_ps(y, y))),
                          _mm_mul_ps(gw[3], _mm_movehl_ps(y, y)));
    __m128 c = _mm_loadu_ps(d);
    c = _mm_add_ps(c, _mm_mul_ps(_mm_sub_ps(one, _mm_shuffle_ps(c, c, 0xf5)), v));
    _mm_storeu_ps(d, c);
    return (unsigned)_mm_movemask_ps(_mm_cmpge_ps(c, e));
}

#define SS_NAME ss_gray
#define SS_NC 2
#define SS_P 2
#define SS_WEIGHTS ss_weights_gray
#define SS_GROUP ss_group_gray
#define SS_ALPHA_LANES 0xau
#define SS_OPAQUE(m) vw__opaque2(m)
#include "composite_span.h"

/* gw[0..3] phase 1's weights, gw[4..7] phase 0's */
static inline void ss_weights_rgb(__m128 *gw, const float (*wt)[4])
{
    for (int j = 0; j < 4; j++) {
        gw[j] = _mm_set1_ps(wt[1][j]);
        gw[4 + j] = _mm_set1_ps(wt[0][j]);
    }
}

static inline __m128 ss_blend_rgb(const __m128 *w, __m128 a0, __m128 a1, __m128 b0, __m128 b1)
{
    return _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(w[0], a0), _mm_mul_ps(w[1], a1)),
                                 _mm_mul_ps(w[2], b0)),
                      _mm_mul_ps(w[3], b1));
}

static inline unsigned ss_group_rgb(float *d, const float *a, const float *b, const __m128 *gw,
                                    __m128 one, __m128 e)
{
    __m128 a0 = _mm_load_ps(a), a1 = _mm_load_ps(a + 4), b0 = _mm_load_ps(b),
           b1 = _mm_load_ps(b + 4);
    __m128 v0 = ss_blend_rgb(gw, a0, a1, b0, b1), v1 = ss_blend_rgb(gw + 4, a0, a1, b0, b1);
    __m128 c0 = _mm_load_ps(d), c1 = _mm_load_ps(d + 4);
    c0 = _mm_add_ps(c0, _mm_mul_ps(_mm_sub_ps(one, _mm_shuffle_ps(c0, c0, 0xff)), v0));
    c1 = _mm_add_ps(c1, _mm_mul_ps(_mm_sub_ps(one, _mm_shuffle_ps(c1, c1, 0xff)), v1));
    _mm_store_ps(d, c0);
    _mm_store_ps(d + 4, c1);
    return (unsigned)_mm_movemask_ps(_mm_cmpge_ps(c0, e)) |
           (unsigned)_mm_movemask_ps(_mm_cmpge_ps(c1, e)) << 4;
}

#define SS_NAME ss_rgb
#define SS_NC 4
#define SS_P 2
#define SS_WEIGHTS ss_weights_rgb
#define SS_GROUP ss_group_rgb
#define SS_ALPHA_LANES 0x88u
#define SS_OPAQUE(m) vw__opaque_rgb2(m)
#include "composite_span.h"
#undef SS_V
#undef SS_SET1

VW__SPAN_SS_BOTH(span_ss, ss_rgb, ss_gray)
#else
static void span_ss(float *px, uint64_t *live, const float *A, const float *B, int32_t p,
                    int32_t q, int32_t iu, int32_t ssi, const float (*wt)[4], int nc,
                    float early)
{
    for (int32_t u = p; u < q; u++) {
        u = vw__live_from(live, u);
        if (u >= q)
            break;
        int32_t m = u - iu, mq = m / ssi, ph = m - mq * ssi;
        size_t bi = (size_t)(ph == 0 ? mq : mq + 1) * nc; /* voxel i0 at i0 + 1 */
        const float *w = wt[ph];
        float *d = px + (size_t)u * nc, t = 1.0f - d[nc - 1];
        for (int c = 0; c < nc; c++) {
            float v = w[0] * A[bi + c] + w[1] * A[bi + nc + c] + w[2] * B[bi + c] +
                      w[3] * B[bi + nc + c];
            d[c] += t * v;
        }
        vw__live_clear(live, u, d[nc - 1] >= early);
    }
}
#endif
#define SPAN_SS span_ss

static const vw__span_kernels span_base = {
#ifdef VW_SSE2
    "sse2",
#else
    "c",
#endif
    NULL, span_ss, span_rgb, span_gray
};

/* The span kernels for this CPU: AVX2 where the build has them and the
 * CPU runs them, unless the environment asks for the baseline
 * (VOXWARP_SIMD=sse2; the tests compare both).  They give the same bits. */
const vw__span_kernels *vw__span_kernels_pick(void)
{
    const char *env = getenv("VOXWARP_SIMD");
    const vw__span_kernels *k = vw__span_avx2();
    if (env && *env && strcmp(env, "avx2") != 0)
        return &span_base;
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    if (k && __builtin_cpu_supports("avx2"))
        return k;
#endif
    (void)k;
    return &span_base;
}
#endif /* the baseline's kernels */

/* The slot holding scanline `row`, decoding it there if needed: scanline
 * R lives in slot R & 1, so the two lines a row reads (consecutive
 * scanlines) never share a slot, and the line a row reads second is
 * still there as the next row's first (a search of both slots mispredicted
 * about once per row, as the slot holding the line alternates). */
static DECODE_INLINE line *get_line(const vw__composite_job *job, scratch *s, long row,
                                    const uint64_t *lvA, const uint64_t *lvB, const readers *rd,
                                    int32_t iu, const int32_t clip[2], const int clipped)
{
    line *l = &s->ln[row & 1];
    if (l->row == row)
        return l;
    if (rd && clipped)
        decode_rows_clip(job, l, row, rd, iu, clip);
    else if (rd)
        decode_rows(job, l, row, rd, iu);
    else if (clipped)
        decode_clip(job, l, row, lvA, lvB, iu, clip);
    else
        decode(job, l, row, lvA, lvB, iu);
    l->iv[2 * l->niv] = INT32_MAX; /* merge()'s sentinel */
    return l;
}

/* The hull of the pixels [lo, hi) the clip planes keep (rowclip, per row
 * of the band) in the band's rows rd->r0 .. rd->r1 - 1: a line read by
 * those rows needs no voxel outside it. */
static void clip_readers(const int32_t (*rowclip)[2], const readers *rd, int32_t out[2])
{
    out[0] = INT32_MAX;
    out[1] = 0;
    for (int r = rd->r0; r < rd->r1; r++) {
        int32_t lo = rowclip[r][0], hi = rowclip[r][1];
        if (lo < hi) {
            out[0] = lo < out[0] ? lo : out[0];
            out[1] = hi > out[1] ? hi : out[1];
        }
    }
    if (out[0] >= out[1])
        out[0] = out[1] = 0;
}

/* vw__clip_span with fractional coverage along the row, for a plane
 * g(u) = a u + b <= 0 with a != 0 crossing the row at x (g(x) = 0; up:
 * a > 0, the kept pixels below x): pixel u's footprint [u - 1/2, u + 1/2]
 * keeps the fraction clamp(1/2 - g(u) / |a|, 0, 1).  The pixels with some
 * coverage are kept (*lo, *hi narrowed); cov[0] and cov[1] get the
 * coverage of the first and the last kept pixel (the plane's, where it
 * sets that end; the smaller where it ties), so that the cut edge is
 * placed within a pixel, not at a whole pixel's staircase.  cov[2],
 * cov[3]: the factor of the early-termination opacity at which that pixel
 * is done: its coverage (it holds that fraction of a kept pixel), or 1
 * where `grow` says that a pixel's coverage grows in the slices behind
 * (it may still become a whole kept pixel there). */
static inline void clip_span_cov(int up, double x, int grow, int32_t *lo, int32_t *hi,
                                 float cov[4])
{
    if (up) {
        double xc = x + 0.5; /* pixels u < xc have coverage xc - u */
        if (xc < *hi) {
            if (xc <= *lo) {
                *hi = *lo;
                return;
            }
            int32_t u = (int32_t)xc; /* the last kept pixel (coverage 0 if xc = u) */
            float c = (float)(xc - u);
            if (u + 1 < *hi || c < cov[1]) {
                *hi = u + 1;
                cov[1] = c;
                cov[3] = grow ? 1.0f : c;
            }
        }
    } else {
        double xc = x - 0.5; /* pixels u > xc have coverage u - xc */
        if (xc > *lo - 1) {
            if (xc >= *hi - 1) {
                *lo = *hi;
                return;
            }
            int32_t u = xc < *lo ? *lo : (int32_t)xc + 1; /* the first kept pixel */
            float c = (float)(u - xc);
            if (u > *lo || c < cov[0]) {
                *lo = u;
                cov[0] = c;
                cov[2] = grow ? 1.0f : c;
            }
        }
    }
}

/* Composites the kept row's edge pixel u, covered by the fraction cov of
 * its footprint: the pixel holds cov times what a fully kept one would,
 * C += (cov - A) v (exact for a plane parallel to the rays, where cov is
 * the same in every slice; nothing once A >= cov); it is done (skipped
 * by its live bit) at the opacity `early`.  ssi, wt: as in span_ss (ssi = 1:
 * wt[0] the row's weights). */
static void clip_edge(float *px, uint64_t *live, const float *A, const float *B, int32_t u,
                      int32_t iu, int32_t ssi, const float (*wt)[4], int nc, float early,
                      float cov)
{
    if (!vw__live_bit(live, u))
        return;
    int32_t m = u - iu, mq = m / ssi, ph = m - mq * ssi;
    size_t bi = (size_t)(ph == 0 ? mq : mq + 1) * nc;
    const float *w = wt[ph];
    float *d = px + (size_t)u * nc, t = cov - d[nc - 1];
    if (t > 0)
        for (int c = 0; c < nc; c++) {
            float v = w[0] * A[bi + c] + w[1] * A[bi + nc + c] + w[2] * B[bi + c] +
                      w[3] * B[bi + nc + c];
            d[c] += t * v;
        }
    vw__live_clear(live, u, d[nc - 1] >= early);
}

/* Whether pixel u lies in one of the n pixel intervals iv (merge()'s)
 * and in [lo, hi). */
static int in_spans(const int32_t *iv, int n, int32_t u, int32_t lo, int32_t hi)
{
    if (u < lo || u >= hi)
        return 0;
    for (int m = 0; m < n && iv[2 * m] <= u; m++)
        if (u < iv[2 * m + 1])
            return 1;
    return 0;
}

/* The edge pixels of a row's kept pixels [*clo, *chi) of coverage
 * cov[0], cov[1] < 1 (clip_span_cov): composited with clip_edge (done at
 * early cov[2], early cov[3]) where the row's spans (iv, n, within
 * [lo, hi)) reach them, and taken out of [*clo, *chi), which the span
 * kernels composite. */
#if defined(__GNUC__)
__attribute__((noinline)) /* off band()'s hot loop: rows with a live edge pixel are few */
#endif
static void clip_edges(float *px, uint64_t *live, const float *A, const float *B,
                       const int32_t *iv, int n, int32_t lo, int32_t hi, int32_t *clo,
                       int32_t *chi, const float cov[4], int32_t iu, int32_t ssi,
                       const float (*wt)[4], int nc, float early)
{
    const int one = *clo == *chi - 1; /* one kept pixel: both ends' coverage */
    float cl = one ? cov[0] * cov[1] : cov[0], ch = one ? 1 : cov[1];
    float tl = one ? cov[2] * cov[3] : cov[2], th = cov[3];
    if (cl < 1) {
        if (in_spans(iv, n, *clo, lo, hi))
            clip_edge(px, live, A, B, *clo, iu, ssi, wt, nc, early * tl, cl);
        ++*clo;
    }
    if (ch < 1) {
        --*chi;
        if (in_spans(iv, n, *chi, lo, hi))
            clip_edge(px, live, A, B, *chi, iu, ssi, wt, nc, early * th, ch);
    }
}

/* Whether a row's kept pixels [clo, chi) have a live edge pixel of
 * coverage cov[0], cov[1] < 1 (for clip_edges; an opaque one the span
 * kernels skip by its live bit, as clip_edge would). */
static inline int clip_edge_live(const uint64_t *live, int32_t clo, int32_t chi,
                                 const float cov[4])
{
    return (cov[0] < 1 && vw__live_bit(live, clo)) || (cov[1] < 1 && vw__live_bit(live, chi - 1));
}

/* Composites one slice into the band's rows; returns whether any row was
 * still live.  `clipped` (a constant at each call) says whether planes
 * cut this slice: without, their bookkeeping is compiled out. */
static DECODE_INLINE int slice_rows(vw__composite_job *job, const vw__span_fn span, scratch *s,
                                    const size_t begin, const int nrows, const long base,
                                    const int32_t iu, const int32_t jv, const int32_t ulo,
                                    const int32_t uhi, const double fo, const float (*w)[4],
                                    const float *fvp, const float *fw,
                                    const int32_t (*rowclip)[2], const float (*rowcov)[4],
                                    const int clipped)
{
    const vw_factor *f = job->f;
    const vw__rle_axis *ax = job->ax;
    const int nc = job->nc, ss = f->ss, ssi = f->ssi;
    const int32_t W = f->width;
    int live = 0;
    for (int r = 0; r < nrows; r++) {
        long v = (long)begin + r;
        uint64_t *lv = s->live + (size_t)r * vw__live_words((size_t)W);
        if (next_live(lv, 0) >= W)
            continue;
        live = 1;
        long j0, j1;
        int ph = 0;
        if (ss == 1) {
            j1 = v - jv;
            j0 = j1 - 1;
        } else {
            long jm = v - jv, jq = jm >= 0 ? jm / ss : -((-jm + ss - 1) / ss);
            ph = (int)(jm - jq * ss);
            j0 = ph == 0 ? jq - 1 : jq;
            j1 = j0 + 1;
        }
        if (j1 < 0 || j0 >= (long)ax->nj)
            continue;
        /* supersampled, a row samples only inside the voxel rows'
         * span [0, nj - 1], as the ray caster clips its rays to the
         * box of the voxel centers (one coarse row's fade past the
         * edge would be a band of several pixels); j0 has weight 0
         * only for ph = 0, fo = 0 */
        if (ss > 1 && (j1 >= (long)ax->nj || (j0 < 0 && (ph != 0 || fo != 0))))
            continue;
        /* the pixels [clo, chi) of this row the clip planes keep: its
         * spans are cut to them, so clipped pixels cost nothing */
        int32_t clo = 0, chi = W;
        if (clipped) {
            clo = rowclip[r][0];
            chi = rowclip[r][1];
            /* nothing kept, or every kept pixel opaque */
            if (clo >= chi || next_live(lv, clo) >= chi)
                continue;
        }
        int e0 = j0 < 0 || ax->vox_off[base + j0 + 1] == ax->vox_off[base + j0];
        int e1 = j1 >= (long)ax->nj || ax->vox_off[base + j1 + 1] == ax->vox_off[base + j1];
        if (e0 && e1)
            continue;
        /* line j0 is read by rows v - 1 (as B, already done) and v (as
         * A); line j1 by rows v (as B) and v + 1 (as A, still to come) */
        const uint64_t *nextlv = r + 1 < nrows ? lv + vw__live_words((size_t)W) : NULL;
        /* supersampled: line L is read by the rows with v - jv in
         * [(L - 1) ss + 1, (L + 1) ss] */
        readers ra, rb, *pa = NULL, *pb = NULL;
        if (ss > 1 || ssi > 1) {
            readers *rr[2] = { &ra, &rb };
            for (int t = 0; t < 2; t++) {
                long L = j0 + t, lo = jv + (L - 1) * ss + 1 - (long)begin,
                     hi = jv + (L + 1) * ss + 1 - (long)begin;
                rr[t]->live = s->live;
                rr[t]->stride = vw__live_words((size_t)W);
                rr[t]->r0 = lo < 0 ? 0 : (int)lo;
                rr[t]->r1 = hi > nrows ? nrows : (int)hi;
                rr[t]->ssi = ssi;
            }
            pa = &ra;
            pb = &rb;
        }
        /* the pixels of its readers the clip planes keep bound what a
         * line decodes */
        int32_t ca_[2] = { 0, 0 }, cb_[2] = { 0, 0 };
        if (clipped && pa) {
            clip_readers(rowclip, pa, ca_);
            clip_readers(rowclip, pb, cb_);
        } else if (clipped) {
            /* line j0's reader is this row (kept: [clo, chi)), j1's this
             * one and the next */
            ca_[0] = cb_[0] = clo;
            ca_[1] = cb_[1] = chi;
            if (nextlv && rowclip[r + 1][0] < rowclip[r + 1][1]) {
                cb_[0] = rowclip[r + 1][0] < clo ? rowclip[r + 1][0] : clo;
                cb_[1] = rowclip[r + 1][1] > chi ? rowclip[r + 1][1] : chi;
            }
        }
        line *la = e0 ? NULL : get_line(job, s, base + j0, lv, NULL, pa, iu, ca_, clipped);
        line *lb = e1 ? NULL : get_line(job, s, base + j1, nextlv, lv, pb, iu, cb_, clipped);
        /* ssi = 1 (the usual case) as a constant: merge()'s loop without the test */
        int np = ssi == 1 ? merge(s->piv, la, lb, iu, 1) : merge(s->piv, la, lb, iu, ssi);
        const float *A = la ? la->buf : s->zero, *B = lb ? lb->buf : s->zero;
        float *px = job->img + (size_t)v * job->stride;
        if (np > 0) {
            /* the pixels written, for resolving and warping: with planes,
             * within the row's kept ones */
            int32_t lo = s->piv[0], hi = s->piv[2 * np - 1];
            if (clipped) {
                lo = lo < clo ? clo : lo;
                hi = hi > chi ? chi : hi;
            }
            if (lo < hi || !clipped) {
                if (lo < job->row_lo[v])
                    job->row_lo[v] = lo;
                if (hi > job->row_hi[v])
                    job->row_hi[v] = hi > W ? W : hi;
            }
        }
        if (ssi > 1) {
            float wt[VW_SUPERSAMPLE_MAX][4];
            for (int p = 0; p < ssi; p++) {
                float fv = fvp[ph];
                wt[p][0] = fv * fw[p];
                wt[p][1] = fv * (1 - fw[p]);
                wt[p][2] = (1 - fv) * fw[p];
                wt[p][3] = (1 - fv) * (1 - fw[p]);
            }
            if (clipped && clip_edge_live(lv, clo, chi, rowcov[r]))
                clip_edges(px, lv, A, B, s->piv, np, ulo, uhi < W ? uhi : W, &clo, &chi,
                           rowcov[r], iu, ssi, (const float (*)[4])wt, nc, job->early);
            for (int m = 0; m < np; m++) {
                int32_t p = s->piv[2 * m], q = s->piv[2 * m + 1];
                p = p < ulo ? ulo : p;
                q = q > uhi ? uhi : q > W ? W : q;
                p = p < clo ? clo : p;
                q = q > chi ? chi : q;
                if (p < q)
                    SPAN_SS(px, lv, A, B, p, q, iu, ssi, (const float (*)[4])wt, nc,
                            job->early);
            }
            continue;
        }
        if (clipped && clip_edge_live(lv, clo, chi, rowcov[r]))
            clip_edges(px, lv, A, B, s->piv, np, 0, W, &clo, &chi, rowcov[r], iu, 1, w + ph,
                       nc, job->early);
        for (int m = 0; m < np; m++) {
            int32_t p = s->piv[2 * m], q = s->piv[2 * m + 1];
            if (q > W)
                q = W;
            if (clipped) {
                p = p < clo ? clo : p;
                q = q > chi ? chi : q;
                if (p >= q)
                    continue;
            }
            span(px, lv, A, B, p, q, iu, w[ph], job->early);
        }
    }
    return live;
}

/* slice_rows() for a slice the planes cut, a function of its own: inlined
 * into band_clip(), its registers would crowd the loop of the slices that
 * no plane cuts there */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int slice_rows_clip(vw__composite_job *job, const vw__span_fn span, scratch *s,
                           const size_t begin, const int nrows, const long base,
                           const int32_t iu, const int32_t jv, const int32_t ulo,
                           const int32_t uhi, const double fo, const float (*w)[4],
                           const float *fvp, const float *fw, const int32_t (*rowclip)[2],
                           const float (*rowcov)[4])
{
    return slice_rows(job, span, s, begin, nrows, base, iu, jv, ulo, uhi, fo, w, fvp, fw,
                      rowclip, rowcov, 1);
}

/* A band of rows [begin, end) through all slices; `planes` (a constant
 * at each call) says whether the job has clip planes at all: without,
 * the slices' loop exists once, without the planes' bookkeeping. */
static DECODE_INLINE void band_body(void *varg, size_t begin, size_t end, int worker,
                                    const int planes)
{
    vw__composite_job *job = varg;
    const vw_factor *f = job->f;
    const vw__rle_axis *ax = job->ax;
    const int nc = job->nc;
    const int32_t W = f->width;
    if (vw_ctx_interrupted(job->ctx)) {
        /* nothing written: vw__composite still reads these rows' spans */
        for (size_t v = begin; v < end; v++) {
            job->row_lo[v] = W;
            job->row_hi[v] = 0;
        }
        return;
    }
    scratch s;
    scratch_map(&s, job->scratch + (size_t)worker * job->scratch_bytes, ax->ni);
    s.ln[0].row = s.ln[1].row = -1; /* slots hold stale data: cleared here */
    s.ln[0].niv = s.ln[1].niv = 0;
    s.ln[0].gap = s.ln[1].gap = 0;
    s.ln[0].vend = s.ln[1].vend =
        ax->vox + (size_t)ax->vox_off[ax->nj * ax->nk] * (size_t)job->vb;
    memset(s.ln[0].buf, 0, (ax->ni + 2) * nc * sizeof(float));
    memset(s.ln[1].buf, 0, (ax->ni + 2) * nc * sizeof(float));
    memset(s.zero, 0, (ax->ni + 2) * nc * sizeof(float));
    int nrows = (int)(end - begin);
    for (int r = 0; r < nrows; r++) {
        vw__live_init(s.live + (size_t)r * vw__live_words((size_t)W), W);
        memset(job->img + (begin + r) * job->stride, 0, (size_t)W * nc * sizeof(float));
        job->row_lo[begin + r] = W;
        job->row_hi[begin + r] = 0;
    }
    const double kmax = (double)(f->nk - 1);
    /* per plane: along a ray (u, v fixed) its b (below) changes by db per
     * slice; the edge pixels' coverage grows behind where b falls (by
     * more than 2% of a pixel over the volume's depth) */
    int grow[VW_CLIP_MAX];
    for (int c = 0; planes && c < job->nclip; c++) {
        const double *h = job->clip[c];
        double db = (h[2] - h[0] * f->si - h[1] * f->sj) * (double)f->kstep;
        grow[c] = -db * (double)f->nk > 0.02 * fabs(h[0] / f->ssi);
    }
    long k = f->kfirst;
    for (size_t n = 0; n < f->nk; n++, k += f->kstep) {
        double ou = f->si * (double)k + f->ti, ov = f->sj * (double)k + f->tj;
        ou = ou < 0 ? 0 : ou > fabs(f->si) * kmax ? fabs(f->si) * kmax : ou;
        ov = ov < 0 ? 0 : ov > fabs(f->sj) * kmax ? fabs(f->sj) * kmax : ov;
        /* Row v samples the slice at voxel row y = (v - ss ov) / ss.  With
         * O = ss ov, jv = floor(O), fo = O - jv and v - jv = q ss + p
         * (0 <= p < ss): y = q + (p - fo) / ss, between voxel rows j0 and
         * j0 + 1, j0 = q (p >= 1) or q - 1 (p = 0), j0's weight
         * fv = 1 - (p - fo) / ss or fo / ss.  Each phase p has its own
         * weights, the same for the whole scanline.  ss = 1: p = 0, the
         * rows j0 = v - jv - 1, v - jv with weights fo, 1 - fo. */
        /* Columns likewise with ssi, IU = ssi ou: iu = floor(IU), fou =
         * IU - iu, and voxel i0's weight fw[p] for column phase p. */
        const int ss = f->ss, ssi = f->ssi;
        double IU = ssi * ou;
        int32_t iu = (int32_t)floor(IU);
        double fou = IU - iu;
        double O = ss * ov;
        int32_t jv = (int32_t)floor(O);
        double fo = O - jv;
        float fu = (float)(ou - iu);
        float w[VW_SUPERSAMPLE_MAX][4], fvp[VW_SUPERSAMPLE_MAX], fw[VW_SUPERSAMPLE_MAX];
        for (int p = 0; p < ss; p++) {
            float fv = (float)(p == 0 ? fo / ss : (ss - p + fo) / ss);
            fvp[p] = fv;
            w[p][0] = fv * fu;
            w[p][1] = fv * (1 - fu);
            w[p][2] = (1 - fv) * fu;
            w[p][3] = (1 - fv) * (1 - fu);
        }
        /* supersampled columns sample only inside [0, ni - 1], like the
         * rows: pixels [ulo, uhi) = iu + (fou > 0) .. iu + (ni - 1) ssi */
        int32_t ulo = 0, uhi = 0;
        if (ssi > 1) {
            for (int p = 0; p < ssi; p++)
                fw[p] = (float)(p == 0 ? fou / ssi : (ssi - p + fou) / ssi);
            ulo = iu + (fou > 0);
            uhi = iu + ((int32_t)ax->ni - 1) * ssi + 1;
        }
        /* clip planes: sample (u, v) of this slice sits at i' = u / ssi - ou,
         * j' = v / ss - ov, so plane n keeps ca[n] u + cb[n] + cv[n] v <= 0 */
        /* Planes that keep all of this band's part of the slice (a linear
         * function is largest at a corner) are left out; with none left,
         * the slice is composited as without planes.  The others give
         * each row its kept pixels rowclip[r] = [lo, hi). */
        int nact = 0;
        int32_t rowclip[BAND][2];
        float rowcov[BAND][4]; /* its first and last kept pixel's coverage (clip_span_cov) */
        for (int c = 0; planes && c < job->nclip; c++) {
            const double *h = job->clip[c];
            double a = h[0] / ssi, b = h[3] + h[2] * (double)k - h[0] * ou - h[1] * ov,
                   cv = h[1] / ss;
            /* a capping plane also where its band of capped voxels (a
             * voxel's reach beyond the kept samples) reaches the slice */
            /* (and where a pixel's footprint, half a pixel either side,
             * reaches past the plane: its coverage) */
            double g = b + fmax(0.0, a * W) + fmax(cv * (double)begin, cv * (double)end) +
                       0.5 * fabs(a) +
                       (job->cap[c].code ? job->cap[c].w + fabs(h[0]) + fabs(h[1]) : 0);
            if (g > 0) {
                /* the plane crosses row r at x0 + dx r (none: a plane along
                 * the rows, each kept or removed whole) */
                double x0 = a != 0 ? -(b + cv * (double)begin) / a : 0, dx = a != 0 ? -cv / a : 0;
                const int cross = isfinite(x0) && isfinite(dx);
                for (int r = 0; r < nrows; r++) {
                    if (nact == 0) {
                        rowclip[r][0] = 0, rowclip[r][1] = W;
                        rowcov[r][0] = rowcov[r][1] = 1;
                    }
                    if (cross && a != 0)
                        clip_span_cov(a > 0, x0 + dx * r, grow[c], &rowclip[r][0], &rowclip[r][1],
                                      rowcov[r]);
                    else if (b + cv * (double)(begin + r) > 0)
                        rowclip[r][0] = rowclip[r][1];
                }
                nact++;
            }
        }
        const long base = k * (long)ax->nj;
        const float (*wc)[4] = (const float (*)[4])w;
        const int32_t (*rc)[2] = (const int32_t (*)[2])rowclip;
        const float (*cc)[4] = (const float (*)[4])rowcov;
        /* this build's span kernels called directly (inlined where the
         * compiler sees fit): one copy of the slice loop per color */
        int live;
        if (nact > 0)
            live = slice_rows_clip(job, nc == 4 ? SPAN_RGB : SPAN_GRAY, &s, begin, nrows, base,
                                   iu, jv, ulo, uhi, fo, wc, fvp, fw, rc, cc);
        else if (nc == 4)
            live = slice_rows(job, SPAN_RGB, &s, begin, nrows, base, iu, jv, ulo, uhi, fo, wc,
                              fvp, fw, rc, cc, 0);
        else
            live = slice_rows(job, SPAN_GRAY, &s, begin, nrows, base, iu, jv, ulo, uhi, fo, wc,
                              fvp, fw, rc, cc, 0);
        if (!live)
            break;
    }
    for (size_t v = begin; v < end; v++)
        vw__resolve_row(job->fx, job->img + v * job->stride, nc, (long)v, job->row_lo[v],
                        job->row_hi[v]);
}

static void band(void *varg, size_t begin, size_t end, int worker)
{
    band_body(varg, begin, end, worker, 0);
}

static void band_clip(void *varg, size_t begin, size_t end, int worker)
{
    band_body(varg, begin, end, worker, 1);
}

#ifdef VW_COMPOSITE_AVX2_BUILD
const vw__band_fns *vw__band_avx2(void)
{
    static const vw__band_fns fns = { band, band_clip };
    return &fns;
}
#else
int vw__composite(vw__composite_job *job, int threads)
{
    /* per opacity byte: (cscale x3, 0) to multiply the voxel bytes by and
     * (0, 0, 0, alpha) to add (gray: (cscale, 0) and (0, alpha)) */
    VW__ALIGN16 float prem[256 * 8];
    for (int a = 0; a < 256; a++) {
        float *t = prem + 8 * a;
        int nc = job->nc;
        for (int c = 0; c < 4; c++) {
            t[c] = c < nc - 1 ? job->cscale[a] : 0.0f;
            t[4 + c] = c == nc - 1 ? job->alpha[a] : 0.0f;
        }
    }
    job->prem = prem;
    /* the band loop of the build whose span kernels vw__span_kernels_pick
     * chooses: the baseline's, or the AVX2 build's (composite_avx2.c) */
    vw_range_fn fn = job->nclip > 0 ? band_clip : band;
    const vw__band_fns *avx2 = vw__span_kernels_pick() == vw__span_avx2() ? vw__band_avx2() : NULL;
    if (avx2)
        fn = job->nclip > 0 ? avx2->clip : avx2->plain;
    int st = vw__parallel_for(job->ctx, threads, (size_t)job->f->height, BAND, fn, job);
    vw__fiximg_box(job->fx, job->row_lo, job->row_hi, job->f->width, job->f->height);
    return st;
}
#endif
