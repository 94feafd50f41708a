/*
 * sw_team — the native backend of sw_sync: P pthreads created once and
 * reused for every frame (the caller is worker 0), with timed barrier,
 * spin locks, completion flags and per-thread phase timers.
 *
 * DESIGN. A frame starts when the caller bumps `generation` (workers spin
 * briefly, then sleep on a condition variable, so oversubscribed runs still
 * make progress); it ends when `remaining` reaches 0. Waits spin with a
 * pause, then yield the CPU (threads may outnumber cores). A wait is only
 * timed when it actually waits: an uncontended lock or an already-set flag
 * costs no clock reads and counts as work. Aborting sets a flag that every
 * wait loop checks, so one failing worker ends the frame for all.
 */
#ifndef SW_TEAM_H
#define SW_TEAM_H

#include <stddef.h>

#include "sw_sync.h"
#include "sw_util.h"

typedef struct sw_team sw_team;

typedef enum sw_placement { SW_PLACE_NONE = 0, SW_PLACE_COMPACT, SW_PLACE_SCATTER } sw_placement;

/* placement: "none", "compact" (PUs in order) or "scatter" (one thread per
 * core before SMT siblings, through hwloc). */
sw_team *sw_team_create(int nthreads, const char *placement, sw_error *err);
void     sw_team_destroy(sw_team *t);
sw_sync  sw_team_sync(sw_team *t);
int      sw_team_online_cpus(void);
/* 1 when the team has more threads than online CPUs. */
int      sw_team_oversubscribed(const sw_team *t);
/* Where each thread is pinned ("cpu 0", "unpinned"), for results. */
const char *sw_team_placement_desc(const sw_team *t);

/* Interleaves the pages of [p, p+n) across NUMA nodes when the host has
 * more than one and policy is "interleave"; returns 1 when it did, 0 when
 * not applicable (one node, or first-touch). */
int sw_mem_place(void *p, size_t n, const char *policy);
/* Number of NUMA nodes libnuma sees (1 when unavailable). */
int sw_numa_nodes(void);

#endif
