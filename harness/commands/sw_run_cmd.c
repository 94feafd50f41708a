/* shearbench run: time a variant over an animation, with the sync breakdown. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "sw_build_info.h"
#include "sw_commands.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_record.h"
#include "sw_run.h"
#include "sw_run_config.h"

static void print_progress(void *ctx, int done, int total)
{
    (void)ctx;
    if (isatty(STDERR_FILENO))
        fprintf(stderr, "\r  frame %d/%d", done, total);
    if (done == total && isatty(STDERR_FILENO))
        fprintf(stderr, "\r%*s\r", 30, "");
}

void sw_run_print(FILE *f, const sw_opts *o, const sw_run_result *res);
void sw_run_print(FILE *f, const sw_opts *o, const sw_run_result *res)
{
    if (!o->quiet) {
        /* per frame: ten to a line, repetition by repetition */
        for (int rep = 0; rep < res->reps; rep++) {
            fprintf(f, "rep %d ms/frame:", rep + 1);
            for (int n = 0; n < res->frames; n++)
                fprintf(f, "%s%.3f", n % 10 == 0 && n ? "\n               " : " ",
                        res->frame_ms[rep * res->frames + n]);
            fprintf(f, "\n");
        }
    }
    fprintf(f, "frame time: median %.3f ms  (p25 %.3f, p75 %.3f, min %.3f, max %.3f; %d frames)\n",
            res->median_ms, res->p25_ms, res->p75_ms, res->min_ms, res->max_ms, res->frames * res->reps);
    if (!strncmp(o->variant, "new", 3))
        fprintf(f, "profiling: %d profiled frames, %d partitions, %.3f ms of profile+partition in all (%.1f%% of composite time)\n",
                res->profiled_frames, res->partitioned_frames, res->profile_ms_total,
                res->composite_s_total > 0 ? 100.0 * res->profile_ms_total / 1e3 / res->composite_s_total : 0.0);
    fprintf(f, "per thread, seconds over all timed frames (sync waits are inside their phase):\n");
    fprintf(f, "  %3s %10s %9s %9s %9s | %9s %9s %9s %9s | %7s %6s %7s\n", "tid", "composite", "warp", "profile",
            "partition", "barrier", "lock", "flag", "idle", "rows", "steals", "wsteals");
    for (int t = 0; t < res->threads; t++) {
        const sw_run_thread *rt = &res->thread[t];
        double w[SW_W_COUNT] = { 0 };
        for (int p = 0; p < SW_PH_COUNT; p++)
            for (int k = 0; k < SW_W_COUNT; k++)
                w[k] += rt->wait_s[p][k];
        fprintf(f, "  %3d %10.4f %9.4f %9.4f %9.4f | %9.4f %9.4f %9.4f %9.4f | %7llu %6llu %7llu\n", t,
                rt->phase_s[SW_PH_COMPOSITE], rt->phase_s[SW_PH_WARP], rt->phase_s[SW_PH_PROFILE],
                rt->phase_s[SW_PH_PARTITION], w[SW_W_BARRIER], w[SW_W_LOCK], w[SW_W_FLAG], rt->idle_s,
                (unsigned long long)rt->rows, (unsigned long long)rt->steals, (unsigned long long)rt->warp_steals);
    }
    if (res->oversubscribed)
        fprintf(f, "note: %d threads on %d online CPUs: oversubscribed\n", res->threads, sw_team_online_cpus());
}

/* issue 4: the busy / memory / sync breakdown, cumulative and per thread. */
static void print_value(FILE *f, const sw_value *v, int width)
{
    char lab[64];
    sw_value_label(v, lab, sizeof lab);
    if (v->prov == SW_PROV_UNAVAILABLE)
        fprintf(f, " %9s %-*s", "-", width, lab);
    else
        fprintf(f, " %9.4f %-*s", v->v, width, lab);
}

static void print_cell(FILE *f, const char *who, const sw_bd_cell *c)
{
    fprintf(f, "  %-6s %9.4f", who, c->total_s);
    print_value(f, &c->busy, 9);
    print_value(f, &c->memory, 9);
    for (int k = 0; k < SW_W_COUNT; k++) {
        if (c->sync[k].prov == SW_PROV_UNAVAILABLE)
            fprintf(f, " %8s", "-");
        else
            fprintf(f, " %8.4f", c->sync[k].v);
    }
    if (c->clamped)
        fprintf(f, "  clamped (residual %.4f)", c->residual_s);
    fputc('\n', f);
}

static void print_breakdown(FILE *f, const sw_run_result *res)
{
    if (!res->have_breakdown)
        return;
    const sw_breakdown *bd = &res->breakdown;
    fprintf(f, "time breakdown, seconds over all timed frames (method %s; sync from the timers, measured):\n",
            bd->method);
    fprintf(f, "  %-6s %9s %9s %-9s %9s %-9s %8s %8s %8s %8s\n", "", "total", "busy", "", "memory", "", "barrier",
            "lock", "flag", "idle");
    print_cell(f, "all", &bd->cumulative);
    for (int t = 0; t < bd->threads; t++) {
        char who[16];
        snprintf(who, sizeof who, "tid %d", t);
        print_cell(f, who, &bd->thread[t].sum);
    }
    fprintf(f, "  load imbalance (max/mean over threads): busy ");
    if (isfinite(bd->busy_imbalance))
        fprintf(f, "%.3f", bd->busy_imbalance);
    else
        fprintf(f, "unavailable");
    fprintf(f, ", total - sync %.3f\n", bd->work_imbalance);
    if (res->have_calib) {
        char lab[64], d[512];
        sw_value_label(&res->calib.cpi_ideal, lab, sizeof lab);
        sw_calib_describe(&res->calib, d, sizeof d);
        fprintf(f, "  calibration: %.3f ns/work unit, %.3f ns/warped pixel, CPI_ideal %s (%s; %s%s%s; %s)\n",
                res->calib.ns_per_unit, res->calib.ns_per_warp_pixel, lab, res->calib.dataset, d,
                res->calib_measured_now && res->calib_retaken[0] ? "; retaken: " : "",
                res->calib_measured_now ? res->calib_retaken : "", res->calib.path);
    } else {
        fprintf(f, "  calibration: unavailable: %s\n", res->calib_error);
    }
    if (res->counters)
        fprintf(f, "  counters: %s\n", res->counters->choice);
}

int sw_cmd_run(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER | SW_OPT_PARALLEL | SW_OPT_MEASURE;
    sw_opts o;
    sw_error err = { { 0 }, 0 };
    sw_opts_default(&o);
    int rc = sw_opts_parse(&o, groups, argc, argv, NULL, &err);
    if (rc == 1) {
        sw_opts_usage("run", groups, "--dataset NAME|PATH --variant V --threads P [options]",
                      "Times a variant over an animation (warm-up frames first, then --reps passes\n"
                      "over --frames frames) and prints the median frame time with its spread, and\n"
                      "per thread the time in each phase and each kind of synchronization wait.");
        return 0;
    }
    if (rc < 0)
        return sw_cmd_fail("run", &err);
    sw_variant_config vc;
    if (sw_variant_config_from_opts(&vc, &o, &err) != 0)
        return sw_cmd_fail("run", &err);
    sw_volume vol;
    if (sw_dataset_load(o.dataset, &vol, &err) != 0)
        return sw_cmd_fail("run", &err);
    sw_volume_info vi;
    sw_volume_info_from(&vi, &vol);
    sw_renderer r;
    if (sw_renderer_init(&r, &vol, &o.render, &err) != 0) {
        sw_volume_free(&vol);
        return sw_cmd_fail("run", &err);
    }
    sw_volume_free(&vol);
    vi.nonempty = r.rle.nonempty;
    printf("run: %s (%dx%dx%d), variant %s, %d thread%s, %d frames x %d reps, step %g deg, image %dx%d\n",
           vi.name, vi.dim[0], vi.dim[1], vi.dim[2], o.variant, o.threads, o.threads > 1 ? "s" : "",
           o.frames, o.reps, o.step, o.render.image_w, o.render.image_h);
    char build[1024];
    sw_build_info_line(sw_build_info_get(), build, sizeof build);
    printf("build: %s\n", build);
    sw_run_backend native = { .progress = o.quiet ? NULL : print_progress };
    sw_run_out ro;
    int status = 0;
    if (sw_run_config(&r, &o, &vc, &native, &ro, &err) != 0) {
        status = sw_cmd_fail("run", &err);
    } else {
        const sw_run_result *res = &ro.res;
        sw_run_print(stdout, &o, res);
        if (res->hostload.contended)
            printf("warning: the host was busy during the timed frames (%s): these times are not this machine's "
                   "alone\n", res->hostload.why);
        print_breakdown(stdout, res);
        if (o.json[0]) {
            json_t *rec = sw_run_config_record(&ro, &o, &vi, NULL, &err);
            if (!rec || sw_record_write(o.json, rec, 0, &err) != 0)
                status = sw_cmd_fail("run", &err);
            else
                printf("record: %s\n", o.json);
            json_decref(rec);
        }
    }
    sw_run_out_free(&ro);
    sw_renderer_free(&r);
    return status;
}
