/*
 * sim_result — a simulated run folded into the same result shape as a
 * native one (sw_run_result), so `shearbench sim` and simulated matrix cells
 * build their records with one piece of code and `report` reads both alike.
 */
#ifndef SIM_RESULT_H
#define SIM_RESULT_H

#include "sim_backend.h"
#include <jansson.h>

#include "sw_run.h"

/* Simulated cycles per phase summed over processors. */
typedef struct sim_phase_cycles {
    uint64_t busy[SIM_NPHASES], stall[SIM_NPHASES], sync[SIM_NPHASES], idle;
} sim_phase_cycles;

/* Adds frame n just rendered on backend b: its simulated time (the
 * makespan) and the engine's per-thread work. */
void sim_result_add_frame(sw_run_result *res, int n, const sim_machine *m, const sim_backend *b,
                          const sw_engine *e);
/* After the last of `frames` frames: per-thread phase and wait seconds
 * (simulated), frame-time statistics, and the cycles per phase in *pc. */
void sim_result_finish(sw_run_result *res, int frames, const sim_machine *m, const sim_backend *b,
                       sim_phase_cycles *pc);

/* The record's `sim` object: machine and cache geometry, misses by class
 * per phase (with simulated busy/stall/sync seconds) and in total, the
 * time split, frame time, host time, and the working-set sweep (views 1..
 * of the backend's cache). nviews: 1 + sweep sizes. */
json_t *sim_result_json(const sim_machine *m, sim_backend *b, int procs, int frames, int nviews,
                        const sim_phase_cycles *pc, double host_s);
/* One sim_counts as JSON (refs, misses, classes, locality, stall cycles). */
json_t *sim_counts_json(const sim_counts *c);

#endif
