/*
 * sim_cache_int — the layout of a simulator context, shared by the access
 * path (sim_cache.c) and construction (sim_cache_ctx.c) only; see the top of
 * sim_cache.c for how it is organised. Not part of the API (sim_cache.h).
 */
#ifndef SIM_CACHE_INT_H
#define SIM_CACHE_INT_H

#include <stdint.h>

#include "sim_cache.h"
#include "sim_hlrc.h"
#include "sim_slab.h"
#include "sim_wset.h"

#define NIL UINT32_MAX

enum { ST_I = 0, ST_S = 1, ST_M = 2 };
enum { F_PENDING = 1, F_ESSENTIAL = 2 };
enum { WHY_REPLACED, WHY_INVALIDATED };
enum { LOC_LOCAL, LOC_REMOTE2, LOC_REMOTE3 };

/* key = line << 8 | phase << 4 | flags << 2 | state; phase: of the miss
 * that filled the way; an invalid way is all zero. */
typedef struct way {
    uint64_t key;
    uint32_t slot;      /* line-table slot (coherent caches only) */
    uint32_t lpos;      /* coherent caches: the shadow log position of the line's
                         * latest touch, NIL when the shadow no longer holds it */
} way;

static inline uint64_t w_line(const way *w) { return w->key >> 8; }
static inline unsigned w_state(const way *w) { return (unsigned)(w->key & 3); }
static inline unsigned w_flags(const way *w) { return (unsigned)(w->key >> 2 & 3); }
static inline unsigned w_phase(const way *w) { return (unsigned)(w->key >> 4 & 15); }
static inline void w_set_state(way *w, unsigned st) { w->key = (w->key & ~3ULL) | st; }
static inline void w_add_flags(way *w, unsigned f) { w->key |= (uint64_t)f << 2; }
static inline uint64_t w_make(uint64_t line, unsigned phase, unsigned state)
{
    return line << 8 | (uint64_t)phase << 4 | state;
}
static inline int w_is(const way *w, uint64_t line) { return (w->key >> 8) == line && (w->key & 3); }

/* A set is `stride` ways' room: its `assoc` ways, then (the views' caches,
 * which have a shadow) the set's shadow room, 2 (stride - assoc) fents:
 * [0].key counts the set's lines in the shadow's overflow table, [1, nroom]
 * are lines of the set that the shadow holds and the cache lost (FREE when
 * empty). A miss's victim enters the room of the set it is read from and
 * the missing line is looked for there: one host line for a 2-way set. */
typedef struct cache {
    uint32_t assoc, stride, nroom;
    uint64_t setmask;
    way *w;             /* (setmask + 1) * stride ways */
} cache;

/* The fully associative LRU shadow of one cache (same number of lines).
 * Its LRU order is an access log: a touch appends the line's line-table
 * slot and marks the position live (clearing the line's previous position),
 * so the LRU line is the oldest live entry. Where a line's latest position
 * is kept: in its way while the cache holds the line (a hit touches nothing
 * else), when only the shadow does in its set's room (see cache) or, when
 * that is full, in `tab` (open addressing on the slot, backward-shift
 * deletion). The log is compacted in place when full: at
 * most cap live entries of 8 cap + 64, so a compaction's lookups are a
 * seventh of the touches since the last one at most. Same order as a list,
 * exactly. Entries are keyed by the 32-bit slot, not the line, so a table
 * entry is 8 bytes and a log entry 4 (half the host cache misses' reach);
 * the line of a slot, where the cache must be searched, is the chunk's
 * first line (sim_ctx.cline) plus the offset. */
typedef struct fent {
    uint32_t key;       /* slot; FREE when empty */
    uint32_t lpos;
} fent;

#define FREE NIL

typedef struct shadow {
    uint32_t cap, count;            /* lines it can hold, lines it holds */
    uint64_t tmask;
    fent *tab;
    uint32_t *log;                  /* the slot of each touch */
    uint64_t *live;                 /* bit per log position */
    uint32_t lhead, ltail, lcap;    /* live entries lie in log[lhead, ltail) */
} shadow;

/* A line's directory entry in a view (32 bytes: never across two host
 * lines). mod: the entities whose copy is modified (on a page machine
 * several nodes' processors may hold it so; a miss downgrades its node
 * mates' copies from this, without searching every sharer's cache). */
typedef struct vmeta {
    uint64_t sharers, lost, mod;
    uint32_t nw;        /* index into the view's mask pool, NIL = never written */
    int32_t owner;      /* entity holding it modified, -1 none */
} vmeta;

/* Line table: the address space is cut into chunks of CHUNK_LINES
 * consecutive coherence units, allocated on first touch and numbered in
 * order of allocation; a line's slot is (chunk number << CHUNK_SHIFT) |
 * offset, stable for the whole run, so nothing is ever rehashed or copied
 * and a slot indexes flat per-chunk arrays (direct-mapped over the address
 * ranges the program really touches). */
#define CHUNK_SHIFT 8
#define CHUNK_LINES (1u << CHUNK_SHIFT)
#define CHUNK_MASK (CHUNK_LINES - 1)
#define MAX_CHUNKS (1u << (32 - CHUNK_SHIFT))

typedef struct lchunk {
    uint64_t ever[CHUNK_LINES];     /* entities that ever touched the line */
    uint64_t wsh[CHUNK_LINES];      /* working sets: who touched it since its last invalidation */
    uint8_t home[CHUNK_LINES];      /* home node, fixed at the line's first touch (ever 0 before) */
    uint64_t key;                   /* chunk number + 1 */
} lchunk;

typedef struct view {
    uint64_t size;
    uint32_t assoc, nlines;
    cache c[SIM_MAX_PROCS];     /* per coherence entity */
    shadow sh[SIM_MAX_PROCS];
    vmeta **vm;                 /* per chunk, CHUNK_LINES entries; NULL when nent == 1 */
    uint64_t *nwpool;           /* wpl masks per written line */
    uint32_t nw_used, nw_cap;
    sim_stats st;
} view;

typedef struct filter_level {
    int shift;                  /* log2 line */
    uint32_t hit;
    int write_through;
    cache c[SIM_MAX_PROCS];     /* per processor */
} filter_level;

struct sim_ctx {
    sim_machine m;
    int nprocs, nent, nnodes, ppn, is_page;
    int node_of_proc[SIM_MAX_PROCS];
    uint64_t node_ent_mask[SIM_MAX_PROCS];  /* processors of each node */
    int cshift, page_shift;
    uint32_t wpl;               /* 4-byte words per coherence unit */
    uint64_t all;               /* mask of every entity */
    uint32_t coh_hit;           /* cycles when the coherent level serves */
    int contention;

    /* line table: chunk number -> chunk index (open addressing, key + 1) */
    uint64_t *ckey;
    uint32_t *cidx;
    uint32_t ccap, nchunks, chunks_cap;
    lchunk **ch;                /* by chunk index */
    uint64_t *cline;            /* by chunk index: its first line */
    uint64_t memo_key;          /* last chunk looked up (key + 1) */
    uint32_t memo_idx;
    /* page -> node for first-touch placement on line machines */
    uint64_t *pkey;
    uint8_t *pnode;
    uint32_t pcap, pcount;

    sim_slab slab;              /* every cache and shadow, line and directory chunks */
    int nviews;
    view *v[SIM_MAX_VIEWS];
    int nfilt;
    filter_level *f[SIM_MAX_LEVELS];

    uint8_t phase[SIM_MAX_PROCS];
    const uint64_t *clocks;
    uint64_t bus_free, mem_free[SIM_MAX_PROCS];
    sim_hlrc *h;                /* page machines */
    sim_wset *ws;               /* working sets, when enabled */
    int failed;
    char errmsg[256];
};

/* Out of memory inside the access path: counts stop, the message is kept. */
void sim_cache_fail(sim_ctx *s, const char *what);
/* The HLRC protocol invalidated `node`'s copy of `page` (its callback). */
void sim_cache_page_lost(void *ctx, int node, uint64_t page);

#endif
