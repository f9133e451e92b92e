/* test_embedded.c - the embedded profile: allocation hooks, failure of any
 * allocation, no global mutable state, the THREADS=0 build, no allocation
 * per frame, contexts in parallel threads. */
#include "testutil.h"

#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "vw_internal.h"

/* ---- a counting allocator that can fail its Nth call ---------------- */

/* Counters are atomic: the context's worker threads allocate too. */
typedef struct hooks {
    atomic_long calls;   /* malloc + realloc calls */
    atomic_long mallocs, reallocs, frees;
    atomic_long live;    /* blocks allocated and not yet freed */
    long fail_at;        /* the call that returns NULL (0: none) */
} hooks;

static void hooks_init(hooks *h, long fail_at)
{
    atomic_init(&h->calls, 0);
    atomic_init(&h->mallocs, 0);
    atomic_init(&h->reallocs, 0);
    atomic_init(&h->frees, 0);
    atomic_init(&h->live, 0);
    h->fail_at = fail_at;
}

static void *h_malloc(size_t n, void *u)
{
    hooks *h = u;
    if (atomic_fetch_add(&h->calls, 1) + 1 == h->fail_at)
        return NULL;
    void *p = malloc(n);
    if (p) {
        atomic_fetch_add(&h->mallocs, 1);
        atomic_fetch_add(&h->live, 1);
    }
    return p;
}

static void *h_realloc(void *ptr, size_t n, void *u)
{
    hooks *h = u;
    if (atomic_fetch_add(&h->calls, 1) + 1 == h->fail_at)
        return NULL;
    void *p = realloc(ptr, n);
    if (p)
        atomic_fetch_add(&h->reallocs, 1);
    return p;
}

static void h_free(void *p, void *u)
{
    hooks *h = u;
    if (!p)
        return;
    atomic_fetch_add(&h->frees, 1);
    atomic_fetch_sub(&h->live, 1);
    free(p);
}

static vw_ctx *hooked_ctx(hooks *h, int with_realloc)
{
    vw_allocator a = { h_malloc, with_realloc ? h_realloc : NULL, h_free, h };
    return vw_ctx_new(&a);
}

/* ---- a workload that touches every allocating stage there is -------- */

/* A 24^3 u16 volume with a bright sphere: enough structure for the
 * percentile sort, small enough to repeat once per allocation. */
static int make_sphere(vw_ctx *ctx, vw_volume **out)
{
    size_t dim[3] = { 24, 24, 24 };
    int st = vw_volume_new(ctx, out, dim, VW_U16);
    if (st != VW_OK)
        return st;
    uint16_t *d = (*out)->data;
    for (size_t k = 0; k < 24; k++)
        for (size_t j = 0; j < 24; j++)
            for (size_t i = 0; i < 24; i++) {
                double x = (double)i - 11.5, y = (double)j - 11.5, z = (double)k - 11.5;
                d[(k * 24 + j) * 24 + i] = x * x + y * y + z * z < 64 ? 3000 : 100 + (uint16_t)i;
            }
    return VW_OK;
}

typedef struct { uint32_t *out; } fill_arg;
static void fill_range(void *arg, size_t b, size_t e, int worker)
{
    (void)worker;
    fill_arg *a = arg;
    for (size_t n = b; n < e; n++)
        a->out[n] = (uint32_t)(n * 2654435761u);
}

/* FNV-1a over bytes: a result fingerprint to compare runs. */
static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ c[i]) * 1099511628211u;
    return h;
}

static void view_at(vw_view *v, double azimuth, double elevation, int size)
{
    vw_view_init(v);
    v->azimuth = azimuth;
    v->elevation = elevation;
    v->width = v->height = size;
}

/* phantom -> classify -> rle -> shear-warp (2 views) and ray cast (1). */
static int render_all(vw_ctx *ctx, uint64_t *h, vw_image *img)
{
    vw_volume *ph = NULL;
    vw_classified *cv = NULL;
    vw_rle *rle = NULL;
    vw_shearwarp *sw = NULL;
    vw_params par;
    vw_render_opts ro;
    vw_view v;
    int st;
    vw_params_init(&par);
    vw_render_opts_init(&ro);
    if ((st = vw_phantom(ctx, &ph, "shells", 20)) != VW_OK ||
        (st = vw_classify_volume(ctx, &cv, ph, &par)) != VW_OK ||
        (st = vw_rle_build(ctx, &rle, cv, ro.min_opacity)) != VW_OK ||
        (st = vw_shearwarp_new(ctx, &sw, rle)) != VW_OK)
        goto done;
    vw_image frame = *img;
    frame.channels = cv->color;
    for (int a = 0; a < 2; a++) {
        view_at(&v, 30.0 + 50.0 * a, 20, img->width);
        if ((st = vw_shearwarp_render(sw, &frame, &v, &ro)) != VW_OK)
            goto done;
        *h = fnv(*h, frame.data, frame.stride * (size_t)frame.height);
    }
    if ((st = vw_raycast(ctx, &frame, cv, &v, &ro)) != VW_OK)
        goto done;
    *h = fnv(*h, frame.data, frame.stride * (size_t)frame.height);
done:
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_volume_free(ph);
    return st;
}

/* Runs the whole library path and frees everything it made, whatever
 * happens.  Returns the first error; *print is a fingerprint of the
 * results when it returns VW_OK. */
static int full_run(vw_ctx *ctx, uint64_t *print)
{
    vw_volume *vol = NULL, *fl = NULL;
    vw_classified *cv = NULL;
    vw_image *img = NULL;
    uint32_t *buf = NULL;
    uint64_t h = 1469598103934665603u;
    double p[3] = { 5, 50, 95 }, q[3];
    vw_stats s;
    int st;

    vw_ctx_set_threads(ctx, 2);
    if ((st = make_sphere(ctx, &vol)) != VW_OK)
        goto done;
    if ((st = vw_volume_stats(ctx, vol, &s)) != VW_OK)
        goto done;
    h = fnv(h, &s.mean, sizeof s.mean);
    if ((st = vw_volume_percentiles(ctx, vol, p, 3, q)) != VW_OK)
        goto done;
    h = fnv(h, q, sizeof q);
    /* a float copy takes the sorting path of the percentiles */
    if ((st = vw_volume_new(ctx, &fl, vol->dim, VW_F32)) != VW_OK)
        goto done;
    for (size_t n = 0; n < vw_volume_count(vol); n++)
        ((float *)fl->data)[n] = (float)vw_volume_get_index(vol, n);
    if ((st = vw_volume_percentiles(ctx, fl, p, 3, q)) != VW_OK)
        goto done;
    h = fnv(h, q, sizeof q);
    double sp[3] = { 1, 1, 1 };
    if ((st = vw_classified_new(ctx, &cv, vol->dim, sp, 3)) != VW_OK)
        goto done;
    if ((st = vw_image_new(ctx, &img, 32, 32, 3, 8)) != VW_OK)
        goto done;
    /* the worker pool's own allocations */
    if (!(buf = vw__malloc(ctx, 4096 * sizeof *buf))) {
        st = vw_ctx_status(ctx);
        goto done;
    }
    fill_arg fa = { buf };
    if ((st = vw__parallel_for(ctx, 2, 4096, 64, fill_range, &fa)) != VW_OK)
        goto done;
    h = fnv(h, buf, 4096 * sizeof *buf);
    /* Levoy's pipeline on the caller-owned-free path: phantom, classify,
     * encode, render with both renderers into the image made above */
    if ((st = render_all(ctx, &h, img)) != VW_OK)
        goto done;
    *print = h;
done:
    vw__free(ctx, buf);
    vw_image_free(img);
    vw_classified_free(cv);
    vw_volume_free(fl);
    vw_volume_free(vol);
    return st;
}

/* ---- tests ----------------------------------------------------------- */

static void test_hooks_see_every_allocation(void **state)
{
    (void)state;
    hooks h;
    hooks_init(&h, 0);
    vw_ctx *ctx = hooked_ctx(&h, 1);
    assert_non_null(ctx);
    uint64_t print;
    assert_int_equal(full_run(ctx, &print), VW_OK);
    /* every counted allocation went through the hooks (+1: the context) */
    assert_int_equal((long)vw_ctx_alloc_count(ctx) + 1,
                     atomic_load(&h.mallocs) + atomic_load(&h.reallocs));
    assert_true(atomic_load(&h.mallocs) > 5);
    /* all that stays is the context's worker pool (a few hundred bytes) */
    assert_true(vw_ctx_memory_in_use(ctx) < 1024);
    assert_true(vw_ctx_memory_peak(ctx) >= 24 * 24 * 24 * 4);
    vw_ctx_free(ctx);
    assert_int_equal(atomic_load(&h.live), 0);
    assert_int_equal(atomic_load(&h.frees), atomic_load(&h.mallocs));
}

/* Fails call N of the allocator for every N a full run makes: each run
 * must end in VW_ERR_NOMEM with a message (or, where the library has a
 * fallback, succeed with the same result), hold nothing, leak nothing.
 * The sanitizer build proves there is no crash or stray access. */
static void fail_each_call(int with_realloc)
{
    hooks h;
    hooks_init(&h, 0);
    vw_ctx *ctx = hooked_ctx(&h, with_realloc);
    uint64_t ref = 0;
    assert_int_equal(full_run(ctx, &ref), VW_OK);
    vw_ctx_free(ctx);
    long total = atomic_load(&h.calls);
    assert_true(total > 5);
    for (long n = 1; n <= total; n++) {
        hooks_init(&h, n);
        ctx = hooked_ctx(&h, with_realloc);
        if (!ctx) {
            assert_int_equal(n, 1); /* the context's own allocation */
            continue;
        }
        uint64_t print = 0;
        int st = full_run(ctx, &print);
        if (st == VW_OK) {
            assert_true(print == ref);
        } else {
            if (st != VW_ERR_NOMEM)
                fail_msg("allocation %ld of %ld failed: status %d (%s), want NOMEM", n, total,
                         st, vw_ctx_error(ctx));
            assert_true(strlen(vw_ctx_error(ctx)) > 0);
        }
        /* at most the context's worker pool stays; a leaked block shows
         * up below, since vw_ctx_free does not free it */
        assert_true(vw_ctx_memory_in_use(ctx) < 1024);
        vw_ctx_free(ctx);
        if (atomic_load(&h.live) != 0)
            fail_msg("allocation %ld of %ld failed: %ld blocks leaked", n, total,
                     atomic_load(&h.live));
    }
}

static void test_every_allocation_may_fail(void **state)
{
    (void)state;
    fail_each_call(1);
}

static void test_every_allocation_may_fail_emulated_realloc(void **state)
{
    (void)state;
    fail_each_call(0);
}

/* Without a realloc hook, realloc is malloc + copy + free through the
 * caller's hooks: the C library never sees the caller's blocks. */
static void test_realloc_emulated(void **state)
{
    (void)state;
    hooks h;
    hooks_init(&h, 0);
    vw_ctx *ctx = hooked_ctx(&h, 0);
    unsigned char *p = vw__malloc(ctx, 100);
    assert_non_null(p);
    for (int i = 0; i < 100; i++)
        p[i] = (unsigned char)i;
    p = vw__realloc(ctx, p, 100000);
    assert_non_null(p);
    for (int i = 0; i < 100; i++)
        assert_int_equal(p[i], i);
    p = vw__realloc(ctx, p, 10);
    assert_non_null(p);
    assert_int_equal(p[9], 9);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 10);
    assert_int_equal(atomic_load(&h.reallocs), 0);
    assert_int_equal(atomic_load(&h.mallocs), 4); /* ctx + 3 */
    vw__free(ctx, p);
    vw_ctx_free(ctx);
    assert_int_equal(atomic_load(&h.live), 0);
}

/* The library's objects, as `objdump -t` lists them: no writable global
 * (.data / .bss / thread-local / common) may exist, since two contexts in
 * two threads must share nothing; no call to malloc & co outside core.c
 * (everything goes through the context's hooks); no exit / abort /
 * assert; and in the THREADS=0 build, no pthread symbol at all. */
static int forbidden_call(const char *member, const char *name)
{
    static const char *const alloc[] = { "malloc", "calloc", "realloc", "free", "strdup",
                                         "strndup", "posix_memalign", "aligned_alloc",
                                         "memalign", "valloc" };
    static const char *const never[] = { "exit", "_exit", "_Exit", "abort", "__assert_fail",
                                         "quick_exit" };
    for (size_t i = 0; i < sizeof never / sizeof never[0]; i++)
        if (strcmp(name, never[i]) == 0)
            return 1;
    if (strcmp(member, "core.o") != 0)
        for (size_t i = 0; i < sizeof alloc / sizeof alloc[0]; i++)
            if (strcmp(name, alloc[i]) == 0)
                return 1;
#ifdef VW_NO_THREADS
    if (strncmp(name, "pthread_", 8) == 0)
        return 1;
#endif
    return 0;
}

static int writable_section(const char *sec)
{
    if (strncmp(sec, ".data.rel.ro", 12) == 0)
        return 0;
    return strncmp(sec, ".data", 5) == 0 || strncmp(sec, ".bss", 4) == 0 ||
           strncmp(sec, ".tdata", 6) == 0 || strncmp(sec, ".tbss", 5) == 0 ||
           strcmp(sec, "*COM*") == 0 || strncmp(sec, ".sdata", 6) == 0 ||
           strncmp(sec, ".sbss", 5) == 0;
}

/* The library is C only (OpenImageIO's C++ is in the plugin
 * voxwarp-oiio.so): a program that links it needs no libstdc++. */
static int cxx_symbol(const char *name)
{
    return strncmp(name, "_Z", 2) == 0 || strncmp(name, "__cxa_", 6) == 0 ||
           strncmp(name, "__gxx_", 6) == 0 || strncmp(name, "DW.ref.", 7) == 0;
}

static void test_library_symbols(void **state)
{
    (void)state;
    char lib[4096], cmd[4200], line[1024], member[256] = "";
    const char *bin = tu_bin(), *slash = strrchr(bin, '/');
    const char *objdump = getenv("OBJDUMP");
    snprintf(lib, sizeof lib, "%.*slibvoxwarp.a", slash ? (int)(slash - bin + 1) : 0, bin);
    snprintf(cmd, sizeof cmd, "%s -t '%s' 2>&1", objdump ? objdump : "objdump", lib);
    FILE *fp = popen(cmd, "r");
    assert_non_null(fp);
    int symbols = 0, bad = 0;
    while (fgets(line, sizeof line, fp)) {
        char *colon = strstr(line, ":     file format");
        if (colon) {
            snprintf(member, sizeof member, "%.*s", (int)(colon - line), line);
            continue;
        }
        char *tab = strchr(line, '\t');
        if (!tab || strlen(line) < 26)
            continue;
        /* "ADDRESS FLAGS(7) SECTION\tSIZE NAME" */
        char flags_sec[256], size[64], name[512];
        snprintf(flags_sec, sizeof flags_sec, "%.*s", (int)(tab - line), line);
        if (sscanf(tab + 1, "%63s %511s", size, name) != 2)
            continue;
        /* "SIZE .hidden NAME": the name is the last word */
        char *last = strrchr(tab + 1, ' ');
        if (last && sscanf(last + 1, "%511s", name) != 1)
            continue;
        char *sec = strrchr(flags_sec, ' ');
        sec = sec ? sec + 1 : flags_sec;
        symbols++;
        if (cxx_symbol(name)) {
            print_error("%s has a C++ symbol: %s\n", member, name);
            bad++;
        }
        if (strcmp(sec, "*UND*") == 0 && forbidden_call(member, name)) {
            print_error("%s calls %s\n", member, name);
            bad++;
        }
        /* objects only (flag O), not section or file symbols; the one
         * allowed exception is the OpenImageIO plugin loader's
         * once-initialized handle (oiio_load.c says why) */
        if (writable_section(sec) && strstr(flags_sec, " O ") &&
            strcmp(member, "oiio_load.o") != 0) {
            print_error("%s has writable global state: %s in %s\n", member, name, sec);
            bad++;
        }
    }
    int rc = pclose(fp);
    if (WEXITSTATUS(rc) == 127)
        tu_skip("no objdump on this machine");
    assert_int_equal(rc, 0);
    assert_true(symbols > 50);
    assert_int_equal(bad, 0);
}

/* Allocations made by frames 2..n of a rotation (one frame every
 * 360/24 degrees, tilted so that all three principal axes come up). */
static size_t rotation_allocs(int frames)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *ph = NULL;
    vw_classified *cv = NULL;
    vw_rle *rle = NULL;
    vw_shearwarp *sw = NULL;
    vw_image *img = NULL;
    vw_params par;
    vw_render_opts ro;
    vw_view v;
    vw_params_init(&par);
    vw_render_opts_init(&ro);
    vw_ctx_set_threads(ctx, 2);
    assert_int_equal(vw_phantom(ctx, &ph, "shells", 24), VW_OK);
    assert_int_equal(vw_classify_volume(ctx, &cv, ph, &par), VW_OK);
    assert_int_equal(vw_rle_build(ctx, &rle, cv, ro.min_opacity), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    assert_int_equal(vw_image_new(ctx, &img, 48, 48, cv->color, 8), VW_OK);
    size_t after_first = 0;
    for (int f = 0; f < frames; f++) {
        view_at(&v, 15.0 * f, 50.0 * ((f / 24) % 2) + 10.0 * (f % 3), 48);
        assert_int_equal(vw_shearwarp_render(sw, img, &v, &ro), VW_OK);
        if (f == 0)
            after_first = vw_ctx_alloc_count(ctx);
    }
    size_t n = vw_ctx_alloc_count(ctx) - after_first;
    vw_image_free(img);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_volume_free(ph);
    vw_ctx_free(ctx);
    return n;
}

/* A rotation allocates a bounded number of times regardless of its
 * length: 4 revolutions allocate no more than 2 (buffers may grow while
 * the intermediate image's size changes in the first ones, never after). */
static void test_rotation_allocations_bounded(void **state)
{
    (void)state;
    size_t two = rotation_allocs(48), eight = rotation_allocs(192);
    print_message("allocations after the first frame: %zu (48 frames), %zu (192 frames)\n",
                  two, eight);
    assert_true(eight == two);
    assert_true(two <= 16);
}

#ifndef VW_NO_THREADS
#include <pthread.h>

/* One thread's work: its own context, the whole pipeline, 6 views from
 * azimuth `start`; a fingerprint of the images. */
typedef struct { double start; uint64_t print; int status; } job;

static void *run_job(void *arg)
{
    job *j = arg;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *ph = NULL;
    vw_classified *cv = NULL;
    vw_rle *rle = NULL;
    vw_shearwarp *sw = NULL;
    vw_params par;
    vw_render_opts ro;
    vw_view v;
    unsigned char pixels[40 * 40];
    vw_image img = { ctx, 40, 40, 1, 8, 40, pixels, 0 };
    vw_params_init(&par);
    vw_render_opts_init(&ro);
    vw_ctx_set_threads(ctx, 2);
    j->print = 1469598103934665603u;
    int st = vw_phantom(ctx, &ph, "ml", 24);
    if (!st)
        st = vw_classify_volume(ctx, &cv, ph, &par);
    if (!st)
        st = vw_rle_build(ctx, &rle, cv, ro.min_opacity);
    if (!st)
        st = vw_shearwarp_new(ctx, &sw, rle);
    for (int f = 0; !st && f < 6; f++) {
        view_at(&v, j->start + 37.0 * f, 15.0 * f, 40);
        if (!(st = vw_shearwarp_render(sw, &img, &v, &ro)))
            j->print = fnv(j->print, pixels, sizeof pixels);
    }
    j->status = st;
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_volume_free(ph);
    vw_ctx_free(ctx);
    return NULL;
}

static void test_two_contexts_in_two_threads(void **state)
{
    (void)state;
    job alone[2] = { { 0, 0, -1 }, { 100, 0, -1 } }, together[2];
    for (int r = 0; r < 2; r++) {
        run_job(&alone[r]);
        assert_int_equal(alone[r].status, VW_OK);
    }
    assert_true(alone[0].print != alone[1].print);
    for (int round = 0; round < 3; round++) {
        pthread_t t[2];
        memcpy(together, alone, sizeof together);
        for (int r = 0; r < 2; r++)
            assert_int_equal(pthread_create(&t[r], NULL, run_job, &together[r]), 0);
        for (int r = 0; r < 2; r++) {
            pthread_join(t[r], NULL);
            assert_int_equal(together[r].status, VW_OK);
            assert_true(together[r].print == alone[r].print);
        }
    }
}
#endif

/* --max-memory: a limit below the volume fails early with a message
 * naming the limit; a sane one works; a bad size is a usage error. */
static void test_cli_max_memory(void **state)
{
    (void)state;
    char *err = NULL;
    char vol[4096], png[4096];
    snprintf(vol, sizeof vol, "%s", tu_data("ch2.nii.gz")); /* tu_* share a buffer */
    snprintf(png, sizeof png, "%s", tu_tmp("x.png"));
    assert_int_equal(tu_run(NULL, &err, "info --max-memory 100K %s", vol), 1);
    assert_non_null(strstr(err, "memory limit"));
    free(err);
    assert_int_equal(tu_run(NULL, NULL, "info --max-memory 512M %s", vol), 0);
    assert_int_equal(tu_run(NULL, NULL, "info --max-memory 0 %s", vol), 0);
    assert_int_equal(tu_run(NULL, &err, "info --max-memory 12Q %s", vol), 2);
    assert_non_null(strstr(err, "--max-memory"));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "render --max-memory 1M -o %s %s", png, vol), 1);
    assert_non_null(strstr(err, "memory limit"));
    free(err);
}

/* examples/embed.c runs: no file, its own buffers, nothing allocated
 * while rendering, every block given back. */
static void test_example_embed(void **state)
{
    (void)state;
    char path[4096], line[256];
    const char *bin = tu_bin(), *slash = strrchr(bin, '/');
    const char *ex = getenv("VW_EMBED"); /* the cross test's qemu wrapper */
    if (ex)
        snprintf(path, sizeof path, "%s", ex);
    else
        snprintf(path, sizeof path, "%.*sexamples/embed", slash ? (int)(slash - bin + 1) : 0, bin);
    FILE *fp = popen(path, "r");
    assert_non_null(fp);
    int zero_allocs = 0, none_left = 0, lit = 0;
    while (fgets(line, sizeof line, fp)) {
        zero_allocs |= strcmp(line, "allocations while rendering 35 more frames: 0\n") == 0;
        none_left |= strstr(line, "blocks left: 0\n") != NULL;
        lit |= strncmp(line, "lit pixels: ", 12) == 0 && atoi(line + 12) > 50;
    }
    assert_int_equal(pclose(fp), 0);
    assert_true(zero_allocs && none_left && lit);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hooks_see_every_allocation),
        cmocka_unit_test(test_every_allocation_may_fail),
        cmocka_unit_test(test_every_allocation_may_fail_emulated_realloc),
        cmocka_unit_test(test_realloc_emulated),
        cmocka_unit_test(test_library_symbols),
        cmocka_unit_test(test_rotation_allocations_bounded),
#ifndef VW_NO_THREADS
        cmocka_unit_test(test_two_contexts_in_two_threads),
#endif
        cmocka_unit_test(test_cli_max_memory),
        cmocka_unit_test(test_example_embed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
