#include "sim_result.h"

#include <stdlib.h>
#include <string.h>

void sim_result_add_frame(sw_run_result *res, int n, const sim_machine *m, const sim_backend *b,
                          const sw_engine *e)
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
        res->thread[t].work_units += w->work_units;
    }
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

json_t *sim_counts_json(const sim_counts *c)
{
    json_t *o = json_pack("{s:I, s:I, s:I, s:f, s:I, s:I, s:I, s:I, s:I, s:I}", "refs", (json_int_t)c->refs,
                          "writes", (json_int_t)c->writes, "misses", (json_int_t)c->misses, "miss_rate",
                          c->refs ? (double)c->misses / (double)c->refs : 0.0, "upgrades", (json_int_t)c->upgrades,
                          "local", (json_int_t)c->local, "remote_2hop", (json_int_t)c->remote_2hop,
                          "remote_3hop", (json_int_t)c->remote_3hop, "stall_cycles", (json_int_t)c->stall_cycles,
                          "contention_cycles", (json_int_t)c->contention_cycles);
    for (int k = 0; k < SIM_NKINDS; k++)
        json_object_set_new(o, sim_kind_name((sim_kind)k), json_integer((json_int_t)c->kind[k]));
    return o;
}

json_t *sim_result_json(const sim_machine *m, sim_backend *b, int procs, int frames, int nviews,
                        const sim_phase_cycles *pc, double host_s)
{
    sim_stats *st = calloc(1, sizeof *st);
    if (!st)
        return NULL;
    json_t *sim = json_object(), *phases = json_object(), *sweep = json_array();
    uint64_t tb = 0, ts = 0, tw = 0;
    sim_stats_get(sim_backend_cache(b), 0, st);
    for (int ph = 0; ph < SIM_NPHASES; ph++) {
        sim_counts c;
        sim_stats_sum(st, ph, &c);
        json_t *jp = sim_counts_json(&c);
        json_object_set_new(jp, "busy_s", json_real(sim_cycles_to_s(m, pc->busy[ph])));
        json_object_set_new(jp, "stall_s", json_real(sim_cycles_to_s(m, pc->stall[ph])));
        json_object_set_new(jp, "sync_s", json_real(sim_cycles_to_s(m, pc->sync[ph])));
        json_object_set_new(phases, sim_phase_name((sim_phase)ph), jp);
        tb += pc->busy[ph];
        ts += pc->stall[ph];
        tw += pc->sync[ph];
    }
    sim_counts tot;
    sim_stats_sum(st, -1, &tot);
    json_object_set_new(sim, "machine", json_string(m->name));
    json_object_set_new(sim, "machine_file", json_string(m->path));
    json_object_set_new(sim, "procs", json_integer(procs));
    json_object_set_new(sim, "cache_size", json_integer((json_int_t)st->cache_size));
    json_object_set_new(sim, "line", json_integer(st->line));
    json_object_set_new(sim, "assoc", json_integer(st->assoc));
    json_object_set_new(sim, "clock_mhz", json_real(m->clock_mhz));
    json_object_set_new(sim, "busy_cycles", json_pack("{s:f, s:f, s:f, s:f}", "sample", m->busy.voxel, "run",
                                                      m->busy.run, "pixel_skipped", m->busy.pixel_skipped,
                                                      "pixel_warped", m->busy.pixel_warped));
    json_object_set_new(sim, "total", sim_counts_json(&tot));
    json_object_set_new(sim, "phases", phases);
    json_object_set_new(sim, "time_s", json_pack("{s:f, s:f, s:f, s:f}", "busy", sim_cycles_to_s(m, tb), "stall",
                                                 sim_cycles_to_s(m, ts), "sync", sim_cycles_to_s(m, tw), "idle",
                                                 sim_cycles_to_s(m, pc->idle)));
    json_object_set_new(sim, "frame_s", json_real(sim_cycles_to_s(m, sim_backend_cycles(b)) / frames));
    json_object_set_new(sim, "host_s", json_real(host_s));
    for (int v = 1; v < nviews; v++) {
        sim_stats_get(sim_backend_cache(b), v, st);
        sim_counts c;
        sim_stats_sum(st, -1, &c);
        json_t *jv = sim_counts_json(&c);
        json_object_set_new(jv, "cache_size", json_integer((json_int_t)st->cache_size));
        json_object_set_new(jv, "assoc", json_integer(st->assoc));
        json_array_append_new(sweep, jv);
    }
    json_object_set_new(sim, "sweep", sweep);
    free(st);
    return sim;
}
