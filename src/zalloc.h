/* zalloc.h - zlib's allocation hooks through the context (gz.c), for the
 * readers' inflation and write_nrrd.c's deflation.  Library-private. */
#ifndef VW_ZALLOC_H
#define VW_ZALLOC_H

#include <zlib.h>

/* opaque = the vw_ctx: zlib's state counts against its memory limit. */
void *vw__zalloc(void *ctx, unsigned items, unsigned size);
void vw__zfree(void *ctx, void *p);

#endif
