/* mol.c - atomic models: PDB and mmCIF atoms, bonds, CPK colors.
 *
 * Small strict readers with the volume readers' rules for hostile input:
 * every field is bounded before it is read, no count in the file is
 * trusted (there are none: arrays grow through the context's accounted
 * allocator), every line is bounded, and each problem is one message
 * naming the file and the line. */
#include "vw_internal.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MOL_MAX_LINE 4096
#define MOL_MAX_ATOMS 10000000u
#define MOL_MAX_COORD 1e5 /* Angstrom: beyond any real model */

typedef struct mol_build {
    vw_ctx *ctx;
    const char *name;
    vw_molecule *m;
    size_t cap;
    /* PDB serials of every atom read (also the skipped alternative
     * locations, index SIZE_MAX), for CONECT */
    long *serial;
    size_t *serial_index;
    size_t nserial, serial_cap, index_cap;
    size_t bond_cap;
    char altloc;            /* the first alternative location seen */
} mol_build;

static int grow(mol_build *b, void **arr, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return VW_OK;
    size_t n = *cap ? *cap * 2 : 256, bytes;
    while (n < need)
        n *= 2;
    if (!vw__mul(n, elem, &bytes))
        return vw__err(b->ctx, VW_ERR_LIMIT, "reading %s: too many entries", b->name);
    void *p = vw__realloc(b->ctx, *arr, bytes);
    if (!p)
        return vw__err_prefix(b->ctx, "reading %s", b->name);
    *arr = p;
    *cap = n;
    return VW_OK;
}

/* Field [c0, c1) of a fixed-column line (0-based, clipped to the line)
 * copied without the surrounding blanks. */
static void field(const char *line, size_t len, size_t c0, size_t c1, char *out, size_t size)
{
    size_t n = 0;
    if (c1 > len)
        c1 = len;
    while (c0 < c1 && isspace((unsigned char)line[c0]))
        c0++;
    while (c1 > c0 && isspace((unsigned char)line[c1 - 1]))
        c1--;
    for (size_t c = c0; c < c1 && n + 1 < size; c++)
        out[n++] = line[c];
    out[n] = 0;
}

static int parse_coord(const char *s, double *v)
{
    char *end;
    if (!*s)
        return -1;
    *v = strtod(s, &end);
    if (*end || !isfinite(*v) || fabs(*v) > MOL_MAX_COORD)
        return -1;
    return 0;
}

static int parse_long(const char *s, long *v)
{
    char *end;
    if (!*s)
        return -1;
    *v = strtol(s, &end, 10);
    return *end ? -1 : 0;
}

/* The element from the atom name when the element column is empty: the
 * name's first two columns hold it right-justified (" CA " carbon alpha,
 * "FE  " iron); digits and blanks are skipped. */
static void element_from_name(const char *name4, char el[4])
{
    size_t n = 0;
    for (size_t c = 0; c < 2 && name4[c]; c++)
        if (isalpha((unsigned char)name4[c]))
            el[n++] = (char)toupper((unsigned char)name4[c]);
    if (n == 2 && name4[0] == ' ')
        n = 1;
    el[n] = 0;
    if (!n)
        strcpy(el, "X");
}

static void set_element(char el[4], const char *s)
{
    size_t n = 0;
    for (; *s && n < 3; s++)
        if (isalpha((unsigned char)*s))
            el[n++] = (char)toupper((unsigned char)*s);
    el[n] = 0;
    if (!n)
        strcpy(el, "X");
}

/* Keeps the atom unless it is an alternative location after the first.
 * *kept: its index, SIZE_MAX if skipped. */
static int add_atom(mol_build *b, size_t line, const double pos[3], const char *el,
                    const char *name, char alt, size_t *kept)
{
    *kept = SIZE_MAX;
    if (alt && alt != ' ' && alt != '.' && alt != '?') {
        if (!b->altloc)
            b->altloc = alt;
        if (alt != b->altloc)
            return VW_OK;
    }
    if (b->m->natoms >= MOL_MAX_ATOMS)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: more than %u atoms",
                       b->name, line, MOL_MAX_ATOMS);
    int st = grow(b, (void **)&b->m->atoms, &b->cap, b->m->natoms + 1, sizeof(vw_atom));
    if (st)
        return st;
    vw_atom *a = &b->m->atoms[b->m->natoms];
    memset(a, 0, sizeof *a);
    memcpy(a->pos, pos, sizeof a->pos);
    set_element(a->element, el);
    snprintf(a->name, sizeof a->name, "%s", name);
    *kept = b->m->natoms++;
    return VW_OK;
}

static int add_bond(mol_build *b, size_t i, size_t j)
{
    int st = grow(b, (void **)&b->m->bonds, &b->bond_cap, b->m->nbonds + 1,
                  sizeof b->m->bonds[0]);
    if (st)
        return st;
    b->m->bonds[b->m->nbonds][0] = i < j ? i : j;
    b->m->bonds[b->m->nbonds][1] = i < j ? j : i;
    b->m->nbonds++;
    return VW_OK;
}

/* Lines of a buffer: *len without the line end; 0 at the end. */
static int next_line(mol_build *b, const char *d, size_t n, size_t *pos, size_t lineno,
                     const char **line, size_t *len)
{
    if (*pos >= n)
        return 0;
    const char *s = d + *pos;
    const char *e = memchr(s, '\n', n - *pos);
    size_t l = e ? (size_t)(e - s) : n - *pos;
    *pos += l + (e != NULL);
    if (l && s[l - 1] == '\r')
        l--;
    if (l > MOL_MAX_LINE)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: longer than %d bytes",
                       b->name, lineno, MOL_MAX_LINE), -1;
    if (memchr(s, 0, l))
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: a NUL byte (not a text "
                       "file)", b->name, lineno), -1;
    *line = s;
    *len = l;
    return 1;
}

static size_t serial_find(const mol_build *b, long s, int *found)
{
    size_t lo = 0, hi = b->nserial;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (b->serial[mid] < s)
            lo = mid + 1;
        else
            hi = mid;
    }
    *found = lo < b->nserial && b->serial[lo] == s;
    return lo;
}

static int add_conect(mol_build *b);

/* ---- PDB ---- */

static int parse_pdb(mol_build *b, const char *d, size_t n)
{
    const char *line;
    size_t len, pos = 0, lineno = 0;
    int r, st, sorted = 1, models = 0;
    /* CONECT lines are resolved after all atoms: remember where they are */
    size_t conect_first = SIZE_MAX;
    while ((r = next_line(b, d, n, &pos, lineno + 1, &line, &len)) > 0) {
        lineno++;
        if (len >= 5 && memcmp(line, "MODEL", 5) == 0) {
            if (++models > 1)
                break;
            continue;
        }
        if (len >= 6 && memcmp(line, "ENDMDL", 6) == 0)
            break;
        if (len >= 6 && memcmp(line, "CONECT", 6) == 0) {
            if (conect_first == SIZE_MAX)
                conect_first = lineno;
            continue;
        }
        if (!(len >= 6 && (memcmp(line, "ATOM  ", 6) == 0 || memcmp(line, "HETATM", 6) == 0)))
            continue;
        if (len < 54)
            return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: an atom record of "
                           "%zu columns (x, y, z end at column 54)", b->name, lineno, len);
        char f[16], name4[5] = "    ", name[8], el[8];
        double p[3];
        for (int a = 0; a < 3; a++) {
            field(line, len, 30 + 8 * (size_t)a, 38 + 8 * (size_t)a, f, sizeof f);
            if (parse_coord(f, &p[a]))
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: %c coordinate "
                               "'%s' is not a finite number within +-%g", b->name, lineno,
                               "xyz"[a], f, MOL_MAX_COORD);
        }
        memcpy(name4, line + 12, 4);
        for (int c = 0; c < 4; c++)
            if (!isprint((unsigned char)name4[c]))
                name4[c] = ' ';
        field(line, len, 12, 16, name, sizeof name);
        field(line, len, 76, 78, el, sizeof el);
        char e4[4];
        if (el[0])
            set_element(e4, el);
        else
            element_from_name(name4, e4);
        size_t kept;
        if ((st = add_atom(b, lineno, p, e4, name, line[16], &kept)))
            return st;
        long serial;
        field(line, len, 6, 11, f, sizeof f);
        if (parse_long(f, &serial) == 0) {
            if ((st = grow(b, (void **)&b->serial, &b->serial_cap, b->nserial + 1,
                           sizeof(long))) ||
                (st = grow(b, (void **)&b->serial_index, &b->index_cap, b->nserial + 1,
                           sizeof(size_t))))
                return st;
            if (b->nserial && serial < b->serial[b->nserial - 1])
                sorted = 0;
            b->serial[b->nserial] = serial;
            b->serial_index[b->nserial++] = kept;
        }
    }
    if (r < 0)
        return VW_ERR_FORMAT;
    if (conect_first == SIZE_MAX)
        return VW_OK;
    if (!sorted) { /* serials out of order: CONECT lookups need them sorted */
        for (size_t i = 1; i < b->nserial; i++) {
            long s = b->serial[i];
            size_t x = b->serial_index[i], j = i;
            for (; j > 0 && b->serial[j - 1] > s; j--) {
                b->serial[j] = b->serial[j - 1];
                b->serial_index[j] = b->serial_index[j - 1];
            }
            b->serial[j] = s;
            b->serial_index[j] = x;
        }
    }
    pos = 0;
    lineno = 0;
    while ((r = next_line(b, d, n, &pos, lineno + 1, &line, &len)) > 0) {
        lineno++;
        if (!(len >= 6 && memcmp(line, "CONECT", 6) == 0))
            continue;
        size_t idx[5];
        int nidx = 0;
        for (size_t c = 6; c + 5 <= len && nidx < 5; c += 5) {
            char f[8];
            long s;
            field(line, len, c, c + 5, f, sizeof f);
            if (!f[0])
                continue;
            int found = 0;
            size_t at = parse_long(f, &s) ? 0 : serial_find(b, s, &found);
            if (parse_long(f, &s) || !found)
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: CONECT to atom "
                               "serial '%s', which the file does not have", b->name, lineno,
                               f);
            idx[nidx++] = b->serial_index[at];
        }
        for (int k = 1; k < nidx; k++)
            if (idx[0] != SIZE_MAX && idx[k] != SIZE_MAX && idx[0] != idx[k] &&
                (st = add_bond(b, idx[0], idx[k])))
                return st;
    }
    return r < 0 ? VW_ERR_FORMAT : VW_OK;
}

/* ---- mmCIF ---- */

typedef struct cif_tok {
    const char *s;
    size_t len;
    size_t line;
} cif_tok;

/* The next token of a CIF body: a word, a quoted string or a ;-text
 * field (refused: an atom site has none); comments skipped.  Returns 1
 * with *t, 0 at the end, -1 after an error. */
static int cif_next(mol_build *b, const char *d, size_t n, size_t *pos, size_t *line,
                    size_t *col, cif_tok *t)
{
    size_t p = *pos;
    for (;;) {
        /* every isspace() blank, as the word below ends at one (a word
         * must never be empty: the scan would not advance) */
        while (p < n && isspace((unsigned char)d[p])) {
            if (d[p] == '\n') {
                (*line)++;
                *col = 0;
            } else {
                (*col)++;
            }
            p++;
        }
        if (p < n && d[p] == '#') {
            while (p < n && d[p] != '\n')
                p++;
            continue;
        }
        break;
    }
    if (p >= n) {
        *pos = p;
        return 0;
    }
    if (d[p] == ';' && *col == 0)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: a ;-delimited text field "
                       "inside the atom table", b->name, *line), -1;
    size_t start = p;
    if (d[p] == '\'' || d[p] == '"') {
        char q = d[p++];
        start = p;
        /* a quote ends a string only before a blank or the end */
        while (p < n && d[p] != '\n' &&
               !(d[p] == q && (p + 1 >= n || isspace((unsigned char)d[p + 1]))))
            p++;
        if (p >= n || d[p] != q)
            return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: unterminated quoted "
                           "string", b->name, *line), -1;
        t->s = d + start;
        t->len = p - start;
        p++;
    } else {
        while (p < n && !isspace((unsigned char)d[p])) {
            if (d[p] == 0)
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: a NUL byte "
                               "(not a text file)", b->name, *line), -1;
            p++;
        }
        t->s = d + start;
        t->len = p - start;
    }
    if (t->len > MOL_MAX_LINE)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: a value longer than %d "
                       "bytes", b->name, *line, MOL_MAX_LINE), -1;
    *col += p - *pos;
    t->line = *line;
    *pos = p;
    return 1;
}

/* t starts with s (ASCII case-insensitive, as CIF tags are). */
static int tok_prefix(const cif_tok *t, const char *s)
{
    size_t l = strlen(s);
    if (t->len < l)
        return 0;
    for (size_t i = 0; i < l; i++)
        if (tolower((unsigned char)t->s[i]) != tolower((unsigned char)s[i]))
            return 0;
    return 1;
}

static int tok_is(const cif_tok *t, const char *s)
{
    return t->len == strlen(s) && tok_prefix(t, s);
}

static void tok_copy(const cif_tok *t, char *out, size_t size)
{
    size_t l = t->len < size - 1 ? t->len : size - 1;
    memcpy(out, t->s, l);
    out[l] = 0;
}

enum { C_X, C_Y, C_Z, C_TYPE, C_LABEL_ATOM, C_AUTH_ATOM, C_ALT, C_MODEL, C_N };
#define CIF_MAX_COLS 64

static int parse_cif(mol_build *b, const char *d, size_t n)
{
    static const char *const tags[C_N] = {
        "_atom_site.cartn_x", "_atom_site.cartn_y", "_atom_site.cartn_z",
        "_atom_site.type_symbol", "_atom_site.label_atom_id", "_atom_site.auth_atom_id",
        "_atom_site.label_alt_id", "_atom_site.pdbx_pdb_model_num",
    };
    size_t pos = 0, line = 1, col = 0;
    cif_tok t;
    int r, st;
    /* find "loop_" followed by _atom_site tags */
    for (;;) {
        r = cif_next(b, d, n, &pos, &line, &col, &t);
        if (r < 0)
            return VW_ERR_FORMAT;
        if (r == 0)
            return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: no _atom_site loop (not an "
                           "mmCIF coordinate file)", b->name);
        if (!tok_is(&t, "loop_"))
            continue;
        size_t save = pos, sl = line, sc = col;
        r = cif_next(b, d, n, &pos, &line, &col, &t);
        if (r < 0)
            return VW_ERR_FORMAT;
        if (r && tok_prefix(&t, "_atom_site."))
            break;
        pos = save, line = sl, col = sc;
    }
    int idx[C_N], ncol = 0;
    for (int c = 0; c < C_N; c++)
        idx[c] = -1;
    size_t loop_line = t.line;
    do {
        if (ncol >= CIF_MAX_COLS)
            return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: more than %d "
                           "_atom_site columns", b->name, t.line, CIF_MAX_COLS);
        for (int c = 0; c < C_N; c++)
            if (tok_is(&t, tags[c]))
                idx[c] = ncol;
        ncol++;
        r = cif_next(b, d, n, &pos, &line, &col, &t);
        if (r < 0)
            return VW_ERR_FORMAT;
    } while (r && tok_prefix(&t, "_atom_site."));
    for (int c = 0; c < 3; c++)
        if (idx[c] < 0)
            return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: the _atom_site loop "
                           "has no %s", b->name, loop_line, tags[c]);
    cif_tok row[CIF_MAX_COLS];
    int have = 0;
    char first_model[64] = "";
    while (r > 0) {
        if (t.s[0] == '_' || tok_is(&t, "loop_") || tok_prefix(&t, "data_") ||
            tok_is(&t, "stop_") || tok_is(&t, "global_"))
            break;
        row[have++] = t;
        if (have == ncol) {
            have = 0;
            char v[64];
            if (idx[C_MODEL] >= 0) {
                tok_copy(&row[idx[C_MODEL]], v, sizeof v);
                if (!first_model[0])
                    snprintf(first_model, sizeof first_model, "%s", v);
                else if (strcmp(first_model, v) != 0)
                    goto next; /* a later model */
            }
            double p[3];
            for (int a = 0; a < 3; a++) {
                tok_copy(&row[idx[a]], v, sizeof v);
                if (parse_coord(v, &p[a]))
                    return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: %s '%s' is "
                                   "not a finite number within +-%g", b->name,
                                   row[idx[a]].line, tags[a] + 11, v, MOL_MAX_COORD);
            }
            char el[8] = "", name[8] = "", alt = 0;
            int ni = idx[C_LABEL_ATOM] >= 0 ? idx[C_LABEL_ATOM] : idx[C_AUTH_ATOM];
            if (ni >= 0)
                tok_copy(&row[ni], name, sizeof name);
            if (idx[C_TYPE] >= 0)
                tok_copy(&row[idx[C_TYPE]], el, sizeof el);
            if (idx[C_ALT] >= 0 && row[idx[C_ALT]].len == 1)
                alt = row[idx[C_ALT]].s[0];
            else if (idx[C_ALT] >= 0 && row[idx[C_ALT]].len > 1)
                alt = row[idx[C_ALT]].s[0]; /* "A1": its first letter */
            if (!el[0]) {
                char n4[5] = "    ";
                memcpy(n4 + 1, name, strlen(name) < 3 ? strlen(name) : 3);
                char e4[4];
                element_from_name(n4, e4);
                snprintf(el, sizeof el, "%s", e4);
            }
            size_t kept;
            if ((st = add_atom(b, row[0].line, p, el, name, alt, &kept)))
                return st;
        }
    next:
        r = cif_next(b, d, n, &pos, &line, &col, &t);
    }
    if (r < 0)
        return VW_ERR_FORMAT;
    if (have)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: the _atom_site loop ends "
                       "inside a row (%d of %d values)", b->name, row[0].line, have, ncol);
    return VW_OK;
}

/* mmCIF when the first word is data_ (or a CIF comment / loop_ starts
 * the file); else PDB. */
static int is_cif(const char *d, size_t n)
{
    size_t p = 0;
    while (p < n) {
        while (p < n && isspace((unsigned char)d[p]))
            p++;
        if (p < n && d[p] == '#') {
            while (p < n && d[p] != '\n')
                p++;
            continue;
        }
        break;
    }
    return (n - p >= 5 && (strncmp(d + p, "data_", 5) == 0 || strncmp(d + p, "loop_", 5) == 0));
}

int vw_molecule_parse(vw_ctx *ctx, vw_molecule **out, const char *name, const void *data,
                      size_t len)
{
    *out = NULL;
    if (!data && len)
        return vw__err(ctx, VW_ERR_ARG, "reading a molecule: no data");
    mol_build b = { 0 };
    b.ctx = ctx;
    b.name = name ? name : "(memory)";
    b.m = vw__calloc(ctx, 1, sizeof *b.m);
    if (!b.m)
        return vw__err_prefix(ctx, "reading %s", b.name);
    b.m->ctx = ctx;
    const char *d = data ? data : "";
    int st = is_cif(d, len) ? parse_cif(&b, d, len) : parse_pdb(&b, d, len);
    if (!st && b.m->natoms == 0)
        st = vw__err(ctx, VW_ERR_FORMAT, "reading %s: no atoms (no ATOM / HETATM record or "
                     "_atom_site row)", b.name);
    if (!st)
        st = add_conect(&b);
    vw__free(ctx, b.serial);
    vw__free(ctx, b.serial_index);
    if (st) {
        vw_molecule_free(b.m);
        return st;
    }
    *out = b.m;
    return VW_OK;
}

int vw_molecule_read(vw_ctx *ctx, vw_molecule **out, const char *path)
{
    unsigned char *data;
    size_t len;
    *out = NULL;
    int st = vw__read_file(ctx, path, &data, &len, 0);
    if (st)
        return st;
    st = vw_molecule_parse(ctx, out, path, data, len);
    vw__free(ctx, data);
    return st;
}

void vw_molecule_free(vw_molecule *m)
{
    if (!m)
        return;
    vw__free(m->ctx, m->atoms);
    vw__free(m->ctx, m->bonds);
    vw__free(m->ctx, m);
}

/* ---- bonds by distance ---- */

static double covalent_radius(const char *el)
{
    static const struct { const char *el; double r; } tab[] = {
        { "H", 0.31 }, { "C", 0.76 }, { "N", 0.71 }, { "O", 0.66 }, { "P", 1.07 }, { "S", 1.05 },
    };
    for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++)
        if (strcmp(el, tab[i].el) == 0)
            return tab[i].r;
    return 1.2;
}

#define BOND_TOL 0.4
#define BOND_MIN 0.4
#define BOND_CELL 3.2 /* >= the longest bond: 1.2 + 1.2 + 0.4 */

static uint64_t cell_hash(long x, long y, long z)
{
    uint64_t h = (uint64_t)x * 0x9E3779B97F4A7C15u ^ (uint64_t)y * 0xC2B2AE3D27D4EB4Fu ^
                 (uint64_t)z * 0x165667B19E3779F9u;
    return h ^ (h >> 29);
}

static int cmp_bond(const void *a, const void *b)
{
    const size_t *x = a, *y = b;
    return x[0] != y[0] ? (x[0] < y[0] ? -1 : 1) : x[1] < y[1] ? -1 : x[1] > y[1];
}

int vw_molecule_bonds(vw_ctx *ctx, vw_molecule *m)
{
    size_t n = m->natoms, nb = 0, cap = 0;
    size_t (*bonds)[2] = NULL;
    /* a hash table of cells: buckets of a chain through next[] */
    size_t nbuck = 1;
    while (nbuck < 2 * n)
        nbuck *= 2;
    size_t *head = vw__malloc(ctx, nbuck * sizeof *head);
    size_t *next = vw__malloc(ctx, (n ? n : 1) * sizeof *next);
    long (*cell)[3] = vw__malloc(ctx, (n ? n : 1) * sizeof *cell);
    double *rad = vw__malloc(ctx, (n ? n : 1) * sizeof *rad);
    int st = VW_OK;
    if (!head || !next || !cell || !rad) {
        st = vw__err_prefix(ctx, "finding bonds");
        goto done;
    }
    for (size_t b = 0; b < nbuck; b++)
        head[b] = SIZE_MAX;
    for (size_t i = 0; i < n; i++) {
        for (int a = 0; a < 3; a++)
            cell[i][a] = (long)floor(m->atoms[i].pos[a] / BOND_CELL);
        rad[i] = covalent_radius(m->atoms[i].element);
        size_t h = cell_hash(cell[i][0], cell[i][1], cell[i][2]) & (nbuck - 1);
        next[i] = head[h];
        head[h] = i;
    }
    for (size_t i = 0; i < n; i++) {
        size_t seen[27];
        int nseen = 0;
        for (int dz = -1; dz <= 1; dz++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    size_t h = cell_hash(cell[i][0] + dx, cell[i][1] + dy, cell[i][2] + dz) &
                               (nbuck - 1);
                    int dup = 0;
                    for (int q = 0; q < nseen; q++)
                        dup |= seen[q] == h;
                    if (dup)
                        continue;
                    seen[nseen++] = h;
                    for (size_t j = head[h]; j != SIZE_MAX; j = next[j]) {
                        if (j <= i)
                            continue;
                        const double *p = m->atoms[i].pos, *q = m->atoms[j].pos;
                        double dd = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                    (p[2] - q[2]) * (p[2] - q[2]);
                        double mx = rad[i] + rad[j] + BOND_TOL;
                        if (dd < BOND_MIN * BOND_MIN || dd >= mx * mx)
                            continue;
                        if (nb == cap) {
                            size_t nc = cap ? 2 * cap : 1024;
                            void *nbp = vw__realloc(ctx, bonds, nc * sizeof *bonds);
                            if (!nbp) {
                                st = vw__err_prefix(ctx, "finding bonds");
                                goto done;
                            }
                            bonds = nbp;
                            cap = nc;
                        }
                        bonds[nb][0] = i;
                        bonds[nb][1] = j;
                        nb++;
                    }
                }
    }
    if (nb) /* qsort's base must not be NULL, even for no element */
        qsort(bonds, nb, sizeof *bonds, cmp_bond);
    vw__free(ctx, m->bonds);
    m->bonds = bonds;
    m->nbonds = nb;
    bonds = NULL;
done:
    vw__free(ctx, bonds);
    vw__free(ctx, head);
    vw__free(ctx, next);
    vw__free(ctx, cell);
    vw__free(ctx, rad);
    return st;
}

/* The distance bonds, then the file's CONECT bonds (b->m->bonds on entry)
 * that are not among them. */
static int add_conect(mol_build *b)
{
    size_t nconect = b->m->nbonds;
    size_t (*conect)[2] = b->m->bonds;
    b->m->bonds = NULL;
    b->m->nbonds = 0;
    int st = vw_molecule_bonds(b->ctx, b->m);
    if (!st && nconect) {
        size_t nd = b->m->nbonds, total;
        if (!vw__add(nd, nconect, &total))
            st = vw__err(b->ctx, VW_ERR_LIMIT, "reading %s: too many bonds", b->name);
        void *p = st ? NULL : vw__realloc(b->ctx, b->m->bonds, total * sizeof *conect);
        if (!st && !p)
            st = vw__err_prefix(b->ctx, "reading %s", b->name);
        if (!st) {
            b->m->bonds = p;
            for (size_t k = 0; k < nconect; k++)
                if (!nd || !bsearch(conect[k], b->m->bonds, nd, sizeof *conect, cmp_bond))
                    memcpy(b->m->bonds[b->m->nbonds++], conect[k], sizeof *conect);
        }
    }
    vw__free(b->ctx, conect);
    return st;
}

/* ---- CPK colors (Jmol's) ---- */

void vw_element_color(const char *el, double rgb[3])
{
    static const struct { const char *el; unsigned rgb; } tab[] = {
        { "H", 0xffffff }, { "C", 0x909090 }, { "N", 0x3050f8 }, { "O", 0xff0d0d },
        { "S", 0xffff30 }, { "P", 0xff8000 }, { "FE", 0xe06633 }, { "CL", 0x1ff01f },
        { "NA", 0xab5cf2 }, { "MG", 0x8aff00 }, { "ZN", 0x7d80b0 }, { "CA", 0x3dff00 },
    };
    unsigned c = 0xff1493; /* unknown: pink */
    for (size_t i = 0; el && i < sizeof tab / sizeof tab[0]; i++)
        if (strcmp(el, tab[i].el) == 0)
            c = tab[i].rgb;
    rgb[0] = ((c >> 16) & 255) / 255.0;
    rgb[1] = ((c >> 8) & 255) / 255.0;
    rgb[2] = (c & 255) / 255.0;
}
