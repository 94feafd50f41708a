/*
 * sw_report — tables, plots and pages rebuilt from result records alone
 * (JSON Lines, schema "shearbench.result/1", as `shearbench run --json` and
 * `shearbench matrix` write them).
 *
 * What it writes into out_dir (each file atomically: temporary + rename):
 *   report.md       speedup and breakdown tables, failed cells (Markdown)
 *   speedup.csv     one row per dataset x variant x threads
 *   breakdown.csv   one row per dataset x variant x threads
 *   paired.csv      with rounds (below): one row per dataset x ratio x threads
 *   report.html     one self-contained page: the tables, the SVG plots
 *                   inlined (PNG as data: URIs where there is no SVG), all
 *                   text HTML-escaped; no scripts, no external references
 *   plots/NAME.svg, plots/NAME.png and the NAME.dat files behind them (gnuplot)
 *
 * Tables:
 *   speedup   per dataset: rows = variant (plus its chunk when the record
 *             says the chunk was given), columns = thread counts; a cell is
 *             "median ms (p25-p75)"; a second table gives self-relative
 *             speedup T(P=1)/T(P) and speedup over the best serial median;
 *             a new/old row (best new over best old median per P), and
 *             the memory-bandwidth lower bound per frame: the record's
 *             stream.bytes_per_frame over stream.bandwidth_gbps (the probe's
 *             copy bandwidth), or "unavailable" with the reason.
 *             Oversubscribed thread counts (config.oversubscribed) carry '*'.
 *   breakdown per dataset x variant x threads: cumulative seconds summed
 *             over threads and over all timed frames (the paper's Figure 5)
 *             of busy, memory stall and sync by kind (barrier, lock, flag,
 *             idle), with percentages of the total, and the per-thread
 *             imbalance max/mean of composite time. Sync is `measured`
 *             (the instrumented waits). Busy and memory come from the
 *             record's "breakdown" object with its provenance; a record
 *             without one shows "unavailable:no-calibration", never 0.
 *
 * Rounds (a matrix with `rounds = N`, harness/sw_matrix.h): the records of
 * one cell id are its rounds ("round", 1-based; none = round 1; a later
 * record of the same cell and round replaces the earlier one). A cell is
 * pooled over its ok rounds: median/p25/p75 of all the rounds'
 * result.frame_ms_all together, seconds in the breakdown summed over the
 * rounds (still "summed over threads and timed frames"), imbalance from the
 * summed per-thread composite times. A cell with one ok round keeps its
 * record's own numbers, so files without rounds read exactly as before and
 * get no paired tables. With more than one round, per dataset a "Paired
 * by round" table: for each non-serial row its speedup over the best serial
 * and the new/old ratio (best new over best old by pooled median), each as
 * the median over the rounds both cells have of the ratio of their round
 * medians, with min-max and the number of rounds; and one closing summary
 * of new against serial and old, pooled and paired, per dataset and P,
 * which is also the last table of the terminal text. Failed rounds of a
 * cell with ok ones are listed under failed cells as "ID (round R)"; a cell
 * with no ok round is a failed cell.
 *
 * Trust (docs/trust.md): the report opens with the build the records come
 * from (host.build; several builds are listed with their record counts), a
 * paragraph when the busy-host guard flagged runs ("contended"; such cells
 * carry † in every table), and the spread of the host-speed probes
 * ("host_speed"). Per (dataset, round) the probes of its cells give the
 * round's drift; a round that drifted more than 10% or holds a contended
 * cell is left out of every paired ratio while the two cells share a clean
 * round ("k of n" rounds), else all are used and marked ‡. With rounds the
 * paired table leads each dataset's tables. Per dataset a sanity line: the
 * P = 1 parallel variants against serial (paired by round when there are
 * rounds); more than 10% apart it reads "P = 1 variants disagree with
 * serial by N% — the host's speed drifted". paired.csv adds
 * rounds_left_out and no_clean_round.
 *
 * Simulated records (kind "simulated", from `shearbench sim --json` and
 * simulated matrix cells) go through the same tables and plots under the
 * dataset name "D on MACHINE[, geometry] (simulated)", with busy and memory
 * stall from sim.time_s (provenance `simulated`) and sync columns headed
 * [simulated]. They also get a section of their own:
 *   findings  whether the paper's findings hold in the records at hand,
 *             computed from them: (a) true-sharing misses per frame of new
 *             at most half of old's at every P >= 16 with both; (b) new's
 *             working set smaller at its largest P than at its smallest;
 *             (c) old's not. Thresholds are in the text; a finding the
 *             records cannot decide says so and why.
 *   misses    per dataset x machine x geometry with >= 2 P: misses per 1000
 *             references by class, upgrades apart, rows variant x P
 *             (Figures 7, 16); per dataset x machine x P with >= 2 line
 *             sizes: rows variant x line (8, 17). Stacked bars, misses.gp.
 *   working   per dataset x machine x line x assoc with sweeps: miss rate
 *   set       per swept cache size, one column per variant x P, and each
 *             column's working set: the smallest size removing 90% of the
 *             misses removable between the smallest and largest size
 *             (9, 18). Curves, workingset.gp.
 *   sim.csv   one row per simulated record with the raw counts.
 *
 * Rendered frames: per dataset, whether every cell's last-frame checksum
 * agrees (variants must be bit-identical), and a contact sheet of the PNGs
 * the records name ("image", relative to the results file), inlined in the
 * page as a data: URI.
 *
 * Plots need gnuplot and the templates reports/{speedup,breakdown,profile,misses,workingset}.gp
 * (searched in templates_dir, $SHEARBENCH_REPORTS, ./reports, and next to the
 * executable); when either is missing the plots are skipped, the reason is
 * in the summary, and the tables are still written.
 *
 * Library code: nothing is printed; the terminal tables come back as text.
 */
#ifndef SW_REPORT_H
#define SW_REPORT_H

#include "sw_util.h"

typedef struct sw_report_opts {
    const char *out_dir;        /* created when missing */
    const char *profile_csv;    /* a --dump-profile CSV to plot, or NULL */
    const char *gnuplot;        /* program; NULL = "gnuplot" on PATH */
    const char *templates_dir;  /* NULL = search (see above) */
    int no_plots;
} sw_report_opts;

typedef struct sw_report_summary {
    int records;                /* records read (ok + failed), every round counted */
    int ok, failed;             /* cells (ids): ok when at least one round is */
    int skipped_lines;          /* not JSON, torn, or another schema */
    int plots;                  /* plot files written */
    char plots_skipped[512];    /* why plots were skipped, or "" */
    char warnings[2048];        /* skipped lines etc., one per line */
    char html[2048];            /* path of report.html */
    char *terminal;             /* the speedup and breakdown tables as text (owned) */
    int contended_runs;         /* ok native runs the busy-host guard flagged */
    int drifted_rounds;         /* (dataset, round)s whose host speed moved > 10% */
    int p1_disagree;            /* datasets whose P = 1 variants disagree with serial */
} sw_report_summary;

/* Reads the records of n files, writes everything listed above. -1 with err
 * when an input cannot be read, holds no record, or an output cannot be
 * written. */
int  sw_report_build(const char *const *inputs, int n, const sw_report_opts *ro, sw_report_summary *out,
                     sw_error *err);
void sw_report_summary_free(sw_report_summary *s);

/* Appends s to out with &, <, >, ", ' escaped; for callers building pages. */
void sw_report_html_escape(const char *s, char *out, size_t n);

#endif
