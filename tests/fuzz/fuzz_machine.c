/* Machine descriptions: sim_machine_parse, what `sim --machine` reads. A
 * description that parses must make a simulator context. */
#include "fuzz_common.h"
#include "sim_cache.h"
#include "sim_machine.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 64 * 1024)
        return 0;
    char *text = fuzz_text(data, size);
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    if (sim_machine_parse(text, "fuzz.machine", &m, &err) == 0) {
        FUZZ_REQUIRE(m.nlevels >= 1 && m.nlevels <= SIM_MAX_LEVELS, "machine: %d levels", m.nlevels);
        FUZZ_REQUIRE(isfinite(m.clock_mhz) && m.clock_mhz > 0, "machine: clock %g", m.clock_mhz);
        FUZZ_REQUIRE(m.procs_per_node >= 1 && m.max_procs >= 1 && m.max_procs <= SIM_MAX_PROCS,
                     "machine: %d procs/node, max %d", m.procs_per_node, m.max_procs);
        FUZZ_REQUIRE(m.page_size >= 1 && (m.page_size & (m.page_size - 1)) == 0, "machine: page %u", m.page_size);
        for (int l = 0; l < m.nlevels; l++) {
            const sim_level *v = &m.level[l];
            FUZZ_REQUIRE(v->line >= 4 && (v->line & (v->line - 1)) == 0 && v->assoc >= 1 && v->size >= v->line,
                         "machine: level %d line %u assoc %u size %llu", l, v->line, v->assoc,
                         (unsigned long long)v->size);
        }
        /* small caches only: a fuzzed 1 TB level must not be allocated here */
        int small = 1;
        for (int l = 0; l < m.nlevels; l++)
            small &= m.level[l].size <= (64u << 20);
        if (small) {
            sim_ctx *s = sim_create(&m, SW_MIN(m.max_procs, 4), NULL, 0, &err);
            FUZZ_REQUIRE(s, "machine: parsed, but the simulator refuses it: %s", err.msg);
            sim_access(s, 0, 4096, 8, 0);
            sim_access(s, 0, 4096, 8, 1);
            sim_destroy(s);
        }
    } else {
        FUZZ_REQUIRE(err.msg[0], "machine: failed without a message");
    }
    free(text);
    return 0;
}
