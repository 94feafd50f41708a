#include "sw_hostload.h"

#include <dirent.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "sw_util.h"

int sw_hostload_cpus(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* ---- sampling ------------------------------------------------------------ */

static void read_loadavg(sw_hostload_sample *s)
{
    s->load1 = NAN;
    FILE *f = fopen("/proc/loadavg", "r");
    if (!f)
        return;
    double l1;
    if (fscanf(f, "%lf", &l1) == 1)
        s->load1 = l1;
    fclose(f);
}

static void read_stat(sw_hostload_sample *s)
{
    s->procs_running = -1;
    s->have_stat = 0;
    FILE *f = fopen("/proc/stat", "r");
    if (!f)
        return;
    char line[1024];
    while (fgets(line, sizeof line, f)) {
        unsigned long long v[10] = { 0 };
        if (!strncmp(line, "cpu ", 4)) {
            int n = sscanf(line + 4, "%llu %llu %llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2],
                           &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9]);
            if (n >= 8) {
                /* user nice system idle iowait irq softirq steal (guest is in user) */
                s->busy = v[0] + v[1] + v[2] + v[5] + v[6];
                s->idle = v[3] + v[4];
                s->steal = v[7];
                s->total = s->busy + s->idle + s->steal;
                s->have_stat = 1;
            }
        } else if (!strncmp(line, "procs_running ", 14)) {
            s->procs_running = atoi(line + 14);
        }
    }
    fclose(f);
}

static void read_psi(sw_hostload_sample *s)
{
    s->have_psi = 0;
    FILE *f = fopen("/proc/pressure/cpu", "r");
    if (!f)
        return;
    char line[256];
    while (fgets(line, sizeof line, f)) {
        double a10, a60, a300, total;
        if (sscanf(line, "some avg10=%lf avg60=%lf avg300=%lf total=%lf", &a10, &a60, &a300, &total) == 4) {
            s->psi_avg10 = a10;
            s->psi_total_us = total;
            s->have_psi = 1;
        }
    }
    fclose(f);
}

/* Threads of this process that are running or runnable now: they are in
 * procs_running too, and are not "other work". */
static int own_running(void)
{
    DIR *d = opendir("/proc/self/task");
    if (!d)
        return 1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char path[300], buf[512];
        snprintf(path, sizeof path, "/proc/self/task/%s/stat", e->d_name);
        FILE *f = fopen(path, "r");
        if (!f)
            continue;
        size_t got = fread(buf, 1, sizeof buf - 1, f);
        fclose(f);
        buf[got] = '\0';
        /* "tid (comm) S ...": comm may hold spaces and parentheses */
        char *p = strrchr(buf, ')');
        if (p && p[1] == ' ' && p[2] == 'R')
            n++;
    }
    closedir(d);
    return n > 0 ? n : 1;   /* the sampling thread runs */
}

void sw_hostload_sample_now(sw_hostload_sample *s)
{
    memset(s, 0, sizeof *s);
    s->t_s = sw_now_ns() / 1e9;
    read_loadavg(s);
    read_stat(s);
    read_psi(s);
    s->own_running = own_running();
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) == 0)
        s->self_cpu_s = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec / 1e6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec / 1e6;
}

/* ---- the rule -------------------------------------------------------------- */

static void add_why(sw_hostload *h, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void add_why(sw_hostload *h, const char *fmt, ...)
{
    size_t n = strlen(h->why);
    if (n && n + 2 < sizeof h->why) {
        memcpy(h->why + n, "; ", 3);
        n += 2;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(h->why + n, sizeof h->why - n, fmt, ap);
    va_end(ap);
}

void sw_hostload_judge(sw_hostload *h, int threads, int cpus, const sw_hostload_sample *b,
                       const sw_hostload_sample *a)
{
    memset(h, 0, sizeof *h);
    h->cpus = cpus > 0 ? cpus : 1;
    h->threads = threads > 0 ? threads : 1;
    h->before = *b;
    h->after = *a;
    h->interval_s = a->t_s - b->t_s;
    h->others_cpus = h->steal_pct = h->psi_pct = NAN;
    const int idle_left = SW_MAX(h->cpus - h->threads, 0);
    const long hz = sysconf(_SC_CLK_TCK) > 0 ? sysconf(_SC_CLK_TCK) : 100;

    /* (a) CPU pressure over the interval */
    if (!a->have_psi || !b->have_psi)
        snprintf(h->psi_why, sizeof h->psi_why, "no-psi");
    else if (!(h->interval_s > 0))
        snprintf(h->psi_why, sizeof h->psi_why, "empty-interval");
    else
        h->psi_pct = SW_MAX(0.0, (a->psi_total_us - b->psi_total_us) / 1e4 / h->interval_s);
    if (isfinite(h->psi_pct) && h->threads <= h->cpus && h->psi_pct > SW_HOSTLOAD_PSI_PCT)
        add_why(h, "some task waited for a CPU %.0f%% of the time (PSI; limit %.0f%%)", h->psi_pct,
                SW_HOSTLOAD_PSI_PCT);

    /* (b), (c): jiffies */
    uint64_t dt = a->total >= b->total ? a->total - b->total : 0;
    if (!a->have_stat || !b->have_stat) {
        snprintf(h->others_why, sizeof h->others_why, "no-proc-stat");
        snprintf(h->steal_why, sizeof h->steal_why, "no-proc-stat");
    } else if (dt < SW_HOSTLOAD_MIN_TICKS || !(h->interval_s > 0)) {
        snprintf(h->others_why, sizeof h->others_why, "interval-below-tick-resolution");
        snprintf(h->steal_why, sizeof h->steal_why, "interval-below-tick-resolution");
    } else {
        double busy_s = (double)(a->busy >= b->busy ? a->busy - b->busy : 0) / (double)hz;
        double self_s = a->self_cpu_s - b->self_cpu_s;
        h->others_cpus = SW_MAX(0.0, (busy_s - self_s) / h->interval_s);
        h->steal_pct = 100.0 * (double)(a->steal >= b->steal ? a->steal - b->steal : 0) / (double)dt;
        if (h->others_cpus > idle_left + SW_HOSTLOAD_TOL_CPUS)
            add_why(h, "other processes used %.2f CPUs, more than the %.0f the run leaves idle (+0.25)",
                    h->others_cpus, (double)idle_left);
        if (h->steal_pct > SW_HOSTLOAD_STEAL_PCT)
            add_why(h, "steal %.1f%% of the CPU time (limit %.0f%%)", h->steal_pct, SW_HOSTLOAD_STEAL_PCT);
    }

    /* (d) runnable tasks at the two samples */
    h->others_before = b->procs_running >= 0 ? SW_MAX(b->procs_running - b->own_running, 0) : -1;
    h->others_after = a->procs_running >= 0 ? SW_MAX(a->procs_running - a->own_running, 0) : -1;
    h->idle_before = h->others_before >= 0 ? SW_MAX(h->cpus - h->others_before, 0) : -1;
    h->idle_after = h->others_after >= 0 ? SW_MAX(h->cpus - h->others_after, 0) : -1;
    h->p_exceeds_idle = h->others_before >= 0 && h->others_after >= 0 && h->threads > h->idle_before &&
                        h->threads > h->idle_after;
    if (h->p_exceeds_idle && h->threads <= h->cpus)
        add_why(h, "%d and %d other runnable tasks before and after: more than the CPUs the run leaves idle",
                h->others_before, h->others_after);
    h->contended = h->why[0] != '\0';
}

/* ---- JSON ------------------------------------------------------------------- */

static json_t *num_or(double v, const char *why)
{
    return isfinite(v) ? json_real(v) : json_sprintf("unavailable:%s", why[0] ? why : "unknown");
}

static json_t *sample_json(const sw_hostload_sample *s, int idle)
{
    json_t *o = json_object();
    json_object_set_new(o, "loadavg_1m", num_or(s->load1, "no-proc-loadavg"));
    json_object_set_new(o, "procs_running", s->procs_running >= 0 ? json_integer(s->procs_running)
                                                                   : json_string("unavailable:no-proc-stat"));
    json_object_set_new(o, "own_running", json_integer(s->own_running));
    json_object_set_new(o, "idle_cpus", idle >= 0 ? json_integer(idle) : json_string("unavailable:no-proc-stat"));
    json_object_set_new(o, "psi_cpu_some_avg10", s->have_psi ? json_real(s->psi_avg10) : json_string("unavailable:no-psi"));
    return o;
}

json_t *sw_hostload_json(const sw_hostload *h)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    /* a group of figures, all measured (a figure that is not reads
     * "unavailable:<reason>" in its place) */
    json_object_set_new(o, "provenance", json_string("measured"));
    json_object_set_new(o, "cpus", json_integer(h->cpus));
    json_object_set_new(o, "threads", json_integer(h->threads));
    json_object_set_new(o, "interval_s", json_real(h->interval_s));
    json_object_set_new(o, "before", sample_json(&h->before, h->idle_before));
    json_object_set_new(o, "after", sample_json(&h->after, h->idle_after));
    json_object_set_new(o, "others_cpus", num_or(h->others_cpus, h->others_why));
    json_object_set_new(o, "steal_pct", num_or(h->steal_pct, h->steal_why));
    json_object_set_new(o, "psi_cpu_some_pct", num_or(h->psi_pct, h->psi_why));
    json_object_set_new(o, "p_exceeds_idle_cpus", json_boolean(h->p_exceeds_idle));
    json_object_set_new(o, "contended", json_boolean(h->contended));
    json_object_set_new(o, "why", json_string(h->why));
    json_object_set_new(o, "rule", json_string(SW_HOSTLOAD_RULE));
    return o;
}

/* ---- waiting for a quiet host ------------------------------------------------ */

int sw_hostload_wait_quiet(int threads, double max_s, double window_s, double *waited_s, sw_hostload *last)
{
    const int cpus = sw_hostload_cpus();
    const double t0 = sw_now_ns() / 1e9;
    if (window_s <= 0)
        window_s = 0.5;
    int quiet = 0;
    sw_hostload h;
    memset(&h, 0, sizeof h);
    for (;;) {
        sw_hostload_sample b, a;
        sw_hostload_sample_now(&b);
        struct timespec ts = { (time_t)window_s, (long)((window_s - (time_t)window_s) * 1e9) };
        while (nanosleep(&ts, &ts) != 0) {
        }
        sw_hostload_sample_now(&a);
        /* this process sleeps: the window's CPU time is all other work, and
         * the run to come needs `threads` CPUs of it free */
        sw_hostload_judge(&h, threads, cpus, &b, &a);
        int busy = (isfinite(h.psi_pct) && h.psi_pct > SW_HOSTLOAD_PSI_PCT) ||
                   (isfinite(h.others_cpus) && h.others_cpus > SW_MAX(cpus - threads, 0) + SW_HOSTLOAD_TOL_CPUS) ||
                   (isfinite(h.steal_pct) && h.steal_pct > SW_HOSTLOAD_STEAL_PCT);
        if (!busy) {
            quiet = 1;
            break;
        }
        if (sw_now_ns() / 1e9 - t0 + window_s > max_s)
            break;
    }
    if (waited_s)
        *waited_s = sw_now_ns() / 1e9 - t0;
    if (last)
        *last = h;
    return quiet;
}

/* ---- host speed ---------------------------------------------------------------- */

/* A serial dependency chain the compiler cannot shorten: each step needs
 * the last one's result. */
__attribute__((noinline)) static uint64_t reference_loop(uint64_t x, uint32_t n)
{
    for (uint32_t i = 0; i < n; i++) {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
    }
    return x;
}

double sw_hostspeed_probe(void)
{
    double best = INFINITY;
    volatile uint64_t sink = 0;
    for (int r = 0; r < SW_HOSTSPEED_REPS; r++) {
        uint64_t t0 = sw_now_ns();
        sink = reference_loop(0x9e3779b97f4a7c15ull + sink, SW_HOSTSPEED_ITERS);
        double s = (sw_now_ns() - t0) / 1e9;
        if (s > 0 && s < best)
            best = s;
    }
    return isfinite(best) ? SW_HOSTSPEED_ITERS / best / 1e9 : NAN;
}

json_t *sw_hostspeed_json(double giter_s)
{
    char loop[96];
    snprintf(loop, sizeof loop, "xorshift64 chain, %u iterations, best of %d", SW_HOSTSPEED_ITERS, SW_HOSTSPEED_REPS);
    return json_pack("{s:o, s:s, s:s, s:s}", "v", isfinite(giter_s) ? json_real(giter_s) : json_null(), "prov",
                     isfinite(giter_s) ? "measured" : "unavailable:no-clock", "unit", "G iterations/s", "loop", loop);
}
