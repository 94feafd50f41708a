/*
 * sw_volume — a scalar volume as loaded or generated, before classification.
 *
 * Layout: x varies fastest, then y, then z: voxel (x, y, z) is at
 * index x + dim[0] * (y + dim[1] * z). Spacing is the physical size of a
 * voxel along each axis (millimetres when the file says so; 1 otherwise);
 * the renderer keeps the aspect ratio it implies.
 */
#ifndef SW_VOLUME_H
#define SW_VOLUME_H

#include <stddef.h>
#include <stdint.h>

#include "sw_util.h"

typedef enum sw_voxel_type {
    SW_VOX_U8 = 0,
    SW_VOX_U16 = 1,
    SW_VOX_F32 = 2,
} sw_voxel_type;

typedef struct sw_volume {
    int dim[3];             /* voxels along x, y, z (each >= 1) */
    double spacing[3];      /* voxel size along x, y, z (> 0) */
    sw_voxel_type type;
    void *data;             /* dim[0]*dim[1]*dim[2] voxels of `type`, owned */
    double range[2];        /* scalar window mapped onto 0..255 for
                               classification (min, max of the data unless a
                               header or catalog entry says otherwise) */
    double grad_scale;      /* factor applied to gradient magnitudes before
                               classification: F for a volume up-sampled by F
                               (up-sampling divides gradients by F), else 1 */
    uint64_t checksum;      /* FNV-1a of dims, type and data */
    char name[128];         /* catalog name or file base name */
    char source[1024];      /* where it came from (path or generator + params) */
} sw_volume;

/* What results record about a volume once its voxels are gone. */
typedef struct sw_volume_info {
    char name[128];
    char source[1024];
    int dim[3];
    double spacing[3];
    sw_voxel_type type;
    double grad_scale;
    uint64_t checksum;
    uint64_t nonempty;       /* non-transparent voxels after classification (0 until known) */
} sw_volume_info;

void sw_volume_info_from(sw_volume_info *vi, const sw_volume *v);

size_t sw_volume_voxels(const sw_volume *v);
size_t sw_voxel_size(sw_voxel_type t);
/* Voxel i (x fastest) of v as a number, whatever its type. */
double sw_volume_value(const sw_volume *v, size_t i);
const char *sw_voxel_type_name(sw_voxel_type t);

/* Allocates zeroed data for dims/type; checks dims >= 1 and that the byte
 * count does not overflow. Spacing defaults to 1. */
int  sw_volume_alloc(sw_volume *v, const int dim[3], sw_voxel_type t, sw_error *err);
void sw_volume_free(sw_volume *v);

/* Recomputes v->checksum from dims, type and data. */
void sw_volume_update_checksum(sw_volume *v);
/* Sets v->range to the min and max of the data (0..255 for empty u8). */
void sw_volume_update_range(sw_volume *v);

/* Scalar at linear index i mapped through v->range onto 0..255, rounded,
 * clamped. For U8 volumes with range 0..255 it is the voxel itself. */
uint8_t sw_volume_scalar8(const sw_volume *v, size_t i);

#endif
