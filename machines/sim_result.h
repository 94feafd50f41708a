/*
 * sim_result — a simulated run folded into the same result shape as a
 * native one (sw_run_result), so `shearbench sim` and simulated matrix cells
 * build their records with one piece of code and `report` reads both alike.
 */
#ifndef SIM_RESULT_H
#define SIM_RESULT_H

#include "sim_backend.h"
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

#endif
