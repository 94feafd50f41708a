/* The renderer on simulated processors (machines/sim_backend, sim_kernels):
 * same images as the native build, deterministic counts, no sharing at
 * P = 1, categories that add up; busy time exact and charged as the kernels
 * run; the new variant's bookkeeping traced; the serial partition. */
#include "sw_test.h"

#include <string.h>

#include "sim_backend.h"
#include "sim_kernels.h"
#include "sim_selftest.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_matrix.h"
#include "sw_run.h"

#define FRAMES 2
#define IMG 64

typedef struct sim_result {
    uint64_t checksum[FRAMES];
    uint64_t cycles;
    sim_counts total;
    sim_counts phase[SIM_NPHASES];
    int check_rc;
    char check_msg[SW_ERROR_MAX];
    /* time (cycles, summed over processors) and what the kernels counted */
    uint64_t busy[SIM_NPHASES], wait[SIM_NPHASES][SIM_NWAITS];
    double kernel_busy;            /* the rows' work counts times the machine's costs */
    uint64_t warped;               /* pixels the warps sampled */
    uint64_t switches;             /* the scheduler's switches between processors */
    int bounds[FRAMES][SIM_MAX_PROCS + 1];
    int partitioned;
    /* page machines: the faults by buffer and the buffers' names */
    sim_page_seg seg[SIM_SEGS];
    char seg_name[SIM_SEGS][32];
} sim_result;

static void count_switch(void *arg, int proc, uint64_t clock)
{
    (void)proc;
    (void)clock;
    ++*(uint64_t *)arg;
}

static void setup_renderer(sw_renderer *r, const char *dataset)
{
    sw_error err = { { 0 }, 0 };
    sw_opts o;
    sw_opts_default(&o);
    o.render.image_w = o.render.image_h = IMG;
    sw_volume vol;
    if (sw_dataset_load(dataset, &vol, &err) != 0)
        fail_msg("%s", err.msg);
    if (sw_renderer_init(r, &vol, &o.render, &err) != 0)
        fail_msg("%s", err.msg);
    sw_volume_free(&vol);
}

static void frame_view(int n, sw_view *v)
{
    sw_opts o;
    sw_opts_default(&o);
    sw_view_for_frame(&o.view, 20.0, n, v);      /* large steps: different views */
}

static void native_serial(const char *dataset, uint64_t *sums)
{
    sw_error err = { { 0 }, 0 };
    sw_renderer r;
    setup_renderer(&r, dataset);
    sw_variant_config vc;
    sw_variant_config_default(&vc);
    sw_engine *e = sw_engine_create(&r, &vc, &err);
    if (!e)
        fail_msg("%s", err.msg);
    for (int n = 0; n < FRAMES; n++) {
        sw_view v;
        frame_view(n, &v);
        assert_int_equal(sw_engine_render(e, &v, &err), 0);
        sw_image img = { r.opts.image_w, r.opts.image_h, r.final };
        sums[n] = sw_image_checksum(&img);
    }
    sw_engine_destroy(e);
    sw_renderer_free(&r);
}

/* profile_every < 0: the default */
static void simulate_cfg(const char *dataset, sw_variant_kind kind, int P, double profile_every, double step,
                         const sim_machine *m, sim_result *out)
{
    sw_error err = { { 0 }, 0 };
    memset(out, 0, sizeof *out);
    sw_renderer r;
    setup_renderer(&r, dataset);
    sw_variant_config vc;
    sw_variant_config_default(&vc);
    vc.kind = kind;
    vc.threads = P;
    vc.step = step;
    if (profile_every >= 0)
        vc.profile_every = profile_every;
    sim_backend *b = sim_backend_create(m, P, NULL, 1, NULL, &err);
    if (!b)
        fail_msg("%s", err.msg);
    sw_engine *e = sw_engine_new(&r, &vc, sim_backend_sync(b), &err);
    if (!e)
        fail_msg("%s", err.msg);
    sim_backend_attach(b, e, &r);
    sim_sched_set_trace(sim_backend_sched(b), count_switch, &out->switches);
    sw_opts o;
    sw_opts_default(&o);
    for (int n = 0; n < FRAMES; n++) {
        sw_view v;
        sw_view_for_frame(&o.view, step, n, &v);
        if (sw_engine_render(e, &v, &err) != 0)
            fail_msg("frame %d: %s (%s)", n, err.msg, sim_backend_error(b));
        sw_image img = { r.opts.image_w, r.opts.image_h, r.final };
        out->checksum[n] = sw_image_checksum(&img);
        for (int row = r.row_lo; row < r.row_hi; row++)
            out->kernel_busy += m->busy.voxel * r.work[row].pixels + m->busy.run * r.work[row].runs +
                                m->busy.pixel_skipped * r.work[row].skipped;
        for (int t = 0; t < P; t++)
            out->warped += sw_engine_work(e, t)->warped;
        memcpy(out->bounds[n], sw_engine_bounds(e), (size_t)(P + 1) * sizeof(int));
        out->partitioned += sw_engine_frame(e)->partitioned;
    }
    for (int p = 0; p < P; p++) {
        sim_sched_times t;
        sim_backend_totals(b, p, &t);
        for (int ph = 0; ph < SIM_NPHASES; ph++) {
            out->busy[ph] += t.busy[ph];
            for (int k = 0; k < SIM_NWAITS; k++)
                out->wait[ph][k] += t.wait[ph][k];
        }
    }
    assert_null(sim_error(sim_backend_cache(b)));
    out->cycles = sim_backend_cycles(b);
    static sim_stats st;
    sim_stats_get(sim_backend_cache(b), 0, &st);
    sim_stats_sum(&st, -1, &out->total);
    for (int ph = 0; ph < SIM_NPHASES; ph++)
        sim_stats_sum(&st, ph, &out->phase[ph]);
    const sim_page_seg *sg = sim_page_segments(sim_backend_cache(b));
    if (sg)
        memcpy(out->seg, sg, sizeof out->seg);
    for (int g = 0; g < SIM_SEGS; g++)
        sim_backend_segment_name(b, g, out->seg_name[g], sizeof out->seg_name[g]);
    sw_error cerr = { { 0 }, 0 };
    out->check_rc = sim_stats_check(&st, &cerr);
    snprintf(out->check_msg, sizeof out->check_msg, "%s", cerr.msg);
    sw_engine_free(e);
    sim_backend_destroy(b);
    sw_renderer_free(&r);
}

static void simulate(const char *dataset, sw_variant_kind kind, int P, const sim_machine *m, sim_result *out)
{
    simulate_cfg(dataset, kind, P, -1, 20.0, m, out);
}

static void load_dsm(sim_machine *m)
{
    sw_error err = { { 0 }, 0 };
    if (sim_machine_load("machines/sim-dsm.machine", m, &err) != 0)
        fail_msg("%s", err.msg);
}

static void test_images_bit_identical(void **state)
{
    (void)state;
    sim_machine m;
    load_dsm(&m);
    uint64_t ref[FRAMES];
    native_serial("mri-brain-128", ref);
    assert_true(ref[0] != ref[1]);                 /* the views differ */
    const sw_variant_kind kinds[2] = { SW_VAR_OLD, SW_VAR_NEW };
    for (int i = 0; i < 2; i++) {
        sim_result s;
        simulate("mri-brain-128", kinds[i], 4, &m, &s);
        for (int n = 0; n < FRAMES; n++)
            if (s.checksum[n] != ref[n])
                fail_msg("%s at P = 4, frame %d: checksum %016llx, native serial %016llx",
                         sw_variant_names[kinds[i]], n, (unsigned long long)s.checksum[n],
                         (unsigned long long)ref[n]);
        assert_true(s.total.refs > 0);
        assert_true(s.phase[SIM_PHASE_COMPOSITE].refs > 0);
        assert_true(s.phase[SIM_PHASE_WARP].refs > 0);
        assert_true(s.cycles > 0);
    }
}

static void test_deterministic(void **state)
{
    (void)state;
    sim_machine m;
    load_dsm(&m);
    sim_result a, b;
    simulate("mri-brain-128", SW_VAR_NEW, 4, &m, &a);
    simulate("mri-brain-128", SW_VAR_NEW, 4, &m, &b);
    assert_int_equal(a.cycles, b.cycles);
    assert_memory_equal(&a.total, &b.total, sizeof a.total);
    assert_memory_equal(a.phase, b.phase, sizeof a.phase);
    assert_true(a.total.kind[SIM_TRUE_SHARING] + a.total.kind[SIM_FALSE_SHARING] > 0);   /* P = 4 shares */
}

static void test_p1_no_sharing(void **state)
{
    (void)state;
    sim_machine m;
    load_dsm(&m);
    const sw_variant_kind kinds[2] = { SW_VAR_SERIAL, SW_VAR_NEW };
    for (int i = 0; i < 2; i++) {
        sim_result s;
        simulate("mri-brain-128", kinds[i], 1, &m, &s);
        assert_true(s.total.misses > 0);
        assert_int_equal(s.total.kind[SIM_TRUE_SHARING], 0);
        assert_int_equal(s.total.kind[SIM_FALSE_SHARING], 0);
        assert_int_equal(s.total.upgrades, 0);
        assert_int_equal(s.total.remote_3hop, 0);
    }
}

static void test_categories_sum(void **state)
{
    (void)state;
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    /* a small cache so that capacity and conflict misses occur too */
    if (sim_machine_synthetic(&m, 16 << 10, 64, 2, 1, &err) != 0)
        fail_msg("%s", err.msg);
    m.busy.voxel = 40;
    m.busy.run = 12;
    m.busy.pixel_skipped = 4;
    m.busy.pixel_warped = 35;
    sim_result s;
    simulate("mri-brain-128", SW_VAR_OLD, 4, &m, &s);
    if (s.check_rc != 0)
        fail_msg("%s", s.check_msg);
    uint64_t sum = 0;
    for (int k = 0; k < SIM_NKINDS; k++)
        sum += s.total.kind[k];
    assert_int_equal(sum, s.total.misses);
    assert_int_equal(s.total.local + s.total.remote_2hop + s.total.remote_3hop, s.total.misses);
    assert_true(s.total.kind[SIM_CAPACITY] > 0);
    assert_true(s.total.kind[SIM_COLD] > 0);
}

/* Busy time is the kernels' work at the machine's costs, all of it (to a
 * cycle a frame and processor: fractions carry), and it is charged as the
 * kernels run: processors interleave at the scheduler's quantum, not at the
 * end of each batch of rows. */
static void test_busy_as_the_kernels_run(void **state)
{
    (void)state;
    sim_machine m;
    load_dsm(&m);
    sim_result s;
    simulate("mri-brain-128", SW_VAR_SERIAL, 1, &m, &s);
    const double comp = (double)s.busy[SIM_PHASE_COMPOSITE], warp = (double)s.busy[SIM_PHASE_WARP];
    if (!(comp >= s.kernel_busy - 2 * FRAMES && comp <= s.kernel_busy + 1))
        fail_msg("serial composite busy %.0f cycles, the rows' work %.1f", comp, s.kernel_busy);
    const double wexp = m.busy.pixel_warped * (double)s.warped;
    if (!(warp >= wexp - 2 * FRAMES && warp <= wexp + 1))
        fail_msg("serial warp busy %.0f cycles, %llu sampled pixels x %g = %.1f", warp,
                 (unsigned long long)s.warped, m.busy.pixel_warped, wexp);
    assert_true(s.warped > 0);

    sim_result n;
    simulate("mri-brain-128", SW_VAR_NEW, 4, &m, &n);
    /* two processors computing side by side change places every quantum
     * (1000 cycles) of clock (8 000 switches here); busy charged per batch
     * of rows would switch once per batch (tens of thousands of cycles:
     * about a hundred) */
    const uint64_t per_proc = n.cycles;       /* makespans summed over the frames */
    if (!(n.switches > per_proc / 2000))
        fail_msg("%llu switches over %llu cycles of makespan", (unsigned long long)n.switches,
                 (unsigned long long)per_proc);
}

/* The new variant's bookkeeping runs traced: profile writes and prefix sums
 * in phase profile, the search in phase partition, with references and busy
 * time; the task queues' references beside the locks, under sync. */
static void test_bookkeeping_traced(void **state)
{
    (void)state;
    sim_machine m;
    load_dsm(&m);
    sim_result s;
    simulate_cfg("mri-brain-128", SW_VAR_NEW, 4, 0, 3.0, &m, &s);   /* profiled every frame */
    assert_int_equal(s.partitioned, FRAMES - 1);
    assert_true(s.phase[SIM_PHASE_PROFILE].refs > 0);
    assert_true(s.phase[SIM_PHASE_PARTITION].refs > 0);
    assert_true(s.busy[SIM_PHASE_PROFILE] > 0);
    assert_true(s.busy[SIM_PHASE_PARTITION] > 0);
    /* queue references beside the locks' own: more than the lock operations alone */
    sim_result o;
    simulate_cfg("mri-brain-128", SW_VAR_NEW_NOPROFILE, 4, -1, 3.0, &m, &o);
    assert_int_equal(o.phase[SIM_PHASE_PROFILE].refs, 0);
    assert_int_equal(o.phase[SIM_PHASE_PARTITION].refs, 0);
    assert_true(o.phase[SIM_PHASE_SYNC].refs > 0);
}

/* Each thread's task queue has lines of its own on a machine with 128-byte
 * lines (the Origin2000): queue updates cause no false sharing (with the
 * queues 64 bytes apart, the owner's and the thieves' updates of two
 * queues in one line invalidated each other). */
static void test_queues_own_lines(void **state)
{
    (void)state;
    sw_error err = { { 0 }, 0 };
    sim_machine m;
    if (sim_machine_load("machines/origin2000.machine", &m, &err) != 0)
        fail_msg("%s", err.msg);
    assert_int_equal((int)m.level[m.nlevels - 1].line, 128);
    static const sw_variant_kind kinds[] = { SW_VAR_OLD, SW_VAR_NEW };
    for (size_t i = 0; i < SW_ARRAY_LEN(kinds); i++) {
        sim_result s;
        simulate("mri-brain-128", kinds[i], 4, &m, &s);
        assert_true(s.phase[SIM_PHASE_SYNC].refs > 0);
        if (s.phase[SIM_PHASE_SYNC].kind[SIM_FALSE_SHARING])
            fprintf(stderr, "variant %d: %llu false-sharing misses on the queues\n", (int)kinds[i],
                    (unsigned long long)s.phase[SIM_PHASE_SYNC].kind[SIM_FALSE_SHARING]);
        assert_int_equal(s.phase[SIM_PHASE_SYNC].kind[SIM_FALSE_SHARING], 0);
    }
}

/* new-serialpart: the same partition as new's, found one boundary after
 * the other (each thread waits on the previous one's flag). */
static void test_serial_partition(void **state)
{
    (void)state;
    sim_machine m;
    load_dsm(&m);
    sim_result a, b;
    simulate_cfg("mri-brain-128", SW_VAR_NEW, 8, 0, 3.0, &m, &a);
    simulate_cfg("mri-brain-128", SW_VAR_NEW_SERIALPART, 8, 0, 3.0, &m, &b);
    assert_int_equal(a.partitioned, FRAMES - 1);
    assert_int_equal(b.partitioned, FRAMES - 1);
    for (int n = 0; n < FRAMES; n++) {
        assert_int_equal(a.checksum[n], b.checksum[n]);
        assert_memory_equal(a.bounds[n], b.bounds[n], 9 * sizeof(int));
    }
    assert_true(b.wait[SIM_PHASE_PARTITION][SIM_WAIT_FLAG] > 0);   /* the chain */
    assert_int_equal(a.wait[SIM_PHASE_PARTITION][SIM_WAIT_FLAG], 0);
}

/* References are the kernels' loads and stores in 4-byte words: the warp
 * stores every final pixel (4 floats) exactly once a frame, whether it
 * samples the intermediate image or fills zeros, in bulk ranges or a pixel
 * at a time; so its stores are 4 x width x height words a frame. */
static void test_refs_count_accesses(void **state)
{
    (void)state;
    sim_machine m;
    load_dsm(&m);
    const sw_variant_kind kinds[3] = { SW_VAR_SERIAL, SW_VAR_OLD, SW_VAR_NEW };
    const int procs[3] = { 1, 4, 3 };
    for (int i = 0; i < 3; i++) {
        sim_result s;
        simulate("mri-brain-128", kinds[i], procs[i], &m, &s);
        const sim_counts *w = &s.phase[SIM_PHASE_WARP];
        if (w->writes != (uint64_t)FRAMES * IMG * IMG * 4)
            fail_msg("%s at P = %d: %llu words stored by the warp, expected %d", sw_variant_names[kinds[i]], procs[i],
                     (unsigned long long)w->writes, FRAMES * IMG * IMG * 4);
        assert_true(w->refs > w->writes);      /* and it reads the intermediate image */
    }
}

/* The page machine (HLRC) renders the same images, with page faults and
 * diffs, deterministically. */
static void test_svm_deterministic(void **state)
{
    (void)state;
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    if (sim_machine_load("machines/svm.machine", &m, &err) != 0)
        fail_msg("%s", err.msg);
    uint64_t ref[FRAMES];
    native_serial("mri-brain-128", ref);
    sim_result a, b;
    simulate("mri-brain-128", SW_VAR_NEW, 8, &m, &a);
    simulate("mri-brain-128", SW_VAR_NEW, 8, &m, &b);
    for (int n = 0; n < FRAMES; n++)
        assert_int_equal(a.checksum[n], ref[n]);
    assert_int_equal(a.cycles, b.cycles);
    assert_memory_equal(&a.total, &b.total, sizeof a.total);
    if (a.check_rc != 0)
        fail_msg("%s", a.check_msg);
    assert_true(a.total.page_faults > 0);
    assert_true(a.total.diffs > 0);
    assert_true(a.total.page_invals > 0);
    assert_true(a.total.data_cycles > 0);
    /* By buffer: the encoding (offsets, runs, voxels, pair intervals) is
     * only read, so its pages are fetched once a node and never
     * invalidated; the written images are refetched after invalidations. */
    assert_string_equal(a.seg_name[4], "vox[0]");
    assert_string_equal(a.seg_name[16], "final");
    assert_string_equal(a.seg_name[SIM_SEGS - 1], "engine");
    uint64_t faults = 0, encoding = 0;
    for (int g = 0; g < SIM_SEGS; g++) {
        faults += a.seg[g].faults;
        const char *nm = a.seg_name[g];
        if (!strncmp(nm, "run_off", 7) || !strncmp(nm, "vox_off", 7) || !strncmp(nm, "runs", 4) ||
            !strncmp(nm, "vox[", 4) || !strncmp(nm, "pair", 4)) {
            encoding += a.seg[g].faults;
            assert_int_equal(a.seg[g].refetches, 0);
            assert_int_equal(a.seg[g].invals, 0);
        }
    }
    assert_int_equal(faults, a.total.page_faults);
    assert_true(encoding > 0);
    assert_true(a.seg[13].refetches > 0);   /* inter */
    assert_string_equal(a.seg_name[13], "inter");
}

/* The working-set recipes: the paper's four MRI heads, P = 1..32, at least
 * 10 frames, 1 KB..16 MB in one pass (15 sizes). */
static void test_workingset_recipes(void **state)
{
    (void)state;
    const char *files[2] = { "harness/matrices/sim-fig9.ini", "harness/matrices/sim-fig18.ini" };
    for (int i = 0; i < 2; i++) {
        sw_matrix mx;
        sw_error err = { { 0 }, 0 };
        if (sw_matrix_load(&mx, files[i], &err) != 0)
            fail_msg("%s: %s", files[i], err.msg);
        assert_int_equal(mx.ncells, 4 * 6);
        assert_true(mx.frames >= 10);
        assert_int_equal(mx.nsweep, 15);
        assert_int_equal(mx.sweep[0], 1024);
        assert_int_equal(mx.sweep[14], 16 << 20);
        sw_matrix_free(&mx);
    }
}

/* The address map is sw_renderer_buffers: region i is the i-th buffer, at
 * (i + 1) << 36, covering it whole; an address in no buffer (a shading
 * table) comes back untranslated and counted, which fails a simulated run. */
typedef struct buf_list {
    int n;
    const char *name[SW_RENDERER_BUFFERS_MAX + 8];
    const void *p[SW_RENDERER_BUFFERS_MAX + 8];
    size_t bytes[SW_RENDERER_BUFFERS_MAX + 8];
} buf_list;

static void list_buffer(void *ctx, const char *name, const void *p, size_t bytes)
{
    buf_list *l = ctx;
    assert_true(l->n < SW_RENDERER_BUFFERS_MAX + 8);
    l->name[l->n] = name;
    l->p[l->n] = p;
    l->bytes[l->n++] = bytes;
}

static void test_address_map_is_the_buffer_list(void **state)
{
    (void)state;
    sw_error err = { { 0 }, 0 };
    sw_renderer r;
    setup_renderer(&r, "mri-brain-128");
    sw_view v;
    frame_view(0, &v);
    assert_int_equal(sw_render_begin_frame(&r, &v, &err), 0);
    buf_list l = { 0 };
    int n = sw_renderer_buffers(&r, list_buffer, &l);
    assert_int_equal(n, l.n);
    assert_int_equal(n, 3 * 4 + 4 + 3 * 2);   /* three axes' streams; inter, links, ext, final; the
                                                 axes' pair intervals */
    assert_true(n <= SIM_MAX_REGIONS);
    assert_string_equal(l.name[0], "run_off");
    assert_string_equal(l.name[3 * 4 + 3], "final");
    assert_string_equal(l.name[n - 1], "pairs");
    for (int i = 0; i < n; i++)
        for (int j = 0; j < i; j++)    /* no two overlap */
            assert_true((const char *)l.p[i] + l.bytes[i] <= (const char *)l.p[j] ||
                        (const char *)l.p[j] + l.bytes[j] <= (const char *)l.p[i]);
    sim_addr_map m;
    sim_addr_map_renderer(&m, &r);
    assert_int_equal(m.n, n);
    assert_int_equal(m.overflow, 0);
    for (int i = 0; i < n; i++)
        assert_string_equal(m.r[i].name, l.name[i]);
    int hint = 0;
    uint64_t unmapped = 0;
    for (int i = 0; i < n; i++) {
        uintptr_t lo = (uintptr_t)l.p[i], last = lo + l.bytes[i] - 1;
        assert_true(sim_addr_map_translate(&m, lo, &hint, &unmapped) == (uintptr_t)(i + 1) << 36);
        assert_true(sim_addr_map_translate(&m, last, &hint, &unmapped) == ((uintptr_t)(i + 1) << 36) + l.bytes[i] - 1);
    }
    assert_int_equal(unmapped, 0);
    assert_true(sim_addr_map_translate(&m, (uintptr_t)r.opac, &hint, &unmapped) == (uintptr_t)r.opac);
    assert_int_equal(unmapped, 1);
    sw_renderer_free(&r);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_workingset_recipes),
    cmocka_unit_test(test_images_bit_identical),
    cmocka_unit_test(test_deterministic),
    cmocka_unit_test(test_p1_no_sharing),
    cmocka_unit_test(test_categories_sum),
    cmocka_unit_test(test_busy_as_the_kernels_run),
    cmocka_unit_test(test_bookkeeping_traced),
    cmocka_unit_test(test_serial_partition),
    cmocka_unit_test(test_queues_own_lines),
    cmocka_unit_test(test_refs_count_accesses),
    cmocka_unit_test(test_svm_deterministic),
    cmocka_unit_test(test_address_map_is_the_buffer_list),
};

SW_TEST_MAIN("sim_render", tests)
