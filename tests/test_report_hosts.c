/* Reports over records of several machines: the machines table (with and
 * without a probe), per-machine tables, new/old per machine. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_report.h"
#include "sw_test.h"
#include "sw_test_fs.h"

static const char *const probed =
    "\"host\":{\"hostname\":\"fast\",\"cpu_model\":\"Big CPU\",\"logical_cpus\":16,\"physical_cores\":8,"
    "\"caches\":[{\"name\":\"L1d\",\"size\":49152,\"shared_pus\":1},{\"name\":\"L2\",\"size\":2097152,\"shared_pus\":2},"
    "{\"name\":\"L3\",\"size\":33554432,\"shared_pus\":16}],\"kernel\":\"Linux 6.1\",\"compiler\":\"gcc 12\","
    "\"commit\":\"abc\",\"probe\":{\"created\":1,\"latency_ns\":{\"L1d\":1.25,\"L2\":4.5,\"L3\":15,\"DRAM\":88},"
    "\"copy_gbps\":{\"1\":12.5,\"16\":80}}}";
static const char *const unprobed =
    "\"host\":{\"hostname\":\"slow\",\"cpu_model\":\"Small CPU\",\"logical_cpus\":2,\"physical_cores\":2,"
    "\"caches\":[{\"name\":\"L1d\",\"size\":32768,\"shared_pus\":1}],\"kernel\":\"Linux 5.10\","
    "\"probe\":\"unavailable:no-probe (run shearbench probe)\"}";

static void put(FILE *f, const char *variant, int P, double med, const char *host)
{
    fprintf(f,
            "{\"schema\":\"shearbench.result/1\",\"kind\":\"native\",\"matrix\":\"m\",\"cell\":\"brain/%s/P%d\","
            "\"status\":\"ok\",\"config\":{\"dataset\":\"brain\",\"variant\":\"%s\",\"threads\":%d,\"chunk\":4,"
            "\"steal_chunk\":2,\"chunk_source\":\"model\"},\"result\":{\"frame_ms\":{\"median\":%g,\"p25\":%g,"
            "\"p75\":%g,\"n\":10}},\"threads\":[{\"tid\":0,\"phases\":{\"composite\":{\"total_s\":1,\"wait_s\":{}}},"
            "\"idle_s\":0}],%s}\n",
            variant, P, variant, P, med, med * 0.9, med * 1.1, host);
}

static void test_two_hosts(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_rhosts_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char a[256], b[256], out[256];
    snprintf(a, sizeof a, "%s/a.jsonl", dir);
    snprintf(b, sizeof b, "%s/b.jsonl", dir);
    snprintf(out, sizeof out, "%s/report", dir);
    FILE *f = fopen(a, "w");
    put(f, "serial", 1, 10, probed);
    put(f, "old", 2, 6, probed);
    put(f, "new", 2, 4.5, probed);
    fclose(f);
    f = fopen(b, "w");
    /* the same cells (same cell ids) on another machine: not pooled with the first */
    put(f, "serial", 1, 20, unprobed);
    put(f, "old", 2, 16, unprobed);
    put(f, "new", 2, 10, unprobed);
    fclose(f);
    sw_report_opts ro = { .out_dir = out, .no_plots = 1 };
    sw_report_summary sum;
    sw_error err = { { 0 }, 0 };
    const char *in[] = { a, b };
    if (sw_report_build(in, 2, &ro, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    assert_int_equal(sum.ok, 6);
    const char *t = sum.terminal;
    assert_non_null(strstr(t, "Machines the records were measured on"));
    assert_non_null(strstr(t, "Big CPU"));
    assert_non_null(strstr(t, "16 / 8"));
    assert_non_null(strstr(t, "48 KiB"));
    assert_non_null(strstr(t, "32 MiB (shared)"));
    assert_non_null(strstr(t, "1.2 / 4.5 / 15.0 / 88.0"));
    assert_non_null(strstr(t, "12.5 / 80.0 (16)"));
    assert_non_null(strstr(t, "no probe"));
    assert_non_null(strstr(t, "Frame time, brain on fast"));
    assert_non_null(strstr(t, "Frame time, brain on slow"));
    assert_non_null(strstr(t, "new/old per machine"));
    assert_non_null(strstr(t, "0.750"));       /* 4.5 / 6 on fast */
    assert_non_null(strstr(t, "0.625"));       /* 10 / 16 on slow */
    char p[512];
    snprintf(p, sizeof p, "%s/report.md", out);
    char *md = slurp(p);
    assert_non_null(strstr(md, "## Machines"));
    assert_non_null(strstr(md, "Hosts: 2 machines"));
    free(md);
    sw_report_summary_free(&sum);

    /* one machine: the table is there, the per-machine split is not */
    const char *one[] = { a };
    if (sw_report_build(one, 1, &ro, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    assert_non_null(strstr(sum.terminal, "Machine the records were measured on"));
    assert_null(strstr(sum.terminal, "new/old per machine"));
    assert_null(strstr(sum.terminal, "brain on fast"));
    sw_report_summary_free(&sum);
    rm_rf(dir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_two_hosts),
};

SW_TEST_MAIN("report_hosts", tests)
