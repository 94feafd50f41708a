#include "sw_result.h"

#include <stdlib.h>

void sw_run_result_free(sw_run_result *res)
{
    free(res->frame_ms);
    free(res->thread);
    sw_free(res->counters);
    sw_breakdown_free(&res->breakdown);
    res->counters = NULL;
    res->frame_ms = NULL;
    res->thread = NULL;
}
