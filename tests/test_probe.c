/* Tests for harness/sw_host and harness/sw_probe: host metadata, the
 * pointer chase, bandwidth, the curve analysis and the saved description. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_test.h"
#include "sw_host.h"
#include "sw_probe.h"

#define KiB ((uint64_t)1024)
#define MiB (KiB * 1024)

static void host_collect_plausible(void **state)
{
    (void)state;
    sw_host h;
    sw_error err = { "", 0 };
    assert_int_equal(sw_host_collect(&h, &err), 0);
    assert_true(h.logical_cpus >= 1);
    assert_true(h.physical_cores >= 1);
    assert_true(h.physical_cores <= h.logical_cpus);
    assert_true(h.numa_nodes >= 1);
    assert_true(h.cpu_model[0] != '\0');
    assert_true(h.kernel[0] != '\0');
    assert_true(h.hostname[0] != '\0');
    assert_true(strstr(h.compiler, __VERSION__) != NULL);
    assert_true(h.timer_res_ns > 0);
    assert_true(h.timer_min_delta_ns > 0 && h.timer_min_delta_ns < 1e6);

    int data_caches = 0;
    for (int i = 0; i < h.ncaches; i++) {
        assert_true(h.caches[i].level >= 1);
        if (i > 0)
            assert_true(h.caches[i].level >= h.caches[i - 1].level);
        if (strcmp(h.caches[i].type, "instruction") != 0 && h.caches[i].size > 0)
            data_caches++;
    }
    assert_true(data_caches >= 1);
    const sw_host_cache *llc = sw_host_last_level_cache(&h);
    assert_non_null(llc);
    assert_true(llc->size >= h.caches[0].size);
    /* paranoid is either read or has a reason, never a silent 0 */
    if (h.paranoid_unavailable[0] == '\0')
        assert_true(h.perf_event_paranoid >= -1 && h.perf_event_paranoid <= 4);
}

static void host_json_round_trip(void **state)
{
    (void)state;
    sw_host h, back;
    sw_error err = { "", 0 };
    assert_int_equal(sw_host_collect(&h, &err), 0);
    json_t *j = sw_host_to_json(&h);
    assert_non_null(j);
    char *text = json_dumps(j, 0);
    json_decref(j);
    assert_non_null(text);
    json_t *k = json_loads(text, 0, NULL);
    free(text);
    assert_non_null(k);
    assert_int_equal(sw_host_from_json(k, &back, &err), 0);
    /* both structs start zeroed and strings are copied up to their NUL, so
     * a faithful round trip is byte-identical (jansson prints doubles with
     * 17 significant digits) */
    assert_memory_equal(&h, &back, sizeof h);

    /* a missing field is an error that names it */
    json_object_del(k, "cpu_model");
    assert_int_equal(sw_host_from_json(k, &back, &err), -1);
    assert_non_null(strstr(err.msg, "cpu_model"));
    json_decref(k);
}

static void chase_is_one_full_cycle(void **state)
{
    (void)state;
    sw_probe_chase c;
    sw_error err = { "", 0 };
    assert_int_equal(sw_probe_chase_init(&c, 1 * MiB, 64, &err), 0);
    const size_t sizes[] = { 128, 192, 4 * KiB, 100 * 64, 256 * KiB, 1 * MiB };
    for (size_t s = 0; s < SW_ARRAY_LEN(sizes); s++) {
        assert_int_equal(sw_probe_chase_build(&c, sizes[s], 42 + s, &err), 0);
        assert_int_equal(c.n, sizes[s] / 64);
        assert_int_equal(sw_probe_chase_cycle_length(&c), c.n);
        /* every line is entered exactly once, and every pointer is the start
         * of a line inside the working set */
        unsigned char *seen = calloc(c.n, 1);
        assert_non_null(seen);
        char *base = c.mem;
        void **p = c.mem;
        for (size_t i = 0; i < c.n; i++) {
            char *next = *p;
            assert_true(next >= base && next < base + c.bytes);
            assert_int_equal((size_t)(next - base) % 64, 0);
            size_t idx = (size_t)(next - base) / 64;
            assert_int_equal(seen[idx], 0);
            seen[idx] = 1;
            p = (void **)next;
        }
        assert_ptr_equal(p, c.mem);
        free(seen);
        /* the runner ends where walking by hand ends */
        void *end = sw_probe_chase_run(&c, NULL, c.n + 3);
        void **q = c.mem;
        for (int i = 0; i < 3; i++)
            q = *q;
        assert_ptr_equal(end, q);
    }
    /* bad sizes are refused with a reason */
    assert_int_equal(sw_probe_chase_build(&c, 64, 1, &err), -1);
    assert_int_equal(sw_probe_chase_build(&c, 2 * MiB + 4096, 1, &err), -1);
    assert_non_null(strstr(err.msg, "working set"));
    sw_probe_chase_free(&c);
    assert_int_equal(sw_probe_chase_init(&c, 1 * MiB, 48, &err), -1);
}

static void chase_l1_faster_than_dram(void **state)
{
    (void)state;
    sw_probe_chase c;
    sw_error err = { "", 0 };
    assert_int_equal(sw_probe_chase_init(&c, 64 * MiB, 64, &err), 0);
    double small, big, lo, hi;
    assert_int_equal(sw_probe_chase_build(&c, 16 * KiB, 7, &err), 0);
    sw_probe_chase_time(&c, 200000, 3, &small, &lo, &hi);
    assert_true(lo <= small && small <= hi);
    assert_int_equal(sw_probe_chase_build(&c, 64 * MiB, 8, &err), 0);
    sw_probe_chase_time(&c, 200000, 3, &big, &lo, &hi);
    sw_probe_chase_free(&c);
    printf("chase: 16 KiB %.2f ns, 64 MiB %.2f ns, ratio %.1f\n", small, big, big / small);
    assert_true(small > 0.05 && small < 20);
    /* any memory hierarchy makes DRAM (or a large last level) several times
     * slower than L1; 3x leaves room for a noisy VM */
    assert_true(big > 3 * small);
}

static void bandwidth_positive(void **state)
{
    (void)state;
    sw_error err = { "", 0 };
    double copy1, triad1, copy2, triad2;
    assert_int_equal(sw_probe_bandwidth(1, 16 * MiB, 2, &copy1, &triad1, &err), 0);
    assert_int_equal(sw_probe_bandwidth(2, 16 * MiB, 2, &copy2, &triad2, &err), 0);
    printf("bandwidth 16 MiB arrays: copy %.1f / %.1f GB/s, triad %.1f / %.1f GB/s (1 / 2 threads)\n",
           copy1, copy2, triad1, triad2);
    assert_true(copy1 > 0.1 && copy1 < 10000);
    assert_true(triad1 > 0.1 && triad1 < 10000);
    assert_true(copy2 > 0.1 && triad2 > 0.1);
    assert_int_equal(sw_probe_bandwidth(0, 16 * MiB, 2, &copy1, &triad1, &err), -1);
    assert_int_equal(sw_probe_bandwidth(4, 64, 2, &copy1, &triad1, &err), -1);
}

/* A synthetic host: L1d 32 KiB, L2 1 MiB, L3 8 MiB, and a curve with
 * plateaus at 1, 4, 15 and 80 ns. */
static void synthetic(sw_host_probe *p, const double *ns, int n)
{
    memset(p, 0, sizeof *p);
    const uint64_t sizes[] = { 32 * KiB, 1 * MiB, 8 * MiB };
    const char *types[] = { "data", "unified", "unified" };
    for (int i = 0; i < 3; i++) {
        sw_host_cache *c = &p->host.caches[p->host.ncaches++];
        c->level = i + 1;
        snprintf(c->type, sizeof c->type, "%s", types[i]);
        c->size = sizes[i];
        c->line = 64;
        c->count = 1;
    }
    /* an instruction cache must not count as a level */
    sw_host_cache *ic = &p->host.caches[p->host.ncaches++];
    ic->level = 1;
    snprintf(ic->type, sizeof ic->type, "instruction");
    ic->size = 32 * KiB;
    for (int i = 0; i < n; i++) {
        p->points[i].bytes = 4 * KiB << i;
        p->points[i].ns = p->points[i].ns_min = p->points[i].ns_max = ns[i];
    }
    p->npoints = n;
}

static void analysis_finds_levels(void **state)
{
    (void)state;
    /* 4K 8K 16K 32K | 64K .. 512K | 1M: mixed | 2M 4M | 8M | 16M .. 128M */
    const double ns[] = { 1.0, 1.0, 1.0, 1.1, 4.0, 4.0, 4.1, 4.3, 9.0, 15.0, 15.5, 40.0,
                          80.0, 82.0, 84.0, 86.0 };
    sw_host_probe p;
    synthetic(&p, ns, (int)SW_ARRAY_LEN(ns));
    sw_probe_analyse(&p);
    assert_string_equal(p.points[3].fits, "L1d");
    assert_string_equal(p.points[4].fits, "L2");
    assert_string_equal(p.points[11].fits, "L3");
    assert_string_equal(p.points[12].fits, "DRAM");

    assert_int_equal(p.nlevels, 4);
    assert_string_equal(p.levels[0].name, "L1d");
    assert_true(fabs(p.levels[0].ns - 1.0) < 1e-9);
    assert_int_equal(p.levels[0].shown, 1);
    assert_string_equal(p.levels[1].name, "L2");
    assert_true(fabs(p.levels[1].ns - 4.05) < 1e-9);
    assert_int_equal(p.levels[1].shown, 1);
    assert_string_equal(p.levels[2].name, "L3");
    assert_true(fabs(p.levels[2].ns - 15.25) < 1e-9);
    assert_int_equal(p.levels[2].shown, 1);
    assert_string_equal(p.levels[3].name, "DRAM");
    assert_true(fabs(p.levels[3].ns - 83.0) < 1e-9);
    assert_true(p.monotone);

    assert_int_equal(p.nplateaus, 4);
    assert_int_equal(p.plateaus[0].to_bytes, 32 * KiB);
    assert_int_equal(p.plateaus[1].from_bytes, 64 * KiB);
    assert_int_equal(p.plateaus[1].to_bytes, 512 * KiB);
    assert_int_equal(p.plateaus[2].from_bytes, 2 * MiB);
    assert_int_equal(p.plateaus[3].from_bytes, 16 * MiB);
    assert_string_equal(p.plateaus[3].matches, "DRAM");

    /* A curve that climbs steadily by 1.25x a doubling past L2 has no
     * plateau near the 8 MiB L3: it must not pass for one. */
    double climb[16];
    memcpy(climb, ns, sizeof climb);
    for (int i = 8; i < 16; i++)
        climb[i] = climb[i - 1] * 1.25;
    synthetic(&p, climb, 16);
    sw_probe_analyse(&p);
    assert_int_equal(p.levels[1].shown, 1);
    assert_int_equal(p.levels[2].shown, 0);
    assert_non_null(strstr(p.levels[2].note, "no flat stretch"));

    /* a dip breaks monotonicity, and the sweep ending early leaves DRAM
     * unavailable with the reason */
    double dip[8];
    memcpy(dip, ns, sizeof dip);
    dip[6] = 2.0;
    synthetic(&p, dip, 8);
    sw_probe_analyse(&p);
    assert_false(p.monotone);
    assert_int_equal(p.worst_drop_bytes, 256 * KiB);
    assert_true(p.levels[3].unavailable[0] != '\0');
    assert_int_equal(p.levels[2].shown, -1);
}

/* The real curve over L1 and L2: monotone, and both levels hwloc reports
 * show (this is the "monotone enough to show the levels" check,
 * limited to the private levels so the test stays short). */
static void real_curve_shows_private_levels(void **state)
{
    (void)state;
    sw_host_probe *p = calloc(1, sizeof *p);
    sw_error err = { "", 0 };
    assert_non_null(p);
    assert_int_equal(sw_host_collect(&p->host, &err), 0);
    const sw_host_cache *l2 = NULL, *l1 = NULL;
    for (int i = 0; i < p->host.ncaches; i++) {
        const sw_host_cache *c = &p->host.caches[i];
        if (!strcmp(c->type, "instruction"))
            continue;
        if (c->level == 1)
            l1 = c;
        if (c->level == 2)
            l2 = c;
    }
    if (!l1 || !l2 || l2->size > 4 * MiB) {
        free(p);
        SW_SKIP("hwloc reports no L1 and L2 below 4 MiB: no latency curve to judge");
    }
    uint64_t max = 4 * l2->size;
    sw_probe_chase c;
    assert_int_equal(sw_probe_chase_init(&c, max, 64, &err), 0);
    /* Other processes (parallel builds, other tests) share this host's
     * cores and so their L1/L2 with the test; their interference only ever
     * adds time, so the curve is judged on the fastest repetition of each
     * working set (the probe itself reports the median), and the hierarchy
     * must show in one of three sweeps. */
    int ok = 0;
    for (int attempt = 1; attempt <= 3 && !ok; attempt++) {
        p->npoints = 0;
        for (uint64_t s = 4 * KiB; s <= max; s *= 2) {
            sw_probe_point *pt = &p->points[p->npoints++];
            pt->bytes = s;
            assert_int_equal(sw_probe_chase_build(&c, s, s + (uint64_t)attempt, &err), 0);
            sw_probe_chase_time(&c, 400000, 7, &pt->ns, &pt->ns_min, &pt->ns_max);
            pt->ns = pt->ns_min;
        }
        sw_probe_analyse(p);
        printf("sweep %d:", attempt);
        for (int i = 0; i < p->npoints; i++)
            printf(" %llu KiB %.2f;", (unsigned long long)(p->points[i].bytes / KiB), p->points[i].ns);
        printf("\n  L1 %.2f ns shown %d (%.1fx), L2 %.2f ns shown %d (%.1fx), worst drop %.2f\n",
               p->levels[0].ns, p->levels[0].shown, p->levels[0].knee_ratio, p->levels[1].ns,
               p->levels[1].shown, p->levels[1].knee_ratio, p->worst_drop);
        ok = p->monotone && p->levels[0].shown == 1 && p->levels[1].shown == 1
             && p->levels[0].ns < p->levels[1].ns;
    }
    sw_probe_chase_free(&c);
    assert_true(ok);
    free(p);
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    if (!d)
        return -1;
    for (struct dirent *e; (e = readdir(d));)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
            n++;
    closedir(d);
    return n;
}

static void save_load_round_trip(void **state)
{
    (void)state;
    char tmp[] = "/tmp/sw-test-probe-XXXXXX";
    assert_non_null(mkdtemp(tmp));
    const char *old = getenv("XDG_CONFIG_HOME");
    char *saved_env = old ? strdup(old) : NULL;
    setenv("XDG_CONFIG_HOME", tmp, 1);

    sw_probe_options o;
    sw_probe_options_default(&o, 1);
    o.max_size = 1 * MiB;
    o.loads = 20000;
    o.bw_array_bytes = 8 * MiB;
    o.bw_reps = 2;
    sw_host_probe *p = calloc(1, sizeof *p), *q = calloc(1, sizeof *q);
    sw_error err = { "", 0 };
    assert_non_null(p);
    assert_non_null(q);
    assert_int_equal(sw_probe_run(&o, p, &err), 0);
    assert_int_equal(p->npoints, 9); /* 4 KiB .. 1 MiB */
    assert_true(p->nbw >= 2);
    double g = 0;
    assert_int_equal(sw_probe_bandwidth_gbps(p, "triad", 1, &g), 0);
    assert_true(g > 0);
    assert_int_equal(sw_probe_bandwidth_gbps(p, "scale", 1, &g), -1);
    /* no PMU or a PMU: either way every counter says what happened */
    for (int i = 0; i < p->ncounters; i++)
        assert_true(!strcmp(p->counters[i].status, "counts")
                    || !strncmp(p->counters[i].status, "unavailable:", 12));

    char path[4096], want[4200];
    assert_int_equal(sw_probe_save(p, path, sizeof path, &err), 0);
    snprintf(want, sizeof want, "%s/shearbench/host-", tmp);
    assert_int_equal(strncmp(path, want, strlen(want)), 0);
    assert_int_equal(access(path, R_OK), 0);
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/shearbench", tmp);
    assert_int_equal(count_entries(dir), 1); /* no temporary left behind */

    assert_int_equal(sw_probe_load_saved(q, &err), 0);
    assert_memory_equal(&p->host.caches, &q->host.caches, sizeof p->host.caches);
    assert_string_equal(p->host.cpu_model, q->host.cpu_model);
    assert_string_equal(p->host.hostname, q->host.hostname);
    assert_int_equal(p->npoints, q->npoints);
    assert_int_equal(p->nlevels, q->nlevels);
    assert_int_equal(p->nplateaus, q->nplateaus);
    assert_int_equal(p->nbw, q->nbw);
    assert_int_equal(p->ncounters, q->ncounters);
    assert_int_equal(p->monotone, q->monotone);
    for (int i = 0; i < p->npoints; i++) {
        assert_int_equal(p->points[i].bytes, q->points[i].bytes);
        assert_true(fabs(p->points[i].ns - q->points[i].ns) <= 1e-5 * p->points[i].ns);
        assert_string_equal(p->points[i].fits, q->points[i].fits);
    }
    for (int i = 0; i < p->nlevels; i++) {
        assert_string_equal(p->levels[i].name, q->levels[i].name);
        assert_string_equal(p->levels[i].unavailable, q->levels[i].unavailable);
        assert_int_equal(p->levels[i].shown, q->levels[i].shown);
        assert_true(fabs(p->levels[i].ns - q->levels[i].ns) <= 1e-5 * p->levels[i].ns);
    }
    for (int i = 0; i < p->nbw; i++)
        assert_true(fabs(p->bw[i].gbps - q->bw[i].gbps) <= 1e-5 * p->bw[i].gbps);
    for (int i = 0; i < p->ncounters; i++)
        assert_string_equal(p->counters[i].status, q->counters[i].status);

    /* a damaged file is refused, naming the file and the field */
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("{\"version\": 1, \"created_unix\": 0}\n", f);
    fclose(f);
    assert_int_equal(sw_probe_load_saved(q, &err), -1);
    assert_non_null(strstr(err.msg, path));
    assert_non_null(strstr(err.msg, "seconds"));
    f = fopen(path, "w");
    assert_non_null(f);
    fputs("{\"version\": ", f);
    fclose(f);
    assert_int_equal(sw_probe_load_saved(q, &err), -1);
    assert_non_null(strstr(err.msg, path));

    unlink(path);
    assert_int_equal(sw_probe_load_saved(q, &err), -1);
    assert_non_null(strstr(err.msg, "shearbench probe"));
    rmdir(dir);
    assert_int_equal(rmdir(tmp), 0);
    if (saved_env) {
        setenv("XDG_CONFIG_HOME", saved_env, 1);
        free(saved_env);
    } else {
        unsetenv("XDG_CONFIG_HOME");
    }
    free(p);
    free(q);
}

static void saved_path_sanitises_hostname(void **state)
{
    (void)state;
    char tmp[] = "/tmp/sw-test-probe-XXXXXX";
    assert_non_null(mkdtemp(tmp));
    const char *old = getenv("XDG_CONFIG_HOME");
    char *saved_env = old ? strdup(old) : NULL;
    setenv("XDG_CONFIG_HOME", tmp, 1);
    char path[4096], want[4200];
    sw_error err = { "", 0 };
    assert_int_equal(sw_probe_saved_path("../evil/host", path, sizeof path, &err), 0);
    snprintf(want, sizeof want, "%s/shearbench/host-_._evil_host.json", tmp);
    assert_string_equal(path, want);
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/shearbench", tmp);
    rmdir(dir);
    assert_int_equal(rmdir(tmp), 0);
    if (saved_env) {
        setenv("XDG_CONFIG_HOME", saved_env, 1);
        free(saved_env);
    } else {
        unsetenv("XDG_CONFIG_HOME");
    }
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(host_collect_plausible),
    cmocka_unit_test(host_json_round_trip),
    cmocka_unit_test(chase_is_one_full_cycle),
    cmocka_unit_test(chase_l1_faster_than_dram),
    cmocka_unit_test(bandwidth_positive),
    cmocka_unit_test(analysis_finds_levels),
    cmocka_unit_test(real_curve_shows_private_levels),
    cmocka_unit_test(save_load_round_trip),
    cmocka_unit_test(saved_path_sanitises_hostname),
};

SW_TEST_MAIN("probe", tests)
