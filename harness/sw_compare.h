/*
 * sw_compare — VolPack (libvolpack1-dev, linked in) as a renderer other
 * commands can call: set up exactly as `shearbench compare volpack` does
 * (VolPack's rendervolume example with our transfer function, shading and
 * depth cueing; grey scenes with one light only).
 */
#ifndef SW_COMPARE_H
#define SW_COMPARE_H

#include "sw_classify.h"
#include "sw_image.h"
#include "sw_opts.h"
#include "sw_view.h"
#include "sw_volume.h"

/* Views whose PSNR against VolPack is below this are explained by both
 * renderers' error against the reference ray caster (--explain-below). */
#define SW_COMPARE_EXPLAIN_DB 35.0
/* The reference's sample step in voxels (as `shearbench accuracy`). */
#define SW_COMPARE_REF_STEP 0.25

/* A view explained: PSNR of each image against the reference ray caster. */
typedef struct sw_compare_view {
    int frame;
    double psnr;                  /* shearbench vs VolPack */
    double vp_truth, sb_truth;
} sw_compare_view;

/* One dataset of `compare volpack`: medians and quartiles over o->frames
 * views (one warm-up frame each) of wall and thread-CPU ms per frame,
 * VolPack's and ours measured side by side, the quartiles of the
 * per-frame ratios, the PSNR between the two images, and the views below
 * explain_db explained (views: owned, the caller frees). */
typedef struct sw_compare_row {
    char name[128];
    int dim[3], w, h, frames;
    double vp_ms, sw_ms, psnr_min, psnr_med;
    double vp_ms_lo, vp_ms_hi, sw_ms_lo, sw_ms_hi;   /* quartiles of the per-frame times */
    double ratio_lo, ratio_hi;    /* quartiles of the per-frame ratios */
    double vp_cpu_ms, sw_cpu_ms;  /* thread CPU time: less disturbed by other load */
    sw_compare_view *views;       /* views below explain_db (nviews) */
    int nviews;
    double step;                  /* degrees between frames */
} sw_compare_row;

/* Renders o->frames views of `dataset` with both renderers (image size
 * twice the largest dimension when image_auto; save_images writes
 * compare-NAME-volpack.png and -shearbench.png of frame 0); views whose
 * PSNR is below explain_db (0: none) get both images' PSNR against the
 * reference ray caster. On failure row->views is NULL. */
int sw_compare_volpack(const char *dataset, const sw_opts *o, int image_auto, int save_images, double explain_db,
                       sw_compare_row *row, sw_error *err);

typedef struct sw_compare_vp sw_compare_vp;

/* Classifies `vol` with VolPack; NULL with err on failure. */
sw_compare_vp *sw_compare_vp_new(const sw_volume *vol, const sw_render_opts *ro, sw_error *err);
/* Renders `view`; when img is non-NULL (image_w x image_h, allocated by the
 * caller) stores VolPack's 8-bit luminance there as grey, alpha 1. */
int  sw_compare_vp_render(sw_compare_vp *vp, const sw_view *view, sw_image *img, sw_error *err);
void sw_compare_vp_free(sw_compare_vp *vp);

#endif
