/* mesh.c - triangle meshes: STL (binary and ASCII) and Wavefront OBJ.
 *
 * Small strict readers, with the volume readers' rules for hostile input:
 * a binary STL's triangle count must account for the file's size exactly
 * (a count larger than the file is an error before any allocation),
 * every line is bounded, coordinates must be finite and plausible, face
 * indices must name vertices that exist, and each problem is one message
 * naming the file and the line (or the byte offset). */
#include "vw_internal.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bytes.h"

#define MESH_MAX_LINE 4096
#define MESH_MAX_TRIS 50000000u
#define MESH_MAX_COORD 1e7

typedef struct mesh_build {
    vw_ctx *ctx;
    const char *name;
    vw_mesh *m;
    size_t cap;
} mesh_build;

static int add_tri(mesh_build *b, const float v[9], size_t line)
{
    if (b->m->ntris >= MESH_MAX_TRIS)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: more than %u triangles",
                       b->name, line, MESH_MAX_TRIS);
    if (b->m->ntris == b->cap) {
        size_t n = b->cap ? 2 * b->cap : 1024;
        void *p = vw__realloc(b->ctx, b->m->tris, n * sizeof b->m->tris[0]);
        if (!p)
            return vw__err_prefix(b->ctx, "reading %s", b->name);
        b->m->tris = p;
        b->cap = n;
    }
    memcpy(b->m->tris[b->m->ntris++], v, 9 * sizeof(float));
    return VW_OK;
}

static int coord_ok(double v) { return isfinite(v) && fabs(v) <= MESH_MAX_COORD; }

/* ---- binary STL ---- */

static int parse_stl_binary(mesh_build *b, const unsigned char *d, size_t n)
{
    uint32_t count = vw__get32(d + 80, 0);
    size_t need = 84 + (size_t)count * 50;
    if ((size_t)count > (n - 84) / 50)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: binary STL: %u triangles need %zu "
                       "bytes, the file has %zu (truncated, or the count is wrong)", b->name,
                       count, need, n);
    if (need != n)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: binary STL: %u triangles need %zu "
                       "bytes, the file has %zu", b->name, count, need, n);
    if (count > MESH_MAX_TRIS)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: binary STL: more than %u triangles",
                       b->name, MESH_MAX_TRIS);
    size_t bytes;
    if (!vw__mul(count ? count : 1, sizeof b->m->tris[0], &bytes) ||
        !(b->m->tris = vw__malloc(b->ctx, bytes)))
        return vw__err_prefix(b->ctx, "reading %s", b->name);
    b->cap = count;
    for (uint32_t t = 0; t < count; t++) {
        const unsigned char *p = d + 84 + (size_t)t * 50 + 12; /* after the normal */
        float v[9];
        for (int c = 0; c < 9; c++) {
            v[c] = vw__getf32(p + 4 * c, 0);
            if (!coord_ok(v[c]))
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: binary STL: triangle %u "
                               "(byte %zu): coordinate %g is not finite or beyond +-%g",
                               b->name, t, (size_t)(p - d) + 4 * (size_t)c, (double)v[c],
                               MESH_MAX_COORD);
        }
        memcpy(b->m->tris[t], v, sizeof v);
    }
    b->m->ntris = count;
    return VW_OK;
}

/* ---- text lines ---- */

typedef struct text_in {
    mesh_build *b;
    const char *d;
    size_t n, pos, line;
} text_in;

/* The next line, NUL-terminated in buf; 0 at the end, -1 after an error. */
static int text_line(text_in *in, char *buf, size_t size)
{
    if (in->pos >= in->n)
        return 0;
    const char *s = in->d + in->pos;
    const char *e = memchr(s, '\n', in->n - in->pos);
    size_t l = e ? (size_t)(e - s) : in->n - in->pos;
    in->pos += l + (e != NULL);
    in->line++;
    if (l && s[l - 1] == '\r')
        l--;
    if (l >= size || l > MESH_MAX_LINE)
        return vw__err(in->b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: longer than %d bytes",
                       in->b->name, in->line, MESH_MAX_LINE), -1;
    if (memchr(s, 0, l))
        return vw__err(in->b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: a NUL byte (not a "
                       "text file)", in->b->name, in->line), -1;
    memcpy(buf, s, l);
    buf[l] = 0;
    return 1;
}

static char *skip_blank(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* n numbers after s; -1 if one is missing, malformed or implausible. */
static int numbers(char *s, double *v, int n, char **end)
{
    for (int k = 0; k < n; k++) {
        char *e;
        s = skip_blank(s);
        v[k] = strtod(s, &e);
        if (e == s || (*e && *e != ' ' && *e != '\t') || !coord_ok(v[k]))
            return -1;
        s = e;
    }
    if (end)
        *end = s;
    return 0;
}

static int word_is(const char *s, const char *w)
{
    size_t l = strlen(w);
    return strncmp(s, w, l) == 0 && (s[l] == 0 || s[l] == ' ' || s[l] == '\t');
}

/* ---- ASCII STL ---- */

static int parse_stl_ascii(mesh_build *b, const char *d, size_t n)
{
    text_in in = { b, d, n, 0, 0 };
    char buf[MESH_MAX_LINE + 2];
    float v[9];
    int nv = 0, r, in_facet = 0;
    while ((r = text_line(&in, buf, sizeof buf)) > 0) {
        char *s = skip_blank(buf);
        if (word_is(s, "facet")) {
            if (in_facet)
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: facet inside a "
                               "facet (endfacet missing)", b->name, in.line);
            in_facet = 1;
            nv = 0;
        } else if (word_is(s, "vertex")) {
            double p[3];
            if (!in_facet || nv >= 3)
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: a vertex outside "
                               "a facet or a fourth one", b->name, in.line);
            char *e;
            if (numbers(s + 6, p, 3, &e) || *skip_blank(e))
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: vertex: expected "
                               "three finite coordinates within +-%g", b->name, in.line,
                               MESH_MAX_COORD);
            for (int c = 0; c < 3; c++)
                v[3 * nv + c] = (float)p[c];
            nv++;
        } else if (word_is(s, "endfacet")) {
            if (!in_facet || nv != 3)
                return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: a facet of %d "
                               "vertices (3 expected)", b->name, in.line, nv);
            int st = add_tri(b, v, in.line);
            if (st)
                return st;
            in_facet = 0;
        } else if (word_is(s, "endsolid")) {
            break;
        }
    }
    if (r < 0)
        return VW_ERR_FORMAT;
    if (in_facet)
        return vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: the file ends inside a "
                       "facet (truncated)", b->name, in.line);
    return VW_OK;
}

/* ---- OBJ ---- */

static int parse_obj(mesh_build *b, const char *d, size_t n)
{
    text_in in = { b, d, n, 0, 0 };
    char buf[MESH_MAX_LINE + 2];
    float *vert = NULL;
    size_t nvert = 0, vcap = 0;
    int r, st = VW_OK;
    while (!st && (r = text_line(&in, buf, sizeof buf)) > 0) {
        char *s = skip_blank(buf);
        if (word_is(s, "v")) {
            double p[3];
            if (numbers(s + 1, p, 3, NULL)) {
                st = vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: v: expected three "
                             "finite coordinates within +-%g", b->name, in.line,
                             MESH_MAX_COORD);
                break;
            }
            if (nvert == vcap) {
                size_t nc = vcap ? 2 * vcap : 1024;
                if (nc > (size_t)3 * MESH_MAX_TRIS) {
                    st = vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: too many "
                                 "vertices", b->name, in.line);
                    break;
                }
                void *q = vw__realloc(b->ctx, vert, nc * 3 * sizeof *vert);
                if (!q) {
                    st = vw__err_prefix(b->ctx, "reading %s", b->name);
                    break;
                }
                vert = q;
                vcap = nc;
            }
            for (int c = 0; c < 3; c++)
                vert[3 * nvert + c] = (float)p[c];
            nvert++;
        } else if (word_is(s, "f")) {
            /* a polygon a b c ...: fanned from its first vertex */
            size_t idx[3];
            int k = 0;
            char *p = s + 1;
            for (;;) {
                p = skip_blank(p);
                if (!*p)
                    break;
                char *e;
                long v = strtol(p, &e, 10);
                if (e == p || (*e && *e != '/' && *e != ' ' && *e != '\t') ||
                    v == 0 || (v > 0 && (size_t)v > nvert) ||
                    (v < 0 && (size_t)(-(v + 1)) >= nvert)) {
                    size_t tl = strcspn(p, " \t");
                    st = vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: f: vertex "
                                 "index '%.*s' is not one of the %zu vertices so far",
                                 b->name, in.line, (int)(tl < 20 ? tl : 20), p, nvert);
                    break;
                }
                while (*e && *e != ' ' && *e != '\t')
                    e++; /* /vt/vn */
                p = e;
                size_t at = v > 0 ? (size_t)v - 1 : nvert - (size_t)(-v);
                if (k < 3) {
                    idx[k++] = at;
                } else {
                    idx[1] = idx[2];
                    idx[2] = at;
                }
                if (k == 3) {
                    float t[9];
                    for (int q = 0; q < 3; q++)
                        memcpy(t + 3 * q, vert + 3 * idx[q], 3 * sizeof(float));
                    if ((st = add_tri(b, t, in.line)))
                        break;
                }
            }
            if (!st && k < 3)
                st = vw__err(b->ctx, VW_ERR_FORMAT, "reading %s: line %zu: f: a face of %d "
                             "vertices (at least 3)", b->name, in.line, k);
        }
    }
    vw__free(b->ctx, vert);
    if (st)
        return st;
    return r < 0 ? VW_ERR_FORMAT : VW_OK;
}

/* Binary STL when the size matches its count, or when the file does not
 * start with "solid" (some binary files do: their 80-byte header is
 * free text); else ASCII STL if it starts with "solid", else OBJ. */
int vw_mesh_parse(vw_ctx *ctx, vw_mesh **out, const char *name, const void *data, size_t len)
{
    *out = NULL;
    if (!data && len)
        return vw__err(ctx, VW_ERR_ARG, "reading a mesh: no data");
    mesh_build b = { ctx, name ? name : "(memory)", NULL, 0 };
    b.m = vw__calloc(ctx, 1, sizeof *b.m);
    if (!b.m)
        return vw__err_prefix(ctx, "reading %s", b.name);
    b.m->ctx = ctx;
    const unsigned char *d = data ? data : (const unsigned char *)"";
    size_t p = 0;
    while (p < len && p < 80 && isspace(d[p]))
        p++;
    int solid = len - p >= 5 && memcmp(d + p, "solid", 5) == 0;
    int binary_size = len >= 84 && (len - 84) % 50 == 0 && vw__get32(d + 80, 0) == (len - 84) / 50;
    size_t nl = strlen(b.name);
    int stl_name = nl >= 4 && (strcmp(b.name + nl - 4, ".stl") == 0 ||
                               strcmp(b.name + nl - 4, ".STL") == 0);
    int st;
    if (binary_size || (!solid && (stl_name || memchr(d, 0, len < 84 ? len : 84)))) {
        if (len < 84) {
            st = vw__err(ctx, VW_ERR_FORMAT, "reading %s: binary STL: %zu bytes, less than its "
                         "84-byte header (truncated)", b.name, len);
            vw_mesh_free(b.m);
            return st;
        }
        st = parse_stl_binary(&b, d, len);
    } else if (solid)
        st = parse_stl_ascii(&b, (const char *)d, len);
    else
        st = parse_obj(&b, (const char *)d, len);
    if (!st && b.m->ntris == 0)
        st = vw__err(ctx, VW_ERR_FORMAT, "reading %s: no triangles", b.name);
    if (st) {
        vw_mesh_free(b.m);
        return st;
    }
    *out = b.m;
    return VW_OK;
}

int vw_mesh_read(vw_ctx *ctx, vw_mesh **out, const char *path)
{
    unsigned char *data;
    size_t len;
    *out = NULL;
    int st = vw__read_file(ctx, path, &data, &len, 0);
    if (st)
        return st;
    st = vw_mesh_parse(ctx, out, path, data, len);
    vw__free(ctx, data);
    return st;
}

void vw_mesh_free(vw_mesh *m)
{
    if (!m)
        return;
    vw__free(m->ctx, m->tris);
    vw__free(m->ctx, m);
}
