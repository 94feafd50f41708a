/*
 * shearbench accuracy: what each approximation buys and costs. One row per
 * configuration (reference ray caster at coarser steps, shear-warp at each
 * early-termination threshold and minimum voxel opacity, VolPack, the new
 * parallel variant at each profile interval): ms/frame against the error
 * vs the ground truth (the ray caster at step 0.25 with min voxel opacity
 * 0, kernels/sw_raycast.h).
 *
 * Also the effects benchmark (`--effects`, make bench-effects) and an image
 * difference with a bound (`--diff`, make check-fp).
 */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_commands.h"
#include "sw_compare.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_opts.h"
#include "sw_raycast.h"
#include "sw_render.h"
#include "sw_run.h"
#include "sw_stats.h"
#include "sw_variants.h"

#define ACC_MAX_VIEWS 16
#define ACC_VISIBLE (2.0 / 255.0)
#define ACC_REF_STEP 0.25

typedef struct acc_row {
    char kind[16];             /* raycast | shear-warp | volpack | new */
    char config[96];
    double ms;                 /* median ms/frame */
    double rmse, psnr, max_abs, frac_over;
    int has_error;
    /* new variant only */
    int threads;
    double profile_every, imbalance, profile_ms, profile_pct;
} acc_row;

typedef struct acc_ctx {
    sw_opts o;
    sw_volume vol;
    int nviews;
    sw_view views[ACC_MAX_VIEWS];
    char view_specs[ACC_MAX_VIEWS][64];
    sw_image ref[ACC_MAX_VIEWS];
    acc_row *rows;
    int nrows, cap;
    int no_volpack;
} acc_ctx;

static acc_row *add_row(acc_ctx *c, sw_error *err)
{
    if (c->nrows == c->cap) {
        int nc = c->cap ? 2 * c->cap : 32;
        acc_row *nr = realloc(c->rows, (size_t)nc * sizeof *nr);
        if (!nr) {
            sw_error_set(err, "out of memory for the table");
            return NULL;
        }
        c->rows = nr;
        c->cap = nc;
    }
    acc_row *r = &c->rows[c->nrows++];
    memset(r, 0, sizeof *r);
    return r;
}

/* Error of the image of view i (squared error summed for the aggregate). */
typedef struct err_acc {
    double sse, max_abs, over;
    int n;
} err_acc;

static int err_add(const acc_ctx *c, int i, const float *rgba, err_acc *e, sw_error *err)
{
    sw_image img = { c->ref[i].width, c->ref[i].height, (float *)rgba };
    sw_image_diff d;
    if (sw_image_compare(&c->ref[i], &img, ACC_VISIBLE, &d, err) != 0)
        return sw_error_prefix(err, "view %s", c->view_specs[i]);
    e->sse += d.rmse * d.rmse;
    e->max_abs = fmax(e->max_abs, d.max_abs);
    e->over += d.frac_over;
    e->n++;
    return 0;
}

static void err_finish(const err_acc *e, acc_row *r)
{
    r->has_error = e->n > 0;
    if (!e->n)
        return;
    r->rmse = sqrt(e->sse / e->n);
    r->psnr = r->rmse > 0 ? 20.0 * log10(1.0 / r->rmse) : INFINITY;
    r->max_abs = e->max_abs;
    r->frac_over = e->over / e->n;
}

static int rows_raycast(acc_ctx *c, sw_error *err)
{
    sw_render_opts ro = c->o.render;
    ro.min_voxel_opacity = 0;
    sw_raycast rc;
    if (sw_raycast_init(&rc, &c->vol, &ro, err) != 0)
        return -1;
    const size_t npx = (size_t)ro.image_w * (size_t)ro.image_h * 4;
    float *buf = sw_malloc(npx, sizeof(float), err);
    double *t = sw_malloc((size_t)c->nviews, sizeof(double), err);
    int rc_ = -1;
    if (!buf || !t)
        goto out;
    /* the reference first (its own row: error 0 by definition) */
    static const double steps[] = { ACC_REF_STEP, 1.0, 0.5 };
    for (size_t s = 0; s < SW_ARRAY_LEN(steps); s++) {
        err_acc e = { 0, 0, 0, 0 };
        for (int i = 0; i < c->nviews; i++) {
            float *dst = s == 0 ? c->ref[i].rgba : buf;
            uint64_t t0 = sw_now_ns();
            if (sw_raycast_render(&rc, &c->views[i], steps[s], dst, err) != 0)
                goto out;
            t[i] = (sw_now_ns() - t0) / 1e6;
            if (s > 0 && err_add(c, i, buf, &e, err) != 0)
                goto out;
        }
        acc_row *r = add_row(c, err);
        if (!r)
            goto out;
        snprintf(r->kind, sizeof r->kind, "raycast");
        snprintf(r->config, sizeof r->config, "raycast step %g%s", steps[s], s == 0 ? " (reference)" : "");
        r->ms = sw_median(t, c->nviews);
        if (s == 0) {
            r->has_error = 1;
            r->psnr = INFINITY;
        } else
            err_finish(&e, r);
    }
    rc_ = 0;
out:
    sw_free(buf);
    sw_free(t);
    sw_raycast_free(&rc);
    return rc_;
}

/* Times `reps` renders of every view (after one warm-up each) and measures
 * the last one's error. */
static int time_serial(acc_ctx *c, sw_renderer *r, sw_scratch *s, acc_row *row, sw_error *err)
{
    const int reps = c->o.reps;
    double *t = sw_malloc((size_t)c->nviews * (size_t)reps, sizeof(double), err);
    if (!t)
        return -1;
    err_acc e = { 0, 0, 0, 0 };
    int n = 0;
    for (int i = 0; i < c->nviews; i++) {
        for (int k = -1; k < reps; k++) {
            uint64_t t0 = sw_now_ns();
            if (sw_render_begin_frame(r, &c->views[i], err) != 0) {
                sw_free(t);
                return -1;
            }
            sw_render_frame_serial(r, s);
            if (k >= 0)
                t[n++] = (sw_now_ns() - t0) / 1e6;
        }
        if (err_add(c, i, r->final, &e, err) != 0) {
            sw_free(t);
            return -1;
        }
    }
    row->ms = sw_median(t, n);
    err_finish(&e, row);
    sw_free(t);
    return 0;
}

static int rows_shearwarp(acc_ctx *c, sw_error *err)
{
    static const double minops[] = { 0.0, 0.05, 0.1 };
    static const double maxops[] = { 1.0, 0.99, 0.95, 0.9 };
    for (size_t a = 0; a < SW_ARRAY_LEN(minops); a++) {
        sw_render_opts ro = c->o.render;
        ro.min_voxel_opacity = minops[a];
        sw_renderer r;
        sw_scratch s;
        if (sw_renderer_init(&r, &c->vol, &ro, err) != 0)
            return -1;
        if (sw_scratch_init(&s, &r, err) != 0) {
            sw_renderer_free(&r);
            return -1;
        }
        int rc = 0;
        for (size_t b = 0; b < SW_ARRAY_LEN(maxops) && !rc; b++) {
            /* the compositor reads the threshold from r.opts every frame */
            r.opts.max_ray_opacity = maxops[b];
            acc_row *row = add_row(c, err);
            if (!row) {
                rc = -1;
                break;
            }
            snprintf(row->kind, sizeof row->kind, "shear-warp");
            snprintf(row->config, sizeof row->config, "shear-warp max-ray %.2f min-voxel %.2f", maxops[b], minops[a]);
            rc = time_serial(c, &r, &s, row, err);
        }
        sw_scratch_free(&s);
        sw_renderer_free(&r);
        if (rc)
            return -1;
    }
    return 0;
}

static int rows_volpack(acc_ctx *c, sw_error *err)
{
    const sw_render_opts *ro = &c->o.render;
    if (c->no_volpack || ro->rgb || ro->nlights > 1 || !ro->shading)
        return 0;   /* VolPack's example set-up is grey, one light, shaded */
    sw_compare_vp *vp = sw_compare_vp_new(&c->vol, ro, err);
    if (!vp)
        return -1;
    sw_image img = SW_IMAGE_INIT;
    const int reps = c->o.reps;
    double *t = sw_malloc((size_t)c->nviews * (size_t)reps, sizeof(double), err);
    int rc = -1, n = 0;
    err_acc e = { 0, 0, 0, 0 };
    if (!t || sw_image_alloc(&img, ro->image_w, ro->image_h, err) != 0)
        goto out;
    for (int i = 0; i < c->nviews; i++) {
        for (int k = -1; k < reps; k++) {
            uint64_t t0 = sw_now_ns();
            if (sw_compare_vp_render(vp, &c->views[i], NULL, err) != 0)
                goto out;
            if (k >= 0)
                t[n++] = (sw_now_ns() - t0) / 1e6;
        }
        if (sw_compare_vp_render(vp, &c->views[i], &img, err) != 0 || err_add(c, i, img.rgba, &e, err) != 0)
            goto out;
    }
    acc_row *row = add_row(c, err);
    if (!row)
        goto out;
    snprintf(row->kind, sizeof row->kind, "volpack");
    snprintf(row->config, sizeof row->config, "volpack max-ray %.2f min-voxel %.2f (8-bit)",
             ro->max_ray_opacity, ro->min_voxel_opacity);
    row->ms = sw_median(t, n);
    err_finish(&e, row);
    rc = 0;
out:
    sw_free(t);
    sw_image_free(&img);
    sw_compare_vp_free(vp);
    return rc;
}

static int rows_new(acc_ctx *c, sw_error *err)
{
    static const double every[] = { 1, 5, 15, 45 };
    const int P = 2;
    sw_renderer r;
    if (sw_renderer_init(&r, &c->vol, &c->o.render, err) != 0)
        return -1;
    int rc = 0;
    for (size_t i = 0; i < SW_ARRAY_LEN(every) && !rc; i++) {
        sw_opts o = c->o;
        snprintf(o.variant, sizeof o.variant, "new");
        o.threads = P;
        o.profile_every = every[i];
        o.view = c->views[0];
        sw_variant_config vc;
        sw_engine *e = NULL;
        sw_run_result res;
        memset(&res, 0, sizeof res);
        if (sw_variant_config_from_opts(&vc, &o, err) != 0 || !(e = sw_engine_create(&r, &vc, err)) ||
            sw_run_measure(e, &o, &res, NULL, NULL, err) != 0) {
            sw_engine_destroy(e);
            rc = -1;
            break;
        }
        acc_row *row = add_row(c, err);
        if (!row) {
            rc = -1;
        } else {
            snprintf(row->kind, sizeof row->kind, "new");
            snprintf(row->config, sizeof row->config, "new P=%d profile every %g deg", P, every[i]);
            row->ms = res.median_ms;
            row->threads = P;
            row->profile_every = every[i];
            double mx = 0, sum = 0;
            for (int t = 0; t < res.threads; t++) {
                double v = res.thread[t].phase_s[SW_PH_COMPOSITE];
                mx = fmax(mx, v);
                sum += v;
            }
            row->imbalance = sum > 0 ? mx / (sum / res.threads) : 1.0;
            row->profile_ms = res.profile_ms_total / (res.frames * res.reps);
            /* thread time: profile + partition summed over threads, against P frames' worth */
            row->profile_pct = res.mean_ms > 0 ? 100.0 * row->profile_ms / (P * res.mean_ms) : 0;
            /* the images: bit-identical to serial by design, measured anyway */
            err_acc ea = { 0, 0, 0, 0 };
            for (int v = 0; v < c->nviews && !rc; v++)
                if (sw_engine_render(e, &c->views[v], err) != 0 || err_add(c, v, r.final, &ea, err) != 0)
                    rc = -1;
            err_finish(&ea, row);
        }
        sw_run_result_free(&res);
        sw_engine_destroy(e);
    }
    sw_renderer_free(&r);
    return rc;
}

static void fmt_db(char *b, size_t n, double v)
{
    if (isinf(v))
        snprintf(b, n, "inf");
    else
        snprintf(b, n, "%.2f", v);
}

static void print_table(const acc_ctx *c)
{
    printf("%-44s %10s %10s %8s %9s %8s %10s %18s\n", "configuration", "ms/frame", "RMSE", "PSNR dB",
           "max abs", ">2/255", "imbalance", "profile thread-ms");
    for (int i = 0; i < c->nrows; i++) {
        const acc_row *r = &c->rows[i];
        char psnr[32], imb[32] = "-", prof[48] = "-";
        fmt_db(psnr, sizeof psnr, r->psnr);
        if (!strcmp(r->kind, "new")) {
            snprintf(imb, sizeof imb, "%.3f", r->imbalance);
            snprintf(prof, sizeof prof, "%.3f (%.1f%%)", r->profile_ms, r->profile_pct);
        }
        printf("%-44s %10.3f %10.6f %8s %9.5f %7.3f%% %10s %18s\n", r->config, r->ms, r->rmse, psnr,
               r->max_abs, 100.0 * r->frac_over, imb, prof);
    }
}

static json_t *num_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

/* FILE (JSON rows) and FILE.gp next to it: a gnuplot script holding the
 * same rows inline that draws the error-vs-time Pareto plot. */
static int write_json(const acc_ctx *c, const char *path, sw_error *err)
{
    json_t *root = json_object(), *rows = json_array(), *views = json_array();
    for (int i = 0; i < c->nviews; i++)
        json_array_append_new(views, json_string(c->view_specs[i]));
    json_object_set_new(root, "kind", json_string("accuracy"));
    json_object_set_new(root, "dataset", json_string(c->vol.name));
    json_object_set_new(root, "dataset_checksum", json_integer((json_int_t)c->vol.checksum));
    json_object_set_new(root, "scene", json_string(c->o.scene));
    json_object_set_new(root, "views", views);
    json_object_set_new(root, "image_w", json_integer(c->o.render.image_w));
    json_object_set_new(root, "image_h", json_integer(c->o.render.image_h));
    json_object_set_new(root, "reference", json_string("raycast step 0.25, min voxel opacity 0, no early termination"));
    json_object_set_new(root, "visible_threshold", json_real(ACC_VISIBLE));
    json_object_set_new(root, "reps", json_integer(c->o.reps));
    json_object_set_new(root, "frames", json_integer(c->o.frames));
    json_object_set_new(root, "step_deg", json_real(c->o.step));
    for (int i = 0; i < c->nrows; i++) {
        const acc_row *r = &c->rows[i];
        json_t *o = json_object();
        json_object_set_new(o, "kind", json_string(r->kind));
        json_object_set_new(o, "config", json_string(r->config));
        json_object_set_new(o, "ms_per_frame", json_real(r->ms));
        json_object_set_new(o, "rmse", json_real(r->rmse));
        json_object_set_new(o, "psnr_db", num_or_null(r->psnr));
        json_object_set_new(o, "max_abs", json_real(r->max_abs));
        json_object_set_new(o, "frac_over_visible", json_real(r->frac_over));
        if (!strcmp(r->kind, "new")) {
            json_object_set_new(o, "threads", json_integer(r->threads));
            json_object_set_new(o, "profile_every_deg", json_real(r->profile_every));
            json_object_set_new(o, "load_imbalance", json_real(r->imbalance));
            json_object_set_new(o, "profile_ms_per_frame", json_real(r->profile_ms));
        }
        json_array_append_new(rows, o);
    }
    json_object_set_new(root, "rows", rows);
    char *text = json_dumps(root, JSON_INDENT(2));
    json_decref(root);
    if (!text)
        return sw_error_set(err, "--json '%s': cannot encode the rows", path);
    size_t tl = strlen(text);
    int rc = sw_write_file_atomic(path, text, tl, err);
    free(text);
    if (rc)
        return -1;
    /* gnuplot script */
    size_t cap = 4096 + (size_t)c->nrows * 160;
    char *gp = malloc(cap), gp_path[1100], svg[1100];
    if (!gp)
        return sw_error_set(err, "out of memory");
    snprintf(gp_path, sizeof gp_path, "%s.gp", path);
    snprintf(svg, sizeof svg, "%s-pareto.svg", path);
    size_t n = (size_t)snprintf(gp, cap,
        "# error vs time (Pareto) for %s: gnuplot %s\n"
        "set terminal svg size 900,600 dynamic\nset output '%s'\n"
        "set title 'accuracy vs time: %s (reference: ray caster step 0.25)'\n"
        "set xlabel 'ms/frame (median)'\nset ylabel 'RMSE vs reference'\n"
        "set logscale x\nset logscale y\nset key outside right\nset grid\n"
        "$rows << EOD\n", c->vol.name, gp_path, svg, c->vol.name);
    static const char *const kinds[] = { "raycast", "shear-warp", "volpack", "new" };
    for (int i = 0; i < c->nrows && n < cap; i++) {
        const acc_row *r = &c->rows[i];
        int k = 0;
        for (int j = 0; j < 4; j++)
            if (!strcmp(r->kind, kinds[j]))
                k = j;
        /* zero error cannot sit on a log axis: the reference is drawn at 1e-6 */
        n += (size_t)snprintf(gp + n, cap - n, "%d %.6f %.8g \"%s\"\n", k, r->ms,
                              r->rmse > 0 ? r->rmse : 1e-6, r->config);
    }
    if (n < cap)
        n += (size_t)snprintf(gp + n, cap - n,
            "EOD\n"
            "plot for [k=0:3] $rows using ($1==k ? $2 : NaN):3 with points pt 7 ps 1.2 "
            "title word('raycast shear-warp volpack new', k+1), \\\n"
            "     $rows using 2:3:4 with labels font ',7' offset 0,0.8 notitle\n");
    if (n >= cap) {
        free(gp);
        return sw_error_set(err, "gnuplot script for '%s' too long", path);
    }
    rc = sw_write_file_atomic(gp_path, gp, n, err);
    free(gp);
    return rc;
}

static int parse_views(acc_ctx *c, const char *list, sw_error *err)
{
    char buf[1024];
    if (strlen(list) >= sizeof buf)
        return sw_error_usage(err, "--views: list too long");
    snprintf(buf, sizeof buf, "%s", list);
    c->nviews = 0;
    for (char *save, *tok = strtok_r(buf, ";", &save); tok; tok = strtok_r(NULL, ";", &save)) {
        while (*tok == ' ')
            tok++;
        if (!*tok)
            continue;
        if (c->nviews >= ACC_MAX_VIEWS)
            return sw_error_usage(err, "--views: at most %d views", ACC_MAX_VIEWS);
        if (strlen(tok) >= sizeof c->view_specs[0])
            return sw_error_usage(err, "--views: view '%s' too long", tok);
        if (sw_view_parse(&c->views[c->nviews], tok, err) != 0)
            return sw_error_prefix(err, "--views");
        snprintf(c->view_specs[c->nviews], sizeof c->view_specs[0], "%s", tok);
        c->nviews++;
    }
    if (!c->nviews)
        return sw_error_usage(err, "--views '%s': no views", list);
    return 0;
}

/* ---- effects benchmark ---- */

static int run_effects(const sw_opts *o, sw_error *err)
{
    enum { NCFG = 5 };
    static const char *const names[NCFG] = {
        "unshaded", "shaded", "shaded + depth cue", "depth cue only", "unshaded (again: noise band)",
    };
    static const int shade[NCFG] = { 0, 1, 1, 0, 0 }, dcue[NCFG] = { 0, 0, 1, 1, 0 };
    sw_volume vol;
    if (sw_dataset_load(o->dataset, &vol, err) != 0)
        return -1;
    sw_renderer r[NCFG];
    sw_scratch s[NCFG];
    memset(r, 0, sizeof r);
    memset(s, 0, sizeof s);
    const int total = o->frames * o->reps;
    double *t = sw_malloc((size_t)NCFG * (size_t)total, sizeof(double), err);
    int rc = -1;
    if (!t)
        goto out;
    for (int k = 0; k < NCFG; k++) {
        sw_render_opts ro = o->render;
        ro.shading = shade[k];
        ro.depth_cue = dcue[k];
        if (sw_renderer_init(&r[k], &vol, &ro, err) != 0 || sw_scratch_init(&s[k], &r[k], err) != 0)
            goto out;
    }
    /* interleaved: every configuration renders the same view back to back,
     * so drifts in clock or load hit all of them alike */
    for (int n = -1, done = 0; n < total; n++) {
        sw_view view;
        sw_view_for_frame(&o->view, o->step, n < 0 ? 0 : n % o->frames, &view);
        for (int k = 0; k < NCFG; k++) {
            int kk = (k + (n < 0 ? 0 : n)) % NCFG;   /* rotate who goes first */
            uint64_t t0 = sw_now_ns();
            if (sw_render_begin_frame(&r[kk], &view, err) != 0)
                goto out;
            sw_render_frame_serial(&r[kk], &s[kk]);
            if (n >= 0)
                t[(size_t)kk * (size_t)total + (size_t)done] = (sw_now_ns() - t0) / 1e6;
        }
        if (n >= 0)
            done++;
    }
    double med[NCFG], q1[NCFG], q3[NCFG];
    printf("effects on %s, %dx%d, %d frames x %d reps from view %s, %g deg/frame (serial, interleaved)\n",
           vol.name, o->render.image_w, o->render.image_h, o->frames, o->reps, o->view_spec, o->step);
    printf("%-30s %-22s %10s %10s %10s %9s\n", "effects", "compositing loop", "median ms", "p25 ms", "p75 ms",
           "vs unsh.");
    for (int k = 0; k < NCFG; k++) {
        const double *v = t + (size_t)k * (size_t)total;
        med[k] = sw_median(v, total);
        q1[k] = sw_quantile(v, total, 0.25);
        q3[k] = sw_quantile(v, total, 0.75);
        char loop[32];
        snprintf(loop, sizeof loop, "select(%d,%d,%d)", o->render.rgb, shade[k], dcue[k]);
        printf("%-30s %-22s %10.3f %10.3f %10.3f %8.3fx\n", names[k], loop, med[k], q1[k], q3[k], med[k] / med[0]);
    }
    /* per-frame paired differences: robust to slow drifts */
    double *d = sw_malloc((size_t)total, sizeof(double), err);
    if (!d)
        goto out;
    for (int i = 0; i < total; i++)
        d[i] = t[(size_t)4 * (size_t)total + (size_t)i] - t[i];
    double noise = sw_median(d, total), iqr_lo = sw_quantile(d, total, 0.25), iqr_hi = sw_quantile(d, total, 0.75);
    for (int i = 0; i < total; i++)
        d[i] = t[(size_t)1 * (size_t)total + (size_t)i] - t[i];
    double dsh = sw_median(d, total);
    sw_free(d);
    double band = fmax(fabs(iqr_lo), fabs(iqr_hi));
    printf("unshaded < shaded: %s (median paired difference %+.3f ms, %+.1f%%)\n",
           med[0] < med[1] && dsh > 0 ? "yes" : "NO", dsh, 100.0 * dsh / med[0]);
    printf("unshaded vs unshaded again (same specialized loop, sw_composite_select(%d,0,0)): "
           "median paired difference %+.3f ms (%+.1f%%), IQR of the difference [%+.3f, %+.3f] ms: %s\n",
           o->render.rgb, noise, 100.0 * noise / med[0], iqr_lo, iqr_hi,
           fabs(noise) <= band ? "equal within noise" : "differ beyond noise");
    printf("(there is no build with shading compiled out: the unshaded loop is the specialization without\n"
           " shading or depth-cue code, picked per scene by sw_composite_select)\n");
    rc = 0;
out:
    for (int k = 0; k < NCFG; k++) {
        sw_scratch_free(&s[k]);
        sw_renderer_free(&r[k]);
    }
    sw_free(t);
    sw_volume_free(&vol);
    return rc;
}

/* ---- image difference (make check-fp) ---- */

static int run_diff(const char *a, const char *b, double bound, sw_error *err, int *over)
{
    sw_image x = SW_IMAGE_INIT, y = SW_IMAGE_INIT;
    sw_image_diff d;
    int rc = -1;
    if (sw_image_read(a, &x, err) != 0 || sw_image_read(b, &y, err) != 0)
        goto out;
    if (sw_image_compare(&x, &y, ACC_VISIBLE, &d, err) != 0) {
        sw_error_prefix(err, "comparing '%s' and '%s'", a, b);
        goto out;
    }
    char psnr[32];
    fmt_db(psnr, sizeof psnr, d.psnr_db);
    printf("%s vs %s: RMSE %.3g  PSNR %s dB  max abs %.3g  >2/255 %.4f%%  bound %.3g: %s\n", a, b, d.rmse,
           psnr, d.max_abs, 100.0 * d.frac_over, bound, d.max_abs <= bound ? "ok" : "EXCEEDED");
    *over = !(d.max_abs <= bound);
    rc = 0;
out:
    sw_image_free(&x);
    sw_image_free(&y);
    return rc;
}

int sw_cmd_accuracy(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER | SW_OPT_MEASURE;
    sw_error err = { { 0 }, 0 };
    acc_ctx c;
    memset(&c, 0, sizeof c);
    const char *views = NULL, *diff_a = NULL, *diff_b = NULL;
    int effects = 0;
    double bound = 1e-5;
    char **rest = calloc((size_t)argc + 1, sizeof *rest);
    if (!rest)
        return 1;
    int nr = 0;
    rest[nr++] = argv[0];
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--views") || !strcmp(argv[i], "--bound")) {
            if (i + 1 >= argc) {
                free(rest);
                sw_error_usage(&err, "option '%s' needs a value", argv[i]);
                return sw_cmd_fail("accuracy", &err);
            }
            if (!strcmp(argv[i], "--views"))
                views = argv[++i];
            else if (sw_parse_double("--bound", argv[++i], 0, 1e9, &bound, &err) != 0) {
                free(rest);
                return sw_cmd_fail("accuracy", &err);
            }
        } else if (!strcmp(argv[i], "--diff")) {
            if (i + 2 >= argc) {
                free(rest);
                sw_error_usage(&err, "--diff needs two image files");
                return sw_cmd_fail("accuracy", &err);
            }
            diff_a = argv[++i];
            diff_b = argv[++i];
        } else if (!strcmp(argv[i], "--effects")) {
            effects = 1;
        } else if (!strcmp(argv[i], "--no-volpack")) {
            c.no_volpack = 1;
        } else {
            rest[nr++] = argv[i];
        }
    }
    sw_opts_default(&c.o);
    c.o.frames = 30;
    c.o.reps = 3;
    int rc = sw_opts_parse(&c.o, groups, nr, rest, NULL, &err);
    free(rest);
    if (rc == 1) {
        sw_opts_usage("accuracy", groups,
                      "[--dataset D | --scene S] [--views 'V1;V2;...'] [--json FILE] [--no-volpack] [options]\n"
                      "       shearbench accuracy --effects [--scene S] [--frames N] [--reps N]\n"
                      "       shearbench accuracy --diff A.exr B.exr [--bound MAXABS]",
                      "What accuracy costs in time. The reference is a double-precision ray caster\n"
                      "(trilinear, opacity corrected for the step, no early termination, min voxel\n"
                      "opacity 0) at step 0.25 voxel; each row gives ms/frame (median), RMSE, PSNR,\n"
                      "max abs error and the fraction of pixels off by more than 2/255 against it,\n"
                      "over the views of --views (default: the start view). Rows: the ray caster at\n"
                      "steps 0.25, 1, 0.5; shear-warp at max ray opacity 1, .99, .95, .9 x min voxel\n"
                      "opacity 0, .05, .1; VolPack (grey shaded scenes); the new variant at P = 2\n"
                      "profiling every 1, 5, 15, 45 degrees over --frames (default 30) frames of\n"
                      "--step degrees, with load imbalance (max/mean composite time per thread)\n"
                      "and profiling overhead. Shear-warp rows time --reps (default 3) renders a view.\n"
                      "--json FILE writes the rows, and FILE.gp, a gnuplot script of the\n"
                      "error-vs-time Pareto plot.\n"
                      "  --effects   unshaded vs shaded vs shaded + depth cue, interleaved (make bench-effects)\n"
                      "  --diff A B  RMSE, PSNR, max abs between two images; exit 1 when max abs > --bound\n"
                      "              (default 1e-5; make check-fp)");
        return 0;
    }
    if (rc < 0)
        return sw_cmd_fail("accuracy", &err);
    if (diff_a) {
        int over = 0;
        if (run_diff(diff_a, diff_b, bound, &err, &over) != 0)
            return sw_cmd_fail("accuracy", &err);
        return over ? 1 : 0;
    }
    if (effects)
        return run_effects(&c.o, &err) ? sw_cmd_fail("accuracy", &err) : 0;
    if (views) {
        if (parse_views(&c, views, &err) != 0)
            return sw_cmd_fail("accuracy", &err);
    } else {
        c.nviews = 1;
        c.views[0] = c.o.view;
        snprintf(c.view_specs[0], sizeof c.view_specs[0], "%s", c.o.view_spec);
    }
    int status = 0;
    if (sw_dataset_load(c.o.dataset, &c.vol, &err) != 0)
        return sw_cmd_fail("accuracy", &err);
    for (int i = 0; i < c.nviews; i++)
        if (sw_image_alloc(&c.ref[i], c.o.render.image_w, c.o.render.image_h, &err) != 0) {
            status = sw_cmd_fail("accuracy", &err);
            goto out;
        }
    printf("accuracy on %s (%dx%dx%d), %dx%d, %d view%s:", c.vol.name, c.vol.dim[0], c.vol.dim[1],
           c.vol.dim[2], c.o.render.image_w, c.o.render.image_h, c.nviews, c.nviews > 1 ? "s" : "");
    for (int i = 0; i < c.nviews; i++)
        printf(" %s", c.view_specs[i]);
    printf("\nreference: ray caster step %g, min voxel opacity 0, no early termination; "
           "visible threshold 2/255\n", ACC_REF_STEP);
    fflush(stdout);
    if (rows_raycast(&c, &err) || rows_shearwarp(&c, &err) || rows_volpack(&c, &err) || rows_new(&c, &err)) {
        status = sw_cmd_fail("accuracy", &err);
        goto out;
    }
    print_table(&c);
    if (c.o.json[0] && write_json(&c, c.o.json, &err) != 0)
        status = sw_cmd_fail("accuracy", &err);
out:
    for (int i = 0; i < ACC_MAX_VIEWS; i++)
        sw_image_free(&c.ref[i]);
    free(c.rows);
    sw_volume_free(&c.vol);
    return status;
}
