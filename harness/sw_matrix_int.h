/*
 * sw_matrix_int — the matrix runner's pieces shared by its two drivers:
 * the sequential one (sw_matrix.c: native and simulated cells, one at a
 * time) and the pool (sw_matrix_pool.c: simulated cells, several cell
 * processes at once, and tuning in the matrix). Not for other callers.
 */
#ifndef SW_MATRIX_INT_H
#define SW_MATRIX_INT_H

#include <jansson.h>
#include <sys/types.h>

#include "sw_matrix.h"
#include "sw_render.h"
#include "sw_volume.h"

/* The renderer of one dataset, built once and shared (copy-on-write) by
 * every run of its cells. */
typedef struct sw_matrix_loaded {
    sw_renderer r;
    sw_volume_info vi;
    char name[SW_MATRIX_NAME];
    int have;
    char err[SW_ERROR_MAX];
} sw_matrix_loaded;

/* Loads c's dataset into ds unless ds holds it already (the previous one is
 * freed); on failure ds->have = 0 and ds->err says why. */
void sw_matrix_load_dataset(const sw_matrix *m, const sw_matrix_cell *c, sw_matrix_loaded *ds);

/* The cell process: measures c on the inherited renderer and sends
 * "R<json record>" or "E<message>" down fd. Never returns. */
void sw_matrix_child_run(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                         json_t *host, const char *out_dir, int fd) __attribute__((noreturn));

/* Starts a cell process (sw_matrix_child_run) for c: its pid, and in *fd
 * the read end of the pipe it answers on; -1 with err when no pipe or
 * process could be made. stdout and stderr are flushed first. */
pid_t sw_matrix_fork_cell(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                          json_t *host, const char *out_dir, int *fd, sw_error *err);

/* Appends a {"status": "failed"} record for (c, round) to results. */
int sw_matrix_write_failed(const char *results, const sw_matrix *m, const sw_matrix_cell *c, int round,
                           const char *reason, json_t *host, json_t *extra, sw_error *err);

/* Sets c->id from c's fields and the matrix's run settings. */
void sw_matrix_cell_id(const sw_matrix *m, sw_matrix_cell *c);

/* Whether a variant reads the task chunk (old, old-nosteal) or the steal
 * chunk (new, new-noprofile, new-serialpart) (sw_matrix_parse.c). */
int sw_matrix_uses_chunk(const char *variant);
int sw_matrix_uses_steal(const char *variant);

/* The pool driver (sw_matrix_pool.c): what sw_matrix_run does for a
 * simulated matrix run with jobs > 1 or tuning in the matrix. */
int sw_matrix_run_pool(const sw_matrix *m, const sw_matrix_run_opts *ro, sw_matrix_run_stats *st, sw_error *err);

#endif
