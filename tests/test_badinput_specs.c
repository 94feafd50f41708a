/* Bad input to the description files and the results reader: matrix INI
 * lines of any length (inih's own line buffer is 200 bytes), matrix
 * expansion that stays fast and says what it leaves out, scene values
 * longer than any fixed buffer, and result records with fields of the
 * wrong type or impossible times. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <jansson.h>

#include "sw_matrix.h"
#include "sw_report.h"
#include "sw_scene.h"
#include "sw_test.h"
#include "sw_test_bounded.h"
#include "sw_test_fs.h"

static char tmpdir[64];

static int setup(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/sw-test-specs-XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    rm_rf(tmpdir);
    return 0;
}

/* ---- matrix files: long lines ------------------------------------------------ */

static void expect_matrix_error(const char *text, const char *want1, const char *want2)
{
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    int rc = sw_matrix_parse_string(&m, "bad.ini", text, &err);
    if (rc == 0 || !strstr(err.msg, want1) || (want2 && !strstr(err.msg, want2)))
        fail_msg("expected an error with '%s' and '%s', got rc %d: '%s'", want1, want2 ? want2 : "", rc,
                 err.msg);
    assert_null(m.cells);
}

/* "1, 2, ..., n" (n values: 64 of them is 247 characters) */
static char *int_list(int n, const char *sep)
{
    char *s = malloc((size_t)n * 8 + 1);
    assert_non_null(s);
    s[0] = '\0';
    for (int i = 1; i <= n; i++)
        sprintf(s + strlen(s), "%s%d", i > 1 ? sep : "", i);
    return s;
}

static void test_matrix_long_lines(void **state)
{
    (void)state;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    char *text = malloc(1 << 16);
    assert_non_null(text);

    /* the documented 64 values, spaced (247 characters), and a comment
     * after them past the 200th character */
    char *l64 = int_list(64, ", ");
    snprintf(text, 1 << 16, "[matrix]\ndatasets = checker-16\nvariants = new\nthreads = %s ; all of them\n"
                            "chunk = %s\n", l64, l64);
    if (sw_matrix_parse_string(&m, "long.ini", text, &err) != 0)
        fail_msg("64 values: %s", err.msg);
    assert_int_equal(m.nthreads, 64);
    assert_int_equal(m.threads[0], 1);
    assert_int_equal(m.threads[63], 64);
    sw_matrix_free(&m);

    /* seven dataset paths, each a file (check_dataset needs it there) */
    char paths[2048] = "";
    for (int i = 0; i < 7; i++) {
        char p[256];
        snprintf(p, sizeof p, "%s/volume-number-%d-with-a-long-name.den", tmpdir, i);
        FILE *f = fopen(p, "w");
        assert_non_null(f);
        fclose(f);
        snprintf(paths + strlen(paths), sizeof paths - strlen(paths), "%s%s", i ? ", " : "", p);
    }
    assert_true(strlen(paths) > 200);
    snprintf(text, 1 << 16, "[matrix]\n; a comment line that is long: %0300d\ndatasets = %s\nvariants = serial\n"
                            "threads = 1\n", 0, paths);
    if (sw_matrix_parse_string(&m, "long.ini", text, &err) != 0)
        fail_msg("seven datasets: %s", err.msg);
    assert_int_equal(m.ndatasets, 7);
    assert_non_null(strstr(m.datasets[6], "volume-number-6-with-a-long-name.den"));
    assert_int_equal(m.ncells, 7);
    sw_matrix_free(&m);

    /* errors after a long line are on their own line, and a long line's
     * own error names it */
    snprintf(text, 1 << 16, "[matrix]\ndatasets = checker-16\nvariants = new\nthreads = %s\nframes = lots\n", l64);
    expect_matrix_error(text, "bad.ini:5: key 'frames':", "'lots' is not an integer");
    char *l65 = int_list(65, ", ");
    snprintf(text, 1 << 16, "[matrix]\ndatasets = checker-16\nvariants = new\nthreads = %s\nframes = 3\n", l65);
    expect_matrix_error(text, "bad.ini:4: key 'threads':", "more than 64 values");
    snprintf(text, 1 << 16, "[matrix]\ndatasets = checker-16\nvariants = new\nthreads = %s, x\n", l64);
    expect_matrix_error(text, "bad.ini:4: key 'threads':", "more than 64 values");
    snprintf(text, 1 << 16, "[matrix]\ndatasets = checker-16\nvariants = new\nthreads = 1\nchunk = %s, -2\n", l64);
    expect_matrix_error(text, "bad.ini:5: key 'chunk':", NULL);
    /* a long line with no key is a syntax error on that line */
    snprintf(text, 1 << 16, "[matrix]\ndatasets = checker-16\n%0300d\nvariants = new\nthreads = 1\n", 7);
    expect_matrix_error(text, "bad.ini:3:", "syntax error");

    /* the same through a file (getline, not the string reader) */
    char p[256];
    snprintf(p, sizeof p, "%s/long.ini", tmpdir);
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fprintf(f, "[matrix]\ndatasets = checker-16\nvariants = new\nthreads = %s\r\nchunk = 1\n", l64);
    fclose(f);
    if (sw_matrix_load(&m, p, &err) != 0)
        fail_msg("from a file: %s", err.msg);
    assert_int_equal(m.nthreads, 64);
    sw_matrix_free(&m);
    free(l64);
    free(l65);
    free(text);
}

/* ---- matrix expansion ---------------------------------------------------------- */

static int expand_big(void *arg, sw_test_child *out)
{
    const char *text = arg;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    int rc = sw_matrix_parse_string(&m, "big.ini", text, &err);
    snprintf(out->msg, sizeof out->msg, "%d cells %s", rc == 0 ? m.ncells : -1, err.msg);
    if (rc == 0)
        sw_matrix_free(&m);
    return rc;
}

/* 65,544 cells: checked pairwise this took about 40 s; hashed, well under
 * a second. The child is killed (and the test fails) after 20 s. */
static void test_matrix_expansion_scales(void **state)
{
    (void)state;
    char *l64 = int_list(64, ",");
    char *text = malloc(4096);
    assert_non_null(text);
    snprintf(text, 4096, "[matrix]\ndatasets = checker-8, checker-16, noise-8, noise-16, empty-8, solid-8, "
                         "checker-12, noise-12\nvariants = serial, old, new\nthreads = %s\nchunk = %s\n"
                         "steal_chunk = %s\n", l64, l64, l64);
    sw_test_child c;
    if (sw_test_bounded(expand_big, text, 20.0, &c) != 0)
        fail_msg("expansion failed: %s", c.msg);
    assert_non_null(strstr(c.msg, "65544 cells"));
    free(text);
    free(l64);
}

static void test_matrix_note(void **state)
{
    (void)state;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "n.ini", "[matrix]\ndatasets = checker-16\nvariants = serial, new\n"
                                                         "threads = 2, 4\n", &err), 0);
    assert_int_equal(m.ncells, 2);
    assert_non_null(strstr(m.note, "no serial cells"));
    assert_non_null(strstr(m.note, "threads list has no 1"));
    sw_matrix_free(&m);
    /* a repeated value: one cell, said */
    assert_int_equal(sw_matrix_parse_string(&m, "n.ini", "[matrix]\ndatasets = checker-16\nvariants = serial, new\n"
                                                         "threads = 1, 2, 2\n", &err), 0);
    assert_int_equal(m.ncells, 3);
    assert_non_null(strstr(m.note, "1 cell listed twice"));
    assert_null(strstr(m.note, "serial"));
    sw_matrix_free(&m);
    assert_int_equal(sw_matrix_parse_string(&m, "n.ini", "[matrix]\ndatasets = checker-16\nvariants = serial, new\n"
                                                         "threads = 1, 2\n", &err), 0);
    assert_string_equal(m.note, "");
    sw_matrix_free(&m);
}

/* ---- scenes: values longer than the old fixed buffers ------------------------ */

static void test_scene_long_values(void **state)
{
    (void)state;
    sw_scene sc;
    sw_error err = { { 0 }, 0 };
    char *text = malloc(8192);
    assert_non_null(text);
    /* a light whose third number is written with 600 digits: cut at 511
     * characters, the colour went missing and the light was white */
    char one[700];
    snprintf(one, sizeof one, "1.%0600d", 0);
    snprintf(text, 8192, "[dataset]\nname = checker-16\n[shading]\nmodel = phong\nlight = 0 0 %s 0.5 0.25 0\n", one);
    if (sw_scene_parse("long.scene", text, &sc, &err) != 0)
        fail_msg("long light: %s", err.msg);
    assert_int_equal(sc.render.nlights, 1);
    assert_true(fabs(sc.render.lights[0].dir[2] - 1.0) < 1e-12);
    assert_true(fabs(sc.render.lights[0].color[0] - 0.5) < 1e-12);
    assert_true(fabs(sc.render.lights[0].color[1] - 0.25) < 1e-12);
    free(text);
}

static void test_scene_long_ramp(void **state)
{
    (void)state;
    sw_scene sc;
    sw_error err = { { 0 }, 0 };
    char *text = malloc(8192);
    assert_non_null(text);
    /* a ramp with 1100 spaces between its points: cut at 1023, its second
     * point went missing */
    char spaces[1200];
    memset(spaces, ' ', 1100);
    spaces[1100] = '\0';
    snprintf(text, 8192, "[dataset]\nname = checker-16\n[transfer]\nscalar_ramp = 0:0%s200:1\n", spaces);
    if (sw_scene_parse("long.scene", text, &sc, &err) != 0)
        fail_msg("long ramp: %s", err.msg);
    assert_int_equal(sc.render.scalar_ramp.n, 2);
    assert_int_equal(sc.render.scalar_ramp.x[1], 200);

    /* a description longer than its field is refused, not cut */
    char desc[400];
    memset(desc, 'd', 300);
    desc[300] = '\0';
    snprintf(text, 8192, "[scene]\ndescription = %s\n[dataset]\nname = checker-16\n", desc);
    assert_int_equal(sw_scene_parse("long.scene", text, &sc, &err), -1);
    assert_non_null(strstr(err.msg, "long.scene:2: scene.description"));
    free(text);
}

/* ---- results: fields of the wrong type, impossible times ---------------------- */

#define REC_OK "{\"schema\":\"shearbench.result/1\",\"kind\":\"native\",\"status\":\"ok\",\"cell\":\"c/%d\"," \
               "\"config\":{\"dataset\":\"ds\",\"variant\":\"new\",\"threads\":%s,\"frames\":2}," \
               "\"result\":{\"frame_ms\":{\"median\":%s,\"p25\":1,\"p75\":2,\"n\":2}}%s}\n"

static int report_of(const char *lines, sw_error *err, sw_report_summary *sum)
{
    char in[256], out[256];
    snprintf(in, sizeof in, "%s/r.jsonl", tmpdir);
    snprintf(out, sizeof out, "%s/report", tmpdir);
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    fputs(lines, f);
    fclose(f);
    const char *inputs[1] = { in };
    sw_report_opts ro = { .out_dir = out, .no_plots = 1 };
    int rc = sw_report_build(inputs, 1, &ro, sum, err);
    return rc;
}

static void expect_skipped(const char *threads, const char *median, const char *extra, const char *field,
                           const char *why)
{
    char lines[2048];
    snprintf(lines, sizeof lines, REC_OK, 1, threads, median, extra);
    sw_error err = { { 0 }, 0 };
    sw_report_summary sum;
    if (report_of(lines, &err, &sum) != -1)
        fail_msg("a report from a record with a bad '%s' was built", field);
    /* the failure says which line and field, and why */
    sw_report_summary_free(&sum);
    if (!strstr(err.msg, "r.jsonl:1: skipped: field") || !strstr(err.msg, field) || !strstr(err.msg, why))
        fail_msg("message '%s' lacks the line, '%s' or '%s'", err.msg, field, why);
}

static void test_report_field_types(void **state)
{
    (void)state;
    expect_skipped("\"2\"", "1.5", "", "'config.threads' is a string", "expected an integer");
    expect_skipped("2.5", "1.5", "", "'config.threads' is a number", "expected an integer");
    expect_skipped("2", "\"fast\"", "", "'result.frame_ms.median' is a string", "expected a time");
    expect_skipped("2", "-3", "", "'result.frame_ms.median' = -3", "cannot be negative");
    expect_skipped("2", "1.5", ",\"threads\":[{\"phases\":{\"composite\":{\"total_s\":-0.5}}}]",
                   "'threads[0].phases.composite.total_s' = -0.5", "cannot be negative");
    expect_skipped("2", "1.5", ",\"threads\":[{\"idle_s\":\"nan\"}]", "'threads[0].idle_s' is a string",
                   "expected a time");
    expect_skipped("2", "1.5", ",\"round\":\"two\"", "'round' is a string", "expected an integer");
    expect_skipped("2", "1.5", ",\"result\":{\"frame_ms_all\":[1,-2]}", "'result.frame_ms_all[1]' = -2",
                   "cannot be negative");

    /* a good record next to a bad one: the report is built, the bad line
     * named in the warnings */
    char lines[4096];
    int n = snprintf(lines, sizeof lines, REC_OK, 1, "2", "1.5", "");
    snprintf(lines + n, sizeof lines - (size_t)n, REC_OK, 2, "4", "-1", "");
    sw_error err = { { 0 }, 0 };
    sw_report_summary sum;
    if (report_of(lines, &err, &sum) != 0)
        fail_msg("report: %s", err.msg);
    assert_int_equal(sum.records, 1);
    assert_int_equal(sum.skipped_lines, 1);
    assert_non_null(strstr(sum.warnings, "r.jsonl:2: skipped: field 'result.frame_ms.median' = -1"));
    sw_report_summary_free(&sum);
}

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)
static const struct CMUnitTest tests[] = {
    T(test_matrix_long_lines), T(test_matrix_expansion_scales), T(test_matrix_note),
    T(test_scene_long_values), T(test_scene_long_ramp), T(test_report_field_types),
};

SW_TEST_MAIN("badinput_specs", tests)
