#include "sw_opts.h"
#include "sw_tune.h"     /* SW_TUNE_AUTO */

#include "sw_scene.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void sw_opts_default(sw_opts *o)
{
    memset(o, 0, sizeof *o);
    snprintf(o->dataset, sizeof o->dataset, "mri-brain-128");
    snprintf(o->view_spec, sizeof o->view_spec, "130,-15");
    sw_view_parse(&o->view, o->view_spec, NULL);
    o->frames = 1;
    o->step = 3.0;
    snprintf(o->variant, sizeof o->variant, "serial");
    o->threads = 1;
    o->tile = 32;
    o->profile_every = 15.0;
    o->warmup = 1;
    o->reps = 1;
    snprintf(o->placement, sizeof o->placement, "none");
    snprintf(o->mem_policy, sizeof o->mem_policy, "first-touch");
    snprintf(o->counters, sizeof o->counters, "auto");
    sw_render_opts_default(&o->render);
}

int sw_parse_int(const char *opt, const char *s, long lo, long hi, int *out, sw_error *err)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno)
        return sw_error_usage(err, "%s '%s': not an integer", opt, s);
    if (v < lo || v > hi)
        return sw_error_usage(err, "%s %ld: must be in %ld..%ld", opt, v, lo, hi);
    *out = (int)v;
    return 0;
}

int sw_parse_double(const char *opt, const char *s, double lo, double hi, double *out, sw_error *err)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v))
        return sw_error_usage(err, "%s '%s': not a number", opt, s);
    if (v < lo || v > hi)
        return sw_error_usage(err, "%s %g: must be in [%g, %g]", opt, v, lo, hi);
    *out = v;
    return 0;
}

static int copy_str(const char *opt, char *dst, size_t n, const char *s, sw_error *err)
{
    if (strlen(s) >= n)
        return sw_error_usage(err, "%s: value too long (%zu characters, at most %zu)", opt, strlen(s), n - 1);
    memcpy(dst, s, strlen(s) + 1);
    return 0;
}

static int parse_size(const char *s, int *w, int *h, sw_error *err)
{
    int a, b;
    char c;
    if (sscanf(s, "%d%c", &a, &c) == 1)
        b = a;
    else if (sscanf(s, "%dx%d%c", &a, &b, &c) != 2)
        return sw_error_usage(err, "--size '%s': expected N or WxH", s);
    if (a < 1 || b < 1 || a > 16384 || b > 16384)
        return sw_error_usage(err, "--size '%s': each side must be 1..16384", s);
    *w = a;
    *h = b;
    return 0;
}

/* A scene replaces dataset, render options, view, step, frames and size;
 * options given after --scene then override it (getopt order). */
static int apply_scene(sw_opts *o, const char *spec, sw_error *err)
{
    sw_scene sc;
    if (sw_scene_load(spec, &sc, err) != 0)
        return -1;
    snprintf(o->scene, sizeof o->scene, "%s", sc.path);
    snprintf(o->dataset, sizeof o->dataset, "%s", sc.dataset);
    snprintf(o->view_spec, sizeof o->view_spec, "%s", sc.view_spec);
    o->view = sc.view;
    o->step = sc.step;
    o->frames = sc.frames;
    o->render = sc.render;
    return 0;
}

enum {
    O_DATASET = 256, O_VIEW, O_FRAMES, O_STEP, O_SIZE, O_SHADING, O_NOSHADING, O_DEPTHCUE,
    O_NODEPTHCUE, O_RGB, O_MAXOP, O_MINOP, O_NOSPEC, O_VARIANT, O_THREADS, O_CHUNK,
    O_STEAL, O_TILE, O_PROFILE_EVERY, O_PLACEMENT, O_MEMPOL, O_WARMUP, O_REPS, O_JSON,
    O_COUNTERS, O_DUMP_PROFILE, O_QUIET, O_SCENE,
};

static const struct { int id, group, has_arg; const char *name, *arg, *help; } table[] = {
    { O_SCENE, SW_OPT_RENDER, 1, "scene", "FILE|NAME", "scene file (datasets/scenes/NAME.scene): dataset, look, view path, size; options after it override" },
    { O_DATASET, SW_OPT_RENDER, 1, "dataset", "NAME|PATH", "catalog name or volume file (default mri-brain-128)" },
    { O_VIEW, SW_OPT_RENDER, 1, "view", "Y,X|AXIS", "start view: degrees about y then x, or +x,-x,+y,-y,+z,-z (default 130,-15)" },
    { O_FRAMES, SW_OPT_RENDER, 1, "frames", "N", "frames of the animation (default 1)" },
    { O_STEP, SW_OPT_RENDER, 1, "step", "DEG", "rotation per frame about the vertical axis (default 3)" },
    { O_SIZE, SW_OPT_RENDER, 1, "size", "N|WxH", "final image size (default 256)" },
    { O_SHADING, SW_OPT_RENDER, 0, "shading", NULL, "Phong shading through the shade table (default on)" },
    { O_NOSHADING, SW_OPT_RENDER, 0, "no-shading", NULL, "unshaded: colour from the scalar" },
    { O_NOSPEC, SW_OPT_RENDER, 0, "no-specular", NULL, "no specular term" },
    { O_DEPTHCUE, SW_OPT_RENDER, 0, "depth-cue", NULL, "depth cueing (default on)" },
    { O_NODEPTHCUE, SW_OPT_RENDER, 0, "no-depth-cue", NULL, "no depth cueing" },
    { O_RGB, SW_OPT_RENDER, 0, "rgb", NULL, "composite three colour channels (default grey)" },
    { O_MAXOP, SW_OPT_RENDER, 1, "max-ray-opacity", "A", "early ray termination threshold (default 0.95)" },
    { O_MINOP, SW_OPT_RENDER, 1, "min-voxel-opacity", "A", "voxels below are transparent (default 0.05)" },
    { O_VARIANT, SW_OPT_PARALLEL, 1, "variant", "V", "serial|old|new|new-noprofile|new-nosteal|old-nosteal|new-serialpart" },
    { O_THREADS, SW_OPT_PARALLEL, 1, "threads", "P", "worker threads (default 1)" },
    { O_CHUNK, SW_OPT_PARALLEL, 1, "chunk", "N", "old: scanlines per task chunk, or auto = tuned (default: model)" },
    { O_STEAL, SW_OPT_PARALLEL, 1, "steal-chunk", "N", "new: scanlines per steal, or auto = tuned (default: model)" },
    { O_TILE, SW_OPT_PARALLEL, 1, "tile", "N", "old: warp tile side in pixels (default 32)" },
    { O_PROFILE_EVERY, SW_OPT_PARALLEL, 1, "profile-every", "DEG", "new: profile every DEG degrees of rotation (default 15; 0 = every frame)" },
    { O_PLACEMENT, SW_OPT_PARALLEL, 1, "placement", "P", "thread placement: compact|scatter|none (default none)" },
    { O_MEMPOL, SW_OPT_PARALLEL, 1, "mem-policy", "M", "volume pages: first-touch|interleave (default first-touch)" },
    { O_DUMP_PROFILE, SW_OPT_PARALLEL, 1, "dump-profile", "FILE", "new: write the profile, cumulative profile and partition (CSV)" },
    { O_WARMUP, SW_OPT_MEASURE, 1, "warmup", "N", "untimed frames first (default 1)" },
    { O_REPS, SW_OPT_MEASURE, 1, "reps", "N", "repetitions of the animation (default 1)" },
    { O_JSON, SW_OPT_MEASURE, 1, "json", "FILE", "write the result record as JSON" },
    { O_COUNTERS, SW_OPT_MEASURE, 1, "counters", "SPEC", "auto|none|SET|EVENT,... (default auto)" },
    { O_QUIET, SW_OPT_MEASURE, 0, "quiet", NULL, "no per-frame lines" },
};

void sw_opts_usage(const char *cmd, int groups, const char *synopsis, const char *about)
{
    printf("usage: shearbench %s %s\n\n%s\n\noptions:\n", cmd, synopsis, about);
    if (groups & SW_OPT_OUTPUT)
        printf("  -o, --output FILE            image file (.exr float RGBA, .png 8-bit); with several\n"
               "                               frames a %%d in the name is the frame number\n");
    for (size_t i = 0; i < SW_ARRAY_LEN(table); i++) {
        if (!(table[i].group & groups))
            continue;
        char left[64];
        snprintf(left, sizeof left, "--%s%s%s", table[i].name, table[i].arg ? " " : "",
                 table[i].arg ? table[i].arg : "");
        printf("      %-25s %s\n", left, table[i].help);
    }
    printf("  -h, --help                   this text\n");
}

int sw_opts_parse(sw_opts *o, int groups, int argc, char **argv, int *optind_out, sw_error *err)
{
    struct option lo[SW_ARRAY_LEN(table) + 3];
    size_t n = 0;
    for (size_t i = 0; i < SW_ARRAY_LEN(table); i++)
        if (table[i].group & groups)
            lo[n++] = (struct option){ table[i].name, table[i].has_arg ? required_argument : no_argument, NULL, table[i].id };
    lo[n++] = (struct option){ "help", no_argument, NULL, 'h' };
    if (groups & SW_OPT_OUTPUT)
        lo[n++] = (struct option){ "output", required_argument, NULL, 'o' };
    lo[n] = (struct option){ NULL, 0, NULL, 0 };
    const char *shortopts = groups & SW_OPT_OUTPUT ? "+:ho:" : "+:h";
    optind = 1;
    opterr = 0;
    int c;
    while ((c = getopt_long(argc, argv, shortopts, lo, NULL)) != -1) {
        int rc = 0;
        switch (c) {
        case 'h': return 1;
        case 'o': rc = copy_str("-o", o->output, sizeof o->output, optarg, err); break;
        case O_SCENE: rc = apply_scene(o, optarg, err); break;
        case O_DATASET: rc = copy_str("--dataset", o->dataset, sizeof o->dataset, optarg, err); break;
        case O_VIEW:
            rc = copy_str("--view", o->view_spec, sizeof o->view_spec, optarg, err);
            if (!rc)
                rc = sw_view_parse(&o->view, optarg, err);
            break;
        case O_FRAMES: rc = sw_parse_int("--frames", optarg, 1, 100000, &o->frames, err); break;
        case O_STEP: rc = sw_parse_double("--step", optarg, -360, 360, &o->step, err); break;
        case O_SIZE: rc = parse_size(optarg, &o->render.image_w, &o->render.image_h, err); break;
        case O_SHADING: o->render.shading = 1; break;
        case O_NOSHADING: o->render.shading = 0; break;
        case O_NOSPEC: o->render.specular = 0; break;
        case O_DEPTHCUE: o->render.depth_cue = 1; break;
        case O_NODEPTHCUE: o->render.depth_cue = 0; break;
        case O_RGB: o->render.rgb = 1; break;
        case O_MAXOP: rc = sw_parse_double("--max-ray-opacity", optarg, 1e-6, 1, &o->render.max_ray_opacity, err); break;
        case O_MINOP: rc = sw_parse_double("--min-voxel-opacity", optarg, 0, 0.999, &o->render.min_voxel_opacity, err); break;
        case O_VARIANT: rc = copy_str("--variant", o->variant, sizeof o->variant, optarg, err); break;
        case O_THREADS: rc = sw_parse_int("--threads", optarg, 1, 1024, &o->threads, err); break;
        case O_CHUNK:
            /* auto: the tuned value for this host, resolved in sw_engine_create (sw_tune) */
            if (!strcmp(optarg, "auto")) o->chunk = SW_TUNE_AUTO;
            else rc = sw_parse_int("--chunk", optarg, 1, 1 << 20, &o->chunk, err);
            break;
        case O_STEAL:
            if (!strcmp(optarg, "auto")) o->steal_chunk = SW_TUNE_AUTO;
            else rc = sw_parse_int("--steal-chunk", optarg, 1, 1 << 20, &o->steal_chunk, err);
            break;
        case O_TILE: rc = sw_parse_int("--tile", optarg, 1, 16384, &o->tile, err); break;
        case O_PROFILE_EVERY: rc = sw_parse_double("--profile-every", optarg, 0, 360, &o->profile_every, err); break;
        case O_PLACEMENT:
            if (strcmp(optarg, "compact") && strcmp(optarg, "scatter") && strcmp(optarg, "none"))
                rc = sw_error_usage(err, "--placement '%s': expected compact, scatter or none", optarg);
            else rc = copy_str("--placement", o->placement, sizeof o->placement, optarg, err);
            break;
        case O_MEMPOL:
            if (strcmp(optarg, "first-touch") && strcmp(optarg, "interleave"))
                rc = sw_error_usage(err, "--mem-policy '%s': expected first-touch or interleave", optarg);
            else rc = copy_str("--mem-policy", o->mem_policy, sizeof o->mem_policy, optarg, err);
            break;
        case O_DUMP_PROFILE: rc = copy_str("--dump-profile", o->dump_profile, sizeof o->dump_profile, optarg, err); break;
        case O_WARMUP: rc = sw_parse_int("--warmup", optarg, 0, 100000, &o->warmup, err); break;
        case O_REPS: rc = sw_parse_int("--reps", optarg, 1, 100000, &o->reps, err); break;
        case O_JSON: rc = copy_str("--json", o->json, sizeof o->json, optarg, err); break;
        case O_COUNTERS: rc = copy_str("--counters", o->counters, sizeof o->counters, optarg, err); break;
        case O_QUIET: o->quiet = 1; break;
        case ':':
            return sw_error_usage(err, "option '%s' needs a value", argv[optind - 1]);
        default:
            return sw_error_usage(err, "unknown option '%s' (see --help)", argv[optind - 1]);
        }
        if (rc)
            return -1;
    }
    if (optind_out)
        *optind_out = optind;
    else if (optind < argc)
        return sw_error_usage(err, "unexpected argument '%s'", argv[optind]);
    return 0;
}
