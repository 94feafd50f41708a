/*
 * sim_kernels — the renderer's kernels compiled a second time with their
 * memory hooks on (kernels/sw_composite_impl.h, kernels/sw_warp_impl.h):
 * every hooked reference is a sim_sched_access of the calling virtual
 * processor, found through sw_scratch.trace.
 *
 * Hooked: the classified volume (run lengths, voxels, scanline offsets and
 * extents), the intermediate image and its skip links as the compositing
 * loop clears them, the intermediate image as the warp reads it, and the
 * final image. Not hooked: shading and opacity tables, slice tables and the
 * per-thread decode buffers (small, private, always cached), and the
 * engine's own bookkeeping (queues are represented by the simulated locks).
 */
#ifndef SIM_KERNELS_H
#define SIM_KERNELS_H

#include "sim_sched.h"
#include "sw_render.h"

/* Host buffers seen by the hooks, each moved to a fixed simulated address
 * (region i at (i + 1) << SIM_SEG_SHIFT, sim_cache.h): the simulated layout - cache sets, page
 * homes - then does not depend on where the host's allocator put them, so
 * two simulations of the same run give the same numbers. */
#define SIM_MAX_REGIONS SW_RENDERER_BUFFERS_MAX
typedef struct sim_region {
    uintptr_t lo, len, base;
    const char *name;           /* sw_renderer_buffers' name (a string literal) */
} sim_region;
typedef struct sim_addr_map {
    int n;
    int overflow;               /* the renderer listed more buffers than regions */
    sim_region r[SIM_MAX_REGIONS];
} sim_addr_map;

/* The renderer's traced buffers as they are now (sw_renderer_buffers:
 * volume encodings of the three axes, intermediate image, skip links, row
 * extents, final image), region i for the i-th: rebuild after buffers may
 * have grown (every frame). */
void sim_addr_map_renderer(sim_addr_map *m, const sw_renderer *r);

/* *hint: the region found last time (kept per caller: consecutive
 * references mostly stay in one region). An address in no region is
 * returned as it is and counted in *unmapped: the simulated layout would
 * then depend on the host's allocator, so the backend fails such a run. */
static inline uintptr_t sim_addr_map_translate(const sim_addr_map *m, uintptr_t a, int *hint, uint64_t *unmapped)
{
    int h = *hint;
    if (h < m->n && a - m->r[h].lo < m->r[h].len)
        return m->r[h].base + (a - m->r[h].lo);
    for (int i = 0; i < m->n; i++)
        if (a - m->r[i].lo < m->r[i].len) {
            *hint = i;
            return m->r[i].base + (a - m->r[i].lo);
        }
    ++*unmapped;
    return a;
}

/* What sw_scratch.trace points to in the traced build. The busy fields
 * let busy time advance as the kernels run (sim_backend.c): the compositing
 * of a row range runs twice, first counting its hooked references
 * (`counting`: the hooks only count, nothing reaches the cache or the
 * clock), then traced, with the range's busy cycles (its work counts times
 * the machine's costs) spread evenly over those references, charged before
 * each one; the warp charges `warp_cycles` per sampled pixel after each row
 * segment (SW_WARP_WORK). */
typedef struct sim_trace {
    sim_sched *sched;
    const sim_addr_map *map;
    int proc;
    int hint;                   /* the address map's region of the last reference */
    int counting;               /* the counting pass: hooks only count */
    uint64_t refs;              /* hooked references counted */
    uint64_t unmapped;          /* hooked references outside the address map */
    double busy_per_ref;        /* cycles charged before each hooked reference (0: none) */
    double busy_carry;          /* the fraction of a cycle not charged yet */
    double warp_cycles;         /* per pixel the warp samples */
    void *owner;                /* the backend */
} sim_trace;

/* Charges `cycles` of busy time to the running processor, whole cycles on
 * the clock and the fraction carried to the next charge. */
static inline void sim_trace_busy(sim_trace *t, double cycles)
{
    const double c = t->busy_carry + cycles;
    if (c >= 1.0) {
        const uint64_t w = (uint64_t)c;
        t->busy_carry = c - (double)w;
        sim_sched_advance(t->sched, w);
    } else {
        t->busy_carry = c;
    }
}

sw_composite_fn sim_composite_select(int rgb, int shaded, int depth_cue);
/* Rows the compositing loop takes as one block, from the first row of a
 * call: a call split at multiples of it from its start makes the same
 * references in the same order. */
extern const int sim_composite_row_block;
sw_warp_band_fn sim_warp_band_fn(void);
sw_warp_rect_fn sim_warp_rect_fn(void);

/* Installs the traced kernels in r (for r's effects). */
void sim_kernels_install(sw_renderer *r);

#endif
