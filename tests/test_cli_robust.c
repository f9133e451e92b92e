/* test_cli_robust.c - voxwarp render on hostile geometry and data: every
 * case ends promptly with one clear message (naming the file or the
 * option), exit 1 for a file and 2 for an option, and no output file.
 * Every run goes through timeout(1), so that a regression to a hang
 * fails the test instead of stalling the suite. */
#include "testutil.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

/* Runs `sh -c script` with $VW in the environment naming the tool; the
 * exit status (128 + signal for a killed shell). */
static int sh(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int sh(const char *fmt, ...)
{
    char script[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(script, sizeof script, fmt, ap);
    va_end(ap);
    setenv("VW", tu_bin(), 1);
    int st = system(script);
    if (st == -1)
        return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/* A 2x2x2 u8 NRRD with the given "spacings:" text, at tu_tmp(name)
 * (returned in a static buffer of its own). */
static const char *nrrd(const char *name, const char *spacings)
{
    static char path[512];
    char text[512];
    int n = snprintf(text, sizeof text,
                     "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: %s\n"
                     "encoding: raw\n\n", spacings);
    memcpy(text + n, "\1\2\3\4\5\6\7\10", 8);
    snprintf(path, sizeof path, "%s", tu_tmp(name));
    tu_write(path, text, (size_t)n + 8);
    return path;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Runs `voxwarp ARGS` (through timeout) with stdout into *out; the exit
 * status. */
static int run_out(char **out, const char *args)
{
    char path[512];
    snprintf(path, sizeof path, "%s", tu_tmp("run.out"));
    int rc = sh("timeout -s KILL 60 \"$VW\" %s >'%s' 2>&1", args, path);
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    static char buf[8192];
    buf[fread(buf, 1, sizeof buf - 1, fp)] = 0;
    fclose(fp);
    *out = buf;
    return rc;
}

/* Renders `input` with `opts` (both renderers), expecting exit `want`,
 * stderr containing `msg`, and no output image. */
static void render_fails(const char *input, const char *opts, int want, const char *msg)
{
    static const char *const renderers[] = { "shearwarp", "raycast" };
    char out[512], errp[512];
    snprintf(out, sizeof out, "%s", tu_tmp("out.png"));
    snprintf(errp, sizeof errp, "%s", tu_tmp("render.err"));
    for (int r = 0; r < 2; r++) {
        unlink(out);
        int rc = sh("timeout -s KILL 60 \"$VW\" render '%s' --renderer %s %s -o '%s' 2>'%s'",
                    input, renderers[r], opts, out, errp);
        FILE *fp = fopen(errp, "rb");
        char err[2048] = "";
        if (fp) {
            err[fread(err, 1, sizeof err - 1, fp)] = 0;
            fclose(fp);
        }
        if (rc != want || !strstr(err, msg))
            fail_msg("render %s --renderer %s %s: exit %d (want %d), stderr '%s' (want '%s')",
                     input, renderers[r], opts, rc, want, err, msg);
        assert_false(exists(out));
        /* one message, one line */
        const char *nl = strchr(err, '\n');
        assert_true(nl && nl[1] == 0);
    }
}

/* Spacings out of range (1e300 made the ray caster cast +-inf to long and
 * loop ~2^63 times, deaf to SIGTERM; 5e-324 the same; a ratio of 1e30 or
 * 1e20 overflowed the warp): refused when the file is read. */
static void test_file_spacing(void **state)
{
    (void)state;
    render_fails(nrrd("sp.nrrd", "1e300 1 1"), "", 1,
                 "voxwarp render: reading sp.nrrd: spacing 1e+300 along x: must be in");
    render_fails(nrrd("sp.nrrd", "5e-324 1 1"), "", 1,
                 "reading sp.nrrd: spacing 4.94066e-324 along x: must be in");
    render_fails(nrrd("sp.nrrd", "1 1e-30 1"), "", 1,
                 "reading sp.nrrd: spacing 1 along x is 1e+30 times the 1e-30 along y: at "
                 "most 10000 times");
    render_fails(nrrd("sp.nrrd", "1 1 1e20"), "", 1,
                 "reading sp.nrrd: spacing 1e+20 along z is 1e+20 times the 1 along x");
    /* the --spacing override is checked the same way */
    render_fails(nrrd("sp.nrrd", "1 1 1"), "--spacing 1,1,1e-6", 1,
                 "reading sp.nrrd: spacing 1 along x is 1e+06 times the 1e-06 along z");
}

/* Uniform extreme spacings are within the bounds and render the picture
 * of spacing 1 (the view is scale-free). */
static void test_file_spacing_uniform(void **state)
{
    (void)state;
    char ref[512], img[512];
    snprintf(ref, sizeof ref, "%s", tu_tmp("ref.png"));
    snprintf(img, sizeof img, "%s", tu_tmp("img.png"));
    static const char *const renderers[] = { "shearwarp", "raycast" };
    for (int r = 0; r < 2; r++) {
        assert_int_equal(sh("timeout -s KILL 60 \"$VW\" render '%s' --renderer %s --size 32 "
                            "--azimuth 30 --elevation 20 -o '%s' 2>/dev/null",
                            nrrd("one.nrrd", "1 1 1"), renderers[r], ref), 0);
        static const char *const sp[] = { "1e-30 1e-30 1e-30", "3e38 3e38 3e38",
                                          "1e-100 1e-100 1e-100", "1e100 1e100 1e100" };
        for (int s = 0; s < 4; s++) {
            assert_int_equal(sh("timeout -s KILL 60 \"$VW\" render '%s' --renderer %s --size 32 "
                                "--azimuth 30 --elevation 20 -o '%s'",
                                nrrd("uni.nrrd", sp[s]), renderers[r], img), 0);
            if (sh("\"$VW\" compare '%s' '%s' --min-psnr 40 >/dev/null", ref, img) != 0)
                fail_msg("%s, spacing %s: not the picture of spacing 1", renderers[r], sp[s]);
        }
    }
}

/* A cache whose spacing bytes were patched (and its checksum fixed): the
 * same refusal, naming the cache. */
static void patched_cache(const char *path, double s)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    unsigned char buf[4096];
    size_t n = fread(buf, 1, sizeof buf, fp);
    fclose(fp);
    assert_true(n > 64 && n < sizeof buf);
    /* "VWCACHE\0", u32 version, u32 channels, u64 dim[3], then f64 spacing[3] */
    uint64_t bits;
    memcpy(&bits, &s, 8);
    for (int b = 0; b < 8; b++)
        buf[40 + b] = (unsigned char)(bits >> (8 * b));
    uLong crc = crc32(0L, buf, (uInt)(n - 4));
    for (int b = 0; b < 4; b++)
        buf[n - 4 + b] = (unsigned char)(crc >> (8 * b));
    char bad[512];
    snprintf(bad, sizeof bad, "%s", tu_tmp("bad.vwc"));
    tu_write(bad, buf, n);
}

static void test_cache_spacing(void **state)
{
    (void)state;
    char cache[512], bad[512];
    snprintf(cache, sizeof cache, "%s", tu_tmp("c.vwc"));
    snprintf(bad, sizeof bad, "%s", tu_tmp("bad.vwc"));
    assert_int_equal(sh("\"$VW\" prep '%s' -o '%s' >/dev/null", nrrd("ok.nrrd", "1 1 1"), cache),
                     0);
    /* a cache that fails to read (here truncated) is an error, not a crash
     * (the shear-warp path stored the missing volume through NULL) */
    tu_write(bad, "VWCACHE", 8);
    render_fails(bad, "", 1, "bad.vwc: truncated header");
    patched_cache(cache, 1e300);
    render_fails(bad, "", 1, "bad.vwc: classified volume: spacing 1e+300 along x: must be in");
    patched_cache(cache, 5e-324);
    render_fails(bad, "", 1, "spacing 4.94066e-324 along x: must be in");
    patched_cache(cache, 1e-30);
    render_fails(bad, "", 1, "spacing 1 along y is 1e+30 times the 1e-30 along x");
}

static void put32(unsigned char *p, uint32_t v)
{
    for (int b = 0; b < 4; b++)
        p[b] = (unsigned char)(v >> (8 * b));
}

static void putf(unsigned char *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    put32(p, v);
}

/* A little-endian 2x2x2 MRC map (signed bytes) with cell lengths cell[],
 * at tu_tmp(name). */
static const char *mrc(const char *name, const float cell[3])
{
    static char path[512];
    unsigned char buf[1024 + 8];
    memset(buf, 0, sizeof buf);
    for (int a = 0; a < 3; a++) {
        put32(buf + 4 * a, 2);           /* NX NY NZ */
        put32(buf + 4 * (7 + a), 2);     /* MX MY MZ */
        putf(buf + 4 * (10 + a), cell[a]);
        putf(buf + 4 * (13 + a), 90);    /* alpha beta gamma */
        put32(buf + 4 * (16 + a), (uint32_t)a + 1); /* MAPC MAPR MAPS */
    }
    memcpy(buf + 208, "MAP ", 4);
    buf[212] = 0x44;
    buf[213] = 0x41;
    for (int v = 0; v < 8; v++)
        buf[1024 + v] = (unsigned char)(10 * v + 5);
    snprintf(path, sizeof path, "%s", tu_tmp(name));
    tu_write(path, buf, sizeof buf);
    return path;
}

/* A little-endian 2x2x2 NIfTI-1 file with pixdim[1..3] = pd[] and
 * scl_slope `slope`, at tu_tmp(name): u8 voxels 5, 15, ..., 75, or with
 * f64 != NULL f64 voxels f64[0..8). */
static const char *nifti_of(const char *name, const float pd[3], float slope,
                            const double *f64)
{
    static char path[512];
    unsigned char buf[352 + 64];
    memset(buf, 0, sizeof buf);
    put32(buf, 348);
    const short dim[8] = { 3, 2, 2, 2, 1, 1, 1, 1 };
    memcpy(buf + 40, dim, sizeof dim); /* the tests run little-endian or through qemu */
    buf[70] = f64 ? 64 : 2;             /* datatype: float64 or uint8 */
    buf[72] = f64 ? 64 : 8;             /* bitpix */
    putf(buf + 76, 1);
    for (int a = 0; a < 3; a++)
        putf(buf + 80 + 4 * a, pd[a]);
    putf(buf + 108, 352);
    putf(buf + 112, slope);
    memcpy(buf + 344, "n+1", 4);
    if (f64)
        memcpy(buf + 352, f64, 64);
    else
        for (int v = 0; v < 8; v++)
            buf[352 + v] = (unsigned char)(10 * v + 5);
    snprintf(path, sizeof path, "%s", tu_tmp(name));
    tu_write(path, buf, 352 + (f64 ? 64 : 8));
    return path;
}

static const char *nifti(const char *name, const float pd[3], float slope)
{
    return nifti_of(name, pd, slope, NULL);
}

/* scl_slope 3.4e38 scales u8 data beyond f32: the values are kept in f64
 * (they were all infinities: NaN statistics in info, exit 2 in render);
 * a scaled value beyond f64 is an error naming the file. */
static void test_nifti_slope(void **state)
{
    (void)state;
    const float one[3] = { 1, 1, 1 };
    char file[512], args[2048], out[512], *text;
    snprintf(file, sizeof file, "%s", nifti("slope.nii", one, 3.4e38f));
    snprintf(out, sizeof out, "%s", tu_tmp("s.png"));
    snprintf(args, sizeof args, "info '%s'", file);
    assert_int_equal(run_out(&text, args), 0);
    if (!strstr(text, "f64") || !strstr(text, "min / max:   1.7e+39 / 2.55e+40") ||
        strstr(text, "nan") || strstr(text, "non-finite"))
        fail_msg("info:\n%s", text);
    for (int r = 0; r < 2; r++) {
        snprintf(args, sizeof args, "render '%s' --renderer %s -o '%s'", file,
                 r ? "raycast" : "shearwarp", out);
        if (run_out(&text, args) != 0)
            fail_msg("%s", text);
    }
    const double big[8] = { 1, 2, 3, 1e308, 5, 6, 7, 8 };
    render_fails(nifti_of("big.nii", one, 10, big), "", 1, "reading big.nii: scl_slope 10, "
                 "scl_inter 0: the stored value 1e+308 scales to inf");
}



/* MRC cells of 1e-30 (spacing 5e-31) and NIfTI pixdim 3e38 are uniform
 * spacings inside the bounds: both render, with nothing overflowing (they
 * overflowed the warp's fixed point); one axis alone that small or large
 * is refused naming the file. */
static void test_mrc_nifti_spacing(void **state)
{
    (void)state;
    char out[512];
    snprintf(out, sizeof out, "%s", tu_tmp("mn.png"));
    const float tiny[3] = { 1e-30f, 1e-30f, 1e-30f }, huge[3] = { 3e38f, 3e38f, 3e38f };
    const char *files[2];
    char f0[512], f1[512];
    snprintf(f0, sizeof f0, "%s", mrc("tiny.mrc", tiny));
    snprintf(f1, sizeof f1, "%s", nifti("huge.nii", huge, 0));
    files[0] = f0;
    files[1] = f1;
    for (int f = 0; f < 2; f++)
        for (int r = 0; r < 2; r++)
            for (int z = 0; z < 3; z++) {
                static const char *const zooms[] = { "1", "1e-4", "1e4" };
                unlink(out);
                if (sh("timeout -s KILL 60 \"$VW\" render '%s' --renderer %s --zoom %s "
                       "--azimuth 30 --elevation 20 --size 16 -o '%s' 2>/dev/null", files[f],
                       r ? "raycast" : "shearwarp", zooms[z], out) != 0 || !exists(out))
                    fail_msg("%s --renderer %s --zoom %s: failed", files[f],
                             r ? "raycast" : "shearwarp", zooms[z]);
            }
    const float one_tiny[3] = { 1, 1e-30f, 1 }, one_huge[3] = { 3e38f, 1, 1 };
    render_fails(mrc("bad.mrc", one_tiny), "", 1, "reading bad.mrc: spacing 0.5 along x is "
                 "1e+30 times the 5e-31 along y");
    render_fails(nifti("bad.nii", one_huge, 0), "", 1, "reading bad.nii: spacing 3e+38 along x "
                 "is 3e+38 times the 1 along y");
}

/* A 2x2x2 f64 NRRD of the values v[8]. */
static const char *nrrd_f64(const char *name, const double v[8])
{
    static char path[512];
    char text[512];
    int n = snprintf(text, sizeof text, "NRRD0004\ntype: double\ndimension: 3\nsizes: 2 2 2\n"
                     "endian: little\nencoding: raw\n\n");
    memcpy(text + n, v, 64); /* the tests run little-endian or through qemu */
    snprintf(path, sizeof path, "%s", tu_tmp(name));
    tu_write(path, text, (size_t)n + 64);
    return path;
}

/* Data at the ends of the doubles: a denormal range and a range that
 * overflows get finite statistics in info and render (the histogram cast
 * NaN to long, and info showed stddev inf and a median of inf); data with
 * no finite value is one error, exit 1 (it was "window nan..nan is not
 * finite", exit 2). */
static void test_extreme_values(void **state)
{
    (void)state;
    const double den[8] = { 0, 0, 0, 0, 0, 0, 0, 1e-310 };
    const double ovf[8] = { -1e308, 1e308, -1e308, 1e308, -1e308, 1e308, -1e308, 1e308 };
    const double nan8[8] = { NAN, NAN, NAN, NAN, INFINITY, -INFINITY, NAN, NAN };
    char file[512], args[2048], out[512], *text;
    snprintf(out, sizeof out, "%s", tu_tmp("x.png"));
    const double *vals[2] = { den, ovf };
    for (int t = 0; t < 2; t++) {
        snprintf(file, sizeof file, "%s", nrrd_f64("x.nrrd", vals[t]));
        snprintf(args, sizeof args, "info '%s'", file);
        assert_int_equal(run_out(&text, args), 0);
        if (strstr(text, "nan") || strstr(text, "inf"))
            fail_msg("info of case %d:\n%s", t, text);
        for (int r = 0; r < 2; r++) {
            snprintf(args, sizeof args, "render '%s' --renderer %s -o '%s'", file,
                     r ? "raycast" : "shearwarp", out);
            if (run_out(&text, args) != 0)
                fail_msg("case %d: %s", t, text);
        }
    }
    snprintf(file, sizeof file, "%s", nrrd_f64("allnan.nrrd", nan8));
    render_fails(file, "", 1, "no finite value for a window: the 8 voxels are all NaN or "
                 "infinite");
    /* the message names the file the data came from */
    render_fails(file, "", 1, "allnan.nrrd: ");
}

/* Zoom and pan out of range are usage errors naming the option. */
static void test_view_options(void **state)
{
    (void)state;
    const char *in = nrrd("ok.nrrd", "1 1 1");
    char file[512];
    snprintf(file, sizeof file, "%s", in);
    render_fails(file, "--zoom 1e300", 2, "voxwarp render: --zoom 1e300: must be in 0.0001 .. "
                 "10000");
    render_fails(file, "--zoom 1e-300", 2, "--zoom 1e-300: must be in");
    render_fails(file, "--zoom 1e15", 2, "--zoom 1e15: must be in");
    render_fails(file, "--zoom 1e-15", 2, "--zoom 1e-15: must be in");
    render_fails(file, "--pan 1e15,1e15", 2, "--pan '1e15,1e15': expected X,Y in pixels, each "
                 "within +-1e+09");
    render_fails(file, "--pan 0,-2e9", 2, "--pan '0,-2e9'");
}

/* The bounds themselves render (nothing to see, but no overflow). */
static void test_view_bounds_render(void **state)
{
    (void)state;
    const char *in = nrrd("ok.nrrd", "1 1 1e4");
    char file[512], out[512];
    snprintf(file, sizeof file, "%s", in);
    snprintf(out, sizeof out, "%s", tu_tmp("b.png"));
    static const char *const opts[] = { "--zoom 1e4", "--zoom 1e-4", "--pan 1e9,-1e9",
                                        "--zoom 1e4 --pan 1e9,1e9", "--zoom 1e-4 --pan 3,1e9",
                                        "--zoom 1e4 --elevation 90" };
    for (int r = 0; r < 2; r++)
        for (size_t o = 0; o < sizeof opts / sizeof opts[0]; o++)
            if (sh("timeout -s KILL 60 \"$VW\" render '%s' --renderer %s %s --size 64 -o '%s'",
                   file, r ? "raycast" : "shearwarp", opts[o], out) != 0)
                fail_msg("%s %s: failed", r ? "raycast" : "shearwarp", opts[o]);
}

/* A needle-like volume (spacing ratio 1e4, the bound) at a fine step
 * casts ~1e7 samples per ray: SIGTERM stops it within a second or two,
 * not at the end of the row or of the ray (an uninterruptible ray took
 * ~25 s a row here). */
static void test_raycast_interruptible(void **state)
{
    (void)state;
#ifdef __SANITIZE_THREAD__
    /* ThreadSanitizer defers an asynchronous signal until the thread
     * reaches a point where its runtime delivers it (a blocking call),
     * which the ray loop never reaches: the handler runs only when the
     * render ends, so the stop cannot be timed here (the other builds run
     * this test) */
    tu_skip("a ThreadSanitizer build delivers the signal only after the render");
#endif
    char file[512], out[512];
    snprintf(file, sizeof file, "%s", nrrd("needle.nrrd", "1e4 1 1"));
    snprintf(out, sizeof out, "%s", tu_tmp("n.png"));
    unlink(out);
    int rc = sh("\"$VW\" render '%s' --renderer raycast --step 0.001 --azimuth 90 --zoom 1000 "
                "--rays-per-pixel 4 --threads 1 -o '%s' 2>/dev/null & p=$!; sleep 1; kill -TERM $p; "
                "( sleep 8; kill -KILL $p 2>/dev/null ) & w=$!; wait $p; rc=$?; kill $w "
                "2>/dev/null; exit $rc", file, out);
    assert_int_equal(rc, 143);
    assert_false(exists(out));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_file_spacing),
        cmocka_unit_test(test_file_spacing_uniform),
        cmocka_unit_test(test_cache_spacing),
        cmocka_unit_test(test_mrc_nifti_spacing),
        cmocka_unit_test(test_nifti_slope),
        cmocka_unit_test(test_extreme_values),
        cmocka_unit_test(test_view_options),
        cmocka_unit_test(test_view_bounds_render),
        cmocka_unit_test(test_raycast_interruptible),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
