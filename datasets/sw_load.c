/* Volume loaders: .den and NIfTI-1; the bounded reader and the raw-element
 * conversion every loader uses; path dispatch. MetaImage and NRRD are
 * sw_load_text.c. */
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
int sw_ds_read_raw(const char *path, const char *gz_field, uint64_t at, long long skip,
                   const char *field, long long lines, size_t need, const char *what,
                   unsigned char **out, sw_error *err)
{
    ds_in in;
    *out = NULL;
    if (in_open(&in, path, err) != 0)
        return -1;
    int rc = -1;
    /* found by fuzz_nrrd: a plain file under "encoding: gzip" was read as
     * raw voxels (zlib passes plain files through) */
    if (gz_field && in.direct) {
        sw_error_set(err, "'%s': %s, but the file is not a gzip stream", path, gz_field);
        goto done;
    }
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

/* A text header: at most SW_DS_HEADER_CAP bytes, NUL-terminated; *complete
 * says whether that was the whole file. */
int sw_ds_read_head(const char *path, unsigned char **buf, size_t *len, int *complete, sw_error *err)
{
    ds_in in;
    *buf = NULL;
    *len = 0;
    if (in_open(&in, path, err) != 0)
        return -1;
    unsigned char *b = malloc(SW_DS_HEADER_CAP + 2);
    if (!b) {
        in_close(&in, NULL);
        return sw_error_set(err, "out of memory reading '%s'", path);
    }
    size_t got;
    if (in_read(&in, b, SW_DS_HEADER_CAP + 1, &got, err) != 0) {
        free(b);
        in_close(&in, NULL);
        return -1;
    }
    *complete = got <= SW_DS_HEADER_CAP;
    if (*complete && in_close(&in, err) != 0) {
        free(b);
        return -1;
    }
    if (!*complete) {
        in_close(&in, NULL);    /* the rest is the data's business, read later */
        got = SW_DS_HEADER_CAP;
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
void sw_ds_finish_file_volume(sw_volume *v, const char *path, const char *data)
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
    sw_ds_finish_file_volume(out, path, NULL);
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
    /* found by fuzz_nifti: nifticlib reads a pair's magic ("ni1") in a .nii
     * as one file, so the data is this file's, after its header, and the
     * pair's lower bound (0) would make the header bytes the voxels */
    if (!strcmp(dfile, path) && offset < 352) {
        sw_error_set(err, "'%s': NIfTI header field vox_offset = %llu: the header's magic \"ni1\" "
                          "says a .hdr/.img pair, but the data is read from this file, where it "
                          "follows the 348-byte header and 4 extension bytes (>= 352)", path,
                     (unsigned long long)offset);
        goto done;
    }
    char what[160];
    snprintf(what, sizeof what, "NIfTI dims %dx%dx%d of %s from vox_offset %llu", dim[0], dim[1],
             dim[2], nifti_datatype_string(nim->datatype), (unsigned long long)offset);
    if (sw_ds_read_raw(dfile, NULL, offset, 0, "vox_offset", 0, bytes, what, &buf, err) != 0) {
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
    sw_ds_finish_file_volume(out, path, strcmp(dfile, path) ? dfile : NULL);
    rc = 0;
done:
    free(buf);
    nifti_image_free(nim);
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
