#include "sw_probe.h"

#include <errno.h>
#include <linux/perf_event.h>
#include <pthread.h>
#include <sched.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#define KiB ((uint64_t)1024)
#define MiB (KiB * 1024)
#define GiB (MiB * 1024)
#define HUGE_ALIGN (2 * MiB)

/* A load that is this much faster than a smaller working set breaks
 * monotonicity; a level is "shown" when the knee around it is this steep. */
#define MONOTONE_TOLERANCE 1.15
#define KNEE_SHOWN 1.3
/* a level's own working sets spreading wider than this get a note */
#define KNEE_INSIDE 2.0
/* Plateau: consecutive points within this ratio, and the whole stretch
 * within PLATEAU_SPAN of its fastest point. */
#define PLATEAU_STEP 1.15
#define PLATEAU_SPAN 1.4
/* median this much above the fastest repetition: someone else ran */
#define DISTURBED 1.2

void sw_probe_format_bytes(uint64_t b, char *out, size_t n)
{
    static const char *unit[] = { "B", "KiB", "MiB", "GiB", "TiB" };
    double v = (double)b;
    size_t u = 0;
    while (v >= 1024.0 && u + 1 < SW_ARRAY_LEN(unit)) {
        v /= 1024.0;
        u++;
    }
    if (v == (double)(uint64_t)v)
        snprintf(out, n, "%llu %s", (unsigned long long)v, unit[u]);
    else
        snprintf(out, n, "%.1f %s", v, unit[u]);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* splitmix64: the permutation only needs to be unpredictable to the
 * prefetchers and reproducible from a seed. */
static uint64_t next_random(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* Uniform in [0, bound) by multiply-shift (Lemire); the bias is < 2^-32. */
static size_t random_below(uint64_t *s, size_t bound)
{
    return (size_t)(((unsigned __int128)next_random(s) * bound) >> 64);
}

/* ---- CPU pinning ----------------------------------------------------------- */

/* The CPUs this process may run on, in order; at most max. */
static int allowed_cpus(int *cpus, int max)
{
    cpu_set_t set;
    int n = 0;
    if (sched_getaffinity(0, sizeof set, &set) != 0)
        return 0;
    for (int c = 0; c < CPU_SETSIZE && n < max; c++)
        if (CPU_ISSET(c, &set))
            cpus[n++] = c;
    return n;
}

static void pin_self(int cpu)
{
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

/* ---- pointer chase ------------------------------------------------------------ */

/* AnonHugePages of the mapping that holds addr: whether the kernel really
 * gave huge pages (madvise is only a request). */
static size_t huge_bytes_of(const void *addr)
{
    FILE *f = fopen("/proc/self/smaps", "r");
    if (!f)
        return 0;
    char line[512];
    int inside = 0;
    size_t kb = 0;
    uintptr_t a = (uintptr_t)addr;
    while (fgets(line, sizeof line, f)) {
        unsigned long lo, hi;
        if (sscanf(line, "%lx-%lx ", &lo, &hi) == 2 && strchr(line, '-') < strchr(line, ' ')) {
            inside = a >= lo && a < hi;
            continue;
        }
        if (inside && sscanf(line, "AnonHugePages: %zu kB", &kb) == 1)
            break;
    }
    fclose(f);
    return kb * 1024;
}

int sw_probe_chase_init(sw_probe_chase *c, size_t max_bytes, size_t stride, sw_error *err)
{
    memset(c, 0, sizeof *c);
    if (stride < sizeof(void *) || (stride & (stride - 1)))
        return sw_error_set(err, "chase stride %zu is not a power of two >= %zu", stride, sizeof(void *));
    if (max_bytes < 2 * stride)
        return sw_error_set(err, "chase working set %zu bytes is smaller than two lines", max_bytes);
    size_t map = (max_bytes + HUGE_ALIGN - 1) & ~(size_t)(HUGE_ALIGN - 1);
    /* Over-map by 2 MiB and trim, so the region starts on a huge-page
     * boundary: only then can every 2 MiB of it be a transparent huge page. */
    size_t raw_bytes = map + HUGE_ALIGN;
    char *raw = mmap(NULL, raw_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED)
        return sw_error_set(err, "cannot map %zu bytes for the pointer chase: %s", raw_bytes, strerror(errno));
    uintptr_t aligned = ((uintptr_t)raw + HUGE_ALIGN - 1) & ~(uintptr_t)(HUGE_ALIGN - 1);
    size_t head = aligned - (uintptr_t)raw, tail = raw_bytes - head - map;
    if (head)
        munmap(raw, head);
    if (tail)
        munmap((char *)aligned + map, tail);
    c->mem = (void *)aligned;
    c->map_bytes = map;
    c->stride = stride;
#ifdef MADV_HUGEPAGE
    /* Huge pages keep TLB misses (and, in a VM, two-level page walks) out of
     * the latency, so the curve shows the caches rather than the TLBs. */
    c->huge = madvise(c->mem, map, MADV_HUGEPAGE) == 0;
#endif
    memset(c->mem, 0, map);
    c->huge_bytes = huge_bytes_of(c->mem);
    return 0;
}

int sw_probe_chase_build(sw_probe_chase *c, size_t bytes, uint64_t seed, sw_error *err)
{
    if (!c->mem)
        return sw_error_set(err, "pointer chase not initialised");
    size_t n = bytes / c->stride;
    if (n < 2 || bytes > c->map_bytes)
        return sw_error_set(err, "chase working set %zu bytes outside [%zu, %zu]", bytes,
                            2 * c->stride, c->map_bytes);
    if (n > UINT32_MAX)
        return sw_error_set(err, "chase working set %zu bytes has more than 2^32 lines", bytes);
    uint32_t *next = sw_malloc(n, sizeof *next, err);
    if (!next)
        return sw_error_prefix(err, "pointer chase of %zu bytes", bytes);
    for (size_t i = 0; i < n; i++)
        next[i] = (uint32_t)i;
    /* Sattolo's shuffle: j < i (never j == i) yields one cycle through all
     * n elements, so the chase cannot get caught in a short loop. */
    uint64_t s = seed;
    for (size_t i = n - 1; i > 0; i--) {
        size_t j = random_below(&s, i);
        uint32_t t = next[i];
        next[i] = next[j];
        next[j] = t;
    }
    char *base = c->mem;
    for (size_t i = 0; i < n; i++)
        *(void **)(base + i * c->stride) = base + (size_t)next[i] * c->stride;
    sw_free(next);
    c->bytes = n * c->stride;
    c->n = n;
    return 0;
}

void *sw_probe_chase_run(const sw_probe_chase *c, void *from, size_t loads)
{
    void **p = from ? from : c->mem;
    size_t i = 0;
    for (; i + 8 <= loads; i += 8) {
        p = (void **)*p; p = (void **)*p; p = (void **)*p; p = (void **)*p;
        p = (void **)*p; p = (void **)*p; p = (void **)*p; p = (void **)*p;
    }
    for (; i < loads; i++)
        p = (void **)*p;
    return p;
}

size_t sw_probe_chase_cycle_length(const sw_probe_chase *c)
{
    if (!c->mem || c->n == 0)
        return 0;
    void **start = c->mem, **p = start;
    size_t len = 0;
    do {
        p = (void **)*p;
        len++;
    } while (p != start && len <= c->n);
    return p == start ? len : 0;
}

void sw_probe_chase_time(const sw_probe_chase *c, size_t loads, int reps,
                         double *median_ns, double *min_ns, double *max_ns)
{
    enum { MAX_REPS = 64 };
    double t[MAX_REPS];
    if (reps < 1)
        reps = 1;
    if (reps > MAX_REPS)
        reps = MAX_REPS;
    if (loads < 1)
        loads = 1;
    /* The warm-up walks the whole cycle once when it is short, so a
     * cache-resident set is resident before the first timed pass. */
    void *p = sw_probe_chase_run(c, NULL, SW_MIN(loads, c->n));
    for (int r = 0; r < reps; r++) {
        uint64_t t0 = sw_now_ns();
        p = sw_probe_chase_run(c, p, loads);
        /* the next pass depends on p, and the asm makes p observable, so
         * the timed loop cannot be moved across the clock reads */
        __asm__ volatile("" : "+r"(p) : : "memory");
        uint64_t t1 = sw_now_ns();
        t[r] = (double)(t1 - t0) / (double)loads;
    }
    double lo = t[0], hi = t[0];
    for (int r = 1; r < reps; r++) {
        lo = SW_MIN(lo, t[r]);
        hi = SW_MAX(hi, t[r]);
    }
    *median_ns = median(t, reps);
    if (min_ns)
        *min_ns = lo;
    if (max_ns)
        *max_ns = hi;
}

void sw_probe_chase_free(sw_probe_chase *c)
{
    if (c->mem)
        munmap(c->mem, c->map_bytes);
    memset(c, 0, sizeof *c);
}

/* ---- bandwidth -------------------------------------------------------------------- */

typedef struct bw_team {
    double           *a, *b, *c;
    size_t            n;
    int               threads;
    int               reps;
    int               cpus[256];
    int               ncpus;
    pthread_barrier_t start, done;
    double            scalar;
    /* Workers wait here until every thread exists (go) or one could not be
     * created (abort): a barrier sized for the full team would never open. */
    pthread_mutex_t   gate_lock;
    pthread_cond_t    gate;
    int               go, abort;
} bw_team;

typedef struct bw_worker {
    bw_team  *team;
    int       id;
    pthread_t tid;
} bw_worker;

static void bw_range(const bw_team *t, int id, size_t *lo, size_t *hi)
{
    /* chunks rounded to 8 doubles (a cache line) so threads do not share lines */
    size_t per = (t->n / (size_t)t->threads + 7) & ~(size_t)7;
    *lo = SW_MIN(t->n, per * (size_t)id);
    *hi = id == t->threads - 1 ? t->n : SW_MIN(t->n, *lo + per);
}

/* One pass of each kernel per repetition, between two barriers: thread 0
 * times from the release of `start` to the release of `done`, so the time
 * is that of the slowest thread. */
static void bw_body(bw_team *t, int id, double *copy_s, double *triad_s)
{
    size_t lo, hi;
    bw_range(t, id, &lo, &hi);
    double *restrict a = t->a, *restrict b = t->b, *restrict c = t->c;
    const double s = t->scalar;
    /* First touch by the thread that will use the part: on NUMA hosts its
     * pages then live on that thread's node. */
    for (size_t i = lo; i < hi; i++) {
        a[i] = 1.0;
        b[i] = 2.0;
        c[i] = 0.0;
    }
    for (int r = 0; r < t->reps; r++) {
        for (int k = 0; k < 2; k++) {
            pthread_barrier_wait(&t->start);
            uint64_t t0 = sw_now_ns();
            if (k == 0) {
                for (size_t i = lo; i < hi; i++)
                    c[i] = a[i];
            } else {
                for (size_t i = lo; i < hi; i++)
                    a[i] = b[i] + s * c[i];
            }
            __asm__ volatile("" : : : "memory");
            pthread_barrier_wait(&t->done);
            uint64_t t1 = sw_now_ns();
            if (id == 0) {
                double sec = (double)(t1 - t0) * 1e-9;
                double *best = k == 0 ? copy_s : triad_s;
                if (*best <= 0 || sec < *best)
                    *best = sec;
            }
        }
    }
}

static void *bw_thread(void *arg)
{
    bw_worker *w = arg;
    bw_team *t = w->team;
    double unused_c = 0, unused_t = 0;
    pthread_mutex_lock(&t->gate_lock);
    while (!t->go && !t->abort)
        pthread_cond_wait(&t->gate, &t->gate_lock);
    int abort = t->abort;
    pthread_mutex_unlock(&t->gate_lock);
    if (abort)
        return NULL;
    if (t->ncpus >= t->threads)
        pin_self(t->cpus[w->id]);
    bw_body(t, w->id, &unused_c, &unused_t);
    return NULL;
}

int sw_probe_bandwidth(int threads, size_t array_bytes, int reps,
                       double *copy_gbps, double *triad_gbps, sw_error *err)
{
    if (threads < 1 || threads > 256)
        return sw_error_set(err, "bandwidth threads %d outside [1, 256]", threads);
    if (reps < 1)
        reps = 1;
    bw_team t;
    memset(&t, 0, sizeof t);
    t.n = array_bytes / sizeof(double);
    if (t.n < (size_t)threads * 8)
        return sw_error_set(err, "bandwidth arrays of %zu bytes are too small for %d threads",
                            array_bytes, threads);
    t.threads = threads;
    t.reps = reps;
    t.scalar = 3.0;
    t.ncpus = allowed_cpus(t.cpus, (int)SW_ARRAY_LEN(t.cpus));
    t.a = sw_malloc(t.n, sizeof(double), err);
    t.b = t.a ? sw_malloc(t.n, sizeof(double), err) : NULL;
    t.c = t.b ? sw_malloc(t.n, sizeof(double), err) : NULL;
    bw_worker *w = t.c ? sw_calloc((size_t)threads, sizeof *w, err) : NULL;
    if (!w) {
        sw_free(t.a);
        sw_free(t.b);
        sw_free(t.c);
        return sw_error_prefix(err, "bandwidth arrays of %zu bytes", array_bytes);
    }
    pthread_barrier_init(&t.start, NULL, (unsigned)threads);
    pthread_barrier_init(&t.done, NULL, (unsigned)threads);
    pthread_mutex_init(&t.gate_lock, NULL);
    pthread_cond_init(&t.gate, NULL);

    cpu_set_t saved;
    int have_saved = pthread_getaffinity_np(pthread_self(), sizeof saved, &saved) == 0;
    int started = 1, rc = 0;
    for (int i = 1; i < threads; i++) {
        w[i].team = &t;
        w[i].id = i;
        int e = pthread_create(&w[i].tid, NULL, bw_thread, &w[i]);
        if (e != 0) {
            rc = sw_error_set(err, "cannot start bandwidth thread %d of %d: %s", i, threads, strerror(e));
            break;
        }
        started++;
    }
    pthread_mutex_lock(&t.gate_lock);
    if (rc == 0)
        t.go = 1;
    else
        t.abort = 1;
    pthread_cond_broadcast(&t.gate);
    pthread_mutex_unlock(&t.gate_lock);
    double copy_s = 0, triad_s = 0;
    if (rc == 0) {
        if (t.ncpus >= threads)
            pin_self(t.cpus[0]);
        bw_body(&t, 0, &copy_s, &triad_s);
    }
    for (int i = 1; i < started; i++)
        pthread_join(w[i].tid, NULL);
    if (have_saved)
        pthread_setaffinity_np(pthread_self(), sizeof saved, &saved);

    /* consume the result so the stores are live */
    double check = t.a[0] + t.a[t.n - 1] + t.c[t.n / 2];
    __asm__ volatile("" : : "g"(&check) : "memory");

    pthread_barrier_destroy(&t.start);
    pthread_barrier_destroy(&t.done);
    pthread_mutex_destroy(&t.gate_lock);
    pthread_cond_destroy(&t.gate);
    sw_free(t.a);
    sw_free(t.b);
    sw_free(t.c);
    sw_free(w);
    if (rc != 0)
        return rc;
    if (!(check == check) || copy_s <= 0 || triad_s <= 0)
        return sw_error_set(err, "bandwidth run gave no valid time");
    *copy_gbps = 2.0 * (double)t.n * sizeof(double) / copy_s * 1e-9;
    *triad_gbps = 3.0 * (double)t.n * sizeof(double) / triad_s * 1e-9;
    return 0;
}

/* ---- counters ------------------------------------------------------------------ */

static const char *perf_reason(int e, const sw_host *h, int hardware, char *buf, size_t n)
{
    switch (e) {
    case ENOENT:
    case EOPNOTSUPP:
        if (hardware)
            return "no hardware PMU event (ENOENT/EOPNOTSUPP): this CPU or VM exposes no counters";
        return "event not supported by this kernel (ENOENT/EOPNOTSUPP)";
    case EACCES:
    case EPERM:
        if (h->paranoid_unavailable[0])
            snprintf(buf, n, "permission denied (%s); perf_event_paranoid unknown: %s",
                     e == EACCES ? "EACCES" : "EPERM", h->paranoid_unavailable);
        else
            snprintf(buf, n, "permission denied (%s): perf_event_paranoid=%d; lower it "
                     "(sysctl kernel.perf_event_paranoid=1) or grant CAP_PERFMON",
                     e == EACCES ? "EACCES" : "EPERM", h->perf_event_paranoid);
        return buf;
    case ENODEV:  return "no such PMU device (ENODEV)";
    case ENOSYS:  return "perf_event_open is not implemented by this kernel (ENOSYS)";
    case EINVAL:  return "invalid event attributes for this kernel (EINVAL)";
    case EBUSY:   return "the PMU is held by another user (EBUSY)";
    case EMFILE:  return "too many open files (EMFILE)";
    default:
        snprintf(buf, n, "%s (errno %d)", strerror(e), e);
        return buf;
    }
}

static void open_counter(sw_probe_counter *pc, const sw_host *h, const char *name,
                         uint32_t type, uint64_t config)
{
    memset(pc, 0, sizeof *pc);
    snprintf(pc->event, sizeof pc->event, "%s", name);
    snprintf(pc->type, sizeof pc->type, "%s", type == PERF_TYPE_HARDWARE ? "hardware" : "software");
    struct perf_event_attr attr;
    memset(&attr, 0, sizeof attr);
    attr.size = sizeof attr;
    attr.type = type;
    attr.config = config;
    attr.disabled = 1;
    attr.exclude_kernel = 1;
    attr.exclude_hv = 1;
    int fd = (int)syscall(SYS_perf_event_open, &attr, 0, -1, -1, 0);
    if (fd < 0) {
        char buf[288];
        pc->err_no = errno;
        snprintf(pc->status, sizeof pc->status, "unavailable:%s",
                 perf_reason(pc->err_no, h, type == PERF_TYPE_HARDWARE, buf, sizeof buf));
        return;
    }
    pc->opened = 1;
    ioctl(fd, PERF_EVENT_IOC_RESET, 0);
    ioctl(fd, PERF_EVENT_IOC_ENABLE, 0);
    /* about a millisecond of work that touches fresh pages, so cycles,
     * instructions, task-clock and page-faults all have something to count */
    size_t bytes = 256 * KiB;
    char *mem = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    uint64_t sum = 0;
    if (mem != MAP_FAILED) {
        for (size_t i = 0; i < bytes; i += 64)
            mem[i] = (char)i;
        for (int r = 0; r < 20; r++)
            for (size_t i = 0; i < bytes; i += 64)
                sum += (unsigned char)mem[i];
        munmap(mem, bytes);
    }
    __asm__ volatile("" : : "r"(sum));
    ioctl(fd, PERF_EVENT_IOC_DISABLE, 0);
    uint64_t v = 0;
    ssize_t got = read(fd, &v, sizeof v);
    close(fd);
    if (got != (ssize_t)sizeof v)
        snprintf(pc->status, sizeof pc->status, "unavailable:opened but read failed: %s",
                 got < 0 ? strerror(errno) : "short read");
    else if (v == 0)
        snprintf(pc->status, sizeof pc->status, "unavailable:opened but counted nothing (not scheduled?)");
    else {
        pc->value = v;
        snprintf(pc->status, sizeof pc->status, "counts");
    }
}

void sw_probe_counters(sw_host_probe *p)
{
    p->ncounters = 0;
    open_counter(&p->counters[p->ncounters++], &p->host, "cycles", PERF_TYPE_HARDWARE, PERF_COUNT_HW_CPU_CYCLES);
    open_counter(&p->counters[p->ncounters++], &p->host, "instructions", PERF_TYPE_HARDWARE, PERF_COUNT_HW_INSTRUCTIONS);
    open_counter(&p->counters[p->ncounters++], &p->host, "task-clock", PERF_TYPE_SOFTWARE, PERF_COUNT_SW_TASK_CLOCK);
    open_counter(&p->counters[p->ncounters++], &p->host, "page-faults", PERF_TYPE_SOFTWARE, PERF_COUNT_SW_PAGE_FAULTS);
}

/* ---- analysis ------------------------------------------------------------------ */

typedef struct data_level {
    const sw_host_cache *c;
    char name[16];
} data_level;

static int data_levels(const sw_host *h, data_level *out, int max)
{
    int n = 0;
    uint64_t prev = 0;
    for (int i = 0; i < h->ncaches && n < max; i++) {
        const sw_host_cache *c = &h->caches[i];
        /* a level no larger than the one below it cannot hold more of the
         * working set, so it cannot show up as a step in the curve */
        if (!strcmp(c->type, "instruction") || c->size == 0 || c->size <= prev)
            continue;
        out[n].c = c;
        sw_host_cache_name(c, out[n].name, sizeof out[n].name);
        prev = c->size;
        n++;
    }
    return n;
}

/* Median latency of the points with lo <= bytes <= hi; count in *k. */
static double range_median(const sw_host_probe *p, uint64_t lo, uint64_t hi, int *k,
                           double *min_ns, double *max_ns, uint64_t *first, uint64_t *last)
{
    double v[SW_PROBE_MAX_POINTS];
    int n = 0;
    for (int i = 0; i < p->npoints; i++) {
        const sw_probe_point *pt = &p->points[i];
        if (pt->bytes < lo || pt->bytes > hi)
            continue;
        if (n == 0) {
            if (min_ns) *min_ns = pt->ns;
            if (max_ns) *max_ns = pt->ns;
            if (first) *first = pt->bytes;
        }
        if (min_ns) *min_ns = SW_MIN(*min_ns, pt->ns);
        if (max_ns) *max_ns = SW_MAX(*max_ns, pt->ns);
        if (last) *last = pt->bytes;
        v[n++] = pt->ns;
    }
    *k = n;
    return n ? median(v, n) : 0.0;
}

static void estimate_level(const sw_host_probe *p, sw_probe_level *l, uint64_t lo, uint64_t hi,
                           uint64_t fallback_lo, uint64_t fallback_hi)
{
    char a[32], b[32];
    double mn = 0, mx = 0;
    int k;
    l->ns = range_median(p, lo, hi, &k, &mn, &mx, &l->from_bytes, &l->to_bytes);
    if (k == 0 && fallback_hi >= fallback_lo) {
        l->ns = range_median(p, fallback_lo, fallback_hi, &k, &mn, &mx, &l->from_bytes, &l->to_bytes);
        if (k > 0)
            snprintf(l->note, sizeof l->note,
                     "no working set well inside the level; estimated from sets close to its capacity");
    }
    l->npoints = k;
    if (k == 0) {
        sw_probe_format_bytes(lo, a, sizeof a);
        sw_probe_format_bytes(hi, b, sizeof b);
        snprintf(l->unavailable, sizeof l->unavailable, "no working set between %s and %s was measured", a, b);
        l->ns = 0;
        return;
    }
    if (mx > KNEE_INSIDE * mn && !l->note[0]) {
        sw_probe_format_bytes(l->from_bytes, a, sizeof a);
        sw_probe_format_bytes(l->to_bytes, b, sizeof b);
        snprintf(l->note, sizeof l->note,
                 "latency rises %.1fx between %s and %s: the curve has a knee inside this level",
                 mx / mn, a, b);
    }
}

static void append_note(sw_probe_level *l, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void append_note(sw_probe_level *l, const char *fmt, ...)
{
    size_t len = strlen(l->note);
    if (len && len + 2 < sizeof l->note) {
        memcpy(l->note + len, "; ", 3);
        len += 2;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(l->note + len, sizeof l->note - len, fmt, ap);
    va_end(ap);
}

/* Plateaus, from the curve alone: runs of consecutive working sets whose
 * latency stays within PLATEAU_STEP of the previous one and PLATEAU_SPAN of
 * the fastest in the run. */
static void find_plateaus(sw_host_probe *p)
{
    p->nplateaus = 0;
    for (int i = 0; i < p->npoints;) {
        int j = i;
        double lo = p->points[i].ns;
        while (j + 1 < p->npoints) {
            double v = p->points[j + 1].ns, prev = p->points[j].ns;
            if (v > PLATEAU_STEP * prev || v < prev / PLATEAU_STEP || v > PLATEAU_SPAN * lo)
                break;
            lo = SW_MIN(lo, v);
            j++;
        }
        if (j > i) {
            sw_probe_plateau *pl = &p->plateaus[p->nplateaus++];
            double v[SW_PROBE_MAX_POINTS];
            for (int k = i; k <= j; k++)
                v[k - i] = p->points[k].ns;
            pl->from_bytes = p->points[i].bytes;
            pl->to_bytes = p->points[j].bytes;
            pl->ns = median(v, j - i + 1);
            /* the level the plateau lives in: where its last point fits */
            memcpy(pl->matches, p->points[j].fits, sizeof pl->matches);
        }
        i = j + 1;
    }
}

/* A level is shown by the curve when a plateau ends between a quarter of
 * its size and its size, and the working sets at 2-4x the size are
 * KNEE_SHOWN slower than that plateau. Comparing against a plateau, not
 * just "before vs after", keeps a curve that climbs steadily (TLB or
 * nested-paging misses in a VM) from passing for a cache boundary. */
static void judge_level(const sw_host_probe *p, sw_probe_level *l)
{
    char a[32], b[32];
    int ka;
    double after = range_median(p, 2 * l->size, 4 * l->size, &ka, NULL, NULL, NULL, NULL);
    const sw_probe_plateau *pl = NULL;
    for (int i = 0; i < p->nplateaus; i++)
        if (p->plateaus[i].to_bytes >= l->size / 4 && p->plateaus[i].to_bytes <= l->size)
            pl = &p->plateaus[i];
    l->knee_ratio = 0;
    if (!ka) {
        l->shown = -1;
        return;
    }
    if (!pl) {
        l->shown = 0;
        sw_probe_format_bytes(l->size / 4, a, sizeof a);
        sw_probe_format_bytes(l->size, b, sizeof b);
        append_note(l, "no flat stretch of the curve ends between %s and %s", a, b);
        return;
    }
    l->knee_ratio = after / pl->ns;
    l->shown = l->knee_ratio >= KNEE_SHOWN;
    if (!l->shown) {
        sw_probe_format_bytes(pl->to_bytes, a, sizeof a);
        append_note(l, "latency after the level is only %.2fx the plateau ending at %s", l->knee_ratio, a);
    }
}

void sw_probe_analyse(sw_host_probe *p)
{
    data_level dl[SW_HOST_MAX_CACHES];
    int nd = data_levels(&p->host, dl, SW_HOST_MAX_CACHES);

    for (int i = 0; i < p->npoints; i++) {
        sw_probe_point *pt = &p->points[i];
        snprintf(pt->fits, sizeof pt->fits, "DRAM");
        for (int d = 0; d < nd; d++)
            if (pt->bytes <= dl[d].c->size) {
                snprintf(pt->fits, sizeof pt->fits, "%s", dl[d].name);
                break;
            }
    }
    find_plateaus(p);

    /* Level d is read from working sets between twice the level below and
     * half its own size: far enough from both capacities that neither
     * conflict misses nor the smaller level dominate. */
    p->nlevels = 0;
    for (int d = 0; d < nd && p->nlevels < SW_PROBE_MAX_LEVELS - 1; d++) {
        sw_probe_level *l = &p->levels[p->nlevels++];
        memset(l, 0, sizeof *l);
        uint64_t size = dl[d].c->size, below = d ? dl[d - 1].c->size : 0;
        snprintf(l->name, sizeof l->name, "%s", dl[d].name);
        l->size = size;
        estimate_level(p, l, 2 * below, size / 2, below + 1, size);
        if (!l->unavailable[0])
            judge_level(p, l);
        else
            l->shown = -1;
    }
    sw_probe_level *dram = &p->levels[p->nlevels++];
    memset(dram, 0, sizeof *dram);
    snprintf(dram->name, sizeof dram->name, "DRAM");
    uint64_t llc = nd ? dl[nd - 1].c->size : 0;
    estimate_level(p, dram, 2 * llc, UINT64_MAX, 1, 0);
    if (dram->unavailable[0] && p->npoints > 0) {
        char a[32], b[32];
        sw_probe_format_bytes(p->points[p->npoints - 1].bytes, a, sizeof a);
        sw_probe_format_bytes(2 * llc, b, sizeof b);
        snprintf(dram->unavailable, sizeof dram->unavailable,
                 "largest working set %s is below 2x the last-level cache (%s)", a, b);
    }
    /* DRAM has no boundary beyond it to show */
    dram->shown = -1;
    dram->knee_ratio = 0;

    p->worst_drop = 1.0;
    p->worst_drop_bytes = 0;
    double run_max = 0;
    for (int i = 0; i < p->npoints; i++) {
        double v = p->points[i].ns;
        if (i > 0 && v > 0 && run_max / v > p->worst_drop) {
            p->worst_drop = run_max / v;
            p->worst_drop_bytes = p->points[i].bytes;
        }
        run_max = SW_MAX(run_max, v);
    }
    p->monotone = p->worst_drop <= MONOTONE_TOLERANCE;

    p->disturbed_points = 0;
    for (int i = 0; i < p->npoints; i++)
        if (p->points[i].ns > DISTURBED * p->points[i].ns_min)
            p->disturbed_points++;
}

/* ---- the whole probe ------------------------------------------------------------ */

void sw_probe_options_default(sw_probe_options *o, int quick)
{
    memset(o, 0, sizeof *o);
    o->min_size = 4 * KiB;
    o->max_size = quick ? 64 * MiB : 1 * GiB;
    o->reps = quick ? 3 : 5;
    o->loads = quick ? 256 * KiB : 2 * MiB;
    o->bw_array_bytes = quick ? 32 * MiB : 0;
    o->bw_reps = 5;
    o->seed = 0x5eed5eedULL;
}

static void progress(const sw_probe_options *o, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void progress(const sw_probe_options *o, const char *fmt, ...)
{
    if (!o->progress)
        return;
    char buf[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    o->progress(o->progress_ctx, buf);
}

static int probe_latency(const sw_probe_options *o, sw_host_probe *p, sw_error *err)
{
    const sw_host_cache *l1 = p->host.ncaches ? &p->host.caches[0] : NULL;
    size_t stride = l1 && l1->line >= sizeof(void *) && !(l1->line & (l1->line - 1)) ? l1->line : 64;
    sw_probe_chase c;
    if (sw_probe_chase_init(&c, o->max_size, stride, err) != 0)
        return -1;
    p->stride = stride;
    p->huge_pages = c.huge;
    p->huge_page_bytes = c.huge_bytes;

    int cpus[1];
    cpu_set_t saved;
    int have_saved = pthread_getaffinity_np(pthread_self(), sizeof saved, &saved) == 0;
    /* one CPU for the whole sweep, so every working set sees the same
     * private caches */
    if (allowed_cpus(cpus, 1) == 1)
        pin_self(cpus[0]);

    int rc = 0;
    p->npoints = 0;
    for (uint64_t s = o->min_size; s <= o->max_size && p->npoints < SW_PROBE_MAX_POINTS; s *= 2) {
        char b[32];
        sw_probe_format_bytes(s, b, sizeof b);
        progress(o, "latency %s", b);
        if (sw_probe_chase_build(&c, s, o->seed + (uint64_t)p->npoints, err) != 0) {
            rc = -1;
            break;
        }
        sw_probe_point *pt = &p->points[p->npoints++];
        memset(pt, 0, sizeof *pt);
        pt->bytes = s;
        sw_probe_chase_time(&c, o->loads, o->reps, &pt->ns, &pt->ns_min, &pt->ns_max);
    }
    if (have_saved)
        pthread_setaffinity_np(pthread_self(), sizeof saved, &saved);
    sw_probe_chase_free(&c);
    return rc;
}

static uint64_t auto_array_bytes(const sw_host *h, char *note, size_t n)
{
    const sw_host_cache *llc = sw_host_last_level_cache(h);
    uint64_t total = llc ? llc->size * (uint64_t)SW_MAX(llc->count, 1) : 0;
    uint64_t want = 4 * total, lo = 64 * MiB, hi = 512 * MiB;
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0)
        hi = SW_MIN(hi, (uint64_t)pages * (uint64_t)page / 16);
    uint64_t bytes = SW_MAX(lo, SW_MIN(want, hi));
    char a[32], b[32];
    sw_probe_format_bytes(bytes, a, sizeof a);
    sw_probe_format_bytes(total, b, sizeof b);
    if (bytes < want)
        snprintf(note, n, "arrays of %s, below 4x the %s of last-level cache hwloc reports (capped)", a, b);
    else
        snprintf(note, n, "arrays of %s, at least 4x the %s of last-level cache hwloc reports", a, b);
    return bytes;
}

int sw_probe_run(const sw_probe_options *o, sw_host_probe *p, sw_error *err)
{
    memset(p, 0, sizeof *p);
    if (o->min_size < 128 || o->max_size < o->min_size)
        return sw_error_usage(err, "probe sizes: need 128 <= min (%llu) <= max (%llu)",
                              (unsigned long long)o->min_size, (unsigned long long)o->max_size);
    uint64_t t0 = sw_now_ns();
    p->version = SW_PROBE_VERSION;
    p->created_unix = (int64_t)time(NULL);
    double load[1];
    p->load_average = getloadavg(load, 1) == 1 ? load[0] : -1.0;
    progress(o, "host and topology");
    if (sw_host_collect(&p->host, err) != 0)
        return -1;
    progress(o, "counters");
    sw_probe_counters(p);

    p->max_size = o->max_size;
    p->reps = o->reps;
    p->loads = o->loads;
    if (probe_latency(o, p, err) != 0)
        return -1;

    if (!o->skip_bandwidth) {
        p->bw_reps = o->bw_reps;
        if (o->bw_array_bytes) {
            char a[32];
            p->bw_array_bytes = o->bw_array_bytes;
            sw_probe_format_bytes(o->bw_array_bytes, a, sizeof a);
            snprintf(p->bw_note, sizeof p->bw_note, "arrays of %s, as asked", a);
        } else {
            p->bw_array_bytes = auto_array_bytes(&p->host, p->bw_note, sizeof p->bw_note);
        }
        int all = o->threads > 0 ? o->threads : SW_MAX(p->host.logical_cpus, 1);
        int counts[2] = { 1, all };
        for (int k = 0; k < (all > 1 ? 2 : 1); k++) {
            double cg, tg;
            progress(o, "bandwidth, %d thread%s", counts[k], counts[k] > 1 ? "s" : "");
            if (sw_probe_bandwidth(counts[k], p->bw_array_bytes, o->bw_reps, &cg, &tg, err) != 0)
                return -1;
            sw_probe_bw *b = &p->bw[p->nbw++];
            snprintf(b->kernel, sizeof b->kernel, "copy");
            b->threads = counts[k];
            b->gbps = cg;
            b = &p->bw[p->nbw++];
            snprintf(b->kernel, sizeof b->kernel, "triad");
            b->threads = counts[k];
            b->gbps = tg;
        }
    }
    sw_probe_analyse(p);
    p->seconds = (double)(sw_now_ns() - t0) * 1e-9;
    return 0;
}

int sw_probe_bandwidth_gbps(const sw_host_probe *p, const char *kernel, int threads, double *gbps)
{
    const sw_probe_bw *best = NULL;
    for (int i = 0; i < p->nbw; i++) {
        const sw_probe_bw *b = &p->bw[i];
        if (strcmp(b->kernel, kernel) != 0)
            continue;
        if (threads > 0 ? b->threads == threads : (!best || b->threads > best->threads))
            best = b;
    }
    if (!best)
        return -1;
    *gbps = best->gbps;
    return 0;
}

/* ---- JSON ------------------------------------------------------------------------ */

static json_t *level_json(const sw_probe_level *l)
{
    json_t *o = json_pack("{s:s, s:I}", "name", l->name, "size", (json_int_t)l->size);
    if (!o)
        return NULL;
    if (l->unavailable[0]) {
        json_object_set_new(o, "ns", json_sprintf("unavailable:%s", l->unavailable));
    } else {
        json_object_set_new(o, "ns", json_real(l->ns));
        json_object_set_new(o, "from_bytes", json_integer((json_int_t)l->from_bytes));
        json_object_set_new(o, "to_bytes", json_integer((json_int_t)l->to_bytes));
    }
    json_object_set_new(o, "npoints", json_integer(l->npoints));
    if (l->shown < 0 && !strcmp(l->name, "DRAM"))
        json_object_set_new(o, "shown", json_string("unavailable:no boundary beyond DRAM"));
    else if (l->shown < 0)
        json_object_set_new(o, "shown", json_string("unavailable:the sweep did not reach twice the level's size"));
    else
        json_object_set_new(o, "shown", json_boolean(l->shown));
    if (l->knee_ratio > 0)
        json_object_set_new(o, "knee_ratio", json_real(l->knee_ratio));
    json_object_set_new(o, "note", json_string(l->note));
    return o;
}

json_t *sw_probe_to_json(const sw_host_probe *p)
{
    json_t *pts = json_array(), *lv = json_array(), *pl = json_array(), *bw = json_array(),
           *ct = json_array();
    for (int i = 0; pts && i < p->npoints; i++) {
        const sw_probe_point *q = &p->points[i];
        json_array_append_new(pts, json_pack("{s:I, s:f, s:f, s:f, s:s}", "bytes", (json_int_t)q->bytes,
                                             "ns", q->ns, "ns_min", q->ns_min, "ns_max", q->ns_max,
                                             "fits", q->fits));
    }
    for (int i = 0; lv && i < p->nlevels; i++)
        json_array_append_new(lv, level_json(&p->levels[i]));
    for (int i = 0; pl && i < p->nplateaus; i++) {
        const sw_probe_plateau *q = &p->plateaus[i];
        json_array_append_new(pl, json_pack("{s:I, s:I, s:f, s:s}", "from_bytes", (json_int_t)q->from_bytes,
                                            "to_bytes", (json_int_t)q->to_bytes, "ns", q->ns,
                                            "matches", q->matches));
    }
    for (int i = 0; bw && i < p->nbw; i++)
        json_array_append_new(bw, json_pack("{s:s, s:i, s:f}", "kernel", p->bw[i].kernel,
                                            "threads", p->bw[i].threads, "gbps", p->bw[i].gbps));
    for (int i = 0; ct && i < p->ncounters; i++) {
        const sw_probe_counter *q = &p->counters[i];
        json_t *o = json_pack("{s:s, s:s, s:b, s:i, s:s}", "event", q->event, "type", q->type,
                              "opened", q->opened, "errno", q->err_no, "status", q->status);
        if (o && q->value)
            json_object_set_new(o, "value", json_integer((json_int_t)q->value));
        json_array_append_new(ct, o);
    }
    json_t *latency = json_pack("{s:I, s:i, s:I, s:b, s:I, s:I, s:o, s:o, s:o, s:b, s:f, s:I, s:i, s:f}",
        "max_size", (json_int_t)p->max_size, "reps", p->reps, "loads", (json_int_t)p->loads,
        "huge_pages", p->huge_pages, "huge_page_bytes", (json_int_t)p->huge_page_bytes,
        "stride", (json_int_t)p->stride,
        "points", pts, "levels", lv, "plateaus", pl,
        "monotone", p->monotone, "worst_drop", p->worst_drop,
        "worst_drop_bytes", (json_int_t)p->worst_drop_bytes,
        "disturbed_points", p->disturbed_points, "load_average", p->load_average);
    json_t *band = json_pack("{s:I, s:i, s:s, s:s, s:o}", "array_bytes", (json_int_t)p->bw_array_bytes,
        "reps", p->bw_reps, "note", p->bw_note,
        "convention", "STREAM: copy 16 B/element, triad 24 B/element, write-allocate not counted; GB = 1e9 B",
        "results", bw);
    return json_pack("{s:i, s:I, s:f, s:o, s:o, s:o, s:o}", "version", p->version,
                     "created_unix", (json_int_t)p->created_unix, "seconds", p->seconds,
                     "host", sw_host_to_json(&p->host), "latency", latency, "bandwidth", band,
                     "counters", ct);
}

static json_t *need(json_t *o, const char *key, int (*is)(const json_t *), const char *what,
                    sw_error *err)
{
    json_t *v = json_object_get(o, key);
    if (!v || !is(v))
        sw_error_set(err, "field '%s': %s", key, v ? what : "missing");
    return v && is(v) ? v : NULL;
}

static int is_obj(const json_t *v) { return json_is_object(v); }
static int is_arr(const json_t *v) { return json_is_array(v); }
static int is_int(const json_t *v) { return json_is_integer(v); }
static int is_num(const json_t *v) { return json_is_number(v); }
static int is_str(const json_t *v) { return json_is_string(v); }
static int is_bool(const json_t *v) { return json_is_boolean(v); }

/* Field readers for the from_json functions below: on a missing or
 * mistyped field they set err and return -1 from the enclosing function. */
#define NEED_INT(o, key, dst) do {                                      \
        json_t *v_ = need(o, key, is_int, "not an integer", err);       \
        if (!v_) {                                                      \
            return -1;                                                  \
        }                                                               \
        (dst) = json_integer_value(v_);                                 \
    } while (0)
#define NEED_NUM(o, key, dst) do {                                      \
        json_t *v_ = need(o, key, is_num, "not a number", err);         \
        if (!v_) {                                                      \
            return -1;                                                  \
        }                                                               \
        (dst) = json_number_value(v_);                                  \
    } while (0)
#define NEED_BOOL(o, key, dst) do {                                     \
        json_t *v_ = need(o, key, is_bool, "not a boolean", err);       \
        if (!v_) {                                                      \
            return -1;                                                  \
        }                                                               \
        (dst) = json_is_true(v_);                                       \
    } while (0)
#define NEED_STR(o, key, dst) do {                                      \
        json_t *v_ = need(o, key, is_str, "not a string", err);         \
        if (!v_) {                                                      \
            return -1;                                                  \
        }                                                               \
        snprintf((dst), sizeof(dst), "%s", json_string_value(v_));      \
    } while (0)

static int array_of(json_t *o, const char *key, size_t max, json_t **out, sw_error *err)
{
    json_t *a = need(o, key, is_arr, "not an array", err);
    if (!a)
        return -1;
    if (json_array_size(a) > max)
        return sw_error_set(err, "field '%s': %zu entries, at most %zu", key, json_array_size(a), max);
    *out = a;
    return 0;
}

static int level_from_json(json_t *o, sw_probe_level *l, sw_error *err)
{
    memset(l, 0, sizeof *l);
    if (!json_is_object(o))
        return sw_error_set(err, "not an object");
    NEED_STR(o, "name", l->name);
    NEED_INT(o, "size", l->size);
    NEED_INT(o, "npoints", l->npoints);
    NEED_STR(o, "note", l->note);
    json_t *ns = json_object_get(o, "ns");
    if (json_is_number(ns)) {
        l->ns = json_number_value(ns);
        NEED_INT(o, "from_bytes", l->from_bytes);
        NEED_INT(o, "to_bytes", l->to_bytes);
    } else if (json_is_string(ns) && !strncmp(json_string_value(ns), "unavailable:", 12)) {
        snprintf(l->unavailable, sizeof l->unavailable, "%s", json_string_value(ns) + 12);
    } else {
        return sw_error_set(err, "field 'ns': %s", ns ? "neither a number nor \"unavailable:<reason>\"" : "missing");
    }
    json_t *shown = json_object_get(o, "shown");
    if (json_is_boolean(shown))
        l->shown = json_is_true(shown);
    else if (json_is_string(shown))
        l->shown = -1;
    else
        return sw_error_set(err, "field 'shown': %s", shown ? "neither a boolean nor a string" : "missing");
    json_t *kr = json_object_get(o, "knee_ratio");
    l->knee_ratio = json_is_number(kr) ? json_number_value(kr) : 0;
    return 0;
}

int sw_probe_from_json(json_t *j, sw_host_probe *p, sw_error *err)
{
    memset(p, 0, sizeof *p);
    if (!json_is_object(j))
        return sw_error_set(err, "host description is not a JSON object");
    NEED_INT(j, "version", p->version);
    if (p->version != SW_PROBE_VERSION)
        return sw_error_set(err, "field 'version': %d, this build reads version %d", p->version, SW_PROBE_VERSION);
    NEED_INT(j, "created_unix", p->created_unix);
    NEED_NUM(j, "seconds", p->seconds);
    json_t *host = need(j, "host", is_obj, "not an object", err);
    if (!host)
        return -1;
    if (sw_host_from_json(host, &p->host, err) != 0)
        return sw_error_prefix(err, "host");

    json_t *lat = need(j, "latency", is_obj, "not an object", err), *a;
    if (!lat)
        return -1;
    NEED_INT(lat, "max_size", p->max_size);
    NEED_INT(lat, "reps", p->reps);
    NEED_INT(lat, "loads", p->loads);
    NEED_BOOL(lat, "huge_pages", p->huge_pages);
    NEED_INT(lat, "huge_page_bytes", p->huge_page_bytes);
    NEED_INT(lat, "stride", p->stride);
    NEED_BOOL(lat, "monotone", p->monotone);
    NEED_NUM(lat, "worst_drop", p->worst_drop);
    NEED_INT(lat, "worst_drop_bytes", p->worst_drop_bytes);
    NEED_INT(lat, "disturbed_points", p->disturbed_points);
    NEED_NUM(lat, "load_average", p->load_average);
    size_t i;
    json_t *o;
    if (array_of(lat, "points", SW_PROBE_MAX_POINTS, &a, err) != 0)
        return sw_error_prefix(err, "latency");
    json_array_foreach(a, i, o) {
        sw_probe_point *q = &p->points[p->npoints];
        if (!json_is_object(o))
            return sw_error_set(err, "latency.points[%zu]: not an object", i);
        if (!need(o, "bytes", is_int, "not an integer", err) || !need(o, "ns", is_num, "not a number", err)
            || !need(o, "ns_min", is_num, "not a number", err) || !need(o, "ns_max", is_num, "not a number", err)
            || !need(o, "fits", is_str, "not a string", err))
            return sw_error_prefix(err, "latency.points[%zu]", i);
        q->bytes = (uint64_t)json_integer_value(json_object_get(o, "bytes"));
        q->ns = json_number_value(json_object_get(o, "ns"));
        q->ns_min = json_number_value(json_object_get(o, "ns_min"));
        q->ns_max = json_number_value(json_object_get(o, "ns_max"));
        snprintf(q->fits, sizeof q->fits, "%s", json_string_value(json_object_get(o, "fits")));
        p->npoints++;
    }
    if (array_of(lat, "levels", SW_PROBE_MAX_LEVELS, &a, err) != 0)
        return sw_error_prefix(err, "latency");
    json_array_foreach(a, i, o) {
        if (level_from_json(o, &p->levels[p->nlevels], err) != 0)
            return sw_error_prefix(err, "latency.levels[%zu]", i);
        p->nlevels++;
    }
    if (array_of(lat, "plateaus", SW_PROBE_MAX_POINTS, &a, err) != 0)
        return sw_error_prefix(err, "latency");
    json_array_foreach(a, i, o) {
        sw_probe_plateau *q = &p->plateaus[p->nplateaus];
        if (!json_is_object(o))
            return sw_error_set(err, "latency.plateaus[%zu]: not an object", i);
        json_t *fb = need(o, "from_bytes", is_int, "not an integer", err);
        json_t *tb = fb ? need(o, "to_bytes", is_int, "not an integer", err) : NULL;
        json_t *ns = tb ? need(o, "ns", is_num, "not a number", err) : NULL;
        json_t *m = ns ? need(o, "matches", is_str, "not a string", err) : NULL;
        if (!m)
            return sw_error_prefix(err, "latency.plateaus[%zu]", i);
        q->from_bytes = (uint64_t)json_integer_value(fb);
        q->to_bytes = (uint64_t)json_integer_value(tb);
        q->ns = json_number_value(ns);
        snprintf(q->matches, sizeof q->matches, "%s", json_string_value(m));
        p->nplateaus++;
    }

    json_t *band = need(j, "bandwidth", is_obj, "not an object", err);
    if (!band)
        return -1;
    NEED_INT(band, "array_bytes", p->bw_array_bytes);
    NEED_INT(band, "reps", p->bw_reps);
    NEED_STR(band, "note", p->bw_note);
    if (array_of(band, "results", SW_PROBE_MAX_BW, &a, err) != 0)
        return sw_error_prefix(err, "bandwidth");
    json_array_foreach(a, i, o) {
        sw_probe_bw *q = &p->bw[p->nbw];
        json_t *k = need(o, "kernel", is_str, "not a string", err);
        json_t *t = k ? need(o, "threads", is_int, "not an integer", err) : NULL;
        json_t *g = t ? need(o, "gbps", is_num, "not a number", err) : NULL;
        if (!g)
            return sw_error_prefix(err, "bandwidth.results[%zu]", i);
        snprintf(q->kernel, sizeof q->kernel, "%s", json_string_value(k));
        q->threads = (int)json_integer_value(t);
        q->gbps = json_number_value(g);
        p->nbw++;
    }

    if (array_of(j, "counters", SW_PROBE_MAX_COUNTERS, &a, err) != 0)
        return -1;
    json_array_foreach(a, i, o) {
        sw_probe_counter *q = &p->counters[p->ncounters];
        json_t *e = need(o, "event", is_str, "not a string", err);
        json_t *ty = e ? need(o, "type", is_str, "not a string", err) : NULL;
        json_t *op = ty ? need(o, "opened", is_bool, "not a boolean", err) : NULL;
        json_t *en = op ? need(o, "errno", is_int, "not an integer", err) : NULL;
        json_t *st = en ? need(o, "status", is_str, "not a string", err) : NULL;
        if (!st)
            return sw_error_prefix(err, "counters[%zu]", i);
        snprintf(q->event, sizeof q->event, "%s", json_string_value(e));
        snprintf(q->type, sizeof q->type, "%s", json_string_value(ty));
        q->opened = json_is_true(op);
        q->err_no = (int)json_integer_value(en);
        snprintf(q->status, sizeof q->status, "%s", json_string_value(st));
        json_t *v = json_object_get(o, "value");
        q->value = json_is_integer(v) ? (uint64_t)json_integer_value(v) : 0;
        p->ncounters++;
    }
    return 0;
}

/* ---- saving ------------------------------------------------------------------------ */

int sw_probe_saved_path(const char *hostname, char *out, size_t n, sw_error *err)
{
    char host[256], dir[4096];
    if (!hostname) {
        if (gethostname(host, sizeof host) != 0 || !host[0])
            snprintf(host, sizeof host, "unknown");
        host[sizeof host - 1] = '\0';
    } else {
        snprintf(host, sizeof host, "%s", hostname[0] ? hostname : "unknown");
    }
    /* the hostname becomes a file name: no '/', no leading dot tricks */
    for (char *c = host; *c; c++)
        if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9')
              || *c == '-' || *c == '_' || (*c == '.' && c != host)))
            *c = '_';
    if (sw_config_dir(dir, sizeof dir, err) != 0)
        return -1;
    int w = snprintf(out, n, "%s/host-%s.json", dir, host);
    if (w < 0 || (size_t)w >= n)
        return sw_error_set(err, "host description path too long in '%s'", dir);
    return 0;
}

int sw_probe_save(const sw_host_probe *p, char *path_out, size_t n, sw_error *err)
{
    char path[4096];
    if (sw_probe_saved_path(p->host.hostname, path, sizeof path, err) != 0)
        return -1;
    json_t *j = sw_probe_to_json(p);
    char *text = j ? json_dumps(j, JSON_INDENT(2) | JSON_REAL_PRECISION(6)) : NULL;
    json_decref(j);
    if (!text)
        return sw_error_set(err, "cannot encode the host description as JSON (out of memory)");
    size_t len = strlen(text);
    char *buf = malloc(len + 2);
    if (!buf) {
        free(text);
        return sw_error_set(err, "out of memory writing '%s'", path);
    }
    memcpy(buf, text, len);
    buf[len] = '\n';
    free(text);
    int rc = sw_write_file_atomic(path, buf, len + 1, err);
    free(buf);
    if (rc == 0 && path_out)
        snprintf(path_out, n, "%s", path);
    return rc;
}

int sw_probe_load_file(const char *path, sw_host_probe *out, sw_error *err)
{
    json_error_t je;
    json_t *j = json_load_file(path, 0, &je);
    if (!j) {
        if (je.line <= 0)
            return sw_error_set(err, "cannot read '%s': %s", path, je.text);
        return sw_error_set(err, "'%s':%d: %s", path, je.line, je.text);
    }
    int rc = sw_probe_from_json(j, out, err);
    json_decref(j);
    if (rc != 0)
        return sw_error_prefix(err, "'%s'", path);
    return 0;
}

void sw_probe_attach_summary(json_t *host)
{
    if (!json_is_object(host))
        return;
    sw_host_probe *p = malloc(sizeof *p);
    if (!p || sw_probe_load_saved(p, NULL) != 0) {
        json_object_set_new(host, "probe", json_string(p ? "unavailable:no-probe (run shearbench probe)"
                                                         : "unavailable:out-of-memory"));
        free(p);
        return;
    }
    json_t *lat = json_object(), *bw = json_object();
    for (int i = 0; i < p->nlevels; i++)
        if (!p->levels[i].unavailable[0])
            json_object_set_new(lat, p->levels[i].name, json_real(p->levels[i].ns));
    for (int i = 0; i < p->nbw; i++)
        if (!strcmp(p->bw[i].kernel, "copy")) {
            char k[16];
            snprintf(k, sizeof k, "%d", p->bw[i].threads);
            json_object_set_new(bw, k, json_real(p->bw[i].gbps));
        }
    json_object_set_new(host, "probe", json_pack("{s:I, s:o, s:o}", "created", (json_int_t)p->created_unix,
                                                 "latency_ns", lat, "copy_gbps", bw));
    free(p);
}

int sw_probe_load_saved(sw_host_probe *out, sw_error *err)
{
    char path[4096];
    if (sw_probe_saved_path(NULL, path, sizeof path, err) != 0)
        return -1;
    if (access(path, R_OK) != 0)
        return sw_error_set(err, "no host description '%s' (run `shearbench probe`): %s", path, strerror(errno));
    return sw_probe_load_file(path, out, err);
}
