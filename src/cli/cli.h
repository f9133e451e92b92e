/* cli.h - shared pieces of the voxwarp command-line tool.  The tool only
 * calls the public API (voxwarp.h); these helpers parse arguments. */
#ifndef VW_CLI_H
#define VW_CLI_H

#include <stdint.h>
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
 * or cli_signal_status() after a signal (nothing printed after SIGPIPE:
 * the output's reader went away). */
int cli_lib_error(const char *cmd, vw_ctx *ctx);

/* Value parsers: return 0 on success, -1 if `s` is not entirely valid. */
int cli_parse_double(const char *s, double *out);
int cli_parse_int(const char *s, long lo, long hi, long *out);
/* A comma-separated list of exactly n doubles ("1,1,2"). */
int cli_parse_doubles(const char *s, double *out, int n);
/* "WxH" (also "N" for NxN). */
int cli_parse_size(const char *s, int *w, int *h);

/* Signals: after cli_install_signals(ctx), SIGHUP, SIGINT, SIGPIPE,
 * SIGALRM, SIGTERM, SIGUSR1/2, SIGXCPU and SIGXFSZ interrupt the context's
 * work; cli_signal_status() gives 128 + the signal (0 if none), the status
 * a shell shows for a process killed by it.  cli_pipe_closed(): the signal
 * was SIGPIPE (the reader of stdout went away). */
void cli_install_signals(vw_ctx *ctx);
/* Before the context is freed: later signals are still recorded (for
 * cli_signal_status) but interrupt nothing. */
void cli_release_signals(void);
int cli_signal_status(void);
int cli_pipe_closed(void);

/* A new context with the CLI's warning handler ("voxwarp: warning: ..."). */
vw_ctx *cli_ctx_new(const char *cmd);

/* Monotonic clock in seconds. */
double cli_now(void);

/* Phase times in seconds, reported by --json. */
typedef struct cli_timings {
    double load, prep, classify, encode, render, write;
} cli_timings;

/* --json, one style for every command: one object on one line of stdout,
 * {"command": "NAME", ...}, the same key for the same thing everywhere
 * ("input", "output", "dims", "width", "height", "channels", "timings",
 * "total_seconds").  cli_json_begin opens it, each field call prints
 * ", KEY: value", cli_json_end closes it.  Numbers JSON cannot hold
 * (infinity, NaN) are null. */
void cli_json_begin(const char *cmd);
void cli_json_key(const char *key);   /* ", KEY: ": the caller prints the value */
void cli_json_string(const char *s);  /* a value: the string with its escapes */
void cli_json_str(const char *key, const char *s);
void cli_json_num(const char *key, double v);
void cli_json_int(const char *key, long long v);
void cli_json_bool(const char *key, int v);
void cli_json_vec(const char *key, const double *v, int n);
void cli_json_dims(const size_t dim[3]);
/* "timings": {load, prep, classify, encode, render, write} in seconds
 * (rotate: render and write summed over its jobs). */
void cli_json_timings(const cli_timings *t);
/* A time in seconds (microseconds resolution); "total_seconds" is the
 * command's wall-clock time from loading to the last write. */
void cli_json_seconds(const char *key, double s);
void cli_json_end(void);

/* Before any long work: can a file be made in the folder of output
 * `path`?  With `create` (rotate makes the folders of its pattern) a
 * missing folder is fine if its nearest existing parent is writable.
 * Returns CLI_OK, or CLI_FAIL after a message naming the folder.  An
 * output written in place (cli_output_in_place) passes; a symbolic link
 * is checked at its target. */
int cli_output_check(const char *cmd, const char *path, int create);
/* "-" (stdout), a character device or a FIFO: written in place, not
 * replaced (so no folder is written in, and no extension is needed). */
int cli_output_in_place(const char *path);

/* How many voxels of a classified volume are not fully transparent. */
size_t cli_classified_visible(const vw_classified *cv);

/* ---- util.c: the tool's memory limit (--max-memory, in the Input
 * group).  Every context cli_ctx_new makes gets cli_max_memory(): the
 * value given, else 3/4 of physical memory; 0 = no limit. ---- */
/* "512M", "2G", "1.5G", "64K", "65536", "0"; binary units (K = 1024), an
 * optional "i" and "B" ("512MiB").  Returns 0, or -1 if invalid. */
int cli_parse_bytes(const char *s, size_t *out);
void cli_set_max_memory(size_t bytes);
size_t cli_max_memory(void);

/* ---- input_opts.c: the "Input" option group (--format, --raw,
 * --spacing), shared by info and the pipeline commands. ---- */
typedef struct cli_input {
    vw_read_opts ropts;
    const char *cmd; /* command name for option errors (cli_input_init: "") */
} cli_input;
void cli_input_init(cli_input *in);
/* Fills up to `max` option groups (one: "Input"); returns how many. */
int cli_input_groups(cli_input *in, cli_group *groups, int max);
/* Reads the volume in `path` with the options given; prints errors as
 * "voxwarp CMD: ..." and returns CLI_OK or CLI_FAIL. */
int cli_input_read(const char *cmd, cli_input *in, vw_ctx *ctx, const char *path,
                   vw_volume **out);

/* ---- pipeline_opts.c: input, preparation, classification and shading
 * options (--preset, --window, --iso, ...), shared by prep, render and
 * rotate. ---- */
typedef struct cli_pipeline cli_pipeline;
cli_pipeline *cli_pipeline_new(void);
void cli_pipeline_free(cli_pipeline *p);
/* Fills up to `max` option groups; returns how many. */
int cli_pipeline_groups(cli_pipeline *p, cli_group *groups, int max);
/* The up axis (0..2) and sign of the reference view for which the shading
 * is computed (default +z): set it to the first view's before loading, so
 * --light is where the option says in that picture. */
void cli_pipeline_set_up(cli_pipeline *p, int axis, int sign);
/* Reads `path` (a volume in any supported format, or a .vwc cache) and
 * makes the classified volume with the options given, recording the load,
 * prep and classify times in *t (may be NULL).  Errors are printed as
 * "voxwarp CMD: ..."; returns CLI_OK, CLI_FAIL or CLI_USAGE. */
int cli_pipeline_load(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                      vw_classified **out, cli_timings *t);
/* The same for the shear-warp renderer: the run-length encodings with
 * `min_opacity`, made from a volume file by the low-memory precompute
 * (vw_rle_classify: no dense classified volume; the volume is freed
 * before this returns; t->classify is preparation, classification and
 * encoding together), from a cache by vw_rle_build of its classified
 * volume (freed before this returns; t->encode). */
int cli_pipeline_load_rle(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                          double min_opacity, vw_rle **out, cli_timings *t);
/* Optional, before cli_parse: the command name for option errors, which
 * are then reported while parsing; without it they are reported by
 * cli_pipeline_load (still exit status 2, naming the option). */
void cli_pipeline_set_cmd(cli_pipeline *p, const char *cmd);
/* The parameters the last successful load used, as one line of text
 * (after loading a cache: the text stored in it); owned by p.  It starts
 * with "up=SA " (sign, axis letter: "up=-y"), the up axis of the view the
 * shading was computed for; prep stores the text in the cache, so that a
 * render of the cache is the render of the volume. */
const char *cli_pipeline_params(const cli_pipeline *p);
/* A cache's parameter text taken apart: its up axis (+z, what an older
 * voxwarp's cache was shaded for, when the text does not record one) and
 * the parameters after it (a pointer into text). */
typedef struct cli_cache_info {
    int axis, sign;     /* 0..2, +-1 */
    int recorded;       /* the text records the up axis */
    char up[3];         /* "-y" */
    const char *params;
} cli_cache_info;
void cli_cache_text(const char *text, cli_cache_info *out);
/* After a load, before making renderers: the camera mode's lights and
 * coefficients (--lighting camera, --light, --lights, the shading
 * options) into o (a baked input ignores them). */
void cli_pipeline_lighting(const cli_pipeline *p, vw_render_opts *o);
struct cli_view;
/* After a load, unless --up was given: the up axis the load was shaded
 * for (the default up of the volume file, or the one a cache carries). */
void cli_pipeline_view_up(const cli_pipeline *p, struct cli_view *v);
/* Before loading: have the load resolve the thresholds (an extra
 * statistics pass), which --verbose also prints on stderr. */
void cli_pipeline_want_thresholds(cli_pipeline *p);
/* The last load's thresholds as a JSON object in data units ({"window":
 * [lo, hi], "mean", "stddev", "iso": [...], "tissue": [...],
 * "opacity_ramp": [[x, a], ...]}), or "null" (a cache, or not wanted);
 * owned by p. */
const char *cli_pipeline_thresholds(const cli_pipeline *p);

/* cli_pipeline_load, and where the classified volume lies: the physical
 * position of its voxel 0 (the volume's origin, moved by --crop; 0 for a
 * cache, which keeps no origin).  For the volumes merge_opts.c places. */
int cli_pipeline_load_placed(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                             vw_classified **out, double origin[3]);
/* A color name (white, red, bone, ...), #rrggbb / rrggbb, or R,G,B in
 * 0..1; 0, or -1 if invalid. */
int cli_parse_color(const char *s, double c[3]);

/* ---- merge_opts.c: the "Merging" group (--overlay, --atoms, --mesh),
 * part of the pipeline's groups; cli_pipeline_load applies it to the
 * classified volume before the encodings. ---- */
typedef struct cli_merge cli_merge;
cli_merge *cli_merge_new(void);
void cli_merge_free(cli_merge *m);
void cli_merge_set_cmd(cli_merge *m, const char *cmd);
cli_group cli_merge_group(cli_merge *m);
/* Something to merge was given (or a bad merge option, reported by
 * cli_merge_apply). */
int cli_merge_active(const cli_merge *m);
/* Appends " overlay=... atoms=... mesh=..." to the NUL-terminated buf. */
void cli_merge_describe(const cli_merge *m, char *buf, size_t size);
/* Merges every overlay, the atoms and the meshes into *cv, whose grid is
 * `grid`; `par` the main volume's parameters (their shading lights the
 * geometry), up_axis / up_sign the reference view's up. */
int cli_merge_apply(const char *cmd, cli_merge *m, vw_ctx *ctx, const vw_params *par,
                    const vw_grid *grid, int up_axis, int up_sign, vw_classified **cv);
/* For the projection modes (modes.c): the volume in `path` prepared by
 * the preparation options (window, blur, crop, resampling; a --preset's
 * window) into f1 in 0..1, the values a projection shows.  A cache, or a
 * classification or shading option, is a usage error naming `why` (e.g.
 * "--mode mip"). */
int cli_pipeline_load_prepared(const char *cmd, cli_pipeline *p, vw_ctx *ctx, const char *path,
                               const char *why, vw_volume **out, cli_timings *t);

/* ---- combine_opts.c: the "Regions" group (--part, --part-region,
 * --label-map, --color-table, --carve, --keep, --mask, --probability), part of the pipeline's groups;
 * cli_pipeline_load applies it to the classified volume after merging,
 * before the encodings. ---- */
typedef struct cli_combine cli_combine;
cli_combine *cli_combine_new(void);
void cli_combine_free(cli_combine *c);
void cli_combine_set_cmd(cli_combine *c, const char *cmd);
cli_group cli_combine_group(cli_combine *c);
/* Something to combine was given (or a bad option, reported by
 * cli_combine_apply). */
int cli_combine_active(const cli_combine *c);
/* Appends " part=... carve=... keep=... probability=..." to buf. */
void cli_combine_describe(const cli_combine *c, char *buf, size_t size);
/* The label map, the parts, then the carving, then the probability
 * applied to *cv, whose grid is `grid` (where the masks, labels and
 * probabilities are placed); par shades the labels' surfaces.  par NULL:
 * a cache, whose grid has no origin (the masks are taken to start where
 * it starts) and whose labels get the default shading. */
int cli_combine_apply(const char *cmd, cli_combine *c, vw_ctx *ctx, const vw_params *par,
                      const vw_grid *grid, vw_classified **cv);
/* --crop without --crop-reframe: o's crop box (o NULL or without a crop:
 * none) kept in the whole volume's frame, as the last step of
 * cli_combine_apply (the voxels outside it transparent); spacing is the
 * input volume's. */
void cli_combine_crop(cli_combine *c, const vw_prep_opts *o, const double spacing[3]);
/* --label-normals intensity was given: cli_combine_apply then needs the
 * input volume's data, given by cli_combine_set_intensity (NULL: none, a
 * cache), kept until then. */
int cli_combine_wants_intensity(const cli_combine *c);
void cli_combine_set_intensity(cli_combine *c, const vw_volume *vol);

/* ---- view_opts.c: camera and renderer options (--azimuth, --size,
 * --renderer, --threads, ...), shared by render and rotate. ---- */
typedef struct cli_view {
    vw_view view;
    vw_renderer_kind renderer; /* VW_RENDERER_SHEARWARP (default) or _RAYCAST */
    vw_renderer_opts ropts;    /* the options of vw_renderer_new */
    const char *cmd; /* command name for option errors (cli_view_init: "") */
    int up_given;   /* --up was given (else the default up axis applies) */
    int named_view; /* --view: 1 + its index in view_opts.c's table, 0 = none */
} cli_view;
void cli_view_init(cli_view *v);
int cli_view_groups(cli_view *v, cli_group *groups, int max);
/* Unless --up was given, sets the up axis that shows the volume in `path`
 * upright: +z, or -y for VolPack .den files.  Call after parsing. */
void cli_view_default_up(cli_view *v, const char *path);

/* ---- modes.c: projection modes, colormaps, antialiasing (render,
 * rotate) ---- */
typedef struct cli_modes {
    vw_project_mode mode;  /* 0: composite (the classification) */
    const char *colormap;  /* --colormap, NULL = gray */
    int antialias;         /* N: N x N larger, box-filtered down (1 = none) */
    const char *cmd;
    /* made by cli_modes_load for a projection mode: */
    vw_colormap *cmap;     /* read-only, shared by the painters */
    vw_projector *proj;    /* shear-warp: the encodings, shared */
    vw_volume *f1;         /* ray caster: the prepared values, shared */
} cli_modes;
void cli_modes_init(cli_modes *m, const char *cmd);
int cli_modes_groups(cli_modes *m, cli_group *groups, int max);
/* For a projection mode: the colormap, then the prepared values of `path`
 * (cli_pipeline_load_prepared), then for shear-warp the projector (the
 * values freed).  Composite: nothing.
 * Returns a CLI status, the error printed. */
int cli_modes_load(cli_modes *m, cli_pipeline *p, vw_ctx *ctx, const char *path,
                   const cli_view *v, cli_timings *t);
/* Option combinations: --colormap without a projection mode. */
int cli_modes_check(const cli_modes *m);
/* Channels of a projection's images (the colormap's), 0 for composite. */
int cli_modes_channels(const cli_modes *m);
void cli_modes_free(cli_modes *m);

/* One thread's frame maker: a composite through its vw_renderer (rdr), or
 * a projection (its own projector over the shared encodings, or the ray
 * caster over the shared values) through the colormap; with --antialias N
 * rendered N x N larger (pan scaled too) and reduced by vw_image_reduce. */
typedef struct cli_painter {
    vw_ctx *ctx;
    const cli_modes *m;
    const cli_view *v;
    vw_renderer *rdr;
    vw_projector *proj;
    vw_image *big;
    vw_volume *planes[2]; /* a projection's value and coverage */
    float *value, *cov;   /* their samples */
} cli_painter;
/* A CLI status, the error printed.  width x height: the output's size;
 * channels: its channels. */
int cli_painter_init(cli_painter *pt, vw_ctx *ctx, const cli_modes *m, const cli_view *v,
                     vw_renderer *rdr, int channels, int width, int height);
/* Renders `view` into out (width x height); a library status (the
 * message in pt->ctx). */
int cli_paint(cli_painter *pt, vw_image *out, const vw_view *view);
void cli_painter_free(cli_painter *pt);

/* ---- movie.c: rock, bounce, constant step, camera-frame turns (rotate;
 * render's --turn) ---- */
typedef struct cli_movie {
    double rock;      /* --rock DEG: the swing, 0 = none */
    int bounce;       /* --bounce */
    double step;      /* --step DEG per frame, 0 = the period over the frames */
    int turn;         /* --turn given: angles are vw_view.turn about axis */
    double axis[3];   /* camera-frame axis of --turn */
    double angle;     /* render: --turn-angle */
    int have_angle;
    const char *cmd;
} cli_movie;
void cli_movie_init(cli_movie *m, const char *cmd);
/* render = 1: --turn, --turn-angle; 0: rotate's --rock ... --turn. */
int cli_movie_groups(cli_movie *m, int render, cli_group *groups, int max);
/* Option combinations (have_to: --to given; have_axis: --axis given). */
int cli_movie_check(const cli_movie *m, int have_to, int have_axis);
/* The angle of frame k of n (see movie.c); without rock, bounce or step
 * exactly cli_frame_angle. */
double cli_movie_angle(const cli_movie *m, double from, double to, long n, long k);
/* Puts a sequence's angle into the view: view->turn (about the --turn
 * axis) or the azimuth. */
void cli_movie_view(const cli_movie *m, vw_view *view, double angle);
/* "yaw" (camera y), "pitch" (x), "roll" (z) or "X,Y,Z" (nonzero). 0 or -1. */
int cli_parse_turn_axis(const char *s, double axis[3]);

/* ---- frames.c: rotation sequences (rotate) ---- */
/* Checks an output name pattern: exactly one frame-number field %d, %Nd or
 * %0Nd (and any number of "%%").  Returns 0, or -1 with a reason in why. */
int cli_frame_pattern_check(const char *pattern, char *why, size_t n);
/* The name of frame k (a checked pattern); -1 if it does not fit in n. */
int cli_frame_name(char *buf, size_t n, const char *pattern, long k);
/* Parses --frame-range "I:J" (frames I .. J-1, like a Python slice), "I:"
 * (to the end), ":J", "I" (one frame) or "P/Q" (piece P of Q, P from 0:
 * frames P*N/Q .. (P+1)*N/Q - 1, so Q pieces tile the sequence), for a
 * sequence of N = `frames` frames; J beyond the end is clamped so
 * fixed-size pieces split any sequence.  Returns 0, or -1 if the range is
 * malformed or empty; a piece P/Q may be empty (*first == *end: Q is more
 * than the frame count), which is 0. */
int cli_parse_frame_range(const char *s, long frames, long *first, long *end);
/* The azimuth of frame k of n in equal steps from `from` toward `to`, the
 * end excluded (a closed loop): from + (to - from) * k / n.  rotate and the
 * tests use this one expression, so frame k matches `render --azimuth`. */
double cli_frame_angle(double from, double to, long n, long k);

/* The frame scheduler: frames [first, end) are dealt in order to `workers`
 * threads.  frame(user, worker, k) renders (and for files writes) frame k;
 * when `ordered`, emit(user, worker, k) is then called in frame order, one
 * at a time (streams to stdout).  done(user, count) is called after each
 * finished frame, serialized.  stop(user) is polled before each frame: once
 * it returns nonzero no new frame starts, the frames in flight finish.
 * Returns 0, or the first nonzero status a callback returned. */
typedef struct cli_schedule {
    long first, end;
    int workers;
    int ordered;
    void *user;
    int (*frame)(void *user, int worker, long k);
    int (*emit)(void *user, int worker, long k);   /* NULL unless ordered */
    void (*done)(void *user, long count);          /* may be NULL */
    int (*stop)(void *user);                       /* may be NULL */
} cli_schedule;
int cli_schedule_run(const cli_schedule *s);
/* After the frame files of a sequence were written without a fsync each
 * (vw_ctx_set_file_sync(ctx, 0)): one fsync of frame `first`'s folder
 * (vw_sync_dir).  CLI_OK, or CLI_FAIL after a message. */
int cli_frames_sync(const char *cmd, vw_ctx *ctx, const char *pattern, long first);

/* ---- stream.c: raw and YUV4MPEG2 frame streams (rotate -o -) ---- */
enum { CLI_STREAM_RAW = 1, CLI_STREAM_Y4M = 2 };
typedef struct cli_stream {
    int kind;           /* CLI_STREAM_RAW or CLI_STREAM_Y4M */
    int width, height;
    int channels;       /* raw: bytes per pixel written, 1 gray, 3 rgb24, 4 rgba */
    int chroma;         /* y4m: 420 (C420jpeg) or 444 */
    int fps_num, fps_den; /* y4m frame rate */
} cli_stream;
/* Bytes of one frame record (y4m: including its "FRAME\n" line). */
size_t cli_stream_frame_bytes(const cli_stream *s);
/* Writes the stream header (y4m), nothing for raw.  0 or -1 (errno). */
int cli_stream_header(const cli_stream *s, FILE *fp);
/* Converts an 8-bit image (1 gray or 3 RGB channels, any stride, size
 * s->width x s->height) into one frame record of cli_stream_frame_bytes. */
void cli_stream_convert(const cli_stream *s, const vw_image *img, uint8_t *rec);
/* "30", "25", "30000/1001" -> num/den.  0 or -1. */
int cli_parse_fps(const char *s, int *num, int *den);

/* ---- progress.c: the progress line on stderr ---- */
typedef struct cli_progress {
    int on;             /* print at all (stderr is a terminal, no --quiet) */
    const char *cmd;
    long total;
    double start, last;
} cli_progress;
/* on: show the line (callers pass !quiet && isatty(2)). */
void cli_progress_start(cli_progress *p, const char *cmd, long total, int on);
/* `done` frames finished: redraws "done/total, fps, time left" at most
 * ten times a second (and always for the last frame). */
void cli_progress_update(cli_progress *p, long done);
/* Ends the line (newline) if anything was drawn. */
void cli_progress_end(cli_progress *p);

#endif
