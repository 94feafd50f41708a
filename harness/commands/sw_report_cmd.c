/* shearbench report: tables, plots and an HTML page from results files. */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "sw_commands.h"
#include "sw_report.h"

static void usage(void)
{
    printf("usage: shearbench report RESULTS.jsonl... [--out DIR] [--profile FILE] [--no-plots]\n\n"
           "Rebuilds the speedup and time-breakdown tables from result records alone\n"
           "(shearbench matrix / run --json), prints them, and writes report.md,\n"
           "speedup.csv, breakdown.csv, gnuplot plots (SVG and PNG) and one\n"
           "self-contained report.html into DIR (default: report/ next to the first\n"
           "results file).\n\n"
           "options:\n"
           "      --out DIR        output folder\n"
           "      --profile FILE   also plot a --dump-profile CSV (per-row profile,\n"
           "                       cumulative curve, partition boundaries)\n"
           "      --no-plots       tables only\n"
           "  -h, --help           this text\n");
}

int sw_cmd_report(int argc, char **argv)
{
    static const struct option lo[] = {
        { "out", required_argument, NULL, 'O' }, { "profile", required_argument, NULL, 'P' },
        { "no-plots", no_argument, NULL, 'N' },  { "help", no_argument, NULL, 'h' },
        { NULL, 0, NULL, 0 },
    };
    sw_error err = { { 0 }, 0 };
    sw_report_opts ro = { 0 };
    int c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":h", lo, NULL)) != -1) {
        switch (c) {
        case 'O': ro.out_dir = optarg; break;
        case 'P': ro.profile_csv = optarg; break;
        case 'N': ro.no_plots = 1; break;
        case 'h': usage(); return 0;
        case ':':
            sw_error_usage(&err, "option '%s' needs a value", argv[optind - 1]);
            return sw_cmd_fail("report", &err);
        default:
            sw_error_usage(&err, "unknown option '%s' (see --help)", argv[optind - 1]);
            return sw_cmd_fail("report", &err);
        }
    }
    if (optind >= argc) {
        sw_error_usage(&err, "missing RESULTS.jsonl (one or more results files)");
        return sw_cmd_fail("report", &err);
    }
    char dir[1200];
    if (!ro.out_dir) {
        const char *first = argv[optind], *slash = strrchr(first, '/');
        if (slash)
            snprintf(dir, sizeof dir, "%.*s/report", (int)(slash - first), first);
        else
            snprintf(dir, sizeof dir, "report");
        ro.out_dir = dir;
    }
    sw_report_summary sum;
    if (sw_report_build((const char *const *)argv + optind, argc - optind, &ro, &sum, &err) != 0)
        return sw_cmd_fail("report", &err);
    if (sum.warnings[0])
        fprintf(stderr, "%s", sum.warnings);
    printf("report: %d records (%d ok, %d failed)%s\n", sum.records, sum.ok, sum.failed,
           sum.skipped_lines ? ", some lines skipped (see above)" : "");
    fputs(sum.terminal ? sum.terminal : "", stdout);
    if (sum.plots_skipped[0])
        printf("\nplots skipped: %s\n", sum.plots_skipped);
    else
        printf("\n%d plot files in %s/plots\n", sum.plots, ro.out_dir);
    printf("tables: %s/report.md, %s/speedup.csv, %s/breakdown.csv\n", ro.out_dir, ro.out_dir, ro.out_dir);
    printf("HTML report: %s\n", sum.html);
    sw_report_summary_free(&sum);
    return 0;
}
