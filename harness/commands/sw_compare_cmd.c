/*
 * shearbench compare volpack: one row per dataset from sw_compare_volpack
 * (harness/sw_compare.c): ms/frame of VolPack and of shearbench's serial
 * renderer, their ratio, and PSNR between the images per view.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_commands.h"
#include "sw_compare.h"
#include "sw_opts.h"

#define MAX_DATASETS 8

int sw_cmd_compare(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER;
    sw_error err = { { 0 }, 0 };
    const char *datasets[MAX_DATASETS];
    int nds = 0, bench = 0, save = 0, image_auto = 1;
    /* our own flags first: --bench, --save-images, repeated --dataset */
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
        sw_opts_usage("compare volpack", groups, "[--dataset NAME]... [--bench] [--save-images] [options]",
                      "Renders the same views with VolPack (libvolpack1-dev, linked in) and with\n"
                      "shearbench's serial renderer: same classification, shading and depth cueing.\n"
                      "Prints ms/frame of both (medians, one warm-up frame), their ratio, and the\n"
                      "PSNR between the images. Image size defaults to twice the largest dimension.\n"
                      "  --bench        the benchmark of `make bench-serial` (use with --frames 60 --step 3)\n"
                      "  --save-images  write compare-NAME-volpack.png and -shearbench.png of frame 0");
        return 0;
    }
    if (rc < 0)
        return sw_cmd_fail("compare", &err);
    if (nds == 0)
        datasets[nds++] = o.dataset;
    printf("%-16s %-13s %-9s %6s %12s %14s %7s | %9s %9s %7s | %8s %8s\n", "dataset", "dims", "image",
           "frames", "volpack ms", "shearbench ms", "ratio", "vp cpu", "sb cpu", "ratio", "PSNR min",
           "PSNR med");
    int status = 0;
    for (int d = 0; d < nds; d++) {
        sw_compare_row row;
        if (sw_compare_volpack(datasets[d], &o, image_auto, save, &row, &err) != 0) {
            status = sw_cmd_fail("compare", &err);
            break;
        }
        char dims[32], img[32];
        snprintf(dims, sizeof dims, "%dx%dx%d", row.dim[0], row.dim[1], row.dim[2]);
        snprintf(img, sizeof img, "%dx%d", row.w, row.h);
        printf("%-16s %-13s %-9s %6d %12.3f %14.3f %7.3f | %9.3f %9.3f %7.3f | %8.2f %8.2f\n", row.name, dims,
               img, row.frames, row.vp_ms, row.sw_ms, row.sw_ms / row.vp_ms, row.vp_cpu_ms, row.sw_cpu_ms,
               row.sw_cpu_ms / row.vp_cpu_ms, row.psnr_min, row.psnr_med);
        fflush(stdout);
    }
    if (bench && !status)
        printf("(ratio = shearbench / VolPack, medians of per-frame wall and thread-CPU times measured\n"
               " side by side, one warm-up frame each; target <= 0.67 with PSNR >= 30 dB)\n");
    return status;
}
