/* test_mol.c - the PDB and mmCIF atom readers, bonds and CPK colors. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static vw_molecule *read_ok(vw_ctx *ctx, const char *name)
{
    vw_molecule *m = NULL;
    if (vw_molecule_read(ctx, &m, tu_data(name)) != VW_OK)
        fail_msg("%s: %s", name, vw_ctx_error(ctx));
    return m;
}

static size_t count_element(const vw_molecule *m, const char *el)
{
    size_t n = 0;
    for (size_t i = 0; i < m->natoms; i++)
        n += strcmp(m->atoms[i].element, el) == 0;
    return n;
}

static int has_bond(const vw_molecule *m, size_t i, size_t j)
{
    for (size_t b = 0; b < m->nbonds; b++)
        if ((m->bonds[b][0] == i && m->bonds[b][1] == j) ||
            (m->bonds[b][0] == j && m->bonds[b][1] == i))
            return 1;
    return 0;
}

static void test_pdb(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_molecule *m = read_ok(ctx, "model/1orc.pdb");
    /* 547 atoms without alternative location, 6 of location A (B dropped) */
    assert_int_equal(m->natoms, 553);
    assert_string_equal(m->atoms[0].element, "N");
    assert_string_equal(m->atoms[1].name, "CA");
    assert_true(fabs(m->atoms[0].pos[0] - 12.772) < 1e-9);
    assert_true(fabs(m->atoms[0].pos[1] - 36.309) < 1e-9);
    assert_true(fabs(m->atoms[0].pos[2] - 7.065) < 1e-9);
    assert_int_equal(count_element(m, "S"), 1);
    /* the backbone N-CA bond by distance (1.47 A), never N to a far atom */
    assert_true(has_bond(m, 0, 1));
    assert_false(has_bond(m, 0, m->natoms - 1));
    /* a protein has about one bond per heavy atom, waters none */
    assert_true(m->nbonds > 400 && m->nbonds < 600);
    vw_molecule_free(m);
    tu_ctx_done(ctx);
}

static void test_conect(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_molecule *m = read_ok(ctx, "model/4oz7.pdb");
    assert_int_equal(m->natoms, 181);
    /* "CONECT    1    3   14   15": serials 1..181 are atoms 0..180 */
    assert_true(has_bond(m, 0, 2) && has_bond(m, 0, 13) && has_bond(m, 0, 14));
    for (size_t b = 1; b < m->nbonds; b++) /* no duplicate */
        assert_false(m->bonds[b][0] == m->bonds[b - 1][0] &&
                     m->bonds[b][1] == m->bonds[b - 1][1]);
    vw_molecule_free(m);
    tu_ctx_done(ctx);
}

static void test_mmcif(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_molecule *m = read_ok(ctx, "model/5i55.cif");
    /* 200 atoms with label_alt_id ".", 9 of A, 9 of B (dropped) */
    assert_int_equal(m->natoms, 209);
    /* the ninth row: "ATOM 9 N N . GLU A 1 2 ? 2.464 5.718 24.671" */
    assert_string_equal(m->atoms[8].element, "N");
    assert_string_equal(m->atoms[8].name, "N");
    assert_true(fabs(m->atoms[8].pos[0] - 2.464) < 1e-9);
    assert_true(fabs(m->atoms[8].pos[2] - 24.671) < 1e-9);
    assert_true(m->nbonds > 150);
    vw_molecule_free(m);
    tu_ctx_done(ctx);
}

/* A small PDB made here: the same text read as PDB gives what it says. */
static const char *const good_pdb =
    "HEADER    TEST\n"
    "ATOM      1  O   HOH A   1       1.000   2.000   3.000  1.00  0.00           O  \n"
    "HETATM    2 FE   HEM A   2       4.000   2.000   3.000  1.00  0.00              \n"
    "CONECT    1    2\n"
    "END\n";

static void test_small_pdb(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_molecule *m = NULL;
    assert_int_equal(vw_molecule_parse(ctx, &m, "small.pdb", good_pdb, strlen(good_pdb)),
                     VW_OK);
    assert_int_equal(m->natoms, 2);
    assert_string_equal(m->atoms[0].element, "O");
    assert_string_equal(m->atoms[1].element, "FE"); /* from the name's columns */
    /* 3 A apart: no distance bond, but CONECT says so */
    assert_int_equal(m->nbonds, 1);
    vw_molecule_free(m);
    tu_ctx_done(ctx);
}

/* Each hostile input: VW_ERR_FORMAT (or a memory error), a message that
 * names the file and contains `what`. */
static void expect_error(const char *text, size_t len, const char *what, size_t max_memory)
{
    vw_ctx *ctx = tu_ctx_new();
    if (max_memory)
        vw_ctx_set_max_memory(ctx, max_memory);
    vw_molecule *m = (vw_molecule *)1;
    int st = vw_molecule_parse(ctx, &m, "bad.pdb", text, len ? len : strlen(text));
    assert_true(st != VW_OK);
    assert_null(m);
    const char *msg = vw_ctx_error(ctx);
    if (!strstr(msg, "bad.pdb") || !strstr(msg, what))
        fail_msg("message '%s' lacks 'bad.pdb' or '%s'", msg, what);
    tu_ctx_done(ctx);
}

static void test_hostile(void **state)
{
    (void)state;
    expect_error("ATOM      1  N   GLN A   3         nan  36.309   7.065\n", 0, "line 1", 0);
    expect_error("REMARK\nATOM      1  N   GLN A   3      1e300   36.309   7.065\n", 0,
                 "line 2: x coordinate", 0);
    expect_error("ATOM      1  N   GLN A   3      12.772  36.309\n", 0, "columns", 0);
    expect_error("ATOM      1  N   GLN A   3      12.7x2  36.309   7.065\n", 0, "x coordinate",
                 0);
    expect_error("HEADER\nEND\n", 0, "no atoms", 0);
    expect_error(" ", 0, "no atoms", 0);
    char nul[] = "ATOM      1  N   GLN A   3      12.772  36.309   7.065\0\n";
    expect_error(nul, sizeof nul - 1, "NUL", 0);
    expect_error("ATOM      1  N   GLN A   3      12.772  36.309   7.065\nCONECT    1    9\n", 0, "line 2: CONECT to atom serial '9'", 0);
    /* an overlong line */
    size_t n = 10000;
    char *big = malloc(n + 1);
    memset(big, 'A', n);
    big[n] = 0;
    expect_error(big, n, "line 1: longer than", 0);
    free(big);
    /* an absurd number of atoms for the memory allowed: a clean error */
    const char *line = "ATOM      1  C   GLY A   1       1.000   2.000   3.000\n";
    size_t ll = strlen(line), count = 200000;
    char *many = malloc(ll * count);
    for (size_t i = 0; i < count; i++)
        memcpy(many + i * ll, line, ll);
    vw_ctx *ctx = tu_ctx_new();
    vw_ctx_set_max_memory(ctx, (size_t)4 << 20);
    vw_molecule *m;
    assert_true(vw_molecule_parse(ctx, &m, "many.pdb", many, ll * count) != VW_OK);
    assert_non_null(strstr(vw_ctx_error(ctx), "many.pdb"));
    tu_ctx_done(ctx);
    free(many);
    /* mmCIF */
    expect_error("data_x\nloop_\n_atom_site.id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n"
                 "_atom_site.Cartn_z\n1 1.0 2.0 3.0\n2 1.0 2.0\n", 0, "line 8: the _atom_site "
                 "loop ends inside a row", 0);
    expect_error("data_x\nloop_\n_atom_site.id\n_atom_site.Cartn_x\n1 1.0\n", 0, "no "
                 "_atom_site.cartn_y", 0);
    expect_error("data_x\nloop_\n_atom_site.id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n"
                 "_atom_site.Cartn_z\n1 1.0 inf 3.0\n", 0, "line 7: cartn_y 'inf'", 0);
    expect_error("data_x\nloop_\n_atom_site.id\n_atom_site.Cartn_x\n_atom_site.Cartn_y\n"
                 "_atom_site.Cartn_z\n1 'abc 2.0 3.0\n", 0, "unterminated", 0);
    expect_error("data_x\n_cell.length_a 10\n", 0, "no _atom_site loop", 0);
    /* blanks other than space, tab and line ends (a vertical tab, a form
     * feed) separate words too: found by the fuzzer as an endless loop */
    expect_error("data_x\vloop_\f_atom_site.id\v_atom_site.Cartn_x\v1\f", 0, "no "
                 "_atom_site.cartn_y", 0);
}

static void test_colors(void **state)
{
    (void)state;
    double c[3];
    vw_element_color("O", c);
    assert_true(c[0] == 1 && c[1] < 0.1 && c[2] < 0.1);
    vw_element_color("N", c);
    assert_true(c[2] > 0.9 && c[0] < 0.3);
    vw_element_color("C", c);
    assert_true(c[0] == c[1] && c[1] == c[2] && c[0] > 0.4 && c[0] < 0.7);
    vw_element_color("XX", c);
    assert_true(c[0] == 1 && c[2] > 0.5); /* pink */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pdb),       cmocka_unit_test(test_conect),
        cmocka_unit_test(test_mmcif),     cmocka_unit_test(test_small_pdb),
        cmocka_unit_test(test_hostile),   cmocka_unit_test(test_colors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
