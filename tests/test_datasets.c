/* Loaders on files written here, the real brainsmall.den, generators,
 * resampler, catalog names, and the volume cache. */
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
    snprintf(tmpdir, sizeof tmpdir, "/tmp/sw-test-datasets-XXXXXX");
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

static void put16(unsigned char *h, size_t off, int v, int big)
{
    h[off + (big ? 1 : 0)] = (unsigned char)(v & 0xff);
    h[off + (big ? 0 : 1)] = (unsigned char)((v >> 8) & 0xff);
}

/* A .den as VolPack's write_den lays it out (examples/denfile.c). */
static void write_den(const char *path, int nx, int ny, int nz, const uint8_t *data, int big)
{
    size_t n = (size_t)nx * ny * nz;
    unsigned char *b = calloc(62 + n, 1);
    assert_non_null(b);
    put16(b, 0, 1, big);
    int len[3] = { nx, ny, nz };
    for (int g = 0; g < 9; g++)
        for (int a = 0; a < 3; a++) {
            int v = g % 3 == 0 ? 0 : g % 3 == 1 ? len[a] - 1 : len[a];
            put16(b, 2 + 6 * (size_t)g + 2 * (size_t)a, v, big);
        }
    uint32_t ml = (uint32_t)n;
    for (int k = 0; k < 4; k++)
        b[58 + k] = (unsigned char)(ml >> (big ? 8 * (3 - k) : 8 * k));
    memcpy(b + 62, data, n);
    write_bytes(path, b, 62 + n);
    free(b);
}

static void test_den(void **state)
{
    (void)state;
    uint8_t d[5 * 4 * 3];
    for (size_t i = 0; i < sizeof d; i++)
        d[i] = (uint8_t)(i * 7 + 1);
    for (int big = 0; big <= 1; big++) {
        char p[512];
        tpath(p, sizeof p, big ? "small-be.den" : "small.den");
        write_den(p, 5, 4, 3, d, big);
        sw_volume v;
        sw_error err = { 0 };
        assert_int_equal(sw_dataset_load(p, &v, &err), 0);
        assert_int_equal(v.dim[0], 5);
        assert_int_equal(v.dim[1], 4);
        assert_int_equal(v.dim[2], 3);
        assert_int_equal(v.type, SW_VOX_U8);
        assert_memory_equal(v.data, d, sizeof d);
        assert_true(v.range[0] == 0 && v.range[1] == 255);
        assert_true(v.spacing[0] == 1 && v.grad_scale == 1);
        assert_string_equal(v.name, big ? "small-be" : "small");
        uint64_t sum = v.checksum;
        sw_volume_update_checksum(&v);
        assert_true(sum == v.checksum && sum != 0);
        sw_volume_free(&v);
    }
}

static void write_nifti(const char *path, int nx, int ny, int nz, int dt, const void *data,
                        const float pix[3])
{
    int dims[8] = { 3, nx, ny, nz, 1, 1, 1, 1 };
    nifti_image *nim = nifti_make_new_nim(dims, dt, 0);
    assert_non_null(nim);
    nim->data = (void *)data;
    nim->pixdim[1] = nim->dx = pix[0];
    nim->pixdim[2] = nim->dy = pix[1];
    nim->pixdim[3] = nim->dz = pix[2];
    assert_int_equal(nifti_set_filenames(nim, path, 0, 1), 0);
    nifti_image_write(nim);
    nim->data = NULL;
    nifti_image_free(nim);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
}

static void test_nifti(void **state)
{
    (void)state;
    const float pix[3] = { 0.5f, 0.75f, 2.0f };
    char p[512];
    sw_volume v;
    sw_error err = { 0 };

    uint8_t u8[4 * 3 * 2];
    for (size_t i = 0; i < sizeof u8; i++)
        u8[i] = (uint8_t)(250 - i);
    tpath(p, sizeof p, "u8.nii.gz");
    write_nifti(p, 4, 3, 2, DT_UINT8, u8, pix);
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_U8);
    assert_int_equal(v.dim[0], 4);
    assert_int_equal(v.dim[2], 2);
    assert_memory_equal(v.data, u8, sizeof u8);
    assert_true(v.spacing[0] == 0.5 && v.spacing[1] == 0.75 && v.spacing[2] == 2.0);
    assert_string_equal(v.name, "u8");
    sw_volume_free(&v);

    /* int16 with negative values -> float, exactly. */
    int16_t i16[4 * 3 * 2];
    for (size_t i = 0; i < SW_ARRAY_LEN(i16); i++)
        i16[i] = (int16_t)(-1000 + 97 * (int)i);
    tpath(p, sizeof p, "i16.nii");
    write_nifti(p, 4, 3, 2, DT_INT16, i16, pix);
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_F32);
    for (size_t i = 0; i < SW_ARRAY_LEN(i16); i++)
        assert_true(((float *)v.data)[i] == (float)i16[i]);
    assert_true(v.range[0] == -1000 && v.range[1] == -1000 + 97 * 23);
    sw_volume_free(&v);

    /* int16 without negatives -> uint16. */
    for (size_t i = 0; i < SW_ARRAY_LEN(i16); i++)
        i16[i] = (int16_t)(1000 + 97 * (int)i);
    tpath(p, sizeof p, "i16pos.nii");
    write_nifti(p, 4, 3, 2, DT_INT16, i16, pix);
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_U16);
    for (size_t i = 0; i < SW_ARRAY_LEN(i16); i++)
        assert_int_equal(((uint16_t *)v.data)[i], i16[i]);
    sw_volume_free(&v);

    uint16_t u16[4 * 3 * 2];
    for (size_t i = 0; i < SW_ARRAY_LEN(u16); i++)
        u16[i] = (uint16_t)(60000 - 1000 * i);
    tpath(p, sizeof p, "u16.nii");
    write_nifti(p, 4, 3, 2, DT_UINT16, u16, pix);
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_U16);
    assert_memory_equal(v.data, u16, sizeof u16);
    sw_volume_free(&v);

    float f32[4 * 3 * 2];
    for (size_t i = 0; i < SW_ARRAY_LEN(f32); i++)
        f32[i] = (float)i * 0.25f - 2.0f;
    tpath(p, sizeof p, "f32.nii.gz");
    write_nifti(p, 4, 3, 2, DT_FLOAT32, f32, pix);
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_F32);
    assert_memory_equal(v.data, f32, sizeof f32);
    assert_true(v.range[0] == -2.0 && v.range[1] == 23 * 0.25 - 2.0);
    sw_volume_free(&v);
}

static void test_mhd(void **state)
{
    (void)state;
    char hdr[512], raw[512];
    /* uint16, big-endian, spacing, NDims 3. */
    uint8_t be[6 * 5 * 4 * 2];
    for (int i = 0; i < 6 * 5 * 4; i++) {
        int v = 300 * i + 7;
        be[2 * i] = (uint8_t)(v >> 8);
        be[2 * i + 1] = (uint8_t)v;
    }
    tpath(raw, sizeof raw, "vol.raw");
    write_bytes(raw, be, sizeof be);
    tpath(hdr, sizeof hdr, "vol.mhd");
    const char *h = "ObjectType = Image\nNDims = 3\nDimSize = 6 5 4\n"
                    "ElementSpacing = 0.9 0.9 1.5\nBinaryData = True\n"
                    "BinaryDataByteOrderMSB = True\nElementType = MET_USHORT\n"
                    "ElementDataFile = vol.raw\n";
    write_bytes(hdr, h, strlen(h));
    sw_volume v;
    sw_error err = { 0 };
    assert_int_equal(sw_dataset_load(hdr, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_U16);
    assert_int_equal(v.dim[0], 6);
    assert_int_equal(v.dim[1], 5);
    assert_int_equal(v.dim[2], 4);
    for (int i = 0; i < 6 * 5 * 4; i++)
        assert_int_equal(((uint16_t *)v.data)[i], 300 * i + 7);
    assert_true(v.spacing[0] == 0.9 && v.spacing[2] == 1.5);
    assert_true(v.range[0] == 7 && v.range[1] == 300 * 119 + 7);
    assert_string_equal(v.name, "vol");
    sw_volume_free(&v);

    /* float, LOCAL data in a .mha */
    tpath(hdr, sizeof hdr, "local.mha");
    const char *h2 = "NDims = 3\nDimSize = 2 2 2\nElementType = MET_FLOAT\n"
                     "ElementDataFile = LOCAL\n";
    float f[8] = { 1, 2, 3, 4, 5, 6, 7, 8.5f };
    unsigned char buf[256];
    memcpy(buf, h2, strlen(h2));
    memcpy(buf + strlen(h2), f, sizeof f);
    write_bytes(hdr, buf, strlen(h2) + sizeof f);
    assert_int_equal(sw_dataset_load(hdr, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_F32);
    assert_memory_equal(v.data, f, sizeof f);
    sw_volume_free(&v);
}

static void test_nrrd(void **state)
{
    (void)state;
    char hdr[512], raw[512];
    float f[3 * 2 * 2];
    for (int i = 0; i < 12; i++)
        f[i] = (float)i / 3.0f;
    tpath(raw, sizeof raw, "f.raw");
    write_bytes(raw, f, sizeof f);
    tpath(hdr, sizeof hdr, "f.nhdr");
    const char *h = "NRRD0004\n# comment\ntype: float\ndimension: 3\nsizes: 3 2 2\n"
                    "spacings: 0.5 0.5 3\nendian: little\nencoding: raw\nkey:=value\n"
                    "data file: f.raw\n";
    write_bytes(hdr, h, strlen(h));
    sw_volume v;
    sw_error err = { 0 };
    assert_int_equal(sw_dataset_load(hdr, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_F32);
    assert_int_equal(v.dim[0], 3);
    assert_int_equal(v.dim[2], 2);
    assert_memory_equal(v.data, f, sizeof f);
    assert_true(v.spacing[0] == 0.5 && v.spacing[2] == 3);
    sw_volume_free(&v);

    /* attached uint8 with space directions */
    tpath(hdr, sizeof hdr, "a.nrrd");
    const char *h2 = "NRRD0005\ntype: uchar\ndimension: 3\nsizes: 2 2 1\n"
                     "space directions: (2,0,0) (0,0,1.5) (0,1,0)\nencoding: raw\n\n";
    unsigned char buf[256];
    memcpy(buf, h2, strlen(h2));
    const uint8_t d[4] = { 9, 8, 7, 6 };
    memcpy(buf + strlen(h2), d, 4);
    write_bytes(hdr, buf, strlen(h2) + 4);
    assert_int_equal(sw_dataset_load(hdr, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_U8);
    assert_memory_equal(v.data, d, 4);
    assert_true(v.spacing[0] == 2 && v.spacing[1] == 1.5 && v.spacing[2] == 1);
    sw_volume_free(&v);
}

static void test_stack(void **state)
{
    (void)state;
    char dir[512], p[600];
    tpath(dir, sizeof dir, "slices");
    assert_int_equal(mkdir(dir, 0755), 0);
    uint8_t px[3][7 * 5];
    sw_error err = { 0 };
    for (int k = 0; k < 3; k++) {
        for (int i = 0; i < 7 * 5; i++)
            px[k][i] = (uint8_t)(k * 80 + i);
        snprintf(p, sizeof p, "%s/img%03d.png", dir, k + 1);
        assert_int_equal(sw_stack_write_slice(p, 7, 5, SW_VOX_U8, px[k], &err), 0);
    }
    /* a file that is not a slice must be ignored by the directory loader */
    snprintf(p, sizeof p, "%s/README.txt", dir);
    write_bytes(p, "x", 1);
    sw_volume v;
    assert_int_equal(sw_dataset_load(dir, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_U8);
    assert_int_equal(v.dim[0], 7);
    assert_int_equal(v.dim[1], 5);
    assert_int_equal(v.dim[2], 3);
    assert_memory_equal(v.data, px, sizeof px);
    uint64_t sum = v.checksum;
    sw_volume_free(&v);

    snprintf(p, sizeof p, "%s/img%%03d.png", dir);
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.dim[2], 3);
    assert_true(v.checksum == sum);
    sw_volume_free(&v);

    /* 16-bit slices keep all 16 bits */
    uint16_t w[2][4 * 4];
    for (int k = 0; k < 2; k++) {
        for (int i = 0; i < 16; i++)
            w[k][i] = (uint16_t)(k * 30000 + i * 1111);
        snprintf(p, sizeof p, "%s/w%d.png", tmpdir, k);
        assert_int_equal(sw_stack_write_slice(p, 4, 4, SW_VOX_U16, w[k], &err), 0);
    }
    snprintf(p, sizeof p, "%s/w%%d.png", tmpdir);
    assert_int_equal(sw_dataset_load(p, &v, &err), 0);
    assert_int_equal(v.type, SW_VOX_U16);
    assert_int_equal(v.dim[2], 2);
    assert_memory_equal(v.data, w, sizeof w);
    assert_true(v.range[0] == 0 && v.range[1] == 30000 + 15 * 1111);
    sw_volume_free(&v);
}

static void test_brain128(void **state)
{
    (void)state;
    sw_volume a, b;
    sw_error err = { 0 };
    int rc = sw_dataset_load("mri-brain-128", &a, &err);
    if (rc != 0)
        fail_msg("%s", err.msg);
    assert_int_equal(a.dim[0], 128);
    assert_int_equal(a.dim[1], 128);
    assert_int_equal(a.dim[2], 84);
    assert_int_equal(a.type, SW_VOX_U8);
    assert_string_equal(a.name, "mri-brain-128");
    assert_non_null(strstr(a.source, "brainsmall.den"));
    assert_non_null(strstr(a.source, "libvolpack1-dev"));
    size_t nz = 0;
    for (size_t i = 0; i < sw_volume_voxels(&a); i++)
        nz += ((uint8_t *)a.data)[i] != 0;
    assert_true(nz > sw_volume_voxels(&a) / 10);     /* a head, not an empty box */
    assert_int_equal(sw_dataset_load("mri-brain-128", &b, &err), 0);
    assert_true(a.checksum == b.checksum);
    sw_volume_free(&a);
    sw_volume_free(&b);
}

static uint16_t at16(const sw_volume *v, int x, int y, int z)
{
    return ((uint16_t *)v->data)[x + (size_t)v->dim[0] * (y + (size_t)v->dim[1] * z)];
}

static void test_phantom(void **state)
{
    (void)state;
    sw_volume v;
    sw_error err = { 0 };
    int n = 65;
    int dim[3] = { n, n, n };
    assert_int_equal(sw_gen_phantom(&v, dim, &err), 0);
    assert_int_equal(v.type, SW_VOX_U16);
    assert_true(v.range[0] == 0 && v.range[1] == 2000);
    /* The skull's support is symmetric under every axis flip; inside, values
     * are CT-like densities. */
    size_t nonzero = 0;
    for (int z = 0; z < n; z++)
        for (int y = 0; y < n; y++)
            for (int x = 0; x < n; x++) {
                uint16_t s = at16(&v, x, y, z);
                assert_true(s == 0 || (s >= 960 && s <= 2060));
                int on = s != 0;
                nonzero += (size_t)on;
                assert_int_equal(on, at16(&v, n - 1 - x, y, z) != 0);
                assert_int_equal(on, at16(&v, x, n - 1 - y, z) != 0);
                assert_int_equal(on, at16(&v, x, y, n - 1 - z) != 0);
            }
    /* volume of the outer ellipsoid, 4/3 pi abc of the [-1,1]^3 cube's 8 */
    double frac = 4.0 / 3.0 * M_PI * 0.69 * 0.92 * 0.9 / 8.0;
    assert_true(fabs((double)nonzero / (n * n * n) - frac) < 0.01);
    assert_int_equal(at16(&v, 32, 32, 32), 1020);    /* brain at the centre */
    assert_int_equal(at16(&v, 54, 32, 32), 2000);    /* skull on the x axis */
    assert_int_equal(at16(&v, 10, 32, 32), 2000);    /* and its mirror */
    assert_int_equal(at16(&v, 0, 32, 32), 0);        /* air */
    sw_volume_free(&v);

    assert_int_equal(sw_dataset_load("phantom-ct-128", &v, &err), 0);
    assert_int_equal(v.dim[0], 128);
    assert_int_equal(v.dim[2], 128);
    assert_string_equal(v.name, "phantom-ct-128");
    sw_volume_free(&v);
    assert_int_equal(sw_dataset_load("phantom-ct-40x50x30", &v, &err), 0);
    assert_int_equal(v.dim[1], 50);
    sw_volume_free(&v);
}

static int u8at(const sw_volume *v, int x, int y, int z)
{
    if (x < 0 || y < 0 || z < 0 || x >= v->dim[0] || y >= v->dim[1] || z >= v->dim[2])
        return 0;
    return ((uint8_t *)v->data)[x + (size_t)v->dim[0] * (y + (size_t)v->dim[1] * z)];
}

/* Gradient magnitude as the classifier computes it: central differences,
 * half the difference of the two neighbours. */
static double grad(const sw_volume *v, int x, int y, int z)
{
    double gx = (u8at(v, x + 1, y, z) - u8at(v, x - 1, y, z)) / 2.0;
    double gy = (u8at(v, x, y + 1, z) - u8at(v, x, y - 1, z)) / 2.0;
    double gz = (u8at(v, x, y, z + 1) - u8at(v, x, y, z - 1)) / 2.0;
    return sqrt(gx * gx + gy * gy + gz * gz);
}

/* Default ramps: density 0->0, 24->1; gradient 5->0, 20->1. */
static int opaque(const sw_volume *v, int x, int y, int z)
{
    return u8at(v, x, y, z) >= 24 && grad(v, x, y, z) >= 20;
}

static int transparent(const sw_volume *v, int x, int y, int z)
{
    return u8at(v, x, y, z) == 0 || grad(v, x, y, z) <= 5;
}

static void test_hard_cases(void **state)
{
    (void)state;
    sw_volume v;
    sw_error err = { 0 };
    size_t n;

    assert_int_equal(sw_dataset_load("empty-16", &v, &err), 0);
    n = sw_volume_voxels(&v);
    assert_int_equal(n, 16 * 16 * 16);
    for (size_t i = 0; i < n; i++)
        assert_int_equal(((uint8_t *)v.data)[i], 0);
    assert_string_equal(v.name, "empty-16");
    sw_volume_free(&v);

    assert_int_equal(sw_dataset_load("solid-8x4x2", &v, &err), 0);
    assert_int_equal(v.dim[0], 8);
    assert_int_equal(v.dim[1], 4);
    assert_int_equal(v.dim[2], 2);
    for (size_t i = 0; i < sw_volume_voxels(&v); i++)
        assert_int_equal(((uint8_t *)v.data)[i], SW_GEN_ON);
    assert_true(opaque(&v, 0, 0, 0));               /* faces have gradient */
    sw_volume_free(&v);

    assert_int_equal(sw_dataset_load("voxel-9", &v, &err), 0);
    size_t on = 0;
    for (size_t i = 0; i < sw_volume_voxels(&v); i++)
        on += ((uint8_t *)v.data)[i] != 0;
    assert_int_equal(on, 1);
    assert_int_equal(u8at(&v, 4, 4, 4), SW_GEN_ON);
    sw_volume_free(&v);
    assert_int_equal(sw_dataset_load("voxel-1x1x1", &v, &err), 0);
    assert_int_equal(sw_volume_voxels(&v), 1);
    assert_int_equal(u8at(&v, 0, 0, 0), SW_GEN_ON);
    sw_volume_free(&v);

    /* checker: every interior voxel alternates opaque / transparent along
     * every axis under the default classification. */
    assert_int_equal(sw_dataset_load("checker-12", &v, &err), 0);
    for (int z = 1; z < 11; z++)
        for (int y = 1; y < 11; y++)
            for (int x = 1; x < 11; x++) {
                if ((x + y + z) % 2 == 0) {
                    assert_int_equal(u8at(&v, x, y, z), SW_GEN_ON);
                    assert_true(opaque(&v, x, y, z));
                } else {
                    assert_true(transparent(&v, x, y, z));
                }
            }
    sw_volume_free(&v);
    assert_int_equal(sw_dataset_load("checker-1x32x1", &v, &err), 0);
    assert_int_equal(v.dim[1], 32);
    assert_int_equal(u8at(&v, 0, 0, 0), SW_GEN_ON);
    assert_int_equal(u8at(&v, 0, 1, 0), 0);
    sw_volume_free(&v);

    assert_int_equal(sw_dataset_load("slab-64x64x3", &v, &err), 0);
    assert_int_equal(v.dim[2], 3);
    for (size_t i = 0; i < sw_volume_voxels(&v); i++)
        assert_int_equal(((uint8_t *)v.data)[i], SW_GEN_ON);
    sw_volume_free(&v);
    assert_int_equal(sw_dataset_load("slab-16", &v, &err), 0);
    for (int z = 0; z < 16; z++)
        assert_int_equal(u8at(&v, 5, 5, z), z >= 8 && z <= 10 ? SW_GEN_ON : 0);
    assert_true(opaque(&v, 5, 5, 8) && opaque(&v, 5, 5, 10));
    assert_true(transparent(&v, 5, 5, 9));
    sw_volume_free(&v);

    /* shell: along the x axis through the centre, three 2-voxel walls of
     * 16, 20 and 200 (outside in), empty between them and at the centre;
     * the same along y and z (a sphere in a cube); translucent, translucent,
     * opaque walls under the default ramps */
    assert_int_equal(sw_dataset_load("shell-64", &v, &err), 0);
    for (int a = 0; a < 3; a++) {
        int walls = 0, last = 0, seen[3] = { 0, 0, 0 };
        for (int i = 0; i < 64; i++) {
            const int q[3] = { a == 0 ? i : 32, a == 1 ? i : 32, a == 2 ? i : 32 };
            const int val = u8at(&v, q[0], q[1], q[2]);
            assert_true(val == 0 || val == 16 || val == 20 || val == SW_GEN_ON);
            walls += val != 0 && last == 0;
            seen[0] += val == 16;
            seen[1] += val == 20;
            seen[2] += val == SW_GEN_ON;
            last = val;
        }
        assert_int_equal(walls, 6);   /* three shells, crossed twice */
        for (int k = 0; k < 3; k++)
            assert_true(seen[k] >= 2 * 2 && seen[k] <= 2 * 3);
    }
    assert_int_equal(u8at(&v, 32, 32, 32), 0);
    {
        int outer = 0;   /* the outer wall on the +x axis: translucent, not transparent */
        while (u8at(&v, 63 - outer, 32, 32) == 0)
            outer++;
        assert_int_equal(u8at(&v, 63 - outer, 32, 32), 16);
        assert_false(transparent(&v, 63 - outer, 32, 32));
        assert_false(opaque(&v, 63 - outer, 32, 32));
    }
    sw_volume_free(&v);

    sw_volume w;
    assert_int_equal(sw_dataset_load("noise-32", &v, &err), 0);
    assert_int_equal(sw_dataset_load("noise-32", &w, &err), 0);
    assert_true(v.checksum == w.checksum);
    double mean = 0;
    for (size_t i = 0; i < sw_volume_voxels(&v); i++)
        mean += ((uint8_t *)v.data)[i];
    mean /= (double)sw_volume_voxels(&v);
    assert_true(fabs(mean - 127.5) < 2);
    sw_volume_free(&w);
    int d32[3] = { 32, 32, 32 };
    assert_int_equal(sw_gen_noise(&w, d32, 12345, &err), 0);
    assert_true(v.checksum != w.checksum);
    sw_volume_free(&v);
    sw_volume_free(&w);
}

static void test_resample(void **state)
{
    (void)state;
    sw_volume in, out;
    sw_error err = { 0 };
    int dim[3] = { 6, 5, 4 };
    assert_int_equal(sw_volume_alloc(&in, dim, SW_VOX_U16, &err), 0);
    uint16_t *d = in.data;
    for (int z = 0; z < 4; z++)
        for (int y = 0; y < 5; y++)
            for (int x = 0; x < 6; x++)
                d[x + 6 * (y + 5 * z)] = (uint16_t)(6 * x + 10 * y + 14 * z + 3);
    in.spacing[0] = 1.0;
    in.spacing[1] = 2.0;
    in.spacing[2] = 4.0;
    in.grad_scale = 1.0;
    const double f2[3] = { 2, 2, 2 };
    assert_int_equal(sw_resample(&in, f2, &out, &err), 0);
    assert_int_equal(out.dim[0], 12);
    assert_int_equal(out.dim[1], 10);
    assert_int_equal(out.dim[2], 8);
    assert_true(out.grad_scale == 2.0);
    assert_true(out.spacing[0] == 0.5 && out.spacing[1] == 1.0 && out.spacing[2] == 2.0);
    uint16_t *o = out.data;
    /* a linear ramp is reproduced exactly wherever the sample lies inside
     * the input (j/2 <= n-1); input samples land on even outputs */
    for (int z = 0; z <= 6; z++)
        for (int y = 0; y <= 8; y++)
            for (int x = 0; x <= 10; x++)
                assert_int_equal(o[x + 12 * (y + 10 * z)], 3 * x + 5 * y + 7 * z + 3);
    for (int z = 0; z < 4; z++)
        for (int y = 0; y < 5; y++)
            for (int x = 0; x < 6; x++)
                assert_int_equal(o[2 * x + 12 * (2 * y + 10 * 2 * z)], d[x + 6 * (y + 5 * z)]);
    /* past the last input sample: clamped to it */
    assert_int_equal(o[11], o[10]);
    sw_volume out2;
    assert_int_equal(sw_resample(&out, f2, &out2, &err), 0);
    assert_true(out2.grad_scale == 4.0);
    sw_volume_free(&out2);
    sw_volume_free(&out);

    const double half[3] = { 0.5, 0.5, 1 };
    assert_int_equal(sw_resample(&in, half, &out, &err), 0);
    assert_int_equal(out.dim[0], 3);
    assert_int_equal(out.dim[1], 3);     /* round(2.5) */
    assert_int_equal(out.dim[2], 4);
    assert_true(fabs(out.grad_scale - cbrt(0.25)) < 1e-12);
    assert_int_equal(((uint16_t *)out.data)[1], d[2]);
    sw_volume_free(&out);

    const double bad[3] = { 2, 0, 2 };
    assert_int_equal(sw_resample(&in, bad, &out, &err), -1);
    assert_non_null(strstr(err.msg, "factor y"));
    assert_null(out.data);
    sw_volume_free(&in);
}

static void test_cache(void **state)
{
    (void)state;
    sw_volume a, b;
    sw_error err = { 0 };
    char path[4096];
    /* noise is cached once a dimension reaches 256: a small one that is */
    const char *name = "noise-256x4x3";
    assert_int_equal(sw_dataset_cache_state(name, path, sizeof path, &err), SW_CACHE_MISS);
    assert_non_null(strstr(path, tmpdir));
    assert_non_null(strstr(path, "/volumes/noise-256x4x3-"));
    assert_int_equal(sw_dataset_load(name, &a, &err), 0);
    assert_int_equal(sw_dataset_cache_state(name, NULL, 0, &err), SW_CACHE_HIT);
    assert_int_equal(sw_dataset_load(name, &b, &err), 0);
    assert_true(a.checksum == b.checksum);
    assert_string_equal(b.name, name);
    sw_volume_free(&b);

    /* wrong key: refused */
    assert_int_equal(sw_volume_cache_read(path, 1234, &b, &err), -1);
    assert_non_null(strstr(err.msg, "key"));
    assert_null(b.data);

    /* flip one voxel byte: the data checksum catches it, the load
     * regenerates the right volume and rewrites a valid file */
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    FILE *f = fopen(path, "r+b");
    assert_non_null(f);
    fseek(f, (long)st.st_size - 100, SEEK_SET);
    int c = fgetc(f);
    fseek(f, (long)st.st_size - 100, SEEK_SET);
    fputc(c ^ 0x5a, f);
    fclose(f);
    assert_int_equal(sw_dataset_load(name, &b, &err), 0);
    assert_true(a.checksum == b.checksum);
    sw_volume_free(&b);
    /* rewritten: byte back to the generated value */
    f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, (long)st.st_size - 100, SEEK_SET);
    assert_int_equal(fgetc(f), c);
    fclose(f);

    /* truncated file: rejected on size, regenerated */
    assert_int_equal(truncate(path, st.st_size - 10), 0);
    assert_int_equal(sw_dataset_load(name, &b, &err), 0);
    assert_true(a.checksum == b.checksum);
    sw_volume_free(&b);
    struct stat st2;
    assert_int_equal(stat(path, &st2), 0);
    assert_int_equal(st2.st_size, st.st_size);

    /* garbage header */
    f = fopen(path, "r+b");
    assert_non_null(f);
    fputs("NOTAVOL!", f);
    fclose(f);
    assert_int_equal(sw_dataset_load(name, &b, &err), 0);
    assert_true(a.checksum == b.checksum);
    sw_volume_free(&b);
    sw_volume_free(&a);

    /* resampled catalog entry: built once, then read back identical */
    assert_int_equal(sw_dataset_cache_state("mri-brain-256", NULL, 0, &err), SW_CACHE_MISS);
    assert_int_equal(sw_dataset_load("mri-brain-256", &a, &err), 0);
    assert_int_equal(a.dim[0], 256);
    assert_int_equal(a.dim[1], 256);
    assert_int_equal(a.dim[2], 168);
    assert_true(a.grad_scale == 2.0);
    assert_string_equal(a.name, "mri-brain-256");
    assert_int_equal(sw_dataset_cache_state("mri-brain-256", NULL, 0, &err), SW_CACHE_HIT);
    assert_int_equal(sw_dataset_load("mri-brain-256", &b, &err), 0);
    assert_true(a.checksum == b.checksum);
    assert_true(b.grad_scale == 2.0 && b.spacing[0] == 0.5);
    sw_volume_free(&a);
    sw_volume_free(&b);
}

static int count_entry(const sw_dataset_entry *e, void *ctx)
{
    (void)e;
    (*(int *)ctx)++;
    return 0;
}

static void test_catalog(void **state)
{
    (void)state;
    int n = 0;
    assert_int_equal(sw_dataset_list(count_entry, &n), 0);
    assert_int_equal((size_t)n, sw_dataset_count());
    static const char *const names[] = { "mri-brain-128", "mri-brain-256", "mri-brain-512",
                                         "mri-brain-640", "colin27", "colin27-hires",
                                         "phantom-ct-128", "phantom-ct-256", "phantom-ct-511" };
    for (size_t i = 0; i < SW_ARRAY_LEN(names); i++) {
        const sw_dataset_entry *e;
        int dim[3];
        sw_error err = { 0 };
        assert_int_equal(sw_dataset_find(names[i], &e, dim, &err), 1);
        assert_string_equal(e->name, names[i]);
        assert_true(dim[0] > 0 && e->description && e->origin);
    }
    const sw_dataset_entry *e;
    int dim[3];
    sw_error err = { 0 };
    assert_int_equal(sw_dataset_find("mri-brain-640", &e, dim, &err), 1);
    assert_int_equal(dim[0], 640);
    assert_int_equal(dim[2], 420);
    assert_int_equal(e->factor, 5);
    assert_int_equal(sw_dataset_find("slab-64x64x3", &e, dim, &err), 1);
    assert_int_equal(dim[2], 3);
    assert_int_equal(sw_dataset_find("not-a-dataset", &e, dim, &err), 0);

    sw_volume v;
    assert_int_equal(sw_dataset_load("colin27", &v, &err), 0);
    assert_int_equal(v.dim[0], 181);
    assert_int_equal(v.dim[1], 217);
    assert_int_equal(v.dim[2], 181);
    assert_true(v.spacing[0] == 1.0);
    sw_volume_free(&v);
}

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)
static const struct CMUnitTest tests[] = {
    T(test_den), T(test_nifti), T(test_mhd), T(test_nrrd), T(test_stack), T(test_brain128),
    T(test_phantom), T(test_hard_cases), T(test_resample), T(test_cache), T(test_catalog),
};

SW_TEST_MAIN("datasets", tests)
