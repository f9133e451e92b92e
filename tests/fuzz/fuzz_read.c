/* fuzz_read.c - libFuzzer harness for one input format.
 *
 * Built once per format with -DFUZZ_FORMAT="nrrd" (etc.) by
 * scripts/fuzz.sh.  "cache" (.vwc), "png" (slices) and "dicom" are read
 * from a file, as their readers take a path; the others from memory.
 * Detached data files are refused (the harness has no folder), the memory
 * limit is 256 MiB so a forged header or a gzip bomb must fail cleanly
 * instead of exhausting the machine. */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "voxwarp.h"

#ifndef FUZZ_FORMAT
#error "define FUZZ_FORMAT"
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    if (!ctx)
        return 0;
    vw_ctx_set_max_memory(ctx, (size_t)256 << 20);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.allow_detached = 0;
    o.format = FUZZ_FORMAT;
    if (o.format[0] == 'r') { /* raw: fixed parameters */
        o.raw_dim[0] = 7;
        o.raw_dim[1] = 5;
        o.raw_dim[2] = 3;
        o.raw_type = VW_I16;
        o.raw_big_endian = 1;
        o.raw_offset = 4;
    }
    if (strcmp(FUZZ_FORMAT, "cache") == 0 || strcmp(FUZZ_FORMAT, "png") == 0 ||
        strcmp(FUZZ_FORMAT, "dicom") == 0) {
        static char path[64];
        if (!path[0])
            snprintf(path, sizeof path, "/tmp/vwfuzz-%d." FUZZ_FORMAT, (int)getpid());
        FILE *fp = fopen(path, "wb");
        if (fp) {
            fwrite(data, 1, size, fp);
            fclose(fp);
            if (FUZZ_FORMAT[0] == 'c') {
                vw_classified *cv = NULL;
                char params[256];
                vw_cache_read(ctx, &cv, path, params, sizeof params);
                vw_classified_free(cv);
            } else if (FUZZ_FORMAT[0] == 'd') {
                vw_volume *vol = NULL;
                if (vw_volume_read(ctx, &vol, path, &o) == VW_OK) {
                    vw_stats st;
                    vw_volume_stats(ctx, vol, &st);
                }
                vw_volume_free(vol);
            } else {
                vw_image *img = NULL;
                vw_png_read(ctx, &img, path);
                vw_image_free(img);
            }
            unlink(path);
        }
        vw_ctx_free(ctx);
        return 0;
    }
    vw_volume *vol = NULL;
    if (vw_volume_read_mem(ctx, &vol, data, size, "fuzz", &o) == VW_OK) {
        /* touch every voxel so a wrong size shows up under ASan */
        vw_stats st;
        vw_volume_stats(ctx, vol, &st);
    }
    vw_volume_free(vol);
    vw_ctx_free(ctx);
    return 0;
}
