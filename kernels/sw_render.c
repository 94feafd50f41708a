#include "sw_render.h"

#include <math.h>
#include <string.h>

int sw_renderer_init(sw_renderer *r, const sw_volume *vol, const sw_render_opts *opts, sw_error *err)
{
    memset(r, 0, sizeof *r);
    if (sw_render_opts_check(opts, err) != 0)
        return -1;
    for (int a = 0; a < 3; a++)
        if (vol->dim[a] < 1 || vol->dim[a] > 65535)
            return sw_error_set(err, "volume '%s': dimension %c = %d outside 1..65535", vol->name,
                                "xyz"[a], vol->dim[a]);
    r->opts = *opts;
    memcpy(r->dim, vol->dim, sizeof r->dim);
    memcpy(r->spacing, vol->spacing, sizeof r->spacing);
    r->nch = opts->rgb ? 3 : 1;
    r->pstride = r->nch + 1;
    for (int q = 0; q < 256; q++)
        r->opac[q] = (float)q / 255.0f;
    float ramp[256];
    for (int c = 0; c < 3; c++) {
        sw_ramp_eval(&opts->color_ramp[c], ramp, 255);
        for (int q = 0; q < 256; q++)
            r->ctab[3 * q + c] = ramp[q];
    }
    if (!opts->rgb)   /* grey from the first channel */
        for (int q = 0; q < 256; q++)
            r->ctab[3 * q + 1] = r->ctab[3 * q + 2] = r->ctab[3 * q];
    sw_voxel *dense = sw_classify_volume(vol, opts, err);
    if (!dense)
        return sw_error_prefix(err, "classifying '%s'", vol->name);
    int rc = sw_rle_build(&r->rle, dense, vol->dim, vol->spacing, err);
    sw_free(dense);
    if (rc != 0)
        return -1;
    r->shade = sw_malloc(SW_NORMAL_COUNT * 3, sizeof(float), err);
    r->final = sw_calloc((size_t)opts->image_w * (size_t)opts->image_h * 4, sizeof(float), err);
    if (!r->shade || !r->final) {
        sw_renderer_free(r);
        return -1;
    }
    r->composite = sw_composite_select(opts->rgb, opts->shading, opts->depth_cue);
    return 0;
}

void sw_renderer_free(sw_renderer *r)
{
    sw_rle_free(&r->rle);
    sw_free(r->shade);
    sw_free(r->slice_ix);
    sw_free(r->slice_iy);
    sw_free(r->slice_w);
    sw_free(r->dc_i);
    sw_free(r->dc_j);
    sw_free(r->dc_k);
    sw_free(r->inter);
    sw_free(r->links);
    sw_free(r->work);
    sw_free(r->final);
    memset(r, 0, sizeof *r);
}

/* Grows *p to hold n elements of size sz (contents not kept). */
static int grow(void **p, size_t *cap, size_t n, size_t sz, sw_error *err)
{
    if (n <= *cap && *p)
        return 0;
    sw_free(*p);
    *p = sw_malloc(n, sz, err);
    if (!*p) {
        *cap = 0;
        return -1;
    }
    *cap = n;
    return 0;
}

int sw_render_begin_frame(sw_renderer *r, const sw_view *view, sw_error *err)
{
    sw_factor *f = &r->f;
    r->view = *view;
    if (sw_factor_compute(f, view, r->dim, r->spacing, r->opts.image_w, r->opts.image_h, err) != 0)
        return -1;
    r->ax = &r->rle.axis[f->c];
    size_t nk = (size_t)f->nk, cap = r->slices_cap;
    size_t idx = (size_t)SW_MAX(SW_MAX(r->dim[0], r->dim[1]), r->dim[2]), icap = r->idx_cap;
    size_t cap2 = cap, cap3 = 4 * cap, icap2 = icap, icap3 = icap;
    if (grow((void **)&r->slice_ix, &cap, nk, sizeof(int), err) ||
        grow((void **)&r->slice_iy, &cap2, nk, sizeof(int), err) ||
        grow((void **)&r->slice_w, &cap3, 4 * nk, sizeof(float), err))
        return -1;
    r->slices_cap = nk > r->slices_cap ? nk : r->slices_cap;
    if (grow((void **)&r->dc_i, &icap, idx, sizeof(float), err) ||
        grow((void **)&r->dc_j, &icap2, idx, sizeof(float), err) ||
        grow((void **)&r->dc_k, &icap3, idx, sizeof(float), err))
        return -1;
    r->idx_cap = idx > r->idx_cap ? idx : r->idx_cap;
    const size_t iw = (size_t)f->iw, ih = (size_t)f->ih;
    if (grow((void **)&r->inter, &r->inter_cap, ih * iw * (size_t)r->pstride, sizeof(float), err) ||
        grow((void **)&r->links, &r->links_cap, ih * (iw + 1), sizeof(int32_t), err) ||
        grow((void **)&r->work, &r->rows_cap, ih, sizeof(sw_row_work), err))
        return -1;
    /* per-slice offsets and bilinear weights; covered rows */
    int lo = f->ih, hi = 0;
    for (int k = 0; k < f->nk; k++) {
        int ix, iy;
        float fx, fy;
        sw_factor_slice_offset(f, k, &ix, &fx, &iy, &fy);
        r->slice_ix[k] = ix;
        r->slice_iy[k] = iy;
        float *w = r->slice_w + 4 * k;
        w[0] = (1.0f - fy) * (1.0f - fx);
        w[1] = (1.0f - fy) * fx;
        w[2] = fy * (1.0f - fx);
        w[3] = fy * fx;
        int jmin = r->ax->slice_jmin[k], jmax = r->ax->slice_jmax[k];
        if (jmin <= jmax) {
            lo = SW_MIN(lo, jmin + iy);
            hi = SW_MAX(hi, jmax + iy + 2);
        }
    }
    r->row_lo = lo < hi ? lo : 0;
    r->row_hi = lo < hi ? SW_MIN(hi, f->ih) : 0;
    if (r->opts.shading)
        sw_shade_table(&r->opts, view->rot, r->shade);
    if (r->opts.depth_cue) {
        /* T = front * exp(-density * depth), depth = z_eye + 0.5 (the viewer
         * is on the -z side, sw_view.c), factored into per-axis tables so a
         * voxel costs one multiply. */
        const double d = r->opts.dc_density;
        r->dc_base = (float)(r->opts.dc_front * exp(-d * (0.5 + f->eye_z[3])));
        for (int i = 0; i < f->ni; i++)
            r->dc_i[i] = (float)exp(-d * f->eye_z[0] * i);
        for (int j = 0; j < f->nj; j++)
            r->dc_j[j] = (float)exp(-d * f->eye_z[1] * j);
        for (int k = 0; k < f->nk; k++)
            r->dc_k[k] = (float)exp(-d * f->eye_z[2] * k);
    }
    r->frame++;
    return 0;
}

int sw_scratch_init(sw_scratch *s, const sw_renderer *r, sw_error *err)
{
    memset(s, 0, sizeof *s);
    int n = SW_MAX(SW_MAX(r->dim[0], r->dim[1]), r->dim[2]) + 2;
    for (int h = 0; h < 2; h++) {
        s->alpha[h] = sw_calloc((size_t)n, sizeof(float), err);
        s->color[h] = sw_calloc((size_t)n * 3, sizeof(float), err);
        if (!s->alpha[h] || !s->color[h]) {
            sw_scratch_free(s);
            return -1;
        }
    }
    s->cap = n - 2;
    return 0;
}

void sw_scratch_free(sw_scratch *s)
{
    for (int h = 0; h < 2; h++) {
        sw_free(s->alpha[h]);
        sw_free(s->color[h]);
    }
    memset(s, 0, sizeof *s);
}

/* One final pixel: bilinear from the intermediate image, zero outside the
 * composited rows. The same expression whatever the traversal, so bands,
 * tiles and rectangles give identical pixels. */
static inline void warp_pixel(const sw_renderer *r, int X, int Y, float *out)
{
    const double *inv = r->f.inv;
    const double u = inv[0] * X + inv[1] * Y + inv[2];
    const double v = inv[3] * X + inv[4] * Y + inv[5];
    if (!(u > -1.0 && v > -1.0 && u < r->f.iw && v < r->row_hi)) {
        out[0] = out[1] = out[2] = out[3] = 0.0f;
        return;
    }
    /* floor without a libm call: u, v > -1 here */
    const int u0 = (int)(u + 1.0) - 1, v0 = (int)(v + 1.0) - 1;
    const float fu = (float)(u - u0), fv = (float)(v - v0);
    const float w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
    const int iw = r->f.iw;
    const float *base = r->inter;
    if (r->nch == 1) {
        if (u0 >= 0 && u0 + 1 < iw && v0 >= r->row_lo && v0 + 1 < r->row_hi) {
            const float *p = base + ((size_t)v0 * (size_t)iw + (size_t)u0) * 2, *q = p + (size_t)iw * 2;
            float c = w00 * p[0] + w10 * p[2] + w01 * q[0] + w11 * q[2];
            float a = w00 * p[1] + w10 * p[3] + w01 * q[1] + w11 * q[3];
            out[0] = out[1] = out[2] = c;
            out[3] = a;
            return;
        }
        float c = 0, a = 0;
        const float w[4] = { w00, w10, w01, w11 };
        for (int k = 0; k < 4; k++) {
            int x = u0 + (k & 1), y = v0 + (k >> 1);
            if (x < 0 || x >= iw || y < r->row_lo || y >= r->row_hi)
                continue;
            const float *p = base + ((size_t)y * (size_t)iw + (size_t)x) * 2;
            c += w[k] * p[0];
            a += w[k] * p[1];
        }
        out[0] = out[1] = out[2] = c;
        out[3] = a;
        return;
    }
    float acc[4] = { 0, 0, 0, 0 };
    const float w[4] = { w00, w10, w01, w11 };
    for (int k = 0; k < 4; k++) {
        int x = u0 + (k & 1), y = v0 + (k >> 1);
        if (x < 0 || x >= iw || y < r->row_lo || y >= r->row_hi)
            continue;
        const float *p = base + ((size_t)y * (size_t)iw + (size_t)x) * 4;
        for (int c = 0; c < 4; c++)
            acc[c] += w[k] * p[c];
    }
    memcpy(out, acc, sizeof acc);
}

/* The range of X in row Y whose source lies inside the intermediate image
 * (a superset by two pixels; pixels outside are zero). */
static void warp_row_span(const sw_renderer *r, int Y, int *xa, int *xb)
{
    const double *inv = r->f.inv;
    double lo = 0, hi = r->opts.image_w;
    const double bounds[2][2] = { { -1.0, (double)r->f.iw }, { -1.0, (double)r->row_hi } };
    for (int d = 0; d < 2; d++) {
        double a = inv[3 * d], c = inv[3 * d + 1] * Y + inv[3 * d + 2];
        if (a == 0) {
            if (!(c > bounds[d][0] && c < bounds[d][1])) { *xa = *xb = 0; return; }
            continue;
        }
        double x1 = (bounds[d][0] - c) / a, x2 = (bounds[d][1] - c) / a;
        lo = fmax(lo, fmin(x1, x2) - 2.0);
        hi = fmin(hi, fmax(x1, x2) + 2.0);
    }
    if (!(lo < hi)) { *xa = *xb = 0; return; }
    *xa = (int)lo;
    *xb = (int)ceil(hi);
    if (*xb > r->opts.image_w) *xb = r->opts.image_w;
}

static inline int band_of(const sw_renderer *r, int X, int Y)
{
    const double *inv = r->f.inv;
    double v = inv[3] * X + inv[4] * Y + inv[5];
    if (!(v >= 1.0))
        return 0;
    if (v >= r->f.ih - 1)
        return r->f.ih - 1;
    return (int)v;                     /* v >= 1: truncation is floor */
}

void sw_warp_band(sw_renderer *r, int b0, int b1)
{
    const int W = r->opts.image_w, H = r->opts.image_h, ih = r->f.ih;
    const double *inv = r->f.inv;
    if (b0 >= b1)
        return;
    for (int Y = 0; Y < H; Y++) {
        double c = inv[4] * Y + inv[5];
        double xlo = 0, xhi = W;
        if (inv[3] != 0) {
            /* v(X) = inv[3] X + c; keep b0 <= v < b1 (open ends at the image edges) */
            double lo_v = b0 > 0 ? (double)b0 : -INFINITY, hi_v = b1 < ih ? (double)b1 : INFINITY;
            double x1 = (lo_v - c) / inv[3], x2 = (hi_v - c) / inv[3];
            xlo = fmax(0.0, fmin(x1, x2) - 2.0);
            xhi = fmin((double)W, fmax(x1, x2) + 2.0);
            if (!(xlo < xhi))
                continue;
        }
        float *out = r->final + (size_t)Y * (size_t)W * 4;
        for (int X = (int)xlo; X < (int)ceil(xhi); X++) {
            int b = band_of(r, X, Y);
            if (b >= b0 && b < b1)
                warp_pixel(r, X, Y, out + 4 * (size_t)X);
        }
    }
}

void sw_warp_rect(sw_renderer *r, int x0, int y0, int x1, int y1)
{
    const int W = r->opts.image_w;
    for (int Y = y0; Y < y1; Y++) {
        float *out = r->final + (size_t)Y * (size_t)W * 4;
        int xa, xb;
        warp_row_span(r, Y, &xa, &xb);
        xa = SW_MAX(xa, x0);
        xb = SW_MIN(xb, x1);
        if (xa >= xb) {
            memset(out + 4 * (size_t)x0, 0, (size_t)(x1 - x0) * 4 * sizeof(float));
            continue;
        }
        memset(out + 4 * (size_t)x0, 0, (size_t)(xa - x0) * 4 * sizeof(float));
        for (int X = xa; X < xb; X++)
            warp_pixel(r, X, Y, out + 4 * (size_t)X);
        memset(out + 4 * (size_t)xb, 0, (size_t)(x1 - xb) * 4 * sizeof(float));
    }
}

void sw_render_frame_serial(sw_renderer *r, sw_scratch *s)
{
    sw_composite_rows(r, s, r->row_lo, r->row_hi);
    sw_warp_rect(r, 0, 0, r->opts.image_w, r->opts.image_h);
}

void sw_frame_stats_sum(const sw_renderer *r, sw_frame_stats *out)
{
    memset(out, 0, sizeof *out);
    for (int v = r->row_lo; v < r->row_hi; v++) {
        out->runs += r->work[v].runs;
        out->voxels += r->work[v].voxels;
        out->pixels += r->work[v].pixels;
        out->skipped += r->work[v].skipped;
    }
    out->warp_pixels = (uint64_t)r->opts.image_w * (uint64_t)r->opts.image_h;
}

void sw_view_for_frame(const sw_view *start, double step_deg, int n, sw_view *out)
{
    *out = *start;
    if (n != 0)
        sw_view_rotate(out, 1, step_deg * n);
}
