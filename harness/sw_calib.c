#include "sw_calib.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "sw_breakdown.h"
#include "sw_build_info.h"
#include "sw_dataset.h"
#include "sw_hostload.h"
#include "sw_run.h"

void sw_calib_build(char *out, size_t n)
{
    /* the whole build: a kernel of another commit (or an edited tree) may
     * cost differently per unit, so its calibration is retaken */
    const sw_build_info *b = sw_build_info_get();
    char line[1024];
    sw_build_info_line(b, line, sizeof line);
    snprintf(out, n, "%.200s; model %d", line, SW_CALIB_MODEL);
}

void sw_calib_kernel(char *out, size_t n)
{
    struct utsname u;
    snprintf(out, n, "%s", uname(&u) == 0 ? u.release : "unknown");
}

int sw_calib_path(char *out, size_t n, sw_error *err)
{
    char dir[1024], host[256] = "";
    if (sw_config_dir(dir, sizeof dir, err) != 0)
        return -1;
    if (gethostname(host, sizeof host - 1) != 0 || !host[0])
        snprintf(host, sizeof host, "localhost");
    /* a host name is one path component; anything odd becomes '_' */
    for (char *p = host; *p; p++)
        if (*p == '/' || *p == ' ')
            *p = '_';
    if ((size_t)snprintf(out, n, "%s/calib-%s.json", dir, host) >= n)
        return sw_error_set(err, "calibration path under '%s' is too long", dir);
    return 0;
}

/* ---- measuring ---------------------------------------------------------- */

int sw_calib_measure(sw_calib *c, const char *dataset, int image, int frames, const char *counters_spec,
                     sw_error *err)
{
    memset(c, 0, sizeof *c);
    dataset = dataset && *dataset ? dataset : SW_CALIB_DATASET;
    image = image > 0 ? image : SW_CALIB_IMAGE;
    frames = frames > 0 ? frames : SW_CALIB_FRAMES;
    counters_spec = counters_spec && *counters_spec ? counters_spec : "auto";
    sw_opts o;
    sw_opts_default(&o);
    o.render.image_w = o.render.image_h = image;
    sw_volume vol;
    if (sw_dataset_load(dataset, &vol, err) != 0)
        return sw_error_prefix(err, "calibration");
    sw_renderer r;
    int rc = sw_renderer_init(&r, &vol, &o.render, err);
    sw_volume_free(&vol);
    if (rc != 0)
        return sw_error_prefix(err, "calibration");
    sw_variant_config vc;
    sw_variant_config_default(&vc);
    vc.kind = SW_VAR_SERIAL;
    vc.threads = 1;
    vc.step = o.step;
    sw_counters *ctx = sw_calloc(1, sizeof *ctx, err);
    double *ru = ctx ? sw_calloc((size_t)frames * 2, sizeof *ru, err) : NULL, *rp = ru ? ru + frames : NULL;
    sw_engine *e = ru ? sw_engine_create(&r, &vc, err) : NULL;
    sw_team *team = e ? sw_team_of_sync(sw_engine_sync(e)) : NULL;
    rc = -1;
    if (!e || sw_counters_setup(ctx, counters_spec, NULL, err) != 0 ||
        (team && sw_team_counters_attach(team, ctx, err) != 0))
        goto done;
    sw_counter_sample work = { 0 };
    /* Per-frame rates, and their minimum as the estimate: the timers are
     * wall clock, and on a shared machine preemption only ever adds time.
     * Their median says how much the frames spread. */
    double best_unit = INFINITY, best_px = INFINITY;
    int nru = 0, nrp = 0;
    sw_hostload_sample hb, ha;
    sw_view view;
    const int warmup = 4;
    for (int n = -warmup; n < frames; n++) {
        if (n == 0)
            sw_hostload_sample_now(&hb);
        sw_view_for_frame(&o.view, o.step, n < 0 ? n + warmup : n, &view);
        if (sw_engine_render(e, &view, err) != 0)
            goto done;
        if (n < 0)
            continue;
        sw_sync sy = sw_engine_sync(e);
        const sw_thread_times *tt = sy.ops->times(sy.be, 0);
        double units = (double)sw_engine_work(e, 0)->work_units;
        double px = team ? (double)sw_team_warped(team, 0) : (double)image * image;
        c->composite_s += tt->phase_ns[SW_PH_COMPOSITE] / 1e9;
        c->warp_s += tt->phase_ns[SW_PH_WARP] / 1e9;
        c->units += units;
        c->warp_pixels += px;
        if (units > 0 && tt->phase_ns[SW_PH_COMPOSITE] / units < best_unit)
            best_unit = tt->phase_ns[SW_PH_COMPOSITE] / units;
        if (px > 0 && tt->phase_ns[SW_PH_WARP] / px < best_px)
            best_px = tt->phase_ns[SW_PH_WARP] / px;
        if (units > 0)
            ru[nru++] = tt->phase_ns[SW_PH_COMPOSITE] / units;
        if (px > 0)
            rp[nrp++] = tt->phase_ns[SW_PH_WARP] / px;
        const sw_bd_counts *bc = team ? sw_team_counts(team, 0) : NULL;
        if (bc) {
            sw_counter_sample_add(&work, &bc->work[SW_PH_COMPOSITE]);
            sw_counter_sample_add(&work, &bc->work[SW_PH_WARP]);
        }
    }
    sw_hostload_sample_now(&ha);
    sw_hostload guard;
    sw_hostload_judge(&guard, 1, sw_hostload_cpus(), &hb, &ha);
    c->quiet = !guard.contended;
    snprintf(c->host_load, sizeof c->host_load, "%s", guard.contended ? guard.why : "quiet");
    if (!(c->units > 0) || !(c->composite_s > 0) || !(c->warp_s > 0) || !(c->warp_pixels > 0)) {
        sw_error_set(err, "calibration: dataset '%s' gave no work to time (%.0f units, %.6f s composite)",
                     dataset, c->units, c->composite_s);
        goto done;
    }
    c->ns_per_unit = best_unit;
    c->ns_per_warp_pixel = best_px;
    c->ns_per_unit_median = sw_median(ru, nru);
    c->ns_per_warp_pixel_median = sw_median(rp, nrp);
    c->spread_pct = 100.0 * (c->ns_per_unit_median - best_unit) / best_unit;
    sw_bd_input cnt;   /* cycles and instructions, or the setup's reason why not */
    sw_bd_input_counters(&cnt, ctx, &work);
    sw_value cy = cnt.cycles, ins = cnt.instructions;
    if (cy.prov != SW_PROV_UNAVAILABLE && ins.prov != SW_PROV_UNAVAILABLE && ins.v > 0) {
        c->cpi_ideal.v = cy.v / ins.v;
        c->cpi_ideal.prov = SW_PROV_DERIVED;
        c->cpi_ideal.why = SW_UNAVAIL_NONE;
        c->cpi_ideal.ratio = cy.ratio < ins.ratio ? cy.ratio : ins.ratio;
    } else {
        c->cpi_ideal = cy.prov == SW_PROV_UNAVAILABLE ? cy : ins.prov == SW_PROV_UNAVAILABLE
                                                           ? ins : sw_value_unavailable(SW_UNAVAIL_UNDEFINED);
    }
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(c->when, sizeof c->when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    if (gethostname(c->host, sizeof c->host - 1) != 0)
        snprintf(c->host, sizeof c->host, "localhost");
    snprintf(c->dataset, sizeof c->dataset, "%s", dataset);
    sw_calib_build(c->build, sizeof c->build);
    sw_calib_kernel(c->kernel, sizeof c->kernel);
    c->image = image;
    c->frames = frames;
    snprintf(c->how, sizeof c->how,
             "%s at %dx%d, serial variant, 1 thread, %d warm-up + %d frames (step %g deg), "
             "per frame composite ns / sw_row_cost units and warp ns / pixels computed from the intermediate image, "
             "the minimum over frames; "
             "counters '%s' (%s)",
             dataset, image, image, warmup, frames, o.step, counters_spec,
             ctx->backend ? ctx->backend->name : "none");
    rc = 0;
done:
    if (team)
        sw_team_counters_detach(team);
    if (e)
        sw_engine_destroy(e);
    sw_free(ru);
    sw_free(ctx);
    sw_renderer_free(&r);
    return rc;
}

/* ---- storing -------------------------------------------------------------- */

json_t *sw_calib_json(const sw_calib *c)
{
    char lab[64];
    sw_value_label(&c->cpi_ideal, lab, sizeof lab);
    json_t *cpi = json_pack("{s:o, s:s}", "v",
                            c->cpi_ideal.prov != SW_PROV_UNAVAILABLE && isfinite(c->cpi_ideal.v)
                                ? json_real(c->cpi_ideal.v) : json_null(), "prov", lab);
    json_t *j = json_pack("{s:s, s:{s:f, s:s}, s:{s:f, s:s}, s:o, s:s, s:s, s:s, s:s, s:s, s:i, s:i,"
                          " s:f, s:f, s:f, s:f, s:s}",
                          "schema", SW_CALIB_SCHEMA,
                          "ns_per_unit", "v", c->ns_per_unit, "prov", "measured",
                          "ns_per_warp_pixel", "v", c->ns_per_warp_pixel, "prov", "measured",
                          "cpi_ideal", cpi, "when", c->when, "how", c->how, "host", c->host,
                          "build", c->build, "dataset", c->dataset, "image", c->image, "frames", c->frames,
                          "work_units", c->units, "warp_pixels", c->warp_pixels,
                          "composite_s", c->composite_s, "warp_s", c->warp_s, "file", c->path);
    if (!j)
        return NULL;
    /* the spread of the per-frame rates (the estimate is their minimum) */
    json_object_set_new(json_object_get(j, "ns_per_unit"), "median", json_real(c->ns_per_unit_median));
    json_object_set_new(json_object_get(j, "ns_per_warp_pixel"), "median", json_real(c->ns_per_warp_pixel_median));
    json_object_set_new(j, "spread_pct", json_real(c->spread_pct));
    json_object_set_new(j, "kernel", json_string(c->kernel));
    json_object_set_new(j, "quiet_host", json_boolean(c->quiet));
    json_object_set_new(j, "host_load", json_string(c->host_load));
    return j;
}

static int get_num(json_t *j, const char *key, const char *sub, double *out, const char *src, sw_error *err)
{
    json_t *v = json_object_get(j, key);
    if (sub && json_is_object(v))
        v = json_object_get(v, sub);
    if (!json_is_number(v))
        return sw_error_set(err, "'%s': field '%s%s%s': missing or not a number", src, key, sub ? "." : "",
                            sub ? sub : "");
    *out = json_number_value(v);
    return 0;
}

static int get_str(json_t *j, const char *key, char *out, size_t n, const char *src, sw_error *err)
{
    json_t *v = json_object_get(j, key);
    if (!json_is_string(v))
        return sw_error_set(err, "'%s': field '%s': missing or not a string", src, key);
    snprintf(out, n, "%s", json_string_value(v));
    return 0;
}

/* The largest image side and frame count a stored calibration may name. */
#define SW_CALIB_MAX_SIZE 65536

int sw_calib_from_json(sw_calib *c, json_t *j, const char *source, sw_error *err)
{
    memset(c, 0, sizeof *c);
    double img = 0, fr = 0;
    json_t *schema = json_object_get(j, "schema");
    if (!json_is_string(schema) || strcmp(json_string_value(schema), SW_CALIB_SCHEMA))
        return sw_error_set(err, "'%s': field 'schema': expected \"%s\"", source, SW_CALIB_SCHEMA);
    if (get_num(j, "ns_per_unit", "v", &c->ns_per_unit, source, err) ||
        get_num(j, "ns_per_warp_pixel", "v", &c->ns_per_warp_pixel, source, err) ||
        get_str(j, "when", c->when, sizeof c->when, source, err) ||
        get_str(j, "how", c->how, sizeof c->how, source, err) ||
        get_str(j, "host", c->host, sizeof c->host, source, err) ||
        get_str(j, "dataset", c->dataset, sizeof c->dataset, source, err) ||
        get_num(j, "image", NULL, &img, source, err) || get_num(j, "frames", NULL, &fr, source, err) ||
        get_num(j, "work_units", NULL, &c->units, source, err) ||
        get_num(j, "warp_pixels", NULL, &c->warp_pixels, source, err) ||
        get_num(j, "composite_s", NULL, &c->composite_s, source, err) ||
        get_num(j, "warp_s", NULL, &c->warp_s, source, err))
        return -1;
    if (!(c->ns_per_unit > 0) || !(c->ns_per_warp_pixel > 0))
        return sw_error_set(err, "'%s': field 'ns_per_unit' / 'ns_per_warp_pixel': must be > 0", source);
    /* found by fuzz_calib: an image of 2.6e12 pixels went into an int */
    if (!(img >= 0 && img <= SW_CALIB_MAX_SIZE) || img != floor(img))
        return sw_error_set(err, "'%s': field 'image': %g is not a whole number in 0..%d", source, img,
                            SW_CALIB_MAX_SIZE);
    if (!(fr >= 0 && fr <= SW_CALIB_MAX_SIZE) || fr != floor(fr))
        return sw_error_set(err, "'%s': field 'frames': %g is not a whole number in 0..%d", source, fr,
                            SW_CALIB_MAX_SIZE);
    c->image = (int)img;
    c->frames = (int)fr;
    /* optional: a file without it (hand-made, or older) reads as stale */
    json_t *b = json_object_get(j, "build");
    if (json_is_string(b))
        snprintf(c->build, sizeof c->build, "%s", json_string_value(b));
    /* optional too (older files: no spread, kernel or guard; stale anyway) */
    json_t *k = json_object_get(j, "kernel");
    if (json_is_string(k))
        snprintf(c->kernel, sizeof c->kernel, "%s", json_string_value(k));
    c->ns_per_unit_median = json_number_value(json_object_get(json_object_get(j, "ns_per_unit"), "median"));
    c->ns_per_warp_pixel_median = json_number_value(json_object_get(json_object_get(j, "ns_per_warp_pixel"), "median"));
    c->spread_pct = json_is_number(json_object_get(j, "spread_pct")) ? json_number_value(json_object_get(j, "spread_pct"))
                                                                      : NAN;
    if (!(c->ns_per_unit_median > 0))
        c->ns_per_unit_median = NAN;
    if (!(c->ns_per_warp_pixel_median > 0))
        c->ns_per_warp_pixel_median = NAN;
    c->quiet = json_is_true(json_object_get(j, "quiet_host"));
    json_t *hl = json_object_get(j, "host_load");
    snprintf(c->host_load, sizeof c->host_load, "%s", json_is_string(hl) ? json_string_value(hl) : "not recorded");
    json_t *cpi = json_object_get(j, "cpi_ideal");
    json_t *cv = json_object_get(cpi, "v"), *cp = json_object_get(cpi, "prov");
    if (!json_is_object(cpi) || !json_is_string(cp))
        return sw_error_set(err, "'%s': field 'cpi_ideal': expected {\"v\": number|null, \"prov\": label}", source);
    const char *lab = json_string_value(cp);
    if (json_is_number(cv)) {
        c->cpi_ideal.v = json_number_value(cv);
        c->cpi_ideal.prov = SW_PROV_DERIVED;
        c->cpi_ideal.why = SW_UNAVAIL_NONE;
        c->cpi_ideal.ratio = 1.0;
    } else {
        sw_unavail why = SW_UNAVAIL_UNDEFINED;
        for (int u = SW_UNAVAIL_NOT_ENCODABLE; u <= SW_UNAVAIL_NO_CALIBRATION; u++)
            if (!strncmp(lab, "unavailable:", 12) && !strcmp(lab + 12, sw_unavail_name((sw_unavail)u)))
                why = (sw_unavail)u;
        c->cpi_ideal = sw_value_unavailable(why);
    }
    return 0;
}

int sw_calib_save(const sw_calib *c, const char *path, sw_error *err)
{
    sw_calib copy = *c;
    snprintf(copy.path, sizeof copy.path, "%s", path);
    json_t *j = sw_calib_json(&copy);
    json_object_del(j, "file");    /* where it lies is not part of what it says */
    char *text = json_dumps(j, JSON_INDENT(2) | JSON_REAL_PRECISION(12));
    json_decref(j);
    if (!text)
        return sw_error_set(err, "cannot encode the calibration as JSON");
    size_t n = strlen(text);
    char *buf = malloc(n + 2);
    if (!buf) {
        free(text);
        return sw_error_set(err, "out of memory");
    }
    memcpy(buf, text, n);
    buf[n] = '\n';
    free(text);
    int rc = sw_write_file_atomic(path, buf, n + 1, err);
    free(buf);
    return rc;
}

int sw_calib_load(sw_calib *c, const char *path, sw_error *err)
{
    json_error_t je;
    json_t *j = json_load_file(path, 0, &je);
    if (!j) {
        if (errno == ENOENT && access(path, F_OK) != 0)
            return sw_error_set(err, "cannot open '%s': %s", path, strerror(ENOENT));
        return sw_error_set(err, "'%s':%d: %s", path, je.line, je.text);
    }
    int rc = sw_calib_from_json(c, j, path, err);
    json_decref(j);
    if (rc == 0)
        snprintf(c->path, sizeof c->path, "%s", path);
    return rc;
}

/* <config dir>/calib-<hostname>.refused: the last refused measurement. */
static int refused_path(char *out, size_t n, sw_error *err)
{
    char path[1024];
    if (sw_calib_path(path, sizeof path, err) != 0)
        return -1;
    char *dot = strrchr(path, '.');
    if (dot)
        *dot = '\0';
    if ((size_t)snprintf(out, n, "%s.refused", path) >= n)
        return sw_error_set(err, "calibration path too long");
    return 0;
}

static void note_refusal(const sw_calib *c)
{
    char path[1100];
    if (refused_path(path, sizeof path, NULL) != 0)
        return;
    json_t *j = json_pack("{s:I, s:s, s:s, s:s, s:s}", "when_epoch", (json_int_t)time(NULL), "when", c->when,
                          "build", c->build, "kernel", c->kernel, "host_load", c->host_load);
    char *text = j ? json_dumps(j, JSON_INDENT(2)) : NULL;
    json_decref(j);
    if (text)
        sw_write_file_atomic(path, text, strlen(text), NULL);
    free(text);
}

/* A refusal of this build and kernel less than SW_CALIB_RETRY_S ago: 1 and
 * the message in err. */
static int recently_refused(const char *build, const char *kernel, sw_error *err)
{
    char path[1100];
    if (refused_path(path, sizeof path, NULL) != 0)
        return 0;
    json_t *j = json_load_file(path, 0, NULL);
    if (!j)
        return 0;
    json_int_t t = json_integer_value(json_object_get(j, "when_epoch"));
    const char *b = json_string_value(json_object_get(j, "build")), *k = json_string_value(json_object_get(j, "kernel"));
    const char *why = json_string_value(json_object_get(j, "host_load"));
    long age = (long)(time(NULL) - (time_t)t);
    int hit = b && k && !strcmp(b, build) && !strcmp(k, kernel) && age >= 0 && age < SW_CALIB_RETRY_S;
    if (hit)
        sw_error_set(err, "calibration refused %ld s ago: the host was busy (%s); retried after %d s, or run "
                          "`shearbench calibrate` on a quiet host", age, why ? why : "?", SW_CALIB_RETRY_S);
    json_decref(j);
    return hit;
}

static int measure_and_save(sw_calib *c, const char *path, int *measured_now, const char *dataset, int image,
                            int frames, const char *counters_spec, sw_error *err)
{
    if (sw_calib_measure(c, dataset, image, frames, counters_spec, err) != 0)
        return -1;
    if (measured_now)
        *measured_now = 1;
    if (!c->quiet) {
        note_refusal(c);
        return sw_error_set(err, "calibration refused: the host was busy while it was measured (%s); the modelled "
                                 "busy / memory split stays unavailable until a quiet run (or `shearbench "
                                 "calibrate`)", c->host_load);
    }
    if (sw_calib_save(c, path, err) != 0)
        return -1;
    snprintf(c->path, sizeof c->path, "%s", path);
    return 0;
}

int sw_calib_get_ex(sw_calib *c, int *measured_now, char *why_retaken, size_t n, sw_error *err)
{
    char path[1024], build[256], kernel[128];
    if (measured_now)
        *measured_now = 0;
    if (why_retaken && n)
        why_retaken[0] = '\0';
    if (sw_calib_path(path, sizeof path, err) != 0)
        return -1;
    sw_calib_build(build, sizeof build);
    sw_calib_kernel(kernel, sizeof kernel);
    if (access(path, F_OK) == 0) {
        if (sw_calib_load(c, path, err) != 0)
            return -1;
        int same_build = !strcmp(build, c->build), same_kernel = !strcmp(kernel, c->kernel);
        if (same_build && same_kernel)
            return 0;
        /* made by another build or on another kernel: its costs may differ */
        if (why_retaken && n)
            snprintf(why_retaken, n, "%s was made by %s", path,
                     !same_build ? "another build" : "another kernel");
    } else if (why_retaken && n) {
        snprintf(why_retaken, n, "no calibration yet");
    }
    if (recently_refused(build, kernel, err))
        return -1;
    return measure_and_save(c, path, measured_now, NULL, 0, 0, NULL, err);
}

int sw_calib_get(sw_calib *c, int *measured_now, sw_error *err)
{
    return sw_calib_get_ex(c, measured_now, NULL, 0, err);
}

int sw_calib_take(sw_calib *c, int attempts, double wait_s, const char *dataset, int image, int frames,
                  const char *counters_spec, sw_error *err)
{
    char path[1024];
    if (sw_calib_path(path, sizeof path, err) != 0)
        return -1;
    int rc = -1;
    for (int k = 0; k < (attempts > 0 ? attempts : 1); k++) {
        if (k > 0 && wait_s > 0)
            sw_hostload_wait_quiet(1, wait_s, 0.5, NULL, NULL);
        rc = measure_and_save(c, path, NULL, dataset, image, frames, counters_spec, err);
        if (rc == 0 || c->quiet)   /* done, or failed for another reason than a busy host */
            break;
    }
    return rc;
}

double sw_calib_age_s(const sw_calib *c)
{
    struct tm tmv;
    memset(&tmv, 0, sizeof tmv);
    if (!strptime(c->when, "%Y-%m-%dT%H:%M:%SZ", &tmv))
        return NAN;
    return difftime(time(NULL), timegm(&tmv));
}

void sw_calib_describe(const sw_calib *c, char *out, size_t n)
{
    char age[64] = "age unknown";
    double a = sw_calib_age_s(c);
    if (isfinite(a) && a < 120)
        snprintf(age, sizeof age, "taken %.0f s ago", SW_MAX(a, 0.0));
    else if (isfinite(a) && a < 7200)
        snprintf(age, sizeof age, "taken %.0f min ago", a / 60);
    else if (isfinite(a) && a < 2 * 86400)
        snprintf(age, sizeof age, "taken %.1f h ago", a / 3600);
    else if (isfinite(a))
        snprintf(age, sizeof age, "taken %.0f days ago", a / 86400);
    char spread[96] = "spread not recorded";
    if (isfinite(c->spread_pct))
        snprintf(spread, sizeof spread, "frames spread %.1f%% (median %.3f ns/unit)", c->spread_pct,
                 c->ns_per_unit_median);
    snprintf(out, n, "%s, %s, %s host, kernel %s", age, spread, c->quiet ? "quiet" : "busy",
             c->kernel[0] ? c->kernel : "not recorded");
}
