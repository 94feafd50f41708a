/* Invariants of a loaded volume (sw_volume.h), for the loader targets. */
#ifndef FUZZ_VOLUME_H
#define FUZZ_VOLUME_H

#include "fuzz_common.h"
#include "sw_dataset.h"

static inline void fuzz_check_volume(const sw_volume *v, const char *who)
{
    FUZZ_REQUIRE(v->dim[0] >= 1 && v->dim[1] >= 1 && v->dim[2] >= 1, "%s: dims %d %d %d", who, v->dim[0], v->dim[1],
                 v->dim[2]);
    FUZZ_REQUIRE(v->data != NULL, "%s: no voxels", who);
    FUZZ_REQUIRE(v->type == SW_VOX_U8 || v->type == SW_VOX_U16 || v->type == SW_VOX_F32, "%s: type %d", who,
                 (int)v->type);
    for (int a = 0; a < 3; a++)
        FUZZ_REQUIRE(isfinite(v->spacing[a]) && v->spacing[a] > 0, "%s: spacing[%d] = %g", who, a, v->spacing[a]);
    FUZZ_REQUIRE(isfinite(v->range[0]) && isfinite(v->range[1]) && v->range[0] <= v->range[1], "%s: range %g..%g",
                 who, v->range[0], v->range[1]);
    size_t n = (size_t)v->dim[0] * (size_t)v->dim[1] * (size_t)v->dim[2];
    FUZZ_REQUIRE(n <= ((size_t)1 << 31), "%s: %zu voxels from a %u-byte input", who, n, FUZZ_MAX_INPUT);
    /* every voxel readable (ASan catches a short buffer), floats finite */
    if (v->type == SW_VOX_F32) {
        const float *f = v->data;
        for (size_t i = 0; i < n; i++)
            FUZZ_REQUIRE(isfinite(f[i]), "%s: voxel %zu is %g", who, i, f[i]);
    } else {
        volatile unsigned acc = 0;
        const unsigned char *b = v->data;
        size_t bytes = n * (v->type == SW_VOX_U16 ? 2 : 1);
        for (size_t i = 0; i < bytes; i += 4096)
            acc += b[i];
        acc += b[bytes - 1];
        (void)acc;
    }
}

#endif
