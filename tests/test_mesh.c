/* test_mesh.c - the STL and OBJ readers. */
#include "tu_mesh.h"

static vw_mesh *parse_ok(vw_ctx *ctx, const char *name, const void *d, size_t n)
{
    vw_mesh *m = NULL;
    if (vw_mesh_parse(ctx, &m, name, d, n) != VW_OK)
        fail_msg("%s: %s", name, vw_ctx_error(ctx));
    return m;
}

static void test_stl_binary_and_ascii(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    size_t n;
    const double c[3] = { 1, 2, 3 };
    float *tri = tm_icosphere(2, c, 5, &n);
    assert_int_equal(n, 320);
    tm_write_stl_binary(tu_tmp("s.stl"), tri, n);
    tm_write_stl_ascii(tu_tmp("a.stl"), tri, n);
    vw_mesh *b = NULL, *a = NULL;
    assert_int_equal(vw_mesh_read(ctx, &b, tu_tmp("s.stl")), VW_OK);
    assert_int_equal(vw_mesh_read(ctx, &a, tu_tmp("a.stl")), VW_OK);
    assert_int_equal(b->ntris, n);
    assert_int_equal(a->ntris, n);
    /* binary: the floats exactly; ASCII: printed with 9 digits, exact too */
    assert_memory_equal(b->tris, tri, n * 9 * sizeof(float));
    assert_memory_equal(a->tris, tri, n * 9 * sizeof(float));
    vw_mesh_free(a);
    vw_mesh_free(b);
    free(tri);
    tu_ctx_done(ctx);
}

static void test_obj(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    /* a unit square as a quad (fanned into 2 triangles), a triangle with
     * negative indices and v/vt/vn references; other records ignored */
    const char *obj = "# square\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                      "vt 0 0\nf 1 2 3 4\nusemtl x\nf -4/1/1 -3/1/1 -1/1/1\n";
    vw_mesh *m = parse_ok(ctx, "sq.obj", obj, strlen(obj));
    assert_int_equal(m->ntris, 3);
    const float want[3][9] = { { 0, 0, 0, 1, 0, 0, 1, 1, 0 },
                               { 0, 0, 0, 1, 1, 0, 0, 1, 0 },
                               { 0, 0, 0, 1, 0, 0, 0, 1, 0 } };
    assert_memory_equal(m->tris, want, sizeof want);
    vw_mesh_free(m);
    tu_ctx_done(ctx);
}

static void expect_error(const char *name, const void *d, size_t n, const char *what)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_mesh *m = (vw_mesh *)1;
    assert_true(vw_mesh_parse(ctx, &m, name, d, n) != VW_OK);
    assert_null(m);
    const char *msg = vw_ctx_error(ctx);
    if (!strstr(msg, name) || !strstr(msg, what))
        fail_msg("message '%s' lacks '%s' or '%s'", msg, name, what);
    tu_ctx_done(ctx);
}

static void test_hostile(void **state)
{
    (void)state;
    size_t n;
    const double c[3] = { 0, 0, 0 };
    float *tri = tm_icosphere(1, c, 1, &n);
    tm_write_stl_binary(tu_tmp("b.stl"), tri, n);
    size_t len;
    unsigned char *d = tu_slurp(tu_tmp("b.stl"), &len);
    assert_int_equal(len, 84 + 50 * n);
    /* truncated: a triangle short, and a header only */
    expect_error("t.stl", d, len - 7, "truncated");
    expect_error("h.stl", d, 60, "84-byte header");
    /* a count far larger than the file */
    unsigned char *e = malloc(len);
    memcpy(e, d, len);
    e[80] = e[81] = e[82] = 0xff, e[83] = 0x7f;
    expect_error("count.stl", e, len, "2147483647 triangles need");
    /* a NaN coordinate in triangle 3 */
    memcpy(e, d, len);
    float nan = NAN;
    memcpy(e + 84 + 3 * 50 + 12 + 4, &nan, 4);
    expect_error("nan.stl", e, len, "triangle 3");
    free(e);
    free(d);
    free(tri);
    /* ASCII STL */
    const char *a1 = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n";
    expect_error("a1.stl", a1, strlen(a1), "truncated");
    const char *a2 = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 nan\n";
    expect_error("a2.stl", a2, strlen(a2), "line 5: vertex");
    const char *a3 = "solid x\nfacet normal 0 0 1\nvertex 0 0 0\nvertex 1 0 0\nendfacet\n";
    expect_error("a3.stl", a3, strlen(a3), "line 5: a facet of 2 vertices");
    /* OBJ */
    const char *o1 = "v 0 0 0\nv 1 0 0\nf 1 2 3\n";
    expect_error("o1.obj", o1, strlen(o1), "line 3: f: vertex index '3'");
    const char *o2 = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 -4 2\n";
    expect_error("o2.obj", o2, strlen(o2), "line 4: f: vertex index '-4'");
    const char *o3 = "v 0 0\n";
    expect_error("o3.obj", o3, strlen(o3), "line 1: v: expected three");
    const char *o4 = "v 0 0 1e30\n";
    expect_error("o4.obj", o4, strlen(o4), "line 1: v:");
    const char *o5 = "v 0 0 0\nf 1 1\n";
    expect_error("o5.obj", o5, strlen(o5), "line 2: f: a face of 2 vertices");
    expect_error("empty.obj", "# nothing\n", 10, "no triangles");
    size_t big = 9000;
    char *l = malloc(big);
    memset(l, 'v', big);
    expect_error("long.obj", l, big, "line 1: longer than");
    free(l);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stl_binary_and_ascii),
        cmocka_unit_test(test_obj),
        cmocka_unit_test(test_hostile),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
