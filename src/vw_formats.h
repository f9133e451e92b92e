/* vw_formats.h - the list of volume formats, for programs (the CLI's help
 * texts and --format check).  Meant for include/voxwarp.h; kept here until
 * it moves there. */
#ifndef VW_FORMATS_H
#define VW_FORMATS_H

#include <stddef.h>

/* The volume formats the readers know, i from 0: the i-th one's name (as
 * --format and vw_volume.format spell it) and a one-line description for
 * help texts; NULL for i past the last. */
const char *vw_format_name(size_t i);
const char *vw_format_about(size_t i);
/* The name of the format `name` names (a name or an alias, any case), or
 * NULL if no reader has it. */
const char *vw_format_canonical(const char *name);
/* Writes every accepted name, the aliases after each format's name
 * ("nrrd, nifti (nii), ..."), to buf (NUL-terminated, truncated to size);
 * returns the length of the whole list, like snprintf. */
size_t vw_format_list(char *buf, size_t size);

#endif
