/* test_stream.c - the rotate building blocks that need no renderer: frame
 * names, --frame-range, frame angles, the frame scheduler, and the raw and
 * YUV4MPEG2 stream writers.  The CLI sources are compiled in directly (they
 * are not part of the library). */
#include "testutil.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli/util.c"
#include "cli/frames.c"
#include "cli/stream.c"
#include "cli/progress.c"

static void test_pattern_accepts_one_field(void **state)
{
    (void)state;
    char why[256];
    assert_int_equal(cli_frame_pattern_check("frames/head_%04d.png", why, sizeof why), 0);
    assert_int_equal(cli_frame_pattern_check("100%%_%d.png", why, sizeof why), 0);
    assert_int_equal(cli_frame_pattern_check("f%6d.png", why, sizeof why), 0);
}

static void test_pattern_rejects_others(void **state)
{
    (void)state;
    char why[256];
    assert_int_equal(cli_frame_pattern_check("head.png", why, sizeof why), -1);
    assert_non_null(strstr(why, "needs a frame-number field"));
    assert_int_equal(cli_frame_pattern_check("%d_%d.png", why, sizeof why), -1);
    assert_int_equal(cli_frame_pattern_check("%s.png", why, sizeof why), -1);
    assert_non_null(strstr(why, "'%s'"));
    assert_int_equal(cli_frame_pattern_check("%ld.png", why, sizeof why), -1);
    assert_int_equal(cli_frame_pattern_check("x%", why, sizeof why), -1);
}

static void test_frame_names(void **state)
{
    (void)state;
    char buf[64];
    assert_int_equal(cli_frame_name(buf, sizeof buf, "d/head_%04d.png", 7), 0);
    assert_string_equal(buf, "d/head_0007.png");
    assert_int_equal(cli_frame_name(buf, sizeof buf, "50%%_%d.png", 12345), 0);
    assert_string_equal(buf, "50%_12345.png");
    volatile size_t small = 8; /* too short for the name */
    assert_int_equal(cli_frame_name(buf, small, "head_%04d.png", 1), -1);
}

static void test_frame_range_forms(void **state)
{
    (void)state;
    long a, b;
    assert_int_equal(cli_parse_frame_range("0:10", 360, &a, &b), 0);
    assert_int_equal(a, 0);
    assert_int_equal(b, 10);
    assert_int_equal(cli_parse_frame_range("350:400", 360, &a, &b), 0);
    assert_int_equal(a, 350);
    assert_int_equal(b, 360);
    assert_int_equal(cli_parse_frame_range("5", 360, &a, &b), 0);
    assert_int_equal(a, 5);
    assert_int_equal(b, 6);
    assert_int_equal(cli_parse_frame_range(":3", 360, &a, &b), 0);
    assert_int_equal(a, 0);
    assert_int_equal(b, 3);
    assert_int_equal(cli_parse_frame_range("2/4", 10, &a, &b), 0);
    assert_int_equal(a, 5);
    assert_int_equal(b, 7);
    assert_int_equal(cli_parse_frame_range("300:", 360, &a, &b), 0);
    assert_int_equal(a, 300);
    assert_int_equal(b, 360);
}

static void test_frame_range_pieces_tile(void **state)
{
    (void)state;
    for (long q = 1; q <= 7; q++) {
        long next = 0, a, b;
        for (long piece = 0; piece < q; piece++) {
            char spec[32];
            snprintf(spec, sizeof spec, "%ld/%ld", piece, q);
            assert_int_equal(cli_parse_frame_range(spec, 23, &a, &b), 0);
            assert_int_equal(a, next);
            next = b;
        }
        assert_int_equal(next, 23);
    }
}

static void test_frame_range_rejects(void **state)
{
    (void)state;
    long a = -1, b = -1;
    const char *bad[] = { "10:5", "5:5", "a:b", "360:400", "-1:3", "1:2:3", "", "1x:4", "360", "4/4", "1/0", "/2", "1/" };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(cli_parse_frame_range(bad[i], 360, &a, &b), -1);
}

static void test_angles_equal_steps_end_excluded(void **state)
{
    (void)state;
    for (long k = 0; k < 360; k++)
        assert_true(cli_frame_angle(0, 360, 360, k) == (double)k);
    assert_true(cli_frame_angle(30, 30 + 360, 4, 3) == 300.0);
    assert_true(cli_frame_angle(90, -90, 2, 1) == 0.0);
    /* frame n would repeat frame 0 of the loop */
    assert_true(cli_frame_angle(0, 360, 7, 7) == 360.0);
}

/* ---- scheduler ---- */

typedef struct sched_probe {
    long order[256];
    int nemit;
    int hits[256];
    long stop_after, fail_at;
    int fail_code;
    long last_count;
    int bad_count;
    volatile long done_count;
} sched_probe;

static void nap(long k)
{
    /* uneven frame times so that workers finish out of order */
    struct timespec ts = { 0, (k % 3) * 700000L };
    nanosleep(&ts, NULL);
}

static int probe_frame(void *user, int worker, long k)
{
    sched_probe *p = user;
    (void)worker;
    nap(k);
    __atomic_add_fetch(&p->hits[k], 1, __ATOMIC_SEQ_CST);
    return k == p->fail_at ? p->fail_code : 0;
}

static int probe_emit(void *user, int worker, long k)
{
    sched_probe *p = user;
    (void)worker;
    p->order[p->nemit++] = k;
    return 0;
}

static void probe_done(void *user, long count)
{
    sched_probe *p = user;
    if (count != p->last_count + 1) /* serialized, counting up */
        p->bad_count = 1;
    p->last_count = count;
    p->done_count = count;
}

static int probe_stop(void *user)
{
    sched_probe *p = user;
    return p->stop_after >= 0 && p->done_count >= p->stop_after;
}

static cli_schedule probe_schedule(sched_probe *p, long first, long end, int workers, int ordered)
{
    memset(p, 0, sizeof *p);
    p->stop_after = -1;
    p->fail_at = -1;
    cli_schedule s = { first, end, workers, ordered, p, probe_frame,
                       ordered ? probe_emit : NULL, probe_done, probe_stop };
    return s;
}

static void test_schedule_every_frame_once(void **state)
{
    (void)state;
    sched_probe p;
    cli_schedule s = probe_schedule(&p, 10, 60, 3, 0);
    assert_int_equal(cli_schedule_run(&s), 0);
    for (long k = 0; k < 100; k++)
        assert_int_equal(p.hits[k], k >= 10 && k < 60);
    assert_int_equal(p.last_count, 50);
    assert_int_equal(p.bad_count, 0);
}

static void test_schedule_ordered_emission(void **state)
{
    (void)state;
    sched_probe p;
    cli_schedule s = probe_schedule(&p, 5, 45, 4, 1);
    assert_int_equal(cli_schedule_run(&s), 0);
    assert_int_equal(p.nemit, 40);
    for (int i = 0; i < 40; i++)
        assert_int_equal(p.order[i], 5 + i);
}

static void test_schedule_stop_finishes_in_flight(void **state)
{
    (void)state;
    sched_probe p;
    cli_schedule s = probe_schedule(&p, 0, 200, 3, 1);
    p.stop_after = 7;
    assert_int_equal(cli_schedule_run(&s), 0);
    /* no new frame after the stop; the ones started were completed and
     * handed over, so what was written is a prefix of the sequence */
    assert_true(p.nemit >= 7 && p.nemit < 7 + 3);
    for (int i = 0; i < p.nemit; i++)
        assert_int_equal(p.order[i], i);
    for (int k = p.nemit; k < 200; k++)
        assert_int_equal(p.hits[k], 0);
}

static void test_schedule_failure_stops_without_deadlock(void **state)
{
    (void)state;
    sched_probe p;
    cli_schedule s = probe_schedule(&p, 0, 100, 3, 1);
    p.fail_at = 4;
    p.fail_code = 7;
    assert_int_equal(cli_schedule_run(&s), 7);
    assert_true(p.nemit <= 4);
    for (int i = 0; i < p.nemit; i++)
        assert_int_equal(p.order[i], i);
}

/* ---- streams ---- */

static vw_image *test_image(vw_ctx *ctx, int w, int h, int channels)
{
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, w, h, channels, 8), VW_OK);
    uint8_t *d = img->data;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w * channels; x++)
            d[(size_t)y * img->stride + (size_t)x] = (uint8_t)(x * 7 + y * 31 + 3);
    return img;
}

static void test_raw_copies_rows(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = test_image(ctx, 5, 3, 3);
    cli_stream s = { CLI_STREAM_RAW, 5, 3, 3, 0, 0, 0 };
    assert_int_equal(cli_stream_frame_bytes(&s), 5 * 3 * 3);
    uint8_t rec[45];
    cli_stream_convert(&s, img, rec);
    assert_memory_equal(rec, img->data, sizeof rec);
    vw_image_free(img);
    vw_ctx_free(ctx);
}

static void test_raw_gray_to_rgba(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = test_image(ctx, 4, 2, 1);
    cli_stream s = { CLI_STREAM_RAW, 4, 2, 4, 0, 0, 0 };
    uint8_t rec[32];
    assert_int_equal(cli_stream_frame_bytes(&s), sizeof rec);
    cli_stream_convert(&s, img, rec);
    const uint8_t *g = img->data;
    for (int i = 0; i < 8; i++) {
        int y = i / 4, x = i % 4;
        uint8_t v = g[(size_t)y * img->stride + (size_t)x];
        assert_int_equal(rec[4 * i], v);
        assert_int_equal(rec[4 * i + 1], v);
        assert_int_equal(rec[4 * i + 2], v);
        assert_int_equal(rec[4 * i + 3], 255);
    }
    vw_image_free(img);
    vw_ctx_free(ctx);
}

static void test_y4m_header(void **state)
{
    (void)state;
    cli_stream s = { CLI_STREAM_Y4M, 64, 48, 0, 420, 30000, 1001 };
    FILE *fp = tmpfile();
    assert_non_null(fp);
    assert_int_equal(cli_stream_header(&s, fp), 0);
    rewind(fp);
    char line[128];
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "YUV4MPEG2 W64 H48 F30000:1001 Ip A1:1 C420jpeg XYSCSS=420JPEG\n");
    fclose(fp);
    assert_int_equal(cli_stream_frame_bytes(&s), 6 + 64 * 48 + 2 * 32 * 24);
    s.width = 5;
    s.height = 3; /* odd sizes round the chroma planes up */
    assert_int_equal(cli_stream_frame_bytes(&s), 6 + 15 + 2 * 3 * 2);
}

static void set_rgb(vw_image *img, int x, int y, int r, int g, int b)
{
    uint8_t *p = (uint8_t *)img->data + (size_t)y * img->stride + (size_t)x * 3;
    p[0] = (uint8_t)r;
    p[1] = (uint8_t)g;
    p[2] = (uint8_t)b;
}

static void test_y4m_bt601_reference_colors(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 4, 1, 3, 8), VW_OK);
    set_rgb(img, 0, 0, 255, 255, 255);
    set_rgb(img, 1, 0, 0, 0, 0);
    set_rgb(img, 2, 0, 255, 0, 0);
    set_rgb(img, 3, 0, 0, 0, 255);
    cli_stream s = { CLI_STREAM_Y4M, 4, 1, 0, 444, 25, 1 };
    uint8_t rec[6 + 12];
    assert_int_equal(cli_stream_frame_bytes(&s), sizeof rec);
    cli_stream_convert(&s, img, rec);
    assert_memory_equal(rec, "FRAME\n", 6);
    const uint8_t *Y = rec + 6, *U = Y + 4, *V = U + 4;
    /* BT.601 limited range: white 235/128/128, black 16/128/128,
     * red about 82/90/240, blue about 41/240/110 */
    assert_int_equal(Y[0], 235);
    assert_int_equal(U[0], 128);
    assert_int_equal(V[0], 128);
    assert_int_equal(Y[1], 16);
    assert_int_equal(U[1], 128);
    assert_int_equal(V[1], 128);
    assert_int_equal(Y[2], 82);
    assert_int_equal(U[2], 90);
    assert_int_equal(V[2], 240);
    assert_int_equal(Y[3], 41);
    assert_int_equal(U[3], 240);
    assert_int_equal(V[3], 110);
    vw_image_free(img);
    vw_ctx_free(ctx);
}

static void test_y4m_420_averages_blocks(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 3, 2, 3, 8), VW_OK);
    /* left 2x2 block: two blue, two black -> average (0, 0, 128);
     * right column (odd width): one red over one black -> (128, 0, 0) */
    set_rgb(img, 0, 0, 0, 0, 255);
    set_rgb(img, 1, 1, 0, 0, 255);
    set_rgb(img, 2, 0, 255, 0, 0);
    cli_stream s = { CLI_STREAM_Y4M, 3, 2, 0, 420, 25, 1 };
    uint8_t rec[6 + 6 + 4];
    assert_int_equal(cli_stream_frame_bytes(&s), sizeof rec);
    cli_stream_convert(&s, img, rec);
    const uint8_t *U = rec + 12, *V = U + 2;
    assert_int_equal(U[0], cb(0, 0, 128));
    assert_int_equal(V[0], cr(0, 0, 128));
    assert_int_equal(U[1], cb(128, 0, 0));
    assert_int_equal(V[1], cr(128, 0, 0));
    assert_int_equal(rec[6 + 0], luma(0, 0, 255));
    assert_int_equal(rec[6 + 1], 16);
    vw_image_free(img);
    vw_ctx_free(ctx);
}

static void test_fps_parse(void **state)
{
    (void)state;
    int n, d;
    assert_int_equal(cli_parse_fps("30", &n, &d), 0);
    assert_int_equal(n, 30);
    assert_int_equal(d, 1);
    assert_int_equal(cli_parse_fps("30000/1001", &n, &d), 0);
    assert_int_equal(n, 30000);
    assert_int_equal(d, 1001);
    assert_int_equal(cli_parse_fps("0", &n, &d), -1);
    assert_int_equal(cli_parse_fps("30/", &n, &d), -1);
    assert_int_equal(cli_parse_fps("2.5", &n, &d), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pattern_accepts_one_field),
        cmocka_unit_test(test_pattern_rejects_others),
        cmocka_unit_test(test_frame_names),
        cmocka_unit_test(test_frame_range_forms),
        cmocka_unit_test(test_frame_range_pieces_tile),
        cmocka_unit_test(test_frame_range_rejects),
        cmocka_unit_test(test_angles_equal_steps_end_excluded),
        cmocka_unit_test(test_schedule_every_frame_once),
        cmocka_unit_test(test_schedule_ordered_emission),
        cmocka_unit_test(test_schedule_stop_finishes_in_flight),
        cmocka_unit_test(test_schedule_failure_stops_without_deadlock),
        cmocka_unit_test(test_raw_copies_rows),
        cmocka_unit_test(test_raw_gray_to_rgba),
        cmocka_unit_test(test_y4m_header),
        cmocka_unit_test(test_y4m_bt601_reference_colors),
        cmocka_unit_test(test_y4m_420_averages_blocks),
        cmocka_unit_test(test_fps_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
