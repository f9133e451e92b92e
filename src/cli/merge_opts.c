/* merge_opts.c - the "Merging" option group of prep, render and rotate:
 * second volumes (--overlay, each with its own classification), atomic
 * models (--atoms) and triangle meshes (--mesh), merged into the
 * classified volume before it is encoded (cli_pipeline_load calls
 * cli_merge_apply), so both renderers, the cache and a rotation see one
 * volume. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define MAX_OVERLAY 4
#define MAX_MESH 8

struct cli_merge {
    int noverlay;
    const char *overlay[MAX_OVERLAY];
    cli_pipeline *opl[MAX_OVERLAY]; /* its own classification options */
    char ocmd[MAX_OVERLAY][48];     /* "render: --overlay 2": its messages */
    int placed[MAX_OVERLAY];        /* --overlay-origin given */
    double origin[MAX_OVERLAY][3];
    const char *atoms;
    vw_ballstick ball;
    int nmesh;
    const char *mesh[MAX_MESH];
    double mesh_color[MAX_MESH][3];
    double opacity;                 /* of the scan-converted surfaces */
    char error[400];                /* the first bad option (cmd unknown) */
    const char *cmd;
};

static const cli_opt merge_opts[] = {
    { "overlay", "FILE", "a second volume merged voxel by voxel (opacity 1-(1-a1)(1-a2)), "
                         "placed by its spacing and origin, resampled trilinearly onto this "
                         "volume's grid; repeatable (4)" },
    { "overlay-preset", "NAME", "the classification preset of the last --overlay" },
    { "overlay-iso", "VALUE:ALPHA:R[:COLOR]", "an isovalue surface of the last --overlay (as "
                                              "--iso); repeatable" },
    { "overlay-window", "LO,HI", "the window of the last --overlay (as --window)" },
    { "overlay-spacing", "X,Y,Z", "voxel size of the last --overlay (as --spacing)" },
    { "overlay-origin", "X,Y,Z", "where the last --overlay's first voxel lies, physical "
                                 "units (default its file's origin, 0 if it has none)" },
    { "atoms", "FILE", "a PDB or mmCIF model drawn as ball and stick in CPK colors at its "
                       "coordinates (Angstrom: a map's frame, origin included)" },
    { "atom-radius", "R", "sphere radius of --atoms (default 0.4)" },
    { "bond-radius", "R", "bond cylinder radius of --atoms (default 0.15, 0: no bonds)" },
    { "mesh", "FILE", "an STL or OBJ triangle mesh in the volume's physical frame (its "
                      "file's origin and spacing, LPS after reorienting: scanner "
                      "coordinates); repeatable (8)" },
    { "mesh-color", "COLOR", "color of the last --mesh (name, #rrggbb or R,G,B; white)" },
    { "geometry-opacity", "A", "opacity of the --atoms and --mesh surfaces (default 1)" },
    { NULL, NULL, NULL },
};

static int merge_error(cli_merge *m, const char *fmt, const char *name, const char *value)
{
    char msg[400];
    snprintf(msg, sizeof msg, fmt, name, value);
    if (m->cmd)
        return cli_usage_error(m->cmd, "%s", msg);
    if (!m->error[0])
        snprintf(m->error, sizeof m->error, "%s", msg);
    return 0;
}

/* Overlay k's pipeline option `pname` set to value: the handler's status,
 * or -1 when the overlay has no such option. */
static int overlay_set(cli_merge *m, int k, const char *pname, const char *value)
{
    cli_group g[8];
    int n = cli_pipeline_groups(m->opl[k], g, 8);
    for (int i = 0; i < n; i++)
        for (const cli_opt *o = g[i].opts; o->name; o++)
            if (strcmp(o->name, pname) == 0)
                return g[i].handle(g[i].state, pname, value);
    return -1;
}

/* An --overlay-* option: the last overlay's pipeline option `pname`. */
static int overlay_option(cli_merge *m, const char *name, const char *pname, const char *value)
{
    if (!m->noverlay)
        return merge_error(m, "--%s '%s': give --overlay FILE first", name, value);
    int st = overlay_set(m, m->noverlay - 1, pname, value);
    return st < 0 ? merge_error(m, "--%s '%s': not an option of the overlay", name, value)
                   : st;
}

static int positive(const char *s, double *v, int zero_ok)
{
    return cli_parse_double(s, v) == 0 && isfinite(*v) && (*v > 0 || (zero_ok && *v == 0)) &&
           *v < 1e6;
}

static int merge_handle(void *state, const char *name, const char *value)
{
    cli_merge *m = state;
    double v;
    if (strcmp(name, "overlay") == 0) {
        if (m->noverlay == MAX_OVERLAY)
            return merge_error(m, "--%s '%s': at most 4 overlays", name, value);
        cli_pipeline *p = cli_pipeline_new();
        if (!p)
            return merge_error(m, "--%s '%s': out of memory", name, value);
        /* the overlay's option and reading errors say whose they are */
        snprintf(m->ocmd[m->noverlay], sizeof m->ocmd[0], "%s: --overlay %d",
                 m->cmd ? m->cmd : "", m->noverlay + 1);
        if (m->cmd)
            cli_pipeline_set_cmd(p, m->ocmd[m->noverlay]);
        m->opl[m->noverlay] = p;
        m->overlay[m->noverlay++] = value;
        /* in color: an overlay is told apart by its color */
        return overlay_option(m, name, "color", "rgb");
    } else if (strcmp(name, "overlay-origin") == 0) {
        double o[3];
        if (!m->noverlay)
            return merge_error(m, "--%s '%s': give --overlay FILE first", name, value);
        if (cli_parse_doubles(value, o, 3) || !isfinite(o[0] + o[1] + o[2]))
            return merge_error(m, "--%s '%s': expected X,Y,Z", name, value);
        memcpy(m->origin[m->noverlay - 1], o, sizeof o);
        m->placed[m->noverlay - 1] = 1;
    } else if (strncmp(name, "overlay-", 8) == 0) {
        return overlay_option(m, name, name + 8, value);
    } else if (strcmp(name, "atoms") == 0) {
        if (m->atoms)
            return merge_error(m, "--%s '%s': --atoms was given already (one model)", name,
                               value);
        m->atoms = value;
    } else if (strcmp(name, "atom-radius") == 0) {
        if (!positive(value, &v, 0))
            return merge_error(m, "--%s '%s': expected a radius > 0", name, value);
        m->ball.atom_radius = v;
    } else if (strcmp(name, "bond-radius") == 0) {
        if (!positive(value, &v, 1))
            return merge_error(m, "--%s '%s': expected a radius >= 0", name, value);
        m->ball.bond_radius = v;
    } else if (strcmp(name, "mesh") == 0) {
        if (m->nmesh == MAX_MESH)
            return merge_error(m, "--%s '%s': at most 8 meshes", name, value);
        for (int c = 0; c < 3; c++)
            m->mesh_color[m->nmesh][c] = 1;
        m->mesh[m->nmesh++] = value;
    } else if (strcmp(name, "mesh-color") == 0) {
        if (!m->nmesh)
            return merge_error(m, "--%s '%s': give --mesh FILE first", name, value);
        if (cli_parse_color(value, m->mesh_color[m->nmesh - 1]))
            return merge_error(m, "--%s '%s': expected a color name, #rrggbb or R,G,B in "
                               "0..1", name, value);
    } else if (strcmp(name, "geometry-opacity") == 0) {
        if (!positive(value, &v, 0) || v > 1)
            return merge_error(m, "--%s '%s': expected an opacity in (0, 1]", name, value);
        m->opacity = v;
    }
    return 0;
}

cli_merge *cli_merge_new(void)
{
    cli_merge *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    vw_ballstick_init(&m->ball);
    m->opacity = 1;
    return m;
}

void cli_merge_free(cli_merge *m)
{
    if (!m)
        return;
    for (int k = 0; k < m->noverlay; k++)
        cli_pipeline_free(m->opl[k]);
    free(m);
}

void cli_merge_set_cmd(cli_merge *m, const char *cmd) { m->cmd = cmd; }

cli_group cli_merge_group(cli_merge *m)
{
    cli_group g = { "Merging", merge_opts, merge_handle, m };
    return g;
}

int cli_merge_active(const cli_merge *m)
{
    return m && (m->noverlay || m->atoms || m->nmesh || m->error[0]);
}

void cli_merge_describe(const cli_merge *m, char *buf, size_t size)
{
    size_t n = strlen(buf);
    for (int k = 0; k < m->noverlay && n < size; k++)
        n += (size_t)snprintf(buf + n, size - n, " overlay=%s [%s]", m->overlay[k],
                              cli_pipeline_params(m->opl[k]));
    for (int k = 0; k < m->noverlay && n < size; k++)
        if (m->placed[k])
            n += (size_t)snprintf(buf + n, size - n, " overlay-origin=%g,%g,%g",
                                  m->origin[k][0], m->origin[k][1], m->origin[k][2]);
    if (m->atoms && n < size)
        n += (size_t)snprintf(buf + n, size - n, " atoms=%s atom-radius=%g bond-radius=%g",
                              m->atoms, m->ball.atom_radius, m->ball.bond_radius);
    for (int k = 0; k < m->nmesh && n < size; k++)
        n += (size_t)snprintf(buf + n, size - n, " mesh=%s color=%g,%g,%g", m->mesh[k],
                              m->mesh_color[k][0], m->mesh_color[k][1], m->mesh_color[k][2]);
    if ((m->atoms || m->nmesh) && n < size)
        snprintf(buf + n, size - n, " geometry-opacity=%g", m->opacity);
}

/* A geometry classified (the main volume's shading, an isosurface at 0.5
 * of the field) and merged into *cv. */
static int merge_geometry(const char *cmd, const cli_merge *m, vw_ctx *ctx, const vw_params *par,
                          vw_geometry *geo, vw_classified **cv)
{
    vw_params q = *par;
    vw_transfer_init(&q.transfer);
    q.transfer.niso = 1;
    q.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, m->opacity, 1.0, { 1, 1, 1 } };
    q.blur_opacity = 0;
    vw_classified *gc = NULL;
    int st = vw_geometry_classify(ctx, &gc, geo, &q);
    vw_geometry_free(ctx, geo);
    if (!st)
        st = vw_classified_merge(ctx, cv, gc);
    vw_classified_free(gc);
    return st ? cli_lib_error(cmd, ctx) : CLI_OK;
}

int cli_merge_apply(const char *cmd, cli_merge *m, vw_ctx *ctx, const vw_params *par,
                    const vw_grid *grid, int up_axis, int up_sign, vw_classified **cv)
{
    if (m->error[0])
        return cli_usage_error(cmd, "%s", m->error);
    for (int k = 0; k < m->noverlay; k++) {
        vw_classified *oc = NULL, *rc = NULL;
        double origin[3];
        int rc_;
        cli_pipeline_set_up(m->opl[k], up_axis, up_sign);
        /* an overlay is classified in the main volume's lighting mode (in
         * the camera mode: with normals, lit per view as the main volume
         * is); its own lights are never used, the main volume's table
         * shades both */
        if (par->lighting == VW_LIGHTING_CAMERA &&
            (rc_ = overlay_set(m, k, "lighting", "camera")))
            return rc_ < 0 ? CLI_FAIL : rc_;
        if (!m->cmd) /* not known while parsing (rotate): now */
            snprintf(m->ocmd[k], sizeof m->ocmd[0], "%s: --overlay %d", cmd, k + 1);
        rc_ = cli_pipeline_load_placed(m->ocmd[k], m->opl[k], ctx, m->overlay[k], &oc,
                                       origin);
        if (rc_)
            return rc_;
        if (m->placed[k])
            memcpy(origin, m->origin[k], sizeof origin);
        int st = vw_classified_resample(ctx, &rc, oc, origin, grid);
        vw_classified_free(oc);
        if (!st)
            st = vw_classified_merge(ctx, cv, rc);
        vw_classified_free(rc);
        if (st)
            return cli_lib_error(cmd, ctx);
    }
    vw_geometry geo;
    if (m->atoms) {
        vw_molecule *mol = NULL;
        if (vw_molecule_read(ctx, &mol, m->atoms) ||
            vw_scan_molecule(ctx, &geo, grid, mol, &m->ball)) {
            vw_molecule_free(mol);
            return cli_lib_error(cmd, ctx);
        }
        vw_molecule_free(mol);
        int rc = merge_geometry(cmd, m, ctx, par, &geo, cv);
        if (rc)
            return rc;
    }
    for (int k = 0; k < m->nmesh; k++) {
        vw_mesh *mesh = NULL;
        if (vw_mesh_read(ctx, &mesh, m->mesh[k]) ||
            vw_scan_mesh(ctx, &geo, grid, mesh, m->mesh_color[k])) {
            vw_mesh_free(mesh);
            return cli_lib_error(cmd, ctx);
        }
        vw_mesh_free(mesh);
        int rc = merge_geometry(cmd, m, ctx, par, &geo, cv);
        if (rc)
            return rc;
    }
    return CLI_OK;
}
