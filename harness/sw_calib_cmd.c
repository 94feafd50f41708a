/* shearbench calibrate: measure (or show) the busy-time model's constants. */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "sw_calib.h"
#include "sw_commands.h"
#include "sw_opts.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: shearbench calibrate [--dataset NAME] [--size N] [--frames N] [--counters SPEC] [--show]\n\n"
            "Measures the busy-time model on a cache-resident run (serial variant, one thread):\n"
            "ns per compositing work unit, ns per warped pixel, and CPI_ideal where instructions\n"
            "and cycles count. Saves it as the host's calibration (config dir, calib-HOST.json),\n"
            "which `run` and `matrix` record with every result (and measure on first need).\n"
            "Only a quiet host is calibrated: when the busy-host guard finds other work on the\n"
            "CPUs during the timed frames, it waits up to 10 s for a quiet host and tries again\n"
            "(3 attempts), then fails saying what the host was doing.\n\n"
            "  --dataset NAME   calibration dataset (default %s)\n"
            "  --size N         image side in pixels (default %d)\n"
            "  --frames N       timed frames after 4 warm-up frames (default %d)\n"
            "  --counters SPEC  auto|none|SET|EVENT,... for CPI_ideal (default auto)\n"
            "  --show           print the stored calibration, measure nothing\n"
            "  -h, --help       this text\n",
            SW_CALIB_DATASET, SW_CALIB_IMAGE, SW_CALIB_FRAMES);
}

static void print_calib(const sw_calib *c)
{
    char lab[64];
    sw_value_label(&c->cpi_ideal, lab, sizeof lab);
    printf("calibration: %s\n", c->path);
    printf("  ns per work unit    %.4f   (best frame; mean %.4f = %.6f s composite / %.0f units)\n",
           c->ns_per_unit, c->composite_s * 1e9 / c->units, c->composite_s, c->units);
    printf("  ns per warped pixel %.4f   (best frame; mean %.4f = %.6f s warp / %.0f pixels)\n",
           c->ns_per_warp_pixel, c->warp_s * 1e9 / c->warp_pixels, c->warp_s, c->warp_pixels);
    if (c->cpi_ideal.prov == SW_PROV_UNAVAILABLE)
        printf("  CPI_ideal           -        (%s)\n", lab);
    else
        printf("  CPI_ideal           %.4f   (%s)\n", c->cpi_ideal.v, lab);
    char d[512];
    sw_calib_describe(c, d, sizeof d);
    printf("  when %s on %s (%s)\n  build %s\n  how  %s\n", c->when, c->host, d, c->build, c->how);
}

int sw_cmd_calibrate(int argc, char **argv)
{
    static const struct option longopts[] = {
        { "dataset", required_argument, NULL, 'd' }, { "size", required_argument, NULL, 's' },
        { "frames", required_argument, NULL, 'f' },  { "counters", required_argument, NULL, 'c' },
        { "show", no_argument, NULL, 'S' },          { "help", no_argument, NULL, 'h' },
        { NULL, 0, NULL, 0 },
    };
    sw_error err = { { 0 }, 0 };
    char dataset[1024] = "", counters[256] = "auto";
    int size = 0, frames = 0, show = 0, c;
    optind = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":h", longopts, NULL)) != -1) {
        switch (c) {
        case 'd': snprintf(dataset, sizeof dataset, "%s", optarg); break;
        case 'c': snprintf(counters, sizeof counters, "%s", optarg); break;
        case 's':
            if (sw_parse_int("--size", optarg, 8, 4096, &size, &err) != 0)
                return sw_cmd_fail("calibrate", &err);
            break;
        case 'f':
            if (sw_parse_int("--frames", optarg, 1, 100000, &frames, &err) != 0)
                return sw_cmd_fail("calibrate", &err);
            break;
        case 'S': show = 1; break;
        case 'h': usage(stdout); return 0;
        case ':':
            sw_error_usage(&err, "option '%s' needs a value", argv[optind - 1]);
            return sw_cmd_fail("calibrate", &err);
        default:
            sw_error_usage(&err, "unknown option '%s'", argv[optind - 1]);
            return sw_cmd_fail("calibrate", &err);
        }
    }
    if (optind < argc) {
        sw_error_usage(&err, "unexpected argument '%s'", argv[optind]);
        return sw_cmd_fail("calibrate", &err);
    }
    char path[1024];
    if (sw_calib_path(path, sizeof path, &err) != 0)
        return sw_cmd_fail("calibrate", &err);
    sw_calib cal;
    if (show) {
        if (sw_calib_load(&cal, path, &err) != 0)
            return sw_cmd_fail("calibrate", &err);
        print_calib(&cal);
        return 0;
    }
    if (sw_calib_take(&cal, 3, 10.0, dataset, size, frames, counters, &err) != 0)
        return sw_cmd_fail("calibrate", &err);
    snprintf(cal.path, sizeof cal.path, "%s", path);
    print_calib(&cal);
    return 0;
}
