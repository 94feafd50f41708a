// sw_oiio — OpenImageIO behind the C interface of sw_oiio.h. Exceptions and
// OIIO error strings are turned into sw_error messages here; nothing throws
// across the C boundary.
#include "sw_oiio.h"

#include <cerrno>
#include <cstring>
#include <exception>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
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

// Writes go through our own IOProxy on the caller's descriptor: OIIO's
// file proxy (and libpng behind it) can report success for a file that a
// full disk cut short, so every write(2) is checked here and the first
// failure (ENOSPC, EDQUOT, EIO, EFBIG, a short write) is kept with its errno.
namespace {
class FdProxy final : public Filesystem::IOProxy {
public:
    FdProxy(int fd, const std::string &name) : IOProxy(name, Write), fd_(fd) {}
    const char *proxytype() const override { return "shearbench-fd"; }
    void close() override { m_mode = Closed; }     // the caller owns the descriptor
    bool seek(int64_t offset) override
    {
        if (offset < 0)
            return false;
        m_pos = offset;
        return true;
    }
    size_t read(void *, size_t) override { return 0; }
    size_t pread(void *, size_t, int64_t) override { return 0; }
    size_t write(const void *buf, size_t size) override
    {
        size_t w = pwrite(buf, size, m_pos);
        m_pos += (int64_t)w;
        return w;
    }
    size_t pwrite(const void *buf, size_t size, int64_t offset) override
    {
        const char *p = static_cast<const char *>(buf);
        size_t done = 0;
        while (done < size) {
            ssize_t w = ::pwrite(fd_, p + done, size - done, (off_t)offset + (off_t)done);
            if (w < 0 && errno == EINTR)
                continue;
            if (w <= 0) {
                if (!errno_)
                    errno_ = w < 0 ? errno : EIO;   // a write of 0 bytes: nothing to wait for
                break;
            }
            done += (size_t)w;
        }
        return done;
    }
    size_t size() const override
    {
        struct stat st;
        return fstat(fd_, &st) == 0 ? (size_t)st.st_size : 0;
    }
    int failed_errno() const { return errno_; }

private:
    int fd_;
    int errno_ = 0;
};
}  // namespace

extern "C" int sw_oiio_write_u8_fd(int fd, const char *name, int w, int h, int nch,
                                   const float *pixels, sw_error *err)
{
    try {
        auto out = ImageOutput::create(name);
        if (!out)
            return sw_error_set(err, "cannot write '%s': %s", name,
                                oiio_message(OIIO::geterror()).c_str());
        if (!out->supports("ioproxy"))
            return sw_error_set(err, "cannot write '%s': the %s writer of OpenImageIO cannot write "
                                     "through a checked stream", name, out->format_name());
        ImageSpec spec(w, h, nch, TypeDesc::UINT8);
        if (nch == 4) {
            spec.alpha_channel = 3;
            // The caller has already unassociated alpha in float; stop the
            // writer from doing it again (in 8 bits, which loses precision).
            spec.attribute("oiio:UnassociatedAlpha", 1);
        }
        FdProxy proxy(fd, name);
        Filesystem::IOProxy *pp = &proxy;
        spec.attribute("oiio:ioproxy", TypeDesc::PTR, &pp);
        bool ok = out->open(name, spec) && out->write_image(TypeDesc::FLOAT, pixels);
        std::string m = ok ? std::string() : oiio_message(out->geterror());
        // close() flushes the encoder's last bytes, so it runs even after a
        // failure (it is what writes most of a small PNG).
        bool closed = out->close();
        if (ok && !closed)
            m = oiio_message(out->geterror());
        if (proxy.failed_errno())
            return sw_error_set(err, "cannot write '%s': %s", name, strerror(proxy.failed_errno()));
        if (!ok || !closed)
            return sw_error_set(err, "cannot write '%s': %s", name, m.c_str());
        return 0;
    } catch (const std::exception &e) {
        return sw_error_set(err, "cannot write '%s': %s", name, e.what());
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
