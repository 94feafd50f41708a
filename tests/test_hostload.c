/* Tests for harness/sw_hostload (the busy-host guard, the host-speed probe)
 * and for what builds on them: a run's record, a calibration refused on a
 * busy host.
 *
 * The rule is tested on made-up samples, so no verdict depends on what else
 * this (shared) machine runs. The live checks only ever load the host
 * themselves: busy loops on every CPU, a run or a calibration under them,
 * which the guard must flag; whether an unloaded host reads quiet cannot be
 * asserted on a machine others use, so it is not. Each live part is bounded
 * (a second or two) and kills its loops: one more than there are CPUs, so
 * the run (or the calibration) always has a task waiting beside it. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sw_test.h"
#include "sw_test_fs.h"

#include "sw_calib.h"
#include "sw_dataset.h"
#include "sw_hostload.h"
#include "sw_matrix.h"
#include "sw_record.h"
#include "sw_run.h"

/* Samples 1 s apart on a 2-CPU host, this process running on 1 CPU. */
static void quiet_pair(sw_hostload_sample *b, sw_hostload_sample *a)
{
    memset(b, 0, sizeof *b);
    b->t_s = 100.0;
    b->load1 = 0.2;
    b->procs_running = 1;
    b->own_running = 1;
    b->have_stat = 1;
    b->busy = 10000;
    b->idle = 50000;
    b->steal = 10;
    b->total = b->busy + b->idle + b->steal;
    b->have_psi = 1;
    b->psi_total_us = 1e6;
    b->self_cpu_s = 5.0;
    *a = *b;
    a->t_s = 101.0;
    a->busy += 100;          /* 1 CPU-second: all of it ours */
    a->idle += 100;
    a->total = a->busy + a->idle + a->steal;
    a->self_cpu_s += 1.0;
    a->psi_total_us += 1e4;  /* 1% */
}

static void rule_quiet_and_each_clause(void **state)
{
    (void)state;
    sw_hostload_sample b, a;
    sw_hostload h;
    quiet_pair(&b, &a);
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_false(h.contended);
    assert_string_equal(h.why, "");
    assert_float_equal(h.others_cpus, 0.0, 1e-9);
    assert_float_equal(h.psi_pct, 1.0, 1e-9);
    assert_float_equal(h.steal_pct, 0.0, 1e-9);

    /* (a) PSI: 30% of the interval some task waited */
    quiet_pair(&b, &a);
    a.psi_total_us = b.psi_total_us + 3e5;
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_true(h.contended);
    assert_non_null(strstr(h.why, "waited for a CPU 30%"));
    /* ... but an oversubscribed run waits on itself: not judged by PSI */
    sw_hostload_judge(&h, 4, 2, &b, &a);
    assert_false(h.contended);

    /* (b) other processes: 1 CPU of others is fine at P = 1 on 2 CPUs ... */
    quiet_pair(&b, &a);
    a.busy += 100;
    a.idle -= 100;
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_float_equal(h.others_cpus, 1.0, 1e-9);
    assert_false(h.contended);
    /* ... not at P = 2: the run needs both */
    sw_hostload_judge(&h, 2, 2, &b, &a);
    assert_true(h.contended);
    assert_non_null(strstr(h.why, "other processes used 1.00 CPUs"));
    /* within the tolerance (0.2 CPU of others at P = 2) */
    quiet_pair(&b, &a);
    a.busy += 20;
    a.idle -= 20;
    sw_hostload_judge(&h, 2, 2, &b, &a);
    assert_false(h.contended);

    /* (c) steal */
    quiet_pair(&b, &a);
    a.steal += 20;
    a.idle -= 20;
    a.total = a.busy + a.idle + a.steal;
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_true(h.contended);
    assert_non_null(strstr(h.why, "steal 10.0%"));

    /* (d) runnable tasks: at both samples, not at one */
    quiet_pair(&b, &a);
    b.procs_running = 3;
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_false(h.contended);
    assert_int_equal(h.others_before, 2);
    assert_int_equal(h.idle_before, 0);
    a.procs_running = 3;
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_true(h.p_exceeds_idle);
    assert_true(h.contended);
    assert_non_null(strstr(h.why, "2 and 2 other runnable"));
    /* this process's own running threads are not other work */
    b.own_running = a.own_running = 3;
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_false(h.contended);
}

static void rule_short_interval_and_missing_files(void **state)
{
    (void)state;
    sw_hostload_sample b, a;
    sw_hostload h;
    quiet_pair(&b, &a);
    /* 30 ms: jiffies cannot tell others' CPU time; PSI and samples still judge */
    a.t_s = b.t_s + 0.03;
    a.busy = b.busy + 3;
    a.idle = b.idle + 3;
    a.total = a.busy + a.idle + a.steal;
    a.self_cpu_s = b.self_cpu_s + 0.03;
    a.psi_total_us = b.psi_total_us + 300;         /* 1% */
    sw_hostload_judge(&h, 2, 2, &b, &a);
    assert_true(isnan(h.others_cpus));
    assert_true(isnan(h.steal_pct));
    assert_string_equal(h.others_why, "interval-below-tick-resolution");
    assert_false(h.contended);
    a.psi_total_us = b.psi_total_us + 0.5 * 3e4;   /* half of 30 ms */
    sw_hostload_judge(&h, 2, 2, &b, &a);
    assert_true(h.contended);
    /* no PSI, no /proc/stat: unavailable with the reason, never a 0 */
    quiet_pair(&b, &a);
    b.have_psi = a.have_psi = 0;
    b.have_stat = a.have_stat = 0;
    b.procs_running = a.procs_running = -1;
    sw_hostload_judge(&h, 1, 2, &b, &a);
    assert_false(h.contended);
    json_t *j = sw_hostload_json(&h);
    assert_string_equal(json_string_value(json_object_get(j, "provenance")), "measured");
    assert_string_equal(json_string_value(json_object_get(j, "psi_cpu_some_pct")), "unavailable:no-psi");
    assert_string_equal(json_string_value(json_object_get(j, "others_cpus")), "unavailable:no-proc-stat");
    assert_string_equal(json_string_value(json_object_get(json_object_get(j, "before"), "procs_running")),
                        "unavailable:no-proc-stat");
    assert_true(json_is_false(json_object_get(j, "contended")));
    assert_non_null(strstr(json_string_value(json_object_get(j, "rule")), "PSI"));
    json_decref(j);
}

/* ---- live: busy loops on every CPU ---------------------------------------- */

typedef struct loops {
    pid_t pid[64];
    int n;
} loops;

static void loops_start(loops *l, int n)
{
    l->n = 0;
    for (int i = 0; i < n && i < 64; i++) {
        pid_t p = fork();
        assert_true(p >= 0);
        if (p == 0) {
            alarm(20);   /* never outlive the test */
            volatile unsigned long x = 0;
            for (;;)
                x++;
        }
        l->pid[l->n++] = p;
    }
    usleep(50000);       /* let the scheduler spread them */
}

static void loops_stop(loops *l)
{
    for (int i = 0; i < l->n; i++)
        kill(l->pid[i], SIGKILL);
    for (int i = 0; i < l->n; i++)
        waitpid(l->pid[i], NULL, 0);
    l->n = 0;
}

/* A configuration folder of the test's own (the calibration and its
 * refusal note go there), also when the program runs outside tests/run.sh. */
static void private_config(char *dir, size_t n)
{
    snprintf(dir, n, "%s/sw-hostload-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    assert_non_null(mkdtemp(dir));
    setenv("XDG_CONFIG_HOME", dir, 1);
}

static void spin_for(double s)
{
    double t0 = sw_now_ns() / 1e9;
    volatile unsigned long x = 0;
    while (sw_now_ns() / 1e9 - t0 < s)
        x++;
}

static void live_busy_loops_are_flagged(void **state)
{
    (void)state;
    const int cpus = sw_hostload_cpus();
    loops l;
    loops_start(&l, cpus + 1);
    sw_hostload_sample b, a;
    sw_hostload_sample_now(&b);
    spin_for(0.6);
    sw_hostload_sample_now(&a);
    sw_hostload h;
    sw_hostload_judge(&h, 1, cpus, &b, &a);
    /* waiting for a quiet host gives up after its budget */
    double waited = 0;
    int quiet = sw_hostload_wait_quiet(1, 0.6, 0.25, &waited, NULL);
    loops_stop(&l);
    assert_true(h.contended);
    assert_true(h.why[0]);
    /* at least one of the clauses that see busy loops from here measured them */
    assert_true((isfinite(h.psi_pct) && h.psi_pct > SW_HOSTLOAD_PSI_PCT) ||
                (isfinite(h.others_cpus) && h.others_cpus > cpus - 1 + SW_HOSTLOAD_TOL_CPUS) || h.p_exceeds_idle);
    assert_false(quiet);
    assert_true(waited >= 0.25 && waited < 3.0);
}

static void live_run_record_flagged(void **state)
{
    (void)state;
    char cfg[512];
    private_config(cfg, sizeof cfg);
    sw_error err = { { 0 }, 0 };
    sw_opts o;
    sw_opts_default(&o);
    snprintf(o.variant, sizeof o.variant, "serial");
    snprintf(o.counters, sizeof o.counters, "none");
    o.threads = 1;
    o.frames = 12;
    o.warmup = 1;
    o.render.image_w = o.render.image_h = 96;
    sw_volume vol;
    assert_int_equal(sw_dataset_load("mri-brain-128", &vol, &err), 0);
    sw_volume_info vi;
    sw_volume_info_from(&vi, &vol);
    sw_renderer r;
    assert_int_equal(sw_renderer_init(&r, &vol, &o.render, &err), 0);
    sw_volume_free(&vol);
    sw_variant_config vc;
    assert_int_equal(sw_variant_config_from_opts(&vc, &o, &err), 0);
    sw_engine *e = sw_engine_create(&r, &vc, &err);
    assert_non_null(e);
    loops l;
    loops_start(&l, sw_hostload_cpus() + 1);
    sw_run_result res;
    int rc = sw_run_measure(e, &o, &res, NULL, NULL, &err);
    loops_stop(&l);
    assert_int_equal(rc, 0);
    assert_true(res.hostload.contended);
    /* the calibration the run wanted was refused: the host was busy */
    assert_false(res.have_calib);
    assert_non_null(strstr(res.calib_error, "busy"));
    json_t *host = json_object();
    json_t *rec = sw_record_build(&o, &vi, &res, host);
    json_decref(host);
    assert_true(json_is_true(json_object_get(rec, "contended")));
    json_t *hl = json_object_get(rec, "host_load");
    assert_string_equal(json_string_value(json_object_get(hl, "provenance")), "measured");
    assert_true(json_integer_value(json_object_get(hl, "threads")) == 1);
    assert_true(strlen(json_string_value(json_object_get(hl, "why"))) > 0);
    json_decref(rec);
    sw_run_result_free(&res);
    sw_engine_destroy(e);
    sw_renderer_free(&r);
    rm_rf(cfg);
}

/* A calibration taken under busy loops is refused and noted; the runs of
 * the next SW_CALIB_RETRY_S seconds do not measure again. (run.sh gives
 * this program its own XDG_CONFIG_HOME.) */
static void live_calibration_refused_when_busy(void **state)
{
    (void)state;
    char cfg[512];
    private_config(cfg, sizeof cfg);
    sw_error err = { { 0 }, 0 };
    char path[1024];
    assert_int_equal(sw_calib_path(path, sizeof path, &err), 0);
    unlink(path);
    loops l;
    loops_start(&l, sw_hostload_cpus() + 1);
    sw_calib c;
    int rc = sw_calib_take(&c, 1, 0, NULL, 64, 12, "none", &err);
    loops_stop(&l);
    assert_int_equal(rc, -1);
    assert_false(c.quiet);
    assert_non_null(strstr(err.msg, "busy"));
    assert_int_not_equal(access(path, F_OK), 0);   /* nothing saved */
    int measured = -1;
    char why[512];
    assert_int_equal(sw_calib_get_ex(&c, &measured, why, sizeof why, &err), -1);
    assert_int_equal(measured, 0);                  /* refused a moment ago: not retried */
    assert_non_null(strstr(err.msg, "refused"));
    assert_string_equal(why, "no calibration yet");
    rm_rf(cfg);
}

/* A matrix under busy loops with --wait-quiet: the wait gives up after
 * its budget, the contended cell is re-run once, and the record keeps the
 * re-run with the first run's verdict, the wait and the host-speed probes. */
static void live_matrix_wait_quiet_and_rerun(void **state)
{
    (void)state;
    char cfg[512], out[600];
    private_config(cfg, sizeof cfg);
    snprintf(out, sizeof out, "%s/m", cfg);
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "busy.ini",
                                            "[matrix]\ndatasets = mri-brain-128\nvariants = serial\nthreads = 1\n"
                                            "frames = 6\nwarmup = 1\nreps = 1\nsize = 64\ncounters = none\n",
                                            &err), 0);
    loops l;
    loops_start(&l, sw_hostload_cpus() + 1);
    sw_matrix_run_opts ro = { .out_dir = out, .wait_quiet_s = 0.3 };
    sw_matrix_run_stats st;
    int rc = sw_matrix_run(&m, &ro, &st, &err);
    loops_stop(&l);
    sw_matrix_free(&m);
    assert_int_equal(rc, SW_MATRIX_OK);
    assert_int_equal(st.ok, 1);
    assert_int_equal(st.reruns, 1);
    assert_int_equal(st.contended, 1);
    assert_non_null(strstr(st.calib, "calibration unavailable"));
    char path[700];
    snprintf(path, sizeof path, "%s/results.jsonl", out);
    json_t *rec = json_load_file(path, 0, NULL);
    assert_non_null(rec);
    assert_true(json_is_true(json_object_get(rec, "contended")));
    json_t *rr = json_object_get(rec, "rerun");
    assert_true(strlen(json_string_value(json_object_get(rr, "why"))) > 0);
    assert_true(json_is_number(json_object_get(rr, "median_ms")));
    json_t *wq = json_object_get(rec, "wait_quiet");
    assert_true(json_is_false(json_object_get(wq, "quiet")));
    assert_non_null(strstr(json_string_value(json_object_get(wq, "why")), "gave up after"));
    json_t *hs = json_object_get(rec, "host_speed");
    assert_string_equal(json_string_value(json_object_get(json_object_get(hs, "before"), "prov")), "measured");
    assert_true(json_real_value(json_object_get(json_object_get(hs, "after"), "v")) > 0);
    json_decref(rec);
    rm_rf(cfg);
}

static void host_speed_probe(void **state)
{
    (void)state;
    double a = sw_hostspeed_probe(), b = sw_hostspeed_probe();
    assert_true(isfinite(a) && a > 0.01 && a < 100);
    assert_true(isfinite(b) && b > 0.01 && b < 100);
    json_t *j = sw_hostspeed_json(a);
    assert_float_equal(json_real_value(json_object_get(j, "v")), a, 0);
    assert_string_equal(json_string_value(json_object_get(j, "prov")), "measured");
    assert_non_null(strstr(json_string_value(json_object_get(j, "loop")), "xorshift"));
    json_decref(j);
    j = sw_hostspeed_json(NAN);
    assert_true(json_is_null(json_object_get(j, "v")));
    assert_string_equal(json_string_value(json_object_get(j, "prov")), "unavailable:no-clock");
    json_decref(j);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(rule_quiet_and_each_clause),
    cmocka_unit_test(rule_short_interval_and_missing_files),
    cmocka_unit_test(live_busy_loops_are_flagged),
    cmocka_unit_test(live_run_record_flagged),
    cmocka_unit_test(live_calibration_refused_when_busy),
    cmocka_unit_test(live_matrix_wait_quiet_and_rerun),
    cmocka_unit_test(host_speed_probe),
};

SW_TEST_MAIN("hostload", tests)
