/*
 * sw_report_int — what the files of the report share (not for other
 * callers; the API is sw_report.h). One job a file:
 *
 *   sw_report_read.c    records -> an rp_set: each line's fields checked
 *                       and read, rounds pooled, trust verdicts of rounds
 *   sw_report_tables.c  the native tables (speedup, paired ratios,
 *                       breakdown) built into the table model
 *                       (sw_rx_table, sw_report_extra.h) and emitted
 *   sw_report_plot.c    gnuplot plots, rendered frames, HTML figures
 *   sw_report_sim.c     the simulated sections (misses, working sets,
 *                       findings)
 *   sw_report.c         the trust paragraphs, the machines section and
 *                       sw_report_build, which reads, builds every
 *                       section and writes the files
 *
 * Names of waits and misses are the record schema's (sw_schema.h).
 */
#ifndef SW_REPORT_INT_H
#define SW_REPORT_INT_H

#include <jansson.h>
#include <stddef.h>
#include <stdint.h>

#include "sw_report.h"
#include "sw_report_extra.h"
#include "sw_schema.h"

/* ---- records (sw_report_read.c) ---------------------------------------------- */

enum { K_BARRIER, K_LOCK, K_FLAG, K_IDLE, K_COUNT };   /* the schema's waits (sw_schema_waits) */
_Static_assert((int)K_COUNT == (int)SW_SCHEMA_NWAITS, "the report reads every wait the schema names");
/* miss classes in the simulator's record (sw_schema_misses) */
enum { SW_RSIM_KINDS = SW_SCHEMA_NMISSES, SW_RSIM_SWEEP = 16 };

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

/* A round whose host-speed probes (before and after each of its cells) span
 * more than this is "drifted"; a round with a contended cell is
 * "contended". Paired ratios use the other ("clean") rounds when the two
 * cells share one, else all their rounds (and say so). */
#define RP_DRIFT_PCT 10.0
/* At P = 1 a parallel variant does serial's work plus bookkeeping: paired
 * with serial, more than this apart means the host's speed drifted. */
#define RP_P1_MARGIN_PCT 10.0

/* Reads one JSON Lines file into set (warnings into sum). */
int rp_load_file(const char *path, rp_set *set, sw_report_summary *sum, sw_error *err);
void rp_set_free(rp_set *s);
/* Pools a cell over its ok rounds: median and quartiles of all rounds'
 * frames together, seconds summed over the rounds, imbalance from the
 * summed per-thread composite times; one ok round: its own numbers. */
void rp_pool_rounds(rp_rec *c);
/* The verdicts of every dataset's rounds (drifted, contended, clean). */
int rp_set_round_verdicts(rp_set *s);

/* ---- the tables (sw_report_tables.c) --------------------------------------------- */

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

/* A table as strings, rendered three ways (terminal, Markdown, HTML): the
 * table model and its renderer are sw_report_extra.h's (sw_rx_table,
 * sw_rx_emit_to); this report's tables use the SW_RX_PLAIN layout. */
typedef sw_rx_table table;

typedef struct outputs {
    sw_rx_buf term, md, html;
    /* the CSV files' tables (speedup, breakdown, sim, paired), a row added
     * where the page's table gets its cell */
    table csv_speed, csv_bd, csv_sim, csv_paired;
} outputs;

/* The paired ratio of two cells: for every round both measured (ok), a's
 * round median over b's; the median of those (lo, hi: the extremes, n:
 * how many rounds). Two cells of one round ran minutes apart at most, so
 * the drift of a noisy host between rounds cancels in each ratio. Rounds
 * the host drifted in, or in which a cell was contended (set_round_verdicts),
 * are left out (left_out) while a third of the shared rounds (at least one)
 * are clean; when fewer are, all shared rounds are used and unclean_only
 * says so. m is NAN with n = 0 when
 * no round pairs. */
typedef struct rp_paired {
    double m, lo, hi;
    int n, left_out, unclean_only;
} rp_paired;

const rp_rec *rp_find(const rp_set *s, const char *ds, const char *label, int P);
/* Datasets in order of first appearance, each with its thread counts and
 * row labels. */
int rp_build_views(const rp_set *s, ds_view **out);
/* Best (lowest) median of a variant's rows at P, over its chunk labels. */
double rp_best_of(const rp_set *s, const char *ds, const char *variant, int P);
rp_paired rp_pair_rounds(const rp_rec *a, const rp_rec *b);
/* Emits one titled table (and a note, may be NULL) in all three formats. */
void rp_emit(outputs *o, const char *title, const table *t, const char *note);
/* v with prec decimals, or `missing` when it is not finite. */
void rp_fmt_num(char *out, size_t n, double v, int prec, const char *missing);
int rp_speedup_tables(outputs *o, const rp_set *s, const ds_view *dv);
/* All datasets with rounds, one row per P: new against serial and old,
 * pooled and paired. */
int rp_paired_summary(outputs *o, const rp_set *s, const ds_view *v, int nv);
int rp_breakdown_table(outputs *o, const rp_set *s, const ds_view *dv);

/* ---- plots (sw_report_plot.c) -------------------------------------------------- */

typedef struct plotter {
    const char *gnuplot;
    char templates[1300];
    char reason[512];       /* why plots are skipped, or "" */
    char dir[1200];
    int written;
} plotter;

/* 1 when prog runs (a path, or found on PATH). */
int rp_on_path(const char *prog);
/* The folder of the gnuplot templates: given, or found beside the program. */
void rp_find_templates(plotter *pl, const char *given);
/* Template tmpl with vars into the plot folder as base.svg and base.png. */
void rp_gp_plot(plotter *pl, const char *tmpl, const char *vars, const char *base);
/* A plot as a figure of the page (SVG inlined, else PNG as a data: URI). */
void rp_html_embed(sw_rx_buf *h, const plotter *pl, const char *base, const char *caption);
void rp_plot_speedup(plotter *pl, const rp_set *s, const ds_view *dv, int index, sw_error *err);
void rp_plot_breakdown(plotter *pl, const rp_set *s, const ds_view *dv, int index, sw_error *err);
/* The --dump-profile CSV (row,cost,cumulative,thread) as a plot. */
int rp_plot_profile(plotter *pl, const char *csv, sw_error *err);
/* Rendered frames of a dataset: whether every cell's last frame has the
 * same checksum, and a contact sheet of the distinct images the records
 * name. Returns the sheet's base name or NULL. */
const char *rp_frames_section(outputs *o, plotter *pl, const rp_set *s, const ds_view *dv, int index,
                              char *base, size_t nbase);

/* ---- simulated sections (sw_report_sim.c) ------------------------------------------- */

/* Miss tables and plots by P and by line size, working sets, findings. */
int rp_sim_sections(outputs *o, plotter *pl, const rp_set *s, sw_error *err);

#endif
