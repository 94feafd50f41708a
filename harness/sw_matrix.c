#include "sw_matrix.h"
#include "sw_scene.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "sw_calib.h"
#include "sw_dataset.h"
#include "sw_host.h"
#include "sw_hostload.h"
#include "sw_image.h"
#include "sw_probe.h"
#include "sw_record.h"
#include "sw_run.h"
#include "sw_variants.h"
#include "sim_machine.h"
#include "sw_matrix_int.h"

/* ---- parsing ---------------------------------------------------------------- */

typedef struct parse_ctx {
    sw_matrix *m;
    const char *path;
    FILE *f;                 /* file input, or */
    const char *text;        /* string input */
    size_t pos;
    int line;                /* line the reader returned last: the key's line */
    sw_error *err;
    int failed;
    unsigned seen;           /* bit per key: duplicates are errors */
    int key_line[32];
    char *buf;               /* the whole current line (see reader) */
    size_t bufcap;
    const char *rest;        /* the part of a long line inih did not get, or NULL */
    int rest_after_space;    /* the character before `rest` was whitespace */
} parse_ctx;

/* Debian's inih reads lines into a 200-byte buffer on its stack
 * (INI_MAX_LINE 200, no realloc): a longer line would reach it in pieces,
 * each parsed as a line of its own ("syntax error" or "given twice" on the
 * wrong line). So the reader reads whole lines of any length itself and
 * hands inih one that fits: the line when it does, else its first part
 * ended by the marker INI_MORE, keeping the rest. inih still decides what
 * the line is (section, comment, key = value, continuation) from that part,
 * which holds the line's start and any key; the handler puts the rest back
 * where the marker ends the value (full_value). inih does not pass line
 * numbers to handlers in this build (INI_HANDLER_LINENO 0), but it takes
 * one line per reader call, so the reader counts them. */
#define INI_MORE '\x1f'

static ssize_t next_line(parse_ctx *c)
{
    if (c->f)
        return getline(&c->buf, &c->bufcap, c->f);
    if (!c->text[c->pos])
        return -1;
    size_t n = strcspn(c->text + c->pos, "\n");
    if (c->text[c->pos + n] == '\n')
        n++;
    if (n + 1 > c->bufcap) {
        char *nb = realloc(c->buf, n + 1);
        if (!nb)
            return -1;
        c->buf = nb;
        c->bufcap = n + 1;
    }
    memcpy(c->buf, c->text + c->pos, n);
    c->buf[n] = '\0';
    c->pos += n;
    return (ssize_t)n;
}

static char *reader(char *str, int num, void *stream)
{
    parse_ctx *c = stream;
    c->rest = NULL;
    ssize_t len = next_line(c);
    if (len < 0)
        return NULL;
    c->line++;
    char *l = c->buf;
    if (len > 0 && l[len - 1] == '\n')
        l[--len] = '\0';
    if (memchr(l, INI_MORE, (size_t)len) && !c->failed) {
        sw_error_usage(c->err, "%s:%d: a control character (0x1f) in the line", c->path, c->line);
        c->failed = 1;
    }
    /* leading whitespace only tells a continuation line: one character of
     * it says the same, and the first part then always holds the start */
    size_t lead = strspn(l, " \t\r\v\f");
    if (lead > 1) {
        memmove(l + 1, l + lead, (size_t)len - lead + 1);
        len -= (ssize_t)(lead - 1);
    }
    if (len < num - 1) {
        memcpy(str, l, (size_t)len + 1);
        return str;
    }
    size_t k = (size_t)num - 2;     /* the part, the marker and the NUL fill str */
    memcpy(str, l, k);
    str[k] = INI_MORE;
    str[k + 1] = '\0';
    c->rest = l + k;
    c->rest_after_space = isspace((unsigned char)l[k - 1]) != 0;
    return str;
}

/* The whole value of the current line: inih's value, and when the line was
 * long the rest of it, cut at an inline comment (';' after whitespace, as
 * inih does) and trimmed. *owned is what to free (NULL when nothing). */
static const char *full_value(parse_ctx *c, const char *value, char **owned)
{
    *owned = NULL;
    size_t n = strlen(value);
    if (!c->rest || n == 0 || value[n - 1] != INI_MORE)
        return value;       /* short, or inih cut the part at a comment */
    const char *t = c->rest;
    size_t m = 0;
    for (int sp = c->rest_after_space; t[m] && !(sp && t[m] == ';'); m++)
        sp = isspace((unsigned char)t[m]) != 0;
    char *s = malloc(n + m);
    if (!s)
        return NULL;
    memcpy(s, value, n - 1);
    memcpy(s + n - 1, t, m);
    s[n - 1 + m] = '\0';
    size_t e = n - 1 + m, b = 0;
    while (e > 0 && isspace((unsigned char)s[e - 1]))
        s[--e] = '\0';
    while (isspace((unsigned char)s[b]))
        b++;
    memmove(s, s + b, e - b + 1);
    *owned = s;
    return s;
}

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

static int handle_key(parse_ctx *c, const char *section, const char *name, const char *value);

static int handler(void *user, const char *section, const char *name, const char *value)
{
    parse_ctx *c = user;
    if (c->failed)
        return 0;
    char *owned;
    const char *v = full_value(c, value, &owned);
    if (!v)
        return fail(c, name, "out of memory");
    int rc = handle_key(c, section, name, v);
    free(owned);
    return rc;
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

static int uses_chunk(const char *variant)
{
    return !strcmp(variant, "old") || !strcmp(variant, "old-nosteal");
}

static int uses_steal(const char *variant)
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
                        (size_t)(uses_chunk(var) ? m->nchunks : 1) * (size_t)(uses_steal(var) ? m->nsteals : 1);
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
                int nc = uses_chunk(var) ? m->nchunks : 1;
                int ns = uses_steal(var) ? m->nsteals : 1;
                for (int ci = 0; ci < nc; ci++)
                    for (int si = 0; si < ns; si++) {
                        sw_matrix_cell *c = &m->cells[m->ncells];
                        memset(c, 0, sizeof *c);
                        snprintf(c->dataset, sizeof c->dataset, "%s", m->datasets[d]);
                        snprintf(c->variant, sizeof c->variant, "%s", var);
                        c->threads = m->threads[t];
                        c->chunk = uses_chunk(var) ? m->chunks[ci] : 0;
                        c->steal_chunk = uses_steal(var) ? m->steals[si] : 0;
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

static int parse(sw_matrix *m, parse_ctx *c, sw_error *err)
{
    int rc = ini_parse_stream(reader, c, handler, c);
    free(c->buf);
    c->buf = NULL;
    c->rest = NULL;
    if (c->failed)
        goto bad;
    if (rc > 0) {
        sw_error_usage(err, "%s:%d: syntax error (expected [matrix] or key = value)", c->path, rc);
        goto bad;
    }
    if (rc < 0) {
        sw_error_set(err, "cannot read '%s'", c->path);
        goto bad;
    }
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
    parse_ctx c = { .m = m, .path = path, .text = text, .err = err };
    return parse(m, &c, err);
}

int sw_matrix_load(sw_matrix *m, const char *path, sw_error *err)
{
    defaults(m, path);
    FILE *f = fopen(path, "r");
    if (!f) {
        int e = errno;
        memset(m, 0, sizeof *m);
        return sw_error_set(err, "cannot open matrix '%s': %s", path, strerror(e));
    }
    parse_ctx c = { .m = m, .path = path, .f = f, .err = err };
    int rc = parse(m, &c, err);
    fclose(f);
    return rc;
}

void sw_matrix_free(sw_matrix *m)
{
    sw_free(m->cells);
    memset(m, 0, sizeof *m);
}

int sw_matrix_cell_opts(const sw_matrix *m, const sw_matrix_cell *c, sw_opts *o, sw_error *err)
{
    sw_opts_default(o);
    if (m->scene[0]) {
        sw_scene sc;
        if (sw_scene_load(m->scene, &sc, err) != 0)
            return sw_error_prefix(err, "%s: key 'scene'", m->path);
        o->render = sc.render;
        snprintf(o->scene, sizeof o->scene, "%s", sc.path);
    }
    snprintf(o->dataset, sizeof o->dataset, "%s", c->dataset);
    snprintf(o->variant, sizeof o->variant, "%s", c->variant);
    o->threads = c->threads;
    o->chunk = c->chunk;
    o->steal_chunk = c->steal_chunk;
    o->frames = m->frames;
    o->step = m->step;
    o->warmup = m->warmup;
    o->reps = m->reps;
    o->render.image_w = c->image_w > 0 ? c->image_w : m->image_w;
    o->render.image_h = c->image_h > 0 ? c->image_h : m->image_h;
    snprintf(o->view_spec, sizeof o->view_spec, "%s", m->view);
    if (sw_view_parse(&o->view, m->view, err) != 0)
        return -1;
    snprintf(o->counters, sizeof o->counters, "%s", m->counters);
    o->quiet = 1;
    return 0;
}

/* ---- results file ------------------------------------------------------------ */

int sw_matrix_read_done(const char *results, int repair, json_t **ids, sw_error *err)
{
    *ids = json_object();
    FILE *f = fopen(results, "r");
    if (!f) {
        if (errno == ENOENT)
            return 0;
        return sw_error_set(err, "cannot open '%s': %s", results, strerror(errno));
    }
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    long good_end = 0, pos = 0;
    int n = 0;
    while ((len = getline(&line, &cap, f)) > 0) {
        pos += len;
        if (line[len - 1] != '\n')
            break;                          /* torn: written by nobody we trust */
        good_end = pos;
        json_t *rec = json_loadb(line, (size_t)len, 0, NULL);
        const char *id = rec ? json_string_value(json_object_get(rec, "cell")) : NULL;
        json_t *rv = rec ? json_object_get(rec, "round") : NULL;
        json_int_t round = json_is_integer(rv) ? json_integer_value(rv) : 1;
        if (id && round >= 1) {
            char key[32];
            snprintf(key, sizeof key, "%lld", (long long)round);
            json_t *rounds = json_object_get(*ids, id);
            if (!rounds) {
                rounds = json_object();
                json_object_set_new(*ids, id, rounds);
            }
            if (!json_object_get(rounds, key)) {
                json_object_set_new(rounds, key, json_true());
                n++;
            }
        }
        json_decref(rec);
    }
    free(line);
    fclose(f);
    if (repair && pos != good_end && truncate(results, good_end) != 0)
        return sw_error_set(err, "cannot cut the torn last line of '%s': %s", results, strerror(errno));
    return n;
}

int sw_matrix_done_has(const json_t *ids, const char *cell, int round)
{
    char key[32];
    snprintf(key, sizeof key, "%d", round);
    return json_object_get(json_object_get(ids, cell), key) != NULL;
}

/* ---- the runner ----------------------------------------------------------------- */

static double now_s(void)
{
    return sw_now_ns() / 1e9;
}

static json_t *cell_config(const sw_matrix *m, const sw_matrix_cell *c)
{
    if (c->sim)
        return json_pack("{s:s, s:s, s:i, s:i, s:i, s:i, s:f, s:i, s:i, s:s, s:s, s:I, s:i, s:i}", "dataset",
                         c->dataset, "variant", c->variant, "threads", c->threads, "chunk", c->chunk,
                         "steal_chunk", c->steal_chunk, "frames", m->frames, "step_deg", m->step, "image_w",
                         c->image_w, "image_h", c->image_h, "view", m->view, "machine", c->machine, "cache_size",
                         (json_int_t)c->cache_size, "line", (int)c->line, "assoc", (int)c->assoc);
    return json_pack("{s:s, s:s, s:i, s:i, s:i, s:i, s:f, s:i, s:i, s:i, s:i, s:s}", "dataset", c->dataset,
                     "variant", c->variant, "threads", c->threads, "chunk", c->chunk, "steal_chunk",
                     c->steal_chunk, "frames", m->frames, "step_deg", m->step, "warmup", m->warmup, "reps",
                     m->reps, "image_w", c->image_w, "image_h", c->image_h, "view", m->view);
}

int sw_matrix_write_failed(const char *results, const sw_matrix *m, const sw_matrix_cell *c, int round,
                           const char *reason, json_t *host, json_t *extra, sw_error *err)
{
    char when[64];
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
    json_t *rec = json_pack("{s:s, s:s, s:s, s:s, s:s, s:s, s:s, s:o}", "schema", SW_RECORD_SCHEMA, "kind",
                            c->sim ? "simulated" : "native", "matrix", m->name, "cell", c->id, "status", "failed", "reason", reason,
                            "time", when, "config", cell_config(m, c));
    json_object_set_new(rec, "round", json_integer(round));
    json_object_set_new(rec, "rounds", json_integer(m->rounds));
    if (host)
        json_object_set(rec, "host", host);
    if (extra)
        json_object_update(rec, extra);
    int rc = sw_record_write(results, rec, 1, err);
    json_decref(rec);
    return rc;
}

static void write_all(int fd, const char *s, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, s, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return;
        s += w;
        n -= (size_t)w;
    }
}

/* The child: measure one cell on the inherited renderer, send "R<json>" or
 * "E<message>" down fd. Never returns. */
/* The last frame as a PNG, once per distinct image: every variant must give
 * the bit-identical frame, so cells of one dataset normally share a file. */
static void save_image(const char *out_dir, const sw_matrix_cell *c, const sw_image *img, json_t *rec)
{
    char name[SW_MATRIX_NAME], rel[SW_MATRIX_NAME + 64], path[4096];
    size_t k = 0;
    for (const char *p = c->dataset; *p && k + 1 < sizeof name; p++)
        name[k++] = ((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '-')
                        ? *p : '_';
    name[k] = '\0';
    snprintf(rel, sizeof rel, "images/%s-%016llx.png", name, (unsigned long long)sw_image_checksum(img));
    snprintf(path, sizeof path, "%s/images", out_dir);
    sw_error err = { { 0 }, 0 };
    if (sw_mkdir_p(path, &err) == 0) {
        snprintf(path, sizeof path, "%s/%s", out_dir, rel);
        /* a file left by an earlier run (--resume) is reused only when it
         * holds this image: a full disk may have left it empty or cut */
        if (sw_image_file_matches(path, img, NULL) == 0 || sw_image_write(path, img, &err) == 0) {
            json_object_set_new(rec, "image", json_string(rel));
            return;
        }
    }
    json_object_set_new(rec, "image_error", json_string(err.msg));
}

/* What a frame must move at least, for the report's memory-bandwidth lower
 * bound: the run-length encoded copy of the last frame's principal axis read
 * once (scanline offsets, runs, stored voxels), the intermediate
 * image written once and the final image written once. Caches can only make
 * the real traffic larger than this (misses, write-allocate), never smaller
 * when the volume does not fit in them. */
static json_t *stream_json(const sw_renderer *r, int threads)
{
    const sw_rle_axis *a = r->ax;
    json_t *o = json_object();
    if (!a) {
        json_object_set_new(o, "bytes_per_frame", json_string("unavailable:no-frame"));
        return o;
    }
    double vol = ((double)a->nj * a->nk + 1) * 2 * sizeof(uint32_t) + (double)a->nj * a->nk * 2 * sizeof(uint16_t) +
                 (double)a->nruns * 2 * sizeof(uint16_t) + (double)a->nstored * a->vbytes;
    double inter = (double)r->f.iw * r->f.ih * r->pstride * sizeof(float);
    double fin = (double)r->opts.image_w * r->opts.image_h * 4 * sizeof(float);
    json_object_set_new(o, "bytes_per_frame", json_real(vol + inter + fin));
    json_object_set_new(o, "volume_bytes", json_real(vol));
    json_object_set_new(o, "image_bytes", json_real(inter + fin));
    sw_host_probe *hp = malloc(sizeof *hp);
    double gbps;
    sw_error err = { { 0 }, 0 };
    if (!hp) {
        json_object_set_new(o, "bandwidth_gbps", json_string("unavailable:out-of-memory"));
    } else if (sw_probe_load_saved(hp, &err) != 0) {
        json_object_set_new(o, "bandwidth_gbps", json_string("unavailable:no-probe (run shearbench probe)"));
    } else if (sw_probe_bandwidth_gbps(hp, "copy", threads, &gbps) == 0 ||
               sw_probe_bandwidth_gbps(hp, "copy", 0, &gbps) == 0) {
        json_object_set_new(o, "bandwidth_gbps", json_real(gbps));
        json_object_set_new(o, "bandwidth_source", json_string("probe: copy"));
    } else {
        json_object_set_new(o, "bandwidth_gbps", json_string("unavailable:probe-without-bandwidth"));
    }
    free(hp);
    return o;
}

void sw_matrix_child_run(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                         json_t *host, const char *out_dir, int fd)
{
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    sw_error err = { { 0 }, 0 };
    sw_opts o;
    sw_variant_config vc;
    sw_run_result res;
    sw_engine *eng = NULL;
    if (c->sim) {
        json_t *rec = NULL;
        if (sw_matrix_sim_cell(m, c, r, vi, &rec, &err) != 0) {
            write_all(fd, "E", 1);
            write_all(fd, err.msg, strlen(err.msg));
            _exit(1);
        }
        if (host)
            json_object_set(rec, "host", host);
        json_object_set_new(rec, "matrix", json_string(m->name));
        json_object_set_new(rec, "cell", json_string(c->id));
        json_object_set_new(rec, "status", json_string("ok"));
        sw_image simg = { r->opts.image_w, r->opts.image_h, r->final };
        save_image(out_dir, c, &simg, rec);
        char *s = json_dumps(rec, JSON_COMPACT | JSON_REAL_PRECISION(10));
        write_all(fd, "R", 1);
        if (s)
            write_all(fd, s, strlen(s));
        _exit(s ? 0 : 1);
    }
    if (sw_matrix_cell_opts(m, c, &o, &err) != 0 || sw_variant_config_from_opts(&vc, &o, &err) != 0 ||
        !(eng = sw_engine_create(r, &vc, &err)) || sw_run_measure(eng, &o, &res, NULL, NULL, &err) != 0) {
        write_all(fd, "E", 1);
        write_all(fd, err.msg, strlen(err.msg));
        _exit(1);
    }
    sw_image img = { r->opts.image_w, r->opts.image_h, r->final };
    res.image_checksum = sw_image_checksum(&img);
    json_t *rec = sw_record_build(&o, vi, &res, host);
    json_object_set_new(rec, "matrix", json_string(m->name));
    json_object_set_new(rec, "cell", json_string(c->id));
    json_object_set_new(rec, "status", json_string("ok"));
    save_image(out_dir, c, &img, rec);
    json_object_set_new(rec, "stream", stream_json(r, c->threads));
    char *s = json_dumps(rec, JSON_COMPACT | JSON_REAL_PRECISION(10));
    write_all(fd, "R", 1);
    if (s)
        write_all(fd, s, strlen(s));
    _exit(s ? 0 : 1);
}

typedef struct cell_outcome {
    int stopped, ok;
    char reason[SW_ERROR_MAX];
    json_t *rec;
} cell_outcome;

static int run_cell(const sw_matrix *m, const sw_matrix_cell *c, sw_renderer *r, const sw_volume_info *vi,
                    json_t *host, const char *out_dir, volatile sig_atomic_t *stop, cell_outcome *out,
                    sw_error *err)
{
    memset(out, 0, sizeof *out);
    int pfd[2];
    if (pipe2(pfd, O_CLOEXEC) != 0)
        return sw_error_set(err, "cannot create a pipe: %s", strerror(errno));
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) {
        close(pfd[0]);
        close(pfd[1]);
        return sw_error_set(err, "cannot fork a cell process: %s", strerror(errno));
    }
    if (pid == 0) {
        close(pfd[0]);
        sw_matrix_child_run(m, c, r, vi, host, out_dir, pfd[1]);
    }
    close(pfd[1]);
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    double deadline = now_s() + m->cell_budget_s;
    int timed_out = 0;
    for (;;) {
        if (stop && *stop) {
            out->stopped = 1;
            break;
        }
        double left = deadline - now_s();
        if (left <= 0) {
            timed_out = 1;
            break;
        }
        struct pollfd p = { pfd[0], POLLIN, 0 };
        int pr = poll(&p, 1, (int)SW_MIN(left * 1000 + 1, 200));
        if (pr < 0 && errno != EINTR)
            break;
        if (pr <= 0)
            continue;
        if (buf && n + 4096 > cap) {
            char *nb = realloc(buf, cap * 2);
            if (!nb)
                free(buf);
            buf = nb;
            cap *= 2;
        }
        if (!buf)
            break;
        ssize_t got = read(pfd[0], buf + n, cap - n - 1);
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0)
            break;
        n += (size_t)got;
    }
    close(pfd[0]);
    if (out->stopped || timed_out)
        kill(pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    /* Ctrl-C reaches the whole process group: a child killed by SIGINT or
     * SIGTERM is a stop, not a failed cell, even if our own flag has not
     * been seen yet */
    if ((stop && *stop) ||
        (WIFSIGNALED(status) && (WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGTERM)))
        out->stopped = 1;
    if (out->stopped) {
        free(buf);
        return 0;
    }
    if (!buf) {
        snprintf(out->reason, sizeof out->reason, "out of memory reading the cell's record");
    } else if (timed_out) {
        snprintf(out->reason, sizeof out->reason, "exceeded the cell budget of %g s (cell_budget)",
                 m->cell_budget_s);
    } else if (WIFSIGNALED(status)) {
        snprintf(out->reason, sizeof out->reason, "crashed: signal %d (%s)", WTERMSIG(status),
                 strsignal(WTERMSIG(status)));
    } else {
        buf[n] = '\0';
        if (n > 0 && buf[0] == 'R' && WEXITSTATUS(status) == 0) {
            json_error_t je;
            out->rec = json_loadb(buf + 1, n - 1, 0, &je);
            if (out->rec)
                out->ok = 1;
            else
                snprintf(out->reason, sizeof out->reason, "the cell's record is not JSON: %s", je.text);
        } else if (n > 0 && buf[0] == 'E') {
            snprintf(out->reason, sizeof out->reason, "%s", buf + 1);
        } else {
            snprintf(out->reason, sizeof out->reason, "the cell process exited with status %d and no record",
                     WEXITSTATUS(status));
        }
    }
    free(buf);
    return 0;
}

void sw_matrix_load_dataset(const sw_matrix *m, const sw_matrix_cell *c, sw_matrix_loaded *ds)
{
    if (!strcmp(ds->name, c->dataset))
        return;
    if (ds->have)
        sw_renderer_free(&ds->r);
    ds->have = 0;
    ds->err[0] = '\0';
    snprintf(ds->name, sizeof ds->name, "%s", c->dataset);
    sw_volume vol;
    sw_error e2 = { { 0 }, 0 };
    sw_opts o;
    sw_matrix_cell_opts(m, c, &o, NULL);
    if (sw_dataset_load(c->dataset, &vol, &e2) == 0) {
        sw_volume_info_from(&ds->vi, &vol);
        if (sw_renderer_init(&ds->r, &vol, &o.render, &e2) == 0) {
            ds->have = 1;
            ds->vi.nonempty = ds->r.rle.nonempty;
        }
    }
    sw_volume_free(&vol);
    if (!ds->have)
        snprintf(ds->err, sizeof ds->err, "%s", e2.msg);
}

/* {"waited_s", "quiet", "why"}: the wait for a quiet host before a cell. */
static json_t *wait_quiet(int threads, double max_s)
{
    sw_hostload last;
    double waited = 0;
    int quiet = sw_hostload_wait_quiet(threads, max_s, 0.25, &waited, &last);
    json_t *o = json_pack("{s:f, s:b, s:f}", "waited_s", waited, "quiet", quiet, "limit_s", max_s);
    if (o && !quiet)
        json_object_set_new(o, "why", json_sprintf("gave up after %.1f s: %s", waited, last.why));
    return o;
}

/* {"before": probe, "after": probe, "drift_pct": {"v", "prov": "derived"}} */
static json_t *host_speed_json(double before, double after)
{
    json_t *o = json_object();
    json_object_set_new(o, "before", sw_hostspeed_json(before));
    json_object_set_new(o, "after", sw_hostspeed_json(after));
    if (isfinite(before) && isfinite(after) && before > 0)
        json_object_set_new(o, "drift_pct", json_pack("{s:f, s:s}", "v", 100.0 * (after - before) / before, "prov",
                                                      "derived"));
    return o;
}

/* The host's calibration before the cells, so they need not each take it:
 * loaded, or taken now (on a quiet host); with --wait-quiet a busy host is
 * waited for. What happened goes to st->calib. */
static void ensure_calibration(const sw_matrix_run_opts *ro, sw_matrix_run_stats *st)
{
    sw_calib cal;
    sw_error cerr = { { 0 }, 0 };
    char why[512];
    int measured = 0;
    int rc = sw_calib_get_ex(&cal, &measured, why, sizeof why, &cerr);
    if (rc != 0 && ro->wait_quiet_s > 0 && strstr(cerr.msg, "busy")) {
        cerr.msg[0] = '\0';
        rc = sw_calib_take(&cal, 2, ro->wait_quiet_s, NULL, 0, 0, NULL, &cerr);
        measured = 1;
    }
    if (rc == 0) {
        char d[512];
        sw_calib_describe(&cal, d, sizeof d);
        snprintf(st->calib, sizeof st->calib, "calibration %.3f ns/unit, %.400s%s%.300s", cal.ns_per_unit, d,
                 measured ? "; taken now: " : "", measured ? why : "");
    } else {
        snprintf(st->calib, sizeof st->calib, "calibration unavailable: %s", cerr.msg);
    }
}

/* Whether (cell i, round k) is this run's to do (all of them without `only`). */
static int unit_mine(const sw_matrix_run_opts *ro, int rounds, int i, int k)
{
    return !ro->only || ro->only[(size_t)i * (size_t)rounds + (size_t)k - 1];
}

int sw_matrix_cell_tuned(const sw_matrix *m, const sw_matrix_cell *c)
{
    if (!c->sim || !m->ntune_procs)
        return 0;
    if (!(uses_chunk(c->variant) ? c->chunk == 0 : uses_steal(c->variant) ? c->steal_chunk == 0 : 0))
        return 0;
    for (int i = 0; i < m->ntune_procs; i++)
        if (m->tune_procs[i] == c->threads)
            return 1;
    return 0;
}

int sw_matrix_run(const sw_matrix *m, const sw_matrix_run_opts *ro, sw_matrix_run_stats *st, sw_error *err)
{
    if (m->sim && (ro->jobs > 1 || m->ntune_procs > 0))
        return sw_matrix_run_pool(m, ro, st, err);
    memset(st, 0, sizeof *st);
    char results[2048];
    if (sw_mkdir_p(ro->out_dir, err) != 0)
        return -1;
    if (ro->results)
        snprintf(results, sizeof results, "%s", ro->results);
    else
        snprintf(results, sizeof results, "%s/results.jsonl", ro->out_dir);
    json_t *done = NULL;
    if (ro->resume || ro->results) {
        if (sw_matrix_read_done(results, 1, &done, err) < 0) {
            json_decref(done);
            return -1;
        }
    } else {
        done = json_object();
        struct stat sb;
        if (stat(results, &sb) == 0) {
            /* a fresh run keeps the previous results one generation back
             * rather than mixing or silently losing them */
            char prev[2100];
            snprintf(prev, sizeof prev, "%s.prev", results);
            if (rename(results, prev) != 0) {
                json_decref(done);
                return sw_error_set(err, "cannot move '%s' aside: %s", results, strerror(errno));
            }
        }
    }
    int rounds = SW_MAX(m->rounds, 1), total = 0, mine = 0;
    for (int i = 0; i < m->ncells; i++)
        for (int k = 1; k <= rounds; k++)
            if (unit_mine(ro, rounds, i, k)) {
                mine++;
                total += !sw_matrix_done_has(done, m->cells[i].id, k);
            }
    st->skipped = mine - total;

    json_t *host = NULL;
    sw_host h;
    if (sw_host_collect(&h, NULL) == 0)
        host = sw_host_to_json(&h);
    sw_probe_attach_summary(host);      /* what the report's machines table shows */
    if (total > 0 && !m->sim)
        ensure_calibration(ro, st);

    sw_matrix_loaded ds;
    memset(&ds, 0, sizeof ds);
    int rc = SW_MATRIX_OK, index = 0;
    double t0 = now_s();
    double speed = NAN;      /* the last host-speed probe, while nothing happened since */
    /* Cells come dataset-major from expand(), so [g, end) is one dataset;
     * its rounds interleave its cells and it is loaded once. */
    for (int g = 0, end; g < m->ncells && rc == SW_MATRIX_OK; g = end) {
        for (end = g + 1; end < m->ncells && !strcmp(m->cells[end].dataset, m->cells[g].dataset); end++) {
        }
        speed = NAN;
        for (int round = 1; round <= rounds && rc == SW_MATRIX_OK; round++)
            for (int i = g; i < end; i++) {
                const sw_matrix_cell *c = &m->cells[i];
                if (!unit_mine(ro, rounds, i, round) || sw_matrix_done_has(done, c->id, round))
                    continue;
                if ((ro->stop && *ro->stop) || (ro->max_cells > 0 && st->run >= ro->max_cells)) {
                    rc = SW_MATRIX_STOPPED;
                    break;
                }
                sw_matrix_load_dataset(m, c, &ds);
                index++;
                sw_matrix_event ev = { .index = index, .total = total, .cell = c, .round = round,
                                       .rounds = rounds, .elapsed_s = now_s() - t0, .host_giter_s = NAN };
                if (ro->event)
                    ro->event(ro->ctx, &ev);
                double c0 = now_s();
                cell_outcome out;
                json_t *first = NULL, *wq = NULL;
                double sp_before = NAN;
                for (int attempt = 0; attempt < 2; attempt++) {
                    if (!c->sim && ro->wait_quiet_s > 0) {
                        json_decref(wq);
                        wq = wait_quiet(c->threads, ro->wait_quiet_s);
                        speed = NAN;
                    }
                    if (!c->sim && !isfinite(speed))
                        speed = sw_hostspeed_probe();
                    sp_before = speed;
                    if (!ds.have) {
                        memset(&out, 0, sizeof out);
                        snprintf(out.reason, sizeof out.reason, "dataset: %s", ds.err);
                    } else if (run_cell(m, c, &ds.r, &ds.vi, host, ro->out_dir, ro->stop, &out, err) != 0) {
                        rc = -1;
                        break;
                    }
                    if (out.stopped)
                        break;
                    if (!c->sim)
                        speed = sw_hostspeed_probe();
                    /* a contended run, when the matrix may wait for a quiet
                     * host: once more, after waiting */
                    if (attempt || !out.ok || c->sim || !(ro->wait_quiet_s > 0) ||
                        !json_is_true(json_object_get(out.rec, "contended")))
                        break;
                    json_t *fm = json_object_get(json_object_get(out.rec, "result"), "frame_ms");
                    first = json_pack("{s:s, s:O, s:O}", "why",
                                      json_string_value(json_object_get(json_object_get(out.rec, "host_load"), "why")),
                                      "median_ms", json_object_get(fm, "median"), "host_load",
                                      json_object_get(out.rec, "host_load"));
                    json_decref(out.rec);
                    out.rec = NULL;
                    st->reruns++;
                    ev.rerun = 1;
                }
                if (rc != SW_MATRIX_OK) {
                    json_decref(first);
                    json_decref(wq);
                    break;
                }
                if (out.stopped) {
                    json_decref(first);
                    json_decref(wq);
                    rc = SW_MATRIX_STOPPED;
                    break;
                }
                int wrc;
                if (out.ok) {
                    json_object_set_new(out.rec, "round", json_integer(round));
                    json_object_set_new(out.rec, "rounds", json_integer(rounds));
                    if (!c->sim)
                        json_object_set_new(out.rec, "host_speed", host_speed_json(sp_before, speed));
                    if (wq)
                        json_object_set(out.rec, "wait_quiet", wq);
                    if (first)
                        json_object_set(out.rec, "rerun", first);
                    if (ro->extra)
                        json_object_update(out.rec, ro->extra);
                    wrc = sw_record_write(results, out.rec, 1, err);
                    json_t *fm = json_object_get(json_object_get(out.rec, "result"), "frame_ms");
                    ev.median_ms = json_number_value(json_object_get(fm, "median"));
                    ev.p25_ms = json_number_value(json_object_get(fm, "p25"));
                    ev.p75_ms = json_number_value(json_object_get(fm, "p75"));
                    ev.contended = json_is_true(json_object_get(out.rec, "contended"));
                    /* the record lives until the event is sent */
                    ev.contended_why = json_string_value(json_object_get(json_object_get(out.rec, "host_load"), "why"));
                    ev.host_giter_s = speed;
                    st->ok++;
                    st->contended += ev.contended;
                } else {
                    wrc = sw_matrix_write_failed(results, m, c, round, out.reason, host, ro->extra, err);
                    st->failed++;
                    ev.reason = out.reason;
                }
                json_decref(first);
                json_decref(wq);
                st->run++;
                if (wrc != 0) {
                    json_decref(out.rec);
                    rc = -1;
                    break;
                }
                ev.finished = 1;
                ev.ok = out.ok;
                ev.cell_s = now_s() - c0;
                ev.elapsed_s = now_s() - t0;
                if (ro->event)
                    ro->event(ro->ctx, &ev);
                json_decref(out.rec);
            }
    }
    if (ds.have)
        sw_renderer_free(&ds.r);
    json_decref(host);
    json_decref(done);
    if (rc == SW_MATRIX_OK && st->failed)
        rc = SW_MATRIX_FAILED_CELLS;
    return rc;
}
