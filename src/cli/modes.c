/* modes.c - the projection modes, colormaps and antialiasing of render and
 * rotate: the "Projection" option group, the load of a mode's input (the
 * prepared values, and the shear-warp projector's encodings once), and
 * the painter, which makes one frame of either kind of picture (a
 * composite through vw_renderer, or a projection through its colormap),
 * antialiased by rendering N x N larger and box-filtering down. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const cli_opt modes_opts[] = {
    { "mode", "composite|mip|minip|average", "what a ray shows: the composited classification "
                                             "(default), or the maximum, minimum or mean of the "
                                             "windowed value through --colormap" },
    { "colormap", "NAME|FILE", "the projection's colors: gray (default), hot, viridis, magma, "
                               "inferno, plasma, cividis, a text table (VALUE R G B [A] per "
                               "line) or a ParaView .json colormap" },
    { "antialias", "N", "render N x N times larger and average down (1..8; default 1)" },
    { NULL, NULL, NULL },
};

static int modes_handle(void *state, const char *name, const char *value)
{
    cli_modes *m = state;
    if (!strcmp(name, "mode")) {
        static const vw_project_mode all[3] = { VW_PROJECT_MIP, VW_PROJECT_MINIP,
                                                VW_PROJECT_AVERAGE };
        if (!strcmp(value, "composite")) {
            m->mode = 0;
            return 0;
        }
        for (int i = 0; i < 3; i++)
            if (!strcmp(value, vw_project_mode_name(all[i]))) {
                m->mode = all[i];
                return 0;
            }
        return cli_usage_error(m->cmd, "--mode '%s': expected composite, mip, minip or average",
                               value);
    }
    if (!strcmp(name, "colormap")) {
        m->colormap = value;
        return 0;
    }
    long n;
    if (cli_parse_int(value, 1, 8, &n))
        return cli_usage_error(m->cmd, "--antialias '%s': expected a whole number 1..8", value);
    m->antialias = (int)n;
    return 0;
}

void cli_modes_init(cli_modes *m, const char *cmd)
{
    memset(m, 0, sizeof *m);
    m->cmd = cmd;
    m->antialias = 1;
}

int cli_modes_groups(cli_modes *m, cli_group *groups, int max)
{
    if (max < 1)
        return 0;
    groups[0] = (cli_group){ "Projection and antialiasing", modes_opts, modes_handle, m };
    return 1;
}

void cli_modes_free(cli_modes *m)
{
    vw_colormap_free(m->cmap);
    vw_projector_free(m->proj);
    vw_volume_free(m->f1);
    m->cmap = NULL;
    m->proj = NULL;
    m->f1 = NULL;
}

int cli_modes_check(const cli_modes *m)
{
    if (!m->mode && m->colormap)
        return cli_usage_error(m->cmd, "--colormap applies to --mode mip, minip or average "
                               "(a composite's colors are its classification's)");
    return CLI_OK;
}

int cli_modes_load(cli_modes *m, cli_pipeline *p, vw_ctx *ctx, const char *path,
                   const cli_view *v, cli_timings *t)
{
    if (!m->mode)
        return CLI_OK;
    if (v->ropts.render.nclip > 0)
        return cli_usage_error(m->cmd, "--clip applies to composited renders, not to --mode "
                               "%s", vw_project_mode_name(m->mode));
    if (vw_colormap_new(ctx, &m->cmap, m->colormap ? m->colormap : "gray") != VW_OK) {
        int usage = vw_ctx_status(ctx) == VW_ERR_ARG;
        int rc = cli_lib_error(m->cmd, ctx);
        return usage ? CLI_USAGE : rc;
    }
    char why[32];
    snprintf(why, sizeof why, "--mode %s", vw_project_mode_name(m->mode));
    int rc = cli_pipeline_load_prepared(m->cmd, p, ctx, path, why, &m->f1, t);
    if (rc)
        return rc;
    if (v->renderer == VW_RENDERER_SHEARWARP) {
        double t0 = cli_now();
        int st = vw_projector_new(ctx, &m->proj, m->f1, m->mode);
        vw_volume_free(m->f1); /* the encodings are all shear-warp reads */
        m->f1 = NULL;
        if (t)
            t->encode = cli_now() - t0;
        if (st != VW_OK)
            return cli_lib_error(m->cmd, ctx);
    }
    return CLI_OK;
}

int cli_modes_channels(const cli_modes *m)
{
    return m->cmap ? vw_colormap_channels(m->cmap) : 0;
}

/* ---- the painter ---- */

int cli_painter_init(cli_painter *pt, vw_ctx *ctx, const cli_modes *m, const cli_view *v,
                     vw_renderer *rdr, int channels, int width, int height)
{
    memset(pt, 0, sizeof *pt);
    pt->ctx = ctx;
    pt->m = m;
    pt->v = v;
    pt->rdr = rdr;
    int n = m->antialias;
    if (m->mode && m->proj && vw_projector_new_shared(ctx, &pt->proj, m->proj) != VW_OK)
        return cli_lib_error(m->cmd, ctx);
    if (m->mode) {
        /* the two float planes as one-slice volumes: allocated through the
         * context, so --max-memory counts them */
        size_t dim[3] = { (size_t)width * (size_t)n, (size_t)height * (size_t)n, 1 };
        if (vw_volume_new(ctx, &pt->planes[0], dim, VW_F32) != VW_OK ||
            vw_volume_new(ctx, &pt->planes[1], dim, VW_F32) != VW_OK)
            return cli_lib_error(m->cmd, ctx);
        pt->value = pt->planes[0]->data;
        pt->cov = pt->planes[1]->data;
    }
    if (n > 1 && vw_image_new(ctx, &pt->big, width * n, height * n, channels, 8) != VW_OK)
        return cli_lib_error(m->cmd, ctx);
    return CLI_OK;
}

void cli_painter_free(cli_painter *pt)
{
    vw_projector_free(pt->proj);
    vw_image_free(pt->big);
    vw_volume_free(pt->planes[0]);
    vw_volume_free(pt->planes[1]);
    memset(pt, 0, sizeof *pt);
}

int cli_paint(cli_painter *pt, vw_image *out, const vw_view *view)
{
    const cli_modes *m = pt->m;
    vw_view big = *view;
    vw_image *dst = out;
    if (m->antialias > 1) {
        big.width *= m->antialias;
        big.height *= m->antialias;
        big.pan[0] *= m->antialias;
        big.pan[1] *= m->antialias;
        dst = pt->big;
    }
    int st;
    if (!m->mode) {
        st = vw_renderer_render(pt->rdr, dst, &big);
    } else {
        const vw_render_opts *ro = &pt->v->ropts.render;
        st = pt->proj ? vw_projector_render(pt->proj, pt->value, pt->cov, &big, ro->threads)
                      : vw_project_raycast(pt->ctx, pt->value, pt->cov, m->f1, m->mode, &big,
                                           ro->step, ro->rays_per_pixel, ro->threads);
        if (st == VW_OK)
            st = vw_colormap_apply(pt->ctx, dst, m->cmap, pt->value, pt->cov, ro->background);
    }
    if (st == VW_OK && dst != out)
        st = vw_image_reduce(pt->ctx, out, dst, m->antialias);
    return st;
}
