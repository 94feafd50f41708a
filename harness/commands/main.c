/* shearbench — the command: dispatches to subcommands (harness/commands/sw_commands.h). */
#include <stdio.h>
#include <string.h>

#include "sw_build_info.h"
#include "sw_commands.h"

/* Subcommands that are built. Add a line here when a new one lands. */
static const sw_command commands[] = {
    { "render",   "render frames of a dataset to images (EXR/PNG)", sw_cmd_render },
    { "run",      "time a variant over an animation, with sync breakdown", sw_cmd_run },
    { "compare",  "compare against VolPack: time and PSNR side by side", sw_cmd_compare },
    { "probe",    "measure caches, latency, bandwidth and which counters work", sw_cmd_probe },
    { "datasets", "list the dataset catalog or describe a volume", sw_cmd_datasets },
    { "sim",      "simulate P processors of a machine: misses by class, simulated time", sw_cmd_sim },
    { "matrix",   "run a benchmark matrix file into JSON Lines records", sw_cmd_matrix },
    { "report",   "speedup and breakdown tables, plots, HTML from results", sw_cmd_report },
    { "calibrate", "measure the busy-time model (ns per work unit, CPI_ideal) for this host", sw_cmd_calibrate },
    { "tune",     "find the best chunk size on this host and store it", sw_cmd_tune },
    { "accuracy", "error vs time: ray caster reference, thresholds, VolPack, profiling", sw_cmd_accuracy },
};

static void usage(FILE *f)
{
    fprintf(f, "usage: shearbench COMMAND [options]   (shearbench COMMAND --help for more)\n\n"
               "Parallel shear-warp volume rendering as a memory-hierarchy benchmark.\n"
               "shearbench --version says which build it is.\n\n"
               "commands:\n");
    for (size_t i = 0; i < SW_ARRAY_LEN(commands); i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].summary);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "--version")) {
        /* which build this is: what every record's host.build says */
        char line[512];
        sw_build_info_line(sw_build_info_get(), line, sizeof line);
        printf("shearbench: %s\n", line);
        return 0;
    }
    for (size_t i = 0; i < SW_ARRAY_LEN(commands); i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "shearbench: unknown command '%s'\n\n", argv[1]);
    usage(stderr);
    return 2;
}
