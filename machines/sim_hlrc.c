/* sim_hlrc — home-based lazy release consistency (see sim_hlrc.h). */
#include "sim_hlrc.h"
#include "sim_slab.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NIL UINT32_MAX
#define PCHUNK_SHIFT 8
#define PCHUNK (1u << PCHUNK_SHIFT)

typedef struct hpage {
    uint64_t valid;     /* nodes holding a valid copy (the home always does) */
    uint64_t twin;      /* nodes holding a twin */
    uint64_t writers;   /* processors whose current interval wrote the page */
    uint64_t ready;     /* the home has applied every diff sent so far by then */
    uint64_t held;      /* nodes that have fetched a copy (a refetch is a fault of one of them) */
    uint32_t twins;     /* first twin record, NIL none */
    uint8_t home, known;
} hpage;

typedef struct pchunk {
    hpage p[PCHUNK];
} pchunk;

/* A twin at one node: the words written since it was made. */
typedef struct trec {
    uint32_t next;
    uint32_t node;
    uint64_t bits[];    /* wpp / 64 */
} trec;

typedef struct hproc {
    uint32_t vc[SIM_MAX_PROCS];
    uint64_t *wl;       /* pages of the current interval */
    uint32_t nwl, wlcap;
    /* closed intervals: interval i (i >= ivbase) holds the pages
     * np[ivend[i - ivbase - 1] .. ivend[i - ivbase]) (from 0 for the first) */
    uint64_t *np;
    uint64_t nnp, npcap;
    uint64_t *ivend;
    uint32_t niv, ivcap, ivbase;
} hproc;

/* A bus as capacity per time slot: a transfer takes the free cycles of
 * the slots from its arrival on, so requests that arrive out of host order
 * still find the capacity left at their own time, and a long transfer
 * shares the bus with short ones slot by slot instead of holding it whole.
 * A ring of slots covers BUS_SLOTS * BUS_SLOT cycles; a slot's tag is its
 * absolute number (older entries are recycled; a request older than the
 * ring finds the bus free). */
#define BUS_SLOT 256
#define BUS_SLOTS 8192
typedef struct bus {
    uint64_t tag[BUS_SLOTS];
    uint16_t used[BUS_SLOTS];
} bus;

#define MEM_SMALL 256
typedef struct hnode {
    uint32_t applied[SIM_MAX_PROCS];    /* intervals of each processor applied here */
    bus *mem, *io;                      /* the node's memory bus and I/O bus */
} hnode;

struct sim_hlrc {
    sim_machine m;
    int nprocs, ppn, nnodes;
    uint32_t page, wpp, nbits;          /* page bytes, words a page, bitmap words */
    uint32_t seg_shift;                 /* page number >> seg_shift = its segment (sim_page_seg) */
    double mem_cpb, io_cpb;             /* cycles a byte on the buses */
    uint32_t mem_small[MEM_SMALL + 1];  /* mem_cycles of 0..MEM_SMALL bytes (line fills, upgrades) */
    sim_hlrc_drop_fn drop;
    void *drop_ctx;
    /* page table: chunk number -> chunk (open addressing on key + 1) */
    uint64_t *ckey;
    uint32_t *cidx;
    uint32_t ccap, nchunks, chunks_cap;
    pchunk **ch;
    sim_slab slab;                      /* the chunks */
    uint64_t memo_key;
    uint32_t memo_idx;
    /* twin records */
    unsigned char *tpool;
    uint32_t tsize, tused, tcap, tfree;
    hproc p[SIM_MAX_PROCS];
    hnode n[SIM_MAX_PROCS];
    sim_page_seg seg[SIM_SEGS];
    int failed;
};

static inline uint64_t mix(uint64_t k)
{
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return k;
}

int sim_hlrc_node(const sim_hlrc *h, int proc) { return proc / h->ppn; }
int sim_hlrc_nnodes(const sim_hlrc *h) { return h->nnodes; }
int sim_hlrc_failed(const sim_hlrc *h) { return h->failed; }
const uint32_t *sim_hlrc_vc(const sim_hlrc *h, int proc) { return h->p[proc].vc; }
const sim_page_seg *sim_hlrc_segments(const sim_hlrc *h) { return h->seg; }

static sim_page_seg *seg_of(sim_hlrc *h, uint64_t page)
{
    uint64_t g = page >> h->seg_shift;
    return &h->seg[g < SIM_SEGS - 1 ? g : SIM_SEGS - 1];
}

void sim_hlrc_destroy(sim_hlrc *h)
{
    if (!h)
        return;
    sim_slab_free(&h->slab);
    free(h->ch);
    sw_free(h->ckey);
    sw_free(h->cidx);
    free(h->tpool);
    for (int i = 0; i < SIM_MAX_PROCS; i++) {
        free(h->p[i].wl);
        free(h->p[i].np);
        free(h->p[i].ivend);
        sw_free(h->n[i].mem);
        sw_free(h->n[i].io);
    }
    sw_free(h);
}

static uint64_t bus_cycles(double cpb, uint32_t width, uint64_t bytes);

sim_hlrc *sim_hlrc_create(const sim_machine *m, int nprocs, sim_hlrc_drop_fn drop, void *drop_ctx, sw_error *err)
{
    sim_hlrc *h = sw_calloc(1, sizeof *h, err);
    if (!h)
        return NULL;
    h->m = *m;
    h->nprocs = nprocs;
    h->ppn = m->procs_per_node;
    h->nnodes = (nprocs + h->ppn - 1) / h->ppn;
    h->page = m->page_size;
    h->wpp = m->page_size / 4;
    h->nbits = (h->wpp + 63) / 64;
    h->seg_shift = SIM_SEG_SHIFT - (uint32_t)__builtin_ctz(m->page_size);   /* page_size: a power of two */
    h->mem_cpb = m->clock_mhz / m->svm.mem_bus_mb_s;   /* MB/s = bytes/us; cycles/us = MHz */
    h->io_cpb = m->clock_mhz / m->svm.io_bus_mb_s;
    for (uint32_t b = 0; b <= MEM_SMALL; b++)
        h->mem_small[b] = (uint32_t)bus_cycles(h->mem_cpb, m->svm.mem_bus_width, b);
    h->drop = drop;
    h->drop_ctx = drop_ctx;
    h->tsize = (uint32_t)(sizeof(trec) + h->nbits * sizeof(uint64_t));
    h->tfree = NIL;
    h->ccap = 1u << 8;
    h->ckey = sw_calloc(h->ccap, sizeof *h->ckey, err);
    h->cidx = sw_malloc(h->ccap, sizeof *h->cidx, err);
    if (!h->ckey || !h->cidx) {
        sim_hlrc_destroy(h);
        return NULL;
    }
    for (int n = 0; n < h->nnodes; n++)
        if (!(h->n[n].mem = sw_calloc(1, sizeof(bus), err)) || !(h->n[n].io = sw_calloc(1, sizeof(bus), err))) {
            sim_hlrc_destroy(h);
            return NULL;
        }
    return h;
}

/* The slot entry for absolute slot k, or NULL when k is older than the
 * ring (then the bus counts as free). */
static inline uint16_t *slot_at(bus *b, uint64_t k)
{
    uint32_t i = (uint32_t)(k % BUS_SLOTS);
    if (b->tag[i] == k + 1)
        return &b->used[i];
    if (b->tag[i] > k + 1)
        return NULL;
    b->tag[i] = k + 1;
    b->used[i] = 0;
    return &b->used[i];
}

/* A transfer of `dur` cycles arriving at t takes the free cycles of the
 * slots from t on; returns when its last cycle is served. */
static uint64_t bus_take(bus *b, uint64_t t, uint64_t dur)
{
    if (!dur)
        return t;
    uint64_t k = t / BUS_SLOT, end = t;
    /* the arrival's slot: its free cycles from t on */
    uint64_t from = t - k * BUS_SLOT;
    uint16_t *u = slot_at(b, k);
    uint64_t used = u ? *u : 0, start = used > from ? used : from;
    if (start < BUS_SLOT) {
        uint64_t take = SW_MIN(dur, BUS_SLOT - start);
        if (u)
            *u = (uint16_t)(start + take > used ? SW_MIN(BUS_SLOT, used + take) : used);
        dur -= take;
        end = k * BUS_SLOT + start + take;
    }
    /* later slots: their free cycles from their start */
    while (dur) {
        k++;
        u = slot_at(b, k);
        used = u ? *u : 0;
        if (used < BUS_SLOT) {
            uint64_t take = SW_MIN(dur, BUS_SLOT - used);
            if (u)
                *u = (uint16_t)(used + take);
            dur -= take;
            end = k * BUS_SLOT + used + take;
        }
    }
    return end;
}

/* `cycles` of a bus spread evenly over [t0, t1) (a stream at another
 * bus's rate), each slot giving at most its free capacity; returns the
 * cycles a busy bus could not give in that time (0 when it kept up). */
static uint64_t bus_spread(bus *b, uint64_t t0, uint64_t t1, uint64_t cycles)
{
    if (t1 <= t0 || !cycles)
        return cycles;
    uint64_t k0 = t0 / BUS_SLOT, k1 = (t1 - 1) / BUS_SLOT, n = k1 - k0 + 1;
    uint64_t per = (cycles + n - 1) / n, left = cycles;
    for (uint64_t k = k0; k <= k1 && left; k++) {
        uint16_t *u = slot_at(b, k);
        uint64_t take = SW_MIN(per, left);
        if (u) {
            take = SW_MIN(take, (uint64_t)(BUS_SLOT - *u));
            *u = (uint16_t)(*u + take);
        }
        left -= take;
    }
    return left;
}

/* Cycles a bus of `cpb` cycles a byte and `width` bytes a bus cycle is held
 * for `bytes`: whole bus cycles. */
static uint64_t bus_cycles(double cpb, uint32_t width, uint64_t bytes)
{
    uint64_t beats = (bytes + width - 1) / width;
    return (uint64_t)ceil((double)(beats * width) * cpb - 1e-9);
}

static uint64_t mem_cycles(const sim_hlrc *h, uint64_t bytes)
{
    return bytes <= MEM_SMALL ? h->mem_small[bytes] : bus_cycles(h->mem_cpb, h->m.svm.mem_bus_width, bytes);
}
static uint64_t io_cycles(const sim_hlrc *h, uint64_t bytes) { return bus_cycles(h->io_cpb, h->m.svm.io_bus_width, bytes); }

static inline uint64_t max64(uint64_t a, uint64_t b) { return a > b ? a : b; }

/* node n's memory bus for `dur` cycles from t (a processor's transfer). */
static uint64_t hold_mem(sim_hlrc *h, int n, uint64_t t, uint64_t dur)
{
    return bus_take(h->n[n].mem, t, dur);
}

/* A DMA of `bytes` between node n's memory and its network interface: the
 * I/O bus carries it, the memory bus streams it at the I/O bus's pace (the
 * bridge); returns the end. The memory side takes the memory bus's free
 * capacity over the transfer; what a memory bus kept busy by the node's
 * processors (line fills, write-throughs, twins, diffs) cannot give in
 * that time is served after it, so the DMA ends later: the memory-bus
 * contention that delays page transfers and synchronization messages
 * (section 5.5.2 of the paper). */
static uint64_t dma(sim_hlrc *h, int n, uint64_t bytes, uint64_t t)
{
    hnode *x = &h->n[n];
    uint64_t io = io_cycles(h, bytes), mem = mem_cycles(h, bytes);
    uint64_t end = bus_take(x->io, t, io);
    uint64_t start = end > io ? end - io : 0;
    if (mem > io)   /* a memory bus slower than the I/O bus: it paces */
        return bus_take(x->mem, start, mem);
    uint64_t left = bus_spread(x->mem, start, end, mem);
    return left ? bus_take(x->mem, end, left) : end;
}

uint64_t sim_hlrc_message(sim_hlrc *h, int from, int to, uint32_t bytes, uint64_t now, sim_counts *c)
{
    if (c)
        c->messages++;
    uint64_t b = (uint64_t)bytes + h->m.svm.header;
    if (from == to)     /* through the node's memory */
        return hold_mem(h, from, now, mem_cycles(h, b)) + h->m.lat.local;
    uint64_t t = now + h->m.svm.send_overhead;
    t = dma(h, from, b, t);
    t += h->m.svm.network_latency;
    t = dma(h, to, b, t);
    return t + h->m.svm.receive_overhead;
}

void sim_hlrc_reset_time(sim_hlrc *h)
{
    for (int n = 0; n < h->nnodes; n++) {
        memset(h->n[n].mem, 0, sizeof(bus));
        memset(h->n[n].io, 0, sizeof(bus));
    }
    for (uint32_t i = 0; i < h->nchunks; i++)
        for (uint32_t k = 0; k < PCHUNK; k++)
            h->ch[i]->p[k].ready = 0;
    /* Intervals every other node has applied are dropped. */
    for (int q = 0; q < h->nprocs; q++) {
        hproc *x = &h->p[q];
        uint32_t low = x->ivbase + x->niv;
        for (int n = 0; n < h->nnodes; n++)
            if (n != sim_hlrc_node(h, q) && h->n[n].applied[q] < low)
                low = h->n[n].applied[q];
        uint32_t drop = low - x->ivbase;
        if (!drop)
            continue;
        uint64_t off = x->ivend[drop - 1];
        memmove(x->np, x->np + off, (x->nnp - off) * sizeof *x->np);
        x->nnp -= off;
        for (uint32_t i = drop; i < x->niv; i++)
            x->ivend[i - drop] = x->ivend[i] - off;
        x->niv -= drop;
        x->ivbase += drop;
    }
}

/* ---- pages ---- */

static hpage *page_get(sim_hlrc *h, uint64_t page)
{
    uint64_t key = (page >> PCHUNK_SHIFT) + 1;
    uint32_t id;
    if (key == h->memo_key) {
        id = h->memo_idx;
    } else {
        uint32_t mask = h->ccap - 1, j = (uint32_t)(mix(key) & mask);
        while (h->ckey[j] && h->ckey[j] != key)
            j = (j + 1) & mask;
        if (h->ckey[j]) {
            id = h->cidx[j];
        } else {
            if ((uint64_t)(h->nchunks + 1) * 2 > h->ccap) {
                uint32_t ncap = h->ccap * 2;
                uint64_t *nk = sw_calloc(ncap, sizeof *nk, NULL);
                uint32_t *ni = sw_malloc(ncap, sizeof *ni, NULL);
                if (!nk || !ni) {
                    sw_free(nk);
                    sw_free(ni);
                    h->failed = 1;
                    return NULL;
                }
                for (uint32_t i = 0; i < h->ccap; i++)
                    if (h->ckey[i]) {
                        uint32_t q = (uint32_t)(mix(h->ckey[i]) & (ncap - 1));
                        while (nk[q]) q = (q + 1) & (ncap - 1);
                        nk[q] = h->ckey[i];
                        ni[q] = h->cidx[i];
                    }
                sw_free(h->ckey);
                sw_free(h->cidx);
                h->ckey = nk;
                h->cidx = ni;
                h->ccap = ncap;
                mask = ncap - 1;
                j = (uint32_t)(mix(key) & mask);
                while (h->ckey[j])
                    j = (j + 1) & mask;
            }
            if (h->nchunks == h->chunks_cap) {
                uint32_t ncap = h->chunks_cap ? h->chunks_cap * 2 : 64;
                pchunk **nc = realloc(h->ch, ncap * sizeof *nc);
                if (!nc) {
                    h->failed = 1;
                    return NULL;
                }
                h->ch = nc;
                h->chunks_cap = ncap;
            }
            pchunk *c = sim_slab_alloc(&h->slab, sizeof *c);
            if (!c) {
                h->failed = 1;
                return NULL;
            }
            for (uint32_t k = 0; k < PCHUNK; k++)
                c->p[k].twins = NIL;
            id = h->nchunks++;
            h->ch[id] = c;
            h->ckey[j] = key;
            h->cidx[j] = id;
        }
        h->memo_key = key;
        h->memo_idx = id;
    }
    hpage *g = &h->ch[id]->p[page & (PCHUNK - 1)];
    if (!g->known) {
        g->home = (uint8_t)(page % (uint64_t)h->nnodes);
        g->known = 1;
    }
    return g;
}

static trec *trec_at(const sim_hlrc *h, uint32_t i) { return (trec *)(void *)(h->tpool + (size_t)i * h->tsize); }

static trec *twin_of(sim_hlrc *h, hpage *g, int node)
{
    for (uint32_t i = g->twins; i != NIL; i = trec_at(h, i)->next)
        if (trec_at(h, i)->node == (uint32_t)node)
            return trec_at(h, i);
    return NULL;
}

static trec *twin_new(sim_hlrc *h, hpage *g, int node)
{
    uint32_t i;
    if (h->tfree != NIL) {
        i = h->tfree;
        h->tfree = trec_at(h, i)->next;
    } else {
        if (h->tused == h->tcap) {
            uint32_t ncap = h->tcap ? h->tcap * 2 : 256;
            unsigned char *np = realloc(h->tpool, (size_t)ncap * h->tsize);
            if (!np) {
                h->failed = 1;
                return NULL;
            }
            h->tpool = np;
            h->tcap = ncap;
        }
        i = h->tused++;
    }
    trec *t = trec_at(h, i);
    t->node = (uint32_t)node;
    memset(t->bits, 0, h->nbits * sizeof(uint64_t));
    t->next = g->twins;
    g->twins = i;
    g->twin |= 1ULL << node;
    return t;
}

static void twin_free(sim_hlrc *h, hpage *g, int node)
{
    for (uint32_t *pp = &g->twins; *pp != NIL; pp = &trec_at(h, *pp)->next)
        if (trec_at(h, *pp)->node == (uint32_t)node) {
            uint32_t i = *pp;
            *pp = trec_at(h, i)->next;
            trec_at(h, i)->next = h->tfree;
            h->tfree = i;
            break;
        }
    g->twin &= ~(1ULL << node);
}

static int wl_add(sim_hlrc *h, hproc *x, uint64_t page)
{
    if (x->nwl == x->wlcap) {
        uint32_t ncap = x->wlcap ? x->wlcap * 2 : 64;
        uint64_t *n = realloc(x->wl, ncap * sizeof *n);
        if (!n) {
            h->failed = 1;
            return -1;
        }
        x->wl = n;
        x->wlcap = ncap;
    }
    x->wl[x->nwl++] = page;
    return 0;
}

/* Sends node n's diff of page g to its home from time t (n's processor
 * makes it); returns when the home's acknowledgement is back, *sent = when
 * the maker is free to send the next one. */
static uint64_t flush_diff(sim_hlrc *h, hpage *g, int n, uint64_t t, uint64_t *sent, sim_counts *c)
{
    trec *tw = twin_of(h, g, n);
    uint64_t words = 0, runs = 0;
    int prev = 0;
    for (uint32_t k = 0; k < h->nbits; k++) {
        uint64_t b = tw->bits[k];
        words += (uint64_t)__builtin_popcountll(b);
        /* runs start where a set bit follows a clear one */
        uint64_t starts = b & ~((b << 1) | (uint64_t)prev);
        runs += (uint64_t)__builtin_popcountll(starts);
        prev = (int)(b >> 63);
    }
    /* compare page and twin: both read over the memory bus while the
     * processor compares word by word */
    uint64_t bus_end = hold_mem(h, n, t, mem_cycles(h, 2ULL * h->page));
    uint64_t made = max64(bus_end, t + (uint64_t)ceil(h->m.svm.diff_word * h->wpp));
    uint32_t bytes = (uint32_t)(4 * words + 4 * runs);
    uint64_t arrive = sim_hlrc_message(h, n, g->home, bytes, made, c);
    *sent = made + h->m.svm.send_overhead;
    uint64_t mem_end = hold_mem(h, g->home, arrive, mem_cycles(h, 2ULL * bytes));
    uint64_t applied = max64(mem_end, arrive + (uint64_t)ceil(h->m.svm.apply_word * (double)words));
    if (applied > g->ready)
        g->ready = applied;
    uint64_t ack = sim_hlrc_message(h, g->home, n, 0, applied, c);
    twin_free(h, g, n);
    c->diffs++;
    c->diff_bytes += bytes;
    return ack;
}

/* ---- accesses ---- */

uint32_t sim_hlrc_miss(sim_hlrc *h, int proc, uint64_t page, uint64_t now, sim_counts *c, int *fetched)
{
    *fetched = 0;
    hpage *g = page_get(h, page);
    int n = sim_hlrc_node(h, proc);
    if (!g || g->home == n || (g->valid >> n & 1))
        return 0;
    uint64_t t = now + h->m.svm.fault_trap;
    t = sim_hlrc_message(h, n, g->home, 0, t, c);      /* the request */
    t = max64(t, g->ready);                             /* the home waits for pending diffs */
    t = sim_hlrc_message(h, g->home, n, h->page, t, c); /* the page */
    g->valid |= 1ULL << n;
    c->page_faults++;
    c->data_cycles += t - now;
    sim_page_seg *sg = seg_of(h, page);
    sg->faults++;
    sg->refetches += g->held >> n & 1;
    sg->data_cycles += t - now;
    g->held |= 1ULL << n;
    *fetched = 1;
    return (uint32_t)SW_MIN(t - now, (uint64_t)UINT32_MAX);
}

uint32_t sim_hlrc_write(sim_hlrc *h, int proc, uint64_t page, uint32_t w0, uint32_t w1, uint64_t now,
                        sim_counts *c)
{
    hpage *g = page_get(h, page);
    if (!g)
        return 0;
    int n = sim_hlrc_node(h, proc);
    if (!(g->writers >> proc & 1)) {
        if (wl_add(h, &h->p[proc], page))
            return 0;
        g->writers |= 1ULL << proc;
    }
    if (g->home == n)
        return 0;
    uint64_t cost = 0;
    trec *tw = (g->twin >> n & 1) ? twin_of(h, g, n) : NULL;
    if (!tw) {
        /* a write fault: the twin is a copy of the page over the memory bus */
        uint64_t t = now + h->m.svm.fault_trap;
        t = hold_mem(h, n, t, mem_cycles(h, 2ULL * h->page));
        cost = t - now;
        if (!(tw = twin_new(h, g, n)))
            return 0;
        c->twins++;
        c->diff_cycles += cost;
    }
    for (uint32_t k = w0; k <= w1; k++)
        tw->bits[k >> 6] |= 1ULL << (k & 63);
    return (uint32_t)cost;
}

uint32_t sim_hlrc_bus(sim_hlrc *h, int proc, uint32_t bytes, uint64_t now)
{
    uint64_t dur = mem_cycles(h, bytes);
    uint64_t end = bus_take(h->n[sim_hlrc_node(h, proc)].mem, now, dur);
    return (uint32_t)(end - now - dur);
}

/* ---- synchronization ---- */

uint64_t sim_hlrc_release(sim_hlrc *h, int proc, uint64_t now, sim_counts *c)
{
    hproc *x = &h->p[proc];
    if (!x->nwl)
        return 0;
    int n = sim_hlrc_node(h, proc);
    uint64_t sent = now, done = now;
    for (uint32_t i = 0; i < x->nwl; i++) {
        hpage *g = page_get(h, x->wl[i]);
        if (!g)
            return 0;
        g->writers &= ~(1ULL << proc);
        if (g->home != n && (g->twin >> n & 1))
            done = max64(done, flush_diff(h, g, n, sent, &sent, c));
    }
    done = max64(done, sent);
    /* close the interval: its pages become write notices */
    if (x->nnp + x->nwl > x->npcap) {
        uint64_t ncap = x->npcap ? x->npcap * 2 : 1024;
        while (ncap < x->nnp + x->nwl)
            ncap *= 2;
        uint64_t *np = realloc(x->np, ncap * sizeof *np);
        if (!np) {
            h->failed = 1;
            return 0;
        }
        x->np = np;
        x->npcap = ncap;
    }
    if (x->niv == x->ivcap) {
        uint32_t ncap = x->ivcap ? x->ivcap * 2 : 256;
        uint64_t *ie = realloc(x->ivend, ncap * sizeof *ie);
        if (!ie) {
            h->failed = 1;
            return 0;
        }
        x->ivend = ie;
        x->ivcap = ncap;
    }
    memcpy(x->np + x->nnp, x->wl, x->nwl * sizeof *x->wl);
    x->nnp += x->nwl;
    x->ivend[x->niv++] = x->nnp;
    x->vc[proc]++;
    x->nwl = 0;
    c->diff_cycles += done - now;
    return done - now;
}

uint64_t sim_hlrc_acquire(sim_hlrc *h, int proc, const uint32_t *vc, uint64_t now, sim_counts *c)
{
    hproc *x = &h->p[proc];
    int n = sim_hlrc_node(h, proc);
    hnode *nd = &h->n[n];
    uint64_t t = now, sent = now;
    for (int q = 0; q < h->nprocs; q++) {
        if (vc && vc[q] > x->vc[q])
            x->vc[q] = vc[q];
        if (sim_hlrc_node(h, q) == n || nd->applied[q] >= x->vc[q])
            continue;
        hproc *y = &h->p[q];
        uint32_t from = nd->applied[q] > y->ivbase ? nd->applied[q] : y->ivbase, to = x->vc[q];
        for (uint32_t i = from; i < to; i++) {
            uint32_t k = i - y->ivbase;
            uint64_t lo = k ? y->ivend[k - 1] : 0, hi = y->ivend[k];
            for (uint64_t j = lo; j < hi; j++) {
                hpage *g = page_get(h, y->np[j]);
                if (!g)
                    return 0;
                if (g->home == n || !(g->valid >> n & 1))
                    continue;
                if (g->twin >> n & 1)      /* our own writes go home first */
                    t = max64(t, flush_diff(h, g, n, max64(sent, t), &sent, c));
                g->valid &= ~(1ULL << n);
                t += h->m.svm.protect;
                c->page_invals++;
                seg_of(h, y->np[j])->invals++;
                h->drop(h->drop_ctx, n, y->np[j]);
            }
        }
        nd->applied[q] = to;
    }
    return t - now;
}

uint64_t sim_hlrc_memory_bytes(const sim_hlrc *h)
{
    uint64_t b = sizeof *h + (uint64_t)h->nchunks * sizeof(pchunk) + (uint64_t)h->ccap * 12 +
                 (uint64_t)h->tcap * h->tsize + (uint64_t)h->nnodes * 2 * sizeof(bus);
    for (int q = 0; q < h->nprocs; q++)
        b += h->p[q].wlcap * 8ULL + h->p[q].npcap * 8 + h->p[q].ivcap * 8ULL;
    return b;
}
