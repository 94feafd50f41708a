/* MetaImage: the input is a .mhd header, "\n--8<--\n", then the bytes of
 * its data file, written as in.raw beside it (a header names it with
 * ElementDataFile = in.raw; the dictionary has the keys). */
#include "fuzz_volume.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    const uint8_t *raw;
    size_t nraw;
    size_t nh = fuzz_split(data, size, &raw, &nraw);
    fuzz_file("in.raw", raw, nraw);
    const char *p = fuzz_file("in.mhd", data, nh);
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    if (sw_load_mhd(p, &v, &err) == 0) {
        fuzz_check_volume(&v, "mhd");
        sw_volume_free(&v);
    } else {
        FUZZ_REQUIRE(err.msg[0], "mhd: failed without a message");
    }
    return 0;
}
