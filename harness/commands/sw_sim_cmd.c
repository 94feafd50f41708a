/* shearbench sim: render frames on P simulated processors of a machine. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_backend.h"
#include "sim_result.h"
#include "sim_bench.h"
#include "sw_build_info.h"
#include "sw_commands.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_record.h"
#include "sw_run.h"
#include "sw_run_config.h"
#include "sw_tune.h"

typedef struct sim_cmd_opts {
    char machine[1024];
    int procs;
    uint64_t cache_size;
    uint32_t line, assoc;
    int nsweep;
    uint64_t sweep[SIM_WSET_MAX];
    uint32_t sweep_assoc;
    uint64_t quantum;
    int bench;
} sim_cmd_opts;

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* "1K,2K,...,1M" or "1K..16M" (every power of two between): sorted. */
static int parse_sweep(const char *v, sim_cmd_opts *so, sw_error *err)
{
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", v);
    so->nsweep = 0;
    char *dots = strstr(buf, "..");
    if (dots) {
        uint64_t lo, hi;
        *dots = 0;
        if (sim_parse_size(buf, &lo) || sim_parse_size(dots + 2, &hi) || !lo || lo > hi || (lo & (lo - 1)) ||
            (hi & (hi - 1)))
            return sw_error_usage(err, "--sweep-cache '%s': expected a range of powers of two like 1K..16M", v);
        for (uint64_t x = lo; x <= hi; x *= 2) {
            if (so->nsweep == SIM_WSET_MAX)
                return sw_error_usage(err, "--sweep-cache '%s': at most %d sizes in one pass", v, SIM_WSET_MAX);
            so->sweep[so->nsweep++] = x;
        }
        return 0;
    }
    for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        uint64_t x;
        if (so->nsweep >= SIM_WSET_MAX)
            return sw_error_usage(err, "--sweep-cache: at most %d sizes in one pass", SIM_WSET_MAX);
        if (sim_parse_size(t, &x) != 0 || x == 0 || (x & (x - 1)))
            return sw_error_usage(err, "--sweep-cache '%s': expected powers of two like 1K,2K,...,1M", t);
        so->sweep[so->nsweep++] = x;
    }
    if (!so->nsweep)
        return sw_error_usage(err, "--sweep-cache '%s': no sizes", v);
    qsort(so->sweep, (size_t)so->nsweep, sizeof *so->sweep, cmp_u64);
    for (int i = 1; i < so->nsweep; i++)
        if (so->sweep[i] == so->sweep[i - 1])
            return sw_error_usage(err, "--sweep-cache '%s': %llu twice", v, (unsigned long long)so->sweep[i]);
    return 0;
}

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
                                "--quantum", "--sweep-assoc" };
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
        case 5:
            if (parse_sweep(v, so, err) != 0)
                return -1;
            break;
        case 7: {
            int as;
            if (sw_parse_int("--sweep-assoc", v, 1, 64, &as, err) != 0)
                return -1;
            so->sweep_assoc = (uint32_t)as;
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
                  "      --sweep-cache S1,S2,...   also count misses for these cache sizes (powers of\n"
                  "                                two, or a range like 1K..16M), in the same pass\n"
                  "                                (working-set curve; at most 24; the knee is printed)\n"
                  "      --sweep-assoc A           the sweep's associativity (default: the machine's)\n"
                  "      --quantum C               cycles a processor may run ahead (default 1000)\n"
                  "      --bench                   simulator speed: synthetic references/s at P = 1\n"
                  "                                and 32 with full classification\n\n"
                  "References are 4-byte words loaded or stored (a 16-byte pixel is 4); misses are\n"
                  "per line touched. The first --warmup frames (default 1) are reported apart from\n"
                  "the steady ones. On a page machine (svm) the time splits as the paper's Figures\n"
                  "21-22: busy, data wait (remote page faults), diffs, local memory, barrier, lock.");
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

/* Page machines: the protocol's faults by traced buffer (sim_page_seg). */
static void print_page_segments(sim_backend *b, const sim_machine *m)
{
    const sim_page_seg *sg = sim_page_segments(sim_backend_cache(b));
    int any = 0;
    for (int g = 0; sg && g < SIM_SEGS; g++)
        any |= sg[g].faults || sg[g].invals;
    if (!any)       /* no fault, none invalidated: one node */
        return;
    printf("  page faults by buffer (refetched: the node had held the page, a write notice invalidated it):\n");
    printf("    %-12s %10s %10s %14s %12s\n", "buffer", "faults", "refetched", "data wait (s)", "invalidated");
    for (int g = 0; g < SIM_SEGS; g++) {
        if (!sg[g].faults && !sg[g].invals)
            continue;
        char name[64];
        sim_backend_segment_name(b, g, name, sizeof name);
        printf("    %-12s %10llu %10llu %14.6f %12llu\n", name[0] ? name : "?", (unsigned long long)sg[g].faults,
               (unsigned long long)sg[g].refetches, sim_cycles_to_s(m, sg[g].data_cycles),
               (unsigned long long)sg[g].invals);
    }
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
    const int P = so.procs, N = o.frames, page = m.coherence == SIM_COHERENCE_PAGE;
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
    char build[1024];
    sw_build_info_line(sw_build_info_get(), build, sizeof build);
    printf("build: %s\n", build);
    const sim_level *lv = &m.level[m.nlevels - 1];
    printf("machine: %s; classified cache L%d: %llu B, %u B lines, %u-way%s; %.0f MHz; busy cycles: %g/sample "
           "%g/run %g/skipped pixel %g/warped pixel\n",
           m.description, m.nlevels, (unsigned long long)lv->size, lv->line, lv->assoc,
           page ? ", coherent inside nodes; pages kept coherent between nodes by HLRC" : "", m.clock_mhz, m.busy.voxel,
           m.busy.run, m.busy.pixel_skipped, m.busy.pixel_warped);
    sw_run_backend be = { .machine = &m, .quantum = so.quantum, .sweep = so.sweep, .nsweep = so.nsweep,
                          .sweep_assoc = so.sweep_assoc };
    sw_run_out ro;
    int status = 0;
    if (sw_run_config(&r, &o, &vc, &be, &ro, &err) != 0) {
        status = sw_cmd_fail("sim", &err);
        goto done;
    }
    sim_backend *b = ro.b;
    const sim_stats *st = ro.st;
    const sim_frames fr = ro.fr;
    const sim_phase_cycles pc = ro.pc;
    const sw_run_result *res = &ro.res;
    printf("\nmemory references (4-byte words) and misses at the classified level, all processors, %d frame%s:\n", N,
           N > 1 ? "s" : "");
    printf("  %-10s %12s %10s %7s %9s %9s %9s %9s %9s %8s | %9s %9s %9s\n", "phase", "refs", "misses", "rate",
           "cold", "capacity", "conflict", "true-sh", "false-sh", "upgrades", "local", page ? "remote" : "2-hop",
           "3-hop");
    sim_counts tot;
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        sim_counts c;
        sim_stats_sum(st, ph, &c);
        if (c.refs)
            print_counts(sim_phase_name((sim_phase)ph), &c);
    }
    sim_stats_sum(st, -1, &tot);
    print_counts("total", &tot);
    if (fr.first > 0 && fr.first < N) {
        sim_counts f1, f2;
        memset(&f1, 0, sizeof f1);
        memset(&f2, 0, sizeof f2);
        for (int n = 0; n < N; n++) {
            sim_counts *d = n < fr.first ? &f1 : &f2;
            d->refs += fr.tot[n].refs;
            d->misses += fr.tot[n].misses;
            for (int k = 0; k < SIM_NKINDS; k++)
                d->kind[k] += fr.tot[n].kind[k];
        }
        printf("  first %d frame%s: %.3f%% (cold %.3f%%); steady %d frame%s: %.3f%% (cold %.3f%%)\n", fr.first,
               fr.first > 1 ? "s" : "", pct(f1.misses, f1.refs), pct(f1.kind[SIM_COLD], f1.refs), N - fr.first,
               N - fr.first > 1 ? "s" : "", pct(f2.misses, f2.refs), pct(f2.kind[SIM_COLD], f2.refs));
    }
    uint64_t tb = 0, ts = 0, tw = 0, idle = pc.idle;
    printf("\nsimulated time, processor-seconds summed over %d processors (%.0f MHz):\n", P, m.clock_mhz);
    if (page) {
        printf("  %-10s %11s %11s %11s %11s %11s %11s %11s\n", "phase", "busy", "data wait", "diffs", "memory",
               "barrier", "lock", "flag");
    } else {
        printf("  %-10s %12s %12s %12s\n", "phase", "busy", "mem stall", "sync");
    }
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        if (!pc.busy[ph] && !pc.stall[ph] && !pc.sync[ph])
            continue;
        if (page) {
            sim_counts c;
            sim_stats_sum(st, ph, &c);
            uint64_t mem = pc.stall[ph] > c.data_cycles + c.diff_cycles ? pc.stall[ph] - c.data_cycles - c.diff_cycles : 0;
            printf("  %-10s %11.6f %11.6f %11.6f %11.6f %11.6f %11.6f %11.6f\n", sim_phase_name((sim_phase)ph),
                   sim_cycles_to_s(&m, pc.busy[ph]), sim_cycles_to_s(&m, c.data_cycles),
                   sim_cycles_to_s(&m, c.diff_cycles), sim_cycles_to_s(&m, mem),
                   sim_cycles_to_s(&m, pc.wait[ph][SIM_WAIT_BARRIER]), sim_cycles_to_s(&m, pc.wait[ph][SIM_WAIT_LOCK]),
                   sim_cycles_to_s(&m, pc.wait[ph][SIM_WAIT_FLAG]));
        } else {
            printf("  %-10s %12.6f %12.6f %12.6f\n", sim_phase_name((sim_phase)ph), sim_cycles_to_s(&m, pc.busy[ph]),
                   sim_cycles_to_s(&m, pc.stall[ph]), sim_cycles_to_s(&m, pc.sync[ph]));
        }
        tb += pc.busy[ph];
        ts += pc.stall[ph];
        tw += pc.sync[ph];
    }
    uint64_t all = tb + ts + tw + idle;
    if (page) {
        uint64_t wb = 0, wl = 0, wf = 0;
        for (int ph = 0; ph < SIM_NPHASES; ph++) {
            wb += pc.wait[ph][SIM_WAIT_BARRIER];
            wl += pc.wait[ph][SIM_WAIT_LOCK];
            wf += pc.wait[ph][SIM_WAIT_FLAG];
        }
        uint64_t mem = ts > tot.data_cycles + tot.diff_cycles ? ts - tot.data_cycles - tot.diff_cycles : 0;
        printf("  %-10s %11.6f %11.6f %11.6f %11.6f %11.6f %11.6f %11.6f   + idle %.6f\n", "total",
               sim_cycles_to_s(&m, tb), sim_cycles_to_s(&m, tot.data_cycles), sim_cycles_to_s(&m, tot.diff_cycles),
               sim_cycles_to_s(&m, mem), sim_cycles_to_s(&m, wb), sim_cycles_to_s(&m, wl), sim_cycles_to_s(&m, wf),
               sim_cycles_to_s(&m, idle));
        printf("  breakdown (simulated): busy %.1f%%, data wait %.1f%%, diffs %.1f%%, memory %.1f%%, barrier %.1f%%, "
               "lock %.1f%%, flag %.1f%%, idle %.1f%%\n",
               pct(tb, all), pct(tot.data_cycles, all), pct(tot.diff_cycles, all), pct(mem, all), pct(wb, all),
               pct(wl, all), pct(wf, all), pct(idle, all));
        printf("  protocol: %llu page faults, %llu twins, %llu diffs (%.1f KB), %llu pages invalidated, %llu messages\n",
               (unsigned long long)tot.page_faults, (unsigned long long)tot.twins, (unsigned long long)tot.diffs,
               tot.diff_bytes / 1024.0, (unsigned long long)tot.page_invals, (unsigned long long)tot.messages);
        print_page_segments(b, &m);
    } else {
        printf("  %-10s %12.6f %12.6f %12.6f   + idle %.6f\n", "total", sim_cycles_to_s(&m, tb),
               sim_cycles_to_s(&m, ts), sim_cycles_to_s(&m, tw), sim_cycles_to_s(&m, idle));
        printf("  breakdown (simulated): busy %.1f%%, memory stall %.1f%%, sync %.1f%%, idle %.1f%%\n", pct(tb, all),
               pct(ts, all), pct(tw, all), pct(idle, all));
    }
    double frame_s = sim_cycles_to_s(&m, sim_backend_cycles(b)) / N;
    printf("simulated frame time: %.3f ms (mean of %d; median %.3f ms)\n", frame_s * 1e3, N, res->median_ms);
    printf("speedup basis: busy + stall summed over processors %.3f ms a frame (efficiency %.1f%% of %d x frame "
           "time); speedup = this variant's frame time at --procs 1 / the frame time above\n",
           sim_cycles_to_s(&m, tb + ts) / N * 1e3, pct(tb + ts, (uint64_t)P * (sim_backend_cycles(b))), P);
    sim_wset_stats ws;
    int nz = sim_working_sets_get(sim_backend_cache(b), &ws);
    if (nz) {
        int use_steady = fr.first < N;
        printf("\nworking sets (one pass, %d sizes, %u-way, %u B lines), misses over references:\n", nz, ws.assoc,
               ws.line);
        printf("  %10s %11s %9s %9s %9s\n", "size", "misses", "all", "first", "steady");
        double rate[SIM_WSET_MAX];
        for (int k = 0; k < nz; k++) {
            uint64_t m1 = 0, r1 = 0, m2 = 0, r2 = 0;
            for (int n = 0; n < N; n++) {
                if (n < fr.first) {
                    m1 += fr.ws[n][k];
                    r1 += fr.tot[n].refs;
                } else {
                    m2 += fr.ws[n][k];
                    r2 += fr.tot[n].refs;
                }
            }
            rate[k] = use_steady ? (r2 ? (double)m2 / (double)r2 : 0) : (r1 ? (double)m1 / (double)r1 : 0);
            char sz[32];
            if (ws.size[k] >= (1u << 20))
                snprintf(sz, sizeof sz, "%llu MB", (unsigned long long)(ws.size[k] >> 20));
            else
                snprintf(sz, sizeof sz, "%llu KB", (unsigned long long)(ws.size[k] >> 10));
            printf("  %10s %11llu %8.3f%% %8.3f%% %8.3f%%\n", sz, (unsigned long long)(m1 + m2), pct(m1 + m2, r1 + r2),
                   pct(m1, r1), pct(m2, r2));
        }
        double fall;
        uint64_t knee = sim_working_set_knee(ws.size, rate, nz, &fall);
        if (knee)
            printf("  working set: %llu KB (%s curve, %.3f points below the chord). Rule: %s.\n",
                   (unsigned long long)(knee >> 10), use_steady ? "steady" : "first", 100 * fall, sim_working_set_rule);
        else
            printf("  working set: unavailable (no swept size lies below the chord)\n");
    }
    printf("host: %.2f s wall, %.2f s CPU for %llu references (%.1f M refs per CPU second), simulator state %.1f MiB; "
           "image checksum %016llx\n",
           fr.host_s, fr.host_cpu_s, (unsigned long long)tot.refs,
           fr.host_cpu_s > 0 ? tot.refs / fr.host_cpu_s / 1e6 : 0.0,
           sim_memory_bytes(sim_backend_cache(b)) / 1048576.0, (unsigned long long)res->image_checksum);
    if (o.json[0]) {
        json_t *rec = sw_run_config_record(&ro, &o, &vi, NULL, &err);
        if (!rec) {
            status = sw_cmd_fail("sim", &err);
            goto done;
        }
        if (sw_record_write(o.json, rec, 0, &err) != 0)
            status = sw_cmd_fail("sim", &err);
        else
            printf("record: %s\n", o.json);
        json_decref(rec);
    }
done:
    sw_run_out_free(&ro);
    sw_renderer_free(&r);
    return status;
}
