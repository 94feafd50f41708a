/* Tests of the simulator's machine files and cache engine (machines/sim_*). */
#include "sw_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sim_cache.h"
#include "sim_machine.h"
#include "sim_selftest.h"

#define BASE ((uintptr_t)0x100000)

/* ---- the notes' hand-built cases, one test each ---- */

static void run_case(const char *name)
{
    sw_error err = { { 0 }, 0 };
    for (int i = 0; i < sim_selftest_count(); i++)
        if (!strcmp(sim_selftest_name(i), name)) {
            if (sim_selftest_run(i, &err))
                fail_msg("%s", err.msg);
            return;
        }
    fail_msg("no self-test case '%s'", name);
}

static void test_false_sharing(void **st) { (void)st; run_case("false-sharing"); }
static void test_true_sharing(void **st) { (void)st; run_case("true-sharing"); }
static void test_true_sharing_late(void **st) { (void)st; run_case("true-sharing-late"); }
static void test_since_last_essential(void **st) { (void)st; run_case("since-last-essential"); }
static void test_conflict(void **st) { (void)st; run_case("conflict"); }
static void test_capacity(void **st) { (void)st; run_case("capacity"); }
static void test_upgrade(void **st) { (void)st; run_case("upgrade"); }

static void test_selftest_all(void **st)
{
    (void)st;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_selftest_count(), 7);
    if (sim_selftest_all(&err))
        fail_msg("%s", err.msg);
}

/* ---- helpers ---- */

static sim_ctx *synthetic(uint64_t size, uint32_t line, uint32_t assoc, int ppn, int nprocs)
{
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    if (sim_machine_synthetic(&m, size, line, assoc, ppn, &err))
        fail_msg("%s", err.msg);
    sim_ctx *s = sim_create(&m, nprocs, NULL, 1, &err);
    if (!s)
        fail_msg("%s", err.msg);
    return s;
}

static sim_counts total(const sim_ctx *s, int view)
{
    sim_stats st;
    sim_counts c;
    sim_stats_get(s, view, &st);
    sim_stats_sum(&st, -1, &c);
    return c;
}

static uint64_t xorshift(uint64_t *x)
{
    *x ^= *x << 13;
    *x ^= *x >> 7;
    *x ^= *x << 17;
    return *x;
}

/* A mixed stream: private streaming reads, shared reads and writes of a
 * 64 KB "image" (so P > 1 has true and false sharing). */
static void drive(sim_ctx *s, int nprocs, int n, uint64_t seed)
{
    uint64_t x = seed | 1, pos[64] = { 0 };
    for (int i = 0; i < n; i++) {
        int p = (int)((i / 37) % (uint64_t)nprocs);
        uint64_t r = xorshift(&x);
        sim_set_phase(s, p, (sim_phase)((i / 5000) % 2));
        if (r % 4) {
            sim_access(s, p, BASE + 0x1000000 * (uintptr_t)(p + 1) + pos[p], 4, 0);
            pos[p] = (pos[p] + 4) % (2u << 20);
        } else {
            uintptr_t a = BASE + (uintptr_t)((r >> 8) % (64 << 10)) * 1;
            sim_access(s, p, a & ~(uintptr_t)3, (r >> 40) % 2 ? 4 : 16, (r >> 32) % 3 == 0);
        }
    }
}

/* ---- classification ---- */

/* Direct mapped, 16 lines: A and B share a set (conflict: a fully
 * associative cache of 16 lines holds both), then 32 fresh lines twice (the
 * fully associative cache misses them too: capacity). */
static void test_capacity_vs_conflict_cycle(void **st)
{
    (void)st;
    sim_ctx *s = synthetic(1024, 64, 1, 1, 1);
    uintptr_t a = BASE, b = BASE + 16 * 64;
    for (int i = 0; i < 3; i++) {
        sim_access(s, 0, a, 4, 0);
        sim_access(s, 0, b, 4, 0);
    }
    for (int round = 0; round < 2; round++)
        for (int i = 0; i < 32; i++)
            sim_access(s, 0, BASE + 0x10000 + (uintptr_t)i * 64, 4, 0);
    sim_counts c = total(s, 0);
    assert_int_equal(c.kind[SIM_COLD], 34);
    assert_int_equal(c.kind[SIM_CONFLICT], 4);
    assert_int_equal(c.kind[SIM_CAPACITY], 32);
    assert_int_equal(c.misses, 70);
    assert_int_equal(c.refs, 70);
    sim_destroy(s);
}

static void test_uniprocessor_has_no_sharing(void **st)
{
    (void)st;
    sim_ctx *s = synthetic(16 << 10, 64, 2, 1, 1);
    drive(s, 1, 200000, 7);
    sim_counts c = total(s, 0);
    assert_true(c.misses > 1000);
    assert_true(c.writes > 1000);
    assert_int_equal(c.kind[SIM_TRUE_SHARING], 0);
    assert_int_equal(c.kind[SIM_FALSE_SHARING], 0);
    assert_int_equal(c.upgrades, 0);
    assert_int_equal(c.remote_2hop + c.remote_3hop, 0);
    assert_true(c.kind[SIM_CAPACITY] + c.kind[SIM_CONFLICT] > 0);
    sim_destroy(s);
}

static void test_categories_sum_to_misses(void **st)
{
    (void)st;
    sim_ctx *s = synthetic(16 << 10, 64, 4, 1, 8);
    drive(s, 8, 300000, 11);
    sim_stats stats;
    sw_error err = { { 0 }, 0 };
    sim_stats_get(s, 0, &stats);
    if (sim_stats_check(&stats, &err))
        fail_msg("%s", err.msg);
    sim_counts c;
    sim_stats_sum(&stats, -1, &c);
    uint64_t sum = 0;
    for (int k = 0; k < SIM_NKINDS; k++) {
        assert_true(c.kind[k] > 0);     /* every category occurs in this stream */
        sum += c.kind[k];
    }
    assert_int_equal(sum, c.misses);
    assert_true(c.upgrades > 0);
    /* The checker does catch a mismatch. */
    stats.c[3][0].kind[SIM_COLD]++;
    assert_int_equal(sim_stats_check(&stats, &err), -1);
    assert_non_null(strstr(err.msg, "processor 3"));
    sim_destroy(s);
}

static void test_two_runs_identical(void **st)
{
    (void)st;
    sim_stats a, b;
    for (int r = 0; r < 2; r++) {
        sim_ctx *s = synthetic(32 << 10, 64, 4, 2, 8);
        drive(s, 8, 200000, 3);
        sim_stats_get(s, 0, r ? &b : &a);
        sim_destroy(s);
    }
    assert_memory_equal(&a, &b, sizeof a);
    sim_counts c;
    sim_stats_sum(&a, -1, &c);
    assert_true(c.kind[SIM_TRUE_SHARING] > 0);
}

/* ---- location ---- */

/* Two nodes of two processors, 4 KB pages round-robin: page k's home is
 * node k % 2. */
static void test_local_remote_two_nodes(void **st)
{
    (void)st;
    sim_ctx *s = synthetic(64 << 10, 64, 4, 2, 4);
    uintptr_t page0 = BASE, page1 = BASE + 4096;     /* BASE's page number is even */
    assert_int_equal(sim_access(s, 0, page0, 4, 0), 70);            /* home is my node */
    assert_int_equal(sim_access(s, 0, page1, 4, 0), 210);           /* remote home, clean */
    assert_int_equal(sim_access(s, 1, page1 + 64, 4, 1), 210);      /* p1 (node 0) dirties a page-1 line */
    assert_int_equal(sim_access(s, 0, page1 + 64, 4, 0), 70);       /* dirty in my own node */
    assert_int_equal(sim_access(s, 2, page0 + 128, 4, 1), 210);     /* p2 (node 1) dirties a page-0 line */
    assert_int_equal(sim_access(s, 0, page0 + 128, 4, 0), 210);     /* home mine, dirty remote: 2 hops */
    assert_int_equal(sim_access(s, 0, page0, 4, 0), 1);             /* hit */
    sim_counts c = total(s, 0);
    assert_int_equal(c.local, 2);
    assert_int_equal(c.remote_2hop, 4);
    assert_int_equal(c.remote_3hop, 0);     /* two nodes: no third one to hold it */
    sim_destroy(s);

    /* Three nodes: dirty in a node that is neither home nor requester. */
    s = synthetic(64 << 10, 64, 4, 1, 3);
    uintptr_t page2 = BASE + 2 * 4096;      /* BASE page number % 3 == 1, so this is home 0 */
    uintptr_t home2 = BASE + 4096;          /* (0x101 + 1) % 3 = 2 */
    assert_int_equal(sim_access(s, 1, home2, 4, 1), 210);
    assert_int_equal(sim_access(s, 0, home2, 4, 0), 280);
    assert_int_equal(sim_access(s, 0, page2, 4, 0), 70);
    c = total(s, 0);
    assert_int_equal(c.remote_3hop, 1);
    sim_destroy(s);
}

/* ---- page coherence ---- */

/* Page machines: hardware coherence inside a node, HLRC between nodes
 * (the protocol's own cases are in test_sim_hlrc.c). */
static void test_svm_page_granularity(void **st)
{
    (void)st;
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    if (sim_machine_load("machines/svm.machine", &m, &err))
        fail_msg("%s", err.msg);
    sim_ctx *s = sim_create(&m, 8, NULL, 1, &err);      /* 2 nodes of 4 */
    if (!s)
        fail_msg("%s", err.msg);
    uint64_t clocks[8] = { 0 };
    sim_bind_clocks(s, clocks);
    uintptr_t page = BASE;                  /* even page: home node 0 */
    assert_true(sim_access(s, 0, page, 4, 1) < m.svm.fault_trap);          /* home node: local */
    assert_true(sim_access(s, 4, page + 2048, 4, 0) > 2 * m.svm.fault_trap); /* node 1 fetches the page */
    clocks[5] = 1000000;                    /* after the page's transfer */
    assert_true(sim_access(s, 5, page + 3072, 4, 0) < m.svm.fault_trap);   /* same node: page present */
    sim_access(s, 0, page, 4, 1);           /* write hit at home: nobody in node 0 shares the line */
    assert_int_equal(sim_access(s, 4, page + 2048, 4, 0), m.level[0].hit);  /* node 1 keeps its copy: lazy */
    sim_counts c = total(s, 0);
    assert_int_equal(c.upgrades, 0);
    assert_int_equal(c.kind[SIM_COLD], 3);
    assert_int_equal(c.misses, 3);
    assert_int_equal(c.page_faults, 1);
    assert_int_equal(c.remote_2hop, 1);     /* the miss that needed a page fault */
    assert_int_equal(c.local, 2);
    sim_destroy(s);

    /* Inside a node the hardware is coherent: a node mate's write
     * invalidates, the next read is a sharing miss (words 0 and 1 of a line). */
    s = sim_create(&m, 8, NULL, 1, &err);
    assert_non_null(s);
    sim_access(s, 1, page + 4, 4, 0);
    sim_access(s, 0, page, 4, 1);
    sim_access(s, 1, page + 4, 4, 0);
    c = total(s, 0);
    assert_int_equal(c.kind[SIM_FALSE_SHARING], 1);
    sim_destroy(s);
}

/* ---- several cache configurations in one pass ---- */

static void test_views_match_separate_runs(void **st)
{
    (void)st;
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    if (sim_machine_load("sim-dsm", &m, &err))
        fail_msg("%s", err.msg);
    const sim_view_spec views[3] = { { 1 << 20, 0 }, { 16 << 10, 0 }, { 4 << 10, 2 } };
    sim_ctx *all = sim_create(&m, 4, views, 3, &err);
    if (!all)
        fail_msg("%s", err.msg);
    drive(all, 4, 150000, 5);
    for (int v = 0; v < 3; v++) {
        sim_ctx *one = sim_create(&m, 4, &views[v], 1, &err);
        if (!one)
            fail_msg("%s", err.msg);
        drive(one, 4, 150000, 5);
        sim_stats a, b;
        sim_stats_get(all, v, &a);
        sim_stats_get(one, 0, &b);
        for (int p = 0; p < 4; p++)
            for (int ph = 0; ph < SIM_NPHASES; ph++) {
                const sim_counts *x = &a.c[p][ph], *y = &b.c[p][ph];
                assert_int_equal(x->refs, y->refs);
                assert_int_equal(x->misses, y->misses);
                assert_memory_equal(x->kind, y->kind, sizeof x->kind);
                assert_int_equal(x->upgrades, y->upgrades);
                assert_int_equal(x->remote_2hop, y->remote_2hop);
            }
        sim_destroy(one);
    }
    /* Smaller caches miss more here. */
    sim_counts big = total(all, 0), small = total(all, 2);
    assert_true(small.misses > big.misses);
    assert_true(small.kind[SIM_CAPACITY] + small.kind[SIM_CONFLICT] > big.kind[SIM_CAPACITY] + big.kind[SIM_CONFLICT]);
    sim_destroy(all);
}

/* ---- the fully associative shadow against a plain LRU list ---- */

/* A naive model of one processor's caches: an A-way LRU cache of C lines
 * and a fully associative LRU list of C lines, for capacity vs conflict. */
typedef struct naive {
    int C, A, nfa;
    uint64_t sa[64][64];    /* per set, MRU first; 0 = empty (lines are + 1) */
    uint64_t fa[64];
    uint64_t cold, capacity, conflict, coherence;
    uint64_t seen[4096], lost[4096];
} naive;

static int list_touch(uint64_t *l, int n, int cap, uint64_t x, int *hit)
{
    int i = 0;
    while (i < n && l[i] != x)
        i++;
    *hit = i < n;
    if (i == n) {
        if (n < cap)
            n++;
        i = n - 1;
    }
    memmove(l + 1, l, (size_t)i * sizeof *l);
    l[0] = x;
    return n;
}

static void list_drop(uint64_t *l, int *n, uint64_t x)
{
    for (int i = 0; i < *n; i++)
        if (l[i] == x) {
            memmove(l + i, l + i + 1, (size_t)(*n - 1 - i) * sizeof *l);
            (*n)--;
            return;
        }
}

static void naive_ref(naive *m, uint64_t line)
{
    uint64_t x = line + 1;
    int nsets = m->C / m->A, set = (int)(line % (uint64_t)nsets), n = 0, sa_hit, fa_hit;
    while (n < m->A && m->sa[set][n])
        n++;
    list_touch(m->sa[set], n, m->A, x, &sa_hit);
    m->nfa = list_touch(m->fa, m->nfa, m->C, x, &fa_hit);
    if (sa_hit)
        return;
    if (!m->seen[line])
        m->cold++;
    else if (m->lost[line])
        m->coherence++;
    else if (fa_hit)
        m->conflict++;
    else
        m->capacity++;
    m->seen[line] = 1;
    m->lost[line] = 0;
}

static void naive_invalidate(naive *m, uint64_t line)
{
    uint64_t x = line + 1;
    int nsets = m->C / m->A, set = (int)(line % (uint64_t)nsets), n = 0;
    while (n < m->A && m->sa[set][n])
        n++;
    int had = 0;
    for (int i = 0; i < n; i++)
        had |= m->sa[set][i] == x;
    if (!had)
        return;             /* not a sharer: nothing to invalidate (the shadow keeps it too) */
    list_drop(m->sa[set], &n, x);
    m->sa[set][n] = 0;
    list_drop(m->fa, &m->nfa, x);
    m->lost[line] = 1;
}

/* Processor 0 reads a skewed random stream over 1000 lines through a
 * 32-line 2-way cache (the shadow compacts its log every few hundred
 * touches); processor 1 writes now and then, invalidating processor 0's
 * copy when it has one (then the shadow drops the line too, as the notes
 * say). Capacity, conflict and cold misses of processor 0 must be the plain
 * model's; its coherence misses are the sharing ones. */
static void test_shadow_is_exact_lru(void **st)
{
    (void)st;
    static naive m;
    memset(&m, 0, sizeof m);
    m.C = 32;
    m.A = 2;
    sim_ctx *s = synthetic(32 * 64, 64, 2, 1, 2);
    uint64_t x = 12345;
    for (int i = 0; i < 200000; i++) {
        uint64_t r = xorshift(&x);
        /* mostly a hot set of 48 lines, sometimes anywhere in 1000 */
        uint64_t line = (r & 3) ? (r >> 8) % 48 : (r >> 8) % 1000;
        if ((r >> 40) % 50 == 0) {
            sim_access(s, 1, BASE + line * 64, 4, 1);
            naive_invalidate(&m, line);
        } else {
            sim_access(s, 0, BASE + line * 64, 4, 0);
            naive_ref(&m, line);
        }
    }
    sim_stats stt;
    sim_stats_get(s, 0, &stt);
    sim_counts c = { 0 };
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        for (int k = 0; k < SIM_NKINDS; k++)
            c.kind[k] += stt.c[0][ph].kind[k];
    }
    assert_true(m.capacity > 1000 && m.conflict > 1000 && m.coherence > 100);
    assert_int_equal(c.kind[SIM_COLD], m.cold);
    assert_int_equal(c.kind[SIM_CAPACITY], m.capacity);
    assert_int_equal(c.kind[SIM_CONFLICT], m.conflict);
    assert_int_equal(c.kind[SIM_TRUE_SHARING] + c.kind[SIM_FALSE_SHARING], m.coherence);
    sim_destroy(s);
}

/* ---- references per word ---- */

/* An access is as many references as the 4-byte words it covers; a line it
 * touches misses once at most. */
static void test_refs_are_words(void **st)
{
    (void)st;
    sim_ctx *s = synthetic(64 << 10, 64, 4, 1, 1);
    sim_access(s, 0, BASE, 16, 0);              /* a pixel: 4 words, line 0 */
    sim_counts c = total(s, 0);
    assert_int_equal(c.refs, 4);
    assert_int_equal(c.misses, 1);
    sim_access(s, 0, BASE + 8, 256, 0);         /* words 2..65: lines 0..4 */
    c = total(s, 0);
    assert_int_equal(c.refs, 4 + 64);
    assert_int_equal(c.misses, 1 + 4);
    sim_access(s, 0, BASE + 3, 2, 0);           /* bytes 3 and 4: words 0 and 1 */
    sim_access(s, 0, BASE + 64 * 8, 12, 1);     /* a store of 3 words, a new line */
    c = total(s, 0);
    assert_int_equal(c.refs, 4 + 64 + 2 + 3);
    assert_int_equal(c.writes, 3);
    assert_int_equal(c.misses, 6);
    sim_destroy(s);

    /* With a filter level, its hits are counted in words too. */
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_machine_load("dash", &m, &err), 0);    /* 16 B lines at L1 and L2 */
    s = sim_create(&m, 1, NULL, 1, &err);
    assert_non_null(s);
    sim_access(s, 0, BASE, 64, 0);              /* 4 lines: 4 misses, 16 words */
    sim_access(s, 0, BASE, 64, 0);              /* again: 16 words served by L1 */
    c = total(s, 0);
    assert_int_equal(c.refs, 32);
    assert_int_equal(c.misses, 4);
    assert_int_equal(c.filter_hits, 16);
    sim_destroy(s);
}

/* ---- working sets in one pass ---- */

/* Runs the mixed stream on machine m (P processors; on page machines with
 * a release and an acquire of everybody's vector time every 20000
 * references, so write notices invalidate pages too). */
static void drive_sync(sim_ctx *s, int nprocs, int n, uint64_t seed)
{
    for (int part = 0; part < n / 20000; part++) {
        drive(s, nprocs, 20000, seed + (uint64_t)part);
        if (!sim_is_hlrc(s))
            continue;
        uint32_t all[SIM_MAX_PROCS] = { 0 };
        for (int p = 0; p < nprocs; p++) {
            sim_release(s, p, 0);
            uint32_t vc[SIM_MAX_PROCS];
            sim_vector_time(s, p, vc);
            for (int q = 0; q < nprocs; q++)
                if (vc[q] > all[q])
                    all[q] = vc[q];
        }
        for (int p = 0; p < nprocs; p++)
            sim_acquire(s, p, all, 0);
    }
}

/* The one-pass sweep counts, at every size, exactly the misses of a
 * separate simulation of that size (same stream), per processor and per
 * phase; checked at three sizes, on a directory machine and on the page
 * machine (coherence inside nodes, invalidations by write notices). */
static void test_working_sets_match_separate_runs(void **st)
{
    (void)st;
    const char *machines[2] = { "sim-dsm", "svm" };
    const int procs[2] = { 4, 8 };
    for (int mi = 0; mi < 2; mi++) {
        sim_machine m;
        sw_error err = { { 0 }, 0 };
        if (sim_machine_load(machines[mi], &m, &err))
            fail_msg("%s", err.msg);
        const int P = procs[mi];
        uint64_t sizes[11];
        for (int k = 0; k < 11; k++)
            sizes[k] = 1024ULL << k;            /* 1 KB .. 1 MB */
        sim_ctx *all = sim_create(&m, P, NULL, 1, &err);
        assert_non_null(all);
        assert_int_equal(sim_enable_working_sets(all, sizes, 11, 0, &err), 0);
        drive_sync(all, P, 160000, 9);
        sim_wset_stats ws;
        assert_int_equal(sim_working_sets_get(all, &ws), 11);
        if (sim_is_hlrc(all))
            assert_true(total(all, 0).page_invals > 0);
        const int check[3] = { 2, 6, 9 };     /* 4 KB, 64 KB, 512 KB */
        uint64_t prev = UINT64_MAX;
        for (int i = 0; i < 3; i++) {
            int k = check[i];
            const sim_view_spec one = { sizes[k], 0 };
            sim_ctx *sep = sim_create(&m, P, &one, 1, &err);
            assert_non_null(sep);
            drive_sync(sep, P, 160000, 9);
            sim_stats a;
            sim_stats_get(sep, 0, &a);
            uint64_t sum = 0;
            for (int ph = 0; ph < SIM_NPHASES; ph++) {
                sim_counts c;
                sim_stats_sum(&a, ph, &c);
                if (c.misses != ws.misses[k][ph])
                    fail_msg("%s, %llu B, phase %s: one pass %llu misses, separate %llu", machines[mi],
                             (unsigned long long)sizes[k], sim_phase_name((sim_phase)ph),
                             (unsigned long long)ws.misses[k][ph], (unsigned long long)c.misses);
                sum += c.misses;
            }
            for (int p = 0; p < P; p++) {
                uint64_t mp = 0;
                for (int ph = 0; ph < SIM_NPHASES; ph++)
                    mp += a.c[p][ph].misses;
                assert_int_equal(ws.proc_misses[k][p], mp);
            }
            assert_true(sum < prev);            /* larger caches miss less here */
            prev = sum;
            sim_destroy(sep);
        }
        /* the machine's own size is the primary cache itself */
        int own = -1;
        for (int k = 0; k < 11; k++)
            if (sizes[k] == m.level[m.nlevels - 1].size)
                own = k;
        if (own >= 0) {
            uint64_t sum = 0;
            for (int ph = 0; ph < SIM_NPHASES; ph++)
                sum += ws.misses[own][ph];
            assert_int_equal(sum, total(all, 0).misses);
        }
        sim_destroy(all);
    }
    /* sizes must ascend and hold the associativity */
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_machine_load("sim-dsm", &m, &err), 0);
    sim_ctx *s = sim_create(&m, 2, NULL, 1, &err);
    const uint64_t bad[2] = { 4096, 2048 };
    assert_int_equal(sim_enable_working_sets(s, bad, 2, 0, &err), -1);
    const uint64_t tiny[1] = { 128 };
    assert_int_equal(sim_enable_working_sets(s, tiny, 1, 0, &err), -1);
    assert_non_null(strstr(err.msg, "128"));
    sim_destroy(s);
}

/* ---- machine files ---- */

static void test_shipped_machines(void **st)
{
    (void)st;
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    const char *names[] = { "dash", "challenge", "sim-dsm", "origin2000", "svm" };
    for (size_t i = 0; i < SW_ARRAY_LEN(names); i++) {
        if (sim_machine_load(names[i], &m, &err))
            fail_msg("%s: %s", names[i], err.msg);
        assert_string_equal(m.name, names[i]);
        assert_true(m.busy.voxel > 0);
        sim_ctx *s = sim_create(&m, SW_MIN(32, m.max_procs), NULL, 1, &err);
        if (!s)
            fail_msg("%s: %s", names[i], err.msg);
        sim_destroy(s);
    }
    assert_int_equal(sim_machine_load("sim-dsm", &m, &err), 0);
    assert_int_equal(m.procs_per_node, 1);
    assert_int_equal(m.nlevels, 1);
    assert_int_equal(m.level[0].size, 1 << 20);
    assert_int_equal(m.level[0].line, 64);
    assert_int_equal(m.level[0].assoc, 4);
    assert_int_equal(m.lat.local, 70);
    assert_int_equal(m.lat.remote_2hop, 210);
    assert_int_equal(m.lat.remote_3hop, 280);
    assert_int_equal(sim_machine_load("dash", &m, &err), 0);
    assert_int_equal(m.procs_per_node, 4);
    assert_int_equal(m.level[0].size, 64 << 10);
    assert_int_equal(m.level[1].size, 256 << 10);
    assert_int_equal(m.level[1].line, 16);
    assert_int_equal(sim_machine_load("origin2000", &m, &err), 0);
    assert_int_equal(m.procs_per_node, 2);
    assert_int_equal(m.level[1].size, 4 << 20);
    assert_int_equal(m.level[1].assoc, 2);
    assert_int_equal(m.level[1].line, 128);
    assert_int_equal(sim_machine_load("challenge", &m, &err), 0);
    assert_int_equal(m.level[1].size, 1 << 20);
    assert_int_equal(m.level[1].line, 128);
    assert_true(m.contention.bus_occupancy > 0);
    assert_int_equal(sim_machine_load("svm", &m, &err), 0);
    assert_int_equal(m.coherence, SIM_COHERENCE_PAGE);
    assert_int_equal(m.page_size, 4096);
    assert_int_equal(m.procs_per_node, 4);
    assert_int_equal(m.level[0].size, 8 << 10);
    assert_int_equal(m.level[0].assoc, 1);
    assert_int_equal(m.level[0].write_policy, SIM_WRITE_THROUGH);
    assert_int_equal(m.level[1].size, 512 << 10);
    assert_int_equal(m.level[1].line, 32);
    assert_int_equal(m.level[1].assoc, 2);
    assert_int_equal(m.clock_mhz, 200);
    assert_true(m.svm.mem_bus_mb_s == 400 && m.svm.mem_bus_width == 8);
    assert_true(m.svm.io_bus_mb_s == 100 && m.svm.io_bus_width == 4);

    assert_int_equal(sim_machine_load("no-such-machine", &m, &err), -1);
    assert_non_null(strstr(err.msg, "no-such-machine"));
    assert_int_equal(err.usage, 1);
}

static const char *good_machine =
    "[machine]\nname = t\nclock_mhz = 100\nprocs_per_node = 1\nmax_procs = 8\n"
    "coherence = line\nplacement = first-touch\npage_size = 4K\n"
    "[L1]\nsize = 32K\nline = 32\nassoc = 2\nwrite_policy = back\nhit = 1\n"
    "[latency]\nlocal = 10\nremote_2hop = 20\nremote_3hop = 30\n"
    "[busy]\nvoxel = 1\npixel_warped = 1\nrun = 1\npixel_skipped = 1\n";

/* Writes text to dir/name and loads it; returns the loader's result. */
static int load_text(const char *dir, const char *text, sim_machine *m, sw_error *err, char *path, size_t n)
{
    snprintf(path, n, "%s/t.machine", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return sim_machine_load(path, m, err);
}

static char *replace(const char *text, const char *from, const char *to)
{
    static char buf[4096];
    const char *at = strstr(text, from);
    assert_non_null(at);
    snprintf(buf, sizeof buf, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
    return buf;
}

static void expect_error(const char *dir, const char *text, const char *where_key)
{
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    char path[512], want[600];
    assert_int_equal(load_text(dir, text, &m, &err, path, sizeof path), -1);
    snprintf(want, sizeof want, "%s:%s", path, where_key);
    if (strncmp(err.msg, want, strlen(want)))
        fail_msg("expected '%s...', got '%s'", want, err.msg);
}

static void test_machine_file_errors(void **st)
{
    (void)st;
    char dir[] = "/tmp/sw-sim-test-XXXXXX";
    assert_non_null(mkdtemp(dir));
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    char path[512];
    assert_int_equal(load_text(dir, good_machine, &m, &err, path, sizeof path), 0);
    assert_int_equal(m.placement, SIM_PLACE_FIRST_TOUCH);
    assert_int_equal(m.lat.upgrade, 20);    /* defaults to the 2-hop latency */

    expect_error(dir, replace(good_machine, "hit = 1\n", "hit = 1\nbogus = 3\n"), "15: key 'bogus': unknown");
    expect_error(dir, replace(good_machine, "assoc = 2", "assoc = two"), "12: key 'assoc': 'two' is not a number");
    expect_error(dir, replace(good_machine, "size = 32K", "size = 33K"), "10: key 'size': 33K is not a power of two");
    expect_error(dir, replace(good_machine, "remote_3hop = 30\n", ""), "15: key 'remote_3hop': missing");
    expect_error(dir, replace(good_machine, "coherence = line", "coherence = word"), "6: key 'coherence'");
    expect_error(dir, replace(good_machine, "max_procs = 8", "max_procs = 65"), "5: key 'max_procs': 65 is outside");
    expect_error(dir, replace(good_machine, "[busy]", "[bus]"), "19: unknown section [bus]");
    expect_error(dir, replace(good_machine, "assoc = 2", "assoc = 2048"), "9: key 'size'");
    expect_error(dir, replace(good_machine, "[latency]\n", "[latency]\nlocal = 5\n"), "17: key 'local': repeated");
    /* found by fuzz_machine (tests/fuzz/corpus/machine/finding-page-machine-without-levels):
     * a machine without any cache section used to parse, with 0 levels */
    {
        char *nolevels = strdup(replace(good_machine, "[L1]\nsize = 32K\nline = 32\nassoc = 2\nwrite_policy = back\nhit = 1\n", ""));
        sim_machine m2;
        char p2[512];
        assert_int_equal(load_text(dir, nolevels, &m2, &err, p2, sizeof p2), -1);
        assert_non_null(strstr(err.msg, "needs at least a section [L1]"));
        free(nolevels);
    }

    /* Overrides for sweeps. */
    assert_int_equal(sim_machine_load("sim-dsm", &m, &err), 0);
    assert_int_equal(sim_machine_override(&m, 32 << 10, 128, 2, &err), 0);
    assert_int_equal(m.level[0].size, 32 << 10);
    assert_int_equal(m.level[0].line, 128);
    assert_int_equal(m.level[0].assoc, 2);
    assert_int_equal(sim_machine_override(&m, 3000, 0, 0, &err), -1);
    assert_int_equal(err.usage, 1);
    assert_int_equal(sim_machine_override(&m, 1024, 0, 16, &err), -1);

    unlink(path);
    assert_int_equal(rmdir(dir), 0);
}

static void test_parse_size(void **st)
{
    (void)st;
    uint64_t v;
    assert_int_equal(sim_parse_size("64K", &v), 0);
    assert_int_equal(v, 65536);
    assert_int_equal(sim_parse_size("1MB", &v), 0);
    assert_int_equal(v, 1 << 20);
    assert_int_equal(sim_parse_size("4096", &v), 0);
    assert_int_equal(v, 4096);
    assert_int_equal(sim_parse_size("-1", &v), -1);
    assert_int_equal(sim_parse_size("1Q", &v), -1);
    assert_int_equal(sim_parse_size("", &v), -1);
}

static void test_bad_create(void **st)
{
    (void)st;
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sim_machine_load("dash", &m, &err), 0);
    assert_null(sim_create(&m, 0, NULL, 1, &err));
    assert_null(sim_create(&m, 65, NULL, 1, &err));
    const sim_view_spec bad = { 3000, 0 };
    assert_null(sim_create(&m, 4, &bad, 1, &err));
    assert_non_null(strstr(err.msg, "3000"));
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_false_sharing),
    cmocka_unit_test(test_true_sharing),
    cmocka_unit_test(test_true_sharing_late),
    cmocka_unit_test(test_since_last_essential),
    cmocka_unit_test(test_conflict),
    cmocka_unit_test(test_capacity),
    cmocka_unit_test(test_upgrade),
    cmocka_unit_test(test_selftest_all),
    cmocka_unit_test(test_capacity_vs_conflict_cycle),
    cmocka_unit_test(test_uniprocessor_has_no_sharing),
    cmocka_unit_test(test_categories_sum_to_misses),
    cmocka_unit_test(test_two_runs_identical),
    cmocka_unit_test(test_local_remote_two_nodes),
    cmocka_unit_test(test_svm_page_granularity),
    cmocka_unit_test(test_views_match_separate_runs),
    cmocka_unit_test(test_refs_are_words),
    cmocka_unit_test(test_shadow_is_exact_lru),
    cmocka_unit_test(test_working_sets_match_separate_runs),
    cmocka_unit_test(test_shipped_machines),
    cmocka_unit_test(test_machine_file_errors),
    cmocka_unit_test(test_parse_size),
    cmocka_unit_test(test_bad_create),
};

SW_TEST_MAIN("sim_cache", tests)
