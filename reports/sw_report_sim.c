/*
 * The simulated sections of the report (sw_report_int.h): misses by class
 * per P and per line size (the paper's Figures 7-9, 16-18), working sets
 * from the recorded sweeps, and the findings read from them.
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

/* ---- simulated memory behaviour (the paper's Figures 7-9, 16-18) ------------------ */

/* Misses per 1000 references of one class (k < SW_RSIM_KINDS), all misses
 * (k == SW_RSIM_KINDS) or upgrades (k == SW_RSIM_KINDS + 1). */
static double per_kref(const rp_rec *r, int k)
{
    double x = k < SW_RSIM_KINDS ? r->kind[k] : k == SW_RSIM_KINDS ? r->misses : r->upgrades;
    return r->refs > 0 ? 1000.0 * x / r->refs : NAN;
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
        sw_rx_printf(&d, " \"%s\"", sw_schema_miss_titles[k]);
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
    if (sw_rx_write(dat, &d, err) == 0) {
        sw_rx_gp_clean(t, sizeof t, title);
        snprintf(vars, sizeof vars, "datafile='%s'; ncols=%d; plottitle='%s'; ylab='misses per 1000 references'",
                 dat, SW_RSIM_KINDS + 2, t);
        rp_gp_plot(pl, "misses.gp", vars, base);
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
        rp_emit(o, title, &t, note);
        sw_rx_table_free(&t);
        plot_misses(pl, rows, n, by, title, *index, err);
        char base[64], p[1500];
        snprintf(base, sizeof base, "sim-misses-%d", *index);
        snprintf(p, sizeof p, "%s/%s.svg", pl->dir, base);
        if (!pl->reason[0] && access(p, R_OK) == 0) {
            sw_rx_printf(&o->md, "![");
            sw_rx_md(&o->md, title);
            sw_rx_printf(&o->md, "](plots/%s.svg)\n\n", base);
            rp_html_embed(&o->html, pl, base, title);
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
        sw_sort_doubles(sizes, ns);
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
        rp_emit(o, title, &t,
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
        if (!pl->reason[0] && sw_rx_write(dat, &d, err) == 0) {
            sw_rx_gp_clean(tt, sizeof tt, title);
            snprintf(vars, sizeof vars, "datafile='%s'; nseries=%d; plottitle='%s'", dat, nc, tt);
            rp_gp_plot(pl, "workingset.gp", vars, base);
            char p[1500];
            snprintf(p, sizeof p, "%s/%s.svg", pl->dir, base);
            if (access(p, R_OK) == 0) {
                sw_rx_printf(&o->md, "![");
                sw_rx_md(&o->md, title);
                sw_rx_printf(&o->md, "](plots/%s.svg)\n\n", base);
                rp_html_embed(&o->html, pl, base, title);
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

int rp_sim_sections(outputs *o, plotter *pl, const rp_set *s, sw_error *err)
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
        table *v = &o->csv_sim;
        sw_rx_table_append(v);   /* out of memory: oom set, cells dropped */
        sw_rx_table_next(v, "%s", r->base_dataset);
        sw_rx_table_next(v, "%s", r->machine);
        sw_rx_table_next(v, "%s", r->variant);
        sw_rx_table_next(v, "%d", r->threads);
        sw_rx_table_next(v, "%llu", (unsigned long long)r->cache);
        sw_rx_table_next(v, "%u", r->line);
        sw_rx_table_next(v, "%u", r->assoc);
        sw_rx_table_next(v, "%d", r->sim_frames);
        sw_rx_table_next(v, "%.0f", r->refs);
        sw_rx_table_next(v, "%.0f", r->misses);
        for (int k = 0; k < SW_RSIM_KINDS; k++)
            sw_rx_table_next(v, "%.0f", r->kind[k]);
        sw_rx_table_next(v, "%.0f", r->upgrades);
        sw_rx_table_next(v, "%.6f", r->med);
        char ws[32];
        fmt_size(ws, sizeof ws, working_set(r));
        sw_rx_table_next(v, "%s", ws);
    }
    return 0;
}
