/*
 * The warp's per-pixel code, written once and included twice like
 * sw_composite_impl.h: by sw_render.c (native, hooks empty) and by the
 * simulator's traced build (machines/sim_kernels.c). Macros:
 *   SW_WARP_BAND_FN  name of the band function (sw_warp_band_fn)
 *   SW_WARP_RECT_FN  name of the rectangle function (sw_warp_rect_fn)
 * Hooks SW_TRACE_R/W(ptr, bytes): on the intermediate-image reads and the
 * final-image writes; `s` (the caller's sw_scratch) is in scope wherever a
 * hook is used. Both functions return the number of final pixels they
 * computed from the intermediate image (the warp's work count).
 */

#ifndef SW_TRACE_R
#define SW_TRACE_R(p, n) ((void)0)
#define SW_TRACE_W(p, n) ((void)0)
#endif

#ifndef SW_WARP_COMMON
#define SW_WARP_COMMON

/* The range of X in row Y whose source lies inside the intermediate image
 * (a superset by two pixels; pixels outside are zero). */
static void sw_warp_row_span(const sw_renderer *r, int Y, int *xa, int *xb)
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

/* The row-constant parts of a final pixel's source (u, v) = (inv[0] X + cu,
 * inv[3] X + cv): every traversal and sw_warp_band_of take them from here,
 * so a pixel's source is the same double whoever computes it. */
static inline void sw_warp_row_terms(const double *inv, int Y, double *cu, double *cv)
{
    *cu = inv[1] * Y + inv[2];
    *cv = inv[4] * Y + inv[5];
}

static inline int sw_warp_band_of(const sw_renderer *r, int X, int Y)
{
    const double *inv = r->f.inv;
    double cu, cv;
    sw_warp_row_terms(inv, Y, &cu, &cv);
    double v = floor(inv[3] * X + cv);
    if (!(v > 0))
        return 0;
    if (v >= r->f.ih - 1)
        return r->f.ih - 1;
    return (int)v;
}

#endif /* SW_WARP_COMMON */

#define SW_WCAT2(a, b) a##b
#define SW_WCAT(a, b) SW_WCAT2(a, b)
#define SW_WARP_PIXEL SW_WCAT(SW_WARP_BAND_FN, _pixel)

#define SW_WARP_ROW SW_WCAT(SW_WARP_BAND_FN, _row)

/* One final pixel: bilinear from the intermediate image, zero outside the
 * composited rows. The same expression whatever the traversal, so bands,
 * tiles and rectangles give identical pixels. nch is a constant where it is
 * inlined (SW_WARP_ROW), so each channel count gets its own loop. */
static inline __attribute__((always_inline)) void
SW_WARP_PIXEL(const sw_renderer *r, sw_scratch *s, int X, double cu, double cv, int nch, float *out)
{
    (void)s;                            /* used by the traced build's hooks */
    const double *inv = r->f.inv;
    const double u = inv[0] * X + cu;
    const double v = inv[3] * X + cv;
    SW_TRACE_W(out, 4 * sizeof(float));
    if (!(u > -1.0 && v > -1.0 && u < r->f.iw && v < r->row_hi)) {
        out[0] = out[1] = out[2] = out[3] = 0.0f;
        return;
    }
    /* exact floor without a libm call (u, v > -1 here). It must agree with
     * sw_warp_band_of to the last bit: the new variant waits only for the
     * rows of a pixel's band, so a pixel must never read the row after. */
    const int ut = (int)u, vt = (int)v;
    const int u0 = ut - (u < ut), v0 = vt - (v < vt);
    const float fu = (float)(u - u0), fv = (float)(v - v0);
    const float w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
    const int iw = r->f.iw;
    const float *base = r->inter;
    if (nch == 1) {
        if (u0 >= 0 && u0 + 1 < iw && v0 >= r->row_lo && v0 + 1 < r->row_hi) {
            const float *p = base + ((size_t)v0 * (size_t)iw + (size_t)u0) * 2, *q = p + (size_t)iw * 2;
            SW_TRACE_R(p, 4 * sizeof(float));
            SW_TRACE_R(q, 4 * sizeof(float));
            float c = w00 * p[0] + w10 * p[2] + w01 * q[0] + w11 * q[2];
            float a = w00 * p[1] + w10 * p[3] + w01 * q[1] + w11 * q[3];
            out[0] = out[1] = out[2] = c;
            out[3] = a > 1.0f ? 1.0f : a;   /* weights may sum to 1 + 1 ulp */
            return;
        }
        float c = 0, a = 0;
        const float w[4] = { w00, w10, w01, w11 };
        for (int k = 0; k < 4; k++) {
            int x = u0 + (k & 1), y = v0 + (k >> 1);
            if (x < 0 || x >= iw || y < r->row_lo || y >= r->row_hi)
                continue;
            const float *p = base + ((size_t)y * (size_t)iw + (size_t)x) * 2;
            SW_TRACE_R(p, 2 * sizeof(float));
            c += w[k] * p[0];
            a += w[k] * p[1];
        }
        out[0] = out[1] = out[2] = c;
        out[3] = a > 1.0f ? 1.0f : a;
        return;
    }
    float acc[4] = { 0, 0, 0, 0 };
    const float w[4] = { w00, w10, w01, w11 };
    for (int k = 0; k < 4; k++) {
        int x = u0 + (k & 1), y = v0 + (k >> 1);
        if (x < 0 || x >= iw || y < r->row_lo || y >= r->row_hi)
            continue;
        const float *p = base + ((size_t)y * (size_t)iw + (size_t)x) * 4;
        SW_TRACE_R(p, 4 * sizeof(float));
        for (int c = 0; c < 4; c++)
            acc[c] += w[k] * p[c];
    }
    if (acc[3] > 1.0f)
        acc[3] = 1.0f;
    memcpy(out, acc, sizeof acc);
}

/* Final pixels [xa, xb) of row Y. */
static void SW_WARP_ROW(const sw_renderer *r, sw_scratch *s, int Y, int xa, int xb, float *out)
{
    double cu, cv;
    sw_warp_row_terms(r->f.inv, Y, &cu, &cv);
    if (r->nch == 1)
        for (int X = xa; X < xb; X++)
            SW_WARP_PIXEL(r, s, X, cu, cv, 1, out + 4 * (size_t)X);
    else
        for (int X = xa; X < xb; X++)
            SW_WARP_PIXEL(r, s, X, cu, cv, 3, out + 4 * (size_t)X);
}

static uint64_t SW_WARP_BAND_FN(sw_renderer *r, sw_scratch *s, int b0, int b1)
{
    const int W = r->opts.image_w, H = r->opts.image_h, ih = r->f.ih;
    const double *inv = r->f.inv;
    uint64_t n = 0;
    if (b0 >= b1)
        return 0;
    for (int Y = 0; Y < H; Y++) {
        /* the pixels of row Y whose band lies in [b0, b1) form an interval
         * (v is linear in X): estimated, then made exact at its two ends, so
         * the interior needs no per-pixel band test */
        int x0 = 0, x1 = W;
        if (inv[3] != 0) {
            double c = inv[4] * Y + inv[5];
            double lo_v = b0 > 0 ? (double)b0 : -INFINITY, hi_v = b1 < ih ? (double)b1 : INFINITY;
            double e1 = (lo_v - c) / inv[3], e2 = (hi_v - c) / inv[3];
            double lo = fmax(0.0, fmin(e1, e2) - 2.0), hi = fmin((double)W, fmax(e1, e2) + 2.0);
            if (!(lo < hi))
                continue;
            x0 = (int)lo;
            x1 = (int)ceil(hi);
        }
        while (x0 < x1 && !(sw_warp_band_of(r, x0, Y) >= b0 && sw_warp_band_of(r, x0, Y) < b1))
            x0++;
        while (x1 > x0 && !(sw_warp_band_of(r, x1 - 1, Y) >= b0 && sw_warp_band_of(r, x1 - 1, Y) < b1))
            x1--;
        if (x0 >= x1)
            continue;
        /* inside the band: pixels whose source is outside the intermediate
         * image are zero, the others are sampled */
        int xa, xb;
        sw_warp_row_span(r, Y, &xa, &xb);
        xa = SW_MIN(SW_MAX(xa, x0), x1);
        xb = SW_MAX(SW_MIN(xb, x1), xa);
        float *out = r->final + (size_t)Y * (size_t)W * 4;
        memset(out + 4 * (size_t)x0, 0, (size_t)(xa - x0) * 4 * sizeof(float));
        SW_TRACE_W(out + 4 * (size_t)x0, (size_t)(xa - x0) * 4 * sizeof(float));
        SW_WARP_ROW(r, s, Y, xa, xb, out);
        memset(out + 4 * (size_t)xb, 0, (size_t)(x1 - xb) * 4 * sizeof(float));
        SW_TRACE_W(out + 4 * (size_t)xb, (size_t)(x1 - xb) * 4 * sizeof(float));
        n += (uint64_t)(x1 - x0);
    }
    return n;
}

static uint64_t SW_WARP_RECT_FN(sw_renderer *r, sw_scratch *s, int x0, int y0, int x1, int y1)
{
    const int W = r->opts.image_w;
    uint64_t n = 0;
    for (int Y = y0; Y < y1; Y++) {
        float *out = r->final + (size_t)Y * (size_t)W * 4;
        int xa, xb;
        sw_warp_row_span(r, Y, &xa, &xb);
        xa = SW_MAX(xa, x0);
        xb = SW_MIN(xb, x1);
        if (xa >= xb) {
            memset(out + 4 * (size_t)x0, 0, (size_t)(x1 - x0) * 4 * sizeof(float));
            SW_TRACE_W(out + 4 * (size_t)x0, (size_t)(x1 - x0) * 4 * sizeof(float));
            continue;
        }
        memset(out + 4 * (size_t)x0, 0, (size_t)(xa - x0) * 4 * sizeof(float));
        if (xa > x0)
            SW_TRACE_W(out + 4 * (size_t)x0, (size_t)(xa - x0) * 4 * sizeof(float));
        SW_WARP_ROW(r, s, Y, xa, xb, out);
        n += (uint64_t)(xb - xa);
        memset(out + 4 * (size_t)xb, 0, (size_t)(x1 - xb) * 4 * sizeof(float));
        if (x1 > xb)
            SW_TRACE_W(out + 4 * (size_t)xb, (size_t)(x1 - xb) * 4 * sizeof(float));
    }
    return n;
}

#undef SW_WARP_PIXEL
#undef SW_WARP_ROW
