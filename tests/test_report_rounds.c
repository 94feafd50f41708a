/* Reports of matrices with rounds: pooling a cell's rounds, pairing two
 * cells round by round, failed rounds, and one-round files unchanged. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_report.h"
#include "sw_test.h"
#include "sw_test_fs.h"

/* One round of a cell as the matrix runner writes it: three frames, two
 * threads (composite 0.1 * round + 0.1 * tid, warp 0.05, idle 0.01,
 * barrier wait 0.001 * round in composite). round 0: no "round" field. */
static void put_round(FILE *f, const char *variant, int P, int round, const double fr[3])
{
    double s[3] = { fr[0], fr[1], fr[2] };
    for (int a = 0; a < 3; a++)
        for (int b = a + 1; b < 3; b++)
            if (s[b] < s[a]) {
                double t = s[a];
                s[a] = s[b];
                s[b] = t;
            }
    char rnd[64] = "";
    if (round > 0)
        snprintf(rnd, sizeof rnd, "\"round\":%d,\"rounds\":3,", round);
    int r = round > 0 ? round : 1;
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"native\",\"matrix\":\"mx\",%s\"cell\":\"ds/%s/P%d\","
            "\"status\":\"ok\",\"config\":{\"dataset\":\"ds\",\"variant\":\"%s\",\"threads\":%d,\"chunk\":4,"
            "\"steal_chunk\":2,\"chunk_source\":\"model\",\"oversubscribed\":false},"
            "\"result\":{\"frame_ms\":{\"median\":%g,\"p25\":%g,\"p75\":%g,\"n\":3},"
            "\"frame_ms_all\":[%g,%g,%g]},\"threads\":[",
            rnd, variant, P, variant, P, s[1], (s[0] + s[1]) / 2, (s[1] + s[2]) / 2, fr[0], fr[1], fr[2]);
    for (int t = 0; t < P; t++)
        fprintf(f,
                "%s{\"tid\":%d,\"phases\":{\"composite\":{\"total_s\":%g,\"wait_s\":{\"barrier\":%g,\"lock\":0,"
                "\"flag\":0}},\"warp\":{\"total_s\":0.05,\"wait_s\":{\"barrier\":0,\"lock\":0,\"flag\":0}}},"
                "\"idle_s\":0.01}",
                t ? "," : "", t, 0.1 * r + 0.1 * t, 0.001 * r);
    fprintf(f, "]}\n");
}

static void put_failed_round(FILE *f, const char *variant, int P, int round, const char *reason)
{
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"native\",\"matrix\":\"mx\",\"round\":%d,\"rounds\":3,"
            "\"cell\":\"ds/%s/P%d\",\"status\":\"failed\",\"reason\":\"%s\",\"config\":{\"dataset\":\"ds\","
            "\"variant\":\"%s\",\"threads\":%d}}\n",
            round, variant, P, reason, variant, P);
}

static sw_report_summary build(const char *dir, const char *in)
{
    char out[300];
    snprintf(out, sizeof out, "%s/report", dir);
    sw_report_opts ro = { .out_dir = out, .no_plots = 1 };
    sw_report_summary sum;
    sw_error err = { { 0 }, 0 };
    const char *inputs[] = { in };
    if (sw_report_build(inputs, 1, &ro, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    return sum;
}

static void test_pooled_and_paired(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_rounds_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char in[256], p[400];
    snprintf(in, sizeof in, "%s/results.jsonl", dir);
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    /* a host drifting 2x and 4x between rounds: serial's round medians
     * 10, 20, 40; new P=2 6, 9, 21; old P=2 8, 12, 24 */
    static const double ser[3][3] = { { 9, 10, 11 }, { 19, 20, 21 }, { 39, 40, 41 } };
    static const double nw[3][3] = { { 5, 6, 7 }, { 8, 9, 10 }, { 20, 21, 22 } };
    static const double ol[3][3] = { { 7, 8, 9 }, { 11, 12, 13 }, { 23, 24, 25 } };
    static const double junk[3] = { 1000, 1000, 1000 };
    put_round(f, "serial", 1, 2, junk);          /* replaced by the later round-2 record */
    for (int r = 0; r < 3; r++) {
        put_round(f, "serial", 1, r ? r + 1 : 0, ser[r]);   /* round 1 without the field: an old record */
        put_round(f, "new", 2, r + 1, nw[r]);
        put_round(f, "old", 2, r + 1, ol[r]);
    }
    put_failed_round(f, "old", 2, 4, "crashed: round four");
    fclose(f);

    sw_report_summary sum = build(dir, in);
    assert_int_equal(sum.ok, 3);        /* cells */
    assert_int_equal(sum.failed, 0);
    assert_int_equal(sum.records, 11);
    const char *t = sum.terminal;
    /* pooled: all nine frames of a cell; serial 9 10 11 19 20 21 39 40 41 */
    assert_non_null(strstr(t, "pooled (3 rounds)"));
    assert_non_null(strstr(t, "20.00 (11.00–39.00)"));
    assert_non_null(strstr(t, "9.00 (7.00–20.00)"));     /* new: 5 6 7 8 9 10 20 21 22 */
    assert_non_null(strstr(t, "12.00 (9.00–23.00)"));    /* old */
    assert_null(strstr(t, "1000"));
    /* pooled ratios 20/9 and 9/12; paired: 10/6, 20/9, 40/21 -> median 40/21;
     * 6/8, 9/12, 21/24 -> median 0.75 */
    assert_non_null(strstr(t, "0.750"));
    assert_non_null(strstr(t, "Paired by round, ds"));
    assert_non_null(strstr(t, "1.905 (1.667–2.222, 3)"));
    assert_non_null(strstr(t, "0.750 (0.750–0.875, 3)"));
    /* the summary closes the terminal text, before the failed rounds */
    const char *summ = strstr(t, "Summary: new against serial and old");
    assert_non_null(summ);
    assert_non_null(strstr(summ, "2.222"));
    assert_non_null(strstr(summ, "1.905 (1.667–2.222, 3)"));
    assert_null(strstr(summ, "Time breakdown"));
    assert_non_null(strstr(summ, "ds/old/P2 (round 4): crashed: round four"));

    snprintf(p, sizeof p, "%s/report/paired.csv", dir);
    char *csv = slurp(p);
    assert_non_null(strstr(csv, "ds,new over serial,2,3,2.222222,1.904762,1.666667,2.222222,0,no\n"));
    assert_non_null(strstr(csv, "ds,new/old,2,3,0.750000,0.750000,0.750000,0.875000,0,no\n"));
    free(csv);
    snprintf(p, sizeof p, "%s/report/speedup.csv", dir);
    csv = slurp(p);
    assert_non_null(strstr(csv, "ds,new,new,2,4,2,no,9.000000,7.000000,20.000000,"));
    free(csv);
    /* seconds summed over rounds: per round 2 x (0.1 r + 0.06) + 0.1, r = 1..3;
     * barrier 2 x 0.001 r; imbalance of the summed composite 0.6 vs 0.9 */
    snprintf(p, sizeof p, "%s/report/breakdown.csv", dir);
    csv = slurp(p);
    assert_non_null(strstr(csv, "ds,new,2,1.860000,"));
    assert_non_null(strstr(csv, ",0.012000,0.65,"));
    assert_non_null(strstr(csv, ",measured,1.20\n"));
    free(csv);
    snprintf(p, sizeof p, "%s/report/report.md", dir);
    char *md = slurp(p);
    assert_non_null(strstr(md, "### Summary: new against serial and old"));
    assert_non_null(strstr(md, "| ds/old/P2 (round 4) | crashed: round four |"));
    free(md);
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

/* One round per cell: the record's own stats, not recomputed from its
 * frames, and no paired tables or paired.csv: as before rounds existed. */
static void test_one_round_unchanged(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_rounds_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char in[256], p[400];
    snprintf(in, sizeof in, "%s/results.jsonl", dir);
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    static const double a[3] = { 9, 10, 11 }, b[3] = { 5, 6, 7 };
    put_round(f, "serial", 1, 1, a);
    put_round(f, "new", 2, 0, b);
    fclose(f);
    sw_report_summary sum = build(dir, in);
    assert_int_equal(sum.ok, 2);
    assert_non_null(strstr(sum.terminal, "10.00 (9.50–10.50)"));   /* the record's p25/p75 */
    assert_non_null(strstr(sum.terminal, "Frame time, ds: median ms (p25–p75)\n"));
    assert_null(strstr(sum.terminal, "Paired"));
    assert_null(strstr(sum.terminal, "Summary"));
    snprintf(p, sizeof p, "%s/report/paired.csv", dir);
    assert_int_not_equal(access(p, R_OK), 0);
    sw_report_summary_free(&sum);

    /* a cell whose only rounds failed is a failed cell, with the last reason */
    f = fopen(in, "a");
    put_failed_round(f, "old", 2, 1, "first");
    put_failed_round(f, "old", 2, 2, "second");
    fclose(f);
    sum = build(dir, in);
    assert_int_equal(sum.ok, 2);
    assert_int_equal(sum.failed, 1);
    assert_non_null(strstr(sum.terminal, "ds/old/P2: second"));
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

/* A round whose median is med, with the trust fields a matrix writes:
 * the host-speed probes around the cell, the guard's verdict, the build. */
static void put_trust(FILE *f, const char *variant, int P, int round, double med, double sp_before,
                      double sp_after, int contended, const char *build)
{
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"native\",\"matrix\":\"mx\",\"round\":%d,"
            "\"rounds\":3,\"cell\":\"ds/%s/P%d\",\"status\":\"ok\",\"config\":{\"dataset\":\"ds\","
            "\"variant\":\"%s\",\"threads\":%d,\"chunk\":4,\"steal_chunk\":2,\"chunk_source\":\"model\"},"
            "\"result\":{\"frame_ms\":{\"median\":%g,\"p25\":%g,\"p75\":%g,\"n\":3},"
            "\"frame_ms_all\":[%g,%g,%g]},\"threads\":[],"
            "\"host\":{\"commit\":\"c\",\"build\":{\"id\":\"%s\",\"commit\":\"%s0000\",\"dirty\":false,"
            "\"dirty_hash\":\"\",\"compiler\":\"gcc 12\",\"flags\":\"-O2\"}},"
            "\"host_speed\":{\"before\":{\"v\":%g,\"prov\":\"measured\"},\"after\":{\"v\":%g,"
            "\"prov\":\"measured\"}},"
            "\"host_load\":{\"provenance\":\"measured\",\"why\":\"%s\"},\"contended\":%s}\n",
            round, variant, P, variant, P, med, med - 0.5, med + 0.5, med - 1, med, med + 1, build, build,
            sp_before, sp_after, contended ? "other processes used 1.50 CPUs" : "", contended ? "true" : "false");
}

static void test_drift_busy_and_sanity(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_rounds_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char in[256];
    snprintf(in, sizeof in, "%s/results.jsonl", dir);
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    /* round 2: the host's speed fell from 3.0 to 2.0 during old P=1; round
     * 3: new P=2 ran on a busy host; only round 1 is clean */
    static const struct { const char *v; int P; double med[3]; } cells[] = {
        { "serial", 1, { 10, 20, 10 } }, { "old", 1, { 10.5, 40, 10.5 } }, { "new", 1, { 10.2, 20.4, 10.2 } },
        { "old", 2, { 8, 16, 8 } },      { "new", 2, { 6, 12, 4 } },
    };
    for (int r = 1; r <= 3; r++)
        for (size_t c = 0; c < SW_ARRAY_LEN(cells); c++)
            put_trust(f, cells[c].v, cells[c].P, r, cells[c].med[r - 1], 3.0,
                      r == 2 && !strcmp(cells[c].v, "old") && cells[c].P == 1 ? 2.0 : 3.0,
                      r == 3 && !strcmp(cells[c].v, "new") && cells[c].P == 2, "aaaaaaaaaaaa");
    fclose(f);
    sw_report_summary sum = build(dir, in);
    const char *t = sum.terminal;
    assert_int_equal(sum.contended_runs, 1);
    assert_int_equal(sum.drifted_rounds, 1);
    assert_int_equal(sum.p1_disagree, 0);
    /* the opening says so */
    assert_non_null(strstr(t, "The host was busy during 1 of 15 cell runs"));
    assert_non_null(strstr(t, "other processes used 1.50 CPUs"));
    assert_non_null(strstr(t, "Host speed (a fixed reference loop"));
    assert_non_null(strstr(t, "2.00–3.00 across the matrix"));
    assert_non_null(strstr(t, "1 round moved more than 10% while it ran: ds round 2 (50%)"));
    assert_non_null(strstr(t, "Build: commit aaaaaaaaaaaa, gcc 12, -O2; build aaaaaaaaaaaa."));
    /* paired ratios from the clean round only: serial/new at P = 2 = 10/6 */
    assert_non_null(strstr(t, "1.667 (1.667–1.667, 1 of 3)"));
    /* the busy cell is marked in the frame-time, summary and breakdown tables */
    assert_non_null(strstr(t, "6.00 (5.00–11.00) †"));
    assert_true(count(t, " †") >= 3);
    /* paired tables lead: before the pooled frame times */
    assert_true(strstr(t, "Paired by round, ds") < strstr(t, "Frame time, ds"));
    /* P = 1: old +5%, new +2% (clean round) */
    assert_non_null(strstr(t, "ds: sanity check passed: at P = 1 every parallel variant is within 10% of serial "
                              "(old +5.0%, new +2.0%, paired by round)"));
    sw_report_summary_free(&sum);

    /* new at P = 1 30% slower than serial in every round, and records of
     * two builds */
    f = fopen(in, "w");
    assert_non_null(f);
    for (int r = 1; r <= 3; r++) {
        put_trust(f, "serial", 1, r, 10, 3, 3, 0, "aaaaaaaaaaaa");
        put_trust(f, "new", 1, r, 13, 3, 3, 0, "bbbbbbbbbbbb");
    }
    fclose(f);
    sum = build(dir, in);
    t = sum.terminal;
    assert_int_equal(sum.p1_disagree, 1);
    assert_int_equal(sum.contended_runs, 0);
    assert_null(strstr(t, "The host was busy"));
    assert_non_null(strstr(t, "ds: P = 1 variants disagree with serial by 30% — the host's speed drifted"));
    assert_non_null(strstr(t, "These records come from 2 different builds"));
    assert_non_null(strstr(t, "(3 records)"));
    assert_non_null(strstr(t, "No round moved more than 10%"));
    char p[400];
    snprintf(p, sizeof p, "%s/report/report.md", dir);
    char *md = slurp(p);
    assert_non_null(strstr(md, "P = 1 variants disagree with serial by 30%"));
    free(md);
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

/* One clean round of six: too few to decide alone. The unclean rounds are
 * used with it (‡), so the one clean round's outlier (new 30% slower than
 * serial) does not become the P = 1 verdict. */
static void test_one_clean_round_of_six(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_rounds_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char in[256];
    snprintf(in, sizeof in, "%s/results.jsonl", dir);
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    for (int r = 1; r <= 6; r++) {
        put_trust(f, "serial", 1, r, 10, 3.0, 3.0, 0, "aaaaaaaaaaaa");
        put_trust(f, "new", 1, r, r == 1 ? 13 : 10.2, 3.0, r == 1 ? 3.0 : 2.0, 0, "aaaaaaaaaaaa");
    }
    fclose(f);
    sw_report_summary sum = build(dir, in);
    const char *t = sum.terminal;
    assert_int_equal(sum.drifted_rounds, 5);
    assert_int_equal(sum.p1_disagree, 0);
    assert_non_null(strstr(t, "ds: sanity check passed: at P = 1 every parallel variant is within 10% of serial "
                              "(new +2.0%, paired by round), but only on rounds in which the host drifted"));
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_one_clean_round_of_six),
    cmocka_unit_test(test_pooled_and_paired),
    cmocka_unit_test(test_one_round_unchanged),
    cmocka_unit_test(test_drift_busy_and_sanity),
};

SW_TEST_MAIN("report_rounds", tests)
