/* Bad input to the dataset loaders: each case fails with -1, leaves the
 * volume empty, and says which file/name and why. */
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nifti1_io.h>

#include "sw_test.h"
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

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)
static const struct CMUnitTest tests[] = {
    T(test_den_truncated), T(test_den_wrong_header), T(test_nifti_bad_dims),
    T(test_dims_overflow), T(test_unknown_name), T(test_nan_float), T(test_bad_text_headers),
    T(test_bad_stack),
};

SW_TEST_MAIN("badinput_datasets", tests)
