/* Trilinear resampler (see sw_dataset.h for the sample positions and the
 * gradient compensation). Separable in effect: for each output row the
 * four input rows around it are blended once (z and y weights), then
 * interpolated along x, which is the same trilinear sum at 1/4 the loads. */
#include "sw_dataset.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct axis_map {
    int *i0, *i1;
    float *w;       /* weight of i1 */
} axis_map;

static void axis_free(axis_map *m)
{
    sw_free(m->i0);
    sw_free(m->i1);
    sw_free(m->w);
}

static int axis_build(axis_map *m, int n_in, int n_out, double f, sw_error *err)
{
    m->i0 = sw_malloc((size_t)n_out, sizeof *m->i0, err);
    m->i1 = sw_malloc((size_t)n_out, sizeof *m->i1, err);
    m->w = sw_malloc((size_t)n_out, sizeof *m->w, err);
    if (!m->i0 || !m->i1 || !m->w) {
        axis_free(m);
        return -1;
    }
    for (int j = 0; j < n_out; j++) {
        double t = j / f;
        if (t > n_in - 1)
            t = n_in - 1;
        int i = (int)floor(t);
        if (i >= n_in - 1) {
            m->i0[j] = m->i1[j] = n_in - 1;
            m->w[j] = 0;
        } else {
            m->i0[j] = i;
            m->i1[j] = i + 1;
            m->w[j] = (float)(t - i);
        }
    }
    return 0;
}

static float voxel_f(const sw_volume *v, size_t i)
{
    switch (v->type) {
    case SW_VOX_U8: return ((const uint8_t *)v->data)[i];
    case SW_VOX_U16: return ((const uint16_t *)v->data)[i];
    case SW_VOX_F32: return ((const float *)v->data)[i];
    }
    return 0;
}

int sw_resample(const sw_volume *in, const double factor[3], sw_volume *out, sw_error *err)
{
    int m[3];
    memset(out, 0, sizeof *out);
    for (int a = 0; a < 3; a++) {
        if (!(factor[a] > 0) || !isfinite(factor[a]))
            return sw_error_usage(err, "resample factor %c = %g: must be a positive number",
                                  "xyz"[a], factor[a]);
        double d = floor(in->dim[a] * factor[a] + 0.5);
        if (d > (1 << 20))
            return sw_error_usage(err, "resample factor %c = %g: %d voxels would become %.0f",
                                  "xyz"[a], factor[a], in->dim[a], d);
        m[a] = SW_MAX(1, (int)d);
    }
    if (sw_volume_alloc(out, m, in->type, err) != 0)
        return -1;
    axis_map ax[3] = { { 0 } };
    float *row = NULL;
    int rc = -1;
    for (int a = 0; a < 3; a++)
        if (axis_build(&ax[a], in->dim[a], m[a], factor[a], err) != 0)
            goto done;
    int nx = in->dim[0], ny = in->dim[1];
    row = sw_malloc((size_t)nx, sizeof *row, err);
    if (!row)
        goto done;
    size_t o = 0;
    for (int z = 0; z < m[2]; z++) {
        float wz = ax[2].w[z];
        size_t z0 = (size_t)ax[2].i0[z] * (size_t)ny, z1 = (size_t)ax[2].i1[z] * (size_t)ny;
        for (int y = 0; y < m[1]; y++) {
            float wy = ax[1].w[y];
            size_t r00 = (z0 + (size_t)ax[1].i0[y]) * (size_t)nx;
            size_t r01 = (z0 + (size_t)ax[1].i1[y]) * (size_t)nx;
            size_t r10 = (z1 + (size_t)ax[1].i0[y]) * (size_t)nx;
            size_t r11 = (z1 + (size_t)ax[1].i1[y]) * (size_t)nx;
            for (int x = 0; x < nx; x++) {
                float lo = voxel_f(in, r00 + (size_t)x) * (1 - wy) + voxel_f(in, r01 + (size_t)x) * wy;
                float hi = voxel_f(in, r10 + (size_t)x) * (1 - wy) + voxel_f(in, r11 + (size_t)x) * wy;
                row[x] = lo * (1 - wz) + hi * wz;
            }
            for (int x = 0; x < m[0]; x++, o++) {
                float wx = ax[0].w[x];
                float v = row[ax[0].i0[x]] * (1 - wx) + row[ax[0].i1[x]] * wx;
                switch (out->type) {
                case SW_VOX_U8:
                    ((uint8_t *)out->data)[o] = (uint8_t)SW_MIN(255.0f, SW_MAX(0.0f, v) + 0.5f);
                    break;
                case SW_VOX_U16:
                    ((uint16_t *)out->data)[o] = (uint16_t)SW_MIN(65535.0f, SW_MAX(0.0f, v) + 0.5f);
                    break;
                case SW_VOX_F32:
                    ((float *)out->data)[o] = v;
                    break;
                }
            }
        }
    }
    for (int a = 0; a < 3; a++)
        out->spacing[a] = in->spacing[a] / factor[a];
    out->range[0] = in->range[0];
    out->range[1] = in->range[1];
    double g = factor[0] == factor[1] && factor[1] == factor[2]
                   ? factor[0] : cbrt(factor[0] * factor[1] * factor[2]);
    out->grad_scale = (in->grad_scale > 0 ? in->grad_scale : 1) * g;
    if (factor[0] == factor[1] && factor[1] == factor[2]) {
        snprintf(out->name, sizeof out->name, "%.100s-x%g", in->name, factor[0]);
        snprintf(out->source, sizeof out->source, "%.900s, resampled x%g (trilinear)", in->source,
                 factor[0]);
    } else {
        snprintf(out->name, sizeof out->name, "%.80s-x%gx%gx%g", in->name, factor[0], factor[1],
                 factor[2]);
        snprintf(out->source, sizeof out->source, "%.900s, resampled x%g,%g,%g (trilinear)",
                 in->source, factor[0], factor[1], factor[2]);
    }
    sw_volume_update_checksum(out);
    rc = 0;
done:
    for (int a = 0; a < 3; a++)
        axis_free(&ax[a]);
    sw_free(row);
    if (rc != 0)
        sw_volume_free(out);
    return rc;
}
