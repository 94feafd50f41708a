/*
 * sim_backend — the simulated backend of sw_sync (kernels/sw_sync.h): the
 * variants run unchanged on P virtual processors of a machine
 * (sim_machine.h), scheduled deterministically by simulated clock
 * (sim_sched.h), with their shared-data references through the cache engine
 * (sim_cache.h) from the traced kernels (sim_kernels.h).
 *
 *   run         one sim_sched_run of P virtual processors (a frame)
 *   barrier     one sim_barrier; lock i: sim_lock i
 *   flag        a sim_flag per row plus the value it holds (the frame
 *               number); flags are cleared at the start of each run
 *   phase       composite / warp / profile / partition = the sim phases
 *   work        not needed: busy time is charged in the traced kernels
 *   book        the engine's bookkeeping: references through the cache
 *               (task queues counted under phase sync), instructions as
 *               busy cycles, one a cycle
 *   times       simulated cycles as nanoseconds at the machine's clock
 *
 * Busy cycles per unit of the kernels' work counts, from the machine's
 * [busy] section: `voxel` per composited pixel sample (resample + over of
 * one pixel in one slice: the paper's per-voxel compositing work), `run`
 * per run length walked, `pixel_skipped` per pixel jumped over through skip
 * links, `pixel_warped` per final pixel the warp samples (zero fills are
 * stores only). Decoded voxels (table look ups feeding the samples) are
 * part of a sample's cost, not charged apart.
 *
 * Busy time advances as the kernels run, so arrivals at the memory system
 * and at locks come in their order and at their times: the compositing of
 * each row range the engine hands over runs twice, first counting its
 * references, then traced with the range's busy cycles (exact, from its
 * work counts) spread evenly over them (sim_kernels.h); the warp charges
 * each row segment's sampled pixels after the segment.
 */
#ifndef SIM_BACKEND_H
#define SIM_BACKEND_H

#include "sim_cache.h"
#include "sim_kernels.h"
#include "sim_sched.h"
#include "sw_sync.h"
#include "sw_variants.h"

typedef struct sim_backend sim_backend;

/* views: as sim_create (NULL: the machine's configuration); cfg may be NULL. */
sim_backend *sim_backend_create(const sim_machine *m, int nprocs, const sim_view_spec *views, int nviews,
                                const sim_sched_config *cfg, sw_error *err);
void         sim_backend_destroy(sim_backend *b);
sw_sync      sim_backend_sync(sim_backend *b);

/* Installs the traced kernels in the engine's renderer and the processors'
 * trace contexts in the engine's scratch. Call once after sw_engine_new. */
void sim_backend_attach(sim_backend *b, sw_engine *e, sw_renderer *r);

sim_ctx   *sim_backend_cache(sim_backend *b);
sim_sched *sim_backend_sched(sim_backend *b);
const sim_machine *sim_backend_machine(const sim_backend *b);
int        sim_backend_nprocs(const sim_backend *b);

/* Accumulated over every run since creation, per processor (cycles). */
void     sim_backend_totals(const sim_backend *b, int proc, sim_sched_times *out);
uint64_t sim_backend_cycles(const sim_backend *b);      /* makespans summed */
uint64_t sim_backend_last_cycles(const sim_backend *b); /* makespan of the last run */
int      sim_backend_runs(const sim_backend *b);
/* The scheduler's message when the last run failed (deadlock), or "". */
const char *sim_backend_error(const sim_backend *b);
double   sim_cycles_to_s(const sim_machine *m, uint64_t cycles);
/* What segment g of the page-fault counts (sim_page_seg, sim_cache.h) holds,
 * written to buf: the renderer's buffer of the address map (its name, with
 * [k] for the k-th buffer of that name, e.g. vox[2] for the third axis's
 * voxels when all three are encoded), "engine" (bookkeeping and sync
 * objects) for the last, "" for a segment no buffer lies in. */
const char *sim_backend_segment_name(const sim_backend *b, int g, char *buf, size_t n);

#endif
