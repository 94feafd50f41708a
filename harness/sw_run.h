/*
 * sw_run — running a variant on the native thread team: engine creation
 * from options, and the measured animation loop behind `shearbench run`
 * and the matrix runner.
 */
#ifndef SW_RUN_H
#define SW_RUN_H

#include "sw_breakdown.h"
#include "sw_calib.h"
#include "sw_hostload.h"
#include "sw_opts.h"
#include "sw_team.h"
#include "sw_variants.h"

/* Fills a variant configuration from command options; checks them. */
int sw_variant_config_from_opts(sw_variant_config *vc, const sw_opts *o, sw_error *err);

/* An engine on its own native team (created and owned). */
sw_engine *sw_engine_create(sw_renderer *r, const sw_variant_config *vc, sw_error *err);
void       sw_engine_destroy(sw_engine *e);

/* Per-thread totals over the timed frames of a run. */
typedef struct sw_run_thread {
    double phase_s[SW_PH_COUNT];
    double wait_s[SW_PH_COUNT][SW_W_COUNT];
    double idle_s;
    uint64_t rows, steals, steal_rows, tiles, work_units;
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

/* Renders `o->warmup` untimed frames, then o->reps passes over o->frames
 * frames, timing each. progress (may be NULL) is called after each frame.
 * Counters from o->counters are read in every worker around its phases and
 * waits; the busy-host guard samples the host right before the first and
 * right after the last timed frame (res->hostload); at the end the time
 * breakdown is computed with the host's calibration (loaded, or measured
 * and saved on first need on a quiet host; a failure there leaves
 * calib_error and the busy figures unavailable). */
int  sw_run_measure(sw_engine *e, const sw_opts *o, sw_run_result *res,
                    void (*progress)(void *ctx, int done, int total), void *ctx, sw_error *err);
void sw_run_result_free(sw_run_result *res);

/* Median of n values (sorted copy). */
double sw_median(const double *v, int n);
double sw_quantile(const double *v, int n, double q);

#endif
