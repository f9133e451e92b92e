/* combine.c - regions (half-spaces, boxes, masks) selecting between
 * classified volumes or carving them, and probability volumes scaling
 * their opacity.
 *
 * All of it works on the classified volume before the encodings, as
 * merging does: the shear-warp encodings, the ray caster and the cache
 * then see the same voxels, a region's edge lies exactly between voxels
 * whatever the view, and a rotation pays nothing per frame. */
#include "vw_internal.h"

#include <math.h>
#include <string.h>

/* The unit normal, or 0 for a zero or non-finite one. */
static int unit_normal(const vw_region *r, double n[3])
{
    double len = sqrt(r->normal[0] * r->normal[0] + r->normal[1] * r->normal[1] +
                      r->normal[2] * r->normal[2]);
    if (!(len > 0) || !isfinite(len) || !isfinite(r->offset))
        return 0;
    for (int a = 0; a < 3; a++)
        n[a] = r->normal[a] / len;
    return 1;
}

static int region_check(vw_ctx *ctx, const vw_region *r, const size_t dim[3], const char *what)
{
    double n[3];
    switch (r ? r->kind : 0) {
    case VW_REGION_HALF:
        if (!unit_normal(r, n))
            return vw__err(ctx, VW_ERR_ARG, "%s: a half-space needs a nonzero, finite normal "
                           "and offset", what);
        return VW_OK;
    case VW_REGION_BOX:
        return VW_OK;
    case VW_REGION_MASK:
        if (!r->mask)
            return vw__err(ctx, VW_ERR_ARG, "%s: no mask volume", what);
        for (int a = 0; a < 3; a++)
            if (r->mask->dim[a] != dim[a])
                return vw__err(ctx, VW_ERR_ARG, "%s: the mask has %zux%zux%zu voxels, the "
                               "classified volume %zux%zux%zu (a mask must be on the same "
                               "grid)", what, r->mask->dim[0], r->mask->dim[1],
                               r->mask->dim[2], dim[0], dim[1], dim[2]);
        return VW_OK;
    }
    return vw__err(ctx, VW_ERR_ARG, "%s: unknown region kind", what);
}

int vw_region_contains(const vw_region *r, const size_t dim[3], const double spacing[3],
                       size_t i, size_t j, size_t k)
{
    size_t idx[3] = { i, j, k };
    if (r->kind == VW_REGION_HALF) {
        double n[3], d = 0;
        if (!unit_normal(r, n))
            return 0;
        for (int a = 0; a < 3; a++)
            d += n[a] * ((double)idx[a] - 0.5 * (double)(dim[a] - 1)) * spacing[a];
        return d >= r->offset;
    }
    if (r->kind == VW_REGION_BOX) {
        for (int a = 0; a < 3; a++)
            if ((long)idx[a] < r->lo[a] || (long)idx[a] > r->hi[a])
                return 0;
        return 1;
    }
    if (r->kind == VW_REGION_MASK) {
        double v = vw_volume_get(r->mask, i, j, k);
        return r->label < 0 ? v != 0 : v == r->label;
    }
    return 0;
}

/* Runs body for every voxel of cv in memory order, with n_ its index and
 * inside whether it lies in r. */
#define FOR_VOXELS(cv, r, body)                                                          \
    do {                                                                                 \
        size_t n_ = 0;                                                                   \
        for (size_t k = 0; k < (cv)->dim[2]; k++)                                        \
            for (size_t j = 0; j < (cv)->dim[1]; j++)                                    \
                for (size_t i = 0; i < (cv)->dim[0]; i++, n_++) {                        \
                    int inside = vw_region_contains(r, (cv)->dim, (cv)->spacing, i, j, k); \
                    body                                                                 \
                }                                                                        \
    } while (0)

int vw_classified_select(vw_ctx *ctx, vw_classified **dst, const vw_classified *src,
                         const vw_region *r)
{
    vw_classified *d = *dst;
    for (int a = 0; a < 3; a++)
        if (d->dim[a] != src->dim[a])
            return vw__err(ctx, VW_ERR_ARG, "combining classified volumes of %zux%zux%zu and "
                           "%zux%zux%zu voxels: both must classify the same data",
                           d->dim[0], d->dim[1], d->dim[2], src->dim[0], src->dim[1],
                           src->dim[2]);
    int st = region_check(ctx, r, d->dim, "combining classified volumes");
    if (!st)
        st = vw__classified_same_lighting(ctx, d, src, "combining classified volumes");
    if (st)
        return st;
    if (d->channels < src->channels) {
        vw_classified *rgb;
        if ((st = vw__classified_rgb(ctx, &rgb, d, "combining classified volumes")))
            return st;
        vw_classified_free(d);
        *dst = d = rgb;
    }
    int cd = d->channels, cs = src->channels;
    FOR_VOXELS(d, r, {
        if (inside) {
            uint8_t *p = d->data + n_ * (size_t)(cd + 1);
            const uint8_t *q = src->data + n_ * (size_t)(cs + 1);
            for (int c = 0; c < cd; c++)
                p[c] = q[cs == 1 ? 0 : c];
            p[cd] = q[cs];
            if (d->normal)
                d->normal[n_] = src->normal[n_];
        }
    });
    return VW_OK;
}

int vw_classified_cut(vw_ctx *ctx, vw_classified *cv, const vw_region *r, int keep)
{
    int st = region_check(ctx, r, cv->dim, "carving a classified volume");
    if (st)
        return st;
    size_t bpv = (size_t)cv->channels + 1;
    FOR_VOXELS(cv, r, {
        if (inside != !!keep)
            memset(cv->data + n_ * bpv, 0, bpv);
    });
    return VW_OK;
}

int vw_classified_probability(vw_ctx *ctx, vw_classified *cv, const vw_volume *prob,
                              double full)
{
    for (int a = 0; a < 3; a++)
        if (prob->dim[a] != cv->dim[a])
            return vw__err(ctx, VW_ERR_ARG, "probability volume of %zux%zux%zu voxels for a "
                           "classified volume of %zux%zux%zu: it must be on the same grid",
                           prob->dim[0], prob->dim[1], prob->dim[2], cv->dim[0], cv->dim[1],
                           cv->dim[2]);
    if (!(full == 0 || full == 1 || full == 255))
        return vw__err(ctx, VW_ERR_ARG, "probability volume: full scale %g is not 1 or 255",
                       full);
    size_t n = vw_volume_count(prob);
    double hi = 0;
    for (size_t v = 0; v < n; v++) {
        double x = vw_volume_get_index(prob, v);
        if (!isfinite(x) || x < 0)
            return vw__err(ctx, VW_ERR_ARG, "probability volume: voxel %zu is %g (expected "
                           "0..1 or 0..255)", v, x);
        if (x > hi)
            hi = x;
    }
    if (full == 0)
        full = hi > 1 ? 255 : 1;
    if (hi > full)
        return vw__err(ctx, VW_ERR_ARG, "probability volume: values up to %g, above its full "
                       "scale %g", hi, full);
    size_t bpv = (size_t)cv->channels + 1;
    uint8_t *a = cv->data + cv->channels;
    for (size_t v = 0; v < n; v++, a += bpv) {
        *a = (uint8_t)lrint(*a * (vw_volume_get_index(prob, v) / full));
        /* a transparent voxel is all zero, as vw_classified_cut leaves it */
        if (!*a)
            memset(a - cv->channels, 0, (size_t)cv->channels);
    }
    return VW_OK;
}

int vw_volume_place_nearest(vw_ctx *ctx, vw_volume **out, const vw_volume *vol,
                            const vw_grid *grid)
{
    *out = NULL;
    int st = vw_volume_new(ctx, out, grid->dim, vol->type);
    if (st)
        return vw__err_prefix(ctx, "placing a volume on a grid");
    memcpy((*out)->spacing, grid->spacing, sizeof grid->spacing);
    memcpy((*out)->origin, grid->origin, sizeof grid->origin);
    (*out)->orient = vol->orient;
    size_t es = vw_type_size(vol->type);
    /* per axis, each grid index's source index, or SIZE_MAX outside */
    size_t *map[3] = { NULL, NULL, NULL };
    for (int a = 0; a < 3 && !st; a++) {
        map[a] = vw__calloc(ctx, grid->dim[a], sizeof *map[a]);
        if (!map[a]) {
            st = ctx->status;
            break;
        }
        for (size_t i = 0; i < grid->dim[a]; i++) {
            double u = (grid->origin[a] + (double)i * grid->spacing[a] - vol->origin[a]) /
                       vol->spacing[a];
            /* a hair of tolerance: a position half way rounds the same way
             * on every axis and on every machine */
            double r = floor(u + 0.5 + 1e-9);
            map[a][i] = r >= 0 && r < (double)vol->dim[a] ? (size_t)r : SIZE_MAX;
        }
    }
    if (!st) {
        uint8_t *o = (*out)->data;
        const uint8_t *s = vol->data;
        for (size_t k = 0; k < grid->dim[2]; k++)
            for (size_t j = 0; j < grid->dim[1]; j++)
                for (size_t i = 0; i < grid->dim[0]; i++, o += es) {
                    size_t si = map[0][i], sj = map[1][j], sk = map[2][k];
                    if (si == SIZE_MAX || sj == SIZE_MAX || sk == SIZE_MAX)
                        continue;
                    memcpy(o, s + ((sk * vol->dim[1] + sj) * vol->dim[0] + si) * es, es);
                }
    }
    for (int a = 0; a < 3; a++)
        vw__free(ctx, map[a]);
    if (st) {
        vw_volume_free(*out);
        *out = NULL;
        return vw__err_prefix(ctx, "placing a volume on a grid");
    }
    return VW_OK;
}
