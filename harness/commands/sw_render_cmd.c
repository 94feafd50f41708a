/* shearbench render: frames of a dataset to image files. */
#include <stdio.h>
#include <string.h>

#include "sw_commands.h"
#include "sw_dataset.h"
#include "sw_image.h"
#include "sw_opts.h"
#include "sw_render.h"
#include "sw_run.h"
#include "sw_variants.h"

/* Output name for frame n: a %d in the name takes the frame number; with
 * several frames and no %d, "_NNNN" goes before the extension. */
static int frame_path(const char *pattern, int frames, int n, char *out, size_t len, sw_error *err)
{
    const char *pct = strstr(pattern, "%d");
    int w;
    if (pct) {
        w = snprintf(out, len, "%.*s%d%s", (int)(pct - pattern), pattern, n, pct + 2);
    } else if (frames > 1) {
        const char *dot = strrchr(pattern, '.');
        if (!dot)
            dot = pattern + strlen(pattern);
        w = snprintf(out, len, "%.*s_%04d%s", (int)(dot - pattern), pattern, n, dot);
    } else {
        w = snprintf(out, len, "%s", pattern);
    }
    if (w < 0 || (size_t)w >= len)
        return sw_error_usage(err, "-o '%s': path too long", pattern);
    return 0;
}

int sw_image_ext_ok(const char *path);
int sw_image_ext_ok(const char *path)
{
    const char *dot = strrchr(path, '.');
    return dot && (!strcmp(dot, ".exr") || !strcmp(dot, ".png"));
}

int sw_cmd_render(int argc, char **argv)
{
    static const int groups = SW_OPT_RENDER | SW_OPT_PARALLEL | SW_OPT_OUTPUT;
    sw_opts o;
    sw_error err = { { 0 }, 0 };
    sw_opts_default(&o);
    int rc = sw_opts_parse(&o, groups, argc, argv, NULL, &err);
    if (rc == 1) {
        sw_opts_usage("render", groups, "--dataset NAME|PATH [options] -o out.exr|out.png",
                      "Renders frames of a volume with the shear-warp renderer and writes them as\n"
                      "float RGBA OpenEXR or 8-bit PNG. Every variant and thread count gives the\n"
                      "same image, bit for bit.");
        return 0;
    }
    if (rc < 0)
        return sw_cmd_fail("render", &err);
    if (!o.output[0]) {
        sw_error_usage(&err, "no output file: give -o out.exr or -o out.png");
        return sw_cmd_fail("render", &err);
    }
    if (!sw_image_ext_ok(o.output)) {
        sw_error_usage(&err, "-o '%s': the name must end in .exr or .png", o.output);
        return sw_cmd_fail("render", &err);
    }
    sw_variant_config vc;
    if (sw_variant_config_from_opts(&vc, &o, &err) != 0)
        return sw_cmd_fail("render", &err);
    sw_volume vol;
    if (sw_dataset_load(o.dataset, &vol, &err) != 0)
        return sw_cmd_fail("render", &err);
    sw_renderer r;
    if (sw_renderer_init(&r, &vol, &o.render, &err) != 0) {
        sw_volume_free(&vol);
        return sw_cmd_fail("render", &err);
    }
    sw_volume_free(&vol);
    sw_engine *eng = sw_engine_create(&r, &vc, &err);
    if (!eng) {
        sw_renderer_free(&r);
        return sw_cmd_fail("render", &err);
    }
    int status = 0;
    for (int n = 0; n < o.frames && !status; n++) {
        sw_view view;
        char path[1200];
        sw_view_for_frame(&o.view, o.step, n, &view);
        if (sw_engine_render(eng, &view, &err) != 0 ||
            frame_path(o.output, o.frames, n, path, sizeof path, &err) != 0) {
            status = sw_cmd_fail("render", &err);
            break;
        }
        sw_image img = { r.opts.image_w, r.opts.image_h, r.final };
        if (sw_image_write(path, &img, &err) != 0) {
            status = sw_cmd_fail("render", &err);
            break;
        }
        if (!o.quiet)
            printf("%s  frame %d  checksum %016llx\n", path, n,
                   (unsigned long long)sw_image_checksum(&img));
    }
    sw_engine_destroy(eng);
    sw_renderer_free(&r);
    return status;
}
