/* precompute.c - the one door of the precompute: parameters, and the
 * input volume to classified voxels (dense, or straight into run-length
 * encodings).  It drives the streaming classifier (slicer.c), which runs
 * the kernels of prep.c, gradient.c, shade.c and classify.c; none of
 * those calls back up into this file. */
#include "rle_build.h"
#include "slicer.h"

#include <stdio.h>
#include <string.h>

void vw_params_init(vw_params *p)
{
    memset(p, 0, sizeof *p);
    vw_prep_opts_init(&p->prep);
    vw_shading_init(&p->shading);
    vw_transfer_init(&p->transfer);
    p->color = 1;
    vw_transfer *t = &p->transfer;
    t->nopacity = 2;
    t->opacity_x[0] = 0.2;
    t->opacity_a[0] = 0.0;
    t->opacity_x[1] = 0.5;
    t->opacity_a[1] = 0.9;
    t->opacity_unit = VW_UNIT_WINDOW;
    t->ngradient = 2;
    t->gradient_x[0] = 0.0;
    t->gradient_a[0] = 0.0;
    t->gradient_x[1] = 0.25;
    t->gradient_a[1] = 1.0;
}

/* ---- the whole precompute: through the streaming classifier ---- */

/* The checks both entries share: a context to report to, somewhere to put
 * the result, and a volume the kernels can read (they trust its type,
 * dims and data from here on). */
static int check_input(vw_ctx *ctx, const void *out, const vw_volume *vol, const vw_params *p,
                       const char *what)
{
    if (!ctx)
        return VW_ERR_ARG;
    if (!out)
        return vw__err(ctx, VW_ERR_ARG, "%s: no place for the result", what);
    if (!vol || !p)
        return vw__err(ctx, VW_ERR_ARG, "%s: no volume or no parameters", what);
    if (!vol->data || vw_type_size(vol->type) == 0 || !vol->dim[0] || !vol->dim[1] ||
        !vol->dim[2])
        return vw__err(ctx, VW_ERR_ARG, "%s: the volume has no data, an unknown type or an "
                       "empty axis", what);
    return VW_OK;
}

int vw_classify_volume(vw_ctx *ctx, vw_classified **out, const vw_volume *vol,
                       const vw_params *p)
{
    if (out)
        *out = NULL;
    int st = check_input(ctx, out, vol, p, "classifying");
    if (st)
        return st;
    vw__slicer *s;
    vw_classified *cv = NULL;
    size_t dim[3];
    double spacing[3];
    int color;
    if ((st = vw__slicer_new(ctx, &s, vol, p)))
        return st;
    vw__slicer_info(s, dim, spacing, &color);
    st = vw_classified_new(ctx, &cv, dim, spacing, color);
    if (!st)
        st = vw__slicer_slices(s, 0, dim[2], cv->data);
    vw__slicer_free(s);
    if (st) {
        vw_classified_free(cv);
        return vw__err_prefix(ctx, "classifying");
    }
    *out = cv;
    return VW_OK;
}

/* ---- the low-memory precompute: classified z-slices go straight from
 * the streaming classifier into the run-length encoder (rle.c), so the
 * dense classified volume never exists ---- */

static int slicer_get(void *user, size_t k0, size_t k1, uint8_t *buf, const uint8_t **out)
{
    *out = buf;
    return vw__slicer_slices(user, k0, k1, buf);
}

int vw_rle_classify(vw_ctx *ctx, vw_rle **out, const vw_volume *vol, const vw_params *p,
                    double min_opacity)
{
    if (out)
        *out = NULL;
    int st = check_input(ctx, out, vol, p, "classifying into run-length encodings");
    if (st)
        return st;
    if (!(min_opacity >= 0 && min_opacity <= 1))
        return vw__err(ctx, VW_ERR_ARG, "run-length encoding: minimum opacity %g is not in "
                       "0..1", min_opacity);
    vw__slicer *s;
    if ((st = vw__slicer_new(ctx, &s, vol, p)))
        return st;
    size_t dim[3];
    double spacing[3];
    int color;
    vw__slicer_info(s, dim, spacing, &color);
    vw__slice_src src = { slicer_get, s, 0 };
    st = vw__rle_stream(ctx, out, dim, spacing, color, min_opacity, &src);
    vw__slicer_free(s);
    return st;
}

/* ---- description for caches ---- */

static const char *unit_suffix(int unit)
{
    return unit == VW_UNIT_WINDOW ? "w" : unit == VW_UNIT_SIGMA ? "s" : "";
}

#define APPEND(...)                                                                    \
    do {                                                                               \
        int n_ = snprintf(buf + (len < size ? len : size), len < size ? size - len : 0, \
                          __VA_ARGS__);                                                \
        len += n_ > 0 ? (size_t)n_ : 0;                                                \
    } while (0)

int vw_params_describe(const vw_params *p, char *buf, size_t size)
{
    static const char *const modes[] = { "percentile", "value", "sigma" };
    size_t len = 0;
    const vw_prep_opts *o = &p->prep;
    const vw_shading *s = &p->shading;
    const vw_transfer *t = &p->transfer;
    if (size)
        buf[0] = 0;
    APPEND("window=%s:%g,%g", modes[o->window_mode >= 0 && o->window_mode < 3 ? o->window_mode : 0],
           o->window[0], o->window[1]);
    if (o->blur > 0) APPEND(" blur=%g", o->blur);
    APPEND(" supersample=%g,%g,%g%s", o->supersample[0], o->supersample[1], o->supersample[2],
           o->isotropic ? " isotropic" : "");
    if (o->crop)
        APPEND(" crop=%zu:%zu,%zu:%zu,%zu:%zu", o->crop_lo[0], o->crop_hi[0], o->crop_lo[1],
               o->crop_hi[1], o->crop_lo[2], o->crop_hi[2]);
    for (int n = 0; n < t->niso; n++)
        APPEND(" iso=%g%s:%g:%g:%g,%g,%g", t->iso[n].value, unit_suffix(t->iso[n].unit),
               t->iso[n].alpha, t->iso[n].r, t->iso[n].color[0], t->iso[n].color[1],
               t->iso[n].color[2]);
    for (int n = 0; n < t->ntissue; n++)
        APPEND(" tissue=%g%s:%g:%g,%g,%g", t->tissue[n].value, unit_suffix(t->tissue[n].unit),
               t->tissue[n].alpha, t->tissue[n].color[0], t->tissue[n].color[1],
               t->tissue[n].color[2]);
    if (t->nopacity) {
        APPEND(" opacity-ramp=");
        for (int i = 0; i < t->nopacity; i++)
            APPEND("%s%g%s:%g", i ? "," : "", t->opacity_x[i], unit_suffix(t->opacity_unit),
                   t->opacity_a[i]);
    }
    if (t->ngradient) {
        APPEND(" gradient-ramp=");
        for (int i = 0; i < t->ngradient; i++)
            APPEND("%s%g:%g", i ? "," : "", t->gradient_x[i], t->gradient_a[i]);
    }
    if (t->gradient_max > 0) APPEND(" gradient-max=%g", t->gradient_max);
    if (p->blur_opacity > 0) APPEND(" blur-opacity=%g", p->blur_opacity);
    APPEND(" color=%s light=%g,%g,%g viewer=%g,%g,%g ambient=%g,%g,%g diffuse=%g,%g,%g "
           "specular=%g,%g,%g shininess=%g depth-cue=%g,%g %s",
           p->color == 3 ? "rgb" : "gray", s->light[0], s->light[1], s->light[2], s->viewer[0],
           s->viewer[1], s->viewer[2], s->ambient[0], s->ambient[1], s->ambient[2],
           s->diffuse[0], s->diffuse[1], s->diffuse[2], s->specular[0], s->specular[1],
           s->specular[2], s->shininess, s->depth_cue[0], s->depth_cue[1],
           s->two_sided ? "two-sided" : "one-sided");
    return (int)len;
}
