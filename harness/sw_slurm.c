/* A benchmark matrix as a Slurm job array (see sw_slurm.h). */
#include "sw_slurm.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <jansson.h>

#define MANIFEST_SCHEMA "shearbench.slurm/1"
#define MATRIX_FILE_MAX (16u << 20)

/* ---- plan ------------------------------------------------------------------ */

void sw_slurm_plan_free(sw_slurm_plan *p)
{
    free(p->unit_cell);
    free(p->unit_round);
    free(p->task_start);
    memset(p, 0, sizeof *p);
}

int sw_slurm_plan_make(const sw_matrix *m, sw_slurm_plan *p, sw_error *err)
{
    memset(p, 0, sizeof *p);
    p->rounds = SW_MAX(m->rounds, 1);
    size_t nunits = (size_t)m->ncells * (size_t)p->rounds;
    p->unit_cell = calloc(nunits ? nunits : 1, sizeof *p->unit_cell);
    p->unit_round = calloc(nunits ? nunits : 1, sizeof *p->unit_round);
    p->task_start = calloc(nunits + 1, sizeof *p->task_start);
    if (!p->unit_cell || !p->unit_round || !p->task_start) {
        sw_slurm_plan_free(p);
        return sw_error_set(err, "out of memory planning %zu cell runs", nunits);
    }
    int u = 0, t = 0;
    if (m->sim) {
        /* deterministic cells: one task each */
        for (int i = 0; i < m->ncells; i++) {
            p->task_start[t++] = u;
            p->unit_cell[u] = i;
            p->unit_round[u++] = 1;
        }
    } else {
        /* expand() puts a dataset's cells together: one task per (dataset, round) */
        for (int g = 0, end; g < m->ncells; g = end) {
            for (end = g + 1; end < m->ncells && !strcmp(m->cells[end].dataset, m->cells[g].dataset); end++) {
            }
            for (int k = 1; k <= p->rounds; k++) {
                p->task_start[t++] = u;
                for (int i = g; i < end; i++) {
                    p->unit_cell[u] = i;
                    p->unit_round[u++] = k;
                }
            }
        }
    }
    p->task_start[t] = u;
    p->ntasks = t;
    p->nunits = u;
    return 0;
}

/* ---- small file and process helpers ------------------------------------------------ */

static int read_small(const char *path, char **buf, size_t *len, sw_error *err)
{
    *buf = NULL;
    *len = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    size_t cap = 4096, n = 0;
    char *b = malloc(cap + 1);
    while (b) {
        size_t r = fread(b + n, 1, cap - n, f);
        n += r;
        if (n < cap)
            break;
        if (cap >= MATRIX_FILE_MAX) {
            free(b);
            fclose(f);
            return sw_error_set(err, "'%s': larger than %u bytes, not a matrix file", path, MATRIX_FILE_MAX);
        }
        char *nb = realloc(b, cap * 2 + 1);
        if (!nb) {
            free(b);
            b = NULL;
            break;
        }
        b = nb;
        cap *= 2;
    }
    int bad = ferror(f);
    fclose(f);
    if (!b)
        return sw_error_set(err, "out of memory reading '%s'", path);
    if (bad) {
        free(b);
        return sw_error_set(err, "cannot read '%s'", path);
    }
    b[n] = '\0';
    *buf = b;
    *len = n;
    return 0;
}

int sw_slurm_checksum(const char *path, char *out, sw_error *err)
{
    char *b;
    size_t n;
    if (read_small(path, &b, &n, err) != 0)
        return -1;
    snprintf(out, 17, "%016llx", (unsigned long long)sw_fnv1a(SW_FNV_INIT, b, n));
    free(b);
    return 0;
}

/* Whether `prog` is an executable on PATH. */
static int on_path(const char *prog)
{
    const char *path = getenv("PATH");
    if (!path || !*path)
        path = "/usr/bin:/bin";
    for (const char *p = path; *p;) {
        const char *e = strchr(p, ':');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        char full[PATH_MAX];
        if (n > 0 && n + strlen(prog) + 2 < sizeof full) {
            memcpy(full, p, n);
            full[n] = '/';
            strcpy(full + n + 1, prog);
            if (access(full, X_OK) == 0)
                return 1;
        }
        p += n + (e ? 1 : 0);
        if (!e)
            break;
    }
    return 0;
}

typedef struct captured {
    char *out, *errs;       /* NUL-terminated */
    int status;             /* exit status, or 128 + signal */
    int timed_out;
} captured;

static void captured_free(captured *c)
{
    free(c->out);
    free(c->errs);
    memset(c, 0, sizeof *c);
}

static int append_fd(int fd, char **buf, size_t *len)
{
    char tmp[4096];
    ssize_t r = read(fd, tmp, sizeof tmp);
    if (r <= 0)
        return (int)r;
    char *nb = realloc(*buf, *len + (size_t)r + 1);
    if (!nb)
        return -1;
    memcpy(nb + *len, tmp, (size_t)r);
    *len += (size_t)r;
    nb[*len] = '\0';
    *buf = nb;
    return 1;
}

/* Runs argv (searched on PATH) with stdin from /dev/null, capturing stdout
 * and stderr; kills it after timeout_s. -1 only when it cannot be started. */
static int run_capture(char *const argv[], int timeout_s, captured *c, sw_error *err)
{
    memset(c, 0, sizeof *c);
    int po[2], pe[2];
    if (pipe2(po, O_CLOEXEC) != 0)
        return sw_error_set(err, "pipe: %s", strerror(errno));
    if (pipe2(pe, O_CLOEXEC) != 0) {
        close(po[0]);
        close(po[1]);
        return sw_error_set(err, "pipe: %s", strerror(errno));
    }
    pid_t pid = fork();
    if (pid < 0) {
        close(po[0]); close(po[1]); close(pe[0]); close(pe[1]);
        return sw_error_set(err, "fork: %s", strerror(errno));
    }
    if (pid == 0) {
        int null = open("/dev/null", O_RDONLY);
        if (null >= 0)
            dup2(null, 0);
        dup2(po[1], 1);
        dup2(pe[1], 2);
        execvp(argv[0], argv);
        dprintf(2, "cannot run '%s': %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    close(po[1]);
    close(pe[1]);
    size_t no = 0, ne = 0;
    c->out = calloc(1, 1);
    c->errs = calloc(1, 1);
    uint64_t deadline = sw_now_ns() + (uint64_t)timeout_s * 1000000000ull;
    int open_fds = 2;
    struct pollfd fds[2] = { { po[0], POLLIN, 0 }, { pe[0], POLLIN, 0 } };
    while (open_fds > 0) {
        uint64_t now = sw_now_ns();
        if (now >= deadline) {
            c->timed_out = 1;
            kill(pid, SIGKILL);
            break;
        }
        int ms = (int)SW_MIN((deadline - now) / 1000000ull + 1, 1000ull);
        int r = poll(fds, 2, ms);
        if (r < 0 && errno != EINTR)
            break;
        for (int i = 0; i < 2; i++)
            if (fds[i].fd >= 0 && (fds[i].revents & (POLLIN | POLLHUP | POLLERR))) {
                int a = i == 0 ? append_fd(fds[i].fd, &c->out, &no) : append_fd(fds[i].fd, &c->errs, &ne);
                if (a <= 0) {
                    close(fds[i].fd);
                    fds[i].fd = -1;
                    open_fds--;
                }
            }
    }
    for (int i = 0; i < 2; i++)
        if (fds[i].fd >= 0)
            close(fds[i].fd);
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    c->status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    if (!c->out || !c->errs) {
        captured_free(c);
        return sw_error_set(err, "out of memory capturing '%s'", argv[0]);
    }
    return 0;
}

/* The last non-empty line of a command's stderr (Slurm's own message). */
static void last_line(const char *s, char *out, size_t n)
{
    const char *end = s + strlen(s);
    while (end > s && (end[-1] == '\n' || end[-1] == ' '))
        end--;
    const char *b = end;
    while (b > s && b[-1] != '\n')
        b--;
    snprintf(out, n, "%.*s", (int)(end - b), b);
}

/* ---- paths and the manifest ------------------------------------------------------------ */

static void path_in(char *out, size_t n, const char *dir, const char *rel)
{
    snprintf(out, n, "%s/%s", dir, rel);
}

static json_t *manifest_load(const char *dir, sw_error *err)
{
    char p[4200];
    path_in(p, sizeof p, dir, "slurm/manifest.json");
    if (access(p, F_OK) != 0)
        return NULL;
    json_error_t je;
    json_t *j = json_load_file(p, 0, &je);
    if (!j) {
        sw_error_set(err, "%s:%d: %s", p, je.line, je.text);
        return NULL;
    }
    const char *schema = json_string_value(json_object_get(j, "schema"));
    if (!schema || strcmp(schema, MANIFEST_SCHEMA) || !json_is_string(json_object_get(j, "checksum")) ||
        !json_is_string(json_object_get(j, "matrix")) || !json_is_integer(json_object_get(j, "tasks"))) {
        json_decref(j);
        sw_error_set(err, "%s: not a shearbench Slurm manifest (schema '%s', fields checksum, matrix, tasks)", p,
                     MANIFEST_SCHEMA);
        return NULL;
    }
    if (!json_is_array(json_object_get(j, "jobs")))
        json_object_set_new(j, "jobs", json_array());
    return j;
}

static int manifest_save(const char *dir, json_t *j, sw_error *err)
{
    char p[4200];
    path_in(p, sizeof p, dir, "slurm/manifest.json");
    char *s = json_dumps(j, JSON_INDENT(2) | JSON_PRESERVE_ORDER);
    if (!s)
        return sw_error_set(err, "cannot encode '%s'", p);
    size_t n = strlen(s);
    char *b = realloc(s, n + 2);
    if (!b) {
        free(s);
        return sw_error_set(err, "out of memory");
    }
    b[n] = '\n';
    int rc = sw_write_file_atomic(p, b, n + 1, err);
    free(b);
    return rc;
}

/* The manifest of DIR must be for this matrix (name and checksum). */
static json_t *manifest_for(const sw_matrix *m, const char *dir, const char *sum, int required, sw_error *err)
{
    sw_error e2 = { { 0 }, 0 };
    json_t *j = manifest_load(dir, &e2);
    if (!j) {
        if (e2.msg[0])
            sw_error_set(err, "%s", e2.msg);
        else if (required)
            sw_error_set(err, "'%s' holds no Slurm submission (no slurm/manifest.json): submit with --slurm first", dir);
        return NULL;
    }
    const char *jsum = json_string_value(json_object_get(j, "checksum"));
    const char *jname = json_string_value(json_object_get(j, "matrix"));
    if (strcmp(jsum, sum) || strcmp(jname, m->name)) {
        sw_error_set(err, "'%s' holds the Slurm run of matrix '%s' (checksum %s), not of '%s' (checksum %s): "
                          "use another --out, or the matrix file it was submitted with (%s/slurm/matrix.ini)",
                     dir, jname, jsum, m->name, sum, dir);
        json_decref(j);
        return NULL;
    }
    return j;
}

/* ---- what is recorded -------------------------------------------------------------------- */

/* The (cell, round) pairs recorded in every shard, merged (sw_matrix_read_done's
 * map); a torn last line counts as not recorded. */
static int shards_done(const char *dir, json_t **done, sw_error *err)
{
    *done = json_object();
    char sd[4200];
    path_in(sd, sizeof sd, dir, "shards");
    DIR *d = opendir(sd);
    if (!d)
        return errno == ENOENT ? 0 : sw_error_set(err, "cannot open '%s': %s", sd, strerror(errno));
    struct dirent *de;
    int rc = 0;
    while ((de = readdir(d)) != NULL) {
        size_t n = strlen(de->d_name);
        if (n < 7 || strcmp(de->d_name + n - 6, ".jsonl"))
            continue;
        char p[4400];
        snprintf(p, sizeof p, "%s/%s", sd, de->d_name);
        json_t *ids;
        if (sw_matrix_read_done(p, 0, &ids, err) < 0) {
            json_decref(ids);
            rc = -1;
            break;
        }
        const char *cell;
        json_t *rounds;
        json_object_foreach(ids, cell, rounds) {
            json_t *mine = json_object_get(*done, cell);
            if (!mine)
                json_object_set(*done, cell, rounds);
            else
                json_object_update(mine, rounds);
        }
        json_decref(ids);
    }
    closedir(d);
    return rc;
}

static int task_missing(const sw_matrix *m, const sw_slurm_plan *p, int t, const json_t *done)
{
    int n = 0;
    for (int u = p->task_start[t]; u < p->task_start[t + 1]; u++)
        n += !sw_matrix_done_has(done, m->cells[p->unit_cell[u]].id, p->unit_round[u]);
    return n;
}

/* States of the array tasks of every job in the manifest, from squeue, then
 * sacct for what squeue no longer knows: object "TASK" -> {state, job, node,
 * reason}, later jobs overriding earlier ones; sacct is asked only when
 * squeue does not know every one of the ntasks tasks. `note` says why states are missing, or "". */
static json_t *task_states(json_t *manifest, int ntasks, char *note, size_t nn)
{
    json_t *states = json_object();
    note[0] = '\0';
    json_t *jobs = json_object_get(manifest, "jobs");
    if (!json_array_size(jobs))
        return states;
    char ids[1024] = "";
    size_t k;
    json_t *job;
    json_array_foreach(jobs, k, job) {
        json_int_t id = json_integer_value(json_object_get(job, "job_id"));
        size_t l = strlen(ids);
        snprintf(ids + l, sizeof ids - l, "%s%lld", l ? "," : "", (long long)id);
    }
    const int tries = 2;
    for (int pass = 0; pass < tries; pass++) {
        int use_sacct = pass == 1;
        if (use_sacct && json_object_size(states) >= (size_t)ntasks)
            break;                          /* squeue knew every task */
        if (!on_path(use_sacct ? "sacct" : "squeue")) {
            if (!use_sacct)
                snprintf(note, nn, "squeue is not on PATH");
            continue;
        }
        char *sq[] = { "squeue", "-h", "-r", "-t", "all", "-j", ids, "-o", "%i|%T|%N|%r", NULL };
        char *sa[] = { "sacct", "-n", "-P", "-X", "-j", ids, "-o", "JobID,State,NodeList,Reason", NULL };
        captured c;
        if (run_capture(use_sacct ? sa : sq, 30, &c, NULL) != 0)
            continue;
        if (c.status != 0 || c.timed_out) {
            char msg[256];
            last_line(c.errs, msg, sizeof msg);
            size_t l = strlen(note);
            snprintf(note + l, nn - l, "%s%s: %s", l ? "; " : "", use_sacct ? "sacct" : "squeue",
                     c.timed_out ? "no answer" : msg);
            captured_free(&c);
            continue;
        }
        for (char *line = strtok(c.out, "\n"); line; line = strtok(NULL, "\n")) {
            char *f[4] = { line, NULL, NULL, NULL };
            for (int i = 1; i < 4 && f[i - 1]; i++) {
                char *bar = strchr(f[i - 1], '|');
                if (bar) {
                    *bar = '\0';
                    f[i] = bar + 1;
                }
            }
            char *us = strchr(f[0], '_');
            if (!us || !f[1])
                continue;                   /* the array's own line, or a range still pending */
            *us = '\0';
            char task[32];
            if (!strchr(us + 1, '[')) {
                snprintf(task, sizeof task, "%s", us + 1);
                json_t *prev = json_object_get(states, task);
                json_int_t job_id = strtoll(f[0], NULL, 10);
                if (use_sacct && prev)
                    continue;               /* squeue knows it already */
                if (prev && json_integer_value(json_object_get(prev, "job")) > job_id)
                    continue;
                json_object_set_new(states, task, json_pack("{s:s, s:I, s:s, s:s}", "state", f[1], "job",
                                                            (json_int_t)job_id, "node", f[2] ? f[2] : "",
                                                            "reason", f[3] ? f[3] : ""));
            } else {
                /* "JOB_[3-5,7]": pending tasks not yet split out */
                char *r = strchr(us + 1, '[') + 1;
                for (char *tok = strtok_r(r, ",]", &r); tok; tok = strtok_r(NULL, ",]", &r)) {
                    int a, b;
                    if (sscanf(tok, "%d-%d", &a, &b) == 2 || (sscanf(tok, "%d", &a) == 1 && (b = a, 1)))
                        for (int t = a; t <= b && t - a < 100000; t++) {
                            snprintf(task, sizeof task, "%d", t);
                            json_object_set_new(states, task, json_pack("{s:s, s:I, s:s, s:s}", "state", f[1],
                                                                        "job", (json_int_t)strtoll(f[0], NULL, 10),
                                                                        "node", "", "reason", f[3] ? f[3] : ""));
                        }
                    if (strchr(tok, '%'))
                        break;
                }
            }
        }
        captured_free(&c);
    }
    return states;
}

static int state_active(const char *s)
{
    return s && (!strcmp(s, "PENDING") || !strcmp(s, "RUNNING") || !strcmp(s, "CONFIGURING") ||
                 !strcmp(s, "COMPLETING") || !strcmp(s, "REQUEUED") || !strcmp(s, "RESIZING") ||
                 !strcmp(s, "SUSPENDED"));
}

/* "0-3,5,7-9" from a set of task numbers. */
static void ranges(const unsigned char *want, int n, char *out, size_t cap)
{
    size_t l = 0;
    out[0] = '\0';
    for (int t = 0; t < n; t++) {
        if (!want[t])
            continue;
        int e = t;
        while (e + 1 < n && want[e + 1])
            e++;
        int w = e > t ? snprintf(out + l, cap - l, "%s%d-%d", l ? "," : "", t, e)
                      : snprintf(out + l, cap - l, "%s%d", l ? "," : "", t);
        if (w < 0 || (size_t)w >= cap - l) {
            out[l] = '\0';
            return;
        }
        l += (size_t)w;
        t = e;
    }
}

/* ---- submit ------------------------------------------------------------------------------ */

static int write_script(const sw_matrix *m, const char *adir, const sw_slurm_plan *p, const sw_slurm_opts *o,
                        sw_error *err)
{
    char bin[PATH_MAX];
    ssize_t bl = readlink("/proc/self/exe", bin, sizeof bin - 1);
    if (bl <= 0)
        return sw_error_set(err, "cannot find this program's path (/proc/self/exe): %s", strerror(errno));
    bin[bl] = '\0';
    size_t cap = 8192, n = 0;
    char *s = malloc(cap);
    if (!s)
        return sw_error_set(err, "out of memory");
#define EMIT(...) (n += (size_t)snprintf(s + n, n < cap ? cap - n : 0, __VA_ARGS__))
    EMIT("#!/bin/bash\n"
         "# shearbench matrix '%s' as a Slurm job array, written by `shearbench matrix FILE --slurm`.\n"
         "# %d array task%s: %s.\n"
         "# Each task appends whole records to %s/shards/TASK.jsonl and resumes it when it\n"
         "# runs again. Re-submit the whole array: sbatch %s/slurm/matrix.sbatch\n"
         "# Only what is missing: shearbench matrix %s/slurm/matrix.ini --slurm --resume --out %s\n"
         "# Merge: shearbench matrix %s/slurm/matrix.ini --collect %s\n",
         m->name, p->ntasks, p->ntasks == 1 ? "" : "s",
         m->sim ? "one simulated cell each, one CPU (several share a node)"
                : "the cells of one dataset in one round each, on a whole node",
         adir, adir, adir, adir, adir, adir);
    EMIT("#SBATCH --job-name=shearbench-%.40s\n", m->name);
    EMIT("#SBATCH --array=0-%d\n", p->ntasks - 1);
    EMIT("#SBATCH --output=%s/slurm/logs/%%A_%%a.out\n", adir);
    if (m->sim)
        EMIT("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n");
    else
        EMIT("#SBATCH --nodes=1\n#SBATCH --exclusive\n");
    if (o->partition)
        EMIT("#SBATCH --partition=%s\n", o->partition);
    if (o->constraint)
        EMIT("#SBATCH --constraint=%s\n", o->constraint);
    if (o->time)
        EMIT("#SBATCH --time=%s\n", o->time);
    if (o->account)
        EMIT("#SBATCH --account=%s\n", o->account);
    EMIT("set -eu\n"
         "exec '%s' matrix '%s/slurm/matrix.ini' --out '%s' --task \"$SLURM_ARRAY_TASK_ID\"\n", bin, adir, adir);
#undef EMIT
    int rc;
    if (n >= cap)
        rc = sw_error_set(err, "job script too long (paths over %zu bytes)", cap);
    else {
        char path[4200];
        path_in(path, sizeof path, adir, "slurm/matrix.sbatch");
        rc = sw_write_file_atomic(path, s, n, err);
        if (rc == 0 && chmod(path, 0755) != 0)
            rc = sw_error_set(err, "cannot make '%s' executable: %s", path, strerror(errno));
    }
    free(s);
    return rc;
}

static int check_opt(const char *what, const char *v, sw_error *err)
{
    if (!v)
        return 0;
    if (!*v)
        return sw_error_usage(err, "--%s: empty value", what);
    for (const char *p = v; *p; p++)
        if (*p == '\n' || *p == '\'' || *p == '"' || *p == '\\' || *p == '`' || *p == '$')
            return sw_error_usage(err, "--%s '%s': no quotes, backslashes, '$', '`' or newlines", what, v);
    return 0;
}

int sw_slurm_submit(const sw_matrix *m, const char *matrix_path, const char *dir, const sw_slurm_opts *o,
                    FILE *out, sw_error *err)
{
    if (check_opt("partition", o->partition, err) || check_opt("constraint", o->constraint, err) ||
        check_opt("time", o->time, err) || check_opt("account", o->account, err))
        return -1;
    if (m->ncells == 0)
        return sw_error_set(err, "matrix '%s' has no cells", m->name);
    char sum[17];
    if (sw_slurm_checksum(matrix_path, sum, err) != 0)
        return -1;
    char sub[4200];
    path_in(sub, sizeof sub, dir, "slurm/logs");
    if (sw_mkdir_p(sub, err) != 0)
        return -1;
    path_in(sub, sizeof sub, dir, "shards");
    if (sw_mkdir_p(sub, err) != 0)
        return -1;
    char adir[PATH_MAX];
    if (!realpath(dir, adir))
        return sw_error_set(err, "'%s': %s", dir, strerror(errno));

    sw_error e2 = { { 0 }, 0 };
    json_t *man = manifest_for(m, adir, sum, 0, &e2);
    if (!man && e2.msg[0])
        return sw_error_set(err, "%s", e2.msg);
    json_t *done;
    if (shards_done(adir, &done, err) != 0) {
        json_decref(man);
        json_decref(done);
        return -1;
    }
    if (!o->resume && json_object_size(done) > 0) {
        json_decref(man);
        json_decref(done);
        return sw_error_set(err, "'%s/shards' already holds records of matrix '%s': add --resume to submit only "
                                 "what is missing, or use another --out", adir, m->name);
    }
    sw_slurm_plan p;
    if (sw_slurm_plan_make(m, &p, err) != 0) {
        json_decref(man);
        json_decref(done);
        return -1;
    }
    int rc = -1;
    unsigned char *want = calloc((size_t)p.ntasks, 1);
    char *list = malloc((size_t)p.ntasks * 12 + 16);
    json_t *states = NULL;
    captured c = { 0 };
    if (!want || !list) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    if (!man) {
        man = json_pack("{s:s, s:s, s:s, s:s, s:i, s:i, s:s, s:[]}", "schema", MANIFEST_SCHEMA, "matrix", m->name,
                        "checksum", sum, "matrix_file", "slurm/matrix.ini", "tasks", p.ntasks, "units", p.nunits,
                        "kind", m->sim ? "simulated" : "native", "jobs");
        /* the copy the tasks run */
        char *bytes;
        size_t nb;
        char copy[PATH_MAX + 32];
        path_in(copy, sizeof copy, adir, "slurm/matrix.ini");
        if (read_small(matrix_path, &bytes, &nb, err) != 0)
            goto out;
        int wr = sw_write_file_atomic(copy, bytes, nb, err);
        free(bytes);
        if (wr != 0 || manifest_save(adir, man, err) != 0)
            goto out;
    }
    char note[512];
    states = o->resume ? task_states(man, p.ntasks, note, sizeof note) : json_object();
    int ntasks = 0, nunits = 0, active = 0;
    for (int t = 0; t < p.ntasks; t++) {
        int miss = task_missing(m, &p, t, done);
        if (!miss)
            continue;
        char key[16];
        snprintf(key, sizeof key, "%d", t);
        const char *st = json_string_value(json_object_get(json_object_get(states, key), "state"));
        if (state_active(st)) {
            fprintf(out, "slurm: task %d is %s (job %lld): not submitted again\n", t, st,
                    (long long)json_integer_value(json_object_get(json_object_get(states, key), "job")));
            active++;
            continue;
        }
        want[t] = 1;
        ntasks++;
        nunits += miss;
    }
    if (write_script(m, adir, &p, o, err) != 0)
        goto out;
    if (ntasks == 0) {
        fprintf(out, "slurm: nothing to submit: %s\n",
                active ? "the tasks still missing records are pending or running"
                       : "every (cell, round) of the matrix has a record (merge with --collect)");
        rc = 0;
        goto out;
    }
    ranges(want, p.ntasks, list, (size_t)p.ntasks * 12 + 16);
    char script[PATH_MAX + 32];
    path_in(script, sizeof script, adir, "slurm/matrix.sbatch");
    if (!on_path("sbatch")) {
        sw_error_set(err, "sbatch is not on PATH: nothing submitted; the job script is %s (Slurm's client "
                          "programs come with Debian's slurm-client)", script);
        goto out;
    }
    char *arg = malloc(strlen(list) + 16);
    if (!arg) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    snprintf(arg, strlen(list) + 16, "--array=%s", list);
    char *argv[] = { "sbatch", "--parsable", arg, script, NULL };
    int tmo = o->submit_timeout_s > 0 ? o->submit_timeout_s : 120;
    int prc = run_capture(argv, tmo, &c, err);
    free(arg);
    if (prc != 0)
        goto out;
    if (c.timed_out || c.status != 0) {
        char msg[512];
        last_line(c.errs, msg, sizeof msg);
        sw_error_set(err, "sbatch %s: %s; nothing submitted (the job script is %s)",
                     c.timed_out ? "did not answer" : "refused the array", c.timed_out ? "timed out" : msg, script);
        goto out;
    }
    long long job = strtoll(c.out, NULL, 10);
    if (job <= 0) {
        sw_error_set(err, "sbatch answered '%.200s', not a job id", c.out);
        goto out;
    }
    char when[64];
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    json_array_append_new(json_object_get(man, "jobs"),
                          json_pack("{s:I, s:s, s:s}", "job_id", (json_int_t)job, "array", list, "submitted", when));
    if (manifest_save(adir, man, err) != 0)
        goto out;
    fprintf(out, "slurm: submitted job %lld: array tasks %s (%d task%s, %d cell run%s) of matrix '%s'\n"
                 "  script %s\n  progress: shearbench matrix --status %s\n"
                 "  merge:    shearbench matrix %s --collect %s\n",
            job, list, ntasks, ntasks == 1 ? "" : "s", nunits, nunits == 1 ? "" : "s", m->name, script, adir,
            matrix_path, adir);
    rc = 0;
out:
    captured_free(&c);
    json_decref(states);
    free(want);
    free(list);
    sw_slurm_plan_free(&p);
    json_decref(done);
    json_decref(man);
    return rc;
}

/* ---- one array task ---------------------------------------------------------------------- */

void sw_slurm_task_free(sw_slurm_task *t)
{
    sw_slurm_plan_free(&t->plan);
    free(t->only);
    json_decref(t->extra);
    memset(t, 0, sizeof *t);
}

static json_t *env_int(const char *name)
{
    const char *v = getenv(name);
    char *end;
    if (!v || !*v)
        return json_null();
    long long x = strtoll(v, &end, 10);
    return *end ? json_string(v) : json_integer(x);
}

int sw_slurm_task_prepare(const sw_matrix *m, const char *matrix_path, const char *dir, int task,
                          sw_slurm_task *t, sw_matrix_run_opts *ro, sw_error *err)
{
    memset(t, 0, sizeof *t);
    char sum[17];
    if (sw_slurm_checksum(matrix_path, sum, err) != 0)
        return -1;
    json_t *man = manifest_for(m, dir, sum, 0, err);
    if (!man && err && err->msg[0])
        return -1;
    json_decref(man);
    if (sw_slurm_plan_make(m, &t->plan, err) != 0)
        return -1;
    if (task < 0 || task >= t->plan.ntasks) {
        int n = t->plan.ntasks;
        sw_slurm_task_free(t);
        return sw_error_usage(err, "--task %d: matrix '%s' has tasks 0..%d", task, m->name, n - 1);
    }
    size_t nflags = (size_t)m->ncells * (size_t)t->plan.rounds;
    t->only = calloc(nflags ? nflags : 1, 1);
    if (!t->only) {
        sw_slurm_task_free(t);
        return sw_error_set(err, "out of memory");
    }
    for (int u = t->plan.task_start[task]; u < t->plan.task_start[task + 1]; u++)
        t->only[(size_t)t->plan.unit_cell[u] * (size_t)t->plan.rounds + (size_t)t->plan.unit_round[u] - 1] = 1;
    char shards[4200];
    path_in(shards, sizeof shards, dir, "shards");
    if (sw_mkdir_p(shards, err) != 0) {
        sw_slurm_task_free(t);
        return -1;
    }
    snprintf(t->results, sizeof t->results, "%s/%d.jsonl", shards, task);
    const char *node = getenv("SLURMD_NODENAME");
    t->extra = json_pack("{s:{s:o, s:i, s:o, s:s}}", "slurm", "job_id", env_int("SLURM_ARRAY_JOB_ID"),
                         "array_task_id", task, "node", node ? json_string(node) : json_null(), "matrix_checksum",
                         sum);
    if (!t->extra) {
        sw_slurm_task_free(t);
        return sw_error_set(err, "out of memory");
    }
    ro->out_dir = dir;
    ro->results = t->results;
    ro->only = t->only;
    ro->extra = t->extra;
    ro->resume = 1;
    return 0;
}

/* ---- collect ------------------------------------------------------------------------------ */

typedef struct kept {
    json_t *rec;
    int ok;
} kept;

static int cmp_names(const void *a, const void *b)
{
    const char *x = *(const char *const *)a, *y = *(const char *const *)b;
    long u = strtol(x, NULL, 10), v = strtol(y, NULL, 10);
    return u != v ? (u < v ? -1 : 1) : strcmp(x, y);
}

int sw_slurm_collect(const sw_matrix *m, const char *matrix_path, const char *dir, FILE *out,
                     sw_slurm_collect_stats *st, sw_error *err)
{
    memset(st, 0, sizeof *st);
    char sum[17];
    if (sw_slurm_checksum(matrix_path, sum, err) != 0)
        return -1;
    json_t *man = manifest_for(m, dir, sum, 1, err);
    if (!man)
        return -1;
    json_decref(man);
    sw_slurm_plan p;
    if (sw_slurm_plan_make(m, &p, err) != 0)
        return -1;
    /* cell id -> index */
    json_t *index = json_object();
    for (int i = 0; i < m->ncells; i++)
        json_object_set_new(index, m->cells[i].id, json_integer(i));
    json_t *by_key = json_object();     /* "cell\x1fround\x1fhost" -> kept index */
    json_t *by_unit = json_object();    /* "cell\x1fround" -> [kept indices] */
    kept *ks = NULL;
    size_t nk = 0, capk = 0;
    char **names = NULL;
    size_t nn = 0;
    int rc = -1;
    char sd[4200];
    path_in(sd, sizeof sd, dir, "shards");
    DIR *d = opendir(sd);
    if (!d) {
        sw_error_set(err, "cannot open '%s': %s (no task has written a record yet)", sd, strerror(errno));
        goto out;
    }
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        size_t n = strlen(de->d_name);
        if (n < 7 || strcmp(de->d_name + n - 6, ".jsonl"))
            continue;
        char **nn2 = realloc(names, (nn + 1) * sizeof *names);
        if (!nn2 || !(nn2[nn] = strdup(de->d_name))) {
            names = nn2 ? nn2 : names;
            closedir(d);
            sw_error_set(err, "out of memory");
            goto out;
        }
        names = nn2;
        nn++;
    }
    closedir(d);
    qsort(names, nn, sizeof *names, cmp_names);
    for (size_t f = 0; f < nn; f++) {
        char path[4400];
        snprintf(path, sizeof path, "%s/%s", sd, names[f]);
        FILE *fp = fopen(path, "r");
        if (!fp) {
            sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
            goto out;
        }
        st->shards++;
        char *line = NULL;
        size_t cap = 0;
        ssize_t len;
        int ln = 0, bad = 0;
        while ((len = getline(&line, &cap, fp)) > 0) {
            ln++;
            if (line[len - 1] != '\n') {
                st->torn++;
                fprintf(out, "collect: %s:%d: torn last line (a task stopped mid-write), ignored; its cell "
                             "run counts as missing\n", path, ln);
                break;
            }
            json_error_t je;
            json_t *rec = json_loadb(line, (size_t)len, 0, &je);
            const char *why = NULL;
            char whybuf[512];
            const char *cell = rec ? json_string_value(json_object_get(rec, "cell")) : NULL;
            json_t *sl = rec ? json_object_get(rec, "slurm") : NULL;
            const char *rsum = json_string_value(json_object_get(sl, "matrix_checksum"));
            const char *rname = rec ? json_string_value(json_object_get(rec, "matrix")) : NULL;
            json_t *rv = rec ? json_object_get(rec, "round") : NULL;
            json_int_t round = json_is_integer(rv) ? json_integer_value(rv) : 1;
            if (!rec) {
                snprintf(whybuf, sizeof whybuf, "not JSON (%s)", je.text);
                why = whybuf;
            } else if (!rsum || !rname || strcmp(rsum, sum) || strcmp(rname, m->name)) {
                snprintf(whybuf, sizeof whybuf, "a record of matrix '%s' (checksum %s), not of '%s' (checksum %s): "
                                                "shards of two matrices in one folder",
                         rname ? rname : "?", rsum ? rsum : "none", m->name, sum);
                why = whybuf;
            } else if (!cell || !json_object_get(index, cell)) {
                why = "a cell this matrix does not have";
            } else if (round < 1 || round > p.rounds) {
                snprintf(whybuf, sizeof whybuf, "round %lld outside 1..%d", (long long)round, p.rounds);
                why = whybuf;
            }
            if (why) {
                json_decref(rec);
                sw_error_set(err, "%s:%d: %s; nothing merged", path, ln, why);
                bad = 1;
                break;
            }
            const char *host = json_string_value(json_object_get(json_object_get(rec, "host"), "hostname"));
            char key[1200];
            snprintf(key, sizeof key, "%s\x1f%lld\x1f%s", cell, (long long)round, host ? host : "");
            const char *status = json_string_value(json_object_get(rec, "status"));
            int ok = !status || strcmp(status, "failed");
            st->records++;
            json_t *at = json_object_get(by_key, key);
            if (at) {
                st->duplicates++;
                kept *k = &ks[json_integer_value(at)];
                if (!k->ok && ok) {
                    json_decref(k->rec);
                    k->rec = rec;
                    k->ok = 1;
                } else
                    json_decref(rec);
                continue;
            }
            if (nk == capk) {
                size_t nc = capk ? capk * 2 : 64;
                kept *n2 = realloc(ks, nc * sizeof *ks);
                if (!n2) {
                    json_decref(rec);
                    sw_error_set(err, "out of memory");
                    bad = 1;
                    break;
                }
                ks = n2;
                capk = nc;
            }
            ks[nk].rec = rec;
            ks[nk].ok = ok;
            json_object_set_new(by_key, key, json_integer((json_int_t)nk));
            *strrchr(key, '\x1f') = '\0';
            json_t *list = json_object_get(by_unit, key);
            if (!list) {
                list = json_array();
                json_object_set_new(by_unit, key, list);
            }
            json_array_append_new(list, json_integer((json_int_t)nk));
            nk++;
        }
        free(line);
        fclose(fp);
        if (bad)
            goto out;
    }
    /* in plan order: cell runs as the matrix lists them, hosts in shard order */
    size_t total = 0;
    for (size_t i = 0; i < nk; i++) {
        char *s = json_dumps(ks[i].rec, JSON_COMPACT | JSON_REAL_PRECISION(10));
        total += s ? strlen(s) + 1 : 0;
        free(s);
    }
    char *buf = malloc(total + 1);
    if (!buf) {
        sw_error_set(err, "out of memory");
        goto out;
    }
    size_t pos = 0;
    for (int u = 0, t = 0; u < p.nunits; u++) {
        while (u >= p.task_start[t + 1])
            t++;
        const sw_matrix_cell *c = &m->cells[p.unit_cell[u]];
        char key[600];
        snprintf(key, sizeof key, "%s\x1f%d", c->id, p.unit_round[u]);
        json_t *list = json_object_get(by_unit, key);
        size_t j;
        json_t *ix;
        int failed = 0;
        json_array_foreach(list, j, ix) {
            const kept *k = &ks[json_integer_value(ix)];
            char *s = json_dumps(k->rec, JSON_COMPACT | JSON_REAL_PRECISION(10));
            if (s) {
                size_t l = strlen(s);
                memcpy(buf + pos, s, l);
                buf[pos + l] = '\n';
                pos += l + 1;
                free(s);
            }
            failed += !k->ok;
        }
        if (!json_array_size(list)) {
            st->missing++;
            fprintf(out, "collect: missing %s round %d (task %d)\n", c->id, p.unit_round[u], t);
        } else if (failed) {
            st->failed++;
            fprintf(out, "collect: failed  %s round %d (see its record's \"reason\")\n", c->id, p.unit_round[u]);
        }
    }
    char res[4200];
    path_in(res, sizeof res, dir, "results.jsonl");
    rc = sw_write_file_atomic(res, buf, pos, err);
    free(buf);
    if (rc == 0)
        fprintf(out, "collect: %d record%s from %d shard%s -> %s (%zu kept, %d duplicate%s dropped, %d torn line%s "
                     "ignored); %d of %d cell runs missing, %d failed\n",
                st->records, st->records == 1 ? "" : "s", st->shards, st->shards == 1 ? "" : "s", res, nk,
                st->duplicates, st->duplicates == 1 ? "" : "s", st->torn, st->torn == 1 ? "" : "s", st->missing,
                p.nunits, st->failed);
out:
    for (size_t i = 0; i < nk; i++)
        json_decref(ks[i].rec);
    free(ks);
    for (size_t i = 0; i < nn; i++)
        free(names[i]);
    free(names);
    json_decref(by_key);
    json_decref(by_unit);
    json_decref(index);
    sw_slurm_plan_free(&p);
    return rc;
}

/* ---- status ---------------------------------------------------------------------------------- */

int sw_slurm_status(const char *dir, FILE *out, sw_error *err)
{
    json_t *man = manifest_load(dir, err);
    if (!man) {
        if (err && !err->msg[0])
            sw_error_set(err, "'%s' holds no Slurm submission (no slurm/manifest.json)", dir);
        return -1;
    }
    char mpath[4200];
    path_in(mpath, sizeof mpath, dir, "slurm/matrix.ini");
    sw_matrix m;
    if (sw_matrix_load(&m, mpath, err) != 0) {
        json_decref(man);
        return -1;
    }
    char sum[17];
    int rc = -1;
    json_t *done = NULL, *states = NULL;
    sw_slurm_plan p = { 0 };
    if (sw_slurm_checksum(mpath, sum, err) != 0)
        goto out;
    if (strcmp(sum, json_string_value(json_object_get(man, "checksum")))) {
        sw_error_set(err, "%s was edited after submission (checksum %s, the manifest's %s)", mpath, sum,
                     json_string_value(json_object_get(man, "checksum")));
        goto out;
    }
    if (shards_done(dir, &done, err) != 0 || sw_slurm_plan_make(&m, &p, err) != 0)
        goto out;
    char note[512];
    states = task_states(man, p.ntasks, note, sizeof note);
    int complete = 0, recorded = 0;
    for (int t = 0; t < p.ntasks; t++) {
        int miss = task_missing(&m, &p, t, done);
        complete += miss == 0;
        recorded += p.task_start[t + 1] - p.task_start[t] - miss;
    }
    json_t *jobs = json_object_get(man, "jobs");
    fprintf(out, "matrix '%s' in %s: %d of %d tasks complete, %d of %d cell runs recorded; %zu submission%s\n",
            m.name, dir, complete, p.ntasks, recorded, p.nunits, json_array_size(jobs),
            json_array_size(jobs) == 1 ? "" : "s");
    if (note[0])
        fprintf(out, "  (task states incomplete: %s)\n", note);
    fprintf(out, "  %-5s %-9s %-12s %-12s %s\n", "task", "recorded", "state", "node", "log / reason");
    int problems = 0;
    for (int t = 0; t < p.ntasks; t++) {
        int n = p.task_start[t + 1] - p.task_start[t], miss = task_missing(&m, &p, t, done);
        char key[16], rec[32], log[2300] = "";
        snprintf(key, sizeof key, "%d", t);
        snprintf(rec, sizeof rec, "%d/%d", n - miss, n);
        json_t *s = json_object_get(states, key);
        const char *state = s ? json_string_value(json_object_get(s, "state")) : (json_array_size(jobs) ? "unknown"
                                                                                                        : "not submitted");
        const char *node = s ? json_string_value(json_object_get(s, "node")) : "";
        if (s && strcmp(state, "COMPLETED") && !state_active(state)) {
            snprintf(log, sizeof log, "%s/slurm/logs/%lld_%d.out", dir,
                     (long long)json_integer_value(json_object_get(s, "job")), t);
            problems++;
        } else if (s && state_active(state)) {
            snprintf(log, sizeof log, "%s", json_string_value(json_object_get(s, "reason")));
            if (!strcmp(log, "None"))
                log[0] = '\0';
        }
        fprintf(out, "  %-5d %-9s %-12s %-12s %s\n", t, rec, state, node && *node ? node : "-", log);
    }
    if (problems)
        fprintf(out, "  %d task%s ended without completing: `shearbench matrix %s --slurm --resume --out %s` "
                     "submits what is missing\n", problems, problems == 1 ? "" : "s", mpath, dir);
    rc = 0;
out:
    sw_slurm_plan_free(&p);
    json_decref(states);
    json_decref(done);
    json_decref(man);
    sw_matrix_free(&m);
    return rc;
}
