/* shearbench datasets list | info NAME|PATH */
#include "sw_commands.h"
#include "sw_dataset.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int fail(const sw_error *err)
{
    return sw_cmd_fail("datasets", err);
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: shearbench datasets list\n"
            "       shearbench datasets info NAME|PATH\n\n"
            "list   the catalog: name, dims, voxel type, where it comes from, whether a\n"
            "       derived volume is in the cache ($XDG_CACHE_HOME/shearbench/volumes)\n"
            "info   load a catalog volume or a file (.den, .nii[.gz], .mhd, .nhdr, .nrrd,\n"
            "       a directory or printf pattern of 2D slices) and describe it\n\n"
            "Parametric names: phantom-ct-N, empty-N, solid-N, voxel-N, checker-N, slab-N,\n"
            "noise-N, shell-N, where N is a size (64) or XxYxZ (64x64x3).\n");
}

static int print_entry(const sw_dataset_entry *e, void *ctx)
{
    (void)ctx;
    char dims[32], cache[16];
    if (e->parametric)
        snprintf(dims, sizeof dims, "N | XxYxZ");
    else
        snprintf(dims, sizeof dims, "%dx%dx%d", e->dim[0], e->dim[1], e->dim[2]);
    if (e->parametric && e->kind == SW_DS_HARD && strcmp(e->path, "noise") != 0) {
        snprintf(cache, sizeof cache, "never");
    } else if (e->parametric) {
        snprintf(cache, sizeof cache, "N>=256");
    } else {
        sw_error err;
        int s = sw_dataset_cache_state(e->name, NULL, 0, &err);
        snprintf(cache, sizeof cache, "%s",
                 s < 0 ? "unavailable" : s == SW_CACHE_HIT ? "yes" : s == SW_CACHE_MISS ? "no" : "-");
    }
    printf("%-15s %-14s %-7s %-8s %s — %s\n", e->name, dims, sw_voxel_type_name(e->type), cache,
           e->origin, e->description);
    return 0;
}

static int cmd_list(void)
{
    printf("%-15s %-14s %-7s %-8s %s\n", "name", "dims", "type", "cached", "source — description");
    sw_dataset_list(print_entry, NULL);
    printf("\ncached: yes/no for derived volumes, '-' for files read in place, 'never' for\n"
           "generators cheaper to rerun than to read back.\n");
    return 0;
}

static double voxel_value(const sw_volume *v, size_t i)
{
    switch (v->type) {
    case SW_VOX_U8: return ((const uint8_t *)v->data)[i];
    case SW_VOX_U16: return ((const uint16_t *)v->data)[i];
    case SW_VOX_F32: return ((const float *)v->data)[i];
    }
    return 0;
}

static int cmd_info(const char *spec)
{
    sw_volume v;
    sw_error err = { 0 };
    char cpath[4096] = "";
    int cstate = SW_CACHE_NOT_DERIVED;
    const sw_dataset_entry *e;
    if (sw_dataset_find(spec, &e, NULL, &err) == 1) {
        cstate = sw_dataset_cache_state(spec, cpath, sizeof cpath, &err);
        if (cstate < 0)
            cstate = SW_CACHE_NOT_DERIVED;
    }
    uint64_t t0 = sw_now_ns();
    if (sw_dataset_load(spec, &v, &err) != 0)
        return fail(&err);
    double ms = (double)(sw_now_ns() - t0) / 1e6;
    size_t n = sw_volume_voxels(&v), nz = 0, hist[8] = { 0 };
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        double x = voxel_value(&v, i);
        nz += x != 0;
        lo = x < lo ? x : lo;
        hi = x > hi ? x : hi;
        hist[sw_volume_scalar8(&v, i) / 32]++;
    }
    size_t bytes = n * sw_voxel_size(v.type);
    printf("name        %s\n", v.name);
    printf("source      %s\n", v.source);
    printf("dims        %d x %d x %d (%zu voxels, %.1f MiB)\n", v.dim[0], v.dim[1], v.dim[2], n,
           (double)bytes / (1024.0 * 1024.0));
    printf("type        %s\n", sw_voxel_type_name(v.type));
    printf("spacing     %g x %g x %g\n", v.spacing[0], v.spacing[1], v.spacing[2]);
    printf("range       %g .. %g (mapped onto 0..255 for classification)\n", v.range[0],
           v.range[1]);
    printf("data        min %g, max %g\n", lo, hi);
    printf("grad_scale  %g\n", v.grad_scale);
    printf("checksum    %016llx\n", (unsigned long long)v.checksum);
    printf("non-zero    %.2f%% of voxels (%zu)\n", n ? 100.0 * (double)nz / (double)n : 0.0, nz);
    printf("histogram   classification scalar in 8 bins of 32:");
    for (int b = 0; b < 8; b++)
        printf(" %.1f%%", n ? 100.0 * (double)hist[b] / (double)n : 0.0);
    printf("\n");
    if (cstate != SW_CACHE_NOT_DERIVED)
        printf("cache       %s %s\n", cstate == SW_CACHE_HIT ? "read from" : "built, written to",
               cpath);
    printf("load time   %.1f ms\n", ms);
    sw_volume_free(&v);
    return 0;
}

int sw_cmd_datasets(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help")) {
        usage(stdout);
        return 0;
    }
    for (int i = 2; i < argc; i++)
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
            usage(stdout);
            return 0;
        }
    if (!strcmp(argv[1], "list")) {
        if (argc != 2) {
            sw_error err;
            sw_error_usage(&err, "list takes no arguments (got '%s')", argv[2]);
            return fail(&err);
        }
        return cmd_list();
    }
    if (!strcmp(argv[1], "info")) {
        if (argc != 3) {
            sw_error err;
            sw_error_usage(&err, "info takes one NAME or PATH");
            return fail(&err);
        }
        return cmd_info(argv[2]);
    }
    sw_error err;
    sw_error_usage(&err, "unknown action '%s' (use list or info)", argv[1]);
    return fail(&err);
}
