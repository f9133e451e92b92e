/* precompute.c - the one door of the precompute: parameters, and the
 * input volume to classified voxels (dense, or straight into run-length
 * encodings).  It sets up the window (prep.c, stats.c), the shading
 * (shade.c) and the table (classify.c) and has the streaming classifier
 * (slicer.c) run their kernels slab by slab; none of those calls back up
 * into this file. */
#include "precompute.h"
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

/* ---- the streaming precompute ---- */

struct vw__precompute {
    vw_ctx *ctx;
    size_t dim[3];
    double spacing[3];
    int color;
    int camera;           /* VW_LIGHTING_CAMERA: unshaded colors + normal codes */
    vw_volume *own;       /* the prepared f32 copy (blur, resample, crop of wide types) */
    float *wlut;          /* window table of integer types up to 16 bits */
    vw__shader sd;
    vw__ctable tab;
    vw__slicer *slicer;
    vw_classified *whole; /* with an opacity blur: the whole result */
};

static int check_crop(vw_ctx *ctx, const vw_volume *in, const vw_prep_opts *o)
{
    for (int a = 0; a < 3 && o->crop; a++)
        if (o->crop_lo[a] >= o->crop_hi[a] || o->crop_hi[a] > in->dim[a])
            return vw__err(ctx, VW_ERR_ARG, "cropping: axis %c range %zu:%zu is empty or "
                           "outside 0:%zu", "xyz"[a], o->crop_lo[a], o->crop_hi[a],
                           in->dim[a]);
    return VW_OK;
}

/* The source: the input read through its crop box and window, or (for
 * whole-volume preparation) the prepared copy. */
static int setup_source(vw__precompute *pc, vw__slicer_src *src, const vw_volume *vol,
                        const vw_prep_opts *o, vw_prep_info *info, int moments)
{
    vw_ctx *ctx = pc->ctx;
    double off;
    int st = vw__prep_check(ctx, o);
    if (!st)
        st = check_crop(ctx, vol, o);
    if (st)
        return st;
    int lut = vw__value_bins(vol->type, &off) != 0;
    if (vw__prep_is_whole_volume(o, vol->spacing) || (o->crop && !lut)) {
        if ((st = vw_prep(ctx, &pc->own, info, vol, o)))
            return st;
        src->vol = pc->own;
        src->in_place = 1;
        memcpy(src->dim, pc->own->dim, sizeof src->dim);
        memcpy(pc->spacing, pc->own->spacing, sizeof pc->spacing);
        return VW_OK;
    }
    if ((st = vw__prep_window(ctx, vol, o, info, moments)))
        return vw__err_prefix(ctx, "preparing the volume");
    src->vol = vol;
    for (int a = 0; a < 3; a++) {
        src->lo[a] = o->crop ? o->crop_lo[a] : 0;
        src->dim[a] = o->crop ? o->crop_hi[a] - o->crop_lo[a] : vol->dim[a];
    }
    memcpy(pc->spacing, vol->spacing, sizeof pc->spacing);
    src->wlo = info->lo;
    src->wscale = 1.0 / (info->hi - info->lo);
    if (lut) {
        src->wlut = pc->wlut = vw__window_lut(ctx, vol->type, info->lo, info->hi);
        if (!src->wlut)
            return vw__err_prefix(ctx, "preparing the volume");
    }
    return VW_OK;
}


int vw__precompute_new(vw_ctx *ctx, vw__precompute **out, const vw_volume *vol,
                       const vw_params *p)
{
    vw_prep_info info;
    vw_transfer t;
    vw__slicer_src src = { 0 };
    *out = NULL;
    vw__precompute *pc = vw__calloc(ctx, 1, sizeof *pc);
    if (!pc)
        return ctx->status;
    pc->ctx = ctx;
    pc->color = p->color;
    if (p->lighting != VW_LIGHTING_BAKED && p->lighting != VW_LIGHTING_CAMERA) {
        vw__free(ctx, pc);
        return vw__err(ctx, VW_ERR_ARG, "classifying: unknown lighting mode %d", p->lighting);
    }
    pc->camera = p->lighting == VW_LIGHTING_CAMERA;
    /* The camera mode classifies with S = 1 (k_a = 1, no diffuse or
     * specular term, S_max = 1: shading byte 255), so the table's colors
     * are the unshaded material colors; each view shades them. */
    vw_shading unit = p->shading;
    if (pc->camera)
        vw__shading_unlit(&p->shading, &unit);
    int st = setup_source(pc, &src, vol, &p->prep, &info, vw__transfer_uses_sigma(&p->transfer));
    /* the whole-volume preparation does not stop when interrupted: its
     * result is thrown away here instead */
    if (!st && vw_ctx_interrupted(ctx))
        st = vw__err(ctx, VW_ERR_INTERRUPTED, "interrupted");
    memcpy(pc->dim, src.dim, sizeof pc->dim);
    if (!st)
        st = vw__shader_init(ctx, &pc->sd, &unit, p->color, pc->dim, pc->spacing);
    if (!st)
        st = vw__transfer_prepare(ctx, &t, &p->transfer, &info, p->blur_opacity);
    if (!st && (st = vw__slicer_new(ctx, &pc->slicer, &src, &pc->sd, pc->color)))
        vw__err_prefix(ctx, "classifying");
    if (!st && t.gradient_max == 0 && vw__transfer_uses_gmax(&t)) {
        /* the automatic gradient_max needs every voxel's q_g first */
        size_t hist[256];
        if (!(st = vw__slicer_gradient_hist(pc->slicer, hist)))
            t.gradient_max = vw__gradient_max(hist);
    }
    if (st == VW_ERR_INTERRUPTED)
        vw__err_prefix(ctx, "classifying");
    if (!st && (st = vw__ctable_new(ctx, &pc->tab, &t, pc->sd.shade_max, pc->color, pc->sd.nch)))
        vw__err_prefix(ctx, "classifying");
    if (!st)
        vw__slicer_set_table(pc->slicer, &pc->tab);
    if (!st && p->blur_opacity > 0) {
        /* section 5.2's opacity blur needs every slice first */
        st = vw_classified_new(ctx, &pc->whole, pc->dim, pc->spacing, pc->color);
        if (!st && pc->camera)
            st = vw_classified_add_normals(pc->whole);
        if (!st)
            st = vw__slicer_slices(pc->slicer, 0, pc->dim[2], pc->whole->data,
                                   pc->whole->normal);
        if (!st)
            st = vw__blur_opacity(ctx, pc->whole, p->blur_opacity);
        if (st)
            vw__err_prefix(ctx, "classifying");
    }
    if (st) {
        vw__precompute_free(pc);
        return st;
    }
    *out = pc;
    return VW_OK;
}

void vw__precompute_info(const vw__precompute *pc, size_t dim[3], double spacing[3],
                         int *color, int *camera)
{
    if (camera)
        *camera = pc->camera;
    memcpy(dim, pc->dim, sizeof pc->dim);
    memcpy(spacing, pc->spacing, sizeof pc->spacing);
    *color = pc->color;
}

int vw__precompute_slices(vw__precompute *pc, size_t k0, size_t k1, uint8_t *out,
                          uint16_t *nrm)
{
    if (!pc->camera)
        nrm = NULL;
    if (!pc->whole || k0 > k1 || k1 > pc->dim[2]) /* the slicer reports a bad range */
        return vw__slicer_slices(pc->slicer, k0, k1, out, nrm);
    size_t slice = pc->dim[0] * pc->dim[1], bytes = slice * (size_t)(pc->color + 1);
    memcpy(out, pc->whole->data + k0 * bytes, (k1 - k0) * bytes);
    if (nrm)
        memcpy(nrm, pc->whole->normal + k0 * slice, (k1 - k0) * slice * sizeof *nrm);
    return VW_OK;
}

void vw__precompute_free(vw__precompute *pc)
{
    if (!pc)
        return;
    vw_ctx *ctx = pc->ctx;
    vw__slicer_free(pc->slicer);
    vw_volume_free(pc->own);
    vw__free(ctx, pc->wlut);
    vw__ctable_free(ctx, &pc->tab);
    vw_classified_free(pc->whole);
    vw__free(ctx, pc);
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

int vw_params_resolve(vw_ctx *ctx, const vw_volume *vol, const vw_params *p,
                      vw_prep_info *info, vw_transfer *resolved)
{
    vw_prep_info tmp;
    int st = check_input(ctx, info ? (void *)info : (void *)&tmp, vol, p, "resolving the "
                         "parameters");
    if (!info)
        info = &tmp;
    if (!st)
        st = vw__prep_check(ctx, &p->prep);
    if (!st)
        st = vw__prep_window(ctx, vol, &p->prep, info, 1);
    if (!st && resolved)
        st = vw_transfer_resolve(ctx, resolved, &p->transfer, info);
    return st ? vw__err_prefix(ctx, "resolving the parameters") : VW_OK;
}

int vw_classify_volume(vw_ctx *ctx, vw_classified **out, const vw_volume *vol,
                       const vw_params *p)
{
    if (out)
        *out = NULL;
    int st = check_input(ctx, out, vol, p, "classifying");
    if (st)
        return st;
    vw__precompute *s;
    vw_classified *cv = NULL;
    size_t dim[3];
    double spacing[3];
    int color, camera;
    if ((st = vw__precompute_new(ctx, &s, vol, p)))
        return st;
    vw__precompute_info(s, dim, spacing, &color, &camera);
    st = vw_classified_new(ctx, &cv, dim, spacing, color);
    if (!st && camera)
        st = vw_classified_add_normals(cv);
    if (!st)
        st = vw__precompute_slices(s, 0, dim[2], cv->data, cv->normal);
    vw__precompute_free(s);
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

/* The encoder's slices: classified bytes, or in the camera mode the
 * interleaved voxels of vw__rle_interleave. */
typedef struct slices_user {
    vw__precompute *pc;
    size_t slice;        /* voxels per slice */
    int color;
    uint8_t *cls;        /* camera: a slab of classified bytes */
    uint16_t *nrm;       /* camera: its normal codes */
} slices_user;

static int slices_get(void *user, size_t k0, size_t k1, uint8_t *buf, const uint8_t **out)
{
    slices_user *u = user;
    *out = buf;
    if (!u->cls)
        return vw__precompute_slices(u->pc, k0, k1, buf, NULL);
    int st = vw__precompute_slices(u->pc, k0, k1, u->cls, u->nrm);
    if (!st)
        vw__rle_interleave(buf, u->cls, u->nrm, (k1 - k0) * u->slice, u->color);
    return st;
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
    vw__precompute *s;
    if ((st = vw__precompute_new(ctx, &s, vol, p)))
        return st;
    size_t dim[3];
    double spacing[3];
    int color, camera;
    vw__precompute_info(s, dim, spacing, &color, &camera);
    slices_user u = { s, dim[0] * dim[1], color, NULL, NULL };
    if (camera) {
        size_t K = dim[2] < VW__RLE_SLAB ? dim[2] : VW__RLE_SLAB;
        u.cls = vw__calloc(ctx, K * u.slice, (size_t)color + 1);
        u.nrm = u.cls ? vw__calloc(ctx, K * u.slice, sizeof *u.nrm) : NULL;
        if (!u.nrm)
            st = vw__err_prefix(ctx, "classifying into run-length encodings");
    }
    vw__slice_src src = { slices_get, &u, 0 };
    if (!st)
        st = vw__rle_stream_lit(ctx, out, dim, spacing, color, camera, min_opacity, &src, NULL);
    vw__free(ctx, u.cls);
    vw__free(ctx, u.nrm);
    vw__precompute_free(s);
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
    /* the camera mode's classified colors are unshaded: the shading above is
     * not in them (baked text unchanged) */
    if (p->lighting == VW_LIGHTING_CAMERA)
        APPEND(" lighting=camera");
    return (int)len;
}
