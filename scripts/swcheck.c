/* swcheck.c - validation and timing of the shear-warp renderer, built by
 * scripts/validate.sh against build/libvoxwarp.a (not part of the library).
 *
 *   swcheck validate [opts] VOLUME   PSNR of shear-warp vs the ray caster
 *                                    over N view directions
 *   swcheck reference [opts] VOLUME  PSNR of shear-warp and of the ray
 *                                    caster (both at their defaults)
 *                                    against a converged ray caster
 *   swcheck rotate   [opts] VOLUME   11 frames 1 degree apart about the
 *                                    principal-axis switch (40..50 for
 *                                    cubic voxels): frame-to-frame RMSE
 *   swcheck time     [opts] VOLUME   milliseconds per frame over a
 *                                    rotation (medians)
 *
 * VOLUME is a file the library reads, "raw:X,Y,Z:TYPE[:little|big][:OFF]
 * :PATH", "ml:N" (an N^3 Marschner-Lobb volume, made here) or
 * "phantom:KIND:N" (vw_phantom; values 0..1 map to 0..255), or a .vwc cache
 * made by `voxwarp prep` (classified as the tool does: presets, up axis).  The volume is mapped
 * to 8 bits through a window (default its 1st..99.5th percentile, or
 * --window LO,HI), then classified as the benchmark does: opacity = value
 * ramp x gradient-magnitude ramp (central differences / 2, 8-bit units per
 * voxel), color = diffuse shading with the gradient as normal (a cache is
 * used as it is).  On an
 * error it prints one line and exits 1 (a script tool, not library code). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "voxwarp.h"
#include "rle_slices.h" /* vw__slices_pick */
#include "vw_test.h"    /* vw_factor_view */

#define MAXR 16
typedef struct ramp {
    int n;
    double x[MAXR], y[MAXR];
} ramp;

typedef struct args {
    const char *mode, *input;
    double spacing[3];
    int spacing_set;
    double window[2];
    int window_set;
    ramp vr, gr;
    int color;
    int size, views, threads;
    double elevation, zoom, early, min_op;
    int up, up_sign;
    double bg;          /* background gray level, 0..1 */
    int bicubic;
    int ss;             /* --supersample: 0 automatic */
    int slices;         /* --slices: 0 automatic, 1 off, N forced */
    int refdiv;         /* --fine-ref N: also compare with a ray caster at step / N */
    double az_offset;   /* --az-offset D: rotate's frames start D degrees later */
    double ref_step;    /* reference: the converged ray caster's step (0.25) */
    int ref_rays;       /* and its rays per pixel along each image axis (4) */
    int check_ref;      /* reference: also the reference at half the step, twice the rays */
    int ss_extra;       /* reference: also shear-warp with N x N supersampling forced (2) */
    int camera;         /* --lighting camera: unshaded colors + normals, three-point lights */
    const char *save;
} args;

static void die(const char *what, vw_ctx *ctx)
{
    fprintf(stderr, "swcheck: %s%s%s\n", what, ctx ? ": " : "", ctx ? vw_ctx_error(ctx) : "");
    exit(1);
}

static void parse_ramp(ramp *r, const char *s)
{
    r->n = 0;
    while (*s && r->n < MAXR) {
        char *e;
        r->x[r->n] = strtod(s, &e);
        if (*e != ':')
            die("ramp: expected V:A,V:A,...", NULL);
        r->y[r->n] = strtod(e + 1, &e);
        r->n++;
        s = *e == ',' ? e + 1 : e;
    }
}

static double ramp_eval(const ramp *r, double x)
{
    if (r->n == 0)
        return 1;
    if (x <= r->x[0])
        return r->y[0];
    for (int i = 1; i < r->n; i++)
        if (x <= r->x[i])
            return r->y[i - 1] + (r->y[i] - r->y[i - 1]) * (x - r->x[i - 1]) /
                                     (r->x[i] - r->x[i - 1]);
    return r->y[r->n - 1];
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* CPU time of the whole process (all threads): less disturbed than wall
 * time by other load on a shared machine. */
static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* The Marschner-Lobb test signal (1994) on [-1, 1]^3, in 0..1. */
static double marschner_lobb(double x, double y, double z)
{
    const double fm = 6, al = 0.25;
    double r = sqrt(x * x + y * y);
    double pr = cos(2 * M_PI * fm * cos(M_PI * r / 2));
    return (1 - sin(M_PI * z / 2) + al * (1 + pr)) / (2 * (1 + al));
}

/* The volume as 8-bit values (window applied), with dim and spacing. */
static uint8_t *load8(vw_ctx *ctx, const args *a, size_t dim[3], double sp[3])
{
    uint8_t *q;
    if (strncmp(a->input, "ml:", 3) == 0) {
        size_t n = (size_t)atol(a->input + 3);
        if (n < 2)
            die("ml:N needs N >= 2", NULL);
        dim[0] = dim[1] = dim[2] = n;
        sp[0] = sp[1] = sp[2] = 1;
        q = malloc(n * n * n);
        for (size_t k = 0; k < n; k++)
            for (size_t j = 0; j < n; j++)
                for (size_t i = 0; i < n; i++) {
                    double c = 2.0 / (double)(n - 1);
                    double v = marschner_lobb(i * c - 1, j * c - 1, k * c - 1);
                    q[(k * n + j) * n + i] = (uint8_t)lrint(255 * fmin(fmax(v, 0), 1));
                }
        return q;
    }
    if (strncmp(a->input, "phantom:", 8) == 0) {
        char kind[64];
        size_t n = 0;
        const char *c = strrchr(a->input, ':');
        snprintf(kind, sizeof kind, "%.*s", (int)(c - a->input - 8), a->input + 8);
        n = (size_t)atol(c + 1);
        vw_volume *vol;
        if (vw_phantom(ctx, &vol, kind, n) != VW_OK)
            die("phantom", ctx);
        memcpy(dim, vol->dim, sizeof vol->dim);
        memcpy(sp, vol->spacing, sizeof vol->spacing);
        size_t cnt = vw_volume_count(vol);
        q = malloc(cnt);
        for (size_t v = 0; v < cnt; v++)
            q[v] = (uint8_t)lrint(255 * fmin(fmax(vw_volume_get_index(vol, v), 0), 1));
        vw_volume_free(vol);
        return q;
    }
    vw_read_opts ro;
    vw_read_opts_init(&ro);
    const char *path = a->input;
    char spec[256];
    if (strncmp(a->input, "raw:", 4) == 0) {
        const char *last = strrchr(a->input, ':');
        size_t len = (size_t)(last - (a->input + 4));
        if (len >= sizeof spec)
            die("raw spec too long", NULL);
        memcpy(spec, a->input + 4, len);
        spec[len] = 0;
        if (vw_read_opts_parse_raw(&ro, spec) != VW_OK)
            die("bad raw spec (X,Y,Z:TYPE[:little|big][:OFFSET])", NULL);
        path = last + 1;
    }
    vw_volume *vol;
    if (vw_volume_read(ctx, &vol, path, &ro) != VW_OK)
        die("reading the volume", ctx);
    memcpy(dim, vol->dim, sizeof vol->dim);
    memcpy(sp, vol->spacing, sizeof vol->spacing);
    double lo = a->window[0], hi = a->window[1];
    if (!a->window_set) {
        double p[2] = { 1, 99.5 }, o[2];
        if (vw_volume_percentiles(ctx, vol, p, 2, o) != VW_OK)
            die("percentiles", ctx);
        lo = o[0];
        hi = o[1] > o[0] ? o[1] : o[0] + 1;
    }
    size_t n = vw_volume_count(vol);
    q = malloc(n);
    for (size_t v = 0; v < n; v++) {
        double x = (vw_volume_get_index(vol, v) - lo) / (hi - lo);
        q[v] = (uint8_t)lrint(255 * (isfinite(x) ? fmin(fmax(x, 0), 1) : 0));
    }
    vw_volume_free(vol);
    return q;
}

static vw_classified *classify(vw_ctx *ctx, const args *a, size_t *nonzero)
{
    size_t dim[3];
    double sp[3];
    uint8_t *q = load8(ctx, a, dim, sp);
    if (a->spacing_set)
        memcpy(sp, a->spacing, sizeof sp);
    vw_classified *cv;
    if (vw_classified_new(ctx, &cv, dim, sp, a->color) != VW_OK)
        die("classified volume", ctx);
    const double L[3] = { 0.48, 0.36, 0.8 };
    size_t st[3] = { 1, dim[0], dim[0] * dim[1] }, nz = 0;
    int vb = a->color + 1;
    if (a->camera && vw_classified_add_normals(cv) != VW_OK)
        die("normal plane", ctx);
    for (size_t k = 0; k < dim[2]; k++)
        for (size_t j = 0; j < dim[1]; j++)
            for (size_t i = 0; i < dim[0]; i++) {
                size_t idx[3] = { i, j, k }, v = i + j * st[1] + k * st[2];
                double g[3], gm = 0;
                for (int ax = 0; ax < 3; ax++) {
                    size_t lo = idx[ax] > 0 ? v - st[ax] : v;
                    size_t hi = idx[ax] + 1 < dim[ax] ? v + st[ax] : v;
                    g[ax] = (q[hi] - (double)q[lo]) / 2;
                    gm += g[ax] * g[ax];
                }
                gm = sqrt(gm);
                double op = ramp_eval(&a->vr, q[v]) * ramp_eval(&a->gr, gm);
                double nl = gm > 0 ? fabs(g[0] * L[0] + g[1] * L[1] + g[2] * L[2]) / gm : 0;
                double sh = a->camera ? 1.0 : 0.25 + 0.75 * nl;
                if (a->camera) /* the normal code of N = -grad f / |grad f| */
                    cv->normal[v] = gm > 0 ? vw_normal_encode((double[3]){ -g[0] / gm, -g[1] / gm,
                                                                           -g[2] / gm })
                                           : 0;
                uint8_t *p = cv->data + v * vb;
                if (a->color == 1) {
                    p[0] = (uint8_t)lrint(255 * sh);
                } else {
                    double t = q[v] / 255.0;
                    p[0] = (uint8_t)lrint(255 * sh);
                    p[1] = (uint8_t)lrint(255 * sh * (0.55 + 0.45 * t));
                    p[2] = (uint8_t)lrint(255 * sh * (0.35 + 0.65 * t));
                }
                p[a->color] = (uint8_t)lrint(255 * fmin(fmax(op, 0), 1));
                nz += p[a->color] / 255.0 > a->min_op;
            }
    free(q);
    *nonzero = nz;
    return cv;
}

/* A classified volume from a cache made by `voxwarp prep` (its preset,
 * window and shading exactly as the tool makes them); the view's up axis
 * is the one the cache records, the one its shading was made for. */
static vw_classified *load_cache(vw_ctx *ctx, args *a)
{
    vw_classified *cv;
    char params[1024];
    if (vw_cache_read(ctx, &cv, a->input, params, sizeof params) != VW_OK)
        die("reading the cache", ctx);
    if (strncmp(params, "up=", 3) == 0 && (params[3] == '+' || params[3] == '-') &&
        params[4] >= 'x' && params[4] <= 'z') {
        a->up_sign = params[3] == '+' ? 1 : -1;
        a->up = params[4] - 'x';
    }
    return cv;
}

static vw_image *new_image(vw_ctx *ctx, const vw_view *v, int color)
{
    vw_image *img;
    if (vw_image_new(ctx, &img, v->width, v->height, color, 8) != VW_OK)
        die("image", ctx);
    return img;
}

static void base_view(const args *a, vw_view *v)
{
    vw_view_init(v);
    v->width = v->height = a->size;
    v->zoom = a->zoom;
    v->up_axis = a->up;
    v->up_sign = a->up_sign;
    v->elevation = a->elevation;
}

static void base_opts(const args *a, vw_render_opts *o)
{
    vw_render_opts_init(o);
    o->early_termination = a->early;
    o->min_opacity = a->min_op;
    o->threads = a->threads;
    o->background[0] = o->background[1] = o->background[2] = a->bg;
    if (a->camera) /* key, fill and back light, fixed to the camera */
        vw_lighting_preset(NULL, &o->lighting, "three-point");
}

static int cmp_double(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static void save_png(vw_ctx *ctx, const args *a, const char *tag, const vw_image *img)
{
    if (!a->save)
        return;
    char path[512];
    snprintf(path, sizeof path, "%s_%s.png", a->save, tag);
    if (vw_png_write(ctx, path, img, 6) != VW_OK)
        die("writing a PNG", ctx);
}

/* The shear-warp factorization of view v of cv. */
static vw_factor factor(vw_ctx *ctx, const vw_view *v, const vw_classified *cv)
{
    double M[3][4];
    vw_factor f;
    if (vw_view_matrix(ctx, M, v, cv->dim, cv->spacing) != VW_OK ||
        vw_factor_view(ctx, &f, M, cv->dim, cv->spacing) != VW_OK)
        die("factoring", ctx);
    return f;
}

/* View n of `views` directions spread evenly over the sphere (a Fibonacci
 * lattice), as azimuth and elevation about the view's up axis. */
/* Shear-warp's sample spacing along the ray over L0 for this view: the
 * sheared slice spacing, over the slices per voxel slice that its
 * --slices setting adds (the renderer's own rule). */
static double sw_step(vw_ctx *ctx, const args *a, const vw_view *v, const vw_classified *cv)
{
    vw_factor f = factor(ctx, v, cv);
    double l0 = fmin(cv->spacing[0], fmin(cv->spacing[1], cv->spacing[2]));
    return f.sample_length / l0 / vw__slices_pick(a->slices, &f, cv->spacing);
}

static void fib_view(vw_view *v, int n, int views)
{
    double z = 1 - (2.0 * n + 1) / views, r = sqrt(1 - z * z);
    double phi = n * M_PI * (3 - sqrt(5.0));
    v->azimuth = fmod(phi * 180 / M_PI, 360);
    v->elevation = atan2(z, r) * 180 / M_PI;
}

/* Both renderers over `views` directions spread evenly over the sphere
 * (a Fibonacci lattice): PSNR median, worst and the worst view. */
static void run_validate(vw_ctx *ctx, const args *a, const vw_classified *cv, vw_shearwarp *sw)
{
    vw_view v;
    base_view(a, &v);
    vw_render_opts o;
    base_opts(a, &o);
    vw_image *sa = new_image(ctx, &v, cv->color), *ra = new_image(ctx, &v, cv->color);
    vw_image *fa = new_image(ctx, &v, cv->color);
    double *ps = malloc(sizeof(double) * a->views), worst = INFINITY, waz = 0, wel = 0;
    double *pf[2] = { malloc(sizeof(double) * a->views), malloc(sizeof(double) * a->views) };
    for (int n = 0; n < a->views; n++) {
        fib_view(&v, n, a->views);
        if (vw_shearwarp_render(sw, sa, &v, &o) != VW_OK)
            die("shear-warp", ctx);
        /* the ray caster samples at the sheared slice spacing */
        o.step = sw_step(ctx, a, &v, cv);
        if (vw_raycast(ctx, ra, cv, &v, &o) != VW_OK)
            die("ray caster", ctx);
        vw_image_diff d;
        if (vw_image_compare(ctx, &d, sa, ra, 0) != VW_OK)
            die("compare", ctx);
        ps[n] = d.psnr;
        if (a->refdiv > 1) {
            /* a finer ray caster (step / N, opacity corrected): which of
             * the two is nearer the converged image */
            vw_render_opts of = o;
            of.step = o.step / a->refdiv;
            vw_image_diff ds, dr;
            if (vw_raycast(ctx, fa, cv, &v, &of) != VW_OK ||
                vw_image_compare(ctx, &ds, sa, fa, 0) != VW_OK ||
                vw_image_compare(ctx, &dr, ra, fa, 0) != VW_OK)
                die("fine ray caster", ctx);
            pf[0][n] = ds.psnr;
            pf[1][n] = dr.psnr;
        }
        if (d.psnr < worst) {
            worst = d.psnr;
            waz = v.azimuth;
            wel = v.elevation;
            save_png(ctx, a, "worst_sw", sa);
            save_png(ctx, a, "worst_rc", ra);
        }
    }
    double med = median(ps, a->views);
    printf("psnr views %d median %.2f worst %.2f worst_view az %.1f el %.1f\n", a->views, med,
           worst, waz, wel);
    if (a->refdiv > 1) {
        double w[2] = { INFINITY, INFINITY };
        for (int n = 0; n < a->views; n++)
            for (int k = 0; k < 2; k++)
                w[k] = fmin(w[k], pf[k][n]);
        printf("fine_ref step/%d: shearwarp median %.2f worst %.2f | raycast median %.2f "
               "worst %.2f\n", a->refdiv, median(pf[0], a->views), w[0],
               median(pf[1], a->views), w[1]);
    }
    free(pf[0]);
    free(pf[1]);
    vw_image_free(fa);
    free(ps);
    vw_image_free(sa);
    vw_image_free(ra);
}

/* PSNR of a against b (both the view's size and channels). */
static double psnr(vw_ctx *ctx, const vw_image *a, const vw_image *b)
{
    vw_image_diff d;
    if (vw_image_compare(ctx, &d, a, b, 0) != VW_OK)
        die("compare", ctx);
    return d.psnr;
}

static double minimum(const double *v, int n, int *at)
{
    int k = 0;
    for (int i = 1; i < n; i++)
        if (v[i] < v[k])
            k = i;
    if (at)
        *at = k;
    return v[k];
}

/* Bins of the sheared sample spacing L / L0 (1 along an axis, up to
 * sqrt(3) for cubic voxels at the diagonal, more for anisotropic ones):
 * where shear-warp's one sample per slice is sparsest. */
static const double spacing_bins[] = { 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1e9 };
#define NBINS (int)(sizeof spacing_bins / sizeof spacing_bins[0] - 1)

/* Over `views` directions (the Fibonacci lattice of validate): shear-warp
 * at its defaults (a) and the ray caster at its defaults, step 1 and one
 * ray per pixel (b), each against a converged reference, the ray caster
 * at --ref-step with --ref-rays x --ref-rays rays per pixel; and (c)
 * shear-warp against (b).  The gap a - b per view says how much further
 * from the converged image shear-warp is than the ray caster. */
static void run_reference(vw_ctx *ctx, const args *a, const vw_classified *cv, vw_shearwarp *sw,
                          vw_shearwarp *sw2, vw_shearwarp *sw3)
{
    vw_view v;
    base_view(a, &v);
    vw_render_opts o;
    base_opts(a, &o);
    vw_render_opts ro = o;
    ro.step = a->ref_step;
    ro.rays_per_pixel = a->ref_rays;
    vw_image *si = new_image(ctx, &v, cv->color), *ri = new_image(ctx, &v, cv->color);
    vw_image *fi = new_image(ctx, &v, cv->color), *ci = new_image(ctx, &v, cv->color);
    int nv = a->views;
    double *val[13];
    for (int k = 0; k < 13; k++)
        val[k] = malloc(sizeof(double) * nv);
    double *sa = val[0], *rb = val[1], *sc = val[2], *gap = val[3], *cs = val[4], *cr = val[5];
    double *rs = val[6], *s2 = val[7], *p1 = val[8], *sp1 = val[9], *rp1 = val[10];
    double *sf = val[11], *gapo = val[12];
    vw_image *pi = new_image(ctx, &v, cv->color);
    double *ratio = malloc(sizeof(double) * nv), l0 = fmin(cv->spacing[0],
                                                            fmin(cv->spacing[1], cv->spacing[2]));
    double t[4] = { 0, 0, 0, 0 };
    printf("reference step %g rays %dx%d | default ray caster step %g rays 1 | size %d | "
           "early %g min_opacity %g\n", ro.step, ro.rays_per_pixel, ro.rays_per_pixel, o.step,
           a->size, o.early_termination, o.min_opacity);
    for (int n = 0; n < nv; n++) {
        fib_view(&v, n, nv);
        ratio[n] = factor(ctx, &v, cv).sample_length / l0;
        double t0 = now_ms();
        if (vw_shearwarp_render(sw, si, &v, &o) != VW_OK)
            die("shear-warp", ctx);
        double t1 = now_ms();
        if (vw_raycast(ctx, ri, cv, &v, &o) != VW_OK)
            die("ray caster", ctx);
        double t2 = now_ms();
        if (vw_raycast(ctx, fi, cv, &v, &ro) != VW_OK)
            die("reference ray caster", ctx);
        t[0] += t1 - t0;
        t[1] += t2 - t1;
        t[2] += now_ms() - t2;
        sa[n] = psnr(ctx, si, fi);
        rb[n] = psnr(ctx, ri, fi);
        sc[n] = psnr(ctx, si, ri);
        gap[n] = sa[n] - rb[n];
        /* the ray caster with shear-warp's sample spacing along the ray:
         * what the sampling along the ray alone costs it */
        vw_render_opts so = o;
        so.step = ratio[n];
        if (vw_raycast(ctx, ci, cv, &v, &so) != VW_OK)
            die("ray caster", ctx);
        rs[n] = psnr(ctx, ci, fi);
        /* shear-warp with N x N intermediate pixels per voxel forced: what
         * the in-slice resampling costs it */
        if (vw_shearwarp_render(sw2, ci, &v, &o) != VW_OK)
            die("shear-warp", ctx);
        s2[n] = psnr(ctx, ci, fi);
        /* shear-warp without intermediate slices (f): what they gain */
        double t3 = now_ms();
        if (vw_shearwarp_render(sw3, ci, &v, &o) != VW_OK)
            die("shear-warp", ctx);
        t[3] += now_ms() - t3;
        sf[n] = psnr(ctx, ci, fi);
        gapo[n] = sf[n] - rb[n];
        /* the reference's step with one ray per pixel center: converged
         * along the ray but point-sampled in the image, like both
         * renderers; against it the sampling along the ray shows alone */
        vw_render_opts po = ro;
        po.rays_per_pixel = 1;
        if (vw_raycast(ctx, pi, cv, &v, &po) != VW_OK)
            die("ray caster", ctx);
        p1[n] = psnr(ctx, pi, fi);
        sp1[n] = psnr(ctx, si, pi);
        rp1[n] = psnr(ctx, ri, pi);
        if (a->check_ref) {
            /* is the reference converged: half its step, twice its rays */
            vw_render_opts co = ro;
            co.step = ro.step / 2;
            if (vw_raycast(ctx, ci, cv, &v, &co) != VW_OK)
                die("finer reference", ctx);
            cs[n] = psnr(ctx, fi, ci);
            co = ro;
            co.rays_per_pixel = 2 * ro.rays_per_pixel;
            if (vw_raycast(ctx, ci, cv, &v, &co) != VW_OK)
                die("finer reference", ctx);
            cr[n] = psnr(ctx, fi, ci);
        }
        printf("view %d az %.1f el %.1f spacing %.3f sw_ref %.2f rc_ref %.2f sw_rc %.2f "
               "gap %.2f rcs_ref %.2f sw%d_ref %.2f ref1_ref %.2f sw_ref1 %.2f rc_ref1 %.2f", n,
               v.azimuth, v.elevation, ratio[n], sa[n], rb[n], sc[n], gap[n], rs[n], a->ss_extra,
               s2[n], p1[n], sp1[n], rp1[n]);
        if (a->check_ref)
            printf(" ref_vs_half_step %.2f ref_vs_double_rays %.2f", cs[n], cr[n]);
        printf(" swoff_ref %.2f gapoff %.2f\n", sf[n], gapo[n]);
        if (n == 0 || gap[n] < minimum(gap, n, NULL)) {
            save_png(ctx, a, "gap_sw", si);
            save_png(ctx, a, "gap_rc", ri);
            save_png(ctx, a, "gap_ref", fi);
        }
    }
    /* per bin of L / L0: views, the gap's median and worst, and the median
     * of what sampling at L costs the ray caster (rcs_ref - rc_ref): the
     * part of the gap that more samples along the ray could recover */
    printf("gap_by_spacing");
    double *g = malloc(sizeof(double) * nv), *h = malloc(sizeof(double) * nv);
    double *go = malloc(sizeof(double) * nv);
    for (int b = 0; b < NBINS; b++) {
        int m = 0;
        for (int n = 0; n < nv; n++)
            if (ratio[n] >= spacing_bins[b] && ratio[n] < spacing_bins[b + 1]) {
                h[m] = rs[n] - rb[n];
                go[m] = gapo[n];
                g[m++] = gap[n];
            }
        if (m)
            printf(" [%g,%g):%d:%.2f:%.2f:%.2f:%.2f:%.2f", spacing_bins[b],
                   fmin(spacing_bins[b + 1], 9), m, median(g, m), minimum(g, m, NULL),
                   median(h, m), median(go, m), minimum(go, m, NULL));
    }
    printf("\n");
    free(go);
    free(h);
    free(g);
    int wg, ws;
    double wgap = minimum(gap, nv, &wg), wsa = minimum(sa, nv, &ws);
    double waz[2], wel[2];
    fib_view(&v, wg, nv);
    waz[0] = v.azimuth, wel[0] = v.elevation;
    fib_view(&v, ws, nv);
    waz[1] = v.azimuth, wel[1] = v.elevation;
    double wrb = minimum(rb, nv, NULL), wsc = minimum(sc, nv, NULL), wrs = minimum(rs, nv, NULL);
    double ws2 = minimum(s2, nv, NULL), wp1 = minimum(p1, nv, NULL);
    double wsp1 = minimum(sp1, nv, NULL), wrp1 = minimum(rp1, nv, NULL);
    printf("summary views %d sw_ref %.2f %.2f rc_ref %.2f %.2f sw_rc %.2f %.2f "
           "gap %.2f %.2f gap_view %.1f %.1f sw_ref_view %.1f %.1f ms %.1f %.1f %.1f "
           "rcs_ref %.2f %.2f sw%d_ref %.2f %.2f ref1_ref %.2f %.2f sw_ref1 %.2f %.2f "
           "rc_ref1 %.2f %.2f swoff_ref %.2f %.2f gapoff %.2f %.2f ms_off %.1f "
           "slice_bytes %zu\n", nv, median(sa, nv), wsa, median(rb, nv),
           wrb, median(sc, nv), wsc, median(gap, nv), wgap, waz[0], wel[0], waz[1], wel[1],
           t[0] / nv, t[1] / nv, t[2] / nv, median(rs, nv), wrs, a->ss_extra, median(s2, nv),
           ws2, median(p1, nv), wp1, median(sp1, nv), wsp1, median(rp1, nv), wrp1,
           median(sf, nv), minimum(sf, nv, NULL), median(gapo, nv), minimum(gapo, nv, NULL),
           t[3] / nv, vw_shearwarp_slice_bytes(sw));
    if (a->check_ref) {
        double wcs = minimum(cs, nv, NULL), wcr = minimum(cr, nv, NULL);
        printf("converged views %d half_step %.2f %.2f double_rays %.2f %.2f\n", nv,
               median(cs, nv), wcs, median(cr, nv), wcr);
    }
    for (int k = 0; k < 13; k++)
        free(val[k]);
    vw_image_free(pi);
    free(ratio);
    vw_image_free(si);
    vw_image_free(ri);
    vw_image_free(fi);
    vw_image_free(ci);
}

/* The azimuth in [0, 90) where the principal axis changes during a
 * rotation about the up axis (45 degrees for cubic voxels), to 1/8 degree. */
static double find_switch(vw_ctx *ctx, vw_view v, const vw_classified *cv)
{
    int prev = -1;
    for (double az = 0; az < 90; az += 0.125) {
        v.azimuth = az;
        int axis = factor(ctx, &v, cv).axis;
        if (prev >= 0 && axis != prev)
            return az;
        prev = axis;
    }
    return 45;
}

/* Eleven frames 1 degree apart about the principal-axis switch (40..50
 * degrees of azimuth for cubic voxels): the RMSE between consecutive
 * frames, for shear-warp and for the ray caster. */
static void run_rotate(vw_ctx *ctx, const args *a, const vw_classified *cv, vw_shearwarp *sw)
{
    vw_view v;
    base_view(a, &v);
    vw_render_opts o;
    base_opts(a, &o);
    vw_image *img[2][2];
    for (int r = 0; r < 2; r++)
        for (int b = 0; b < 2; b++)
            img[r][b] = new_image(ctx, &v, cv->color);
    double d[2][10], e[11];
    double az0 = floor(find_switch(ctx, v, cv)) - 5 + a->az_offset;
    for (int n = 0; n <= 10; n++) {
        v.azimuth = az0 + n;
        o.step = sw_step(ctx, a, &v, cv);
        vw_image *s = img[0][n & 1], *r = img[1][n & 1];
        if (vw_shearwarp_render(sw, s, &v, &o) != VW_OK || vw_raycast(ctx, r, cv, &v, &o) != VW_OK)
            die("rendering", ctx);
        /* shear-warp's error against the ray caster: a step in it at the
         * switch is what a jump in the frame differences is made of */
        vw_image_diff de;
        if (vw_image_compare(ctx, &de, s, r, 0) != VW_OK)
            die("compare", ctx);
        e[n] = de.rmse;
        if (n > 0)
            for (int k = 0; k < 2; k++) {
                vw_image_diff df;
                if (vw_image_compare(ctx, &df, img[k][n & 1], img[k][(n - 1) & 1], 0) != VW_OK)
                    die("compare", ctx);
                d[k][n - 1] = df.rmse;
            }
    }
    for (int k = 0; k < 2; k++) {
        double mx = 0, at = 0;
        for (int n = 0; n < 10; n++)
            if (d[k][n] > mx) {
                mx = d[k][n];
                at = az0 + n + 1;
            }
        double med = median(d[k], 10);
        printf("rotate %s axis_switch_at %.3f max_rmse %.3f at %.0f median_rmse %.3f ratio %.2f\n",
               k ? "raycast" : "shearwarp", find_switch(ctx, v, cv), mx, at, med,
               med > 0 ? mx / med : 0);
    }
    printf("switch_error_rmse az0 %.2f:", az0);
    for (int n = 0; n <= 10; n++)
        printf(" %.2f", e[n]);
    printf("\n");
    for (int r = 0; r < 2; r++)
        for (int b = 0; b < 2; b++)
            vw_image_free(img[r][b]);
}

/* `views` frames of a rotation about the up axis, after one untimed
 * frame; prints each frame's time and the median. */
static void run_time(vw_ctx *ctx, const args *a, const vw_classified *cv, vw_shearwarp *sw,
                     const vw_rle *rle)
{
    vw_view v;
    base_view(a, &v);
    vw_render_opts o;
    base_opts(a, &o);
    vw_image *img = new_image(ctx, &v, cv->color);
    double *ms = malloc(sizeof(double) * a->views), *cpu = malloc(sizeof(double) * a->views);
    if (vw_shearwarp_render(sw, img, &v, &o) != VW_OK)
        die("shear-warp", ctx);
    for (int n = 0; n < a->views; n++) {
        v.azimuth = 360.0 * n / a->views;
        double t0 = now_ms(), c0 = cpu_ms();
        if (vw_shearwarp_render(sw, img, &v, &o) != VW_OK)
            die("shear-warp", ctx);
        ms[n] = now_ms() - t0;
        cpu[n] = cpu_ms() - c0;
        if (n == 0)
            save_png(ctx, a, "view0", img);
    }
    double mean = 0, mean_cpu = 0;
    for (int n = 0; n < a->views; n++) {
        mean += ms[n] / a->views;
        mean_cpu += cpu[n] / a->views;
    }
    printf("time size %d threads %d views %d median_ms %.3f median_cpu_ms %.3f mean_ms %.3f "
           "mean_cpu_ms %.3f slice_bytes %zu\n", a->size, a->threads, a->views,
           median(ms, a->views), median(cpu, a->views), mean, mean_cpu,
           vw_shearwarp_slice_bytes(sw));
    /* the intermediate slices' build: the first oblique view of each
     * principal axis on a fresh renderer, less the same views again; of
     * a fresh encoding, since the renderers of one share its denser
     * encodings (the renderer timed above has built some) */
    vw_rle *own;
    vw_shearwarp *fresh;
    if (vw_rle_build(ctx, &own, cv, a->min_op) != VW_OK)
        die("encoding", ctx);
    if (vw_shearwarp_new(ctx, &fresh, own) != VW_OK ||
        vw_shearwarp_set_supersample(fresh, a->ss) != VW_OK ||
        vw_shearwarp_set_slices(fresh, a->slices) != VW_OK)
        die("renderer", ctx);
    double first = 0, again = 0;
    for (int pass = 0; pass < 2; pass++)
        for (int c = 0; c < 3; c++) {
            vw_view w = v;
            w.up_axis = (c + 1) % 3; /* looking along about c */
            w.up_sign = 1;
            w.azimuth = 30;
            w.elevation = 35;
            double c0 = cpu_ms();
            if (vw_shearwarp_render(fresh, img, &w, &o) != VW_OK)
                die("shear-warp", ctx);
            *(pass ? &again : &first) += cpu_ms() - c0;
        }
    printf("slices_build cpu_ms %.1f slice_bytes %zu rle_bytes %zu\n", first - again,
           vw_shearwarp_slice_bytes(fresh),
           vw_rle_bytes(rle, 0) + vw_rle_bytes(rle, 1) + vw_rle_bytes(rle, 2));
    vw_shearwarp_free(fresh);
    vw_rle_free(own);
    free(ms);
    free(cpu);
    vw_image_free(img);
}

static void usage(void)
{
    fprintf(stderr,
            "usage: swcheck validate|reference|rotate|time [options] VOLUME\n"
            "  --ramp V:A,...  --gradient-ramp G:A,...  (8-bit value units; 0:0,24:1 / "
            "0:0,5:0,20:1)\n"
            "  --window LO,HI  --spacing X,Y,Z  --color gray|rgb  --size N (256)\n"
            "  --views N (64; time: 36)  --threads N (0 = all)  --elevation D (20)\n"
            "  --zoom Z (1)  --up 0|1|2 (2)  --early A (0.95)  --min-opacity A (0.05)\n"
            "  --bicubic  --supersample N (0 = automatic, 1 = off)\n"
            "  --slices N (intermediate slices: 0 = automatic, 1 = off (default), N forced)\n"
            "  --fine-ref N (validate: both renderers against a ray caster at step / N)\n"
            "  --az-offset D (rotate: start D degrees later, e.g. 0.5 to miss 45)\n"
            "  --ref-step S (reference: 0.25)  --ref-rays N (reference: 4, N x N per pixel)\n"
            "  --check-ref (reference: also the reference at half the step, twice the rays)\n"
            "  --also-supersample N (reference: also shear-warp at N x N forced; 2)\n"
            "  reference defaults: --early 1 --min-opacity 0, black background\n"
            "  --lighting baked|camera (camera: per-view shading, three-point lights)\n"
            "  --save PREFIX (PNG of the worst view / view 0 / the largest gap)\n");
    exit(2);
}

int main(int argc, char **argv)
{
    args a;
    memset(&a, 0, sizeof a);
    a.slices = 1; /* the library's default: off */
    a.color = 3;
    a.size = 256;
    a.views = -1;
    a.elevation = 20;
    a.zoom = 1;
    a.up = 2;
    a.up_sign = 1;
    a.early = 0.95;
    a.min_op = 0.05;
    a.bg = 0.1;
    a.ref_step = 0.25;
    a.ref_rays = 4;
    a.ss_extra = 2;
    parse_ramp(&a.vr, "0:0,24:1");
    parse_ramp(&a.gr, "0:0,5:0,20:1");
    if (argc < 3)
        usage();
    a.mode = argv[1];
    if (!strcmp(a.mode, "reference")) {
        /* the renderers' own defaults (and voxwarp's): exact thresholds,
         * a black background */
        a.early = 1;
        a.min_op = 0;
        a.bg = 0;
    }
    for (int i = 2; i < argc; i++) {
        const char *o = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(o, "--bicubic") == 0) {
            a.bicubic = 1;
            continue;
        }
        if (strcmp(o, "--check-ref") == 0) {
            a.check_ref = 1;
            continue;
        }
        if (strncmp(o, "--", 2) != 0) {
            a.input = o;
            continue;
        }
        if (!val)
            usage();
        i++;
        if (!strcmp(o, "--ramp"))
            parse_ramp(&a.vr, val);
        else if (!strcmp(o, "--gradient-ramp"))
            parse_ramp(&a.gr, val);
        else if (!strcmp(o, "--window"))
            a.window_set = sscanf(val, "%lf,%lf", &a.window[0], &a.window[1]) == 2;
        else if (!strcmp(o, "--spacing"))
            a.spacing_set = sscanf(val, "%lf,%lf,%lf", &a.spacing[0], &a.spacing[1],
                                   &a.spacing[2]) == 3;
        else if (!strcmp(o, "--color"))
            a.color = strcmp(val, "gray") == 0 ? 1 : 3;
        else if (!strcmp(o, "--size"))
            a.size = atoi(val);
        else if (!strcmp(o, "--views"))
            a.views = atoi(val);
        else if (!strcmp(o, "--threads"))
            a.threads = atoi(val);
        else if (!strcmp(o, "--elevation"))
            a.elevation = atof(val);
        else if (!strcmp(o, "--zoom"))
            a.zoom = atof(val);
        else if (!strcmp(o, "--up"))
            a.up = atoi(val);
        else if (!strcmp(o, "--early"))
            a.early = atof(val);
        else if (!strcmp(o, "--min-opacity"))
            a.min_op = atof(val);
        else if (!strcmp(o, "--supersample"))
            a.ss = atoi(val);
        else if (!strcmp(o, "--slices"))
            a.slices = atoi(val);
        else if (!strcmp(o, "--az-offset"))
            a.az_offset = atof(val);
        else if (!strcmp(o, "--fine-ref"))
            a.refdiv = atoi(val);
        else if (!strcmp(o, "--ref-step"))
            a.ref_step = atof(val);
        else if (!strcmp(o, "--ref-rays"))
            a.ref_rays = atoi(val);
        else if (!strcmp(o, "--also-supersample"))
            a.ss_extra = atoi(val);
        else if (!strcmp(o, "--lighting"))
            a.camera = !strcmp(val, "camera");
        else if (!strcmp(o, "--save"))
            a.save = val;
        else
            usage();
    }
    if (!a.input || a.size < 1)
        usage();
    if (a.views < 1)
        a.views = strcmp(a.mode, "time") == 0 ? 36 : 64;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    size_t nz;
    double t0 = now_ms();
    vw_classified *cv = vw_cache_probe(a.input) ? load_cache(ctx, &a) : classify(ctx, &a, &nz);
    double t1 = now_ms();
    vw_rle *rle;
    if (vw_rle_build(ctx, &rle, cv, a.min_op) != VW_OK)
        die("encoding", ctx);
    double t2 = now_ms();
    vw_shearwarp *sw;
    if (vw_shearwarp_new(ctx, &sw, rle) != VW_OK)
        die("renderer", ctx);
    if (a.bicubic && vw_shearwarp_set_filter(sw, VW_WARP_BICUBIC) != VW_OK)
        die("filter", ctx);
    if (vw_shearwarp_set_supersample(sw, a.ss) != VW_OK)
        die("supersample", ctx);
    if (vw_shearwarp_set_slices(sw, a.slices) != VW_OK)
        die("slices", ctx);
    vw_shearwarp *sw2 = NULL, *sw3 = NULL;
    if (!strcmp(a.mode, "reference") &&
        (vw_shearwarp_new(ctx, &sw2, rle) != VW_OK ||
         vw_shearwarp_set_supersample(sw2, a.ss_extra) != VW_OK ||
         vw_shearwarp_new(ctx, &sw3, rle) != VW_OK ||
         vw_shearwarp_set_slices(sw3, 1) != VW_OK))
        die("renderer", ctx);
    size_t bytes = 0;
    for (int ax = 0; ax < 3; ax++)
        bytes += vw_rle_bytes(rle, ax);
    printf("volume %s dim %zux%zux%zu spacing %g,%g,%g color %d nontransparent %zu "
           "rle_bytes_per_voxel_per_axis %.2f classify_ms %.0f rle_ms %.0f\n",
           a.input, cv->dim[0], cv->dim[1], cv->dim[2], cv->spacing[0], cv->spacing[1],
           cv->spacing[2], cv->color, vw_rle_voxels(rle),
           vw_rle_voxels(rle) ? bytes / 3.0 / vw_rle_voxels(rle) : 0.0, t1 - t0, t2 - t1);
    if (!strcmp(a.mode, "validate"))
        run_validate(ctx, &a, cv, sw);
    else if (!strcmp(a.mode, "reference"))
        run_reference(ctx, &a, cv, sw, sw2, sw3);
    else if (!strcmp(a.mode, "rotate"))
        run_rotate(ctx, &a, cv, sw);
    else if (!strcmp(a.mode, "time"))
        run_time(ctx, &a, cv, sw, rle);
    else
        usage();
    vw_shearwarp_free(sw);
    vw_shearwarp_free(sw2);
    vw_shearwarp_free(sw3);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
    return 0;
}
