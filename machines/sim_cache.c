/*
 * sim_cache — coherent caches, directory and miss classification.
 *
 * Layout (see sim_cache.h for the modelling choices):
 *  - A chunked line table (see lchunk) holds what does not depend on the
 *    cache configuration: the `ever` mask (who has touched the line) and the
 *    home node. Each view keeps a parallel array of directory entries (sharers,
 *    lost_by_inval, owner, index of the per-word masks), present only when
 *    there is more than one coherence entity.
 *  - Caches are arrays of ways per set kept in MRU-first order, valid ways
 *    packed at the front; a set scan is at most `assoc` (<= 64) entries and
 *    the MRU way is checked first, which is where streaming hits land.
 *  - The fully associative LRU shadow (capacity vs conflict) keeps its LRU
 *    order as an access log (see shadow); a line that is also in the
 *    set-associative cache keeps its shadow state in its way, so a hit
 *    touches the way, the log's tail and a bit of a small bitmap only; the
 *    lines the cache lost but the shadow still holds are in an
 *    open-addressing table, probed on misses. O(1) amortized per touch.
 *  - Cached ways remember their line-table slot (stable: chunks never move),
 *    so a hit probes neither the table nor the shadow's, and the home node
 *    is read only for misses and upgrades.
 *    A way is 16 bytes (line, state, flags and the phase of its miss packed
 *    in one word), so a 4-way set is one 64-byte host line.
 *  - Coherence entities are the processors. On page machines the directory
 *    of a view is only consulted inside a node; the pages themselves are the
 *    HLRC protocol's (sim_hlrc.c), which calls back page_lost() when an
 *    acquire invalidates a node's copy.
 */
#include "sim_cache.h"

#include "sim_hlrc.h"
#include "sim_wset.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

typedef struct cache {
    uint32_t assoc;
    uint64_t setmask;
    way *w;             /* (setmask + 1) * assoc ways */
} cache;

/* The fully associative LRU shadow of one cache (same number of lines).
 * Its LRU order is an access log: a touch appends the line and marks the
 * position live (clearing the line's previous position), so the LRU line is
 * the oldest live entry. Where a line's latest position is kept: in its way
 * while the cache holds the line (a hit touches nothing else), in `tab`
 * (open addressing on the line, backward-shift deletion) when only the
 * shadow does. The log is compacted in place when full: at most cap live
 * entries of 8 cap + 64, so a compaction's lookups are a seventh of the
 * touches since the last one at most. Same order as a list, exactly. */
typedef struct fent {
    uint64_t key;       /* line; FREE when empty */
    uint32_t lpos, pad;
} fent;

#define FREE UINT64_MAX

typedef struct shadow {
    uint32_t cap, count;            /* lines it can hold, lines it holds */
    uint64_t tmask;
    fent *tab;
    uint64_t *log;                  /* the line of each touch */
    uint64_t *live;                 /* bit per log position */
    uint32_t lhead, ltail, lcap;    /* live entries lie in log[lhead, ltail) */
} shadow;

typedef struct vmeta {
    uint64_t sharers, lost;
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
    uint8_t home[CHUNK_LINES];      /* home node, fixed at the line's first touch */
    uint8_t known[CHUNK_LINES];     /* home decided */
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
    uint64_t memo_key;          /* last chunk looked up (key + 1) */
    uint32_t memo_idx;
    /* page -> node for first-touch placement on line machines */
    uint64_t *pkey;
    uint8_t *pnode;
    uint32_t pcap, pcount;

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

static const char *const kind_names[SIM_NKINDS] = {
    "cold", "capacity", "conflict", "true_sharing", "false_sharing",
};
static const char *const phase_names[SIM_NPHASES] = {
    "composite", "warp", "profile", "partition", "sync", "other",
};

const char *sim_kind_name(sim_kind k) { return (unsigned)k < SIM_NKINDS ? kind_names[k] : "?"; }
const char *sim_phase_name(sim_phase p) { return (unsigned)p < SIM_NPHASES ? phase_names[p] : "?"; }

static inline uint64_t mix(uint64_t k)
{
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return k;
}

static int log2u(uint64_t v)
{
    int s = 0;
    while ((1ULL << s) < v)
        s++;
    return s;
}

/* ---- caches ---- */

static int cache_init(cache *c, uint64_t size, uint32_t line, uint32_t assoc, sw_error *err)
{
    uint64_t nsets = size / line / assoc;
    c->assoc = assoc;
    c->setmask = nsets - 1;
    c->w = sw_calloc(nsets * assoc, sizeof(way), err);
    return c->w ? 0 : -1;
}

static inline way *cache_set(const cache *c, uint64_t line)
{
    return c->w + (line & c->setmask) * c->assoc;
}

/* Finds line in its set and makes it MRU; NULL on a miss. */
static inline way *cache_lookup(const cache *c, way *set, uint64_t line)
{
    if (w_is(&set[0], line))
        return set;
    for (uint32_t i = 1; i < c->assoc; i++) {
        if (!w_state(&set[i]))
            return NULL;
        if (w_line(&set[i]) == line) {
            way t = set[i];
            memmove(set + 1, set, i * sizeof *set);
            set[0] = t;
            return set;
        }
    }
    return NULL;
}

static way *cache_find(const cache *c, uint64_t line)
{
    way *set = cache_set(c, line);
    for (uint32_t i = 0; i < c->assoc && w_state(&set[i]); i++)
        if (w_line(&set[i]) == line)
            return &set[i];
    return NULL;
}

/* Removes way w (inside its set), keeping valid ways packed at the front. */
static void cache_remove(const cache *c, way *w)
{
    way *set = cache_set(c, w_line(w));
    uint32_t i = (uint32_t)(w - set);
    memmove(set + i, set + i + 1, (c->assoc - 1 - i) * sizeof *set);
    set[c->assoc - 1].key = 0;
}

/* ---- fully associative LRU shadow ---- */

static int shadow_init(shadow *h, uint32_t cap, sw_error *err)
{
    uint64_t nb = 1;
    while (nb < (uint64_t)cap * 2)
        nb <<= 1;
    h->cap = cap;
    h->count = 0;
    h->lhead = h->ltail = 0;
    h->lcap = 8 * cap + 64;
    h->tmask = nb - 1;
    h->tab = sw_malloc(nb, sizeof(fent), err);
    h->log = sw_malloc(h->lcap, sizeof(uint64_t), err);
    h->live = sw_calloc((h->lcap + 63) / 64, sizeof(uint64_t), err);
    if (!h->tab || !h->log || !h->live)
        return -1;
    for (uint64_t i = 0; i < nb; i++)
        h->tab[i].key = FREE;
    return 0;
}

static inline int live_get(const shadow *h, uint32_t j) { return (int)(h->live[j >> 6] >> (j & 63) & 1); }
static inline void live_set(shadow *h, uint32_t j) { h->live[j >> 6] |= 1ULL << (j & 63); }
static inline void live_clear(shadow *h, uint32_t j) { h->live[j >> 6] &= ~(1ULL << (j & 63)); }

static inline fent *tab_find(const shadow *h, uint64_t key)
{
    for (uint64_t i = mix(key) & h->tmask;; i = (i + 1) & h->tmask) {
        fent *e = &h->tab[i];
        if (e->key == key)
            return e;
        if (e->key == FREE)
            return NULL;
    }
}

static void tab_insert(shadow *h, uint64_t key, uint32_t lpos)
{
    uint64_t i = mix(key) & h->tmask;
    while (h->tab[i].key != FREE)
        i = (i + 1) & h->tmask;
    h->tab[i].key = key;
    h->tab[i].lpos = lpos;
}

/* Removes e, shifting later entries of its probe run back (no tombstones). */
static void tab_delete(shadow *h, fent *e)
{
    uint64_t i = (uint64_t)(e - h->tab);
    for (uint64_t j = (i + 1) & h->tmask;; j = (j + 1) & h->tmask) {
        uint64_t k = h->tab[j].key;
        if (k == FREE)
            break;
        uint64_t home = mix(k) & h->tmask;
        /* j's entry may move to i when its home is not in (i, j] (cyclically) */
        if ((j > i && (home <= i || home > j)) || (j < i && home <= i && home > j)) {
            h->tab[i] = h->tab[j];
            i = j;
        }
    }
    h->tab[i].key = FREE;
}

/* The line's position record: its way in c, else its table entry. */
static inline uint32_t *lpos_of(shadow *h, const cache *c, uint64_t line, uint32_t j)
{
    way *w = cache_find(c, line);
    if (w && w->lpos == j)
        return &w->lpos;
    fent *e = tab_find(h, line);
    return e ? &e->lpos : NULL;
}

static void log_compact(shadow *h, const cache *c)
{
    uint32_t n = 0;
    for (uint32_t j = h->lhead; j < h->ltail; j++) {
        if (!live_get(h, j))
            continue;
        uint64_t line = h->log[j];
        uint32_t *pp = lpos_of(h, c, line, j);
        live_clear(h, j);
        h->log[n] = line;
        live_set(h, n);
        if (pp)
            *pp = n;
        n++;
    }
    h->lhead = 0;
    h->ltail = n;
}

/* Appends a touch of line: its position. */
static inline uint32_t log_push(shadow *h, const cache *c, uint64_t line)
{
    if (h->ltail == h->lcap)
        log_compact(h, c);
    h->log[h->ltail] = line;
    live_set(h, h->ltail);
    return h->ltail++;
}

/* Drops the least recently used lines while the shadow is over capacity. */
static void shadow_trim(shadow *h, const cache *c)
{
    while (h->count > h->cap) {
        uint32_t j = h->lhead;
        while (!live_get(h, j))
            j++;
        h->lhead = j + 1;
        live_clear(h, j);
        h->count--;
        /* the shadow's oldest line has mostly left the cache already: the
         * table first */
        uint64_t line = h->log[j];
        fent *e = tab_find(h, line);
        if (e && e->lpos == j) {
            tab_delete(h, e);
        } else {
            way *w = cache_find(c, line);
            if (w && w->lpos == j)
                w->lpos = NIL;      /* still cached, no longer in the shadow */
        }
    }
}

/* A hit in the cache c: way w becomes the shadow's most recent line. */
static inline void shadow_hit(shadow *h, const cache *c, way *w)
{
    if (w->lpos != NIL) {
        if (w->lpos == h->ltail - 1)
            return;                 /* already the most recent */
        live_clear(h, w->lpos);
    } else {
        h->count++;                 /* back into the shadow */
    }
    w->lpos = log_push(h, c, w_line(w));
    if (h->count > h->cap)
        shadow_trim(h, c);
}

/* A miss of the cache c on line (its way not yet in c): *fa_hit = 1 when the
 * shadow held it (never when `first`: the line's first touch by this
 * processor, which no shadow can hold). Returns the position to keep in the
 * line's new way. */
static uint32_t shadow_miss(shadow *h, const cache *c, uint64_t line, int first, int *fa_hit)
{
    fent *e = first ? NULL : tab_find(h, line);
    if (e) {
        *fa_hit = 1;
        live_clear(h, e->lpos);
        tab_delete(h, e);
    } else {
        *fa_hit = 0;
        h->count++;
    }
    uint32_t p = log_push(h, c, line);
    if (h->count > h->cap)
        shadow_trim(h, c);
    return p;
}

/* Way v leaves the cache (replaced or invalidated): the shadow keeps the
 * line when replaced, drops it when invalidated. */
static void shadow_leave(shadow *h, const way *v, int keep)
{
    if (v->lpos == NIL)
        return;
    if (keep) {
        tab_insert(h, w_line(v), v->lpos);
    } else {
        live_clear(h, v->lpos);
        h->count--;
    }
}

/* The shadow loses a line the cache does not hold (invalidation). */
static void shadow_drop(shadow *h, uint64_t key)
{
    fent *e = tab_find(h, key);
    if (e) {
        live_clear(h, e->lpos);
        h->count--;
        tab_delete(h, e);
    }
}

/* ---- line table ---- */

static void fail(sim_ctx *s, const char *what)
{
    if (!s->failed)
        snprintf(s->errmsg, sizeof s->errmsg, "simulator out of memory growing the %s; counts stopped", what);
    s->failed = 1;
}

static int page_node(sim_ctx *s, uint64_t page, int proc)
{
    if (s->pcount * 10ULL >= s->pcap * 7ULL) {
        uint32_t ncap = s->pcap * 2;
        uint64_t *nk = sw_calloc(ncap, sizeof *nk, NULL);
        uint8_t *nn = sw_malloc(ncap, 1, NULL);
        if (!nk || !nn) {
            sw_free(nk); sw_free(nn);
            fail(s, "page table");
            return s->node_of_proc[proc];
        }
        for (uint32_t i = 0; i < s->pcap; i++)
            if (s->pkey[i]) {
                uint32_t j = (uint32_t)(mix(s->pkey[i]) & (ncap - 1));
                while (nk[j]) j = (j + 1) & (ncap - 1);
                nk[j] = s->pkey[i];
                nn[j] = s->pnode[i];
            }
        sw_free(s->pkey); sw_free(s->pnode);
        s->pkey = nk; s->pnode = nn; s->pcap = ncap;
    }
    uint64_t k = page + 1;
    uint32_t mask = s->pcap - 1, i = (uint32_t)(mix(k) & mask);
    while (s->pkey[i]) {
        if (s->pkey[i] == k)
            return s->pnode[i];
        i = (i + 1) & mask;
    }
    s->pkey[i] = k;
    s->pnode[i] = (uint8_t)s->node_of_proc[proc];
    s->pcount++;
    return s->pnode[i];
}

/* Home node of a line, decided when the line enters the table. */
static int line_home(sim_ctx *s, uint64_t line, int proc)
{
    if (s->nnodes == 1)
        return 0;
    uint64_t page = (line << s->cshift) >> s->page_shift;
    if (s->m.placement == SIM_PLACE_ROUND_ROBIN)
        return (int)(page % (uint64_t)s->nnodes);
    return page_node(s, page, proc);
}

static inline vmeta *vm_of(const view *V, uint32_t slot)
{
    return &V->vm[slot >> CHUNK_SHIFT][slot & CHUNK_MASK];
}

static inline lchunk *chunk_of(const sim_ctx *s, uint32_t slot) { return s->ch[slot >> CHUNK_SHIFT]; }

/* Allocates chunk number key - 1 (all its lines empty); its index or NIL. */
static uint32_t chunk_new(sim_ctx *s, uint64_t key)
{
    if (s->nchunks + 1 >= MAX_CHUNKS)
        return NIL;
    if ((uint64_t)(s->nchunks + 1) * 2 > s->ccap) {
        uint32_t ncap = s->ccap * 2;
        uint64_t *nk = sw_calloc(ncap, sizeof *nk, NULL);
        uint32_t *ni = sw_malloc(ncap, sizeof *ni, NULL);
        if (!nk || !ni) {
            sw_free(nk); sw_free(ni);
            return NIL;
        }
        for (uint32_t i = 0; i < s->ccap; i++)
            if (s->ckey[i]) {
                uint32_t j = (uint32_t)(mix(s->ckey[i]) & (ncap - 1));
                while (nk[j]) j = (j + 1) & (ncap - 1);
                nk[j] = s->ckey[i];
                ni[j] = s->cidx[i];
            }
        sw_free(s->ckey); sw_free(s->cidx);
        s->ckey = nk; s->cidx = ni; s->ccap = ncap;
    }
    if (s->nchunks == s->chunks_cap) {
        uint32_t ncap = s->chunks_cap ? s->chunks_cap * 2 : 64;
        lchunk **nc = realloc(s->ch, ncap * sizeof *nc);
        if (!nc)
            return NIL;
        s->ch = nc;
        for (int v = 0; v < s->nviews; v++) {
            view *V = s->v[v];
            if (!V->vm)
                continue;
            vmeta **nv = realloc(V->vm, ncap * sizeof *nv);
            if (!nv)
                return NIL;
            V->vm = nv;
        }
        s->chunks_cap = ncap;
    }
    uint32_t id = s->nchunks;
    lchunk *c = sw_calloc(1, sizeof *c, NULL);
    if (!c)
        return NIL;
    for (int v = 0; v < s->nviews; v++) {
        view *V = s->v[v];
        if (!V->vm)
            continue;
        vmeta *m = sw_malloc(CHUNK_LINES, sizeof *m, NULL);
        if (!m) {
            for (int u = 0; u < v; u++)
                if (s->v[u]->vm)
                    sw_free(s->v[u]->vm[id]);
            sw_free(c);
            return NIL;
        }
        for (uint32_t k = 0; k < CHUNK_LINES; k++)
            m[k] = (vmeta){ 0, 0, NIL, -1 };
        V->vm[id] = m;
    }
    c->key = key;
    s->ch[id] = c;
    uint32_t j = (uint32_t)(mix(key) & (s->ccap - 1));
    while (s->ckey[j]) j = (j + 1) & (s->ccap - 1);
    s->ckey[j] = key;
    s->cidx[j] = id;
    s->nchunks++;
    return id;
}

/* The slot of a line, allocating its chunk on first touch; NIL when out of
 * memory (the simulation then stops counting). */
static uint32_t table_get(sim_ctx *s, uint64_t line, int proc)
{
    uint64_t key = (line >> CHUNK_SHIFT) + 1;
    uint32_t id;
    if (key == s->memo_key) {
        id = s->memo_idx;
    } else {
        uint32_t mask = s->ccap - 1, j = (uint32_t)(mix(key) & mask);
        while (s->ckey[j] && s->ckey[j] != key)
            j = (j + 1) & mask;
        if (s->ckey[j]) {
            id = s->cidx[j];
        } else if ((id = chunk_new(s, key)) == NIL) {
            fail(s, "line table");
            return NIL;
        }
        s->memo_key = key;
        s->memo_idx = id;
    }
    uint32_t off = (uint32_t)(line & CHUNK_MASK);
    lchunk *c = s->ch[id];
    if (!c->known[off]) {
        c->home[off] = (uint8_t)line_home(s, line, proc);
        c->known[off] = 1;
    }
    return id << CHUNK_SHIFT | off;
}

/* The slot of a line already in the table, or NIL (no allocation). */
static uint32_t table_find(const sim_ctx *s, uint64_t line)
{
    uint64_t key = (line >> CHUNK_SHIFT) + 1;
    uint32_t mask = s->ccap - 1, j = (uint32_t)(mix(key) & mask);
    while (s->ckey[j] && s->ckey[j] != key)
        j = (j + 1) & mask;
    if (!s->ckey[j])
        return NIL;
    return s->cidx[j] << CHUNK_SHIFT | (uint32_t)(line & CHUNK_MASK);
}

/* ---- per-word masks ---- */

static uint64_t *nw_masks(sim_ctx *s, view *V, vmeta *m)
{
    if (m->nw == NIL) {
        if (V->nw_used == V->nw_cap) {
            uint32_t ncap = V->nw_cap ? V->nw_cap * 2 : 1024;
            uint64_t *np = realloc(V->nwpool, (size_t)ncap * s->wpl * sizeof(uint64_t));
            if (!np) {
                fail(s, "word masks");
                return NULL;
            }
            V->nwpool = np;
            V->nw_cap = ncap;
        }
        m->nw = V->nw_used++;
        memset(V->nwpool + (size_t)m->nw * s->wpl, 0, s->wpl * sizeof(uint64_t));
    }
    return V->nwpool + (size_t)m->nw * s->wpl;
}

static void nw_clear(const sim_ctx *s, const view *V, const vmeta *m, uint64_t bit)
{
    uint64_t *nw = V->nwpool + (size_t)m->nw * s->wpl;
    for (uint32_t k = 0; k < s->wpl; k++)
        nw[k] &= ~bit;
}

/* ---- residencies ---- */

/* The filters above the coherent level stay inclusive: when processor e
 * loses the coherent unit, it loses every filter line inside it. */
static void back_invalidate(sim_ctx *s, int e, uint64_t unit)
{
    for (int l = 0; l < s->nfilt; l++) {
        filter_level *f = s->f[l];
        int d = s->cshift - f->shift;
        uint64_t first = unit << d, n = 1ULL << d;
        for (uint64_t k = 0; k < n; k++) {
            way *w = cache_find(&f->c[e], first + k);
            if (w)
                cache_remove(&f->c[e], w);
        }
    }
}

static void end_life(sim_ctx *s, view *V, int vi, int e, const way *w, int why)
{
    if (w_flags(w) & F_PENDING)
        V->st.c[e][w_phase(w)].kind[(w_flags(w) & F_ESSENTIAL) ? SIM_TRUE_SHARING : SIM_FALSE_SHARING]++;
    if (V->vm) {
        vmeta *m = vm_of(V, w->slot);
        uint64_t bit = 1ULL << e;
        if (why == WHY_INVALIDATED) m->lost |= bit; else m->lost &= ~bit;
        m->sharers &= ~bit;
        if (m->owner == e)
            m->owner = -1;
    }
    if (vi == 0 && s->nfilt)
        back_invalidate(s, e, w_line(w));
}

/* Where a line machine's miss is served (see sim_cache.h). */
static int locate(const sim_ctx *s, int proc, int e, uint32_t slot, const vmeta *m)
{
    int mynode = s->node_of_proc[proc], home = chunk_of(s, slot)->home[slot & CHUNK_MASK];
    if (m && m->owner >= 0 && m->owner != e) {
        int on = s->node_of_proc[m->owner];
        if (on == mynode)
            return LOC_LOCAL;
        return (home == mynode || home == on) ? LOC_REMOTE2 : LOC_REMOTE3;
    }
    return home == mynode ? LOC_LOCAL : LOC_REMOTE2;
}

static inline uint32_t occupy(uint64_t *free_at, uint64_t t, uint32_t occ)
{
    uint64_t start = *free_at > t ? *free_at : t;
    *free_at = start + occ;
    return (uint32_t)(start - t);
}

/* Filter levels of proc for the bytes [lo, hi]: the index of the level that
 * served the deepest of the lines touched (nfilt = the coherent level). */
static int filter_access(sim_ctx *s, int proc, uint64_t lo, uint64_t hi, int wr)
{
    int served = 0;
    int sh0 = s->f[0]->shift;
    for (uint64_t fl = lo >> sh0; fl <= hi >> sh0; fl++) {
        int lvl = s->nfilt;
        for (int l = 0; l < s->nfilt; l++) {
            filter_level *f = s->f[l];
            uint64_t line = (fl << sh0) >> f->shift;
            cache *c = &f->c[proc];
            way *set = cache_set(c, line);
            if (cache_lookup(c, set, line)) {
                lvl = l;
                break;
            }
            if (wr && f->write_through)
                continue;
            memmove(set + 1, set, (c->assoc - 1) * sizeof *set);
            set[0] = (way){ .key = w_make(line, 0, ST_S) };
        }
        if (lvl > served)
            served = lvl;
    }
    return served;
}

/* ---- working sets ---- */

/* Processor e touched line (slot): it now holds it at every working-set
 * size where it fits. */
static inline void ws_touch(sim_ctx *s, int e, int ph, uint64_t line, uint32_t slot)
{
    chunk_of(s, slot)->wsh[slot & CHUNK_MASK] |= 1ULL << e;
    sim_wset_touch(s->ws, e, e, ph, line, slot);
}

/* The working-set caches of the processors in `targets` lose line (slot). */
static void ws_drop(sim_ctx *s, uint64_t targets, uint64_t line, uint32_t slot)
{
    uint64_t *h = &chunk_of(s, slot)->wsh[slot & CHUNK_MASK];
    targets &= *h;
    *h &= ~targets;
    while (targets) {
        int q = __builtin_ctzll(targets);
        targets &= targets - 1;
        sim_wset_drop(s->ws, q, line, slot);
    }
}

/* ---- page machines ---- */

/* The HLRC protocol invalidated `node`'s copy of `page`: every processor of
 * the node loses the page's lines, in every view and working-set size. */
static void page_lost(void *ctx, int node, uint64_t page)
{
    sim_ctx *s = ctx;
    uint64_t procs = s->node_ent_mask[node];
    int d = s->page_shift - s->cshift;
    uint64_t first = page << d, n = 1ULL << d;
    for (uint64_t k = 0; k < n; k++) {
        uint64_t line = first + k;
        uint32_t slot = table_find(s, line);
        if (slot == NIL)
            continue;               /* never touched by anybody */
        for (int vi = 0; vi < s->nviews && s->v[vi]->vm; vi++) {
            view *V = s->v[vi];
            vmeta *m = vm_of(V, slot);
            uint64_t t = m->sharers & procs;
            while (t) {
                int q = __builtin_ctzll(t);
                t &= t - 1;
                way *qw = cache_find(&V->c[q], line);
                if (qw) {
                    end_life(s, V, vi, q, qw, WHY_INVALIDATED);
                    shadow_leave(&V->sh[q], qw, 0);
                    cache_remove(&V->c[q], qw);
                } else {
                    shadow_drop(&V->sh[q], line);
                }
            }
            m->sharers &= ~procs;
        }
        if (s->ws)
            ws_drop(s, procs, line, slot);
    }
}

/* ---- the access path ---- */

/* One reference piece inside coherence unit `line`, bytes lo..hi (words
 * w0..w1 of the line), `words` 4-byte words. */
static uint32_t access_unit(sim_ctx *s, int proc, uint64_t line, uint64_t lo, uint64_t hi,
                            uint32_t w0, uint32_t w1, uint64_t words, int wr, uint64_t now)
{
    const int e = proc, ph = s->phase[proc];
    const uint64_t bit = 1ULL << e;
    const int served = s->nfilt ? filter_access(s, proc, lo, hi, wr) : 0;
    const int mynode = s->node_of_proc[proc];
    /* on a page machine the hardware keeps coherence inside the node only */
    const uint64_t domain = s->is_page ? s->node_ent_mask[mynode] : ~0ULL;
    uint32_t slot = NIL, lat = 0, fault = 0;
    int cold = 0, fetched = 0, ws_inval = 0;

    for (int vi = 0; vi < s->nviews; vi++) {
        view *V = s->v[vi];
        sim_counts *cnt = &V->st.c[proc][ph];
        cnt->refs += words;
        if (wr)
            cnt->writes += words;
        shadow *sh = &V->sh[e];
        cache *c = &V->c[e];
        way *set = cache_set(c, line);
        way *w = cache_lookup(c, set, line);
        const int hit = w != NULL;
        int fa_hit = 0;
        if (hit)
            shadow_hit(sh, c, w);       /* its shadow state is in the way */
        int loc = LOC_LOCAL, upg = 0;
        uint64_t upg_others = 0;
        if (!hit) {
            if (slot == NIL) {
                slot = table_get(s, line, proc);
                if (slot == NIL)
                    return 0;
                cold = !(chunk_of(s, slot)->ever[slot & CHUNK_MASK] & bit);
            }
            way *victim = &set[c->assoc - 1];
            if (w_state(victim)) {
                end_life(s, V, vi, e, victim, WHY_REPLACED);
                shadow_leave(sh, victim, 1);
            }
            memmove(set + 1, set, (c->assoc - 1) * sizeof *set);
            w = set;
            *w = (way){ .key = w_make(line, (unsigned)ph, ST_S), .slot = slot, .lpos = NIL };
            w->lpos = shadow_miss(sh, c, line, cold, &fa_hit);
            cnt->misses++;
            vmeta *m = V->vm ? vm_of(V, slot) : NULL;
            if (cold) {
                cnt->kind[SIM_COLD]++;
                if (m && m->nw != NIL)
                    nw_clear(s, V, m, bit);
            } else if (m && (m->lost & bit)) {
                w_add_flags(w, F_PENDING);  /* true or false sharing: decided at end of life */
            } else {
                cnt->kind[fa_hit ? SIM_CONFLICT : SIM_CAPACITY]++;
            }
            if (s->is_page) {
                if (vi == 0 && s->h)
                    fault = sim_hlrc_miss(s->h, proc, lo >> s->page_shift, now, cnt, &fetched);
                loc = vi == 0 && fetched ? LOC_REMOTE2 : LOC_LOCAL;
                if (m) {
                    /* a node mate holding it modified supplies it and keeps a shared copy */
                    uint64_t mates = m->sharers & domain & ~bit;
                    while (mates) {
                        int q = __builtin_ctzll(mates);
                        mates &= mates - 1;
                        way *qw = cache_find(&V->c[q], line);
                        if (qw && w_state(qw) == ST_M)
                            w_set_state(qw, ST_S);
                    }
                    if (m->owner >= 0 && (domain >> m->owner & 1))
                        m->owner = -1;
                    m->sharers |= bit;
                }
            } else {
                loc = locate(s, proc, e, slot, m);
                if (m) {
                    if (m->owner >= 0 && m->owner != e) {
                        way *ow = cache_find(&V->c[m->owner], line);
                        if (ow)
                            w_set_state(ow, ST_S);
                        m->owner = -1;
                    }
                    m->sharers |= bit;
                }
            }
            if (loc == LOC_LOCAL) cnt->local++;
            else if (loc == LOC_REMOTE2) cnt->remote_2hop++;
            else cnt->remote_3hop++;
        }
        if (s->nent > 1) {
            int judging = (w_flags(w) & (F_PENDING | F_ESSENTIAL)) == F_PENDING;
            if (judging || wr) {
                vmeta *m = vm_of(V, w->slot);
                if (judging && m->nw != NIL) {
                    const uint64_t *nw = V->nwpool + (size_t)m->nw * s->wpl;
                    for (uint32_t k = w0; k <= w1; k++)
                        if (nw[k] & bit) {
                            w_add_flags(w, F_ESSENTIAL);
                            nw_clear(s, V, m, bit);
                            break;
                        }
                }
                if (wr) {
                    if (w_state(w) != ST_M) {
                        uint64_t others = m->sharers & domain & ~bit;
                        if (others && hit) {
                            upg = 1;
                            upg_others = others;
                            cnt->upgrades++;
                        }
                        m->sharers &= ~others;
                        while (others) {
                            int q = __builtin_ctzll(others);
                            others &= others - 1;
                            way *qw = cache_find(&V->c[q], line);
                            if (qw) {
                                end_life(s, V, vi, q, qw, WHY_INVALIDATED);
                                shadow_leave(&V->sh[q], qw, 0);
                                cache_remove(&V->c[q], qw);
                            } else {
                                shadow_drop(&V->sh[q], line);
                            }
                        }
                        m->sharers |= bit;
                        m->owner = e;
                        w_set_state(w, ST_M);
                        if (vi == 0)
                            ws_inval = 1;
                    }
                    uint64_t *nw = nw_masks(s, V, m);
                    if (nw) {
                        uint64_t mark = s->all & ~bit;
                        for (uint32_t k = w0; k <= w1; k++)
                            nw[k] |= mark;
                    }
                }
            }
        } else if (wr) {
            w_set_state(w, ST_M);
        }

        if (vi == 0) {
            const sim_machine *mc = &s->m;
            slot = w->slot;
            uint32_t wait = 0;
            if (hit) {
                lat = served < s->nfilt ? s->f[served]->hit : s->coh_hit;
            } else if (s->is_page) {
                /* the page fault (if any), then the line from the node's memory */
                lat = fault + mc->lat.local;
                wait += sim_hlrc_bus(s->h, proc, 1u << s->cshift, now + fault);
            } else {
                /* The home node matters only for misses and upgrades. */
                int home = chunk_of(s, w->slot)->home[w->slot & CHUNK_MASK];
                lat = loc == LOC_LOCAL ? mc->lat.local : loc == LOC_REMOTE2 ? mc->lat.remote_2hop : mc->lat.remote_3hop;
                if (s->contention) {
                    if (mc->contention.bus_occupancy)
                        wait += occupy(&s->bus_free, now, mc->contention.bus_occupancy);
                    if (mc->contention.memory_occupancy)
                        wait += occupy(&s->mem_free[home], now + wait, mc->contention.memory_occupancy);
                }
            }
            if (upg) {
                if (s->is_page) {
                    lat += mc->lat.upgrade;
                    wait += sim_hlrc_bus(s->h, proc, 8, now + lat);
                } else {
                    int home = chunk_of(s, w->slot)->home[w->slot & CHUNK_MASK];
                    int remote = home != mynode || (upg_others & ~s->node_ent_mask[mynode]);
                    lat += remote ? mc->lat.upgrade : mc->lat.local;
                    if (s->contention && mc->contention.bus_occupancy)
                        wait += occupy(&s->bus_free, now, mc->contention.bus_occupancy);
                }
            }
            if (wr && s->is_page) {
                uint32_t pm = (1u << s->page_shift) - 1;
                lat += sim_hlrc_write(s->h, proc, lo >> s->page_shift, (uint32_t)(lo & pm) >> 2,
                                      (uint32_t)(hi & pm) >> 2, now + lat + wait, cnt);
            }
            lat += wait;
            cnt->stall_cycles += lat;
            cnt->contention_cycles += wait;
            if (served < s->nfilt)
                cnt->filter_hits += words;
        }
    }
    if (cold)
        chunk_of(s, slot)->ever[slot & CHUNK_MASK] |= bit;
    if (s->ws) {
        if (ws_inval)
            ws_drop(s, domain & ~bit, line, slot);
        ws_touch(s, e, ph, line, slot);
    }
    if (s->h && sim_hlrc_failed(s->h))
        fail(s, "page table");
    return lat;
}

uint32_t sim_access(sim_ctx *s, int proc, uintptr_t addr, uint32_t bytes, int is_write)
{
    if (bytes == 0 || s->failed || proc < 0 || proc >= s->nprocs)
        return 0;
    uint64_t a = addr, end = a + bytes - 1;
    uint64_t first = a >> s->cshift, last = end >> s->cshift;
    uint64_t now = s->clocks ? s->clocks[proc] : 0;
    if (first == last) {
        uint32_t w0 = (uint32_t)(a >> 2) & (s->wpl - 1), w1 = (uint32_t)(end >> 2) & (s->wpl - 1);
        return access_unit(s, proc, first, a, end, w0, w1, w1 - w0 + 1, is_write != 0, now);
    }
    uint32_t stall = 0;
    for (uint64_t line = first; line <= last; line++) {
        uint64_t lo = line == first ? a : line << s->cshift;
        uint64_t hi = line == last ? end : ((line + 1) << s->cshift) - 1;
        uint32_t w0 = (uint32_t)(lo >> 2) & (s->wpl - 1), w1 = (uint32_t)(hi >> 2) & (s->wpl - 1);
        stall += access_unit(s, proc, line, lo, hi, w0, w1, w1 - w0 + 1, is_write != 0, now + stall);
    }
    return stall;
}

/* ---- construction ---- */

static void view_free(const sim_ctx *s, view *V)
{
    if (!V)
        return;
    for (int e = 0; e < s->nent; e++) {
        sw_free(V->c[e].w);
        sw_free(V->sh[e].tab);
        sw_free(V->sh[e].log);
        sw_free(V->sh[e].live);
    }
    if (V->vm)
        for (uint32_t i = 0; i < s->nchunks; i++)
            sw_free(V->vm[i]);
    free(V->vm);
    free(V->nwpool);
    sw_free(V);
}

void sim_destroy(sim_ctx *s)
{
    if (!s)
        return;
    for (int v = 0; v < s->nviews; v++)
        view_free(s, s->v[v]);
    for (int l = 0; l < s->nfilt; l++) {
        if (!s->f[l])
            continue;
        for (int p = 0; p < s->nprocs; p++)
            sw_free(s->f[l]->c[p].w);
        sw_free(s->f[l]);
    }
    for (uint32_t i = 0; i < s->nchunks; i++)
        sw_free(s->ch[i]);
    free(s->ch);
    sw_free(s->ckey); sw_free(s->cidx);
    sw_free(s->pkey); sw_free(s->pnode);
    sim_hlrc_destroy(s->h);
    sim_wset_destroy(s->ws);
    sw_free(s);
}

sim_ctx *sim_create(const sim_machine *m, int nprocs, const sim_view_spec *views, int nviews, sw_error *err)
{
    if (nprocs < 1 || nprocs > SIM_MAX_PROCS)
        return sw_error_usage(err, "--procs %d: the simulator runs 1 to %d processors", nprocs, SIM_MAX_PROCS), NULL;
    if (nprocs > m->max_procs)
        return sw_error_usage(err, "--procs %d: machine '%s' has at most %d processors", nprocs, m->name, m->max_procs), NULL;
    if (!views)
        nviews = 1;
    if (nviews < 1 || nviews > SIM_MAX_VIEWS)
        return sw_error_usage(err, "%d cache configurations: the simulator runs 1 to %d at once", nviews, SIM_MAX_VIEWS), NULL;
    sim_ctx *s = sw_calloc(1, sizeof *s, err);
    if (!s)
        return NULL;
    s->m = *m;
    s->nprocs = nprocs;
    s->ppn = m->procs_per_node;
    s->is_page = m->coherence == SIM_COHERENCE_PAGE;
    s->nnodes = (nprocs + s->ppn - 1) / s->ppn;
    s->nent = nprocs;
    s->all = s->nent == 64 ? ~0ULL : (1ULL << s->nent) - 1;
    for (int p = 0; p < nprocs; p++) {
        s->node_of_proc[p] = p / s->ppn;
        s->node_ent_mask[p / s->ppn] |= 1ULL << p;
    }
    s->page_shift = log2u(m->page_size);
    s->contention = !s->is_page && (m->contention.bus_occupancy || m->contention.memory_occupancy);

    /* The coherent (classified) level is the last one; the levels above
     * filter latency. */
    const sim_level *cl = &m->level[m->nlevels - 1];
    uint64_t csize = cl->size;
    uint32_t cline = cl->line, cassoc = cl->assoc;
    s->nfilt = m->nlevels - 1;
    s->coh_hit = cl->hit;
    s->cshift = log2u(cline);
    s->wpl = cline / 4;
    for (int l = 0; l < s->nfilt; l++) {
        const sim_level *lv = &m->level[l];
        filter_level *f = s->f[l] = sw_calloc(1, sizeof *f, err);
        if (!f)
            goto fail;
        f->shift = log2u(lv->line);
        f->hit = lv->hit;
        f->write_through = lv->write_policy == SIM_WRITE_THROUGH;
        for (int p = 0; p < nprocs; p++)
            if (cache_init(&f->c[p], lv->size, lv->line, lv->assoc, err))
                goto fail;
    }
    if (s->is_page && !(s->h = sim_hlrc_create(m, nprocs, page_lost, s, err)))
        goto fail;

    s->ccap = 1u << 8;
    s->ckey = sw_calloc(s->ccap, sizeof *s->ckey, err);
    s->cidx = sw_malloc(s->ccap, sizeof *s->cidx, err);
    if (!s->ckey || !s->cidx)
        goto fail;
    if (m->placement == SIM_PLACE_FIRST_TOUCH && s->nnodes > 1) {
        s->pcap = 1u << 12;
        s->pkey = sw_calloc(s->pcap, sizeof *s->pkey, err);
        s->pnode = sw_malloc(s->pcap, 1, err);
        if (!s->pkey || !s->pnode)
            goto fail;
    }

    for (int v = 0; v < nviews; v++) {
        uint64_t size = views && views[v].size ? views[v].size : csize;
        uint32_t assoc = views && views[v].assoc ? views[v].assoc : cassoc;
        if (size & (size - 1) || size < (uint64_t)cline * assoc || assoc > 64 ||
            ((size / cline / assoc) & (size / cline / assoc - 1)) || size / cline > UINT32_MAX / 2) {
            sw_error_usage(err, "cache configuration %d (%llu bytes, %u-way, %u-byte lines): size must be a power of two "
                           "holding at least assoc lines, associativity at most 64 and a power-of-two number of sets",
                           v, (unsigned long long)size, assoc, cline);
            goto fail;
        }
        view *V = s->v[v] = sw_calloc(1, sizeof *V, err);
        if (!V)
            goto fail;
        s->nviews = v + 1;
        V->size = size;
        V->assoc = assoc;
        V->nlines = (uint32_t)(size / cline);
        V->st.nprocs = nprocs;
        V->st.cache_size = size;
        V->st.line = cline;
        V->st.assoc = assoc;
        for (int e = 0; e < s->nent; e++)
            if (cache_init(&V->c[e], size, cline, assoc, err) || shadow_init(&V->sh[e], V->nlines, err))
                goto fail;
        if (s->nent > 1 && !(V->vm = calloc(1, sizeof *V->vm))) {
            sw_error_set(err, "out of memory for the directory");
            goto fail;
        }
    }
    return s;
fail:
    sim_destroy(s);
    return NULL;
}

void sim_set_phase(sim_ctx *s, int proc, sim_phase phase)
{
    if (proc >= 0 && proc < s->nprocs && (unsigned)phase < SIM_NPHASES)
        s->phase[proc] = (uint8_t)phase;
}

sim_phase sim_get_phase(const sim_ctx *s, int proc) { return (sim_phase)s->phase[proc]; }
void sim_bind_clocks(sim_ctx *s, const uint64_t *clocks) { s->clocks = clocks; }

void sim_contention_reset(sim_ctx *s)
{
    s->bus_free = 0;
    memset(s->mem_free, 0, sizeof s->mem_free);
    if (s->h)
        sim_hlrc_reset_time(s->h);
}
const char *sim_error(const sim_ctx *s) { return s->failed ? s->errmsg : NULL; }
int sim_nviews(const sim_ctx *s) { return s->nviews; }
int sim_nprocs(const sim_ctx *s) { return s->nprocs; }
const sim_machine *sim_get_machine(const sim_ctx *s) { return &s->m; }

void sim_stats_get(const sim_ctx *s, int view_index, sim_stats *out)
{
    const view *V = s->v[view_index];
    *out = V->st;
    for (int e = 0; e < s->nent; e++) {
        const cache *c = &V->c[e];
        uint64_t n = (uint64_t)V->nlines;
        for (uint64_t i = 0; i < n; i++) {
            const way *w = &c->w[i];
            if (w_state(w) && (w_flags(w) & F_PENDING))
                out->c[e][w_phase(w)].kind[(w_flags(w) & F_ESSENTIAL) ? SIM_TRUE_SHARING : SIM_FALSE_SHARING]++;
        }
    }
}

static void counts_add(sim_counts *a, const sim_counts *b)
{
    a->refs += b->refs;
    a->writes += b->writes;
    a->misses += b->misses;
    for (int k = 0; k < SIM_NKINDS; k++)
        a->kind[k] += b->kind[k];
    a->upgrades += b->upgrades;
    a->local += b->local;
    a->remote_2hop += b->remote_2hop;
    a->remote_3hop += b->remote_3hop;
    a->filter_hits += b->filter_hits;
    a->stall_cycles += b->stall_cycles;
    a->contention_cycles += b->contention_cycles;
    a->page_faults += b->page_faults;
    a->twins += b->twins;
    a->diffs += b->diffs;
    a->diff_bytes += b->diff_bytes;
    a->page_invals += b->page_invals;
    a->messages += b->messages;
    a->data_cycles += b->data_cycles;
    a->diff_cycles += b->diff_cycles;
}

void sim_stats_sum(const sim_stats *st, int phase, sim_counts *out)
{
    memset(out, 0, sizeof *out);
    for (int p = 0; p < st->nprocs; p++)
        for (int ph = 0; ph < SIM_NPHASES; ph++)
            if (phase < 0 || phase == ph)
                counts_add(out, &st->c[p][ph]);
}

int sim_stats_check(const sim_stats *st, sw_error *err)
{
    for (int p = 0; p < st->nprocs; p++)
        for (int ph = 0; ph < SIM_NPHASES; ph++) {
            const sim_counts *c = &st->c[p][ph];
            uint64_t sum = 0;
            for (int k = 0; k < SIM_NKINDS; k++)
                sum += c->kind[k];
            if (sum != c->misses)
                return sw_error_set(err, "processor %d, phase %s: categories sum to %llu, misses are %llu", p,
                                    sim_phase_name((sim_phase)ph), (unsigned long long)sum, (unsigned long long)c->misses);
            if (c->local + c->remote_2hop + c->remote_3hop != c->misses)
                return sw_error_set(err, "processor %d, phase %s: local + remote = %llu, misses are %llu", p,
                                    sim_phase_name((sim_phase)ph),
                                    (unsigned long long)(c->local + c->remote_2hop + c->remote_3hop),
                                    (unsigned long long)c->misses);
            if (c->misses > c->refs)
                return sw_error_set(err, "processor %d, phase %s: %llu misses in %llu references", p,
                                    sim_phase_name((sim_phase)ph), (unsigned long long)c->misses,
                                    (unsigned long long)c->refs);
        }
    return 0;
}

uint64_t sim_memory_bytes(const sim_ctx *s)
{
    uint64_t b = sizeof *s + (uint64_t)s->nchunks * sizeof(lchunk) + (uint64_t)s->ccap * 12 +
                 (uint64_t)s->pcap * 9;
    for (int v = 0; v < s->nviews; v++) {
        const view *V = s->v[v];
        uint64_t per = (uint64_t)V->nlines * sizeof(way) + (V->sh[0].tmask + 1) * sizeof(fent) +
                       (uint64_t)V->sh[0].lcap * (sizeof(uint64_t) + 1.0 / 8);
        b += sizeof *V + per * (uint64_t)s->nent;
        if (V->vm)
            b += (uint64_t)s->nchunks * CHUNK_LINES * sizeof(vmeta);
        b += (uint64_t)V->nw_cap * s->wpl * sizeof(uint64_t);
    }
    for (int l = 0; l < s->nfilt; l++)
        b += (uint64_t)s->nprocs * (s->f[l]->c[0].setmask + 1) * s->f[l]->c[0].assoc * sizeof(way);
    if (s->h)
        b += sim_hlrc_memory_bytes(s->h);
    if (s->ws)
        b += sim_wset_memory_bytes(s->ws);
    return b;
}

/* ---- working sets ---- */

int sim_enable_working_sets(sim_ctx *s, const uint64_t *sizes, int nsizes, uint32_t assoc, sw_error *err)
{
    if (s->ws)
        return sw_error_usage(err, "working sets are already counted in this simulation");
    if (s->nchunks)
        return sw_error_usage(err, "working sets must be enabled before the first reference");
    s->ws = sim_wset_create(s->nent, 1u << s->cshift, assoc ? assoc : s->v[0]->assoc, sizes, nsizes, err);
    return s->ws ? 0 : -1;
}

int sim_working_sets_get(const sim_ctx *s, sim_wset_stats *out)
{
    memset(out, 0, sizeof *out);
    if (!s->ws)
        return 0;
    sim_wset_stats_get(s->ws, out);
    return out->nsizes;
}

/* ---- software coherence ---- */

int sim_is_hlrc(const sim_ctx *s) { return s->h != NULL; }
int sim_node_of(const sim_ctx *s, int proc) { return s->node_of_proc[proc]; }
int sim_nnodes(const sim_ctx *s) { return s->nnodes; }

uint64_t sim_release(sim_ctx *s, int proc, uint64_t now)
{
    if (!s->h || s->failed)
        return 0;
    uint64_t c = sim_hlrc_release(s->h, proc, now, &s->v[0]->st.c[proc][s->phase[proc]]);
    if (sim_hlrc_failed(s->h))
        fail(s, "write notices");
    return c;
}

uint64_t sim_acquire(sim_ctx *s, int proc, const uint32_t *vc, uint64_t now)
{
    if (!s->h || s->failed)
        return 0;
    uint64_t c = sim_hlrc_acquire(s->h, proc, vc, now, &s->v[0]->st.c[proc][s->phase[proc]]);
    if (sim_hlrc_failed(s->h))
        fail(s, "page table");
    return c;
}

void sim_vector_time(const sim_ctx *s, int proc, uint32_t *out)
{
    if (s->h)
        memcpy(out, sim_hlrc_vc(s->h, proc), (size_t)s->nprocs * sizeof *out);
    else
        memset(out, 0, (size_t)s->nprocs * sizeof *out);
}

uint64_t sim_message(sim_ctx *s, int proc, int from, int to, uint32_t bytes, uint64_t now)
{
    if (!s->h)
        return now;
    return sim_hlrc_message(s->h, from, to, bytes, now, &s->v[0]->st.c[proc][s->phase[proc]]);
}
