/* phantom.c - voxwarp phantom: analytic test volumes as NRRD. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

typedef struct phantom_state {
    const char *output;
    long size;
    int gzip, json;
} phantom_state;

static const cli_opt phantom_opts[] = {
    { "size", "N", "N x N x N voxels, 2..1024 (default 64)" },
    { "output", "FILE.nrrd", "where to write (default KIND.nrrd; also -o; - for stdout)" },
    { "gzip", NULL, "compress the NRRD data" },
    { "json", NULL, "print what was written as one JSON object" },
    { NULL, NULL, NULL },
};

static int phantom_handle(void *state, const char *name, const char *value)
{
    phantom_state *s = state;
    if (strcmp(name, "size") == 0) {
        if (cli_parse_int(value, 2, 1024, &s->size))
            return cli_usage_error("phantom", "--size '%s': expected 2..1024", value);
    } else if (strcmp(name, "output") == 0) {
        s->output = value;
    } else if (strcmp(name, "gzip") == 0) {
        s->gzip = 1;
    } else if (strcmp(name, "json") == 0) {
        s->json = 1;
    }
    return 0;
}

static void help(const cli_group *groups)
{
    printf("usage: voxwarp phantom KIND [--size N] [-o OUT.nrrd] [--gzip] [--json]\n"
           "\n"
           "Writes an analytic f32 test volume sampled on [-1,1]^3 as NRRD.  KIND:\n"
           "  sphere  1 inside radius 0.6 (one-voxel linear edge)\n"
           "  shells  nested spheres r = 0.8, 0.55, 0.3 of values 1/3, 2/3, 1\n"
           "  slab    1 where |x| < 0.5\n"
           "  ramp    (x + 1) / 2, linear along x\n"
           "  ml      Marschner-Lobb (f_M = 6, alpha = 0.25), values 0..1\n");
    cli_print_groups(stdout, groups, 1);
    printf("\nExamples:\n"
           "  voxwarp phantom sphere --size 64 -o sphere.nrrd\n"
           "  voxwarp phantom ml --size 41 -o ml.nrrd && \\\n"
           "      voxwarp prep ml.nrrd --iso 0.5w:1:1 -o ml.vwc\n"
           "\nExit status: 0 ok, 1 runtime error, 2 usage error.\n");
}

int cmd_phantom(int argc, char **argv)
{
    phantom_state s = { NULL, 64, 0, 0 };
    cli_group g = { "Options", phantom_opts, phantom_handle, &s };
    char *pos[1];
    int npos, want_help;
    int rc = cli_parse("phantom", argc, argv, &g, 1, pos, 1, &npos, &want_help);
    if (rc)
        return rc;
    if (want_help) {
        help(&g);
        return CLI_OK;
    }
    if (npos != 1)
        return cli_usage_error("phantom", "expected a KIND: sphere, shells, slab, ramp, ml");
    int known = 0;
    for (int i = 0; vw_phantom_name(i); i++)
        known |= strcmp(pos[0], vw_phantom_name(i)) == 0;
    if (!known)
        return cli_usage_error("phantom", "unknown kind '%s' (valid: sphere, shells, slab, "
                               "ramp, ml)", pos[0]);
    if (s.json && s.output && strcmp(s.output, "-") == 0)
        return cli_usage_error("phantom", "--json cannot share stdout with the volume of -o -");
    char def[64];
    snprintf(def, sizeof def, "%s.nrrd", pos[0]);
    vw_ctx *ctx = cli_ctx_new("phantom");
    if (!ctx)
        return CLI_FAIL;
    vw_volume *v = NULL;
    rc = CLI_OK;
    const char *out = s.output ? s.output : def;
    if (vw_phantom(ctx, &v, pos[0], (size_t)s.size) || vw_volume_write_nrrd(ctx, v, out, s.gzip))
        rc = cli_lib_error("phantom", ctx);
    else if (s.json) {
        cli_json_begin("phantom");
        cli_json_str("kind", pos[0]);
        cli_json_str("output", out);
        cli_json_dims(v->dim);
        cli_json_str("type", vw_type_name(v->type));
        cli_json_bool("gzip", s.gzip);
        cli_json_end();
    }
    vw_volume_free(v);
    vw_ctx_free(ctx);
    return rc;
}
