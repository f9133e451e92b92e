/* combine_opts.c - the "Regions" option group of prep, render and rotate:
 * parts of other classified volumes inside regions (--part, the paper's
 * figure 8 from two caches), label maps with their color tables
 * (--label-map, --color-table), carving (--carve, --keep, --mask) and
 * probability volumes (--probability), applied to the classified volume
 * before it is encoded (cli_pipeline_load calls cli_combine_apply, after
 * merging), so both renderers, the cache and a rotation see one volume. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define MAX_PART 4
#define MAX_CUT 8

/* A region as given: the library's, plus the mask file it reads. */
typedef struct spec {
    vw_region r;
    const char *mask;  /* VW_REGION_MASK: its file (up to the label) */
    char file[1024];
    const char *text;  /* as given, for the description */
} spec;

struct cli_combine {
    int npart;
    const char *part[MAX_PART];
    spec preg[MAX_PART];
    int pregion[MAX_PART]; /* --part-region given */
    int ncut;
    spec cut[MAX_CUT];
    int keep[MAX_CUT];
    const char *labels, *ctable; /* --label-map, --color-table */
    int tint;              /* --label-mode tint (else replace) */
    double smooth;         /* --label-smooth */
    int normals;           /* --label-normals intensity */
    int interfaces;        /* --label-interfaces */
    const vw_volume *intensity; /* the volume file's data (cli_combine_set_intensity) */
    const char *prob;
    double full;           /* --probability's scale: 0 found from the values */
    char error[400];       /* the first bad option (cmd unknown) */
    const char *cmd;
    /* --crop in the whole volume's frame (cli_combine_crop): the box in
     * the input's voxel indices, and the input's spacing, to find it on
     * a resampled grid */
    int crop;
    size_t crop_lo[3], crop_hi[3];
    double crop_spacing[3];
};

static const cli_opt combine_opts[] = {
    { "part", "CACHE", "a classified-volume cache of the same data (voxwarp prep with another "
                       "preset) whose voxels replace these inside the next --part-region: "
                       "two classifications in one image; repeatable (4)" },
    { "part-region", "REGION", "where the last --part is used: half:NX,NY,NZ[,D] (the "
                               "voxels on the normal's side of a plane D mm from the center), "
                               "box:I0,J0,K0,I1,J1,K1 (voxel indices, inclusive) or "
                               "mask:FILE[:LABEL] (its nonzero voxels, or those equal to "
                               "LABEL)" },
    { "label-map", "FILE", "an integer label volume of this volume's frame (nearest voxel) "
                           "drawn with --color-table" },
    { "color-table", "FILE", "the colors and opacities of the labels: a 3D Slicer color "
                             "table (.ctbl, .txt) or an ITK-SNAP label description file" },
    { "label-mode", "replace|tint", "replace: the labels' surfaces instead of this "
                                    "classification (default); tint: this classification's "
                                    "colors times the labels'" },
    { "label-smooth", "SIGMA", "Gaussian smoothing of the labels' boundaries in voxels "
                               "(default 1; 0: voxel staircase)" },
    { "label-normals", "label|intensity", "the labels' surfaces shaded with the smoothed "
                                          "labels' gradient (default) or with the volume's "
                                          "own (its anatomy's surface, not the voxel steps "
                                          "of the segmentation)" },
    { "label-interfaces", NULL, "each label its own surface, so the boundary between two "
                                "touching labels is a surface too (seen through labels "
                                "that are not opaque)" },
    { "carve", "REGION", "make the voxels inside REGION (as --part-region) transparent; "
                         "repeatable (8 with --keep and --mask)" },
    { "keep", "REGION", "make the voxels outside REGION transparent; repeatable" },
    { "mask", "FILE[:keep|:remove]", "a binary or label volume of this volume's frame "
                                     "(nearest voxel): keep (default) or remove its "
                                     "nonzero voxels" },
    { "probability", "FILE[:1|:255]", "a probability or confidence volume of this volume's "
                                      "frame multiplying the opacity; its full scale 1 or "
                                      "255 (default: 255 if a value exceeds 1)" },
    { NULL, NULL, NULL },
};

static int combine_error(cli_combine *c, const char *fmt, const char *name, const char *value)
{
    char msg[400];
    snprintf(msg, sizeof msg, fmt, name, value);
    if (c->cmd)
        return cli_usage_error(c->cmd, "%s", msg);
    if (!c->error[0])
        snprintf(c->error, sizeof c->error, "%s", msg);
    return 0;
}

/* value ends with ":word": its length without it, else 0. */
static size_t suffix(const char *value, const char *word)
{
    size_t n = strlen(value), w = strlen(word);
    return n > w + 1 && value[n - w - 1] == ':' && strcmp(value + n - w, word) == 0
               ? n - w - 1
               : 0;
}

static int set_mask(spec *s, const char *file, size_t len)
{
    if (len == 0 || len >= sizeof s->file)
        return -1;
    memcpy(s->file, file, len);
    s->file[len] = 0;
    s->mask = s->file;
    s->r.kind = VW_REGION_MASK;
    return 0;
}

/* half:..., box:... or mask:FILE[:LABEL] into s; 0, or -1 if invalid. */
static int parse_region(const char *value, spec *s)
{
    memset(s, 0, sizeof *s);
    s->text = value;
    s->r.label = -1;
    double v[6];
    if (strncmp(value, "half:", 5) == 0) {
        value += 5;
        s->r.kind = VW_REGION_HALF;
        if (cli_parse_doubles(value, v, 4) == 0)
            s->r.offset = v[3];
        else if (cli_parse_doubles(value, v, 3))
            return -1;
        if (!isfinite(v[0] + v[1] + v[2] + s->r.offset) || (!v[0] && !v[1] && !v[2]))
            return -1;
        memcpy(s->r.normal, v, sizeof s->r.normal);
        return 0;
    }
    if (strncmp(value, "box:", 4) == 0) {
        s->r.kind = VW_REGION_BOX;
        if (cli_parse_doubles(value + 4, v, 6))
            return -1;
        for (int a = 0; a < 3; a++) {
            if (v[a] != floor(v[a]) || v[a + 3] != floor(v[a + 3]) || v[a] < 0 ||
                v[a + 3] < v[a] || v[a + 3] > 1e9)
                return -1;
            s->r.lo[a] = (long)v[a];
            s->r.hi[a] = (long)v[a + 3];
        }
        return 0;
    }
    if (strncmp(value, "mask:", 5) == 0) {
        value += 5;
        const char *colon = strrchr(value, ':');
        long label;
        if (colon && cli_parse_int(colon + 1, 0, 1L << 31, &label) == 0) {
            s->r.label = (double)label;
            return set_mask(s, value, (size_t)(colon - value));
        }
        return set_mask(s, value, strlen(value));
    }
    return -1;
}

static const char region_help[] = "--%s '%s': expected half:NX,NY,NZ[,D] (a nonzero normal), "
                                  "box:I0,J0,K0,I1,J1,K1 (indices, I0 <= I1) or "
                                  "mask:FILE[:LABEL]";

static int combine_handle(void *state, const char *name, const char *value)
{
    cli_combine *c = state;
    if (strcmp(name, "part") == 0) {
        if (c->npart == MAX_PART)
            return combine_error(c, "--%s '%s': at most 4 parts", name, value);
        c->part[c->npart++] = value;
    } else if (strcmp(name, "part-region") == 0) {
        if (!c->npart)
            return combine_error(c, "--%s '%s': give --part CACHE first", name, value);
        if (c->pregion[c->npart - 1])
            return combine_error(c, "--%s '%s': this --part has its region already", name,
                                 value);
        if (parse_region(value, &c->preg[c->npart - 1]))
            return combine_error(c, region_help, name, value);
        c->pregion[c->npart - 1] = 1;
    } else if (strcmp(name, "carve") == 0 || strcmp(name, "keep") == 0 ||
               strcmp(name, "mask") == 0) {
        if (c->ncut == MAX_CUT)
            return combine_error(c, "--%s '%s': at most 8 of --carve, --keep and --mask", name,
                                 value);
        spec *s = &c->cut[c->ncut];
        int keep = name[0] == 'k';
        if (name[0] == 'm') {
            size_t n;
            memset(s, 0, sizeof *s);
            s->text = value;
            s->r.label = -1;
            keep = 1;
            if ((n = suffix(value, "remove")))
                keep = 0;
            else if (!(n = suffix(value, "keep")))
                n = strlen(value);
            if (set_mask(s, value, n))
                return combine_error(c, "--%s '%s': expected FILE[:keep|:remove]", name, value);
        } else if (parse_region(value, s)) {
            return combine_error(c, region_help, name, value);
        }
        c->keep[c->ncut++] = keep;
    } else if (strcmp(name, "label-map") == 0 || strcmp(name, "color-table") == 0) {
        const char **f = name[0] == 'l' ? &c->labels : &c->ctable;
        if (*f)
            return combine_error(c, "--%s '%s': given already", name, value);
        *f = value;
    } else if (strcmp(name, "label-mode") == 0) {
        if (strcmp(value, "replace") && strcmp(value, "tint"))
            return combine_error(c, "--%s '%s': expected replace or tint", name, value);
        c->tint = value[0] == 't';
    } else if (strcmp(name, "label-smooth") == 0) {
        double v;
        if (cli_parse_double(value, &v) || !(v >= 0 && v <= 64))
            return combine_error(c, "--%s '%s': expected a sigma in 0..64 voxels", name, value);
        c->smooth = v;
    } else if (strcmp(name, "label-normals") == 0) {
        if (strcmp(value, "label") && strcmp(value, "intensity"))
            return combine_error(c, "--%s '%s': expected label or intensity", name, value);
        c->normals = value[0] == 'i';
    } else if (strcmp(name, "label-interfaces") == 0) {
        c->interfaces = 1;
    } else if (strcmp(name, "probability") == 0) {
        size_t n;
        if (c->prob)
            return combine_error(c, "--%s '%s': --probability was given already", name, value);
        c->full = 0;
        if ((n = suffix(value, "255")))
            c->full = 255;
        else if ((n = suffix(value, "1")))
            c->full = 1;
        c->prob = value;
        if (n) { /* the file's name alone */
            char *f = malloc(n + 1);
            if (!f)
                return combine_error(c, "--%s '%s': out of memory", name, value);
            memcpy(f, value, n);
            f[n] = 0;
            c->prob = f;
        }
    }
    return 0;
}

cli_combine *cli_combine_new(void)
{
    cli_combine *c = calloc(1, sizeof *c);
    if (c)
        c->smooth = 1;
    return c;
}

static int owns_prob(const cli_combine *c) { return c->prob && c->full; }

void cli_combine_free(cli_combine *c)
{
    if (!c)
        return;
    if (owns_prob(c))
        free((char *)c->prob);
    free(c);
}

void cli_combine_set_cmd(cli_combine *c, const char *cmd) { c->cmd = cmd; }

cli_group cli_combine_group(cli_combine *c)
{
    cli_group g = { "Regions", combine_opts, combine_handle, c };
    return g;
}

void cli_combine_set_intensity(cli_combine *c, const vw_volume *vol) { c->intensity = vol; }

int cli_combine_wants_intensity(const cli_combine *c)
{
    return c && c->labels && c->normals;
}

int cli_combine_active(const cli_combine *c)
{
    return c && (c->npart || c->ncut || c->prob || c->labels || c->ctable || c->error[0] ||
                 c->crop);
}

void cli_combine_crop(cli_combine *c, const vw_prep_opts *o, const double spacing[3])
{
    c->crop = o && o->crop;
    if (!c->crop)
        return;
    memcpy(c->crop_lo, o->crop_lo, sizeof c->crop_lo);
    memcpy(c->crop_hi, o->crop_hi, sizeof c->crop_hi);
    memcpy(c->crop_spacing, spacing, sizeof c->crop_spacing);
}

/* The crop box on the classified grid: the voxels whose centers lie in
 * the input's lo .. hi - 1 (a resampling by f puts input voxel x at f x;
 * the hair of tolerance keeps an end voxel that lands on it exactly). */
static vw_region crop_region(const cli_combine *c, const vw_grid *grid)
{
    vw_region r = { .kind = VW_REGION_BOX };
    for (int a = 0; a < 3; a++) {
        double f = c->crop_spacing[a] / grid->spacing[a];
        r.lo[a] = (long)ceil((double)c->crop_lo[a] * f - 1e-6);
        r.hi[a] = (long)floor((double)(c->crop_hi[a] - 1) * f + 1e-6);
    }
    return r;
}

void cli_combine_describe(const cli_combine *c, char *buf, size_t size)
{
    size_t n = strlen(buf);
    if (c->labels && n < size)
        n += (size_t)snprintf(buf + n, size - n, " labels=%s color-table=%s label-mode=%s "
                              "label-smooth=%g%s%s", c->labels, c->ctable,
                              c->tint ? "tint" : "replace", c->smooth,
                              c->normals ? " label-normals=intensity" : "",
                              c->interfaces ? " label-interfaces" : "");
    for (int k = 0; k < c->npart && n < size; k++)
        n += (size_t)snprintf(buf + n, size - n, " part=%s region=%s", c->part[k],
                              c->preg[k].text);
    for (int k = 0; k < c->ncut && n < size; k++)
        n += (size_t)snprintf(buf + n, size - n, " %s=%s", c->keep[k] ? "keep" : "carve",
                              c->cut[k].text);
    if (c->prob && n < size)
        n += (size_t)snprintf(buf + n, size - n, " probability=%s:%g", c->prob, c->full);
    if (c->crop && n < size)
        snprintf(buf + n, size - n, " crop=%zu:%zu,%zu:%zu,%zu:%zu frame=whole", c->crop_lo[0],
                 c->crop_hi[0], c->crop_lo[1], c->crop_hi[1], c->crop_lo[2], c->crop_hi[2]);
}

/* The volume in `path` placed on `grid` (nearest voxel).  A grid whose
 * origin is unknown (a cache's) is taken to start where the volume does. */
static int read_placed(const char *cmd, vw_ctx *ctx, const char *path, const vw_grid *grid,
                       int no_origin, vw_volume **out)
{
    vw_volume *vol = NULL;
    *out = NULL;
    vw_grid g = *grid;
    if (vw_volume_read(ctx, &vol, path, NULL) == VW_OK && no_origin)
        memcpy(g.origin, vol->origin, sizeof g.origin);
    if (!vol || vw_volume_place_nearest(ctx, out, vol, &g)) {
        vw_volume_free(vol);
        return cli_lib_error(cmd, ctx);
    }
    vw_volume_free(vol);
    return CLI_OK;
}

/* Applies region s (mask read if it has one) by select (part) or cut. */
static int apply_region(const char *cmd, vw_ctx *ctx, const vw_params *par,
                        const vw_grid *grid, spec *s,
                        const vw_classified *part, int keep, vw_classified **cv)
{
    vw_volume *m = NULL;
    if (s->mask) {
        int rc = read_placed(cmd, ctx, s->mask, grid, !par, &m);
        if (rc)
            return rc;
        s->r.mask = m;
    }
    int st = part ? vw_classified_select(ctx, cv, part, &s->r)
                  : vw_classified_cut(ctx, *cv, &s->r, keep);
    s->r.mask = NULL;
    vw_volume_free(m);
    return st ? cli_lib_error(cmd, ctx) : CLI_OK;
}

/* The label map drawn (replacing *cv) or tinting *cv. */
static int apply_labels(const char *cmd, cli_combine *c, vw_ctx *ctx, const vw_params *par,
                        const vw_grid *grid, vw_classified **cv)
{
    if (!c->labels || !c->ctable)
        return cli_usage_error(cmd, "--label-map and --color-table go together");
    if (c->tint && (c->normals || c->interfaces))
        return cli_usage_error(cmd, "--label-normals and --label-interfaces draw the labels' "
                               "surfaces: they go with --label-mode replace, not tint");
    if (c->normals && !c->intensity)
        return cli_usage_error(cmd, "--label-normals intensity needs the volume file's data, "
                               "not a cache");
    vw_color_table *t = NULL;
    vw_volume *lab = NULL;
    if (vw_color_table_read(ctx, &t, c->ctable))
        return cli_lib_error(cmd, ctx);
    int rc = read_placed(cmd, ctx, c->labels, grid, !par, &lab);
    if (rc) {
        vw_color_table_free(t);
        return rc;
    }
    int st;
    if (c->tint) {
        st = vw_classified_tint(ctx, cv, lab, t);
    } else {
        vw_classified *lc = NULL;
        vw_label_opts o;
        vw_label_opts_init(&o);
        o.smooth = c->smooth;
        o.normals = c->normals ? VW_LABEL_NORMALS_INTENSITY : VW_LABEL_NORMALS_LABEL;
        o.intensity = c->intensity;
        o.interfaces = c->interfaces;
        /* in the lighting mode of the volume it replaces (p's) */
        vw_params cam;
        if (!par && (*cv)->normal) { /* a camera-mode cache: its mode, default shading */
            vw_params_init(&cam);
            cam.lighting = VW_LIGHTING_CAMERA;
        }
        st = vw_classify_labels_with(ctx, &lc, lab, t, &o, par ? par : (*cv)->normal ? &cam
                                                                                     : NULL);
        if (!st) {
            vw_classified_free(*cv);
            *cv = lc;
        }
    }
    vw_volume_free(lab);
    vw_color_table_free(t);
    return st ? cli_lib_error(cmd, ctx) : CLI_OK;
}

int cli_combine_apply(const char *cmd, cli_combine *c, vw_ctx *ctx, const vw_params *par,
                      const vw_grid *grid, vw_classified **cv)
{
    if (c->error[0])
        return cli_usage_error(cmd, "%s", c->error);
    if (c->labels || c->ctable) {
        int rc = apply_labels(cmd, c, ctx, par, grid, cv);
        if (rc)
            return rc;
    }
    for (int k = 0; k < c->npart; k++) {
        if (!c->pregion[k])
            return cli_usage_error(cmd, "--part %s: give its --part-region", c->part[k]);
        if (!vw_cache_probe(c->part[k]))
            return cli_usage_error(cmd, "--part %s: not a classified-volume cache (make one "
                                   "with voxwarp prep)", c->part[k]);
        vw_classified *pc = NULL;
        if (vw_cache_read(ctx, &pc, c->part[k], NULL, 0))
            return cli_lib_error(cmd, ctx);
        int rc = apply_region(cmd, ctx, par, grid, &c->preg[k], pc, 0, cv);
        vw_classified_free(pc);
        if (rc)
            return rc;
    }
    for (int k = 0; k < c->ncut; k++) {
        int rc = apply_region(cmd, ctx, par, grid, &c->cut[k], NULL, c->keep[k], cv);
        if (rc)
            return rc;
    }
    if (c->prob) {
        vw_volume *pv = NULL;
        int rc = read_placed(cmd, ctx, c->prob, grid, !par, &pv);
        if (rc)
            return rc;
        int st = vw_classified_probability(ctx, *cv, pv, c->full);
        vw_volume_free(pv);
        if (st)
            return cli_lib_error(cmd, ctx);
    }
    /* last: the box removes whatever the other options put outside it, as
     * cutting the volume before them does */
    if (c->crop && par) {
        vw_region r = crop_region(c, grid);
        if (vw_classified_cut(ctx, *cv, &r, 1))
            return cli_lib_error(cmd, ctx);
    }
    return CLI_OK;
}
