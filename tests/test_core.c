/* test_core.c - contexts, allocation accounting, the worker pool, camera. */
#include "testutil.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "vw_internal.h"

#ifndef VW_NO_THREADS
#include <pthread.h>
#include <sched.h>
#endif

static void test_memory_limit(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_max_memory(ctx, 1000);
    void *a = vw__malloc(ctx, 600);
    assert_non_null(a);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 600);
    assert_null(vw__malloc(ctx, 600));
    assert_int_equal(vw_ctx_status(ctx), VW_ERR_LIMIT);
    assert_non_null(strstr(vw_ctx_error(ctx), "memory limit"));
    vw__free(ctx, a);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    assert_int_equal(vw_ctx_memory_peak(ctx), 600);
    vw_ctx_free(ctx);
}

static void test_calloc_overflow(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    assert_null(vw__calloc(ctx, SIZE_MAX / 2, 4));
    assert_int_equal(vw_ctx_status(ctx), VW_ERR_NOMEM);
    vw_ctx_free(ctx);
}

typedef struct { int calls; int fail_at; } counting;
static void *count_malloc(size_t n, void *u)
{
    counting *c = u;
    if (++c->calls == c->fail_at)
        return NULL;
    return malloc(n);
}

static void test_alloc_hook_failure(void **state)
{
    (void)state;
    counting c = { 0, 3 };
    vw_allocator a = { count_malloc, NULL, NULL, &c };
    vw_ctx *ctx = vw_ctx_new(&a);
    assert_non_null(ctx);
    vw_volume *v = NULL;
    size_t dim[3] = { 4, 4, 4 };
    /* call 2 is the volume struct, call 3 its data: it must fail cleanly */
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U8), VW_ERR_NOMEM);
    assert_null(v);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* A hook whose blocks (after the first: the context itself) are half of
 * malloc's alignment off it: the library refuses them with a message
 * instead of crashing in SIMD code. */
#define ALIGN _Alignof(max_align_t)
static void *off_malloc(size_t n, void *u)
{
    int *aligned_left = u; /* how many blocks to give aligned first */
    unsigned char *p = malloc(n + ALIGN);
    if (!p)
        return NULL;
    size_t off = *aligned_left > 0 ? ALIGN : ALIGN / 2;
    --*aligned_left;
    p[off - 1] = (unsigned char)off; /* for off_free */
    return p + off;
}
static void off_free(void *p, void *u)
{
    (void)u;
    if (p)
        free((unsigned char *)p - ((unsigned char *)p)[-1]);
}

static void test_alloc_hook_misaligned(void **state)
{
    (void)state;
    int aligned_left = 1; /* the context itself */
    vw_allocator a = { off_malloc, NULL, off_free, &aligned_left };
    vw_ctx *ctx = vw_ctx_new(&a);
    assert_non_null(ctx);
    vw_volume *v = NULL;
    size_t dim[3] = { 4, 4, 4 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U8), VW_ERR_ARG);
    assert_null(v);
    assert_non_null(strstr(vw_ctx_error(ctx), "not aligned"));
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Growing a block into a misaligned one fails like any realloc: NULL,
 * and the old block still valid, with its bytes. */
static void test_alloc_hook_misaligned_realloc(void **state)
{
    (void)state;
    int aligned_left = 2; /* the context and the first block */
    vw_allocator a = { off_malloc, NULL, off_free, &aligned_left };
    vw_ctx *ctx = vw_ctx_new(&a);
    unsigned char *p = vw__malloc(ctx, 64);
    assert_non_null(p);
    for (int i = 0; i < 64; i++)
        p[i] = (unsigned char)i;
    assert_null(vw__realloc(ctx, p, 4096));
    assert_non_null(strstr(vw_ctx_error(ctx), "not aligned"));
    for (int i = 0; i < 64; i++)
        assert_int_equal(p[i], i);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 64);
    vw__free(ctx, p);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

static void test_volume_overflow(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = NULL;
    size_t dim[3] = { SIZE_MAX / 4, 4, 4 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U16), VW_ERR_LIMIT);
    size_t zero[3] = { 0, 4, 4 };
    assert_int_equal(vw_volume_new(ctx, &v, zero, VW_U16), VW_ERR_ARG);
    vw_ctx_free(ctx);
}

typedef struct { long *out; } sq_arg;
static void square(void *arg, size_t b, size_t e, int w)
{
    (void)w;
    sq_arg *a = arg;
    for (size_t n = b; n < e; n++)
        a->out[n] = (long)(n * n);
}

static void test_parallel_for(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    long out[1000];
    for (int t = 1; t <= 4; t++) {
        memset(out, 0, sizeof out);
        sq_arg a = { out };
        assert_int_equal(vw__parallel_for(ctx, t, 1000, 7, square, &a), VW_OK);
        for (size_t n = 0; n < 1000; n++)
            assert_int_equal(out[n], (long)(n * n));
    }
    vw_ctx_free(ctx);
}

typedef struct { long *out; vw_ctx *ctx; } int_arg;
static void square_then_stop(void *arg, size_t b, size_t e, int w)
{
    (void)w;
    int_arg *a = arg;
    for (size_t n = b; n < e; n++) {
        a->out[n] = (long)(n * n);
        if (n == 100)
            vw_ctx_interrupt(a->ctx);
    }
}

/* The interruptible loop deals no chunk after the interrupt and says so;
 * the plain one ignores it.  The precompute uses the first, so that an
 * interrupted classification returns VW_ERR_INTERRUPTED and nothing else. */
static void test_parallel_for_interrupt(void **state)
{
    (void)state;
    long out[1000];
    for (int t = 1; t <= 4; t++) {
        vw_ctx *ctx = vw_ctx_new(NULL);
        int_arg a = { out, ctx };
        memset(out, 0, sizeof out);
        assert_int_equal(vw__parallel_for_int(ctx, t, 1000, 7, square_then_stop, &a),
                         VW_ERR_INTERRUPTED);
        assert_int_equal(out[100], 100 * 100);
        assert_int_equal(out[999], 0); /* at most t - 1 chunks were in flight */
        assert_int_equal(vw_ctx_status(ctx), VW_ERR_INTERRUPTED);
        memset(out, 0, sizeof out);
        assert_int_equal(vw__parallel_for(ctx, t, 1000, 7, square_then_stop, &a), VW_OK);
        assert_int_equal(out[999], 999L * 999);
        vw_ctx_free(ctx);
    }
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = NULL;
    vw_classified *cv = NULL;
    vw_params p;
    vw_params_init(&p);
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 32), VW_OK);
    vw_ctx_interrupt(ctx);
    assert_int_equal(vw_classify_volume(ctx, &cv, v, &p), VW_ERR_INTERRUPTED);
    assert_null(cv);
    assert_non_null(strstr(vw_ctx_error(ctx), "interrupted"));
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* Contexts that share a budget (vw_ctx_share_memory) cannot pass it
 * together, though each alone would fit; the owner sees their total. */
static void test_shared_budget(void **state)
{
    (void)state;
    vw_ctx *owner = vw_ctx_new(NULL), *a = vw_ctx_new(NULL), *b = vw_ctx_new(NULL);
    vw_ctx_set_max_memory(owner, 1000);
    vw_ctx_share_memory(a, owner);
    vw_ctx_share_memory(b, a); /* a's budget is owner's: passed on */
    void *pa = vw__malloc(a, 600);
    assert_non_null(pa);
    assert_null(vw__malloc(b, 600));
    assert_int_equal(vw_ctx_status(b), VW_ERR_LIMIT);
    assert_non_null(strstr(vw_ctx_error(b), "shared with other contexts"));
    assert_int_equal(vw_ctx_memory_in_use(b), 0);
    void *pb = vw__malloc(b, 300);
    assert_non_null(pb);
    assert_int_equal(vw_ctx_memory_in_use(owner), 900);
    assert_null(vw__malloc(owner, 200));
    /* realloc charges the difference */
    assert_null(vw__realloc(b, pb, 500));
    pb = vw__realloc(b, pb, 100);
    assert_non_null(pb);
    assert_int_equal(vw_ctx_memory_in_use(owner), 700);
    assert_int_equal(vw_ctx_memory_in_use(b), 100);
    vw__free(a, pa);
    vw__free(b, pb);
    assert_int_equal(vw_ctx_memory_in_use(owner), 0);
    assert_int_equal(vw_ctx_memory_peak(owner), 900);
    vw_ctx_free(a);
    vw_ctx_free(b);
    vw_ctx_free(owner);
}

/* Two threads allocating through two contexts of one budget: the total
 * never passes it (the check and the charge are one atomic step). */
#ifndef VW_NO_THREADS
typedef struct { vw_ctx *ctx; int got; } grab_arg;
static void *grab(void *u)
{
    grab_arg *g = u;
    void *p[64];
    /* 200 rounds, and more until this thread has had some of the budget:
     * on a loaded machine the other may be descheduled holding all of it
     * for the whole of this thread's 200 (bounded, so a defect fails) */
    for (long round = 0; round < 200 || (g->got == 0 && round < 2000000); round++) {
        int n = 0;
        while (n < 64 && (p[n] = vw__malloc_optional(g->ctx, 100)) != NULL)
            n++;
        g->got += n;
        if (n == 0)
            sched_yield();
        while (n > 0)
            vw__free(g->ctx, p[--n]);
    }
    return NULL;
}
#endif

static void test_shared_budget_threads(void **state)
{
    (void)state;
#ifndef VW_NO_THREADS
    vw_ctx *owner = vw_ctx_new(NULL);
    vw_ctx_set_max_memory(owner, 100 * 40);
    grab_arg g[2];
    pthread_t t[2];
    for (int i = 0; i < 2; i++) {
        g[i].ctx = vw_ctx_new(NULL);
        g[i].got = 0;
        vw_ctx_share_memory(g[i].ctx, owner);
        assert_int_equal(pthread_create(&t[i], NULL, grab, &g[i]), 0);
    }
    for (int i = 0; i < 2; i++) {
        pthread_join(t[i], NULL);
        assert_true(g[i].got > 0);
        vw_ctx_free(g[i].ctx);
    }
    assert_true(vw_ctx_memory_peak(owner) <= 100 * 40);
    assert_int_equal(vw_ctx_memory_in_use(owner), 0);
    vw_ctx_free(owner);
#endif
}

/* An allocator that fails every allocation once armed. */
static void *armed_malloc(size_t n, void *u)
{
    return *(int *)u ? NULL : malloc(n);
}

/* A pool that cannot start: the items run serially, the call succeeds and
 * an error the context held before is still there, unchanged. */
static void test_parallel_for_pool_fails(void **state)
{
    (void)state;
    int armed = 0;
    vw_allocator al = { armed_malloc, NULL, NULL, &armed };
    vw_ctx *ctx = vw_ctx_new(&al);
    assert_non_null(ctx);
    long out[1000];
    sq_arg a = { out };
    armed = 1;
    memset(out, 0, sizeof out);
    assert_int_equal(vw__parallel_for(ctx, 2, 1000, 7, square, &a), VW_OK);
    for (size_t n = 0; n < 1000; n++)
        assert_int_equal(out[n], (long)(n * n));
    assert_int_equal(vw_ctx_status(ctx), VW_OK);
    assert_string_equal(vw_ctx_error(ctx), "");
    vw__err(ctx, VW_ERR_IO, "an earlier error");
    memset(out, 0, sizeof out);
    assert_int_equal(vw__parallel_for(ctx, 2, 1000, 7, square, &a), VW_OK);
    assert_int_equal(out[999], 999L * 999);
    assert_int_equal(vw_ctx_status(ctx), VW_ERR_IO);
    assert_string_equal(vw_ctx_error(ctx), "an earlier error");
    armed = 0;
    vw_ctx_free(ctx);
}

/* Apply M to a voxel position. */
static void apply(const double M[3][4], const double p[3], double q[3])
{
    for (int r = 0; r < 3; r++)
        q[r] = M[r][0] * p[0] + M[r][1] * p[1] + M[r][2] * p[2] + M[r][3];
}

static void test_camera_axis_view(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 100;
    size_t dim[3] = { 11, 11, 11 };
    double sp[3] = { 1, 1, 1 }, M[3][4], q[3];
    assert_int_equal(vw_view_matrix(ctx, M, &v, dim, sp), VW_OK);
    /* Up = +z, default: x to the right, z up, the viewer on the -y side. */
    double s = 100.0 / (2 * 0.5 * sqrt(300.0));
    double corner[3] = { 10, 0, 10 }; /* +x, -y, +z corner: right, top, near */
    apply(M, corner, q);
    assert_true(fabs(q[0] - (50 + 5 * s)) < 1e-9);
    assert_true(fabs(q[1] - (50 - 5 * s)) < 1e-9);
    assert_true(fabs(q[2] - 5 * s) < 1e-9);
    double center[3] = { 5, 5, 5 };
    apply(M, center, q);
    assert_true(fabs(q[0] - 50) < 1e-9 && fabs(q[1] - 50) < 1e-9 && fabs(q[2]) < 1e-9);
    /* azimuth 90: the viewer moves to the +x side, so +x comes nearest */
    v.azimuth = 90;
    assert_int_equal(vw_view_matrix(ctx, M, &v, dim, sp), VW_OK);
    double px[3] = { 10, 5, 5 };
    apply(M, px, q);
    assert_true(fabs(q[2] - 5 * s) < 1e-9 && fabs(q[0] - 50) < 1e-9);
    /* elevation 90: the viewer above, looking down: +z is nearest */
    v.azimuth = 0;
    v.elevation = 90;
    assert_int_equal(vw_view_matrix(ctx, M, &v, dim, sp), VW_OK);
    double pz[3] = { 5, 5, 10 };
    apply(M, pz, q);
    assert_true(fabs(q[2] - 5 * s) < 1e-9);
    vw_ctx_free(ctx);
}

static void test_camera_oblique_is_similarity(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_view v;
    vw_view_init(&v);
    v.azimuth = 33;
    v.elevation = -21;
    v.roll = 17;
    v.width = 300;
    v.height = 200;
    size_t dim[3] = { 20, 30, 10 };
    double sp[3] = { 1, 0.5, 2.5 }, M[3][4], q[3];
    assert_int_equal(vw_view_matrix(ctx, M, &v, dim, sp), VW_OK);
    double s = vw_view_scale(&v, dim, sp);
    /* columns of M / spacing are orthogonal with length s */
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double d = 0;
            for (int r = 0; r < 3; r++)
                d += M[r][a] / sp[a] * M[r][b] / sp[b];
            assert_true(fabs(d - (a == b ? s * s : 0)) < 1e-9 * s * s);
        }
    /* every corner lies inside the image (the bounding sphere fits) */
    for (int c = 0; c < 8; c++) {
        double p[3] = { (c & 1) ? 19 : 0, (c & 2) ? 29 : 0, (c & 4) ? 9 : 0 };
        apply(M, p, q);
        assert_true(q[0] >= 0 && q[0] <= 300 && q[1] >= 0 && q[1] <= 200);
    }
    /* the determinant keeps handedness: (x right, y down, z near) is a
     * left-handed frame, so det(M) < 0 */
    double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                 M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                 M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
    assert_true(det < 0);
    vw_view bad = v;
    bad.zoom = 0;
    assert_int_equal(vw_view_matrix(ctx, M, &bad, dim, sp), VW_ERR_ARG);
    vw_ctx_free(ctx);
}

/* `channels` is the one name of the channel count; `color`, its former
 * name in vw_classified and vw_params, must stay the same storage so that
 * code written against it keeps working. */
static void test_channel_count_alias(void **state)
{
    (void)state;
    vw_params p;
    vw_params_init(&p);
    assert_int_equal(p.channels, 1);
    p.color = 3;
    assert_int_equal(p.channels, 3);
    assert_int_equal(offsetof(vw_params, color), offsetof(vw_params, channels));
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 2, 2, 2 };
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = NULL;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 3), VW_OK);
    assert_int_equal(cv->channels, 3);
    assert_int_equal(cv->color, 3);
    assert_int_equal(offsetof(vw_classified, color), offsetof(vw_classified, channels));
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_calloc_overflow),
        cmocka_unit_test(test_alloc_hook_failure),
        cmocka_unit_test(test_alloc_hook_misaligned),
        cmocka_unit_test(test_alloc_hook_misaligned_realloc),
        cmocka_unit_test(test_volume_overflow),
        cmocka_unit_test(test_parallel_for),
        cmocka_unit_test(test_parallel_for_pool_fails),
        cmocka_unit_test(test_parallel_for_interrupt),
        cmocka_unit_test(test_shared_budget),
        cmocka_unit_test(test_shared_budget_threads),
        cmocka_unit_test(test_camera_axis_view),
        cmocka_unit_test(test_camera_oblique_is_similarity),
        cmocka_unit_test(test_channel_count_alias),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
