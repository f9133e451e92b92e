/* fuzz_colortable.c - libFuzzer harness for the color table readers (3D
 * Slicer .ctbl / .txt, ITK-SNAP label descriptions), target "ctbl" of
 * scripts/fuzz.sh.  A table that reads classifies a small label map
 * holding labels 0..63 and one beyond any table, and colors a classified
 * volume by it, so a table's every entry is looked up; the memory limit
 * is 256 MiB. */
#include <stddef.h>
#include <stdint.h>

#include "voxwarp.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    if (!ctx)
        return 0;
    vw_ctx_set_max_memory(ctx, (size_t)256 << 20);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    vw_color_table *t = NULL;
    if (vw_color_table_parse(ctx, &t, "fuzz.ctbl", data, size) == VW_OK) {
        const size_t dim[3] = { 8, 4, 3 };
        vw_volume *lab = NULL;
        if (vw_volume_new(ctx, &lab, dim, VW_U16) == VW_OK) {
            uint16_t *l = lab->data;
            for (size_t v = 0; v < 96; v++)
                l[v] = (uint16_t)(v < 95 ? v % 64 : 65535);
            vw_classified *cv = NULL;
            if (vw_classify_labels(ctx, &cv, lab, t, 1, NULL) == VW_OK) {
                vw_classified_tint(ctx, &cv, lab, t);
                vw_classified_free(cv);
            }
            vw_volume_free(lab);
        }
        vw_color_table_free(t);
    }
    vw_ctx_free(ctx);
    return 0;
}
