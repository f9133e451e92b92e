/* test_rle.c - the three run-length encodings decode to the dense volume;
 * the streaming builder gives a reference encoder's bytes. */
#include "testutil.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "rle_build.h"
#include "vw_test.h" /* vw_rle_decode */

/* A random classified volume: blocks of opacity noise, some runs longer
 * than 255 voxels (split runs), some all-transparent scanlines. */
static vw_classified *noise_volume(vw_ctx *ctx, const size_t dim[3], int color, unsigned seed)
{
    vw_classified *cv;
    double sp[3] = { 1, 1, 1 };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, color), VW_OK);
    srand(seed);
    size_t n = dim[0] * dim[1] * dim[2];
    int vb = color + 1;
    int mode = 0;
    for (size_t v = 0; v < n; v++) {
        if (rand() % 40 == 0)
            mode = rand() % 3; /* 0: transparent stretch, 1: opaque, 2: noise */
        uint8_t *p = cv->data + v * vb;
        for (int c = 0; c < color; c++)
            p[c] = (uint8_t)rand();
        p[color] = mode == 0 ? (uint8_t)(rand() % 3) : mode == 1 ? 255 : (uint8_t)rand();
    }
    return cv;
}

static void check_roundtrip(const size_t dim[3], int color, double min_opacity, unsigned seed)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = noise_volume(ctx, dim, color, seed), *dec;
    double sp[3] = { 1, 1, 1 };
    assert_int_equal(vw_classified_new(ctx, &dec, dim, sp, color), VW_OK);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, min_opacity), VW_OK);
    /* the expected decoding: transparent voxels all zero */
    int vb = color + 1;
    size_t n = dim[0] * dim[1] * dim[2], opaque = 0;
    for (size_t v = 0; v < n; v++) {
        uint8_t *p = cv->data + v * vb;
        if (p[color] / 255.0 <= min_opacity)
            memset(p, 0, (size_t)vb);
        else
            opaque++;
    }
    assert_int_equal(vw_rle_voxels(rle), opaque);
    for (int axis = 0; axis < 3; axis++) {
        memset(dec->data, 0x5a, n * vb);
        assert_int_equal(vw_rle_decode(rle, axis, dec), VW_OK);
        assert_memory_equal(dec->data, cv->data, n * vb);
        size_t lines = rle->axis[axis].nj * rle->axis[axis].nk;
        assert_int_equal(vw_rle_bytes(rle, axis),
                         rle->axis[axis].nruns + opaque * vb + 8 * (lines + 1));
    }
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_classified_free(dec);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

static void test_rle_gray_roundtrip(void **state)
{
    (void)state;
    size_t dim[3] = { 23, 17, 11 };
    check_roundtrip(dim, 1, 0.0, 1);
    check_roundtrip(dim, 1, 0.05, 2);
}

static void test_rle_rgb_roundtrip(void **state)
{
    (void)state;
    size_t dim[3] = { 13, 19, 29 };
    check_roundtrip(dim, 3, 0.0, 3);
    check_roundtrip(dim, 3, 0.3, 4);
}

/* Scanlines longer than 255 voxels along each axis in turn. */
static void test_rle_long_runs(void **state)
{
    (void)state;
    size_t a[3] = { 600, 3, 2 }, b[3] = { 2, 600, 3 }, c[3] = { 3, 2, 600 };
    check_roundtrip(a, 1, 0.0, 5);
    check_roundtrip(b, 3, 0.0, 6);
    check_roundtrip(c, 1, 0.01, 7);
}

/* An all-opaque volume costs the voxel bytes plus a few run bytes per
 * scanline; an empty one holds no voxels. */
static void test_rle_size(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 32, 32, 32 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 3), VW_OK);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    assert_int_equal(vw_rle_voxels(rle), 0);
    vw_rle_free(rle);
    for (size_t v = 0; v < 32 * 32 * 32; v++)
        cv->data[4 * v + 3] = 200;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    assert_int_equal(vw_rle_voxels(rle), 32 * 32 * 32);
    for (int axis = 0; axis < 3; axis++)
        assert_true(vw_rle_bytes(rle, axis) <= 5 * vw_rle_voxels(rle));
    vw_rle_free(rle);
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 1.5), VW_ERR_ARG);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- the streaming builder against a reference encoder ---- */

/* The encoding of shearwarp.h written the plain way, voxel by voxel, for
 * the axis order perm: the oracle of the builder's bit tricks. */
typedef struct ref_axis {
    uint32_t *run_off, *vox_off;
    uint8_t *runs, *vox;
    size_t nruns, nvox;
} ref_axis;

static size_t ref_put(uint8_t *runs, size_t nr, size_t len)
{
    while (len > 255) {
        runs[nr++] = 255;
        runs[nr++] = 0;
        len -= 255;
    }
    runs[nr++] = (uint8_t)len;
    return nr;
}

static void ref_encode(const vw_classified *cv, double min_opacity, const int perm[3],
                       ref_axis *r)
{
    size_t n[3] = { cv->dim[perm[0]], cv->dim[perm[1]], cv->dim[perm[2]] };
    size_t st[3] = { 1, cv->dim[0], cv->dim[0] * cv->dim[1] };
    int vb = cv->color + 1;
    size_t lines = n[1] * n[2], total = cv->dim[0] * cv->dim[1] * cv->dim[2];
    r->run_off = calloc(lines + 1, sizeof *r->run_off);
    r->vox_off = calloc(lines + 1, sizeof *r->vox_off);
    r->runs = calloc(3 * total + 2 * lines + 1, 1);
    r->vox = calloc(total + 1, (size_t)vb);
    assert_non_null(r->run_off);
    assert_non_null(r->vox_off);
    assert_non_null(r->runs);
    assert_non_null(r->vox);
    size_t nr = 0, nv = 0;
    for (size_t k = 0; k < n[2]; k++)
        for (size_t j = 0; j < n[1]; j++) {
            size_t s = k * n[1] + j;
            r->run_off[s] = (uint32_t)nr;
            r->vox_off[s] = (uint32_t)nv;
            size_t i = 0;
            while (i < n[0]) {
                for (int kind = 0; kind < 2; kind++) {
                    size_t len = 0;
                    for (; i < n[0]; i++, len++) {
                        const uint8_t *v =
                            cv->data + (i * st[perm[0]] + j * st[perm[1]] + k * st[perm[2]]) * vb;
                        if ((v[vb - 1] / 255.0 > min_opacity) != kind)
                            break;
                        if (kind)
                            memcpy(r->vox + nv++ * vb, v, (size_t)vb);
                    }
                    nr = ref_put(r->runs, nr, len);
                }
            }
        }
    r->run_off[lines] = (uint32_t)nr;
    r->vox_off[lines] = (uint32_t)nv;
    r->nruns = nr;
    r->nvox = nv;
}

static void ref_free(ref_axis *r)
{
    free(r->run_off);
    free(r->vox_off);
    free(r->runs);
    free(r->vox);
}

static void assert_axis_equal(const vw_rle *rle, int c, const ref_axis *r)
{
    const vw__rle_axis *ax = &rle->axis[c];
    size_t lines = ax->nj * ax->nk;
    assert_int_equal(ax->nruns, r->nruns);
    assert_int_equal(rle->nvox, r->nvox);
    assert_memory_equal(ax->run_off, r->run_off, (lines + 1) * sizeof *r->run_off);
    assert_memory_equal(ax->vox_off, r->vox_off, (lines + 1) * sizeof *r->vox_off);
    if (r->nruns)
        assert_memory_equal(ax->runs, r->runs, r->nruns);
    if (r->nvox)
        assert_memory_equal(ax->vox, r->vox, r->nvox * (size_t)(rle->color + 1));
}

/* A source that copies slices of a dense volume into the builder's buffer
 * and checks the ranges come in order; fails at slice `fail_at` if set. */
typedef struct copy_src {
    const vw_classified *cv;
    vw_ctx *ctx;
    size_t next;
    long fail_at;
    int calls;
} copy_src;

static int copy_slices(void *user, size_t k0, size_t k1, uint8_t *buf, const uint8_t **out)
{
    copy_src *c = user;
    size_t slice = c->cv->dim[0] * c->cv->dim[1] * (size_t)(c->cv->color + 1);
    assert_int_equal(k0, c->next);
    assert_true(k1 > k0 && k1 <= c->cv->dim[2]);
    assert_non_null(buf);
    c->next = k1;
    c->calls++;
    if (c->fail_at >= 0 && (size_t)c->fail_at >= k0 && (size_t)c->fail_at < k1)
        return vw__err(c->ctx, VW_ERR_IO, "reading slice %ld: test failure", c->fail_at);
    memcpy(buf, c->cv->data + k0 * slice, (k1 - k0) * slice);
    *out = buf;
    return VW_OK;
}

/* Streams cv (copied slab by slab) with the axis orders `perm` (NULL: the
 * renderer's) and checks every axis byte for byte against the reference;
 * with perm NULL also against vw_rle_build of the dense volume. */
static void check_stream(vw_ctx *ctx, const vw_classified *cv, double min_opacity,
                         const int perm[3][3])
{
    copy_src cs = { cv, ctx, 0, -1, 0 };
    vw__slice_src src = { copy_slices, &cs, 0 };
    vw_rle *rle, *dense;
    assert_int_equal(vw__rle_stream_perm(ctx, &rle, cv->dim, cv->spacing, cv->color,
                                         min_opacity, &src, perm), VW_OK);
    assert_int_equal(cs.next, cv->dim[2]);
    for (int c = 0; c < 3; c++) {
        int p[3];
        if (perm)
            memcpy(p, perm[c], sizeof p);
        else
            vw__axis_perm(c, cv->spacing, p);
        ref_axis ref;
        ref_encode(cv, min_opacity, p, &ref);
        assert_axis_equal(rle, c, &ref);
        ref_free(&ref);
    }
    if (!perm) {
        assert_int_equal(vw_rle_build(ctx, &dense, cv, min_opacity), VW_OK);
        for (int c = 0; c < 3; c++) {
            const vw__rle_axis *a = &rle->axis[c], *b = &dense->axis[c];
            size_t lines = a->nj * a->nk;
            assert_int_equal(a->nruns, b->nruns);
            assert_memory_equal(a->run_off, b->run_off, (lines + 1) * 4);
            assert_memory_equal(a->vox_off, b->vox_off, (lines + 1) * 4);
            assert_memory_equal(a->runs, b->runs, a->nruns ? a->nruns : 1);
            assert_memory_equal(a->vox, b->vox, rle->nvox * (size_t)rle->vbytes);
        }
        vw_rle_free(dense);
    }
    vw_rle_free(rle);
}

/* Odd sizes around the 64-voxel mask words, thin volumes, scanlines
 * longer than 255 voxels along each axis; gray and RGB; min opacity 0
 * and 0.05. */
static void test_rle_stream_equals_reference(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    static const size_t dims[][3] = { { 23, 17, 11 }, { 64, 5, 9 }, { 65, 7, 3 },
                                      { 130, 3, 10 }, { 1, 1, 1 },  { 3, 70, 19 },
                                      { 300, 2, 3 },  { 2, 300, 2 }, { 3, 2, 300 } };
    for (size_t d = 0; d < sizeof dims / sizeof dims[0]; d++)
        for (int color = 1; color <= 3; color += 2)
            for (int m = 0; m < 2; m++) {
                vw_classified *cv = noise_volume(ctx, dims[d], color, (unsigned)(d * 4 + color + m));
                check_stream(ctx, cv, m ? 0.05 : 0.0, NULL);
                vw_classified_free(cv);
            }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Every scanline order an axis may be given (i' and j' swapped or not,
 * for each axis): the builder has a different loop for scanlines along
 * x, along y and across the slices, and vw__axis_perm may pick any. */
static void test_rle_stream_every_axis_order(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    static const size_t dims[][3] = { { 67, 13, 29 }, { 5, 71, 260 } };
    for (size_t d = 0; d < 2; d++)
        for (int color = 1; color <= 3; color += 2) {
            vw_classified *cv = noise_volume(ctx, dims[d], color, (unsigned)(40 + d + color));
            for (int swap = 0; swap < 8; swap++) {
                int perm[3][3];
                for (int c = 0; c < 3; c++) {
                    int a = (c + 1) % 3, b = (c + 2) % 3, sw = (swap >> c) & 1;
                    perm[c][0] = sw ? b : a;
                    perm[c][1] = sw ? a : b;
                    perm[c][2] = c;
                }
                check_stream(ctx, cv, 0.05, (const int(*)[3])perm);
            }
            vw_classified_free(cv);
        }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Scanlines of 255, 256 and 257 voxels that are all transparent or all
 * opaque (one run too long for a byte: 255, 0, 1) next to mixed ones,
 * along each axis in turn. */
static void test_rle_stream_uniform_lines(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (size_t n = 255; n <= 257; n++)
        for (int a = 0; a < 3; a++) {
            size_t dim[3] = { 3, 4, 5 };
            dim[a] = n;
            vw_classified *cv = noise_volume(ctx, dim, 1, (unsigned)(n + a));
            for (size_t k = 0; k < dim[2]; k++)
                for (size_t j = 0; j < dim[1]; j++)
                    for (size_t i = 0; i < dim[0]; i++) {
                        size_t c[3] = { i, j, k }, o = (c[(a + 1) % 3] + 2 * c[(a + 2) % 3]) % 3;
                        uint8_t *v = cv->data + ((k * dim[1] + j) * dim[0] + i) * 2;
                        if (o < 2)
                            v[1] = o ? 255 : 0; /* a uniform line along a */
                    }
            check_stream(ctx, cv, 0.0, NULL);
            vw_classified_free(cv);
        }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* The same bytes with 1, 2 and 3 threads. */
static void test_rle_stream_threads(void **state)
{
    (void)state;
    size_t dim[3] = { 70, 33, 41 };
    for (int t = 1; t <= 3; t++) {
        vw_ctx *ctx = vw_ctx_new(NULL);
        vw_ctx_set_threads(ctx, t);
        vw_classified *cv = noise_volume(ctx, dim, 3, 77);
        check_stream(ctx, cv, 0.05, NULL);
        vw_classified_free(cv);
        vw_ctx_free(ctx);
    }
}

/* A failing source: its status and message come out, nothing is left. */
static void test_rle_stream_source_error(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 20, 20, 40 };
    vw_classified *cv = noise_volume(ctx, dim, 1, 9);
    size_t before = vw_ctx_memory_in_use(ctx);
    copy_src cs = { cv, ctx, 0, 30, 0 };
    vw__slice_src src = { copy_slices, &cs, 0 };
    vw_rle *rle = (vw_rle *)&cs;
    assert_int_equal(vw__rle_stream(ctx, &rle, dim, cv->spacing, 1, 0.05, &src), VW_ERR_IO);
    assert_null(rle);
    assert_non_null(strstr(vw_ctx_error(ctx), "reading slice 30: test failure"));
    assert_int_equal(vw_ctx_memory_in_use(ctx), before);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* An interrupted context stops before the next slab with its own status;
 * nothing is left. */
static void test_rle_stream_interrupted(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 20, 20, 40 };
    vw_classified *cv = noise_volume(ctx, dim, 1, 19);
    size_t before = vw_ctx_memory_in_use(ctx);
    vw_ctx_interrupt(ctx);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.05), VW_ERR_INTERRUPTED);
    assert_null(rle);
    assert_non_null(strstr(vw_ctx_error(ctx), "interrupted"));
    assert_int_equal(vw_ctx_memory_in_use(ctx), before);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* An allocator failing its Nth call, for every N of a streamed build. */
typedef struct failing {
    atomic_long calls, live;
    long fail_at;
} failing;

static void *f_malloc(size_t n, void *u)
{
    failing *f = u;
    if (atomic_fetch_add(&f->calls, 1) + 1 == f->fail_at)
        return NULL;
    void *p = malloc(n);
    if (p)
        atomic_fetch_add(&f->live, 1);
    return p;
}

static void *f_realloc(void *p, size_t n, void *u)
{
    failing *f = u;
    if (atomic_fetch_add(&f->calls, 1) + 1 == f->fail_at)
        return NULL;
    return realloc(p, n);
}

static void f_free(void *p, void *u)
{
    failing *f = u;
    if (p)
        atomic_fetch_sub(&f->live, 1);
    free(p);
}

static void test_rle_stream_every_allocation_may_fail(void **state)
{
    (void)state;
    size_t dim[3] = { 40, 30, 50 };
    vw_ctx *plain = vw_ctx_new(NULL);
    vw_classified *cv = noise_volume(plain, dim, 3, 11);
    for (int with_realloc = 0; with_realloc < 2; with_realloc++) {
        long total = 0;
        for (long n = 2;; n++) {
            failing f;
            atomic_init(&f.calls, 0);
            atomic_init(&f.live, 0);
            f.fail_at = n;
            vw_allocator a = { f_malloc, with_realloc ? f_realloc : NULL, f_free, &f };
            vw_ctx *ctx = vw_ctx_new(&a);
            assert_non_null(ctx);
            vw_ctx_set_threads(ctx, 2);
            copy_src cs = { cv, ctx, 0, -1, 0 };
            vw__slice_src src = { copy_slices, &cs, 0 };
            vw_rle *rle = NULL;
            int st = vw__rle_stream(ctx, &rle, dim, cv->spacing, 3, 0.05, &src);
            vw_rle_free(rle);
            vw_ctx_free(ctx);
            long calls = atomic_load(&f.calls);
            assert_int_equal(atomic_load(&f.live), 0);
            if (calls < n) { /* call n was never made: every call has failed once */
                assert_int_equal(st, VW_OK);
                total = n - 1;
                break;
            }
            /* the worker pool falls back to one thread when it cannot start */
            if (st != VW_OK) {
                assert_int_equal(st, VW_ERR_NOMEM);
                assert_null(rle);
            }
        }
        assert_true(total > 8);
    }
    vw_classified_free(cv);
    vw_ctx_free(plain);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rle_gray_roundtrip),
        cmocka_unit_test(test_rle_rgb_roundtrip),
        cmocka_unit_test(test_rle_long_runs),
        cmocka_unit_test(test_rle_size),
        cmocka_unit_test(test_rle_stream_equals_reference),
        cmocka_unit_test(test_rle_stream_every_axis_order),
        cmocka_unit_test(test_rle_stream_uniform_lines),
        cmocka_unit_test(test_rle_stream_threads),
        cmocka_unit_test(test_rle_stream_source_error),
        cmocka_unit_test(test_rle_stream_interrupted),
        cmocka_unit_test(test_rle_stream_every_allocation_may_fail),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
