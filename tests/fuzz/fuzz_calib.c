/* Stored calibrations (calib-HOST.json): the input as JSON, then
 * sw_calib_from_json, what sw_calib_load does after reading the file. */
#include <jansson.h>

#include "fuzz_common.h"
#include "sw_calib.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 64 * 1024)
        return 0;
    json_t *j = json_loadb((const char *)data, size, 0, NULL);
    if (!j)
        return 0;
    sw_calib c;
    sw_error err = { { 0 }, 0 };
    if (sw_calib_from_json(&c, j, "fuzz.json", &err) == 0) {
        FUZZ_REQUIRE(isfinite(c.ns_per_unit) && c.ns_per_unit > 0, "calib: ns/unit %g", c.ns_per_unit);
        FUZZ_REQUIRE(isfinite(c.ns_per_warp_pixel) && c.ns_per_warp_pixel >= 0, "calib: ns/warp pixel %g",
                     c.ns_per_warp_pixel);
    } else {
        FUZZ_REQUIRE(err.msg[0], "calib: failed without a message");
    }
    json_decref(j);
    return 0;
}
