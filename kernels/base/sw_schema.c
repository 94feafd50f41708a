/* The record schema's names (sw_schema.h). */
#include "sw_schema.h"

const char *const sw_schema_waits[SW_SCHEMA_NWAITS] = { "barrier", "lock", "flag", "idle" };
const char *const sw_schema_misses[SW_SCHEMA_NMISSES] = { "cold", "capacity", "conflict", "true_sharing",
                                                          "false_sharing" };
const char *const sw_schema_miss_titles[SW_SCHEMA_NMISSES] = { "cold", "capacity", "conflict", "true sharing",
                                                               "false sharing" };
