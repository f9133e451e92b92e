/* threads.c - a persistent worker pool per context.
 *
 * Workers are started on first use and kept for the context's lifetime,
 * so a rotation sequence does not pay thread creation per frame.  The
 * calling thread works too (as worker 0).  Items are dealt in chunks from
 * an atomic counter, which balances uneven scanlines; determinism comes
 * from each item's result not depending on who computes it. */
#include "vw_internal.h"

#include <string.h>
#include <unistd.h>

int vw_cpu_count(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (int)n;
}

int vw__threads(const vw_ctx *ctx, int requested)
{
    int n = requested > 0 ? requested : ctx->threads;
    if (n <= 0)
        n = vw_cpu_count();
#ifdef VW_NO_THREADS
    n = 1;
#endif
    return n > 256 ? 256 : n;
}

/* check: stop dealing chunks once the context is interrupted */
static void run_serial(vw_ctx *ctx, int check, size_t n, size_t chunk, vw_range_fn fn,
                       void *arg)
{
    for (size_t b = 0; b < n && !(check && vw_ctx_interrupted(ctx)); b += chunk)
        fn(arg, b, b + chunk < n ? b + chunk : n, 0);
}

/* What an interruptible loop returns: the chunks already dealt have
 * finished, the rest were never started. */
static int loop_status(vw_ctx *ctx, int check)
{
    if (check && vw_ctx_interrupted(ctx))
        return vw__err(ctx, VW_ERR_INTERRUPTED, "interrupted");
    return VW_OK;
}

#ifdef VW_NO_THREADS

void vw__pool_free(vw_ctx *ctx) { (void)ctx; }

static int parallel_for(vw_ctx *ctx, int check, int threads, size_t n, size_t chunk,
                        vw_range_fn fn, void *arg)
{
    (void)threads;
    run_serial(ctx, check, n, chunk ? chunk : 1, fn, arg);
    return loop_status(ctx, check);
}

#else

#include <pthread.h>
#include <sched.h>
#include <time.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#define cpu_relax() _mm_pause()
#else
#define cpu_relax() ((void)0)
#endif

/* Waiting: a short spin before sleeping on a condition variable.  A frame
 * of a small volume is a millisecond or two in two parallel regions
 * (composite, warp); waking a thread that sleeps (futex, and in a virtual
 * machine a halted virtual CPU) costs tens of microseconds at each start
 * and end, which a waiter that is still spinning does not pay.  But on a
 * loaded machine the thread waited for may not be running at all, and a
 * spin only takes the core it needs: so each waiter adapts its spin
 * budget, doubling it when a spin ended in time and halving it when it
 * ran out (SPIN_MIN .. SPIN_MAX nanoseconds), and yields now and then.
 * (At load 3 on 2 cores, brainsmall RGB 512 on 2 threads, 8 runs each:
 * 1.43 ms not spinning, 1.45 with this, 1.45 spinning 3..30 us without
 * the yield: the second core is taken either way.  What the spin removes
 * is the wake-ups: 831 futex calls in 37 frames before, 70 after, against
 * 701 for the 30 us spin.) */
#define SPIN_MIN 2000L
#define SPIN_MAX 100000L

static long spin_adapt(long budget, int ok)
{
    budget = ok ? budget * 2 : budget / 2;
    return budget < SPIN_MIN ? SPIN_MIN : budget > SPIN_MAX ? SPIN_MAX : budget;
}

struct vw_pool {
    int nthreads;          /* helper threads (excluding the caller) */
    pthread_t *tid;
    pthread_mutex_t mu;
    pthread_cond_t start_cv, done_cv;
    /* generation << 16 | helpers taking part, in one word so that a worker
     * reads a consistent pair (helpers <= 255) */
    atomic_ulong word;
    atomic_int quit;
    int sleepers;          /* helpers waiting on start_cv (under mu) */
    /* the current job (written before `word`, read after it) */
    vw_range_fn fn;
    void *arg;
    size_t n, chunk;
    int check;             /* interruptible (vw__parallel_for_int) */
    atomic_int pending;    /* helpers still working on it */
    long spin;             /* the caller's spin budget (ns) */
    atomic_size_t next;
    vw_ctx *ctx;
};

static int64_t now_ns(void) /* int64_t: long is 32 bits on armhf */
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

typedef struct { vw_pool *pool; int id; } worker_arg;

/* The pool is part of the context, like the context itself: it is
 * allocated through the context's hooks but not counted as memory "in
 * use" (which reports what the caller's objects hold), so an object's
 * free brings vw_ctx_memory_in_use back to where it was.  It is counted
 * in vw_ctx_alloc_count like every allocation. */
static void *pool_calloc(vw_ctx *ctx, size_t n, size_t size)
{
    size_t bytes;
    if (!vw__mul(n, size, &bytes))
        return NULL;
    void *p = ctx->alloc.malloc_fn(bytes ? bytes : 1, ctx->alloc.user);
    if (p) {
        memset(p, 0, bytes);
        atomic_fetch_add(&ctx->nalloc, 1); /* every allocation is counted */
    } else
        vw__err(ctx, VW_ERR_NOMEM, "out of memory starting the worker threads");
    return p;
}

static void pool_free(vw_ctx *ctx, void *p)
{
    if (p)
        ctx->alloc.free_fn(p, ctx->alloc.user);
}

static void drain(vw_pool *p, int worker)
{
    for (;;) {
        if (p->check && vw_ctx_interrupted(p->ctx))
            break;
        size_t b = atomic_fetch_add(&p->next, p->chunk);
        if (b >= p->n)
            break;
        size_t e = b + p->chunk < p->n ? b + p->chunk : p->n;
        p->fn(p->arg, b, e, worker);
    }
}

/* The next job's word (generation changed from `seen`), or 0 on quit;
 * *spin is the worker's spin budget. */
static unsigned long wait_job(vw_pool *p, unsigned long seen, long *spin)
{
    unsigned long w;
    int64_t t0 = 0;
    for (int n = 0;; n++) {
        if (atomic_load(&p->quit))
            return 0;
        if ((w = atomic_load(&p->word)) >> 16 != seen >> 16) {
            *spin = spin_adapt(*spin, 1);
            return w;
        }
        cpu_relax();
        if ((n & 63) == 63) {
            sched_yield(); /* to a thread this core owes (a loaded machine) */
            int64_t t = now_ns();
            if (t0 == 0)
                t0 = t;
            else if (t - t0 > *spin)
                break;
        }
    }
    *spin = spin_adapt(*spin, 0);
    pthread_mutex_lock(&p->mu);
    p->sleepers++;
    while (!atomic_load(&p->quit) && (w = atomic_load(&p->word)) >> 16 == seen >> 16)
        pthread_cond_wait(&p->start_cv, &p->mu);
    p->sleepers--;
    pthread_mutex_unlock(&p->mu);
    return atomic_load(&p->quit) ? 0 : w;
}

static void *worker_main(void *varg)
{
    worker_arg *wa = varg;
    vw_pool *p = wa->pool;
    int id = wa->id;
    unsigned long seen = 0;
    long spin = SPIN_MIN * 8;
    pool_free(p->ctx, wa);
    for (;;) {
        unsigned long w = wait_job(p, seen, &spin);
        if (w == 0)
            break;
        seen = w;
        /* a job we are not part of may end (and the next one start)
         * without us: only `w` is ours to read then */
        if (id > (int)(w & 0xffff))
            continue;
        drain(p, id);
        if (atomic_fetch_sub(&p->pending, 1) == 1) {
            pthread_mutex_lock(&p->mu);
            pthread_cond_signal(&p->done_cv);
            pthread_mutex_unlock(&p->mu);
        }
    }
    return NULL;
}

void vw__pool_free(vw_ctx *ctx)
{
    vw_pool *p = ctx->pool;
    if (!p)
        return;
    pthread_mutex_lock(&p->mu);
    atomic_store(&p->quit, 1);
    pthread_cond_broadcast(&p->start_cv);
    pthread_mutex_unlock(&p->mu);
    for (int t = 0; t < p->nthreads; t++)
        pthread_join(p->tid[t], NULL);
    pthread_mutex_destroy(&p->mu);
    pthread_cond_destroy(&p->start_cv);
    pthread_cond_destroy(&p->done_cv);
    pool_free(ctx, p->tid);
    pool_free(ctx, p);
    ctx->pool = NULL;
}

static int pool_start(vw_ctx *ctx, int helpers)
{
    vw_pool *p = pool_calloc(ctx, 1, sizeof *p);
    if (!p)
        return ctx->status;
    p->tid = pool_calloc(ctx, (size_t)helpers, sizeof *p->tid);
    if (!p->tid) {
        pool_free(ctx, p);
        return ctx->status;
    }
    p->ctx = ctx;
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_init(&p->start_cv, NULL);
    pthread_cond_init(&p->done_cv, NULL);
    atomic_init(&p->next, 0);
    atomic_init(&p->word, 0);
    atomic_init(&p->quit, 0);
    atomic_init(&p->pending, 0);
    p->spin = SPIN_MIN * 8;
    ctx->pool = p;
    for (int t = 0; t < helpers; t++) {
        worker_arg *wa = pool_calloc(ctx, 1, sizeof *wa);
        if (!wa)
            return ctx->status;
        wa->pool = p;
        wa->id = t + 1;
        if (pthread_create(&p->tid[t], NULL, worker_main, wa) != 0) {
            pool_free(ctx, wa);
            return vw__err(ctx, VW_ERR_NOMEM, "cannot start worker thread %d", t + 1);
        }
        p->nthreads++;
    }
    return VW_OK;
}

static int parallel_for(vw_ctx *ctx, int check, int threads, size_t n, size_t chunk,
                        vw_range_fn fn, void *arg)
{
    int nt = vw__threads(ctx, threads);
    if (chunk == 0)
        chunk = 1;
    if (nt <= 1 || n <= chunk) {
        run_serial(ctx, check, n, chunk, fn, arg);
        return loop_status(ctx, check);
    }
    if (ctx->pool && ctx->pool->nthreads < nt - 1)
        vw__pool_free(ctx);
    if (!ctx->pool) {
        /* A pool that cannot start is not the caller's failure: the work
         * runs serially, with the same result, and the context's status
         * and message stay as they were before the attempt. */
        int status = ctx->status;
        char err[VW_ERRLEN];
        memcpy(err, ctx->err, sizeof err);
        if (pool_start(ctx, nt - 1) != VW_OK) {
            vw__pool_free(ctx);
            ctx->status = status;
            memcpy(ctx->err, err, sizeof err);
            run_serial(ctx, check, n, chunk, fn, arg);
            return loop_status(ctx, check);
        }
    }
    vw_pool *p = ctx->pool;
    p->check = check;
    p->fn = fn;
    p->arg = arg;
    p->n = n;
    p->chunk = chunk;
    atomic_store(&p->pending, nt - 1);
    atomic_store(&p->next, 0);
    /* publish: the generation goes up with the helper count (seq_cst
     * store: every field above is visible to a worker that sees it) */
    unsigned long w = atomic_load(&p->word);
    w = ((w >> 16) + 1) << 16 | (unsigned long)(nt - 1);
    if (w >> 16 == 0) /* after a wrap: 0 is "quit" to wait_job */
        w += 1UL << 16;
    pthread_mutex_lock(&p->mu);
    atomic_store(&p->word, w);
    if (p->sleepers > 0)
        pthread_cond_broadcast(&p->start_cv);
    pthread_mutex_unlock(&p->mu);
    drain(p, 0);
    int64_t t0 = 0;
    int ok = 1;
    for (int k = 0; atomic_load(&p->pending) > 0; k++) {
        cpu_relax();
        if ((k & 63) == 63) {
            sched_yield();
            int64_t t = now_ns();
            if (t0 == 0)
                t0 = t;
            else if (t - t0 > p->spin) {
                ok = 0;
                pthread_mutex_lock(&p->mu);
                while (atomic_load(&p->pending) > 0)
                    pthread_cond_wait(&p->done_cv, &p->mu);
                pthread_mutex_unlock(&p->mu);
                break;
            }
        }
    }
    p->spin = spin_adapt(p->spin, ok);
    return loop_status(ctx, check);
}

#endif

int vw__parallel_for(vw_ctx *ctx, int threads, size_t n, size_t chunk, vw_range_fn fn, void *arg)
{
    return parallel_for(ctx, 0, threads, n, chunk, fn, arg);
}

int vw__parallel_for_int(vw_ctx *ctx, int threads, size_t n, size_t chunk, vw_range_fn fn,
                         void *arg)
{
    return parallel_for(ctx, 1, threads, n, chunk, fn, arg);
}
