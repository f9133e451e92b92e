/* bench-scanconv.c - times the scan conversion of a 10,000-atom ball and
 * stick model into a 256^3 grid (issue's goal: < 1 s), and of a 20,480
 * triangle latitude-longitude mesh sphere into the same grid.  The model: copies of
 * tests/data/model/1orc.pdb (553 atoms) side by side, translated, up to
 * the atom count asked for; the grid spans the copies' box plus 2 A.
 * Prints the median of REPS runs, wall and CPU seconds.  Not a test.
 *   build/bench-scanconv [--reps N] [--atoms N] [--size N] MODEL */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "voxwarp.h"

static double wall(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void die(vw_ctx *ctx, const char *what)
{
    fprintf(stderr, "bench-scanconv: %s: %s\n", what, vw_ctx_error(ctx));
    exit(1);
}

int main(int argc, char **argv)
{
    int reps = 5;
    size_t want = 10000, size = 256;
    const char *model = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--reps") == 0 && i + 1 < argc)
            reps = atoi(argv[++i]);
        else if (strcmp(argv[i], "--atoms") == 0 && i + 1 < argc)
            want = (size_t)atol(argv[++i]);
        else if (strcmp(argv[i], "--size") == 0 && i + 1 < argc)
            size = (size_t)atol(argv[++i]);
        else
            model = argv[i];
    }
    if (!model || reps < 1 || reps > 99 || want < 1 || size < 8) {
        fprintf(stderr, "usage: bench-scanconv [--reps N] [--atoms N] [--size N] MODEL\n");
        return 2;
    }
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_molecule *one = NULL;
    if (vw_molecule_read(ctx, &one, model))
        die(ctx, model);
    /* copies on a cubic lattice, 40 A apart (1orc spans about 30 A) */
    size_t copies = (want + one->natoms - 1) / one->natoms, side = 1;
    while (side * side * side < copies)
        side++;
    /* the copies as PDB text, read back by the library's reader (atoms
     * and bonds in the library's own arrays) */
    size_t cap = want * 81 + 1, len = 0;
    char *text = malloc(cap);
    for (size_t c = 0, n = 0; c < copies && n < want; c++)
        for (size_t a = 0; a < one->natoms && n < want; a++, n++) {
            const vw_atom *at = &one->atoms[a];
            len += (size_t)snprintf(text + len, cap - len,
                                    "ATOM  %5zu %-4.4s ALA A   1    %8.3f%8.3f%8.3f  1.00  0.00"
                                    "          %2.2s\n", n % 100000, at->name,
                                    at->pos[0] + 40.0 * (double)(c % side),
                                    at->pos[1] + 40.0 * (double)(c / side % side),
                                    at->pos[2] + 40.0 * (double)(c / side / side), at->element);
        }
    double t0 = wall();
    vw_molecule *bigp = NULL;
    if (vw_molecule_parse(ctx, &bigp, "copies.pdb", text, len))
        die(ctx, "copies");
    double tb = wall() - t0;
    free(text);
    vw_molecule big = *bigp;
    double lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = INFINITY, hi[a] = -INFINITY;
        for (size_t n = 0; n < big.natoms; n++) {
            lo[a] = fmin(lo[a], big.atoms[n].pos[a]);
            hi[a] = fmax(hi[a], big.atoms[n].pos[a]);
        }
    }
    double ext = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2])) + 4;
    vw_grid g;
    for (int a = 0; a < 3; a++) {
        g.dim[a] = size;
        g.spacing[a] = ext / (double)(size - 1);
        g.origin[a] = (lo[a] + hi[a]) / 2 - ext / 2;
    }
    double w[99], c[99], wm[99], cm[99];
    vw_geometry geo;
    /* a mesh sphere of 20,480 triangles filling 0.8 of the grid */
    size_t nt = 20 * 1024;
    float (*tri)[9] = malloc(nt * sizeof *tri);
    {
        /* a latitude-longitude sphere (64 rings x 160 segments, two
         * triangles each): for timing, the exact shape does not matter */
        size_t k = 0, rings = 64, segs = 160;
        double r = 0.4 * ext, cx[3] = { g.origin[0] + ext / 2, g.origin[1] + ext / 2,
                                        g.origin[2] + ext / 2 };
        for (size_t i = 0; i < rings && k + 2 <= nt; i++)
            for (size_t j = 0; j < segs && k + 2 <= nt; j++) {
                double t0a = M_PI * (double)i / (double)rings, t1a = M_PI * (double)(i + 1) / (double)rings;
                double p0 = 2 * M_PI * (double)j / (double)segs, p1 = 2 * M_PI * (double)(j + 1) / (double)segs;
                double v[4][3] = {
                    { sin(t0a) * cos(p0), sin(t0a) * sin(p0), cos(t0a) },
                    { sin(t1a) * cos(p0), sin(t1a) * sin(p0), cos(t1a) },
                    { sin(t1a) * cos(p1), sin(t1a) * sin(p1), cos(t1a) },
                    { sin(t0a) * cos(p1), sin(t0a) * sin(p1), cos(t0a) },
                };
                const int q[2][3] = { { 0, 1, 2 }, { 0, 2, 3 } };
                for (int h = 0; h < 2; h++, k++)
                    for (int e = 0; e < 3; e++)
                        for (int a = 0; a < 3; a++)
                            tri[k][3 * e + a] = (float)(cx[a] + r * v[q[h][e]][a]);
            }
        nt = k;
    }
    vw_mesh mesh = { ctx, nt, tri };
    for (int r = 0; r < reps; r++) {
        double a = wall(), b = cpu();
        if (vw_scan_molecule(ctx, &geo, &g, &big, NULL))
            die(ctx, "atoms");
        w[r] = wall() - a, c[r] = cpu() - b;
        vw_geometry_free(ctx, &geo);
        a = wall(), b = cpu();
        if (vw_scan_mesh(ctx, &geo, &g, &mesh, NULL))
            die(ctx, "mesh");
        wm[r] = wall() - a, cm[r] = cpu() - b;
        vw_geometry_free(ctx, &geo);
    }
    qsort(w, (size_t)reps, sizeof w[0], cmp);
    qsort(c, (size_t)reps, sizeof c[0], cmp);
    qsort(wm, (size_t)reps, sizeof wm[0], cmp);
    qsort(cm, (size_t)reps, sizeof cm[0], cmp);
    printf("ball and stick: %zu atoms, %zu bonds (read and bonded in %.3f s) into %zu^3 at %.3f A: "
           "median %.3f s wall, %.3f s CPU (%d runs)\n", big.natoms, big.nbonds, tb, size,
           g.spacing[0], w[reps / 2], c[reps / 2], reps);
    printf("mesh: %zu triangles, a sphere of radius %.0f voxels, into %zu^3: median %.3f s "
           "wall, %.3f s CPU\n", nt, 0.4 * (double)(size - 1), size, wm[reps / 2], cm[reps / 2]);
    free(tri);
    vw_molecule_free(bigp);
    vw_molecule_free(one);
    vw_ctx_free(ctx);
    return 0;
}
