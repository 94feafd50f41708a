/*
 * sim_sched — coroutines on ucontext, picked by smallest simulated clock.
 * See sim_sched.h for the design and the synchronization semantics.
 */
#include "sim_sched.h"

#include <stdio.h>
#include <string.h>
#include <ucontext.h>

/* Sync objects live above any user-space address of a 64-bit host. */
#define SYNC_BASE ((uintptr_t)1 << 56)

enum { P_RUN, P_BLOCKED, P_DONE };

typedef struct vproc {
    ucontext_t uc;
    void *stack;
    int state, next;            /* next: FIFO link while blocked */
    int wait_kind;
    uint64_t wait_start;
    sim_phase phase;
} vproc;

struct sim_sched {
    sim_ctx *cache;
    uint64_t quantum;
    size_t stack_bytes;
    uint32_t sync_cycles;
    uintptr_t next_sync, sync_stride;

    int nprocs, current;
    uint64_t limit;
    uint64_t clock[SIM_MAX_PROCS];
    vproc p[SIM_MAX_PROCS];
    sim_sched_times t[SIM_MAX_PROCS];
    ucontext_t main;
    void (*fn)(void *, int);
    void *arg;
    void (*trace)(void *, int, uint64_t);
    void *trace_arg;
};

static const char *const wait_names[SIM_NWAITS] = { "barrier", "lock", "flag", "idle" };
const char *sim_wait_name(sim_wait_kind k) { return (unsigned)k < SIM_NWAITS ? wait_names[k] : "?"; }

sim_sched *sim_sched_create(sim_ctx *cache, const sim_sched_config *cfg, sw_error *err)
{
    sim_sched *s = sw_calloc(1, sizeof *s, err);
    if (!s)
        return NULL;
    s->cache = cache;
    s->quantum = cfg && cfg->quantum ? cfg->quantum : 1000;
    s->stack_bytes = cfg && cfg->stack_bytes ? cfg->stack_bytes : (size_t)1 << 20;
    s->sync_cycles = cfg && cfg->sync_cycles ? cfg->sync_cycles : 1;
    s->sync_stride = 256;
    if (cache) {
        const sim_machine *m = sim_get_machine(cache);
        uint32_t unit = m->coherence == SIM_COHERENCE_PAGE ? m->page_size : m->level[m->nlevels - 1].line;
        if (unit > s->sync_stride)
            s->sync_stride = unit;
        sim_bind_clocks(cache, s->clock);
    }
    s->next_sync = SYNC_BASE;
    s->current = -1;
    return s;
}

void sim_sched_destroy(sim_sched *s)
{
    if (!s)
        return;
    for (int i = 0; i < SIM_MAX_PROCS; i++)
        sw_free(s->p[i].stack);
    sw_free(s);
}

void sim_sched_set_trace(sim_sched *s, void (*fn)(void *, int, uint64_t), void *arg)
{
    s->trace = fn;
    s->trace_arg = arg;
}

int sim_sched_self(const sim_sched *s) { return s->current; }
uint64_t sim_sched_clock(const sim_sched *s, int proc) { return s->clock[proc]; }

static void yield(sim_sched *s)
{
    swapcontext(&s->p[s->current].uc, &s->main);
}

void sim_sched_advance(sim_sched *s, uint64_t cycles)
{
    int me = s->current;
    s->clock[me] += cycles;
    s->t[me].busy[s->p[me].phase] += cycles;
    if (s->clock[me] > s->limit)
        yield(s);
}

static void charge_stall(sim_sched *s, uint64_t cycles)
{
    int me = s->current;
    s->clock[me] += cycles;
    s->t[me].stall[s->p[me].phase] += cycles;
    if (s->clock[me] > s->limit)
        yield(s);
}

uint32_t sim_sched_access(sim_sched *s, uintptr_t addr, uint32_t bytes, int is_write)
{
    uint32_t lat = s->cache ? sim_access(s->cache, s->current, addr, bytes, is_write) : 0;
    if (lat)
        charge_stall(s, lat);
    return lat;
}

void sim_sched_set_phase(sim_sched *s, sim_phase phase)
{
    if ((unsigned)phase >= SIM_NPHASES)
        return;
    s->p[s->current].phase = phase;
    if (s->cache)
        sim_set_phase(s->cache, s->current, phase);
}

/* A reference to a sync object's line, charged to phase sync. */
static void sync_access(sim_sched *s, uintptr_t addr, int is_write)
{
    int me = s->current;
    if (!s->cache) {
        charge_stall(s, s->sync_cycles);
        return;
    }
    sim_phase old = sim_get_phase(s->cache, me);
    sim_set_phase(s->cache, me, SIM_PHASE_SYNC);
    uint32_t lat = sim_access(s->cache, me, addr, 8, is_write);
    sim_set_phase(s->cache, me, old);
    if (lat)
        charge_stall(s, lat);
}

static uintptr_t sync_addr(sim_sched *s)
{
    uintptr_t a = s->next_sync;
    s->next_sync += s->sync_stride;
    return a;
}

/* ---- blocking ---- */

static void enqueue(sim_sched *s, int *head, int *tail, int who)
{
    s->p[who].next = -1;
    if (*tail >= 0) s->p[*tail].next = who; else *head = who;
    *tail = who;
}

static int dequeue(sim_sched *s, int *head, int *tail)
{
    int who = *head;
    if (who >= 0) {
        *head = s->p[who].next;
        if (*head < 0)
            *tail = -1;
    }
    return who;
}

static void block(sim_sched *s, int kind)
{
    vproc *v = &s->p[s->current];
    v->state = P_BLOCKED;
    v->wait_kind = kind;
    v->wait_start = s->clock[s->current];
    yield(s);
}

/* Moves a processor's clock forward to `t` (a release it had to wait for). */
static void wait_until(sim_sched *s, int who, uint64_t t, int kind)
{
    if (s->clock[who] < t) {
        s->t[who].wait[s->p[who].phase][kind] += t - s->clock[who];
        s->clock[who] = t;
    }
}

static void wake(sim_sched *s, int who, uint64_t t)
{
    vproc *v = &s->p[who];
    v->state = P_RUN;
    wait_until(s, who, t, v->wait_kind);
    /* The woken processor may now be the one furthest behind. */
    if (s->clock[who] + s->quantum < s->limit)
        s->limit = s->clock[who] + s->quantum;
}

void sim_barrier_init(sim_sched *s, sim_barrier *b, int count)
{
    memset(b, 0, sizeof *b);
    b->addr = sync_addr(s);
    b->count = count;
    b->head = b->tail = -1;
}

void sim_barrier_wait(sim_sched *s, sim_barrier *b)
{
    sync_access(s, b->addr, 1);                 /* fetch-and-increment of the count */
    if (++b->arrived < b->count) {
        enqueue(s, &b->head, &b->tail, s->current);
        block(s, SIM_WAIT_BARRIER);
        sync_access(s, b->addr, 0);             /* the spin read that sees the release */
        return;
    }
    b->arrived = 0;
    b->generation++;
    uint64_t t = s->clock[s->current];
    for (int w; (w = dequeue(s, &b->head, &b->tail)) >= 0;)
        wake(s, w, t);
}

void sim_lock_init(sim_sched *s, sim_lock *l)
{
    memset(l, 0, sizeof *l);
    l->addr = sync_addr(s);
    l->holder = l->head = l->tail = -1;
}

void sim_lock_acquire(sim_sched *s, sim_lock *l)
{
    int me = s->current;
    sync_access(s, l->addr, 1);                 /* test-and-set */
    if (!l->held) {
        l->held = 1;
        l->holder = me;
        wait_until(s, me, l->free_time, SIM_WAIT_LOCK);
        return;
    }
    enqueue(s, &l->head, &l->tail, me);
    block(s, SIM_WAIT_LOCK);                    /* the releaser hands the lock over */
    sync_access(s, l->addr, 1);
}

void sim_lock_release(sim_sched *s, sim_lock *l)
{
    int me = s->current;
    sync_access(s, l->addr, 1);
    int next = dequeue(s, &l->head, &l->tail);
    l->free_time = s->clock[me];
    if (next >= 0) {
        l->holder = next;
        wake(s, next, s->clock[me]);
    } else {
        l->held = 0;
        l->holder = -1;
    }
}

void sim_flag_init(sim_sched *s, sim_flag *f)
{
    memset(f, 0, sizeof *f);
    f->addr = sync_addr(s);
    f->head = f->tail = -1;
}

void sim_flag_set(sim_sched *s, sim_flag *f)
{
    sync_access(s, f->addr, 1);
    f->set = 1;
    f->set_time = s->clock[s->current];
    for (int w; (w = dequeue(s, &f->head, &f->tail)) >= 0;)
        wake(s, w, f->set_time);
}

void sim_flag_wait(sim_sched *s, sim_flag *f)
{
    int me = s->current;
    sync_access(s, f->addr, 0);
    if (f->set) {
        wait_until(s, me, f->set_time, SIM_WAIT_FLAG);
        return;
    }
    enqueue(s, &f->head, &f->tail, me);
    block(s, SIM_WAIT_FLAG);
    sync_access(s, f->addr, 0);
}

void sim_flag_reset(sim_sched *s, sim_flag *f)
{
    sync_access(s, f->addr, 1);
    f->set = 0;
}

void sim_atomic_init(sim_sched *s, sim_atomic *a, uint64_t value)
{
    a->addr = sync_addr(s);
    a->value = value;
}

uint64_t sim_fetch_add(sim_sched *s, sim_atomic *a, uint64_t delta)
{
    sync_access(s, a->addr, 1);
    uint64_t old = a->value;
    a->value += delta;
    return old;
}

/* ---- the run loop ---- */

static void trampoline(unsigned hi, unsigned lo)
{
    sim_sched *s = (sim_sched *)(((uintptr_t)hi << 32) | (uintptr_t)lo);
    int me = s->current;
    s->fn(s->arg, me);
    s->p[me].state = P_DONE;
    s->t[me].end_clock = s->clock[me];
    /* Returning resumes uc_link: the scheduler. */
}

int sim_sched_run(sim_sched *s, int nprocs, void (*fn)(void *, int), void *arg, sw_error *err)
{
    if (nprocs < 1 || nprocs > SIM_MAX_PROCS)
        return sw_error_usage(err, "%d virtual processors: the scheduler runs 1 to %d", nprocs, SIM_MAX_PROCS);
    if (s->cache && nprocs > sim_nprocs(s->cache))
        return sw_error_usage(err, "%d virtual processors on a cache context made for %d", nprocs, sim_nprocs(s->cache));
    s->nprocs = nprocs;
    s->fn = fn;
    s->arg = arg;
    memset(s->clock, 0, sizeof s->clock);
    memset(s->t, 0, sizeof s->t);
    uintptr_t sp = (uintptr_t)s;
    for (int i = 0; i < nprocs; i++) {
        vproc *v = &s->p[i];
        if (!v->stack && !(v->stack = sw_malloc(1, s->stack_bytes, err)))
            return sw_error_prefix(err, "virtual processor %d stack", i);
        if (getcontext(&v->uc))
            return sw_error_set(err, "getcontext failed for virtual processor %d", i);
        v->uc.uc_stack.ss_sp = v->stack;
        v->uc.uc_stack.ss_size = s->stack_bytes;
        v->uc.uc_link = &s->main;
        v->state = P_RUN;
        v->next = -1;
        v->phase = SIM_PHASE_OTHER;
        if (s->cache)
            sim_set_phase(s->cache, i, SIM_PHASE_OTHER);
        makecontext(&v->uc, (void (*)(void))trampoline, 2, (unsigned)(sp >> 32), (unsigned)(sp & 0xffffffffu));
    }
    for (;;) {
        int pick = -1, live = 0;
        for (int i = 0; i < nprocs; i++) {
            if (s->p[i].state == P_DONE)
                continue;
            live++;
            if (s->p[i].state == P_RUN && (pick < 0 || s->clock[i] < s->clock[pick]))
                pick = i;
        }
        if (!live)
            break;
        if (pick < 0) {
            char who[512] = "";
            size_t n = 0;
            for (int i = 0; i < nprocs && n < sizeof who - 16; i++)
                if (s->p[i].state == P_BLOCKED)
                    n += (size_t)snprintf(who + n, sizeof who - n, "%s%d (%s)", n ? ", " : "", i,
                                          sim_wait_name((sim_wait_kind)s->p[i].wait_kind));
            s->current = -1;
            return sw_error_set(err, "deadlock: every live virtual processor is blocked: %s", who);
        }
        uint64_t other = UINT64_MAX;
        for (int i = 0; i < nprocs; i++)
            if (i != pick && s->p[i].state == P_RUN && s->clock[i] < other)
                other = s->clock[i];
        s->limit = other == UINT64_MAX ? UINT64_MAX : other + s->quantum;
        s->current = pick;
        if (s->trace)
            s->trace(s->trace_arg, pick, s->clock[pick]);
        swapcontext(&s->main, &s->p[pick].uc);
    }
    s->current = -1;
    uint64_t end = sim_sched_makespan(s);
    for (int i = 0; i < nprocs; i++)
        s->t[i].wait[s->p[i].phase][SIM_WAIT_IDLE] += end - s->t[i].end_clock;
    return 0;
}

void sim_sched_times_get(const sim_sched *s, int proc, sim_sched_times *out)
{
    *out = s->t[proc];
}

uint64_t sim_sched_makespan(const sim_sched *s)
{
    uint64_t end = 0;
    for (int i = 0; i < s->nprocs; i++)
        if (s->t[i].end_clock > end)
            end = s->t[i].end_clock;
    return end;
}
