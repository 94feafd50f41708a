/*
 * shearbench compare volpack: the same volume, transfer function, shading,
 * depth cueing and views rendered by VolPack (linked as a library, Debian's
 * libvolpack1-dev) and by shearbench's serial renderer, in one process;
 * ms/frame of both, their ratio, and PSNR between the images per view. A
 * view where the two agree to less than --explain-below dB (default
 * SW_COMPARE_EXPLAIN_DB) is explained: each renderer's PSNR against the
 * reference ray caster (kernels/sw_raycast.h: the ground truth of
 * `shearbench accuracy`, step 0.25, min voxel opacity 0, no early
 * termination), so a low PSNR says which of the two is nearer the truth.
 * The reference classifies as shearbench does (sw_classify.h), so where the
 * two renderers classify differently (VolPack gives the voxels of the
 * volume's faces gradient 0) it sides with shearbench's classification.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <volpack.h>

#include "sw_commands.h"
#include "sw_compare.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_opts.h"
#include "sw_raycast.h"
#include "sw_render.h"
#include "sw_run.h"

#define MAX_DATASETS 16
/* Views whose PSNR against VolPack is below this are explained by both
 * renderers' error against the reference ray caster (--explain-below). */
#define SW_COMPARE_EXPLAIN_DB 35.0
/* The reference's sample step in voxels (as `shearbench accuracy`). */
#define SW_COMPARE_REF_STEP 0.25

typedef struct vp_voxel {   /* VolPack's example RawVoxel layout */
    short normal;
    unsigned char density;
    unsigned char gradient;
} vp_voxel;

typedef struct vp_ctx {
    vpContext *vpc;
    vp_voxel *voxels;
    unsigned char *density;
    unsigned char *image;
    float shade[VP_NORM_MAX + 1];
    float dtab[256], gtab[VP_GRAD_MAX + 1];   /* classifier tables VolPack keeps pointers to */
    int w, h;
} vp_ctx;

static int vp_fail(vp_ctx *c, const char *what, sw_error *err)
{
    return sw_error_set(err, "VolPack %s: %s", what, vpGetErrorString(vpGetError(c->vpc)));
}

static void vp_free(vp_ctx *c)
{
    if (c->vpc)
        vpDestroyContext(c->vpc);
    free(c->voxels);
    free(c->density);
    free(c->image);
    memset(c, 0, sizeof *c);
}

/* Sets VolPack up exactly as its rendervolume example, with our options. */
static int vp_setup(vp_ctx *c, const sw_volume *vol, const sw_render_opts *ro, sw_error *err)
{
    memset(c, 0, sizeof *c);
    const int nx = vol->dim[0], ny = vol->dim[1], nz = vol->dim[2];
    size_t n = sw_volume_voxels(vol);
    c->vpc = vpCreateContext();
    c->voxels = malloc(n * sizeof *c->voxels);
    c->density = malloc(n);
    c->w = ro->image_w;
    c->h = ro->image_h;
    c->image = malloc((size_t)c->w * (size_t)c->h);
    if (!c->vpc || !c->voxels || !c->density || !c->image)
        return sw_error_set(err, "out of memory setting up VolPack");
    for (size_t i = 0; i < n; i++)
        c->density[i] = sw_volume_scalar8(vol, i);
    vp_voxel *dummy = NULL;
    (void)dummy;
    if (vpSetVolumeSize(c->vpc, nx, ny, nz) != VP_OK ||
        vpSetVoxelSize(c->vpc, sizeof(vp_voxel), 3, 2, 2) != VP_OK ||
        vpSetVoxelField(c->vpc, 0, sizeof(short), offsetof(vp_voxel, normal), VP_NORM_MAX) != VP_OK ||
        vpSetVoxelField(c->vpc, 1, 1, offsetof(vp_voxel, density), 255) != VP_OK ||
        vpSetVoxelField(c->vpc, 2, 1, offsetof(vp_voxel, gradient), VP_GRAD_MAX) != VP_OK ||
        vpSetRawVoxels(c->vpc, c->voxels, (int)(n * sizeof *c->voxels), sizeof(vp_voxel),
                       nx * (int)sizeof(vp_voxel), nx * ny * (int)sizeof(vp_voxel)) != VP_OK)
        return vp_fail(c, "volume layout", err);
    if (vpVolumeNormals(c->vpc, c->density, (unsigned)n, 1, 2, 0) != VP_OK)
        return vp_fail(c, "vpVolumeNormals", err);
    float *dtab = c->dtab, *gtab = c->gtab;
    float full[SW_GRAD_MAX + 1];
    sw_ramp_eval(&ro->scalar_ramp, dtab, 255);
    sw_ramp_eval(&ro->grad_ramp, full, SW_GRAD_MAX);
    /* VolPack sees the raw gradients of an up-sampled volume: give it the
     * same compensation our classifier applies (grad_scale) */
    for (int g = 0; g <= VP_GRAD_MAX; g++) {
        int s = (int)lrint(g * (vol->grad_scale > 0 ? vol->grad_scale : 1.0));
        gtab[g] = full[s > SW_GRAD_MAX ? SW_GRAD_MAX : s];
    }
    if (vpSetClassifierTable(c->vpc, 0, 1, dtab, sizeof c->dtab) != VP_OK ||
        vpSetClassifierTable(c->vpc, 1, 2, gtab, sizeof c->gtab) != VP_OK ||
        vpSetd(c->vpc, VP_MIN_VOXEL_OPACITY, ro->min_voxel_opacity) != VP_OK)
        return vp_fail(c, "classifier", err);
    if (vpClassifyVolume(c->vpc) != VP_OK)
        return vp_fail(c, "vpClassifyVolume", err);
    if (vpSetLookupShader(c->vpc, 1, 1, 0, c->shade, sizeof c->shade, 0, NULL, 0) != VP_OK)
        return vp_fail(c, "shader", err);
    double spec = ro->specular ? ro->specular_color[0] : 0.0;
    vpSetMaterial(c->vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, ro->ambient[0], ro->ambient[0], ro->ambient[0]);
    vpSetMaterial(c->vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, ro->diffuse[0], ro->diffuse[0], ro->diffuse[0]);
    vpSetMaterial(c->vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES, spec, spec, spec);
    vpSetMaterial(c->vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES, ro->shininess, 0.0, 0.0);
    vpSetLight(c->vpc, VP_LIGHT0, VP_DIRECTION, ro->lights[0].dir[0], ro->lights[0].dir[1], ro->lights[0].dir[2]);
    vpSetLight(c->vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0);
    vpEnable(c->vpc, VP_LIGHT0, 1);
    if (ro->depth_cue) {
        vpSetDepthCueing(c->vpc, ro->dc_front, ro->dc_density);
        vpEnable(c->vpc, VP_DEPTH_CUE, 1);
    }
    vpSeti(c->vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT);
    vpCurrentMatrix(c->vpc, VP_PROJECT);
    vpIdentityMatrix(c->vpc);
    vpWindow(c->vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5);
    vpCurrentMatrix(c->vpc, VP_MODEL);
    vpSetImage(c->vpc, c->image, c->w, c->h, c->w, VP_LUMINANCE);
    vpSetd(c->vpc, VP_MAX_RAY_OPACITY, ro->max_ray_opacity);
    return 0;
}

/* Renders one view (rotation rows as VolPack's model matrix). */
static int vp_render(vp_ctx *c, const sw_view *v, sw_error *err)
{
    vpMatrix4 m;
    memset(m, 0, sizeof m);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            m[r][k] = v->rot[3 * r + k];
    m[3][3] = 1;
    vpCurrentMatrix(c->vpc, VP_MODEL);
    if (vpSetMatrix(c->vpc, m) != VP_OK)
        return vp_fail(c, "vpSetMatrix", err);
    if (vpShadeTable(c->vpc) != VP_OK)
        return vp_fail(c, "vpShadeTable", err);
    if (vpRenderClassifiedVolume(c->vpc) != VP_OK)
        return vp_fail(c, "vpRenderClassifiedVolume", err);
    return 0;
}

static void vp_to_image(const vp_ctx *c, sw_image *img)
{
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float g = c->image[(size_t)y * (size_t)c->w + (size_t)x] / 255.0f;
            float *p = sw_image_px(img, x, y);
            p[0] = p[1] = p[2] = g;
            p[3] = 1;
        }
}

/* Our float image as VolPack's 8-bit luminance would store it. */
static void ours_to_image(const sw_renderer *r, sw_image *img)
{
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const float *s = r->final + ((size_t)y * (size_t)img->width + (size_t)x) * 4;
            float g = s[0] < 0 ? 0 : s[0] > 1 ? 1 : s[0];
            g = floorf(g * 255.0f + 0.5f) / 255.0f;
            float *p = sw_image_px(img, x, y);
            p[0] = p[1] = p[2] = g;
            p[3] = 1;
        }
}

/* A view explained: PSNR of each image against the reference ray caster. */
typedef struct cmp_view {
    int frame;
    double psnr;                  /* shearbench vs VolPack */
    double vp_truth, sb_truth;
} cmp_view;

typedef struct cmp_row {
    char name[128];
    int dim[3], w, h, frames;
    double vp_ms, sw_ms, psnr_min, psnr_med;
    double vp_ms_lo, vp_ms_hi, sw_ms_lo, sw_ms_hi;   /* quartiles of the per-frame times */
    double ratio_lo, ratio_hi;    /* quartiles of the per-frame ratios */
    double vp_cpu_ms, sw_cpu_ms;  /* thread CPU time: less disturbed by other load */
    cmp_view *views;              /* views below --explain-below (nviews) */
    int nviews;
    double step;                  /* degrees between frames */
} cmp_row;

/* "NAME@N": N frames of NAME over the arc the others cover (the step
 * scaled by frames / N); a spec that names a file is taken whole. Returns
 * the frames (0: none given) and the name in `name`. */
static int dataset_frames(const char *spec, char *name, size_t n, sw_error *err)
{
    const char *at = strrchr(spec, '@');
    snprintf(name, n, "%s", spec);
    if (!at || access(spec, F_OK) == 0)
        return 0;
    char *end;
    long f = strtol(at + 1, &end, 10);
    if (end == at + 1 || *end || f < 1 || f > 100000)
        return sw_error_usage(err, "--dataset '%s': '%s' after '@' is not a frame count (1..100000)", spec, at + 1);
    if ((size_t)(at - spec) >= n)
        return sw_error_usage(err, "--dataset '%s': name too long", spec);
    name[at - spec] = '\0';
    return (int)f;
}

/* The reference ray caster, set up on first use (most runs need none). */
typedef struct cmp_ref {
    sw_raycast rc;
    int ready;
    sw_image img;
} cmp_ref;

static int ref_psnr(cmp_ref *ref, const sw_volume *vol, const sw_render_opts *ro, const sw_view *view,
                    const sw_image *vp, const sw_image *sb, cmp_view *out, sw_error *err)
{
    if (!ref->ready) {
        sw_render_opts truth = *ro;
        truth.min_voxel_opacity = 0;
        if (sw_raycast_init(&ref->rc, vol, &truth, err) != 0)
            return sw_error_prefix(err, "reference ray caster");
        if (sw_image_alloc(&ref->img, ro->image_w, ro->image_h, err) != 0) {
            sw_raycast_free(&ref->rc);
            return -1;
        }
        ref->ready = 1;
    }
    sw_image_diff dv, ds;
    if (sw_raycast_render(&ref->rc, view, SW_COMPARE_REF_STEP, ref->img.rgba, err) != 0 ||
        sw_image_compare(&ref->img, vp, 4.0 / 255.0, &dv, err) != 0 ||
        sw_image_compare(&ref->img, sb, 4.0 / 255.0, &ds, err) != 0)
        return sw_error_prefix(err, "reference ray caster");
    out->vp_truth = dv.psnr_db;
    out->sb_truth = ds.psnr_db;
    return 0;
}

static void ref_free(cmp_ref *ref)
{
    if (!ref->ready)
        return;
    sw_raycast_free(&ref->rc);
    sw_image_free(&ref->img);
    ref->ready = 0;
}

static uint64_t thread_cpu_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static int compare_one(const char *dataset, const sw_opts *o, int image_auto, int save_images, double explain_db,
                       cmp_row *row, sw_error *err)
{
    row->views = NULL;
    row->nviews = 0;
    sw_volume vol;
    if (sw_dataset_load(dataset, &vol, err) != 0)
        return -1;
    sw_render_opts ro = o->render;
    if (getenv("SW_COMPARE_FLAT")) {   /* developer aid: ambient only, isolates compositing */
        for (int c = 0; c < 3; c++) {
            ro.ambient[c] = 1.0;
            ro.diffuse[c] = ro.specular_color[c] = 0.0;
        }
    }
    if (image_auto) {
        int m = SW_MAX(SW_MAX(vol.dim[0], vol.dim[1]), vol.dim[2]);
        ro.image_w = ro.image_h = 2 * m;   /* VolPack's example: 256² for the 128 brain */
    }
    memset(row, 0, sizeof *row);
    snprintf(row->name, sizeof row->name, "%s", vol.name);
    row->step = o->step;
    memcpy(row->dim, vol.dim, sizeof row->dim);
    row->w = ro.image_w;
    row->h = ro.image_h;
    row->frames = o->frames;
    vp_ctx vp;
    sw_renderer r;
    sw_scratch s;
    sw_image a = SW_IMAGE_INIT, b = SW_IMAGE_INIT;
    int rc = -1;
    memset(&r, 0, sizeof r);
    memset(&s, 0, sizeof s);
    if (vp_setup(&vp, &vol, &ro, err) != 0)
        goto out;
    if (sw_renderer_init(&r, &vol, &ro, err) != 0 || sw_scratch_init(&s, &r, err) != 0)
        goto out;
    if (sw_image_alloc(&a, ro.image_w, ro.image_h, err) || sw_image_alloc(&b, ro.image_w, ro.image_h, err))
        goto out;
    double *tv = calloc((size_t)o->frames, sizeof *tv), *ts = calloc((size_t)o->frames, sizeof *ts);
    double *ps = calloc((size_t)o->frames, sizeof *ps);
    double *cv = calloc((size_t)o->frames, sizeof *cv), *cs = calloc((size_t)o->frames, sizeof *cs);
    if (!tv || !ts || !ps || !cv || !cs) {
        free(tv); free(ts); free(ps); free(cv); free(cs);
        sw_error_set(err, "out of memory");
        goto out;
    }
    sw_view view;
    cmp_ref ref;
    memset(&ref, 0, sizeof ref);
    /* one warm-up frame each */
    if (vp_render(&vp, &o->view, err) || sw_render_begin_frame(&r, &o->view, err))
        goto out_free;
    sw_render_frame_serial(&r, &s);
    for (int n = 0; n < o->frames; n++) {
        sw_view_for_frame(&o->view, o->step, n, &view);
        uint64_t c0 = thread_cpu_ns(), t0 = sw_now_ns();
        if (vp_render(&vp, &view, err))
            goto out_free;
        uint64_t c1 = thread_cpu_ns(), t1 = sw_now_ns();
        if (sw_render_begin_frame(&r, &view, err))
            goto out_free;
        sw_render_frame_serial(&r, &s);
        uint64_t c2 = thread_cpu_ns(), t2 = sw_now_ns();
        tv[n] = (t1 - t0) / 1e6;
        ts[n] = (t2 - t1) / 1e6;
        cv[n] = (c1 - c0) / 1e6;
        cs[n] = (c2 - c1) / 1e6;
        vp_to_image(&vp, &a);
        ours_to_image(&r, &b);
        sw_image_diff d;
        if (sw_image_compare(&a, &b, 4.0 / 255.0, &d, err))
            goto out_free;
        ps[n] = isinf(d.psnr_db) ? 999.0 : d.psnr_db;
        if (ps[n] < explain_db) {   /* who is nearer the truth (after the timed part) */
            cmp_view *nv = realloc(row->views, (size_t)(row->nviews + 1) * sizeof *nv);
            if (!nv) {
                sw_error_set(err, "out of memory");
                goto out_free;
            }
            row->views = nv;
            cmp_view *cv_ = &row->views[row->nviews++];
            cv_->frame = n;
            cv_->psnr = ps[n];
            if (ref_psnr(&ref, &vol, &ro, &view, &a, &b, cv_, err) != 0)
                goto out_free;
        }
        if (save_images && n == 0) {
            char path[256];
            snprintf(path, sizeof path, "compare-%s-volpack.png", vol.name);
            sw_image_write(path, &a, NULL);
            snprintf(path, sizeof path, "compare-%s-shearbench.png", vol.name);
            sw_image_write(path, &b, NULL);
        }
    }
    row->vp_ms = sw_median(tv, o->frames);
    row->sw_ms = sw_median(ts, o->frames);
    row->vp_ms_lo = sw_quantile(tv, o->frames, 0.25);
    row->vp_ms_hi = sw_quantile(tv, o->frames, 0.75);
    row->sw_ms_lo = sw_quantile(ts, o->frames, 0.25);
    row->sw_ms_hi = sw_quantile(ts, o->frames, 0.75);
    row->vp_cpu_ms = sw_median(cv, o->frames);
    for (int n = 0; n < o->frames; n++)   /* per-frame ratios, paired (cv is done with) */
        cv[n] = ts[n] / tv[n];
    row->ratio_lo = sw_quantile(cv, o->frames, 0.25);
    row->ratio_hi = sw_quantile(cv, o->frames, 0.75);
    row->psnr_min = sw_quantile(ps, o->frames, 0);
    row->psnr_med = sw_median(ps, o->frames);
    row->sw_cpu_ms = sw_median(cs, o->frames);
    rc = 0;
out_free:
    ref_free(&ref);
    free(tv); free(ts); free(ps); free(cv); free(cs);
out:
    sw_image_free(&a);
    sw_image_free(&b);
    sw_scratch_free(&s);
    sw_renderer_free(&r);
    vp_free(&vp);
    sw_volume_free(&vol);
    if (rc != 0) {
        free(row->views);
        row->views = NULL;
        row->nviews = 0;
    }
    return rc;
}

int sw_cmd_compare(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER;
    sw_error err = { { 0 }, 0 };
    const char *datasets[MAX_DATASETS];
    int nds = 0, bench = 0, save = 0, image_auto = 1;
    double explain_db = SW_COMPARE_EXPLAIN_DB;
    /* our own flags first: --bench, --save-images, --explain-below, repeated --dataset */
    char **rest = calloc((size_t)argc + 1, sizeof *rest);
    if (!rest)
        return 1;
    int nr = 0;
    rest[nr++] = argv[0];
    int i = 1;
    if (i < argc && !strcmp(argv[i], "volpack"))
        i++;
    else if (!(i < argc && (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")))) {
        free(rest);
        sw_error_usage(&err, "expected 'compare volpack' (the only reference renderer so far)");
        return sw_cmd_fail("compare", &err);
    }
    for (; i < argc; i++) {
        if (!strcmp(argv[i], "--bench"))
            bench = 1;
        else if (!strcmp(argv[i], "--save-images"))
            save = 1;
        else if (!strcmp(argv[i], "--explain-below") && i + 1 < argc) {
            char *end;
            explain_db = strtod(argv[++i], &end);
            if (*end || end == argv[i] || !(explain_db >= 0 && explain_db < 1000)) {
                free(rest);
                sw_error_usage(&err, "--explain-below: '%s' is not a PSNR in dB (0..999; 0: no explanation)", argv[i]);
                return sw_cmd_fail("compare", &err);
            }
        }
        else if (!strcmp(argv[i], "--dataset") && i + 1 < argc) {
            if (nds >= MAX_DATASETS) {
                free(rest);
                sw_error_usage(&err, "--dataset: at most %d datasets", MAX_DATASETS);
                return sw_cmd_fail("compare", &err);
            }
            datasets[nds++] = argv[++i];
        } else {
            if (!strcmp(argv[i], "--size"))
                image_auto = 0;
            rest[nr++] = argv[i];
        }
    }
    sw_opts o;
    sw_opts_default(&o);
    o.frames = 8;
    o.step = 15;
    int rc = sw_opts_parse(&o, groups, nr, rest, NULL, &err);
    free(rest);
    if (rc == 1) {
        sw_opts_usage("compare volpack", groups,
                      "[--dataset NAME[@N]]... [--bench] [--explain-below DB] [--save-images] [options]",
                      "Renders the same views with VolPack (libvolpack1-dev, linked in) and with\n"
                      "shearbench's serial renderer: same transfer function, shading and depth cueing.\n"
                      "Prints ms/frame of both (medians and quartiles, one warm-up frame), their\n"
                      "ratio, and the PSNR between the images. Image size defaults to twice the\n"
                      "largest dimension. Views where the two differ (PSNR below --explain-below)\n"
                      "are explained: both images' PSNR against the reference ray caster (step 0.25,\n"
                      "min voxel opacity 0, as `shearbench accuracy`), so the table says which of the\n"
                      "two is nearer the truth.\n"
                      "  --dataset NAME[@N]  a dataset (repeatable, up to 16); @N: N frames of it over the\n"
                      "                      arc the others cover (--frames x --step degrees)\n"
                      "  --bench             the benchmark of `make bench-serial` (with --frames 60 --step 3)\n"
                      "  --explain-below DB  explain views below DB dB (default 35; 0: none)\n"
                      "  --save-images       write compare-NAME-volpack.png and -shearbench.png of frame 0");
        return 0;
    }
    if (rc < 0)
        return sw_cmd_fail("compare", &err);
    if (nds == 0)
        datasets[nds++] = o.dataset;
    for (int d = 0; d < nds; d++) {   /* every spec checked before any output */
        char name[1024];
        if (dataset_frames(datasets[d], name, sizeof name, &err) < 0)
            return sw_cmd_fail("compare", &err);
    }
    printf("%-16s %-13s %-9s %6s | %-23s | %-23s | %-19s | %6s | %8s %8s\n", "dataset", "dims", "image",
           "frames", "volpack ms (q1-q3)", "shearbench ms (q1-q3)", "ratio (q1-q3)", "cpu", "PSNR min", "PSNR med");
    int status = 0;
    cmp_row rows[MAX_DATASETS];
    int nrows = 0;
    for (int d = 0; d < nds; d++) {
        cmp_row *row = &rows[nrows];
        char name[1024];
        sw_opts od = o;
        const int nf = dataset_frames(datasets[d], name, sizeof name, &err);
        if (nf > 0) {
            od.step = o.step * o.frames / nf;
            od.frames = nf;
        }
        if (compare_one(name, &od, image_auto, save, explain_db, row, &err) != 0) {
            status = sw_cmd_fail("compare", &err);
            break;
        }
        nrows++;
        char dims[32], img[32], vps[48], sbs[48], rts[48];
        snprintf(dims, sizeof dims, "%dx%dx%d", row->dim[0], row->dim[1], row->dim[2]);
        snprintf(img, sizeof img, "%dx%d", row->w, row->h);
        snprintf(vps, sizeof vps, "%.3f (%.3f-%.3f)", row->vp_ms, row->vp_ms_lo, row->vp_ms_hi);
        snprintf(sbs, sizeof sbs, "%.3f (%.3f-%.3f)", row->sw_ms, row->sw_ms_lo, row->sw_ms_hi);
        snprintf(rts, sizeof rts, "%.3f (%.3f-%.3f)", row->sw_ms / row->vp_ms, row->ratio_lo, row->ratio_hi);
        printf("%-16s %-13s %-9s %6d | %-23s | %-23s | %-19s | %6.3f | %8.2f %8.2f\n", row->name, dims, img,
               row->frames, vps, sbs, rts, row->sw_cpu_ms / row->vp_cpu_ms, row->psnr_min, row->psnr_med);
        fflush(stdout);
    }
    if (!status)
        printf("(ms: medians of the per-frame times of VolPack and shearbench rendered side by side, frame by\n"
               " frame, one warm-up frame each; ratio = shearbench / VolPack of the medians, in brackets the\n"
               " quartiles of the per-frame ratios; cpu = the same ratio of thread CPU times)\n");
    int nexp = 0;
    for (int d = 0; d < nrows; d++)
        nexp += rows[d].nviews;
    if (nexp > 0) {
        printf("\nViews below %g dB against VolPack, and each image's PSNR against the reference ray caster\n"
               "(step %g, min voxel opacity 0, no early ray termination):\n", explain_db, SW_COMPARE_REF_STEP);
        printf("%-16s %5s %9s %11s %11s %11s   %s\n", "dataset", "frame", "view", "SB vs VP dB", "VP vs ref",
               "SB vs ref", "nearer the reference");
        for (int d = 0; d < nrows; d++)
            for (int k = 0; k < rows[d].nviews; k++) {
                const cmp_view *v = &rows[d].views[k];
                char ang[32];
                snprintf(ang, sizeof ang, "%+.0f deg", rows[d].step * v->frame);
                const double dt = v->sb_truth - v->vp_truth;
                printf("%-16s %5d %9s %11.2f %11.2f %11.2f   %s\n", rows[d].name, v->frame, ang, v->psnr, v->vp_truth,
                       v->sb_truth,
                       fabs(dt) < 0.05 ? "neither (within 0.05 dB)"
                       : dt > 0        ? "shearbench"
                                       : "VolPack");
            }
        printf("(view: the rotation about the vertical axis after the start view %s; the reference\n"
               " classifies as shearbench does, so where the two classify differently (VolPack gives the\n"
               " voxels on the volume's faces gradient 0) it sides with shearbench's classification)\n",
               o.view_spec);
    }
    if (bench && !status)
        printf("(goal: ratio <= 0.6 with PSNR min >= 30 dB, or shearbench nearer the truth where lower)\n");
    for (int d = 0; d < nrows; d++)
        free(rows[d].views);
    return status;
}

/* ---- VolPack for other commands (sw_compare.h) ---- */

struct sw_compare_vp {
    vp_ctx c;
};

sw_compare_vp *sw_compare_vp_new(const sw_volume *vol, const sw_render_opts *ro, sw_error *err)
{
    sw_compare_vp *vp = calloc(1, sizeof *vp);
    if (!vp) {
        sw_error_set(err, "out of memory setting up VolPack");
        return NULL;
    }
    if (vp_setup(&vp->c, vol, ro, err) != 0) {
        vp_free(&vp->c);
        free(vp);
        return NULL;
    }
    return vp;
}

int sw_compare_vp_render(sw_compare_vp *vp, const sw_view *view, sw_image *img, sw_error *err)
{
    if (vp_render(&vp->c, view, err) != 0)
        return -1;
    if (img)
        vp_to_image(&vp->c, img);
    return 0;
}

void sw_compare_vp_free(sw_compare_vp *vp)
{
    if (!vp)
        return;
    vp_free(&vp->c);
    free(vp);
}
