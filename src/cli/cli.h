/* cli.h - shared pieces of the voxwarp command-line tool.  The tool only
 * calls the public API (voxwarp.h); these helpers parse arguments. */
#ifndef VW_CLI_H
#define VW_CLI_H

#include <stdio.h>

#include "voxwarp.h"

/* Exit statuses (documented in --help and README). */
enum { CLI_OK = 0, CLI_FAIL = 1, CLI_USAGE = 2, CLI_SIGINT = 130, CLI_SIGTERM = 143 };

/* A subcommand: one file each, listed in main.c's table. */
typedef struct cli_command {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv); /* argv[0] is the command name */
} cli_command;

/* Option tables.  An option group is a table of options plus a handler
 * that receives each recognized option with its value (NULL when the
 * option takes none).  Handlers return 0, or CLI_USAGE after printing the
 * problem with cli_usage_error(). */
typedef struct cli_opt {
    const char *name;     /* without the leading "--" */
    const char *arg;      /* placeholder shown in help ("LO,HI"), NULL = flag */
    const char *help;
} cli_opt;

typedef int (*cli_handler)(void *state, const char *name, const char *value);

typedef struct cli_group {
    const char *title;    /* heading in --help, e.g. "Camera" */
    const cli_opt *opts;  /* terminated by an entry with name NULL */
    cli_handler handle;
    void *state;
} cli_group;

/* Parses argv[1..argc-1]: "--name VALUE", "--name=VALUE", flags, "-o X" as
 * "--output X", "-h" as "--help", "--" ends options; other words are
 * positional (at most max_pos).  Returns 0, or CLI_USAGE after printing a
 * one-line error (an unknown option lists the valid ones).  Sets *help
 * when --help was given (and stops parsing). */
int cli_parse(const char *cmd, int argc, char **argv, const cli_group *groups, int ngroups,
              char **pos, int max_pos, int *npos, int *help);

/* Prints the option tables as help text. */
void cli_print_groups(FILE *fp, const cli_group *groups, int ngroups);

/* "voxwarp CMD: message" on stderr; returns CLI_USAGE / CLI_FAIL. */
int cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int cli_fail(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Reports a library error: "voxwarp CMD: <ctx message>", returns CLI_FAIL,
 * or CLI_SIGINT / CLI_SIGTERM when the error is an interruption. */
int cli_lib_error(const char *cmd, vw_ctx *ctx);

/* Value parsers: return 0 on success, -1 if `s` is not entirely valid. */
int cli_parse_double(const char *s, double *out);
int cli_parse_int(const char *s, long lo, long hi, long *out);
/* A comma-separated list of exactly n doubles ("1,1,2"). */
int cli_parse_doubles(const char *s, double *out, int n);
/* "WxH" (also "N" for NxN). */
int cli_parse_size(const char *s, int *w, int *h);

/* Signals: after cli_install_signals(ctx), SIGINT / SIGTERM interrupt the
 * context's work; cli_signal_status() gives 130 / 143 (0 if none). */
void cli_install_signals(vw_ctx *ctx);
int cli_signal_status(void);

/* A new context with the CLI's warning handler ("voxwarp: warning: ..."). */
vw_ctx *cli_ctx_new(const char *cmd);

/* Monotonic clock in seconds. */
double cli_now(void);

/* Phase times in seconds, reported by --json. */
typedef struct cli_timings {
    double load, prep, classify, encode, render, write;
} cli_timings;

/* ---- pipeline_opts.c: input, preparation, classification and shading
 * options (--preset, --window, --iso, ...), shared by prep, render and
 * rotate. ---- */
typedef struct cli_pipeline cli_pipeline;
cli_pipeline *cli_pipeline_new(void);
void cli_pipeline_free(cli_pipeline *p);
/* Fills up to `max` option groups; returns how many. */
int cli_pipeline_groups(cli_pipeline *p, cli_group *groups, int max);
/* Reads `path` (a volume in any supported format, or a .vwc cache) and
 * makes the classified volume with the options given, recording the load,
 * prep and classify times in *t (may be NULL).  Errors are printed as
 * "voxwarp CMD: ..."; returns CLI_OK, CLI_FAIL or CLI_USAGE. */
int cli_pipeline_load(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                      vw_classified **out, cli_timings *t);

/* ---- view_opts.c: camera and renderer options (--azimuth, --size,
 * --renderer, --threads, ...), shared by render and rotate. ---- */
enum { CLI_SHEARWARP = 0, CLI_RAYCAST = 1 };
typedef struct cli_view {
    vw_view view;
    vw_render_opts ropts;
    int renderer;   /* CLI_SHEARWARP (default) or CLI_RAYCAST */
} cli_view;
void cli_view_init(cli_view *v);
int cli_view_groups(cli_view *v, cli_group *groups, int max);

/* A renderer chosen by the options: shear-warp (builds the run-length
 * encodings once) or the ray caster.  Renders any number of views. */
typedef struct cli_renderer cli_renderer;
int cli_renderer_new(const char *cmd, const cli_view *v, vw_ctx *ctx, const vw_classified *cv,
                     cli_renderer **out);
/* Renders `view` into img (width x height of the view, cv->color channels,
 * 8 bits).  Returns a vw_status. */
int cli_renderer_render(cli_renderer *r, vw_image *img, const vw_view *view);
void cli_renderer_free(cli_renderer *r);

#endif
