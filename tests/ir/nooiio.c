/*
 * The OpenImageIO shims (harness/sw_oiio.cc, datasets/sw_stack_oiio.cc) for
 * the instruction-count build of harness/ir-compare.sh only: valgrind 3.19
 * stops at an instruction (rdtscp) that a library OpenImageIO loads runs at
 * start-up, so that build links these in their place and not OpenImageIO.
 * Every call fails with a reason; `compare volpack` without --save-images
 * never makes one.
 */
#include "sw_oiio.h"
#include "sw_dataset_int.h"

static int no_oiio(sw_error *err, const char *what)
{
    return sw_error_set(err, "%s: this build (harness/ir-compare.sh) has no OpenImageIO", what);
}

int sw_oiio_write_u8_fd(int fd, const char *name, int w, int h, int nch, const float *pixels, sw_error *err)
{
    (void)fd, (void)w, (void)h, (void)nch, (void)pixels;
    return no_oiio(err, name);
}

int sw_oiio_read(const char *path, int *w, int *h, int *nch, int *unassociated, float **pixels, sw_error *err)
{
    (void)w, (void)h, (void)nch, (void)unassociated, (void)pixels;
    return no_oiio(err, path);
}

int sw_oiio_resize_rgba(const float *src, int sw, int sh, float *dst, int dw, int dh, sw_error *err)
{
    (void)src, (void)sw, (void)sh, (void)dst, (void)dw, (void)dh;
    return no_oiio(err, "image resize");
}

int sw_stack_oiio_info(const char *path, int *width, int *height, int *bits, sw_error *err)
{
    (void)width, (void)height, (void)bits;
    return no_oiio(err, path);
}

int sw_stack_oiio_read(const char *path, int width, int height, int bits, void *dst, sw_error *err)
{
    (void)width, (void)height, (void)bits, (void)dst;
    return no_oiio(err, path);
}

int sw_stack_oiio_write(const char *path, int width, int height, int bits, const void *src, sw_error *err)
{
    (void)width, (void)height, (void)bits, (void)src;
    return no_oiio(err, path);
}
