#include "sw_calib.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "sw_breakdown.h"
#include "sw_dataset.h"
#include "sw_run.h"

#ifndef SW_BUILD_FLAGS
#define SW_BUILD_FLAGS "unknown"
#endif
#ifndef SW_GIT_COMMIT
#define SW_GIT_COMMIT "unknown"
#endif

void sw_calib_build(char *out, size_t n)
{
#if defined(__clang__)
    const char *cc = "clang " __VERSION__;
#elif defined(__GNUC__)
    const char *cc = "gcc " __VERSION__;
#else
    const char *cc = "unknown compiler";
#endif
    /* not the commit: builds of several commits share a host's file, and a
     * key that changed with every commit would have them re-measure in turn */
    char flags[256];
    snprintf(flags, sizeof flags, "%s", SW_BUILD_FLAGS);
    for (size_t k = strlen(flags); k > 0 && flags[k - 1] == ' '; k--)
        flags[k - 1] = '\0';
    snprintf(out, n, "%s; %s; model %d", cc, flags, SW_CALIB_MODEL);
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
    sw_engine *e = ctx ? sw_engine_create(&r, &vc, err) : NULL;
    sw_team *team = e ? sw_team_of_sync(sw_engine_sync(e)) : NULL;
    rc = -1;
    if (!e || sw_counters_setup(ctx, counters_spec, NULL, err) != 0 ||
        (team && sw_team_counters_attach(team, ctx, err) != 0))
        goto done;
    sw_counter_sample work = { 0 };
    /* Per-frame rates, and their minimum as the estimate: the timers are
     * wall clock, and on a shared machine preemption only ever adds time. */
    double best_unit = INFINITY, best_px = INFINITY;
    sw_view view;
    const int warmup = 4;
    for (int n = -warmup; n < frames; n++) {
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
        const sw_bd_counts *bc = team ? sw_team_counts(team, 0) : NULL;
        if (bc) {
            sw_counter_sample_add(&work, &bc->work[SW_PH_COMPOSITE]);
            sw_counter_sample_add(&work, &bc->work[SW_PH_WARP]);
        }
    }
    if (!(c->units > 0) || !(c->composite_s > 0) || !(c->warp_s > 0) || !(c->warp_pixels > 0)) {
        sw_error_set(err, "calibration: dataset '%s' gave no work to time (%.0f units, %.6f s composite)",
                     dataset, c->units, c->composite_s);
        goto done;
    }
    c->ns_per_unit = best_unit;
    c->ns_per_warp_pixel = best_px;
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
    c->image = image;
    c->frames = frames;
    snprintf(c->how, sizeof c->how,
             "commit " SW_GIT_COMMIT ": %s at %dx%d, serial variant, 1 thread, %d warm-up + %d frames (step %g deg), "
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
    return json_pack("{s:s, s:{s:f, s:s}, s:{s:f, s:s}, s:o, s:s, s:s, s:s, s:s, s:s, s:i, s:i,"
                     " s:f, s:f, s:f, s:f, s:s}",
                     "schema", SW_CALIB_SCHEMA,
                     "ns_per_unit", "v", c->ns_per_unit, "prov", "measured",
                     "ns_per_warp_pixel", "v", c->ns_per_warp_pixel, "prov", "measured",
                     "cpi_ideal", cpi, "when", c->when, "how", c->how, "host", c->host,
                     "build", c->build, "dataset", c->dataset, "image", c->image, "frames", c->frames,
                     "work_units", c->units, "warp_pixels", c->warp_pixels,
                     "composite_s", c->composite_s, "warp_s", c->warp_s, "file", c->path);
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
    c->image = (int)img;
    c->frames = (int)fr;
    /* optional: a file without it (hand-made, or older) reads as stale */
    json_t *b = json_object_get(j, "build");
    if (json_is_string(b))
        snprintf(c->build, sizeof c->build, "%s", json_string_value(b));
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
        for (int u = SW_UNAVAIL_NOT_ENCODABLE; u <= SW_UNAVAIL_UNDEFINED; u++)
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

int sw_calib_get(sw_calib *c, int *measured_now, sw_error *err)
{
    char path[1024];
    if (measured_now)
        *measured_now = 0;
    if (sw_calib_path(path, sizeof path, err) != 0)
        return -1;
    if (access(path, F_OK) == 0) {
        char build[256];
        if (sw_calib_load(c, path, err) != 0)
            return -1;
        sw_calib_build(build, sizeof build);
        if (!strcmp(build, c->build))
            return 0;
        /* made by another build: its kernels may cost differently */
    }
    if (sw_calib_measure(c, NULL, 0, 0, NULL, err) != 0)
        return -1;
    if (measured_now)
        *measured_now = 1;
    if (sw_calib_save(c, path, err) != 0)
        return -1;
    snprintf(c->path, sizeof c->path, "%s", path);
    return 0;
}
