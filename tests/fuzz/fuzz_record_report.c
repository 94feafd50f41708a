/* Result records as `report` reads them: the input is a JSON Lines file,
 * given to sw_report_build (no plots) with its output in the private
 * folder. */
#include "fuzz_common.h"
#include "sw_report.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 256 * 1024)
        return 0;
    const char *in = fuzz_file("results.jsonl", data, size);
    char out[600];
    snprintf(out, sizeof out, "%s/report", fuzz_dir());
    sw_report_opts ro = { .out_dir = out, .no_plots = 1 };
    sw_report_summary sum;
    sw_error err = { { 0 }, 0 };
    const char *inputs[] = { in };
    if (sw_report_build(inputs, 1, &ro, &sum, &err) == 0) {
        FUZZ_REQUIRE(sum.ok + sum.failed <= sum.records && sum.records >= 1, "report: %d ok %d failed of %d",
                     sum.ok, sum.failed, sum.records);
        FUZZ_REQUIRE(sum.terminal != NULL, "report: no text");
    } else {
        FUZZ_REQUIRE(err.msg[0], "report: failed without a message");
    }
    sw_report_summary_free(&sum);
    return 0;
}
