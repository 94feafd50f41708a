/*
 * sw_classify — transfer function, gradients, normals, shading tables.
 *
 * A voxel's opacity is scalar_ramp[s] * grad_ramp[g] (VolPack's examples):
 * s is the 8-bit scalar, g the gradient magnitude in VolPack's units
 * (central differences of 8-bit scalars, 0..SW_GRAD_MAX). Voxels whose
 * opacity is 0 or below min_voxel_opacity are transparent and are not stored.
 * Stored opacity is quantized to 8 bits, as VolPack's classified volumes are.
 *
 * Normals are quantized on an octahedral map of SW_NORMAL_RES² cells plus one
 * index (SW_NORMAL_ZERO) for voxels without gradient; the shade table is
 * recomputed per frame, because lights are fixed in eye space.
 */
#ifndef SW_CLASSIFY_H
#define SW_CLASSIFY_H

#include <stdint.h>

#include "sw_util.h"
#include "sw_volume.h"

#define SW_GRAD_MAX 221
#define SW_NORMAL_RES 64
#define SW_NORMAL_ZERO (SW_NORMAL_RES * SW_NORMAL_RES)
#define SW_NORMAL_COUNT (SW_NORMAL_ZERO + 1)
#define SW_RAMP_MAX_POINTS 16
#define SW_MAX_LIGHTS 4

typedef struct sw_ramp {
    int n;                           /* points, >= 1, x strictly increasing */
    int x[SW_RAMP_MAX_POINTS];
    float y[SW_RAMP_MAX_POINTS];
} sw_ramp;

typedef struct sw_light {
    double dir[3];                   /* direction towards the light, eye space */
    double color[3];
} sw_light;

/* Everything that decides what a frame looks like, apart from the view. */
typedef struct sw_render_opts {
    sw_ramp scalar_ramp;             /* over 0..255 */
    sw_ramp grad_ramp;               /* over 0..SW_GRAD_MAX */
    double min_voxel_opacity;        /* voxels below are transparent */
    double max_ray_opacity;          /* early ray termination threshold */
    int rgb;                         /* 0: one grey channel, 1: RGB */
    int shading;                     /* Phong through the shade table */
    int specular;                    /* specular term on */
    int depth_cue;
    double ambient[3], diffuse[3], specular_color[3], shininess;
    int nlights;
    sw_light lights[SW_MAX_LIGHTS];
    double dc_front, dc_density;     /* T = front * exp(-density * depth) */
    sw_ramp color_ramp[3];           /* unshaded colour over scalar, per channel */
    int image_w, image_h;
} sw_render_opts;

/* The VolPack example scene: brainsmall ramps, min opacity 0.05, max ray
 * opacity 0.95, grey Phong shading (ambient .18, diffuse .35, specular .39,
 * shininess 10, light (0.3, 0.3, 1)), depth cueing (1.4, 1.5), 256x256. */
void sw_render_opts_default(sw_render_opts *o);
/* Checks ranges; error names the field. */
int  sw_render_opts_check(const sw_render_opts *o, sw_error *err);

/* Fills table[0..max] by linear interpolation between ramp points (constant
 * beyond the ends). */
void sw_ramp_eval(const sw_ramp *r, float *table, int max);

/* A classified voxel as stored in the run-length encoding. */
typedef struct sw_voxel {
    uint16_t normal;                 /* octahedral normal index */
    uint8_t opacity;                 /* 0..255 */
    uint8_t scalar;                  /* for unshaded colour */
} sw_voxel;

/* Dense classification of a whole volume: one sw_voxel per voxel, with
 * opacity 0 for transparent ones. Caller frees with sw_free. */
sw_voxel *sw_classify_volume(const sw_volume *v, const sw_render_opts *o, sw_error *err);

/* Octahedral normal coding. */
uint16_t sw_normal_encode(double nx, double ny, double nz);
void     sw_normal_decode(uint16_t idx, double n[3]);

/* Every index's sw_normal_decode, SW_NORMAL_COUNT * 3 doubles: decoded
 * once per renderer rather than once per frame. */
void     sw_normal_table(double *n);

/* Shade table for a view: colour (1 or 3 channels, per `o->rgb`) for every
 * normal index, with the object→eye rotation `rot` (row-major 3x3). Unshaded
 * scenes do not need it. table must hold SW_NORMAL_COUNT * 3 floats.
 * normals: sw_normal_table's, or NULL to decode them here. */
void sw_shade_table(const sw_render_opts *o, const double rot[9], const double *normals, float *table);
/* The same table's first nch channels (3, or 1 for a grey scene's compact
 * table: channel 0 at stride 1), each entry the same bits as above. */
void sw_shade_table_ch(const sw_render_opts *o, const double rot[9], const double *normals, int nch, float *table);

#endif
