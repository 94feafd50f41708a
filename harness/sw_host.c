#include "sw_host.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include <hwloc.h>
#include <numa.h>

#include "sw_build_info.h"

static void copy_str(char *dst, size_t n, const char *src)
{
    snprintf(dst, n, "%s", src ? src : "");
}

static void trim(char *s)
{
    size_t len = strlen(s);
    while (len > 0 && isspace((unsigned char)s[len - 1]))
        s[--len] = '\0';
    size_t lead = 0;
    while (s[lead] && isspace((unsigned char)s[lead]))
        lead++;
    if (lead)
        memmove(s, s + lead, len - lead + 1);
}

/* ---- /proc/cpuinfo ------------------------------------------------------ */

/* The first processor block is enough: shearbench does not describe
 * heterogeneous (big.LITTLE) hosts core by core. */
static void read_cpuinfo(sw_host *h)
{
    copy_str(h->cpu_model, sizeof h->cpu_model, "unknown");
    copy_str(h->cpu_vendor, sizeof h->cpu_vendor, "unknown");
    h->cpu_family = h->cpu_model_id = h->cpu_stepping = -1;
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f)
        return;
    char line[1024], arm_part[64] = "", hardware[SW_HOST_STR] = "";
    int have_model = 0;
    while (fgets(line, sizeof line, f)) {
        char *colon = strchr(line, ':');
        if (!colon) {
            if (have_model)
                break; /* end of the first processor block */
            continue;
        }
        *colon = '\0';
        char *key = line, *val = colon + 1;
        trim(key);
        trim(val);
        if (!strcmp(key, "model name") && !have_model) {
            copy_str(h->cpu_model, sizeof h->cpu_model, val);
            have_model = 1;
        } else if (!strcmp(key, "vendor_id")) {
            copy_str(h->cpu_vendor, sizeof h->cpu_vendor, val);
        } else if (!strcmp(key, "cpu family")) {
            h->cpu_family = atoi(val);
        } else if (!strcmp(key, "model")) {
            h->cpu_model_id = atoi(val);
        } else if (!strcmp(key, "stepping")) {
            h->cpu_stepping = atoi(val);
        } else if (!strcmp(key, "CPU implementer")) {
            h->cpu_family = (int)strtol(val, NULL, 0);
            snprintf(h->cpu_vendor, sizeof h->cpu_vendor, "ARM %s", val);
        } else if (!strcmp(key, "CPU part")) {
            h->cpu_model_id = (int)strtol(val, NULL, 0);
            copy_str(arm_part, sizeof arm_part, val);
        } else if (!strcmp(key, "CPU revision")) {
            h->cpu_stepping = atoi(val);
        } else if (!strcmp(key, "Hardware")) {
            copy_str(hardware, sizeof hardware, val);
        }
    }
    fclose(f);
    /* Arm kernels print no model name; the implementer/part pair is what
     * identifies the core (0x41/0xd49 = Neoverse N2). */
    if (!have_model && hardware[0])
        copy_str(h->cpu_model, sizeof h->cpu_model, hardware);
    else if (!have_model && arm_part[0])
        snprintf(h->cpu_model, sizeof h->cpu_model, "%s part %s", h->cpu_vendor, arm_part);
}

/* ---- hwloc: cores and caches ------------------------------------------- */

static const char *cache_type_name(hwloc_obj_cache_type_t t)
{
    switch (t) {
    case HWLOC_OBJ_CACHE_DATA:        return "data";
    case HWLOC_OBJ_CACHE_INSTRUCTION: return "instruction";
    default:                          return "unified";
    }
}

static int cache_cmp(const void *a, const void *b)
{
    const sw_host_cache *x = a, *y = b;
    if (x->level != y->level)
        return x->level - y->level;
    /* data and unified before instruction at the same level */
    int xi = !strcmp(x->type, "instruction"), yi = !strcmp(y->type, "instruction");
    return xi - yi;
}

static int read_topology(sw_host *h, sw_error *err)
{
    hwloc_topology_t topo;
    if (hwloc_topology_init(&topo) != 0)
        return sw_error_set(err, "hwloc: cannot initialise topology: %s", strerror(errno));
    hwloc_topology_set_icache_types_filter(topo, HWLOC_TYPE_FILTER_KEEP_ALL);
    if (hwloc_topology_load(topo) != 0) {
        int e = errno;
        hwloc_topology_destroy(topo);
        return sw_error_set(err, "hwloc: cannot load topology: %s", strerror(e));
    }
    h->logical_cpus = hwloc_get_nbobjs_by_type(topo, HWLOC_OBJ_PU);
    h->physical_cores = hwloc_get_nbobjs_by_type(topo, HWLOC_OBJ_CORE);
    h->packages = hwloc_get_nbobjs_by_type(topo, HWLOC_OBJ_PACKAGE);
    if (h->physical_cores <= 0)
        h->physical_cores = h->logical_cpus;
    if (h->packages <= 0)
        h->packages = 1;
    int hw_numa = hwloc_get_nbobjs_by_type(topo, HWLOC_OBJ_NUMANODE);

    h->ncaches = 0;
    for (hwloc_obj_type_t t = HWLOC_OBJ_L1CACHE; t <= HWLOC_OBJ_L3ICACHE; t++) {
        if (!hwloc_obj_type_is_cache(t))
            continue;
        int n = hwloc_get_nbobjs_by_type(topo, t);
        if (n <= 0 || h->ncaches >= SW_HOST_MAX_CACHES)
            continue;
        hwloc_obj_t o = hwloc_get_obj_by_type(topo, t, 0);
        sw_host_cache *c = &h->caches[h->ncaches++];
        memset(c, 0, sizeof *c);
        c->level = (int)o->attr->cache.depth;
        copy_str(c->type, sizeof c->type, cache_type_name(o->attr->cache.type));
        c->size = o->attr->cache.size;
        c->line = o->attr->cache.linesize;
        c->assoc = o->attr->cache.associativity;
        c->shared_pus = o->cpuset ? hwloc_bitmap_weight(o->cpuset) : 0;
        c->count = n;
    }
    qsort(h->caches, (size_t)h->ncaches, sizeof h->caches[0], cache_cmp);
    hwloc_topology_destroy(topo);

    if (numa_available() >= 0) {
        h->numa_nodes = numa_max_node() + 1;
        copy_str(h->numa_source, sizeof h->numa_source, "libnuma");
    } else {
        h->numa_nodes = hw_numa > 0 ? hw_numa : 1;
        copy_str(h->numa_source, sizeof h->numa_source, "hwloc");
    }
    return 0;
}

/* ---- build and commit --------------------------------------------------- */

/* The build's own provenance (sw_build_info.h): a .git found at run time
 * might belong to another checkout, so nothing is looked up here. */
static void read_build(sw_host *h)
{
    const sw_build_info *b = sw_build_info_get();
    copy_str(h->compiler, sizeof h->compiler, b->compiler);
    copy_str(h->build_flags, sizeof h->build_flags, b->flags);
    copy_str(h->commit, sizeof h->commit, b->commit);
    copy_str(h->build_id, sizeof h->build_id, b->id);
    copy_str(h->dirty_hash, sizeof h->dirty_hash, b->dirty_hash);
    copy_str(h->dirty_unavailable, sizeof h->dirty_unavailable, b->dirty_unavailable);
    copy_str(h->full_flags, sizeof h->full_flags, b->full_flags);
    h->dirty = b->dirty;
}

/* ---- timer and perf ------------------------------------------------------ */

static void measure_timer(sw_host *h)
{
    struct timespec ts;
    h->timer_res_ns = clock_getres(CLOCK_MONOTONIC, &ts) == 0
        ? (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec : -1.0;
    /* The minimum non-zero step between back-to-back reads is the resolution
     * a measurement really gets (vDSO cost included), which clock_getres
     * does not say. */
    enum { CALLS = 20000 };
    uint64_t min_delta = UINT64_MAX;
    uint64_t t0 = sw_now_ns(), prev = t0;
    for (int i = 0; i < CALLS; i++) {
        uint64_t t = sw_now_ns();
        if (t > prev && t - prev < min_delta)
            min_delta = t - prev;
        prev = t;
    }
    h->timer_call_ns = (double)(prev - t0) / CALLS;
    h->timer_min_delta_ns = min_delta == UINT64_MAX ? -1.0 : (double)min_delta;
}

static void read_paranoid(sw_host *h)
{
    const char *path = "/proc/sys/kernel/perf_event_paranoid";
    char line[64];
    h->paranoid_unavailable[0] = '\0';
    h->perf_event_paranoid = 0;
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(h->paranoid_unavailable, sizeof h->paranoid_unavailable,
                 "cannot read %s: %s", path, strerror(errno));
        return;
    }
    int ok = fgets(line, sizeof line, f) != NULL;
    fclose(f);
    char *end = NULL;
    long v = ok ? strtol(line, &end, 10) : 0;
    if (!ok || end == line)
        snprintf(h->paranoid_unavailable, sizeof h->paranoid_unavailable, "%s is empty", path);
    else
        h->perf_event_paranoid = (int)v;
}

int sw_host_collect(sw_host *h, sw_error *err)
{
    memset(h, 0, sizeof *h);
    read_cpuinfo(h);
    if (read_topology(h, err) != 0)
        return -1;

    struct utsname u;
    if (uname(&u) == 0)
        snprintf(h->kernel, sizeof h->kernel, "%s %s %s %s", u.sysname, u.release, u.version, u.machine);
    else
        copy_str(h->kernel, sizeof h->kernel, "unknown");
    if (gethostname(h->hostname, sizeof h->hostname) != 0 || !h->hostname[0])
        copy_str(h->hostname, sizeof h->hostname, "unknown");
    h->hostname[sizeof h->hostname - 1] = '\0';

    read_build(h);
    measure_timer(h);
    read_paranoid(h);
    return 0;
}

const sw_host_cache *sw_host_last_level_cache(const sw_host *h)
{
    const sw_host_cache *best = NULL;
    for (int i = 0; i < h->ncaches; i++) {
        const sw_host_cache *c = &h->caches[i];
        if (!strcmp(c->type, "instruction") || c->size == 0)
            continue;
        if (!best || c->level > best->level)
            best = c;
    }
    return best;
}

void sw_host_cache_name(const sw_host_cache *c, char *out, size_t n)
{
    const char *suffix = !strcmp(c->type, "data") ? "d" : !strcmp(c->type, "instruction") ? "i" : "";
    snprintf(out, n, "L%d%s", c->level, suffix);
}

/* ---- JSON ------------------------------------------------------------------ */

json_t *sw_host_to_json(const sw_host *h)
{
    json_t *caches = json_array();
    for (int i = 0; caches && i < h->ncaches; i++) {
        const sw_host_cache *c = &h->caches[i];
        char name[16];
        sw_host_cache_name(c, name, sizeof name);
        json_array_append_new(caches, json_pack("{s:s, s:i, s:s, s:I, s:i, s:i, s:i, s:i}",
            "name", name, "level", c->level, "type", c->type, "size", (json_int_t)c->size,
            "line", (int)c->line, "assoc", c->assoc, "shared_pus", c->shared_pus,
            "count", c->count));
    }
    json_t *paranoid = h->paranoid_unavailable[0]
        ? json_sprintf("unavailable:%s", h->paranoid_unavailable)
        : json_integer(h->perf_event_paranoid);
    json_t *j = json_pack("{s:s, s:s, s:i, s:i, s:i, s:i, s:i, s:i, s:i, s:s, s:o, s:s, s:s, s:s,"
                          " s:s, s:s, s:f, s:f, s:f, s:o}",
        "cpu_model", h->cpu_model, "cpu_vendor", h->cpu_vendor,
        "cpu_family", h->cpu_family, "cpu_model_id", h->cpu_model_id,
        "cpu_stepping", h->cpu_stepping,
        "logical_cpus", h->logical_cpus, "physical_cores", h->physical_cores,
        "packages", h->packages, "numa_nodes", h->numa_nodes, "numa_source", h->numa_source,
        "caches", caches,
        "kernel", h->kernel, "compiler", h->compiler, "build_flags", h->build_flags,
        "commit", h->commit, "hostname", h->hostname,
        "timer_res_ns", h->timer_res_ns, "timer_min_delta_ns", h->timer_min_delta_ns,
        "timer_call_ns", h->timer_call_ns,
        "perf_event_paranoid", paranoid);
    if (j) {
        sw_build_info b = { h->commit, h->dirty, h->dirty_hash, h->dirty_unavailable, h->compiler, h->build_flags,
                            h->full_flags, h->build_id };
        json_object_set_new(j, "build", sw_build_info_json(&b));
    }
    return j;
}

static int get_str(json_t *o, const char *key, char *out, size_t n, sw_error *err)
{
    json_t *v = json_object_get(o, key);
    if (!json_is_string(v))
        return sw_error_set(err, "field '%s': %s", key, v ? "not a string" : "missing");
    copy_str(out, n, json_string_value(v));
    return 0;
}

static int get_int(json_t *o, const char *key, long long *out, sw_error *err)
{
    json_t *v = json_object_get(o, key);
    if (!json_is_integer(v))
        return sw_error_set(err, "field '%s': %s", key, v ? "not an integer" : "missing");
    *out = json_integer_value(v);
    return 0;
}

static int get_i(json_t *o, const char *key, int *out, sw_error *err)
{
    long long v = 0;
    if (get_int(o, key, &v, err) != 0)
        return -1;
    *out = (int)v;
    return 0;
}

static int get_num(json_t *o, const char *key, double *out, sw_error *err)
{
    json_t *v = json_object_get(o, key);
    if (!json_is_number(v))
        return sw_error_set(err, "field '%s': %s", key, v ? "not a number" : "missing");
    *out = json_number_value(v);
    return 0;
}

int sw_host_from_json(json_t *j, sw_host *h, sw_error *err)
{
    memset(h, 0, sizeof *h);
    if (!json_is_object(j))
        return sw_error_set(err, "host description is not a JSON object");
    if (get_str(j, "cpu_model", h->cpu_model, sizeof h->cpu_model, err)
        || get_str(j, "cpu_vendor", h->cpu_vendor, sizeof h->cpu_vendor, err)
        || get_i(j, "cpu_family", &h->cpu_family, err)
        || get_i(j, "cpu_model_id", &h->cpu_model_id, err)
        || get_i(j, "cpu_stepping", &h->cpu_stepping, err)
        || get_i(j, "logical_cpus", &h->logical_cpus, err)
        || get_i(j, "physical_cores", &h->physical_cores, err)
        || get_i(j, "packages", &h->packages, err)
        || get_i(j, "numa_nodes", &h->numa_nodes, err)
        || get_str(j, "numa_source", h->numa_source, sizeof h->numa_source, err)
        || get_str(j, "kernel", h->kernel, sizeof h->kernel, err)
        || get_str(j, "compiler", h->compiler, sizeof h->compiler, err)
        || get_str(j, "build_flags", h->build_flags, sizeof h->build_flags, err)
        || get_str(j, "commit", h->commit, sizeof h->commit, err)
        || get_str(j, "hostname", h->hostname, sizeof h->hostname, err)
        || get_num(j, "timer_res_ns", &h->timer_res_ns, err)
        || get_num(j, "timer_min_delta_ns", &h->timer_min_delta_ns, err)
        || get_num(j, "timer_call_ns", &h->timer_call_ns, err))
        return -1;

    /* the build object is newer than the fields above: a description
     * without it keeps them and says the rest is unknown */
    json_t *bj = json_object_get(j, "build");
    h->dirty = -1;
    if (!json_is_object(bj))
        copy_str(h->dirty_unavailable, sizeof h->dirty_unavailable, "not recorded");
    if (json_is_object(bj)) {
        json_t *dv = json_object_get(bj, "dirty");
        const char *id = json_string_value(json_object_get(bj, "id"));
        const char *dh = json_string_value(json_object_get(bj, "dirty_hash"));
        const char *ff = json_string_value(json_object_get(bj, "full_flags"));
        copy_str(h->build_id, sizeof h->build_id, id);
        copy_str(h->dirty_hash, sizeof h->dirty_hash, dh);
        copy_str(h->full_flags, sizeof h->full_flags, ff);
        if (json_is_boolean(dv)) {
            h->dirty = json_is_true(dv);
        } else if (json_is_string(dv) && !strncmp(json_string_value(dv), "unavailable:", 12)) {
            copy_str(h->dirty_unavailable, sizeof h->dirty_unavailable, json_string_value(dv) + 12);
        } else {
            return sw_error_set(err, "field 'build.dirty': %s", dv ? "neither true, false nor \"unavailable:<reason>\""
                                                                    : "missing");
        }
    }
    json_t *par = json_object_get(j, "perf_event_paranoid");
    if (json_is_integer(par)) {
        h->perf_event_paranoid = (int)json_integer_value(par);
    } else if (json_is_string(par) && !strncmp(json_string_value(par), "unavailable:", 12)) {
        copy_str(h->paranoid_unavailable, sizeof h->paranoid_unavailable, json_string_value(par) + 12);
        if (!h->paranoid_unavailable[0])
            copy_str(h->paranoid_unavailable, sizeof h->paranoid_unavailable, "unknown reason");
    } else {
        return sw_error_set(err, "field 'perf_event_paranoid': %s",
                            par ? "neither an integer nor \"unavailable:<reason>\"" : "missing");
    }

    json_t *caches = json_object_get(j, "caches");
    if (!json_is_array(caches))
        return sw_error_set(err, "field 'caches': %s", caches ? "not an array" : "missing");
    if (json_array_size(caches) > SW_HOST_MAX_CACHES)
        return sw_error_set(err, "field 'caches': %zu entries, at most %d", json_array_size(caches),
                            SW_HOST_MAX_CACHES);
    size_t i;
    json_t *c;
    json_array_foreach(caches, i, c) {
        sw_host_cache *hc = &h->caches[i];
        long long size = 0;
        int line = 0;
        if (!json_is_object(c))
            return sw_error_set(err, "field 'caches[%zu]': not an object", i);
        if (get_i(c, "level", &hc->level, err) || get_str(c, "type", hc->type, sizeof hc->type, err)
            || get_int(c, "size", &size, err) || get_i(c, "line", &line, err)
            || get_i(c, "assoc", &hc->assoc, err) || get_i(c, "shared_pus", &hc->shared_pus, err)
            || get_i(c, "count", &hc->count, err))
            return sw_error_prefix(err, "caches[%zu]", i);
        if (size < 0 || line < 0)
            return sw_error_set(err, "field 'caches[%zu]': negative size or line", i);
        hc->size = (uint64_t)size;
        hc->line = (unsigned)line;
        h->ncaches++;
    }
    return 0;
}
