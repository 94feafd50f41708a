/*
 * sw_breakdown — the paper's split of time into busy, memory stall and
 * synchronization (Jiang & Singh 1997, section 3.4.1, Figures 5 and 14),
 * per thread x phase summed over the timed frames, with the provenance of
 * every figure, and the counters that feed it.
 *
 * DESIGN
 *   Sync is always from the team's wait timers (measured). Busy and memory
 *   come from the best source the run has, per phase cell:
 *     1. stall events (role stall_mem) and cycles counted in the work
 *        intervals: memory = work time x stall / cycles (measured, or
 *        scaled when multiplexed), busy = work time - memory (derived);
 *     2. instructions and cycles but no stall event: busy = instructions x
 *        CPI_ideal cycles at the measured cycle time (work time / cycles),
 *        memory = total - busy - sync (derived);
 *     3. no PMU (VMs): busy = work units x calibrated ns per unit
 *        (modelled; composite: sw_row_cost units, warp: warped pixels),
 *        memory = total - busy - sync (modelled);
 *     4. a phase without a work model (profile, partition): its non-sync
 *        time is busy (derived) and its memory is unavailable.
 *   A negative residual in 2 or 3 is clamped to 0 and flagged with the
 *   residual, busy is left as computed, so the flag shows by how much the
 *   model overshoots.
 *   "Work intervals" are a thread's time in a phase outside its waits: the
 *   team reads the counter group at phase boundaries and on both sides of
 *   every wait that actually waits, so spin cycles never count as work.
 *
 *   Sums over phases or threads keep the weakest provenance of their parts
 *   (measured < scaled < derived < modelled). Unavailable parts are left
 *   out of a sum when another part is there (case 4 above: that time is in
 *   busy already), and the sum is unavailable only when all parts are.
 *   Nothing missing is ever written as 0: the JSON has null and the label.
 */
#ifndef SW_BREAKDOWN_H
#define SW_BREAKDOWN_H

#include <jansson.h>

#include "sw_counters.h"
#include "sw_sync.h"

struct sw_team;
struct sw_calib;

/* ---- counters in the team (implemented in harness/sw_team.c) ------------ */

/* One thread's counter deltas over a run (a frame, or summed over frames):
 * work intervals per phase and wait intervals per phase x kind. Idle time
 * after a thread's last phase is timed but not counted (the worker is back
 * in the team's frame loop by then). */
typedef struct sw_bd_counts {
    sw_counter_sample work[SW_PH_COUNT];
    sw_counter_sample wait[SW_PH_COUNT][SW_W_COUNT];
} sw_bd_counts;

/* Gives every worker its own counter group, opened in the worker's own
 * thread (one empty frame is run for that), enabled and read around its
 * phases and waits from then on. ctx NULL, or the none backend, leaves
 * counting off: then the team's hot paths pay one branch. ctx must outlive
 * the attachment. -1 with err when a group cannot be opened at all. */
int  sw_team_counters_attach(struct sw_team *t, const sw_counters *ctx, sw_error *err);
/* Closes the groups (between frames). */
void sw_team_counters_detach(struct sw_team *t);
/* Counts of tid in the last frame; NULL when counting is off. */
const sw_bd_counts *sw_team_counts(const struct sw_team *t, int tid);
/* Final pixels tid warped in the last frame, as the warp kernels count
 * them (pixels computed from the intermediate image; the team implements
 * sw_sync's work op for this). */
uint64_t sw_team_warped(const struct sw_team *t, int tid);
/* The team behind a sync, or NULL when it is another backend. */
struct sw_team *sw_team_of_sync(sw_sync s);

/* acc += d, per phase and kind. */
void sw_bd_counts_add(sw_bd_counts *acc, const sw_bd_counts *d);

/* ---- the math over plain numbers ----------------------------------------- */

/* One thread x phase, summed over the timed frames. */
typedef struct sw_bd_input {
    double total_s;              /* wall time in the phase, waits included */
    double wait_s[SW_W_COUNT];   /* barrier, lock, flag (idle is per thread) */
    double work_units;           /* composite: sw_row_cost units; warp: pixels;
                                    NAN: the phase has no work model */
    double ns_per_unit;          /* calibrated cost of one unit; NAN: none */
    sw_value cycles, instructions, stall_mem;   /* work intervals only */
    sw_value cpi_ideal;
} sw_bd_input;

typedef enum sw_bd_method {
    SW_BD_STALLS = 0,            /* case 1 */
    SW_BD_CPI,                   /* case 2 */
    SW_BD_MODEL,                 /* case 3 */
    SW_BD_NOMODEL,               /* case 4 */
} sw_bd_method;

extern const char *const sw_bd_method_names[4];   /* "stall-events", "cpi-ideal", "work-model", "no-model" */

typedef struct sw_bd_cell {
    double   total_s;
    sw_value busy, memory;
    sw_value sync[SW_W_COUNT];   /* idle only in per-thread and cumulative sums */
    int      clamped;            /* memory residual was negative, set to 0 */
    double   residual_s;         /* the residual before clamping (NAN when not clamped) */
    sw_bd_method method;
} sw_bd_cell;

/* The cell for one thread x phase (cases 1-4 above). Pure. */
void sw_breakdown_cell(const sw_bd_input *in, sw_bd_cell *out);

/* a + b with the rules of the DESIGN note (weakest provenance; unavailable
 * parts dropped unless both are). */
sw_value sw_bd_value_add(sw_value a, sw_value b);
/* Adds cell c into acc (acc zeroed with sw_bd_cell_zero first). */
void sw_bd_cell_zero(sw_bd_cell *acc);
void sw_bd_cell_add(sw_bd_cell *acc, const sw_bd_cell *c);

/* ---- a run's breakdown ---------------------------------------------------- */

typedef struct sw_bd_thread {
    sw_bd_cell phase[SW_PH_COUNT];
    sw_bd_cell sum;              /* phases plus idle (sync[SW_W_IDLE]) */
} sw_bd_thread;

typedef struct sw_breakdown {
    int threads;
    sw_bd_thread *thread;
    sw_bd_cell cumulative;       /* over threads: the paper's Figure 5 */
    double busy_imbalance;       /* max / mean of per-thread busy; NAN when unavailable */
    double work_imbalance;       /* max / mean of per-thread total - sync */
    char method[64];             /* the method of the composite cells */
} sw_breakdown;

/* Per-thread inputs of a run, phase by phase. */
typedef struct sw_bd_thread_input {
    sw_bd_input phase[SW_PH_COUNT];
    double idle_s;
} sw_bd_thread_input;

int  sw_breakdown_compute(sw_breakdown *bd, const sw_bd_thread_input *in, int threads, sw_error *err);
void sw_breakdown_free(sw_breakdown *bd);

/* The inputs for one phase from counter deltas: cycles, instructions and
 * stall_mem of the work interval (unavailable with the reason when the set
 * or the machine lacks them). ctx may be NULL (all unavailable:disabled). */
void sw_bd_input_counters(sw_bd_input *in, const sw_counters *ctx, const sw_counter_sample *work);

/* {"s": x, "prov": "modelled"} or {"s": null, "prov": "unavailable:no-pmu"}. */
json_t *sw_bd_value_json(const sw_value *v);
/* The record's `breakdown` object; calib may be NULL. */
json_t *sw_breakdown_json(const sw_breakdown *bd, const struct sw_calib *calib, const char *calib_error);
/* The record's `counters` object: the set, how it was chosen, each event's
 * verdict, and per thread x phase the values of the work intervals and of
 * the waits (summed over kinds). counts: `threads` pointers, or NULL when
 * the threads did not count (every value then reads unavailable with the
 * setup's reason for its event). */
json_t *sw_counters_json(const sw_counters *ctx, const sw_bd_counts *const *counts, int threads);

/* Adds `breakdown` and `counters` to a result record (sw_record.c), from
 * what sw_run_measure left in res. Existing fields are not touched. */
struct sw_run_result;
void sw_breakdown_record_add(json_t *rec, const struct sw_run_result *res);

#endif
