#include "sw_probe_machine.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Load-to-use latency of an L1 hit on current cores, in cycles: the clock
 * cannot be read without a PMU, so it is inferred from the measured L1
 * latency under this assumption (stated in the file). */
#define L1_HIT_CYCLES 4.0

static const sw_probe_level *level_named(const sw_host_probe *p, const char *name)
{
    for (int i = 0; i < p->nlevels; i++)
        if (!strcmp(p->levels[i].name, name) && !p->levels[i].unavailable[0] && p->levels[i].ns > 0)
            return &p->levels[i];
    return NULL;
}

static unsigned pow2_floor(uint64_t x)
{
    unsigned r = 1;
    while ((uint64_t)r * 2 <= x && r < (1u << 30))
        r *= 2;
    return r;
}

int sw_probe_machine_text(const sw_host_probe *p, char *buf, size_t n, sw_error *err)
{
    const sw_probe_level *l1 = level_named(p, "L1d"), *dram = level_named(p, "DRAM");
    /* memory latency: the DRAM estimate, else the largest working set measured
     * (a quick probe may not reach past the last cache level) */
    double mem_ns = dram ? dram->ns : (p->npoints > 0 ? p->points[p->npoints - 1].ns : 0);
    if (!l1 || !(mem_ns > 0))
        return sw_error_set(err, "the probe has no L1d or memory latency estimate: cannot describe the host machine");
    const double ghz = L1_HIT_CYCLES / l1->ns;
    const int nodes = p->host.numa_nodes > 0 ? p->host.numa_nodes : 1;
    const int cpus = p->host.logical_cpus > 0 ? p->host.logical_cpus : 1;
    const int per_node = cpus / nodes > 0 ? cpus / nodes : 1;
    const uint32_t local = (uint32_t)lrint(mem_ns * ghz);
    size_t len = 0;
#define OUT(...) do { int w_ = snprintf(buf + len, len < n ? n - len : 0, __VA_ARGS__); \
                      if (w_ < 0 || len + (size_t)w_ >= n) return sw_error_set(err, "host machine text too long"); \
                      len += (size_t)w_; } while (0)
    OUT("# This host, written by `shearbench probe` from its measurements.\n"
        "# Cache geometry from hwloc; latencies are the probe's load-to-use\n"
        "# medians converted to cycles at a clock inferred from the L1 latency\n"
        "# (assumed %.0f cycles), since no PMU gives the frequency here. Memory\n"
        "# latency: the probe's DRAM estimate, else its largest working set.\n"
        "# Remote latencies are assumptions (1.6x and 2.2x the local miss) when\n"
        "# the host has several NUMA nodes; with one node every miss is local.\n",
        L1_HIT_CYCLES);
    OUT("[machine]\nname = host\ndescription = %s, %d CPUs, %d NUMA node%s (probed)\n",
        p->host.cpu_model, cpus, nodes, nodes > 1 ? "s" : "");
    OUT("clock_mhz = %.0f\nprocs_per_node = %d\nmax_procs = 64\ncoherence = line\n"
        "placement = first-touch\npage_size = 4K\n\n", ghz * 1000.0, per_node);
    int lv = 0;
    for (int i = 0; i < p->host.ncaches && lv < 3; i++) {
        const sw_host_cache *c = &p->host.caches[i];
        if (!strcmp(c->type, "instruction") || c->size == 0)
            continue;
        char name[16];
        sw_host_cache_name(c, name, sizeof name);
        const sw_probe_level *pl = level_named(p, name);
        unsigned line = c->line ? c->line : 64;
        /* the simulator wants power-of-two sizes and ways: round both down
         * (48 KiB 12-way becomes 32 KiB 8-way), said in the file */
        unsigned assoc = pow2_floor(c->assoc > 0 ? (unsigned)c->assoc : 8);
        uint64_t size = pow2_floor(c->size);
        if (size < (uint64_t)line * assoc)
            size = (uint64_t)line * assoc;
        double hit = pl ? pl->ns * ghz : L1_HIT_CYCLES * (lv + 1) * 2;
        OUT("[L%d]\n# hwloc: %s %llu bytes, %u-byte lines, %d-way\nsize = %llu\nline = %u\nassoc = %u\n"
            "write_policy = back\nhit = %u\n\n", lv + 1, name, (unsigned long long)c->size, c->line, c->assoc,
            (unsigned long long)size, line, assoc, (unsigned)lrint(hit < 1 ? 1 : hit));
        lv++;
    }
    if (lv == 0)
        return sw_error_set(err, "hwloc reported no data cache: cannot describe the host machine");
    OUT("[latency]\nlocal = %u\nremote_2hop = %u\nremote_3hop = %u\nupgrade = %u\n\n", local,
        (unsigned)lrint(local * 1.6), (unsigned)lrint(local * 2.2), (unsigned)lrint(local * 1.6));
    OUT("[busy]\n# cycles per unit of the renderer's work counters (the sim-dsm defaults)\n"
        "voxel = 40\npixel_warped = 35\nrun = 12\npixel_skipped = 4\n");
#undef OUT
    return (int)len;
}

int sw_probe_machine_save(const sw_host_probe *p, char *path_out, size_t n, sw_error *err)
{
    char text[8192], dir[1024];
    int len = sw_probe_machine_text(p, text, sizeof text, err);
    if (len < 0)
        return -1;
    if (sw_config_dir(dir, sizeof dir, err) != 0)
        return -1;
    if ((size_t)snprintf(path_out, n, "%s/machines", dir) >= n || sw_mkdir_p(path_out, err) != 0)
        return sw_error_set(err, "cannot create '%s/machines'", dir);
    if ((size_t)snprintf(path_out, n, "%s/machines/host.machine", dir) >= n)
        return sw_error_set(err, "config path too long");
    return sw_write_file_atomic(path_out, text, (size_t)len, err);
}
