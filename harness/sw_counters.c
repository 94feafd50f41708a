/*
 * sw_counters — the backend-independent part: event-set files, the
 * --counters choice, sample arithmetic, values with provenance, metrics and
 * the description of what opened. See sw_counters.h.
 */
#include "sw_counters.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

const char *const sw_counter_roles[] = {
    "cycles", "ref_cycles", "instructions",
    "stall_mem", "stall_l1d", "stall_l2", "stall_l3", "stall_total",
    "stall_backend", "stall_load_alu", "stall_store",
    "cache_refs", "cache_misses", "branch_misses",
    "task_clock", "context_switches", "cpu_migrations", "page_faults",
    NULL,
};

/* ---- provenance ---------------------------------------------------------- */

const char *sw_prov_name(sw_prov p)
{
    switch (p) {
    case SW_PROV_MEASURED:    return "measured";
    case SW_PROV_SCALED:      return "scaled";
    case SW_PROV_DERIVED:     return "derived";
    case SW_PROV_MODELLED:    return "modelled";
    case SW_PROV_SIMULATED:   return "simulated";
    case SW_PROV_UNAVAILABLE: return "unavailable";
    }
    return "unknown";
}

const char *sw_unavail_name(sw_unavail u)
{
    switch (u) {
    case SW_UNAVAIL_NONE:          return "none";
    case SW_UNAVAIL_NOT_ENCODABLE: return "not-encodable";
    case SW_UNAVAIL_NOT_SUPPORTED: return "not-supported";
    case SW_UNAVAIL_NO_PERMISSION: return "no-permission";
    case SW_UNAVAIL_NOT_SCHEDULED: return "not-scheduled";
    case SW_UNAVAIL_NO_PMU:        return "no-pmu";
    case SW_UNAVAIL_OPEN_FAILED:   return "open-failed";
    case SW_UNAVAIL_DISABLED:      return "disabled";
    case SW_UNAVAIL_NOT_IN_SET:    return "not-in-set";
    case SW_UNAVAIL_UNDEFINED:     return "undefined";
    case SW_UNAVAIL_NO_CALIBRATION: return "no-calibration";
    }
    return "unknown";
}

const char *sw_value_label(const sw_value *v, char *buf, size_t n)
{
    if (v->prov == SW_PROV_UNAVAILABLE)
        snprintf(buf, n, "unavailable:%s", sw_unavail_name(v->why));
    else
        snprintf(buf, n, "%s", sw_prov_name(v->prov));
    return buf;
}

sw_value sw_value_unavailable(sw_unavail why)
{
    sw_value v = { NAN, SW_PROV_UNAVAILABLE, why, NAN };
    return v;
}

/* ---- event-set files ------------------------------------------------------ */

static int is_known_role(const char *r)
{
    for (int i = 0; sw_counter_roles[i]; i++)
        if (!strcmp(r, sw_counter_roles[i]))
            return 1;
    return 0;
}

static int is_ident(const char *s)
{
    if (!(isalpha((unsigned char)*s) || *s == '_'))
        return 0;
    for (s++; *s; s++)
        if (!(isalnum((unsigned char)*s) || *s == '_'))
            return 0;
    return 1;
}

int sw_event_set_find_role(const sw_event_set *set, const char *role)
{
    for (int i = 0; i < set->n_events; i++)
        if (set->events[i].role[0] && !strcmp(set->events[i].role, role))
            return i;
    return -1;
}

/* Formula: expr = term {(+|-) term}; term = factor {(*|/) factor};
 * factor = number | role | ( expr ) | - factor. One walker both checks a
 * formula at load time (set only) and evaluates it over a sample. */
typedef struct formula {
    const char *p;
    const sw_event_set *set;
    const sw_counter_sample *s;     /* NULL: check only */
    sw_unavail why;                 /* first reason a value is missing */
    double ratio;                   /* smallest running/enabled of the inputs */
    char error[160];
} formula;

static double f_expr(formula *f);

static void f_space(formula *f)
{
    while (isspace((unsigned char)*f->p))
        f->p++;
}

static double f_factor(formula *f)
{
    f_space(f);
    if (*f->p == '(') {
        f->p++;
        double v = f_expr(f);
        f_space(f);
        if (*f->p != ')') {
            if (!f->error[0])
                snprintf(f->error, sizeof f->error, "expected ')' at '%s'", f->p);
            return NAN;
        }
        f->p++;
        return v;
    }
    if (*f->p == '-') {
        f->p++;
        return -f_factor(f);
    }
    if (isdigit((unsigned char)*f->p) || *f->p == '.') {
        char *end;
        double v = strtod(f->p, &end);
        f->p = end;
        return v;
    }
    if (isalpha((unsigned char)*f->p) || *f->p == '_') {
        char name[64];
        size_t k = 0;
        while ((isalnum((unsigned char)*f->p) || *f->p == '_') && k + 1 < sizeof name)
            name[k++] = *f->p++;
        name[k] = '\0';
        int i = sw_event_set_find_role(f->set, name);
        if (i < 0) {
            if (!f->error[0])
                snprintf(f->error, sizeof f->error, "unknown role '%s' (not in EVENTSET)", name);
            return NAN;
        }
        if (!f->s)
            return 1.0;
        sw_value v;
        if (sw_counter_value(f->s, i, &v)) {
            if (f->why == SW_UNAVAIL_NONE)
                f->why = v.why;
            return NAN;
        }
        if (v.ratio < f->ratio)
            f->ratio = v.ratio;
        return v.v;
    }
    if (!f->error[0])
        snprintf(f->error, sizeof f->error, *f->p ? "unexpected '%c'" : "unexpected end", *f->p);
    return NAN;
}

static double f_term(formula *f)
{
    double v = f_factor(f);
    for (;;) {
        f_space(f);
        char op = *f->p;
        if (op != '*' && op != '/')
            return v;
        f->p++;
        double r = f_factor(f);
        if (op == '*') {
            v *= r;
        } else if (r == 0.0 && f->s) {
            if (f->why == SW_UNAVAIL_NONE)
                f->why = SW_UNAVAIL_UNDEFINED;
            v = NAN;
        } else {
            v /= r;
        }
    }
}

static double f_expr(formula *f)
{
    double v = f_term(f);
    for (;;) {
        f_space(f);
        char op = *f->p;
        if (op != '+' && op != '-')
            return v;
        f->p++;
        double r = f_term(f);
        v = op == '+' ? v + r : v - r;
    }
}

static int formula_check(const sw_event_set *set, const char *text, char *msg, size_t n)
{
    formula f = { .p = text, .set = set, .ratio = 1.0 };
    f_expr(&f);
    f_space(&f);
    if (!f.error[0] && *f.p)
        snprintf(f.error, sizeof f.error, "unexpected '%s'", f.p);
    if (f.error[0]) {
        snprintf(msg, n, "%s", f.error);
        return -1;
    }
    return 0;
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
        *--e = '\0';
    return s;
}

static int copy_field(char *dst, size_t n, const char *src)
{
    size_t len = strlen(src);
    if (len >= n)
        return -1;
    memcpy(dst, src, len + 1);
    return 0;
}

enum { SEC_TOP, SEC_EVENTSET, SEC_METRICS, SEC_LONG };

int sw_event_set_parse(sw_event_set *set, const char *text, const char *source, sw_error *err)
{
    memset(set, 0, sizeof *set);
    snprintf(set->source, sizeof set->source, "%s", source);
    /* The set's name is the file's base name without .events. */
    const char *base = strrchr(source, '/');
    base = base ? base + 1 : source;
    snprintf(set->name, sizeof set->name, "%s", base);
    char *dot = strstr(set->name, ".events");
    if (dot && dot[7] == '\0')
        *dot = '\0';

    int section = SEC_TOP, line_no = 0, have_eventset = 0;
    const char *p = text;
    char line[1024];
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        line_no++;
        if (len >= sizeof line)
            return sw_error_usage(err, "%s:%d: line too long", source, line_no);
        memcpy(line, p, len);
        line[len] = '\0';
        p = nl ? nl + 1 : p + len;

        if (section == SEC_LONG) {
            size_t used = strlen(set->long_desc);
            if (used + len + 2 > sizeof set->long_desc)
                return sw_error_usage(err, "%s:%d: key 'LONG': text longer than %zu bytes", source,
                                      line_no, sizeof set->long_desc - 1);
            memcpy(set->long_desc + used, line, len);
            set->long_desc[used + len] = '\n';
            set->long_desc[used + len + 1] = '\0';
            continue;
        }
        char *s = trim(line);
        if (!*s || *s == '#')
            continue;
        char *rest = s + strcspn(s, " \t");
        char key[128];
        size_t klen = (size_t)(rest - s);
        if (klen >= sizeof key)
            return sw_error_usage(err, "%s:%d: key '%.40s...': name too long", source, line_no, s);
        memcpy(key, s, klen);
        key[klen] = '\0';
        rest = trim(rest);

        if (!strcmp(key, "SHORT") || !strcmp(key, "PMU")) {
            char *dst = key[0] == 'S' ? set->short_desc : set->pmus;
            size_t cap = key[0] == 'S' ? sizeof set->short_desc : sizeof set->pmus;
            if (dst[0])
                return sw_error_usage(err, "%s:%d: key '%s': given twice", source, line_no, key);
            if (!*rest)
                return sw_error_usage(err, "%s:%d: key '%s': needs a value", source, line_no, key);
            if (copy_field(dst, cap, rest))
                return sw_error_usage(err, "%s:%d: key '%s': value too long", source, line_no, key);
            section = SEC_TOP;
            continue;
        }
        if (!strcmp(key, "EVENTSET") || !strcmp(key, "METRICS") || !strcmp(key, "LONG")) {
            if (*rest)
                return sw_error_usage(err, "%s:%d: key '%s': text after the section name ('%s')",
                                      source, line_no, key, rest);
            if (key[0] == 'E') {
                if (have_eventset)
                    return sw_error_usage(err, "%s:%d: key 'EVENTSET': given twice", source, line_no);
                have_eventset = 1;
                section = SEC_EVENTSET;
            } else if (key[0] == 'M') {
                if (!have_eventset)
                    return sw_error_usage(err, "%s:%d: key 'METRICS': must follow EVENTSET", source,
                                          line_no);
                section = SEC_METRICS;
            } else {
                section = SEC_LONG;
            }
            continue;
        }
        if (section == SEC_EVENTSET) {
            char role[64] = "";
            char *r = rest;
            char *extra = r + strcspn(r, " \t");
            if (*extra) {
                *extra++ = '\0';
                extra = trim(extra);
            }
            if (!*r)
                return sw_error_usage(err, "%s:%d: key '%s': missing role (e.g. cycles, stall_mem)",
                                      source, line_no, key);
            if (*extra)
                return sw_error_usage(err, "%s:%d: key '%s': unexpected '%s' after the role", source,
                                      line_no, key, extra);
            if (copy_field(role, sizeof set->events[0].role, r) || !is_known_role(role)) {
                char known[512] = "";
                for (int i = 0; sw_counter_roles[i]; i++)
                    snprintf(known + strlen(known), sizeof known - strlen(known), "%s%s",
                             i ? " " : "", sw_counter_roles[i]);
                return sw_error_usage(err, "%s:%d: key '%s': unknown role '%s' (known: %s)", source,
                                      line_no, key, r, known);
            }
            if (sw_event_set_find_role(set, role) >= 0)
                return sw_error_usage(err, "%s:%d: key '%s': role '%s' given twice", source, line_no,
                                      key, role);
            if (set->n_events == SW_COUNTERS_MAX)
                return sw_error_usage(err, "%s:%d: key '%s': more than %d events in one set", source,
                                      line_no, key, SW_COUNTERS_MAX);
            sw_counter_event *e = &set->events[set->n_events];
            if (copy_field(e->name, sizeof e->name, key))
                return sw_error_usage(err, "%s:%d: key '%s': event name too long", source, line_no, key);
            memcpy(e->role, role, sizeof e->role);
            set->n_events++;
            continue;
        }
        if (section == SEC_METRICS) {
            char *eq = strchr(s, '=');
            if (!eq)
                return sw_error_usage(err, "%s:%d: key '%s': expected 'name = formula'", source,
                                      line_no, key);
            *eq = '\0';
            char *name = trim(s), *expr = trim(eq + 1);
            if (!is_ident(name) || strlen(name) >= sizeof set->metrics[0].name)
                return sw_error_usage(err, "%s:%d: key '%s': bad metric name", source, line_no, name);
            if (set->n_metrics == SW_COUNTERS_METRICS)
                return sw_error_usage(err, "%s:%d: key '%s': more than %d metrics", source, line_no,
                                      name, SW_COUNTERS_METRICS);
            char why[200];
            if (!*expr)
                return sw_error_usage(err, "%s:%d: key '%s': empty formula", source, line_no, name);
            if (formula_check(set, expr, why, sizeof why))
                return sw_error_usage(err, "%s:%d: key '%s': %s", source, line_no, name, why);
            sw_counter_metric *m = &set->metrics[set->n_metrics];
            memcpy(m->name, name, strlen(name) + 1);
            if (copy_field(m->formula, sizeof m->formula, expr))
                return sw_error_usage(err, "%s:%d: key '%s': formula too long", source, line_no, name);
            set->n_metrics++;
            continue;
        }
        return sw_error_usage(err, "%s:%d: key '%s': unknown key (expected SHORT, PMU, EVENTSET, "
                                   "METRICS or LONG)", source, line_no, key);
    }
    if (!set->short_desc[0])
        return sw_error_usage(err, "%s:%d: key 'SHORT': missing", source, line_no);
    if (set->n_events == 0)
        return sw_error_usage(err, "%s:%d: key 'EVENTSET': no events", source, line_no);
    return 0;
}

int sw_event_set_load(sw_event_set *set, const char *path, sw_error *err)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return sw_error_usage(err, "cannot open event set '%s': %s", path, strerror(errno));
    char *text = NULL;
    size_t cap = 0, len = 0;
    for (;;) {
        if (len + 4096 + 1 > cap) {
            cap = cap ? cap * 2 : 8192;
            if (cap > (1u << 20)) {
                free(text);
                fclose(f);
                return sw_error_usage(err, "event set '%s': larger than 1 MB", path);
            }
            char *t = realloc(text, cap);
            if (!t) {
                free(text);
                fclose(f);
                return sw_error_set(err, "event set '%s': out of memory", path);
            }
            text = t;
        }
        size_t r = fread(text + len, 1, cap - len - 1, f);
        len += r;
        if (r == 0)
            break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(text);
        return sw_error_set(err, "cannot read event set '%s'", path);
    }
    text[len] = '\0';
    if (memchr(text, '\0', len)) {
        free(text);
        return sw_error_usage(err, "event set '%s': binary data (NUL byte)", path);
    }
    int rc = sw_event_set_parse(set, text, path, err);
    free(text);
    return rc;
}

int sw_counters_events_dir(char *out, size_t n, sw_error *err)
{
    struct stat st;
    const char *env = getenv("SHEARBENCH_EVENTS_DIR");
    if (env && *env) {
        if (stat(env, &st) != 0 || !S_ISDIR(st.st_mode))
            return sw_error_usage(err, "SHEARBENCH_EVENTS_DIR='%s' is not a directory", env);
        snprintf(out, n, "%s", env);
        return 0;
    }
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0) {
        exe[len] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash) {
            *slash = '\0';
            /* build/shearbench and build/tests/test_x both sit under the repo. */
            const char *ups[] = { "/../machines/events", "/../../machines/events" };
            for (size_t i = 0; i < SW_ARRAY_LEN(ups); i++) {
                char cand[PATH_MAX + 32];
                snprintf(cand, sizeof cand, "%s%s", exe, ups[i]);
                if (stat(cand, &st) == 0 && S_ISDIR(st.st_mode)) {
                    if (strlen(cand) >= n)
                        return sw_error_set(err, "events directory path too long");
                    snprintf(out, n, "%s", cand);
                    return 0;
                }
            }
        }
    }
    if (stat("machines/events", &st) == 0 && S_ISDIR(st.st_mode)) {
        snprintf(out, n, "machines/events");
        return 0;
    }
    return sw_error_set(err, "cannot find the event sets (machines/events): set SHEARBENCH_EVENTS_DIR");
}

/* ---- samples and values -------------------------------------------------- */

void sw_counter_sample_delta(const sw_counter_sample *later, const sw_counter_sample *earlier,
                             sw_counter_sample *out)
{
    sw_counter_sample d;
    memset(&d, 0, sizeof d);
    d.n = later->n;
    d.time_enabled = later->time_enabled - earlier->time_enabled;
    d.time_running = later->time_running - earlier->time_running;
    for (int i = 0; i < d.n; i++) {
        d.why[i] = later->why[i] ? later->why[i] : earlier->why[i];
        d.count[i] = d.why[i] ? 0 : later->count[i] - earlier->count[i];
    }
    *out = d;
}

void sw_counter_sample_add(sw_counter_sample *acc, const sw_counter_sample *d)
{
    if (acc->n == 0) {
        *acc = *d;
        return;
    }
    acc->time_enabled += d->time_enabled;
    acc->time_running += d->time_running;
    for (int i = 0; i < acc->n && i < d->n; i++) {
        if (!acc->why[i])
            acc->why[i] = d->why[i];
        acc->count[i] = acc->why[i] ? 0 : acc->count[i] + d->count[i];
    }
}

int sw_counter_value(const sw_counter_sample *s, int i, sw_value *out)
{
    if (i < 0 || i >= s->n) {
        *out = sw_value_unavailable(SW_UNAVAIL_NOT_IN_SET);
        return -1;
    }
    if (s->why[i]) {
        *out = sw_value_unavailable((sw_unavail)s->why[i]);
        return -1;
    }
    if (s->time_running == 0) {
        *out = sw_value_unavailable(SW_UNAVAIL_NOT_SCHEDULED);
        return -1;
    }
    out->why = SW_UNAVAIL_NONE;
    if (s->time_running >= s->time_enabled) {
        out->v = (double)s->count[i];
        out->prov = SW_PROV_MEASURED;
        out->ratio = 1.0;
    } else {
        out->ratio = (double)s->time_running / (double)s->time_enabled;
        out->v = (double)s->count[i] * ((double)s->time_enabled / (double)s->time_running);
        out->prov = SW_PROV_SCALED;
    }
    return 0;
}

int sw_counters_role_value(const sw_counters *ctx, const sw_counter_sample *s, const char *role,
                           sw_value *out)
{
    int i = sw_event_set_find_role(&ctx->set, role);
    if (i < 0) {
        *out = sw_value_unavailable(ctx->backend == &sw_counters_backend_none && ctx->set.n_events == 0
                                        ? SW_UNAVAIL_DISABLED : SW_UNAVAIL_NOT_IN_SET);
        return -1;
    }
    return sw_counter_value(s, i, out);
}

int sw_counters_metric(const sw_counters *ctx, const sw_counter_sample *s, int m, sw_value *out)
{
    if (m < 0 || m >= ctx->set.n_metrics) {
        *out = sw_value_unavailable(SW_UNAVAIL_NOT_IN_SET);
        return -1;
    }
    formula f = { .p = ctx->set.metrics[m].formula, .set = &ctx->set, .s = s, .ratio = 1.0 };
    double v = f_expr(&f);
    if (f.error[0]) {
        *out = sw_value_unavailable(SW_UNAVAIL_UNDEFINED);
        return -1;
    }
    if (f.why != SW_UNAVAIL_NONE || isnan(v)) {
        *out = sw_value_unavailable(f.why != SW_UNAVAIL_NONE ? f.why : SW_UNAVAIL_UNDEFINED);
        return -1;
    }
    out->v = v;
    out->prov = SW_PROV_DERIVED;
    out->why = SW_UNAVAIL_NONE;
    out->ratio = f.ratio;
    return 0;
}

/* ---- setup ---------------------------------------------------------------- */

void sw_counters_permission_hint(int paranoid, char *buf, size_t n)
{
    if (paranoid == -99)
        snprintf(buf, n, "permission denied; /proc/sys/kernel/perf_event_paranoid is unreadable: "
                         "counting one's own threads in user space needs it at 2 or lower, or CAP_PERFMON");
    else
        snprintf(buf, n, "permission denied: kernel.perf_event_paranoid is %d; counting one's own "
                         "threads in user space needs 2 or lower (sysctl -w kernel.perf_event_paranoid=2) "
                         "or CAP_PERFMON", paranoid);
}

static int read_paranoid(void)
{
    FILE *f = fopen("/proc/sys/kernel/perf_event_paranoid", "r");
    int v = -99;
    if (f) {
        if (fscanf(f, "%d", &v) != 1)
            v = -99;
        fclose(f);
    }
    return v;
}

/* A hardware (core) PMU registered with the kernel: x86 "cpu" (or hybrid
 * cpu_core/cpu_atom), Arm "armv8_*"/"armv9_*"/"arm_*". VMs without a
 * virtual PMU have only software, tracepoint, breakpoint... */
static int detect_core_pmu(void)
{
    DIR *d = opendir("/sys/bus/event_source/devices");
    if (!d)
        return 0;
    struct dirent *e;
    int found = 0;
    while (!found && (e = readdir(d)))
        found = !strcmp(e->d_name, "cpu") || !strncmp(e->d_name, "cpu_", 4) ||
                !strncmp(e->d_name, "armv8", 5) || !strncmp(e->d_name, "armv9", 5) ||
                !strncmp(e->d_name, "arm_", 4);
    closedir(d);
    return found;
}

/* "GenuineIntel family 6 model 106" or "Arm implementer 0x41 part 0xd49". */
static void describe_cpu(char *buf, size_t n)
{
    FILE *f = fopen("/proc/cpuinfo", "r");
    char line[512], vendor[64] = "", family[32] = "", model[32] = "", impl[32] = "", part[32] = "";
    snprintf(buf, n, "unknown CPU");
    if (!f)
        return;
    while (fgets(line, sizeof line, f)) {
        char *colon = strchr(line, ':');
        if (!colon)
            continue;
        char *val = trim(colon + 1);
        *colon = '\0';
        char *key = trim(line);
        if (!strcmp(key, "vendor_id") && !vendor[0])
            snprintf(vendor, sizeof vendor, "%s", val);
        else if (!strcmp(key, "cpu family") && !family[0])
            snprintf(family, sizeof family, "%s", val);
        else if (!strcmp(key, "model") && !model[0])
            snprintf(model, sizeof model, "%s", val);
        else if (!strcmp(key, "CPU implementer") && !impl[0])
            snprintf(impl, sizeof impl, "%s", val);
        else if (!strcmp(key, "CPU part") && !part[0])
            snprintf(part, sizeof part, "%s", val);
    }
    fclose(f);
    if (vendor[0])
        snprintf(buf, n, "%s family %s model %s", vendor, family, model);
    else if (impl[0])
        snprintf(buf, n, "Arm implementer %s part %s", impl, part);
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Calls fn for each *.events file of dir in name order; stops at fn != 0. */
static int for_each_set(const char *dir, int (*fn)(const char *path, void *arg), void *arg,
                        sw_error *err)
{
    DIR *d = opendir(dir);
    if (!d)
        return sw_error_set(err, "cannot open event-set directory '%s': %s", dir, strerror(errno));
    char *names[256];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < (int)SW_ARRAY_LEN(names)) {
        size_t len = strlen(e->d_name);
        if (len > 7 && !strcmp(e->d_name + len - 7, ".events") && e->d_name[0] != '.')
            names[n++] = strdup(e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], cmp_str);
    int rc = 0;
    for (int i = 0; i < n; i++) {
        char path[PATH_MAX];
        if (rc == 0 && names[i]) {
            snprintf(path, sizeof path, "%s/%s", dir, names[i]);
            rc = fn(path, arg);
        }
        free(names[i]);
    }
    return rc;
}

typedef struct auto_pick {
    const char *present;        /* space-separated PMU names libpfm4 detects */
    sw_event_set *set;
    sw_error *err;
    int failed;
} auto_pick;

static int word_in(const char *word, const char *list)
{
    size_t wl = strlen(word);
    for (const char *p = list; *p;) {
        while (*p == ' ')
            p++;
        size_t l = strcspn(p, " ");
        if (l == wl && !strncmp(p, word, l))
            return 1;
        p += l;
    }
    return 0;
}

static int try_auto(const char *path, void *arg)
{
    auto_pick *a = arg;
    sw_event_set set;
    if (sw_event_set_load(&set, path, a->err)) {
        a->failed = 1;
        return 1;
    }
    if (!set.pmus[0])
        return 0;
    char pmus[256];
    snprintf(pmus, sizeof pmus, "%s", set.pmus);
    for (char *tok = strtok(pmus, " \t"); tok; tok = strtok(NULL, " \t"))
        if (word_in(tok, a->present)) {
            *a->set = set;
            return 1;
        }
    return 0;
}

typedef struct role_lookup {
    const char *name;
    char role[32];
} role_lookup;

static int find_role_of(const char *path, void *arg)
{
    role_lookup *r = arg;
    sw_event_set set;
    if (sw_event_set_load(&set, path, NULL))
        return 0;
    for (int i = 0; i < set.n_events; i++)
        if (!strcmp(set.events[i].name, r->name)) {
            snprintf(r->role, sizeof r->role, "%s", set.events[i].role);
            return 1;
        }
    return 0;
}

/* --counters EVENT[=role],EVENT...: roles not given are taken from the
 * shipped sets that name the same event (cycles, task-clock, ...). */
static int parse_event_list(sw_event_set *set, const char *spec, const char *dir, sw_error *err)
{
    memset(set, 0, sizeof *set);
    snprintf(set->name, sizeof set->name, "custom");
    snprintf(set->source, sizeof set->source, "--counters %s", spec);
    snprintf(set->short_desc, sizeof set->short_desc, "events given on the command line");
    char buf[1024];
    if (copy_field(buf, sizeof buf, spec))
        return sw_error_usage(err, "--counters: list too long");
    /* strsep, not strtok: "a,,b" is an empty name, not two events. */
    char *rest = buf;
    for (char *tok; (tok = strsep(&rest, ",")) != NULL;) {
        tok = trim(tok);
        if (!*tok)
            return sw_error_usage(err, "--counters '%s': empty event name", spec);
        if (set->n_events == SW_COUNTERS_MAX)
            return sw_error_usage(err, "--counters: more than %d events", SW_COUNTERS_MAX);
        sw_counter_event *e = &set->events[set->n_events];
        char *eq = strchr(tok, '=');
        if (eq) {
            *eq = '\0';
            char *role = trim(eq + 1);
            if (!is_known_role(role))
                return sw_error_usage(err, "--counters: event '%s': unknown role '%s'", tok, role);
            if (sw_event_set_find_role(set, role) >= 0)
                return sw_error_usage(err, "--counters: role '%s' given twice", role);
            snprintf(e->role, sizeof e->role, "%s", role);
        } else if (dir) {
            role_lookup r = { .name = tok };
            for_each_set(dir, find_role_of, &r, NULL);
            if (r.role[0] && sw_event_set_find_role(set, r.role) < 0)
                snprintf(e->role, sizeof e->role, "%s", r.role);
        }
        if (copy_field(e->name, sizeof e->name, trim(tok)))
            return sw_error_usage(err, "--counters: event name too long: '%s'", tok);
        set->n_events++;
    }
    if (set->n_events == 0)
        return sw_error_usage(err, "--counters '%s': no events", spec);
    return 0;
}

/* Opens a group here and closes it again, so each event's verdict is
 * known (and described) before any worker thread starts. */
static void probe(sw_counters *ctx)
{
    sw_counter_group g;
    if (ctx->backend->open(ctx, &g, NULL) != 0)
        return;
    for (int i = 0; i < ctx->set.n_events; i++) {
        sw_counter_event *e = &ctx->set.events[i];
        if (e->why != SW_UNAVAIL_NONE)
            continue;     /* not encodable: the detail is libpfm4's */
        e->why = g.why[i];
        e->err_no = g.err_no[i];
        const char *ename = e->err_no ? strerrorname_np(e->err_no) : NULL;
        switch (e->why) {
        case SW_UNAVAIL_NONE:
        case SW_UNAVAIL_NOT_ENCODABLE:
            break;
        case SW_UNAVAIL_NO_PMU:
            snprintf(e->detail, sizeof e->detail,
                     "%s: this kernel exposes no hardware PMU (no 'cpu' under "
                     "/sys/bus/event_source/devices), as in most VMs", ename ? ename : "ENOENT");
            break;
        case SW_UNAVAIL_NOT_SUPPORTED:
            snprintf(e->detail, sizeof e->detail, "%s: not supported by this CPU/VM",
                     ename ? ename : "ENOENT");
            break;
        case SW_UNAVAIL_NO_PERMISSION:
            sw_counters_permission_hint(ctx->paranoid, e->detail, sizeof e->detail);
            break;
        default:
            snprintf(e->detail, sizeof e->detail, "perf_event_open: %s (%s)%s",
                     ename ? ename : "?", e->err_no ? strerror(e->err_no) : "",
                     e->err_no == EINVAL ? "; the group may need more counters than the PMU has" : "");
            break;
        }
    }
    ctx->backend->close(&g);
}

static int opened_count(const sw_counters *ctx)
{
    int n = 0;
    for (int i = 0; i < ctx->set.n_events; i++)
        n += ctx->set.events[i].why == SW_UNAVAIL_NONE;
    return n;
}

int sw_counters_setup(sw_counters *ctx, const char *spec, const char *events_dir, sw_error *err)
{
    memset(ctx, 0, sizeof *ctx);
    ctx->paranoid = read_paranoid();
    ctx->have_core_pmu = detect_core_pmu();
    if (!spec || !*spec)
        spec = "auto";
    if (copy_field(ctx->spec, sizeof ctx->spec, spec))
        return sw_error_usage(err, "--counters: value too long");
    ctx->backend = &sw_counters_backend_none;
    if (!strcmp(spec, "none")) {
        snprintf(ctx->set.name, sizeof ctx->set.name, "none");
        snprintf(ctx->choice, sizeof ctx->choice, "counters off (--counters none)");
        return 0;
    }

    char dir[PATH_MAX];
    int have_dir = 0;
    if (events_dir) {
        snprintf(dir, sizeof dir, "%s", events_dir);
        have_dir = 1;
    } else {
        have_dir = sw_counters_events_dir(dir, sizeof dir, strcmp(spec, "auto") ? NULL : err) == 0;
    }
    int is_auto = !strcmp(spec, "auto"), adhoc = 0;
    size_t slen = strlen(spec);
    if (is_auto) {
        if (!have_dir)
            return -1;
        char present[512], cpu[256];
        sw_counters_perf_present_pmus(present, sizeof present);
        describe_cpu(cpu, sizeof cpu);
        auto_pick a = { .present = present, .set = &ctx->set, .err = err };
        int found = for_each_set(dir, try_auto, &a, err);
        if (found < 0 || a.failed)
            return -1;
        if (found) {
            snprintf(ctx->choice, sizeof ctx->choice, "auto: %s, libpfm4 PMU '%s' -> set '%s'", cpu,
                     present, ctx->set.name);
        } else {
            char path[PATH_MAX + 16];
            snprintf(path, sizeof path, "%s/generic.events", dir);
            if (sw_event_set_load(&ctx->set, path, err))
                return -1;
            snprintf(ctx->choice, sizeof ctx->choice,
                     "auto: no event set for %s (libpfm4 detects %s) -> set 'generic'", cpu,
                     present[0] ? present : "no hardware PMU");
        }
    } else if (strchr(spec, '/') || (slen > 7 && !strcmp(spec + slen - 7, ".events"))) {
        if (sw_event_set_load(&ctx->set, spec, err))
            return -1;
        snprintf(ctx->choice, sizeof ctx->choice, "set file given (--counters %s)", spec);
    } else {
        char path[PATH_MAX + 80];
        struct stat st;
        snprintf(path, sizeof path, "%s/%s.events", dir, spec);
        if (have_dir && !strchr(spec, ',') && stat(path, &st) == 0) {
            if (sw_event_set_load(&ctx->set, path, err))
                return -1;
            snprintf(ctx->choice, sizeof ctx->choice, "set given (--counters %s)", spec);
        } else {
            if (parse_event_list(&ctx->set, spec, have_dir ? dir : NULL, err))
                return -1;
            adhoc = 1;
            snprintf(ctx->choice, sizeof ctx->choice, "events given (--counters %s)", spec);
        }
    }

    ctx->backend = &sw_counters_backend_perf;
    if (ctx->backend->prepare(ctx, err))
        return -1;
    /* A set file may name events of other CPUs (they read unavailable); an
     * event typed on the command line that libpfm4 cannot encode here is a
     * mistake, said before anything runs. */
    for (int i = 0; adhoc && i < ctx->set.n_events; i++) {
        const sw_counter_event *e = &ctx->set.events[i];
        if (e->why == SW_UNAVAIL_NOT_ENCODABLE)
            return sw_error_usage(err, "--counters: event '%s' is not an event of this machine (%s)", e->name,
                                  e->detail);
    }
    probe(ctx);
    if (is_auto && opened_count(ctx) == 0) {
        /* Said aloud: which set was tried and the first reason. */
        const sw_counter_event *e = &ctx->set.events[0];
        size_t used = strlen(ctx->choice);
        snprintf(ctx->choice + used, sizeof ctx->choice - used,
                 "; nothing in it opens here (%s: unavailable:%s%s%s) -> counters none", e->name,
                 sw_unavail_name(e->why), e->detail[0] ? ", " : "", e->detail);
        ctx->backend = &sw_counters_backend_none;
    }
    return 0;
}

/* ---- per-thread groups ---------------------------------------------------- */

int sw_counters_open(const sw_counters *ctx, sw_counter_group *g, sw_error *err)
{
    return ctx->backend->open(ctx, g, err);
}

int sw_counters_enable(sw_counter_group *g, sw_error *err)
{
    return g->ctx->backend->enable(g, err);
}

int sw_counters_disable(sw_counter_group *g, sw_error *err)
{
    return g->ctx->backend->disable(g, err);
}

int sw_counters_read(sw_counter_group *g, sw_counter_sample *out, sw_error *err)
{
    return g->ctx->backend->read(g, out, err);
}

void sw_counters_close(sw_counter_group *g)
{
    if (g && g->ctx)
        g->ctx->backend->close(g);
}

/* ---- description ---------------------------------------------------------- */

static void append(char *buf, size_t n, size_t *len, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void append(char *buf, size_t n, size_t *len, const char *fmt, ...)
{
    if (*len + 1 >= n)
        return;
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(buf + *len, n - *len, fmt, ap);
    va_end(ap);
    if (w > 0)
        *len = SW_MIN(*len + (size_t)w, n - 1);
}

size_t sw_counters_describe(const sw_counters *ctx, const sw_counter_group *g, char *buf, size_t n)
{
    size_t len = 0;
    if (n == 0)
        return 0;
    buf[0] = '\0';
    append(buf, n, &len, "counters: set '%s' (%s), backend %s; %s\n", ctx->set.name,
           ctx->set.source[0] ? ctx->set.source : "no events", ctx->backend->name, ctx->choice);
    for (int i = 0; i < ctx->set.n_events; i++) {
        const sw_counter_event *e = &ctx->set.events[i];
        sw_unavail why = g ? g->why[i] : e->why;
        int err_no = g ? g->err_no[i] : e->err_no;
        append(buf, n, &len, "  %-16s %-36s ", e->role[0] ? e->role : "-", e->name);
        if (why == SW_UNAVAIL_NONE) {
            int leader = g ? (g->fd[i] >= 0 && g->fd[i] == g->leader) : 0;
            append(buf, n, &len, "opened%s  %s\n", leader ? " (leader)" : "",
                   e->encoded[0] ? e->encoded : "");
            continue;
        }
        append(buf, n, &len, "unavailable:%s", sw_unavail_name(why));
        if (g && why != e->why) {
            if (why == SW_UNAVAIL_NO_PERMISSION) {
                char hint[400];
                sw_counters_permission_hint(ctx->paranoid, hint, sizeof hint);
                append(buf, n, &len, "  %s\n", hint);
            } else {
                append(buf, n, &len, "  %s\n", err_no ? strerror(err_no) : "");
            }
        } else {
            append(buf, n, &len, "  %s\n", e->detail);
        }
    }
    return len;
}
