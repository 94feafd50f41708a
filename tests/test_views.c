/* Every final pixel has exactly one owner at every view, including the exact
 * ones (90 and 180 degrees, where a final row maps exactly onto an
 * intermediate-row boundary and the inverse map's slopes are 6e-17):
 *
 *  - the warp kernels alone: for 360 frames of 1 degree about four axes, the
 *    footprint's keys cut into P bands at varied points (empty bands, cuts at
 *    the footprint's ends) plus the outside clear write every pixel exactly
 *    once, each with the rectangle warp's (serial's) bits;
 *  - the engine: the same sweeps for every parallel variant at P = 2, 3, 5
 *    give the serial image's checksum at every frame. The engine runs on a
 *    deterministic backend (P coroutines on one host thread: sim_sched
 *    without a cache, busy time from the work counts, so steals and flag
 *    waits interleave as on a machine), which makes the 16 000 frames cheap;
 *    test_variants.c runs the native thread team over the exact views too.
 *
 * A small volume and image keep it fast (phantom-ct-16, 40x36: non-square,
 * so rows and columns cannot be mixed up). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_test.h"

#include "sim_sched.h"
#include "sw_dataset.h"
#include "sw_render.h"
#include "sw_variants.h"

#define IMG_W 40
#define IMG_H 36
#define FRAMES 360

/* Start views of the sweeps (each frame then rotates 1 degree about the
 * vertical axis): about y; with x = 90 and 180, the views the boundary rows
 * broke at; and an oblique one. */
static const char *const sweep_starts[] = { "0,0", "0,90", "0,180", "30,45" };
#define NSTARTS ((int)SW_ARRAY_LEN(sweep_starts))

static void load(sw_renderer *r, const char *dataset)
{
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    int rc = sw_dataset_load(dataset, &vol, &err);
    if (rc)
        fprintf(stderr, "%s: %s\n", dataset, err.msg);
    assert_int_equal(rc, 0);
    sw_render_opts o;
    sw_render_opts_default(&o);
    o.image_w = IMG_W;
    o.image_h = IMG_H;
    o.shading = 0;                      /* no per-frame shade table: the sweeps are about geometry */
    o.depth_cue = 0;
    rc = sw_renderer_init(r, &vol, &o, &err);
    sw_volume_free(&vol);
    assert_int_equal(rc, 0);
}

static void frame_view(int start, int n, sw_view *v)
{
    sw_view v0;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_view_parse(&v0, sweep_starts[start], &err), 0);
    sw_view_for_frame(&v0, 1.0, n, v);
}

/* A checksum of the image's bits, word by word (the images' own FNV-1a is
 * byte by byte: the largest cost of 17 000 frames). */
static uint64_t checksum(const sw_renderer *r)
{
    const size_t n = (size_t)r->opts.image_w * (size_t)r->opts.image_h * 4 / 2;
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (size_t i = 0; i < n; i++) {
        uint64_t w;
        memcpy(&w, (const char *)r->final + 8 * i, sizeof w);
        h = (h ^ w) * 0x100000001b3ull;
        h ^= h >> 29;
    }
    return h;
}

/* ---- the warp kernels ---- */

static const uint32_t POISON = 0xffffffffu;   /* a NaN no pixel computes */

/* Adds 1 to owner[i] for every float of the image that is not poison. */
static void mark_written(const float *img, size_t n, unsigned char *owner)
{
    for (size_t i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, &img[i], sizeof u);
        owner[i] += u != POISON;
    }
}

/* Cut points of the footprint's keys [k0, k1) into P bands, varied by the
 * frame: equal, all at one end, empty bands in the middle, pseudo-random. */
static void cuts(int k0, int k1, int P, int n, int *b)
{
    b[0] = k0;
    b[P] = k1;
    uint32_t h = 2654435761u * (uint32_t)(n + 1);
    for (int t = 1; t < P; t++) {
        int x;
        switch (n % 5) {
        case 0: x = k0 + (int)((int64_t)(k1 - k0) * t / P); break;
        case 1: x = t == 1 ? k0 : k1; break;                       /* empty first / last bands */
        case 2: x = k0 + (k1 - k0) / 2; break;                     /* empty middle bands */
        case 4: x = k0 + t; break;                                 /* bands of one key (a stolen warp block's size) */
        default:
            h = h * 1103515245u + 12345u;
            x = k0 + (int)((h >> 8) % (uint32_t)(k1 - k0 + 1));
        }
        b[t] = x < b[t - 1] ? b[t - 1] : x;
    }
}

static void warp_owners(const char *dataset)
{
    sw_renderer r;
    load(&r, dataset);
    sw_scratch s;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_scratch_init(&s, &r, &err), 0);
    const size_t nf = (size_t)IMG_W * IMG_H * 4;
    float *ref = malloc(nf * sizeof *ref);
    unsigned char *owner = malloc(nf);
    static int who[IMG_W * IMG_H];      /* the part that wrote each pixel */
    assert_non_null(ref);
    assert_non_null(owner);
    static const int Ps[] = { 2, 3, 5 };
    long checked = 0, flat_frames = 0;
    for (int a = 0; a < NSTARTS; a++)
        for (int n = 0; n < FRAMES; n++) {
            sw_view v;
            frame_view(a, n, &v);
            assert_int_equal(sw_render_begin_frame(&r, &v, &err), 0);
            sw_render_frame_serial(&r, &s);
            memcpy(ref, r.final, nf * sizeof *ref);
            int flat = 0;
            for (int d = 0; d < 2; d++)
                for (int k = 0; k < 2; k++)
                    flat |= !(r.f.inv[3 * d + k] > 1e-6 || r.f.inv[3 * d + k] < -1e-6);
            flat_frames += flat && (a == 1 || a == 2);
            for (size_t pi = 0; pi < SW_ARRAY_LEN(Ps); pi++) {
                const int P = Ps[pi];
                int b[6];
                cuts(r.row_lo - 1, r.row_hi, P, n + (int)pi, b);
                memset(owner, 0, nf);
                for (int t = 0; t <= P; t++) {
                    memset(r.final, 0xff, nf * sizeof *r.final);
                    if (t < P) {
                        sw_warp_band(&r, b[t], b[t + 1]);
                    } else {
                        /* the outside, in row blocks as the engine deals it */
                        for (int y = 0; y < IMG_H; y += 5)
                            sw_warp_clear(&r, y, SW_MIN(IMG_H, y + 5));
                    }
                    mark_written(r.final, nf, owner);
                    for (size_t i = 0; i < nf; i += 4) {
                        uint32_t u;
                        memcpy(&u, &r.final[i], sizeof u);
                        if (u != POISON)
                            who[i / 4] = t;
                    }
                    for (size_t i = 0; i < nf; i++) {
                        uint32_t u;
                        memcpy(&u, &r.final[i], sizeof u);
                        if (u != POISON && memcmp(&r.final[i], &ref[i], sizeof(float))) {
                            fprintf(stderr, "%s frame %d P=%d part %d: pixel %zu differs from serial\n",
                                    sweep_starts[a], n, P, t, i / 4);
                            fail();
                        }
                    }
                }
                for (size_t i = 0; i < nf; i++)
                    if (owner[i] != 1) {
                        fprintf(stderr, "%s frame %d P=%d (keys %d..%d): pixel (%zu, %zu) written %d times\n",
                                sweep_starts[a], n, P, r.row_lo - 1, r.row_hi, (i / 4) % IMG_W, (i / 4) / IMG_W,
                                owner[i]);
                        fail();
                    }
                /* no two parts write one 16-pixel unit of a row (256 bytes
                 * of final image: a line on every machine, sw_warp_impl.h) */
                for (int y = 0; y < IMG_H; y++)
                    for (int x = 0; x < IMG_W; x++)
                        if (who[y * IMG_W + x] != who[y * IMG_W + x / 16 * 16]) {
                            fprintf(stderr, "%s frame %d P=%d: row %d, pixels %d and %d of one line: parts %d, %d\n",
                                    sweep_starts[a], n, P, y, x / 16 * 16, x, who[y * IMG_W + x / 16 * 16],
                                    who[y * IMG_W + x]);
                            fail();
                        }
                checked++;
            }
        }
    /* the sweeps about x = 90 and 180 are the flat maps the test is for */
    assert_true(flat_frames >= 2 * FRAMES);
    assert_int_equal(checked, (long)NSTARTS * FRAMES * 3);
    free(ref);
    free(owner);
    sw_scratch_free(&s);
    sw_renderer_free(&r);
}

static void test_warp_owners(void **state)
{
    (void)state;
    warp_owners("phantom-ct-16");
}

/* Minified (a pixel step crosses more than a key): a band of one key may
 * have no pixel of its own in a row; at the footprint's low edge it still
 * owns the unit where the outside meets the next keys. */
static void test_warp_owners_minified(void **state)
{
    (void)state;
    warp_owners("phantom-ct-64");
}

/* ---- the engine on a deterministic backend ---- */

typedef struct coro {
    sim_sched *sched;
    int n;
    sim_barrier bar;
    sim_lock *locks;
    int nlocks;
    sim_flag *flags;
    uint32_t *fval;
    int nflags;
    sw_team_fn fn;
    void *arg;
    int status[SIM_MAX_PROCS];
    sw_thread_times times[SIM_MAX_PROCS];
} coro;

static void coro_worker(void *arg, int proc)
{
    coro *c = arg;
    c->status[proc] = c->fn(c->arg, proc);
}

static int coro_run(void *be, sw_team_fn fn, void *arg)
{
    coro *c = be;
    c->fn = fn;
    c->arg = arg;
    for (int i = 0; i < c->nflags; i++)
        sim_flag_init(c->sched, &c->flags[i]);
    for (int i = 0; i < c->nlocks; i++)
        sim_lock_init(c->sched, &c->locks[i]);
    sim_barrier_init(c->sched, &c->bar, c->n);
    sw_error err = { { 0 }, 0 };
    if (sim_sched_run(c->sched, c->n, coro_worker, c, &err) != 0) {
        fprintf(stderr, "coroutine backend: %s\n", err.msg);
        return -1;
    }
    for (int p = 0; p < c->n; p++)
        if (c->status[p])
            return c->status[p];
    return 0;
}

static int coro_barrier(void *be, int tid)
{
    (void)tid;
    sim_barrier_wait(((coro *)be)->sched, &((coro *)be)->bar);
    return 0;
}

static int coro_lock(void *be, int tid, int id)
{
    (void)tid;
    sim_lock_acquire(((coro *)be)->sched, &((coro *)be)->locks[id]);
    return 0;
}

static void coro_unlock(void *be, int tid, int id)
{
    (void)tid;
    sim_lock_release(((coro *)be)->sched, &((coro *)be)->locks[id]);
}

static void coro_flag_set(void *be, int tid, int idx, uint32_t value)
{
    coro *c = be;
    (void)tid;
    c->fval[idx] = value;
    sim_flag_set(c->sched, &c->flags[idx]);
}

static int coro_flag_wait(void *be, int tid, int idx, uint32_t value)
{
    coro *c = be;
    (void)tid;
    sim_flag_wait(c->sched, &c->flags[idx]);
    return c->fval[idx] == value ? 0 : -1;
}

static uint32_t coro_flag_get(void *be, int tid, int idx)
{
    coro *c = be;
    (void)tid;
    return c->flags[idx].set ? c->fval[idx] : 0;
}

static void coro_phase(void *be, int tid, sw_phase ph)
{
    (void)be;
    (void)tid;
    (void)ph;
}

static void coro_abort(void *be, int tid)
{
    (void)be;
    (void)tid;
}

static int coro_ensure(void *be, int nlocks, int nflags)
{
    coro *c = be;
    if (nlocks > c->nlocks) {
        sim_lock *l = realloc(c->locks, (size_t)nlocks * sizeof *l);
        if (!l)
            return -1;
        c->locks = l;
        c->nlocks = nlocks;
    }
    if (nflags > c->nflags) {
        sim_flag *f = realloc(c->flags, (size_t)nflags * sizeof *f);
        uint32_t *v = f ? realloc(c->fval, (size_t)nflags * sizeof *v) : NULL;
        if (f)
            c->flags = f;
        if (!v)
            return -1;
        memset(v + c->nflags, 0, (size_t)(nflags - c->nflags) * sizeof *v);
        c->fval = v;
        c->nflags = nflags;
    }
    return 0;
}

static const sw_thread_times *coro_times(void *be, int tid)
{
    return &((coro *)be)->times[tid];
}

static int coro_nthreads(void *be)
{
    return ((coro *)be)->n;
}

/* Busy time from the work counts (sw_row_cost's weights), so processors
 * advance at the pace of their rows. */
static void coro_work(void *be, int tid, const sw_work_count *w)
{
    (void)tid;
    sim_sched_advance(((coro *)be)->sched, 4 * w->pixels + 2 * w->voxels + w->runs + 2 * w->warped + 1);
}

static const sw_sync_ops coro_ops = {
    .run = coro_run, .barrier = coro_barrier, .lock = coro_lock, .unlock = coro_unlock,
    .flag_set = coro_flag_set, .flag_wait = coro_flag_wait, .flag_get = coro_flag_get,
    .phase = coro_phase, .abort = coro_abort, .ensure = coro_ensure, .times = coro_times,
    .nthreads = coro_nthreads, .work = coro_work,
};

static void test_engine_sweeps(void **state)
{
    (void)state;
    sw_renderer r;
    load(&r, "phantom-ct-16");
    sw_scratch s;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_scratch_init(&s, &r, &err), 0);
    uint64_t *ref = malloc((size_t)NSTARTS * FRAMES * sizeof *ref);
    uint64_t *ref_warped = malloc((size_t)NSTARTS * FRAMES * sizeof *ref_warped);
    assert_non_null(ref);
    assert_non_null(ref_warped);
    for (int a = 0; a < NSTARTS; a++)
        for (int n = 0; n < FRAMES; n++) {
            sw_view v;
            frame_view(a, n, &v);
            assert_int_equal(sw_render_begin_frame(&r, &v, &err), 0);
            sw_composite_rows(&r, &s, r.row_lo, r.row_hi);
            ref_warped[a * FRAMES + n] = sw_warp_rect_on(&r, &s, 0, 0, IMG_W, IMG_H);
            ref[a * FRAMES + n] = checksum(&r);
        }
    double wmin = 1e9, wmax = 0;
    static const sw_variant_kind kinds[] = {
        SW_VAR_OLD, SW_VAR_NEW, SW_VAR_NEW_NOPROFILE, SW_VAR_NEW_NOSTEAL, SW_VAR_OLD_NOSTEAL, SW_VAR_NEW_SERIALPART,
    };
    static const int Ps[] = { 2, 3, 5 };
    int frames = 0, stolen = 0;
    for (size_t k = 0; k < SW_ARRAY_LEN(kinds); k++)
        for (size_t pi = 0; pi < SW_ARRAY_LEN(Ps); pi++) {
            coro c;
            memset(&c, 0, sizeof c);
            c.n = Ps[pi];
            c.sched = sim_sched_create(NULL, NULL, &err);
            assert_non_null(c.sched);
            sw_variant_config cfg;
            sw_variant_config_default(&cfg);
            cfg.kind = kinds[k];
            cfg.threads = Ps[pi];
            cfg.step = 1;
            cfg.chunk = cfg.steal_chunk = 1 + (int)pi;      /* 1, 2, 3 rows */
            sw_sync sync = { &coro_ops, &c };
            sw_engine *e = sw_engine_new(&r, &cfg, sync, &err);
            if (!e)
                fprintf(stderr, "%s\n", err.msg);
            assert_non_null(e);
            for (int a = 0; a < NSTARTS; a++)
                for (int n = 0; n < FRAMES; n++) {
                    sw_view v;
                    frame_view(a, n, &v);
                    memset(r.final, 0xff, (size_t)IMG_W * IMG_H * 4 * sizeof(float));
                    int rc = sw_engine_render(e, &v, &err);
                    if (rc)
                        fprintf(stderr, "%s P=%d %s frame %d: %s\n", sw_variant_names[cfg.kind], cfg.threads,
                                sweep_starts[a], n, err.msg);
                    assert_int_equal(rc, 0);
                    if (checksum(&r) != ref[a * FRAMES + n]) {
                        fprintf(stderr, "%s P=%d, sweep from %s: frame %d differs from serial\n",
                                sw_variant_names[cfg.kind], cfg.threads, sweep_starts[a], n);
                        fail();
                    }
                    /* warp work is sampled pixels, whatever the traversal:
                     * never the zero fills (the outside area, cleared apart) */
                    uint64_t warped = 0, cleared = 0;
                    for (int t = 0; t < cfg.threads; t++) {
                        stolen += sw_engine_work(e, t)->steals > 0;
                        warped += sw_engine_work(e, t)->warped;
                        cleared += sw_engine_work(e, t)->cleared;
                    }
                    assert_true(warped + cleared <= (uint64_t)IMG_W * IMG_H);
                    if (ref_warped[a * FRAMES + n] > 0) {
                        double q = (double)warped / (double)ref_warped[a * FRAMES + n];
                        wmin = q < wmin ? q : wmin;
                        wmax = q > wmax ? q : wmax;
                    }
                    frames++;
                }
            sw_engine_free(e);
            sim_sched_destroy(c.sched);
            free(c.locks);
            free(c.flags);
            free(c.fval);
        }
    assert_int_equal(frames, (int)SW_ARRAY_LEN(kinds) * 3 * NSTARTS * FRAMES);
    assert_true(stolen > 0);                 /* the schedule made thieves */
    /* the traversals' tiles bound the sampled columns differently (the
     * rectangle warp's 16 x 128 tiles are the coarsest): the same unit,
     * counts within a few percent above and a quarter below serial's */
    if (!(wmin >= 0.6 && wmax <= 1.05))
        fprintf(stderr, "warped pixels against serial's: %g .. %g\n", wmin, wmax);
    assert_true(wmin >= 0.6 && wmax <= 1.05);
    free(ref);
    free(ref_warped);
    sw_scratch_free(&s);
    sw_renderer_free(&r);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_warp_owners),
    cmocka_unit_test(test_warp_owners_minified),
    cmocka_unit_test(test_engine_sweeps),
};

SW_TEST_MAIN("views", tests)
