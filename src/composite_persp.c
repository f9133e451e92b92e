/* composite_persp.c - slice compositing for the perspective factorization
 * (factor_persp.c): equation 1 front to back, C += (1 - A) c',
 * A += (1 - A) a', over slices that are scaled as well as translated.
 *
 * A scaled slice has no single set of bilinear weights (the orthographic
 * compositor's premise): intermediate row v reads the two voxel rows
 * around j' = (v - ov) / s and pixel u the two voxels around
 * i' = (u - ou) / s, each pixel with its own weights.  As in the
 * orthographic compositor, work is split into bands of intermediate rows
 * that run through all slices front to back (each pixel's value depends
 * on nothing but the pixel, for any thread count), a voxel row is decoded
 * only along its non-transparent runs (opacity corrected and
 * premultiplied, into a zero-padded buffer) and reused by the next
 * intermediate rows that read it, and only the pixels those runs reach are
 * visited.  Pixels that reached the early-termination opacity are skipped
 * through per-row opaque-pixel links (Lacroute's skip structure), and a
 * voxel run is decoded only if some row that reads its line has a live
 * pixel within its reach: opaque regions cost a walk over run lengths. */
#include "persp.h"
#include "composite_span.h"

#include <math.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#define VW_SSE2 1
#endif
#if defined(__AVX2__) && defined(VW_SSE2)
#include <immintrin.h> /* the AVX2 build (composite_persp_avx2.c) */
#endif

#define BAND 24 /* intermediate rows per work item (16: 1.02-1.03x the CPU time) */
/* transparent gaps up to this long join the decoded intervals around them
 * (they hold zeros): fewer, longer spans */
#define GAP 16
/* voxels along a line sharing one opacity table (persp.h,
 * VW__PERSP_TABLES; the ratio changes slowly along a line: against
 * blocks of 16, 65.6 dB or more on 38 perspective renders, no pixel off
 * by more than 1 in 255, for 2.7 % fewer instructions on the
 * Marschner-Lobb phantom) */
#define TBLOCK 32

typedef struct pline {
    float *buf;  /* (ni + 2) * nc: voxel i at (i + 1) * nc, zero elsewhere */
    int32_t *iv; /* decoded voxel intervals [iv[2n], iv[2n + 1]) */
    int niv;
    int32_t gap; /* voxels between the intervals */
    long row;    /* scanline held (-1 none) */
} pline;

static size_t al16(size_t n) { return (n + 15) & ~(size_t)15; }

#ifndef VW_PERSP_AVX2_BUILD
size_t vw__pcomposite_scratch(size_t ni, int nc, size_t w)
{
    return 2 * (al16((ni + 2) * (size_t)nc * sizeof(float)) +
                al16((ni + 4) * sizeof(int32_t))) + 3 * al16((ni + 4) * sizeof(int32_t)) +
           al16(BAND * vw__live_words(w) * sizeof(uint64_t)) +
           al16((ni / TBLOCK + 1) * sizeof(double)) +
           al16((w + 1) * 2 * sizeof(int32_t)) /* the column cache, pcol */ + 16;
}
#endif

/* the rows' live pixels, as in the orthographic compositor (composite_span.h) */
#define next_live vw__next_live
#define live_bit vw__live_bit

/* vw__next_live for the union of n >= 1 rows' live pixels (rows at live +
 * r * stride): the first pixel at or after p live in any of them */
static inline int32_t next_live_rows(const uint64_t *live, size_t stride, int n, int32_t p)
{
    size_t t = (size_t)p >> 6;
    uint64_t m = ~UINT64_C(0) << (p & 63);
    for (;;) {
        uint64_t x = live[t];
        for (int r = 1; r < n; r++)
            x |= live[(size_t)r * stride + t];
        if ((x &= m) != 0)
            return (int32_t)(t * 64 + (size_t)__builtin_ctzll(x));
        m = ~UINT64_C(0);
        t++;
    }
}

/* Where a slice lies in the intermediate image: pixel column u samples
 * i' = (u - ou) / s (inv = 1 / s, ni the voxels per line, W the image
 * width).  The voxels' reaches below are computed where the decoder needs
 * them and the column samples kept in a cache per band and slice
 * (colcache), not in tables of every slice for the frame: those exceed
 * the caches on a large volume, and each band would wait for them slice
 * after slice. */
typedef struct pslice {
    double s, ou, inv, nid, Wd; /* nid = ni, Wd = W */
    int32_t ni, W;
} pslice;

/* The pixels a run of voxels [p, q) weighs on, samples i' in (p - 1, q):
 * within [reach_lo(p), reach_hi(q)), a bound that may take in a pixel
 * more at either end, where its samples weigh the run by zero or lie
 * outside it (the truncation in place of floor and ceil: the decoder
 * asks for two per run).  A wider bound changes no pixel: a run decoded
 * for a pixel it does not weigh on adds nothing to it, and a span over
 * such a pixel composites nothing. */
static inline int32_t reach_lo(const pslice *c, int32_t p)
{
    /* clamped before the truncation (minsd, maxsd: no branch) */
    double y = c->s * (double)(p - 1) + c->ou;
    y = y > 0 ? y : 0;
    return (int32_t)(y < c->Wd ? y : c->Wd);
}

/* (the truncation of y + 1 is at least ceil(y) for every y) */
static inline int32_t reach_hi(const pslice *c, int32_t q)
{
    double y = c->s * (double)q + c->ou + 1;
    y = y > 0 ? y : 0;
    return (int32_t)(y < c->Wd ? y : c->Wd);
}

/* reach_lo(p) and reach_hi(q) together, the same operations in the two
 * lanes of one vector (the same bounds; the compiler had turned the
 * scalar clamps into branches) */
static inline void reach(const pslice *c, int32_t p, int32_t q, int32_t *lo, int32_t *hi)
{
#ifdef VW_SSE2
    __m128d y = _mm_cvtepi32_pd(_mm_setr_epi32(p - 1, q, 0, 0));
    y = _mm_add_pd(_mm_mul_pd(_mm_set1_pd(c->s), y), _mm_set1_pd(c->ou));
    y = _mm_add_pd(y, _mm_setr_pd(0.0, 1.0));
    y = _mm_min_pd(_mm_max_pd(y, _mm_setzero_pd()), _mm_set1_pd(c->Wd));
    __m128i t = _mm_cvttpd_epi32(y);
    *lo = _mm_cvtsi128_si32(t);
    *hi = _mm_cvtsi128_si32(_mm_shuffle_epi32(t, 1));
#else
    *lo = reach_lo(c, p);
    *hi = reach_hi(c, q);
#endif
}

/* A voxel index q such that the voxels before it weigh on no pixel at or
 * after u: s (q' - 1) + ou < u for every q' <= q (one voxel of margin for
 * the rounding). */
static inline int32_t reach_before(const pslice *c, int32_t u)
{
    return (int32_t)(((double)u - c->ou) * c->inv) - 1;
}

/* Where pixel column u samples the slice: voxels i1 - 1 and i1 (buffer
 * positions i1 and i1 + 1), weight w1 on the second; the sample x clamped
 * to [-1, ni], past the last voxel fading toward the zero beyond it, as
 * before the first. */
static inline int32_t col_at(const pslice *c, int32_t u, float *w1)
{
    double x = ((double)u - c->ou) * c->inv;
    x = x < -1 ? -1 : x > c->nid ? c->nid : x;
    /* x >= -1: the truncation of x + 1 is floor(x) + 1 */
    int32_t i1 = (int32_t)(x + 1);
    i1 = i1 > c->ni ? c->ni : i1;
    *w1 = (float)(x + 1 - i1);
    return i1;
}

/* col_at of a pixel column, as the spans read it */
typedef struct pcol {
    int32_t i1;
    float w1;
} pcol;

/* cols[u] = col_at(c, u) for u in [a, b) */
static void fill_cols(pcol *cols, const pslice *c, int32_t a, int32_t b)
{
    int32_t u = a;
#ifdef VW_SSE2
    /* two columns at a time, col_at's operations in each lane */
    const __m128d ou = _mm_set1_pd(c->ou), inv = _mm_set1_pd(c->inv), nid = _mm_set1_pd(c->nid),
                  m1 = _mm_set1_pd(-1.0), one = _mm_set1_pd(1.0);
    /* (u, u + 1) as doubles, stepped by 2: exact */
    __m128d U = _mm_setr_pd((double)u, (double)u + 1);
    const __m128d two = _mm_set1_pd(2.0);
    for (; u + 2 <= b; u += 2, U = _mm_add_pd(U, two)) {
        __m128d x =
            _mm_add_pd(_mm_min_pd(_mm_max_pd(_mm_mul_pd(_mm_sub_pd(U, ou), inv), m1), nid), one);
        /* the truncation of min(x + 1, ni): col_at's clamp of i1 to ni */
        __m128i i = _mm_cvttpd_epi32(_mm_min_pd(x, nid));
        __m128 w = _mm_cvtpd_ps(_mm_sub_pd(x, _mm_cvtepi32_pd(i)));
        _mm_storeu_si128((__m128i *)(void *)(cols + u), _mm_unpacklo_epi32(i, _mm_castps_si128(w)));
    }
#endif
    for (; u < b; u++)
        cols[u].i1 = col_at(c, u, &cols[u].w1);
}

/* The columns of cols filled for the slice at hand: [lo, hi). */
typedef struct colcache {
    pcol *cols;
    int32_t lo, hi;
} colcache;

/* Makes cc hold the columns [p, q) (and those between them and the ones
 * it holds).  A band's rows read the same columns of a slice: computed
 * once, they stay in the first-level cache. */
static inline void need_cols(colcache *cc, const pslice *c, int32_t p, int32_t q)
{
    if (cc->lo >= cc->hi) {
        fill_cols(cc->cols, c, p, q);
        cc->lo = p;
        cc->hi = q;
        return;
    }
    if (p < cc->lo) {
        fill_cols(cc->cols, c, p, cc->lo);
        cc->lo = p;
    }
    if (q > cc->hi) {
        fill_cols(cc->cols, c, cc->hi, q);
        cc->hi = q;
    }
}

/* The band's rows that may read a line: rows [r0, r1) of the band, their
 * live bits at live + r * stride; the slice's geometry. */
typedef struct readers {
    const uint64_t *live;
    size_t stride;
    int r0;
    /* the rows' offset, row v samples j' = (v - ov) / s (get_line works
     * out which of the band's rows from r0 on read a line from it); the
     * band's rows starting at `begin`, `nrows` of them */
    double ov;
    long begin;
    int nrows;
    const pslice *ps;
    const double *di; /* per block of TBLOCK voxels: its center's i' - ei */
} readers;

#if defined(__GNUC__)
#define FORCE_INLINE inline __attribute__((always_inline))
#define NO_INLINE __attribute__((noinline))
#else
#define FORCE_INLINE inline
#define NO_INLINE
#endif

/* Decodes scanline `row` (voxel row j of slice k) into l: only its runs
 * that reach a live pixel of the reader rows [rd->r0, r1) (voxels [p, q)
 * weigh on pixels within [reach_lo(p), reach_hi(q))).  nc and lit are
 * constants in each caller below (the voxel loops' tests fold away). */
static FORCE_INLINE void decode_body(const vw__pcomposite_job *job, pline *l, long row, long j,
                                     long k, const readers *rd, int r1, const int nc,
                                     const int lit)
{
    const vw__rle_axis *ax = job->ax;
    const vw__pfactor *f = job->f;
    const int vb = job->vb, nch = nc - 1;
    vw__line_zero(l->buf, l->iv, l->niv, l->gap, nc);
    l->niv = 0;
    l->gap = 0;
    l->row = row;
    const uint8_t *run = ax->runs + ax->run_off[row];
    const uint8_t *vox = ax->vox + (size_t)ax->vox_off[row] * (size_t)vb;
    const int32_t ni = (int32_t)ax->ni;
    /* The same scanline of the next slice (or one next to it, the scale
     * changing from slice to slice) is decoded about one band's slice
     * later: waiting for its voxels was a fifth of the decoder's time on
     * ch2, for its runs a quarter on a CT. */
    const long step = f->kstep * (long)ax->nj, nrows = (long)(ax->nj * ax->nk);
    if (row + step >= 0 && row + step < nrows) {
        vw__prefetch_scanline(ax, row + step, vb);
        /* and the offsets of that one's next, one slice further */
        if (row + 2 * step >= 0 && row + 2 * step < nrows) {
            __builtin_prefetch(ax->vox_off + row + 2 * step);
            __builtin_prefetch(ax->run_off + row + 2 * step);
        }
    }
    const vw__lit *L = lit ? job->lit : NULL;
    const pslice *ps = rd->ps;
    /* the depth cue along this voxel row: d0 + di i */
    double d0 = L && L->cue ? job->cue_d0 + job->cue_step[1] * (double)j +
                                  job->cue_step[2] * (double)k
                            : 0;
    double qb, qc;
    vw__persp_line_q(f, (double)j, (double)k, &qb, &qc);
    const double qmin = f->qmin, qinv = f->qinv;
    /* the first pixel live in any reader at or after an earlier run's
     * start: still the answer while it is >= this run's (no pixel changes
     * during a decode) */
    int32_t first = INT32_MIN;
    /* the opacity tables of block cblk (a line's runs often share one) */
    int32_t cblk = -1;
    const float *al = job->tab, *cst = job->tab + 256, *t4 = job->tab4, *t2 = job->tab2;
#ifndef VW_SSE2
    (void)t4; /* the SIMD loops' tables */
    (void)t2;
#endif
    int32_t i = 0;
    while (i < ni) {
        i += *run++;
        if (i >= ni)
            break;
        int32_t len = *run++;
        if (len == 0)
            continue;
        int32_t u0, u1;
        reach(ps, i, i + len, &u0, &u1);
        if (first < u0) /* (no reader, which rounding might give: none live) */
            first = r1 > rd->r0 ? next_live_rows(rd->live + (size_t)rd->r0 * rd->stride,
                                                 rd->stride, r1 - rd->r0, u0)
                                : ps->W;
        const int32_t live = first;
        if (live >= u1) {
            if (live >= ps->W)
                break; /* every reader is opaque to the end */
            vox += (size_t)len * vb;
            i += len;
            /* the runs after it whose reach ends at or before `live`, the
             * first live pixel of every reader from here on, are rejected
             * too: skipped by a bare walk of the run lengths, without
             * asking the readers again */
            const int32_t qlim = reach_before(ps, live);
            while (i < ni) {
                int32_t i2 = i + run[0];
                if (i2 >= ni || i2 + run[1] > qlim)
                    break;
                i = i2 + run[1];
                vox += (size_t)run[1] * vb;
                run += 2;
            }
            continue;
        }
        vw__line_add(l->iv, &l->niv, &l->gap, i, len, GAP);
        float *d = l->buf + (size_t)(i + 1) * nc;
        /* the table of a voxel is that of its block of TBLOCK along the
         * line (the ratio hardly changes across it): a function of the
         * voxel alone, whatever run or band decodes it */
        for (int32_t m = 0; m < len;) {
            int32_t blk = (int32_t)((uint32_t)(i + m) / TBLOCK), e = (blk + 1) * TBLOCK - i;
            e = e < len ? e : len;
            if (blk != cblk) {
                double di = rd->di[blk];
                int t = (int)((qb + qc * di * di - qmin) * qinv);
                t = t < 0 ? 0 : t >= VW__PERSP_TABLES ? VW__PERSP_TABLES - 1 : t;
                al = job->tab + 512 * t;
                cst = al + 256;
                t4 = job->tab4 + 1024 * t;
                t2 = job->tab2 + 512 * t;
                cblk = blk;
            }
            if (!L && nc == 2) {
#ifdef VW_SSE2
                /* four (g, a) voxels from one 8-byte load, their alpha
                 * bytes made 1: (g, 1) x (cs, alpha), one 8-byte table load
                 * per voxel, the plain loop's products, the same bits */
                const __m128i z = _mm_setzero_si128(), g16 = _mm_set1_epi32(0xffff),
                              one = _mm_set1_epi32(0x10000);
#define T2(a) ((const double *)(const void *)(t2 + 2 * (size_t)(a)))
                for (; m + 4 <= e; m += 4, vox += 8, d += 8) {
                    __m128i x = _mm_unpacklo_epi8(
                        _mm_loadl_epi64((const __m128i *)(const void *)vox), z);
                    x = _mm_or_si128(_mm_and_si128(x, g16), one);
                    __m128 ta = _mm_castpd_ps(_mm_loadh_pd(_mm_load_sd(T2(vox[1])), T2(vox[3])));
                    __m128 tb = _mm_castpd_ps(_mm_loadh_pd(_mm_load_sd(T2(vox[5])), T2(vox[7])));
                    _mm_storeu_ps(d, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpacklo_epi16(x, z)), ta));
                    _mm_storeu_ps(d + 4, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpackhi_epi16(x, z)), tb));
                }
#undef T2
#endif
                for (; m < e; m++, vox += 2, d += 2) {
                    d[0] = (float)vox[0] * cst[vox[1]];
                    d[1] = al[vox[1]];
                }
                continue;
            }
            if (!L) {
#ifdef VW_SSE2
                /* (r, g, b, 1) x (cs, cs, cs, alpha), one table load: the
                 * plain loop's products (1 x alpha is alpha), the same
                 * bits */
                const __m128i z = _mm_setzero_si128(),
                              rgb = _mm_setr_epi16(-1, -1, -1, 0, -1, -1, -1, 0),
                              one = _mm_setr_epi16(0, 0, 0, 1, 0, 0, 0, 1);
                /* two voxels from one 8-byte load, their alpha bytes made
                 * 1; d is 16-byte aligned (voxel i at float (i + 1) * 4) */
                for (; m + 2 <= e; m += 2, vox += 8, d += 8) {
                    __m128i b = _mm_unpacklo_epi8(
                        _mm_loadl_epi64((const __m128i *)(const void *)vox), z);
                    b = _mm_or_si128(_mm_and_si128(b, rgb), one);
                    _mm_store_ps(d, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpacklo_epi16(b, z)),
                                               _mm_load_ps(t4 + 4 * (size_t)vox[3])));
                    _mm_store_ps(d + 4, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpackhi_epi16(b, z)),
                                                   _mm_load_ps(t4 + 4 * (size_t)vox[7])));
                }
                for (; m < e; m++, vox += 4, d += 4) {
                    uint32_t w;
                    memcpy(&w, vox, 4);
                    __m128i x = _mm_unpacklo_epi8(_mm_cvtsi32_si128((int)w), z);
                    x = _mm_unpacklo_epi16(_mm_or_si128(_mm_and_si128(x, rgb), one), z);
                    _mm_store_ps(d, _mm_mul_ps(_mm_cvtepi32_ps(x),
                                               _mm_load_ps(t4 + 4 * (size_t)vox[3])));
                }
#endif
                for (; m < e; m++, vox += 4, d += 4) {
                    float cs = cst[vox[3]];
                    d[0] = (float)vox[0] * cs;
                    d[1] = (float)vox[1] * cs;
                    d[2] = (float)vox[2] * cs;
                    d[3] = al[vox[3]];
                }
                continue;
            }
            for (; m < e; m++, vox += vb, d += nc) {
                unsigned a = vox[vb - 1];
                float cs = cst[a];
                d[nch] = al[a];
                const float *F = L->tab + (size_t)L->stride * (vox[nch] | vox[nch + 1] << 8);
                if (!L->cue) {
                    for (int c = 0; c < nch; c++)
                        d[c] = (float)vox[c] * cs * F[c * L->chstep];
                } else {
                    float cue = 1.0f / (L->k1 + L->k2 * (float)(d0 + job->cue_step[0] *
                                                                      (double)(i + m)));
                    for (int c = 0; c < nch; c++)
                        d[c] = (float)vox[c] * cs * (L->ka[c] + cue * F[c * L->chstep]);
                }
            }
        }
        i += len;
    }
}

static NO_INLINE void decode_gray(const vw__pcomposite_job *job, pline *l, long row, long j,
                                  long k, const readers *rd, int r1)
{
    decode_body(job, l, row, j, k, rd, r1, 2, 0);
}

static NO_INLINE void decode_rgb(const vw__pcomposite_job *job, pline *l, long row, long j,
                                 long k, const readers *rd, int r1)
{
    decode_body(job, l, row, j, k, rd, r1, 4, 0);
}

/* the camera mode's, gray or RGB */
static NO_INLINE void decode_lit(const vw__pcomposite_job *job, pline *l, long row, long j,
                                 long k, const readers *rd, int r1)
{
    decode_body(job, l, row, j, k, rd, r1, job->nc, 1);
}

/* The slot holding line j of slice k (decoding it, for the readers `rd`,
 * into the slot that is not `keep`), or NULL for an empty or missing
 * line. */
static FORCE_INLINE pline *get_line(const vw__pcomposite_job *job, pline ln[2], long j, long k,
                                     const pline *keep, const readers *rd)
{
    const vw__rle_axis *ax = job->ax;
    if (j < 0 || j >= (long)ax->nj)
        return NULL;
    long row = k * (long)ax->nj + j;
    if (ln[0].row == row)
        return &ln[0];
    if (ln[1].row == row)
        return &ln[1];
    if (ax->vox_off[row + 1] == ax->vox_off[row])
        return NULL;
    pline *l = &ln[0] == keep ? &ln[1] : &ln[0];
    double h = vw__ceil(rd->ps->s * (double)(j + 1) + rd->ov);
    int r1 = h < (double)(rd->begin + rd->nrows) ? (int)((long)h - rd->begin) : rd->nrows;
    if (job->lit)
        decode_lit(job, l, row, j, k, rd, r1);
    else if (job->nc == 2)
        decode_gray(job, l, row, j, k, rd, r1);
    else
        decode_rgb(job, l, row, j, k, rd, r1);
    return l;
}

/* The pixels [out[2n], out[2n + 1]) of a row that the decoded voxel
 * intervals of a and b reach in slice c. */
static int spans(int32_t *out, const pline *a, const pline *b, const pslice *c)
{
    int na = a ? a->niv : 0, nb = b ? b->niv : 0, ia = 0, ib = 0, n = 0;
    while (ia < na || ib < nb) {
        int32_t p, q;
        if (ib >= nb || (ia < na && a->iv[2 * ia] <= b->iv[2 * ib])) {
            p = a->iv[2 * ia];
            q = a->iv[2 * ia + 1];
            ia++;
        } else {
            p = b->iv[2 * ib];
            q = b->iv[2 * ib + 1];
            ib++;
        }
        int32_t u0, u1;
        reach(c, p, q, &u0, &u1);
        if (u0 >= u1)
            continue;
        if (n > 0 && u0 <= out[2 * n - 1]) {
            if (u1 > out[2 * n - 1])
                out[2 * n - 1] = u1;
        } else {
            out[2 * n] = u0;
            out[2 * n + 1] = u1;
            n++;
        }
    }
    return n;
}

#ifdef VW_SSE2
/* Gray pixels u and u + 1 at d (cols at c: theirs), each one's lanes the
 * operations of span()'s single pixel (the same bits); returns the
 * opacity-test mask of bits 1 (u) and 3 (u + 1). */
static FORCE_INLINE unsigned gray_pair(float *d, const float *A, const float *B, float wa,
                                       float wb, const pcol *c, float early)
{
    const float *a0 = A + (size_t)c[0].i1 * 2, *b0 = B + (size_t)c[0].i1 * 2;
    const float *a1 = A + (size_t)c[1].i1 * 2, *b1 = B + (size_t)c[1].i1 * 2;
    __m128 va = _mm_set1_ps(wa), vb = _mm_set1_ps(wb), one = _mm_set1_ps(1.0f);
    __m128 x0 = _mm_add_ps(_mm_mul_ps(va, _mm_loadu_ps(a0)), _mm_mul_ps(vb, _mm_loadu_ps(b0)));
    __m128 x1 = _mm_add_ps(_mm_mul_ps(va, _mm_loadu_ps(a1)), _mm_mul_ps(vb, _mm_loadu_ps(b1)));
    /* (i1, w1) of both: w1 of u in lanes 0, 1, of u + 1 in 2, 3 */
    __m128 cw = _mm_loadu_ps((const float *)(const void *)c);
    __m128 w1 = _mm_shuffle_ps(cw, cw, 0xf5), w0 = _mm_sub_ps(one, w1);
    __m128 v = _mm_add_ps(_mm_mul_ps(w0, _mm_movelh_ps(x0, x1)),
                          _mm_mul_ps(w1, _mm_movehl_ps(x1, x0)));
    __m128 cc = _mm_loadu_ps(d);
    __m128 t = _mm_sub_ps(one, _mm_shuffle_ps(cc, cc, 0xf5));
    cc = _mm_add_ps(cc, _mm_mul_ps(t, v));
    _mm_storeu_ps(d, cc);
    return (unsigned)_mm_movemask_ps(_mm_cmpge_ps(cc, _mm_set1_ps(early))) & 10;
}

/* gray_pair() of pixels u, u + 1 and of u + 2, u + 3 (bits 1, 3, 5, 7);
 * in the AVX2 build both pairs in the two halves of 256-bit vectors, the
 * same operations in each lane */
static FORCE_INLINE unsigned gray_quad(float *d, const float *A, const float *B, float wa,
                                       float wb, const pcol *c, float early)
{
#ifdef __AVX2__
    const __m256 va = _mm256_set1_ps(wa), vb = _mm256_set1_ps(wb), one = _mm256_set1_ps(1.0f);
#define LD2(P, k, l)                                                                      \
    _mm256_loadu2_m128((P) + (size_t)c[l].i1 * 2, (P) + (size_t)c[k].i1 * 2)
    __m256 x01 = _mm256_add_ps(_mm256_mul_ps(va, LD2(A, 0, 1)), _mm256_mul_ps(vb, LD2(B, 0, 1)));
    __m256 x23 = _mm256_add_ps(_mm256_mul_ps(va, LD2(A, 2, 3)), _mm256_mul_ps(vb, LD2(B, 2, 3)));
#undef LD2
    /* [x0 | x2] and [x1 | x3], then each pixel's first and second voxels */
    __m256d e = _mm256_castps_pd(_mm256_permute2f128_ps(x01, x23, 0x20)),
            o = _mm256_castps_pd(_mm256_permute2f128_ps(x01, x23, 0x31));
    __m256 lo = _mm256_castpd_ps(_mm256_unpacklo_pd(e, o)),
           hi = _mm256_castpd_ps(_mm256_unpackhi_pd(e, o));
    __m256 cw = _mm256_loadu_ps((const float *)(const void *)c);
    __m256 w1 = _mm256_shuffle_ps(cw, cw, 0xf5), w0 = _mm256_sub_ps(one, w1);
    __m256 v = _mm256_add_ps(_mm256_mul_ps(w0, lo), _mm256_mul_ps(w1, hi));
    __m256 cc = _mm256_loadu_ps(d);
    __m256 t = _mm256_sub_ps(one, _mm256_shuffle_ps(cc, cc, 0xf5));
    cc = _mm256_add_ps(cc, _mm256_mul_ps(t, v));
    _mm256_storeu_ps(d, cc);
    return (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(cc, _mm256_set1_ps(early), _CMP_GE_OQ)) &
           0xaa;
#else
    return gray_pair(d, A, B, wa, wb, c, early) | gray_pair(d + 4, A, B, wa, wb, c + 2, early) << 4;
#endif
}
#endif

/* Composites pixels [p, q) of one row: each live pixel u samples the
 * lines A (weight wa) and B (wb) at cols[u] (nc a constant at each call:
 * the channel loops unroll). */
static FORCE_INLINE void span(float *row, uint64_t *lv, const float *A, const float *B, float wa, float wb,
                 int32_t p, int32_t q, const pcol *cols, int nc, float early)
{
    for (int32_t u = p; u < q; u++) {
        u = vw__live_from(lv, u);
        if (u >= q)
            break;
        float *d = row + (size_t)u * nc;
#ifdef VW_SSE2
        if (nc == 2 && u + 3 < q && vw__live4(lv, u)) {
            /* four live pixels, two pairs, without testing their bits
             * one by one */
            unsigned op = gray_quad(d, A, B, wa, wb, cols + u, early);
            if (op)
                for (int k = 0; k < 4; k++)
                    vw__live_clear(lv, u + k, (int)(op >> (2 * k + 1) & 1));
            u += 3;
            continue;
        }
        if (nc == 2 && u + 1 < q && live_bit(lv, u + 1)) {
            unsigned op = gray_pair(d, A, B, wa, wb, cols + u, early);
            if (op) {
                vw__live_clear(lv, u, (int)(op >> 1 & 1));
                vw__live_clear(lv, u + 1, (int)(op >> 3 & 1));
            }
            u++;
            continue;
        }
#endif
        float w1 = cols[u].w1, w0 = 1 - w1;
        size_t o = (size_t)cols[u].i1 * nc;
        const float *a = A + o, *b = B + o;
        /* the rows' blend x = wa a + wb b of voxels i0 and i0 + 1, then
         * w0 x(i0) + w1 x(i0 + 1): the SSE2 lanes and the plain C below do
         * the same operations in the same order (the same bits) */
#ifdef VW_SSE2
        __m128 va = _mm_set1_ps(wa), vb = _mm_set1_ps(wb);
        if (nc == 2) {
            __m128 x = _mm_add_ps(_mm_mul_ps(va, _mm_loadu_ps(a)), _mm_mul_ps(vb, _mm_loadu_ps(b)));
            __m128 v = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(w0), x),
                                  _mm_mul_ps(_mm_set1_ps(w1), _mm_movehl_ps(x, x)));
            __m128 c = _mm_castpd_ps(_mm_load_sd((const double *)(const void *)d));
            __m128 t = _mm_sub_ps(_mm_set1_ps(1.0f), _mm_shuffle_ps(c, c, 0x55));
            _mm_storel_pi((__m64 *)(void *)d, _mm_add_ps(c, _mm_mul_ps(t, v)));
        } else {
            __m128 x0 = _mm_add_ps(_mm_mul_ps(va, _mm_loadu_ps(a)), _mm_mul_ps(vb, _mm_loadu_ps(b)));
            __m128 x1 = _mm_add_ps(_mm_mul_ps(va, _mm_loadu_ps(a + 4)),
                                   _mm_mul_ps(vb, _mm_loadu_ps(b + 4)));
            __m128 v = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(w0), x0), _mm_mul_ps(_mm_set1_ps(w1), x1));
            __m128 c = _mm_loadu_ps(d);
            __m128 t = _mm_sub_ps(_mm_set1_ps(1.0f), _mm_shuffle_ps(c, c, 0xff));
            _mm_storeu_ps(d, _mm_add_ps(c, _mm_mul_ps(t, v)));
        }
#else
        float t = 1 - d[nc - 1];
        for (int c = 0; c < nc; c++) {
            float x0 = wa * a[c] + wb * b[c], x1 = wa * a[nc + c] + wb * b[nc + c];
            d[c] += t * (w0 * x0 + w1 * x1);
        }
#endif
        vw__live_clear(lv, u, d[nc - 1] >= early);
    }
}

#if defined(VW_SSE2) && defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <immintrin.h>
#define VW_PERSP_AVX 1
/* span() for RGB with a 256-bit vector for the two voxels a pixel samples
 * in each line: the same operations per lane (AVX has no FMA), so the
 * same bits; run only where the CPU has AVX (vw__pcomposite). */
__attribute__((target("avx"))) static void span_rgb_avx(float *row, uint64_t *lv, const float *A,
                                                        const float *B, float wa, float wb,
                                                        int32_t p, int32_t q,
                                                        const pcol *cols, float early)
{
    const __m256 va = _mm256_set1_ps(wa), vb = _mm256_set1_ps(wb);
    const __m128 one = _mm_set1_ps(1.0f);
    for (int32_t u = p; u < q; u++) {
        u = vw__live_from(lv, u);
        if (u >= q)
            break;
        float *d = row + (size_t)u * 4;
        if (u + 1 < q && live_bit(lv, u + 1)) {
            /* pixels u and u + 1 together, each 128-bit half the
             * operations of the single pixel below (the same bits) */
            size_t o0 = (size_t)cols[u].i1 * 4, o1 = (size_t)cols[u + 1].i1 * 4;
            __m256 x0 = _mm256_add_ps(_mm256_mul_ps(va, _mm256_loadu_ps(A + o0)),
                                      _mm256_mul_ps(vb, _mm256_loadu_ps(B + o0)));
            __m256 x1 = _mm256_add_ps(_mm256_mul_ps(va, _mm256_loadu_ps(A + o1)),
                                      _mm256_mul_ps(vb, _mm256_loadu_ps(B + o1)));
            float w1a = cols[u].w1, w1b = cols[u + 1].w1;
            __m256 w1 = _mm256_setr_ps(w1a, w1a, w1a, w1a, w1b, w1b, w1b, w1b);
            __m256 w0 = _mm256_sub_ps(_mm256_set1_ps(1.0f), w1);
            __m256 v = _mm256_add_ps(_mm256_mul_ps(w0, _mm256_permute2f128_ps(x0, x1, 0x20)),
                                     _mm256_mul_ps(w1, _mm256_permute2f128_ps(x0, x1, 0x31)));
            __m256 c = _mm256_loadu_ps(d);
            __m256 t = _mm256_sub_ps(_mm256_set1_ps(1.0f), _mm256_shuffle_ps(c, c, 0xff));
            c = _mm256_add_ps(c, _mm256_mul_ps(t, v));
            _mm256_storeu_ps(d, c);
            /* the opacities tested in the register: a load of d[7] just
             * after the 256-bit store waits for it */
            unsigned op = (unsigned)_mm256_movemask_ps(
                              _mm256_cmp_ps(c, _mm256_set1_ps(early), _CMP_GE_OQ)) & 0x88;
            if (op) {
                vw__live_clear(lv, u, (int)(op >> 3 & 1));
                vw__live_clear(lv, u + 1, (int)(op >> 7 & 1));
            }
            u++;
            continue;
        }
        float w1 = cols[u].w1, w0 = 1 - w1;
        size_t o = (size_t)cols[u].i1 * 4;
        __m256 x = _mm256_add_ps(_mm256_mul_ps(va, _mm256_loadu_ps(A + o)),
                                 _mm256_mul_ps(vb, _mm256_loadu_ps(B + o)));
        __m128 v = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(w0), _mm256_castps256_ps128(x)),
                              _mm_mul_ps(_mm_set1_ps(w1), _mm256_extractf128_ps(x, 1)));
        __m128 c = _mm_loadu_ps(d);
        __m128 t = _mm_sub_ps(one, _mm_shuffle_ps(c, c, 0xff));
        c = _mm_add_ps(c, _mm_mul_ps(t, v));
        _mm_storeu_ps(d, c);
        vw__live_clear(lv, u, _mm_movemask_ps(_mm_cmpge_ps(c, _mm_set1_ps(early))) >> 3 & 1);
    }
}
#endif

static void band(void *varg, size_t begin, size_t end, int worker)
{
    vw__pcomposite_job *job = varg;
    const vw__pfactor *f = job->f;
    const vw__rle_axis *ax = job->ax;
    const int nc = job->nc;
    const int32_t W = f->width;
    for (size_t v = begin; v < end; v++) {
        memset(job->img + v * job->stride, 0, (size_t)W * nc * sizeof(float));
        job->row_lo[v] = W;
        job->row_hi[v] = 0;
    }
    if (vw_ctx_interrupted(job->ctx))
        return;
    char *mem = (char *)(((uintptr_t)(job->scratch + (size_t)worker * job->scratch_bytes) + 15) &
                         ~(uintptr_t)15);
    pline ln[2];
    size_t fl = al16((ax->ni + 2) * (size_t)nc * sizeof(float)),
           il = al16((ax->ni + 4) * sizeof(int32_t));
    for (int n = 0; n < 2; n++) {
        ln[n].buf = (float *)mem;
        memset(ln[n].buf, 0, fl);
        ln[n].iv = (int32_t *)(mem + fl);
        ln[n].niv = 0;
        ln[n].gap = 0;
        ln[n].row = -1;
        mem += fl + il;
    }
    int32_t *piv = (int32_t *)mem;
    uint64_t *live = (uint64_t *)(void *)(mem + 3 * il);
    const size_t lw = vw__live_words((size_t)W);
    double *di = (double *)(void *)(mem + 3 * il + al16(BAND * lw * sizeof(uint64_t)));
    for (size_t b = 0; b <= ax->ni / TBLOCK; b++)
        di[b] = (b + 0.5) * TBLOCK - 0.5 - f->eye[0];
    colcache cc = {
        .cols = (pcol *)(void *)((char *)di + al16((ax->ni / TBLOCK + 1) * sizeof(double)))
    };
    for (size_t r = 0; r < end - begin; r++)
        vw__live_init(live + r * lw, W);
    const double ej = f->eye[1], ek = f->eye[2];
    const float early = job->early;
    long k = f->kfirst;
    for (size_t n = 0; n < f->nk; n++, k += f->kstep) {
        double s = (f->kr - ek) / ((double)k - ek), inv = 1.0 / s;
        const pslice ps = { .s = s, .ou = f->eye[0] * (1 - s) - f->umin, .inv = inv,
                            .nid = (double)ax->ni, .Wd = (double)W, .ni = (int32_t)ax->ni, .W = W };
        double ov = ej * (1 - s) - f->vmin;
        cc.lo = cc.hi = 0;
        /* the band's rows that read a line (r0 set per row) */
        readers rd = { .live = live, .stride = lw, .ov = ov, .begin = (long)begin,
                       .nrows = (int)(end - begin), .ps = &ps, .di = di };
        /* rows whose samples j' lie in (-1, nj) */
        double vlo = vw__floor(ov - s) + 1, vhi = vw__ceil(s * (double)ax->nj + ov);
        long r0 = vlo > (double)begin ? (long)vlo : (long)begin;
        long r1 = vhi < (double)end ? (long)vhi : (long)end;
        for (long v = r0; v < r1; v++) {
            uint64_t *lv = live + (size_t)(v - (long)begin) * lw;
            if (next_live(lv, 0) >= W)
                continue;
            double y = ((double)v - ov) * inv, fj = vw__floor(y);
            long j0 = (long)fj;
            float wy = (float)(y - fj);
            rd.r0 = (int)(v - (long)begin);
            pline *la = get_line(job, ln, j0, k, NULL, &rd);
            pline *lb = get_line(job, ln, j0 + 1, k, la, &rd);
            if (!la && !lb)
                continue;
            int np = spans(piv, la, lb, &ps);
            if (np == 0)
                continue;
            if (piv[0] < job->row_lo[v])
                job->row_lo[v] = piv[0];
            if (piv[2 * np - 1] > job->row_hi[v])
                job->row_hi[v] = piv[2 * np - 1];
            need_cols(&cc, &ps, piv[0], piv[2 * np - 1]);
            /* a missing line reads as zero (the fade past the volume's
             * edge) */
            const float *A = la ? la->buf : NULL, *B = lb ? lb->buf : NULL;
            float wa = 1 - wy, wb = wy;
            if (!A) {
                A = B;
                wa = 0;
            }
            if (!B) {
                B = A;
                wb = 0;
            }
            float *row = job->img + (size_t)v * job->stride;
            for (int m = 0; m < np; m++) {
                if (nc == 2)
                    span(row, lv, A, B, wa, wb, piv[2 * m], piv[2 * m + 1], cc.cols, 2, early);
#ifdef VW_PERSP_AVX
                else if (job->avx)
                    span_rgb_avx(row, lv, A, B, wa, wb, piv[2 * m], piv[2 * m + 1], cc.cols, early);
#endif
                else
                    span(row, lv, A, B, wa, wb, piv[2 * m], piv[2 * m + 1], cc.cols, 4, early);
            }
        }
    }
    for (size_t v = begin; v < end; v++)
        vw__resolve_row(job->fx, job->img + v * job->stride, nc, (long)v, job->row_lo[v],
                        job->row_hi[v]);
}

#ifdef VW_PERSP_AVX2_BUILD
vw__pband_fn vw__pband_avx2(void)
{
    return band;
}
#else
int vw__pcomposite(vw__pcomposite_job *job, int threads)
{
    /* the AVX span and the AVX2 build of band() where the orthographic
     * compositor takes its AVX2 kernels (the CPU has them and
     * VOXWARP_SIMD does not ask for the baseline): the same bits either
     * way */
    job->avx = strcmp(vw__span_kernels_pick()->name, "avx2") == 0;
    vw__pband_fn fn = job->avx && vw__pband_avx2() ? vw__pband_avx2() : band;
    int st = vw__parallel_for(job->ctx, threads, (size_t)job->f->height, BAND, fn, job);
    vw__fiximg_box(job->fx, job->row_lo, job->row_hi, job->f->width, job->f->height);
    return st;
}
#endif
