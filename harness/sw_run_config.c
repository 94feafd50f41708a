/* The one run path (sw_run_config.h). */
#include "sw_run_config.h"

#include <stdlib.h>
#include <string.h>

#include "sim_backend.h"
#include "sw_image.h"
#include "sw_record.h"
#include "sw_run.h"

static void checksum(const sw_renderer *r, sw_run_result *res)
{
    sw_image img = { r->opts.image_w, r->opts.image_h, r->final };
    res->image_checksum = sw_image_checksum(&img);
}

static int run_native(sw_renderer *r, const sw_opts *o, const sw_variant_config *vc, const sw_run_backend *be,
                      sw_run_out *out, sw_error *err)
{
    sw_engine *e = sw_engine_create(r, vc, err);
    if (!e)
        return -1;
    int rc = sw_run_measure(e, o, &out->res, be->progress, be->progress_ctx, err);
    sw_engine_destroy(e);
    if (rc != 0)
        return -1;
    checksum(r, &out->res);
    return 0;
}

static int run_sim(sw_renderer *r, const sw_opts *o, const sw_variant_config *vc, const sw_run_backend *be,
                   sw_run_out *out, sw_error *err)
{
    const int P = o->threads, N = o->frames;
    sim_sched_config scfg = { be->quantum, 0, 0 };
    out->machine = be->machine;
    out->b = sim_backend_create(be->machine, P, NULL, 1, &scfg, err);
    if (!out->b)
        return -1;
    if (be->nsweep && sim_enable_working_sets(sim_backend_cache(out->b), be->sweep, be->nsweep, be->sweep_assoc,
                                              err) != 0)
        return be->sweep_what ? sw_error_prefix(err, "%s", be->sweep_what) : -1;
    sw_engine *e = sw_engine_new(r, vc, sim_backend_sync(out->b), err);
    if (!e)
        return -1;
    sim_backend_attach(out->b, e, r);
    int rc = -1;
    sw_run_result *res = &out->res;
    res->frames = N;
    res->reps = 1;
    res->threads = P;
    res->chunk_source = vc->chunk_source;
    res->frame_ms = calloc((size_t)N, sizeof *res->frame_ms);
    res->thread = calloc((size_t)P, sizeof *res->thread);
    out->st = calloc(1, sizeof *out->st);
    if (!res->frame_ms || !res->thread || !out->st) {
        sw_error_set(err, "out of memory for %d frames on %d processors", N, P);
        goto done;
    }
    if (sim_render_frames(e, out->b, o, N, res, &out->fr, err) != 0)
        goto done;
    sim_result_finish(res, N, be->machine, out->b, &out->pc);
    checksum(r, res);
    sim_stats_get(sim_backend_cache(out->b), 0, out->st);
    if (sim_stats_check(out->st, err) != 0)
        goto done;
    rc = 0;
done:
    /* the engine's threads are the backend's; the backend outlives it for
     * the caller's statistics, the engine does not */
    sw_engine_free(e);
    return rc;
}

int sw_run_config(sw_renderer *r, const sw_opts *o, const sw_variant_config *vc, const sw_run_backend *be,
                  sw_run_out *out, sw_error *err)
{
    memset(out, 0, sizeof *out);
    return be->machine ? run_sim(r, o, vc, be, out, err) : run_native(r, o, vc, be, out, err);
}

json_t *sw_run_config_record(const sw_run_out *out, const sw_opts *o, const sw_volume_info *vi, json_t *host,
                             sw_error *err)
{
    json_t *rec = sw_record_build(o, vi, &out->res, host);
    if (!rec) {
        sw_error_set(err, "out of memory for the record");
        return NULL;
    }
    if (!out->machine)
        return rec;
    json_object_set_new(rec, "kind", json_string("simulated"));
    json_t *sim = sim_result_json(out->machine, out->b, out->res.threads, out->res.frames, &out->pc, &out->fr);
    if (!sim) {
        json_decref(rec);
        sw_error_set(err, "out of memory for the simulated record");
        return NULL;
    }
    json_object_set_new(rec, "sim", sim);
    return rec;
}

void sw_run_out_free(sw_run_out *out)
{
    free(out->st);
    sim_frames_free(&out->fr);
    sw_run_result_free(&out->res);
    sim_backend_destroy(out->b);
    memset(out, 0, sizeof *out);
}
