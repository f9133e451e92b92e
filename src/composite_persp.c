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
 * intermediate rows that read it, only the pixels those runs reach are
 * visited, and pixels that reached the early-termination opacity are
 * passed over. */
#include "persp.h"

#include <math.h>
#include <string.h>

#define BAND 16 /* intermediate rows per work item */
/* transparent gaps up to this long join the decoded intervals around them
 * (they hold zeros): fewer, longer spans */
#define GAP 6

typedef struct pline {
    float *buf;  /* (ni + 2) * nc: voxel i at (i + 1) * nc, zero elsewhere */
    int32_t *iv; /* decoded voxel intervals [iv[2n], iv[2n + 1]) */
    int niv;
    long row;    /* scanline held (-1 none) */
} pline;

static size_t al16(size_t n) { return (n + 15) & ~(size_t)15; }

size_t vw__pcomposite_scratch(size_t ni, int nc)
{
    return 2 * (al16((ni + 2) * (size_t)nc * sizeof(float)) +
                al16((ni + 4) * sizeof(int32_t))) + 3 * al16((ni + 4) * sizeof(int32_t)) + 16;
}

/* Decodes scanline `row` (voxel row j of slice k) into l. */
static void decode(const vw__pcomposite_job *job, pline *l, long row, long j, long k)
{
    const vw__rle_axis *ax = job->ax;
    const vw__pfactor *f = job->f;
    const int nc = job->nc, vb = job->vb, nch = nc - 1;
    for (int n = 0; n < l->niv; n++)
        memset(l->buf + (size_t)(l->iv[2 * n] + 1) * nc, 0,
               (size_t)(l->iv[2 * n + 1] - l->iv[2 * n]) * nc * sizeof(float));
    l->niv = 0;
    l->row = row;
    const uint8_t *run = ax->runs + ax->run_off[row];
    const uint8_t *vox = ax->vox + (size_t)ax->vox_off[row] * (size_t)vb;
    const int32_t ni = (int32_t)ax->ni;
    const vw__lit *L = job->lit;
    /* the depth cue along this voxel row: d0 + di i */
    double d0 = job->cue_d0 + job->cue_step[1] * (double)j + job->cue_step[2] * (double)k;
    int32_t i = 0;
    while (i < ni) {
        i += *run++;
        if (i >= ni)
            break;
        int32_t len = *run++;
        if (len == 0)
            continue;
        if (l->niv > 0 && l->iv[2 * l->niv - 1] >= i - GAP) {
            l->iv[2 * l->niv - 1] = i + len;
        } else {
            l->iv[2 * l->niv] = i;
            l->iv[2 * l->niv + 1] = i + len;
            l->niv++;
        }
        float *d = l->buf + (size_t)(i + 1) * nc;
        for (int32_t m = 0; m < len; m++, vox += vb, d += nc) {
            int t = vw__persp_table(f, (double)(i + m), (double)j, (double)k);
            unsigned a = vox[vb - 1];
            float cs = job->cscale[256 * t + a];
            d[nch] = job->alpha[256 * t + a];
            if (!L) {
                for (int c = 0; c < nch; c++)
                    d[c] = (float)vox[c] * cs;
                continue;
            }
            const float *F = L->tab + (size_t)L->stride * (vox[nch] | vox[nch + 1] << 8);
            if (!L->cue) {
                for (int c = 0; c < nch; c++)
                    d[c] = (float)vox[c] * cs * F[c];
            } else {
                float cue = 1.0f / (L->k1 + L->k2 * (float)(d0 + job->cue_step[0] *
                                                                  (double)(i + m)));
                for (int c = 0; c < nch; c++)
                    d[c] = (float)vox[c] * cs * (L->ka[c] + cue * F[c]);
            }
        }
        i += len;
    }
}

/* The slot holding scanline `row` (decoding it into the slot that is not
 * `keep`), or NULL for an empty or missing line. */
static pline *get_line(const vw__pcomposite_job *job, pline ln[2], long j, long k,
                       const pline *keep)
{
    const vw__rle_axis *ax = job->ax;
    if (j < 0 || j >= (long)ax->nj)
        return NULL;
    long row = k * (long)ax->nj + j;
    if (ax->vox_off[row + 1] == ax->vox_off[row])
        return NULL;
    for (int n = 0; n < 2; n++)
        if (ln[n].row == row)
            return &ln[n];
    pline *l = &ln[0] == keep ? &ln[1] : &ln[0];
    decode(job, l, row, j, k);
    return l;
}

/* The pixels [out[2n], out[2n + 1]) of a row that the decoded voxel
 * intervals of a and b reach through slice scale s and offset ou: voxels
 * [p, q) weigh on samples i' in (p - 1, q), pixels u = s i' + ou. */
static int spans(int32_t *out, const pline *a, const pline *b, double s, double ou, int32_t W)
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
        double lo = floor(s * (p - 1) + ou) + 1, hi = ceil(s * q + ou);
        int32_t u0 = lo < 0 ? 0 : (int32_t)lo, u1 = hi > W ? W : (int32_t)hi;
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
        ln[n].row = -1;
        mem += fl + il;
    }
    int32_t *piv = (int32_t *)mem;
    const double ei = f->eye[0], ej = f->eye[1], ek = f->eye[2];
    const float early = job->early;
    long k = f->kfirst;
    for (size_t n = 0; n < f->nk; n++, k += f->kstep) {
        double s = (f->kr - ek) / ((double)k - ek), inv = 1.0 / s;
        double ou = ei * (1 - s) - f->umin, ov = ej * (1 - s) - f->vmin;
        /* rows whose samples j' lie in (-1, nj) */
        double vlo = floor(ov - s) + 1, vhi = ceil(s * (double)ax->nj + ov);
        long r0 = vlo > (double)begin ? (long)vlo : (long)begin;
        long r1 = vhi < (double)end ? (long)vhi : (long)end;
        for (long v = r0; v < r1; v++) {
            double y = ((double)v - ov) * inv, fj = floor(y);
            long j0 = (long)fj;
            float wy = (float)(y - fj);
            pline *la = get_line(job, ln, j0, k, NULL);
            pline *lb = get_line(job, ln, j0 + 1, k, la);
            if (!la && !lb)
                continue;
            int np = spans(piv, la, lb, s, ou, W);
            if (np == 0)
                continue;
            if (piv[0] < job->row_lo[v])
                job->row_lo[v] = piv[0];
            if (piv[2 * np - 1] > job->row_hi[v])
                job->row_hi[v] = piv[2 * np - 1];
            /* the weights of the two voxel rows, and lines missing read
             * as zero (the fade past the volume's edge) */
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
            const double imax = (double)ax->ni - 1;
            for (int m = 0; m < np; m++)
                for (int32_t u = piv[2 * m]; u < piv[2 * m + 1]; u++) {
                    float *d = row + (size_t)u * nc;
                    if (d[nc - 1] >= early)
                        continue;
                    double x = ((double)u - ou) * inv, fx = floor(x);
                    if (fx < -1)
                        fx = -1;
                    if (fx > imax)
                        fx = imax;
                    float w1 = (float)(x - fx), w0 = 1 - w1;
                    size_t o = (size_t)(fx + 1) * nc;
                    const float *a = A + o, *b = B + o;
                    float t = 1 - d[nc - 1];
                    for (int c = 0; c < nc; c++)
                        d[c] += t * (wa * (w0 * a[c] + w1 * a[nc + c]) +
                                     wb * (w0 * b[c] + w1 * b[nc + c]));
                }
        }
    }
    for (size_t v = begin; v < end; v++)
        vw__resolve_row(job->fx, job->img + v * job->stride, nc, (long)v, job->row_lo[v],
                        job->row_hi[v]);
}

int vw__pcomposite(vw__pcomposite_job *job, int threads)
{
    int st = vw__parallel_for(job->ctx, threads, (size_t)job->f->height, BAND, band, job);
    vw__fiximg *fx = job->fx;
    fx->u0 = job->f->width;
    fx->u1 = 0;
    fx->v0 = job->f->height;
    fx->v1 = 0;
    for (int32_t v = 0; v < job->f->height; v++)
        if (job->row_lo[v] < job->row_hi[v]) {
            if (job->row_lo[v] < fx->u0)
                fx->u0 = job->row_lo[v];
            if (job->row_hi[v] > fx->u1)
                fx->u1 = job->row_hi[v];
            if (v < fx->v0)
                fx->v0 = v;
            fx->v1 = v + 1;
        }
    return st;
}
