/* The traced build of the kernels (see sim_kernels.h). */
#include "sim_kernels.h"

#include <math.h>
#include <string.h>

/* A hooked reference of the processor whose scratch is `s`. The scheduler
 * knows which processor runs; trace->proc is kept for checks and debugging.
 * The busy time of the work before it is charged first (sim_kernels.h). */
static inline void sim_trace_ref(const sw_scratch *s, const void *p, size_t n, int is_write)
{
    sim_trace *t = s->trace;
    if (t->counting) {
        t->refs++;
        return;
    }
    if (t->busy_per_ref > 0)
        sim_trace_busy(t, t->busy_per_ref);
    sim_sched_access(t->sched, sim_addr_map_translate(t->map, (uintptr_t)p, &t->hint, &t->unmapped), (uint32_t)n,
                     is_write);
}

_Static_assert(SIM_MAX_REGIONS + 2 <= SIM_SEGS, "every region has its own page-fault segment (sim_page_seg)");

static void add_region(void *ctx, const char *name, const void *p, size_t bytes)
{
    sim_addr_map *m = ctx;
    if (m->n >= SIM_MAX_REGIONS) {
        m->overflow = 1;
        return;
    }
    sim_region *g = &m->r[m->n];
    g->lo = (uintptr_t)p;
    g->len = bytes;
    g->base = (uintptr_t)(m->n + 1) << SIM_SEG_SHIFT;   /* region i in page-fault segment i + 1 */
    g->name = name;
    m->n++;
}

void sim_addr_map_renderer(sim_addr_map *m, const sw_renderer *r)
{
    m->n = 0;
    m->overflow = 0;
    sw_renderer_buffers(r, add_region, m);
}

#define SW_TRACE_R(p, n) sim_trace_ref(s, (p), (n), 0)
#define SW_TRACE_W(p, n) sim_trace_ref(s, (p), (n), 1)
#define SW_WARP_WORK(n) sim_trace_busy((sim_trace *)s->trace, ((sim_trace *)s->trace)->warp_cycles * (double)(n))

#define SW_COMPOSITE_PREFIX sim_composite
#include "sw_composite_all.h"

/* The compositing loop's block of rows (sw_composite_impl.h): the busy
 * wrapper (sim_backend.c) hands it ranges of this size, which it composites
 * exactly as one call over the whole range. */
const int sim_composite_row_block = SW_ROW_BLOCK;

#define SW_WARP_BAND_FN sim_warp_band
#define SW_WARP_RECT_FN sim_warp_rect
#include "sw_warp_impl.h"
#undef SW_WARP_BAND_FN
#undef SW_WARP_RECT_FN


sw_composite_fn sim_composite_select(int rgb, int shaded, int depth_cue)
{
    return sim_composite_table[!!rgb][!!shaded][!!depth_cue];
}

sw_warp_band_fn sim_warp_band_fn(void) { return sim_warp_band; }
sw_warp_rect_fn sim_warp_rect_fn(void) { return sim_warp_rect; }

void sim_kernels_install(sw_renderer *r)
{
    r->composite = sim_composite_select(r->opts.rgb, r->opts.shading, r->opts.depth_cue);
    r->warp_band = sim_warp_band;
    r->warp_rect = sim_warp_rect;
    r->warp_clear = sim_warp_band_clear;
}
