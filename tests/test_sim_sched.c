/* Tests of the deterministic virtual-processor scheduler (machines/sim_sched). */
#include "sw_test.h"

#include <stdio.h>
#include <string.h>

#include "sim_cache.h"
#include "sim_sched.h"
#include "sim_selftest.h"

#define MAXTRACE 20000

typedef struct trace {
    int n;
    int proc[MAXTRACE];
    uint64_t clock[MAXTRACE];
    int min_violations;
    const sim_sched *s;
    int nprocs;
    int done[SIM_MAX_PROCS];
    int blocked_hint;
} trace;

static void record(void *arg, int proc, uint64_t clock)
{
    trace *t = arg;
    if (t->n < MAXTRACE) {
        t->proc[t->n] = proc;
        t->clock[t->n] = clock;
        t->n++;
    }
}

static sim_sched *make_sched(sim_ctx *cache, uint64_t quantum)
{
    sw_error err = { { 0 }, 0 };
    sim_sched_config cfg = { quantum, 256 << 10, 0 };
    sim_sched *s = sim_sched_create(cache, &cfg, &err);
    if (!s)
        fail_msg("%s", err.msg);
    return s;
}

/* ---- a mixed workload: busy time, references, locks, a barrier ---- */

typedef struct mixed {
    sim_sched *s;
    sim_lock lock;
    sim_barrier bar;
    sim_atomic next;
    uint64_t counter;
    uint64_t data[4096];
} mixed;

static void mixed_worker(void *arg, int proc)
{
    mixed *m = arg;
    uint64_t x = 0x9e3779b97f4a7c15ULL * (uint64_t)(proc + 1);
    sim_sched_set_phase(m->s, SIM_PHASE_COMPOSITE);
    for (int i = 0; i < 200; i++) {
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        sim_sched_advance(m->s, 10 + x % 90);
        uint64_t k = sim_fetch_add(m->s, &m->next, 1) % 4096;
        sim_sched_access(m->s, (uintptr_t)&m->data[k], 8, 1);
        m->data[k] += (uint64_t)proc;
        if (i % 20 == 0) {
            sim_lock_acquire(m->s, &m->lock);
            sim_sched_access(m->s, (uintptr_t)&m->counter, 8, 1);
            m->counter++;
            sim_lock_release(m->s, &m->lock);
        }
    }
    sim_barrier_wait(m->s, &m->bar);
    sim_sched_set_phase(m->s, SIM_PHASE_WARP);
    sim_sched_advance(m->s, 100 * (uint64_t)(proc + 1));
}

static void run_mixed(sim_ctx *cache, int nprocs, trace *t, uint64_t *makespan)
{
    static mixed m;
    memset(&m, 0, sizeof m);
    m.s = make_sched(cache, 200);
    sim_lock_init(m.s, &m.lock);
    sim_barrier_init(m.s, &m.bar, nprocs);
    sim_atomic_init(m.s, &m.next, 0);
    sim_sched_set_trace(m.s, record, t);
    sw_error err = { { 0 }, 0 };
    if (sim_sched_run(m.s, nprocs, mixed_worker, &m, &err))
        fail_msg("%s", err.msg);
    assert_int_equal(m.counter, 10 * (uint64_t)nprocs);
    assert_int_equal(m.next.value, 200 * (uint64_t)nprocs);
    *makespan = sim_sched_makespan(m.s);
    sim_sched_destroy(m.s);
}

static void test_schedule_is_deterministic(void **st)
{
    (void)st;
    static trace a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    sim_machine mach;
    sw_error err = { { 0 }, 0 };
    if (sim_machine_load("sim-dsm", &mach, &err))
        fail_msg("%s", err.msg);
    uint64_t ma, mb;
    sim_stats sa, sb;
    for (int r = 0; r < 2; r++) {
        sim_ctx *c = sim_create(&mach, 8, NULL, 1, &err);
        assert_non_null(c);
        run_mixed(c, 8, r ? &b : &a, r ? &mb : &ma);
        sim_stats_get(c, 0, r ? &sb : &sa);
        sim_destroy(c);
    }
    assert_true(a.n > 50);      /* real interleaving, not one processor after another */
    assert_int_equal(a.n, b.n);
    assert_memory_equal(a.proc, b.proc, sizeof(int) * (size_t)a.n);
    assert_memory_equal(a.clock, b.clock, sizeof(uint64_t) * (size_t)a.n);
    assert_int_equal(ma, mb);
    assert_memory_equal(&sa, &sb, sizeof sa);
    /* Lock and queue traffic shows as coherence misses in phase sync. */
    sim_counts sync;
    sim_stats_sum(&sa, SIM_PHASE_SYNC, &sync);
    assert_true(sync.kind[SIM_TRUE_SHARING] + sync.kind[SIM_FALSE_SHARING] > 0);
    if (sim_stats_check(&sa, &err))
        fail_msg("%s", err.msg);
}

/* ---- switching follows the smallest clock ---- */

typedef struct order {
    sim_sched *s;
    trace *t;
    int nprocs;
} order;

static void order_trace(void *arg, int proc, uint64_t clock)
{
    order *o = arg;
    record(o->t, proc, clock);
    for (int q = 0; q < o->nprocs; q++)
        if (q != proc && !o->t->done[q] &&
            (sim_sched_clock(o->s, q) < clock || (sim_sched_clock(o->s, q) == clock && q < proc)))
            o->t->min_violations++;
}

static void order_worker(void *arg, int proc)
{
    order *o = arg;
    for (int i = 0; i < 50; i++)
        sim_sched_advance(o->s, 30 + 17 * (uint64_t)proc);
    o->t->done[proc] = 1;
}

static void test_smallest_clock_runs(void **st)
{
    (void)st;
    static trace t;
    memset(&t, 0, sizeof t);
    order o = { make_sched(NULL, 100), &t, 4 };
    sim_sched_set_trace(o.s, order_trace, &o);
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_sched_run(o.s, 4, order_worker, &o, &err), 0);
    assert_true(t.n > 20);
    assert_int_equal(t.min_violations, 0);
    /* Ties go to the lowest id: everyone starts at 0, so 0 runs first. */
    assert_int_equal(t.proc[0], 0);
    for (int p = 0; p < 4; p++)
        assert_int_equal(sim_sched_clock(o.s, p), 50 * (30 + 17 * (uint64_t)p));
    sim_sched_destroy(o.s);
}

/* ---- barrier ---- */

typedef struct bar_test {
    sim_sched *s;
    sim_barrier b;
    int arrived, bad;
    uint64_t after[SIM_MAX_PROCS];
} bar_test;

static void bar_worker(void *arg, int proc)
{
    bar_test *b = arg;
    for (int round = 0; round < 3; round++) {
        sim_sched_advance(b->s, 1000 * (uint64_t)(proc + 1));
        b->arrived++;
        sim_barrier_wait(b->s, &b->b);
        if (b->arrived < 8 * (round + 1))
            b->bad++;           /* someone left before everyone arrived */
        if (round == 0)
            b->after[proc] = sim_sched_clock(b->s, proc);
    }
}

static void test_barrier(void **st)
{
    (void)st;
    static bar_test b;
    memset(&b, 0, sizeof b);
    b.s = make_sched(NULL, 50);
    sim_barrier_init(b.s, &b.b, 8);
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_sched_run(b.s, 8, bar_worker, &b, &err), 0);
    assert_int_equal(b.bad, 0);
    /* Without a cache each sync operation costs 1 cycle: the last arrives at
     * 8000 + 1 and releases; the others leave at 8001 + their spin read. */
    for (int p = 0; p < 7; p++)
        assert_int_equal(b.after[p], 8002);
    assert_int_equal(b.after[7], 8001);
    sim_sched_times t0, t7;
    sim_sched_times_get(b.s, 0, &t0);
    sim_sched_times_get(b.s, 7, &t7);
    assert_int_equal(t7.wait[SIM_PHASE_OTHER][SIM_WAIT_BARRIER], 0);
    /* Round 1 waits 7000; later rounds 6999, as the releaser (7) skips the
     * spin read the waiters pay after each release. */
    assert_int_equal(t0.wait[SIM_PHASE_OTHER][SIM_WAIT_BARRIER], 7000 + 2 * 6999);
    assert_int_equal(t0.busy[SIM_PHASE_OTHER], 3000);
    sim_sched_destroy(b.s);
}

/* ---- lock ---- */

typedef struct lock_test {
    sim_sched *s;
    sim_lock l;
    int inside, overlap;
    uint64_t counter;
} lock_test;

static void lock_worker(void *arg, int proc)
{
    lock_test *t = arg;
    (void)proc;
    for (int i = 0; i < 100; i++) {
        sim_sched_advance(t->s, 20);
        sim_lock_acquire(t->s, &t->l);
        if (t->inside++)
            t->overlap++;
        uint64_t v = t->counter;
        sim_sched_advance(t->s, 50);        /* long enough to be switched out inside */
        t->counter = v + 1;
        t->inside--;
        sim_lock_release(t->s, &t->l);
    }
}

static void test_lock(void **st)
{
    (void)st;
    static lock_test t;
    memset(&t, 0, sizeof t);
    t.s = make_sched(NULL, 10);
    sim_lock_init(t.s, &t.l);
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_sched_run(t.s, 6, lock_worker, &t, &err), 0);
    assert_int_equal(t.overlap, 0);
    assert_int_equal(t.counter, 600);
    uint64_t lockwait = 0;
    for (int p = 0; p < 6; p++) {
        sim_sched_times tt;
        sim_sched_times_get(t.s, p, &tt);
        lockwait += tt.wait[SIM_PHASE_OTHER][SIM_WAIT_LOCK];
    }
    assert_true(lockwait > 0);
    /* Critical sections are serialized: 600 x 50 cycles at least. */
    assert_true(sim_sched_makespan(t.s) >= 600 * 50);
    sim_sched_destroy(t.s);
}

/* ---- flags and atomics ---- */

typedef struct flag_test {
    sim_sched *s;
    sim_flag f;
    sim_atomic a;
    uint64_t seen[SIM_MAX_PROCS];
    uint8_t got[64 * 50];
} flag_test;

static void flag_worker(void *arg, int proc)
{
    flag_test *t = arg;
    if (proc == 0) {
        sim_sched_advance(t->s, 5000);
        sim_flag_set(t->s, &t->f);
    } else {
        sim_sched_advance(t->s, 100 * (uint64_t)proc);
        sim_flag_wait(t->s, &t->f);
        t->seen[proc] = sim_sched_clock(t->s, proc);
    }
    for (int i = 0; i < 50; i++)
        t->got[sim_fetch_add(t->s, &t->a, 1)]++;
}

static void test_flag_and_atomic(void **st)
{
    (void)st;
    /* A huge quantum lets processor 0 run to the set before the others start:
     * the waiters must still be moved to the set time (causality). Then a
     * small quantum, where they block first and are woken. */
    const uint64_t quanta[2] = { 1000000000ULL, 10 };
    for (int qi = 0; qi < 2; qi++) {
        static flag_test t;
        memset(&t, 0, sizeof t);
        t.s = make_sched(NULL, quanta[qi]);
        sim_flag_init(t.s, &t.f);
        sim_atomic_init(t.s, &t.a, 0);
        sw_error err = { { 0 }, 0 };
        assert_int_equal(sim_sched_run(t.s, 5, flag_worker, &t, &err), 0);
        for (int p = 1; p < 5; p++) {
            assert_true(t.seen[p] >= 5001);
            sim_sched_times tt;
            sim_sched_times_get(t.s, p, &tt);
            assert_true(tt.wait[SIM_PHASE_OTHER][SIM_WAIT_FLAG] >= 5000 - 100 * (uint64_t)p - 2);
        }
        assert_int_equal(t.a.value, 250);
        for (int i = 0; i < 250; i++)
            assert_int_equal(t.got[i], 1);      /* every fetch-add saw a distinct value */
        sim_sched_destroy(t.s);
    }
}

static void stuck_worker(void *arg, int proc)
{
    flag_test *t = arg;
    if (proc == 1)
        sim_flag_wait(t->s, &t->f);     /* nobody sets it */
}

static void test_deadlock_reported(void **st)
{
    (void)st;
    static flag_test t;
    memset(&t, 0, sizeof t);
    t.s = make_sched(NULL, 0);
    sim_flag_init(t.s, &t.f);
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_sched_run(t.s, 3, stuck_worker, &t, &err), -1);
    assert_non_null(strstr(err.msg, "deadlock"));
    assert_non_null(strstr(err.msg, "1 (flag)"));
    /* The scheduler is reusable after a failed run. */
    t.f.set = 1;
    assert_int_equal(sim_sched_run(t.s, 3, stuck_worker, &t, &err), 0);
    sim_sched_destroy(t.s);
}

/* ---- idle time ---- */

static void uneven_worker(void *arg, int proc)
{
    sim_sched *s = arg;
    sim_sched_advance(s, 1000 * (uint64_t)(proc + 1));
}

static void test_idle_accounting(void **st)
{
    (void)st;
    sim_sched *s = make_sched(NULL, 0);
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_sched_run(s, 4, uneven_worker, s, &err), 0);
    assert_int_equal(sim_sched_makespan(s), 4000);
    for (int p = 0; p < 4; p++) {
        sim_sched_times t;
        sim_sched_times_get(s, p, &t);
        assert_int_equal(t.wait[SIM_PHASE_OTHER][SIM_WAIT_IDLE], 4000 - 1000 * (uint64_t)(p + 1));
        assert_int_equal(t.end_clock, 1000 * (uint64_t)(p + 1));
    }
    sim_sched_destroy(s);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_schedule_is_deterministic),
    cmocka_unit_test(test_smallest_clock_runs),
    cmocka_unit_test(test_barrier),
    cmocka_unit_test(test_lock),
    cmocka_unit_test(test_flag_and_atomic),
    cmocka_unit_test(test_deadlock_reported),
    cmocka_unit_test(test_idle_accounting),
};

SW_TEST_MAIN("sim_sched", tests)
