/* input_opts.c - the "Input" option group: how to read a volume file. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

/* --format's help: the names come from the library's list of readers */
static char format_help[640];

static cli_opt input_opts[] = {
    { "format", "NAME", format_help },
    { "series", "UID", "DICOM: the SeriesInstanceUID to read from a folder of several" },
    { "channel", "N", "color slices: use channel N (1..4) instead of the luma "
                      "0.2126 R + 0.7152 G + 0.0722 B" },
    { "raw", "X,Y,Z:TYPE[:little|big][:OFFSET]",
      "headerless data: dimensions, voxel type (u8 i8 u16 i16 u32 i32 f32 f64), byte order "
      "(little), bytes to skip (0)" },
    { "spacing", "A,B,C", "voxel spacing along x, y, z, replacing the file's" },
    { "allow-outside-data", NULL, "let a NRRD or MetaImage header name a data file outside "
                                  "its folder (an absolute path or ../)" },
    { "max-memory", "SIZE", "fail early, with a message, instead of holding more than SIZE "
                            "bytes at once (e.g. 512M, 2G; 0 = no limit; default 3/4 of "
                            "physical memory)" },
    { NULL, NULL, NULL },
};

static int input_handle(void *state, const char *name, const char *value)
{
    cli_input *in = state;
    if (strcmp(name, "format") == 0) {
        if (!vw_format_canonical(value)) {
            char list[512];
            vw_format_list(list, sizeof list);
            return cli_usage_error(in->cmd, "--format '%s': unknown format (known: %s)", value,
                                   list);
        }
        in->ropts.format = value;
    } else if (strcmp(name, "raw") == 0) {
        if (vw_read_opts_parse_raw(&in->ropts, value))
            return cli_usage_error(in->cmd, "--raw '%s': expected X,Y,Z:TYPE[:little|big]"
                                   "[:OFFSET], e.g. 256,256,128:u16:big", value);
    } else if (strcmp(name, "series") == 0) {
        in->ropts.series = value;
    } else if (strcmp(name, "channel") == 0) {
        long c;
        if (cli_parse_int(value, 1, 4, &c))
            return cli_usage_error(in->cmd, "--channel '%s': expected 1..4", value);
        in->ropts.channel = (int)c;
    } else if (strcmp(name, "spacing") == 0) {
        double s[3];
        if (cli_parse_doubles(value, s, 3) || !(s[0] > 0 && s[1] > 0 && s[2] > 0))
            return cli_usage_error(in->cmd, "--spacing '%s': expected three numbers > 0, "
                                   "e.g. 1,1,2.5", value);
        memcpy(in->ropts.spacing, s, sizeof s);
        in->ropts.spacing_set = 1;
    } else if (strcmp(name, "allow-outside-data") == 0) {
        in->ropts.allow_outside = 1;
    } else if (strcmp(name, "max-memory") == 0) {
        size_t bytes;
        if (cli_parse_bytes(value, &bytes))
            return cli_usage_error(in->cmd, "--max-memory '%s': expected a size such as "
                                   "512M or 2G (0 = no limit)", value);
        cli_set_max_memory(bytes);
    }
    return 0;
}

void cli_input_init(cli_input *in)
{
    memset(in, 0, sizeof *in);
    vw_read_opts_init(&in->ropts);
    in->cmd = "";
}

int cli_input_groups(cli_input *in, cli_group *groups, int max)
{
    if (max < 1)
        return 0;
    char list[512];
    vw_format_list(list, sizeof list);
    snprintf(format_help, sizeof format_help, "force the reader: %s (default: detected from "
             "the magic bytes, then the extension; a folder, glob or %%03d pattern is a slice "
             "stack)", list);
    groups[0] = (cli_group){ "Input", input_opts, input_handle, in };
    return 1;
}

int cli_input_read(const char *cmd, cli_input *in, vw_ctx *ctx, const char *path,
                   vw_volume **out)
{
    if (vw_volume_read(ctx, out, path, &in->ropts))
        return cli_lib_error(cmd, ctx);
    return CLI_OK;
}
