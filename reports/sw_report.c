#include "sw_report.h"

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
#include "sw_report_extra.h"
#include "sw_report_hosts.h"
#include "sw_report_paper.h"
#include "sw_run.h"
#include "sw_variants.h"

extern char **environ;

/* ---- text: the growing buffer and the escapers are sw_report_extra.h's ---- */

void sw_report_html_escape(const char *s, char *out, size_t n)
{
    sw_rx_buf b = { 0 };
    sw_rx_html(&b, s);
    snprintf(out, n, "%s", b.s ? b.s : "");
    free(b.s);
}

/* ---- records ------------------------------------------------------------------- */

enum { K_BARRIER, K_LOCK, K_FLAG, K_IDLE, K_COUNT };
/* miss classes in the simulator's record (machines/sim_cache.h order) */
enum { SW_RSIM_KINDS = 5, SW_RSIM_SWEEP = 16 };
static const char *const sim_kinds[SW_RSIM_KINDS] = { "cold", "capacity", "conflict", "true_sharing",
                                                      "false_sharing" };
static const char *const sim_kind_titles[SW_RSIM_KINDS] = { "cold", "capacity", "conflict", "true sharing",
                                                            "false sharing" };
static const char *const kind_names[K_COUNT] = { "barrier", "lock", "flag", "idle" };

typedef struct rp_val {
    int have;
    double v;
    char prov[96];           /* provenance, or the unavailable:<reason> text */
} rp_val;

/* One round of a cell (`rounds` in a matrix): what is pooled over rounds
 * and what pairs two cells round by round. A record without "round" is
 * round 1. */
typedef struct rp_round {
    int round, ok;
    double med, p25, p75;
    double *frames;                     /* result.frame_ms_all (owned), or NULL */
    int nframes, frames_timed;
    double total_s, sync_s[K_COUNT], imbalance;
    double *comp;                       /* per-thread composite seconds (owned) */
    int ncomp;
    rp_val busy, memory;
    char reason[512];
    /* trust: the busy-host guard's verdict, the host-speed probes around
     * the run (NAN: none), and whether the report leaves the round out of
     * paired ratios (set_round_verdicts) */
    int contended;
    char busy_why[200];
    double speed_before, speed_after;
    int unclean;
} rp_round;

/* The frame statistics a round and a cell both carry, under the same names
 * (rp_round <- rp_rec when a record is read, rp_rec <- rp_round when a cell
 * has one ok round). */
#define RP_COPY_STATS(dst, src)                                    \
    do {                                                           \
        (dst)->med = (src)->med;                                   \
        (dst)->p25 = (src)->p25;                                   \
        (dst)->p75 = (src)->p75;                                   \
        (dst)->frames_timed = (src)->frames_timed;                 \
        (dst)->total_s = (src)->total_s;                           \
        memcpy((dst)->sync_s, (src)->sync_s, sizeof (dst)->sync_s); \
        (dst)->imbalance = (src)->imbalance;                       \
        (dst)->busy = (src)->busy;                                 \
        (dst)->memory = (src)->memory;                             \
    } while (0)

typedef struct rp_rec {
    char cell[512], dataset[256], variant[32], label[96], reason[512];
    char host[128];                     /* native records: the host's name (sw_rhosts_name) */
    char image[1400], checksum[32];    /* last frame file (resolved), its checksum */
    char frame_key[160];                /* what fixes the last frame: frames, step, view, size, effects */
    int ok, vindex, threads, chunk, steal, oversub, frames_timed;
    double med, p25, p75;
    double total_s, sync_s[K_COUNT], imbalance;
    double stream_bytes, bw_gbps;       /* NAN when the record lacks them */
    char bw_reason[128];
    rp_val busy, memory;
    /* simulated records (kind "simulated"): the machine, the coherent
     * cache, and the miss counts of all processors over all frames */
    int sim, sim_frames;
    char machine[64], base_dataset[256], matrix[128];
    uint64_t cache;
    unsigned line, assoc;
    double refs, misses, kind[SW_RSIM_KINDS], upgrades;
    int nsweep;
    double sw_size[SW_RSIM_SWEEP], sw_rate[SW_RSIM_SWEEP];  /* steady frames' rate when recorded */
    double ws_knee;             /* the record's sim.working_set.bytes; NAN when it has none */
    double sim_data, sim_diff;  /* page machines: data wait and diffs within memory stall (s); NAN else */
    /* the rounds of this cell; med ... memory above are pooled over the ok
     * ones (pool_rounds), the other fields are the latest ok record's */
    rp_round *rounds;
    int nrounds, rcap, nok_rounds;
    int ncontended;                     /* ok rounds the guard found contended */
} rp_rec;

/* A round of one dataset across its cells: the spread of the host-speed
 * probes taken around its cells, and whether any cell was contended. */
typedef struct rp_rverdict {
    const char *dataset;
    int round, ncells, contended;
    double smin, smax, drift_pct;       /* NAN without probes */
    int drifted, clean;
} rp_rverdict;

#define RP_MAX_BUILDS 8

typedef struct rp_set {
    rp_rec *r;
    int n, cap;
    char host[512];
    /* the builds the records come from (host.build), in order of appearance */
    int nbuilds, build_more;
    char build_id[RP_MAX_BUILDS][64];
    char build_line[RP_MAX_BUILDS][400];
    int build_records[RP_MAX_BUILDS];
    rp_rverdict *rv;
    int nrv;
    json_t *hosts;                      /* native records' hosts: name -> first host object */
} rp_set;

static double num(json_t *o, const char *k)
{
    json_t *v = json_object_get(o, k);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

static const char *str(json_t *o, const char *k)
{
    const char *s = json_string_value(json_object_get(o, k));
    return s ? s : "";
}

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
        const char *p = str(bd, k_p);
        snprintf(out->prov, sizeof out->prov, "%s", *p ? p : (*str(bd, "provenance") ? str(bd, "provenance") : "measured"));
    } else if (json_is_object(v)) {
        json_t *x = json_object_get(v, "s");
        if (!x)
            x = json_object_get(v, "value");
        if (!x)
            x = json_object_get(v, "seconds");
        const char *p = str(v, "prov");
        if (!*p)
            p = str(v, "provenance");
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
    snprintf(rd->busy_why, sizeof rd->busy_why, "%s", str(json_object_get(j, "host_load"), "why"));
    json_t *hs = json_object_get(j, "host_speed");
    rd->speed_before = num(json_object_get(hs, "before"), "v");
    rd->speed_after = num(json_object_get(hs, "after"), "v");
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
            rd->comp[i] = num(json_object_get(json_object_get(v, "phases"), "composite"), "total_s");
        rd->ncomp = (int)nt;
    }
    return 0;
}

/* ---- checking a record's fields before reading them ---------------------------- */

/* The fields the tables read, by dotted path, with the type they must have
 * where present (absent ones are parse_record's business: most are
 * optional). A wrong type would otherwise read as missing (num() gives NaN,
 * str() "") and the record vanish with a vague reason, or worse count as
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
                json_t *x = json_object_get(w, kind_names[k]);
                snprintf(path, sizeof path, "threads[%zu].phases.%.40s.wait_s.%s", i, pk, kind_names[k]);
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
    const char *img = str(j, "image");
    if (*img)
        snprintf(r->image, sizeof r->image, "%s%s%s", img[0] == '/' ? "" : dir, img[0] == '/' ? "" : "/", img);
    snprintf(r->checksum, sizeof r->checksum, "%s", str(json_object_get(j, "result"), "image_checksum"));
    json_t *cfg = json_object_get(j, "config");
    if (!json_is_object(cfg)) {
        snprintf(why, nwhy, "no \"config\" object");
        return -1;
    }
    snprintf(r->cell, sizeof r->cell, "%s", str(j, "cell"));
    snprintf(r->dataset, sizeof r->dataset, "%s", str(cfg, "dataset"));
    snprintf(r->variant, sizeof r->variant, "%s", str(cfg, "variant"));
    {
        /* records of one dataset render the same last frame only when these
         * agree (a matrix of 60 frames and one of 12 end on other views) */
        json_t *fx = json_object_get(cfg, "effects");
        char *ej = fx ? json_dumps(fx, JSON_COMPACT | JSON_SORT_KEYS) : NULL;
        snprintf(r->frame_key, sizeof r->frame_key, "%lld frames, %g deg steps from %s, %lldx%lld%s%.80s",
                 (long long)json_integer_value(json_object_get(cfg, "frames")), num(cfg, "step_deg"), str(cfg, "view"),
                 (long long)json_integer_value(json_object_get(cfg, "image_w")),
                 (long long)json_integer_value(json_object_get(cfg, "image_h")), ej ? ", " : "", ej ? ej : "");
        free(ej);
    }
    r->threads = (int)json_integer_value(json_object_get(cfg, "threads"));
    r->chunk = (int)json_integer_value(json_object_get(cfg, "chunk"));
    r->steal = (int)json_integer_value(json_object_get(cfg, "steal_chunk"));
    r->oversub = json_is_true(json_object_get(cfg, "oversubscribed"));
    r->vindex = variant_index(r->variant);
    if (strcmp(str(j, "kind"), "simulated"))
        snprintf(r->host, sizeof r->host, "%s", sw_rhosts_name(json_object_get(j, "host")));
    if (!r->dataset[0] || !r->variant[0] || r->threads < 1) {
        snprintf(why, nwhy, "config lacks dataset, variant or threads");
        return -1;
    }
    int given = !strcmp(str(cfg, "chunk_source"), "given");
    if (!strcmp(str(j, "kind"), "simulated")) {
        /* the simulator reports the chunk it used as given; simulated rows
         * are told apart by machine and geometry, which go in the dataset
         * name so the native tables and plots draw them apart */
        r->sim = 1;
        given = 0;
        snprintf(r->matrix, sizeof r->matrix, "%s", str(j, "matrix"));
        json_t *sim = json_object_get(j, "sim");
        snprintf(r->base_dataset, sizeof r->base_dataset, "%s", r->dataset);
        snprintf(r->machine, sizeof r->machine, "%s", *str(sim, "machine") ? str(sim, "machine") : str(cfg, "machine"));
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
        r->refs = num(tot, "refs");
        r->misses = num(tot, "misses");
        r->upgrades = num(tot, "upgrades");
        for (int k = 0; k < SW_RSIM_KINDS; k++)
            r->kind[k] = num(tot, sim_kinds[k]);
        size_t i;
        json_t *v;
        r->ws_knee = num(json_object_get(sim, "working_set"), "bytes");
        json_array_foreach(json_object_get(sim, "sweep"), i, v) {
            if (r->nsweep == SW_RSIM_SWEEP)
                break;
            r->sw_size[r->nsweep] = num(v, "cache_size");
            /* the steady frames' curve when the record splits the first frames off */
            json_t *sd = json_object_get(v, "steady");
            r->sw_rate[r->nsweep] = num(sd, "frames") > 0 ? num(sd, "miss_rate") : num(v, "miss_rate");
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
    const char *status = str(j, "status");
    if (!strcmp(status, "failed")) {
        snprintf(r->reason, sizeof r->reason, "%s", str(j, "reason"));
        return 0;
    }
    json_t *fm = json_object_get(json_object_get(j, "result"), "frame_ms");
    r->med = num(fm, "median");
    r->p25 = num(fm, "p25");
    r->p75 = num(fm, "p75");
    r->frames_timed = (int)json_integer_value(json_object_get(fm, "n"));
    if (!isfinite(r->med)) {
        snprintf(why, nwhy, "no result.frame_ms.median");
        return -1;
    }
    r->ok = 1;
    json_t *stream = json_object_get(j, "stream");
    r->stream_bytes = num(stream, "bytes_per_frame");
    r->bw_gbps = num(stream, "bandwidth_gbps");
    if (!stream)
        snprintf(r->bw_reason, sizeof r->bw_reason, "unavailable:no-stream-record");
    else if (!isfinite(r->bw_gbps) || r->bw_gbps <= 0)
        snprintf(r->bw_reason, sizeof r->bw_reason, "%s",
                 *str(stream, "bandwidth_gbps") ? str(stream, "bandwidth_gbps") : "unavailable:no-bandwidth");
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
            double tot = num(pv, "total_s");
            if (isfinite(tot))
                r->total_s += tot;
            json_t *w = json_object_get(pv, "wait_s");
            for (int k = 0; k < K_IDLE; k++) {
                double x = num(w, kind_names[k]);
                if (isfinite(x))
                    r->sync_s[k] += x;
            }
        }
        double idle = num(t, "idle_s");
        if (isfinite(idle)) {
            r->sync_s[K_IDLE] += idle;
            r->total_s += idle;
        }
        double c = num(json_object_get(ph, "composite"), "total_s");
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
        double b = num(ts, "busy"), m = num(ts, "stall");
        if (isfinite(b) && isfinite(m)) {
            r->busy = (rp_val){ 1, b, "simulated" };
            r->memory = (rp_val){ 1, m, "simulated" };
        }
        r->sim_data = num(ts, "data");
        r->sim_diff = num(ts, "diff");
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
static void pool_rounds(rp_rec *c)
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

static void set_free(rp_set *s)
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

/* A round whose host-speed probes (before and after each of its cells) span
 * more than this is "drifted"; a round with a contended cell is
 * "contended". Paired ratios use the other ("clean") rounds when the two
 * cells share one, else all their rounds (and say so). */
#define RP_DRIFT_PCT 10.0
/* At P = 1 a parallel variant does serial's work plus bookkeeping: paired
 * with serial, more than this apart means the host's speed drifted. */
#define RP_P1_MARGIN_PCT 10.0

static int set_round_verdicts(rp_set *s)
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

static int load_file(const char *path, rp_set *set, sw_report_summary *sum, sw_error *err)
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
        } else if (strcmp(str(j, "schema"), SW_RECORD_SCHEMA)) {
            snprintf(why, sizeof why, "schema '%s', expected '%s'", str(j, "schema"), SW_RECORD_SCHEMA);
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
                        snprintf(set->host, sizeof set->host, "%s, %d logical CPUs, %s", str(h, "cpu_model"),
                                 (int)json_integer_value(json_object_get(h, "logical_cpus")), str(h, "kernel"));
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

/* ---- the tables ------------------------------------------------------------------ */

typedef struct ds_view {
    const char *name;
    int simulated;
    int threads[64], nthreads;
    const char *labels[128];
    int lvindex[128], nlabels;
    double best_serial;
    const rp_rec *best_serial_rec;
    int max_rounds;          /* most ok rounds of one cell: > 1 adds the paired tables */
} ds_view;

static const rp_rec *find(const rp_set *s, const char *ds, const char *label, int P)
{
    for (int i = 0; i < s->n; i++)
        if (s->r[i].ok && s->r[i].threads == P && !strcmp(s->r[i].dataset, ds) && !strcmp(s->r[i].label, label))
            return &s->r[i];
    return NULL;
}

static int cmp_int(const void *a, const void *b)
{
    return *(const int *)a - *(const int *)b;
}

static int label_order(const rp_set *s, const char *a, int va, const char *b, int vb)
{
    (void)s;
    if (va != vb)
        return va - vb;
    /* "old chunk=8" before "old chunk=16": compare the number after '=' */
    const char *ea = strchr(a, '='), *eb = strchr(b, '=');
    if (ea && eb)
        return atoi(ea + 1) - atoi(eb + 1);
    return (ea != NULL) - (eb != NULL);
}

/* Datasets in order of first appearance, each with its thread counts and
 * row labels. */
static int build_views(const rp_set *s, ds_view **out)
{
    ds_view *v = calloc((size_t)s->n + 1, sizeof *v);
    int nv = 0;
    if (!v)
        return -1;
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (!r->ok)
            continue;
        int d;
        for (d = 0; d < nv && strcmp(v[d].name, r->dataset); d++) {
        }
        if (d == nv) {
            v[nv].name = r->dataset;
            v[nv].simulated = r->sim;
            v[nv].best_serial = NAN;
            nv++;
        }
        ds_view *dv = &v[d];
        int k;
        for (k = 0; k < dv->nthreads && dv->threads[k] != r->threads; k++) {
        }
        if (k == dv->nthreads && k < 64)
            dv->threads[dv->nthreads++] = r->threads;
        for (k = 0; k < dv->nlabels && strcmp(dv->labels[k], r->label); k++) {
        }
        if (k == dv->nlabels && k < 128) {
            dv->labels[k] = r->label;
            dv->lvindex[k] = r->vindex;
            dv->nlabels++;
        }
        if (r->vindex == SW_VAR_SERIAL && (!isfinite(dv->best_serial) || r->med < dv->best_serial)) {
            dv->best_serial = r->med;
            dv->best_serial_rec = r;
        }
        dv->max_rounds = SW_MAX(dv->max_rounds, r->nok_rounds);
    }
    for (int d = 0; d < nv; d++) {
        ds_view *dv = &v[d];
        qsort(dv->threads, (size_t)dv->nthreads, sizeof(int), cmp_int);
        for (int a = 1; a < dv->nlabels; a++)   /* insertion sort: few labels */
            for (int b = a; b > 0 && label_order(s, dv->labels[b - 1], dv->lvindex[b - 1], dv->labels[b],
                                                 dv->lvindex[b]) > 0; b--) {
                const char *tl = dv->labels[b];
                int tv = dv->lvindex[b];
                dv->labels[b] = dv->labels[b - 1];
                dv->lvindex[b] = dv->lvindex[b - 1];
                dv->labels[b - 1] = tl;
                dv->lvindex[b - 1] = tv;
            }
    }
    *out = v;
    return nv;
}

static int oversub_col(const rp_set *s, const char *ds, int P)
{
    for (int i = 0; i < s->n; i++)
        if (s->r[i].ok && s->r[i].threads == P && s->r[i].oversub && !strcmp(s->r[i].dataset, ds))
            return 1;
    return 0;
}

/* Best (lowest) median of a variant's rows at P, over its chunk labels. */
static double best_of(const rp_set *s, const char *ds, const char *variant, int P)
{
    double best = NAN;
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (r->ok && r->threads == P && !strcmp(r->dataset, ds) && !strcmp(r->variant, variant) &&
            (!isfinite(best) || r->med < best))
            best = r->med;
    }
    return best;
}

/* A table as strings, rendered three ways (terminal, Markdown, HTML). */
/* Its storage is sw_report_extra.h's sw_rx_table (no text columns but the
 * first); the three renderings below keep this report's own layout. */
typedef sw_rx_table table;

static const char *table_get(const table *t, int r, int c)
{
    const char *s = t->cell[r * t->cols + c];
    return s ? s : "";
}

/* Display width of UTF-8 text: count non-continuation bytes. */
static int uwidth(const char *s)
{
    int w = 0;
    for (; *s; s++)
        w += ((unsigned char)*s & 0xC0) != 0x80;
    return w;
}

static void table_text(sw_rx_buf *b, const table *t)
{
    int w[64] = { 0 };
    for (int c = 0; c < t->cols && c < 64; c++)
        for (int r = 0; r < t->rows; r++)
            w[c] = SW_MAX(w[c], uwidth(table_get(t, r, c)));
    for (int r = 0; r < t->rows; r++) {
        sw_rx_printf(b, " ");
        for (int c = 0; c < t->cols && c < 64; c++) {
            const char *s = table_get(t, r, c);
            int pad = w[c] - uwidth(s);
            if (c == 0)
                sw_rx_printf(b, " %s%*s", s, pad, "");
            else
                sw_rx_printf(b, "  %*s%s", pad, "", s);
        }
        sw_rx_printf(b, "\n");
        if (r == 0) {
            sw_rx_printf(b, " ");
            for (int c = 0; c < t->cols && c < 64; c++) {
                sw_rx_printf(b, c ? "  " : " ");
                for (int k = 0; k < w[c]; k++)
                    sw_rx_put(b, "-", 1);
            }
            sw_rx_printf(b, "\n");
        }
    }
}

static void table_md(sw_rx_buf *b, const table *t)
{
    for (int r = 0; r < t->rows; r++) {
        sw_rx_printf(b, "|");
        for (int c = 0; c < t->cols; c++) {
            sw_rx_printf(b, " ");
            sw_rx_md(b, table_get(t, r, c));
            sw_rx_printf(b, " |");
        }
        sw_rx_printf(b, "\n");
        if (r == 0) {
            sw_rx_printf(b, "|");
            for (int c = 0; c < t->cols; c++)
                sw_rx_printf(b, c ? "---:|" : ":---|");
            sw_rx_printf(b, "\n");
        }
    }
    sw_rx_printf(b, "\n");
}

static void table_html(sw_rx_buf *b, const table *t)
{
    sw_rx_printf(b, "<table>\n");
    for (int r = 0; r < t->rows; r++) {
        sw_rx_printf(b, "<tr>");
        for (int c = 0; c < t->cols; c++) {
            const char *tag = r == 0 ? "th" : "td";
            sw_rx_printf(b, "<%s>", tag);
            sw_rx_html(b, table_get(t, r, c));
            sw_rx_printf(b, "</%s>", tag);
        }
        sw_rx_printf(b, "</tr>\n");
    }
    sw_rx_printf(b, "</table>\n");
}

typedef struct outputs {
    sw_rx_buf term, md, html, csv_speed, csv_bd, csv_sim, csv_paired;
} outputs;

/* Emits one titled table in all three formats. */
static void emit(outputs *o, const char *title, const table *t, const char *note)
{
    sw_rx_printf(&o->term, "\n%s\n", title);
    table_text(&o->term, t);
    sw_rx_printf(&o->md, "### ");
    sw_rx_md(&o->md, title);
    sw_rx_printf(&o->md, "\n\n");
    table_md(&o->md, t);
    sw_rx_printf(&o->html, "<h3>");
    sw_rx_html(&o->html, title);
    sw_rx_printf(&o->html, "</h3>\n");
    table_html(&o->html, t);
    if (note && *note) {
        sw_rx_printf(&o->term, "  %s\n", note);
        sw_rx_printf(&o->md, "%s\n\n", note);
        sw_rx_printf(&o->html, "<p class=\"note\">");
        sw_rx_html(&o->html, note);
        sw_rx_printf(&o->html, "</p>\n");
    }
}

static void fmt_num(char *out, size_t n, double v, int prec, const char *missing)
{
    if (isfinite(v))
        snprintf(out, n, "%.*f", prec, v);
    else
        snprintf(out, n, "%s", missing);
}

/* The record with the lowest (pooled) median of a variant at P. */
static const rp_rec *best_rec(const rp_set *s, const char *ds, const char *variant, int P)
{
    const rp_rec *best = NULL;
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (r->ok && r->threads == P && !strcmp(r->dataset, ds) && !strcmp(r->variant, variant) &&
            (!best || r->med < best->med))
            best = r;
    }
    return best;
}

/* The paired ratio of two cells: for every round both measured (ok), a's
 * round median over b's; the median of those (lo, hi: the extremes, n:
 * how many rounds). Two cells of one round ran minutes apart at most, so
 * the drift of a noisy host between rounds cancels in each ratio. Rounds
 * the host drifted in, or in which a cell was contended (set_round_verdicts),
 * are left out (left_out) while a clean round remains; when none does, all
 * shared rounds are used and unclean_only says so. m is NAN with n = 0 when
 * no round pairs. */
typedef struct rp_paired {
    double m, lo, hi;
    int n, left_out, unclean_only;
} rp_paired;

static rp_paired pair_rounds(const rp_rec *a, const rp_rec *b)
{
    rp_paired p = { NAN, NAN, NAN, 0, 0, 0 };
    if (!a || !b || !a->nrounds || !b->nrounds)
        return p;
    double *q = malloc((size_t)a->nrounds * sizeof *q);
    if (!q)
        return p;
    int shared = 0, clean = 0;
    for (int pass = 0; pass < 2; pass++) {
        int use_all = pass == 1 && clean == 0;
        if (pass == 1 && !use_all)
            break;
        p.n = 0;
        for (int i = 0; i < a->nrounds; i++) {
            const rp_round *ra = &a->rounds[i];
            if (!ra->ok)
                continue;
            for (int k = 0; k < b->nrounds; k++) {
                const rp_round *rb = &b->rounds[k];
                if (!rb->ok || rb->round != ra->round || !(rb->med > 0) || !isfinite(ra->med / rb->med))
                    continue;
                if (pass == 0)
                    shared++;
                if (!use_all && (ra->unclean || rb->unclean))
                    continue;
                q[p.n] = ra->med / rb->med;
                p.lo = p.n ? SW_MIN(p.lo, q[p.n]) : q[p.n];
                p.hi = p.n ? SW_MAX(p.hi, q[p.n]) : q[p.n];
                p.n++;
            }
        }
        if (pass == 0)
            clean = p.n;
    }
    p.left_out = shared - p.n;
    p.unclean_only = clean == 0 && p.n > 0 && shared > 0;
    /* unclean_only only when some shared round was unclean */
    if (p.unclean_only) {
        int any = 0;
        for (int i = 0; i < a->nrounds; i++)
            any |= a->rounds[i].ok && a->rounds[i].unclean;
        for (int k = 0; k < b->nrounds; k++)
            any |= b->rounds[k].ok && b->rounds[k].unclean;
        p.unclean_only = any;
    }
    p.m = p.n ? sw_median(q, p.n) : NAN;
    free(q);
    return p;
}

static void fmt_paired(char *out, size_t n, const rp_paired *p)
{
    if (p->n > 0 && isfinite(p->m) && p->left_out)
        snprintf(out, n, "%.3f (%.3f–%.3f, %d of %d)", p->m, p->lo, p->hi, p->n, p->n + p->left_out);
    else if (p->n > 0 && isfinite(p->m))
        snprintf(out, n, "%.3f (%.3f–%.3f, %d)%s", p->m, p->lo, p->hi, p->n, p->unclean_only ? " ‡" : "");
    else
        snprintf(out, n, "-");
}

static void paired_csv(outputs *o, const char *ds, const char *row, int P, double pooled, const rp_paired *p)
{
    sw_rx_csv(&o->csv_paired, ds);
    sw_rx_printf(&o->csv_paired, ",");
    sw_rx_csv(&o->csv_paired, row);
    sw_rx_printf(&o->csv_paired, ",%d,%d,%.6f,%.6f,%.6f,%.6f,%d,%s\n", P, p->n, pooled, p->m, p->lo, p->hi,
                 p->left_out, p->unclean_only ? "yes" : "no");
}

/* "†" after a cell some of whose runs the busy-host guard found contended. */
static const char *busy_mark(const rp_rec *r)
{
    return r && r->ncontended > 0 ? " †" : "";
}

/* Per dataset with rounds: speedup over the best serial and new/old,
 * paired round by round, next to the ratios of the pooled medians. */
static int paired_table(outputs *o, const rp_set *s, const ds_view *dv)
{
    const rp_rec *ser = dv->best_serial_rec;
    int has_new = 0, has_old = 0, nrows = 1;
    for (int i = 0; i < dv->nlabels; i++) {
        has_new |= dv->lvindex[i] == SW_VAR_NEW;
        has_old |= dv->lvindex[i] == SW_VAR_OLD;
        nrows += ser && dv->lvindex[i] != SW_VAR_SERIAL;
    }
    int ratio_row = has_new && has_old ? nrows++ : -1;
    if (nrows == 1)
        return 0;
    table t;
    if (sw_rx_table_init(&t, nrows, dv->nthreads + 1, 0))
        return -1;
    sw_rx_table_set(&t, 0, 0, "paired ratio \\ P");
    for (int c = 0; c < dv->nthreads; c++)
        sw_rx_table_set(&t, 0, c + 1, "P=%d", dv->threads[c]);
    int row = 1;
    for (int l = 0; l < dv->nlabels && ser; l++) {
        if (dv->lvindex[l] == SW_VAR_SERIAL)
            continue;
        char lab[160];
        snprintf(lab, sizeof lab, "%s over serial", dv->labels[l]);
        sw_rx_table_set(&t, row, 0, "%s", lab);
        for (int c = 0; c < dv->nthreads; c++) {
            const rp_rec *r = find(s, dv->name, dv->labels[l], dv->threads[c]);
            rp_paired pr = pair_rounds(ser, r);
            char x[96];
            fmt_paired(x, sizeof x, &pr);
            sw_rx_table_set(&t, row, c + 1, "%s", x);
            if (r)
                paired_csv(o, dv->name, lab, dv->threads[c], ser->med / r->med, &pr);
        }
        row++;
    }
    if (ratio_row > 0) {
        sw_rx_table_set(&t, ratio_row, 0, "new/old");
        for (int c = 0; c < dv->nthreads; c++) {
            const rp_rec *nw = best_rec(s, dv->name, "new", dv->threads[c]),
                         *ol = best_rec(s, dv->name, "old", dv->threads[c]);
            rp_paired pr = pair_rounds(nw, ol);
            char x[96];
            fmt_paired(x, sizeof x, &pr);
            sw_rx_table_set(&t, ratio_row, c + 1, "%s", x);
            if (nw && ol)
                paired_csv(o, dv->name, "new/old", dv->threads[c], nw->med / ol->med, &pr);
        }
    }
    char title[512];
    snprintf(title, sizeof title, "Paired by round, %s: median over rounds of the round's ratio (min–max, rounds)",
             dv->name);
    char note[1400];
    snprintf(note, sizeof note,
             "Each round r: the ratio of two cells' round-r medians, measured minutes apart at most (rounds "
             "interleave the cells), so the host's drift between rounds cancels; then the median over the rounds "
             "both cells have (min–max, rounds). X over serial: serial's round median over X's (> 1: X is faster). "
             "new/old: best new over best old (by pooled median) at that P (< 1: new is faster). Rounds in which "
             "the host speed moved more than %.0f%% or a cell ran on a busy host are left out (\"k of n\") while "
             "a clean round remains; ‡: no round was clean, all are used.", RP_DRIFT_PCT);
    emit(o, title, &t, note);
    sw_rx_table_free(&t);
    return 0;
}

/* All datasets with rounds, one row per P: new against serial and old,
 * pooled and paired: the lines a parallel benchmark is read by. */
static int paired_summary(outputs *o, const rp_set *s, const ds_view *v, int nv)
{
    int nrows = 1;
    for (int d = 0; d < nv; d++)
        for (int c = 0; c < v[d].nthreads && v[d].max_rounds > 1 && !v[d].simulated; c++)
            nrows += best_rec(s, v[d].name, "new", v[d].threads[c]) != NULL;
    if (nrows == 1)
        return 0;
    table t;
    if (sw_rx_table_init(&t, nrows, 7, 0))
        return -1;
    const char *head[] = { "dataset", "P", "new ms (pooled)", "new over serial: pooled", "paired by round",
                           "new/old: pooled", "paired by round" };
    for (int c = 0; c < 7; c++)
        sw_rx_table_set(&t, 0, c, "%s", head[c]);
    int row = 1;
    for (int d = 0; d < nv; d++) {
        const ds_view *dv = &v[d];
        if (dv->max_rounds <= 1 || dv->simulated)
            continue;
        for (int c = 0; c < dv->nthreads; c++) {
            int P = dv->threads[c];
            const rp_rec *nw = best_rec(s, dv->name, "new", P), *ol = best_rec(s, dv->name, "old", P);
            if (!nw)
                continue;
            const rp_rec *ser = dv->best_serial_rec;
            char a[32], b[96], x[32], y[96];
            fmt_num(a, sizeof a, ser ? ser->med / nw->med : NAN, 3, "-");
            rp_paired pr = pair_rounds(ser, nw);
            fmt_paired(b, sizeof b, &pr);
            fmt_num(x, sizeof x, ol ? nw->med / ol->med : NAN, 3, "-");
            pr = pair_rounds(nw, ol);
            fmt_paired(y, sizeof y, &pr);
            sw_rx_table_set(&t, row, 0, "%s", dv->name);
            sw_rx_table_set(&t, row, 1, "%d%s", P, nw->oversub ? "*" : "");
            sw_rx_table_set(&t, row, 2, "%.2f (%.2f–%.2f)%s", nw->med, nw->p25, nw->p75, busy_mark(nw));
            sw_rx_table_set(&t, row, 3, "%s", a);
            sw_rx_table_set(&t, row, 4, "%s", b);
            sw_rx_table_set(&t, row, 5, "%s", x);
            sw_rx_table_set(&t, row, 6, "%s", y);
            row++;
        }
    }
    emit(o, "Summary: new against serial and old, pooled over rounds and paired by round", &t,
         "pooled: ratio of the medians of all rounds' frames; paired by round: median over rounds of the "
         "per-round ratio (min–max, rounds; drifted and busy rounds left out, see above). Over serial > 1 and "
         "new/old < 1: new is faster. †: the host was busy during some of the cell's runs.");
    sw_rx_table_free(&t);
    return 0;
}

static int speedup_tables(outputs *o, const rp_set *s, const ds_view *dv)
{
    table t, u;
    int rows = dv->nlabels + 1, cols = dv->nthreads + 1;
    int has_new = 0, has_old = 0, any_over = 0, any_busy = 0;
    /* with rounds the paired ratios lead: they are what a drifting host
     * does not skew */
    if (dv->max_rounds > 1 && paired_table(o, s, dv) != 0)
        return -1;
    for (int i = 0; i < dv->nlabels; i++) {
        has_new |= dv->lvindex[i] == SW_VAR_NEW;
        has_old |= dv->lvindex[i] == SW_VAR_OLD;
    }
    int ratio_row = has_new && has_old ? rows : -1, bw_row = rows + (has_new && has_old);
    if (sw_rx_table_init(&t, bw_row + 1, cols, 0) || sw_rx_table_init(&u, rows, cols, 0))
        return -1;
    sw_rx_table_set(&t, 0, 0, "variant \\ P");
    sw_rx_table_set(&u, 0, 0, "variant \\ P");
    for (int c = 0; c < dv->nthreads; c++) {
        int ov = oversub_col(s, dv->name, dv->threads[c]);
        any_over |= ov;
        sw_rx_table_set(&t, 0, c + 1, "P=%d%s", dv->threads[c], ov ? "*" : "");
        sw_rx_table_set(&u, 0, c + 1, "P=%d%s", dv->threads[c], ov ? "*" : "");
    }
    for (int l = 0; l < dv->nlabels; l++) {
        const char *lab = dv->labels[l];
        sw_rx_table_set(&t, l + 1, 0, "%s", lab);
        sw_rx_table_set(&u, l + 1, 0, "%s", lab);
        const rp_rec *one = find(s, dv->name, lab, 1);
        for (int c = 0; c < dv->nthreads; c++) {
            int P = dv->threads[c];
            const rp_rec *r = find(s, dv->name, lab, P);
            if (!r) {
                sw_rx_table_set(&t, l + 1, c + 1, "-");
                sw_rx_table_set(&u, l + 1, c + 1, "-");
                continue;
            }
            sw_rx_table_set(&t, l + 1, c + 1, "%.2f (%.2f–%.2f)%s", r->med, r->p25, r->p75, busy_mark(r));
            any_busy |= r->ncontended > 0;
            char a[32], b2[32];
            fmt_num(a, sizeof a, one ? one->med / r->med : NAN, 2, "n/a");
            fmt_num(b2, sizeof b2, dv->best_serial / r->med, 2, "n/a");
            sw_rx_table_set(&u, l + 1, c + 1, "%s / %s%s", a, b2,
                            r->ncontended || (one && one->ncontended) || (dv->best_serial_rec &&
                                                                          dv->best_serial_rec->ncontended)
                                ? " †" : "");
            sw_rx_csv(&o->csv_speed, dv->name);
            sw_rx_printf(&o->csv_speed, ",");
            sw_rx_csv(&o->csv_speed, lab);
            sw_rx_printf(&o->csv_speed, ",%s,%d,%d,%d,%s,%.6f,%.6f,%.6f,%s,%s,", r->variant, P, r->chunk, r->steal,
                      r->oversub ? "yes" : "no", r->med, r->p25, r->p75,
                      one ? a : "unavailable:no-P1-record",
                      isfinite(dv->best_serial) ? b2 : "unavailable:no-serial-record");
            sw_rx_csv(&o->csv_speed, r->cell);
            sw_rx_printf(&o->csv_speed, "\n");
        }
    }
    if (ratio_row > 0) {
        sw_rx_table_set(&t, ratio_row, 0, "new/old");
        for (int c = 0; c < dv->nthreads; c++) {
            double ratio = best_of(s, dv->name, "new", dv->threads[c]) / best_of(s, dv->name, "old", dv->threads[c]);
            char x[32];
            fmt_num(x, sizeof x, ratio, 3, "-");
            sw_rx_table_set(&t, ratio_row, c + 1, "%s", x);
        }
    }
    /* memory-bandwidth lower bound: the bytes a frame must stream over the
     * probe's measured bandwidth (the smallest bound among the P's records) */
    char bw_why[128] = "";
    sw_rx_table_set(&t, bw_row, 0, "bandwidth bound");
    for (int c = 0; c < dv->nthreads; c++) {
        double best = NAN, bytes = NAN, gbps = NAN;
        for (int i = 0; i < s->n; i++) {
            const rp_rec *r = &s->r[i];
            if (!r->ok || r->threads != dv->threads[c] || strcmp(r->dataset, dv->name))
                continue;
            double ms = r->stream_bytes / (r->bw_gbps * 1e9) * 1e3;
            if (isfinite(ms) && ms > 0 && (!isfinite(best) || ms < best)) {
                best = ms;
                bytes = r->stream_bytes;
                gbps = r->bw_gbps;
            } else if (!bw_why[0] && r->bw_reason[0]) {
                snprintf(bw_why, sizeof bw_why, "%s", r->bw_reason);
            }
        }
        if (isfinite(best))
            sw_rx_table_set(&t, bw_row, c + 1, "%.3f (%.1f MB @ %.1f GB/s)", best, bytes / 1e6, gbps);
        else
            sw_rx_table_set(&t, bw_row, c + 1, "unavailable");
    }
    if (!bw_why[0])
        snprintf(bw_why, sizeof bw_why, "measured");
    char title[512], note[768], bw_note[160];
    if (dv->max_rounds > 1)
        snprintf(title, sizeof title, "Frame time, %s: median ms (p25–p75) of all rounds' frames pooled (%d rounds)",
                 dv->name, dv->max_rounds);
    else
        snprintf(title, sizeof title, "Frame time, %s: median ms (p25–p75)", dv->name);
    snprintf(note, sizeof note, "%s%s%s%s%s", has_new && has_old ? "new/old: best new over best old median (< 1: new is faster). " : "",
             "bandwidth bound: ms a frame needs at least to stream its RLE volume axis and images at the probe's "
             "copy bandwidth",
             strcmp(bw_why, "measured") ? (snprintf(bw_note, sizeof bw_note, " (%s). ", bw_why), bw_note) : ". ",
             any_over ? "* oversubscribed: more threads than online CPUs. " : "",
             any_busy ? "†: the host was busy during some of the cell's runs (busy-host guard)." : "");
    emit(o, title, &t, note);
    snprintf(title, sizeof title, "Speedup, %s: self-relative / over the best serial", dv->name);
    if (isfinite(dv->best_serial))
        snprintf(note, sizeof note, "self-relative: T(P=1)/T(P) of the same row; best serial median %.3f ms.%s",
                 dv->best_serial, any_busy ? " †: a time behind the ratio was taken on a busy host." : "");
    else
        snprintf(note, sizeof note, "no serial record for this dataset: speedup over serial is n/a.");
    emit(o, title, &u, note);
    sw_rx_table_free(&t);
    sw_rx_table_free(&u);
    return 0;
}

static void val_cell(char *out, size_t n, const rp_val *v, double total)
{
    if (v->have)
        snprintf(out, n, "%.4g %.1f%% [%s]", v->v, total > 0 ? 100 * v->v / total : NAN, v->prov);
    else
        snprintf(out, n, "%s", v->prov);
}

static int breakdown_table(outputs *o, const rp_set *s, const ds_view *dv)
{
    table t;
    int nrows = 0, any_busy = 0;
    for (int l = 0; l < dv->nlabels; l++)
        for (int c = 0; c < dv->nthreads; c++)
            nrows += find(s, dv->name, dv->labels[l], dv->threads[c]) != NULL;
    if (sw_rx_table_init(&t, nrows + 1, 10, 0))
        return -1;
    const char *head[] = { "variant", "P", "total s", "busy", "memory stall", "barrier [measured]",
                           "lock [measured]", "flag [measured]", "idle [measured]", "imbalance" };
    const char *simhead[] = { "variant", "P", "total s", "busy", "memory stall", "barrier [simulated]",
                              "lock [simulated]", "flag [simulated]", "idle [simulated]", "imbalance" };
    if (dv->simulated)
        memcpy(head, simhead, sizeof head);
    for (int c = 0; c < 10; c++)
        sw_rx_table_set(&t, 0, c, "%s", head[c]);
    int row = 1;
    for (int l = 0; l < dv->nlabels; l++)
        for (int c = 0; c < dv->nthreads; c++) {
            const rp_rec *r = find(s, dv->name, dv->labels[l], dv->threads[c]);
            if (!r)
                continue;
            char b[160], m[160];
            val_cell(b, sizeof b, &r->busy, r->total_s);
            val_cell(m, sizeof m, &r->memory, r->total_s);
            sw_rx_table_set(&t, row, 0, "%s", r->label);
            sw_rx_table_set(&t, row, 1, "%d%s%s", r->threads, r->oversub ? "*" : "", busy_mark(r));
            any_busy |= r->ncontended > 0;
            sw_rx_table_set(&t, row, 2, "%.4g", r->total_s);
            sw_rx_table_set(&t, row, 3, "%s", b);
            if (isfinite(r->sim_data) && isfinite(r->sim_diff))    /* page machines: the paper's split */
                sw_rx_table_set(&t, row, 4, "%s (data wait %.4g, diffs %.4g)", m, r->sim_data, r->sim_diff);
            else
                sw_rx_table_set(&t, row, 4, "%s", m);
            for (int k = 0; k < K_COUNT; k++)
                sw_rx_table_set(&t, row, 5 + k, "%.4g %.1f%%", r->sync_s[k],
                          r->total_s > 0 ? 100 * r->sync_s[k] / r->total_s : 0.0);
            char im[32];
            fmt_num(im, sizeof im, r->imbalance, 2, "n/a");
            sw_rx_table_set(&t, row, 9, "%s", im);
            row++;
            sw_rx_csv(&o->csv_bd, dv->name);
            sw_rx_printf(&o->csv_bd, ",");
            sw_rx_csv(&o->csv_bd, r->label);
            sw_rx_printf(&o->csv_bd, ",%d,%.6f,", r->threads, r->total_s);
            const rp_val *vals[2] = { &r->busy, &r->memory };
            for (int q = 0; q < 2; q++) {
                if (vals[q]->have)
                    sw_rx_printf(&o->csv_bd, "%.6f,%.2f,", vals[q]->v, 100 * vals[q]->v / r->total_s);
                else
                    sw_rx_printf(&o->csv_bd, "%s,%s,", vals[q]->prov, vals[q]->prov);
                sw_rx_csv(&o->csv_bd, vals[q]->prov);
                sw_rx_printf(&o->csv_bd, ",");
            }
            double sync = 0;
            for (int k = 0; k < K_COUNT; k++) {
                sync += r->sync_s[k];
                sw_rx_printf(&o->csv_bd, "%.6f,%.2f,", r->sync_s[k], r->total_s > 0 ? 100 * r->sync_s[k] / r->total_s : 0.0);
            }
            sw_rx_printf(&o->csv_bd, "%.6f,%s,%s\n", sync, r->sim ? "simulated" : "measured", im);
        }
    char title[512];
    snprintf(title, sizeof title, "Time breakdown, %s: seconds summed over threads and timed frames", dv->name);
    char note[1400];
    snprintf(note, sizeof note, "%s%s",
             dv->simulated
                 ? "Simulated: busy cycles from the kernels' work counts at the machine's costs, memory stall from "
                   "its latencies (and contention), sync from the simulated waits; seconds at the machine's clock, "
                   "summed over simulated processors. On page machines (SVM) the memory stall holds the data wait "
                   "(remote page faults) and the diffs (write faults, twins, diffs at releases), as the paper's "
                   "Figures 21-22. Imbalance: max/mean per-processor composite time."
                 : "Percentages of the total (all phases plus idle, summed over threads). Sync is measured by the "
                   "instrumented waits; busy and memory stall carry their provenance, unavailable:<reason> where the "
                   "record has none. Memory stall 'clamped at 0': in some frames the busy model exceeded the "
                   "measured time, so memory is 0 there and busy keeps the model's value (the row then adds up to "
                   "more than 100%; the record keeps the negative residual). Imbalance: max/mean per-thread "
                   "composite time.",
             any_busy ? " †: the host was busy during some of this row's runs (busy-host guard): its seconds include "
                        "time other work took from it." : "");
    emit(o, title, &t, note);
    sw_rx_table_free(&t);
    return 0;
}

/* ---- plots ------------------------------------------------------------------------ */

typedef struct plotter {
    const char *gnuplot;
    char templates[1300];
    char reason[512];       /* why plots are skipped, or "" */
    char dir[1200];
    int written;
} plotter;

static int on_path(const char *prog)
{
    if (strchr(prog, '/'))
        return access(prog, X_OK) == 0;
    const char *path = getenv("PATH");
    if (!path)
        return 0;
    char buf[2048];
    while (*path) {
        const char *e = strchr(path, ':');
        size_t len = e ? (size_t)(e - path) : strlen(path);
        snprintf(buf, sizeof buf, "%.*s/%s", (int)len, path, prog);
        if (access(buf, X_OK) == 0)
            return 1;
        path += len + (e != NULL);
    }
    return 0;
}

static int has_templates(const char *dir)
{
    char p[1400];
    snprintf(p, sizeof p, "%s/speedup.gp", dir);
    return access(p, R_OK) == 0;
}

static void find_templates(plotter *pl, const char *given)
{
    char exe[1024], cand[1200];
    ssize_t n;
    if (given) {
        if (has_templates(given))
            snprintf(pl->templates, sizeof pl->templates, "%s", given);
        else
            snprintf(pl->reason, sizeof pl->reason, "no gnuplot templates (speedup.gp) in '%s'", given);
        return;
    }
    const char *env = getenv("SHEARBENCH_REPORTS");
    if (env && has_templates(env)) {
        snprintf(pl->templates, sizeof pl->templates, "%s", env);
        return;
    }
    if (has_templates("reports")) {
        snprintf(pl->templates, sizeof pl->templates, "reports");
        return;
    }
    if ((n = readlink("/proc/self/exe", exe, sizeof exe - 1)) > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash)
            *slash = '\0';
        static const char *const up[] = { "/../reports", "/../../reports", "/../share/shearbench/reports" };
        for (size_t i = 0; i < SW_ARRAY_LEN(up); i++) {
            snprintf(cand, sizeof cand, "%s%s", exe, up[i]);
            if (has_templates(cand)) {
                snprintf(pl->templates, sizeof pl->templates, "%s", cand);
                return;
            }
        }
    }
    snprintf(pl->reason, sizeof pl->reason,
             "gnuplot templates not found (reports/speedup.gp; set SHEARBENCH_REPORTS)");
}

/* Runs one template for one terminal (sw_rx_gnuplot). */
static int gp_run(plotter *pl, const char *tmpl, const char *vars, const char *out_base, const char *ext)
{
    char out[1400], script[1400], errf[1400], why[512];
    snprintf(out, sizeof out, "%s/%s.%s", pl->dir, out_base, ext);
    snprintf(script, sizeof script, "%s/%s", pl->templates, tmpl);
    snprintf(errf, sizeof errf, "%s/.gnuplot-errors", pl->dir);
    const char *term = !strcmp(ext, "svg") ? "svg size 800,480 dynamic enhanced font 'sans,12'"
                                           : "pngcairo size 1000,600 font 'sans,11'";
    if (sw_rx_gnuplot(pl->gnuplot, script, term, vars, out, errf, why, sizeof why) != 0) {
        if (!pl->reason[0])
            snprintf(pl->reason, sizeof pl->reason, "%s", why);
        return -1;
    }
    pl->written++;
    return 0;
}

static void gp_plot(plotter *pl, const char *tmpl, const char *vars, const char *base)
{
    if (pl->reason[0] && !pl->templates[0])
        return;
    gp_run(pl, tmpl, vars, base, "svg");
    gp_run(pl, tmpl, vars, base, "png");
}

static int write_text(const char *path, const sw_rx_buf *b, sw_error *err)
{
    if (b->oom)
        return sw_error_set(err, "out of memory building '%s'", path);
    return sw_write_file_atomic(path, b->s ? b->s : "", b->n, err);
}

static void plot_speedup(plotter *pl, const rp_set *s, const ds_view *dv, int index, sw_error *err)
{
    sw_rx_buf d = { 0 };
    int series = 0;
    for (int l = 0; l < dv->nlabels; l++) {
        if (dv->lvindex[l] == SW_VAR_SERIAL)
            continue;
        const rp_rec *one = find(s, dv->name, dv->labels[l], 1);
        double base = isfinite(dv->best_serial) ? dv->best_serial : one ? one->med : NAN;
        if (!isfinite(base))
            continue;
        char lab[128];
        sw_rx_gp_clean(lab, sizeof lab, dv->labels[l]);
        sw_rx_printf(&d, "%s\"%s\" x\n", series ? "\n\n" : "", lab);
        for (int c = 0; c < dv->nthreads; c++) {
            const rp_rec *r = find(s, dv->name, dv->labels[l], dv->threads[c]);
            if (r)
                sw_rx_printf(&d, "%d %.6f\n", r->threads, base / r->med);
        }
        series++;
    }
    if (!series) {
        free(d.s);
        return;
    }
    char dat[1600], base[300], vars[2048], title[300], name[256];
    snprintf(base, sizeof base, "speedup-%d", index);
    snprintf(dat, sizeof dat, "%s/%s.dat", pl->dir, base);
    if (write_text(dat, &d, err) == 0) {
        sw_rx_gp_clean(name, sizeof name, dv->name);
        snprintf(title, sizeof title, "Speedup over %s, %s", isfinite(dv->best_serial) ? "the best serial" : "P=1",
                 name);
        snprintf(vars, sizeof vars, "datafile='%s'; nseries=%d; plottitle='%s'; maxp=%d", dat, series, title,
                 dv->threads[dv->nthreads - 1]);
        gp_plot(pl, "speedup.gp", vars, base);
    }
    free(d.s);
}

static void plot_breakdown(plotter *pl, const rp_set *s, const ds_view *dv, int index, sw_error *err)
{
    int split = 1, rows = 0;
    for (int i = 0; i < s->n; i++)
        if (s->r[i].ok && !strcmp(s->r[i].dataset, dv->name) && (!s->r[i].busy.have || !s->r[i].memory.have))
            split = 0;
    sw_rx_buf d = { 0 };
    if (split)
        sw_rx_printf(&d, "label busy memory barrier lock flag idle\n");
    else
        sw_rx_printf(&d, "label \"busy+memory (not split: derived total-sync)\" barrier lock flag idle\n");
    for (int l = 0; l < dv->nlabels; l++)
        for (int c = 0; c < dv->nthreads; c++) {
            const rp_rec *r = find(s, dv->name, dv->labels[l], dv->threads[c]);
            if (!r)
                continue;
            char lab[128];
            sw_rx_gp_clean(lab, sizeof lab, r->label);
            double sync = 0;
            for (int k = 0; k < K_COUNT; k++)
                sync += r->sync_s[k];
            sw_rx_printf(&d, "\"%s P=%d\"", lab, r->threads);
            if (split)
                sw_rx_printf(&d, " %.6f %.6f", r->busy.v, r->memory.v);
            else
                sw_rx_printf(&d, " %.6f", SW_MAX(0.0, r->total_s - sync));
            for (int k = 0; k < K_COUNT; k++)
                sw_rx_printf(&d, " %.6f", r->sync_s[k]);
            sw_rx_printf(&d, "\n");
            rows++;
        }
    char dat[1600], base[300], vars[2048], title[300], name[256];
    snprintf(base, sizeof base, "breakdown-%d", index);
    snprintf(dat, sizeof dat, "%s/%s.dat", pl->dir, base);
    if (rows && write_text(dat, &d, err) == 0) {
        sw_rx_gp_clean(name, sizeof name, dv->name);
        snprintf(title, sizeof title, "Cumulative time over threads, %s", name);
        snprintf(vars, sizeof vars, "datafile='%s'; ncols=%d; plottitle='%s'", dat, split ? 7 : 6, title);
        gp_plot(pl, "breakdown.gp", vars, base);
    }
    free(d.s);
}

/* The --dump-profile CSV: row,cost,cumulative,thread. Boundaries are the
 * rows where the owning thread changes. */
static int plot_profile(plotter *pl, const char *csv, sw_error *err)
{
    FILE *f = fopen(csv, "r");
    if (!f)
        return sw_error_set(err, "--profile: cannot open '%s': %s", csv, strerror(errno));
    char line[256];
    sw_rx_buf d = { 0 };
    char bounds[2048] = "";
    int lineno = 0, prev_t = -1, rows = 0, rc = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        if (lineno == 1) {
            if (strncmp(line, "row,cost,cumulative,thread", 26)) {
                rc = sw_error_set(err, "--profile '%s':1: expected the header row,cost,cumulative,thread", csv);
                break;
            }
            continue;
        }
        int v, t;
        unsigned long long cost, cum;
        if (sscanf(line, "%d,%llu,%llu,%d", &v, &cost, &cum, &t) != 4) {
            rc = sw_error_set(err, "--profile '%s':%d: expected row,cost,cumulative,thread", csv, lineno);
            break;
        }
        if (prev_t >= 0 && t != prev_t && strlen(bounds) + 16 < sizeof bounds)
            snprintf(bounds + strlen(bounds), sizeof bounds - strlen(bounds), "%s%d", bounds[0] ? " " : "", v);
        prev_t = t;
        sw_rx_printf(&d, "%d %llu %llu %d\n", v, cost, cum, t);
        rows++;
    }
    fclose(f);
    if (rc == 0 && rows == 0)
        rc = sw_error_set(err, "--profile '%s': no rows", csv);
    if (rc == 0) {
        char dat[1400], vars[4096];
        snprintf(dat, sizeof dat, "%s/profile.dat", pl->dir);
        if (write_text(dat, &d, err) == 0) {
            snprintf(vars, sizeof vars, "datafile='%s'; bounds='%s'; plottitle='Per-row profile and cumulative profile'",
                     dat, bounds);
            gp_plot(pl, "profile.gp", vars, "profile");
        } else {
            rc = -1;
        }
    }
    free(d.s);
    return rc;
}

/* Whether record g has a last frame of dataset ds and is the first such
 * record with its frame_key (the frame it ends on). */
static int opens_frame_group(const rp_set *s, const char *ds, int g)
{
    for (int k = 0; k <= g; k++) {
        const rp_rec *r = &s->r[k];
        if (r->ok && !strcmp(r->dataset, ds) && r->checksum[0] && !strcmp(r->frame_key, s->r[g].frame_key))
            return k == g;
    }
    return 0;
}

/* Rendered frames of a dataset: whether every cell's last frame has the same
 * checksum (the variants must agree bit for bit), and a contact sheet of the
 * distinct images the records name. Returns the sheet's base name or NULL. */
static const char *frames_section(outputs *o, plotter *pl, const rp_set *s, const ds_view *dv, int index,
                                  char *base, size_t nbase)
{
    const char *paths[16];
    int npaths = 0, groups = 0, any = 0;
    /* one comparison per last frame (frame_key), opened by its first record */
    for (int g = 0; g < s->n; g++)
        groups += opens_frame_group(s, dv->name, g);
    for (int g = 0; g < s->n; g++) {
        if (!opens_frame_group(s, dv->name, g))
            continue;
        const rp_rec *gr = &s->r[g];
        const char *first = gr->checksum;
        int cells = 0, differ = 0;
        for (int i = g; i < s->n; i++) {
            const rp_rec *r = &s->r[i];
            if (!r->ok || strcmp(r->dataset, dv->name) || !r->checksum[0] || strcmp(r->frame_key, gr->frame_key))
                continue;
            cells++;
            differ += strcmp(first, r->checksum) != 0;
        }
        char note[800], which[200] = "";
        if (groups > 1)
            snprintf(which, sizeof which, " (%.160s)", gr->frame_key);
        if (differ)
            snprintf(note, sizeof note, "Last frame, %s%s: %d of %d cells differ from the first cell's checksum %s "
                     "(the variants should agree bit for bit).", dv->name, which, differ, cells, first);
        else
            snprintf(note, sizeof note, "Last frame, %s%s: all %d cells rendered the bit-identical image (checksum %s).",
                     dv->name, which, cells, first);
        sw_rx_printf(&o->term, "\n%s\n", note);
        sw_rx_md(&o->md, note);
        sw_rx_printf(&o->md, "\n\n");
        sw_rx_printf(&o->html, "<p>");
        sw_rx_html(&o->html, note);
        sw_rx_printf(&o->html, "</p>\n");
        any = 1;
    }
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (!r->ok || strcmp(r->dataset, dv->name) || !r->checksum[0])
            continue;
        if (r->image[0] && npaths < 16) {
            int seen = 0;
            for (int k = 0; k < npaths; k++)
                seen |= !strcmp(paths[k], r->image);
            if (!seen && access(r->image, R_OK) == 0)
                paths[npaths++] = r->image;
        }
    }
    if (!any)
        return NULL;
    if (!npaths || sw_mkdir_p(pl->dir, NULL) != 0)
        return NULL;
    sw_image imgs[16];
    const sw_image *ptrs[16];
    int n = 0;
    for (int k = 0; k < npaths; k++) {
        sw_image im = SW_IMAGE_INIT;
        if (sw_image_read(paths[k], &im, NULL) == 0) {
            imgs[n] = im;
            ptrs[n] = &imgs[n];
            n++;
        }
    }
    const char *ret = NULL;
    if (n) {
        char path[1600];
        snprintf(base, nbase, "frames-%d", index);
        snprintf(path, sizeof path, "%s/%s.png", pl->dir, base);
        if (sw_image_contact_sheet(path, ptrs, n, 4, 256, NULL) == 0)
            ret = base;
    }
    for (int k = 0; k < n; k++)
        sw_image_free(&imgs[k]);
    return ret;
}

static void html_embed(sw_rx_buf *h, const plotter *pl, const char *base, const char *caption)
{
    char path[1500];
    snprintf(path, sizeof path, "%s/%s.svg", pl->dir, base);
    FILE *f = fopen(path, "rb");
    const char *mime = "svg";
    if (!f) {
        snprintf(path, sizeof path, "%s/%s.png", pl->dir, base);
        f = fopen(path, "rb");
        mime = "png";
    }
    if (!f)
        return;
    sw_rx_buf raw = { 0 };
    char buf[8192];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        sw_rx_put(&raw, buf, n);
    fclose(f);
    if (!raw.s) {
        free(raw.s);
        return;
    }
    sw_rx_printf(h, "<figure>\n");
    if (!strcmp(mime, "svg")) {
        /* inline: drop the XML prolog and DOCTYPE before <svg */
        const char *start = strstr(raw.s, "<svg");
        if (start)
            sw_rx_put(h, start, strlen(start));
    } else {
        static const char b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        sw_rx_printf(h, "<img alt=\"");
        sw_rx_html(h, caption);
        sw_rx_printf(h, "\" src=\"data:image/png;base64,");
        const unsigned char *p = (const unsigned char *)raw.s;
        for (size_t i = 0; i < raw.n; i += 3) {
            unsigned v = (unsigned)p[i] << 16 | (i + 1 < raw.n ? (unsigned)p[i + 1] << 8 : 0) |
                         (i + 2 < raw.n ? p[i + 2] : 0);
            char q[4] = { b64[v >> 18 & 63], b64[v >> 12 & 63], i + 1 < raw.n ? b64[v >> 6 & 63] : '=',
                          i + 2 < raw.n ? b64[v & 63] : '=' };
            sw_rx_put(h, q, 4);
        }
        sw_rx_printf(h, "\">\n");
    }
    sw_rx_printf(h, "<figcaption>");
    sw_rx_html(h, caption);
    sw_rx_printf(h, "</figcaption>\n</figure>\n");
    free(raw.s);
}

/* ---- simulated memory behaviour (the paper's Figures 7-9, 16-18) ------------------ */

/* Misses per 1000 references of one class (k < SW_RSIM_KINDS), all misses
 * (k == SW_RSIM_KINDS) or upgrades (k == SW_RSIM_KINDS + 1). */
static double per_kref(const rp_rec *r, int k)
{
    double x = k < SW_RSIM_KINDS ? r->kind[k] : k == SW_RSIM_KINDS ? r->misses : r->upgrades;
    return r->refs > 0 ? 1000.0 * x / r->refs : NAN;
}

static int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Which records make one table: same dataset and machine, and the same
 * values of the geometry fields the table does not vary. */
enum { SIM_BY_P, SIM_BY_LINE };

static int same_group(const rp_rec *a, const rp_rec *b, int by)
{
    if (!a->sim || !b->sim || !a->ok || !b->ok || strcmp(a->base_dataset, b->base_dataset) ||
        strcmp(a->machine, b->machine) || a->cache != b->cache || a->assoc != b->assoc)
        return 0;
    return by == SIM_BY_P ? a->line == b->line : a->threads == b->threads;
}

static int rec_order(const rp_rec *a, const rp_rec *b, int by)
{
    if (a->vindex != b->vindex)
        return a->vindex - b->vindex;
    if (by == SIM_BY_P)
        return a->threads - b->threads;
    return (int)a->line - (int)b->line;
}

static void plot_misses(plotter *pl, const rp_rec *const *rows, int n, int by, const char *title, int index,
                        sw_error *err)
{
    if (pl->reason[0])
        return;
    sw_rx_buf d = { 0 };
    sw_rx_printf(&d, "label");
    for (int k = 0; k < SW_RSIM_KINDS; k++)
        sw_rx_printf(&d, " \"%s\"", sim_kind_titles[k]);
    sw_rx_printf(&d, " upgrades\n");
    for (int i = 0; i < n; i++) {
        char lab[128];
        sw_rx_gp_clean(lab, sizeof lab, rows[i]->variant);
        if (by == SIM_BY_P)
            sw_rx_printf(&d, "\"%s P=%d\"", lab, rows[i]->threads);
        else
            sw_rx_printf(&d, "\"%s %u B\"", lab, rows[i]->line);
        for (int k = 0; k <= SW_RSIM_KINDS + 1; k++)
            if (k != SW_RSIM_KINDS)
                sw_rx_printf(&d, " %.6f", per_kref(rows[i], k));
        sw_rx_printf(&d, "\n");
    }
    char dat[1600], base[64], vars[4096], t[400];
    snprintf(base, sizeof base, "sim-misses-%d", index);
    snprintf(dat, sizeof dat, "%s/%s.dat", pl->dir, base);
    if (write_text(dat, &d, err) == 0) {
        sw_rx_gp_clean(t, sizeof t, title);
        snprintf(vars, sizeof vars, "datafile='%s'; ncols=%d; plottitle='%s'; ylab='misses per 1000 references'",
                 dat, SW_RSIM_KINDS + 2, t);
        gp_plot(pl, "misses.gp", vars, base);
    }
    free(d.s);
}

/* Miss breakdown tables: by P at each geometry (Figures 7, 16), and by line
 * size at each P where the records vary the line (8, 17). */
static int sim_miss_tables(outputs *o, plotter *pl, const rp_set *s, int by, int *index, sw_error *err)
{
    const rp_rec **rows = calloc((size_t)s->n + 1, sizeof *rows);
    char *done = calloc((size_t)s->n + 1, 1);
    if (!rows || !done) {
        free(rows);
        free(done);
        return -1;
    }
    for (int i = 0; i < s->n; i++) {
        if (done[i] || !s->r[i].sim || !s->r[i].ok)
            continue;
        int n = 0;
        for (int j = i; j < s->n; j++)
            if (!done[j] && same_group(&s->r[i], &s->r[j], by)) {
                rows[n++] = &s->r[j];
                done[j] = 1;
            }
        /* a table needs the dimension it is about to vary */
        int distinct = 0;
        for (int a = 0; a < n; a++) {
            int seen = 0;
            for (int b = 0; b < a; b++)
                seen |= by == SIM_BY_P ? rows[b]->threads == rows[a]->threads : rows[b]->line == rows[a]->line;
            distinct += !seen;
        }
        if (distinct < 2)
            continue;
        for (int a = 1; a < n; a++)
            for (int b = a; b > 0 && rec_order(rows[b - 1], rows[b], by) > 0; b--) {
                const rp_rec *t = rows[b];
                rows[b] = rows[b - 1];
                rows[b - 1] = t;
            }
        table t;
        if (sw_rx_table_init(&t, n + 1, 11, 0)) {
            free(rows);
            free(done);
            return -1;
        }
        const char *head[11] = { "variant", by == SIM_BY_P ? "P" : "line B", "refs/frame", "miss rate",
                                 "cold", "capacity", "conflict", "true sharing", "false sharing", "all misses",
                                 "upgrades" };
        for (int c = 0; c < 11; c++)
            sw_rx_table_set(&t, 0, c, "%s", head[c]);
        for (int a = 0; a < n; a++) {
            const rp_rec *r = rows[a];
            sw_rx_table_set(&t, a + 1, 0, "%s", r->variant);
            if (by == SIM_BY_P)
                sw_rx_table_set(&t, a + 1, 1, "%d", r->threads);
            else
                sw_rx_table_set(&t, a + 1, 1, "%u", r->line);
            sw_rx_table_set(&t, a + 1, 2, "%.0f", r->refs / r->sim_frames);
            sw_rx_table_set(&t, a + 1, 3, "%.3f%%", r->refs > 0 ? 100 * r->misses / r->refs : NAN);
            for (int k = 0; k <= SW_RSIM_KINDS + 1; k++)
                sw_rx_table_set(&t, a + 1, 4 + k, "%.3f", per_kref(r, k));
        }
        char title[600], note[600];
        const rp_rec *r0 = rows[0];
        if (by == SIM_BY_P)
            snprintf(title, sizeof title, "Misses by type vs P, %s on %s (%llu KB, %u B lines, %u-way) [simulated]",
                     r0->base_dataset, r0->machine, (unsigned long long)(r0->cache / 1024), r0->line, r0->assoc);
        else
            snprintf(title, sizeof title, "Misses by type vs line size, %s on %s at P=%d (%llu KB, %u-way) [simulated]",
                     r0->base_dataset, r0->machine, r0->threads, (unsigned long long)(r0->cache / 1024), r0->assoc);
        snprintf(note, sizeof note, "Misses per 1000 references at the coherent level, all simulated processors, "
                 "over %d frame%s (the paper's Figures %s). Upgrades (write hits that invalidated other copies) "
                 "are apart, not in 'all misses'.", r0->sim_frames, r0->sim_frames > 1 ? "s" : "",
                 by == SIM_BY_P ? "7 and 16" : "8 and 17");
        emit(o, title, &t, note);
        sw_rx_table_free(&t);
        plot_misses(pl, rows, n, by, title, *index, err);
        char base[64], p[1500];
        snprintf(base, sizeof base, "sim-misses-%d", *index);
        snprintf(p, sizeof p, "%s/%s.svg", pl->dir, base);
        if (!pl->reason[0] && access(p, R_OK) == 0) {
            sw_rx_printf(&o->md, "![");
            sw_rx_md(&o->md, title);
            sw_rx_printf(&o->md, "](plots/%s.svg)\n\n", base);
            html_embed(&o->html, pl, base, title);
        }
        (*index)++;
    }
    free(rows);
    free(done);
    return 0;
}

/* A record's working set: the knee it recorded (sim.working_set, the rule
 * stated there); for records without one, the smallest swept cache size
 * that removes 90% of the misses the sweep can remove (from its smallest to
 * its largest size). NAN without a sweep of at least two sizes. */
static double working_set(const rp_rec *r)
{
    if (isfinite(r->ws_knee))
        return r->ws_knee;
    if (r->nsweep < 2)
        return NAN;
    double lo = INFINITY, hi = -INFINITY, at_lo = NAN, at_hi = NAN;
    for (int i = 0; i < r->nsweep; i++) {
        if (r->sw_size[i] < lo) {
            lo = r->sw_size[i];
            at_lo = r->sw_rate[i];
        }
        if (r->sw_size[i] > hi) {
            hi = r->sw_size[i];
            at_hi = r->sw_rate[i];
        }
    }
    double limit = at_hi + 0.1 * (at_lo - at_hi), best = hi;
    for (int i = 0; i < r->nsweep; i++)
        if (r->sw_rate[i] <= limit && r->sw_size[i] < best)
            best = r->sw_size[i];
    return best;
}

static void fmt_size(char *out, size_t n, double bytes)
{
    if (!isfinite(bytes))
        snprintf(out, n, "-");
    else if (bytes >= 1048576 && fmod(bytes, 1048576) == 0)
        snprintf(out, n, "%.0f MB", bytes / 1048576);
    else if (bytes >= 1024)
        snprintf(out, n, "%.4g KB", bytes / 1024);
    else
        snprintf(out, n, "%.0f B", bytes);
}

/* Working-set curves (Figures 9, 18): miss rate against cache size from the
 * one-pass sweeps, one column per variant x P. */
static int sim_workingset_tables(outputs *o, plotter *pl, const rp_set *s, int *index, sw_error *err)
{
    const rp_rec **cols = calloc((size_t)s->n + 1, sizeof *cols);
    char *done = calloc((size_t)s->n + 1, 1);
    if (!cols || !done) {
        free(cols);
        free(done);
        return -1;
    }
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r0 = &s->r[i];
        if (done[i] || !r0->sim || !r0->ok || r0->nsweep < 2)
            continue;
        int n = 0;
        double sizes[SW_RSIM_SWEEP * 4];
        int ns = 0;
        for (int j = i; j < s->n; j++) {
            const rp_rec *r = &s->r[j];
            if (done[j] || !r->sim || !r->ok || r->nsweep < 2 || strcmp(r->base_dataset, r0->base_dataset) ||
                strcmp(r->machine, r0->machine) || r->line != r0->line || r->assoc != r0->assoc)
                continue;
            done[j] = 1;
            cols[n++] = r;
            for (int k = 0; k < r->nsweep; k++) {
                int seen = 0;
                for (int q = 0; q < ns; q++)
                    seen |= sizes[q] == r->sw_size[k];
                if (!seen && ns < (int)SW_ARRAY_LEN(sizes))
                    sizes[ns++] = r->sw_size[k];
            }
        }
        qsort(sizes, (size_t)ns, sizeof *sizes, cmp_dbl);
        for (int a = 1; a < n; a++)
            for (int b = a; b > 0 && rec_order(cols[b - 1], cols[b], SIM_BY_P) > 0; b--) {
                const rp_rec *t = cols[b];
                cols[b] = cols[b - 1];
                cols[b - 1] = t;
            }
        int nc = SW_MIN(n, 62);
        table t;
        if (sw_rx_table_init(&t, ns + 2, nc + 1, 0)) {
            free(cols);
            free(done);
            return -1;
        }
        sw_rx_table_set(&t, 0, 0, "cache size \\ variant, P");
        for (int c = 0; c < nc; c++)
            sw_rx_table_set(&t, 0, c + 1, "%s P=%d", cols[c]->variant, cols[c]->threads);
        sw_rx_buf d = { 0 };
        for (int c = 0; c < nc; c++) {
            sw_rx_printf(&d, "%s\"%s P=%d\" x\n", c ? "\n\n" : "", cols[c]->variant, cols[c]->threads);
            for (int k = 0; k < cols[c]->nsweep; k++) {
                /* sweep points come in the order given; the plot wants them sorted */
                double best = INFINITY, rate = NAN, prev = k ? 0 : -1;
                (void)prev;
                for (int q = 0; q < cols[c]->nsweep; q++) {
                    int rank = 0;
                    for (int z = 0; z < cols[c]->nsweep; z++)
                        rank += cols[c]->sw_size[z] < cols[c]->sw_size[q];
                    if (rank == k) {
                        best = cols[c]->sw_size[q];
                        rate = cols[c]->sw_rate[q];
                    }
                }
                if (isfinite(best))
                    sw_rx_printf(&d, "%.0f %.6f\n", best, 100 * rate);
            }
        }
        for (int k = 0; k < ns; k++) {
            char sz[32];
            fmt_size(sz, sizeof sz, sizes[k]);
            sw_rx_table_set(&t, k + 1, 0, "%s", sz);
            for (int c = 0; c < nc; c++) {
                sw_rx_table_set(&t, k + 1, c + 1, "-");
                for (int q = 0; q < cols[c]->nsweep; q++)
                    if (cols[c]->sw_size[q] == sizes[k])
                        sw_rx_table_set(&t, k + 1, c + 1, "%.3f%%", 100 * cols[c]->sw_rate[q]);
            }
        }
        sw_rx_table_set(&t, ns + 1, 0, "working set");
        for (int c = 0; c < nc; c++) {
            char sz[32];
            fmt_size(sz, sizeof sz, working_set(cols[c]));
            sw_rx_table_set(&t, ns + 1, c + 1, "%s", sz);
        }
        char title[600];
        snprintf(title, sizeof title, "Miss rate vs cache size, %s on %s (%u B lines, %u-way) [simulated]",
                 r0->base_dataset, r0->machine, r0->line, r0->assoc);
        emit(o, title, &t,
             "Misses over references (4-byte words) at the classified level, per-processor cache of the given "
             "size, from one simulated execution counted for every size at once (the paper's Figures 9 and 18); "
             "the steady frames' rates where the records give the first frames apart. Working set: the knee each "
             "record gives (sim.working_set: the size farthest below the chord of the curve, miss rate against "
             "log2 size), or for records without one the smallest size that removes 90% of the misses removable "
             "between the smallest and the largest size swept.");
        sw_rx_table_free(&t);
        char dat[1600], base[64], vars[2048], tt[400];
        snprintf(base, sizeof base, "sim-workingset-%d", *index);
        snprintf(dat, sizeof dat, "%s/%s.dat", pl->dir, base);
        if (!pl->reason[0] && write_text(dat, &d, err) == 0) {
            sw_rx_gp_clean(tt, sizeof tt, title);
            snprintf(vars, sizeof vars, "datafile='%s'; nseries=%d; plottitle='%s'", dat, nc, tt);
            gp_plot(pl, "workingset.gp", vars, base);
            char p[1500];
            snprintf(p, sizeof p, "%s/%s.svg", pl->dir, base);
            if (access(p, R_OK) == 0) {
                sw_rx_printf(&o->md, "![");
                sw_rx_md(&o->md, title);
                sw_rx_printf(&o->md, "](plots/%s.svg)\n\n", base);
                html_embed(&o->html, pl, base, title);
            }
        }
        free(d.s);
        (*index)++;
    }
    free(cols);
    free(done);
    return 0;
}

/* The paper's findings, judged on the records at hand (sections 3.4 and
 * 5.2-5.4): (a) new has far fewer true-sharing misses than old at P >= 16,
 * (b) new's working set shrinks with P, (c) old's does not. Thresholds are
 * stated in the text; nothing here knows what the paper's numbers were. */
static void sim_findings(sw_rx_buf *b, const rp_set *s)
{
    /* (a) */
    int pairs = 0, below = 0, far = 0;
    double worst = NAN, best = NAN;
    sw_rx_buf detail = { 0 };
    for (int i = 0; i < s->n; i++) {
        const rp_rec *nw = &s->r[i];
        if (!nw->sim || !nw->ok || nw->threads < 16 || strcmp(nw->variant, "new"))
            continue;
        for (int j = 0; j < s->n; j++) {
            const rp_rec *od = &s->r[j];
            /* the same run settings: same matrix and frame count, so two files
             * loaded together are not compared across experiments */
            if (!od->sim || !od->ok || strcmp(od->variant, "old") || od->threads != nw->threads ||
                !same_group(nw, od, SIM_BY_P) || od->line != nw->line || od->sim_frames != nw->sim_frames ||
                strcmp(od->matrix, nw->matrix))
                continue;
            /* per frame, so cells of different lengths compare */
            double tn = nw->kind[3] / nw->sim_frames, to = od->kind[3] / od->sim_frames;
            double ratio = to > 0 ? tn / to : (tn > 0 ? INFINITY : NAN);
            pairs++;
            below += ratio < 1;
            far += ratio <= 0.5;
            if (isfinite(ratio) || isinf(ratio)) {
                worst = isfinite(worst) || isinf(worst) ? SW_MAX(worst, ratio) : ratio;
                best = isfinite(best) ? SW_MIN(best, ratio) : ratio;
            }
            sw_rx_printf(&detail, "%s%s on %s, %u B lines, P=%d%s%s: %.0f vs %.0f a frame (new/old %.3f)",
                      detail.n ? "; " : "", nw->base_dataset, nw->machine, nw->line, nw->threads,
                      nw->matrix[0] ? ", matrix " : "", nw->matrix, tn, to, ratio);
            break;
        }
    }
    sw_rx_printf(b, "(a) True-sharing misses of new far below old at P ≥ 16 (taken as: new/old ratio of "
                 "true-sharing misses per frame at most 0.5): ");
    if (!pairs)
        sw_rx_printf(b, "cannot be judged here: no old and new simulated records at the same P ≥ 16, machine and "
                     "cache geometry.\n\n");
    else
        sw_rx_printf(b, "%s. %d comparison%s; new/old from %.3f to %.3f; %d of them below 1, %d at most 0.5. %s.\n\n",
                  far == pairs ? "holds" : below == pairs ? "partly holds: new is below old, but not by half everywhere"
                                                          : "does not hold",
                  pairs, pairs > 1 ? "s" : "", best, worst, below, far, detail.s ? detail.s : "");
    free(detail.s);
    /* (b), (c) */
    const char *vars[2] = { "new", "old" };
    for (int v = 0; v < 2; v++) {
        sw_rx_buf det = { 0 };
        int groups = 0, shrink = 0, monotone = 0;
        for (int i = 0; i < s->n; i++) {
            const rp_rec *r0 = &s->r[i];
            if (!r0->sim || !r0->ok || r0->nsweep < 2 || strcmp(r0->variant, vars[v]))
                continue;
            /* the first record of its group leads it */
            int first = 1;
            for (int j = 0; j < i && first; j++) {
                const rp_rec *q = &s->r[j];
                first = !(q->sim && q->ok && q->nsweep >= 2 && !strcmp(q->variant, vars[v]) &&
                          !strcmp(q->base_dataset, r0->base_dataset) && !strcmp(q->machine, r0->machine) &&
                          q->line == r0->line && q->assoc == r0->assoc);
            }
            if (!first)
                continue;
            int ps[64], np = 0;
            double ws[64];
            for (int j = i; j < s->n && np < 64; j++) {
                const rp_rec *q = &s->r[j];
                if (q->sim && q->ok && q->nsweep >= 2 && !strcmp(q->variant, vars[v]) &&
                    !strcmp(q->base_dataset, r0->base_dataset) && !strcmp(q->machine, r0->machine) &&
                    q->line == r0->line && q->assoc == r0->assoc) {
                    ps[np] = q->threads;
                    ws[np++] = working_set(q);
                }
            }
            for (int a = 1; a < np; a++)
                for (int c = a; c > 0 && ps[c - 1] > ps[c]; c--) {
                    int tp = ps[c];
                    double tw = ws[c];
                    ps[c] = ps[c - 1];
                    ws[c] = ws[c - 1];
                    ps[c - 1] = tp;
                    ws[c - 1] = tw;
                }
            if (np < 2 || ps[0] == ps[np - 1])
                continue;
            groups++;
            int mono = 1;
            for (int a = 1; a < np; a++)
                mono &= ws[a] <= ws[a - 1];
            shrink += ws[np - 1] < ws[0];
            monotone += mono && ws[np - 1] < ws[0];
            sw_rx_printf(&det, "%s%s on %s:", det.n ? "; " : "", r0->base_dataset, r0->machine);
            for (int a = 0; a < np; a++) {
                char sz[32];
                fmt_size(sz, sizeof sz, ws[a]);
                sw_rx_printf(&det, " P=%d %s", ps[a], sz);
            }
        }
        if (v == 0)
            sw_rx_printf(b, "(b) New's working set shrinks with P (working set: the knee each record gives, or the "
                         "smallest swept size removing 90%% of the removable misses for records without one; "
                         "shrinking: smaller at the largest P than at the smallest): ");
        else
            sw_rx_printf(b, "(c) Old's working set does not shrink with P (same measure): ");
        if (!groups)
            sw_rx_printf(b, "cannot be judged here: no %s records with a cache sweep at two or more P.\n\n", vars[v]);
        else if (v == 0)
            sw_rx_printf(b, "%s (%d of %d sweep%s shrink, %d of them at every step). %s.\n\n",
                      shrink == groups ? "holds" : shrink ? "partly holds" : "does not hold", shrink, groups,
                      groups > 1 ? "s" : "", monotone, det.s ? det.s : "");
        else
            sw_rx_printf(b, "%s (%d of %d sweep%s shrink). %s.\n\n",
                      shrink == 0 ? "holds" : shrink == groups ? "does not hold: old's shrinks too" : "partly holds",
                      shrink, groups, groups > 1 ? "s" : "", det.s ? det.s : "");
        free(det.s);
    }
}

static int sim_sections(outputs *o, plotter *pl, const rp_set *s, sw_error *err)
{
    int any = 0;
    for (int i = 0; i < s->n; i++)
        any |= s->r[i].sim && s->r[i].ok;
    if (!any)
        return 0;
    sw_rx_printf(&o->md, "## Simulated memory behaviour\n\n");
    sw_rx_printf(&o->html, "<h2>Simulated memory behaviour</h2>\n");
    sw_rx_printf(&o->term, "\nSimulated memory behaviour\n");
    sw_rx_buf f = { 0 };
    sim_findings(&f, s);
    if (f.oom) {
        free(f.s);
        return -1;
    }
    sw_rx_printf(&o->md, "### Do the paper's findings hold here? [simulated]\n\n");
    sw_rx_md_paras(&o->md, f.s);              /* one paragraph per finding */
    sw_rx_printf(&o->html, "<h3>Do the paper's findings hold here? [simulated]</h3>\n<p>");
    sw_rx_html(&o->html, f.s);
    sw_rx_printf(&o->html, "</p>\n");
    sw_rx_printf(&o->term, "\nFindings [simulated]\n%s", f.s);
    free(f.s);
    int index = 0;
    if (sim_miss_tables(o, pl, s, SIM_BY_P, &index, err) || sim_miss_tables(o, pl, s, SIM_BY_LINE, &index, err))
        return -1;
    index = 0;
    if (sim_workingset_tables(o, pl, s, &index, err))
        return -1;
    /* one CSV row per simulated record, every count, for a spreadsheet */
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (!r->sim || !r->ok)
            continue;
        sw_rx_csv(&o->csv_sim, r->base_dataset);
        sw_rx_printf(&o->csv_sim, ",");
        sw_rx_csv(&o->csv_sim, r->machine);
        sw_rx_printf(&o->csv_sim, ",%s,%d,%llu,%u,%u,%d,%.0f,%.0f", r->variant, r->threads, (unsigned long long)r->cache,
                  r->line, r->assoc, r->sim_frames, r->refs, r->misses);
        for (int k = 0; k < SW_RSIM_KINDS; k++)
            sw_rx_printf(&o->csv_sim, ",%.0f", r->kind[k]);
        sw_rx_printf(&o->csv_sim, ",%.0f,%.6f,", r->upgrades, r->med);
        char ws[32];
        fmt_size(ws, sizeof ws, working_set(r));
        sw_rx_csv(&o->csv_sim, ws);
        sw_rx_printf(&o->csv_sim, "\n");
    }
    return 0;
}

/* ---- trust paragraphs: builds, a busy host, host speed, the P = 1 check --------- */

/* One paragraph in all three texts (terminal: wrapped by nothing, indented). */
static void para(sw_rx_buf *term, sw_rx_buf *md, sw_rx_buf *html, const char *text)
{
    if (term)
        sw_rx_printf(term, "\n%s\n", text);
    if (md) {
        sw_rx_md(md, text);
        sw_rx_printf(md, "\n\n");
    }
    if (html) {
        sw_rx_printf(html, "<p>");
        sw_rx_html(html, text);
        sw_rx_printf(html, "</p>\n");
    }
}

static void builds_para(outputs *o, const rp_set *s)
{
    sw_rx_buf b = { 0 };
    if (s->nbuilds == 1 && !s->build_more) {
        sw_rx_printf(&b, "Build: %s.", s->build_line[0]);
    } else if (s->nbuilds > 1) {
        sw_rx_printf(&b, "These records come from %d different builds%s:", s->nbuilds + s->build_more,
                     s->build_more ? " (the first 8 listed)" : "");
        for (int k = 0; k < s->nbuilds; k++)
            sw_rx_printf(&b, "%s %s (%d record%s)", k ? ";" : "", s->build_line[k], s->build_records[k],
                         s->build_records[k] == 1 ? "" : "s");
        sw_rx_printf(&b, ". Times of different builds are compared here as if they were one.");
    }
    if (b.s)
        para(&o->term, &o->md, &o->html, b.s);
    free(b.s);
}

/* Runs (ok rounds of native cells) and how many the guard flagged. */
static void busy_para(outputs *o, const rp_set *s, sw_report_summary *sum)
{
    int runs = 0, busy = 0;
    const char *why = NULL;
    for (int i = 0; i < s->n; i++)
        for (int k = 0; k < s->r[i].nrounds && !s->r[i].sim; k++) {
            const rp_round *rd = &s->r[i].rounds[k];
            if (!rd->ok)
                continue;
            runs++;
            busy += rd->contended;
            if (rd->contended && !why && rd->busy_why[0])
                why = rd->busy_why;
        }
    sum->contended_runs = busy;
    if (!busy)
        return;
    char text[1400];
    snprintf(text, sizeof text,
             "The host was busy during %d of %d cell runs: the busy-host guard found other work on the CPUs "
             "they used (%s%.200s). Those cells are marked † in every table; their times include other work's, "
             "and paired ratios leave their rounds out while a clean round remains. Re-run on a quiet host "
             "(`shearbench matrix FILE --wait-quiet 60` waits for one and re-runs a contended cell once). "
             "Rule: %s.", busy, runs, why ? "the first: " : "", why ? why : "no reason recorded",
             SW_HOSTLOAD_RULE);
    para(&o->term, &o->md, &o->html, text);
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void speed_para(outputs *o, const rp_set *s, sw_report_summary *sum)
{
    int n = 0, cap = 0;
    for (int i = 0; i < s->n; i++)
        cap += 2 * s->r[i].nrounds;
    double *v = cap ? malloc((size_t)cap * sizeof *v) : NULL;
    if (!v)
        return;
    for (int i = 0; i < s->n; i++)
        for (int k = 0; k < s->r[i].nrounds && s->r[i].ok; k++) {
            const rp_round *rd = &s->r[i].rounds[k];
            if (rd->ok && isfinite(rd->speed_before))
                v[n++] = rd->speed_before;
            if (rd->ok && isfinite(rd->speed_after))
                v[n++] = rd->speed_after;
        }
    if (n == 0) {
        free(v);
        return;
    }
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    sw_rx_buf b = { 0 };
    sw_rx_printf(&b, "Host speed (a fixed reference loop timed before and after every cell, G iterations/s): "
                     "%.2f–%.2f across the matrix, median %.2f, spread %.0f%% (%d probes).",
                 v[0], v[n - 1], sw_median(v, n), 100.0 * (v[n - 1] - v[0]) / v[0], n);
    free(v);
    int drifted = 0;
    for (int r = 0; r < s->nrv; r++)
        drifted += s->rv[r].drifted;
    sum->drifted_rounds = drifted;
    if (drifted) {
        sw_rx_printf(&b, " %d round%s moved more than %.0f%% while %s ran:", drifted, drifted > 1 ? "s" : "",
                     RP_DRIFT_PCT, drifted > 1 ? "they" : "it");
        int shown = 0;
        for (int r = 0; r < s->nrv && shown < 12; r++)
            if (s->rv[r].drifted)
                sw_rx_printf(&b, "%s %s round %d (%.0f%%)", shown++ ? "," : "", s->rv[r].dataset, s->rv[r].round,
                             s->rv[r].drift_pct);
        sw_rx_printf(&b, "%s; left out of the paired ratios while a clean round remains.", drifted > shown ? ", ..." : "");
    } else if (s->nrv) {
        sw_rx_printf(&b, " No round moved more than %.0f%% while it ran.", RP_DRIFT_PCT);
    }
    if (b.s)
        para(&o->term, &o->md, &o->html, b.s);
    free(b.s);
}

/* The check a reader would make first: at P = 1 a parallel variant does
 * serial's work plus bookkeeping, so its time should be within
 * RP_P1_MARGIN_PCT of serial's (paired by round when there are rounds). */
static void sanity_para(sw_rx_buf *term, sw_rx_buf *md, sw_rx_buf *html, const rp_set *s, const ds_view *v,
                        int nv, sw_report_summary *sum)
{
    for (int d = 0; d < nv; d++) {
        const ds_view *dv = &v[d];
        const rp_rec *ser = find(s, dv->name, "serial", 1);
        if (dv->simulated || !ser)
            continue;
        char list[600] = "";
        double worst = 0;
        int n = 0, paired = dv->max_rounds > 1, unclean = 0;
        for (int l = 0; l < dv->nlabels; l++) {
            if (dv->lvindex[l] == SW_VAR_SERIAL)
                continue;
            const rp_rec *r = find(s, dv->name, dv->labels[l], 1);
            if (!r)
                continue;
            rp_paired pr = pair_rounds(r, ser);
            double ratio = paired && pr.n > 0 ? pr.m : r->med / ser->med;
            if (!isfinite(ratio))
                continue;
            /* judged on rounds that drifted or ran on a busy host only (or,
             * without rounds, on a busy cell): the check itself is shaky */
            unclean |= paired ? pr.unclean_only : (r->ncontended || ser->ncontended);
            double dev = 100.0 * (ratio - 1);
            worst = SW_MAX(worst, fabs(dev));
            size_t len = strlen(list);
            snprintf(list + len, sizeof list - len, "%s%s %+.1f%%", n++ ? ", " : "", dv->labels[l], dev);
        }
        if (!n)
            continue;
        char text[1200];
        if (worst > RP_P1_MARGIN_PCT) {
            if (md)                /* counted once: the call for the files */
                sum->p1_disagree++;
            snprintf(text, sizeof text,
                     "%s: P = 1 variants disagree with serial by %.0f%% — the host's speed drifted (%s against "
                     "serial%s; at P = 1 a parallel variant does serial's work plus bookkeeping, within %.0f%%). "
                     "Do not read the speedups of this dataset; re-run on a quiet host.",
                     dv->name, worst, list, paired ? ", paired by round" : "", RP_P1_MARGIN_PCT);
        } else {
            snprintf(text, sizeof text,
                     "%s: sanity check passed: at P = 1 every parallel variant is within %.0f%% of serial (%s%s)%s.",
                     dv->name, RP_P1_MARGIN_PCT, list, paired ? ", paired by round" : "",
                     unclean ? ", but only on rounds in which the host drifted or was busy: it proves little" : "");
        }
        para(term, md, html, text);
    }
}

/* ---- the whole report ----------------------------------------------------------- */

/* Records of several hosts: every native record's dataset becomes "DATASET
 * on HOST" (the original kept in base_dataset), so each per-dataset table,
 * plot and pairing stays within one machine, as simulated rows are kept
 * apart by machine. */
static void hosts_apart(rp_set *s)
{
    for (int i = 0; i < s->n; i++) {
        rp_rec *r = &s->r[i];
        if (r->sim)
            continue;
        snprintf(r->base_dataset, sizeof r->base_dataset, "%s", r->dataset);
        snprintf(r->dataset, sizeof r->dataset, "%.120s on %.120s", r->base_dataset, r->host);
    }
}

/* The machines table, and with several hosts new/old (best median over best
 * median) per dataset and P with the hosts side by side. */
static int machines_section(outputs *o, const rp_set *s, int nhosts)
{
    sw_rx_printf(&o->md, "## Machines\n\n");
    sw_rx_printf(&o->html, "<h2>Machines</h2>\n");
    table t;
    char note[600];
    if (sw_rhosts_table(s->hosts, &t, note, sizeof note) != 0)
        return -1;
    emit(o, nhosts > 1 ? "Machines the records were measured on" : "Machine the records were measured on", &t, note);
    sw_rx_table_free(&t);
    if (nhosts < 2)
        return 0;
    /* rows: (dataset, P) that some host measured both old and new at */
    int rows = 0;
    const char **ds = calloc((size_t)s->n + 1, sizeof *ds);
    int *ps = calloc((size_t)s->n + 1, sizeof *ps);
    if (!ds || !ps) {
        free(ds);
        free(ps);
        return -1;
    }
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (r->sim || !r->ok || strcmp(r->variant, "new") || !isfinite(best_of(s, r->dataset, "old", r->threads)))
            continue;
        int k;
        for (k = 0; k < rows && (strcmp(ds[k], r->base_dataset) || ps[k] != r->threads); k++) {
        }
        if (k == rows) {
            ds[rows] = r->base_dataset;
            ps[rows++] = r->threads;
        }
    }
    int rc = 0;
    if (rows > 0) {
        if (sw_rx_table_init(&t, rows + 1, nhosts + 2, 0x1u) != 0) {
            rc = -1;
        } else {
            sw_rx_table_set(&t, 0, 0, "dataset");
            sw_rx_table_set(&t, 0, 1, "P");
            int c = 2;
            const char *name;
            json_t *h;
            json_object_foreach(s->hosts, name, h) {
                sw_rx_table_set(&t, 0, c, "%s", name);
                for (int k = 0; k < rows; k++) {
                    char key[300], x[32];
                    snprintf(key, sizeof key, "%.120s on %.120s", ds[k], name);
                    fmt_num(x, sizeof x, best_of(s, key, "new", ps[k]) / best_of(s, key, "old", ps[k]), 3, "-");
                    sw_rx_table_set(&t, k + 1, c, "%s", x);
                }
                c++;
            }
            for (int k = 0; k < rows; k++) {
                sw_rx_table_set(&t, k + 1, 0, "%s", ds[k]);
                sw_rx_table_set(&t, k + 1, 1, "%d", ps[k]);
            }
            emit(o, "new/old per machine: best new median over best old median", &t,
                 "< 1: new is faster on that machine; '-': that machine has no old and new record at that P. "
                 "The per-dataset tables below name the machine in their titles.");
            sw_rx_table_free(&t);
        }
    }
    free(ds);
    free(ps);
    return rc;
}

int sw_report_build(const char *const *inputs, int n, const sw_report_opts *ro, sw_report_summary *sum,
                    sw_error *err)
{
    memset(sum, 0, sizeof *sum);
    rp_set set = { 0 };
    ds_view *views = NULL;
    outputs o = { 0 }, tail = { 0 };
    int rc = -1, nv = 0;
    for (int i = 0; i < n; i++)
        if (!sw_report_accuracy_detect(inputs[i]) && load_file(inputs[i], &set, sum, err) != 0)
            goto out;
    if (set.n == 0 && !sw_report_accuracy_inputs(inputs, n)) {
        /* say why each line was skipped (the warnings are not printed when
         * the report fails) */
        size_t wl = strlen(sum->warnings);
        sw_error_set(err, "no result records in %s%s%s%.*s", inputs[0], n > 1 ? " and the other inputs" : "",
                     wl ? ":\n" : "", (int)(wl ? wl - 1 : 0), sum->warnings);
        goto out;
    }
    for (int i = 0; i < set.n; i++)
        pool_rounds(&set.r[i]);
    const int nhosts = (int)json_object_size(set.hosts);
    if (nhosts > 1)
        hosts_apart(&set);
    if (set_round_verdicts(&set) != 0) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    for (int i = 0; i < set.n; i++) {
        if (set.r[i].ok)
            sum->ok++;
        else
            sum->failed++;
    }
    if (sw_mkdir_p(ro->out_dir, err) != 0)
        goto out;
    nv = build_views(&set, &views);
    if (nv < 0) {
        sw_error_set(err, "out of memory");
        goto out;
    }

    sw_rx_printf(&o.md, "# shearbench report\n\n");
    sw_rx_printf(&o.md, "%d records (%d ok, %d failed) from", sum->records, sum->ok, sum->failed);
    for (int i = 0; i < n; i++) {
        sw_rx_printf(&o.md, " `");
        sw_rx_md(&o.md, inputs[i]);
        sw_rx_printf(&o.md, "`");
    }
    if (nhosts > 1)
        snprintf(set.host, sizeof set.host, "%d machines (see Machines)", nhosts);
    sw_rx_printf(&o.md, ".%s%s\n\n", set.host[0] ? (nhosts > 1 ? " Hosts: " : " Host: ") : "", set.host);
    sw_rx_printf(&o.html, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
                       "<title>shearbench report</title>\n<style>\n"
                       "body{font-family:sans-serif;margin:2em;max-width:1200px}\n"
                       "table{border-collapse:collapse;margin:0.5em 0 1em}\n"
                       "td,th{border:1px solid #bbb;padding:0.2em 0.6em;text-align:right}\n"
                       "td:first-child,th:first-child,.t{text-align:left}\n"
                       "th{background:#eee}.note{color:#555;font-size:90%%}\n"
                       "figure{margin:1em 0}svg{max-width:100%%;height:auto}img{max-width:100%%}\n"
                       "</style></head><body>\n<h1>shearbench report</h1>\n<p>");
    sw_rx_printf(&o.html, "%d records (%d ok, %d failed) from ", sum->records, sum->ok, sum->failed);
    for (int i = 0; i < n; i++) {
        sw_rx_printf(&o.html, "%s<code>", i ? ", " : "");
        sw_rx_html(&o.html, inputs[i]);
        sw_rx_printf(&o.html, "</code>");
    }
    if (set.host[0]) {
        sw_rx_printf(&o.html, nhosts > 1 ? ". Hosts: " : ". Host: ");
        sw_rx_html(&o.html, set.host);
    }
    sw_rx_printf(&o.html, ".</p>\n");
    /* what a reader must know before the numbers: which build, a busy host,
     * how the host's speed moved */
    builds_para(&o, &set);
    busy_para(&o, &set, sum);
    speed_para(&o, &set, sum);
    sw_rx_printf(&o.csv_speed, "dataset,row,variant,threads,chunk,steal_chunk,oversubscribed,median_ms,p25_ms,p75_ms,"
                            "self_speedup,serial_speedup,cell\n");
    sw_rx_printf(&o.csv_bd, "dataset,row,threads,total_s,busy_s,busy_pct,busy_provenance,memory_s,memory_pct,"
                         "memory_provenance,barrier_s,barrier_pct,lock_s,lock_pct,flag_s,flag_pct,idle_s,idle_pct,"
                         "sync_s,sync_provenance,imbalance\n");

    if (nhosts > 0 && machines_section(&o, &set, nhosts) != 0) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    sw_rx_printf(&o.md, "## Speedup\n\n");
    sw_rx_printf(&o.html, "<h2>Speedup</h2>\n");
    sw_rx_printf(&o.csv_paired, "dataset,row,threads,rounds,pooled_ratio,paired_median,paired_min,paired_max,"
                                "rounds_left_out,no_clean_round\n");
    sanity_para(NULL, &o.md, &o.html, &set, views, nv, sum);
    for (int d = 0; d < nv; d++)
        if (speedup_tables(&o, &set, &views[d]) != 0) {
            sw_error_set(err, "out of memory");
            goto out;
        }
    /* the summary goes with the speedup tables in the files, and last on
     * the terminal, where a benchmark run leaves the reader */
    sanity_para(&tail.term, NULL, NULL, &set, views, nv, sum);
    if (paired_summary(&tail, &set, views, nv) != 0) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    if (tail.md.s) {
        sw_rx_put(&o.md, tail.md.s, tail.md.n);
        sw_rx_put(&o.html, tail.html.s, tail.html.n);
    }
    sw_rx_printf(&o.md, "## Time breakdown\n\n");
    sw_rx_printf(&o.html, "<h2>Time breakdown</h2>\n");
    for (int d = 0; d < nv; d++)
        if (breakdown_table(&o, &set, &views[d]) != 0) {
            sw_error_set(err, "out of memory");
            goto out;
        }

    /* plots */
    plotter pl = { 0 };
    snprintf(pl.dir, sizeof pl.dir, "%s/plots", ro->out_dir);
    pl.gnuplot = ro->gnuplot ? ro->gnuplot : "gnuplot";
    if (ro->no_plots)
        snprintf(pl.reason, sizeof pl.reason, "plots not asked for (--no-plots)");
    else if (!on_path(pl.gnuplot))
        snprintf(pl.reason, sizeof pl.reason, "gnuplot not found ('%s' is not on PATH); install gnuplot-nox",
                 pl.gnuplot);
    else
        find_templates(&pl, ro->templates_dir);
    if (!pl.reason[0] && sw_mkdir_p(pl.dir, err) != 0)
        goto out;
    if (!pl.reason[0]) {
        for (int d = 0; d < nv; d++) {
            plot_speedup(&pl, &set, &views[d], d, err);
            plot_breakdown(&pl, &set, &views[d], d, err);
        }
    }
    sw_rx_printf(&o.csv_sim, "dataset,machine,variant,procs,cache_size,line,assoc,frames,refs,misses,cold,capacity,"
                          "conflict,true_sharing,false_sharing,upgrades,frame_ms,working_set\n");
    if (sim_sections(&o, &pl, &set, err) != 0) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    if (ro->profile_csv) {
        if (pl.reason[0]) {
            /* still validate the file so a wrong path is an error, not silence */
            FILE *f = fopen(ro->profile_csv, "r");
            if (!f) {
                sw_error_set(err, "--profile: cannot open '%s': %s", ro->profile_csv, strerror(errno));
                goto out;
            }
            fclose(f);
        } else if (plot_profile(&pl, ro->profile_csv, err) != 0) {
            goto out;
        }
    }
    sum->plots = pl.written;
    snprintf(sum->plots_skipped, sizeof sum->plots_skipped, "%s", pl.reason);

    sw_rx_printf(&o.md, "## Plots\n\n");
    sw_rx_printf(&o.html, "<h2>Plots</h2>\n");
    if (pl.reason[0]) {
        sw_rx_printf(&o.md, "Plots skipped: %s.\n\n", pl.reason);
        sw_rx_printf(&o.html, "<p class=\"note\">Plots skipped: ");
        sw_rx_html(&o.html, pl.reason);
        sw_rx_printf(&o.html, ".</p>\n");
    }
    for (int d = 0; d < nv && !pl.reason[0]; d++) {
        char base[64], cap[600];
        const char *kinds[2] = { "speedup", "breakdown" };
        for (int k = 0; k < 2; k++) {
            snprintf(base, sizeof base, "%s-%d", kinds[k], d);
            snprintf(cap, sizeof cap, "%s: %s", k ? "Cumulative time breakdown" : "Speedup", views[d].name);
            char p[1500];
            snprintf(p, sizeof p, "%s/%s.svg", pl.dir, base);
            if (access(p, R_OK) != 0)
                continue;
            sw_rx_printf(&o.md, "![");
            sw_rx_md(&o.md, cap);
            sw_rx_printf(&o.md, "](plots/%s.svg)\n\n", base);
            html_embed(&o.html, &pl, base, cap);
        }
    }
    if (ro->profile_csv && !pl.reason[0]) {
        sw_rx_printf(&o.md, "![Per-row profile](plots/profile.svg)\n\n");
        html_embed(&o.html, &pl, "profile", "Per-row profile, cumulative profile and partition boundaries");
    }

    sw_rx_printf(&o.md, "## Rendered frames\n\n");
    sw_rx_printf(&o.html, "<h2>Rendered frames</h2>\n");
    for (int d = 0; d < nv; d++) {
        char base[64], cap[600];
        if (frames_section(&o, &pl, &set, &views[d], d, base, sizeof base)) {
            snprintf(cap, sizeof cap, "Last frame: %s", views[d].name);
            sw_rx_printf(&o.md, "![");
            sw_rx_md(&o.md, cap);
            sw_rx_printf(&o.md, "](plots/%s.png)\n\n", base);
            html_embed(&o.html, &pl, base, cap);
        }
    }
    /* chunk tuning curves, accuracy Pareto plots: sw_report_extra.h */
    sw_report_extra_opts xo = { ro->out_dir, pl.reason[0] ? NULL : pl.dir, pl.gnuplot, pl.templates };
    sw_report_extra ex;
    int xrc = sw_report_extra_build(inputs, n, &xo, &ex, err);
    if (xrc == 0) {
        sw_rx_put(&o.md, ex.md, strlen(ex.md));
        sw_rx_put(&o.html, ex.html, strlen(ex.html));
        sw_rx_put(&o.term, ex.term, strlen(ex.term));
        sum->plots += ex.plots;
    }
    sw_report_extra_free(&ex);
    if (xrc != 0)
        goto out;
    /* the paper's findings decided from the records: sw_report_paper.h */
    sw_report_paper pp;
    int prc = sw_report_paper_build(inputs, n, ro->out_dir, &pp, err);
    if (prc == 0) {
        sw_rx_put(&o.md, pp.md, strlen(pp.md));
        sw_rx_put(&o.html, pp.html, strlen(pp.html));
        sw_rx_put(&o.term, pp.term, strlen(pp.term));
    }
    sw_report_paper_free(&pp);
    if (prc != 0)
        goto out;
    if (tail.term.s)
        sw_rx_put(&o.term, tail.term.s, tail.term.n);
    int failed_rounds = 0;   /* failed rounds of cells with ok ones */
    for (int i = 0; i < set.n; i++)
        for (int k = 0; set.r[i].ok && k < set.r[i].nrounds; k++)
            failed_rounds += !set.r[i].rounds[k].ok;
    if (sum->failed || failed_rounds) {
        sw_rx_printf(&o.md, "## Failed cells\n\n| cell | reason |\n|:---|:---|\n");
        sw_rx_printf(&o.html, "<h2>Failed cells</h2>\n<table><tr><th>cell</th><th class=\"t\">reason</th></tr>\n");
        sw_rx_printf(&o.term, "\nFailed cells\n");
        for (int i = 0; i < set.n; i++) {
            const rp_rec *r = &set.r[i];
            for (int k = -1; k < (r->ok ? r->nrounds : 0); k++) {
                /* a failed cell once; of a cell with ok rounds, each failed round */
                if ((k < 0 && r->ok) || (k >= 0 && r->rounds[k].ok))
                    continue;
                char id[600];
                const char *why = k < 0 ? r->reason : r->rounds[k].reason;
                if (k < 0)
                    snprintf(id, sizeof id, "%s", r->cell[0] ? r->cell : r->label);
                else
                    snprintf(id, sizeof id, "%.500s (round %d)", r->cell[0] ? r->cell : r->label,
                             r->rounds[k].round);
                sw_rx_printf(&o.md, "| ");
                sw_rx_md(&o.md, id);
                sw_rx_printf(&o.md, " | ");
                sw_rx_md(&o.md, why);
                sw_rx_printf(&o.md, " |\n");
                sw_rx_printf(&o.html, "<tr><td>");
                sw_rx_html(&o.html, id);
                sw_rx_printf(&o.html, "</td><td class=\"t\">");
                sw_rx_html(&o.html, why);
                sw_rx_printf(&o.html, "</td></tr>\n");
                sw_rx_printf(&o.term, "  %s: %s\n", id, why);
            }
        }
        sw_rx_printf(&o.md, "\n");
        sw_rx_printf(&o.html, "</table>\n");
    }
    sw_rx_printf(&o.html, "</body></html>\n");

    char path[1400];
    snprintf(path, sizeof path, "%s/report.md", ro->out_dir);
    if (write_text(path, &o.md, err) != 0)
        goto out;
    snprintf(path, sizeof path, "%s/speedup.csv", ro->out_dir);
    if (write_text(path, &o.csv_speed, err) != 0)
        goto out;
    snprintf(path, sizeof path, "%s/breakdown.csv", ro->out_dir);
    if (write_text(path, &o.csv_bd, err) != 0)
        goto out;
    for (int d = 0; d < nv; d++)
        if (views[d].max_rounds > 1) {
            snprintf(path, sizeof path, "%s/paired.csv", ro->out_dir);
            if (write_text(path, &o.csv_paired, err) != 0)
                goto out;
            break;
        }
    for (int i = 0; i < set.n; i++)
        if (set.r[i].sim && set.r[i].ok) {
            snprintf(path, sizeof path, "%s/sim.csv", ro->out_dir);
            if (write_text(path, &o.csv_sim, err) != 0)
                goto out;
            break;
        }
    snprintf(sum->html, sizeof sum->html, "%s/report.html", ro->out_dir);
    if (write_text(sum->html, &o.html, err) != 0)
        goto out;
    if (o.term.oom || tail.term.oom || tail.md.oom || tail.html.oom) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    sum->terminal = o.term.s;
    o.term.s = NULL;
    rc = 0;
out:
    free(o.term.s);
    free(o.md.s);
    free(o.html.s);
    free(o.csv_speed.s);
    free(o.csv_bd.s);
    free(o.csv_sim.s);
    free(o.csv_paired.s);
    free(tail.term.s);
    free(tail.md.s);
    free(tail.html.s);
    free(tail.csv_paired.s);
    free(views);
    set_free(&set);
    return rc;
}

void sw_report_summary_free(sw_report_summary *s)
{
    free(s->terminal);
    s->terminal = NULL;
}
