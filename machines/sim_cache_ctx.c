/*
 * sim_cache: making and destroying a simulator context, its counts and
 * accessors, working sets and the software-coherence hooks (sim_cache.h).
 * The access path, where the time goes, is sim_cache.c; the layout both
 * share is sim_cache_int.h.
 */
#include "sim_cache_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int log2u(uint64_t v)
{
    int s = 0;
    while ((1ULL << s) < v)
        s++;
    return s;
}

/* A cache's ways, from the slab; with a shadow room per set when `room`
 * (2 to 4 ways' worth, about the set's share of the lines only a fully
 * associative cache of its size would hold). */
static int cache_init(cache *c, uint64_t size, uint32_t line, uint32_t assoc, int room, sim_slab *sl,
                      sw_error *err)
{
    uint64_t nsets = size / line / assoc;
    uint32_t r = !room ? 0 : assoc < 2 ? 2 : assoc > 4 ? 4 : assoc;
    c->assoc = assoc;
    c->stride = assoc + r;
    c->nroom = r ? 2 * r - 1 : 0;
    c->setmask = nsets - 1;
    c->w = sim_slab_alloc(sl, nsets * c->stride * sizeof(way));
    if (!c->w)
        return sw_error_set(err, "out of memory for a %llu-byte cache", (unsigned long long)size), -1;
    for (uint64_t i = 0; r && i < nsets; i++) {
        fent *f = (fent *)(c->w + i * c->stride + assoc);
        f[0] = (fent){ 0, 0 };
        for (uint32_t k = 1; k <= c->nroom; k++)
            f[k] = (fent){ FREE, 0 };
    }
    return 0;
}

static int shadow_init(shadow *h, uint32_t cap, sim_slab *sl, sw_error *err)
{
    uint64_t nb = 1;
    while (nb < (uint64_t)cap * 2)
        nb <<= 1;
    h->cap = cap;
    h->count = 0;
    h->lhead = h->ltail = 0;
    h->lcap = 8 * cap + 64;
    h->tmask = nb - 1;
    h->tab = sim_slab_alloc(sl, nb * sizeof(fent));
    h->log = sim_slab_alloc(sl, h->lcap * sizeof(uint32_t));
    h->live = sim_slab_alloc(sl, (h->lcap + 63) / 64 * sizeof(uint64_t));
    if (!h->tab || !h->log || !h->live) {
        sw_error_set(err, "out of memory for the fully associative shadow of %u lines", cap);
        return -1;
    }
    for (uint64_t i = 0; i < nb; i++)
        h->tab[i].key = FREE;
    return 0;
}

/* ---- construction ---- */

static void view_free(view *V)
{
    if (!V)
        return;
    /* caches, shadows and directory chunks are the context's slab's */
    free(V->vm);
    free(V->nwpool);
    sw_free(V);
}

void sim_destroy(sim_ctx *s)
{
    if (!s)
        return;
    for (int v = 0; v < s->nviews; v++)
        view_free(s->v[v]);
    for (int l = 0; l < s->nfilt; l++)
        sw_free(s->f[l]);
    sim_slab_free(&s->slab);        /* every cache and shadow, line chunks */
    free(s->ch);
    free(s->cline);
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
            if (cache_init(&f->c[p], lv->size, lv->line, lv->assoc, 0, &s->slab, err))
                goto fail;
    }
    if (s->is_page && !(s->h = sim_hlrc_create(m, nprocs, sim_cache_page_lost, s, err)))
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
            if (cache_init(&V->c[e], size, cline, assoc, 1, &s->slab, err) ||
                shadow_init(&V->sh[e], V->nlines, &s->slab, err))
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
        for (uint64_t i = 0; i <= c->setmask; i++)
            for (uint32_t k = 0; k < c->assoc; k++) {
                const way *w = &c->w[i * c->stride + k];
                if (w_state(w) && (w_flags(w) & F_PENDING))
                    out->c[e][w_phase(w)].kind[(w_flags(w) & F_ESSENTIAL) ? SIM_TRUE_SHARING
                                                                          : SIM_FALSE_SHARING]++;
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
        uint64_t per = (V->c[0].setmask + 1) * V->c[0].stride * sizeof(way) + (V->sh[0].tmask + 1) * sizeof(fent) +
                       (uint64_t)V->sh[0].lcap * (sizeof(uint32_t) + 1.0 / 8);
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
        sim_cache_fail(s, "write notices");
    return c;
}

uint64_t sim_acquire(sim_ctx *s, int proc, const uint32_t *vc, uint64_t now)
{
    if (!s->h || s->failed)
        return 0;
    uint64_t c = sim_hlrc_acquire(s->h, proc, vc, now, &s->v[0]->st.c[proc][s->phase[proc]]);
    if (sim_hlrc_failed(s->h))
        sim_cache_fail(s, "page table");
    return c;
}

void sim_vector_time(const sim_ctx *s, int proc, uint32_t *out)
{
    if (s->h)
        memcpy(out, sim_hlrc_vc(s->h, proc), (size_t)s->nprocs * sizeof *out);
    else
        memset(out, 0, (size_t)s->nprocs * sizeof *out);
}

const sim_page_seg *sim_page_segments(const sim_ctx *s) { return s->h ? sim_hlrc_segments(s->h) : NULL; }

uint64_t sim_message(sim_ctx *s, int proc, int from, int to, uint32_t bytes, uint64_t now)
{
    if (!s->h)
        return now;
    return sim_hlrc_message(s->h, from, to, bytes, now, &s->v[0]->st.c[proc][s->phase[proc]]);
}
