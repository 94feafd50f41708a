/* The simulated backend of sw_sync (see sim_backend.h). */
#include "sim_backend.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

struct sim_backend {
    sim_machine m;
    sim_ctx *cache;
    sim_sched *sched;
    int n;
    sim_trace trace[SIM_MAX_PROCS];
    sim_addr_map map;
    const sw_renderer *r;       /* whose buffers the map covers (attach) */
    sim_barrier bar;
    sim_lock *locks;
    int nlocks;
    sim_flag *flags;
    uint32_t *fval;             /* the value each flag holds */
    int nflags;
    int aborted;
    sw_team_fn fn;
    void *arg;
    int status[SIM_MAX_PROCS];
    sw_thread_times times[SIM_MAX_PROCS];
    sim_sched_times total[SIM_MAX_PROCS];
    uint64_t cycles, last_cycles;
    int runs;
    double cost_voxel, cost_run, cost_skipped, cost_warped;
    sw_composite_fn traced_composite;  /* the traced kernel the busy wrapper runs */
    sw_error err;
};

/* The engine's bookkeeping regions (sw_sync.h, book) at fixed simulated
 * addresses, one 2^40-byte range each, above the renderer's buffers
 * (sim_kernels.h: (i + 1) << SIM_SEG_SHIFT for i < SIM_MAX_REGIONS) and below the sync
 * objects. */
#define BOOK_BASE ((uintptr_t)1 << 52)
#define BOOK_REGION(g) (BOOK_BASE + ((uintptr_t)(g) << 40))
_Static_assert(((uint64_t)(SIM_MAX_REGIONS + 1) << SIM_SEG_SHIFT) <= BOOK_BASE, "renderer regions run into the book's");

double sim_cycles_to_s(const sim_machine *m, uint64_t cycles)
{
    return (double)cycles / (m->clock_mhz * 1e6);
}

static uint64_t cyc_ns(const sim_backend *b, uint64_t cycles)
{
    return (uint64_t)llround((double)cycles * 1e3 / b->m.clock_mhz);
}

static void worker(void *arg, int proc)
{
    sim_backend *b = arg;
    sim_sched_set_phase(b->sched, SIM_PHASE_COMPOSITE);   /* as the native team starts */
    int rc = b->fn(b->arg, proc);
    b->status[proc] = rc;
    if (rc)
        b->aborted = 1;
}

static int be_run(void *be, sw_team_fn fn, void *arg)
{
    sim_backend *b = be;
    b->fn = fn;
    b->arg = arg;
    b->aborted = 0;
    b->err.msg[0] = '\0';
    memset(b->status, 0, sizeof b->status);
    /* A row's flag holds the frame number natively, so it needs no reset
     * between frames; here the simulated flag's "set" state is cleared
     * outside simulated time for the same effect (no references charged). */
    for (int i = 0; i < b->nflags; i++) {
        b->flags[i].set = 0;
        b->flags[i].head = b->flags[i].tail = -1;
    }
    b->bar.arrived = 0;
    b->bar.head = b->bar.tail = -1;
    for (int i = 0; i < b->nlocks; i++) {
        b->locks[i].held = 0;
        b->locks[i].holder = b->locks[i].head = b->locks[i].tail = -1;
        b->locks[i].free_time = 0;
    }
    sim_contention_reset(b->cache);
    if (b->r)
        sim_addr_map_renderer(&b->map, b->r);   /* buffers may have grown in begin_frame */
    int rc = sim_sched_run(b->sched, b->n, worker, b, &b->err);
    for (int p = 0; p < b->n; p++) {
        sim_sched_times t;
        sim_sched_times_get(b->sched, p, &t);
        sw_thread_times *o = &b->times[p];
        memset(o, 0, sizeof *o);
        for (int ph = 0; ph < SIM_NPHASES; ph++) {
            uint64_t waits = 0;
            for (int k = 0; k < SIM_WAIT_IDLE; k++)
                waits += t.wait[ph][k];
            /* phases the variants never declare (sync, other) count as composite,
             * the phase a native worker starts in */
            int sp = ph < SW_PH_COUNT ? ph : SW_PH_COMPOSITE;
            o->phase_ns[sp] += cyc_ns(b, t.busy[ph] + t.stall[ph] + waits);
            for (int k = 0; k < SIM_WAIT_IDLE; k++)
                o->wait_ns[sp][k] += cyc_ns(b, t.wait[ph][k]);
            o->idle_ns += cyc_ns(b, t.wait[ph][SIM_WAIT_IDLE]);
            sim_sched_times *tot = &b->total[p];
            tot->busy[ph] += t.busy[ph];
            tot->stall[ph] += t.stall[ph];
            for (int k = 0; k < SIM_NWAITS; k++)
                tot->wait[ph][k] += t.wait[ph][k];
        }
        b->total[p].end_clock += t.end_clock;
    }
    b->last_cycles = sim_sched_makespan(b->sched);
    b->cycles += b->last_cycles;
    b->runs++;
    for (int p = 0; p < b->n; p++)
        if (b->status[p])
            return b->status[p];
    if (rc)
        return -1;
    /* every hooked reference must have landed in a buffer of the map */
    uint64_t unmapped = 0;
    for (int p = 0; p < b->n; p++) {
        unmapped += b->trace[p].unmapped;
        b->trace[p].unmapped = 0;
    }
    if (b->map.overflow)
        return sw_error_set(&b->err, "simulator: the renderer lists more than %d buffers (sw_renderer_buffers): "
                                     "more than the address map holds", SIM_MAX_REGIONS);
    if (unmapped)
        return sw_error_set(&b->err, "simulator: %llu hooked references outside the renderer's buffers: a buffer "
                                     "the kernels use is missing from sw_renderer_buffers (kernels/sw_render.c)",
                            (unsigned long long)unmapped);
    return 0;
}

static int be_barrier(void *be, int tid)
{
    sim_backend *b = be;
    (void)tid;
    if (b->aborted)
        return -1;
    sim_barrier_wait(b->sched, &b->bar);
    return b->aborted ? -1 : 0;
}

static int be_lock(void *be, int tid, int id)
{
    sim_backend *b = be;
    (void)tid;
    if (b->aborted)
        return -1;
    sim_lock_acquire(b->sched, &b->locks[id]);
    return 0;
}

static void be_unlock(void *be, int tid, int id)
{
    sim_backend *b = be;
    (void)tid;
    sim_lock_release(b->sched, &b->locks[id]);
}

static void be_flag_set(void *be, int tid, int idx, uint32_t value)
{
    sim_backend *b = be;
    (void)tid;
    b->fval[idx] = value;
    sim_flag_set(b->sched, &b->flags[idx]);
}

static int be_flag_wait(void *be, int tid, int idx, uint32_t value)
{
    sim_backend *b = be;
    (void)tid;
    if (b->aborted)
        return -1;
    sim_flag_wait(b->sched, &b->flags[idx]);
    return b->aborted || b->fval[idx] != value ? -1 : 0;
}

static uint32_t be_flag_get(void *be, int tid, int idx)
{
    sim_backend *b = be;
    (void)tid;
    sim_flag_poll(b->sched, &b->flags[idx]);   /* a read (line machines) or a query (page machines) */
    return b->fval[idx];
}

static void be_phase(void *be, int tid, sw_phase ph)
{
    sim_backend *b = be;
    (void)tid;
    sim_sched_set_phase(b->sched, (sim_phase)ph);
}

static void be_abort(void *be, int tid)
{
    (void)tid;
    ((sim_backend *)be)->aborted = 1;
}

static int be_ensure(void *be, int nlocks, int nflags)
{
    sim_backend *b = be;
    if (nlocks > b->nlocks) {
        sim_lock *l = sw_calloc((size_t)nlocks, sizeof *l, NULL);
        if (!l)
            return -1;
        if (b->locks)
            memcpy(l, b->locks, (size_t)b->nlocks * sizeof *l);
        for (int i = b->nlocks; i < nlocks; i++)
            sim_lock_init(b->sched, &l[i]);
        sw_free(b->locks);
        b->locks = l;
        b->nlocks = nlocks;
    }
    if (nflags > b->nflags) {
        /* existing flags keep their simulated addresses (and cached lines) */
        sim_flag *f = sw_calloc((size_t)nflags, sizeof *f, NULL);
        uint32_t *v = sw_calloc((size_t)nflags, sizeof *v, NULL);
        if (!f || !v) {
            sw_free(f);
            sw_free(v);
            return -1;
        }
        if (b->flags) {
            memcpy(f, b->flags, (size_t)b->nflags * sizeof *f);
            memcpy(v, b->fval, (size_t)b->nflags * sizeof *v);
        }
        for (int i = b->nflags; i < nflags; i++)
            sim_flag_init(b->sched, &f[i]);
        sw_free(b->flags);
        sw_free(b->fval);
        b->flags = f;
        b->fval = v;
        b->nflags = nflags;
    }
    return 0;
}

static const sw_thread_times *be_times(void *be, int tid)
{
    return &((sim_backend *)be)->times[tid];
}

static int be_nthreads(void *be)
{
    return ((sim_backend *)be)->n;
}

/* Busy cycles of rows [v0, v1) from their work counts (sim_backend.h). */
static double rows_busy(const sim_backend *b, const sw_renderer *r, int v0, int v1)
{
    uint64_t px = 0, runs = 0, sk = 0;
    for (int v = v0; v < v1; v++) {
        px += r->work[v].pixels;
        runs += r->work[v].runs;
        sk += r->work[v].skipped;
    }
    return b->cost_voxel * (double)px + b->cost_run * (double)runs + b->cost_skipped * (double)sk;
}

/* The compositing of rows [v0, v1) with its busy time spread over its
 * references (sim_kernels.h): once counting the hooked references, once
 * traced with the rows' busy cycles divided among them. Both passes compute
 * the same rows from the same inputs (a row depends only on the view and the
 * volume), and the counting pass makes no simulator call, so no other
 * processor runs between the two. */
static void busy_block(const sim_backend *b, sim_trace *t, sw_renderer *r, sw_scratch *s, int v0, int v1)
{
    t->counting = 1;
    t->refs = 0;
    b->traced_composite(r, s, v0, v1);
    t->counting = 0;
    const double busy = rows_busy(b, r, v0, v1);
    if (t->refs == 0) {
        b->traced_composite(r, s, v0, v1);
        sim_trace_busy(t, busy);
        return;
    }
    t->busy_per_ref = busy / (double)t->refs;
    b->traced_composite(r, s, v0, v1);
    t->busy_per_ref = 0;
}

/* Block by block of the compositing loop (sim_kernels.h), so each block's
 * busy time is its own rows'. */
static void busy_composite(sw_renderer *r, sw_scratch *s, int v0, int v1)
{
    sim_trace *t = s->trace;
    const sim_backend *b = t->owner;
    const int B = sim_composite_row_block > 0 ? sim_composite_row_block : 1;
    for (int v = v0; v < v1; v += B)
        busy_block(b, t, r, s, v, SW_MIN(v1, v + B));
}

/* The engine reports its kernels' work; here busy time is charged inside
 * the traced kernels as they run, so the report is not needed. */
static void be_work(void *be, int tid, const sw_work_count *w)
{
    (void)be;
    (void)tid;
    (void)w;
}

/* The engine's bookkeeping: its instructions as busy cycles (one a cycle:
 * the machines' busy costs are for 1-CPI processors) and its reference
 * through the cache, charged to the running phase; task-queue references
 * are counted under the sync phase with the locks that guard them. */
static void be_book(void *be, int tid, sw_book_region g, size_t off, size_t bytes, int is_write,
                    uint32_t instructions)
{
    sim_backend *b = be;
    (void)tid;
    if (instructions)
        sim_sched_advance(b->sched, instructions);
    if (!bytes)
        return;
    const int me = sim_sched_self(b->sched);
    const sim_phase ph = sim_get_phase(b->cache, me);
    const int queue = g == SW_BOOK_QUEUES || g == SW_BOOK_WARP_QUEUES;
    if (queue)
        sim_set_phase(b->cache, me, SIM_PHASE_SYNC);
    sim_sched_access(b->sched, BOOK_REGION(g) + off, (uint32_t)bytes, is_write);
    if (queue)
        sim_set_phase(b->cache, me, ph);
}

static const sw_sync_ops sim_ops = {
    .run = be_run,
    .barrier = be_barrier,
    .lock = be_lock,
    .unlock = be_unlock,
    .flag_set = be_flag_set,
    .flag_wait = be_flag_wait,
    .flag_get = be_flag_get,
    .phase = be_phase,
    .abort = be_abort,
    .ensure = be_ensure,
    .times = be_times,
    .nthreads = be_nthreads,
    .work = be_work,
    .book = be_book,
};

sim_backend *sim_backend_create(const sim_machine *m, int nprocs, const sim_view_spec *views, int nviews,
                                const sim_sched_config *cfg, sw_error *err)
{
    sim_backend *b = sw_calloc(1, sizeof *b, err);
    if (!b)
        return NULL;
    b->m = *m;
    b->n = nprocs;
    b->cache = sim_create(m, nprocs, views, nviews, err);
    if (!b->cache)
        goto fail;
    b->sched = sim_sched_create(b->cache, cfg, err);
    if (!b->sched)
        goto fail;
    for (int p = 0; p < nprocs; p++) {
        b->trace[p].sched = b->sched;
        b->trace[p].map = &b->map;
        b->trace[p].proc = p;
        b->trace[p].warp_cycles = m->busy.pixel_warped;
        b->trace[p].owner = b;
    }
    sim_barrier_init(b->sched, &b->bar, nprocs);
    b->cost_voxel = m->busy.voxel;
    b->cost_run = m->busy.run;
    b->cost_skipped = m->busy.pixel_skipped;
    b->cost_warped = m->busy.pixel_warped;
    if (be_ensure(b, nprocs, 1024) != 0) {
        sw_error_set(err, "out of memory for the simulated locks and flags");
        goto fail;
    }
    return b;
fail:
    sim_backend_destroy(b);
    return NULL;
}

void sim_backend_destroy(sim_backend *b)
{
    if (!b)
        return;
    sim_sched_destroy(b->sched);
    sim_destroy(b->cache);
    sw_free(b->locks);
    sw_free(b->flags);
    sw_free(b->fval);
    sw_free(b);
}

sw_sync sim_backend_sync(sim_backend *b)
{
    sw_sync s = { &sim_ops, b };
    return s;
}

void sim_backend_attach(sim_backend *b, sw_engine *e, sw_renderer *r)
{
    sim_kernels_install(r);
    b->traced_composite = r->composite;
    r->composite = busy_composite;
    b->r = r;
    for (int p = 0; p < b->n; p++)
        sw_engine_scratch(e, p)->trace = &b->trace[p];
}

sim_ctx *sim_backend_cache(sim_backend *b) { return b->cache; }
sim_sched *sim_backend_sched(sim_backend *b) { return b->sched; }
const sim_machine *sim_backend_machine(const sim_backend *b) { return &b->m; }
int sim_backend_nprocs(const sim_backend *b) { return b->n; }
void sim_backend_totals(const sim_backend *b, int proc, sim_sched_times *out) { *out = b->total[proc]; }
uint64_t sim_backend_cycles(const sim_backend *b) { return b->cycles; }
uint64_t sim_backend_last_cycles(const sim_backend *b) { return b->last_cycles; }
int sim_backend_runs(const sim_backend *b) { return b->runs; }
const char *sim_backend_error(const sim_backend *b) { return b->err.msg; }

const char *sim_backend_segment_name(const sim_backend *b, int g, char *buf, size_t n)
{
    if (g == SIM_SEGS - 1) {
        snprintf(buf, n, "engine");
        return buf;
    }
    const int i = g - 1;
    if (i < 0 || i >= b->map.n) {
        snprintf(buf, n, "%s", "");
        return buf;
    }
    const char *name = b->map.r[i].name;
    int k = 0, same = 0;
    for (int j = 0; j < b->map.n; j++)
        if (strcmp(b->map.r[j].name, name) == 0) {
            same++;
            k += j < i;
        }
    if (same > 1)
        snprintf(buf, n, "%s[%d]", name, k);
    else
        snprintf(buf, n, "%s", name);
    return buf;
}
