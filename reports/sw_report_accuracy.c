/* Error-vs-time Pareto plots from `shearbench accuracy --json` files (see
 * sw_report_extra.h). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_json.h"
#include "sw_report_extra.h"

int sw_report_accuracy_detect(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    /* the first value only: a results file is JSON Lines, and its first
     * record is enough to tell it apart */
    json_t *j = json_loadf(f, JSON_DISABLE_EOF_CHECK, NULL);
    fclose(f);
    int yes = json_is_object(j) && !strcmp(json_string_value(json_object_get(j, "kind")) ? json_string_value(json_object_get(j, "kind")) : "", "accuracy");
    json_decref(j);
    return yes;
}

int sw_report_accuracy_inputs(const char *const *inputs, int n)
{
    int k = 0;
    for (int i = 0; i < n; i++)
        k += sw_report_accuracy_detect(inputs[i]);
    return k;
}

int sw_report_pareto(const double *ms, const double *err, int n, int *on_front)
{
    int size = 0;
    for (int i = 0; i < n; i++) {
        on_front[i] = isfinite(ms[i]) && isfinite(err[i]);
        for (int j = 0; j < n && on_front[i]; j++) {
            if (j == i || !isfinite(ms[j]) || !isfinite(err[j]))
                continue;
            if (ms[j] <= ms[i] && err[j] <= err[i] && (ms[j] < ms[i] || err[j] < err[i]))
                on_front[i] = 0;
        }
        size += on_front[i];
    }
    return size;
}

typedef struct ac_row {
    char config[256], kind[32], label[64];
    double ms, rmse, psnr, max_abs, frac, imbalance, profile_ms, every;
    int threads, front;
} ac_row;

/* A short point label for the plot: the accuracy command's configuration
 * names with their fixed words dropped ("shear-warp max-ray 0.95 min-voxel
 * 0.05" -> "sw 0.95/0.05"); any other name is kept as it is. */
static void short_label(char *out, size_t n, const char *config)
{
    static const char *const from[] = { "shear-warp ", "raycast step ", "volpack ", " (reference)", "max-ray ",
                                        " min-voxel ", " (8-bit)", "profile every ", " deg" };
    static const char *const to[] = { "sw ", "rc ", "vp ", " ref", "", "/", "", "", "°" };
    char a[256], b[256];
    snprintf(a, sizeof a, "%s", config);
    for (size_t r = 0; r < sizeof from / sizeof from[0]; r++) {
        char *p = strstr(a, from[r]);
        if (!p)
            continue;
        snprintf(b, sizeof b, "%.*s%s%s", (int)(p - a), a, to[r], p + strlen(from[r]));
        snprintf(a, sizeof a, "%s", b);
    }
    sw_rx_gp_clean(out, n, a);
}

static void fmt_g(char *out, size_t n, double v, int prec, const char *unit)
{
    if (isfinite(v))
        snprintf(out, n, "%.*f%s", prec, v, unit);
    else
        snprintf(out, n, "n/a");
}

static int load(const char *path, json_t **root, ac_row **rows, int *nrows, sw_error *err)
{
    json_error_t je;
    *rows = NULL;
    *nrows = 0;
    *root = json_load_file(path, 0, &je);
    if (!*root)
        return sw_error_set(err, "accuracy file '%s':%d: %s", path, je.line, je.text);
    json_t *ra = json_object_get(*root, "rows");
    if (!json_is_array(ra))
        return sw_error_set(err, "accuracy file '%s': no \"rows\" array", path);
    size_t n = json_array_size(ra);
    if (n == 0)
        return sw_error_set(err, "accuracy file '%s': \"rows\" is empty", path);
    ac_row *r = calloc(n, sizeof *r);
    if (!r)
        return sw_error_set(err, "out of memory reading '%s'", path);
    *rows = r;
    for (size_t i = 0; i < n; i++) {
        json_t *o = json_array_get(ra, i);
        if (!json_is_object(o) || !json_is_string(json_object_get(o, "config")))
            return sw_error_set(err, "accuracy file '%s': rows[%zu]: not an object with a \"config\" string", path, i);
        snprintf(r[i].config, sizeof r[i].config, "%s", sw_json_str(o, "config"));
        snprintf(r[i].kind, sizeof r[i].kind, "%s", *sw_json_str(o, "kind") ? sw_json_str(o, "kind") : "other");
        /* a row the command could not time or compare keeps its place in
         * the table, shown n/a, and stays off the plot */
        r[i].ms = sw_json_num(o, "ms_per_frame");
        r[i].rmse = sw_json_num(o, "rmse");
        if (r[i].ms <= 0)
            r[i].ms = NAN;
        if (r[i].rmse < 0)
            r[i].rmse = NAN;
        r[i].psnr = sw_json_num(o, "psnr_db");
        r[i].max_abs = sw_json_num(o, "max_abs");
        r[i].frac = sw_json_num(o, "frac_over_visible");
        r[i].imbalance = sw_json_num(o, "load_imbalance");
        r[i].profile_ms = sw_json_num(o, "profile_ms_per_frame");
        r[i].every = sw_json_num(o, "profile_every_deg");
        r[i].threads = (int)json_integer_value(json_object_get(o, "threads"));
        short_label(r[i].label, sizeof r[i].label, r[i].config);
    }
    *nrows = (int)n;
    return 0;
}

static int cmp_ms(const void *a, const void *b)
{
    const ac_row *x = *(const ac_row *const *)a, *y = *(const ac_row *const *)b;
    return x->ms < y->ms ? -1 : x->ms > y->ms ? 1 : (x->rmse > y->rmse) - (x->rmse < y->rmse);
}

/* A row's kind as a gnuplot word (cleaned, spaces as '-') in kc, and its
 * index among the nk kinds seen (nk: not among them). */
static int kind_index(char (*kinds)[32], int nk, const char *kind, char *kc, size_t n)
{
    sw_rx_gp_clean(kc, n, kind);
    for (char *p = kc; *p; p++)
        if (*p == ' ')
            *p = '-';
    int k;
    for (k = 0; k < nk && strcmp(kinds[k], kc); k++) {
    }
    return k;
}

static int one_file(sw_rx_ctx *cx, const char *path, int index, sw_rx_table *csv, sw_error *err)
{
    json_t *root;
    ac_row *r;
    int n;
    int rc = load(path, &root, &r, &n, err);
    double *ms = NULL, *e = NULL;
    int *front = NULL;
    const ac_row **order = NULL;
    sw_rx_buf dat = { 0 };
    sw_rx_table t = { 0 };
    if (rc)
        goto out;
    ms = malloc((size_t)n * sizeof *ms);
    e = malloc((size_t)n * sizeof *e);
    front = malloc((size_t)n * sizeof *front);
    order = malloc((size_t)n * sizeof *order);
    if (!ms || !e || !front || !order || sw_rx_table_init(&t, n + 1, 9, 1u << 1 | 1u << 2 | 1u << 8)) {
        rc = sw_error_set(err, "out of memory");
        goto out;
    }
    for (int i = 0; i < n; i++) {
        ms[i] = r[i].ms;
        e[i] = r[i].rmse;
    }
    int nfront = sw_report_pareto(ms, e, n, front);
    const char *ds = sw_json_str(root, "dataset");
    char views[512] = "";
    size_t vi;
    json_t *v;
    json_array_foreach(json_object_get(root, "views"), vi, v) {
        size_t l = strlen(views);
        if (json_is_string(v) && l + 4 < sizeof views)
            snprintf(views + l, sizeof views - l, "%s%s", l ? "; " : "", json_string_value(v));
    }
    const char *head[9] = { "#", "configuration", "kind", "ms/frame", "RMSE", "PSNR dB", "max abs", "over visible",
                            "Pareto" };
    for (int c = 0; c < 9; c++)
        sw_rx_table_set(&t, 0, c, "%s", head[c]);
    double minpos = INFINITY;
    int plotted = 0;
    for (int i = 0; i < n; i++) {
        r[i].front = front[i];
        char a[32], b[32], c[32], d[32], f[32];
        fmt_g(a, sizeof a, r[i].ms, 3, "");
        fmt_g(b, sizeof b, r[i].rmse, 6, "");
        fmt_g(c, sizeof c, r[i].psnr, 2, "");
        fmt_g(d, sizeof d, r[i].max_abs, 5, "");
        fmt_g(f, sizeof f, 100 * r[i].frac, 3, "%");
        sw_rx_table_set(&t, i + 1, 0, "%d", i + 1);
        sw_rx_table_set(&t, i + 1, 1, "%s", r[i].config);
        sw_rx_table_set(&t, i + 1, 2, "%s", r[i].kind);
        sw_rx_table_set(&t, i + 1, 3, "%s", a);
        sw_rx_table_set(&t, i + 1, 4, "%s", b);
        sw_rx_table_set(&t, i + 1, 5, "%s", isfinite(r[i].psnr) || !(r[i].rmse == 0) ? c : "∞");
        sw_rx_table_set(&t, i + 1, 6, "%s", d);
        sw_rx_table_set(&t, i + 1, 7, "%s", f);
        sw_rx_table_set(&t, i + 1, 8, "%s", front[i] ? "front" : isfinite(ms[i]) && isfinite(e[i]) ? "" : "n/a");
        if (r[i].rmse > 0 && r[i].rmse < minpos)
            minpos = r[i].rmse;
        plotted += isfinite(ms[i]) && isfinite(e[i]);
        sw_rx_table_append(csv);   /* the row's raw numbers; empty where the page says n/a */
        sw_rx_table_next(csv, "%s", path);
        sw_rx_table_next(csv, "%s", ds);
        sw_rx_table_next(csv, "%d", i + 1);
        sw_rx_table_next(csv, "%s", r[i].config);
        sw_rx_table_next(csv, "%s", r[i].kind);
        const double raw[5] = { r[i].ms, r[i].rmse, r[i].psnr, r[i].max_abs, r[i].frac };
        for (int q = 0; q < 5; q++)
            if (isfinite(raw[q]))
                sw_rx_table_next(csv, "%.8g", raw[q]);
            else
                sw_rx_table_next(csv, "%s", "");
        if (r[i].threads > 0) {
            sw_rx_table_next(csv, "%d", r[i].threads);
            sw_rx_table_next(csv, "%g", r[i].every);
            sw_rx_table_next(csv, "%.4f", r[i].imbalance);
            sw_rx_table_next(csv, "%.4f", r[i].profile_ms);
        } else {
            for (int q = 0; q < 4; q++)
                sw_rx_table_next(csv, "%s", "");
        }
        sw_rx_table_next(csv, "%s", front[i] ? "yes" : "no");
    }
    /* zero error (the reference itself) has no place on a log axis: it is
     * drawn a factor 4 below the smallest non-zero error, and said so */
    double floor_v = isfinite(minpos) ? minpos / 4 : 1e-6;
    int zeros = 0;
    for (int i = 0; i < n; i++)
        zeros += r[i].rmse == 0 && isfinite(r[i].ms);
    char title[700], note[900];
    snprintf(title, sizeof title, "Accuracy vs time, %s (views %s): RMSE against ms/frame", *ds ? ds : path,
             views[0] ? views : "?");
    snprintf(note, sizeof note,
             "%d configurations from %s; reference: %s. Pareto front: the %d configuration%s no other is both at "
             "least as fast and at least as accurate as (and better in one). %s",
             n, path, *sw_json_str(root, "reference") ? sw_json_str(root, "reference") : "unstated", nfront, nfront == 1 ? "" : "s",
             plotted < n ? "n/a: the file has no finite time or error for that row; it is left off the front." : "");
    sw_rx_emit(cx, title, &t, note);
    if (cx->xo->plot_dir && plotted > 0) {
        /* kinds in order of appearance: one colour each */
        char kinds[16][32];
        int nk = 0;
        for (int i = 0; i < n; i++) {
            char kc[32];
            int k = kind_index(kinds, nk, r[i].kind, kc, sizeof kc);
            if (k == nk && nk < 16)
                snprintf(kinds[nk++], sizeof kinds[0], "%s", kc);
        }
        char kindnames[600] = "";
        for (int k = 0; k < nk; k++)
            snprintf(kindnames + strlen(kindnames), sizeof kindnames - strlen(kindnames), "%s%s", k ? " " : "",
                     kinds[k]);
        sw_rx_printf(&dat, "# ms rmse(plotted) kind front label row\n");
        for (int i = 0; i < n; i++) {
            if (!isfinite(ms[i]) || !isfinite(e[i]))
                continue;
            char kc[32];
            int k = kind_index(kinds, nk, r[i].kind, kc, sizeof kc);
            sw_rx_printf(&dat, "%.6g %.6g %d %d \"%s\" %d\n", ms[i], e[i] > 0 ? e[i] : floor_v, k, front[i], r[i].label,
                         i + 1);
        }
        /* the front, fastest first, as its own block for the staircase */
        int nf = 0;
        for (int i = 0; i < n; i++)
            if (front[i])
                order[nf++] = &r[i];
        qsort(order, (size_t)nf, sizeof *order, cmp_ms);
        sw_rx_printf(&dat, "\n\n# Pareto front, by time\n");
        for (int i = 0; i < nf; i++)
            sw_rx_printf(&dat, "%.6g %.6g\n", order[i]->ms, order[i]->rmse > 0 ? order[i]->rmse : floor_v);
        char base[64], datp[1400], vars[4000], dsc[300], gtitle[1000], vwc[520];
        snprintf(base, sizeof base, "pareto-%d", index);
        snprintf(datp, sizeof datp, "%s/%s.dat", cx->xo->plot_dir, base);
        if (sw_rx_write(datp, &dat, err) != 0) {
            rc = -1;
            goto out;
        }
        sw_rx_gp_clean(dsc, sizeof dsc, *ds ? ds : path);
        sw_rx_gp_clean(vwc, sizeof vwc, views);
        snprintf(gtitle, sizeof gtitle, "Error vs time, %s, views %s%s", dsc, vwc,
                 zeros ? " (error 0 drawn at the bottom)" : "");
        snprintf(vars, sizeof vars, "datafile='%s'; plottitle='%s'; nkinds=%d; kindnames='%s'; zerolevel=%.6g; zeros=%d",
                 datp, gtitle, nk, kindnames, floor_v, zeros);
        sw_rx_plot(cx, "pareto.gp", vars, base, title);
    }
out:
    free(dat.s);
    sw_rx_table_free(&t);
    free(order);
    free(front);
    free(e);
    free(ms);
    free(r);
    json_decref(root);
    return rc;
}

int sw_report_accuracy_section(sw_rx_ctx *cx, const char *const *inputs, int n, int *files, sw_error *err)
{
    *files = 0;
    sw_rx_table csv = { 0 };
    int rc = 0;
    for (int i = 0; i < n && rc == 0; i++) {
        if (!sw_report_accuracy_detect(inputs[i]))
            continue;
        if (*files == 0) {
            sw_rx_printf(&cx->md, "## Accuracy against time\n\n");
            sw_rx_printf(&cx->html, "<h2>Accuracy against time</h2>\n");
            sw_rx_printf(&cx->term, "\nAccuracy against time\n");
            if (sw_rx_table_init_head(&csv, "file,dataset,row,config,kind,ms_per_frame,rmse,psnr_db,max_abs,"
                                      "frac_over_visible,threads,profile_every_deg,load_imbalance,"
                                      "profile_ms_per_frame,pareto", 0) != 0)
                rc = sw_error_set(err, "out of memory");
        }
        if (rc == 0)
            rc = one_file(cx, inputs[i], *files, &csv, err);
        (*files)++;
    }
    if (rc == 0 && *files) {
        char path[1400];
        snprintf(path, sizeof path, "%s/accuracy.csv", cx->xo->out_dir);
        rc = sw_rx_write_csv(path, &csv, err);
    }
    sw_rx_table_free(&csv);
    return rc;
}
