/* pipeline_opts.c - the Input, Preparation, Classification and Shading
 * option groups shared by prep, render and rotate, and the one call that
 * turns a file (volume or .vwc cache) into a classified volume.
 *
 * Options are checked when parsed (on a scratch copy of the parameters)
 * and recorded; at load time the defaults, then the preset, then the
 * recorded options in command-line order are applied, so an explicit
 * option overrides that part of a preset whatever the order. */
#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define MAX_RECORDED 64

struct cli_pipeline {
    cli_input input;
    const char *cmd;
    const char *preset;
    int nrec;
    const char *rec_name[MAX_RECORDED];
    const char *rec_value[MAX_RECORDED];
    vw_params scratch;      /* options applied as parsed, to check them */
    char error[512];        /* the first bad option, reported by load when
                               no command name was known at parse time */
    int classification_given;
    int light_given;        /* --light options */
    vw_lighting lighting;   /* the camera mode's, of the last load */
    int ref_up_axis, ref_up_sign; /* the reference view's up axis (+z) */
    int up_axis, up_sign;   /* the one the last load was shaded for */
    char desc[2048];        /* the parameters of the last load */
    int verbose;            /* --verbose: the thresholds on stderr */
    int want_thresholds;    /* cli_pipeline_want_thresholds was called */
    char thresholds[2048];  /* JSON of the last load's thresholds, "null" */
    cli_merge *merge;       /* --overlay, --atoms, --mesh (merge_opts.c) */
    cli_combine *combine;   /* --part, --carve, --mask, ... (combine_opts.c) */
    double origin[3];       /* where the last load's grid lies */
};

static const cli_opt prep_opts[] = {
    { "window", "LO,HI", "data values mapped to 0 and 1 (e.g. -1000,2000 for CT in HU); "
                         "LO%,HI% for percentiles (default 0.1%,99.9%)" },
    { "sigma-window", "LO,HI", "window in standard deviations about the mean (e.g. -1,8)" },
    { "blur", "SIGMA", "Gaussian blur of the values, sigma in voxels (default 0: none)" },
    { "supersample", "X,Y,Z", "cubic B-spline resampling factors per axis (e.g. 1,1,4)" },
    { "isotropic", NULL, "resample every axis to the smallest voxel spacing" },
    { "crop", "X0:X1,Y0:Y1,Z0:Z1", "keep voxels X0 <= x < X1 ...; an empty bound is the edge "
                                   "(e.g. :,:,20:); percentiles and sigma units stay those of "
                                   "the whole volume, and so does the camera's framing" },
    { "crop-reframe", NULL, "with --crop: cut the grid to the box, so that the camera "
                            "frames the box (--mode mip, minip and average always cut)" },
    { "verbose", NULL, "print the resolved window and every iso, tissue and opacity-ramp "
                       "value in data units on stderr" },
    { NULL, NULL, NULL },
};

static const cli_opt class_opts[] = {
    { "preset", "NAME", "ct-skin, ct-bone, ct-skin-bone, mri-head, density-iso, "
                        "density-shells; later options override its parts" },
    { "iso", "VALUE:ALPHA:R[:COLOR]", "isovalue surface (eq. 3), thickness R voxels; "
                                      "repeatable, combined as 1-prod(1-alpha)" },
    { "tissue", "VALUE:ALPHA[:COLOR]", "region-boundary tissue (eq. 4); repeatable" },
    { "opacity-ramp", "V:A,V:A,...", "opacity over the value (product form)" },
    { "gradient-ramp", "G:A,G:A,...", "factor over |grad f| / gradient-max, G in 0..1" },
    { "gradient-max", "G", "|grad f| per voxel (working units) that normalizes to 1 "
                           "(default: 99th percentile)" },
    { "ramp-color", "COLOR", "material color of the ramp surface (default white)" },
    { "blur-opacity", "SIGMA", "blur the opacities only, sigma in voxels (colors stay sharp)" },
    { "color", "gray|rgb", "classified volume and image colors (default gray)" },
    { NULL, NULL, NULL },
};

static const cli_opt shade_opts[] = {
    { "light", "X,Y,Z[:color=C][:intensity=I][:volume]",
      "toward the light in the reference view: x right, y up, z toward the viewer (default "
      "-1,1,2); baked: one light, one --light; camera: in every view's eye coordinates "
      "(:volume: the first view's, fixed to the volume), repeatable, up to 4" },
    { "lighting", "baked|camera", "baked (default): shade once for the first view, the "
                                  "lights turn with the volume; camera: shade every view, "
                                  "the lights stay with the viewer" },
    { "lights", "headlight|three-point", "--lighting camera: preset lights (key, fill, back); "
                                         "--light adds to them" },
    { "ambient", "K|R,G,B", "ambient coefficient k_a (0.15), one or per channel" },
    { "diffuse", "K|R,G,B", "diffuse coefficient k_d (0.7)" },
    { "specular", "K|R,G,B", "specular coefficient k_s (0.3)" },
    { "shininess", "N", "specular exponent n, 1..1000 (20)" },
    { "depth-cue", "K1,K2", "depth cueing 1 / (K1 + K2 d), d 0 (near) .. 1 (far); (1,0)" },
    { "two-sided", NULL, "light both sides of a surface (default)" },
    { "one-sided", NULL, "light only the side the normal -grad f faces" },
    { NULL, NULL, NULL },
};

/* ---- value parsers ---- */

/* A number with an optional unit: "1.5s" sigma, "0.4w" window, else data. */
static int parse_value(const char *s, double *v, vw_unit *unit)
{
    char buf[64];
    size_t n = strlen(s);
    if (n == 0 || n >= sizeof buf)
        return -1;
    memcpy(buf, s, n + 1);
    *unit = VW_UNIT_DATA;
    if (buf[n - 1] == 's' || buf[n - 1] == 'w') {
        *unit = buf[n - 1] == 's' ? VW_UNIT_SIGMA : VW_UNIT_WINDOW;
        buf[n - 1] = 0;
    }
    return cli_parse_double(buf, v);
}

static const struct { const char *name; double c[3]; } colors[] = {
    { "white", { 1, 1, 1 } },       { "gray", { 0.6, 0.6, 0.6 } },
    { "red", { 1, 0.2, 0.15 } },    { "green", { 0.25, 0.9, 0.3 } },
    { "blue", { 0.3, 0.5, 1 } },    { "yellow", { 1, 0.9, 0.3 } },
    { "cyan", { 0.3, 0.9, 1 } },    { "magenta", { 1, 0.3, 0.9 } },
    { "orange", { 1, 0.6, 0.2 } },  { "skin", { 0.95, 0.78, 0.65 } },
    { "bone", { 1, 0.98, 0.9 } },
};

/* A color name, #rrggbb / rrggbb, or R,G,B in 0..1. */
int cli_parse_color(const char *s, double c[3])
{
    for (size_t i = 0; i < sizeof colors / sizeof colors[0]; i++)
        if (strcmp(s, colors[i].name) == 0) {
            memcpy(c, colors[i].c, sizeof colors[i].c);
            return 0;
        }
    const char *h = s[0] == '#' ? s + 1 : s;
    if (strlen(h) == 6 && strspn(h, "0123456789abcdefABCDEF") == 6) {
        unsigned long x = strtoul(h, NULL, 16);
        for (int k = 0; k < 3; k++)
            c[k] = (double)((x >> (16 - 8 * k)) & 255) / 255.0;
        return 0;
    }
    if (cli_parse_doubles(s, c, 3) == 0 && c[0] >= 0 && c[0] <= 1 && c[1] >= 0 && c[1] <= 1 &&
        c[2] >= 0 && c[2] <= 1)
        return 0;
    return -1;
}

/* Splits s at `sep` into at most max fields (copied into buf). */
static int split(const char *s, char sep, char *buf, size_t size, char **f, int max)
{
    if (strlen(s) >= size)
        return -1;
    strcpy(buf, s);
    int n = 0;
    char *p = buf;
    for (;;) {
        if (n == max)
            return -1;
        f[n++] = p;
        char *c = strchr(p, sep);
        if (!c)
            break;
        *c = 0;
        p = c + 1;
    }
    return n;
}

/* "V:A,V:A,..." with increasing V; values may carry a unit (all the same). */
static int parse_ramp(const char *s, int units_ok, int *n, double *x, double *a,
                      vw_unit *unit)
{
    char buf[1024], *pts[VW_MAX_RAMP];
    int np = split(s, ',', buf, sizeof buf, pts, VW_MAX_RAMP);
    if (np < 1)
        return -1;
    for (int i = 0; i < np; i++) {
        char *colon = strchr(pts[i], ':');
        vw_unit u = VW_UNIT_DATA;
        if (!colon)
            return -1;
        *colon = 0;
        if (units_ok ? parse_value(pts[i], &x[i], &u) : cli_parse_double(pts[i], &x[i]))
            return -1;
        if (cli_parse_double(colon + 1, &a[i]) || !(a[i] >= 0 && a[i] <= 1))
            return -1;
        if (i > 0 && (!(x[i] > x[i - 1]) || u != *unit))
            return -1;
        *unit = u;
    }
    *n = np;
    return 0;
}

/* One coefficient or three. */
static int parse_k(const char *s, double k[3])
{
    double v;
    if (cli_parse_double(s, &v) == 0) {
        k[0] = k[1] = k[2] = v;
    } else if (cli_parse_doubles(s, k, 3)) {
        return -1;
    }
    for (int c = 0; c < 3; c++)
        if (!(k[c] >= 0 && k[c] <= 10))
            return -1;
    return 0;
}

/* "A:B" with empty parts = the edge (SIZE_MAX for the high end). */
static int parse_range(const char *s, size_t *lo, size_t *hi)
{
    char buf[64], *f[2];
    long v;
    if (split(s, ':', buf, sizeof buf, f, 2) != 2)
        return -1;
    *lo = 0;
    *hi = SIZE_MAX;
    if (f[0][0]) {
        if (cli_parse_int(f[0], 0, 1L << 30, &v))
            return -1;
        *lo = (size_t)v;
    }
    if (f[1][0]) {
        if (cli_parse_int(f[1], 1, 1L << 30, &v))
            return -1;
        *hi = (size_t)v;
    }
    return *lo < *hi ? 0 : -1;
}

/* ---- applying one option to parameters ---- */

#define BAD(...) (snprintf(err, errsize, __VA_ARGS__), -1)

static int apply_prep(vw_params *p, const char *name, const char *value, char *err,
                      size_t errsize)
{
    vw_prep_opts *o = &p->prep;
    if (strcmp(name, "window") == 0 || strcmp(name, "sigma-window") == 0) {
        char buf[128], *f[2];
        double w[2];
        int pct = 0;
        if (split(value, ',', buf, sizeof buf, f, 2) != 2)
            return BAD("--%s '%s': expected LO,HI", name, value);
        for (int k = 0; k < 2; k++) {
            size_t n = strlen(f[k]);
            int has = n > 0 && f[k][n - 1] == '%';
            if (has)
                f[k][n - 1] = 0;
            if (k == 1 && has != pct)
                return BAD("--window '%s': give both bounds as percentiles or neither", value);
            pct = has;
            if (cli_parse_double(f[k], &w[k]))
                return BAD("--%s '%s': '%s' is not a number", name, value, f[k]);
        }
        if (!(w[0] < w[1]))
            return BAD("--%s '%s': LO must be below HI", name, value);
        if (pct && (*name == 's' || !(w[0] >= 0 && w[1] <= 100)))
            return BAD("--%s '%s': percentiles must be 0..100", name, value);
        o->window_mode = *name == 's' ? VW_WINDOW_SIGMA
                         : pct        ? VW_WINDOW_PERCENTILE
                                      : VW_WINDOW_VALUE;
        o->window[0] = w[0];
        o->window[1] = w[1];
    } else if (strcmp(name, "blur") == 0) {
        if (cli_parse_double(value, &o->blur) || !(o->blur >= 0 && o->blur <= 64))
            return BAD("--blur '%s': expected a sigma 0..64 (voxels)", value);
    } else if (strcmp(name, "supersample") == 0) {
        double f[3];
        if (cli_parse_doubles(value, f, 3) || !(f[0] >= 0.1 && f[0] <= 16) ||
            !(f[1] >= 0.1 && f[1] <= 16) || !(f[2] >= 0.1 && f[2] <= 16))
            return BAD("--supersample '%s': expected three factors 0.1..16, e.g. 1,1,4",
                       value);
        memcpy(o->supersample, f, sizeof f);
    } else if (strcmp(name, "isotropic") == 0) {
        o->isotropic = 1;
    } else if (strcmp(name, "crop") == 0) {
        char buf[192], *f[3];
        if (split(value, ',', buf, sizeof buf, f, 3) != 3)
            return BAD("--crop '%s': expected X0:X1,Y0:Y1,Z0:Z1", value);
        for (int a = 0; a < 3; a++)
            if (parse_range(f[a], &o->crop_lo[a], &o->crop_hi[a]))
                return BAD("--crop '%s': '%s' is not a range A:B with A < B", value, f[a]);
        o->crop = 1;
    } else if (strcmp(name, "crop-reframe") == 0) {
        /* read by build_params */
    } else {
        return 1;
    }
    return 0;
}

static int apply_class(vw_params *p, const char *name, const char *value, char *err,
                       size_t errsize)
{
    vw_transfer *t = &p->transfer;
    char buf[256], *f[4];
    if (strcmp(name, "iso") == 0) {
        int n = split(value, ':', buf, sizeof buf, f, 4);
        vw_iso s = { 0 };
        s.color[0] = s.color[1] = s.color[2] = 1;
        if (n < 3 || parse_value(f[0], &s.value, &s.unit))
            return BAD("--iso '%s': expected VALUE:ALPHA:R[:COLOR], e.g. 1.5s:1:1:yellow",
                       value);
        if (cli_parse_double(f[1], &s.alpha) || !(s.alpha >= 0 && s.alpha <= 1))
            return BAD("--iso '%s': ALPHA must be 0..1", value);
        if (cli_parse_double(f[2], &s.r) || !(s.r > 0 && s.r <= 1000))
            return BAD("--iso '%s': R must be a thickness in (0, 1000] voxels", value);
        if (n == 4 && cli_parse_color(f[3], s.color))
            return BAD("--iso '%s': unknown color '%s' (a name, #rrggbb or R,G,B)", value,
                       f[3]);
        if (t->niso >= VW_MAX_ISO)
            return BAD("--iso: at most %d isovalues", VW_MAX_ISO);
        t->iso[t->niso++] = s;
    } else if (strcmp(name, "tissue") == 0) {
        int n = split(value, ':', buf, sizeof buf, f, 3);
        vw_tissue s = { 0 };
        s.color[0] = s.color[1] = s.color[2] = 1;
        if (n < 2 || parse_value(f[0], &s.value, &s.unit))
            return BAD("--tissue '%s': expected VALUE:ALPHA[:COLOR], e.g. 400:1:bone", value);
        if (cli_parse_double(f[1], &s.alpha) || !(s.alpha >= 0 && s.alpha <= 1))
            return BAD("--tissue '%s': ALPHA must be 0..1", value);
        if (n == 3 && cli_parse_color(f[2], s.color))
            return BAD("--tissue '%s': unknown color '%s'", value, f[2]);
        if (t->ntissue >= VW_MAX_TISSUE)
            return BAD("--tissue: at most %d tissues", VW_MAX_TISSUE);
        t->tissue[t->ntissue++] = s;
    } else if (strcmp(name, "opacity-ramp") == 0) {
        if (parse_ramp(value, 1, &t->nopacity, t->opacity_x, t->opacity_a, &t->opacity_unit))
            return BAD("--opacity-ramp '%s': expected V:A,V:A,... with increasing V (one "
                       "unit for all) and A in 0..1", value);
    } else if (strcmp(name, "gradient-ramp") == 0) {
        vw_unit unit = VW_UNIT_DATA;
        if (parse_ramp(value, 0, &t->ngradient, t->gradient_x, t->gradient_a, &unit))
            return BAD("--gradient-ramp '%s': expected G:A,G:A,... with increasing G and A "
                       "in 0..1", value);
    } else if (strcmp(name, "gradient-max") == 0) {
        if (cli_parse_double(value, &t->gradient_max) || !(t->gradient_max > 0))
            return BAD("--gradient-max '%s': expected a number > 0", value);
    } else if (strcmp(name, "ramp-color") == 0) {
        if (cli_parse_color(value, t->ramp_color))
            return BAD("--ramp-color '%s': unknown color (a name, #rrggbb or R,G,B)", value);
    } else if (strcmp(name, "blur-opacity") == 0) {
        if (cli_parse_double(value, &p->blur_opacity) ||
            !(p->blur_opacity >= 0 && p->blur_opacity <= 64))
            return BAD("--blur-opacity '%s': expected a sigma 0..64 (voxels)", value);
    } else if (strcmp(name, "color") == 0) {
        if (strcmp(value, "gray") == 0 || strcmp(value, "grey") == 0)
            p->color = 1;
        else if (strcmp(value, "rgb") == 0)
            p->color = 3;
        else
            return BAD("--color '%s': expected gray or rgb", value);
    } else {
        return 1;
    }
    return 0;
}

/* --light X,Y,Z[:color=C][:intensity=I][:volume] into l (direction in
 * the eye coordinates given); *plain = 1 when only X,Y,Z was given (the
 * baked mode's form).  Returns 0 or -1 with the message in err. */
static int parse_light(const char *value, vw_light *l, int *plain, char *err, size_t errsize)
{
    char buf[256], *f[5];
    int n = split(value, ':', buf, sizeof buf, f, 5);
    memset(l, 0, sizeof *l);
    l->color[0] = l->color[1] = l->color[2] = 1;
    l->intensity = 1;
    if (n < 1 || cli_parse_doubles(f[0], l->dir, 3) ||
        (l->dir[0] == 0 && l->dir[1] == 0 && l->dir[2] == 0)) {
        snprintf(err, errsize, "--light '%s': expected a nonzero direction X,Y,Z", value);
        return -1;
    }
    *plain = n == 1;
    for (int k = 1; k < n; k++) {
        if (strncmp(f[k], "color=", 6) == 0 && cli_parse_color(f[k] + 6, l->color) == 0)
            continue;
        if (strncmp(f[k], "intensity=", 10) == 0 &&
            cli_parse_double(f[k] + 10, &l->intensity) == 0 && l->intensity >= 0 &&
            l->intensity <= 100)
            continue;
        if (strcmp(f[k], "volume") == 0) {
            l->volume = 1;
            continue;
        }
        snprintf(err, errsize, "--light '%s': '%s' is not color=C, intensity=I (0..100) or "
                 "volume", value, f[k]);
        return -1;
    }
    return 0;
}

static int apply_shade(vw_params *p, const char *name, const char *value, char *err,
                       size_t errsize)
{
    vw_shading *s = &p->shading;
    if (strcmp(name, "light") == 0) {
        vw_light l;
        int plain;
        if (parse_light(value, &l, &plain, err, errsize))
            return -1;
        const double *e = l.dir;
        /* reference eye -> object: x = x, y (up) = z, z (toward viewer) = -y */
        s->light[0] = e[0];
        s->light[1] = -e[2];
        s->light[2] = e[1];
    } else if (strcmp(name, "ambient") == 0 || strcmp(name, "diffuse") == 0 ||
               strcmp(name, "specular") == 0) {
        double *k = *name == 'a' ? s->ambient : *name == 'd' ? s->diffuse : s->specular;
        if (parse_k(value, k))
            return BAD("--%s '%s': expected K or R,G,B, each 0..10", name, value);
    } else if (strcmp(name, "shininess") == 0) {
        if (cli_parse_double(value, &s->shininess) ||
            !(s->shininess >= 1 && s->shininess <= 1000))
            return BAD("--shininess '%s': expected an exponent 1..1000", value);
    } else if (strcmp(name, "depth-cue") == 0) {
        double k[2];
        if (cli_parse_doubles(value, k, 2) || !(k[0] >= 0.1 && k[0] <= 100) ||
            !(k[1] >= 0 && k[1] <= 100))
            return BAD("--depth-cue '%s': expected K1,K2 with K1 0.1..100, K2 0..100", value);
        s->depth_cue[0] = k[0];
        s->depth_cue[1] = k[1];
    } else if (strcmp(name, "lighting") == 0) {
        if (strcmp(value, "baked") == 0)
            p->lighting = VW_LIGHTING_BAKED;
        else if (strcmp(value, "camera") == 0)
            p->lighting = VW_LIGHTING_CAMERA;
        else
            return BAD("--lighting '%s': expected baked or camera", value);
    } else if (strcmp(name, "lights") == 0) {
        if (strcmp(value, "headlight") != 0 && strcmp(value, "three-point") != 0)
            return BAD("--lights '%s': expected headlight or three-point", value);
    } else if (strcmp(name, "two-sided") == 0) {
        s->two_sided = 1;
    } else if (strcmp(name, "one-sided") == 0) {
        s->two_sided = 0;
    } else {
        return 1;
    }
    return 0;
}

static int apply_option(vw_params *p, const char *name, const char *value, char *err,
                        size_t errsize)
{
    int r = apply_prep(p, name, value, err, errsize);
    if (r == 1)
        r = apply_class(p, name, value, err, errsize);
    if (r == 1)
        r = apply_shade(p, name, value, err, errsize);
    return r == 1 ? BAD("--%s: unknown option", name) : r;
}

static int is_classification(const char *name)
{
    return strcmp(name, "iso") == 0 || strcmp(name, "tissue") == 0 ||
           strcmp(name, "opacity-ramp") == 0;
}

/* ---- the option groups ---- */

static int report(cli_pipeline *p, const char *msg)
{
    if (p->cmd)
        return cli_usage_error(p->cmd, "%s", msg);
    if (!p->error[0])
        snprintf(p->error, sizeof p->error, "%s", msg);
    return 0;
}

static int pipeline_handle(void *state, const char *name, const char *value)
{
    cli_pipeline *p = state;
    char err[400];
    if (strcmp(name, "verbose") == 0) {
        p->verbose = 1;
        return 0;
    }
    if (strcmp(name, "preset") == 0) {
        for (int i = 0; vw_preset_name(i); i++)
            if (strcmp(value, vw_preset_name(i)) == 0) {
                p->preset = value;
                return 0;
            }
        char list[256] = "";
        for (int i = 0; vw_preset_name(i); i++) {
            strncat(list, i ? ", " : "", sizeof list - strlen(list) - 1);
            strncat(list, vw_preset_name(i), sizeof list - strlen(list) - 1);
        }
        snprintf(err, sizeof err, "--preset '%s': unknown preset (valid: %s)", value, list);
        return report(p, err);
    }
    if (p->nrec >= MAX_RECORDED)
        return report(p, "too many preparation, classification and shading options");
    if (strcmp(name, "light") == 0 && p->light_given++ >= VW_MAX_LIGHTS) {
        snprintf(err, sizeof err, "--light '%s': at most %d lights", value, VW_MAX_LIGHTS);
        return report(p, err);
    }
    if (apply_option(&p->scratch, name, value, err, sizeof err))
        return report(p, err);
    if (is_classification(name))
        p->classification_given = 1;
    p->rec_name[p->nrec] = name;
    p->rec_value[p->nrec++] = value;
    return 0;
}

cli_pipeline *cli_pipeline_new(void)
{
    cli_pipeline *p = calloc(1, sizeof *p);
    if (!p || !(p->merge = cli_merge_new()) || !(p->combine = cli_combine_new())) {
        if (p)
            cli_merge_free(p->merge);
        free(p);
        return NULL;
    }
    cli_input_init(&p->input);
    vw_params_init(&p->scratch);
    p->ref_up_axis = p->up_axis = 2;
    p->ref_up_sign = p->up_sign = 1;
    return p;
}

void cli_pipeline_set_up(cli_pipeline *p, int axis, int sign)
{
    p->ref_up_axis = axis;
    p->ref_up_sign = sign;
}

/* The options give the light (and the library's defaults the viewer) in
 * the eye coordinates of the reference view, converted to object axes as
 * if that view had up = +z.  When the reference view has another up axis
 * (a .den head stands on -y), turn them into that view's object axes, so
 * the light keeps its place in the picture of the first frame.  The base
 * orientation is camera.c's: eye x = axis after up, eye y = +-up, eye z =
 * their cross product. */
static void reorient(double v[3], int u, int sign)
{
    double e[3] = { v[0], v[2], -v[1] }; /* object (+z frame) -> eye */
    int r = (u + 1) % 3, f = (u + 2) % 3;
    double o[3] = { 0, 0, 0 };
    o[r] += e[0];
    o[u] += sign * e[1];
    o[f] -= sign * e[2];
    v[0] = o[0], v[1] = o[1], v[2] = o[2];
}

void cli_pipeline_free(cli_pipeline *p)
{
    if (p) {
        cli_merge_free(p->merge);
        cli_combine_free(p->combine);
    }
    free(p);
}

void cli_pipeline_set_cmd(cli_pipeline *p, const char *cmd)
{
    p->cmd = cmd;
    p->input.cmd = cmd;
    cli_merge_set_cmd(p->merge, cmd);
    cli_combine_set_cmd(p->combine, cmd);
}

int cli_pipeline_groups(cli_pipeline *p, cli_group *groups, int max)
{
    int n = cli_input_groups(&p->input, groups, max);
    const cli_group mine[5] = {
        { "Preparation", prep_opts, pipeline_handle, p },
        { "Classification", class_opts, pipeline_handle, p },
        { "Shading", shade_opts, pipeline_handle, p },
        cli_merge_group(p->merge),
        cli_combine_group(p->combine),
    };
    for (int g = 0; g < 5 && n < max; g++)
        groups[n++] = mine[g];
    return n;
}

/* ---- loading ---- */

static int recorded(const cli_pipeline *p, const char *name)
{
    for (int r = 0; r < p->nrec; r++)
        if (strcmp(p->rec_name[r], name) == 0)
            return 1;
    return 0;
}

/* Defaults, then the preset, then the recorded options (a classification
 * option replaces the preset's whole classification).  whole_frame: a
 * crop without --crop-reframe leaves the grid whole and goes to the
 * Regions group as a kept box (the projection modes, which have no
 * transparent voxel, always cut). */
static int build_params(const char *cmd, cli_pipeline *p, vw_ctx *ctx, vw_params *par,
                        const vw_volume *vol, int whole_frame)
{
    char err[400];
    vw_params_init(par);
    if (p->preset && vw_preset_apply(ctx, par, p->preset))
        return cli_lib_error(cmd, ctx);
    if (p->classification_given) {
        par->transfer.niso = par->transfer.ntissue = par->transfer.nopacity = 0;
        par->transfer.ngradient = 0;
    }
    for (int r = 0; r < p->nrec; r++)
        if (apply_option(par, p->rec_name[r], p->rec_value[r], err, sizeof err))
            return cli_usage_error(cmd, "%s", err);
    if (par->prep.crop)
        for (int a = 0; a < 3; a++) {
            if (par->prep.crop_hi[a] == SIZE_MAX)
                par->prep.crop_hi[a] = vol->dim[a];
            if (par->prep.crop_hi[a] > vol->dim[a] || par->prep.crop_lo[a] >= par->prep.crop_hi[a])
                return cli_usage_error(cmd, "--crop: axis %c range %zu:%zu is outside the "
                                       "volume's 0:%zu", "xyz"[a], par->prep.crop_lo[a],
                                       par->prep.crop_hi[a], vol->dim[a]);
        }
    int reframe = recorded(p, "crop-reframe");
    if (reframe && !par->prep.crop)
        return cli_usage_error(cmd, "--crop-reframe: give --crop X0:X1,Y0:Y1,Z0:Z1 too");
    cli_combine_crop(p->combine, whole_frame && !reframe ? &par->prep : NULL, vol->spacing);
    if (whole_frame && !reframe)
        par->prep.crop = 0;
    return CLI_OK;
}

/* A cache's parameter text starts with "up=SA " (S the sign, A the axis
 * letter): the up axis of the view its shading was computed for, which
 * render and rotate then take as theirs, as they would for the volume it
 * was made from (a .den head stands on -y).  This extends the format
 * compatibly: an older voxwarp reads the text as description only, and a
 * text without it (an older voxwarp's cache) stands for +z, the view such
 * a cache was shaded for. */
void cli_cache_text(const char *text, cli_cache_info *out)
{
    out->axis = 2;
    out->sign = 1;
    out->recorded = strncmp(text, "up=", 3) == 0 && (text[3] == '+' || text[3] == '-') &&
                    text[4] && strchr("xyz", text[4]) && (text[5] == ' ' || text[5] == 0);
    out->params = text;
    if (out->recorded) {
        out->sign = text[3] == '+' ? 1 : -1;
        out->axis = text[4] - 'x';
        out->params = text[5] ? text + 6 : text + 5;
    }
    out->up[0] = out->sign > 0 ? '+' : '-';
    out->up[1] = "xyz"[out->axis];
    out->up[2] = 0;
}

/* The lights of the camera mode from the recorded --lights and --light
 * (the preset's, then each --light; neither: vw_lighting_init's) with the
 * coefficients of sh, into p->lighting; in the baked mode, checks that the
 * options are the baked mode's (one plain --light). */
static int setup_lighting(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const vw_shading *sh,
                          int mode)
{
    vw_lighting *lg = &p->lighting;
    char err[400];
    int given = 0, plain;
    vw_lighting_init(lg);
    vw_lighting_coefficients(lg, sh);
    for (int r = 0; r < p->nrec; r++) {
        const char *name = p->rec_name[r], *value = p->rec_value[r];
        vw_light l;
        if (strcmp(name, "lights") == 0) {
            if (mode != VW_LIGHTING_CAMERA)
                return cli_usage_error(cmd, "--lights %s: preset lights need --lighting camera "
                                       "(the baked mode has one light)", value);
            if (vw_lighting_preset(ctx, lg, value))
                return cli_lib_error(cmd, ctx);
            given = 1;
        } else if (strcmp(name, "light") == 0) {
            if (parse_light(value, &l, &plain, err, sizeof err))
                return cli_usage_error(cmd, "%s", err);
            if (mode != VW_LIGHTING_CAMERA) {
                if (!plain)
                    return cli_usage_error(cmd, "--light '%s': color, intensity and volume need "
                                           "--lighting camera", value);
                /* the baked shading has one light: a second --light would
                 * replace the first without a word, and never add a light */
                if (given++)
                    return cli_usage_error(cmd, "--light '%s': --light was given already; the "
                                           "baked mode has one light source: give one --light "
                                           "(several need --lighting camera)", value);
                continue;
            }
            if (l.volume) {
                /* the first view's eye -> object axes, as the baked light */
                double e[3] = { l.dir[0], l.dir[1], l.dir[2] };
                l.dir[0] = e[0];
                l.dir[1] = -e[2];
                l.dir[2] = e[1];
                reorient(l.dir, p->ref_up_axis, p->ref_up_sign);
            }
            if (!given)
                lg->nlights = 0;
            given = 1;
            if (lg->nlights >= VW_MAX_LIGHTS)
                return cli_usage_error(cmd, "--light '%s': at most %d lights with the preset's",
                                       value, VW_MAX_LIGHTS);
            lg->light[lg->nlights++] = l;
        }
    }
    return CLI_OK;
}

/* Whether an option is one of the Shading group's. */
static int is_shading(const char *name)
{
    for (int k = 0; shade_opts[k].name; k++)
        if (strcmp(name, shade_opts[k].name) == 0)
            return 1;
    return 0;
}

/* A cache: a baked one takes none of the precompute's options; one of
 * the camera mode takes the Shading group's (its lights and coefficients
 * are the renders', not the precompute's). */
static int load_cache(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                      vw_classified **out)
{
    int r = 0;
    while (r < p->nrec && is_shading(p->rec_name[r]))
        r++;
    if (r < p->nrec || p->preset)
        return cli_usage_error(cmd, "%s is a classified-volume cache: preparation, "
                               "classification and shading options (--%s) cannot change it; "
                               "run voxwarp prep again", path,
                               p->nrec ? p->rec_name[0] : "preset");
    if (vw_cache_read(ctx, out, path, p->desc, sizeof p->desc))
        return cli_lib_error(cmd, ctx);
    vw_params par;
    char err[400];
    vw_params_init(&par);
    par.lighting = -1;
    for (r = 0; r < p->nrec; r++)
        if (apply_option(&par, p->rec_name[r], p->rec_value[r], err, sizeof err))
            break;
    int mode = (*out)->normal ? VW_LIGHTING_CAMERA : VW_LIGHTING_BAKED, rc = CLI_OK;
    if (p->nrec && mode == VW_LIGHTING_BAKED && par.lighting != VW_LIGHTING_CAMERA)
        rc = cli_usage_error(cmd, "%s is a classified-volume cache: preparation, "
                             "classification and shading options (--%s) cannot change it; "
                             "run voxwarp prep again", path, p->rec_name[0]);
    else if (par.lighting >= 0 && par.lighting != mode)
        rc = cli_usage_error(cmd, "%s holds the %s lighting mode, not the %s one: make it with "
                             "voxwarp prep --lighting %s", path,
                             mode == VW_LIGHTING_CAMERA ? "camera" : "baked",
                             mode == VW_LIGHTING_CAMERA ? "baked" : "camera",
                             mode == VW_LIGHTING_CAMERA ? "baked" : "camera");
    else if (mode == VW_LIGHTING_CAMERA)
        rc = setup_lighting(cmd, p, ctx, &par.shading, mode);
    if (rc) {
        vw_classified_free(*out);
        *out = NULL;
        return rc;
    }
    cli_cache_info ci;
    cli_cache_text(p->desc, &ci);
    p->up_axis = ci.axis;
    p->up_sign = ci.sign;
    return CLI_OK;
}

/* An isovalue outside the values the data take gives no surface (at most
 * a trace where the thickness term reaches past the largest value): a
 * picture of the background only, after the whole precompute.  Warn.
 * Data and sigma units are checked against the whole volume's values
 * (a crop only narrows them; sigma units only without a crop, whose
 * mean and deviation differ), window units against the window. */
static int warn_empty_iso(const char *cmd, vw_ctx *ctx, const vw_volume *vol,
                          const vw_params *par)
{
    const vw_transfer *t = &par->transfer;
    vw_stats st;
    int have_stats = 0;
    for (int i = 0; i < t->niso; i++) {
        const vw_iso *s = &t->iso[i];
        double v = s->value, lo, hi;
        if (s->unit == VW_UNIT_WINDOW) {
            lo = 0;
            hi = 1;
        } else if (s->unit == VW_UNIT_DATA || !par->prep.crop) {
            if (!have_stats && vw_volume_stats(ctx, vol, &st))
                return cli_lib_error(cmd, ctx);
            have_stats = 1;
            if (st.finite == 0)
                return CLI_OK;
            if (s->unit == VW_UNIT_SIGMA)
                v = st.mean + s->value * st.stddev;
            lo = st.min;
            hi = st.max;
        } else {
            continue;
        }
        if (v >= lo && v <= hi)
            continue;
        char given[64];
        if (s->unit == VW_UNIT_SIGMA)
            snprintf(given, sizeof given, "%gs (= %g)", s->value, v);
        else
            snprintf(given, sizeof given, "%g%s", v, s->unit == VW_UNIT_WINDOW ? "w" : "");
        fprintf(stderr, "voxwarp %s: warning: --iso %s is %s the %s (%g..%g): its surface, "
                "and so the image, will be empty or nearly so\n", cmd, given,
                v < lo ? "below" : "above", s->unit == VW_UNIT_WINDOW ? "window" : "data's values",
                lo, hi);
    }
    return CLI_OK;
}

static int report_thresholds(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                             const vw_volume *vol, const vw_params *par);

/* The volume in path (not a cache) read, and the parameters for it with
 * the light and viewer in the reference view's object axes (and with
 * --verbose or cli_pipeline_want_thresholds, the thresholds resolved). */
static int read_input(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                      vw_volume **vol, vw_params *par, int whole_frame)
{
    int rc;
    p->input.cmd = cmd;
    if ((rc = cli_input_read(cmd, &p->input, ctx, path, vol)))
        return rc;
    if ((rc = build_params(cmd, p, ctx, par, *vol, whole_frame)) ||
        (rc = warn_empty_iso(cmd, ctx, *vol, par))) {
        vw_volume_free(*vol);
        *vol = NULL;
        return rc;
    }
    if (p->ref_up_axis != 2 || p->ref_up_sign != 1) {
        reorient(par->shading.light, p->ref_up_axis, p->ref_up_sign);
        reorient(par->shading.viewer, p->ref_up_axis, p->ref_up_sign);
    }
    if ((p->verbose || p->want_thresholds) &&
        (rc = report_thresholds(cmd, p, ctx, path, *vol, par))) {
        vw_volume_free(*vol);
        *vol = NULL;
        return rc;
    }
    return CLI_OK;
}

/* Appends to buf (size n) like snprintf, never past the end. */
static void append(char *buf, size_t n, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void append(char *buf, size_t n, const char *fmt, ...)
{
    size_t len = strlen(buf);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + len, n - len, fmt, ap);
    va_end(ap);
}

/* The window and every transfer-function value in data units, as the
 * precompute resolves them (statistics of the whole volume): into
 * p->thresholds as JSON, and with --verbose on stderr. */
/* A failed precompute of `path`: a parameter the library rejects (e.g.
 * two tissues at one value once converted to the same units) is a usage
 * error; a problem of the data (no finite value, the memory limit) names
 * the file. */
static int precompute_error(const char *cmd, vw_ctx *ctx, const char *path)
{
    int st = vw_ctx_status(ctx);
    if (st == VW_ERR_ARG) {
        cli_lib_error(cmd, ctx);
        return CLI_USAGE;
    }
    if (st == VW_ERR_INTERRUPTED)
        return cli_lib_error(cmd, ctx);
    fprintf(stderr, "voxwarp %s: %s: %s\n", cmd, path, vw_ctx_error(ctx));
    return CLI_FAIL;
}

static int report_thresholds(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                             const vw_volume *vol, const vw_params *par)
{
    vw_prep_info info;
    vw_transfer t;
    if (vw_params_resolve(ctx, vol, par, &info, &t))
        return precompute_error(cmd, ctx, path);
    double w = info.hi - info.lo;
    char *j = p->thresholds;
    size_t n = sizeof p->thresholds;
    j[0] = 0;
    append(j, n, "{\"window\": [%.17g, %.17g], \"mean\": %.17g, \"stddev\": %.17g", info.lo,
           info.hi, info.mean, info.stddev);
    if (p->verbose)
        fprintf(stderr, "voxwarp %s: window %g .. %g (data units; mean %g, sd %g of the whole "
                "volume)\n", cmd, info.lo, info.hi, info.mean, info.stddev);
    append(j, n, ", \"iso\": [");
    for (int k = 0; k < t.niso; k++) {
        append(j, n, "%s%.17g", k ? ", " : "", info.lo + t.iso[k].value * w);
        if (p->verbose)
            fprintf(stderr, "voxwarp %s: iso %d at %g (alpha %g, r %g)\n", cmd, k + 1,
                    info.lo + t.iso[k].value * w, t.iso[k].alpha, t.iso[k].r);
    }
    append(j, n, "], \"tissue\": [");
    for (int k = 0; k < t.ntissue; k++) {
        append(j, n, "%s%.17g", k ? ", " : "", info.lo + t.tissue[k].value * w);
        if (p->verbose)
            fprintf(stderr, "voxwarp %s: tissue %d at %g (alpha %g)\n", cmd, k + 1,
                    info.lo + t.tissue[k].value * w, t.tissue[k].alpha);
    }
    append(j, n, "], \"opacity_ramp\": [");
    if (p->verbose && t.nopacity)
        fprintf(stderr, "voxwarp %s: opacity ramp", cmd);
    for (int k = 0; k < t.nopacity; k++) {
        append(j, n, "%s[%.17g, %.17g]", k ? ", " : "", info.lo + t.opacity_x[k] * w,
               t.opacity_a[k]);
        if (p->verbose)
            fprintf(stderr, "%s %g:%g", k ? "," : "", info.lo + t.opacity_x[k] * w,
                    t.opacity_a[k]);
    }
    if (p->verbose && t.nopacity)
        fprintf(stderr, "\n");
    append(j, n, "]}");
    return CLI_OK;
}

/* cli_pipeline_load (rle NULL: the classified volume into *cv) and
 * cli_pipeline_load_rle (the encodings into *rle) in one. */
static int load(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                vw_classified **cv, vw_rle **rle, double min_opacity, cli_timings *t)
{
    cli_timings dummy;
    vw_volume *vol = NULL;
    vw_classified *dense = NULL;
    vw_params par;
    int rc, st;
    if (!t)
        t = &dummy;
    if (p->error[0])
        return cli_usage_error(cmd, "%s", p->error);
    p->desc[0] = 0;
    p->up_axis = p->ref_up_axis;
    p->up_sign = p->ref_up_sign;
    double t0 = cli_now();
    int merging = cli_merge_active(p->merge);
    cli_combine_crop(p->combine, NULL, NULL); /* read_input sets it for a volume file */
    int combining = cli_combine_active(p->combine);
    memset(p->origin, 0, sizeof p->origin);
    if (vw_cache_probe(path)) {
        if (merging) /* a cache has no origin and no transfer function left */
            return cli_usage_error(cmd, "--overlay, --atoms and --mesh need a volume file, "
                                   "not a cache (%s): give them to prep", path);
        rc = load_cache(cmd, p, ctx, path, &dense);
        if (!rc && combining) { /* a cache lies at origin 0 */
            vw_grid cg = { .origin = { 0, 0, 0 } };
            memcpy(cg.dim, dense->dim, sizeof cg.dim);
            memcpy(cg.spacing, dense->spacing, sizeof cg.spacing);
            rc = cli_combine_apply(cmd, p->combine, ctx, NULL, &cg, &dense);
            if (rc) {
                vw_classified_free(dense);
                dense = NULL;
            } else {
                cli_combine_describe(p->combine, p->desc, sizeof p->desc);
            }
        }
        double t1 = cli_now();
        t->load = t1 - t0;
        if (!rle) {
            *cv = dense;
            return rc;
        }
        if (rc)
            return rc; /* load_cache left nothing to free */
        /* a cache holds the dense classified volume: encode it, drop it */
        if (vw_rle_build(ctx, rle, dense, min_opacity))
            rc = cli_lib_error(cmd, ctx);
        vw_classified_free(dense);
        t->encode = cli_now() - t1;
        return rc;
    }
    if ((rc = read_input(cmd, p, ctx, path, &vol, &par, 1)))
        return rc;
    combining = cli_combine_active(p->combine);
    if ((rc = setup_lighting(cmd, p, ctx, &par.shading, par.lighting))) {
        vw_volume_free(vol);
        return rc;
    }
    double t1 = cli_now();
    t->load = t1 - t0;
    /* One fused pass (window, gradient, shading, classification, and
     * for rle the encodings): the preparation's time is part of
     * t->classify.  Merging needs the dense classified volume: the
     * encodings are then made of the merged one. */
    st = rle && !merging && !combining ? vw_rle_classify(ctx, rle, vol, &par, min_opacity)
                         : vw_classify_volume(ctx, rle ? &dense : cv, vol, &par);
    vw_grid grid;
    const vw_classified *made = rle ? dense : *cv;
    if (!st && made) { /* where it lies: for merging, and for an overlay */
        vw_classified_grid(made, vol, &par, &grid);
        memcpy(p->origin, grid.origin, sizeof p->origin);
    }
    /* the labels' surfaces shaded by the data's gradient read the data */
    if (!st && combining && cli_combine_wants_intensity(p->combine))
        cli_combine_set_intensity(p->combine, vol);
    else
        vw_volume_free(vol);
    t->prep = 0;
    t->classify = cli_now() - t1;
    if (st)
        return precompute_error(cmd, ctx, path);
    if (merging || combining) {
        rc = merging ? cli_merge_apply(cmd, p->merge, ctx, &par, &grid, p->ref_up_axis,
                                       p->ref_up_sign, rle ? &dense : cv)
                     : CLI_OK;
        if (!rc && combining)
            rc = cli_combine_apply(cmd, p->combine, ctx, &par, &grid, rle ? &dense : cv);
        if (combining && cli_combine_wants_intensity(p->combine)) {
            cli_combine_set_intensity(p->combine, NULL);
            vw_volume_free(vol);
        }
        if (!rc && rle) {
            double t2 = cli_now();
            if (vw_rle_build(ctx, rle, dense, min_opacity))
                rc = cli_lib_error(cmd, ctx);
            t->encode = cli_now() - t2;
        }
        vw_classified_free(dense);
        if (rc) {
            if (!rle) {
                vw_classified_free(*cv);
                *cv = NULL;
            }
            return rc;
        }
        t->classify = cli_now() - t1 - t->encode;
    }
    int n = snprintf(p->desc, sizeof p->desc, "up=%c%c ", p->up_sign > 0 ? '+' : '-',
                     "xyz"[p->up_axis]);
    vw_params_describe(&par, p->desc + n, sizeof p->desc - (size_t)n);
    if (merging)
        cli_merge_describe(p->merge, p->desc, sizeof p->desc);
    if (combining)
        cli_combine_describe(p->combine, p->desc, sizeof p->desc);
    return CLI_OK;
}

int cli_pipeline_load(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                      vw_classified **out, cli_timings *t)
{
    *out = NULL;
    return load(cmd, p, ctx, path, out, NULL, 0, t);
}

int cli_pipeline_load_rle(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                          double min_opacity, vw_rle **out, cli_timings *t)
{
    *out = NULL;
    return load(cmd, p, ctx, path, NULL, out, min_opacity, t);
}

int cli_pipeline_load_placed(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                             vw_classified **out, double origin[3])
{
    *out = NULL;
    int rc = load(cmd, p, ctx, path, out, NULL, 0, NULL);
    memcpy(origin, p->origin, sizeof p->origin);
    return rc;
}

const char *cli_pipeline_params(const cli_pipeline *p) { return p->desc; }

void cli_pipeline_lighting(const cli_pipeline *p, vw_render_opts *o)
{
    o->lighting = p->lighting;
}

void cli_pipeline_view_up(const cli_pipeline *p, cli_view *v)
{
    if (v->up_given || v->named_view)
        return;
    v->view.up_axis = p->up_axis;
    v->view.up_sign = p->up_sign;
}

void cli_pipeline_want_thresholds(cli_pipeline *p) { p->want_thresholds = 1; }

const char *cli_pipeline_thresholds(const cli_pipeline *p)
{
    return p->thresholds[0] ? p->thresholds : "null";
}

/* ---- the projection modes: the prepared values, not a classification ---- */

static int is_preparation(const char *name)
{
    static const char *const prep[] = { "window", "sigma-window", "blur", "supersample",
                                        "isotropic", "crop", "crop-reframe", NULL };
    for (int i = 0; prep[i]; i++)
        if (strcmp(name, prep[i]) == 0)
            return 1;
    return 0;
}

int cli_pipeline_load_prepared(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                               const char *why, vw_volume **out, cli_timings *t)
{
    cli_timings dummy;
    vw_volume *vol = NULL;
    vw_params par;
    int rc;
    *out = NULL;
    if (!t)
        t = &dummy;
    if (p->error[0])
        return cli_usage_error(cmd, "%s", p->error);
    /* a classification or shading option would be ignored without a word */
    for (int r = 0; r < p->nrec; r++)
        if (!is_preparation(p->rec_name[r]))
            return cli_usage_error(cmd, "--%s does not apply to %s, which shows the windowed "
                                   "values (use --window and --colormap)", p->rec_name[r], why);
    if (vw_cache_probe(path))
        return cli_usage_error(cmd, "%s is a classified-volume cache: %s needs the data values; "
                               "give the volume file", path, why);
    p->desc[0] = 0;
    p->up_axis = p->ref_up_axis;
    p->up_sign = p->ref_up_sign;
    double t0 = cli_now();
    if ((rc = read_input(cmd, p, ctx, path, &vol, &par, 0)))
        return rc;
    double t1 = cli_now();
    t->load = t1 - t0;
    int st = vw_prep(ctx, out, NULL, vol, &par.prep);
    vw_volume_free(vol);
    t->prep = cli_now() - t1;
    if (st)
        return precompute_error(cmd, ctx, path);
    return CLI_OK;
}
