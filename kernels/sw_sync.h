/*
 * sw_sync — the one synchronization interface the parallel variants use, so
 * the kernels never know what runs them. Backends: native pthreads
 * (harness/sw_team.c) and simulated processors (machines/). Every wait a
 * backend performs is timed per thread and charged to the thread's current
 * phase and to a wait kind; phases are declared by the variants.
 *
 * Ordering: flag_set is a release, flag_wait an acquire; lock/unlock and
 * barrier are full fences. All waits return early (non-zero) once the frame
 * is aborted by a failing worker, so no thread hangs.
 */
#ifndef SW_SYNC_H
#define SW_SYNC_H

#include <stddef.h>
#include <stdint.h>

#include "sw_schema.h"

typedef enum sw_phase {
    SW_PH_COMPOSITE = 0,
    SW_PH_WARP,
    SW_PH_PROFILE,
    SW_PH_PARTITION,
    SW_PH_COUNT
} sw_phase;

typedef enum sw_wait_kind {
    SW_W_BARRIER = 0,          /* global barrier */
    SW_W_LOCK,                 /* task-queue lock, including steals */
    SW_W_FLAG,                 /* waiting for a row composited elsewhere */
    SW_W_IDLE,                 /* done, waiting for the frame to end */
    SW_W_COUNT
} sw_wait_kind;

extern const char *const sw_phase_names[SW_PH_COUNT];
/* the waits' names are the record schema's: sw_schema_waits (sw_schema.h) */
_Static_assert((int)SW_W_COUNT == (int)SW_SCHEMA_NWAITS, "sw_wait_kind is the schema's list of waits");

/* What one thread spent in one frame. Padded: each thread writes its own. */
typedef struct sw_thread_times {
    uint64_t phase_ns[SW_PH_COUNT];              /* wall time in the phase, waits included */
    uint64_t wait_ns[SW_PH_COUNT][SW_W_COUNT];   /* waits inside the phase */
    uint64_t idle_ns;                            /* after its last phase until the frame ended */
    char pad[64];
} sw_thread_times;

typedef int (*sw_team_fn)(void *arg, int tid);

/* Work a thread just did, as the kernels count it (sw_row_work, warped
 * pixels): what a simulated backend turns into busy time. */
typedef struct sw_work_count {
    uint64_t runs, voxels, pixels, skipped;    /* compositing */
    uint64_t warped;                           /* final pixels warped */
} sw_work_count;

/* The engine's own shared data (kernels/sw_variants.c), for a backend that
 * traces it (the trace op below): each region is one array of the engine,
 * an offset is in bytes from its start. */
typedef enum sw_book_region {
    SW_BOOK_QUEUES = 0,        /* per-thread task queues (head, tail), 256 bytes apart */
    SW_BOOK_PROFILE,           /* cost per intermediate row, 8 bytes a row */
    SW_BOOK_CUMULATIVE,        /* the cumulative profile, 8 bytes a row */
    SW_BOOK_PARTIALS,          /* per-thread block sums of the prefix sum */
    SW_BOOK_BOUNDS,            /* partition and warp band bounds, 4 bytes each */
    SW_BOOK_WARP_QUEUES,       /* new: per-thread warp bands (head, tail: keys), 256 bytes apart */
    SW_BOOK_COUNT
} sw_book_region;

typedef struct sw_sync_ops {
    /* Runs fn(arg, tid) on every worker (tid 0..P-1) and returns when all
     * are done: 0, or the first non-zero status a worker returned. */
    int  (*run)(void *be, sw_team_fn fn, void *arg);
    int  (*barrier)(void *be, int tid);
    int  (*lock)(void *be, int tid, int lock_id);
    void (*unlock)(void *be, int tid, int lock_id);
    void (*flag_set)(void *be, int tid, int idx, uint32_t value);
    int  (*flag_wait)(void *be, int tid, int idx, uint32_t value);
    /* Reads a flag without waiting (acquire). */
    uint32_t (*flag_get)(void *be, int tid, int idx);
    /* Marks the start of a phase for tid (ends the previous one). */
    void (*phase)(void *be, int tid, sw_phase ph);
    /* Stops the frame: every current and later wait returns non-zero. */
    void (*abort)(void *be, int tid);
    /* Capacity management, called serially between frames. */
    int  (*ensure)(void *be, int nlocks, int nflags);
    /* Per-thread times of the last run(). */
    const sw_thread_times *(*times)(void *be, int tid);
    int  (*nthreads)(void *be);
    /* Optional (NULL: not called): reports work tid did since its last
     * call (the native team keeps the warped pixels for its busy model; the
     * simulator charges busy time in its traced kernels instead). */
    void (*work)(void *be, int tid, const sw_work_count *w);
    /* Optional, NULL natively (where each call site costs one predictable
     * test, and none sits in a per-pixel loop): the engine's bookkeeping as
     * it runs, for a backend that simulates it. tid read (is_write 0) or
     * wrote `bytes` bytes at `offset` of `region` after executing about
     * `instructions` instructions of its own (profile writes, prefix sum,
     * partition search, task-queue operations, steals). */
    void (*book)(void *be, int tid, sw_book_region region, size_t offset, size_t bytes, int is_write,
                 uint32_t instructions);
} sw_sync_ops;

typedef struct sw_sync {
    const sw_sync_ops *ops;
    void *be;
} sw_sync;

#endif
