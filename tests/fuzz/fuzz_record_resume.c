/* Result records as `matrix --resume` reads them: sw_matrix_read_done with
 * repair on a file holding the input. After it the file holds only whole
 * lines, and every (cell, round) it counts is one it maps. */
#include "fuzz_common.h"
#include "sw_matrix.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 256 * 1024)
        return 0;
    const char *p = fuzz_file("results.jsonl", data, size);
    json_t *ids = NULL;
    sw_error err = { { 0 }, 0 };
    int n = sw_matrix_read_done(p, 1, &ids, &err);
    if (n >= 0) {
        int pairs = 0;
        const char *cell;
        json_t *rounds;
        json_object_foreach(ids, cell, rounds) {
            FUZZ_REQUIRE(json_is_object(rounds) && json_object_size(rounds) >= 1, "resume: cell '%s' without rounds",
                         cell);
            const char *k;
            json_t *v;
            json_object_foreach(rounds, k, v) {
                char *end;
                long r = strtol(k, &end, 10);
                FUZZ_REQUIRE(!*end && r >= 1, "resume: round '%s' of '%s'", k, cell);
                pairs++;
            }
        }
        FUZZ_REQUIRE(pairs == n, "resume: %d pairs mapped, %d counted", pairs, n);
        struct stat sb;
        FUZZ_REQUIRE(stat(p, &sb) == 0 && (size_t)sb.st_size <= size, "resume: repair grew the file");
        if (sb.st_size > 0) {
            FILE *f = fopen(p, "rb");
            FUZZ_REQUIRE(f && fseek(f, -1, SEEK_END) == 0 && fgetc(f) == '\n', "resume: a torn line kept");
            fclose(f);
        }
    } else {
        FUZZ_REQUIRE(err.msg[0], "resume: failed without a message");
    }
    json_decref(ids);
    return 0;
}
