/* The paper's findings decided from records (sw_report_paper.h). */
#include "sw_report_paper.h"

#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_report_extra.h"

/* ---- records ---------------------------------------------------------------------- */

enum { PH_COMP, PH_WARP, PH_PROF, PH_PART, PH_SYNC, PH_N };
static const char *const ph_names[PH_N] = { "composite", "warp", "profile", "partition", "sync" };
enum { K_COLD, K_CAP, K_CONF, K_TRUE, K_FALSE, K_N };
static const char *const k_names[K_N] = { "cold", "capacity", "conflict", "true_sharing", "false_sharing" };
/* the time split: processor-seconds; data and diff lie within stall */
enum { T_BUSY, T_STALL, T_BARRIER, T_LOCK, T_FLAG, T_IDLE, T_DATA, T_DIFF, T_N };
static const char *const t_names[T_N] = { "busy", "stall", "barrier", "lock", "flag", "idle", "data", "diff" };

#define PR_SWEEP 24
#define PR_THREADS 64

typedef struct cnt {
    double refs, misses, k[K_N], local, remote, contention;
} cnt;

typedef struct prec {
    char machine[64], dataset[128], variant[32], matrix[128];
    int P, edge;                        /* processors; the volume's longest edge */
    double step;
    unsigned line_ovr, assoc_ovr;
    uint64_t cache_ovr;
    int chunk, steal, is_auto;          /* the variant's own chunk; auto (tuned or model) */
    char chunk_src[16];
    int nsweep;
    double sw_size[PR_SWEEP], sw_rate[PR_SWEEP];
    double knee;                        /* the record's working set (bytes), NAN */
    int steady_frames;
    double steady_ms;
    double t[T_N];                      /* over the steady frames (or all, when t_all) */
    int t_all;
    cnt steady, total;
    double ph_true[PH_N], ph_false[PH_N], ph_refs[PH_N], ph_busy[PH_N], ph_stall[PH_N], ph_sync[PH_N],
        ph_lock[PH_N], ph_barrier[PH_N];
    double ph_stall_cyc_s[PH_N];        /* the phase's miss stall from its counts (s): the queue
                                         * references of phase sync run inside other phases' time */
    int nth;
    double th_warp[PR_THREADS], th_warp_wait[PR_THREADS];
    int all_frames;
    int paper;
} prec;

typedef struct pset {
    prec *r;
    int n, cap;
    int paper;
} pset;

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

static void read_cnt(json_t *o, cnt *c)
{
    c->refs = z(jnum(o, "refs"));
    c->misses = z(jnum(o, "misses"));
    for (int k = 0; k < K_N; k++)
        c->k[k] = z(jnum(o, k_names[k]));
    c->local = z(jnum(o, "local"));
    c->remote = z(jnum(o, "remote_2hop")) + z(jnum(o, "remote_3hop"));
    c->contention = z(jnum(o, "contention_cycles"));
}

static int uses_chunk(const char *v)
{
    return !strcmp(v, "old") || !strcmp(v, "old-nosteal");
}

static int parse_rec(json_t *j, prec *r)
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

static int load(const char *path, pset *s, sw_error *err)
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
            prec *nr = realloc(s->r, (size_t)nc * sizeof *nr);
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

typedef struct pq {
    const char *machine, *dataset, *variant;
    int P;
    double step;
    unsigned line;     /* 0: the machine's own */
    int sweep;         /* 1: a record with a cache sweep */
    int given;         /* > 0: that chunk given (the variant's own); 0: auto */
} pq;

/* r before best: without a sweep when none is asked for, more steady
 * frames, then faster */
static int better(const prec *r, const prec *best, int want_sweep)
{
    if (!want_sweep && (r->nsweep > 0) != (best->nsweep > 0))
        return r->nsweep == 0;
    if (r->steady_frames != best->steady_frames)
        return r->steady_frames > best->steady_frames;
    return r->steady_ms < best->steady_ms;
}

static const prec *pick(const pset *s, const pq *q)
{
    const prec *best = NULL;
    for (int pass = 0; pass < 2 && !best; pass++) {
        /* pass 0: auto cells (or the given chunk asked for); pass 1: without
         * auto cells, the fastest of the given chunks (a chunk sweep) */
        if (pass == 1 && q->given)
            break;
        for (int i = 0; i < s->n; i++) {
            const prec *r = &s->r[i];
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

/* ---- evaluation context ---------------------------------------------------------------- */

typedef struct ectx {
    const pset *s;
    sw_paper_row *o;
    int nmiss;
    char miss[520];
    int fail;          /* a test failed */
    int checked;       /* tests made */
} ectx;

static void numf(ectx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void numf(ectx *c, const char *fmt, ...)
{
    size_t l = strlen(c->o->number);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->o->number + l, sizeof c->o->number - l, fmt, ap);
    va_end(ap);
}

static void whyf(ectx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void whyf(ectx *c, const char *fmt, ...)
{
    size_t l = strlen(c->o->why);
    if (l && l + 2 < sizeof c->o->why) {
        memcpy(c->o->why + l, "; ", 3);
        l += 2;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->o->why + l, sizeof c->o->why - l, fmt, ap);
    va_end(ap);
}

/* One test: counts it, and a failed one says why. */
static void check(ectx *c, int ok, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void check(ectx *c, int ok, const char *fmt, ...)
{
    c->checked++;
    if (ok)
        return;
    c->fail = 1;
    char tmp[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    whyf(c, "%s", tmp);
}

static const char *mname(const char *m)
{
    return !strcmp(m, "dash") ? "DASH" : !strcmp(m, "challenge") ? "Challenge" : !strcmp(m, "sim-dsm") ? "simulator"
         : !strcmp(m, "origin2000") ? "Origin2000" : !strcmp(m, "svm") ? "SVM" : m;
}

static const char *dshort(const char *d)
{
    const char *p = strrchr(d, '-');
    return p && !strncmp(d, "mri-brain-", 10) ? p + 1 : d;
}

static const prec *getq(ectx *c, const pq *q)
{
    const prec *r = pick(c->s, q);
    if (!r) {
        char what[200];
        snprintf(what, sizeof what, "%s %s %s P=%d%s%s%s", q->variant, dshort(q->dataset), mname(q->machine), q->P,
                 q->step != 3 ? " (step 15)" : "", q->line ? " (lines)" : q->sweep ? " (cache sweep)" : "",
                 q->given ? " (chunk given)" : "");
        if (strstr(c->miss, what))
            return NULL;
        c->nmiss++;
        size_t l = strlen(c->miss);
        if (c->nmiss <= 4)
            snprintf(c->miss + l, sizeof c->miss - l, "%s%s", l ? ", " : "", what);
        else if (c->nmiss == 5)
            snprintf(c->miss + l, sizeof c->miss - l, ", ...");
    }
    return r;
}

static const prec *get(ectx *c, const char *m, const char *d, const char *v, int P)
{
    pq q = { m, d, v, P, 3.0, 0, 0, 0 };
    return getq(c, &q);
}

static double tot(const prec *r)
{
    double s = 0;
    for (int k = T_BUSY; k <= T_IDLE; k++)
        s += r->t[k];
    return s;
}

static double share(const prec *r, int k)
{
    double t = tot(r);
    return t > 0 ? r->t[k] / t : NAN;
}

static double sync_share(const prec *r)
{
    return share(r, T_BARRIER) + share(r, T_LOCK) + share(r, T_FLAG);
}

/* per steady frame */
static double per_frame(const prec *r, double v)
{
    return r->steady_frames > 0 ? v / r->steady_frames : NAN;
}

static double speedup(ectx *c, const char *m, const char *d, const char *v, int P)
{
    const prec *a = get(c, m, d, v, 1), *b = get(c, m, d, v, P);
    return a && b ? a->steady_ms / b->steady_ms : NAN;
}

static double ratio(ectx *c, const char *m, const char *d, int P)
{
    const prec *o = get(c, m, d, "old", P), *n = get(c, m, d, "new", P);
    return o && n ? n->steady_ms / o->steady_ms : NAN;
}

static const int all_p[] = { 1, 2, 4, 8, 16, 32 };
#define NP ((int)SW_ARRAY_LEN(all_p))
static const char *const mri[3] = { "mri-brain-128", "mri-brain-256", "mri-brain-512" };
static const char *const five[5] = { "challenge", "dash", "sim-dsm", "origin2000", "svm" };

/* the largest P the paper ran the machine with */
static int pmax(const char *m)
{
    return !strcmp(m, "challenge") || !strcmp(m, "origin2000") ? 16 : 32;
}

static void fmt_bytes(char *out, size_t n, double b)
{
    if (!isfinite(b) || b <= 0)
        snprintf(out, n, "none");
    else if (b >= 1048576)
        snprintf(out, n, "%g MB", b / 1048576);
    else
        snprintf(out, n, "%g KB", b / 1024);
}

/* Kneedle over sizes [a, n) of r's sweep; 0 when fewer than 3 or none below
 * the chord (the records' rule, sim.working_set) */
static double knee_from(const prec *r, int a)
{
    int n = r->nsweep;
    if (n - a < 3)
        return 0;
    double x0 = log2(r->sw_size[a]), x1 = log2(r->sw_size[n - 1]), best = 0, gap = 0;
    for (int i = a + 1; i < n - 1; i++) {
        double x = log2(r->sw_size[i]);
        double chord = r->sw_rate[a] + (r->sw_rate[n - 1] - r->sw_rate[a]) * (x - x0) / (x1 - x0);
        if (chord - r->sw_rate[i] > gap) {
            gap = chord - r->sw_rate[i];
            best = r->sw_size[i];
        }
    }
    return best;
}

static double ws1(const prec *r)
{
    return isfinite(r->knee) && r->knee > 0 ? r->knee : knee_from(r, 0);
}

/* the second knee: the same rule from twice the first */
static double ws2(const prec *r)
{
    double k = ws1(r);
    int a = 0;
    while (a < r->nsweep && r->sw_size[a] < 2 * k)
        a++;
    return k > 0 ? knee_from(r, a) : 0;
}

static const prec *sweep_rec(ectx *c, const char *d, const char *v, int P)
{
    pq q = { "sim-dsm", d, v, P, 3.0, 0, 1, 0 };
    return getq(c, &q);
}

/* least-squares slope of log2(y) against log2(x) */
static double loglog_slope(const double *x, const double *y, int n)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int m = 0;
    for (int i = 0; i < n; i++) {
        if (!(x[i] > 0 && y[i] > 0))
            continue;
        double a = log2(x[i]), b = log2(y[i]);
        sx += a;
        sy += b;
        sxx += a * a;
        sxy += a * b;
        m++;
    }
    double d = m * sxx - sx * sx;
    return m >= 2 && d != 0 ? (m * sxy - sx * sy) / d : NAN;
}

static double nc_misses(const cnt *c)
{
    return c->k[K_CAP] + c->k[K_CONF] + c->k[K_TRUE] + c->k[K_FALSE];
}

/* ---- the findings ---------------------------------------------------------------------- */

/* Fig 4: old's speedups fall off */
static void ev_fig4(ectx *c)
{
    const char *ms[3] = { "dash", "challenge", "sim-dsm" };
    for (int i = 0; i < 3; i++) {
        int P = pmax(ms[i]);
        double e = speedup(c, ms[i], mri[2], "old", P) / P, e4 = speedup(c, ms[i], mri[2], "old", 4) / 4;
        numf(c, "%s%s: efficiency %.2f at P=%d (%.2f at 4)", i ? "; " : "", mname(ms[i]), e, P, e4);
        check(c, e < 0.75 && e < e4, "%s: efficiency %.2f at P=%d", mname(ms[i]), e, P);
    }
}

/* Fig 5: 50% memory on DASH at 32 against 18% at 1 */
static void ev_fig5a(ectx *c)
{
    const prec *a = get(c, "dash", mri[2], "old", 1), *b = get(c, "dash", mri[2], "old", 32);
    if (!a || !b)
        return;
    double s1 = share(a, T_STALL), s32 = share(b, T_STALL);
    numf(c, "DASH memory stall %.0f%% at P=1, %.0f%% at P=32", 100 * s1, 100 * s32);
    check(c, s32 >= 0.35 && s32 <= 0.65, "%.0f%% at P=32 is not 35-65%%", 100 * s32);
    check(c, s1 >= 0.09 && s1 <= 0.27, "%.0f%% at P=1 is not 9-27%%", 100 * s1);
}

/* Fig 5: memory stall is the major overhead on every platform, most on DASH */
static void ev_fig5b(ectx *c)
{
    const char *ms[3] = { "dash", "challenge", "sim-dsm" };
    double sh[3] = { NAN, NAN, NAN };
    for (int i = 0; i < 3; i++) {
        const prec *r = get(c, ms[i], mri[2], "old", pmax(ms[i]));
        if (!r)
            continue;
        sh[i] = share(r, T_STALL);
        double other = sync_share(r) + share(r, T_IDLE);
        numf(c, "%s%s P=%d: memory %.0f%%, sync + idle %.0f%%", i ? "; " : "", mname(ms[i]), pmax(ms[i]), 100 * sh[i],
             100 * other);
        check(c, sh[i] > other, "%s: memory %.0f%% below sync + idle %.0f%%", mname(ms[i]), 100 * sh[i], 100 * other);
    }
    if (isfinite(sh[0]) && isfinite(sh[1]) && isfinite(sh[2]))
        check(c, sh[0] >= sh[1] && sh[0] >= sh[2], "DASH's memory share %.0f%% is not the largest", 100 * sh[0]);
}

/* Fig 6: DASH's speedups smaller than the Challenge's */
static void ev_fig6a(ectx *c)
{
    for (int d = 0; d < 3; d++) {
        double sd = speedup(c, "dash", mri[d], "old", 16), sc = speedup(c, "challenge", mri[d], "old", 16);
        numf(c, "%s%s: DASH %.1f, Challenge %.1f", d ? "; " : "", dshort(mri[d]), sd, sc);
        check(c, sd <= 0.9 * sc, "%s: DASH %.1f not below 0.9 x Challenge %.1f", dshort(mri[d]), sd, sc);
    }
}

/* Fig 6: DASH best at 256 */
static void ev_fig6b(ectx *c)
{
    double s[3];
    for (int d = 0; d < 3; d++)
        s[d] = speedup(c, "dash", mri[d], "old", 32);
    numf(c, "DASH speedup at P=32: 128 %.1f, 256 %.1f, 512 %.1f", s[0], s[1], s[2]);
    check(c, s[1] > s[0] && s[1] > s[2], "256 is not the best");
}

/* §3.4.4: across data sets the Challenge differs less than DASH */
static void ev_chal_sizes(ectx *c)
{
    const char *ms[2] = { "challenge", "dash" };
    double spread[2];
    for (int i = 0; i < 2; i++) {
        double lo = INFINITY, hi = 0;
        for (int d = 0; d < 3; d++) {
            double s = speedup(c, ms[i], mri[d], "old", 16);
            lo = SW_MIN(lo, s);
            hi = SW_MAX(hi, s);
        }
        spread[i] = hi / lo;
        numf(c, "%s%s max/min speedup over the sizes at P=16: %.2f", i ? "; " : "", mname(ms[i]), spread[i]);
    }
    check(c, spread[0] < spread[1], "the Challenge's spread is not the smaller");
}

static const prec *old_sim(ectx *c, int P)
{
    return get(c, "sim-dsm", mri[2], "old", P);
}

/* Fig 7: replacements and true sharing make most misses */
static void ev_fig7a(ectx *c)
{
    for (int i = 1; i < NP; i++) {
        const prec *r = old_sim(c, all_p[i]);
        if (!r)
            continue;
        double nc = nc_misses(&r->steady);
        double s = nc > 0 ? (r->steady.k[K_CAP] + r->steady.k[K_CONF] + r->steady.k[K_TRUE]) / nc : NAN;
        numf(c, "%sP=%d %.0f%%", i > 1 ? ", " : "replacement + true sharing of the non-cold misses: ", all_p[i],
             100 * s);
        check(c, s >= 0.8, "P=%d: %.0f%%", all_p[i], 100 * s);
    }
}

/* Fig 7: true sharing grows with P and dominates */
static void ev_fig7b(ectx *c)
{
    double prev = -1;
    int rising = 1;
    const prec *last = NULL;
    for (int i = 1; i < NP; i++) {
        const prec *r = old_sim(c, all_p[i]);
        if (!r)
            continue;
        double nc = nc_misses(&r->steady), s = nc > 0 ? r->steady.k[K_TRUE] / nc : NAN;
        numf(c, "%sP=%d %.0f%%", i > 1 ? ", " : "true sharing of the non-cold misses: ", all_p[i], 100 * s);
        if (prev >= 0 && s < prev)
            rising = 0;
        prev = s;
        last = r;
    }
    if (c->nmiss || !last)
        return;
    check(c, rising, "not rising with P");
    int top = 1;
    for (int k = K_CAP; k < K_N; k++)
        top &= last->steady.k[K_TRUE] >= last->steady.k[k];
    check(c, top, "true sharing is not the largest class at P=32");
}

/* Fig 7: capacity misses fall */
static void ev_fig7c(ectx *c)
{
    const prec *a = old_sim(c, 1), *b = old_sim(c, 32);
    if (!a || !b)
        return;
    double r1 = a->steady.k[K_CAP] / a->steady.refs, r32 = b->steady.k[K_CAP] / b->steady.refs;
    numf(c, "capacity misses per 1000 references: P=1 %.3f, P=32 %.3f", 1e3 * r1, 1e3 * r32);
    check(c, r32 < r1, "they do not fall");
}

/* Fig 7: the miss rate rises slowly */
static void ev_fig7d(ectx *c)
{
    const prec *a = old_sim(c, 1), *b = old_sim(c, 32);
    if (!a || !b)
        return;
    double r1 = a->steady.misses / a->steady.refs, r32 = b->steady.misses / b->steady.refs;
    numf(c, "steady miss rate P=1 %.2f%%, P=32 %.2f%% (x%.2f)", 100 * r1, 100 * r32, r32 / r1);
    check(c, r32 / r1 <= 2, "x%.2f", r32 / r1);
}

/* Fig 7: more remote, more contended */
static void ev_fig7e(ectx *c)
{
    const prec *a = old_sim(c, 2), *b = old_sim(c, 32);
    if (!a || !b)
        return;
    double f2 = a->steady.remote / a->steady.misses, f32 = b->steady.remote / b->steady.misses;
    double c2 = a->steady.contention / a->steady.misses, c32 = b->steady.contention / b->steady.misses;
    numf(c, "remote share of misses P=2 %.0f%%, P=32 %.0f%%; contention cycles a miss %.1f, %.1f", 100 * f2,
         100 * f32, c2, c32);
    check(c, f32 > f2, "the remote share does not grow");
    check(c, c32 >= 1.5 * c2, "contention a miss grows x%.2f, not 1.5", c32 / c2);
}

/* §3.4.2: the interface between the phases */
static void ev_interface(ectx *c)
{
    const prec *r = old_sim(c, 32);
    if (!r)
        return;
    double w = r->ph_true[PH_WARP], k = r->ph_true[PH_COMP];
    numf(c, "old P=32 true-sharing misses: warp %.0f, compositing %.0f (all frames)", w, k);
    check(c, w > k, "the compositing has more");
}

static const prec *line_rec(ectx *c, const char *v, unsigned line)
{
    pq q = { "sim-dsm", mri[2], v, 32, 3.0, line, 0, 0 };
    return getq(c, &q);
}

static const unsigned lines[5] = { 16, 32, 64, 128, 256 };

/* Fig 8: true sharing, cold and capacity fall fast with the line */
static void ev_fig8a(ectx *c)
{
    const prec *r[5];
    for (int i = 0; i < 5; i++)
        r[i] = line_rec(c, "old", lines[i]);
    if (c->nmiss)
        return;
    const int ks[3] = { K_TRUE, K_COLD, K_CAP };
    for (int a = 0; a < 3; a++) {
        int k = ks[a], falls = 1;
        double first = r[0]->total.k[k] / r[0]->total.refs, last = r[4]->total.k[k] / r[4]->total.refs;
        for (int i = 1; i < 5; i++)
            falls &= r[i]->total.k[k] / r[i]->total.refs < r[i - 1]->total.k[k] / r[i - 1]->total.refs;
        numf(c, "%s%s per 1000 refs 16 B %.3f, 256 B %.3f", a ? "; " : "", k_names[k], 1e3 * first, 1e3 * last);
        check(c, falls && last <= first / 4, "%s does not fall at every doubling to a quarter", k_names[k]);
    }
}

/* Fig 8: false sharing stays minor */
static void ev_fig8b(ectx *c)
{
    double worst = 0;
    unsigned at = 0;
    for (int i = 0; i < 5; i++) {
        const prec *r = line_rec(c, "old", lines[i]);
        if (!r)
            continue;
        double s = r->total.misses > 0 ? r->total.k[K_FALSE] / r->total.misses : 0;
        if (s >= worst) {
            worst = s;
            at = lines[i];
        }
    }
    if (c->nmiss)
        return;
    numf(c, "false sharing at most %.1f%% of the misses (at %u B lines)", 100 * worst, at);
    check(c, worst <= 0.2, "%.0f%%", 100 * worst);
}

/* §3.4.3: DASH's miss rate much higher */
static void ev_dash_rate(ectx *c)
{
    const int ps[2] = { 1, 16 };
    for (int i = 0; i < 2; i++) {
        const prec *d = get(c, "dash", mri[2], "old", ps[i]), *ch = get(c, "challenge", mri[2], "old", ps[i]),
                   *s = get(c, "sim-dsm", mri[2], "old", ps[i]);
        if (!d || !ch || !s)
            continue;
        double rd = d->steady.misses / d->steady.refs, rc = ch->steady.misses / ch->steady.refs,
               rs = s->steady.misses / s->steady.refs;
        numf(c, "%sP=%d miss rate DASH %.2f%%, Challenge %.2f%%, simulator %.2f%%", i ? "; " : "", ps[i], 100 * rd,
             100 * rc, 100 * rs);
        check(c, rd >= 1.5 * rc && rd >= 1.5 * rs, "P=%d: DASH not 1.5x both", ps[i]);
    }
}

/* §3.4.3: the simulator speeds up better than DASH */
static void ev_sim_vs_dash(ectx *c)
{
    double s = speedup(c, "sim-dsm", mri[2], "old", 32), d = speedup(c, "dash", mri[2], "old", 32);
    numf(c, "old speedup at P=32: simulator %.1f, DASH %.1f", s, d);
    check(c, s > d, "not better");
}

/* Fig 9: old's working set independent of P */
static void ev_fig9a(ectx *c)
{
    double lo = INFINITY, hi = 0, lo2 = INFINITY, hi2 = 0;
    char sz[32];
    for (int i = 0; i < NP; i++) {
        const prec *r = sweep_rec(c, mri[2], "old", all_p[i]);
        if (!r)
            continue;
        double k = ws1(r), k2 = ws2(r);
        fmt_bytes(sz, sizeof sz, k);
        numf(c, "%sP=%d %s", i ? ", " : "old 512 knee: ", all_p[i], sz);
        if (k > 0) {
            lo = SW_MIN(lo, k);
            hi = SW_MAX(hi, k);
        }
        if (k2 > 0) {
            lo2 = SW_MIN(lo2, k2);
            hi2 = SW_MAX(hi2, k2);
        }
    }
    if (c->nmiss)
        return;
    numf(c, " (second knee %g-%g KB)", lo2 / 1024, hi2 / 1024);
    check(c, hi > 0 && hi / lo <= 2, "spread x%.0f over P", hi / lo);
}

/* Fig 9: old's working set grows as n^2 */
static void ev_fig9b(ectx *c)
{
    const char *ds[4] = { mri[0], mri[1], mri[2], "mri-brain-640" };
    double n[4], k1[4], k2[4];
    char sz[32], sz2[32];
    for (int i = 0; i < 4; i++) {
        const prec *r = sweep_rec(c, ds[i], "old", 32);
        n[i] = r ? r->edge : 0;
        k1[i] = r ? ws1(r) : 0;
        k2[i] = r ? ws2(r) : 0;
        fmt_bytes(sz, sizeof sz, k1[i]);
        fmt_bytes(sz2, sizeof sz2, k2[i]);
        numf(c, "%s%s %s (%s)", i ? ", " : "old P=32 knee (second knee): ", dshort(ds[i]), sz, sz2);
    }
    if (c->nmiss)
        return;
    double s1 = loglog_slope(n, k1, 4), s2 = loglog_slope(n, k2, 4);
    numf(c, "; growth n^%.2f (second knee n^%.2f)", s1, s2);
    int grows = 1;
    for (int i = 1; i < 4; i++)
        grows &= k1[i] >= k1[i - 1];
    check(c, grows, "the knee does not grow with the head");
    check(c, s1 >= 1.5 && s1 <= 2.5, "the knee grows as n^%.2f, not n^2 (the plane-sized reuse, second knee, as "
                                     "n^%.2f)", s1, s2);
}

/* Figs 12, 13: new faster */
static void ev_fig12a(ectx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    double worst = 0;
    char at[96] = "";
    for (int i = 0; i < 2; i++)
        for (int d = 0; d < 3; d++)
            for (int p = 3; p < NP; p++) {
                double r = ratio(c, ms[i], mri[d], all_p[p]);
                if (isfinite(r) && r >= worst) {
                    worst = r;
                    snprintf(at, sizeof at, "%s %s P=%d", mname(ms[i]), dshort(mri[d]), all_p[p]);
                }
            }
    if (c->nmiss)
        return;
    numf(c, "largest new/old at P >= 8: %.3f (%s)", worst, at);
    check(c, worst < 1, "new/old %.3f at %s", worst, at);
}

/* Figs 12, 13: the gain grows with the data set and P */
static void ev_fig12b(ectx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        double g[3];
        for (int d = 0; d < 3; d++)
            g[d] = 1 / ratio(c, ms[i], mri[d], 32);
        double g8 = 1 / ratio(c, ms[i], mri[2], 8);
        numf(c, "%s%s old/new at P=32: %.2f, %.2f, %.2f (128, 256, 512); at 512 P=8 %.2f", i ? "; " : "",
             mname(ms[i]), g[0], g[1], g[2], g8);
        if (isfinite(g[0] + g[1] + g[2] + g8)) {
            check(c, g[1] > g[0] && g[2] > g[1], "%s: not growing with the head", mname(ms[i]));
            check(c, g[2] > g8, "%s: not growing with P", mname(ms[i]));
        }
    }
}

/* Fig 14: the difference is memory stall */
static void ev_fig14a(ectx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        const prec *o = get(c, ms[i], mri[2], "old", 32), *n = get(c, ms[i], mri[2], "new", 32);
        if (!o || !n)
            continue;
        double dt = per_frame(o, tot(o)) - per_frame(n, tot(n));
        double ds = per_frame(o, o->t[T_STALL]) - per_frame(n, n->t[T_STALL]);
        numf(c, "%s%s: old - new %.1f ms of processor time a frame, %.1f of it memory stall", i ? "; " : "",
             mname(ms[i]), 1e3 * dt, 1e3 * ds);
        check(c, dt > 0 && ds > 0.5 * dt, "%s: memory stall is not most of the difference", mname(ms[i]));
    }
}

/* Fig 14: new's memory stall no longer dominates */
static void ev_fig14b(ectx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        const prec *n = get(c, ms[i], mri[2], "new", 32);
        if (!n)
            continue;
        double over = tot(n) - n->t[T_BUSY], s = over > 0 ? n->t[T_STALL] / over : NAN;
        numf(c, "%s%s: memory stall %.0f%% of new's overhead", i ? "; " : "", mname(ms[i]), 100 * s);
        check(c, s <= 0.5, "%s: %.0f%%", mname(ms[i]), 100 * s);
    }
}

/* Fig 14: load balance kept */
static void ev_fig14c(ectx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        const prec *o = get(c, ms[i], mri[2], "old", 32), *n = get(c, ms[i], mri[2], "new", 32);
        if (!o || !n)
            continue;
        double so = sync_share(o) + share(o, T_IDLE), sn = sync_share(n) + share(n, T_IDLE);
        numf(c, "%s%s: sync + idle old %.1f%%, new %.1f%%", i ? "; " : "", mname(ms[i]), 100 * so, 100 * sn);
        check(c, sn <= so + 0.05, "%s: new's %.1f%% above old's + 5 points", mname(ms[i]), 100 * sn);
    }
}

/* Fig 15: the CT head alike */
static void ev_fig15(ectx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        double r8 = ratio(c, ms[i], "phantom-ct-511", 8), r16 = ratio(c, ms[i], "phantom-ct-511", 16),
               r32 = ratio(c, ms[i], "phantom-ct-511", 32);
        numf(c, "%s%s new/old P=8 %.3f, 16 %.3f, 32 %.3f", i ? "; " : "", mname(ms[i]), r8, r16, r32);
        if (isfinite(r8 + r16 + r32)) {
            check(c, r8 < 1 && r16 < 1 && r32 < 1, "%s: new not faster at every P >= 8", mname(ms[i]));
            check(c, r32 < r8, "%s: the gain does not grow with P", mname(ms[i]));
        }
    }
}

/* Fig 16: true sharing cut by more than half */
static void ev_fig16a(ectx *c)
{
    for (int p = 16; p <= 32; p *= 2) {
        const prec *o = old_sim(c, p), *n = get(c, "sim-dsm", mri[2], "new", p);
        if (!o || !n)
            continue;
        double r = per_frame(n, n->steady.k[K_TRUE]) / per_frame(o, o->steady.k[K_TRUE]);
        numf(c, "%sP=%d true sharing new/old %.3f", p > 16 ? ", " : "", p, r);
        check(c, r <= 0.5, "P=%d: %.3f", p, r);
    }
}

/* Fig 16: false sharing down too */
static void ev_fig16b(ectx *c)
{
    for (int p = 16; p <= 32; p *= 2) {
        const prec *o = old_sim(c, p), *n = get(c, "sim-dsm", mri[2], "new", p);
        if (!o || !n)
            continue;
        double r = per_frame(n, n->steady.k[K_FALSE]) / per_frame(o, o->steady.k[K_FALSE]);
        numf(c, "%sP=%d false sharing new/old %.3f", p > 16 ? ", " : "", p, r);
        check(c, r < 1, "P=%d: %.3f", p, r);
    }
}

/* Fig 17: new gains more from long lines */
static void ev_fig17(ectx *c)
{
    double g[2];
    const char *vs[2] = { "old", "new" };
    for (int v = 0; v < 2; v++) {
        const prec *a = line_rec(c, vs[v], 16), *b = line_rec(c, vs[v], 256);
        g[v] = a && b ? (b->steady.misses / b->steady.refs) / (a->steady.misses / a->steady.refs) : NAN;
    }
    if (c->nmiss)
        return;
    numf(c, "miss rate at 256 B over 16 B lines: old %.3f, new %.3f", g[0], g[1]);
    check(c, g[1] < g[0], "new's falls less");
}

/* §5.4: new has fewer capacity misses */
static void ev_capacity(ectx *c)
{
    const prec *o = old_sim(c, 32), *n = get(c, "sim-dsm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double r = per_frame(n, n->steady.k[K_CAP]) / per_frame(o, o->steady.k[K_CAP]);
    numf(c, "capacity misses a frame at P=32 new/old %.3f", r);
    check(c, r < 1, "%.3f", r);
}

/* Fig 18a: new's working set shrinks with P */
static void ev_fig18a(ectx *c)
{
    double prev = INFINITY, first = 0, last = 0;
    int mono = 1;
    char sz[32];
    for (int i = 0; i < NP; i++) {
        const prec *r = sweep_rec(c, mri[2], "new", all_p[i]);
        if (!r)
            continue;
        double k = ws1(r);
        fmt_bytes(sz, sizeof sz, k);
        numf(c, "%sP=%d %s", i ? ", " : "new 512 knee: ", all_p[i], sz);
        mono &= k <= prev;
        prev = k;
        if (i == 0)
            first = k;
        last = k;
    }
    if (c->nmiss)
        return;
    check(c, mono && last < first, "does not shrink step by step from P=1 to 32");
}

/* Fig 18b: 64 KB at 512 / 32 */
static void ev_fig18b(ectx *c)
{
    const prec *r = sweep_rec(c, mri[2], "new", 32);
    if (!r)
        return;
    char sz[32], sz2[32];
    double k = ws1(r);
    fmt_bytes(sz, sizeof sz, k);
    fmt_bytes(sz2, sizeof sz2, ws2(r));
    numf(c, "new 512 P=32 knee %s (second knee %s)", sz, sz2);
    check(c, k >= 32768 && k <= 131072, "%s is not 32-128 KB", sz);
}

/* §5.4: new's working sets tighter */
static void ev_tighter(ectx *c)
{
    const char *ds[4] = { mri[0], mri[1], mri[2], "mri-brain-640" };
    char a[32], b[32];
    for (int i = 0; i < 4; i++) {
        const prec *o = sweep_rec(c, ds[i], "old", 32), *n = sweep_rec(c, ds[i], "new", 32);
        if (!o || !n)
            continue;
        fmt_bytes(a, sizeof a, ws1(o));
        fmt_bytes(b, sizeof b, ws1(n));
        numf(c, "%s%s old %s, new %s", i ? "; " : "P=32: ", dshort(ds[i]), a, b);
        check(c, ws1(n) <= ws1(o), "%s: new's is larger", dshort(ds[i]));
    }
}

/* §5.4: new speeds up better on DASH for bigger heads */
static void ev_new_dash_sizes(ectx *c)
{
    double s[3];
    for (int d = 0; d < 3; d++)
        s[d] = speedup(c, "dash", mri[d], "new", 32);
    numf(c, "new's DASH speedup at P=32: 128 %.1f, 256 %.1f, 512 %.1f", s[0], s[1], s[2]);
    check(c, s[1] > s[0] && s[2] > s[1], "not growing with the head");
}

/* Fig 19: Origin2000 */
static void ev_fig19(ectx *c)
{
    double r = ratio(c, "origin2000", mri[2], 16);
    numf(c, "new/old at P=16: %.3f", r);
    check(c, r <= 0.9, "%.3f", r);
}

/* Fig 20: SVM */
static void ev_fig20(ectx *c)
{
    for (int d = 1; d < 3; d++) {
        double r = ratio(c, "svm", mri[d], 32);
        numf(c, "%s%s new/old at P=32 %.3f", d > 1 ? "; " : "", dshort(mri[d]), r);
        check(c, r <= 0.8, "%s: %.3f", dshort(mri[d]), r);
    }
}

/* §6: vastly improved speedups on SVM */
static void ev_svm_vastly(ectx *c)
{
    double so = speedup(c, "svm", mri[2], "old", 32), sn = speedup(c, "svm", mri[2], "new", 32);
    numf(c, "SVM speedup at P=32: old %.1f, new %.1f (x%.2f)", so, sn, sn / so);
    check(c, sn >= 1.5 * so, "x%.2f", sn / so);
}

/* Fig 21: old's data and barrier wait */
static void ev_fig21a(ectx *c)
{
    const prec *o = get(c, "svm", mri[2], "old", 32);
    if (!o)
        return;
    double d = share(o, T_DATA), b = share(o, T_BARRIER);
    numf(c, "old on SVM P=32: data wait %.0f%%, barrier %.0f%%, busy %.0f%%", 100 * d, 100 * b, 100 * share(o, T_BUSY));
    check(c, d + b >= 0.5, "data + barrier %.0f%% below half", 100 * (d + b));
}

/* Fig 21: the barrier's cost comes from communication */
static void ev_fig21b(ectx *c)
{
    const prec *s = get(c, "svm", mri[2], "old", 32), *d = old_sim(c, 32);
    if (!s || !d)
        return;
    double bs = share(s, T_BARRIER), bd = share(d, T_BARRIER);
    numf(c, "old's barrier share at P=32: SVM %.1f%%, simulator %.1f%%", 100 * bs, 100 * bd);
    check(c, bs >= 2 * bd, "SVM's is not twice the simulator's");
}

/* Fig 22: new cuts data and barrier wait */
static void ev_fig22a(ectx *c)
{
    const prec *o = get(c, "svm", mri[2], "old", 32), *n = get(c, "svm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double dr = per_frame(n, n->t[T_DATA]) / per_frame(o, o->t[T_DATA]);
    double bo = per_frame(o, o->t[T_BARRIER]), bn = per_frame(n, n->t[T_BARRIER]);
    numf(c, "SVM P=32 new/old: data wait %.3f; barrier %.1f vs %.1f ms a frame", dr, 1e3 * bn, 1e3 * bo);
    check(c, dr <= 0.5, "data wait new/old %.3f", dr);
    check(c, bn < bo, "barrier not lower");
}

/* Fig 22: new's lock time a bit higher */
static void ev_fig22b(ectx *c)
{
    const prec *o = get(c, "svm", mri[2], "old", 32), *n = get(c, "svm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double lo = per_frame(o, o->t[T_LOCK]), ln = per_frame(n, n->t[T_LOCK]);
    numf(c, "SVM P=32 lock time a frame: old %.2f ms, new %.2f ms", 1e3 * lo, 1e3 * ln);
    check(c, ln > lo, "new's is not higher");
}

/* §1, §6: the gain grows along the machines */
static void ev_order(ectx *c)
{
    double g[5];
    for (int i = 0; i < 5; i++) {
        g[i] = 1 / ratio(c, five[i], mri[2], pmax(five[i]));
        numf(c, "%s%s %.2f", i ? " < " : "old/new: ", mname(five[i]), g[i]);
    }
    if (c->nmiss)
        return;
    for (int i = 1; i < 5; i++)
        check(c, g[i] > g[i - 1], "%s %.2f is not above %s %.2f", mname(five[i]), g[i], mname(five[i - 1]), g[i - 1]);
}

/* §1: new better on all five */
static void ev_five(ectx *c)
{
    for (int i = 0; i < 5; i++) {
        double r = ratio(c, five[i], mri[2], pmax(five[i]));
        numf(c, "%s%s %.3f", i ? ", " : "new/old: ", mname(five[i]), r);
        if (isfinite(r))
            check(c, r < 1, "%s %.3f", mname(five[i]), r);
    }
}

/* §4.1: the warp's imbalance */
static void ev_warp_balance(ectx *c)
{
    const prec *n = get(c, "sim-dsm", mri[2], "new", 32);
    if (!n)
        return;
    double mx = 0, mean = 0;
    for (int t = 0; t < n->nth; t++) {
        double w = n->th_warp[t] - n->th_warp_wait[t];
        mx = SW_MAX(mx, w);
        mean += w / n->nth;
    }
    double frame = n->all_frames > 0 ? n->all_frames * n->steady_ms / 1e3 : NAN;
    double s = (mx - mean) / frame;
    numf(c, "new P=32: warp max - mean %.2f ms over %d frames, %.1f%% of the frames' time", 1e3 * (mx - mean),
         n->all_frames, 100 * s);
    check(c, s <= 0.05, "%.1f%%", 100 * s);
}

static const prec *step15(ectx *c, const char *v, int P)
{
    pq q = { "sim-dsm", mri[2], v, P, 15.0, 0, 0, 0 };
    return getq(c, &q);
}

static double phase_s(const prec *r, int p)
{
    return r->ph_busy[p] + r->ph_stall[p] + r->ph_sync[p];
}

/* §4.2: profiling costs 10-15% */
static void ev_s42(ectx *c)
{
    const int ps[2] = { 16, 32 };
    for (int i = 0; i < 2; i++) {
        const prec *n = step15(c, "new", ps[i]);
        if (!n)
            continue;
        double s = (phase_s(n, PH_PROF) + phase_s(n, PH_PART)) / phase_s(n, PH_COMP);
        numf(c, "%sP=%d (profile + partition) / compositing %.1f%%", i ? "; " : "", ps[i], 100 * s);
        check(c, s >= 0.05 && s <= 0.2, "P=%d: %.1f%%", ps[i], 100 * s);
    }
}

/* §4.3: a serial partition adds 50% */
static void ev_s43(ectx *c)
{
    const prec *s = step15(c, "new-serialpart", 32), *o = step15(c, "old", 32), *n = step15(c, "new", 32);
    if (!s || !o || !n)
        return;
    double cs = per_frame(s, phase_s(s, PH_COMP) + phase_s(s, PH_PART) + phase_s(s, PH_PROF));
    double co = per_frame(o, phase_s(o, PH_COMP));
    double cn = per_frame(n, phase_s(n, PH_COMP) + phase_s(n, PH_PART) + phase_s(n, PH_PROF));
    numf(c, "P=32 compositing with its partition a frame: serial %.1f ms, parallel %.1f ms, old %.1f ms "
            "(serial / old %.2f)", 1e3 * cs, 1e3 * cn, 1e3 * co, cs / co);
    check(c, cs / co >= 1.25, "serial / old %.2f", cs / co);
}

/* the steal's synchronization: lock waits and the queue references' miss
 * stall (counted under phase sync, their time inside the compositing) */
static double steal_sync(const prec *r)
{
    double l = 0;
    for (int p = 0; p < PH_N; p++)
        l += r->ph_lock[p];
    return l + r->ph_stall_cyc_s[PH_SYNC];
}

/* §4.4: single-scanline stealing costs 10x */
static void ev_s44(ectx *c)
{
    pq q = { "sim-dsm", mri[2], "new", 32, 3.0, 0, 0, 1 };
    const prec *n1 = getq(c, &q), *o = old_sim(c, 32);
    if (!n1 || !o)
        return;
    double a = per_frame(n1, steal_sync(n1)), b = per_frame(o, steal_sync(o));
    numf(c, "P=32 steal synchronization a frame: new at 1 row %.2f ms, old %.2f ms (x%.1f)", 1e3 * a, 1e3 * b, a / b);
    check(c, a >= 5 * b, "x%.1f", a / b);
}

/* goals */
static void ev_goal_ratio(ectx *c)
{
    double r = ratio(c, "sim-dsm", mri[2], 32);
    numf(c, "new/old %.3f", r);
    check(c, r <= 0.8, "%.3f", r);
}

static void ev_goal_idle(ectx *c)
{
    const prec *o = old_sim(c, 32), *n = get(c, "sim-dsm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double io = share(o, T_IDLE), in = share(n, T_IDLE);
    numf(c, "idle old %.1f%% (barrier %.1f%%), new %.1f%%", 100 * io, 100 * share(o, T_BARRIER), 100 * in);
    check(c, in <= io + 0.05, "new %.1f%% > old %.1f%% + 5", 100 * in, 100 * io);
}

typedef struct finding {
    const char *id, *figure, *sentence, *test;
    void (*eval)(ectx *c);
    const char *undecidable;   /* always undecidable, why (NULL: evaluated) */
} finding;

#define OLD512 "old, mri-brain-512, "
static const finding table[] = {
    { "fig2", "Fig. 2, section 2",
      "[shear-warp is] almost 4-7 times faster than a functionally \"equivalent\" efficient ray-casting algorithm",
      "serial shear-warp against the reference ray caster on one machine", NULL,
      "a native comparison (`shearbench compare`), not in the simulated records" },
    { "fig4", "Fig. 4, section 3.4.1",
      "it does not obtain nearly as good self-relative speedup on multiprocessors as a ray caster",
      OLD512 "each of DASH, Challenge, simulator: efficiency S(P)/P at the machine's largest P (32; Challenge 16) "
             "below 0.75 and below its efficiency at P = 4", ev_fig4, NULL },
    { "fig5-dash", "Fig. 5, section 3.4.1",
      "About 50% of the execution time is spent in the memory system on DASH with 32 processors, compared with 18% "
      "on a single processor",
      OLD512 "DASH: memory-stall share of the steady frames' time 35-65% at P = 32 and 9-27% at P = 1", ev_fig5a,
      NULL },
    { "fig5-major", "Fig. 5, section 3.4.1",
      "It is clearly the time spent stalled on the memory system that dominates the decline in parallel "
      "performance ... The memory stall fraction is a little smaller on the other systems",
      OLD512 "at the largest P of DASH, Challenge and simulator: memory stall above sync + idle, and DASH's share the "
             "largest of the three", ev_fig5b, NULL },
    { "fig6-dash", "Fig. 6, section 3.4.1",
      "Speedups on the distributed-memory DASH are in all cases considerably smaller than on the centralized-memory "
      "Challenge",
      "old, the MRI heads 128, 256, 512 at P = 16: DASH's speedup at most 0.9 x the Challenge's", ev_fig6a, NULL },
    { "fig6-256", "Fig. 6, section 3.4.1",
      "the speedup on DASH is best for the intermediate 256^3 data set and degrades for the smaller and larger ones",
      "old on DASH at P = 32: the 256 head's speedup above the 128's and the 512's", ev_fig6b, NULL },
    { "s344-challenge", "Fig. 6, section 3.4.4",
      "On the centralized-memory Challenge, the difference in cost between communication and capacity misses is "
      "very small, so the differences across data set sizes are smaller as well",
      "old at P = 16: max/min speedup over the three MRI heads smaller on the Challenge than on DASH", ev_chal_sizes,
      NULL },
    { "fig7-classes", "Fig. 7, section 3.4.2", "Most of the cache misses are due to replacements and true sharing",
      OLD512 "simulator, steady frames, cold misses left out: capacity + conflict + true sharing at least 80% of the "
             "misses at every P = 2..32", ev_fig7a, NULL },
    { "fig7-true", "Fig. 7, section 3.4.2",
      "As the number of processors increases, true sharing misses dominate",
      OLD512 "simulator: true sharing's share of the non-cold steady misses rising from P = 2 to 32, the largest class "
             "at P = 32", ev_fig7b, NULL },
    { "fig7-capacity", "Fig. 7, section 3.4.2",
      "Capacity misses decrease, due to larger aggregate cache space for the same data set",
      OLD512 "simulator: capacity misses per reference lower at P = 32 than at P = 1", ev_fig7c, NULL },
    { "fig7-rate", "Fig. 7, section 3.4.2",
      "the overall miss rate does not increase very quickly with the number of processors",
      OLD512 "simulator: steady miss rate at P = 32 at most 2 x P = 1's", ev_fig7d, NULL },
    { "fig7-remote", "Fig. 7, section 3.4.2",
      "a much larger fraction of the misses are remote (not satisfied locally), and the misses undergo "
      "significantly greater contention",
      OLD512 "simulator: remote share of the misses higher at P = 32 than at P = 2, contention cycles a miss at least "
             "1.5 x P = 2's", ev_fig7e, NULL },
    { "s342-interface", "section 3.4.2",
      "the major source of inherent communication is at the interface between the compositing and warp phases",
      OLD512 "simulator, P = 32: more true-sharing misses in the warp (reading what others composited) than in the "
             "compositing", ev_interface, NULL },
    { "s342-remote-capacity", "section 3.4.2",
      "while the capacity miss rate decreases, more of the capacity misses are satisfied remotely",
      "capacity misses split by where they were served", NULL,
      "the records split misses by class and, apart, by where they were served, not both" },
    { "fig8-fall", "Fig. 8, section 3.4.3",
      "The true sharing miss rate as well as the cold and capacity miss rates drop quickly with increasing line "
      "size, at least up to 256 bytes",
      OLD512 "simulator, P = 32, lines 16..256 B (1 MB 4-way kept): true-sharing, cold and capacity misses per "
             "reference (all frames) lower at every doubling, at 256 B at most a quarter of 16 B's", ev_fig8a, NULL },
    { "fig8-false", "Fig. 8, section 3.4.3", "false sharing does not become a particularly major issue",
      OLD512 "simulator, P = 32: false sharing at most 20% of the misses at every line size", ev_fig8b, NULL },
    { "s343-dash-rate", "section 3.4.3",
      "DASH experiences a much higher miss rate than those systems [Challenge, simulator] in both uniprocessor and "
      "multiprocessor executions",
      OLD512 "the coherent cache's steady miss rate on DASH at least 1.5 x the Challenge's and the simulator's at "
             "P = 1 and P = 16", ev_dash_rate, NULL },
    { "s343-sim-dash", "section 3.4.3",
      "the speedups on the simulator being better than on DASH despite the faster processors modeled",
      OLD512 "speedup at P = 32 higher on the simulator than on DASH", ev_sim_vs_dash, NULL },
    { "fig9-p", "Fig. 9, section 3.4.4",
      "the size of the important working set of the parallel shear warp program is quite independent of the number "
      "of processors used",
      OLD512 "simulator, 64 B 4-way caches 1 KB-16 MB: the knee (records' rule) at P = 1..32 within a factor 2",
      ev_fig9a, NULL },
    { "fig9-n2", "Fig. 9, section 3.4.4",
      "[it] grows with the size of the data set ... roughly proportional to the size of a plane through the volume "
      "... proportional to n^2",
      "old, P = 32, the MRI heads 128, 256, 512, 640: the knee not smaller for a larger head, and growing as n^k "
      "with k in 1.5..2.5 (least squares over the four heads; n the volume's longest edge)", ev_fig9b, NULL },
    { "fig12-better", "Figs. 12, 13, section 5.1", "The new algorithm's speedups are better",
      "DASH and simulator, the three MRI heads: new/old of the steady frame time below 1 at every P = 8, 16, 32",
      ev_fig12a, NULL },
    { "fig12-larger", "Figs. 12, 13, section 5.1",
      "and especially so for larger data sets and larger number of processors",
      "DASH and simulator: old/new at P = 32 growing 128 < 256 < 512, and at 512 larger at P = 32 than at P = 8",
      ev_fig12b, NULL },
    { "fig14-stall", "Fig. 14, section 5.1",
      "major difference between the old and new parallel programs is in data access stall",
      "DASH and simulator, 512, P = 32: memory stall more than half of old's minus new's processor time a frame",
      ev_fig14a, NULL },
    { "fig14-overhead", "Fig. 14, section 5.1", "[data access stall] no longer dominates the overhead",
      "DASH and simulator, 512, P = 32: memory stall at most half of new's non-busy time", ev_fig14b, NULL },
    { "fig14-balance", "Fig. 14, section 5.1", "load balance is preserved in the new parallel shear warper as well",
      "DASH and simulator, 512, P = 32: new's sync + idle share at most old's + 5 points", ev_fig14c, NULL },
    { "fig15-ct", "Fig. 15, section 5.1", "the results are similar to the CT human head data sets as well",
      "phantom-ct-511 (511^3 CT head phantom) on DASH and the simulator: new/old below 1 at P = 8, 16, 32 and "
      "lower at 32 than at 8", ev_fig15, NULL },
    { "fig16-true", "Fig. 16, section 5.2",
      "the new algorithm greatly decreases the sharing misses, particularly true sharing misses",
      "simulator, 512, steady frames: new/old of true-sharing misses a frame at most 0.5 at P = 16 and 32",
      ev_fig16a, NULL },
    { "fig16-false", "Fig. 16, section 5.2", "False sharing misses are also reduced somewhat",
      "simulator, 512, steady frames: new/old of false-sharing misses a frame below 1 at P = 16 and 32", ev_fig16b,
      NULL },
    { "fig17-lines", "Fig. 17, section 5.3", "the new algorithm benefits even more from even longer cache lines",
      "simulator, 512, P = 32: steady miss rate at 256 B lines over 16 B lines lower for new than for old", ev_fig17,
      NULL },
    { "s54-capacity", "section 5.4", "the new program reduces not only communication but also capacity misses",
      "simulator, 512, P = 32: new/old of steady capacity misses a frame below 1", ev_capacity, NULL },
    { "fig18-p", "Fig. 18a, section 5.4",
      "unlike in the old program, the working set of the new program decreases (slowly) with increasing number of "
      "processors",
      "new, 512, simulator caches 1 KB-16 MB: the knee (records' rule) not larger at each doubling of P = 1..32, "
      "smaller at 32 than at 1", ev_fig18a, NULL },
    { "fig18-64k", "Fig. 18b, section 5.4",
      "Even for the data set as big as 512^3 voxels, the working set is as small as 64K bytes",
      "new, 512, P = 32: the knee in 32-128 KB", ev_fig18b, NULL },
    { "s54-tighter", "Figs. 9, 18, section 5.4", "the new program has tighter working sets than the old program",
      "P = 32, each MRI head: new's knee at most old's", ev_tighter, NULL },
    { "s54-dash-sizes", "Fig. 12, section 5.4",
      "unlike the old program, this program speeds up better on DASH for bigger data sets",
      "new on DASH at P = 32: speedup growing 128 < 256 < 512", ev_new_dash_sizes, NULL },
    { "s41-warp", "section 4.1",
      "even without stealing, the resulting load imbalance in warp does not hurt overall performance much",
      "new, simulator, 512, P = 32: the largest thread's warp minus the mean at most 5% of the frames' time",
      ev_warp_balance, NULL },
    { "s42-profiling", "section 4.2", "profiling adds 10% to 15% overhead to the compositing time for a frame",
      "new, simulator, 512, every frame profiled (step 15): (profile + partition) / compositing in 5-20% at P = 16 "
      "and 32", ev_s42, NULL },
    { "s43-serial", "section 4.3",
      "[a serial partition] increases the original compositing time by 50% compared with the old shear warper",
      "simulator, 512, step 15, P = 32: new-serialpart's compositing + profile + partition a frame at least 1.25 x "
      "old's compositing", ev_s43, NULL },
    { "s44-steal", "section 4.4",
      "[stealing single scanlines] resulted in a synchronization overhead for task stealing about 10 times higher "
      "than that in the original parallel algorithm",
      "simulator, 512, P = 32: new at steal chunk 1 against old (tuned): lock waits + queue references a frame at "
      "least 5 x old's", ev_s44, NULL },
    { "fig19-origin", "Fig. 19, section 5.5.1", "The new algorithm outperforms the old one significantly",
      "Origin2000, 512, P = 16: new/old at most 0.9", ev_fig19, NULL },
    { "fig20-svm", "Fig. 20, section 5.5.2",
      "the new algorithm substantially outperforms the old one on the SVM platform",
      "SVM, the 256 and 512 heads, P = 32: new/old at most 0.8", ev_fig20, NULL },
    { "s6-svm-vastly", "section 6",
      "vastly improved speedups on software page-based shared virtual memory platforms",
      "SVM, 512, P = 32: new's speedup at least 1.5 x old's", ev_svm_vastly, NULL },
    { "fig21-wait", "Fig. 21, section 5.5.2",
      "the old parallel program has extremely high data and barrier wait time",
      "SVM, old, 512, P = 32: data wait + barrier at least half the steady frames' time", ev_fig21a, NULL },
    { "fig21-barrier", "Fig. 21, section 5.5.2",
      "The barrier between the compositing and warp phases is very expensive, not due to the barrier operation "
      "itself or the computational load imbalance, but due to the contention induced by communication",
      "old, 512, P = 32: the barrier's share on SVM at least 2 x on the simulator (the same program and imbalance, "
      "cheap communication)", ev_fig21b, NULL },
    { "fig22-wait", "Fig. 22, section 5.5.2",
      "the new parallel shear warper greatly reduces communication and contention, resulting in less data and "
      "barrier wait time",
      "SVM, 512, P = 32: new/old of data wait a frame at most 0.5, new's barrier wait lower", ev_fig22a, NULL },
    { "fig22-lock", "Fig. 22, section 5.5.2", "Even though the lock overhead is a bit higher",
      "SVM, 512, P = 32: new's lock time a frame above old's", ev_fig22b, NULL },
    { "s1-order", "sections 1, 6",
      "The magnitude of the improvement increases as we move along these types of systems",
      "512, at each machine's P (Challenge, Origin2000 16; DASH, simulator, SVM 32): old/new increasing Challenge < "
      "DASH < simulator < Origin2000 < SVM", ev_order, NULL },
    { "s1-five", "sections 1, 6",
      "this new method performs substantially better on five very different types of shared address space "
      "platforms",
      "512, at each machine's P: new/old below 1 on all five", ev_five, NULL },
    { "goal-dsm", "goal",
      "[the project's goal] sim-dsm, P = 32: new/old <= 0.8",
      "simulator, 512, P = 32, both at their tuned chunks: new/old of the steady frame time at most 0.8",
      ev_goal_ratio, NULL },
    { "goal-idle", "goal", "[the project's goal] new's idle share <= old's + 5 points",
      "simulator, 512, P = 32: new's idle share of the steady frames' time at most old's + 5 points", ev_goal_idle,
      NULL },
};

int sw_paper_count(void)
{
    return (int)SW_ARRAY_LEN(table);
}

const char *sw_paper_id(int i)
{
    return i >= 0 && i < sw_paper_count() ? table[i].id : NULL;
}

const char *sw_paper_verdict_name(sw_paper_verdict v)
{
    return v == SW_PAPER_HOLDS ? "holds" : v == SW_PAPER_NOT ? "does not hold" : "undecidable";
}

int sw_paper_evaluate(const char *const *inputs, int n, sw_paper_eval *out, sw_error *err)
{
    memset(out, 0, sizeof *out);
    pset s = { 0 };
    for (int i = 0; i < n; i++)
        if (load(inputs[i], &s, err) != 0) {
            free(s.r);
            return -1;
        }
    out->rows = calloc(SW_ARRAY_LEN(table), sizeof *out->rows);
    if (!out->rows) {
        free(s.r);
        return sw_error_set(err, "out of memory");
    }
    out->n = (int)SW_ARRAY_LEN(table);
    out->records = s.n;
    out->paper_records = s.paper;
    for (int i = 0; i < out->n; i++) {
        const finding *f = &table[i];
        sw_paper_row *o = &out->rows[i];
        o->id = f->id;
        o->figure = f->figure;
        o->sentence = f->sentence;
        o->test = f->test;
        if (f->undecidable) {
            o->verdict = SW_PAPER_UNDECIDABLE;
            snprintf(o->why, sizeof o->why, "%s", f->undecidable);
        } else {
            ectx c = { .s = &s, .o = o };
            f->eval(&c);
            if (c.nmiss) {
                /* the numbers of the records that are there would be half a test */
                o->verdict = SW_PAPER_UNDECIDABLE;
                o->number[0] = '\0';
                snprintf(o->why, sizeof o->why, "no record of %s", c.miss);
            } else if (!c.checked) {
                o->verdict = SW_PAPER_UNDECIDABLE;
                if (!o->why[0])
                    snprintf(o->why, sizeof o->why, "the records give nothing to test");
            } else {
                o->verdict = c.fail ? SW_PAPER_NOT : SW_PAPER_HOLDS;
                if (!c.fail)
                    o->why[0] = '\0';
            }
        }
        out->holds += o->verdict == SW_PAPER_HOLDS;
        out->not_holds += o->verdict == SW_PAPER_NOT;
        out->undecidable += o->verdict == SW_PAPER_UNDECIDABLE;
    }
    free(s.r);
    return 0;
}

void sw_paper_eval_free(sw_paper_eval *e)
{
    free(e->rows);
    memset(e, 0, sizeof *e);
}

const sw_paper_row *sw_paper_find(const sw_paper_eval *e, const char *id)
{
    for (int i = 0; i < e->n; i++)
        if (!strcmp(e->rows[i].id, id))
            return &e->rows[i];
    return NULL;
}

/* ---- the report section ------------------------------------------------------------- */

int sw_report_paper_build(const char *const *inputs, int n, const char *out_dir, sw_report_paper *out,
                          sw_error *err)
{
    memset(out, 0, sizeof *out);
    sw_paper_eval e;
    if (sw_paper_evaluate(inputs, n, &e, err) != 0)
        return -1;
    sw_rx_buf md = { 0 }, html = { 0 }, term = { 0 }, csv = { 0 };
    int rc = 0;
    if (e.paper_records > 0) {
        sw_rx_printf(&md, "## Findings of the paper\n\n");
        sw_rx_printf(&md,
                     "Each finding of the paper with the test that decides it (reports/paper.md), the numbers "
                     "the records give, and the verdict: %d hold, %d do not hold, %d undecidable (of %d; %d "
                     "simulated records, %d from the paper recipes). Frame times are the mean simulated frame "
                     "over the steady frames (after the first `warmup`), each variant at its tuned chunk; "
                     "shares are of the steady frames' processor time.\n\n",
                     e.holds, e.not_holds, e.undecidable, e.n, e.records, e.paper_records);
        sw_rx_printf(&md, "| finding | figure | the paper | test | the records | verdict |\n"
                          "|:---|:---|:---|:---|:---|:---|\n");
        sw_rx_printf(&html, "<h2>Findings of the paper</h2>\n<p>%d hold, %d do not hold, %d undecidable (of %d).</p>\n"
                            "<table><tr><th>finding</th><th class=\"t\">figure</th><th class=\"t\">the paper</th>"
                            "<th class=\"t\">test</th><th class=\"t\">the records</th><th class=\"t\">verdict</th></tr>\n",
                     e.holds, e.not_holds, e.undecidable, e.n);
        sw_rx_printf(&term, "\nFindings of the paper: %d hold, %d do not hold, %d undecidable (of %d)\n", e.holds,
                     e.not_holds, e.undecidable, e.n);
        sw_rx_printf(&csv, "id,figure,verdict,number,why,test\n");
        for (int i = 0; i < e.n; i++) {
            const sw_paper_row *r = &e.rows[i];
            char verdict[900];
            snprintf(verdict, sizeof verdict, "%s%s%s", sw_paper_verdict_name(r->verdict), r->why[0] ? ": " : "",
                     r->why);
            sw_rx_printf(&md, "| %s | ", r->id);
            sw_rx_md(&md, r->figure);
            sw_rx_printf(&md, " | ");
            sw_rx_md(&md, r->sentence);
            sw_rx_printf(&md, " | ");
            sw_rx_md(&md, r->test);
            sw_rx_printf(&md, " | ");
            sw_rx_md(&md, r->number[0] ? r->number : "-");
            sw_rx_printf(&md, " | **%s**%s", sw_paper_verdict_name(r->verdict), r->why[0] ? ": " : "");
            sw_rx_md(&md, r->why);
            sw_rx_printf(&md, " |\n");
            const char *cells[6] = { r->id, r->figure, r->sentence, r->test, r->number[0] ? r->number : "-", verdict };
            sw_rx_printf(&html, "<tr>");
            for (int k = 0; k < 6; k++) {
                sw_rx_printf(&html, k ? "<td class=\"t\">" : "<td>");
                sw_rx_html(&html, cells[k]);
                sw_rx_printf(&html, "</td>");
            }
            sw_rx_printf(&html, "</tr>\n");
            sw_rx_printf(&term, "  %-22s %-13s %s\n", r->id, sw_paper_verdict_name(r->verdict),
                         r->number[0] ? r->number : "-");
            if (r->why[0])
                sw_rx_printf(&term, "  %-22s %-13s %s\n", "", "", r->why);
            const char *fields[6] = { r->id, r->figure, sw_paper_verdict_name(r->verdict), r->number, r->why, r->test };
            for (int k = 0; k < 6; k++) {
                if (k)
                    sw_rx_printf(&csv, ",");
                sw_rx_csv(&csv, fields[k]);
            }
            sw_rx_printf(&csv, "\n");
        }
        sw_rx_printf(&md, "\n");
        sw_rx_printf(&html, "</table>\n");
        char path[1400];
        snprintf(path, sizeof path, "%s/findings.csv", out_dir);
        rc = sw_rx_write(path, &csv, err);
        out->findings = e.n;
    }
    if (md.oom || html.oom || term.oom) {
        rc = sw_error_set(err, "out of memory");
    }
    free(csv.s);
    sw_paper_eval_free(&e);
    out->md = md.s ? md.s : strdup("");
    out->html = html.s ? html.s : strdup("");
    out->term = term.s ? term.s : strdup("");
    if (!out->md || !out->html || !out->term) {
        sw_report_paper_free(out);
        return sw_error_set(err, "out of memory");
    }
    return rc;
}

void sw_report_paper_free(sw_report_paper *p)
{
    free(p->md);
    free(p->html);
    free(p->term);
    memset(p, 0, sizeof *p);
}
