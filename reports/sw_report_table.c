/* The table model (sw_report_extra.h's sw_rx_table) and its one renderer:
 * terminal text, Markdown, HTML and CSV. */
#include "sw_report_extra.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int sw_rx_table_init(sw_rx_table *t, int rows, int cols, unsigned text_cols)
{
    t->rows = rows;
    t->cols = cols;
    t->text_cols = text_cols;
    t->cap_rows = rows;
    t->next_col = 0;
    t->oom = 0;
    t->cell = calloc((size_t)rows * (size_t)cols, sizeof *t->cell);
    return t->cell ? 0 : -1;
}

static void put_cell(sw_rx_table *t, int r, int c, char *s)
{
    if (!s)
        t->oom = 1;
    free(t->cell[r * t->cols + c]);
    t->cell[r * t->cols + c] = s;
}

void sw_rx_table_set(sw_rx_table *t, int r, int c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    put_cell(t, r, c, sw_rx_vfmt(fmt, ap));
    va_end(ap);
}

int sw_rx_table_init_head(sw_rx_table *t, const char *names, unsigned text_cols)
{
    int cols = 1;
    for (const char *p = names; *p; p++)
        cols += *p == ',';
    if (sw_rx_table_init(t, 1, cols, text_cols) != 0)
        return -1;
    const char *p = names;
    for (int c = 0; c < cols; c++) {
        size_t len = strcspn(p, ",");
        put_cell(t, 0, c, strndup(p, len));
        p += len + (p[len] == ',');
    }
    return t->oom ? -1 : 0;
}

int sw_rx_table_append(sw_rx_table *t)
{
    if (t->oom || !t->cell)
        return -1;
    if (t->rows >= t->cap_rows) {
        int cap = t->cap_rows > t->rows ? t->cap_rows : t->rows;
        cap = cap < 16 ? 16 : 2 * cap;
        char **nc = realloc(t->cell, (size_t)cap * (size_t)t->cols * sizeof *nc);
        if (!nc) {
            t->oom = 1;
            return -1;
        }
        t->cell = nc;
        t->cap_rows = cap;
    }
    memset(t->cell + (size_t)t->rows * (size_t)t->cols, 0, (size_t)t->cols * sizeof *t->cell);
    t->next_col = 0;
    return t->rows++;
}

void sw_rx_table_next(sw_rx_table *t, const char *fmt, ...)
{
    if (t->oom || t->rows < 2 || t->next_col >= t->cols)
        return;
    va_list ap;
    va_start(ap, fmt);
    put_cell(t, t->rows - 1, t->next_col++, sw_rx_vfmt(fmt, ap));
    va_end(ap);
}

static const char *cell(const sw_rx_table *t, int r, int c)
{
    const char *s = t->cell[r * t->cols + c];
    return s ? s : "";
}

void sw_rx_table_free(sw_rx_table *t)
{
    for (int i = 0; t->cell && i < t->rows * t->cols; i++)
        free(t->cell[i]);
    free(t->cell);
    t->cell = NULL;
}

static int is_text(const sw_rx_table *t, int c)
{
    return c == 0 || (c < 32 && (t->text_cols >> c & 1u));
}

/* display width of UTF-8 text: the non-continuation bytes */
static int uwidth(const char *s)
{
    int w = 0;
    for (; *s; s++)
        w += ((unsigned char)*s & 0xC0) != 0x80;
    return w;
}

void sw_rx_emit_to(sw_rx_buf *term, sw_rx_buf *md, sw_rx_buf *html, const char *title, const sw_rx_table *t,
                   const char *note, unsigned flags)
{
    enum { MAXC = 64 };
    const int plain = (flags & SW_RX_PLAIN) != 0;
    int w[MAXC] = { 0 };
    int cols = t->cols < MAXC ? t->cols : MAXC;
    for (int c = 0; c < cols; c++)
        for (int r = 0; r < t->rows; r++) {
            int x = uwidth(cell(t, r, c));
            w[c] = x > w[c] ? x : w[c];
        }
    sw_rx_printf(term, "\n%s\n", title);
    for (int r = 0; r < t->rows; r++) {
        sw_rx_printf(term, " ");
        for (int c = 0; c < cols; c++) {
            const char *s = cell(t, r, c);
            int pad = w[c] - uwidth(s);
            if (plain ? c == 0 : is_text(t, c))
                sw_rx_printf(term, "%s%s%*s", c ? "  " : " ", s, plain || c + 1 < cols ? pad : 0, "");
            else
                sw_rx_printf(term, "%s%*s%s", c ? "  " : " ", pad, "", s);
        }
        sw_rx_printf(term, "\n");
        if (r == 0) {
            sw_rx_printf(term, " ");
            for (int c = 0; c < cols; c++) {
                sw_rx_printf(term, c ? "  " : " ");
                for (int k = 0; k < w[c]; k++)
                    sw_rx_put(term, "-", 1);
            }
            sw_rx_printf(term, "\n");
        }
    }
    sw_rx_printf(md, "### ");
    sw_rx_md(md, title);
    sw_rx_printf(md, "\n\n");
    for (int r = 0; r < t->rows; r++) {
        sw_rx_printf(md, "|");
        for (int c = 0; c < t->cols; c++) {
            sw_rx_printf(md, " ");
            sw_rx_md(md, cell(t, r, c));
            sw_rx_printf(md, " |");
        }
        sw_rx_printf(md, "\n");
        if (r == 0) {
            sw_rx_printf(md, "|");
            for (int c = 0; c < t->cols; c++)
                sw_rx_printf(md, (plain ? c == 0 : is_text(t, c)) ? ":---|" : "---:|");
            sw_rx_printf(md, "\n");
        }
    }
    sw_rx_printf(md, "\n");
    sw_rx_printf(html, "<h3>");
    sw_rx_html(html, title);
    sw_rx_printf(html, "</h3>\n<table>\n");
    for (int r = 0; r < t->rows; r++) {
        sw_rx_printf(html, "<tr>");
        for (int c = 0; c < t->cols; c++) {
            const char *tag = r == 0 ? "th" : "td";
            sw_rx_printf(html, "<%s%s>", tag, !plain && is_text(t, c) ? " class=\"t\"" : "");
            sw_rx_html(html, cell(t, r, c));
            sw_rx_printf(html, "</%s>", tag);
        }
        sw_rx_printf(html, "</tr>\n");
    }
    sw_rx_printf(html, "</table>\n");
    if (note && *note) {
        sw_rx_printf(term, "  %s\n", note);
        if (plain)
            sw_rx_printf(md, "%s\n\n", note);
        else {
            sw_rx_md(md, note);
            sw_rx_printf(md, "\n\n");
        }
        sw_rx_printf(html, "<p class=\"note\">");
        sw_rx_html(html, note);
        sw_rx_printf(html, "</p>\n");
    }
}

void sw_rx_emit(sw_rx_ctx *cx, const char *title, const sw_rx_table *t, const char *note)
{
    sw_rx_emit_to(&cx->term, &cx->md, &cx->html, title, t, note, 0);
}

void sw_rx_emit_csv(sw_rx_buf *csv, const sw_rx_table *t)
{
    for (int r = 0; r < t->rows; r++) {
        for (int c = 0; c < t->cols; c++) {
            if (c)
                sw_rx_put(csv, ",", 1);
            sw_rx_csv(csv, cell(t, r, c));
        }
        sw_rx_put(csv, "\n", 1);
    }
}

int sw_rx_write_csv(const char *path, const sw_rx_table *t, sw_error *err)
{
    if (t->oom)
        return sw_error_set(err, "out of memory building '%s'", path);
    sw_rx_buf b = { 0 };
    sw_rx_emit_csv(&b, t);
    int rc = sw_rx_write(path, &b, err);
    free(b.s);
    return rc;
}
