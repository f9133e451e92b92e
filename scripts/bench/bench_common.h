/* bench_common.h - what the benchmark drivers (volpack_driver.c,
 * voxwarp_driver.c) share, so that both do exactly the same work: the
 * command line, the 8-bit input volume, the transfer function, the 36
 * views, timing, image output and the report format.
 *
 * The drivers are benchmark tools, not library code: on a bad argument or
 * a failed call they print one line on stderr and exit(1).
 *
 * Report format (stdout, one "key value..." record per line, parsed by
 * scripts/bench/run.py):
 *   program NAME
 *   voxels NONTRANSPARENT TOTAL
 *   precompute_ms TOTAL   (and parts: normals_ms, classify_ms, ...)
 *   frame SIZE THREADS VIEW MS CPU_MS   (wall time, and the process's CPU
 *                                        time, which other load on a
 *                                        shared machine disturbs less)
 *   maxrss_kb KB
 */
#ifndef BENCH_COMMON_H
#define BENCH_COMMON_H

#include <stddef.h>
#include <stdint.h>

#define BENCH_MAX_RAMP 16
#define BENCH_MAX_SIZES 4
#define BENCH_MAX_THREADS 4

/* A piecewise-linear ramp: n points (x ascending, y in [0, 1]); constant
 * beyond the ends.  x in the 8-bit value units (0..255) for the value
 * ramp, in value units per voxel (central difference / 2) for the
 * gradient-magnitude ramp. */
typedef struct bench_ramp {
    int n;
    double x[BENCH_MAX_RAMP], y[BENCH_MAX_RAMP];
} bench_ramp;

typedef struct bench_args {
    const char *input;     /* raw 8-bit volume, x fastest */
    long offset;           /* header bytes to skip */
    size_t dim[3];
    double spacing[3];
    bench_ramp ramp, gramp;
    int rgb;               /* 0 gray, 1 RGB */
    double material[3];    /* material color c_p (gray uses [0]) */
    double ka, kd, ks, shininess;
    double light[3];       /* toward the light, eye coordinates of view 0 */
    double early_termination, min_opacity;
    int sizes[BENCH_MAX_SIZES], nsizes;
    int threads[BENCH_MAX_THREADS], nthreads;
    int views;             /* views of the rotation, 360/views degrees apart */
    double elevation;      /* degrees */
    int up_axis;           /* 0, 1, 2 */
    double zoom;
    int save_view;         /* view to save as PNG + raw, -1 none */
    const char *save_prefix; /* PREFIX_SIZE.png / PREFIX_SIZE.raw */
    int warmup;            /* untimed renders before the timed ones */
} bench_args;

/* Parses the common options (see usage text in bench_common.c); exits 2 on
 * a usage error.  `name` prefixes messages. */
void bench_parse(bench_args *a, int argc, char **argv, const char *name);

/* Reads the volume (exits on error); caller frees. */
uint8_t *bench_load(const bench_args *a, const char *name);

double bench_ramp_eval(const bench_ramp *r, double x);

/* Degrees of azimuth of view v. */
double bench_azimuth(const bench_args *a, int v);

/* voxwarp's documented camera (include/voxwarp.h, vw_view): rows of the
 * object-to-eye rotation R (R[0] screen right, R[1] up, R[2] toward the
 * viewer, in object axes), and the object-to-image matrix M taking voxel
 * index positions to image pixels (x right, y down, z toward the viewer;
 * pixel u covers [u, u+1)). */
void bench_view_rotation(double R[3][3], double azimuth, double elevation, int up_axis);
void bench_view_matrix(double M[3][4], double *scale, const bench_args *a, double azimuth,
                       int size);

/* The light direction of the reference view (view 0) in object axes,
 * normalized. */
void bench_light_object(double L[3], const bench_args *a);

double bench_now_ms(void);
double bench_cpu_ms(void); /* CPU time of the whole process, all threads */
long bench_maxrss_kb(void);

/* Writes an 8-bit gray (channels 1) or RGB (3) image as PNG and as raw
 * bytes (PREFIX_SIZE.png, PREFIX_SIZE.raw). */
void bench_save(const bench_args *a, int size, const uint8_t *pixels, int channels,
                const char *name);

#endif
