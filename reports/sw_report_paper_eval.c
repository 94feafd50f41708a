/* The paper's findings' evaluators: the numbers and the tests of each
 * (sw_report_paper_int.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "sw_report_paper_int.h"

/* ---- evaluation context ---------------------------------------------------------------- */


static void numf(sw_paper_ctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void numf(sw_paper_ctx *c, const char *fmt, ...)
{
    size_t l = strlen(c->o->number);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->o->number + l, sizeof c->o->number - l, fmt, ap);
    va_end(ap);
}

static void whyf(sw_paper_ctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void whyf(sw_paper_ctx *c, const char *fmt, ...)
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
static void check(sw_paper_ctx *c, int ok, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void check(sw_paper_ctx *c, int ok, const char *fmt, ...)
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

static const sw_paper_rec *getq(sw_paper_ctx *c, const sw_paper_query *q)
{
    const sw_paper_rec *r = sw_paper_pick(c->s, q);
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

static const sw_paper_rec *get(sw_paper_ctx *c, const char *m, const char *d, const char *v, int P)
{
    sw_paper_query q = { m, d, v, P, 3.0, 0, 0, 0 };
    return getq(c, &q);
}

static double tot(const sw_paper_rec *r)
{
    double s = 0;
    for (int k = T_BUSY; k <= T_IDLE; k++)
        s += r->t[k];
    return s;
}

static double share(const sw_paper_rec *r, int k)
{
    double t = tot(r);
    return t > 0 ? r->t[k] / t : NAN;
}

static double sync_share(const sw_paper_rec *r)
{
    return share(r, T_BARRIER) + share(r, T_LOCK) + share(r, T_FLAG);
}

/* per steady frame */
static double per_frame(const sw_paper_rec *r, double v)
{
    return r->steady_frames > 0 ? v / r->steady_frames : NAN;
}

static double speedup(sw_paper_ctx *c, const char *m, const char *d, const char *v, int P)
{
    const sw_paper_rec *a = get(c, m, d, v, 1), *b = get(c, m, d, v, P);
    return a && b ? a->steady_ms / b->steady_ms : NAN;
}

static double ratio(sw_paper_ctx *c, const char *m, const char *d, int P)
{
    const sw_paper_rec *o = get(c, m, d, "old", P), *n = get(c, m, d, "new", P);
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
static double knee_from(const sw_paper_rec *r, int a)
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

static double ws1(const sw_paper_rec *r)
{
    return isfinite(r->knee) && r->knee > 0 ? r->knee : knee_from(r, 0);
}

/* the second knee: the same rule from twice the first */
static double ws2(const sw_paper_rec *r)
{
    double k = ws1(r);
    int a = 0;
    while (a < r->nsweep && r->sw_size[a] < 2 * k)
        a++;
    return k > 0 ? knee_from(r, a) : 0;
}

static const sw_paper_rec *sweep_rec(sw_paper_ctx *c, const char *d, const char *v, int P)
{
    sw_paper_query q = { "sim-dsm", d, v, P, 3.0, 0, 1, 0 };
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

static double nc_misses(const sw_paper_cnt *c)
{
    return c->k[K_CAP] + c->k[K_CONF] + c->k[K_TRUE] + c->k[K_FALSE];
}

/* ---- the findings ---------------------------------------------------------------------- */

/* Fig 4: old's speedups fall off */
void sw_paper_ev_fig4(sw_paper_ctx *c)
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
void sw_paper_ev_fig5a(sw_paper_ctx *c)
{
    const sw_paper_rec *a = get(c, "dash", mri[2], "old", 1), *b = get(c, "dash", mri[2], "old", 32);
    if (!a || !b)
        return;
    double s1 = share(a, T_STALL), s32 = share(b, T_STALL);
    numf(c, "DASH memory stall %.0f%% at P=1, %.0f%% at P=32", 100 * s1, 100 * s32);
    check(c, s32 >= 0.35 && s32 <= 0.65, "%.0f%% at P=32 is not 35-65%%", 100 * s32);
    check(c, s1 >= 0.09 && s1 <= 0.27, "%.0f%% at P=1 is not 9-27%%", 100 * s1);
}

/* Fig 5: memory stall is the major overhead on every platform, most on DASH */
void sw_paper_ev_fig5b(sw_paper_ctx *c)
{
    const char *ms[3] = { "dash", "challenge", "sim-dsm" };
    double sh[3] = { NAN, NAN, NAN };
    for (int i = 0; i < 3; i++) {
        const sw_paper_rec *r = get(c, ms[i], mri[2], "old", pmax(ms[i]));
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
void sw_paper_ev_fig6a(sw_paper_ctx *c)
{
    for (int d = 0; d < 3; d++) {
        double sd = speedup(c, "dash", mri[d], "old", 16), sc = speedup(c, "challenge", mri[d], "old", 16);
        numf(c, "%s%s: DASH %.1f, Challenge %.1f", d ? "; " : "", dshort(mri[d]), sd, sc);
        check(c, sd <= 0.9 * sc, "%s: DASH %.1f not below 0.9 x Challenge %.1f", dshort(mri[d]), sd, sc);
    }
}

/* Fig 6: DASH best at 256 */
void sw_paper_ev_fig6b(sw_paper_ctx *c)
{
    double s[3];
    for (int d = 0; d < 3; d++)
        s[d] = speedup(c, "dash", mri[d], "old", 32);
    numf(c, "DASH speedup at P=32: 128 %.1f, 256 %.1f, 512 %.1f", s[0], s[1], s[2]);
    check(c, s[1] > s[0] && s[1] > s[2], "256 is not the best");
}

/* §3.4.4: across data sets the Challenge differs less than DASH */
void sw_paper_ev_chal_sizes(sw_paper_ctx *c)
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

static const sw_paper_rec *old_sim(sw_paper_ctx *c, int P)
{
    return get(c, "sim-dsm", mri[2], "old", P);
}

/* Fig 7: replacements and true sharing make most misses */
void sw_paper_ev_fig7a(sw_paper_ctx *c)
{
    for (int i = 1; i < NP; i++) {
        const sw_paper_rec *r = old_sim(c, all_p[i]);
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
void sw_paper_ev_fig7b(sw_paper_ctx *c)
{
    double prev = -1;
    int rising = 1;
    const sw_paper_rec *last = NULL;
    for (int i = 1; i < NP; i++) {
        const sw_paper_rec *r = old_sim(c, all_p[i]);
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
void sw_paper_ev_fig7c(sw_paper_ctx *c)
{
    const sw_paper_rec *a = old_sim(c, 1), *b = old_sim(c, 32);
    if (!a || !b)
        return;
    double r1 = a->steady.k[K_CAP] / a->steady.refs, r32 = b->steady.k[K_CAP] / b->steady.refs;
    numf(c, "capacity misses per 1000 references: P=1 %.3f, P=32 %.3f", 1e3 * r1, 1e3 * r32);
    check(c, r32 < r1, "they do not fall");
}

/* Fig 7: the miss rate rises slowly */
void sw_paper_ev_fig7d(sw_paper_ctx *c)
{
    const sw_paper_rec *a = old_sim(c, 1), *b = old_sim(c, 32);
    if (!a || !b)
        return;
    double r1 = a->steady.misses / a->steady.refs, r32 = b->steady.misses / b->steady.refs;
    numf(c, "steady miss rate P=1 %.2f%%, P=32 %.2f%% (x%.2f)", 100 * r1, 100 * r32, r32 / r1);
    check(c, r32 / r1 <= 2, "x%.2f", r32 / r1);
}

/* Fig 7: more remote, more contended */
void sw_paper_ev_fig7e(sw_paper_ctx *c)
{
    const sw_paper_rec *a = old_sim(c, 2), *b = old_sim(c, 32);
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
void sw_paper_ev_interface(sw_paper_ctx *c)
{
    const sw_paper_rec *r = old_sim(c, 32);
    if (!r)
        return;
    double w = r->ph_true[PH_WARP], k = r->ph_true[PH_COMP];
    numf(c, "old P=32 true-sharing misses: warp %.0f, compositing %.0f (all frames)", w, k);
    check(c, w > k, "the compositing has more");
}

static const sw_paper_rec *line_rec(sw_paper_ctx *c, const char *v, unsigned line)
{
    sw_paper_query q = { "sim-dsm", mri[2], v, 32, 3.0, line, 0, 0 };
    return getq(c, &q);
}

static const unsigned lines[5] = { 16, 32, 64, 128, 256 };

/* Fig 8: true sharing, cold and capacity fall fast with the line */
void sw_paper_ev_fig8a(sw_paper_ctx *c)
{
    const sw_paper_rec *r[5];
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
        numf(c, "%s%s per 1000 refs 16 B %.3f, 256 B %.3f", a ? "; " : "", sw_paper_kind_names[k], 1e3 * first, 1e3 * last);
        check(c, falls && last <= first / 4, "%s does not fall at every doubling to a quarter", sw_paper_kind_names[k]);
    }
}

/* Fig 8: false sharing stays minor */
void sw_paper_ev_fig8b(sw_paper_ctx *c)
{
    double worst = 0;
    unsigned at = 0;
    for (int i = 0; i < 5; i++) {
        const sw_paper_rec *r = line_rec(c, "old", lines[i]);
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
void sw_paper_ev_dash_rate(sw_paper_ctx *c)
{
    const int ps[2] = { 1, 16 };
    for (int i = 0; i < 2; i++) {
        const sw_paper_rec *d = get(c, "dash", mri[2], "old", ps[i]), *ch = get(c, "challenge", mri[2], "old", ps[i]),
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
void sw_paper_ev_sim_vs_dash(sw_paper_ctx *c)
{
    double s = speedup(c, "sim-dsm", mri[2], "old", 32), d = speedup(c, "dash", mri[2], "old", 32);
    numf(c, "old speedup at P=32: simulator %.1f, DASH %.1f", s, d);
    check(c, s > d, "not better");
}

/* Fig 9: old's working set independent of P */
void sw_paper_ev_fig9a(sw_paper_ctx *c)
{
    double lo = INFINITY, hi = 0, lo2 = INFINITY, hi2 = 0;
    char sz[32];
    for (int i = 0; i < NP; i++) {
        const sw_paper_rec *r = sweep_rec(c, mri[2], "old", all_p[i]);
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
void sw_paper_ev_fig9b(sw_paper_ctx *c)
{
    const char *ds[4] = { mri[0], mri[1], mri[2], "mri-brain-640" };
    double n[4], k1[4], k2[4];
    char sz[32], sz2[32];
    for (int i = 0; i < 4; i++) {
        const sw_paper_rec *r = sweep_rec(c, ds[i], "old", 32);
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
void sw_paper_ev_fig12a(sw_paper_ctx *c)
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
void sw_paper_ev_fig12b(sw_paper_ctx *c)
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
void sw_paper_ev_fig14a(sw_paper_ctx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        const sw_paper_rec *o = get(c, ms[i], mri[2], "old", 32), *n = get(c, ms[i], mri[2], "new", 32);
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
void sw_paper_ev_fig14b(sw_paper_ctx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        const sw_paper_rec *n = get(c, ms[i], mri[2], "new", 32);
        if (!n)
            continue;
        double over = tot(n) - n->t[T_BUSY], s = over > 0 ? n->t[T_STALL] / over : NAN;
        numf(c, "%s%s: memory stall %.0f%% of new's overhead", i ? "; " : "", mname(ms[i]), 100 * s);
        check(c, s <= 0.5, "%s: %.0f%%", mname(ms[i]), 100 * s);
    }
}

/* Fig 14: load balance kept */
void sw_paper_ev_fig14c(sw_paper_ctx *c)
{
    const char *ms[2] = { "dash", "sim-dsm" };
    for (int i = 0; i < 2; i++) {
        const sw_paper_rec *o = get(c, ms[i], mri[2], "old", 32), *n = get(c, ms[i], mri[2], "new", 32);
        if (!o || !n)
            continue;
        double so = sync_share(o) + share(o, T_IDLE), sn = sync_share(n) + share(n, T_IDLE);
        numf(c, "%s%s: sync + idle old %.1f%%, new %.1f%%", i ? "; " : "", mname(ms[i]), 100 * so, 100 * sn);
        check(c, sn <= so + 0.05, "%s: new's %.1f%% above old's + 5 points", mname(ms[i]), 100 * sn);
    }
}

/* Fig 15: the CT head alike */
void sw_paper_ev_fig15(sw_paper_ctx *c)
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
void sw_paper_ev_fig16a(sw_paper_ctx *c)
{
    for (int p = 16; p <= 32; p *= 2) {
        const sw_paper_rec *o = old_sim(c, p), *n = get(c, "sim-dsm", mri[2], "new", p);
        if (!o || !n)
            continue;
        double r = per_frame(n, n->steady.k[K_TRUE]) / per_frame(o, o->steady.k[K_TRUE]);
        numf(c, "%sP=%d true sharing new/old %.3f", p > 16 ? ", " : "", p, r);
        check(c, r <= 0.5, "P=%d: %.3f", p, r);
    }
}

/* Fig 16: false sharing down too */
void sw_paper_ev_fig16b(sw_paper_ctx *c)
{
    for (int p = 16; p <= 32; p *= 2) {
        const sw_paper_rec *o = old_sim(c, p), *n = get(c, "sim-dsm", mri[2], "new", p);
        if (!o || !n)
            continue;
        double r = per_frame(n, n->steady.k[K_FALSE]) / per_frame(o, o->steady.k[K_FALSE]);
        numf(c, "%sP=%d false sharing new/old %.3f", p > 16 ? ", " : "", p, r);
        check(c, r < 1, "P=%d: %.3f", p, r);
    }
}

/* Fig 17: new gains more from long lines */
void sw_paper_ev_fig17(sw_paper_ctx *c)
{
    double g[2];
    const char *vs[2] = { "old", "new" };
    for (int v = 0; v < 2; v++) {
        const sw_paper_rec *a = line_rec(c, vs[v], 16), *b = line_rec(c, vs[v], 256);
        g[v] = a && b ? (b->steady.misses / b->steady.refs) / (a->steady.misses / a->steady.refs) : NAN;
    }
    if (c->nmiss)
        return;
    numf(c, "miss rate at 256 B over 16 B lines: old %.3f, new %.3f", g[0], g[1]);
    check(c, g[1] < g[0], "new's falls less");
}

/* §5.4: new has fewer capacity misses */
void sw_paper_ev_capacity(sw_paper_ctx *c)
{
    const sw_paper_rec *o = old_sim(c, 32), *n = get(c, "sim-dsm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double r = per_frame(n, n->steady.k[K_CAP]) / per_frame(o, o->steady.k[K_CAP]);
    numf(c, "capacity misses a frame at P=32 new/old %.3f", r);
    check(c, r < 1, "%.3f", r);
}

/* Fig 18a: new's working set shrinks with P */
void sw_paper_ev_fig18a(sw_paper_ctx *c)
{
    double prev = INFINITY, first = 0, last = 0;
    int mono = 1;
    char sz[32];
    for (int i = 0; i < NP; i++) {
        const sw_paper_rec *r = sweep_rec(c, mri[2], "new", all_p[i]);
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
void sw_paper_ev_fig18b(sw_paper_ctx *c)
{
    const sw_paper_rec *r = sweep_rec(c, mri[2], "new", 32);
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
void sw_paper_ev_tighter(sw_paper_ctx *c)
{
    const char *ds[4] = { mri[0], mri[1], mri[2], "mri-brain-640" };
    char a[32], b[32];
    for (int i = 0; i < 4; i++) {
        const sw_paper_rec *o = sweep_rec(c, ds[i], "old", 32), *n = sweep_rec(c, ds[i], "new", 32);
        if (!o || !n)
            continue;
        fmt_bytes(a, sizeof a, ws1(o));
        fmt_bytes(b, sizeof b, ws1(n));
        numf(c, "%s%s old %s, new %s", i ? "; " : "P=32: ", dshort(ds[i]), a, b);
        check(c, ws1(n) <= ws1(o), "%s: new's is larger", dshort(ds[i]));
    }
}

/* §5.4: new speeds up better on DASH for bigger heads */
void sw_paper_ev_new_dash_sizes(sw_paper_ctx *c)
{
    double s[3];
    for (int d = 0; d < 3; d++)
        s[d] = speedup(c, "dash", mri[d], "new", 32);
    numf(c, "new's DASH speedup at P=32: 128 %.1f, 256 %.1f, 512 %.1f", s[0], s[1], s[2]);
    check(c, s[1] > s[0] && s[2] > s[1], "not growing with the head");
}

/* Fig 19: Origin2000 */
void sw_paper_ev_fig19(sw_paper_ctx *c)
{
    double r = ratio(c, "origin2000", mri[2], 16);
    numf(c, "new/old at P=16: %.3f", r);
    check(c, r <= 0.9, "%.3f", r);
}

/* Fig 20: SVM */
void sw_paper_ev_fig20(sw_paper_ctx *c)
{
    for (int d = 1; d < 3; d++) {
        double r = ratio(c, "svm", mri[d], 32);
        numf(c, "%s%s new/old at P=32 %.3f", d > 1 ? "; " : "", dshort(mri[d]), r);
        check(c, r <= 0.8, "%s: %.3f", dshort(mri[d]), r);
    }
}

/* §6: vastly improved speedups on SVM */
void sw_paper_ev_svm_vastly(sw_paper_ctx *c)
{
    double so = speedup(c, "svm", mri[2], "old", 32), sn = speedup(c, "svm", mri[2], "new", 32);
    numf(c, "SVM speedup at P=32: old %.1f, new %.1f (x%.2f)", so, sn, sn / so);
    check(c, sn >= 1.5 * so, "x%.2f", sn / so);
}

/* Fig 21: old's data and barrier wait */
void sw_paper_ev_fig21a(sw_paper_ctx *c)
{
    const sw_paper_rec *o = get(c, "svm", mri[2], "old", 32);
    if (!o)
        return;
    double d = share(o, T_DATA), b = share(o, T_BARRIER);
    numf(c, "old on SVM P=32: data wait %.0f%%, barrier %.0f%%, busy %.0f%%", 100 * d, 100 * b, 100 * share(o, T_BUSY));
    check(c, d + b >= 0.5, "data + barrier %.0f%% below half", 100 * (d + b));
}

/* Fig 21: the barrier's cost comes from communication */
void sw_paper_ev_fig21b(sw_paper_ctx *c)
{
    const sw_paper_rec *s = get(c, "svm", mri[2], "old", 32), *d = old_sim(c, 32);
    if (!s || !d)
        return;
    double bs = share(s, T_BARRIER), bd = share(d, T_BARRIER);
    numf(c, "old's barrier share at P=32: SVM %.1f%%, simulator %.1f%%", 100 * bs, 100 * bd);
    check(c, bs >= 2 * bd, "SVM's is not twice the simulator's");
}

/* Fig 22: new cuts data and barrier wait */
void sw_paper_ev_fig22a(sw_paper_ctx *c)
{
    const sw_paper_rec *o = get(c, "svm", mri[2], "old", 32), *n = get(c, "svm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double dr = per_frame(n, n->t[T_DATA]) / per_frame(o, o->t[T_DATA]);
    double bo = per_frame(o, o->t[T_BARRIER]), bn = per_frame(n, n->t[T_BARRIER]);
    numf(c, "SVM P=32 new/old: data wait %.3f; barrier %.1f vs %.1f ms a frame", dr, 1e3 * bn, 1e3 * bo);
    check(c, dr <= 0.5, "data wait new/old %.3f", dr);
    check(c, bn < bo, "barrier not lower");
}

/* Fig 22: new's lock time a bit higher */
void sw_paper_ev_fig22b(sw_paper_ctx *c)
{
    const sw_paper_rec *o = get(c, "svm", mri[2], "old", 32), *n = get(c, "svm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double lo = per_frame(o, o->t[T_LOCK]), ln = per_frame(n, n->t[T_LOCK]);
    numf(c, "SVM P=32 lock time a frame: old %.2f ms, new %.2f ms", 1e3 * lo, 1e3 * ln);
    check(c, ln > lo, "new's is not higher");
}

/* §1, §6: the gain grows along the machines */
void sw_paper_ev_order(sw_paper_ctx *c)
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
void sw_paper_ev_five(sw_paper_ctx *c)
{
    for (int i = 0; i < 5; i++) {
        double r = ratio(c, five[i], mri[2], pmax(five[i]));
        numf(c, "%s%s %.3f", i ? ", " : "new/old: ", mname(five[i]), r);
        if (isfinite(r))
            check(c, r < 1, "%s %.3f", mname(five[i]), r);
    }
}

/* §4.1: the warp's imbalance */
void sw_paper_ev_warp_balance(sw_paper_ctx *c)
{
    const sw_paper_rec *n = get(c, "sim-dsm", mri[2], "new", 32);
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

static const sw_paper_rec *step15(sw_paper_ctx *c, const char *v, int P)
{
    sw_paper_query q = { "sim-dsm", mri[2], v, P, 15.0, 0, 0, 0 };
    return getq(c, &q);
}

static double phase_s(const sw_paper_rec *r, int p)
{
    return r->ph_busy[p] + r->ph_stall[p] + r->ph_sync[p];
}

/* §4.2: profiling costs 10-15% */
void sw_paper_ev_s42(sw_paper_ctx *c)
{
    const int ps[2] = { 16, 32 };
    for (int i = 0; i < 2; i++) {
        const sw_paper_rec *n = step15(c, "new", ps[i]);
        if (!n)
            continue;
        double s = (phase_s(n, PH_PROF) + phase_s(n, PH_PART)) / phase_s(n, PH_COMP);
        numf(c, "%sP=%d (profile + partition) / compositing %.1f%%", i ? "; " : "", ps[i], 100 * s);
        check(c, s >= 0.05 && s <= 0.2, "P=%d: %.1f%%", ps[i], 100 * s);
    }
}

/* §4.3: a serial partition adds 50% */
void sw_paper_ev_s43(sw_paper_ctx *c)
{
    const sw_paper_rec *s = step15(c, "new-serialpart", 32), *o = step15(c, "old", 32), *n = step15(c, "new", 32);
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
static double steal_sync(const sw_paper_rec *r)
{
    double l = 0;
    for (int p = 0; p < PH_N; p++)
        l += r->ph_lock[p];
    return l + r->ph_stall_cyc_s[PH_SYNC];
}

/* §4.4: single-scanline stealing costs 10x */
void sw_paper_ev_s44(sw_paper_ctx *c)
{
    sw_paper_query q = { "sim-dsm", mri[2], "new", 32, 3.0, 0, 0, 1 };
    const sw_paper_rec *n1 = getq(c, &q), *o = old_sim(c, 32);
    if (!n1 || !o)
        return;
    double a = per_frame(n1, steal_sync(n1)), b = per_frame(o, steal_sync(o));
    numf(c, "P=32 steal synchronization a frame: new at 1 row %.2f ms, old %.2f ms (x%.1f)", 1e3 * a, 1e3 * b, a / b);
    check(c, a >= 5 * b, "x%.1f", a / b);
}

/* goals */
void sw_paper_ev_goal_ratio(sw_paper_ctx *c)
{
    double r = ratio(c, "sim-dsm", mri[2], 32);
    numf(c, "new/old %.3f", r);
    check(c, r <= 0.8, "%.3f", r);
}

void sw_paper_ev_goal_idle(sw_paper_ctx *c)
{
    const sw_paper_rec *o = old_sim(c, 32), *n = get(c, "sim-dsm", mri[2], "new", 32);
    if (!o || !n)
        return;
    double io = share(o, T_IDLE), in = share(n, T_IDLE);
    numf(c, "idle old %.1f%% (barrier %.1f%%), new %.1f%%", 100 * io, 100 * share(o, T_BARRIER), 100 * in);
    check(c, in <= io + 0.05, "new %.1f%% > old %.1f%% + 5", 100 * in, 100 * io);
}
