/* sw_tune: the search over deterministic cost functions with a fake clock,
 * the median interval, the per-host store and the simulated machines' store
 * under a temporary XDG_CONFIG_HOME, and `tune --machine` on the simulator. */
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_test.h"
#include "sw_commands.h"
#include "sw_tune.h"

/* A cost function and its clock: each call costs `per_call` fake seconds. */
typedef struct fake {
    double t, per_call;
    int kind;                  /* 0 convex, 1 flat, 2 convex + noise */
    int best;                  /* true minimum */
    double noise;
    uint64_t rng;
    int calls;
    int max_chunk_seen;
} fake;

static double fake_uniform(fake *f)
{
    f->rng ^= f->rng >> 12;
    f->rng ^= f->rng << 25;
    f->rng ^= f->rng >> 27;
    return (double)((f->rng * 0x2545F4914F6CDD1DULL) >> 11) / 9007199254740992.0;
}

static double fake_true(const fake *f, int chunk)
{
    double d = chunk - f->best;
    switch (f->kind) {
    case 1: return 10.0;
    case 2: return 20.0 + d * d / 10.0;
    default: return 5.0 + d * d;
    }
}

static int fake_cost(void *ctx, int chunk, double *ms, sw_error *err)
{
    (void)err;
    fake *f = ctx;
    f->t += f->per_call;
    f->calls++;
    if (chunk > f->max_chunk_seen)
        f->max_chunk_seen = chunk;
    *ms = fake_true(f, chunk) + (f->kind == 2 ? f->noise * (2 * fake_uniform(f) - 1) : 0);
    return 0;
}

static double fake_clock(void *ctx)
{
    return ((fake *)ctx)->t;
}

static void params_for(sw_tune_params *p, fake *f, int start, int hi)
{
    sw_tune_params_default(p);
    p->start = start;
    p->lo = 1;
    p->hi = hi;
    p->cost = fake_cost;
    p->clock = fake_clock;
    p->ctx = f;
    p->seed = 42;
}

static int point_of(const sw_tune_result *r, int chunk)
{
    for (int i = 0; i < r->npts; i++)
        if (r->pts[i].chunk == chunk)
            return i;
    return -1;
}

static void test_median_ci(void **state)
{
    (void)state;
    double v[20], lo, hi, cov;
    for (int i = 0; i < 20; i++)
        v[i] = 20 - i;         /* unsorted on purpose */
    /* n = 20: P(X <= 5) = 0.0207, so [x_(6), x_(15)] covers at 95.9% */
    sw_tune_median_ci(v, 20, 0.95, &lo, &hi, &cov);
    assert_float_equal(lo, 6, 1e-12);
    assert_float_equal(hi, 15, 1e-12);
    assert_true(cov >= 0.95 && cov < 0.97);
    /* n = 6: only [min, max], 1 - 2/64 */
    sw_tune_median_ci(v, 6, 0.95, &lo, &hi, &cov);
    assert_float_equal(lo, 15, 1e-12);
    assert_float_equal(hi, 20, 1e-12);
    assert_float_equal(cov, 1 - 2.0 / 64, 1e-12);
    /* n = 3: the full range, short of 95% */
    sw_tune_median_ci(v, 3, 0.95, &lo, &hi, &cov);
    assert_float_equal(cov, 0.75, 1e-12);
    sw_tune_median_ci(v, 1, 0.95, &lo, &hi, &cov);
    assert_float_equal(lo, 20, 1e-12);
    assert_float_equal(cov, 0, 1e-12);
}

static void test_convex_finds_minimum(void **state)
{
    (void)state;
    fake f = { .per_call = 0.1, .kind = 0, .best = 11 };
    sw_tune_params p;
    params_for(&p, &f, 8, 128);
    sw_tune_result r;
    assert_int_equal(sw_tune_search(&p, &r, NULL), 0);
    assert_int_equal(r.pts[r.best].chunk, 11);
    assert_int_equal(r.chosen, r.best);
    assert_true(r.separated);
    assert_int_equal(r.nclose, 0);
    assert_false(r.budget_hit);
    /* coarse grid: every power of two up to hi, and hi itself */
    for (int c = 1; c <= 128; c *= 2)
        assert_true(point_of(&r, c) >= 0);
    /* the fine stages refined between the powers: 12 (8..16), then 10, 11 */
    assert_true(point_of(&r, 12) >= 0);
    assert_int_equal(r.pts[point_of(&r, 11)].stage > 0, 1);
    assert_int_equal(f.calls, r.samples);
    /* points clearly worse than the best stop being measured early */
    assert_true(r.pts[point_of(&r, 128)].n < p.max_reps);
    assert_true(r.pts[point_of(&r, 128)].dropped);
    char text[200];
    sw_tune_decision_text(&r, text, sizeof text);
    assert_non_null(strstr(text, "separated"));
    sw_tune_result_free(&r);
}

static void test_flat_reports_within_noise(void **state)
{
    (void)state;
    fake f = { .per_call = 0.1, .kind = 1, .best = 11 };
    sw_tune_params p;
    params_for(&p, &f, 8, 64);
    p.max_reps = 8;
    sw_tune_result r;
    assert_int_equal(sw_tune_search(&p, &r, NULL), 0);
    assert_false(r.separated);
    /* every other candidate ties with the best */
    assert_int_equal(r.nclose, r.npts - 1);
    for (int i = 0; i < r.npts; i++)
        assert_true(r.pts[i].n <= p.max_reps);
    /* nothing beats the model default beyond noise: keep it */
    assert_int_equal(r.pts[r.chosen].chunk, 8);
    char text[200];
    sw_tune_decision_text(&r, text, sizeof text);
    assert_non_null(strstr(text, "within noise of"));
    assert_non_null(strstr(text, "kept the model default 8"));
    sw_tune_result_free(&r);
}

static void test_noisy_within_noise_of_true_best(void **state)
{
    (void)state;
    /* noise of +-1 ms: a chunk within 3 of 11 costs at most 0.9 ms more
     * than the best, i.e. within the noise */
    for (uint64_t seed = 1; seed <= 8; seed++) {
        fake f = { .per_call = 0.1, .kind = 2, .best = 11, .noise = 1.0, .rng = seed * 7919 };
        sw_tune_params p;
        params_for(&p, &f, 8, 128);
        p.seed = seed;
        sw_tune_result r;
        assert_int_equal(sw_tune_search(&p, &r, NULL), 0);
        int c = r.pts[r.best].chunk, ch = r.pts[r.chosen].chunk;
        assert_true(fake_true(&f, c) - fake_true(&f, 11) <= f.noise);
        assert_true(fake_true(&f, ch) - fake_true(&f, 11) <= f.noise);
        /* the far-off powers of two are measured, and lose */
        assert_true(r.pts[point_of(&r, 64)].median > r.pts[r.best].median + 100);
        sw_tune_result_free(&r);
    }
}

static void test_budget_stops(void **state)
{
    (void)state;
    fake f = { .per_call = 1.0, .kind = 2, .best = 11, .noise = 1.0, .rng = 3 };
    sw_tune_params p;
    params_for(&p, &f, 8, 128);
    p.budget_s = 10;
    sw_tune_result r;
    assert_int_equal(sw_tune_search(&p, &r, NULL), 0);
    assert_true(r.budget_hit);
    assert_true(r.samples <= 10);
    assert_true(r.elapsed_s <= 10 + 1e-9);
    assert_int_equal(r.samples, f.calls);
    char text[200];
    sw_tune_decision_text(&r, text, sizeof text);
    assert_non_null(strstr(text, "budget"));
    /* the model default is measured first */
    assert_true(r.pts[point_of(&r, 8)].n >= 1);
    sw_tune_result_free(&r);

    /* a budget too small for anything still yields the model default */
    fake g = { .per_call = 5.0, .kind = 0, .best = 11 };
    params_for(&p, &g, 8, 128);
    p.budget_s = 1;
    assert_int_equal(sw_tune_search(&p, &r, NULL), 0);
    assert_int_equal(r.samples, 1);
    assert_int_equal(r.pts[r.best].chunk, 8);
    assert_false(r.separated);
    sw_tune_result_free(&r);
}

static void test_sweep_measures_given(void **state)
{
    (void)state;
    static const int list[] = { 1, 2, 4, 8, 16, 32, 64 };
    fake f = { .per_call = 0.1, .kind = 0, .best = 11 };
    sw_tune_params p;
    params_for(&p, &f, 8, 128);
    p.sweep = list;
    p.nsweep = 7;
    p.min_reps = p.max_reps = 6;
    sw_tune_result r;
    assert_int_equal(sw_tune_search(&p, &r, NULL), 0);
    assert_int_equal(r.npts, 7);
    for (int i = 0; i < 7; i++)
        assert_int_equal(r.pts[i].chunk, list[i]);
    assert_int_equal(r.pts[r.best].chunk, 8);   /* 9 + 5 beats 25 + 5 */
    assert_true(r.separated);
    assert_int_equal(f.max_chunk_seen, 64);
    /* min = max reps: every value gets the same samples, a fair comparison */
    for (int i = 0; i < 7; i++)
        assert_true(r.pts[i].n == 6);
    sw_tune_result_free(&r);
}

static void test_bad_params(void **state)
{
    (void)state;
    fake f = { .per_call = 0.1 };
    sw_tune_params p;
    params_for(&p, &f, 8, 128);
    p.lo = 10;
    p.hi = 5;
    sw_tune_result r;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_tune_search(&p, &r, &err), -1);
    assert_true(err.usage);
    assert_non_null(strstr(err.msg, "10..5"));
}

static void test_size_class(void **state)
{
    (void)state;
    assert_int_equal(sw_tune_size_class((int[3]){ 256, 256, 168 }), 256);
    assert_int_equal(sw_tune_size_class((int[3]){ 181, 217, 181 }), 256);
    assert_int_equal(sw_tune_size_class((int[3]){ 128, 128, 84 }), 128);
    assert_int_equal(sw_tune_size_class((int[3]){ 512, 512, 336 }), 512);
    assert_int_equal(sw_tune_size_class((int[3]){ 1, 1, 1 }), 1);
}

/* ---- the store, under a temporary config dir ---- */

static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(path);
}

static int store_setup(void **state)
{
    static char tmpl[64];
    snprintf(tmpl, sizeof tmpl, "/tmp/sw-test-tune-XXXXXX");
    if (!mkdtemp(tmpl))
        return -1;
    setenv("XDG_CONFIG_HOME", tmpl, 1);
    *state = tmpl;
    return 0;
}

static int store_teardown(void **state)
{
    nftw(*state, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
    unsetenv("XDG_CONFIG_HOME");
    return 0;
}

static void test_store_round_trip(void **state)
{
    const char *dir = *state;
    const int dims[3] = { 256, 256, 168 };
    int chunk = 99;
    sw_chunk_source src = SW_CHUNK_GIVEN;
    sw_error err = { { 0 }, 0 };
    /* no store yet: the model default */
    assert_int_equal(sw_tune_lookup("new", "mri-brain-256", dims, 2, &chunk, &src, &err), 0);
    assert_int_equal(chunk, 0);
    assert_int_equal(src, SW_CHUNK_MODEL);

    sw_tune_entry e;
    memset(&e, 0, sizeof e);
    snprintf(e.variant, sizeof e.variant, "new");
    e.threads = 2;
    e.size_class = sw_tune_size_class(dims);
    e.chunk = 12;
    snprintf(e.dataset, sizeof e.dataset, "mri-brain-256");
    memcpy(e.dims, dims, sizeof e.dims);
    e.model_chunk = 7;
    e.median_ms = 13.25;
    /* longer than a libinih line: must still read back */
    snprintf(e.decision, sizeof e.decision, "within noise of %s", "1, 2, 4, 8, 9, 16, 32, 64, 128, 145, "
             "1, 2, 4, 8, 9, 16, 32, 64, 128, 145, 1, 2, 4, 8, 9, 16, 32, 64, 128, 145, 1, 2, 4, 8, 9, 16, 32, "
             "64, 128, 145, 1, 2, 4, 8, 9, 16, 32, 64, 128, 145, 1, 2, 4, 8, 9, 16, 32, 64, 128, 145");
    char path[4096];
    assert_int_equal(sw_tune_store(&e, path, sizeof path, &err), 0);
    assert_non_null(strstr(path, dir));
    assert_non_null(strstr(path, "/shearbench/tuned-"));
    assert_int_equal(access(path, R_OK), 0);

    /* a second entry, then replace the first: both kept, the first updated */
    sw_tune_entry e2 = e;
    snprintf(e2.variant, sizeof e2.variant, "old");
    e2.chunk = 4;
    assert_int_equal(sw_tune_store(&e2, NULL, 0, &err), 0);
    e.chunk = 16;
    assert_int_equal(sw_tune_store(&e, NULL, 0, &err), 0);

    assert_int_equal(sw_tune_lookup("new", NULL, dims, 2, &chunk, &src, &err), 0);
    assert_int_equal(chunk, 16);
    assert_int_equal(src, SW_CHUNK_TUNED);
    /* a similar volume of the same size class gets it too */
    assert_int_equal(sw_tune_lookup("new", "colin27", (int[3]){ 181, 217, 181 }, 2, &chunk, &src, &err), 0);
    assert_int_equal(chunk, 16);
    assert_int_equal(sw_tune_lookup("old", NULL, dims, 2, &chunk, &src, &err), 0);
    assert_int_equal(chunk, 4);
    /* other P, other size class: model default */
    assert_int_equal(sw_tune_lookup("new", NULL, dims, 4, &chunk, &src, &err), 0);
    assert_int_equal(chunk, 0);
    assert_int_equal(src, SW_CHUNK_MODEL);
    assert_int_equal(sw_tune_lookup("new", NULL, (int[3]){ 128, 128, 84 }, 2, &chunk, &src, &err), 0);
    assert_int_equal(src, SW_CHUNK_MODEL);

    /* human-readable, one section per key, no temporary left behind */
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char buf[4096];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    assert_non_null(strstr(buf, "[new threads=2 size=256]\nchunk = 16\n"));
    assert_non_null(strstr(buf, "[old threads=2 size=256]\nchunk = 4\n"));
    assert_non_null(strstr(buf, "dims = 256x256x168"));
    assert_null(strstr(strstr(buf, "[new") + 1, "[new"));
    char sdir[4096];
    snprintf(sdir, sizeof sdir, "%s/shearbench", dir);
    FILE *ls = NULL;
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "ls '%s'", sdir);
    ls = popen(cmd, "r");
    assert_non_null(ls);
    int files = 0;
    while (fgets(buf, sizeof buf, ls))
        files += !strstr(buf, ".tmp.");
    pclose(ls);
    assert_int_equal(files, 1);

    /* auto resolution as sw_engine_create does it */
    sw_variant_config vc;
    sw_variant_config_default(&vc);
    vc.kind = SW_VAR_NEW;
    vc.threads = 2;
    vc.chunk = SW_TUNE_AUTO;
    vc.steal_chunk = SW_TUNE_AUTO;
    assert_int_equal(sw_tune_resolve(&vc, dims, &err), 0);
    assert_int_equal(vc.steal_chunk, 16);
    assert_int_equal(vc.chunk, 0);
    assert_int_equal(vc.chunk_source, SW_CHUNK_TUNED);
    vc.threads = 3;
    vc.steal_chunk = SW_TUNE_AUTO;
    assert_int_equal(sw_tune_resolve(&vc, dims, &err), 0);
    assert_int_equal(vc.steal_chunk, 0);
    assert_int_equal(vc.chunk_source, SW_CHUNK_MODEL);
    vc.steal_chunk = 5;
    assert_int_equal(sw_tune_resolve(&vc, dims, &err), 0);
    assert_int_equal(vc.chunk_source, SW_CHUNK_GIVEN);

    /* a broken store is an error naming the file and the line */
    f = fopen(path, "a");
    assert_non_null(f);
    fputs("\n[bogus section]\nchunk = 3\n", f);
    fclose(f);
    assert_int_equal(sw_tune_lookup("new", NULL, dims, 2, &chunk, &src, &err), -1);
    assert_non_null(strstr(err.msg, path));
    assert_non_null(strstr(err.msg, "line"));
    vc.steal_chunk = SW_TUNE_AUTO;
    assert_int_equal(sw_tune_resolve(&vc, dims, &err), -1);
    assert_non_null(strstr(err.msg, "--steal-chunk auto"));
    f = fopen(path, "w");
    assert_non_null(f);
    fputs("[new threads=2 size=256]\nchunk = zero\n", f);
    fclose(f);
    assert_int_equal(sw_tune_lookup("new", NULL, dims, 2, &chunk, &src, &err), -1);
    assert_non_null(strstr(err.msg, "line 2"));
    assert_non_null(strstr(err.msg, "chunk 'zero'"));
}

/* ---- the store of values tuned on simulated machines ---- */

static void test_sim_store_round_trip(void **state)
{
    const char *dir = *state;
    int chunk = 99;
    sw_chunk_source src = SW_CHUNK_GIVEN;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_tune_sim_lookup("new", "sim-dsm", 32, "mri-brain-512", &chunk, &src, &err), 0);
    assert_int_equal(chunk, 0);
    assert_int_equal(src, SW_CHUNK_MODEL);
    char mkey[128];
    sw_tune_sim_machine_key("sim-dsm", 0, 0, 0, mkey, sizeof mkey);
    assert_string_equal(mkey, "sim-dsm");
    sw_tune_sim_machine_key("dash", 65536, 32, 2, mkey, sizeof mkey);
    assert_string_equal(mkey, "dash,cache=65536,line=32,assoc=2");

    sw_tune_sim_entry e;
    memset(&e, 0, sizeof e);
    snprintf(e.variant, sizeof e.variant, "new");
    snprintf(e.machine, sizeof e.machine, "sim-dsm");
    e.procs = 32;
    snprintf(e.dataset, sizeof e.dataset, "mri-brain-512");
    e.chunk = 3;
    e.model_chunk = 1;
    e.frame_ms = 41.5;
    e.frames = 10;
    e.step = 3;
    e.image_w = e.image_h = 512;
    snprintf(e.view, sizeof e.view, "130,-15");
    char path[4096];
    assert_int_equal(sw_tune_sim_store(&e, path, sizeof path, &err), 0);
    assert_non_null(strstr(path, dir));
    assert_non_null(strstr(path, "/shearbench/tuned-sim.ini"));
    sw_tune_sim_entry e2 = e;
    snprintf(e2.variant, sizeof e2.variant, "old");
    e2.chunk = 4;
    assert_int_equal(sw_tune_sim_store(&e2, NULL, 0, &err), 0);
    snprintf(e2.machine, sizeof e2.machine, "%s", mkey);     /* the dash with overrides: its own key */
    e2.chunk = 8;
    assert_int_equal(sw_tune_sim_store(&e2, NULL, 0, &err), 0);
    e.chunk = 5;                                              /* replaced, not added */
    if (sw_tune_sim_store(&e, NULL, 0, &err) != 0)
        fail_msg("%s", err.msg);

    assert_int_equal(sw_tune_sim_lookup("new", "sim-dsm", 32, "mri-brain-512", &chunk, &src, &err), 0);
    assert_int_equal(chunk, 5);
    assert_int_equal(src, SW_CHUNK_TUNED);
    assert_int_equal(sw_tune_sim_lookup("old", "sim-dsm", 32, "mri-brain-512", &chunk, &src, &err), 0);
    assert_int_equal(chunk, 4);
    assert_int_equal(sw_tune_sim_lookup("old", mkey, 32, "mri-brain-512", &chunk, &src, &err), 0);
    assert_int_equal(chunk, 8);
    /* keyed by the dataset itself, the machine and P: anything else is the model's */
    assert_int_equal(sw_tune_sim_lookup("new", "sim-dsm", 32, "mri-brain-256", &chunk, &src, &err), 0);
    assert_int_equal(src, SW_CHUNK_MODEL);
    assert_int_equal(sw_tune_sim_lookup("new", "sim-dsm", 16, "mri-brain-512", &chunk, &src, &err), 0);
    assert_int_equal(src, SW_CHUNK_MODEL);
    assert_int_equal(sw_tune_sim_lookup("new", "dash", 32, "mri-brain-512", &chunk, &src, &err), 0);
    assert_int_equal(src, SW_CHUNK_MODEL);
    /* the host store is another file */
    assert_int_equal(sw_tune_lookup("new", NULL, (int[3]){ 512, 512, 336 }, 32, &chunk, &src, &err), 0);
    assert_int_equal(src, SW_CHUNK_MODEL);

    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char buf[8192];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    assert_non_null(strstr(buf, "variant = new\nmachine = sim-dsm\nprocs = 32\ndataset = mri-brain-512\nchunk = 5\n"));
    assert_non_null(strstr(buf, "machine = dash,cache=65536,line=32,assoc=2\n"));
    assert_non_null(strstr(buf, "size = 512x512"));
    assert_non_null(strstr(buf, "[tuned 3]"));
    assert_null(strstr(buf, "[tuned 4]"));                   /* three keys, three sections */

    /* auto: tuned, model or given, as `sim` resolves it */
    sw_variant_config vc;
    sw_variant_config_default(&vc);
    vc.kind = SW_VAR_OLD;
    vc.threads = 32;
    vc.chunk = SW_TUNE_AUTO;
    vc.steal_chunk = SW_TUNE_AUTO;
    assert_int_equal(sw_tune_sim_resolve(&vc, "sim-dsm", "mri-brain-512", &err), 0);
    assert_int_equal(vc.chunk, 4);
    assert_int_equal(vc.steal_chunk, 0);
    assert_int_equal(vc.chunk_source, SW_CHUNK_TUNED);
    vc.chunk = SW_TUNE_AUTO;
    assert_int_equal(sw_tune_sim_resolve(&vc, "svm", "mri-brain-512", &err), 0);
    assert_int_equal(vc.chunk, 0);
    assert_int_equal(vc.chunk_source, SW_CHUNK_MODEL);
    vc.chunk = 2;
    assert_int_equal(sw_tune_sim_resolve(&vc, "sim-dsm", "mri-brain-512", &err), 0);
    assert_int_equal(vc.chunk, 2);
    assert_int_equal(vc.chunk_source, SW_CHUNK_GIVEN);

    /* a name that cannot be a section; a broken store names file and line */
    snprintf(e.dataset, sizeof e.dataset, "my head.nii");
    assert_int_equal(sw_tune_sim_store(&e, NULL, 0, &err), -1);
    assert_non_null(strstr(err.msg, "my head.nii"));
    f = fopen(path, "a");
    assert_non_null(f);
    fputs("\n[tuned 9]\nvariant = new\nmachine = sim-dsm\nprocs = x\n", f);
    fclose(f);
    assert_int_equal(sw_tune_sim_lookup("new", "sim-dsm", 32, "mri-brain-512", &chunk, &src, &err), -1);
    assert_non_null(strstr(err.msg, path));
    assert_non_null(strstr(err.msg, "line"));
    vc.chunk = SW_TUNE_AUTO;
    assert_int_equal(sw_tune_sim_resolve(&vc, "sim-dsm", "mri-brain-512", &err), -1);
    assert_non_null(strstr(err.msg, "--chunk auto"));
    f = fopen(path, "w");
    assert_non_null(f);
    fputs("[tuned 1]\nvariant = new\nprocs = 4\ndataset = d\nchunk = 3\n", f);
    fclose(f);
    assert_int_equal(sw_tune_sim_lookup("new", "sim-dsm", 4, "d", &chunk, &src, &err), -1);
    assert_non_null(strstr(err.msg, "[tuned 1] has no machine"));
}

static int run_tune(const char *const *args)
{
    char *argv[32];
    int argc = 0;
    argv[argc++] = (char *)"tune";
    for (; args[argc - 1]; argc++)
        argv[argc] = (char *)args[argc - 1];
    argv[argc] = NULL;
    fflush(stdout);
    return sw_cmd_tune(argc, argv);
}

static void read_file(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    size_t n = fread(buf, 1, cap - 1, f);
    fclose(f);
    buf[n] = '\0';
}

/* `tune --machine M --procs P`: a deterministic search on the simulator,
 * the same choice every run, stored where `sim --steal-chunk auto` finds it;
 * usage errors exit 2. */
static void test_sim_tune_command(void **state)
{
    const char *dir = *state;
    static const char *const search[] = { "--machine", "sim-dsm", "--procs", "3", "--dataset", "mri-brain-128",
                                          "--variant", "new", "--frames", "2", "--size", "64", NULL };
    assert_int_equal(run_tune(search), 0);
    char path[4096], a[8192], b[8192];
    snprintf(path, sizeof path, "%s/shearbench/tuned-sim.ini", dir);
    read_file(path, a, sizeof a);
    const char *sec = strstr(a, "variant = new\nmachine = sim-dsm\nprocs = 3\ndataset = mri-brain-128\nchunk = ");
    assert_non_null(sec);
    assert_non_null(strstr(a, "frames = 2"));
    assert_non_null(strstr(a, "size = 64x64"));
    assert_int_equal(run_tune(search), 0);
    read_file(path, b, sizeof b);
    /* the same file but for the time stamp */
    char *wa = strstr(a, "when = "), *wb = strstr(b, "when = ");
    assert_non_null(wa);
    assert_non_null(wb);
    *wa = *wb = '\0';
    assert_string_equal(a, b);
    int chunk = 0;
    sw_chunk_source src;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_tune_sim_lookup("new", "sim-dsm", 3, "mri-brain-128", &chunk, &src, &err), 0);
    assert_int_equal(src, SW_CHUNK_TUNED);
    assert_true(chunk >= 1);
    /* a sweep measures the values given and picks among them */
    static const char *const sweep[] = { "--machine", "sim-dsm", "--procs", "2", "--dataset", "mri-brain-128",
                                         "--variant", "old", "--frames", "1", "--size", "64", "--chunks", "3,5",
                                         NULL };
    assert_int_equal(run_tune(sweep), 0);
    assert_int_equal(sw_tune_sim_lookup("old", "sim-dsm", 2, "mri-brain-128", &chunk, &src, &err), 0);
    assert_true(chunk == 3 || chunk == 5);
    static const char *const no_procs[] = { "--machine", "sim-dsm", "--dataset", "mri-brain-128", "--variant",
                                            "new", NULL };
    static const char *const threads[] = { "--machine", "sim-dsm", "--procs", "2", "--threads", "2",
                                           "--dataset", "mri-brain-128", "--variant", "new", NULL };
    static const char *const procs_only[] = { "--procs", "2", "--dataset", "mri-brain-128", "--variant", "new",
                                              NULL };
    static const char *const bad_machine[] = { "--machine", "no-such-machine", "--procs", "2", "--dataset",
                                               "mri-brain-128", "--variant", "new", NULL };
    assert_int_equal(run_tune(no_procs), 2);
    assert_int_equal(run_tune(threads), 2);
    assert_int_equal(run_tune(procs_only), 2);
    assert_true(run_tune(bad_machine) != 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_median_ci),
    cmocka_unit_test(test_convex_finds_minimum),
    cmocka_unit_test(test_flat_reports_within_noise),
    cmocka_unit_test(test_noisy_within_noise_of_true_best),
    cmocka_unit_test(test_budget_stops),
    cmocka_unit_test(test_sweep_measures_given),
    cmocka_unit_test(test_bad_params),
    cmocka_unit_test(test_size_class),
    cmocka_unit_test_setup_teardown(test_store_round_trip, store_setup, store_teardown),
    cmocka_unit_test_setup_teardown(test_sim_store_round_trip, store_setup, store_teardown),
    cmocka_unit_test_setup_teardown(test_sim_tune_command, store_setup, store_teardown),
};

SW_TEST_MAIN("tune", tests)
