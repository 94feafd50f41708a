/*
 * The native tables of the report (sw_report_int.h): per dataset the
 * speedup tables, paired ratios over rounds and the time breakdown, built
 * into the table model (sw_rx_table) and emitted as terminal text,
 * Markdown and HTML, with their CSV rows.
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
#include "sw_report_extra.h"
#include "sw_report_hosts.h"
#include "sw_stats.h"
#include "sw_variants.h"

/* ---- the tables ------------------------------------------------------------------ */

const rp_rec *rp_find(const rp_set *s, const char *ds, const char *label, int P)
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
int rp_build_views(const rp_set *s, ds_view **out)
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
double rp_best_of(const rp_set *s, const char *ds, const char *variant, int P)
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

/* Emits one titled table in all three formats. */
void rp_emit(outputs *o, const char *title, const table *t, const char *note)
{
    sw_rx_emit_to(&o->term, &o->md, &o->html, title, t, note, SW_RX_PLAIN);
}

void rp_fmt_num(char *out, size_t n, double v, int prec, const char *missing)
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

rp_paired rp_pair_rounds(const rp_rec *a, const rp_rec *b)
{
    rp_paired p = { NAN, NAN, NAN, 0, 0, 0 };
    if (!a || !b || !a->nrounds || !b->nrounds)
        return p;
    double *q = malloc((size_t)a->nrounds * sizeof *q);
    if (!q)
        return p;
    int shared = 0, clean = 0;
    for (int pass = 0; pass < 2; pass++) {
        /* unclean rounds are left out only while a third of the shared
         * rounds (at least one) are clean: a ratio from one clean round of
         * fifteen says less than all fifteen */
        int use_all = pass == 1 && clean < (shared + 2) / 3;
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
    p.unclean_only = clean < (shared + 2) / 3 && p.n > 0 && shared > 0;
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
    table *t = &o->csv_paired;
    sw_rx_table_append(t);   /* out of memory: oom set, cells dropped */
    sw_rx_table_next(t, "%s", ds);
    sw_rx_table_next(t, "%s", row);
    sw_rx_table_next(t, "%d", P);
    sw_rx_table_next(t, "%d", p->n);
    sw_rx_table_next(t, "%.6f", pooled);
    sw_rx_table_next(t, "%.6f", p->m);
    sw_rx_table_next(t, "%.6f", p->lo);
    sw_rx_table_next(t, "%.6f", p->hi);
    sw_rx_table_next(t, "%d", p->left_out);
    sw_rx_table_next(t, "%s", p->unclean_only ? "yes" : "no");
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
            const rp_rec *r = rp_find(s, dv->name, dv->labels[l], dv->threads[c]);
            rp_paired pr = rp_pair_rounds(ser, r);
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
            rp_paired pr = rp_pair_rounds(nw, ol);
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
             "a third of the rounds are clean; ‡: fewer were, all are used.", RP_DRIFT_PCT);
    rp_emit(o, title, &t, note);
    sw_rx_table_free(&t);
    return 0;
}

/* All datasets with rounds, one row per P: new against serial and old,
 * pooled and paired: the lines a parallel benchmark is read by. */
int rp_paired_summary(outputs *o, const rp_set *s, const ds_view *v, int nv)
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
            rp_fmt_num(a, sizeof a, ser ? ser->med / nw->med : NAN, 3, "-");
            rp_paired pr = rp_pair_rounds(ser, nw);
            fmt_paired(b, sizeof b, &pr);
            rp_fmt_num(x, sizeof x, ol ? nw->med / ol->med : NAN, 3, "-");
            pr = rp_pair_rounds(nw, ol);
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
    rp_emit(o, "Summary: new against serial and old, pooled over rounds and paired by round", &t,
         "pooled: ratio of the medians of all rounds' frames; paired by round: median over rounds of the "
         "per-round ratio (min–max, rounds; drifted and busy rounds left out, see above). Over serial > 1 and "
         "new/old < 1: new is faster. †: the host was busy during some of the cell's runs.");
    sw_rx_table_free(&t);
    return 0;
}

int rp_speedup_tables(outputs *o, const rp_set *s, const ds_view *dv)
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
        const rp_rec *one = rp_find(s, dv->name, lab, 1);
        for (int c = 0; c < dv->nthreads; c++) {
            int P = dv->threads[c];
            const rp_rec *r = rp_find(s, dv->name, lab, P);
            if (!r) {
                sw_rx_table_set(&t, l + 1, c + 1, "-");
                sw_rx_table_set(&u, l + 1, c + 1, "-");
                continue;
            }
            sw_rx_table_set(&t, l + 1, c + 1, "%.2f (%.2f–%.2f)%s", r->med, r->p25, r->p75, busy_mark(r));
            any_busy |= r->ncontended > 0;
            char a[32], b2[32];
            rp_fmt_num(a, sizeof a, one ? one->med / r->med : NAN, 2, "n/a");
            rp_fmt_num(b2, sizeof b2, dv->best_serial / r->med, 2, "n/a");
            sw_rx_table_set(&u, l + 1, c + 1, "%s / %s%s", a, b2,
                            r->ncontended || (one && one->ncontended) || (dv->best_serial_rec &&
                                                                          dv->best_serial_rec->ncontended)
                                ? " †" : "");
            table *v = &o->csv_speed;   /* the raw numbers behind both cells */
            sw_rx_table_append(v);   /* out of memory: oom set, cells dropped */
            sw_rx_table_next(v, "%s", dv->name);
            sw_rx_table_next(v, "%s", lab);
            sw_rx_table_next(v, "%s", r->variant);
            sw_rx_table_next(v, "%d", P);
            sw_rx_table_next(v, "%d", r->chunk);
            sw_rx_table_next(v, "%d", r->steal);
            sw_rx_table_next(v, "%s", r->oversub ? "yes" : "no");
            sw_rx_table_next(v, "%.6f", r->med);
            sw_rx_table_next(v, "%.6f", r->p25);
            sw_rx_table_next(v, "%.6f", r->p75);
            sw_rx_table_next(v, "%s", one ? a : "unavailable:no-P1-record");
            sw_rx_table_next(v, "%s", isfinite(dv->best_serial) ? b2 : "unavailable:no-serial-record");
            sw_rx_table_next(v, "%s", r->cell);
        }
    }
    if (ratio_row > 0) {
        sw_rx_table_set(&t, ratio_row, 0, "new/old");
        for (int c = 0; c < dv->nthreads; c++) {
            double ratio = rp_best_of(s, dv->name, "new", dv->threads[c]) / rp_best_of(s, dv->name, "old", dv->threads[c]);
            char x[32];
            rp_fmt_num(x, sizeof x, ratio, 3, "-");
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
    rp_emit(o, title, &t, note);
    snprintf(title, sizeof title, "Speedup, %s: self-relative / over the best serial", dv->name);
    if (isfinite(dv->best_serial))
        snprintf(note, sizeof note, "self-relative: T(P=1)/T(P) of the same row; best serial median %.3f ms.%s",
                 dv->best_serial, any_busy ? " †: a time behind the ratio was taken on a busy host." : "");
    else
        snprintf(note, sizeof note, "no serial record for this dataset: speedup over serial is n/a.");
    rp_emit(o, title, &u, note);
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

int rp_breakdown_table(outputs *o, const rp_set *s, const ds_view *dv)
{
    table t;
    int nrows = 0, any_busy = 0;
    for (int l = 0; l < dv->nlabels; l++)
        for (int c = 0; c < dv->nthreads; c++)
            nrows += rp_find(s, dv->name, dv->labels[l], dv->threads[c]) != NULL;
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
            const rp_rec *r = rp_find(s, dv->name, dv->labels[l], dv->threads[c]);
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
            rp_fmt_num(im, sizeof im, r->imbalance, 2, "n/a");
            sw_rx_table_set(&t, row, 9, "%s", im);
            row++;
            table *v = &o->csv_bd;   /* the row's raw seconds and shares */
            sw_rx_table_append(v);   /* out of memory: oom set, cells dropped */
            sw_rx_table_next(v, "%s", dv->name);
            sw_rx_table_next(v, "%s", r->label);
            sw_rx_table_next(v, "%d", r->threads);
            sw_rx_table_next(v, "%.6f", r->total_s);
            const rp_val *vals[2] = { &r->busy, &r->memory };
            for (int q = 0; q < 2; q++) {
                if (vals[q]->have) {
                    sw_rx_table_next(v, "%.6f", vals[q]->v);
                    sw_rx_table_next(v, "%.2f", 100 * vals[q]->v / r->total_s);
                } else {
                    sw_rx_table_next(v, "%s", vals[q]->prov);
                    sw_rx_table_next(v, "%s", vals[q]->prov);
                }
                sw_rx_table_next(v, "%s", vals[q]->prov);
            }
            double sync = 0;
            for (int k = 0; k < K_COUNT; k++) {
                sync += r->sync_s[k];
                sw_rx_table_next(v, "%.6f", r->sync_s[k]);
                sw_rx_table_next(v, "%.2f", r->total_s > 0 ? 100 * r->sync_s[k] / r->total_s : 0.0);
            }
            sw_rx_table_next(v, "%.6f", sync);
            sw_rx_table_next(v, "%s", r->sim ? "simulated" : "measured");
            sw_rx_table_next(v, "%s", im);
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
    rp_emit(o, title, &t, note);
    sw_rx_table_free(&t);
    return 0;
}
