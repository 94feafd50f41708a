/* The paper evaluator's records: reading them, picking one per cell
 * (sw_report_paper_int.h). */
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_report_paper_int.h"

/* ---- records ---------------------------------------------------------------------- */

static const char *const ph_names[PH_N] = { "composite", "warp", "profile", "partition", "sync" };
const char *const sw_paper_kind_names[K_N] = { "cold", "capacity", "conflict", "true_sharing", "false_sharing" };
static const char *const t_names[T_N] = { "busy", "stall", "barrier", "lock", "flag", "idle", "data", "diff" };



/* the number at a dotted path, NAN when absent or not a number */
static double jnum(json_t *o, const char *path)
{
    char key[64];
    while (o && *path) {
        const char *dot = strchr(path, '.');
        size_t len = dot ? (size_t)(dot - path) : strlen(path);
        if (len >= sizeof key)
            return NAN;
        memcpy(key, path, len);
        key[len] = '\0';
        o = json_object_get(o, key);
        path += len + (dot ? 1 : 0);
    }
    return json_is_number(o) ? json_number_value(o) : NAN;
}

static const char *js(json_t *o, const char *key)
{
    const char *s = json_string_value(json_object_get(o, key));
    return s ? s : "";
}

static double z(double v)
{
    return isfinite(v) ? v : 0;
}

static void read_cnt(json_t *o, sw_paper_cnt *c)
{
    c->refs = z(jnum(o, "refs"));
    c->misses = z(jnum(o, "misses"));
    for (int k = 0; k < K_N; k++)
        c->k[k] = z(jnum(o, sw_paper_kind_names[k]));
    c->local = z(jnum(o, "local"));
    c->remote = z(jnum(o, "remote_2hop")) + z(jnum(o, "remote_3hop"));
    c->contention = z(jnum(o, "contention_cycles"));
}

static int uses_chunk(const char *v)
{
    return !strcmp(v, "old") || !strcmp(v, "old-nosteal");
}

static int parse_rec(json_t *j, sw_paper_rec *r)
{
    memset(r, 0, sizeof *r);
    if (strcmp(js(j, "kind"), "simulated") || strcmp(js(j, "status"), "ok"))
        return 0;
    json_t *cfg = json_object_get(j, "config"), *sim = json_object_get(j, "sim");
    if (!cfg || !sim)
        return 0;
    snprintf(r->machine, sizeof r->machine, "%s", js(sim, "machine"));
    snprintf(r->dataset, sizeof r->dataset, "%s", js(cfg, "dataset"));
    snprintf(r->variant, sizeof r->variant, "%s", js(cfg, "variant"));
    snprintf(r->matrix, sizeof r->matrix, "%s", js(j, "matrix"));
    r->paper = !strncmp(r->matrix, "paper-", 6);
    r->P = (int)z(jnum(cfg, "threads"));
    json_t *dims = json_object_get(cfg, "dims");
    for (size_t i = 0; i < json_array_size(dims); i++)
        r->edge = SW_MAX(r->edge, (int)json_integer_value(json_array_get(dims, i)));
    r->step = jnum(cfg, "step_deg");
    r->line_ovr = (unsigned)z(jnum(sim, "override.line"));
    r->assoc_ovr = (unsigned)z(jnum(sim, "override.assoc"));
    r->cache_ovr = (uint64_t)z(jnum(sim, "override.cache_size"));
    r->chunk = (int)z(jnum(cfg, "chunk"));
    r->steal = (int)z(jnum(cfg, "steal_chunk"));
    snprintf(r->chunk_src, sizeof r->chunk_src, "%s", js(cfg, "chunk_source"));
    r->is_auto = strcmp(r->chunk_src, "given") != 0;
    /* frames */
    json_t *fa = json_object_get(json_object_get(j, "result"), "frame_ms_all");
    int n = (int)json_array_size(fa), w = (int)z(jnum(sim, "first_frames"));
    r->all_frames = n;
    if (isfinite(jnum(sim, "steady_frame_ms.mean")) && jnum(sim, "steady_frame_ms.frames") > 0) {
        r->steady_ms = jnum(sim, "steady_frame_ms.mean");
        r->steady_frames = (int)jnum(sim, "steady_frame_ms.frames");
    } else {
        if (w >= n)
            w = 0;
        double s = 0;
        for (int i = w; i < n; i++)
            s += json_number_value(json_array_get(fa, (size_t)i));
        r->steady_frames = n - w;
        r->steady_ms = n > w ? s / (n - w) : NAN;
    }
    if (!isfinite(r->steady_ms) || r->P < 1)
        return 0;
    json_t *st = json_object_get(sim, "steady_time_s");
    if (!st) {
        st = json_object_get(sim, "time_s");
        r->t_all = 1;
    }
    for (int k = 0; k < T_N; k++)
        r->t[k] = z(jnum(st, t_names[k]));
    if (r->t_all) {
        /* sim.time_s has no split of the waits by name "stall" = memory */
        r->t[T_DATA] = z(jnum(st, "data"));
        r->t[T_DIFF] = z(jnum(st, "diff"));
    }
    read_cnt(json_object_get(sim, "steady"), &r->steady);
    if (!json_object_get(sim, "steady"))
        read_cnt(json_object_get(sim, "total"), &r->steady);
    read_cnt(json_object_get(sim, "total"), &r->total);
    json_t *ph = json_object_get(sim, "phases");
    for (int p = 0; p < PH_N; p++) {
        json_t *o = json_object_get(ph, ph_names[p]);
        r->ph_true[p] = z(jnum(o, "true_sharing"));
        r->ph_false[p] = z(jnum(o, "false_sharing"));
        r->ph_refs[p] = z(jnum(o, "refs"));
        r->ph_busy[p] = z(jnum(o, "busy_s"));
        r->ph_stall[p] = z(jnum(o, "stall_s"));
        r->ph_sync[p] = z(jnum(o, "sync_s"));
        r->ph_lock[p] = z(jnum(o, "lock_s"));
        r->ph_barrier[p] = z(jnum(o, "barrier_s"));
        double mhz = jnum(sim, "clock_mhz");
        r->ph_stall_cyc_s[p] = mhz > 0 ? z(jnum(o, "stall_cycles")) / (mhz * 1e6) : 0;
    }
    json_t *th = json_object_get(j, "threads");
    for (size_t i = 0; i < json_array_size(th) && r->nth < PR_THREADS; i++) {
        json_t *t = json_array_get(th, i);
        r->th_warp[r->nth] = z(jnum(t, "phases.warp.total_s"));
        r->th_warp_wait[r->nth] = z(jnum(t, "phases.warp.wait_s.flag")) + z(jnum(t, "phases.warp.wait_s.lock")) +
                                  z(jnum(t, "phases.warp.wait_s.barrier"));
        r->nth++;
    }
    json_t *sw = json_object_get(sim, "sweep");
    for (size_t i = 0; i < json_array_size(sw) && r->nsweep < PR_SWEEP; i++) {
        json_t *e = json_array_get(sw, i);
        double rate = jnum(e, "steady.miss_rate");
        if (!isfinite(rate) || z(jnum(e, "steady.frames")) < 1)
            rate = jnum(e, "miss_rate");
        r->sw_size[r->nsweep] = jnum(e, "cache_size");
        r->sw_rate[r->nsweep] = rate;
        r->nsweep++;
    }
    r->knee = jnum(sim, "working_set.bytes");
    return 1;
}

int sw_paper_load(const char *path, sw_paper_set *s, sw_error *err)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int rc = 0;
    while ((len = getline(&line, &cap, f)) > 0) {
        json_t *j = json_loadb(line, (size_t)len, 0, NULL);
        if (!j)
            continue;
        if (s->n == s->cap) {
            int nc = s->cap ? 2 * s->cap : 256;
            sw_paper_rec *nr = realloc(s->r, (size_t)nc * sizeof *nr);
            if (!nr) {
                json_decref(j);
                rc = sw_error_set(err, "out of memory reading '%s'", path);
                break;
            }
            s->r = nr;
            s->cap = nc;
        }
        if (parse_rec(j, &s->r[s->n])) {
            s->paper += s->r[s->n].paper;
            s->n++;
        }
        json_decref(j);
    }
    free(line);
    fclose(f);
    return rc;
}

/* ---- picking records ---------------------------------------------------------------- */


/* r before best: without a sweep when none is asked for, more steady
 * frames, then faster */
static int better(const sw_paper_rec *r, const sw_paper_rec *best, int want_sweep)
{
    if (!want_sweep && (r->nsweep > 0) != (best->nsweep > 0))
        return r->nsweep == 0;
    if (r->steady_frames != best->steady_frames)
        return r->steady_frames > best->steady_frames;
    return r->steady_ms < best->steady_ms;
}

const sw_paper_rec *sw_paper_pick(const sw_paper_set *s, const sw_paper_query *q)
{
    const sw_paper_rec *best = NULL;
    for (int pass = 0; pass < 2 && !best; pass++) {
        /* pass 0: auto cells (or the given chunk asked for); pass 1: without
         * auto cells, the fastest of the given chunks (a chunk sweep) */
        if (pass == 1 && q->given)
            break;
        for (int i = 0; i < s->n; i++) {
            const sw_paper_rec *r = &s->r[i];
            if (strcmp(r->machine, q->machine) || strcmp(r->dataset, q->dataset) || strcmp(r->variant, q->variant) ||
                r->P != q->P || fabs(r->step - q->step) > 1e-9 || r->line_ovr != q->line || r->cache_ovr ||
                r->assoc_ovr || (q->sweep && r->nsweep < 3))
                continue;
            const int own = uses_chunk(r->variant) ? r->chunk : r->steal;
            if (q->given ? (r->is_auto || own != q->given) : (pass == 0 ? !r->is_auto : r->is_auto))
                continue;
            if (!best || better(r, best, q->sweep))
                best = r;
        }
    }
    return best;
}
