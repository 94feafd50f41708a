/* shearbench probe — measures this host's memory hierarchy and saves the
 * host description (harness/sw_probe.h). */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_commands.h"
#include "sw_counters.h"
#include "sw_probe.h"
#include "sw_probe_machine.h"

static void usage(FILE *f)
{
    fprintf(f,
        "usage: shearbench probe [--max-size BYTES] [--quick] [--json FILE] [--no-save]\n"
        "\n"
        "Measures this host: topology and caches (hwloc), timer resolution, which\n"
        "perf_event counters open, load-to-use latency by a dependent pointer chase\n"
        "over working sets from 4 KiB to --max-size in steps of 2x, and sustained\n"
        "STREAM copy/triad bandwidth with 1 and all threads. The result is saved as\n"
        "the host description $XDG_CONFIG_HOME/shearbench/host-HOSTNAME.json, which\n"
        "results and reports read.\n"
        "\n"
        "options:\n"
        "  --max-size BYTES  largest working set of the latency sweep (suffix K, M, G\n"
        "                    = KiB, MiB, GiB; default 1G, 64M with --quick)\n"
        "  --quick           a probe of a few seconds: fewer loads and repetitions,\n"
        "                    32 MiB bandwidth arrays\n"
        "  --json FILE       also write the description to FILE ('-': stdout)\n"
        "  --no-save         do not save the host description\n"
        "  -h, --help        this help\n");
}

static int parse_bytes(const char *s, uint64_t *out)
{
    char *end;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || end == s || s[0] == '-')
        return -1;
    uint64_t mul = 1;
    if (*end) {
        switch (*end) {
        case 'k': case 'K': mul = 1ull << 10; break;
        case 'm': case 'M': mul = 1ull << 20; break;
        case 'g': case 'G': mul = 1ull << 30; break;
        default: return -1;
        }
        end++;
        if (*end == 'i')
            end++;
        if (*end == 'B' || *end == 'b')
            end++;
        if (*end)
            return -1;
    }
    if (v > UINT64_MAX / mul)
        return -1;
    *out = v * mul;
    return 0;
}

static void show_progress(void *ctx, const char *what)
{
    (void)ctx;
    fprintf(stderr, "\r\033[Kprobe: %s ...", what);
    fflush(stderr);
}

static void print_host(const sw_host *h)
{
    printf("host        %s\n", h->hostname);
    printf("cpu         %s (%s, family %d, model %d, stepping %d)\n", h->cpu_model, h->cpu_vendor,
           h->cpu_family, h->cpu_model_id, h->cpu_stepping);
    printf("topology    %d package%s, %d core%s, %d logical CPU%s, %d NUMA node%s (%s)\n",
           h->packages, h->packages == 1 ? "" : "s", h->physical_cores, h->physical_cores == 1 ? "" : "s",
           h->logical_cpus, h->logical_cpus == 1 ? "" : "s", h->numa_nodes, h->numa_nodes == 1 ? "" : "s",
           h->numa_source);
    printf("kernel      %s\n", h->kernel);
    printf("build       %s, flags: %s, commit %s%s%s%s, build %s\n", h->compiler, h->build_flags, h->commit,
           h->dirty > 0 ? " (dirty " : h->dirty < 0 ? " (dirty state unknown" : "", h->dirty > 0 ? h->dirty_hash : "",
           h->dirty ? ")" : "", h->build_id[0] ? h->build_id : "unknown");
    printf("timer       clock_getres %.0f ns, smallest step seen %.0f ns, %.1f ns per read\n",
           h->timer_res_ns, h->timer_min_delta_ns, h->timer_call_ns);
    if (h->paranoid_unavailable[0])
        printf("perf_event_paranoid unavailable: %s\n", h->paranoid_unavailable);
    else
        printf("perf_event_paranoid %d\n", h->perf_event_paranoid);

    printf("\ncaches (hwloc)\n  %-5s %10s %6s %8s %10s %6s\n", "level", "size", "line", "ways", "shared by", "count");
    for (int i = 0; i < h->ncaches; i++) {
        const sw_host_cache *c = &h->caches[i];
        char name[16], size[32], ways[16];
        sw_host_cache_name(c, name, sizeof name);
        sw_probe_format_bytes(c->size, size, sizeof size);
        if (c->assoc < 0)
            snprintf(ways, sizeof ways, "full");
        else if (c->assoc == 0)
            snprintf(ways, sizeof ways, "?");
        else
            snprintf(ways, sizeof ways, "%d", c->assoc);
        printf("  %-5s %10s %6u %8s %6d PU%s %6d\n", name, size, c->line, ways, c->shared_pus,
               c->shared_pus == 1 ? " " : "s", c->count);
    }
    if (h->ncaches == 0)
        printf("  (hwloc reports no caches)\n");
}

/* What the harness's counter layer (harness/sw_counters.h) makes of this
 * host with --counters auto: the set it picks and, per event, what opens. */
static void print_counter_sets(void)
{
    sw_counters *ctx = malloc(sizeof *ctx);
    sw_counter_group *g = malloc(sizeof *g);
    char *buf = malloc(16384);
    sw_error err = { .msg = "", .usage = 0 };
    if (!ctx || !g || !buf) {
        printf("  (out of memory)\n");
    } else if (sw_counters_setup(ctx, "auto", NULL, &err) != 0) {
        printf("  --counters auto: %s\n", err.msg);
    } else {
        int opened = sw_counters_open(ctx, g, &err) == 0;
        sw_counters_describe(ctx, opened ? g : NULL, buf, 16384);
        for (char *line = strtok(buf, "\n"); line; line = strtok(NULL, "\n"))
            printf("  %s\n", line);
        if (opened)
            sw_counters_close(g);
        else
            printf("  (group not opened in this thread: %s)\n", err.msg);
    }
    free(buf);
    free(g);
    free(ctx);
}

static void print_probe(const sw_host_probe *p)
{
    print_host(&p->host);

    printf("\ncounters (perf_event_open, this thread, user space)\n");
    for (int i = 0; i < p->ncounters; i++) {
        const sw_probe_counter *c = &p->counters[i];
        if (c->value)
            printf("  %-13s %-9s counts (%llu over a short loop)\n", c->event, c->type,
                   (unsigned long long)c->value);
        else
            printf("  %-13s %-9s %s\n", c->event, c->type, c->status);
    }
    printf("\ncounter sets (--counters auto, as the harness will use them)\n");
    print_counter_sets();

    char huge[64], total[32];
    sw_probe_format_bytes(p->huge_page_bytes, huge, sizeof huge);
    sw_probe_format_bytes(p->max_size, total, sizeof total);
    printf("\nlatency (dependent pointer chase, random cycle, one pointer per %zu-byte line,\n"
           "         %llu loads x %d repetitions, median; huge pages: %s%s of %s)\n",
           p->stride, (unsigned long long)p->loads, p->reps,
           p->huge_pages ? "requested, granted for " : "not available, ", huge, total);
    printf("  %12s %9s %9s %9s  %s\n", "working set", "ns/load", "min", "max", "fits in");
    for (int i = 0; i < p->npoints; i++) {
        const sw_probe_point *q = &p->points[i];
        char b[32];
        sw_probe_format_bytes(q->bytes, b, sizeof b);
        printf("  %12s %9.2f %9.2f %9.2f  %s\n", b, q->ns, q->ns_min, q->ns_max, q->fits);
    }

    printf("\nlatency per level (median over working sets from 2x the level below to half\n"
           "the level; 'shown': a plateau ends at 1/4..1 x the size and sets at 2-4x the\n"
           "size are >= 1.3x slower than it)\n");
    for (int i = 0; i < p->nlevels; i++) {
        const sw_probe_level *l = &p->levels[i];
        char size[32], a[32], b[32];
        if (l->size)
            sw_probe_format_bytes(l->size, size, sizeof size);
        else
            snprintf(size, sizeof size, "-");
        if (l->unavailable[0]) {
            printf("  %-5s %10s  unavailable: %s\n", l->name, size, l->unavailable);
            continue;
        }
        sw_probe_format_bytes(l->from_bytes, a, sizeof a);
        sw_probe_format_bytes(l->to_bytes, b, sizeof b);
        printf("  %-5s %10s %8.2f ns  (%s..%s, %d set%s)", l->name, size, l->ns, a, b, l->npoints,
               l->npoints == 1 ? "" : "s");
        if (l->shown == 1)
            printf("  shown, knee %.1fx", l->knee_ratio);
        else if (l->shown == 0 && l->knee_ratio > 0)
            printf("  NOT shown, knee %.2fx", l->knee_ratio);
        else if (l->shown == 0)
            printf("  NOT shown");
        printf("\n");
        if (l->note[0])
            printf("        note: %s\n", l->note);
    }

    printf("\nplateaus of the curve (found without hwloc)\n");
    for (int i = 0; i < p->nplateaus; i++) {
        const sw_probe_plateau *q = &p->plateaus[i];
        char a[32], b[32];
        sw_probe_format_bytes(q->from_bytes, a, sizeof a);
        sw_probe_format_bytes(q->to_bytes, b, sizeof b);
        printf("  %10s .. %-10s %8.2f ns  (ends inside %s)\n", a, b, q->ns, q->matches);
    }
    if (p->monotone)
        printf("  curve is monotone (no working set more than 15%% faster than a smaller one)\n");
    else {
        char b[32];
        sw_probe_format_bytes(p->worst_drop_bytes, b, sizeof b);
        printf("  curve is NOT monotone: %s is %.2fx faster than a smaller working set\n", b, p->worst_drop);
    }

    if (p->disturbed_points > 0)
        printf("  WARNING: %d of %d working sets were disturbed (median > 1.2x the fastest\n"
               "  repetition; load average %.2f at the start): other processes shared the\n"
               "  cores. Rerun on a quiet machine for a curve to trust.\n",
               p->disturbed_points, p->npoints, p->load_average);

    if (p->nbw) {
        printf("\nbandwidth (STREAM-like, best of %d, %s)\n", p->bw_reps, p->bw_note);
        for (int i = 0; i < p->nbw; i++)
            printf("  %-6s %2d thread%s %8.2f GB/s\n", p->bw[i].kernel, p->bw[i].threads,
                   p->bw[i].threads == 1 ? " " : "s", p->bw[i].gbps);
    }
    printf("\nprobe took %.1f s\n", p->seconds);
}

static int write_json(const char *path, const sw_host_probe *p, sw_error *err)
{
    json_t *j = sw_probe_to_json(p);
    char *text = j ? json_dumps(j, JSON_INDENT(2) | JSON_REAL_PRECISION(6)) : NULL;
    json_decref(j);
    if (!text)
        return sw_error_set(err, "cannot encode the host description as JSON");
    int rc = 0;
    if (!strcmp(path, "-")) {
        printf("%s\n", text);
    } else {
        rc = sw_write_file_atomic(path, text, strlen(text), err);
    }
    free(text);
    return rc;
}

int sw_cmd_probe(int argc, char **argv)
{
    static const struct option longopts[] = {
        { "max-size", required_argument, NULL, 'm' },
        { "quick",    no_argument,       NULL, 'q' },
        { "json",     required_argument, NULL, 'j' },
        { "no-save",  no_argument,       NULL, 'n' },
        { "help",     no_argument,       NULL, 'h' },
        { NULL, 0, NULL, 0 },
    };
    sw_error err = { .msg = "", .usage = 0 };
    uint64_t max_size = 0;
    int quick = 0, save = 1;
    const char *json_path = NULL;
    opterr = 0;
    optind = 1;
    int c;
    while ((c = getopt_long(argc, argv, ":h", longopts, NULL)) != -1) {
        switch (c) {
        case 'm':
            if (parse_bytes(optarg, &max_size) != 0 || max_size < 4096) {
                sw_error_usage(&err, "--max-size: '%s' is not a size of at least 4096 bytes (e.g. 64M, 1G)", optarg);
                return sw_cmd_fail("probe", &err);
            }
            break;
        case 'q': quick = 1; break;
        case 'j': json_path = optarg; break;
        case 'n': save = 0; break;
        case 'h': usage(stdout); return 0;
        case ':':
            sw_error_usage(&err, "option '%s' needs a value", argv[optind - 1]);
            return sw_cmd_fail("probe", &err);
        default:
            sw_error_usage(&err, "unknown option '%s' (see shearbench probe --help)", argv[optind - 1]);
            return sw_cmd_fail("probe", &err);
        }
    }
    if (optind < argc) {
        sw_error_usage(&err, "unexpected argument '%s' (see shearbench probe --help)", argv[optind]);
        return sw_cmd_fail("probe", &err);
    }

    sw_probe_options opt;
    sw_probe_options_default(&opt, quick);
    if (max_size)
        opt.max_size = max_size;
    if (isatty(STDERR_FILENO))
        opt.progress = show_progress;

    sw_host_probe *p = malloc(sizeof *p);
    if (!p) {
        sw_error_set(&err, "out of memory");
        return sw_cmd_fail("probe", &err);
    }
    int rc = sw_probe_run(&opt, p, &err);
    if (opt.progress)
        fprintf(stderr, "\r\033[K");
    if (rc != 0) {
        free(p);
        return sw_cmd_fail("probe", &err);
    }
    int to_stdout = json_path && !strcmp(json_path, "-");
    if (!to_stdout)
        print_probe(p);
    if (json_path && write_json(json_path, p, &err) != 0) {
        free(p);
        return sw_cmd_fail("probe", &err);
    }
    if (save) {
        char path[4096];
        if (sw_probe_save(p, path, sizeof path, &err) != 0) {
            free(p);
            return sw_cmd_fail("probe", &err);
        }
        fprintf(to_stdout ? stderr : stdout, "host description saved to %s\n", path);
        /* the simulator's `host` machine, as a machine file */
        if (sw_probe_machine_save(p, path, sizeof path, &err) != 0)
            fprintf(stderr, "shearbench probe: no host machine for the simulator: %s\n", err.msg);
        else
            fprintf(to_stdout ? stderr : stdout, "simulator machine 'host' saved to %s\n", path);
    }
    free(p);
    return 0;
}
