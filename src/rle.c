/* rle.c - the run-length encoded classified volume (Lacroute and Levoy
 * 1994, section 4.1): one encoding per principal axis, so that whichever
 * axis a view picks, the compositor walks voxel scanlines in memory order
 * and jumps over transparent voxels by their run lengths.  Voxel data is
 * kept as the classified bytes (2 or 4 per voxel), so an encoding costs
 * those bytes plus about one run byte per run plus 8 bytes per scanline. */
#include "rle_build.h"

#include <string.h>

/* ---- the builder ----
 *
 * The encodings are built from z-slices delivered in increasing order,
 * so that nobody needs the dense classified volume (the precompute's
 * memory stays near the encodings' size), in two phases:
 *
 *  A. per slab of slices: one opacity bit per voxel (the mask, 1/16 of a
 *     gray classified volume) and the opaque voxels packed in memory
 *     order (x fastest: V), with the first voxel of each row (roff);
 *  B. per axis, from the mask and V alone: each scanline's run bytes and
 *     voxel count (a counting pass), their prefix sums (the exact sizes),
 *     then the runs and voxels (a filling pass).  The z axis's voxels in
 *     scanline order are V itself when its scanlines run along x.
 *
 * Every pass works on run boundaries, found 64 voxels at a time as the
 * set bits of mask ^ (mask shifted by one voxel along the scanline), not
 * voxel by voxel; only the voxel copy touches each opaque voxel.  A
 * scanline along x is one mask row.  Scanlines along y (a slice's
 * columns) and along z (crossing the slices) are "stacks": the scanlines
 * x = 0..nx-1 through a sequence of mask rows, whose boundaries are the
 * set bits of row p ^ row p-1; each scanline keeps the position of its
 * last boundary.  Work items (slices, or rows of stacks) write disjoint
 * scanlines, so the threads may take them in any order and the encoding
 * is the same for any thread count. */

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#define VW_SSE2 1
#endif

#define SLAB VW__RLE_SLAB

/* Bytes of one run of `len` voxels: runs over 255 are split by a
 * zero-length run of the other kind (255, 0, 255, 0, ..., rest). */
static inline size_t run_bytes(size_t len) { return len > 255 ? 1 + 2 * ((len - 1) / 255) : 1; }

static inline uint8_t *put_run(uint8_t *p, size_t len)
{
    while (len > 255) {
        p[0] = 255;
        p[1] = 0;
        p += 2;
        len -= 255;
    }
    *p++ = (uint8_t)len;
    return p;
}

static inline void copy_voxel(uint8_t *d, const uint8_t *s, int vb)
{
    if (vb == 2)
        memcpy(d, s, 2);
    else if (vb == 4)
        memcpy(d, s, 4);
    else
        memcpy(d, s, 6);
}

typedef struct bld {
    vw_ctx *ctx;
    size_t nx, ny, nz;
    size_t W;            /* 64-bit words per mask row */
    int vb, mb;          /* bytes per voxel; opacity bytes <= mb are transparent */
    uint64_t *mask;      /* row (y, z) at mask + (z ny + y) W; bit x = opaque */
    uint32_t *roff;      /* ny nz + 1: row (y, z)'s first voxel in V */
    uint8_t *V;          /* opaque voxels in memory order */
    size_t vcap;         /* bytes allocated for V */
    /* phase A */
    const uint8_t *slab; /* slices [k0, k0 + count) */
    size_t k0;
    /* phase B */
    vw__rle_axis *ax;
    size_t st[3];        /* scanline s = x st[0] + y st[1] + z st[2] */
    int write;           /* 0: counting (masking) pass, 1: filling (packing) pass */
    int adopt;           /* the axis's voxels are V itself */
    int perm[3][3];      /* each axis's i', j', k' */
    uint32_t *mark;      /* per worker, nx: a stack scanline's last boundary */
    size_t *rc;          /* per worker, nx: its run write cursor */
    uint8_t **vp;        /* per worker, nx: its voxel write cursor */
    uint64_t *planes;    /* per worker, 2 W PLANES: bit-sliced counters */
} bld;

#ifdef VW_SSE2
/* Opacity bits of 16 voxels at p (vb bytes each), opacity byte > mb. */
static inline unsigned alpha16(const uint8_t *p, int vb, __m128i thr)
{
    __m128i a;
    if (vb == 2) {
        __m128i v0 = _mm_srli_epi16(_mm_loadu_si128((const __m128i *)p), 8);
        __m128i v1 = _mm_srli_epi16(_mm_loadu_si128((const __m128i *)(p + 16)), 8);
        a = _mm_packus_epi16(v0, v1);
    } else {
        __m128i v0 = _mm_srli_epi32(_mm_loadu_si128((const __m128i *)p), 24);
        __m128i v1 = _mm_srli_epi32(_mm_loadu_si128((const __m128i *)(p + 16)), 24);
        __m128i v2 = _mm_srli_epi32(_mm_loadu_si128((const __m128i *)(p + 32)), 24);
        __m128i v3 = _mm_srli_epi32(_mm_loadu_si128((const __m128i *)(p + 48)), 24);
        a = _mm_packus_epi16(_mm_packs_epi32(v0, v1), _mm_packs_epi32(v2, v3));
    }
    /* unsigned a > mb as a signed comparison of both shifted by 128 */
    a = _mm_xor_si128(a, _mm_set1_epi8((char)0x80));
    return (unsigned)_mm_movemask_epi8(_mm_cmpgt_epi8(a, thr));
}
#endif

/* The mask of one voxel row (nx voxels at src); returns its opaque count. */
static size_t mask_row(const uint8_t *src, size_t nx, int vb, int mb, uint64_t *m)
{
    size_t count = 0;
#ifdef VW_SSE2
    const __m128i thr = _mm_set1_epi8((char)(mb ^ 0x80));
#endif
    for (size_t w = 0, x0 = 0; x0 < nx; w++, x0 += 64) {
        size_t len = nx - x0 < 64 ? nx - x0 : 64;
        const uint8_t *p = src + x0 * vb;
        uint64_t word = 0;
        size_t b = 0;
#ifdef VW_SSE2
        for (; vb <= 4 && b + 16 <= len; b += 16)
            word |= (uint64_t)alpha16(p + b * vb, vb, thr) << b;
#endif
        for (; b < len; b++)
            word |= (uint64_t)(p[b * vb + vb - 1] > mb) << b;
        m[w] = word;
        count += (size_t)__builtin_popcountll(word);
    }
    return count;
}

/* Copies n bytes (a run of voxels) and returns dst + n: most runs are a
 * few voxels, for which a library memcpy call costs more than the copy. */
static inline uint8_t *copy_run(uint8_t *dst, const uint8_t *src, size_t n)
{
    if (n > 32) {
        memcpy(dst, src, n);
        return dst + n;
    }
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
        memcpy(dst + i, src + i, 8);
    for (; i < n; i += 2)
        memcpy(dst + i, src + i, 2); /* n is even: 2 or 4 bytes per voxel */
    return dst + n;
}

/* Copies the opaque voxels of a row (mask m, nx voxels at src) to dst, run
 * by run. */
static void pack_row(const uint8_t *src, const uint64_t *m, size_t W, size_t nx, int vb,
                     uint8_t *dst)
{
    uint64_t carry = 0;
    size_t start = 0;
    int in = 0;
    for (size_t w = 0; w < W; w++) {
        uint64_t t = m[w] ^ ((m[w] << 1) | carry);
        carry = m[w] >> 63;
        while (t) {
            size_t p = w * 64 + (size_t)__builtin_ctzll(t);
            t &= t - 1;
            if (in) {
                dst = copy_run(dst, src + start * vb, (p - start) * vb);
            } else {
                start = p;
            }
            in ^= 1;
        }
    }
    if (in)
        copy_run(dst, src + start * vb, (nx - start) * vb);
}

/* Work item i (slice k0 + i of the slab): pass 0 masks its rows and counts
 * their opaque voxels into roff[row + 1]; pass 1 (roff now prefix sums)
 * packs their opaque voxels into V. */
static void slab_item(void *arg, size_t begin, size_t end, int worker)
{
    bld *B = arg;
    (void)worker;
    size_t rowbytes = B->nx * B->vb;
    for (size_t i = begin; i < end; i++)
        for (size_t y = 0; y < B->ny; y++) {
            size_t r = (B->k0 + i) * B->ny + y;
            const uint8_t *src = B->slab + (i * B->ny + y) * rowbytes;
            if (B->write == 0)
                B->roff[r + 1] = (uint32_t)mask_row(src, B->nx, B->vb, B->mb, B->mask + r * B->W);
            else if (B->roff[r + 1] > B->roff[r])
                pack_row(src, B->mask + r * B->W, B->W, B->nx, B->vb,
                         B->V + (size_t)B->roff[r] * B->vb);
        }
}

/* Phase A for slices [k0, k1) at slab. */
static int take_slab(bld *B, const uint8_t *slab, size_t k0, size_t k1, int nt)
{
    vw_ctx *ctx = B->ctx;
    B->slab = slab;
    B->k0 = k0;
    B->write = 0;
    vw__parallel_for(ctx, nt, k1 - k0, 1, slab_item, B);
    size_t total = B->roff[k0 * B->ny];
    for (size_t r = k0 * B->ny; r < k1 * B->ny; r++) {
        total += B->roff[r + 1];
        if (total > UINT32_MAX)
            return vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: more than %u "
                           "non-transparent voxels exceed the 32-bit index", UINT32_MAX);
        B->roff[r + 1] = (uint32_t)total;
    }
    size_t need = total * B->vb;
    if (need > B->vcap) {
        /* grow by half, or to the size this slab's rate predicts */
        size_t cap = B->vcap + B->vcap / 2, guess = need / k1 * B->nz;
        if (cap < guess)
            cap = guess;
        if (ctx->max_memory) {
            /* under a memory limit, grow no further than it leaves room */
            size_t used = atomic_load(&ctx->in_use);
            size_t room = ctx->max_memory > used + 4096 ? ctx->max_memory - used - 4096 : 0;
            if (cap - B->vcap > room)
                cap = B->vcap + room;
        }
        if (cap < need)
            cap = need;
        uint8_t *p = vw__realloc(ctx, B->V, cap);
        if (!p)
            return ctx->status;
        B->V = p;
        B->vcap = cap;
    }
    B->write = 1;
    vw__parallel_for(ctx, nt, k1 - k0, 1, slab_item, B);
    return VW_OK;
}

/* Run bytes of a scanline along x (mask row m) into runs (NULL: counted
 * only); returns their number. */
static size_t row_runs(const uint64_t *m, size_t W, size_t n, uint8_t *runs)
{
    size_t nb = 0, mark = 0;
    int odd = 0;
    uint64_t carry = 0;
    uint8_t *p = runs;
    for (size_t w = 0; w < W; w++) {
        uint64_t t = m[w] ^ ((m[w] << 1) | carry);
        carry = m[w] >> 63;
        while (t) {
            size_t q = w * 64 + (size_t)__builtin_ctzll(t);
            t &= t - 1;
            if (q == n)
                break; /* the end of a run reaching the end of the line */
            if (runs)
                p = put_run(p, q - mark);
            else
                nb += run_bytes(q - mark);
            mark = q;
            odd ^= 1;
        }
    }
    /* the last run reaches the end; a line ending transparent closes with
     * an empty non-transparent run, as every line is (transparent,
     * non-transparent) pairs */
    if (runs) {
        p = put_run(p, n - mark);
        if (!odd)
            *p++ = 0;
        return (size_t)(p - runs);
    }
    return nb + run_bytes(n - mark) + !odd;
}

/* Bit-sliced counters: plane i of a word holds bit i of 64 counters, so
 * one call adds a 0/1 to each of 64 scanlines' counts at once.  PLANES
 * bits count to 511. */
#define PLANES 9
/* Adds v (one bit per counter) through all np planes: a fixed trip count,
 * which is cheaper than stopping when the carry dies (a branch that the
 * CPU cannot predict). */
static inline void bs_add(uint64_t *c, uint64_t v, int np)
{
    for (int i = 0; i < np; i++) {
        uint64_t k = c[i] & v;
        c[i] ^= v;
        v = k;
    }
}

static inline unsigned bs_get(const uint64_t *c, int b)
{
    unsigned v = 0;
    for (int i = 0; i < PLANES; i++)
        v |= (unsigned)((c[i] >> b) & 1) << i;
    return v;
}

/* Run bytes of a scanline of n <= 256 voxels with nt boundaries, `opaque`
 * non-transparent voxels, the last one non-transparent or not: one byte
 * per run (a run ends at each boundary, the last at the end of the line,
 * and a line ending transparent gets the empty closing run), except that
 * a uniform line of 256 voxels is one run of 256, split into three bytes. */
static inline size_t short_line_bytes(size_t n, size_t nt, size_t opaque, int last)
{
    return nt + 1 + !last + (n == 256 && (opaque == 0 || opaque == 256) ? 2 : 0);
}

/* row_runs's count for n <= 256 voxels with `opaque` of them set. */
static size_t row_bytes_short(const uint64_t *m, size_t W, size_t n, size_t opaque)
{
    size_t nt = 0;
    uint64_t carry = 0;
    for (size_t w = 0; w < W; w++) {
        uint64_t t = m[w] ^ ((m[w] << 1) | carry);
        carry = m[w] >> 63;
        if (w == W - 1 && n % 64)
            t &= (UINT64_C(1) << (n % 64)) - 1; /* not the end of the line */
        nt += (size_t)__builtin_popcountll(t);
    }
    return short_line_bytes(n, nt, opaque, (int)((m[(n - 1) >> 6] >> ((n - 1) & 63)) & 1));
}

/* Work item z: the scanlines along x of slice z. */
static void rows_item(void *arg, size_t begin, size_t end, int worker)
{
    bld *B = arg;
    vw__rle_axis *ax = B->ax;
    (void)worker;
    for (size_t z = begin; z < end; z++)
        for (size_t y = 0; y < B->ny; y++) {
            size_t r = z * B->ny + y, s = y * B->st[1] + z * B->st[2];
            const uint64_t *m = B->mask + r * B->W;
            if (!B->write) {
                size_t opaque = B->roff[r + 1] - B->roff[r];
                ax->run_off[s] = (uint32_t)(B->nx <= 256 ? row_bytes_short(m, B->W, B->nx, opaque)
                                                         : row_runs(m, B->W, B->nx, NULL));
                ax->vox_off[s] = (uint32_t)opaque;
            } else {
                row_runs(m, B->W, B->nx, ax->runs + ax->run_off[s]);
                if (!B->adopt)
                    memcpy(ax->vox + (size_t)ax->vox_off[s] * B->vb,
                           B->V + (size_t)B->roff[r] * B->vb,
                           (size_t)(B->roff[r + 1] - B->roff[r]) * B->vb);
            }
        }
}

/* Appends the opaque voxels of a mask row (packed at src) to their
 * scanlines' voxel cursors vp[x]: the transpose at the heart of the
 * scanlines along y and z, one voxel at a time (vb a constant). */
static inline void scatter(uint8_t **vp, const uint64_t *m, size_t W, const uint8_t *src,
                           int vb)
{
    for (size_t w = 0; w < W; w++) {
        uint8_t **p = vp + w * 64;
        for (uint64_t bits = m[w]; bits; bits &= bits - 1) {
            int b = __builtin_ctzll(bits);
            copy_voxel(p[b], src, vb);
            p[b] += vb;
            src += vb;
        }
    }
}

/* The scanlines x = 0..nx-1 (scanline index sbase + x st[0]) through the
 * n mask rows row0 + p rstride, p = 0..n-1, of n voxels each. */
static void stack(bld *B, int worker, size_t row0, size_t rstride, size_t n, size_t sbase)
{
    vw__rle_axis *ax = B->ax;
    const size_t nx = B->nx, W = B->W, sx = B->st[0];
    const int vb = B->vb;
    uint32_t *mark = B->mark + (size_t)worker * nx;
    size_t *rc = B->rc + (size_t)worker * nx;
    uint8_t **vp = B->vp + (size_t)worker * nx;
    uint32_t *nr = ax->run_off + sbase, *nv = ax->vox_off + sbase;
    memset(mark, 0, nx * sizeof *mark);
    if (B->write)
        for (size_t x = 0; x < nx; x++) {
            rc[x] = nr[x * sx];
            vp[x] = ax->vox + (size_t)nv[x * sx] * vb;
        }
    const uint64_t *prev = NULL;
    for (size_t p = 0; p < n; p++) {
        size_t row = row0 + p * rstride;
        const uint64_t *m = B->mask + row * W;
        if (B->write && p + 2 < n) {
            /* across the slices, rows are far apart: fetch ahead */
            size_t ahead = row + 2 * rstride;
            __builtin_prefetch(B->mask + ahead * W);
            const uint8_t *a0 = B->V + (size_t)B->roff[ahead] * vb,
                          *a1 = B->V + (size_t)B->roff[ahead + 1] * vb;
            for (; a0 < a1; a0 += 64)
                __builtin_prefetch(a0);
        }
        for (size_t w = 0; w < W; w++) {
            uint64_t pw = prev ? prev[w] : 0, t = m[w] ^ pw;
            while (t) {
                int b = __builtin_ctzll(t);
                size_t x = w * 64 + (size_t)b, len = p - mark[x];
                t &= t - 1;
                if (B->write) {
                    rc[x] = (size_t)(put_run(ax->runs + rc[x], len) - ax->runs);
                } else {
                    nr[x * sx] += (uint32_t)run_bytes(len);
                    if ((pw >> b) & 1)
                        nv[x * sx] += (uint32_t)len;
                }
                mark[x] = (uint32_t)p;
            }
        }
        if (B->write && B->roff[row + 1] > B->roff[row]) {
            const uint8_t *src = B->V + (size_t)B->roff[row] * vb;
            if (vb == 2)
                scatter(vp, m, W, src, 2);
            else if (vb == 4)
                scatter(vp, m, W, src, 4);
            else
                scatter(vp, m, W, src, 6);
        }
        prev = m;
    }
    for (size_t x = 0; x < nx; x++) {
        int last = prev && ((prev[x >> 6] >> (x & 63)) & 1);
        size_t len = n - mark[x];
        if (B->write) {
            uint8_t *q = put_run(ax->runs + rc[x], len);
            if (!last)
                *q = 0;
        } else {
            nr[x * sx] += (uint32_t)(run_bytes(len) + !last);
            if (last)
                nv[x * sx] += (uint32_t)len;
        }
    }
}

/* stack()'s counting pass for n <= 256: boundaries and non-transparent
 * voxels counted for 64 scanlines at a time in bit-sliced counters. */
static void stack_count_short(bld *B, int worker, size_t row0, size_t rstride, size_t n,
                              size_t sbase)
{
    vw__rle_axis *ax = B->ax;
    const size_t nx = B->nx, W = B->W, sx = B->st[0];
    uint64_t *T = B->planes + (size_t)worker * W * 2 * PLANES, *O = T + W * PLANES;
    memset(T, 0, W * 2 * PLANES * sizeof *T);
    int np = 1; /* planes for counts up to n */
    while (np < PLANES && (size_t)1 << np <= n)
        np++;
    const uint64_t *prev = NULL;
    for (size_t p = 0; p < n; p++) {
        const uint64_t *m = B->mask + (row0 + p * rstride) * W;
        for (size_t w = 0; w < W; w++) {
            bs_add(T + w * PLANES, m[w] ^ (prev ? prev[w] : 0), np);
            bs_add(O + w * PLANES, m[w], np);
        }
        prev = m;
    }
    for (size_t x = 0; x < nx; x++) {
        size_t w = x >> 6;
        int b = (int)(x & 63);
        unsigned nt = bs_get(T + w * PLANES, b), opaque = bs_get(O + w * PLANES, b);
        ax->run_off[sbase + x * sx] =
            (uint32_t)short_line_bytes(n, nt, opaque, (int)((prev[w] >> b) & 1));
        ax->vox_off[sbase + x * sx] = opaque;
    }
}

/* Work item z: the scanlines along y of slice z. */
static void cols_item(void *arg, size_t begin, size_t end, int worker)
{
    bld *B = arg;
    for (size_t z = begin; z < end; z++)
        if (!B->write && B->ny <= 256)
            stack_count_short(B, worker, z * B->ny, 1, B->ny, z * B->st[2]);
        else
            stack(B, worker, z * B->ny, 1, B->ny, z * B->st[2]);
}

/* Work item y: the scanlines along z through row y of every slice. */
static void cross_item(void *arg, size_t begin, size_t end, int worker)
{
    bld *B = arg;
    for (size_t y = begin; y < end; y++)
        if (!B->write && B->nz <= 256)
            stack_count_short(B, worker, y, B->ny, B->nz, y * B->st[1]);
        else
            stack(B, worker, y, B->ny, B->nz, y * B->st[1]);
}

/* Phase B for principal axis c. */
static int build_axis(bld *B, vw_rle *r, int c, int nt)
{
    vw_ctx *ctx = B->ctx;
    vw__rle_axis *ax = &r->axis[c];
    const int *perm = B->perm[c];
    ax->ni = r->dim[perm[0]];
    ax->nj = r->dim[perm[1]];
    ax->nk = r->dim[perm[2]];
    size_t nlines = ax->nj * ax->nk;
    B->ax = ax;
    B->st[perm[0]] = 0;
    B->st[perm[1]] = 1;
    B->st[perm[2]] = ax->nj;
    /* along x, the z axis's scanlines are the rows of V in its order */
    B->adopt = perm[0] == 0 && perm[2] == 2;
    vw_range_fn fn = perm[0] == 0 ? rows_item : perm[0] == 1 ? cols_item : cross_item;
    size_t items = perm[0] == 2 ? B->ny : B->nz;
    ax->run_off = vw__calloc(ctx, nlines + 1, sizeof *ax->run_off);
    ax->vox_off = vw__calloc(ctx, nlines + 1, sizeof *ax->vox_off);
    if (!ax->run_off || !ax->vox_off)
        return ctx->status;
    /* runs of neighbouring items per chunk: neighbouring scanlines share
     * cache lines of the output, which two threads should not both write */
    size_t chunk = items / (8 * (size_t)nt) > 1 ? items / (8 * (size_t)nt) : 1;
    B->write = 0;
    vw__parallel_for(ctx, nt, items, chunk, fn, B);
    size_t ro = 0, vo = 0;
    for (size_t s = 0; s < nlines; s++) {
        size_t nr = ax->run_off[s], nv = ax->vox_off[s];
        ax->run_off[s] = (uint32_t)ro;
        ax->vox_off[s] = (uint32_t)vo;
        ro += nr;
        vo += nv;
        if (ro > UINT32_MAX)
            return vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: more than %u run bytes "
                           "exceed the 32-bit index", UINT32_MAX);
    }
    ax->run_off[nlines] = (uint32_t)ro;
    ax->vox_off[nlines] = (uint32_t)vo;
    ax->nruns = ro;
    ax->runs = vw__malloc(ctx, ro ? ro : 1);
    if (!ax->runs)
        return ctx->status;
    if (B->adopt) {
        ax->vox = B->V;
        B->V = NULL;
    } else if (!(ax->vox = vw__malloc(ctx, (vo ? vo : 1) * (size_t)B->vb))) {
        return ctx->status;
    }
    B->write = 1;
    vw__parallel_for(ctx, nt, items, chunk, fn, B);
    return VW_OK;
}

static int stream(bld *B, vw_rle *r, const vw__slice_src *src)
{
    vw_ctx *ctx = B->ctx;
    int nt = vw__threads(ctx, 0);
    size_t rows = B->ny * B->nz, slice = B->nx * B->ny * B->vb;
    size_t K = B->nz < SLAB ? B->nz : SLAB;
    uint8_t *buf = NULL;
    B->mask = vw__calloc(ctx, rows, B->W * sizeof *B->mask);
    B->roff = vw__calloc(ctx, rows + 1, sizeof *B->roff);
    B->mark = vw__calloc(ctx, (size_t)nt * B->nx, sizeof *B->mark);
    B->rc = vw__calloc(ctx, (size_t)nt * B->nx, sizeof *B->rc);
    B->vp = vw__calloc(ctx, (size_t)nt * B->nx, sizeof *B->vp);
    B->planes = vw__calloc(ctx, (size_t)nt * B->W * 2 * PLANES, sizeof *B->planes);
    if (!B->mask || !B->roff || !B->mark || !B->rc || !B->vp || !B->planes ||
        (!src->direct && !(buf = vw__calloc(ctx, K, slice))))
        return ctx->status;
    int st = VW_OK;
    for (size_t k0 = 0; k0 < B->nz && st == VW_OK; k0 += K) {
        size_t k1 = B->nz - k0 < K ? B->nz : k0 + K;
        const uint8_t *slab = NULL;
        if (vw_ctx_interrupted(ctx)) {
            st = vw__err(ctx, VW_ERR_INTERRUPTED, "interrupted at slice %zu of %zu", k0,
                         B->nz);
            break;
        }
        st = src->get(src->user, k0, k1, buf, &slab);
        if (st == VW_OK)
            st = take_slab(B, slab, k0, k1, nt);
    }
    vw__free(ctx, buf);
    if (st != VW_OK)
        return st;
    r->nvox = B->roff[rows];
    /* V to its exact size: it becomes the z axis's voxels */
    if (B->vcap > r->nvox * B->vb || !B->V) {
        size_t want = r->nvox ? r->nvox * B->vb : (size_t)B->vb;
        uint8_t *p = vw__realloc(ctx, B->V, want);
        if (!p)
            return ctx->status;
        B->V = p;
        B->vcap = want;
    }
    for (int c = 0; c < 3; c++)
        if ((st = build_axis(B, r, c, nt)) != VW_OK)
            return vw__err_prefix(ctx, "axis %d", c);
    return VW_OK;
}

int vw__rle_stream_perm(vw_ctx *ctx, vw_rle **out, const size_t dim[3],
                        const double spacing[3], int color, double min_opacity,
                        const vw__slice_src *src, const int perm[3][3])
{
    return vw__rle_stream_lit(ctx, out, dim, spacing, color, 0, min_opacity, src, perm);
}

int vw__rle_stream_lit(vw_ctx *ctx, vw_rle **out, const size_t dim[3], const double spacing[3],
                       int color, int lit, double min_opacity, const vw__slice_src *src,
                       const int perm[3][3])
{
    *out = NULL;
    if (color != 1 && color != 3)
        return vw__err(ctx, VW_ERR_ARG, "run-length encoding: color must be 1 or 3");
    if (!(min_opacity >= 0 && min_opacity <= 1))
        return vw__err(ctx, VW_ERR_ARG, "run-length encoding: minimum opacity %g is not in "
                       "0..1", min_opacity);
    size_t voxels, bytes;
    for (int a = 0; a < 3; a++)
        if (dim[a] < 1 || dim[a] > INT32_MAX / 4)
            return vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: dimension %zu is not in "
                           "1..%d", dim[a], INT32_MAX / 4);
    if (!vw__mul3(dim[0], dim[1], dim[2], &voxels) || !vw__mul(voxels, 4, &bytes))
        return vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: volume too large");
    vw_rle *r = vw__calloc(ctx, 1, sizeof *r);
    if (!r)
        return ctx->status;
    r->ctx = ctx;
    memcpy(r->dim, dim, sizeof r->dim);
    memcpy(r->spacing, spacing, sizeof r->spacing);
    r->color = color;
    r->lit = lit != 0;
    r->vbytes = color + 1 + (lit ? 2 : 0);
    r->min_byte = vw__opacity_threshold(min_opacity);
    bld B = { .ctx = ctx, .nx = dim[0], .ny = dim[1], .nz = dim[2], .W = (dim[0] + 63) / 64,
              .vb = r->vbytes, .mb = r->min_byte };
    for (int c = 0; c < 3; c++)
        if (perm)
            memcpy(B.perm[c], perm[c], sizeof B.perm[c]);
        else
            vw__axis_perm(c, spacing, B.perm[c]);
    int st = stream(&B, r, src);
    vw__free(ctx, B.mask);
    vw__free(ctx, B.roff);
    vw__free(ctx, B.V);
    vw__free(ctx, B.mark);
    vw__free(ctx, B.rc);
    vw__free(ctx, B.vp);
    vw__free(ctx, B.planes);
    if (st != VW_OK) {
        vw_rle_free(r);
        return vw__err_prefix(ctx, "run-length encoding");
    }
    *out = r;
    return VW_OK;
}

int vw__rle_stream(vw_ctx *ctx, vw_rle **out, const size_t dim[3], const double spacing[3],
                   int color, double min_opacity, const vw__slice_src *src)
{
    return vw__rle_stream_perm(ctx, out, dim, spacing, color, min_opacity, src, NULL);
}

void vw__rle_interleave(uint8_t *dst, const uint8_t *cls, const uint16_t *nrm, size_t n,
                        int color)
{
    for (size_t v = 0; v < n; v++, cls += color + 1) {
        for (int c = 0; c < color; c++)
            *dst++ = cls[c];
        *dst++ = (uint8_t)(nrm[v] & 255);
        *dst++ = (uint8_t)(nrm[v] >> 8);
        *dst++ = cls[color];
    }
}

static int lit_slices(void *user, size_t k0, size_t k1, uint8_t *buf, const uint8_t **out)
{
    const vw_classified *cv = user;
    size_t slice = cv->dim[0] * cv->dim[1];
    vw__rle_interleave(buf, cv->data + k0 * slice * (size_t)(cv->color + 1),
                       cv->normal + k0 * slice, (k1 - k0) * slice, cv->color);
    *out = buf;
    return VW_OK;
}

static int dense_slices(void *user, size_t k0, size_t k1, uint8_t *buf, const uint8_t **out)
{
    const vw_classified *cv = user;
    (void)k1;
    (void)buf;
    *out = cv->data + k0 * cv->dim[0] * cv->dim[1] * (size_t)(cv->color + 1);
    return VW_OK;
}

int vw_rle_build(vw_ctx *ctx, vw_rle **out, const vw_classified *cv, double min_opacity)
{
    *out = NULL;
    if (!cv || (cv->color != 1 && cv->color != 3) || !cv->data)
        return vw__err(ctx, VW_ERR_ARG, "run-length encoding: not a classified volume");
    if (cv->normal) {
        vw__slice_src lit = { lit_slices, (void *)cv, 0 };
        return vw__rle_stream_lit(ctx, out, cv->dim, cv->spacing, cv->color, 1, min_opacity,
                                  &lit, NULL);
    }
    vw__slice_src src = { dense_slices, (void *)cv, 1 };
    return vw__rle_stream(ctx, out, cv->dim, cv->spacing, cv->color, min_opacity, &src);
}

void vw_rle_free(vw_rle *r)
{
    if (!r)
        return;
    vw__rle_dense_free(r);
    for (int c = 0; c < 3; c++) {
        vw__free(r->ctx, r->axis[c].run_off);
        vw__free(r->ctx, r->axis[c].vox_off);
        vw__free(r->ctx, r->axis[c].runs);
        vw__free(r->ctx, r->axis[c].vox);
    }
    vw__free(r->ctx, r);
}

size_t vw_rle_bytes(const vw_rle *r, int axis)
{
    if (axis < 0 || axis > 2)
        return 0;
    const vw__rle_axis *ax = &r->axis[axis];
    return ax->nruns + r->nvox * (size_t)r->vbytes +
           2 * (ax->nj * ax->nk + 1) * sizeof(uint32_t);
}

size_t vw_rle_voxels(const vw_rle *r) { return r->nvox; }

void vw_rle_info(const vw_rle *rle, size_t dim[3], double spacing[3], int *color)
{
    if (dim)
        memcpy(dim, rle->dim, sizeof rle->dim);
    if (spacing)
        memcpy(spacing, rle->spacing, sizeof rle->spacing);
    if (color)
        *color = rle->color;
}

int vw_rle_decode(const vw_rle *r, int axis, vw_classified *out)
{
    vw_ctx *ctx = r->ctx;
    if (axis < 0 || axis > 2 || out->color != r->color || (r->lit && !out->normal) ||
        memcmp(out->dim, r->dim, sizeof r->dim) != 0)
        return vw__err(ctx, VW_ERR_ARG, "decoding a run-length encoding: bad axis or volume");
    const vw__rle_axis *ax = &r->axis[axis];
    int perm[3];
    vw__axis_perm(axis, r->spacing, perm);
    size_t st[3] = { 1, r->dim[0], r->dim[0] * r->dim[1] };
    int vb = r->vbytes, cb = r->color + 1;
    size_t count = r->dim[0] * r->dim[1] * r->dim[2];
    memset(out->data, 0, count * (size_t)cb);
    if (out->normal)
        memset(out->normal, 0, count * sizeof *out->normal);
    for (size_t k = 0; k < ax->nk; k++)
        for (size_t j = 0; j < ax->nj; j++) {
            size_t s = k * ax->nj + j;
            const uint8_t *run = ax->runs + ax->run_off[s];
            const uint8_t *vox = ax->vox + (size_t)ax->vox_off[s] * vb;
            size_t i = 0;
            for (int kind = 0; i < ax->ni; kind ^= 1) {
                size_t len = *run++;
                if (i + len > ax->ni)
                    return vw__err(ctx, VW_ERR_FORMAT, "decoding axis %d: scanline %zu "
                                   "overruns", axis, s);
                for (size_t n = 0; kind && n < len; n++) {
                    size_t off = (i + n) * st[perm[0]] + j * st[perm[1]] + k * st[perm[2]];
                    if (r->lit) {
                        memcpy(out->data + off * cb, vox, (size_t)r->color);
                        out->data[off * cb + r->color] = vox[vb - 1];
                        out->normal[off] = (uint16_t)(vox[r->color] | vox[r->color + 1] << 8);
                    } else {
                        memcpy(out->data + off * vb, vox, (size_t)vb);
                    }
                    vox += vb;
                }
                i += len;
            }
        }
    return VW_OK;
}
