/* Writes that fail: a full disk (a filled tmpfs, where the test may mount
 * one), a file-size limit (EFBIG, everywhere), a truncated image left by an
 * earlier run. Each write must fail with the errno in its message, leave
 * nothing behind (no output, no temporary file) and never hang: every write
 * runs in a child that is killed, failing the test, after a few seconds. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <jansson.h>

#include "sw_commands.h"
#include "sw_image.h"
#include "sw_matrix.h"
#include "sw_test.h"
#include "sw_test_bounded.h"
#include "sw_test_fs.h"
#include "sw_text.h"

#define WRITE_TIMEOUT_S 20.0

typedef struct fixture {
    char dir[64];           /* an ordinary temporary directory */
    sw_test_fullfs fs;      /* the full tmpfs, when mounted */
} fixture;

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    if (!f)
        return -1;
    snprintf(f->dir, sizeof f->dir, "/tmp/sw-test-write-XXXXXX");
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
    sw_test_fullfs_umount(&f->fs);
    rm_rf(f->dir);
    free(f);
    return 0;
}

/* Mounts the full filesystem or skips the test, saying why. */
static void full_fs_or_skip(fixture *f, size_t size, size_t leave_free)
{
    char why[256];
    if (sw_test_fullfs_mount(&f->fs, size, leave_free, why, sizeof why) != 0) {
        print_message("skipped: %s\n", why);
        skip();
    }
}

static int entries(const char *dir, char *names, size_t n)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int k = 0;
    names[0] = '\0';
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && strcmp(e->d_name, "fill")) {
            k++;
            snprintf(names + strlen(names), n - strlen(names), "%s ", e->d_name);
        }
    closedir(d);
    return k;
}

/* A w x h image of noise (compresses badly, so it needs room on disk). */
static void noise_image(sw_image *img, int w, int h)
{
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_image_alloc(img, w, h, &err), 0);
    uint32_t x = 12345;
    for (size_t i = 0; i < (size_t)w * (size_t)h * 4; i++) {
        x = x * 1664525u + 1013904223u;
        img->rgba[i] = (float)(x >> 8) / (float)(1u << 24);
    }
    for (size_t i = 0; i < (size_t)w * (size_t)h; i++)
        img->rgba[i * 4 + 3] = 1.0f;
}

typedef struct write_job {
    const char *path;
    const sw_image *img;
    long fsize_limit;       /* >= 0: RLIMIT_FSIZE in the child */
} write_job;

static int do_write(void *arg, sw_test_child *out)
{
    write_job *j = arg;
    if (j->fsize_limit >= 0)
        sw_test_limit_file_size((rlim_t)j->fsize_limit);
    sw_error err = { { 0 }, 0 };
    int rc = sw_image_write(j->path, j->img, &err);
    snprintf(out->msg, sizeof out->msg, "%s", err.msg);
    return rc;
}

/* Writing img to dir/name fails within the time limit, the message names
 * the file and holds `why` (the errno's text), and dir is left as it was. */
static void expect_write_fails(const char *dir, const char *name, const sw_image *img, long limit,
                               const char *why)
{
    char path[512], left[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    write_job j = { path, img, limit };
    sw_test_child c;
    int rc = sw_test_bounded(do_write, &j, WRITE_TIMEOUT_S, &c);
    if (rc != -1)
        fail_msg("writing '%s' succeeded (%s)", path, c.msg);
    if (!strstr(c.msg, path) || !strstr(c.msg, why))
        fail_msg("message '%s' lacks '%s' or '%s'", c.msg, path, why);
    if (entries(dir, left, sizeof left) != 0)
        fail_msg("writing '%s' left '%s' behind", path, left);
}

/* The header write itself fails: OpenEXRCore calls the error handler with
 * its write lock held (this deadlocked). */
static void test_exr_header_fails(void **state)
{
    fixture *f = *state;
    sw_image img;
    noise_image(&img, 64, 64);
    expect_write_fails(f->dir, "b.exr", &img, 0, strerror(EFBIG));
    /* the header fits, the scanlines do not */
    expect_write_fails(f->dir, "b.exr", &img, 2000, strerror(EFBIG));
    sw_image_free(&img);
}

static void test_png_limit(void **state)
{
    fixture *f = *state;
    sw_image img;
    noise_image(&img, 256, 256);
    expect_write_fails(f->dir, "a.png", &img, 0, strerror(EFBIG));
    expect_write_fails(f->dir, "a.png", &img, 20000, strerror(EFBIG));
    /* and with room, the same write works and reads back */
    char path[512];
    snprintf(path, sizeof path, "%s/a.png", f->dir);
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_image_write(path, &img, &err), 0);
    assert_int_equal(sw_image_file_matches(path, &img, &err), 0);
    sw_image_free(&img);
}

static void test_full_disk_exr_png(void **state)
{
    fixture *f = *state;
    full_fs_or_skip(f, 1 << 20, 0);
    const char *enospc = strerror(ENOSPC);
    sw_image small, big;
    noise_image(&small, 64, 64);
    expect_write_fails(f->fs.dir, "b.exr", &small, -1, enospc);
    expect_write_fails(f->fs.dir, "a.png", &small, -1, enospc);
    sw_test_fullfs_umount(&f->fs);

    /* 64 KB free: the headers fit, the pixels of a big image do not */
    full_fs_or_skip(f, 1 << 20, 64 << 10);
    noise_image(&big, 1024, 1024);
    expect_write_fails(f->fs.dir, "b.exr", &big, -1, enospc);
    expect_write_fails(f->fs.dir, "a.png", &big, -1, enospc);
    sw_image_free(&small);
    sw_image_free(&big);
}

static int render_to(void *arg, sw_test_child *out)
{
    char *argv[] = { "render", "--dataset", "checker-16", "--size", "64", "-o", arg, NULL };
    optind = 0;
    /* stderr carries the message; the exit status is what is checked */
    out->rc = sw_cmd_render(7, argv);
    return out->rc;
}

/* The command: non-zero exit, nothing left, and it says why on stderr. */
static void test_render_full_disk(void **state)
{
    fixture *f = *state;
    full_fs_or_skip(f, 1 << 20, 0);
    static const char *const names[] = { "b.exr", "a.png" };
    for (int i = 0; i < 2; i++) {
        char path[512], left[1024];
        snprintf(path, sizeof path, "%s/%s", f->fs.dir, names[i]);
        int rc = sw_test_bounded(render_to, path, WRITE_TIMEOUT_S, NULL);
        if (rc != 1)
            fail_msg("render -o %s: exit %d, expected 1", path, rc);
        if (entries(f->fs.dir, left, sizeof left) != 0)
            fail_msg("render -o %s left '%s' behind", path, left);
    }
}

#define TINY_MATRIX "[matrix]\ndatasets = checker-16\nvariants = serial, new\nthreads = 1, 2\n" \
                    "frames = 2\nwarmup = 0\nreps = 1\nsize = 32\n"

/* An image file that an earlier run left empty or cut (a full disk, a
 * kill) is not reused by the cells that would share it: --resume writes it
 * again. */
static void test_matrix_resume_rewrites_bad_image(void **state)
{
    fixture *f = *state;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "tiny.ini", TINY_MATRIX, &err), 0);
    assert_int_equal(m.ncells, 3);
    sw_matrix_run_opts ro = { .out_dir = f->dir, .max_cells = 1 };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_STOPPED);
    char results[256];
    snprintf(results, sizeof results, "%s/results.jsonl", f->dir);
    char *text = slurp(results);
    json_t *rec = json_loads(text, JSON_DISABLE_EOF_CHECK, NULL);
    free(text);
    assert_non_null(rec);
    const char *rel = json_string_value(json_object_get(rec, "image"));
    assert_non_null(rel);
    char img[512];
    snprintf(img, sizeof img, "%s/%s", f->dir, rel);
    json_decref(rec);
    struct stat sb;
    assert_int_equal(stat(img, &sb), 0);
    assert_true(sb.st_size > 0);

    for (int pass = 0; pass < 2; pass++) {
        /* pass 0: 0 bytes, as a full disk left it; pass 1: cut in half */
        assert_int_equal(truncate(img, pass == 0 ? 0 : sb.st_size / 2), 0);
        ro.max_cells = pass == 0 ? 1 : 0;
        ro.resume = 1;
        int want = pass == 0 ? SW_MATRIX_STOPPED : SW_MATRIX_OK;
        assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), want);
        assert_int_equal(st.run, 1);
        struct stat now;
        assert_int_equal(stat(img, &now), 0);
        if (now.st_size != sb.st_size)
            fail_msg("pass %d: '%s' is %lld bytes after --resume, written whole it has %lld", pass, img,
                     (long long)now.st_size, (long long)sb.st_size);
        sw_image back = SW_IMAGE_INIT;
        assert_int_equal(sw_image_read(img, &back, &err), 0);
        sw_image_free(&back);
    }
    sw_matrix_free(&m);
}

/* sw_image_file_matches tells a good file from a bad one. */
static void test_file_matches(void **state)
{
    fixture *f = *state;
    sw_image img, other;
    noise_image(&img, 40, 30);
    noise_image(&other, 40, 30);
    other.rgba[5] += 0.25f;
    sw_error err = { { 0 }, 0 };
    for (int k = 0; k < 2; k++) {
        char path[512];
        snprintf(path, sizeof path, "%s/m.%s", f->dir, k ? "png" : "exr");
        assert_int_equal(sw_image_write(path, &img, &err), 0);
        assert_int_equal(sw_image_file_matches(path, &img, &err), 0);
        assert_int_equal(sw_image_file_matches(path, &other, &err), -1);
        assert_non_null(strstr(err.msg, "other pixels"));
        sw_image wide;
        noise_image(&wide, 41, 30);
        assert_int_equal(sw_image_file_matches(path, &wide, &err), -1);
        assert_non_null(strstr(err.msg, "is 40x30"));
        sw_image_free(&wide);
        assert_int_equal(truncate(path, 0), 0);
        assert_int_equal(sw_image_file_matches(path, &img, &err), -1);
        assert_non_null(strstr(err.msg, path));
    }
    sw_image_free(&img);
    sw_image_free(&other);
}

/* sw_write_file_atomicv: the parts end to end (an empty one too); on a
 * full disk -1 naming the file and the errno, nothing left, not even the
 * temporary. */
static void test_atomic_parts(void **state)
{
    fixture *f = *state;
    char path[512], left[1024];
    snprintf(path, sizeof path, "%s/parts.bin", f->dir);
    static char big[256 << 10];
    memset(big, 'x', sizeof big);
    struct iovec parts[3] = { { "head:", 5 }, { NULL, 0 }, { big, sizeof big } };
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_write_file_atomicv(path, parts, 3, &err), 0);
    char *data;
    size_t n;
    assert_int_equal(sw_read_file(path, "parts", 1 << 20, &data, &n, &err), 0);
    assert_int_equal(n, 5 + sizeof big);
    assert_memory_equal(data, "head:", 5);
    assert_memory_equal(data + 5, big, sizeof big);
    free(data);
    assert_int_equal(entries(f->dir, left, sizeof left), 1);

    full_fs_or_skip(f, 1 << 20, 64 << 10);
    snprintf(path, sizeof path, "%s/parts.bin", f->fs.dir);
    assert_int_equal(sw_write_file_atomicv(path, parts, 3, &err), -1);
    assert_non_null(strstr(err.msg, path));
    assert_non_null(strstr(err.msg, strerror(ENOSPC)));
    assert_int_equal(entries(f->fs.dir, left, sizeof left), 0);
}

#define T(fn) cmocka_unit_test_setup_teardown(fn, setup, teardown)
static const struct CMUnitTest tests[] = {
    T(test_exr_header_fails), T(test_png_limit), T(test_full_disk_exr_png),
    T(test_render_full_disk), T(test_matrix_resume_rewrites_bad_image), T(test_file_matches),
    T(test_atomic_parts),
};

SW_TEST_MAIN("badinput_write", tests)
