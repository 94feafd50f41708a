/*
 * sim_bench — speed of the simulator engine (references per second), for
 * `make bench-sim`. Not a test: it times, it does not assert.
 */
#ifndef SIM_BENCH_H
#define SIM_BENCH_H

#include <stdint.h>

#include "sim_machine.h"
#include "sw_util.h"

typedef struct sim_bench_result {
    uint64_t refs;              /* references simulated */
    double seconds;             /* host wall time for them */
    double refs_per_s;          /* per wall second */
    double cpu_seconds;         /* host CPU time of the process for them */
    double refs_per_cpu_s;      /* per CPU second: robust on a loaded host */
    uint64_t misses;            /* at the coherent level, all categories */
    uint64_t sharing_misses;    /* true + false sharing */
    uint64_t memory_bytes;      /* simulator state at the end */
} sim_bench_result;

/* Drives synthetic renderer-like traffic through sim_access on machine m
 * with nprocs processors and nviews cache configurations (1 = the
 * machine's; more = sizes halving from it, as a working-set sweep):
 * each processor streams through its own slab of a read-only "volume"
 * (4-byte words), writes 16-byte "pixels" of its own band of a shared
 * "image", and every 16th pixel reads a neighbour's band (the
 * composite -> warp interface), so sharing misses are present. Processors
 * are interleaved in bursts of 64 references. Deterministic. */
int sim_bench_refs(const sim_machine *m, int nprocs, int nviews, uint64_t nrefs, sim_bench_result *out,
                   sw_error *err);

#endif
