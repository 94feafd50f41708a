/* .den (VolPack's volume files): sw_load_den on in.den, or on in.den.gz
 * when the input is a gzip stream (it starts with 1f 8b). */
#include "fuzz_volume.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    int gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
    const char *p = fuzz_file(gz ? "in.den.gz" : "in.den", data, size);
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    if (sw_load_den(p, &v, &err) == 0) {
        fuzz_check_volume(&v, "den");
        sw_volume_free(&v);
    } else {
        FUZZ_REQUIRE(err.msg[0], "den: failed without a message");
    }
    return 0;
}
