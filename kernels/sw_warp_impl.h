/*
 * The warp's per-pixel code, written once and included twice like
 * sw_composite_impl.h: by sw_render.c (native, hooks empty) and by the
 * simulator's traced build (machines/sim_kernels.c). Macros:
 *   SW_WARP_BAND_FN  name of the band function (sw_warp_band_fn)
 *   SW_WARP_RECT_FN  name of the rectangle function (sw_warp_rect_fn)
 * Hooks SW_TRACE_R/W(ptr, bytes): on the intermediate-image reads and the
 * final-image writes; `s` (the caller's sw_scratch) is in scope wherever a
 * hook is used. Both functions return the number of final pixels they
 * sampled from the intermediate image (the warp's work count; zero fills
 * are not work, sw_render.h). Hook SW_WARP_WORK(n): after each row segment
 * of n sampled pixels (the traced build charges their busy time there).
 *   SW_WARP_CLEAR_FN  name of the outside clear (sw_warp_clear_fn; default
 *                     SW_WARP_BAND_FN##_clear)
 *
 * Ownership. A final pixel's key is floor(v) of its source (u, v), clamped
 * to [row_lo - 2, row_hi]; keys row_lo - 1 .. row_hi - 1 read composited
 * rows (key k reads rows k and k + 1), the two others are the area outside
 * the composited footprint, exactly zero. The band warp takes the pixels of
 * a key range, the outside clear the two outside keys, so any partition of
 * the keys gives every pixel one owner. v is computed as the pixel computes
 * it, and that value is monotone in X and in Y (IEEE rounding is monotone),
 * so the pixels of a key range in a row form one interval. Its ends come
 * from the inverse map with two pixels of slack, shrunk to the exact ends;
 * where the map is nearly flat (|slope| < SW_WARP_FLAT) rounding can move
 * an end by any distance (at 90 degrees a slope is 6e-17: v is the same
 * double along a row) and the ends are searched for exactly instead.
 *
 * Line-aligned ends. Where two owners meet inside a final row, the pixel
 * where they meet is moved to a multiple of SW_WARP_OWN_PX (256 bytes of
 * final image: a whole line on every machine described, so two threads
 * never write one line; sw_warp_snap). Every boundary of a row moves by the
 * same rule, so the ends still partition the row: inside the footprint
 * the boundary moves toward the higher keys' side (the lower keys' owner
 * takes up to SW_WARP_OWN_PX - 1 pixels of the next keys, whose rows it
 * waits for, sw_warp_snap_rows), at the footprint's low edge toward the
 * outside (the band takes exact zeros from the clear). The work count stays
 * that of the exact keys: a pixel moved across counts where it is sampled,
 * zeros taken from the outside do not count.
 */

#ifndef SW_TRACE_R
#define SW_TRACE_R(p, n) ((void)0)
#define SW_TRACE_W(p, n) ((void)0)
#endif
#ifndef SW_WARP_WORK
#define SW_WARP_WORK(n) ((void)0)
#endif

#ifndef SW_WARP_COMMON
#define SW_WARP_COMMON

#if defined(__AVX__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

/* The columns [*ulo, *uhi) outside which intermediate rows [y0, y1) are
 * zero (r->ext, written by the compositing of those rows). */
static inline void sw_warp_cols(const sw_renderer *r, sw_scratch *s, int y0, int y1, int *ulo, int *uhi)
{
    (void)s;                            /* used by the traced build's hooks */
    int lo = r->f.iw, hi = 0;
    y0 = SW_MAX(y0, r->row_lo);
    y1 = SW_MIN(y1, r->row_hi);
    if (y0 < y1)
        SW_TRACE_R(&r->ext[2 * y0], 2 * (size_t)(y1 - y0) * sizeof(int32_t));
    for (int y = y0; y < y1; y++) {
        lo = SW_MIN(lo, r->ext[2 * y]);
        hi = SW_MAX(hi, r->ext[2 * y + 1]);
    }
    *ulo = lo;
    *uhi = hi;
}

/* min and max of doubles that are never NaN (the row-end estimates below):
 * inlined, where fmin and fmax are library calls without -ffinite-math-only */
static inline double sw_warp_dmin(double a, double b) { return a < b ? a : b; }
static inline double sw_warp_dmax(double a, double b) { return a > b ? a : b; }

/* Slopes of the inverse map below which rounding, not the slope, decides
 * where along a row (or column) a bound is crossed. Above it the error of
 * a computed source coordinate (a few ulps of values below 2^20, < 1e-9)
 * moves a crossing by less than 1e-3 pixels, well inside the two pixels of
 * slack the estimates carry. */
#define SW_WARP_FLAT 1e-6

/* The first X in [0, n) (n if none) where `a X + c`, computed as the pixel
 * computes it, compares to `b` as op says (0: >=, 1: >, 2: <, 3: <=); the
 * caller picks op so that the test is false, then true, along X (the value
 * is monotone in X). Binary search: the exact path, for flat maps only. */
static int sw_warp_first(double a, double c, int n, double b, int op)
{
    int f = -1, t = n;
    while (t - f > 1) {
        const int m = f + (t - f) / 2;
        const double v = a * m + c;
        if (op == 0 ? v >= b : op == 1 ? v > b : op == 2 ? v < b : v <= b) t = m; else f = m;
    }
    return t;
}

/* The X in [0, n) with lo <= a X + c < hi (lo < ... when lo_open), exactly:
 * an interval, the value being monotone in X. */
static void sw_warp_exact_range(double a, double c, int n, double lo, int lo_open, double hi, int *x0, int *x1)
{
    if (a * (n - 1) + c >= c) {         /* non-decreasing (constant included) */
        *x0 = sw_warp_first(a, c, n, lo, lo_open ? 1 : 0);
        *x1 = SW_MAX(*x0, sw_warp_first(a, c, n, hi, 0));
    } else {                            /* non-increasing */
        *x0 = sw_warp_first(a, c, n, hi, 2);
        *x1 = SW_MAX(*x0, sw_warp_first(a, c, n, lo, lo_open ? 3 : 2));
    }
}

/* The range of X in row Y whose source can be non-zero: a 2x2 footprint
 * meeting columns [ulo, uhi) of the composited rows, v in (-1, row_hi) (a
 * superset by up to two pixels; pixels outside are exactly zero, so
 * skipping them changes no bit). */
static void sw_warp_row_span(const sw_renderer *r, int Y, int ulo, int uhi, int *xa, int *xb)
{
    const double *inv = r->f.inv;
    const int W = r->opts.image_w;
    double lo = 0, hi = W;
    int ea = 0, eb = W;                 /* exact bounds of the flat dimensions */
    if (ulo >= uhi) {
        *xa = *xb = 0;
        return;
    }
    const double bounds[2][2] = { { ulo - 1.0, (double)uhi }, { -1.0, (double)r->row_hi } };
    for (int d = 0; d < 2; d++) {
        double a = inv[3 * d], c = inv[3 * d + 1] * Y + inv[3 * d + 2];
        if (!(fabs(a) >= SW_WARP_FLAT)) {
            /* u >= ulo - 1 (a footprint reaching column ulo), v > -1 */
            int x0, x1;
            sw_warp_exact_range(a, c, W, bounds[d][0], d == 1, bounds[d][1], &x0, &x1);
            ea = SW_MAX(ea, x0);
            eb = SW_MIN(eb, x1);
            continue;
        }
        double x1 = (bounds[d][0] - c) / a, x2 = (bounds[d][1] - c) / a;
        lo = sw_warp_dmax(lo, sw_warp_dmin(x1, x2) - 2.0);
        hi = sw_warp_dmin(hi, sw_warp_dmax(x1, x2) + 2.0);
    }
    if (!(lo < hi)) { *xa = *xb = 0; return; }
    *xa = SW_MAX((int)lo, ea);
    *xb = SW_MIN((int)ceil(hi), eb);
    if (*xb > W) *xb = W;
    if (*xb < *xa) *xa = *xb = 0;
}

/* The row-constant parts of a final pixel's source (u, v) = (inv[0] X + cu,
 * inv[3] X + cv): every traversal and the ownership tests take them from here,
 * so a pixel's source is the same double whoever computes it. */
static inline void sw_warp_row_terms(const double *inv, int Y, double *cu, double *cv)
{
    *cu = inv[1] * Y + inv[2];
    *cv = inv[4] * Y + inv[5];
}

/* The source-v bounds [*lo_v, *hi_v) of keys [k0, k1) (ownership, above):
 * the outside keys row_lo - 2 and row_hi stand for everything beyond. */
static inline void sw_warp_key_bounds(const sw_renderer *r, int k0, int k1, double *lo_v, double *hi_v)
{
    *lo_v = k0 <= r->row_lo - 2 ? -INFINITY : (double)k0;
    *hi_v = k1 > r->row_hi ? INFINITY : (double)k1;
}

/* The pixels [*px0, *px1) of the row with terms cv whose v lies in [lo_v,
 * hi_v), exactly: estimated from the inverse map with slack and shrunk to
 * the exact ends, or searched for where the map is flat. */
static void sw_warp_key_cols(const sw_renderer *r, double cv, double lo_v, double hi_v, int *px0, int *px1)
{
    const int W = r->opts.image_w;
    const double a = r->f.inv[3];
    if (!(fabs(a) >= SW_WARP_FLAT)) {
        sw_warp_exact_range(a, cv, W, lo_v, 0, hi_v, px0, px1);
        return;
    }
    const double e1 = (lo_v - cv) / a, e2 = (hi_v - cv) / a;
    const double lo = sw_warp_dmax(0.0, sw_warp_dmin(e1, e2) - 2.0), hi = sw_warp_dmin((double)W, sw_warp_dmax(e1, e2) + 2.0);
    int x0 = lo < hi ? (int)lo : 0, x1 = lo < hi ? (int)ceil(hi) : 0;
    for (double v; x0 < x1 && !((v = a * x0 + cv) >= lo_v && v < hi_v);)
        x0++;
    for (double v; x1 > x0 && !((v = a * (x1 - 1) + cv) >= lo_v && v < hi_v);)
        x1--;
    *px0 = x0;
    *px1 = x1;
}

/* Final pixels per ownership unit of a row (16-byte pixels: 256 bytes). */
#define SW_WARP_OWN_PX 16

/* Key rows past k1 that pixels of keys [k0, k1) read once their row ends
 * are moved by sw_warp_snap (v moves by |inv[3]| a pixel along a row, and a
 * pixel of key k reads row k + 1). */
static inline int sw_warp_snap_rows_of(const sw_renderer *r)
{
    return (int)ceil(fabs(r->f.inv[3]) * (SW_WARP_OWN_PX - 1)) + 1;
}

/* The exact pixel x of a row (terms cv) where keys below k end and keys k
 * and above begin, moved to a multiple of SW_WARP_OWN_PX (0 and W stay):
 * toward the keys >= k, except at the footprint's low edge (k = row_lo -
 * 1), toward the outside. Whether v rises along the row is decided as
 * sw_warp_exact_range decides it. */
static inline int sw_warp_snap(const sw_renderer *r, double cv, int x, int k)
{
    const int W = r->opts.image_w, G = SW_WARP_OWN_PX;
    if (x <= 0 || x >= W)
        return x;
    int up = r->f.inv[3] * (W - 1) + cv >= cv;  /* keys >= k to the right */
    if (k == r->row_lo - 1)
        up = !up;
    const int d = up ? (x + G - 1) / G * G : x / G * G;
    return SW_MIN(d, W);
}

/* First Y in [0, H) (H if none) where the row's extreme v (op 0: its
 * largest >= b; 1: its smallest < b; 2: its smallest >= b; 3: its largest
 * < b) holds, for a test that is false, then true, down the image. A row's
 * v is monotone in X, so its extremes are at X = 0 and W - 1, and both are
 * monotone in Y. */
static int sw_warp_first_row(const sw_renderer *r, double b, int op)
{
    const double *inv = r->f.inv;
    const int W = r->opts.image_w;
    int f = -1, t = r->opts.image_h;
    while (t - f > 1) {
        const int m = f + (t - f) / 2;
        double cu, cv;
        sw_warp_row_terms(inv, m, &cu, &cv);
        const double e = inv[3] * (W - 1) + cv, vmx = fmax(cv, e), vmn = fmin(cv, e);
        const int ok = op == 0 ? vmx >= b : op == 1 ? vmn < b : op == 2 ? vmn >= b : vmx < b;
        if (ok) t = m; else f = m;
    }
    return t;
}

/* Final rows [*ya, *yb) that can hold a pixel whose v lies in [lo_v, hi_v)
 * (a superset, exact where the map is flat down the image). */
static void sw_warp_key_rows(const sw_renderer *r, double lo_v, double hi_v, int *ya, int *yb)
{
    const double *inv = r->f.inv;
    const int W = r->opts.image_w, H = r->opts.image_h;
    if (fabs(inv[4]) >= SW_WARP_FLAT) {
        /* v spans [c + min(0, inv3 (W - 1)), c + max(...)] along a row, c
         * linear in Y; two rows of slack each side */
        const double span = inv[3] * (W - 1), vmn = fmin(0.0, span), vmx = fmax(0.0, span);
        const double y1 = (lo_v - inv[5] - vmx) / inv[4], y2 = (hi_v - inv[5] - vmn) / inv[4];
        const double a = fmin((double)H, fmax(0.0, floor(fmin(y1, y2)) - 2.0));
        const double b = fmax(0.0, fmin((double)H, ceil(fmax(y1, y2)) + 3.0));
        *ya = (int)a;
        *yb = SW_MAX(*ya, (int)b);
        return;
    }
    double cu, c0, cH;
    sw_warp_row_terms(inv, 0, &cu, &c0);
    sw_warp_row_terms(inv, H - 1, &cu, &cH);
    if (cH >= c0) {                     /* v does not fall down the image */
        *ya = sw_warp_first_row(r, lo_v, 0);
        *yb = SW_MAX(*ya, sw_warp_first_row(r, hi_v, 2));
    } else {
        *ya = sw_warp_first_row(r, hi_v, 1);
        *yb = SW_MAX(*ya, sw_warp_first_row(r, lo_v, 3));
    }
}

/* Non-zero columns of the intermediate rows that final pixels [x0, x1) x
 * [y0, y1) can read, within rows [ra, rb): v is linear, so its extremes
 * are at the rectangle's corners. */
static void sw_warp_rect_cols(const sw_renderer *r, sw_scratch *s, int x0, int y0, int x1, int y1, int ra, int rb,
                              int *ulo, int *uhi)
{
    const double *inv = r->f.inv;
    double vmin = INFINITY, vmax = -INFINITY;
    for (int c = 0; c < 4; c++) {
        double cu, cv;
        sw_warp_row_terms(inv, c & 2 ? y1 - 1 : y0, &cu, &cv);
        double v = inv[3] * (c & 1 ? x1 - 1 : x0) + cv;
        vmin = fmin(vmin, v);
        vmax = fmax(vmax, v);
    }
    *ulo = *uhi = 0;
    if (!(vmax > -2.0 && vmin < r->row_hi + 1.0))
        return;
    ra = SW_MAX(ra, (int)fmax(floor(vmin) - 1.0, (double)r->row_lo));
    rb = SW_MIN(rb, (int)fmin(floor(vmax) + 3.0, (double)r->row_hi));
    sw_warp_cols(r, s, ra, rb, ulo, uhi);
}

/* Columns of the warp's tiles (the rectangle and band warps below). */
#ifndef SW_WARP_TILE_W
#define SW_WARP_TILE_W 128
#endif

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
    /* exact floor without a libm call (u, v > -1 here): the pixel's key
     * (ownership, above) is floor of this same v, and the new variant waits
     * only for the rows of a pixel's key, so it never reads the row after. */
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
            /* grouped by source row, as the interior loop's lanes add */
            float c = (w00 * p[0] + w10 * p[2]) + (w01 * q[0] + w11 * q[2]);
            float a = (w00 * p[1] + w10 * p[3]) + (w01 * q[1] + w11 * q[3]);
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

#ifndef SW_WARP_INTERIOR_COMMON
#define SW_WARP_INTERIOR_COMMON
/* Whether final pixel X of the row with terms (cu, cv) has its whole 2x2
 * footprint inside the composited rows: the case the interior loop takes.
 * The same floors as the pixel function (u, v > -1 there). */
static inline int sw_warp_inside(const sw_renderer *r, int X, double cu, double cv)
{
    const double u = r->f.inv[0] * X + cu, v = r->f.inv[3] * X + cv;
    if (!(u >= 0.0 && v >= 0.0 && u < r->f.iw && v < r->row_hi))
        return 0;
    const int u0 = (int)u, v0 = (int)v;
    return u0 + 1 < r->f.iw && v0 >= r->row_lo && v0 + 1 < r->row_hi;
}

/* The pixels of [xa, xb) that sw_warp_inside accepts form one interval (u
 * and v are linear in X, so each bound holds on a half-line): estimated
 * from the inverse map, then made exact at both ends. */
static void sw_warp_interior(const sw_renderer *r, int xa, int xb, double cu, double cv, int *ia, int *ib)
{
    const double *inv = r->f.inv;
    double lo = xa, hi = xb;
    const double b[2][2] = { { 0.0, (double)r->f.iw - 1.0 }, { (double)r->row_lo, (double)r->row_hi - 1.0 } };
    const double a[2] = { inv[0], inv[3] }, c[2] = { cu, cv };
    for (int d = 0; d < 2 && lo < hi; d++) {
        if (a[d] == 0) {
            if (!(c[d] >= b[d][0] && c[d] < b[d][1]))
                lo = hi;
            continue;
        }
        double x1 = (b[d][0] - c[d]) / a[d], x2 = (b[d][1] - c[d]) / a[d];
        lo = sw_warp_dmax(lo, sw_warp_dmin(x1, x2));
        hi = sw_warp_dmin(hi, sw_warp_dmax(x1, x2));
    }
    int x0 = lo < hi ? (int)ceil(lo) : xb, x1 = lo < hi ? (int)hi : xb;
    x0 = SW_MIN(SW_MAX(x0, xa), xb);
    x1 = SW_MIN(SW_MAX(x1, x0), xb);
    while (x0 > xa && sw_warp_inside(r, x0 - 1, cu, cv))
        x0--;
    while (x0 < x1 && !sw_warp_inside(r, x0, cu, cv))
        x0++;
    if (x0 == x1) {                     /* the estimate found nothing: look once */
        while (x0 < xb && !sw_warp_inside(r, x0, cu, cv))
            x0++;
        x1 = x0;
    }
    while (x1 < xb && sw_warp_inside(r, x1, cu, cv))
        x1++;
    while (x1 > x0 && !sw_warp_inside(r, x1 - 1, cu, cv))
        x1--;
    *ia = x0;
    *ib = x1;
}
#endif /* SW_WARP_INTERIOR_COMMON */

#define SW_WARP_GREY_INTERIOR SW_WCAT(SW_WARP_BAND_FN, _grey_interior)

/* Grey pixels [x0, x1) whose footprint is inside (sw_warp_interior): the
 * pixel function's arithmetic, operation for operation (the same doubles,
 * floors, float weights and sums grouped by source row), without its bounds
 * tests. With SSE2 (every x86-64) a pixel's (u, v) pair, its weights and
 * its two 2-pixel source rows each take one vector; IEEE arithmetic lane by
 * lane gives the scalar bits. */
static void SW_WARP_GREY_INTERIOR(const sw_renderer *r, sw_scratch *s, int x0, int x1, double cu, double cv,
                                  float *out)
{
    (void)s;
    const double iu = r->f.inv[0], iv = r->f.inv[3];
    const size_t iw = (size_t)r->f.iw;
    const float *const base = r->inter;
#if defined(__SSE2__) && !defined(SW_WARP_SCALAR)
    int X = x0;
    /* (c, c, c, a) -> (c, c, c, a > 1 ? 1 : a) in one min: min(lim, x) is
     * lim < x ? lim : x, and inf < c is false for every c (NaN included) */
    const __m128 lim = _mm_set_ps(1.0f, INFINITY, INFINITY, INFINITY);
#if defined(__AVX512F__) && defined(__AVX512DQ__)
    {
        /* four pixels per step, one in each 128-bit quarter, each quarter
         * the SSE loop's pixel below */
        const __m512d m4 = _mm512_set_pd(iv, iu, iv, iu, iv, iu, iv, iu), c4 = _mm512_set_pd(cv, cu, cv, cu, cv, cu, cv, cu);
        const __m512 one16 = _mm512_set1_ps(1.0f), lim16 = _mm512_broadcast_f32x4(lim);
        const __m512i pick_u = _mm512_set_epi32(6, 6, 6, 6, 4, 4, 4, 4, 2, 2, 2, 2, 0, 0, 0, 0);
        const __m512i pick_v = _mm512_set_epi32(7, 7, 7, 7, 5, 5, 5, 5, 3, 3, 3, 3, 1, 1, 1, 1);
        /* the pixels' X as doubles, stepped by 4 (exact), and their source
         * offsets v0 * iw + u0 in 64-bit lanes (u0, v0 >= 0 here) */
        const __m512d four = _mm512_set1_pd(4.0);
        const __m256i iw4 = _mm256_set1_epi64x((long long)iw), lo32 = _mm256_set1_epi64x(0xffffffffll);
        __m512d xs = _mm512_set_pd(X + 3, X + 3, X + 2, X + 2, X + 1, X + 1, X, X);
        for (; X + 3 < x1; X += 4, xs = _mm512_add_pd(xs, four)) {
            const __m512d uv = _mm512_add_pd(_mm512_mul_pd(m4, xs), c4);
            const __m256i t = _mm512_cvttpd_epi32(uv);             /* (u0, v0) of the four pixels */
            const __m256 f = _mm512_cvtpd_ps(_mm512_sub_pd(uv, _mm512_cvtepi32_pd(t)));
            const __m512 ff = _mm512_castps256_ps512(f);
            const __m512 fu = _mm512_permutexvar_ps(pick_u, ff), fv = _mm512_permutexvar_ps(pick_v, ff);
            const __m512 cu16 = _mm512_mask_blend_ps(0xcccc, _mm512_sub_ps(one16, fu), fu);
            int64_t to[4];
            _mm256_storeu_si256((__m256i *)(void *)to,
                                _mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(t, 32), iw4), _mm256_and_si256(t, lo32)));
            const float *p0 = base + (size_t)to[0] * 2, *p1 = base + (size_t)to[1] * 2;
            const float *p2 = base + (size_t)to[2] * 2, *p3 = base + (size_t)to[3] * 2;
            SW_TRACE_R(p0, 4 * sizeof(float));
            SW_TRACE_R(p0 + iw * 2, 4 * sizeof(float));
            SW_TRACE_R(p1, 4 * sizeof(float));
            SW_TRACE_R(p1 + iw * 2, 4 * sizeof(float));
            SW_TRACE_R(p2, 4 * sizeof(float));
            SW_TRACE_R(p2 + iw * 2, 4 * sizeof(float));
            SW_TRACE_R(p3, 4 * sizeof(float));
            SW_TRACE_R(p3 + iw * 2, 4 * sizeof(float));
            __m512 pp = _mm512_castps128_ps512(_mm_loadu_ps(p0));
            pp = _mm512_insertf32x4(pp, _mm_loadu_ps(p1), 1);
            pp = _mm512_insertf32x4(pp, _mm_loadu_ps(p2), 2);
            pp = _mm512_insertf32x4(pp, _mm_loadu_ps(p3), 3);
            __m512 qq = _mm512_castps128_ps512(_mm_loadu_ps(p0 + iw * 2));
            qq = _mm512_insertf32x4(qq, _mm_loadu_ps(p1 + iw * 2), 1);
            qq = _mm512_insertf32x4(qq, _mm_loadu_ps(p2 + iw * 2), 2);
            qq = _mm512_insertf32x4(qq, _mm_loadu_ps(p3 + iw * 2), 3);
            const __m512 P = _mm512_mul_ps(_mm512_mul_ps(cu16, _mm512_sub_ps(one16, fv)), pp);
            const __m512 Q = _mm512_mul_ps(_mm512_mul_ps(cu16, fv), qq);
            const __m512 S = _mm512_add_ps(_mm512_add_ps(P, _mm512_permute_ps(P, _MM_SHUFFLE(3, 2, 3, 2))),
                                           _mm512_add_ps(Q, _mm512_permute_ps(Q, _MM_SHUFFLE(3, 2, 3, 2))));
            const __m512 O = _mm512_min_ps(lim16, _mm512_permute_ps(S, _MM_SHUFFLE(1, 0, 0, 0)));
            float *o = out + 4 * (size_t)X;
            SW_TRACE_W(o, 16 * sizeof(float));
            _mm512_storeu_ps(o, O);
        }
    }
#endif
#if defined(__AVX__)
    {
        /* two pixels per step, one in each 128-bit half, each half the SSE
         * loop's pixel below */
        const __m256d m2 = _mm256_set_pd(iv, iu, iv, iu), c2 = _mm256_set_pd(cv, cu, cv, cu);
        const __m256 one8 = _mm256_set1_ps(1.0f);
        const __m256 lim8 = _mm256_broadcast_ps(&lim);
        const __m256i pick_u = _mm256_set_epi32(2, 2, 2, 2, 0, 0, 0, 0), pick_v = _mm256_set_epi32(3, 3, 3, 3, 1, 1, 1, 1);
        /* the pixels' X as doubles, stepped by 2 (exact), and their source
         * offsets 2 (v0 iw + u0) in 64-bit lanes (u0, v0 >= 0 here) */
        const __m256d two = _mm256_set1_pd(2.0);
        const __m128i iw2 = _mm_set1_epi64x((long long)iw), lo32 = _mm_set1_epi64x(0xffffffffll);
        __m256d xs = _mm256_set_pd(X + 1, X + 1, X, X);
        for (; X + 1 < x1; X += 2, xs = _mm256_add_pd(xs, two)) {
            const __m256d uv = _mm256_add_pd(_mm256_mul_pd(m2, xs), c2);
            const __m128i t = _mm256_cvttpd_epi32(uv);             /* (u0, v0, u0', v0') */
            const __m128 f = _mm256_cvtpd_ps(_mm256_sub_pd(uv, _mm256_cvtepi32_pd(t)));
#if defined(__AVX2__)
            const __m256 ff = _mm256_castps128_ps256(f);           /* lanes 4..7 unused */
            const __m256 fu = _mm256_permutevar8x32_ps(ff, pick_u), fv = _mm256_permutevar8x32_ps(ff, pick_v);
#else
            const __m256 ff = _mm256_insertf128_ps(_mm256_castps128_ps256(f), f, 1);
            const __m256 fu = _mm256_permutevar_ps(ff, pick_u), fv = _mm256_permutevar_ps(ff, pick_v);
#endif
            const __m256 cu8 = _mm256_blend_ps(_mm256_sub_ps(one8, fu), fu, 0xcc);
            const __m128i to = _mm_slli_epi64(_mm_add_epi64(_mm_mul_epu32(_mm_srli_epi64(t, 32), iw2), _mm_and_si128(t, lo32)), 1);
            const float *pa = base + (size_t)_mm_cvtsi128_si64(to), *pb = base + (size_t)_mm_extract_epi64(to, 1);
            SW_TRACE_R(pa, 4 * sizeof(float));
            SW_TRACE_R(pa + iw * 2, 4 * sizeof(float));
            SW_TRACE_R(pb, 4 * sizeof(float));
            SW_TRACE_R(pb + iw * 2, 4 * sizeof(float));
            const __m256 pp = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(pa)), _mm_loadu_ps(pb), 1);
            const __m256 qq = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(pa + iw * 2)),
                                                   _mm_loadu_ps(pb + iw * 2), 1);
            const __m256 P = _mm256_mul_ps(_mm256_mul_ps(cu8, _mm256_sub_ps(one8, fv)), pp);
            const __m256 Q = _mm256_mul_ps(_mm256_mul_ps(cu8, fv), qq);
            const __m256 S = _mm256_add_ps(_mm256_add_ps(P, _mm256_permute_ps(P, _MM_SHUFFLE(3, 2, 3, 2))),
                                           _mm256_add_ps(Q, _mm256_permute_ps(Q, _MM_SHUFFLE(3, 2, 3, 2))));
            const __m256 O = _mm256_min_ps(lim8, _mm256_permute_ps(S, _MM_SHUFFLE(1, 0, 0, 0)));
            float *o = out + 4 * (size_t)X;
            SW_TRACE_W(o, 8 * sizeof(float));
            _mm256_storeu_ps(o, O);
        }
    }
#endif
    const __m128d m = _mm_set_pd(iv, iu), c = _mm_set_pd(cv, cu);
    const __m128 one = _mm_set1_ps(1.0f), sel = _mm_castsi128_ps(_mm_set_epi32(-1, -1, 0, 0));
    for (; X < x1; X++) {
        const __m128d uv = _mm_add_pd(_mm_mul_pd(m, _mm_set1_pd((double)X)), c);
        const __m128i t = _mm_cvttpd_epi32(uv);               /* (u0, v0): u, v >= 0 here */
        const __m128 f = _mm_cvtpd_ps(_mm_sub_pd(uv, _mm_cvtepi32_pd(t)));   /* (fu, fv, 0, 0) */
        const int u0 = _mm_cvtsi128_si32(t), v0 = _mm_cvtsi128_si32(_mm_shuffle_epi32(t, 1));
        /* (1-fu, 1-fu, fu, fu) times (1-fv) for the first row, fv for the second */
        const __m128 fuv = _mm_shuffle_ps(f, f, _MM_SHUFFLE(0, 0, 0, 0));
        const __m128 cu4 = _mm_or_ps(_mm_and_ps(sel, fuv), _mm_andnot_ps(sel, _mm_sub_ps(one, fuv)));
        const __m128 fv4 = _mm_shuffle_ps(f, f, _MM_SHUFFLE(1, 1, 1, 1));
        const float *p = base + ((size_t)v0 * iw + (size_t)u0) * 2, *q = p + iw * 2;
        SW_TRACE_R(p, 4 * sizeof(float));
        SW_TRACE_R(q, 4 * sizeof(float));
        const __m128 P = _mm_mul_ps(_mm_mul_ps(cu4, _mm_sub_ps(one, fv4)), _mm_loadu_ps(p));
        const __m128 Q = _mm_mul_ps(_mm_mul_ps(cu4, fv4), _mm_loadu_ps(q));
        const __m128 S = _mm_add_ps(_mm_add_ps(P, _mm_movehl_ps(P, P)), _mm_add_ps(Q, _mm_movehl_ps(Q, Q)));
        /* S = (c, a, ., .): out = (c, c, c, min(a, 1)) */
        const __m128 O = _mm_min_ps(lim, _mm_shuffle_ps(S, S, _MM_SHUFFLE(1, 0, 0, 0)));
        float *o = out + 4 * (size_t)X;
        SW_TRACE_W(o, 4 * sizeof(float));
        _mm_storeu_ps(o, O);
    }
#else
    for (int X = x0; X < x1; X++) {
        const double u = iu * X + cu;
        const double v = iv * X + cv;
        const int u0 = (int)u, v0 = (int)v;
        const float fu = (float)(u - u0), fv = (float)(v - v0);
        const float w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
        const float *p = base + ((size_t)v0 * iw + (size_t)u0) * 2, *q = p + iw * 2;
        SW_TRACE_R(p, 4 * sizeof(float));
        SW_TRACE_R(q, 4 * sizeof(float));
        const float cc = (w00 * p[0] + w10 * p[2]) + (w01 * q[0] + w11 * q[2]);
        const float a = (w00 * p[1] + w10 * p[3]) + (w01 * q[1] + w11 * q[3]);
        float *o = out + 4 * (size_t)X;
        SW_TRACE_W(o, 4 * sizeof(float));
        o[0] = o[1] = o[2] = cc;
        o[3] = a > 1.0f ? 1.0f : a;
    }
#endif
}

/* Final pixels [xa, xb) of row Y: the interior through the tight loop (grey),
 * the edges through the pixel function. */
static void SW_WARP_ROW(const sw_renderer *r, sw_scratch *s, int Y, int xa, int xb, float *out)
{
    double cu, cv;
    sw_warp_row_terms(r->f.inv, Y, &cu, &cv);
    if (r->nch == 1) {
        int ia, ib;
        sw_warp_interior(r, xa, xb, cu, cv, &ia, &ib);
        for (int X = xa; X < ia; X++)
            SW_WARP_PIXEL(r, s, X, cu, cv, 1, out + 4 * (size_t)X);
        SW_WARP_GREY_INTERIOR(r, s, ia, ib, cu, cv, out);
        for (int X = ib; X < xb; X++)
            SW_WARP_PIXEL(r, s, X, cu, cv, 1, out + 4 * (size_t)X);
    } else
        for (int X = xa; X < xb; X++)
            SW_WARP_PIXEL(r, s, X, cu, cv, 3, out + 4 * (size_t)X);
}

static uint64_t SW_WARP_BAND_FN(sw_renderer *r, sw_scratch *s, int b0, int b1)
{
    const int W = r->opts.image_w;
    const double *inv = r->f.inv;
    uint64_t n = 0;
    if (b0 >= b1)
        return 0;
    double lo_v, hi_v;
    sw_warp_key_bounds(r, b0, b1, &lo_v, &hi_v);
    /* final rows that can hold a pixel of the keys */
    int ya, yb;
    sw_warp_key_rows(r, lo_v, hi_v, &ya, &yb);
    const int rb = b1 + 1 + sw_warp_snap_rows_of(r);
    /* a band at the footprint's edges takes zeros of the outside: not counted */
    const int edge = b0 == r->row_lo - 1, top = b1 == r->row_hi;
    for (int ys = ya, ye; ys < yb; ys = ye) {
        /* strips of 16 rows (as the rectangle warp), first the band's
         * interval of each row, then the strip in tiles of SW_WARP_TILE_W
         * columns, each with the non-zero columns of the band's rows (b0 ..
         * b1, read by its pixels) where the tile reaches them */
        ye = SW_MIN(yb, (ys / 16 + 1) * 16);
        int bx0[16], bx1[16], kx0[16], kx1[16], smin = W, smax = 0;
        for (int Y = ys; Y < ye; Y++) {
            double cu, cv;
            sw_warp_row_terms(inv, Y, &cu, &cv);
            int x0, x1;
            sw_warp_key_cols(r, cv, lo_v, hi_v, &x0, &x1);
            const int rise = inv[3] * (W - 1) + cv >= cv;
            int own = x0 < x1;
            if (!own && edge) {
                /* no pixel of the low edge's keys in this row (they are
                 * narrower than a pixel step): the band still takes the
                 * unit where the outside meets the next keys, which the
                 * clear and the next band leave to it (sw_warp_snap moves
                 * the low edge's boundary the other way) */
                int f0, f1;
                sw_warp_key_cols(r, cv, (double)(r->row_lo - 1), (double)r->row_hi, &f0, &f1);
                if (f0 < f1) {
                    x0 = x1 = rise ? f0 : f1;
                    own = 1;
                }
            }
            /* counted (kx): the moved ends, the exact ones at the edges */
            kx0[Y - ys] = x0;
            kx1[Y - ys] = x1;
            if (own) {
                const int kl = rise ? b0 : b1, kr = rise ? b1 : b0;
                const int s0 = sw_warp_snap(r, cv, x0, kl), s1 = sw_warp_snap(r, cv, x1, kr);
                const int lo_exact = rise ? edge : top, hi_exact = rise ? top : edge;
                kx0[Y - ys] = lo_exact ? x0 : s0;
                kx1[Y - ys] = hi_exact ? x1 : s1;
                x0 = s0;
                x1 = s1;
            }
            bx0[Y - ys] = x0;
            bx1[Y - ys] = x1;
            if (x0 < x1) {
                smin = SW_MIN(smin, x0);
                smax = SW_MAX(smax, x1);
            }
        }
        for (int cx = smin; cx < smax; cx += SW_WARP_TILE_W) {
            const int cx1 = SW_MIN(cx + SW_WARP_TILE_W, smax);
            int ulo, uhi;
            sw_warp_rect_cols(r, s, cx, ys, cx1, ye, b0, rb, &ulo, &uhi);
            for (int Y = ys; Y < ye; Y++) {
                const int x0 = SW_MAX(bx0[Y - ys], cx), x1 = SW_MIN(bx1[Y - ys], cx1);
                if (x0 >= x1)
                    continue;
                /* inside the band: pixels whose source is outside the
                 * intermediate image are zero, the others are sampled */
                int xa, xb;
                sw_warp_row_span(r, Y, ulo, uhi, &xa, &xb);
                xa = SW_MIN(SW_MAX(xa, x0), x1);
                xb = SW_MAX(SW_MIN(xb, x1), xa);
                float *out = r->final + (size_t)Y * (size_t)W * 4;
                memset(out + 4 * (size_t)x0, 0, (size_t)(xa - x0) * 4 * sizeof(float));
                if (xa > x0)
                    SW_TRACE_W(out + 4 * (size_t)x0, (size_t)(xa - x0) * 4 * sizeof(float));
                SW_WARP_ROW(r, s, Y, xa, xb, out);
                memset(out + 4 * (size_t)xb, 0, (size_t)(x1 - xb) * 4 * sizeof(float));
                if (x1 > xb)
                    SW_TRACE_W(out + 4 * (size_t)xb, (size_t)(x1 - xb) * 4 * sizeof(float));
                const int na = SW_MAX(xa, SW_MAX(x0, kx0[Y - ys])), nb = SW_MIN(xb, SW_MIN(x1, kx1[Y - ys]));
                const int nw = nb > na ? nb - na : 0;
                n += (uint64_t)nw;
                SW_WARP_WORK(nw);
            }
        }
    }
    return n;
}

#ifndef SW_WARP_CLEAR_FN
#define SW_WARP_CLEAR_FN SW_WCAT(SW_WARP_BAND_FN, _clear)
#endif

/* The pixels of final rows [y0, y1) outside the composited footprint (keys
 * row_lo - 2 and row_hi: v < row_lo - 1 or v >= row_hi), set to zero: with
 * the band warps of keys row_lo - 1 .. row_hi - 1 every pixel once.
 * Returns the number of pixels zeroed. */
static uint64_t SW_WARP_CLEAR_FN(sw_renderer *r, sw_scratch *s, int y0, int y1)
{
    (void)s;
    const int W = r->opts.image_w;
    uint64_t n = 0;
    for (int Y = y0; Y < y1; Y++) {
        double cu, cv;
        sw_warp_row_terms(r->f.inv, Y, &cu, &cv);
        int x0, x1;
        sw_warp_key_cols(r, cv, (double)(r->row_lo - 1), (double)r->row_hi, &x0, &x1);
        if (x0 >= x1) {
            x0 = x1 = W;
        } else {
            /* the band's line-aligned ends (sw_warp_snap) */
            const int rise = r->f.inv[3] * (W - 1) + cv >= cv;
            const int s0 = sw_warp_snap(r, cv, x0, rise ? r->row_lo - 1 : r->row_hi);
            const int s1 = sw_warp_snap(r, cv, x1, rise ? r->row_hi : r->row_lo - 1);
            x0 = s0;
            x1 = s1;
        }
        float *out = r->final + (size_t)Y * (size_t)W * 4;
        if (x0 > 0) {
            memset(out, 0, (size_t)x0 * 4 * sizeof(float));
            SW_TRACE_W(out, (size_t)x0 * 4 * sizeof(float));
        }
        if (x1 < W) {
            memset(out + 4 * (size_t)x1, 0, (size_t)(W - x1) * 4 * sizeof(float));
            SW_TRACE_W(out + 4 * (size_t)x1, (size_t)(W - x1) * 4 * sizeof(float));
        }
        n += (uint64_t)(x0 + (W - x1));
    }
    return n;
}

#define SW_WARP_STRIP SW_WCAT(SW_WARP_RECT_FN, _strip)

static uint64_t SW_WARP_STRIP(sw_renderer *r, sw_scratch *s, int x0, int y0, int x1, int y1)
{
    const int W = r->opts.image_w;
    uint64_t n = 0;
    int ulo, uhi;
    sw_warp_rect_cols(r, s, x0, y0, x1, y1, r->row_lo, r->row_hi, &ulo, &uhi);
    for (int Y = y0; Y < y1; Y++) {
        float *out = r->final + (size_t)Y * (size_t)W * 4;
        int xa, xb;
        sw_warp_row_span(r, Y, ulo, uhi, &xa, &xb);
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
        SW_WARP_WORK(xb - xa);
        memset(out + 4 * (size_t)xb, 0, (size_t)(x1 - xb) * 4 * sizeof(float));
        if (x1 > xb)
            SW_TRACE_W(out + 4 * (size_t)xb, (size_t)(x1 - xb) * 4 * sizeof(float));
    }
    return n;
}

/* In tiles of 16 final rows by SW_WARP_TILE_W columns: each reads a
 * narrower band of intermediate rows, so its non-zero columns
 * (sw_warp_cols) are tighter, and the intermediate pixels one tile row reads
 * are still in L1 for the next (a full-width final row crosses up to a few
 * hundred intermediate rows when the view is rotated: 128-wide tiles warp
 * 10-14% faster than full rows on mri-brain-256/512, 64 about the same, 256
 * and 16 slower). The pixels are the same whatever the traversal; the
 * band warp above takes its strips in the same tiles. */
static uint64_t SW_WARP_RECT_FN(sw_renderer *r, sw_scratch *s, int x0, int y0, int x1, int y1)
{
    uint64_t n = 0;
    for (int y = y0; y < y1; y += 16)
        for (int x = x0; x < x1; x += SW_WARP_TILE_W)
            n += SW_WARP_STRIP(r, s, x, y, SW_MIN(x + SW_WARP_TILE_W, x1), SW_MIN(y + 16, y1));
    return n;
}

#undef SW_WARP_PIXEL
#undef SW_WARP_STRIP
#undef SW_WARP_CLEAR_FN
#undef SW_WARP_GREY_INTERIOR
#undef SW_WARP_ROW
