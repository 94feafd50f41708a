/*
 * A host probe as JSON (sw_probe.h): the record's host.probe object, read
 * back field by field with the type of each checked, and the probe saved
 * per host in the configuration folder. Measuring is sw_probe.c.
 */
#include "sw_probe.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
