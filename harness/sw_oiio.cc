// sw_oiio — OpenImageIO behind the C interface of sw_oiio.h. Exceptions and
// OIIO error strings are turned into sw_error messages here; nothing throws
// across the C boundary.
#include "sw_oiio.h"

#include <cstring>
#include <exception>
#include <string>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

using namespace OIIO;

// OIIO keeps a per-thread global error string for failed create/open;
// strip the trailing newline it often carries.
static std::string oiio_message(const std::string &s)
{
    std::string m = s.empty() ? "unknown OpenImageIO error" : s;
    while (!m.empty() && (m.back() == '\n' || m.back() == ' '))
        m.pop_back();
    return m;
}

extern "C" int sw_oiio_write_u8(const char *path, int w, int h, int nch, const float *pixels,
                                sw_error *err)
{
    try {
        auto out = ImageOutput::create(path);
        if (!out)
            return sw_error_set(err, "cannot write '%s': %s", path,
                                oiio_message(OIIO::geterror()).c_str());
        ImageSpec spec(w, h, nch, TypeDesc::UINT8);
        if (nch == 4) {
            spec.alpha_channel = 3;
            // The caller has already unassociated alpha in float; stop the
            // writer from doing it again (in 8 bits, which loses precision).
            spec.attribute("oiio:UnassociatedAlpha", 1);
        }
        if (!out->open(path, spec))
            return sw_error_set(err, "cannot write '%s': %s", path,
                                oiio_message(out->geterror()).c_str());
        if (!out->write_image(TypeDesc::FLOAT, pixels)) {
            std::string m = oiio_message(out->geterror());
            out->close();
            return sw_error_set(err, "cannot write '%s': %s", path, m.c_str());
        }
        if (!out->close())
            return sw_error_set(err, "cannot write '%s': %s", path,
                                oiio_message(out->geterror()).c_str());
        return 0;
    } catch (const std::exception &e) {
        return sw_error_set(err, "cannot write '%s': %s", path, e.what());
    }
}

extern "C" int sw_oiio_read(const char *path, int *w, int *h, int *nch, int *unassociated,
                            float **pixels, sw_error *err)
{
    *pixels = nullptr;
    try {
        // Ask for the stored values: association is done by the caller in
        // float, where it is exact enough for comparisons.
        ImageSpec config;
        config.attribute("oiio:UnassociatedAlpha", 1);
        auto in = ImageInput::open(path, &config);
        if (!in)
            return sw_error_set(err, "cannot read '%s': %s", path,
                                oiio_message(OIIO::geterror()).c_str());
        const ImageSpec &spec = in->spec();
        if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1 || spec.depth > 1)
            return sw_error_set(err, "cannot read '%s': unsupported image shape %dx%dx%d, %d channels",
                                path, spec.width, spec.height, spec.depth, spec.nchannels);
        size_t n = (size_t)spec.width * (size_t)spec.height;
        float *buf = (float *)sw_malloc(n, (size_t)spec.nchannels * sizeof(float), err);
        if (!buf)
            return sw_error_prefix(err, "cannot read '%s'", path);
        if (!in->read_image(0, 0, 0, spec.nchannels, TypeDesc::FLOAT, buf)) {
            std::string m = oiio_message(in->geterror());
            sw_free(buf);
            return sw_error_set(err, "cannot read '%s': %s", path, m.c_str());
        }
        *w = spec.width;
        *h = spec.height;
        *nch = spec.nchannels;
        *unassociated = spec.alpha_channel >= 0 && spec.get_int_attribute("oiio:UnassociatedAlpha", 0);
        *pixels = buf;
        in->close();
        return 0;
    } catch (const std::exception &e) {
        sw_free(*pixels);
        *pixels = nullptr;
        return sw_error_set(err, "cannot read '%s': %s", path, e.what());
    }
}

extern "C" int sw_oiio_resize_rgba(const float *src, int sw, int sh, float *dst, int dw, int dh,
                                   sw_error *err)
{
    try {
        ImageSpec sspec(sw, sh, 4, TypeDesc::FLOAT);
        ImageSpec dspec(dw, dh, 4, TypeDesc::FLOAT);
        sspec.alpha_channel = dspec.alpha_channel = 3;
        // Wrap the caller's buffers: no copies, and dst is filled in place.
        ImageBuf in(sspec, const_cast<float *>(src));
        ImageBuf out(dspec, dst);
        if (!ImageBufAlgo::resize(out, in, "", 0.0f, ROI(), 1))
            return sw_error_set(err, "cannot resize %dx%d to %dx%d: %s", sw, sh, dw, dh,
                                oiio_message(out.geterror()).c_str());
        return 0;
    } catch (const std::exception &e) {
        return sw_error_set(err, "cannot resize %dx%d to %dx%d: %s", sw, sh, dw, dh, e.what());
    }
}
