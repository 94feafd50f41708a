/* sim_wset — one-pass working-set sweep (see sim_wset.h). */
#include "sim_wset.h"

#include "sim_slab.h"

#include <string.h>

#define EMPTY UINT32_MAX

typedef struct wlevel {
    uint64_t setmask;
    uint32_t *tags[SIM_MAX_PROCS];  /* (setmask + 1) * assoc per entity */
} wlevel;

struct sim_wset {
    int nent, nsizes;
    uint32_t line, assoc;
    uint64_t size[SIM_WSET_MAX];
    wlevel lv[SIM_WSET_MAX];
    uint64_t misses[SIM_WSET_MAX][SIM_MAX_PROCS][SIM_NPHASES];
    sim_slab slab;                  /* the tags */
};

void sim_wset_destroy(sim_wset *w)
{
    if (!w)
        return;
    sim_slab_free(&w->slab);
    sw_free(w);
}

sim_wset *sim_wset_create(int nent, uint32_t line, uint32_t assoc, const uint64_t *sizes, int nsizes, sw_error *err)
{
    if (nsizes < 1 || nsizes > SIM_WSET_MAX)
        return sw_error_usage(err, "%d working-set sizes: 1 to %d in one pass", nsizes, SIM_WSET_MAX), NULL;
    if (assoc < 1 || assoc > 64 || (assoc & (assoc - 1)))
        return sw_error_usage(err, "working-set associativity %u: a power of two from 1 to 64", assoc), NULL;
    for (int k = 0; k < nsizes; k++) {
        uint64_t z = sizes[k];
        if (!z || (z & (z - 1)) || z < (uint64_t)line * assoc || z / line > (1ULL << 31))
            return sw_error_usage(err, "working-set size %llu: a power of two of at least %u bytes (%u-way, %u B lines)",
                                  (unsigned long long)z, line * assoc, assoc, line), NULL;
        if (k && z <= sizes[k - 1])
            return sw_error_usage(err, "working-set sizes must ascend (%llu after %llu)", (unsigned long long)z,
                                  (unsigned long long)sizes[k - 1]), NULL;
    }
    sim_wset *w = sw_calloc(1, sizeof *w, err);
    if (!w)
        return NULL;
    w->nent = nent;
    w->nsizes = nsizes;
    w->line = line;
    w->assoc = assoc;
    for (int k = 0; k < nsizes; k++) {
        w->size[k] = sizes[k];
        uint64_t nsets = sizes[k] / line / assoc;
        w->lv[k].setmask = nsets - 1;
        for (int e = 0; e < nent; e++) {
            uint32_t *t = w->lv[k].tags[e] = sim_slab_alloc(&w->slab, nsets * assoc * sizeof(uint32_t));
            if (!t) {
                sim_wset_destroy(w);
                return sw_error_set(err, "out of memory for the working-set tags (%llu bytes)",
                                    (unsigned long long)sizes[k]), NULL;
            }
            memset(t, 0xff, nsets * assoc * sizeof(uint32_t));
        }
    }
    return w;
}

void sim_wset_touch(sim_wset *w, int e, int proc, int phase, uint64_t line, uint32_t slot)
{
    const uint32_t A = w->assoc;
    for (int k = 0; k < w->nsizes; k++) {
        uint32_t *set = w->lv[k].tags[e] + (line & w->lv[k].setmask) * A;
        if (set[0] == slot)
            return;                 /* MRU here: MRU at every larger size (inclusion) */
        uint32_t i = 1;
        while (i < A && set[i] != slot && set[i] != EMPTY)
            i++;
        if (i == A || set[i] != slot) {
            w->misses[k][proc][phase]++;
            if (i == A)
                i = A - 1;          /* the LRU way goes */
        }
        memmove(set + 1, set, i * sizeof *set);
        set[0] = slot;
    }
}

void sim_wset_drop(sim_wset *w, int e, uint64_t line, uint32_t slot)
{
    const uint32_t A = w->assoc;
    for (int k = 0; k < w->nsizes; k++) {
        uint32_t *set = w->lv[k].tags[e] + (line & w->lv[k].setmask) * A;
        for (uint32_t i = 0; i < A && set[i] != EMPTY; i++)
            if (set[i] == slot) {
                memmove(set + i, set + i + 1, (A - 1 - i) * sizeof *set);
                set[A - 1] = EMPTY;
                break;
            }
    }
}

void sim_wset_stats_get(const sim_wset *w, sim_wset_stats *out)
{
    memset(out, 0, sizeof *out);
    out->nsizes = w->nsizes;
    out->line = w->line;
    out->assoc = w->assoc;
    for (int k = 0; k < w->nsizes; k++) {
        out->size[k] = w->size[k];
        for (int p = 0; p < SIM_MAX_PROCS; p++)
            for (int ph = 0; ph < SIM_NPHASES; ph++) {
                out->misses[k][ph] += w->misses[k][p][ph];
                out->proc_misses[k][p] += w->misses[k][p][ph];
            }
    }
}

uint64_t sim_wset_memory_bytes(const sim_wset *w)
{
    uint64_t b = sizeof *w;
    for (int k = 0; k < w->nsizes; k++)
        b += (w->lv[k].setmask + 1) * w->assoc * sizeof(uint32_t) * (uint64_t)w->nent;
    return b;
}
