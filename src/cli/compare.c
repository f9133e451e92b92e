/* compare.c - voxwarp compare: how much two PNG images differ (RMSE, PSNR,
 * max difference, differing pixels), with pass/fail thresholds for
 * scripts and tests. */
#include <string.h>

#include "cli.h"

static const char *CMD = "compare";

typedef struct compare_args {
    int json;
    double min_psnr, max_rmse, threshold;
    int has_psnr, has_rmse;
} compare_args;

static const cli_opt compare_opts[] = {
    { "json", NULL, "print the metrics as one JSON object" },
    { "min-psnr", "DB", "fail (exit 1) if the PSNR is below DB decibels" },
    { "max-rmse", "V", "fail (exit 1) if the RMSE is above V (sample units, 0..255)" },
    { "threshold", "T", "count pixels with a channel differing by more than T (default 0)" },
    { NULL, NULL, NULL },
};

static int compare_handle(void *state, const char *name, const char *value)
{
    compare_args *a = state;
    if (strcmp(name, "json") == 0) {
        a->json = 1;
        return 0;
    }
    double v;
    if (cli_parse_double(value, &v) || v < 0)
        return cli_usage_error(CMD, "--%s '%s': expected a number >= 0", name, value);
    if (strcmp(name, "min-psnr") == 0) {
        a->min_psnr = v;
        a->has_psnr = 1;
    } else if (strcmp(name, "max-rmse") == 0) {
        a->max_rmse = v;
        a->has_rmse = 1;
    } else {
        a->threshold = v;
    }
    return 0;
}

static void help(const cli_group *g)
{
    printf("usage: voxwarp compare A.png B.png [--json] [--min-psnr DB] [--max-rmse V]\n"
           "                       [--threshold T]\n"
           "\n"
           "Compares two images of the same size and kind: root mean square difference\n"
           "(RMSE), peak signal-to-noise ratio (PSNR, dB; inf when identical), the largest\n"
           "difference of one sample, and the number of pixels with a channel differing\n"
           "by more than the threshold.  Values are in sample units (0..255 for 8-bit).\n");
    cli_print_groups(stdout, g, 1);
    printf("\n"
           "Exit status: 0 the thresholds are met (or none given), 1 a threshold is not\n"
           "met or an image cannot be read or the images differ in size, 2 usage error.\n"
           "\n"
           "Examples:\n"
           "  voxwarp render tests/data/brainsmall.den -o shearwarp.png\n"
           "  voxwarp render tests/data/brainsmall.den --renderer raycast -o raycast.png\n"
           "  voxwarp compare shearwarp.png raycast.png\n"
           "  voxwarp compare shearwarp.png raycast.png --min-psnr 35 --json\n"
           "  voxwarp compare shearwarp.png raycast.png --threshold 2 --max-rmse 4\n");
}

int cmd_compare(int argc, char **argv)
{
    compare_args a = { 0, 0, 0, 0, 0, 0 };
    cli_group g = { "Options", compare_opts, compare_handle, &a };
    char *pos[2];
    int npos, want_help;
    int st = cli_parse(CMD, argc, argv, &g, 1, pos, 2, &npos, &want_help);
    if (st)
        return st;
    if (want_help) {
        help(&g);
        return CLI_OK;
    }
    if (npos != 2)
        return cli_usage_error(CMD, "expected two images (A.png B.png); see --help");

    vw_ctx *ctx = cli_ctx_new(CMD);
    if (!ctx)
        return CLI_FAIL;
    vw_image *ia = NULL, *ib = NULL;
    int rc = CLI_OK;
    vw_image_diff d;
    if (vw_png_read(ctx, &ia, pos[0]) != VW_OK || vw_png_read(ctx, &ib, pos[1]) != VW_OK ||
        vw_image_compare(ctx, &d, ia, ib, a.threshold) != VW_OK) {
        rc = cli_lib_error(CMD, ctx);
        goto done;
    }
    int psnr_ok = !a.has_psnr || d.psnr >= a.min_psnr;
    int rmse_ok = !a.has_rmse || d.rmse <= a.max_rmse;
    if (a.json) {
        cli_json_begin(CMD);
        cli_json_key("inputs");
        printf("[");
        cli_json_string(pos[0]);
        printf(", ");
        cli_json_string(pos[1]);
        printf("]");
        cli_json_num("rmse", d.rmse);
        cli_json_num("psnr", d.psnr);
        cli_json_num("max_abs", d.max_abs);
        cli_json_int("differing", (long long)d.differing);
        cli_json_int("pixels", (long long)d.pixels);
        cli_json_num("threshold", a.threshold);
        cli_json_bool("pass", psnr_ok && rmse_ok);
        cli_json_end();
    } else {
        printf("rmse %.4f  psnr %.2f dB  max %.0f  differing %zu of %zu pixels (> %g)\n",
               d.rmse, d.psnr, d.max_abs, d.differing, d.pixels, a.threshold);
    }
    if (!psnr_ok)
        rc = cli_fail(CMD, "PSNR %.2f dB is below --min-psnr %g", d.psnr, a.min_psnr);
    if (!rmse_ok)
        rc = cli_fail(CMD, "RMSE %.4f is above --max-rmse %g", d.rmse, a.max_rmse);
done:
    vw_image_free(ia);
    vw_image_free(ib);
    vw_ctx_free(ctx);
    return rc;
}
