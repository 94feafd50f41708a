#include "sw_view.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void sw_view_identity(sw_view *v)
{
    static const double id[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    memcpy(v->rot, id, sizeof id);
}

static void mat3_mul(const double a[9], const double b[9], double out[9])
{
    double t[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            t[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
    memcpy(out, t, sizeof t);
}

void sw_view_rotate(sw_view *v, int axis, double deg)
{
    /* VolPack's rotation matrices (checked against vpGetMatrix(VP_SCREEN)):
     * about y, x' = c x - s z; about x, y' = c y + s z; about z, x' = c x + s y. */
    double r = deg * M_PI / 180.0, c = cos(r), s = sin(r);
    double m[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    if (axis == 0) {
        m[4] = c; m[5] = s; m[7] = -s; m[8] = c;
    } else if (axis == 1) {
        m[0] = c; m[2] = -s; m[6] = s; m[8] = c;
    } else {
        m[0] = c; m[1] = s; m[3] = -s; m[4] = c;
    }
    mat3_mul(m, v->rot, v->rot);
}

int sw_view_parse(sw_view *v, const char *spec, sw_error *err)
{
    sw_view_identity(v);
    if ((spec[0] == '+' || spec[0] == '-') && spec[1] && strchr("xyz", spec[1]) && !spec[2]) {
        /* look along the axis: rotate that axis onto -z (away from viewer) */
        double sign = spec[0] == '+' ? 1 : -1;
        switch (spec[1]) {
        case 'x': sw_view_rotate(v, 1, sign > 0 ? -90 : 90); break;
        case 'y': sw_view_rotate(v, 0, sign > 0 ? 90 : -90); break;
        case 'z': if (sign > 0) sw_view_rotate(v, 1, 180); break;
        }
        return 0;
    }
    char *end;
    double y = strtod(spec, &end);
    if (end == spec || *end != ',')
        return sw_error_usage(err, "--view '%s': expected Y,X degrees (e.g. 130,-15) or an axis (+x, -y, ...)", spec);
    const char *xs = end + 1;
    double x = strtod(xs, &end);
    if (end == xs || *end || !isfinite(x) || !isfinite(y) || fabs(x) > 1e6 || fabs(y) > 1e6)
        return sw_error_usage(err, "--view '%s': expected Y,X degrees (e.g. 130,-15)", spec);
    sw_view_rotate(v, 1, y);
    sw_view_rotate(v, 0, x);
    return 0;
}

int sw_factor_compute(sw_factor *f, const sw_view *v, const int dim[3],
                      const double spacing[3], int image_w, int image_h, sw_error *err)
{
    memset(f, 0, sizeof *f);
    double ext = 0;
    for (int a = 0; a < 3; a++)
        ext = fmax(ext, dim[a] * spacing[a]);
    /* voxel → eye: eye = R * S * (p - n/2), S = spacing / ext */
    double Mx[3][4];
    for (int r = 0; r < 3; r++) {
        double t = 0;
        for (int a = 0; a < 3; a++) {
            Mx[r][a] = v->rot[3 * r + a] * spacing[a] / ext;
            t -= Mx[r][a] * (dim[a] / 2.0);
        }
        Mx[r][3] = t;
    }
    const double W = image_w, H = image_h;
    for (int a = 0; a < 4; a++) {
        f->M[a] = W * Mx[0][a] + (a == 3 ? W * 0.5 : 0);
        f->M[4 + a] = H * Mx[1][a] + (a == 3 ? H * 0.5 : 0);
        f->M[8 + a] = Mx[2][a];
    }
    /* viewing direction in voxel space: d with M_xy d = 0 */
    const double *r0 = f->M, *r1 = f->M + 4;
    double d[3] = { r0[1] * r1[2] - r0[2] * r1[1], r0[2] * r1[0] - r0[0] * r1[2],
                    r0[0] * r1[1] - r0[1] * r1[0] };
    int c = 0;
    for (int a = 1; a < 3; a++)
        if (fabs(d[a]) > fabs(d[c]))
            c = a;
    if (!(fabs(d[c]) > 0))
        return sw_error_set(err, "degenerate view matrix (no viewing direction)");
    f->c = c;
    f->ia = (c + 1) % 3;
    f->ja = (c + 2) % 3;
    f->ni = dim[f->ia];
    f->nj = dim[f->ja];
    f->nk = dim[c];
    f->si = -d[f->ia] / d[c];
    f->sj = -d[f->ja] / d[c];
    const int km = f->nk - 1;
    f->ti = f->si < 0 ? -f->si * km : 0;
    f->tj = f->sj < 0 ? -f->sj * km : 0;
    f->iw = f->ni + (int)ceil(fabs(f->si) * km) + 1;
    f->ih = f->nj + (int)ceil(fabs(f->sj) * km) + 1;
    /* front to back. VolPack's screen depth is 0.5 - z_eye, yet it composites
     * from the slice of smallest z_eye first (checked against its images);
     * we follow it so images agree. */
    if (f->M[8 + c] < 0) {
        f->k_first = km;
        f->k_step = -1;
    } else {
        f->k_first = 0;
        f->k_step = 1;
    }
    f->eye_z[0] = f->M[8 + f->ia];
    f->eye_z[1] = f->M[8 + f->ja];
    f->eye_z[2] = f->M[8 + c];
    f->eye_z[3] = f->M[11];
    /* warp: the point (u,v) of the intermediate image is voxel (u - ti, v - tj) of slice 0 */
    double a00 = f->M[f->ia], a01 = f->M[f->ja], a10 = f->M[4 + f->ia], a11 = f->M[4 + f->ja];
    f->warp[0] = a00;
    f->warp[1] = a01;
    f->warp[2] = f->M[3] - a00 * f->ti - a01 * f->tj;
    f->warp[3] = a10;
    f->warp[4] = a11;
    f->warp[5] = f->M[7] - a10 * f->ti - a11 * f->tj;
    double det = a00 * a11 - a01 * a10;
    if (!(fabs(det) > 1e-300))
        return sw_error_set(err, "degenerate warp (determinant %g)", det);
    f->inv[0] = a11 / det;
    f->inv[1] = -a01 / det;
    f->inv[3] = -a10 / det;
    f->inv[4] = a00 / det;
    f->inv[2] = -(f->inv[0] * f->warp[2] + f->inv[1] * f->warp[5]);
    f->inv[5] = -(f->inv[3] * f->warp[2] + f->inv[4] * f->warp[5]);
    return 0;
}

static void split(double t, int *i, float *fr)
{
    if (!(t > 0))
        t = 0;
    double fl = floor(t);
    double fx = t - fl;
    int ii = (int)fl;
    float ff = (float)fx;
    if (ff >= 1.0f) {   /* fx just below 1 rounds to 1.0f in float */
        ff = 0.0f;
        ii++;
    }
    *i = ii;
    *fr = ff;
}

void sw_factor_slice_offset(const sw_factor *f, int k, int *ix, float *fx, int *iy, float *fy)
{
    split(f->si * k + f->ti, ix, fx);
    split(f->sj * k + f->tj, iy, fy);
}
