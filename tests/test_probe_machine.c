/* The simulator's `host` machine written from a probe parses as a machine. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sw_test.h"
#include "sim_machine.h"
#include "sw_probe_machine.h"

static void fake_probe(sw_host_probe *p)
{
    memset(p, 0, sizeof *p);
    snprintf(p->host.cpu_model, sizeof p->host.cpu_model, "Test CPU");
    p->host.logical_cpus = 8;
    p->host.numa_nodes = 2;
    p->host.ncaches = 3;
    sw_host_cache c1 = { 1, "data", 49152, 64, 12, 1, 8 };
    sw_host_cache ci = { 1, "instruction", 32768, 64, 8, 1, 8 };
    sw_host_cache c2 = { 2, "unified", 1 << 20, 64, 16, 1, 8 };
    p->host.caches[0] = c1;
    p->host.caches[1] = ci;
    p->host.caches[2] = c2;
    p->nlevels = 2;
    snprintf(p->levels[0].name, sizeof p->levels[0].name, "L1d");
    p->levels[0].ns = 1.0;
    snprintf(p->levels[1].name, sizeof p->levels[1].name, "L2");
    p->levels[1].ns = 4.0;
    p->npoints = 1;
    p->points[0].bytes = 64 << 20;
    p->points[0].ns = 100.0;
}

static void test_host_machine_parses(void **state)
{
    (void)state;
    sw_host_probe *p = calloc(1, sizeof *p);
    assert_non_null(p);
    fake_probe(p);
    char text[8192];
    sw_error err = { { 0 }, 0 };
    int n = sw_probe_machine_text(p, text, sizeof text, &err);
    assert_true(n > 0);
    sim_machine m;
    int rc = sim_machine_parse(text, "host.machine", &m, &err);
    if (rc)
        fprintf(stderr, "%s\n%s\n", err.msg, text);
    assert_int_equal(rc, 0);
    assert_string_equal(m.name, "host");
    assert_int_equal(m.procs_per_node, 4);             /* 8 CPUs over 2 nodes */
    assert_true(fabs(m.clock_mhz - 4000.0) < 1.0);     /* 4 cycles per 1 ns L1 hit */
    assert_int_equal(m.nlevels, 2);                     /* instruction cache left out */
    assert_int_equal((int)m.level[0].size, 32768);      /* 48 KiB 12-way rounded to 32 KiB 8-way */
    assert_int_equal((int)m.level[0].assoc, 8);
    assert_int_equal((int)m.level[1].hit, 16);          /* 4 ns at 4 GHz */
    assert_int_equal((int)m.lat.local, 400);            /* the largest working set, 100 ns */
    assert_true(m.lat.remote_2hop > m.lat.local && m.lat.remote_3hop > m.lat.remote_2hop);
    free(p);
}

static void test_no_latency_is_an_error(void **state)
{
    (void)state;
    sw_host_probe *p = calloc(1, sizeof *p);
    assert_non_null(p);
    fake_probe(p);
    p->nlevels = 0;
    char text[8192];
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_probe_machine_text(p, text, sizeof text, &err), -1);
    assert_non_null(strstr(err.msg, "latency"));
    free(p);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_host_machine_parses),
    cmocka_unit_test(test_no_latency_is_an_error),
};

SW_TEST_MAIN("probe_machine", tests)
