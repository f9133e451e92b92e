/* render.c - voxwarp render: one image of a volume (or a cache) with the
 * pipeline, camera and renderer options. */
#include <string.h>
#include <strings.h>

#include "cli.h"

static const char *CMD = "render";

typedef struct render_args {
    const char *output;
    int json;
} render_args;

static const cli_opt render_own_opts[] = {
    { "output", "FILE.png", "the image to write (required; also -o); .png, or .tif .jpg ... "
                           "with OpenImageIO; - for PNG on stdout" },
    { "json", NULL, "print a summary (size, time of each phase, the resolved thresholds in "
                    "data units) as one JSON object" },
    { NULL, NULL, NULL },
};

static int render_own_handle(void *state, const char *name, const char *value)
{
    render_args *a = state;
    if (strcmp(name, "output") == 0)
        a->output = value;
    else
        a->json = 1;
    return 0;
}

static void help(const cli_group *g, int ng)
{
    printf("usage: voxwarp render FILE|CACHE -o out.png [--renderer shearwarp|raycast]\n"
           "                      [pipeline options] [camera options] [--threads N] [--json]\n"
           "\n"
           "Renders one view of a volume file (NRRD, NIfTI, MetaImage, MRC/CCP4, VolPack\n"
           ".den, raw) or of a classified cache (.vwc, made by 'voxwarp prep') to a PNG:\n"
           "gray for gray shading, RGB for colored classification.  The camera is\n"
           "orthographic: at azimuth 0 and elevation 0 the up axis points up the image,\n"
           "the next axis in cyclic order (x after z, y after x, z after y) to the right,\n"
           "and the viewer looks from the negative side of the third axis.\n");
    cli_print_groups(stdout, g, ng);
    printf("\n"
           "Exit status: 0 written, 1 input or runtime error, 2 usage error,\n"
           "128 + N stopped by signal N, e.g. 130 SIGINT (no partial file is left).\n"
           "\n"
           "Examples:\n"
           "  voxwarp render tests/data/brainsmall.den --preset mri-head --azimuth 180 \\\n"
           "      -o face.png\n"
           "  voxwarp render samples/lung1_image.nrrd --preset ct-skin -o chest.png\n"
           "  voxwarp render samples/lung1_image.nrrd --preset ct-bone --json -o lung.png\n"
           "    (samples/: made by sh scripts/fetch-samples.sh in the source tree)\n"
           "  voxwarp prep tests/data/ch2.nii.gz --preset mri-head -o head.vwc\n"
           "  voxwarp render head.vwc --azimuth 30 --elevation 20 --size 512x512 -o a.png\n"
           "  voxwarp render head.vwc --renderer raycast --rays-per-pixel 2 -o ref.png\n"
           "  voxwarp render head.vwc --zoom 2.5 --slice-supersample 2 -o close.png\n"
           "  voxwarp render tests/data/1C3W_10.mrc --mode mip --colormap inferno \\\n"
           "      --antialias 2 -o mip.png\n");
}

static void print_json(const cli_timings *t, const cli_view *v, const char *input,
                       const char *output, int channels, const char *thresholds,
                       const cli_modes *md)
{
    cli_json_begin(CMD);
    cli_json_str("input", input);
    cli_json_str("output", output);
    cli_json_str("renderer", v->renderer == VW_RENDERER_RAYCAST ? "raycast" : "shearwarp");
    if (md->mode)
        cli_json_str("mode", vw_project_mode_name(md->mode));
    cli_json_int("width", v->view.width);
    cli_json_int("height", v->view.height);
    cli_json_int("channels", channels);
    cli_json_timings(t);
    cli_json_seconds("total_seconds",
                     t->load + t->prep + t->classify + t->encode + t->render + t->write);
    cli_json_key("thresholds");
    fputs(thresholds, stdout);
    cli_json_end();
}

/* The image format follows the name's extension: one that cannot hold
 * this one picture is a usage error, found before any work. */
static int check_format(const char *output)
{
    const char *dot = strrchr(output, '.');
    if (dot && strchr(dot, '/'))
        dot = NULL;
    if ((!dot || !dot[1]) && cli_output_in_place(output))
        return CLI_OK; /* stdout, a device, a pipe: PNG */
    if (!dot || !dot[1])
        return cli_usage_error(CMD, "-o %s: the extension chooses the format: give a name "
                               "ending in .png (or .tif, .jpg, .exr ... with OpenImageIO)",
                               output);
    if (strcasecmp(dot, ".gif") == 0)
        return cli_usage_error(CMD, "-o %s: render writes one image and a GIF is written as "
                               "an animation: write %.*s.png, or use voxwarp rotate -o %s "
                               "for an animated GIF of a turn", output, (int)(dot - output),
                               output, output);
    return CLI_OK;
}

int cmd_render(int argc, char **argv)
{
    render_args ra = { NULL, 0 };
    cli_view v;
    cli_view_init(&v);
    v.cmd = CMD;
    cli_pipeline *p = cli_pipeline_new();
    if (!p)
        return cli_fail(CMD, "out of memory");
    cli_pipeline_set_cmd(p, CMD);
    cli_modes md;
    cli_modes_init(&md, CMD);
    cli_movie mv;
    cli_movie_init(&mv, CMD);
    cli_group g[16];
    int ng = cli_pipeline_groups(p, g, 12);
    ng += cli_view_groups(&v, g + ng, 15 - ng);
    ng += cli_modes_groups(&md, g + ng, 15 - ng);
    ng += cli_movie_groups(&mv, 1, g + ng, 15 - ng);
    g[ng++] = (cli_group){ "Output", render_own_opts, render_own_handle, &ra };
    char *pos[1];
    int npos, want_help, rc;
    rc = cli_parse(CMD, argc, argv, g, ng, pos, 1, &npos, &want_help);
    if (rc || want_help) {
        if (want_help)
            help(g, ng);
        cli_pipeline_free(p);
        return rc;
    }
    if (npos != 1 || !ra.output) {
        cli_pipeline_free(p);
        return cli_usage_error(CMD, npos != 1 ? "expected one input file; see --help"
                                              : "no output: give -o FILE.png");
    }
    if (ra.json && strcmp(ra.output, "-") == 0) {
        cli_pipeline_free(p);
        return cli_usage_error(CMD, "--json cannot share stdout with the image of -o -");
    }

    if (mv.turn)
        cli_movie_view(&mv, &v.view, mv.angle);
    /* an output that cannot be written is found now, not after the work */
    if ((rc = cli_movie_check(&mv, 0, 0)) || (rc = cli_modes_check(&md)) ||
        (rc = check_format(ra.output)) ||
        (rc = cli_output_check(CMD, ra.output, 0))) {
        cli_pipeline_free(p);
        return rc;
    }
    vw_ctx *ctx = cli_ctx_new(CMD);
    if (!ctx) {
        cli_pipeline_free(p);
        return CLI_FAIL;
    }
    cli_install_signals(ctx);
    vw_ctx_set_threads(ctx, v.ropts.render.threads);
    cli_timings t;
    memset(&t, 0, sizeof t);
    vw_classified *cv = NULL;
    vw_rle *rle = NULL;
    vw_renderer *r = NULL;
    vw_image *img = NULL;
    cli_painter pt;
    memset(&pt, 0, sizeof pt);
    cli_view_default_up(&v, pos[0]);
    cli_pipeline_set_up(p, v.view.up_axis, v.view.up_sign);
    if (ra.json)
        cli_pipeline_want_thresholds(p);
    int color;
    double t0;
    if (md.mode) {
        /* a projection: the prepared values, through the colormap */
        if ((rc = cli_modes_load(&md, p, ctx, pos[0], &v, &t)) != CLI_OK)
            goto done;
        color = cli_modes_channels(&md);
    } else if (v.renderer == VW_RENDERER_SHEARWARP) {
        /* the low-memory path: straight to the encodings, no dense volume */
        rc = cli_pipeline_load_rle(CMD, p, ctx, pos[0], v.ropts.render.min_opacity, &rle, &t);
        if (rc != CLI_OK)
            goto done;
        vw_rle_info(rle, NULL, NULL, &color);
        cli_pipeline_lighting(p, &v.ropts.render);
        t0 = cli_now();
        int st = vw_renderer_new_rle(ctx, &r, &v.ropts, rle);
        t.encode += cli_now() - t0;
        if (st != VW_OK) {
            rc = cli_lib_error(CMD, ctx);
            goto done;
        }
    } else {
        rc = cli_pipeline_load(CMD, p, ctx, pos[0], &cv, &t);
        if (rc != CLI_OK)
            goto done;
        color = cv->color;
        cli_pipeline_lighting(p, &v.ropts.render);
        if (vw_renderer_new(ctx, &r, v.renderer, &v.ropts, cv) != VW_OK) {
            rc = cli_lib_error(CMD, ctx);
            goto done;
        }
    }
    cli_pipeline_view_up(p, &v); /* a cache: the up axis it was made for */
    color += v.ropts.render.alpha; /* --background transparent: + alpha */
    if (vw_image_new(ctx, &img, v.view.width, v.view.height, color, 8) != VW_OK) {
        rc = cli_lib_error(CMD, ctx);
        goto done;
    }
    if ((rc = cli_painter_init(&pt, ctx, &md, &v, r, color, v.view.width, v.view.height)))
        goto done;
    t0 = cli_now();
    if (cli_paint(&pt, img, &v.view) != VW_OK) {
        rc = cli_lib_error(CMD, ctx);
        goto done;
    }
    t.render = cli_now() - t0;
    t0 = cli_now();
    if (vw_image_write(ctx, ra.output, img, NULL) != VW_OK) {
        rc = cli_lib_error(CMD, ctx);
        goto done;
    }
    t.write = cli_now() - t0;
    if (ra.json)
        print_json(&t, &v, pos[0], ra.output, color, cli_pipeline_thresholds(p), &md);
done:
    cli_painter_free(&pt);
    cli_modes_free(&md);
    vw_image_free(img);
    vw_renderer_free(r);
    vw_rle_free(rle);
    vw_classified_free(cv);
    cli_pipeline_free(p);
    cli_release_signals();
    vw_ctx_free(ctx);
    if (rc == CLI_OK && cli_signal_status())
        rc = cli_signal_status();
    return rc;
}
