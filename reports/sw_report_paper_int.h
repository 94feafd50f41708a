/*
 * sw_report_paper_int — the pieces of the findings evaluator
 * (sw_report_paper.h) shared by its files, one job each:
 *   sw_report_paper_rec.c     reading result records, picking one per cell;
 *   sw_report_paper_eval.c    the evaluators: each finding's numbers and tests;
 *   sw_report_paper_table.c   the findings (figure, the paper's sentence, the
 *                             test, its evaluator) and evaluating them all;
 *   sw_report_paper.c         the report section and findings.csv.
 * Not for other callers.
 */
#ifndef SW_REPORT_PAPER_INT_H
#define SW_REPORT_PAPER_INT_H

#include <stdint.h>

#include "sw_report_paper.h"

enum { PH_COMP, PH_WARP, PH_PROF, PH_PART, PH_SYNC, PH_N };
enum { K_COLD, K_CAP, K_CONF, K_TRUE, K_FALSE, K_N };
/* the time split: processor-seconds; data and diff lie within stall */
enum { T_BUSY, T_STALL, T_BARRIER, T_LOCK, T_FLAG, T_IDLE, T_DATA, T_DIFF, T_N };

#define PR_SWEEP 24
#define PR_THREADS 64

/* the miss classes' names in the records (sim.steady, sim.phases) */
extern const char *const sw_paper_kind_names[K_N];

/* One simulated record, the fields the evaluators read. */
typedef struct sw_paper_cnt {
    double refs, misses, k[K_N], local, remote, contention;
} sw_paper_cnt;

typedef struct sw_paper_rec {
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
    sw_paper_cnt steady, total;
    double ph_true[PH_N], ph_false[PH_N], ph_refs[PH_N], ph_busy[PH_N], ph_stall[PH_N], ph_sync[PH_N],
        ph_lock[PH_N], ph_barrier[PH_N];
    double ph_stall_cyc_s[PH_N];        /* the phase's miss stall from its counts (s): the queue
                                         * references of phase sync run inside other phases' time */
    int nth;
    double th_warp[PR_THREADS], th_warp_wait[PR_THREADS];
    int all_frames;
    int paper;
} sw_paper_rec;

typedef struct sw_paper_set {
    sw_paper_rec *r;
    int n, cap;
    int paper;
} sw_paper_set;

/* Appends the simulated ok records of the JSON Lines file at path to s
 * (other lines are skipped). -1 with err when it cannot be read or memory
 * runs out. */
int sw_paper_load(const char *path, sw_paper_set *s, sw_error *err);

/* What a finding asks for (sw_paper_pick). */
typedef struct sw_paper_query {
    const char *machine, *dataset, *variant;
    int P;
    double step;
    unsigned line;     /* 0: the machine's own */
    int sweep;         /* 1: a record with a cache sweep */
    int given;         /* > 0: that chunk given (the variant's own); 0: auto */
} sw_paper_query;

/* The record for q (the rules in sw_report_paper.h), or NULL. */
const sw_paper_rec *sw_paper_pick(const sw_paper_set *s, const sw_paper_query *q);

/* One finding's evaluation: the records, its row (number, why), the
 * records it missed and its tests' outcome. */
typedef struct sw_paper_ctx {
    const sw_paper_set *s;
    sw_paper_row *o;
    int nmiss;
    char miss[520];
    int fail;          /* a test failed */
    int checked;       /* tests made */
} sw_paper_ctx;

/* The evaluators (sw_report_paper_eval.c): each fills c->o->number with the
 * project's numbers and makes its tests; a record it needs and lacks makes
 * the finding undecidable. */
void sw_paper_ev_fig4(sw_paper_ctx *c);
void sw_paper_ev_fig5a(sw_paper_ctx *c);
void sw_paper_ev_fig5b(sw_paper_ctx *c);
void sw_paper_ev_fig6a(sw_paper_ctx *c);
void sw_paper_ev_fig6b(sw_paper_ctx *c);
void sw_paper_ev_chal_sizes(sw_paper_ctx *c);
void sw_paper_ev_fig7a(sw_paper_ctx *c);
void sw_paper_ev_fig7b(sw_paper_ctx *c);
void sw_paper_ev_fig7c(sw_paper_ctx *c);
void sw_paper_ev_fig7d(sw_paper_ctx *c);
void sw_paper_ev_fig7e(sw_paper_ctx *c);
void sw_paper_ev_interface(sw_paper_ctx *c);
void sw_paper_ev_fig8a(sw_paper_ctx *c);
void sw_paper_ev_fig8b(sw_paper_ctx *c);
void sw_paper_ev_dash_rate(sw_paper_ctx *c);
void sw_paper_ev_sim_vs_dash(sw_paper_ctx *c);
void sw_paper_ev_fig9a(sw_paper_ctx *c);
void sw_paper_ev_fig9b(sw_paper_ctx *c);
void sw_paper_ev_fig12a(sw_paper_ctx *c);
void sw_paper_ev_fig12b(sw_paper_ctx *c);
void sw_paper_ev_fig14a(sw_paper_ctx *c);
void sw_paper_ev_fig14b(sw_paper_ctx *c);
void sw_paper_ev_fig14c(sw_paper_ctx *c);
void sw_paper_ev_fig15(sw_paper_ctx *c);
void sw_paper_ev_fig16a(sw_paper_ctx *c);
void sw_paper_ev_fig16b(sw_paper_ctx *c);
void sw_paper_ev_fig17(sw_paper_ctx *c);
void sw_paper_ev_capacity(sw_paper_ctx *c);
void sw_paper_ev_fig18a(sw_paper_ctx *c);
void sw_paper_ev_fig18b(sw_paper_ctx *c);
void sw_paper_ev_tighter(sw_paper_ctx *c);
void sw_paper_ev_new_dash_sizes(sw_paper_ctx *c);
void sw_paper_ev_fig19(sw_paper_ctx *c);
void sw_paper_ev_fig20(sw_paper_ctx *c);
void sw_paper_ev_svm_vastly(sw_paper_ctx *c);
void sw_paper_ev_fig21a(sw_paper_ctx *c);
void sw_paper_ev_fig21b(sw_paper_ctx *c);
void sw_paper_ev_fig22a(sw_paper_ctx *c);
void sw_paper_ev_fig22b(sw_paper_ctx *c);
void sw_paper_ev_order(sw_paper_ctx *c);
void sw_paper_ev_five(sw_paper_ctx *c);
void sw_paper_ev_warp_balance(sw_paper_ctx *c);
void sw_paper_ev_s42(sw_paper_ctx *c);
void sw_paper_ev_s43(sw_paper_ctx *c);
void sw_paper_ev_s44(sw_paper_ctx *c);
void sw_paper_ev_goal_ratio(sw_paper_ctx *c);
void sw_paper_ev_goal_idle(sw_paper_ctx *c);

#endif
