#include "sw_team.h"
#include "sw_breakdown.h"   /* counters around phases and waits (sw_team_counters_*) */

#include <errno.h>
#include <hwloc.h>
#include <numa.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#define SPINS_BEFORE_YIELD 256
#define SPINS_BEFORE_SLEEP 20000

typedef struct team_lock {
    atomic_int v;
    char pad[60];
} team_lock;

typedef struct team_worker {
    struct sw_team *team;
    int tid;
    pthread_t thread;
    sw_phase phase;
    uint64_t phase_start;
    uint64_t done_ns;
    sw_thread_times times;
    /* Counters (sw_breakdown.h): grp is NULL while counting is off, so each
     * phase change and wait pays one branch. last is the previous reading;
     * every reading charges the counts since then to work or to a wait. */
    sw_counter_group *grp;
    sw_counter_group group;
    sw_counter_sample last;
    sw_bd_counts counts;
    int ctr_failed;
    sw_error ctr_err;
    uint64_t warped;            /* final pixels warped this frame (sw_sync work op) */
} team_worker;

struct sw_team {
    int n;
    team_worker *w;
    /* frame start */
    pthread_mutex_t mu;
    pthread_cond_t cv;
    atomic_uint generation;
    atomic_int remaining;
    atomic_int status;
    atomic_int aborted;
    atomic_int quit;
    sw_team_fn fn;
    void *arg;
    /* barrier */
    atomic_int bar_count;
    atomic_uint bar_sense;
    /* locks and flags */
    team_lock *locks;
    int nlocks;
    _Atomic uint32_t *flags;
    int nflags;
    char placement[256];
    const sw_counters *ctr;     /* counters to open in each worker, or NULL */
};

static inline void cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

static inline void spin_wait(int *spins)
{
    if (++*spins < SPINS_BEFORE_YIELD)
        cpu_relax();
    else
        sched_yield();
}

/* Charges the counts since the last reading to the current phase's work
 * (kind < 0) or to wait `kind`. A failed read drops that interval. */
static void ctr_mark(team_worker *w, int kind)
{
    sw_counter_sample now, d;
    if (sw_counters_read(w->grp, &now, NULL) != 0)
        return;
    sw_counter_sample_delta(&now, &w->last, &d);
    sw_counter_sample_add(kind < 0 ? &w->counts.work[w->phase] : &w->counts.wait[w->phase][kind], &d);
    w->last = now;
}

/* A wait that really waits begins: close the work interval (counters). */
static inline uint64_t wait_begin(team_worker *w)
{
    if (w->grp)
        ctr_mark(w, -1);
    return sw_now_ns();
}

static void phase_close(team_worker *w, uint64_t now)
{
    if (w->grp)
        ctr_mark(w, -1);
    w->times.phase_ns[w->phase] += now - w->phase_start;
    w->phase_start = now;
}

static void charge_wait(team_worker *w, sw_wait_kind k, uint64_t t0)
{
    w->times.wait_ns[w->phase][k] += sw_now_ns() - t0;
    if (w->grp)
        ctr_mark(w, (int)k);
}

/* Opens the worker's group in its own thread (perf counts the caller). */
static void ctr_open(team_worker *w, const sw_counters *ctx)
{
    if (sw_counters_open(ctx, &w->group, &w->ctr_err) != 0 || sw_counters_enable(&w->group, &w->ctr_err) != 0) {
        w->ctr_failed = 1;
        return;
    }
    w->grp = &w->group;
}

static int run_worker(team_worker *w)
{
    sw_team *t = w->team;
    memset(&w->times, 0, sizeof w->times);
    w->warped = 0;
    if (t->ctr && !w->grp && !w->ctr_failed)
        ctr_open(w, t->ctr);
    if (w->grp) {
        memset(&w->counts, 0, sizeof w->counts);
        sw_counters_read(w->grp, &w->last, NULL);
    }
    w->phase = SW_PH_COMPOSITE;
    w->phase_start = sw_now_ns();
    int rc = t->fn(t->arg, w->tid);
    uint64_t now = sw_now_ns();
    phase_close(w, now);
    w->done_ns = now;
    if (rc != 0) {
        int zero = 0;
        atomic_compare_exchange_strong(&t->status, &zero, rc);
        atomic_store(&t->aborted, 1);
    }
    return rc;
}

static void *worker_main(void *p)
{
    team_worker *w = p;
    sw_team *t = w->team;
    unsigned seen = 0;
    for (;;) {
        int spins = 0;
        unsigned g;
        while ((g = atomic_load_explicit(&t->generation, memory_order_acquire)) == seen &&
               !atomic_load(&t->quit)) {
            if (++spins < SPINS_BEFORE_SLEEP) {
                cpu_relax();
                continue;
            }
            pthread_mutex_lock(&t->mu);
            while (atomic_load(&t->generation) == seen && !atomic_load(&t->quit))
                pthread_cond_wait(&t->cv, &t->mu);
            pthread_mutex_unlock(&t->mu);
        }
        if (atomic_load(&t->quit))
            return NULL;
        seen = g;
        run_worker(w);
        atomic_fetch_sub_explicit(&t->remaining, 1, memory_order_acq_rel);
    }
}

static int team_run(void *be, sw_team_fn fn, void *arg)
{
    sw_team *t = be;
    t->fn = fn;
    t->arg = arg;
    atomic_store(&t->status, 0);
    atomic_store(&t->aborted, 0);
    atomic_store(&t->bar_count, 0);
    atomic_store(&t->remaining, t->n - 1);
    pthread_mutex_lock(&t->mu);
    atomic_fetch_add_explicit(&t->generation, 1, memory_order_release);
    pthread_cond_broadcast(&t->cv);
    pthread_mutex_unlock(&t->mu);
    run_worker(&t->w[0]);
    int spins = 0;
    while (atomic_load_explicit(&t->remaining, memory_order_acquire) > 0)
        spin_wait(&spins);
    uint64_t end = sw_now_ns();
    for (int i = 0; i < t->n; i++)
        t->w[i].times.idle_ns = end - t->w[i].done_ns;
    return atomic_load(&t->status);
}

static int team_barrier(void *be, int tid)
{
    sw_team *t = be;
    team_worker *w = &t->w[tid];
    uint64_t t0 = wait_begin(w);
    unsigned sense = atomic_load_explicit(&t->bar_sense, memory_order_acquire);
    if (atomic_fetch_add_explicit(&t->bar_count, 1, memory_order_acq_rel) == t->n - 1) {
        atomic_store_explicit(&t->bar_count, 0, memory_order_relaxed);
        atomic_store_explicit(&t->bar_sense, sense + 1, memory_order_release);
    } else {
        int spins = 0;
        while (atomic_load_explicit(&t->bar_sense, memory_order_acquire) == sense) {
            if (atomic_load_explicit(&t->aborted, memory_order_relaxed)) {
                charge_wait(w, SW_W_BARRIER, t0);
                return -1;
            }
            spin_wait(&spins);
        }
    }
    charge_wait(w, SW_W_BARRIER, t0);
    return atomic_load_explicit(&t->aborted, memory_order_relaxed) ? -1 : 0;
}

static int team_lock_fn(void *be, int tid, int id)
{
    sw_team *t = be;
    atomic_int *l = &t->locks[id].v;
    int zero = 0;
    if (atomic_compare_exchange_strong_explicit(l, &zero, 1, memory_order_acquire, memory_order_relaxed))
        return 0;
    uint64_t t0 = wait_begin(&t->w[tid]);
    int spins = 0;
    for (;;) {
        while (atomic_load_explicit(l, memory_order_relaxed)) {
            if (atomic_load_explicit(&t->aborted, memory_order_relaxed)) {
                charge_wait(&t->w[tid], SW_W_LOCK, t0);
                return -1;
            }
            spin_wait(&spins);
        }
        zero = 0;
        if (atomic_compare_exchange_weak_explicit(l, &zero, 1, memory_order_acquire, memory_order_relaxed))
            break;
    }
    charge_wait(&t->w[tid], SW_W_LOCK, t0);
    return 0;
}

static void team_unlock(void *be, int tid, int id)
{
    (void)tid;
    sw_team *t = be;
    atomic_store_explicit(&t->locks[id].v, 0, memory_order_release);
}

static void team_flag_set(void *be, int tid, int idx, uint32_t value)
{
    (void)tid;
    sw_team *t = be;
    atomic_store_explicit(&t->flags[idx], value, memory_order_release);
}

static uint32_t team_flag_get(void *be, int tid, int idx)
{
    (void)tid;
    sw_team *t = be;
    return atomic_load_explicit(&t->flags[idx], memory_order_acquire);
}

static int team_flag_wait(void *be, int tid, int idx, uint32_t value)
{
    sw_team *t = be;
    if (atomic_load_explicit(&t->flags[idx], memory_order_acquire) == value)
        return 0;
    uint64_t t0 = wait_begin(&t->w[tid]);
    int spins = 0;
    while (atomic_load_explicit(&t->flags[idx], memory_order_acquire) != value) {
        if (atomic_load_explicit(&t->aborted, memory_order_relaxed)) {
            charge_wait(&t->w[tid], SW_W_FLAG, t0);
            return -1;
        }
        spin_wait(&spins);
    }
    charge_wait(&t->w[tid], SW_W_FLAG, t0);
    return 0;
}

static void team_phase(void *be, int tid, sw_phase ph)
{
    sw_team *t = be;
    team_worker *w = &t->w[tid];
    phase_close(w, sw_now_ns());     /* reads the counters first when on */
    w->phase = ph;
}

static void team_abort(void *be, int tid)
{
    (void)tid;
    sw_team *t = be;
    atomic_store(&t->aborted, 1);
}

static int team_ensure(void *be, int nlocks, int nflags)
{
    sw_team *t = be;
    if (nlocks > t->nlocks) {
        team_lock *l = sw_calloc((size_t)nlocks, sizeof *l, NULL);
        if (!l)
            return -1;
        sw_free(t->locks);
        t->locks = l;
        t->nlocks = nlocks;
    }
    if (nflags > t->nflags) {
        _Atomic uint32_t *f = sw_calloc((size_t)nflags, sizeof *f, NULL);
        if (!f)
            return -1;
        sw_free((void *)t->flags);
        t->flags = f;
        t->nflags = nflags;
    }
    return 0;
}

static const sw_thread_times *team_times(void *be, int tid)
{
    sw_team *t = be;
    return &t->w[tid].times;
}

static int team_nthreads(void *be)
{
    return ((sw_team *)be)->n;
}

/* The kernels' work counts: the breakdown's busy model needs each thread's
 * warped pixels (composite work units come from sw_thread_work). */
static void team_work(void *be, int tid, const sw_work_count *wc)
{
    ((sw_team *)be)->w[tid].warped += wc->warped;
}

static const sw_sync_ops team_ops = {
    .run = team_run,
    .barrier = team_barrier,
    .lock = team_lock_fn,
    .unlock = team_unlock,
    .flag_set = team_flag_set,
    .flag_wait = team_flag_wait,
    .flag_get = team_flag_get,
    .phase = team_phase,
    .abort = team_abort,
    .ensure = team_ensure,
    .times = team_times,
    .nthreads = team_nthreads,
    .work = team_work,
};

int sw_team_online_cpus(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* PU os-indices in the order threads are placed. */
static int placement_order(sw_placement p, int *cpus, int max)
{
    hwloc_topology_t topo;
    int n = 0;
    if (hwloc_topology_init(&topo) != 0)
        return 0;
    if (hwloc_topology_load(topo) != 0) {
        hwloc_topology_destroy(topo);
        return 0;
    }
    if (p == SW_PLACE_COMPACT) {
        int npu = hwloc_get_nbobjs_by_type(topo, HWLOC_OBJ_PU);
        for (int i = 0; i < npu && n < max; i++)
            cpus[n++] = (int)hwloc_get_obj_by_type(topo, HWLOC_OBJ_PU, (unsigned)i)->os_index;
    } else {
        /* one PU of every core first, then the SMT siblings */
        int ncore = hwloc_get_nbobjs_by_type(topo, HWLOC_OBJ_CORE);
        for (int s = 0; s < 8 && n < max; s++)
            for (int c = 0; c < ncore && n < max; c++) {
                hwloc_obj_t core = hwloc_get_obj_by_type(topo, HWLOC_OBJ_CORE, (unsigned)c);
                hwloc_obj_t pu = hwloc_get_obj_inside_cpuset_by_type(topo, core->cpuset, HWLOC_OBJ_PU, (unsigned)s);
                if (pu)
                    cpus[n++] = (int)pu->os_index;
            }
    }
    hwloc_topology_destroy(topo);
    return n;
}

static int pin(pthread_t th, int cpu)
{
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return pthread_setaffinity_np(th, sizeof set, &set);
}

sw_team *sw_team_create(int nthreads, const char *placement, sw_error *err)
{
    if (nthreads < 1 || nthreads > 1024)
        return sw_error_usage(err, "--threads %d: must be 1..1024", nthreads), NULL;
    sw_placement pl = SW_PLACE_NONE;
    if (placement && !strcmp(placement, "compact"))
        pl = SW_PLACE_COMPACT;
    else if (placement && !strcmp(placement, "scatter"))
        pl = SW_PLACE_SCATTER;
    else if (placement && strcmp(placement, "none"))
        return sw_error_usage(err, "--placement '%s': expected compact, scatter or none", placement), NULL;
    sw_team *t = sw_calloc(1, sizeof *t, err);
    if (!t)
        return NULL;
    t->n = nthreads;
    t->w = sw_calloc((size_t)nthreads, sizeof *t->w, err);
    if (!t->w) {
        sw_free(t);
        return NULL;
    }
    pthread_mutex_init(&t->mu, NULL);
    pthread_cond_init(&t->cv, NULL);
    int cpus[4096], ncpu = pl == SW_PLACE_NONE ? 0 : placement_order(pl, cpus, 4096);
    snprintf(t->placement, sizeof t->placement, "%s", ncpu ? placement : "unpinned");
    if (ncpu)
        pin(pthread_self(), cpus[0]);
    for (int i = 0; i < nthreads; i++) {
        t->w[i].team = t;
        t->w[i].tid = i;
    }
    for (int i = 1; i < nthreads; i++) {
        int e = pthread_create(&t->w[i].thread, NULL, worker_main, &t->w[i]);
        if (e != 0) {
            t->n = i;
            sw_team_destroy(t);
            return sw_error_set(err, "cannot start worker thread %d: %s", i, strerror(e)), NULL;
        }
        if (ncpu)
            pin(t->w[i].thread, cpus[i % ncpu]);
    }
    if (team_ensure(t, 64, 1024) != 0) {
        sw_team_destroy(t);
        return sw_error_set(err, "out of memory for the team's locks and flags"), NULL;
    }
    return t;
}

void sw_team_destroy(sw_team *t)
{
    if (!t)
        return;
    sw_team_counters_detach(t);
    pthread_mutex_lock(&t->mu);
    atomic_store(&t->quit, 1);
    pthread_cond_broadcast(&t->cv);
    pthread_mutex_unlock(&t->mu);
    for (int i = 1; i < t->n; i++)
        pthread_join(t->w[i].thread, NULL);
    pthread_mutex_destroy(&t->mu);
    pthread_cond_destroy(&t->cv);
    sw_free(t->locks);
    sw_free((void *)t->flags);
    sw_free(t->w);
    sw_free(t);
}

sw_sync sw_team_sync(sw_team *t)
{
    sw_sync s = { &team_ops, t };
    return s;
}

int sw_team_oversubscribed(const sw_team *t)
{
    return t->n > sw_team_online_cpus();
}

const char *sw_team_placement_desc(const sw_team *t)
{
    return t->placement;
}

int sw_numa_nodes(void)
{
    if (numa_available() < 0)
        return 1;
    return numa_max_node() + 1;
}

int sw_mem_place(void *p, size_t n, const char *policy)
{
    if (!policy || strcmp(policy, "interleave") || sw_numa_nodes() < 2 || !p || !n)
        return 0;
    numa_interleave_memory(p, n, numa_all_nodes_ptr);
    return 1;
}

/* ---- counters (declared in sw_breakdown.h) ---- */

static int open_only(void *arg, int tid)
{
    (void)arg;
    (void)tid;
    return 0;
}

int sw_team_counters_attach(sw_team *t, const sw_counters *ctx, sw_error *err)
{
    sw_team_counters_detach(t);
    if (!ctx || ctx->backend == &sw_counters_backend_none)
        return 0;
    t->ctr = ctx;
    for (int i = 0; i < t->n; i++)
        t->w[i].ctr_failed = 0;
    team_run(t, open_only, NULL);    /* each worker opens its group in run_worker */
    for (int i = 0; i < t->n; i++)
        if (t->w[i].ctr_failed) {
            sw_error_set(err, "counters of worker %d: %s", i, t->w[i].ctr_err.msg);
            sw_team_counters_detach(t);
            return -1;
        }
    return 0;
}

void sw_team_counters_detach(sw_team *t)
{
    t->ctr = NULL;
    for (int i = 0; i < t->n; i++) {
        team_worker *w = &t->w[i];
        if (w->grp)
            sw_counters_close(w->grp);
        w->grp = NULL;
        w->ctr_failed = 0;
    }
}

const sw_bd_counts *sw_team_counts(const sw_team *t, int tid)
{
    return t->w[tid].grp ? &t->w[tid].counts : NULL;
}

uint64_t sw_team_warped(const sw_team *t, int tid)
{
    return t->w[tid].warped;
}

sw_team *sw_team_of_sync(sw_sync s)
{
    return s.ops == &team_ops ? s.be : NULL;
}
