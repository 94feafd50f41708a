/* Volume loaders: .den, NIfTI-1, MetaImage, NRRD; the shared raw-element
 * conversion; path dispatch. */
#include "sw_dataset.h"
#include "sw_dataset_int.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <zlib.h>

#include <nifti1_io.h>

static int host_big_endian(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one == 0;
}

size_t sw_raw_size(sw_raw_type t)
{
    switch (t) {
    case SW_RAW_U8: case SW_RAW_I8: return 1;
    case SW_RAW_U16: case SW_RAW_I16: return 2;
    case SW_RAW_U32: case SW_RAW_I32: case SW_RAW_F32: return 4;
    case SW_RAW_F64: return 8;
    }
    return 1;
}

/* ---------------------------------------------------- bounded reading
 *
 * Every loader reads its header first, with a cap, and then exactly the
 * bytes the header implies plus one (the +1 tells trailing data from a
 * file that ends where it should). So a file that is endless (/dev/zero),
 * or a small gzip file that inflates to gigabytes, costs at most what its
 * header claims, and the header is checked before any voxel is read.
 * zlib reads plain and gzip files alike; for a gzip stream the read goes
 * to the stream's end, so its CRC and length trailer are checked (zlib
 * reports a stream cut short as Z_BUF_ERROR, and gzread still returns the
 * bytes it had: gzerror and gzclose_r must be looked at). */

/* Text headers (.mhd, .nhdr) are read up to this many bytes. */
#define DS_HEADER_CAP ((size_t)1 << 20)
/* NRRD "line skip" skips at most this many bytes. */
#define DS_LINE_SKIP_CAP ((size_t)1 << 20)

typedef struct ds_in {
    gzFile      gz;
    const char *path;
    int         direct;     /* plain file (not gzip) */
    int         regular;    /* a regular file: its size is known */
    uint64_t    size;       /* bytes on disk (regular files) */
    uint64_t    pos;        /* bytes read (uncompressed) */
} ds_in;

static int in_open(ds_in *in, const char *path, sw_error *err)
{
    struct stat st;
    memset(in, 0, sizeof *in);
    in->path = path;
    if (stat(path, &st) != 0)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return sw_error_set(err, "cannot read '%s': is a directory", path);
    errno = 0;
    in->gz = gzopen(path, "rb");
    if (!in->gz)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno ? errno : ENOMEM));
    in->regular = S_ISREG(st.st_mode);
    in->size = (uint64_t)st.st_size;
    /* gzdirect looks at the first bytes: a plain file or a gzip stream */
    in->direct = gzdirect(in->gz);
    return 0;
}

/* The stream's error after a read, as a message; 0 when there is none. */
static int in_check(ds_in *in, sw_error *err)
{
    int e = Z_OK;
    const char *m = gzerror(in->gz, &e);
    if (e == Z_OK)
        return 0;
    if (e == Z_ERRNO)
        return sw_error_set(err, "cannot read '%s': %s", in->path, strerror(errno));
    if (e == Z_BUF_ERROR)
        return sw_error_set(err, "'%s': truncated gzip stream: it ends before its CRC and length "
                                 "trailer (%s)", in->path, m);
    return sw_error_set(err, "'%s': corrupt gzip stream: %s", in->path, m);
}

/* Reads up to n bytes (fewer only at the end of the data). */
static int in_read(ds_in *in, void *buf, size_t n, size_t *got, sw_error *err)
{
    unsigned char *b = buf;
    *got = 0;
    while (*got < n) {
        unsigned want = (unsigned)SW_MIN(n - *got, (size_t)1 << 30);
        int r = gzread(in->gz, b + *got, want);
        if (r < 0)
            return in_check(in, err) ? -1 : sw_error_set(err, "cannot read '%s'", in->path);
        *got += (size_t)r;
        in->pos += (uint64_t)r;
        if ((unsigned)r < want)
            break;
    }
    return in_check(in, err);
}

/* Closes; a gzip stream that ended in the middle is an error here too. */
static int in_close(ds_in *in, sw_error *err)
{
    if (!in->gz)
        return 0;
    int rc = gzclose_r(in->gz);
    in->gz = NULL;
    if (rc == Z_OK)
        return 0;
    if (rc == Z_BUF_ERROR)
        return sw_error_set(err, "'%s': truncated gzip stream: it ends before its CRC and length "
                                 "trailer", in->path);
    if (rc == Z_ERRNO)
        return sw_error_set(err, "cannot read '%s': %s", in->path, strerror(errno));
    return sw_error_set(err, "'%s': corrupt gzip stream (zlib error %d)", in->path, rc);
}

/* Skips n bytes; the file must hold them. */
static int in_skip(ds_in *in, uint64_t n, const char *field, sw_error *err)
{
    if (in->direct && in->regular) {
        if (in->pos + n > in->size)
            return sw_error_set(err, "'%s': truncated data: %s skips %llu bytes, the file has %llu "
                                     "after byte %llu", in->path, field, (unsigned long long)n,
                                (unsigned long long)(in->size - in->pos), (unsigned long long)in->pos);
        if (n > 0 && gzseek(in->gz, (z_off_t)(in->pos + n), SEEK_SET) < 0)
            return in_check(in, err) ? -1 : sw_error_set(err, "cannot seek in '%s'", in->path);
        in->pos += n;
        return 0;
    }
    unsigned char scratch[1 << 16];
    uint64_t left = n;
    while (left > 0) {
        size_t got, want = (size_t)SW_MIN(left, (uint64_t)sizeof scratch);
        if (in_read(in, scratch, want, &got, err) != 0)
            return -1;
        if (got < want)
            return sw_error_set(err, "'%s': truncated data: %s skips %llu bytes, the stream ends "
                                     "%llu bytes short", in->path, field, (unsigned long long)n,
                                (unsigned long long)(left - got));
        left -= got;
    }
    return 0;
}

/* Skips `lines` lines (NRRD "line skip"), at most DS_LINE_SKIP_CAP bytes. */
static int in_skip_lines(ds_in *in, long long lines, sw_error *err)
{
    size_t used = 0;
    for (long long l = 0; l < lines; l++) {
        for (;;) {
            int c = gzgetc(in->gz);
            if (c < 0) {
                if (in_check(in, err))
                    return -1;
                return sw_error_set(err, "'%s': NRRD line skip %lld runs past the end of the data",
                                    in->path, lines);
            }
            in->pos++;
            if (++used > DS_LINE_SKIP_CAP)
                return sw_error_set(err, "'%s': NRRD line skip %lld: more than %zu bytes without "
                                         "finding the lines", in->path, lines, DS_LINE_SKIP_CAP);
            if (c == '\n')
                break;
        }
    }
    return 0;
}

/* Reads exactly `need` bytes and checks that the data ends there: fewer is
 * a truncated file, more is trailing data (both refused; see sw_dataset.h).
 * For a plain regular file the size is checked before anything is
 * allocated; a stream of unknown length grows its buffer as bytes come,
 * never past need + 1. *out is malloc'd. `what` says whose bytes these are
 * ("header field DimSize = 4 4 4 of 'x.mhd'"). */
static int in_take(ds_in *in, size_t need, const char *what, unsigned char **out, sw_error *err)
{
    *out = NULL;
    if (need > SW_DS_MAX_DATA_BYTES)
        return sw_error_set(err, "'%s': %s: %zu bytes of voxels, more than the loader reads "
                                 "(at most %llu GiB)", in->path, what, need,
                            (unsigned long long)(SW_DS_MAX_DATA_BYTES >> 30));
    if (in->direct && in->regular) {
        uint64_t have = in->size - SW_MIN(in->pos, in->size);
        if (have < need)
            return sw_error_set(err, "'%s': truncated data: %s needs %zu bytes after byte %llu, the "
                                     "file has %llu bytes there", in->path, what, need,
                                (unsigned long long)in->pos, (unsigned long long)have);
        if (have > need)
            return sw_error_set(err, "'%s': trailing data: %s needs %zu bytes after byte %llu, the "
                                     "file has %llu bytes there (%llu more)", in->path, what, need,
                                (unsigned long long)in->pos, (unsigned long long)have,
                                (unsigned long long)(have - need));
    }
    size_t cap = SW_MIN(need + 1, (size_t)1 << 24), n = 0;
    unsigned char *b = malloc(cap);
    if (!b)
        return sw_error_set(err, "'%s': out of memory for %zu bytes", in->path, cap);
    for (;;) {
        size_t got;
        if (in_read(in, b + n, cap - n, &got, err) != 0) {
            free(b);
            return -1;
        }
        n += got;
        if (n < cap || cap == need + 1)
            break;
        size_t ncap = SW_MIN(need + 1, cap * 2);
        unsigned char *nb = realloc(b, ncap);
        if (!nb) {
            free(b);
            return sw_error_set(err, "'%s': out of memory for %zu bytes", in->path, ncap);
        }
        b = nb;
        cap = ncap;
    }
    if (n < need) {
        free(b);
        return sw_error_set(err, "'%s': truncated data: %s needs %zu bytes, the %s has %zu",
                            in->path, what, need, in->direct ? "file" : "gzip stream", n);
    }
    if (n > need) {
        free(b);
        return sw_error_set(err, "'%s': trailing data: %s needs %zu bytes, the %s has more",
                            in->path, what, need, in->direct ? "file" : "gzip stream");
    }
    *out = b;
    return 0;
}

/* The data of a raw volume: opens `path`, skips `skip` bytes (-1: the data
 * ends the file, which must then be plain and regular), then reads exactly
 * `need` bytes. `field` names the header field that set skip. */
static int read_raw(const char *path, uint64_t at, long long skip, const char *field, long long lines,
                    size_t need, const char *what, unsigned char **out, sw_error *err)
{
    ds_in in;
    *out = NULL;
    if (in_open(&in, path, err) != 0)
        return -1;
    int rc = -1;
    if (in_skip(&in, at, "the header", err) != 0 || in_skip_lines(&in, lines, err) != 0)
        goto done;
    if (skip < 0) {
        if (!in.direct || !in.regular) {
            sw_error_set(err, "'%s': %s = -1 (data at the end of the file) needs an uncompressed "
                              "regular file", path, field);
            goto done;
        }
        uint64_t have = in.size - SW_MIN(in.pos, in.size);
        if (have < need) {
            sw_error_set(err, "'%s': truncated data: %s needs %zu bytes, the file has %llu after "
                              "byte %llu", path, what, need, (unsigned long long)have,
                         (unsigned long long)in.pos);
            goto done;
        }
        skip = (long long)(have - need);
    }
    if (in_skip(&in, (uint64_t)skip, field, err) != 0 || in_take(&in, need, what, out, err) != 0)
        goto done;
    rc = 0;
done:
    if (in_close(&in, rc ? NULL : err) != 0 && rc == 0)
        rc = -1;
    if (rc) {
        free(*out);
        *out = NULL;
    }
    return rc;
}

/* A text header: at most DS_HEADER_CAP bytes, NUL-terminated; *complete
 * says whether that was the whole file. */
static int read_head(const char *path, unsigned char **buf, size_t *len, int *complete, sw_error *err)
{
    ds_in in;
    *buf = NULL;
    *len = 0;
    if (in_open(&in, path, err) != 0)
        return -1;
    unsigned char *b = malloc(DS_HEADER_CAP + 2);
    if (!b) {
        in_close(&in, NULL);
        return sw_error_set(err, "out of memory reading '%s'", path);
    }
    size_t got;
    if (in_read(&in, b, DS_HEADER_CAP + 1, &got, err) != 0) {
        free(b);
        in_close(&in, NULL);
        return -1;
    }
    *complete = got <= DS_HEADER_CAP;
    if (*complete && in_close(&in, err) != 0) {
        free(b);
        return -1;
    }
    if (!*complete) {
        in_close(&in, NULL);    /* the rest is the data's business, read later */
        got = DS_HEADER_CAP;
    }
    b[got] = '\0';
    *buf = b;
    *len = got;
    return 0;
}

static double raw_get(const unsigned char *p, sw_raw_type t, int swap)
{
    unsigned char b[8];
    size_t s = sw_raw_size(t);
    for (size_t k = 0; k < s; k++)
        b[k] = swap ? p[s - 1 - k] : p[k];
    switch (t) {
    case SW_RAW_U8: return b[0];
    case SW_RAW_I8: return (int8_t)b[0];
    case SW_RAW_U16: { uint16_t v; memcpy(&v, b, 2); return v; }
    case SW_RAW_I16: { int16_t v; memcpy(&v, b, 2); return v; }
    case SW_RAW_U32: { uint32_t v; memcpy(&v, b, 4); return v; }
    case SW_RAW_I32: { int32_t v; memcpy(&v, b, 4); return v; }
    case SW_RAW_F32: { float v; memcpy(&v, b, 4); return v; }
    case SW_RAW_F64: { double v; memcpy(&v, b, 8); return v; }
    }
    return 0;
}

int sw_volume_check_finite(const sw_volume *v, const char *what, sw_error *err)
{
    if (v->type != SW_VOX_F32)
        return 0;
    const float *f = v->data;
    size_t n = sw_volume_voxels(v), bad = 0, first = 0;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(f[i])) {
            if (!bad)
                first = i;
            bad++;
        }
    if (!bad)
        return 0;
    size_t nx = (size_t)v->dim[0], ny = (size_t)v->dim[1];
    return sw_error_set(err, "%s: %zu voxel%s NaN or Inf (first at x=%zu y=%zu z=%zu, value %g)",
                        what, bad, bad == 1 ? " is" : "s are", first % nx, first / nx % ny,
                        first / (nx * ny), (double)f[first]);
}

static void set_default_range(sw_volume *v)
{
    if (v->type == SW_VOX_U8) {
        v->range[0] = 0;
        v->range[1] = 255;
    } else {
        sw_volume_update_range(v);
    }
}

int sw_ds_raw_to_volume(const void *src, sw_raw_type t, int big_endian, const int dim[3],
                        const char *what, sw_volume *out, sw_error *err)
{
    const unsigned char *p = src;
    int swap = big_endian != host_big_endian() && sw_raw_size(t) > 1;
    size_t n, es = sw_raw_size(t);
    sw_voxel_type vt;
    memset(out, 0, sizeof *out);
    for (int a = 0; a < 3; a++)
        if (dim[a] < 1)
            return sw_error_set(err, "%s: dimension %c = %d: must be at least 1", what, "xyz"[a],
                                dim[a]);
    if (sw_mul_overflow3((size_t)dim[0], (size_t)dim[1], (size_t)dim[2], &n))
        return sw_error_set(err, "%s: dimensions %dx%dx%d overflow", what, dim[0], dim[1], dim[2]);
    switch (t) {
    case SW_RAW_U8: vt = SW_VOX_U8; break;
    case SW_RAW_U16: vt = SW_VOX_U16; break;
    case SW_RAW_I8:
    case SW_RAW_I16: {
        vt = t == SW_RAW_I8 ? SW_VOX_U8 : SW_VOX_U16;
        for (size_t i = 0; i < n; i++)
            if (raw_get(p + i * es, t, swap) < 0) {
                vt = SW_VOX_F32;
                break;
            }
        break;
    }
    default: vt = SW_VOX_F32; break;
    }
    if (sw_volume_alloc(out, dim, vt, err) != 0)
        return sw_error_prefix(err, "%s", what);
    if (sw_raw_size(t) == sw_voxel_size(vt) && !swap &&
        (t == SW_RAW_U8 || t == SW_RAW_U16 || t == SW_RAW_F32)) {
        memcpy(out->data, src, n * es);
    } else if (vt == SW_VOX_U8) {
        uint8_t *d = out->data;
        for (size_t i = 0; i < n; i++)
            d[i] = (uint8_t)raw_get(p + i * es, t, swap);
    } else if (vt == SW_VOX_U16) {
        uint16_t *d = out->data;
        for (size_t i = 0; i < n; i++)
            d[i] = (uint16_t)raw_get(p + i * es, t, swap);
    } else {
        float *d = out->data;
        for (size_t i = 0; i < n; i++)
            d[i] = (float)raw_get(p + i * es, t, swap);
    }
    if (sw_volume_check_finite(out, what, err) != 0) {
        sw_volume_free(out);
        return -1;
    }
    set_default_range(out);
    return 0;
}

void sw_ds_base_name(const char *path, char *out, size_t n)
{
    static const char *const exts[] = { ".den.gz", ".nii.gz", ".den", ".nii", ".mhd", ".mha",
                                        ".nhdr", ".nrrd" };
    size_t len = strlen(path);
    while (len > 1 && path[len - 1] == '/')
        len--;
    size_t start = len;
    while (start > 0 && path[start - 1] != '/')
        start--;
    size_t end = len;
    for (size_t i = 0; i < SW_ARRAY_LEN(exts); i++) {
        size_t el = strlen(exts[i]);
        if (end - start > el && !strncasecmp(path + end - el, exts[i], el)) {
            end -= el;
            break;
        }
    }
    snprintf(out, n, "%.*s", (int)(end - start), path + start);
}

/* Name, source, checksum of a volume loaded from `path`. `data` is the file
 * the voxels came from when a header named another one: the source then
 * shows where it resolved to (an absolute path or one that climbs with ../
 * is allowed, so the user sees what was read). */
static void finish_file_volume(sw_volume *v, const char *path, const char *data)
{
    sw_ds_base_name(path, v->name, sizeof v->name);
    if (data) {
        char real[PATH_MAX];
        const char *shown = realpath(data, real) ? real : data;
        snprintf(v->source, sizeof v->source, "%.480s (data: %.500s)", path, shown);
    } else {
        snprintf(v->source, sizeof v->source, "%s", path);
    }
    if (v->grad_scale == 0)
        v->grad_scale = 1;
    sw_volume_update_checksum(v);
}

/* ---------------------------------------------------------------- .den */

static int den_short(const unsigned char *h, size_t off, int big)
{
    uint16_t u = big ? (uint16_t)(h[off] << 8 | h[off + 1]) : (uint16_t)(h[off + 1] << 8 | h[off]);
    return (int16_t)u;
}

static int32_t den_int(const unsigned char *h, size_t off, int big)
{
    uint32_t u = big ? (uint32_t)h[off] << 24 | (uint32_t)h[off + 1] << 16 |
                           (uint32_t)h[off + 2] << 8 | h[off + 3]
                     : (uint32_t)h[off + 3] << 24 | (uint32_t)h[off + 2] << 16 |
                           (uint32_t)h[off + 1] << 8 | h[off];
    return (int32_t)u;
}

/* Header layout (VolPack examples/denfile.c): map_version (short), then
 * orig_min, orig_max, orig_len, extr_min, extr_max, extr_len, map_min,
 * map_max, map_len (3 shorts each), map_warps (short), map_length (int):
 * 2 + 9*6 + 2 + 4 = 62 bytes. The version is 1; read as 0x0100 it tells
 * that the file was written with the other byte order. */
#define DEN_HEADER 62
#define DEN_MAP_LEN 50
#define DEN_MAP_LENGTH 58

int sw_load_den(const char *path, sw_volume *out, sw_error *err)
{
    unsigned char h[DEN_HEADER], *data = NULL;
    size_t len;
    ds_in in;
    memset(out, 0, sizeof *out);
    if (in_open(&in, path, err) != 0)
        return -1;
    int rc = -1;
    if (in_read(&in, h, sizeof h, &len, err) != 0)
        goto done;
    if (len < DEN_HEADER) {
        sw_error_set(err, "'%s': truncated .den header: %zu bytes, a .den header has %d", path, len,
                     DEN_HEADER);
        goto done;
    }
    int big;
    if (h[0] == 1 && h[1] == 0)
        big = 0;
    else if (h[0] == 0 && h[1] == 1)
        big = 1;
    else {
        sw_error_set(err, "'%s': not a .den file: header field map_version is 0x%02x%02x, expected 1",
                     path, h[1], h[0]);
        goto done;
    }
    int dim[3];
    for (int a = 0; a < 3; a++) {
        dim[a] = den_short(h, DEN_MAP_LEN + 2 * (size_t)a, big);
        if (dim[a] < 1) {
            sw_error_set(err, "'%s': .den header field map_len[%d] = %d: must be at least 1", path,
                         a, dim[a]);
            goto done;
        }
    }
    int32_t map_length = den_int(h, DEN_MAP_LENGTH, big);
    long long prod = (long long)dim[0] * dim[1] * dim[2];
    if ((long long)map_length != prod) {
        sw_error_set(err,
                     "'%s': .den header field map_length = %ld does not match map_len %dx%dx%d = %lld",
                     path, (long)map_length, dim[0], dim[1], dim[2], prod);
        goto done;
    }
    /* exactly map_length voxels follow the header: fewer is a truncated
     * file, more a wrong header */
    char what[128];
    snprintf(what, sizeof what, "header map_length = %lld voxels (%dx%dx%d)", prod, dim[0], dim[1],
             dim[2]);
    if (in_take(&in, (size_t)prod, what, &data, err) != 0) {
        if (err && strstr(err->msg, "truncated data"))
            sw_error_prefix(err, "truncated .den file");
        else if (err && strstr(err->msg, "trailing data"))
            sw_error_prefix(err, "wrong .den header");
        goto done;
    }
    if (in_close(&in, err) != 0)
        goto done;
    if (sw_ds_raw_to_volume(data, SW_RAW_U8, 0, dim, path, out, err) != 0)
        goto done;
    finish_file_volume(out, path, NULL);
    rc = 0;
done:
    in_close(&in, NULL);
    free(data);
    return rc;
}

/* -------------------------------------------------------------- NIfTI-1 */

static int nifti_raw_type(int dt, sw_raw_type *t)
{
    switch (dt) {
    case DT_UINT8: *t = SW_RAW_U8; return 0;
    case DT_INT8: *t = SW_RAW_I8; return 0;
    case DT_INT16: *t = SW_RAW_I16; return 0;
    case DT_UINT16: *t = SW_RAW_U16; return 0;
    case DT_INT32: *t = SW_RAW_I32; return 0;
    case DT_UINT32: *t = SW_RAW_U32; return 0;
    case DT_FLOAT32: *t = SW_RAW_F32; return 0;
    case DT_FLOAT64: *t = SW_RAW_F64; return 0;
    }
    return -1;
}

/* nifticlib's own header checks print to stderr and say little; the header
 * is read and checked here first so that bad files get a precise message,
 * and nifticlib then only reads data from a header known to be sane. */
static int nifti_check_header(const char *path, int dim[3], sw_raw_type *rt, uint64_t *offset,
                              sw_error *err)
{
    struct nifti_1_header h;
    ds_in in;
    size_t got;
    if (in_open(&in, path, err) != 0)
        return -1;
    int rrc = in_read(&in, &h, sizeof h, &got, err);
    in_close(&in, NULL);        /* only the header was read: the data read checks the stream */
    if (rrc != 0)
        return -1;
    if (got != sizeof h)
        return sw_error_set(err, "'%s': truncated NIfTI header: %zu bytes, need %zu", path, got,
                            sizeof h);
    if (h.sizeof_hdr != 348) {
        int32_t s = h.sizeof_hdr;
        nifti_swap_4bytes(1, &s);
        if (s != 348)
            return sw_error_set(err, "'%s': not a NIfTI-1 file: header field sizeof_hdr = %d, "
                                     "expected 348", path, (int)h.sizeof_hdr);
        swap_nifti_header(&h, 1);
    }
    if (memcmp(h.magic, "n+1", 4) != 0 && memcmp(h.magic, "ni1", 4) != 0)
        return sw_error_set(err, "'%s': not a NIfTI-1 file: header field magic is not \"n+1\"", path);
    /* One file (n+1): the data follows the 348-byte header and the 4-byte
     * extension flag, so vox_offset >= 352 (nifticlib quietly reads from
     * 348 instead, shifting the volume). A pair (ni1): an offset into the
     * .img file, >= 0. Either way a whole number of bytes. */
    int one_file = !memcmp(h.magic, "n+1", 4);
    double vo = h.vox_offset, lo = one_file ? 352 : 0;
    if (!isfinite(vo) || vo < lo || vo != floor(vo) || vo > (double)INT_MAX)
        return sw_error_set(err, "'%s': NIfTI header field vox_offset = %g: %s", path, vo,
                            one_file ? "a single-file .nii needs a whole number >= 352 (the data "
                                       "follows the 348-byte header and 4 extension bytes)"
                                     : "needs a whole number >= 0");
    *offset = (uint64_t)vo;
    int nd = h.dim[0];
    if (nd < 1 || nd > 7)
        return sw_error_set(err, "'%s': impossible NIfTI dimensions: dim[0] = %d, must be 1..7",
                            path, nd);
    long long total = 1;
    for (int i = 1; i <= 7; i++) {
        int d = i <= nd ? h.dim[i] : 1;
        if (d < 1)
            return sw_error_set(err, "'%s': impossible NIfTI dimensions: dim[%d] = %d, must be at "
                                     "least 1", path, i, d);
        if (i <= 3) {
            dim[i - 1] = d;
        } else if (d != 1) {
            return sw_error_set(err, "'%s': NIfTI dim[%d] = %d: only one 3D volume is supported "
                                     "(dims beyond the third must be 1)", path, i, d);
        }
        total *= d;     /* shorts: at most 32767^3, no overflow in 64 bits */
    }
    if (nifti_raw_type(h.datatype, rt) != 0)
        return sw_error_set(err, "'%s': NIfTI datatype %d (%s) is not supported (uint8, int8, "
                                 "int16, uint16, int32, uint32, float32, float64 are)",
                            path, h.datatype, nifti_datatype_string(h.datatype));
    size_t bytes;
    if (__builtin_mul_overflow((size_t)total, sw_raw_size(*rt), &bytes) ||
        bytes > (size_t)PTRDIFF_MAX)
        return sw_error_set(err, "'%s': NIfTI dims %dx%dx%d of %s overflow the address space",
                            path, dim[0], dim[1], dim[2], nifti_datatype_string(h.datatype));
    return 0;
}

/* nifticlib parses the header (orientation, pixdim, scaling, byte order);
 * the voxels are read here, through zlib like the other loaders, because
 * nifticlib's own data reader silently turns NaN/Inf floats into 0,
 * zero-fills a truncated file and never looks at a gzip trailer, and all of
 * these must be errors. Bytes after the volume are refused, as in .den. */
int sw_load_nifti(const char *path, sw_volume *out, sw_error *err)
{
    int dim[3];
    sw_raw_type rt = SW_RAW_U8;
    uint64_t offset = 0;
    memset(out, 0, sizeof *out);
    if (nifti_check_header(path, dim, &rt, &offset, err) != 0)
        return -1;
    nifti_set_debug_level(0);
    nifti_image *nim = nifti_image_read(path, 0);
    if (!nim)
        return sw_error_set(err, "'%s': nifticlib cannot parse the NIfTI header", path);
    int rc = -1;
    unsigned char *buf = NULL;
    size_t nvox = (size_t)dim[0] * (size_t)dim[1] * (size_t)dim[2];
    size_t es = sw_raw_size(rt), bytes = nvox * es;
    if ((size_t)nim->nvox != nvox) {
        sw_error_set(err, "'%s': NIfTI has %zu voxels, dims say %dx%dx%d", path, (size_t)nim->nvox,
                     dim[0], dim[1], dim[2]);
        goto done;
    }
    const char *dfile = nim->iname ? nim->iname : path;
    char what[160];
    snprintf(what, sizeof what, "NIfTI dims %dx%dx%d of %s from vox_offset %llu", dim[0], dim[1],
             dim[2], nifti_datatype_string(nim->datatype), (unsigned long long)offset);
    if (read_raw(dfile, offset, 0, "vox_offset", 0, bytes, what, &buf, err) != 0) {
        sw_error_prefix(err, "'%s': cannot read NIfTI data", path);
        goto done;
    }
    if (nim->byteorder != nifti_short_order() && es > 1)
        nifti_swap_Nbytes(nvox, (int)es, buf);
    double slope = nim->scl_slope, inter = nim->scl_inter;
    int scaled = slope != 0 && isfinite(slope) && isfinite(inter) && !(slope == 1 && inter == 0);
    if (!scaled) {
        if (sw_ds_raw_to_volume(buf, rt, host_big_endian(), dim, path, out, err) != 0)
            goto done;
    } else {
        if (sw_volume_alloc(out, dim, SW_VOX_F32, err) != 0) {
            sw_error_prefix(err, "'%s'", path);
            goto done;
        }
        float *d = out->data;
        for (size_t i = 0; i < nvox; i++)
            d[i] = (float)(raw_get(buf + i * es, rt, 0) * slope + inter);
        if (sw_volume_check_finite(out, path, err) != 0) {
            sw_volume_free(out);
            goto done;
        }
        sw_volume_update_range(out);
    }
    const float *pd = &nim->pixdim[1];
    for (int a = 0; a < 3; a++)
        out->spacing[a] = isfinite(pd[a]) && fabsf(pd[a]) > 1e-6f ? fabs((double)pd[a]) : 1.0;
    finish_file_volume(out, path, strcmp(dfile, path) ? dfile : NULL);
    rc = 0;
done:
    free(buf);
    nifti_image_free(nim);
    return rc;
}

/* ---------------------------------------------------- text header helpers */

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
    return s;
}

/* Parses up to `max` integers; returns how many, -1 on a bad token. */
static int parse_ints(const char *s, long long *v, int max)
{
    int k = 0;
    while (*s) {
        while (isspace((unsigned char)*s))
            s++;
        if (!*s)
            break;
        char *end;
        errno = 0;
        long long x = strtoll(s, &end, 10);
        if (end == s || errno)
            return -1;
        if (k < max)
            v[k] = x;
        k++;
        s = end;
    }
    return k;
}

static int parse_doubles(const char *s, double *v, int max)
{
    int k = 0;
    while (*s) {
        while (isspace((unsigned char)*s))
            s++;
        if (!*s)
            break;
        char *end;
        double x = strtod(s, &end);
        if (end == s)
            return -1;
        if (k < max)
            v[k] = x;
        k++;
        s = end;
    }
    return k;
}

/* Dims from a text header: each 1..INT_MAX; their product times the
 * element size must fit in memory's address range. */
static int check_dims(const char *path, const char *field, const long long *d, int nd,
                      sw_raw_type t, int dim[3], sw_error *err)
{
    size_t n, bytes;
    for (int a = 0; a < 3; a++) {
        long long x = a < nd ? d[a] : 1;
        if (x < 1 || x > INT_MAX)
            return sw_error_set(err, "'%s': header field %s: dimension %d = %lld is impossible "
                                     "(must be 1..%d)", path, field, a, x, INT_MAX);
        dim[a] = (int)x;
    }
    if (sw_mul_overflow3((size_t)dim[0], (size_t)dim[1], (size_t)dim[2], &n) ||
        __builtin_mul_overflow(n, sw_raw_size(t), &bytes) || bytes > (size_t)PTRDIFF_MAX)
        return sw_error_set(err, "'%s': header field %s: %d x %d x %d voxels of %zu bytes "
                                 "overflow the address space", path, field, dim[0], dim[1], dim[2],
                            sw_raw_size(t));
    return 0;
}

/* Joins a data file name onto the header's directory. */
static int data_path(const char *header, const char *file, char *out, size_t n, sw_error *err)
{
    int w;
    const char *slash = strrchr(header, '/');
    if (file[0] == '/' || !slash)
        w = snprintf(out, n, "%s", file);
    else
        w = snprintf(out, n, "%.*s/%s", (int)(slash - header), header, file);
    if (w < 0 || (size_t)w >= n)
        return sw_error_set(err, "'%s': data file path too long", header);
    return 0;
}

/* Reads the raw data of a text-header volume and makes the volume: `at`
 * bytes into dfile (the header's own length for attached data), then
 * `lines` lines, then `skip` bytes (-1: the data ends the file), then
 * exactly the bytes `dim` x `t` need, and nothing after them: a data file
 * larger than the header says is refused like a shorter one. */
static int finish_raw(const char *path, const char *dfile, uint64_t at, long long lines,
                      long long skip, const char *skip_field, const char *dims_field,
                      sw_raw_type t, int big, const int dim[3], const double spacing[3],
                      sw_volume *out, sw_error *err)
{
    size_t n, need;
    unsigned char *data = NULL;
    if (sw_mul_overflow3((size_t)dim[0], (size_t)dim[1], (size_t)dim[2], &n) ||
        __builtin_mul_overflow(n, sw_raw_size(t), &need))
        return sw_error_set(err, "'%s': dims %dx%dx%d overflow", path, dim[0], dim[1], dim[2]);
    char what[300];
    snprintf(what, sizeof what, "header field %s = %dx%dx%d of %zu-byte elements in '%.200s'",
             dims_field, dim[0], dim[1], dim[2], sw_raw_size(t), path);
    if (read_raw(dfile, at, skip, skip_field, lines, need, what, &data, err) != 0)
        return -1;
    int rc = sw_ds_raw_to_volume(data, t, big, dim, dfile, out, err);
    free(data);
    if (rc != 0)
        return -1;
    for (int a = 0; a < 3; a++)
        out->spacing[a] = spacing[a];
    finish_file_volume(out, path, strcmp(dfile, path) ? dfile : NULL);
    return 0;
}

/* The next line of a text header, buf[*pos..len), into line (n bytes, a
 * trailing '\r' dropped). `complete`: buf is the whole file; else the
 * piece of a line at its end is not a line. 1: a line, 0: the end, -1: a
 * line too long for any field (refused, never cut: a cut value would be
 * another value). */
static int header_line(const char *path, const unsigned char *buf, size_t len, int complete,
                       size_t *pos, int lineno, char *line, size_t n, sw_error *err)
{
    if (*pos >= len)
        return 0;
    size_t e = *pos;
    while (e < len && buf[e] != '\n')
        e++;
    if (e == len && !complete && e - *pos < n)
        return 0;       /* a line the header cap cut: not a line */
    size_t ll = e - *pos;
    if (ll >= n)
        return sw_error_set(err, "'%s': header line %d is longer than %zu characters", path, lineno,
                            n - 1);
    memcpy(line, buf + *pos, ll);
    line[ll] = '\0';
    if (ll > 0 && line[ll - 1] == '\r')
        line[--ll] = '\0';
    *pos = e < len ? e + 1 : e;
    return 1;
}

/* ------------------------------------------------------------ MetaImage */

static int met_type(const char *s, sw_raw_type *t)
{
    static const struct { const char *name; sw_raw_type t; } map[] = {
        { "MET_UCHAR", SW_RAW_U8 }, { "MET_CHAR", SW_RAW_I8 }, { "MET_USHORT", SW_RAW_U16 },
        { "MET_SHORT", SW_RAW_I16 }, { "MET_UINT", SW_RAW_U32 }, { "MET_INT", SW_RAW_I32 },
        { "MET_FLOAT", SW_RAW_F32 }, { "MET_DOUBLE", SW_RAW_F64 },
    };
    for (size_t i = 0; i < SW_ARRAY_LEN(map); i++)
        if (!strcasecmp(s, map[i].name)) {
            *t = map[i].t;
            return 0;
        }
    return -1;
}

static int parse_bool(const char *s, int *v)
{
    if (!strcasecmp(s, "true") || !strcmp(s, "1")) { *v = 1; return 0; }
    if (!strcasecmp(s, "false") || !strcmp(s, "0")) { *v = 0; return 0; }
    return -1;
}

int sw_load_mhd(const char *path, sw_volume *out, sw_error *err)
{
    unsigned char *buf;
    size_t len;
    int complete;
    memset(out, 0, sizeof *out);
    if (read_head(path, &buf, &len, &complete, err) != 0)
        return -1;
    int rc = -1, ndims = 0, have_type = 0, have_dims = 0, msb = 0, nd = 0, lineno = 0;
    long long dims[3] = { 1, 1, 1 }, header_size = 0;
    double spacing[3] = { 1, 1, 1 };
    sw_raw_type t = SW_RAW_U8;
    char datafile[2048] = "";
    size_t pos = 0, local_at = 0;
    while (!datafile[0]) {
        char line[2048];
        int hl = header_line(path, buf, len, complete, &pos, ++lineno, line, sizeof line, err);
        if (hl < 0)
            goto done;
        if (hl == 0)
            break;
        char *eq = strchr(line, '=');
        char *key = trim(line);
        if (!*key)
            continue;
        if (!eq) {
            sw_error_set(err, "'%s': bad MetaImage line '%s' (expected 'Key = Value')", path, key);
            goto done;
        }
        *eq = '\0';
        key = trim(line);
        char *val = trim(eq + 1);
        if (!strcasecmp(key, "NDims")) {
            long long v;
            if (parse_ints(val, &v, 1) != 1 || v < 2 || v > 3) {
                sw_error_set(err, "'%s': header field NDims = '%s': must be 2 or 3", path, val);
                goto done;
            }
            ndims = (int)v;
        } else if (!strcasecmp(key, "DimSize")) {
            nd = parse_ints(val, dims, 3);
            if (nd < 2 || nd > 3) {
                sw_error_set(err, "'%s': header field DimSize = '%s': need 2 or 3 integers", path,
                             val);
                goto done;
            }
            have_dims = 1;
        } else if (!strcasecmp(key, "ElementType")) {
            if (met_type(val, &t) != 0) {
                sw_error_set(err, "'%s': header field ElementType = '%s' is not supported "
                                  "(MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, "
                                  "MET_INT, MET_FLOAT, MET_DOUBLE)", path, val);
                goto done;
            }
            have_type = 1;
        } else if (!strcasecmp(key, "ElementSpacing") || !strcasecmp(key, "ElementSize")) {
            double s[3] = { 1, 1, 1 };
            int k = parse_doubles(val, s, 3);
            if (k < 2 || k > 3) {
                sw_error_set(err, "'%s': header field %s = '%s': need 2 or 3 numbers", path, key, val);
                goto done;
            }
            for (int a = 0; a < k; a++) {
                if (!(s[a] > 0) || !isfinite(s[a])) {
                    sw_error_set(err, "'%s': header field %s: spacing %g must be > 0", path, key,
                                 s[a]);
                    goto done;
                }
                spacing[a] = s[a];
            }
        } else if (!strcasecmp(key, "BinaryDataByteOrderMSB") ||
                   !strcasecmp(key, "ElementByteOrderMSB")) {
            if (parse_bool(val, &msb) != 0) {
                sw_error_set(err, "'%s': header field %s = '%s': must be True or False", path, key,
                             val);
                goto done;
            }
        } else if (!strcasecmp(key, "HeaderSize")) {
            if (parse_ints(val, &header_size, 1) != 1 || header_size < -1) {
                sw_error_set(err, "'%s': header field HeaderSize = '%s': must be >= -1", path, val);
                goto done;
            }
        } else if (!strcasecmp(key, "CompressedData")) {
            int c = 0;
            if (parse_bool(val, &c) != 0 || c) {
                sw_error_set(err, "'%s': header field CompressedData = '%s': only uncompressed "
                                  "data is supported", path, val);
                goto done;
            }
        } else if (!strcasecmp(key, "ElementNumberOfChannels")) {
            long long c;
            if (parse_ints(val, &c, 1) != 1 || c != 1) {
                sw_error_set(err, "'%s': header field ElementNumberOfChannels = '%s': only 1 "
                                  "channel is supported", path, val);
                goto done;
            }
        } else if (!strcasecmp(key, "ElementDataFile")) {
            if (!*val || !strcasecmp(val, "LIST") || strchr(val, '%')) {
                sw_error_set(err, "'%s': header field ElementDataFile = '%s': need LOCAL or one "
                                  "file name", path, val);
                goto done;
            }
            if (strlen(val) >= sizeof datafile) {
                sw_error_set(err, "'%s': header field ElementDataFile: a name of %zu characters "
                                  "(at most %zu)", path, strlen(val), sizeof datafile - 1);
                goto done;
            }
            snprintf(datafile, sizeof datafile, "%s", val);
            local_at = pos;
        }
    }
    if (!datafile[0] && !complete) {
        sw_error_set(err, "'%s': no ElementDataFile in the first %zu bytes of the MetaImage header",
                     path, DS_HEADER_CAP);
        goto done;
    }
    if (!have_dims || !have_type || !datafile[0]) {
        sw_error_set(err, "'%s': MetaImage header lacks %s", path,
                     !have_dims ? "DimSize" : !have_type ? "ElementType" : "ElementDataFile");
        goto done;
    }
    if (ndims && ndims != nd) {
        sw_error_set(err, "'%s': header field DimSize has %d values but NDims = %d", path, nd, ndims);
        goto done;
    }
    int dim[3];
    if (check_dims(path, "DimSize", dims, nd, t, dim, err) != 0)
        goto done;
    if (!strcasecmp(datafile, "LOCAL")) {
        if (finish_raw(path, path, local_at, 0, header_size, "HeaderSize", "DimSize", t, msb, dim,
                       spacing, out, err) != 0)
            goto done;
    } else {
        char dp[4096];
        if (data_path(path, datafile, dp, sizeof dp, err) != 0 ||
            finish_raw(path, dp, 0, 0, header_size, "HeaderSize", "DimSize", t, msb, dim, spacing,
                       out, err) != 0)
            goto done;
    }
    rc = 0;
done:
    free(buf);
    return rc;
}

/* ----------------------------------------------------------------- NRRD */

static int nrrd_type(const char *s, sw_raw_type *t)
{
    static const struct { const char *name; sw_raw_type t; } map[] = {
        { "uchar", SW_RAW_U8 }, { "unsigned char", SW_RAW_U8 }, { "uint8", SW_RAW_U8 },
        { "uint8_t", SW_RAW_U8 }, { "signed char", SW_RAW_I8 }, { "int8", SW_RAW_I8 },
        { "int8_t", SW_RAW_I8 }, { "ushort", SW_RAW_U16 }, { "unsigned short", SW_RAW_U16 },
        { "unsigned short int", SW_RAW_U16 }, { "uint16", SW_RAW_U16 },
        { "uint16_t", SW_RAW_U16 }, { "short", SW_RAW_I16 }, { "short int", SW_RAW_I16 },
        { "signed short", SW_RAW_I16 }, { "signed short int", SW_RAW_I16 },
        { "int16", SW_RAW_I16 }, { "int16_t", SW_RAW_I16 }, { "uint", SW_RAW_U32 },
        { "unsigned int", SW_RAW_U32 }, { "uint32", SW_RAW_U32 }, { "uint32_t", SW_RAW_U32 },
        { "int", SW_RAW_I32 }, { "signed int", SW_RAW_I32 }, { "int32", SW_RAW_I32 },
        { "int32_t", SW_RAW_I32 }, { "float", SW_RAW_F32 }, { "double", SW_RAW_F64 },
    };
    for (size_t i = 0; i < SW_ARRAY_LEN(map); i++)
        if (!strcasecmp(s, map[i].name)) {
            *t = map[i].t;
            return 0;
        }
    return -1;
}

/* "(1,0,0) (0,2,0) none" -> the length of each vector. */
static int parse_space_directions(const char *s, double *sp, int max)
{
    int k = 0;
    while (*s) {
        while (isspace((unsigned char)*s))
            s++;
        if (!*s)
            break;
        if (!strncmp(s, "none", 4)) {
            s += 4;
            continue;
        }
        if (*s != '(')
            return -1;
        s++;
        double sum = 0;
        for (;;) {
            char *end;
            double x = strtod(s, &end);
            if (end == s)
                return -1;
            sum += x * x;
            s = end;
            while (isspace((unsigned char)*s))
                s++;
            if (*s == ',') { s++; continue; }
            if (*s == ')') { s++; break; }
            return -1;
        }
        if (k < max)
            sp[k] = sqrt(sum);
        k++;
    }
    return k;
}

int sw_load_nrrd(const char *path, sw_volume *out, sw_error *err)
{
    unsigned char *buf;
    size_t len;
    int complete;
    memset(out, 0, sizeof *out);
    if (read_head(path, &buf, &len, &complete, err) != 0)
        return -1;
    int rc = -1, dimension = 0, nd = 0, have_type = 0, big = 0, gz = 0, lineno = 1, ended = 0;
    long long sizes[3] = { 1, 1, 1 }, byte_skip = 0, line_skip = 0;
    double spacing[3] = { 1, 1, 1 };
    sw_raw_type t = SW_RAW_U8;
    char datafile[2048] = "";
    size_t pos = 0;
    if (len < 8 || memcmp(buf, "NRRD000", 7) != 0) {
        sw_error_set(err, "'%s': not a NRRD file (no NRRD000x magic on the first line)", path);
        goto done;
    }
    while (pos < len && buf[pos] != '\n')
        pos++;
    pos++;
    for (;;) {
        char line[2048];
        int hl = header_line(path, buf, len, complete, &pos, ++lineno, line, sizeof line, err);
        if (hl < 0)
            goto done;
        if (hl == 0)
            break;
        if (!line[0]) {
            ended = 1;
            break;  /* blank line: end of header, attached data follows */
        }
        if (line[0] == '#')
            continue;
        char *colon = strstr(line, ": ");
        if (!colon) {
            if (strstr(line, ":="))
                continue;   /* key/value pair, not a field */
            sw_error_set(err, "'%s': bad NRRD line '%s' (expected 'field: value')", path, line);
            goto done;
        }
        *colon = '\0';
        char *key = trim(line), *val = trim(colon + 2);
        if (!strcasecmp(key, "dimension")) {
            long long v;
            if (parse_ints(val, &v, 1) != 1 || v < 2 || v > 3) {
                sw_error_set(err, "'%s': NRRD field dimension = '%s': must be 2 or 3", path, val);
                goto done;
            }
            dimension = (int)v;
        } else if (!strcasecmp(key, "sizes")) {
            nd = parse_ints(val, sizes, 3);
            if (nd < 2 || nd > 3) {
                sw_error_set(err, "'%s': NRRD field sizes = '%s': need 2 or 3 integers", path, val);
                goto done;
            }
        } else if (!strcasecmp(key, "type")) {
            if (nrrd_type(val, &t) != 0) {
                sw_error_set(err, "'%s': NRRD field type = '%s' is not supported", path, val);
                goto done;
            }
            have_type = 1;
        } else if (!strcasecmp(key, "spacings")) {
            double s[3] = { 1, 1, 1 };
            int k = parse_doubles(val, s, 3);
            if (k < 2) {
                sw_error_set(err, "'%s': NRRD field spacings = '%s': need 2 or 3 numbers", path, val);
                goto done;
            }
            for (int a = 0; a < SW_MIN(k, 3); a++)
                spacing[a] = isfinite(s[a]) && s[a] > 0 ? s[a] : 1.0;
        } else if (!strcasecmp(key, "space directions")) {
            double s[3] = { 1, 1, 1 };
            int k = parse_space_directions(val, s, 3);
            if (k < 0) {
                sw_error_set(err, "'%s': NRRD field space directions = '%s': bad vector", path, val);
                goto done;
            }
            for (int a = 0; a < SW_MIN(k, 3); a++)
                spacing[a] = isfinite(s[a]) && s[a] > 0 ? s[a] : 1.0;
        } else if (!strcasecmp(key, "endian")) {
            if (!strcasecmp(val, "big"))
                big = 1;
            else if (!strcasecmp(val, "little"))
                big = 0;
            else {
                sw_error_set(err, "'%s': NRRD field endian = '%s': must be little or big", path, val);
                goto done;
            }
        } else if (!strcasecmp(key, "encoding")) {
            if (!strcasecmp(val, "raw"))
                gz = 0;
            else if (!strcasecmp(val, "gzip") || !strcasecmp(val, "gz"))
                gz = 1;
            else {
                sw_error_set(err, "'%s': NRRD field encoding = '%s': only raw and gzip are "
                                  "supported", path, val);
                goto done;
            }
        } else if (!strcasecmp(key, "data file") || !strcasecmp(key, "datafile")) {
            if (!*val || !strncasecmp(val, "LIST", 4) || strchr(val, '%') || strchr(val, ' ')) {
                sw_error_set(err, "'%s': NRRD field data file = '%s': need one file name", path,
                             val);
                goto done;
            }
            if (strlen(val) >= sizeof datafile) {
                sw_error_set(err, "'%s': NRRD field data file: a name of %zu characters (at most "
                                  "%zu)", path, strlen(val), sizeof datafile - 1);
                goto done;
            }
            snprintf(datafile, sizeof datafile, "%s", val);
        } else if (!strcasecmp(key, "byte skip")) {
            if (parse_ints(val, &byte_skip, 1) != 1 || byte_skip < -1) {
                sw_error_set(err, "'%s': NRRD field byte skip = '%s': must be >= -1", path, val);
                goto done;
            }
        } else if (!strcasecmp(key, "line skip")) {
            if (parse_ints(val, &line_skip, 1) != 1 || line_skip < 0) {
                sw_error_set(err, "'%s': NRRD field line skip = '%s': must be >= 0", path, val);
                goto done;
            }
        }
    }
    if (!nd || !have_type) {
        sw_error_set(err, "'%s': NRRD header lacks the %s field", path, !nd ? "sizes" : "type");
        goto done;
    }
    if (dimension && dimension != nd) {
        sw_error_set(err, "'%s': NRRD field sizes has %d values but dimension = %d", path, nd,
                     dimension);
        goto done;
    }
    int dim[3];
    if (check_dims(path, "sizes", sizes, nd, t, dim, err) != 0)
        goto done;
    if (gz && byte_skip == -1) {
        sw_error_set(err, "'%s': NRRD byte skip -1 needs raw encoding", path);
        goto done;
    }
    if (!ended && !complete) {
        sw_error_set(err, "'%s': the NRRD header does not end (no blank line) in its first %zu bytes",
                     path, DS_HEADER_CAP);
        goto done;
    }
    if (datafile[0]) {
        char dp[4096];
        /* zlib inflates a gzip data file as it reads it */
        if (data_path(path, datafile, dp, sizeof dp, err) != 0 ||
            finish_raw(path, dp, 0, line_skip, byte_skip, "byte skip", "sizes", t, big, dim, spacing,
                       out, err) != 0)
            goto done;
    } else if (gz) {
        sw_error_set(err, "'%s': attached gzip NRRD data is not supported; use a detached "
                          "header (.nhdr) with a .raw.gz data file", path);
        goto done;
    } else if (!ended) {
        sw_error_set(err, "'%s': NRRD header without a data file field and without attached data "
                          "(a blank line, then the data)", path);
        goto done;
    } else if (finish_raw(path, path, pos, line_skip, byte_skip, "byte skip", "sizes", t, big, dim,
                          spacing, out, err) != 0) {
        goto done;
    }
    rc = 0;
done:
    free(buf);
    return rc;
}

/* ------------------------------------------------------------- dispatch */

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && !strcasecmp(s + a - b, suffix);
}

int sw_load_path(const char *path, sw_volume *out, sw_error *err)
{
    struct stat st;
    memset(out, 0, sizeof *out);
    if (strchr(path, '%'))
        return sw_load_stack(path, out, err);
    if (stat(path, &st) != 0)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return sw_load_stack(path, out, err);
    if (ends_with(path, ".den") || ends_with(path, ".den.gz"))
        return sw_load_den(path, out, err);
    if (ends_with(path, ".nii") || ends_with(path, ".nii.gz"))
        return sw_load_nifti(path, out, err);
    if (ends_with(path, ".mhd") || ends_with(path, ".mha"))
        return sw_load_mhd(path, out, err);
    if (ends_with(path, ".nhdr") || ends_with(path, ".nrrd"))
        return sw_load_nrrd(path, out, err);
    static const char *const images[] = { ".png", ".tif", ".tiff", ".pgm", ".pnm", ".ppm",
                                          ".bmp", ".jpg", ".jpeg", ".exr" };
    for (size_t i = 0; i < SW_ARRAY_LEN(images); i++)
        if (ends_with(path, images[i]))
            return sw_load_stack(path, out, err);
    return sw_error_set(err, "'%s': unknown volume format (known: .den, .nii, .nii.gz, .mhd, .mha, "
                             ".nhdr, .nrrd, image stacks)", path);
}
