/*
 * sim_sched — deterministic scheduler of virtual processors.
 *
 * DESIGN. P virtual processors run as user-level coroutines (ucontext, one
 * stack each) on the calling host thread. Each has a simulated clock in
 * cycles. The running processor keeps running until its clock passes
 * (minimum clock of the other runnable processors) + quantum, or it blocks;
 * then the scheduler resumes the runnable processor with the smallest clock
 * (ties: the lowest id). Nothing depends on host timing, so the interleaving
 * - and every count of the simulation - is a pure function of the program,
 * the machine and the parameters.
 *
 * Switching: on x86-64 a processor is switched by saving its callee-saved
 * registers on its own stack (no signal mask system call, unlike
 * swapcontext); elsewhere, and in sanitizer builds, ucontext.
 *
 * Synchronization is simulated. On line machines each barrier, lock, flag
 * and atomic owns a line of a reserved address range (one coherence unit
 * apart, so two objects never share a line), and every operation on it is a
 * sim_access on that line charged to phase `sync`: contention on queues and
 * locks shows as coherence misses. On page machines (HLRC, sim_hlrc.h)
 * synchronization is by messages, with release and acquire semantics:
 *  - lock: a release sends the holder's diffs (sim_release) and keeps its
 *    vector time; an acquire asks the lock's manager node (lock address
 *    page modulo the nodes), which forwards to the last holder's node, whose
 *    grant carries the write notices (sim_acquire); a lock last held in the
 *    acquirer's own node is granted locally;
 *  - barrier: each arrival releases and sends a message to the manager
 *    (node 0); when the last arrival message has been received the manager
 *    sends one release message to every node (they queue on its buses), and
 *    each processor leaves when its node's message arrives, then acquires
 *    the merged vector time of all arrivals;
 *  - flag: a set releases and the flag then lives at the setter's node; a
 *    wait or a poll from another node is a round trip of messages to it, and
 *    sees the setter's vector time (acquire);
 *  - atomics are local (the variants do not use them);
 *  - a run's end is a release and its start an acquire of everything
 *    released before (the thread team's fork and join).
 * Message times include the queueing on the buses the messages cross, so
 * synchronization waits behind the communication that page faults and diffs
 * cause. The time waited and the protocol's work at a sync point are
 * charged as that wait's kind; diffs at releases as memory stall.
 *
 * A wait advances the waiter's clock to the release time
 * (the time of the releasing operation on the releaser's clock) and the
 * difference is accumulated per processor, per phase, by kind. Causality
 * holds for blocking objects: a lock released or a flag set "later" in
 * simulated time than the acquirer's clock moves the acquirer's clock to it,
 * even when the host ran the releaser first. Which processor gets a
 * contended lock is decided in host order inside a quantum (FIFO queue).
 * Idle time is the gap between a processor's end and the last one's.
 *
 * The interface matches what a thread team needs from a backend: run a
 * function on P workers, barrier, lock/unlock, completion flags, atomic
 * fetch-add, "who am I", and time accounting.
 */
#ifndef SIM_SCHED_H
#define SIM_SCHED_H

#include <stddef.h>
#include <stdint.h>

#include "sim_cache.h"
#include "sw_util.h"

typedef enum { SIM_WAIT_BARRIER, SIM_WAIT_LOCK, SIM_WAIT_FLAG, SIM_WAIT_IDLE, SIM_NWAITS } sim_wait_kind;

const char *sim_wait_name(sim_wait_kind k);     /* "barrier", "lock", "flag", "idle" */

typedef struct sim_sched sim_sched;

/* Sync objects: initialise with the scheduler they belong to (before the
 * run or inside it). Their fields are private. */
typedef struct sim_barrier {
    uintptr_t addr;
    int count, arrived;
    int head, tail;             /* waiting processors (FIFO via the scheduler) */
    uint64_t generation;
    /* page machines */
    uint64_t last_arrival;      /* latest arrival message at the manager */
    uint32_t vc_acc[SIM_MAX_PROCS], vc_done[SIM_MAX_PROCS];
    uint64_t leave[SIM_MAX_PROCS];  /* per processor: when it may leave */
} sim_barrier;

typedef struct sim_lock {
    uintptr_t addr;
    int held, holder, head, tail;
    uint64_t free_time;         /* clock at the last release */
    /* page machines */
    int last_node, manager;
    uint32_t vc[SIM_MAX_PROCS]; /* the last releaser's vector time */
} sim_lock;

typedef struct sim_flag {
    uintptr_t addr;
    int set, head, tail;
    uint64_t set_time;
    /* page machines */
    int node;                   /* where it lives: its last setter's node */
    uint32_t vc[SIM_MAX_PROCS]; /* the setter's vector time */
} sim_flag;

typedef struct sim_atomic {
    uintptr_t addr;
    uint64_t value;
} sim_atomic;

typedef struct sim_sched_config {
    uint64_t quantum;           /* cycles a processor may run ahead (0: 1000) */
    size_t stack_bytes;         /* per virtual processor (0: 1 MiB) */
    uint32_t sync_cycles;       /* cost of a sync operation when no cache is attached (0: 1) */
} sim_sched_config;

/* cache may be NULL (timing without a memory model). The scheduler binds
 * its clocks to the cache for the contention model. */
sim_sched *sim_sched_create(sim_ctx *cache, const sim_sched_config *cfg, sw_error *err);
void sim_sched_destroy(sim_sched *s);

/* Runs fn(arg, proc) on nprocs virtual processors, from clock 0 (clocks and
 * time accounting are reset). Returns 0, or -1 on deadlock (every live
 * processor blocked; err names them) or when stacks cannot be allocated. */
int sim_sched_run(sim_sched *s, int nprocs, void (*fn)(void *arg, int proc), void *arg, sw_error *err);

/* Inside a run: the current processor, its clock, and time it spends. */
int sim_sched_self(const sim_sched *s);
uint64_t sim_sched_clock(const sim_sched *s, int proc);
void sim_sched_advance(sim_sched *s, uint64_t busy_cycles);
/* A memory reference of the current processor: its stall goes on the clock. */
uint32_t sim_sched_access(sim_sched *s, uintptr_t addr, uint32_t bytes, int is_write);
/* The phase the current processor's time and references are charged to. */
void sim_sched_set_phase(sim_sched *s, sim_phase phase);

void sim_barrier_init(sim_sched *s, sim_barrier *b, int count);
void sim_barrier_wait(sim_sched *s, sim_barrier *b);
void sim_lock_init(sim_sched *s, sim_lock *l);
void sim_lock_acquire(sim_sched *s, sim_lock *l);
void sim_lock_release(sim_sched *s, sim_lock *l);
void sim_flag_init(sim_sched *s, sim_flag *f);
void sim_flag_set(sim_sched *s, sim_flag *f);
void sim_flag_wait(sim_sched *s, sim_flag *f);
void sim_flag_reset(sim_sched *s, sim_flag *f);
/* Reads a flag without waiting (acquire when set): 1 when set. */
int sim_flag_poll(sim_sched *s, sim_flag *f);
void sim_atomic_init(sim_sched *s, sim_atomic *a, uint64_t value);
uint64_t sim_fetch_add(sim_sched *s, sim_atomic *a, uint64_t delta);

/* Time accounting of the last run, per processor. */
typedef struct sim_sched_times {
    uint64_t busy[SIM_NPHASES];
    uint64_t stall[SIM_NPHASES];                /* memory stall of its references */
    uint64_t wait[SIM_NPHASES][SIM_NWAITS];
    uint64_t end_clock;
} sim_sched_times;

void sim_sched_times_get(const sim_sched *s, int proc, sim_sched_times *out);
uint64_t sim_sched_makespan(const sim_sched *s);   /* largest end clock */

/* Called at every switch to a processor with (proc, its clock): the
 * schedule trace, for determinism checks. */
void sim_sched_set_trace(sim_sched *s, void (*fn)(void *arg, int proc, uint64_t clock), void *arg);

#endif
