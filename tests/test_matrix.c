/* Matrix files: errors with file:line:key, expansion, running, resume. */
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "sw_matrix.h"
#include "sw_test.h"
#include "sw_test_fs.h"

static void expect_error(const char *text, const char *want1, const char *want2)
{
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    int rc = sw_matrix_parse_string(&m, "bad.ini", text, &err);
    if (rc == 0 || !strstr(err.msg, want1) || (want2 && !strstr(err.msg, want2)))
        fail_msg("for\n%s\nexpected an error with '%s' and '%s', got rc %d: '%s'", text, want1, want2 ? want2 : "",
                 rc, err.msg);
    assert_int_equal(err.usage, 1);
    assert_null(m.cells);
}

#define HEAD "[matrix]\ndatasets = checker-16\nvariants = serial, new\n"
#define SIMHEAD_R "[matrix]\ndatasets = checker-16\nvariants = old, new\n"

static void test_scene_key(void **state)
{
    (void)state;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "s.ini", HEAD "threads = 1\nscene = brain-unshaded\n", &err), 0);
    sw_opts o;
    assert_int_equal(sw_matrix_cell_opts(&m, &m.cells[0], &o, &err), 0);
    assert_int_equal(o.render.shading, 0);            /* the scene's look */
    assert_string_equal(o.dataset, "checker-16");     /* the matrix's dataset */
    assert_non_null(strstr(o.scene, "brain-unshaded"));
    sw_matrix_free(&m);
}

static void test_bad_files(void **state)
{
    (void)state;
    expect_error(HEAD "threads = 1\nfoo = 3\n", "bad.ini:5: key 'foo':", "unknown key");
    expect_error(HEAD "threads = 1, x\n", "bad.ini:4: key 'threads':", "'x' is not an integer");
    expect_error(HEAD "threads = 1\nframes = 0\n", "bad.ini:5: key 'frames':", "must be in 1..");
    expect_error(HEAD "threads = 1\nstep = fast\n", "bad.ini:5: key 'step':", "not a number");
    expect_error("[matrix]\ndatasets = checker-16\nvariants =\nthreads = 1\n", "bad.ini:3: key 'variants':",
                 "empty list");
    expect_error("[matrix]\ndatasets = checker-16\nvariants = serial, fast\nthreads = 1\n",
                 "bad.ini:3: key 'variants':", "unknown variant 'fast'");
    expect_error("[matrix]\n; a comment\ndatasets = checker-16, no-such-volume\nvariants = new\nthreads = 1\n",
                 "bad.ini:3: key 'datasets':", "unknown dataset 'no-such-volume'");
    expect_error(HEAD "threads = 1\nchunk = 4, -2\n", "bad.ini:5: key 'chunk':", "must be in 1..");
    expect_error(HEAD "threads = 1\nthreads = 2\n", "bad.ini:5: key 'threads':", "given twice (first on line 4)");
    expect_error(HEAD "threads = 1\n[other]\nframes = 3\n", "bad.ini:6: key 'frames':", "unknown section [other]");
    expect_error(HEAD "threads = 1\nsize = 12by4\n", "bad.ini:5: key 'size':", "expected N, WxH or volume");
    expect_error(HEAD "threads = 1\nscene = no-such-scene\n", "bad.ini:5: key 'scene':", "no-such-scene");
    expect_error(HEAD "threads = 1\nthis line has no equals sign\n", "bad.ini:5:", "syntax error");
    expect_error(HEAD "frames = 3\n", "bad.ini: key 'threads':", "missing");
    /* serial only runs at P = 1: a threads list without 1 leaves no cell */
    expect_error("[matrix]\ndatasets = checker-16\nvariants = serial\nthreads = 2, 4\n", "bad.ini:", "no cells");

    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_load(&m, "/nonexistent/dir/x.ini", &err), -1);
    assert_non_null(strstr(err.msg, "cannot open matrix '/nonexistent/dir/x.ini'"));
}

static void test_rounds_key(void **state)
{
    (void)state;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "r.ini", HEAD "threads = 1\n", &err), 0);
    assert_int_equal(m.rounds, 1);   /* default */
    char id1[512];
    snprintf(id1, sizeof id1, "%s", m.cells[0].id);
    sw_matrix_free(&m);
    assert_int_equal(sw_matrix_parse_string(&m, "r.ini", HEAD "threads = 1\nrounds = 7\n", &err), 0);
    assert_int_equal(m.rounds, 7);
    assert_string_equal(m.cells[0].id, id1);   /* rounds do not change what a cell measures */
    sw_matrix_free(&m);
    assert_int_equal(sw_matrix_parse_string(&m, "r.ini", HEAD "threads = 1\nrounds = 1000\n", &err), 0);
    sw_matrix_free(&m);
    expect_error(HEAD "threads = 1\nrounds = 0\n", "bad.ini:5: key 'rounds':", "0 must be in 1..1000");
    expect_error(HEAD "threads = 1\nrounds = 1001\n", "bad.ini:5: key 'rounds':", "must be in 1..1000");
    expect_error(HEAD "threads = 1\nrounds = 99999999999999999999\n", "bad.ini:5: key 'rounds':",
                 "is not an integer");
    expect_error(HEAD "threads = 1\nrounds = five\n", "bad.ini:5: key 'rounds':", "'five' is not an integer");
    expect_error(HEAD "threads = 1\nrounds = 3.5\n", "bad.ini:5: key 'rounds':", "'3.5' is not an integer");
    expect_error(HEAD "rounds = 2\nthreads = 1\nrounds = 3\n", "bad.ini:6: key 'rounds':",
                 "given twice (first on line 4)");
    expect_error(SIMHEAD_R "rounds = 2\n[sim]\nmachines = sim-dsm\nprocs = 2\n", "bad.ini:4: key 'rounds':",
                 "takes rounds = 1 only");
}

static void test_expand(void **state)
{
    (void)state;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    const char *text = "[matrix]\nname = exp\ndatasets = checker-16 checker-8\n"
                       "variants = serial, old, new, new-nosteal\nthreads = 1, 2, 4\n"
                       "chunk = 4, 8\nsteal_chunk = 1, 2, 3\nframes = 5\n";
    assert_int_equal(sw_matrix_parse_string(&m, "exp.ini", text, &err), 0);
    /* per dataset: serial 1 + old 3 x 2 chunks + new 3 x 3 steal chunks + new-nosteal 3 */
    assert_int_equal(m.ncells, 2 * (1 + 6 + 9 + 3));
    assert_string_equal(m.name, "exp");
    int serial = 0;
    for (int i = 0; i < m.ncells; i++) {
        const sw_matrix_cell *c = &m.cells[i];
        if (!strcmp(c->variant, "serial")) {
            serial++;
            assert_int_equal(c->threads, 1);
        }
        if (strcmp(c->variant, "old"))
            assert_int_equal(c->chunk, 0);
        if (strcmp(c->variant, "new"))
            assert_int_equal(c->steal_chunk, 0);
        for (int j = 0; j < i; j++)
            assert_string_not_equal(m.cells[j].id, c->id);
        /* datasets are the outer loop, so a dataset is loaded once */
        assert_string_equal(c->dataset, i < m.ncells / 2 ? "checker-16" : "checker-8");
    }
    assert_int_equal(serial, 2);
    sw_opts o;
    assert_int_equal(sw_matrix_cell_opts(&m, &m.cells[3], &o, &err), 0);
    assert_int_equal(o.frames, 5);
    assert_string_equal(o.variant, m.cells[3].variant);
    assert_int_equal(o.threads, m.cells[3].threads);
    sw_matrix_free(&m);

    /* the name defaults to the file name */
    assert_int_equal(sw_matrix_parse_string(&m, "dir/quick.ini", "[matrix]\ndatasets=checker-8\nvariants=new\nthreads=2\n",
                                            &err), 0);
    assert_string_equal(m.name, "quick");
    assert_int_equal(m.ncells, 1);
    sw_matrix_free(&m);
}

#define TINY "[matrix]\nname = tiny\ndatasets = checker-16\nvariants = serial, new\nthreads = 1, 2\n" \
             "frames = 2\nwarmup = 0\nreps = 1\nsize = 48\n"

/* Reads results.jsonl: every line must be complete, valid JSON with a cell id;
 * returns the number of lines and checks there are no duplicate ids. */
static int check_results(const char *path, json_t *ids)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int n = 0;
    while ((len = getline(&line, &cap, f)) > 0) {
        assert_int_equal(line[len - 1], '\n');
        json_error_t je;
        json_t *j = json_loads(line, 0, &je);
        if (!j)
            fail_msg("line %d of %s is not JSON: %s", n + 1, path, je.text);
        const char *id = json_string_value(json_object_get(j, "cell"));
        assert_non_null(id);
        assert_string_equal(json_string_value(json_object_get(j, "matrix")), "tiny");
        assert_string_equal(json_string_value(json_object_get(j, "schema")), "shearbench.result/1");
        assert_null(json_object_get(ids, id));
        json_object_set_new(ids, id, json_true());
        n++;
        json_decref(j);
    }
    free(line);
    fclose(f);
    return n;
}

static void test_run_and_resume(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_matrix_XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "tiny.ini", TINY, &err), 0);
    assert_int_equal(m.ncells, 3);
    char results[256];
    snprintf(results, sizeof results, "%s/results.jsonl", dir);

    /* full run: one valid line per cell */
    sw_matrix_run_opts ro = { .out_dir = dir };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.ok, 3);
    json_t *ids = json_object();
    assert_int_equal(check_results(results, ids), 3);
    for (int i = 0; i < m.ncells; i++)
        assert_non_null(json_object_get(ids, m.cells[i].id));
    json_decref(ids);
    FILE *f = fopen(results, "r");
    char line[65536];
    assert_non_null(fgets(line, sizeof line, f));
    fclose(f);
    json_t *rec = json_loads(line, 0, NULL);
    assert_string_equal(json_string_value(json_object_get(rec, "status")), "ok");
    assert_non_null(json_object_get(rec, "host"));
    /* the last frame is saved once and named relative to the results folder */
    const char *img = json_string_value(json_object_get(rec, "image"));
    assert_non_null(img);
    char imgpath[512];
    snprintf(imgpath, sizeof imgpath, "%s/%s", dir, img);
    assert_int_equal(access(imgpath, R_OK), 0);
    json_t *stream = json_object_get(rec, "stream");
    assert_true(json_number_value(json_object_get(stream, "bytes_per_frame")) > 0);
    assert_non_null(json_object_get(stream, "bandwidth_gbps"));   /* a number, or unavailable:<reason> */
    assert_true(json_number_value(json_object_get(json_object_get(json_object_get(rec, "result"), "frame_ms"),
                                                  "median")) > 0);
    json_decref(rec);

    /* interrupted after one cell (the stop hook), then a torn half record as
     * a kill -9 in the middle of a write would leave */
    ro.max_cells = 1;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_STOPPED);
    assert_int_equal(st.run, 1);
    char prev[300];
    snprintf(prev, sizeof prev, "%s.prev", results);
    assert_int_equal(access(prev, R_OK), 0);   /* the earlier run moved aside, not mixed in */
    f = fopen(results, "a");
    fputs("{\"schema\":\"shearbench.result/1\",\"cell\":\"checker-16/new", f);
    fclose(f);
    json_t *done;
    assert_int_equal(sw_matrix_read_done(results, 0, &done, &err), 1);
    json_decref(done);

    ro.max_cells = 0;
    ro.resume = 1;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.skipped, 1);
    assert_int_equal(st.run, 2);
    ids = json_object();
    assert_int_equal(check_results(results, ids), 3);
    for (int i = 0; i < m.ncells; i++)
        assert_non_null(json_object_get(ids, m.cells[i].id));
    json_decref(ids);

    /* resuming a complete matrix runs nothing */
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.run, 0);
    assert_int_equal(st.skipped, 3);

    /* a stop request before the first cell records nothing */
    volatile sig_atomic_t stop = 1;
    sw_matrix_run_opts ro2 = { .out_dir = dir, .stop = &stop };
    assert_int_equal(sw_matrix_run(&m, &ro2, &st, &err), SW_MATRIX_STOPPED);
    assert_int_equal(st.run, 0);
    sw_matrix_free(&m);
    rm_rf(dir);
}

/* Every record of a results file as (cell index, round) in file order. */
static int read_pairs(const char *path, const sw_matrix *m, int pairs[][2], int max)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int n = 0;
    while ((len = getline(&line, &cap, f)) > 0) {
        assert_int_equal(line[len - 1], '\n');
        json_t *j = json_loads(line, 0, NULL);
        assert_non_null(j);
        assert_string_equal(json_string_value(json_object_get(j, "status")), "ok");
        assert_int_equal(json_integer_value(json_object_get(j, "rounds")), m->rounds);
        const char *id = json_string_value(json_object_get(j, "cell"));
        int c = -1;
        for (int i = 0; i < m->ncells; i++)
            if (!strcmp(m->cells[i].id, id))
                c = i;
        assert_true(c >= 0);
        assert_true(n < max);
        pairs[n][0] = c;
        pairs[n][1] = (int)json_integer_value(json_object_get(j, "round"));
        /* each round is a whole run: its own frames, with the matrix's reps */
        assert_int_equal(json_array_size(json_object_get(json_object_get(j, "result"), "frame_ms_all")),
                         (size_t)(m->frames * m->reps));
        json_decref(j);
        n++;
    }
    free(line);
    fclose(f);
    return n;
}

typedef struct ev_log {
    int n, cell[16], round[16], index[16], total[16];
    const sw_matrix *m;
} ev_log;

static void log_event(void *ctx, const sw_matrix_event *ev)
{
    ev_log *l = ctx;
    if (!ev->finished || l->n == 16)
        return;
    l->cell[l->n] = (int)(ev->cell - l->m->cells);
    l->round[l->n] = ev->round;
    l->index[l->n] = ev->index;
    l->total[l->n] = ev->total;
    assert_int_equal(ev->rounds, l->m->rounds);
    l->n++;
}

static void test_rounds_run_and_resume(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_matrix_XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    /* two cells (serial and new at P = 1), three rounds of 3 frames x 2 reps */
    const char *two = "[matrix]\nname = tiny\ndatasets = phantom-ct-32\nvariants = serial, new\nthreads = 1\n"
                      "frames = 3\nwarmup = 0\nreps = 2\nsize = 32\nrounds = 3\n";
    assert_int_equal(sw_matrix_parse_string(&m, "rounds.ini", two, &err), 0);
    assert_int_equal(m.ncells, 2);
    char results[256];
    snprintf(results, sizeof results, "%s/results.jsonl", dir);
    int pairs[16][2];

    /* the full run: 6 records, rounds interleaved: (c0,1) (c1,1) (c0,2) ... */
    ev_log log = { .m = &m };
    sw_matrix_run_opts ro = { .out_dir = dir, .event = log_event, .ctx = &log };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.run, 6);
    assert_int_equal(st.ok, 6);
    assert_int_equal(read_pairs(results, &m, pairs, 16), 6);
    for (int i = 0; i < 6; i++) {
        assert_int_equal(pairs[i][0], i % 2);
        assert_int_equal(pairs[i][1], i / 2 + 1);
    }
    assert_int_equal(log.n, 6);
    assert_int_equal(log.index[5], 6);
    assert_int_equal(log.total[0], 6);

    /* interrupted after 3 runs (rounds count, not cells): cell 0 has rounds
     * 1 and 2, cell 1 round 1 */
    ro.max_cells = 3;
    ro.event = NULL;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_STOPPED);
    assert_int_equal(st.run, 3);
    json_t *done;
    assert_int_equal(sw_matrix_read_done(results, 0, &done, &err), 3);
    assert_true(sw_matrix_done_has(done, m.cells[0].id, 1));
    assert_true(sw_matrix_done_has(done, m.cells[0].id, 2));
    assert_false(sw_matrix_done_has(done, m.cells[0].id, 3));
    assert_true(sw_matrix_done_has(done, m.cells[1].id, 1));
    assert_false(sw_matrix_done_has(done, m.cells[1].id, 2));
    json_decref(done);

    /* --resume: exactly the missing (cell, round) pairs, in round order */
    log.n = 0;
    ro.max_cells = 0;
    ro.resume = 1;
    ro.event = log_event;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.skipped, 3);
    assert_int_equal(st.run, 3);
    assert_int_equal(log.n, 3);
    static const int want[3][2] = { { 1, 2 }, { 0, 3 }, { 1, 3 } };
    for (int i = 0; i < 3; i++) {
        assert_int_equal(log.cell[i], want[i][0]);
        assert_int_equal(log.round[i], want[i][1]);
        assert_int_equal(log.index[i], i + 1);
        assert_int_equal(log.total[i], 3);
    }
    int n = read_pairs(results, &m, pairs, 16);
    assert_int_equal(n, 6);
    int seen[2][4] = { { 0 } };
    for (int i = 0; i < n; i++)
        seen[pairs[i][0]][pairs[i][1]]++;
    for (int c = 0; c < 2; c++)
        for (int r = 1; r <= 3; r++)
            assert_int_equal(seen[c][r], 1);   /* every pair once: no duplicates */

    /* complete: nothing more */
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.run, 0);
    assert_int_equal(st.skipped, 6);

    /* an old results file (no "round": round 1) resumes with rounds 2.. */
    FILE *f = fopen(results, "w");
    fprintf(f, "{\"schema\":\"shearbench.result/1\",\"cell\":\"%s\",\"status\":\"ok\"}\n", m.cells[0].id);
    fprintf(f, "{\"schema\":\"shearbench.result/1\",\"cell\":\"%s\",\"round\":3,\"status\":\"ok\"}\n", m.cells[1].id);
    fclose(f);
    assert_int_equal(sw_matrix_read_done(results, 0, &done, &err), 2);
    assert_true(sw_matrix_done_has(done, m.cells[0].id, 1));
    assert_true(sw_matrix_done_has(done, m.cells[1].id, 3));
    assert_false(sw_matrix_done_has(done, m.cells[1].id, 1));
    json_decref(done);
    log.n = 0;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.skipped, 2);
    assert_int_equal(st.run, 4);
    static const int want2[4][2] = { { 1, 1 }, { 0, 2 }, { 1, 2 }, { 0, 3 } };
    for (int i = 0; i < 4; i++) {
        assert_int_equal(log.cell[i], want2[i][0]);
        assert_int_equal(log.round[i], want2[i][1]);
    }
    sw_matrix_free(&m);
    rm_rf(dir);
}

static void test_failed_cells(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_matrix_XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    /* a budget far below what 64 frames of a 96^3 phantom take: every cell times out */
    const char *text = "[matrix]\nname = tiny\ndatasets = phantom-ct-96\nvariants = serial, old\nthreads = 1\n"
                       "frames = 64\nreps = 2\ncell_budget = 0.001\n";
    assert_int_equal(sw_matrix_parse_string(&m, "slow.ini", text, &err), 0);
    sw_matrix_run_opts ro = { .out_dir = dir };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_FAILED_CELLS);
    assert_int_equal(st.failed, 2);   /* the matrix went on after the first */
    char results[256];
    snprintf(results, sizeof results, "%s/results.jsonl", dir);
    json_t *ids = json_object();
    assert_int_equal(check_results(results, ids), 2);
    json_decref(ids);
    FILE *f = fopen(results, "r");
    char line[65536];
    assert_non_null(fgets(line, sizeof line, f));
    fclose(f);
    json_t *rec = json_loads(line, 0, NULL);
    assert_string_equal(json_string_value(json_object_get(rec, "status")), "failed");
    assert_non_null(strstr(json_string_value(json_object_get(rec, "reason")), "exceeded the cell budget"));
    json_decref(rec);
    sw_matrix_free(&m);
    rm_rf(dir);
}

#define SIMHEAD "[matrix]\ndatasets = checker-16\nvariants = old, new\n"

static void test_sim_bad_files(void **state)
{
    (void)state;
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\nprocs = 2\nline = 24\n", "bad.ini:7: key 'line':",
                 "not a power of two");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm, no-such-machine\nprocs = 2\n", "bad.ini:5: key 'machines':",
                 "unknown machine 'no-such-machine'");
    expect_error(SIMHEAD "procs = 2\n", "bad.ini:4: key 'procs':", "give `machines` too");
    expect_error(SIMHEAD "threads = 2\n[sim]\nmachines = sim-dsm\nprocs = 2\n", "bad.ini:4: key 'threads':",
                 "takes procs, not threads");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\n", "bad.ini: key 'procs':", "missing");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\nprocs = 2, 65\n", "bad.ini:6: key 'procs':", "must be in 1..64");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\nprocs = 2\nframes = 2\n", "bad.ini:7: key 'frames':",
                 "not a simulator key");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\nprocs = 2\ncache_size = 1M, big\n", "bad.ini:7: key 'cache_size':",
                 "'big' is not a size");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\nprocs = 2\nsweep_cache = 1K 2K 3K 4K 5K 6K 7K 8K 9K 10K 11K "
                 "12K 13K 14K 15K 16K\n", "bad.ini:7: key 'sweep_cache':", "at most 15");
    expect_error(SIMHEAD "tune_procs = 8\n", "bad.ini:4: key 'tune_procs':", "give `machines` too");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\nprocs = 2\ntune_procs = 0\n", "bad.ini:7: key 'tune_procs':",
                 "must be in 1..64");
    expect_error(SIMHEAD "[sim]\nmachines = sim-dsm\nprocs = 2\ntune_chunk = 2, x\n", "bad.ini:7: key 'tune_chunk':",
                 "'x'");
    /* size = volume needs the dims before loading: a file's are not known */
    char vol[] = "/tmp/sw_matrix_vol_XXXXXX.den", text[512];
    int fd = mkstemps(vol, 4);
    assert_true(fd >= 0);
    close(fd);
    snprintf(text, sizeof text, "[matrix]\ndatasets = mri-brain-128, %s\nvariants = old\nsize = volume\n"
             "[sim]\nmachines = sim-dsm\nprocs = 2\n", vol);
    expect_error(text, "bad.ini: key 'size': volume:", "not a catalog volume");
    unlink(vol);
}

static void test_sim_expand(void **state)
{
    (void)state;
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    const char *text = SIMHEAD "frames = 1\n[sim]\nmachines = sim-dsm, dash\nprocs = 1, 2, 32\n"
                       "line = default, 32\nsweep_cache = 1K, 4K\n";
    assert_int_equal(sw_matrix_parse_string(&m, "s.ini", text, &err), 0);
    assert_true(m.sim);
    assert_int_equal(m.nsweep, 2);
    /* 2 variants x 2 machines x 2 lines x 3 P */
    assert_int_equal(m.ncells, 2 * 2 * 2 * 3);
    int dash = 0, line32 = 0;
    for (int i = 0; i < m.ncells; i++) {
        const sw_matrix_cell *c = &m.cells[i];
        assert_true(c->sim);
        dash += !strcmp(c->machine, "dash");
        line32 += c->line == 32;
        assert_true(c->line == 0 || c->line == 32);
        assert_int_equal(c->cache_size, 0);
        assert_non_null(strstr(c->id, "sim:"));
        for (int j = 0; j < i; j++)
            assert_string_not_equal(m.cells[j].id, c->id);
    }
    assert_int_equal(dash, 12);
    assert_int_equal(line32, 12);
    sw_matrix_free(&m);
}

#define SIMTINY "[matrix]\nname = tiny\ndatasets = checker-16\nvariants = old, new\nframes = 1\nsize = 32\n" \
                "[sim]\nmachines = sim-dsm\nprocs = 1, 2\nsweep_cache = 1K, 4K, 16K\n"

static void test_sim_run_and_resume(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_matrix_XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "tiny.ini", SIMTINY, &err), 0);
    assert_int_equal(m.ncells, 4);
    char results[256];
    snprintf(results, sizeof results, "%s/results.jsonl", dir);
    sw_matrix_run_opts ro = { .out_dir = dir, .max_cells = 1 };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_STOPPED);
    assert_int_equal(st.ok, 1);
    ro.max_cells = 0;
    ro.resume = 1;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.skipped, 1);
    assert_int_equal(st.run, 3);
    json_t *ids = json_object();
    assert_int_equal(check_results(results, ids), 4);
    for (int i = 0; i < m.ncells; i++)
        assert_non_null(json_object_get(ids, m.cells[i].id));
    json_decref(ids);

    FILE *f = fopen(results, "r");
    assert_non_null(f);
    char *line = NULL;
    size_t cap = 0;
    int n = 0;
    while (getline(&line, &cap, f) > 0) {
        json_t *rec = json_loads(line, 0, NULL);
        assert_non_null(rec);
        assert_string_equal(json_string_value(json_object_get(rec, "kind")), "simulated");
        assert_string_equal(json_string_value(json_object_get(rec, "status")), "ok");
        json_t *sim = json_object_get(rec, "sim");
        assert_string_equal(json_string_value(json_object_get(sim, "machine")), "sim-dsm");
        json_t *tot = json_object_get(sim, "total");
        json_int_t refs = json_integer_value(json_object_get(tot, "refs"));
        json_int_t misses = json_integer_value(json_object_get(tot, "misses")), sum = 0;
        static const char *const kinds[] = { "cold", "capacity", "conflict", "true_sharing", "false_sharing" };
        for (int k = 0; k < 5; k++)
            sum += json_integer_value(json_object_get(tot, kinds[k]));
        assert_true(refs > 0 && misses > 0);
        assert_int_equal(sum, misses);
        int P = (int)json_integer_value(json_object_get(json_object_get(rec, "config"), "threads"));
        if (P == 1)
            assert_int_equal(json_integer_value(json_object_get(tot, "true_sharing")) +
                                 json_integer_value(json_object_get(tot, "false_sharing")), 0);
        /* the sweep: one entry per size, misses never rise with a bigger cache of the same ways */
        json_t *sw = json_object_get(sim, "sweep");
        assert_int_equal(json_array_size(sw), 3);
        assert_int_equal(json_integer_value(json_object_get(json_array_get(sw, 0), "cache_size")), 1024);
        assert_true(json_integer_value(json_object_get(json_array_get(sw, 0), "misses")) >=
                    json_integer_value(json_object_get(json_array_get(sw, 2), "misses")));
        assert_true(json_number_value(json_object_get(json_object_get(json_object_get(rec, "result"), "frame_ms"),
                                                      "median")) > 0);
        json_decref(rec);
        n++;
    }
    free(line);
    fclose(f);
    assert_int_equal(n, 4);
    /* resuming the complete matrix runs nothing */
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.run, 0);
    assert_int_equal(st.skipped, 4);
    sw_matrix_free(&m);
    rm_rf(dir);
}

/* id -> steady mean of every record in a results file; checks what a tuned
 * record carries */
static json_t *steady_by_id(const char *path, int *tuned)
{
    json_t *out = json_object();
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char *line = NULL;
    size_t cap = 0;
    *tuned = 0;
    while (getline(&line, &cap, f) > 0) {
        json_t *rec = json_loads(line, 0, NULL);
        assert_non_null(rec);
        const char *id = json_string_value(json_object_get(rec, "cell"));
        assert_non_null(id);
        assert_string_equal(json_string_value(json_object_get(rec, "status")), "ok");
        json_t *sim = json_object_get(rec, "sim");
        double ms = json_number_value(json_object_get(json_object_get(sim, "steady_frame_ms"), "mean"));
        assert_true(ms > 0);
        /* 3 frames, the first apart: 2 steady, and the split covers them */
        assert_int_equal(json_integer_value(json_object_get(json_object_get(sim, "steady_frame_ms"), "frames")), 2);
        assert_int_equal(json_array_size(json_object_get(sim, "frames")), 3);
        assert_non_null(json_object_get(json_object_get(sim, "steady_time_s"), "idle"));
        json_t *cfg = json_object_get(rec, "config");
        assert_int_equal(json_integer_value(json_object_get(cfg, "image_w")), 16);   /* size = volume */
        json_t *tu = json_object_get(rec, "tuning");
        if (tu) {
            (*tuned)++;
            assert_string_equal(json_string_value(json_object_get(cfg, "chunk_source")), "tuned");
            json_t *cands = json_object_get(tu, "candidates");
            assert_true(json_array_size(cands) >= 2);
            /* the record is the chosen candidate's run, the fastest */
            int chosen = (int)json_integer_value(json_object_get(tu, "chosen"));
            const char *own = strstr(id, "/old/") ? "chunk" : "steal_chunk";
            assert_int_equal(json_integer_value(json_object_get(cfg, own)), chosen);
            for (size_t i = 0; i < json_array_size(cands); i++) {
                json_t *c = json_array_get(cands, i);
                double cms = json_number_value(json_object_get(c, "steady_ms"));
                assert_true(cms >= ms - 1e-9);
                if (json_integer_value(json_object_get(c, "chunk")) == chosen)
                    assert_true(fabs(cms - ms) < 1e-9);
            }
        }
        json_object_set_new(out, id, json_real(ms));
        json_decref(rec);
    }
    free(line);
    fclose(f);
    return out;
}

#define SIMTUNE "[matrix]\nname = tiny\ndatasets = checker-16\nvariants = old, new\nframes = 3\nwarmup = 1\n"   \
                "size = volume\nsteal_chunk = 1, auto\n[sim]\nmachines = sim-dsm\nprocs = 1, 4\ntune_procs = 4\n"

/* Tuning in the matrix and cell processes side by side: the tuned cells'
 * records are their fastest candidate's, the candidates are in
 * tuning.jsonl, a given chunk a tuning ran is not run again, an interrupted
 * run resumes, and one process or two, interrupted or not, give the same
 * numbers. */
static void test_sim_tuned_pool(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw_matrix_XXXXXX", dir2[] = "/tmp/sw_matrix_XXXXXX";
    assert_non_null(mkdtemp(dir));
    assert_non_null(mkdtemp(dir2));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "tiny.ini", SIMTUNE, &err), 0);
    /* old P1, P4; new P1, P4 at steal 1 and auto */
    assert_int_equal(m.ncells, 6);
    assert_true(m.size_volume);
    int tuned = 0;
    for (int i = 0; i < m.ncells; i++) {
        assert_int_equal(m.cells[i].image_w, 16);
        assert_non_null(strstr(m.cells[i].id, "/16x16/"));
        assert_non_null(strstr(m.cells[i].id, "/f3/step3/"));   /* warm-up 1, the default: no /w */
        tuned += sw_matrix_cell_tuned(&m, &m.cells[i]);
    }
    assert_int_equal(tuned, 2);       /* old and new at P = 4 with chunk = auto */
    char results[256], tuning[256], results2[256];
    snprintf(results, sizeof results, "%s/results.jsonl", dir);
    snprintf(tuning, sizeof tuning, "%s/tuning.jsonl", dir);
    snprintf(results2, sizeof results2, "%s/results.jsonl", dir2);
    sw_matrix_run_opts ro = { .out_dir = dir, .jobs = 2, .max_cells = 3 };
    sw_matrix_run_stats st;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_STOPPED);
    ro.max_cells = 0;
    ro.resume = 1;
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.failed, 0);
    json_t *ids = json_object();
    assert_int_equal(check_results(results, ids), 6);
    json_decref(ids);
    int nt;
    json_t *a = steady_by_id(results, &nt);
    assert_int_equal(nt, 2);
    /* the candidates: old's 2, 4, 8 at least, new's 1 and 2 at least, each
     * once, each marked */
    FILE *f = fopen(tuning, "r");
    assert_non_null(f);
    char *line = NULL;
    size_t cap = 0;
    int nc = 0, steal1 = 0;
    while (getline(&line, &cap, f) > 0) {
        json_t *rec = json_loads(line, 0, NULL);
        assert_non_null(rec);
        assert_non_null(json_object_get(rec, "tuning_candidate"));
        assert_string_equal(json_string_value(json_object_get(json_object_get(rec, "config"), "chunk_source")), "given");
        const char *id = json_string_value(json_object_get(rec, "cell"));
        if (strstr(id, "/new/P4/") && strstr(id, "steal=1/")) {
            /* the given-chunk cell new P4 steal 1 is this run, not a second one */
            steal1 = 1;
            json_t *fa = json_object_get(json_object_get(rec, "result"), "frame_ms_all");
            double ms = (json_number_value(json_array_get(fa, 1)) + json_number_value(json_array_get(fa, 2))) / 2;
            assert_true(fabs(ms - json_real_value(json_object_get(a, id))) < 1e-9);
        }
        nc++;
        json_decref(rec);
    }
    free(line);
    fclose(f);
    assert_true(nc >= 5);
    assert_true(steal1);
    /* resuming the finished matrix runs nothing, no candidate either */
    assert_int_equal(sw_matrix_run(&m, &ro, &st, &err), SW_MATRIX_OK);
    assert_int_equal(st.run, 0);
    assert_int_equal(st.tuning_runs, 0);
    assert_int_equal(st.skipped, 6);
    /* one process, uninterrupted, fresh folder: the same numbers */
    sw_matrix_run_opts ro2 = { .out_dir = dir2, .jobs = 1 };
    assert_int_equal(sw_matrix_run(&m, &ro2, &st, &err), SW_MATRIX_OK);
    json_t *b = steady_by_id(results2, &nt);
    assert_int_equal(json_object_size(b), 6);
    const char *k;
    json_t *v;
    json_object_foreach(a, k, v) {
        json_t *w = json_object_get(b, k);
        assert_non_null(w);
        assert_true(json_real_value(v) == json_real_value(w));
    }
    json_decref(a);
    json_decref(b);
    sw_matrix_free(&m);
    rm_rf(dir);
    rm_rf(dir2);
}

static void test_shipped_matrices(void **state)
{
    (void)state;
    static const struct { const char *path; int cells; } files[] = {
        { "harness/matrices/quick.ini", 5 },           /* serial + old x 2 + new x 2 */
        { "harness/matrices/speedup.ini", 3 * 11 },    /* per size: serial + 5 old + 5 new */
        { "harness/matrices/chunks.ini", 14 },         /* 7 old chunks + 7 new steal chunks */
        { "harness/matrices/bench-parallel.ini", 10 },
        { "harness/matrices/sim-misses.ini", 2 * 6 },       /* old, new x P = 1..32 */
        { "harness/matrices/sim-lines.ini", 2 * 5 },        /* old, new x 5 line sizes at P = 32 */
        { "harness/matrices/sim-workingset.ini", 2 * 4 },   /* old, new x 4 P, 11 sizes a pass */
        { "harness/matrices/sim-svm.ini", 2 * 2 * 6 },      /* 2 sizes x old, new x 6 P */
        { "harness/matrices/sim-machines.ini", 5 * 2 * 4 }, /* 5 machines x old, new x 4 P */
        { "harness/matrices/paper-fig4-6.ini", 3 * 3 * 6 },     /* 3 heads x 3 machines x 6 P, old */
        { "harness/matrices/paper-fig7.ini", 6 },
        { "harness/matrices/paper-fig8-17.ini", 2 * 5 },        /* old, new x 5 lines at P = 32 */
        { "harness/matrices/paper-fig9-18.ini", 2 * 6 },        /* 512: old, new x 6 P */
        { "harness/matrices/paper-fig9-18-heads.ini", 3 * 2 },  /* 3 heads x old, new at P = 32 */
        { "harness/matrices/paper-fig12-14.ini", 3 * 2 * 3 * 6 },
        { "harness/matrices/paper-fig15.ini", 2 * 2 * 4 },     /* P = 1, 8, 16, 32 */
        { "harness/matrices/paper-fig16.ini", 2 * 6 },
        { "harness/matrices/paper-fig19.ini", 2 * 5 },          /* P = 1..16 */
        { "harness/matrices/paper-fig20-22.ini", 3 * 2 * 6 },
        { "harness/matrices/paper-s42-profiling.ini", 2 * 4 },  /* new, new-noprofile x 4 P */
        { "harness/matrices/paper-s43-partition.ini", 3 * 4 },  /* old, new, new-serialpart x 4 P */
        { "harness/matrices/paper-s44-steal.ini", 3 },          /* old, new x steal 1 and auto at P = 32 */
    };
    for (size_t i = 0; i < SW_ARRAY_LEN(files); i++) {
        sw_matrix m;
        sw_error err = { { 0 }, 0 };
        if (sw_matrix_load(&m, files[i].path, &err) != 0)
            fail_msg("%s: %s", files[i].path, err.msg);
        assert_int_equal(m.ncells, files[i].cells);
        if (strstr(files[i].path, "bench-parallel")) {
            assert_int_equal(m.rounds, 9);   /* interleaved rounds, one rep each */
            assert_int_equal(m.reps, 1);
            assert_int_equal(m.frames, 60);
        } else if (m.sim) {
            assert_int_equal(m.rounds, 1);   /* deterministic */
        } else {
            /* every shipped native matrix runs in interleaved rounds */
            assert_true(m.rounds >= 3);
            assert_int_equal(m.reps, 1);
            if (strstr(files[i].path, "quick"))
                assert_int_equal(m.rounds, 15);
        }
        if (strstr(files[i].path, "/paper-")) {
            /* the paper's scale: >= 10 steady frames after the first ones
             * apart, images of the volume's size, both variants tuned */
            assert_true(m.frames - m.warmup >= 10 && m.warmup >= 1);
            assert_true(m.size_volume);
            assert_true(m.ntune_procs > 0);
        }
        sw_matrix_free(&m);
    }
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_bad_files),
    cmocka_unit_test(test_scene_key),
    cmocka_unit_test(test_rounds_key),
    cmocka_unit_test(test_expand),
    cmocka_unit_test(test_run_and_resume),
    cmocka_unit_test(test_rounds_run_and_resume),
    cmocka_unit_test(test_failed_cells),
    cmocka_unit_test(test_sim_bad_files),
    cmocka_unit_test(test_sim_expand),
    cmocka_unit_test(test_sim_run_and_resume),
    cmocka_unit_test(test_sim_tuned_pool),
    cmocka_unit_test(test_shipped_matrices),
};

SW_TEST_MAIN("matrix", tests)
