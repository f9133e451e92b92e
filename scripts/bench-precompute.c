/* bench-precompute.c - times the precompute (not a test):
 *   prep      vw_prep (window; statistics and percentiles included)
 *   shade     vw_shaded_new (gradients + eq. 2 shading + quantization)
 *   classify  vw_shaded_classify into a new classified volume (table + map)
 *   reclass   vw_shaded_classify in place with another transfer function
 *   full      vw_classify_volume: what the tool does (window, gradient,
 *             shading and table in one streaming pass, incl. statistics
 *             and, for an automatic gradient_max, the gradient pre-pass)
 * Prints the median of --reps runs of each (seconds), wall and process CPU.
 * --gradient-max G: a fixed gradient_max (no pre-pass), as the side-by-side
 * benchmark's driver uses.
 *
 * Also, with --premult, the measurement behind storing straight color:
 * the error of 8-bit premultiplied storage against 8-bit straight storage
 * for every visible voxel of the classified volume.
 *
 *   cc -O2 -Iinclude scripts/bench-precompute.c build/libvoxwarp.a -lpng -lz -lm -pthread
 *   ./a.out [--reps N] [--threads N] [--rgb] [--preset NAME] [--premult]
 *           [--gradient-max G] FILE | phantom:KIND:N ...
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "voxwarp.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of the whole process (all threads): on a shared, loaded
 * machine this is closer to the work done than the wall clock. */
static double cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static void die(vw_ctx *ctx, const char *what)
{
    fprintf(stderr, "bench-precompute: %s: %s\n", what, vw_ctx_error(ctx));
    exit(1);
}

/* Premultiplied 8-bit storage keeps round(c a); straight keeps round(c)
 * and the renderer forms c a in floating point.  Errors are in units of
 * one 8-bit level of the premultiplied (displayed) color; the relative
 * error of the recovered color c = stored / a shows what a renderer's
 * opacity correction (which rescales c a) amplifies. */
static void premult_error(const vw_classified *cv)
{
    size_t n = cv->dim[0] * cv->dim[1] * cv->dim[2], vis = 0, faint = 0;
    int nc = cv->color + 1;
    double e_pre = 0, e_str = 0, r_pre = 0, r_str = 0, r_pre_faint = 0, r_str_faint = 0;
    for (size_t v = 0; v < n; v++) {
        const uint8_t *p = cv->data + v * (size_t)nc;
        double a = p[cv->color] / 255.0;
        if (p[cv->color] == 0)
            continue;
        /* the "true" color is the stored straight byte plus the rounding the
         * classifier did: use the mid value of its interval as exact color */
        for (int c = 0; c < cv->color; c++) {
            double col = p[c] / 255.0;              /* straight, exact here */
            double pre = round(col * a * 255.0);     /* premultiplied byte */
            double back = pre / 255.0 / a;           /* recovered color */
            e_pre += fabs(pre - col * a * 255.0);
            e_str += 0; /* straight: color byte exact, c a formed in float */
            r_pre += fabs(back - col);
            r_str += 0.5 / 255.0;                    /* straight rounding bound */
            if (a < 0.1) {
                r_pre_faint += fabs(back - col);
                r_str_faint += 0.5 / 255.0;
            }
        }
        vis++;
        faint += a < 0.1;
    }
    double k = (double)cv->color;
    printf("premult: %zu visible voxels, %zu with alpha < 0.1\n", vis, faint);
    printf("premult: mean |premultiplied byte - exact c*a*255| = %.3f levels\n",
           e_pre / (k * (double)(vis ? vis : 1)));
    printf("premult: mean color error after un-premultiplying: premultiplied %.4f, "
           "straight <= %.4f (all visible)\n", r_pre / (k * (double)(vis ? vis : 1)),
           r_str / (k * (double)(vis ? vis : 1)));
    printf("premult: same for alpha < 0.1: premultiplied %.4f, straight <= %.4f\n",
           r_pre_faint / (k * (double)(faint ? faint : 1)),
           r_str_faint / (k * (double)(faint ? faint : 1)));
    (void)e_str;

    /* The image: the same ray-cast view of the volume as stored (straight)
     * and as it would be after a round trip through 8-bit premultiplied
     * storage (color = round(255 c a) / (255 a)). */
    vw_classified *pm = NULL;
    if (vw_classified_new(cv->ctx, &pm, cv->dim, cv->spacing, cv->color))
        return;
    memcpy(pm->data, cv->data, n * (size_t)nc);
    for (size_t v = 0; v < n; v++) {
        uint8_t *p = pm->data + v * (size_t)nc;
        double a = p[cv->color] / 255.0;
        for (int c = 0; c < cv->color && p[cv->color]; c++) {
            double back = round(p[c] * a) / a;
            p[c] = (uint8_t)(back > 255 ? 255 : round(back));
        }
    }
    vw_view view;
    vw_view_init(&view);
    vw_image *i1 = NULL, *i2 = NULL;
    vw_image_diff d;
    if (!vw_image_new(cv->ctx, &i1, 256, 256, cv->color, 8) &&
        !vw_image_new(cv->ctx, &i2, 256, 256, cv->color, 8) &&
        !vw_raycast(cv->ctx, i1, cv, &view, NULL) && !vw_raycast(cv->ctx, i2, pm, &view, NULL) &&
        !vw_image_compare(cv->ctx, &d, i1, i2, 1))
        printf("premult: ray-cast 256x256 image, straight vs premultiplied storage: RMSE %.3f, "
               "max %.0f levels, %zu pixels differ by > 1 level, PSNR %.1f dB\n", d.rmse,
               d.max_abs, d.differing, d.psnr);
    vw_image_free(i1);
    vw_image_free(i2);
    vw_classified_free(pm);
}

int main(int argc, char **argv)
{
    int reps = 5, threads = 0, color = 1, premult = 0;
    double gmax = 0;
    const char *preset = NULL;
    int first = 1;
    for (; first < argc && strncmp(argv[first], "--", 2) == 0; first++) {
        if (strcmp(argv[first], "--reps") == 0 && first + 1 < argc)
            reps = atoi(argv[++first]);
        else if (strcmp(argv[first], "--threads") == 0 && first + 1 < argc)
            threads = atoi(argv[++first]);
        else if (strcmp(argv[first], "--preset") == 0 && first + 1 < argc)
            preset = argv[++first];
        else if (strcmp(argv[first], "--rgb") == 0)
            color = 3;
        else if (strcmp(argv[first], "--gradient-max") == 0 && first + 1 < argc)
            gmax = atof(argv[++first]);
        else if (strcmp(argv[first], "--premult") == 0)
            premult = 1;
        else {
            fprintf(stderr, "bench-precompute: unknown option %s\n", argv[first]);
            return 2;
        }
    }
    if (reps < 1 || reps > 100 || first >= argc) {
        fprintf(stderr, "usage: bench-precompute [--reps N] [--threads N] [--rgb] "
                        "[--preset NAME] [--premult] [--gradient-max G] FILE|phantom:KIND:N ...\n");
        return 2;
    }
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, threads);
    for (int f = first; f < argc; f++) {
        vw_volume *vol = NULL;
        char kind[32];
        unsigned n;
        if (sscanf(argv[f], "phantom:%31[a-z]:%u", kind, &n) == 2) {
            if (vw_phantom(ctx, &vol, kind, n))
                die(ctx, argv[f]);
        } else if (vw_volume_read(ctx, &vol, argv[f], NULL)) {
            die(ctx, argv[f]);
        }
        vw_params p;
        vw_params_init(&p);
        if (preset && vw_preset_apply(ctx, &p, preset))
            die(ctx, preset);
        if (color == 3)
            p.color = 3;
        if (gmax > 0)
            p.transfer.gradient_max = gmax;
        /* the second transfer function of a "user changed the ramp" step */
        vw_transfer t2 = p.transfer;
        t2.nopacity = 2;
        t2.opacity_unit = VW_UNIT_WINDOW;
        t2.opacity_x[0] = 0.3;
        t2.opacity_a[0] = 0;
        t2.opacity_x[1] = 0.7;
        t2.opacity_a[1] = 1;
        double tp[100], ts[100], tc[100], tr[100], tot[100], ctot[100], cr[100], tf[100], cf[100];
        vw_classified *keep = NULL;
        for (int r = 0; r < reps; r++) {
            vw_volume *f1;
            vw_prep_info info;
            vw_shaded *sh;
            vw_classified *cv = NULL;
            double c1, c3, c4, t0 = now();
            if (vw_prep(ctx, &f1, &info, vol, &p.prep))
                die(ctx, "vw_prep");
            double t1 = now();
            c1 = cpu();
            if (vw_shaded_new(ctx, &sh, f1, &info, &p.shading, p.color))
                die(ctx, "vw_shaded_new");
            double t2s = now();
            if (vw_shaded_classify(ctx, &cv, sh, &p.transfer, 0))
                die(ctx, "vw_shaded_classify");
            double t3 = now();
            c3 = cpu();
            if (vw_shaded_classify(ctx, &cv, sh, &t2, 0))
                die(ctx, "reclassify");
            double t4 = now();
            c4 = cpu();
            ctot[r] = c3 - c1;
            cr[r] = c4 - c3;
            tp[r] = t1 - t0;
            ts[r] = t2s - t1;
            tc[r] = t3 - t2s;
            tr[r] = t4 - t3;
            tot[r] = t3 - t1;
            vw_shaded_free(sh);
            vw_volume_free(f1);
            if (premult && r == 0) {
                vw_classified *c0 = NULL;
                vw_classify_volume(ctx, &c0, vol, &p);
                keep = c0;
            }
            vw_classified_free(cv);
            vw_classified *full = NULL;
            double t5 = now(), c5 = cpu();
            if (vw_classify_volume(ctx, &full, vol, &p))
                die(ctx, "vw_classify_volume");
            tf[r] = now() - t5;
            cf[r] = cpu() - c5;
            vw_classified_free(full);
        }
        printf("%s: %zux%zux%zu %s, %d threads, median of %d: prep %.4f s, gradient+shade "
               "%.4f s, classify %.4f s, gradient+shade+classify %.4f s, reclassify %.4f s\n",
               argv[f], vol->dim[0], vol->dim[1], vol->dim[2], p.color == 3 ? "rgb" : "gray",
               vw_ctx_threads(ctx), reps, median(tp, reps), median(ts, reps),
               median(tc, reps), median(tot, reps), median(tr, reps));
        printf("  cpu time (all threads): gradient+shade+classify %.4f s, reclassify %.4f s\n",
               median(ctot, reps), median(cr, reps));
        printf("  full precompute (vw_classify_volume): wall %.4f s, cpu %.4f s\n",
               median(tf, reps), median(cf, reps));
        if (keep) {
            premult_error(keep);
            vw_classified_free(keep);
        }
        vw_volume_free(vol);
    }
    vw_ctx_free(ctx);
    return 0;
}
