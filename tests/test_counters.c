/* Tests for harness/sw_counters: event-set files, --counters choices,
 * provenance (never a 0 for a missing value), the software-event group
 * around real waits, scaling math, describe. This VM has no PMU, so the
 * hardware tests check the reasons; on a machine with one they are skipped
 * where they would not apply. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <perfmon/pfmlib.h>

#include "sw_test.h"

#include "sw_counters.h"

static void events_path(char *buf, size_t n, const char *name)
{
    char dir[1024];
    sw_error err;
    assert_int_equal(sw_counters_events_dir(dir, sizeof dir, &err), 0);
    snprintf(buf, n, "%s/%s.events", dir, name);
}

static uint64_t thread_cpu_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* Burns `ns` of this thread's CPU time (not wall time: the machine may be
 * busy with other builds). */
static void spin_ns(uint64_t ns)
{
    uint64_t t0 = thread_cpu_ns();
    volatile uint64_t x = 0;
    while (thread_cpu_ns() - t0 < ns)
        x++;
}

static void sleep_ns(long ns)
{
    struct timespec ts = { ns / 1000000000L, ns % 1000000000L };
    while (nanosleep(&ts, &ts) != 0)
        ;
}

static void shipped_sets_parse(void **state)
{
    (void)state;
    static const struct { const char *name; const char *roles[4]; } sets[] = {
        { "intel-icl", { "cycles", "instructions", "stall_mem", "stall_l3" } },
        { "intel-spr", { "cycles", "instructions", "stall_mem", "stall_l3" } },
        { "amd-zen4", { "cycles", "instructions", "stall_mem", NULL } },
        { "arm-neoverse", { "cycles", "instructions", "stall_mem", NULL } },
        { "generic", { "cycles", "instructions", "cache_misses", NULL } },
        { "software", { "task_clock", "context_switches", "page_faults", NULL } },
    };
    for (size_t i = 0; i < SW_ARRAY_LEN(sets); i++) {
        char path[1200];
        sw_event_set set;
        sw_error err = { "", 0 };
        events_path(path, sizeof path, sets[i].name);
        if (sw_event_set_load(&set, path, &err))
            fail_msg("%s", err.msg);
        assert_string_equal(set.name, sets[i].name);
        assert_true(set.short_desc[0] && set.long_desc[0]);
        assert_true(set.n_metrics > 0);
        for (int r = 0; r < 4 && sets[i].roles[r]; r++)
            assert_true(sw_event_set_find_role(&set, sets[i].roles[r]) >= 0);
    }
}

/* Each hardware set must encode on the PMU it claims. libpfm4 can be told
 * to pretend (LIBPFM_FORCE_PMU), in a child so this process keeps its own
 * libpfm4 state. Only PMUs compiled into this libpfm4 (this architecture)
 * can be checked. */
static void hardware_sets_encode_on_their_pmu(void **state)
{
    (void)state;
#if defined(__x86_64__) || defined(__i386__)
    static const struct { const char *set, *pmu; } cases[] = {
        { "intel-icl", "skl" }, { "intel-icl", "icx" }, { "intel-spr", "spr" },
        { "amd-zen4", "amd64_fam19h_zen4" },
        /* Intel's dotted spelling, as the documentation writes it. */
        { "CYCLE_ACTIVITY.STALLS_MEM_ANY", "icl" },
    };
#elif defined(__aarch64__)
    static const struct { const char *set, *pmu; } cases[] = {
        { "arm-neoverse", "arm_n2" }, { "arm-neoverse", "arm_v2" },
    };
#else
    SW_SKIP("no forced-PMU cases for this architecture (x86-64 and aarch64 only)");
#endif
    for (size_t i = 0; i < SW_ARRAY_LEN(cases); i++) {
        char path[1200];
        if (strchr(cases[i].set, '.'))
            snprintf(path, sizeof path, "%s", cases[i].set);
        else
            events_path(path, sizeof path, cases[i].set);
        fflush(NULL);
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            pfm_terminate();
            setenv("LIBPFM_FORCE_PMU", cases[i].pmu, 1);
            static sw_counters ctx;
            sw_error err;
            if (sw_counters_setup(&ctx, path, NULL, &err))
                _exit(10);
            for (int e = 0; e < ctx.set.n_events; e++)
                if (ctx.set.events[e].why == SW_UNAVAIL_NOT_ENCODABLE) {
                    fprintf(stderr, "%s on %s: %s: %s\n", cases[i].set, cases[i].pmu,
                            ctx.set.events[e].name, ctx.set.events[e].detail);
                    _exit(11 + e);
                }
            _exit(0);
        }
        int st;
        assert_int_equal(waitpid(pid, &st, 0), pid);
        assert_true(WIFEXITED(st));
        assert_int_equal(WEXITSTATUS(st), 0);
    }
}

static void assert_unavailable(const sw_value *v, sw_unavail why)
{
    char label[64];
    assert_int_equal(v->prov, SW_PROV_UNAVAILABLE);
    assert_true(isnan(v->v));
    assert_int_equal(v->why, why);
    sw_value_label(v, label, sizeof label);
    assert_memory_equal(label, "unavailable:", 12);
    assert_string_equal(label + 12, sw_unavail_name(why));
}

static void hardware_set_reports_reason_not_zero(void **state)
{
    (void)state;
    static sw_counters ctx;
    sw_error err;
    assert_int_equal(sw_counters_setup(&ctx, "generic", NULL, &err), 0);
    if (ctx.have_core_pmu)
        SW_SKIP("this machine has a PMU: no missing counter to check");
    assert_string_equal(ctx.backend->name, "perf_event");
    for (int i = 0; i < ctx.set.n_events; i++) {
        assert_int_equal(ctx.set.events[i].why, SW_UNAVAIL_NO_PMU);
        assert_non_null(strstr(ctx.set.events[i].detail, "no hardware PMU"));
    }
    sw_counter_group g;
    sw_counter_sample s0, s1, d;
    assert_int_equal(sw_counters_open(&ctx, &g, &err), 0);
    assert_int_equal(g.n_open, 0);
    assert_int_equal(sw_counters_enable(&g, &err), 0);
    assert_int_equal(sw_counters_read(&g, &s0, &err), 0);
    spin_ns(2000000);
    assert_int_equal(sw_counters_read(&g, &s1, &err), 0);
    sw_counter_sample_delta(&s1, &s0, &d);
    sw_value v;
    for (int i = 0; i < ctx.set.n_events; i++) {
        assert_int_equal(sw_counter_value(&d, i, &v), -1);
        assert_unavailable(&v, SW_UNAVAIL_NO_PMU);
    }
    assert_int_equal(sw_counters_role_value(&ctx, &d, "cycles", &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NO_PMU);
    assert_int_equal(sw_counters_role_value(&ctx, &d, "stall_mem", &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NOT_IN_SET);
    assert_int_equal(sw_counters_metric(&ctx, &d, 0, &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NO_PMU);
    sw_counters_close(&g);

    /* A CPU-specific set on a CPU libpfm4 does not see: not encodable. */
    char present[256];
    sw_counters_perf_present_pmus(present, sizeof present);
    if (!strstr(present, "icl") && !strstr(present, "skl") && !strstr(present, "skx") &&
        !strstr(present, "clx") && !strstr(present, "icx")) {
        assert_int_equal(sw_counters_setup(&ctx, "intel-icl", NULL, &err), 0);
        int stall = sw_event_set_find_role(&ctx.set, "stall_mem");
        assert_true(stall >= 0);
        assert_int_equal(ctx.set.events[stall].why, SW_UNAVAIL_NOT_ENCODABLE);
        assert_non_null(strstr(ctx.set.events[stall].detail, "libpfm4"));
    }
}

static void auto_falls_back_aloud(void **state)
{
    (void)state;
    static sw_counters ctx;
    sw_error err;
    assert_int_equal(sw_counters_setup(&ctx, "auto", NULL, &err), 0);
    assert_non_null(strstr(ctx.choice, "auto:"));
    if (ctx.have_core_pmu) {
        assert_string_equal(ctx.backend->name, "perf_event");
        return;
    }
    /* No PMU: generic was tried, nothing opened, said with the reason. */
    assert_string_equal(ctx.backend->name, "none");
    assert_string_equal(ctx.set.name, "generic");
    assert_non_null(strstr(ctx.choice, "counters none"));
    assert_non_null(strstr(ctx.choice, "unavailable:no-pmu"));
    sw_counter_group g;
    sw_counter_sample s;
    sw_value v;
    assert_int_equal(sw_counters_open(&ctx, &g, &err), 0);
    assert_int_equal(sw_counters_read(&g, &s, &err), 0);
    assert_int_equal(sw_counters_role_value(&ctx, &s, "instructions", &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NO_PMU);
    sw_counters_close(&g);

    assert_int_equal(sw_counters_setup(&ctx, "none", NULL, &err), 0);
    assert_string_equal(ctx.backend->name, "none");
    assert_int_equal(sw_counters_role_value(&ctx, &s, "cycles", &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_DISABLED);
}

static void software_group_counts_around_waits(void **state)
{
    (void)state;
    static sw_counters ctx;
    sw_error err;
    assert_int_equal(sw_counters_setup(&ctx, "software", NULL, &err), 0);
    int tc = sw_event_set_find_role(&ctx.set, "task_clock");
    int pf = sw_event_set_find_role(&ctx.set, "page_faults");
    assert_true(tc >= 0 && pf >= 0);
    for (int i = 0; i < ctx.set.n_events; i++)
        assert_int_equal(ctx.set.events[i].why, SW_UNAVAIL_NONE);

    sw_counter_group g;
    sw_counter_sample s[4], d;
    sw_value v;
    assert_int_equal(sw_counters_open(&ctx, &g, &err), 0);
    assert_int_equal(g.n_open, ctx.set.n_events);
    assert_int_equal(g.fd[0], g.leader); /* no cycles event: the first leads */
    assert_int_equal(sw_counters_enable(&g, &err), 0);
    assert_int_equal(sw_counters_read(&g, &s[0], &err), 0);
    spin_ns(30000000);                    /* work: 30 ms on the CPU */
    assert_int_equal(sw_counters_read(&g, &s[1], &err), 0);
    sleep_ns(30000000);                   /* a wait off the CPU */
    assert_int_equal(sw_counters_read(&g, &s[2], &err), 0);
    size_t bytes = 8u << 20;              /* first touch: page faults */
    char *mem = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    assert_true(mem != MAP_FAILED);
    for (size_t k = 0; k < bytes; k += 4096)
        mem[k] = 1;
    assert_int_equal(sw_counters_read(&g, &s[3], &err), 0);
    munmap(mem, bytes);

    for (int k = 1; k < 4; k++) {
        assert_true(s[k].count[tc] >= s[k - 1].count[tc]);
        assert_true(s[k].time_enabled > s[k - 1].time_enabled);
    }
    sw_counter_sample_delta(&s[1], &s[0], &d);
    assert_int_equal(sw_counter_value(&d, tc, &v), 0);
    assert_int_equal(v.prov, SW_PROV_MEASURED);
    assert_float_equal(v.ratio, 1.0, 0.0);
    assert_true(v.v >= 25e6 && v.v <= 0.2e9);       /* ~30 ms of task clock */
    sw_counter_sample_delta(&s[2], &s[1], &d);
    assert_int_equal(sw_counter_value(&d, tc, &v), 0);
    assert_true(v.v < 10e6);                         /* sleeping is not on-CPU */
    /* A per-thread group's context is active only while the thread runs,
     * so time_enabled does not grow during the sleep either. */
    assert_true(d.time_enabled < 10000000);
    sw_counter_sample_delta(&s[3], &s[2], &d);
    assert_int_equal(sw_counter_value(&d, pf, &v), 0);
    assert_true(v.v >= 1000);                        /* 2048 pages touched */

    sw_counter_sample acc = { 0 };
    sw_counter_sample_delta(&s[1], &s[0], &d);
    sw_counter_sample_add(&acc, &d);
    sw_counter_sample_delta(&s[3], &s[2], &d);
    sw_counter_sample_add(&acc, &d);
    assert_int_equal(acc.count[tc], (s[1].count[tc] - s[0].count[tc]) + (s[3].count[tc] - s[2].count[tc]));
    assert_int_equal(sw_counters_metric(&ctx, &acc, 0, &v), 0);
    assert_int_equal(v.prov, SW_PROV_DERIVED);

    char buf[4096];
    sw_counters_describe(&ctx, &g, buf, sizeof buf);
    assert_non_null(strstr(buf, "task-clock"));
    assert_non_null(strstr(buf, "opened (leader)"));
    assert_null(strstr(buf, "unavailable"));
    assert_int_equal(sw_counters_disable(&g, &err), 0);
    sw_counters_close(&g);
    assert_int_equal(g.leader, -1);
}

typedef struct thread_arg {
    const sw_counters *ctx;
    uint64_t spin;
    double task_clock;
    int rc;
} thread_arg;

static void *counted_thread(void *p)
{
    thread_arg *a = p;
    sw_counter_group g;
    sw_counter_sample s0, s1, d;
    sw_value v;
    sw_error err;
    a->rc = -1;
    if (sw_counters_open(a->ctx, &g, &err) || sw_counters_enable(&g, &err) ||
        sw_counters_read(&g, &s0, &err))
        return NULL;
    spin_ns(a->spin);
    if (sw_counters_read(&g, &s1, &err))
        return NULL;
    sw_counter_sample_delta(&s1, &s0, &d);
    if (sw_counters_role_value(a->ctx, &d, "task_clock", &v) == 0) {
        a->task_clock = v.v;
        a->rc = 0;
    }
    sw_counters_close(&g);
    return NULL;
}

/* pid = 0 counts the calling thread only: two threads doing 5 ms and 40 ms
 * of work see their own time, not the sum. */
static void groups_are_per_thread(void **state)
{
    (void)state;
    static sw_counters ctx;
    sw_error err;
    assert_int_equal(sw_counters_setup(&ctx, "software", NULL, &err), 0);
    thread_arg a[2] = { { &ctx, 5000000, 0, -1 }, { &ctx, 40000000, 0, -1 } };
    pthread_t t[2];
    for (int i = 0; i < 2; i++)
        assert_int_equal(pthread_create(&t[i], NULL, counted_thread, &a[i]), 0);
    for (int i = 0; i < 2; i++)
        pthread_join(t[i], NULL);
    assert_int_equal(a[0].rc, 0);
    assert_int_equal(a[1].rc, 0);
    assert_true(a[0].task_clock >= 3e6 && a[0].task_clock < 20e6);
    assert_true(a[1].task_clock >= 30e6);
}

static void scaling_math(void **state)
{
    (void)state;
    sw_counter_sample s;
    sw_value v;
    memset(&s, 0, sizeof s);
    s.n = 3;
    s.time_enabled = 1000;
    s.time_running = 250;            /* on the PMU a quarter of the time */
    s.count[0] = 100;
    s.count[1] = 40;
    s.why[2] = SW_UNAVAIL_NOT_SUPPORTED;
    assert_int_equal(sw_counter_value(&s, 0, &v), 0);
    assert_int_equal(v.prov, SW_PROV_SCALED);
    assert_float_equal(v.v, 400.0, 1e-9);
    assert_float_equal(v.ratio, 0.25, 1e-12);
    char label[64];
    assert_string_equal(sw_value_label(&v, label, sizeof label), "scaled");
    assert_int_equal(sw_counter_value(&s, 2, &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NOT_SUPPORTED);
    assert_int_equal(sw_counter_value(&s, 7, &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NOT_IN_SET);

    s.time_running = 1000;
    assert_int_equal(sw_counter_value(&s, 0, &v), 0);
    assert_int_equal(v.prov, SW_PROV_MEASURED);
    assert_float_equal(v.v, 100.0, 0.0);

    /* Opened, enabled, never on the PMU: not scheduled, not 0. */
    s.time_running = 0;
    assert_int_equal(sw_counter_value(&s, 0, &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NOT_SCHEDULED);

    /* Deltas scale by their own window. */
    sw_counter_sample a = s, b = s, d;
    a.time_enabled = 1000, a.time_running = 1000, a.count[0] = 100;
    b.time_enabled = 3000, b.time_running = 2000, b.count[0] = 600;
    sw_counter_sample_delta(&b, &a, &d);
    assert_int_equal(sw_counter_value(&d, 0, &v), 0);
    assert_int_equal(v.prov, SW_PROV_SCALED);
    assert_float_equal(v.v, 500.0 * 2.0, 1e-9);
    assert_float_equal(v.ratio, 0.5, 1e-12);
    assert_int_equal(sw_counter_value(&d, 2, &v), -1);

    /* Metrics over scaled inputs are derived and keep the ratio; a zero
     * denominator or a missing input gives no number. */
    static sw_counters ctx;
    sw_error err;
    memset(&ctx, 0, sizeof ctx);
    ctx.backend = &sw_counters_backend_perf;
    assert_int_equal(sw_event_set_parse(&ctx.set,
                                        "SHORT t\nEVENTSET\nc cycles\ni instructions\nm stall_mem\n"
                                        "METRICS\ncpi = c_/x\n", "t.events", &err), -1);
    assert_non_null(strstr(err.msg, "t.events:7: key 'cpi'"));
    assert_int_equal(sw_event_set_parse(&ctx.set,
                                        "SHORT t\nEVENTSET\nc cycles\ni instructions\nm stall_mem\n"
                                        "METRICS\ncpi = cycles / instructions\n"
                                        "busy = (cycles - stall_mem) * 2 + -1\n", "t.events", &err), 0);
    d.count[1] = 10;
    d.why[1] = 0;
    assert_int_equal(sw_counters_metric(&ctx, &d, 0, &v), 0);
    assert_int_equal(v.prov, SW_PROV_DERIVED);
    assert_float_equal(v.v, 1000.0 / 20.0, 1e-9);
    assert_float_equal(v.ratio, 0.5, 1e-12);
    assert_int_equal(sw_counters_metric(&ctx, &d, 1, &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_NOT_SUPPORTED);
    d.count[1] = 0;
    assert_int_equal(sw_counters_metric(&ctx, &d, 0, &v), -1);
    assert_unavailable(&v, SW_UNAVAIL_UNDEFINED);
    d.why[2] = 0;
    d.count[2] = 100;
    assert_int_equal(sw_counters_metric(&ctx, &d, 1, &v), 0);
    assert_float_equal(v.v, (1000.0 - 200.0) * 2.0 - 1.0, 1e-9);
}

static void bad_event_files_name_line_and_key(void **state)
{
    (void)state;
    static const struct { const char *text, *expect; } cases[] = {
        { "SHORT x\nEVENTS\ncycles cycles\n", "bad.events:2: key 'EVENTS': unknown key" },
        { "SHORT x\nEVENTSET\n\ncycles\n", "bad.events:4: key 'cycles': missing role" },
        { "SHORT x\nEVENTSET\ncycles cylces\n", "bad.events:3: key 'cycles': unknown role 'cylces'" },
        { "SHORT x\nEVENTSET\ncycles cycles\ncpu-cycles cycles\n", "bad.events:4: key 'cpu-cycles': role 'cycles' given twice" },
        { "SHORT x\nEVENTSET\na cycles extra\n", "bad.events:3: key 'a': unexpected 'extra'" },
        { "EVENTSET\ncycles cycles\n", "bad.events:2: key 'SHORT': missing" },
        { "SHORT x\n", "key 'EVENTSET': no events" },
        { "SHORT x\nMETRICS\n", "bad.events:2: key 'METRICS': must follow EVENTSET" },
        { "SHORT x\nSHORT y\n", "bad.events:2: key 'SHORT': given twice" },
        { "# c\nSHORT x\nEVENTSET\ncycles cycles\nMETRICS\ncpi cycles\n", "bad.events:6: key 'cpi': expected 'name = formula'" },
        { "SHORT x\nEVENTSET\ncycles cycles\nMETRICS\ncpi = cycles / (instructions\n", "bad.events:5: key 'cpi': unknown role 'instructions'" },
        { "SHORT x\nEVENTSET\ncycles cycles\nMETRICS\ncpi = (cycles\n", "bad.events:5: key 'cpi': expected ')'" },
        { "SHORT x\nEVENTSET\ncycles cycles\nMETRICS\ncpi = cycles cycles\n", "bad.events:5: key 'cpi': unexpected 'cycles'" },
    };
    sw_event_set set;
    for (size_t i = 0; i < SW_ARRAY_LEN(cases); i++) {
        sw_error err = { "", 0 };
        assert_int_equal(sw_event_set_parse(&set, cases[i].text, "bad.events", &err), -1);
        if (!strstr(err.msg, cases[i].expect))
            fail_msg("case %zu: got '%s', want '%s'", i, err.msg, cases[i].expect);
        assert_int_equal(err.usage, 1);
    }
    /* Through a real file and --counters PATH. */
    char dir[] = "/tmp/sw-test-counters-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256];
    snprintf(path, sizeof path, "%s/mine.events", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("SHORT mine\nEVENTSET\ntask-clock task_clock\nPMU\n", f);
    fclose(f);
    static sw_counters ctx;
    sw_error err;
    assert_int_equal(sw_counters_setup(&ctx, path, NULL, &err), -1);
    char want[300];
    snprintf(want, sizeof want, "%s:4: key 'PMU': needs a value", path);
    assert_string_equal(err.msg, want);
    assert_int_equal(err.usage, 1);
    unlink(path);
    snprintf(path, sizeof path, "%s/missing.events", dir);
    assert_int_equal(sw_counters_setup(&ctx, path, NULL, &err), -1);
    assert_non_null(strstr(err.msg, path));
    rmdir(dir);
}

static void event_lists_and_unknown_names(void **state)
{
    (void)state;
    static sw_counters ctx;
    sw_error err;
    /* an event typed on the command line that libpfm4 cannot encode here is
     * a usage error naming it (a set file's foreign events read unavailable:
     * hardware_set_reports_reason_not_zero) */
    err.usage = 0;
    assert_int_equal(sw_counters_setup(&ctx, "task-clock,NO_SUCH_EVENT_XYZ", NULL, &err), -1);
    assert_int_equal(err.usage, 1);
    assert_non_null(strstr(err.msg, "'NO_SUCH_EVENT_XYZ'"));
    assert_non_null(strstr(err.msg, "libpfm4"));

    assert_int_equal(sw_counters_setup(&ctx, "task-clock,page-faults=page_faults", NULL, &err), 0);
    assert_string_equal(ctx.set.name, "custom");
    assert_int_equal(ctx.set.n_events, 2);
    assert_string_equal(ctx.set.events[0].role, "task_clock");  /* from software.events */
    assert_int_equal(ctx.set.events[0].why, SW_UNAVAIL_NONE);
    assert_string_equal(ctx.set.events[1].role, "page_faults");

    sw_counter_group g;
    sw_counter_sample s0, s1, d;
    sw_value v;
    assert_int_equal(sw_counters_open(&ctx, &g, &err), 0);
    assert_int_equal(g.n_open, 2);
    assert_int_equal(g.leader, g.fd[0]);
    assert_int_equal(sw_counters_enable(&g, &err), 0);
    assert_int_equal(sw_counters_read(&g, &s0, &err), 0);
    spin_ns(3000000);
    assert_int_equal(sw_counters_read(&g, &s1, &err), 0);
    sw_counter_sample_delta(&s1, &s0, &d);
    assert_int_equal(sw_counters_role_value(&ctx, &d, "task_clock", &v), 0);
    assert_true(v.v > 1e6);
    char buf[4096];
    sw_counters_describe(&ctx, &g, buf, sizeof buf);
    assert_non_null(strstr(buf, "task-clock"));
    assert_non_null(strstr(buf, "opened (leader)"));
    sw_counters_close(&g);

    /* libpfm4's own names work too. */
    assert_int_equal(sw_counters_setup(&ctx, "perf::PERF_COUNT_SW_TASK_CLOCK", NULL, &err), 0);
    assert_int_equal(ctx.set.events[0].why, SW_UNAVAIL_NONE);

    err.usage = 0;
    assert_int_equal(sw_counters_setup(&ctx, "task-clock=cylces", NULL, &err), -1);
    assert_int_equal(err.usage, 1);
    assert_non_null(strstr(err.msg, "unknown role 'cylces'"));
    assert_int_equal(sw_counters_setup(&ctx, "task-clock,,page-faults", NULL, &err), -1);
    assert_int_equal(sw_counters_setup(&ctx, "a,b,c,d,e,f,g,h,i,j,k,l,m,n,o,p,q", NULL, &err), -1);
    assert_non_null(strstr(err.msg, "more than 16"));
}

static void permission_hint_names_paranoid(void **state)
{
    (void)state;
    char buf[512];
    sw_counters_permission_hint(3, buf, sizeof buf);
    assert_non_null(strstr(buf, "perf_event_paranoid is 3"));
    assert_non_null(strstr(buf, "2 or lower"));
    sw_counters_permission_hint(-99, buf, sizeof buf);
    assert_non_null(strstr(buf, "unreadable"));
    static sw_counters ctx;
    sw_error err;
    assert_int_equal(sw_counters_setup(&ctx, "software", NULL, &err), 0);
    assert_true(ctx.paranoid >= -1 && ctx.paranoid <= 4);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(shipped_sets_parse),
    cmocka_unit_test(hardware_sets_encode_on_their_pmu),
    cmocka_unit_test(hardware_set_reports_reason_not_zero),
    cmocka_unit_test(auto_falls_back_aloud),
    cmocka_unit_test(software_group_counts_around_waits),
    cmocka_unit_test(groups_are_per_thread),
    cmocka_unit_test(scaling_math),
    cmocka_unit_test(bad_event_files_name_line_and_key),
    cmocka_unit_test(event_lists_and_unknown_names),
    cmocka_unit_test(permission_hint_names_paranoid),
};

SW_TEST_MAIN("counters", tests)
