/*
 * The report (sw_report.h): the trust paragraphs (builds, a busy host,
 * host speed, the P = 1 check), the machines section, and
 * sw_report_build, which reads the records (sw_report_read.c), builds
 * every section (sw_report_tables.c, _plot.c, _sim.c, the extra sections)
 * and writes the files. The parts are listed in sw_report_int.h.
 */
#include "sw_report.h"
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
#include "sw_report_paper.h"
#include "sw_variants.h"

/* ---- text: the growing buffer and the escapers are sw_report_extra.h's ---- */

void sw_report_html_escape(const char *s, char *out, size_t n)
{
    sw_rx_buf b = { 0 };
    sw_rx_html(&b, s);
    snprintf(out, n, "%s", b.s ? b.s : "");
    free(b.s);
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
             "and paired ratios leave their rounds out while a third of the rounds are clean. Re-run on a quiet host "
             "(`shearbench matrix FILE --wait-quiet 60` waits for one and re-runs a contended cell once). "
             "Rule: %s.", busy, runs, why ? "the first: " : "", why ? why : "no reason recorded",
             SW_HOSTLOAD_RULE);
    para(&o->term, &o->md, &o->html, text);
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
    sw_sort_doubles(v, n);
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
        sw_rx_printf(&b, "%s; left out of the paired ratios while a third of the rounds are clean.", drifted > shown ? ", ..." : "");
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
        const rp_rec *ser = rp_find(s, dv->name, "serial", 1);
        if (dv->simulated || !ser)
            continue;
        char list[600] = "";
        double worst = 0;
        int n = 0, paired = dv->max_rounds > 1, unclean = 0;
        for (int l = 0; l < dv->nlabels; l++) {
            if (dv->lvindex[l] == SW_VAR_SERIAL)
                continue;
            const rp_rec *r = rp_find(s, dv->name, dv->labels[l], 1);
            if (!r)
                continue;
            rp_paired pr = rp_pair_rounds(r, ser);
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
    rp_emit(o, nhosts > 1 ? "Machines the records were measured on" : "Machine the records were measured on", &t, note);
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
        if (r->sim || !r->ok || strcmp(r->variant, "new") || !isfinite(rp_best_of(s, r->dataset, "old", r->threads)))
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
                    rp_fmt_num(x, sizeof x, rp_best_of(s, key, "new", ps[k]) / rp_best_of(s, key, "old", ps[k]), 3, "-");
                    sw_rx_table_set(&t, k + 1, c, "%s", x);
                }
                c++;
            }
            for (int k = 0; k < rows; k++) {
                sw_rx_table_set(&t, k + 1, 0, "%s", ds[k]);
                sw_rx_table_set(&t, k + 1, 1, "%d", ps[k]);
            }
            rp_emit(o, "new/old per machine: best new median over best old median", &t,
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
        if (!sw_report_accuracy_detect(inputs[i]) && rp_load_file(inputs[i], &set, sum, err) != 0)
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
        rp_pool_rounds(&set.r[i]);
    const int nhosts = (int)json_object_size(set.hosts);
    if (nhosts > 1)
        hosts_apart(&set);
    if (rp_set_round_verdicts(&set) != 0) {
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
    nv = rp_build_views(&set, &views);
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
    if (sw_rx_table_init_head(&o.csv_speed, "dataset,row,variant,threads,chunk,steal_chunk,oversubscribed,median_ms,"
                              "p25_ms,p75_ms,self_speedup,serial_speedup,cell", 0) ||
        sw_rx_table_init_head(&o.csv_bd, "dataset,row,threads,total_s,busy_s,busy_pct,busy_provenance,memory_s,"
                              "memory_pct,memory_provenance,barrier_s,barrier_pct,lock_s,lock_pct,flag_s,flag_pct,"
                              "idle_s,idle_pct,sync_s,sync_provenance,imbalance", 0) ||
        sw_rx_table_init_head(&o.csv_paired, "dataset,row,threads,rounds,pooled_ratio,paired_median,paired_min,"
                              "paired_max,rounds_left_out,no_clean_round", 0) ||
        sw_rx_table_init_head(&o.csv_sim, "dataset,machine,variant,procs,cache_size,line,assoc,frames,refs,misses,"
                              "cold,capacity,conflict,true_sharing,false_sharing,upgrades,frame_ms,working_set", 0)) {
        sw_error_set(err, "out of memory");
        goto out;
    }

    if (nhosts > 0 && machines_section(&o, &set, nhosts) != 0) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    sw_rx_printf(&o.md, "## Speedup\n\n");
    sw_rx_printf(&o.html, "<h2>Speedup</h2>\n");
    sanity_para(NULL, &o.md, &o.html, &set, views, nv, sum);
    for (int d = 0; d < nv; d++)
        if (rp_speedup_tables(&o, &set, &views[d]) != 0) {
            sw_error_set(err, "out of memory");
            goto out;
        }
    /* the summary goes with the speedup tables in the files, and last on
     * the terminal, where a benchmark run leaves the reader */
    sanity_para(&tail.term, NULL, NULL, &set, views, nv, sum);
    if (rp_paired_summary(&tail, &set, views, nv) != 0) {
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
        if (rp_breakdown_table(&o, &set, &views[d]) != 0) {
            sw_error_set(err, "out of memory");
            goto out;
        }

    /* plots */
    plotter pl = { 0 };
    snprintf(pl.dir, sizeof pl.dir, "%s/plots", ro->out_dir);
    pl.gnuplot = ro->gnuplot ? ro->gnuplot : "gnuplot";
    if (ro->no_plots)
        snprintf(pl.reason, sizeof pl.reason, "plots not asked for (--no-plots)");
    else if (!rp_on_path(pl.gnuplot))
        snprintf(pl.reason, sizeof pl.reason, "gnuplot not found ('%s' is not on PATH); install gnuplot-nox",
                 pl.gnuplot);
    else
        rp_find_templates(&pl, ro->templates_dir);
    if (!pl.reason[0] && sw_mkdir_p(pl.dir, err) != 0)
        goto out;
    if (!pl.reason[0]) {
        for (int d = 0; d < nv; d++) {
            rp_plot_speedup(&pl, &set, &views[d], d, err);
            rp_plot_breakdown(&pl, &set, &views[d], d, err);
        }
    }
    if (rp_sim_sections(&o, &pl, &set, err) != 0) {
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
        } else if (rp_plot_profile(&pl, ro->profile_csv, err) != 0) {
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
            rp_html_embed(&o.html, &pl, base, cap);
        }
    }
    if (ro->profile_csv && !pl.reason[0]) {
        sw_rx_printf(&o.md, "![Per-row profile](plots/profile.svg)\n\n");
        rp_html_embed(&o.html, &pl, "profile", "Per-row profile, cumulative profile and partition boundaries");
    }

    sw_rx_printf(&o.md, "## Rendered frames\n\n");
    sw_rx_printf(&o.html, "<h2>Rendered frames</h2>\n");
    for (int d = 0; d < nv; d++) {
        char base[64], cap[600];
        if (rp_frames_section(&o, &pl, &set, &views[d], d, base, sizeof base)) {
            snprintf(cap, sizeof cap, "Last frame: %s", views[d].name);
            sw_rx_printf(&o.md, "![");
            sw_rx_md(&o.md, cap);
            sw_rx_printf(&o.md, "](plots/%s.png)\n\n", base);
            rp_html_embed(&o.html, &pl, base, cap);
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
    if (sw_rx_write(path, &o.md, err) != 0)
        goto out;
    snprintf(path, sizeof path, "%s/speedup.csv", ro->out_dir);
    if (sw_rx_write_csv(path, &o.csv_speed, err) != 0)
        goto out;
    snprintf(path, sizeof path, "%s/breakdown.csv", ro->out_dir);
    if (sw_rx_write_csv(path, &o.csv_bd, err) != 0)
        goto out;
    for (int d = 0; d < nv; d++)
        if (views[d].max_rounds > 1) {
            snprintf(path, sizeof path, "%s/paired.csv", ro->out_dir);
            if (sw_rx_write_csv(path, &o.csv_paired, err) != 0)
                goto out;
            break;
        }
    for (int i = 0; i < set.n; i++)
        if (set.r[i].sim && set.r[i].ok) {
            snprintf(path, sizeof path, "%s/sim.csv", ro->out_dir);
            if (sw_rx_write_csv(path, &o.csv_sim, err) != 0)
                goto out;
            break;
        }
    snprintf(sum->html, sizeof sum->html, "%s/report.html", ro->out_dir);
    if (sw_rx_write(sum->html, &o.html, err) != 0)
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
    sw_rx_table_free(&o.csv_speed);
    sw_rx_table_free(&o.csv_bd);
    sw_rx_table_free(&o.csv_sim);
    sw_rx_table_free(&o.csv_paired);
    free(tail.term.s);
    free(tail.md.s);
    free(tail.html.s);
    free(views);
    rp_set_free(&set);
    return rc;
}

void sw_report_summary_free(sw_report_summary *s)
{
    free(s->terminal);
    s->terminal = NULL;
}
