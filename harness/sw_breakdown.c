#include "sw_breakdown.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sw_calib.h"
#include "sw_run.h"

const char *const sw_bd_method_names[4] = { "stall-events", "cpi-ideal", "work-model", "no-model" };

void sw_bd_counts_add(sw_bd_counts *acc, const sw_bd_counts *d)
{
    for (int p = 0; p < SW_PH_COUNT; p++) {
        sw_counter_sample_add(&acc->work[p], &d->work[p]);
        for (int k = 0; k < SW_W_COUNT; k++)
            sw_counter_sample_add(&acc->wait[p][k], &d->wait[p][k]);
    }
}

/* ---- values ---------------------------------------------------------------- */

static sw_value val(double v, sw_prov prov, double ratio)
{
    sw_value x = { v, prov, SW_UNAVAIL_NONE, ratio };
    return x;
}

/* The identity of sw_bd_value_add: "no part yet". It only survives a sum
 * with no parts at all, and then reads unavailable:none. */
static sw_value nothing(void)
{
    return sw_value_unavailable(SW_UNAVAIL_NONE);
}

static int avail(const sw_value *v)
{
    return v->prov != SW_PROV_UNAVAILABLE && isfinite(v->v);
}

static double min_ratio(double a, double b)
{
    if (isnan(a))
        return b;
    if (isnan(b))
        return a;
    return a < b ? a : b;
}

/* measured < scaled < derived < modelled < simulated: the enum's order */
static sw_prov weaker(sw_prov a, sw_prov b)
{
    return a > b ? a : b;
}

sw_value sw_bd_value_add(sw_value a, sw_value b)
{
    if (!avail(&a)) {
        if (avail(&b))
            return b;
        return a.why != SW_UNAVAIL_NONE ? a : b;
    }
    if (!avail(&b))
        return a;
    return val(a.v + b.v, weaker(a.prov, b.prov), min_ratio(a.ratio, b.ratio));
}

/* ---- one cell --------------------------------------------------------------- */

/* memory = total - busy - sync, clamped at 0 and flagged when negative */
static void residual_memory(sw_bd_cell *out, double sync, sw_prov prov, double ratio)
{
    double m = out->total_s - out->busy.v - sync;
    if (m < 0) {
        out->clamped = 1;
        out->residual_s = m;
        m = 0;
    }
    out->memory = val(m, prov, ratio);
}

void sw_breakdown_cell(const sw_bd_input *in, sw_bd_cell *out)
{
    memset(out, 0, sizeof *out);
    out->total_s = in->total_s;
    out->residual_s = NAN;
    double sync = 0;
    for (int k = 0; k < SW_W_COUNT; k++) {
        if (k == SW_W_IDLE) {
            out->sync[k] = nothing();     /* idle belongs to the thread, not a phase */
            continue;
        }
        out->sync[k] = val(in->wait_s[k], SW_PROV_MEASURED, 1.0);
        sync += in->wait_s[k];
    }
    double work_s = in->total_s - sync;
    if (work_s < 0)
        work_s = 0;                       /* timer granularity only */
    const sw_value *cy = &in->cycles, *ins = &in->instructions, *st = &in->stall_mem;
    if (avail(st) && avail(cy) && cy->v > 0) {
        double f = st->v / cy->v;
        f = f < 0 ? 0 : f > 1 ? 1 : f;
        double ratio = min_ratio(st->ratio, cy->ratio);
        out->method = SW_BD_STALLS;
        out->memory = val(work_s * f, weaker(st->prov, cy->prov), ratio);
        out->busy = val(work_s - out->memory.v, SW_PROV_DERIVED, ratio);
    } else if (avail(ins) && avail(cy) && cy->v > 0 && avail(&in->cpi_ideal)) {
        /* ideal cycles at this run's own cycle time */
        double ratio = min_ratio(ins->ratio, cy->ratio);
        out->method = SW_BD_CPI;
        out->busy = val(ins->v * in->cpi_ideal.v * (work_s / cy->v), SW_PROV_DERIVED, ratio);
        residual_memory(out, sync, SW_PROV_DERIVED, ratio);
    } else if (isfinite(in->work_units)) {
        out->method = SW_BD_MODEL;
        if (!isfinite(in->ns_per_unit)) {
            /* no calibration: say so rather than guess */
            out->busy = sw_value_unavailable(SW_UNAVAIL_NO_CALIBRATION);
            out->memory = sw_value_unavailable(SW_UNAVAIL_NO_CALIBRATION);
        } else {
            out->busy = val(in->work_units * in->ns_per_unit * 1e-9, SW_PROV_MODELLED, NAN);
            residual_memory(out, sync, SW_PROV_MODELLED, NAN);
        }
    } else {
        out->method = SW_BD_NOMODEL;
        out->busy = val(work_s, SW_PROV_DERIVED, NAN);
        out->memory = sw_value_unavailable(SW_UNAVAIL_UNDEFINED);
    }
}

void sw_bd_cell_zero(sw_bd_cell *acc)
{
    memset(acc, 0, sizeof *acc);
    acc->busy = acc->memory = nothing();
    for (int k = 0; k < SW_W_COUNT; k++)
        acc->sync[k] = nothing();
    acc->residual_s = NAN;
    acc->method = SW_BD_NOMODEL;
}

void sw_bd_cell_add(sw_bd_cell *acc, const sw_bd_cell *c)
{
    acc->total_s += c->total_s;
    acc->busy = sw_bd_value_add(acc->busy, c->busy);
    acc->memory = sw_bd_value_add(acc->memory, c->memory);
    for (int k = 0; k < SW_W_COUNT; k++)
        acc->sync[k] = sw_bd_value_add(acc->sync[k], c->sync[k]);
    if (c->clamped) {
        acc->residual_s = (acc->clamped ? acc->residual_s : 0) + c->residual_s;
        acc->clamped = 1;
    }
    if (c->method < acc->method)
        acc->method = c->method;       /* the best source any part had */
}

/* ---- a run ------------------------------------------------------------------ */

static double max_over_mean(const double *v, int n)
{
    double mx = 0, sum = 0;
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i]))
            return NAN;
        sum += v[i];
        if (v[i] > mx)
            mx = v[i];
    }
    return n > 0 && sum > 0 ? mx / (sum / n) : NAN;
}

int sw_breakdown_compute(sw_breakdown *bd, const sw_bd_thread_input *in, int threads, sw_error *err)
{
    memset(bd, 0, sizeof *bd);
    bd->thread = sw_calloc((size_t)(threads > 0 ? threads : 1), sizeof *bd->thread, err);
    if (!bd->thread)
        return -1;
    double *busy = sw_calloc((size_t)(threads > 0 ? threads : 1), 2 * sizeof *busy, err), *work;
    if (!busy) {
        sw_free(bd->thread);
        bd->thread = NULL;
        return -1;
    }
    work = busy + (threads > 0 ? threads : 1);
    bd->threads = threads;
    sw_bd_cell_zero(&bd->cumulative);
    for (int t = 0; t < threads; t++) {
        sw_bd_thread *th = &bd->thread[t];
        sw_bd_cell_zero(&th->sum);
        for (int p = 0; p < SW_PH_COUNT; p++) {
            sw_breakdown_cell(&in[t].phase[p], &th->phase[p]);
            sw_bd_cell_add(&th->sum, &th->phase[p]);
        }
        th->sum.total_s += in[t].idle_s;
        th->sum.sync[SW_W_IDLE] = val(in[t].idle_s, SW_PROV_MEASURED, 1.0);
        /* a phase that took time but whose busy time the model cannot say
         * (no calibration) leaves the thread's busy and memory unknown: the
         * phases without a model (profile, partition: busy = their time)
         * would otherwise read as the thread's whole busy time */
        for (int p = 0; p < SW_PH_COUNT; p++) {
            const sw_bd_cell *c = &th->phase[p];
            if (c->total_s > 0 && c->method == SW_BD_MODEL && c->busy.prov == SW_PROV_UNAVAILABLE) {
                th->sum.busy = c->busy;
                th->sum.memory = c->memory;
                th->sum.clamped = 0;
                th->sum.residual_s = NAN;
                break;
            }
        }
        sw_bd_cell_add(&bd->cumulative, &th->sum);
        busy[t] = avail(&th->sum.busy) ? th->sum.busy.v : NAN;
        double s = 0;
        for (int k = 0; k < SW_W_COUNT; k++)
            s += avail(&th->sum.sync[k]) ? th->sum.sync[k].v : 0;
        work[t] = th->sum.total_s - s;
    }
    /* the same for the run: one thread's unknown busy time leaves it unknown */
    for (int t = 0; t < threads; t++)
        if (bd->thread[t].sum.busy.prov == SW_PROV_UNAVAILABLE &&
            bd->thread[t].sum.busy.why == SW_UNAVAIL_NO_CALIBRATION) {
            bd->cumulative.busy = bd->thread[t].sum.busy;
            bd->cumulative.memory = bd->thread[t].sum.memory;
            bd->cumulative.clamped = 0;
            bd->cumulative.residual_s = NAN;
            break;
        }
    bd->busy_imbalance = max_over_mean(busy, threads);
    bd->work_imbalance = max_over_mean(work, threads);
    sw_free(busy);
    snprintf(bd->method, sizeof bd->method, "%s",
             sw_bd_method_names[threads > 0 ? bd->thread[0].phase[SW_PH_COMPOSITE].method : SW_BD_NOMODEL]);
    return 0;
}

void sw_breakdown_free(sw_breakdown *bd)
{
    sw_free(bd->thread);
    bd->thread = NULL;
}

/* What the setup found for each event, as a sample: the reason every
 * event of a set that is not counted would read with. */
static void verdict_sample(const sw_counters *ctx, sw_counter_sample *s)
{
    memset(s, 0, sizeof *s);
    s->n = ctx->set.n_events;
    for (int i = 0; i < s->n; i++) {
        sw_unavail w = ctx->set.events[i].why;
        s->why[i] = (uint8_t)(w != SW_UNAVAIL_NONE ? w : SW_UNAVAIL_DISABLED);
    }
}

void sw_bd_input_counters(sw_bd_input *in, const sw_counters *ctx, const sw_counter_sample *work)
{
    if (!ctx) {
        in->cycles = in->instructions = in->stall_mem = sw_value_unavailable(SW_UNAVAIL_DISABLED);
        return;
    }
    sw_counter_sample v;
    if (!work || work->n == 0) {
        verdict_sample(ctx, &v);
        work = &v;
    }
    sw_counters_role_value(ctx, work, "cycles", &in->cycles);
    sw_counters_role_value(ctx, work, "instructions", &in->instructions);
    sw_counters_role_value(ctx, work, "stall_mem", &in->stall_mem);
}

/* ---- JSON ------------------------------------------------------------------- */

json_t *sw_bd_value_json(const sw_value *v)
{
    char lab[64];
    sw_value_label(v, lab, sizeof lab);
    json_t *o = json_object();
    json_object_set_new(o, "s", avail(v) ? json_real(v->v) : json_null());
    json_object_set_new(o, "prov", json_string(lab));
    if (v->prov == SW_PROV_SCALED && isfinite(v->ratio))
        json_object_set_new(o, "ratio", json_real(v->ratio));
    return o;
}

static json_t *cell_json(const sw_bd_cell *c, int with_idle)
{
    json_t *o = json_object(), *sync = json_object();
    json_object_set_new(o, "total_s", json_real(c->total_s));
    json_object_set_new(o, "busy", sw_bd_value_json(&c->busy));
    json_t *m = sw_bd_value_json(&c->memory);
    json_object_set_new(m, "clamped", json_boolean(c->clamped));
    if (c->clamped)
        json_object_set_new(m, "residual_s", json_real(c->residual_s));
    json_object_set_new(o, "memory", m);
    for (int k = 0; k < SW_W_COUNT; k++)
        if (k != SW_W_IDLE || with_idle)
            json_object_set_new(sync, sw_wait_names[k], sw_bd_value_json(&c->sync[k]));
    json_object_set_new(o, "sync", sync);
    json_object_set_new(o, "method", json_string(sw_bd_method_names[c->method]));
    return o;
}

static json_t *num_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

json_t *sw_breakdown_json(const sw_breakdown *bd, const sw_calib *calib, const char *calib_error)
{
    json_t *o = json_object(), *pt = json_array();
    json_object_set_new(o, "method", json_string(bd->method));
    json_object_set_new(o, "cumulative", cell_json(&bd->cumulative, 1));
    for (int t = 0; t < bd->threads; t++) {
        json_t *th = cell_json(&bd->thread[t].sum, 1), *ph = json_object();
        json_object_set_new(th, "tid", json_integer(t));
        for (int p = 0; p < SW_PH_COUNT; p++)
            json_object_set_new(ph, sw_phase_names[p], cell_json(&bd->thread[t].phase[p], 0));
        json_object_set_new(th, "phases", ph);
        json_array_append_new(pt, th);
    }
    json_object_set_new(o, "per_thread", pt);
    json_object_set_new(o, "imbalance", json_pack("{s:o, s:o}", "busy_max_over_mean", num_or_null(bd->busy_imbalance),
                                                  "work_max_over_mean", num_or_null(bd->work_imbalance)));
    if (calib) {
        json_object_set_new(o, "calibration", sw_calib_json(calib));
    } else {
        json_object_set_new(o, "calibration", json_pack("{s:n, s:s}", "ns_per_unit", "error",
                                                        calib_error && *calib_error ? calib_error : "not calibrated"));
    }
    return o;
}

static json_t *sample_json(const sw_counters *ctx, const sw_counter_sample *s, int counted)
{
    json_t *o = json_object();
    for (int i = 0; i < ctx->set.n_events; i++) {
        const sw_counter_event *e = &ctx->set.events[i];
        sw_value v;
        char lab[64];
        if (s->n == 0 && counted) {
            v = val(0, SW_PROV_MEASURED, 1.0);    /* counting, but no such interval happened */
        } else if (s->n == 0 || sw_counter_value(s, i, &v) != 0) {
            sw_counter_sample vs;
            verdict_sample(ctx, &vs);
            if (s->n && s->why[i] != SW_UNAVAIL_NONE)
                vs.why[i] = s->why[i];
            v = sw_value_unavailable((sw_unavail)vs.why[i]);
        }
        sw_value_label(&v, lab, sizeof lab);
        json_t *x = json_pack("{s:o, s:s}", "v", num_or_null(avail(&v) ? v.v : NAN), "prov", lab);
        if (v.prov == SW_PROV_SCALED)
            json_object_set_new(x, "ratio", json_real(v.ratio));
        json_object_set_new(o, e->role[0] ? e->role : e->name, x);
    }
    return o;
}

json_t *sw_counters_json(const sw_counters *ctx, const sw_bd_counts *const *counts, int threads)
{
    json_t *o = json_object(), *ev = json_array();
    json_object_set_new(o, "spec", json_string(ctx->spec));
    json_object_set_new(o, "set", json_string(ctx->set.name));
    json_object_set_new(o, "source", json_string(ctx->set.source));
    json_object_set_new(o, "backend", json_string(ctx->backend ? ctx->backend->name : "none"));
    json_object_set_new(o, "choice", json_string(ctx->choice));
    json_object_set_new(o, "perf_event_paranoid", ctx->paranoid == -99 ? json_null() : json_integer(ctx->paranoid));
    for (int i = 0; i < ctx->set.n_events; i++) {
        const sw_counter_event *e = &ctx->set.events[i];
        char st[64];
        if (e->why == SW_UNAVAIL_NONE)
            snprintf(st, sizeof st, "%s", ctx->backend == &sw_counters_backend_none ? "unavailable:disabled" : "opened");
        else
            snprintf(st, sizeof st, "unavailable:%s", sw_unavail_name(e->why));
        json_array_append_new(ev, json_pack("{s:s, s:s, s:s, s:s, s:s}", "name", e->name, "role", e->role,
                                            "encoded", e->encoded, "status", st, "detail", e->detail));
    }
    json_object_set_new(o, "events", ev);
    json_t *pt = json_array();
    static const sw_bd_counts none;   /* threads that did not count: the setup's verdicts */
    for (int t = 0; t < threads; t++) {
        json_t *th = json_object(), *ph = json_object();
        const sw_bd_counts *c = counts ? counts[t] : &none;
        for (int p = 0; p < SW_PH_COUNT; p++) {
            sw_counter_sample w = { 0 };
            for (int k = 0; k < SW_W_COUNT; k++)
                sw_counter_sample_add(&w, &c->wait[p][k]);
            json_object_set_new(ph, sw_phase_names[p],
                                json_pack("{s:o, s:o}", "work", sample_json(ctx, &c->work[p], counts != NULL),
                                          "wait", sample_json(ctx, &w, counts != NULL)));
        }
        json_object_set_new(th, "tid", json_integer(t));
        json_object_set_new(th, "phases", ph);
        json_array_append_new(pt, th);
    }
    json_object_set_new(o, "per_thread", pt);
    return o;
}

void sw_breakdown_record_add(json_t *rec, const sw_run_result *res)
{
    if (res->have_breakdown)
        json_object_set_new(rec, "breakdown", sw_breakdown_json(&res->breakdown, res->have_calib ? &res->calib : NULL,
                                                                res->calib_error));
    if (res->counters) {
        const sw_bd_counts **c = res->counted ? sw_calloc((size_t)res->threads, sizeof *c, NULL) : NULL;
        for (int t = 0; c && t < res->threads; t++)
            c[t] = &res->thread[t].counts;
        json_object_set_new(rec, "counters", sw_counters_json(res->counters, c, res->threads));
        sw_free(c);
    }
}
