/*
 * sim_result — a simulated run folded into the same result shape as a
 * native one (sw_run_result, sw_result.h), so `shearbench sim` and
 * simulated matrix cells run frames and build their records with one piece
 * of code and `report` reads both alike. It lives in the harness: the
 * simulator (machines/) knows nothing of runs, options or records.
 *
 * Frames. sim_render_frames renders the animation and keeps, per frame, the
 * primary cache's counts and the working-set misses (deltas), so a record
 * can give the first frames (cold caches) apart from the steady state: the
 * first `first` frames (the run's --warmup, clamped to the frames) are
 * "first", the others "steady". Per frame also its simulated time split
 * (busy, memory stall, barrier, lock, flag, idle: processor-seconds), and
 * for the steady frames their mean frame time (`sim.steady_frame_ms`) and
 * time split (`sim.steady_time_s`): the state a long animation is in, as
 * native runs time their frames after warm-up ones.
 *
 * Working sets. With a sweep (sim_enable_working_sets), the record's
 * `sim.sweep` holds, per size, misses and miss rates over all frames, the
 * first frames and the steady ones, and `sim.working_set` the knee of the
 * steady curve (the first frames' curve when every frame is "first"),
 * found by sim_working_set_knee.
 */
#ifndef SIM_RESULT_H
#define SIM_RESULT_H

#include "sim_backend.h"
#include <jansson.h>

#include "sw_opts.h"
#include "sw_result.h"

/* Simulated cycles per phase summed over processors. */
typedef struct sim_phase_cycles {
    uint64_t busy[SIM_NPHASES], stall[SIM_NPHASES], sync[SIM_NPHASES], idle;
    uint64_t wait[SIM_NPHASES][SIM_NWAITS];
} sim_phase_cycles;

/* Per-frame counts of a simulated run. */
typedef struct sim_frames {
    int n, first;
    sim_counts *tot;                    /* primary cache, all processors and phases */
    uint64_t (*ws)[SIM_WSET_MAX];       /* working-set misses per size */
    uint64_t *cycles;                   /* makespan */
    uint64_t (*split)[SIM_NWAITS + 2];  /* busy, stall, then the waits (barrier, lock, flag,
                                         * idle), summed over processors and phases */
    double host_s, host_cpu_s;          /* the frames' host wall and CPU time */
} sim_frames;

/* Renders frames 0..N-1 of the animation (o->view, o->step) on engine e
 * run by backend b, filling res (frame times, work) and fr. 0 or -1 with
 * err (a failed frame, or the simulator out of memory). */
int sim_render_frames(sw_engine *e, sim_backend *b, const sw_opts *o, int N, sw_run_result *res, sim_frames *fr,
                      sw_error *err);
void sim_frames_free(sim_frames *fr);

/* After the last of `frames` frames: per-thread phase and wait seconds
 * (simulated), frame-time statistics, and the cycles per phase in *pc. */
void sim_result_finish(sw_run_result *res, int frames, const sim_machine *m, const sim_backend *b,
                       sim_phase_cycles *pc);

/* The knee of a miss-rate curve (sizes ascending): the size whose rate
 * lies farthest below the chord from the first to the last point, rate
 * against log2(size) (Kneedle); *fall gets that distance (miss-rate
 * points, 0..1). 0 when n < 3 or no point lies below the chord. Stated in
 * sim_working_set_rule. */
uint64_t sim_working_set_knee(const uint64_t *sizes, const double *rate, int n, double *fall);
extern const char sim_working_set_rule[];

/* The record's `sim` object: machine and cache geometry, misses by class
 * per phase (with simulated busy/stall/sync seconds) and in total, the
 * time split, page-protocol counts (page machines), frame time, host time,
 * per-frame counts, and the working-set sweep. */
json_t *sim_result_json(const sim_machine *m, sim_backend *b, int procs, int frames, const sim_phase_cycles *pc,
                        const sim_frames *fr);
/* One sim_counts as JSON (refs, misses, classes, locality, stall cycles,
 * and the page protocol's counts on page machines). */
json_t *sim_counts_json(const sim_counts *c, int page_machine);

#endif
