/* The reference ray caster against the shear-warp renderer, and the
 * accuracy command end to end. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sw_test.h"

#include <fcntl.h>

#include "sw_commands.h"
#include "sw_compare.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_raycast.h"
#include "sw_render.h"

static double max_abs_diff(const float *a, const float *b, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++)
        m = fmax(m, fabs((double)a[i] - (double)b[i]));
    return m;
}

static double rmse_rgb(const float *a, const float *b, size_t npx)
{
    double s = 0;
    for (size_t i = 0; i < npx; i++)
        for (int c = 0; c < 3; c++) {
            double d = (double)a[4 * i + c] - b[4 * i + c];
            s += d * d;
        }
    return sqrt(s / (3.0 * (double)npx));
}

/* Shear-warp's image of `view` and the ray caster's at `step`. */
static void render_both(const sw_volume *vol, const sw_render_opts *ro, const sw_view *view, double step,
                        float *sw_out, float *rc_out)
{
    sw_renderer r;
    sw_scratch s;
    sw_raycast rc;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_renderer_init(&r, vol, ro, &err), 0);
    assert_int_equal(sw_scratch_init(&s, &r, &err), 0);
    assert_int_equal(sw_render_begin_frame(&r, view, &err), 0);
    sw_render_frame_serial(&r, &s);
    memcpy(sw_out, r.final, (size_t)ro->image_w * (size_t)ro->image_h * 4 * sizeof(float));
    assert_int_equal(sw_raycast_init(&rc, vol, ro, &err), 0);
    assert_int_equal(sw_raycast_render(&rc, view, step, rc_out, &err), 0);
    sw_raycast_free(&rc);
    sw_scratch_free(&s);
    sw_renderer_free(&r);
}

/* Axis-aligned views with one pixel per voxel: both renderers sample every
 * voxel centre exactly (no shear, no warp resampling, step = slice
 * spacing), so they differ only by float vs double arithmetic. Shaded and
 * depth cued (the defaults), no early termination. */
static void test_axis_aligned_agree(void **state)
{
    (void)state;
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    const int dim[3] = { 40, 40, 40 };
    assert_int_equal(sw_gen_phantom(&vol, dim, &err), 0);
    sw_render_opts ro;
    sw_render_opts_default(&ro);
    ro.max_ray_opacity = 1.0;
    ro.image_w = ro.image_h = 40;
    const size_t n = 40 * 40 * 4;
    float *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
    static const char *const views[] = { "0,0", "+x", "-x", "+y", "-y", "+z", "-z", "90,0" };
    for (size_t v = 0; v < SW_ARRAY_LEN(views); v++) {
        sw_view view;
        assert_int_equal(sw_view_parse(&view, views[v], &err), 0);
        render_both(&vol, &ro, &view, 1.0, a, b);
        double m = max_abs_diff(a, b, n);
        double cover = 0;
        for (size_t i = 0; i < n; i += 4)
            cover += b[i + 3] > 0.5;
        if (m > 2e-5)
            fail_msg("view %s: shear-warp and ray caster differ by %g (bound 2e-5)", views[v], m);
        assert_true(cover > 100);   /* the phantom is actually there */
    }
    free(a);
    free(b);
    sw_volume_free(&vol);
}

/* Oblique views: the two renderers agree to a PSNR a wrong orientation,
 * slice order or opacity correction could not reach. */
static void test_oblique_close(void **state)
{
    (void)state;
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    const int dim[3] = { 48, 48, 48 };
    assert_int_equal(sw_gen_phantom(&vol, dim, &err), 0);
    sw_render_opts ro;
    sw_render_opts_default(&ro);
    ro.max_ray_opacity = 1.0;
    ro.min_voxel_opacity = 0;
    ro.image_w = ro.image_h = 96;
    const size_t npx = 96 * 96;
    float *a = malloc(npx * 4 * sizeof *a), *b = malloc(npx * 4 * sizeof *b);
    static const char *const views[] = { "130,-15", "30,40", "-70,10" };
    for (size_t v = 0; v < SW_ARRAY_LEN(views); v++) {
        sw_view view;
        assert_int_equal(sw_view_parse(&view, views[v], &err), 0);
        render_both(&vol, &ro, &view, 0.25, a, b);
        double e = rmse_rgb(a, b, npx);
        if (!(e < 0.05))
            fail_msg("view %s: RMSE shear-warp vs ray caster %g (bound 0.05)", views[v], e);
        /* flipping the slice order must be far worse: the test can fail */
        sw_view flipped = view;
        sw_view_rotate(&flipped, 1, 180);
        sw_raycast rc;
        assert_int_equal(sw_raycast_init(&rc, &vol, &ro, &err), 0);
        assert_int_equal(sw_raycast_render(&rc, &flipped, 0.25, b, &err), 0);
        sw_raycast_free(&rc);
        double ef = rmse_rgb(a, b, npx);
        printf("view %s: RMSE %g, flipped %g\n", views[v], e, ef);
        assert_true(ef > 2 * e);
    }
    free(a);
    free(b);
    sw_volume_free(&vol);
}

/* Opacity correction: halving the step with alpha' = 1 - (1 - alpha)^(step/unit)
 * keeps a homogeneous slab's opacity; without correction it would be
 * 1 - (1 - a)^(2n) instead of 1 - (1 - a)^n. */
static void test_step_correction(void **state)
{
    (void)state;
    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    const int dim[3] = { 8, 8, 64 };
    assert_int_equal(sw_volume_alloc(&vol, dim, SW_VOX_U8, &err), 0);
    memset(vol.data, 255, 8 * 8 * 64);
    vol.range[0] = 0;
    vol.range[1] = 255;
    vol.grad_scale = 1;
    vol.spacing[2] = 8.0 / 64.0;   /* extent 8 on every axis: one pixel per voxel in x, y */
    sw_render_opts ro;
    sw_render_opts_default(&ro);
    ro.scalar_ramp.n = 2;
    ro.scalar_ramp.x[0] = 0; ro.scalar_ramp.y[0] = 0;
    ro.scalar_ramp.x[1] = 255; ro.scalar_ramp.y[1] = 10.0f / 255.0f;
    ro.grad_ramp.n = 1;
    ro.grad_ramp.x[0] = 0; ro.grad_ramp.y[0] = 1;
    ro.shading = 0;
    ro.depth_cue = 0;
    ro.min_voxel_opacity = 0;
    ro.image_w = ro.image_h = 8;
    sw_raycast rc;
    assert_int_equal(sw_raycast_init(&rc, &vol, &ro, &err), 0);
    sw_view view;
    sw_view_identity(&view);
    assert_true(fabs(sw_raycast_unit(&rc, &view, &err) - 1.0) < 1e-12);
    float img[8 * 8 * 4];
    const double a = 10.0 / 255.0;
    /* interior pixel (4, 4): 64 voxels plus the interpolated ramps at the ends */
    assert_int_equal(sw_raycast_render(&rc, &view, 1.0, img, &err), 0);
    const double a1 = img[(4 * 8 + 4) * 4 + 3];
    assert_true(fabs(a1 - (1 - pow(1 - a, 64))) < 1e-6);
    assert_int_equal(sw_raycast_render(&rc, &view, 0.5, img, &err), 0);
    const double a2 = img[(4 * 8 + 4) * 4 + 3];
    /* half steps add the half-way samples to the slab's faces (interpolated
     * opacity a/2 on the way in and out): the same optical depth within
     * one voxel's worth of opacity */
    assert_true(fabs(a2 - a1) < a);
    assert_true(fabs(a2 - (1 - pow(1 - a, 128))) > 0.05);
    sw_raycast_free(&rc);
    sw_volume_free(&vol);
}

static int rm_tree(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd);
}

/* The command: a small table with every row kind, JSON and the gnuplot
 * script next to it; bad usage is exit status 2. */
static void test_command(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-acc-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char json[128], gp[160];
    snprintf(json, sizeof json, "%s/acc.json", dir);
    snprintf(gp, sizeof gp, "%s/acc.json.gp", dir);
    char *argv[] = { "accuracy", "--dataset", "phantom-ct-24", "--size", "32", "--reps", "1", "--frames", "3",
                     "--views", "130,-15;+z", "--quiet", "--json", json, NULL };
    int rc = sw_cmd_accuracy((int)SW_ARRAY_LEN(argv) - 1, argv);
    assert_int_equal(rc, 0);
    FILE *f = fopen(json, "r");
    assert_non_null(f);
    char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = 0;
    fclose(f);
    assert_non_null(strstr(buf, "raycast step 0.25 (reference)"));
    assert_non_null(strstr(buf, "shear-warp max-ray 0.90 min-voxel 0.10"));
    assert_non_null(strstr(buf, "new P=2 profile every 45 deg"));
    assert_non_null(strstr(buf, "load_imbalance"));
    int rows = 0;
    for (const char *p = buf; (p = strstr(p, "\"ms_per_frame\"")); p++)
        rows++;
    assert_int_equal(rows, 3 + 12 + 1 + 4);   /* raycast, shear-warp grid, VolPack, new */
    struct stat st;
    assert_int_equal(stat(gp, &st), 0);
    char *bad[] = { "accuracy", "--dataset", "phantom-ct-24", "--views", "12;xyz", NULL };
    assert_int_equal(sw_cmd_accuracy(5, bad), 2);
    char *bad2[] = { "accuracy", "--bogus", NULL };
    assert_int_equal(sw_cmd_accuracy(2, bad2), 2);
    assert_int_equal(rm_tree(dir), 0);
}

/* --diff: 0 within the bound, 1 beyond it. */
static void test_diff(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-accd-XXXXXX";
    assert_non_null(mkdtemp(dir));
    sw_image a = SW_IMAGE_INIT;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_image_alloc(&a, 4, 4, &err), 0);
    for (int i = 0; i < 64; i++)
        a.rgba[i] = 0.25f;
    char pa[128], pb[128];
    snprintf(pa, sizeof pa, "%s/a.exr", dir);
    snprintf(pb, sizeof pb, "%s/b.exr", dir);
    assert_int_equal(sw_image_write(pa, &a, &err), 0);
    a.rgba[0] += 0.001f;
    assert_int_equal(sw_image_write(pb, &a, &err), 0);
    char *ok[] = { "accuracy", "--diff", pa, pa, NULL };
    assert_int_equal(sw_cmd_accuracy(4, ok), 0);
    char *loose[] = { "accuracy", "--diff", pa, pb, "--bound", "0.01", NULL };
    assert_int_equal(sw_cmd_accuracy(6, loose), 0);
    char *tight[] = { "accuracy", "--diff", pa, pb, "--bound", "1e-4", NULL };
    assert_int_equal(sw_cmd_accuracy(6, tight), 1);
    sw_image_free(&a);
    assert_int_equal(rm_tree(dir), 0);
}

/* Runs `compare` with argv, its stdout into buf. */
static int compare_captured(char **argv, int argc, char *buf, size_t cap)
{
    char path[] = "/tmp/sw-cmpout-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    fflush(stdout);
    int saved = dup(1);
    assert_true(saved >= 0);
    assert_true(dup2(fd, 1) >= 0);
    int rc = sw_cmd_compare(argc, argv);
    fflush(stdout);
    assert_true(dup2(saved, 1) >= 0);
    close(saved);
    assert_true(lseek(fd, 0, SEEK_SET) == 0);
    ssize_t n = read(fd, buf, cap - 1);
    assert_true(n >= 0);
    buf[n] = 0;
    close(fd);
    unlink(path);
    return rc;
}

/* compare volpack explains the views below --explain-below: each image's
 * PSNR against the reference ray caster, as computed here independently
 * for frame 0 (VolPack's 8-bit image, shearbench's rounded to 8 bits as the
 * command compares them, the ray caster at step 0.25 and min voxel opacity
 * 0), and which of the two is nearer; none with --explain-below 0. */
static void test_compare_explains(void **state)
{
    (void)state;
    static char buf[1 << 16];
    char *argv[] = { "compare", "volpack", "--dataset", "phantom-ct-24", "--size", "48", "--frames", "2",
                     "--step", "30", "--explain-below", "99", NULL };
    assert_int_equal(compare_captured(argv, (int)SW_ARRAY_LEN(argv) - 1, buf, sizeof buf), 0);
    const char *sec = strstr(buf, "Views below 99 dB against VolPack");
    assert_non_null(sec);
    double got[2][3];
    int frames = 0;
    for (const char *p = strstr(sec, "\nphantom-ct-24"); p; p = strstr(p + 1, "\nphantom-ct-24")) {
        int fr;
        double deg;
        char verdict[32];
        assert_int_equal(sscanf(p + 1, "phantom-ct-24 %d %lf deg %lf %lf %lf %31s", &fr, &deg, &got[frames][0],
                                &got[frames][1], &got[frames][2], verdict), 6);
        assert_int_equal(fr, frames);
        assert_true(fabs(deg - 30.0 * fr) < 1e-9);
        const double dt = got[frames][2] - got[frames][1];
        assert_string_equal(verdict, fabs(dt) < 0.05 ? "neither" : dt > 0 ? "shearbench" : "VolPack");
        frames++;
    }
    assert_int_equal(frames, 2);

    sw_volume vol;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_dataset_load("phantom-ct-24", &vol, &err), 0);
    sw_render_opts ro;
    sw_render_opts_default(&ro);
    ro.image_w = ro.image_h = 48;
    sw_view view;
    assert_int_equal(sw_view_parse(&view, "130,-15", &err), 0);
    sw_image vp = SW_IMAGE_INIT, sb = SW_IMAGE_INIT, ref = SW_IMAGE_INIT;
    assert_int_equal(sw_image_alloc(&vp, 48, 48, &err), 0);
    assert_int_equal(sw_image_alloc(&sb, 48, 48, &err), 0);
    assert_int_equal(sw_image_alloc(&ref, 48, 48, &err), 0);
    sw_compare_vp *v = sw_compare_vp_new(&vol, &ro, &err);
    assert_non_null(v);
    assert_int_equal(sw_compare_vp_render(v, &view, &vp, &err), 0);
    sw_compare_vp_free(v);
    sw_renderer r;
    sw_scratch s;
    assert_int_equal(sw_renderer_init(&r, &vol, &ro, &err), 0);
    assert_int_equal(sw_scratch_init(&s, &r, &err), 0);
    assert_int_equal(sw_render_begin_frame(&r, &view, &err), 0);
    sw_render_frame_serial(&r, &s);
    for (int i = 0; i < 48 * 48; i++) {
        float g = r.final[4 * i];
        g = g < 0 ? 0 : g > 1 ? 1 : g;
        g = floorf(g * 255.0f + 0.5f) / 255.0f;
        sb.rgba[4 * i] = sb.rgba[4 * i + 1] = sb.rgba[4 * i + 2] = g;
        sb.rgba[4 * i + 3] = 1;
    }
    sw_scratch_free(&s);
    sw_renderer_free(&r);
    sw_render_opts truth = ro;
    truth.min_voxel_opacity = 0;
    sw_raycast rc;
    assert_int_equal(sw_raycast_init(&rc, &vol, &truth, &err), 0);
    assert_int_equal(sw_raycast_render(&rc, &view, 0.25, ref.rgba, &err), 0);
    sw_raycast_free(&rc);
    sw_image_diff dvs, dv, ds;
    assert_int_equal(sw_image_compare(&vp, &sb, 4.0 / 255.0, &dvs, &err), 0);
    assert_int_equal(sw_image_compare(&ref, &vp, 4.0 / 255.0, &dv, &err), 0);
    assert_int_equal(sw_image_compare(&ref, &sb, 4.0 / 255.0, &ds, &err), 0);
    assert_true(fabs(got[0][0] - dvs.psnr_db) < 0.006);
    assert_true(fabs(got[0][1] - dv.psnr_db) < 0.006);
    assert_true(fabs(got[0][2] - ds.psnr_db) < 0.006);
    assert_true(dv.psnr_db > 10 && dv.psnr_db < 80 && ds.psnr_db > 10 && ds.psnr_db < 80);
    sw_image_free(&vp);
    sw_image_free(&sb);
    sw_image_free(&ref);
    sw_volume_free(&vol);

    char *none[] = { "compare", "volpack", "--dataset", "phantom-ct-24", "--size", "48", "--frames", "2",
                     "--explain-below", "0", NULL };
    assert_int_equal(compare_captured(none, (int)SW_ARRAY_LEN(none) - 1, buf, sizeof buf), 0);
    assert_null(strstr(buf, "Views below"));
    assert_non_null(strstr(buf, "phantom-ct-24"));
    char *bad[] = { "compare", "volpack", "--explain-below", "loud", NULL };
    assert_int_equal(sw_cmd_compare(4, bad), 2);
}

/* --dataset NAME@N: N frames over the arc of --frames x --step (the table's
 * frames column, the explanation's angles at the scaled step); a count that
 * is not one is refused before any output. */
static void test_compare_frames(void **state)
{
    (void)state;
    static char buf[1 << 16];
    char *argv[] = { "compare", "volpack", "--dataset", "phantom-ct-24@4", "--size", "48", "--frames", "2",
                     "--step", "30", "--explain-below", "99", NULL };
    assert_int_equal(compare_captured(argv, (int)SW_ARRAY_LEN(argv) - 1, buf, sizeof buf), 0);
    const char *row = strstr(buf, "\nphantom-ct-24 ");
    assert_non_null(row);
    char dims[32], img[32];
    int nf = 0;
    assert_int_equal(sscanf(row + 1, "phantom-ct-24 %31s %31s %d", dims, img, &nf), 3);
    assert_int_equal(nf, 4);
    const char *sec = strstr(buf, "Views below 99 dB against VolPack");
    assert_non_null(sec);
    int frames = 0;
    for (const char *p = strstr(sec, "\nphantom-ct-24"); p; p = strstr(p + 1, "\nphantom-ct-24")) {
        int fr;
        double deg;
        assert_int_equal(sscanf(p + 1, "phantom-ct-24 %d %lf deg", &fr, &deg), 2);
        assert_int_equal(fr, frames);
        assert_true(fabs(deg - 15.0 * fr) < 1e-9);
        frames++;
    }
    assert_int_equal(frames, 4);
    const char *bad[] = { "phantom-ct-24@0", "phantom-ct-24@x", "phantom-ct-24@", "phantom-ct-24@3x" };
    for (size_t i = 0; i < SW_ARRAY_LEN(bad); i++) {
        char *b[] = { "compare", "volpack", "--dataset", "phantom-ct-24", "--dataset", (char *)bad[i],
                      "--size", "48", "--frames", "2", NULL };
        assert_int_equal(compare_captured(b, (int)SW_ARRAY_LEN(b) - 1, buf, sizeof buf), 2);
        assert_null(strstr(buf, "phantom-ct-24"));
    }
}

/* --csv FILE: the table as CSV, one row a dataset whose columns agree with
 * the printed row (frames, PSNR min, the views explained), written whole at
 * the end; a folder that does not exist is refused before any render and
 * leaves no file; a dataset refused leaves none either. */
static void test_compare_csv(void **state)
{
    (void)state;
    static char buf[1 << 16];
    char dir[] = "/tmp/sw-cmpcsv-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256], bad_path[300];
    snprintf(path, sizeof path, "%s/t.csv", dir);
    char *argv[] = { "compare", "volpack", "--dataset", "phantom-ct-24@3", "--size", "48", "--frames", "2",
                     "--explain-below", "99", "--csv", path, NULL };
    assert_int_equal(compare_captured(argv, (int)SW_ARRAY_LEN(argv) - 1, buf, sizeof buf), 0);
    const char *row = strstr(buf, "\nphantom-ct-24 ");
    assert_non_null(row);
    double pmin_printed = 0;
    const char *bar = row;
    for (int k = 0; k < 5 && bar; k++)
        bar = strchr(bar + 1, '|');
    assert_non_null(bar);
    assert_int_equal(sscanf(bar + 1, "%lf", &pmin_printed), 1);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[1024];
    assert_non_null(fgets(line, sizeof line, f));
    assert_int_equal(strncmp(line, "dataset,dims,image,frames,volpack_ms,", 37), 0);
    assert_non_null(fgets(line, sizeof line, f));
    char name[64], dims[32], img[32];
    int frames = 0, nexp = -1, nearer = -1;
    double v[12];
    assert_int_equal(sscanf(line, "\"%63[^\"]\",%31[^,],%31[^,],%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%d,%d,",
                            name, dims, img, &frames, &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8],
                            &v[9], &v[10], &v[11], &nexp, &nearer), 18);
    assert_string_equal(name, "phantom-ct-24");
    assert_string_equal(dims, "24x24x24");
    assert_string_equal(img, "48x48");
    assert_int_equal(frames, 3);
    assert_true(v[0] > 0 && v[3] > 0 && fabs(v[6] - v[3] / v[0]) < 1e-3);
    assert_true(fabs(v[10] - pmin_printed) < 0.006);
    assert_int_equal(nexp, 3);   /* every view is below 99 dB */
    assert_true(nearer >= 0 && nearer <= 3);
    assert_null(fgets(line, sizeof line, f));
    fclose(f);
    assert_int_equal(unlink(path), 0);

    snprintf(bad_path, sizeof bad_path, "%s/none/t.csv", dir);
    char *nodir[] = { "compare", "volpack", "--dataset", "phantom-ct-24", "--size", "48", "--frames", "2",
                      "--csv", bad_path, NULL };
    assert_int_equal(compare_captured(nodir, (int)SW_ARRAY_LEN(nodir) - 1, buf, sizeof buf), 2);
    assert_null(strstr(buf, "phantom-ct-24"));
    char *baddata[] = { "compare", "volpack", "--dataset", "phantom-ct-24@0", "--size", "48", "--frames", "2",
                        "--csv", path, NULL };
    assert_int_equal(compare_captured(baddata, (int)SW_ARRAY_LEN(baddata) - 1, buf, sizeof buf), 2);
    assert_int_equal(access(path, F_OK), -1);
    assert_int_equal(rmdir(dir), 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_axis_aligned_agree),
    cmocka_unit_test(test_oblique_close),
    cmocka_unit_test(test_step_correction),
    cmocka_unit_test(test_command),
    cmocka_unit_test(test_diff),
    cmocka_unit_test(test_compare_explains),
    cmocka_unit_test(test_compare_frames),
    cmocka_unit_test(test_compare_csv),
};

SW_TEST_MAIN("accuracy", tests)
