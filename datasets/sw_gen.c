/* Volume generators: the Shepp-Logan CT head phantom and the hard cases. */
#include "sw_dataset.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The 3D Shepp-Logan head phantom, Kak & Slaney (1988) p. 102: semi-axes
 * a, b, c; centre; rotation phi (degrees) about z; density A relative to
 * water, added where a voxel centre lies inside. Densities are stored as
 * integer milli-units so the sum at a voxel is exact. */
static const struct {
    double a, b, c, x0, y0, z0, phi;
    int milli;
} shepp_logan[] = {
    { 0.6900, 0.920, 0.900,  0.000,  0.000,  0.000,   0,  2000 },
    { 0.6624, 0.874, 0.880,  0.000,  0.000,  0.000,   0,  -980 },
    { 0.4100, 0.160, 0.210, -0.220,  0.000, -0.250, 108,   -20 },
    { 0.3100, 0.110, 0.220,  0.220,  0.000, -0.250,  72,   -20 },
    { 0.2100, 0.250, 0.500,  0.000,  0.350, -0.250,   0,    20 },
    { 0.0460, 0.046, 0.046,  0.000,  0.100, -0.250,   0,    20 },
    { 0.0460, 0.023, 0.020, -0.080, -0.650, -0.250,   0,    10 },
    { 0.0460, 0.023, 0.020,  0.060, -0.650, -0.250,  90,    10 },
    { 0.0560, 0.040, 0.100,  0.060, -0.105,  0.625,  90,    20 },
    { 0.0560, 0.056, 0.100,  0.000,  0.100,  0.625,   0,   -20 },
};

/* Voxel centre i of n in [-1, 1]; the integer numerator keeps i and n-1-i
 * exact negatives of each other, so symmetric shapes sample symmetrically. */
static double centre(int i, int n)
{
    return (double)(2 * i + 1 - n) / n;
}

/* Index range [lo, hi] of voxel centres within [c - r, c + r]. */
static void index_span(double c, double r, int n, int *lo, int *hi)
{
    double l = ((c - r) * n + n - 1) / 2, h = ((c + r) * n + n - 1) / 2;
    *lo = (int)SW_MAX(0.0, floor(l));
    *hi = (int)SW_MIN((double)(n - 1), ceil(h));
}

static void finish(sw_volume *v, const char *name, const char *what)
{
    snprintf(v->name, sizeof v->name, "%s", name);
    snprintf(v->source, sizeof v->source, "generated: %s %dx%dx%d", what, v->dim[0], v->dim[1],
             v->dim[2]);
    sw_volume_update_checksum(v);
}

static void dims_name(char *out, size_t n, const char *prefix, const int dim[3])
{
    if (dim[0] == dim[1] && dim[1] == dim[2])
        snprintf(out, n, "%s-%d", prefix, dim[0]);
    else
        snprintf(out, n, "%s-%dx%dx%d", prefix, dim[0], dim[1], dim[2]);
}

int sw_gen_phantom(sw_volume *out, const int dim[3], sw_error *err)
{
    if (sw_volume_alloc(out, dim, SW_VOX_U16, err) != 0)
        return -1;
    int nx = dim[0], ny = dim[1], nz = dim[2];
    int32_t *row = sw_malloc((size_t)nx, sizeof *row, err);
    if (!row) {
        sw_volume_free(out);
        return -1;
    }
    uint16_t *d = out->data;
    size_t ne = SW_ARRAY_LEN(shepp_logan);
    for (int z = 0; z < nz; z++) {
        double pz = centre(z, nz);
        for (int y = 0; y < ny; y++) {
            double py = centre(y, ny);
            memset(row, 0, (size_t)nx * sizeof *row);
            int any = 0;
            for (size_t e = 0; e < ne; e++) {
                double a = shepp_logan[e].a, b = shepp_logan[e].b, c = shepp_logan[e].c;
                double dz = (pz - shepp_logan[e].z0) / c;
                if (dz * dz > 1)
                    continue;
                double phi = shepp_logan[e].phi * M_PI / 180;
                double cs = cos(phi), sn = sin(phi);
                double dy = py - shepp_logan[e].y0;
                /* In-plane extent of the rotated ellipse bounds the x loop. */
                double rx = sqrt(a * a * cs * cs + b * b * sn * sn);
                int x0, x1;
                index_span(shepp_logan[e].x0, rx, nx, &x0, &x1);
                for (int x = x0; x <= x1; x++) {
                    double dx = centre(x, nx) - shepp_logan[e].x0;
                    double u = (cs * dx + sn * dy) / a, w = (-sn * dx + cs * dy) / b;
                    if (u * u + w * w + dz * dz <= 1) {
                        row[x] += shepp_logan[e].milli;
                        any = 1;
                    }
                }
            }
            uint16_t *o = d + (size_t)nx * ((size_t)y + (size_t)ny * (size_t)z);
            if (any)
                for (int x = 0; x < nx; x++)
                    o[x] = (uint16_t)SW_MAX(0, SW_MIN(65535, row[x]));
        }
    }
    sw_free(row);
    out->range[0] = 0;
    out->range[1] = 2000;
    char name[64];
    dims_name(name, sizeof name, "phantom-ct", dim);
    finish(out, name, "Shepp-Logan 3D head phantom (Kak & Slaney), 1000 x relative density");
    return 0;
}

static int alloc_u8(sw_volume *out, const int dim[3], sw_error *err)
{
    if (sw_volume_alloc(out, dim, SW_VOX_U8, err) != 0)
        return -1;
    out->range[0] = 0;
    out->range[1] = 255;
    return 0;
}

int sw_gen_empty(sw_volume *out, const int dim[3], sw_error *err)
{
    if (alloc_u8(out, dim, err) != 0)
        return -1;
    char name[64];
    dims_name(name, sizeof name, "empty", dim);
    finish(out, name, "empty (all 0)");
    return 0;
}

int sw_gen_solid(sw_volume *out, const int dim[3], sw_error *err)
{
    if (alloc_u8(out, dim, err) != 0)
        return -1;
    memset(out->data, SW_GEN_ON, sw_volume_voxels(out));
    char name[64];
    dims_name(name, sizeof name, "solid", dim);
    finish(out, name, "solid (all 200)");
    return 0;
}

int sw_gen_voxel(sw_volume *out, const int dim[3], sw_error *err)
{
    if (alloc_u8(out, dim, err) != 0)
        return -1;
    size_t i = (size_t)(dim[0] / 2) +
               (size_t)dim[0] * ((size_t)(dim[1] / 2) + (size_t)dim[1] * (size_t)(dim[2] / 2));
    ((uint8_t *)out->data)[i] = SW_GEN_ON;
    char name[64];
    dims_name(name, sizeof name, "voxel", dim);
    finish(out, name, "one voxel of 200 at dim/2");
    return 0;
}

int sw_gen_checker(sw_volume *out, const int dim[3], sw_error *err)
{
    if (alloc_u8(out, dim, err) != 0)
        return -1;
    uint8_t *d = out->data;
    size_t i = 0;
    for (int z = 0; z < dim[2]; z++)
        for (int y = 0; y < dim[1]; y++)
            for (int x = 0; x < dim[0]; x++, i++)
                d[i] = (x + y + z) % 2 == 0 ? SW_GEN_ON : (x / 2) % 2 ? 60 : 0;
    char name[64];
    dims_name(name, sizeof name, "checker", dim);
    finish(out, name, "checkerboard (x+y+z even: 200; odd: 0/60)");
    return 0;
}

int sw_gen_slab(sw_volume *out, const int dim[3], sw_error *err)
{
    if (alloc_u8(out, dim, err) != 0)
        return -1;
    int thick = SW_MAX(1, SW_MIN(3, dim[2]));
    int z0 = SW_MIN(dim[2] / 2, dim[2] - thick);
    size_t plane = (size_t)dim[0] * (size_t)dim[1];
    memset((uint8_t *)out->data + plane * (size_t)z0, SW_GEN_ON, plane * (size_t)thick);
    char name[64];
    dims_name(name, sizeof name, "slab", dim);
    char what[96];
    snprintf(what, sizeof what, "slab of 200, z = %d..%d", z0, z0 + thick - 1);
    finish(out, name, what);
    return 0;
}

/* Nested shells: ellipsoidal radius (1 on the inscribed ellipsoid of the
 * grid, voxel centres as in centre()) and the shells' radii; a voxel is on a
 * shell when it lies within half the wall thickness of its radius, measured
 * in voxels along the grid's shortest axis. */
static const double shell_radius[] = { 0.92, 0.64, 0.36 };
/* Their values: under the default ramps (opacity 1 from scalar 24, from
 * gradient 20; a wall voxel's gradient is about half its value) the outer
 * two walls are translucent (about 0.13 and 0.28 a voxel), the inner one
 * opaque, so a view sees all three. */
static const uint8_t shell_value[] = { 16, 20, SW_GEN_ON };
#define SW_SHELL_WALL 2.0

int sw_gen_shell(sw_volume *out, const int dim[3], sw_error *err)
{
    if (alloc_u8(out, dim, err) != 0)
        return -1;
    uint8_t *d = out->data;
    const int hmin = SW_MIN(dim[0], SW_MIN(dim[1], dim[2]));
    const double half = 0.5 * SW_SHELL_WALL / (0.5 * hmin);   /* half a wall in radius units */
    size_t i = 0;
    for (int z = 0; z < dim[2]; z++) {
        const double pz = centre(z, dim[2]);
        for (int y = 0; y < dim[1]; y++) {
            const double py = centre(y, dim[1]);
            for (int x = 0; x < dim[0]; x++, i++) {
                const double px = centre(x, dim[0]);
                const double rho = sqrt(px * px + py * py + pz * pz);
                uint8_t v = 0;
                for (size_t k = 0; k < SW_ARRAY_LEN(shell_radius); k++)
                    if (fabs(rho - shell_radius[k]) <= half)
                        v = shell_value[k];
                d[i] = v;
            }
        }
    }
    char name[64];
    dims_name(name, sizeof name, "shell", dim);
    char what[96];
    snprintf(what, sizeof what, "3 nested ellipsoidal shells, %g-voxel walls of %d, %d, %d at radii %.2f, %.2f, %.2f",
             SW_SHELL_WALL, shell_value[0], shell_value[1], shell_value[2], shell_radius[0], shell_radius[1],
             shell_radius[2]);
    finish(out, name, what);
    return 0;
}

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

int sw_gen_noise(sw_volume *out, const int dim[3], uint64_t seed, sw_error *err)
{
    if (alloc_u8(out, dim, err) != 0)
        return -1;
    uint8_t *d = out->data;
    size_t n = sw_volume_voxels(out), i = 0;
    uint64_t s = seed;
    for (; i + 8 <= n; i += 8) {
        uint64_t r = splitmix64(&s);
        memcpy(d + i, &r, 8);
    }
    if (i < n) {
        uint64_t r = splitmix64(&s);
        memcpy(d + i, &r, n - i);
    }
    char name[64];
    dims_name(name, sizeof name, "noise", dim);
    char what[96];
    snprintf(what, sizeof what, "uniform noise, splitmix64 seed 0x%llx", (unsigned long long)seed);
    finish(out, name, what);
    return 0;
}
