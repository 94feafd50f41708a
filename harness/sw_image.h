/*
 * sw_image — float RGBA images: write/read (OpenEXR, PNG), compare, checksum,
 * contact sheets.
 *
 * Pixels: row 0 is the top row; 4 floats per pixel (R, G, B, A), alpha
 * premultiplied (associated), the way the compositor produces them and the
 * way OpenEXR stores them. Nominal range [0, 1]; values outside it are kept
 * in EXR and clamped only when quantized to 8 bits.
 *
 * Backends, picked by the file name's extension (case-insensitive):
 *   .exr  float32 RGBA through the OpenEXR C API (OpenEXRCore), ZIP
 *         compression (lossless: a written image reads back bit-exact).
 *   .png  8-bit through OpenImageIO (harness/sw_oiio.h). PNG stores
 *         unassociated alpha, so colour is divided by alpha in float before
 *         quantizing (and multiplied back on read); an image whose alpha is
 *         exactly 1 everywhere is written as RGB. Round trip error <= 1/255.
 *   read: .exr through OpenEXRCore, anything else through OpenImageIO
 *         (1 channel = grey, 2 = grey+alpha, 3 = RGB with alpha 1, 4+ = RGBA).
 *
 * Ownership: sw_image_alloc/sw_image_read fill an sw_image whose `rgba` the
 * caller releases with sw_image_free (safe on a zeroed or freed image).
 * Writes are atomic: a temporary file in the target directory, renamed on
 * success; on failure nothing is left behind. Every write(2), the fsync and
 * the close are checked, so a full disk, a quota, EIO or EFBIG is an error
 * that carries its errno (never a truncated file renamed into place).
 */
#ifndef SW_IMAGE_H
#define SW_IMAGE_H

#include <stdint.h>

#include "sw_util.h"

typedef struct sw_image {
    int    width, height;
    float *rgba;            /* width * height * 4 floats, row-major, top row first */
} sw_image;

#define SW_IMAGE_INIT { 0, 0, NULL }

/* Allocates a zeroed (transparent black) image. Sizes must be >= 1 and the
 * byte count must not overflow. */
int  sw_image_alloc(sw_image *img, int width, int height, sw_error *err);
void sw_image_free(sw_image *img);

/* Pixel (x, y) as a pointer to its 4 floats; no bounds check. */
static inline float *sw_image_px(const sw_image *img, int x, int y)
{
    return img->rgba + ((size_t)y * (size_t)img->width + (size_t)x) * 4;
}

/* Writes by extension (.exr or .png); any other extension is a usage error
 * (err->usage = 1). */
int sw_image_write(const char *path, const sw_image *img, sw_error *err);

/* Reads into a freshly allocated image (img's old contents are not freed). */
int sw_image_read(const char *path, sw_image *img, sw_error *err);

/* 0 when the file at `path` holds `img` as sw_image_write writes it: it
 * decodes, has img's size, and its pixels are img's (EXR: bit-identical;
 * PNG: every sample within one 8-bit step of img clamped to [0, 1]). -1
 * otherwise, with the reason (unreadable, truncated, other size or pixels).
 * For reusing a file written before instead of writing it again. */
int sw_image_file_matches(const char *path, const sw_image *img, sw_error *err);

/* Difference between two images of the same size, over R, G and B only:
 * alpha is not counted, because colour is premultiplied and so already
 * carries coverage (two images that look the same over black compare equal).
 *   rmse      root mean square difference over all 3*w*h samples
 *   psnr_db   20 log10(1 / rmse) (peak 1.0); +INFINITY when rmse == 0
 *   max_abs   largest absolute sample difference
 *   frac_over fraction of pixels whose largest channel difference exceeds
 *             visible_threshold (e.g. 1/255: "visibly different" pixels)
 * Size mismatch, or a NaN in either image, is an error (naming the pixel). */
typedef struct sw_image_diff {
    double rmse, psnr_db, max_abs;
    double frac_over;
} sw_image_diff;

int sw_image_compare(const sw_image *a, const sw_image *b, double visible_threshold,
                     sw_image_diff *out, sw_error *err);

/* FNV-1a (64-bit) over width, height and the float bit patterns: equal
 * checksums mean bit-identical images (determinism tests). */
uint64_t sw_image_checksum(const sw_image *img);

/* Tiles n images, left to right and top to bottom in `columns` columns
 * (fewer when n < columns), into one PNG. Each image is resized (OpenImageIO
 * ImageBufAlgo::resize) to thumb_width pixels wide, keeping its aspect ratio;
 * a cell is thumb_width wide and as tall as the tallest thumbnail, thumbnails
 * are centred in their cell over opaque black. So the sheet is
 * min(n, columns) * thumb_width wide and ceil(n / columns) * cell_height high.
 * NULL entries in imgs are left black. */
int sw_image_contact_sheet(const char *path, const sw_image *const *imgs, int n, int columns,
                           int thumb_width, sw_error *err);

#endif
