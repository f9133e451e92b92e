/* modes_driver.c - the projection modes' measurements (scripts/bench-modes.sh):
 *
 *   modes_driver time VOLUME SIZE VIEWS [WINDOW_LO,HI]
 *       per view, interleaved: shear-warp MIP and ray-caster MIP frame time
 *       (1 thread, wall ms), one line "frame VIEW sw_ms rc_ms psnr_db"
 *       each, after "encode_ms" (the projector's three encodings)
 *   modes_driver psnr VOLUME SIZE VIEWS
 *       per mode, shear-warp against the ray caster: worst and median
 *       PSNR over the views (value planes, covered pixels, peak 1)
 *   modes_driver banding VOLUME SIZE VIEWS LO%,HI%
 *       the encoding's precision, through a narrow window (percentiles of
 *       the prepared values): the ray caster's MIP and average of the
 *       values quantized to 8 bits (the projector's codes) against its
 *       MIP and average of the float values
 *   modes_driver dump VOLUME OUT.raw
 *       the prepared values as 8-bit raw (x fastest), for VTK's MIP
 *
 * Views: azimuth 360 k / VIEWS, elevation 20 (the benchmark's). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "voxwarp.h"

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static void die(vw_ctx *ctx, const char *what)
{
    fprintf(stderr, "modes_driver: %s: %s\n", what, ctx ? vw_ctx_error(ctx) : "");
    exit(1);
}

static vw_volume *prepared(vw_ctx *ctx, const char *path, const char *window)
{
    vw_volume *raw = NULL, *f = NULL;
    if (vw_volume_read(ctx, &raw, path, NULL))
        die(ctx, path);
    vw_prep_opts po;
    vw_prep_opts_init(&po);
    if (window) {
        double lo, hi;
        int pct = strchr(window, '%') != NULL;
        if (sscanf(window, pct ? "%lf%%,%lf%%" : "%lf,%lf", &lo, &hi) != 2)
            die(NULL, "window LO,HI or LO%,HI%");
        po.window_mode = pct ? VW_WINDOW_PERCENTILE : VW_WINDOW_VALUE;
        po.window[0] = lo;
        po.window[1] = hi;
    }
    if (vw_prep(ctx, &f, NULL, raw, &po))
        die(ctx, "prep");
    vw_volume_free(raw);
    return f;
}

static vw_view view_k(int size, int k, int n)
{
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = size;
    v.azimuth = 360.0 * k / n;
    v.elevation = 20;
    return v;
}

static double psnr(const float *a, const float *ca, const float *b, const float *cb, size_t n)
{
    double s = 0;
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (ca[i] == 1 && cb[i] == 1) {
            double d = (double)a[i] - b[i];
            s += d * d;
            m++;
        }
    return s > 0 && m ? 20 * log10(1 / sqrt(s / (double)m)) : INFINITY;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: modes_driver time|psnr|banding|dump VOLUME ...\n");
        return 2;
    }
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, 1);
    const char *cmd = argv[1];
    if (!strcmp(cmd, "dump")) {
        vw_volume *f = prepared(ctx, argv[2], NULL);
        size_t n = f->dim[0] * f->dim[1] * f->dim[2];
        FILE *fp = fopen(argv[3], "wb");
        if (!fp)
            die(NULL, argv[3]);
        for (size_t i = 0; i < n; i++)
            fputc((int)lrint(255 * ((float *)f->data)[i]), fp);
        fclose(fp);
        printf("dims %zu %zu %zu spacing %g %g %g\n", f->dim[0], f->dim[1], f->dim[2],
               f->spacing[0], f->spacing[1], f->spacing[2]);
        vw_volume_free(f);
        vw_ctx_free(ctx);
        return 0;
    }
    int size = argc > 3 ? atoi(argv[3]) : 256, views = argc > 4 ? atoi(argv[4]) : 12;
    vw_volume *f = prepared(ctx, argv[2], !strcmp(cmd, "banding") ? NULL
                                          : argc > 5 ? argv[5] : NULL);
    size_t np = (size_t)size * size;
    float *a = malloc(np * 4), *ca = malloc(np * 4), *b = malloc(np * 4), *cb = malloc(np * 4);
    if (!strcmp(cmd, "time")) {
        vw_projector *p = NULL;
        double t0 = now_ms();
        if (vw_projector_new(ctx, &p, f, VW_PROJECT_MIP))
            die(ctx, "projector");
        printf("encode_ms %.3f\n", now_ms() - t0);
        for (int k = 0; k < views; k++) {
            vw_view v = view_k(size, k, views);
            double t1 = now_ms();
            if (vw_projector_render(p, a, ca, &v, 1))
                die(ctx, "shear-warp");
            double t2 = now_ms();
            if (vw_project_raycast(ctx, b, cb, f, VW_PROJECT_MIP, &v, 1, 1, 1))
                die(ctx, "ray caster");
            double t3 = now_ms();
            printf("frame %d %.3f %.3f %.2f\n", k, t2 - t1, t3 - t2, psnr(a, ca, b, cb, np));
        }
        vw_projector_free(p);
    } else if (!strcmp(cmd, "psnr")) {
        const vw_project_mode modes[3] = { VW_PROJECT_MIP, VW_PROJECT_MINIP,
                                           VW_PROJECT_AVERAGE };
        for (int m = 0; m < 3; m++) {
            vw_projector *p = NULL;
            if (vw_projector_new(ctx, &p, f, modes[m]))
                die(ctx, "projector");
            double *q = calloc((size_t)views, sizeof *q);
            for (int k = 0; k < views; k++) {
                vw_view v = view_k(size, k, views);
                if (vw_projector_render(p, a, ca, &v, 0) ||
                    vw_project_raycast(ctx, b, cb, f, modes[m], &v, 1, 1, 0))
                    die(ctx, "render");
                q[k] = psnr(a, ca, b, cb, np);
            }
            qsort(q, (size_t)views, sizeof *q, cmp);
            printf("psnr %s worst %.2f median %.2f\n", vw_project_mode_name(modes[m]), q[0],
                   q[views / 2]);
            free(q);
            vw_projector_free(p);
        }
    } else if (!strcmp(cmd, "banding")) {
        /* the narrow window is applied to the prepared values: a window of
         * percentiles of f1 itself, so the 8-bit step is what a user with
         * that window would see */
        double lo = 0, hi = 1;
        if (argc > 5 && sscanf(argv[5], "%lf%%,%lf%%", &lo, &hi) == 2) {
            double pc[2] = { lo, hi }, out[2];
            if (vw_volume_percentiles(ctx, f, pc, 2, out))
                die(ctx, "percentiles");
            lo = out[0];
            hi = out[1] > out[0] ? out[1] : out[0] + 1e-6;
        }
        size_t n = f->dim[0] * f->dim[1] * f->dim[2];
        float *d = f->data;
        for (size_t i = 0; i < n; i++) {
            double w = (d[i] - lo) / (hi - lo);
            d[i] = (float)(w < 0 ? 0 : w > 1 ? 1 : w);
        }
        vw_volume *q8 = NULL;
        if (vw_volume_new(ctx, &q8, f->dim, VW_F32))
            die(ctx, "volume");
        memcpy(q8->spacing, f->spacing, sizeof q8->spacing);
        for (size_t i = 0; i < n; i++)
            ((float *)q8->data)[i] = (float)(lrint(255 * d[i]) / 255.0);
        /* the ray caster interpolates floats: ray(8-bit values) against
         * ray(float values) is the quantization alone; shear-warp (8-bit
         * codes) against ray(float) puts it beside the renderers' own
         * difference */
        const vw_project_mode modes[2] = { VW_PROJECT_MIP, VW_PROJECT_AVERAGE };
        float *c = malloc(np * 4), *cc = malloc(np * 4);
        for (int m = 0; m < 2; m++) {
            vw_projector *p = NULL;
            if (vw_projector_new(ctx, &p, f, modes[m]))
                die(ctx, "projector");
            double sq = 0, ssw = 0;
            for (int k = 0; k < views; k++) {
                vw_view v = view_k(size, k, views);
                if (vw_project_raycast(ctx, b, cb, f, modes[m], &v, 1, 1, 0) ||
                    vw_project_raycast(ctx, c, cc, q8, modes[m], &v, 1, 1, 0) ||
                    vw_projector_render(p, a, ca, &v, 0))
                    die(ctx, "render");
                sq += psnr(c, cc, b, cb, np);
                ssw += psnr(a, ca, b, cb, np);
            }
            printf("banding %s window %g..%g of f1, mean PSNR against the float ray caster: "
                   "ray caster on 8-bit values %.2f dB, shear-warp %.2f dB\n",
                   vw_project_mode_name(modes[m]), lo, hi, sq / views, ssw / views);
            vw_projector_free(p);
        }
        free(c);
        free(cc);
        vw_volume_free(q8);
    } else {
        die(NULL, "unknown command");
    }
    free(a);
    free(ca);
    free(b);
    free(cb);
    vw_volume_free(f);
    vw_ctx_free(ctx);
    return 0;
}
