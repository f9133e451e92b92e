/* fuzz_geom.c - libFuzzer harness for the geometry readers and their scan
 * conversion.
 *
 * Built by scripts/fuzz.sh with -DFUZZ_GEOM=1 (the PDB / mmCIF reader,
 * target "mol") or 2 (the STL / OBJ reader, target "mesh").  A file that
 * reads is scan-converted onto a small grid (most of a hostile file's
 * geometry then lies outside it: the clipping paths), the memory limit is
 * 256 MiB so an absurd atom or triangle count must fail cleanly. */
#include <stddef.h>
#include <stdint.h>

#include "voxwarp.h"

#ifndef FUZZ_GEOM
#error "define FUZZ_GEOM"
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    if (!ctx)
        return 0;
    vw_ctx_set_max_memory(ctx, (size_t)256 << 20);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    vw_grid g = { { 12, 10, 8 }, { -6, -5, -4 }, { 1, 1, 1.5 } };
    vw_geometry geo;
    if (FUZZ_GEOM == 1) {
        vw_molecule *m = NULL;
        if (vw_molecule_parse(ctx, &m, "fuzz.pdb", data, size) == VW_OK) {
            if (vw_scan_molecule(ctx, &geo, &g, m, NULL) == VW_OK)
                vw_geometry_free(ctx, &geo);
            vw_molecule_free(m);
        }
    } else {
        vw_mesh *m = NULL;
        if (vw_mesh_parse(ctx, &m, "fuzz.stl", data, size) == VW_OK) {
            const double rgb[3] = { 1, 0.5, 0 };
            if (vw_scan_mesh(ctx, &geo, &g, m, rgb) == VW_OK)
                vw_geometry_free(ctx, &geo);
            vw_mesh_free(m);
        }
    }
    vw_ctx_free(ctx);
    return 0;
}
