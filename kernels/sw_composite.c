/* The specialized compositing functions and their dispatch table. */
#include <string.h>

#include "sw_render.h"

#define SW_FN composite_g_flat
#define SW_NCH 1
#define SW_SHADED 0
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN composite_g_flat_dc
#define SW_NCH 1
#define SW_SHADED 0
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN composite_g_shade
#define SW_NCH 1
#define SW_SHADED 1
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN composite_g_shade_dc
#define SW_NCH 1
#define SW_SHADED 1
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN composite_rgb_flat
#define SW_NCH 3
#define SW_SHADED 0
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN composite_rgb_flat_dc
#define SW_NCH 3
#define SW_SHADED 0
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN composite_rgb_shade
#define SW_NCH 3
#define SW_SHADED 1
#define SW_DEPTHCUE 0
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

#define SW_FN composite_rgb_shade_dc
#define SW_NCH 3
#define SW_SHADED 1
#define SW_DEPTHCUE 1
#include "sw_composite_impl.h"
#undef SW_FN
#undef SW_NCH
#undef SW_SHADED
#undef SW_DEPTHCUE

/* Indexed by [rgb][shaded][depth_cue]. */
static const sw_composite_fn composite_table[2][2][2] = {
    { { composite_g_flat, composite_g_flat_dc }, { composite_g_shade, composite_g_shade_dc } },
    { { composite_rgb_flat, composite_rgb_flat_dc }, { composite_rgb_shade, composite_rgb_shade_dc } },
};

sw_composite_fn sw_composite_select(int rgb, int shaded, int depth_cue)
{
    return composite_table[!!rgb][!!shaded][!!depth_cue];
}
