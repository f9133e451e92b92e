/* phantom.c - analytic test volumes: sphere, nested shells, slab, ramp and
 * the Marschner-Lobb signal (Marschner & Lobb, "An evaluation of
 * reconstruction filters for volume rendering", 1994). */
#include "vw_internal.h"

#include <math.h>
#include <string.h>

typedef struct phantom_job {
    float *data;
    size_t n;
    int kind;
} phantom_job;

enum { P_SPHERE, P_SHELLS, P_SLAB, P_RAMP, P_ML };

static const char *const kinds[] = { "sphere", "shells", "slab", "ramp", "ml", NULL };

const char *vw_phantom_name(int i)
{
    return i >= 0 && i < (int)(sizeof kinds / sizeof kinds[0]) ? kinds[i] : NULL;
}

/* A step of height 1 at distance 0, with a linear edge one voxel (h) wide:
 * 1 well inside (dist > 0), 0 well outside, 0.5 on the boundary.  The soft
 * edge gives the central-difference gradient a defined direction. */
static double edge(double dist, double h)
{
    double v = 0.5 + dist / h;
    return v < 0 ? 0 : v > 1 ? 1 : v;
}

static double marschner_lobb(double x, double y, double z)
{
    const double fm = 6.0, alpha = 0.25;
    double r = sqrt(x * x + y * y);
    double rho = cos(2.0 * M_PI * fm * cos(M_PI * r / 2.0));
    return (1.0 - sin(M_PI * z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha));
}

static double phantom_value(int kind, double x, double y, double z, double h)
{
    double r = sqrt(x * x + y * y + z * z);
    switch (kind) {
    case P_SPHERE: return edge(0.6 - r, h);
    case P_SHELLS:
        return (edge(0.8 - r, h) + edge(0.55 - r, h) + edge(0.3 - r, h)) / 3.0;
    case P_SLAB: return edge(0.5 - fabs(x), h);
    case P_RAMP: return (x + 1.0) / 2.0;
    default: return marschner_lobb(x, y, z);
    }
}

static void phantom_slices(void *arg, size_t k0, size_t k1, int worker)
{
    const phantom_job *job = arg;
    size_t n = job->n;
    double step = 2.0 / (double)(n - 1);
    (void)worker;
    for (size_t k = k0; k < k1; k++) {
        double z = (double)k * step - 1.0;
        for (size_t j = 0; j < n; j++) {
            double y = (double)j * step - 1.0;
            float *row = job->data + (k * n + j) * n;
            for (size_t i = 0; i < n; i++) {
                double x = (double)i * step - 1.0;
                row[i] = (float)phantom_value(job->kind, x, y, z, step);
            }
        }
    }
}

int vw_phantom(vw_ctx *ctx, vw_volume **out, const char *kind, size_t n)
{
    int k = -1;
    *out = NULL;
    for (int i = 0; kinds[i]; i++)
        if (kind && strcmp(kind, kinds[i]) == 0)
            k = i;
    if (k < 0)
        return vw__err(ctx, VW_ERR_ARG, "phantom '%s': unknown kind (valid: sphere, shells, "
                       "slab, ramp, ml)", kind ? kind : "(null)");
    if (n < 2 || n > 4096)
        return vw__err(ctx, VW_ERR_ARG, "phantom %s: size %zu must be 2..4096", kind, n);
    size_t dim[3] = { n, n, n };
    vw_volume *v;
    int st = vw_volume_new(ctx, &v, dim, VW_F32);
    if (st)
        return vw__err_prefix(ctx, "making the %s phantom", kind);
    phantom_job job = { v->data, n, k };
    vw__parallel_for(ctx, 0, n, 1, phantom_slices, &job);
    snprintf(v->format, sizeof v->format, "phantom");
    *out = v;
    return VW_OK;
}
