/*
 * sw_calib — the busy-time model's constants, measured on a cache-resident
 * run (the paper's Pixie method): a small dataset on one thread with the
 * serial variant, so that nearly all of its time is busy time.
 *
 *   ns_per_unit        composite seconds / sw_row_cost work units
 *   ns_per_warp_pixel  warp seconds / final pixels warped
 *   cpi_ideal          cycles / instructions of the same run's work
 *                      intervals, when both count (else unavailable with
 *                      the reason)
 *
 * Stored per host as sw_config_dir()/calib-<hostname>.json (written
 * atomically, indented JSON a person can read and edit), and copied into
 * every result record with when and how it was measured.
 */
#ifndef SW_CALIB_H
#define SW_CALIB_H

#include <jansson.h>

#include "sw_counters.h"
#include "sw_util.h"

#define SW_CALIB_SCHEMA "shearbench.calib/1"
#define SW_CALIB_DATASET "mri-brain-128"
#define SW_CALIB_IMAGE 128
#define SW_CALIB_FRAMES 24
/* The model's units and estimator; a file made under another is stale. 2:
 * warp units are the kernels' pixel count, estimates the best frame's. 3: the grey
 * loop takes vectors of pixels and gathers its voxels (costs per unit moved). 4:
 * opacity by division, branch hints, AVX-512 warp in tiles (faster again). */
#define SW_CALIB_MODEL 4

typedef struct sw_calib {
    double   ns_per_unit;
    double   ns_per_warp_pixel;
    sw_value cpi_ideal;
    char when[32];              /* UTC, ISO 8601 */
    char how[512];              /* dataset, image, frames, threads, variant, counters */
    char host[256];
    char build[256];            /* compiler and flags: a calibration of another
                                   build is stale (sw_calib_get) */
    char dataset[256];
    int  image, frames;
    double units, warp_pixels, composite_s, warp_s;  /* the raw sums */
    char path[1024];            /* the file it was loaded from or saved to */
} sw_calib;

/* <config dir>/calib-<hostname>.json */
int sw_calib_path(char *out, size_t n, sw_error *err);

/* Measures: `dataset` (NULL: SW_CALIB_DATASET) at image x image pixels
 * (0: SW_CALIB_IMAGE), serial, one thread, 4 warm-up frames then `frames`
 * (0: SW_CALIB_FRAMES) frames of the default animation; counters from
 * `counters_spec` (NULL: "auto") for CPI_ideal. */
int sw_calib_measure(sw_calib *c, const char *dataset, int image, int frames,
                     const char *counters_spec, sw_error *err);

int sw_calib_save(const sw_calib *c, const char *path, sw_error *err);
/* Fails naming the file and field when it is missing or malformed. */
int sw_calib_load(sw_calib *c, const char *path, sw_error *err);

/* The host's calibration: loaded when the file is there and was made by
 * this build (sw_calib_build), else measured with the defaults and saved.
 * *measured_now is set to 1 when it ran. A malformed file is an error
 * naming it (it is not overwritten). */
int sw_calib_get(sw_calib *c, int *measured_now, sw_error *err);

/* This build's key: "gcc 12.2.0; -O2; model 2" (the commit is said in `how`). */
void sw_calib_build(char *out, size_t n);

json_t *sw_calib_json(const sw_calib *c);
int     sw_calib_from_json(sw_calib *c, json_t *j, const char *source, sw_error *err);

#endif
