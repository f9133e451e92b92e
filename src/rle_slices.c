/* rle_slices.c - denser encodings for oblique views: slices interpolated
 * between the voxel slices of one principal axis.
 *
 * Shear-warp takes one sample per voxel slice along each ray, so at an
 * oblique view its samples lie up to sqrt(3) voxels apart, while the ray
 * caster samples every smallest voxel spacing; along such rays the
 * compositing sum is a coarse quadrature of the ray integral.  Rendering a
 * volume with m - 1 slices interpolated between each pair of voxel slices
 * (and the opacity correction for the 1 / m step) closes most of that gap
 * without any change to the compositor: the denser encoding has exactly
 * the run-length layout and voxel format of the original one, so the
 * renderer just hands it to the compositor as a volume of spacing h / m
 * along k.  It is built per principal axis and count the first time a
 * view needs it and kept in the vw_rle, for every renderer of it. */
#include "rle_slices.h"

#include <math.h>
#include <string.h>
#include <time.h>

double vw__slices_ratio(const vw_factor *f, const double spacing[3])
{
    double l0 = vw__spacing_min(spacing);
    double ri = spacing[f->perm[0]] / l0, rj = spacing[f->perm[1]] / l0,
           rk = spacing[f->perm[2]] / l0;
    /* the same operations as sqrt(1 + si^2 + sj^2) when r = 1 */
    return sqrt(rk * rk + (f->si * ri) * (f->si * ri) + (f->sj * rj) * (f->sj * rj));
}

int vw__slices_pick(int setting, const vw_factor *f, const double spacing[3])
{
    if (f->nk < 2 || setting == 1)
        return 1;
    if (setting > 1)
        return setting;
    double q = vw__slices_ratio(f, spacing);
    if (!(q > VW__SLICES_BOUND))
        return 1;
    int m = (int)ceil(q / VW__SLICES_BOUND);
    return m < VW__SLICES_AUTO_MAX ? m : VW__SLICES_AUTO_MAX;
}

void vw__rle_axis_free(const vw_rle *rle, vw__rle_axis *ax)
{
    vw__free(rle->ctx, ax->run_off); /* vox_off is in the same block */
    vw__free(rle->ctx, ax->runs);
    vw__free(rle->ctx, ax->vox);
    memset(ax, 0, sizeof *ax);
}

/* Would `size` more bytes stay within c's limit (and its budget's)? */
static int fits(const vw_ctx *c, size_t size)
{
    for (; c; c = c->budget) {
        size_t total;
        if (c->max_memory && (!vw__add(atomic_load(&c->in_use), size, &total) ||
                              total > c->max_memory))
            return 0;
    }
    return 1;
}

/* A block of a denser encoding: allocated from the vw_rle's context, which
 * frees it with the vw_rle, within the limits of both that context and
 * the building renderer's; the error goes to ctx (the renderer's) and the
 * vw_rle's context keeps its own. */
static void *encoding_block(vw_ctx *ctx, const vw_rle *rle, size_t size)
{
    if (vw__check_budget(ctx, size, "intermediate slices") != VW_OK)
        return NULL;
    void *p = vw__malloc_optional(rle->ctx, size);
    if (!p && !fits(rle->ctx, size))
        vw__err(ctx, VW_ERR_LIMIT, "intermediate slices need %zu bytes, which exceeds the "
                "memory limit of the run-length encoding's context", size);
    else if (!p)
        vw__err(ctx, VW_ERR_NOMEM, "out of memory allocating %zu bytes of intermediate slices",
                size);
    return p;
}

size_t vw__rle_axis_bytes(const vw__rle_axis *ax, int vb)
{
    if (!ax->run_off)
        return 0;
    size_t lines = ax->nj * ax->nk;
    return ax->nruns + (size_t)ax->vox_off[lines] * (size_t)vb +
           2 * (lines + 1) * sizeof(uint32_t);
}

/* Scanline s of ax as ni voxels of vb bytes, transparent ones zero;
 * *first and *end bound its non-transparent voxels (ni and 0 if none). */
static void decode_line(const vw__rle_axis *ax, size_t s, int vb, uint8_t *dst, size_t *first,
                        size_t *end)
{
    memset(dst, 0, ax->ni * (size_t)vb);
    const uint8_t *run = ax->runs + ax->run_off[s];
    const uint8_t *vox = ax->vox + (size_t)ax->vox_off[s] * vb;
    size_t i = 0;
    *first = ax->ni;
    *end = 0;
    for (int kind = 0; i < ax->ni; kind ^= 1) {
        size_t len = *run++;
        if (kind && len) {
            memcpy(dst + i * vb, vox, len * (size_t)vb);
            vox += len * (size_t)vb;
            if (i < *first)
                *first = i;
            *end = i + len;
        }
        i += len;
    }
}

/* Writes one run length at r (runs over 255 split by zero-length runs
 * of the other kind, as the builder writes them; r NULL: counts only);
 * returns the bytes it takes. */
static size_t put_run(uint8_t *r, size_t len)
{
    size_t n = len > 255 ? 1 + 2 * ((len - 1) / 255) : 1;
    if (r) {
        while (len > 255) {
            *r++ = 255;
            *r++ = 0;
            len -= 255;
        }
        *r = (uint8_t)len;
    }
    return n;
}

/* Unit normal of a code, or 0 for code 0 ("no gradient"). */
static void unit_normal(uint16_t q, float n[3])
{
    if (!q) {
        n[0] = n[1] = n[2] = 0;
        return;
    }
    vw__normal_cell(q & 255, q >> 8, n);
    float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int a = 0; a < 3; a++)
        n[a] /= l;
}

/* The opacity byte of the voxel interpolated between opacity bytes a0
 * and a1 at weight t of a1, 0 when transparent.  (1 - t) a0 + t a1
 * rounds to at most the larger byte: both transparent (as between most
 * of two scanlines), it is too. */
static inline int lerp_alpha(int a0, int a1, float t, int min_byte)
{
    if (a0 <= min_byte && a1 <= min_byte)
        return 0;
    float a = (1.0f - t) * (float)a0 + t * (float)a1;
    int ab = (int)(a + 0.5f);
    return ab > min_byte ? ab : 0;
}

/* The rest of that voxel between p0 and p1, whose opacity byte
 * lerp_alpha gave as ab (non-zero), into d. */
static void lerp_voxel(const vw_rle *rle, const uint8_t *p0, const uint8_t *p1, float t, int ab,
                       uint8_t *d)
{
    int vb = rle->vbytes, nc = rle->color;
    float a0 = p0[vb - 1], a1 = p1[vb - 1];
    float w0 = (1.0f - t) * a0, w1 = t * a1, a = w0 + w1;
    for (int ch = 0; ch < nc; ch++) {
        float c = (w0 * p0[ch] + w1 * p1[ch]) / a;
        int cb = (int)(c + 0.5f);
        d[ch] = (uint8_t)(cb > 255 ? 255 : cb);
    }
    if (rle->lit) {
        float n0[3], n1[3];
        unit_normal((uint16_t)(p0[nc] | p0[nc + 1] << 8), n0);
        unit_normal((uint16_t)(p1[nc] | p1[nc + 1] << 8), n1);
        uint16_t q = vw__normal_code(w0 * n0[0] + w1 * n1[0], w0 * n0[1] + w1 * n1[1],
                                     w0 * n0[2] + w1 * n1[2]);
        d[nc] = (uint8_t)(q & 255);
        d[nc + 1] = (uint8_t)(q >> 8);
    }
    d[vb - 1] = (uint8_t)(ab > 255 ? 255 : ab);
}

/* The interpolated scanline at t between decoded lines l0 and l1, whose
 * non-transparent voxels all lie in [lo, hi): its run bytes (*nr) and
 * voxels (*nv), written at runs and vox unless they are NULL (the
 * counting pass, which looks at the opacities only).  alpha: lerp_alpha
 * at t for every pair of opacity bytes, a0 * 256 + a1. */
static void lerp_line(const vw_rle *rle, const uint8_t *alpha, const uint8_t *l0,
                      const uint8_t *l1, size_t ni, size_t lo, size_t hi, float t, uint8_t *runs,
                      uint8_t *vox, size_t *nr, size_t *nv)
{
    int vb = rle->vbytes, write = runs != NULL, ab = 0;
    const uint8_t *o0 = l0 + vb - 1, *o1 = l1 + vb - 1; /* opacity bytes */
    uint8_t *d = vox;
    size_t i = 0, r = 0, v = 0;
    while (i < ni) {
        /* a transparent run (all of [0, lo) and [hi, ni)), then a
         * non-transparent one */
        size_t start = i;
        if (i < lo)
            i = lo;
        while (i < hi && !(ab = alpha[o0[i * vb] << 8 | o1[i * vb]]))
            i++;
        if (i >= hi)
            i = ni;
        r += put_run(write ? runs + r : NULL, i - start);
        if (i == ni) {
            /* every line is (transparent, non-transparent) pairs: one
             * ending transparent closes with an empty run */
            r += put_run(write ? runs + r : NULL, 0);
            break;
        }
        start = i;
        do {
            if (write) {
                lerp_voxel(rle, l0 + i * vb, l1 + i * vb, t, ab, d);
                d += vb;
            }
            v++;
            i++;
        } while (i < hi && (ab = alpha[o0[i * vb] << 8 | o1[i * vb]]));
        r += put_run(write ? runs + r : NULL, i - start);
    }
    *nr = r;
    *nv = v;
}

/* One build: the counting pass stores each dense scanline's run bytes and
 * voxels at run_off[s + 1] and vox_off[s + 1] (summed into offsets
 * between the passes), the writing pass fills them in. */
typedef struct slices_job {
    const vw_rle *rle;
    const vw__rle_axis *ax;
    vw__rle_axis *out;
    size_t m;
    int pass;
    uint8_t *alpha; /* per interpolated slice p = 1 .. m - 1: lerp_alpha's
                       256 x 256 opacity bytes at t = p / m */
    uint8_t *lines; /* per worker: two decoded scanlines */
} slices_job;

/* Work item K: the scanlines of dense slice K. */
static void slices_item(void *arg, size_t begin, size_t end, int worker)
{
    slices_job *J = arg;
    const vw__rle_axis *ax = J->ax;
    vw__rle_axis *out = J->out;
    size_t ni = ax->ni, nj = ax->nj, m = J->m;
    int vb = J->rle->vbytes, pass = J->pass;
    uint8_t *l0 = J->lines + (size_t)worker * 2 * ni * vb, *l1 = l0 + ni * vb;
    for (size_t K = begin; K < end; K++) {
        size_t k = K / m, p = K % m;
        for (size_t j = 0; j < nj; j++) {
            size_t s = K * nj + j, s0 = k * nj + j, nr, nv;
            uint8_t *rw = pass ? out->runs + out->run_off[s] : NULL;
            uint8_t *vw = pass ? out->vox + (size_t)out->vox_off[s] * vb : NULL;
            if (p == 0) {
                /* a voxel slice: its scanline as it is */
                nr = ax->run_off[s0 + 1] - ax->run_off[s0];
                nv = ax->vox_off[s0 + 1] - ax->vox_off[s0];
                if (pass) {
                    memcpy(rw, ax->runs + ax->run_off[s0], nr);
                    memcpy(vw, ax->vox + (size_t)ax->vox_off[s0] * vb, nv * (size_t)vb);
                }
            } else if (ax->vox_off[s0 + 1] == ax->vox_off[s0] &&
                       ax->vox_off[s0 + nj + 1] == ax->vox_off[s0 + nj]) {
                /* both neighbours empty: one transparent run and the empty
                 * closing one */
                nr = put_run(rw, ni);
                nr += put_run(rw ? rw + nr : NULL, 0);
                nv = 0;
            } else {
                size_t f0, e0, f1, e1;
                decode_line(ax, s0, vb, l0, &f0, &e0);
                decode_line(ax, s0 + nj, vb, l1, &f1, &e1);
                lerp_line(J->rle, J->alpha + (p - 1) * 65536, l0, l1, ni, f0 < f1 ? f0 : f1,
                          e0 > e1 ? e0 : e1, (float)p / (float)m, rw, vw, &nr, &nv);
            }
            if (!pass) {
                /* at most 3 ni run bytes and ni voxels: no overflow */
                out->run_off[s + 1] = (uint32_t)nr;
                out->vox_off[s + 1] = (uint32_t)nv;
            }
        }
    }
}

int vw__rle_slices(vw_ctx *ctx, const vw_rle *rle, int c, int m, int threads,
                   vw__rle_axis *out)
{
    memset(out, 0, sizeof *out);
    if (c < 0 || c > 2 || m < 1 || rle->axis[c].nk < 1)
        return vw__err(ctx, VW_ERR_ARG, "intermediate slices: bad axis %d or count %d", c, m);
    const vw__rle_axis *ax = &rle->axis[c];
    size_t ni = ax->ni, nj = ax->nj, nk = (size_t)m * (ax->nk - 1) + 1, lines, lbytes;
    int vb = rle->vbytes, nt = vw__threads(ctx, threads);
    if (!vw__mul(nj, nk, &lines) || lines >= UINT32_MAX / 2 ||
        !vw__mul3((size_t)nt, 2 * ni, (size_t)vb, &lbytes) ||
        !vw__add(lbytes, (size_t)(m - 1) * 65536, &lbytes))
        return vw__err(ctx, VW_ERR_LIMIT, "intermediate slices: %zu x %zu scanlines: too many",
                       nj, nk);
    out->ni = ni;
    out->nj = nj;
    out->nk = nk;
    /* run_off and vox_off in one block, the opacity tables and the
     * workers' decoded lines in another: with the runs and the voxels,
     * four allocations per build */
    out->run_off = encoding_block(ctx, rle, 2 * (lines + 1) * sizeof(uint32_t));
    slices_job J = { .rle = rle, .ax = ax, .out = out, .m = (size_t)m,
                     .alpha = out->run_off ? vw__malloc(ctx, lbytes) : NULL };
    int st = VW_OK;
    if (!J.alpha) {
        st = vw__err_prefix(ctx, "allocating intermediate slices");
        goto done;
    }
    J.lines = J.alpha + (size_t)(m - 1) * 65536;
    for (int p = 1; p < m; p++)
        for (int a0 = 0; a0 < 256; a0++)
            for (int a1 = 0; a1 < 256; a1++)
                J.alpha[(size_t)(p - 1) * 65536 + (size_t)(a0 << 8 | a1)] =
                    (uint8_t)lerp_alpha(a0, a1, (float)p / (float)m, rle->min_byte);
    out->vox_off = out->run_off + lines + 1;
    out->run_off[0] = out->vox_off[0] = 0;
    vw__parallel_for(ctx, nt, nk, 1, slices_item, &J);
    uint64_t tr = 0, tv = 0;
    for (size_t s = 0; s < lines; s++) {
        tr += out->run_off[s + 1];
        tv += out->vox_off[s + 1];
        if (tr > UINT32_MAX || tv > UINT32_MAX) {
            st = vw__err(ctx, VW_ERR_LIMIT, "intermediate slices: more than 2^32 voxels or "
                         "run bytes");
            goto done;
        }
        out->run_off[s + 1] = (uint32_t)tr;
        out->vox_off[s + 1] = (uint32_t)tv;
    }
    out->nruns = (size_t)tr;
    /* + 1: never a zero-byte block */
    out->runs = encoding_block(ctx, rle, (size_t)tr + 1);
    out->vox = out->runs ? encoding_block(ctx, rle, (size_t)tv * vb + 1) : NULL;
    if (!out->vox) {
        st = vw__err_prefix(ctx, "allocating intermediate slices");
        goto done;
    }
    J.pass = 1;
    vw__parallel_for(ctx, nt, nk, 1, slices_item, &J);
done:
    vw__free(ctx, J.alpha);
    if (st != VW_OK)
        vw__rle_axis_free(rle, out);
    return st;
}

int vw__rle_dense_get(vw_ctx *ctx, const vw_rle *rle, int c, int m, int threads,
                      const vw__rle_axis **out)
{
    *out = NULL;
    if (c < 0 || c > 2 || m < 2 || m > VW_SLICES_MAX)
        return vw__err(ctx, VW_ERR_ARG, "intermediate slices: bad axis %d or count %d", c, m);
    /* the renderers' vw_rle is const to them; these entries are its one
     * part they change, and only through the state's atomics */
    vw_rle *shared = (vw_rle *)rle;
    vw__rle_dense *d = &shared->dense[c][m - 2];
    long nap = 20000; /* ns, doubling up to 1 ms while another renderer builds */
    for (;;) {
        int state = atomic_load_explicit(&d->state, memory_order_acquire);
        if (state == 2) {
            *out = &d->ax;
            return VW_OK;
        }
        int none = 0;
        if (state == 0 && atomic_compare_exchange_strong_explicit(
                              &d->state, &none, 1, memory_order_acquire, memory_order_acquire))
            break; /* this renderer builds it */
        if (state == 0)
            continue; /* another one was quicker */
        if (vw_ctx_interrupted(ctx))
            return vw__err(ctx, VW_ERR_INTERRUPTED, "intermediate slices: interrupted");
        struct timespec ts = { 0, nap };
        nanosleep(&ts, NULL);
        nap = nap < 500000 ? 2 * nap : 1000000;
    }
    vw__rle_axis ax;
    int st = vw__rle_slices(ctx, rle, c, m, threads, &ax);
    if (st == VW_OK) {
        d->ax = ax;
        atomic_fetch_add(&shared->dense_builds, 1);
        *out = &d->ax;
    }
    /* a failed build leaves it to the next renderer that needs it (its
     * own memory limit may allow it) */
    atomic_store_explicit(&d->state, st == VW_OK ? 2 : 0, memory_order_release);
    return st;
}

void vw__rle_dense_free(vw_rle *rle)
{
    for (int c = 0; c < 3; c++)
        for (int n = 0; n < VW_SLICES_MAX - 1; n++) {
            vw__rle_dense *d = &rle->dense[c][n];
            if (atomic_load(&d->state) == 2)
                vw__rle_axis_free(rle, &d->ax);
            atomic_store(&d->state, 0);
        }
}

int vw_rle_slice_builds(const vw_rle *rle)
{
    return atomic_load(&((vw_rle *)rle)->dense_builds);
}
