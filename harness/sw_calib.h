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
 *
 * Trust: a calibration is taken only on a quiet host. The busy-host guard
 * (sw_hostload.h) judges the calibration's own timed frames; a contended
 * measurement is refused (not saved, not used), and the refusal is noted in
 * calib-<hostname>.refused so that the runs of the next
 * SW_CALIB_RETRY_S seconds do not each measure again on the same busy host.
 * The file carries the spread of the per-frame rates (the estimate is their
 * minimum), the build (sw_build_info.h: commit, dirty state, compiler,
 * flags) and the kernel release it was taken with; a file of another build
 * or kernel is retaken.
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
 * opacity by division, branch hints, AVX-512 warp in tiles (faster again). 5:
 * a skipped pixel is half a unit. */
#define SW_CALIB_MODEL 5
/* After a refused (busy-host) calibration, runs do not measure again for
 * this long. */
#define SW_CALIB_RETRY_S 30

typedef struct sw_calib {
    double   ns_per_unit;
    double   ns_per_warp_pixel;
    double   ns_per_unit_median;        /* of the per-frame rates (the spread) */
    double   ns_per_warp_pixel_median;
    double   spread_pct;                /* (median - min) / min of the composite rate, % */
    sw_value cpi_ideal;
    char when[32];              /* UTC, ISO 8601 */
    char how[512];              /* dataset, image, frames, threads, variant, counters */
    char host[256];
    char build[256];            /* sw_calib_build: the build id, compiler and
                                   flags, model: another build's file is stale */
    char kernel[128];           /* uname release: another kernel's file is stale */
    int  quiet;                 /* the guard found the host quiet (always, when saved) */
    char host_load[320];        /* the guard's verdict on the calibration's frames */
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
 * this build (sw_calib_build) on this kernel (sw_calib_kernel), else
 * measured with the defaults and saved if the host was quiet. *measured_now
 * is set to 1 when it ran. Fails (err says why) when the file is malformed
 * (it is not overwritten), when the measurement found the host busy, or
 * when one did less than SW_CALIB_RETRY_S seconds ago (the .refused note).
 * `why_retaken` (may be NULL, n bytes) says why a file was not used. */
int sw_calib_get(sw_calib *c, int *measured_now, sw_error *err);
int sw_calib_get_ex(sw_calib *c, int *measured_now, char *why_retaken, size_t n, sw_error *err);

/* Measures and saves as sw_calib_get does, regardless of a stored file or a
 * recent refusal, up to `attempts` times, waiting up to wait_s seconds for a
 * quiet host before each retry (`shearbench calibrate`, the matrix). */
int sw_calib_take(sw_calib *c, int attempts, double wait_s, const char *dataset, int image, int frames,
                  const char *counters_spec, sw_error *err);

/* This build's key: "build c9ebafc67417 (commit 920d9e533a58, dirty 9d69…),
 * gcc 12.2.0, -O2 -march=native; model 4". */
void sw_calib_build(char *out, size_t n);
/* This kernel's release (uname -r). */
void sw_calib_kernel(char *out, size_t n);

/* Seconds since c->when (NAN when unreadable). */
double sw_calib_age_s(const sw_calib *c);
/* "taken 3 min ago, frame spread 4.1% (median 2.59 ns/unit), quiet host" */
void sw_calib_describe(const sw_calib *c, char *out, size_t n);

json_t *sw_calib_json(const sw_calib *c);
int     sw_calib_from_json(sw_calib *c, json_t *j, const char *source, sw_error *err);

#endif
