/*
 * sw_matrix — benchmark matrices: an INI file (libinih) that lists datasets,
 * variants, thread counts, chunk sizes and the measurement settings; its
 * expansion into cells; and the runner that measures each cell and appends
 * one JSON Lines record per finished cell to DIR/results.jsonl.
 *
 * File format (one section; lists are comma or space separated):
 *
 *   [matrix]
 *   name        = quick                   ; default: the file name without .ini
 *   datasets    = mri-brain-128, checker-16
 *   variants    = serial, old, new        ; any of sw_variant_names
 *   threads     = 1, 2
 *   chunk       = auto | 4, 8, 16         ; old, old-nosteal only
 *   steal_chunk = auto | 1, 2, 4          ; new, new-noprofile only
 *   frames = 30   step = 3   warmup = 1   reps = 3
 *   size        = 256 | 256x192 | volume  ; final image (volume: square, the side the
 *                                         ; volume's longest edge; catalog datasets only)
 *   view        = 130,-15
 *   counters    = auto
 *   cell_budget = 600                     ; seconds per cell before it is failed
 *   rounds      = 1                       ; 1..1000: interleaved rounds (below)
 *
 * Simulated cells (`shearbench sim` in the cell process, through the sim
 * backend, not an exec): a matrix with `machines` is a simulator matrix. Its
 * keys may stand in [matrix] or in a [sim] section of their own:
 *
 *   machines    = sim-dsm, dash           ; names or paths of *.machine files
 *   procs       = 1, 2, 4, 8, 16, 32      ; simulated processors (instead of threads)
 *   cache_size  = default | 64K, 1M       ; coherent cache overrides (lists)
 *   line        = default | 16, 32, 64
 *   assoc       = default | 1, 4
 *   sweep_cache = 1K, 2K, ..., 1M         ; extra cache sizes counted in the same
 *                                         ; pass (the working-set curve; at most 15)
 *   tune_procs  = 8, 16, 32               ; tune chunk = auto cells at these P (below)
 *   tune_chunk  = 2, 4, 8                 ; old's first candidates (default 2, 4, 8)
 *   tune_steal_chunk = 1, 2               ; new's first candidates (default 1, 2)
 *
 * Tuning in the matrix (tune_procs given; simulated matrices only). The
 * paper tuned each variant's chunk for every configuration; here a cell
 * with chunk = auto (old, old-nosteal: the task chunk; new, new-noprofile,
 * new-serialpart: the steal chunk) at a P of tune_procs is run at each
 * candidate chunk, and its record is the fastest candidate's: the lowest
 * mean simulated frame over the steady frames (after the first `warmup`),
 * ties to the smaller chunk. Candidates start with the list and grow by
 * powers of two at the end where the best lies (double the largest while
 * it stays within the composited rows per processor; halve the smallest
 * while above 1) until the best is inside. Tuning runs at the machine's
 * own geometry without the sweep; a cell with cache overrides or a sweep
 * takes the value tuned there, so only the geometry changes along a line
 * or cache sweep. Each candidate's record goes to DIR/tuning.jsonl (its id
 * is the cell id with that chunk given), so a tuning is done once per
 * results folder, also across matrices, resumes, and is rebuilt from
 * records alone; the cell's record says chunk_source "tuned" and lists the
 * candidates under "tuning". With tune_procs, chunk = auto at the other P
 * is the model default (never the user's tuned store), so the results do
 * not depend on state outside the folder.
 *
 * Every machine is loaded and every override combination validated while
 * parsing, so a bad value names FILE:LINE: key 'K' and the simulator's reason.
 * warmup, reps and counters do not apply to simulated cells (a simulated
 * frame is deterministic); frames, step, size and view do.
 *
 * Errors name "FILE:LINE: key 'K': reason" (unknown section or key, bad
 * number, empty list, unknown variant or dataset, duplicate key); a missing
 * required key names the file and the key.
 *
 * Expansion order: dataset (outer), variant, [machine, cache size, line,
 * associativity,] threads/procs, chunk, steal chunk.
 * serial runs at P = 1 only; each variant takes only the chunk list it uses
 * (the other is "auto"), so no two cells measure the same thing.
 *
 * Cell ids are stable strings built from the cell's parameters (dataset,
 * variant, P, chunks, frames, step, warm-up, reps, image size, view), so a
 * changed matrix re-measures exactly the cells whose parameters changed.
 *
 * The runner (DESIGN): the parent process loads each dataset and builds its
 * renderer once, then forks one child per cell. The child inherits the
 * classified volume copy-on-write, creates the engine and its thread team,
 * measures, and sends the finished record back through a pipe; the parent
 * alone writes results (one write() per record, O_APPEND), so an interrupted
 * matrix never leaves half a record. A child that crashes, fails or exceeds
 * cell_budget becomes a {"status":"failed","reason":...} record and the
 * matrix goes on. Each cell's last frame is saved as DIR/images/DATASET-
 * CHECKSUM.png (shared by the cells that render the same image) and named
 * in the record's "image" (relative to DIR). A stop request (SIGINT/SIGTERM through `stop`) kills the
 * running child, records nothing for it, and returns SW_MATRIX_STOPPED.
 *
 * Rounds: on a noisy host consecutive cells drift, so a ratio between two
 * cells measured minutes apart mixes the drift into the comparison. With
 * rounds = N > 1 every cell is measured N times, interleaved: per dataset
 * (loaded once), round 1 of each of its cells in matrix order, then round
 * 2, and so on. Each round of a cell is one child run as above (with the
 * matrix's reps) and one complete record carrying "round" (1-based) and
 * "rounds" (N); the cell id is the same for all rounds, so the report pools
 * them and can pair cells round by round. The unit of work (resume, stats,
 * max_cells, progress) is a (cell id, round) pair; a record without
 * "round" counts as round 1. Simulated cells are deterministic: a
 * simulator matrix takes rounds = 1 only.
 *
 * Host drift and load (native cells; sw_hostload.h): the parent times the
 * host-speed reference loop before a dataset's first cell and after every
 * cell, so each record's "host_speed" holds the probe right before and
 * right after it ({"before": {"v", "prov": "measured", "unit", "loop"},
 * "after": {...}, "drift_pct": {"v", "prov": "derived"}}); the report judges a round by the spread of its
 * cells' probes. The busy-host guard in each cell writes "host_load" and
 * "contended". With wait_quiet_s > 0 (`matrix --wait-quiet SECONDS`) the
 * parent waits, before each cell, until the host is quiet for the cell's
 * threads (at most that long; "wait_quiet" in the record says how long and
 * whether it gave up), and re-runs a cell the guard found contended once,
 * after waiting again; the record kept is the re-run's, with "rerun"
 * holding the first run's verdict and median. Before the first native
 * cell the parent makes sure the host's calibration is there (taking it if
 * needed, on a quiet host), so the cells do not each try.
 */
#ifndef SW_MATRIX_H
#define SW_MATRIX_H

#include <signal.h>
#include <stdint.h>

#include <jansson.h>

#include "sw_opts.h"
#include "sw_util.h"

#define SW_MATRIX_MAX_LIST 64
#define SW_MATRIX_NAME 256
#define SW_MATRIX_SWEEP_MAX 15   /* the simulator's extra views (SIM_MAX_VIEWS - 1) */
#define SW_MATRIX_FILE_MAX (16u << 20)  /* bytes: a larger file is no matrix */

typedef struct sw_matrix_cell {
    char id[512];
    char dataset[SW_MATRIX_NAME];
    char variant[32];
    int threads;
    int chunk;          /* 0 = auto (model default) */
    int steal_chunk;    /* 0 = auto */
    int sim;            /* a simulated cell: the fields below apply */
    char machine[SW_MATRIX_NAME];
    uint64_t cache_size;           /* overrides, 0 = the machine's value */
    uint32_t line, assoc;
    int image_w, image_h;          /* final image: the matrix's size, or the volume's with size = volume */
} sw_matrix_cell;

typedef struct sw_matrix {
    char path[1024];
    char name[SW_MATRIX_NAME];
    int ndatasets, nvariants, nthreads, nchunks, nsteals;
    char datasets[SW_MATRIX_MAX_LIST][SW_MATRIX_NAME];
    char variants[SW_MATRIX_MAX_LIST][32];
    int threads[SW_MATRIX_MAX_LIST];
    int chunks[SW_MATRIX_MAX_LIST];       /* 0 = auto */
    int steals[SW_MATRIX_MAX_LIST];
    int frames, warmup, reps;
    double step;
    int image_w, image_h;
    char view[64];
    char counters[256];
    char scene[1024];                     /* `scene`: the cells' look, or "" */
    double cell_budget_s;
    int rounds;                           /* `rounds`: interleaved runs of every cell (1) */
    int sim;                              /* `machines` given */
    int nmachines, ncaches, nlines, nassocs, nsweep;
    char machines[SW_MATRIX_MAX_LIST][SW_MATRIX_NAME];
    uint64_t caches[SW_MATRIX_MAX_LIST];  /* 0 = default */
    uint32_t lines[SW_MATRIX_MAX_LIST], assocs[SW_MATRIX_MAX_LIST];
    uint64_t sweep[SW_MATRIX_SWEEP_MAX];
    int size_volume;                      /* size = volume */
    int ntune_procs, ntune_chunk, ntune_steal;
    int tune_procs[SW_MATRIX_MAX_LIST];   /* P whose chunk = auto cells are tuned */
    int tune_chunk[SW_MATRIX_MAX_LIST];   /* old's first candidates */
    int tune_steal[SW_MATRIX_MAX_LIST];   /* new's first candidates */
    sw_matrix_cell *cells;                /* after sw_matrix_expand */
    int ncells;
    char note[256];                       /* what the expansion left out, or "" (e.g. serial
                                           * cells when the threads list has no 1) */
} sw_matrix;

/* Parses a matrix file (or, for tests, text with `path` used in messages).
 * Validates every key, then expands the cells. On failure m is empty and
 * err says "path:line: key 'k': reason". */
int  sw_matrix_load(sw_matrix *m, const char *path, sw_error *err);
int  sw_matrix_parse_string(sw_matrix *m, const char *path, const char *text, sw_error *err);
void sw_matrix_free(sw_matrix *m);

/* The run options of one cell (sw_opts_default plus the matrix settings). */
int  sw_matrix_cell_opts(const sw_matrix *m, const sw_matrix_cell *c, sw_opts *o, sw_error *err);

/* 1 when cell c is tuned in the matrix (tune_procs): a simulated cell whose
 * variant has a chunk, with chunk = auto, at a P of tune_procs. */
int  sw_matrix_cell_tuned(const sw_matrix *m, const sw_matrix_cell *c);

/* One simulated cell on the renderer `r` (which gets the traced kernels:
 * call it in a process of its own, as the runner does): the record
 * `shearbench sim --json` would write, kind "simulated", plus
 * sim.override; it carries `host` (NULL: collected). 0 with *rec (caller
 * decrefs), -1 with err. */
struct sw_renderer;
struct sw_volume_info;
int  sw_matrix_sim_cell(const sw_matrix *m, const sw_matrix_cell *c, struct sw_renderer *r,
                        const struct sw_volume_info *vi, json_t *host, json_t **rec, sw_error *err);

/* The (cell id, round) pairs of the records already in a results file
 * (a record without "round" is round 1); a torn last line (no newline) is
 * ignored, and with `repair` the file is truncated to its last complete
 * line so appends start on a fresh line. *ids maps each cell id to an
 * object whose keys are its recorded rounds ("1", "2", ...); caller
 * decrefs. Returns the number of distinct pairs, -1 with err. A missing
 * file gives 0. */
int  sw_matrix_read_done(const char *results, int repair, json_t **ids, sw_error *err);
/* 1 when ids (from sw_matrix_read_done) holds round `round` of `cell`. */
int  sw_matrix_done_has(const json_t *ids, const char *cell, int round);

enum { SW_MATRIX_OK = 0, SW_MATRIX_FAILED_CELLS = 1, SW_MATRIX_STOPPED = 2 };

typedef struct sw_matrix_event {
    int index, total;          /* 1-based number among the (cell, round) runs to do */
    const sw_matrix_cell *cell;
    int round, rounds;         /* this run's round (1-based) of the matrix's rounds */
    int finished;              /* 0: starting, 1: done */
    int ok;                    /* when finished */
    double median_ms, p25_ms, p75_ms;
    double cell_s;             /* wall seconds of this run of the cell (finished) */
    double elapsed_s;          /* since the matrix started */
    const char *reason;        /* failed cells */
    int contended;             /* the guard's verdict on the run (finished, ok) */
    const char *contended_why;
    int rerun;                 /* 1: a contended first run was re-run (this is the re-run) */
    double host_giter_s;       /* host-speed probe after the run (NAN: none) */
} sw_matrix_event;

typedef struct sw_matrix_run_opts {
    const char *out_dir;       /* results.jsonl goes here (created) */
    int resume;                /* skip (cell, round) pairs with a record */
    int max_cells;             /* test hook: stop (as if interrupted) after N runs, a run being one
                                * round of one cell; 0 = no limit */
    const char *results;       /* the records file; NULL: out_dir/results.jsonl. A
                                * given file is always resumed (a Slurm task's shard) */
    const unsigned char *only; /* NULL, or ncells * rounds flags: run (cell i, round k)
                                * only where only[i * rounds + k - 1] (a Slurm task) */
    json_t *extra;             /* fields set on every record written (e.g. "slurm"); may be NULL */
    volatile sig_atomic_t *stop;  /* set by a signal handler; may be NULL */
    double wait_quiet_s;       /* > 0: wait for a quiet host before each cell, re-run a contended cell once */
    int jobs;                  /* simulated matrices: cell processes at once (0, 1: one); a native
                                * matrix runs one cell at a time whatever this says */
    void (*event)(void *ctx, const sw_matrix_event *ev);  /* progress; may be NULL */
    void *ctx;
} sw_matrix_run_opts;

typedef struct sw_matrix_run_stats {
    int run, ok, failed, skipped;   /* (cell, round) runs */
    int tuning_runs;                /* runs of tuning candidates (tune_procs) */
    int contended, reruns;          /* ok runs the guard flagged (after any re-run); re-runs */
    char calib[SW_ERROR_MAX];       /* the calibration's state before the cells ("" when none ran) */
} sw_matrix_run_stats;

/* Runs the cells. Returns SW_MATRIX_OK, SW_MATRIX_FAILED_CELLS (all cells
 * were tried, some failed), SW_MATRIX_STOPPED, or -1 with err when the
 * matrix itself cannot go on (results file not writable, dataset missing). */
int  sw_matrix_run(const sw_matrix *m, const sw_matrix_run_opts *ro, sw_matrix_run_stats *st,
                   sw_error *err);

#endif
