/* labels.c - label maps (segmentations) classified by a color table, or
 * modulating an intensity classification.
 *
 * A label map is piecewise constant: drawn voxel by voxel its surfaces
 * are staircases at voxel size.  The indicator of the drawn labels is
 * smoothed instead and its 0.5 level drawn as an isosurface (Levoy's
 * classification of a smooth field, as scan-converted geometry is), so a
 * boundary falls between voxels and its normal comes from the smoothed
 * indicator's gradient. */
#include "render_common.h"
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

/* Voxel v's label into *l and its table entry into *e if drawn (alpha >
 * 0; else NULL); an error for a value that is no label. */
static int drawn_at(vw_ctx *ctx, const vw_volume *labels, const vw_color_table *t, size_t v,
                    double *l, const vw_label_color **e)
{
    int bad = 0;
    *l = vw_volume_get_index(labels, v);
    *e = entry(t, *l, &bad);
    if (bad)
        return bad_voxel(ctx, labels, v);
    if (*e && !((*e)->alpha > 0))
        *e = NULL;
    return VW_OK;
}

/* *v blurred by sigma voxels (replaced), or kept for sigma 0. */
static int smooth_volume(vw_ctx *ctx, vw_volume **v, double sigma)
{
    vw_volume *b = NULL;
    int st = sigma > 0 ? vw_volume_blur(ctx, &b, *v, sigma) : VW_OK;
    if (b) {
        vw_volume_free(*v);
        *v = b;
    }
    return st;
}

/* The drawn labels (only < 0) or label `only` alone, classified by q: the
 * 0.5 level of their smoothed indicator, each voxel the smoothed mean
 * color and opacity of the nearby drawn labels.  own, for one label: the
 * smoothed indicator of all drawn labels, against which the label's
 * share of a voxel decides where its surface lies: where two labels
 * touch, each one's on its own side, as opaque as the whole surface;
 * against the background (a share of 1) nothing changes. */
static int draw(vw_ctx *ctx, vw_classified **out, const vw_volume *labels,
                const vw_color_table *t, double smooth, long only, const float *own,
                const vw_params *q)
{
    size_t n = vw_volume_count(labels);
    vw_volume *ch[NCH] = { NULL };
    int st = VW_OK;
    for (int c = 0; c < NCH && !st; c++) {
        st = vw_volume_new(ctx, &ch[c], labels->dim, VW_F32);
        if (!st)
            memcpy(ch[c]->spacing, labels->spacing, sizeof labels->spacing);
    }
    for (size_t v = 0; v < n && !st; v++) {
        double l;
        const vw_label_color *e;
        st = drawn_at(ctx, labels, t, v, &l, &e);
        if (!st && e && (only < 0 || l == (double)only)) {
            ((float *)ch[IND]->data)[v] = 1;
            ((float *)ch[ALPHA]->data)[v] = (float)e->alpha;
            for (int k = 0; k < 3; k++)
                ((float *)ch[R + k]->data)[v] = (float)e->rgb[k];
        }
    }
    for (int c = 0; c < NCH && !st; c++)
        st = smooth_volume(ctx, &ch[c], smooth);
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
        vw_params r = *q;
        vw_transfer_init(&r.transfer);
        r.transfer.niso = 1;
        r.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 1.0, 1.0, { 1, 1, 1 } };
        r.blur_opacity = 0;
        st = vw_geometry_classify(ctx, &cv, &geo, &r);
    }
    /* the opacity of the nearby labels, as their color */
    for (size_t v = 0; v < n && !st; v++) {
        uint8_t *a = cv->data + 4 * v + 3;
        float w = ind[v];
        double al = w > 0 ? ((const float *)ch[ALPHA]->data)[v] / w : 0;
        if (!own) {
            *a = (uint8_t)lrint(*a * (al > 1 ? 1 : al));
        } else {
            double x = *a * (al > 1 ? 1 : al) / 255;
            /* the label's share sh: none where it is the minority (a ramp
             * over 0.4 .. 0.6, not a step, which the voxels would dither);
             * on its side of a boundary with another label the optical
             * depth up to twice (at sh = 1/2), since the ray crosses half
             * the surface's thickness there */
            double sh = own[v] > w ? w / own[v] : 1, k = (sh - 0.4) / 0.2;
            k = k < 0 ? 0 : k > 1 ? 1 : k;
            *a = (uint8_t)lrint(255 * k * (1 - pow(1 - x, 3 - 2 * fmax(sh, 0.5))));
        }
        if (!*a) {
            memset(a - 3, 0, 3);
            if (cv->normal)
                cv->normal[v] = 0;
        }
    }
    vw__free(ctx, geo.rgb);
    for (int c = 0; c < NCH; c++)
        vw_volume_free(ch[c]);
    if (st) {
        vw_classified_free(cv);
        return st;
    }
    *out = cv;
    return VW_OK;
}

/* The central difference of f along axis a at voxel p (one-sided at a
 * border, 0 along an axis of one voxel), per physical unit. */
static double diff_at(const vw_volume *f, const size_t p[3], int a)
{
    size_t lo[3] = { p[0], p[1], p[2] }, hi[3] = { p[0], p[1], p[2] };
    if (f->dim[a] < 2)
        return 0;
    if (lo[a] > 0)
        lo[a]--;
    if (hi[a] + 1 < f->dim[a])
        hi[a]++;
    return (vw_volume_get(f, hi[0], hi[1], hi[2]) - vw_volume_get(f, lo[0], lo[1], lo[2])) /
           ((double)(hi[a] - lo[a]) * f->spacing[a]);
}

/* grad f at the physical point x: the central differences of the eight
 * voxels around it blended trilinearly (the point clamped into the
 * volume), so it is the voxel's own on a shared grid. */
static void gradient_near(const vw_volume *f, const double x[3], double g[3])
{
    size_t b[3];
    double w[3];
    for (int a = 0; a < 3; a++) {
        double u = (x[a] - f->origin[a]) / f->spacing[a], top = (double)(f->dim[a] - 1);
        u = u < 0 ? 0 : u > top ? top : u;
        b[a] = (size_t)floor(u);
        if (b[a] + 1 >= f->dim[a])
            b[a] = f->dim[a] > 1 ? f->dim[a] - 2 : 0;
        w[a] = f->dim[a] > 1 ? u - (double)b[a] : 0;
        g[a] = 0;
    }
    for (int c = 0; c < 8; c++) {
        size_t p[3];
        double wc = 1;
        for (int a = 0; a < 3; a++) {
            int up = (c >> a) & 1;
            if (up && f->dim[a] < 2) {
                wc = 0;
                break;
            }
            p[a] = b[a] + (size_t)up;
            wc *= up ? w[a] : 1 - w[a];
        }
        for (int a = 0; a < 3 && wc > 0; a++)
            g[a] += wc * diff_at(f, p, a);
    }
}

/* The normal codes of cv's drawn voxels from the intensity's gradient,
 * N = -grad f / |grad f| turned to the label surface's side (an
 * intensity may fall or rise into a label); without a gradient the
 * label's normal stays. */
static void intensity_normals(vw_classified *cv, const vw_volume *labels,
                              const vw_volume *intensity)
{
    size_t v = 0;
    for (size_t k = 0; k < cv->dim[2]; k++)
        for (size_t j = 0; j < cv->dim[1]; j++)
            for (size_t i = 0; i < cv->dim[0]; i++, v++) {
                if (!cv->data[4 * v + 3])
                    continue;
                const size_t idx[3] = { i, j, k };
                double x[3], g[3], m[3], dot = 0;
                for (int a = 0; a < 3; a++)
                    x[a] = labels->origin[a] + (double)idx[a] * labels->spacing[a];
                gradient_near(intensity, x, g);
                vw_normal_decode(cv->normal[v], m);
                for (int a = 0; a < 3; a++)
                    dot -= g[a] * m[a];
                if (g[0] == 0 && g[1] == 0 && g[2] == 0)
                    continue;
                for (int a = 0; a < 3; a++)
                    g[a] = dot < 0 ? g[a] : -g[a];
                cv->normal[v] = vw_normal_encode(g);
            }
}

/* The camera mode's volume of material colors and normals shaded for the
 * reference view of s (equation 2 with its depth), as the baked mode
 * stores it: the color times S, clamped; the normal plane dropped. */
static void bake(vw_ctx *ctx, vw_classified *cv, const vw_shading *s)
{
    double v[3], len = sqrt(s->viewer[0] * s->viewer[0] + s->viewer[1] * s->viewer[1] +
                            s->viewer[2] * s->viewer[2]);
    for (int a = 0; a < 3; a++)
        v[a] = len > 0 ? s->viewer[a] / len : 0;
    double d0, dstep[3];
    vw__depth_plane(v, cv->dim, cv->spacing, &d0, dstep);
    size_t n = 0;
    for (size_t k = 0; k < cv->dim[2]; k++)
        for (size_t j = 0; j < cv->dim[1]; j++)
            for (size_t i = 0; i < cv->dim[0]; i++, n++) {
                uint8_t *o = cv->data + 4 * n;
                if (!o[3])
                    continue;
                double N[3], S[3];
                vw_normal_decode(cv->normal[n], N);
                vw_shade(s, N, d0 + (double)i * dstep[0] + (double)j * dstep[1] +
                                   (double)k * dstep[2], S);
                for (int c = 0; c < 3; c++) {
                    double x = o[c] * S[c];
                    o[c] = (uint8_t)lrint(x > 255 ? 255 : x);
                }
            }
    vw__free(ctx, cv->normal);
    cv->normal = NULL;
}

void vw_label_opts_init(vw_label_opts *o)
{
    memset(o, 0, sizeof *o);
    o->smooth = 1;
    o->normals = VW_LABEL_NORMALS_LABEL;
}

int vw_classify_labels_with(vw_ctx *ctx, vw_classified **out, const vw_volume *labels,
                            const vw_color_table *t, const vw_label_opts *o,
                            const vw_params *p)
{
    vw_label_opts def;
    *out = NULL;
    if (!o) {
        vw_label_opts_init(&def);
        o = &def;
    }
    if (!(o->smooth >= 0 && o->smooth <= 64))
        return vw__err(ctx, VW_ERR_ARG, "label map: smoothing %g must be in [0, 64] voxels",
                       o->smooth);
    if (o->normals != VW_LABEL_NORMALS_LABEL && o->normals != VW_LABEL_NORMALS_INTENSITY)
        return vw__err(ctx, VW_ERR_ARG, "label map: unknown normals %d", (int)o->normals);
    if (o->normals == VW_LABEL_NORMALS_INTENSITY && !o->intensity)
        return vw__err(ctx, VW_ERR_ARG, "label map: normals from the intensity need the "
                       "intensity volume");
    vw_params q;
    if (p)
        q = *p;
    else
        vw_params_init(&q);
    /* other normals than the indicator's, or several surfaces merged:
     * made in the camera mode (colors and normals apart), baked after */
    int baked = q.lighting != VW_LIGHTING_CAMERA;
    int own = o->normals == VW_LABEL_NORMALS_INTENSITY || o->interfaces;
    if (own)
        q.lighting = VW_LIGHTING_CAMERA;
    vw_classified *cv = NULL;
    int st = VW_OK;
    if (!o->interfaces) {
        st = draw(ctx, &cv, labels, t, o->smooth, -1, NULL, &q);
    } else {
        /* each drawn label its own surface: where two touch, both */
        size_t n = vw_volume_count(labels);
        uint8_t *seen = vw__calloc(ctx, (size_t)t->max_label + 1, 1);
        vw_volume *all = NULL;
        if (!seen)
            st = ctx->status;
        if (!st && !(st = vw_volume_new(ctx, &all, labels->dim, VW_F32)))
            memcpy(all->spacing, labels->spacing, sizeof all->spacing);
        for (size_t v = 0; v < n && !st; v++) {
            double l;
            const vw_label_color *e;
            st = drawn_at(ctx, labels, t, v, &l, &e);
            if (!st && e)
                seen[(long)l] = ((float *)all->data)[v] = 1;
        }
        if (!st)
            st = smooth_volume(ctx, &all, o->smooth);
        for (long l = 0; l <= t->max_label && !st; l++) {
            vw_classified *one = NULL;
            if (!seen[l])
                continue;
            st = draw(ctx, &one, labels, t, o->smooth, l, all->data, &q);
            if (!st && cv)
                st = vw_classified_merge(ctx, &cv, one);
            if (!st && !cv) {
                cv = one;
                one = NULL;
            }
            vw_classified_free(one);
        }
        vw__free(ctx, seen);
        vw_volume_free(all);
        if (!st && !cv) /* nothing drawn */
            st = draw(ctx, &cv, labels, t, o->smooth, -1, NULL, &q);
    }
    if (!st && o->normals == VW_LABEL_NORMALS_INTENSITY) {
        for (int a = 0; a < 3 && !st; a++)
            if (!(o->intensity->spacing[a] > 0))
                st = vw__err(ctx, VW_ERR_ARG, "label map: the intensity volume's spacing "
                             "must be positive");
        if (!st)
            intensity_normals(cv, labels, o->intensity);
    }
    if (!st && own && baked)
        bake(ctx, cv, &q.shading);
    if (st) {
        vw_classified_free(cv);
        return vw__err_prefix(ctx, "classifying a label map");
    }
    *out = cv;
    return VW_OK;
}

int vw_classify_labels(vw_ctx *ctx, vw_classified **out, const vw_volume *labels,
                       const vw_color_table *t, double smooth, const vw_params *p)
{
    vw_label_opts o;
    vw_label_opts_init(&o);
    o.smooth = smooth;
    return vw_classify_labels_with(ctx, out, labels, t, &o, p);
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
