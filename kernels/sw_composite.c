/* The native compositing functions, one per effect combination, and their
 * dispatch table (sw_composite_all.h). */
#include <string.h>

#include "sw_render.h"

#define SW_COMPOSITE_PREFIX composite
#include "sw_composite_all.h"

sw_composite_fn sw_composite_select(int rgb, int shaded, int depth_cue)
{
    return composite_table[!!rgb][!!shaded][!!depth_cue];
}

const sw_kernel_consts *sw_kernel_consts_get(void)
{
    static const sw_kernel_consts k = { SW_DECODE_AHEAD, SW_PREFETCH_SLICES, SW_ROW_BLOCK };
    return &k;
}
