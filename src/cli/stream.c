/* stream.c - frames as a byte stream on stdout, for video encoders.
 *
 * Raw: the frames back to back, rows top to bottom, no header (ffmpeg
 * -f rawvideo -pixel_format gray|rgb24|rgba -video_size WxH); rgba
 * carries a transparent background's straight alpha (255 otherwise).
 *
 * YUV4MPEG2 (y4m): a one-line header, then per frame "FRAME\n" and the Y,
 * Cb, Cr planes.  Default chroma 4:2:0 with JPEG/MPEG-1 siting (C420jpeg:
 * a chroma sample is the center of its 2x2 block, so it is the average of
 * the block), which every encoder takes without conversion; 4:4:4 (C444)
 * keeps full chroma.  RGB -> Y'CbCr is ITU-R BT.601 in the limited (TV)
 * range, which is what y4m readers assume, with the usual 8-bit integer
 * coefficients:
 *     Y  = 16  + (( 66 R + 129 G +  25 B + 128) >> 8)
 *     Cb = 128 + ((-38 R -  74 G + 112 B + 128) >> 8)
 *     Cr = 128 + ((112 R -  94 G -  18 B + 128) >> 8)
 * (0.257, 0.504, 0.098 ... = 219/255 and 224/255 times the BT.601 luma
 * weights 0.299, 0.587, 0.114), so white is (235, 128, 128) and black
 * (16, 128, 128). */
#include "cli.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

static const char frame_tag[] = "FRAME\n";
#define FRAME_TAG_LEN (sizeof frame_tag - 1)

static size_t chroma_w(const cli_stream *s) { return s->chroma == 444 ? (size_t)s->width : (size_t)(s->width + 1) / 2; }
static size_t chroma_h(const cli_stream *s) { return s->chroma == 444 ? (size_t)s->height : (size_t)(s->height + 1) / 2; }

size_t cli_stream_frame_bytes(const cli_stream *s)
{
    size_t px = (size_t)s->width * (size_t)s->height;
    if (s->kind == CLI_STREAM_RAW)
        return px * (size_t)s->channels;
    return FRAME_TAG_LEN + px + 2 * chroma_w(s) * chroma_h(s);
}

int cli_stream_header(const cli_stream *s, FILE *fp)
{
    if (s->kind != CLI_STREAM_Y4M)
        return 0;
    const char *c = s->chroma == 444 ? "C444" : "C420jpeg XYSCSS=420JPEG";
    if (fprintf(fp, "YUV4MPEG2 W%d H%d F%d:%d Ip A1:1 %s\n", s->width, s->height, s->fps_num,
                s->fps_den, c) < 0)
        return -1;
    return 0;
}

/* Pixel (x, y) of an 8-bit gray or RGB image as R, G, B. */
static inline void get_rgb(const vw_image *img, int x, int y, int *r, int *g, int *b)
{
    const uint8_t *p = (const uint8_t *)img->data + (size_t)y * img->stride +
                       (size_t)x * (size_t)img->channels;
    if (img->channels >= 3) {
        *r = p[0];
        *g = p[1];
        *b = p[2];
    } else {
        *r = *g = *b = p[0];
    }
}

static inline uint8_t luma(int r, int g, int b) { return (uint8_t)(16 + ((66 * r + 129 * g + 25 * b + 128) >> 8)); }
/* +32768 keeps the sum non-negative, so >> is a floor on every compiler */
static inline uint8_t cb(int r, int g, int b) { return (uint8_t)(((-38 * r - 74 * g + 112 * b + 128 + 32768) >> 8)); }
static inline uint8_t cr(int r, int g, int b) { return (uint8_t)(((112 * r - 94 * g - 18 * b + 128 + 32768) >> 8)); }

static void convert_y4m(const cli_stream *s, const vw_image *img, uint8_t *rec)
{
    int w = s->width, h = s->height;
    memcpy(rec, frame_tag, FRAME_TAG_LEN);
    uint8_t *yp = rec + FRAME_TAG_LEN;
    size_t cw = chroma_w(s), ch = chroma_h(s);
    uint8_t *up = yp + (size_t)w * (size_t)h, *vp = up + cw * ch;
    int r, g, b;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            get_rgb(img, x, y, &r, &g, &b);
            yp[(size_t)y * (size_t)w + (size_t)x] = luma(r, g, b);
        }
    int step = s->chroma == 444 ? 1 : 2;
    for (size_t cy = 0; cy < ch; cy++)
        for (size_t cx = 0; cx < cw; cx++) {
            /* average the (up to) 2x2 block, rounding, then convert:
             * the conversion is affine, so this is the mean chroma */
            int sr = 0, sg = 0, sb = 0, n = 0;
            for (int dy = 0; dy < step; dy++)
                for (int dx = 0; dx < step; dx++) {
                    int x = (int)cx * step + dx, y = (int)cy * step + dy;
                    if (x >= w || y >= h)
                        continue;
                    get_rgb(img, x, y, &r, &g, &b);
                    sr += r;
                    sg += g;
                    sb += b;
                    n++;
                }
            r = (sr + n / 2) / n;
            g = (sg + n / 2) / n;
            b = (sb + n / 2) / n;
            up[cy * cw + cx] = cb(r, g, b);
            vp[cy * cw + cx] = cr(r, g, b);
        }
}

static void convert_raw(const cli_stream *s, const vw_image *img, uint8_t *rec)
{
    int oc = s->channels;
    for (int y = 0; y < s->height; y++) {
        const uint8_t *src = (const uint8_t *)img->data + (size_t)y * img->stride;
        uint8_t *dst = rec + (size_t)y * (size_t)s->width * (size_t)oc;
        if (oc == img->channels) {
            memcpy(dst, src, (size_t)s->width * (size_t)oc);
            continue;
        }
        for (int x = 0; x < s->width; x++, dst += oc) {
            int r, g, b;
            get_rgb(img, x, y, &r, &g, &b);
            if (oc == 1) {
                /* full-range BT.601 luma for a gray stream of RGB frames */
                dst[0] = (uint8_t)((77 * r + 150 * g + 29 * b + 128) >> 8);
                continue;
            }
            dst[0] = (uint8_t)r;
            dst[1] = (uint8_t)g;
            dst[2] = (uint8_t)b;
            /* rgba: a transparent background's alpha (the last channel of
             * gray+alpha or RGBA), else opaque */
            int ic = img->channels;
            if (oc == 4)
                dst[3] = ic == 2 || ic == 4 ? src[(size_t)x * (size_t)ic + (size_t)ic - 1] : 255;
        }
    }
}

void cli_stream_convert(const cli_stream *s, const vw_image *img, uint8_t *rec)
{
    if (s->kind == CLI_STREAM_Y4M)
        convert_y4m(s, img, rec);
    else
        convert_raw(s, img, rec);
}

int cli_parse_fps(const char *s, int *num, int *den)
{
    char buf[64];
    long n, d = 1;
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    char *slash = strchr(buf, '/');
    if (slash) {
        *slash = 0;
        if (cli_parse_int(slash + 1, 1, 1000000, &d))
            return -1;
    }
    if (cli_parse_int(buf, 1, 1000000, &n))
        return -1;
    *num = (int)n;
    *den = (int)d;
    return 0;
}
