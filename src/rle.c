/* rle.c - the run-length encoded classified volume (Lacroute and Levoy
 * 1994, section 4.1): one encoding per principal axis, so that whichever
 * axis a view picks, the compositor walks voxel scanlines in memory order
 * and jumps over transparent voxels by their run lengths.  Voxel data is
 * kept as the classified bytes (2 or 4 per voxel), so an encoding costs
 * those bytes plus about one run byte per run plus 8 bytes per scanline. */
#include "shearwarp.h"

#include <string.h>

int vw__opacity_threshold(double min_opacity)
{
    int t = -1;
    for (int a = 0; a < 256; a++)
        if (a / 255.0 <= min_opacity)
            t = a;
    return t;
}

/* Walks scanline (j', k') of axis c and emits its runs into `runs` (when
 * not NULL) and its voxels into `vox`; returns the number of run bytes. */
static size_t encode_line(const vw_classified *cv, const size_t st[3], const int perm[3],
                          size_t ni, size_t j, size_t k, int min_byte, uint8_t *runs,
                          uint8_t *vox, size_t *nvox)
{
    int vb = cv->color + 1;
    size_t base = j * st[perm[1]] + k * st[perm[2]], step = st[perm[0]];
    size_t nr = 0, i = 0, nv = 0;
    while (i < ni) {
        /* one transparent run, then one non-transparent run */
        for (int kind = 0; kind < 2; kind++) {
            size_t len = 0;
            while (i + len < ni) {
                const uint8_t *p = cv->data + (base + (i + len) * step) * vb;
                int opaque = p[vb - 1] > min_byte;
                if (opaque != kind)
                    break;
                if (kind) {
                    if (vox)
                        memcpy(vox + nv * vb, p, (size_t)vb);
                    nv++;
                }
                len++;
            }
            i += len;
            /* runs over 255 are split by a zero-length run of the other kind */
            while (len > 255) {
                if (runs) {
                    runs[nr] = 255;
                    runs[nr + 1] = 0;
                }
                nr += 2;
                len -= 255;
            }
            if (runs)
                runs[nr] = (uint8_t)len;
            nr++;
        }
    }
    *nvox = nv;
    return nr;
}

static int build_axis(vw_ctx *ctx, vw_rle *r, const vw_classified *cv, int c)
{
    vw__rle_axis *ax = &r->axis[c];
    int perm[3] = { (c + 1) % 3, (c + 2) % 3, c };
    size_t st[3] = { 1, cv->dim[0], cv->dim[0] * cv->dim[1] };
    ax->ni = cv->dim[perm[0]];
    ax->nj = cv->dim[perm[1]];
    ax->nk = cv->dim[perm[2]];
    size_t nlines = ax->nj * ax->nk, nruns = 0, nvox = 0, nv;
    for (size_t k = 0; k < ax->nk; k++)
        for (size_t j = 0; j < ax->nj; j++) {
            nruns += encode_line(cv, st, perm, ax->ni, j, k, r->min_byte, NULL, NULL, &nv);
            nvox += nv;
        }
    if (nruns > UINT32_MAX || nvox > UINT32_MAX)
        return vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: %zu runs of %zu voxels exceed "
                       "the 32-bit index", nruns, nvox);
    ax->run_off = vw__calloc(ctx, nlines + 1, sizeof *ax->run_off);
    ax->vox_off = vw__calloc(ctx, nlines + 1, sizeof *ax->vox_off);
    ax->runs = vw__malloc(ctx, nruns ? nruns : 1);
    ax->vox = vw__calloc(ctx, nvox ? nvox : 1, (size_t)r->vbytes);
    if (!ax->run_off || !ax->vox_off || !ax->runs || !ax->vox)
        return ctx->status;
    ax->nruns = nruns;
    size_t ro = 0, vo = 0;
    for (size_t k = 0; k < ax->nk; k++)
        for (size_t j = 0; j < ax->nj; j++) {
            size_t s = k * ax->nj + j;
            ax->run_off[s] = (uint32_t)ro;
            ax->vox_off[s] = (uint32_t)vo;
            ro += encode_line(cv, st, perm, ax->ni, j, k, r->min_byte, ax->runs + ro,
                              ax->vox + vo * r->vbytes, &nv);
            vo += nv;
        }
    ax->run_off[nlines] = (uint32_t)ro;
    ax->vox_off[nlines] = (uint32_t)vo;
    r->nvox = vo;
    return VW_OK;
}

int vw_rle_build(vw_ctx *ctx, vw_rle **out, const vw_classified *cv, double min_opacity)
{
    *out = NULL;
    if (!cv || (cv->color != 1 && cv->color != 3) || !cv->data)
        return vw__err(ctx, VW_ERR_ARG, "run-length encoding: not a classified volume");
    if (!(min_opacity >= 0 && min_opacity <= 1))
        return vw__err(ctx, VW_ERR_ARG, "run-length encoding: minimum opacity %g is not in "
                       "0..1", min_opacity);
    size_t lines;
    for (int a = 0; a < 3; a++)
        if (cv->dim[a] > INT32_MAX / 4)
            return vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: dimension %zu too large",
                           cv->dim[a]);
    if (!vw__mul3(cv->dim[0], cv->dim[1], cv->dim[2], &lines))
        return vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: volume too large");
    vw_rle *r = vw__calloc(ctx, 1, sizeof *r);
    if (!r)
        return ctx->status;
    r->ctx = ctx;
    memcpy(r->dim, cv->dim, sizeof r->dim);
    memcpy(r->spacing, cv->spacing, sizeof r->spacing);
    r->color = cv->color;
    r->vbytes = cv->color + 1;
    r->min_byte = vw__opacity_threshold(min_opacity);
    for (int c = 0; c < 3; c++) {
        int st = build_axis(ctx, r, cv, c);
        if (st != VW_OK) {
            vw_rle_free(r);
            return vw__err_prefix(ctx, "run-length encoding axis %d", c);
        }
    }
    *out = r;
    return VW_OK;
}

void vw_rle_free(vw_rle *r)
{
    if (!r)
        return;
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

int vw_rle_decode(const vw_rle *r, int axis, vw_classified *out)
{
    vw_ctx *ctx = r->ctx;
    if (axis < 0 || axis > 2 || out->color != r->color ||
        memcmp(out->dim, r->dim, sizeof r->dim) != 0)
        return vw__err(ctx, VW_ERR_ARG, "decoding a run-length encoding: bad axis or volume");
    const vw__rle_axis *ax = &r->axis[axis];
    int perm[3] = { (axis + 1) % 3, (axis + 2) % 3, axis };
    size_t st[3] = { 1, r->dim[0], r->dim[0] * r->dim[1] };
    int vb = r->vbytes;
    memset(out->data, 0, r->dim[0] * r->dim[1] * r->dim[2] * (size_t)vb);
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
                    memcpy(out->data + off * vb, vox, (size_t)vb);
                    vox += vb;
                }
                i += len;
            }
        }
    return VW_OK;
}
