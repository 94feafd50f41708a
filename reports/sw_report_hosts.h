/*
 * sw_report_hosts — the machines a report's native records were measured
 * on, side by side: the "Machines" table (CPU, logical CPUs and cores, the
 * data caches, load-to-use latency per level and copy bandwidth from each
 * host's `shearbench probe` as the record carries it in host.probe, the
 * build, the kernel). A host whose records carry no probe says so in its
 * row. When records come from more than one host, sw_report.c also tells
 * every per-dataset table apart by host ("DATASET on HOST") and adds a
 * new/old table with the hosts as columns.
 */
#ifndef SW_REPORT_HOSTS_H
#define SW_REPORT_HOSTS_H

#include <jansson.h>

#include "sw_report_extra.h"

/* The name a host object goes by in the tables: its hostname, else
 * "unknown host". */
const char *sw_rhosts_name(const json_t *host);

/* Fills t (initialized here; free with sw_rx_table_free) with one row per
 * host of `hosts` (an object: name -> the first host object seen under it)
 * and writes the table's note. -1 when out of memory. */
int sw_rhosts_table(const json_t *hosts, sw_rx_table *t, char *note, size_t nn);

#endif
