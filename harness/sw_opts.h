/*
 * sw_opts — the options shared by render, run, compare and the matrix
 * runner: what to render (dataset, scene, view path, image size), how
 * (variant, threads, chunk sizes) and how to measure (frames, warm-up,
 * repetitions). Parsed with getopt_long; every bad value is a usage error
 * naming the option, the value and the reason.
 */
#ifndef SW_OPTS_H
#define SW_OPTS_H

#include "sw_classify.h"
#include "sw_util.h"
#include "sw_view.h"

typedef struct sw_opts {
    char dataset[1024];
    char view_spec[64];
    sw_view view;
    int frames;                  /* frames of the animation */
    double step;                 /* degrees per frame about the vertical axis */
    char variant[32];
    int threads;
    int chunk;                   /* old: task chunk (scanlines); 0 = model default, SW_TUNE_AUTO = tuned */
    int steal_chunk;             /* new: steal chunk (scanlines); 0 = model default, SW_TUNE_AUTO = tuned */
    int tile;                    /* old: warp tile side */
    double profile_every;        /* new: degrees of rotation between profiles */
    int warmup, reps;
    char output[1024];
    char json[1024];
    char dump_profile[1024];
    char placement[16];          /* compact | scatter | none */
    char mem_policy[16];         /* first-touch | interleave */
    char counters[256];
    sw_render_opts render;
    int quiet;
    char scene[1024];            /* scene file applied (--scene), or "" */
} sw_opts;

void sw_opts_default(sw_opts *o);

/* Option table flags: which groups a command takes. */
enum {
    SW_OPT_RENDER = 1,           /* dataset, view, frames, step, image size, effects */
    SW_OPT_PARALLEL = 2,         /* variant, threads, chunk, steal-chunk, tile, profile-every, placement */
    SW_OPT_MEASURE = 4,          /* warmup, reps, json, counters */
    SW_OPT_OUTPUT = 8,           /* -o */
};

/* Parses argv (argv[0] = command name). Returns 0, 1 when --help was given
 * (usage printed to stdout), -1 on a usage error (err set). Positional
 * arguments are left in argv[*optind_out..argc). */
int sw_opts_parse(sw_opts *o, int groups, int argc, char **argv, int *optind_out, sw_error *err);
void sw_opts_usage(const char *cmd, int groups, const char *synopsis, const char *about);

/* Integer / double option values with range checks. */
int sw_parse_int(const char *opt, const char *s, long lo, long hi, int *out, sw_error *err);
int sw_parse_double(const char *opt, const char *s, double lo, double hi, double *out, sw_error *err);

#endif
