/* test_read_io.c - how files are read (fileio.c input, read.c): a file
 * larger than the prefix read first is read lazily, its payload straight
 * into the volume; a file truncated while it is read is an error, not a
 * crash; standard input and FIFOs are read whole. */
#include "tu_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define NX 128
#define NY 128
#define NZ 64 /* 4 MiB of f32: larger than the prefix read before parsing */

static vw_volume *big_pattern(vw_ctx *ctx)
{
    return tr_pattern(ctx, VW_F32, NX, NY, NZ);
}

/* Writes head (hn bytes), then v's voxels in byte order big, then tail. */
static void write_file(const char *path, const void *head, size_t hn, const vw_volume *v,
                       int big, const char *tail)
{
    size_t n;
    unsigned char *d = tr_bytes(v, big, &n);
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(head, 1, hn, fp), hn);
    assert_int_equal(fwrite(d, 1, n, fp), n);
    if (tail)
        fputs(tail, fp);
    assert_int_equal(fclose(fp), 0);
    free(d);
}

static void nrrd_head(char *h, size_t size, const char *extra)
{
    snprintf(h, size, "NRRD0004\ntype: float\ndimension: 3\nsizes: %d %d %d\nencoding: raw\n"
             "endian: %s\n%s\n", NX, NY, NZ, tr_host_big() ? "big" : "little", extra);
}

/* A 1024-byte MRC header, mode 2, axes mapc/mapr/maps, little endian. */
static void mrc_head(unsigned char h[1024], int mapc, int mapr, int maps)
{
    int32_t w[56] = { 0 };
    int32_t n[3] = { NX, NY, NZ }, m[3] = { mapc, mapr, maps };
    for (int f = 0; f < 3; f++) {
        w[f] = n[f];
        w[7 + f] = n[m[f] - 1];
        w[16 + f] = m[f];
    }
    w[3] = 2;
    memset(h, 0, 1024);
    for (int k = 0; k < 56; k++)
        for (int b = 0; b < 4; b++)
            h[4 * k + b] = (unsigned char)((uint32_t)w[k] >> (8 * b));
    for (int a = 0; a < 3; a++) {
        float len = (float)w[7 + a], ang = 90;
        uint32_t u, g;
        memcpy(&u, &len, 4);
        memcpy(&g, &ang, 4);
        for (int b = 0; b < 4; b++) {
            h[40 + 4 * a + b] = (unsigned char)(u >> (8 * b));
            h[52 + 4 * a + b] = (unsigned char)(g >> (8 * b));
        }
    }
    memcpy(h + 208, "MAP ", 4);
    h[212] = 0x44;
    h[213] = 0x44;
}

/* The file read from its path (lazily) gives what the same bytes give
 * from memory, and the context's peak stays near one volume. */
static void same_as_memory(const char *path, const char *format, size_t peak_max)
{
    vw_ctx *ctx = tu_ctx_new();
    unsigned char *bytes;
    size_t n;
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    n = (size_t)ftell(fp);
    rewind(fp);
    bytes = malloc(n);
    assert_int_equal(fread(bytes, 1, n, fp), n);
    fclose(fp);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.format = format;
    vw_volume *a = NULL, *b = NULL;
    assert_int_equal(vw_volume_read_mem(ctx, &a, bytes, n, "mem", &o), VW_OK);
    vw_ctx *c2 = tu_ctx_new();
    if (vw_volume_read(c2, &b, path, &o) != VW_OK)
        fail_msg("%s: %s", path, vw_ctx_error(c2));
    tr_same_voxels(a, b);
    if (peak_max && vw_ctx_memory_peak(c2) > peak_max)
        fail_msg("%s: peak %zu bytes, more than %zu", path, vw_ctx_memory_peak(c2), peak_max);
    vw_volume_free(a);
    vw_volume_free(b);
    free(bytes);
    tu_ctx_done(ctx);
    tu_ctx_done(c2);
}

static void test_large_files_read_lazily(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = big_pattern(ctx);
    size_t vbytes = vw_volume_count(v) * 4, slack = (size_t)1 << 21;
    char h[4096];
    const char *p = tu_tmp("lazy.nrrd");
    nrrd_head(h, sizeof h, "");
    write_file(p, h, strlen(h), v, tr_host_big(), NULL);
    same_as_memory(p, NULL, vbytes + slack);
    /* the data at the end of the file, after junk */
    nrrd_head(h, sizeof h, "byte skip: -1\n");
    char hj[8192];
    size_t hl = strlen(h);
    memcpy(hj, h, hl);
    memset(hj + hl, 'j', 3000);
    p = tu_tmp("tail.nrrd");
    write_file(p, hj, hl + 3000, v, tr_host_big(), NULL);
    same_as_memory(p, NULL, vbytes + slack);
    /* a header longer than the prefix: read whole, still right */
    size_t big = (size_t)3 << 20;
    char *hb = malloc(big + 4096);
    memcpy(hb, "NRRD0004\n", 9);
    size_t pos = 9;
    while (pos < big)
        pos += (size_t)sprintf(hb + pos, "# a long comment line that pads the header\n");
    nrrd_head(h, sizeof h, "");
    strcpy(hb + pos, h + 9);
    p = tu_tmp("bighead.nrrd");
    write_file(p, hb, strlen(hb), v, tr_host_big(), NULL);
    same_as_memory(p, NULL, 0);
    free(hb);
    /* MetaImage */
    snprintf(h, sizeof h, "ObjectType = Image\nNDims = 3\nDimSize = %d %d %d\nElementType = "
             "MET_FLOAT\nBinaryDataByteOrderMSB = %s\nElementDataFile = LOCAL\n", NX, NY, NZ,
             tr_host_big() ? "True" : "False");
    p = tu_tmp("lazy.mha");
    write_file(p, h, strlen(h), v, tr_host_big(), NULL);
    same_as_memory(p, NULL, vbytes + slack);
    /* MRC in x, y, z order, big-endian data too, and permuted */
    unsigned char m[1024];
    mrc_head(m, 1, 2, 3);
    p = tu_tmp("lazy.mrc");
    write_file(p, m, sizeof m, v, 0, NULL);
    same_as_memory(p, NULL, vbytes + slack);
    mrc_head(m, 2, 1, 3);
    p = tu_tmp("perm.mrc");
    write_file(p, m, sizeof m, v, 0, NULL);
    same_as_memory(p, NULL, 0);
    /* headerless */
    p = tu_tmp("lazy.raw");
    write_file(p, "", 0, v, 0, NULL);
    vw_volume *r = NULL;
    vw_read_opts o;
    vw_read_opts_init(&o);
    char spec[64];
    snprintf(spec, sizeof spec, "%d,%d,%d:f32:little", NX, NY, NZ);
    assert_int_equal(vw_read_opts_parse_raw(&o, spec), VW_OK);
    vw_ctx *c2 = tu_ctx_new();
    assert_int_equal(vw_volume_read(c2, &r, p, &o), VW_OK);
    assert_memory_equal(r->data, v->data, vbytes);
    assert_true(vw_ctx_memory_peak(c2) <= vbytes + slack);
    vw_volume_free(r);
    tu_ctx_done(c2);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* An allocator that truncates a file when the volume is allocated, i.e.
 * after the header was read and before the payload is: what another
 * program truncating the file under the reader does, deterministically. */
typedef struct {
    const char *path;
    size_t at_least; /* the allocation that triggers it */
    off_t to;
    int done;
} shrink_hook;

static void *shrinking_malloc(size_t n, void *u)
{
    shrink_hook *h = u;
    if (!h->done && n >= h->at_least) {
        assert_int_equal(truncate(h->path, h->to), 0);
        h->done = 1;
    }
    return malloc(n);
}

static void expect_shrank(const char *path, off_t to, const char *format)
{
    shrink_hook h = { path, (size_t)NX * NY * NZ * 4, to, 0 };
    vw_allocator al = { shrinking_malloc, NULL, NULL, &h };
    vw_ctx *ctx = vw_ctx_new(&al);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.format = format;
    if (format && strcmp(format, "raw") == 0) {
        char spec[64];
        snprintf(spec, sizeof spec, "%d,%d,%d:f32", NX, NY, NZ);
        assert_int_equal(vw_read_opts_parse_raw(&o, spec), VW_OK);
    }
    vw_volume *v = NULL;
    int st = vw_volume_read(ctx, &v, path, &o);
    assert_true(h.done);
    if (st != VW_ERR_IO || !strstr(vw_ctx_error(ctx), "shrank"))
        fail_msg("%s: status %d, '%s'", path, st, vw_ctx_error(ctx));
    assert_null(v);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

static void test_truncated_while_read(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = big_pattern(ctx);
    char h[4096];
    nrrd_head(h, sizeof h, "");
    const char *p = tu_tmp("shrink.nrrd");
    write_file(p, h, strlen(h), v, tr_host_big(), NULL);
    expect_shrank(p, 1000, NULL);
    write_file(p, h, strlen(h), v, tr_host_big(), NULL);
    expect_shrank(p, (off_t)strlen(h) + 3 * NX * NY * 4, NULL); /* within the data */
    unsigned char m[1024];
    mrc_head(m, 1, 2, 3);
    p = tu_tmp("shrink.mrc");
    write_file(p, m, sizeof m, v, 0, NULL);
    expect_shrank(p, 600, NULL);
    mrc_head(m, 3, 2, 1);
    write_file(p, m, sizeof m, v, 0, NULL);
    expect_shrank(p, 600, NULL);
    p = tu_tmp("shrink.raw");
    write_file(p, "", 0, v, 0, NULL);
    expect_shrank(p, 12345, "raw");
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* Runs `sh -c cmd` with the tool's stdout going to a file; returns the
 * exit status and that output (malloc'd) in *out. */
static int sh_out(char **out, const char *cmd)
{
    char full[2400], op[700];
    snprintf(op, sizeof op, "%s", tu_tmp("sh.out"));
    snprintf(full, sizeof full, "%s > '%s'", cmd, op);
    int st = system(full);
    FILE *fp = fopen(op, "rb");
    assert_non_null(fp);
    *out = calloc(1, 1 << 16);
    assert_true(fread(*out, 1, (1 << 16) - 1, fp) > 0);
    fclose(fp);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

/* The report of `info SRC` (a shell word: "- < f", "f", ...) but for its
 * first line, the name. */
static void same_report(const char *ref_path, const char *cmd)
{
    char *ref, *out, c[2000];
    snprintf(c, sizeof c, "%s info '%s'", tu_bin(), ref_path);
    assert_int_equal(sh_out(&ref, c), 0);
    assert_int_equal(sh_out(&out, cmd), 0);
    if (strcmp(strchr(out, '\n'), strchr(ref, '\n')) != 0)
        fail_msg("'%s' printed\n%s\ninstead of\n%s", cmd, out, ref);
    free(out);
    free(ref);
}

/* `cat x.nrrd | voxwarp info -`, a FIFO, and a gzip NRRD from a pipe. */
static void test_stdin_and_fifo(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = big_pattern(ctx);
    char h[4096], cmd[4000];
    nrrd_head(h, sizeof h, "");
    char path[600], fifo[700], gz[700];
    snprintf(path, sizeof path, "%s", tu_tmp("pipe.nrrd"));
    write_file(path, h, strlen(h), v, tr_host_big(), NULL);
    snprintf(cmd, sizeof cmd, "cat '%s' | %s info -", path, tu_bin());
    same_report(path, cmd);
    snprintf(cmd, sizeof cmd, "%s info - < '%s'", tu_bin(), path);
    same_report(path, cmd);
    snprintf(fifo, sizeof fifo, "%s.fifo", path);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    snprintf(cmd, sizeof cmd, "cat '%s' > '%s' & %s info '%s'", path, fifo, tu_bin(), fifo);
    same_report(path, cmd);
    /* prep probes its input (cache? .den?) before reading it: not a FIFO's
     * bytes, or the reader would miss them and wait for more */
    char vwc[2][700];
    for (int k = 0; k < 2; k++)
        snprintf(vwc[k], sizeof vwc[k], "%s.%d.vwc", path, k);
    snprintf(cmd, sizeof cmd, "cat '%s' > '%s' & timeout 60 %s prep '%s' -o '%s' > /dev/null",
             path, fifo, tu_bin(), fifo, vwc[0]);
    assert_int_equal(system(cmd), 0);
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o '%s'", path, vwc[1]), 0);
    snprintf(cmd, sizeof cmd, "cmp -s '%s' '%s'", vwc[0], vwc[1]);
    assert_int_equal(system(cmd), 0);
    unlink(fifo);
    snprintf(gz, sizeof gz, "%s", tu_tmp("pipe.gz.nrrd"));
    assert_int_equal(tu_run(NULL, NULL, "phantom sphere --size 40 --gzip -o '%s'", gz), 0);
    snprintf(cmd, sizeof cmd, "cat '%s' | %s info -", gz, tu_bin());
    same_report(gz, cmd);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_large_files_read_lazily),
        cmocka_unit_test(test_truncated_while_read),
        cmocka_unit_test(test_stdin_and_fifo),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
