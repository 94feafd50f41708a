/* Benchmark matrix files (libinih): sw_matrix_parse_string, what `matrix`
 * runs after reading the file. Machine names resolve in ./machines, so the
 * target runs from the repository root (as make does). */
#include "fuzz_common.h"
#include "sw_matrix.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 64 * 1024)
        return 0;
    char *text = fuzz_text(data, size);
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    if (sw_matrix_parse_string(&m, "fuzz.ini", text, &err) == 0) {
        FUZZ_REQUIRE(m.ncells >= 1 && m.cells, "matrix: %d cells", m.ncells);
        FUZZ_REQUIRE(m.frames >= 1 && m.reps >= 1 && m.warmup >= 0 && m.rounds >= 1, "matrix: frames %d reps %d",
                     m.frames, m.reps);
        FUZZ_REQUIRE(m.image_w >= 1 && m.image_h >= 1 && isfinite(m.step), "matrix: image %dx%d", m.image_w,
                     m.image_h);
        for (int i = 0; i < m.ncells; i++) {
            const sw_matrix_cell *c = &m.cells[i];
            FUZZ_REQUIRE(c->threads >= 1 && c->chunk >= 0 && c->steal_chunk >= 0 && c->id[0] && c->dataset[0],
                         "matrix: cell %d (%s)", i, c->id);
            for (int j = 0; j < i && m.ncells < 512; j++)
                FUZZ_REQUIRE(strcmp(m.cells[j].id, c->id), "matrix: cells %d and %d share id %s", j, i, c->id);
            sw_opts o;
            FUZZ_REQUIRE(sw_matrix_cell_opts(&m, c, &o, &err) == 0, "matrix: cell %s has no options: %s", c->id,
                         err.msg);
        }
        sw_matrix_free(&m);
    } else {
        FUZZ_REQUIRE(err.msg[0] && !m.cells, "matrix: failed without a message, or kept cells");
    }
    free(text);
    return 0;
}
