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

/* Parses up to `max` numbers separated by white space: base-10 integers
 * into iv (out of range: a bad token), or, iv NULL, doubles into dv.
 * Returns how many there are (also past max), -1 on a bad token. */
static int parse_nums(const char *s, long long *iv, double *dv, int max)
{
    int k = 0;
    for (;;) {
        while (isspace((unsigned char)*s))
            s++;
        if (!*s)
            return k;
        char *end;
        errno = 0;
        long long x = iv ? strtoll(s, &end, 10) : 0;
        double y = iv ? 0 : strtod(s, &end);
        if (end == s || (iv && errno))
            return -1;
        if (k < max && iv)
            iv[k] = x;
        else if (k < max)
            dv[k] = y;
        k++;
        s = end;
    }
}

static int parse_ints(const char *s, long long *v, int max)
{
    return parse_nums(s, v, NULL, max);
}

static int parse_doubles(const char *s, double *v, int max)
{
    return parse_nums(s, NULL, v, max);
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

/* What both text headers say; each parser fills it from its own field
 * names, and the two finish alike. */
typedef struct text_hdr {
    const char *path;
    unsigned char *buf;     /* the header as read (capped: sw_ds_read_head) */
    size_t len, pos;        /* its length; where the next line starts */
    int complete;           /* buf is the whole file */
    int lineno;             /* of the last line read */
    const char *field;      /* how errors name a field: "header field" / "NRRD field" */
    int ndims;              /* NDims / dimension; 0: not given */
    int nd;                 /* values in DimSize / sizes; 0: not given */
    long long dims[3];
    int have_type;
    sw_raw_type t;
    int big;                /* big-endian elements */
    long long skip;         /* HeaderSize / byte skip */
    long long lines;        /* line skip (NRRD) */
    double spacing[3];
    int nsp;                /* values of a spacing field that must match nd (MetaImage); 0: none */
    char spkey[16];         /* its name */
    char datafile[2048];    /* the data file field; "" none */
} text_hdr;

/* Reads path's header into h (out zeroed first); -1 with err when it
 * cannot be read. hdr_close frees it. */
static int hdr_open(text_hdr *h, const char *path, const char *field, sw_volume *out, sw_error *err)
{
    memset(out, 0, sizeof *out);
    memset(h, 0, sizeof *h);
    h->path = path;
    h->field = field;
    for (int a = 0; a < 3; a++) {
        h->dims[a] = 1;
        h->spacing[a] = 1;
    }
    h->t = SW_RAW_U8;
    return sw_ds_read_head(path, &h->buf, &h->len, &h->complete, err);
}

static void hdr_close(text_hdr *h)
{
    free(h->buf);
    h->buf = NULL;
}

/* The header's next line (header_line). */
static int hdr_line(text_hdr *h, char *line, size_t n, sw_error *err)
{
    return header_line(h->path, h->buf, h->len, h->complete, &h->pos, ++h->lineno, line, n, err);
}

/* The error of a field whose value is refused: '<path>': <field> <name> =
 * '<val>': <why>. */
static int hdr_bad(const text_hdr *h, const char *name, const char *val, const char *why, sw_error *err)
{
    return sw_error_set(err, "'%s': %s %s = '%s': %s", h->path, h->field, name, val, why);
}

/* One integer in lo..hi, else hdr_bad with why. */
static int hdr_int(const text_hdr *h, const char *name, const char *val, long long lo, long long hi,
                   const char *why, long long *v, sw_error *err)
{
    if (parse_ints(val, v, 1) != 1 || *v < lo || *v > hi)
        return hdr_bad(h, name, val, why, err);
    return 0;
}

/* The dimension count field (NDims / dimension): 2 or 3. */
static int hdr_ndims(text_hdr *h, const char *name, const char *val, sw_error *err)
{
    long long v;
    if (hdr_int(h, name, val, 2, 3, "must be 2 or 3", &v, err) != 0)
        return -1;
    h->ndims = (int)v;
    return 0;
}

/* The sizes field (DimSize / sizes): 2 or 3 integers. */
static int hdr_dims(text_hdr *h, const char *name, const char *val, sw_error *err)
{
    h->nd = parse_ints(val, h->dims, 3);
    if (h->nd < 2 || h->nd > 3)
        return hdr_bad(h, name, val, "need 2 or 3 integers", err);
    return 0;
}

typedef struct type_name {
    const char *name;
    sw_raw_type t;
} type_name;

/* The element type field: val looked up (case aside) in map; hint follows
 * the refusal. */
static int hdr_type(text_hdr *h, const char *name, const char *val, const type_name *map, size_t n,
                    const char *hint, sw_error *err)
{
    for (size_t i = 0; i < n; i++)
        if (!strcasecmp(val, map[i].name)) {
            h->t = map[i].t;
            h->have_type = 1;
            return 0;
        }
    return sw_error_set(err, "'%s': %s %s = '%s' is not supported%s", h->path, h->field, name, val, hint);
}

/* The data file field: refused (why) when `bad`, or when longer than the
 * name fits. */
static int hdr_datafile(text_hdr *h, const char *name, const char *val, int bad, const char *why, sw_error *err)
{
    if (bad)
        return hdr_bad(h, name, val, why, err);
    if (strlen(val) >= sizeof h->datafile)
        return sw_error_set(err, "'%s': %s %s: a name of %zu characters (at most %zu)", h->path, h->field, name,
                            strlen(val), sizeof h->datafile - 1);
    snprintf(h->datafile, sizeof h->datafile, "%s", val);
    return 0;
}

/* After the header: the dimension count against the sizes (dims_name,
 * ndims_name as the header calls them), a spacing's count against them,
 * then the dims themselves. */
static int hdr_check(const text_hdr *h, const char *dims_name, const char *ndims_name, int dim[3], sw_error *err)
{
    if (h->ndims && h->ndims != h->nd)
        return sw_error_set(err, "'%s': %s %s has %d values but %s = %d", h->path, h->field, dims_name, h->nd,
                            ndims_name, h->ndims);
    if (h->nsp && h->nsp != h->nd)   /* a 2-value spacing of a 3D image would leave z at 1 silently */
        return sw_error_set(err, "'%s': %s %s has %d values but %s has %d", h->path, h->field, h->spkey, h->nsp,
                            dims_name, h->nd);
    return check_dims(h->path, dims_name, h->dims, h->nd, h->t, dim, err);
}

/* The voxels: from the data file h->datafile names (beside the header;
 * gz_field: it is gzip, named so in errors), or, with attached = 1, from
 * the header's own file `at` bytes in. */
static int hdr_data(const text_hdr *h, int attached, uint64_t at, const char *gz_field, const char *skip_field,
                    const char *dims_field, const int dim[3], sw_volume *out, sw_error *err)
{
    if (attached)
        return finish_raw(h->path, h->path, NULL, at, h->lines, h->skip, skip_field, dims_field, h->t, h->big, dim,
                          h->spacing, out, err);
    char dp[4096];
    if (data_path(h->path, h->datafile, dp, sizeof dp, err) != 0)
        return -1;
    return finish_raw(h->path, dp, gz_field, 0, h->lines, h->skip, skip_field, dims_field, h->t, h->big, dim,
                      h->spacing, out, err);
}

/* ------------------------------------------------------------ MetaImage */

static const type_name met_types[] = {
    { "MET_UCHAR", SW_RAW_U8 }, { "MET_CHAR", SW_RAW_I8 }, { "MET_USHORT", SW_RAW_U16 },
    { "MET_SHORT", SW_RAW_I16 }, { "MET_UINT", SW_RAW_U32 }, { "MET_INT", SW_RAW_I32 },
    { "MET_FLOAT", SW_RAW_F32 }, { "MET_DOUBLE", SW_RAW_F64 },
};

static int parse_bool(const char *s, int *v)
{
    if (!strcasecmp(s, "true") || !strcmp(s, "1")) { *v = 1; return 0; }
    if (!strcasecmp(s, "false") || !strcmp(s, "0")) { *v = 0; return 0; }
    return -1;
}

/* One MetaImage field into h; *local_at: where attached data starts (the
 * end of the ElementDataFile line, which ends the header). */
static int mhd_field(text_hdr *h, const char *key, const char *val, size_t pos, size_t *local_at, sw_error *err)
{
    if (!strcasecmp(key, "NDims"))
        return hdr_ndims(h, "NDims", val, err);
    if (!strcasecmp(key, "DimSize"))
        return hdr_dims(h, "DimSize", val, err);
    if (!strcasecmp(key, "ElementType"))
        return hdr_type(h, "ElementType", val, met_types, SW_ARRAY_LEN(met_types),
                        " (MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, MET_DOUBLE)", err);
    if (!strcasecmp(key, "ElementSpacing") || !strcasecmp(key, "ElementSize")) {
        double s[3] = { 1, 1, 1 };
        int k = parse_doubles(val, s, 3);
        if (k < 2 || k > 3)
            return hdr_bad(h, key, val, "need 2 or 3 numbers", err);
        for (int a = 0; a < k; a++) {
            if (!(s[a] > 0) || !isfinite(s[a]))
                return sw_error_set(err, "'%s': header field %s: spacing %g must be > 0", h->path, key, s[a]);
            h->spacing[a] = s[a];
        }
        h->nsp = k;
        snprintf(h->spkey, sizeof h->spkey, "%s", key);
        return 0;
    }
    if (!strcasecmp(key, "BinaryDataByteOrderMSB") || !strcasecmp(key, "ElementByteOrderMSB"))
        return parse_bool(val, &h->big) != 0 ? hdr_bad(h, key, val, "must be True or False", err) : 0;
    if (!strcasecmp(key, "HeaderSize"))
        return hdr_int(h, "HeaderSize", val, -1, LLONG_MAX, "must be >= -1", &h->skip, err);
    if (!strcasecmp(key, "CompressedData")) {
        int c = 0;
        if (parse_bool(val, &c) != 0 || c)
            return hdr_bad(h, "CompressedData", val, "only uncompressed data is supported", err);
        return 0;
    }
    if (!strcasecmp(key, "ElementNumberOfChannels")) {
        long long c;
        return hdr_int(h, "ElementNumberOfChannels", val, 1, 1, "only 1 channel is supported", &c, err);
    }
    if (!strcasecmp(key, "ElementDataFile")) {
        *local_at = pos;
        return hdr_datafile(h, "ElementDataFile", val, !*val || !strcasecmp(val, "LIST") || strchr(val, '%'),
                            "need LOCAL or one file name", err);
    }
    return 0;
}

int sw_load_mhd(const char *path, sw_volume *out, sw_error *err)
{
    text_hdr h;
    if (hdr_open(&h, path, "header field", out, err) != 0)
        return -1;
    int rc = -1, hl = 0;
    size_t local_at = 0;
    char line[2048];
    while (!h.datafile[0] && (hl = hdr_line(&h, line, sizeof line, err)) > 0) {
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
        if (mhd_field(&h, key, sw_trim(eq + 1), h.pos, &local_at, err) != 0)
            goto done;
    }
    if (hl < 0)
        goto done;
    if (!h.datafile[0] && !h.complete) {
        sw_error_set(err, "'%s': no ElementDataFile in the first %zu bytes of the MetaImage header",
                     path, SW_DS_HEADER_CAP);
        goto done;
    }
    if (!h.nd || !h.have_type || !h.datafile[0]) {
        sw_error_set(err, "'%s': MetaImage header lacks %s", path,
                     !h.nd ? "DimSize" : !h.have_type ? "ElementType" : "ElementDataFile");
        goto done;
    }
    int dim[3];
    if (hdr_check(&h, "DimSize", "NDims", dim, err) != 0 ||
        hdr_data(&h, !strcasecmp(h.datafile, "LOCAL"), local_at, NULL, "HeaderSize", "DimSize", dim, out, err) != 0)
        goto done;
    rc = 0;
done:
    hdr_close(&h);
    return rc;
}

/* ----------------------------------------------------------------- NRRD */

static const type_name nrrd_types[] = {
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

/* One NRRD field into h; *gz: the encoding is gzip. */
static int nrrd_field(text_hdr *h, const char *key, const char *val, int *gz, sw_error *err)
{
    if (!strcasecmp(key, "dimension"))
        return hdr_ndims(h, "dimension", val, err);
    if (!strcasecmp(key, "sizes"))
        return hdr_dims(h, "sizes", val, err);
    if (!strcasecmp(key, "type"))
        return hdr_type(h, "type", val, nrrd_types, SW_ARRAY_LEN(nrrd_types), "", err);
    int dirs = !strcasecmp(key, "space directions");
    if (dirs || !strcasecmp(key, "spacings")) {
        double s[3] = { 1, 1, 1 };
        int k = dirs ? parse_space_directions(val, s, 3) : parse_doubles(val, s, 3);
        if (dirs ? k < 0 : k < 2)
            return hdr_bad(h, dirs ? "space directions" : "spacings", val,
                           dirs ? "bad vector" : "need 2 or 3 numbers", err);
        for (int a = 0; a < SW_MIN(k, 3); a++)
            h->spacing[a] = isfinite(s[a]) && s[a] > 0 ? s[a] : 1.0;
        return 0;
    }
    if (!strcasecmp(key, "endian")) {
        if (strcasecmp(val, "big") && strcasecmp(val, "little"))
            return hdr_bad(h, "endian", val, "must be little or big", err);
        h->big = !strcasecmp(val, "big");
        return 0;
    }
    if (!strcasecmp(key, "encoding")) {
        if (strcasecmp(val, "raw") && strcasecmp(val, "gzip") && strcasecmp(val, "gz"))
            return hdr_bad(h, "encoding", val, "only raw and gzip are supported", err);
        *gz = !!strcasecmp(val, "raw");
        return 0;
    }
    if (!strcasecmp(key, "data file") || !strcasecmp(key, "datafile"))
        return hdr_datafile(h, "data file", val,
                            !*val || !strncasecmp(val, "LIST", 4) || strchr(val, '%') || strchr(val, ' '),
                            "need one file name", err);
    if (!strcasecmp(key, "byte skip"))
        return hdr_int(h, "byte skip", val, -1, LLONG_MAX, "must be >= -1", &h->skip, err);
    if (!strcasecmp(key, "line skip"))
        return hdr_int(h, "line skip", val, 0, LLONG_MAX, "must be >= 0", &h->lines, err);
    return 0;
}

int sw_load_nrrd(const char *path, sw_volume *out, sw_error *err)
{
    text_hdr h;
    if (hdr_open(&h, path, "NRRD field", out, err) != 0)
        return -1;
    int rc = -1, gz = 0, ended = 0, hl;
    if (h.len < 8 || memcmp(h.buf, "NRRD000", 7) != 0) {
        sw_error_set(err, "'%s': not a NRRD file (no NRRD000x magic on the first line)", path);
        goto done;
    }
    while (h.pos < h.len && h.buf[h.pos] != '\n')
        h.pos++;
    h.pos++;
    h.lineno = 1;
    char line[2048];
    while ((hl = hdr_line(&h, line, sizeof line, err)) > 0) {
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
        if (nrrd_field(&h, sw_trim(line), sw_trim(colon + 2), &gz, err) != 0)
            goto done;
    }
    if (hl < 0)
        goto done;
    if (!h.nd || !h.have_type) {
        sw_error_set(err, "'%s': NRRD header lacks the %s field", path, !h.nd ? "sizes" : "type");
        goto done;
    }
    int dim[3];
    if (hdr_check(&h, "sizes", "dimension", dim, err) != 0)
        goto done;
    if (gz && h.skip == -1) {
        sw_error_set(err, "'%s': NRRD byte skip -1 needs raw encoding", path);
        goto done;
    }
    if (!ended && !h.complete) {
        sw_error_set(err, "'%s': the NRRD header does not end (no blank line) in its first %zu bytes",
                     path, SW_DS_HEADER_CAP);
        goto done;
    }
    if (h.datafile[0]) {
        char gzf[300];
        /* zlib inflates a gzip data file as it reads it */
        snprintf(gzf, sizeof gzf, "NRRD field encoding = gzip in '%.250s'", path);
        if (hdr_data(&h, 0, 0, gz ? gzf : NULL, "byte skip", "sizes", dim, out, err) != 0)
            goto done;
    } else if (gz) {
        sw_error_set(err, "'%s': attached gzip NRRD data is not supported; use a detached "
                          "header (.nhdr) with a .raw.gz data file", path);
        goto done;
    } else if (!ended) {
        sw_error_set(err, "'%s': NRRD header without a data file field and without attached data "
                          "(a blank line, then the data)", path);
        goto done;
    } else if (hdr_data(&h, 1, h.pos, NULL, "byte skip", "sizes", dim, out, err) != 0) {
        goto done;
    }
    rc = 0;
done:
    hdr_close(&h);
    return rc;
}
