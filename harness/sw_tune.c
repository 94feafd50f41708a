#include "sw_tune.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sw_run.h"

void sw_tune_params_default(sw_tune_params *p)
{
    memset(p, 0, sizeof *p);
    p->start = p->lo = p->hi = 1;
    /* 6 is the fewest samples whose [min, max] covers the median at 95%
     * (1 - 2 / 2^6 = 0.969) */
    p->min_reps = 6;
    p->max_reps = 30;
    p->confidence = 0.95;
    p->seed = 1;
}

/* ---- statistics ---- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* P(X <= k) for X ~ Binomial(n, 1/2), in log space so large n does not
 * underflow term by term. */
static double binom_half_cdf(int k, int n)
{
    double s = 0;
    for (int i = 0; i <= k; i++)
        s += exp(lgamma(n + 1.0) - lgamma(i + 1.0) - lgamma(n - i + 1.0) - n * log(2.0));
    return s > 1 ? 1 : s;
}

void sw_tune_median_ci(const double *v, int n, double conf, double *lo, double *hi, double *achieved)
{
    if (n <= 0) {
        *lo = *hi = 0;
        *achieved = 0;
        return;
    }
    double *s = malloc((size_t)n * sizeof *s);
    if (!s) {
        *lo = *hi = v[0];
        *achieved = 0;
        return;
    }
    memcpy(s, v, (size_t)n * sizeof *s);
    qsort(s, (size_t)n, sizeof *s, cmp_double);
    /* [x_(k), x_(n+1-k)] (1-based) misses the median with probability
     * 2 P(X <= k-1); take the largest k that still covers at conf */
    int best_k = 1;
    double cov1 = n >= 2 ? 1 - 2 * binom_half_cdf(0, n) : 0;
    double cov = cov1;
    for (int k = 2; 2 * k <= n + 1; k++) {
        double c = 1 - 2 * binom_half_cdf(k - 1, n);
        if (c < conf)
            break;
        best_k = k;
        cov = c;
    }
    *lo = s[best_k - 1];
    *hi = s[n - best_k];
    *achieved = cov < 0 ? 0 : cov;
    free(s);
}

static void point_stats(sw_tune_point *pt, double conf)
{
    pt->median = sw_quantile(pt->ms, pt->n, 0.5);
    pt->p25 = sw_quantile(pt->ms, pt->n, 0.25);
    pt->p75 = sw_quantile(pt->ms, pt->n, 0.75);
    pt->min = sw_quantile(pt->ms, pt->n, 0);
    pt->max = sw_quantile(pt->ms, pt->n, 1);
    sw_tune_median_ci(pt->ms, pt->n, conf, &pt->ci_lo, &pt->ci_hi, &pt->ci_conf);
}

/* ---- the search ---- */

typedef struct tune_state {
    const sw_tune_params *p;
    sw_tune_point *pts;
    int npts, cap;
    int *cap_ms;               /* allocated samples per point */
    uint64_t rng;
    double t0, spent;          /* clock at start; seconds in cost calls */
    int samples;
    int budget_hit;
} tune_state;

static double default_clock(void *ctx)
{
    (void)ctx;
    return sw_now_ns() / 1e9;
}

static double now_s(const tune_state *st)
{
    return st->p->clock ? st->p->clock(st->p->ctx) : default_clock(NULL);
}

/* xorshift64*: the round order only needs to be unrelated to drift */
static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 0x2545F4914F6CDD1DULL;
}

static int find_point(const tune_state *st, int chunk)
{
    for (int i = 0; i < st->npts; i++)
        if (st->pts[i].chunk == chunk)
            return i;
    return -1;
}

static int add_point(tune_state *st, int chunk, int stage, sw_error *err)
{
    int i = find_point(st, chunk);
    if (i >= 0)
        return i;
    if (st->npts == st->cap) {
        int nc = st->cap ? 2 * st->cap : 16;
        sw_tune_point *np = realloc(st->pts, (size_t)nc * sizeof *np);
        if (!np)
            return sw_error_set(err, "out of memory for %d tuning candidates", nc);
        st->pts = np;
        int *ncm = realloc(st->cap_ms, (size_t)nc * sizeof *ncm);
        if (!ncm)
            return sw_error_set(err, "out of memory for %d tuning candidates", nc);
        st->cap_ms = ncm;
        st->cap = nc;
    }
    sw_tune_point *pt = &st->pts[st->npts];
    memset(pt, 0, sizeof *pt);
    pt->chunk = chunk;
    pt->stage = stage;
    st->cap_ms[st->npts] = 0;
    return st->npts++;
}

/* 1: the budget forbids another sample. The first sample is always taken
 * so a result is never empty; after that a sample is refused when the
 * mean sample time so far would overrun the budget. */
static int out_of_budget(tune_state *st)
{
    if (st->p->budget_s <= 0 || st->samples == 0)
        return 0;
    double elapsed = now_s(st) - st->t0;
    double per = st->spent / st->samples;
    if (elapsed + per > st->p->budget_s) {
        st->budget_hit = 1;
        return 1;
    }
    return 0;
}

static int sample(tune_state *st, int i, sw_error *err)
{
    sw_tune_point *pt = &st->pts[i];
    if (pt->n == st->cap_ms[i]) {
        int nc = st->cap_ms[i] ? 2 * st->cap_ms[i] : 8;
        double *nm = realloc(pt->ms, (size_t)nc * sizeof *nm);
        if (!nm)
            return sw_error_set(err, "out of memory for %d samples", nc);
        pt->ms = nm;
        st->cap_ms[i] = nc;
    }
    double ms = 0, t = now_s(st);
    if (st->p->cost(st->p->ctx, pt->chunk, &ms, err) != 0)
        return sw_error_prefix(err, "chunk %d", pt->chunk);
    if (!isfinite(ms) || ms < 0)
        return sw_error_set(err, "chunk %d: the cost callback returned %g ms", pt->chunk, ms);
    st->spent += now_s(st) - t;
    pt->ms[pt->n++] = ms;
    st->samples++;
    point_stats(pt, st->p->confidence);
    return 0;
}

static int lowest_median(const tune_state *st, const int *set, int n)
{
    int b = -1;
    for (int k = 0; k < n; k++) {
        const sw_tune_point *q = &st->pts[set[k]];
        if (q->n > 0 && (b < 0 || q->median < st->pts[b].median))
            b = set[k];
    }
    return b;
}

static int enough(const tune_state *st, const sw_tune_point *q)
{
    return q->n >= st->p->min_reps && q->ci_conf >= st->p->confidence;
}

/* One stage over the candidates in act[0..nact) (indices; reordered and
 * shrunk here). Returns 0 when it ended (decided, exhausted or budget), -1
 * on a cost failure. */
static int run_stage(tune_state *st, int *act, int nact, sw_error *err)
{
    const sw_tune_params *p = st->p;
    int *order = malloc((size_t)(nact > 0 ? nact : 1) * sizeof *order);
    if (!order)
        return sw_error_set(err, "out of memory");
    int rc = 0;
    for (;;) {
        /* one round: every active candidate short of max_reps, shuffled */
        int n = 0;
        for (int k = 0; k < nact; k++)
            if (st->pts[act[k]].n < p->max_reps)
                order[n++] = act[k];
        if (n == 0)
            break;
        for (int k = n - 1; k > 0; k--) {
            int j = (int)(rng_next(&st->rng) % (uint64_t)(k + 1));
            int t = order[k];
            order[k] = order[j];
            order[j] = t;
        }
        for (int k = 0; k < n; k++) {
            if (out_of_budget(st))
                goto done;
            if ((rc = sample(st, order[k], err)) != 0)
                goto done;
        }
        int all = 1;
        for (int k = 0; k < nact; k++)
            all &= st->pts[act[k]].n >= p->min_reps;
        if (!all)
            continue;
        /* drop the clearly worse; stop when nothing overlaps the best */
        int b = lowest_median(st, act, nact);
        int m = 0, overlap = 0;
        for (int k = 0; k < nact; k++) {
            sw_tune_point *q = &st->pts[act[k]];
            if (act[k] != b && q->ci_lo > st->pts[b].ci_hi && enough(st, q) && enough(st, &st->pts[b])) {
                q->dropped = 1;
                continue;
            }
            act[m++] = act[k];
            overlap |= act[k] != b;
        }
        nact = m;
        if (!overlap)
            break;
    }
done:
    free(order);
    return rc;
}

static int cmp_chunk(const void *a, const void *b)
{
    const sw_tune_point *x = a, *y = b;
    return (x->chunk > y->chunk) - (x->chunk < y->chunk);
}

/* The best by median over every measured point. */
static int overall_best(const tune_state *st)
{
    int b = -1;
    for (int i = 0; i < st->npts; i++)
        if (st->pts[i].n > 0 && (b < 0 || st->pts[i].median < st->pts[b].median))
            b = i;
    return b;
}

/* Active set for a fine stage: the best, the new points and every point
 * still within noise of the best. */
static int fine_active(const tune_state *st, int b, int *act)
{
    int n = 0;
    for (int i = 0; i < st->npts; i++) {
        const sw_tune_point *q = &st->pts[i];
        if (i == b || q->n == 0 || (!q->dropped && q->ci_lo <= st->pts[b].ci_hi))
            act[n++] = i;
    }
    return n;
}

int sw_tune_search(const sw_tune_params *p, sw_tune_result *res, sw_error *err)
{
    memset(res, 0, sizeof *res);
    res->best = res->chosen = res->runner_up = -1;
    if (!p->cost)
        return sw_error_set(err, "tune: no cost function");
    if (p->nsweep <= 0 && (p->lo < 1 || p->hi < p->lo))
        return sw_error_usage(err, "tune: chunk range %d..%d is empty", p->lo, p->hi);
    if (p->min_reps < 1 || p->max_reps < p->min_reps)
        return sw_error_usage(err, "tune: repetitions %d..%d: need 1 <= min <= max", p->min_reps, p->max_reps);
    if (!(p->confidence > 0 && p->confidence < 1))
        return sw_error_usage(err, "tune: confidence %g must be in (0, 1)", p->confidence);
    tune_state st = { 0 };
    st.p = p;
    st.rng = p->seed ? p->seed : 0x9E3779B97F4A7C15ULL;
    st.t0 = now_s(&st);
    int rc = -1, *act = NULL;
    if (p->nsweep > 0) {
        for (int k = 0; k < p->nsweep; k++) {
            if (p->sweep[k] < 1)
                return sw_error_usage(err, "tune: chunk %d must be at least 1", p->sweep[k]);
            if (add_point(&st, p->sweep[k], 0, err) < 0)
                goto out;
        }
    } else {
        int start = p->start < p->lo ? p->lo : p->start > p->hi ? p->hi : p->start;
        if (add_point(&st, start, 0, err) < 0)
            goto out;
        for (long c = 1; c <= p->hi; c *= 2)
            if (c >= p->lo && add_point(&st, (int)c, 0, err) < 0)
                goto out;
        if (add_point(&st, p->hi, 0, err) < 0)
            goto out;
    }
    act = malloc(sizeof *act * 4096);
    if (!act) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    /* the model default first: the one sample taken whatever the budget */
    if (sample(&st, 0, err) != 0)
        goto out;
    int nact = 0;
    for (int i = 0; i < st.npts && nact < 4096; i++)
        act[nact++] = i;
    if (run_stage(&st, act, nact, err) != 0)
        goto out;
    for (int stage = 1; p->nsweep <= 0 && !st.budget_hit && stage < 64; stage++) {
        int b = overall_best(&st);
        int below = -1, above = -1;
        for (int i = 0; i < st.npts; i++) {
            int c = st.pts[i].chunk;
            if (c < st.pts[b].chunk && (below < 0 || c > below))
                below = c;
            if (c > st.pts[b].chunk && (above < 0 || c < above))
                above = c;
        }
        int added = 0, bc = st.pts[b].chunk;
        if (below >= 0 && bc - below > 1) {
            if (add_point(&st, (below + bc) / 2, stage, err) < 0)
                goto out;
            added++;
        }
        if (above >= 0 && above - bc > 1) {
            if (add_point(&st, (bc + above + 1) / 2, stage, err) < 0)
                goto out;
            added++;
        }
        if (!added || st.npts > 4096)
            break;
        nact = fine_active(&st, b, act);
        if (run_stage(&st, act, nact, err) != 0)
            goto out;
    }
    rc = 0;
out:
    free(act);
    free(st.cap_ms);
    if (rc != 0) {
        for (int i = 0; i < st.npts; i++)
            free(st.pts[i].ms);
        free(st.pts);
        return -1;
    }
    qsort(st.pts, (size_t)st.npts, sizeof *st.pts, cmp_chunk);
    res->pts = st.pts;
    res->npts = st.npts;
    res->samples = st.samples;
    res->budget_hit = st.budget_hit;
    res->elapsed_s = now_s(&st) - st.t0;
    res->confidence = p->confidence;
    res->best = res->chosen = overall_best(&st);
    const sw_tune_point *bp = &res->pts[res->best];
    res->close = malloc((size_t)st.npts * sizeof *res->close);
    if (!res->close) {
        sw_tune_result_free(res);
        return sw_error_set(err, "out of memory");
    }
    res->separated = enough(&st, bp);
    for (int i = 0; i < st.npts; i++) {
        const sw_tune_point *q = &res->pts[i];
        if (i == res->best || q->n == 0)
            continue;
        if (res->runner_up < 0 || q->median < res->pts[res->runner_up].median)
            res->runner_up = i;
        if (q->ci_lo <= bp->ci_hi || !enough(&st, q)) {
            res->separated = 0;
            if (q->ci_lo <= bp->ci_hi)
                res->close[res->nclose++] = i;
        }
    }
    if (!res->separated && p->nsweep <= 0)
        for (int k = 0; k < res->nclose; k++)
            if (res->pts[res->close[k]].chunk == p->start)
                res->chosen = res->close[k];
    /* by median, nearest first */
    for (int a = 1; a < res->nclose; a++)
        for (int c = a; c > 0 && res->pts[res->close[c]].median < res->pts[res->close[c - 1]].median; c--) {
            int t = res->close[c];
            res->close[c] = res->close[c - 1];
            res->close[c - 1] = t;
        }
    return 0;
}

void sw_tune_result_free(sw_tune_result *res)
{
    for (int i = 0; i < res->npts; i++)
        free(res->pts[i].ms);
    free(res->pts);
    free(res->close);
    memset(res, 0, sizeof *res);
    res->best = res->chosen = res->runner_up = -1;
}

void sw_tune_decision_text(const sw_tune_result *res, char *out, size_t n)
{
    int pc = (int)lround(res->confidence * 100);
    size_t len = 0;
    out[0] = '\0';
#define APPEND(...) do { if (len < n) len += (size_t)snprintf(out + len, n - len, __VA_ARGS__); } while (0)
    if (res->best < 0) {
        APPEND("nothing measured");
        return;
    }
    if (res->separated) {
        const sw_tune_point *r = &res->pts[res->runner_up];
        APPEND("separated from the runner-up %d (%.3f ms) at %d%%", r->chunk, r->median, pc);
    } else if (res->nclose > 0) {
        if (res->chosen != res->best)
            APPEND("the fastest, %d (%.3f ms), is ", res->pts[res->best].chunk, res->pts[res->best].median);
        APPEND("within noise of ");
        for (int k = 0; k < res->nclose; k++)
            APPEND("%s%d", k ? ", " : "", res->pts[res->close[k]].chunk);
        APPEND(" (%d%% intervals of the median overlap)", pc);
    } else if (res->runner_up < 0) {
        APPEND("only one candidate measured");
    } else {
        APPEND("not separated: too few samples for %d%% intervals", pc);
    }
    if (res->chosen != res->best)
        APPEND(": kept the model default %d", res->pts[res->chosen].chunk);
    if (res->budget_hit)
        APPEND("; the budget ended the search");
#undef APPEND
}

/* ---- the store ---- */

int sw_tune_size_class(const int dims[3])
{
    double v = (double)dims[0] * dims[1] * dims[2];
    if (!(v >= 1))
        return 1;
    int k = (int)lround(log2(cbrt(v)));
    return 1 << (k < 0 ? 0 : k > 30 ? 30 : k);
}

const char *sw_tune_chunk_key(sw_variant_kind kind)
{
    switch (kind) {
    case SW_VAR_OLD:
    case SW_VAR_OLD_NOSTEAL: return "chunk";
    case SW_VAR_NEW:
    case SW_VAR_NEW_NOPROFILE:
    case SW_VAR_NEW_SERIALPART: return "steal_chunk";
    default: return NULL;
    }
}

int sw_tune_store_path(char *out, size_t n, sw_error *err)
{
    char dir[2048], host[256];
    if (sw_config_dir(dir, sizeof dir, err) != 0)
        return -1;
    if (gethostname(host, sizeof host) != 0)
        snprintf(host, sizeof host, "unknown");
    host[sizeof host - 1] = '\0';
    /* a host name is not a file name: keep it to a safe alphabet */
    for (char *c = host; *c; c++)
        if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') || *c == '-' ||
              *c == '.' || *c == '_'))
            *c = '_';
    if (!host[0] || host[0] == '.')
        snprintf(host, sizeof host, "unknown");
    if (snprintf(out, n, "%s/tuned-%s.ini", dir, host) >= (int)n)
        return sw_error_set(err, "tuned store path too long under '%s'", dir);
    return 0;
}

typedef struct store {
    sw_tune_entry *e;
    int n, cap;
    char bad[256];             /* why the handler refused a line */
} store;

static sw_tune_entry *store_section(store *s, const char *section)
{
    sw_tune_entry key;
    memset(&key, 0, sizeof key);
    char var[32], tail;
    if (sscanf(section, "%31s threads=%d size=%d%c", var, &key.threads, &key.size_class, &tail) != 3 ||
        key.threads < 1 || key.size_class < 1) {
        snprintf(s->bad, sizeof s->bad, "section [%.100s]: expected [VARIANT threads=P size=N]", section);
        return NULL;
    }
    snprintf(key.variant, sizeof key.variant, "%s", var);
    for (int i = 0; i < s->n; i++)
        if (!strcmp(s->e[i].variant, key.variant) && s->e[i].threads == key.threads &&
            s->e[i].size_class == key.size_class)
            return &s->e[i];
    if (s->n == s->cap) {
        int nc = s->cap ? 2 * s->cap : 8;
        sw_tune_entry *ne = realloc(s->e, (size_t)nc * sizeof *ne);
        if (!ne) {
            snprintf(s->bad, sizeof s->bad, "out of memory");
            return NULL;
        }
        s->e = ne;
        s->cap = nc;
    }
    key.chunk = -1;
    s->e[s->n] = key;
    return &s->e[s->n++];
}

static int tune_ini_line(void *user, const char *section, const char *name, const char *value)
{
    store *s = user;
    sw_tune_entry *e = store_section(s, section);
    if (!e)
        return 0;
    char *end;
    if (!strcmp(name, "chunk") || !strcmp(name, "model_chunk")) {
        errno = 0;
        long v = strtol(value, &end, 10);
        if (end == value || *end || errno || v < 1 || v > (1 << 20)) {
            snprintf(s->bad, sizeof s->bad, "%s '%.60s': expected an integer in 1..%d", name, value, 1 << 20);
            return 0;
        }
        *(!strcmp(name, "chunk") ? &e->chunk : &e->model_chunk) = (int)v;
    } else if (!strcmp(name, "median_ms")) {
        e->median_ms = strtod(value, &end);
        if (end == value || *end) {
            snprintf(s->bad, sizeof s->bad, "median_ms '%.60s': not a number", value);
            return 0;
        }
    } else if (!strcmp(name, "dims")) {
        char tail;
        if (sscanf(value, "%dx%dx%d%c", &e->dims[0], &e->dims[1], &e->dims[2], &tail) != 3) {
            snprintf(s->bad, sizeof s->bad, "dims '%.60s': expected XxYxZ", value);
            return 0;
        }
    } else if (!strcmp(name, "dataset")) {
        snprintf(e->dataset, sizeof e->dataset, "%s", value);
    } else if (!strcmp(name, "decision")) {
        snprintf(e->decision, sizeof e->decision, "%s", value);
    } else if (!strcmp(name, "when")) {
        snprintf(e->when, sizeof e->when, "%s", value);
    }
    /* other keys: written by a newer version, ignored */
    return 1;
}

/* Reads the store into s; a missing file is an empty store. */
static int store_read(const char *path, store *s, sw_error *err)
{
    memset(s, 0, sizeof *s);
    FILE *f = fopen(path, "r");
    if (!f) {
        if (errno == ENOENT)
            return 0;
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    }
    int line = ini_parse_file(f, tune_ini_line, s);
    fclose(f);
    if (line != 0) {
        sw_error_set(err, "'%s' line %d: %s", path, line, s->bad[0] ? s->bad : "not INI (key = value or [section])");
        free(s->e);
        memset(s, 0, sizeof *s);
        return -1;
    }
    for (int i = 0; i < s->n; i++)
        if (s->e[i].chunk < 1) {
            sw_error_set(err, "'%s': section [%s threads=%d size=%d] has no chunk", path, s->e[i].variant,
                         s->e[i].threads, s->e[i].size_class);
            free(s->e);
            memset(s, 0, sizeof *s);
            return -1;
        }
    return 0;
}

int sw_tune_store(const sw_tune_entry *e, char *path_out, size_t n, sw_error *err)
{
    char path[4096];
    if (sw_tune_store_path(path, sizeof path, err) != 0)
        return -1;
    if (path_out)
        snprintf(path_out, n, "%s", path);
    if (strchr(e->variant, ' ') || strchr(e->variant, ']') || !e->variant[0])
        return sw_error_set(err, "tuned store: variant '%s' cannot be a section name", e->variant);
    store s;
    if (store_read(path, &s, err) != 0)
        return -1;
    char section[96];
    snprintf(section, sizeof section, "%s threads=%d size=%d", e->variant, e->threads, e->size_class);
    sw_tune_entry *slot = store_section(&s, section);
    if (!slot) {
        free(s.e);
        return sw_error_set(err, "tuned store: %s", s.bad);
    }
    *slot = *e;
    char host[256];
    if (gethostname(host, sizeof host) != 0)
        snprintf(host, sizeof host, "unknown");
    host[sizeof host - 1] = '\0';
    size_t cap = 1024 + (size_t)s.n * 1024, len = 0;
    char *buf = malloc(cap);
    if (!buf) {
        free(s.e);
        return sw_error_set(err, "out of memory");
    }
#define OUT(...) len += (size_t)snprintf(buf + len, cap - len, __VA_ARGS__)
    OUT("# shearbench: tuned chunk sizes for host '%s'.\n"
        "# Written by `shearbench tune`; read by --chunk auto, --steal-chunk auto and\n"
        "# matrices with chunk = auto. One section per variant, thread count P and\n"
        "# dataset size class (geometric-mean side of the volume rounded to a power\n"
        "# of two). chunk is the old variant's task chunk or the new variant's steal\n"
        "# chunk, in scanlines. Delete a section to go back to the model default.\n",
        host);
    for (int i = 0; i < s.n; i++) {
        const sw_tune_entry *x = &s.e[i];
        /* values are single lines: a newline would break the INI */
        char dec[sizeof x->decision], ds[sizeof x->dataset];
        snprintf(dec, sizeof dec, "%s", x->decision);
        snprintf(ds, sizeof ds, "%s", x->dataset);
        for (char *c = dec; *c; c++)
            if (*c == '\n' || *c == '\r')
                *c = ' ';
        for (char *c = ds; *c; c++)
            if (*c == '\n' || *c == '\r')
                *c = ' ';
        OUT("\n[%s threads=%d size=%d]\nchunk = %d\n", x->variant, x->threads, x->size_class, x->chunk);
        if (ds[0])
            OUT("dataset = %s\n", ds);
        if (x->dims[0] > 0)
            OUT("dims = %dx%dx%d\n", x->dims[0], x->dims[1], x->dims[2]);
        if (x->model_chunk > 0)
            OUT("model_chunk = %d\n", x->model_chunk);
        if (x->median_ms > 0)
            OUT("median_ms = %.4f\n", x->median_ms);
        /* libinih reads lines of at most 200 bytes (INI_MAX_LINE): cut the text */
        if (dec[0])
            OUT("decision = %.*s%s\n", 160, dec, strlen(dec) > 160 ? "..." : "");
        if (x->when[0])
            OUT("when = %s\n", x->when);
    }
#undef OUT
    free(s.e);
    int rc = len < cap ? sw_write_file_atomic(path, buf, len, err) : sw_error_set(err, "tuned store too large");
    free(buf);
    return rc;
}

int sw_tune_lookup(const char *variant, const char *dataset, const int dims[3], int threads,
                   int *chunk, sw_chunk_source *src, sw_error *err)
{
    (void)dataset;             /* the key is the size class: a tuned value carries over to similar volumes */
    *chunk = 0;
    *src = SW_CHUNK_MODEL;
    char path[4096];
    if (sw_tune_store_path(path, sizeof path, err) != 0)
        return -1;
    store s;
    if (store_read(path, &s, err) != 0)
        return -1;
    int cls = sw_tune_size_class(dims);
    for (int i = 0; i < s.n; i++)
        if (!strcmp(s.e[i].variant, variant) && s.e[i].threads == threads && s.e[i].size_class == cls) {
            *chunk = s.e[i].chunk;
            *src = SW_CHUNK_TUNED;
            break;
        }
    free(s.e);
    return 0;
}

sw_chunk_source sw_tune_config_source(const sw_variant_config *vc)
{
    const char *key = sw_tune_chunk_key(vc->kind);
    int v = !key ? 0 : !strcmp(key, "chunk") ? vc->chunk : vc->steal_chunk;
    return v > 0 ? SW_CHUNK_GIVEN : SW_CHUNK_MODEL;
}

int sw_tune_resolve(sw_variant_config *vc, const int dims[3], sw_error *err)
{
    const char *key = sw_tune_chunk_key(vc->kind);
    int *own = !key ? NULL : !strcmp(key, "chunk") ? &vc->chunk : &vc->steal_chunk;
    if (vc->chunk < 0 && own != &vc->chunk)
        vc->chunk = 0;
    if (vc->steal_chunk < 0 && own != &vc->steal_chunk)
        vc->steal_chunk = 0;
    if (own && *own < 0) {
        sw_chunk_source src;
        if (sw_tune_lookup(sw_variant_names[vc->kind], NULL, dims, vc->threads, own, &src, err) != 0)
            return sw_error_prefix(err, "--%s auto", !strcmp(key, "chunk") ? "chunk" : "steal-chunk");
        vc->chunk_source = src;
        return 0;
    }
    vc->chunk_source = sw_tune_config_source(vc);
    return 0;
}
