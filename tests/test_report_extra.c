/* Report sections kept apart from sw_report.c: chunk tuning curves and the
 * accuracy Pareto plot (reports/sw_report_extra.h). */
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sw_report.h"
#include "sw_report_extra.h"
#include "sw_test.h"
#include "sw_test_fs.h"

static int have_gnuplot(void)
{
    return access("/usr/bin/gnuplot", X_OK) == 0;
}

/* One chunk point as `tune --json` or a matrix writes it; tune: the tune
 * member's body, or NULL (a matrix cell). */
static void put_point(FILE *f, const char *variant, int chunk, int steal, int reps, int image_w, double med,
                      const char *source, const char *tune)
{
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"native\",\"status\":\"ok\",\"config\":{\"dataset\":"
            "\"vol-A\",\"variant\":\"%s\",\"threads\":2,\"chunk\":%d,\"steal_chunk\":%d,\"chunk_source\":\"%s\","
            "\"reps\":%d,\"frames\":12,\"image_w\":%d,\"image_h\":256},\"result\":{\"frame_ms\":{\"median\":%g,"
            "\"p25\":%g,\"p75\":%g,\"n\":%d}},\"threads\":[]%s%s%s}\n",
            variant, chunk, steal, source, reps, image_w, med, med - 0.5, med + 0.5, 12 * reps, tune ? ",\"tune\":{" : "",
            tune ? tune : "", tune ? "}" : "");
}

/* The CSV format of the table model: the header from the name list, rows
 * appended one at a time past the first growth, cells quoted only where
 * RFC 4180 needs it, a skipped cell empty; the same model renders the
 * page's table. */
static void test_table_csv(void **state)
{
    (void)state;
    sw_rx_table t = { 0 };
    assert_int_equal(sw_rx_table_init_head(&t, "name,value,note", 0), 0);
    assert_int_equal(t.cols, 3);
    for (int i = 0; i < 40; i++) {
        assert_int_equal(sw_rx_table_append(&t), i + 1);
        sw_rx_table_next(&t, "row %d", i);
        sw_rx_table_next(&t, "%.6f", i / 4.0);
        if (i == 1)
            sw_rx_table_next(&t, "%s", "a, \"b\"\nc");
    }
    sw_rx_table_next(&t, "%s", "x");
    sw_rx_table_next(&t, "%s", "one too many");   /* past the last column: dropped */
    assert_int_equal(t.rows, 41);
    assert_int_equal(t.oom, 0);
    sw_rx_buf b = { 0 };
    sw_rx_emit_csv(&b, &t);
    assert_non_null(b.s);
    const char *head = "name,value,note\nrow 0,0.000000,\nrow 1,0.250000,\"a, \"\"b\"\"\nc\"\nrow 2,0.500000,\n";
    assert_memory_equal(b.s, head, strlen(head));
    assert_non_null(strstr(b.s, "\nrow 39,9.750000,x\n"));
    assert_int_equal(b.s[b.n - 1], '\n');
    sw_rx_buf term = { 0 }, md = { 0 }, html = { 0 };
    sw_rx_emit_to(&term, &md, &html, "T", &t, NULL, SW_RX_PLAIN);
    assert_non_null(strstr(md.s, "| row 39 | 9.750000 | x |"));
    assert_non_null(strstr(html.s, "<td>a, &quot;b&quot;\nc</td>"));
    free(b.s);
    free(term.s);
    free(md.s);
    free(html.s);
    sw_rx_table_free(&t);
}

static void test_tune_curves(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_extra_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char in[256], plots[256], p[512];
    snprintf(in, sizeof in, "%s/sweep.jsonl", dir);
    snprintf(plots, sizeof plots, "%s/plots", dir);
    assert_int_equal(mkdir(plots, 0755), 0);
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    /* a tune sweep of the new variant's steal chunk; the old chunk (7) is
     * not the new variant's and reps differ per point: still one curve */
    const char *t4 = "\"mode\":\"sweep\",\"chunk\":4,\"chosen\":true,\"model_chunk\":4,\"confidence\":0.9";
    const char *tx = "\"mode\":\"sweep\",\"chosen\":false,\"model_chunk\":4,\"confidence\":0.9";
    put_point(f, "new", 7, 1, 3, 256, 5.5, "given", tx);
    put_point(f, "new", 7, 64, 2, 256, 6.7, "given", tx);
    put_point(f, "new", 7, 16, 3, 256, 9.0, "given", tx);
    put_point(f, "new", 9, 4, 4, 256, 3.9, "given", t4);
    put_point(f, "new", 7, 16, 3, 256, 7.0, "given", tx);   /* later record of chunk 16 wins */
    /* an old-variant chunk matrix: chunk varies, steal is ignored */
    put_point(f, "old", 2, 1, 3, 256, 4.0, "given", NULL);
    put_point(f, "old", 8, 9, 3, 256, 3.0, "tuned", NULL);
    /* another image size: a configuration of its own, one point: no curve */
    put_point(f, "old", 2, 1, 3, 512, 8.0, "given", NULL);
    /* serial has no chunk: never a curve */
    put_point(f, "serial", 1, 1, 3, 256, 9.0, "given", NULL);
    put_point(f, "serial", 2, 1, 3, 256, 9.0, "given", NULL);
    fclose(f);

    sw_report_extra_opts xo = { .out_dir = dir, .plot_dir = have_gnuplot() ? plots : NULL, .gnuplot = "gnuplot",
                                .templates = "reports" };
    sw_report_extra x;
    sw_error err = { { 0 }, 0 };
    const char *inputs[] = { in };
    if (sw_report_extra_build(inputs, 1, &xo, &x, &err) != 0)
        fail_msg("extra: %s", err.msg);
    assert_int_equal(x.curves, 2);
    assert_int_equal(x.accuracy_files, 0);
    assert_non_null(strstr(x.term, "Chunk tuning, vol-A, new, P=2: steal chunk"));
    assert_non_null(strstr(x.term, "Chunk tuning, vol-A, old, P=2: task chunk"));
    assert_non_null(strstr(x.term, "tune chose 4 (confidence 0.90)"));
    assert_null(strstr(x.term, "another configuration"));

    snprintf(p, sizeof p, "%s/chunks.csv", dir);
    char *csv = slurp(p);
    assert_int_equal(count(csv, "\n"), 1 + 4 + 2);
    /* rows by chunk, the chosen one marked, ratio to the fastest */
    assert_non_null(strstr(csv, "vol-A,new,2,steal_chunk,1,5.500000,5.000000,6.000000,36,1.4103,,sweep,0\n"));
    assert_non_null(strstr(csv, "vol-A,new,2,steal_chunk,4,3.900000,3.400000,4.400000,48,1.0000,"
                                "\"chosen by tune, model default, fastest\",sweep,0\n"));
    assert_non_null(strstr(csv, "steal_chunk,16,7.000000"));
    assert_null(strstr(csv, "steal_chunk,16,9.000000"));
    assert_non_null(strstr(csv, "vol-A,old,2,chunk,8,3.000000,2.500000,3.500000,36,1.0000,"
                                "\"tuned value used, fastest\",records,1\n"));
    assert_true(strstr(csv, "steal_chunk,1,") < strstr(csv, "steal_chunk,4,"));
    assert_true(strstr(csv, "steal_chunk,16,") < strstr(csv, "steal_chunk,64,"));
    free(csv);
    assert_non_null(strstr(x.md, "| steal chunk | median ms |"));
    assert_non_null(strstr(x.html, "<td class=\"t\">chosen by tune, model default, fastest</td>"));
    if (have_gnuplot()) {
        if (x.plots != 4)   /* two curves, SVG and PNG each */
            fail_msg("%d plot files, expected 4:\n%s", x.plots, x.md);
        const char *files[] = { "chunks-0.svg", "chunks-0.png", "chunks-1.svg", "chunks-1.png", "chunks-0.dat" };
        for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
            struct stat sb;
            snprintf(p, sizeof p, "%s/%s", plots, files[i]);
            if (stat(p, &sb) != 0 || sb.st_size == 0)
                fail_msg("plot file '%s' missing or empty", p);
        }
        assert_non_null(strstr(x.md, "](plots/chunks-0.svg)"));
        assert_int_equal(count(x.html, "<svg"), 2);
    }
    sw_report_extra_free(&x);
    rm_rf(dir);
}

static void test_pareto_known_set(void **state)
{
    (void)state;
    /*            A    B    C    D    E    F    G    H (= A) */
    double ms[] = { 1, 2, 3, 4, 2, 5, NAN, 1 };
    double er[] = { 10, 5, 5, 1, 8, 0, 0.1, 10 };
    int front[8];
    int n = sw_report_pareto(ms, er, 8, front);
    /* C loses to B (as wrong, slower), E to B (as fast, less wrong); G has
     * no time; A and its twin H beat each other in nothing */
    int want[8] = { 1, 1, 0, 1, 0, 1, 0, 1 };
    for (int i = 0; i < 8; i++)
        if (front[i] != want[i])
            fail_msg("point %c: on_front %d, expected %d", 'A' + i, front[i], want[i]);
    assert_int_equal(n, 5);
    /* one point is its own front; a NaN point never beats anyone */
    double m1[] = { 3, NAN }, e1[] = { 3, 0 };
    assert_int_equal(sw_report_pareto(m1, e1, 2, front), 1);
    assert_int_equal(front[0], 1);
    assert_int_equal(front[1], 0);
}

static void write_accuracy(const char *path, const char *config2)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f,
            "{\n  \"kind\": \"accuracy\",\n  \"dataset\": \"vol<B>\",\n  \"views\": [\"130,-15\"],\n"
            "  \"reference\": \"raycast step 0.25\",\n  \"rows\": [\n"
            "    {\"kind\": \"raycast\", \"config\": \"raycast step 0.25 (reference)\", \"ms_per_frame\": 400,"
            " \"rmse\": 0, \"psnr_db\": null},\n"
            "    {\"kind\": \"raycast\", \"config\": \"raycast step 1\", \"ms_per_frame\": 100, \"rmse\": 0.002},\n"
            "    {\"kind\": \"shear-warp\", \"config\": \"%s\", \"ms_per_frame\": 5, \"rmse\": 0.01},\n"
            "    {\"kind\": \"shear-warp\", \"config\": \"shear-warp max-ray 0.90 min-voxel 0.10\","
            " \"ms_per_frame\": 6, \"rmse\": 0.02},\n"
            "    {\"kind\": \"new\", \"config\": \"new P=2 profile every 15 deg\", \"ms_per_frame\": 3,"
            " \"rmse\": 0.01, \"threads\": 2, \"profile_every_deg\": 15, \"load_imbalance\": 1.1,"
            " \"profile_ms_per_frame\": 0.2},\n"
            "    {\"kind\": \"volpack\", \"config\": \"volpack max-ray 0.95 min-voxel 0.05 (8-bit)\"}\n"
            "  ]\n}\n",
            config2);
    fclose(f);
}

static void test_accuracy_pareto(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_extra_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char acc[256], rec[256], plots[256], p[512];
    snprintf(acc, sizeof acc, "%s/acc.json", dir);
    snprintf(rec, sizeof rec, "%s/r.jsonl", dir);
    snprintf(plots, sizeof plots, "%s/plots", dir);
    assert_int_equal(mkdir(plots, 0755), 0);
    write_accuracy(acc, "sw <b>&\\\"x'");   /* JSON-escaped: sw <b>&"x' */
    FILE *f = fopen(rec, "w");
    assert_non_null(f);
    put_point(f, "old", 2, 1, 3, 256, 4.0, "given", NULL);
    fclose(f);
    assert_int_equal(sw_report_accuracy_detect(acc), 1);
    assert_int_equal(sw_report_accuracy_detect(rec), 0);
    assert_int_equal(sw_report_accuracy_detect("/nonexistent/acc.json"), 0);
    const char *both[] = { rec, acc };
    assert_int_equal(sw_report_accuracy_inputs(both, 2), 1);

    sw_report_extra_opts xo = { .out_dir = dir, .plot_dir = have_gnuplot() ? plots : NULL, .gnuplot = "gnuplot",
                                .templates = "reports" };
    sw_report_extra x;
    sw_error err = { { 0 }, 0 };
    if (sw_report_extra_build(both, 2, &xo, &x, &err) != 0)
        fail_msg("extra: %s", err.msg);
    assert_int_equal(x.accuracy_files, 1);
    assert_int_equal(x.curves, 0);
    snprintf(p, sizeof p, "%s/accuracy.csv", dir);
    char *csv = slurp(p);
    assert_int_equal(count(csv, "\n"), 1 + 6);
    /* front: the reference (error 0), step 1, new (3 ms, 0.01); the shear-warp
     * row with the same error but slower is off it, as is 0.90/0.10 */
    assert_non_null(strstr(csv, ",1,raycast step 0.25 (reference),raycast,400,0,,"));
    assert_true(strstr(csv, ",1,raycast step 0.25 (reference)") != NULL);
    assert_non_null(strstr(csv, ",2,raycast step 1,raycast,100,0.002,,,,,,,,yes\n"));
    assert_non_null(strstr(csv, ",3,\"sw <b>&\"\"x'\",shear-warp,5,0.01,,,,,,,,no\n"));
    assert_non_null(strstr(csv, ",4,shear-warp max-ray 0.90 min-voxel 0.10,shear-warp,6,0.02,,,,,,,,no\n"));
    assert_non_null(strstr(csv, ",5,new P=2 profile every 15 deg,new,3,0.01,,,,2,15,1.1000,0.2000,yes\n"));
    assert_non_null(strstr(csv, ",6,volpack max-ray 0.95 min-voxel 0.05 (8-bit),volpack,,,,,,,,,,no\n"));
    assert_int_equal(count(csv, ",yes\n"), 3);
    free(csv);
    assert_non_null(strstr(x.term, "the 3 configurations no other"));
    /* every label escaped in the page, including inside the inlined SVG */
    assert_non_null(strstr(x.html, "sw &lt;b&gt;&amp;&quot;x&#39;"));
    assert_non_null(strstr(x.html, "vol&lt;B&gt;"));
    assert_null(strstr(x.html, "<b>"));
    assert_null(strstr(x.html, "<B>"));
    assert_non_null(strstr(x.md, "sw <b>&\"x'"));
    if (have_gnuplot()) {
        if (x.plots != 2)
            fail_msg("%d plot files, expected 2:\n%s", x.plots, x.md);
        assert_int_equal(count(x.html, "<svg"), 1);
        snprintf(p, sizeof p, "%s/pareto-0.png", plots);
        assert_int_equal(access(p, R_OK), 0);
        snprintf(p, sizeof p, "%s/pareto-0.dat", plots);
        char *dat = slurp(p);
        /* error 0 drawn a factor 4 below the smallest non-zero error */
        assert_non_null(strstr(dat, "400 0.0005 0 1 \"rc 0.25 ref\" 1\n"));
        assert_non_null(strstr(dat, "3 0.01 2 1 \"new P=2 15°\" 5\n"));
        assert_non_null(strstr(dat, "\n\n\n# Pareto front, by time\n3 0.01\n100 0.002\n400 0.0005\n"));
        free(dat);
    }
    sw_report_extra_free(&x);
    rm_rf(dir);
}

static void test_accuracy_bad(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_extra_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char acc[256], p[512];
    snprintf(acc, sizeof acc, "%s/acc.json", dir);
    FILE *f = fopen(acc, "w");
    fputs("{\"kind\": \"accuracy\", \"dataset\": \"x\", \"rows\": [{\"ms_per_frame\": 3}]}\n", f);
    fclose(f);
    sw_report_extra_opts xo = { .out_dir = dir, .gnuplot = "gnuplot", .templates = "reports" };
    sw_report_extra x;
    sw_error err = { { 0 }, 0 };
    const char *in[] = { acc };
    assert_int_equal(sw_report_extra_build(in, 1, &xo, &x, &err), -1);
    assert_non_null(strstr(err.msg, acc));
    assert_non_null(strstr(err.msg, "rows[0]"));
    sw_report_extra_free(&x);
    snprintf(p, sizeof p, "%s/accuracy.csv", dir);
    assert_int_not_equal(access(p, F_OK), 0);   /* no partial output */
    f = fopen(acc, "w");
    fputs("{\"kind\": \"accuracy\", \"rows\": 3}\n", f);
    fclose(f);
    assert_int_equal(sw_report_extra_build(in, 1, &xo, &x, &err), -1);
    assert_non_null(strstr(err.msg, "no \"rows\" array"));
    sw_report_extra_free(&x);
    rm_rf(dir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_table_csv),
    cmocka_unit_test(test_tune_curves),
    cmocka_unit_test(test_pareto_known_set),
    cmocka_unit_test(test_accuracy_pareto),
    cmocka_unit_test(test_accuracy_bad),
};

SW_TEST_MAIN("report_extra", tests)
