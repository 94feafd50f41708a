/*
 * sw_report_paper — the paper's findings decided from result records.
 *
 * Every finding of Jiang & Singh (PPoPP 1997) that a simulated record can
 * speak to has an entry here: its figure or section, the paper's sentence,
 * the test that decides it (thresholds stated in the test's text), and an
 * evaluator that computes the project's number from the records and says
 * "holds", "does not hold" (with the numbers that fail it) or
 * "undecidable" (with the reason: which records are missing). Nothing in
 * the table is written by hand; reports/paper.md lists the same findings
 * and tests for a reader.
 *
 * What the evaluators read (simulated records, status ok): per cell the
 * machine, dataset, variant, P, the animation (step), cache overrides, the
 * chunk and where it came from; the mean simulated frame over the steady
 * frames (sim.steady_frame_ms: the frames after the first `warmup`), the
 * steady frames' time split (sim.steady_time_s: processor-seconds of busy,
 * memory stall, barrier, lock, flag, idle; data wait and diffs on page
 * machines), the steady frames' misses by class (sim.steady), misses and
 * time per phase over all frames (sim.phases), per-thread phase times, and
 * the working-set sweep (steady miss rate per size, sim.working_set).
 * Records without the steady fields (older ones) fall back to all frames.
 *
 * Picking a record: for (machine, dataset, variant, P, step, line) the
 * cell with chunk = auto (tuned or the model default; a given chunk only
 * where a finding asks for one), without a sweep when there is one without
 * (a sweep changes no time), the most steady frames, then the fastest.
 * Speedups are self-relative, T(P = 1) / T(P), of the steady means.
 *
 * Working sets: the knee rule of the records (sim.working_set: Kneedle on
 * the steady curve, miss rate against log2 size, the size farthest below
 * the chord from the smallest to the largest size); the second knee is the
 * same rule applied to the sizes from twice the first knee up.
 *
 * sw_report_build calls sw_report_paper_build when any record comes from a
 * paper-* matrix (harness/matrices/paper-*.ini) and appends the section
 * ("Findings of the paper") to the report; findings.csv goes to out_dir.
 */
#ifndef SW_REPORT_PAPER_H
#define SW_REPORT_PAPER_H

#include "sw_util.h"

typedef enum { SW_PAPER_HOLDS, SW_PAPER_NOT, SW_PAPER_UNDECIDABLE } sw_paper_verdict;

typedef struct sw_paper_row {
    const char *id, *figure, *sentence, *test;   /* static text */
    sw_paper_verdict verdict;
    char number[768];        /* the project's numbers the test compared */
    char why[768];           /* does not hold: what fails it; undecidable: the reason */
} sw_paper_row;

typedef struct sw_paper_eval {
    sw_paper_row *rows;
    int n;
    int holds, not_holds, undecidable;
    int records;             /* simulated ok records read */
    int paper_records;       /* of them from paper-* matrices */
} sw_paper_eval;

/* Reads the records of the inputs (JSON Lines; lines that are not records
 * are skipped) and evaluates every finding. -1 with err when an input
 * cannot be read or memory runs out. */
int  sw_paper_evaluate(const char *const *inputs, int n, sw_paper_eval *out, sw_error *err);
void sw_paper_eval_free(sw_paper_eval *e);
/* The row of finding `id`, or NULL. */
const sw_paper_row *sw_paper_find(const sw_paper_eval *e, const char *id);
const char *sw_paper_verdict_name(sw_paper_verdict v);   /* "holds", "does not hold", "undecidable" */

/* The number of findings and their ids (for documents and tests). */
int  sw_paper_count(void);
const char *sw_paper_id(int i);

/* The report section: nothing (md, html, term = "") when no record comes
 * from a paper-* matrix; else the findings table in the three texts and
 * out_dir/findings.csv. -1 with err when the CSV cannot be written. */
typedef struct sw_report_paper {
    char *md, *html, *term;
    int findings;            /* rows written (0: no section) */
} sw_report_paper;

int  sw_report_paper_build(const char *const *inputs, int n, const char *out_dir, sw_report_paper *out,
                           sw_error *err);
void sw_report_paper_free(sw_report_paper *p);

#endif
