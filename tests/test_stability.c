/* Numerical stability: long float accumulations, principal-axis ties and
 * flips, bilinear weights at the edges of [0, 1), partitions of extreme
 * profiles, non-finite input volumes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_test.h"

#include "sw_dataset.h"
#include "sw_raycast.h"
#include "sw_render.h"
#include "sw_variants.h"

/* A thin long volume of one value along z, seen down z with one pixel per
 * voxel column: every ray crosses all `nz` slices. Opacity = q / 255 per
 * voxel (stored opacity is 8-bit, so 1/255 = 0.0039 is the most
 * transparent non-zero voxel there is). */
static void long_volume(sw_volume *vol, int nz)
{
    sw_error err = { { 0 }, 0 };
    const int dim[3] = { 8, 8, nz };
    assert_int_equal(sw_volume_alloc(vol, dim, SW_VOX_U8, &err), 0);
    memset(vol->data, 255, (size_t)8 * 8 * (size_t)nz);
    vol->range[0] = 0;
    vol->range[1] = 255;
    vol->grad_scale = 1;
    vol->spacing[2] = 8.0 / nz;   /* extent 8 along every axis */
}

static void flat_opts(sw_render_opts *ro, int q)
{
    sw_render_opts_default(ro);
    ro->scalar_ramp.n = 2;
    ro->scalar_ramp.x[0] = 0;
    ro->scalar_ramp.y[0] = 0;
    ro->scalar_ramp.x[1] = 255;
    ro->scalar_ramp.y[1] = (float)q / 255.0f;
    ro->grad_ramp.n = 1;
    ro->grad_ramp.x[0] = 0;
    ro->grad_ramp.y[0] = 1;
    ro->shading = 0;
    ro->depth_cue = 0;
    ro->min_voxel_opacity = 0;
    ro->max_ray_opacity = 1.0;
    ro->image_w = ro->image_h = 8;
}

static void check_image_sane(const float *img, size_t npx)
{
    for (size_t i = 0; i < 4 * npx; i++) {
        assert_false(isnan(img[i]));
        assert_true(img[i] >= 0.0f);
        assert_true(img[i] <= 1.0f);
    }
    for (size_t i = 0; i < npx; i++)   /* premultiplied: colour never above alpha (colour 1) */
        assert_true(img[4 * i] <= img[4 * i + 3] + 1e-6f);
}

/* Bound for float accumulation of A += (1 - A) a over n slices: each step
 * rounds twice (relative 2^-24 each), and the error of 1 - A propagates
 * with factor (1 - a) < 1, so |A_float - A| <= 2 n 2^-24 (~1.4e-4 at
 * n = 1200); we assert 2e-4. */
static void run_long(int q, int nz, double *sw_alpha, double *rc_alpha)
{
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    long_volume(&vol, nz);
    sw_render_opts ro;
    flat_opts(&ro, q);
    sw_renderer r;
    sw_scratch s;
    assert_int_equal(sw_renderer_init(&r, &vol, &ro, &err), 0);
    assert_int_equal(sw_scratch_init(&s, &r, &err), 0);
    sw_view view;
    sw_view_identity(&view);
    assert_int_equal(sw_render_begin_frame(&r, &view, &err), 0);
    sw_render_frame_serial(&r, &s);
    check_image_sane(r.final, 64);
    *sw_alpha = r.final[(4 * 8 + 4) * 4 + 3];
    assert_true(r.final[(4 * 8 + 4) * 4] == r.final[(4 * 8 + 4) * 4 + 3]);   /* colour 1: C = A */
    sw_raycast rc;
    float img[64 * 4];
    assert_int_equal(sw_raycast_init(&rc, &vol, &ro, &err), 0);
    assert_int_equal(sw_raycast_render(&rc, &view, 1.0, img, &err), 0);
    check_image_sane(img, 64);
    *rc_alpha = img[(4 * 8 + 4) * 4 + 3];
    sw_raycast_free(&rc);
    sw_scratch_free(&s);
    sw_renderer_free(&r);
    sw_volume_free(&vol);
}

static void test_transparent_accumulation(void **state)
{
    (void)state;
    const int n = 1200;
    double a_sw, a_rc;
    run_long(1, n, &a_sw, &a_rc);
    const double exact = 1.0 - pow(1.0 - 1.0 / 255.0, n);   /* 0.99109 */
    if (fabs(a_sw - exact) > 2e-4)
        fail_msg("float accumulation over %d slices: %.8f vs exact %.8f (bound 2e-4)", n, a_sw, exact);
    assert_true(fabs(a_rc - exact) < 1e-6);   /* double reference, rounded to float */
}

static void test_opaque_accumulation(void **state)
{
    (void)state;
    double a_sw, a_rc;
    run_long(254, 1200, &a_sw, &a_rc);
    assert_true(a_sw <= 1.0 && a_sw > 1.0 - 1e-6);
    assert_true(a_rc <= 1.0 && a_rc > 1.0 - 1e-6);
    run_long(255, 1200, &a_sw, &a_rc);
    assert_true(a_sw == 1.0);
    assert_true(a_rc == 1.0);
}

/* Renders view "Y,X" of a small phantom; checks the image and returns it. */
static void render_view(sw_renderer *r, sw_scratch *s, double y, double x, float *out)
{
    sw_error err = { { 0 }, 0 };
    sw_view v;
    sw_view_identity(&v);
    sw_view_rotate(&v, 1, y);
    sw_view_rotate(&v, 0, x);
    assert_int_equal(sw_render_begin_frame(r, &v, &err), 0);
    /* slice weights: sum 1, each in [0, 1] */
    for (int k = 0; k < r->f.nk; k++) {
        const float *w = r->slice_w + 4 * k;
        double sum = 0;
        for (int i = 0; i < 4; i++) {
            assert_true(w[i] >= 0.0f && w[i] <= 1.0f);
            sum += w[i];
        }
        assert_true(fabs(sum - 1.0) < 1e-6);
        assert_true(r->slice_ix[k] >= 0 && r->slice_iy[k] >= 0);
        assert_true(r->slice_ix[k] + r->f.ni < r->f.iw && r->slice_iy[k] + r->f.nj < r->f.ih);
    }
    sw_render_frame_serial(r, s);
    const size_t n = (size_t)r->opts.image_w * (size_t)r->opts.image_h;
    for (size_t i = 0; i < 4 * n; i++) {
        assert_false(isnan(r->final[i]));
        assert_true(r->final[i] >= 0.0f);
    }
    /* the warp's bilinear weights are float: sum 1 within 2 ulp, so a
     * pixel between opaque ones may read 1 + 2^-23 (see the report) */
    for (size_t i = 0; i < n; i++)
        if (!(r->final[4 * i + 3] <= 1.0f + 2.5e-7f))
            fail_msg("view (%g,%g): final alpha %.9g at pixel %zu", y, x, r->final[4 * i + 3], i);
    memcpy(out, r->final, 4 * n * sizeof(float));
}

static double rmse(const float *a, const float *b, size_t npx)
{
    double s = 0;
    for (size_t i = 0; i < 4 * npx; i++)
        s += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
    return sqrt(s / (4.0 * (double)npx));
}

static size_t coverage(const float *a, size_t npx)
{
    size_t c = 0;
    for (size_t i = 0; i < npx; i++)
        c += a[4 * i + 3] > 0.01f;
    return c;
}

/* 45 degrees exactly (x and z tie for the principal axis), 45 +- 1e-6
 * (either side of the flip), the cube diagonal (three-way tie), axis
 * aligned and a shear too small to move any slice by a pixel: no NaN, and
 * neighbouring views give neighbouring images (no seams or holes). The
 * bound: an axis flip swaps which slices are resampled; the two images
 * may differ by up to twice shear-warp's own RMSE against the ray caster
 * (0.005 at least), and coverage by < 3%. */
static void test_view_ties(void **state)
{
    (void)state;
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    const int dim[3] = { 32, 32, 32 };
    assert_int_equal(sw_gen_phantom(&vol, dim, &err), 0);
    sw_render_opts ro;
    sw_render_opts_default(&ro);
    ro.image_w = ro.image_h = 64;
    sw_renderer r;
    sw_scratch s;
    assert_int_equal(sw_renderer_init(&r, &vol, &ro, &err), 0);
    assert_int_equal(sw_scratch_init(&s, &r, &err), 0);
    const size_t npx = 64 * 64;
    float *a = malloc(4 * npx * sizeof *a), *b = malloc(4 * npx * sizeof *b), *ref = malloc(4 * npx * sizeof *ref);
    sw_render_opts rro = ro;
    rro.min_voxel_opacity = 0;
    sw_raycast rc;
    assert_int_equal(sw_raycast_init(&rc, &vol, &rro, &err), 0);
    double worst = 0;
    const double diag = atan(1.0 / sqrt(2.0)) * 180.0 / M_PI;
    const double groups[][3][2] = {
        { { 45 - 1e-6, 0 }, { 45, 0 }, { 45 + 1e-6, 0 } },
        { { 45 - 1e-6, 45 }, { 45, 45 }, { 45 + 1e-6, 45 } },
        { { 45, -diag + 1e-6 }, { 45, -diag }, { 45, -diag - 1e-6 } },
        { { -1e-6, 0 }, { 0, 0 }, { 1e-6, 0 } },
        { { 1e-9, 1e-9 }, { 0, 0 }, { -1e-9, 1e-9 } },
        { { 90 - 1e-6, 0 }, { 90, 0 }, { 90 + 1e-6, 0 } },
    };
    int flips = 0;
    for (size_t g = 0; g < SW_ARRAY_LEN(groups); g++) {
        render_view(&r, &s, groups[g][0][0], groups[g][0][1], a);
        int c0 = r.f.c;
        for (int k = 1; k < 3; k++) {
            render_view(&r, &s, groups[g][k][0], groups[g][k][1], b);
            flips += r.f.c != c0;
            double e = rmse(a, b, npx);
            double ca = (double)coverage(a, npx), cb = (double)coverage(b, npx);
            /* bound: twice shear-warp's own error against the ray caster at
             * this view (a flip trades one approximation for another; a seam
             * or hole would cost far more), at least 0.005 */
            double bound = 0.005;
            if (r.f.c != c0 || e > bound) {
                sw_view v;
                sw_view_identity(&v);
                sw_view_rotate(&v, 1, groups[g][k][0]);
                sw_view_rotate(&v, 0, groups[g][k][1]);
                assert_int_equal(sw_raycast_render(&rc, &v, 0.25, ref, &err), 0);
                bound = fmax(bound, 2.0 * fmax(rmse(a, ref, npx), rmse(b, ref, npx)));
            }
            if (!(e <= bound) || fabs(ca - cb) > 0.03 * fmax(ca, 1))
                fail_msg("views (%g,%g) -> (%g,%g): RMSE %g (bound %g), coverage %g -> %g", groups[g][k - 1][0],
                         groups[g][k - 1][1], groups[g][k][0], groups[g][k][1], e, bound, ca, cb);
            worst = fmax(worst, e);
            memcpy(a, b, 4 * npx * sizeof *a);
        }
    }
    assert_true(flips >= 1);   /* the ties really do switch the principal axis */
    printf("view ties: %d principal-axis flips, largest neighbour RMSE %g\n", flips, worst);
    sw_raycast_free(&rc);
    free(ref);
    /* a shear so small no slice moves: identical to the axis-aligned image */
    render_view(&r, &s, 0, 0, a);
    render_view(&r, &s, 1e-9, 0, b);
    assert_true(rmse(a, b, npx) < 1e-6);
    free(a);
    free(b);
    sw_scratch_free(&s);
    sw_renderer_free(&r);
    sw_volume_free(&vol);
}

/* sw_factor_slice_offset at fractions next to 0 and 1, and -0.0. */
static void test_slice_offset_edges(void **state)
{
    (void)state;
    static const double fr[] = { 0.0, -0.0, 0.9999999, 0.99999999, 0.999999999999, 1e-300, 1.0 - 1e-16,
                                 0.5, 1e-7, 3.0 - 1e-9, 2.0 };
    for (size_t i = 0; i < SW_ARRAY_LEN(fr); i++)
        for (int k = 0; k < 3; k++) {
            sw_factor f;
            memset(&f, 0, sizeof f);
            f.si = k == 0 ? 0.0 : fr[i] / k;
            f.ti = k == 0 ? fr[i] : 0.0;
            f.sj = -f.si;
            f.tj = f.si * k + (k == 0 ? -0.0 : 0.0);   /* sj * k + tj = 0 (or -0.0) */
            int ix, iy;
            float fx, fy;
            sw_factor_slice_offset(&f, k, &ix, &fx, &iy, &fy);
            assert_true(ix >= 0 && iy >= 0);
            assert_true(fx >= 0.0f && fx < 1.0f);
            assert_true(fy >= 0.0f && fy < 1.0f);
            assert_false(signbit(fx) || signbit(fy));
            double t = f.si * k + f.ti;
            assert_true(fabs((ix + (double)fx) - t) < 1e-6);
            const float w[4] = { (1.0f - fy) * (1.0f - fx), (1.0f - fy) * fx, fy * (1.0f - fx), fy * fx };
            double sum = 0;
            for (int j = 0; j < 4; j++) {
                assert_true(w[j] >= 0.0f && w[j] <= 1.0f);
                sum += w[j];
            }
            assert_true(fabs(sum - 1.0) < 1e-6);
        }
}

static void check_bounds(const int *b, int n, int P)
{
    assert_int_equal(b[0], 0);
    assert_int_equal(b[P], n);
    for (int t = 1; t <= P; t++)
        assert_true(b[t] >= b[t - 1] && b[t] <= n);
}

/* Partitions (sw_partition_equal_cost, the serial form of the engine's
 * search) over profiles that overflow 32 bits, are all zero, or hold one
 * huge row. */
static void test_partition_extremes(void **state)
{
    (void)state;
    enum { N = 1000 };
    uint64_t *cost = calloc(N, sizeof *cost);
    int b[65];
    /* every row 2^40: total ~2^50, far past 2^32; equal shares exact */
    for (int i = 0; i < N; i++)
        cost[i] = 1ull << 40;
    for (int P = 1; P <= 64; P *= 2) {
        assert_int_equal(sw_partition_equal_cost(cost, N, P, b), 0);
        check_bounds(b, N, P);
        for (int t = 1; t < P; t++)
            assert_true(abs(b[t] - (int)((int64_t)N * t / P)) <= 1);
    }
    /* totals near 2^64 / P: the product total * t must not wrap */
    for (int i = 0; i < N; i++)
        cost[i] = (UINT64_MAX / N) - 7;
    assert_int_equal(sw_partition_equal_cost(cost, N, 8, b), 0);
    check_bounds(b, N, 8);
    for (int t = 1; t < 8; t++)
        assert_true(abs(b[t] - N * t / 8) <= 1);
    /* all zero: equal row counts */
    memset(cost, 0, N * sizeof *cost);
    assert_int_equal(sw_partition_equal_cost(cost, N, 7, b), 0);
    check_bounds(b, N, 7);
    for (int t = 1; t < 7; t++)
        assert_int_equal(b[t], (int)((int64_t)N * t / 7));
    /* one huge row among ones: every boundary sits right next to it */
    for (int i = 0; i < N; i++)
        cost[i] = 1;
    cost[500] = 1ull << 62;
    assert_int_equal(sw_partition_equal_cost(cost, N, 4, b), 0);
    check_bounds(b, N, 4);
    for (int t = 1; t < 4; t++)
        assert_true(b[t] == 500 || b[t] == 501);
    /* the huge row first and last */
    cost[500] = 1;
    cost[0] = 1ull << 62;
    assert_int_equal(sw_partition_equal_cost(cost, N, 4, b), 0);
    check_bounds(b, N, 4);
    cost[0] = 1;
    cost[N - 1] = 1ull << 62;
    assert_int_equal(sw_partition_equal_cost(cost, N, 4, b), 0);
    check_bounds(b, N, 4);
    /* more threads than rows; no rows */
    assert_int_equal(sw_partition_equal_cost(cost, 3, 64, b), 0);
    check_bounds(b, 3, 64);
    assert_int_equal(sw_partition_equal_cost(cost, 0, 4, b), 0);
    check_bounds(b, 0, 4);
    free(cost);
}

/* A float .mhd volume with one NaN or Inf voxel is rejected at load, the
 * message naming the count and the voxel. */
static void test_nonfinite_rejected(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-stab-XXXXXX";
    assert_non_null(mkdtemp(dir));
    const float bad_values[3] = { NAN, INFINITY, -INFINITY };
    for (int v = 0; v < 3; v++) {
        char raw[128], mhd[128];
        snprintf(raw, sizeof raw, "%s/vol%d.raw", dir, v);
        snprintf(mhd, sizeof mhd, "%s/vol%d.mhd", dir, v);
        float data[4 * 4 * 4];
        for (int i = 0; i < 64; i++)
            data[i] = (float)i;
        data[1 + 4 * (2 + 4 * 3)] = bad_values[v];   /* x=1 y=2 z=3 */
        FILE *f = fopen(raw, "wb");
        assert_non_null(f);
        assert_int_equal(fwrite(data, sizeof data, 1, f), 1);
        fclose(f);
        f = fopen(mhd, "w");
        assert_non_null(f);
        fprintf(f, "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_FLOAT\n"
                   "BinaryDataByteOrderMSB = False\nElementDataFile = vol%d.raw\n", v);
        fclose(f);
        sw_volume vol;
        sw_error err = { { 0 }, 0 };
        assert_int_equal(sw_dataset_load(mhd, &vol, &err), -1);
        assert_null(vol.data);
        assert_non_null(strstr(err.msg, "NaN or Inf"));
        assert_non_null(strstr(err.msg, "x=1 y=2 z=3"));
        unlink(raw);
        unlink(mhd);
    }
    /* the same file without the bad voxel loads */
    char raw[128], mhd[128];
    snprintf(raw, sizeof raw, "%s/ok.raw", dir);
    snprintf(mhd, sizeof mhd, "%s/ok.mhd", dir);
    float data[64];
    for (int i = 0; i < 64; i++)
        data[i] = (float)i * 0.5f;
    FILE *f = fopen(raw, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, sizeof data, 1, f), 1);
    fclose(f);
    f = fopen(mhd, "w");
    assert_non_null(f);
    fprintf(f, "NDims = 3\nDimSize = 4 4 4\nElementType = MET_FLOAT\nElementDataFile = ok.raw\n");
    fclose(f);
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_dataset_load(mhd, &vol, &err), 0);
    assert_int_equal(vol.type, SW_VOX_F32);
    sw_volume_free(&vol);
    unlink(raw);
    unlink(mhd);
    assert_int_equal(rmdir(dir), 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_transparent_accumulation),
    cmocka_unit_test(test_opaque_accumulation),
    cmocka_unit_test(test_view_ties),
    cmocka_unit_test(test_slice_offset_edges),
    cmocka_unit_test(test_partition_extremes),
    cmocka_unit_test(test_nonfinite_rejected),
};

SW_TEST_MAIN("stability", tests)
