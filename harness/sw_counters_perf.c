/*
 * sw_counters_perf — the perf_event backend: names encoded by libpfm4
 * (pfm_get_os_event_encoding, PFM_OS_PERF_EVENT_EXT), groups opened with the
 * raw perf_event_open system call, read with one read() per sample.
 *
 * libpfm4 is initialized and consulted only in sw_counters_setup (single-
 * threaded); worker threads use the stored encodings, so nothing here
 * touches libpfm4's global state from several threads.
 */
#include "sw_counters.h"

#include <errno.h>
#include <linux/perf_event.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <perfmon/pfmlib_perf_event.h>

static int pfm_ready(void)
{
    /* Idempotent: later calls return success without re-detecting. */
    return pfm_initialize() == PFM_SUCCESS ? 0 : -1;
}

int sw_counters_perf_present_pmus(char *buf, size_t n)
{
    size_t len = 0;
    if (n)
        buf[0] = '\0';
    if (pfm_ready())
        return -1;
    for (int p = 0; p < PFM_PMU_MAX; p++) {
        pfm_pmu_info_t pi;
        memset(&pi, 0, sizeof pi);
        pi.size = sizeof pi;
        if (pfm_get_pmu_info((pfm_pmu_t)p, &pi) != PFM_SUCCESS || !pi.is_present ||
            pi.type != PFM_PMU_TYPE_CORE)
            continue;
        int w = snprintf(buf + len, n - len, "%s%s", len ? " " : "", pi.name);
        if (w < 0 || (size_t)w >= n - len)
            break;
        len += (size_t)w;
    }
    return 0;
}

static int encode(const char *name, struct perf_event_attr *attr, char **fstr)
{
    pfm_perf_encode_arg_t arg;
    memset(&arg, 0, sizeof arg);
    memset(attr, 0, sizeof *attr);
    arg.size = sizeof arg;
    arg.attr = attr;
    arg.fstr = fstr;
    /* PFM_PLM3: user space only, the same as exclude_kernel=1. */
    return pfm_get_os_event_encoding(name, PFM_PLM3, PFM_OS_PERF_EVENT_EXT, &arg);
}

static int perf_prepare(sw_counters *ctx, sw_error *err)
{
    if (pfm_ready())
        return sw_error_set(err, "libpfm4: cannot initialize");
    char present[256];
    sw_counters_perf_present_pmus(present, sizeof present);
    for (int i = 0; i < ctx->set.n_events; i++) {
        sw_counter_event *e = &ctx->set.events[i];
        struct perf_event_attr attr;
        char *fstr = NULL;
        int rc = encode(e->name, &attr, &fstr);
        if (rc != PFM_SUCCESS && strchr(e->name, '.')) {
            /* Intel's documentation writes EVENT.UMASK; libpfm4 EVENT:UMASK. */
            char alt[sizeof e->name];
            snprintf(alt, sizeof alt, "%s", e->name);
            *strchr(alt, '.') = ':';
            free(fstr);
            fstr = NULL;
            rc = encode(alt, &attr, &fstr);
        }
        if (rc != PFM_SUCCESS) {
            e->why = SW_UNAVAIL_NOT_ENCODABLE;
            snprintf(e->detail, sizeof e->detail, "libpfm4: %s on the PMUs of this machine (%.150s)",
                     pfm_strerror(rc), present[0] ? present : "perf_events generic only");
            free(fstr);
            continue;
        }
        e->type = attr.type;
        e->config = attr.config;
        e->config1 = attr.config1;
        e->config2 = attr.config2;
        snprintf(e->encoded, sizeof e->encoded, "%s", fstr ? fstr : e->name);
        free(fstr);
    }
    return 0;
}

static int is_hardware_type(uint32_t type)
{
    return type != PERF_TYPE_SOFTWARE && type != PERF_TYPE_TRACEPOINT && type != PERF_TYPE_BREAKPOINT;
}

static sw_unavail classify(int e, uint32_t type, const sw_counters *ctx)
{
    switch (e) {
    case ENOENT:
    case EOPNOTSUPP:
    case ENODEV:
        return is_hardware_type(type) && !ctx->have_core_pmu ? SW_UNAVAIL_NO_PMU
                                                             : SW_UNAVAIL_NOT_SUPPORTED;
    case EACCES:
    case EPERM:
        return SW_UNAVAIL_NO_PERMISSION;
    default:
        return SW_UNAVAIL_OPEN_FAILED;
    }
}

static int open_one(const sw_counter_event *e, int group_fd)
{
    struct perf_event_attr attr;
    memset(&attr, 0, sizeof attr);
    attr.size = sizeof attr;
    attr.type = e->type;
    attr.config = e->config;
    attr.config1 = e->config1;
    attr.config2 = e->config2;
    attr.exclude_kernel = 1;
    attr.exclude_hv = 1;
    attr.read_format = PERF_FORMAT_GROUP | PERF_FORMAT_TOTAL_TIME_ENABLED |
                       PERF_FORMAT_TOTAL_TIME_RUNNING;
    if (group_fd < 0) {
        /* The leader starts the group stopped; pinned, so that when the
         * PMU is short of counters the group reads as not scheduled
         * instead of silently multiplexing the reference cycles away. */
        attr.disabled = 1;
        attr.pinned = 1;
    }
    long fd = syscall(SYS_perf_event_open, &attr, 0 /* this thread */, -1 /* any cpu */, group_fd,
                      PERF_FLAG_FD_CLOEXEC);
    return (int)fd;
}

static int perf_open(const sw_counters *ctx, sw_counter_group *g, sw_error *err)
{
    (void)err;
    sw_counter_group_init(g, ctx);
    /* Leader: the cycles event when there is one, else the first event in
     * order that opens. */
    int order[SW_COUNTERS_MAX], k = 0;
    int cyc = sw_event_set_find_role(&ctx->set, "cycles");
    if (cyc >= 0)
        order[k++] = cyc;
    for (int i = 0; i < g->n; i++)
        if (i != cyc)
            order[k++] = i;
    for (int j = 0; j < k; j++) {
        int i = order[j];
        const sw_counter_event *e = &ctx->set.events[i];
        if (e->why == SW_UNAVAIL_NOT_ENCODABLE) {
            g->why[i] = e->why;
            continue;
        }
        int fd = open_one(e, g->leader);
        if (fd < 0) {
            g->err_no[i] = errno;
            g->why[i] = classify(errno, e->type, ctx);
            continue;
        }
        g->fd[i] = fd;
        g->slot[i] = g->n_open++;
        g->why[i] = SW_UNAVAIL_NONE;
        if (g->leader < 0)
            g->leader = fd;
    }
    return 0;
}

static int perf_enable(sw_counter_group *g, sw_error *err)
{
    if (g->leader < 0)
        return 0;
    if (ioctl(g->leader, PERF_EVENT_IOC_RESET, PERF_IOC_FLAG_GROUP) != 0 ||
        ioctl(g->leader, PERF_EVENT_IOC_ENABLE, PERF_IOC_FLAG_GROUP) != 0)
        return sw_error_set(err, "perf_event: cannot enable counter group: %s", strerror(errno));
    return 0;
}

static int perf_disable(sw_counter_group *g, sw_error *err)
{
    if (g->leader < 0)
        return 0;
    if (ioctl(g->leader, PERF_EVENT_IOC_DISABLE, PERF_IOC_FLAG_GROUP) != 0)
        return sw_error_set(err, "perf_event: cannot disable counter group: %s", strerror(errno));
    return 0;
}

static int perf_read(sw_counter_group *g, sw_counter_sample *out, sw_error *err)
{
    /* PERF_FORMAT_GROUP layout: nr, time_enabled, time_running, value[nr]. */
    uint64_t buf[3 + SW_COUNTERS_MAX];
    memset(out, 0, sizeof *out);
    out->n = g->n;
    for (int i = 0; i < g->n && i < SW_COUNTERS_MAX; i++)
        out->why[i] = (uint8_t)g->why[i];
    if (g->leader < 0)
        return 0;
    ssize_t r;
    do
        r = read(g->leader, buf, sizeof buf);
    while (r < 0 && errno == EINTR);
    if (r < 0)
        return sw_error_set(err, "perf_event: cannot read counter group: %s", strerror(errno));
    if (r == 0) {
        /* A pinned group the PMU could not hold is in error state: EOF. */
        for (int i = 0; i < g->n && i < SW_COUNTERS_MAX; i++)
            if (g->fd[i] >= 0)
                out->why[i] = SW_UNAVAIL_NOT_SCHEDULED;
        return 0;
    }
    if ((size_t)r < 3 * sizeof(uint64_t) || buf[0] > SW_COUNTERS_MAX ||
        (size_t)r < (3 + buf[0]) * sizeof(uint64_t))
        return sw_error_set(err, "perf_event: short group read (%zd bytes)", r);
    out->time_enabled = buf[1];
    out->time_running = buf[2];
    for (int i = 0; i < g->n; i++)
        if (g->slot[i] >= 0 && (uint64_t)g->slot[i] < buf[0])
            out->count[i] = buf[3 + g->slot[i]];
    return 0;
}

static void perf_close(sw_counter_group *g)
{
    /* Members first: closing the leader first would promote them. */
    for (int i = 0; i < g->n; i++)
        if (g->fd[i] >= 0 && g->fd[i] != g->leader)
            close(g->fd[i]);
    if (g->leader >= 0)
        close(g->leader);
    for (int i = 0; i < g->n; i++)
        g->fd[i] = -1;
    g->leader = -1;
    g->n_open = 0;
}

const sw_counters_backend sw_counters_backend_perf = {
    .name = "perf_event",
    .prepare = perf_prepare,
    .open = perf_open,
    .enable = perf_enable,
    .disable = perf_disable,
    .read = perf_read,
    .close = perf_close,
};
