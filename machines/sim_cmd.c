/* shearbench sim: render frames on P simulated processors of a machine. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_backend.h"
#include "sim_result.h"
#include "sim_bench.h"
#include "sw_commands.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_record.h"
#include "sw_run.h"
#include "sw_tune.h"

typedef struct sim_cmd_opts {
    char machine[1024];
    int procs;
    uint64_t cache_size;
    uint32_t line, assoc;
    int nsweep;
    uint64_t sweep[SIM_MAX_VIEWS - 1];
    uint64_t quantum;
    int bench;
} sim_cmd_opts;

static int parse_u32_size(const char *opt, const char *v, uint32_t *out, sw_error *err)
{
    uint64_t x;
    if (sim_parse_size(v, &x) != 0 || x == 0 || x > (1u << 30))
        return sw_error_usage(err, "%s '%s': expected a size like 64 or 4K", opt, v);
    *out = (uint32_t)x;
    return 0;
}

/* Takes the simulator's own options out of argv (the rest goes to
 * sw_opts_parse). Returns the new argc, or -1 with err. */
static int take_sim_opts(int argc, char **argv, sim_cmd_opts *so, sw_error *err)
{
    int n = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *names[] = { "--machine", "--procs", "--cache-size", "--line", "--assoc", "--sweep-cache",
                                "--quantum" };
        int k = -1;
        for (int j = 0; j < (int)SW_ARRAY_LEN(names); j++)
            if (!strcmp(a, names[j]))
                k = j;
        if (!strcmp(a, "--bench")) {
            so->bench = 1;
            continue;
        }
        if (!strcmp(a, "--threads"))
            return sw_error_usage(err, "--threads: the simulator takes --procs P");
        if (k < 0) {
            argv[n++] = argv[i];
            continue;
        }
        if (i + 1 >= argc)
            return sw_error_usage(err, "option '%s' needs a value", a);
        const char *v = argv[++i];
        uint64_t x;
        switch (k) {
        case 0:
            if (strlen(v) >= sizeof so->machine)
                return sw_error_usage(err, "--machine '%s': name too long", v);
            snprintf(so->machine, sizeof so->machine, "%s", v);
            break;
        case 1:
            if (sw_parse_int("--procs", v, 1, SIM_MAX_PROCS, &so->procs, err) != 0)
                return -1;
            break;
        case 2:
            if (sim_parse_size(v, &so->cache_size) != 0 || so->cache_size == 0)
                return sw_error_usage(err, "--cache-size '%s': expected a size like 64K or 1M", v);
            break;
        case 3:
            if (parse_u32_size("--line", v, &so->line, err) != 0)
                return -1;
            break;
        case 4: {
            int as;
            if (sw_parse_int("--assoc", v, 1, 1 << 16, &as, err) != 0)
                return -1;
            so->assoc = (uint32_t)as;
            break;
        }
        case 5: {
            char buf[1024];
            snprintf(buf, sizeof buf, "%s", v);
            so->nsweep = 0;
            for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
                if (so->nsweep >= SIM_MAX_VIEWS - 1)
                    return sw_error_usage(err, "--sweep-cache: at most %d sizes in one pass", SIM_MAX_VIEWS - 1);
                if (sim_parse_size(t, &x) != 0 || x == 0)
                    return sw_error_usage(err, "--sweep-cache '%s': expected sizes like 1K,2K,...,1M", t);
                so->sweep[so->nsweep++] = x;
            }
            if (!so->nsweep)
                return sw_error_usage(err, "--sweep-cache '%s': no sizes", v);
            break;
        }
        default:
            if (sim_parse_size(v, &so->quantum) != 0 || so->quantum == 0)
                return sw_error_usage(err, "--quantum '%s': expected a number of cycles", v);
            break;
        }
    }
    argv[n] = NULL;
    return n;
}

static void usage(void)
{
    sw_opts_usage("sim", SW_OPT_RENDER | SW_OPT_PARALLEL | SW_OPT_MEASURE,
                  "--machine NAME|FILE --procs P --dataset D --variant V [options]",
                  "Renders --frames frames on P simulated processors of a machine description\n"
                  "(machines/*.machine) and prints, per phase and in total, references, misses by\n"
                  "class, where misses were served, and the simulated time breakdown.\n\n"
                  "simulator options:\n"
                  "      --machine NAME|FILE       machine description (required)\n"
                  "      --procs P                 virtual processors, 1..64 (default 1)\n"
                  "      --cache-size S            override the coherent cache size (e.g. 256K)\n"
                  "      --line L                  override its line size in bytes\n"
                  "      --assoc A                 override its associativity\n"
                  "      --sweep-cache S1,S2,...   also count misses for these cache sizes, in the\n"
                  "                                same pass (working-set curve; at most 15)\n"
                  "      --quantum C               cycles a processor may run ahead (default 1000)\n"
                  "      --bench                   simulator speed: synthetic references/s at P = 1\n"
                  "                                and 32 with full classification");
}

static double pct(uint64_t a, uint64_t b)
{
    return b ? 100.0 * (double)a / (double)b : 0.0;
}

static void print_counts(const char *label, const sim_counts *c)
{
    printf("  %-10s %12llu %10llu %6.3f%% %9llu %9llu %9llu %9llu %9llu %8llu | %9llu %9llu %9llu\n", label,
           (unsigned long long)c->refs, (unsigned long long)c->misses, pct(c->misses, c->refs),
           (unsigned long long)c->kind[SIM_COLD], (unsigned long long)c->kind[SIM_CAPACITY],
           (unsigned long long)c->kind[SIM_CONFLICT], (unsigned long long)c->kind[SIM_TRUE_SHARING],
           (unsigned long long)c->kind[SIM_FALSE_SHARING], (unsigned long long)c->upgrades,
           (unsigned long long)c->local, (unsigned long long)c->remote_2hop, (unsigned long long)c->remote_3hop);
}

static int run_bench(const sim_cmd_opts *so, sw_error *err)
{
    sim_machine m;
    if (sim_machine_load(so->machine[0] ? so->machine : "sim-dsm", &m, err) != 0)
        return -1;
    const int procs[2] = { 1, 32 };
    printf("simulator speed on %s (synthetic renderer-like traffic, full classification, 1 view):\n", m.name);
    for (int i = 0; i < 2; i++) {
        sim_bench_result br;
        if (sim_bench_refs(&m, procs[i], 1, 20000000, &br, err) != 0)
            return -1;
        printf("  P = %2d: %llu references in %.3f s: %.1f M refs/s (%.1f M per CPU second), %llu misses, "
               "%llu sharing, %.1f MiB state\n",
               procs[i], (unsigned long long)br.refs, br.seconds, br.refs_per_s / 1e6, br.refs_per_cpu_s / 1e6,
               (unsigned long long)br.misses, (unsigned long long)br.sharing_misses, br.memory_bytes / 1048576.0);
    }
    return 0;
}

int sw_cmd_sim(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER | SW_OPT_PARALLEL | SW_OPT_MEASURE;
    sw_error err = { { 0 }, 0 };
    sim_cmd_opts so;
    memset(&so, 0, sizeof so);
    so.procs = 1;
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
            usage();
            return 0;
        }
    char **av = calloc((size_t)argc + 1, sizeof *av);
    if (!av)
        return sw_error_set(&err, "out of memory"), sw_cmd_fail("sim", &err);
    memcpy(av, argv, (size_t)argc * sizeof *av);
    int ac = take_sim_opts(argc, av, &so, &err);
    sw_opts o;
    sw_opts_default(&o);
    int rc = ac < 0 ? -1 : sw_opts_parse(&o, groups, ac, av, NULL, &err);
    free(av);
    if (rc < 0)
        return sw_cmd_fail("sim", &err);
    if (so.bench)
        return run_bench(&so, &err) ? sw_cmd_fail("sim", &err) : 0;
    if (!so.machine[0]) {
        sw_error_usage(&err, "--machine NAME|FILE is required (e.g. --machine sim-dsm)");
        return sw_cmd_fail("sim", &err);
    }
    o.threads = so.procs;
    sim_machine m;
    if (sim_machine_load(so.machine, &m, &err) != 0 ||
        sim_machine_override(&m, so.cache_size, so.line, so.assoc, &err) != 0)
        return sw_cmd_fail("sim", &err);
    sim_view_spec views[SIM_MAX_VIEWS];
    int nviews = 1 + so.nsweep;
    views[0].size = 0;
    views[0].assoc = 0;
    for (int i = 0; i < so.nsweep; i++) {
        views[1 + i].size = so.sweep[i];
        views[1 + i].assoc = 0;
    }
    sw_variant_config vc;
    if (sw_variant_config_from_opts(&vc, &o, &err) != 0)
        return sw_cmd_fail("sim", &err);
    sw_volume vol;
    if (sw_dataset_load(o.dataset, &vol, &err) != 0)
        return sw_cmd_fail("sim", &err);
    sw_volume_info vi;
    sw_volume_info_from(&vi, &vol);
    sw_renderer r;
    rc = sw_renderer_init(&r, &vol, &o.render, &err);
    sw_volume_free(&vol);
    if (rc != 0)
        return sw_cmd_fail("sim", &err);
    vi.nonempty = r.rle.nonempty;
    /* --chunk auto / --steal-chunk auto: the value tuned on this machine for
     * P and the dataset (shearbench tune --machine), else the model's */
    char mkey[128];
    sw_tune_sim_machine_key(m.name, so.cache_size, so.line, so.assoc, mkey, sizeof mkey);
    if (sw_tune_sim_resolve(&vc, mkey, vi.name, &err) != 0) {
        sw_renderer_free(&r);
        return sw_cmd_fail("sim", &err);
    }
    sim_sched_config scfg = { so.quantum, 0, 0 };
    sim_backend *b = sim_backend_create(&m, so.procs, nviews > 1 ? views : NULL, nviews, &scfg, &err);
    if (!b) {
        sw_renderer_free(&r);
        return sw_cmd_fail("sim", &err);
    }
    sw_engine *e = sw_engine_new(&r, &vc, sim_backend_sync(b), &err);
    if (!e) {
        sim_backend_destroy(b);
        sw_renderer_free(&r);
        return sw_cmd_fail("sim", &err);
    }
    sim_backend_attach(b, e, &r);
    const int P = so.procs, N = o.frames;
    printf("sim: %s (%dx%dx%d), variant %s, %d simulated processor%s of %s, %d frame%s, image %dx%d\n", vi.name,
           vi.dim[0], vi.dim[1], vi.dim[2], o.variant, P, P > 1 ? "s" : "", m.name, N, N > 1 ? "s" : "",
           o.render.image_w, o.render.image_h);
    {
        const char *key = sw_tune_chunk_key(vc.kind);
        if (key) {
            int own = !strcmp(key, "chunk") ? vc.chunk : vc.steal_chunk;
            if (own > 0)
                printf("%s: %d (%s)\n", !strcmp(key, "chunk") ? "task chunk" : "steal chunk", own,
                       sw_chunk_source_names[vc.chunk_source]);
            else
                printf("%s: the model default, per frame (model)\n", !strcmp(key, "chunk") ? "task chunk" : "steal chunk");
        }
    }
    int cl = sim_machine_coherent_level(&m);
    const sim_level *lv = &m.level[cl >= 0 ? cl : m.nlevels - 1];
    printf("machine: %s; coherent %s: %llu B, %u B lines, %u-way; %.0f MHz; busy cycles: %g/sample %g/run "
           "%g/skipped pixel %g/warped pixel\n",
           m.description, cl >= 0 ? "cache" : "page store", (unsigned long long)(cl >= 0 ? lv->size : m.node_memory),
           cl >= 0 ? lv->line : m.page_size, cl >= 0 ? lv->assoc : 8u, m.clock_mhz, m.busy.voxel, m.busy.run,
           m.busy.pixel_skipped, m.busy.pixel_warped);
    sw_run_result res;
    memset(&res, 0, sizeof res);
    res.frames = N;
    res.reps = 1;
    res.threads = P;
    res.chunk_source = vc.chunk_source;
    res.frame_ms = calloc((size_t)N, sizeof *res.frame_ms);
    res.thread = calloc((size_t)P, sizeof *res.thread);
    int status = 0;
    if (!res.frame_ms || !res.thread) {
        sw_error_set(&err, "out of memory for %d frames", N);
        status = sw_cmd_fail("sim", &err);
        goto done;
    }
    uint64_t t0 = sw_now_ns();
    for (int n = 0; n < N; n++) {
        sw_view view;
        sw_view_for_frame(&o.view, o.step, n, &view);
        if (sw_engine_render(e, &view, &err) != 0) {
            if (sim_backend_error(b)[0])
                sw_error_prefix(&err, "%s", sim_backend_error(b));
            status = sw_cmd_fail("sim", &err);
            goto done;
        }
        if (sim_error(sim_backend_cache(b))) {
            sw_error_set(&err, "%s", sim_error(sim_backend_cache(b)));
            status = sw_cmd_fail("sim", &err);
            goto done;
        }
        sim_result_add_frame(&res, n, &m, b, e);
    }
    double host_s = (sw_now_ns() - t0) / 1e9;
    /* time per phase, summed over processors */
    sim_phase_cycles pc;
    sim_result_finish(&res, N, &m, b, &pc);
    uint64_t *busy = pc.busy, *stall = pc.stall, *sync = pc.sync, idle = pc.idle;
    sw_image img = { r.opts.image_w, r.opts.image_h, r.final };
    res.image_checksum = sw_image_checksum(&img);

    sim_stats *st = calloc(1, sizeof *st);
    if (!st) {
        sw_error_set(&err, "out of memory for statistics");
        status = sw_cmd_fail("sim", &err);
        goto done;
    }
    sim_stats_get(sim_backend_cache(b), 0, st);
    if (sim_stats_check(st, &err) != 0) {
        free(st);
        status = sw_cmd_fail("sim", &err);
        goto done;
    }
    printf("\nmemory references and misses at the coherent level, all processors, %d frame%s:\n", N, N > 1 ? "s" : "");
    printf("  %-10s %12s %10s %7s %9s %9s %9s %9s %9s %8s | %9s %9s %9s\n", "phase", "refs", "misses", "rate",
           "cold", "capacity", "conflict", "true-sh", "false-sh", "upgrades", "local", "2-hop", "3-hop");
    sim_counts tot;
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        sim_counts c;
        sim_stats_sum(st, ph, &c);
        if (c.refs)
            print_counts(sim_phase_name((sim_phase)ph), &c);
    }
    sim_stats_sum(st, -1, &tot);
    print_counts("total", &tot);
    uint64_t tb = 0, ts = 0, tw = 0;
    printf("\nsimulated time, processor-seconds summed over %d processors (%.0f MHz):\n", P, m.clock_mhz);
    printf("  %-10s %12s %12s %12s\n", "phase", "busy", "mem stall", "sync");
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        if (!busy[ph] && !stall[ph] && !sync[ph])
            continue;
        printf("  %-10s %12.6f %12.6f %12.6f\n", sim_phase_name((sim_phase)ph), sim_cycles_to_s(&m, busy[ph]),
               sim_cycles_to_s(&m, stall[ph]), sim_cycles_to_s(&m, sync[ph]));
        tb += busy[ph];
        ts += stall[ph];
        tw += sync[ph];
    }
    uint64_t all = tb + ts + tw + idle;
    printf("  %-10s %12.6f %12.6f %12.6f   + idle %.6f\n", "total", sim_cycles_to_s(&m, tb), sim_cycles_to_s(&m, ts),
           sim_cycles_to_s(&m, tw), sim_cycles_to_s(&m, idle));
    printf("  breakdown (simulated): busy %.1f%%, memory stall %.1f%%, sync %.1f%%, idle %.1f%%\n", pct(tb, all),
           pct(ts, all), pct(tw, all), pct(idle, all));
    double frame_s = sim_cycles_to_s(&m, sim_backend_cycles(b)) / N;
    printf("simulated frame time: %.3f ms (mean of %d; median %.3f ms)\n", frame_s * 1e3, N, res.median_ms);
    printf("speedup basis: busy + stall summed over processors %.3f ms a frame (efficiency %.1f%% of %d x frame "
           "time); speedup = this variant's frame time at --procs 1 / the frame time above\n",
           sim_cycles_to_s(&m, tb + ts) / N * 1e3, pct(tb + ts, (uint64_t)P * (sim_backend_cycles(b))), P);
    if (so.nsweep) {
        printf("\nworking-set sweep (same execution, %d cache sizes, %u B lines):\n", so.nsweep, st->line);
        printf("  %10s %6s %10s %7s %9s %9s %9s %9s %9s\n", "size", "assoc", "misses", "rate", "cold", "capacity",
               "conflict", "true-sh", "false-sh");
    }
    for (int v = 1; v < nviews; v++) {
        sim_stats *sv = calloc(1, sizeof *sv);
        if (!sv)
            break;
        sim_stats_get(sim_backend_cache(b), v, sv);
        sim_counts c;
        sim_stats_sum(sv, -1, &c);
        printf("  %10llu %6u %10llu %6.3f%% %9llu %9llu %9llu %9llu %9llu\n", (unsigned long long)sv->cache_size,
               sv->assoc, (unsigned long long)c.misses, pct(c.misses, c.refs), (unsigned long long)c.kind[SIM_COLD],
               (unsigned long long)c.kind[SIM_CAPACITY], (unsigned long long)c.kind[SIM_CONFLICT],
               (unsigned long long)c.kind[SIM_TRUE_SHARING], (unsigned long long)c.kind[SIM_FALSE_SHARING]);
        free(sv);
    }
    printf("host: %.2f s for %llu references (%.1f M refs/s), simulator state %.1f MiB; image checksum %016llx\n",
           host_s, (unsigned long long)tot.refs, host_s > 0 ? tot.refs / host_s / 1e6 : 0.0,
           sim_memory_bytes(sim_backend_cache(b)) / 1048576.0, (unsigned long long)res.image_checksum);
    if (o.json[0]) {
        json_t *rec = sw_record_build(&o, &vi, &res, NULL);
        json_object_set_new(rec, "kind", json_string("simulated"));
        json_t *sim = sim_result_json(&m, b, P, N, nviews, &pc, host_s);
        json_object_set_new(rec, "sim", sim);
        if (sw_record_write(o.json, rec, 0, &err) != 0)
            status = sw_cmd_fail("sim", &err);
        else
            printf("record: %s\n", o.json);
        json_decref(rec);
    }
    free(st);
done:
    sw_run_result_free(&res);
    sw_engine_free(e);
    sim_backend_destroy(b);
    sw_renderer_free(&r);
    return status;
}
