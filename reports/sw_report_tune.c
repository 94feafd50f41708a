/* Chunk tuning curves from result records (see sw_report_extra.h). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_record.h"
#include "sw_json.h"
#include "sw_report_extra.h"

enum { TC_MAXPTS = 64 };

typedef struct tc_point {
    int chunk, frames;
    double med, p25, p75;
    int chosen;    /* tune.chosen: the value tune decided on */
    int tuned;     /* config.chunk_source "tuned": a stored tuned value was used */
    int model;     /* the model default (tune.model_chunk or chunk_source "model") */
    int within;    /* tune.within_noise: not separable from the chosen one */
} tc_point;

typedef struct tc_curve {
    char *key;                 /* the configuration without the chunks (owned) */
    char dataset[256], variant[32], mode[16];
    int threads, steal;        /* steal: the axis is steal_chunk, else chunk */
    int model_chunk;           /* from tune records, or 0 */
    double confidence;         /* tune's, or NAN */
    tc_point pt[TC_MAXPTS];
    int n;
} tc_curve;

typedef struct tc_set {
    tc_curve *c;
    int n, cap;
} tc_set;

static int axis_of(const char *variant)
{
    if (!strcmp(variant, "old") || !strcmp(variant, "old-nosteal"))
        return 0;
    if (!strcmp(variant, "new") || !strcmp(variant, "new-noprofile") || !strcmp(variant, "new-serialpart"))
        return 1;
    return -1;
}

/* The curve a record belongs to: its configuration minus what a chunk
 * sweep changes (both chunks, where they came from, reps and warm-up: tune
 * gives each chunk its own sample count). Records of two hosts never share
 * a curve. */
static char *curve_key(json_t *rec, json_t *cfg)
{
    json_t *k = json_deep_copy(cfg);
    if (!k)
        return NULL;
    static const char *const drop[] = { "chunk", "steal_chunk", "chunk_source", "reps", "warmup", "oversubscribed" };
    for (size_t i = 0; i < sizeof drop / sizeof drop[0]; i++)
        json_object_del(k, drop[i]);
    json_t *host = json_object_get(rec, "host");
    if (json_is_object(host))
        json_object_set_new(k, "~host", json_pack("{s:s, s:s}", "name", sw_json_str(host, "hostname"), "cpu", sw_json_str(host, "cpu_model")));
    char *s = json_dumps(k, JSON_COMPACT | JSON_SORT_KEYS);
    json_decref(k);
    return s;
}

/* Adds a record to its curve; records that are not a chunk point are
 * ignored (the main report reads and warns about every line already). */
static int add_record(tc_set *s, json_t *j)
{
    if (strcmp(sw_json_str(j, "schema"), SW_RECORD_SCHEMA) || strcmp(sw_json_str(j, "kind"), "native") ||
        !strcmp(sw_json_str(j, "status"), "failed"))
        return 0;
    json_t *cfg = json_object_get(j, "config");
    int axis = axis_of(sw_json_str(cfg, "variant"));
    json_t *fm = json_object_get(json_object_get(j, "result"), "frame_ms");
    double med = sw_json_num(fm, "median");
    int chunk = (int)json_integer_value(json_object_get(cfg, axis == 1 ? "steal_chunk" : "chunk"));
    if (!json_is_object(cfg) || axis < 0 || !isfinite(med) || chunk < 1 || !*sw_json_str(cfg, "dataset"))
        return 0;
    char *key = curve_key(j, cfg);
    if (!key)
        return -1;
    int c;
    for (c = 0; c < s->n && strcmp(s->c[c].key, key); c++) {
    }
    if (c == s->n) {
        if (s->n == s->cap) {
            int ncap = s->cap ? 2 * s->cap : 16;
            tc_curve *nc = realloc(s->c, (size_t)ncap * sizeof *nc);
            if (!nc) {
                free(key);
                return -1;
            }
            s->c = nc;
            s->cap = ncap;
        }
        tc_curve *nc = &s->c[s->n++];
        memset(nc, 0, sizeof *nc);
        nc->key = key;
        key = NULL;
        snprintf(nc->dataset, sizeof nc->dataset, "%s", sw_json_str(cfg, "dataset"));
        snprintf(nc->variant, sizeof nc->variant, "%s", sw_json_str(cfg, "variant"));
        nc->threads = (int)json_integer_value(json_object_get(cfg, "threads"));
        nc->steal = axis;
        nc->confidence = NAN;
    }
    free(key);
    tc_curve *cv = &s->c[c];
    int k;
    for (k = 0; k < cv->n && cv->pt[k].chunk != chunk; k++) {
    }
    if (k == TC_MAXPTS)
        return 0;
    if (k == cv->n)
        cv->n++;
    tc_point *p = &cv->pt[k];   /* a later record of the same chunk wins */
    memset(p, 0, sizeof *p);
    p->chunk = chunk;
    p->med = med;
    p->p25 = sw_json_num(fm, "p25");
    p->p75 = sw_json_num(fm, "p75");
    p->frames = (int)json_integer_value(json_object_get(fm, "n"));
    const char *src = sw_json_str(cfg, "chunk_source");
    p->tuned = !strcmp(src, "tuned");
    p->model = !strcmp(src, "model");
    json_t *tune = json_object_get(j, "tune");
    if (json_is_object(tune)) {
        p->chosen = json_is_true(json_object_get(tune, "chosen"));
        p->within = json_is_true(json_object_get(tune, "within_noise"));
        int m = (int)json_integer_value(json_object_get(tune, "model_chunk"));
        if (m > 0)
            cv->model_chunk = m;
        double conf = sw_json_num(tune, "confidence");
        if (isfinite(conf))
            cv->confidence = conf;
        snprintf(cv->mode, sizeof cv->mode, "%s", sw_json_str(tune, "mode"));
    }
    return 0;
}

static int read_file(tc_set *s, const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;   /* the records reader reports it */
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int rc = 0;
    while (rc == 0 && (len = getline(&line, &cap, f)) > 0) {
        json_t *j = json_loadb(line, (size_t)len, 0, NULL);
        if (j)
            rc = add_record(s, j);
        json_decref(j);
    }
    free(line);
    fclose(f);
    return rc;
}

static int cmp_point(const void *a, const void *b)
{
    return ((const tc_point *)a)->chunk - ((const tc_point *)b)->chunk;
}

static void fmt_ms(char *out, size_t n, double v)
{
    if (isfinite(v))
        snprintf(out, n, "%.3f", v);
    else
        snprintf(out, n, "n/a");
}

static void marks(char *out, size_t n, const tc_curve *cv, const tc_point *p, int fastest)
{
    out[0] = '\0';
    size_t l = 0;
    const char *m[5] = { p->chosen ? "chosen by tune" : NULL, p->tuned ? "tuned value used" : NULL,
                         (p->model || p->chunk == cv->model_chunk) ? "model default" : NULL,
                         fastest ? "fastest" : NULL, p->within && !p->chosen ? "within noise of chosen" : NULL };
    for (int i = 0; i < 5; i++)
        if (m[i] && l + 1 < n)
            l += (size_t)snprintf(out + l, n - l, "%s%s", l ? ", " : "", m[i]);
}

static int emit_curve(sw_rx_ctx *cx, tc_curve *cv, int index, int same, sw_rx_table *csv)
{
    qsort(cv->pt, (size_t)cv->n, sizeof cv->pt[0], cmp_point);
    int best = 0, nchosen = 0, nmodel = 0;
    for (int k = 1; k < cv->n; k++)
        if (cv->pt[k].med < cv->pt[best].med)
            best = k;
    const char *axis = cv->steal ? "steal chunk" : "task chunk";
    sw_rx_table t;
    if (sw_rx_table_init(&t, cv->n + 1, 6, 1u << 5))
        return -1;
    const char *head[6] = { axis, "median ms", "p25–p75 ms", "frames", "× fastest", "" };
    for (int c = 0; c < 6; c++)
        sw_rx_table_set(&t, 0, c, "%s", head[c]);
    sw_rx_buf dat = { 0 };
    sw_rx_printf(&dat, "# %s median_ms p25_ms p75_ms chosen model fastest\n", cv->steal ? "steal_chunk" : "chunk");
    int chosen_chunk = 0;
    for (int k = 0; k < cv->n; k++) {
        const tc_point *p = &cv->pt[k];
        char mk[160], a[32], b[32], c[32];
        marks(mk, sizeof mk, cv, p, k == best);
        fmt_ms(a, sizeof a, p->med);
        fmt_ms(b, sizeof b, p->p25);
        fmt_ms(c, sizeof c, p->p75);
        double ratio = p->med / cv->pt[best].med;
        sw_rx_table_set(&t, k + 1, 0, "%d", p->chunk);
        sw_rx_table_set(&t, k + 1, 1, "%s", a);
        sw_rx_table_set(&t, k + 1, 2, "%s–%s", b, c);
        sw_rx_table_set(&t, k + 1, 3, "%d", p->frames);
        sw_rx_table_set(&t, k + 1, 4, "%.3f", ratio);
        sw_rx_table_set(&t, k + 1, 5, "%s", mk);
        int is_model = p->model || p->chunk == cv->model_chunk, is_chosen = p->chosen || p->tuned;
        nchosen += is_chosen;
        nmodel += is_model;
        if (is_chosen)
            chosen_chunk = p->chunk;
        /* a missing quartile draws no bar rather than a wrong one */
        sw_rx_printf(&dat, "%d %.6f %.6f %.6f %d %d %d\n", p->chunk, p->med, isfinite(p->p25) ? p->p25 : p->med,
                     isfinite(p->p75) ? p->p75 : p->med, is_chosen, is_model, k == best);
        sw_rx_table_append(csv);   /* the point's raw numbers */
        sw_rx_table_next(csv, "%s", cv->dataset);
        sw_rx_table_next(csv, "%s", cv->variant);
        sw_rx_table_next(csv, "%d", cv->threads);
        sw_rx_table_next(csv, "%s", cv->steal ? "steal_chunk" : "chunk");
        sw_rx_table_next(csv, "%d", p->chunk);
        sw_rx_table_next(csv, "%.6f", p->med);
        sw_rx_table_next(csv, "%.6f", p->p25);
        sw_rx_table_next(csv, "%.6f", p->p75);
        sw_rx_table_next(csv, "%d", p->frames);
        sw_rx_table_next(csv, "%.4f", ratio);
        sw_rx_table_next(csv, "%s", mk);
        sw_rx_table_next(csv, "%s", cv->mode[0] ? cv->mode : "records");
        sw_rx_table_next(csv, "%d", index);
    }
    char title[600], note[800];
    snprintf(title, sizeof title, "Chunk tuning, %s, %s, P=%d%s: %s → median ms/frame", cv->dataset, cv->variant,
             cv->threads, same ? " (another configuration)" : "", axis);
    size_t nl = (size_t)snprintf(note, sizeof note, "%d chunk sizes from %s. ", cv->n,
                                 !strcmp(cv->mode, "sweep")    ? "a tune --chunks sweep"
                                 : !strcmp(cv->mode, "search") ? "a tune search"
                                                               : "result records (e.g. a chunk matrix)");
    if (chosen_chunk && isfinite(cv->confidence))
        nl += (size_t)snprintf(note + nl, sizeof note - nl, "tune chose %d (confidence %.2f); ", chosen_chunk,
                               cv->confidence);
    snprintf(note + nl, sizeof note - nl,
             "fastest median: %d. Spread: the interquartile range of the per-frame times; × fastest: median over "
             "the fastest median.",
             cv->pt[best].chunk);
    sw_rx_emit(cx, title, &t, note);
    sw_rx_table_free(&t);
    int rc = 0;
    if (cx->xo->plot_dir) {
        char base[64], datp[1400], vars[2600], ds[300], gtitle[600];
        snprintf(base, sizeof base, "chunks-%d", index);
        snprintf(datp, sizeof datp, "%s/%s.dat", cx->xo->plot_dir, base);
        sw_error werr = { { 0 }, 0 };
        if (sw_rx_write(datp, &dat, &werr) == 0) {
            sw_rx_gp_clean(ds, sizeof ds, cv->dataset);
            snprintf(gtitle, sizeof gtitle, "%s, %s, P=%d: %s sweep", ds, cv->variant, cv->threads, axis);
            snprintf(vars, sizeof vars,
                     "datafile='%s'; plottitle='%s'; xname='%s (rows)'; nchosen=%d; nmodel=%d; "
                     "chosenname='%s'; xmin=%d; xmax=%d",
                     datp, gtitle, axis, nchosen, nmodel, cv->mode[0] ? "chosen by tune" : "tuned value used",
                     cv->pt[0].chunk, cv->pt[cv->n - 1].chunk);
            sw_rx_plot(cx, "chunks.gp", vars, base, title);
        } else {
            rc = -1;
        }
    }
    free(dat.s);
    return rc;
}

int sw_report_tune_section(sw_rx_ctx *cx, const char *const *inputs, int n, int *curves, sw_error *err)
{
    tc_set s = { 0 };
    int rc = 0;
    *curves = 0;
    for (int i = 0; i < n && rc == 0; i++)
        if (!sw_report_accuracy_detect(inputs[i]))
            rc = read_file(&s, inputs[i]);
    if (rc != 0) {
        rc = sw_error_set(err, "out of memory reading chunk records");
        goto out;
    }
    int any = 0;
    for (int c = 0; c < s.n; c++)
        any += s.c[c].n >= 2;
    if (!any)
        goto out;
    sw_rx_printf(&cx->md, "## Chunk tuning curves\n\n");
    sw_rx_printf(&cx->html, "<h2>Chunk tuning curves</h2>\n");
    sw_rx_printf(&cx->term, "\nChunk tuning curves\n");
    sw_rx_table csv = { 0 };
    if (sw_rx_table_init_head(&csv, "dataset,variant,threads,axis,chunk,median_ms,p25_ms,p75_ms,frames,"
                              "ratio_to_fastest,marks,source,curve", 0) != 0)
        rc = sw_error_set(err, "out of memory");
    for (int c = 0; c < s.n && rc == 0; c++) {
        if (s.c[c].n < 2)
            continue;
        int same = 0;
        for (int d = 0; d < c; d++)
            same |= s.c[d].n >= 2 && s.c[d].threads == s.c[c].threads && !strcmp(s.c[d].dataset, s.c[c].dataset) &&
                    !strcmp(s.c[d].variant, s.c[c].variant);
        if (emit_curve(cx, &s.c[c], *curves, same, &csv) != 0)
            rc = sw_error_set(err, "cannot write the data of chunk curve %d under '%s'", *curves, cx->xo->plot_dir);
        (*curves)++;
    }
    if (rc == 0) {
        char path[1400];
        snprintf(path, sizeof path, "%s/chunks.csv", cx->xo->out_dir);
        rc = sw_rx_write_csv(path, &csv, err);
    }
    sw_rx_table_free(&csv);
out:
    for (int c = 0; c < s.n; c++)
        free(s.c[c].key);
    free(s.c);
    return rc;
}
