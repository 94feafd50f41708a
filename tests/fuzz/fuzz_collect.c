/* A Slurm array's shards as `matrix --collect` merges them: the input is
 * shard 0 of a submission of a small matrix (made once, without sbatch),
 * merged by sw_slurm_collect. A merge that succeeds writes only whole
 * records, at most as many as the shard has lines. */
#include "fuzz_common.h"
#include "sw_slurm.h"

static sw_matrix mx;
static char mpath[600], out[600], shard[700], results[700];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *text = "[matrix]\nname = fz\ndatasets = checker-16\nvariants = serial, new\nthreads = 1, 2\n"
                       "frames = 1\nrounds = 2\n";
    snprintf(mpath, sizeof mpath, "%s", fuzz_file("m.ini", text, strlen(text)));
    snprintf(out, sizeof out, "%s/res", fuzz_dir());
    snprintf(shard, sizeof shard, "%s/shards/0.jsonl", out);
    snprintf(results, sizeof results, "%s/results.jsonl", out);
    sw_error err = { { 0 }, 0 };
    if (sw_matrix_load(&mx, mpath, &err) != 0) {
        fprintf(stderr, "fuzz_collect: %s\n", err.msg);
        abort();
    }
    char *path = getenv("PATH") ? strdup(getenv("PATH")) : NULL;
    setenv("PATH", "/nonexistent", 1);
    sw_slurm_opts so = { 0 };
    FILE *sink = fopen("/dev/null", "w");
    sw_slurm_submit(&mx, mpath, out, &so, sink, &err);   /* fails for want of sbatch: the manifest stays */
    fclose(sink);
    if (path) {
        setenv("PATH", path, 1);
        free(path);
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 256 * 1024)
        return 0;
    FILE *f = fopen(shard, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0)
        abort();
    unlink(results);
    size_t lines = 0;
    for (size_t i = 0; i < size; i++)
        lines += data[i] == '\n';
    sw_slurm_collect_stats st;
    sw_error err = { { 0 }, 0 };
    FILE *sink = fopen("/dev/null", "w");
    int rc = sw_slurm_collect(&mx, mpath, out, sink, &st, &err);
    fclose(sink);
    if (rc == 0) {
        FUZZ_REQUIRE((size_t)st.records <= lines && st.torn <= 1 && st.missing >= 0, "collect: %d records of %zu lines",
                     st.records, lines);
        struct stat sb;
        FUZZ_REQUIRE(stat(results, &sb) == 0, "collect: no results.jsonl");
        if (sb.st_size > 0) {
            FILE *r = fopen(results, "rb");
            FUZZ_REQUIRE(r && fseek(r, -1, SEEK_END) == 0 && fgetc(r) == '\n', "collect: a torn record written");
            fclose(r);
        }
    } else {
        FUZZ_REQUIRE(err.msg[0] && access(results, F_OK) != 0, "collect: failed without a message, or wrote");
    }
    return 0;
}
