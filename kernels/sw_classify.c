#include "sw_classify.h"

#include <math.h>
#include <string.h>

static void ramp_set(sw_ramp *r, int n, const int *x, const float *y)
{
    r->n = n;
    for (int i = 0; i < n; i++) {
        r->x[i] = x[i];
        r->y[i] = y[i];
    }
}

void sw_render_opts_default(sw_render_opts *o)
{
    static const int dx[] = { 0, 24, 255 };
    static const float dy[] = { 0.0f, 1.0f, 1.0f };
    static const int gx[] = { 0, 5, 20, 221 };
    static const float gy[] = { 0.0f, 0.0f, 1.0f, 1.0f };
    static const int cx[] = { 0, 255 };
    static const float cy[] = { 1.0f, 1.0f };
    memset(o, 0, sizeof *o);
    ramp_set(&o->scalar_ramp, 3, dx, dy);
    ramp_set(&o->grad_ramp, 4, gx, gy);
    for (int c = 0; c < 3; c++) {
        ramp_set(&o->color_ramp[c], 2, cx, cy);
        o->ambient[c] = 0.18;
        o->diffuse[c] = 0.35;
        o->specular_color[c] = 0.39;
    }
    o->min_voxel_opacity = 0.05;
    o->max_ray_opacity = 0.95;
    o->rgb = 0;
    o->shading = 1;
    o->specular = 1;
    o->depth_cue = 1;
    o->shininess = 10.0;
    o->nlights = 1;
    o->lights[0].dir[0] = 0.3;
    o->lights[0].dir[1] = 0.3;
    o->lights[0].dir[2] = 1.0;
    o->lights[0].color[0] = o->lights[0].color[1] = o->lights[0].color[2] = 1.0;
    o->dc_front = 1.4;
    o->dc_density = 1.5;
    o->image_w = o->image_h = 256;
}

static int ramp_check(const sw_ramp *r, const char *name, int max, sw_error *err)
{
    if (r->n < 1 || r->n > SW_RAMP_MAX_POINTS)
        return sw_error_usage(err, "%s: %d points (1..%d allowed)", name, r->n, SW_RAMP_MAX_POINTS);
    for (int i = 0; i < r->n; i++) {
        if (r->x[i] < 0 || r->x[i] > max)
            return sw_error_usage(err, "%s: point %d at %d is outside 0..%d", name, i, r->x[i], max);
        if (i > 0 && r->x[i] <= r->x[i - 1])
            return sw_error_usage(err, "%s: points must increase (%d after %d)", name, r->x[i], r->x[i - 1]);
        if (!(r->y[i] >= 0.0f && r->y[i] <= 1.0f))
            return sw_error_usage(err, "%s: value %g at point %d is outside [0, 1]", name, r->y[i], i);
    }
    return 0;
}

int sw_render_opts_check(const sw_render_opts *o, sw_error *err)
{
    if (ramp_check(&o->scalar_ramp, "scalar opacity ramp", 255, err) ||
        ramp_check(&o->grad_ramp, "gradient opacity ramp", SW_GRAD_MAX, err))
        return -1;
    if (!(o->min_voxel_opacity >= 0 && o->min_voxel_opacity < 1))
        return sw_error_usage(err, "min voxel opacity %g: must be in [0, 1)", o->min_voxel_opacity);
    if (!(o->max_ray_opacity > 0 && o->max_ray_opacity <= 1))
        return sw_error_usage(err, "max ray opacity %g: must be in (0, 1]", o->max_ray_opacity);
    if (o->image_w < 1 || o->image_h < 1 || o->image_w > 16384 || o->image_h > 16384)
        return sw_error_usage(err, "image size %dx%d: each side must be 1..16384", o->image_w, o->image_h);
    if (o->nlights < 0 || o->nlights > SW_MAX_LIGHTS)
        return sw_error_usage(err, "%d lights: 0..%d allowed", o->nlights, SW_MAX_LIGHTS);
    if (o->depth_cue && !(o->dc_front > 0 && o->dc_density >= 0))
        return sw_error_usage(err, "depth cue front %g / density %g: front must be > 0, density >= 0",
                              o->dc_front, o->dc_density);
    if (!(o->shininess >= 0))
        return sw_error_usage(err, "shininess %g: must be >= 0", o->shininess);
    return 0;
}

void sw_ramp_eval(const sw_ramp *r, float *table, int max)
{
    for (int s = 0; s <= max; s++) {
        float y;
        if (s <= r->x[0])
            y = r->y[0];
        else if (s >= r->x[r->n - 1])
            y = r->y[r->n - 1];
        else {
            int i = 1;
            while (r->x[i] < s)
                i++;
            float t = (float)(s - r->x[i - 1]) / (float)(r->x[i] - r->x[i - 1]);
            y = r->y[i - 1] + t * (r->y[i] - r->y[i - 1]);
        }
        table[s] = y;
    }
}

uint16_t sw_normal_encode(double nx, double ny, double nz)
{
    double l1 = fabs(nx) + fabs(ny) + fabs(nz);
    if (!(l1 > 1e-12))
        return SW_NORMAL_ZERO;
    double px = nx / l1, py = ny / l1;
    if (nz < 0) {
        double qx = (1.0 - fabs(py)) * (px >= 0 ? 1.0 : -1.0);
        double qy = (1.0 - fabs(px)) * (py >= 0 ? 1.0 : -1.0);
        px = qx;
        py = qy;
    }
    int u = (int)floor((px * 0.5 + 0.5) * SW_NORMAL_RES);
    int v = (int)floor((py * 0.5 + 0.5) * SW_NORMAL_RES);
    u = u < 0 ? 0 : u >= SW_NORMAL_RES ? SW_NORMAL_RES - 1 : u;
    v = v < 0 ? 0 : v >= SW_NORMAL_RES ? SW_NORMAL_RES - 1 : v;
    return (uint16_t)(v * SW_NORMAL_RES + u);
}

void sw_normal_decode(uint16_t idx, double n[3])
{
    if (idx >= SW_NORMAL_ZERO) {
        n[0] = n[1] = n[2] = 0;
        return;
    }
    double px = ((idx % SW_NORMAL_RES) + 0.5) / SW_NORMAL_RES * 2.0 - 1.0;
    double py = ((idx / SW_NORMAL_RES) + 0.5) / SW_NORMAL_RES * 2.0 - 1.0;
    double z = 1.0 - fabs(px) - fabs(py);
    if (z < 0) {
        double qx = (1.0 - fabs(py)) * (px >= 0 ? 1.0 : -1.0);
        double qy = (1.0 - fabs(px)) * (py >= 0 ? 1.0 : -1.0);
        px = qx;
        py = qy;
    }
    double l = sqrt(px * px + py * py + z * z);
    n[0] = px / l;
    n[1] = py / l;
    n[2] = z / l;
}

/* Central differences of the 8-bit scalars (one-sided at the faces). The
 * magnitude is in VolPack's units: half the difference per voxel step, times
 * grad_scale (compensates up-sampling). The normal direction uses physical
 * spacing so anisotropic volumes shade correctly. */
sw_voxel *sw_classify_volume(const sw_volume *v, const sw_render_opts *o, sw_error *err)
{
    const int nx = v->dim[0], ny = v->dim[1], nz = v->dim[2];
    size_t n = sw_volume_voxels(v);
    float sop[256], gop[SW_GRAD_MAX + 1];
    sw_ramp_eval(&o->scalar_ramp, sop, 255);
    sw_ramp_eval(&o->grad_ramp, gop, SW_GRAD_MAX);
    uint8_t *s8 = sw_malloc(n, 1, err);
    if (!s8)
        return NULL;
    for (size_t i = 0; i < n; i++)
        s8[i] = sw_volume_scalar8(v, i);
    sw_voxel *out = sw_malloc(n, sizeof *out, err);
    if (!out) {
        sw_free(s8);
        return NULL;
    }
    const double gs = v->grad_scale > 0 ? v->grad_scale : 1.0;
    const double minop = o->min_voxel_opacity;
    const size_t sy = (size_t)nx, sz = (size_t)nx * (size_t)ny;
    for (int z = 0; z < nz; z++) {
        for (int y = 0; y < ny; y++) {
            size_t row = (size_t)z * sz + (size_t)y * sy;
            for (int x = 0; x < nx; x++) {
                size_t i = row + (size_t)x;
                int x0 = x > 0 ? x - 1 : x, x1 = x < nx - 1 ? x + 1 : x;
                int y0 = y > 0 ? y - 1 : y, y1 = y < ny - 1 ? y + 1 : y;
                int z0 = z > 0 ? z - 1 : z, z1 = z < nz - 1 ? z + 1 : z;
                double gx = x1 > x0 ? ((double)s8[row + (size_t)x1] - s8[row + (size_t)x0]) / (x1 - x0) : 0;
                double gy = y1 > y0 ? ((double)s8[i + (size_t)(y1 - y) * sy] - s8[i - (size_t)(y - y0) * sy]) / (y1 - y0) : 0;
                double gz = z1 > z0 ? ((double)s8[i + (size_t)(z1 - z) * sz] - s8[i - (size_t)(z - z0) * sz]) / (z1 - z0) : 0;
                double mag = sqrt(gx * gx + gy * gy + gz * gz) * gs;
                int g = (int)lrint(mag);
                if (g > SW_GRAD_MAX)
                    g = SW_GRAD_MAX;
                double op = (double)sop[s8[i]] * (double)gop[g];
                sw_voxel vx;
                vx.scalar = s8[i];
                if (op <= 0.0 || op < minop) {
                    vx.opacity = 0;
                    vx.normal = SW_NORMAL_ZERO;
                } else {
                    int q = (int)lrint(op * 255.0);
                    vx.opacity = (uint8_t)(q < 1 ? 1 : q > 255 ? 255 : q);
                    vx.normal = sw_normal_encode(gx / v->spacing[0], gy / v->spacing[1], gz / v->spacing[2]);
                }
                out[i] = vx;
            }
        }
    }
    sw_free(s8);
    return out;
}

/* pow for the shininess exponent: integer exponents (the usual case) by
 * squaring, which keeps the per-frame shade table cheap. */
static inline double spec_pow(double x, double e)
{
    if (e >= 0 && e <= 256 && e == (double)(int)e) {
        double r = 1.0;
        for (int n = (int)e; n; n >>= 1, x *= x)
            if (n & 1)
                r *= x;
        return r;
    }
    return pow(x, e);
}

void sw_normal_table(double *n)
{
    for (int idx = 0; idx < SW_NORMAL_COUNT; idx++)
        sw_normal_decode((uint16_t)idx, n + 3 * idx);
}

/* The shade table's entries [0, SW_NORMAL_ZERO) eight at a time (GCC
 * vector extensions: AVX-512, or pairs of AVX/SSE2 registers), each lane
 * the scalar loop's double arithmetic below, operation for operation, so
 * the table has the same bits (a select for each of its conditionals).
 * Returns the first entry it did not do. It is the frame's serial set-up
 * that every parallel variant waits on. */
typedef double sw_v8d __attribute__((vector_size(64)));
typedef long long sw_v8l __attribute__((vector_size(64)));
typedef float sw_v8f __attribute__((vector_size(32)));

/* m ? a : b, lane by lane. A macro, not a function: a function taking or
 * returning a 64-byte vector has an ABI that differs with and without
 * AVX-512 (GCC's -Wpsabi on a baseline build, make ARCH=); the macro has
 * no call boundary, and each argument is an expression without side
 * effects. */
#define v8d_sel(m, a, b) ((sw_v8d)(((sw_v8l)(a) & (m)) | ((sw_v8l)(b) & ~(m))))

static int shade_table_vec(const sw_render_opts *o, const double rot[9], const double L[][3], const double H[][3],
                           const double *normals, int nch, float *table)
{
    const int e_int = o->shininess >= 0 && o->shininess <= 256 && o->shininess == (double)(int)o->shininess;
    if (o->specular && !e_int)
        return 0;                       /* pow() per entry: the scalar loop */
    const sw_v8d zero = { 0 }, one = zero + 1.0;
    int idx = 0;
    for (; idx + 8 <= SW_NORMAL_ZERO; idx += 8) {
        sw_v8d n[3], e[3], col[3];
        for (int c = 0; c < 3; c++)
            for (int l = 0; l < 8; l++)
                n[c][l] = normals[3 * (idx + l) + c];
        for (int r = 0; r < 3; r++)
            e[r] = rot[3 * r] * n[0] + rot[3 * r + 1] * n[1] + rot[3 * r + 2] * n[2];
        const sw_v8d flip = v8d_sel(e[2] > 0, zero - 1.0, one);
        for (int r = 0; r < 3; r++)
            e[r] *= flip;
        for (int c = 0; c < nch; c++)
            col[c] = zero + o->ambient[c];
        for (int l = 0; l < o->nlights; l++) {
            const sw_v8d nl = e[0] * L[l][0] + e[1] * L[l][1] + e[2] * L[l][2];
            const sw_v8d nh = e[0] * H[l][0] + e[1] * H[l][1] + e[2] * H[l][2];
            const sw_v8d dif = v8d_sel(nl > 0, nl, zero);
            sw_v8d pw = zero;
            if (o->specular) {
                /* spec_pow by squaring, lane by lane */
                sw_v8d x = v8d_sel(nh > 0, nh, zero), rr = one;
                for (int k = (int)o->shininess; k; k >>= 1, x *= x)
                    if (k & 1)
                        rr *= x;
                pw = rr;
            }
            const sw_v8d spe = v8d_sel(nh > 0, pw, zero);
            for (int c = 0; c < nch; c++)
                col[c] += o->lights[l].color[c] * (o->diffuse[c] * dif + o->specular_color[c] * spe);
        }
        for (int c = 0; c < nch; c++) {
            const sw_v8f f = __builtin_convertvector(v8d_sel(col[c] > 1.0, one, col[c]), sw_v8f);
            for (int l = 0; l < 8; l++)
                table[nch * (idx + l) + c] = f[l];
        }
    }
    return idx;
}

void sw_shade_table(const sw_render_opts *o, const double rot[9], const double *normals, float *table)
{
    sw_shade_table_ch(o, rot, normals, 3, table);
}

void sw_shade_table_ch(const sw_render_opts *o, const double rot[9], const double *normals, int nch, float *table)
{
    double L[SW_MAX_LIGHTS][3], H[SW_MAX_LIGHTS][3];
    for (int l = 0; l < o->nlights; l++) {
        const double *d = o->lights[l].dir;
        double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(len > 0))
            len = 1;
        /* VolPack's convention, matched against its images (PSNR > 40 dB):
         * the viewer is on the -z side of our eye frame (sw_view.c), so a
         * light given as VolPack's (0.3, 0.3, 1) lies along -(0.3, 0.3, 1)
         * here. V = (0, 0, -1). */
        double ld[3] = { -d[0] / len, -d[1] / len, -d[2] / len };
        double h[3] = { ld[0], ld[1], ld[2] - 1.0 };
        double hl = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        for (int c = 0; c < 3; c++) {
            L[l][c] = ld[c];
            H[l][c] = hl > 0 ? h[c] / hl : 0;
        }
    }
    int idx = 0;
    if (normals)
        idx = shade_table_vec(o, rot, L, H, normals, nch, table);
    for (; idx < SW_NORMAL_COUNT; idx++) {
        double nd[3], e[3], col[3];
        const double *n = normals ? normals + 3 * idx : nd;
        if (!normals)
            sw_normal_decode((uint16_t)idx, nd);
        for (int r = 0; r < 3; r++)
            e[r] = rot[3 * r] * n[0] + rot[3 * r + 1] * n[1] + rot[3 * r + 2] * n[2];
        /* two-sided lighting: face the viewer (eye -z). The signs and
         * clamps are selects, not branches: normals come in no order a
         * predictor could learn, and this table is the frame's serial part. */
        const double flip = e[2] > 0 ? -1.0 : 1.0;
        for (int r = 0; r < 3; r++)
            e[r] *= flip;
        for (int c = 0; c < nch; c++)
            col[c] = o->ambient[c];
        if (idx != SW_NORMAL_ZERO) {
            for (int l = 0; l < o->nlights; l++) {
                double nl = e[0] * L[l][0] + e[1] * L[l][1] + e[2] * L[l][2];
                double nh = e[0] * H[l][0] + e[1] * H[l][1] + e[2] * H[l][2];
                double dif = nl > 0 ? nl : 0;
                double pw = o->specular ? spec_pow(nh > 0 ? nh : 0, o->shininess) : 0;
                double spe = nh > 0 ? pw : 0;
                for (int c = 0; c < nch; c++)
                    col[c] += o->lights[l].color[c] * (o->diffuse[c] * dif + o->specular_color[c] * spe);
            }
        }
        for (int c = 0; c < nch; c++)
            table[nch * idx + c] = (float)(col[c] > 1.0 ? 1.0 : col[c]);
    }
}
