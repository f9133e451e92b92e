/* labels.c - label maps (segmentations) classified by a color table, or
 * modulating an intensity classification.
 *
 * A label map is piecewise constant: drawn voxel by voxel its surfaces
 * are staircases at voxel size.  The indicator of the drawn labels is
 * smoothed instead and its 0.5 level drawn as an isosurface (Levoy's
 * classification of a smooth field, as scan-converted geometry is), so a
 * boundary falls between voxels and its normal comes from the smoothed
 * indicator's gradient. */
#include "vw_internal.h"

#include <math.h>
#include <string.h>

/* The table entry of the label value v, NULL when not drawn; -1 in *bad
 * for a value that is no label. */
static const vw_label_color *entry(const vw_color_table *t, double v, int *bad)
{
    if (!(v >= 0 && v <= VW_MAX_LABEL) || v != floor(v)) {
        *bad = 1;
        return NULL;
    }
    long l = (long)v;
    if (l > t->max_label || !t->entry[l].defined)
        return NULL;
    return &t->entry[l];
}

static int bad_voxel(vw_ctx *ctx, const vw_volume *lab, size_t v)
{
    return vw__err(ctx, VW_ERR_ARG, "label map: voxel %zu is %g, not a label in 0..%d", v,
                   vw_volume_get_index(lab, v), VW_MAX_LABEL);
}

enum { IND, ALPHA, R, G, B, NCH };

int vw_classify_labels(vw_ctx *ctx, vw_classified **out, const vw_volume *labels,
                       const vw_color_table *t, double smooth, const vw_params *p)
{
    *out = NULL;
    if (!(smooth >= 0 && smooth <= 64))
        return vw__err(ctx, VW_ERR_ARG, "label map: smoothing %g must be in [0, 64] voxels",
                       smooth);
    size_t n = vw_volume_count(labels);
    vw_volume *ch[NCH] = { NULL };
    int st = VW_OK;
    for (int c = 0; c < NCH && !st; c++) {
        st = vw_volume_new(ctx, &ch[c], labels->dim, VW_F32);
        if (!st)
            memcpy(ch[c]->spacing, labels->spacing, sizeof labels->spacing);
    }
    for (size_t v = 0; v < n && !st; v++) {
        int bad = 0;
        const vw_label_color *e = entry(t, vw_volume_get_index(labels, v), &bad);
        if (bad)
            st = bad_voxel(ctx, labels, v);
        else if (e && e->alpha > 0) {
            ((float *)ch[IND]->data)[v] = 1;
            ((float *)ch[ALPHA]->data)[v] = (float)e->alpha;
            for (int k = 0; k < 3; k++)
                ((float *)ch[R + k]->data)[v] = (float)e->rgb[k];
        }
    }
    for (int c = 0; c < NCH && !st && smooth > 0; c++) {
        vw_volume *b = NULL;
        st = vw_volume_blur(ctx, &b, ch[c], smooth);
        if (!st) {
            vw_volume_free(ch[c]);
            ch[c] = b;
        }
    }
    vw_geometry geo = { ch[IND], NULL };
    if (!st && !(geo.rgb = vw__calloc(ctx, n, 3)))
        st = ctx->status;
    const float *ind = st ? NULL : ch[IND]->data;
    for (size_t v = 0; v < n && !st; v++) {
        float w = ind[v];
        for (int k = 0; k < 3 && w > 0; k++) {
            double c = ((const float *)ch[R + k]->data)[v] / w;
            geo.rgb[3 * v + k] = (uint8_t)lrint(255 * (c > 1 ? 1 : c));
        }
    }
    vw_classified *cv = NULL;
    if (!st) {
        vw_params q;
        if (p)
            q = *p;
        else
            vw_params_init(&q);
        vw_transfer_init(&q.transfer);
        q.transfer.niso = 1;
        q.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 1.0, 1.0, { 1, 1, 1 } };
        q.blur_opacity = 0;
        st = vw_geometry_classify(ctx, &cv, &geo, &q);
    }
    /* the opacity of the nearby labels, as their color */
    for (size_t v = 0; v < n && !st; v++) {
        uint8_t *a = cv->data + 4 * v + 3;
        float w = ind[v];
        double al = w > 0 ? ((const float *)ch[ALPHA]->data)[v] / w : 0;
        *a = (uint8_t)lrint(*a * (al > 1 ? 1 : al));
        if (!*a)
            memset(a - 3, 0, 3);
    }
    vw__free(ctx, geo.rgb);
    for (int c = 0; c < NCH; c++)
        vw_volume_free(ch[c]);
    if (st) {
        vw_classified_free(cv);
        return vw__err_prefix(ctx, "classifying a label map");
    }
    *out = cv;
    return VW_OK;
}

int vw_classified_tint(vw_ctx *ctx, vw_classified **cv, const vw_volume *labels,
                       const vw_color_table *t)
{
    vw_classified *d = *cv;
    for (int a = 0; a < 3; a++)
        if (labels->dim[a] != d->dim[a])
            return vw__err(ctx, VW_ERR_ARG, "label map of %zux%zux%zu voxels for a classified "
                           "volume of %zux%zux%zu: it must be on the same grid",
                           labels->dim[0], labels->dim[1], labels->dim[2], d->dim[0],
                           d->dim[1], d->dim[2]);
    size_t n = vw_volume_count(labels);
    for (size_t v = 0; v < n; v++) {
        int bad = 0;
        entry(t, vw_volume_get_index(labels, v), &bad);
        if (bad)
            return bad_voxel(ctx, labels, v);
    }
    if (d->channels == 1) {
        vw_classified *rgb;
        int st = vw__classified_rgb(ctx, &rgb, d, "coloring by labels");
        if (st)
            return st;
        vw_classified_free(d);
        *cv = d = rgb;
    }
    for (size_t v = 0; v < n; v++) {
        int bad = 0;
        double l = vw_volume_get_index(labels, v);
        const vw_label_color *e = l ? entry(t, l, &bad) : NULL;
        if (!e)
            continue;
        uint8_t *o = d->data + 4 * v;
        for (int k = 0; k < 3; k++)
            o[k] = (uint8_t)lrint(o[k] * e->rgb[k]);
    }
    return VW_OK;
}
