/* The findings table (reports/sw_report_paper.h) on hand-made records: each
 * verdict (holds, does not hold, undecidable) from records built to give it,
 * the section only for paper records, and reports/paper.md listing every
 * finding the code evaluates. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_report_paper.h"
#include "sw_test.h"
#include "sw_test_fs.h"

typedef struct rec {
    const char *machine, *dataset, *variant, *matrix, *chunk_source;
    int P, steal, chunk;
    double step, steady_ms;
    /* the steady frames' split (processor-seconds over 10 frames) */
    double busy, stall, barrier, lock, flag, idle, data;
    double true_sh, false_sh, capacity, misses, refs;
    unsigned line;
    double knee;                 /* > 0: a sweep whose knee lies there */
    int edge;                    /* the volume's longest edge */
} rec;

static void defaults(rec *r)
{
    memset(r, 0, sizeof *r);
    r->machine = "sim-dsm";
    r->dataset = "mri-brain-512";
    r->variant = "old";
    r->matrix = "paper-test";
    r->chunk_source = "tuned";
    r->P = 32;
    r->chunk = 6;
    r->steal = 2;
    r->step = 3;
    r->steady_ms = 50;
    r->busy = 6;
    r->stall = 5;
    r->barrier = 1;
    r->idle = 0.4;
    r->refs = 1e8;
    r->misses = 4e6;
    r->true_sh = 1e5;
    r->false_sh = 1e3;
    r->capacity = 1e6;
    r->edge = 512;
}

/* A steady miss-rate curve over 1 KB .. 16 MB that falls steeply up to
 * `knee` and then only slowly: the records' rule (Kneedle) finds `knee`. */
static void put_sweep(FILE *f, double knee)
{
    fprintf(f, ",\"sweep\":[");
    for (int i = 0; i < 15; i++) {
        double size = 1024.0 * (1 << i);
        double rate = size <= knee ? 0.10 - 0.08 * log2(size / 1024) / log2(knee / 1024) : 0.02 - 0.0005 * log2(size / knee);
        fprintf(f, "%s{\"cache_size\":%.0f,\"miss_rate\":%g,\"steady\":{\"miss_rate\":%g,\"frames\":10}}", i ? "," : "",
                size, rate, rate);
    }
    fprintf(f, "],\"working_set\":{\"bytes\":%.0f}", knee);
}

static void put(FILE *f, const rec *r)
{
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"simulated\",\"status\":\"ok\",\"matrix\":\"%s\","
            "\"config\":{\"dataset\":\"%s\",\"dims\":[%d,%d,%d],\"variant\":\"%s\",\"threads\":%d,\"chunk\":%d,"
            "\"steal_chunk\":%d,\"chunk_source\":\"%s\",\"frames\":12,\"step_deg\":%g},"
            "\"result\":{\"frame_ms_all\":[%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g]},"
            "\"threads\":[{\"rows\":10,\"phases\":{\"warp\":{\"total_s\":0.01,\"wait_s\":{\"flag\":0}}}}],"
            "\"sim\":{\"machine\":\"%s\",\"clock_mhz\":200,\"override\":{\"cache_size\":0,\"line\":%u,\"assoc\":0},"
            "\"first_frames\":2,\"steady_frame_ms\":{\"mean\":%g,\"frames\":10,\"from_frame\":2},"
            "\"steady_time_s\":{\"busy\":%g,\"stall\":%g,\"barrier\":%g,\"lock\":%g,\"flag\":%g,\"idle\":%g,"
            "\"data\":%g,\"diff\":0},"
            "\"steady\":{\"refs\":%g,\"misses\":%g,\"cold\":1000,\"capacity\":%g,\"conflict\":100,"
            "\"true_sharing\":%g,\"false_sharing\":%g},"
            "\"total\":{\"refs\":%g,\"misses\":%g,\"cold\":2000,\"capacity\":%g,\"conflict\":100,"
            "\"true_sharing\":%g,\"false_sharing\":%g},\"phases\":{}",
            r->matrix, r->dataset, r->edge, r->edge, r->edge * 2 / 3, r->variant, r->P, r->chunk, r->steal, r->chunk_source, r->step, 2 * r->steady_ms,
            1.5 * r->steady_ms, r->steady_ms, r->steady_ms, r->steady_ms, r->steady_ms, r->steady_ms, r->steady_ms,
            r->steady_ms, r->steady_ms, r->steady_ms, r->steady_ms, r->machine, r->line, r->steady_ms, r->busy,
            r->stall, r->barrier, r->lock, r->flag, r->idle, r->data, r->refs, r->misses, r->capacity, r->true_sh,
            r->false_sh, 1.2 * r->refs, 1.2 * r->misses, r->capacity, r->true_sh, r->false_sh);
    if (r->knee > 0)
        put_sweep(f, r->knee);
    fprintf(f, "}}\n");
}

/* old and new on sim-dsm, 512, P = 32: new at new_ms, idle new_idle */
static void put_pair(FILE *f, double old_ms, double new_ms, double new_idle)
{
    rec r;
    defaults(&r);
    r.steady_ms = old_ms;
    put(f, &r);
    r.variant = "new";
    r.steady_ms = new_ms;
    r.idle = new_idle;
    r.barrier = 0;
    r.true_sh = 3e4;
    r.false_sh = 500;
    put(f, &r);
}

static sw_paper_eval eval_file(const char *path)
{
    sw_paper_eval e;
    sw_error err = { { 0 }, 0 };
    const char *in[1] = { path };
    if (sw_paper_evaluate(in, 1, &e, &err) != 0)
        fail_msg("evaluate: %s", err.msg);
    return e;
}

static sw_paper_verdict verdict(const sw_paper_eval *e, const char *id)
{
    const sw_paper_row *r = sw_paper_find(e, id);
    if (!r)
        fail_msg("no finding '%s'", id);
    return r->verdict;
}

static void test_goal_verdicts(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_paper_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char p[300];
    snprintf(p, sizeof p, "%s/r.jsonl", dir);

    /* new/old 0.76, idle 12.9% against 3.0%: the ratio holds, the idle does not */
    FILE *f = fopen(p, "w");
    put_pair(f, 50, 38, 1.8);
    fputs("not a record\n{\"kind\":\"native\",\"status\":\"ok\"}\n", f);
    fclose(f);
    sw_paper_eval e = eval_file(p);
    assert_int_equal(e.records, 2);
    assert_int_equal(e.paper_records, 2);
    assert_int_equal(verdict(&e, "goal-dsm"), SW_PAPER_HOLDS);
    assert_non_null(strstr(sw_paper_find(&e, "goal-dsm")->number, "0.760"));
    assert_int_equal(verdict(&e, "goal-idle"), SW_PAPER_NOT);
    assert_non_null(strstr(sw_paper_find(&e, "goal-idle")->why, "new"));
    /* true sharing 3e4 against 1e5 at P = 32, but no P = 16 records */
    assert_int_equal(verdict(&e, "fig16-true"), SW_PAPER_UNDECIDABLE);
    assert_non_null(strstr(sw_paper_find(&e, "fig16-true")->why, "P=16"));
    /* always undecidable from simulated records, with the reason */
    assert_int_equal(verdict(&e, "fig2"), SW_PAPER_UNDECIDABLE);
    assert_true(strlen(sw_paper_find(&e, "fig2")->why) > 10);
    assert_int_equal(e.holds + e.not_holds + e.undecidable, e.n);
    sw_paper_eval_free(&e);

    /* new/old 0.9: does not hold; idle 0.5 s of 12.4: holds */
    f = fopen(p, "w");
    put_pair(f, 50, 45, 0.5);
    fclose(f);
    e = eval_file(p);
    assert_int_equal(verdict(&e, "goal-dsm"), SW_PAPER_NOT);
    assert_non_null(strstr(sw_paper_find(&e, "goal-dsm")->why, "0.900"));
    assert_int_equal(verdict(&e, "goal-idle"), SW_PAPER_HOLDS);
    sw_paper_eval_free(&e);

    /* only old: undecidable, naming the missing record */
    f = fopen(p, "w");
    rec r;
    defaults(&r);
    put(f, &r);
    fclose(f);
    e = eval_file(p);
    assert_int_equal(verdict(&e, "goal-dsm"), SW_PAPER_UNDECIDABLE);
    assert_non_null(strstr(sw_paper_find(&e, "goal-dsm")->why, "new 512 simulator P=32"));
    sw_paper_eval_free(&e);

    /* a given chunk is not the tuned cell: with only given-chunk records the
     * fastest of them stands in (a chunk sweep), a given steal chunk 1 is
     * what section 4.4 asks for */
    f = fopen(p, "w");
    defaults(&r);
    r.chunk_source = "given";
    r.chunk = 4;
    r.steady_ms = 60;
    put(f, &r);
    r.chunk = 8;
    r.steady_ms = 52;
    put(f, &r);
    r.variant = "new";
    r.steal = 1;
    r.steady_ms = 40;
    put(f, &r);
    fclose(f);
    e = eval_file(p);
    assert_int_equal(verdict(&e, "goal-dsm"), SW_PAPER_HOLDS);
    assert_non_null(strstr(sw_paper_find(&e, "goal-dsm")->number, "0.769"));   /* 40 / 52 */
    sw_paper_eval_free(&e);
    rm_rf(dir);
}

static void test_order_and_working_sets(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_paper_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char p[300];
    snprintf(p, sizeof p, "%s/r.jsonl", dir);
    const char *ms[5] = { "challenge", "dash", "sim-dsm", "origin2000", "svm" };
    const int ps[5] = { 16, 32, 32, 16, 32 };
    /* gains 1.1 < 1.2 < 1.3 < 1.4 < 2.0: the order holds; then SVM's below
     * the Origin's: it does not */
    for (int k = 0; k < 2; k++) {
        FILE *f = fopen(p, "w");
        for (int i = 0; i < 5; i++) {
            rec r;
            defaults(&r);
            r.machine = ms[i];
            r.P = ps[i];
            r.steady_ms = 100;
            put(f, &r);
            r.variant = "new";
            double g = i == 4 ? (k ? 1.35 : 2.0) : 1.1 + 0.1 * i;
            r.steady_ms = 100 / g;
            put(f, &r);
        }
        fclose(f);
        sw_paper_eval e = eval_file(p);
        assert_int_equal(verdict(&e, "s1-order"), k ? SW_PAPER_NOT : SW_PAPER_HOLDS);
        assert_int_equal(verdict(&e, "s1-five"), SW_PAPER_HOLDS);
        if (k)
            assert_non_null(strstr(sw_paper_find(&e, "s1-order")->why, "SVM 1.35"));
        sw_paper_eval_free(&e);
    }

    /* new's knee 64 KB at 512, P = 32: holds; 16 KB: does not */
    const double knees[2] = { 65536, 16384 };
    for (int k = 0; k < 2; k++) {
        FILE *f = fopen(p, "w");
        rec r;
        defaults(&r);
        r.variant = "new";
        r.knee = knees[k];
        put(f, &r);
        r.knee = 0;          /* the same cell without the sweep does not count for a working set */
        r.steady_ms = 10;
        put(f, &r);
        fclose(f);
        sw_paper_eval e = eval_file(p);
        assert_int_equal(verdict(&e, "fig18-64k"), k ? SW_PAPER_NOT : SW_PAPER_HOLDS);
        assert_non_null(strstr(sw_paper_find(&e, "fig18-64k")->number, k ? "16 KB" : "64 KB"));
        sw_paper_eval_free(&e);
    }

    /* old's knee over the four heads at P = 32 growing 4x a doubling of n
     * (n^2): holds; the same knee everywhere: does not */
    const char *ds[4] = { "mri-brain-128", "mri-brain-256", "mri-brain-512", "mri-brain-640" };
    const int edges[4] = { 128, 256, 512, 640 };
    const double grow[4] = { 4096, 16384, 65536, 131072 };   /* 4x a doubling: n^2.1 over the four */
    for (int k = 0; k < 2; k++) {
        FILE *f = fopen(p, "w");
        for (int i = 0; i < 4; i++) {
            rec r;
            defaults(&r);
            r.dataset = ds[i];
            r.edge = edges[i];
            r.knee = k ? 16384 : grow[i];
            put(f, &r);
        }
        fclose(f);
        sw_paper_eval e = eval_file(p);
        assert_int_equal(verdict(&e, "fig9-n2"), k ? SW_PAPER_NOT : SW_PAPER_HOLDS);
        assert_non_null(strstr(sw_paper_find(&e, "fig9-n2")->number, k ? "n^0.00" : "n^2.11"));
        /* P = 1..16 missing for the P finding */
        assert_int_equal(verdict(&e, "fig9-p"), SW_PAPER_UNDECIDABLE);
        sw_paper_eval_free(&e);
    }
    rm_rf(dir);
}

static void test_section_and_document(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_report_paper_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char p[300], csv[300];
    snprintf(p, sizeof p, "%s/r.jsonl", dir);
    snprintf(csv, sizeof csv, "%s/findings.csv", dir);
    sw_error err = { { 0 }, 0 };
    const char *in[1] = { p };
    sw_report_paper s;

    /* records of another matrix: no section, no file */
    FILE *f = fopen(p, "w");
    rec r;
    defaults(&r);
    r.matrix = "sim-misses";
    put(f, &r);
    fclose(f);
    assert_int_equal(sw_report_paper_build(in, 1, dir, &s, &err), 0);
    assert_int_equal(s.findings, 0);
    assert_string_equal(s.md, "");
    assert_int_not_equal(access(csv, F_OK), 0);
    sw_report_paper_free(&s);

    /* paper records: the table in all three texts and the CSV, one row a finding */
    f = fopen(p, "w");
    put_pair(f, 50, 38, 0.5);
    fclose(f);
    assert_int_equal(sw_report_paper_build(in, 1, dir, &s, &err), 0);
    assert_int_equal(s.findings, sw_paper_count());
    assert_non_null(strstr(s.md, "## Findings of the paper"));
    assert_non_null(strstr(s.md, "| goal-dsm |"));
    assert_non_null(strstr(s.html, "<td>goal-dsm</td>"));
    assert_non_null(strstr(s.term, "goal-dsm"));
    char *text = slurp(csv);
    assert_int_equal(count(text, "\n"), sw_paper_count() + 1);
    assert_non_null(strstr(text, "goal-dsm,goal,holds,"));
    free(text);
    sw_report_paper_free(&s);

    /* an input that cannot be read is an error */
    const char *bad[1] = { "/nonexistent/records.jsonl" };
    assert_int_equal(sw_report_paper_build(bad, 1, dir, &s, &err), -1);
    assert_non_null(strstr(err.msg, "/nonexistent/records.jsonl"));
    sw_report_paper_free(&s);

    /* the document lists every finding the code decides */
    char *doc = slurp("reports/paper.md");
    for (int i = 0; i < sw_paper_count(); i++) {
        char want[80];
        snprintf(want, sizeof want, "| %s |", sw_paper_id(i));
        if (!strstr(doc, want))
            fail_msg("reports/paper.md does not list finding '%s'", sw_paper_id(i));
    }
    free(doc);
    rm_rf(dir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_goal_verdicts),
    cmocka_unit_test(test_order_and_working_sets),
    cmocka_unit_test(test_section_and_document),
};

SW_TEST_MAIN("report_paper", tests)
