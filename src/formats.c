/* formats.c - the registry of volume formats: one row per reader.
 * Detection (vw_format_detect, vw_volume_read), the --format names and
 * their error message, and the help texts all iterate this table. */
#include "read_internal.h"

#include <stdio.h>
#include <string.h>
#include <strings.h>

static int probe_nrrd(const unsigned char *p, size_t len)
{
    return len >= 4 && memcmp(p, "NRRD", 4) == 0;
}

static int probe_nifti(const unsigned char *p, size_t len)
{
    if (len < 348)
        return 0;
    uint32_t le = vw__get32(p, 0), be = vw__get32(p, 1);
    if (le == 540 || be == 540) /* NIfTI-2: magic right after sizeof_hdr */
        return memcmp(p + 4, "n+2", 4) == 0 || memcmp(p + 4, "ni2", 4) == 0;
    return (le == 348 || be == 348) &&
           (memcmp(p + 344, "n+1", 4) == 0 || memcmp(p + 344, "ni1", 4) == 0);
}

static int probe_mrc(const unsigned char *p, size_t len)
{
    return len >= 1024 && memcmp(p + 208, "MAP", 3) == 0;
}

static int probe_meta(const unsigned char *p, size_t len)
{
    static const char *const keys[] = { "ObjectType", "NDims", "DimSize", "ElementType",
                                  "Comment", "ObjectSubType", "TransformType" };
    for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
        size_t n = strlen(keys[k]);
        if (len > n && strncmp((const char *)p, keys[k], n) == 0 &&
            (p[n] == ' ' || p[n] == '=' || p[n] == '\t'))
            return 1;
    }
    return 0;
}

static int probe_den(const unsigned char *p, size_t len)
{
    if (len < 62)
        return 0;
    int big = p[0] == 0 && p[1] == 1;
    if (!big && !(p[0] == 1 && p[1] == 0))
        return 0;
    /* map_len[3] at byte 50, map_length at 58: a header that adds up */
    uint64_t prod = 1;
    for (int a = 0; a < 3; a++)
        prod *= vw__get16(p + 50 + 2 * a, big);
    return prod > 0 && prod == vw__get32(p + 58, big);
}

/* Table order is detection order: MRC before MetaImage (a MetaImage
 * header can hold "MAP" at byte 208, an MRC header cannot start with a
 * MetaImage key); TIFF and VDB by extension before the DICOM probe, and
 * that before the slice extensions (a DICOM file named .png is DICOM). */
static const vw__format formats[] = {
    { "nrrd", "", "NRRD", "NRRD (.nrrd .nhdr)", "nrrd nhdr", probe_nrrd, vw__read_nrrd,
      NULL, 0 },
    { "nifti", "nii", "NIfTI-1", "NIfTI-1 and NIfTI-2 (.nii .nii.gz)", "nii nii.gz", probe_nifti,
      vw__read_nifti, NULL, VW__FMT_GZIP },
    { "mrc", "ccp4 map", "MRC/CCP4", "MRC / CCP4 (.mrc .map .ccp4 .mrcs .rec)",
      "mrc map ccp4 mrcs rec", probe_mrc, vw__read_mrc, NULL, 0 },
    { "meta", "mhd mha metaimage", "MetaImage", "MetaImage (.mha .mhd)", "mha mhd",
      probe_meta, vw__read_meta, NULL, 0 },
    { "den", "", "VolPack .den", "VolPack (.den)", "den", probe_den, vw__read_den, NULL, 0 },
    { "raw", "", "raw", "headerless voxels, described by --raw", "", NULL, vw__read_raw, NULL, 0 },
    { "tiff", "tif multipage", "TIFF", "multi-page TIFF, a slice a page (.tif .tiff; OpenImageIO)", "tif tiff", NULL, NULL, vw_multipage_read, VW__FMT_OIIO },
    { "vdb", "openvdb", "OpenVDB", "OpenVDB grid (.vdb; OpenImageIO)", "vdb", NULL, NULL,
      vw__read_vdb, VW__FMT_OIIO },
    { "dicom", "dcm", "DICOM", "DICOM series: .dcm files, or a folder of them", "dcm",
      vw__dicom_probe, NULL, vw_dicom_read, VW__FMT_EXISTING },
    { "stack", "", "slice stack", "2-D slices: folder, glob, %03d pattern (.png; .jpg etc.: OpenImageIO)",
      "png jpg jpeg exr bmp pgm ppm pnm tga webp jp2", NULL, NULL, vw_stack_read,
      VW__FMT_SPEC },
};
#define NFORMATS (sizeof formats / sizeof formats[0])

const vw__format *vw__format_at(size_t i)
{
    return i < NFORMATS ? &formats[i] : NULL;
}

/* 1 if the space-separated word list holds w (any case). */
static int has_word(const char *list, const char *w)
{
    size_t n = strlen(w);
    for (const char *p = list; *p;) {
        size_t k = strcspn(p, " ");
        if (k == n && strncasecmp(p, w, n) == 0)
            return 1;
        p += k;
        p += strspn(p, " ");
    }
    return 0;
}

int vw__format_has_ext(const vw__format *f, const char *name)
{
    size_t len = strlen(name);
    for (const char *p = f->exts; *p;) {
        size_t k = strcspn(p, " ");
        if (len > k && name[len - k - 1] == '.' && strncasecmp(name + len - k, p, k) == 0)
            return 1;
        p += k;
        p += strspn(p, " ");
    }
    return 0;
}

const vw__format *vw__format_find(const char *name)
{
    for (size_t i = 0; i < NFORMATS; i++)
        if (strcasecmp(name, formats[i].name) == 0 || has_word(formats[i].aliases, name))
            return &formats[i];
    return NULL;
}

const char *vw_format_detect(const void *buf, size_t len, const char *name)
{
    const unsigned char *p = buf;
    for (size_t i = 0; i < NFORMATS; i++)
        if (formats[i].read_buf && formats[i].probe && formats[i].probe(p, len))
            return formats[i].name;
    for (size_t i = 0; name && i < NFORMATS; i++)
        if (formats[i].read_buf && vw__format_has_ext(&formats[i], name))
            return formats[i].name;
    if (vw__is_gzip(p, len))
        for (size_t i = 0; i < NFORMATS; i++)
            if (formats[i].flags & VW__FMT_GZIP)
                return formats[i].name;
    return NULL;
}

const char *vw_format_name(size_t i)
{
    return i < NFORMATS ? formats[i].name : NULL;
}

const char *vw_format_about(size_t i)
{
    return i < NFORMATS ? formats[i].about : NULL;
}

const char *vw_format_canonical(const char *name)
{
    const vw__format *f = name ? vw__format_find(name) : NULL;
    return f ? f->name : NULL;
}

size_t vw_format_list(char *buf, size_t size)
{
    size_t n = 0;
    if (size)
        buf[0] = 0;
    for (size_t i = 0; i < NFORMATS; i++) {
        const vw__format *f = &formats[i];
        int k = snprintf(n < size ? buf + n : NULL, n < size ? size - n : 0, "%s%s%s%s%s",
                         i ? ", " : "", f->name, f->aliases[0] ? " (" : "", f->aliases,
                         f->aliases[0] ? ")" : "");
        n += k > 0 ? (size_t)k : 0;
    }
    return n;
}

void vw__format_titles(char *buf, size_t size)
{
    size_t n = 0, k = 0, total = 0;
    for (size_t i = 0; i < NFORMATS; i++)
        total += formats[i].read_buf && formats[i].probe;
    if (size)
        buf[0] = 0;
    for (size_t i = 0; i < NFORMATS && n < size; i++)
        if (formats[i].read_buf && formats[i].probe) {
            k++;
            int w = snprintf(buf + n, size - n, "%s%s", k == 1 ? "" : k == total ? " or " : ", ",
                             formats[i].title);
            n += w > 0 ? (size_t)w : 0;
        }
}
