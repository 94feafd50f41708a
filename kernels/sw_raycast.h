/*
 * sw_raycast — the reference renderer: a double-precision ray caster that
 * gives the ground-truth image of a view, against which shear-warp's
 * approximations (2D resampling in sheared slices, early ray termination,
 * minimum voxel opacity) are measured.
 *
 * Same input as the shear-warp renderer: the dense classified voxels of
 * sw_classify_volume (8-bit opacity, normal index, scalar) and the same
 * colour tables (sw_shade_table for shaded scenes, the colour ramps for
 * unshaded ones), the same view and image conventions (sw_view.h): one ray
 * per final pixel (X, Y), the line of voxel-space points that the
 * factorization's matrix M maps onto image point (X, Y), marched from the
 * smallest z_eye (the viewer is on the -z side) to the largest.
 *
 * Per sample, trilinear interpolation of opacity and of premultiplied colour
 * (opacity x colour, depth cueing excluded), as the shear-warp compositor
 * interpolates premultiplied values bilinearly. Voxels outside the volume
 * are transparent. Depth cueing, when on, is evaluated at the sample's own
 * z_eye: T = front * exp(-density * (z_eye + 0.5)).
 *
 * Opacity correction. Shear-warp composites each slice once per ray without
 * correction, so its classified opacity is implicitly "opacity per slice
 * spacing along the ray": unit = |d| / |d_c| voxels, d the ray direction in
 * voxel index space and c the principal axis (1 for an axis-aligned view,
 * sqrt(3) at the cube diagonal). A sample at step s (voxels of index space
 * along the ray) uses alpha' = 1 - (1 - alpha)^(s / unit), colour scaled by
 * alpha' / alpha. Samples lie on planes of the principal axis at spacing
 * s / unit slices, anchored at slice 0, so at s = unit every sample sits
 * on a slice plane, exactly where shear-warp resamples.
 *
 * No early ray termination; max_ray_opacity is ignored. min_voxel_opacity
 * applies through the classification (callers wanting the ground truth set
 * it to 0). Rays are clipped to the bounding box of non-transparent voxels
 * (grown by one voxel), and samples in blocks whose voxels are all
 * transparent are skipped; neither changes any sample's value.
 */
#ifndef SW_RAYCAST_H
#define SW_RAYCAST_H

#include <stdint.h>

#include "sw_classify.h"
#include "sw_view.h"
#include "sw_volume.h"

#define SW_RAYCAST_BLOCK 4

typedef struct sw_raycast {
    sw_render_opts opts;
    int dim[3];
    double spacing[3];
    int nch;                       /* 1 grey, 3 rgb */
    sw_voxel *vox;                 /* dense classification, dim[0]*dim[1]*dim[2] */
    float ctab[256 * 3];           /* unshaded colour by scalar (grey: channel 0) */
    float *shade;                  /* SW_NORMAL_COUNT * 3, per view */
    int lo[3], hi[3];              /* bounding box of non-transparent voxels, inclusive; lo > hi when empty */
    uint8_t *occ;                  /* per block of SW_RAYCAST_BLOCK^3 sample cells: 1 when any of the
                                      voxels a sample there reads is non-transparent */
    int nb[3];                     /* blocks per axis */
    uint64_t samples;              /* samples taken by the last render */
} sw_raycast;

/* Classifies `vol` with `opts` (kept). */
int  sw_raycast_init(sw_raycast *rc, const sw_volume *vol, const sw_render_opts *opts, sw_error *err);
void sw_raycast_free(sw_raycast *rc);

/* The distance in voxels between consecutive slices along the rays of
 * `view` (the `unit` above); 0 with err for a degenerate view. */
double sw_raycast_unit(const sw_raycast *rc, const sw_view *view, sw_error *err);

/* Renders `view` at sample step `step` voxels (> 0) into rgba
 * (opts.image_w * opts.image_h * 4 floats, premultiplied RGBA, top row
 * first; grey scenes repeat the grey value in R, G, B), computed in double
 * and rounded to float at the end. */
int  sw_raycast_render(sw_raycast *rc, const sw_view *view, double step, float *rgba, sw_error *err);

#endif
