/* Tests for kernels/sw_variants on the native team: every parallel variant,
 * thread count and chunk size renders images bit-identical to serial over a
 * view path that crosses all three principal axes in both compositing
 * directions, and at the exact views where a final row maps onto an
 * intermediate-row boundary; the area outside the footprint cleared by every
 * thread; edge cases (more threads than rows, empty volume, chunks larger
 * than a partition, one thread); a failing worker stops the frame without a
 * hang; the new variant's profile dump. Also run under TSan
 * (make SANITIZE=thread test). */
#include <dirent.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_test.h"

#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_render.h"
#include "sw_run.h"
#include "sw_variants.h"

#define IMG 96

/* Oblique and axis views: (principal axis, direction) covers all six
 * combinations for the matrix datasets; view_coverage asserts it. Two
 * consecutive pairs share their geometry (60,0 and 90,45; 0,60 and 45,45),
 * so the new variant partitions from a profile there. */
static const char *const path_views[] = {
    "0,0", "60,0", "90,45", "0,60", "45,45", "+x", "-y", "200,10",
};
#define NVIEWS ((int)SW_ARRAY_LEN(path_views))

static const int thread_counts[] = { 1, 2, 3, 4, 7, 8, 16 };
static const int chunk_sizes[] = { 1, 3, 8, 64 };
static const sw_variant_kind par_kinds[] = {
    SW_VAR_OLD, SW_VAR_NEW, SW_VAR_NEW_NOPROFILE, SW_VAR_NEW_NOSTEAL, SW_VAR_OLD_NOSTEAL,
};

/* A renderer and the serial images of a list of views. */
typedef struct refset {
    sw_renderer r;
    int nviews;
    sw_view views[16];
    float *ref[16];
    uint64_t sum[16];
    size_t nfloats;
} refset;

static void opts_for_test(sw_render_opts *o, int visible_grad)
{
    sw_render_opts_default(o);
    o->image_w = o->image_h = IMG;
    if (visible_grad) {
        /* constant gradient ramp: volumes without gradients (1x1x1, solid
         * interiors) still classify opaque, so the images are not empty */
        o->grad_ramp.n = 1;
        o->grad_ramp.x[0] = 0;
        o->grad_ramp.y[0] = 1.0f;
    }
}

static sw_image final_image(const sw_renderer *r)
{
    sw_image img = { r->opts.image_w, r->opts.image_h, r->final };
    return img;
}

static void refset_init(refset *rs, const char *dataset, const sw_render_opts *o,
                        const char *const *views, int nviews)
{
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    memset(rs, 0, sizeof *rs);
    int rc = sw_dataset_load(dataset, &vol, &err);
    if (rc)
        fprintf(stderr, "%s: %s\n", dataset, err.msg);
    assert_int_equal(rc, 0);
    rc = sw_renderer_init(&rs->r, &vol, o, &err);
    sw_volume_free(&vol);
    if (rc)
        fprintf(stderr, "%s: %s\n", dataset, err.msg);
    assert_int_equal(rc, 0);
    assert_true(nviews <= 16);
    rs->nviews = nviews;
    rs->nfloats = (size_t)o->image_w * (size_t)o->image_h * 4;
    sw_variant_config cfg;
    sw_variant_config_default(&cfg);
    sw_engine *e = sw_engine_create(&rs->r, &cfg, &err);
    assert_non_null(e);
    for (int i = 0; i < nviews; i++) {
        assert_int_equal(sw_view_parse(&rs->views[i], views[i], &err), 0);
        assert_int_equal(sw_engine_render(e, &rs->views[i], &err), 0);
        rs->ref[i] = malloc(rs->nfloats * sizeof(float));
        assert_non_null(rs->ref[i]);
        memcpy(rs->ref[i], rs->r.final, rs->nfloats * sizeof(float));
        sw_image img = final_image(&rs->r);
        rs->sum[i] = sw_image_checksum(&img);
    }
    sw_engine_destroy(e);
    /* the engine's serial frame is the plain serial renderer */
    sw_scratch s;
    assert_int_equal(sw_scratch_init(&s, &rs->r, &err), 0);
    assert_int_equal(sw_render_begin_frame(&rs->r, &rs->views[0], &err), 0);
    sw_render_frame_serial(&rs->r, &s);
    sw_scratch_free(&s);
    assert_memory_equal(rs->r.final, rs->ref[0], rs->nfloats * sizeof(float));
}

static void refset_free(refset *rs)
{
    for (int i = 0; i < rs->nviews; i++)
        free(rs->ref[i]);
    sw_renderer_free(&rs->r);
}

static double alpha_sum(const float *rgba, size_t nfloats)
{
    double s = 0;
    for (size_t i = 3; i < nfloats; i += 4)
        s += rgba[i];
    return s;
}

/* Renders every view with cfg and compares with the serial images; returns
 * the number of frames that partitioned (new variants). */
static int check_config(refset *rs, const sw_variant_config *cfg, const char *what)
{
    sw_error err = { { 0 }, 0 };
    sw_engine *e = sw_engine_create(&rs->r, cfg, &err);
    if (!e)
        fprintf(stderr, "%s: %s\n", what, err.msg);
    assert_non_null(e);
    int partitioned = 0;
    for (int i = 0; i < rs->nviews; i++) {
        /* poison the image: every pixel must be written by this frame */
        memset(rs->r.final, 0xff, rs->nfloats * sizeof(float));
        int rc = sw_engine_render(e, &rs->views[i], &err);
        if (rc)
            fprintf(stderr, "%s view %d: %s\n", what, i, err.msg);
        assert_int_equal(rc, 0);
        sw_image img = final_image(&rs->r);
        uint64_t sum = sw_image_checksum(&img);
        if (sum != rs->sum[i] || memcmp(rs->r.final, rs->ref[i], rs->nfloats * sizeof(float))) {
            fprintf(stderr, "%s view %d: image differs from serial\n", what, i);
            fail();
        }
        partitioned += sw_engine_frame(e)->partitioned;
    }
    sw_engine_destroy(e);
    return partitioned;
}

/* Principal axes and directions the views give for the renderer's volume. */
static void view_coverage(const refset *rs, int seen[3][2])
{
    memset(seen, 0, sizeof(int) * 6);
    for (int i = 0; i < rs->nviews; i++) {
        sw_factor f;
        sw_error err;
        assert_int_equal(sw_factor_compute(&f, &rs->views[i], rs->r.dim, rs->r.spacing,
                                           rs->r.opts.image_w, rs->r.opts.image_h, &err), 0);
        seen[f.c][f.k_step > 0]++;
    }
}

/* Frames of the view list that the new variant partitions from a profile
 * (sw_variants.c): a profile and a partition hold for the intermediate
 * image they were made in (principal axis and direction); a frame with no
 * partition for its view is profiled, as is every k-th frame after the last
 * profile; the frame after a profile of its view's geometry partitions. */
static int expected_partitions(const refset *rs, int k)
{
    int have_prof = 0, prof_geom = -1, have_part = 0, part_geom = -1, last = 0, n = 0;
    for (int i = 0; i < rs->nviews; i++) {
        sw_factor f;
        sw_error err;
        assert_int_equal(sw_factor_compute(&f, &rs->views[i], rs->r.dim, rs->r.spacing, rs->r.opts.image_w,
                                           rs->r.opts.image_h, &err), 0);
        const int geom = 2 * f.c + (f.k_step > 0);
        if (have_prof && prof_geom != geom)
            have_prof = 0;
        if (have_part && part_geom != geom)
            have_part = 0;
        const int need = have_prof, equal = !need && !have_part;
        const int profiled = equal || i - last >= k;
        if (need) {
            n++;
            have_prof = 0;
            have_part = 1;
            part_geom = geom;
        }
        if (profiled) {
            have_prof = 1;
            prof_geom = geom;
            last = i;
        }
    }
    return n;
}

static void matrix(const char *dataset, int visible_grad)
{
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, visible_grad);
    refset_init(&rs, dataset, &o, path_views, NVIEWS);
    int seen[3][2];
    view_coverage(&rs, seen);
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 2; d++) {
            if (!seen[c][d])
                fprintf(stderr, "%s: no view with principal axis %d direction %d\n", dataset, c, d);
            assert_true(seen[c][d] > 0);
        }
    /* the test means something only when the images are not empty */
    for (int i = 0; i < rs.nviews; i++)
        if (!(alpha_sum(rs.ref[i], rs.nfloats) > 10.0))
            fprintf(stderr, "%s view %s: alpha sum %g\n", dataset, path_views[i], alpha_sum(rs.ref[i], rs.nfloats));
    int partitioned = 0;
    for (size_t k = 0; k < SW_ARRAY_LEN(par_kinds); k++)
        for (size_t p = 0; p < SW_ARRAY_LEN(thread_counts); p++)
            for (size_t c = 0; c < SW_ARRAY_LEN(chunk_sizes); c++) {
                sw_variant_config cfg;
                sw_variant_config_default(&cfg);
                cfg.kind = par_kinds[k];
                cfg.threads = thread_counts[p];
                cfg.chunk = chunk_sizes[c];
                cfg.steal_chunk = chunk_sizes[c];
                /* profile every frame (k = 1) or every other frame (k = 2) */
                cfg.step = 30;
                cfg.profile_every = c % 2 ? 60 : 0;
                char what[160];
                snprintf(what, sizeof what, "%s %s P=%d chunk=%d", dataset,
                         sw_variant_names[cfg.kind], cfg.threads, chunk_sizes[c]);
                int np = check_config(&rs, &cfg, what);
                if (cfg.kind == SW_VAR_NEW || cfg.kind == SW_VAR_NEW_NOSTEAL) {
                    /* k = 1: every frame after one of the same geometry
                     * re-partitions; k = 2: about every other */
                    assert_int_equal(np, expected_partitions(&rs, c % 2 ? 2 : 1));
                    partitioned += np;
                } else {
                    assert_int_equal(np, 0);
                }
            }
    assert_true(partitioned > 0);
    refset_free(&rs);
}

static void test_matrix_brain(void **state) { (void)state; matrix("mri-brain-128", 0); }
static void test_matrix_phantom(void **state) { (void)state; matrix("phantom-ct-128", 0); }
static void test_matrix_checker(void **state) { (void)state; matrix("checker-32", 0); }
static void test_matrix_slab(void **state) { (void)state; matrix("slab-64x64x8", 0); }

/* Every variant at P = 16 and all chunk sizes against serial on `dataset`. */
static void all_variants_p(refset *rs, int P)
{
    for (size_t k = 0; k < SW_ARRAY_LEN(par_kinds); k++)
        for (size_t c = 0; c < SW_ARRAY_LEN(chunk_sizes); c++) {
            sw_variant_config cfg;
            sw_variant_config_default(&cfg);
            cfg.kind = par_kinds[k];
            cfg.threads = P;
            cfg.chunk = cfg.steal_chunk = chunk_sizes[c];
            cfg.profile_every = 0;
            char what[160];
            snprintf(what, sizeof what, "%s P=%d chunk=%d", sw_variant_names[cfg.kind], P,
                     chunk_sizes[c]);
            check_config(rs, &cfg, what);
        }
}

/* More threads than intermediate rows: 1x1x1 (ih 2 when axis-aligned) and
 * 4x4x4 at P = 16; most threads get empty ranges and empty warp bands. */
static void test_more_threads_than_rows(void **state)
{
    (void)state;
    static const char *const views[] = { "0,0", "60,0", "0,60", "45,45", "+x", "-y" };
    static const char *const sets[] = { "solid-1x1x1", "solid-4", "solid-1x16x1" };
    for (size_t d = 0; d < SW_ARRAY_LEN(sets); d++) {
        refset rs;
        sw_render_opts o;
        opts_for_test(&o, 1);
        refset_init(&rs, sets[d], &o, views, (int)SW_ARRAY_LEN(views));
        for (int i = 0; i < rs.nviews; i++) {
            sw_error err;
            assert_int_equal(sw_render_begin_frame(&rs.r, &rs.views[i], &err), 0);
            if (d < 2)
                assert_true(rs.r.f.ih < 16);
            assert_true(alpha_sum(rs.ref[i], rs.nfloats) > 0.5);
        }
        all_variants_p(&rs, 16);
        refset_free(&rs);
    }
}

/* The exact views where a final row maps exactly onto an intermediate-row
 * boundary (the inverse map's slopes are 6e-17 there), on the native team:
 * every variant at P = 2, 3, 5 against serial (tests/test_views.c sweeps
 * 360 frames about several axes on a deterministic backend). At 256 x 256
 * the brain's partition boundaries fall on such rows. */
static void test_exact_views(void **state)
{
    (void)state;
    static const char *const views[] = { "90,90", "180,180", "270,-90", "45,180", "150,180", "56,90" };
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    o.image_w = o.image_h = 256;
    refset_init(&rs, "mri-brain-128", &o, views, (int)SW_ARRAY_LEN(views));
    static const int Ps[] = { 2, 3, 5 };
    for (size_t k = 0; k < SW_ARRAY_LEN(par_kinds); k++)
        for (size_t p = 0; p < SW_ARRAY_LEN(Ps); p++) {
            sw_variant_config cfg;
            sw_variant_config_default(&cfg);
            cfg.kind = par_kinds[k];
            cfg.threads = Ps[p];
            cfg.profile_every = 0;
            char what[160];
            snprintf(what, sizeof what, "exact views %s P=%d", sw_variant_names[cfg.kind], Ps[p]);
            check_config(&rs, &cfg, what);
        }
    refset_free(&rs);
}

/* new-serialpart on the native team: the partition found one boundary after
 * the other is new's, frame by frame, and the images are serial's. */
static void test_serial_partition(void **state)
{
    (void)state;
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    static const char *const views[] = { "0,0", "10,0", "20,0", "60,0", "70,0" };
    refset_init(&rs, "mri-brain-128", &o, views, (int)SW_ARRAY_LEN(views));
    static const int Ps[] = { 2, 3, 7 };
    for (size_t p = 0; p < SW_ARRAY_LEN(Ps); p++) {
        sw_engine *e[2];
        sw_error err = { { 0 }, 0 };
        for (int k = 0; k < 2; k++) {
            sw_variant_config cfg;
            sw_variant_config_default(&cfg);
            cfg.kind = k ? SW_VAR_NEW_SERIALPART : SW_VAR_NEW;
            cfg.threads = Ps[p];
            cfg.profile_every = 0;
            check_config(&rs, &cfg, sw_variant_names[cfg.kind]);
            e[k] = sw_engine_create(&rs.r, &cfg, &err);
            assert_non_null(e[k]);
        }
        int partitioned = 0;
        for (int i = 0; i < rs.nviews; i++) {
            for (int k = 0; k < 2; k++)
                assert_int_equal(sw_engine_render(e[k], &rs.views[i], &err), 0);
            assert_int_equal(sw_engine_frame(e[0])->partitioned, sw_engine_frame(e[1])->partitioned);
            partitioned += sw_engine_frame(e[1])->partitioned;
            assert_memory_equal(sw_engine_bounds(e[0]), sw_engine_bounds(e[1]), (size_t)(Ps[p] + 1) * sizeof(int));
        }
        assert_int_equal(partitioned, 3);       /* 10,0 20,0 and 70,0 follow a view of their geometry */
        for (int k = 0; k < 2; k++)
            sw_engine_destroy(e[k]);
    }
    refset_free(&rs);
}

/* The final-image area outside the composited footprint is cleared by every
 * thread (interleaved final rows), not by the first and last band's owners;
 * the warp's work count is sampled pixels only, never those zero fills. */
static void test_outside_spread(void **state)
{
    (void)state;
    static const char *const views[] = { "0,0", "130,-15" };
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    o.image_w = o.image_h = 256;
    refset_init(&rs, "mri-brain-128", &o, views, (int)SW_ARRAY_LEN(views));
    for (int i = 0; i < rs.nviews; i++) {
        sw_variant_config cfg;
        sw_variant_config_default(&cfg);
        cfg.kind = SW_VAR_NEW;
        cfg.threads = 4;
        sw_error err = { { 0 }, 0 };
        sw_engine *e = sw_engine_create(&rs.r, &cfg, &err);
        assert_non_null(e);
        assert_int_equal(sw_engine_render(e, &rs.views[i], &err), 0);
        uint64_t lo = UINT64_MAX, hi = 0, cleared = 0, warped = 0;
        for (int t = 0; t < 4; t++) {
            const sw_thread_work *w = sw_engine_work(e, t);
            lo = SW_MIN(lo, w->cleared);
            hi = SW_MAX(hi, w->cleared);
            cleared += w->cleared;
            warped += w->warped;
        }
        fprintf(stderr, "DBGT view %s cleared %llu warped %llu\n", views[i], (unsigned long long)cleared, (unsigned long long)warped);
        /* rows above and below the brain's footprint (the bands take the
         * zeros up to their line-aligned row ends, sw_warp_impl.h: up to 15
         * pixels a row edge, not counted as cleared) */
        assert_true(cleared > 256 * 256 / 16);
        assert_true(warped + cleared <= 256 * 256);
        if (!(lo > 0 && hi < 2 * lo))
            fprintf(stderr, "view %s: cleared pixels per thread %llu .. %llu\n", views[i],
                    (unsigned long long)lo, (unsigned long long)hi);
        assert_true(lo > 0 && hi < 2 * lo);
        sw_engine_destroy(e);
    }
    refset_free(&rs);
}

/* An empty volume: no covered rows, every profile cost zero, the partition
 * falls back to equal (empty) ranges; the image is all zero. */
static void test_empty_volume(void **state)
{
    (void)state;
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    refset_init(&rs, "empty-16", &o, path_views, NVIEWS);
    for (int i = 0; i < rs.nviews; i++)
        for (size_t j = 0; j < rs.nfloats; j++)
            assert_true(rs.ref[i][j] == 0.0f);
    all_variants_p(&rs, 4);
    all_variants_p(&rs, 3);
    /* the new variant really profiled and partitioned a zero profile */
    sw_variant_config cfg;
    sw_variant_config_default(&cfg);
    cfg.kind = SW_VAR_NEW;
    cfg.threads = 3;
    cfg.profile_every = 0;
    assert_int_equal(check_config(&rs, &cfg, "empty new P=3"), expected_partitions(&rs, 1));
    assert_true(expected_partitions(&rs, 1) > 0);
    refset_free(&rs);
}

/* Chunk 64 with P = 8 on a 32^3 volume: larger than any thread's range. */
static void test_chunk_larger_than_partition(void **state)
{
    (void)state;
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    refset_init(&rs, "checker-32", &o, path_views, NVIEWS);
    static const sw_variant_kind kinds[] = { SW_VAR_OLD, SW_VAR_NEW, SW_VAR_NEW_NOPROFILE };
    for (size_t k = 0; k < SW_ARRAY_LEN(kinds); k++) {
        sw_variant_config cfg;
        sw_variant_config_default(&cfg);
        cfg.kind = kinds[k];
        cfg.threads = 8;
        cfg.chunk = cfg.steal_chunk = 64;
        cfg.profile_every = 0;
        check_config(&rs, &cfg, sw_variant_names[cfg.kind]);
        sw_error err;
        sw_engine *e = sw_engine_create(&rs.r, &cfg, &err);
        assert_non_null(e);
        assert_int_equal(sw_engine_render(e, &rs.views[1], &err), 0);
        const sw_frame_info *fi = sw_engine_frame(e);
        assert_int_equal(cfg.kind == SW_VAR_OLD ? fi->chunk : fi->steal_chunk, 64);
        assert_true(64 > fi->ih / 8);
        if (cfg.kind != SW_VAR_OLD) {
            const int *b = sw_engine_bounds(e);
            for (int t = 0; t < 8; t++)
                assert_true(b[t + 1] - b[t] < 64);
        }
        sw_engine_destroy(e);
    }
    refset_free(&rs);
}

/* One thread: every variant degenerates to the serial order of work. */
static void test_one_thread(void **state)
{
    (void)state;
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    refset_init(&rs, "checker-32", &o, path_views, NVIEWS);
    all_variants_p(&rs, 1);
    for (size_t k = 0; k < SW_ARRAY_LEN(par_kinds); k++) {
        sw_variant_config cfg;
        sw_variant_config_default(&cfg);
        cfg.kind = par_kinds[k];
        sw_error err;
        sw_engine *e = sw_engine_create(&rs.r, &cfg, &err);
        assert_non_null(e);
        assert_int_equal(sw_engine_render(e, &rs.views[0], &err), 0);
        /* the lone thread composites every covered row and steals nothing */
        const sw_thread_work *w = sw_engine_work(e, 0);
        const sw_frame_info *fi = sw_engine_frame(e);
        if (cfg.kind == SW_VAR_OLD || cfg.kind == SW_VAR_OLD_NOSTEAL)
            assert_int_equal(w->rows, (uint64_t)fi->ih);
        else
            assert_int_equal(w->rows, (uint64_t)(fi->row_hi - fi->row_lo));
        assert_int_equal(w->steals, 0);
        sw_engine_destroy(e);
    }
    refset_free(&rs);
}

/* Worker 1 fails in frame 0 at P = 4: the frame returns -1 with a message,
 * nobody hangs (SIGALRM kills the program if it does), and the next frame
 * is right. */
static void test_fail_hook(void **state)
{
    (void)state;
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    refset_init(&rs, "checker-32", &o, path_views, 3);
    static const sw_variant_kind kinds[] = {
        SW_VAR_OLD, SW_VAR_NEW, SW_VAR_NEW_NOPROFILE, SW_VAR_NEW_NOSTEAL, SW_VAR_OLD_NOSTEAL,
    };
    for (size_t k = 0; k < SW_ARRAY_LEN(kinds); k++)
        for (int fail_frame = 0; fail_frame < 2; fail_frame++) {
            sw_variant_config cfg;
            sw_variant_config_default(&cfg);
            cfg.kind = kinds[k];
            cfg.threads = 4;
            cfg.profile_every = 0;
            cfg.fail_thread = 1;
            cfg.fail_frame = fail_frame;
            sw_error err = { { 0 }, 0 };
            sw_engine *e = sw_engine_create(&rs.r, &cfg, &err);
            assert_non_null(e);
            alarm(60);
            for (int i = 0; i < 3; i++) {
                memset(rs.r.final, 0xff, rs.nfloats * sizeof(float));
                err.msg[0] = 0;
                int rc = sw_engine_render(e, &rs.views[i], &err);
                if (i == fail_frame) {
                    assert_int_equal(rc, -1);
                    assert_true(strlen(err.msg) > 0);
                    continue;
                }
                if (rc)
                    fprintf(stderr, "%s frame %d: %s\n", sw_variant_names[cfg.kind], i, err.msg);
                assert_int_equal(rc, 0);
                assert_memory_equal(rs.r.final, rs.ref[i], rs.nfloats * sizeof(float));
            }
            alarm(0);
            sw_engine_destroy(e);
        }
    /* serial: worker 0 is the only one that can fail */
    sw_variant_config cfg;
    sw_variant_config_default(&cfg);
    cfg.fail_thread = 0;
    cfg.fail_frame = 0;
    sw_error err = { { 0 }, 0 };
    sw_engine *e = sw_engine_create(&rs.r, &cfg, &err);
    assert_non_null(e);
    alarm(60);
    assert_int_equal(sw_engine_render(e, &rs.views[0], &err), -1);
    assert_true(strlen(err.msg) > 0);
    assert_int_equal(sw_engine_render(e, &rs.views[1], &err), 0);
    alarm(0);
    assert_memory_equal(rs.r.final, rs.ref[1], rs.nfloats * sizeof(float));
    sw_engine_destroy(e);
    refset_free(&rs);
}

/* --dump-profile: header row,cost,cumulative,thread; cumulative is the
 * running sum of cost; thread ids non-decreasing in 0..P-1. */
static void test_dump_profile(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-test-variants-XXXXXX";
    assert_non_null(mkdtemp(dir));
    refset rs;
    sw_render_opts o;
    opts_for_test(&o, 0);
    static const char *const views[] = { "0,0", "10,0" };   /* one principal axis */
    refset_init(&rs, "mri-brain-128", &o, views, 2);
    const int P = 3;
    sw_variant_config cfg;
    sw_variant_config_default(&cfg);
    cfg.kind = SW_VAR_NEW;
    cfg.threads = P;
    cfg.profile_every = 0;
    snprintf(cfg.dump_profile, sizeof cfg.dump_profile, "%s/profile.csv", dir);
    sw_error err;
    sw_engine *e = sw_engine_create(&rs.r, &cfg, &err);
    assert_non_null(e);
    assert_int_equal(sw_engine_render(e, &rs.views[0], &err), 0);
    /* the dump comes with the first partition: the profile of frame 0 over
     * frame 1's covered rows */
    assert_int_equal(sw_engine_render(e, &rs.views[1], &err), 0);
    assert_int_equal(sw_engine_frame(e)->partitioned, 1);
    int lo = sw_engine_frame(e)->row_lo, hi = sw_engine_frame(e)->row_hi;
    FILE *fp = fopen(cfg.dump_profile, "r");
    assert_non_null(fp);
    char line[256];
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "row,cost,cumulative,thread\n");
    int rows = 0, prev_row = -1, prev_t = 0, max_t = 0;
    unsigned long long running = 0, prev_cum = 0;
    while (fgets(line, sizeof line, fp)) {
        int row, t;
        unsigned long long cost, cum;
        assert_int_equal(sscanf(line, "%d,%llu,%llu,%d", &row, &cost, &cum, &t), 4);
        assert_true(row > prev_row);
        assert_true(cum >= prev_cum);
        running += cost;
        assert_true(cum == running);
        assert_true(t >= prev_t && t >= 0 && t < P);
        prev_row = row;
        prev_cum = cum;
        prev_t = t;
        max_t = t > max_t ? t : max_t;
        rows++;
    }
    fclose(fp);
    assert_int_equal(rows, hi - lo);
    assert_int_equal(max_t, P - 1);   /* 84+ rows of brain: every thread has a range */
    sw_engine_destroy(e);
    refset_free(&rs);
    assert_int_equal(remove(cfg.dump_profile), 0);
    assert_int_equal(rmdir(dir), 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_matrix_brain),
    cmocka_unit_test(test_matrix_phantom),
    cmocka_unit_test(test_matrix_checker),
    cmocka_unit_test(test_matrix_slab),
    cmocka_unit_test(test_more_threads_than_rows),
    cmocka_unit_test(test_exact_views),
    cmocka_unit_test(test_outside_spread),
    cmocka_unit_test(test_serial_partition),
    cmocka_unit_test(test_empty_volume),
    cmocka_unit_test(test_chunk_larger_than_partition),
    cmocka_unit_test(test_one_thread),
    cmocka_unit_test(test_fail_hook),
    cmocka_unit_test(test_dump_profile),
};

SW_TEST_MAIN("variants", tests)
