/*
 * sw_report_extra — two report sections kept out of sw_report.c:
 *
 *   chunk tuning curves (sw_report_tune.c)
 *     Native result records that share a configuration except for the
 *     chunk their variant uses (old, old-nosteal: config.chunk; new,
 *     new-noprofile: config.steal_chunk) form a curve: `shearbench tune
 *     --chunks LIST --json F` sweeps, tune searches, and chunk matrices
 *     (harness/matrices/chunks.ini) alike. Reps, warm-up and the chunk the
 *     variant ignores do not split a curve. Per curve: a table chunk ->
 *     median ms/frame (p25-p75), ratio to the fastest, marks (chosen by
 *     tune, tuned value used, model default, fastest), and a gnuplot plot
 *     (reports/chunks.gp: log2 chunk axis, p25-p75 error bars). chunks.csv.
 *
 *   accuracy Pareto plots (sw_report_accuracy.c)
 *     Inputs that are `shearbench accuracy --json` files (a JSON object with
 *     "kind": "accuracy" and "rows"; detected by content, not name): per
 *     file a table and an error-vs-time plot (reports/pareto.gp: RMSE, log
 *     y, against ms/frame, log x), one labelled point per configuration,
 *     the Pareto front (the rows no other row beats in both time and
 *     error) marked. accuracy.csv.
 *
 * sw_report_build calls sw_report_extra_build once and appends the text.
 * Nothing is printed; the CSV files are written atomically.
 */
#ifndef SW_REPORT_EXTRA_H
#define SW_REPORT_EXTRA_H

#include <stdarg.h>
#include <stddef.h>

#include "sw_util.h"

typedef struct sw_report_extra_opts {
    const char *out_dir;     /* chunks.csv, accuracy.csv go here */
    const char *plot_dir;    /* NULL: no plots (the tables are still made) */
    const char *gnuplot;     /* program */
    const char *templates;   /* folder holding chunks.gp and pareto.gp */
} sw_report_extra_opts;

typedef struct sw_report_extra {
    char *md, *html, *term;  /* sections to append (owned; "" when none) */
    int curves, accuracy_files;
    int plots;               /* plot files written */
} sw_report_extra;

/* 1 when path holds an accuracy JSON file (its first JSON value is an
 * object with "kind": "accuracy"), else 0 (also when it cannot be read:
 * the records reader then says why). */
int sw_report_accuracy_detect(const char *path);
/* How many of the inputs are accuracy files. */
int sw_report_accuracy_inputs(const char *const *inputs, int n);

/* Both sections from the inputs (record files and accuracy files). -1 with
 * err when an accuracy file is malformed or an output cannot be written;
 * *out is then still safe to free. */
int sw_report_extra_build(const char *const *inputs, int n, const sw_report_extra_opts *xo,
                          sw_report_extra *out, sw_error *err);
void sw_report_extra_free(sw_report_extra *x);

/* The Pareto front of n points minimizing both time and error: on_front[i]
 * = 1 when no other point is at most as slow and at most as wrong and
 * strictly better in one. Points with a non-finite coordinate are never on
 * it and never beat another. Returns the front's size. */
int sw_report_pareto(const double *ms, const double *err, int n, int *on_front);

/* ---- shared by the two section files (not for other callers) ---------------- */

typedef struct sw_rx_buf {
    char *s;
    size_t n, cap;
    int oom;
} sw_rx_buf;

void sw_rx_put(sw_rx_buf *b, const char *s, size_t len);
/* The whole file at path as b's content (NUL-terminated after b->n bytes);
 * -1 when it cannot be read. */
int  sw_rx_read(sw_rx_buf *b, const char *path);
void sw_rx_printf(sw_rx_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* fmt with ap as a new string (the caller frees it); NULL out of memory */
char *sw_rx_vfmt(const char *fmt, va_list ap) __attribute__((format(printf, 1, 0)));
void sw_rx_html(sw_rx_buf *b, const char *s);   /* & < > " ' escaped */
void sw_rx_md(sw_rx_buf *b, const char *s);     /* | escaped, newlines folded */
/* Text as markdown paragraphs: a blank line in s starts a new one, other
 * newlines fold, | is escaped; ends with a blank line (so a heading after
 * it stays a heading). */
void sw_rx_md_paras(sw_rx_buf *b, const char *s);
void sw_rx_csv(sw_rx_buf *b, const char *s);    /* RFC 4180 quoting */
/* Runs gnuplot on script with `set terminal TERM; set output ...; VARS`
 * into out, through a temporary renamed into place; stderr goes to errf.
 * -1 with the reason in why (gnuplot's first line) when nothing usable came. */
int sw_rx_gnuplot(const char *gnuplot, const char *script, const char *term, const char *vars,
                  const char *out, const char *errf, char *why, size_t whyn);
/* gnuplot string-literal content: quotes, backslashes, newlines -> '_' */
void sw_rx_gp_clean(char *out, size_t n, const char *s);

/* The table model (reports/sw_report_table.c): a table of strings, row 0
 * the header, rendered to terminal, Markdown and HTML (sw_rx_emit_to) and
 * to CSV (sw_rx_emit_csv); text columns are left-aligned (class "t" in the
 * page), the others right. A table for the page is made at its size
 * (sw_rx_table_init); a CSV file's table grows a row at a time as the
 * report's loops find its rows, beside the page's tables
 * (sw_rx_table_init_head, sw_rx_table_append, sw_rx_table_next), and keeps
 * the raw numbers where the page shows them rounded. */
typedef struct sw_rx_table {
    int rows, cols;
    char **cell;             /* rows x cols, row 0 the header */
    unsigned text_cols;      /* bit c set: column c holds text */
    int cap_rows;            /* rows cell has room for */
    int next_col;            /* sw_rx_table_next's column in the last row */
    int oom;                 /* a cell or row could not be stored */
} sw_rx_table;

int  sw_rx_table_init(sw_rx_table *t, int rows, int cols, unsigned text_cols);
void sw_rx_table_set(sw_rx_table *t, int r, int c, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
void sw_rx_table_free(sw_rx_table *t);
/* A table of one row, the header: the comma-separated names (as many
 * columns as names). -1 out of memory. */
int  sw_rx_table_init_head(sw_rx_table *t, const char *names, unsigned text_cols);
/* Adds an empty row at the end and returns its index (-1 out of memory,
 * then t->oom is set and later cells are dropped). */
int  sw_rx_table_append(sw_rx_table *t);
/* Sets the next cell (left to right) of the row sw_rx_table_append added. */
void sw_rx_table_next(sw_rx_table *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

typedef struct sw_rx_ctx {
    const sw_report_extra_opts *xo;
    sw_rx_buf md, html, term;
    char plot_skipped[512];  /* why the last plot is missing, or "" */
    int plots;
} sw_rx_ctx;

/* The one renderer of the table model: a titled table (and a note, may be
 * NULL) as terminal text (columns padded to the widest cell), Markdown
 * (a ### heading, text columns aligned left) and HTML (<h3>, <table>, text
 * columns of class "t"). SW_RX_PLAIN: the main report's layout: only the
 * first column is text, no class on the cells, the note as it is in
 * Markdown. */
enum { SW_RX_PLAIN = 1u };
void sw_rx_emit_to(sw_rx_buf *term, sw_rx_buf *md, sw_rx_buf *html, const char *title, const sw_rx_table *t,
                   const char *note, unsigned flags);
/* sw_rx_emit_to into cx's three texts. */
void sw_rx_emit(sw_rx_ctx *cx, const char *title, const sw_rx_table *t, const char *note);
/* Runs template tmpl with the gnuplot assignments vars into
 * plot_dir/base.svg and .png (each atomically); then the figure goes into
 * Markdown (a link) and the page (SVG inlined). 0 when the SVG exists. */
int sw_rx_plot(sw_rx_ctx *cx, const char *tmpl, const char *vars, const char *base, const char *caption);
/* Writes path (atomically) from b. */
int sw_rx_write(const char *path, const sw_rx_buf *b, sw_error *err);
/* The table as CSV: every row, the header first, each cell RFC 4180-quoted
 * (sw_rx_csv), commas between, a newline after. */
void sw_rx_emit_csv(sw_rx_buf *csv, const sw_rx_table *t);
/* sw_rx_emit_csv into path (atomically); -1 with err when t lost a cell to
 * memory or path cannot be written. */
int  sw_rx_write_csv(const char *path, const sw_rx_table *t, sw_error *err);

int sw_report_tune_section(sw_rx_ctx *cx, const char *const *inputs, int n, int *curves, sw_error *err);
int sw_report_accuracy_section(sw_rx_ctx *cx, const char *const *inputs, int n, int *files, sw_error *err);

#endif
