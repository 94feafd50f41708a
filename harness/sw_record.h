/*
 * sw_record — the result record of one measured configuration, as JSON
 * (jansson): the full configuration, frame-time statistics, per-thread time
 * and waits, and host metadata, so reports can be rebuilt from the file
 * alone. Schema "shearbench.result/1"; one record per line in JSON Lines.
 *
 * Trust fields: "host" carries the build (host.build: commit, dirty state,
 * compiler, flags, id; sw_build_info.h); "host_load" the busy-host guard's
 * samples around the timed frames and "contended" its verdict
 * (sw_hostload.h); matrix cells add "host_speed" (the reference loop before
 * and after the cell, sw_matrix.h).
 */
#ifndef SW_RECORD_H
#define SW_RECORD_H

#include <jansson.h>

#include "sw_render.h"
#include "sw_run.h"
#include "sw_volume.h"

#define SW_RECORD_SCHEMA "shearbench.result/1"

/* Builds the record; host may be NULL (then collected here). */
json_t *sw_record_build(const sw_opts *o, const sw_volume_info *vi, const sw_run_result *res,
                        json_t *host);

/* Writes one compact JSON line (appending when `append`), atomically for a
 * new file; -1 with err. */
int sw_record_write(const char *path, json_t *rec, int append, sw_error *err);

#endif
