/* Bad input to the dataset loaders: each case fails with -1, leaves the
 * volume empty, and says which file/name and why. */
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <limits.h>
#include <nifti1_io.h>
#include <zlib.h>

#include "sw_test.h"
#include "sw_test_bounded.h"
#include "sw_dataset.h"

static char tmpdir[256];

static int rm_entry(const char *p, const struct stat *st, int flag, struct FTW *f)
{
    (void)st; (void)flag; (void)f;
    return remove(p);
}

static int setup(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/sw-test-badinput-XXXXXX");
    if (!mkdtemp(tmpdir))
        return -1;
    char cache[300];
    snprintf(cache, sizeof cache, "%s/cache", tmpdir);
    setenv("XDG_CACHE_HOME", cache, 1);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    nftw(tmpdir, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
    return 0;
}

static void tpath(char *out, size_t n, const char *name)
{
    snprintf(out, n, "%s/%s", tmpdir, name);
}

static void write_bytes(const char *path, const void *p, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(p, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

/* Loading `spec` fails, the volume stays empty, and the message holds
 * every one of the given substrings. */
static void expect_fail(const char *spec, const char *s1, const char *s2)
{
    sw_volume v;
    sw_error err = { 0 };
    int rc = sw_dataset_load(spec, &v, &err);
    if (rc != -1)
        fail_msg("loading '%s' succeeded", spec);
    assert_null(v.data);
    if (s1 && !strstr(err.msg, s1))
        fail_msg("message '%s' lacks '%s'", err.msg, s1);
    if (s2 && !strstr(err.msg, s2))
        fail_msg("message '%s' lacks '%s'", err.msg, s2);
}

/* 62-byte little-endian .den header for map_len nx,ny,nz and map_length ml. */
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

static void test_den_truncated(void **state)
{
    (void)state;
    char p[512];
    unsigned char b[62 + 500];
    den_header(b, 1, 10, 10, 10, 1000);
    memset(b + 62, 7, 500);
    tpath(p, sizeof p, "trunc.den");
    write_bytes(p, b, sizeof b);
    expect_fail(p, p, "truncated .den file");
    expect_fail(p, "1000 voxels", "500 bytes");

    tpath(p, sizeof p, "short.den");
    write_bytes(p, b, 30);
    expect_fail(p, p, "truncated .den header");

    tpath(p, sizeof p, "empty.den");
    write_bytes(p, b, 0);
    expect_fail(p, p, "truncated .den header");
}

static void test_den_wrong_header(void **state)
{
    (void)state;
    char p[512];
    unsigned char b[62 + 1000];
    memset(b + 62, 7, 1000);

    den_header(b, 0x1234, 10, 10, 10, 1000);
    tpath(p, sizeof p, "magic.den");
    write_bytes(p, b, sizeof b);
    expect_fail(p, p, "map_version");

    den_header(b, 1, 10, 10, 10, 999);
    tpath(p, sizeof p, "length.den");
    write_bytes(p, b, sizeof b);
    expect_fail(p, p, "map_length = 999");

    den_header(b, 1, -10, 10, 10, -1000);
    tpath(p, sizeof p, "negative.den");
    write_bytes(p, b, sizeof b);
    expect_fail(p, p, "map_len[0] = -10");

    den_header(b, 1, 10, 10, 5, 500);
    tpath(p, sizeof p, "extra.den");
    write_bytes(p, b, sizeof b);
    expect_fail(p, p, "wrong .den header");
}

/* A NIfTI-1 file with a valid header from nifticlib, then dims patched. */
static void write_nifti_dims(const char *path, const short dim[8], int datatype)
{
    int dims[8] = { 3, 2, 2, 2, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, datatype, 1);
    assert_non_null(nim);
    nifti_1_header h = nifti_convert_nim2nhdr(nim);
    memcpy(h.magic, "n+1", 4);
    h.vox_offset = 352;
    memcpy(h.dim, dim, sizeof h.dim);
    unsigned char buf[352 + 64];
    memset(buf, 0, sizeof buf);
    memcpy(buf, &h, sizeof h);
    write_bytes(path, buf, sizeof buf);
    nifti_image_free(nim);
}

static void test_nifti_bad_dims(void **state)
{
    (void)state;
    char p[512];
    const short d0[8] = { 9, 2, 2, 2, 1, 1, 1, 1 };
    tpath(p, sizeof p, "dim0.nii");
    write_nifti_dims(p, d0, DT_UINT8);
    expect_fail(p, p, "dim[0] = 9");

    const short neg[8] = { 3, 2, -5, 2, 1, 1, 1, 1 };
    tpath(p, sizeof p, "neg.nii");
    write_nifti_dims(p, neg, DT_UINT8);
    expect_fail(p, p, "dim[2] = -5");

    const short zero[8] = { 3, 0, 2, 2, 1, 1, 1, 1 };
    tpath(p, sizeof p, "zero.nii");
    write_nifti_dims(p, zero, DT_UINT8);
    expect_fail(p, p, "impossible NIfTI dimensions");

    const short four[8] = { 4, 2, 2, 2, 3, 1, 1, 1 };
    tpath(p, sizeof p, "fourd.nii");
    write_nifti_dims(p, four, DT_UINT8);
    expect_fail(p, p, "dim[4] = 3");

    /* valid dims, but the data is not there */
    const short big[8] = { 3, 100, 100, 100, 1, 1, 1, 1 };
    tpath(p, sizeof p, "short.nii");
    write_nifti_dims(p, big, DT_UINT8);
    expect_fail(p, p, "cannot read NIfTI data");

    tpath(p, sizeof p, "garbage.nii");
    write_bytes(p, "this is not a nifti file at all", 31);
    expect_fail(p, p, "truncated NIfTI header");
    unsigned char zeros[400] = { 0 };
    write_bytes(p, zeros, sizeof zeros);
    expect_fail(p, p, "sizeof_hdr");
}

static void test_dims_overflow(void **state)
{
    (void)state;
    char p[512];
    tpath(p, sizeof p, "huge.mhd");
    const char *h = "NDims = 3\nDimSize = 2000000000 2000000000 2000000000\n"
                    "ElementType = MET_FLOAT\nElementDataFile = huge.raw\n";
    write_bytes(p, h, strlen(h));
    expect_fail(p, p, "overflow");
    expect_fail(p, "DimSize", NULL);

    tpath(p, sizeof p, "huge.nhdr");
    const char *h2 = "NRRD0004\ntype: double\ndimension: 3\nsizes: 2147483647 2147483647 4\n"
                     "encoding: raw\ndata file: huge.raw\n";
    write_bytes(p, h2, strlen(h2));
    expect_fail(p, p, "overflow");

    tpath(p, sizeof p, "neg.mhd");
    const char *h3 = "NDims = 3\nDimSize = 4 -4 4\nElementType = MET_UCHAR\n"
                     "ElementDataFile = x.raw\n";
    write_bytes(p, h3, strlen(h3));
    expect_fail(p, p, "impossible");

    /* parametric catalog sizes */
    expect_fail("noise-0", "noise-0", "size");
    expect_fail("slab-1x2", "slab-1x2", "bad size");
    expect_fail("empty-99999999999999999999", "empty-", "size");
}

static void test_unknown_name(void **state)
{
    (void)state;
    expect_fail("no-such-volume", "unknown dataset 'no-such-volume'", "datasets list");
    expect_fail("", "empty dataset name", NULL);
    sw_volume v;
    sw_error err = { 0 };
    assert_int_equal(sw_dataset_load("no-such-volume", &v, &err), -1);
    assert_int_equal(err.usage, 1);
    expect_fail("/nonexistent/dir/img%03d.png", "/nonexistent/dir/img%03d.png", "no first slice");
    expect_fail("/tmp/x%s%d.png", "only one integer conversion", NULL);
}

static void test_nan_float(void **state)
{
    (void)state;
    char p[512], r[512];
    float f[4 * 3 * 2];
    for (int i = 0; i < 24; i++)
        f[i] = (float)i;
    f[1 + 4 * 2] = NAN;                 /* x=1 y=2 z=0 */
    f[3 + 4 * (1 + 3 * 1)] = INFINITY;  /* x=3 y=1 z=1 */
    tpath(r, sizeof r, "nan.raw");
    write_bytes(r, f, sizeof f);
    tpath(p, sizeof p, "nan.nhdr");
    const char *h = "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 2\nendian: little\n"
                    "encoding: raw\ndata file: nan.raw\n";
    write_bytes(p, h, strlen(h));
    expect_fail(p, "nan.raw", "2 voxels are NaN or Inf (first at x=1 y=2 z=0");

    tpath(p, sizeof p, "nan.mhd");
    const char *h2 = "NDims = 3\nDimSize = 4 3 2\nElementType = MET_FLOAT\n"
                     "ElementDataFile = nan.raw\n";
    write_bytes(p, h2, strlen(h2));
    expect_fail(p, "nan.raw", "first at x=1 y=2 z=0");

    /* through nifticlib too */
    int dims[8] = { 3, 4, 3, 2, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, DT_FLOAT32, 0);
    assert_non_null(nim);
    nim->data = f;
    tpath(p, sizeof p, "nan.nii");
    assert_int_equal(nifti_set_filenames(nim, p, 0, 1), 0);
    nifti_image_write(nim);
    nim->data = NULL;
    nifti_image_free(nim);
    expect_fail(p, p, "2 voxels are NaN or Inf");

    /* the check itself, on a volume built in memory */
    sw_volume v;
    sw_error err = { 0 };
    int d[3] = { 2, 2, 2 };
    assert_int_equal(sw_volume_alloc(&v, d, SW_VOX_F32, &err), 0);
    assert_int_equal(sw_volume_check_finite(&v, "mem", &err), 0);
    ((float *)v.data)[7] = -INFINITY;
    assert_int_equal(sw_volume_check_finite(&v, "mem", &err), -1);
    assert_non_null(strstr(err.msg, "mem: 1 voxel is NaN or Inf (first at x=1 y=1 z=1"));
    sw_volume_free(&v);
}

static void test_bad_text_headers(void **state)
{
    (void)state;
    char p[512];
    tpath(p, sizeof p, "missing.mhd");
    const char *h = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                    "ElementDataFile = missing.raw\n";
    write_bytes(p, h, strlen(h));
    expect_fail(p, "missing.raw", "cannot open");

    tpath(p, sizeof p, "type.mhd");
    const char *h2 = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_LONG_LONG\n"
                     "ElementDataFile = x.raw\n";
    write_bytes(p, h2, strlen(h2));
    expect_fail(p, "ElementType", "MET_LONG_LONG");

    /* two spacings for three dimensions: z would be 1 silently */
    tpath(p, sizeof p, "spacing2.mhd");
    const char *hs = "NDims = 3\nDimSize = 4 4 4\nElementSpacing = 0.5 0.5\nElementType = MET_UCHAR\n"
                     "ElementDataFile = missing.raw\n";
    write_bytes(p, hs, strlen(hs));
    expect_fail(p, "ElementSpacing has 2 values", "DimSize has 3");
    tpath(p, sizeof p, "size2.mhd");
    const char *hz = "NDims = 3\nDimSize = 4 4 4\nElementSize = 1 1\nElementType = MET_UCHAR\n"
                     "ElementDataFile = missing.raw\n";
    write_bytes(p, hz, strlen(hz));
    expect_fail(p, "ElementSize has 2 values", "DimSize has 3");

    tpath(p, sizeof p, "short.mhd");
    char raw[512];
    tpath(raw, sizeof raw, "short.raw");
    write_bytes(raw, "abcdefgh", 8);
    const char *h3 = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                     "ElementDataFile = short.raw\n";
    write_bytes(p, h3, strlen(h3));
    expect_fail(p, "short.raw", "truncated data");

    tpath(p, sizeof p, "bad.nhdr");
    write_bytes(p, "P5 4 4 255\n", 11);
    expect_fail(p, p, "not a NRRD file");

    tpath(p, sizeof p, "enc.nhdr");
    const char *h4 = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n"
                     "data file: x.raw\n";
    write_bytes(p, h4, strlen(h4));
    expect_fail(p, "encoding", "bzip2");

    tpath(p, sizeof p, "unknown.xyz");
    write_bytes(p, "x", 1);
    expect_fail(p, p, "unknown volume format");
}

static void test_bad_stack(void **state)
{
    (void)state;
    char p[600];
    sw_error err = { 0 };
    uint8_t a[16] = { 0 }, b[20] = { 0 };
    snprintf(p, sizeof p, "%s/s0.png", tmpdir);
    assert_int_equal(sw_stack_write_slice(p, 4, 4, SW_VOX_U8, a, &err), 0);
    snprintf(p, sizeof p, "%s/s1.png", tmpdir);
    assert_int_equal(sw_stack_write_slice(p, 5, 4, SW_VOX_U8, b, &err), 0);
    snprintf(p, sizeof p, "%s/s%%d.png", tmpdir);
    expect_fail(p, "s1.png", "slice 1 is 5x4");

    snprintf(p, sizeof p, "%s/emptydir", tmpdir);
    assert_int_equal(mkdir(p, 0755), 0);
    expect_fail(p, p, "no image slices");

    snprintf(p, sizeof p, "%s/fake.png", tmpdir);
    write_bytes(p, "not a png", 9);
    expect_fail(p, "fake.png", NULL);
}

/* ---- bounded reads, whole gzip streams, exact data ---------------------- */

typedef struct load_job {
    const char *spec;
} load_job;

/* Loads in a child with its address space limited to what it has plus
 * 512 MiB (an unbounded read runs into that, instead of into the machine)
 * and a time limit (an endless read is a failure, not a stuck suite). */
static int do_load(void *arg, sw_test_child *out)
{
    load_job *j = arg;
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
    long pages = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f && fscanf(f, "%ld", &pages) == 1) {
        rlim_t lim = (rlim_t)pages * (rlim_t)sysconf(_SC_PAGESIZE) + ((rlim_t)512 << 20);
        struct rlimit rl = { lim, lim };
        setrlimit(RLIMIT_AS, &rl);
    }
    if (f)
        fclose(f);
#endif
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    int rc = sw_dataset_load(j->spec, &v, &err);
    snprintf(out->msg, sizeof out->msg, "%s", err.msg);
    if (rc == 0)
        sw_volume_free(&v);
    return rc;
}

static void expect_fail_bounded(const char *spec, const char *s1, const char *s2)
{
    load_job j = { spec };
    sw_test_child c;
    if (sw_test_bounded(do_load, &j, 20.0, &c) != -1)
        fail_msg("loading '%s' succeeded", spec);
    if (s1 && !strstr(c.msg, s1))
        fail_msg("message '%s' lacks '%s'", c.msg, s1);
    if (s2 && !strstr(c.msg, s2))
        fail_msg("message '%s' lacks '%s'", c.msg, s2);
}

/* Endless inputs: the header is read first and then only what it implies. */
static void test_endless_data(void **state)
{
    (void)state;
    char p[512];
    tpath(p, sizeof p, "zero.den");
    assert_int_equal(symlink("/dev/zero", p), 0);
    expect_fail_bounded(p, p, "map_version");

    tpath(p, sizeof p, "zero.mhd");
    const char *h = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                    "ElementDataFile = /dev/zero\n";
    write_bytes(p, h, strlen(h));
    expect_fail_bounded(p, "/dev/zero", "trailing data");

    tpath(p, sizeof p, "zero.nhdr");
    const char *h2 = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
                     "data file: /dev/zero\n";
    write_bytes(p, h2, strlen(h2));
    expect_fail_bounded(p, "/dev/zero", "trailing data");

    /* a header that is all header: no ElementDataFile in the first MiB */
    tpath(p, sizeof p, "endless.mhd");
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    for (int i = 0; i < 100000; i++)
        fputs("Comment = x\n", f);
    fclose(f);
    expect_fail_bounded(p, p, "no ElementDataFile in the first");
}

/* A gzip bomb: a .den.gz whose header says 10x10x10 and whose stream then
 * inflates to 1 GiB (64 members of 16 MiB of zeros, about 1 MiB on disk). */
static void test_gzip_bomb(void **state)
{
    (void)state;
    char p[512];
    tpath(p, sizeof p, "bomb.den.gz");
    size_t zn = (size_t)16 << 20;
    unsigned char *zeros = calloc(1, zn);
    assert_non_null(zeros);
    uLongf clen = compressBound((uLong)zn);
    unsigned char *member = malloc(clen + 32);
    assert_non_null(member);
    /* one gzip member of zeros, made once through the gzip API in memory */
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    assert_int_equal(deflateInit2(&zs, 9, Z_DEFLATED, 15 + 16, 9, Z_DEFAULT_STRATEGY), Z_OK);
    zs.next_in = zeros;
    zs.avail_in = (uInt)zn;
    zs.next_out = member;
    zs.avail_out = (uInt)(clen + 32);
    assert_int_equal(deflate(&zs, Z_FINISH), Z_STREAM_END);
    size_t mlen = zs.total_out;
    deflateEnd(&zs);
    gzFile gz = gzopen(p, "wb");
    assert_non_null(gz);
    unsigned char hd[62 + 1000];
    den_header(hd, 1, 10, 10, 10, 1000);
    memset(hd + 62, 7, 1000);
    assert_int_equal(gzwrite(gz, hd, sizeof hd), (int)sizeof hd);
    assert_int_equal(gzclose(gz), Z_OK);
    FILE *f = fopen(p, "ab");
    assert_non_null(f);
    for (int i = 0; i < 64; i++)
        assert_int_equal(fwrite(member, 1, mlen, f), mlen);
    fclose(f);
    free(member);
    free(zeros);
    expect_fail_bounded(p, p, "trailing data");
}

/* Writes `data` as a gzip file and cuts `cut` bytes off its end (8: the
 * CRC and length trailer), or flips a bit of the CRC (cut < 0). */
static void write_gz_damaged(const char *path, const void *data, size_t n, int cut)
{
    gzFile gz = gzopen(path, "wb");
    assert_non_null(gz);
    assert_int_equal(gzwrite(gz, data, (unsigned)n), (int)n);
    assert_int_equal(gzclose(gz), Z_OK);
    struct stat sb;
    assert_int_equal(stat(path, &sb), 0);
    if (cut > 0) {
        assert_int_equal(truncate(path, sb.st_size - cut), 0);
    } else {
        FILE *f = fopen(path, "r+b");
        assert_non_null(f);
        fseek(f, sb.st_size - 8, SEEK_SET);
        int c = fgetc(f);
        fseek(f, sb.st_size - 8, SEEK_SET);
        fputc(c ^ 1, f);
        fclose(f);
    }
}

static void test_gzip_trailer(void **state)
{
    (void)state;
    char p[512], r[512];
    unsigned char den[62 + 1000];
    den_header(den, 1, 10, 10, 10, 1000);
    for (int i = 0; i < 1000; i++)
        den[62 + i] = (unsigned char)(i * 7);
    tpath(p, sizeof p, "cut.den.gz");
    write_gz_damaged(p, den, sizeof den, 8);
    expect_fail(p, p, "truncated gzip stream");
    write_gz_damaged(p, den, sizeof den, 4);
    expect_fail(p, p, "truncated gzip stream");
    tpath(p, sizeof p, "crc.den.gz");
    write_gz_damaged(p, den, sizeof den, -1);
    expect_fail(p, p, "corrupt gzip stream");

    /* NIfTI through zlib too */
    int dims[8] = { 3, 10, 10, 10, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, DT_UINT8, 0);
    assert_non_null(nim);
    nim->data = den + 62;
    tpath(p, sizeof p, "whole.nii");
    assert_int_equal(nifti_set_filenames(nim, p, 0, 1), 0);
    nifti_image_write(nim);
    nim->data = NULL;
    nifti_image_free(nim);
    size_t n;
    char *nii = NULL;
    {
        FILE *f = fopen(p, "rb");
        assert_non_null(f);
        fseek(f, 0, SEEK_END);
        n = (size_t)ftell(f);
        fseek(f, 0, SEEK_SET);
        nii = malloc(n);
        assert_int_equal(fread(nii, 1, n, f), n);
        fclose(f);
    }
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);   /* the whole file loads */
    sw_volume_free(&v);
    tpath(p, sizeof p, "cut.nii.gz");
    write_gz_damaged(p, nii, n, 8);
    expect_fail(p, p, "truncated gzip stream");
    free(nii);

    /* a gzip data file of a detached NRRD header */
    tpath(r, sizeof r, "cut.raw.gz");
    write_gz_damaged(r, den + 62, 1000, 8);
    tpath(p, sizeof p, "cut.nhdr");
    const char *h = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 10 10 10\nencoding: gzip\n"
                    "data file: cut.raw.gz\n";
    write_bytes(p, h, strlen(h));
    expect_fail(p, "cut.raw.gz", "truncated gzip stream");

    /* a plain data file under "encoding: gzip", of the size the voxels need:
     * zlib passes plain files through, so it was read as raw (found by
     * fuzz_nrrd) */
    tpath(r, sizeof r, "plain.raw");
    write_bytes(r, den + 62, 1000);
    tpath(p, sizeof p, "plain.nhdr");
    h = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 10 10 10\nencoding: gzip\ndata file: plain.raw\n";
    write_bytes(p, h, strlen(h));
    expect_fail(p, "plain.raw': NRRD field encoding = gzip", "not a gzip stream");
}

/* A NIfTI-1 file with the given vox_offset and 8 voxels after byte 352. */
static void write_nifti_offset(const char *path, float vox_offset, size_t extra)
{
    int dims[8] = { 3, 2, 2, 2, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, DT_UINT8, 1);
    assert_non_null(nim);
    nifti_1_header h = nifti_convert_nim2nhdr(nim);
    memcpy(h.magic, "n+1", 4);
    h.vox_offset = vox_offset;
    unsigned char buf[352 + 8 + 16];
    memset(buf, 0, sizeof buf);
    memcpy(buf, &h, sizeof h);
    for (int i = 0; i < 8; i++)
        buf[352 + i] = (unsigned char)(10 + i);
    write_bytes(path, buf, 352 + 8 + extra);
    nifti_image_free(nim);
}

static void test_nifti_vox_offset(void **state)
{
    (void)state;
    char p[512];
    static const float bad[] = { 348, 0, -4, 351, 352.5f };
    for (size_t i = 0; i < SW_ARRAY_LEN(bad); i++) {
        tpath(p, sizeof p, "off.nii");
        write_nifti_offset(p, bad[i], 0);
        expect_fail(p, p, "vox_offset");
    }
    write_nifti_offset(p, NAN, 0);
    expect_fail(p, "vox_offset = nan", ">= 352");

    /* 352 is right: the first voxel is the byte at 352 */
    write_nifti_offset(p, 352, 0);
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(((const uint8_t *)v.data)[0], 10);
    assert_int_equal(((const uint8_t *)v.data)[7], 17);
    sw_volume_free(&v);

    /* bytes after the volume */
    write_nifti_offset(p, 352, 3);
    expect_fail(p, p, "trailing data");
}

/* A pair's magic ("ni1") in a .nii: nifticlib reads it as one file, so the
 * data follows the header here too. With vox_offset 0 (a pair's lower
 * bound) and dims that cover the whole file, the header's own bytes were
 * loaded as the voxels (found by fuzz_nifti). */
static void test_nifti_ni1_in_nii(void **state)
{
    (void)state;
    char p[512];
    int dims[8] = { 3, 360, 1, 1, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, DT_UINT8, 1);
    assert_non_null(nim);
    nifti_1_header h = nifti_convert_nim2nhdr(nim);
    nifti_image_free(nim);
    memcpy(h.magic, "ni1", 4);
    unsigned char buf[360];
    memset(buf, 7, sizeof buf);
    memset(buf + 348, 0, 4);        /* no extensions */
    tpath(p, sizeof p, "pair.nii");
    h.vox_offset = 0;
    memcpy(buf, &h, sizeof h);
    write_bytes(p, buf, sizeof buf);
    expect_fail(p, p, "vox_offset = 0");
    expect_fail(p, "ni1", ">= 352");

    /* from 352 on it is the file's data: 8 voxels */
    h.dim[1] = 8;
    h.vox_offset = 352;
    memcpy(buf, &h, sizeof h);
    write_bytes(p, buf, sizeof buf);
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.dim[0], 8);
    assert_int_equal(((const uint8_t *)v.data)[0], 7);
    sw_volume_free(&v);
}

/* Data files larger than the header says are refused, like shorter ones. */
static void test_trailing_data(void **state)
{
    (void)state;
    char p[512], r[512];
    unsigned char raw[65];
    memset(raw, 3, sizeof raw);
    tpath(r, sizeof r, "big.raw");
    write_bytes(r, raw, sizeof raw);
    tpath(p, sizeof p, "big.mhd");
    const char *h = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = big.raw\n";
    write_bytes(p, h, strlen(h));
    expect_fail(p, "big.raw", "trailing data");
    expect_fail(p, "DimSize = 4x4x4", "1 more");

    tpath(p, sizeof p, "big.nhdr");
    const char *h2 = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
                     "data file: big.raw\n";
    write_bytes(p, h2, strlen(h2));
    expect_fail(p, "big.raw", "trailing data");
    expect_fail(p, "sizes = 4x4x4", NULL);

    /* attached data: the same in one file */
    tpath(p, sizeof p, "big.mha");
    char mha[256 + sizeof raw];
    const char *h3 = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n";
    memcpy(mha, h3, strlen(h3));
    memcpy(mha + strlen(h3), raw, sizeof raw);
    write_bytes(p, mha, strlen(h3) + sizeof raw);
    expect_fail(p, p, "trailing data");
    write_bytes(p, mha, strlen(h3) + 64);      /* exactly right: loads */
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    sw_volume_free(&v);

    /* the data at the end of the file (HeaderSize = -1) never trails */
    tpath(p, sizeof p, "tail.mhd");
    const char *h4 = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nHeaderSize = -1\n"
                     "ElementDataFile = big.raw\n";
    write_bytes(p, h4, strlen(h4));
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    sw_volume_free(&v);
}

/* A data path may be absolute or climb with ../; the source shows where it
 * resolved to. */
static void test_resolved_data_path(void **state)
{
    (void)state;
    char p[512], r[512], real[PATH_MAX];
    unsigned char raw[8] = { 1, 2, 3, 4, 5, 6, 7, 8 };
    tpath(p, sizeof p, "hdr");
    assert_int_equal(mkdir(p, 0755), 0);
    tpath(p, sizeof p, "data");
    assert_int_equal(mkdir(p, 0755), 0);
    tpath(r, sizeof r, "data/v.raw");
    write_bytes(r, raw, sizeof raw);
    assert_non_null(realpath(r, real));
    static const char *const names[] = { "../data/v.raw", NULL };
    for (int k = 0; k < 2; k++) {
        char h[PATH_MAX + 128];
        snprintf(h, sizeof h, "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
                              "ElementDataFile = %s\n", names[k] ? names[k] : real);
        tpath(p, sizeof p, "hdr/v.mhd");
        write_bytes(p, h, strlen(h));
        sw_volume v;
        sw_error err = { { 0 }, 0 };
        assert_int_equal(sw_dataset_load(p, &v, &err), 0);
        char want[PATH_MAX + 16];
        snprintf(want, sizeof want, "(data: %s)", real);
        if (!strstr(v.source, want) || !strstr(v.source, p))
            fail_msg("source '%s' lacks '%s' or '%s'", v.source, p, want);
        sw_volume_free(&v);
    }
    snprintf(p, sizeof p, "%s/hdr/v.nhdr", tmpdir);
    const char *h2 = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
                     "data file: ../data/v.raw\n";
    write_bytes(p, h2, strlen(h2));
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_non_null(strstr(v.source, real));
    sw_volume_free(&v);
}

/* Header lines and data file names are refused when too long, never cut. */
static void test_long_header_lines(void **state)
{
    (void)state;
    char p[512];
    char h[8192];
    int n = snprintf(h, sizeof h, "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
                                  "ElementDataFile = ");
    memset(h + n, 'a', 3000);
    snprintf(h + n + 3000, sizeof h - (size_t)n - 3000, ".raw\n");
    tpath(p, sizeof p, "long.mhd");
    write_bytes(p, h, strlen(h));
    expect_fail(p, p, "line 4 is longer than");

    n = snprintf(h, sizeof h, "NRRD0004\ntype: uchar\n# ");
    memset(h + n, 'c', 2500);
    snprintf(h + n + 2500, sizeof h - (size_t)n - 2500, "\ndimension: 3\n");
    tpath(p, sizeof p, "long.nhdr");
    write_bytes(p, h, strlen(h));
    expect_fail(p, p, "line 3 is longer than");
}

/* A pattern with a gap is refused, naming the missing index and the count;
 * a tiny slice header claiming a huge image is refused before allocating. */
static void test_stack_gap_and_size(void **state)
{
    (void)state;
    char p[600];
    sw_error err = { { 0 }, 0 };
    uint8_t px[16] = { 0 };
    static const int idx[] = { 0, 1, 3, 4 };
    for (int i = 0; i < 4; i++) {
        snprintf(p, sizeof p, "%s/g%03d.png", tmpdir, idx[i]);
        assert_int_equal(sw_stack_write_slice(p, 4, 4, SW_VOX_U8, px, &err), 0);
    }
    snprintf(p, sizeof p, "%s/g%%03d.png", tmpdir);
    expect_fail(p, "a gap: 2 slices from index 0", "g002.png' (index 2) is missing");
    /* filled: all four and the one more load */
    char q[600];
    snprintf(q, sizeof q, "%s/g002.png", tmpdir);
    assert_int_equal(sw_stack_write_slice(q, 4, 4, SW_VOX_U8, px, &err), 0);
    sw_volume v;
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.dim[2], 5);
    assert_non_null(strstr(v.source, "(5 slices)"));
    sw_volume_free(&v);
}

static void test_slice_header_cap(void **state)
{
    (void)state;
    char p[600];
    tpath(p, sizeof p, "huge.pgm");
    write_bytes(p, "P5 65535 65535 255\n", 19);
    expect_fail_bounded(p, "65535x65535", "19 bytes");
}

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)
static const struct CMUnitTest tests[] = {
    T(test_den_truncated), T(test_den_wrong_header), T(test_nifti_bad_dims),
    T(test_dims_overflow), T(test_unknown_name), T(test_nan_float), T(test_bad_text_headers),
    T(test_bad_stack), T(test_endless_data), T(test_gzip_bomb), T(test_gzip_trailer),
    T(test_nifti_vox_offset), T(test_nifti_ni1_in_nii), T(test_trailing_data), T(test_resolved_data_path),
    T(test_long_header_lines), T(test_stack_gap_and_size), T(test_slice_header_cap),
};

SW_TEST_MAIN("badinput_datasets", tests)
