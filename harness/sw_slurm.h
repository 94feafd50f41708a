/*
 * sw_slurm — a benchmark matrix as a Slurm job array. Slurm schedules; this
 * module only plans the array, writes its job script, submits it with
 * sbatch, runs one array task, merges the tasks' records and reports
 * progress (squeue, sacct where accounting exists).
 *
 * Folder layout (DIR: the matrix's results folder, --out):
 *   DIR/slurm/matrix.ini       the matrix the tasks run (a copy: editing the
 *                              original during the run changes nothing)
 *   DIR/slurm/matrix.sbatch    the job script, readable; `sbatch` on it
 *                              re-submits the whole array
 *   DIR/slurm/manifest.json    matrix name and checksum, tasks, jobs submitted
 *   DIR/slurm/logs/JOB_TASK.out  each array task's output
 *   DIR/shards/TASK.jsonl      each task's records, appended whole (one
 *                              write() a record, as results.jsonl)
 *   DIR/results.jsonl          the merge (--collect)
 *
 * Tasks. A timing matrix has one array task per (dataset, round): the cells
 * of one dataset in one round, measured back to back on one whole node
 * (--exclusive), the dataset loaded once. A simulator matrix has one task
 * per cell (deterministic, one CPU each: Slurm packs several on a node).
 * Task numbers follow the expansion order (sw_matrix.h), so they are a
 * function of the matrix file alone.
 *
 * A task resumes its own shard, so a task that Slurm requeues, or that is
 * cancelled and re-submitted, measures only what its shard lacks. Each
 * record carries "slurm": {job_id, array_task_id, node, matrix_checksum}
 * (nulls outside Slurm) besides the host description.
 *
 * Merge rules (--collect): every complete line of every shard is a record
 * of this matrix (its checksum and cell ids), or nothing is written; a torn
 * last line (no newline: a task killed mid-write) is ignored and said; of
 * the records of one (cell, round, host) the first ok one is kept (a failed
 * one only when there is no ok one); results.jsonl is replaced atomically.
 */
#ifndef SW_SLURM_H
#define SW_SLURM_H

#include <stdio.h>

#include "sw_matrix.h"
#include "sw_util.h"

/* The array: units are (cell, round) pairs; task t holds units
 * [task_start[t], task_start[t + 1]). */
typedef struct sw_slurm_plan {
    int ntasks, nunits, rounds;
    int *unit_cell, *unit_round;    /* nunits: index into m->cells, round 1.. */
    int *task_start;                /* ntasks + 1 */
} sw_slurm_plan;

int  sw_slurm_plan_make(const sw_matrix *m, sw_slurm_plan *p, sw_error *err);
void sw_slurm_plan_free(sw_slurm_plan *p);

/* The FNV-1a checksum of a file's bytes as 16 hex digits (out: 17 bytes). */
int  sw_slurm_checksum(const char *path, char *out, sw_error *err);

typedef struct sw_slurm_opts {
    const char *partition, *constraint, *time, *account;   /* NULL: Slurm's defaults */
    int resume;                     /* submit only the tasks with units lacking a record */
    int submit_timeout_s;           /* sbatch must answer within this (0: 120) */
} sw_slurm_opts;

/* Writes DIR/slurm/{matrix.ini, matrix.sbatch, manifest.json} and submits
 * the array (all tasks, or with `resume` the tasks that miss records and
 * are not pending or running). Prints what it submitted to `out`. A folder
 * holding another matrix's manifest is refused; so is a fresh submission
 * over shards that already hold records (use resume). Without sbatch on
 * PATH, or when sbatch fails, the script is still written and err carries
 * sbatch's own message. */
int  sw_slurm_submit(const sw_matrix *m, const char *matrix_path, const char *dir, const sw_slurm_opts *o,
                     FILE *out, sw_error *err);

/* Prepares the run options of array task `task` (what the job script runs):
 * ro->results = DIR/shards/TASK.jsonl, ro->only, ro->extra (the "slurm"
 * fields from the environment). The matrix file must be the one the
 * manifest was written for. Free with sw_slurm_task_free. */
typedef struct sw_slurm_task {
    sw_slurm_plan plan;
    char results[4300];
    unsigned char *only;
    json_t *extra;
} sw_slurm_task;

int  sw_slurm_task_prepare(const sw_matrix *m, const char *matrix_path, const char *dir, int task,
                           sw_slurm_task *t, sw_matrix_run_opts *ro, sw_error *err);
void sw_slurm_task_free(sw_slurm_task *t);

typedef struct sw_slurm_collect_stats {
    int shards, records, duplicates, torn, failed, missing;
} sw_slurm_collect_stats;

/* Merges DIR/shards/ into DIR/results.jsonl (rules above); lists missing and
 * failed (cell, round) pairs on `out`. 0 (even when pairs are missing: see
 * st->missing) or -1 with err, results.jsonl untouched. */
int  sw_slurm_collect(const sw_matrix *m, const char *matrix_path, const char *dir, FILE *out,
                      sw_slurm_collect_stats *st, sw_error *err);

/* Progress of the array in DIR: per task its recorded units and its state
 * from squeue (or sacct), failures with their log file. */
int  sw_slurm_status(const char *dir, FILE *out, sw_error *err);

#endif
