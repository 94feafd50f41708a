/*
 * sim_bench — synthetic streaming + sharing traffic through sim_access.
 */
#include "sim_bench.h"

#include "sim_cache.h"

#include <time.h>

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

#define VOLUME_BASE ((uintptr_t)0x10000000)
#define IMAGE_BASE  ((uintptr_t)0x80000000)

int sim_bench_refs(const sim_machine *m, int nprocs, int nviews, uint64_t nrefs, sim_bench_result *out,
                   sw_error *err)
{
    sim_view_spec views[SIM_MAX_VIEWS];
    const sim_level *top = &m->level[m->nlevels - 1];
    if (nviews < 1 || nviews > SIM_MAX_VIEWS)
        return sw_error_usage(err, "%d views: 1 to %d", nviews, SIM_MAX_VIEWS);
    for (int v = 0; v < nviews; v++) {
        views[v].size = m->coherence == SIM_COHERENCE_PAGE ? 0 : top->size >> v;
        views[v].assoc = 0;
    }
    sim_ctx *s = sim_create(m, nprocs, nviews > 1 ? views : NULL, nviews, err);
    if (!s)
        return -1;
    /* Per processor: a 32 MB slab of volume, a 256 KB band of image. */
    const uint64_t slab = 32ull << 20, band = 256ull << 10;
    uint64_t vpos[SIM_MAX_PROCS] = { 0 }, ipos[SIM_MAX_PROCS] = { 0 };
    uint64_t done = 0;
    uint64_t t0 = sw_now_ns();
    double c0 = cpu_now();
    while (done < nrefs) {
        for (int p = 0; p < nprocs && done < nrefs; p++) {
            sim_set_phase(s, p, SIM_PHASE_COMPOSITE);
            for (int k = 0; k < 64; k++) {
                if (k % 8 == 7) {
                    uintptr_t px = IMAGE_BASE + (uintptr_t)(p * band + ipos[p]);
                    sim_access(s, p, px, 16, 1);
                    ipos[p] = (ipos[p] + 16) % band;
                    if (ipos[p] % 256 == 0) {
                        int q = (p + 1) % nprocs;
                        sim_access(s, p, IMAGE_BASE + (uintptr_t)(q * band + ipos[p]), 16, 0);
                        done++;
                    }
                } else {
                    sim_access(s, p, VOLUME_BASE + (uintptr_t)(p * slab + vpos[p]), 4, 0);
                    vpos[p] = (vpos[p] + 4) % slab;
                }
                done++;
            }
        }
    }
    double secs = (double)(sw_now_ns() - t0) * 1e-9, cpu = cpu_now() - c0;
    int rc = 0;
    if (sim_error(s)) {
        rc = sw_error_set(err, "%s", sim_error(s));
    } else {
        sim_stats st;
        sim_counts c;
        sim_stats_get(s, 0, &st);
        sim_stats_sum(&st, -1, &c);
        out->refs = c.refs;
        out->seconds = secs;
        out->refs_per_s = secs > 0 ? (double)done / secs : 0;
        out->cpu_seconds = cpu;
        out->refs_per_cpu_s = cpu > 0 ? (double)done / cpu : 0;
        out->misses = c.misses;
        out->sharing_misses = c.kind[SIM_TRUE_SHARING] + c.kind[SIM_FALSE_SHARING];
        out->memory_bytes = sim_memory_bytes(s);
        rc = sim_stats_check(&st, err);
    }
    sim_destroy(s);
    return rc;
}
