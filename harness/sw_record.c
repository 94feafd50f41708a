#include "sw_record.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sw_host.h"
#include "sw_hostload.h"
#include "sw_probe.h"
#include "sw_stats.h"

static json_t *stats_json(const double *v, int n)
{
    return json_pack("{s:f, s:f, s:f, s:f, s:f, s:i}", "median", sw_median(v, n),
                     "p25", sw_quantile(v, n, 0.25), "p75", sw_quantile(v, n, 0.75),
                     "min", sw_quantile(v, n, 0), "max", sw_quantile(v, n, 1), "n", n);
}

json_t *sw_record_build(const sw_opts *o, const sw_volume_info *vi, const sw_run_result *res, json_t *host)
{
    char when[64], sum[32];
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    snprintf(sum, sizeof sum, "%016llx", (unsigned long long)vi->checksum);
    const sw_render_opts *ro = &o->render;
    json_t *cfg = json_pack(
        "{s:s, s:s, s:[i,i,i], s:s, s:s, s:i, s:i, s:i, s:i, s:f, s:i, s:f, s:s, s:i, s:i, s:i, s:i,"
        " s:s, s:s, s:b}",
        "dataset", vi->name, "dataset_checksum", sum, "dims", vi->dim[0], vi->dim[1], vi->dim[2],
        "dataset_source", vi->source, "variant", o->variant, "threads", o->threads,
        "chunk", res->chunk, "steal_chunk", res->steal_chunk, "tile", o->tile,
        "profile_every_deg", o->profile_every, "frames", o->frames, "step_deg", o->step,
        "view", o->view_spec, "warmup", o->warmup, "reps", o->reps, "image_w", ro->image_w,
        "image_h", ro->image_h, "placement", o->placement, "mem_policy", o->mem_policy,
        "oversubscribed", res->oversubscribed);
    json_object_set_new(cfg, "chunk_source", json_string(sw_chunk_source_names[res->chunk_source]));
    if (o->scene[0])
        json_object_set_new(cfg, "scene", json_string(o->scene));
    json_object_set_new(cfg, "effects", json_pack("{s:b, s:b, s:b, s:b, s:f, s:f}", "shading", ro->shading,
                                                  "specular", ro->specular, "depth_cue", ro->depth_cue,
                                                  "rgb", ro->rgb, "max_ray_opacity", ro->max_ray_opacity,
                                                  "min_voxel_opacity", ro->min_voxel_opacity));
    int n = res->frames * res->reps;
    json_t *result = json_object();
    json_object_set_new(result, "frame_ms", stats_json(res->frame_ms, n));
    json_t *fr = json_array();
    for (int i = 0; i < n; i++)
        json_array_append_new(fr, json_real(res->frame_ms[i]));
    json_object_set_new(result, "frame_ms_all", fr);
    json_object_set_new(result, "setup_ms_median", json_real(res->setup_ms_median));
    json_object_set_new(result, "profile_ms_total", json_real(res->profile_ms_total));
    json_object_set_new(result, "composite_s_total", json_real(res->composite_s_total));
    json_object_set_new(result, "profiled_frames", json_integer(res->profiled_frames));
    json_object_set_new(result, "partitioned_frames", json_integer(res->partitioned_frames));
    snprintf(sum, sizeof sum, "%016llx", (unsigned long long)res->image_checksum);
    json_object_set_new(result, "image_checksum", json_string(sum));
    json_t *threads = json_array();
    for (int t = 0; t < res->threads; t++) {
        const sw_run_thread *rt = &res->thread[t];
        json_t *th = json_object(), *ph = json_object();
        for (int p = 0; p < SW_PH_COUNT; p++) {
            json_t *w = json_object();
            for (int k = 0; k < SW_W_COUNT - 1; k++)
                json_object_set_new(w, sw_schema_waits[k], json_real(rt->wait_s[p][k]));
            json_object_set_new(ph, sw_phase_names[p], json_pack("{s:f, s:o}", "total_s", rt->phase_s[p], "wait_s", w));
        }
        json_object_set_new(th, "tid", json_integer(t));
        json_object_set_new(th, "phases", ph);
        json_object_set_new(th, "idle_s", json_real(rt->idle_s));
        json_object_set_new(th, "rows", json_integer((json_int_t)rt->rows));
        json_object_set_new(th, "steals", json_integer((json_int_t)rt->steals));
        json_object_set_new(th, "steal_rows", json_integer((json_int_t)rt->steal_rows));
        json_object_set_new(th, "warp_tasks", json_integer((json_int_t)rt->tiles));
        json_object_set_new(th, "warp_steals", json_integer((json_int_t)rt->warp_steals));
        json_object_set_new(th, "work_units", json_integer((json_int_t)rt->work_units));
        json_array_append_new(threads, th);
    }
    json_t *rec = json_pack("{s:s, s:s, s:s, s:o, s:o, s:o}", "schema", SW_RECORD_SCHEMA, "kind", "native",
                            "time", when, "config", cfg, "result", result, "threads", threads);
    if (!host) {
        sw_host h;
        if (sw_host_collect(&h, NULL) == 0) {
            host = sw_host_to_json(&h);
            sw_probe_attach_summary(host);
        }
    } else {
        json_incref(host);
    }
    if (host)
        json_object_set_new(rec, "host", host);
    /* the busy-host guard (sw_hostload.h): what else ran during the timed frames */
    if (res->hostload.cpus > 0) {
        json_object_set_new(rec, "host_load", sw_hostload_json(&res->hostload));
        json_object_set_new(rec, "contended", json_boolean(res->hostload.contended));
    } else {
        /* not a timed native run (the simulator's records): nothing sampled */
        json_object_set_new(rec, "host_load", json_string("unavailable:not-sampled"));
    }
    sw_breakdown_record_add(rec, res);   /* issue 4: `breakdown` and `counters` objects */
    return rec;
}

int sw_record_write(const char *path, json_t *rec, int append, sw_error *err)
{
    char *line = json_dumps(rec, JSON_COMPACT | JSON_REAL_PRECISION(10));
    if (!line)
        return sw_error_set(err, "cannot encode the result record as JSON");
    size_t n = strlen(line);
    int rc = 0;
    if (!append) {
        line[n] = '\n';
        rc = sw_write_file_atomic(path, line, n + 1, err);
        line[n] = '\0';
    } else {
        /* one write() of a whole line with O_APPEND: a reader never sees half a record */
        int fd = open(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (fd < 0) {
            rc = sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
        } else {
            char *buf = malloc(n + 1);
            if (!buf) {
                rc = sw_error_set(err, "out of memory");
            } else {
                memcpy(buf, line, n);
                buf[n] = '\n';
                ssize_t w = write(fd, buf, n + 1);
                if (w != (ssize_t)(n + 1) || fsync(fd) != 0)
                    rc = sw_error_set(err, "cannot append to '%s': %s", path, strerror(errno));
                free(buf);
            }
            close(fd);
        }
    }
    free(line);
    return rc;
}
