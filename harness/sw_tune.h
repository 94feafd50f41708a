/*
 * sw_tune — chunk-size auto-tuning (`shearbench tune`) and the per-host
 * store of tuned values behind `--chunk auto` / `--steal-chunk auto` and
 * matrices with `chunk = auto`.
 *
 * The search is a pure function over a cost callback (one call = one
 * sample of ms per frame for a chunk size) and a clock callback, so tests
 * drive it with deterministic functions and a fake clock.
 *
 * Search (sw_tune_search without a sweep list):
 *   coarse   the model default and every power of two in [lo, hi];
 *   fine     the integer midpoints between the current best and its nearest
 *            measured neighbours, repeated around the new best until the
 *            gaps close (or the budget ends).
 * Each stage measures its candidates in rounds, each round one sample of
 * every active candidate in a fresh random order, so drift (other jobs,
 * frequency changes) hits all candidates alike. After at least min_reps
 * samples each, a candidate whose confidence interval of the median lies
 * entirely above the best's is dropped; the stage ends when the best's
 * interval separates from every remaining one, when those left have
 * max_reps samples, or when the budget ends. The interval is the
 * distribution-free order-statistic interval of the median (binomial
 * coverage), so it needs no assumption about the noise.
 *
 * Store: $XDG_CONFIG_HOME/shearbench/tuned-<hostname>.ini (else
 * ~/.config/...), human-readable INI, one section per variant, thread
 * count and dataset size class, rewritten atomically. Chunk sizes tuned on
 * simulated machines have a store of their own (below).
 */
#ifndef SW_TUNE_H
#define SW_TUNE_H

#include <stdint.h>

#include "sw_util.h"
#include "sw_variants.h"

/* sw_opts.chunk / steal_chunk value for "auto": look the value up in the
 * tuned store when the engine is created, else the model default. 0 stays
 * "model default" (what an option left out means). */
#define SW_TUNE_AUTO (-1)

/* One sample for `chunk`: ms per frame in *ms. -1 with err stops the search. */
typedef int (*sw_tune_cost_fn)(void *ctx, int chunk, double *ms, sw_error *err);
/* Seconds from any origin (monotonic). */
typedef double (*sw_tune_clock_fn)(void *ctx);

typedef struct sw_tune_params {
    int start;                 /* model default: measured first, always a candidate */
    int lo, hi;                /* search range, 1 <= lo <= hi */
    const int *sweep;          /* when nsweep > 0: measure exactly these, no search */
    int nsweep;
    int min_reps;              /* samples before any decision (default 6) */
    int max_reps;              /* at most this many per candidate (default 30) */
    double confidence;         /* of the median intervals (default 0.95) */
    double budget_s;           /* wall-clock budget; <= 0: none */
    uint64_t seed;             /* of the round order */
    sw_tune_cost_fn cost;
    sw_tune_clock_fn clock;    /* NULL: sw_now_ns */
    void *ctx;                 /* passed to cost and clock */
} sw_tune_params;

/* Fills the defaults above (no callbacks, range 1..1, start 1). */
void sw_tune_params_default(sw_tune_params *p);

typedef struct sw_tune_point {
    int chunk;
    int stage;                 /* 0 coarse (or sweep), 1.. fine levels */
    int n;                     /* samples */
    double *ms;                /* n samples in measurement order */
    double median, ci_lo, ci_hi, ci_conf;  /* interval of the median and its coverage */
    double p25, p75, min, max;
    int dropped;               /* left out of later rounds: clearly worse than the best */
} sw_tune_point;

typedef struct sw_tune_result {
    sw_tune_point *pts;        /* sorted by chunk */
    int npts;
    int best;                  /* index into pts: the lowest median */
    int chosen;                /* the value to use: best, except that a search keeps
                                * the model default (start) when best is within
                                * noise of it, since the data gives no reason to move */
    int runner_up;             /* index of the second-lowest median, -1 if none */
    int separated;             /* best's interval below every other's, at the confidence */
    int *close;                /* indices whose interval overlaps the best's, by median */
    int nclose;
    int budget_hit;            /* the budget ended the search */
    int samples;
    double elapsed_s;
    double confidence;         /* the target */
} sw_tune_result;

/* Runs the search (or the sweep). 0, or -1 with err (bad parameters, a cost
 * callback failure). The result owns its arrays: sw_tune_result_free. */
int  sw_tune_search(const sw_tune_params *p, sw_tune_result *res, sw_error *err);
void sw_tune_result_free(sw_tune_result *res);

/* The order-statistic interval of the median of v[0..n): the widest
 * [x_(k), x_(n+1-k)] whose binomial coverage is at least conf, else the
 * full range; *achieved is that interval's coverage (0 for n = 1). */
void sw_tune_median_ci(const double *v, int n, double conf, double *lo, double *hi, double *achieved);

/* "separated from the runner-up 16 (13.600 ms) at 95%", "within noise of
 * 8, 16 (95% intervals of the median overlap)" or, when the model default
 * was kept, "the fastest, 2 (15.475 ms), is within noise of 8, 9 (...):
 * kept the model default 9"; plus a note when the budget ended the search. */
void sw_tune_decision_text(const sw_tune_result *res, char *out, size_t n);

/* ---- the store ---- */

/* Dataset size class: the geometric-mean side of the volume rounded to a
 * power of two (256x256x168 -> 256, 181x217x181 -> 256, 128x128x84 -> 128),
 * i.e. voxel counts bucketed by powers of 8. Chunk sizes scale with the
 * scanline count, which scales with the side. */
int sw_tune_size_class(const int dims[3]);

/* Which option a variant's chunk is: "chunk" (old, old-nosteal),
 * "steal_chunk" (new, new-noprofile), or NULL (serial, new-nosteal). */
const char *sw_tune_chunk_key(sw_variant_kind kind);

/* Path of this host's store (the config dir is created). */
int sw_tune_store_path(char *out, size_t n, sw_error *err);

typedef struct sw_tune_entry {
    char variant[32];
    int threads;
    int size_class;
    int chunk;
    char dataset[128];         /* what was tuned (information only) */
    int dims[3];
    int model_chunk;
    double median_ms;
    char decision[256];
    char when[32];             /* UTC, ISO 8601 */
} sw_tune_entry;

/* Adds or replaces e's section (key: variant, threads, size class) in the
 * store and rewrites it atomically. path_out (may be NULL) gets the file. */
int sw_tune_store(const sw_tune_entry *e, char *path_out, size_t n, sw_error *err);

/* The chunk for a variant (by name), a dataset (name: information only,
 * may be NULL), its dims and P. Found: *chunk = the tuned value, *src =
 * SW_CHUNK_TUNED. No store or no entry: *chunk = 0 (the engine's model
 * default, computed per frame from that frame's scanlines) and *src =
 * SW_CHUNK_MODEL. -1 with err when the store cannot be read or is malformed
 * (the message names the file and line). */
int sw_tune_lookup(const char *variant, const char *dataset, const int dims[3], int threads,
                   int *chunk, sw_chunk_source *src, sw_error *err);

/* Where a configuration's chunk comes from before any auto resolution:
 * given when the variant's own chunk field is > 0, model otherwise. */
sw_chunk_source sw_tune_config_source(const sw_variant_config *vc);

/* Resolves SW_TUNE_AUTO fields of vc against the store (the variant's own
 * field through sw_tune_lookup; an unused field to 0) and sets
 * vc->chunk_source. A config without auto fields only gets its source set. */
int sw_tune_resolve(sw_variant_config *vc, const int dims[3], sw_error *err);

/* ---- chunk sizes tuned on simulated machines (sw_tune_sim.c) ----
 *
 * `shearbench tune --machine M --procs P` measures on the simulator, where a
 * frame's time is a pure function of the program and the machine: no
 * noise, so no statistics, one run per chunk size, the shortest mean
 * simulated frame wins (ties: the smaller chunk). Its search: the model
 * default and every power of two in [1, hi], then the midpoints between the
 * best and its nearest measured neighbours until the gaps close (or the
 * values given with --chunks). The store, sw_config_dir()/tuned-sim.ini,
 * has one section per variant, machine (its name, plus any cache override:
 * sw_tune_sim_machine_key), simulated processor count and dataset name:
 * simulated time does not depend on the host, so neither does the store. */
typedef struct sw_tune_sim_entry {
    char variant[32];
    char machine[128];
    int procs;
    char dataset[128];
    int chunk;
    int model_chunk;
    double frame_ms;           /* mean simulated frame of the chosen chunk */
    int frames, image_w, image_h;
    double step;
    char view[64];
    char decision[256];
    char when[32];
} sw_tune_sim_entry;

int  sw_tune_sim_store_path(char *out, size_t n, sw_error *err);
/* "sim-dsm", or "sim-dsm,cache=65536,line=64,assoc=2" with overrides (0: none). */
void sw_tune_sim_machine_key(const char *name, uint64_t cache_size, uint32_t line, uint32_t assoc, char *out,
                             size_t n);
/* Adds or replaces e's section and rewrites the store atomically; a
 * variant, machine or dataset that cannot be part of a section name is an
 * error naming it. */
int  sw_tune_sim_store(const sw_tune_sim_entry *e, char *path_out, size_t n, sw_error *err);
/* As sw_tune_lookup, keyed by machine, procs and dataset name. */
int  sw_tune_sim_lookup(const char *variant, const char *machine, int procs, const char *dataset, int *chunk,
                        sw_chunk_source *src, sw_error *err);
/* As sw_tune_resolve, against the simulated store (vc->threads = procs). */
int  sw_tune_sim_resolve(sw_variant_config *vc, const char *machine, const char *dataset, sw_error *err);

#endif
