#include "sw_report_extra.h"

#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sw_text.h"

extern char **environ;

/* ---- text ------------------------------------------------------------------------- */

int sw_rx_read(sw_rx_buf *b, const char *path)
{
    char *data;
    size_t n;
    if (sw_read_file(path, "plot", 256u << 20, &data, &n, NULL) != 0)
        return -1;
    free(b->s);
    b->s = data;
    b->n = n;
    b->cap = n + 1;
    b->oom = 0;
    return 0;
}

void sw_rx_put(sw_rx_buf *b, const char *s, size_t len)
{
    if (b->oom)
        return;
    if (b->n + len + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (b->n + len + 1 > cap)
            cap *= 2;
        char *ns = realloc(b->s, cap);
        if (!ns) {
            b->oom = 1;
            return;
        }
        b->s = ns;
        b->cap = cap;
    }
    memcpy(b->s + b->n, s, len);
    b->n += len;
    b->s[b->n] = '\0';
}

void sw_rx_printf(sw_rx_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int len = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (len < 0)
        return;
    char *tmp = malloc((size_t)len + 1);
    if (!tmp) {
        b->oom = 1;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(tmp, (size_t)len + 1, fmt, ap);
    va_end(ap);
    sw_rx_put(b, tmp, (size_t)len);
    free(tmp);
}

void sw_rx_html(sw_rx_buf *b, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': sw_rx_put(b, "&amp;", 5); break;
        case '<': sw_rx_put(b, "&lt;", 4); break;
        case '>': sw_rx_put(b, "&gt;", 4); break;
        case '"': sw_rx_put(b, "&quot;", 6); break;
        case '\'': sw_rx_put(b, "&#39;", 5); break;
        default: sw_rx_put(b, s, 1);
        }
    }
}

void sw_rx_md(sw_rx_buf *b, const char *s)
{
    for (; *s; s++) {
        if (*s == '|')
            sw_rx_put(b, "\\|", 2);
        else if (*s == '\n' || *s == '\r')
            sw_rx_put(b, " ", 1);
        else
            sw_rx_put(b, s, 1);
    }
}

void sw_rx_md_paras(sw_rx_buf *b, const char *s)
{
    for (; *s; s++) {
        if (s[0] == '\n' && s[1] == '\n') {
            while (s[1] == '\n')
                s++;
            if (s[1])                  /* a break between paragraphs, not the end */
                sw_rx_put(b, "\n\n", 2);
        } else if (*s == '|')
            sw_rx_put(b, "\\|", 2);
        else if (*s == '\n' || *s == '\r')
            sw_rx_put(b, " ", 1);
        else
            sw_rx_put(b, s, 1);
    }
    sw_rx_put(b, "\n\n", 2);
}

void sw_rx_csv(sw_rx_buf *b, const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) {
        sw_rx_put(b, s, strlen(s));
        return;
    }
    sw_rx_put(b, "\"", 1);
    for (; *s; s++) {
        if (*s == '"')
            sw_rx_put(b, "\"", 1);
        sw_rx_put(b, s, 1);
    }
    sw_rx_put(b, "\"", 1);
}

void sw_rx_gp_clean(char *out, size_t n, const char *s)
{
    size_t k = 0;
    for (; *s && k + 1 < n; s++)
        out[k++] = (*s == '\'' || *s == '"' || *s == '\\' || *s == '\n' || *s == '\r') ? '_' : *s;
    if (n)
        out[k] = '\0';
}

int sw_rx_write(const char *path, const sw_rx_buf *b, sw_error *err)
{
    if (b->oom)
        return sw_error_set(err, "out of memory building '%s'", path);
    return sw_write_file_atomic(path, b->s ? b->s : "", b->n, err);
}

/* ---- tables ------------------------------------------------------------------------ */

int sw_rx_table_init(sw_rx_table *t, int rows, int cols, unsigned text_cols)
{
    t->rows = rows;
    t->cols = cols;
    t->text_cols = text_cols;
    t->cell = calloc((size_t)rows * (size_t)cols, sizeof *t->cell);
    return t->cell ? 0 : -1;
}

void sw_rx_table_set(sw_rx_table *t, int r, int c, const char *fmt, ...)
{
    char tmp[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    free(t->cell[r * t->cols + c]);
    t->cell[r * t->cols + c] = strdup(tmp);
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

/* ---- plots ------------------------------------------------------------------------- */

int sw_rx_gnuplot(const char *gnuplot, const char *script, const char *term, const char *vars,
                  const char *out, const char *errf, char *why, size_t whyn)
{
    char tmp[1500];
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", out, (long)getpid());
    size_t need = strlen(term) + strlen(tmp) + strlen(vars) + 64;
    char *expr = malloc(need);
    if (!expr) {
        snprintf(why, whyn, "out of memory");
        return -1;
    }
    snprintf(expr, need, "set terminal %s; set output '%s'; %s", term, tmp, vars);
    char *argv[] = { (char *)gnuplot, "-e", expr, (char *)script, NULL };
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, errf, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid;
    int rc = posix_spawnp(&pid, gnuplot, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    free(expr);
    int status = 0;
    if (rc == 0)
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
    struct stat sb;
    if (rc != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0 || stat(tmp, &sb) != 0 || sb.st_size == 0) {
        unlink(tmp);
        char first[256] = "";
        FILE *f = fopen(errf, "r");
        if (f) {
            if (!fgets(first, sizeof first, f))
                first[0] = '\0';
            fclose(f);
            first[strcspn(first, "\n")] = '\0';
        }
        const char *slash = strrchr(script, '/');
        snprintf(why, whyn, "gnuplot failed on %s: %s", slash ? slash + 1 : script,
                 rc ? strerror(rc) : first[0] ? first : "no output");
        unlink(errf);
        return -1;
    }
    unlink(errf);
    if (rename(tmp, out) != 0) {
        snprintf(why, whyn, "cannot rename '%s': %s", tmp, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* One template, one terminal (sw_rx_gnuplot); on failure the reason is
 * kept in cx->plot_skipped. */
static int gp_run(sw_rx_ctx *cx, const char *tmpl, const char *vars, const char *base, const char *ext)
{
    const sw_report_extra_opts *xo = cx->xo;
    char out[1400], script[1400], errf[1400];
    snprintf(out, sizeof out, "%s/%s.%s", xo->plot_dir, base, ext);
    snprintf(script, sizeof script, "%s/%s", xo->templates, tmpl);
    snprintf(errf, sizeof errf, "%s/.gnuplot-errors-%s", xo->plot_dir, base);
    if (access(script, R_OK) != 0) {
        snprintf(cx->plot_skipped, sizeof cx->plot_skipped, "template '%.400s' not found", script);
        return -1;
    }
    const char *term = !strcmp(ext, "svg") ? "svg size 800,500 dynamic enhanced font 'sans,12'"
                                           : "pngcairo size 1000,625 font 'sans,11'";
    if (sw_rx_gnuplot(xo->gnuplot, script, term, vars, out, errf, cx->plot_skipped, sizeof cx->plot_skipped))
        return -1;
    cx->plots++;
    return 0;
}

static void embed_svg(sw_rx_buf *h, const char *path, const char *caption)
{
    sw_rx_buf raw = { 0 };
    if (sw_rx_read(&raw, path) != 0)
        return;
    /* inline: the XML prolog and DOCTYPE before <svg have no place in HTML */
    const char *start = raw.s ? strstr(raw.s, "<svg") : NULL;
    if (start) {
        sw_rx_printf(h, "<figure>\n");
        sw_rx_put(h, start, strlen(start));
        sw_rx_printf(h, "<figcaption>");
        sw_rx_html(h, caption);
        sw_rx_printf(h, "</figcaption></figure>\n");
    }
    free(raw.s);
}

int sw_rx_plot(sw_rx_ctx *cx, const char *tmpl, const char *vars, const char *base, const char *caption)
{
    cx->plot_skipped[0] = '\0';
    if (!cx->xo->plot_dir)
        return -1;
    if (gp_run(cx, tmpl, vars, base, "svg") != 0)
        goto skipped;
    gp_run(cx, tmpl, vars, base, "png");
    char path[1400];
    snprintf(path, sizeof path, "%s/%s.svg", cx->xo->plot_dir, base);
    sw_rx_printf(&cx->md, "![");
    sw_rx_md(&cx->md, caption);
    sw_rx_printf(&cx->md, "](plots/%s.svg)\n\n", base);
    embed_svg(&cx->html, path, caption);
    return 0;
skipped:
    sw_rx_printf(&cx->md, "Plot skipped: ");
    sw_rx_md(&cx->md, cx->plot_skipped);
    sw_rx_printf(&cx->md, ".\n\n");
    sw_rx_printf(&cx->html, "<p class=\"note\">Plot skipped: ");
    sw_rx_html(&cx->html, cx->plot_skipped);
    sw_rx_printf(&cx->html, ".</p>\n");
    return -1;
}

/* ---- both sections ----------------------------------------------------------------- */

static char *take(sw_rx_buf *b)
{
    char *s = b->s ? b->s : strdup("");
    b->s = NULL;
    return s;
}

int sw_report_extra_build(const char *const *inputs, int n, const sw_report_extra_opts *xo, sw_report_extra *out,
                          sw_error *err)
{
    memset(out, 0, sizeof *out);
    sw_rx_ctx cx = { .xo = xo };
    int rc = sw_report_tune_section(&cx, inputs, n, &out->curves, err);
    if (rc == 0)
        rc = sw_report_accuracy_section(&cx, inputs, n, &out->accuracy_files, err);
    if (rc == 0 && (cx.md.oom || cx.html.oom || cx.term.oom))
        rc = sw_error_set(err, "out of memory building the chunk and accuracy sections");
    out->plots = cx.plots;
    out->md = take(&cx.md);
    out->html = take(&cx.html);
    out->term = take(&cx.term);
    if (!out->md || !out->html || !out->term) {
        sw_report_extra_free(out);
        return rc ? rc : sw_error_set(err, "out of memory");
    }
    return rc;
}

void sw_report_extra_free(sw_report_extra *x)
{
    free(x->md);
    free(x->html);
    free(x->term);
    x->md = x->html = x->term = NULL;
}
