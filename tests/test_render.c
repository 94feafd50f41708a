/* Tests for the serial renderer (kernels/sw_render, sw_view): view
 * conventions against VolPack's matrix, silhouettes without holes from the
 * six axis directions and oblique views, stability at principal-axis ties,
 * zero and tiny shear, degenerate volumes, empty and fully opaque volumes,
 * opacity bounds, work counters. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_test.h"

#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_render.h"

/* Options with a constant gradient ramp: opacity from the scalar alone, so
 * volumes without gradient (solid interiors, 1x1x1) are opaque. */
static void opts_flat(sw_render_opts *o, int size)
{
    sw_render_opts_default(o);
    o->image_w = o->image_h = size;
    o->grad_ramp.n = 1;
    o->grad_ramp.x[0] = 0;
    o->grad_ramp.y[0] = 1.0f;
}

typedef struct rig {
    sw_renderer r;
    sw_scratch s;
} rig;

static void rig_init_vol(rig *g, const sw_volume *vol, const sw_render_opts *o)
{
    sw_error err = { { 0 }, 0 };
    int rc = sw_renderer_init(&g->r, vol, o, &err);
    if (rc)
        fprintf(stderr, "renderer: %s\n", err.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(sw_scratch_init(&g->s, &g->r, &err), 0);
}

static void rig_init(rig *g, const char *dataset, const sw_render_opts *o)
{
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    int rc = sw_dataset_load(dataset, &vol, &err);
    if (rc)
        fprintf(stderr, "%s: %s\n", dataset, err.msg);
    assert_int_equal(rc, 0);
    rig_init_vol(g, &vol, o);
    sw_volume_free(&vol);
}

static void rig_free(rig *g)
{
    sw_scratch_free(&g->s);
    sw_renderer_free(&g->r);
}

static void render(rig *g, const char *view)
{
    sw_view v;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_view_parse(&v, view, &err), 0);
    int rc = sw_render_begin_frame(&g->r, &v, &err);
    if (rc)
        fprintf(stderr, "view %s: %s\n", view, err.msg);
    assert_int_equal(rc, 0);
    /* poison: every final pixel must be written */
    memset(g->r.final, 0xff, (size_t)g->r.opts.image_w * (size_t)g->r.opts.image_h * 4 * sizeof(float));
    sw_render_frame_serial(&g->r, &g->s);
}

static size_t npix(const rig *g)
{
    return (size_t)g->r.opts.image_w * (size_t)g->r.opts.image_h;
}

/* No NaN or Inf anywhere, colour >= 0, alpha in [0, 1 + 2^-20]: the slack
 * is float rounding of the warp's bilinear weights, which
 * test_alpha_at_most_one checks on its own (strictly). */
static void check_sane(const rig *g, const char *what)
{
    const float *p = g->r.final;
    for (size_t i = 0; i < npix(g); i++, p += 4) {
        for (int c = 0; c < 4; c++)
            if (!isfinite(p[c]) || p[c] < 0.0f) {
                fprintf(stderr, "%s: pixel %zu channel %d = %g\n", what, i, c, p[c]);
                fail();
            }
        if (p[3] > 1.0f + 0x1p-20f) {
            fprintf(stderr, "%s: pixel %zu alpha %.9g > 1\n", what, i, p[3]);
            fail();
        }
    }
}

static double alpha_total(const rig *g)
{
    double s = 0;
    for (size_t i = 0; i < npix(g); i++)
        s += g->r.final[4 * i + 3];
    return s;
}

/* ---- view conventions ---- */

static void test_volpack_matrix(void **state)
{
    (void)state;
    sw_view v;
    sw_error err;
    assert_int_equal(sw_view_parse(&v, "130,-15", &err), 0);
    const int dim[3] = { 128, 128, 84 };
    const double sp[3] = { 1, 1, 1 };
    sw_factor f;
    assert_int_equal(sw_factor_compute(&f, &v, dim, sp, 256, 256, &err), 0);
    /* vpGetMatrix(VP_SCREEN) for brainsmall at 256x256, view 130,-15 */
    static const double row0[4] = { -1.28558, 0, -1.53209, 274.625 };
    static const double row1[4] = { -0.396534, 1.93185, 0.332731, 15.7649 };
    /* the reference values have 6 significant digits (274.625 is
     * 274.6245..274.6255): 1e-4, or half a unit of the 6th digit */
    for (int a = 0; a < 4; a++) {
        double t0 = fmax(1e-4, 5e-6 * fabs(row0[a])), t1 = fmax(1e-4, 5e-6 * fabs(row1[a]));
        if (!(fabs(f.M[a] - row0[a]) <= t0) || !(fabs(f.M[4 + a] - row1[a]) <= t1))
            fprintf(stderr, "M column %d: %.9g %.9g, VolPack %g %g\n", a, f.M[a], f.M[4 + a],
                    row0[a], row1[a]);
        assert_true(fabs(f.M[a] - row0[a]) <= t0);
        assert_true(fabs(f.M[4 + a] - row1[a]) <= t1);
    }
    /* the warp composed with the shear maps voxel (i,j,k) where M does */
    for (int k = 0; k < f.nk; k += 20)
        for (int j = 0; j < f.nj; j += 30)
            for (int i = 0; i < f.ni; i += 30) {
                double u = i + f.si * k + f.ti, w = j + f.sj * k + f.tj;
                double X = f.warp[0] * u + f.warp[1] * w + f.warp[2];
                double Y = f.warp[3] * u + f.warp[4] * w + f.warp[5];
                double p[3];
                p[f.ia] = i;
                p[f.ja] = j;
                p[f.c] = k;
                assert_true(fabs(X - (f.M[0] * p[0] + f.M[1] * p[1] + f.M[2] * p[2] + f.M[3])) < 1e-6);
                assert_true(fabs(Y - (f.M[4] * p[0] + f.M[5] * p[1] + f.M[6] * p[2] + f.M[7])) < 1e-6);
            }
    /* axis views: zero shear, and each names its principal axis */
    static const char *const ax[] = { "+x", "-x", "+y", "-y", "+z", "-z" };
    for (int i = 0; i < 6; i++) {
        assert_int_equal(sw_view_parse(&v, ax[i], &err), 0);
        assert_int_equal(sw_factor_compute(&f, &v, dim, sp, 256, 256, &err), 0);
        assert_int_equal(f.c, i / 2);
        assert_true(fabs(f.si) < 1e-12 && fabs(f.sj) < 1e-12);
    }
}

/* ---- silhouettes ---- */

/* A 32^3 volume with an opaque cube of voxels [8, 23]^3 inside, so oblique
 * silhouettes stay inside the image. */
static void make_inner_cube(sw_volume *vol)
{
    sw_error err;
    const int dim[3] = { 32, 32, 32 };
    assert_int_equal(sw_volume_alloc(vol, dim, SW_VOX_U8, &err), 0);
    uint8_t *d = vol->data;
    for (int z = 8; z < 24; z++)
        for (int y = 8; y < 24; y++)
            for (int x = 8; x < 24; x++)
                d[x + 32 * (y + 32 * z)] = SW_GEN_ON;
    vol->range[0] = 0;
    vol->range[1] = 255;
    vol->grad_scale = 1;
    snprintf(vol->name, sizeof vol->name, "inner-cube");
    sw_volume_update_checksum(vol);
}

/* Convex hull (counter-clockwise in image coordinates) of the projected
 * corners of the voxel box [lo, hi]^3; returns the vertex count. */
static int hull_of_box(const sw_factor *f, double lo, double hi, double hx[8], double hy[8])
{
    double px[8], py[8];
    int m = 0;
    for (int c = 0; c < 8; c++) {
        double p[3] = { c & 1 ? hi : lo, c & 2 ? hi : lo, c & 4 ? hi : lo };
        double x = f->M[0] * p[0] + f->M[1] * p[1] + f->M[2] * p[2] + f->M[3];
        double y = f->M[4] * p[0] + f->M[5] * p[1] + f->M[6] * p[2] + f->M[7];
        int dup = 0;
        for (int q = 0; q < m; q++)   /* axis views project corners onto each other */
            dup |= fabs(px[q] - x) < 1e-6 && fabs(py[q] - y) < 1e-6;
        if (!dup) {
            px[m] = x;
            py[m] = y;
            m++;
        }
    }
    /* gift wrapping from the lowest-leftmost point */
    int start = 0;
    for (int c = 1; c < m; c++)
        if (px[c] < px[start] || (px[c] == px[start] && py[c] < py[start]))
            start = c;
    int n = 0, cur = start;
    do {
        hx[n] = px[cur];
        hy[n] = py[cur];
        n++;
        int next = (cur + 1) % m;
        for (int c = 0; c < m; c++) {
            double cr = (px[next] - px[cur]) * (py[c] - py[cur]) - (py[next] - py[cur]) * (px[c] - px[cur]);
            double d2n = (px[next] - px[cur]) * (px[next] - px[cur]) + (py[next] - py[cur]) * (py[next] - py[cur]);
            double d2c = (px[c] - px[cur]) * (px[c] - px[cur]) + (py[c] - py[cur]) * (py[c] - py[cur]);
            if (cr < -1e-9 || (fabs(cr) <= 1e-9 && d2c > d2n))
                next = c;
        }
        cur = next;
    } while (cur != start && n < m);
    return n;
}

/* Signed distance-like measure of (x, y) to the hull: the smallest signed
 * distance to the edge lines, positive inside. Inside it is the exact
 * distance to the boundary; outside, a point with value < -m is farther
 * than m from the hull. */
static double hull_dist(const double *hx, const double *hy, int n, double x, double y)
{
    double area2 = 0;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        area2 += hx[i] * hy[j] - hx[j] * hy[i];
    }
    double sign = area2 >= 0 ? 1 : -1, best = INFINITY;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ex = hx[j] - hx[i], ey = hy[j] - hy[i], len = hypot(ex, ey);
        if (len < 1e-12)
            continue;
        double d = sign * (ex * (y - hy[i]) - ey * (x - hx[i])) / len;
        best = fmin(best, d);
    }
    return best;
}

static double hull_area(const double *hx, const double *hy, int n)
{
    double a = 0;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        a += hx[i] * hy[j] - hx[j] * hy[i];
    }
    return fabs(a) / 2;
}

/* Smallest of (signed edge distance - per-edge reach) over the hull's
 * edges, for inside tests, and the largest shortfall outside: the reach of
 * edge e is 2 (|n.a| + |n.b|), where a, b are the image vectors of one voxel
 * step along the two in-slice axes and n is the edge's normal. Bilinear
 * resampling in a slice reaches one step along each in-slice axis, and the
 * warp's bilinear filter one intermediate pixel, which is again one step
 * along each: so a pixel with inside > 0 sees only opaque samples, and one
 * with outside > 0 sees none. */
static void hull_reach(const double *hx, const double *hy, int n, const sw_factor *f, double x,
                       double y, double *inside, double *outside)
{
    double area2 = 0;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        area2 += hx[i] * hy[j] - hx[j] * hy[i];
    }
    const double sign = area2 >= 0 ? 1 : -1;
    const double ax = f->M[f->ia], ay = f->M[4 + f->ia], bx = f->M[f->ja], by = f->M[4 + f->ja];
    *inside = INFINITY;
    *outside = -INFINITY;
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ex = hx[j] - hx[i], ey = hy[j] - hy[i], len = hypot(ex, ey);
        if (len < 1e-12)
            continue;
        double nx = sign * -ey / len, ny = sign * ex / len;   /* inward normal */
        double d = nx * (x - hx[i]) + ny * (y - hy[i]);
        double reach = 2.0 * (fabs(nx * ax + ny * ay) + fabs(nx * bx + ny * by));
        *inside = fmin(*inside, d - reach);
        *outside = fmax(*outside, -d - reach);
    }
}

/* The check: pixels (sampled at integer coordinates, as the warp does)
 * farther than the filters' reach inside the projected box of voxel centres
 * [8, 23] have alpha >= max ray opacity (no holes); pixels farther than
 * the reach outside it are exactly 0 (nothing smeared); the area of
 * alpha > 0.5 matches the projected area of the voxel cells [7.5, 23.5]^3
 * within 8% (measured 0.947..0.998: oblique edges blur inwards a little).
 * The margins are the filters' reach (hull_reach). */
static void check_silhouette(rig *g, const char *view, double *area_ratio)
{
    render(g, view);
    check_sane(g, view);
    const sw_factor *f = &g->r.f;
    double hx[8], hy[8], cx[8], cy[8];
    int n = hull_of_box(f, 8, 23, hx, hy);
    int nc = hull_of_box(f, 7.5, 23.5, cx, cy);
    assert_true(n >= 4 && nc >= 4);
    const int W = g->r.opts.image_w, H = g->r.opts.image_h;
    int inside = 0, holes = 0, smear = 0, over = 0;
    for (int Y = 0; Y < H; Y++)
        for (int X = 0; X < W; X++) {
            float a = g->r.final[4 * ((size_t)Y * W + X) + 3];
            double din, dout;
            hull_reach(hx, hy, n, f, X, Y, &din, &dout);
            if (din > 0) {
                inside++;
                if (!(a >= (float)g->r.opts.max_ray_opacity))
                    holes++;
            } else if (dout > 0 && a != 0.0f) {
                if (smear < 5)
                    fprintf(stderr, "view %s: pixel %d,%d %.2f px beyond reach has alpha %g\n", view, X, Y, dout, a);
                smear++;
            }
            over += a > 0.5f;
        }
    double area = hull_area(cx, cy, nc);
    *area_ratio = over / area;
    if (holes || smear || fabs(*area_ratio - 1) > 0.08)
        fprintf(stderr, "view %s: %d holes of %d inside, %d smeared, area %d vs %.1f\n", view,
                holes, inside, smear, over, area);
    assert_true(inside > 100);
    assert_int_equal(holes, 0);
    assert_int_equal(smear, 0);
    assert_true(fabs(*area_ratio - 1) <= 0.08);
}

static const char *const silhouette_views[] = {
    "+x", "-x", "+y", "-y", "+z", "-z", "0,0", "30,20", "130,-15", "45,45", "60,0", "0,60",
    "200,10", "45,0", "44.999999,0", "45.000001,0", "0.0001,0", "90,45", "-35,-50",
};

static void test_silhouettes(void **state)
{
    (void)state;
    sw_volume vol;
    make_inner_cube(&vol);
    rig g;
    sw_render_opts o;
    opts_flat(&o, 96);
    rig_init_vol(&g, &vol, &o);
    sw_volume_free(&vol);
    for (size_t i = 0; i < SW_ARRAY_LEN(silhouette_views); i++) {
        double ratio;
        check_silhouette(&g, silhouette_views[i], &ratio);
    }
    rig_free(&g);
}

/* A full solid-32 cube from the six axis directions fills the window:
 * every pixel more than one voxel (2 px) inside the projected voxel centres
 * is at the early-termination opacity, none is left out at the borders.
 * One voxel suffices here: with zero shear the slice offsets are integers,
 * so only the warp's filter (one voxel) reaches past the edge. */
static void test_axis_views_fill(void **state)
{
    (void)state;
    rig g;
    sw_render_opts o;
    opts_flat(&o, 64);
    rig_init(&g, "solid-32", &o);
    static const char *const ax[] = { "+x", "-x", "+y", "-y", "+z", "-z" };
    for (int i = 0; i < 6; i++) {
        render(&g, ax[i]);
        check_sane(&g, ax[i]);
        double hx[8], hy[8];
        int n = hull_of_box(&g.r.f, 0, 31, hx, hy);
        assert_int_equal(n, 4);
        int holes = 0, inside = 0;
        for (int Y = 0; Y < 64; Y++)
            for (int X = 0; X < 64; X++)
                if (hull_dist(hx, hy, n, X, Y) > 2.0) {
                    inside++;
                    holes += !(g.r.final[4 * ((size_t)Y * 64 + X) + 3] >= 0.95f);
                }
        if (holes)
            fprintf(stderr, "view %s: %d holes\n", ax[i], holes);
        assert_true(inside >= 56 * 56);
        assert_int_equal(holes, 0);
    }
    rig_free(&g);
}

/* ---- stability ---- */

static double image_psnr(const float *a, const float *b, int w, int h)
{
    sw_image ia = { w, h, (float *)a }, ib = { w, h, (float *)b };
    sw_image_diff d;
    sw_error err;
    assert_int_equal(sw_image_compare(&ia, &ib, 1.0 / 255, &d, &err), 0);
    return d.psnr_db;
}

static double max_alpha_diff(const float *a, const float *b, size_t n)
{
    double m = 0;
    for (size_t i = 3; i < n; i += 4)
        m = fmax(m, fabs((double)a[i] - b[i]));
    return m;
}

/* Views a hair apart on either side of a principal-axis tie (45 degrees
 * between z and x), exactly on it, and zero vs tiny shear: the images
 * differ by resampling only. Bounds: at the tie, no worse than a quarter of
 * the difference a 1 degree rotation makes (12 dB); for a 1e-4 degree
 * shear, alpha within 0.005 everywhere and, unshaded, colour PSNR >= 60 dB.
 * (Shaded, two-sided lighting flips normals perpendicular to the view at
 * any rotation, so shaded colour jumps at grazing normals by design.) */
static void test_ties_and_tiny_shear(void **state)
{
    (void)state;
    static const char *const views[] = { "44.999999,0", "45,0", "45.000001,0", "0,0", "0.0001,0",
                                         "20,0", "21,0", "-0.0001,0", "0,0.0001" };
    enum { NV = 9 };
    for (int shaded = 1; shaded >= 0; shaded--) {
        rig g;
        sw_render_opts o;
        sw_render_opts_default(&o);
        o.image_w = o.image_h = 128;
        o.shading = shaded;
        rig_init(&g, "mri-brain-128", &o);
        const size_t n = npix(&g) * 4;
        float *img[NV];
        for (int i = 0; i < NV; i++) {
            render(&g, views[i]);
            check_sane(&g, views[i]);
            assert_true(alpha_total(&g) > 100);
            img[i] = malloc(n * sizeof(float));
            assert_non_null(img[i]);
            memcpy(img[i], g.r.final, n * sizeof(float));
        }
        const int W = o.image_w, H = o.image_h;
        double one_degree = image_psnr(img[5], img[6], W, H);
        double tie_lo = image_psnr(img[0], img[1], W, H), tie_hi = image_psnr(img[1], img[2], W, H);
        double shear[3] = { image_psnr(img[3], img[4], W, H), image_psnr(img[3], img[7], W, H),
                            image_psnr(img[3], img[8], W, H) };
        double shear_a[3] = { max_alpha_diff(img[3], img[4], n), max_alpha_diff(img[3], img[7], n),
                              max_alpha_diff(img[3], img[8], n) };
        fprintf(stderr, "%s PSNR dB: 1 degree %.1f, tie -/0 %.1f, tie 0/+ %.1f, shear 1e-4 "
                "%.1f %.1f %.1f (alpha max diff %.4f %.4f %.4f)\n", shaded ? "shaded" : "unshaded",
                one_degree, tie_lo, tie_hi, shear[0], shear[1], shear[2], shear_a[0], shear_a[1],
                shear_a[2]);
        assert_true(tie_lo >= one_degree + 12.0);
        assert_true(tie_hi >= one_degree + 12.0);
        for (int i = 0; i < 3; i++) {
            assert_true(shear_a[i] <= 0.005);
            if (!shaded)
                assert_true(shear[i] >= 60.0);
        }
        for (int i = 0; i < NV; i++)
            free(img[i]);
        rig_free(&g);
    }
}

/* Degenerate shapes: 1x1x1, 1xNx1, Nx1x1, thin slabs, from every kind of
 * view; opaque classification so there is something to see. */
static void test_degenerate_volumes(void **state)
{
    (void)state;
    static const char *const sets[] = { "solid-1x1x1", "solid-1x16x1", "solid-16x1x1",
                                        "solid-1x1x16", "slab-64x64x1", "slab-64x64x8",
                                        "slab-48x3x2" };
    for (size_t d = 0; d < SW_ARRAY_LEN(sets); d++) {
        rig g;
        sw_render_opts o;
        opts_flat(&o, 48);
        rig_init(&g, sets[d], &o);
        for (size_t i = 0; i < SW_ARRAY_LEN(silhouette_views); i++) {
            char what[96];
            snprintf(what, sizeof what, "%s view %s", sets[d], silhouette_views[i]);
            render(&g, silhouette_views[i]);
            check_sane(&g, what);
        }
        /* seen face-on it covers something */
        render(&g, "0,0");
        assert_true(alpha_total(&g) > 0.25);
        rig_free(&g);
    }
}

/* Empty volume: all zero image, no work. */
static void test_empty(void **state)
{
    (void)state;
    rig g;
    sw_render_opts o;
    sw_render_opts_default(&o);
    o.image_w = o.image_h = 64;
    rig_init(&g, "empty-16", &o);
    for (size_t i = 0; i < SW_ARRAY_LEN(silhouette_views); i++) {
        render(&g, silhouette_views[i]);
        for (size_t j = 0; j < npix(&g) * 4; j++)
            assert_true(g.r.final[j] == 0.0f);
        sw_frame_stats st;
        sw_frame_stats_sum(&g.r, &st);
        assert_int_equal(st.runs + st.voxels + st.pixels + st.skipped, 0);
        assert_int_equal(g.r.row_hi - g.r.row_lo, 0);
    }
    rig_free(&g);
}

/* Every voxel opaque: alpha reaches the early-termination threshold inside
 * the silhouette, never above 1; the skip links jump over opaque pixels. */
static void test_fully_opaque(void **state)
{
    (void)state;
    rig g;
    sw_render_opts o;
    opts_flat(&o, 64);
    o.min_voxel_opacity = 0;
    /* every scalar, including 0, fully opaque */
    o.scalar_ramp.n = 1;
    o.scalar_ramp.x[0] = 0;
    o.scalar_ramp.y[0] = 1.0f;
    rig_init(&g, "solid-16", &o);
    for (size_t i = 0; i < SW_ARRAY_LEN(silhouette_views); i++) {
        const char *view = silhouette_views[i];
        render(&g, view);
        check_sane(&g, view);
        double hx[8], hy[8];
        int n = hull_of_box(&g.r.f, 0, 15, hx, hy);
        int inside = 0, low = 0;
        for (int Y = 0; Y < 64; Y++)
            for (int X = 0; X < 64; X++) {
                double din, dout;
                hull_reach(hx, hy, n, &g.r.f, X, Y, &din, &dout);
                if (din > 0) {
                    inside++;
                    low += !(g.r.final[4 * ((size_t)Y * 64 + X) + 3] >= (float)o.max_ray_opacity);
                }
            }
        if (low)
            fprintf(stderr, "view %s: %d of %d below max ray opacity\n", view, low, inside);
        assert_true(inside > 100);
        assert_int_equal(low, 0);
        sw_frame_stats st;
        sw_frame_stats_sum(&g.r, &st);
        /* after the first slice every pixel of the face is opaque: most of
         * the rest is skipped, not composited */
        assert_true(st.skipped > st.pixels);
    }
    rig_free(&g);
}

/* Opacity bounds over the real volumes and the checkerboard from all views;
 * work counters positive for the brain. */
static void test_real_volumes(void **state)
{
    (void)state;
    static const char *const sets[] = { "mri-brain-128", "checker-32", "phantom-ct-64" };
    for (size_t d = 0; d < SW_ARRAY_LEN(sets); d++) {
        rig g;
        sw_render_opts o;
        sw_render_opts_default(&o);
        o.image_w = o.image_h = 96;
        rig_init(&g, sets[d], &o);
        for (size_t i = 0; i < SW_ARRAY_LEN(silhouette_views); i++) {
            char what[96];
            snprintf(what, sizeof what, "%s view %s", sets[d], silhouette_views[i]);
            render(&g, silhouette_views[i]);
            check_sane(&g, what);
            assert_true(alpha_total(&g) > 10);
            sw_frame_stats st;
            sw_frame_stats_sum(&g.r, &st);
            assert_true(st.runs > 0 && st.voxels > 0 && st.pixels > 0);
            assert_int_equal(st.warp_pixels, 96 * 96);
            assert_true(g.r.row_lo < g.r.row_hi && g.r.row_hi <= g.r.f.ih);
        }
        rig_free(&g);
    }
}

/* Strict: no final alpha above 1.0f and no intermediate alpha above 1.0f,
 * on opaque volumes from oblique views (where the warp's weights are
 * fractional). */
/* The shade table from the renderer's decoded normals (eight entries at a
 * time) has the bits of the one-entry-at-a-time loop (normals decoded on
 * the way, as the ray caster calls it), for several rotations, with and
 * without specular, and a non-integer shininess (pow). */
static void test_shade_table_paths(void **state)
{
    (void)state;
    double *n = malloc(3 * SW_NORMAL_COUNT * sizeof *n);
    float *a = malloc(3 * SW_NORMAL_COUNT * sizeof *a), *b = malloc(3 * SW_NORMAL_COUNT * sizeof *b);
    assert_non_null(n);
    assert_non_null(a);
    assert_non_null(b);
    sw_normal_table(n);
    const char *views[] = { "130,-15", "0,0", "45,0", "-91.5,33", "+z" };
    for (int sp = 0; sp < 3; sp++)
        for (size_t vi = 0; vi < sizeof views / sizeof *views; vi++) {
            sw_render_opts o;
            sw_render_opts_default(&o);
            o.specular = sp != 0;
            if (sp == 2)
                o.shininess = 7.5;
            sw_view v;
            sw_error e;
            assert_int_equal(sw_view_parse(&v, views[vi], &e), 0);
            sw_shade_table(&o, v.rot, n, a);
            sw_shade_table(&o, v.rot, NULL, b);
            assert_memory_equal(a, b, 3 * SW_NORMAL_COUNT * sizeof *a);
            /* a grey scene's table: channel 0 alone, both paths, the same bits */
            for (int path = 0; path < 2; path++) {
                sw_shade_table_ch(&o, v.rot, path ? NULL : n, 1, b);
                int same = 1;
                for (int q = 0; q < SW_NORMAL_COUNT; q++)
                    same &= memcmp(&b[q], &a[3 * q], sizeof *b) == 0;
                assert_true(same);
            }
            int lit = 0;
            for (int q = 0; q < 3 * SW_NORMAL_COUNT; q++)
                lit += a[q] > (float)o.ambient[q % 3];
            assert_true(lit > SW_NORMAL_COUNT);    /* a real table: most entries lit */
        }
    free(n);
    free(a);
    free(b);
}

/* ---- the merge gap of the encoding (sw_rle.h) ---- */

/* Voxel i of scanline `scan` as stored (zeros where transparent), through
 * its stored runs. */
static void scan_unpack(const sw_rle_axis *a, size_t scan, uint8_t *out)
{
    const int vb = a->vbytes;
    memset(out, 0, (size_t)a->ni * (size_t)vb);
    const uint8_t *vox = a->vox + (size_t)a->vox_off[scan] * (size_t)vb;
    for (uint32_t r = a->run_off[scan]; r < a->run_off[scan + 1]; r++) {
        const int start = a->runs[2 * r], len = a->runs[2 * r + 1];
        memcpy(out + (size_t)start * (size_t)vb, vox, (size_t)len * (size_t)vb);
        vox += (size_t)len * (size_t)vb;
        for (int q = 0; q < SW_RLE_RUN_PAD * vb; q++)   /* the run's pad (sw_rle.h): zeros */
            assert_int_equal(vox[q], 0);
        vox += (size_t)SW_RLE_RUN_PAD * (size_t)vb;
    }
    assert_true(vox == a->vox + (size_t)a->vox_off[scan + 1] * (size_t)vb);
}

/* Encodes each volume with merge gap 1 (non-transparent voxels only), 16,
 * one past the scanline length (one run a scanline), 16 with the merge run
 * and the renderer's per-axis choice: every scanline unpacks to the same
 * voxels; with gap g the stored runs begin and end on non-transparent
 * voxels, are at least g apart (min(g, 8) with the merge run, where gaps of
 * 8 or more follow short runs only), and hold no transparent stretch of g
 * or more; an axis stores at most g times its non-transparent voxels; the
 * per-axis choice takes the merge run exactly where merge gap 16 stores
 * more than SW_RLE_SPARSE_PCT percent of the voxels, merge gap 12 where it
 * stores more than SW_RLE_SHORT_PCT (and at most the former); the gap-1
 * encoding's scanlines hold the classified volume's voxels along each axis
 * (the strided axes' slices are read gathered, sw_rle.c); and the
 * encodings' images are the same bits (grey shaded, RGB, unshaded). */
static void test_rle_layouts(void **state)
{
    (void)state;
    static const char *const sets[] = { "mri-brain-128", "phantom-ct-128", "checker-24", "slab-20", "voxel-9",
                                        "shell-32" };
    /* merge gap 1, 16 (every gap below merged), one run a scanline, the
     * merge run (gaps of 8 or more merged after long runs only) on every
     * axis, and the renderer's layout (the merge run on the axes where
     * merge gap 16 stores more zeros than voxels: shell-32's three, 2.2
     * times its voxels; merge gap 12 where it stores more than 1.5 times:
     * checker-24's, 1.76) */
    const int gaps[] = { 1, SW_RLE_MERGE_GAP, 1 << 16, SW_RLE_MERGE_GAP, SW_RLE_MERGE_GAP };
    const int mruns[] = { 0, 0, 0, SW_RLE_MERGE_RUN, SW_RLE_MERGE_AXIS };
    enum { NENC = 5 };
    for (size_t d = 0; d < SW_ARRAY_LEN(sets); d++) {
        sw_volume vol;
        sw_error err = { { 0 }, 0 };
        assert_int_equal(sw_dataset_load(sets[d], &vol, &err), 0);
        for (int scene = 0; scene < 3; scene++) {
            sw_render_opts o;
            sw_render_opts_default(&o);
            o.image_w = o.image_h = 96;
            o.rgb = scene == 1;
            o.shading = scene != 2;
            const int op = o.shading ? SW_VOX_SHADED_OPACITY : SW_VOX_SCALAR_OPACITY;
            sw_voxel *cls = sw_classify_volume(&vol, &o, &err);
            assert_non_null(cls);
            float *img[NENC] = { NULL, NULL, NULL, NULL, NULL };
            sw_rle_volume enc[NENC];
            for (int f = 0; f < NENC; f++) {
                rig g;
                rig_init_vol(&g, &vol, &o);
                sw_rle_free(&g.r.rle);
                assert_int_equal(sw_rle_build(&g.r.rle, cls, vol.dim, vol.spacing, o.shading, gaps[f], mruns[f], &err),
                                 0);
                render(&g, "130,-15");
                img[f] = malloc(npix(&g) * 4 * sizeof(float));
                assert_non_null(img[f]);
                memcpy(img[f], g.r.final, npix(&g) * 4 * sizeof(float));
                enc[f] = g.r.rle;
                memset(&g.r.rle, 0, sizeof g.r.rle);   /* kept for the comparison below */
                rig_free(&g);
            }
            for (int c = 0; c < 3; c++) {
                const sw_rle_axis *sp = &enc[0].axis[c];
                const size_t nscan = (size_t)sp->nj * (size_t)sp->nk;
                uint8_t *u0 = malloc((size_t)sp->ni * 3), *u1 = malloc((size_t)sp->ni * 3);
                assert_non_null(u0);
                assert_non_null(u1);
                assert_int_equal(sp->nstored, sp->nvox);
                assert_int_equal(sp->nruns, sp->nvruns);
                /* every scanline of the all-sparse encoding holds the dense
                 * classification's voxels (i, j, k) of its axis: the slices of
                 * the strided axes are read gathered, in blocks (sw_rle.c) */
                const int ia = sw_axis_i(c), ja = sw_axis_j(c);
                const size_t st[3] = { 1, (size_t)vol.dim[0], (size_t)vol.dim[0] * (size_t)vol.dim[1] };
                for (size_t s = 0; s < nscan; s++) {
                    const size_t j = s % (size_t)sp->nj, k = s / (size_t)sp->nj;
                    scan_unpack(sp, s, u0);
                    for (int i = 0; i < sp->ni; i++) {
                        const sw_voxel *v = &cls[(size_t)i * st[ia] + j * st[ja] + k * st[c]];
                        const uint8_t *u = u0 + (size_t)i * (size_t)sp->vbytes;
                        const int ok = o.shading ? u[SW_VOX_SHADED_OPACITY] == v->opacity &&
                                                       (v->opacity == 0 ? u[0] == 0 && u[1] == 0
                                                                        : u[0] == (v->normal & 0xff) && u[1] == v->normal >> 8)
                                                 : u[SW_VOX_SCALAR_OPACITY] == v->opacity &&
                                                       u[SW_VOX_SCALAR_SCALAR] == (v->opacity ? v->scalar : 0);
                        if (!ok) {
                            fprintf(stderr, "%s scene %d axis %d scanline %zu voxel %d: not the classified voxel\n",
                                    sets[d], scene, c, s, i);
                            fail();
                        }
                    }
                }
                for (int f = 0; f < NENC; f++) {
                    const sw_rle_axis *a = &enc[f].axis[c];
                    const int vb = a->vbytes;
                    /* the per-axis choice from merge gap 16's stored voxels:
                     * the merge run above 200% of the voxels, merge gap 12
                     * above 150% */
                    const sw_rle_axis *all = &enc[1].axis[c];
                    int gap = gaps[f], mrun = mruns[f];
                    if (mruns[f] == SW_RLE_MERGE_AXIS) {
                        mrun = 100 * all->nstored > SW_RLE_SPARSE_PCT * all->nvox ? SW_RLE_MERGE_RUN : 0;
                        if (!mrun && 100 * all->nstored > SW_RLE_SHORT_PCT * all->nvox)
                            gap = SW_RLE_MERGE_GAP_SHORT;
                        if (scene == 0) {   /* shell-32: 2.2 times; checker-24: 1.76 times */
                            assert_int_equal(a->merge_run, d == 5 ? SW_RLE_MERGE_RUN : 0);
                            assert_int_equal(a->merge_gap, d == 2 ? SW_RLE_MERGE_GAP_SHORT : SW_RLE_MERGE_GAP);
                        }
                    }
                    /* stored runs at least this far apart */
                    const int apart = mrun ? SW_MIN(gap, SW_RLE_MERGE_WINDOW) : gap;
                    assert_int_equal(a->merge_gap, gap);
                    assert_int_equal(a->merge_run, mrun);
                    assert_int_equal(a->nvox, sp->nvox);
                    assert_int_equal(a->nvruns, sp->nvruns);
                    assert_true(a->nstored <= (uint64_t)gap * a->nvox);
                    uint64_t nonempty = 0;
                    for (size_t s = 0; s < nscan; s++) {
                        scan_unpack(sp, s, u0);
                        scan_unpack(a, s, u1);
                        if (memcmp(u0, u1, (size_t)a->ni * (size_t)vb) != 0) {
                            fprintf(stderr, "%s scene %d axis %d scanline %zu: merge gap %d unpacks differently\n",
                                    sets[d], scene, c, s, gap);
                            fail();
                        }
                        const uint32_t r0 = a->run_off[s], r1 = a->run_off[s + 1];
                        nonempty += r1 > r0;
                        if (r1 > r0) {
                            /* every merge gap stores from the scanline's first
                             * non-transparent voxel to its last, as merge gap 1 */
                            const uint32_t q0 = sp->run_off[s], q1 = sp->run_off[s + 1];
                            assert_true(q1 > q0);
                            assert_int_equal(a->runs[2 * r0], sp->runs[2 * q0]);
                            assert_int_equal(a->runs[2 * (r1 - 1)] + a->runs[2 * (r1 - 1) + 1],
                                             sp->runs[2 * (q1 - 1)] + sp->runs[2 * (q1 - 1) + 1]);
                        }
                        for (uint32_t r = r0; r < r1; r++) {
                            const int start = a->runs[2 * r], end = start + a->runs[2 * r + 1];
                            assert_true(end > start);
                            assert_true(u1[(size_t)start * vb + op] != 0 && u1[(size_t)(end - 1) * vb + op] != 0);
                            if (r > r0) {
                                const int pend = a->runs[2 * (r - 1)] + a->runs[2 * (r - 1) + 1];
                                assert_true(start - pend >= apart);
                                /* a gap of 8 or more kept only after a short run */
                                if (mrun && start - pend < gap)
                                    assert_true(a->runs[2 * (r - 1) + 1] < mrun);
                            }
                            for (int i = start, z = 0; i < end; i++) {
                                z = u1[(size_t)i * vb + op] ? 0 : z + 1;
                                assert_true(z < gap);
                            }
                        }
                    }
                    if (f == 2)   /* one run a scanline */
                        assert_int_equal(a->nruns, nonempty);
                }
                free(u0);
                free(u1);
            }
            if (scene == 0 && d < 2) {
                /* the MRI head and the CT phantom in the renderer's layout:
                 * the runs a pair walks cut to a fraction of the
                 * non-transparent ones (MRI: most gaps are short), for a
                 * small share of zeros (the phantom's hollow scanlines: a
                 * fifth of what one run a scanline stores); the merge run
                 * only keeps gaps that merge gap 16 merges (never more zeros,
                 * never fewer runs) */
                const sw_rle_axis *a = &enc[3].axis[2], *one = &enc[2].axis[2], *all = &enc[1].axis[2];
                assert_true(enc[4].axis[2].nruns == all->nruns && enc[4].axis[2].nstored == all->nstored);
                fprintf(stderr, "%s axis z, merge gap %d run %d: %llu runs stored of %llu (every gap below %d merged: "
                        "%llu; one a scanline: %llu), voxels %.3f x (%.3f x; %.3f x)\n", sets[d], SW_RLE_MERGE_GAP,
                        SW_RLE_MERGE_RUN, (unsigned long long)a->nruns, (unsigned long long)a->nvruns,
                        SW_RLE_MERGE_GAP, (unsigned long long)all->nruns, (unsigned long long)one->nruns,
                        (double)a->nstored / (double)a->nvox, (double)all->nstored / (double)all->nvox,
                        (double)one->nstored / (double)one->nvox);
                assert_true(a->nstored <= all->nstored && a->nruns >= all->nruns);
                assert_true(a->nstored < 2 * a->nvox);
                if (d == 0)
                    assert_true(a->nruns * 2 < a->nvruns);
                else
                    assert_true(a->nstored * 5 < one->nstored);
            }
            for (int f = 1; f < NENC; f++)
                if (memcmp(img[0], img[f], 96 * 96 * 4 * sizeof(float)) != 0) {
                    fprintf(stderr, "%s scene %d: merge gap %d run %d renders different bits than merge gap 1\n",
                            sets[d], scene, gaps[f], mruns[f]);
                    fail();
                }
            for (int f = 0; f < NENC; f++) {
                /* the byte count (the matrix's bandwidth bound) holds every
                 * run's voxels and pads and the pair intervals */
                size_t sum = 0;
                for (int c = 0; c < 3; c++) {
                    const sw_rle_axis *a = &enc[f].axis[c];
                    const size_t b = sw_rle_axis_bytes(a);
                    assert_true(b >= (a->nstored + a->nruns * SW_RLE_RUN_PAD) * (size_t)a->vbytes + a->nruns * 4 +
                                         a->npairs * 4);
                    sum += b;
                }
                assert_int_equal(sum, sw_rle_bytes(&enc[f]));
                sw_rle_free(&enc[f]);
                free(img[f]);
            }
            sw_free(cls);
        }
        sw_volume_free(&vol);
    }
}

static void test_alpha_at_most_one(void **state)
{
    (void)state;
    static const char *const sets[] = { "solid-16", "mri-brain-128" };
    int bad_final = 0, bad_inter = 0;
    float worst = 0;
    for (size_t d = 0; d < SW_ARRAY_LEN(sets); d++) {
        rig g;
        sw_render_opts o;
        if (d == 0)
            opts_flat(&o, 64);
        else
            sw_render_opts_default(&o);
        o.image_w = o.image_h = 64;
        rig_init(&g, sets[d], &o);
        for (size_t i = 0; i < SW_ARRAY_LEN(silhouette_views); i++) {
            render(&g, silhouette_views[i]);
            const sw_renderer *r = &g.r;
            for (size_t p = 0; p < npix(&g); p++)
                if (r->final[4 * p + 3] > 1.0f) {
                    bad_final++;
                    worst = fmaxf(worst, r->final[4 * p + 3]);
                }
            for (int v = r->row_lo; v < r->row_hi; v++)
                for (int u = 0; u < r->f.iw; u++) {
                    const float *px = r->inter + ((size_t)v * r->f.iw + u) * r->pstride;
                    bad_inter += px[r->pstride - 1] > 1.0f;
                }
        }
        rig_free(&g);
    }
    if (bad_final || bad_inter)
        fprintf(stderr, "alpha > 1: %d final pixels (largest %.9g), %d intermediate pixels\n",
                bad_final, worst, bad_inter);
    assert_int_equal(bad_inter, 0);
    assert_int_equal(bad_final, 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_volpack_matrix),
    cmocka_unit_test(test_silhouettes),
    cmocka_unit_test(test_axis_views_fill),
    cmocka_unit_test(test_ties_and_tiny_shear),
    cmocka_unit_test(test_degenerate_volumes),
    cmocka_unit_test(test_empty),
    cmocka_unit_test(test_fully_opaque),
    cmocka_unit_test(test_real_volumes),
    cmocka_unit_test(test_alpha_at_most_one),
    cmocka_unit_test(test_shade_table_paths),
    cmocka_unit_test(test_rle_layouts),
};

SW_TEST_MAIN("render", tests)
