/* Reports from records: tables, CSV, HTML escaping, plots, provenance. */
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sw_matrix.h"
#include "sw_report.h"
#include "sw_test.h"
#include "sw_test_fs.h"

/* A record as the harness writes it, by hand: two threads, waits by kind. */
static void put_record(FILE *f, const char *ds, const char *variant, int P, double med, int oversub,
                       const char *extra)
{
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"native\",\"matrix\":\"hand\",\"cell\":\"%s/%s/P%d\","
            "\"status\":\"ok\",\"config\":{\"dataset\":\"%s\",\"variant\":\"%s\",\"threads\":%d,\"chunk\":4,"
            "\"steal_chunk\":2,\"chunk_source\":\"model\",\"oversubscribed\":%s},"
            "\"result\":{\"frame_ms\":{\"median\":%g,\"p25\":%g,\"p75\":%g,\"n\":10}},\"threads\":[",
            ds, variant, P, ds, variant, P, oversub ? "true" : "false", med, med * 0.9, med * 1.1);
    for (int t = 0; t < P; t++)
        fprintf(f,
                "%s{\"tid\":%d,\"phases\":{\"composite\":{\"total_s\":%g,\"wait_s\":{\"barrier\":0.01,\"lock\":0.002,"
                "\"flag\":0.003}},\"warp\":{\"total_s\":0.1,\"wait_s\":{\"barrier\":0,\"lock\":0,\"flag\":0}}},"
                "\"idle_s\":0.004}",
                t ? "," : "", t, 0.5 + 0.1 * t);
    fprintf(f, "]%s}\n", extra ? extra : "");   /* extra: more members, ",\"k\":v,..." */
}

static void test_hand_records(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char in[256], out[256], p[512];
    snprintf(in, sizeof in, "%s/results.jsonl", dir);
    snprintf(out, sizeof out, "%s/report", dir);
    FILE *f = fopen(in, "w");
    const char *evil = "vol<&>\\\"x";   /* JSON-escaped: the name is vol<&>"x */
    put_record(f, evil, "serial", 1, 100, 0, NULL);
    put_record(f, evil, "old", 1, 105, 0, NULL);
    put_record(f, evil, "old", 2, 60, 0, NULL);
    put_record(f, evil, "new", 1, 102, 0, NULL);
    put_record(f, evil, "new", 2, 50, 0, ",\"stream\":{\"bytes_per_frame\":2e6,\"bandwidth_gbps\":10},\"breakdown\":{\"method\":\"work-model\",\"cumulative\":{\"busy\":{\"s\":0.4,\"prov\":\"modelled\"},"
                                          "\"memory\":{\"s\":0.15,\"prov\":\"derived\",\"clamped\":false}}}");
    put_record(f, evil, "new", 4, 40, 1, NULL);
    fputs("{\"schema\":\"shearbench.result/1\",\"cell\":\"x/failed\",\"status\":\"failed\",\"reason\":\"crashed: <boom>\","
          "\"config\":{\"dataset\":\"other\",\"variant\":\"old\",\"threads\":2}}\n", f);
    fputs("{\"schema\":\"shearbench.result/1\",\"cell\":\"torn", f);   /* torn last line */
    fclose(f);

    sw_report_opts ro = { .out_dir = out };
    sw_report_summary sum;
    sw_error err = { { 0 }, 0 };
    const char *inputs[] = { in };
    if (sw_report_build(inputs, 1, &ro, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    if (sum.ok != 6)
        fail_msg("%d ok records, expected 6; warnings:\n%s", sum.ok, sum.warnings);
    assert_int_equal(sum.failed, 1);
    assert_int_equal(sum.skipped_lines, 1);
    assert_non_null(strstr(sum.warnings, "torn"));

    /* terminal: both table kinds, the ratio row, speedups, oversubscription mark */
    const char *t = sum.terminal;
    assert_non_null(strstr(t, "Frame time, vol<&>\"x"));
    assert_non_null(strstr(t, "Time breakdown, vol<&>\"x"));
    assert_non_null(strstr(t, "100.00 (90.00–110.00)"));
    assert_non_null(strstr(t, "new/old"));
    assert_non_null(strstr(t, "0.833"));                     /* 50 / 60 at P=2 */
    assert_non_null(strstr(t, "2.04 / 2.00"));               /* new P=2: 102/50, 100/50 */
    assert_non_null(strstr(t, "P=4*"));
    assert_non_null(strstr(t, "unavailable:no-calibration"));
    assert_non_null(strstr(t, "[modelled]"));
    assert_non_null(strstr(t, "[derived]"));
    assert_non_null(strstr(t, "0.200 (2.0 MB @ 10.0 GB/s)"));   /* 2 MB at 10 GB/s */
    assert_non_null(strstr(t, "(unavailable:no-stream-record)"));

    snprintf(p, sizeof p, "%s/report.md", out);
    char *md = slurp(p);
    assert_non_null(strstr(md, "| serial |"));
    assert_non_null(strstr(md, "| new/old |"));
    assert_non_null(strstr(md, "## Failed cells"));
    assert_non_null(strstr(md, "crashed: <boom>"));
    free(md);

    snprintf(p, sizeof p, "%s/speedup.csv", out);
    char *csv = slurp(p);
    assert_int_equal(count(csv, "\n"), 1 + 6);
    assert_non_null(strstr(csv, "\"vol<&>\"\"x\",new,new,2,4,2,no,50.000000"));
    assert_non_null(strstr(csv, ",yes,40.000000"));
    free(csv);
    snprintf(p, sizeof p, "%s/breakdown.csv", out);
    csv = slurp(p);
    assert_int_equal(count(csv, "\n"), 1 + 6);
    /* missing busy never reads 0: the unavailable reason stands in the value column */
    assert_non_null(strstr(csv, ",serial,1,0.604000,unavailable:no-calibration,"));
    assert_non_null(strstr(csv, ",new,2,1.308000,0.400000,30.58,modelled,0.150000,11.47,derived,"));
    free(csv);

    snprintf(p, sizeof p, "%s/report.html", out);
    char *html = slurp(p);
    assert_non_null(strstr(html, "vol&lt;&amp;&gt;&quot;x"));
    assert_null(strstr(html, "vol<&>"));
    assert_non_null(strstr(html, "crashed: &lt;boom&gt;"));
    assert_null(strstr(html, "<script"));
    assert_null(strstr(html, "src=\"http"));
    if (!sum.plots_skipped[0]) {
        /* plots inlined, none referenced from outside the page */
        assert_true(sum.plots >= 4);
        assert_true(count(html, "<svg") >= 2);
        assert_null(strstr(html, "src=\"plots/"));
        snprintf(p, sizeof p, "%s/plots/speedup-0.svg", out);
        assert_int_equal(access(p, R_OK), 0);
        snprintf(p, sizeof p, "%s/plots/breakdown-0.png", out);
        assert_int_equal(access(p, R_OK), 0);
    }
    free(html);
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

static void test_no_gnuplot_and_profile(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char in[256], out[256], prof[256], p[512];
    snprintf(in, sizeof in, "%s/r.jsonl", dir);
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(prof, sizeof prof, "%s/profile.csv", dir);
    FILE *f = fopen(in, "w");
    put_record(f, "ds", "new", 1, 10, 0, NULL);
    put_record(f, "ds", "new", 2, 6, 0, NULL);
    fclose(f);
    f = fopen(prof, "w");
    fputs("row,cost,cumulative,thread\n", f);
    for (int v = 10; v < 60; v++)
        fprintf(f, "%d,%d,%d,%d\n", v, 5 + v % 7, (v - 9) * 8, v < 35 ? 0 : 1);
    fclose(f);

    const char *inputs[] = { in };
    sw_report_summary sum;
    sw_error err = { { 0 }, 0 };
    sw_report_opts ro = { .out_dir = out, .gnuplot = "/nonexistent/gnuplot", .profile_csv = prof };
    assert_int_equal(sw_report_build(inputs, 1, &ro, &sum, &err), 0);
    assert_non_null(strstr(sum.plots_skipped, "gnuplot not found"));
    assert_int_equal(sum.plots, 0);
    snprintf(p, sizeof p, "%s/report.md", out);
    char *md = slurp(p);
    assert_non_null(strstr(md, "Plots skipped: gnuplot not found"));
    assert_non_null(strstr(md, "| new |"));
    free(md);
    sw_report_summary_free(&sum);

    if (access("/usr/bin/gnuplot", X_OK) == 0) {
        ro.gnuplot = NULL;
        assert_int_equal(sw_report_build(inputs, 1, &ro, &sum, &err), 0);
        assert_string_equal(sum.plots_skipped, "");
        snprintf(p, sizeof p, "%s/plots/profile.svg", out);
        char *svg = slurp(p);
        assert_non_null(strstr(svg, "partition boundaries"));
        free(svg);
        sw_report_summary_free(&sum);
    } else {
        print_message("skip: gnuplot is not installed, the profile plot is not drawn\n");
    }

    /* bad input: a missing file and a file with no records are errors */
    const char *missing[] = { "/nonexistent/r.jsonl" };
    assert_int_equal(sw_report_build(missing, 1, &ro, &sum, &err), -1);
    assert_non_null(strstr(err.msg, "cannot open '/nonexistent/r.jsonl'"));
    f = fopen(in, "w");
    fputs("not json\n", f);
    fclose(f);
    assert_int_equal(sw_report_build(inputs, 1, &ro, &sum, &err), -1);
    assert_non_null(strstr(err.msg, "no result records"));
    rm_rf(dir);
}

/* A real (tiny) matrix run, then its report. */
static void test_matrix_to_report(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "tiny.ini",
                                            "[matrix]\nname = tiny\ndatasets = checker-16\nvariants = serial, old, new\n"
                                            "threads = 1, 2\nframes = 2\nwarmup = 0\nreps = 1\nsize = 48\n",
                                            &err), 0);
    sw_matrix_run_opts ro = { .out_dir = dir };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.ok, 5);
    sw_matrix_free(&m);
    char in[256], out[256], p[512];
    snprintf(in, sizeof in, "%s/results.jsonl", dir);
    snprintf(out, sizeof out, "%s/report", dir);
    const char *inputs[] = { in };
    sw_report_opts rro = { .out_dir = out, .no_plots = 1 };
    sw_report_summary sum;
    if (sw_report_build(inputs, 1, &rro, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    assert_int_equal(sum.ok, 5);
    snprintf(p, sizeof p, "%s/report.md", out);
    char *md = slurp(p);
    assert_non_null(strstr(md, "### Frame time, checker-16"));
    assert_non_null(strstr(md, "| serial |"));
    assert_non_null(strstr(md, "| old |"));
    assert_non_null(strstr(md, "| new |"));
    assert_non_null(strstr(md, "| new/old |"));
    /* every variant renders the same frame, and the report says so */
    assert_non_null(strstr(md, "all 5 cells rendered the bit-identical image"));
    free(md);
    snprintf(p, sizeof p, "%s/report.html", out);
    char *html = slurp(p);
    assert_int_equal(count(html, "src=\"data:image/png;base64,"), 1);
    free(html);
    snprintf(p, sizeof p, "%s/breakdown.csv", out);
    char *csv = slurp(p);
    assert_int_equal(count(csv, "\n"), 1 + 5);
    /* busy and memory: a number with its provenance, or the unavailable
     * reason in the number's place, never an empty or made-up 0 */
    static const char *const provs[] = { "measured", "scaled", "derived", "modelled", "simulated", "unavailable:" };
    char *save = NULL;
    int rows = 0;
    for (char *ln = strtok_r(csv, "\n", &save); ln; ln = strtok_r(NULL, "\n", &save)) {
        if (!strncmp(ln, "dataset,", 8))
            continue;
        char *f[32];
        int nf = 0;
        for (char *q = ln, *c; nf < 32 && q; q = c ? c + 1 : NULL) {
            c = strchr(q, ',');
            if (c)
                *c = '\0';
            f[nf++] = q;
        }
        assert_int_equal(nf, 21);
        for (int k = 4; k <= 7; k += 3) {
            const char *val = f[k], *prov = f[k + 2];
            int known = 0;
            for (size_t i = 0; i < SW_ARRAY_LEN(provs); i++)
                known |= !strncmp(prov, provs[i], strlen(provs[i]));
            if (!known || !*val || (!strncmp(prov, "unavailable:", 12) && strcmp(val, prov)))
                fail_msg("breakdown.csv row %d: value '%s' with provenance '%s'", rows + 1, val, prov);
        }
        assert_string_equal(f[19], "measured");
        rows++;
    }
    assert_int_equal(rows, 5);
    free(csv);
    sw_report_summary_free(&sum);

    /* the same dataset over 3 frames, reported with the first run: two last
     * frames, each compared only with its own cells */
    char dir3[64];
    snprintf(dir3, sizeof dir3, "%s/three", dir);
    assert_int_equal(sw_matrix_parse_string(&m, "tiny3.ini",
                                            "[matrix]\nname = tiny3\ndatasets = checker-16\nvariants = serial, new\n"
                                            "threads = 1\nframes = 3\nwarmup = 0\nreps = 1\nsize = 48\n",
                                            &err), 0);
    sw_matrix_run_opts ro3 = { .out_dir = dir3 };
    assert_int_equal(sw_matrix_run(&m, &ro3, &st, &err), SW_MATRIX_OK);
    sw_matrix_free(&m);
    char in3[128], out2[128];
    snprintf(in3, sizeof in3, "%s/results.jsonl", dir3);
    snprintf(out2, sizeof out2, "%s/report2", dir);
    const char *both[] = { in, in3 };
    sw_report_opts rro2 = { .out_dir = out2, .no_plots = 1 };
    if (sw_report_build(both, 2, &rro2, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    snprintf(p, sizeof p, "%s/report.md", out2);
    md = slurp(p);
    assert_null(strstr(md, "differ"));
    assert_non_null(strstr(md, "checker-16 (2 frames"));
    assert_non_null(strstr(md, "checker-16 (3 frames"));
    assert_non_null(strstr(md, "all 5 cells rendered the bit-identical image"));
    assert_non_null(strstr(md, "all 2 cells rendered the bit-identical image"));
    free(md);
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

/* A simulated record by hand: total misses by class, an optional sweep
 * (sizes in bytes, miss rates), on 2 frames. */
static void put_sim(FILE *f, const char *variant, int P, unsigned line, double refs, const double kinds[5],
                    int nsweep, const double *sizes, const double *rates)
{
    double misses = 0;
    for (int k = 0; k < 5; k++)
        misses += kinds[k];
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"simulated\",\"matrix\":\"hand\","
            "\"cell\":\"sim/%s/P%d/line%u\",\"status\":\"ok\",\"config\":{\"dataset\":\"mri-x\",\"variant\":\"%s\","
            "\"threads\":%d,\"frames\":2,\"chunk_source\":\"given\"},"
            "\"result\":{\"frame_ms\":{\"median\":%g,\"p25\":1,\"p75\":2,\"n\":2}},\"threads\":[],"
            "\"sim\":{\"machine\":\"sim-dsm\",\"procs\":%d,\"cache_size\":1048576,\"line\":%u,\"assoc\":4,"
            "\"override\":{\"cache_size\":0,\"line\":%u,\"assoc\":0},"
            "\"time_s\":{\"busy\":1.5,\"stall\":0.5,\"sync\":0.1,\"idle\":0},"
            "\"total\":{\"refs\":%.0f,\"misses\":%.0f,\"upgrades\":7,\"cold\":%.0f,\"capacity\":%.0f,\"conflict\":%.0f,"
            "\"true_sharing\":%.0f,\"false_sharing\":%.0f},\"sweep\":[",
            variant, P, line, variant, P, 100.0 / P, P, line, line == 64 ? 0 : line, refs, misses, kinds[0], kinds[1],
            kinds[2], kinds[3], kinds[4]);
    for (int i = 0; i < nsweep; i++)
        fprintf(f, "%s{\"cache_size\":%.0f,\"miss_rate\":%g}", i ? "," : "", sizes[i], rates[i]);
    fprintf(f, "]}}\n");
}

static char *sim_report(const char *dir, int good, sw_report_summary *sum)
{
    char in[256], out[256], p[512];
    snprintf(in, sizeof in, "%s/%s.jsonl", dir, good ? "good" : "bad");
    snprintf(out, sizeof out, "%s/report-%s", dir, good ? "good" : "bad");
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    static const double sizes[4] = { 1024, 4096, 16384, 65536 };
    /* a knee that moves: removes 90% of the removable misses at sizes[k] */
    static const double knee[4][4] = { { 0.30, 0.10, 0.10, 0.10 }, { 0.30, 0.29, 0.10, 0.10 },
                                       { 0.30, 0.29, 0.28, 0.10 }, { 0.30, 0.10, 0.10, 0.10 } };
    const int Ps[2] = { 16, 32 };
    for (int i = 0; i < 2; i++) {
        int P = Ps[i];
        /* true sharing: old 1000 a run; new 100 (good) or 3000 (bad) */
        double old_k[5] = { 100, 20, 5, 1000, 3 }, new_k[5] = { 100, 20, 5, good ? 100 : 3000, 3 };
        /* working sets: good: new shrinks (64K -> 16K), old stays (16K, 16K);
         * bad: new grows (16K -> 64K), old shrinks (64K -> 4K) */
        const double *nr = good ? knee[i == 0 ? 2 : 1] : knee[i == 0 ? 1 : 2];
        const double *or = good ? knee[1] : knee[i == 0 ? 2 : 3];
        put_sim(f, "old", P, 64, 10000, old_k, 4, sizes, or);
        put_sim(f, "new", P, 64, 10000, new_k, 4, sizes, nr);
    }
    /* line sizes at P = 32: a table of its own */
    double k2[5] = { 50, 10, 2, 500, 1 };
    put_sim(f, "new", 32, 128, 10000, k2, 0, NULL, NULL);
    fclose(f);
    const char *inputs[] = { in };
    sw_report_opts ro = { .out_dir = out, .no_plots = 1 };
    sw_error err = { { 0 }, 0 };
    if (sw_report_build(inputs, 1, &ro, sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    snprintf(p, sizeof p, "%s/report.md", out);
    return slurp(p);
}

static void test_sim_findings(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_report_summary sum;
    char *md = sim_report(dir, 1, &sum);
    assert_int_equal(sum.ok, 5);
    assert_non_null(strstr(md, "## Simulated memory behaviour"));
    assert_non_null(strstr(md, "(a) True-sharing misses of new far below old at P ≥ 16"));
    assert_non_null(strstr(md, "): holds. 2 comparisons; new/old from 0.100 to 0.100"));
    assert_non_null(strstr(md, "P=32, matrix hand: 50 vs 500 a frame (new/old 0.100)"));   /* per frame: 2 frames */
    assert_non_null(strstr(md, "(b) New's working set shrinks with P"));
    assert_non_null(strstr(md, "P=16 64 KB P=32 16 KB"));
    assert_non_null(strstr(md, "(c) Old's working set does not shrink with P (same measure): holds"));
    /* each finding its own paragraph, and the heading after them on a line of its own */
    assert_non_null(strstr(md, "\n\n(b) New's working set shrinks with P"));
    assert_non_null(strstr(md, "\n\n(c) Old's working set"));
    assert_non_null(strstr(md, "\n\n### Misses by type vs P, mri-x on sim-dsm"));
    /* the tables: misses per 1000 references, and the line-size table */
    assert_non_null(strstr(md, "Misses by type vs P, mri-x on sim-dsm (1024 KB, 64 B lines, 4-way) [simulated]"));
    assert_non_null(strstr(md, "| old | 32 | 5000 | 11.280% | 10.000 | 2.000 | 0.500 | 100.000 | 0.300 | 112.800 | 0.700 |"));
    assert_non_null(strstr(md, "Misses by type vs line size, mri-x on sim-dsm at P=32"));
    assert_non_null(strstr(md, "Miss rate vs cache size, mri-x on sim-dsm (64 B lines, 4-way) [simulated]"));
    /* simulated time in the breakdown table, with its provenance */
    assert_non_null(strstr(md, "mri-x on sim-dsm (simulated)"));
    assert_non_null(strstr(md, "[simulated]"));
    free(md);
    sw_report_summary_free(&sum);

    /* the same shapes with new worse than old: the text must turn */
    md = sim_report(dir, 0, &sum);
    assert_non_null(strstr(md, "at most 0.5): does not hold. 2 comparisons; new/old from 3.000 to 3.000"));
    assert_non_null(strstr(md, "at the smallest): does not hold (0 of 1 sweep shrink"));
    assert_non_null(strstr(md, "(same measure): does not hold: old's shrinks too"));
    assert_null(strstr(md, "): holds."));
    free(md);
    sw_report_summary_free(&sum);
    char p[512];
    snprintf(p, sizeof p, "%s/report-bad/sim.csv", dir);
    char *csv = slurp(p);
    assert_int_equal(count(csv, "\n"), 1 + 5);
    assert_non_null(strstr(csv, "mri-x,sim-dsm,new,32,1048576,64,4,2,10000,3128,100,20,5,3000,3,7,"));
    free(csv);
    rm_rf(dir);
}

/* A tiny simulated matrix, interrupted and resumed, then reported. */
static void test_sim_matrix_to_report(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "tinysim.ini",
                                            "[matrix]\ndatasets = checker-16\nvariants = old, new\nframes = 1\n"
                                            "size = 32\n[sim]\nmachines = sim-dsm\nprocs = 1, 2\n"
                                            "sweep_cache = 1K, 2K, 4K, 8K\n",
                                            &err), 0);
    sw_matrix_run_opts ro = { .out_dir = dir, .max_cells = 2 };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_STOPPED);
    ro.max_cells = 0;
    ro.resume = 1;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.run, 2);
    assert_int_equal(st.skipped, 2);
    sw_matrix_free(&m);
    char in[256], out[256], p[512];
    snprintf(in, sizeof in, "%s/results.jsonl", dir);
    snprintf(out, sizeof out, "%s/report", dir);
    const char *inputs[] = { in };
    sw_report_opts rro = { .out_dir = out, .no_plots = 1 };
    sw_report_summary sum;
    if (sw_report_build(inputs, 1, &rro, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    assert_int_equal(sum.ok, 4);
    snprintf(p, sizeof p, "%s/report.md", out);
    char *md = slurp(p);
    /* the findings are there and follow from these records: no P >= 16 here */
    assert_non_null(strstr(md, "### Do the paper's findings hold here? [simulated]"));
    assert_non_null(strstr(md, "at most 0.5): cannot be judged here: no old and new simulated records at the same P ≥ 16"));
    assert_non_null(strstr(md, "(b) New's working set shrinks with P"));
    assert_non_null(strstr(md, "checker-16 on sim-dsm: P=1 "));
    assert_non_null(strstr(md, "Misses by type vs P, checker-16 on sim-dsm (1024 KB, 64 B lines, 4-way) [simulated]"));
    assert_non_null(strstr(md, "Miss rate vs cache size, checker-16 on sim-dsm"));
    assert_non_null(strstr(md, "| working set |"));
    assert_non_null(strstr(md, "Frame time, checker-16 on sim-dsm (simulated)"));
    free(md);
    snprintf(p, sizeof p, "%s/sim.csv", out);
    char *csv = slurp(p);
    assert_int_equal(count(csv, "\n"), 1 + 4);
    free(csv);
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_hand_records),
    cmocka_unit_test(test_no_gnuplot_and_profile),
    cmocka_unit_test(test_matrix_to_report),
    cmocka_unit_test(test_sim_findings),
    cmocka_unit_test(test_sim_matrix_to_report),
};

SW_TEST_MAIN("report", tests)
