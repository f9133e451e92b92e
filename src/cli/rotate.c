/* rotate.c - voxwarp rotate: a rotation sequence from one precomputed volume.
 *
 * The paper's section 5.1: colors and opacities are computed once, then
 * only the direction of the rays changes.  So: load (or read a .vwc cache)
 * and classify once, build the run-length encodings once, then render N
 * views in equal steps of azimuth (the end angle excluded, so the sequence
 * loops).
 *
 * With shear-warp the volume goes straight to the encodings
 * (vw_rle_classify): the dense classified volume is never made.
 *
 * Parallelism is frame-parallel (frames.c): each of --jobs worker threads
 * has its own context, renderer (vw_renderer) and image, renders whole
 * frames single-threaded and encodes them itself.  Measured on a 2-core
 * machine, this beats rendering each frame with all threads and encoding
 * it afterwards, because PNG compression then overlaps rendering.  The
 * encodings are shared read-only.
 *
 * Frame k is rendered exactly as `voxwarp render --azimuth A` renders it
 * (same view, same options, same renderer call; images are bit-identical
 * for any thread count), with A = cli_frame_angle(from, to, N, k). */
#include "cli.h"

#include <errno.h>
#include <limits.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *CMD = "rotate";

typedef struct rotate_opts {
    const char *output;
    long frames;
    int axis;            /* -1: the view's up axis, else 0/1/2 */
    double from, to;
    int have_from, have_to;
    const char *range;
    int png_level;
    int raw, y4m;
    int pix_channels;    /* raw: 0 = as rendered */
    int chroma;
    int fps_num, fps_den;
    long jobs;
    int json, quiet, list;
    int kind;            /* OUT_* (set by check_output) */
} rotate_opts;

enum {
    OUT_PNG,    /* a PNG per frame (vw_png_write, --png-level) */
    OUT_IMAGE,  /* another format per frame, by extension (OpenImageIO) */
    OUT_GIF,    /* one animated GIF (OpenImageIO) */
    OUT_STREAM  /* raw or y4m on stdout */
};

static const cli_opt rotate_table[] = {
    { "output", "PATTERN", "frame files, e.g. 'frames/head_%04d.png' (-o); '-' = stdout" },
    { "frames", "N", "number of frames (36); equal steps, the end angle excluded" },
    { "axis", "up|x|y|z", "turn about the view's up axis (default) or a volume axis" },
    { "from", "DEG", "azimuth of frame 0 (default: --azimuth, 0)" },
    { "to", "DEG", "end azimuth, excluded (default: --from + 360)" },
    { "frame-range", "I:J|P/Q", "only frames I..J-1 (J clamped to N), or piece P of Q (from 0; "
                                        "with Q > N some pieces are empty: exit 0, nothing "
                                        "written)" },
    { "png-level", "0..9", "zlib level of the PNGs through libpng (default: faster settings, as render)" },
    { "raw", NULL, "with -o -: raw frames back to back on stdout" },
    { "pix-fmt", "gray|rgb24|rgba", "--raw pixel format (default: gray or rgb24 as rendered, "
                                    "rgba with --background transparent)" },
    { "y4m", NULL, "with -o -: a YUV4MPEG2 stream on stdout (BT.601, 4:2:0)" },
    { "chroma", "420|444", "--y4m chroma subsampling (420)" },
    { "fps", "N[/D]", "frame rate of --y4m and of an animated .gif (30)" },
    { "jobs", "N", "frames rendered at once, one thread each (default: the thread count; "
                   "twice that for files)" },
    { "list", NULL, "print 'frame azimuth file' per frame and exit (no rendering)" },
    { "json", NULL, "print a summary (timings, fps, size, memory) on stdout" },
    { "quiet", NULL, "no progress line" },
    { NULL, NULL, NULL }
};

static int bad_value(const char *name, const char *value, const char *want)
{
    return cli_usage_error(CMD, "--%s '%s': expected %s", name, value, want);
}

static int rotate_handle(void *state, const char *name, const char *value)
{
    rotate_opts *o = state;
    long n;
    if (!strcmp(name, "output")) {
        o->output = value;
    } else if (!strcmp(name, "frames")) {
        if (cli_parse_int(value, 1, 1000000, &o->frames))
            return bad_value(name, value, "a whole number 1..1000000");
    } else if (!strcmp(name, "axis")) {
        static const char *axes[] = { "x", "y", "z" };
        o->axis = -2;
        if (!strcmp(value, "up"))
            o->axis = -1;
        for (int a = 0; a < 3; a++)
            if (!strcmp(value, axes[a]))
                o->axis = a;
        if (o->axis == -2)
            return bad_value(name, value, "one of up, x, y, z");
    } else if (!strcmp(name, "from") || !strcmp(name, "to")) {
        double *d = name[0] == 'f' ? &o->from : &o->to;
        if (cli_parse_double(value, d))
            return bad_value(name, value, "an angle in degrees");
        *(name[0] == 'f' ? &o->have_from : &o->have_to) = 1;
    } else if (!strcmp(name, "frame-range")) {
        o->range = value;
    } else if (!strcmp(name, "png-level")) {
        if (cli_parse_int(value, 0, 9, &n))
            return bad_value(name, value, "a zlib level 0..9");
        o->png_level = (int)n;
    } else if (!strcmp(name, "raw")) {
        o->raw = 1;
    } else if (!strcmp(name, "y4m")) {
        o->y4m = 1;
    } else if (!strcmp(name, "pix-fmt")) {
        o->pix_channels = !strcmp(value, "gray") ? 1 : !strcmp(value, "rgb24") ? 3
                        : !strcmp(value, "rgba") ? 4 : 0;
        if (!o->pix_channels)
            return bad_value(name, value, "one of gray, rgb24, rgba");
    } else if (!strcmp(name, "chroma")) {
        if (strcmp(value, "420") && strcmp(value, "444"))
            return bad_value(name, value, "420 or 444");
        o->chroma = atoi(value);
    } else if (!strcmp(name, "fps")) {
        if (cli_parse_fps(value, &o->fps_num, &o->fps_den))
            return bad_value(name, value, "frames per second N or N/D (30, 30000/1001)");
    } else if (!strcmp(name, "jobs")) {
        if (cli_parse_int(value, 1, 256, &o->jobs))
            return bad_value(name, value, "a whole number 1..256");
    } else if (!strcmp(name, "list")) {
        o->list = 1;
    } else if (!strcmp(name, "json")) {
        o->json = 1;
    } else if (!strcmp(name, "quiet")) {
        o->quiet = 1;
    }
    return 0;
}

static void usage(FILE *fp, const cli_group *groups, int ngroups)
{
    fprintf(fp,
            "usage: voxwarp rotate FILE|CACHE -o PATTERN.png --frames N [options]\n"
            "       voxwarp rotate FILE|CACHE -o - --raw|--y4m --frames N [options]\n"
            "\n"
            "Renders a rotation sequence: the volume is read and classified once (or a\n"
            ".vwc cache from 'voxwarp prep' is loaded), then N views are rendered in\n"
            "equal steps of azimuth from --from to --to, the end excluded so that the\n"
            "sequence loops.  Frame k is byte for byte the image of\n"
            "'voxwarp render --azimuth A' with the same options, where\n"
            "A = from + (to - from) * k / N (printed by --list).  Frames are rendered\n"
            "and encoded in parallel, one frame per thread (--jobs).  --rock, --bounce,\n"
            "--step and --turn make other sequences (--list prints their angles; with\n"
            "--turn frame k is 'voxwarp render --turn AXIS --turn-angle A').\n");
    cli_print_groups(fp, groups, ngroups);
    fprintf(fp,
            "\n"
            "Output:\n"
            "  PNG frames are written atomically (temporary file + rename); the folder\n"
            "  of the pattern is created.  With -o - only frame data goes to stdout: raw\n"
            "  gray, rgb24 or rgba frames with no header (--raw), or a YUV4MPEG2 stream\n"
            "  (--y4m: C420jpeg, or C444 with --chroma 444; ITU-R BT.601 limited range,\n"
            "  Y = 16 + (66 R + 129 G + 25 B + 128) / 256).  Messages always go to\n"
            "  stderr; the progress line only when stderr is a terminal.\n"
            "\n"
            "Examples:\n"
            "  voxwarp rotate tests/data/brainsmall.den --preset mri-head --frames 24 \\\n"
            "      -o 'frames/head_%%04d.png'\n"
            "  voxwarp rotate tests/data/ch2.nii.gz --preset mri-head --size 512x512 \\\n"
            "      --frames 12 --png-level 1 -o 'spin/f_%%03d.png' --json\n"
            "  voxwarp prep tests/data/ch2.nii.gz --preset mri-head -o head.vwc\n"
            "  voxwarp rotate head.vwc --frames 20 --axis x --from -90 --to 90 \\\n"
            "      -o 'nod/f_%%04d.png'\n"
            "  voxwarp rotate head.vwc --frames 360 -o - --y4m | \\\n"
            "      ffmpeg -i - -c:v libx264 spin.mp4\n"
            "  voxwarp rotate head.vwc --frames 360 -o - --raw --pix-fmt rgb24 \\\n"
            "      --size 512x512 | \\\n"
            "      ffmpeg -f rawvideo -pixel_format rgb24 -video_size 512x512 -framerate 30 \\\n"
            "      -i - -c:v libx264 -pix_fmt yuv420p spin.mp4\n"
            "  voxwarp rotate tests/data/ch2.nii.gz --mode average --rock 60 --frames 12 \\\n"
            "      --size 128 -o 'rock/f_%%02d.png'\n"
            "  voxwarp rotate head.vwc --turn pitch --frames 12 -o 'tumble/f_%%02d.png'\n"
            "  seq 0 3 | xargs -P 4 -I{} voxwarp rotate head.vwc --frames 360 \\\n"
            "      --frame-range {}/4 -o 'f_%%04d.png'     # 4 pieces, 4 processes\n"
            "\n"
            "Exit status: 0 success, 1 input or runtime error, 2 usage error,\n"
            "128 + N stopped by signal N: 130 SIGINT, 143 SIGTERM, 129 SIGHUP ... (after\n"
            "the frames in flight are written; no partial file remains), 141 with -o -:\n"
            "the program reading the stream closed it early (SIGPIPE; e.g. | head -c N).\n");
}

/* ---- the run ---- */

typedef struct worker {
    vw_ctx *ctx;
    vw_renderer *rdr;
    vw_image *img;
    vw_image *rec;       /* stream record: rec_bytes bytes in rec->data */
    cli_painter pt;      /* the frame maker over rdr, or a projection (modes.c) */
    double render_s, write_s;
} worker;

typedef struct rotate_run {
    const rotate_opts *o;
    cli_view *v;
    cli_modes *md;           /* projection mode, colormap, antialiasing */
    const cli_movie *mv;     /* rock, bounce, step, turn (movie.c) */
    vw_ctx *ctx;
    const vw_classified *cv; /* the ray caster's input (NULL for shear-warp) */
    vw_rle *rle;             /* shear-warp's input */
    int color;               /* channels of the images */
    worker *w;
    int nworkers;
    cli_stream stream;
    int streaming;       /* OUT_STREAM */
    size_t rec_bytes;
    vw_gif *gif;
    cli_progress progress;
    long written;
    atomic_int failed; /* a frame failed: its message is printed */
} rotate_run;

/* The jobs in flight when the disk fills up all fail, for one reason: the
 * first failure is reported, the others only stop. */
static int frame_error(rotate_run *r, vw_ctx *ctx)
{
    return atomic_exchange(&r->failed, 1) ? CLI_FAIL : cli_lib_error(CMD, ctx);
}

static int render_frame(void *user, int wi, long k)
{
    rotate_run *r = user;
    worker *w = &r->w[wi];
    vw_view view = r->v->view;
    cli_movie_view(r->mv, &view, cli_movie_angle(r->mv, r->o->from, r->o->to, r->o->frames, k));
    double t0 = cli_now();
    int st = cli_paint(&w->pt, w->img, &view);
    double t1 = cli_now();
    w->render_s += t1 - t0;
    if (st)
        return frame_error(r, w->ctx);
    if (r->o->kind == OUT_STREAM) {
        cli_stream_convert(&r->stream, w->img, w->rec->data);
    } else if (r->o->kind != OUT_GIF) {
        char name[4096];
        if (cli_frame_name(name, sizeof name, r->o->output, k))
            return cli_fail(CMD, "frame %ld: file name too long", k);
        if (r->o->kind == OUT_PNG ? vw_png_write(w->ctx, name, w->img, r->o->png_level)
                                  : vw_image_write(w->ctx, name, w->img, NULL))
            return frame_error(r, w->ctx);
    }
    w->write_s += cli_now() - t1;
    return 0;
}

static int emit_frame(void *user, int wi, long k)
{
    rotate_run *r = user;
    worker *w = &r->w[wi];
    double t0 = cli_now();
    if (r->gif) {
        /* the GIF writer's context is used by one emitting thread at a time */
        if (vw_gif_add(r->gif, w->img))
            return frame_error(r, r->ctx);
    } else if (fwrite(w->rec->data, 1, r->rec_bytes, stdout) != r->rec_bytes) {
        return cli_fail(CMD, "frame %ld: writing to stdout: %s", k, strerror(errno));
    }
    w->write_s += cli_now() - t0;
    return 0;
}

static void frame_done(void *user, long count)
{
    rotate_run *r = user;
    r->written = count;
    cli_progress_update(&r->progress, count);
}

static int stop_requested(void *user)
{
    rotate_run *r = user;
    return cli_signal_status() != 0 || vw_ctx_interrupted(r->ctx);
}

/* Creates the folder of the frame files ("frames/" in frames/f_%04d.png). */
static int make_folder(const char *pattern)
{
    char dir[4096];
    const char *slash = strrchr(pattern, '/');
    if (!slash || slash == pattern || (size_t)(slash - pattern) >= sizeof dir)
        return 0;
    memcpy(dir, pattern, (size_t)(slash - pattern));
    dir[slash - pattern] = 0;
    if (strchr(dir, '%'))
        return 0; /* a folder per frame: left to the user */
    for (char *p = dir + 1;; p++) {
        if (*p == '/' || *p == 0) {
            char c = *p;
            *p = 0;
            if (mkdir(dir, 0777) != 0 && errno != EEXIST)
                return cli_fail(CMD, "creating folder %s: %s", dir, strerror(errno));
            *p = c;
            if (!c)
                break;
        }
    }
    return 0;
}

static int workers_new(rotate_run *r, int threads_per_job)
{
    r->w = calloc((size_t)r->nworkers, sizeof *r->w);
    if (!r->w)
        return cli_fail(CMD, "out of memory");
    for (int i = 0; i < r->nworkers; i++) {
        worker *w = &r->w[i];
        w->ctx = cli_ctx_new(CMD);
        if (!w->ctx)
            return CLI_FAIL;
        /* --max-memory is the process's: every job charges the run's budget */
        vw_ctx_share_memory(w->ctx, r->ctx);
        vw_ctx_set_threads(w->ctx, threads_per_job);
        /* frame files: no fsync each (measured: the largest cost of writing
         * after the encoding), one fsync of the folder at the end */
        vw_ctx_set_file_sync(w->ctx, 0);
        /* the renderer render makes, shear-warp over the one shared
         * run-length encoding */
        int st = r->md->mode ? VW_OK
                 : r->rle    ? vw_renderer_new_rle(w->ctx, &w->rdr, &r->v->ropts, r->rle)
                             : vw_renderer_new(w->ctx, &w->rdr, r->v->renderer, &r->v->ropts,
                                               r->cv);
        if (st != VW_OK ||
            vw_image_new(w->ctx, &w->img, r->v->view.width, r->v->view.height, r->color, 8))
            return cli_lib_error(CMD, w->ctx);
        int rc = cli_painter_init(&w->pt, w->ctx, r->md, r->v, w->rdr, r->color,
                                  r->v->view.width, r->v->view.height);
        if (rc)
            return rc;
        /* the record is a byte buffer; as a one-channel image it is
         * allocated through the context, so the budget counts it */
        size_t width = r->rec_bytes < 65536 ? r->rec_bytes : 65536;
        size_t rows = width ? (r->rec_bytes + width - 1) / width : 0;
        if (r->streaming && rows > INT_MAX)
            return cli_fail(CMD, "a frame of %zu bytes is too large", r->rec_bytes);
        if (r->streaming && vw_image_new(w->ctx, &w->rec, (int)width, (int)rows, 1, 8))
            return cli_lib_error(CMD, w->ctx);
    }
    return 0;
}

static void workers_free(rotate_run *r)
{
    if (!r->w)
        return;
    for (int i = 0; i < r->nworkers; i++) {
        cli_painter_free(&r->w[i].pt);
        vw_renderer_free(r->w[i].rdr);
        vw_image_free(r->w[i].img);
        vw_image_free(r->w[i].rec);
        vw_ctx_free(r->w[i].ctx);
    }
    free(r->w);
    r->w = NULL;
}

static void print_json(const rotate_run *r, const char *input, long first, long end,
                       const cli_timings *t, double precompute_s, double frames_s, int status)
{
    size_t peak = vw_ctx_memory_peak(r->ctx); /* the jobs' included: they share it */
    size_t encoding = 0; /* the three run-length encodings (0: ray caster) */
    for (int a = 0; r->rle && a < 3; a++)
        encoding += vw_rle_bytes(r->rle, a);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    cli_json_begin(CMD);
    cli_json_str("input", input);
    cli_json_str("output", r->o->output);
    cli_json_int("frames", r->o->frames);
    cli_json_int("first", first);
    cli_json_int("end", end);
    cli_json_int("written", r->written);
    cli_json_bool("interrupted", status >= 128);
    cli_json_str("renderer", r->v->renderer == VW_RENDERER_SHEARWARP ? "shearwarp" : "raycast");
    if (r->md->mode)
        cli_json_str("mode", vw_project_mode_name(r->md->mode));
    cli_json_int("width", r->v->view.width);
    cli_json_int("height", r->v->view.height);
    cli_json_int("channels", r->color);
    cli_json_int("jobs", r->nworkers);
    cli_json_timings(t);
    cli_json_seconds("precompute_seconds", precompute_s);
    cli_json_seconds("frames_seconds", frames_s);
    cli_json_seconds("total_seconds", precompute_s + frames_s);
    cli_json_key("fps");
    printf("%.3f", frames_s > 0 ? (double)r->written / frames_s : 0.0);
    cli_json_int("memory_peak_bytes", (long long)peak);
    cli_json_int("encoding_bytes", (long long)encoding);
    cli_json_int("max_rss_bytes", ru.ru_maxrss * 1024LL);
    cli_json_end();
}

/* Checks the combination of output options; fills the stream shape later. */
static int check_output(rotate_opts *o)
{
    if (!o->output)
        return cli_usage_error(CMD, "needs -o PATTERN (e.g. -o 'frames/head_%%04d.png'), "
                                    "or -o - with --raw or --y4m");
    if (o->raw && o->y4m)
        return cli_usage_error(CMD, "--raw and --y4m exclude each other");
    int to_stdout = !strcmp(o->output, "-");
    if (to_stdout && !o->raw && !o->y4m && !o->list)
        return cli_usage_error(CMD, "-o - needs --raw or --y4m (stdout carries frame data)");
    if (!to_stdout && (o->raw || o->y4m))
        return cli_usage_error(CMD, "--%s writes to stdout: use -o - (and redirect or pipe it)",
                               o->raw ? "raw" : "y4m");
    if (o->pix_channels && !o->raw)
        return cli_usage_error(CMD, "--pix-fmt applies to --raw only");
    if (o->json && to_stdout)
        return cli_usage_error(CMD, "--json cannot share stdout with the frames of -o -");
    if (to_stdout) {
        o->kind = OUT_STREAM;
        return 0;
    }
    const char *dot = strrchr(o->output, '.');
    if (dot && strchr(dot, '/'))
        dot = NULL;
    o->kind = dot && !strcasecmp(dot, ".png") ? OUT_PNG
            : dot && !strcasecmp(dot, ".gif") && !strchr(o->output, '%') ? OUT_GIF : OUT_IMAGE;
    if (o->kind != OUT_PNG && !vw_have_oiio())
        return cli_usage_error(CMD, "-o %s: %s needs OpenImageIO, which this voxwarp cannot "
                               "use: %s; write .png frames or stream with -o - --raw|--y4m",
                               o->output, dot ? dot : "a name without an extension",
                               vw_oiio_why());
    if (o->kind == OUT_GIF)
        return 0; /* one file for the whole sequence */
    if (dot && !strcasecmp(dot, ".gif"))
        return cli_usage_error(CMD, "-o %s: a GIF is one animation of all the frames: use a "
                               "name without a frame-number field (-o spin.gif)", o->output);
    char why[256];
    if (cli_frame_pattern_check(o->output, why, sizeof why))
        return cli_usage_error(CMD, "-o: %s", why);
    return 0;
}

/* --background transparent: outputs without an alpha channel are refused
 * rather than flattened over some color the user did not ask for; raw
 * frames default to rgba. */
static int check_alpha(rotate_opts *o, const cli_view *v)
{
    if (!v->ropts.render.alpha)
        return 0;
    if (o->y4m)
        return cli_usage_error(CMD, "--y4m has no alpha channel: with --background transparent "
                               "stream --raw --pix-fmt rgba, or write .png frames");
    if (o->kind == OUT_GIF)
        return cli_usage_error(CMD, "-o %s: GIF has no alpha channel for --background "
                               "transparent: write .png frames", o->output);
    if (o->raw && o->pix_channels && o->pix_channels != 4)
        return cli_usage_error(CMD, "--pix-fmt %s has no alpha channel: with --background "
                               "transparent use --pix-fmt rgba",
                               o->pix_channels == 1 ? "gray" : "rgb24");
    if (o->raw)
        o->pix_channels = 4;
    return 0;
}

static int list_frames(const rotate_opts *o, const cli_movie *mv, long first, long end)
{
    for (long k = first; k < end; k++) {
        char name[4096] = "-";
        if (strcmp(o->output, "-") && cli_frame_name(name, sizeof name, o->output, k))
            return cli_fail(CMD, "frame %ld: file name too long", k);
        printf("%ld %.17g %s\n", k, cli_movie_angle(mv, o->from, o->to, o->frames, k), name);
    }
    return fflush(stdout) ? cli_fail(CMD, "writing to stdout: %s", strerror(errno)) : CLI_OK;
}

/* Precompute, then the frames.  Returns the exit status. */
static int run(rotate_run *r, cli_pipeline *p, const char *input, long first, long end)
{
    const rotate_opts *o = r->o;
    cli_view *v = r->v;
    cli_timings t;
    memset(&t, 0, sizeof t);
    double t0 = cli_now();
    vw_classified *cv = NULL;
    /* shear-warp: the low-memory precompute, straight from the volume to
     * the encodings (the raw volume is freed once classified, the dense
     * classified volume never made) */
    int rc = r->md->mode ? cli_modes_load(r->md, p, r->ctx, input, v, &t)
             : v->renderer == VW_RENDERER_SHEARWARP
                 ? cli_pipeline_load_rle(CMD, p, r->ctx, input, v->ropts.render.min_opacity,
                                         &r->rle, &t)
                 : cli_pipeline_load(CMD, p, r->ctx, input, &cv, &t);
    if (rc)
        return cli_signal_status() ? cli_signal_status() : rc;
    r->cv = cv;
    cli_pipeline_view_up(p, v); /* a cache: the up axis it was made for */
    cli_pipeline_lighting(p, &v->ropts.render); /* the same lights as render's */
    if (r->md->mode)
        r->color = cli_modes_channels(r->md);
    else if (r->rle)
        vw_rle_info(r->rle, NULL, NULL, &r->color);
    else
        r->color = cv->color;
    r->color += v->ropts.render.alpha; /* --background transparent: + alpha */
    int threads = v->ropts.render.threads;
    if (threads <= 0)
        threads = vw_ctx_threads(r->ctx);
    if (threads <= 0)
        threads = vw_cpu_count();
    /* Files: twice as many jobs as threads, because each frame file is
     * fsynced before its rename (the library's atomic write) and a job
     * waiting for the disk leaves its core to another (measured).  Streams
     * and GIFs do not wait: one per thread. */
    int files = o->kind == OUT_PNG || o->kind == OUT_IMAGE;
    r->nworkers = (int)(o->jobs ? o->jobs : files ? 2 * threads : threads);
    if (r->nworkers > end - first)
        r->nworkers = (int)(end - first);
    int per_job = threads / r->nworkers > 1 ? threads / r->nworkers : 1;
    if (r->nworkers > 256)
        r->nworkers = 256;
    v->ropts.render.threads = per_job; /* images do not depend on the count */
    if (r->streaming) {
        r->stream.width = v->view.width;
        r->stream.height = v->view.height;
        if (!r->stream.channels)
            r->stream.channels = r->color;
        r->rec_bytes = cli_stream_frame_bytes(&r->stream);
    } else if (o->kind != OUT_GIF && (rc = make_folder(o->output))) {
        goto out;
    }
    if ((rc = workers_new(r, per_job)))
        goto out;
    if (o->kind == OUT_GIF) {
        if ((rc = make_folder(o->output)))
            goto out;
        if (vw_gif_open(r->ctx, &r->gif, o->output, v->view.width, v->view.height,
                        (double)o->fps_num / o->fps_den)) {
            rc = cli_lib_error(CMD, r->ctx);
            goto out;
        }
    }
    int ordered = r->streaming || r->gif;
    if (r->streaming && cli_stream_header(&r->stream, stdout)) {
        rc = cli_fail(CMD, "writing to stdout: %s", strerror(errno));
        goto out;
    }
    double precompute_s = cli_now() - t0;
    cli_progress_start(&r->progress, CMD, end - first, !o->quiet && isatty(2));
    cli_schedule s = { first, end, r->nworkers, ordered, r, render_frame,
                       ordered ? emit_frame : NULL, frame_done, stop_requested };
    double t1 = cli_now();
    rc = cli_schedule_run(&s);
    if (!rc && r->streaming && fflush(stdout))
        rc = cli_fail(CMD, "writing to stdout: %s", strerror(errno));
    if (r->gif) {
        /* an interrupted or failed GIF is discarded: no partial file */
        if (rc || cli_signal_status())
            vw_gif_free(r->gif);
        else if (vw_gif_close(r->gif)) /* closes and frees */
            rc = cli_lib_error(CMD, r->ctx);
        r->gif = NULL;
    }
    if ((o->kind == OUT_PNG || o->kind == OUT_IMAGE) && r->written > 0) {
        int src = cli_frames_sync(CMD, r->ctx, o->output, first);
        rc = rc ? rc : src;
    }
    double frames_s = cli_now() - t1;
    cli_progress_end(&r->progress);
    int sig = cli_signal_status();
    if (sig) {
        fprintf(stderr, "voxwarp %s: interrupted: %ld of %ld frames written\n", CMD, r->written,
                end - first);
        if (!rc || rc == CLI_FAIL)
            rc = sig;
    }
    for (int i = 0; i < r->nworkers; i++) {
        t.render += r->w[i].render_s;
        t.write += r->w[i].write_s;
    }
    if (o->json)
        print_json(r, input, first, end, &t, precompute_s, frames_s, rc);
out:
    vw_gif_free(r->gif);
    workers_free(r);
    vw_rle_free(r->rle);
    r->rle = NULL;
    vw_classified_free(cv);
    return rc;
}

int cmd_rotate(int argc, char **argv)
{
    rotate_opts o;
    memset(&o, 0, sizeof o);
    o.frames = 36;
    o.axis = -1;
    o.png_level = -1;
    o.chroma = 420;
    o.fps_num = 30;
    o.fps_den = 1;
    cli_view v;
    cli_view_init(&v);
    v.cmd = CMD;
    cli_pipeline *p = cli_pipeline_new();
    if (!p)
        return cli_fail(CMD, "out of memory");
    cli_modes md;
    cli_modes_init(&md, CMD);
    cli_movie mv;
    cli_movie_init(&mv, CMD);
    cli_group groups[16];
    int ng = 0;
    groups[ng++] = (cli_group){ "Rotation and output", rotate_table, rotate_handle, &o };
    ng += cli_movie_groups(&mv, 0, groups + ng, 16 - ng);
    ng += cli_pipeline_groups(p, groups + ng, 16 - ng);
    ng += cli_view_groups(&v, groups + ng, 16 - ng);
    ng += cli_modes_groups(&md, groups + ng, 16 - ng);
    char *pos[1];
    int npos, help, rc;
    vw_ctx *ctx = NULL;
    rc = cli_parse(CMD, argc, argv, groups, ng, pos, 1, &npos, &help);
    if (rc || help) {
        if (help)
            usage(stdout, groups, ng);
        goto done;
    }
    if (npos != 1) {
        rc = cli_usage_error(CMD, "needs one input FILE or CACHE (voxwarp rotate --help)");
        goto done;
    }
    if ((rc = check_output(&o)) || (rc = check_alpha(&o, &v)) ||
        (rc = cli_movie_check(&mv, o.have_to, o.axis >= 0)) || (rc = cli_modes_check(&md)))
        goto done;
    if (!o.have_from)
        o.from = mv.turn ? 0 : v.view.azimuth; /* a turn starts from the view as given */
    if (!o.have_to)
        o.to = o.from + 360.0;
    if (o.from == o.to) {
        rc = cli_usage_error(CMD, "--from and --to are the same angle");
        goto done;
    }
    if (o.axis >= 0 && (!v.up_given || v.view.up_axis != o.axis)) {
        /* --axis x is --up +x (keeping the sign of an --up on that axis) */
        v.view.up_axis = o.axis;
        v.view.up_sign = 1;
        v.up_given = 1;
    }
    cli_view_default_up(&v, pos[0]); /* as render does, unless --up / --axis */
    cli_pipeline_set_up(p, v.view.up_axis, v.view.up_sign); /* shade for frame 0 */
    long first = 0, end = o.frames;
    if (o.range && cli_parse_frame_range(o.range, o.frames, &first, &end)) {
        rc = cli_usage_error(CMD, "--frame-range '%s': expected I:J with 0 <= I < J (J is "
                             "excluded), I:, :J, I, or P/Q (piece P of Q), within %ld frames",
                             o.range, o.frames);
        goto done;
    }
    if (o.list) {
        rc = list_frames(&o, &mv, first, end);
        goto done;
    }
    if (first == end) {
        /* an empty piece of a job array larger than the sequence: done */
        if (!o.quiet)
            fprintf(stderr, "voxwarp %s: --frame-range %s: no frames in this piece of %ld "
                    "frames; nothing to do\n", CMD, o.range, o.frames);
        if (o.json) {
            cli_json_begin(CMD);
            cli_json_str("input", pos[0]);
            cli_json_str("output", o.output);
            cli_json_int("frames", o.frames);
            cli_json_int("first", first);
            cli_json_int("end", end);
            cli_json_int("written", 0);
            cli_json_bool("interrupted", 0);
            cli_json_end();
        }
        goto done;
    }
    /* an output folder that cannot be made or written is found now, not
     * after the precompute */
    if (o.kind != OUT_STREAM && (rc = cli_output_check(CMD, o.output, 1)))
        goto done;
    ctx = cli_ctx_new(CMD);
    if (!ctx) {
        rc = CLI_FAIL;
        goto done;
    }
    cli_install_signals(ctx);
    if ((o.raw || o.y4m) && isatty(1)) {
        rc = cli_usage_error(CMD, "stdout is a terminal: pipe the %s frames into a program or "
                             "redirect them to a file", o.raw ? "raw" : "y4m");
        goto done;
    }
    rotate_run r;
    memset(&r, 0, sizeof r);
    r.o = &o;
    r.v = &v;
    r.md = &md;
    r.mv = &mv;
    r.ctx = ctx;
    r.streaming = o.kind == OUT_STREAM;
    r.stream = (cli_stream){ o.y4m ? CLI_STREAM_Y4M : CLI_STREAM_RAW, 0, 0, o.pix_channels,
                             o.chroma, o.fps_num, o.fps_den };
    rc = run(&r, p, pos[0], first, end);
done:
    cli_modes_free(&md);
    cli_pipeline_free(p);
    cli_release_signals();
    vw_ctx_free(ctx);
    return rc;
}
