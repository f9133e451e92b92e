/* test_cli_movies.c - rotate's view sequences: rock and bounce are
 * seamless loops at even angular speed, --step is constant whatever the
 * frame count, --turn turns about camera-frame axes (over the poles), and
 * frame k of every movie is `render` of the same view. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *keep(char *buf, const char *path)
{
    snprintf(buf, 512, "%s", path);
    return buf;
}

/* The angles rotate --list prints for `args` (at most max). */
static int list_angles(const char *args, double *a, int max)
{
    char *out = NULL, *err = NULL;
    int st = tu_run(&out, &err, "rotate '%s' %s --list -o 'f_%%03d.png'",
                    tu_data("1C3W_10.mrc"), args);
    if (st != 0)
        fail_msg("rotate %s --list: status %d: %s", args, st, err);
    int n = 0;
    char *line = out;
    while (line && *line && n < max) {
        long k;
        if (sscanf(line, "%ld %lf", &k, &a[n]) != 2 || k != n)
            fail_msg("rotate --list line '%.40s'", line);
        n++;
        line = strchr(line, '\n');
        if (line)
            line++;
    }
    free(out);
    free(err);
    return n;
}

/* Every step, including the one from the last frame back to the first
 * (the loop's seam), is `step` in size. */
static void check_even_loop(const double *a, int n, double step)
{
    for (int k = 0; k < n; k++) {
        double d = fabs(a[(k + 1) % n] - a[k]);
        if (fabs(d - step) > 1e-9)
            fail_msg("frames %d -> %d: step %g, expected %g", k, (k + 1) % n, d, step);
    }
}

static void test_rock_is_seamless_and_even(void **state)
{
    (void)state;
    double a[64];
    int n = list_angles("--rock 40 --frames 16 --from 10", a, 64);
    assert_int_equal(n, 16);
    check_even_loop(a, n, 5.0); /* 2 x 40 degrees over 16 frames */
    double lo = 1e9, hi = -1e9;
    for (int k = 0; k < n; k++) {
        lo = fmin(lo, a[k]);
        hi = fmax(hi, a[k]);
    }
    assert_true(fabs(lo - (10 - 20)) < 1e-9 && fabs(hi - (10 + 20)) < 1e-9);
    assert_true(a[0] == 10);
    /* one frame past the period (the same step): frame N is frame 0 */
    n = list_angles("--rock 40 --step 5 --frames 17 --from 10", a, 64);
    assert_int_equal(n, 17);
    assert_true(fabs(a[16] - a[0]) < 1e-9);
    n = list_angles("--bounce --to 60 --step 10 --frames 13", a, 64);
    assert_true(fabs(a[12] - a[0]) < 1e-9);
}

static void test_bounce_is_seamless_and_even(void **state)
{
    (void)state;
    double a[64];
    int n = list_angles("--bounce --from 0 --to 60 --frames 12", a, 64);
    assert_int_equal(n, 12);
    check_even_loop(a, n, 10.0);
    assert_true(a[6] == 60); /* the far end, then back */
    assert_true(a[7] == 50);
}

/* --step: the same step whatever the frame count (past a full turn). */
static void test_step_constant(void **state)
{
    (void)state;
    double a[600];
    for (int f = 0; f < 2; f++) {
        int frames = f ? 500 : 7;
        char args[64];
        snprintf(args, sizeof args, "--step 2.5 --frames %d", frames);
        int n = list_angles(args, a, 600);
        assert_int_equal(n, frames);
        for (int k = 0; k < n; k++)
            assert_true(fabs(a[k] - 2.5 * k) < 1e-9);
    }
    /* with rock: its path at that speed */
    int n = list_angles("--rock 20 --step 5 --frames 10", a, 600);
    const double want[10] = { 0, 5, 10, 5, 0, -5, -10, -5, 0, 5 };
    for (int k = 0; k < n; k++)
        assert_true(fabs(a[k] - want[k]) < 1e-9);
}

static vw_image *read_png(vw_ctx *ctx, const char *path)
{
    vw_image *img = NULL;
    if (vw_png_read(ctx, &img, path) != VW_OK)
        fail_msg("reading %s: %s", path, vw_ctx_error(ctx));
    return img;
}

static size_t differing(vw_ctx *ctx, const char *a, const char *b, double *psnr)
{
    vw_image *ia = read_png(ctx, a), *ib = read_png(ctx, b);
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, ia, ib, 0), VW_OK);
    vw_image_free(ia);
    vw_image_free(ib);
    if (psnr)
        *psnr = d.psnr;
    return d.differing;
}

/* Frame k of each kind of movie is byte for byte render's image of the
 * view rotate --list gives (the azimuth, or the turn angle with --turn). */
static void test_frames_equal_render(void **state)
{
    (void)state;
    const char *movies[4][2] = {
        { "--rock 50 --frames 8", "--azimuth %.17g" },
        { "--bounce --to 90 --frames 6 --elevation 20", "--elevation 20 --azimuth %.17g" },
        { "--turn pitch --frames 5 --azimuth 30 --mode mip --colormap hot",
          "--azimuth 30 --mode mip --colormap hot --turn pitch --turn-angle %.17g" },
        { "--turn 1,1,0 --frames 4 --antialias 2 --mode average",
          "--antialias 2 --mode average --turn 1,1,0 --turn-angle %.17g" },
    };
    char in[512], dir[512], frame[600], one[512], args[2400], tail[200];
    keep(in, tu_data("1C3W_10.mrc"));
    vw_ctx *ctx = tu_ctx_new();
    for (int m = 0; m < 4; m++) {
        snprintf(dir, sizeof dir, "%s/movie%d", tu_tmpdir(), m);
        keep(one, tu_tmp("one.png"));
        char *err = NULL;
        int st = tu_run(NULL, &err, "rotate '%s' %s --size 40 --quiet -o '%s/f_%%d.png'", in,
                        movies[m][0], dir);
        if (st != 0)
            fail_msg("rotate %s: %d %s", movies[m][0], st, err);
        free(err);
        double a[16];
        int n = list_angles(movies[m][0], a, 16);
        for (int k = 0; k < n; k += 3) {
            snprintf(tail, sizeof tail, movies[m][1], a[k]);
            snprintf(args, sizeof args, "render '%s' %s --size 40 -o '%s'", in, tail, one);
            st = tu_run(NULL, &err, "%s", args);
            if (st != 0)
                fail_msg("%s: %d %s", args, st, err);
            free(err);
            snprintf(frame, sizeof frame, "%s/f_%d.png", dir, k);
            if (differing(ctx, frame, one, NULL))
                fail_msg("movie '%s' frame %d differs from %s", movies[m][0], k, args);
        }
    }
    tu_ctx_done(ctx);
}

/* --turn is about the camera frame: pitch is elevation (at roll 0), yaw at
 * elevation 0 is the azimuth (the other way round: the azimuth turns the
 * volume, yaw the camera), yaw at another elevation is not, and a pitch of
 * 180 degrees goes over the pole to the back, upside down (azimuth 180 and
 * roll 180), without a flip. */
static void test_turn_in_camera_frame(void **state)
{
    (void)state;
    const char *pairs[4][2] = {
        { "--turn pitch --turn-angle 35", "--elevation 35" },
        { "--turn yaw --turn-angle 70", "--azimuth -70" },
        { "--turn pitch --turn-angle 180", "--azimuth 180 --roll 180" },
        { "--elevation 40 --turn yaw --turn-angle 50", "--elevation 40 --azimuth -50" },
    };
    char in[512], a[512], b[512];
    keep(in, tu_data("1C3W_10.mrc"));
    keep(a, tu_tmp("ta.png"));
    keep(b, tu_tmp("tb.png"));
    vw_ctx *ctx = tu_ctx_new();
    for (int p = 0; p < 4; p++) {
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset density-iso --size 64 %s "
                                "-o '%s'", in, pairs[p][0], a), 0);
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset density-iso --size 64 %s "
                                "-o '%s'", in, pairs[p][1], b), 0);
        double q;
        differing(ctx, a, b, &q);
        print_message("'%s' vs '%s': %.1f dB\n", pairs[p][0], pairs[p][1], q);
        if (p < 3 ? !(q > 45) : !(q < 30))
            fail_msg("'%s' vs '%s': %.1f dB", pairs[p][0], pairs[p][1], q);
    }
    tu_ctx_done(ctx);
}

static void test_errors(void **state)
{
    (void)state;
    const char *bad[6][2] = {
        { "--rock 40 --bounce", "--rock and --bounce exclude each other" },
        { "--rock 40 --to 90", "--rock swings about --from: --to does not apply" },
        { "--turn yaw --axis x", "--turn and --axis exclude each other" },
        { "--turn 0,0,0", "--turn '0,0,0': expected yaw, pitch, roll or a nonzero axis" },
        { "--rock 0", "--rock '0': expected a swing in (0, 360] degrees" },
        { "--step 0", "--step '0': expected a nonzero step" },
    };
    for (int i = 0; i < 6; i++) {
        char *err = NULL;
        int st = tu_run(NULL, &err, "rotate '%s' %s -o 'x_%%d.png'", tu_data("1C3W_10.mrc"),
                        bad[i][0]);
        if (st != 2 || !strstr(err, bad[i][1]))
            fail_msg("rotate %s: status %d, '%s' lacks '%s'", bad[i][0], st, err, bad[i][1]);
        free(err);
    }
    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "render '%s' --turn-angle 30 -o x.png",
                            tu_data("1C3W_10.mrc")), 2);
    assert_non_null(strstr(err, "--turn-angle needs --turn AXIS"));
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rock_is_seamless_and_even),
        cmocka_unit_test(test_bounce_is_seamless_and_even),
        cmocka_unit_test(test_step_constant),
        cmocka_unit_test(test_frames_equal_render),
        cmocka_unit_test(test_turn_in_camera_frame),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
