/* NIfTI-1 through nifticlib: sw_load_nifti on in.nii, or on in.nii.gz when
 * the input is a gzip stream (it starts with 1f 8b). */
#include "fuzz_volume.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    int gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
    const char *p = fuzz_file(gz ? "in.nii.gz" : "in.nii", data, size);
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    if (sw_load_nifti(p, &v, &err) == 0) {
        fuzz_check_volume(&v, "nifti");
        sw_volume_free(&v);
    } else {
        FUZZ_REQUIRE(err.msg[0], "nifti: failed without a message");
    }
    return 0;
}
