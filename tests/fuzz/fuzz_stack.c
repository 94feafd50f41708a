/* 2D slice stacks through OpenImageIO (sw_load_stack with a printf
 * pattern): the input is one slice file, written twice (s000, s001) as
 * PGM, PNG or TIFF by its first byte; the loader reads both. */
#include "fuzz_volume.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > FUZZ_MAX_INPUT)
        return 0;
    static const char *const ext[3] = { "pgm", "png", "tif" };
    const char *e = ext[data[0] % 3];
    char name[32], spec[600];
    for (int k = 0; k < 3; k++)
        for (int i = 0; i < 2; i++) {
            snprintf(name, sizeof name, "s%03d.%s", i, ext[k]);
            char p[600];
            snprintf(p, sizeof p, "%s/%s", fuzz_dir(), name);
            unlink(p);
        }
    for (int i = 0; i < 2; i++) {
        snprintf(name, sizeof name, "s%03d.%s", i, e);
        fuzz_file(name, data + 1, size - 1);
    }
    snprintf(spec, sizeof spec, "%s/s%%03d.%s", fuzz_dir(), e);
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    if (sw_load_stack(spec, &v, &err) == 0) {
        fuzz_check_volume(&v, "stack");
        FUZZ_REQUIRE(v.dim[2] == 2, "stack: %d slices from 2 files", v.dim[2]);
        sw_volume_free(&v);
    } else {
        FUZZ_REQUIRE(err.msg[0], "stack: failed without a message");
    }
    return 0;
}
