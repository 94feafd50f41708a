/*
 * sw_oiio — the OpenImageIO calls shearbench needs, behind a C interface
 * (OpenImageIO is C++; everything C++ stays in sw_oiio.cc). Used by
 * sw_image.c; the dataset loader may use sw_oiio_read for image stacks.
 *
 * Pixel buffers are interleaved float, row 0 at the top. No alpha
 * (de)association happens here: callers pass and get the values as stored.
 */
#ifndef SW_OIIO_H
#define SW_OIIO_H

#ifdef __cplusplus
extern "C" {
#endif

/* Inside the extern "C" block: sw_util is C and its functions have C linkage. */
#include "sw_util.h"

/* Writes w x h pixels of `nch` interleaved float channels (3 = RGB,
 * 4 = RGBA with unassociated alpha), quantized to 8 bits per channel
 * (rounded, clamped to [0,1]), into the open descriptor `fd` from offset 0;
 * `name`'s extension picks the format and names the file in messages. Every
 * write(2) is checked (the format writers do not always look): a failed or
 * short write is an error carrying its errno (ENOSPC, EDQUOT, EIO, EFBIG).
 * fd is neither synced nor closed: the caller does both and checks them. */
int sw_oiio_write_u8_fd(int fd, const char *name, int w, int h, int nch, const float *pixels,
                        sw_error *err);

/* Reads the first subimage of `path` as float. *pixels is allocated with
 * sw_malloc (free with sw_free), *nch channels per pixel; *unassociated is
 * 1 when colour channels are not premultiplied by alpha (e.g. PNG). */
int sw_oiio_read(const char *path, int *w, int *h, int *nch, int *unassociated,
                 float **pixels, sw_error *err);

/* Resizes an interleaved 4-channel float image sw x sh into dst (dw x dh,
 * caller-allocated), with OpenImageIO's default filter for the direction
 * (lanczos3 down, blackman-harris up). */
int sw_oiio_resize_rgba(const float *src, int sw, int sh, float *dst, int dw, int dh,
                        sw_error *err);

#ifdef __cplusplus
}
#endif

#endif
