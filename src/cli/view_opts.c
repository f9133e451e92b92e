/* view_opts.c - the camera and renderer options shared by render and
 * rotate: the view, and the kind and options of the vw_renderer they make. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

static const cli_opt camera_opts[] = {
    { "view", "SIDE", "look at the patient from anterior (the face, the default for "
                      "oriented files), posterior, left, right (superior up), superior or "
                      "inferior (anterior up); --azimuth and --elevation turn from there; "
                      "files without orientation are taken as L, P, S" },
    { "azimuth", "DEG", "turn the volume about its up axis; positive moves the viewer to "
                        "the right (0)" },
    { "elevation", "DEG", "raise the viewer above the horizon; 90 looks down the up axis (0)" },
    { "roll", "DEG", "turn the picture counterclockwise (0)" },
    { "up", "AXIS", "volume axis shown upright: +x -x +y -y +z -z (default +z, superior "
                    "for CT and MRI, which are read in LPS; -y for VolPack .den files)" },
    { "zoom", "Z", "magnification; 1 = the volume's bounding sphere fills the image (1)" },
    { "pan", "X,Y", "shift the picture by X pixels right and Y pixels up (0,0)" },
    { "size", "WxH", "image size in pixels, or N for NxN (256x256)" },
    { "perspective", "FOV", "perspective projection with a vertical field of view of FOV "
                            "degrees (0 < FOV < 180); the eye moves closer as --zoom grows "
                            "(0: orthographic, the default)" },
    { NULL, NULL, NULL },
};

static const cli_opt render_opts[] = {
    { "renderer", "NAME", "shearwarp (fast, the default) or raycast (the reference)" },
    { "background", "R,G,B|transparent", "background color, components 0..1 (0,0,0: black); "
                                         "transparent: frames with an alpha channel" },
    { "early-termination", "A", "stop a ray once its opacity reaches A (1: exact)" },
    { "min-opacity", "A", "treat voxels with opacity <= A as transparent (0: exact)" },
    { "step", "S", "raycast: sample spacing in voxels (smallest spacing) (1)" },
    { "rays-per-pixel", "N", "raycast: N x N rays per pixel, averaged (1)" },
    { "warp-filter", "NAME", "shearwarp: bilinear (the default) or bicubic (sharper when "
                             "--zoom magnifies the volume beyond one pixel per voxel)" },
    { "slice-supersample", "auto|auto:MAX|N",
      "shearwarp: intermediate-image pixels per voxel along each slice axis; auto (the "
      "default) = the axis's spacing over the smallest spacing, when >= 1.5 (e.g. 9 rows per "
      "slice for 0.57 mm pixels and 5 mm slices), else 1; auto:MAX = the same, at most MAX "
      "(faster); 1 = off; N = N x N, at most 16" },
    { "slices", "auto|off|N",
      "shearwarp: slices interpolated per voxel slice for oblique views; auto = 2 where "
      "a ray's samples lie more than 1.2 times the smallest voxel spacing apart (cubic "
      "voxels: views more than about 34 degrees off every axis), else none; off (the "
      "default); N = N for every view, 2..8" },
    { "threads", "N", "worker threads; 0 = all cores (0)" },
    { "clip", "NX,NY,NZ[:D][:camera][:cap]",
      "clip plane (repeatable, at most 8): removes what lies more than D (physical units, "
      "default 0) from the volume's center along the normal (NX,NY,NZ), keeping the side "
      "it points away from; the normal is in the volume's axes (the cut turns with it), "
      "or with :camera in the camera's (x right, y up, z toward the viewer: fixed in the "
      "picture); :cap shades the cut face as a surface of the plane's normal (--lighting "
      "camera only); not with --mode, and with --perspective raycast only" },
    { NULL, NULL, NULL },
};

/* The named views in the LPS frame the readers bring oriented volumes
 * into, each as an up axis and an azimuth (vw_view_matrix's base view
 * with up +z puts the viewer on -y, anterior, the patient's left on the
 * right): the four sides with superior up; superior and inferior with
 * anterior (-y) up, the viewer on +z (the patient's right on the right,
 * as seen from above) or -z (the left on the right, as a radiologist's
 * axial slice).  --azimuth is added to the view's angle, so it turns from
 * there about the same up axis, and --elevation raises the viewer toward
 * it. */
static const struct {
    const char *name;
    int up_axis, up_sign;
    double azimuth;
} named_views[] = {
    { "anterior", 2, 1, 0 },  { "posterior", 2, 1, 180 }, { "left", 2, 1, 90 },
    { "right", 2, 1, -90 },   { "superior", 1, -1, 90 },  { "inferior", 1, -1, -90 },
};
#define NVIEWS (int)(sizeof named_views / sizeof named_views[0])

static double view_azimuth(const cli_view *cv)
{
    return cv->named_view ? named_views[cv->named_view - 1].azimuth : 0;
}

static int parse_view(cli_view *cv, const char *value)
{
    for (int n = 0; n < NVIEWS; n++)
        if (strcmp(value, named_views[n].name) == 0) {
            /* an --azimuth given before stays relative to the new view */
            cv->view.azimuth += named_views[n].azimuth - view_azimuth(cv);
            cv->view.up_axis = named_views[n].up_axis;
            cv->view.up_sign = named_views[n].up_sign;
            cv->named_view = n + 1;
            return 0;
        }
    return cli_usage_error(cv->cmd, "--view '%s': expected anterior, posterior, left, right, "
                           "superior or inferior", value);
}

static int parse_up(const char *s, vw_view *v)
{
    if (strlen(s) != 2 || (s[0] != '+' && s[0] != '-') || s[1] < 'x' || s[1] > 'z')
        return -1;
    v->up_sign = s[0] == '+' ? 1 : -1;
    v->up_axis = s[1] - 'x';
    return 0;
}

static int camera_handle(void *state, const char *name, const char *value)
{
    cli_view *cv = state;
    vw_view *v = &cv->view;
    double d;
    if (strcmp(name, "view") == 0) {
        if (cv->up_given)
            return cli_usage_error(cv->cmd, "--view and --up cannot be combined: a view "
                                   "sets its own up axis");
        int st = parse_view(cv, value);
        if (st)
            return st;
        cv->up_given = 1;
    } else if (strcmp(name, "up") == 0) {
        if (cv->named_view)
            return cli_usage_error(cv->cmd, "--view and --up cannot be combined: a view "
                                   "sets its own up axis");
        if (parse_up(value, v))
            return cli_usage_error(cv->cmd, "--up '%s': expected one of +x -x +y -y +z -z",
                                   value);
        cv->up_given = 1;
    } else if (strcmp(name, "pan") == 0) {
        if (cli_parse_doubles(value, v->pan, 2) || fabs(v->pan[0]) > VW_PAN_MAX ||
            fabs(v->pan[1]) > VW_PAN_MAX)
            return cli_usage_error(cv->cmd, "--pan '%s': expected X,Y in pixels, each within "
                                   "+-%g, e.g. 10,-5", value, VW_PAN_MAX);
    } else if (strcmp(name, "size") == 0) {
        if (cli_parse_size(value, &v->width, &v->height))
            return cli_usage_error(cv->cmd, "--size '%s': expected WxH (1..32768), e.g. "
                                   "512x384", value);
    } else if (cli_parse_double(value, &d)) {
        return cli_usage_error(cv->cmd, "--%s '%s': expected a number", name, value);
    } else if (strcmp(name, "zoom") == 0) {
        if (!(d >= VW_ZOOM_MIN && d <= VW_ZOOM_MAX))
            return cli_usage_error(cv->cmd, "--zoom %s: must be in %g .. %g", value,
                                   VW_ZOOM_MIN, VW_ZOOM_MAX);
        v->zoom = d;
    } else if (strcmp(name, "perspective") == 0) {
        if (!(d >= 0 && d < 180))
            return cli_usage_error(cv->cmd, "--perspective %s: the field of view must be in "
                                   "0 .. 180 degrees (0 = orthographic, 180 excluded)", value);
        v->fov = d;
    } else if (strcmp(name, "azimuth") == 0) {
        v->azimuth = view_azimuth(cv) + d;
    } else if (strcmp(name, "elevation") == 0) {
        v->elevation = d;
    } else {
        v->roll = d;
    }
    return 0;
}

static int opacity_value(const char *cmd, const char *name, const char *value, double lo,
                         int lo_open, double hi, int hi_open, double *out)
{
    double d;
    if (cli_parse_double(value, &d) || (lo_open ? d <= lo : d < lo) ||
        (hi_open ? d >= hi : d > hi))
        return cli_usage_error(cmd, "--%s '%s': expected a number in %c%g, %g%c", name, value,
                               lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
    *out = d;
    return 0;
}

/* --clip NX,NY,NZ[:D][:camera][:cap]: a unit normal, offset D, frame, capping */
static int parse_clip(cli_view *cv, const char *value)
{
    vw_render_opts *o = &cv->ropts.render;
    if (o->nclip >= VW_CLIP_MAX)
        return cli_usage_error(cv->cmd, "--clip: at most %d planes", VW_CLIP_MAX);
    char buf[256], *parts[5];
    int np = 0;
    if (strlen(value) >= sizeof buf)
        goto bad;
    strcpy(buf, value);
    for (char *p = buf; np < 5;) {
        parts[np++] = p;
        p = strchr(p, ':');
        if (!p)
            break;
        *p++ = 0;
    }
    vw_clip_plane pl = { { 0, 0, 0 }, 0, VW_CLIP_VOLUME, 0 };
    if (np > 4 || cli_parse_doubles(parts[0], pl.normal, 3))
        goto bad;
    int at = 1;
    if (at < np && strcmp(parts[at], "camera") != 0 && strcmp(parts[at], "cap") != 0) {
        if (cli_parse_double(parts[at], &pl.offset) || !isfinite(pl.offset))
            goto bad;
        at++;
    }
    if (at < np && strcmp(parts[at], "camera") == 0) {
        pl.frame = VW_CLIP_CAMERA;
        at++;
    }
    if (at < np && strcmp(parts[at], "cap") == 0) {
        pl.cap = 1;
        at++;
    }
    if (at != np)
        goto bad;
    double len = sqrt(pl.normal[0] * pl.normal[0] + pl.normal[1] * pl.normal[1] +
                      pl.normal[2] * pl.normal[2]);
    if (!(len > 0) || !isfinite(len))
        goto bad;
    for (int a = 0; a < 3; a++)
        pl.normal[a] /= len;
    o->clip[o->nclip++] = pl;
    return 0;
bad:
    return cli_usage_error(cv->cmd, "--clip '%s': expected NX,NY,NZ[:D][:camera][:cap], a "
                           "normal not zero and a distance D, e.g. 1,0,0 or "
                           "0,0,1:-10:camera:cap", value);
}

static int render_handle(void *state, const char *name, const char *value)
{
    cli_view *cv = state;
    vw_render_opts *o = &cv->ropts.render;
    long n;
    if (strcmp(name, "renderer") == 0) {
        if (strcmp(value, "raycast") == 0)
            cv->renderer = VW_RENDERER_RAYCAST;
        else if (strcmp(value, "shearwarp") == 0 || strcmp(value, "shear-warp") == 0)
            cv->renderer = VW_RENDERER_SHEARWARP;
        else
            return cli_usage_error(cv->cmd, "--renderer '%s': expected shearwarp or raycast",
                                   value);
    } else if (strcmp(name, "background") == 0) {
        double b[3];
        o->alpha = strcmp(value, "transparent") == 0;
        if (o->alpha) {
            memset(o->background, 0, sizeof o->background);
            return 0;
        }
        if (cli_parse_doubles(value, b, 3) || b[0] < 0 || b[0] > 1 || b[1] < 0 || b[1] > 1 ||
            b[2] < 0 || b[2] > 1)
            return cli_usage_error(cv->cmd, "--background '%s': expected R,G,B each in 0..1, "
                                   "e.g. 1,1,1 for white, or transparent", value);
        memcpy(o->background, b, sizeof b);
    } else if (strcmp(name, "early-termination") == 0) {
        return opacity_value(cv->cmd, name, value, 0, 1, 1, 0, &o->early_termination);
    } else if (strcmp(name, "min-opacity") == 0) {
        return opacity_value(cv->cmd, name, value, 0, 0, 1, 1, &o->min_opacity);
    } else if (strcmp(name, "step") == 0) {
        return opacity_value(cv->cmd, name, value, 0.001, 0, 1000, 0, &o->step);
    } else if (strcmp(name, "warp-filter") == 0) {
        if (strcmp(value, "bilinear") == 0)
            cv->ropts.warp_filter = VW_WARP_BILINEAR;
        else if (strcmp(value, "bicubic") == 0)
            cv->ropts.warp_filter = VW_WARP_BICUBIC;
        else
            return cli_usage_error(cv->cmd, "--warp-filter '%s': expected bilinear or bicubic",
                                   value);
    } else if (strcmp(name, "slice-supersample") == 0) {
        if (strcmp(value, "auto") == 0)
            cv->ropts.supersample = 0;
        else if (strncmp(value, "auto:", 5) == 0 &&
                 !cli_parse_int(value + 5, 1, VW_SUPERSAMPLE_MAX, &n))
            cv->ropts.supersample = -(int)n;
        else if (cli_parse_int(value, 1, VW_SUPERSAMPLE_MAX, &n))
            return cli_usage_error(cv->cmd, "--slice-supersample '%s': expected auto, "
                                   "auto:MAX or N, with MAX and N in 1..%d",
                                   value, VW_SUPERSAMPLE_MAX);
        else
            cv->ropts.supersample = (int)n;
    } else if (strcmp(name, "slices") == 0) {
        if (strcmp(value, "auto") == 0)
            cv->ropts.slices = 0;
        else if (strcmp(value, "off") == 0)
            cv->ropts.slices = 1;
        else if (cli_parse_int(value, 2, VW_SLICES_MAX, &n))
            return cli_usage_error(cv->cmd, "--slices '%s': expected auto, off or N in 2..%d",
                                   value, VW_SLICES_MAX);
        else
            cv->ropts.slices = (int)n;
    } else if (strcmp(name, "clip") == 0) {
        return parse_clip(cv, value);
    } else if (strcmp(name, "rays-per-pixel") == 0) {
        if (cli_parse_int(value, 1, 16, &n))
            return cli_usage_error(cv->cmd, "--rays-per-pixel '%s': expected 1..16", value);
        o->rays_per_pixel = (int)n;
    } else {
        if (cli_parse_int(value, 0, 256, &n))
            return cli_usage_error(cv->cmd, "--threads '%s': expected 0..256", value);
        o->threads = (int)n;
    }
    return 0;
}

void cli_view_init(cli_view *v)
{
    memset(v, 0, sizeof *v);
    vw_view_init(&v->view);
    vw_renderer_opts_init(&v->ropts);
    v->renderer = VW_RENDERER_SHEARWARP;
    v->cmd = "";
}

int cli_view_groups(cli_view *v, cli_group *groups, int max)
{
    int n = 0;
    if (n < max)
        groups[n++] = (cli_group){ "Camera", camera_opts, camera_handle, v };
    if (n < max)
        groups[n++] = (cli_group){ "Rendering", render_opts, render_handle, v };
    return n;
}

/* Which volume axis stands upright by default.  The readers bring CT and
 * MRI files that give their patient frame (NIfTI, NRRD, MetaImage, DICOM)
 * into LPS, +z superior, whatever order the file stores the axes in, so
 * +z shows them upright and azimuth 0 is the anterior view (checked by
 * eye on lung1_image.nrrd, CT stored LPS, and ch2.nii.gz, MRI stored
 * RAS); files without a frame (density maps, phantoms) keep +z.  VolPack's
 * .den head (brainsmall.den) stores the head's long axis along -y
 * instead, so .den files default to -y.  The format is detected from the
 * file's first bytes and name, as the readers do; --up and --view always
 * win. */
void cli_view_default_up(cli_view *v, const char *path)
{
    if (v->up_given)
        return;
    unsigned char buf[1024];
    size_t n = 0;
    struct stat sb;
    /* not a FIFO's bytes: they would be gone for the reader */
    FILE *fp = stat(path, &sb) == 0 && S_ISREG(sb.st_mode) ? fopen(path, "rb") : NULL;
    if (fp) {
        n = fread(buf, 1, sizeof buf, fp);
        fclose(fp);
    }
    const char *fmt = vw_format_detect(buf, n, path);
    int den = fmt && strcmp(fmt, "den") == 0;
    v->view.up_axis = den ? 1 : 2;
    v->view.up_sign = den ? -1 : 1;
}
