/* orient.h - what the readers report about the patient frame (orient.c). */
#ifndef VW_ORIENT_H
#define VW_ORIENT_H

#include "vw_internal.h"

/* Records the frame a header gives: dir[a] = the direction index axis a
 * runs in, in LPS patient coordinates (any length).  Each axis gets the
 * letter of its nearest anatomical axis; vol->orient.oblique the largest
 * angle off it.  A zero, non-finite or degenerate set (two axes nearest the
 * same anatomical axis) leaves the orientation unknown and returns 0;
 * else 1. */
int vw__orient_set_dirs(vw_volume *vol, const double dir[3][3], const char *source);
/* The same from three letters (the NIfTI sense, "RAS"); letters that are
 * not one of L/R, P/A, S/I each leave it unknown.  Returns 1 if set. */
int vw__orient_set_letters(vw_volume *vol, const char *letters, const char *source);
/* After a reader: warns (naming `name`) about an oblique frame and, unless
 * opts->file_order, reorders the volume to LPS. */
int vw__orient_finish(vw_ctx *ctx, const char *name, vw_volume *vol, const vw_read_opts *opts);

#endif
