/* shearbench matrix: run a benchmark matrix file into DIR/results.jsonl. */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_commands.h"
#include "sw_matrix.h"
#include "sw_opts.h"
#include "sw_slurm.h"

typedef struct progress_ctx {
    int tty;
    int done_cells;
    double done_s;
} progress_ctx;

static void cell_label(const sw_matrix_cell *c, char *out, size_t n)
{
    char ch[48] = "";
    if (c->chunk)
        snprintf(ch, sizeof ch, " chunk=%d", c->chunk);
    else if (c->steal_chunk)
        snprintf(ch, sizeof ch, " steal=%d", c->steal_chunk);
    if (c->sim) {
        char geo[96] = "";
        if (c->cache_size)
            snprintf(geo + strlen(geo), sizeof geo - strlen(geo), " cache=%llu", (unsigned long long)c->cache_size);
        if (c->line)
            snprintf(geo + strlen(geo), sizeof geo - strlen(geo), " line=%u", c->line);
        if (c->assoc)
            snprintf(geo + strlen(geo), sizeof geo - strlen(geo), " assoc=%u", c->assoc);
        snprintf(out, n, "%.100s %s P=%d%s on %.100s%s (sim)", c->dataset, c->variant, c->threads, ch, c->machine,
                 geo);
        return;
    }
    snprintf(out, n, "%s %s P=%d%s", c->dataset, c->variant, c->threads, ch);
}

static void on_event(void *vctx, const sw_matrix_event *ev)
{
    progress_ctx *p = vctx;
    char label[400], what[440];
    cell_label(ev->cell, label, sizeof label);
    /* with rounds the same cell comes back once per round: say which */
    if (ev->rounds > 1)
        snprintf(what, sizeof what, "round %d/%d cell %s", ev->round, ev->rounds, label);
    else
        snprintf(what, sizeof what, "%s", label);
    if (!ev->finished) {
        if (p->tty) {
            /* ETA from the mean time of the runs so far (a run: one round of
             * one cell): crude, but cells of one matrix are of the same order */
            int width = 30, fill = (ev->index - 1) * width / (ev->total ? ev->total : 1);
            char bar[64];
            for (int i = 0; i < width; i++)
                bar[i] = i < fill ? '#' : '.';
            bar[width] = '\0';
            char eta[32] = "ETA --";
            if (p->done_cells > 0) {
                double left = p->done_s / p->done_cells * (ev->total - ev->index + 1);
                snprintf(eta, sizeof eta, "ETA %dm%02ds", (int)left / 60, (int)left % 60);
            }
            fprintf(stderr, "\r\033[K[%s] %d/%d %s  %s", bar, ev->index - 1, ev->total, eta, what);
            fflush(stderr);
        }
        return;
    }
    p->done_cells++;
    p->done_s += ev->cell_s;
    if (p->tty)
        fprintf(stderr, "\r\033[K");
    if (ev->ok) {
        printf("[%d/%d] %-40s median %9.3f ms%s (p25 %.3f, p75 %.3f)  %.1f s%s\n", ev->index, ev->total, what,
               ev->median_ms, ev->cell->sim ? " simulated" : "", ev->p25_ms, ev->p75_ms, ev->cell_s,
               ev->rerun ? "  (re-run: the first run was contended)" : "");
        if (ev->contended)
            printf("        host busy during this cell: %s\n", ev->contended_why ? ev->contended_why : "?");
    } else
        printf("[%d/%d] %-40s FAILED: %s\n", ev->index, ev->total, what, ev->reason ? ev->reason : "?");
    fflush(stdout);
}

/* The one piece of state a signal handler may touch: a flag the runner polls.
 * It lives in sw_cmd_matrix's frame; the handler reaches it through this
 * pointer, set once before the handlers are installed. */
static volatile sig_atomic_t *stop_flag;

static void on_signal(int sig)
{
    (void)sig;
    if (stop_flag)
        *stop_flag = 1;
}

static void usage(void)
{
    printf("usage: shearbench matrix FILE [--out DIR] [--resume] [--jobs N] [--wait-quiet SECONDS] [--dry-run]\n"
           "       shearbench matrix FILE --slurm [--resume] [--out DIR] [--partition P] [--constraint C]\n"
           "                         [--time T] [--account A]\n"
           "       shearbench matrix FILE --collect DIR\n"
           "       shearbench matrix --status DIR\n\n"
           "Runs every cell of a benchmark matrix (harness/matrices/*.ini) and appends one\n"
           "JSON Lines record per finished cell to DIR/results.jsonl (default\n"
           "results/NAME). With `rounds = N` in the file every cell is run N times,\n"
           "interleaved (round 1 of each cell of a dataset, then round 2, ...), one\n"
           "record per round. A cell that fails or exceeds its time budget is recorded as\n"
           "failed and the matrix goes on. Ctrl-C stops after killing the running cell,\n"
           "leaving only whole records; --resume then runs only the (cell, round) pairs\n"
           "without one.\n"
           "Without --resume an existing results.jsonl is moved to results.jsonl.prev.\n"
           "Every cell records what else the host was doing during its timed frames\n"
           "(host_load, contended) and the host-speed probe before and after it\n"
           "(host_speed). With --wait-quiet SECONDS the matrix waits (at most that long)\n"
           "before each cell for a host quiet enough for its threads, and re-runs a cell\n"
           "that still came out contended once.\n\n"
           "options:\n"
           "      --out DIR        results folder\n"
           "      --resume         skip (cell, round) pairs that already have a record\n"
           "      --jobs N         simulated matrices: N cell processes at once (simulated\n"
           "                       numbers do not depend on it; native cells run one at a time)\n"
           "      --wait-quiet S   wait up to S seconds for a quiet host before each cell;\n"
           "                       re-run a contended cell once\n"
           "      --dry-run        list the cells and exit\n\n"
           "On a Slurm cluster (the folder must be shared by the nodes):\n"
           "      --slurm          write DIR/slurm/matrix.sbatch, a job array (one task per dataset\n"
           "                       and round, a whole node each; one per cell for simulated\n"
           "                       matrices), and submit it with sbatch; each task appends to\n"
           "                       DIR/shards/TASK.jsonl. With --resume: only the tasks whose\n"
           "                       cell runs lack a record and that are not pending or running\n"
           "      --partition P, --constraint C, --time T, --account A   passed to sbatch\n"
           "      --collect DIR    merge DIR/shards into DIR/results.jsonl (no torn record, no\n"
           "                       duplicate cell/round/host), list missing and failed cell runs\n"
           "      --status DIR     progress per task from the shards and squeue/sacct\n"
           "      --task N         run array task N into DIR/shards/N.jsonl (what the job script runs)\n"
           "  -h, --help           this text\n");
}

int sw_cmd_matrix(int argc, char **argv)
{
    static const struct option lo[] = {
        { "out", required_argument, NULL, 'O' }, { "resume", no_argument, NULL, 'R' },
        { "dry-run", no_argument, NULL, 'D' },   { "help", no_argument, NULL, 'h' },
        { "wait-quiet", required_argument, NULL, 'W' }, { "jobs", required_argument, NULL, 'J' },
        { "slurm", no_argument, NULL, 'S' },     { "partition", required_argument, NULL, 'p' },
        { "constraint", required_argument, NULL, 'c' }, { "time", required_argument, NULL, 't' },
        { "account", required_argument, NULL, 'a' }, { "collect", required_argument, NULL, 'C' },
        { "status", required_argument, NULL, 's' }, { "task", required_argument, NULL, 'T' },
        { NULL, 0, NULL, 0 },
    };
    sw_error err = { { 0 }, 0 };
    const char *out = NULL;
    int resume = 0, dry = 0, slurm = 0, task = -1, c;
    const char *collect = NULL, *status = NULL;
    sw_slurm_opts so = { 0 };
    double wait_quiet = 0;
    int jobs = 1;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":h", lo, NULL)) != -1) {
        switch (c) {
        case 'O': out = optarg; break;
        case 'R': resume = 1; break;
        case 'D': dry = 1; break;
        case 'W':
            if (sw_parse_double("--wait-quiet", optarg, 0, 86400, &wait_quiet, &err) != 0)
                return sw_cmd_fail("matrix", &err);
            break;
        case 'J': {
            char *end;
            long v = strtol(optarg, &end, 10);
            if (!*optarg || *end || v < 1 || v > 64) {
                sw_error_usage(&err, "--jobs '%s': expected a number of cell processes, 1..64", optarg);
                return sw_cmd_fail("matrix", &err);
            }
            jobs = (int)v;
            break;
        }
        case 'S': slurm = 1; break;
        case 'p': so.partition = optarg; break;
        case 'c': so.constraint = optarg; break;
        case 't': so.time = optarg; break;
        case 'a': so.account = optarg; break;
        case 'C': collect = optarg; break;
        case 's': status = optarg; break;
        case 'T': {
            char *end;
            long v = strtol(optarg, &end, 10);
            if (!*optarg || *end || v < 0 || v > 1000000) {
                sw_error_usage(&err, "--task '%s': expected an array task number 0..1000000", optarg);
                return sw_cmd_fail("matrix", &err);
            }
            task = (int)v;
            break;
        }
        case 'h': usage(); return 0;
        case ':':
            sw_error_usage(&err, "option '%s' needs a value", argv[optind - 1]);
            return sw_cmd_fail("matrix", &err);
        default:
            sw_error_usage(&err, "unknown option '%s' (see --help)", argv[optind - 1]);
            return sw_cmd_fail("matrix", &err);
        }
    }
    int modes = slurm + !!collect + !!status + (task >= 0) + dry;
    if (modes > 1) {
        sw_error_usage(&err, "--slurm, --collect, --status, --task and --dry-run exclude one another");
        return sw_cmd_fail("matrix", &err);
    }
    if (!slurm && (so.partition || so.constraint || so.time || so.account)) {
        sw_error_usage(&err, "--partition, --constraint, --time and --account go with --slurm");
        return sw_cmd_fail("matrix", &err);
    }
    if ((collect || status) && (out || resume)) {
        sw_error_usage(&err, "--%s takes the results folder itself: no --out or --resume", collect ? "collect" : "status");
        return sw_cmd_fail("matrix", &err);
    }
    if (status) {
        if (optind < argc) {
            sw_error_usage(&err, "--status DIR reads the matrix from DIR/slurm/matrix.ini: no FILE");
            return sw_cmd_fail("matrix", &err);
        }
        if (sw_slurm_status(status, stdout, &err) != 0)
            return sw_cmd_fail("matrix", &err);
        return 0;
    }
    if (optind != argc - 1) {
        sw_error_usage(&err, optind >= argc ? "missing the matrix FILE" : "one matrix FILE only");
        return sw_cmd_fail("matrix", &err);
    }
    if (task >= 0 && !out) {
        sw_error_usage(&err, "--task needs --out DIR (the folder of the submission)");
        return sw_cmd_fail("matrix", &err);
    }
    sw_matrix m;
    if (sw_matrix_load(&m, argv[optind], &err) != 0)
        return sw_cmd_fail("matrix", &err);
    char dir[1200];
    if (out)
        snprintf(dir, sizeof dir, "%s", out);
    else
        snprintf(dir, sizeof dir, "results/%s", m.name);
    if (collect) {
        sw_slurm_collect_stats cs;
        int crc = sw_slurm_collect(&m, argv[optind], collect, stdout, &cs, &err);
        sw_matrix_free(&m);
        if (crc != 0)
            return sw_cmd_fail("matrix", &err);
        return 0;
    }
    if (slurm) {
        so.resume = resume;
        int src = sw_slurm_submit(&m, argv[optind], dir, &so, stdout, &err);
        sw_matrix_free(&m);
        return src != 0 ? sw_cmd_fail("matrix", &err) : 0;
    }
    sw_slurm_task tk;
    memset(&tk, 0, sizeof tk);
    if (dry) {
        if (m.sim && m.size_volume)
            printf("matrix %s: %d simulated cells (%d frames each, image the volume's longest edge) -> "
                   "%s/results.jsonl\n", m.name, m.ncells, m.frames, dir);
        else if (m.sim)
            printf("matrix %s: %d simulated cells (%d frames each, image %dx%d) -> %s/results.jsonl\n", m.name,
                   m.ncells, m.frames, m.image_w, m.image_h, dir);
        else
            printf("matrix %s: %d cells x %d round%s (%d frames x %d reps, warm-up %d, image %dx%d) -> "
                   "%s/results.jsonl\n", m.name, m.ncells, m.rounds, m.rounds > 1 ? "s" : "", m.frames, m.reps,
                   m.warmup, m.image_w, m.image_h, dir);
        if (m.note[0])
            printf("note: %s\n", m.note);
        for (int i = 0; i < m.ncells; i++)
            printf("  %s\n", m.cells[i].id);
        sw_matrix_free(&m);
        return 0;
    }
    if (m.note[0])
        printf("note: %s\n", m.note);
    if (m.sim)
        printf("matrix %s: %d simulated cells, %d frames each -> %s/results.jsonl\n", m.name, m.ncells, m.frames, dir);
    else
        printf("matrix %s: %d cells x %d round%s, %d frames x %d reps each -> %s/results.jsonl\n", m.name,
               m.ncells, m.rounds, m.rounds > 1 ? "s" : "", m.frames, m.reps, dir);
    volatile sig_atomic_t stop = 0;
    stop_flag = &stop;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    progress_ctx pc = { .tty = isatty(STDERR_FILENO) };
    sw_matrix_run_opts ro = { .out_dir = dir, .resume = resume, .stop = &stop, .event = on_event, .ctx = &pc,
                              .wait_quiet_s = wait_quiet, .jobs = jobs };
    if (task >= 0 && sw_slurm_task_prepare(&m, argv[optind], dir, task, &tk, &ro, &err) != 0) {
        sw_matrix_free(&m);
        return sw_cmd_fail("matrix", &err);
    }
    sw_matrix_run_stats st;
    int rc = sw_matrix_run(&m, &ro, &st, &err);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    stop_flag = NULL;
    if (pc.tty)
        fprintf(stderr, "\r\033[K");
    sw_matrix_free(&m);
    const char *res_path = task >= 0 ? tk.results : NULL;
    if (rc < 0)
        return sw_cmd_fail("matrix", &err);
    if (res_path)
        printf("matrix: %d cell runs (%d ok, %d failed), %d already recorded; records in %s\n", st.run, st.ok,
               st.failed, st.skipped, res_path);
    else
        printf("matrix: %d cell runs (%d ok, %d failed), %d already recorded; results in %s/results.jsonl\n",
               st.run, st.ok, st.failed, st.skipped, dir);
    if (st.tuning_runs)
        printf("matrix: %d runs of tuning candidates (records in %s/tuning.jsonl)\n", st.tuning_runs, dir);
    sw_slurm_task_free(&tk);
    if (st.calib[0])
        printf("matrix: %s\n", st.calib);
    if (st.contended)
        printf("matrix: the host was busy during %d of %d cell runs%s (marked in the report; "
               "--wait-quiet SECONDS waits for a quiet host)\n", st.contended, st.ok,
               st.reruns ? ", after re-runs" : "");
    if (rc == SW_MATRIX_STOPPED) {
        fprintf(stderr, "shearbench matrix: stopped; every finished cell is recorded, "
                        "run again with --resume to finish\n");
        return 1;   /* the matrix is incomplete */
    }
    if (rc == SW_MATRIX_FAILED_CELLS)
        fprintf(stderr, "shearbench matrix: %d cell%s failed (see their records' \"reason\")\n", st.failed,
                st.failed > 1 ? "s" : "");
    return 0;
}
