/* The store of tuned chunk sizes (tuned-HOST.ini): the input as the store
 * file under a private XDG_CONFIG_HOME, then sw_tune_lookup, what
 * `--chunk auto` does. */
#include "fuzz_common.h"
#include "sw_tune.h"

static char store[4096];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    setenv("XDG_CONFIG_HOME", fuzz_dir(), 1);
    sw_error err = { { 0 }, 0 };
    if (sw_tune_store_path(store, sizeof store, &err) != 0) {
        fprintf(stderr, "fuzz_tuned: %s\n", err.msg);
        abort();
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 64 * 1024)
        return 0;
    FILE *f = fopen(store, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0)
        abort();
    static const char *const variants[] = { "old", "new", "new-noprofile", "serial" };
    static const int dims[][3] = { { 128, 128, 84 }, { 512, 512, 336 } };
    for (int v = 0; v < 4; v++)
        for (int d = 0; d < 2; d++)
            for (int P = 1; P <= 4; P *= 2) {
                int chunk = -7;
                sw_chunk_source src = SW_CHUNK_GIVEN;
                sw_error err = { { 0 }, 0 };
                if (sw_tune_lookup(variants[v], "fuzz", dims[d], P, &chunk, &src, &err) == 0)
                    FUZZ_REQUIRE((src == SW_CHUNK_TUNED && chunk >= 1) || (src == SW_CHUNK_MODEL && chunk == 0),
                                 "tuned: %s P=%d gave chunk %d from source %d", variants[v], P, chunk, (int)src);
                else
                    FUZZ_REQUIRE(err.msg[0], "tuned: failed without a message");
            }
    return 0;
}
