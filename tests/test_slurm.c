/* Matrices as Slurm job arrays, without a cluster: the plan, a task's run
 * options, submissions sbatch cannot take, and the merge of shards (torn
 * lines, duplicates, failed cells, shards of another matrix). The real
 * cluster is tests/slurm/check-slurm.sh (make check-slurm). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <jansson.h>

#include "sw_matrix.h"
#include "sw_slurm.h"
#include "sw_test.h"
#include "sw_test_fs.h"

#define NATIVE "[matrix]\nname = sl\ndatasets = checker-16, slab-20\nvariants = serial, new\nthreads = 1, 2\n" \
               "frames = 2\nreps = 1\nwarmup = 0\nrounds = 3\n"
#define SIM "[matrix]\nname = slsim\ndatasets = checker-16\nvariants = old, new\nframes = 1\n[sim]\n" \
            "machines = sim-dsm\nprocs = 1, 4\n"

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void load(const char *dir, const char *name, const char *text, sw_matrix *m, char *path, size_t n)
{
    snprintf(path, n, "%s/%s", dir, name);
    write_text(path, text);
    sw_error err = { { 0 }, 0 };
    if (sw_matrix_load(m, path, &err) != 0)
        fail_msg("%s", err.msg);
}

static void test_plan(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-slurm-XXXXXX", path[512];
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    load(dir, "n.ini", NATIVE, &m, path, sizeof path);
    sw_slurm_plan p;
    assert_int_equal(sw_slurm_plan_make(&m, &p, &err), 0);
    /* per dataset: serial P=1, new P=1, new P=2 = 3 cells; 2 datasets x 3 rounds */
    assert_int_equal(m.ncells, 6);
    assert_int_equal(p.ntasks, 6);
    assert_int_equal(p.nunits, 18);
    for (int t = 0; t < p.ntasks; t++) {
        assert_int_equal(p.task_start[t + 1] - p.task_start[t], 3);
        int u0 = p.task_start[t];
        for (int u = u0; u < p.task_start[t + 1]; u++) {
            /* one dataset and one round a task */
            assert_string_equal(m.cells[p.unit_cell[u]].dataset, m.cells[p.unit_cell[u0]].dataset);
            assert_int_equal(p.unit_round[u], p.unit_round[u0]);
        }
    }
    assert_int_equal(p.unit_round[p.task_start[1]], 2);
    assert_string_equal(m.cells[p.unit_cell[p.task_start[3]]].dataset, "slab-20");
    sw_slurm_plan_free(&p);
    sw_matrix_free(&m);

    load(dir, "s.ini", SIM, &m, path, sizeof path);
    assert_int_equal(sw_slurm_plan_make(&m, &p, &err), 0);
    assert_int_equal(p.ntasks, m.ncells);           /* a simulated cell a task */
    assert_int_equal(p.nunits, m.ncells);
    sw_slurm_plan_free(&p);
    sw_matrix_free(&m);
    rm_rf(dir);
}

/* A results folder submitted without sbatch on PATH: the script and the
 * manifest are written, the error says sbatch is missing. */
static void submit_without_sbatch(const sw_matrix *m, const char *mpath, const char *out)
{
    char *old = getenv("PATH") ? strdup(getenv("PATH")) : NULL;
    setenv("PATH", "/nonexistent", 1);
    sw_slurm_opts so = { .partition = "batch", .time = "00:10:00" };
    sw_error err = { { 0 }, 0 };
    FILE *sink = fopen("/dev/null", "w");
    int rc = sw_slurm_submit(m, mpath, out, &so, sink, &err);
    fclose(sink);
    if (old) {
        setenv("PATH", old, 1);
        free(old);
    }
    assert_int_equal(rc, -1);
    assert_non_null(strstr(err.msg, "sbatch is not on PATH"));
    assert_non_null(strstr(err.msg, "slurm/matrix.sbatch"));
}

static void test_submit_refusals(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-slurm-XXXXXX", path[512], out[600], p2[512];
    assert_non_null(mkdtemp(dir));
    sw_matrix m, m2;
    sw_error err = { { 0 }, 0 };
    load(dir, "n.ini", NATIVE, &m, path, sizeof path);
    snprintf(out, sizeof out, "%s/res", dir);
    submit_without_sbatch(&m, path, out);
    char f[800];
    snprintf(f, sizeof f, "%s/slurm/matrix.sbatch", out);
    char *script = slurp(f);
    assert_non_null(strstr(script, "#SBATCH --array=0-5\n"));
    assert_non_null(strstr(script, "#SBATCH --exclusive\n"));
    assert_non_null(strstr(script, "#SBATCH --partition=batch\n"));
    assert_non_null(strstr(script, "#SBATCH --time=00:10:00\n"));
    assert_non_null(strstr(script, "--task \"$SLURM_ARRAY_TASK_ID\""));
    free(script);
    snprintf(f, sizeof f, "%s/slurm/manifest.json", out);
    json_t *man = json_load_file(f, 0, NULL);
    assert_non_null(man);
    assert_int_equal(json_integer_value(json_object_get(man, "tasks")), 6);
    assert_int_equal(json_array_size(json_object_get(man, "jobs")), 0);   /* nothing submitted */
    json_decref(man);

    /* a simulator matrix: a cell a task, one CPU each, several share a node */
    load(dir, "s.ini", SIM, &m2, p2, sizeof p2);
    char out2[700];
    snprintf(out2, sizeof out2, "%s/res-sim", dir);
    submit_without_sbatch(&m2, p2, out2);
    snprintf(f, sizeof f, "%s/slurm/matrix.sbatch", out2);
    script = slurp(f);
    char arr[64];
    snprintf(arr, sizeof arr, "#SBATCH --array=0-%d\n", m2.ncells - 1);
    assert_non_null(strstr(script, arr));
    assert_non_null(strstr(script, "#SBATCH --cpus-per-task=1\n"));
    assert_null(strstr(script, "--exclusive"));
    free(script);

    /* another matrix into the first folder */
    sw_slurm_opts so = { 0 };
    assert_int_equal(sw_slurm_submit(&m2, p2, out, &so, stdout, &err), -1);
    assert_non_null(strstr(err.msg, "holds the Slurm run of matrix 'sl'"));
    sw_matrix_free(&m2);

    /* options that would break the script */
    so.partition = "a'b";
    assert_int_equal(sw_slurm_submit(&m, path, out, &so, stdout, &err), -1);
    assert_non_null(strstr(err.msg, "--partition"));
    assert_int_equal(err.usage, 1);
    so.partition = NULL;

    /* a fresh submission over recorded shards */
    snprintf(f, sizeof f, "%s/shards/0.jsonl", out);
    char sum[17];
    assert_int_equal(sw_slurm_checksum(path, sum, &err), 0);
    char line[1400];
    snprintf(line, sizeof line, "{\"matrix\":\"sl\",\"cell\":\"%s\",\"round\":1,\"slurm\":{\"matrix_checksum\":\"%s\"}}\n",
             m.cells[0].id, sum);
    write_text(f, line);
    assert_int_equal(sw_slurm_submit(&m, path, out, &so, stdout, &err), -1);
    assert_non_null(strstr(err.msg, "--resume"));
    sw_matrix_free(&m);
    rm_rf(dir);
}

static void test_task_prepare(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-slurm-XXXXXX", path[512], out[600];
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    load(dir, "n.ini", NATIVE, &m, path, sizeof path);
    snprintf(out, sizeof out, "%s/res", dir);
    submit_without_sbatch(&m, path, out);
    setenv("SLURM_ARRAY_JOB_ID", "4711", 1);
    setenv("SLURMD_NODENAME", "node07", 1);
    sw_slurm_task t;
    sw_matrix_run_opts ro = { 0 };
    assert_int_equal(sw_slurm_task_prepare(&m, path, out, 4, &t, &ro, &err), 0);
    assert_non_null(strstr(ro.results, "/shards/4.jsonl"));
    assert_int_equal(ro.resume, 1);
    int n = 0;
    for (int i = 0; i < m.ncells * 3; i++)
        n += ro.only[i];
    assert_int_equal(n, 3);
    /* task 4 = second dataset, round 2: cells 3..5, round index 1 */
    for (int i = 3; i < 6; i++)
        assert_int_equal(ro.only[i * 3 + 1], 1);
    json_t *sl = json_object_get(ro.extra, "slurm");
    assert_int_equal(json_integer_value(json_object_get(sl, "job_id")), 4711);
    assert_int_equal(json_integer_value(json_object_get(sl, "array_task_id")), 4);
    assert_string_equal(json_string_value(json_object_get(sl, "node")), "node07");
    sw_slurm_task_free(&t);
    assert_int_equal(sw_slurm_task_prepare(&m, path, out, 6, &t, &ro, &err), -1);
    assert_non_null(strstr(err.msg, "tasks 0..5"));
    unsetenv("SLURM_ARRAY_JOB_ID");
    unsetenv("SLURMD_NODENAME");
    /* the matrix edited after submission */
    write_text(path, NATIVE "; edited\n");
    assert_int_equal(sw_slurm_task_prepare(&m, path, out, 0, &t, &ro, &err), -1);
    assert_non_null(strstr(err.msg, "not of 'sl'"));
    sw_matrix_free(&m);
    rm_rf(dir);
}

/* Shards as tasks would write them; collect merges and checks them. */
static void test_collect(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-slurm-XXXXXX", path[512], out[600], f[800];
    assert_non_null(mkdtemp(dir));
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    load(dir, "n.ini", NATIVE, &m, path, sizeof path);
    snprintf(out, sizeof out, "%s/res", dir);
    submit_without_sbatch(&m, path, out);
    char sum[17];
    assert_int_equal(sw_slurm_checksum(path, sum, &err), 0);
    /* every unit but one (cell 5, round 3), cell 0 round 1 twice (failed, then
     * ok), cell 1 round 1 also from a second host, a torn line in shard 2 */
    sw_slurm_plan p;
    assert_int_equal(sw_slurm_plan_make(&m, &p, &err), 0);
    for (int t = 0; t < p.ntasks; t++) {
        snprintf(f, sizeof f, "%s/shards/%d.jsonl", out, t);
        FILE *fp = fopen(f, "w");
        assert_non_null(fp);
        for (int u = p.task_start[t]; u < p.task_start[t + 1]; u++) {
            int c = p.unit_cell[u], r = p.unit_round[u];
            if (c == 5 && r == 3)
                continue;
            if (c == 0 && r == 1)
                fprintf(fp, "{\"matrix\":\"sl\",\"cell\":\"%s\",\"round\":1,\"status\":\"failed\",\"reason\":\"x\","
                            "\"host\":{\"hostname\":\"a\"},\"slurm\":{\"matrix_checksum\":\"%s\"}}\n", m.cells[c].id, sum);
            fprintf(fp, "{\"matrix\":\"sl\",\"cell\":\"%s\",\"round\":%d,\"host\":{\"hostname\":\"a\"},"
                        "\"slurm\":{\"matrix_checksum\":\"%s\"}}\n", m.cells[c].id, r, sum);
            if (c == 1 && r == 1)
                fprintf(fp, "{\"matrix\":\"sl\",\"cell\":\"%s\",\"round\":1,\"host\":{\"hostname\":\"b\"},"
                            "\"slurm\":{\"matrix_checksum\":\"%s\"}}\n", m.cells[c].id, sum);
        }
        if (t == 2)
            fprintf(fp, "{\"matrix\":\"sl\",\"cell\":\"%s\",\"ro", m.cells[0].id);
        fclose(fp);
    }
    char *log = NULL;
    size_t loglen = 0;
    FILE *lf = open_memstream(&log, &loglen);
    sw_slurm_collect_stats st;
    assert_int_equal(sw_slurm_collect(&m, path, out, lf, &st, &err), 0);
    fclose(lf);
    assert_int_equal(st.shards, 6);
    assert_int_equal(st.missing, 1);
    assert_int_equal(st.torn, 1);
    assert_int_equal(st.duplicates, 1);       /* cell 0's failed record gave way to its ok one */
    assert_int_equal(st.failed, 0);
    assert_non_null(strstr(log, "missing"));
    assert_non_null(strstr(log, "torn last line"));
    char cid[600];
    snprintf(cid, sizeof cid, "missing %s round 3 (task 5)", m.cells[5].id);
    assert_non_null(strstr(log, cid));
    free(log);
    snprintf(f, sizeof f, "%s/results.jsonl", out);
    char *res = slurp(f);
    assert_int_equal(count(res, "\n"), 17 + 1);   /* 17 units, one of them on two hosts */
    assert_int_equal(count(res, "\"failed\""), 0);
    free(res);

    /* a shard of another matrix: nothing merged, results.jsonl untouched */
    snprintf(f, sizeof f, "%s/shards/9.jsonl", out);
    write_text(f, "{\"matrix\":\"other\",\"cell\":\"x\",\"round\":1,\"slurm\":{\"matrix_checksum\":\"00\"}}\n");
    snprintf(f, sizeof f, "%s/results.jsonl", out);
    char *before = slurp(f);
    lf = fopen("/dev/null", "w");
    assert_int_equal(sw_slurm_collect(&m, path, out, lf, &st, &err), -1);
    fclose(lf);
    assert_non_null(strstr(err.msg, "shards/9.jsonl:1: a record of matrix 'other'"));
    assert_non_null(strstr(err.msg, "nothing merged"));
    char *after = slurp(f);
    assert_string_equal(before, after);
    free(before);
    free(after);

    /* status without a job submitted: every task listed, recorded counts from the shards */
    snprintf(f, sizeof f, "%s/shards/9.jsonl", out);
    unlink(f);
    log = NULL;
    lf = open_memstream(&log, &loglen);
    assert_int_equal(sw_slurm_status(out, lf, &err), 0);
    fclose(lf);
    assert_non_null(strstr(log, "5 of 6 tasks complete, 17 of 18 cell runs recorded"));
    assert_non_null(strstr(log, "not submitted"));
    free(log);
    sw_slurm_plan_free(&p);
    sw_matrix_free(&m);
    rm_rf(dir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_plan),
    cmocka_unit_test(test_submit_refusals),
    cmocka_unit_test(test_task_prepare),
    cmocka_unit_test(test_collect),
};

SW_TEST_MAIN("slurm", tests)
