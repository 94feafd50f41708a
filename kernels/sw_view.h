/*
 * sw_view — viewing transformation and its shear-warp factorization.
 *
 * Conventions follow VolPack so images can be compared pixel for pixel:
 * object space puts the volume in a cube of side 1 centred at the origin
 * (voxel index i maps to (i - n/2) * spacing / max_extent), the view is a
 * rotation into eye space, and the parallel
 * window [-0.5, 0.5]² maps onto the image: x_img = W (x_eye + 0.5),
 * y_img = H (y_eye + 0.5). Rotations compose on the left, as VolPack's
 * VP_CONCAT_LEFT, and use VolPack's sign convention. As in VolPack's
 * renderer (checked against its images), the slice of smallest z_eye is
 * composited first: the viewer is on the -z side of this eye frame.
 */
#ifndef SW_VIEW_H
#define SW_VIEW_H

#include "sw_util.h"

typedef struct sw_view {
    double rot[9];                /* object → eye rotation, row-major */
} sw_view;

void sw_view_identity(sw_view *v);
/* Left-multiplies a rotation of `deg` degrees about axis 0 (x), 1 (y), 2 (z). */
void sw_view_rotate(sw_view *v, int axis, double deg);
/* "Y,X": rotate about y by Y degrees, then about x by X degrees (VolPack's
 * example uses 130,-15). Also accepts "+x", "-x", "+y", "-y", "+z", "-z":
 * looking along that object axis. Error names the option value. */
int  sw_view_parse(sw_view *v, const char *spec, sw_error *err);

/* The factorization of one view for one volume. */
typedef struct sw_factor {
    int c, ia, ja;                /* principal (slice) axis and the in-slice axes */
    int ni, nj, nk;
    double si, sj;                /* shear per slice */
    double ti, tj;                /* translation making sheared coords >= 0 */
    int iw, ih;                   /* intermediate image size */
    int k_first, k_step;          /* front-to-back slice order */
    double M[12];                 /* voxel (x,y,z,1) → (x_img, y_img, z_eye) rows */
    double warp[6];               /* intermediate (u,v) → image: X = w0 u + w1 v + w2, Y = w3 u + w4 v + w5 */
    double inv[6];                /* image → intermediate: u = i0 X + i1 Y + i2, v = i3 X + i4 Y + i5 */
    double eye_z[4];              /* z_eye of voxel (i,j,k) in slice-axis order: e0 i + e1 j + e2 k + e3 */
} sw_factor;

/* Computes the factorization; fails only for a degenerate matrix. */
int sw_factor_compute(sw_factor *f, const sw_view *v, const int dim[3],
                      const double spacing[3], int image_w, int image_h, sw_error *err);

/* Integer offset and fraction of slice k: tx = si*k + ti = ix + fx with
 * 0 <= fx < 1 and ix >= 0 (robust to rounding at exact integers). */
void sw_factor_slice_offset(const sw_factor *f, int k, int *ix, float *fx, int *iy, float *fy);

#endif
