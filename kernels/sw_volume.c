#include "sw_volume.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

size_t sw_voxel_size(sw_voxel_type t)
{
    switch (t) {
    case SW_VOX_U8: return 1;
    case SW_VOX_U16: return 2;
    case SW_VOX_F32: return 4;
    }
    return 1;
}

const char *sw_voxel_type_name(sw_voxel_type t)
{
    switch (t) {
    case SW_VOX_U8: return "uint8";
    case SW_VOX_U16: return "uint16";
    case SW_VOX_F32: return "float32";
    }
    return "?";
}

size_t sw_volume_voxels(const sw_volume *v)
{
    return (size_t)v->dim[0] * (size_t)v->dim[1] * (size_t)v->dim[2];
}

int sw_volume_alloc(sw_volume *v, const int dim[3], sw_voxel_type t, sw_error *err)
{
    size_t n, bytes;
    memset(v, 0, sizeof *v);
    for (int a = 0; a < 3; a++)
        if (dim[a] < 1)
            return sw_error_set(err, "volume dimension %c = %d: must be at least 1", "xyz"[a], dim[a]);
    if (sw_mul_overflow3((size_t)dim[0], (size_t)dim[1], (size_t)dim[2], &n) ||
        __builtin_mul_overflow(n, sw_voxel_size(t), &bytes))
        return sw_error_set(err, "volume %dx%dx%d of %s overflows the address space",
                            dim[0], dim[1], dim[2], sw_voxel_type_name(t));
    v->data = sw_calloc(bytes, 1, err);
    if (!v->data)
        return -1;
    memcpy(v->dim, dim, sizeof v->dim);
    v->type = t;
    v->spacing[0] = v->spacing[1] = v->spacing[2] = 1.0;
    v->grad_scale = 1.0;
    v->range[0] = 0;
    v->range[1] = t == SW_VOX_U8 ? 255 : 1;
    return 0;
}

void sw_volume_free(sw_volume *v)
{
    if (!v)
        return;
    sw_free(v->data);
    v->data = NULL;
}

void sw_volume_update_checksum(sw_volume *v)
{
    uint64_t h = SW_FNV_INIT;
    int32_t hdr[4] = { v->dim[0], v->dim[1], v->dim[2], (int32_t)v->type };
    h = sw_fnv1a(h, hdr, sizeof hdr);
    h = sw_fnv1a(h, v->data, sw_volume_voxels(v) * sw_voxel_size(v->type));
    v->checksum = h;
}

double sw_volume_value(const sw_volume *v, size_t i)
{
    switch (v->type) {
    case SW_VOX_U8: return ((const uint8_t *)v->data)[i];
    case SW_VOX_U16: return ((const uint16_t *)v->data)[i];
    case SW_VOX_F32: return ((const float *)v->data)[i];
    }
    return 0;
}

void sw_volume_update_range(sw_volume *v)
{
    size_t n = sw_volume_voxels(v);
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        double x = sw_volume_value(v, i);
        if (x < lo) lo = x;
        if (x > hi) hi = x;
    }
    if (!(lo <= hi)) { lo = 0; hi = 1; }
    v->range[0] = lo;
    v->range[1] = hi;
}

uint8_t sw_volume_scalar8(const sw_volume *v, size_t i)
{
    if (v->type == SW_VOX_U8 && v->range[0] == 0 && v->range[1] == 255)
        return ((const uint8_t *)v->data)[i];
    double x = sw_volume_value(v, i);
    double lo = v->range[0], hi = v->range[1];
    double t = hi > lo ? (x - lo) / (hi - lo) * 255.0 : 0.0;
    if (!(t > 0)) return 0;          /* also NaN */
    if (t >= 255) return 255;
    return (uint8_t)lrint(t);
}

void sw_volume_info_from(sw_volume_info *vi, const sw_volume *v)
{
    memset(vi, 0, sizeof *vi);
    snprintf(vi->name, sizeof vi->name, "%s", v->name);
    snprintf(vi->source, sizeof vi->source, "%s", v->source);
    memcpy(vi->dim, v->dim, sizeof vi->dim);
    memcpy(vi->spacing, v->spacing, sizeof vi->spacing);
    vi->type = v->type;
    vi->grad_scale = v->grad_scale;
    vi->checksum = v->checksum;
}
