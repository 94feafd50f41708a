// OpenImageIO behind a C interface for 2D slice stacks (sw_dataset_int.h).
// Kept thin on purpose: image I/O only, no volume logic.
// sw_util.h and sw_volume.h are C headers without extern "C" guards.
extern "C" {
#include "sw_util.h"
#include "sw_volume.h"
}
#include "sw_dataset_int.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

using OIIO::ImageInput;
using OIIO::ImageOutput;
using OIIO::ImageSpec;
using OIIO::TypeDesc;

static int spec_bits(const ImageSpec &spec)
{
    TypeDesc f = spec.format;
    if (f == TypeDesc::UINT8 || f == TypeDesc::INT8)
        return 8;
    if (f == TypeDesc::UINT16 || f == TypeDesc::INT16)
        return 16;
    return 32;
}

extern "C" int sw_stack_oiio_info(const char *path, int *width, int *height, int *bits, sw_error *err)
{
    auto in = ImageInput::open(path);
    if (!in) {
        std::string e = OIIO::geterror();
        return sw_error_set(err, "cannot read image '%s': %s", path, e.c_str());
    }
    const ImageSpec &spec = in->spec();
    if (spec.depth > 1 || spec.width < 1 || spec.height < 1)
        return sw_error_set(err, "'%s': not a 2D image (%dx%dx%d)", path, spec.width, spec.height,
                            spec.depth);
    *width = spec.width;
    *height = spec.height;
    *bits = spec_bits(spec);
    return 0;
}

extern "C" int sw_stack_oiio_read(const char *path, int width, int height, int bits, void *dst,
                                 sw_error *err)
{
    auto in = ImageInput::open(path);
    if (!in) {
        std::string e = OIIO::geterror();
        return sw_error_set(err, "cannot read image '%s': %s", path, e.c_str());
    }
    const ImageSpec &spec = in->spec();
    if (spec.width != width || spec.height != height)
        return sw_error_set(err, "'%s': slice is %dx%d, the first slice is %dx%d", path, spec.width,
                            spec.height, width, height);
    int nc = spec.nchannels;
    size_t npix = (size_t)width * (size_t)height;
    // Read as float in [0,1] (OIIO normalizes integer formats), then
    // requantize: exact for 8/16-bit sources, and one code path for
    // luminance.
    std::vector<float> px;
    try {
        px.resize(npix * (size_t)nc);
    } catch (const std::bad_alloc &) {
        return sw_error_set(err, "'%s': out of memory", path);
    }
    if (!in->read_image(0, 0, 0, nc, TypeDesc::FLOAT, px.data())) {
        std::string e = in->geterror();
        return sw_error_set(err, "cannot read image '%s': %s", path, e.c_str());
    }
    double scale = bits == 8 ? 255.0 : bits == 16 ? 65535.0 : 1.0;
    for (size_t i = 0; i < npix; i++) {
        const float *p = &px[i * (size_t)nc];
        double v = nc >= 3 ? 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2] : p[0];
        if (bits == 8) {
            double q = std::lround(v * scale);
            static_cast<uint8_t *>(dst)[i] = (uint8_t)(q < 0 ? 0 : q > 255 ? 255 : q);
        } else if (bits == 16) {
            double q = std::lround(v * scale);
            static_cast<uint16_t *>(dst)[i] = (uint16_t)(q < 0 ? 0 : q > 65535 ? 65535 : q);
        } else {
            static_cast<float *>(dst)[i] = (float)v;
        }
    }
    return 0;
}

extern "C" int sw_stack_oiio_write(const char *path, int width, int height, int bits,
                                  const void *src, sw_error *err)
{
    if (bits != 8 && bits != 16)
        return sw_error_set(err, "'%s': only 8- and 16-bit slices can be written", path);
    auto out = ImageOutput::create(path);
    if (!out) {
        std::string e = OIIO::geterror();
        return sw_error_set(err, "cannot write image '%s': %s", path, e.c_str());
    }
    ImageSpec spec(width, height, 1, bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16);
    // TIFF stamps every file with a DateTime (the time of writing): it is
    // SOURCE_DATE_EPOCH when that is set, so the same pixels make the same
    // file (the fuzz seeds, tests/fuzz/corpus_gen.c). Formats that write
    // no date unless asked (PNG) are left without one.
    const char *epoch = getenv("SOURCE_DATE_EPOCH");
    char *end = nullptr;
    long long when = epoch ? strtoll(epoch, &end, 10) : 0;
    if (epoch && *epoch && end && !*end && !strcmp(out->format_name(), "tiff")) {
        time_t t = (time_t)when;
        struct tm tm;
        char date[32];
        if (gmtime_r(&t, &tm) && strftime(date, sizeof date, "%Y:%m:%d %H:%M:%S", &tm))
            spec.attribute("DateTime", date);
    }
    if (!out->open(path, spec)) {
        std::string e = out->geterror();
        return sw_error_set(err, "cannot write image '%s': %s", path, e.c_str());
    }
    bool ok = out->write_image(bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16, src);
    ok = out->close() && ok;
    if (!ok) {
        std::string e = out->geterror();
        return sw_error_set(err, "cannot write image '%s': %s", path, e.c_str());
    }
    return 0;
}
