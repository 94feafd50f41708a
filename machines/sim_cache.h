/*
 * sim_cache — the coherent cache engine of the simulator.
 *
 * One sim_ctx simulates P virtual processors (1..64) of a machine
 * (sim_machine.h): per-processor set-associative LRU caches, a directory
 * with invalidation (sharers mask, owner) or, on page machines, snooping
 * inside SMP nodes and the HLRC protocol between them (sim_hlrc.h), and the
 * miss classification of
 * ../shared/MISS-CLASSIFICATION.md (Dubois et al. 1993; Woo et al. 1995):
 * cold, capacity, conflict, true sharing, false sharing; upgrades apart.
 *
 * The renderer's hooks call sim_access() for every shared-data reference; it
 * returns the stall cycles of that reference (0 for a hit that costs nothing
 * beyond busy time is never returned: a hit costs the level's hit cycles).
 *
 * Views. A context holds 1..SIM_MAX_VIEWS cache configurations ("views") fed
 * by the same reference stream, each with the full classification (a few
 * configurations side by side; a working-set curve over many sizes is
 * cheaper with sim_enable_working_sets). View 0 is the primary one: only its latencies are
 * returned (and so only it drives the simulated clocks and the interleaving);
 * the other views count misses for that same interleaving. All views share
 * the machine's line size, node layout and page placement; they differ in
 * the coherent level's size and associativity.
 *
 * Choices made where the notes leave room (stated here once):
 *  - Words are 4 bytes; an access marks every word it covers.
 *  - References are counted per word: an access of n bytes is as many
 *    references as the 4-byte words it covers (a 16-byte pixel is 4, a
 *    scanline range of 256 bytes 64), as the loads and stores of a 1997
 *    processor would be. Misses and latencies are per line touched: the
 *    first word of a line pays the miss, the others hit. A hit costs the
 *    serving level's hit cycles once per line touched by the access.
 *  - A replacement miss that then touches a freshly written word is counted
 *    as capacity/conflict, not sharing (the notes' rule).
 *  - Reads and writes both can make a coherence residency essential.
 *  - True vs false sharing is decided when the residency ends (replacement,
 *    invalidation) or, for lines still resident, when statistics are read
 *    (sim_stats_get); a resident pending line is judged by what it touched
 *    so far. The category is charged to the processor and phase of the miss.
 *  - The coherent level sees every reference, also those that hit in a
 *    filter level above it (so its LRU order is that of the whole stream).
 *    Filter levels are kept inclusive: losing a line at the coherent level
 *    drops it from the filters of the processor that held it.
 *  - Write-through filter levels do not allocate on a write miss; stores are
 *    otherwise charged like loads (no write buffer model).
 *  - Location of a miss (line machines): local when the home node is the
 *    requester's and no other node holds the line dirty, or when a cache of
 *    the requester's own node holds it dirty (cache-to-cache inside the
 *    node); 3-hop when a node that is neither the home nor the requester
 *    holds it dirty; 2-hop otherwise. An upgrade costs `upgrade` cycles when
 *    the home is remote or another node shares the line, `local` otherwise.
 *  - Page machines (coherence = page, sim_hlrc.h): the last cache level is
 *    the classified one, kept coherent by hardware only among the
 *    processors of a node (a write invalidates the node mates' copies and
 *    nobody else's; other nodes keep stale copies until an acquire, as lazy
 *    release consistency allows), and between nodes by the HLRC protocol:
 *    an acquire that invalidates a page drops its lines from the node's
 *    caches, a coherence loss like any other (so sharing misses mean
 *    page-level sharing too). A miss is "local" when the node held the page
 *    and "remote" (counted as 2-hop) when it needed a page fault. A line
 *    fill holds the node's memory bus for the line's transfer time.
 *  - Contention on line machines (only when the machine has occupancies): a
 *    miss holds the bus (bus machines) and its home node's memory for the
 *    given cycles; requests queue first come first served on each resource's
 *    free time, with arrival time = the processor's simulated clock
 *    (sim_bind_clocks). Because processors run up to a quantum apart,
 *    arrival order is approximate within a quantum (as in Tango-Lite-style
 *    simulators).
 *
 * Working sets (sim_enable_working_sets, sim_wset.h): besides the views, the
 * misses of a whole sweep of cache sizes (up to SIM_WSET_MAX powers of two,
 * one associativity, the coherent line) for the same execution, counted in
 * one pass by LRU inclusion; equal to a view of each size.
 *
 * Per-line metadata lives in chunks of 256 consecutive coherence units,
 * allocated on first touch and found through a small hash of chunk numbers
 * (no registration of address ranges needed; never rehashed); the per-word
 * "written by another since my last essential miss" masks (one 64-bit mask
 * per word) are allocated only for lines that are written while P > 1, so
 * read-only data (the classified volume) costs ~10 bytes a line plus 24
 * bytes a line per view (per touched chunk: dense data is cheap, data
 * scattered one line per chunk costs the whole chunk). Nothing of the
 * directory exists when P = 1.
 */
#ifndef SIM_CACHE_H
#define SIM_CACHE_H

#include <stdint.h>

#include "sim_machine.h"
#include "sw_util.h"

#define SIM_MAX_VIEWS 16
#define SIM_WSET_MAX 24

typedef enum {
    SIM_COLD, SIM_CAPACITY, SIM_CONFLICT, SIM_TRUE_SHARING, SIM_FALSE_SHARING, SIM_NKINDS
} sim_kind;

typedef enum {
    SIM_PHASE_COMPOSITE, SIM_PHASE_WARP, SIM_PHASE_PROFILE, SIM_PHASE_PARTITION,
    SIM_PHASE_SYNC, SIM_PHASE_OTHER, SIM_NPHASES
} sim_phase;

const char *sim_kind_name(sim_kind k);      /* "cold", "capacity", ... */
const char *sim_phase_name(sim_phase p);    /* "composite", "warp", ... */

typedef struct sim_counts {
    uint64_t refs, writes;          /* 4-byte words loaded and stored */
    uint64_t misses;                /* at the coherent level */
    uint64_t kind[SIM_NKINDS];      /* sums to misses once stats are read */
    uint64_t upgrades;              /* write hits that invalidated others */
    uint64_t local, remote_2hop, remote_3hop;   /* misses by where satisfied */
    uint64_t filter_hits;           /* references served above the coherent level */
    uint64_t stall_cycles;          /* latency charged (primary view) */
    uint64_t contention_cycles;     /* part of stall_cycles spent queueing */
    /* page machines (HLRC), primary view only */
    uint64_t page_faults;           /* remote page fetches */
    uint64_t twins;                 /* write faults that made a twin */
    uint64_t diffs, diff_bytes;     /* diffs sent to homes (releases and flushes) */
    uint64_t page_invals;           /* node copies invalidated by write notices */
    uint64_t messages;              /* protocol messages sent */
    uint64_t data_cycles;           /* part of stall_cycles waiting for remote pages */
    uint64_t diff_cycles;           /* write faults, twins, diffs at releases (part of the
                                     * stall of accesses, the rest of the releaser's time) */
} sim_counts;

typedef struct sim_stats {
    int nprocs;
    uint64_t cache_size;            /* the view's coherent-level size and ways */
    uint32_t line, assoc;
    sim_counts c[SIM_MAX_PROCS][SIM_NPHASES];
} sim_stats;

/* A view: the coherent level's size and associativity (0 = the machine's). */
typedef struct sim_view_spec {
    uint64_t size;
    uint32_t assoc;
} sim_view_spec;

typedef struct sim_ctx sim_ctx;

/* Creates a context for nprocs virtual processors of machine m (copied).
 * views may be NULL (one view, the machine's configuration). */
sim_ctx *sim_create(const sim_machine *m, int nprocs, const sim_view_spec *views, int nviews,
                    sw_error *err);
void sim_destroy(sim_ctx *s);

/* The phase subsequent references of proc are charged to. */
void sim_set_phase(sim_ctx *s, int proc, sim_phase phase);
sim_phase sim_get_phase(const sim_ctx *s, int proc);

/* One reference of `bytes` at addr (split at line boundaries). Returns the
 * stall cycles of the primary view. Only fails by aborting on out of memory
 * inside the metadata table (reported through sim_error()). */
uint32_t sim_access(sim_ctx *s, int proc, uintptr_t addr, uint32_t bytes, int is_write);

/* Simulated clocks (one per processor) used as arrival times by the
 * contention model; without it contention is computed at time 0. */
void sim_bind_clocks(sim_ctx *s, const uint64_t *clocks);
/* Frees the bus and memories (the contention model's reservations): for a
 * new run whose clocks start again from 0 (sim_sched_run resets them). */
void sim_contention_reset(sim_ctx *s);

/* Non-NULL after the metadata table could not grow (out of memory): the
 * simulation stopped counting; the message says why. */
const char *sim_error(const sim_ctx *s);

int sim_nviews(const sim_ctx *s);
int sim_nprocs(const sim_ctx *s);
const sim_machine *sim_get_machine(const sim_ctx *s);

/* Statistics of a view, with resident lines' pending sharing misses judged
 * as of now. Does not change the simulation. */
void sim_stats_get(const sim_ctx *s, int view, sim_stats *out);

/* Sum over processors and phases (phase < 0: all phases, else that one). */
void sim_stats_sum(const sim_stats *st, int phase, sim_counts *out);

/* Checks that the categories add up to the misses for every processor and
 * phase (and that local + remote = misses). 0 or -1 with the first mismatch. */
int sim_stats_check(const sim_stats *st, sw_error *err);

/* Host memory the context holds, in bytes (tables, caches, shadows). */
uint64_t sim_memory_bytes(const sim_ctx *s);

/* ---- working sets in one pass ---- */

typedef struct sim_wset_stats {
    int nsizes;
    uint32_t line, assoc;
    uint64_t size[SIM_WSET_MAX];
    uint64_t misses[SIM_WSET_MAX][SIM_NPHASES];         /* all processors */
    uint64_t proc_misses[SIM_WSET_MAX][SIM_MAX_PROCS];  /* all phases */
} sim_wset_stats;

/* Counts the misses of every size in `sizes` (ascending powers of two, at
 * most SIM_WSET_MAX) of an `assoc`-way cache (0: the coherent level's) with
 * the coherent line, at the coherent level's place, for the execution that
 * follows. Call before the first access. 0 or -1 with err. */
int sim_enable_working_sets(sim_ctx *s, const uint64_t *sizes, int nsizes, uint32_t assoc, sw_error *err);
/* 0 when working sets are off. */
int sim_working_sets_get(const sim_ctx *s, sim_wset_stats *out);

/* ---- software coherence (page machines), for the scheduler ---- */

/* 1 on a page machine (HLRC): synchronization is by messages and
 * releases/acquires below; 0 on line machines (sync is memory references). */
int sim_is_hlrc(const sim_ctx *s);
int sim_node_of(const sim_ctx *s, int proc);
int sim_nnodes(const sim_ctx *s);
/* A release by proc at `now` (closes its interval, sends its diffs):
 * cycles it takes. 0 on line machines. */
uint64_t sim_release(sim_ctx *s, int proc, uint64_t now);
/* An acquire of a release whose vector time is vc (NULL: nothing new):
 * cycles of the invalidations it applies. */
uint64_t sim_acquire(sim_ctx *s, int proc, const uint32_t *vc, uint64_t now);
/* proc's vector time now (nprocs entries), copied into out. */
void sim_vector_time(const sim_ctx *s, int proc, uint32_t *out);
/* Arrival time at node `to` of a protocol message of `bytes` payload that
 * node `from` sends at `now` (counted for proc, in its current phase). */
uint64_t sim_message(sim_ctx *s, int proc, int from, int to, uint32_t bytes, uint64_t now);

/* Page faults by segment of the simulated address space, all processors,
 * since creation: segment g holds the addresses [g << SIM_SEG_SHIFT,
 * (g + 1) << SIM_SEG_SHIFT) for g < SIM_SEGS - 1 (the backend's address map
 * puts its region i in segment i + 1, sim_kernels.h), the last one every
 * address above (the engine's bookkeeping, the sync objects). A refetch is
 * a fault on a page the node held before: its copy was invalidated by a
 * write notice (nodes never evict pages, sim_hlrc.h), so a buffer that is
 * only read has none. */
#define SIM_SEG_SHIFT 36
#define SIM_SEGS 34
typedef struct sim_page_seg {
    uint64_t faults, refetches;
    uint64_t data_cycles;           /* their part of the data wait */
    uint64_t invals;                /* node copies invalidated by write notices */
} sim_page_seg;
/* SIM_SEGS entries; NULL on line machines. */
const sim_page_seg *sim_page_segments(const sim_ctx *s);

#endif
