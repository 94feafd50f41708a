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

char *sw_rx_vfmt(const char *fmt, va_list ap)
{
    va_list aq;
    va_copy(aq, ap);
    int len = vsnprintf(NULL, 0, fmt, aq);
    va_end(aq);
    char *s = len < 0 ? NULL : malloc((size_t)len + 1);
    if (s)
        vsnprintf(s, (size_t)len + 1, fmt, ap);
    return s;
}

void sw_rx_printf(sw_rx_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *tmp = sw_rx_vfmt(fmt, ap);
    va_end(ap);
    if (!tmp) {
        b->oom = 1;
        return;
    }
    sw_rx_put(b, tmp, strlen(tmp));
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
