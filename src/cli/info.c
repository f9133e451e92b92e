/* info.c - voxwarp info: what a volume file holds. */
#include <math.h>
#include <stdio.h>
#include <string.h>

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
           "(dimensions x spacing), min / max / mean, the 1st / 50th / 99th\n"
           "percentiles, the patient frame the file gives (\"RAS (NIfTI sform),\n"
           "reordered to LPS\": voxwarp shows every oriented volume in LPS, and the\n"
           "dimensions printed are the reordered ones) and the orientation notes it\n"
           "carries (NRRD space, NIfTI qform/sform codes, MRC axis order).\n"
           "\n"
           "Formats (the names --format takes):\n");
    for (size_t i = 0; vw_format_name(i); i++)
        printf("  %-8s %s\n", vw_format_name(i), vw_format_about(i));
    cli_print_groups(stdout, groups, ngroups);
    printf("\n"
           "Examples:\n"
           "  voxwarp info tests/data/brainsmall.den\n"
           "  voxwarp info head.nii.gz --json | jq .spacing\n"
           "  voxwarp info ct.raw --raw 512,512,200:i16:big:0 --spacing 0.7,0.7,2\n"
           "\n"
           "Exit status: 0 success, 1 unreadable or invalid file, 2 usage error.\n");
}

/* A JSON number, or null for a value JSON cannot hold. */
static void json_num(double v)
{
    if (isfinite(v))
        printf("%.17g", v);
    else
        printf("null");
}

static void json_str(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            printf("\\%c", c);
        else if (c < 0x20)
            printf("\\u%04x", c);
        else
            putchar(c);
    }
    putchar('"');
}

static void json_vec(const char *key, const double v[3])
{
    printf(", \"%s\": [", key);
    for (int a = 0; a < 3; a++) {
        if (a)
            printf(", ");
        json_num(v[a]);
    }
    printf("]");
}

static void print_json(const char *path, const vw_volume *v, const vw_stats *st, const double q[3],
                       const char *hints)
{
    double ext[3];
    for (int a = 0; a < 3; a++)
        ext[a] = (double)v->dim[a] * v->spacing[a];
    printf("{\"file\": ");
    json_str(path);
    printf(", \"format\": \"%s\", \"dims\": [%zu, %zu, %zu], \"type\": \"%s\"", v->format,
           v->dim[0], v->dim[1], v->dim[2], vw_type_name(v->type));
    json_vec("spacing", v->spacing);
    json_vec("extent", ext);
    printf(", \"voxels\": %zu, \"finite\": %zu, \"min\": ", st->count, st->finite);
    json_num(st->min);
    printf(", \"max\": ");
    json_num(st->max);
    printf(", \"mean\": ");
    json_num(st->mean);
    printf(", \"stddev\": ");
    json_num(st->stddev);
    printf(", \"p1\": ");
    json_num(q[0]);
    printf(", \"p50\": ");
    json_num(q[1]);
    printf(", \"p99\": ");
    json_num(q[2]);
    printf(", \"orientation\": ");
    json_str(hints);
    const vw_orient *o = &v->orient;
    printf(", \"patient_frame\": ");
    if (o->stored[0]) {
        printf("{\"stored\": ");
        json_str(o->stored);
        printf(", \"shown\": ");
        json_str(o->axes);
        printf(", \"source\": ");
        json_str(o->source);
        printf(", \"oblique_degrees\": ");
        json_num(o->oblique);
        printf("}");
    } else {
        printf("null");
    }
    printf("}\n");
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
