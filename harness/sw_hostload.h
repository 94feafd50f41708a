/*
 * sw_hostload — what else the host is doing while a run is timed (the
 * busy-host guard), and how fast the host runs a fixed loop (the host-speed
 * probe).
 *
 * The guard samples the host before and after a run's timed frames:
 *   /proc/loadavg      1-minute load (context only: it lags by a minute)
 *   /proc/stat         procs_running (runnable tasks now, this process's
 *                      running threads subtracted: /proc/self/task/N/stat),
 *                      and the "cpu" line's jiffies: busy, idle, steal
 *   /proc/pressure/cpu "some" total (microseconds some task waited for a
 *                      CPU) and avg10, where the kernel has PSI
 *   getrusage          this process's own CPU time
 * and judges the interval between the two samples. The run is CONTENDED
 * when any of these holds (sw_hostload_judge; the README states the same):
 *   (a) psi      some task waited for a CPU during more than
 *                SW_HOSTLOAD_PSI_PCT % of the interval (PSI present, and
 *                P <= CPUs: an oversubscribed run waits on itself);
 *   (b) others   other processes used, on average over the interval, more
 *                than the CPUs the run leaves idle (CPUs - P) plus
 *                SW_HOSTLOAD_TOL_CPUS;
 *   (c) steal    the hypervisor took more than SW_HOSTLOAD_STEAL_PCT % of
 *                the interval's CPU time;
 *   (d) runnable other runnable tasks outnumbered the CPUs the run leaves
 *                idle at both samples (P exceeded the idle CPUs before and
 *                after; P <= CPUs, as for (a)).
 * (b) and (c) come from jiffies (1/100 s): they are judged only when the
 * interval holds at least SW_HOSTLOAD_MIN_TICKS of CPU time, and are
 * "unavailable" below that; (a) and (d) judge short runs.
 *
 * The host-speed probe times a fixed reference loop (a 64-bit xorshift
 * dependency chain of SW_HOSTSPEED_ITERS iterations, the same instructions
 * every time, a few ms) SW_HOSTSPEED_REPS times and keeps the fastest, in
 * G iterations per second: a hypervisor's speed regime shows in it even when
 * no other task runs.
 */
#ifndef SW_HOSTLOAD_H
#define SW_HOSTLOAD_H

#include <stdint.h>

#include <jansson.h>

#define SW_HOSTLOAD_PSI_PCT   10.0
#define SW_HOSTLOAD_TOL_CPUS  0.25
#define SW_HOSTLOAD_STEAL_PCT 5.0
#define SW_HOSTLOAD_MIN_TICKS 50
#define SW_HOSTLOAD_RULE                                                                   \
    "contended when (a) some task waited for a CPU > 10% of the timed interval (PSI), "   \
    "(b) other processes used more than the idle CPUs (CPUs - P) + 0.25, "               \
    "(c) steal > 5%, or (d) other runnable tasks outnumbered the idle CPUs at both samples"

#define SW_HOSTSPEED_ITERS (1u << 21)
#define SW_HOSTSPEED_REPS  3

typedef struct sw_hostload_sample {
    double t_s;                 /* monotonic clock */
    double load1;               /* NAN when /proc/loadavg is unreadable */
    int procs_running;          /* -1 when /proc/stat is unreadable */
    int own_running;            /* threads of this process in state R */
    int have_stat;
    uint64_t busy, idle, steal, total;   /* "cpu" line, jiffies */
    int have_psi;
    double psi_avg10;           /* % */
    double psi_total_us;
    double self_cpu_s;          /* user + system of this process */
} sw_hostload_sample;

typedef struct sw_hostload {
    int cpus, threads;
    sw_hostload_sample before, after;
    double interval_s;
    double others_cpus;         /* NAN: unavailable (others_why) */
    double steal_pct;           /* NAN: unavailable (steal_why) */
    double psi_pct;             /* NAN: unavailable (psi_why) */
    char others_why[64], steal_why[64], psi_why[64];
    int others_before, others_after;     /* runnable tasks not ours; -1 unknown */
    int idle_before, idle_after;         /* CPUs - others (>= 0); -1 unknown */
    int p_exceeds_idle;                  /* P > idle CPUs at both samples */
    int contended;
    char why[320];              /* the clauses that held, "" when none */
} sw_hostload;

/* Online CPUs (sysconf). */
int  sw_hostload_cpus(void);

/* Reads the files above now; fields that cannot be read are marked. */
void sw_hostload_sample_now(sw_hostload_sample *s);

/* Judges the interval before..after for a run of `threads` threads on
 * `cpus` CPUs (the rule above). Pure: the tests feed it made-up samples. */
void sw_hostload_judge(sw_hostload *h, int threads, int cpus, const sw_hostload_sample *before,
                       const sw_hostload_sample *after);

/* {"provenance": "measured", "cpus", "threads", "interval_s", "before": {...},
 * "after": {...}, "others_cpus", "steal_pct", "psi_cpu_some_pct" (numbers
 * or "unavailable:<reason>"), "p_exceeds_idle_cpus", "contended", "why",
 * "rule"}. */
json_t *sw_hostload_json(const sw_hostload *h);

/* Waits until a window of window_s seconds is quiet for a run of `threads`
 * threads ((a)-(c) above, judged on the window with this process idle), at
 * most max_s seconds. Returns 1 when quiet, 0 when the time ran out; *waited_s
 * (may be NULL) gets the seconds spent; `last` (may be NULL) the last window. */
int  sw_hostload_wait_quiet(int threads, double max_s, double window_s, double *waited_s, sw_hostload *last);

/* The fixed reference loop: G iterations per second, best of
 * SW_HOSTSPEED_REPS runs. */
double sw_hostspeed_probe(void);

/* One probe as a record object: {"v": G iterations/s, "prov": "measured",
 * "unit", "loop"} ("v": null, "prov": "unavailable:no-clock" without one). */
json_t *sw_hostspeed_json(double giter_s);

#endif
