/* Tests for the command layer with bad and good input: sw_cmd_render called
 * directly with argv arrays. Exit statuses (0 ok, 1 failure, 2 bad usage)
 * and no output file left behind on failure. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sw_test.h"

#include "sw_commands.h"
#include "sw_image.h"

typedef struct fixture {
    char dir[256];
    char out_exr[320], out_png[320];
} fixture;

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    if (!f)
        return -1;
    snprintf(f->dir, sizeof f->dir, "/tmp/sw-test-cli-XXXXXX");
    if (!mkdtemp(f->dir)) {
        free(f);
        return -1;
    }
    snprintf(f->out_exr, sizeof f->out_exr, "%s/x.exr", f->dir);
    snprintf(f->out_png, sizeof f->out_png, "%s/x.png", f->dir);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    DIR *d = opendir(f->dir);
    if (d) {
        struct dirent *e;
        char p[600];
        while ((e = readdir(d))) {
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
                continue;
            snprintf(p, sizeof p, "%s/%s", f->dir, e->d_name);
            remove(p);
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
        n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Runs sw_cmd_render with a NULL-terminated list of arguments (after the
 * command name); getopt may write to argv, so the strings are copied. */
static int render(const char *first, ...)
{
    char *argv[64];
    int argc = 0;
    argv[argc++] = strdup("render");
    va_list ap;
    va_start(ap, first);
    for (const char *a = first; a && argc < 63; a = va_arg(ap, const char *))
        argv[argc++] = strdup(a);
    va_end(ap);
    argv[argc] = NULL;
    fflush(stdout);
    int rc = sw_cmd_render(argc, argv);
    for (int i = 0; i < argc; i++)
        free(argv[i]);
    return rc;
}

static void test_unknown_dataset(void **state)
{
    fixture *f = *state;
    assert_int_equal(render("--dataset", "no-such-volume", "-o", f->out_exr, NULL), 2);
    assert_false(exists(f->out_exr));
    assert_int_equal(count_entries(f->dir), 0);
    /* a path that is not there is a failure, not usage */
    char missing[400];
    snprintf(missing, sizeof missing, "%s/missing.den", f->dir);
    assert_int_not_equal(render("--dataset", missing, "-o", f->out_exr, NULL), 0);
    assert_int_equal(count_entries(f->dir), 0);
}

static void test_bad_output_name(void **state)
{
    fixture *f = *state;
    char bad[400];
    snprintf(bad, sizeof bad, "%s/x.jpg", f->dir);
    assert_int_equal(render("--dataset", "checker-16", "-o", bad, NULL), 2);
    snprintf(bad, sizeof bad, "%s/x", f->dir);
    assert_int_equal(render("--dataset", "checker-16", "-o", bad, NULL), 2);
    /* no -o at all */
    assert_int_equal(render("--dataset", "checker-16", NULL), 2);
    assert_int_equal(count_entries(f->dir), 0);
}

static void test_absurd_options(void **state)
{
    fixture *f = *state;
    static const char *const bad[][2] = {
        { "--threads", "0" }, { "--threads", "abc" }, { "--threads", "-3" },
        { "--frames", "-1" }, { "--frames", "0" }, { "--frames", "1x" },
        { "--max-ray-opacity", "7" }, { "--max-ray-opacity", "nan" },
        { "--min-voxel-opacity", "-0.5" }, { "--view", "nonsense" }, { "--view", "10" },
        { "--view", "+w" }, { "--view", "1,2,3" }, { "--size", "0" }, { "--size", "99999" },
        { "--step", "inf" }, { "--variant", "fastest" }, { "--chunk", "0" },
        { "--steal-chunk", "-1" }, { "--tile", "0" }, { "--profile-every", "-5" },
        { "--placement", "everywhere" },
    };
    for (size_t i = 0; i < SW_ARRAY_LEN(bad); i++) {
        int rc = render("--dataset", "checker-16", bad[i][0], bad[i][1], "-o", f->out_exr, NULL);
        if (rc != 2)
            fprintf(stderr, "%s %s: exit %d, expected 2\n", bad[i][0], bad[i][1], rc);
        assert_int_equal(rc, 2);
    }
    /* unknown option, option without its value, stray argument */
    assert_int_equal(render("--dataset", "checker-16", "--bogus", "-o", f->out_exr, NULL), 2);
    assert_int_equal(render("--dataset", "checker-16", "-o", f->out_exr, "--threads", NULL), 2);
    assert_int_equal(render("--dataset", "checker-16", "-o", f->out_exr, "extra", NULL), 2);
    assert_int_equal(count_entries(f->dir), 0);
}

static void test_serial_with_threads(void **state)
{
    fixture *f = *state;
    assert_int_equal(render("--dataset", "checker-16", "--variant", "serial", "--threads", "2",
                            "-o", f->out_exr, NULL), 2);
    assert_int_equal(count_entries(f->dir), 0);
}

/* A .den whose 62-byte header claims 8x8x8 voxels, followed by 10 bytes. */
static void test_truncated_den(void **state)
{
    fixture *f = *state;
    char den[400];
    snprintf(den, sizeof den, "%s/short.den", f->dir);
    unsigned char buf[62 + 10];
    memset(buf, 0, sizeof buf);
    buf[0] = 1;                        /* map_version 1, little-endian */
    for (int a = 0; a < 3; a++)
        buf[50 + 2 * a] = 8;           /* map_len[a] */
    buf[58] = 0x00;                    /* map_length = 512 */
    buf[59] = 0x02;
    for (int i = 62; i < 72; i++)
        buf[i] = 100;
    FILE *fp = fopen(den, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(buf, 1, sizeof buf, fp), sizeof buf);
    assert_int_equal(fclose(fp), 0);
    assert_int_equal(render("--dataset", den, "-o", f->out_exr, NULL), 1);
    assert_false(exists(f->out_exr));
    /* only the input is there: no temporary file left */
    assert_int_equal(count_entries(f->dir), 1);
    /* the same header with the right payload renders */
    unsigned char full[62 + 512];
    memset(full, 0, sizeof full);
    memcpy(full, buf, 62);
    for (int i = 62; i < (int)sizeof full; i++)
        full[i] = (unsigned char)(i % 2 ? 200 : 0);
    fp = fopen(den, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(full, 1, sizeof full, fp), sizeof full);
    assert_int_equal(fclose(fp), 0);
    assert_int_equal(render("--dataset", den, "--size", "32", "-o", f->out_exr, NULL), 0);
    assert_true(exists(f->out_exr));
}

static void read_back(const char *path, int w, int h)
{
    sw_image img = SW_IMAGE_INIT;
    sw_error err;
    int rc = sw_image_read(path, &img, &err);
    if (rc)
        fprintf(stderr, "%s: %s\n", path, err.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(img.width, w);
    assert_int_equal(img.height, h);
    double a = 0;
    for (size_t i = 0; i < (size_t)w * h; i++)
        a += img.rgba[4 * i + 3];
    assert_true(a > 1.0);              /* the checkerboard is visible */
    sw_image_free(&img);
}

static void test_good_render(void **state)
{
    fixture *f = *state;
    assert_int_equal(render("--dataset", "checker-16", "--size", "64x48", "-o", f->out_exr, NULL), 0);
    assert_int_equal(render("--dataset", "checker-16", "--size", "64x48", "-o", f->out_png, NULL), 0);
    assert_true(exists(f->out_exr));
    assert_true(exists(f->out_png));
    read_back(f->out_exr, 64, 48);
    read_back(f->out_png, 64, 48);
    assert_int_equal(count_entries(f->dir), 2);
    /* several frames, parallel variant: one file per frame */
    char pat[400], p[400];
    snprintf(pat, sizeof pat, "%s/anim.exr", f->dir);
    assert_int_equal(render("--dataset", "checker-16", "--size", "32", "--frames", "3", "--variant",
                            "new", "--threads", "2", "-o", pat, NULL), 0);
    for (int n = 0; n < 3; n++) {
        snprintf(p, sizeof p, "%s/anim_%04d.exr", f->dir, n);
        assert_true(exists(p));
        read_back(p, 32, 32);
    }
    /* --help is not an error */
    assert_int_equal(render("--help", NULL), 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test_setup_teardown(test_unknown_dataset, setup, teardown),
    cmocka_unit_test_setup_teardown(test_bad_output_name, setup, teardown),
    cmocka_unit_test_setup_teardown(test_absurd_options, setup, teardown),
    cmocka_unit_test_setup_teardown(test_serial_with_threads, setup, teardown),
    cmocka_unit_test_setup_teardown(test_truncated_den, setup, teardown),
    cmocka_unit_test_setup_teardown(test_good_render, setup, teardown),
};

SW_TEST_MAIN("cli", tests)
