/*
 * sw_schema — the names result records give kinds of waiting and kinds of
 * misses, in one place: the renderer's timers (kernels/sw_sync.h), the
 * simulator (machines/sim_sched.c, sim_cache.c), the record builders
 * (harness/sw_record.c, sw_breakdown.c, sim_result.c) and the report's
 * reader and writers (reports/) all index these arrays, so a kind is named
 * the same in a record's key, a table's column and a plot's legend.
 *
 * The order is the order of the enums that index them: sw_wait_kind
 * (kernels/sw_sync.h) and sim_wait_kind (machines/sim_sched.h) for waits,
 * sim_kind (machines/sim_cache.h) for misses; each of those files asserts
 * its count against the count here.
 */
#ifndef SW_SCHEMA_H
#define SW_SCHEMA_H

/* Waiting: at a barrier, for a lock (task queues, steals), for a flag (a
 * row another thread composites), idle (done, the frame not yet ended). */
enum { SW_SCHEMA_NWAITS = 4 };
extern const char *const sw_schema_waits[SW_SCHEMA_NWAITS];       /* "barrier", "lock", "flag", "idle" */

/* Misses of the simulated caches (MISS-CLASSIFICATION.md): record keys and
 * the titles tables and legends show. */
enum { SW_SCHEMA_NMISSES = 5 };
extern const char *const sw_schema_misses[SW_SCHEMA_NMISSES];     /* "cold", ..., "false_sharing" */
extern const char *const sw_schema_miss_titles[SW_SCHEMA_NMISSES]; /* "cold", ..., "false sharing" */

#endif
