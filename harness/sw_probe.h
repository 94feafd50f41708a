/*
 * sw_probe — the memory-hierarchy probe: what this host's caches, memory
 * and counters really do, measured, next to what hwloc says they are.
 *
 * Three measurements:
 *   - load-to-use latency: a dependent pointer chase (lmbench lat_mem_rd
 *     style) through a random cyclic permutation, one pointer per cache
 *     line, over working sets from 4 KiB to 1 GiB in steps of 2x; the median
 *     of several repetitions per working set;
 *   - sustained bandwidth: STREAM-like copy (c = a) and triad
 *     (a = b + s*c) on arrays much larger than the last-level cache, with 1
 *     thread and with all threads, best of N, in GB/s (10^9 bytes/s; STREAM's
 *     byte count: 16 B per element for copy, 24 B for triad, write-allocate
 *     traffic not counted);
 *   - which perf_event counters open (a hardware and a software event),
 *     with errno turned into a reason.
 *
 * The curve is then read against hwloc's cache levels: each working set is
 * labelled with the smallest level it fits in, each level gets a latency
 * estimate (median over the working sets comfortably inside it), and flat
 * stretches of the curve (plateaus) are found without hwloc, so a level
 * hwloc reports but the curve does not show (common in VMs) is visible.
 *
 * The result, an sw_host_probe, is the "host description": saved as JSON in
 * sw_config_dir()/host-<hostname>.json, recorded in results, read by
 * reports (the memory-bandwidth lower bound of a frame divides the bytes it
 * must stream by the measured bandwidth).
 *
 * Library code: nothing here prints; progress goes through a callback.
 */
#ifndef SW_PROBE_H
#define SW_PROBE_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "sw_host.h"
#include "sw_util.h"

/* ---- the pointer chase ------------------------------------------------------ */

/* One mapping big enough for the largest working set; each build links the
 * first `bytes` of it into one cycle. Invariant after a successful build:
 * following the pointer at line k from line 0 visits all n lines once and
 * returns to line 0 (Sattolo's algorithm gives a single n-cycle). */
typedef struct sw_probe_chase {
    void  *mem;        /* mmap'd, page aligned */
    size_t map_bytes;  /* size of the mapping */
    size_t bytes;      /* working set of the last build */
    size_t stride;     /* bytes between pointers: one cache line */
    size_t n;          /* pointers in the cycle (bytes / stride) */
    int    huge;       /* 1 when madvise(MADV_HUGEPAGE) was accepted */
    size_t huge_bytes; /* bytes of the mapping the kernel backed with huge
                          pages after init (/proc/self/smaps), 0 if unknown */
} sw_probe_chase;

/* Maps max_bytes (rounded up to 2 MiB) and touches it, so that no page fault
 * lands inside a timed loop. stride must be a power of two >= sizeof(void *). */
int  sw_probe_chase_init(sw_probe_chase *c, size_t max_bytes, size_t stride, sw_error *err);
/* Links the first `bytes` (>= 2 strides, <= map_bytes) into one random cycle
 * drawn from seed. */
int  sw_probe_chase_build(sw_probe_chase *c, size_t bytes, uint64_t seed, sw_error *err);
/* Follows `loads` dependent pointers from `from` (NULL: line 0); returns
 * where it ended. The caller consumes the result (so the loop cannot be
 * deleted) and passes it on as the next `from`, so that repetitions walk
 * on along the cycle instead of re-reading lines they just brought in. */
void *sw_probe_chase_run(const sw_probe_chase *c, void *from, size_t loads);
/* Length of the cycle through line 0 (n for a correct build; the walk stops
 * after n + 1 steps, so a broken cycle cannot loop forever). */
size_t sw_probe_chase_cycle_length(const sw_probe_chase *c);
/* Median (and min/max) ns per load over reps repetitions of `loads`, after
 * one untimed warm-up pass. */
void sw_probe_chase_time(const sw_probe_chase *c, size_t loads, int reps,
                         double *median_ns, double *min_ns, double *max_ns);
void sw_probe_chase_free(sw_probe_chase *c);

/* ---- bandwidth ---------------------------------------------------------------- */

/* Runs copy and triad with `threads` pthreads (pinned to distinct CPUs of
 * the process's affinity mask when there are enough) on three arrays of
 * array_bytes each, first-touched by the thread that uses each part; best
 * of reps passes. GB/s = 10^9 bytes per second. */
int sw_probe_bandwidth(int threads, size_t array_bytes, int reps,
                       double *copy_gbps, double *triad_gbps, sw_error *err);

/* ---- the whole probe ------------------------------------------------------------ */

#define SW_PROBE_MAX_POINTS 32
#define SW_PROBE_MAX_LEVELS (SW_HOST_MAX_CACHES + 1)
#define SW_PROBE_MAX_BW 4
#define SW_PROBE_MAX_COUNTERS 4
#define SW_PROBE_VERSION 1

typedef struct sw_probe_point {
    uint64_t bytes;   /* working set */
    double   ns;      /* median ns per dependent load */
    double   ns_min, ns_max;
    char     fits[16];/* smallest hwloc data/unified level it fits in ("L1d", "L2", ...), or "DRAM" */
} sw_probe_point;

/* A latency estimate for one hwloc cache level, or for DRAM. */
typedef struct sw_probe_level {
    char     name[16];         /* "L1d", "L2", "L3", "DRAM" */
    uint64_t size;             /* bytes of one instance (0 for DRAM) */
    double   ns;               /* valid when unavailable[0] == '\0' */
    int      npoints;          /* working sets the estimate is the median of */
    uint64_t from_bytes, to_bytes;
    char     unavailable[128]; /* reason there is no estimate, else "" */
    /* Whether the curve shows this level: a plateau of the curve ends
     * between 1/4 of the size and the size, and the median latency of
     * working sets 2-4x the size over that plateau's (knee_ratio) is >= 1.3.
     * shown = -1 when the sweep did not reach 2x the size (and for DRAM). */
    double   knee_ratio;
    int      shown;
    char     note[192];        /* e.g. "latency rises 3.1x inside this range" */
} sw_probe_level;

/* A flat stretch of the curve, found from the curve alone. */
typedef struct sw_probe_plateau {
    uint64_t from_bytes, to_bytes;
    double   ns;               /* median over the stretch */
    char     matches[16];      /* hwloc level whose size closes it, "DRAM", or "" */
} sw_probe_plateau;

typedef struct sw_probe_bw {
    char     kernel[8];        /* "copy" or "triad" */
    int      threads;
    double   gbps;
} sw_probe_bw;

typedef struct sw_probe_counter {
    char     event[32];        /* "cycles", "task-clock", ... */
    char     type[16];         /* "hardware" or "software" */
    int      opened;           /* 1 when perf_event_open succeeded */
    int      err_no;           /* errno when it did not */
    uint64_t value;            /* count over a short loop, when opened */
    char     status[320];      /* "counts" or "unavailable:<reason>" */
} sw_probe_counter;

typedef struct sw_host_probe {
    int      version;          /* SW_PROBE_VERSION */
    sw_host  host;
    int64_t  created_unix;
    double   seconds;          /* how long the probe took */

    /* how the latency was measured */
    uint64_t max_size;
    int      reps;
    uint64_t loads;            /* dependent loads per repetition */
    int      huge_pages;       /* MADV_HUGEPAGE accepted for the chase */
    uint64_t huge_page_bytes;  /* of the chase buffer backed by huge pages */
    size_t   stride;

    int              npoints;
    sw_probe_point   points[SW_PROBE_MAX_POINTS];
    int              nlevels;
    sw_probe_level   levels[SW_PROBE_MAX_LEVELS];
    int              nplateaus;
    sw_probe_plateau plateaus[SW_PROBE_MAX_POINTS];
    /* Monotone: no working set is more than 15% faster than the slowest
     * smaller one. worst_drop is the largest such ratio seen (1 = none). */
    int      monotone;
    double   worst_drop;
    uint64_t worst_drop_bytes;
    /* Working sets whose median is > 1.2x their fastest repetition: other
     * processes shared the cores. With the 1-minute load average at the
     * start (-1 unknown), this says whether to trust the curve. */
    int      disturbed_points;
    double   load_average;

    uint64_t    bw_array_bytes; /* bytes per array */
    int         bw_reps;
    char        bw_note[192];
    int         nbw;
    sw_probe_bw bw[SW_PROBE_MAX_BW];

    int              ncounters;
    sw_probe_counter counters[SW_PROBE_MAX_COUNTERS];
} sw_host_probe;

typedef struct sw_probe_options {
    uint64_t min_size;        /* first working set, default 4 KiB */
    uint64_t max_size;        /* last working set, default 1 GiB */
    int      reps;            /* repetitions per working set (median), default 5 */
    uint64_t loads;           /* dependent loads per repetition, default 2 Mi */
    uint64_t bw_array_bytes;  /* 0: 4x the last-level cache, within [64 MiB, 512 MiB] */
    int      bw_reps;         /* best of, default 5 */
    int      threads;         /* "all threads": 0 = logical CPUs */
    int      skip_bandwidth;  /* tests: latency only */
    uint64_t seed;
    /* Called before each step with a short description; may be NULL. */
    void   (*progress)(void *ctx, const char *what);
    void    *progress_ctx;
} sw_probe_options;

/* The defaults above; quick = 1 for a probe of a few seconds (64 MiB max,
 * fewer loads and repetitions, 32 MiB bandwidth arrays). */
void sw_probe_options_default(sw_probe_options *o, int quick);

/* Collects the host, runs the measurements, analyses the curve. */
int sw_probe_run(const sw_probe_options *o, sw_host_probe *out, sw_error *err);

/* From p->host and p->points: fills points[].fits, levels, plateaus and the
 * monotonicity fields. sw_probe_run calls it; exposed for tests. */
void sw_probe_analyse(sw_host_probe *p);

/* Opens the probe's counters (cycles, instructions, task-clock,
 * page-faults) and records what happened. */
void sw_probe_counters(sw_host_probe *p);

/* Bandwidth of `kernel` ("copy"/"triad") at `threads` (0: the largest
 * thread count measured). 0 and *gbps on success, -1 when not measured. */
int sw_probe_bandwidth_gbps(const sw_host_probe *p, const char *kernel, int threads, double *gbps);

/* "512 B", "48 KiB", "1 GiB" (one decimal when not whole). */
void sw_probe_format_bytes(uint64_t bytes, char *out, size_t n);

json_t *sw_probe_to_json(const sw_host_probe *p);
int     sw_probe_from_json(json_t *j, sw_host_probe *p, sw_error *err);

/* sw_config_dir()/host-<hostname>.json; hostname NULL = this host's. Only
 * [A-Za-z0-9._-] of the hostname are kept (others become '_'). */
int sw_probe_saved_path(const char *hostname, char *out, size_t n, sw_error *err);
/* Writes p atomically to its saved path (p->host.hostname); the path
 * written goes to path_out when non-NULL. */
int sw_probe_save(const sw_host_probe *p, char *path_out, size_t n, sw_error *err);
/* Reads this host's saved description. */
int sw_probe_load_saved(sw_host_probe *out, sw_error *err);
/* What a result record carries of this host's saved description, as
 * host.probe: {"created": unix time, "latency_ns": {"L1d": ns, ..., "DRAM":
 * ns}, "copy_gbps": {"1": GB/s, "2": ...}}, or the string
 * "unavailable:no-probe (run shearbench probe)". Sets it on `host`. */
void sw_probe_attach_summary(json_t *host);
/* Reads a description from a file. */
int sw_probe_load_file(const char *path, sw_host_probe *out, sw_error *err);

#endif
