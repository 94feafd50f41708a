/*
 * sim_wset — working-set curves in one pass: the misses of every cache size
 * of a sweep (powers of two, one associativity and line size) for one
 * simulated execution. Internal to the simulator: sim_cache.c feeds it the
 * coherent level's reference stream and its coherence invalidations
 * (sim_enable_working_sets in sim_cache.h is the public switch).
 *
 * DESIGN. For each coherence entity (processor) and each size, the tags of
 * an A-way set-associative LRU cache with bit-selection indexing (size /
 * line / A sets), ways MRU-first; a tag is the line's 32-bit slot in the
 * simulator's line table (unique per line). Caches of one associativity
 * whose set counts are powers of two obey inclusion (Mattson et al. 1970;
 * Hill & Smith 1989, set refinement): a line's set in the larger cache
 * holds a subset of the lines of its set in the smaller one, so
 *  - a line that is the most recently used of its set at one size is the
 *    most recently used of its set at every larger size: a reference walks
 *    the sizes from the smallest and stops at the first where the line is
 *    already MRU (nothing changes beyond), which is where most references of
 *    a streaming program stop; elsewhere it hits (moved to MRU) or misses
 *    (inserted, the LRU way dropped) exactly as a separate simulation;
 *  - invalidations remove the line at every size (a separate simulation of
 *    any size would remove it if present and do nothing otherwise), and
 *    inclusion survives removal, so the counts equal those of one separate
 *    simulation per size, in the same interleaving of references.
 * The interleaving is that of the primary cache (sim_cache.h, view 0): only
 * its latencies drive the simulated clocks. Which processors to invalidate
 * is kept per line by the caller (a superset: every processor that touched
 * the line since its last invalidation).
 *
 * Cost: per reference, one set probe per size up to the first where the
 * line is MRU; memory 4 bytes per line of every size, per processor.
 */
#ifndef SIM_WSET_H
#define SIM_WSET_H

#include <stdint.h>

#include "sim_cache.h"
#include "sw_util.h"

typedef struct sim_wset sim_wset;

/* sizes: ascending powers of two, each at least line * assoc. */
sim_wset *sim_wset_create(int nent, uint32_t line, uint32_t assoc, const uint64_t *sizes, int nsizes, sw_error *err);
void sim_wset_destroy(sim_wset *w);

/* A reference of entity e (charged to proc/phase) to `line` (its table slot). */
void sim_wset_touch(sim_wset *w, int e, int proc, int phase, uint64_t line, uint32_t slot);
/* Entity e loses the line at every size (coherence invalidation). */
void sim_wset_drop(sim_wset *w, int e, uint64_t line, uint32_t slot);

void sim_wset_stats_get(const sim_wset *w, sim_wset_stats *out);
uint64_t sim_wset_memory_bytes(const sim_wset *w);

#endif
