/* frames.c - rotation sequences: frame names, frame ranges, angles, and the
 * scheduler that overlaps rendering and encoding across the cores.
 *
 * The scheduler is frame-parallel: each worker thread renders whole frames
 * with its own renderer and context and encodes them itself, so PNG
 * compression (a large share of the time at 512x512) runs in parallel with
 * rendering instead of after it.  Frames are dealt in order from a counter;
 * for a stream the workers hand their finished frames over in frame order
 * (a worker waits for its turn, so at most `workers` frames are held). */
#include "cli.h"

#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#ifndef VW_NO_THREADS
#include <pthread.h>
#endif

/* Scans a pattern for its conversions; returns the number of frame-number
 * fields, or -1 for anything printf would read that is not %[0][N]d. */
static int count_fields(const char *p, char *why, size_t n)
{
    int fields = 0;
    for (; *p; p++) {
        if (*p != '%')
            continue;
        if (p[1] == '%') {
            p++;
            continue;
        }
        const char *q = p + 1;
        if (*q == '0')
            q++;
        int digits = 0;
        while (*q >= '0' && *q <= '9' && digits < 3) {
            q++;
            digits++;
        }
        if (*q != 'd') {
            snprintf(why, n, "'%%%.*s' is not a frame-number field (use %%d or %%04d; %%%% for a %%)",
                     (int)(q - p - 1 + (*q != 0)), p + 1);
            return -1;
        }
        fields++;
        p = q;
    }
    return fields;
}

int cli_frame_pattern_check(const char *pattern, char *why, size_t n)
{
    int f = count_fields(pattern, why, n);
    if (f < 0)
        return -1;
    if (f != 1) {
        snprintf(why, n, "%s frame-number field (like %%04d) in '%s'",
                 f == 0 ? "needs a" : "has more than one", pattern);
        return -1;
    }
    return 0;
}

int cli_frame_name(char *buf, size_t n, const char *pattern, long k)
{
    /* the pattern was checked: one %[0][N]d field, so it is a safe format */
    int len = snprintf(buf, n, pattern, (int)k);
    return len < 0 || (size_t)len >= n ? -1 : 0;
}

static int parse_index(const char *s, size_t len, long *out)
{
    char buf[32];
    if (len == 0 || len >= sizeof buf)
        return -1;
    memcpy(buf, s, len);
    buf[len] = 0;
    return cli_parse_int(buf, 0, INT_MAX, out);
}

int cli_parse_frame_range(const char *s, long frames, long *first, long *end)
{
    const char *c = strchr(s, ':'), *slash = strchr(s, '/');
    long a = 0, b = frames;
    int piece_form = slash && !c;
    if (piece_form) {
        /* piece P of Q: [P N / Q, (P + 1) N / Q), so the pieces tile 0..N */
        long piece, pieces;
        if (parse_index(s, (size_t)(slash - s), &piece) ||
            parse_index(slash + 1, strlen(slash + 1), &pieces) || pieces < 1 || piece >= pieces)
            return -1;
        a = (long)((long long)piece * frames / pieces);
        b = (long)((long long)(piece + 1) * frames / pieces);
    } else if (!c) {
        if (parse_index(s, strlen(s), &a))
            return -1;
        b = a + 1;
    } else {
        if (c > s && parse_index(s, (size_t)(c - s), &a))
            return -1;
        if (c[1] && parse_index(c + 1, strlen(c + 1), &b))
            return -1;
    }
    if (b > frames)
        b = frames;
    /* a piece may be empty (more pieces than frames: a job array larger
     * than the sequence), a range written out may not */
    if (a > b || (a == b && !piece_form))
        return -1;
    *first = a;
    *end = b;
    return 0;
}

double cli_frame_angle(double from, double to, long n, long k)
{
    return from + (to - from) * (double)k / (double)n;
}

/* ---- the scheduler ---- */

typedef struct sched_state {
    const cli_schedule *s;
    long next;      /* next frame to start */
    long emitted;   /* ordered: next frame to hand over */
    long finished;  /* frames done */
    int status;     /* first failure */
#ifndef VW_NO_THREADS
    pthread_mutex_t mu;
    pthread_cond_t turn;
#endif
} sched_state;

#ifdef VW_NO_THREADS
#define LOCK(st) ((void)0)
#define UNLOCK(st) ((void)0)
#else
#define LOCK(st) pthread_mutex_lock(&(st)->mu)
#define UNLOCK(st) pthread_mutex_unlock(&(st)->mu)
#endif

/* Takes the next frame, or returns -1 when there is none or work stops. */
static long take_frame(sched_state *st)
{
    const cli_schedule *s = st->s;
    long k = -1;
    LOCK(st);
    if (!st->status && st->next < s->end && !(s->stop && s->stop(s->user)))
        k = st->next++;
    UNLOCK(st);
    return k;
}

/* Ordered hand-over: waits until frame k is next (or work failed). */
static int emit_in_order(sched_state *st, int worker, long k)
{
    const cli_schedule *s = st->s;
    LOCK(st);
#ifndef VW_NO_THREADS
    while (st->emitted != k && !st->status)
        pthread_cond_wait(&st->turn, &st->mu);
#endif
    int failed = st->status;
    UNLOCK(st);
    if (failed)
        return failed;
    int rc = s->emit(s->user, worker, k);
    LOCK(st);
    st->emitted = k + 1;
#ifndef VW_NO_THREADS
    pthread_cond_broadcast(&st->turn);
#endif
    UNLOCK(st);
    return rc;
}

static void sched_fail(sched_state *st, int rc)
{
    LOCK(st);
    if (!st->status)
        st->status = rc;
#ifndef VW_NO_THREADS
    pthread_cond_broadcast(&st->turn);
#endif
    UNLOCK(st);
}

typedef struct worker_arg {
    sched_state *st;
    int worker;
} worker_arg;

static void *work(void *arg)
{
    worker_arg *w = arg;
    sched_state *st = w->st;
    const cli_schedule *s = st->s;
    long k;
    while ((k = take_frame(st)) >= 0) {
        int rc = s->frame(s->user, w->worker, k);
        if (!rc && s->ordered)
            rc = emit_in_order(st, w->worker, k);
        if (rc) {
            sched_fail(st, rc);
            break;
        }
        LOCK(st);
        st->finished++;
        if (s->done)
            s->done(s->user, st->finished);
        UNLOCK(st);
    }
    return NULL;
}

int cli_schedule_run(const cli_schedule *s)
{
    sched_state st;
    memset(&st, 0, sizeof st);
    st.s = s;
    st.next = st.emitted = s->first;
    int workers = s->workers < 1 ? 1 : s->workers;
    if (workers > s->end - s->first)
        workers = (int)(s->end - s->first);
#ifdef VW_NO_THREADS
    workers = 1;
#endif
    worker_arg args[256];
    if (workers > 256)
        workers = 256;
    for (int w = 0; w < workers; w++)
        args[w] = (worker_arg){ &st, w };
    if (workers <= 1) {
        if (workers == 1)
            work(&args[0]);
        return st.status;
    }
#ifndef VW_NO_THREADS
    pthread_t tid[256];
    pthread_mutex_init(&st.mu, NULL);
    pthread_cond_init(&st.turn, NULL);
    int started = 1;
    for (int w = 1; w < workers; w++) {
        if (pthread_create(&tid[w], NULL, work, &args[w]) != 0)
            break; /* fewer workers; the frames are still all rendered */
        started++;
    }
    work(&args[0]);
    for (int w = 1; w < started; w++)
        pthread_join(tid[w], NULL);
    pthread_cond_destroy(&st.turn);
    pthread_mutex_destroy(&st.mu);
#endif
    return st.status;
}

int cli_frames_sync(const char *cmd, vw_ctx *ctx, const char *pattern, long first)
{
    char name[4096];
    if (cli_frame_name(name, sizeof name, pattern, first))
        return cli_fail(cmd, "frame %ld: file name too long", first);
    return vw_sync_dir(ctx, name) ? cli_lib_error(cmd, ctx) : CLI_OK;
}
