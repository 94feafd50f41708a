/* Writes the seed corpora of the binary and record formats into
 * tests/fuzz/corpus/NAME/ (make fuzz-corpus; the files are committed):
 * small valid files made with the suite's own generators and writers, and
 * the bad-input cases of the loader tests (tests/test_badinput_*.c) as
 * bytes. The text formats' seeds (matrices, scenes, machines, event sets)
 * are the shipped files plus hand-written bad cases, kept in the corpus
 * folders as they are.
 *
 *   build/tests/fuzz/corpus_gen [OUT]   (default tests/fuzz/corpus)
 *
 * Every seed but the records (a real matrix run's lines, with its
 * timings) comes out the same each time. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nifti1_io.h>
#include <zlib.h>

#include "sw_calib.h"
#include "sw_dataset.h"
#include "sw_matrix.h"
#include "sw_slurm.h"
#include "sw_tune.h"

static const char *outdir = "tests/fuzz/corpus";

static void put(const char *target, const char *name, const void *a, size_t na, const void *b, size_t nb)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", outdir, target);
    mkdir(p, 0755);
    snprintf(p, sizeof p, "%s/%s/%s", outdir, target, name);
    FILE *f = fopen(p, "wb");
    if (!f || (na && fwrite(a, 1, na, f) != na) || (nb && fwrite(b, 1, nb, f) != nb) || fclose(f) != 0) {
        perror(p);
        exit(1);
    }
}

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        perror(path);
        exit(1);
    }
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc((size_t)len + 1);
    if (!b || fread(b, 1, (size_t)len, f) != (size_t)len)
        exit(1);
    fclose(f);
    b[len] = 0;
    *n = (size_t)len;
    return b;
}

/* ---- .den ------------------------------------------------------------------ */

static void den_header(unsigned char *h, int version, int nx, int ny, int nz, int32_t ml)
{
    memset(h, 0, 62);
    h[0] = (unsigned char)version;
    h[1] = (unsigned char)(version >> 8);
    int len[3] = { nx, ny, nz };
    for (int a = 0; a < 3; a++) {
        h[50 + 2 * a] = (unsigned char)len[a];
        h[51 + 2 * a] = (unsigned char)(len[a] >> 8);
    }
    memcpy(h + 58, &ml, 4);
}

static void den(void)
{
    unsigned char b[62 + 1000];
    for (int i = 0; i < 1000; i++)
        b[62 + i] = (unsigned char)((i * 37) ^ (i >> 3));
    den_header(b, 1, 6, 5, 4, 120);
    put("den", "valid-6x5x4", b, 62 + 120, NULL, 0);
    den_header(b, 1, 1, 1, 1, 1);
    put("den", "valid-1", b, 63, NULL, 0);
    den_header(b, 0x100, 6, 5, 4, 120 << 24);      /* big-endian header */
    b[50] = 0; b[51] = 6; b[52] = 0; b[53] = 5; b[54] = 0; b[55] = 4;
    b[58] = 0; b[59] = 0; b[60] = 0; b[61] = 120;
    put("den", "valid-big-endian", b, 62 + 120, NULL, 0);
    den_header(b, 1, 10, 10, 10, 1000);
    put("den", "bad-truncated", b, 62 + 500, NULL, 0);
    put("den", "bad-short-header", b, 30, NULL, 0);
    put("den", "bad-empty", b, 0, NULL, 0);
    den_header(b, 0x1234, 10, 10, 10, 1000);
    put("den", "bad-magic", b, 62 + 1000, NULL, 0);
    den_header(b, 1, 10, 10, 10, 999);
    put("den", "bad-length", b, 62 + 1000, NULL, 0);
    den_header(b, 1, -10, 10, 10, -1000);
    put("den", "bad-negative", b, 62 + 1000, NULL, 0);
    den_header(b, 1, 10, 10, 5, 500);
    put("den", "bad-extra", b, 62 + 1000, NULL, 0);
}

/* ---- NIfTI ----------------------------------------------------------------- */

static void nifti_valid(const char *name, int datatype, int gz)
{
    int dims[8] = { 3, 4, 3, 2, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, datatype, 1);
    for (size_t i = 0; i < nim->nvox; i++) {
        if (datatype == DT_UINT8)
            ((uint8_t *)nim->data)[i] = (uint8_t)(i * 11);
        else if (datatype == DT_INT16)
            ((int16_t *)nim->data)[i] = (int16_t)(i * 300 - 2000);
        else if (datatype == DT_FLOAT32)
            ((float *)nim->data)[i] = (float)i * 0.5f - 3.0f;
    }
    nim->dx = 1.5f;
    nim->pixdim[1] = 1.5f;
    char tmp[1024];
    snprintf(tmp, sizeof tmp, "%s/.tmp-%s%s", outdir, name, gz ? ".nii.gz" : ".nii");
    nifti_set_filenames(nim, tmp, 0, 1);
    nifti_image_write(nim);
    nifti_image_free(nim);
    size_t n;
    unsigned char *b = slurp(tmp, &n);
    put("nifti", name, b, n, NULL, 0);
    free(b);
    unlink(tmp);
}

/* A header made field by field (not by nifticlib's writer): magic, dims,
 * datatype, vox_offset, then zeros to `len` bytes (at most 416). */
static void nifti_magic(const char *name, const char *magic, const short dim[8], int datatype, float vox_offset,
                        size_t len)
{
    int dims[8] = { 3, 2, 2, 2, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, datatype, 1);
    nifti_1_header h = nifti_convert_nim2nhdr(nim);
    memcpy(h.magic, magic, 4);
    h.vox_offset = vox_offset;
    memcpy(h.dim, dim, sizeof h.dim);
    unsigned char buf[352 + 64];
    memset(buf, 0, sizeof buf);
    memcpy(buf, &h, sizeof h);
    put("nifti", name, buf, len < sizeof buf ? len : sizeof buf, NULL, 0);
    nifti_image_free(nim);
}

static void nifti_dims(const char *name, const short dim[8], int datatype, float vox_offset)
{
    nifti_magic(name, "n+1", dim, datatype, vox_offset, 352 + 64);
}

static void nifti(void)
{
    nifti_valid("valid-u8", DT_UINT8, 0);
    nifti_valid("valid-i16", DT_INT16, 0);
    nifti_valid("valid-f32", DT_FLOAT32, 0);
    nifti_valid("valid-u8-gz", DT_UINT8, 1);
    const short ok[8] = { 3, 2, 2, 2, 1, 1, 1, 1 };
    /* the made header with exactly its 8 voxels after byte 352 (more
     * would be trailing data, refused) */
    nifti_magic("valid-hand", "n+1", ok, DT_UINT8, 352, 352 + 8);
    const short d0[8] = { 9, 2, 2, 2, 1, 1, 1, 1 }, neg[8] = { 3, 2, -5, 2, 1, 1, 1, 1 };
    const short zero[8] = { 3, 0, 2, 2, 1, 1, 1, 1 }, four[8] = { 4, 2, 2, 2, 3, 1, 1, 1 };
    const short big[8] = { 3, 100, 100, 100, 1, 1, 1, 1 };
    nifti_dims("bad-dim0", d0, DT_UINT8, 352);
    nifti_dims("bad-negative", neg, DT_UINT8, 352);
    nifti_dims("bad-zero", zero, DT_UINT8, 352);
    nifti_dims("bad-4d", four, DT_UINT8, 352);
    nifti_dims("bad-short-data", big, DT_UINT8, 352);
    nifti_dims("bad-vox-offset-low", ok, DT_UINT8, 348);
    nifti_dims("bad-vox-offset-negative", ok, DT_UINT8, -4);
    nifti_dims("bad-vox-offset-nan", ok, DT_UINT8, NAN);
    nifti_dims("bad-datatype", ok, DT_COMPLEX64, 352);
    /* "ni1" (a .hdr/.img pair) in a .nii: nifticlib reads it as one file,
     * so vox_offset 0 would make the header's 416 bytes the voxels */
    const short whole[8] = { 3, 416, 1, 1, 1, 1, 1, 1 };
    nifti_magic("bad-ni1-in-nii-offset-0", "ni1", whole, DT_UINT8, 0, 352 + 64);
    put("nifti", "bad-garbage", "this is not a nifti file at all", 31, NULL, 0);
    unsigned char zeros[400] = { 0 };
    put("nifti", "bad-zeros", zeros, sizeof zeros, NULL, 0);
    /* a gzip stream cut before its trailer */
    size_t n;
    nifti_valid(".cut", DT_UINT8, 1);
    char p[1024];
    snprintf(p, sizeof p, "%s/nifti/.cut", outdir);
    unsigned char *b = slurp(p, &n);
    put("nifti", "bad-gzip-no-trailer", b, n > 8 ? n - 8 : n, NULL, 0);
    free(b);
    unlink(p);
}

/* ---- MetaImage and NRRD (header "\n--8<--\n" data) ------------------------- */

static const char mark[] = "\n--8<--\n";

/* n bytes as a gzip stream (zlib's gzip wrapper, not compress2's zlib one);
 * *out is malloc'd. */
static size_t gzip_bytes(const void *in, size_t n, unsigned char **out)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    if (deflateInit2(&z, 9, Z_DEFLATED, 15 + 16, 9, Z_DEFAULT_STRATEGY) != Z_OK)
        exit(1);
    size_t cap = deflateBound(&z, (uLong)n) + 32;
    *out = malloc(cap);
    z.next_in = (Bytef *)(uintptr_t)in;
    z.avail_in = (uInt)n;
    z.next_out = *out;
    z.avail_out = (uInt)cap;
    if (!*out || deflate(&z, Z_FINISH) != Z_STREAM_END)
        exit(1);
    size_t len = cap - z.avail_out;
    deflateEnd(&z);
    return len;
}

/* A text header of `head`, then `line` repeated past the loaders' header cap
 * (1 MiB), as a gzip stream: the header file the loader inflates. */
static void big_gz_header(const char *target, const char *name, const char *head, const char *line)
{
    size_t hl = strlen(head), ll = strlen(line), reps = ((size_t)1 << 20) / ll + 64;
    char *text = malloc(hl + reps * ll + 1);
    memcpy(text, head, hl);
    for (size_t i = 0; i < reps; i++)
        memcpy(text + hl + i * ll, line, ll);
    unsigned char *gz;
    size_t n = gzip_bytes(text, hl + reps * ll, &gz);
    put(target, name, gz, n, NULL, 0);
    free(gz);
    free(text);
}

static void split(const char *target, const char *name, const char *header, const void *data, size_t n)
{
    size_t hl = strlen(header);
    /* the header's last newline is part of the mark */
    char *h = strdup(header);
    if (hl && h[hl - 1] == '\n')
        h[--hl] = '\0';
    char *all = malloc(hl + sizeof mark + n);
    memcpy(all, h, hl);
    memcpy(all + hl, mark, sizeof mark - 1);
    if (n)
        memcpy(all + hl + sizeof mark - 1, data, n);
    put(target, name, all, hl + sizeof mark - 1 + n, NULL, 0);
    free(all);
    free(h);
}

static void mhd(void)
{
    unsigned char u8[24];
    int16_t i16[24];
    float f[24];
    for (int i = 0; i < 24; i++) {
        u8[i] = (unsigned char)(i * 10);
        i16[i] = (int16_t)((i * 257) & 0x7fff);
        f[i] = (float)i;
    }
    split("mhd", "valid-u8", "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementSpacing = 1 1.5 2\n"
                             "ElementType = MET_UCHAR\nElementDataFile = in.raw\n", u8, sizeof u8);
    split("mhd", "valid-short-msb", "NDims = 3\nDimSize = 4 3 2\nElementByteOrderMSB = True\n"
                                    "ElementType = MET_SHORT\nHeaderSize = 0\nElementDataFile = in.raw\n", i16, sizeof i16);
    split("mhd", "valid-float", "NDims = 3\nDimSize = 4 3 2\nElementType = MET_FLOAT\nElementDataFile = in.raw\n", f,
          sizeof f);
    f[9] = NAN;
    split("mhd", "bad-nan", "NDims = 3\nDimSize = 4 3 2\nElementType = MET_FLOAT\nElementDataFile = in.raw\n", f,
          sizeof f);
    split("mhd", "bad-overflow", "NDims = 3\nDimSize = 2000000000 2000000000 2000000000\n"
                                 "ElementType = MET_FLOAT\nElementDataFile = in.raw\n", NULL, 0);
    split("mhd", "bad-negative", "NDims = 3\nDimSize = 4 -4 4\nElementType = MET_UCHAR\nElementDataFile = in.raw\n",
          u8, sizeof u8);
    split("mhd", "bad-missing-file", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                                     "ElementDataFile = missing.raw\n", NULL, 0);
    split("mhd", "bad-type", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_LONG_LONG\nElementDataFile = in.raw\n",
          u8, sizeof u8);
    split("mhd", "bad-short-data", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = in.raw\n",
          "abcdefgh", 8);
    split("mhd", "bad-long-data", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = in.raw\n",
          u8, sizeof u8);
    split("mhd", "bad-dev-zero", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                                 "ElementDataFile = /dev/zero\n", NULL, 0);
    /* a gzip data file: the skip and the voxels meet the stream's end */
    unsigned char *gz;
    size_t gzn = gzip_bytes(u8, 10, &gz);
    split("mhd", "bad-gz-headersize-past-end", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
                                               "HeaderSize = 100\nElementDataFile = in.raw\n", gz, gzn);
    split("mhd", "bad-gz-short-data", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                                      "ElementDataFile = in.raw\n", gz, gzn);
    free(gz);
    /* a gzip header that inflates past the header cap without naming its data */
    big_gz_header("mhd", "bad-gz-header-no-datafile", "NDims = 3\nDimSize = 2 2 2\n", "Comment = x\n");
}

static void nrrd(void)
{
    unsigned char u8[24];
    uint16_t u16[24];
    float f[24];
    for (int i = 0; i < 24; i++) {
        u8[i] = (unsigned char)(i * 10);
        u16[i] = (uint16_t)(((i * 1000) >> 8) | ((i * 1000) << 8));
        f[i] = (float)i / 3.0f;
    }
    split("nrrd", "valid-uchar", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nspacings: 1 1 2\n"
                                 "encoding: raw\ndata file: in.raw\n", u8, sizeof u8);
    split("nrrd", "valid-ushort-big", "NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 4 3 2\nendian: big\n"
                                      "encoding: raw\ndata file: in.raw\n", u16, sizeof u16);
    split("nrrd", "valid-float-dirs", "NRRD0005\ntype: float\ndimension: 3\nsizes: 4 3 2\nendian: little\n"
                                      "space directions: (1,0,0) (0,1.5,0) (0,0,2)\nencoding: raw\n"
                                      "data file: in.raw\n", f, sizeof f);
    unsigned char gz[256];
    uLongf gzn = sizeof gz;
    compress2(gz, &gzn, u8, sizeof u8, 9);   /* zlib stream; NRRD's gzip wants a gzip header: a bad case */
    split("nrrd", "bad-zlib-not-gzip", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\n"
                                       "data file: in.raw\n", gz, gzn);
    split("nrrd", "bad-overflow", "NRRD0004\ntype: double\ndimension: 3\nsizes: 2147483647 2147483647 4\n"
                                  "encoding: raw\ndata file: in.raw\n", NULL, 0);
    split("nrrd", "bad-encoding", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n"
                                  "data file: in.raw\n", u8, 8);
    split("nrrd", "bad-not-nrrd", "P5 4 4 255\n", NULL, 0);
    f[3] = INFINITY;
    split("nrrd", "bad-inf", "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: raw\n"
                             "data file: in.raw\n", f, sizeof f);
    split("nrrd", "bad-short", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n"
                               "data file: in.raw\n", u8, 10);
    /* a gzip header that inflates past the header cap without its blank line */
    big_gz_header("nrrd", "bad-gz-header-no-end", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n"
                                                  "encoding: raw\n", "# c\n");
}

/* ---- slice stacks: the first byte picks pgm / png / tif ------------------- */

static void stack(void)
{
    uint8_t px[16];
    for (int i = 0; i < 16; i++)
        px[i] = (uint8_t)(i * 16);
    char pgm[64];
    int hl = snprintf(pgm, sizeof pgm, "P5 4 4 255\n");
    unsigned char sel = 0;
    char all[128];
    all[0] = (char)sel;
    memcpy(all + 1, pgm, (size_t)hl);
    memcpy(all + 1 + hl, px, 16);
    put("stack", "valid-pgm", all, (size_t)hl + 17, NULL, 0);
    hl = snprintf(pgm, sizeof pgm, "P5\n# a comment\n2 2\n65535\n");
    memcpy(all + 1, pgm, (size_t)hl);
    memcpy(all + 1 + hl, "\x01\x02\x03\x04\x05\x06\x07\x08", 8);
    put("stack", "valid-pgm16", all, (size_t)hl + 9, NULL, 0);
    const char *huge = "P5 65535 65535 255\n";
    memcpy(all + 1, huge, strlen(huge));
    put("stack", "bad-pgm-huge", all, strlen(huge) + 1, NULL, 0);
    static const char *const ext[2] = { "png", "tif" };
    for (int k = 0; k < 2; k++) {
        char p[1024];
        snprintf(p, sizeof p, "%s/.tmp.%s", outdir, ext[k]);
        sw_error err = { { 0 }, 0 };
        if (sw_stack_write_slice(p, 4, 4, SW_VOX_U8, px, &err) != 0) {
            fprintf(stderr, "%s\n", err.msg);
            exit(1);
        }
        size_t n;
        unsigned char *b = slurp(p, &n);
        unsigned char s = (unsigned char)(k + 1);
        char name[32];
        snprintf(name, sizeof name, "valid-%s", ext[k]);
        put("stack", name, &s, 1, b, n);
        snprintf(name, sizeof name, "bad-%s-cut", ext[k]);
        put("stack", name, &s, 1, b, n / 2);
        free(b);
        unlink(p);
    }
    unsigned char s = 1;
    put("stack", "bad-fake-png", &s, 1, "not a png", 9);
}

/* ---- records: a real matrix run's lines, and the shapes readers refuse ---- */

static void records(void)
{
    char dir[] = "/tmp/sw-corpus-XXXXXX";
    if (!mkdtemp(dir))
        exit(1);
    const char *text = "[matrix]\nname = corpus\ndatasets = checker-16\nvariants = serial, new\nthreads = 1, 2\n"
                       "frames = 1\nwarmup = 0\nreps = 1\nrounds = 2\nsize = 16\n";
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    if (sw_matrix_parse_string(&m, "corpus.ini", text, &err) != 0) {
        fprintf(stderr, "%s\n", err.msg);
        exit(1);
    }
    sw_matrix_run_opts ro = { .out_dir = dir };
    sw_matrix_run_stats st;
    if (sw_matrix_run(&m, &ro, &st, &err) < 0) {
        fprintf(stderr, "%s\n", err.msg);
        exit(1);
    }
    sw_matrix_free(&m);
    char p[1024];
    snprintf(p, sizeof p, "%s/results.jsonl", dir);
    size_t n;
    unsigned char *b = slurp(p, &n);
    put("record_report", "valid-matrix", b, n, NULL, 0);
    put("record_resume", "valid-matrix", b, n, NULL, 0);
    /* the first line alone, torn */
    size_t first = (size_t)(strchr((char *)b, '\n') - (char *)b) + 1;
    put("record_report", "valid-one", b, first, NULL, 0);
    put("record_resume", "bad-torn", b, n - 10, NULL, 0);
    put("record_report", "bad-torn", b, first - 10, NULL, 0);
    free(b);
    const char *bad[][2] = {
        { "bad-types", "{\"schema\":\"shearbench.result/1\",\"config\":{\"dataset\":7,\"variant\":[],\"threads\":\"2\"},"
                       "\"result\":{\"frame_ms\":{\"median\":\"fast\"}}}\n" },
        { "bad-negative-time", "{\"schema\":\"shearbench.result/1\",\"cell\":\"c\",\"config\":{\"dataset\":\"d\","
                               "\"variant\":\"old\",\"threads\":2},\"result\":{\"frame_ms\":{\"median\":-1,\"p25\":-2,"
                               "\"p75\":0,\"n\":3}},\"threads\":[]}\n" },
        { "bad-nan-time", "{\"schema\":\"shearbench.result/1\",\"cell\":\"c\",\"config\":{\"dataset\":\"d\","
                          "\"variant\":\"new\",\"threads\":1},\"result\":{\"frame_ms\":{\"median\":1e999}}}\n" },
        { "bad-schema", "{\"schema\":\"other/2\",\"cell\":\"x\"}\n" },
        { "bad-round", "{\"schema\":\"shearbench.result/1\",\"cell\":\"c\",\"round\":-3}\n{\"cell\":\"c\",\"round\":\"2\"}\n" },
        { "bad-not-json", "not json at all\n{\"cell\":\n" },
        { "empty", "" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        put("record_report", bad[i][0], bad[i][1], strlen(bad[i][1]), NULL, 0);
        put("record_resume", bad[i][0], bad[i][1], strlen(bad[i][1]), NULL, 0);
    }

    /* shards of the collect target's matrix (fuzz_collect.c makes the same one) */
    const char *ctext = "[matrix]\nname = fz\ndatasets = checker-16\nvariants = serial, new\nthreads = 1, 2\n"
                        "frames = 1\nrounds = 2\n";
    snprintf(p, sizeof p, "%s/m.ini", dir);
    FILE *f = fopen(p, "w");
    fputs(ctext, f);
    fclose(f);
    char sum[17];
    if (sw_matrix_load(&m, p, &err) != 0 || sw_slurm_checksum(p, sum, &err) != 0) {
        fprintf(stderr, "%s\n", err.msg);
        exit(1);
    }
    char *shard = NULL;
    size_t sn = 0;
    FILE *sf = open_memstream(&shard, &sn);
    for (int i = 0; i < m.ncells; i++)
        for (int r = 1; r <= 2; r++)
            fprintf(sf, "{\"schema\":\"shearbench.result/1\",\"matrix\":\"fz\",\"cell\":\"%s\",\"round\":%d,%s"
                        "\"host\":{\"hostname\":\"n%d\"},\"slurm\":{\"job_id\":7,\"array_task_id\":0,\"node\":\"n1\","
                        "\"matrix_checksum\":\"%s\"}}\n",
                    m.cells[i].id, r, i == 1 ? "\"status\":\"failed\",\"reason\":\"x\"," : "", 1 + (i == 2), sum);
    fclose(sf);
    put("collect", "valid-shard", shard, sn, NULL, 0);
    put("collect", "bad-torn", shard, sn - 7, NULL, 0);
    char other[512];
    snprintf(other, sizeof other, "{\"matrix\":\"other\",\"cell\":\"x\",\"round\":1,\"slurm\":{\"matrix_checksum\":\"0\"}}\n");
    put("collect", "bad-other-matrix", shard, sn / 2, other, strlen(other));
    free(shard);
    sw_matrix_free(&m);

    /* a calibration as sw_calib_save writes it */
    sw_calib c;
    memset(&c, 0, sizeof c);
    c.ns_per_unit = 0.73;
    c.ns_per_warp_pixel = 2.5;
    c.cpi_ideal = (sw_value){ 0 };
    snprintf(c.when, sizeof c.when, "2026-01-01T00:00:00Z");
    snprintf(c.how, sizeof c.how, "corpus");
    snprintf(c.host, sizeof c.host, "corpus-host");
    snprintf(c.dataset, sizeof c.dataset, "mri-brain-128");
    c.image = 256;
    c.frames = 40;
    snprintf(p, sizeof p, "%s/calib.json", dir);
    if (sw_calib_save(&c, p, &err) == 0) {
        b = slurp(p, &n);
        put("calib", "valid", b, n, NULL, 0);
        free(b);
    }
    const char *cbad[][2] = { { "bad-negative", "{\"ns_per_unit\":-1,\"ns_per_warp_pixel\":2}" },
                              { "bad-types", "{\"ns_per_unit\":\"x\",\"when\":3}" },
                              { "bad-array", "[1,2,3]" } };
    for (size_t i = 0; i < sizeof cbad / sizeof cbad[0]; i++)
        put("calib", cbad[i][0], cbad[i][1], strlen(cbad[i][1]), NULL, 0);
    /* a tuned store as sw_tune_store writes it */
    setenv("XDG_CONFIG_HOME", dir, 1);
    sw_tune_entry e;
    memset(&e, 0, sizeof e);
    snprintf(e.variant, sizeof e.variant, "new");
    e.threads = 2;
    int d128[3] = { 128, 128, 84 };
    e.size_class = sw_tune_size_class(d128);
    e.chunk = 4;
    snprintf(e.dataset, sizeof e.dataset, "mri-brain-128");
    memcpy(e.dims, d128, sizeof e.dims);
    e.model_chunk = 2;
    e.median_ms = 1.25;
    snprintf(e.decision, sizeof e.decision, "corpus");
    snprintf(e.when, sizeof e.when, "2026-01-01T00:00:00Z");
    char store[1024];
    if (sw_tune_store(&e, store, sizeof store, &err) == 0) {
        snprintf(e.variant, sizeof e.variant, "old");
        e.chunk = 16;
        sw_tune_store(&e, store, sizeof store, &err);
        b = slurp(store, &n);
        put("tuned", "valid", b, n, NULL, 0);
        free(b);
    }
    const char *tbad[][2] = { { "bad-chunk", "[new threads=2 size=128]\nchunk = -3\n" },
                              { "bad-key", "[old threads=1 size=128]\nchunk = 4\nspeed = fast\n" },
                              { "bad-section", "[whatever]\nchunk = 4\n" },
                              { "bad-line", "[new threads=x size=128]\nchunk\n" } };
    for (size_t i = 0; i < sizeof tbad / sizeof tbad[0]; i++)
        put("tuned", tbad[i][0], tbad[i][1], strlen(tbad[i][1]), NULL, 0);
    unsetenv("XDG_CONFIG_HOME");
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
}

int main(int argc, char **argv)
{
    if (argc > 1)
        outdir = argv[1];
    mkdir(outdir, 0755);
    /* the TIFF slice's DateTime (sw_stack_write_slice): fixed, so the same
     * code writes the same seeds */
    setenv("SOURCE_DATE_EPOCH", "0", 1);
    den();
    nifti();
    mhd();
    nrrd();
    stack();
    records();
    printf("corpus_gen: seeds written under %s\n", outdir);
    return 0;
}
