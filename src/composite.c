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
 * early-termination opacity are skipped through per-row "opaque-pixel
 * links" (Lacroute's skip structure): next[u] == u for a live pixel, else
 * a pointer toward the next live one, compressed on lookup. */
#include "shearwarp.h"

#include <math.h>
#include <string.h>

#define BAND 8 /* intermediate rows per work item */

void vw__opacity_tables(float alpha[256], float cscale[256], double exponent, int min_byte)
{
    for (int a = 0; a < 256; a++) {
        double ac = a <= min_byte ? 0.0 : 1.0 - pow(1.0 - a / 255.0, exponent);
        alpha[a] = (float)ac;
        cscale[a] = (float)(ac / 255.0);
    }
}

typedef struct line {
    float *buf;   /* (ni + 2) * nc: voxel i at (i + 1) * nc, zero elsewhere */
    int32_t *iv;  /* non-transparent voxel intervals [iv[2n], iv[2n+1]) */
    int niv;
    long row;     /* scanline index held (-1 none) */
} line;

typedef struct scratch {
    line ln[2];
    float *zero;  /* an always-zero line buffer */
    int32_t *piv; /* merged pixel intervals */
    int32_t *next; /* BAND rows of opaque-pixel links, width + 1 each */
} scratch;

static size_t al16(size_t n) { return (n + 15) & ~(size_t)15; }

size_t vw__composite_scratch(size_t ni, size_t w)
{
    size_t fl = al16((ni + 2) * 4 * sizeof(float));
    size_t iv = al16((ni + 4) * sizeof(int32_t));
    return 3 * fl + 2 * iv + al16(2 * (ni + 4) * sizeof(int32_t)) +
           al16(BAND * (w + 1) * sizeof(int32_t)) + 64;
}

static void scratch_map(scratch *s, char *mem, size_t ni, size_t w)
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
    s->next = (int32_t *)p;
    (void)w;
}

/* Decodes scanline `row` of the encoding into line slot `l` (premultiplied,
 * opacity corrected), after clearing what the slot held before. */
static void decode(const vw__composite_job *job, line *l, long row)
{
    const vw__rle_axis *ax = job->ax;
    const int nc = job->nc;
    for (int n = 0; n < l->niv; n++)
        memset(l->buf + (size_t)(l->iv[2 * n] + 1) * nc, 0,
               (size_t)(l->iv[2 * n + 1] - l->iv[2 * n]) * nc * sizeof(float));
    l->niv = 0;
    l->row = row;
    const uint8_t *run = ax->runs + ax->run_off[row];
    const uint8_t *vox = ax->vox + (size_t)ax->vox_off[row] * (nc == 4 ? 4 : 2);
    const float *alpha = job->alpha, *cs = job->cscale;
    int32_t i = 0, ni = (int32_t)ax->ni;
    while (i < ni) {
        i += *run++;
        int32_t len = *run++;
        if (len == 0)
            continue;
        if (l->niv > 0 && l->iv[2 * l->niv - 1] == i)
            l->iv[2 * l->niv - 1] = i + len; /* a run split by a 0-length gap */
        else {
            l->iv[2 * l->niv] = i;
            l->iv[2 * l->niv + 1] = i + len;
            l->niv++;
        }
        float *d = l->buf + (size_t)(i + 1) * nc;
        if (nc == 4) {
            for (int32_t n = 0; n < len; n++, vox += 4, d += 4) {
                float s = cs[vox[3]];
                d[0] = vox[0] * s;
                d[1] = vox[1] * s;
                d[2] = vox[2] * s;
                d[3] = alpha[vox[3]];
            }
        } else {
            for (int32_t n = 0; n < len; n++, vox += 2, d += 2) {
                d[0] = vox[0] * cs[vox[1]];
                d[1] = alpha[vox[1]];
            }
        }
        i += len;
    }
}

/* The slot holding scanline `row`, decoding it if needed into the slot
 * that is not `avoid` and does not hold row `keep`. */
static line *get_line(const vw__composite_job *job, scratch *s, long row, const line *avoid,
                      long keep)
{
    for (int n = 0; n < 2; n++)
        if (s->ln[n].row == row && &s->ln[n] != avoid)
            return &s->ln[n];
    line *l = &s->ln[0];
    if (l == avoid || (avoid == NULL && l->row == keep))
        l = &s->ln[1];
    decode(job, l, row);
    return l;
}

/* Union of the pixel intervals touched by two lines' voxel intervals
 * (voxel [a, b) reaches pixels [a + iu, b + iu + 1)); returns the count. */
static int merge(int32_t *out, const line *a, const line *b, int32_t iu)
{
    int na = a ? a->niv : 0, nb = b ? b->niv : 0, ia = 0, ib = 0, n = 0;
    while (ia < na || ib < nb) {
        int32_t lo, hi;
        if (ib >= nb || (ia < na && a->iv[2 * ia] <= b->iv[2 * ib])) {
            lo = a->iv[2 * ia];
            hi = a->iv[2 * ia + 1];
            ia++;
        } else {
            lo = b->iv[2 * ib];
            hi = b->iv[2 * ib + 1];
            ib++;
        }
        lo += iu;
        hi += iu + 1;
        if (n > 0 && lo <= out[2 * n - 1]) {
            if (hi > out[2 * n - 1])
                out[2 * n - 1] = hi;
        } else {
            out[2 * n] = lo;
            out[2 * n + 1] = hi;
            n++;
        }
    }
    return n;
}

static inline int32_t find_live(int32_t *next, int32_t u)
{
    int32_t r = u;
    while (next[r] != r)
        r = next[r];
    while (next[u] != r) {
        int32_t t = next[u];
        next[u] = r;
        u = t;
    }
    return r;
}

/* Composites pixels [p, q) of one row from lines A (weight fv) and B
 * (weight 1 - fv).  NC is a constant at each call so the channel loops
 * unroll. */
static inline void composite_span(float *px, int32_t *next, const float *A, const float *B,
                                  int32_t p, int32_t q, int32_t iu, const float w[4],
                                  float early, const int NC)
{
    for (int32_t u = p; u < q; u++) {
        if (next[u] != u) {
            u = find_live(next, u);
            if (u >= q)
                break;
        }
        size_t bi = (size_t)(u - iu) * NC;
        float *d = px + (size_t)u * NC;
        float t = 1.0f - d[NC - 1];
        for (int c = 0; c < NC; c++) {
            float v = w[0] * A[bi + c] + w[1] * A[bi + NC + c] + w[2] * B[bi + c] +
                      w[3] * B[bi + NC + c];
            d[c] += t * v;
        }
        if (d[NC - 1] >= early)
            next[u] = u + 1;
    }
}

static void band(void *varg, size_t begin, size_t end, int worker)
{
    vw__composite_job *job = varg;
    if (vw_ctx_interrupted(job->ctx))
        return;
    const vw_factor *f = job->f;
    const vw__rle_axis *ax = job->ax;
    const int nc = job->nc;
    const int32_t W = f->width;
    scratch s;
    scratch_map(&s, job->scratch + (size_t)worker * job->scratch_bytes, ax->ni, (size_t)W);
    s.ln[0].row = s.ln[1].row = -1; /* slots hold stale data: cleared below */
    s.ln[0].niv = s.ln[1].niv = 0;
    memset(s.ln[0].buf, 0, (ax->ni + 2) * nc * sizeof(float));
    memset(s.ln[1].buf, 0, (ax->ni + 2) * nc * sizeof(float));
    memset(s.zero, 0, (ax->ni + 2) * nc * sizeof(float));
    int nrows = (int)(end - begin);
    for (int r = 0; r < nrows; r++) {
        int32_t *nx = s.next + (size_t)r * (W + 1);
        for (int32_t u = 0; u <= W; u++)
            nx[u] = u;
    }
    const double kmax = (double)(f->nk - 1);
    long k = f->kfirst;
    for (size_t n = 0; n < f->nk; n++, k += f->kstep) {
        double ou = f->si * (double)k + f->ti, ov = f->sj * (double)k + f->tj;
        ou = ou < 0 ? 0 : ou > fabs(f->si) * kmax ? fabs(f->si) * kmax : ou;
        ov = ov < 0 ? 0 : ov > fabs(f->sj) * kmax ? fabs(f->sj) * kmax : ov;
        int32_t iu = (int32_t)floor(ou), jv = (int32_t)floor(ov);
        float fu = (float)(ou - iu), fv = (float)(ov - jv);
        float w[4] = { fv * fu, fv * (1 - fu), (1 - fv) * fu, (1 - fv) * (1 - fu) };
        int live = 0;
        for (int r = 0; r < nrows; r++) {
            long v = (long)begin + r;
            int32_t *nx = s.next + (size_t)r * (W + 1);
            if (find_live(nx, 0) >= W)
                continue;
            live = 1;
            long j1 = v - jv, j0 = j1 - 1;
            if (j1 < 0 || j0 >= (long)ax->nj)
                continue;
            long base = k * (long)ax->nj;
            int e0 = j0 < 0 || ax->vox_off[base + j0 + 1] == ax->vox_off[base + j0];
            int e1 = j1 >= (long)ax->nj || ax->vox_off[base + j1 + 1] == ax->vox_off[base + j1];
            if (e0 && e1)
                continue;
            line *la = e0 ? NULL : get_line(job, &s, base + j0, NULL, base + j1);
            line *lb = e1 ? NULL : get_line(job, &s, base + j1, la, -1);
            int np = merge(s.piv, la, lb, iu);
            const float *A = la ? la->buf : s.zero, *B = lb ? lb->buf : s.zero;
            float *px = job->img + (size_t)(v + VW__PAD) * job->stride + (size_t)VW__PAD * nc;
            for (int m = 0; m < np; m++) {
                int32_t p = s.piv[2 * m], q = s.piv[2 * m + 1];
                if (q > W)
                    q = W;
                if (nc == 4)
                    composite_span(px, nx, A, B, p, q, iu, w, job->early, 4);
                else
                    composite_span(px, nx, A, B, p, q, iu, w, job->early, 2);
            }
        }
        if (!live)
            break;
    }
}

int vw__composite(vw__composite_job *job, int threads)
{
    return vw__parallel_for(job->ctx, threads, (size_t)job->f->height, BAND, band, job);
}
