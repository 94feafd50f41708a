#include "sw_raycast.h"

#include <math.h>
#include <string.h>

int sw_raycast_init(sw_raycast *rc, const sw_volume *vol, const sw_render_opts *opts, sw_error *err)
{
    memset(rc, 0, sizeof *rc);
    if (sw_render_opts_check(opts, err) != 0)
        return -1;
    rc->opts = *opts;
    memcpy(rc->dim, vol->dim, sizeof rc->dim);
    memcpy(rc->spacing, vol->spacing, sizeof rc->spacing);
    rc->nch = opts->rgb ? 3 : 1;
    float ramp[256];
    for (int c = 0; c < 3; c++) {
        sw_ramp_eval(&opts->color_ramp[c], ramp, 255);
        for (int q = 0; q < 256; q++)
            rc->ctab[3 * q + c] = ramp[q];
    }
    rc->vox = sw_classify_volume(vol, opts, err);
    if (!rc->vox)
        return sw_error_prefix(err, "classifying '%s'", vol->name);
    rc->shade = sw_malloc(SW_NORMAL_COUNT * 3, sizeof(float), err);
    if (!rc->shade) {
        sw_raycast_free(rc);
        return -1;
    }
    for (int a = 0; a < 3; a++) {
        rc->lo[a] = rc->dim[a];
        rc->hi[a] = -1;
    }
    const int nx = rc->dim[0], ny = rc->dim[1], nz = rc->dim[2];
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++) {
            const sw_voxel *row = rc->vox + ((size_t)z * (size_t)ny + (size_t)y) * (size_t)nx;
            for (int x = 0; x < nx; x++) {
                if (!row[x].opacity)
                    continue;
                const int p[3] = { x, y, z };
                for (int a = 0; a < 3; a++) {
                    rc->lo[a] = SW_MIN(rc->lo[a], p[a]);
                    rc->hi[a] = SW_MAX(rc->hi[a], p[a]);
                }
            }
        }
    /* occupancy of sample cells: cell c (floor of the sample, -1..n-1) reads
     * voxels c and c + 1, so block b (cells B b - 1 .. B b + B - 2) reads
     * voxels B b - 1 .. B b + B - 1 */
    const int B = SW_RAYCAST_BLOCK;
    for (int a = 0; a < 3; a++)
        rc->nb[a] = (rc->dim[a] + 1) / B + 1;
    rc->occ = sw_calloc((size_t)rc->nb[0] * (size_t)rc->nb[1], (size_t)rc->nb[2], err);
    if (!rc->occ) {
        sw_raycast_free(rc);
        return -1;
    }
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++) {
            const sw_voxel *row = rc->vox + ((size_t)z * (size_t)ny + (size_t)y) * (size_t)nx;
            for (int x = 0; x < nx; x++) {
                if (!row[x].opacity)
                    continue;
                /* voxel v is read by cells v - 1 and v, i.e. blocks of cells v - 1 + 1 and v + 1 */
                int b0[3], b1[3];
                const int p[3] = { x, y, z };
                for (int a = 0; a < 3; a++) {
                    b0[a] = p[a] / B;
                    b1[a] = (p[a] + 1) / B;
                }
                for (int bz = b0[2]; bz <= b1[2]; bz++)
                    for (int by = b0[1]; by <= b1[1]; by++)
                        for (int bx = b0[0]; bx <= b1[0]; bx++)
                            rc->occ[((size_t)bz * (size_t)rc->nb[1] + (size_t)by) * (size_t)rc->nb[0] + (size_t)bx] = 1;
            }
        }
    return 0;
}

void sw_raycast_free(sw_raycast *rc)
{
    sw_free(rc->vox);
    sw_free(rc->shade);
    sw_free(rc->occ);
    memset(rc, 0, sizeof *rc);
}

/* The ray geometry of a view: voxel point of image (X, Y) at depth z is
 * base + X * ex + Y * ey + z * ez (the inverse of M's 3x3 part). */
typedef struct ray_geom {
    sw_factor f;
    double ex[3], ey[3], ez[3], base[3];
} ray_geom;

static int ray_geom_compute(const sw_raycast *rc, const sw_view *view, ray_geom *g, sw_error *err)
{
    if (sw_factor_compute(&g->f, view, rc->dim, rc->spacing, rc->opts.image_w, rc->opts.image_h, err) != 0)
        return -1;
    const double *M = g->f.M;
    const double a[3][3] = { { M[0], M[1], M[2] }, { M[4], M[5], M[6] }, { M[8], M[9], M[10] } };
    double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                 a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                 a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    if (!(fabs(det) > 1e-300))
        return sw_error_set(err, "degenerate view matrix (determinant %g)", det);
    double inv[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            /* cofactor of a[c][r] (transposed adjugate) */
            int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
            inv[r][c] = (a[r1][c1] * a[r2][c2] - a[r1][c2] * a[r2][c1]) / det;
        }
    const double t[3] = { M[3], M[7], M[11] };
    for (int r = 0; r < 3; r++) {
        g->ex[r] = inv[r][0];
        g->ey[r] = inv[r][1];
        g->ez[r] = inv[r][2];
        g->base[r] = -(inv[r][0] * t[0] + inv[r][1] * t[1] + inv[r][2] * t[2]);
    }
    return 0;
}

double sw_raycast_unit(const sw_raycast *rc, const sw_view *view, sw_error *err)
{
    ray_geom g;
    if (ray_geom_compute(rc, view, &g, err) != 0)
        return 0;
    const double *d = g.ez;
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / fabs(d[g.f.c]);
}

/* Premultiplied colour and opacity of voxel (x, y, z), zero outside. */
static inline void voxel_value(const sw_raycast *rc, const float *col_tab, int x, int y, int z,
                               double out[4])
{
    if (x < 0 || y < 0 || z < 0 || x >= rc->dim[0] || y >= rc->dim[1] || z >= rc->dim[2]) {
        out[0] = out[1] = out[2] = out[3] = 0;
        return;
    }
    const sw_voxel *v = rc->vox + ((size_t)z * (size_t)rc->dim[1] + (size_t)y) * (size_t)rc->dim[0] + (size_t)x;
    const double a = v->opacity / 255.0;
    const float *col = rc->opts.shading ? col_tab + 3 * v->normal : col_tab + 3 * v->scalar;
    for (int c = 0; c < 3; c++)
        out[c] = a * (double)col[c];
    out[3] = a;
}

/* Trilinear sample at voxel-space point p; false when all eight are zero. */
static inline int sample(const sw_raycast *rc, const float *col_tab, const double p[3], double out[4])
{
    const double fx0 = floor(p[0]), fy0 = floor(p[1]), fz0 = floor(p[2]);
    const int x0 = (int)fx0, y0 = (int)fy0, z0 = (int)fz0;
    /* cells are -1..n-1; block of cell q is (q + 1) / B */
    const int B = SW_RAYCAST_BLOCK;
    const int bx = (x0 + 1) / B, by = (y0 + 1) / B, bz = (z0 + 1) / B;
    if (bx < 0 || by < 0 || bz < 0 || bx >= rc->nb[0] || by >= rc->nb[1] || bz >= rc->nb[2] ||
        !rc->occ[((size_t)bz * (size_t)rc->nb[1] + (size_t)by) * (size_t)rc->nb[0] + (size_t)bx])
        return 0;
    const double fx = p[0] - fx0, fy = p[1] - fy0, fz = p[2] - fz0;
    double acc[4] = { 0, 0, 0, 0 };
    for (int k = 0; k < 8; k++) {
        const int dx = k & 1, dy = (k >> 1) & 1, dz = k >> 2;
        const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
        if (w == 0)
            continue;
        double v[4];
        voxel_value(rc, col_tab, x0 + dx, y0 + dy, z0 + dz, v);
        for (int c = 0; c < 4; c++)
            acc[c] += w * v[c];
    }
    memcpy(out, acc, sizeof acc);
    return acc[3] > 0;
}

int sw_raycast_render(sw_raycast *rc, const sw_view *view, double step, float *rgba, sw_error *err)
{
    if (!(step > 0) || !isfinite(step))
        return sw_error_usage(err, "ray caster step %g: must be > 0", step);
    ray_geom g;
    if (ray_geom_compute(rc, view, &g, err) != 0)
        return -1;
    const int W = rc->opts.image_w, H = rc->opts.image_h, c = g.f.c;
    memset(rgba, 0, (size_t)W * (size_t)H * 4 * sizeof(float));
    rc->samples = 0;
    if (rc->lo[0] > rc->hi[0])
        return 0;
    float grey[256 * 3];
    const float *col_tab;
    if (rc->opts.shading) {
        sw_shade_table(&rc->opts, view->rot, NULL, rc->shade);
        col_tab = rc->shade;
    } else if (!rc->opts.rgb) {
        for (int q = 0; q < 256; q++)
            grey[3 * q] = grey[3 * q + 1] = grey[3 * q + 2] = rc->ctab[3 * q];
        col_tab = grey;
    } else {
        col_tab = rc->ctab;
    }
    const double dlen = sqrt(g.ez[0] * g.ez[0] + g.ez[1] * g.ez[1] + g.ez[2] * g.ez[2]);
    const double unit = dlen / fabs(g.ez[c]);
    const double ratio = step / unit;       /* exponent of the opacity correction */
    const double h = ratio;                 /* slices between samples */
    const int exact = ratio == 1.0;
    const int dc = rc->opts.depth_cue;
    const double dc_front = rc->opts.dc_front, dc_den = rc->opts.dc_density;
    /* sample m lies on plane p_c = m h: p = q0 + m q1 and z_eye = z0 + m z1 */
    double q1[3];
    const double z1 = h / g.ez[c];
    for (int a = 0; a < 3; a++)
        q1[a] = g.ez[a] * z1;
    double box_lo[3], box_hi[3];
    for (int a = 0; a < 3; a++) {
        box_lo[a] = rc->lo[a] - 1.0;
        box_hi[a] = rc->hi[a] + 1.0;
    }
    uint64_t nsamples = 0;
    for (int Y = 0; Y < H; Y++) {
        for (int X = 0; X < W; X++) {
            double p0[3];
            for (int a = 0; a < 3; a++)
                p0[a] = g.base[a] + X * g.ex[a] + Y * g.ey[a];
            /* z where the ray crosses plane p_c = 0, then the first point there */
            const double zc = -p0[c] / g.ez[c];
            double q0[3];
            for (int a = 0; a < 3; a++)
                q0[a] = p0[a] + zc * g.ez[a];
            q0[c] = 0;
            /* m range inside the box (open at both ends: boundary samples are zero) */
            double mlo = -INFINITY, mhi = INFINITY;
            int empty = 0;
            for (int a = 0; a < 3 && !empty; a++) {
                if (q1[a] == 0) {
                    if (!(q0[a] > box_lo[a] && q0[a] < box_hi[a]))
                        empty = 1;
                    continue;
                }
                double m1 = (box_lo[a] - q0[a]) / q1[a], m2 = (box_hi[a] - q0[a]) / q1[a];
                mlo = fmax(mlo, fmin(m1, m2));
                mhi = fmin(mhi, fmax(m1, m2));
            }
            if (empty || !(mlo <= mhi))
                continue;
            long ma = (long)ceil(mlo), mb = (long)floor(mhi);
            if (ma > mb)
                continue;
            /* front to back = increasing z_eye */
            long m = z1 > 0 ? ma : mb, mstep = z1 > 0 ? 1 : -1;
            const long count = mb - ma + 1;
            double C[3] = { 0, 0, 0 }, A = 0;
            /* depth cue along the ray is geometric in m: one multiply a sample */
            double T = dc ? dc_front * exp(-dc_den * (zc + (double)m * z1 + 0.5)) : 1.0;
            const double Tf = dc ? exp(-dc_den * z1 * (double)mstep) : 1.0;
            for (long s = 0; s < count; s++, m += mstep, T *= Tf) {
                double p[3];
                for (int a = 0; a < 3; a++)
                    p[a] = q0[a] + (double)m * q1[a];
                p[c] = (double)m * h;
                double v[4];
                if (!sample(rc, col_tab, p, v))
                    continue;
                double a = v[3] > 1 ? 1 : v[3];
                double scale = 1.0;
                if (!exact) {
                    double ac = 1.0 - pow(1.0 - a, ratio);
                    scale = ac / a;
                    a = ac;
                }
                scale *= T;
                const double t = 1.0 - A;
                for (int ch = 0; ch < 3; ch++)
                    C[ch] += t * scale * v[ch];
                A += t * a;
            }
            nsamples += (uint64_t)count;
            float *out = rgba + ((size_t)Y * (size_t)W + (size_t)X) * 4;
            if (rc->nch == 1)
                out[0] = out[1] = out[2] = (float)C[0];
            else
                for (int ch = 0; ch < 3; ch++)
                    out[ch] = (float)C[ch];
            out[3] = (float)(A > 1 ? 1 : A);
        }
    }
    rc->samples = nsamples;
    return 0;
}
