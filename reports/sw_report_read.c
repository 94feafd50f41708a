/*
 * The report's reader (sw_report_int.h): result records, each line's fields
 * checked against their types before they are read, rounds of a cell
 * pooled, the builds the records come from, and the trust verdicts of
 * rounds (drifted host speed, contended cells).
 */
#include "sw_report_int.h"

#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <math.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sw_build_info.h"
#include "sw_hostload.h"
#include "sw_image.h"
#include "sw_record.h"
#include "sw_json.h"
#include "sw_report_extra.h"
#include "sw_report_hosts.h"
#include "sw_stats.h"
#include "sw_variants.h"

/* A breakdown figure: a number with a sibling "<key>_provenance", an object
 * {"s"|"value"|"seconds": x, "provenance": p}, or an "unavailable:..." string. */
static void read_val(json_t *bd, const char *key, rp_val *out)
{
    memset(out, 0, sizeof *out);
    snprintf(out->prov, sizeof out->prov, "unavailable:no-calibration");
    if (!json_is_object(bd))
        return;
    /* harness/sw_breakdown.h writes {"cumulative": {"busy": {"s", "prov"}, ...}, "per_thread": ...} */
    if (json_is_object(json_object_get(bd, "cumulative")))
        bd = json_object_get(bd, "cumulative");
    char k_s[64], k_p[64];
    snprintf(k_s, sizeof k_s, "%s_s", key);
    snprintf(k_p, sizeof k_p, "%s_provenance", key);
    json_t *v = json_object_get(bd, key);
    if (!v)
        v = json_object_get(bd, k_s);
    if (json_is_number(v)) {
        out->have = 1;
        out->v = json_number_value(v);
        const char *p = sw_json_str(bd, k_p);
        snprintf(out->prov, sizeof out->prov, "%s", *p ? p : (*sw_json_str(bd, "provenance") ? sw_json_str(bd, "provenance") : "measured"));
    } else if (json_is_object(v)) {
        json_t *x = json_object_get(v, "s");
        if (!x)
            x = json_object_get(v, "value");
        if (!x)
            x = json_object_get(v, "seconds");
        const char *p = sw_json_str(v, "prov");
        if (!*p)
            p = sw_json_str(v, "provenance");
        if (json_is_number(x)) {
            out->have = 1;
            out->v = json_number_value(x);
            snprintf(out->prov, sizeof out->prov, "%s%s", *p ? p : "measured",
                     json_is_true(json_object_get(v, "clamped")) ? " (clamped at 0)" : "");
        } else if (*p) {
            snprintf(out->prov, sizeof out->prov, "%s", p);
        }
    } else if (json_is_string(v)) {
        snprintf(out->prov, sizeof out->prov, "%s", json_string_value(v));
    }
    if (out->have && !isfinite(out->v)) {
        out->have = 0;
        snprintf(out->prov, sizeof out->prov, "unavailable:not-finite");
    }
}

static int variant_index(const char *v)
{
    for (int i = 0; i < SW_VAR_COUNT; i++)
        if (!strcmp(v, sw_variant_names[i]))
            return i;
    return SW_VAR_COUNT;
}

static int uses_chunk(const char *v)
{
    return !strcmp(v, "old") || !strcmp(v, "old-nosteal");
}

static int uses_steal(const char *v)
{
    return !strcmp(v, "new") || !strcmp(v, "new-noprofile") || !strcmp(v, "new-serialpart");
}

static void round_free(rp_round *rd)
{
    free(rd->frames);
    free(rd->comp);
    rd->frames = rd->comp = NULL;
}

/* The per-round part of a parsed record: its stats as parse_record read
 * them, plus the frame times and per-thread composite seconds to pool. */
static int fill_round(json_t *j, const rp_rec *r, rp_round *rd)
{
    memset(rd, 0, sizeof *rd);
    json_t *rv = json_object_get(j, "round");
    rd->round = json_is_integer(rv) && json_integer_value(rv) >= 1 && json_integer_value(rv) <= 1000000
                    ? (int)json_integer_value(rv) : 1;
    rd->ok = r->ok;
    snprintf(rd->reason, sizeof rd->reason, "%s", r->reason);
    rd->speed_before = rd->speed_after = NAN;
    if (!r->ok)
        return 0;
    RP_COPY_STATS(rd, r);
    rd->contended = json_is_true(json_object_get(j, "contended"));
    snprintf(rd->busy_why, sizeof rd->busy_why, "%s", sw_json_str(json_object_get(j, "host_load"), "why"));
    json_t *hs = json_object_get(j, "host_speed");
    rd->speed_before = sw_json_num(json_object_get(hs, "before"), "v");
    rd->speed_after = sw_json_num(json_object_get(hs, "after"), "v");
    json_t *fa = json_object_get(json_object_get(j, "result"), "frame_ms_all");
    size_t n = json_array_size(fa), i;
    json_t *v;
    if (n > 0) {
        rd->frames = malloc(n * sizeof *rd->frames);
        if (!rd->frames)
            return -1;
        json_array_foreach(fa, i, v) {
            if (!json_is_number(v) || !isfinite(json_number_value(v))) {
                free(rd->frames);   /* not a usable list: pool from the round's stats instead */
                rd->frames = NULL;
                break;
            }
            rd->frames[i] = json_number_value(v);
        }
        rd->nframes = rd->frames ? (int)n : 0;
    }
    json_t *th = json_object_get(j, "threads");
    size_t nt = json_array_size(th);
    if (nt > 0) {
        rd->comp = malloc(nt * sizeof *rd->comp);
        if (!rd->comp) {
            round_free(rd);
            return -1;
        }
        json_array_foreach(th, i, v)
            rd->comp[i] = sw_json_num(json_object_get(json_object_get(v, "phases"), "composite"), "total_s");
        rd->ncomp = (int)nt;
    }
    return 0;
}

/* ---- checking a record's fields before reading them ---------------------------- */

/* The fields the tables read, by dotted path, with the type they must have
 * where present (absent ones are parse_record's business: most are
 * optional). A wrong type would otherwise read as missing (sw_json_num() gives NaN,
 * sw_json_str() "") and the record vanish with a vague reason, or worse count as
 * 0. Times are numbers that are finite and >= 0. */
typedef enum { RF_STR, RF_INT, RF_NUM, RF_TIME, RF_OBJ, RF_ARR, RF_BOOL, RF_NUM_OR_STR } rf_type;

static const struct {
    const char *path;
    rf_type type;
} rec_fields[] = {
    { "cell", RF_STR }, { "kind", RF_STR }, { "status", RF_STR }, { "reason", RF_STR }, { "image", RF_STR },
    { "matrix", RF_STR }, { "round", RF_INT }, { "config", RF_OBJ }, { "config.dataset", RF_STR },
    { "config.variant", RF_STR }, { "config.threads", RF_INT }, { "config.chunk", RF_INT },
    { "config.steal_chunk", RF_INT }, { "config.frames", RF_INT }, { "config.step_deg", RF_NUM },
    { "config.view", RF_STR }, { "config.image_w", RF_INT }, { "config.image_h", RF_INT },
    { "config.chunk_source", RF_STR }, { "config.oversubscribed", RF_BOOL }, { "config.machine", RF_STR },
    { "config.effects", RF_OBJ }, { "result", RF_OBJ }, { "result.image_checksum", RF_STR },
    { "result.frame_ms", RF_OBJ }, { "result.frame_ms.median", RF_TIME }, { "result.frame_ms.p25", RF_TIME },
    { "result.frame_ms.p75", RF_TIME }, { "result.frame_ms.n", RF_INT }, { "result.frame_ms_all", RF_ARR },
    { "threads", RF_ARR }, { "breakdown", RF_OBJ }, { "stream", RF_OBJ },
    { "stream.bytes_per_frame", RF_NUM_OR_STR }, { "stream.bandwidth_gbps", RF_NUM_OR_STR },
    { "sim", RF_OBJ }, { "sim.machine", RF_STR }, { "sim.cache_size", RF_INT }, { "sim.line", RF_INT },
    { "sim.assoc", RF_INT }, { "sim.override", RF_OBJ }, { "sim.total", RF_OBJ }, { "sim.time_s", RF_OBJ },
    { "sim.time_s.busy", RF_TIME }, { "sim.time_s.stall", RF_TIME }, { "sim.sweep", RF_ARR }, { "host", RF_OBJ },
};

static const char *rf_name(rf_type t)
{
    static const char *const names[] = { "a string", "an integer", "a number", "a time in seconds or ms (a number >= 0)",
                                         "an object", "an array", "true or false", "a number or an \"unavailable:...\" string" };
    return names[t];
}

static const char *json_kind(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "an object";
    case JSON_ARRAY: return "an array";
    case JSON_STRING: return "a string";
    case JSON_INTEGER: return "an integer";
    case JSON_REAL: return "a number";
    case JSON_TRUE: case JSON_FALSE: return "a boolean";
    case JSON_NULL: return "null";
    }
    return "something else";
}

/* 0 when v may stand at `path` as type t, else -1 with why naming it. */
static int rf_check(const json_t *v, const char *path, rf_type t, char *why, size_t nwhy)
{
    int ok;
    switch (t) {
    case RF_STR: ok = json_is_string(v); break;
    case RF_INT: ok = json_is_integer(v); break;
    case RF_NUM: ok = json_is_number(v) && isfinite(json_number_value(v)); break;
    case RF_TIME: ok = json_is_number(v); break;
    case RF_OBJ: ok = json_is_object(v); break;
    case RF_ARR: ok = json_is_array(v); break;
    case RF_BOOL: ok = json_is_boolean(v); break;
    default: ok = json_is_number(v) || json_is_string(v); break;
    }
    if (!ok) {
        snprintf(why, nwhy, "field '%s' is %s, expected %s", path, json_kind(v), rf_name(t));
        return -1;
    }
    if (t == RF_TIME && !(json_number_value(v) >= 0 && isfinite(json_number_value(v)))) {
        snprintf(why, nwhy, "field '%s' = %g: a time cannot be negative or not finite", path,
                 json_number_value(v));
        return -1;
    }
    return 0;
}

static int check_fields(json_t *j, char *why, size_t nwhy)
{
    for (size_t i = 0; i < SW_ARRAY_LEN(rec_fields); i++) {
        const char *path = rec_fields[i].path;
        json_t *v = j;
        char key[64];
        for (const char *p = path; v && *p;) {
            size_t n = strcspn(p, ".");
            snprintf(key, sizeof key, "%.*s", (int)n, p);
            v = json_is_object(v) ? json_object_get(v, key) : NULL;
            p += n + (p[n] == '.');
        }
        if (v && rf_check(v, path, rec_fields[i].type, why, nwhy) != 0)
            return -1;
    }
    /* the lists: frame times, and per thread its phases' times and waits */
    size_t i, k;
    json_t *v, *t;
    char path[128];
    json_array_foreach(json_object_get(json_object_get(j, "result"), "frame_ms_all"), i, v) {
        snprintf(path, sizeof path, "result.frame_ms_all[%zu]", i);
        if (rf_check(v, path, RF_TIME, why, nwhy) != 0)
            return -1;
    }
    json_array_foreach(json_object_get(j, "threads"), i, t) {
        snprintf(path, sizeof path, "threads[%zu]", i);
        if (rf_check(t, path, RF_OBJ, why, nwhy) != 0)
            return -1;
        json_t *idle = json_object_get(t, "idle_s"), *ph = json_object_get(t, "phases");
        snprintf(path, sizeof path, "threads[%zu].idle_s", i);
        if (idle && rf_check(idle, path, RF_TIME, why, nwhy) != 0)
            return -1;
        snprintf(path, sizeof path, "threads[%zu].phases", i);
        if (ph && rf_check(ph, path, RF_OBJ, why, nwhy) != 0)
            return -1;
        const char *pk;
        json_t *pv;
        json_object_foreach(ph, pk, pv) {
            snprintf(path, sizeof path, "threads[%zu].phases.%.40s", i, pk);
            if (rf_check(pv, path, RF_OBJ, why, nwhy) != 0)
                return -1;
            json_t *tot = json_object_get(pv, "total_s"), *w = json_object_get(pv, "wait_s");
            snprintf(path, sizeof path, "threads[%zu].phases.%.40s.total_s", i, pk);
            if (tot && rf_check(tot, path, RF_TIME, why, nwhy) != 0)
                return -1;
            snprintf(path, sizeof path, "threads[%zu].phases.%.40s.wait_s", i, pk);
            if (w && rf_check(w, path, RF_OBJ, why, nwhy) != 0)
                return -1;
            for (k = 0; k < K_IDLE; k++) {
                json_t *x = json_object_get(w, sw_schema_waits[k]);
                snprintf(path, sizeof path, "threads[%zu].phases.%.40s.wait_s.%s", i, pk, sw_schema_waits[k]);
                if (x && rf_check(x, path, RF_TIME, why, nwhy) != 0)
                    return -1;
            }
        }
    }
    return 0;
}

static int parse_record(json_t *j, const char *dir, rp_rec *r, char *why, size_t nwhy)
{
    memset(r, 0, sizeof *r);
    r->ws_knee = NAN;
    r->sim_data = r->sim_diff = NAN;
    const char *img = sw_json_str(j, "image");
    if (*img)
        snprintf(r->image, sizeof r->image, "%s%s%s", img[0] == '/' ? "" : dir, img[0] == '/' ? "" : "/", img);
    snprintf(r->checksum, sizeof r->checksum, "%s", sw_json_str(json_object_get(j, "result"), "image_checksum"));
    json_t *cfg = json_object_get(j, "config");
    if (!json_is_object(cfg)) {
        snprintf(why, nwhy, "no \"config\" object");
        return -1;
    }
    snprintf(r->cell, sizeof r->cell, "%s", sw_json_str(j, "cell"));
    snprintf(r->dataset, sizeof r->dataset, "%s", sw_json_str(cfg, "dataset"));
    snprintf(r->variant, sizeof r->variant, "%s", sw_json_str(cfg, "variant"));
    {
        /* records of one dataset render the same last frame only when these
         * agree (a matrix of 60 frames and one of 12 end on other views) */
        json_t *fx = json_object_get(cfg, "effects");
        char *ej = fx ? json_dumps(fx, JSON_COMPACT | JSON_SORT_KEYS) : NULL;
        snprintf(r->frame_key, sizeof r->frame_key, "%lld frames, %g deg steps from %s, %lldx%lld%s%.80s",
                 (long long)json_integer_value(json_object_get(cfg, "frames")), sw_json_num(cfg, "step_deg"), sw_json_str(cfg, "view"),
                 (long long)json_integer_value(json_object_get(cfg, "image_w")),
                 (long long)json_integer_value(json_object_get(cfg, "image_h")), ej ? ", " : "", ej ? ej : "");
        free(ej);
    }
    r->threads = (int)json_integer_value(json_object_get(cfg, "threads"));
    r->chunk = (int)json_integer_value(json_object_get(cfg, "chunk"));
    r->steal = (int)json_integer_value(json_object_get(cfg, "steal_chunk"));
    r->oversub = json_is_true(json_object_get(cfg, "oversubscribed"));
    r->vindex = variant_index(r->variant);
    if (strcmp(sw_json_str(j, "kind"), "simulated"))
        snprintf(r->host, sizeof r->host, "%s", sw_rhosts_name(json_object_get(j, "host")));
    if (!r->dataset[0] || !r->variant[0] || r->threads < 1) {
        snprintf(why, nwhy, "config lacks dataset, variant or threads");
        return -1;
    }
    int given = !strcmp(sw_json_str(cfg, "chunk_source"), "given");
    if (!strcmp(sw_json_str(j, "kind"), "simulated")) {
        /* the simulator reports the chunk it used as given; simulated rows
         * are told apart by machine and geometry, which go in the dataset
         * name so the native tables and plots draw them apart */
        r->sim = 1;
        given = 0;
        snprintf(r->matrix, sizeof r->matrix, "%s", sw_json_str(j, "matrix"));
        json_t *sim = json_object_get(j, "sim");
        snprintf(r->base_dataset, sizeof r->base_dataset, "%s", r->dataset);
        snprintf(r->machine, sizeof r->machine, "%s", *sw_json_str(sim, "machine") ? sw_json_str(sim, "machine") : sw_json_str(cfg, "machine"));
        if (!r->machine[0]) {
            snprintf(why, nwhy, "simulated record without sim.machine or config.machine");
            return -1;
        }
        r->cache = (uint64_t)json_integer_value(json_object_get(sim, "cache_size"));
        r->line = (unsigned)json_integer_value(json_object_get(sim, "line"));
        r->assoc = (unsigned)json_integer_value(json_object_get(sim, "assoc"));
        json_t *ov = json_object_get(sim, "override");
        char geo[128] = "";
        if (json_integer_value(json_object_get(ov, "cache_size")))
            snprintf(geo + strlen(geo), sizeof geo - strlen(geo), ", %llu KB cache",
                     (unsigned long long)(r->cache / 1024));
        if (json_integer_value(json_object_get(ov, "line")))
            snprintf(geo + strlen(geo), sizeof geo - strlen(geo), ", %u B lines", r->line);
        if (json_integer_value(json_object_get(ov, "assoc")))
            snprintf(geo + strlen(geo), sizeof geo - strlen(geo), ", %u-way", r->assoc);
        snprintf(r->dataset, sizeof r->dataset, "%.120s on %.60s%s (simulated)", r->base_dataset, r->machine, geo);
        r->sim_frames = (int)json_integer_value(json_object_get(cfg, "frames"));
        if (r->sim_frames < 1)
            r->sim_frames = 1;
        json_t *tot = json_object_get(sim, "total");
        r->refs = sw_json_num(tot, "refs");
        r->misses = sw_json_num(tot, "misses");
        r->upgrades = sw_json_num(tot, "upgrades");
        for (int k = 0; k < SW_RSIM_KINDS; k++)
            r->kind[k] = sw_json_num(tot, sw_schema_misses[k]);
        size_t i;
        json_t *v;
        r->ws_knee = sw_json_num(json_object_get(sim, "working_set"), "bytes");
        json_array_foreach(json_object_get(sim, "sweep"), i, v) {
            if (r->nsweep == SW_RSIM_SWEEP)
                break;
            r->sw_size[r->nsweep] = sw_json_num(v, "cache_size");
            /* the steady frames' curve when the record splits the first frames off */
            json_t *sd = json_object_get(v, "steady");
            r->sw_rate[r->nsweep] = sw_json_num(sd, "frames") > 0 ? sw_json_num(sd, "miss_rate") : sw_json_num(v, "miss_rate");
            if (isfinite(r->sw_size[r->nsweep]) && isfinite(r->sw_rate[r->nsweep]))
                r->nsweep++;
        }
    }
    if (given && uses_chunk(r->variant))
        snprintf(r->label, sizeof r->label, "%s chunk=%d", r->variant, r->chunk);
    else if (given && uses_steal(r->variant))
        snprintf(r->label, sizeof r->label, "%s steal=%d", r->variant, r->steal);
    else
        snprintf(r->label, sizeof r->label, "%s", r->variant);
    const char *status = sw_json_str(j, "status");
    if (!strcmp(status, "failed")) {
        snprintf(r->reason, sizeof r->reason, "%s", sw_json_str(j, "reason"));
        return 0;
    }
    json_t *fm = json_object_get(json_object_get(j, "result"), "frame_ms");
    r->med = sw_json_num(fm, "median");
    r->p25 = sw_json_num(fm, "p25");
    r->p75 = sw_json_num(fm, "p75");
    r->frames_timed = (int)json_integer_value(json_object_get(fm, "n"));
    if (!isfinite(r->med)) {
        snprintf(why, nwhy, "no result.frame_ms.median");
        return -1;
    }
    r->ok = 1;
    json_t *stream = json_object_get(j, "stream");
    r->stream_bytes = sw_json_num(stream, "bytes_per_frame");
    r->bw_gbps = sw_json_num(stream, "bandwidth_gbps");
    if (!stream)
        snprintf(r->bw_reason, sizeof r->bw_reason, "unavailable:no-stream-record");
    else if (!isfinite(r->bw_gbps) || r->bw_gbps <= 0)
        snprintf(r->bw_reason, sizeof r->bw_reason, "%s",
                 *sw_json_str(stream, "bandwidth_gbps") ? sw_json_str(stream, "bandwidth_gbps") : "unavailable:no-bandwidth");
    json_t *th = json_object_get(j, "threads");
    size_t i;
    json_t *t;
    double sum_c = 0, max_c = 0;
    int nt = 0;
    json_array_foreach(th, i, t) {
        json_t *ph = json_object_get(t, "phases");
        const char *pk;
        json_t *pv;
        json_object_foreach(ph, pk, pv) {
            double tot = sw_json_num(pv, "total_s");
            if (isfinite(tot))
                r->total_s += tot;
            json_t *w = json_object_get(pv, "wait_s");
            for (int k = 0; k < K_IDLE; k++) {
                double x = sw_json_num(w, sw_schema_waits[k]);
                if (isfinite(x))
                    r->sync_s[k] += x;
            }
        }
        double idle = sw_json_num(t, "idle_s");
        if (isfinite(idle)) {
            r->sync_s[K_IDLE] += idle;
            r->total_s += idle;
        }
        double c = sw_json_num(json_object_get(ph, "composite"), "total_s");
        if (isfinite(c)) {
            sum_c += c;
            max_c = SW_MAX(max_c, c);
            nt++;
        }
    }
    r->imbalance = nt && sum_c > 0 ? max_c / (sum_c / nt) : NAN;
    json_t *bd = json_object_get(j, "breakdown");
    read_val(bd, "busy", &r->busy);
    read_val(bd, "memory", &r->memory);
    if (r->sim) {
        json_t *ts = json_object_get(json_object_get(j, "sim"), "time_s");
        double b = sw_json_num(ts, "busy"), m = sw_json_num(ts, "stall");
        if (isfinite(b) && isfinite(m)) {
            r->busy = (rp_val){ 1, b, "simulated" };
            r->memory = (rp_val){ 1, m, "simulated" };
        }
        r->sim_data = sw_json_num(ts, "data");
        r->sim_diff = sw_json_num(ts, "diff");
        if (!isfinite(r->refs) || !isfinite(r->misses)) {
            snprintf(why, nwhy, "simulated record without sim.total.refs and misses");
            return -1;
        }
    }
    return 0;
}

static int same_key(const rp_rec *a, const rp_rec *b)
{
    if (strcmp(a->host, b->host))
        return 0;                       /* the same cell on two hosts is two rows */
    if (a->cell[0] && b->cell[0])
        return !strcmp(a->cell, b->cell);
    return !strcmp(a->dataset, b->dataset) && !strcmp(a->label, b->label) && a->threads == b->threads;
}

static void warn(sw_report_summary *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void warn(sw_report_summary *s, const char *fmt, ...)
{
    size_t len = strlen(s->warnings);
    if (len + 2 >= sizeof s->warnings)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->warnings + len, sizeof s->warnings - len - 1, fmt, ap);
    va_end(ap);
    len = strlen(s->warnings);
    s->warnings[len] = '\n';
    s->warnings[len + 1] = '\0';
}

/* Files the record r (round rd) under its cell c: a later record of the
 * same (cell, round) replaces the earlier one; other rounds add up. The
 * cell's own fields are the latest ok record's (or the latest record's when
 * no round is ok), with the rounds kept. */
static int add_round(rp_rec *c, const rp_rec *r, rp_round *rd)
{
    int k;
    for (k = 0; k < c->nrounds && c->rounds[k].round != rd->round; k++) {
    }
    if (k < c->nrounds) {
        round_free(&c->rounds[k]);
    } else {
        if (c->nrounds == c->rcap) {
            int ncap = c->rcap ? c->rcap * 2 : 4;
            rp_round *nr = realloc(c->rounds, (size_t)ncap * sizeof *nr);
            if (!nr)
                return -1;
            c->rounds = nr;
            c->rcap = ncap;
        }
        c->nrounds++;
    }
    c->rounds[k] = *rd;
    int any_ok = 0;
    for (int i = 0; i < c->nrounds; i++)
        any_ok |= c->rounds[i].ok;
    if (r->ok || !any_ok) {
        rp_round *keep = c->rounds;
        int n = c->nrounds, cap = c->rcap;
        *c = *r;
        c->rounds = keep;
        c->nrounds = n;
        c->rcap = cap;
    }
    return 0;
}

/* Pools a cell's ok rounds into its table fields: the frame-time median
 * and quartiles of all rounds' frames together, seconds summed over the
 * rounds (the tables sum over all timed frames), imbalance from the summed
 * per-thread composite times. One ok round: that record's own numbers,
 * untouched, so a matrix without rounds reads as it always did. */
void rp_pool_rounds(rp_rec *c)
{
    int nok = 0, last_failed = -1, nframes = 0, all_frames = 1;
    for (int i = 0; i < c->nrounds; i++) {
        const rp_round *rd = &c->rounds[i];
        if (!rd->ok) {
            last_failed = i;
            continue;
        }
        nok++;
        nframes += rd->nframes;
        all_frames &= rd->nframes > 0;
    }
    c->nok_rounds = nok;
    c->ncontended = 0;
    for (int i = 0; i < c->nrounds; i++)
        c->ncontended += c->rounds[i].ok && c->rounds[i].contended;
    if (nok == 0) {
        c->ok = 0;
        if (last_failed >= 0 && !c->reason[0])
            snprintf(c->reason, sizeof c->reason, "%s", c->rounds[last_failed].reason);
        return;
    }
    c->ok = 1;
    const rp_round *one = NULL;
    for (int i = 0; i < c->nrounds && !one; i++)
        if (c->rounds[i].ok)
            one = &c->rounds[i];
    if (nok == 1) {
        RP_COPY_STATS(c, one);
        return;
    }
    double *all = all_frames ? malloc((size_t)nframes * sizeof *all) : NULL;
    double *meds = malloc((size_t)nok * 3 * sizeof *meds);
    int nf = 0, nm = 0, ncomp = one->ncomp;
    c->frames_timed = 0;
    c->total_s = 0;
    memset(c->sync_s, 0, sizeof c->sync_s);
    rp_val busy = { 1, 0, "" }, mem = { 1, 0, "" };
    double *comp = ncomp > 0 ? calloc((size_t)ncomp, sizeof *comp) : NULL;
    for (int i = 0; i < c->nrounds; i++) {
        const rp_round *rd = &c->rounds[i];
        if (!rd->ok)
            continue;
        if (all) {
            memcpy(all + nf, rd->frames, (size_t)rd->nframes * sizeof *all);
            nf += rd->nframes;
        }
        if (meds) {
            meds[nm] = rd->med;
            meds[nok + nm] = rd->p25;
            meds[2 * nok + nm] = rd->p75;
        }
        nm++;
        c->frames_timed += rd->frames_timed;
        c->total_s += rd->total_s;
        for (int k = 0; k < K_COUNT; k++)
            c->sync_s[k] += rd->sync_s[k];
        rp_val *acc[2] = { &busy, &mem };
        const rp_val *v[2] = { &rd->busy, &rd->memory };
        for (int q = 0; q < 2; q++) {
            if (!acc[q]->have)
                continue;
            if (!v[q]->have) {
                *acc[q] = *v[q];     /* one round without it: the sum is unavailable, with its reason */
                continue;
            }
            acc[q]->v += v[q]->v;
            if (!acc[q]->prov[0])
                snprintf(acc[q]->prov, sizeof acc[q]->prov, "%s", v[q]->prov);
        }
        if (comp && rd->ncomp == ncomp)
            for (int t = 0; t < ncomp; t++)
                comp[t] += rd->comp[t];
        else if (comp) {
            free(comp);              /* rounds with different teams: no common per-thread sum */
            comp = NULL;
        }
    }
    if (all) {
        c->med = sw_median(all, nf);
        c->p25 = sw_quantile(all, nf, 0.25);
        c->p75 = sw_quantile(all, nf, 0.75);
    } else if (meds) {
        /* a round without its frame list: the median of the rounds' figures */
        c->med = sw_median(meds, nok);
        c->p25 = sw_median(meds + nok, nok);
        c->p75 = sw_median(meds + 2 * nok, nok);
    }
    c->busy = busy;
    c->memory = mem;
    c->imbalance = NAN;
    if (comp) {
        double sum_c = 0, max_c = 0;
        int nt = 0;
        for (int t = 0; t < ncomp; t++)
            if (isfinite(comp[t])) {
                sum_c += comp[t];
                max_c = SW_MAX(max_c, comp[t]);
                nt++;
            }
        c->imbalance = nt && sum_c > 0 ? max_c / (sum_c / nt) : NAN;
    }
    free(all);
    free(meds);
    free(comp);
}

void rp_set_free(rp_set *s)
{
    for (int i = 0; i < s->n; i++) {
        for (int k = 0; k < s->r[i].nrounds; k++)
            round_free(&s->r[i].rounds[k]);
        free(s->r[i].rounds);
    }
    free(s->r);
    free(s->rv);
    s->r = NULL;
    s->rv = NULL;
    s->n = s->cap = s->nrv = 0;
    json_decref(s->hosts);
    s->hosts = NULL;
}

/* Counts the record's build (host.build.id) among the set's builds. */
static void note_build(rp_set *set, json_t *host)
{
    char line[400], id[64];
    sw_build_info_line_json(host, line, sizeof line, id, sizeof id);
    if (!line[0]) {
        snprintf(line, sizeof line, "build not recorded");
        snprintf(id, sizeof id, "?");
    }
    int k;
    for (k = 0; k < set->nbuilds && strcmp(set->build_id[k], id); k++) {
    }
    if (k == set->nbuilds) {
        if (k == RP_MAX_BUILDS) {
            set->build_more++;
            return;
        }
        snprintf(set->build_id[k], sizeof set->build_id[k], "%s", id);
        snprintf(set->build_line[k], sizeof set->build_line[k], "%s", line);
        set->nbuilds++;
    }
    set->build_records[k]++;
}

/* ---- trust: drifted rounds, contended cells ----------------------------------- */

int rp_set_round_verdicts(rp_set *s)
{
    int cap = 0;
    for (int i = 0; i < s->n; i++)
        cap += s->r[i].nrounds;
    free(s->rv);
    s->nrv = 0;
    s->rv = calloc((size_t)(cap ? cap : 1), sizeof *s->rv);
    if (!s->rv)
        return -1;
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (!r->ok || r->sim)
            continue;
        for (int k = 0; k < r->nrounds; k++) {
            const rp_round *rd = &r->rounds[k];
            if (!rd->ok)
                continue;
            int v;
            for (v = 0; v < s->nrv && (s->rv[v].round != rd->round || strcmp(s->rv[v].dataset, r->dataset)); v++) {
            }
            rp_rverdict *x = &s->rv[v];
            if (v == s->nrv) {
                x->dataset = r->dataset;
                x->round = rd->round;
                x->smin = x->smax = NAN;
                s->nrv++;
            }
            x->ncells++;
            x->contended |= rd->contended;
            const double sp[2] = { rd->speed_before, rd->speed_after };
            for (int q = 0; q < 2; q++)
                if (isfinite(sp[q]) && sp[q] > 0) {
                    x->smin = isfinite(x->smin) ? SW_MIN(x->smin, sp[q]) : sp[q];
                    x->smax = isfinite(x->smax) ? SW_MAX(x->smax, sp[q]) : sp[q];
                }
        }
    }
    for (int v = 0; v < s->nrv; v++) {
        rp_rverdict *x = &s->rv[v];
        x->drift_pct = isfinite(x->smin) && x->smin > 0 ? 100.0 * (x->smax - x->smin) / x->smin : NAN;
        x->drifted = isfinite(x->drift_pct) && x->drift_pct > RP_DRIFT_PCT;
        x->clean = !x->drifted && !x->contended;
    }
    for (int i = 0; i < s->n; i++) {
        rp_rec *r = &s->r[i];
        for (int k = 0; k < r->nrounds && !r->sim; k++)
            for (int v = 0; v < s->nrv; v++)
                if (s->rv[v].round == r->rounds[k].round && !strcmp(s->rv[v].dataset, r->dataset))
                    r->rounds[k].unclean = !s->rv[v].clean;
    }
    return 0;
}

int rp_load_file(const char *path, rp_set *set, sw_report_summary *sum, sw_error *err)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    char dir[1024];
    const char *slash = strrchr(path, '/');
    if (slash)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    else
        snprintf(dir, sizeof dir, ".");
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int lineno = 0;
    while ((len = getline(&line, &cap, f)) > 0) {
        lineno++;
        int torn = line[len - 1] != '\n';
        if (strspn(line, " \t\r\n") == (size_t)len)
            continue;
        json_error_t je;
        json_t *j = json_loadb(line, (size_t)len, 0, &je);
        char why[256] = "";
        if (!j) {
            snprintf(why, sizeof why, "%s", torn ? "torn last line (no newline)" : je.text);
        } else if (strcmp(sw_json_str(j, "schema"), SW_RECORD_SCHEMA)) {
            snprintf(why, sizeof why, "schema '%s', expected '%s'", sw_json_str(j, "schema"), SW_RECORD_SCHEMA);
        } else if (check_fields(j, why, sizeof why) != 0) {
            /* why names the field */
        } else {
            rp_rec r;
            rp_round rd;
            int pr = parse_record(j, dir, &r, why, sizeof why);
            if (pr == 0 && fill_round(j, &r, &rd) != 0) {
                json_decref(j);
                free(line);
                fclose(f);
                return sw_error_set(err, "out of memory reading '%s'", path);
            } else if (pr == 0) {
                int k;
                for (k = 0; k < set->n && !same_key(&set->r[k], &r); k++) {
                }
                if (k == set->n) {
                    if (set->n == set->cap) {
                        int ncap = set->cap ? set->cap * 2 : 64;
                        rp_rec *nr = realloc(set->r, (size_t)ncap * sizeof *nr);
                        if (!nr) {
                            round_free(&rd);
                            json_decref(j);
                            free(line);
                            fclose(f);
                            return sw_error_set(err, "out of memory reading '%s'", path);
                        }
                        set->r = nr;
                        set->cap = ncap;
                    }
                    memset(&set->r[k], 0, sizeof set->r[k]);
                    set->n++;
                }
                if (add_round(&set->r[k], &r, &rd) != 0) {
                    round_free(&rd);
                    json_decref(j);
                    free(line);
                    fclose(f);
                    return sw_error_set(err, "out of memory reading '%s'", path);
                }
                sum->records++;
                note_build(set, json_object_get(j, "host"));
                if (!r.sim) {
                    if (!set->hosts)
                        set->hosts = json_object();
                    json_t *h = json_object_get(j, "host");
                    if (set->hosts && !json_object_get(set->hosts, r.host))
                        json_object_set_new(set->hosts, r.host, json_is_object(h) ? json_deep_copy(h) : json_object());
                }
                if (!set->host[0]) {
                    json_t *h = json_object_get(j, "host");
                    if (h)
                        snprintf(set->host, sizeof set->host, "%s, %d logical CPUs, %s", sw_json_str(h, "cpu_model"),
                                 (int)json_integer_value(json_object_get(h, "logical_cpus")), sw_json_str(h, "kernel"));
                }
            }
        }
        if (why[0]) {
            sum->skipped_lines++;
            warn(sum, "%s:%d: skipped: %s", path, lineno, why);
        }
        json_decref(j);
    }
    free(line);
    fclose(f);
    return 0;
}
