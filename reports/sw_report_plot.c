/*
 * The report's plots (sw_report_int.h): gnuplot found and run on the
 * templates (the .gp files of reports/), speedup, breakdown and profile plots, the
 * rendered frames' contact sheet, and figures embedded in the page.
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

/* ---- plots ------------------------------------------------------------------------ */

int rp_on_path(const char *prog)
{
    if (strchr(prog, '/'))
        return access(prog, X_OK) == 0;
    const char *path = getenv("PATH");
    if (!path)
        return 0;
    char buf[2048];
    while (*path) {
        const char *e = strchr(path, ':');
        size_t len = e ? (size_t)(e - path) : strlen(path);
        snprintf(buf, sizeof buf, "%.*s/%s", (int)len, path, prog);
        if (access(buf, X_OK) == 0)
            return 1;
        path += len + (e != NULL);
    }
    return 0;
}

static int has_templates(const char *dir)
{
    char p[1400];
    snprintf(p, sizeof p, "%s/speedup.gp", dir);
    return access(p, R_OK) == 0;
}

void rp_find_templates(plotter *pl, const char *given)
{
    char exe[1024], cand[1200];
    ssize_t n;
    if (given) {
        if (has_templates(given))
            snprintf(pl->templates, sizeof pl->templates, "%s", given);
        else
            snprintf(pl->reason, sizeof pl->reason, "no gnuplot templates (speedup.gp) in '%s'", given);
        return;
    }
    const char *env = getenv("SHEARBENCH_REPORTS");
    if (env && has_templates(env)) {
        snprintf(pl->templates, sizeof pl->templates, "%s", env);
        return;
    }
    if (has_templates("reports")) {
        snprintf(pl->templates, sizeof pl->templates, "reports");
        return;
    }
    if ((n = readlink("/proc/self/exe", exe, sizeof exe - 1)) > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash)
            *slash = '\0';
        static const char *const up[] = { "/../reports", "/../../reports", "/../share/shearbench/reports" };
        for (size_t i = 0; i < SW_ARRAY_LEN(up); i++) {
            snprintf(cand, sizeof cand, "%s%s", exe, up[i]);
            if (has_templates(cand)) {
                snprintf(pl->templates, sizeof pl->templates, "%s", cand);
                return;
            }
        }
    }
    snprintf(pl->reason, sizeof pl->reason,
             "gnuplot templates not found (reports/speedup.gp; set SHEARBENCH_REPORTS)");
}

/* Runs one template for one terminal (sw_rx_gnuplot). */
static int gp_run(plotter *pl, const char *tmpl, const char *vars, const char *out_base, const char *ext)
{
    char out[1400], script[1400], errf[1400], why[512];
    snprintf(out, sizeof out, "%s/%s.%s", pl->dir, out_base, ext);
    snprintf(script, sizeof script, "%s/%s", pl->templates, tmpl);
    snprintf(errf, sizeof errf, "%s/.gnuplot-errors", pl->dir);
    const char *term = !strcmp(ext, "svg") ? "svg size 800,480 dynamic enhanced font 'sans,12'"
                                           : "pngcairo size 1000,600 font 'sans,11'";
    if (sw_rx_gnuplot(pl->gnuplot, script, term, vars, out, errf, why, sizeof why) != 0) {
        if (!pl->reason[0])
            snprintf(pl->reason, sizeof pl->reason, "%s", why);
        return -1;
    }
    pl->written++;
    return 0;
}

void rp_gp_plot(plotter *pl, const char *tmpl, const char *vars, const char *base)
{
    if (pl->reason[0] && !pl->templates[0])
        return;
    gp_run(pl, tmpl, vars, base, "svg");
    gp_run(pl, tmpl, vars, base, "png");
}

void rp_plot_speedup(plotter *pl, const rp_set *s, const ds_view *dv, int index, sw_error *err)
{
    sw_rx_buf d = { 0 };
    int series = 0;
    for (int l = 0; l < dv->nlabels; l++) {
        if (dv->lvindex[l] == SW_VAR_SERIAL)
            continue;
        const rp_rec *one = rp_find(s, dv->name, dv->labels[l], 1);
        double base = isfinite(dv->best_serial) ? dv->best_serial : one ? one->med : NAN;
        if (!isfinite(base))
            continue;
        char lab[128];
        sw_rx_gp_clean(lab, sizeof lab, dv->labels[l]);
        sw_rx_printf(&d, "%s\"%s\" x\n", series ? "\n\n" : "", lab);
        for (int c = 0; c < dv->nthreads; c++) {
            const rp_rec *r = rp_find(s, dv->name, dv->labels[l], dv->threads[c]);
            if (r)
                sw_rx_printf(&d, "%d %.6f\n", r->threads, base / r->med);
        }
        series++;
    }
    if (!series) {
        free(d.s);
        return;
    }
    char dat[1600], base[300], vars[2048], title[300], name[256];
    snprintf(base, sizeof base, "speedup-%d", index);
    snprintf(dat, sizeof dat, "%s/%s.dat", pl->dir, base);
    if (sw_rx_write(dat, &d, err) == 0) {
        sw_rx_gp_clean(name, sizeof name, dv->name);
        snprintf(title, sizeof title, "Speedup over %s, %s", isfinite(dv->best_serial) ? "the best serial" : "P=1",
                 name);
        snprintf(vars, sizeof vars, "datafile='%s'; nseries=%d; plottitle='%s'; maxp=%d", dat, series, title,
                 dv->threads[dv->nthreads - 1]);
        rp_gp_plot(pl, "speedup.gp", vars, base);
    }
    free(d.s);
}

void rp_plot_breakdown(plotter *pl, const rp_set *s, const ds_view *dv, int index, sw_error *err)
{
    int split = 1, rows = 0;
    for (int i = 0; i < s->n; i++)
        if (s->r[i].ok && !strcmp(s->r[i].dataset, dv->name) && (!s->r[i].busy.have || !s->r[i].memory.have))
            split = 0;
    sw_rx_buf d = { 0 };
    if (split)
        sw_rx_printf(&d, "label busy memory barrier lock flag idle\n");
    else
        sw_rx_printf(&d, "label \"busy+memory (not split: derived total-sync)\" barrier lock flag idle\n");
    for (int l = 0; l < dv->nlabels; l++)
        for (int c = 0; c < dv->nthreads; c++) {
            const rp_rec *r = rp_find(s, dv->name, dv->labels[l], dv->threads[c]);
            if (!r)
                continue;
            char lab[128];
            sw_rx_gp_clean(lab, sizeof lab, r->label);
            double sync = 0;
            for (int k = 0; k < K_COUNT; k++)
                sync += r->sync_s[k];
            sw_rx_printf(&d, "\"%s P=%d\"", lab, r->threads);
            if (split)
                sw_rx_printf(&d, " %.6f %.6f", r->busy.v, r->memory.v);
            else
                sw_rx_printf(&d, " %.6f", SW_MAX(0.0, r->total_s - sync));
            for (int k = 0; k < K_COUNT; k++)
                sw_rx_printf(&d, " %.6f", r->sync_s[k]);
            sw_rx_printf(&d, "\n");
            rows++;
        }
    char dat[1600], base[300], vars[2048], title[300], name[256];
    snprintf(base, sizeof base, "breakdown-%d", index);
    snprintf(dat, sizeof dat, "%s/%s.dat", pl->dir, base);
    if (rows && sw_rx_write(dat, &d, err) == 0) {
        sw_rx_gp_clean(name, sizeof name, dv->name);
        snprintf(title, sizeof title, "Cumulative time over threads, %s", name);
        snprintf(vars, sizeof vars, "datafile='%s'; ncols=%d; plottitle='%s'", dat, split ? 7 : 6, title);
        rp_gp_plot(pl, "breakdown.gp", vars, base);
    }
    free(d.s);
}

/* The --dump-profile CSV: row,cost,cumulative,thread. Boundaries are the
 * rows where the owning thread changes. */
int rp_plot_profile(plotter *pl, const char *csv, sw_error *err)
{
    FILE *f = fopen(csv, "r");
    if (!f)
        return sw_error_set(err, "--profile: cannot open '%s': %s", csv, strerror(errno));
    char line[256];
    sw_rx_buf d = { 0 };
    char bounds[2048] = "";
    int lineno = 0, prev_t = -1, rows = 0, rc = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        if (lineno == 1) {
            if (strncmp(line, "row,cost,cumulative,thread", 26)) {
                rc = sw_error_set(err, "--profile '%s':1: expected the header row,cost,cumulative,thread", csv);
                break;
            }
            continue;
        }
        int v, t;
        unsigned long long cost, cum;
        if (sscanf(line, "%d,%llu,%llu,%d", &v, &cost, &cum, &t) != 4) {
            rc = sw_error_set(err, "--profile '%s':%d: expected row,cost,cumulative,thread", csv, lineno);
            break;
        }
        if (prev_t >= 0 && t != prev_t && strlen(bounds) + 16 < sizeof bounds)
            snprintf(bounds + strlen(bounds), sizeof bounds - strlen(bounds), "%s%d", bounds[0] ? " " : "", v);
        prev_t = t;
        sw_rx_printf(&d, "%d %llu %llu %d\n", v, cost, cum, t);
        rows++;
    }
    fclose(f);
    if (rc == 0 && rows == 0)
        rc = sw_error_set(err, "--profile '%s': no rows", csv);
    if (rc == 0) {
        char dat[1400], vars[4096];
        snprintf(dat, sizeof dat, "%s/profile.dat", pl->dir);
        if (sw_rx_write(dat, &d, err) == 0) {
            snprintf(vars, sizeof vars, "datafile='%s'; bounds='%s'; plottitle='Per-row profile and cumulative profile'",
                     dat, bounds);
            rp_gp_plot(pl, "profile.gp", vars, "profile");
        } else {
            rc = -1;
        }
    }
    free(d.s);
    return rc;
}

/* Whether record g has a last frame of dataset ds and is the first such
 * record with its frame_key (the frame it ends on). */
static int opens_frame_group(const rp_set *s, const char *ds, int g)
{
    for (int k = 0; k <= g; k++) {
        const rp_rec *r = &s->r[k];
        if (r->ok && !strcmp(r->dataset, ds) && r->checksum[0] && !strcmp(r->frame_key, s->r[g].frame_key))
            return k == g;
    }
    return 0;
}

/* Rendered frames of a dataset: whether every cell's last frame has the same
 * checksum (the variants must agree bit for bit), and a contact sheet of the
 * distinct images the records name. Returns the sheet's base name or NULL. */
const char *rp_frames_section(outputs *o, plotter *pl, const rp_set *s, const ds_view *dv, int index,
                                  char *base, size_t nbase)
{
    const char *paths[16];
    int npaths = 0, groups = 0, any = 0;
    /* one comparison per last frame (frame_key), opened by its first record */
    for (int g = 0; g < s->n; g++)
        groups += opens_frame_group(s, dv->name, g);
    for (int g = 0; g < s->n; g++) {
        if (!opens_frame_group(s, dv->name, g))
            continue;
        const rp_rec *gr = &s->r[g];
        const char *first = gr->checksum;
        int cells = 0, differ = 0;
        for (int i = g; i < s->n; i++) {
            const rp_rec *r = &s->r[i];
            if (!r->ok || strcmp(r->dataset, dv->name) || !r->checksum[0] || strcmp(r->frame_key, gr->frame_key))
                continue;
            cells++;
            differ += strcmp(first, r->checksum) != 0;
        }
        char note[800], which[200] = "";
        if (groups > 1)
            snprintf(which, sizeof which, " (%.160s)", gr->frame_key);
        if (differ)
            snprintf(note, sizeof note, "Last frame, %s%s: %d of %d cells differ from the first cell's checksum %s "
                     "(the variants should agree bit for bit).", dv->name, which, differ, cells, first);
        else
            snprintf(note, sizeof note, "Last frame, %s%s: all %d cells rendered the bit-identical image (checksum %s).",
                     dv->name, which, cells, first);
        sw_rx_printf(&o->term, "\n%s\n", note);
        sw_rx_md(&o->md, note);
        sw_rx_printf(&o->md, "\n\n");
        sw_rx_printf(&o->html, "<p>");
        sw_rx_html(&o->html, note);
        sw_rx_printf(&o->html, "</p>\n");
        any = 1;
    }
    for (int i = 0; i < s->n; i++) {
        const rp_rec *r = &s->r[i];
        if (!r->ok || strcmp(r->dataset, dv->name) || !r->checksum[0])
            continue;
        if (r->image[0] && npaths < 16) {
            int seen = 0;
            for (int k = 0; k < npaths; k++)
                seen |= !strcmp(paths[k], r->image);
            if (!seen && access(r->image, R_OK) == 0)
                paths[npaths++] = r->image;
        }
    }
    if (!any)
        return NULL;
    if (!npaths || sw_mkdir_p(pl->dir, NULL) != 0)
        return NULL;
    sw_image imgs[16];
    const sw_image *ptrs[16];
    int n = 0;
    for (int k = 0; k < npaths; k++) {
        sw_image im = SW_IMAGE_INIT;
        if (sw_image_read(paths[k], &im, NULL) == 0) {
            imgs[n] = im;
            ptrs[n] = &imgs[n];
            n++;
        }
    }
    const char *ret = NULL;
    if (n) {
        char path[1600];
        snprintf(base, nbase, "frames-%d", index);
        snprintf(path, sizeof path, "%s/%s.png", pl->dir, base);
        if (sw_image_contact_sheet(path, ptrs, n, 4, 256, NULL) == 0)
            ret = base;
    }
    for (int k = 0; k < n; k++)
        sw_image_free(&imgs[k]);
    return ret;
}

void rp_html_embed(sw_rx_buf *h, const plotter *pl, const char *base, const char *caption)
{
    char path[1500];
    snprintf(path, sizeof path, "%s/%s.svg", pl->dir, base);
    const char *mime = "svg";
    sw_rx_buf raw = { 0 };
    if (sw_rx_read(&raw, path) != 0) {
        snprintf(path, sizeof path, "%s/%s.png", pl->dir, base);
        mime = "png";
        if (sw_rx_read(&raw, path) != 0)
            return;
    }
    if (!raw.n) {
        free(raw.s);
        return;
    }
    sw_rx_printf(h, "<figure>\n");
    if (!strcmp(mime, "svg")) {
        /* inline: drop the XML prolog and DOCTYPE before <svg */
        const char *start = strstr(raw.s, "<svg");
        if (start)
            sw_rx_put(h, start, strlen(start));
    } else {
        static const char b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        sw_rx_printf(h, "<img alt=\"");
        sw_rx_html(h, caption);
        sw_rx_printf(h, "\" src=\"data:image/png;base64,");
        const unsigned char *p = (const unsigned char *)raw.s;
        for (size_t i = 0; i < raw.n; i += 3) {
            unsigned v = (unsigned)p[i] << 16 | (i + 1 < raw.n ? (unsigned)p[i + 1] << 8 : 0) |
                         (i + 2 < raw.n ? p[i + 2] : 0);
            char q[4] = { b64[v >> 18 & 63], b64[v >> 12 & 63], i + 1 < raw.n ? b64[v >> 6 & 63] : '=',
                          i + 2 < raw.n ? b64[v & 63] : '=' };
            sw_rx_put(h, q, 4);
        }
        sw_rx_printf(h, "\">\n");
    }
    sw_rx_printf(h, "<figcaption>");
    sw_rx_html(h, caption);
    sw_rx_printf(h, "</figcaption>\n</figure>\n");
    free(raw.s);
}
