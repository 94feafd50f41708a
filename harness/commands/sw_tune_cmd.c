/* shearbench tune: find the best chunk size on this host and store it. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sim_backend.h"
#include "sim_result.h"
#include "sw_commands.h"
#include "sw_dataset.h"
#include "sw_host.h"
#include "sw_image.h"
#include "sw_record.h"
#include "sw_run_config.h"
#include "sw_stats.h"
#include "sw_tune.h"

#define TUNE_MAX_SWEEP 256

/* Options only tune takes; the rest go to sw_opts_parse. */
typedef struct tune_args {
    double budget_s;
    int chunks[TUNE_MAX_SWEEP], nchunks;
    int max_reps;
    unsigned long long seed;
    int have_seed;
    double confidence;
    int no_save;
    char machine[1024];        /* --machine: tune on this simulated machine */
    int procs;                 /* --procs */
} tune_args;

/* Everything measured for one chunk size, for its result record. */
typedef struct tune_acc {
    int chunk;
    double *frame_ms;
    int nframes, cap;
    int samples;
    sw_run_thread *thread;
    int profiled_frames, partitioned_frames;
    double profile_ms_total, composite_s_total;
    double *setup_ms;
    int chunk_used, steal_used;
    uint64_t checksum;
} tune_acc;

typedef struct tune_ctx {
    sw_renderer *r;
    const sw_opts *o;
    sw_variant_config vc;
    int own_is_chunk;          /* old: chunk; new: steal_chunk */
    tune_acc *acc;
    int nacc, cap;
    int done;
    int tty;
} tune_ctx;

static tune_acc *acc_for(tune_ctx *c, int chunk, sw_error *err)
{
    for (int i = 0; i < c->nacc; i++)
        if (c->acc[i].chunk == chunk)
            return &c->acc[i];
    if (c->nacc == c->cap) {
        int nc = c->cap ? 2 * c->cap : 16;
        tune_acc *na = realloc(c->acc, (size_t)nc * sizeof *na);
        if (!na) {
            sw_error_set(err, "out of memory");
            return NULL;
        }
        c->acc = na;
        c->cap = nc;
    }
    tune_acc *a = &c->acc[c->nacc];
    memset(a, 0, sizeof *a);
    a->chunk = chunk;
    a->thread = calloc((size_t)c->vc.threads, sizeof *a->thread);
    if (!a->thread) {
        sw_error_set(err, "out of memory");
        return NULL;
    }
    c->nacc++;
    return a;
}

/* One sample: a fresh engine (so every sample starts from the same state:
 * warm-up, first profile, same frames), the animation once, and the median
 * of its frame times: every sample holds the same frames, so the median
 * compares like with like while a frame hit by another process's burst
 * (the host is shared) does not move it. */
static int tune_cost(void *ctx, int chunk, double *ms, sw_error *err)
{
    tune_ctx *c = ctx;
    sw_variant_config vc = c->vc;
    if (c->own_is_chunk)
        vc.chunk = chunk;
    else
        vc.steal_chunk = chunk;
    tune_acc *a = acc_for(c, chunk, err);
    if (!a)
        return -1;
    sw_engine *e = sw_engine_create(c->r, &vc, err);
    if (!e)
        return -1;
    sw_opts o = *c->o;
    o.reps = 1;
    sw_run_result res;
    int rc = sw_run_measure(e, &o, &res, NULL, NULL, err);
    sw_engine_destroy(e);
    if (rc != 0)
        return -1;
    int n = res.frames * res.reps;
    if (a->nframes + n > a->cap) {
        int nc = (a->cap ? 2 * a->cap : 64) + n;
        double *nf = realloc(a->frame_ms, (size_t)nc * sizeof *nf);
        double *ns = nf ? realloc(a->setup_ms, (size_t)nc * sizeof *ns) : NULL;
        if (nf)
            a->frame_ms = nf;
        if (!nf || !ns) {
            sw_run_result_free(&res);
            return sw_error_set(err, "out of memory for %d frame times", nc);
        }
        a->setup_ms = ns;
        a->cap = nc;
    }
    for (int i = 0; i < n; i++) {
        a->frame_ms[a->nframes + i] = res.frame_ms[i];
        a->setup_ms[a->nframes + i] = res.setup_ms_median;
    }
    a->nframes += n;
    a->samples++;
    for (int t = 0; t < res.threads; t++) {
        sw_run_thread *d = &a->thread[t];
        const sw_run_thread *s = &res.thread[t];
        for (int p = 0; p < SW_PH_COUNT; p++) {
            d->phase_s[p] += s->phase_s[p];
            for (int k = 0; k < SW_W_COUNT; k++)
                d->wait_s[p][k] += s->wait_s[p][k];
        }
        d->idle_s += s->idle_s;
        d->rows += s->rows;
        d->steals += s->steals;
        d->steal_rows += s->steal_rows;
        d->tiles += s->tiles;
        d->warp_steals += s->warp_steals;
        d->work_units += s->work_units;
    }
    a->profiled_frames += res.profiled_frames;
    a->partitioned_frames += res.partitioned_frames;
    a->profile_ms_total += res.profile_ms_total;
    a->composite_s_total += res.composite_s_total;
    a->chunk_used = res.chunk;
    a->steal_used = res.steal_chunk;
    sw_image img = { c->r->opts.image_w, c->r->opts.image_h, c->r->final };
    a->checksum = sw_image_checksum(&img);
    sw_run_result_free(&res);
    *ms = res.median_ms;
    c->done++;
    if (c->tty)
        fprintf(stderr, "\r  sample %d: chunk %d, %.3f ms/frame     ", c->done, chunk, *ms);
    return 0;
}

static int parse_list(const char *s, int *out, int *n, sw_error *err)
{
    *n = 0;
    const char *p = s;
    while (*p) {
        char *end;
        errno = 0;
        long v = strtol(p, &end, 10);
        if (end == p || errno || v < 1 || v > (1 << 20) || (*end && *end != ','))
            return sw_error_usage(err, "--chunks '%s': expected a comma-separated list of integers in 1..%d", s,
                                  1 << 20);
        if (*n == TUNE_MAX_SWEEP)
            return sw_error_usage(err, "--chunks: at most %d values", TUNE_MAX_SWEEP);
        for (int k = 0; k < *n; k++)
            if (out[k] == v)
                return sw_error_usage(err, "--chunks '%s': %ld given twice", s, v);
        out[(*n)++] = (int)v;
        p = *end ? end + 1 : end;
        if (*end && !*p)
            return sw_error_usage(err, "--chunks '%s': trailing comma", s);
    }
    if (*n == 0)
        return sw_error_usage(err, "--chunks: empty list");
    return 0;
}

/* Takes tune's own options out of argv (both "--name value" and
 * "--name=value"); the rest is left for sw_opts_parse. */
static int take_tune_args(int *argc, char **argv, tune_args *t, sw_error *err)
{
    static const char *const names[] = { "budget", "chunks", "max-reps", "seed", "confidence", "no-save",
                                         "machine", "procs" };
    int w = 1;
    for (int i = 1; i < *argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--")) {
            while (i < *argc)
                argv[w++] = argv[i++];
            break;
        }
        int which = -1;
        const char *val = NULL;
        for (size_t k = 0; k < SW_ARRAY_LEN(names) && which < 0; k++) {
            size_t len = strlen(names[k]);
            if (strncmp(a, "--", 2) || strncmp(a + 2, names[k], len))
                continue;
            if (a[2 + len] == '\0')
                which = (int)k;
            else if (a[2 + len] == '=')
                which = (int)k, val = a + 3 + len;
        }
        if (which < 0) {
            argv[w++] = argv[i];
            continue;
        }
        if (which == 5) {
            if (val)
                return sw_error_usage(err, "--no-save takes no value");
            t->no_save = 1;
            continue;
        }
        if (!val) {
            if (i + 1 >= *argc)
                return sw_error_usage(err, "option '--%s' needs a value", names[which]);
            val = argv[++i];
        }
        int rc = 0, iv;
        switch (which) {
        case 0: rc = sw_parse_double("--budget", val, 0, 1e7, &t->budget_s, err); break;
        case 1: rc = parse_list(val, t->chunks, &t->nchunks, err); break;
        case 2: rc = sw_parse_int("--max-reps", val, 1, 100000, &t->max_reps, err); break;
        case 3:
            rc = sw_parse_int("--seed", val, 0, 2147483647, &iv, err);
            t->seed = (unsigned long long)iv;
            t->have_seed = 1;
            break;
        case 4: rc = sw_parse_double("--confidence", val, 0.5, 0.9999, &t->confidence, err); break;
        case 6:
            if (strlen(val) >= sizeof t->machine || !val[0])
                return sw_error_usage(err, "--machine '%s': expected a machine name or file", val);
            snprintf(t->machine, sizeof t->machine, "%s", val);
            break;
        case 7: rc = sw_parse_int("--procs", val, 1, SIM_MAX_PROCS, &t->procs, err); break;
        }
        if (rc)
            return -1;
    }
    argv[w] = NULL;
    *argc = w;
    return 0;
}

/* ---- tuning on a simulated machine ---- */

typedef struct sim_tune_point {
    int chunk;
    double frame_ms;           /* mean simulated frame */
    double idle_share;         /* of the processors' time */
    json_t *rec;               /* its record (--json) */
} sim_tune_point;

typedef struct sim_tune_ctx {
    sw_renderer *r;
    const sw_opts *o;
    const sw_volume_info *vi;
    sw_variant_config vc;
    int own_is_chunk;
    sim_machine m;
    int procs;
    int want_records;
    sim_tune_point *pts;
    int npts, cap;
} sim_tune_ctx;

static sim_tune_point *sim_point(sim_tune_ctx *c, int chunk)
{
    for (int i = 0; i < c->npts; i++)
        if (c->pts[i].chunk == chunk)
            return &c->pts[i];
    return NULL;
}

/* One simulated run of the animation with `chunk`: its mean frame. */
static int sim_measure(sim_tune_ctx *c, int chunk, sw_error *err)
{
    if (sim_point(c, chunk))
        return 0;
    if (c->npts == c->cap) {
        int nc = c->cap ? 2 * c->cap : 16;
        sim_tune_point *np = realloc(c->pts, (size_t)nc * sizeof *np);
        if (!np)
            return sw_error_set(err, "out of memory");
        c->pts = np;
        c->cap = nc;
    }
    sw_variant_config vc = c->vc;
    if (c->own_is_chunk)
        vc.chunk = chunk;
    else
        vc.steal_chunk = chunk;
    vc.chunk_source = SW_CHUNK_GIVEN;
    const int P = c->procs, N = c->o->frames;
    /* the run's options: P processors and the chunk measured (what the
     * record says; the frames read only the animation from them) */
    sw_opts oo = *c->o;
    oo.threads = P;
    if (c->own_is_chunk)
        oo.chunk = chunk;
    else
        oo.steal_chunk = chunk;
    sw_run_backend be = { .machine = &c->m };
    sw_run_out ro;
    int rc = -1;
    if (sw_run_config(c->r, &oo, &vc, &be, &ro, err) != 0)
        goto done;
    const sim_phase_cycles *pc = &ro.pc;
    sim_tune_point *q = &c->pts[c->npts];
    memset(q, 0, sizeof *q);
    q->chunk = chunk;
    q->frame_ms = sim_cycles_to_s(&c->m, sim_backend_cycles(ro.b)) / N * 1e3;
    uint64_t all = pc->idle;
    for (int ph = 0; ph < SIM_NPHASES; ph++)
        all += pc->busy[ph] + pc->stall[ph] + pc->sync[ph];
    q->idle_share = all ? (double)pc->idle / (double)all : 0;
    if (c->want_records && !(q->rec = sw_run_config_record(&ro, &oo, c->vi, NULL, err)))
        goto done;
    c->npts++;
    rc = 0;
done:
    sw_run_out_free(&ro);
    return rc;
}

/* The best measured point: the shortest frame, ties to the smaller chunk. */
static const sim_tune_point *sim_best(const sim_tune_ctx *c)
{
    const sim_tune_point *b = NULL;
    for (int i = 0; i < c->npts; i++)
        if (!b || c->pts[i].frame_ms < b->frame_ms ||
            (c->pts[i].frame_ms == b->frame_ms && c->pts[i].chunk < b->chunk))
            b = &c->pts[i];
    return b;
}

static int cmp_point(const void *a, const void *b)
{
    return ((const sim_tune_point *)a)->chunk - ((const sim_tune_point *)b)->chunk;
}

/* The deterministic search (sw_tune.h): the model default and the powers of
 * two in [1, hi], then midpoints around the best until the gaps close. */
static int sim_search(sim_tune_ctx *c, int model, int hi, const int *sweep, int nsweep, sw_error *err)
{
    if (nsweep) {
        for (int i = 0; i < nsweep; i++)
            if (sim_measure(c, sweep[i], err) != 0)
                return -1;
        return 0;
    }
    if (sim_measure(c, model, err) != 0)
        return -1;
    for (int k = 1; k <= hi; k *= 2)
        if (sim_measure(c, k, err) != 0)
            return -1;
    for (;;) {
        const int best = sim_best(c)->chunk;
        int lo_n = 0, hi_n = 0;            /* nearest measured neighbours */
        for (int i = 0; i < c->npts; i++) {
            const int x = c->pts[i].chunk;
            if (x < best && x > lo_n)
                lo_n = x;
            if (x > best && (!hi_n || x < hi_n))
                hi_n = x;
        }
        int added = 0;
        const int cand[2] = { lo_n ? (lo_n + best) / 2 : 0, hi_n ? (best + hi_n) / 2 : 0 };
        for (int j = 0; j < 2; j++)
            if (cand[j] >= 1 && cand[j] != best && !sim_point(c, cand[j])) {
                if (sim_measure(c, cand[j], err) != 0)
                    return -1;
                added = 1;
            }
        if (!added)
            return 0;
    }
}

static int tune_sim(const tune_args *ta, sw_opts *o, const sw_variant_config *vc0, int own_is_chunk,
                    const char *what)
{
    sw_error err = { { 0 }, 0 };
    sim_tune_ctx c;
    memset(&c, 0, sizeof c);
    c.procs = ta->procs;
    c.own_is_chunk = own_is_chunk;
    c.o = o;
    c.vc = *vc0;
    c.vc.threads = ta->procs;
    c.want_records = o->json[0] != '\0';
    if (sim_machine_load(ta->machine, &c.m, &err) != 0)
        return sw_cmd_fail("tune", &err);
    if (ta->procs > c.m.max_procs) {
        sw_error_usage(&err, "--procs %d: machine '%s' has at most %d processors", ta->procs, c.m.name, c.m.max_procs);
        return sw_cmd_fail("tune", &err);
    }
    char mkey[128];
    sw_tune_sim_machine_key(c.m.name, 0, 0, 0, mkey, sizeof mkey);
    sw_volume vol;
    if (sw_dataset_load(o->dataset, &vol, &err) != 0)
        return sw_cmd_fail("tune", &err);
    sw_volume_info vi;
    sw_volume_info_from(&vi, &vol);
    sw_renderer r;
    if (sw_renderer_init(&r, &vol, &o->render, &err) != 0) {
        sw_volume_free(&vol);
        return sw_cmd_fail("tune", &err);
    }
    sw_volume_free(&vol);
    vi.nonempty = r.rle.nonempty;
    c.r = &r;
    c.vi = &vi;
    int status = 0;
    /* the model default and the scanlines of the first frame bound the search */
    sw_view view;
    sw_view_for_frame(&o->view, o->step, 0, &view);
    if (sw_render_begin_frame(&r, &view, &err) != 0) {
        status = sw_cmd_fail("tune", &err);
        goto out;
    }
    const int P = ta->procs, rows = own_is_chunk ? r.f.ih : r.row_hi - r.row_lo;
    const int model = own_is_chunk ? sw_model_chunk_old(r.f.ih, P) : sw_model_steal_chunk(rows, P);
    const int hi = rows / P > 1 ? rows / P : 1;
    printf("tune: %s (%dx%dx%d), variant %s, %d simulated processor%s of %s; %s\n", vi.name, vi.dim[0], vi.dim[1],
           vi.dim[2], o->variant, P, P > 1 ? "s" : "", c.m.name, what);
    printf("  one run per chunk: %d frames (step %g deg), image %dx%d, the mean simulated frame (deterministic: "
           "no repetitions)\n", o->frames, o->step, o->render.image_w, o->render.image_h);
    printf("  model default %d (%d scanlines%s, P = %d); ", model, rows, own_is_chunk ? "" : " covered", P);
    if (ta->nchunks)
        printf("sweep of %d values\n", ta->nchunks);
    else
        printf("search: the model default, the powers of two up to %d, then midpoints around the best\n", hi);
    fflush(stdout);
    if (sim_search(&c, model, hi, ta->chunks, ta->nchunks, &err) != 0) {
        status = sw_cmd_fail("tune", &err);
        goto out;
    }
    const sim_tune_point *best = sim_best(&c);
    const int chosen = best->chunk;
    const double best_ms = best->frame_ms;
    qsort(c.pts, (size_t)c.npts, sizeof *c.pts, cmp_point);
    printf("\n%12s %14s %8s\n", what, "sim ms/frame", "idle");
    for (int i = 0; i < c.npts; i++) {
        const sim_tune_point *q = &c.pts[i];
        printf("%12d %14.4f %7.1f%%  %s%s\n", q->chunk, q->frame_ms, 100 * q->idle_share,
               q->chunk == chosen ? "chosen (fastest)" : "", q->chunk == model ? " (model)" : "");
    }
    const sim_tune_point *mp = sim_point(&c, model);
    char dec[512];
    if (mp && model != chosen)
        snprintf(dec, sizeof dec, "simulated sweep of %d values on %s: %d at %.4f ms/frame, the model default %d at "
                 "%.4f (%.3fx)", c.npts, mkey, chosen, best_ms, model, mp->frame_ms, mp->frame_ms / best_ms);
    else
        snprintf(dec, sizeof dec, "simulated sweep of %d values on %s: %d at %.4f ms/frame%s", c.npts, mkey, chosen,
                 best_ms, model == chosen ? " (the model default)" : "");
    printf("\ndecision: %s %d: %s\n", what, chosen, dec);
    if (!ta->no_save) {
        sw_tune_sim_entry e;
        memset(&e, 0, sizeof e);
        snprintf(e.variant, sizeof e.variant, "%s", sw_variant_names[vc0->kind]);
        snprintf(e.machine, sizeof e.machine, "%s", mkey);
        e.procs = P;
        snprintf(e.dataset, sizeof e.dataset, "%s", vi.name);
        e.chunk = chosen;
        e.model_chunk = model;
        e.frame_ms = best_ms;
        e.frames = o->frames;
        e.step = o->step;
        e.image_w = o->render.image_w;
        e.image_h = o->render.image_h;
        snprintf(e.view, sizeof e.view, "%s", o->view_spec);
        snprintf(e.decision, sizeof e.decision, "%.*s", (int)sizeof e.decision - 1, dec);
        time_t now = time(NULL);
        struct tm tmv;
        gmtime_r(&now, &tmv);
        strftime(e.when, sizeof e.when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
        char path[4096];
        if (sw_tune_sim_store(&e, path, sizeof path, &err) != 0) {
            status = sw_cmd_fail("tune", &err);
            goto out;
        }
        printf("stored: %s [%s machine=%s procs=%d dataset=%s] chunk = %d (used by sim --%s auto)\n", path,
               e.variant, e.machine, e.procs, e.dataset, e.chunk, own_is_chunk ? "chunk" : "steal-chunk");
    }
    if (c.want_records) {
        int written = 0, rc = 0;
        for (int i = 0; i < c.npts && rc == 0; i++) {
            const sim_tune_point *q = &c.pts[i];
            json_object_set_new(q->rec, "tune", json_pack("{s:s, s:i, s:f, s:b, s:b, s:i, s:s}", "mode",
                                                          ta->nchunks ? "sim-sweep" : "sim-search", "chunk", q->chunk,
                                                          "frame_ms", q->frame_ms, "chosen", q->chunk == chosen,
                                                          "fastest", q->chunk == chosen, "model_chunk", model,
                                                          "machine", mkey));
            rc = sw_record_write(o->json, q->rec, written > 0, &err);
            written += rc == 0;
        }
        if (rc != 0) {
            if (written > 0)
                unlink(o->json);
            status = sw_cmd_fail("tune", &err);
        } else {
            printf("records: %s (%d chunk sizes)\n", o->json, c.npts);
        }
    }
out:
    for (int i = 0; i < c.npts; i++)
        json_decref(c.pts[i].rec);
    free(c.pts);
    sw_renderer_free(&r);
    return status;
}

static void usage(int groups)
{
    sw_opts_usage("tune", groups, "--dataset NAME|PATH --variant old|new --threads P [options]\n"
                  "       shearbench tune --machine M --procs P --dataset NAME|PATH --variant old|new [options]",
                  "Finds the chunk size that renders fastest (old: the task chunk; new: the steal\n"
                  "chunk) and stores it for --chunk auto and --steal-chunk auto.\n\n"
                  "On this host: from the model default over the powers of two up to scanlines / P,\n"
                  "then the neighbours of the best, measuring the candidates in random order, round\n"
                  "after round, until the best's confidence interval of the median separates from\n"
                  "the others or the budget ends. One sample is one pass over the animation\n"
                  "(--frames, default 12) on a fresh engine: its median frame time. Stored in the\n"
                  "config dir (tuned-HOST.ini, per variant, P and dataset size class). --reps is\n"
                  "the samples per chunk of a sweep and the minimum before a decision.\n\n"
                  "On a simulated machine (--machine, --procs): the same candidates, one run each\n"
                  "(simulated time is deterministic: no statistics), the shortest mean simulated\n"
                  "frame wins, then the midpoints around the best until the gaps close. Stored in\n"
                  "tuned-sim.ini per variant, machine, P and dataset, for `sim` and simulated\n"
                  "matrix cells.");
    printf("tune options:\n"
           "      --budget S                wall-clock budget in seconds (default 120; 0 = none)\n"
           "      --chunks LIST             sweep these values (e.g. 1,2,4,8) instead of searching\n"
           "      --max-reps N              at most N samples per candidate (default 30)\n"
           "      --confidence C            of the median intervals (default 0.95)\n"
           "      --seed N                  of the measurement order (default: from the clock)\n"
           "      --no-save                 do not store the result\n"
           "      --json FILE               one result record per chunk size (JSON Lines) for report\n"
           "      --machine NAME|FILE       tune on this simulated machine (machines/*.machine) instead\n"
           "                                of the host: one deterministic run per chunk, the shortest\n"
           "                                mean simulated frame wins; stored per machine, --procs and\n"
           "                                dataset for sim --chunk auto / --steal-chunk auto\n"
           "      --procs P                 simulated processors (with --machine; instead of --threads)\n");
}

static void print_curve(FILE *f, const sw_tune_result *tr, const char *key, int model)
{
    int pc = (int)(tr->confidence * 100 + 0.5);
    fprintf(f, "\n%12s %7s %10s %21s %19s  %s\n", key, "samples", "median", "CI of median", "p25..p75", "");
    fprintf(f, "%12s %7s %10s %21s %19s\n", "", "", "ms/frame", "", "");
    double lo = 1e300, hi = 0;
    for (int i = 0; i < tr->npts; i++)
        if (tr->pts[i].n > 0) {
            lo = SW_MIN(lo, tr->pts[i].median);
            hi = SW_MAX(hi, tr->pts[i].median);
        }
    for (int i = 0; i < tr->npts; i++) {
        const sw_tune_point *q = &tr->pts[i];
        if (q->n == 0) {
            fprintf(f, "%12d %7d %10s   (not measured: budget)\n", q->chunk, 0, "-");
            continue;
        }
        int close = 0;
        for (int k = 0; k < tr->nclose; k++)
            close |= tr->close[k] == i;
        char iv[48], sp[48], mark[96] = "";
        snprintf(iv, sizeof iv, "[%.3f, %.3f]%s", q->ci_lo, q->ci_hi, q->ci_conf + 1e-9 < tr->confidence ? "*" : "");
        snprintf(sp, sizeof sp, "%.3f..%.3f", q->p25, q->p75);
        size_t ml = 0;
        if (i == tr->chosen)
            ml += (size_t)snprintf(mark + ml, sizeof mark - ml, " chosen");
        if (i == tr->best)
            ml += (size_t)snprintf(mark + ml, sizeof mark - ml, " fastest");
        else if (close)
            ml += (size_t)snprintf(mark + ml, sizeof mark - ml, " within noise");
        else if (q->dropped)
            ml += (size_t)snprintf(mark + ml, sizeof mark - ml, " dropped");
        if (q->chunk == model)
            ml += (size_t)snprintf(mark + ml, sizeof mark - ml, " (model)");
        /* bar: where the median sits between the fastest and slowest */
        char bar[24];
        int nb = hi > lo ? (int)(20 * (q->median - lo) / (hi - lo) + 0.5) : 0;
        memset(bar, '#', (size_t)nb + 1);
        bar[nb + 1] = '\0';
        fprintf(f, "%12d %7d %10.3f %21s %19s  %-22s%s\n", q->chunk, q->n, q->median, iv, sp, bar, mark);
    }
    fprintf(f, "(intervals: order-statistic %d%% interval of the median; * = fewer samples than that needs)\n", pc);
}

static json_t *point_json(const sw_tune_point *q, const sw_tune_result *tr, int i, int sweep, int model)
{
    json_t *ms = json_array();
    for (int k = 0; k < q->n; k++)
        json_array_append_new(ms, json_real(q->ms[k]));
    int close = 0;
    for (int k = 0; k < tr->nclose; k++)
        close |= tr->close[k] == i;
    return json_pack("{s:s, s:i, s:i, s:o, s:f, s:[f,f], s:f, s:f, s:b, s:b, s:b, s:b, s:i}",
                     "mode", sweep ? "sweep" : "search", "chunk", q->chunk, "stage", q->stage,
                     "sample_ms", ms, "median_ms", q->median, "median_ci", q->ci_lo, q->ci_hi,
                     "ci_coverage", q->ci_conf, "confidence", tr->confidence, "chosen", i == tr->chosen,
                     "fastest", i == tr->best, "within_noise", close, "dropped", q->dropped,
                     "model_chunk", model);
}

/* One ordinary result record per measured chunk size; the file is written
 * whole or not at all. */
static int write_records(const char *path, const sw_opts *o, const sw_volume_info *vi, const tune_ctx *c,
                         const sw_tune_result *tr, int sweep, int model, sw_error *err)
{
    sw_host h;
    json_t *host = sw_host_collect(&h, NULL) == 0 ? sw_host_to_json(&h) : NULL;
    int written = 0, rc = 0;
    for (int i = 0; i < tr->npts && rc == 0; i++) {
        const sw_tune_point *q = &tr->pts[i];
        const tune_acc *a = NULL;
        for (int k = 0; k < c->nacc; k++)
            if (c->acc[k].chunk == q->chunk)
                a = &c->acc[k];
        if (!a || a->samples == 0)
            continue;
        sw_opts oo = *o;
        oo.reps = a->samples;
        if (c->own_is_chunk)
            oo.chunk = q->chunk;
        else
            oo.steal_chunk = q->chunk;
        sw_run_result res;
        memset(&res, 0, sizeof res);
        int n = a->nframes;
        res.frames = o->frames;
        res.reps = a->samples;
        res.threads = c->vc.threads;
        res.frame_ms = a->frame_ms;
        res.median_ms = sw_median(a->frame_ms, n);
        res.p25_ms = sw_quantile(a->frame_ms, n, 0.25);
        res.p75_ms = sw_quantile(a->frame_ms, n, 0.75);
        res.min_ms = sw_quantile(a->frame_ms, n, 0);
        res.max_ms = sw_quantile(a->frame_ms, n, 1);
        double sum = 0;
        for (int k = 0; k < n; k++)
            sum += a->frame_ms[k];
        res.mean_ms = sum / n;
        res.setup_ms_median = sw_median(a->setup_ms, n);
        res.profile_ms_total = a->profile_ms_total;
        res.composite_s_total = a->composite_s_total;
        res.profiled_frames = a->profiled_frames;
        res.partitioned_frames = a->partitioned_frames;
        res.chunk = a->chunk_used;
        res.steal_chunk = a->steal_used;
        res.chunk_source = SW_CHUNK_GIVEN;
        res.thread = a->thread;
        res.image_checksum = a->checksum;
        res.oversubscribed = c->vc.threads > sw_team_online_cpus();
        snprintf(res.placement, sizeof res.placement, "%s", o->placement);
        json_t *rec = sw_record_build(&oo, vi, &res, host);
        if (!rec) {
            rc = sw_error_set(err, "cannot build the result record for chunk %d", q->chunk);
            break;
        }
        json_object_set_new(rec, "tune", point_json(q, tr, i, sweep, model));
        rc = sw_record_write(path, rec, written > 0, err);
        json_decref(rec);
        written += rc == 0;
    }
    json_decref(host);
    if (rc != 0 && written > 0)
        unlink(path);
    return rc;
}

int sw_cmd_tune(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER | SW_OPT_PARALLEL | SW_OPT_MEASURE;
    sw_error err = { { 0 }, 0 };
    tune_args ta = { .budget_s = 120, .max_reps = 30, .confidence = 0.95 };
    char **av = malloc((size_t)(argc + 1) * sizeof *av);
    if (!av)
        return 1;
    memcpy(av, argv, (size_t)argc * sizeof *av);
    av[argc] = NULL;
    int ac = argc;
    if (take_tune_args(&ac, av, &ta, &err) != 0) {
        free(av);
        return sw_cmd_fail("tune", &err);
    }
    sw_opts o;
    sw_opts_default(&o);
    /* 0 / "" = not given, so tune's own defaults can apply */
    o.frames = 0;
    o.reps = 0;
    o.threads = 0;
    o.variant[0] = '\0';
    int rc = sw_opts_parse(&o, groups, ac, av, NULL, &err);
    free(av);
    if (rc == 1) {
        usage(groups);
        return 0;
    }
    if (rc < 0)
        return sw_cmd_fail("tune", &err);
    if (ta.machine[0] && o.threads) {
        sw_error_usage(&err, "--threads: tuning on a simulated machine takes --procs P");
        return sw_cmd_fail("tune", &err);
    }
    if (ta.procs && !ta.machine[0]) {
        sw_error_usage(&err, "--procs: only with --machine (the host takes --threads P)");
        return sw_cmd_fail("tune", &err);
    }
    if (ta.machine[0] && !ta.procs) {
        sw_error_usage(&err, "--machine: --procs P is required (see --help)");
        return sw_cmd_fail("tune", &err);
    }
    if (ta.machine[0])
        o.threads = ta.procs;
    if (!o.variant[0] || !o.threads) {
        sw_error_usage(&err, "--%s is required (see --help)", !o.variant[0] ? "variant" : "threads");
        return sw_cmd_fail("tune", &err);
    }
    if (o.chunk || o.steal_chunk) {
        sw_error_usage(&err, "--chunk/--steal-chunk: tune chooses the chunk; use --chunks LIST to sweep given values");
        return sw_cmd_fail("tune", &err);
    }
    if (!o.frames)
        o.frames = 12;
    const int min_reps = o.reps ? o.reps : 6;
    if (ta.max_reps < min_reps) {
        sw_error_usage(&err, "--max-reps %d is below --reps %d", ta.max_reps, min_reps);
        return sw_cmd_fail("tune", &err);
    }
    o.reps = 1;
    sw_variant_config vc;
    if (sw_variant_config_from_opts(&vc, &o, &err) != 0)
        return sw_cmd_fail("tune", &err);
    const char *key = sw_tune_chunk_key(vc.kind);
    if (!key) {
        sw_error_usage(&err, "--variant %s has no chunk size to tune (old, old-nosteal, new, new-noprofile, new-serialpart do)",
                       o.variant);
        return sw_cmd_fail("tune", &err);
    }
    const int own_is_chunk = !strcmp(key, "chunk");
    if (ta.machine[0])
        return tune_sim(&ta, &o, &vc, own_is_chunk, own_is_chunk ? "task chunk" : "steal chunk");

    sw_volume vol;
    if (sw_dataset_load(o.dataset, &vol, &err) != 0)
        return sw_cmd_fail("tune", &err);
    sw_volume_info vi;
    sw_volume_info_from(&vi, &vol);
    sw_renderer r;
    if (sw_renderer_init(&r, &vol, &o.render, &err) != 0) {
        sw_volume_free(&vol);
        return sw_cmd_fail("tune", &err);
    }
    sw_volume_free(&vol);
    vi.nonempty = r.rle.nonempty;

    /* the model default and the scanline count of the first frame bound the search */
    int status = 0, model, rows, ih;
    {
        sw_engine *e = sw_engine_create(&r, &vc, &err);
        sw_view view;
        sw_view_for_frame(&o.view, o.step, 0, &view);
        if (!e || sw_engine_render(e, &view, &err) != 0) {
            if (e)
                sw_engine_destroy(e);
            sw_renderer_free(&r);
            return sw_cmd_fail("tune", &err);
        }
        const sw_frame_info *fi = sw_engine_frame(e);
        model = own_is_chunk ? fi->chunk : fi->steal_chunk;
        ih = fi->ih;
        rows = own_is_chunk ? fi->ih : fi->row_hi - fi->row_lo;
        sw_engine_destroy(e);
    }
    int hi = rows / vc.threads > 1 ? rows / vc.threads : 1;
    int cls = sw_tune_size_class(vi.dim);
    uint64_t seed = ta.have_seed ? ta.seed : (sw_now_ns() ^ (uint64_t)getpid());
    const char *what = own_is_chunk ? "task chunk" : "steal chunk";

    printf("tune: %s (%dx%dx%d, size class %d), variant %s, %d thread%s; %s\n", vi.name, vi.dim[0], vi.dim[1],
           vi.dim[2], cls, o.variant, vc.threads, vc.threads > 1 ? "s" : "", what);
    printf("  one sample = median of %d frames (step %g deg) after %d warm-up, fresh engine; image %dx%d\n", o.frames,
           o.step, o.warmup, o.render.image_w, o.render.image_h);
    printf("  model default %d (%d scanlines%s, P = %d); ", model, rows, own_is_chunk ? "" : " covered", vc.threads);
    if (ta.nchunks)
        printf("sweep of %d values, %d samples each", ta.nchunks, min_reps);
    else
        printf("search 1..%d, %d..%d samples per candidate", hi, min_reps, ta.max_reps);
    printf(", budget %s", ta.budget_s > 0 ? "" : "none");
    if (ta.budget_s > 0)
        printf("%g s", ta.budget_s);
    printf(", seed %llu\n", (unsigned long long)seed);
    if (vc.threads > sw_team_online_cpus())
        printf("note: %d threads on %d online CPUs: oversubscribed\n", vc.threads, sw_team_online_cpus());
    (void)ih;
    fflush(stdout);

    tune_ctx c = { .r = &r, .o = &o, .vc = vc, .own_is_chunk = own_is_chunk, .tty = isatty(STDERR_FILENO) };
    sw_tune_params p;
    sw_tune_params_default(&p);
    p.start = model;
    p.lo = 1;
    p.hi = hi;
    p.sweep = ta.chunks;
    p.nsweep = ta.nchunks;
    p.min_reps = min_reps;
    /* a sweep is a comparison: every value gets the same samples */
    p.max_reps = ta.nchunks ? min_reps : ta.max_reps;
    p.confidence = ta.confidence;
    p.budget_s = ta.budget_s;
    p.seed = seed;
    p.cost = tune_cost;
    p.ctx = &c;
    sw_tune_result tr;
    rc = sw_tune_search(&p, &tr, &err);
    if (c.tty)
        fprintf(stderr, "\r%*s\r", 60, "");
    if (rc != 0) {
        status = sw_cmd_fail("tune", &err);
        goto out;
    }
    print_curve(stdout, &tr, what, model);
    const sw_tune_point *b = &tr.pts[tr.chosen];
    char dec[256];
    sw_tune_decision_text(&tr, dec, sizeof dec);
    printf("\ndecision: %s %d (median %.3f ms/frame): %s\n", what, b->chunk, b->median, dec);
    printf("  %d samples in %.1f s\n", tr.samples, tr.elapsed_s);
    uint64_t sum0 = 0;
    int same = 1;
    for (int k = 0; k < c.nacc; k++) {
        if (k == 0)
            sum0 = c.acc[k].checksum;
        same &= c.acc[k].checksum == sum0;
    }
    printf("  images: %s\n", same ? "identical for every chunk size" : "DIFFER between chunk sizes (a renderer bug)");

    if (!ta.no_save) {
        sw_tune_entry e;
        memset(&e, 0, sizeof e);
        snprintf(e.variant, sizeof e.variant, "%s", sw_variant_names[vc.kind]);
        e.threads = vc.threads;
        e.size_class = cls;
        e.chunk = b->chunk;
        snprintf(e.dataset, sizeof e.dataset, "%s", vi.name);
        memcpy(e.dims, vi.dim, sizeof e.dims);
        e.model_chunk = model;
        e.median_ms = b->median;
        snprintf(e.decision, sizeof e.decision, "%s%.*s", ta.nchunks ? "sweep; " : "",
                 (int)sizeof e.decision - 8, dec);
        time_t now = time(NULL);
        struct tm tmv;
        gmtime_r(&now, &tmv);
        strftime(e.when, sizeof e.when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
        char path[4096];
        if (sw_tune_store(&e, path, sizeof path, &err) != 0) {
            status = sw_cmd_fail("tune", &err);
            goto out_tr;
        }
        printf("stored: %s [%s threads=%d size=%d] chunk = %d (used by --%s auto)\n", path, e.variant, e.threads,
               e.size_class, e.chunk, own_is_chunk ? "chunk" : "steal-chunk");
    }
    if (o.json[0]) {
        if (write_records(o.json, &o, &vi, &c, &tr, ta.nchunks > 0, model, &err) != 0)
            status = sw_cmd_fail("tune", &err);
        else
            printf("records: %s (%d chunk sizes)\n", o.json, c.nacc);
    }
out_tr:
    sw_tune_result_free(&tr);
out:
    for (int k = 0; k < c.nacc; k++) {
        free(c.acc[k].frame_ms);
        free(c.acc[k].setup_ms);
        free(c.acc[k].thread);
    }
    free(c.acc);
    sw_renderer_free(&r);
    return status;
}
