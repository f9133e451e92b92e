/* bench_common.c - command line, input, views, timing and image output
 * shared by the benchmark drivers (see bench_common.h). */
#define _POSIX_C_SOURCE 200809L
#include "bench_common.h"

#include <errno.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

static const char *usage_text =
    "options (all programs):\n"
    "  --input FILE          raw 8-bit volume, x fastest (required)\n"
    "  --offset N            header bytes to skip (0)\n"
    "  --dim X,Y,Z           dimensions (required)\n"
    "  --spacing A,B,C       voxel spacing (1,1,1)\n"
    "  --ramp V:A,...        opacity ramp on the value, V in 0..255\n"
    "  --gradient-ramp G:A,... opacity ramp on |grad f| (value units per voxel)\n"
    "  --color gray|rgb      (gray)\n"
    "  --material R,G,B      material color (1,1,1)\n"
    "  --ka A --kd D --ks S --shininess N   Phong coefficients (0.2 0.6 0.3 10)\n"
    "  --light X,Y,Z         direction toward the light, eye axes of view 0 (0.3,0.3,1)\n"
    "  --early-termination A (0.95)   --min-opacity A (0.05)\n"
    "  --sizes 256,512       square image sizes (256)\n"
    "  --threads 1,2         render thread counts (voxwarp; 1)\n"
    "  --views N             views of the rotation (36)\n"
    "  --elevation DEG (20)  --up 0|1|2 (2)  --zoom Z (1)\n"
    "  --save-view N --save PREFIX   write PREFIX_SIZE.png and .raw of view N\n"
    "  --warmup N            untimed renders of view 0 per size (1)\n";

static void die_usage(const char *name, const char *msg, const char *arg)
{
    fprintf(stderr, "%s: %s%s%s\n%s", name, msg, arg ? ": " : "", arg ? arg : "", usage_text);
    exit(2);
}

static double num(const char *s, const char *name, const char *opt)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v))
        die_usage(name, "not a number", opt);
    return v;
}

/* "a,b,c" -> up to max doubles; returns the count. */
static int list(const char *s, double *out, int max, const char *name, const char *opt)
{
    int n = 0;
    char buf[512];
    if (strlen(s) >= sizeof buf)
        die_usage(name, "list too long", opt);
    strcpy(buf, s);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        if (n == max)
            die_usage(name, "too many values", opt);
        out[n++] = num(tok, name, opt);
    }
    if (n == 0)
        die_usage(name, "empty list", opt);
    return n;
}

static void ramp_parse(bench_ramp *r, const char *s, const char *name, const char *opt)
{
    char buf[512];
    if (strlen(s) >= sizeof buf)
        die_usage(name, "ramp too long", opt);
    strcpy(buf, s);
    r->n = 0;
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        char *colon = strchr(tok, ':');
        if (!colon || r->n == BENCH_MAX_RAMP)
            die_usage(name, "ramp points are X:A, at most 16", opt);
        *colon = '\0';
        r->x[r->n] = num(tok, name, opt);
        r->y[r->n] = num(colon + 1, name, opt);
        if ((r->n && r->x[r->n] <= r->x[r->n - 1]) || r->y[r->n] < 0 || r->y[r->n] > 1)
            die_usage(name, "ramp x must ascend and opacities lie in 0..1", opt);
        r->n++;
    }
    if (r->n == 0)
        die_usage(name, "empty ramp", opt);
}

static void ints(const char *s, int *out, int *n, int max, int lo, int hi, const char *name,
                 const char *opt)
{
    double v[8];
    *n = list(s, v, max < 8 ? max : 8, name, opt);
    for (int i = 0; i < *n; i++) {
        if (v[i] != floor(v[i]) || v[i] < lo || v[i] > hi)
            die_usage(name, "value out of range", opt);
        out[i] = (int)v[i];
    }
}

void bench_parse(bench_args *a, int argc, char **argv, const char *name)
{
    memset(a, 0, sizeof *a);
    for (int i = 0; i < 3; i++)
        a->spacing[i] = a->material[i] = 1.0;
    a->ka = 0.2, a->kd = 0.6, a->ks = 0.3, a->shininess = 10;
    a->light[0] = 0.3, a->light[1] = 0.3, a->light[2] = 1.0;
    a->early_termination = 0.95, a->min_opacity = 0.05;
    a->sizes[0] = 256, a->nsizes = 1;
    a->threads[0] = 1, a->nthreads = 1;
    a->views = 36, a->elevation = 20, a->up_axis = 2, a->zoom = 1;
    a->save_view = -1, a->warmup = 1;
    a->ramp.n = a->gramp.n = 0;
    int have_dim = 0;
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        if (!strcmp(o, "--help") || !strcmp(o, "-h")) {
            fputs(usage_text, stdout);
            exit(0);
        }
        if (i + 1 >= argc)
            die_usage(name, "missing value", o);
        const char *v = argv[++i];
        double t[3];
        if (!strcmp(o, "--input"))
            a->input = v;
        else if (!strcmp(o, "--offset"))
            a->offset = (long)num(v, name, o);
        else if (!strcmp(o, "--dim")) {
            if (list(v, t, 3, name, o) != 3)
                die_usage(name, "three dimensions", o);
            for (int k = 0; k < 3; k++) {
                if (t[k] < 3 || t[k] > 1024 || t[k] != floor(t[k]))
                    die_usage(name, "dimensions must be integers in 3..1024", o);
                a->dim[k] = (size_t)t[k];
            }
            have_dim = 1;
        } else if (!strcmp(o, "--spacing")) {
            if (list(v, a->spacing, 3, name, o) != 3 || a->spacing[0] <= 0 ||
                a->spacing[1] <= 0 || a->spacing[2] <= 0)
                die_usage(name, "three positive spacings", o);
        } else if (!strcmp(o, "--ramp"))
            ramp_parse(&a->ramp, v, name, o);
        else if (!strcmp(o, "--gradient-ramp"))
            ramp_parse(&a->gramp, v, name, o);
        else if (!strcmp(o, "--color")) {
            if (strcmp(v, "gray") && strcmp(v, "rgb"))
                die_usage(name, "gray or rgb", o);
            a->rgb = !strcmp(v, "rgb");
        } else if (!strcmp(o, "--material")) {
            if (list(v, a->material, 3, name, o) != 3)
                die_usage(name, "three components", o);
        } else if (!strcmp(o, "--ka"))
            a->ka = num(v, name, o);
        else if (!strcmp(o, "--kd"))
            a->kd = num(v, name, o);
        else if (!strcmp(o, "--ks"))
            a->ks = num(v, name, o);
        else if (!strcmp(o, "--shininess"))
            a->shininess = num(v, name, o);
        else if (!strcmp(o, "--light")) {
            if (list(v, a->light, 3, name, o) != 3)
                die_usage(name, "three components", o);
        } else if (!strcmp(o, "--early-termination"))
            a->early_termination = num(v, name, o);
        else if (!strcmp(o, "--min-opacity"))
            a->min_opacity = num(v, name, o);
        else if (!strcmp(o, "--sizes"))
            ints(v, a->sizes, &a->nsizes, BENCH_MAX_SIZES, 16, 4096, name, o);
        else if (!strcmp(o, "--threads"))
            ints(v, a->threads, &a->nthreads, BENCH_MAX_THREADS, 1, 64, name, o);
        else if (!strcmp(o, "--views")) {
            int n;
            ints(v, &a->views, &n, 1, 1, 3600, name, o);
        } else if (!strcmp(o, "--elevation"))
            a->elevation = num(v, name, o);
        else if (!strcmp(o, "--up")) {
            int n;
            ints(v, &a->up_axis, &n, 1, 0, 2, name, o);
        } else if (!strcmp(o, "--zoom"))
            a->zoom = num(v, name, o);
        else if (!strcmp(o, "--save-view")) {
            int n;
            ints(v, &a->save_view, &n, 1, 0, 3599, name, o);
        } else if (!strcmp(o, "--save"))
            a->save_prefix = v;
        else if (!strcmp(o, "--warmup")) {
            int n;
            ints(v, &a->warmup, &n, 1, 0, 100, name, o);
        } else
            die_usage(name, "unknown option", o);
    }
    if (!a->input || !have_dim || !a->ramp.n || !a->gramp.n)
        die_usage(name, "--input, --dim, --ramp and --gradient-ramp are required", NULL);
    if (a->save_view >= a->views || (a->save_view >= 0 && !a->save_prefix))
        die_usage(name, "--save-view needs --save and a view below --views", NULL);
}

uint8_t *bench_load(const bench_args *a, const char *name)
{
    size_t n = a->dim[0] * a->dim[1] * a->dim[2];
    uint8_t *buf = malloc(n);
    FILE *f = fopen(a->input, "rb");
    if (!buf || !f || fseek(f, a->offset, SEEK_SET) || fread(buf, 1, n, f) != n) {
        fprintf(stderr, "%s: reading %s: expected %zu voxels after %ld header bytes\n", name,
                a->input, n, a->offset);
        exit(1);
    }
    fclose(f);
    return buf;
}

double bench_ramp_eval(const bench_ramp *r, double x)
{
    if (x <= r->x[0])
        return r->y[0];
    for (int i = 1; i < r->n; i++)
        if (x <= r->x[i])
            return r->y[i - 1] +
                   (r->y[i] - r->y[i - 1]) * (x - r->x[i - 1]) / (r->x[i] - r->x[i - 1]);
    return r->y[r->n - 1];
}

double bench_azimuth(const bench_args *a, int v)
{
    return 360.0 * v / a->views;
}

static void mat3_mul(double out[3][3], const double x[3][3], const double y[3][3])
{
    double t[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            t[r][c] = x[r][0] * y[0][c] + x[r][1] * y[1][c] + x[r][2] * y[2][c];
    memcpy(out, t, sizeof t);
}

/* Written from the vw_view description in include/voxwarp.h; the voxwarp
 * driver checks it against vw_view_matrix() for every view it renders. */
void bench_view_rotation(double R[3][3], double azimuth, double elevation, int up_axis)
{
    int u = up_axis, r = (u + 1) % 3, f = (u + 2) % 3;
    double B[3][3] = { { 0 } };
    B[0][r] = 1;
    B[1][u] = 1;
    B[2][f] = -1;
    double az = -azimuth * M_PI / 180, el = elevation * M_PI / 180;
    double Ry[3][3] = { { cos(az), 0, sin(az) }, { 0, 1, 0 }, { -sin(az), 0, cos(az) } };
    double Rx[3][3] = { { 1, 0, 0 }, { 0, cos(el), -sin(el) }, { 0, sin(el), cos(el) } };
    mat3_mul(R, Ry, B);
    mat3_mul(R, Rx, R);
}

void bench_view_matrix(double M[3][4], double *scale, const bench_args *a, double azimuth,
                       int size)
{
    double R[3][3], r2 = 0;
    bench_view_rotation(R, azimuth, a->elevation, a->up_axis);
    for (int k = 0; k < 3; k++) {
        double e = (double)(a->dim[k] - 1) * a->spacing[k];
        r2 += e * e;
    }
    double sc = a->zoom * size / sqrt(r2); /* bounding sphere fills the image */
    const double flip[3] = { sc, -sc, sc };
    const double origin[3] = { 0.5 * size, 0.5 * size, 0 };
    for (int row = 0; row < 3; row++) {
        double t = origin[row];
        for (int c = 0; c < 3; c++) {
            M[row][c] = flip[row] * R[row][c] * a->spacing[c];
            t -= M[row][c] * 0.5 * (double)(a->dim[c] - 1);
        }
        M[row][3] = t;
    }
    if (scale)
        *scale = sc;
}

void bench_light_object(double L[3], const bench_args *a)
{
    double R[3][3];
    bench_view_rotation(R, bench_azimuth(a, 0), a->elevation, a->up_axis);
    double len = 0;
    for (int c = 0; c < 3; c++) {
        L[c] = R[0][c] * a->light[0] + R[1][c] * a->light[1] + R[2][c] * a->light[2];
        len += L[c] * L[c];
    }
    len = sqrt(len);
    for (int c = 0; c < 3; c++)
        L[c] /= len;
}

double bench_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double bench_cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

long bench_maxrss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

void bench_save(const bench_args *a, int size, const uint8_t *pixels, int channels,
                const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s_%d.raw", a->save_prefix, size);
    FILE *f = fopen(path, "wb");
    size_t n = (size_t)size * size * channels;
    if (!f || fwrite(pixels, 1, n, f) != n || fclose(f)) {
        fprintf(stderr, "%s: writing %s failed\n", name, path);
        exit(1);
    }
    snprintf(path, sizeof path, "%s_%d.png", a->save_prefix, size);
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    img.width = img.height = (png_uint_32)size;
    img.format = channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
    if (!png_image_write_to_file(&img, path, 0, pixels, size * channels, NULL)) {
        fprintf(stderr, "%s: writing %s: %s\n", name, path, img.message);
        exit(1);
    }
}
