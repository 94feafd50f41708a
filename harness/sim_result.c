#include "sim_result.h"

#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <time.h>

#include "sw_stats.h"

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void add_frame(sw_run_result *res, int n, const sim_machine *m, const sim_backend *b, const sw_engine *e)
{
    res->frame_ms[n] = sim_cycles_to_s(m, sim_backend_last_cycles(b)) * 1e3;
    const sw_frame_info *fi = sw_engine_frame(e);
    res->profiled_frames += fi->profiled;
    res->partitioned_frames += fi->partitioned;
    res->chunk = fi->chunk;
    res->steal_chunk = fi->steal_chunk;
    for (int t = 0; t < res->threads; t++) {
        const sw_thread_work *w = sw_engine_work(e, t);
        res->thread[t].rows += w->rows;
        res->thread[t].steals += w->steals;
        res->thread[t].steal_rows += w->steal_rows;
        res->thread[t].tiles += w->tiles;
        res->thread[t].warp_steals += w->warp_steals;
        res->thread[t].work_units += w->work_units;
    }
}

static void counts_sub(sim_counts *a, const sim_counts *b)
{
    uint64_t *x = (uint64_t *)(void *)a;
    const uint64_t *y = (const uint64_t *)(const void *)b;
    for (size_t i = 0; i < sizeof *a / sizeof *x; i++)
        x[i] -= y[i];
}

static void counts_add(sim_counts *a, const sim_counts *b)
{
    uint64_t *x = (uint64_t *)(void *)a;
    const uint64_t *y = (const uint64_t *)(const void *)b;
    for (size_t i = 0; i < sizeof *a / sizeof *x; i++)
        x[i] += y[i];
}

void sim_frames_free(sim_frames *fr)
{
    free(fr->tot);
    free(fr->ws);
    free(fr->cycles);
    free(fr->split);
    memset(fr, 0, sizeof *fr);
}

int sim_render_frames(sw_engine *e, sim_backend *b, const sw_opts *o, int N, sw_run_result *res, sim_frames *fr,
                      sw_error *err)
{
    const sim_machine *m = sim_backend_machine(b);
    sim_ctx *c = sim_backend_cache(b);
    memset(fr, 0, sizeof *fr);
    fr->n = N;
    fr->first = o->warmup < 0 ? 0 : o->warmup > N ? N : o->warmup;
    fr->tot = calloc((size_t)N, sizeof *fr->tot);
    fr->ws = calloc((size_t)N, sizeof *fr->ws);
    fr->cycles = calloc((size_t)N, sizeof *fr->cycles);
    fr->split = calloc((size_t)N, sizeof *fr->split);
    sim_stats *st = calloc(1, sizeof *st);
    uint64_t split_prev[SIM_NWAITS + 2] = { 0 };
    if (!fr->tot || !fr->ws || !fr->cycles || !fr->split || !st) {
        free(st);
        sim_frames_free(fr);
        return sw_error_set(err, "out of memory for %d frames", N);
    }
    sim_counts prev;
    memset(&prev, 0, sizeof prev);
    sim_wset_stats ws, wprev;
    memset(&wprev, 0, sizeof wprev);
    uint64_t t0 = sw_now_ns();
    double c0 = cpu_now(), outside = 0;
    int rc = 0;
    for (int n = 0; n < N; n++) {
        sw_view view;
        sw_view_for_frame(&o->view, o->step, n, &view);
        if (sw_engine_render(e, &view, err) != 0) {
            if (sim_backend_error(b)[0])
                sw_error_prefix(err, "%s", sim_backend_error(b));
            rc = -1;
            break;
        }
        if (sim_error(c)) {
            rc = sw_error_set(err, "%s", sim_error(c));
            break;
        }
        add_frame(res, n, m, b, e);
        /* the per-frame snapshot is bookkeeping, not simulation: not timed */
        double s0 = cpu_now();
        sim_counts now;
        sim_stats_get(c, 0, st);
        sim_stats_sum(st, -1, &now);
        fr->tot[n] = now;
        counts_sub(&fr->tot[n], &prev);
        prev = now;
        int nz = sim_working_sets_get(c, &ws);
        for (int k = 0; k < nz; k++) {
            uint64_t all = 0;
            for (int ph = 0; ph < SIM_NPHASES; ph++)
                all += ws.misses[k][ph];
            uint64_t was = 0;
            for (int ph = 0; ph < SIM_NPHASES; ph++)
                was += wprev.misses[k][ph];
            fr->ws[n][k] = all - was;
        }
        wprev = ws;
        fr->cycles[n] = sim_backend_last_cycles(b);
        uint64_t split[SIM_NWAITS + 2] = { 0 };
        for (int t = 0; t < res->threads; t++) {
            sim_sched_times tt;
            sim_backend_totals(b, t, &tt);
            for (int ph = 0; ph < SIM_NPHASES; ph++) {
                split[0] += tt.busy[ph];
                split[1] += tt.stall[ph];
                for (int k = 0; k < SIM_NWAITS; k++)
                    split[2 + k] += tt.wait[ph][k];
            }
        }
        for (int k = 0; k < SIM_NWAITS + 2; k++) {
            fr->split[n][k] = split[k] - split_prev[k];
            split_prev[k] = split[k];
        }
        outside += cpu_now() - s0;
    }
    fr->host_s = (sw_now_ns() - t0) / 1e9;
    fr->host_cpu_s = cpu_now() - c0 - outside;
    free(st);
    return rc;
}

void sim_result_finish(sw_run_result *res, int frames, const sim_machine *m, const sim_backend *b,
                       sim_phase_cycles *pc)
{
    memset(pc, 0, sizeof *pc);
    for (int t = 0; t < res->threads; t++) {
        sim_sched_times tt;
        sim_backend_totals(b, t, &tt);
        sw_run_thread *rt = &res->thread[t];
        for (int ph = 0; ph < SIM_NPHASES; ph++) {
            pc->busy[ph] += tt.busy[ph];
            pc->stall[ph] += tt.stall[ph];
            uint64_t w = 0;
            for (int k = 0; k < SIM_WAIT_IDLE; k++)
                w += tt.wait[ph][k];
            for (int k = 0; k < SIM_NWAITS; k++)
                pc->wait[ph][k] += tt.wait[ph][k];
            pc->sync[ph] += w;
            pc->idle += tt.wait[ph][SIM_WAIT_IDLE];
            /* the simulator's sync/other phases are charged to composite */
            int sp = ph < SW_PH_COUNT ? ph : SW_PH_COMPOSITE;
            rt->phase_s[sp] += sim_cycles_to_s(m, tt.busy[ph] + tt.stall[ph] + w);
            for (int k = 0; k < SIM_WAIT_IDLE; k++)
                rt->wait_s[sp][k] += sim_cycles_to_s(m, tt.wait[ph][k]);
            rt->idle_s += sim_cycles_to_s(m, tt.wait[ph][SIM_WAIT_IDLE]);
        }
    }
    for (int t = 0; t < res->threads; t++)
        res->composite_s_total += res->thread[t].phase_s[SW_PH_COMPOSITE];
    res->median_ms = sw_median(res->frame_ms, frames);
    res->p25_ms = sw_quantile(res->frame_ms, frames, 0.25);
    res->p75_ms = sw_quantile(res->frame_ms, frames, 0.75);
    res->min_ms = sw_quantile(res->frame_ms, frames, 0);
    res->max_ms = sw_quantile(res->frame_ms, frames, 1);
}

const char sim_working_set_rule[] =
    "the knee of the miss-rate curve: the swept size whose miss rate lies farthest below the straight line "
    "from the smallest to the largest size, miss rate against log2(size) (the 'Kneedle' rule, Satopaa et al. "
    "2011), on the steady frames' curve (the first frames' when there are no steady ones)";

uint64_t sim_working_set_knee(const uint64_t *sizes, const double *rate, int n, double *fall)
{
    uint64_t best = 0;
    double gap = 0;
    if (fall)
        *fall = 0;
    if (n < 3)
        return 0;
    double x0 = log2((double)sizes[0]), x1 = log2((double)sizes[n - 1]);
    for (int i = 1; i < n - 1; i++) {
        double x = log2((double)sizes[i]);
        double chord = rate[0] + (rate[n - 1] - rate[0]) * (x - x0) / (x1 - x0);
        if (chord - rate[i] > gap) {
            gap = chord - rate[i];
            best = sizes[i];
        }
    }
    if (fall)
        *fall = gap;
    return best;
}

json_t *sim_counts_json(const sim_counts *c, int page_machine)
{
    json_t *o = json_pack("{s:I, s:I, s:I, s:f, s:I, s:I, s:I, s:I, s:I, s:I, s:I}", "refs", (json_int_t)c->refs,
                          "writes", (json_int_t)c->writes, "misses", (json_int_t)c->misses, "miss_rate",
                          c->refs ? (double)c->misses / (double)c->refs : 0.0, "upgrades", (json_int_t)c->upgrades,
                          "local", (json_int_t)c->local, "remote_2hop", (json_int_t)c->remote_2hop,
                          "remote_3hop", (json_int_t)c->remote_3hop, "filter_hits", (json_int_t)c->filter_hits,
                          "stall_cycles", (json_int_t)c->stall_cycles, "contention_cycles",
                          (json_int_t)c->contention_cycles);
    for (int k = 0; k < SIM_NKINDS; k++)
        json_object_set_new(o, sim_kind_name((sim_kind)k), json_integer((json_int_t)c->kind[k]));
    if (page_machine) {
        json_object_set_new(o, "page_faults", json_integer((json_int_t)c->page_faults));
        json_object_set_new(o, "twins", json_integer((json_int_t)c->twins));
        json_object_set_new(o, "diffs", json_integer((json_int_t)c->diffs));
        json_object_set_new(o, "diff_bytes", json_integer((json_int_t)c->diff_bytes));
        json_object_set_new(o, "page_invals", json_integer((json_int_t)c->page_invals));
        json_object_set_new(o, "messages", json_integer((json_int_t)c->messages));
        json_object_set_new(o, "data_cycles", json_integer((json_int_t)c->data_cycles));
        json_object_set_new(o, "diff_cycles", json_integer((json_int_t)c->diff_cycles));
    }
    return o;
}

/* refs and misses of frames [a, b) as a small object. */
static json_t *span_json(const sim_frames *fr, int a, int b, const uint64_t *misses)
{
    uint64_t refs = 0, mi = 0;
    for (int n = a; n < b; n++) {
        refs += fr->tot[n].refs;
        mi += misses ? misses[n] : fr->tot[n].misses;
    }
    return json_pack("{s:i, s:i, s:I, s:I, s:f}", "from_frame", a, "frames", b - a, "refs", (json_int_t)refs,
                     "misses", (json_int_t)mi, "miss_rate", refs ? (double)mi / (double)refs : 0.0);
}

json_t *sim_result_json(const sim_machine *m, sim_backend *b, int procs, int frames, const sim_phase_cycles *pc,
                        const sim_frames *fr)
{
    sim_stats *st = calloc(1, sizeof *st);
    uint64_t *col = calloc((size_t)frames + 1, sizeof *col);
    if (!st || !col) {
        free(st);
        free(col);
        return NULL;
    }
    const int page = m->coherence == SIM_COHERENCE_PAGE;
    json_t *sim = json_object(), *phases = json_object();
    uint64_t tb = 0, ts = 0, tw = 0;
    sim_stats_get(sim_backend_cache(b), 0, st);
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        sim_counts c;
        sim_stats_sum(st, ph, &c);
        json_t *jp = sim_counts_json(&c, page);
        json_object_set_new(jp, "busy_s", json_real(sim_cycles_to_s(m, pc->busy[ph])));
        json_object_set_new(jp, "stall_s", json_real(sim_cycles_to_s(m, pc->stall[ph])));
        json_object_set_new(jp, "sync_s", json_real(sim_cycles_to_s(m, pc->sync[ph])));
        for (int k = 0; k < SIM_WAIT_IDLE; k++) {
            char key[32];
            snprintf(key, sizeof key, "%s_s", sim_wait_name((sim_wait_kind)k));
            json_object_set_new(jp, key, json_real(sim_cycles_to_s(m, pc->wait[ph][k])));
        }
        if (page) {
            /* the stall split as the paper's SVM figures: data wait (remote
             * page faults), diffs (write faults, twins, diffs at releases),
             * the rest local memory */
            uint64_t data = c.data_cycles, diff = c.diff_cycles;
            uint64_t mem = pc->stall[ph] > data + diff ? pc->stall[ph] - data - diff : 0;
            json_object_set_new(jp, "data_s", json_real(sim_cycles_to_s(m, data)));
            json_object_set_new(jp, "diff_s", json_real(sim_cycles_to_s(m, diff)));
            json_object_set_new(jp, "memory_s", json_real(sim_cycles_to_s(m, mem)));
        }
        json_object_set_new(phases, sim_phase_name((sim_phase)ph), jp);
        tb += pc->busy[ph];
        ts += pc->stall[ph];
        tw += pc->sync[ph];
    }
    sim_counts tot;
    sim_stats_sum(st, -1, &tot);
    json_object_set_new(sim, "machine", json_string(m->name));
    json_object_set_new(sim, "machine_file", json_string(m->path));
    json_object_set_new(sim, "coherence", json_string(page ? "page (HLRC)" : "line (directory)"));
    json_object_set_new(sim, "procs", json_integer(procs));
    json_object_set_new(sim, "cache_size", json_integer((json_int_t)st->cache_size));
    json_object_set_new(sim, "line", json_integer(st->line));
    json_object_set_new(sim, "assoc", json_integer(st->assoc));
    json_object_set_new(sim, "clock_mhz", json_real(m->clock_mhz));
    json_object_set_new(sim, "refs_unit", json_string("4-byte word"));
    json_object_set_new(sim, "busy_cycles", json_pack("{s:f, s:f, s:f, s:f}", "sample", m->busy.voxel, "run",
                                                      m->busy.run, "pixel_skipped", m->busy.pixel_skipped,
                                                      "pixel_warped", m->busy.pixel_warped));
    json_object_set_new(sim, "total", sim_counts_json(&tot, page));
    json_object_set_new(sim, "phases", phases);
    json_t *tj = json_pack("{s:f, s:f, s:f, s:f}", "busy", sim_cycles_to_s(m, tb), "stall", sim_cycles_to_s(m, ts),
                           "sync", sim_cycles_to_s(m, tw), "idle", sim_cycles_to_s(m, pc->idle));
    uint64_t wk[SIM_NWAITS] = { 0 };
    for (int ph = 0; ph < SIM_NPHASES; ph++)
        for (int k = 0; k < SIM_NWAITS; k++)
            wk[k] += pc->wait[ph][k];
    for (int k = 0; k < SIM_WAIT_IDLE; k++)
        json_object_set_new(tj, sim_wait_name((sim_wait_kind)k), json_real(sim_cycles_to_s(m, wk[k])));
    if (page) {
        /* the paper's Figures 21-22: the stall as data wait, diffs and local memory */
        uint64_t mem = ts > tot.data_cycles + tot.diff_cycles ? ts - tot.data_cycles - tot.diff_cycles : 0;
        json_object_set_new(tj, "data", json_real(sim_cycles_to_s(m, tot.data_cycles)));
        json_object_set_new(tj, "diff", json_real(sim_cycles_to_s(m, tot.diff_cycles)));
        json_object_set_new(tj, "memory", json_real(sim_cycles_to_s(m, mem)));
    }
    json_object_set_new(sim, "time_s", tj);
    json_object_set_new(sim, "frame_s", json_real(sim_cycles_to_s(m, sim_backend_cycles(b)) / frames));
    json_object_set_new(sim, "host_s", json_real(fr->host_s));
    json_object_set_new(sim, "host_cpu_s", json_real(fr->host_cpu_s));
    json_object_set_new(sim, "refs_per_cpu_s", json_real(fr->host_cpu_s > 0 ? (double)tot.refs / fr->host_cpu_s : 0));

    /* per frame, and the first frames apart from the steady ones */
    json_t *jf = json_array();
    sim_counts first, steady;
    memset(&first, 0, sizeof first);
    memset(&steady, 0, sizeof steady);
    static const char *const split_names[SIM_NWAITS + 2] = { "busy", "stall", "barrier", "lock", "flag", "idle" };
    uint64_t ssplit[SIM_NWAITS + 2] = { 0 }, scycles = 0;
    double *sms = calloc((size_t)fr->n + 1, sizeof *sms);
    int ns = 0;
    for (int n = 0; n < fr->n; n++) {
        json_t *o = sim_counts_json(&fr->tot[n], page);
        json_object_set_new(o, "frame_s", json_real(sim_cycles_to_s(m, fr->cycles[n])));
        json_t *ts_j = json_object();
        for (int k = 0; k < SIM_NWAITS + 2; k++)
            json_object_set_new(ts_j, split_names[k], json_real(sim_cycles_to_s(m, fr->split[n][k])));
        json_object_set_new(o, "time_s", ts_j);
        json_array_append_new(jf, o);
        counts_add(n < fr->first ? &first : &steady, &fr->tot[n]);
        if (n >= fr->first || fr->first >= fr->n) {
            for (int k = 0; k < SIM_NWAITS + 2; k++)
                ssplit[k] += fr->split[n][k];
            scycles += fr->cycles[n];
            if (sms)
                sms[ns] = sim_cycles_to_s(m, fr->cycles[n]) * 1e3;
            ns++;
        }
    }
    /* the steady frames (all of them when every frame is a first one) */
    const int from = fr->first < fr->n ? fr->first : 0;
    json_object_set_new(sim, "steady_frame_ms",
                        json_pack("{s:f, s:f, s:i, s:i}", "mean", ns ? sim_cycles_to_s(m, scycles) * 1e3 / ns : 0.0,
                                  "median", sms && ns ? sw_median(sms, ns) : 0.0, "frames", ns, "from_frame", from));
    free(sms);
    json_t *sts = json_object();
    for (int k = 0; k < SIM_NWAITS + 2; k++)
        json_object_set_new(sts, split_names[k], json_real(sim_cycles_to_s(m, ssplit[k])));
    if (page) {
        json_object_set_new(sts, "data", json_real(sim_cycles_to_s(m, steady.data_cycles)));
        json_object_set_new(sts, "diff", json_real(sim_cycles_to_s(m, steady.diff_cycles)));
    }
    json_object_set_new(sim, "steady_time_s", sts);
    json_object_set_new(sim, "frames", jf);
    json_object_set_new(sim, "first_frames", json_integer(fr->first));
    json_object_set_new(sim, "first", sim_counts_json(&first, page));
    json_object_set_new(sim, "steady", sim_counts_json(&steady, page));

    /* the working-set sweep, one pass */
    json_t *sweep = json_array();
    sim_wset_stats ws;
    int nz = sim_working_sets_get(sim_backend_cache(b), &ws);
    double rate[SIM_WSET_MAX];
    int use_steady = fr->first < fr->n;
    for (int k = 0; k < nz; k++) {
        uint64_t mi = 0, refs = 0;
        for (int n = 0; n < fr->n; n++) {
            col[n] = fr->ws[n][k];
            mi += col[n];
            refs += fr->tot[n].refs;
        }
        json_t *jv = json_pack("{s:I, s:i, s:i, s:I, s:I, s:f, s:I}", "cache_size", (json_int_t)ws.size[k], "assoc",
                               (int)ws.assoc, "line", (int)ws.line, "refs", (json_int_t)refs, "misses",
                               (json_int_t)mi, "miss_rate", refs ? (double)mi / (double)refs : 0.0, "cold",
                               (json_int_t)tot.kind[SIM_COLD]);
        json_t *first_j = span_json(fr, 0, fr->first, col), *steady_j = span_json(fr, fr->first, fr->n, col);
        rate[k] = json_real_value(json_object_get(use_steady ? steady_j : first_j, "miss_rate"));
        json_object_set_new(jv, "first", first_j);
        json_object_set_new(jv, "steady", steady_j);
        json_t *bf = json_array();
        for (int n = 0; n < fr->n; n++)
            json_array_append_new(bf, json_integer((json_int_t)col[n]));
        json_object_set_new(jv, "by_frame", bf);
        json_t *pp = json_array();
        for (int p = 0; p < procs; p++)
            json_array_append_new(pp, json_integer((json_int_t)ws.proc_misses[k][p]));
        json_object_set_new(jv, "by_proc", pp);
        json_array_append_new(sweep, jv);
    }
    json_object_set_new(sim, "sweep", sweep);
    if (nz) {
        json_object_set_new(sim, "sweep_method", json_string("one pass: LRU inclusion over power-of-two set counts"));
        double fall = 0;
        uint64_t knee = sim_working_set_knee(ws.size, rate, nz, &fall);
        json_t *w = json_pack("{s:s, s:s, s:f}", "rule", sim_working_set_rule, "curve",
                              use_steady ? "steady" : "first", "below_chord", fall);
        json_object_set_new(w, "bytes", knee ? json_integer((json_int_t)knee) : json_null());
        if (!knee)
            json_object_set_new(w, "why", json_string("unavailable:no swept size lies below the chord (fewer than 3 sizes, or no knee)"));
        json_object_set_new(sim, "working_set", w);
    }
    free(col);
    free(st);
    return sim;
}
