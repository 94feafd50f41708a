/* The matrix runner's pool driver (sw_matrix_int.h): simulated cells in up
 * to `jobs` cell processes at once, and the chunk tuning in the matrix
 * (tune_procs, sw_matrix.h).
 *
 * DESIGN. A simulated cell is deterministic and single-threaded, so cells
 * may run side by side without changing a number; native cells never come
 * here (their time is the host's). Per dataset (loaded once in the parent,
 * inherited copy-on-write by every cell process), the driver keeps a list
 * of units: tuning candidates and cells. A tuned cell waits for its tuning
 * key (variant, machine at its own geometry, P, dataset and the matrix's
 * animation: one cell id without chunk, cache overrides or sweep); a key
 * is decided when every candidate has a record and the best is not at an
 * end that can still grow (sw_matrix.h). Candidates go first, then the
 * cells; the parent alone writes the records files (one write each), so an
 * interrupted run leaves whole records only. A candidate's record goes to
 * DIR/tuning.jsonl under its own cell id (the chunk given); the results
 * file gets the cell's record: the best candidate's when the cell is at
 * the tuning geometry without a sweep (no second run), else a run of the
 * cell with the tuned chunk. Both files resume: records already there are
 * not run again (failed ones neither, as in the sequential driver).
 */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sw_host.h"
#include "sw_matrix_int.h"
#include "sw_probe.h"
#include "sw_record.h"

#define POOL_MAX_JOBS 64
#define TUNE_MAX_CAND 24

static const int default_chunk[] = { 2, 4, 8 };
static const int default_steal[] = { 1, 2 };

static double now_s(void)
{
    return sw_now_ns() / 1e9;
}

/* The mean simulated frame over the steady frames of a record (after
 * sim.first_frames; all frames when there are no others), NAN when the
 * record has no frame times. */
static double steady_ms(json_t *rec)
{
    json_t *fa = json_object_get(json_object_get(rec, "result"), "frame_ms_all");
    size_t n = json_array_size(fa);
    json_t *ff = json_object_get(json_object_get(rec, "sim"), "first_frames");
    size_t w = json_is_integer(ff) && json_integer_value(ff) > 0 ? (size_t)json_integer_value(ff) : 0;
    if (w >= n)
        w = 0;
    double s = 0;
    for (size_t i = w; i < n; i++)
        s += json_number_value(json_array_get(fa, i));
    return n > w ? s / (double)(n - w) : NAN;
}

/* Composited rows a frame, summed over the threads (old: the whole
 * intermediate height; new: the covered rows), or 0. */
static int rows_per_frame(json_t *rec)
{
    json_t *th = json_object_get(rec, "threads");
    json_t *fr = json_object_get(json_object_get(rec, "config"), "frames");
    double rows = 0;
    for (size_t i = 0; i < json_array_size(th); i++)
        rows += json_number_value(json_object_get(json_array_get(th, i), "rows"));
    int f = json_is_integer(fr) ? (int)json_integer_value(fr) : 0;
    return f > 0 ? (int)(rows / f) : 0;
}

/* ---- tuning keys ---- */

typedef struct tkey {
    sw_matrix_cell base;          /* chunk auto, own geometry: its id is the key */
    int n, chunk[TUNE_MAX_CAND];
    int state[TUNE_MAX_CAND];     /* 0 to run, 1 queued or running, 2 have */
    double ms[TUNE_MAX_CAND];     /* steady mean; INFINITY when the run failed */
    int rows;                     /* from a candidate record, 0 unknown */
    int decided, chosen;          /* chosen: index, -1 when every candidate failed */
    char why[256];
} tkey;

typedef struct unit {
    sw_matrix_cell cell;          /* what the cell process runs */
    int key, cand;                /* candidate: key index and candidate index; else -1 */
    int cell_index;               /* a cell of the matrix, else -1 */
} unit;

typedef struct child {
    pid_t pid;
    int fd;
    char *buf;
    size_t n, cap;
    double deadline, t0;
    int unit;
    int index;                    /* the event's number */
} child;

typedef struct pool {
    const sw_matrix *m;
    sw_matrix mt;                 /* the matrix without its sweep: what candidates run */
    const sw_matrix_run_opts *ro;
    sw_matrix_run_stats *st;
    char results[2048], tuning[2100];
    json_t *done;                 /* results ids (sw_matrix_read_done) */
    json_t *cand;                 /* tuning.jsonl: id -> record (ok ones) or a string (the failure) */
    json_t *host;
    tkey *keys;
    int nkeys, ckeys;
    unit *units;
    int nunits, cunits;
    child kids[POOL_MAX_JOBS];
    int nkids, jobs;
    int index, total;
    int runs;                     /* cell processes finished (candidates and cells): max_cells */
    double t0;
} pool;

static int candidate_id(pool *p, const tkey *k, int chunk, sw_matrix_cell *out)
{
    *out = k->base;
    if (sw_matrix_uses_chunk(out->variant))
        out->chunk = chunk;
    else
        out->steal_chunk = chunk;
    sw_matrix_cell_id(&p->mt, out);
    return 0;
}

static int key_add_cand(tkey *k, int chunk)
{
    for (int i = 0; i < k->n; i++)
        if (k->chunk[i] == chunk)
            return 0;
    if (k->n >= TUNE_MAX_CAND || chunk < 1)
        return -1;
    k->chunk[k->n] = chunk;
    k->state[k->n] = 0;
    k->ms[k->n] = NAN;
    k->n++;
    return 1;
}

/* The key of tuned cell c (created with its first candidates). */
static int key_of(pool *p, const sw_matrix_cell *c, sw_error *err)
{
    sw_matrix_cell b = *c;
    b.cache_size = 0;
    b.line = b.assoc = 0;
    b.chunk = b.steal_chunk = 0;
    sw_matrix_cell_id(&p->mt, &b);
    for (int i = 0; i < p->nkeys; i++)
        if (!strcmp(p->keys[i].base.id, b.id))
            return i;
    if (p->nkeys == p->ckeys) {
        int nc = p->ckeys ? 2 * p->ckeys : 16;
        tkey *nk = realloc(p->keys, (size_t)nc * sizeof *nk);
        if (!nk)
            return sw_error_set(err, "out of memory for the tuning keys");
        p->keys = nk;
        p->ckeys = nc;
    }
    tkey *k = &p->keys[p->nkeys];
    memset(k, 0, sizeof *k);
    k->base = b;
    k->chosen = -1;
    const int old = sw_matrix_uses_chunk(c->variant);
    const int *list = old ? (p->m->ntune_chunk ? p->m->tune_chunk : default_chunk)
                          : (p->m->ntune_steal ? p->m->tune_steal : default_steal);
    int nl = old ? (p->m->ntune_chunk ? p->m->ntune_chunk : (int)SW_ARRAY_LEN(default_chunk))
                 : (p->m->ntune_steal ? p->m->ntune_steal : (int)SW_ARRAY_LEN(default_steal));
    for (int i = 0; i < nl; i++)
        key_add_cand(k, list[i]);
    return p->nkeys++;
}

/* Takes what tuning.jsonl knows about key k's candidates; then, when all
 * have results, grows the list at the end where the best lies or decides. */
static void key_update(pool *p, tkey *k)
{
    if (k->decided)
        return;
    for (;;) {
        int pending = 0;
        for (int i = 0; i < k->n; i++) {
            if (k->state[i] == 2)
                continue;
            sw_matrix_cell cc;
            candidate_id(p, k, k->chunk[i], &cc);
            json_t *r = json_object_get(p->cand, cc.id);
            if (json_is_object(r)) {
                k->ms[i] = steady_ms(r);
                if (!isfinite(k->ms[i]))
                    k->ms[i] = INFINITY;
                if (!k->rows)
                    k->rows = rows_per_frame(r);
                k->state[i] = 2;
            } else if (json_is_string(r)) {
                k->ms[i] = INFINITY;
                if (!k->why[0])
                    snprintf(k->why, sizeof k->why, "chunk %d: %s", k->chunk[i], json_string_value(r));
                k->state[i] = 2;
            } else {
                pending = 1;
            }
        }
        if (pending)
            return;
        int best = -1, lo = -1, hi = -1;
        for (int i = 0; i < k->n; i++) {
            if (isfinite(k->ms[i]) &&
                (best < 0 || k->ms[i] < k->ms[best] || (k->ms[i] == k->ms[best] && k->chunk[i] < k->chunk[best])))
                best = i;
            if (lo < 0 || k->chunk[i] < k->chunk[lo])
                lo = i;
            if (hi < 0 || k->chunk[i] > k->chunk[hi])
                hi = i;
        }
        if (best < 0) {
            k->decided = 1;
            k->chosen = -1;
            return;
        }
        /* a chunk beyond a processor's share of the rows leaves some with none */
        const int cap = k->rows > 0 ? SW_MAX(1, k->rows / SW_MAX(1, k->base.threads)) : 1 << 20;
        int grew = 0;
        if (best == hi && 2 * k->chunk[hi] <= cap)
            grew = key_add_cand(k, 2 * k->chunk[hi]) > 0;
        else if (best == lo && k->chunk[lo] > 1)
            grew = key_add_cand(k, k->chunk[lo] / 2) > 0;
        if (!grew) {
            k->decided = 1;
            k->chosen = best;
            return;
        }
    }
}

/* ---- records files ---- */

/* tuning.jsonl into p->cand (the torn last line, if any, cut first). */
static int read_candidates(pool *p, sw_error *err)
{
    json_t *ids = NULL;
    if (sw_matrix_read_done(p->tuning, 1, &ids, err) < 0) {
        json_decref(ids);
        return -1;
    }
    json_decref(ids);
    p->cand = json_object();
    FILE *f = fopen(p->tuning, "r");
    if (!f)
        return errno == ENOENT ? 0 : sw_error_set(err, "cannot open '%s': %s", p->tuning, strerror(errno));
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    while ((len = getline(&line, &cap, f)) > 0) {
        json_t *rec = json_loadb(line, (size_t)len, 0, NULL);
        const char *id = rec ? json_string_value(json_object_get(rec, "cell")) : NULL;
        const char *status = rec ? json_string_value(json_object_get(rec, "status")) : NULL;
        if (id && status && !strcmp(status, "ok"))
            json_object_set(p->cand, id, rec);
        else if (id && !json_object_get(p->cand, id))
            json_object_set_new(p->cand, id, json_string(json_string_value(json_object_get(rec, "reason"))
                                                             ? json_string_value(json_object_get(rec, "reason"))
                                                             : "failed"));
        json_decref(rec);
    }
    free(line);
    fclose(f);
    return 0;
}

/* The "tuning" object of a tuned cell's record. */
static json_t *tuning_json(const tkey *k)
{
    json_t *cands = json_array();
    int order[TUNE_MAX_CAND];
    for (int i = 0; i < k->n; i++)
        order[i] = i;
    for (int i = 1; i < k->n; i++)
        for (int j = i; j > 0 && k->chunk[order[j - 1]] > k->chunk[order[j]]; j--) {
            int t = order[j];
            order[j] = order[j - 1];
            order[j - 1] = t;
        }
    for (int a = 0; a < k->n; a++) {
        int i = order[a];
        json_array_append_new(cands, json_pack("{s:i, s:o}", "chunk", k->chunk[i], "steady_ms",
                                               isfinite(k->ms[i]) ? json_real(k->ms[i]) : json_null()));
    }
    return json_pack("{s:s, s:s, s:s, s:i, s:o, s:s}", "rule",
                     "the candidate with the lowest mean simulated frame over the steady frames (after the "
                     "first `warmup`), ties to the smaller chunk; candidates from the matrix's list, grown by "
                     "powers of two at the end where the best lies (up to the composited rows per processor) "
                     "until the best is inside; at the machine's own geometry, without a sweep",
                     "what", sw_matrix_uses_chunk(k->base.variant) ? "task chunk" : "steal chunk", "key", k->base.id,
                     "chosen", k->chunk[k->chosen], "candidates", cands, "records", "tuning.jsonl");
}

/* Marks a cell's record as tuned (its chunk and candidates). */
static void mark_tuned(json_t *rec, const tkey *k)
{
    json_t *cfg = json_object_get(rec, "config");
    if (cfg)
        json_object_set_new(cfg, "chunk_source", json_string("tuned"));
    json_object_set_new(rec, "tuning", tuning_json(k));
}

static int write_cell_record(pool *p, const sw_matrix_cell *c, json_t *rec, sw_error *err)
{
    json_object_set_new(rec, "matrix", json_string(p->m->name));
    json_object_set_new(rec, "cell", json_string(c->id));
    json_object_set_new(rec, "round", json_integer(1));
    json_object_set_new(rec, "rounds", json_integer(1));
    if (p->ro->extra)
        json_object_update(rec, p->ro->extra);
    return sw_record_write(p->results, rec, 1, err);
}

/* ---- units and cell processes ---- */

static int add_unit(pool *p, const sw_matrix_cell *c, int key, int cand, int cell_index, sw_error *err)
{
    if (p->nunits == p->cunits) {
        int nc = p->cunits ? 2 * p->cunits : 64;
        unit *nu = realloc(p->units, (size_t)nc * sizeof *nu);
        if (!nu)
            return sw_error_set(err, "out of memory for the matrix's units");
        p->units = nu;
        p->cunits = nc;
    }
    unit *u = &p->units[p->nunits++];
    u->cell = *c;
    u->key = key;
    u->cand = cand;
    u->cell_index = cell_index;
    return 0;
}

static void event(pool *p, const sw_matrix_cell *c, int index, int finished, int ok, json_t *rec,
                  const char *reason, double cell_s)
{
    if (!p->ro->event)
        return;
    sw_matrix_event ev = { .index = index, .total = p->total, .cell = c, .round = 1, .rounds = 1,
                           .finished = finished, .ok = ok, .elapsed_s = now_s() - p->t0, .cell_s = cell_s,
                           .reason = reason, .host_giter_s = NAN };
    if (rec) {
        json_t *fm = json_object_get(json_object_get(rec, "result"), "frame_ms");
        ev.median_ms = json_number_value(json_object_get(fm, "median"));
        ev.p25_ms = json_number_value(json_object_get(fm, "p25"));
        ev.p75_ms = json_number_value(json_object_get(fm, "p75"));
    }
    p->ro->event(p->ro->ctx, &ev);
}

/* Cell c is a record a tuning already made (src: its candidate's record,
 * or a cell of the same id): a copy of it, marked tuned when k is given,
 * written as c's record and counted, with no second run. */
static int reuse_record(pool *p, const sw_matrix_cell *c, json_t *src, const tkey *k, sw_error *err)
{
    json_t *rec = json_deep_copy(src);
    if (!rec)
        return sw_error_set(err, "out of memory");
    if (k)
        mark_tuned(rec, k);
    json_object_del(rec, "tuning_candidate");
    int wrc = write_cell_record(p, c, rec, err);
    p->st->run++;
    p->st->ok++;
    p->total++;
    event(p, c, ++p->index, 1, 1, rec, NULL, 0);
    json_decref(rec);
    return wrc ? -1 : 0;
}

static int start_child(pool *p, sw_matrix_loaded *ds, int ui, sw_error *err)
{
    unit *u = &p->units[ui];
    int fd;
    pid_t pid = sw_matrix_fork_cell(u->cand >= 0 ? &p->mt : p->m, &u->cell, &ds->r, &ds->vi, p->host,
                                    p->ro->out_dir, &fd, err);
    if (pid < 0)
        return -1;
    child *k = &p->kids[p->nkids++];
    memset(k, 0, sizeof *k);
    k->pid = pid;
    k->fd = fd;
    k->unit = ui;
    k->t0 = now_s();
    k->deadline = k->t0 + p->m->cell_budget_s;
    k->index = ++p->index;
    event(p, &u->cell, k->index, 0, 0, NULL, NULL, 0);
    return 0;
}

static void kill_all(pool *p)
{
    for (int i = 0; i < p->nkids; i++) {
        kill(p->kids[i].pid, SIGKILL);
        close(p->kids[i].fd);
        int status;
        while (waitpid(p->kids[i].pid, &status, 0) < 0 && errno == EINTR) {
        }
        free(p->kids[i].buf);
    }
    p->nkids = 0;
}

/* A finished cell process: its record (or failure) into the right file.
 * timed_out: killed at the cell budget. Returns -1 when a file cannot be
 * written, 1 when the stop was asked for (the child died of SIGINT/TERM). */
static int finish_child(pool *p, int ki, int timed_out, sw_error *err)
{
    child *k = &p->kids[ki];
    close(k->fd);
    if (timed_out)
        kill(k->pid, SIGKILL);
    int status = 0;
    while (waitpid(k->pid, &status, 0) < 0 && errno == EINTR) {
    }
    const unit *u = &p->units[k->unit];
    char reason[SW_ERROR_MAX] = "";
    json_t *rec = NULL;
    int stopped = WIFSIGNALED(status) && (WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGTERM);
    if (timed_out) {
        snprintf(reason, sizeof reason, "exceeded the cell budget of %g s (cell_budget)", p->m->cell_budget_s);
    } else if (WIFSIGNALED(status)) {
        snprintf(reason, sizeof reason, "crashed: signal %d (%s)", WTERMSIG(status), strsignal(WTERMSIG(status)));
    } else if (!k->buf) {
        snprintf(reason, sizeof reason, "the cell process exited with status %d and no record", WEXITSTATUS(status));
    } else {
        k->buf[k->n] = '\0';
        if (k->n > 0 && k->buf[0] == 'R' && WEXITSTATUS(status) == 0) {
            json_error_t je;
            rec = json_loadb(k->buf + 1, k->n - 1, 0, &je);
            if (!rec)
                snprintf(reason, sizeof reason, "the cell's record is not JSON: %s", je.text);
        } else if (k->n > 0 && k->buf[0] == 'E') {
            snprintf(reason, sizeof reason, "%s", k->buf + 1);
        } else {
            snprintf(reason, sizeof reason, "the cell process exited with status %d and no record",
                     WEXITSTATUS(status));
        }
    }
    free(k->buf);
    double cell_s = now_s() - k->t0;
    int index = k->index;
    p->kids[ki] = p->kids[--p->nkids];
    if (stopped || (p->ro->stop && *p->ro->stop)) {
        json_decref(rec);
        return 1;
    }
    int rc = 0;
    p->runs++;
    if (u->cand >= 0)
        p->st->tuning_runs++;
    else
        p->st->run++;
    if (u->cand >= 0) {
        /* a tuning candidate: its own record, under its own id, in tuning.jsonl */
        tkey *tk = &p->keys[u->key];
        if (rec) {
            json_object_set_new(rec, "matrix", json_string(p->m->name));
            json_object_set_new(rec, "cell", json_string(u->cell.id));
            json_object_set_new(rec, "tuning_candidate", json_pack("{s:s, s:i}", "key", tk->base.id, "chunk",
                                                                    tk->chunk[u->cand]));
            rc = sw_record_write(p->tuning, rec, 1, err);
            json_object_set(p->cand, u->cell.id, rec);
        } else {
            rc = sw_matrix_write_failed(p->tuning, &p->mt, &u->cell, 1, reason, p->host, NULL, err);
            json_object_set_new(p->cand, u->cell.id, json_string(reason));
        }
        tk->state[u->cand] = 0;      /* key_update reads it back from p->cand */
        key_update(p, tk);
    } else {
        if (rec) {
            if (u->key >= 0)
                mark_tuned(rec, &p->keys[u->key]);
            rc = write_cell_record(p, &u->cell, rec, err);
            p->st->ok++;
        } else {
            rc = sw_matrix_write_failed(p->results, p->m, &u->cell, 1, reason, p->host, p->ro->extra, err);
            p->st->failed++;
        }
    }
    event(p, &u->cell, index, 1, rec != NULL, rec, rec ? NULL : reason, cell_s);
    json_decref(rec);
    return rc ? -1 : 0;
}

/* Reads what the running children sent, up to 200 ms; finishes the ones
 * that closed their pipe or ran out of budget. */
static int poll_children(pool *p, sw_error *err)
{
    struct pollfd pf[POOL_MAX_JOBS];
    double t = now_s(), wait = 0.2;
    for (int i = 0; i < p->nkids; i++) {
        pf[i].fd = p->kids[i].fd;
        pf[i].events = POLLIN;
        pf[i].revents = 0;
        wait = SW_MIN(wait, SW_MAX(0, p->kids[i].deadline - t));
    }
    int pr = poll(pf, (nfds_t)p->nkids, (int)(wait * 1000) + 1);
    if (pr < 0 && errno != EINTR)
        return sw_error_set(err, "poll: %s", strerror(errno));
    int n = p->nkids;
    int closed[POOL_MAX_JOBS] = { 0 };
    for (int i = 0; i < n; i++) {
        child *k = &p->kids[i];
        if (pr > 0 && (pf[i].revents & (POLLIN | POLLHUP | POLLERR))) {
            if (!k->buf || k->n + 4096 > k->cap) {
                size_t nc = k->cap ? 2 * k->cap : 1 << 16;
                char *nb = realloc(k->buf, nc);
                if (!nb)
                    return sw_error_set(err, "out of memory reading a cell's record");
                k->buf = nb;
                k->cap = nc;
            }
            ssize_t got = read(k->fd, k->buf + k->n, k->cap - k->n - 1);
            if (got < 0 && errno == EINTR)
                continue;
            if (got <= 0)
                closed[i] = 1;
            else
                k->n += (size_t)got;
        } else if (now_s() >= k->deadline) {
            closed[i] = 2;
        }
    }
    /* finish from the end: finish_child moves the last child into the slot */
    for (int i = n - 1; i >= 0; i--)
        if (closed[i]) {
            int rc = finish_child(p, i, closed[i] == 2, err);
            if (rc)
                return rc;
        }
    return 0;
}

/* ---- the driver ---- */

static int run_dataset(pool *p, int g, int end, sw_matrix_loaded *ds, sw_error *err)
{
    const sw_matrix *m = p->m;
    const sw_matrix_run_opts *ro = p->ro;
    /* the cells still to do, and the tuning keys they need */
    int *cells = calloc((size_t)(end - g) + 1, sizeof *cells), *ckey = calloc((size_t)(end - g) + 1, sizeof *ckey);
    int ncells = 0, rc = 0;
    if (!cells || !ckey) {
        free(cells);
        free(ckey);
        return sw_error_set(err, "out of memory");
    }
    for (int i = g; i < end; i++) {
        const sw_matrix_cell *c = &m->cells[i];
        if ((ro->only && !ro->only[i]) || sw_matrix_done_has(p->done, c->id, 1))
            continue;
        ckey[ncells] = -1;
        if (sw_matrix_cell_tuned(m, c) && (ckey[ncells] = key_of(p, c, err)) < 0) {
            rc = -1;
            goto out;
        }
        cells[ncells++] = i;
    }
    if (!ncells)
        goto out;
    sw_matrix_load_dataset(m, &m->cells[cells[0]], ds);
    if (!ds->have) {
        /* nothing can run: every candidate fails with the dataset's reason
         * (not written: the next run may find the dataset) */
        char why[SW_ERROR_MAX + 16];
        snprintf(why, sizeof why, "dataset: %s", ds->err);
        for (int a = 0; a < p->nkeys; a++)
            for (int i = 0; i < p->keys[a].n; i++) {
                sw_matrix_cell cc;
                candidate_id(p, &p->keys[a], p->keys[a].chunk[i], &cc);
                if (!json_object_get(p->cand, cc.id))
                    json_object_set_new(p->cand, cc.id, json_string(why));
            }
    }
    int *cell_state = calloc((size_t)ncells, sizeof *cell_state);   /* 0 waiting, 1 queued, 2 done */
    if (!cell_state) {
        rc = sw_error_set(err, "out of memory");
        goto out;
    }
    p->nunits = 0;
    int next = 0;    /* the next unit to start */
    for (;;) {
        if (ro->stop && *ro->stop) {
            kill_all(p);
            rc = SW_MATRIX_STOPPED;
            break;
        }
        /* new units: candidates of undecided keys, then cells that can go */
        for (int a = 0; a < p->nkeys; a++) {
            tkey *k = &p->keys[a];
            key_update(p, k);
            for (int i = 0; !k->decided && i < k->n; i++)
                if (k->state[i] == 0) {
                    sw_matrix_cell cc;
                    candidate_id(p, k, k->chunk[i], &cc);
                    if (add_unit(p, &cc, a, i, -1, err) != 0) {
                        rc = -1;
                        goto stop;
                    }
                    k->state[i] = 1;
                    p->total++;
                }
        }
        for (int j = 0; j < ncells; j++) {
            if (cell_state[j])
                continue;
            const sw_matrix_cell *c = &m->cells[cells[j]];
            tkey *k = ckey[j] >= 0 ? &p->keys[ckey[j]] : NULL;
            if (k && !k->decided)
                continue;
            cell_state[j] = 1;
            if (!ds->have) {
                char why[SW_ERROR_MAX + 16];
                snprintf(why, sizeof why, "dataset: %s", ds->err);
                if (sw_matrix_write_failed(p->results, m, c, 1, why, p->host, ro->extra, err) != 0) {
                    rc = -1;
                    goto stop;
                }
                p->st->failed++;
                continue;
            }
            if (k && k->chosen < 0) {
                char why[400];
                snprintf(why, sizeof why, "tuning failed: every candidate chunk failed (%s)", k->why);
                if (sw_matrix_write_failed(p->results, m, c, 1, why, p->host, ro->extra, err) != 0) {
                    rc = -1;
                    goto stop;
                }
                p->st->failed++;
                continue;
            }
            if (k && !c->cache_size && !c->line && !c->assoc && !m->nsweep) {
                /* the cell is its best candidate: that record, no second run */
                sw_matrix_cell cc;
                candidate_id(p, k, k->chunk[k->chosen], &cc);
                if (reuse_record(p, c, json_object_get(p->cand, cc.id), k, err) != 0) {
                    rc = -1;
                    goto stop;
                }
                continue;
            }
            json_t *same = !k ? json_object_get(p->cand, c->id) : NULL;
            if (json_is_object(same)) {
                /* a cell with its chunk given that a tuning already ran
                 * (same id): that record, no second run */
                if (reuse_record(p, c, same, NULL, err) != 0) {
                    rc = -1;
                    goto stop;
                }
                continue;
            }
            sw_matrix_cell run = *c;
            if (k) {
                if (sw_matrix_uses_chunk(run.variant))
                    run.chunk = k->chunk[k->chosen];
                else
                    run.steal_chunk = k->chunk[k->chosen];
                /* the record keeps the cell's own id (chunk = auto) */
            }
            if (add_unit(p, &run, ckey[j], -1, cells[j], err) != 0) {
                rc = -1;
                goto stop;
            }
            p->total++;
        }
        /* start what fits */
        while (p->nkids < p->jobs && next < p->nunits) {
            if (ro->max_cells > 0 && p->runs + p->nkids >= ro->max_cells)
                break;
            if (start_child(p, ds, next++, err) != 0) {
                rc = -1;
                goto stop;
            }
        }
        if (!p->nkids) {
            int waiting = 0;
            for (int j = 0; j < ncells; j++)
                waiting |= !cell_state[j];
            if (next < p->nunits || waiting)
                rc = ro->max_cells > 0 && p->runs >= ro->max_cells ? SW_MATRIX_STOPPED : 0;
            if (rc == 0 && waiting && next >= p->nunits) {
                /* cannot happen: a key with nothing to run is decided */
                rc = sw_error_set(err, "matrix '%s': the tuning of a cell did not conclude", m->name);
            }
            break;
        }
        int prc = poll_children(p, err);
        if (prc == 1) {
            kill_all(p);
            rc = SW_MATRIX_STOPPED;
            break;
        }
        if (prc < 0) {
            kill_all(p);
            rc = -1;
            break;
        }
    }
stop:
    if (rc == -1)
        kill_all(p);
    free(cell_state);
out:
    free(cells);
    free(ckey);
    return rc;
}

int sw_matrix_run_pool(const sw_matrix *m, const sw_matrix_run_opts *ro, sw_matrix_run_stats *st, sw_error *err)
{
    memset(st, 0, sizeof *st);
    if (ro->only && m->ntune_procs)
        return sw_error_usage(err, "matrix '%s': tuning in the matrix (tune_procs) runs in one process, not "
                                   "split into tasks", m->name);
    pool p;
    memset(&p, 0, sizeof p);
    p.m = m;
    p.mt = *m;
    p.mt.nsweep = 0;
    p.ro = ro;
    p.st = st;
    p.jobs = ro->jobs < 1 ? 1 : ro->jobs > POOL_MAX_JOBS ? POOL_MAX_JOBS : ro->jobs;
    p.t0 = now_s();
    if (sw_mkdir_p(ro->out_dir, err) != 0)
        return -1;
    if (ro->results)
        snprintf(p.results, sizeof p.results, "%s", ro->results);
    else
        snprintf(p.results, sizeof p.results, "%s/results.jsonl", ro->out_dir);
    snprintf(p.tuning, sizeof p.tuning, "%s/tuning.jsonl", ro->out_dir);
    if (ro->resume || ro->results) {
        if (sw_matrix_read_done(p.results, 1, &p.done, err) < 0) {
            json_decref(p.done);
            return -1;
        }
    } else {
        p.done = json_object();
        const char *files[2] = { p.results, p.tuning };
        for (int i = 0; i < 2; i++) {
            struct stat sb;
            char prev[2200];
            snprintf(prev, sizeof prev, "%s.prev", files[i]);
            if (stat(files[i], &sb) == 0 && rename(files[i], prev) != 0) {
                json_decref(p.done);
                return sw_error_set(err, "cannot move '%s' aside: %s", files[i], strerror(errno));
            }
        }
    }
    int rc = 0;
    if (read_candidates(&p, err) != 0) {
        rc = -1;
        goto out;
    }
    int mine = 0, pending = 0;
    for (int i = 0; i < m->ncells; i++)
        if (!ro->only || ro->only[i]) {
            mine++;
            pending += !sw_matrix_done_has(p.done, m->cells[i].id, 1);
        }
    st->skipped = mine - pending;
    sw_host h;
    if (sw_host_collect(&h, NULL) == 0)
        p.host = sw_host_to_json(&h);
    sw_probe_attach_summary(p.host);
    sw_matrix_loaded ds;
    memset(&ds, 0, sizeof ds);
    for (int g = 0, end; g < m->ncells && rc == 0; g = end) {
        for (end = g + 1; end < m->ncells && !strcmp(m->cells[end].dataset, m->cells[g].dataset); end++) {
        }
        rc = run_dataset(&p, g, end, &ds, err);
    }
    if (ds.have)
        sw_renderer_free(&ds.r);
    json_decref(p.host);
out:
    json_decref(p.done);
    json_decref(p.cand);
    free(p.keys);
    free(p.units);
    if (rc == 0 && st->failed)
        rc = SW_MATRIX_FAILED_CELLS;
    return rc;
}
