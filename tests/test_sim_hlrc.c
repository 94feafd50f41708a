/* Hand-built cases of the page machines' HLRC protocol (machines/sim_hlrc):
 * diffs merge concurrent writers, acquires invalidate, synchronization
 * messages queue behind page traffic. Machine: machines/svm.machine (4
 * processors a node, 4 KB pages, homes round-robin over the nodes). */
#include "sw_test.h"

#include <stdio.h>
#include <string.h>

#include "sim_cache.h"
#include "sim_machine.h"
#include "sim_sched.h"

/* Page 0x300 * 3 + h has its home on node h of 3. */
#define PAGE_ADDR(k) ((uintptr_t)(k) << 12)
#define HOME3(h, i) PAGE_ADDR(0x300 * 3 + (h) + 3 * (i))

static void load_svm(sim_machine *m)
{
    sw_error err = { { 0 }, 0 };
    if (sim_machine_load("machines/svm.machine", m, &err))
        fail_msg("%s", err.msg);
}

/* A context of nprocs processors of svm.machine on the clocks given. */
static sim_ctx *svm_create(sim_machine *m, int nprocs, uint64_t *clocks)
{
    load_svm(m);
    sw_error err = { { 0 }, 0 };
    sim_ctx *s = sim_create(m, nprocs, NULL, 1, &err);
    if (!s)
        fail_msg("%s", err.msg);
    sim_bind_clocks(s, clocks);
    return s;
}

static sim_counts total(const sim_ctx *s)
{
    sim_stats st;
    sim_counts c;
    sim_stats_get(s, 0, &st);
    sim_stats_sum(&st, -1, &c);
    return c;
}

static sim_counts proc_counts(const sim_ctx *s, int p)
{
    sim_stats st;
    sim_counts c;
    memset(&c, 0, sizeof c);
    sim_stats_get(s, 0, &st);
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        c.page_faults += st.c[p][ph].page_faults;
        c.twins += st.c[p][ph].twins;
        c.diffs += st.c[p][ph].diffs;
        c.diff_bytes += st.c[p][ph].diff_bytes;
        c.page_invals += st.c[p][ph].page_invals;
        c.kind[SIM_TRUE_SHARING] += st.c[p][ph].kind[SIM_TRUE_SHARING];
        c.kind[SIM_FALSE_SHARING] += st.c[p][ph].kind[SIM_FALSE_SHARING];
    }
    return c;
}

/* Two nodes write disjoint words of one page (home on a third node), turn
 * about, many times: each faults the page in once and makes one twin; no
 * write invalidates the other (no ping-pong); each release sends a diff of
 * its own words only, and the home merges both. */
static void test_two_writers_merge_by_diffs(void **st)
{
    (void)st;
    sim_machine m;
    uint64_t clocks[12] = { 0 };
    sim_ctx *s = svm_create(&m, 12, clocks);     /* nodes 0, 1, 2 */
    const uintptr_t page = HOME3(0, 0);
    for (int round = 0; round < 50; round++) {
        /* processor 4 (node 1): words 0..99; processor 8 (node 2): words 512..611 */
        for (int w = 0; w < 2; w++) {
            sim_access(s, 4, page + 4 * (uintptr_t)(2 * round + w), 4, 1);
            sim_access(s, 8, page + 2048 + 4 * (uintptr_t)(2 * round + w), 4, 1);
        }
        clocks[4] += 100000;
        clocks[8] += 100000;
    }
    sim_counts c = total(s);
    assert_int_equal(c.page_faults, 2);         /* one per writing node, never again */
    assert_int_equal(c.twins, 2);
    assert_int_equal(c.page_invals, 0);
    assert_int_equal(c.kind[SIM_TRUE_SHARING] + c.kind[SIM_FALSE_SHARING], 0);
    assert_int_equal(c.misses, 2 * 13);     /* each writer's own 13 lines (100 words), once */
    assert_true(sim_release(s, 4, clocks[4]) > 0);
    assert_true(sim_release(s, 8, clocks[8]) > 0);
    sim_counts a = proc_counts(s, 4), b = proc_counts(s, 8);
    assert_int_equal(a.diffs, 1);
    assert_int_equal(b.diffs, 1);
    /* a diff is its words and one 4-byte run header per run */
    assert_int_equal(a.diff_bytes, 100 * 4 + 4);
    assert_int_equal(b.diff_bytes, 100 * 4 + 4);
    /* The home (node 0) acquires both releases: its copy is the master and
     * is never invalidated; node 1 acquiring node 2's release loses it. */
    uint32_t vc4[SIM_MAX_PROCS], vc8[SIM_MAX_PROCS];
    sim_vector_time(s, 4, vc4);
    sim_vector_time(s, 8, vc8);
    sim_acquire(s, 0, vc4, clocks[0]);
    sim_acquire(s, 0, vc8, clocks[0]);
    assert_int_equal(total(s).page_invals, 0);
    sim_acquire(s, 4, vc8, clocks[4]);
    assert_int_equal(total(s).page_invals, 1);
    /* Repeated write notices are applied once per node. */
    sim_acquire(s, 5, vc8, clocks[5]);
    assert_int_equal(total(s).page_invals, 1);
    sim_destroy(s);
}

/* A node keeps a stale copy until it acquires (lazy); after the acquire the
 * next read faults the page in again and, having read a word another node
 * wrote, its miss is true sharing. */
static void test_read_after_acquire_faults(void **st)
{
    (void)st;
    sim_machine m;
    uint64_t clocks[8] = { 0 };
    sim_ctx *s = svm_create(&m, 8, clocks);      /* nodes 0 and 1 */
    const uintptr_t x = PAGE_ADDR(0x600);               /* even page: home node 0 */
    sim_access(s, 4, x + 64, 4, 0);                     /* node 1 faults the page in */
    assert_int_equal(proc_counts(s, 4).page_faults, 1);
    clocks[0] = clocks[4] = 1000000;
    sim_access(s, 0, x + 64, 4, 1);                     /* the home writes the word */
    sim_release(s, 0, clocks[0]);
    uint32_t vc[SIM_MAX_PROCS];
    sim_vector_time(s, 0, vc);
    assert_int_equal(vc[0], 1);                         /* one closed interval */
    /* before its acquire node 1 still reads its own copy: a hit */
    assert_int_equal(sim_access(s, 4, x + 64, 4, 0), m.level[0].hit);
    assert_int_equal(proc_counts(s, 4).page_faults, 1);
    /* the acquire applies the write notice */
    assert_true(sim_acquire(s, 4, vc, clocks[4]) >= m.svm.protect);
    assert_int_equal(total(s).page_invals, 1);
    clocks[4] = 2000000;
    uint32_t lat = sim_access(s, 4, x + 64, 4, 0);
    assert_true(lat > 2 * m.svm.fault_trap);            /* a remote page fault */
    assert_int_equal(proc_counts(s, 4).page_faults, 2);
    assert_int_equal(proc_counts(s, 4).kind[SIM_TRUE_SHARING], 1);
    /* a node mate reads the page without another fault */
    clocks[5] = 3000000;
    sim_access(s, 5, x + 128, 4, 0);
    assert_int_equal(proc_counts(s, 5).page_faults, 0);
    sim_destroy(s);
}

/* A page no one writes, once a node has fetched it, stays valid there for
 * good: write notices name written pages only, acquires invalidate only
 * those, and nodes never evict (sim_hlrc.h). Node 1 reads a read-only page
 * R (segment 1, as the address map's first buffer) and a page W (segment 2)
 * that node 2 writes, ten rounds of node 2's write and release and node 1's
 * acquire: every processor of node 1 reads R (their own cache misses each
 * check the node's copy) and it faults once; W is invalidated and fetched
 * again every round after the first. The counts by segment say so. */
static void test_read_only_pages_stay_valid(void **st)
{
    (void)st;
    sim_machine m;
    uint64_t clocks[12] = { 0 };
    sim_ctx *s = svm_create(&m, 12, clocks);     /* nodes 0, 1, 2 */
    /* homes on node 0: page 2^24 + 2 and 2^25 + 1 (mod 3) */
    const uintptr_t r = ((uintptr_t)1 << SIM_SEG_SHIFT) + 2 * 4096;
    const uintptr_t w = ((uintptr_t)2 << SIM_SEG_SHIFT) + 1 * 4096;
    assert_int_equal((r >> 12) % 3, 0);
    assert_int_equal((w >> 12) % 3, 0);
    for (int round = 0; round < 10; round++) {
        sim_access(s, 8, w + 4 * (uintptr_t)round, 4, 1);
        clocks[8] += 100000;
        assert_true(sim_release(s, 8, clocks[8]) > 0);
        uint32_t vc[SIM_MAX_PROCS];
        sim_vector_time(s, 8, vc);
        const int p = 4 + round % 4;
        clocks[p] = clocks[8];
        sim_acquire(s, p, vc, clocks[p]);
        sim_access(s, p, r + 32 * (uintptr_t)round, 4, 0);
        sim_access(s, p, w + 4 * (uintptr_t)round, 4, 0);
    }
    const sim_page_seg *g = sim_page_segments(s);
    assert_non_null(g);
    assert_int_equal(g[1].faults, 1);
    assert_int_equal(g[1].refetches, 0);
    assert_int_equal(g[1].invals, 0);
    assert_int_equal(g[2].faults, 1 + 10);         /* node 2's fetch for its write; node 1's ten */
    assert_int_equal(g[2].refetches, 9);
    assert_int_equal(g[2].invals, 9);
    uint64_t faults = 0, cycles = 0;
    for (int k = 0; k < SIM_SEGS; k++) {
        faults += g[k].faults;
        cycles += g[k].data_cycles;
    }
    sim_counts c = total(s);
    assert_int_equal(faults, c.page_faults);
    assert_int_equal(cycles, c.data_cycles);
    /* an address above every buffer's segment (home node 1) counts in the last */
    assert_int_equal(((uintptr_t)1 << 40) % 3, 1);
    sim_access(s, 8, (uintptr_t)1 << 52, 4, 0);
    assert_int_equal(sim_page_segments(s)[SIM_SEGS - 1].faults, 1);
    sim_destroy(s);
}

/* ---- a barrier's messages behind bus traffic ---- */

typedef struct bar_case {
    sim_sched *s;
    sim_barrier b;
    int traffic;
    uint64_t after[12];
} bar_case;

static void bar_worker(void *arg, int proc)
{
    bar_case *t = arg;
    if (proc < 8) {
        /* the barrier's 8 processors (nodes 0 and 1) only compute */
        sim_sched_advance(t->s, 20000);
        sim_barrier_wait(t->s, &t->b);
        t->after[proc] = sim_sched_clock(t->s, proc);
    } else if (t->traffic) {
        /* node 2 (not in the barrier) faults in pages homed on node 1:
         * their transfers hold node 1's buses */
        for (int i = 0; i < 6; i++)
            sim_sched_access(t->s, HOME3(1, 16 * proc + i), 4, 0);
    }
}

static uint64_t run_barrier(int traffic, uint64_t *node1_wait)
{
    sim_machine m;
    load_svm(&m);
    sw_error err = { { 0 }, 0 };
    sim_ctx *c = sim_create(&m, 12, NULL, 1, &err);
    assert_non_null(c);
    sim_sched_config cfg = { 1000, 256 << 10, 0 };
    static bar_case t;
    memset(&t, 0, sizeof t);
    t.s = sim_sched_create(c, &cfg, &err);
    assert_non_null(t.s);
    t.traffic = traffic;
    sim_barrier_init(t.s, &t.b, 8);
    if (sim_sched_run(t.s, 12, bar_worker, &t, &err))
        fail_msg("%s", err.msg);
    sim_sched_times tt;
    sim_sched_times_get(t.s, 4, &tt);
    *node1_wait = tt.wait[SIM_PHASE_OTHER][SIM_WAIT_BARRIER];
    uint64_t leave = t.after[4];
    /* node 0's processors leave no later than node 1's: the release goes
     * to them through the manager's own memory */
    for (int p = 0; p < 4; p++)
        assert_true(t.after[p] <= leave);
    sim_sched_destroy(t.s);
    sim_destroy(c);
    return leave;
}

static void test_barrier_waits_behind_bus_traffic(void **st)
{
    (void)st;
    sim_machine m;
    load_svm(&m);
    uint64_t w0, w1;
    uint64_t quiet = run_barrier(0, &w0), busy = run_barrier(1, &w1);
    /* Quiet: the arrival and release messages cross idle buses. */
    assert_true(quiet > 20000);
    assert_true(quiet < 20000 + 4 * (m.svm.send_overhead + m.svm.receive_overhead + m.svm.network_latency + 1000));
    /* Busy: they queue behind page transfers on node 1's I/O bus (a 4 KB
     * page holds it 8192 cycles) although no barrier processor does
     * anything else. */
    assert_true(busy > quiet + 4096);
    assert_true(w1 > w0);
}

/* ---- a barrier's release behind memory-bus traffic ---- */

static void mbar_worker(void *arg, int proc)
{
    bar_case *t = arg;
    if (proc < 4 || proc == 8) {
        /* node 0 and one processor of node 2 meet at the barrier */
        sim_sched_advance(t->s, 20000);
        sim_barrier_wait(t->s, &t->b);
        t->after[proc] = sim_sched_clock(t->s, proc);
    } else if (proc > 8 && t->traffic) {
        /* node 2's other processors miss on lines of their own node's
         * pages (homed there: no page fault, only line fills on node 2's
         * memory bus) for the whole time the barrier takes */
        for (uint32_t i = 0; i < 4000; i++)
            sim_sched_access(t->s, HOME3(2, proc * 64 + i / 128) + (i % 128) * 32, 4, 0);
    }
}

static uint64_t run_mbarrier(int traffic)
{
    sim_machine m;
    load_svm(&m);
    /* half the paper's memory bus: three processors' line fills (32 B, 32
     * bus cycles, one a ~60 cycles each) then ask more than it gives */
    m.svm.mem_bus_mb_s = 200;
    sw_error err = { { 0 }, 0 };
    sim_ctx *c = sim_create(&m, 12, NULL, 1, &err);
    assert_non_null(c);
    sim_sched_config cfg = { 1000, 256 << 10, 0 };
    static bar_case t;
    memset(&t, 0, sizeof t);
    t.s = sim_sched_create(c, &cfg, &err);
    assert_non_null(t.s);
    t.traffic = traffic;
    sim_barrier_init(t.s, &t.b, 5);
    if (sim_sched_run(t.s, 12, mbar_worker, &t, &err))
        fail_msg("%s", err.msg);
    uint64_t leave = t.after[8];
    sim_sched_destroy(t.s);
    sim_destroy(c);
    return leave;
}

/* The paper (section 5.5.2): the contention communication causes "causes
 * the memory bus in a node to delay delivery of the synchronization messages
 * of the barrier". The release message to node 2 is a DMA over node 2's
 * memory bus; with that bus kept busy by node 2's own line fills it arrives
 * later, though nothing crosses node 2's I/O bus and no page moves. */
static void test_barrier_waits_behind_memory_bus(void **st)
{
    (void)st;
    uint64_t quiet = run_mbarrier(0), busy = run_mbarrier(1);
    print_message("barrier leave on node 2: quiet %llu, memory bus busy %llu cycles\n", (unsigned long long)quiet,
                  (unsigned long long)busy);
    assert_true(quiet > 20000);
    assert_true(busy > quiet);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_two_writers_merge_by_diffs),
    cmocka_unit_test(test_read_after_acquire_faults),
    cmocka_unit_test(test_read_only_pages_stay_valid),
    cmocka_unit_test(test_barrier_waits_behind_bus_traffic),
    cmocka_unit_test(test_barrier_waits_behind_memory_bus),
};

SW_TEST_MAIN("sim_hlrc", tests)
