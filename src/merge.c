/* merge.c - merging classified volumes voxel by voxel (Levoy's "true 3-D
 * merge of two or more visualizations"), and placing one volume on
 * another's grid by their physical frames.
 *
 * The merge happens before the run-length encodings, on the classified
 * volume itself, so visibility in depth is right for either renderer
 * (the volumes interleave along every ray as their voxels do) and a
 * rotation costs nothing more per frame. */
#include "vw_internal.h"

#include <math.h>
#include <string.h>

void vw_classified_grid(const vw_classified *cv, const vw_volume *vol, const vw_params *p,
                        vw_grid *out)
{
    for (int a = 0; a < 3; a++) {
        out->dim[a] = cv->dim[a];
        out->spacing[a] = cv->spacing[a];
        out->origin[a] = vol->origin[a];
        if (p && p->prep.crop)
            out->origin[a] += (double)p->prep.crop_lo[a] * vol->spacing[a];
    }
}

int vw__classified_rgb(vw_ctx *ctx, vw_classified **out, const vw_classified *g,
                       const char *what)
{
    int st = vw_classified_new(ctx, out, g->dim, g->spacing, 3);
    if (st)
        return vw__err_prefix(ctx, "%s", what);
    size_t n = g->dim[0] * g->dim[1] * g->dim[2];
    const uint8_t *s = g->data;
    uint8_t *d = (*out)->data;
    for (size_t i = 0; i < n; i++, s += 2, d += 4) {
        d[0] = d[1] = d[2] = s[0];
        d[3] = s[1];
    }
    if (g->normal) {
        if ((st = vw_classified_add_normals(*out))) {
            vw_classified_free(*out);
            *out = NULL;
            return vw__err_prefix(ctx, "%s", what);
        }
        memcpy((*out)->normal, g->normal, n * sizeof *g->normal);
    }
    return VW_OK;
}

int vw__classified_same_lighting(vw_ctx *ctx, const vw_classified *a, const vw_classified *b,
                                 const char *what)
{
    if (!a->normal == !b->normal)
        return VW_OK;
    return vw__err(ctx, VW_ERR_ARG, "%s: one volume is classified for baked lighting, the "
                   "other for camera lighting (with normals): classify both the same way",
                   what);
}

int vw_classified_merge(vw_ctx *ctx, vw_classified **dst, const vw_classified *src)
{
    vw_classified *d = *dst;
    for (int a = 0; a < 3; a++)
        if (d->dim[a] != src->dim[a])
            return vw__err(ctx, VW_ERR_ARG, "merging classified volumes of %zux%zux%zu and "
                           "%zux%zux%zu voxels: resample one onto the other's grid first",
                           d->dim[0], d->dim[1], d->dim[2], src->dim[0], src->dim[1],
                           src->dim[2]);
    int st = vw__classified_same_lighting(ctx, d, src, "merging");
    if (st)
        return st;
    if (d->channels < src->channels) {
        vw_classified *rgb;
        st = vw__classified_rgb(ctx, &rgb, d, "merging");
        if (st)
            return st;
        vw_classified_free(d);
        *dst = d = rgb;
    }
    int cd = d->channels, cs = src->channels;
    size_t n = d->dim[0] * d->dim[1] * d->dim[2];
    uint8_t *p = d->data;
    const uint8_t *q = src->data;
    for (size_t i = 0; i < n; i++, p += cd + 1, q += cs + 1) {
        unsigned a2 = q[cs];
        if (!a2)
            continue;
        unsigned a1 = p[cd];
        if (d->normal && a2 > a1) /* the more opaque contribution's surface */
            d->normal[i] = src->normal[i];
        /* 1 - (1 - a1)(1 - a2) in bytes */
        double A1 = a1 / 255.0, A2 = a2 / 255.0, sum = A1 + A2;
        p[cd] = (uint8_t)lrint(255 * (1 - (1 - A1) * (1 - A2)));
        for (int c = 0; c < cd; c++) {
            double c1 = p[c], c2 = q[cs == 1 ? 0 : c];
            p[c] = (uint8_t)lrint((A1 * c1 + A2 * c2) / sum);
        }
    }
    return VW_OK;
}

int vw_classified_resample(vw_ctx *ctx, vw_classified **out, const vw_classified *src,
                           const double src_origin[3], const vw_grid *grid)
{
    *out = NULL;
    int st = vw_classified_new(ctx, out, grid->dim, grid->spacing, src->channels);
    if (!st && src->normal && (st = vw_classified_add_normals(*out))) {
        vw_classified_free(*out);
        *out = NULL;
    }
    if (st)
        return vw__err_prefix(ctx, "resampling a classified volume");
    int ch = src->channels, bpv = ch + 1;
    double ls = fmin(src->spacing[0], fmin(src->spacing[1], src->spacing[2]));
    double lg = fmin(grid->spacing[0], fmin(grid->spacing[1], grid->spacing[2]));
    double expo = lg / ls;
    const size_t *sd = src->dim;
    uint8_t *o = (*out)->data;
    uint16_t *on = (*out)->normal;
    /* per axis, for each grid index: the source cell and weight, or -1
     * when outside the source */
    for (size_t k = 0; k < grid->dim[2]; k++) {
        if (vw_ctx_interrupted(ctx)) {
            vw_classified_free(*out);
            *out = NULL;
            return vw__err(ctx, VW_ERR_INTERRUPTED, "resampling a classified volume: "
                           "interrupted");
        }
        for (size_t j = 0; j < grid->dim[1]; j++)
            for (size_t i = 0; i < grid->dim[0]; i++, o += bpv, on += on != NULL) {
                size_t idx[3] = { i, j, k }, c0[3];
                double w[3];
                int outside = 0;
                for (int a = 0; a < 3 && !outside; a++) {
                    double u = (grid->origin[a] + (double)idx[a] * grid->spacing[a] -
                                src_origin[a]) / src->spacing[a];
                    /* a hair of tolerance: a grid voxel on the source's
                     * boundary is inside */
                    if (u < -1e-9 || u > (double)(sd[a] - 1) + 1e-9) {
                        outside = 1;
                        break;
                    }
                    if (u < 0)
                        u = 0;
                    double f = floor(u);
                    if (f >= (double)(sd[a] - 1))
                        f = sd[a] > 1 ? (double)(sd[a] - 2) : 0;
                    c0[a] = (size_t)f;
                    w[a] = sd[a] > 1 ? u - f : 0;
                }
                if (outside)
                    continue;
                double acc[4] = { 0, 0, 0, 0 }, nacc[3] = { 0, 0, 0 };
                int ncode = -1; /* the corners' one code, or -2: several */
                for (int corner = 0; corner < 8; corner++) {
                    double wt = 1;
                    size_t at[3];
                    for (int a = 0; a < 3; a++) {
                        int up = (corner >> a) & 1;
                        if (up && sd[a] == 1)
                            wt = 0;
                        at[a] = c0[a] + (size_t)up;
                        wt *= up ? w[a] : 1 - w[a];
                    }
                    if (wt == 0)
                        continue;
                    size_t at_i = (at[2] * sd[1] + at[1]) * sd[0] + at[0];
                    const uint8_t *v = src->data + at_i * (size_t)bpv;
                    double al = v[ch] / 255.0;
                    for (int c = 0; c < ch; c++)
                        acc[c] += wt * al * v[c];
                    acc[3] += wt * al;
                    if (on && v[ch]) {
                        /* the normal weighted as the color is (code 0, no
                         * gradient, decodes to a zero vector: it adds
                         * nothing) */
                        uint16_t code = src->normal[at_i];
                        ncode = ncode == -1 || ncode == code ? code : -2;
                        double nv[3];
                        vw_normal_decode(code, nv);
                        for (int a = 0; a < 3; a++)
                            nacc[a] += wt * al * nv[a];
                    }
                }
                if (acc[3] <= 0)
                    continue;
                for (int c = 0; c < ch; c++) {
                    double s = acc[c] / acc[3];
                    o[c] = (uint8_t)lrint(s > 255 ? 255 : s);
                }
                double a = acc[3] > 1 ? 1 : acc[3];
                if (expo != 1)
                    a = 1 - pow(1 - a, expo);
                o[ch] = (uint8_t)lrint(255 * a);
                /* one code kept as it is (on the octahedron's folds a
                 * direction has several codes), else the sum renormalized by
                 * the encoder; opposite normals that cancel leave no
                 * gradient (code 0) */
                if (on && o[ch] && ncode >= 0)
                    *on = (uint16_t)ncode;
                else if (on && o[ch] &&
                         nacc[0] * nacc[0] + nacc[1] * nacc[1] + nacc[2] * nacc[2] > 1e-12)
                    *on = vw_normal_encode(nacc);
            }
    }
    return VW_OK;
}
