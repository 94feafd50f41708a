/*
 * Instantiates the compositing loop (sw_composite_impl.h) once per effect
 * combination — grey/RGB x flat/shaded x depth cue — with names
 * SW_COMPOSITE_PREFIX##_g_flat ... and defines the dispatch table
 * `static const sw_composite_fn SW_COMPOSITE_PREFIX##_table[2][2][2]`,
 * indexed by [rgb][shaded][depth_cue]. Included by the native build
 * (sw_composite.c) and by the simulator's traced build (machines/), which
 * defines SW_TRACE_R/W first.
 */
#define SW_CP_CAT2(a, b) a##b
#define SW_CP_CAT(a, b) SW_CP_CAT2(a, b)
#define SW_CP(name) SW_CP_CAT(SW_COMPOSITE_PREFIX, name)

#define SW_FN SW_CP(_g_flat)
#define SW_NCH 1
#define SW_SHADED 0
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN SW_CP(_g_flat_dc)
#define SW_NCH 1
#define SW_SHADED 0
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN SW_CP(_g_shade)
#define SW_NCH 1
#define SW_SHADED 1
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN SW_CP(_g_shade_dc)
#define SW_NCH 1
#define SW_SHADED 1
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN SW_CP(_rgb_flat)
#define SW_NCH 3
#define SW_SHADED 0
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN SW_CP(_rgb_flat_dc)
#define SW_NCH 3
#define SW_SHADED 0
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN SW_CP(_rgb_shade)
#define SW_NCH 3
#define SW_SHADED 1
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN SW_CP(_rgb_shade_dc)
#define SW_NCH 3
#define SW_SHADED 1
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

static const sw_composite_fn SW_CP(_table)[2][2][2] = {
    { { SW_CP(_g_flat), SW_CP(_g_flat_dc) }, { SW_CP(_g_shade), SW_CP(_g_shade_dc) } },
    { { SW_CP(_rgb_flat), SW_CP(_rgb_flat_dc) }, { SW_CP(_rgb_shade), SW_CP(_rgb_shade_dc) } },
};
