/* preset.c - named starting points: window, transfer function, color mode.
 * Each was checked on a real volume (see README: which one). */
#include "vw_internal.h"

#include <string.h>

typedef struct preset {
    const char *name, *summary;
    void (*apply)(vw_params *p);
} preset;

static void set_color(double c[3], double r, double g, double b)
{
    c[0] = r;
    c[1] = g;
    c[2] = b;
}

static void tissue(vw_transfer *t, double value, int unit, double alpha, double r, double g,
                   double b)
{
    vw_tissue *s = &t->tissue[t->ntissue++];
    s->value = value;
    s->unit = unit;
    s->alpha = alpha;
    set_color(s->color, r, g, b);
}

static void iso(vw_transfer *t, double value, int unit, double alpha, double rr, double r,
                double g, double b)
{
    vw_iso *s = &t->iso[t->niso++];
    s->value = value;
    s->unit = unit;
    s->alpha = alpha;
    s->r = rr;
    set_color(s->color, r, g, b);
}

/* A transfer function with only the parts the preset sets. */
static vw_transfer *fresh(vw_params *p)
{
    vw_transfer_init(&p->transfer);
    return &p->transfer;
}

/* CT in Hounsfield units: air -1000, fat -100, soft tissue 0..80, bone
 * 300+.  Region boundaries (equation 4): opacity rises between the tissue
 * values and is scaled by |grad f|, so homogeneous regions stay clear. */
static void ct_window(vw_params *p)
{
    p->prep.window_mode = VW_WINDOW_VALUE;
    p->prep.window[0] = -1000;
    p->prep.window[1] = 2000;
}

static void ct_skin(vw_params *p)
{
    ct_window(p);
    vw_transfer *t = fresh(p);
    tissue(t, -900, VW_UNIT_DATA, 0.0, 0.95, 0.78, 0.65);
    tissue(t, -400, VW_UNIT_DATA, 1.0, 0.95, 0.78, 0.65);
    tissue(t, 3000, VW_UNIT_DATA, 1.0, 0.95, 0.78, 0.65);
    p->color = 3;
}

static void ct_bone(vw_params *p)
{
    ct_window(p);
    vw_transfer *t = fresh(p);
    tissue(t, 150, VW_UNIT_DATA, 0.0, 1.0, 0.98, 0.9);
    tissue(t, 400, VW_UNIT_DATA, 1.0, 1.0, 0.98, 0.9);
    tissue(t, 3000, VW_UNIT_DATA, 1.0, 1.0, 0.98, 0.9);
    p->color = 3;
}

/* The paper's figures 7-8: skin semi-transparent over bone. */
static void ct_skin_bone(vw_params *p)
{
    ct_window(p);
    vw_transfer *t = fresh(p);
    tissue(t, -900, VW_UNIT_DATA, 0.0, 0.95, 0.78, 0.65);
    tissue(t, -400, VW_UNIT_DATA, 0.12, 0.95, 0.78, 0.65);
    tissue(t, 150, VW_UNIT_DATA, 0.12, 0.95, 0.78, 0.65);
    tissue(t, 400, VW_UNIT_DATA, 1.0, 1.0, 0.98, 0.9);
    tissue(t, 3000, VW_UNIT_DATA, 1.0, 1.0, 0.98, 0.9);
    p->color = 3;
}

/* MRI (T1): arbitrary intensity units, so everything is in window units of
 * the default percentile window; the scalp is the first bright boundary. */
static void mri_head(vw_params *p)
{
    vw_prep_opts_init(&p->prep);
    vw_transfer *t = fresh(p);
    t->nopacity = 2;
    t->opacity_unit = VW_UNIT_WINDOW;
    t->opacity_x[0] = 0.12;
    t->opacity_a[0] = 0.0;
    t->opacity_x[1] = 0.35;
    t->opacity_a[1] = 1.0;
    t->ngradient = 2;
    t->gradient_x[0] = 0.0;
    t->gradient_a[0] = 0.0;
    t->gradient_x[1] = 0.3;
    t->gradient_a[1] = 1.0;
    p->color = 1;
}

/* Electron density: contour levels in units of the map's standard
 * deviation, as crystallographers do; the window covers -1..8 sigma. */
static void density_window(vw_params *p)
{
    p->prep.window_mode = VW_WINDOW_SIGMA;
    p->prep.window[0] = -1;
    p->prep.window[1] = 8;
}

static void density_iso(vw_params *p)
{
    density_window(p);
    vw_transfer *t = fresh(p);
    iso(t, 1.5, VW_UNIT_SIGMA, 1.0, 1.0, 0.8, 0.85, 1.0);
    p->color = 1;
}

static void density_shells(vw_params *p)
{
    density_window(p);
    vw_transfer *t = fresh(p);
    iso(t, 1.0, VW_UNIT_SIGMA, 0.25, 1.0, 0.3, 0.5, 1.0);
    iso(t, 2.5, VW_UNIT_SIGMA, 0.45, 1.0, 0.3, 1.0, 0.4);
    iso(t, 4.0, VW_UNIT_SIGMA, 1.0, 1.0, 1.0, 0.35, 0.3);
    p->color = 3;
}

static const preset presets[] = {
    { "ct-skin", "CT (HU): the air-skin boundary, opaque", ct_skin },
    { "ct-bone", "CT (HU): the tissue-bone boundary", ct_bone },
    { "ct-skin-bone", "CT (HU): semi-transparent skin over bone (paper figs. 7-8)",
      ct_skin_bone },
    { "mri-head", "T1 MRI: the scalp surface (window units)", mri_head },
    { "density-iso", "density map: one isosurface at 1.5 sigma (eq. 3)", density_iso },
    { "density-shells", "density map: nested isosurfaces at 1, 2.5, 4 sigma", density_shells },
};

#define NPRESETS (int)(sizeof presets / sizeof presets[0])

const char *vw_preset_name(int i) { return i >= 0 && i < NPRESETS ? presets[i].name : NULL; }

const char *vw_preset_summary(int i)
{
    return i >= 0 && i < NPRESETS ? presets[i].summary : NULL;
}

int vw_preset_apply(vw_ctx *ctx, vw_params *p, const char *name)
{
    for (int i = 0; i < NPRESETS; i++)
        if (name && strcmp(name, presets[i].name) == 0) {
            presets[i].apply(p);
            return VW_OK;
        }
    char list[256] = "";
    for (int i = 0; i < NPRESETS; i++) {
        strncat(list, i ? ", " : "", sizeof list - strlen(list) - 1);
        strncat(list, presets[i].name, sizeof list - strlen(list) - 1);
    }
    return vw__err(ctx, VW_ERR_ARG, "unknown preset '%s' (valid: %s)", name ? name : "(null)",
                   list);
}
