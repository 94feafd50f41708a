/*
 * sw_host — what machine a result was measured on.
 *
 * Every result record carries one sw_host (as JSON, sw_host_to_json) so a
 * report can be rebuilt from the record alone: CPU, cores, NUMA nodes, the
 * cache levels hwloc reports, kernel, the build (sw_build_info.h: commit,
 * dirty state, compiler, flags, build id), hostname,
 * timer resolution and perf_event_paranoid.
 *
 * A value that could not be read is never written as 0: each such field has
 * a companion reason string (`*_unavailable`), empty when the value is valid,
 * and the JSON carries "unavailable:<reason>" in place of the number.
 *
 * The struct is plain data (fixed arrays, no pointers): copy it by value.
 */
#ifndef SW_HOST_H
#define SW_HOST_H

#include <stdint.h>

#include <jansson.h>

#include "sw_util.h"

#define SW_HOST_MAX_CACHES 8
#define SW_HOST_STR 256

typedef struct sw_host_cache {
    int      level;       /* 1, 2, 3, ... */
    char     type[16];    /* "data", "instruction" or "unified" */
    uint64_t size;        /* bytes of one instance */
    unsigned line;        /* line size in bytes (0 when hwloc does not know) */
    int      assoc;       /* ways; 0 unknown, -1 fully associative */
    int      shared_pus;  /* logical CPUs (PUs) sharing one instance */
    int      count;       /* instances in the machine */
} sw_host_cache;

typedef struct sw_host {
    char cpu_model[SW_HOST_STR];   /* /proc/cpuinfo "model name" (or the Arm ids) */
    char cpu_vendor[64];           /* "GenuineIntel", "AuthenticAMD", "ARM 0x41", ... */
    int  cpu_family;               /* x86 family / Arm implementer; -1 unknown */
    int  cpu_model_id;             /* x86 model / Arm part; -1 unknown */
    int  cpu_stepping;             /* -1 unknown */

    int  logical_cpus;             /* PUs (hwloc) */
    int  physical_cores;           /* cores (hwloc) */
    int  packages;                 /* sockets (hwloc) */
    int  numa_nodes;               /* libnuma numa_max_node()+1, else hwloc */
    char numa_source[16];          /* "libnuma" or "hwloc" */

    int           ncaches;         /* data/unified and instruction caches */
    sw_host_cache caches[SW_HOST_MAX_CACHES]; /* sorted by level, data before instruction */

    char kernel[4 * 65 + 4];       /* uname: sysname release version machine */
    /* the build (sw_build_info.h); JSON: the flat fields and a "build" object */
    char compiler[128];            /* e.g. "gcc 12.2.0" */
    char build_flags[SW_HOST_STR]; /* optimization, architecture, sanitizer, PGO flags */
    char commit[64];               /* full hash, or "unknown" */
    char build_id[16];             /* 12 hex: commit, dirty state, compiler, flags */
    int  dirty;                    /* 1 dirty tree, 0 clean, -1 unknown (dirty_unavailable) */
    char dirty_hash[16];
    char dirty_unavailable[64];
    char full_flags[1024];         /* compiler versions and every flag */
    char hostname[SW_HOST_STR];

    double timer_res_ns;           /* clock_getres(CLOCK_MONOTONIC) */
    double timer_min_delta_ns;     /* smallest non-zero step of sw_now_ns seen */
    double timer_call_ns;          /* mean cost of one sw_now_ns call */

    int  perf_event_paranoid;      /* valid when paranoid_unavailable is "" */
    char paranoid_unavailable[128];
} sw_host;

/* Fills h from /proc/cpuinfo, hwloc, libnuma, uname, the build and the
 * current directory's .git. Fields that cannot be read get "unknown" (for
 * strings) or an unavailable reason; only a failing hwloc topology load is
 * an error. Takes a few milliseconds (the timer measurement). */
int sw_host_collect(sw_host *h, sw_error *err);

/* New JSON object (caller owns the reference), or NULL when out of memory. */
json_t *sw_host_to_json(const sw_host *h);

/* Reads an object written by sw_host_to_json. Missing or mistyped fields are
 * errors naming the field. */
int sw_host_from_json(json_t *j, sw_host *h, sw_error *err);

/* The largest data/unified cache level (per instance), or NULL when hwloc
 * reported none. */
const sw_host_cache *sw_host_last_level_cache(const sw_host *h);

/* Name of a cache as people write it: "L1d", "L1i", "L2", "L3". */
void sw_host_cache_name(const sw_host_cache *c, char *out, size_t n);

#endif
