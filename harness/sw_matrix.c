#include "sw_matrix.h"
#include "sw_matrix_int.h"
#include "sw_scene.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "sw_calib.h"
#include "sw_dataset.h"
#include "sw_host.h"
#include "sw_hostload.h"
#include "sw_image.h"
#include "sw_probe.h"
#include "sw_record.h"
#include "sw_run.h"
#include "sw_run_config.h"
#include "sw_variants.h"

/* The matrix runner (sw_matrix.h): cells in fresh child processes, records,
 * images, resumption; the file itself is read in sw_matrix_parse.c. */

int sw_matrix_cell_opts(const sw_matrix *m, const sw_matrix_cell *c, sw_opts *o, sw_error *err)
{
    sw_opts_default(o);
    if (m->scene[0]) {
        sw_scene sc;
        if (sw_scene_load(m->scene, &sc, err) != 0)
            return sw_error_prefix(err, "%s: key 'scene'", m->path);
        o->render = sc.render;
        snprintf(o->scene, sizeof o->scene, "%s", sc.path);
    }
    snprintf(o->dataset, sizeof o->dataset, "%s", c->dataset);
    snprintf(o->variant, sizeof o->variant, "%s", c->variant);
    o->threads = c->threads;
    o->chunk = c->chunk;
    o->steal_chunk = c->steal_chunk;
    o->frames = m->frames;
    o->step = m->step;
    o->warmup = m->warmup;
    o->reps = m->reps;
    o->render.image_w = c->image_w > 0 ? c->image_w : m->image_w;
    o->render.image_h = c->image_h > 0 ? c->image_h : m->image_h;
    snprintf(o->view_spec, sizeof o->view_spec, "%s", m->view);
    if (sw_view_parse(&o->view, m->view, err) != 0)
        return -1;
    snprintf(o->counters, sizeof o->counters, "%s", m->counters);
    o->quiet = 1;
    return 0;
}

/* ---- results file ------------------------------------------------------------ */

int sw_matrix_read_done(const char *results, int repair, json_t **ids, sw_error *err)
{
    *ids = json_object();
    FILE *f = fopen(results, "r");
    if (!f) {
        if (errno == ENOENT)
            return 0;
        return sw_error_set(err, "cannot open '%s': %s", results, strerror(errno));
    }
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    long good_end = 0, pos = 0;
    int n = 0;
    while ((len = getline(&line, &cap, f)) > 0) {
        pos += len;
        if (line[len - 1] != '\n')
            break;                          /* torn: written by nobody we trust */
        good_end = pos;
        json_t *rec = json_loadb(line, (size_t)len, 0, NULL);
        const char *id = rec ? json_string_value(json_object_get(rec, "cell")) : NULL;
        json_t *rv = rec ? json_object_get(rec, "round") : NULL;
        json_int_t round = json_is_integer(rv) ? json_integer_value(rv) : 1;
        if (id && round >= 1) {
            char key[32];
            snprintf(key, sizeof key, "%lld", (long long)round);
            json_t *rounds = json_object_get(*ids, id);
            if (!rounds) {
                rounds = json_object();
                json_object_set_new(*ids, id, rounds);
            }
            if (!json_object_get(rounds, key)) {
                json_object_set_new(rounds, key, json_true());
                n++;
            }
        }
        json_decref(rec);
    }
    free(line);
    fclose(f);
    if (repair && pos != good_end && truncate(results, good_end) != 0)
        return sw_error_set(err, "cannot cut the torn last line of '%s': %s", results, strerror(errno));
    return n;
}

int sw_matrix_done_has(const json_t *ids, const char *cell, int round)
{
    char key[32];
    snprintf(key, sizeof key, "%d", round);
    return json_object_get(json_object_get(ids, cell), key) != NULL;
}

/* ---- the runner ----------------------------------------------------------------- */

static double now_s(void)
{
    return sw_now_ns() / 1e9;
}

static json_t *cell_config(const sw_matrix *m, const sw_matrix_cell *c)
{
    if (c->sim)
        return json_pack("{s:s, s:s, s:i, s:i, s:i, s:i, s:f, s:i, s:i, s:s, s:s, s:I, s:i, s:i}", "dataset",
                         c->dataset, "variant", c->variant, "threads", c->threads, "chunk", c->chunk,
                         "steal_chunk", c->steal_chunk, "frames", m->frames, "step_deg", m->step, "image_w",
                         c->image_w, "image_h", c->image_h, "view", m->view, "machine", c->machine, "cache_size",
                         (json_int_t)c->cache_size, "line", (int)c->line, "assoc", (int)c->assoc);
    return json_pack("{s:s, s:s, s:i, s:i, s:i, s:i, s:f, s:i, s:i, s:i, s:i, s:s}", "dataset", c->dataset,
                     "variant", c->variant, "threads", c->threads, "chunk", c->chunk, "steal_chunk",
                     c->steal_chunk, "frames", m->frames, "step_deg", m->step, "warmup", m->warmup, "reps",
                     m->reps, "image_w", c->image_w, "image_h", c->image_h, "view", m->view);
}

int sw_matrix_write_failed(const char *results, const sw_matrix *m, const sw_matrix_cell *c, int round,
                           const char *reason, json_t *host, json_t *extra, sw_error *err)
{
    char when[64];
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    json_t *rec = json_pack("{s:s, s:s, s:s, s:s, s:s, s:s, s:s, s:o}", "schema", SW_RECORD_SCHEMA, "kind",
                            c->sim ? "simulated" : "native", "matrix", m->name, "cell", c->id, "status", "failed", "reason", reason,
                            "time", when, "config", cell_config(m, c));
    json_object_set_new(rec, "round", json_integer(round));
    json_object_set_new(rec, "rounds", json_integer(m->rounds));
    if (host)
        json_object_set(rec, "host", host);
    if (extra)
        json_object_update(rec, extra);
    int rc = sw_record_write(results, rec, 1, err);
    json_decref(rec);
    return rc;
}

static void write_all(int fd, const char *s, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, s, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return;
        s += w;
        n -= (size_t)w;
    }
}

/* The child: measure one cell on the inherited renderer, send "R<json>" or
 * "E<message>" down fd. Never returns. */
/* The last frame as a PNG, once per distinct image: every variant must give
 * the bit-identical frame, so cells of one dataset normally share a file. */
static void save_image(const char *out_dir, const sw_matrix_cell *c, const sw_image *img, json_t *rec)
{
    char name[SW_MATRIX_NAME], rel[SW_MATRIX_NAME + 64], path[4096];
    size_t k = 0;
    for (const char *p = c->dataset; *p && k + 1 < sizeof name; p++)
        name[k++] = ((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '-')
                        ? *p : '_';
    name[k] = '\0';
    snprintf(rel, sizeof rel, "images/%s-%016llx.png", name, (unsigned long long)sw_image_checksum(img));
    snprintf(path, sizeof path, "%s/images", out_dir);
    sw_error err = { { 0 }, 0 };
    if (sw_mkdir_p(path, &err) == 0) {
        snprintf(path, sizeof path, "%s/%s", out_dir, rel);
        /* a file left by an earlier run (--resume) is reused only when it
         * holds this image: a full disk may have left it empty or cut */
        if (sw_image_file_matches(path, img, NULL) == 0 || sw_image_write(path, img, &err) == 0) {
            json_object_set_new(rec, "image", json_string(rel));
            return;
        }
    }
    json_object_set_new(rec, "image_error", json_string(err.msg));
}

/* What a frame must move at least, for the report's memory-bandwidth lower
 * bound: the run-length encoded copy of the last frame's principal axis read
 * once (sw_rle_axis_bytes: offsets, runs, stored voxels and their pads,
 * pair intervals), the intermediate
 * image written once and the final image written once. Caches can only make
 * the real traffic larger than this (misses, write-allocate), never smaller
 * when the volume does not fit in them. */
static json_t *stream_json(const sw_renderer *r, int threads)
{
    const sw_rle_axis *a = r->ax;
    json_t *o = json_object();
    if (!a) {
        json_object_set_new(o, "bytes_per_frame", json_string("unavailable:no-frame"));
        return o;
    }
    double vol = (double)sw_rle_axis_bytes(a);
    double inter = (double)r->f.iw * r->f.ih * r->pstride * sizeof(float);
    double fin = (double)r->opts.image_w * r->opts.image_h * 4 * sizeof(float);
    json_object_set_new(o, "bytes_per_frame", json_real(vol + inter + fin));
    json_object_set_new(o, "volume_bytes", json_real(vol));
    json_object_set_new(o, "image_bytes", json_real(inter + fin));
    sw_host_probe *hp = malloc(sizeof *hp);
    double gbps;
    sw_error err = { { 0 }, 0 };
    if (!hp) {
        json_object_set_new(o, "bandwidth_gbps", json_string("unavailable:out-of-memory"));
    } else if (sw_probe_load_saved(hp, &err) != 0) {
        json_object_set_new(o, "bandwidth_gbps", json_string("unavailable:no-probe (run shearbench probe)"));
    } else if (sw_probe_bandwidth_gbps(hp, "copy", threads, &gbps) == 0 ||
               sw_probe_bandwidth_gbps(hp, "copy", 0, &gbps) == 0) {
        json_object_set_new(o, "bandwidth_gbps", json_real(gbps));
        json_object_set_new(o, "bandwidth_source", json_string("probe: copy"));
    } else {
        json_object_set_new(o, "bandwidth_gbps", json_string("unavailable:probe-without-bandwidth"));
    }
    free(hp);
    return o;
}

void sw_matrix_child_run(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                         json_t *host, const char *out_dir, int fd)
{
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    sw_error err = { { 0 }, 0 };
    sw_opts o;
    sw_variant_config vc;
    sw_run_out ro;
    if (c->sim) {
        json_t *rec = NULL;
        if (sw_matrix_sim_cell(m, c, r, vi, host, &rec, &err) != 0) {
            write_all(fd, "E", 1);
            write_all(fd, err.msg, strlen(err.msg));
            _exit(1);
        }
        json_object_set_new(rec, "matrix", json_string(m->name));
        json_object_set_new(rec, "cell", json_string(c->id));
        json_object_set_new(rec, "status", json_string("ok"));
        sw_image simg = { r->opts.image_w, r->opts.image_h, r->final };
        save_image(out_dir, c, &simg, rec);
        char *s = json_dumps(rec, JSON_COMPACT | JSON_REAL_PRECISION(10));
        write_all(fd, "R", 1);
        if (s)
            write_all(fd, s, strlen(s));
        _exit(s ? 0 : 1);
    }
    const sw_run_backend native = { 0 };
    json_t *rec = NULL;
    if (sw_matrix_cell_opts(m, c, &o, &err) != 0 || sw_variant_config_from_opts(&vc, &o, &err) != 0 ||
        sw_run_config(r, &o, &vc, &native, &ro, &err) != 0 || !(rec = sw_run_config_record(&ro, &o, vi, host, &err))) {
        write_all(fd, "E", 1);
        write_all(fd, err.msg, strlen(err.msg));
        _exit(1);
    }
    sw_image img = { r->opts.image_w, r->opts.image_h, r->final };
    json_object_set_new(rec, "matrix", json_string(m->name));
    json_object_set_new(rec, "cell", json_string(c->id));
    json_object_set_new(rec, "status", json_string("ok"));
    save_image(out_dir, c, &img, rec);
    json_object_set_new(rec, "stream", stream_json(r, c->threads));
    char *s = json_dumps(rec, JSON_COMPACT | JSON_REAL_PRECISION(10));
    write_all(fd, "R", 1);
    if (s)
        write_all(fd, s, strlen(s));
    _exit(s ? 0 : 1);
}

pid_t sw_matrix_fork_cell(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                          json_t *host, const char *out_dir, int *fd, sw_error *err)
{
    int pfd[2];
    if (pipe2(pfd, O_CLOEXEC) != 0)
        return sw_error_set(err, "cannot create a pipe: %s", strerror(errno));
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) {
        close(pfd[0]);
        close(pfd[1]);
        return sw_error_set(err, "cannot fork a cell process: %s", strerror(errno));
    }
    if (pid == 0) {
        close(pfd[0]);
        sw_matrix_child_run(m, c, r, vi, host, out_dir, pfd[1]);
    }
    close(pfd[1]);
    *fd = pfd[0];
    return pid;
}

typedef struct cell_outcome {
    int stopped, ok;
    /* why the cell failed; room for the longest whole: a dataset's error
     * (SW_ERROR_MAX) after "dataset: " */
    char reason[sizeof "dataset: " + SW_ERROR_MAX];
    json_t *rec;
} cell_outcome;

static int run_cell(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                    json_t *host, const char *out_dir, volatile sig_atomic_t *stop, cell_outcome *out,
                    sw_error *err)
{
    memset(out, 0, sizeof *out);
    int fd;
    pid_t pid = sw_matrix_fork_cell(m, c, r, vi, host, out_dir, &fd, err);
    if (pid < 0)
        return -1;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    double deadline = now_s() + m->cell_budget_s;
    int timed_out = 0;
    for (;;) {
        if (stop && *stop) {
            out->stopped = 1;
            break;
        }
        double left = deadline - now_s();
        if (left <= 0) {
            timed_out = 1;
            break;
        }
        struct pollfd p = { fd, POLLIN, 0 };
        int pr = poll(&p, 1, (int)SW_MIN(left * 1000 + 1, 200));
        if (pr < 0 && errno != EINTR)
            break;
        if (pr <= 0)
            continue;
        if (buf && n + 4096 > cap) {
            char *nb = realloc(buf, cap * 2);
            if (!nb)
                free(buf);
            buf = nb;
            cap *= 2;
        }
        if (!buf)
            break;
        ssize_t got = read(fd, buf + n, cap - n - 1);
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0)
            break;
        n += (size_t)got;
    }
    close(fd);
    if (out->stopped || timed_out)
        kill(pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    /* Ctrl-C reaches the whole process group: a child killed by SIGINT or
     * SIGTERM is a stop, not a failed cell, even if our own flag has not
     * been seen yet */
    if ((stop && *stop) ||
        (WIFSIGNALED(status) && (WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGTERM)))
        out->stopped = 1;
    if (out->stopped) {
        free(buf);
        return 0;
    }
    if (!buf) {
        snprintf(out->reason, sizeof out->reason, "out of memory reading the cell's record");
    } else if (timed_out) {
        snprintf(out->reason, sizeof out->reason, "exceeded the cell budget of %g s (cell_budget)",
                 m->cell_budget_s);
    } else if (WIFSIGNALED(status)) {
        snprintf(out->reason, sizeof out->reason, "crashed: signal %d (%s)", WTERMSIG(status),
                 strsignal(WTERMSIG(status)));
    } else {
        buf[n] = '\0';
        if (n > 0 && buf[0] == 'R' && WEXITSTATUS(status) == 0) {
            json_error_t je;
            out->rec = json_loadb(buf + 1, n - 1, 0, &je);
            if (out->rec)
                out->ok = 1;
            else
                snprintf(out->reason, sizeof out->reason, "the cell's record is not JSON: %s", je.text);
        } else if (n > 0 && buf[0] == 'E') {
            snprintf(out->reason, sizeof out->reason, "%s", buf + 1);
        } else {
            snprintf(out->reason, sizeof out->reason, "the cell process exited with status %d and no record",
                     WEXITSTATUS(status));
        }
    }
    free(buf);
    return 0;
}

void sw_matrix_load_dataset(const sw_matrix *m, const sw_matrix_cell *c, sw_matrix_loaded *ds)
{
    if (!strcmp(ds->name, c->dataset))
        return;
    if (ds->have)
        sw_renderer_free(&ds->r);
    ds->have = 0;
    ds->err[0] = '\0';
    snprintf(ds->name, sizeof ds->name, "%s", c->dataset);
    sw_volume vol;
    sw_error e2 = { { 0 }, 0 };
    sw_opts o;
    sw_matrix_cell_opts(m, c, &o, NULL);
    if (sw_dataset_load(c->dataset, &vol, &e2) == 0) {
        sw_volume_info_from(&ds->vi, &vol);
        if (sw_renderer_init(&ds->r, &vol, &o.render, &e2) == 0) {
            ds->have = 1;
            ds->vi.nonempty = ds->r.rle.nonempty;
        }
    }
    sw_volume_free(&vol);
    if (!ds->have)
        snprintf(ds->err, sizeof ds->err, "%s", e2.msg);
}

/* {"waited_s", "quiet", "why"}: the wait for a quiet host before a cell. */
static json_t *wait_quiet(int threads, double max_s)
{
    sw_hostload last;
    double waited = 0;
    int quiet = sw_hostload_wait_quiet(threads, max_s, 0.25, &waited, &last);
    json_t *o = json_pack("{s:f, s:b, s:f}", "waited_s", waited, "quiet", quiet, "limit_s", max_s);
    if (o && !quiet)
        json_object_set_new(o, "why", json_sprintf("gave up after %.1f s: %s", waited, last.why));
    return o;
}

/* {"before": probe, "after": probe, "drift_pct": {"v", "prov": "derived"}} */
static json_t *host_speed_json(double before, double after)
{
    json_t *o = json_object();
    json_object_set_new(o, "before", sw_hostspeed_json(before));
    json_object_set_new(o, "after", sw_hostspeed_json(after));
    if (isfinite(before) && isfinite(after) && before > 0)
        json_object_set_new(o, "drift_pct", json_pack("{s:f, s:s}", "v", 100.0 * (after - before) / before, "prov",
                                                      "derived"));
    return o;
}

/* The host's calibration before the cells, so they need not each take it:
 * loaded, or taken now (on a quiet host); with --wait-quiet a busy host is
 * waited for. What happened goes to st->calib. */
static void ensure_calibration(const sw_matrix_run_opts *ro, sw_matrix_run_stats *st)
{
    sw_calib cal;
    sw_error cerr = { { 0 }, 0 };
    char why[512];
    int measured = 0;
    int rc = sw_calib_get_ex(&cal, &measured, why, sizeof why, &cerr);
    if (rc != 0 && ro->wait_quiet_s > 0 && strstr(cerr.msg, "busy")) {
        cerr.msg[0] = '\0';
        rc = sw_calib_take(&cal, 2, ro->wait_quiet_s, NULL, 0, 0, NULL, &cerr);
        measured = 1;
    }
    if (rc == 0) {
        char d[512];
        sw_calib_describe(&cal, d, sizeof d);
        snprintf(st->calib, sizeof st->calib, "calibration %.3f ns/unit, %.400s%s%.300s", cal.ns_per_unit, d,
                 measured ? "; taken now: " : "", measured ? why : "");
    } else {
        snprintf(st->calib, sizeof st->calib, "calibration unavailable: %s", cerr.msg);
    }
}

/* Whether (cell i, round k) is this run's to do (all of them without `only`). */
static int unit_mine(const sw_matrix_run_opts *ro, int rounds, int i, int k)
{
    return !ro->only || ro->only[(size_t)i * (size_t)rounds + (size_t)k - 1];
}

int sw_matrix_cell_tuned(const sw_matrix *m, const sw_matrix_cell *c)
{
    if (!c->sim || !m->ntune_procs)
        return 0;
    if (!(sw_matrix_uses_chunk(c->variant)   ? c->chunk == 0
          : sw_matrix_uses_steal(c->variant) ? c->steal_chunk == 0
                                             : 0))
        return 0;
    for (int i = 0; i < m->ntune_procs; i++)
        if (m->tune_procs[i] == c->threads)
            return 1;
    return 0;
}

int sw_matrix_run(const sw_matrix *m, const sw_matrix_run_opts *ro, sw_matrix_run_stats *st, sw_error *err)
{
    if (m->sim && (ro->jobs > 1 || m->ntune_procs > 0))
        return sw_matrix_run_pool(m, ro, st, err);
    memset(st, 0, sizeof *st);
    char results[2048];
    if (sw_mkdir_p(ro->out_dir, err) != 0)
        return -1;
    if (ro->results)
        snprintf(results, sizeof results, "%s", ro->results);
    else
        snprintf(results, sizeof results, "%s/results.jsonl", ro->out_dir);
    json_t *done = NULL;
    if (ro->resume || ro->results) {
        if (sw_matrix_read_done(results, 1, &done, err) < 0) {
            json_decref(done);
            return -1;
        }
    } else {
        done = json_object();
        struct stat sb;
        if (stat(results, &sb) == 0) {
            /* a fresh run keeps the previous results one generation back
             * rather than mixing or silently losing them */
            char prev[2100];
            snprintf(prev, sizeof prev, "%s.prev", results);
            if (rename(results, prev) != 0) {
                json_decref(done);
                return sw_error_set(err, "cannot move '%s' aside: %s", results, strerror(errno));
            }
        }
    }
    int rounds = SW_MAX(m->rounds, 1), total = 0, mine = 0;
    for (int i = 0; i < m->ncells; i++)
        for (int k = 1; k <= rounds; k++)
            if (unit_mine(ro, rounds, i, k)) {
                mine++;
                total += !sw_matrix_done_has(done, m->cells[i].id, k);
            }
    st->skipped = mine - total;

    json_t *host = NULL;
    sw_host h;
    if (sw_host_collect(&h, NULL) == 0)
        host = sw_host_to_json(&h);
    sw_probe_attach_summary(host);      /* what the report's machines table shows */
    if (total > 0 && !m->sim)
        ensure_calibration(ro, st);

    sw_matrix_loaded ds;
    memset(&ds, 0, sizeof ds);
    int rc = SW_MATRIX_OK, index = 0;
    double t0 = now_s();
    double speed = NAN;      /* the last host-speed probe, while nothing happened since */
    /* Cells come dataset-major from expand(), so [g, end) is one dataset;
     * its rounds interleave its cells and it is loaded once. */
    for (int g = 0, end; g < m->ncells && rc == SW_MATRIX_OK; g = end) {
        for (end = g + 1; end < m->ncells && !strcmp(m->cells[end].dataset, m->cells[g].dataset); end++) {
        }
        speed = NAN;
        for (int round = 1; round <= rounds && rc == SW_MATRIX_OK; round++)
            for (int i = g; i < end; i++) {
                const sw_matrix_cell *c = &m->cells[i];
                if (!unit_mine(ro, rounds, i, round) || sw_matrix_done_has(done, c->id, round))
                    continue;
                if ((ro->stop && *ro->stop) || (ro->max_cells > 0 && st->run >= ro->max_cells)) {
                    rc = SW_MATRIX_STOPPED;
                    break;
                }
                sw_matrix_load_dataset(m, c, &ds);
                index++;
                sw_matrix_event ev = { .index = index, .total = total, .cell = c, .round = round,
                                       .rounds = rounds, .elapsed_s = now_s() - t0, .host_giter_s = NAN };
                if (ro->event)
                    ro->event(ro->ctx, &ev);
                double c0 = now_s();
                cell_outcome out;
                json_t *first = NULL, *wq = NULL;
                double sp_before = NAN;
                for (int attempt = 0; attempt < 2; attempt++) {
                    if (!c->sim && ro->wait_quiet_s > 0) {
                        json_decref(wq);
                        wq = wait_quiet(c->threads, ro->wait_quiet_s);
                        speed = NAN;
                    }
                    if (!c->sim && !isfinite(speed))
                        speed = sw_hostspeed_probe();
                    sp_before = speed;
                    if (!ds.have) {
                        memset(&out, 0, sizeof out);
                        snprintf(out.reason, sizeof out.reason, "dataset: %s", ds.err);
                    } else if (run_cell(m, c, &ds.r, &ds.vi, host, ro->out_dir, ro->stop, &out, err) != 0) {
                        rc = -1;
                        break;
                    }
                    if (out.stopped)
                        break;
                    if (!c->sim)
                        speed = sw_hostspeed_probe();
                    /* a contended run, when the matrix may wait for a quiet
                     * host: once more, after waiting */
                    if (attempt || !out.ok || c->sim || !(ro->wait_quiet_s > 0) ||
                        !json_is_true(json_object_get(out.rec, "contended")))
                        break;
                    json_t *fm = json_object_get(json_object_get(out.rec, "result"), "frame_ms");
                    first = json_pack("{s:s, s:O, s:O}", "why",
                                      json_string_value(json_object_get(json_object_get(out.rec, "host_load"), "why")),
                                      "median_ms", json_object_get(fm, "median"), "host_load",
                                      json_object_get(out.rec, "host_load"));
                    json_decref(out.rec);
                    out.rec = NULL;
                    st->reruns++;
                    ev.rerun = 1;
                }
                if (rc != SW_MATRIX_OK) {
                    json_decref(first);
                    json_decref(wq);
                    break;
                }
                if (out.stopped) {
                    json_decref(first);
                    json_decref(wq);
                    rc = SW_MATRIX_STOPPED;
                    break;
                }
                int wrc;
                if (out.ok) {
                    json_object_set_new(out.rec, "round", json_integer(round));
                    json_object_set_new(out.rec, "rounds", json_integer(rounds));
                    if (!c->sim)
                        json_object_set_new(out.rec, "host_speed", host_speed_json(sp_before, speed));
                    if (wq)
                        json_object_set(out.rec, "wait_quiet", wq);
                    if (first)
                        json_object_set(out.rec, "rerun", first);
                    if (ro->extra)
                        json_object_update(out.rec, ro->extra);
                    wrc = sw_record_write(results, out.rec, 1, err);
                    json_t *fm = json_object_get(json_object_get(out.rec, "result"), "frame_ms");
                    ev.median_ms = json_number_value(json_object_get(fm, "median"));
                    ev.p25_ms = json_number_value(json_object_get(fm, "p25"));
                    ev.p75_ms = json_number_value(json_object_get(fm, "p75"));
                    ev.contended = json_is_true(json_object_get(out.rec, "contended"));
                    /* the record lives until the event is sent */
                    ev.contended_why = json_string_value(json_object_get(json_object_get(out.rec, "host_load"), "why"));
                    ev.host_giter_s = speed;
                    st->ok++;
                    st->contended += ev.contended;
                } else {
                    wrc = sw_matrix_write_failed(results, m, c, round, out.reason, host, ro->extra, err);
                    st->failed++;
                    ev.reason = out.reason;
                }
                json_decref(first);
                json_decref(wq);
                st->run++;
                if (wrc != 0) {
                    json_decref(out.rec);
                    rc = -1;
                    break;
                }
                ev.finished = 1;
                ev.ok = out.ok;
                ev.cell_s = now_s() - c0;
                ev.elapsed_s = now_s() - t0;
                if (ro->event)
                    ro->event(ro->ctx, &ev);
                json_decref(out.rec);
            }
    }
    if (ds.have)
        sw_renderer_free(&ds.r);
    json_decref(host);
    json_decref(done);
    if (rc == SW_MATRIX_OK && st->failed)
        rc = SW_MATRIX_FAILED_CELLS;
    return rc;
}
