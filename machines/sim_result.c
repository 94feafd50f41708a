#include "sim_result.h"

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
