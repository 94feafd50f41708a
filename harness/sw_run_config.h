/*
 * sw_run_config — the one run path: a configuration (options, variant,
 * renderer) run on either backend, the native thread team or a simulated
 * machine, and the one record schema built from what it left. `run`,
 * `sim`, the matrix's cells (native and simulated) and the simulated
 * chunk tuner all run through sw_run_config; `run`, `sim` and the matrix
 * build their records with sw_run_config_record.
 *
 * Native (backend->machine NULL): an engine on its own team, o->warmup
 * untimed frames and o->reps timed passes (sw_run_measure, sw_run.h).
 * Simulated: an engine on a simulated machine of o->threads processors,
 * o->frames frames (sim_render_frames, sim_result.h), the per-phase cycles
 * folded into the result (sim_result_finish) and the cache statistics
 * checked (sim_stats_check). Either way the result carries the final
 * image's checksum.
 *
 * What stays with the callers: loading the dataset and building the
 * renderer (shared by a matrix's cells), resolving chunk = auto (the host's
 * tuning store natively, inside sw_engine_create; the machine's store,
 * sw_tune_sim_resolve, for simulated runs: callers decide when auto
 * applies), printing, and the fields a caller adds to the record (the
 * matrix's cell id, images, stream, overrides).
 */
#ifndef SW_RUN_CONFIG_H
#define SW_RUN_CONFIG_H

#include <jansson.h>
#include <stdint.h>

#include "sim_result.h"
#include "sw_opts.h"
#include "sw_render.h"
#include "sw_result.h"
#include "sw_variants.h"
#include "sw_volume.h"

/* Which backend runs the configuration. */
typedef struct sw_run_backend {
    const sim_machine *machine;      /* NULL: the native thread team */
    uint64_t quantum;                /* simulated: scheduler quantum in cycles (0: the default) */
    const uint64_t *sweep;           /* simulated: working-set sweep sizes, ascending (NULL: none) */
    int nsweep;
    uint32_t sweep_assoc;            /* the sweep's associativity (0: the machine's) */
    const char *sweep_what;          /* names the sweep in its errors ("matrix 'M': sweep_cache"), or NULL */
    /* native: called after each frame (may be NULL) */
    void (*progress)(void *ctx, int done, int total);
    void *progress_ctx;
} sw_run_backend;

/* What a run left. res is the result either way; the simulated fields are
 * set only when the backend was a machine. */
typedef struct sw_run_out {
    sw_run_result res;
    const sim_machine *machine;      /* NULL after a native run */
    sim_backend *b;                  /* the machine after the run: caches, working sets, cycles */
    sim_frames fr;                   /* per-frame counts */
    sim_phase_cycles pc;             /* cycles per phase, summed over processors */
    sim_stats *st;                   /* the primary cache's statistics (checked) */
} sw_run_out;

/* Runs the configuration: 0, or -1 with err (out is then still safe to
 * free). The renderer's final image is the last frame's. */
int sw_run_config(sw_renderer *r, const sw_opts *o, const sw_variant_config *vc, const sw_run_backend *be,
                  sw_run_out *out, sw_error *err);

/* The record (shearbench.result/1, sw_record.h) of a run: the native
 * fields, and after a simulated run "kind": "simulated" and the "sim"
 * object (sim_result.h). host: the host object to carry (NULL: collected
 * here). NULL with err when out of memory. */
json_t *sw_run_config_record(const sw_run_out *out, const sw_opts *o, const sw_volume_info *vi, json_t *host,
                             sw_error *err);

void sw_run_out_free(sw_run_out *out);

#endif
