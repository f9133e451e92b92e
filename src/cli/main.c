/* main.c - voxwarp: dispatch to one subcommand per file. */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

/* Adding a command = one file defining cmd_NAME + one line here. */
static int version_handle(void *state, const char *name, const char *value)
{
    (void)name;
    (void)value;
    *(int *)state = 1; /* --json, the only option */
    return 0;
}

static int cmd_version(int argc, char **argv)
{
    static const cli_opt opts[] = {
        { "json", NULL, "print the version as one JSON object" },
        { NULL, NULL, NULL },
    };
    int json = 0;
    cli_group g = { "Options", opts, version_handle, &json };
    char *pos[1];
    int npos, help;
    int rc = cli_parse("version", argc, argv, &g, 1, pos, 0, &npos, &help);
    if (rc)
        return rc;
    if (help) {
        printf("usage: voxwarp version [--json]\n\nPrints the version (as voxwarp --version "
               "does) and, with --json, whether\nimages other than PNG can be written "
               "(OpenImageIO).\n");
        cli_print_groups(stdout, &g, 1);
        printf("\nExamples:\n  voxwarp version\n  voxwarp version --json\n");
        return CLI_OK;
    }
    if (json) {
        cli_json_begin("version");
        cli_json_str("version", vw_version());
        cli_json_bool("openimageio", vw_have_oiio());
        cli_json_end();
    } else {
        printf("voxwarp %s\n", vw_version());
    }
    return CLI_OK;
}

int cmd_prep(int argc, char **argv);
int cmd_phantom(int argc, char **argv);

int cmd_info(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_rotate(int argc, char **argv);

static const cli_command commands[] = {
    { "info", "print a volume's format, size, type, spacing and value statistics", cmd_info },
    { "version", "print the version", cmd_version },
    { "render", "render one view of a volume or cache to an image", cmd_render },
    { "compare", "compare two images (RMSE, PSNR, differing pixels)", cmd_compare },
    { "prep", "precompute a classified volume into a .vwc cache", cmd_prep },
    { "phantom", "write an analytic test volume (sphere, shells, slab, ramp, ml)", cmd_phantom },
    { "rotate", "render a rotation sequence (PNG frames or a video stream)", cmd_rotate },
};

static const size_t ncommands = sizeof commands / sizeof commands[0];

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: voxwarp COMMAND [options] [arguments]\n"
            "\n"
            "Renders surfaces from sampled 3-D data (CT, MRI, electron density maps)\n"
            "after Levoy (1988), with the shear-warp factorization (Lacroute & Levoy 1994).\n"
            "\n"
            "Commands:\n");
    for (size_t c = 0; c < ncommands; c++)
        fprintf(fp, "  %-10s %s\n", commands[c].name, commands[c].summary);
    fprintf(fp,
            "\n"
            "Run 'voxwarp COMMAND --help' (or 'voxwarp help COMMAND') for a command's\n"
            "options and examples.\n"
            "\n"
            "Exit status: 0 success, 1 input or runtime error, 2 usage error,\n"
            "128 + N stopped by signal N: 130 SIGINT, 143 SIGTERM, 129 SIGHUP ..., and\n"
            "141 stdout was a pipe that its reader closed early (SIGPIPE, e.g. voxwarp\n"
            "rotate ... -o - --raw | head -c 9).\n");
}

/* Results on stdout reach the file or pipe when the stream is flushed,
 * mostly at the end: a full disk shows up only here, after the command has
 * returned, so every command's status passes through this check.  A closed
 * pipe (with SIGPIPE caught) keeps the signal's status, silently. */
static int close_stdout(const char *cmd, int rc)
{
    int earlier = ferror(stdout);
    errno = 0;
    int e = fclose(stdout) != 0 ? (errno ? errno : EIO) : 0;
    if (!earlier && !e)
        return rc;
    if (e == EPIPE || cli_pipe_closed())
        return rc ? rc : cli_signal_status() ? cli_signal_status() : 128 + SIGPIPE;
    fprintf(stderr, "voxwarp%s%s: writing standard output: %s\n", cmd ? " " : "", cmd ? cmd : "",
            e ? strerror(e) : "write error");
    return rc ? rc : CLI_FAIL;
}

static void unknown_command(const char *arg)
{
    char name[256];
    vw_text_escape(name, sizeof name, arg);
    fprintf(stderr, "voxwarp: unknown command '%s'; commands:", name);
    for (size_t c = 0; c < ncommands; c++)
        fprintf(stderr, " %s", commands[c].name);
    fprintf(stderr, "\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return CLI_USAGE;
    }
    if (strcmp(argv[1], "help") == 0 && argc > 2) {
        /* "voxwarp help CMD" is "voxwarp CMD --help" */
        for (size_t c = 0; c < ncommands; c++)
            if (strcmp(argv[2], commands[c].name) == 0) {
                char *args[] = { argv[2], "--help", NULL };
                return close_stdout(argv[2], commands[c].run(2, args));
            }
        unknown_command(argv[2]);
        return CLI_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 ||
        strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return close_stdout(NULL, CLI_OK);
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("voxwarp %s\n", vw_version());
        return close_stdout(NULL, CLI_OK);
    }
    for (size_t c = 0; c < ncommands; c++)
        if (strcmp(argv[1], commands[c].name) == 0)
            return close_stdout(commands[c].name, commands[c].run(argc - 1, argv + 1));
    unknown_command(argv[1]);
    return CLI_USAGE;
}
