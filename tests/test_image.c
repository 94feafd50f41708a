/* Tests for harness/sw_image: EXR/PNG round trips, atomic writes, compare,
 * checksum, contact sheet. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sw_test.h"

#include "sw_image.h"
#include "sw_oiio.h"

typedef struct fixture {
    char dir[256];
} fixture;

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    if (!f)
        return -1;
    snprintf(f->dir, sizeof f->dir, "/tmp/sw-test-image-XXXXXX");
    if (!mkdtemp(f->dir)) {
        free(f);
        return -1;
    }
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    DIR *d = opendir(f->dir);
    if (d) {
        struct dirent *e;
        char p[512];
        while ((e = readdir(d))) {
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
                continue;
            snprintf(p, sizeof p, "%s/%s", f->dir, e->d_name);
            if (remove(p) != 0)
                rmdir(p);
        }
        closedir(d);
    }
    rmdir(f->dir);
    free(f);
    return 0;
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    if (!d)
        return -1;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
            n++;
    closedir(d);
    return n;
}

/* A premultiplied image with smooth gradients and a varying alpha. */
static void make_gradient(sw_image *img, int w, int h)
{
    sw_error err;
    assert_int_equal(sw_image_alloc(img, w, h, &err), 0);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float *p = sw_image_px(img, x, y);
            float a = 0.05f + 0.95f * (float)x / (float)(w - 1);
            p[0] = a * (float)y / (float)(h - 1);
            p[1] = a * 0.5f * (float)(x + y) / (float)(w + h - 2);
            p[2] = a * (1.0f - (float)y / (float)(h - 1));
            p[3] = a;
        }
}

static void exr_roundtrip_is_bit_exact(void **state)
{
    fixture *f = *state;
    sw_image a, b;
    sw_error err;
    char path[512];
    /* 37 rows cross ZIP's 16-line chunks; values outside [0,1], denormals,
     * negative zero and odd fractions all have to survive. */
    assert_int_equal(sw_image_alloc(&a, 29, 37, &err), 0);
    uint32_t seed = 12345;
    for (size_t i = 0; i < (size_t)29 * 37 * 4; i++) {
        seed = seed * 1664525u + 1013904223u;
        a.rgba[i] = ((float)(seed >> 8) / (float)(1 << 24)) * 3.0f - 1.0f;
    }
    a.rgba[0] = 1e-40f;
    a.rgba[1] = -0.0f;
    a.rgba[2] = 65504.5f;
    snprintf(path, sizeof path, "%s/a.exr", f->dir);
    assert_int_equal(sw_image_write(path, &a, &err), 0);
    assert_int_equal(sw_image_read(path, &b, &err), 0);
    assert_int_equal(b.width, 29);
    assert_int_equal(b.height, 37);
    assert_memory_equal(a.rgba, b.rgba, (size_t)29 * 37 * 4 * sizeof(float));
    assert_true(sw_image_checksum(&a) == sw_image_checksum(&b));
    /* Only the final file remains: the temporary was renamed. */
    assert_int_equal(count_entries(f->dir), 1);
    sw_image_free(&a);
    sw_image_free(&b);
}

static void exr_is_readable_by_openimageio(void **state)
{
    fixture *f = *state;
    sw_image a;
    sw_error err;
    char path[512];
    make_gradient(&a, 20, 18);
    snprintf(path, sizeof path, "%s/g.exr", f->dir);
    assert_int_equal(sw_image_write(path, &a, &err), 0);
    int w, h, nch, unassoc;
    float *px;
    assert_int_equal(sw_oiio_read(path, &w, &h, &nch, &unassoc, &px, &err), 0);
    assert_int_equal(w, 20);
    assert_int_equal(h, 18);
    assert_int_equal(nch, 4);
    assert_int_equal(unassoc, 0);
    assert_memory_equal(px, a.rgba, (size_t)20 * 18 * 4 * sizeof(float));
    sw_free(px);
    sw_image_free(&a);
}

static void png_roundtrip_within_one_level(void **state)
{
    fixture *f = *state;
    sw_image a, b;
    sw_error err;
    sw_image_diff d;
    char path[512];
    make_gradient(&a, 64, 40);
    snprintf(path, sizeof path, "%s/g.png", f->dir);
    assert_int_equal(sw_image_write(path, &a, &err), 0);
    assert_int_equal(sw_image_read(path, &b, &err), 0);
    assert_int_equal(b.width, 64);
    assert_int_equal(b.height, 40);
    assert_int_equal(sw_image_compare(&a, &b, 1.0 / 255.0, &d, &err), 0);
    assert_true(d.max_abs <= 1.0 / 255.0 + 1e-6);
    assert_true(d.max_abs > 0.0); /* 8 bits cannot hold these exactly */
    assert_true(d.psnr_db > 48.0);
    double amax = 0.0;
    for (size_t i = 0; i < (size_t)64 * 40; i++)
        amax = fmax(amax, fabs(a.rgba[i * 4 + 3] - b.rgba[i * 4 + 3]));
    assert_true(amax <= 0.5 / 255.0 + 1e-6);
    sw_image_free(&a);
    sw_image_free(&b);
}

static void png_opaque_image_is_rgb(void **state)
{
    fixture *f = *state;
    sw_image a;
    sw_error err;
    char path[512];
    assert_int_equal(sw_image_alloc(&a, 8, 4, &err), 0);
    for (size_t i = 0; i < 32; i++) {
        a.rgba[i * 4 + 0] = (float)i / 31.0f;
        a.rgba[i * 4 + 3] = 1.0f;
    }
    snprintf(path, sizeof path, "%s/o.png", f->dir);
    assert_int_equal(sw_image_write(path, &a, &err), 0);
    int w, h, nch, unassoc;
    float *px;
    assert_int_equal(sw_oiio_read(path, &w, &h, &nch, &unassoc, &px, &err), 0);
    assert_int_equal(nch, 3);
    assert_float_equal(px[31 * 3], 1.0f, 1e-6);
    assert_float_equal(px[16 * 3], roundf(16.0f / 31.0f * 255.0f) / 255.0f, 1e-6);
    sw_free(px);
    sw_image_free(&a);
}

static void compare_known_offset(void **state)
{
    (void)state;
    sw_image a, b;
    sw_error err;
    sw_image_diff d;
    make_gradient(&a, 16, 16);
    make_gradient(&b, 16, 16);
    assert_int_equal(sw_image_compare(&a, &b, 0.0, &d, &err), 0);
    assert_true(isinf(d.psnr_db) && d.psnr_db > 0);
    assert_true(d.rmse == 0.0 && d.max_abs == 0.0 && d.frac_over == 0.0);

    /* +0.1 on every colour sample: rmse 0.1, PSNR exactly 20 dB; alpha
     * differences are not counted. */
    for (size_t i = 0; i < 256; i++) {
        for (int c = 0; c < 3; c++)
            b.rgba[i * 4 + c] += 0.1f;
        b.rgba[i * 4 + 3] = 0.0f;
    }
    assert_int_equal(sw_image_compare(&a, &b, 0.05, &d, &err), 0);
    assert_float_equal(d.rmse, 0.1, 1e-6);
    assert_float_equal(d.psnr_db, 20.0, 1e-4);
    assert_float_equal(d.max_abs, 0.1, 1e-6);
    assert_float_equal(d.frac_over, 1.0, 1e-12);
    assert_int_equal(sw_image_compare(&a, &b, 0.2, &d, &err), 0);
    assert_float_equal(d.frac_over, 0.0, 1e-12);

    /* One pixel of 256 off by 0.5 in one channel. */
    sw_image_free(&b);
    make_gradient(&b, 16, 16);
    sw_image_px(&b, 3, 5)[1] += 0.5f;
    assert_int_equal(sw_image_compare(&a, &b, 1.0 / 255.0, &d, &err), 0);
    assert_float_equal(d.frac_over, 1.0 / 256.0, 1e-12);
    assert_float_equal(d.max_abs, 0.5, 1e-6);
    assert_float_equal(d.rmse, sqrt(0.25 / (3.0 * 256.0)), 1e-6);
    sw_image_free(&a);
    sw_image_free(&b);
}

static void compare_rejects_mismatch_and_nan(void **state)
{
    (void)state;
    sw_image a, b;
    sw_error err;
    sw_image_diff d;
    make_gradient(&a, 16, 16);
    make_gradient(&b, 16, 15);
    assert_int_equal(sw_image_compare(&a, &b, 0.0, &d, &err), -1);
    assert_non_null(strstr(err.msg, "16x16 and 16x15"));
    sw_image_free(&b);
    make_gradient(&b, 16, 16);
    sw_image_px(&b, 7, 2)[0] = NAN;
    assert_int_equal(sw_image_compare(&a, &b, 0.0, &d, &err), -1);
    assert_non_null(strstr(err.msg, "(7, 2)"));
    sw_image_free(&a);
    sw_image_free(&b);
}

static void failed_writes_leave_nothing(void **state)
{
    fixture *f = *state;
    sw_image a;
    sw_error err;
    char path[512];
    make_gradient(&a, 8, 8);
    const char *exts[] = { "exr", "png" };
    for (int i = 0; i < 2; i++) {
        snprintf(path, sizeof path, "%s/missing/dir/x.%s", f->dir, exts[i]);
        assert_int_equal(sw_image_write(path, &a, &err), -1);
        assert_int_equal(err.usage, 0);
        assert_non_null(strstr(err.msg, path));
        assert_int_equal(access(path, F_OK), -1);
        /* The target is a directory: the data is written, the rename fails,
         * and the temporary must be gone too. */
        snprintf(path, sizeof path, "%s/isdir.%s", f->dir, exts[i]);
        assert_int_equal(mkdir(path, 0755), 0);
        assert_int_equal(sw_image_write(path, &a, &err), -1);
        assert_non_null(strstr(err.msg, "rename"));
        assert_int_equal(count_entries(f->dir), i + 1);
    }
    sw_image_free(&a);
}

static void unknown_extension_is_usage_error(void **state)
{
    fixture *f = *state;
    sw_image a;
    sw_error err;
    char path[512];
    make_gradient(&a, 4, 4);
    const char *names[] = { "x.tiff", "x", "x.exr.bak", "dir.png/x" };
    for (size_t i = 0; i < SW_ARRAY_LEN(names); i++) {
        snprintf(path, sizeof path, "%s/%s", f->dir, names[i]);
        err.usage = 0;
        assert_int_equal(sw_image_write(path, &a, &err), -1);
        assert_int_equal(err.usage, 1);
        assert_non_null(strstr(err.msg, "extension"));
    }
    assert_int_equal(count_entries(f->dir), 0);
    /* Upper case is the same format. */
    snprintf(path, sizeof path, "%s/X.EXR", f->dir);
    assert_int_equal(sw_image_write(path, &a, &err), 0);
    sw_image_free(&a);
}

static void read_errors_name_the_file(void **state)
{
    fixture *f = *state;
    sw_image b;
    sw_error err;
    char path[512];
    snprintf(path, sizeof path, "%s/none.exr", f->dir);
    assert_int_equal(sw_image_read(path, &b, &err), -1);
    assert_non_null(strstr(err.msg, path));
    assert_null(b.rgba);
    snprintf(path, sizeof path, "%s/junk.exr", f->dir);
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fputs("this is not an OpenEXR file, it only says so\n", fp);
    fclose(fp);
    assert_int_equal(sw_image_read(path, &b, &err), -1);
    assert_non_null(strstr(err.msg, path));
    snprintf(path, sizeof path, "%s/junk.png", f->dir);
    fp = fopen(path, "w");
    assert_non_null(fp);
    /* Not a truncated PNG: OpenImageIO 2.4's libpng error path (longjmp)
     * leaks a string, which would fail the sanitizer build. */
    fputs("not a PNG file at all", fp);
    fclose(fp);
    assert_int_equal(sw_image_read(path, &b, &err), -1);
    assert_non_null(strstr(err.msg, path));
    assert_null(b.rgba);
}

static void checksum_sees_one_bit(void **state)
{
    (void)state;
    sw_image a, b;
    sw_error err;
    make_gradient(&a, 9, 7);
    make_gradient(&b, 9, 7);
    assert_true(sw_image_checksum(&a) == sw_image_checksum(&b));
    uint32_t bits;
    memcpy(&bits, &b.rgba[40], 4);
    bits ^= 1u;
    memcpy(&b.rgba[40], &bits, 4);
    assert_true(sw_image_checksum(&a) != sw_image_checksum(&b));
    sw_image_free(&b);
    /* Same bytes, different shape. */
    assert_int_equal(sw_image_alloc(&b, 7, 9, &err), 0);
    memcpy(b.rgba, a.rgba, (size_t)63 * 4 * sizeof(float));
    assert_true(sw_image_checksum(&a) != sw_image_checksum(&b));
    sw_image_free(&a);
    sw_image_free(&b);
    assert_int_equal(sw_image_alloc(&a, 0, 5, &err), -1);
    assert_int_equal(sw_image_alloc(&a, 1 << 30, 1 << 30, &err), -1);
}

static void contact_sheet_layout(void **state)
{
    fixture *f = *state;
    sw_error err;
    sw_image src[5], sheet;
    const sw_image *ptrs[5];
    char path[512];
    /* Images 40x20 (white, opaque) and one 20x40 (grey): thumbnails 16 wide,
     * so cells are 16 x 32 (the tall one's height), 3 columns, 2 rows. */
    for (int i = 0; i < 5; i++) {
        int w = i == 4 ? 20 : 40, h = i == 4 ? 40 : 20;
        assert_int_equal(sw_image_alloc(&src[i], w, h, &err), 0);
        for (size_t k = 0; k < (size_t)w * h; k++)
            for (int c = 0; c < 4; c++)
                src[i].rgba[k * 4 + c] = (i == 4 && c < 3) ? 0.5f : 1.0f;
        ptrs[i] = &src[i];
    }
    snprintf(path, sizeof path, "%s/sheet.png", f->dir);
    assert_int_equal(sw_image_contact_sheet(path, ptrs, 5, 3, 16, &err), 0);
    assert_int_equal(sw_image_read(path, &sheet, &err), 0);
    assert_int_equal(sheet.width, 48);
    assert_int_equal(sheet.height, 64);
    /* Wide thumbnail (16x8) centred in its 32-line cell: rows 12..19. */
    assert_float_equal(sw_image_px(&sheet, 8, 15)[0], 1.0f, 1e-3);
    assert_float_equal(sw_image_px(&sheet, 8, 2)[0], 0.0f, 1e-3);
    /* Second row, second cell: the grey tall image fills the cell. */
    assert_float_equal(sw_image_px(&sheet, 24, 32 + 16)[1], 0.5f, 2.0f / 255.0f);
    /* Second row, third cell: empty, black and opaque. */
    assert_float_equal(sw_image_px(&sheet, 40, 48)[0], 0.0f, 1e-6);
    assert_float_equal(sw_image_px(&sheet, 40, 48)[3], 1.0f, 1e-6);
    sw_image_free(&sheet);

    snprintf(path, sizeof path, "%s/one.png", f->dir);
    assert_int_equal(sw_image_contact_sheet(path, ptrs, 1, 4, 10, &err), 0);
    assert_int_equal(sw_image_read(path, &sheet, &err), 0);
    assert_int_equal(sheet.width, 10);
    assert_int_equal(sheet.height, 5);
    sw_image_free(&sheet);

    err.usage = 0;
    assert_int_equal(sw_image_contact_sheet(path, ptrs, 0, 4, 10, &err), -1);
    assert_int_equal(err.usage, 1);
    for (int i = 0; i < 5; i++)
        sw_image_free(&src[i]);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test_setup_teardown(exr_roundtrip_is_bit_exact, setup, teardown),
    cmocka_unit_test_setup_teardown(exr_is_readable_by_openimageio, setup, teardown),
    cmocka_unit_test_setup_teardown(png_roundtrip_within_one_level, setup, teardown),
    cmocka_unit_test_setup_teardown(png_opaque_image_is_rgb, setup, teardown),
    cmocka_unit_test(compare_known_offset),
    cmocka_unit_test(compare_rejects_mismatch_and_nan),
    cmocka_unit_test_setup_teardown(failed_writes_leave_nothing, setup, teardown),
    cmocka_unit_test_setup_teardown(unknown_extension_is_usage_error, setup, teardown),
    cmocka_unit_test_setup_teardown(read_errors_name_the_file, setup, teardown),
    cmocka_unit_test(checksum_sees_one_bit),
    cmocka_unit_test_setup_teardown(contact_sheet_layout, setup, teardown),
};

SW_TEST_MAIN("image", tests)
