/*
 * sw_run — running a variant on the native thread team: engine creation
 * from options, and the measured animation loop behind `shearbench run`
 * and the matrix runner.
 */
#ifndef SW_RUN_H
#define SW_RUN_H

#include "sw_opts.h"
#include "sw_result.h"
#include "sw_team.h"
#include "sw_variants.h"

/* Fills a variant configuration from command options; checks them. */
int sw_variant_config_from_opts(sw_variant_config *vc, const sw_opts *o, sw_error *err);

/* An engine on its own native team (created and owned). */
sw_engine *sw_engine_create(sw_renderer *r, const sw_variant_config *vc, sw_error *err);
void       sw_engine_destroy(sw_engine *e);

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

#endif
