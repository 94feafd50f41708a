/* Counter event sets (the files in machines/events): sw_event_set_parse. */
#include "fuzz_common.h"
#include "sw_counters.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 64 * 1024)
        return 0;
    char *text = fuzz_text(data, size);
    sw_event_set *set = malloc(sizeof *set);
    if (!set)
        abort();
    sw_error err = { { 0 }, 0 };
    if (sw_event_set_parse(set, text, "fuzz.events", &err) == 0) {
        FUZZ_REQUIRE(set->n_events >= 0 && set->n_events <= SW_COUNTERS_MAX, "events: %d", set->n_events);
        FUZZ_REQUIRE(set->n_metrics >= 0 && set->n_metrics <= SW_COUNTERS_METRICS, "events: %d metrics",
                     set->n_metrics);
        for (int i = 0; i < set->n_events; i++)
            FUZZ_REQUIRE(set->events[i].name[0], "events: event %d has no name", i);
    } else {
        FUZZ_REQUIRE(err.msg[0], "events: failed without a message");
    }
    free(set);
    free(text);
    return 0;
}
