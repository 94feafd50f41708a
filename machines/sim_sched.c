/*
 * sim_sched — coroutines on ucontext, picked by smallest simulated clock.
 * See sim_sched.h for the design and the synchronization semantics.
 */
#include "sim_sched.h"

#include <stdio.h>
#include <string.h>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SIM_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SIM_SANITIZED 1
#endif
#if defined(__x86_64__) && defined(__ELF__) && !defined(SIM_SANITIZED)
#define FAST_SWITCH 1
#else
#define FAST_SWITCH 0
#include <ucontext.h>
#endif

/* Sync objects live above any user-space address of a 64-bit host (47-bit
 * virtual addresses; the renderer's regions are mapped below 2^42). */
#define SYNC_BASE ((uintptr_t)1 << 47)

enum { P_RUN, P_BLOCKED, P_DONE };

#if FAST_SWITCH
/* Saves the callee-saved registers and the FP control words of the running
 * context on its stack, stores its stack pointer in *save and resumes the
 * context whose stack pointer is `load`. A new context's stack is built by
 * stack_init to "return" into switch_entry, which calls r13(r12). */
void sim_sched_switch_(void **save, void *load) __attribute__((visibility("hidden")));
void sim_sched_entry_(void) __attribute__((visibility("hidden")));
__asm__(".text\n"
        ".p2align 4\n"
        ".globl sim_sched_switch_\n"
        ".hidden sim_sched_switch_\n"
        ".type sim_sched_switch_,@function\n"
        "sim_sched_switch_:\n"
        "  pushq %rbp\n  pushq %rbx\n  pushq %r12\n  pushq %r13\n  pushq %r14\n  pushq %r15\n"
        "  subq $8, %rsp\n  stmxcsr (%rsp)\n  fnstcw 4(%rsp)\n"
        "  movq %rsp, (%rdi)\n  movq %rsi, %rsp\n"
        "  ldmxcsr (%rsp)\n  fldcw 4(%rsp)\n  addq $8, %rsp\n"
        "  popq %r15\n  popq %r14\n  popq %r13\n  popq %r12\n  popq %rbx\n  popq %rbp\n"
        "  ret\n"
        ".size sim_sched_switch_, .-sim_sched_switch_\n"
        ".globl sim_sched_entry_\n"
        ".hidden sim_sched_entry_\n"
        ".type sim_sched_entry_,@function\n"
        "sim_sched_entry_:\n"
        "  movq %r12, %rdi\n  callq *%r13\n  ud2\n"
        ".size sim_sched_entry_, .-sim_sched_entry_\n");
#endif

typedef struct vproc {
#if FAST_SWITCH
    void *sp;
#else
    ucontext_t uc;
#endif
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
#if FAST_SWITCH
    void *main_sp;
#else
    ucontext_t main;
#endif
    int hlrc;                   /* the cache is a page machine: sync by messages */
    uint32_t local;             /* cycles of a message inside a node */
    uint32_t start_vc[SIM_MAX_PROCS];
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
        s->hlrc = sim_is_hlrc(cache);
        s->local = m->lat.local;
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
#if FAST_SWITCH
    sim_sched_switch_(&s->p[s->current].sp, s->main_sp);
#else
    swapcontext(&s->p[s->current].uc, &s->main);
#endif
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

/* ---- page machines: synchronization by messages ---- */

/* The node a sync object's manager lives on: its number modulo the nodes. */
static int sync_home(const sim_sched *s, uintptr_t addr)
{
    return (int)(((addr - SYNC_BASE) / s->sync_stride) % (uintptr_t)sim_nnodes(s->cache));
}

static int my_node(const sim_sched *s) { return sim_node_of(s->cache, s->current); }

/* Protocol time at a sync point, charged as a wait of `kind`. */
static void charge_wait(sim_sched *s, uint64_t cycles, int kind)
{
    int me = s->current;
    if (!cycles)
        return;
    s->clock[me] += cycles;
    s->t[me].wait[s->p[me].phase][kind] += cycles;
    if (s->clock[me] > s->limit)
        yield(s);
}

static uint64_t msg(sim_sched *s, int from, int to, uint64_t t)
{
    return from == to ? t + s->local : sim_message(s->cache, s->current, from, to, 0, t);
}

/* A release: the diffs' time is memory stall of the releaser. */
static void hlrc_release(sim_sched *s)
{
    int me = s->current;
    uint64_t d = sim_release(s->cache, me, s->clock[me]);
    if (d)
        charge_stall(s, d);
}

static void hlrc_acquire(sim_sched *s, const uint32_t *vc, int kind)
{
    int me = s->current;
    charge_wait(s, sim_acquire(s->cache, me, vc, s->clock[me]), kind);
}

static void vc_max(uint32_t *acc, const uint32_t *vc, int n)
{
    for (int i = 0; i < n; i++)
        if (vc[i] > acc[i])
            acc[i] = vc[i];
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

static void barrier_wait_hlrc(sim_sched *s, sim_barrier *b)
{
    int me = s->current, n = sim_nprocs(s->cache);
    hlrc_release(s);
    uint32_t vc[SIM_MAX_PROCS];
    sim_vector_time(s->cache, me, vc);
    vc_max(b->vc_acc, vc, n);
    uint64_t at = msg(s, my_node(s), 0, s->clock[me]);   /* the arrival, to the manager (node 0) */
    if (at > b->last_arrival)
        b->last_arrival = at;
    if (++b->arrived < b->count) {
        enqueue(s, &b->head, &b->tail, me);
        block(s, SIM_WAIT_BARRIER);
        hlrc_acquire(s, b->vc_done, SIM_WAIT_BARRIER);
        return;
    }
    b->arrived = 0;
    b->generation++;
    memcpy(b->vc_done, b->vc_acc, sizeof b->vc_done);
    memset(b->vc_acc, 0, sizeof b->vc_acc);
    uint64_t t = b->last_arrival, leave[SIM_MAX_PROCS];
    b->last_arrival = 0;
    /* one release message to each node, one after another from the manager */
    for (int nd = 0; nd < sim_nnodes(s->cache); nd++)
        leave[nd] = msg(s, 0, nd, t);
    for (int w; (w = dequeue(s, &b->head, &b->tail)) >= 0;)
        wake(s, w, leave[sim_node_of(s->cache, w)]);
    wait_until(s, me, leave[my_node(s)], SIM_WAIT_BARRIER);
    hlrc_acquire(s, b->vc_done, SIM_WAIT_BARRIER);
}

void sim_barrier_wait(sim_sched *s, sim_barrier *b)
{
    if (s->hlrc) {
        barrier_wait_hlrc(s, b);
        return;
    }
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
    l->last_node = -1;
    l->manager = s->hlrc ? sync_home(s, l->addr) : 0;
}

static void lock_acquire_hlrc(sim_sched *s, sim_lock *l)
{
    int me = s->current, nd = my_node(s);
    if (!l->held) {
        l->held = 1;
        l->holder = me;
        int owner = l->last_node >= 0 ? l->last_node : l->manager;
        uint64_t t = s->clock[me];
        if (owner == nd) {
            t = (t > l->free_time ? t : l->free_time) + s->local;
        } else {
            t = msg(s, nd, l->manager, t);      /* request to the manager */
            t = msg(s, l->manager, owner, t);   /* forwarded to the last holder */
            if (t < l->free_time)
                t = l->free_time;
            t = msg(s, owner, nd, t);           /* the grant, with the write notices */
        }
        wait_until(s, me, t, SIM_WAIT_LOCK);
    } else {
        enqueue(s, &l->head, &l->tail, me);
        block(s, SIM_WAIT_LOCK);                /* the releaser's grant arrives */
    }
    hlrc_acquire(s, l->vc, SIM_WAIT_LOCK);
}

static void lock_release_hlrc(sim_sched *s, sim_lock *l)
{
    int me = s->current, nd = my_node(s);
    hlrc_release(s);
    sim_vector_time(s->cache, me, l->vc);
    l->last_node = nd;
    l->free_time = s->clock[me];
    int next = dequeue(s, &l->head, &l->tail);
    if (next >= 0) {
        l->holder = next;
        wake(s, next, msg(s, nd, sim_node_of(s->cache, next), s->clock[me]));
    } else {
        l->held = 0;
        l->holder = -1;
    }
}

void sim_lock_acquire(sim_sched *s, sim_lock *l)
{
    int me = s->current;
    if (s->hlrc) {
        lock_acquire_hlrc(s, l);
        return;
    }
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
    if (s->hlrc) {
        lock_release_hlrc(s, l);
        return;
    }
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
    f->node = s->hlrc ? sync_home(s, f->addr) : 0;
}

static void flag_set_hlrc(sim_sched *s, sim_flag *f)
{
    int me = s->current, nd = my_node(s);
    hlrc_release(s);
    sim_vector_time(s->cache, me, f->vc);
    f->node = nd;
    f->set = 1;
    f->set_time = s->clock[me];
    for (int w; (w = dequeue(s, &f->head, &f->tail)) >= 0;)
        wake(s, w, msg(s, nd, sim_node_of(s->cache, w), f->set_time));
}

/* A set flag seen from another node: a round trip to where it lives. */
static void flag_fetch_hlrc(sim_sched *s, sim_flag *f)
{
    int me = s->current, nd = my_node(s);
    uint64_t t = s->clock[me];
    if (f->set && f->set_time > t)
        t = f->set_time;
    if (f->node == nd)
        t += s->local;
    else
        t = msg(s, f->node, nd, msg(s, nd, f->node, t));
    wait_until(s, me, t, SIM_WAIT_FLAG);
}

void sim_flag_set(sim_sched *s, sim_flag *f)
{
    if (s->hlrc) {
        flag_set_hlrc(s, f);
        return;
    }
    sync_access(s, f->addr, 1);
    f->set = 1;
    f->set_time = s->clock[s->current];
    for (int w; (w = dequeue(s, &f->head, &f->tail)) >= 0;)
        wake(s, w, f->set_time);
}

void sim_flag_wait(sim_sched *s, sim_flag *f)
{
    int me = s->current;
    if (s->hlrc) {
        if (f->set) {
            flag_fetch_hlrc(s, f);
        } else {
            enqueue(s, &f->head, &f->tail, me);
            block(s, SIM_WAIT_FLAG);            /* the setter's message arrives */
        }
        hlrc_acquire(s, f->vc, SIM_WAIT_FLAG);
        return;
    }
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
    if (!s->hlrc)
        sync_access(s, f->addr, 1);
    f->set = 0;
}

int sim_flag_poll(sim_sched *s, sim_flag *f)
{
    if (!s->hlrc) {
        /* a plain read of the flag's line, charged to the current phase */
        sim_sched_access(s, f->addr, 4, 0);
        return f->set;
    }
    flag_fetch_hlrc(s, f);
    if (f->set)
        hlrc_acquire(s, f->vc, SIM_WAIT_FLAG);
    return f->set;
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

/* A processor's whole run: on page machines the run's start acquires what
 * every processor released before it, and its end is a release (the
 * thread team's fork and join). */
static void vp_body(sim_sched *s)
{
    int me = s->current;
    if (s->hlrc)
        hlrc_acquire(s, s->start_vc, SIM_WAIT_BARRIER);
    s->fn(s->arg, me);
    me = s->current;
    if (s->hlrc)
        hlrc_release(s);
    s->p[me].state = P_DONE;
    s->t[me].end_clock = s->clock[me];
}

#if FAST_SWITCH
static void vp_start(sim_sched *s) __attribute__((noreturn));
static void vp_start(sim_sched *s)
{
    vp_body(s);
    void *dead;
    sim_sched_switch_(&dead, s->main_sp);
    __builtin_unreachable();
}

/* A fresh stack that sim_sched_switch_ "returns" into vp_start(s). */
static void *stack_init(void *stack, size_t bytes, sim_sched *s)
{
    uintptr_t top = ((uintptr_t)stack + bytes) & ~(uintptr_t)15;
    uint64_t *sp = (uint64_t *)top;
    uint32_t mxcsr, fcw = 0;
    __asm__ volatile("stmxcsr %0" : "=m"(mxcsr));
    __asm__ volatile("fnstcw %0" : "=m"(fcw));
    *--sp = (uint64_t)(uintptr_t)sim_sched_entry_;  /* return address, at top - 8 */
    *--sp = 0;                                      /* rbp */
    *--sp = 0;                                      /* rbx */
    *--sp = (uint64_t)(uintptr_t)s;                 /* r12: the argument */
    *--sp = (uint64_t)(uintptr_t)vp_start;          /* r13: the function */
    *--sp = 0;                                      /* r14 */
    *--sp = 0;                                      /* r15 */
    *--sp = (uint64_t)mxcsr | (uint64_t)(fcw & 0xffff) << 32;
    return sp;
}
#else
static void trampoline(unsigned hi, unsigned lo)
{
    sim_sched *s = (sim_sched *)(((uintptr_t)hi << 32) | (uintptr_t)lo);
    vp_body(s);
    /* Returning resumes uc_link: the scheduler. */
}
#endif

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
    if (s->hlrc) {
        memset(s->start_vc, 0, sizeof s->start_vc);
        for (int i = 0; i < nprocs; i++) {
            uint32_t vc[SIM_MAX_PROCS];
            sim_vector_time(s->cache, i, vc);
            vc_max(s->start_vc, vc, nprocs);
        }
    }
    for (int i = 0; i < nprocs; i++) {
        vproc *v = &s->p[i];
        if (!v->stack && !(v->stack = sw_malloc(1, s->stack_bytes, err)))
            return sw_error_prefix(err, "virtual processor %d stack", i);
#if FAST_SWITCH
        v->sp = stack_init(v->stack, s->stack_bytes, s);
#else
        uintptr_t sp = (uintptr_t)s;
        if (getcontext(&v->uc))
            return sw_error_set(err, "getcontext failed for virtual processor %d", i);
        v->uc.uc_stack.ss_sp = v->stack;
        v->uc.uc_stack.ss_size = s->stack_bytes;
        v->uc.uc_link = &s->main;
        makecontext(&v->uc, (void (*)(void))trampoline, 2, (unsigned)(sp >> 32), (unsigned)(sp & 0xffffffffu));
#endif
        v->state = P_RUN;
        v->next = -1;
        v->phase = SIM_PHASE_OTHER;
        if (s->cache)
            sim_set_phase(s->cache, i, SIM_PHASE_OTHER);
    }
    for (;;) {
        /* the runnable processor with the smallest clock (ties: the lowest
         * id) and the smallest clock of the other runnable ones, in one pass */
        int pick = -1, live = 0;
        uint64_t best = UINT64_MAX, other = UINT64_MAX;
        for (int i = 0; i < nprocs; i++) {
            int st = s->p[i].state;
            if (st == P_DONE)
                continue;
            live++;
            if (st != P_RUN)
                continue;
            uint64_t c = s->clock[i];
            if (pick < 0 || c < best) {
                other = best;
                best = c;
                pick = i;
            } else if (c < other) {
                other = c;
            }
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
        s->limit = other == UINT64_MAX ? UINT64_MAX : other + s->quantum;
        s->current = pick;
        if (s->trace)
            s->trace(s->trace_arg, pick, s->clock[pick]);
#if FAST_SWITCH
        sim_sched_switch_(&s->main_sp, s->p[pick].sp);
#else
        swapcontext(&s->main, &s->p[pick].uc);
#endif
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
