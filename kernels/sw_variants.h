/*
 * sw_variants — the parallel shear-warp renderers of Jiang & Singh (1997),
 * driven through the sw_sync interface (any backend).
 *
 *  serial        one thread: composite the covered rows, warp everything.
 *  old           rows in chunks of `chunk` dealt round-robin; an idle thread
 *                steals chunks (from the back of another's queue); the whole
 *                intermediate height is composited; global barrier; the final
 *                image in `tile`² tiles dealt round-robin, no stealing.
 *  new           per-row cost profiled every k frames (k from profile_every
 *                degrees of rotation); cumulative profile by a parallel prefix
 *                sum; P contiguous ranges of equal cost by binary search over
 *                the rows the volume covers; stealing `steal_chunk` rows from
 *                the far end of another's range; the warp on the same
 *                partition, each final pixel with one owner (a boundary's two
 *                rows go to the thread with fewer lines), a thread done with
 *                its band taking WARP_STEAL keys at a time from the back of a
 *                near one's; no barrier between composite and warp: rows
 *                composited elsewhere are waited for on their completion
 *                flags.
 *  new-noprofile equal row counts, never profiled.
 *  new-nosteal   no stealing.   old-nosteal   no stealing.
 *  new-serialpart the partition computed serially (section 4.3 of the
 *                paper): thread t finds its end only after thread t-1 found
 *                its own, walking the profile from there; same bounds.
 *
 * The new variants' profile and partition hold for the intermediate image
 * they were made in (principal axis and compositing direction): a frame
 * whose view changed either takes equal rows and is profiled. A partition
 * covers the partitioned frame's covered rows, the profiled frame's stretched
 * onto them. A thief steals from the range with the most profiled cost left.
 * The engine's own bookkeeping (queues, profile, prefix sum, searches) is
 * reported to a backend that simulates it (sw_sync.h, book).
 */
#ifndef SW_VARIANTS_H
#define SW_VARIANTS_H

#include "sw_render.h"
#include "sw_sync.h"

typedef enum sw_variant_kind {
    SW_VAR_SERIAL = 0,
    SW_VAR_OLD,
    SW_VAR_NEW,
    SW_VAR_NEW_NOPROFILE,
    SW_VAR_NEW_NOSTEAL,
    SW_VAR_OLD_NOSTEAL,
    SW_VAR_NEW_SERIALPART,
    SW_VAR_COUNT
} sw_variant_kind;

extern const char *const sw_variant_names[SW_VAR_COUNT];
/* -1 with a usage error naming the value when unknown. */
int sw_variant_parse(const char *name, sw_variant_kind *out, sw_error *err);

typedef enum sw_chunk_source { SW_CHUNK_GIVEN = 0, SW_CHUNK_MODEL, SW_CHUNK_TUNED } sw_chunk_source;
extern const char *const sw_chunk_source_names[3];

typedef struct sw_variant_config {
    sw_variant_kind kind;
    int threads;
    int chunk;                 /* old: rows per chunk; 0 = model default */
    int steal_chunk;           /* new: rows per steal; 0 = model default */
    int tile;                  /* old: warp tile side */
    double profile_every;      /* new: degrees between profiles (0 = every frame) */
    double step;               /* degrees per frame (to turn profile_every into k) */
    sw_chunk_source chunk_source;
    char dump_profile[1024];   /* new: CSV of the last partition, or "" */
    int fail_thread, fail_frame; /* test hook: that worker fails that frame (-1: never) */
} sw_variant_config;

void sw_variant_config_default(sw_variant_config *c);

/* Model defaults (section 4.4 of the paper: from the rows, P and the cache
 * line): enough chunks per thread for stealing to balance (8), chunks at
 * least a cache line of intermediate pixels, at most 64 rows. */
int sw_model_chunk_old(int rows, int threads);
int sw_model_steal_chunk(int rows, int threads);

/* The new variant's partition of a cost profile into P contiguous ranges
 * of equal cost: bounds[0] = 0, bounds[P] = n, bounds[t] the row whose
 * cumulative cost is closest to total * t / P (ties to the earlier row);
 * all-zero profiles give equal row counts. The engine runs the same search
 * per thread over a parallel prefix sum; this is the serial form.
 * sw_partition_boundary: boundary t over a cumulative profile cum[0..n). */
int sw_partition_boundary(const uint64_t *cum, int n, uint64_t total, int t, int P);
int sw_partition_equal_cost(const uint64_t *cost, int n, int P, int *bounds);

/* Per thread per frame: what the engine saw besides the backend's timers. */
typedef struct sw_thread_work {
    uint64_t rows, steals, steal_rows, tiles;
    uint64_t work_units;       /* sw_row_cost of the rows it composited */
    uint64_t warped;           /* final pixels sampled (the warp kernels' count) */
    uint64_t cleared;          /* new: final pixels zeroed outside the footprint */
    uint64_t warp_steals;      /* new: blocks of warp keys taken from another thread's band */
} sw_thread_work;

typedef struct sw_frame_info {
    int profiled;              /* this frame's rows were profiled */
    int partitioned;           /* a new partition was computed from a profile */
    int chunk, steal_chunk;    /* values used */
    uint64_t setup_ns;         /* serial per-frame set-up (factorization, tables) */
    uint64_t frame_ns;         /* wall time of the frame (set-up included) */
    int row_lo, row_hi, ih, iw;
} sw_frame_info;

typedef struct sw_engine sw_engine;

sw_engine *sw_engine_new(sw_renderer *r, const sw_variant_config *cfg, sw_sync sync, sw_error *err);
void       sw_engine_free(sw_engine *e);
/* Something the engine owns from now on (its backend, say): free_fn(p) is
 * called by sw_engine_free after the engine's own state is gone. */
void       sw_engine_set_owner(sw_engine *e, void *p, void (*free_fn)(void *));
/* Renders one frame into r->final. */
int        sw_engine_render(sw_engine *e, const sw_view *view, sw_error *err);
const sw_frame_info *sw_engine_frame(const sw_engine *e);
const sw_thread_work *sw_engine_work(const sw_engine *e, int tid);
const sw_variant_config *sw_engine_config(const sw_engine *e);
sw_sync    sw_engine_sync(const sw_engine *e);
/* Partition of the last frame: P + 1 row bounds (new variants). */
const int *sw_engine_bounds(const sw_engine *e);
/* Thread tid's compositing scratch (the simulator sets its trace context). */
sw_scratch *sw_engine_scratch(sw_engine *e, int tid);

#endif
