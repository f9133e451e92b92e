/* util.c - argument parsing and error reporting for the subcommands. */
#include "cli.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static const cli_opt *find_opt(const cli_group *groups, int ngroups, const char *name,
                               size_t len, const cli_group **group)
{
    for (int g = 0; g < ngroups; g++)
        for (const cli_opt *o = groups[g].opts; o->name; o++)
            if (strlen(o->name) == len && strncmp(o->name, name, len) == 0) {
                *group = &groups[g];
                return o;
            }
    return NULL;
}

/* Edit distance (insertions, deletions, substitutions, and swaps of two
 * neighbours: the common typing slips) between a[0..na) and b. */
static size_t edit_distance(const char *a, size_t na, const char *b)
{
    size_t nb = strlen(b);
    if (na > 63 || nb > 63)
        return SIZE_MAX;
    size_t d[64][64];
    for (size_t i = 0; i <= na; i++)
        for (size_t j = 0; j <= nb; j++) {
            if (i == 0 || j == 0) {
                d[i][j] = i + j;
                continue;
            }
            size_t best = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
            if (d[i - 1][j] + 1 < best)
                best = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < best)
                best = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                d[i - 2][j - 2] + 1 < best)
                best = d[i - 2][j - 2] + 1;
            d[i][j] = best;
        }
    return d[na][nb];
}

/* "unknown option '--azimth'; did you mean --azimuth?": the nearest option
 * (the only one the name begins, else the fewest edits: none for names of
 * one or two letters, one up to five, a third of the length beyond), and
 * where the whole list is. */
static int unknown_option(const char *cmd, const char *word, const char *name, size_t len,
                          const cli_group *groups, int ngroups)
{
    const char *best = NULL;
    size_t best_d = SIZE_MAX;
    int prefixes = 0;
    const char *prefix = NULL;
    for (int g = 0; g < ngroups; g++)
        for (const cli_opt *o = groups[g].opts; o->name; o++) {
            if (len > 0 && strncmp(o->name, name, len) == 0) {
                prefixes++;
                prefix = o->name;
            }
            size_t d = edit_distance(name, len, o->name);
            if (d < best_d) {
                best_d = d;
                best = o->name;
            }
        }
    if (edit_distance(name, len, "help") < best_d) {
        best_d = edit_distance(name, len, "help");
        best = "help";
    }
    if (prefixes == 1)
        best = prefix;
    else if (best_d > (len <= 2 ? 0 : len < 6 ? 1 : len / 3))
        best = NULL;
    if (best)
        return cli_usage_error(cmd, "unknown option '%s'; did you mean --%s? (voxwarp %s "
                               "--help lists the options)", word, best, cmd);
    return cli_usage_error(cmd, "unknown option '%s' (voxwarp %s --help lists the options)",
                           word, cmd);
}

int cli_parse(const char *cmd, int argc, char **argv, const cli_group *groups, int ngroups,
              char **pos, int max_pos, int *npos, int *help)
{
    int only_pos = 0;
    *npos = 0;
    *help = 0;
    for (int a = 1; a < argc; a++) {
        const char *w = argv[a];
        if (only_pos || w[0] != '-' || strcmp(w, "-") == 0) {
            if (*npos >= max_pos)
                return cli_usage_error(cmd, "unexpected argument '%s'", w);
            pos[(*npos)++] = argv[a];
            continue;
        }
        if (strcmp(w, "--") == 0) {
            only_pos = 1;
            continue;
        }
        if (strcmp(w, "-h") == 0 || strcmp(w, "--help") == 0) {
            *help = 1;
            return 0;
        }
        const char *name, *eq;
        size_t len;
        if (strcmp(w, "-o") == 0) {
            name = "output";
            len = 6;
            eq = NULL;
        } else if (w[1] == '-') {
            name = w + 2;
            eq = strchr(name, '=');
            len = eq ? (size_t)(eq - name) : strlen(name);
        } else {
            return unknown_option(cmd, w, w + 1, strlen(w + 1), groups, ngroups);
        }
        const cli_group *g = NULL;
        const cli_opt *o = find_opt(groups, ngroups, name, len, &g);
        if (!o) {
            char word[80];
            snprintf(word, sizeof word, "--%.*s", (int)len, name);
            return unknown_option(cmd, word, name, len, groups, ngroups);
        }
        const char *value = NULL;
        if (o->arg) {
            if (eq)
                value = eq + 1;
            else if (a + 1 < argc)
                value = argv[++a];
            else
                return cli_usage_error(cmd, "option --%s needs a value (%s)", o->name, o->arg);
        } else if (eq) {
            return cli_usage_error(cmd, "option --%s takes no value", o->name);
        }
        int st = g->handle(g->state, o->name, value);
        if (st)
            return st;
    }
    return 0;
}

/* Help columns: "  --name ARG" in 26, the text from column 29, lines of at
 * most HELP_WIDTH characters (wrapped at spaces) so that help fits an
 * 80-column terminal. */
#define HELP_WIDTH 79
#define HELP_INDENT 29

static void print_wrapped(FILE *fp, const char *text)
{
    const int width = HELP_WIDTH - HELP_INDENT;
    for (int first = 1; *text; first = 0) {
        int n = (int)strlen(text);
        if (n > width) {
            n = width;
            while (n > 0 && text[n] != ' ')
                n--;
            if (n == 0) /* one word longer than the column: let it overflow */
                n = (int)strcspn(text, " ");
        }
        fprintf(fp, "%*s%.*s\n", first ? 0 : HELP_INDENT, "", n, text);
        text += n;
        while (*text == ' ')
            text++;
    }
}

void cli_print_groups(FILE *fp, const cli_group *groups, int ngroups)
{
    for (int g = 0; g < ngroups; g++) {
        fprintf(fp, "\n%s:\n", groups[g].title);
        for (const cli_opt *o = groups[g].opts; o->name; o++) {
            char left[64];
            snprintf(left, sizeof left, "--%s%s%s", o->name, o->arg ? " " : "",
                     o->arg ? o->arg : "");
            if (strlen(left) > HELP_INDENT - 3)
                fprintf(fp, "  %s\n%*s", left, HELP_INDENT, "");
            else
                fprintf(fp, "  %-*s ", HELP_INDENT - 3, left);
            print_wrapped(fp, o->help);
        }
    }
}

/* "voxwarp CMD: message" on stderr, escaped as the library's messages
 * are: arguments and file names may hold escape sequences. */
static void print_escaped(const char *cmd, const char *fmt, va_list ap)
{
    char raw[2048], msg[2048];
    vsnprintf(raw, sizeof raw, fmt, ap);
    vw_text_escape(msg, sizeof msg, raw);
    fprintf(stderr, "voxwarp %s: %s\n", cmd, msg);
}

int cli_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    print_escaped(cmd, fmt, ap);
    va_end(ap);
    return CLI_USAGE;
}

int cli_fail(const char *cmd, const char *fmt, ...)
{
    if (cli_pipe_closed())
        return cli_signal_status(); /* quietly, with the signal's status, as cli_lib_error */
    va_list ap;
    va_start(ap, fmt);
    print_escaped(cmd, fmt, ap);
    va_end(ap);
    return CLI_FAIL;
}

int cli_lib_error(const char *cmd, vw_ctx *ctx)
{
    int st = vw_ctx_status(ctx), sig = cli_signal_status();
    /* a closed pipe ends the output quietly, as for other tools in a
     * pipeline; other errors after a signal (a write cut short by
     * SIGXFSZ) are the signal's doing: its status */
    if (!cli_pipe_closed())
        fprintf(stderr, "voxwarp %s: %s\n", cmd, vw_ctx_error(ctx));
    if (sig)
        return sig;
    return st == VW_ERR_INTERRUPTED ? CLI_SIGINT : CLI_FAIL;
}

int cli_parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno == ERANGE || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

int cli_parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno == ERANGE || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

int cli_parse_doubles(const char *s, double *out, int n)
{
    char buf[256];
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    char *p = buf;
    for (int i = 0; i < n; i++) {
        char *c = strchr(p, ',');
        if ((c == NULL) != (i == n - 1))
            return -1;
        if (c)
            *c = 0;
        if (cli_parse_double(p, &out[i]))
            return -1;
        p = c ? c + 1 : p;
    }
    return 0;
}

int cli_parse_size(const char *s, int *w, int *h)
{
    char buf[64];
    long a, b;
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    char *x = strchr(buf, 'x');
    if (!x)
        x = strchr(buf, 'X');
    if (x)
        *x = 0;
    if (cli_parse_int(buf, 1, 32768, &a))
        return -1;
    if (x) {
        if (cli_parse_int(x + 1, 1, 32768, &b))
            return -1;
    } else {
        b = a;
    }
    *w = (int)a;
    *h = (int)b;
    return 0;
}

/* atomic, not volatile sig_atomic_t: rotate's frame workers read them,
 * and the context is released while a signal may still come (a SIGPIPE
 * from flushing stdout at exit) */
static _Atomic(vw_ctx *) signal_ctx;
static atomic_int signal_seen;

static void on_signal(int sig)
{
    signal_seen = sig;
    vw_ctx *ctx = signal_ctx;
    if (ctx)
        vw_ctx_interrupt(ctx);
}

/* The signals whose default action ends the process without a core dump
 * and that a terminal, a pipe, a batch scheduler or a resource limit sends:
 * each stops the work the way Ctrl-C does, so no temporary file is left
 * (killed by the default action, a writer would leave its temporary). */
static const int stop_signals[] = { SIGHUP, SIGINT, SIGPIPE, SIGALRM, SIGTERM,
                                    SIGUSR1, SIGUSR2, SIGXCPU, SIGXFSZ };

void cli_install_signals(vw_ctx *ctx)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: a blocked open() returns */
    sigemptyset(&sa.sa_mask);
    signal_ctx = ctx;
    for (size_t i = 0; i < sizeof stop_signals / sizeof stop_signals[0]; i++)
        sigaction(stop_signals[i], &sa, NULL);
}

void cli_release_signals(void)
{
    signal_ctx = NULL;
}

int cli_signal_status(void)
{
    int sig = signal_seen;
    return sig ? 128 + sig : 0;
}

int cli_pipe_closed(void)
{
    return signal_seen == SIGPIPE;
}

static void cli_warn(const char *msg, void *user)
{
    fprintf(stderr, "voxwarp %s: warning: %s\n", (const char *)user, msg);
}

/* The memory limit of the tool's contexts (--max-memory).  Process-wide
 * state is fine here: it is the tool's, not the library's (the library
 * keeps none). */
static int limit_set;
static size_t limit;

int cli_parse_bytes(const char *s, size_t *out)
{
    char *end;
    double v = strtod(s, &end);
    double unit = 1;
    if (end == s || !(v >= 0) || !isfinite(v))
        return -1;
    switch (*end) {
    case 'k': case 'K': unit = 1024.0; end++; break;
    case 'm': case 'M': unit = 1024.0 * 1024; end++; break;
    case 'g': case 'G': unit = 1024.0 * 1024 * 1024; end++; break;
    case 't': case 'T': unit = 1024.0 * 1024 * 1024 * 1024; end++; break;
    default: break;
    }
    if (*end == 'i' && unit > 1)
        end++; /* "512Mi" */
    if (*end == 'B' || *end == 'b')
        end++;
    if (*end || v * unit >= 18446744073709551616.0 || v * unit > (double)SIZE_MAX)
        return -1;
    *out = (size_t)(v * unit);
    return 0;
}

void cli_set_max_memory(size_t bytes)
{
    limit = bytes;
    limit_set = 1;
}

size_t cli_max_memory(void)
{
    if (limit_set)
        return limit;
    /* Default: 3/4 of physical memory, so that a header promising more
     * fails with a clear message instead of the machine swapping or the
     * process being killed. */
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0)
        return 0;
    double bytes = (double)pages * (double)page * 0.75;
    return bytes >= (double)SIZE_MAX ? 0 : (size_t)bytes;
}

vw_ctx *cli_ctx_new(const char *cmd)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    if (!ctx) {
        fprintf(stderr, "voxwarp %s: out of memory\n", cmd);
        return NULL;
    }
    vw_ctx_set_warning_handler(ctx, cli_warn, (void *)cmd);
    vw_ctx_set_max_memory(ctx, cli_max_memory());
    return ctx;
}

double cli_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- --json: one style for every command ---- */

void cli_json_begin(const char *cmd) { printf("{\"command\": \"%s\"", cmd); }

void cli_json_key(const char *key) { printf(", \"%s\": ", key); }

void cli_json_end(void) { printf("}\n"); }

void cli_json_string(const char *s)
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

void cli_json_str(const char *key, const char *s)
{
    cli_json_key(key);
    cli_json_string(s);
}

void cli_json_num(const char *key, double v)
{
    cli_json_key(key);
    if (isfinite(v))
        printf("%.17g", v);
    else
        printf("null"); /* JSON has no infinity or NaN */
}

void cli_json_int(const char *key, long long v)
{
    cli_json_key(key);
    printf("%lld", v);
}

void cli_json_bool(const char *key, int v)
{
    cli_json_key(key);
    printf(v ? "true" : "false");
}

void cli_json_vec(const char *key, const double *v, int n)
{
    cli_json_key(key);
    putchar('[');
    for (int i = 0; i < n; i++) {
        if (i)
            printf(", ");
        if (isfinite(v[i]))
            printf("%.17g", v[i]);
        else
            printf("null");
    }
    putchar(']');
}

void cli_json_dims(const size_t dim[3])
{
    printf(", \"dims\": [%zu, %zu, %zu]", dim[0], dim[1], dim[2]);
}

void cli_json_timings(const cli_timings *t)
{
    printf(", \"timings\": {\"load\": %.6f, \"prep\": %.6f, \"classify\": %.6f, "
           "\"encode\": %.6f, \"render\": %.6f, \"write\": %.6f}",
           t->load, t->prep, t->classify, t->encode, t->render, t->write);
}

void cli_json_seconds(const char *key, double s)
{
    cli_json_key(key);
    printf("%.6f", s);
}

size_t cli_classified_visible(const vw_classified *cv)
{
    size_t count = cv->dim[0] * cv->dim[1] * cv->dim[2], visible = 0;
    size_t step = (size_t)cv->channels + 1;
    for (size_t v = 0; v < count; v++)
        visible += cv->data[v * step + (size_t)cv->channels] != 0;
    return visible;
}

int cli_output_in_place(const char *path)
{
    struct stat sb;
    return strcmp(path, "-") == 0 ||
           (stat(path, &sb) == 0 && (S_ISCHR(sb.st_mode) || S_ISFIFO(sb.st_mode)));
}

int cli_output_check(const char *cmd, const char *path, int create)
{
    struct stat sb;
    if (cli_output_in_place(path))
        return CLI_OK; /* stdout, /dev/null, a pipe: no folder to write in */
    if (lstat(path, &sb) == 0 && S_ISLNK(sb.st_mode)) {
        /* the link's target is replaced: its folder must take the new file
         * (a dangling link is left to the write, which names the problem) */
        char *real = realpath(path, NULL);
        int rc = real ? cli_output_check(cmd, real, create) : CLI_OK;
        free(real);
        return rc;
    }
    char dir[4096];
    const char *slash = strrchr(path, '/');
    size_t n = slash ? (size_t)(slash - path) : 0;
    if (n >= sizeof dir)
        return cli_fail(cmd, "-o %s: the name is too long", path);
    if (slash && n == 0)
        n = 1; /* "/f.png": the root */
    memcpy(dir, slash ? path : ".", slash ? n : 1);
    dir[slash ? n : 1] = 0;
    if (create && strchr(dir, '%'))
        return CLI_OK; /* a folder per frame, made by the user */
    /* rotate makes the missing folders: their nearest existing parent
     * must then take them */
    while (stat(dir, &sb) != 0) {
        char *up = strrchr(dir, '/');
        if (errno == ENOENT && !create)
            return cli_fail(cmd, "-o %s: folder %s does not exist (%s does not create "
                            "folders)", path, dir, cmd);
        if (errno != ENOENT)
            return cli_fail(cmd, "-o %s: cannot write in folder %s: %s", path, dir,
                            strerror(errno));
        if (!up)
            strcpy(dir, ".");
        else if (up == dir)
            dir[1] = 0;
        else
            *up = 0;
    }
    if (!S_ISDIR(sb.st_mode))
        return cli_fail(cmd, "-o %s: %s is not a folder", path, dir);
    /* the one test that answers for permissions, read-only mounts and
     * access lists alike: make a file there (and remove it) */
    char probe[4200];
    snprintf(probe, sizeof probe, "%s/.voxwarp-probe-XXXXXX", dir);
    int fd = mkstemp(probe);
    if (fd < 0)
        return cli_fail(cmd, "-o %s: cannot write in folder %s: %s", path, dir, strerror(errno));
    close(fd);
    unlink(probe);
    return CLI_OK;
}
