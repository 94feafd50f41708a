/* Volume loaders of the text-header formats: MetaImage (.mhd / .mha) and
 * NRRD (.nrrd / .nhdr). The header is read with a cap, parsed field by
 * field, and the voxels through the bounded reader of sw_load.c. */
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

#include "sw_text.h"

/* ---- text header helpers ---- */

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
static int finish_raw(const char *path, const char *dfile, const char *gz_field, uint64_t at,
                      long long lines, long long skip, const char *skip_field, const char *dims_field,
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
    if (sw_ds_read_raw(dfile, gz_field, at, skip, skip_field, lines, need, what, &data, err) != 0)
        return -1;
    int rc = sw_ds_raw_to_volume(data, t, big, dim, dfile, out, err);
    free(data);
    if (rc != 0)
        return -1;
    for (int a = 0; a < 3; a++)
        out->spacing[a] = spacing[a];
    sw_ds_finish_file_volume(out, path, strcmp(dfile, path) ? dfile : NULL);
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
    if (sw_ds_read_head(path, &buf, &len, &complete, err) != 0)
        return -1;
    int rc = -1, ndims = 0, have_type = 0, have_dims = 0, msb = 0, nd = 0, lineno = 0, nsp = 0;
    long long dims[3] = { 1, 1, 1 }, header_size = 0;
    double spacing[3] = { 1, 1, 1 };
    sw_raw_type t = SW_RAW_U8;
    char datafile[2048] = "", spkey[16] = "";
    size_t pos = 0, local_at = 0;
    while (!datafile[0]) {
        char line[2048];
        int hl = header_line(path, buf, len, complete, &pos, ++lineno, line, sizeof line, err);
        if (hl < 0)
            goto done;
        if (hl == 0)
            break;
        char *eq = strchr(line, '=');
        char *key = sw_trim(line);
        if (!*key)
            continue;
        if (!eq) {
            sw_error_set(err, "'%s': bad MetaImage line '%s' (expected 'Key = Value')", path, key);
            goto done;
        }
        *eq = '\0';
        key = sw_trim(line);
        char *val = sw_trim(eq + 1);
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
            nsp = k;
            snprintf(spkey, sizeof spkey, "%s", key);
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
                     path, SW_DS_HEADER_CAP);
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
    if (nsp && nsp != nd) {   /* a 2-value spacing of a 3D image would leave z at 1 silently */
        sw_error_set(err, "'%s': header field %s has %d values but DimSize has %d", path, spkey, nsp, nd);
        goto done;
    }
    int dim[3];
    if (check_dims(path, "DimSize", dims, nd, t, dim, err) != 0)
        goto done;
    if (!strcasecmp(datafile, "LOCAL")) {
        if (finish_raw(path, path, NULL, local_at, 0, header_size, "HeaderSize", "DimSize", t, msb, dim,
                       spacing, out, err) != 0)
            goto done;
    } else {
        char dp[4096];
        if (data_path(path, datafile, dp, sizeof dp, err) != 0 ||
            finish_raw(path, dp, NULL, 0, 0, header_size, "HeaderSize", "DimSize", t, msb, dim, spacing,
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
    if (sw_ds_read_head(path, &buf, &len, &complete, err) != 0)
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
        char *key = sw_trim(line), *val = sw_trim(colon + 2);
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
                     path, SW_DS_HEADER_CAP);
        goto done;
    }
    if (datafile[0]) {
        char dp[4096], gzf[300];
        /* zlib inflates a gzip data file as it reads it */
        snprintf(gzf, sizeof gzf, "NRRD field encoding = gzip in '%.250s'", path);
        if (data_path(path, datafile, dp, sizeof dp, err) != 0 ||
            finish_raw(path, dp, gz ? gzf : NULL, 0, line_skip, byte_skip, "byte skip", "sizes", t, big,
                       dim, spacing, out, err) != 0)
            goto done;
    } else if (gz) {
        sw_error_set(err, "'%s': attached gzip NRRD data is not supported; use a detached "
                          "header (.nhdr) with a .raw.gz data file", path);
        goto done;
    } else if (!ended) {
        sw_error_set(err, "'%s': NRRD header without a data file field and without attached data "
                          "(a blank line, then the data)", path);
        goto done;
    } else if (finish_raw(path, path, NULL, pos, line_skip, byte_skip, "byte skip", "sizes", t, big, dim,
                          spacing, out, err) != 0) {
        goto done;
    }
    rc = 0;
done:
    free(buf);
    return rc;
}
