/* Simulated matrix cells: the configuration of a cell run on its machine
 * through the one run path (sw_run_config.h), in the matrix's cell process
 * on the renderer the parent built (the traced kernels are installed in the
 * child's copy only). The record is the one `shearbench sim --json` writes,
 * plus sim.override (what the cell changed on the machine, 0 = the file's
 * value) so a report can tell a machine's own geometry from a sweep point. */
#include <stdio.h>
#include <string.h>

#include "sw_matrix.h"
#include "sw_run.h"
#include "sw_run_config.h"
#include "sw_tune.h"

int sw_matrix_sim_cell(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                       json_t *host, json_t **out, sw_error *err)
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
    sim_machine *mp = &mach;
    uint64_t sizes[SW_MATRIX_SWEEP_MAX];
    int n = 0;
    /* the one-pass working-set sweep: sizes ascending, the machine's associativity */
    for (int i = 0; i < m->nsweep; i++) {
        int at = n;
        while (at > 0 && sizes[at - 1] > m->sweep[i]) {
            sizes[at] = sizes[at - 1];
            at--;
        }
        sizes[at] = m->sweep[i];
        n++;
    }
    char what[SW_MATRIX_NAME + 32];
    snprintf(what, sizeof what, "matrix '%s': sweep_cache", m->name);
    sw_run_backend be = { .machine = mp, .sweep = sizes, .nsweep = n, .sweep_what = what };
    sw_run_out ro;
    if (sw_run_config(r, &o, &vc, &be, &ro, err) != 0) {
        sw_run_out_free(&ro);
        return -1;
    }
    json_t *rec = sw_run_config_record(&ro, &o, vi, host, err);
    sw_run_out_free(&ro);
    if (!rec)
        return -1;
    json_object_set_new(json_object_get(rec, "sim"), "override",
                        json_pack("{s:I, s:i, s:i}", "cache_size", (json_int_t)c->cache_size, "line", (int)c->line,
                                  "assoc", (int)c->assoc));
    *out = rec;
    return 0;
}
