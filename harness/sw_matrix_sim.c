/* Simulated matrix cells: what `shearbench sim --json` does for one
 * configuration, run in the matrix's cell process on the renderer the parent
 * built (the traced kernels are installed in the child's copy only). The
 * record has the same fields as sim_cmd.c writes, plus sim.override (what
 * the cell changed on the machine, 0 = the file's value) so a report can
 * tell a machine's own geometry from a sweep point. */
#include <stdlib.h>
#include <string.h>

#include "sim_backend.h"
#include "sim_result.h"
#include "sw_image.h"
#include "sw_matrix.h"
#include "sw_record.h"
#include "sw_render.h"
#include "sw_run.h"
#include "sw_tune.h"
#include "sw_volume.h"

int sw_matrix_sim_cell(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                       json_t **out, sw_error *err)
{
    *out = NULL;
    sw_opts o;
    sw_variant_config vc;
    sim_machine mach;
    if (sw_matrix_cell_opts(m, c, &o, err) != 0 || sw_variant_config_from_opts(&vc, &o, err) != 0 ||
        sim_machine_load(c->machine, &mach, err) != 0 ||
        sim_machine_override(&mach, c->cache_size, c->line, c->assoc, err) != 0)
        return -1;
    /* chunk = auto: the value tuned on this machine for P and the dataset
     * (shearbench tune --machine), else the model default */
    const char *key = sw_tune_chunk_key(vc.kind);
    /* with tuning in the matrix (tune_procs) the tuned cells come here with
     * their chunk given, and auto elsewhere is the model default: nothing
     * from the user's store */
    if (key && !strcmp(key, "chunk") && vc.chunk == 0 && !m->ntune_procs)
        vc.chunk = SW_TUNE_AUTO;
    if (key && !strcmp(key, "steal_chunk") && vc.steal_chunk == 0 && !m->ntune_procs)
        vc.steal_chunk = SW_TUNE_AUTO;
    char mkey[128];
    sw_tune_sim_machine_key(mach.name, c->cache_size, c->line, c->assoc, mkey, sizeof mkey);
    if (sw_tune_sim_resolve(&vc, mkey, vi->name, err) != 0)
        return -1;
    if (key)
        *(!strcmp(key, "chunk") ? &o.chunk : &o.steal_chunk) = !strcmp(key, "chunk") ? vc.chunk : vc.steal_chunk;
    const int P = c->threads, N = m->frames;
    sim_sched_config scfg = { 0, 0, 0 };
    sim_backend *b = sim_backend_create(&mach, P, NULL, 1, &scfg, err);
    if (!b)
        return -1;
    if (m->nsweep) {
        /* the one-pass working-set sweep: sizes ascending, the machine's associativity */
        uint64_t sizes[SW_MATRIX_SWEEP_MAX];
        int n = 0;
        for (int i = 0; i < m->nsweep; i++) {
            int at = n;
            while (at > 0 && sizes[at - 1] > m->sweep[i]) {
                sizes[at] = sizes[at - 1];
                at--;
            }
            sizes[at] = m->sweep[i];
            n++;
        }
        if (sim_enable_working_sets(sim_backend_cache(b), sizes, n, 0, err) != 0) {
            sim_backend_destroy(b);
            return sw_error_prefix(err, "matrix '%s': sweep_cache", m->name);
        }
    }
    sw_engine *e = sw_engine_new(r, &vc, sim_backend_sync(b), err);
    if (!e) {
        sim_backend_destroy(b);
        return -1;
    }
    sim_backend_attach(b, e, r);
    int rc = -1;
    sim_stats *st = NULL;
    sim_frames fr;
    memset(&fr, 0, sizeof fr);
    sw_run_result res;
    memset(&res, 0, sizeof res);
    res.frames = N;
    res.reps = 1;
    res.threads = P;
    res.chunk_source = vc.chunk_source;
    res.frame_ms = calloc((size_t)N, sizeof *res.frame_ms);
    res.thread = calloc((size_t)P, sizeof *res.thread);
    st = calloc(1, sizeof *st);
    if (!res.frame_ms || !res.thread || !st) {
        sw_error_set(err, "out of memory for %d frames on %d processors", N, P);
        goto done;
    }
    if (sim_render_frames(e, b, &o, N, &res, &fr, err) != 0)
        goto done;
    sim_phase_cycles pc;
    sim_result_finish(&res, N, &mach, b, &pc);
    sw_image img = { r->opts.image_w, r->opts.image_h, r->final };
    res.image_checksum = sw_image_checksum(&img);
    sim_stats_get(sim_backend_cache(b), 0, st);
    if (sim_stats_check(st, err) != 0)
        goto done;

    json_t *rec = sw_record_build(&o, vi, &res, NULL);
    json_object_set_new(rec, "kind", json_string("simulated"));
    json_t *sim = sim_result_json(&mach, b, P, N, &pc, &fr);
    if (!sim) {
        json_decref(rec);
        sw_error_set(err, "out of memory for the simulated record");
        goto done;
    }
    json_object_set_new(sim, "override", json_pack("{s:I, s:i, s:i}", "cache_size", (json_int_t)c->cache_size,
                                                   "line", (int)c->line, "assoc", (int)c->assoc));
    json_object_set_new(rec, "sim", sim);
    *out = rec;
    rc = 0;
done:
    free(st);
    sim_frames_free(&fr);
    sw_run_result_free(&res);
    sw_engine_free(e);
    sim_backend_destroy(b);
    return rc;
}
