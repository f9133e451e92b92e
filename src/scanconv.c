/* scanconv.c - geometry scan-converted into a sampled grid (Levoy's
 * conclusion: "scan-convert the geometry directly into the sampled array
 * and render the ensemble").
 *
 * The geometry becomes a scalar field whose 0.5 isosurface is the
 * geometry's surface, f = clamp(0.5 - d / h, 0, 1) from the signed
 * distance d (negative inside) and h the smallest spacing: the linear
 * one-voxel edge of the analytic phantoms.  So the surface is antialiased
 * (its position is known within a fraction of a voxel from the values
 * across the edge), its central-difference gradient is the surface normal,
 * and the pipeline shades and classifies it as it does any isosurface.
 * Only the voxels within h / 2 of a surface need a distance; the others
 * are 0 or 1. */
#include "vw_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void vw_geometry_free(vw_ctx *ctx, vw_geometry *g)
{
    if (!g)
        return;
    vw_volume_free(g->field);
    vw__free(ctx, g->rgb);
    g->field = NULL;
    g->rgb = NULL;
}

void vw_ballstick_init(vw_ballstick *o)
{
    o->atom_radius = 0.4;
    o->bond_radius = 0.15;
}

static double min_spacing(const vw_grid *g)
{
    return fmin(g->spacing[0], fmin(g->spacing[1], g->spacing[2]));
}

static int grid_check(vw_ctx *ctx, const vw_grid *g, const char *what)
{
    for (int a = 0; a < 3; a++)
        if (g->dim[a] < 1 || !(g->spacing[a] > 0) || !isfinite(g->spacing[a]) ||
            !isfinite(g->origin[a]))
            return vw__err(ctx, VW_ERR_ARG, "%s: the grid's axis %c has dim %zu, spacing %g, "
                           "origin %g", what, "xyz"[a], g->dim[a], g->spacing[a],
                           g->origin[a]);
    return VW_OK;
}

/* The field (holding distances while scan converting, 2 h everywhere:
 * outside every band) and the color plane.  Distances are written (and
 * colors chosen) up to 2 h from a surface, beyond the band where the
 * values change, so that every voxel whose neighbours' differences give
 * it an opacity has the color of the nearest primitive. */
static int geometry_alloc(vw_ctx *ctx, vw_geometry *out, const vw_grid *g, const char *what)
{
    memset(out, 0, sizeof *out);
    int st = grid_check(ctx, g, what);
    if (st)
        return st;
    if ((st = vw_volume_new(ctx, &out->field, g->dim, VW_F32)))
        return vw__err_prefix(ctx, "%s", what);
    memcpy(out->field->spacing, g->spacing, sizeof g->spacing);
    memcpy(out->field->origin, g->origin, sizeof g->origin);
    size_t n = vw_volume_count(out->field);
    out->rgb = vw__calloc(ctx, n, 3);
    if (!out->rgb) {
        vw_geometry_free(ctx, out);
        return vw__err_prefix(ctx, "%s", what);
    }
    float *d = out->field->data, far = (float)(2 * min_spacing(g));
    for (size_t i = 0; i < n; i++)
        d[i] = far;
    return VW_OK;
}

/* Distances d -> values clamp(0.5 - d / h, 0, 1). */
static void distance_to_field(vw_geometry *g, double h)
{
    float *d = g->field->data;
    size_t n = vw_volume_count(g->field);
    for (size_t i = 0; i < n; i++) {
        double v = 0.5 - d[i] / h;
        d[i] = (float)(v < 0 ? 0 : v > 1 ? 1 : v);
    }
}

/* The index box [lo, hi] of the voxels within `reach` of the physical box
 * [pmin, pmax]; 0 if it misses the grid. */
static int index_box(const vw_grid *g, const double pmin[3], const double pmax[3], double reach,
                     size_t lo[3], size_t hi[3])
{
    for (int a = 0; a < 3; a++) {
        double i0 = ceil((pmin[a] - reach - g->origin[a]) / g->spacing[a]);
        double i1 = floor((pmax[a] + reach - g->origin[a]) / g->spacing[a]);
        if (i0 < 0)
            i0 = 0;
        if (i1 > (double)(g->dim[a] - 1))
            i1 = (double)(g->dim[a] - 1);
        if (!(i0 <= i1))
            return 0;
        lo[a] = (size_t)i0;
        hi[a] = (size_t)i1;
    }
    return 1;
}

static void to_rgb8(const double c[3], uint8_t out[3])
{
    for (int k = 0; k < 3; k++) {
        double v = c[k] < 0 ? 0 : c[k] > 1 ? 1 : c[k];
        out[k] = (uint8_t)lrint(v * 255);
    }
}

/* ---- ball and stick ---- */

/* Signed distance to a sphere or a capsule (segment a-b of radius r);
 * *half: which end of the segment the nearest point is on. */
static double capsule_distance(const double p[3], const double a[3], const double b[3], double r,
                               int *half)
{
    double ab[3], ap[3], dd = 0, t = 0;
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ap[k] = p[k] - a[k];
        dd += ab[k] * ab[k];
        t += ap[k] * ab[k];
    }
    t = dd > 0 ? t / dd : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    *half = t > 0.5;
    double s = 0;
    for (int k = 0; k < 3; k++) {
        double q = ap[k] - t * ab[k];
        s += q * q;
    }
    return sqrt(s) - r;
}

/* One primitive written into the voxels of its bounding box: each voxel
 * keeps the smallest distance (the union of solids) and that primitive's
 * color. */
static void splat_capsule(vw_geometry *g, const vw_grid *grid, const double a[3],
                          const double b[3], double r, const uint8_t ca[3], const uint8_t cb[3],
                          double h)
{
    double pmin[3], pmax[3];
    size_t lo[3], hi[3];
    for (int k = 0; k < 3; k++) {
        pmin[k] = fmin(a[k], b[k]) - r;
        pmax[k] = fmax(a[k], b[k]) + r;
    }
    if (!index_box(grid, pmin, pmax, 2 * h, lo, hi))
        return;
    float *d = g->field->data;
    size_t nx = grid->dim[0], ny = grid->dim[1];
    for (size_t k = lo[2]; k <= hi[2]; k++)
        for (size_t j = lo[1]; j <= hi[1]; j++)
            for (size_t i = lo[0]; i <= hi[0]; i++) {
                double p[3] = { grid->origin[0] + (double)i * grid->spacing[0],
                                grid->origin[1] + (double)j * grid->spacing[1],
                                grid->origin[2] + (double)k * grid->spacing[2] };
                int half;
                double dist = capsule_distance(p, a, b, r, &half);
                size_t at = (k * ny + j) * nx + i;
                if (dist < d[at]) {
                    d[at] = (float)dist;
                    memcpy(g->rgb + 3 * at, half ? cb : ca, 3);
                }
            }
}

int vw_scan_molecule(vw_ctx *ctx, vw_geometry *out, const vw_grid *grid, const vw_molecule *m,
                     const vw_ballstick *o)
{
    vw_ballstick def;
    if (!o) {
        vw_ballstick_init(&def);
        o = &def;
    }
    if (!(o->atom_radius > 0) || !(o->bond_radius >= 0) || !isfinite(o->atom_radius) ||
        !isfinite(o->bond_radius))
        return vw__err(ctx, VW_ERR_ARG, "ball and stick: atom radius %g must be > 0, bond "
                       "radius %g >= 0", o->atom_radius, o->bond_radius);
    int st = geometry_alloc(ctx, out, grid, "scan-converting atoms");
    if (st)
        return st;
    double h = min_spacing(grid);
    for (size_t n = 0; n < m->natoms; n++) {
        if (vw_ctx_interrupted(ctx)) {
            vw_geometry_free(ctx, out);
            return vw__err(ctx, VW_ERR_INTERRUPTED, "scan-converting atoms: interrupted");
        }
        double c[3];
        uint8_t c8[3];
        vw_element_color(m->atoms[n].element, c);
        to_rgb8(c, c8);
        splat_capsule(out, grid, m->atoms[n].pos, m->atoms[n].pos, o->atom_radius, c8, c8, h);
    }
    for (size_t n = 0; o->bond_radius > 0 && n < m->nbonds; n++) {
        size_t i = m->bonds[n][0], j = m->bonds[n][1];
        if (i >= m->natoms || j >= m->natoms)
            continue;
        double c[3];
        uint8_t ci[3], cj[3];
        vw_element_color(m->atoms[i].element, c);
        to_rgb8(c, ci);
        vw_element_color(m->atoms[j].element, c);
        to_rgb8(c, cj);
        splat_capsule(out, grid, m->atoms[i].pos, m->atoms[j].pos, o->bond_radius, ci, cj, h);
    }
    distance_to_field(out, h);
    return VW_OK;
}

/* ---- triangle meshes ---- */

/* Distance from p to triangle abc (Ericson, Real-Time Collision
 * Detection, 5.1.5: the closest point by Voronoi regions). */
static double triangle_distance(const double p[3], const double a[3], const double b[3],
                                const double c[3])
{
    double ab[3], ac[3], ap[3], q[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ac[k] = c[k] - a[k];
        ap[k] = p[k] - a[k];
    }
#define DOT(u, v) ((u)[0] * (v)[0] + (u)[1] * (v)[1] + (u)[2] * (v)[2])
    double d1 = DOT(ab, ap), d2 = DOT(ac, ap);
    if (d1 <= 0 && d2 <= 0) {
        memcpy(q, a, sizeof q);
        goto found;
    }
    double bp[3] = { p[0] - b[0], p[1] - b[1], p[2] - b[2] };
    double d3 = DOT(ab, bp), d4 = DOT(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
        memcpy(q, b, sizeof q);
        goto found;
    }
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double v = d1 / (d1 - d3);
        for (int k = 0; k < 3; k++)
            q[k] = a[k] + v * ab[k];
        goto found;
    }
    double cp[3] = { p[0] - c[0], p[1] - c[1], p[2] - c[2] };
    double d5 = DOT(ab, cp), d6 = DOT(ac, cp);
    if (d6 >= 0 && d5 <= d6) {
        memcpy(q, c, sizeof q);
        goto found;
    }
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double w = d2 / (d2 - d6);
        for (int k = 0; k < 3; k++)
            q[k] = a[k] + w * ac[k];
        goto found;
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (int k = 0; k < 3; k++)
            q[k] = b[k] + w * (c[k] - b[k]);
        goto found;
    }
    {
        double den = va + vb + vc;
        if (den == 0) { /* degenerate: a sliver with no area */
            memcpy(q, a, sizeof q);
            goto found;
        }
        double v = vb / den, w = vc / den;
        for (int k = 0; k < 3; k++)
            q[k] = a[k] + ab[k] * v + ac[k] * w;
    }
found:;
    double e[3] = { p[0] - q[0], p[1] - q[1], p[2] - q[2] };
    return sqrt(DOT(e, e));
#undef DOT
}

/* Rows are traced a hair off the voxel centers, so that a row through a
 * shared edge or vertex of the mesh (common for symmetric meshes on a
 * regular grid) is not counted twice or not at all. */
#define ROW_DY 1.2345e-6
#define ROW_DZ 2.3456e-6

/* Where row (y, z) crosses triangle t (along x), if it does. */
static int row_crossing(const float *t, double y, double z, double *x)
{
    double y0 = t[1], z0 = t[2], y1 = t[4], z1 = t[5], y2 = t[7], z2 = t[8];
    double den = (y1 - y0) * (z2 - z0) - (y2 - y0) * (z1 - z0);
    if (den == 0)
        return 0;
    double u = ((y - y0) * (z2 - z0) - (y2 - y0) * (z - z0)) / den;
    double v = ((y1 - y0) * (z - z0) - (y - y0) * (z1 - z0)) / den;
    if (u < 0 || v < 0 || u + v > 1)
        return 0;
    *x = t[0] + u * (t[3] - t[0]) + v * (t[6] - t[0]);
    return 1;
}

/* The row range [lo, hi] (index) a triangle's yz bounding box covers. */
static int tri_rows(const vw_grid *g, const float *t, size_t lo[2], size_t hi[2])
{
    for (int a = 1; a < 3; a++) {
        double mn = fmin(t[a], fmin(t[3 + a], t[6 + a])), mx = fmax(t[a], fmax(t[3 + a], t[6 + a]));
        double off = a == 1 ? ROW_DY : ROW_DZ;
        double i0 = ceil((mn - g->origin[a]) / g->spacing[a] - off);
        double i1 = floor((mx - g->origin[a]) / g->spacing[a] - off);
        if (i0 < 0)
            i0 = 0;
        if (i1 > (double)(g->dim[a] - 1))
            i1 = (double)(g->dim[a] - 1);
        if (!(i0 <= i1))
            return 0;
        lo[a - 1] = (size_t)i0;
        hi[a - 1] = (size_t)i1;
    }
    return 1;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int vw_scan_mesh(vw_ctx *ctx, vw_geometry *out, const vw_grid *grid, const vw_mesh *m,
                 const double rgb[3])
{
    static const double white[3] = { 1, 1, 1 };
    int st = geometry_alloc(ctx, out, grid, "scan-converting a mesh");
    if (st)
        return st;
    double h = min_spacing(grid);
    uint8_t c8[3];
    to_rgb8(rgb ? rgb : white, c8);
    size_t nx = grid->dim[0], ny = grid->dim[1], nz = grid->dim[2], nrows = ny * nz;
    float *d = out->field->data;
    /* 1. unsigned distances within the band, triangle by triangle */
    for (size_t t = 0; t < m->ntris; t++) {
        if (vw_ctx_interrupted(ctx)) {
            st = vw__err(ctx, VW_ERR_INTERRUPTED, "scan-converting a mesh: interrupted");
            goto fail;
        }
        const float *f = m->tris[t];
        double a[3] = { f[0], f[1], f[2] }, b[3] = { f[3], f[4], f[5] }, c[3] = { f[6], f[7], f[8] };
        double pmin[3], pmax[3];
        size_t lo[3], hi[3];
        for (int k = 0; k < 3; k++) {
            pmin[k] = fmin(a[k], fmin(b[k], c[k]));
            pmax[k] = fmax(a[k], fmax(b[k], c[k]));
        }
        if (!index_box(grid, pmin, pmax, h / 2, lo, hi))
            continue;
        for (size_t k = lo[2]; k <= hi[2]; k++)
            for (size_t j = lo[1]; j <= hi[1]; j++)
                for (size_t i = lo[0]; i <= hi[0]; i++) {
                    double p[3] = { grid->origin[0] + (double)i * grid->spacing[0],
                                    grid->origin[1] + (double)j * grid->spacing[1],
                                    grid->origin[2] + (double)k * grid->spacing[2] };
                    double dist = triangle_distance(p, a, b, c);
                    size_t at = (k * ny + j) * nx + i;
                    if (dist < d[at])
                        d[at] = (float)dist;
                }
    }
    /* 2. inside or outside from the parity of crossings along each row:
     * the crossings of all rows in one array, row by row (counted first) */
    size_t *start = vw__calloc(ctx, nrows + 1, sizeof *start);
    double *xs = NULL;
    if (!start) {
        st = vw__err_prefix(ctx, "scan-converting a mesh");
        goto fail;
    }
    for (int pass = 0; pass < 2; pass++) {
        size_t *fill = pass ? vw__calloc(ctx, nrows, sizeof *fill) : NULL;
        if (pass && !fill) {
            st = vw__err_prefix(ctx, "scan-converting a mesh");
            break;
        }
        for (size_t t = 0; t < m->ntris; t++) {
            size_t lo[2], hi[2];
            if (!tri_rows(grid, m->tris[t], lo, hi))
                continue;
            for (size_t k = lo[1]; k <= hi[1]; k++)
                for (size_t j = lo[0]; j <= hi[0]; j++) {
                    double y = grid->origin[1] + ((double)j + ROW_DY) * grid->spacing[1];
                    double z = grid->origin[2] + ((double)k + ROW_DZ) * grid->spacing[2];
                    double x;
                    if (!row_crossing(m->tris[t], y, z, &x))
                        continue;
                    size_t r = k * ny + j;
                    if (pass)
                        xs[start[r] + fill[r]++] = x;
                    else
                        start[r + 1]++;
                }
        }
        vw__free(ctx, fill);
        if (!pass) {
            for (size_t r = 0; r < nrows; r++)
                start[r + 1] += start[r];
            xs = vw__malloc(ctx, (start[nrows] ? start[nrows] : 1) * sizeof *xs);
            if (!xs) {
                st = vw__err_prefix(ctx, "scan-converting a mesh");
                break;
            }
        }
    }
    if (!st) {
        for (size_t r = 0; r < nrows; r++) {
            double *x = xs + start[r];
            size_t nc = start[r + 1] - start[r], c = 0;
            qsort(x, nc, sizeof *x, cmp_double);
            float *row = d + r * nx;
            uint8_t *col = out->rgb + 3 * r * nx;
            for (size_t i = 0; i < nx; i++) {
                double px = grid->origin[0] + (double)i * grid->spacing[0];
                while (c < nc && x[c] < px)
                    c++;
                int inside = c & 1;
                row[i] = inside ? -row[i] : row[i];
                memcpy(col + 3 * i, c8, 3); /* one color: everywhere */
            }
        }
        distance_to_field(out, h);
    }
    vw__free(ctx, start);
    vw__free(ctx, xs);
    if (!st)
        return VW_OK;
fail:
    vw_geometry_free(ctx, out);
    return st;
}

/* ---- the classified geometry ---- */

int vw_geometry_classify(vw_ctx *ctx, vw_classified **out, const vw_geometry *g,
                         const vw_params *p)
{
    vw_params q;
    *out = NULL;
    if (p) {
        q = *p;
    } else {
        vw_params_init(&q);
        vw_transfer_init(&q.transfer);
        q.transfer.niso = 1;
        q.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 1.0, 1.0, { 1, 1, 1 } };
    }
    /* the field is on its final grid, in 0..1 already */
    vw_prep_opts_init(&q.prep);
    q.prep.window_mode = VW_WINDOW_VALUE;
    q.prep.window[0] = 0;
    q.prep.window[1] = 1;
    q.channels = 3;
    int st = vw_classify_volume(ctx, out, g->field, &q);
    if (st)
        return vw__err_prefix(ctx, "classifying the geometry");
    size_t n = vw_volume_count(g->field);
    uint8_t *v = (*out)->data;
    for (size_t i = 0; i < n; i++, v += 4)
        for (int c = 0; c < 3; c++)
            v[c] = (uint8_t)((v[c] * (unsigned)g->rgb[3 * i + c] + 127) / 255);
    return VW_OK;
}
