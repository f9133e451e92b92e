/* info.c - voxwarp info: what a volume file holds. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

static const char *cmd = "info";

typedef struct info_state {
    int json;
} info_state;

static const cli_opt info_opts[] = {
    { "json", NULL, "print one JSON object on stdout (for scripts)" },
    { NULL, NULL, NULL },
};

static int info_handle(void *state, const char *name, const char *value)
{
    (void)value;
    if (strcmp(name, "json") == 0)
        ((info_state *)state)->json = 1;
    return 0;
}

static void help(const cli_group *groups, int ngroups)
{
    printf("usage: voxwarp info FILE [--json] [input options]\n"
           "\n"
           "Prints a volume's format, dimensions, voxel type, spacing, physical extent\n"
           "(dimensions x spacing), origin (where voxel 0 lies, physical units: LPS\n"
           "for an oriented volume; 0 if the file gives none), min / max / mean, the\n"
           "1st / 50th / 99th percentiles, the patient frame the file gives (\"RAS\n"
           "(NIfTI sform), reordered to LPS\": voxwarp shows every oriented volume in\n"
           "LPS, and the dimensions printed are the reordered ones) and the\n"
           "orientation notes it carries (NRRD space, NIfTI qform/sform codes, MRC\n"
           "axis order).  Of a .vwc cache (voxwarp prep): dimensions, color, spacing,\n"
           "visible voxels, up axis, the parameters that made it and its sizes.\n"
           "\n"
           "Formats (the names --format takes):\n");
    for (size_t i = 0; vw_format_name(i); i++)
        printf("  %-8s %s\n", vw_format_name(i), vw_format_about(i));
    cli_print_groups(stdout, groups, ngroups);
    printf("\n"
           "Examples:\n"
           "  voxwarp info tests/data/brainsmall.den\n"
           "  voxwarp info tests/data/ch2.nii.gz --json | jq .spacing\n"
           "  voxwarp info tests/data/brainsmall.den --raw 128,128,84:u8:little:62 \\\n"
           "      --spacing 1,1,1.3\n"
           "\n"
           "Exit status: 0 success, 1 unreadable or invalid file, 2 usage error.\n");
}

static void print_json(const char *path, const vw_volume *v, const vw_stats *st, const double q[3],
                       const char *hints)
{
    double ext[3];
    for (int a = 0; a < 3; a++)
        ext[a] = (double)v->dim[a] * v->spacing[a];
    cli_json_begin(cmd);
    cli_json_str("input", path);
    cli_json_str("format", v->format);
    cli_json_dims(v->dim);
    cli_json_str("type", vw_type_name(v->type));
    cli_json_vec("spacing", v->spacing, 3);
    cli_json_vec("extent", ext, 3);
    cli_json_vec("origin", v->origin, 3);
    cli_json_int("voxels", (long long)st->count);
    cli_json_int("finite", (long long)st->finite);
    cli_json_num("min", st->min);
    cli_json_num("max", st->max);
    cli_json_num("mean", st->mean);
    cli_json_num("stddev", st->stddev);
    cli_json_num("p1", q[0]);
    cli_json_num("p50", q[1]);
    cli_json_num("p99", q[2]);
    cli_json_str("orientation", hints);
    const vw_orient *o = &v->orient;
    cli_json_key("patient_frame");
    if (o->stored[0]) {
        printf("{\"stored\": ");
        cli_json_string(o->stored);
        printf(", \"shown\": ");
        cli_json_string(o->axes);
        printf(", \"source\": ");
        cli_json_string(o->source);
        printf(", \"oblique_degrees\": ");
        printf(isfinite(o->oblique) ? "%.17g" : "null", o->oblique);
        printf("}");
    } else {
        printf("null");
    }
    cli_json_end();
}

static void print_text(const char *path, const vw_volume *v, const vw_stats *st, const double q[3],
                       const char *hints)
{
    printf("file:        %s\n", path);
    printf("format:      %s\n", v->format);
    printf("dimensions:  %zu x %zu x %zu (%zu voxels)\n", v->dim[0], v->dim[1], v->dim[2],
           st->count);
    printf("type:        %s\n", vw_type_name(v->type));
    printf("spacing:     %.6g x %.6g x %.6g\n", v->spacing[0], v->spacing[1], v->spacing[2]);
    printf("extent:      %.6g x %.6g x %.6g\n", (double)v->dim[0] * v->spacing[0],
           (double)v->dim[1] * v->spacing[1], (double)v->dim[2] * v->spacing[2]);
    printf("origin:      %.6g, %.6g, %.6g\n", v->origin[0], v->origin[1], v->origin[2]);
    printf("min / max:   %.6g / %.6g\n", st->min, st->max);
    printf("mean:        %.6g (stddev %.6g)\n", st->mean, st->stddev);
    printf("percentiles: 1%%: %.6g, 50%%: %.6g, 99%%: %.6g\n", q[0], q[1], q[2]);
    const vw_orient *o = &v->orient;
    char oblique[96] = "";
    if (o->oblique > 0)
        snprintf(oblique, sizeof oblique, ", oblique: %.3g degrees off, not rotated",
                 o->oblique);
    if (o->stored[0])
        printf("orientation: %s%s (%s%s), %s %s%s%s\n", o->oblique > 0 ? "nearest " : "",
               o->stored, o->source, oblique,
               strcmp(o->stored, o->axes) ? "reordered to" : "shown as", o->axes,
               hints[0] ? "; " : "", hints);
    else
        printf("orientation: none (voxels as stored; --view takes the axes as L, P, S)%s%s\n",
               hints[0] ? "; " : "", hints);
    if (st->finite < st->count)
        printf("non-finite:  %zu voxels (NaN or infinite, left out above)\n",
               st->count - st->finite);
}

/* A .vwc cache: what it holds and what made it. */
static int info_cache(const char *path, vw_ctx *ctx, int json)
{
    vw_classified *cv = NULL;
    char params[4096];
    struct stat sb;
    if (vw_cache_read(ctx, &cv, path, params, sizeof params))
        return cli_lib_error(cmd, ctx);
    if (stat(path, &sb) != 0)
        sb.st_size = 0;
    size_t count = cv->dim[0] * cv->dim[1] * cv->dim[2];
    size_t payload = count * ((size_t)cv->channels + 1);
    size_t visible = cli_classified_visible(cv);
    cli_cache_info ci;
    cli_cache_text(params, &ci);
    const char *up = ci.up, *desc = ci.params;
    double ext[3];
    for (int a = 0; a < 3; a++)
        ext[a] = (double)cv->dim[a] * cv->spacing[a];
    const char *color = cv->channels == 3 ? "rgb" : "gray";
    if (json) {
        cli_json_begin(cmd);
        cli_json_str("input", path);
        cli_json_str("format", "vwc");
        cli_json_dims(cv->dim);
        cli_json_int("channels", cv->channels);
        cli_json_str("color", color);
        cli_json_vec("spacing", cv->spacing, 3);
        cli_json_vec("extent", ext, 3);
        cli_json_int("voxels", (long long)count);
        cli_json_int("visible", (long long)visible);
        cli_json_str("up", up);
        cli_json_str("parameters", desc);
        cli_json_int("payload_bytes", (long long)payload);
        cli_json_int("file_bytes", (long long)sb.st_size);
        cli_json_end();
    } else {
        printf("file:        %s\n", path);
        printf("format:      vwc (classified-volume cache, made by voxwarp prep)\n");
        printf("dimensions:  %zu x %zu x %zu (%zu voxels)\n", cv->dim[0], cv->dim[1],
               cv->dim[2], count);
        printf("color:       %s (%d channel%s + opacity, 8 bits each)\n", color, cv->channels,
               cv->channels == 1 ? "" : "s");
        printf("spacing:     %.6g x %.6g x %.6g\n", cv->spacing[0], cv->spacing[1],
               cv->spacing[2]);
        printf("extent:      %.6g x %.6g x %.6g\n", ext[0], ext[1], ext[2]);
        printf("visible:     %zu voxels (%.1f%%) not transparent\n", visible,
               100.0 * (double)visible / (double)count);
        printf("up:          %s (%s)\n", up,
               ci.recorded ? "the default view's up axis; the shading was made for it"
                        : "not recorded: a cache of an older voxwarp");
        printf("parameters:  %s\n", desc[0] ? desc : "(none recorded)");
        printf("size:        %zu bytes of voxels, %lld bytes of file\n", payload,
               (long long)sb.st_size);
    }
    vw_classified_free(cv);
    return CLI_OK;
}

int cmd_info(int argc, char **argv)
{
    info_state is = { 0 };
    cli_input in;
    cli_input_init(&in);
    in.cmd = cmd;
    cli_group groups[4];
    groups[0] = (cli_group){ "Output", info_opts, info_handle, &is };
    int ng = 1 + cli_input_groups(&in, groups + 1, 3);
    char *pos[1];
    int npos, want_help;
    int st = cli_parse(cmd, argc, argv, groups, ng, pos, 1, &npos, &want_help);
    if (st)
        return st;
    if (want_help) {
        help(groups, ng);
        return CLI_OK;
    }
    if (npos != 1)
        return cli_usage_error(cmd, "expected one FILE (see voxwarp info --help)");
    vw_ctx *ctx = cli_ctx_new(cmd);
    if (!ctx)
        return CLI_FAIL;
    if (vw_cache_probe(pos[0])) {
        st = info_cache(pos[0], ctx, is.json);
        vw_ctx_free(ctx);
        return st;
    }
    vw_volume *v = NULL;
    vw_stats s;
    static const double p[3] = { 1, 50, 99 };
    double q[3];
    char hints[512] = "";
    in.ropts.hints = hints;
    in.ropts.hints_size = sizeof hints;
    st = cli_input_read(cmd, &in, ctx, pos[0], &v);
    if (st == CLI_OK && (vw_volume_stats(ctx, v, &s) || vw_volume_percentiles(ctx, v, p, 3, q)))
        st = cli_lib_error(cmd, ctx);
    if (st == CLI_OK) {
        if (is.json)
            print_json(pos[0], v, &s, q, hints);
        else
            print_text(pos[0], v, &s, q, hints);
    }
    vw_volume_free(v);
    vw_ctx_free(ctx);
    return st;
}
