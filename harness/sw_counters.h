/*
 * sw_counters — hardware/software event counters per worker thread, with
 * provenance for every value.
 *
 * DESIGN
 *   Event sets are data (machines/events/NAME.events, likwid-group-like):
 *     SHORT    one line: what the set measures
 *     PMU      libpfm4 PMU names the set is meant for (used by `auto`)
 *     EVENTSET lines "EVENT ROLE": a libpfm4 event name (Intel's dotted
 *              EVENT.UMASK is accepted too) and the role the harness knows
 *              it by (cycles, instructions, stall_mem, stall_l3, ...)
 *     METRICS  lines "name = formula" over roles: + - * / ( ) and numbers
 *     LONG     free text to the end of the file: meaning and limits
 *   '#' starts a comment line. Errors say file:line: key 'K': reason.
 *
 *   One process-wide context (sw_counters) is set up once, single-threaded,
 *   from the --counters option; it encodes every event with libpfm4 and
 *   probes it by opening a group in the calling thread, so that what opens
 *   and why not is known before any worker starts. After setup the context
 *   is read-only and shared by all threads.
 *
 *   Each worker thread opens its own group (sw_counters_open: pid=0, cpu=-1,
 *   user space only, the `cycles` event, or the first that opens, as the
 *   pinned leader, PERF_FORMAT_GROUP with enabled/running times) and reads
 *   it with one read() system call (sw_counters_read) at phase boundaries
 *   and on both sides of every sync wait; sample_delta / sample_add split
 *   the counts into work and wait intervals.
 *
 *   A counter that cannot be opened is a result, not an error: it reads as
 *   unavailable with its reason, and its value is NAN, never 0. JSON
 *   writers must emit null and the label of sw_value_label().
 *
 *   Backends (one interface, sw_counters_backend below): perf_event (raw
 *   perf_event_open + libpfm4 encoding) and none (counters off or nothing
 *   could open; every value unavailable with the reason).
 */
#ifndef SW_COUNTERS_H
#define SW_COUNTERS_H

#include <stddef.h>
#include <stdint.h>

#include "sw_util.h"

#define SW_COUNTERS_MAX      16   /* events per set (one group) */
#define SW_COUNTERS_METRICS  16

/* ---- provenance ---------------------------------------------------------- */

typedef enum sw_prov {
    SW_PROV_MEASURED = 0,    /* counted the whole interval */
    SW_PROV_SCALED,          /* multiplexed: count x enabled/running */
    SW_PROV_DERIVED,         /* computed from other values (metrics, residuals) */
    SW_PROV_MODELLED,        /* from a model (work counts x calibrated cost) */
    SW_PROV_SIMULATED,       /* from the memory-hierarchy simulator */
    SW_PROV_UNAVAILABLE,     /* no value; see sw_unavail */
} sw_prov;

typedef enum sw_unavail {
    SW_UNAVAIL_NONE = 0,
    SW_UNAVAIL_NOT_ENCODABLE,   /* libpfm4 does not know the name on this PMU */
    SW_UNAVAIL_NOT_SUPPORTED,   /* ENOENT / EOPNOTSUPP: not on this CPU or VM */
    SW_UNAVAIL_NO_PERMISSION,   /* EACCES / EPERM: perf_event_paranoid */
    SW_UNAVAIL_NOT_SCHEDULED,   /* opened, but time_running == 0 */
    SW_UNAVAIL_NO_PMU,          /* the kernel exposes no hardware PMU at all */
    SW_UNAVAIL_OPEN_FAILED,     /* another perf_event_open error (EINVAL, EMFILE...) */
    SW_UNAVAIL_DISABLED,        /* --counters none */
    SW_UNAVAIL_NOT_IN_SET,      /* the event set has no event for this role */
    SW_UNAVAIL_UNDEFINED,       /* derived value with a zero denominator */
    SW_UNAVAIL_NO_CALIBRATION,  /* the busy-time model has no calibration (sw_calib.h) */
} sw_unavail;

/* A number with its provenance. Unavailable values have v = NAN. */
typedef struct sw_value {
    double     v;
    sw_prov    prov;
    sw_unavail why;        /* SW_UNAVAIL_NONE unless prov is UNAVAILABLE */
    double     ratio;      /* running / enabled: 1 measured, <1 scaled; derived: the
                              smallest of its inputs; NAN when unavailable */
} sw_value;

const char *sw_prov_name(sw_prov p);          /* "measured", "scaled", ... */
const char *sw_unavail_name(sw_unavail u);    /* "not-encodable", "no-pmu", ... */
/* "measured", "scaled", "unavailable:not-supported", ...; returns buf. */
const char *sw_value_label(const sw_value *v, char *buf, size_t n);
/* A value that is not there, for the given reason. */
sw_value sw_value_unavailable(sw_unavail why);

/* ---- event sets ---------------------------------------------------------- */

typedef struct sw_counter_event {
    char name[128];           /* as written in the set or the option */
    char role[32];            /* "" when the event has no role */
    /* Filled by sw_counters_setup: encoding and the probe's verdict. */
    uint32_t   type;          /* perf_event_attr.type */
    uint64_t   config, config1, config2;
    char       encoded[256];  /* libpfm4's fully qualified name */
    sw_unavail why;           /* NONE: opened in the probe */
    int        err_no;        /* errno of a failed perf_event_open, else 0 */
    char       detail[256];   /* reason in words (libpfm4 message, errno hint) */
} sw_counter_event;

typedef struct sw_counter_metric {
    char name[64];
    char formula[256];
} sw_counter_metric;

typedef struct sw_event_set {
    char name[64];            /* "intel-icl", or "custom" for an event list */
    char source[512];         /* the file it came from, or "--counters LIST" */
    char short_desc[256];
    char pmus[256];           /* space-separated libpfm4 PMU names */
    char long_desc[4096];
    int  n_events;
    sw_counter_event  events[SW_COUNTERS_MAX];
    int  n_metrics;
    sw_counter_metric metrics[SW_COUNTERS_METRICS];
} sw_event_set;

/* Parses the text of a .events file; `source` names it in messages
 * ("file:line: key 'K': reason"). */
int sw_event_set_parse(sw_event_set *set, const char *text, const char *source, sw_error *err);
int sw_event_set_load(sw_event_set *set, const char *path, sw_error *err);
/* Index of the event with this role, or -1. */
int sw_event_set_find_role(const sw_event_set *set, const char *role);

/* The roles the harness understands (a NULL-terminated list), so that a
 * typo in a set file is an error rather than a silently missing counter. */
extern const char *const sw_counter_roles[];

/* The directory of the shipped sets: $SHEARBENCH_EVENTS_DIR, else
 * <executable dir>/../machines/events, else ./machines/events. */
int sw_counters_events_dir(char *out, size_t n, sw_error *err);

/* ---- context and per-thread groups -------------------------------------- */

typedef struct sw_counters_backend sw_counters_backend;

typedef struct sw_counters {
    const sw_counters_backend *backend;
    sw_event_set set;
    char spec[256];            /* the --counters value */
    char choice[1024];         /* how the set and backend were chosen, in words */
    int  paranoid;             /* /proc/sys/kernel/perf_event_paranoid, -99 if unknown */
    int  have_core_pmu;        /* a hardware PMU is registered with the kernel */
} sw_counters;

/* Sets up from a --counters value:
 *   auto     the set whose PMU line names a PMU libpfm4 detects here, else
 *            `generic`; when none of its events opens, backend none (the
 *            reasons are kept per event and said in `choice`)
 *   none     counters off
 *   SET      machines/events/SET.events (or a path to a .events file)
 *   EVENT,.. an ad-hoc set; EVENT=role gives a role (known perf names such
 *            as cycles or task-clock get theirs automatically)
 * events_dir may be NULL (sw_counters_events_dir). Fails only on bad usage
 * (unknown set, bad file, too many events): counters that do not open are
 * reported per event. Call before starting threads. */
int sw_counters_setup(sw_counters *ctx, const char *spec, const char *events_dir, sw_error *err);

/* One thread's open group. */
typedef struct sw_counter_group {
    const sw_counters *ctx;
    int        n;                     /* events in the set */
    int        leader;                /* fd of the group leader, -1 when none */
    int        fd[SW_COUNTERS_MAX];   /* -1 when not open */
    int        slot[SW_COUNTERS_MAX]; /* position in the group read, -1 */
    int        n_open;
    sw_unavail why[SW_COUNTERS_MAX];
    int        err_no[SW_COUNTERS_MAX];
} sw_counter_group;

/* One reading of a group (or a difference or sum of readings). Self-
 * contained: values can be computed from it alone. */
typedef struct sw_counter_sample {
    int      n;
    uint64_t time_enabled, time_running;   /* ns; per-thread groups accrue
                                              both only while the thread is
                                              on a CPU */
    uint64_t count[SW_COUNTERS_MAX];
    uint8_t  why[SW_COUNTERS_MAX];         /* sw_unavail, NONE when counted */
} sw_counter_sample;

/* Opens the group in the calling thread (counting that thread only). Events
 * that do not open are recorded in g->why; that is not an error. The group
 * starts disabled: call sw_counters_enable. */
int  sw_counters_open(const sw_counters *ctx, sw_counter_group *g, sw_error *err);
int  sw_counters_enable(sw_counter_group *g, sw_error *err);   /* resets and starts */
int  sw_counters_disable(sw_counter_group *g, sw_error *err);
/* All counts at once, one read() on the leader. */
int  sw_counters_read(sw_counter_group *g, sw_counter_sample *out, sw_error *err);
void sw_counters_close(sw_counter_group *g);

/* out = later - earlier (counts and times); an event unavailable in either
 * is unavailable in out. */
void sw_counter_sample_delta(const sw_counter_sample *later, const sw_counter_sample *earlier,
                             sw_counter_sample *out);
/* acc += d; a zeroed acc (n = 0) takes d's shape. */
void sw_counter_sample_add(sw_counter_sample *acc, const sw_counter_sample *d);

/* Value of event i in a sample: measured when running == enabled, scaled
 * (count x enabled / running, ratio kept) when multiplexed, unavailable
 * (NAN) when not open or never scheduled. Returns 0 when a number came out,
 * -1 when unavailable. */
int sw_counter_value(const sw_counter_sample *s, int i, sw_value *out);
/* The same by role; unavailable:not-in-set when the set lacks the role. */
int sw_counters_role_value(const sw_counters *ctx, const sw_counter_sample *s, const char *role,
                           sw_value *out);
/* Metric m of the set, derived; unavailable when an operand is. */
int sw_counters_metric(const sw_counters *ctx, const sw_counter_sample *s, int m, sw_value *out);

/* One line per event: role, name, what opened, and why not (with the
 * perf_event_paranoid hint where permissions are the reason), after a
 * header line with the set and `choice`. g may be NULL for the setup
 * probe's verdict. Returns the length written (truncated to n-1). */
size_t sw_counters_describe(const sw_counters *ctx, const sw_counter_group *g, char *buf, size_t n);

/* ---- backends (for sw_counters_*.c only) --------------------------------- */

struct sw_counters_backend {
    const char *name;
    /* Encodes ctx->set's events (type/config/encoded/why/detail). */
    int  (*prepare)(sw_counters *ctx, sw_error *err);
    int  (*open)(const sw_counters *ctx, sw_counter_group *g, sw_error *err);
    int  (*enable)(sw_counter_group *g, sw_error *err);
    int  (*disable)(sw_counter_group *g, sw_error *err);
    int  (*read)(sw_counter_group *g, sw_counter_sample *out, sw_error *err);
    void (*close)(sw_counter_group *g);
};

extern const sw_counters_backend sw_counters_backend_perf;
extern const sw_counters_backend sw_counters_backend_none;

/* Space-separated names of the hardware PMUs libpfm4 detects here ("" for
 * none; perf_event's generic PMUs are not listed). Initializes libpfm4. */
int sw_counters_perf_present_pmus(char *buf, size_t n);

/* The hint for EACCES/EPERM, from the current perf_event_paranoid. */
void sw_counters_permission_hint(int paranoid, char *buf, size_t n);

#endif
