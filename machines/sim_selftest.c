/*
 * sim_selftest — hand-built cases of MISS-CLASSIFICATION.md. Words are 4
 * bytes; "word w of line L" is address BASE + L * line + 4 * w.
 */
#include "sim_selftest.h"

#include <stdio.h>
#include <string.h>

#include "sim_cache.h"

#define BASE ((uintptr_t)0x100000)

int sim_machine_synthetic(sim_machine *m, uint64_t size, uint32_t line, uint32_t assoc, int procs_per_node,
                          sw_error *err)
{
    char text[1024];
    snprintf(text, sizeof text,
             "[machine]\nname = synthetic\nclock_mhz = 100\nprocs_per_node = %d\nmax_procs = 64\n"
             "coherence = line\nplacement = round-robin\npage_size = 4K\n"
             "[L1]\nsize = %llu\nline = %u\nassoc = %u\nwrite_policy = back\nhit = 1\n"
             "[latency]\nlocal = 70\nremote_2hop = 210\nremote_3hop = 280\n"
             "[busy]\nvoxel = 1\npixel_warped = 1\nrun = 1\npixel_skipped = 1\n",
             procs_per_node, (unsigned long long)size, line, assoc);
    return sim_machine_parse(text, "<synthetic>", m, err);
}

static uintptr_t word(uint32_t line_bytes, uint64_t line, uint32_t w)
{
    return BASE + (uintptr_t)(line * line_bytes) + 4u * w;
}

/* Compares proc's counts (all phases) with want[] and the upgrade count. */
static int expect(const sim_ctx *s, int proc, const uint64_t want[SIM_NKINDS], uint64_t upgrades, sw_error *err)
{
    sim_stats st;
    sim_stats_get(s, 0, &st);
    if (sim_stats_check(&st, err))
        return -1;
    sim_counts c = { 0 };
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        const sim_counts *x = &st.c[proc][ph];
        for (int k = 0; k < SIM_NKINDS; k++)
            c.kind[k] += x->kind[k];
        c.upgrades += x->upgrades;
    }
    for (int k = 0; k < SIM_NKINDS; k++)
        if (c.kind[k] != want[k])
            return sw_error_set(err, "processor %d: %s misses %llu, expected %llu", proc, sim_kind_name((sim_kind)k),
                                (unsigned long long)c.kind[k], (unsigned long long)want[k]);
    if (c.upgrades != upgrades)
        return sw_error_set(err, "processor %d: %llu upgrades, expected %llu", proc, (unsigned long long)c.upgrades,
                            (unsigned long long)upgrades);
    return 0;
}

static sim_ctx *make(uint64_t size, uint32_t line, uint32_t assoc, int nprocs, sw_error *err)
{
    sim_machine m;
    if (sim_machine_synthetic(&m, size, line, assoc, 1, err))
        return NULL;
    return sim_create(&m, nprocs, NULL, 1, err);
}

/* 1. p1 read word 1; p0 writes word 0; p1 reads word 1 again -> false sharing. */
static int case_false_sharing(sw_error *err)
{
    sim_ctx *s = make(64 << 10, 64, 4, 2, err);
    if (!s) return -1;
    sim_access(s, 1, word(64, 0, 1), 4, 0);
    sim_access(s, 0, word(64, 0, 0), 4, 1);
    sim_access(s, 1, word(64, 0, 1), 4, 0);
    const uint64_t p1[SIM_NKINDS] = { [SIM_COLD] = 1, [SIM_FALSE_SHARING] = 1 };
    const uint64_t p0[SIM_NKINDS] = { [SIM_COLD] = 1 };
    int rc = expect(s, 1, p1, 0, err) || expect(s, 0, p0, 0, err) ? -1 : 0;
    sim_destroy(s);
    return rc;
}

/* 2. p0 writes word 0; p1, which had the line, reads word 0 -> true sharing. */
static int case_true_sharing(sw_error *err)
{
    sim_ctx *s = make(64 << 10, 64, 4, 2, err);
    if (!s) return -1;
    sim_access(s, 1, word(64, 0, 0), 4, 0);
    sim_access(s, 0, word(64, 0, 0), 4, 1);
    sim_access(s, 1, word(64, 0, 0), 4, 0);
    const uint64_t p1[SIM_NKINDS] = { [SIM_COLD] = 1, [SIM_TRUE_SHARING] = 1 };
    int rc = expect(s, 1, p1, 0, err);
    sim_destroy(s);
    return rc;
}

/* 3. The coherence miss reads word 1 (not written); later in the same
 * residency p1 reads word 0, which p0 wrote -> true sharing, decided late. */
static int case_true_sharing_late(sw_error *err)
{
    sim_ctx *s = make(64 << 10, 64, 4, 2, err);
    if (!s) return -1;
    sim_access(s, 1, word(64, 0, 1), 4, 0);
    sim_access(s, 0, word(64, 0, 0), 4, 1);
    sim_access(s, 1, word(64, 0, 1), 4, 0);
    /* Judged now, the residency has touched nothing p0 wrote. */
    const uint64_t early[SIM_NKINDS] = { [SIM_COLD] = 1, [SIM_FALSE_SHARING] = 1 };
    int rc = expect(s, 1, early, 0, err);
    if (!rc) {
        sim_access(s, 1, word(64, 0, 0), 4, 0);
        const uint64_t late[SIM_NKINDS] = { [SIM_COLD] = 1, [SIM_TRUE_SHARING] = 1 };
        if (expect(s, 1, late, 0, err))
            rc = sw_error_prefix(err, "after reading the written word");
    }
    sim_destroy(s);
    return rc;
}

/* 4. After p1's true-sharing miss consumed p0's write to word 0, p0 writes
 * word 2 (invalidating p1) and p1 reads word 0 again: nothing new was written
 * to what p1 touches since its last essential miss -> false sharing. */
static int case_since_last_essential(sw_error *err)
{
    sim_ctx *s = make(64 << 10, 64, 4, 2, err);
    if (!s) return -1;
    sim_access(s, 1, word(64, 0, 0), 4, 0);
    sim_access(s, 0, word(64, 0, 0), 4, 1);
    sim_access(s, 1, word(64, 0, 0), 4, 0);   /* true sharing: consumes the write */
    sim_access(s, 0, word(64, 0, 2), 4, 1);   /* upgrade of p0 (p1 shares), invalidates p1 */
    sim_access(s, 1, word(64, 0, 0), 4, 0);   /* coherence miss, no new value for word 0 */
    const uint64_t p1[SIM_NKINDS] = { [SIM_COLD] = 1, [SIM_TRUE_SHARING] = 1, [SIM_FALSE_SHARING] = 1 };
    const uint64_t p0[SIM_NKINDS] = { [SIM_COLD] = 1 };
    int rc = expect(s, 1, p1, 0, err) || expect(s, 0, p0, 1, err) ? -1 : 0;
    sim_destroy(s);
    return rc;
}

/* 5. Five lines cycling through one set of a 4-way cache that is otherwise
 * empty: each reference after the first round misses, and a fully
 * associative cache of the same 16 lines would hold all five -> conflict. */
static int case_conflict(sw_error *err)
{
    sim_ctx *s = make(1024, 64, 4, 1, err);     /* 16 lines, 4 sets */
    if (!s) return -1;
    for (int round = 0; round < 3; round++)
        for (uint64_t i = 0; i < 5; i++)
            sim_access(s, 0, word(64, i * 4, 0), 4, 0);   /* stride of 4 lines: set 0 */
    const uint64_t want[SIM_NKINDS] = { [SIM_COLD] = 5, [SIM_CONFLICT] = 10 };
    int rc = expect(s, 0, want, 0, err);
    sim_destroy(s);
    return rc;
}

/* 6. Twenty lines cycling through a 16-line cache: the fully associative
 * cache misses them too -> capacity. */
static int case_capacity(sw_error *err)
{
    sim_ctx *s = make(1024, 64, 4, 1, err);
    if (!s) return -1;
    for (int round = 0; round < 3; round++)
        for (uint64_t i = 0; i < 20; i++)
            sim_access(s, 0, word(64, i, 0), 4, 0);
    const uint64_t want[SIM_NKINDS] = { [SIM_COLD] = 20, [SIM_CAPACITY] = 40 };
    int rc = expect(s, 0, want, 0, err);
    sim_destroy(s);
    return rc;
}

/* Upgrade: p0 and p1 read the line, p0 writes it: a write hit that must
 * invalidate p1, counted apart and not as a miss; p1's next read is a
 * coherence miss (true sharing: it reads the written word). */
static int case_upgrade(sw_error *err)
{
    sim_ctx *s = make(64 << 10, 64, 4, 2, err);
    if (!s) return -1;
    sim_access(s, 0, word(64, 0, 3), 4, 0);
    sim_access(s, 1, word(64, 0, 3), 4, 0);
    sim_access(s, 0, word(64, 0, 3), 4, 1);
    sim_access(s, 1, word(64, 0, 3), 4, 0);
    const uint64_t p0[SIM_NKINDS] = { [SIM_COLD] = 1 };
    const uint64_t p1[SIM_NKINDS] = { [SIM_COLD] = 1, [SIM_TRUE_SHARING] = 1 };
    int rc = expect(s, 0, p0, 1, err) || expect(s, 1, p1, 0, err) ? -1 : 0;
    sim_destroy(s);
    return rc;
}

typedef struct selftest_case {
    const char *name, *expect;
    int (*run)(sw_error *err);
} selftest_case;

static const selftest_case cases[] = {
    { "false-sharing", "p1 re-reads word 1 after p0 wrote word 0: false sharing", case_false_sharing },
    { "true-sharing", "p1 re-reads word 0 that p0 wrote: true sharing", case_true_sharing },
    { "true-sharing-late", "coherence miss on word 1, later word 0 that p0 wrote: true sharing at end of life",
      case_true_sharing_late },
    { "since-last-essential", "second coherence miss with no new write to the words read: false sharing",
      case_since_last_essential },
    { "conflict", "5 lines in one 4-way set: 5 cold, 10 conflict", case_conflict },
    { "capacity", "20 lines through a 16-line cache: 20 cold, 40 capacity", case_capacity },
    { "upgrade", "write hit on a shared line: 1 upgrade, no miss", case_upgrade },
};

int sim_selftest_count(void) { return (int)SW_ARRAY_LEN(cases); }
const char *sim_selftest_name(int i) { return i >= 0 && i < sim_selftest_count() ? cases[i].name : NULL; }
const char *sim_selftest_expect(int i) { return i >= 0 && i < sim_selftest_count() ? cases[i].expect : NULL; }

int sim_selftest_run(int i, sw_error *err)
{
    if (i < 0 || i >= sim_selftest_count())
        return sw_error_usage(err, "no self-test case %d", i);
    if (cases[i].run(err))
        return sw_error_prefix(err, "self-test '%s'", cases[i].name);
    return 0;
}

int sim_selftest_all(sw_error *err)
{
    for (int i = 0; i < sim_selftest_count(); i++)
        if (sim_selftest_run(i, err))
            return -1;
    return 0;
}
