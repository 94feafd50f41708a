/*
 * The matrix file (sw_matrix.h): its keys read through sw_ini, the checks
 * that need the whole file, and the expansion into cells. The runner is
 * sw_matrix.c.
 */
#include "sw_matrix.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_dataset.h"
#include "sw_ini.h"
#include "sw_scene.h"
#include "sw_variants.h"
#include "sim_machine.h"
#include "sw_matrix_int.h"

typedef struct parse_ctx {
    sw_matrix *m;
    const char *path;
    int line;                /* the key's line (sw_ini's, or a key_line for later checks) */
    sw_error *err;
    int failed;
    unsigned seen;           /* bit per key: duplicates are errors */
    int key_line[32];
} parse_ctx;

static const char *const keys[] = { "name", "datasets", "variants", "threads", "chunk", "steal_chunk",
                                    "frames", "step", "warmup", "reps", "size", "view", "counters",
                                    "cell_budget", "machines", "procs", "cache_size", "line", "assoc",
                                    "sweep_cache", "scene", "rounds", "tune_procs", "tune_chunk",
                                    "tune_steal_chunk" };
enum { K_NAME, K_DATASETS, K_VARIANTS, K_THREADS, K_CHUNK, K_STEAL, K_FRAMES, K_STEP, K_WARMUP,
       K_REPS, K_SIZE, K_VIEW, K_COUNTERS, K_BUDGET, K_MACHINES, K_PROCS, K_CACHE, K_LINE, K_ASSOC,
       K_SWEEP, K_SCENE, K_ROUNDS, K_TUNE_PROCS, K_TUNE_CHUNK, K_TUNE_STEAL };

static int fail(parse_ctx *c, const char *key, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int fail(parse_ctx *c, const char *key, const char *fmt, ...)
{
    if (c->failed)
        return 0;
    char msg[SW_ERROR_MAX / 2];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    sw_error_usage(c->err, "%s:%d: key '%s': %s", c->path, c->line, key, msg);
    c->failed = 1;
    return 0;
}

/* Splits a comma/space separated list into items; returns the count or -1. */
static int split(parse_ctx *c, const char *key, const char *value, char items[][SW_MATRIX_NAME])
{
    int n = 0;
    const char *p = value;
    while (*p) {
        while (*p == ',' || *p == ' ' || *p == '\t')
            p++;
        if (!*p)
            break;
        const char *q = p;
        while (*q && *q != ',' && *q != ' ' && *q != '\t')
            q++;
        if (n == SW_MATRIX_MAX_LIST)
            return fail(c, key, "more than %d values", SW_MATRIX_MAX_LIST), -1;
        if ((size_t)(q - p) >= SW_MATRIX_NAME)
            return fail(c, key, "value '%.40s...' too long", p), -1;
        memcpy(items[n], p, (size_t)(q - p));
        items[n][q - p] = '\0';
        n++;
        p = q;
    }
    if (n == 0)
        return fail(c, key, "empty list"), -1;
    return n;
}

static int parse_long(parse_ctx *c, const char *key, const char *s, long lo, long hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno)
        return fail(c, key, "'%s' is not an integer", s), -1;
    if (v < lo || v > hi)
        return fail(c, key, "%ld must be in %ld..%ld", v, lo, hi), -1;
    *out = (int)v;
    return 0;
}

static int parse_int_list(parse_ctx *c, const char *key, const char *value, int allow_auto, long lo,
                          long hi, int *out, int *n_out)
{
    char (*list)[SW_MATRIX_NAME] = malloc(sizeof(char[SW_MATRIX_MAX_LIST][SW_MATRIX_NAME]));
    if (!list)
        return fail(c, key, "out of memory"), -1;
    int n = split(c, key, value, list);
    int rc = n < 0 ? -1 : 0;
    for (int i = 0; i < n && rc == 0; i++) {
        if (allow_auto && !strcmp(list[i], "auto"))
            out[i] = 0;
        else
            rc = parse_long(c, key, list[i], lo, hi, &out[i]);
    }
    free(list);
    if (rc == 0)
        *n_out = n;
    return rc;
}

static int check_dataset(parse_ctx *c, const char *key, const char *name)
{
    const sw_dataset_entry *e;
    int dim[3];
    sw_error e2 = { { 0 }, 0 };
    int rc = sw_dataset_find(name, &e, dim, &e2);
    if (rc < 0)
        return fail(c, key, "%s", e2.msg), -1;
    if (rc == 0 && access(name, R_OK) != 0)
        return fail(c, key, "unknown dataset '%s' (not in the catalog, see `shearbench datasets`, "
                            "and no such file)", name), -1;
    return 0;
}

static int handle_key(parse_ctx *c, const char *section, const char *name, const char *value)
{
    sw_matrix *m = c->m;
    int in_sim = !strcmp(section, "sim");
    if (strcmp(section, "matrix") && !in_sim)
        return fail(c, name, "in unknown section [%s] (known: [matrix], and [sim] for the simulator keys)",
                    section);
    int k = -1;
    for (size_t i = 0; i < SW_ARRAY_LEN(keys); i++)
        if (!strcmp(name, keys[i]))
            k = (int)i;
    if (k < 0 && !strcmp(name, "image_size"))
        k = K_SIZE;
    if (in_sim && k >= 0 && (k < K_MACHINES || k == K_ROUNDS))
        return fail(c, name, "not a simulator key: put it in [matrix] ([sim] holds machines, procs, cache_size, "
                             "line, assoc, sweep_cache, tune_procs, tune_chunk, tune_steal_chunk)");
    if (k < 0)
        return fail(c, name, "unknown key (known: name, datasets, variants, threads, chunk, steal_chunk, "
                             "frames, step, warmup, reps, rounds, size, view, counters, cell_budget, scene; "
                             "simulator: "
                             "machines, procs, cache_size, line, assoc, sweep_cache, tune_procs, tune_chunk, "
                             "tune_steal_chunk)");
    if (c->seen & (1u << k))
        return fail(c, name, "given twice (first on line %d)", c->key_line[k]);
    c->seen |= 1u << k;
    c->key_line[k] = c->line;
    char (*list)[SW_MATRIX_NAME] = NULL;
    int rc = 0, n;
    switch (k) {
    case K_NAME:
        if (!*value || strlen(value) >= sizeof m->name || strchr(value, '/'))
            return fail(c, name, "'%s': must be 1..%zu characters without '/'", value, sizeof m->name - 1);
        snprintf(m->name, sizeof m->name, "%s", value);
        break;
    case K_DATASETS:
    case K_VARIANTS:
        list = malloc(sizeof(char[SW_MATRIX_MAX_LIST][SW_MATRIX_NAME]));
        if (!list)
            return fail(c, name, "out of memory");
        n = split(c, name, value, list);
        for (int i = 0; i < n && rc == 0; i++) {
            if (k == K_DATASETS) {
                rc = check_dataset(c, name, list[i]);
                snprintf(m->datasets[i], sizeof m->datasets[i], "%s", list[i]);
            } else {
                sw_variant_kind vk;
                if (sw_variant_parse(list[i], &vk, NULL) != 0) {
                    char known[256] = "";
                    for (int v = 0; v < SW_VAR_COUNT; v++)
                        snprintf(known + strlen(known), sizeof known - strlen(known), "%s%s", v ? ", " : "",
                                 sw_variant_names[v]);
                    fail(c, name, "unknown variant '%s' (known: %s)", list[i], known);
                    rc = -1;
                } else {
                    snprintf(m->variants[i], sizeof m->variants[i], "%s", sw_variant_names[vk]);
                }
            }
        }
        free(list);
        if (n < 0 || rc)
            return 0;
        if (k == K_DATASETS)
            m->ndatasets = n;
        else
            m->nvariants = n;
        break;
    case K_THREADS: rc = parse_int_list(c, name, value, 0, 1, 1024, m->threads, &m->nthreads); break;
    case K_CHUNK: rc = parse_int_list(c, name, value, 1, 1, 1 << 20, m->chunks, &m->nchunks); break;
    case K_STEAL: rc = parse_int_list(c, name, value, 1, 1, 1 << 20, m->steals, &m->nsteals); break;
    case K_FRAMES: rc = parse_long(c, name, value, 1, 100000, &m->frames); break;
    case K_WARMUP: rc = parse_long(c, name, value, 0, 100000, &m->warmup); break;
    case K_REPS: rc = parse_long(c, name, value, 1, 100000, &m->reps); break;
    case K_ROUNDS: rc = parse_long(c, name, value, 1, 1000, &m->rounds); break;
    case K_STEP:
    case K_BUDGET: {
        char *end;
        errno = 0;
        double v = strtod(value, &end);
        if (end == value || *end || errno || !isfinite(v))
            return fail(c, name, "'%s' is not a number", value);
        if (k == K_STEP && (v < -360 || v > 360))
            return fail(c, name, "%g must be in [-360, 360]", v);
        if (k == K_BUDGET && v <= 0)
            return fail(c, name, "%g must be > 0 seconds", v);
        if (k == K_STEP)
            m->step = v;
        else
            m->cell_budget_s = v;
        break;
    }
    case K_SIZE: {
        int a, b;
        char ch;
        if (!strcmp(value, "volume")) {
            /* each dataset's longest edge, resolved in expand() */
            m->size_volume = 1;
            break;
        }
        if (sscanf(value, "%d%c", &a, &ch) == 1)
            b = a;
        else if (sscanf(value, "%dx%d%c", &a, &b, &ch) != 2)
            return fail(c, name, "'%s': expected N, WxH or volume", value);
        if (a < 1 || b < 1 || a > 16384 || b > 16384)
            return fail(c, name, "'%s': each side must be 1..16384", value);
        m->image_w = a;
        m->image_h = b;
        break;
    }
    case K_VIEW: {
        sw_view v;
        sw_error e2 = { { 0 }, 0 };
        if (strlen(value) >= sizeof m->view || sw_view_parse(&v, value, &e2) != 0)
            return fail(c, name, "'%s': %s", value, e2.msg[0] ? e2.msg : "too long");
        snprintf(m->view, sizeof m->view, "%s", value);
        break;
    }
    case K_SCENE: {
        /* the look of every cell (transfer function, effects) from a scene
         * file; datasets, frames, step, size and view stay the matrix's */
        sw_scene sc;
        sw_error e2 = { { 0 }, 0 };
        if (strlen(value) >= sizeof m->scene || sw_scene_load(value, &sc, &e2) != 0)
            return fail(c, name, "'%s': %s", value, e2.msg[0] ? e2.msg : "too long");
        snprintf(m->scene, sizeof m->scene, "%s", value);
        break;
    }
    case K_COUNTERS:
        if (!*value || strlen(value) >= sizeof m->counters)
            return fail(c, name, "'%s': must be 1..%zu characters", value, sizeof m->counters - 1);
        snprintf(m->counters, sizeof m->counters, "%s", value);
        break;
    case K_MACHINES:
        list = malloc(sizeof(char[SW_MATRIX_MAX_LIST][SW_MATRIX_NAME]));
        if (!list)
            return fail(c, name, "out of memory");
        n = split(c, name, value, list);
        for (int i = 0; i < n && rc == 0; i++) {
            sim_machine mach;
            sw_error e2 = { { 0 }, 0 };
            if (sim_machine_load(list[i], &mach, &e2) != 0) {
                fail(c, name, "%s", e2.msg);
                rc = -1;
            }
            snprintf(m->machines[i], sizeof m->machines[i], "%s", list[i]);
        }
        free(list);
        if (n < 0 || rc)
            return 0;
        m->nmachines = n;
        m->sim = 1;
        break;
    case K_PROCS: rc = parse_int_list(c, name, value, 0, 1, SIM_MAX_PROCS, m->threads, &m->nthreads); break;
    case K_TUNE_PROCS: rc = parse_int_list(c, name, value, 0, 1, SIM_MAX_PROCS, m->tune_procs, &m->ntune_procs); break;
    case K_TUNE_CHUNK: rc = parse_int_list(c, name, value, 0, 1, 1 << 20, m->tune_chunk, &m->ntune_chunk); break;
    case K_TUNE_STEAL: rc = parse_int_list(c, name, value, 0, 1, 1 << 20, m->tune_steal, &m->ntune_steal); break;
    case K_CACHE:
    case K_LINE:
    case K_ASSOC:
    case K_SWEEP:
        list = malloc(sizeof(char[SW_MATRIX_MAX_LIST][SW_MATRIX_NAME]));
        if (!list)
            return fail(c, name, "out of memory");
        n = split(c, name, value, list);
        if (k == K_SWEEP && n > SW_MATRIX_SWEEP_MAX) {
            fail(c, name, "%d sizes: one pass counts at most %d", n, SW_MATRIX_SWEEP_MAX);
            n = -1;
        }
        for (int i = 0; i < n && rc == 0; i++) {
            uint64_t x = 0;
            if (k != K_SWEEP && !strcmp(list[i], "default"))
                x = 0;
            else if (sim_parse_size(list[i], &x) != 0 || x == 0 || (k != K_CACHE && k != K_SWEEP && x > (1u << 30))) {
                fail(c, name, "'%s' is not a size like 64, 4K or 1M%s", list[i],
                     k == K_SWEEP ? "" : " (or 'default': the machine's value)");
                rc = -1;
            }
            if (k == K_CACHE)
                m->caches[i] = x;
            else if (k == K_LINE)
                m->lines[i] = (uint32_t)x;
            else if (k == K_ASSOC)
                m->assocs[i] = (uint32_t)x;
            else
                m->sweep[i] = x;
        }
        free(list);
        if (n < 0 || rc)
            return 0;
        if (k == K_CACHE)
            m->ncaches = n;
        else if (k == K_LINE)
            m->nlines = n;
        else if (k == K_ASSOC)
            m->nassocs = n;
        else
            m->nsweep = n;
        break;
    }
    return rc == 0 && !c->failed;
}

int sw_matrix_uses_chunk(const char *variant)
{
    return !strcmp(variant, "old") || !strcmp(variant, "old-nosteal");
}

int sw_matrix_uses_steal(const char *variant)
{
    return !strcmp(variant, "new") || !strcmp(variant, "new-noprofile") || !strcmp(variant, "new-serialpart");
}

void sw_matrix_cell_id(const sw_matrix *m, sw_matrix_cell *c)
{
    char ch[16] = "auto", st[16] = "auto";
    if (c->chunk)
        snprintf(ch, sizeof ch, "%d", c->chunk);
    if (c->steal_chunk)
        snprintf(st, sizeof st, "%d", c->steal_chunk);
    if (!c->sim) {
        snprintf(c->id, sizeof c->id, "%s/%s/P%d/chunk=%s/steal=%s/f%dx%d/step%g/w%d/%dx%d/view=%s", c->dataset,
                 c->variant, c->threads, ch, st, m->frames, m->reps, m->step, m->warmup, c->image_w, c->image_h,
                 m->view);
        return;
    }
    /* the sweep list is part of what a simulated cell measures */
    char sw[16 * 24] = "none";
    for (int i = 0; i < m->nsweep; i++)
        snprintf(sw + (i ? strlen(sw) : 0), sizeof sw - (i ? strlen(sw) : 0), "%s%llu", i ? "," : "",
                 (unsigned long long)m->sweep[i]);
    /* the first frames reported apart (warmup) are part of the record too;
     * the default (1) leaves the id as it always was */
    char wu[16] = "";
    if (m->warmup != 1)
        snprintf(wu, sizeof wu, "/w%d", m->warmup);
    snprintf(c->id, sizeof c->id, "sim:%.64s/cache=%llu/line=%u/assoc=%u/sweep=%s/%s/%s/P%d/chunk=%s/steal=%s/f%d%s/"
             "step%g/%dx%d/view=%s", c->machine, (unsigned long long)c->cache_size, c->line, c->assoc, sw,
             c->dataset, c->variant, c->threads, ch, st, m->frames, wu, m->step, c->image_w, c->image_h, m->view);
}

/* The cells already made, by id: an open-addressing table of cell indices
 * (a value given twice in a list makes the same cell twice; it runs once).
 * Checking each new cell against all earlier ones was quadratic: 33k cells
 * took 15 s of --dry-run. */
typedef struct cell_set {
    int *slot;              /* cell index + 1, 0 = empty */
    size_t mask;
} cell_set;

static int cell_set_init(cell_set *h, size_t n, sw_error *err)
{
    size_t cap = 16;
    while (cap < 2 * n)
        cap *= 2;
    h->slot = sw_calloc(cap, sizeof *h->slot, err);
    h->mask = cap - 1;
    return h->slot ? 0 : -1;
}

/* 1 when a cell with c's id is in the set, else adds index i and says 0. */
static int cell_set_seen(cell_set *h, const sw_matrix_cell *cells, int i)
{
    const char *id = cells[i].id;
    size_t k = (size_t)sw_fnv1a(SW_FNV_INIT, id, strlen(id)) & h->mask;
    for (; h->slot[k]; k = (k + 1) & h->mask)
        if (!strcmp(cells[h->slot[k] - 1].id, id))
            return 1;
    h->slot[k] = i + 1;
    return 0;
}

static int expand(sw_matrix *m, sw_error *err)
{
    /* as many cells as the loops below make (a variant takes the lists it
     * uses only), not the product of all lists: that was gigabytes */
    size_t ones = 0, per_geometry = 0;
    for (int t = 0; t < m->nthreads; t++)
        ones += m->threads[t] == 1;
    for (int v = 0; v < m->nvariants; v++) {
        const char *var = m->variants[v];
        per_geometry += (!strcmp(var, "serial") ? ones : (size_t)m->nthreads) *
                        (size_t)(sw_matrix_uses_chunk(var) ? m->nchunks : 1) * (size_t)(sw_matrix_uses_steal(var) ? m->nsteals : 1);
    }
    size_t cap = (size_t)m->ndatasets * per_geometry * SW_MAX(m->nmachines, 1) * SW_MAX(m->ncaches, 1) *
                 SW_MAX(m->nlines, 1) * SW_MAX(m->nassocs, 1);
    m->cells = sw_calloc(cap ? cap : 1, sizeof *m->cells, err);
    if (!m->cells)
        return -1;
    cell_set seen;
    if (cell_set_init(&seen, cap, err) != 0)
        return -1;
    m->ncells = 0;
    int dups = 0, has_p1 = 0, has_serial = 0;
    for (int t = 0; t < m->nthreads; t++)
        has_p1 |= m->threads[t] == 1;
    int nma = SW_MAX(m->nmachines, 1), nca = SW_MAX(m->ncaches, 1), nli = SW_MAX(m->nlines, 1),
        nas = SW_MAX(m->nassocs, 1);
    /* each dataset's final image: the matrix's size, or with size = volume
     * the volume's longest edge (from the catalog, before anything loads) */
    int img_w[SW_MATRIX_MAX_LIST], img_h[SW_MATRIX_MAX_LIST];
    for (int d = 0; d < m->ndatasets; d++) {
        img_w[d] = m->image_w;
        img_h[d] = m->image_h;
        if (!m->size_volume)
            continue;
        const sw_dataset_entry *de;
        int dim[3] = { 0, 0, 0 };
        sw_error e2 = { { 0 }, 0 };
        if (sw_dataset_find(m->datasets[d], &de, dim, &e2) != 1 || dim[0] < 1) {
            sw_free(seen.slot);
            return sw_error_usage(err, "%s: key 'size': volume: dataset '%s' is not a catalog volume whose "
                                       "dimensions are known before it is loaded (give the size)",
                                  m->path, m->datasets[d]);
        }
        img_w[d] = img_h[d] = SW_MAX(dim[0], SW_MAX(dim[1], dim[2]));
    }
    for (int d = 0; d < m->ndatasets; d++)
        for (int v = 0; v < m->nvariants; v++)
          for (int g = 0; g < nma * nca * nli * nas; g++)
            for (int t = 0; t < m->nthreads; t++) {
                const char *var = m->variants[v];
                /* serial has no threads to vary: P = 1 only (once, even when the
                 * threads list lacks 1 or repeats it) */
                has_serial |= !strcmp(var, "serial");
                if (!strcmp(var, "serial") && (m->threads[t] != 1))
                    continue;
                int nc = sw_matrix_uses_chunk(var) ? m->nchunks : 1;
                int ns = sw_matrix_uses_steal(var) ? m->nsteals : 1;
                for (int ci = 0; ci < nc; ci++)
                    for (int si = 0; si < ns; si++) {
                        sw_matrix_cell *c = &m->cells[m->ncells];
                        memset(c, 0, sizeof *c);
                        snprintf(c->dataset, sizeof c->dataset, "%s", m->datasets[d]);
                        snprintf(c->variant, sizeof c->variant, "%s", var);
                        c->threads = m->threads[t];
                        c->chunk = sw_matrix_uses_chunk(var) ? m->chunks[ci] : 0;
                        c->steal_chunk = sw_matrix_uses_steal(var) ? m->steals[si] : 0;
                        if (m->sim) {
                            /* g walks machine (outer), cache size, line, associativity */
                            c->sim = 1;
                            snprintf(c->machine, sizeof c->machine, "%s", m->machines[g / (nca * nli * nas)]);
                            c->cache_size = m->caches[g / (nli * nas) % nca];
                            c->line = m->lines[g / nas % nli];
                            c->assoc = m->assocs[g % nas];
                        }
                        c->image_w = img_w[d];
                        c->image_h = img_h[d];
                        sw_matrix_cell_id(m, c);
                        if (cell_set_seen(&seen, m->cells, m->ncells))
                            dups++;
                        else
                            m->ncells++;
                    }
            }
    sw_free(seen.slot);
    if (m->ncells == 0)
        return sw_error_usage(err, "%s: no cells: serial runs at threads = 1 only, and the threads list has no 1",
                              m->path);
    m->note[0] = '\0';
    if (has_serial && !has_p1)
        snprintf(m->note, sizeof m->note, "no serial cells: serial runs at %s = 1 only, and the %s list has no 1",
                 m->sim ? "procs" : "threads", m->sim ? "procs" : "threads");
    if (dups) {
        size_t l = strlen(m->note);
        snprintf(m->note + l, sizeof m->note - l, "%s%d cell%s listed twice (a value repeated in a list) run%s once",
                 l ? "; " : "", dups, dups == 1 ? "" : "s", dups == 1 ? "s" : "");
    }
    return 0;
}

static void defaults(sw_matrix *m, const char *path)
{
    memset(m, 0, sizeof *m);
    snprintf(m->path, sizeof m->path, "%s", path);
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    snprintf(m->name, sizeof m->name, "%s", base);
    char *dot = strstr(m->name, ".ini");
    if (dot && dot != m->name)
        *dot = '\0';
    m->nchunks = m->nsteals = 1;   /* auto */
    m->ncaches = m->nlines = m->nassocs = 1;   /* the machine's own values */
    m->frames = 30;
    m->step = 3.0;
    m->warmup = 1;
    m->reps = 3;
    m->image_w = m->image_h = 256;
    snprintf(m->view, sizeof m->view, "130,-15");
    snprintf(m->counters, sizeof m->counters, "auto");
    m->cell_budget_s = 600;
    m->rounds = 1;
}

/* Keys that only make sense together, and every machine x override
 * combination the cells will use (a 256 B line on a 128 B-page machine
 * fails here, naming the override's line, not in the middle of a run). */
static int sim_checks(sw_matrix *m, parse_ctx *c)
{
    static const int simkeys[] = { K_PROCS, K_CACHE, K_LINE, K_ASSOC, K_SWEEP, K_TUNE_PROCS, K_TUNE_CHUNK,
                                   K_TUNE_STEAL };
    if (!m->sim) {
        for (size_t i = 0; i < SW_ARRAY_LEN(simkeys); i++)
            if (c->seen & (1u << simkeys[i])) {
                c->line = c->key_line[simkeys[i]];
                return fail(c, keys[simkeys[i]], "a simulator key: give `machines` too"), -1;
            }
        return 0;
    }
    if (c->seen & (1u << K_THREADS)) {
        c->line = c->key_line[K_THREADS];
        return fail(c, "threads", "a simulator matrix (machines) takes procs, not threads"), -1;
    }
    if (m->rounds > 1) {
        c->line = c->key_line[K_ROUNDS];
        return fail(c, "rounds", "%d: a simulated cell is deterministic, so a simulator matrix (machines) "
                                 "takes rounds = 1 only", m->rounds), -1;
    }
    for (int a = 0; a < m->nmachines; a++)
        for (int i = 0; i < m->ncaches; i++)
            for (int j = 0; j < m->nlines; j++)
                for (int k = 0; k < m->nassocs; k++) {
                    sim_machine mach;
                    sw_error e2 = { { 0 }, 0 };
                    if (sim_machine_load(m->machines[a], &mach, &e2) != 0 ||
                        sim_machine_override(&mach, m->caches[i], m->lines[j], m->assocs[k], &e2) != 0) {
                        int key = m->assocs[k] ? K_ASSOC : m->lines[j] ? K_LINE : K_CACHE;
                        c->line = c->key_line[key];
                        return fail(c, keys[key], "on machine '%s': %s", m->machines[a], e2.msg), -1;
                    }
                    for (int p = 0; p < m->nthreads; p++)
                        if (m->threads[p] > mach.max_procs && mach.max_procs > 0) {
                            c->line = c->key_line[K_PROCS];
                            return fail(c, "procs", "%d: machine '%s' has at most %d processors", m->threads[p],
                                        m->machines[a], mach.max_procs), -1;
                        }
                }
    return 0;
}

static int on_key(sw_ini *ini, const char *section, const char *name, const char *value)
{
    parse_ctx *c = ini->user;
    c->line = ini->line;
    handle_key(c, section, name, value);
    return c->failed ? -1 : 0;
}

/* text, or the file at path when text is NULL */
static int parse(sw_matrix *m, parse_ctx *c, const char *text, sw_error *err)
{
    sw_ini ini = { .path = c->path, .err = err, .user = c, .on_key = on_key };
    int rc = text ? sw_ini_parse(&ini, text) : sw_ini_parse_file(&ini, "matrix", SW_MATRIX_FILE_MAX);
    if (rc != 0)
        goto bad;
    if (sim_checks(m, c) != 0)
        goto bad;
    static const int required[] = { K_DATASETS, K_VARIANTS, K_THREADS };
    for (size_t i = 0; i < SW_ARRAY_LEN(required); i++) {
        int k = required[i];
        if (k == K_THREADS && m->sim)
            k = K_PROCS;
        if (!(c->seen & (1u << k))) {
            sw_error_usage(err, "%s: key '%s': missing in [matrix]", c->path, keys[k]);
            goto bad;
        }
    }
    if (expand(m, err) != 0)
        goto bad;
    return 0;
bad:
    sw_matrix_free(m);
    return -1;
}

int sw_matrix_parse_string(sw_matrix *m, const char *path, const char *text, sw_error *err)
{
    defaults(m, path);
    parse_ctx c = { .m = m, .path = path, .err = err };
    return parse(m, &c, text, err);
}

int sw_matrix_load(sw_matrix *m, const char *path, sw_error *err)
{
    defaults(m, path);
    parse_ctx c = { .m = m, .path = path, .err = err };
    return parse(m, &c, NULL, err);
}

void sw_matrix_free(sw_matrix *m)
{
    sw_free(m->cells);
    memset(m, 0, sizeof *m);
}
