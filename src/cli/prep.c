/* prep.c - voxwarp prep: run the whole precompute once and save the
 * classified volume as a .vwc cache, so render and rotate skip it. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

typedef struct prep_state {
    const char *output;
    long threads;
    int json;
} prep_state;

static const cli_opt output_opts[] = {
    { "output", "FILE.vwc", "the cache file to write (required; also -o; - for stdout)" },
    { "threads", "N", "worker threads (default: all cores)" },
    { "json", NULL, "print the summary as one JSON object" },
    { NULL, NULL, NULL },
};

static int output_handle(void *state, const char *name, const char *value)
{
    prep_state *s = state;
    if (strcmp(name, "output") == 0) {
        s->output = value;
    } else if (strcmp(name, "threads") == 0) {
        if (cli_parse_int(value, 0, 256, &s->threads))
            return cli_usage_error("prep", "--threads '%s': expected 0..256", value);
    } else if (strcmp(name, "json") == 0) {
        s->json = 1;
    }
    return 0;
}

static void help(const cli_group *groups, int n)
{
    printf("usage: voxwarp prep FILE -o OUT.vwc [options]\n"
           "\n"
           "Reads a volume, prepares it (window, blur, resampling, crop), shades it\n"
           "(Levoy eq. 2) and classifies it (eq. 3, eq. 4 or an opacity x gradient ramp),\n"
           "and saves the classified volume as a cache that render and rotate read\n"
           "without any precomputation.\n"
           "\n"
           "Values in --iso, --tissue and --opacity-ramp are data values (HU, density),\n"
           "or with a suffix: 1.5s = mean + 1.5 standard deviations, 0.4w = 40%% of the\n"
           "window.  Colors: a name (white gray red green blue yellow cyan magenta\n"
           "orange skin bone), #rrggbb or R,G,B in 0..1.\n");
    cli_print_groups(stdout, groups, n);
    printf("\nExamples:\n"
           "  voxwarp prep tests/data/ch2.nii.gz -o head.vwc\n"
           "  voxwarp prep samples/lung1_image.nrrd --preset ct-skin-bone --isotropic \\\n"
           "      -o chest.vwc\n"
           "    (samples/: made by sh scripts/fetch-samples.sh in the source tree)\n"
           "  voxwarp prep tests/data/1C3W_10.mrc --preset density-shells -o bR.vwc\n"
           "  voxwarp prep tests/data/1C3W_10.mrc --iso 1.5s:1:1:yellow \\\n"
           "      --iso 3s:0.5:1:red --color rgb -o bR-rgb.vwc\n"
           "\nExit status: 0 ok, 1 input or runtime error, 2 usage error,\n"
           "130 / 143 interrupted by SIGINT / SIGTERM (no cache is written).\n");
}

static void print_json(const prep_state *s, const char *input, const vw_classified *cv,
                       size_t visible, const char *params, const cli_timings *t)
{
    cli_cache_info ci;
    cli_cache_text(params, &ci);
    cli_json_begin("prep");
    cli_json_str("input", input);
    cli_json_str("output", s->output);
    cli_json_dims(cv->dim);
    cli_json_int("channels", cv->channels);
    cli_json_str("color", cv->channels == 3 ? "rgb" : "gray");
    cli_json_int("voxels", (long long)(cv->dim[0] * cv->dim[1] * cv->dim[2]));
    cli_json_int("visible", (long long)visible);
    cli_json_str("up", ci.up);
    cli_json_str("parameters", ci.params);
    cli_json_timings(t);
    cli_json_seconds("total_seconds", t->load + t->prep + t->classify + t->write);
    cli_json_end();
}

int cmd_prep(int argc, char **argv)
{
    prep_state s = { NULL, 0, 0 };
    cli_group groups[8];
    cli_pipeline *p = cli_pipeline_new();
    if (!p)
        return cli_fail("prep", "out of memory");
    cli_pipeline_set_cmd(p, "prep");
    groups[0] = (cli_group){ "Output", output_opts, output_handle, &s };
    int n = 1 + cli_pipeline_groups(p, groups + 1, 7);
    char *pos[1];
    int npos, want_help;
    int rc = cli_parse("prep", argc, argv, groups, n, pos, 1, &npos, &want_help);
    if (!rc && want_help) {
        help(groups, n);
        cli_pipeline_free(p);
        return CLI_OK;
    }
    if (!rc && npos != 1)
        rc = cli_usage_error("prep", "expected one input file (see voxwarp prep --help)");
    if (!rc && !s.output)
        rc = cli_usage_error("prep", "-o OUT.vwc is required");
    if (!rc && s.json && strcmp(s.output, "-") == 0)
        rc = cli_usage_error("prep", "--json cannot share stdout with the cache of -o -");
    if (!rc) /* an output that cannot be written is found now, not after the work */
        rc = cli_output_check("prep", s.output, 0);
    if (rc) {
        cli_pipeline_free(p);
        return rc;
    }
    vw_ctx *ctx = cli_ctx_new("prep");
    if (!ctx) {
        cli_pipeline_free(p);
        return CLI_FAIL;
    }
    vw_ctx_set_threads(ctx, (int)s.threads);
    cli_install_signals(ctx);
    vw_classified *cv = NULL;
    cli_timings t = { 0 };
    /* shade for the view render would show first (a .den head stands on -y) */
    cli_view v;
    cli_view_init(&v);
    cli_view_default_up(&v, pos[0]);
    cli_pipeline_set_up(p, v.view.up_axis, v.view.up_sign);
    rc = cli_pipeline_load("prep", p, ctx, pos[0], &cv, &t);
    if (!rc && vw_ctx_interrupted(ctx)) {
        /* the signal came after the last check of the precompute */
        fprintf(stderr, "voxwarp prep: interrupted\n");
        rc = cli_signal_status() ? cli_signal_status() : CLI_SIGINT;
    }
    if (!rc) {
        double t0 = cli_now();
        if (vw_cache_write(ctx, s.output, cv, cli_pipeline_params(p)))
            rc = cli_lib_error("prep", ctx);
        t.write = cli_now() - t0;
    }
    if (!rc) {
        size_t count = cv->dim[0] * cv->dim[1] * cv->dim[2];
        size_t visible = cli_classified_visible(cv);
        if (s.json) {
            print_json(&s, pos[0], cv, visible, cli_pipeline_params(p), &t);
        } else {
        /* with -o - the cache is on stdout: the summary goes to stderr */
        fprintf(strcmp(s.output, "-") ? stdout : stderr,
               "%s: %zux%zux%zu %s, %.1f%% of voxels not transparent; load %.3f s, prep "
               "%.3f s, classify %.3f s, write %.3f s\n",
               s.output, cv->dim[0], cv->dim[1], cv->dim[2], cv->color == 3 ? "rgb" : "gray",
               100.0 * (double)visible / (double)count, t.load, t.prep, t.classify, t.write);
        }
    }
    vw_classified_free(cv);
    cli_release_signals();
    vw_ctx_free(ctx);
    cli_pipeline_free(p);
    return rc;
}
