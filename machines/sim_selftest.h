/*
 * sim_selftest — the hand-built classification cases of
 * ../shared/MISS-CLASSIFICATION.md, as data the tests (and a later developer
 * command) run one by one. Each case drives a tiny synthetic machine through
 * sim_access and compares the counts with what the notes say.
 */
#ifndef SIM_SELFTEST_H
#define SIM_SELFTEST_H

#include "sim_machine.h"
#include "sw_util.h"

int sim_selftest_count(void);
const char *sim_selftest_name(int i);
const char *sim_selftest_expect(int i);     /* the expected outcome, in words */
/* Runs case i: 0 when the counts match, else -1 and err says what differed. */
int sim_selftest_run(int i, sw_error *err);
/* Runs every case; 0 or the first failure. */
int sim_selftest_all(sw_error *err);

/* A synthetic one-level machine for tests and benchmarks, built through the
 * machine parser: cache of `size` bytes, `line`-byte lines, `assoc` ways,
 * procs_per_node processors a node, 4 KB pages round-robin, latencies
 * hit 1, local 70, 2-hop 210, 3-hop 280, no contention. */
int sim_machine_synthetic(sim_machine *m, uint64_t size, uint32_t line, uint32_t assoc,
                          int procs_per_node, sw_error *err);

#endif
