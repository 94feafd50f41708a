/* The store of chunk sizes tuned on simulated machines (sw_tune.h). */
#include "sw_tune.h"

#include <errno.h>
#include <ini.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int sw_tune_sim_store_path(char *out, size_t n, sw_error *err)
{
    char dir[2048];
    if (sw_config_dir(dir, sizeof dir, err) != 0)
        return -1;
    if (snprintf(out, n, "%s/tuned-sim.ini", dir) >= (int)n)
        return sw_error_set(err, "tuned store path too long under '%s'", dir);
    return 0;
}

void sw_tune_sim_machine_key(const char *name, uint64_t cache_size, uint32_t line, uint32_t assoc, char *out,
                             size_t n)
{
    size_t len = (size_t)snprintf(out, n, "%s", name);
    if (cache_size && len < n)
        len += (size_t)snprintf(out + len, n - len, ",cache=%llu", (unsigned long long)cache_size);
    if (line && len < n)
        len += (size_t)snprintf(out + len, n - len, ",line=%u", line);
    if (assoc && len < n)
        snprintf(out + len, n - len, ",assoc=%u", assoc);
}

/* A value that can stand on one INI line and be matched exactly: no
 * spaces at its ends (libinih strips them), no comment characters. */
static int key_ok(const char *s)
{
    if (!s[0] || strlen(s) > 100)
        return 0;
    for (const char *c = s; *c; c++)
        if (*c == ' ' || *c == '\t' || *c == ']' || *c == '[' || *c == '\n' || *c == '\r' || *c == ';' ||
            *c == '#')
            return 0;
    return 1;
}

/* Sections are labels ("[tuned 3]": libinih keeps at most 50 characters of
 * a section name, too few for the key); the key is in the entries. */
typedef struct sim_store {
    sw_tune_sim_entry *e;
    char (*label)[64];
    int n, cap;
    char bad[256];
} sim_store;

static sw_tune_sim_entry *sim_section(sim_store *s, const char *section)
{
    if (s->n > 0 && !strcmp(s->label[s->n - 1], section))
        return &s->e[s->n - 1];
    if (s->n == s->cap) {
        int nc = s->cap ? 2 * s->cap : 8;
        sw_tune_sim_entry *ne = realloc(s->e, (size_t)nc * sizeof *ne);
        if (ne)
            s->e = ne;
        char (*nl)[64] = ne ? realloc(s->label, (size_t)nc * sizeof *nl) : NULL;
        if (!ne || !nl) {
            snprintf(s->bad, sizeof s->bad, "out of memory");
            return NULL;
        }
        s->label = nl;
        s->cap = nc;
    }
    memset(&s->e[s->n], 0, sizeof s->e[s->n]);
    s->e[s->n].chunk = -1;
    snprintf(s->label[s->n], sizeof s->label[s->n], "%s", section);
    return &s->e[s->n++];
}

static int sim_ini_line(void *user, const char *section, const char *name, const char *value)
{
    sim_store *s = user;
    sw_tune_sim_entry *e = sim_section(s, section);
    if (!e)
        return 0;
    char *end;
    if (!strcmp(name, "chunk") || !strcmp(name, "model_chunk") || !strcmp(name, "frames") ||
        !strcmp(name, "procs")) {
        errno = 0;
        long v = strtol(value, &end, 10);
        if (end == value || *end || errno || v < 1 || v > (1 << 20)) {
            snprintf(s->bad, sizeof s->bad, "%s '%.60s': expected an integer in 1..%d", name, value, 1 << 20);
            return 0;
        }
        *(!strcmp(name, "chunk")         ? &e->chunk
          : !strcmp(name, "model_chunk") ? &e->model_chunk
          : !strcmp(name, "frames")      ? &e->frames
                                         : &e->procs) = (int)v;
    } else if (!strcmp(name, "frame_ms") || !strcmp(name, "step")) {
        double v = strtod(value, &end);
        if (end == value || *end) {
            snprintf(s->bad, sizeof s->bad, "%s '%.60s': not a number", name, value);
            return 0;
        }
        *(!strcmp(name, "frame_ms") ? &e->frame_ms : &e->step) = v;
    } else if (!strcmp(name, "size")) {
        char tail;
        if (sscanf(value, "%dx%d%c", &e->image_w, &e->image_h, &tail) != 2) {
            snprintf(s->bad, sizeof s->bad, "size '%.60s': expected WxH", value);
            return 0;
        }
    } else if (!strcmp(name, "variant") || !strcmp(name, "machine") || !strcmp(name, "dataset")) {
        char *dst = !strcmp(name, "variant") ? e->variant : !strcmp(name, "machine") ? e->machine : e->dataset;
        size_t cap = !strcmp(name, "variant") ? sizeof e->variant : sizeof e->machine;
        if (strlen(value) >= cap || !key_ok(value)) {
            snprintf(s->bad, sizeof s->bad, "%s '%.60s': not a name", name, value);
            return 0;
        }
        snprintf(dst, cap, "%s", value);
    } else if (!strcmp(name, "view")) {
        snprintf(e->view, sizeof e->view, "%s", value);
    } else if (!strcmp(name, "decision")) {
        snprintf(e->decision, sizeof e->decision, "%s", value);
    } else if (!strcmp(name, "when")) {
        snprintf(e->when, sizeof e->when, "%s", value);
    }
    /* other keys: written by a newer version, ignored */
    return 1;
}

static int same_key(const sw_tune_sim_entry *a, const sw_tune_sim_entry *b)
{
    return !strcmp(a->variant, b->variant) && !strcmp(a->machine, b->machine) && a->procs == b->procs &&
           !strcmp(a->dataset, b->dataset);
}

static void sim_store_free(sim_store *s)
{
    free(s->e);
    free(s->label);
    memset(s, 0, sizeof *s);
}

static int sim_store_read(const char *path, sim_store *s, sw_error *err)
{
    memset(s, 0, sizeof *s);
    FILE *f = fopen(path, "r");
    if (!f) {
        if (errno == ENOENT)
            return 0;
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    }
    int line = ini_parse_file(f, sim_ini_line, s);
    fclose(f);
    if (line != 0) {
        sw_error_set(err, "'%s' line %d: %s", path, line, s->bad[0] ? s->bad : "not INI (key = value or [section])");
        sim_store_free(s);
        return -1;
    }
    for (int i = 0; i < s->n; i++) {
        const sw_tune_sim_entry *x = &s->e[i];
        const char *missing = !x->variant[0] ? "variant" : !x->machine[0] ? "machine" : x->procs < 1 ? "procs"
                            : !x->dataset[0] ? "dataset" : x->chunk < 1 ? "chunk" : NULL;
        if (missing) {
            sw_error_set(err, "'%s': section [%s] has no %s", path, s->label[i], missing);
            sim_store_free(s);
            return -1;
        }
    }
    return 0;
}

int sw_tune_sim_store(const sw_tune_sim_entry *e, char *path_out, size_t n, sw_error *err)
{
    char path[4096];
    if (sw_tune_sim_store_path(path, sizeof path, err) != 0)
        return -1;
    if (path_out)
        snprintf(path_out, n, "%s", path);
    if (!key_ok(e->variant) || !key_ok(e->machine) || !key_ok(e->dataset))
        return sw_error_set(err, "tuned store: variant '%s', machine '%s' or dataset '%s' cannot be a key "
                                 "(no spaces, brackets, ';' or '#'; at most 100 characters)",
                            e->variant, e->machine, e->dataset);
    sim_store s;
    if (sim_store_read(path, &s, err) != 0)
        return -1;
    sw_tune_sim_entry *slot = NULL;
    for (int i = 0; i < s.n && !slot; i++)
        if (same_key(&s.e[i], e))
            slot = &s.e[i];
    if (!slot && !(slot = sim_section(&s, "new entry"))) {
        sim_store_free(&s);
        return sw_error_set(err, "tuned store: %s", s.bad);
    }
    *slot = *e;
    size_t cap = 1024 + (size_t)s.n * 1024, len = 0;
    char *buf = malloc(cap);
    if (!buf) {
        sim_store_free(&s);
        return sw_error_set(err, "out of memory");
    }
#define OUT(...) len += (size_t)snprintf(buf + len, cap - len, __VA_ARGS__)
    OUT("# shearbench: chunk sizes tuned on simulated machines.\n"
        "# Written by `shearbench tune --machine M --procs P`; read by `sim --chunk auto`,\n"
        "# `sim --steal-chunk auto` and simulated matrix cells with chunk = auto. One\n"
        "# section per variant, machine, processor count (procs) and dataset; chunk is\n"
        "# the old variant's task chunk or the new variant's steal chunk, in scanlines,\n"
        "# the one with the shortest simulated frame; frame_ms and the settings after it\n"
        "# are what the sweep measured. Simulated time does not depend on the host.\n"
        "# Delete a section to go back to the model default.\n");
    for (int i = 0; i < s.n; i++) {
        const sw_tune_sim_entry *x = &s.e[i];
        char dec[sizeof x->decision], view[sizeof x->view];
        snprintf(dec, sizeof dec, "%s", x->decision);
        snprintf(view, sizeof view, "%s", x->view);
        for (char *c = dec; *c; c++)
            if (*c == '\n' || *c == '\r')
                *c = ' ';
        for (char *c = view; *c; c++)
            if (*c == '\n' || *c == '\r')
                *c = ' ';
        OUT("\n[tuned %d]\nvariant = %s\nmachine = %s\nprocs = %d\ndataset = %s\nchunk = %d\n", i + 1, x->variant,
            x->machine, x->procs, x->dataset, x->chunk);
        if (x->model_chunk > 0)
            OUT("model_chunk = %d\n", x->model_chunk);
        if (x->frame_ms > 0)
            OUT("frame_ms = %.6f\n", x->frame_ms);
        if (x->frames > 0)
            OUT("frames = %d\n", x->frames);
        if (x->step != 0)
            OUT("step = %g\n", x->step);
        if (x->image_w > 0)
            OUT("size = %dx%d\n", x->image_w, x->image_h);
        if (view[0])
            OUT("view = %s\n", view);
        /* libinih reads lines of at most 200 bytes (INI_MAX_LINE): cut the text */
        if (dec[0])
            OUT("decision = %.*s%s\n", 160, dec, strlen(dec) > 160 ? "..." : "");
        if (x->when[0])
            OUT("when = %s\n", x->when);
    }
#undef OUT
    sim_store_free(&s);
    int rc = len < cap ? sw_write_file_atomic(path, buf, len, err) : sw_error_set(err, "tuned store too large");
    free(buf);
    return rc;
}

int sw_tune_sim_lookup(const char *variant, const char *machine, int procs, const char *dataset, int *chunk,
                       sw_chunk_source *src, sw_error *err)
{
    *chunk = 0;
    *src = SW_CHUNK_MODEL;
    char path[4096];
    if (sw_tune_sim_store_path(path, sizeof path, err) != 0)
        return -1;
    sim_store s;
    if (sim_store_read(path, &s, err) != 0)
        return -1;
    for (int i = 0; i < s.n; i++)
        if (!strcmp(s.e[i].variant, variant) && !strcmp(s.e[i].machine, machine) && s.e[i].procs == procs &&
            !strcmp(s.e[i].dataset, dataset))
            *chunk = s.e[i].chunk, *src = SW_CHUNK_TUNED;    /* the last of duplicates, as an INI reads */
    sim_store_free(&s);
    return 0;
}

int sw_tune_sim_resolve(sw_variant_config *vc, const char *machine, const char *dataset, sw_error *err)
{
    const char *key = sw_tune_chunk_key(vc->kind);
    int *own = !key ? NULL : !strcmp(key, "chunk") ? &vc->chunk : &vc->steal_chunk;
    if (vc->chunk < 0 && own != &vc->chunk)
        vc->chunk = 0;
    if (vc->steal_chunk < 0 && own != &vc->steal_chunk)
        vc->steal_chunk = 0;
    if (own && *own < 0) {
        sw_chunk_source src;
        if (sw_tune_sim_lookup(sw_variant_names[vc->kind], machine, vc->threads, dataset, own, &src, err) != 0)
            return sw_error_prefix(err, "--%s auto", !strcmp(key, "chunk") ? "chunk" : "steal-chunk");
        vc->chunk_source = src;
        return 0;
    }
    vc->chunk_source = sw_tune_config_source(vc);
    return 0;
}
