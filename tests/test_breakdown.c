/* Tests for harness/sw_breakdown and harness/sw_calib: the busy / memory /
 * sync math on synthetic numbers (every case, the clamped residual), sums
 * and provenance, the calibration file round trip, counters in the team
 * around a real barrier wait (software events), and a whole run's record
 * walked for values that read 0 where they should read unavailable. This
 * VM has no PMU; checks that need one missing are skipped elsewhere. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sw_test.h"

#include "sw_breakdown.h"
#include "sw_calib.h"
#include "sw_dataset.h"
#include "sw_record.h"
#include "sw_run.h"
#include "sw_team.h"

#define EPS 1e-12

static sw_value meas(double v)
{
    sw_value x = { v, SW_PROV_MEASURED, SW_UNAVAIL_NONE, 1.0 };
    return x;
}

/* An input with no counters: total 1 s, waits 0.1 + 0.05 + 0.05 s. */
static sw_bd_input base_input(void)
{
    sw_bd_input in;
    memset(&in, 0, sizeof in);
    in.total_s = 1.0;
    in.wait_s[SW_W_BARRIER] = 0.1;
    in.wait_s[SW_W_LOCK] = 0.05;
    in.wait_s[SW_W_FLAG] = 0.05;
    in.work_units = 1e6;
    in.ns_per_unit = 400;         /* busy 0.4 s */
    in.cycles = in.instructions = in.stall_mem = sw_value_unavailable(SW_UNAVAIL_NO_PMU);
    in.cpi_ideal = sw_value_unavailable(SW_UNAVAIL_NO_PMU);
    return in;
}

static void cell_modelled(void **state)
{
    (void)state;
    sw_bd_input in = base_input();
    sw_bd_cell c;
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.method, SW_BD_MODEL);
    assert_int_equal(c.busy.prov, SW_PROV_MODELLED);
    assert_int_equal(c.memory.prov, SW_PROV_MODELLED);
    assert_float_equal(c.busy.v, 0.4, EPS);
    assert_float_equal(c.memory.v, 1.0 - 0.4 - 0.2, EPS);
    assert_int_equal(c.sync[SW_W_BARRIER].prov, SW_PROV_MEASURED);
    assert_float_equal(c.sync[SW_W_LOCK].v, 0.05, EPS);
    assert_int_equal(c.clamped, 0);
    assert_true(isnan(c.residual_s));
    /* idle is the thread's, not the phase's: no value here, and not 0 */
    assert_int_equal(c.sync[SW_W_IDLE].prov, SW_PROV_UNAVAILABLE);
}

static void cell_clamped(void **state)
{
    (void)state;
    sw_bd_input in = base_input();
    in.ns_per_unit = 900;         /* busy 0.9 s + sync 0.2 s > total */
    sw_bd_cell c;
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.clamped, 1);
    assert_float_equal(c.residual_s, -0.1, EPS);
    assert_float_equal(c.memory.v, 0.0, 0);
    assert_int_equal(c.memory.prov, SW_PROV_MODELLED);
    assert_float_equal(c.busy.v, 0.9, EPS);  /* left as modelled: the flag says by how much */
}

static void cell_stall_events(void **state)
{
    (void)state;
    sw_bd_input in = base_input();
    in.cycles = meas(1000);
    in.stall_mem = meas(250);
    sw_bd_cell c;
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.method, SW_BD_STALLS);
    assert_int_equal(c.memory.prov, SW_PROV_MEASURED);
    assert_float_equal(c.memory.v, 0.8 * 0.25, EPS);
    assert_int_equal(c.busy.prov, SW_PROV_DERIVED);
    assert_float_equal(c.busy.v, 0.8 * 0.75, EPS);
    /* multiplexed stall counter: scaled, with the smaller ratio */
    in.stall_mem.prov = SW_PROV_SCALED;
    in.stall_mem.ratio = 0.5;
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.memory.prov, SW_PROV_SCALED);
    assert_float_equal(c.memory.ratio, 0.5, EPS);
}

static void cell_cpi_derived(void **state)
{
    (void)state;
    sw_bd_input in = base_input();
    in.cycles = meas(1000);
    in.instructions = meas(500);
    in.cpi_ideal = meas(1.0);
    in.cpi_ideal.prov = SW_PROV_DERIVED;
    sw_bd_cell c;
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.method, SW_BD_CPI);
    /* 500 ideal cycles of 1000 over 0.8 s of work */
    assert_float_equal(c.busy.v, 0.4, EPS);
    assert_int_equal(c.busy.prov, SW_PROV_DERIVED);
    assert_float_equal(c.memory.v, 0.4, EPS);
    assert_int_equal(c.memory.prov, SW_PROV_DERIVED);
    /* CPI_ideal x instructions above the cycles: negative residual */
    in.cpi_ideal.v = 2.5;
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.clamped, 1);
    assert_float_equal(c.residual_s, 0.8 - 1.0, EPS);
    assert_float_equal(c.memory.v, 0.0, 0);
}

static void cell_no_model_or_calibration(void **state)
{
    (void)state;
    sw_bd_input in = base_input();
    in.work_units = NAN;          /* profile / partition */
    sw_bd_cell c;
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.method, SW_BD_NOMODEL);
    assert_int_equal(c.busy.prov, SW_PROV_DERIVED);
    assert_float_equal(c.busy.v, 0.8, EPS);
    assert_int_equal(c.memory.prov, SW_PROV_UNAVAILABLE);
    assert_true(isnan(c.memory.v));
    in = base_input();
    in.ns_per_unit = NAN;         /* a work model, but no calibration */
    sw_breakdown_cell(&in, &c);
    assert_int_equal(c.busy.prov, SW_PROV_UNAVAILABLE);
    assert_int_equal(c.memory.prov, SW_PROV_UNAVAILABLE);
    assert_int_equal(c.busy.why, SW_UNAVAIL_NO_CALIBRATION);
    assert_true(isnan(c.busy.v));
    /* a run without calibration: the phases without a model (their busy is
     * their time) must not read as the run's busy time */
    sw_bd_thread_input th[2];
    memset(th, 0, sizeof th);
    for (int t = 0; t < 2; t++)
        for (int p = 0; p < SW_PH_COUNT; p++) {
            th[t].phase[p] = base_input();
            th[t].phase[p].ns_per_unit = NAN;
            th[t].phase[p].work_units = p <= SW_PH_WARP ? 1e6 : NAN;
        }
    sw_breakdown bd;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_breakdown_compute(&bd, th, 2, &err), 0);
    assert_int_equal(bd.cumulative.busy.prov, SW_PROV_UNAVAILABLE);
    assert_int_equal(bd.cumulative.busy.why, SW_UNAVAIL_NO_CALIBRATION);
    assert_int_equal(bd.cumulative.memory.prov, SW_PROV_UNAVAILABLE);
    assert_int_equal(bd.thread[1].sum.busy.why, SW_UNAVAIL_NO_CALIBRATION);
    assert_int_equal(bd.cumulative.sync[SW_W_BARRIER].prov, SW_PROV_MEASURED);
    sw_breakdown_free(&bd);
}

static void value_sums(void **state)
{
    (void)state;
    sw_value m = meas(1), d = { 2, SW_PROV_DERIVED, SW_UNAVAIL_NONE, NAN };
    sw_value mo = { 3, SW_PROV_MODELLED, SW_UNAVAIL_NONE, NAN }, u = sw_value_unavailable(SW_UNAVAIL_NO_PMU);
    sw_value s = sw_bd_value_add(m, d);
    assert_float_equal(s.v, 3, EPS);
    assert_int_equal(s.prov, SW_PROV_DERIVED);
    s = sw_bd_value_add(s, mo);
    assert_int_equal(s.prov, SW_PROV_MODELLED);
    s = sw_bd_value_add(s, u);    /* an unavailable part is dropped when others are there */
    assert_float_equal(s.v, 6, EPS);
    s = sw_bd_value_add(u, sw_value_unavailable(SW_UNAVAIL_DISABLED));
    assert_int_equal(s.prov, SW_PROV_UNAVAILABLE);
    assert_int_equal(s.why, SW_UNAVAIL_NO_PMU);
}

static void run_sums_and_imbalance(void **state)
{
    (void)state;
    sw_bd_thread_input in[2];
    memset(in, 0, sizeof in);
    for (int t = 0; t < 2; t++) {
        for (int p = 0; p < SW_PH_COUNT; p++) {
            in[t].phase[p] = base_input();
            in[t].phase[p].total_s = 0;
            memset(in[t].phase[p].wait_s, 0, sizeof in[t].phase[p].wait_s);
            in[t].phase[p].work_units = p <= SW_PH_WARP ? 0 : NAN;
        }
    }
    /* thread 0: composite 1 s (busy 0.4, sync 0.2); warp 0.5 s, 1e6 px x 100 ns */
    in[0].phase[SW_PH_COMPOSITE] = base_input();
    in[0].phase[SW_PH_WARP].total_s = 0.5;
    in[0].phase[SW_PH_WARP].work_units = 1e6;
    in[0].phase[SW_PH_WARP].ns_per_unit = 100;
    in[0].idle_s = 0.25;
    /* thread 1: composite 1.2 s, busy 0.8, no waits */
    in[1].phase[SW_PH_COMPOSITE] = base_input();
    in[1].phase[SW_PH_COMPOSITE].total_s = 1.2;
    memset(in[1].phase[SW_PH_COMPOSITE].wait_s, 0, sizeof in[1].phase[SW_PH_COMPOSITE].wait_s);
    in[1].phase[SW_PH_COMPOSITE].work_units = 2e6;
    in[1].phase[SW_PH_PROFILE].total_s = 0.1;   /* no model: all busy, derived */
    in[1].idle_s = 0.05;
    sw_breakdown bd;
    assert_int_equal(sw_breakdown_compute(&bd, in, 2, NULL), 0);
    const sw_bd_cell *t0 = &bd.thread[0].sum, *t1 = &bd.thread[1].sum, *all = &bd.cumulative;
    assert_float_equal(t0->total_s, 1.0 + 0.5 + 0.25, EPS);
    assert_float_equal(t0->busy.v, 0.4 + 0.1, EPS);
    assert_float_equal(t0->memory.v, 0.4 + 0.4, EPS);
    assert_float_equal(t0->sync[SW_W_IDLE].v, 0.25, EPS);
    assert_int_equal(t0->sync[SW_W_IDLE].prov, SW_PROV_MEASURED);
    assert_float_equal(t1->busy.v, 0.8 + 0.1, EPS);
    assert_int_equal(t1->busy.prov, SW_PROV_MODELLED);   /* weakest of modelled and derived */
    assert_float_equal(t1->memory.v, 0.4, EPS);
    assert_float_equal(all->total_s, 1.75 + 1.35, EPS);
    assert_float_equal(all->busy.v, 0.5 + 0.9, EPS);
    assert_float_equal(all->sync[SW_W_BARRIER].v, 0.1, EPS);
    assert_float_equal(all->sync[SW_W_IDLE].v, 0.3, EPS);
    /* busy + memory + sync = total when nothing is clamped */
    double sync = 0;
    for (int k = 0; k < SW_W_COUNT; k++)
        sync += all->sync[k].v;
    assert_float_equal(all->busy.v + all->memory.v + sync, all->total_s, 1e-9);
    assert_float_equal(bd.busy_imbalance, 0.9 / 0.7, 1e-9);
    assert_string_equal(bd.method, "work-model");
    sw_breakdown_free(&bd);
}

/* ---- calibration file ----------------------------------------------------- */

typedef struct tmp_env {
    char dir[64];
    char *saved;
} tmp_env;

static void env_enter(tmp_env *e)
{
    snprintf(e->dir, sizeof e->dir, "/tmp/sw-bd-XXXXXX");
    assert_non_null(mkdtemp(e->dir));
    const char *old = getenv("XDG_CONFIG_HOME");
    e->saved = old ? strdup(old) : NULL;
    setenv("XDG_CONFIG_HOME", e->dir, 1);
}

static void env_leave(tmp_env *e)
{
    char cmd[128];
    if (e->saved)
        setenv("XDG_CONFIG_HOME", e->saved, 1);
    else
        unsetenv("XDG_CONFIG_HOME");
    free(e->saved);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", e->dir);
    assert_int_equal(system(cmd), 0);
}

static int count_files(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    if (!d)
        return -1;
    for (struct dirent *de; (de = readdir(d));)
        n += de->d_name[0] != '.';
    closedir(d);
    return n;
}

static void calib_round_trip(void **state)
{
    (void)state;
    tmp_env env;
    env_enter(&env);
    char path[1024];
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_calib_path(path, sizeof path, &err), 0);
    assert_non_null(strstr(path, env.dir));
    assert_non_null(strstr(path, "/calib-"));
    sw_calib c, d;
    memset(&c, 0, sizeof c);
    c.ns_per_unit = 12.375;
    c.ns_per_warp_pixel = 3.25;
    c.cpi_ideal = sw_value_unavailable(SW_UNAVAIL_NO_PMU);
    snprintf(c.when, sizeof c.when, "2026-01-02T03:04:05Z");
    snprintf(c.how, sizeof c.how, "synthetic");
    snprintf(c.host, sizeof c.host, "testhost");
    sw_calib_build(c.build, sizeof c.build);
    sw_calib_kernel(c.kernel, sizeof c.kernel);
    c.ns_per_unit_median = 13.0;
    c.ns_per_warp_pixel_median = 3.5;
    c.spread_pct = 5.05;
    c.quiet = 1;
    snprintf(c.host_load, sizeof c.host_load, "quiet");
    snprintf(c.dataset, sizeof c.dataset, "mri-brain-128");
    c.image = 128;
    c.frames = 7;
    c.units = 1e6;
    c.warp_pixels = 16384;
    c.composite_s = 0.012375;
    c.warp_s = 5.3248e-5;
    assert_int_equal(sw_calib_save(&c, path, &err), 0);
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/shearbench", env.dir);
    assert_int_equal(count_files(dir), 1);           /* no temporary left behind */
    assert_int_equal(sw_calib_load(&d, path, &err), 0);
    assert_float_equal(d.ns_per_unit, c.ns_per_unit, 0);
    assert_float_equal(d.ns_per_warp_pixel, c.ns_per_warp_pixel, 0);
    assert_int_equal(d.cpi_ideal.prov, SW_PROV_UNAVAILABLE);
    assert_int_equal(d.cpi_ideal.why, SW_UNAVAIL_NO_PMU);
    assert_string_equal(d.when, c.when);
    assert_string_equal(d.build, c.build);
    assert_int_equal(d.frames, 7);
    assert_string_equal(d.path, path);
    assert_string_equal(d.kernel, c.kernel);
    assert_float_equal(d.ns_per_unit_median, 13.0, 0);
    assert_float_equal(d.spread_pct, 5.05, 1e-12);
    assert_true(d.quiet);
    char desc[512];
    sw_calib_describe(&d, desc, sizeof desc);
    assert_non_null(strstr(desc, "days ago"));                /* 2026-01-02 */
    assert_non_null(strstr(desc, "frames spread 5.0%"));
    assert_non_null(strstr(desc, c.kernel));
    /* sw_calib_get takes this build's file made on this kernel as it is: nothing is measured */
    int measured = -1;
    assert_int_equal(sw_calib_get(&d, &measured, &err), 0);
    assert_int_equal(measured, 0);
    assert_float_equal(d.ns_per_unit, 12.375, 0);
    /* another kernel's (or another build's) file is retaken: measured now,
     * saved only when the host was quiet, else refused and left as it was */
    sw_calib other = c;
    snprintf(other.kernel, sizeof other.kernel, "0.0.0-another-kernel");
    assert_int_equal(sw_calib_save(&other, path, &err), 0);
    char why[512];
    int rc = sw_calib_get_ex(&d, &measured, why, sizeof why, &err);
    assert_non_null(strstr(why, "another kernel"));
    assert_int_equal(measured, 1);
    assert_int_equal(sw_calib_load(&d, path, &err), 0);
    if (rc == 0) {
        assert_string_equal(d.kernel, c.kernel);             /* retaken on a quiet host */
        assert_true(d.quiet);
        assert_true(d.ns_per_unit != 12.375);
    } else {
        assert_non_null(strstr(err.msg, "busy"));           /* refused: the old file stays */
        assert_string_equal(d.kernel, "0.0.0-another-kernel");
    }
    snprintf(other.kernel, sizeof other.kernel, "%s", c.kernel);
    snprintf(other.build, sizeof other.build, "another build");
    assert_int_equal(sw_calib_save(&other, path, &err), 0);
    rc = sw_calib_get_ex(&d, &measured, why, sizeof why, &err);
    assert_non_null(strstr(why, "another build"));
    assert_int_equal(sw_calib_save(&c, path, &err), 0);
    /* a measured CPI survives too */
    c.cpi_ideal = meas(0.75);
    c.cpi_ideal.prov = SW_PROV_DERIVED;
    assert_int_equal(sw_calib_save(&c, path, &err), 0);
    assert_int_equal(sw_calib_load(&d, path, &err), 0);
    assert_int_equal(d.cpi_ideal.prov, SW_PROV_DERIVED);
    assert_float_equal(d.cpi_ideal.v, 0.75, 0);
    /* malformed: the message names the file and the field */
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("{\"schema\": \"shearbench.calib/1\", \"ns_per_unit\": {\"v\": \"fast\"}}\n", f);
    fclose(f);
    assert_int_equal(sw_calib_load(&d, path, &err), -1);
    assert_non_null(strstr(err.msg, path));
    assert_non_null(strstr(err.msg, "ns_per_unit"));
    assert_int_equal(sw_calib_get(&d, &measured, &err), -1);   /* not overwritten */
    f = fopen(path, "w");
    assert_non_null(f);
    fputs("{ not json", f);
    fclose(f);
    assert_int_equal(sw_calib_load(&d, path, &err), -1);
    assert_non_null(strstr(err.msg, path));
    /* found by fuzz_calib (tests/fuzz/corpus/calib/finding-image-overflows-int): an image
     * size beyond int was converted without a check (undefined behaviour) */
    f = fopen(path, "w");
    assert_non_null(f);
    fputs("{\"schema\": \"shearbench.calib/1\", \"ns_per_unit\": {\"v\": 3}, \"ns_per_warp_pixel\": {\"v\": 5},"
          "\"cpi_ideal\": {\"v\": null, \"prov\": \"unavailable:no-pmu\"}, \"when\": \"w\", \"how\": \"h\","
          "\"host\": \"x\", \"dataset\": \"d\", \"image\": 2599999999996, \"frames\": 0, \"work_units\": 0,"
          "\"warp_pixels\": 0, \"composite_s\": 0, \"warp_s\": 0}\n", f);
    fclose(f);
    assert_int_equal(sw_calib_load(&d, path, &err), -1);
    assert_non_null(strstr(err.msg, "field 'image'"));
    env_leave(&env);
}

/* ---- counters in the team --------------------------------------------------- */

static uint64_t thread_cpu_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

typedef struct wait_arg {
    sw_sync sy;
} wait_arg;

/* Thread 1 works 30 ms of CPU time, thread 0 waits for it at the barrier. */
static int late_barrier(void *p, int tid)
{
    wait_arg *a = p;
    if (tid == 1) {
        uint64_t t0 = thread_cpu_ns();
        volatile uint64_t x = 0;
        while (thread_cpu_ns() - t0 < 30000000u)
            x++;
    }
    return a->sy.ops->barrier(a->sy.be, tid);
}

static void team_counts_software_wait(void **state)
{
    (void)state;
    sw_error err = { { 0 }, 0 };
    sw_counters ctx;
    assert_int_equal(sw_counters_setup(&ctx, "software", NULL, &err), 0);
    if (ctx.backend == &sw_counters_backend_none)
        SW_SKIP("perf_event_open refused even software events (perf_event_paranoid 3, or seccomp)");
    sw_team *t = sw_team_create(2, "none", &err);
    assert_non_null(t);
    assert_ptr_equal(sw_team_of_sync(sw_team_sync(t)), t);
    assert_null(sw_team_counts(t, 0));                 /* off until attached */
    assert_int_equal(sw_team_counters_attach(t, &ctx, &err), 0);
    wait_arg a = { sw_team_sync(t) };
    assert_int_equal(a.sy.ops->run(a.sy.be, late_barrier, &a), 0);
    const sw_bd_counts *c0 = sw_team_counts(t, 0), *c1 = sw_team_counts(t, 1);
    assert_non_null(c0);
    assert_non_null(c1);
    const sw_thread_times *tt0 = a.sy.ops->times(a.sy.be, 0);
    sw_value wait0, work1, wait1;
    assert_int_equal(sw_counters_role_value(&ctx, &c0->wait[SW_PH_COMPOSITE][SW_W_BARRIER], "task_clock", &wait0), 0);
    assert_int_equal(sw_counters_role_value(&ctx, &c1->work[SW_PH_COMPOSITE], "task_clock", &work1), 0);
    assert_true(wait0.prov == SW_PROV_MEASURED || wait0.prov == SW_PROV_SCALED);
    /* thread 0 spun (on-CPU) while it waited: that time is on the wait side,
     * bounded by the wait's wall time */
    double wall0 = tt0->wait_ns[SW_PH_COMPOSITE][SW_W_BARRIER];
    assert_true(wall0 > 20e6);
    assert_true(wait0.v > 0);
    assert_true(wait0.v <= wall0 * 1.05 + 1e6);
    /* thread 1's 30 ms of work is on its work side, not its wait side */
    assert_true(work1.v >= 29e6);
    if (sw_counters_role_value(&ctx, &c1->wait[SW_PH_COMPOSITE][SW_W_BARRIER], "task_clock", &wait1) == 0)
        assert_true(wait1.v < work1.v / 10);
    /* thread 0 did (almost) no work: its work side is far below its wait side */
    sw_value work0;
    if (sw_counters_role_value(&ctx, &c0->work[SW_PH_COMPOSITE], "task_clock", &work0) == 0) {
        print_message("task-clock: t0 wait %.0f ns (wall %.0f), t0 work %.0f, t1 work %.0f\n", wait0.v, wall0,
                      work0.v, work1.v);
        assert_true(work0.v < 1e6);
    }
    sw_team_counters_detach(t);
    assert_null(sw_team_counts(t, 0));
    sw_team_destroy(t);
}

static void counters_none_cost_nothing(void **state)
{
    (void)state;
    sw_error err = { { 0 }, 0 };
    sw_counters ctx;
    assert_int_equal(sw_counters_setup(&ctx, "none", NULL, &err), 0);
    sw_team *t = sw_team_create(2, "none", &err);
    assert_non_null(t);
    assert_int_equal(sw_team_counters_attach(t, &ctx, &err), 0);
    assert_null(sw_team_counts(t, 0));                 /* no group: hot paths skip */
    sw_bd_input in;
    sw_bd_input_counters(&in, &ctx, NULL);
    assert_int_equal(in.cycles.prov, SW_PROV_UNAVAILABLE);
    assert_true(isnan(in.cycles.v));
    sw_team_destroy(t);
}

static void counters_no_pmu_reasons(void **state)
{
    (void)state;
    sw_error err = { { 0 }, 0 };
    sw_counters ctx;
    assert_int_equal(sw_counters_setup(&ctx, "generic", NULL, &err), 0);
    if (ctx.have_core_pmu)
        SW_SKIP("this machine has a PMU: no missing counter to report");
    sw_bd_input in;
    sw_bd_input_counters(&in, &ctx, NULL);
    assert_int_equal(in.cycles.prov, SW_PROV_UNAVAILABLE);
    assert_int_equal(in.cycles.why, SW_UNAVAIL_NO_PMU);
    assert_int_equal(in.instructions.why, SW_UNAVAIL_NO_PMU);
    assert_int_equal(in.stall_mem.why, SW_UNAVAIL_NOT_IN_SET);   /* generic has no stall event */
    json_t *j = sw_counters_json(&ctx, NULL, 1);
    json_t *ev = json_object_get(j, "events");
    assert_true(json_array_size(ev) > 0);
    for (size_t i = 0; i < json_array_size(ev); i++)
        assert_string_equal(json_string_value(json_object_get(json_array_get(ev, i), "status")),
                            "unavailable:no-pmu");
    json_t *cyc = json_object_get(json_object_get(json_object_get(json_object_get(
        json_array_get(json_object_get(j, "per_thread"), 0), "phases"), "composite"), "work"), "cycles");
    assert_true(json_is_null(json_object_get(cyc, "v")));
    assert_string_equal(json_string_value(json_object_get(cyc, "prov")), "unavailable:no-pmu");
    json_decref(j);
}

/* ---- a whole run, and its record ---------------------------------------------- */

/* Every {"s"|"v": x, "prov": label}: null exactly when unavailable, so a
 * missing value can never read 0. Returns how many it checked. */
static int walk_values(json_t *j, int *unavailable, int *zero)
{
    int n = 0;
    if (json_is_object(j)) {
        json_t *prov = json_object_get(j, "prov");
        if (json_is_string(prov)) {
            json_t *v = json_object_get(j, "s");
            if (!v)
                v = json_object_get(j, "v");
            assert_non_null(v);
            int un = !strncmp(json_string_value(prov), "unavailable:", 12);
            if (un) {
                assert_true(json_is_null(v));
                ++*unavailable;
            } else {
                assert_true(json_is_number(v));
                *zero += json_number_value(v) == 0;
            }
            n++;
        }
        const char *k;
        json_t *x;
        json_object_foreach(j, k, x) n += walk_values(x, unavailable, zero);
    } else if (json_is_array(j)) {
        size_t i;
        json_t *x;
        json_array_foreach(j, i, x) n += walk_values(x, unavailable, zero);
    }
    return n;
}

static json_t *run_record(const char *variant, int threads, const char *counters, sw_run_result *res)
{
    sw_error err = { { 0 }, 0 };
    sw_opts o;
    sw_opts_default(&o);
    snprintf(o.variant, sizeof o.variant, "%s", variant);
    snprintf(o.counters, sizeof o.counters, "%s", counters);
    o.threads = threads;
    o.frames = 4;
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
    assert_int_equal(sw_run_measure(e, &o, res, NULL, NULL, &err), 0);
    json_t *host = json_object();
    json_t *rec = sw_record_build(&o, &vi, res, host);   /* takes its own reference */
    json_decref(host);
    sw_engine_destroy(e);
    sw_renderer_free(&r);
    return rec;
}

/* A calibration of this build and kernel in the (temporary) config folder:
 * runs take it as it is. Calibrations are measured only on a quiet host,
 * which a shared test machine cannot promise, so the tests that need one
 * install it (test_hostload checks the refusal on a busy host). */
static void install_calib(double ns_unit, double ns_px)
{
    sw_calib c;
    memset(&c, 0, sizeof c);
    c.ns_per_unit = ns_unit;
    c.ns_per_warp_pixel = ns_px;
    c.ns_per_unit_median = ns_unit * 1.02;
    c.ns_per_warp_pixel_median = ns_px * 1.02;
    c.spread_pct = 2.0;
    c.cpi_ideal = sw_value_unavailable(SW_UNAVAIL_NO_PMU);
    c.quiet = 1;
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(c.when, sizeof c.when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    snprintf(c.how, sizeof c.how, "installed by the test");
    snprintf(c.host, sizeof c.host, "testhost");
    snprintf(c.dataset, sizeof c.dataset, "mri-brain-128");
    snprintf(c.host_load, sizeof c.host_load, "quiet");
    sw_calib_build(c.build, sizeof c.build);
    sw_calib_kernel(c.kernel, sizeof c.kernel);
    c.image = 128;
    c.frames = 24;
    c.units = 1e6;
    c.warp_pixels = 1e5;
    c.composite_s = c.warp_s = 0.01;
    char path[1024];
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_calib_path(path, sizeof path, &err), 0);
    assert_int_equal(sw_calib_save(&c, path, &err), 0);
}

static void run_record_modelled(void **state)
{
    (void)state;
    tmp_env env;
    env_enter(&env);
    install_calib(2.5, 11.0);
    sw_run_result res;
    json_t *rec = run_record("old", 2, "auto", &res);
    /* this build's calibration, under the temporary config, taken as it is */
    assert_true(res.have_calib);
    assert_int_equal(res.calib_measured_now, 0);
    assert_non_null(strstr(res.calib.path, env.dir));
    assert_float_equal(res.calib.ns_per_unit, 2.5, 0);
    assert_float_equal(res.calib.spread_pct, 2.0, 1e-12);
    /* existing fields stay */
    assert_non_null(json_object_get(rec, "threads"));
    assert_non_null(json_object_get(json_object_get(rec, "result"), "frame_ms"));
    json_t *bd = json_object_get(rec, "breakdown"), *cn = json_object_get(rec, "counters");
    assert_non_null(bd);
    assert_non_null(cn);
    json_t *cum = json_object_get(bd, "cumulative");
    int un = 0, zero = 0;
    assert_true(walk_values(rec, &un, &zero) > 20);
    if (!res.counters->have_core_pmu) {
        assert_string_equal(json_string_value(json_object_get(json_object_get(cum, "busy"), "prov")), "modelled");
        assert_string_equal(json_string_value(json_object_get(json_object_get(cum, "memory"), "prov")), "modelled");
        assert_string_equal(json_string_value(json_object_get(bd, "method")), "work-model");
        assert_true(un > 0);     /* the counters read unavailable, with their reason */
        json_t *cpi = json_object_get(json_object_get(bd, "calibration"), "cpi_ideal");
        assert_true(json_is_null(json_object_get(cpi, "v")));
        assert_string_equal(json_string_value(json_object_get(cpi, "prov")), "unavailable:no-pmu");
    }
    /* the cumulative view adds up: threads' totals, and busy + memory + sync
     * = total (+ the clamped residual) */
    double tot = 0;
    json_t *pt = json_object_get(bd, "per_thread");
    assert_int_equal(json_array_size(pt), 2);
    for (size_t i = 0; i < 2; i++)
        tot += json_real_value(json_object_get(json_array_get(pt, i), "total_s"));
    double total = json_real_value(json_object_get(cum, "total_s"));
    assert_float_equal(total, tot, 1e-9);
    double sum = json_real_value(json_object_get(json_object_get(cum, "busy"), "s")) +
                 json_real_value(json_object_get(json_object_get(cum, "memory"), "s"));
    const char *k;
    json_t *x;
    json_object_foreach(json_object_get(cum, "sync"), k, x) sum += json_real_value(json_object_get(x, "s"));
    json_t *resid = json_object_get(json_object_get(cum, "memory"), "residual_s");
    assert_float_equal(sum + (resid ? json_real_value(resid) : 0), total, 1e-6);
    /* the barrier of old is timed, and total equals the thread's phases + idle */
    assert_true(json_is_number(json_object_get(json_object_get(json_object_get(cum, "sync"), "barrier"), "s")));
    json_decref(rec);
    sw_run_result_free(&res);
    env_leave(&env);
}

static void run_record_software_counts(void **state)
{
    (void)state;
    tmp_env env;
    env_enter(&env);
    sw_run_result res;
    json_t *rec = run_record("new", 2, "software", &res);
    json_t *cn = json_object_get(rec, "counters");
    if (!strcmp(json_string_value(json_object_get(cn, "backend")), "none")) {
        json_decref(rec);
        sw_run_result_free(&res);
        env_leave(&env);
        SW_SKIP("perf_event_open refused even software counters: the run fell back to no counters");
    }
    assert_true(res.counted);
    json_t *t0 = json_array_get(json_object_get(cn, "per_thread"), 0);
    json_t *tc = json_object_get(json_object_get(json_object_get(json_object_get(t0, "phases"), "composite"), "work"),
                                 "task_clock");
    assert_true(json_is_number(json_object_get(tc, "v")));
    assert_true(json_number_value(json_object_get(tc, "v")) > 0);
    int un = 0, zero = 0;
    assert_true(walk_values(rec, &un, &zero) > 20);
    /* no cycles in the software set: the breakdown is still the work model */
    json_t *bd = json_object_get(rec, "breakdown");
    assert_string_equal(json_string_value(json_object_get(bd, "method")), "work-model");
    json_decref(rec);
    sw_run_result_free(&res);
    env_leave(&env);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(cell_modelled),
    cmocka_unit_test(cell_clamped),
    cmocka_unit_test(cell_stall_events),
    cmocka_unit_test(cell_cpi_derived),
    cmocka_unit_test(cell_no_model_or_calibration),
    cmocka_unit_test(value_sums),
    cmocka_unit_test(run_sums_and_imbalance),
    cmocka_unit_test(calib_round_trip),
    cmocka_unit_test(team_counts_software_wait),
    cmocka_unit_test(counters_none_cost_nothing),
    cmocka_unit_test(counters_no_pmu_reasons),
    cmocka_unit_test(run_record_modelled),
    cmocka_unit_test(run_record_software_counts),
};

SW_TEST_MAIN("breakdown", tests)
