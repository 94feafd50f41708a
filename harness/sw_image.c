/*
 * sw_image — see sw_image.h. EXR goes through OpenEXRCore with our own
 * stream callbacks, so that (a) the library's error messages land in the
 * caller's sw_error instead of on stderr, and (b) we write into a temporary
 * file we control and rename it only once exr_finish() has succeeded.
 */
#include "sw_image.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenEXR/openexr.h>

#include "sw_oiio.h"

int sw_image_alloc(sw_image *img, int width, int height, sw_error *err)
{
    img->width = img->height = 0;
    img->rgba = NULL;
    if (width < 1 || height < 1)
        return sw_error_set(err, "bad image size %dx%d", width, height);
    size_t bytes;
    if (sw_mul_overflow3((size_t)width, (size_t)height, 4 * sizeof(float), &bytes))
        return sw_error_set(err, "image size %dx%d overflows", width, height);
    img->rgba = sw_calloc((size_t)width * (size_t)height, 4 * sizeof(float), err);
    if (!img->rgba)
        return -1;
    img->width = width;
    img->height = height;
    return 0;
}

void sw_image_free(sw_image *img)
{
    if (!img)
        return;
    sw_free(img->rgba);
    img->rgba = NULL;
    img->width = img->height = 0;
}

static int check_image(const sw_image *img, const char *what, sw_error *err)
{
    if (!img || !img->rgba || img->width < 1 || img->height < 1)
        return sw_error_set(err, "%s: empty image", what);
    return 0;
}

typedef enum { FMT_UNKNOWN, FMT_EXR, FMT_PNG } image_format;

static image_format format_of(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return FMT_UNKNOWN;
    if (!strcasecmp(dot, ".exr"))
        return FMT_EXR;
    if (!strcasecmp(dot, ".png"))
        return FMT_PNG;
    return FMT_UNKNOWN;
}

/* Creates a unique temporary file next to `path` (same directory, so the
 * final rename is atomic), keeping `suffix` so OpenImageIO can pick the
 * format from the name. */
static int make_temp(const char *path, const char *suffix, char *tmp, size_t n, int *fd_out,
                     sw_error *err)
{
    int w = snprintf(tmp, n, "%s.tmp-XXXXXX%s", path, suffix);
    if (w < 0 || (size_t)w >= n)
        return sw_error_set(err, "cannot write '%s': path too long", path);
    int fd = mkostemps(tmp, (int)strlen(suffix), O_CLOEXEC);
    if (fd < 0)
        return sw_error_set(err, "cannot write '%s': %s", path, strerror(errno));
    /* mkstemp makes the file 0600; images are ordinary outputs. */
    mode_t mask = umask(0);
    umask(mask);
    if (fchmod(fd, 0666 & ~mask) != 0) {
        int e = errno;
        close(fd);
        unlink(tmp);
        return sw_error_set(err, "cannot write '%s': %s", path, strerror(e));
    }
    *fd_out = fd;
    return 0;
}

/* Makes the temporary file the real one: fsync and close are checked (a
 * full disk or a quota may only show there), the rename happens only when
 * both succeeded, and on any failure the temporary file is removed. */
static int commit_temp(int fd, const char *tmp, const char *path, sw_error *err)
{
    int e = 0;
    const char *step = "fsync";
    if (fsync(fd) != 0)
        e = errno;
    if (close(fd) != 0 && !e)
        e = errno, step = "close";
    if (!e && rename(tmp, path) != 0)
        e = errno, step = "rename";
    if (e) {
        unlink(tmp);
        return sw_error_set(err, "cannot write '%s': %s: %s", path, step, strerror(e));
    }
    return 0;
}

/* Gives up on a temporary file: closes and removes it. */
static void drop_temp(int fd, const char *tmp)
{
    close(fd);
    unlink(tmp);
}

/* ---- OpenEXR (OpenEXRCore) ---------------------------------------------- */

typedef struct exr_stream {
    int  fd;
    int  write_errno;       /* first failed write(2), 0 if none */
    char msg[512];          /* first message the library or a callback reported */
} exr_stream;

/* Reading: the library's messages go to the stream's msg. A read context
 * takes no lock, so asking it for the user data here is safe. */
static void exr_read_error_cb(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    void *ud = NULL;
    if (exr_get_user_data(ctxt, &ud) != EXR_ERR_SUCCESS || !ud)
        return;
    exr_stream *s = ud;
    if (!s->msg[0])
        snprintf(s->msg, sizeof s->msg, "%s", msg ? msg : exr_get_default_error_message(code));
}

/* Writing: OpenEXRCore calls this while it holds the write context's
 * (non-recursive) lock, e.g. from exr_write_header when our write callback
 * fails, so it must not call back into the context: exr_get_user_data would
 * wait on that lock forever. It only keeps the library from printing to
 * stderr; failed writes leave their errno in the stream themselves
 * (exr_write_cb), and other failures are told by their result code. */
static void exr_write_error_cb(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    (void)code;
    (void)msg;
}

static int64_t exr_write_cb(exr_const_context_t ctxt, void *ud, const void *buf, uint64_t sz,
                            uint64_t off, exr_stream_error_func_ptr_t error_cb)
{
    exr_stream *s = ud;
    const char *p = buf;
    uint64_t left = sz;
    while (left > 0) {
        ssize_t w = pwrite(s->fd, p, left, (off_t)off);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            int e = w < 0 ? errno : EIO;    /* a write of 0 bytes: nothing to wait for */
            if (!s->write_errno) {
                s->write_errno = e;
                snprintf(s->msg, sizeof s->msg, "%s", strerror(e));
            }
            error_cb(ctxt, EXR_ERR_WRITE_IO, "write failed: %s", strerror(e));
            return -1;
        }
        p += w;
        off += (uint64_t)w;
        left -= (uint64_t)w;
    }
    return (int64_t)sz;
}

static int64_t exr_read_cb(exr_const_context_t ctxt, void *ud, void *buf, uint64_t sz,
                           uint64_t off, exr_stream_error_func_ptr_t error_cb)
{
    exr_stream *s = ud;
    char *p = buf;
    uint64_t got = 0;
    while (got < sz) {
        ssize_t r = pread(s->fd, p + got, sz - got, (off_t)(off + got));
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            error_cb(ctxt, EXR_ERR_READ_IO, "read failed: %s", strerror(errno));
            return -1;
        }
        if (r == 0)
            break;
        got += (uint64_t)r;
    }
    return (int64_t)got;
}

static int64_t exr_size_cb(exr_const_context_t ctxt, void *ud)
{
    (void)ctxt;
    exr_stream *s = ud;
    struct stat st;
    return fstat(s->fd, &st) == 0 ? (int64_t)st.st_size : -1;
}

/* Turns a failed OpenEXRCore call into an sw_error, preferring the
 * library's detailed message over the generic text of the code. */
static int exr_fail(sw_error *err, const char *verb, const char *path, const char *step,
                    exr_result_t rv, const exr_stream *s)
{
    return sw_error_set(err, "cannot %s '%s': %s: %s", verb, path, step,
                        s->msg[0] ? s->msg : exr_get_default_error_message(rv));
}

static int channel_index(const char *name)
{
    static const char names[4][2] = { "R", "G", "B", "A" };
    for (int i = 0; i < 4; i++)
        if (!strcmp(name, names[i]))
            return i;
    return -1;
}

static int exr_write(const char *path, const sw_image *img, sw_error *err)
{
    char tmp[4096];
    exr_stream s = { .fd = -1 };
    if (make_temp(path, "", tmp, sizeof tmp, &s.fd, err))
        return -1;

    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exr_write_error_cb;
    init.write_fn = exr_write_cb;
    init.user_data = &s;
    exr_context_t ctx = NULL;
    exr_encode_pipeline_t enc;
    int have_enc = 0, part = 0, rc = -1;
    exr_result_t rv;
    const int w = img->width, h = img->height;

    if ((rv = exr_start_write(&ctx, tmp, EXR_WRITE_FILE_DIRECTLY, &init))) {
        exr_fail(err, "write", path, "start", rv, &s);
        goto out;
    }
    if ((rv = exr_add_part(ctx, "rgba", EXR_STORAGE_SCANLINE, &part)) ||
        (rv = exr_initialize_required_attr_simple(ctx, part, w, h, EXR_COMPRESSION_ZIP))) {
        exr_fail(err, "write", path, "header", rv, &s);
        goto out;
    }
    /* Colour is perceptually logarithmic, alpha linear (only matters to
     * lossy codecs, but it is what readers expect). */
    static const char *const chans[4] = { "R", "G", "B", "A" };
    for (int c = 0; c < 4; c++) {
        rv = exr_add_channel(ctx, part, chans[c], EXR_PIXEL_FLOAT,
                             c == 3 ? EXR_PERCEPTUALLY_LINEAR : EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
        if (rv) {
            exr_fail(err, "write", path, "channels", rv, &s);
            goto out;
        }
    }
    if ((rv = exr_write_header(ctx))) {
        exr_fail(err, "write", path, "header", rv, &s);
        goto out;
    }
    int32_t lines = 1;
    if ((rv = exr_get_scanlines_per_chunk(ctx, part, &lines)) || lines < 1) {
        exr_fail(err, "write", path, "chunk size", rv, &s);
        goto out;
    }
    for (int y = 0; y < h; y += lines) {
        exr_chunk_info_t ci;
        if ((rv = exr_write_scanline_chunk_info(ctx, part, y, &ci))) {
            exr_fail(err, "write", path, "chunk", rv, &s);
            goto out;
        }
        rv = have_enc ? exr_encoding_update(ctx, part, &ci, &enc)
                      : exr_encoding_initialize(ctx, part, &ci, &enc);
        if (rv) {
            exr_fail(err, "write", path, "encoder", rv, &s);
            goto out;
        }
        int first = !have_enc;
        have_enc = 1;
        /* The encoder reads our interleaved RGBA directly through strides. */
        for (int c = 0; c < enc.channel_count; c++) {
            exr_coding_channel_info_t *ch = &enc.channels[c];
            int idx = channel_index(ch->channel_name);
            ch->user_bytes_per_element = 4;
            ch->user_data_type = EXR_PIXEL_FLOAT;
            ch->user_pixel_stride = 4 * (int32_t)sizeof(float);
            ch->user_line_stride = w * 4 * (int32_t)sizeof(float);
            ch->encode_from_ptr = (const uint8_t *)(img->rgba + ((size_t)ci.start_y * (size_t)w) * 4 + idx);
        }
        if (first && (rv = exr_encoding_choose_default_routines(ctx, part, &enc))) {
            exr_fail(err, "write", path, "encoder", rv, &s);
            goto out;
        }
        if ((rv = exr_encoding_run(ctx, part, &enc))) {
            exr_fail(err, "write", path, "encoding scanlines", rv, &s);
            goto out;
        }
    }
    rc = 0;
out:
    if (have_enc)
        exr_encoding_destroy(ctx, &enc);
    if (ctx && (rv = exr_finish(&ctx)) && rc == 0)
        rc = exr_fail(err, "write", path, "finish", rv, &s);
    if (rc == 0 && s.write_errno)       /* a failed write the library did not pass on */
        rc = sw_error_set(err, "cannot write '%s': %s", path, strerror(s.write_errno));
    if (rc) {
        drop_temp(s.fd, tmp);
        return -1;
    }
    return commit_temp(s.fd, tmp, path, err);
}

static int read_with_oiio(const char *path, sw_image *img, sw_error *err);

static int exr_read(const char *path, sw_image *img, sw_error *err)
{
    exr_stream s = { .fd = open(path, O_RDONLY | O_CLOEXEC) };
    if (s.fd < 0)
        return sw_error_set(err, "cannot read '%s': %s", path, strerror(errno));
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exr_read_error_cb;
    init.read_fn = exr_read_cb;
    init.size_fn = exr_size_cb;
    init.user_data = &s;
    init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_context_t ctx = NULL;
    exr_decode_pipeline_t dec;
    int have_dec = 0, rc = -1;
    exr_result_t rv;
    exr_storage_t storage;
    exr_attr_box2i_t dw;

    img->rgba = NULL;
    if ((rv = exr_start_read(&ctx, path, &init))) {
        exr_fail(err, "read", path, "header", rv, &s);
        goto out;
    }
    if ((rv = exr_get_storage(ctx, 0, &storage))) {
        exr_fail(err, "read", path, "header", rv, &s);
        goto out;
    }
    if (storage != EXR_STORAGE_SCANLINE) {
        /* Tiled and deep files are not ours; OpenImageIO flattens them. */
        exr_finish(&ctx);
        close(s.fd);
        return read_with_oiio(path, img, err);
    }
    if ((rv = exr_get_data_window(ctx, 0, &dw))) {
        exr_fail(err, "read", path, "dataWindow", rv, &s);
        goto out;
    }
    int64_t w64 = (int64_t)dw.max.x - dw.min.x + 1, h64 = (int64_t)dw.max.y - dw.min.y + 1;
    if (w64 < 1 || h64 < 1 || w64 > 1 << 20 || h64 > 1 << 20) {
        sw_error_set(err, "cannot read '%s': bad dataWindow %lldx%lld", path, (long long)w64,
                     (long long)h64);
        goto out;
    }
    if (sw_image_alloc(img, (int)w64, (int)h64, err)) {
        sw_error_prefix(err, "cannot read '%s'", path);
        goto out;
    }
    const exr_attr_chlist_t *chl = NULL;
    if ((rv = exr_get_channels(ctx, 0, &chl))) {
        exr_fail(err, "read", path, "channels", rv, &s);
        goto out;
    }
    int has[4] = { 0, 0, 0, 0 }, grey = 0;
    for (int c = 0; c < chl->num_channels; c++) {
        const exr_attr_chlist_entry_t *e = &chl->entries[c];
        int idx = channel_index(e->name.str);
        if (!strcmp(e->name.str, "Y"))
            grey = 1;
        if ((idx >= 0 || grey) && (e->x_sampling != 1 || e->y_sampling != 1)) {
            sw_error_set(err, "cannot read '%s': channel '%s' is subsampled", path, e->name.str);
            goto out;
        }
        if (idx >= 0)
            has[idx] = 1;
    }
    if (!has[0] && !has[1] && !has[2] && !grey) {
        sw_error_set(err, "cannot read '%s': no R, G, B or Y channel", path);
        goto out;
    }
    /* Y-only images decode into R and are spread to G and B below. */
    int use_grey = grey && !has[0] && !has[1] && !has[2];

    int32_t lines = 1;
    if ((rv = exr_get_scanlines_per_chunk(ctx, 0, &lines)) || lines < 1) {
        exr_fail(err, "read", path, "chunk size", rv, &s);
        goto out;
    }
    const int w = img->width;
    for (int64_t y = dw.min.y; y <= dw.max.y; y += lines) {
        exr_chunk_info_t ci;
        if ((rv = exr_read_scanline_chunk_info(ctx, 0, (int)y, &ci))) {
            exr_fail(err, "read", path, "chunk table", rv, &s);
            goto out;
        }
        rv = have_dec ? exr_decoding_update(ctx, 0, &ci, &dec)
                      : exr_decoding_initialize(ctx, 0, &ci, &dec);
        if (rv) {
            exr_fail(err, "read", path, "decoder", rv, &s);
            goto out;
        }
        int first = !have_dec;
        have_dec = 1;
        size_t row0 = (size_t)(ci.start_y - dw.min.y) * (size_t)w;
        for (int c = 0; c < dec.channel_count; c++) {
            exr_coding_channel_info_t *ch = &dec.channels[c];
            int idx = channel_index(ch->channel_name);
            if (use_grey && !strcmp(ch->channel_name, "Y"))
                idx = 0;
            if (idx < 0) {
                ch->decode_to_ptr = NULL;
                continue;
            }
            ch->user_bytes_per_element = 4;
            ch->user_data_type = EXR_PIXEL_FLOAT;
            ch->user_pixel_stride = 4 * (int32_t)sizeof(float);
            ch->user_line_stride = w * 4 * (int32_t)sizeof(float);
            ch->decode_to_ptr = (uint8_t *)(img->rgba + row0 * 4 + idx);
        }
        if (first && (rv = exr_decoding_choose_default_routines(ctx, 0, &dec))) {
            exr_fail(err, "read", path, "decoder", rv, &s);
            goto out;
        }
        if ((rv = exr_decoding_run(ctx, 0, &dec))) {
            exr_fail(err, "read", path, "decoding scanlines", rv, &s);
            goto out;
        }
    }
    size_t npx = (size_t)img->width * (size_t)img->height;
    for (size_t i = 0; i < npx; i++) {
        float *p = img->rgba + i * 4;
        if (use_grey)
            p[1] = p[2] = p[0];
        if (!has[3])
            p[3] = 1.0f;
    }
    rc = 0;
out:
    if (have_dec)
        exr_decoding_destroy(ctx, &dec);
    if (ctx)
        exr_finish(&ctx);
    close(s.fd);
    if (rc)
        sw_image_free(img);
    return rc;
}

/* ---- PNG and other formats (OpenImageIO) -------------------------------- */

static int png_write(const char *path, const sw_image *img, sw_error *err)
{
    size_t npx = (size_t)img->width * (size_t)img->height;
    int opaque = 1;
    for (size_t i = 0; i < npx && opaque; i++)
        opaque = img->rgba[i * 4 + 3] == 1.0f;
    int nch = opaque ? 3 : 4;
    float *buf = sw_malloc(npx, (size_t)nch * sizeof(float), err);
    if (!buf)
        return sw_error_prefix(err, "cannot write '%s'", path);
    for (size_t i = 0; i < npx; i++) {
        const float *p = img->rgba + i * 4;
        float *q = buf + i * (size_t)nch;
        /* PNG alpha is unassociated: divide in float, where it is exact
         * enough, rather than after quantizing. */
        float inv = opaque ? 1.0f : (p[3] > 0.0f ? 1.0f / p[3] : 0.0f);
        for (int c = 0; c < 3; c++)
            q[c] = p[c] * inv;
        if (!opaque)
            q[3] = p[3];
    }
    char tmp[4096];
    int fd;
    if (make_temp(path, ".png", tmp, sizeof tmp, &fd, err)) {
        sw_free(buf);
        return -1;
    }
    /* OpenImageIO writes into the temporary file's descriptor through a
     * checked stream; the real name picks the format and names the file in
     * messages. */
    int rc = sw_oiio_write_u8_fd(fd, path, img->width, img->height, nch, buf, err);
    sw_free(buf);
    if (rc) {
        drop_temp(fd, tmp);
        return -1;
    }
    return commit_temp(fd, tmp, path, err);
}

static int read_with_oiio(const char *path, sw_image *img, sw_error *err)
{
    int w, h, nch, unassoc;
    float *buf;
    img->rgba = NULL;
    if (sw_oiio_read(path, &w, &h, &nch, &unassoc, &buf, err))
        return -1;
    if (sw_image_alloc(img, w, h, err)) {
        sw_free(buf);
        return sw_error_prefix(err, "cannot read '%s'", path);
    }
    size_t npx = (size_t)w * (size_t)h;
    for (size_t i = 0; i < npx; i++) {
        const float *p = buf + i * (size_t)nch;
        float *q = img->rgba + i * 4;
        float r, g, b, a;
        if (nch >= 3) {
            r = p[0], g = p[1], b = p[2];
            a = nch >= 4 ? p[3] : 1.0f;
        } else {
            r = g = b = p[0];
            a = nch == 2 ? p[1] : 1.0f;
        }
        float m = unassoc ? a : 1.0f;
        q[0] = r * m, q[1] = g * m, q[2] = b * m, q[3] = a;
    }
    sw_free(buf);
    return 0;
}

/* ---- public ------------------------------------------------------------- */

int sw_image_write(const char *path, const sw_image *img, sw_error *err)
{
    image_format f = format_of(path);
    if (f == FMT_UNKNOWN)
        return sw_error_usage(err, "cannot write '%s': unknown image extension (use .exr or .png)", path);
    if (check_image(img, path, err))
        return -1;
    return f == FMT_EXR ? exr_write(path, img, err) : png_write(path, img, err);
}

int sw_image_read(const char *path, sw_image *img, sw_error *err)
{
    img->width = img->height = 0;
    img->rgba = NULL;
    if (format_of(path) == FMT_EXR)
        return exr_read(path, img, err);
    return read_with_oiio(path, img, err);
}

int sw_image_file_matches(const char *path, const sw_image *img, sw_error *err)
{
    if (check_image(img, path, err))
        return -1;
    image_format f = format_of(path);
    if (f == FMT_UNKNOWN)
        return sw_error_usage(err, "'%s': unknown image extension (use .exr or .png)", path);
    sw_image got = SW_IMAGE_INIT;
    if (sw_image_read(path, &got, err))
        return -1;
    int rc = 0;
    if (got.width != img->width || got.height != img->height) {
        rc = sw_error_set(err, "'%s' is %dx%d, the image is %dx%d", path, got.width, got.height,
                          img->width, img->height);
    } else if (f == FMT_EXR) {
        if (sw_image_checksum(&got) != sw_image_checksum(img))
            rc = sw_error_set(err, "'%s' holds other pixels (checksum %016llx, the image's is %016llx)",
                              path, (unsigned long long)sw_image_checksum(&got),
                              (unsigned long long)sw_image_checksum(img));
    } else {
        /* 8 bits, unassociated: each sample read back (and re-associated)
         * is within about one step of the clamped original. */
        const double tol = 1.0 / 255 + 1e-5;
        size_t npx = (size_t)img->width * (size_t)img->height;
        for (size_t i = 0; i < npx && rc == 0; i++) {
            const float *p = img->rgba + i * 4, *q = got.rgba + i * 4;
            double a = SW_MIN(SW_MAX((double)p[3], 0.0), 1.0);
            for (int c = 0; c < 4 && rc == 0; c++) {
                double want = c == 3 ? a : SW_MIN(SW_MAX((double)p[c], 0.0), a);
                if (!(fabs((double)q[c] - want) <= tol))
                    rc = sw_error_set(err, "'%s' holds other pixels (pixel (%zu, %zu) channel %d: %g, "
                                           "the image has %g)", path, i % (size_t)img->width,
                                      i / (size_t)img->width, c, (double)q[c], want);
            }
        }
    }
    sw_image_free(&got);
    return rc;
}

int sw_image_compare(const sw_image *a, const sw_image *b, double visible_threshold,
                     sw_image_diff *out, sw_error *err)
{
    if (check_image(a, "compare", err) || check_image(b, "compare", err))
        return -1;
    if (a->width != b->width || a->height != b->height)
        return sw_error_set(err, "cannot compare images of different sizes: %dx%d and %dx%d",
                            a->width, a->height, b->width, b->height);
    double sum2 = 0.0, maxd = 0.0;
    size_t over = 0;
    for (int y = 0; y < a->height; y++)
        for (int x = 0; x < a->width; x++) {
            const float *p = sw_image_px(a, x, y), *q = sw_image_px(b, x, y);
            double pm = 0.0;
            for (int c = 0; c < 3; c++) {
                if (isnan(p[c]) || isnan(q[c]))
                    return sw_error_set(err, "cannot compare: NaN at pixel (%d, %d) of the %s image",
                                        x, y, isnan(p[c]) ? "first" : "second");
                double d = fabs((double)p[c] - (double)q[c]);
                sum2 += d * d;
                if (d > pm)
                    pm = d;
            }
            if (pm > maxd)
                maxd = pm;
            if (pm > visible_threshold)
                over++;
        }
    double npx = (double)a->width * (double)a->height;
    out->rmse = sqrt(sum2 / (3.0 * npx));
    out->psnr_db = out->rmse > 0.0 ? 20.0 * log10(1.0 / out->rmse) : INFINITY;
    out->max_abs = maxd;
    out->frac_over = (double)over / npx;
    return 0;
}

uint64_t sw_image_checksum(const sw_image *img)
{
    int32_t dims[2] = { img->width, img->height };
    uint64_t h = sw_fnv1a(SW_FNV_INIT, dims, sizeof dims);
    if (img->rgba)
        h = sw_fnv1a(h, img->rgba, (size_t)img->width * (size_t)img->height * 4 * sizeof(float));
    return h;
}

int sw_image_contact_sheet(const char *path, const sw_image *const *imgs, int n, int columns,
                           int thumb_width, sw_error *err)
{
    if (n < 1 || columns < 1 || thumb_width < 1)
        return sw_error_usage(err, "contact sheet '%s': need at least 1 image, column and pixel "
                                   "(got %d images, %d columns, width %d)", path, n, columns, thumb_width);
    if (format_of(path) == FMT_UNKNOWN)
        return sw_error_usage(err, "cannot write '%s': unknown image extension (use .png or .exr)", path);
    int cols = SW_MIN(n, columns), rows = (n + columns - 1) / columns;
    int cell_h = 1;
    for (int i = 0; i < n; i++) {
        if (!imgs[i])
            continue;
        if (check_image(imgs[i], "contact sheet", err))
            return -1;
        long th = lround((double)imgs[i]->height * thumb_width / imgs[i]->width);
        if (th > 1 << 16)
            return sw_error_set(err, "contact sheet '%s': image %d is too tall for width %d", path,
                                i, thumb_width);
        cell_h = SW_MAX(cell_h, (int)SW_MAX(th, 1L));
    }
    if ((long long)cols * thumb_width > 1 << 16 || (long long)rows * cell_h > 1 << 16)
        return sw_error_set(err, "contact sheet '%s': %dx%d cells of %dx%d is too large", path, cols,
                            rows, thumb_width, cell_h);
    sw_image sheet, thumb = SW_IMAGE_INIT;
    if (sw_image_alloc(&sheet, cols * thumb_width, rows * cell_h, err))
        return -1;
    int rc = -1;
    for (int i = 0; i < n; i++) {
        if (!imgs[i])
            continue;
        int th = (int)SW_MAX(lround((double)imgs[i]->height * thumb_width / imgs[i]->width), 1L);
        if (sw_image_alloc(&thumb, thumb_width, th, err) ||
            sw_oiio_resize_rgba(imgs[i]->rgba, imgs[i]->width, imgs[i]->height, thumb.rgba,
                                thumb_width, th, err)) {
            sw_error_prefix(err, "contact sheet '%s': image %d", path, i);
            goto out;
        }
        int x0 = (i % columns) * thumb_width, y0 = (i / columns) * cell_h + (cell_h - th) / 2;
        for (int y = 0; y < th; y++)
            for (int x = 0; x < thumb_width; x++) {
                const float *p = sw_image_px(&thumb, x, y);
                float *q = sw_image_px(&sheet, x0 + x, y0 + y);
                /* Premultiplied over black is the colour itself. */
                q[0] = p[0], q[1] = p[1], q[2] = p[2];
            }
        sw_image_free(&thumb);
    }
    size_t npx = (size_t)sheet.width * (size_t)sheet.height;
    for (size_t i = 0; i < npx; i++)
        sheet.rgba[i * 4 + 3] = 1.0f;
    rc = sw_image_write(path, &sheet, err);
out:
    sw_image_free(&thumb);
    sw_image_free(&sheet);
    return rc;
}
