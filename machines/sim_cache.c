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
 *    lines the cache lost but the shadow still holds are in their set's
 *    shadow room (after the set's ways, so a miss's victim and missing line
 *    touch the set's host line only), the ones a full room cannot take in
 *    an open-addressing table. O(1) amortized per touch.
 *  - Cached ways remember their line-table slot (stable: chunks never move),
 *    so a hit probes neither the table nor the shadow's, and the home node
 *    is read only for misses and upgrades.
 *    A way is 16 bytes (line, state, flags and the phase of its miss packed
 *    in one word), so a 2-way set and its shadow room are one 64-byte host
 *    line, a 4-way set's ways another. The shadow keys lines by slot.
 *  - Coherence entities are the processors. On page machines the directory
 *    of a view is only consulted inside a node; the pages themselves are the
 *    HLRC protocol's (sim_hlrc.c), which calls back sim_cache_page_lost()
 *    when an acquire invalidates a node's copy.
 *
 * This file is the access path; construction, counts and the software
 * coherence hooks are sim_cache_ctx.c, the layout sim_cache_int.h.
 */
#include "sim_cache_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_schema.h"

_Static_assert((int)SIM_NKINDS == (int)SW_SCHEMA_NMISSES, "sim_kind is the schema's list of misses");
static const char *const phase_names[SIM_NPHASES] = {
    "composite", "warp", "profile", "partition", "sync", "other",
};

const char *sim_kind_name(sim_kind k) { return (unsigned)k < SIM_NKINDS ? sw_schema_misses[k] : "?"; }
const char *sim_phase_name(sim_phase p) { return (unsigned)p < SIM_NPHASES ? phase_names[p] : "?"; }

static inline uint64_t mix(uint64_t k)
{
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return k;
}

/* ---- caches ---- */

static inline way *cache_set(const cache *c, uint64_t line)
{
    return c->w + (line & c->setmask) * c->stride;
}

/* set[0..n) moves to set[1..n], making room at the MRU end (n is below the
 * associativity; a loop, as n is mostly 1 or 3, cheaper than a memmove call). */
static inline void ways_push_down(way *set, uint32_t n)
{
    for (uint32_t i = n; i > 0; i--)
        set[i] = set[i - 1];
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
            ways_push_down(set, i);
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

static inline int live_get(const shadow *h, uint32_t j) { return (int)(h->live[j >> 6] >> (j & 63) & 1); }
static inline void live_set(shadow *h, uint32_t j) { h->live[j >> 6] |= 1ULL << (j & 63); }
static inline void live_clear(shadow *h, uint32_t j) { h->live[j >> 6] &= ~(1ULL << (j & 63)); }
/* The first live position from j on (there must be one: the shadow holds
 * a line, count > 0, and no touch is half done). */
static inline uint32_t live_next(const shadow *h, uint32_t j)
{
    uint64_t w = h->live[j >> 6] >> (j & 63);
    if (w)
        return j + (uint32_t)__builtin_ctzll(w);
    j = (j | 63) + 1;
    while (!(w = h->live[j >> 6]))
        j += 64;
    return j + (uint32_t)__builtin_ctzll(w);
}

static inline fent *tab_find(const shadow *h, uint32_t key)
{
    for (uint64_t i = mix(key) & h->tmask;; i = (i + 1) & h->tmask) {
        fent *e = &h->tab[i];
        if (e->key == key)
            return e;
        if (e->key == FREE)
            return NULL;
    }
}

static void tab_insert(shadow *h, uint32_t key, uint32_t lpos)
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
        uint32_t k = h->tab[j].key;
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

/* The shadow room of a set of c (see cache). */
static inline fent *set_room(const cache *c, uint64_t line) { return (fent *)(cache_set(c, line) + c->assoc); }

/* The entry of the line (slot) that the shadow holds and c does not: in its
 * set's room, else in the overflow table; NULL when neither has it. */
static inline fent *sh_find(const shadow *h, const cache *c, uint64_t line, uint32_t slot)
{
    fent *r = set_room(c, line);
    for (uint32_t i = 1; i <= c->nroom; i++)
        if (r[i].key == slot)
            return &r[i];
    return r[0].key ? tab_find(h, slot) : NULL;
}

static inline void sh_insert(shadow *h, const cache *c, uint64_t line, uint32_t slot, uint32_t lpos)
{
    fent *r = set_room(c, line);
    for (uint32_t i = 1; i <= c->nroom; i++)
        if (r[i].key == FREE) {
            r[i] = (fent){ slot, lpos };
            return;
        }
    r[0].key++;
    tab_insert(h, slot, lpos);
}

/* Removes e, an entry sh_find gave for line. */
static inline void sh_delete(shadow *h, const cache *c, uint64_t line, fent *e)
{
    fent *r = set_room(c, line);
    if ((uintptr_t)e > (uintptr_t)r && (uintptr_t)e <= (uintptr_t)(r + c->nroom)) {
        e->key = FREE;
    } else {
        tab_delete(h, e);
        r[0].key--;
    }
}

/* The line of a slot (cline: the chunks' first lines). */
static inline uint64_t slot_line(const uint64_t *cline, uint32_t slot)
{
    return cline[slot >> CHUNK_SHIFT] + (slot & CHUNK_MASK);
}

/* The position record of the line in slot, live at log position j: its
 * table entry, else its way in c. */
static inline uint32_t *lpos_of(shadow *h, const cache *c, const uint64_t *cline, uint32_t slot, uint32_t j)
{
    uint64_t line = slot_line(cline, slot);
    fent *e = sh_find(h, c, line, slot);
    if (e && e->lpos == j)
        return &e->lpos;
    way *w = cache_find(c, line);
    return w && w->lpos == j ? &w->lpos : NULL;
}

static void log_compact(shadow *h, const cache *c, const uint64_t *cline)
{
    uint32_t n = 0;
    for (uint32_t j = h->lhead; j < h->ltail; j++) {
        if (!live_get(h, j))
            continue;
        uint32_t slot = h->log[j];
        uint32_t *pp = lpos_of(h, c, cline, slot, j);
        live_clear(h, j);
        h->log[n] = slot;
        live_set(h, n);
        if (pp)
            *pp = n;
        n++;
    }
    h->lhead = 0;
    h->ltail = n;
}

/* Appends a touch of the line in slot: its position. */
static inline uint32_t log_push(shadow *h, const cache *c, const uint64_t *cline, uint32_t slot)
{
    if (h->ltail == h->lcap)
        log_compact(h, c, cline);
    h->log[h->ltail] = slot;
    live_set(h, h->ltail);
    return h->ltail++;
}

/* Drops the least recently used lines while the shadow is over capacity. */
static void shadow_trim(shadow *h, const cache *c, const uint64_t *cline)
{
    while (h->count > h->cap) {
        uint32_t j = live_next(h, h->lhead);
        h->lhead = j + 1;
        live_clear(h, j);
        h->count--;
        /* the shadow's oldest line has mostly left the cache already: the
         * table first */
        uint32_t slot = h->log[j];
        uint64_t line = slot_line(cline, slot);
        fent *e = sh_find(h, c, line, slot);
        if (e && e->lpos == j) {
            sh_delete(h, c, line, e);
        } else {
            way *w = cache_find(c, line);
            if (w && w->lpos == j)
                w->lpos = NIL;      /* still cached, no longer in the shadow */
        }
    }
}

/* A hit in the cache c: way w becomes the shadow's most recent line. */
static inline void shadow_hit(shadow *h, const cache *c, const uint64_t *cline, way *w)
{
    if (w->lpos != NIL) {
        if (w->lpos == h->ltail - 1)
            return;                 /* already the most recent */
        live_clear(h, w->lpos);
    } else {
        h->count++;                 /* back into the shadow */
    }
    w->lpos = log_push(h, c, cline, w->slot);
    if (h->count > h->cap)
        shadow_trim(h, c, cline);
}

/* A miss of the cache c on the line in slot (its way not yet in c): *fa_hit = 1 when the
 * shadow held it (never when `first`: the line's first touch by this
 * processor, which no shadow can hold). Returns the position to keep in the
 * line's new way. */
static uint32_t shadow_miss(shadow *h, const cache *c, const uint64_t *cline, uint64_t line, uint32_t slot,
                            int first, int *fa_hit)
{
    fent *e = first ? NULL : sh_find(h, c, line, slot);
    if (e) {
        *fa_hit = 1;
        live_clear(h, e->lpos);
        sh_delete(h, c, line, e);
    } else {
        *fa_hit = 0;
        h->count++;
    }
    uint32_t p = log_push(h, c, cline, slot);
    if (h->count > h->cap)
        shadow_trim(h, c, cline);
    return p;
}

/* Way v leaves the cache (replaced or invalidated): the shadow keeps the
 * line when replaced, drops it when invalidated. */
static void shadow_leave(shadow *h, const cache *c, const way *v, int keep)
{
    if (v->lpos == NIL)
        return;
    if (keep) {
        sh_insert(h, c, w_line(v), v->slot, v->lpos);
    } else {
        live_clear(h, v->lpos);
        h->count--;
    }
}

/* The shadow loses a line (and slot) the cache c does not hold (invalidation). */
static void shadow_drop(shadow *h, const cache *c, uint64_t line, uint32_t slot)
{
    fent *e = sh_find(h, c, line, slot);
    if (e) {
        live_clear(h, e->lpos);
        h->count--;
        sh_delete(h, c, line, e);
    }
}

/* ---- line table ---- */

void sim_cache_fail(sim_ctx *s, const char *what)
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
            sim_cache_fail(s, "page table");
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
        uint64_t *nl = realloc(s->cline, ncap * sizeof *nl);
        if (!nl)
            return NIL;
        s->cline = nl;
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
    lchunk *c = sim_slab_alloc(&s->slab, sizeof *c);
    if (!c)
        return NIL;
    for (int v = 0; v < s->nviews; v++) {
        view *V = s->v[v];
        if (!V->vm)
            continue;
        vmeta *m = sim_slab_alloc(&s->slab, CHUNK_LINES * sizeof *m);
        if (!m)
            return NIL;     /* what was taken stays in the slab until the end */
        for (uint32_t k = 0; k < CHUNK_LINES; k++)
            m[k] = (vmeta){ 0, 0, 0, NIL, -1 };
        V->vm[id] = m;
    }
    c->key = key;
    s->ch[id] = c;
    s->cline[id] = (key - 1) << CHUNK_SHIFT;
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
            sim_cache_fail(s, "line table");
            return NIL;
        }
        s->memo_key = key;
        s->memo_idx = id;
    }
    uint32_t off = (uint32_t)(line & CHUNK_MASK);
    lchunk *c = s->ch[id];
    /* nobody has touched it: this access (the caller) is its first, which
     * decides the home (it sets `ever` before returning) */
    if (!c->ever[off])
        c->home[off] = (uint8_t)line_home(s, line, proc);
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
                sim_cache_fail(s, "word masks");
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
        m->mod &= ~bit;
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
            ways_push_down(set, c->assoc - 1);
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
void sim_cache_page_lost(void *ctx, int node, uint64_t page)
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
                    shadow_leave(&V->sh[q], &V->c[q], qw, 0);
                    cache_remove(&V->c[q], qw);
                } else {
                    shadow_drop(&V->sh[q], &V->c[q], line, slot);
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
    int fault_checked = 0;      /* the protocol ran: did it run out of memory? */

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
            shadow_hit(sh, c, s->cline, w);     /* its shadow state is in the way */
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
                shadow_leave(sh, c, victim, 1);
            }
            ways_push_down(set, c->assoc - 1);
            w = set;
            *w = (way){ .key = w_make(line, (unsigned)ph, ST_S), .slot = slot, .lpos = NIL };
            w->lpos = shadow_miss(sh, c, s->cline, line, slot, cold, &fa_hit);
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
                if (vi == 0 && s->h) {
                    fault = sim_hlrc_miss(s->h, proc, lo >> s->page_shift, now, cnt, &fetched);
                    fault_checked = 1;
                }
                loc = vi == 0 && fetched ? LOC_REMOTE2 : LOC_LOCAL;
                if (m) {
                    /* a node mate holding it modified supplies it and keeps a shared copy */
                    uint64_t mates = m->mod & domain & ~bit;
                    m->mod &= ~mates;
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
                        m->mod &= ~(1ULL << m->owner);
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
                                shadow_leave(&V->sh[q], &V->c[q], qw, 0);
                                cache_remove(&V->c[q], qw);
                            } else {
                                shadow_drop(&V->sh[q], &V->c[q], line, w->slot);
                            }
                        }
                        m->sharers |= bit;
                        m->owner = e;
                        m->mod |= bit;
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
                fault_checked = 1;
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
    if (fault_checked && sim_hlrc_failed(s->h))
        sim_cache_fail(s, "page table");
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
