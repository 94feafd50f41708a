/*
 * sw_result — the result of running a variant over an animation, whichever
 * backend ran it: the native thread team (sw_run_measure, sw_run.h) or a
 * simulated machine (sim_render_frames, sim_result.h). Records
 * (sw_record.h) and reports read this one shape.
 *
 * Times are wall milliseconds of the host on the native team, simulated
 * ones on a simulated machine. Ownership: frame_ms, thread and counters
 * belong to the result; sw_run_result_free releases them.
 */
#ifndef SW_RESULT_H
#define SW_RESULT_H

#include <stdint.h>

#include "sw_breakdown.h"
#include "sw_calib.h"
#include "sw_hostload.h"
#include "sw_variants.h"

/* Per-thread totals over the timed frames of a run. */
typedef struct sw_run_thread {
    double phase_s[SW_PH_COUNT];
    double wait_s[SW_PH_COUNT][SW_W_COUNT];
    double idle_s;
    uint64_t rows, steals, steal_rows, tiles, work_units, warp_steals;
    /* time breakdown (sw_breakdown.h): final pixels warped, and counter
     * deltas of work and wait intervals, summed over the timed frames */
    uint64_t warp_pixels;
    sw_bd_counts counts;
} sw_run_thread;

typedef struct sw_run_result {
    int frames, reps, threads;
    double *frame_ms;             /* frames * reps wall times */
    double median_ms, min_ms, max_ms, p25_ms, p75_ms, mean_ms;
    double setup_ms_median;
    double profile_ms_total;      /* profile + partition phases summed over threads, plus serial copy */
    double composite_s_total;     /* composite phase summed over threads */
    int profiled_frames, partitioned_frames;
    int chunk, steal_chunk;       /* values used (last frame) */
    sw_chunk_source chunk_source; /* where the variant's own chunk came from: given, model, tuned */
    sw_run_thread *thread;        /* threads entries */
    uint64_t image_checksum;      /* of the last frame */
    int oversubscribed;
    char placement[64];
    /* time breakdown and counters (sw_breakdown.h, sw_calib.h) */
    sw_counters *counters;        /* the --counters setup (owned) */
    int counted;                  /* per-thread groups were open */
    sw_breakdown breakdown;
    int have_breakdown;
    sw_calib calib;
    int have_calib;
    int calib_measured_now;       /* this run took the calibration */
    char calib_error[SW_ERROR_MAX];
    char calib_retaken[512];      /* why a stored calibration was not used, or "" */
    /* the busy-host guard around the timed frames (sw_hostload.h) */
    sw_hostload hostload;
} sw_run_result;
void sw_run_result_free(sw_run_result *res);

#endif
