/*
 * shearbench compare volpack: one row per dataset from sw_compare_volpack
 * (harness/sw_compare.c): ms/frame of VolPack and of shearbench's serial
 * renderer with quartiles, their ratio, PSNR between the images per view,
 * and the views below --explain-below explained against the reference ray
 * caster.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_build_info.h"
#include "sw_commands.h"
#include "sw_compare.h"
#include "sw_opts.h"
#include "sw_util.h"

#define MAX_DATASETS 16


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


/* --csv FILE: its folder must exist and be writable before the
 * renders start (the file itself is written at the end, whole). */
static int csv_check(const char *path, sw_error *err)
{
    char dir[4096];
    const char *slash = strrchr(path, '/');
    if (!*path || (slash && !slash[1]))
        return sw_error_usage(err, "--csv '%s': not a file name", path);
    if ((size_t)snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - path) : 1, slash ? path : ".") >= sizeof dir)
        return sw_error_usage(err, "--csv '%s': path too long", path);
    if (!dir[0])
        snprintf(dir, sizeof dir, "/");
    if (access(dir, W_OK | X_OK) != 0)
        return sw_error_usage(err, "--csv '%s': folder '%s' is not writable or does not exist", path, dir);
    return 0;
}

/* The table as CSV (one row a dataset, the build in every row), written
 * atomically: a failed write leaves no file. */
static int csv_write(const char *path, const sw_compare_row *rows, int n, sw_error *err)
{
    char *buf = NULL, build[512];
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f)
        return sw_error_set(err, "%s: out of memory", path);
    sw_build_info_line(sw_build_info_get(), build, sizeof build);
    for (char *c = build; *c; c++)
        if (*c == '"')
            *c = '\'';
    fprintf(f, "dataset,dims,image,frames,volpack_ms,volpack_q1,volpack_q3,shearbench_ms,shearbench_q1,"
               "shearbench_q3,ratio,ratio_q1,ratio_q3,cpu_ratio,psnr_min,psnr_med,views_explained,"
               "shearbench_nearer,build\n");
    for (int d = 0; d < n; d++) {
        const sw_compare_row *r = &rows[d];
        int nearer = 0;
        for (int k = 0; k < r->nviews; k++)
            nearer += r->views[k].sb_truth - r->views[k].vp_truth >= 0.05;
        fprintf(f, "\"%s\",%dx%dx%d,%dx%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.2f,%.2f,%d,%d,\"%s\"\n",
                r->name, r->dim[0], r->dim[1], r->dim[2], r->w, r->h, r->frames, r->vp_ms, r->vp_ms_lo, r->vp_ms_hi,
                r->sw_ms, r->sw_ms_lo, r->sw_ms_hi, r->sw_ms / r->vp_ms, r->ratio_lo, r->ratio_hi,
                r->sw_cpu_ms / r->vp_cpu_ms, r->psnr_min, r->psnr_med, r->nviews, nearer, build);
    }
    if (fclose(f) != 0) {
        free(buf);
        return sw_error_set(err, "%s: out of memory", path);
    }
    int rc = sw_write_file_atomic(path, buf, len, err);
    free(buf);
    return rc;
}

int sw_cmd_compare(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER;
    sw_error err = { { 0 }, 0 };
    const char *datasets[MAX_DATASETS];
    int nds = 0, bench = 0, save = 0, image_auto = 1;
    const char *csv = NULL;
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
        else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
            csv = argv[++i];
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
                      "[--dataset NAME[@N]]... [--bench] [--explain-below DB] [--save-images] [--csv FILE] [options]",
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
                      "  --save-images       write compare-NAME-volpack.png and -shearbench.png of frame 0\n"
                      "  --csv FILE          also write the table as CSV (one row a dataset, with the build),\n"
                      "                      whole at the end: nothing when a dataset fails");
        return 0;
    }
    if (rc < 0)
        return sw_cmd_fail("compare", &err);
    if (nds == 0)
        datasets[nds++] = o.dataset;
    if (csv && csv_check(csv, &err) != 0)
        return sw_cmd_fail("compare", &err);
    for (int d = 0; d < nds; d++) {   /* every spec checked before any output */
        char name[1024];
        if (dataset_frames(datasets[d], name, sizeof name, &err) < 0)
            return sw_cmd_fail("compare", &err);
    }
    printf("%-16s %-13s %-9s %6s | %-23s | %-23s | %-19s | %6s | %8s %8s\n", "dataset", "dims", "image",
           "frames", "volpack ms (q1-q3)", "shearbench ms (q1-q3)", "ratio (q1-q3)", "cpu", "PSNR min", "PSNR med");
    int status = 0;
    sw_compare_row rows[MAX_DATASETS];
    int nrows = 0;
    for (int d = 0; d < nds; d++) {
        sw_compare_row *row = &rows[nrows];
        char name[1024];
        sw_opts od = o;
        const int nf = dataset_frames(datasets[d], name, sizeof name, &err);
        if (nf > 0) {
            od.step = o.step * o.frames / nf;
            od.frames = nf;
        }
        if (sw_compare_volpack(name, &od, image_auto, save, explain_db, row, &err) != 0) {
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
                const sw_compare_view *v = &rows[d].views[k];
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
    if (csv && !status) {
        if (csv_write(csv, rows, nrows, &err) != 0)
            status = sw_cmd_fail("compare", &err);
        else
            printf("table: %s\n", csv);
    }
    for (int d = 0; d < nrows; d++)
        free(rows[d].views);
    return status;
}
