#include "sw_variants.h"

#include <errno.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const sw_variant_names[SW_VAR_COUNT] = {
    "serial", "old", "new", "new-noprofile", "new-nosteal", "old-nosteal", "new-serialpart",
};
const char *const sw_chunk_source_names[3] = { "given", "model", "tuned" };
const char *const sw_phase_names[SW_PH_COUNT] = { "composite", "warp", "profile", "partition" };

#define WARP_BLOCK 16          /* keys of a new-variant warp step between flag checks */
#define WARP_STEAL 4           /* keys a thread done with its warp band takes from another's */
#define WARP_NEAR 2            /* ... from the bands at most this many threads away */
#define OWN_BLOCK 16           /* rows an owner takes from its own range at a time, at least ... */
#define OWN_BLOCK_MAX 32       /* ... and at most (the compositing's SW_ROW_BLOCK): a quarter of what is left */
#define CLEAR_BLOCK 4          /* final rows a thread clears outside the footprint at a time */

int sw_variant_parse(const char *name, sw_variant_kind *out, sw_error *err)
{
    for (int i = 0; i < SW_VAR_COUNT; i++)
        if (!strcmp(name, sw_variant_names[i])) {
            *out = (sw_variant_kind)i;
            return 0;
        }
    return sw_error_usage(err, "--variant '%s': expected serial, old, new, new-noprofile, new-nosteal, old-nosteal "
                               "or new-serialpart", name);
}

void sw_variant_config_default(sw_variant_config *c)
{
    memset(c, 0, sizeof *c);
    c->kind = SW_VAR_SERIAL;
    c->threads = 1;
    c->tile = 32;
    c->profile_every = 15.0;
    c->step = 3.0;
    c->fail_thread = -1;
    c->fail_frame = -1;
}

int sw_model_chunk_old(int rows, int threads)
{
    int c = rows / (8 * (threads > 0 ? threads : 1));
    return c < 1 ? 1 : c > 64 ? 64 : c;
}

int sw_model_steal_chunk(int rows, int threads)
{
    int c = rows / (16 * (threads > 0 ? threads : 1));
    return c < 1 ? 1 : c > 32 ? 32 : c;
}

/* One thread's queue, alone in 256 bytes: a line on every machine
 * described (the Origin2000's are 128 bytes; 64 put two threads' queues
 * in one of its lines, the owner's and a thief's updates invalidating
 * each other's). The row queues (q) and new's warp bands (wq: the keys not
 * yet taken) are two arrays, so an owner in its warp does not invalidate
 * the line a compositing thief probes, and old's queues lie where they
 * would without the warp bands. */
#define QUEUE_BYTES 256
typedef struct queue {
    _Atomic int head, tail;    /* old: chunk sequence indices; new: rows or warp keys */
    char pad[QUEUE_BYTES - 2 * sizeof(_Atomic int)];
} queue;
_Static_assert(sizeof(queue) == QUEUE_BYTES, "a queue fills its lines");

struct sw_engine {
    sw_renderer *r;
    sw_variant_config cfg;
    sw_sync sync;
    int P;
    sw_scratch *scratch;
    sw_thread_work *work;
    queue *q;                  /* row queues (old: chunk indices) */
    queue *wq;                 /* new: warp bands */
    sw_frame_info info;
    uint32_t frame_no;         /* flags hold the frame number of their row */
    int frames_done;
    int profile_k;             /* profile every k frames */
    /* new: profile and partition. A profile and a partition hold for the
     * intermediate image they were made in: the principal axis and the
     * compositing direction (prof_geom, part_geom); another view's rows are
     * other scanlines. */
    uint64_t *prof;            /* cost per row of the last profiled frame */
    uint64_t *cum;             /* cumulative profile over the partition's rows */
    uint64_t *partial;         /* per-thread block sums */
    int prof_lo, prof_hi, prof_cap;
    int part_lo, part_hi;      /* rows cum covers (the partitioned frame's covered rows) */
    int prof_geom, part_geom;
    int last_profile;          /* frames_done of the last profiled frame */
    int have_profile, need_partition, have_partition, have_cum;
    /* new-serialpart: the chain of boundary searches (flags chain_flag + t) */
    int chain_flag, chain_row;
    uint64_t chain_total, chain_before;
    int *bounds;               /* P + 1: composite ranges of this frame */
    int *raw_bounds;           /* P + 1: partition before clamping to the covered rows */
    int *wbounds;              /* P + 1: warp bands */
    int chunk, steal_chunk;
    void *owner;
    void (*owner_free)(void *);
};

static int is_new(sw_variant_kind k)
{
    return k == SW_VAR_NEW || k == SW_VAR_NEW_NOPROFILE || k == SW_VAR_NEW_NOSTEAL || k == SW_VAR_NEW_SERIALPART;
}

/* The engine's bookkeeping, for a backend that simulates it (sw_sync.h,
 * book; NULL natively). The instruction counts are those of the code at
 * each call site, by inspection of its compiled loop (x86-64, -O2): a queue
 * operation's loads, compare and store; a prefix-sum or search step; a
 * profile entry (sw_row_cost: three multiply-adds and a store). */
enum {
    BOOK_QUEUE_OP = 6,         /* read head and tail, compare, store one */
    BOOK_PROBE = 8,            /* a thief weighing one victim's range */
    BOOK_SUM_ROW = 3,          /* one row of a prefix-sum pass */
    BOOK_SEARCH_STEP = 6,      /* one step of the partition's binary search */
    BOOK_PROFILE_ROW = 8,      /* one profile entry */
    BOOK_WALK_ROW = 5,         /* one row of the serial partition's walk */
};
/* Offsets of the three bound arrays in SW_BOOK_BOUNDS (P <= 1024). */
enum { BOOK_RAW_BOUNDS = 0, BOOK_BOUNDS = 4096, BOOK_WBOUNDS = 8192 };

static inline void book(const sw_engine *e, int tid, sw_book_region g, size_t off, size_t bytes, int w,
                        uint32_t instructions)
{
    if (e->sync.ops->book)
        e->sync.ops->book(e->sync.be, tid, g, off, bytes, w, instructions);
}

static inline size_t qoff(int t, int tail)
{
    return (size_t)t * sizeof(queue) + (tail ? sizeof(_Atomic int) : 0);
}

/* New: thread t's row queue and warp band from this frame's bounds. */
static void queues_from_bounds(sw_engine *e, int t)
{
    atomic_store_explicit(&e->q[t].head, e->bounds[t], memory_order_relaxed);
    atomic_store_explicit(&e->q[t].tail, e->bounds[t + 1], memory_order_relaxed);
    atomic_store_explicit(&e->wq[t].head, e->wbounds[t], memory_order_relaxed);
    atomic_store_explicit(&e->wq[t].tail, e->wbounds[t + 1], memory_order_relaxed);
}

sw_engine *sw_engine_new(sw_renderer *r, const sw_variant_config *cfg, sw_sync sync, sw_error *err)
{
    int P = sync.ops->nthreads(sync.be);
    if (cfg->kind == SW_VAR_SERIAL && P != 1)
        return sw_error_usage(err, "--variant serial runs on one thread (got --threads %d)", P), NULL;
    if (P != cfg->threads)
        return sw_error_set(err, "team has %d threads, configuration asks for %d", P, cfg->threads), NULL;
    if (cfg->tile < 1)
        return sw_error_usage(err, "--tile %d: must be at least 1", cfg->tile), NULL;
    sw_engine *e = sw_calloc(1, sizeof *e, err);
    if (!e)
        return NULL;
    e->r = r;
    e->cfg = *cfg;
    e->sync = sync;
    e->P = P;
    e->scratch = sw_calloc((size_t)P, sizeof *e->scratch, err);
    e->work = sw_calloc((size_t)P, sizeof *e->work, err);
    e->q = sw_calloc((size_t)P, sizeof *e->q, err);
    e->wq = sw_calloc((size_t)P, sizeof *e->wq, err);
    e->partial = sw_calloc((size_t)P + 1, sizeof *e->partial, err);
    e->bounds = sw_calloc((size_t)P + 1, sizeof(int), err);
    e->raw_bounds = sw_calloc((size_t)P + 1, sizeof(int), err);
    e->wbounds = sw_calloc((size_t)P + 1, sizeof(int), err);
    if (!e->scratch || !e->work || !e->q || !e->wq || !e->partial || !e->bounds || !e->raw_bounds || !e->wbounds)
        goto fail;
    for (int t = 0; t < P; t++)
        if (sw_scratch_init(&e->scratch[t], r, err) != 0)
            goto fail;
    if (sync.ops->ensure(sync.be, P, 1) != 0) {
        sw_error_set(err, "out of memory for %d locks", P);
        goto fail;
    }
    double k = cfg->step != 0 ? cfg->profile_every / fabs(cfg->step) : 0;
    e->profile_k = k < 1 ? 1 : (int)lround(k);
    return e;
fail:
    sw_engine_free(e);
    return NULL;
}

void sw_engine_free(sw_engine *e)
{
    if (!e)
        return;
    if (e->scratch)
        for (int t = 0; t < e->P; t++)
            sw_scratch_free(&e->scratch[t]);
    sw_free(e->scratch);
    sw_free(e->work);
    sw_free(e->q);
    sw_free(e->wq);
    sw_free(e->partial);
    sw_free(e->bounds);
    sw_free(e->raw_bounds);
    sw_free(e->wbounds);
    sw_free(e->prof);
    sw_free(e->cum);
    void *owner = e->owner;
    void (*owner_free)(void *) = e->owner_free;
    sw_free(e);
    if (owner_free)
        owner_free(owner);
}

void sw_engine_set_owner(sw_engine *e, void *p, void (*free_fn)(void *))
{
    e->owner = p;
    e->owner_free = free_fn;
}

const sw_frame_info *sw_engine_frame(const sw_engine *e) { return &e->info; }
const sw_thread_work *sw_engine_work(const sw_engine *e, int tid) { return &e->work[tid]; }
const sw_variant_config *sw_engine_config(const sw_engine *e) { return &e->cfg; }
sw_sync sw_engine_sync(const sw_engine *e) { return e->sync; }
const int *sw_engine_bounds(const sw_engine *e) { return e->bounds; }
sw_scratch *sw_engine_scratch(sw_engine *e, int tid) { return &e->scratch[tid]; }

static int injected_failure(sw_engine *e, int tid)
{
    if (tid == e->cfg.fail_thread && e->frames_done == e->cfg.fail_frame) {
        e->sync.ops->abort(e->sync.be, tid);
        return ENOMEM;
    }
    return 0;
}

/* Composites rows [v0, v1) and accounts them to tid; on a profiled frame
 * their costs go into the profile (each thread writes the rows it did). */
static void do_rows(sw_engine *e, int tid, int v0, int v1, int set_flags)
{
    sw_renderer *r = e->r;
    sw_composite_rows(r, &e->scratch[tid], v0, v1);
    sw_thread_work *w = &e->work[tid];
    w->rows += (uint64_t)(v1 - v0);
    if (e->info.profiled) {
        e->sync.ops->phase(e->sync.be, tid, SW_PH_PROFILE);
        for (int v = v0; v < v1; v++)
            e->prof[v] = sw_row_cost(&r->work[v]);
        book(e, tid, SW_BOOK_PROFILE, (size_t)v0 * 8, (size_t)(v1 - v0) * 8, 1,
             (uint32_t)(BOOK_PROFILE_ROW * (v1 - v0)));
        e->sync.ops->phase(e->sync.be, tid, SW_PH_COMPOSITE);
    }
    if (e->sync.ops->work) {
        /* a simulated backend's busy time, before the flags publish the rows */
        sw_work_count wc = { 0, 0, 0, 0, 0 };
        for (int v = v0; v < v1; v++) {
            wc.runs += r->work[v].runs;
            wc.voxels += r->work[v].voxels;
            wc.pixels += r->work[v].pixels;
            wc.skipped += r->work[v].skipped;
        }
        e->sync.ops->work(e->sync.be, tid, &wc);
    }
    for (int v = v0; v < v1; v++) {
        w->work_units += sw_row_cost(&r->work[v]);
        if (set_flags)
            e->sync.ops->flag_set(e->sync.be, tid, v, e->frame_no);
    }
}

/* Reports a warp step's pixels to a backend that turns work into time. */
static void warp_work(sw_engine *e, int tid, uint64_t pixels)
{
    e->work[tid].warped += pixels;
    if (e->sync.ops->work) {
        sw_work_count wc = { 0, 0, 0, 0, pixels };
        e->sync.ops->work(e->sync.be, tid, &wc);
    }
}

/* ---- serial ---- */

static int serial_frame(sw_engine *e, int tid)
{
    sw_renderer *r = e->r;
    int rc = injected_failure(e, tid);
    if (rc)
        return rc;
    e->sync.ops->phase(e->sync.be, tid, SW_PH_COMPOSITE);
    do_rows(e, tid, r->row_lo, r->row_hi, 0);
    e->sync.ops->phase(e->sync.be, tid, SW_PH_WARP);
    warp_work(e, tid, sw_warp_rect_on(r, &e->scratch[tid], 0, 0, r->opts.image_w, r->opts.image_h));
    e->work[tid].tiles = 1;
    return 0;
}

/* ---- old ---- */

static int old_frame(sw_engine *e, int tid)
{
    sw_renderer *r = e->r;
    const sw_sync_ops *ops = e->sync.ops;
    void *be = e->sync.be;
    const int P = e->P, C = e->chunk, ih = r->f.ih;
    const int steal = e->cfg.kind == SW_VAR_OLD;
    ops->phase(be, tid, SW_PH_COMPOSITE);
    int rc = injected_failure(e, tid);
    if (rc)
        return rc;
    /* own chunks: tid, tid + P, ... in order */
    for (;;) {
        if (ops->lock(be, tid, tid))
            return -1;
        int h = atomic_load_explicit(&e->q[tid].head, memory_order_relaxed);
        int ok = h < atomic_load_explicit(&e->q[tid].tail, memory_order_relaxed);
        book(e, tid, SW_BOOK_QUEUES, qoff(tid, 0), 8, 0, BOOK_QUEUE_OP);
        if (ok) {
            atomic_store_explicit(&e->q[tid].head, h + 1, memory_order_relaxed);
            book(e, tid, SW_BOOK_QUEUES, qoff(tid, 0), 4, 1, 1);
        }
        ops->unlock(be, tid, tid);
        if (!ok)
            break;
        int c = tid + h * P;
        do_rows(e, tid, c * C, SW_MIN(ih, (c + 1) * C), 0);
    }
    /* steal single chunks from the back of other queues */
    for (int d = 1; steal && d < P; d++) {
        int v = (tid + d) % P;
        for (;;) {
            const int empty = atomic_load_explicit(&e->q[v].head, memory_order_relaxed) >=
                              atomic_load_explicit(&e->q[v].tail, memory_order_relaxed);
            book(e, tid, SW_BOOK_QUEUES, qoff(v, 0), 8, 0, BOOK_PROBE);
            if (empty)
                break;
            if (ops->lock(be, tid, v))
                return -1;
            int t = atomic_load_explicit(&e->q[v].tail, memory_order_relaxed);
            int ok = atomic_load_explicit(&e->q[v].head, memory_order_relaxed) < t;
            book(e, tid, SW_BOOK_QUEUES, qoff(v, 0), 8, 0, BOOK_QUEUE_OP);
            if (ok) {
                atomic_store_explicit(&e->q[v].tail, t - 1, memory_order_relaxed);
                book(e, tid, SW_BOOK_QUEUES, qoff(v, 1), 4, 1, 1);
            }
            ops->unlock(be, tid, v);
            if (!ok)
                break;
            int c = v + (t - 1) * P;
            do_rows(e, tid, c * C, SW_MIN(ih, (c + 1) * C), 0);
            e->work[tid].steals++;
            e->work[tid].steal_rows += (uint64_t)(SW_MIN(ih, (c + 1) * C) - c * C);
        }
    }
    if (ops->barrier(be, tid))
        return -1;
    ops->phase(be, tid, SW_PH_WARP);
    const int T = e->cfg.tile, W = r->opts.image_w, H = r->opts.image_h;
    const int ntx = (W + T - 1) / T, nty = (H + T - 1) / T;
    for (int id = tid; id < ntx * nty; id += P) {
        int x0 = (id % ntx) * T, y0 = (id / ntx) * T;
        warp_work(e, tid, sw_warp_rect_on(r, &e->scratch[tid], x0, y0, SW_MIN(W, x0 + T), SW_MIN(H, y0 + T)));
        e->work[tid].tiles++;
    }
    return 0;
}

/* ---- new ---- */

/* sw_partition_boundary, each probe of cum booked for e's backend when e
 * is given (cum[0] is row `row0` of the engine's cumulative profile). */
static int boundary_search(const uint64_t *cum, int n, uint64_t total, int t, int P, const sw_engine *e, int tid,
                           int row0)
{
    if (n <= 0)
        return 0;
    if (total == 0)
        return (int)((int64_t)n * t / P);       /* nothing to weigh: equal rows */
    /* target share; 128-bit product so totals beyond 2^64 / P stay exact */
    uint64_t target = (uint64_t)(((unsigned __int128)total * (unsigned)t) / (unsigned)P);
    int a = 0, z = n - 1;                       /* first row with cum >= target */
    while (a < z) {
        int m = a + (z - a) / 2;
        if (e)
            book(e, tid, SW_BOOK_CUMULATIVE, (size_t)(row0 + m) * 8, 8, 0, BOOK_SEARCH_STEP);
        if (cum[m] >= target) z = m; else a = m + 1;
    }
    /* boundary after row a or before it, whichever cumulative cost is closer */
    uint64_t before = a > 0 ? cum[a - 1] : 0;
    if (e)
        book(e, tid, SW_BOOK_CUMULATIVE, (size_t)(row0 + (a > 0 ? a - 1 : 0)) * 8, a > 0 ? 16 : 8, 0,
             BOOK_SEARCH_STEP);
    return (cum[a] - target < target - before) ? a + 1 : a;
}

int sw_partition_boundary(const uint64_t *cum, int n, uint64_t total, int t, int P)
{
    return boundary_search(cum, n, total, t, P, NULL, 0, 0);
}

int sw_partition_equal_cost(const uint64_t *cost, int n, int P, int *bounds)
{
    if (n < 0 || P < 1)
        return -1;
    uint64_t *cum = malloc((size_t)(n > 0 ? n : 1) * sizeof *cum);
    if (!cum)
        return -1;
    uint64_t acc = 0;
    for (int v = 0; v < n; v++) {
        acc += cost[v];
        cum[v] = acc;
    }
    bounds[0] = 0;
    bounds[P] = n;
    for (int t = 1; t < P; t++) {
        bounds[t] = sw_partition_boundary(cum, n, acc, t, P);
        if (bounds[t] < bounds[t - 1])
            bounds[t] = bounds[t - 1];
    }
    free(cum);
    return 0;
}

/* The profiled cost of row v for a partition of this frame's covered rows
 * [part_lo, part_hi): the profiled frame's covered rows stretched onto them
 * (the footprint moves and grows a few rows a frame, tens near an axis
 * change, and its cost profile moves with it). */
static inline uint64_t prof_cost(const sw_engine *e, int v)
{
    const int pn = e->prof_hi - e->prof_lo, n = e->part_hi - e->part_lo;
    if (pn <= 0 || n <= 0)
        return 0;
    const int x = e->prof_lo + (int)(((int64_t)(v - e->part_lo) * pn + pn / 2) / n);
    return e->prof[x < e->prof_lo ? e->prof_lo : x >= e->prof_hi ? e->prof_hi - 1 : x];
}

/* Books the profile entries prof_cost reads for rows [v0, v1). */
static void book_profile_reads(const sw_engine *e, int tid, int v0, int v1)
{
    const int pn = e->prof_hi - e->prof_lo, n = e->part_hi - e->part_lo;
    if (v1 <= v0 || pn <= 0 || n <= 0 || !e->sync.ops->book)
        return;
    const int x0 = e->prof_lo + (int)(((int64_t)(v0 - e->part_lo) * pn + pn / 2) / n);
    const int x1 = e->prof_lo + (int)(((int64_t)(v1 - 1 - e->part_lo) * pn + pn / 2) / n);
    const int a = SW_MIN(SW_MAX(x0, e->prof_lo), e->prof_hi - 1), b = SW_MIN(SW_MAX(x1, e->prof_lo), e->prof_hi - 1);
    book(e, tid, SW_BOOK_PROFILE, (size_t)a * 8, (size_t)(b - a + 1) * 8, 0, (uint32_t)(BOOK_SUM_ROW * (v1 - v0)));
}

/* Parallel prefix sum of the profile over this frame's covered rows into
 * cum[], then each thread finds its own boundary by binary search: the row
 * whose cumulative cost is closest to total * t / P. Three barriers; only
 * on frames after a profiled frame. */
static int new_partition(sw_engine *e, int tid)
{
    const sw_sync_ops *ops = e->sync.ops;
    void *be = e->sync.be;
    const int P = e->P, lo = e->part_lo, n = e->part_hi - e->part_lo;
    ops->phase(be, tid, SW_PH_PROFILE);
    int b0 = lo + (int)((int64_t)n * tid / P), b1 = lo + (int)((int64_t)n * (tid + 1) / P);
    uint64_t s = 0;
    for (int v = b0; v < b1; v++)
        s += prof_cost(e, v);
    book_profile_reads(e, tid, b0, b1);
    e->partial[tid + 1] = s;
    book(e, tid, SW_BOOK_PARTIALS, (size_t)(tid + 1) * 8, 8, 1, 1);
    if (ops->barrier(be, tid))
        return -1;
    uint64_t off = 0;
    for (int t = 1; t <= tid; t++)
        off += e->partial[t];
    if (tid > 0)
        book(e, tid, SW_BOOK_PARTIALS, 8, (size_t)tid * 8, 0, (uint32_t)(2 * tid));
    for (int v = b0; v < b1; v++) {
        off += prof_cost(e, v);
        e->cum[v] = off;
    }
    book_profile_reads(e, tid, b0, b1);
    if (b1 > b0)
        book(e, tid, SW_BOOK_CUMULATIVE, (size_t)b0 * 8, (size_t)(b1 - b0) * 8, 1, 0);
    if (ops->barrier(be, tid))
        return -1;
    ops->phase(be, tid, SW_PH_PARTITION);
    uint64_t total = n > 0 ? e->cum[lo + n - 1] : 0;
    if (n > 0)
        book(e, tid, SW_BOOK_CUMULATIVE, (size_t)(lo + n - 1) * 8, 8, 0, 2);
    if (tid == 0) {
        e->raw_bounds[0] = lo;
        e->raw_bounds[P] = lo + n;
        book(e, tid, SW_BOOK_BOUNDS, BOOK_RAW_BOUNDS, 4, 1, 1);
        book(e, tid, SW_BOOK_BOUNDS, BOOK_RAW_BOUNDS + (size_t)P * 4, 4, 1, 1);
    } else {
        e->raw_bounds[tid] = lo + boundary_search(e->cum + lo, n, total, tid, P, e, tid, lo);
        book(e, tid, SW_BOOK_BOUNDS, BOOK_RAW_BOUNDS + (size_t)tid * 4, 4, 1, 2);
    }
    if (ops->barrier(be, tid))
        return -1;
    return 0;
}

/* The serial partition (the paper's section 4.3, the way it is not done):
 * without a cumulative profile a thread knows where its range ends only
 * from where the previous one's ended, so the boundaries are found one
 * after the other: thread 0 sums the profile, then each thread in turn waits
 * for its start (a completion flag past the rows' flags), walks the profile
 * from there to its share and hands the end on. The boundaries are those of
 * the parallel search (the same closest-row rule). */
static int new_partition_serial(sw_engine *e, int tid)
{
    const sw_sync_ops *ops = e->sync.ops;
    void *be = e->sync.be;
    const int P = e->P, lo = e->part_lo, n = e->part_hi - e->part_lo, f0 = e->chain_flag;
    ops->phase(be, tid, SW_PH_PARTITION);
    if (tid == 0) {
        uint64_t total = 0;
        for (int v = lo; v < lo + n; v++)
            total += prof_cost(e, v);
        book_profile_reads(e, tid, lo, lo + n);
        e->chain_total = total;
        e->chain_row = 0;
        e->chain_before = 0;
        e->raw_bounds[0] = lo;
        e->raw_bounds[P] = lo + n;
        book(e, tid, SW_BOOK_BOUNDS, BOOK_RAW_BOUNDS, 4, 1, 1);
    } else if (ops->flag_wait(be, tid, f0 + tid, e->frame_no)) {
        return -1;
    }
    if (tid + 1 < P) {
        /* from the row where the previous search stopped to the first whose
         * cumulative cost reaches this boundary's target */
        const uint64_t total = e->chain_total;
        const uint64_t target = (uint64_t)(((unsigned __int128)total * (unsigned)(tid + 1)) / (unsigned)P);
        int a = e->chain_row;
        uint64_t before = e->chain_before;
        const int a0 = a;
        if (n > 0 && total > 0) {
            while (a < n - 1 && before + prof_cost(e, lo + a) < target) {
                before += prof_cost(e, lo + a);
                a++;
            }
            const uint64_t at = before + prof_cost(e, lo + a);
            e->raw_bounds[tid + 1] = lo + ((at - target < target - before) ? a + 1 : a);
        } else {
            e->raw_bounds[tid + 1] = lo + (int)((int64_t)n * (tid + 1) / P);
        }
        book_profile_reads(e, tid, lo + a0, lo + a + 1);
        book(e, tid, SW_BOOK_BOUNDS, BOOK_RAW_BOUNDS + (size_t)(tid + 1) * 4, 4, 1,
             (uint32_t)(BOOK_WALK_ROW * (a - a0 + 1)));
        e->chain_row = a;
        e->chain_before = before;
        ops->flag_set(be, tid, f0 + tid + 1, e->frame_no);
    }
    if (ops->barrier(be, tid))
        return -1;
    return 0;
}

/* Profiled cost of rows [h, t) by the last partition's cumulative profile
 * (each row also weighs one unit, so rows past its ends count), or the row
 * count without one: what a thief weighs victims by. */
static uint64_t remaining_cost(const sw_engine *e, int h, int t)
{
    if (t <= h)
        return 0;
    if (!e->have_cum)
        return (uint64_t)(t - h);
    const int lo = e->part_lo, hi = e->part_hi;
    const int a = SW_MIN(SW_MAX(h, lo), hi), b = SW_MIN(SW_MAX(t, lo), hi);   /* [a, b): inside */
    const uint64_t ca = a > lo ? e->cum[a - 1] : 0, cb = b > lo ? e->cum[b - 1] : 0;
    return (cb - ca) + (uint64_t)(t - h);
}

/* The thread whose remaining range weighs most (remaining_cost), or -1
 * when every range is empty. Reads the queues without their locks: the
 * thief locks the victim it picks and looks again. */
static int pick_victim(const sw_engine *e, int tid)
{
    int best = -1;
    uint64_t wbest = 0;
    for (int d = 1; d < e->P; d++) {
        const int v = (tid + d) % e->P;
        const int h = atomic_load_explicit(&e->q[v].head, memory_order_relaxed);
        const int t = atomic_load_explicit(&e->q[v].tail, memory_order_relaxed);
        book(e, tid, SW_BOOK_QUEUES, qoff(v, 0), 8, 0, BOOK_PROBE);
        if (e->have_cum && t > h && e->part_hi > e->part_lo) {
            const int a = SW_MIN(SW_MAX(h - 1, e->part_lo), e->part_hi - 1);
            const int b = SW_MIN(SW_MAX(t - 1, e->part_lo), e->part_hi - 1);
            book(e, tid, SW_BOOK_CUMULATIVE, (size_t)a * 8, 8, 0, 0);
            book(e, tid, SW_BOOK_CUMULATIVE, (size_t)b * 8, 8, 0, 0);
        }
        const uint64_t w = remaining_cost(e, h, t);
        if (w > wbest) {
            wbest = w;
            best = v;
        }
    }
    return best;
}

/* Composite ranges clamped to this frame's covered rows, and warp bands
 * of keys (sw_render.h): thread t warps the keys [wbounds[t], wbounds[t+1])
 * of the footprint, row_lo - 1 .. row_hi - 1. The pixels between the last
 * row of range t-1 and the first of range t (key bounds[t] - 1, reading
 * both rows) go to whichever of the two has fewer lines. The area outside
 * the footprint is cleared by all threads, in interleaved final rows. */
static void new_bounds(sw_engine *e)
{
    sw_renderer *r = e->r;
    const int P = e->P, lo = r->row_lo, hi = r->row_hi;
    int prev = lo;
    for (int t = 0; t <= P; t++) {
        int b = t == 0 ? lo : t == P ? hi : e->raw_bounds[t];
        b = b < prev ? prev : b > hi ? hi : b;
        e->bounds[t] = b;
        prev = b;
    }
    e->wbounds[0] = lo - 1;
    e->wbounds[P] = hi;
    for (int t = 1; t < P; t++) {
        int b = e->bounds[t];
        int left = b - e->bounds[t - 1], right = e->bounds[t + 1] - b;
        int wb = left <= right ? b : b - 1;
        if (wb < e->wbounds[t - 1])
            wb = e->wbounds[t - 1];
        e->wbounds[t] = wb;
    }
}

/* Takes up to `most` from the back of thread v's row queue (warp 0) or
 * warp band (warp 1) under its lock: returns how many ([*end - n, *end)),
 * 0 when it was empty, -1 on a failed lock. */
static int steal_back(sw_engine *e, int tid, int v, int warp, int most, int *end)
{
    const sw_sync_ops *ops = e->sync.ops;
    if (ops->lock(e->sync.be, tid, v))
        return -1;
    queue *q = warp ? &e->wq[v] : &e->q[v];
    const sw_book_region g = warp ? SW_BOOK_WARP_QUEUES : SW_BOOK_QUEUES;
    const int h = atomic_load_explicit(&q->head, memory_order_relaxed);
    const int t = atomic_load_explicit(&q->tail, memory_order_relaxed);
    const int take = SW_MAX(0, SW_MIN(most, t - h));
    book(e, tid, g, qoff(v, 0), 8, 0, BOOK_QUEUE_OP);
    if (take > 0) {
        atomic_store_explicit(&q->tail, t - take, memory_order_relaxed);
        book(e, tid, g, qoff(v, 1), 4, 1, 1);
    }
    ops->unlock(e->sync.be, tid, v);
    *end = t;
    return take;
}

/* Warps the keys [c0, c1) (sw_warp_band) once the rows they read,
 * [c0, c1 + ex), are composited. */
static int warp_keys(sw_engine *e, int tid, int c0, int c1, int ex)
{
    sw_renderer *r = e->r;
    for (int v = SW_MAX(c0, r->row_lo); v < SW_MIN(c1 + ex, r->row_hi); v++)
        if (e->sync.ops->flag_wait(e->sync.be, tid, v, e->frame_no))
            return -1;
    warp_work(e, tid, sw_warp_band_on(r, &e->scratch[tid], c0, c1));
    e->work[tid].tiles++;
    return 0;
}

/* The next keys [*c0, *c1) of my own band: as many WARP_BLOCK blocks as are
 * composited already, in one warp call (a band block's final pixels lie
 * along a slanted strip that crosses hundreds of final rows, each with its
 * own set-up, so fewer, larger calls warp faster), or the next block, to
 * wait for. With stealing, all but the last block of what is left (at
 * least a block), so that a thread done early finds keys to take from the
 * back, in few calls (at most half of what is left measured slower: more
 * calls, each with its rows' set-up). Returns 1, 0 when the band is done,
 * -1 on a failed lock. */
static int warp_claim_own(sw_engine *e, int tid, int ex, int *c0, int *c1)
{
    sw_renderer *r = e->r;
    const sw_sync_ops *ops = e->sync.ops;
    void *be = e->sync.be;
    const int h = atomic_load_explicit(&e->wq[tid].head, memory_order_relaxed);
    const int t = atomic_load_explicit(&e->wq[tid].tail, memory_order_relaxed);
    book(e, tid, SW_BOOK_WARP_QUEUES, qoff(tid, 0), 8, 0, BOOK_QUEUE_OP);
    if (h >= t)
        return 0;
    const int steal = e->cfg.kind != SW_VAR_NEW_NOSTEAL;
    const int b1 = steal ? SW_MIN(t, h + SW_MAX(WARP_BLOCK, t - h - WARP_BLOCK)) : t;
    int c = h, n1 = SW_MAX(h, r->row_lo);
    while (c < b1) {
        const int d1 = SW_MIN(b1, c + WARP_BLOCK), m1 = SW_MIN(d1 + ex, r->row_hi);
        int v = n1;
        while (v < m1 && ops->flag_get(be, tid, v) == e->frame_no)
            v++;
        if (v < m1)
            break;
        c = d1;
        n1 = SW_MAX(n1, m1);
    }
    if (c == h)
        c = SW_MIN(b1, h + WARP_BLOCK);
    if (steal) {
        /* a thief may have taken the back meanwhile */
        if (ops->lock(be, tid, tid))
            return -1;
        const int t2 = atomic_load_explicit(&e->wq[tid].tail, memory_order_relaxed);
        book(e, tid, SW_BOOK_WARP_QUEUES, qoff(tid, 1), 4, 0, BOOK_QUEUE_OP);
        c = SW_MIN(c, t2);
        if (c > h) {
            atomic_store_explicit(&e->wq[tid].head, c, memory_order_relaxed);
            book(e, tid, SW_BOOK_WARP_QUEUES, qoff(tid, 0), 4, 1, 1);
        }
        ops->unlock(be, tid, tid);
        if (c <= h)
            return 0;
    } else {
        atomic_store_explicit(&e->wq[tid].head, c, memory_order_relaxed);
    }
    *c0 = h;
    *c1 = c;
    return 1;
}

/* Of the warp bands at most WARP_NEAR threads away, the one with the most
 * keys left, or -1 when none has any (read without the locks; the thief
 * locks the one it picks). Near bands only: their keys read rows near the
 * thief's own (some it may have stolen in compositing, so they are in its
 * cache), and few thieves contend for a band's lock (on SVM each lock is a
 * page's round trip: any thief taking from any band made the 32
 * processors queue on the widest band's lock). docs/parallel-variants.md
 * has the measurements. */
static int pick_warp_victim(const sw_engine *e, int tid)
{
    int best = -1, kbest = 0;
    for (int d = -WARP_NEAR; d <= WARP_NEAR; d++) {
        const int v = tid + d;
        if (d == 0 || v < 0 || v >= e->P)
            continue;
        const int h = atomic_load_explicit(&e->wq[v].head, memory_order_relaxed);
        const int t = atomic_load_explicit(&e->wq[v].tail, memory_order_relaxed);
        book(e, tid, SW_BOOK_WARP_QUEUES, qoff(v, 0), 8, 0, BOOK_PROBE);
        if (t - h > kbest) {
            kbest = t - h;
            best = v;
        }
    }
    return best;
}

static int new_frame(sw_engine *e, int tid)
{
    sw_renderer *r = e->r;
    const sw_sync_ops *ops = e->sync.ops;
    void *be = e->sync.be;
    const int P = e->P;
    if (e->need_partition) {
        if (e->cfg.kind == SW_VAR_NEW_SERIALPART ? new_partition_serial(e, tid) : new_partition(e, tid))
            return -1;
        if (tid == 0)
            e->info.partitioned = 1;
        /* one thread clamps the bounds and derives the warp bands; each sets
         * up its own queue */
        if (tid == 0) {
            new_bounds(e);
            book(e, tid, SW_BOOK_BOUNDS, BOOK_RAW_BOUNDS, (size_t)(P + 1) * 4, 0, (uint32_t)(4 * P));
            book(e, tid, SW_BOOK_BOUNDS, BOOK_BOUNDS, (size_t)(P + 1) * 4, 1, (uint32_t)(2 * P));
            book(e, tid, SW_BOOK_BOUNDS, BOOK_WBOUNDS, (size_t)(P + 1) * 4, 1, (uint32_t)(6 * P));
        }
        if (ops->barrier(be, tid))
            return -1;
        queues_from_bounds(e, tid);
        book(e, tid, SW_BOOK_BOUNDS, BOOK_BOUNDS + (size_t)tid * 4, 8, 0, 2);
        book(e, tid, SW_BOOK_BOUNDS, BOOK_WBOUNDS + (size_t)tid * 4, 8, 0, 2);
        book(e, tid, SW_BOOK_QUEUES, qoff(tid, 0), 8, 1, 2);
        book(e, tid, SW_BOOK_WARP_QUEUES, qoff(tid, 0), 8, 1, 2);
        if (ops->barrier(be, tid))
            return -1;
    }
    ops->phase(be, tid, SW_PH_COMPOSITE);
    int rc = injected_failure(e, tid);
    if (rc)
        return rc;
    /* own range, front to back, a quarter of what is left at a time, from
     * OWN_BLOCK to OWN_BLOCK_MAX rows: the compositing loop works on blocks
     * of rows (a block's slice set-up and a voxel scanline decoded for one
     * row serve the next), and thieves still find the far end (natively at
     * P = 2, new over serial with 8 rows at a time: mri-brain-256 1.687 /
     * 1.682, -512 1.856 / 1.816; so: 1.726 / 1.719, 1.964 / 1.939). At
     * least 16, not 8: a P = 32 range (~22 rows) in two claims, not three,
     * leaves less to steal, and a stolen row costs its thief a page per
     * slice on SVM (simulated steady frame, mri-brain-512, P = 32: SVM
     * 143.9 -> 123.5 ms, DASH 783.5 -> 775.4, sim-dsm 35.89 -> 35.73;
     * docs/parallel-variants.md) */
    for (;;) {
        if (ops->lock(be, tid, tid))
            return -1;
        int h = atomic_load_explicit(&e->q[tid].head, memory_order_relaxed);
        int t = atomic_load_explicit(&e->q[tid].tail, memory_order_relaxed);
        int take = SW_MIN(t - h, SW_MIN(OWN_BLOCK_MAX, SW_MAX(OWN_BLOCK, (t - h) / 4)));
        book(e, tid, SW_BOOK_QUEUES, qoff(tid, 0), 8, 0, BOOK_QUEUE_OP);
        if (take > 0) {
            atomic_store_explicit(&e->q[tid].head, h + take, memory_order_relaxed);
            book(e, tid, SW_BOOK_QUEUES, qoff(tid, 0), 4, 1, 1);
        }
        ops->unlock(be, tid, tid);
        if (take <= 0)
            break;
        do_rows(e, tid, h, h + take, 1);
    }
    /* steal chunks from the far end of the range that weighs most */
    if (e->cfg.kind != SW_VAR_NEW_NOSTEAL) {
        const int S = e->steal_chunk;
        for (int v; (v = pick_victim(e, tid)) >= 0;) {
            int t, take = steal_back(e, tid, v, 0, S, &t);
            if (take < 0)
                return -1;
            if (take == 0)
                continue;
            do_rows(e, tid, t - take, t, 1);
            e->work[tid].steals++;
            e->work[tid].steal_rows += (uint64_t)take;
        }
    }
    /* warp: my share of the area outside the footprint (CLEAR_BLOCK final
     * rows in every P * CLEAR_BLOCK), then my band, waiting for rows
     * composited elsewhere */
    ops->phase(be, tid, SW_PH_WARP);
    {
        const int H = r->opts.image_h;
        for (int y = tid * CLEAR_BLOCK; y < H; y += P * CLEAR_BLOCK)
            e->work[tid].cleared += sw_warp_clear_on(r, &e->scratch[tid], y, SW_MIN(H, y + CLEAR_BLOCK));
    }
    /* my band from its front, then (stealing variants) keys from the back
     * of the near band with the most keys left */
    const int ex = sw_warp_snap_rows(r);
    for (int c0, c1, got; (got = warp_claim_own(e, tid, ex, &c0, &c1)) != 0;)
        if (got < 0 || warp_keys(e, tid, c0, c1, ex))
            return -1;
    if (e->cfg.kind != SW_VAR_NEW_NOSTEAL) {
        for (int v; (v = pick_warp_victim(e, tid)) >= 0;) {
            int t, take = steal_back(e, tid, v, 1, WARP_STEAL, &t);
            if (take < 0)
                return -1;
            if (take == 0)
                continue;
            if (warp_keys(e, tid, t - take, t, ex))
                return -1;
            e->work[tid].warp_steals++;
        }
    }
    return 0;
}

static int frame_fn(void *arg, int tid)
{
    sw_engine *e = arg;
    switch (e->cfg.kind) {
    case SW_VAR_SERIAL: return serial_frame(e, tid);
    case SW_VAR_OLD:
    case SW_VAR_OLD_NOSTEAL: return old_frame(e, tid);
    default: return new_frame(e, tid);
    }
}

static int grow_profile(sw_engine *e, int ih, sw_error *err)
{
    if (ih <= e->prof_cap)
        return 0;
    uint64_t *p = sw_calloc((size_t)ih, sizeof *p, err), *c = sw_calloc((size_t)ih, sizeof *c, err);
    if (!p || !c) {
        sw_free(p);
        sw_free(c);
        return -1;
    }
    if (e->prof) {
        memcpy(p, e->prof, (size_t)e->prof_cap * sizeof *p);
        memcpy(c, e->cum, (size_t)e->prof_cap * sizeof *c);   /* thieves weigh by the last partition */
    }
    sw_free(e->prof);
    sw_free(e->cum);
    e->prof = p;
    e->cum = c;
    e->prof_cap = ih;
    return 0;
}

static int dump_profile(const sw_engine *e, sw_error *err)
{
    size_t cap = 64 + (size_t)(e->part_hi - e->part_lo + 1) * 64, len = 0;
    char *buf = sw_malloc(cap, 1, err);
    if (!buf)
        return -1;
    len += (size_t)snprintf(buf + len, cap - len, "row,cost,cumulative,thread\n");
    int t = 0;
    for (int v = e->part_lo; v < e->part_hi; v++) {
        while (t < e->P - 1 && v >= e->raw_bounds[t + 1])
            t++;
        const uint64_t c = e->cum[v] - (v > e->part_lo ? e->cum[v - 1] : 0);
        len += (size_t)snprintf(buf + len, cap - len, "%d,%llu,%llu,%d\n", v, (unsigned long long)c,
                                (unsigned long long)e->cum[v], t);
    }
    int rc = sw_write_file_atomic(e->cfg.dump_profile, buf, len, err);
    sw_free(buf);
    return rc ? sw_error_prefix(err, "--dump-profile") : 0;
}

int sw_engine_render(sw_engine *e, const sw_view *view, sw_error *err)
{
    sw_renderer *r = e->r;
    const sw_sync_ops *ops = e->sync.ops;
    uint64_t t0 = sw_now_ns();
    if (sw_render_begin_frame(r, view, err) != 0)
        return -1;
    const int P = e->P, ih = r->f.ih, rows = r->row_hi - r->row_lo;
    memset(&e->info, 0, sizeof e->info);
    memset(e->work, 0, (size_t)P * sizeof *e->work);
    e->frame_no++;
    /* a completion flag per row, then the serial partition's P */
    if (ops->ensure(e->sync.be, P, ih + P) != 0)
        return sw_error_set(err, "out of memory for %d completion flags", ih + P);
    e->chain_flag = ih;
    e->chunk = e->cfg.chunk > 0 ? e->cfg.chunk : sw_model_chunk_old(ih, P);
    e->steal_chunk = e->cfg.steal_chunk > 0 ? e->cfg.steal_chunk : sw_model_steal_chunk(rows, P);
    e->info.chunk = e->chunk;
    e->info.steal_chunk = e->steal_chunk;
    const sw_variant_kind k = e->cfg.kind;
    if (k == SW_VAR_OLD || k == SW_VAR_OLD_NOSTEAL) {
        int nchunks = (ih + e->chunk - 1) / e->chunk;
        for (int t = 0; t < P; t++) {
            atomic_store_explicit(&e->q[t].head, 0, memory_order_relaxed);
            atomic_store_explicit(&e->q[t].tail, nchunks > t ? (nchunks - t + P - 1) / P : 0,
                                  memory_order_relaxed);
        }
    } else if (is_new(k)) {
        /* a profile or partition of another intermediate image (the
         * principal axis or direction changed) describes other scanlines */
        const int geom = 2 * r->f.c + (r->f.k_step > 0);
        if (e->have_profile && e->prof_geom != geom)
            e->have_profile = 0;
        if (e->have_partition && e->part_geom != geom)
            e->have_partition = e->have_cum = 0;
        e->need_partition = k != SW_VAR_NEW_NOPROFILE && e->have_profile;
        const int equal = !e->need_partition && (!e->have_partition || k == SW_VAR_NEW_NOPROFILE);
        if (equal) {
            /* no profile yet (or never): equal row counts */
            for (int t = 0; t <= P; t++)
                e->raw_bounds[t] = r->row_lo + (int)((int64_t)rows * t / P);
        }
        /* profile every k frames, and a frame that has no partition to go
         * by, so that the next one has */
        e->info.profiled = k != SW_VAR_NEW_NOPROFILE &&
                           (equal || e->frames_done - e->last_profile >= e->profile_k);
        if ((e->info.profiled || e->need_partition) && grow_profile(e, ih, err) != 0)
            return -1;
        if (e->need_partition) {
            e->part_lo = r->row_lo;
            e->part_hi = r->row_hi;
        }
        if (!e->need_partition) {
            new_bounds(e);
            for (int t = 0; t < P; t++)
                queues_from_bounds(e, t);
        }
    }
    e->info.setup_ns = sw_now_ns() - t0;
    int rc = ops->run(e->sync.be, frame_fn, e);
    if (rc != 0) {
        e->frames_done++;
        if (rc == ENOMEM)
            return sw_error_set(err, "a worker ran out of memory; the frame was stopped");
        return sw_error_set(err, "a worker failed (status %d); the frame was stopped", rc);
    }
    if (is_new(k)) {
        const int geom = 2 * r->f.c + (r->f.k_step > 0);
        if (e->need_partition) {
            e->have_profile = 0;
            e->have_partition = e->have_cum = 1;
            e->part_geom = geom;
            if (e->cfg.dump_profile[0] && dump_profile(e, err) != 0)
                return -1;
        }
        if (e->info.profiled) {
            /* the rows' costs were written by the threads that composited them */
            e->prof_lo = r->row_lo;
            e->prof_hi = r->row_hi;
            e->prof_geom = geom;
            e->last_profile = e->frames_done;
            e->have_profile = 1;
        }
    }
    e->info.row_lo = r->row_lo;
    e->info.row_hi = r->row_hi;
    e->info.ih = ih;
    e->info.iw = r->f.iw;
    e->frames_done++;
    e->info.frame_ns = sw_now_ns() - t0;
    return 0;
}
