#include "sw_render.h"

#include <math.h>
#include <string.h>

/* The native warp: the per-pixel code with empty memory hooks. */
#define SW_WARP_BAND_FN warp_band_native
#define SW_WARP_RECT_FN warp_rect_native
#include "sw_warp_impl.h"
#undef SW_WARP_BAND_FN
#undef SW_WARP_RECT_FN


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
    /* the AVX2 grey loop multiplies instead of reading this table
     * (sw_composite_impl.h, SW_OPAC_SCALE): keep the two the same expression
     * (a product, not q / 255.0f: a vector multiply costs a fraction of a
     * division) */
    for (int q = 0; q < 256; q++)
        r->opac[q] = (float)q * SW_OPAC_SCALE;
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
    int rc = sw_rle_build(&r->rle, dense, vol->dim, vol->spacing, opts->shading, SW_RLE_MERGE_GAP,
                          SW_RLE_MERGE_AXIS, err);
    sw_free(dense);
    if (rc != 0)
        return -1;
    /* the shade table (RGB scenes), and after it room for its first channel
     * alone at stride 1, which is all a grey scene computes and reads (4
     * bytes a normal instead of a 12-byte stride) */
    r->shade = sw_malloc(SW_NORMAL_COUNT * 4, sizeof(float), err);
    r->normals = sw_malloc(SW_NORMAL_COUNT * 3, sizeof(double), err);
    r->final = sw_calloc((size_t)opts->image_w * (size_t)opts->image_h * 4, sizeof(float), err);
    if (!r->shade || !r->normals || !r->final) {
        sw_renderer_free(r);
        return -1;
    }
    sw_normal_table(r->normals);
    r->composite = sw_composite_select(opts->rgb, opts->shading, opts->depth_cue);
    r->warp_band = warp_band_native;
    r->warp_rect = warp_rect_native;
    r->warp_clear = warp_band_native_clear;
    return 0;
}

void sw_renderer_free(sw_renderer *r)
{
    sw_rle_free(&r->rle);
    sw_free(r->shade);
    sw_free(r->normals);
    sw_free(r->slice_ix);
    sw_free(r->slice_iy);
    sw_free(r->slice_w);
    sw_free(r->dc_i);
    sw_free(r->dc_j);
    sw_free(r->dc_k);
    sw_free(r->inter);
    sw_free(r->links);
    sw_free(r->work);
    sw_free(r->ext);
    sw_free(r->final);
    memset(r, 0, sizeof *r);
}

static int buffer(sw_buffer_fn fn, void *ctx, const char *name, const void *p, size_t bytes)
{
    if (!p || !bytes)
        return 0;
    fn(ctx, name, p, bytes);
    return 1;
}

int sw_renderer_buffers(const sw_renderer *r, sw_buffer_fn fn, void *ctx)
{
    int n = 0;
    for (int a = 0; a < 3; a++) {
        const sw_rle_axis *ax = &r->rle.axis[a];
        if (!ax->run_off)
            continue;
        size_t ns = (size_t)ax->nj * (size_t)ax->nk;
        n += buffer(fn, ctx, "run_off", ax->run_off, (ns + 1) * sizeof *ax->run_off);
        n += buffer(fn, ctx, "vox_off", ax->vox_off, (ns + 1) * sizeof *ax->vox_off);
        n += buffer(fn, ctx, "runs", ax->runs, 2 * ax->run_off[ns] * sizeof *ax->runs);   /* (start, length) pairs */
        n += buffer(fn, ctx, "vox", ax->vox, ax->vox_off[ns] * (size_t)ax->vbytes);
    }
    n += buffer(fn, ctx, "inter", r->inter, r->inter_cap * sizeof *r->inter);
    n += buffer(fn, ctx, "links", r->links, r->links_cap * sizeof *r->links);
    n += buffer(fn, ctx, "ext", r->ext, r->ext_cap * sizeof *r->ext);
    n += buffer(fn, ctx, "final", r->final, (size_t)r->opts.image_w * (size_t)r->opts.image_h * 4 * sizeof *r->final);
    for (int a = 0; a < 3; a++) {
        const sw_rle_axis *ax = &r->rle.axis[a];
        if (!ax->pair_off)
            continue;
        size_t np = (size_t)ax->nk * ((size_t)ax->nj + 1);
        n += buffer(fn, ctx, "pair_off", ax->pair_off, (np + 1) * sizeof *ax->pair_off);
        n += buffer(fn, ctx, "pairs", ax->pairs, 2 * (size_t)ax->pair_off[np] * sizeof *ax->pairs);
    }
    return n;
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
    /* + 2 * SW_DC_FRONT: the grey loop reads vectors of depth-cue factors
     * from before voxel 0 to past ni (zeros there) */
    size_t idx = (size_t)SW_MAX(SW_MAX(r->dim[0], r->dim[1]), r->dim[2]) + 2 * SW_DC_FRONT, icap = r->idx_cap;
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
        grow((void **)&r->work, &r->rows_cap, ih, sizeof(sw_row_work), err) ||
        grow((void **)&r->ext, &r->ext_cap, 2 * ih, sizeof(int32_t), err))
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
    if (r->opts.shading) {
        /* grey scenes read only the compact copy of channel 0 (sw_composite_impl.h):
         * computed alone, without the other two channels */
        if (r->nch == 1)
            sw_shade_table_ch(&r->opts, view->rot, r->normals, 1, r->shade + 3 * SW_NORMAL_COUNT);
        else
            sw_shade_table(&r->opts, view->rot, r->normals, r->shade);
    }
    if (r->opts.depth_cue) {
        /* T = front * exp(-density * depth), depth = z_eye + 0.5 (the viewer
         * is on the -z side, sw_view.c), factored into per-axis tables so a
         * voxel costs one multiply. */
        const double d = r->opts.dc_density;
        r->dc_base = (float)(r->opts.dc_front * exp(-d * (0.5 + f->eye_z[3])));
        memset(r->dc_i, 0, (size_t)(f->ni + 2 * SW_DC_FRONT) * sizeof *r->dc_i);
        for (int i = 0; i < f->ni; i++)
            r->dc_i[SW_DC_FRONT + i] = (float)exp(-d * f->eye_z[0] * i);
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
    /* + 2: voxel i at [i + 1] and a zero pad on each side; the grey loop
     * reads up to a vector past the last voxel it needs */
    int n = SW_MAX(SW_MAX(r->dim[0], r->dim[1]), r->dim[2]) + 2 + SW_SCRATCH_PAD;
    for (int h = 0; h < 2; h++) {
        s->alpha[h] = sw_calloc((size_t)n, sizeof(float), err);
        s->color[h] = sw_calloc((size_t)n * 3, sizeof(float), err);
        if (!s->alpha[h] || !s->color[h]) {
            sw_scratch_free(s);
            return -1;
        }
    }
    if (!(s->zero = sw_calloc((size_t)n * 3, sizeof(float), err))) {
        sw_scratch_free(s);
        return -1;
    }
    s->cap = n - 2 - SW_SCRATCH_PAD;
    return 0;
}

void sw_scratch_free(sw_scratch *s)
{
    for (int h = 0; h < 2; h++) {
        sw_free(s->alpha[h]);
        sw_free(s->color[h]);
    }
    sw_free(s->zero);
    memset(s, 0, sizeof *s);
}

void sw_warp_band(sw_renderer *r, int b0, int b1)
{
    warp_band_native(r, NULL, b0, b1);
}

void sw_warp_rect(sw_renderer *r, int x0, int y0, int x1, int y1)
{
    warp_rect_native(r, NULL, x0, y0, x1, y1);
}

int sw_warp_snap_rows(const sw_renderer *r)
{
    return 1 + sw_warp_snap_rows_of(r);
}

uint64_t sw_warp_clear(sw_renderer *r, int y0, int y1)
{
    return warp_band_native_clear(r, NULL, y0, y1);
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
