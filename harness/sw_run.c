#include "sw_run.h"

#include <math.h>
#include "sw_stats.h"
#include "sw_tune.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int sw_variant_config_from_opts(sw_variant_config *vc, const sw_opts *o, sw_error *err)
{
    sw_variant_config_default(vc);
    if (sw_variant_parse(o->variant, &vc->kind, err) != 0)
        return -1;
    vc->threads = o->threads;
    if (vc->kind == SW_VAR_SERIAL && o->threads != 1)
        return sw_error_usage(err, "--variant serial runs on one thread (got --threads %d)", o->threads);
    vc->chunk = o->chunk;
    vc->steal_chunk = o->steal_chunk;
    /* from the variant's own field; SW_TUNE_AUTO is resolved in sw_engine_create */
    vc->chunk_source = sw_tune_config_source(vc);
    vc->tile = o->tile;
    vc->profile_every = o->profile_every;
    vc->step = o->step;
    snprintf(vc->dump_profile, sizeof vc->dump_profile, "%s", o->dump_profile);
    return 0;
}

static void team_free(void *p)
{
    sw_team_destroy(p);
}

sw_engine *sw_engine_create(sw_renderer *r, const sw_variant_config *vc_in, sw_error *err)
{
    /* --chunk auto / --steal-chunk auto: the host's tuned value for these
     * dims and P, else the model default; sets chunk_source either way */
    sw_variant_config rv = *vc_in;
    const sw_variant_config *vc = &rv;
    if (sw_tune_resolve(&rv, r->dim, err) != 0)
        return NULL;
    sw_team *t = sw_team_create(vc->threads, "none", err);
    if (!t)
        return NULL;
    sw_engine *e = sw_engine_new(r, vc, sw_team_sync(t), err);
    if (!e) {
        sw_team_destroy(t);
        return NULL;
    }
    sw_engine_set_owner(e, t, team_free);
    return e;
}

void sw_engine_destroy(sw_engine *e)
{
    sw_engine_free(e);
}

/* Final pixels each thread warped in the frame just rendered: the warp
 * kernels' own count through the team; on another backend, estimated from
 * the tile deal (serial, old) or the warp blocks (new). */
static void warp_pixels(sw_engine *e, sw_team *team, const sw_opts *o, sw_run_result *res)
{
    const sw_variant_config *vc = sw_engine_config(e);
    const int P = res->threads, W = o->render.image_w, H = o->render.image_h;
    if (team) {
        for (int t = 0; t < P; t++)
            res->thread[t].warp_pixels += sw_team_warped(team, t);
    } else if (vc->kind == SW_VAR_SERIAL) {
        res->thread[0].warp_pixels += (uint64_t)W * (uint64_t)H;
    } else if (vc->kind == SW_VAR_OLD || vc->kind == SW_VAR_OLD_NOSTEAL) {
        const int T = vc->tile, ntx = (W + T - 1) / T, nty = (H + T - 1) / T;
        for (int id = 0; id < ntx * nty; id++) {
            int x0 = (id % ntx) * T, y0 = (id / ntx) * T;
            res->thread[id % P].warp_pixels += (uint64_t)(SW_MIN(W, x0 + T) - x0) * (uint64_t)(SW_MIN(H, y0 + T) - y0);
        }
    } else {
        uint64_t blocks = 0, given = 0;
        for (int t = 0; t < P; t++)
            blocks += sw_engine_work(e, t)->tiles;
        for (int t = 0; t < P && blocks; t++) {
            uint64_t px = t == P - 1 ? (uint64_t)W * (uint64_t)H - given
                                     : (uint64_t)W * (uint64_t)H * sw_engine_work(e, t)->tiles / blocks;
            res->thread[t].warp_pixels += px;
            given += px;
        }
    }
}

/* The breakdown of the timed frames, with the host's calibration. */
static int run_breakdown(sw_run_result *res, sw_error *err)
{
    int measured_now = 0;
    sw_error cerr = { { 0 }, 0 };
    res->have_calib = sw_calib_get_ex(&res->calib, &measured_now, res->calib_retaken, sizeof res->calib_retaken,
                                      &cerr) == 0;
    res->calib_measured_now = measured_now;
    if (!res->have_calib)
        snprintf(res->calib_error, sizeof res->calib_error, "%s", cerr.msg);
    sw_bd_thread_input *in = sw_calloc((size_t)res->threads, sizeof *in, err);
    if (!in)
        return -1;
    for (int t = 0; t < res->threads; t++) {
        const sw_run_thread *rt = &res->thread[t];
        for (int p = 0; p < SW_PH_COUNT; p++) {
            sw_bd_input *x = &in[t].phase[p];
            x->total_s = rt->phase_s[p];
            for (int k = 0; k < SW_W_COUNT; k++)
                x->wait_s[k] = rt->wait_s[p][k];
            x->work_units = p == SW_PH_COMPOSITE ? (double)rt->work_units
                          : p == SW_PH_WARP      ? (double)rt->warp_pixels : NAN;
            x->ns_per_unit = !res->have_calib      ? NAN
                           : p == SW_PH_COMPOSITE ? res->calib.ns_per_unit : res->calib.ns_per_warp_pixel;
            x->cpi_ideal = res->have_calib ? res->calib.cpi_ideal : sw_value_unavailable(SW_UNAVAIL_NO_CALIBRATION);
            sw_bd_input_counters(x, res->counters, res->counted ? &rt->counts.work[p] : NULL);
        }
        in[t].idle_s = rt->idle_s;
    }
    int rc = sw_breakdown_compute(&res->breakdown, in, res->threads, err);
    sw_free(in);
    res->have_breakdown = rc == 0;
    return rc;
}

int sw_run_measure(sw_engine *e, const sw_opts *o, sw_run_result *res,
                   void (*progress)(void *ctx, int done, int total), void *ctx, sw_error *err)
{
    sw_sync sy = sw_engine_sync(e);
    const int P = sy.ops->nthreads(sy.be);
    const int total = o->frames * o->reps;
    memset(res, 0, sizeof *res);
    res->frames = o->frames;
    res->reps = o->reps;
    res->threads = P;
    res->chunk_source = sw_engine_config(e)->chunk_source;  /* set by sw_engine_create (sw_tune_resolve) */
    res->frame_ms = calloc((size_t)total, sizeof *res->frame_ms);
    res->thread = calloc((size_t)P, sizeof *res->thread);
    double *setup = calloc((size_t)total, sizeof *setup);
    if (!res->frame_ms || !res->thread || !setup) {
        free(setup);
        sw_run_result_free(res);
        return sw_error_set(err, "out of memory for %d frame times", total);
    }
    /* counters: one group per worker, opened in its thread (sw_breakdown.h) */
    sw_team *team = sw_team_of_sync(sy);
    res->counters = sw_calloc(1, sizeof *res->counters, err);
    if (!res->counters ||
        sw_counters_setup(res->counters, o->counters[0] ? o->counters : "auto", NULL, err) != 0 ||
        (team && sw_team_counters_attach(team, res->counters, err) != 0)) {
        free(setup);
        sw_run_result_free(res);
        return -1;
    }
    sw_view view;
    for (int n = 0; n < o->warmup; n++) {
        sw_view_for_frame(&o->view, o->step, n, &view);
        if (sw_engine_render(e, &view, err) != 0)
            goto fail;
    }
    int done = 0;
    sw_hostload_sample hb, ha;
    sw_hostload_sample_now(&hb);
    for (int rep = 0; rep < o->reps; rep++) {
        for (int n = 0; n < o->frames; n++, done++) {
            sw_view_for_frame(&o->view, o->step, n, &view);
            if (sw_engine_render(e, &view, err) != 0)
                goto fail;
            const sw_frame_info *fi = sw_engine_frame(e);
            res->frame_ms[done] = fi->frame_ns / 1e6;
            setup[done] = fi->setup_ns / 1e6;
            res->profiled_frames += fi->profiled;
            res->partitioned_frames += fi->partitioned;
            res->chunk = fi->chunk;
            res->steal_chunk = fi->steal_chunk;
            for (int t = 0; t < P; t++) {
                const sw_thread_times *tt = sy.ops->times(sy.be, t);
                const sw_thread_work *w = sw_engine_work(e, t);
                sw_run_thread *rt = &res->thread[t];
                for (int p = 0; p < SW_PH_COUNT; p++) {
                    rt->phase_s[p] += tt->phase_ns[p] / 1e9;
                    for (int k = 0; k < SW_W_COUNT; k++)
                        rt->wait_s[p][k] += tt->wait_ns[p][k] / 1e9;
                }
                rt->idle_s += tt->idle_ns / 1e9;
                rt->rows += w->rows;
                rt->steals += w->steals;
                rt->steal_rows += w->steal_rows;
                rt->tiles += w->tiles;
                rt->warp_steals += w->warp_steals;
                rt->work_units += w->work_units;
                const sw_bd_counts *c = team ? sw_team_counts(team, t) : NULL;
                if (c)
                    sw_bd_counts_add(&rt->counts, c);
                res->counted = c != NULL;
                res->profile_ms_total += (tt->phase_ns[SW_PH_PROFILE] + tt->phase_ns[SW_PH_PARTITION]) / 1e6;
                res->composite_s_total += tt->phase_ns[SW_PH_COMPOSITE] / 1e9;
            }
            warp_pixels(e, team, o, res);
            if (progress)
                progress(ctx, done + 1, total);
        }
    }
    sw_hostload_sample_now(&ha);
    sw_hostload_judge(&res->hostload, P, sw_hostload_cpus(), &hb, &ha);
    res->median_ms = sw_median(res->frame_ms, total);
    res->p25_ms = sw_quantile(res->frame_ms, total, 0.25);
    res->p75_ms = sw_quantile(res->frame_ms, total, 0.75);
    res->min_ms = sw_quantile(res->frame_ms, total, 0.0);
    res->max_ms = sw_quantile(res->frame_ms, total, 1.0);
    double sum = 0;
    for (int i = 0; i < total; i++)
        sum += res->frame_ms[i];
    res->mean_ms = sum / total;
    res->setup_ms_median = sw_median(setup, total);
    free(setup);
    setup = NULL;
    res->oversubscribed = P > sw_team_online_cpus();
    if (team)
        sw_team_counters_detach(team);
    if (run_breakdown(res, err) != 0)
        goto fail;
    return 0;
fail:
    if (team)
        sw_team_counters_detach(team);
    free(setup);
    sw_run_result_free(res);
    return -1;
}
