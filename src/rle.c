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

/* Encodes one scanline whose ni voxels lie contiguously in `line` (vb
 * bytes each): its runs into `runs` and its voxels into `vox` when those
 * are not NULL; returns the number of run bytes, *nvox the voxel count. */
static size_t encode_line(const uint8_t *line, size_t ni, int vb, int min_byte, uint8_t *runs,
                          uint8_t *vox, size_t *nvox)
{
    size_t nr = 0, i = 0, nv = 0;
    while (i < ni) {
        /* one transparent run, then one non-transparent run */
        for (int kind = 0; kind < 2; kind++) {
            size_t len = 0;
            while (i + len < ni && (line[(i + len) * vb + vb - 1] > min_byte) == kind)
                len++;
            if (kind) {
                if (vox)
                    memcpy(vox + nv * vb, line + i * vb, len * vb);
                nv += len;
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

/* Scanlines of the axes whose traversal axis is not x are strided in
 * memory; walking each alone touches a cache line per voxel.  So lines are
 * taken in groups of TILE neighbours whose voxels are adjacent in memory
 * (the group's axis has stride 1), gathered into a contiguous tile in
 * memory order, then encoded from there.  Groups are independent: the
 * threads take them in any order, and each line's position in the output
 * comes from a prefix sum, so the encoding is the same for any count. */
#define TILE 16

typedef struct rle_job {
    const vw_classified *cv;
    vw__rle_axis *ax;
    size_t st[3];       /* stride of the traversal axis, j axis, k axis */
    int group_j;        /* 1: a group is TILE consecutive j, 0: consecutive k */
    size_t ngroups_minor;
    int vb, min_byte, write;
    uint8_t *tiles;     /* one tile per worker */
    size_t *nr, *nv;    /* per line counts (pass 1) */
} rle_job;

static void encode_groups(void *arg, size_t begin, size_t end, int worker)
{
    rle_job *J = arg;
    vw__rle_axis *ax = J->ax;
    const int vb = J->vb;
    size_t ni = ax->ni;
    uint8_t *tile = J->tiles + (size_t)worker * TILE * ni * vb;
    for (size_t g = begin; g < end; g++) {
        /* group g: the outer index fixed, TILE values of the grouped one */
        size_t outer = g / J->ngroups_minor, first = (g % J->ngroups_minor) * TILE;
        size_t ngrouped = J->group_j ? ax->nj : ax->nk;
        size_t count = ngrouped - first < TILE ? ngrouped - first : TILE;
        size_t j0 = J->group_j ? first : outer, k0 = J->group_j ? outer : first;
        size_t dj = J->group_j ? 1 : 0, dk = J->group_j ? 0 : 1;
        const uint8_t *base = J->cv->data + (j0 * J->st[1] + k0 * J->st[2]) * vb;
        size_t gstride = J->group_j ? J->st[1] : J->st[2];
        if (J->st[0] == 1) {
            /* x lines are contiguous already */
            for (size_t t = 0; t < count; t++)
                memcpy(tile + t * ni * vb, base + t * gstride * vb, ni * vb);
        } else {
            for (size_t i = 0; i < ni; i++) {
                const uint8_t *src = base + i * J->st[0] * vb;
                for (size_t t = 0; t < count; t++)
                    memcpy(tile + (t * ni + i) * vb, src + t * gstride * vb, (size_t)vb);
            }
        }
        for (size_t t = 0; t < count; t++) {
            size_t j = j0 + t * dj, k = k0 + t * dk, line = k * ax->nj + j, nv;
            if (!J->write) {
                J->nr[line] = encode_line(tile + t * ni * vb, ni, vb, J->min_byte, NULL, NULL,
                                          &nv);
                J->nv[line] = nv;
            } else {
                encode_line(tile + t * ni * vb, ni, vb, J->min_byte,
                            ax->runs + ax->run_off[line], ax->vox + (size_t)ax->vox_off[line] * vb,
                            &nv);
            }
        }
    }
}

static int build_axis(vw_ctx *ctx, vw_rle *r, const vw_classified *cv, int c)
{
    vw__rle_axis *ax = &r->axis[c];
    int perm[3];
    vw__axis_perm(c, cv->spacing, perm);
    size_t stride[3] = { 1, cv->dim[0], cv->dim[0] * cv->dim[1] };
    ax->ni = cv->dim[perm[0]];
    ax->nj = cv->dim[perm[1]];
    ax->nk = cv->dim[perm[2]];
    size_t nlines = ax->nj * ax->nk;
    rle_job J = { .cv = cv, .ax = ax, .vb = r->vbytes, .min_byte = r->min_byte };
    for (int a = 0; a < 3; a++)
        J.st[a] = stride[perm[a]];
    /* group along whichever of j, k has the smaller memory stride */
    J.group_j = J.st[1] < J.st[2];
    size_t grouped = J.group_j ? ax->nj : ax->nk, other = J.group_j ? ax->nk : ax->nj;
    J.ngroups_minor = (grouped + TILE - 1) / TILE;
    size_t ngroups = J.ngroups_minor * other;
    int nt = vw__threads(ctx, 0);
    J.tiles = vw__calloc(ctx, (size_t)nt * TILE * ax->ni, (size_t)J.vb);
    J.nr = vw__calloc(ctx, nlines, sizeof *J.nr);
    J.nv = vw__calloc(ctx, nlines, sizeof *J.nv);
    int st = VW_OK;
    if (!J.tiles || !J.nr || !J.nv) {
        st = ctx->status;
        goto done;
    }
    vw__parallel_for(ctx, nt, ngroups, 1, encode_groups, &J);
    size_t nruns = 0, nvox = 0;
    for (size_t s = 0; s < nlines; s++) {
        nruns += J.nr[s];
        nvox += J.nv[s];
    }
    if (nruns > UINT32_MAX || nvox > UINT32_MAX) {
        st = vw__err(ctx, VW_ERR_LIMIT, "run-length encoding: %zu runs of %zu voxels exceed "
                     "the 32-bit index", nruns, nvox);
        goto done;
    }
    ax->run_off = vw__calloc(ctx, nlines + 1, sizeof *ax->run_off);
    ax->vox_off = vw__calloc(ctx, nlines + 1, sizeof *ax->vox_off);
    ax->runs = vw__malloc(ctx, nruns ? nruns : 1);
    ax->vox = vw__calloc(ctx, nvox ? nvox : 1, (size_t)r->vbytes);
    if (!ax->run_off || !ax->vox_off || !ax->runs || !ax->vox) {
        st = ctx->status;
        goto done;
    }
    ax->nruns = nruns;
    size_t ro = 0, vo = 0;
    for (size_t s = 0; s < nlines; s++) {
        ax->run_off[s] = (uint32_t)ro;
        ax->vox_off[s] = (uint32_t)vo;
        ro += J.nr[s];
        vo += J.nv[s];
    }
    ax->run_off[nlines] = (uint32_t)ro;
    ax->vox_off[nlines] = (uint32_t)vo;
    r->nvox = vo;
    J.write = 1;
    vw__parallel_for(ctx, nt, ngroups, 1, encode_groups, &J);
done:
    vw__free(ctx, J.tiles);
    vw__free(ctx, J.nr);
    vw__free(ctx, J.nv);
    return st;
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
    int perm[3];
    vw__axis_perm(axis, r->spacing, perm);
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
