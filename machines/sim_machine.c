/*
 * sim_machine — the machine file parser. Hand-written rather than libinih so
 * every message can say file:line for the key it is about; the format is the
 * INI subset inih reads ([section], key = value, '#' or ';' comments).
 */
#include "sim_machine.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

enum { SEC_MACHINE, SEC_LEVEL, SEC_LATENCY, SEC_CONTENTION, SEC_SVM, SEC_BUSY, SEC_N };
static const char *const section_names[SEC_N] = {
    "machine", "L*", "latency", "contention", "svm", "busy",
};

typedef enum { K_STR, K_DOUBLE, K_INT, K_U32, K_SIZE, K_COHERENCE, K_PLACEMENT, K_POLICY } key_type;

typedef struct key_spec {
    int section;
    const char *name;
    key_type type;
    size_t offset;      /* in sim_machine, or in sim_level for SEC_LEVEL */
    size_t size;        /* buffer size for K_STR */
    int required;       /* 1: required; 2: on page machines only (refused on line
                         * machines); 3: on line machines only (refused on page ones) */
    double min, max;    /* accepted range for numbers */
} key_spec;

#define M_OFF(f) offsetof(sim_machine, f)
#define L_OFF(f) offsetof(sim_level, f)

static const key_spec keys[] = {
    { SEC_MACHINE, "name", K_STR, M_OFF(name), sizeof(((sim_machine *)0)->name), 1, 0, 0 },
    { SEC_MACHINE, "description", K_STR, M_OFF(description), sizeof(((sim_machine *)0)->description), 0, 0, 0 },
    { SEC_MACHINE, "clock_mhz", K_DOUBLE, M_OFF(clock_mhz), 0, 1, 1, 1e6 },
    { SEC_MACHINE, "procs_per_node", K_INT, M_OFF(procs_per_node), 0, 1, 1, SIM_MAX_PROCS },
    { SEC_MACHINE, "max_procs", K_INT, M_OFF(max_procs), 0, 1, 1, SIM_MAX_PROCS },
    { SEC_MACHINE, "coherence", K_COHERENCE, M_OFF(coherence), 0, 1, 0, 0 },
    { SEC_MACHINE, "placement", K_PLACEMENT, M_OFF(placement), 0, 1, 0, 0 },
    { SEC_MACHINE, "page_size", K_SIZE, M_OFF(page_size), 0, 1, 64, 1 << 30 },
    { SEC_LEVEL, "size", K_SIZE, L_OFF(size), 0, 1, 64, 1e13 },
    { SEC_LEVEL, "line", K_SIZE, L_OFF(line), 0, 1, 4, 1 << 20 },
    { SEC_LEVEL, "assoc", K_U32, L_OFF(assoc), 0, 1, 1, 1 << 20 },
    { SEC_LEVEL, "write_policy", K_POLICY, L_OFF(write_policy), 0, 1, 0, 0 },
    { SEC_LEVEL, "hit", K_U32, L_OFF(hit), 0, 1, 0, 1e7 },
    { SEC_LATENCY, "local", K_U32, M_OFF(lat.local), 0, 1, 0, 1e8 },
    { SEC_LATENCY, "remote_2hop", K_U32, M_OFF(lat.remote_2hop), 0, 3, 0, 1e8 },
    { SEC_LATENCY, "remote_3hop", K_U32, M_OFF(lat.remote_3hop), 0, 3, 0, 1e8 },
    { SEC_LATENCY, "upgrade", K_U32, M_OFF(lat.upgrade), 0, 0, 0, 1e8 },
    { SEC_CONTENTION, "bus_occupancy", K_U32, M_OFF(contention.bus_occupancy), 0, 0, 0, 1e7 },
    { SEC_CONTENTION, "memory_occupancy", K_U32, M_OFF(contention.memory_occupancy), 0, 0, 0, 1e7 },
    { SEC_SVM, "memory_bus_mb_s", K_DOUBLE, M_OFF(svm.mem_bus_mb_s), 0, 2, 1, 1e7 },
    { SEC_SVM, "memory_bus_width", K_U32, M_OFF(svm.mem_bus_width), 0, 2, 1, 4096 },
    { SEC_SVM, "io_bus_mb_s", K_DOUBLE, M_OFF(svm.io_bus_mb_s), 0, 2, 1, 1e7 },
    { SEC_SVM, "io_bus_width", K_U32, M_OFF(svm.io_bus_width), 0, 2, 1, 4096 },
    { SEC_SVM, "fault_trap", K_U32, M_OFF(svm.fault_trap), 0, 2, 0, 1e8 },
    { SEC_SVM, "send_overhead", K_U32, M_OFF(svm.send_overhead), 0, 2, 0, 1e8 },
    { SEC_SVM, "receive_overhead", K_U32, M_OFF(svm.receive_overhead), 0, 2, 0, 1e8 },
    { SEC_SVM, "network_latency", K_U32, M_OFF(svm.network_latency), 0, 2, 0, 1e8 },
    { SEC_SVM, "protect", K_U32, M_OFF(svm.protect), 0, 2, 0, 1e8 },
    { SEC_SVM, "diff_word", K_DOUBLE, M_OFF(svm.diff_word), 0, 2, 0, 1e4 },
    { SEC_SVM, "apply_word", K_DOUBLE, M_OFF(svm.apply_word), 0, 2, 0, 1e4 },
    { SEC_SVM, "header", K_U32, M_OFF(svm.header), 0, 2, 0, 65536 },
    { SEC_BUSY, "voxel", K_DOUBLE, M_OFF(busy.voxel), 0, 1, 0, 1e6 },
    { SEC_BUSY, "pixel_warped", K_DOUBLE, M_OFF(busy.pixel_warped), 0, 1, 0, 1e6 },
    { SEC_BUSY, "run", K_DOUBLE, M_OFF(busy.run), 0, 1, 0, 1e6 },
    { SEC_BUSY, "pixel_skipped", K_DOUBLE, M_OFF(busy.pixel_skipped), 0, 1, 0, 1e6 },
};
#define NKEYS SW_ARRAY_LEN(keys)

int sim_parse_size(const char *s, uint64_t *out)
{
    char *end;
    errno = 0;
    if (!isdigit((unsigned char)*s))
        return -1;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || end == s)
        return -1;
    uint64_t mul = 1;
    if (*end == 'K' || *end == 'k') mul = 1ULL << 10, end++;
    else if (*end == 'M' || *end == 'm') mul = 1ULL << 20, end++;
    else if (*end == 'G' || *end == 'g') mul = 1ULL << 30, end++;
    if (mul > 1 && (*end == 'B' || *end == 'b'))
        end++;
    if (*end)
        return -1;
    if (v > UINT64_MAX / mul)
        return -1;
    *out = (uint64_t)v * mul;
    return 0;
}

static int is_pow2(uint64_t v) { return v && !(v & (v - 1)); }

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
        *--e = 0;
    return s;
}

/* Parser state: which keys were seen and where, per section instance. */
typedef struct parse_state {
    const char *file;
    int sec_line[SEC_N + SIM_MAX_LEVELS];   /* header line; 0 = absent */
    int seen[SIM_MAX_LEVELS + 1][NKEYS];    /* line a key was set on */
} parse_state;

static int set_value(const key_spec *k, void *base, const char *val, const char *file,
                     int line, sw_error *err)
{
    char *p = (char *)base + k->offset;
    double d;
    char *end;
    switch (k->type) {
    case K_STR:
        if (strlen(val) >= k->size)
            return sw_error_set(err, "%s:%d: key '%s': longer than %zu characters", file, line,
                                k->name, k->size - 1);
        memcpy(p, val, strlen(val) + 1);
        return 0;
    case K_DOUBLE:
    case K_INT:
    case K_U32:
        errno = 0;
        d = strtod(val, &end);
        if (errno || end == val || *end || !isfinite(d))
            return sw_error_set(err, "%s:%d: key '%s': '%s' is not a number", file, line, k->name, val);
        if (k->type != K_DOUBLE && d != floor(d))
            return sw_error_set(err, "%s:%d: key '%s': '%s' is not an integer", file, line, k->name, val);
        if (d < k->min || d > k->max)
            return sw_error_set(err, "%s:%d: key '%s': %s is outside [%g, %g]", file, line, k->name,
                                val, k->min, k->max);
        if (k->type == K_DOUBLE) *(double *)(void *)p = d;
        else if (k->type == K_INT) *(int *)(void *)p = (int)d;
        else *(uint32_t *)(void *)p = (uint32_t)d;
        return 0;
    case K_SIZE: {
        uint64_t v;
        if (sim_parse_size(val, &v))
            return sw_error_set(err, "%s:%d: key '%s': '%s' is not a size (bytes, or with K/M/G)",
                                file, line, k->name, val);
        if ((double)v < k->min || (double)v > k->max)
            return sw_error_set(err, "%s:%d: key '%s': %s is outside [%g, %g] bytes", file, line,
                                k->name, val, k->min, k->max);
        if (!is_pow2(v))
            return sw_error_set(err, "%s:%d: key '%s': %s is not a power of two", file, line, k->name, val);
        if (k->section == SEC_LEVEL && k->offset == L_OFF(size))
            *(uint64_t *)(void *)p = v;
        else
            *(uint32_t *)(void *)p = (uint32_t)v;
        return 0;
    }
    case K_COHERENCE:
        if (!strcmp(val, "line")) *(sim_coherence *)(void *)p = SIM_COHERENCE_LINE;
        else if (!strcmp(val, "page")) *(sim_coherence *)(void *)p = SIM_COHERENCE_PAGE;
        else return sw_error_set(err, "%s:%d: key '%s': '%s' is not 'line' or 'page'", file, line, k->name, val);
        return 0;
    case K_PLACEMENT:
        if (!strcmp(val, "round-robin")) *(sim_placement *)(void *)p = SIM_PLACE_ROUND_ROBIN;
        else if (!strcmp(val, "first-touch")) *(sim_placement *)(void *)p = SIM_PLACE_FIRST_TOUCH;
        else return sw_error_set(err, "%s:%d: key '%s': '%s' is not 'round-robin' or 'first-touch'",
                                 file, line, k->name, val);
        return 0;
    case K_POLICY:
        if (!strcmp(val, "back")) *(sim_write_policy *)(void *)p = SIM_WRITE_BACK;
        else if (!strcmp(val, "through")) *(sim_write_policy *)(void *)p = SIM_WRITE_THROUGH;
        else return sw_error_set(err, "%s:%d: key '%s': '%s' is not 'back' or 'through'", file, line, k->name, val);
        return 0;
    }
    return sw_error_set(err, "%s:%d: key '%s': internal: unknown key type", file, line, k->name);
}

int sim_machine_coherent_level(const sim_machine *m)
{
    return m->nlevels - 1;
}

/* Whole-machine consistency; `where` names the file for the messages. */
static int validate(sim_machine *m, const char *where, const int *level_line, sw_error *err)
{
    for (int i = 0; i < m->nlevels; i++) {
        sim_level *l = &m->level[i];
        int ln = level_line[i];
        if (l->size < (uint64_t)l->line * l->assoc)
            return sw_error_set(err, "%s:%d: key 'size': L%d of %llu bytes holds fewer than assoc (%u) lines of %u bytes",
                                where, ln, i + 1, (unsigned long long)l->size, l->assoc, l->line);
        if (!is_pow2(l->size / l->line / l->assoc) || l->size % ((uint64_t)l->line * l->assoc))
            return sw_error_set(err, "%s:%d: key 'assoc': L%d: size / line / assoc = %llu sets, not a power of two",
                                where, ln, i + 1, (unsigned long long)(l->size / l->line / l->assoc));
        if (l->line < 4)
            return sw_error_set(err, "%s:%d: key 'line': L%d: lines are at least one 4-byte word", where, ln, i + 1);
        if (i > 0 && l->line < m->level[i - 1].line)
            return sw_error_set(err, "%s:%d: key 'line': L%d line (%u) is shorter than L%d's (%u); inner levels must not have longer lines",
                                where, ln, i + 1, l->line, i, m->level[i - 1].line);
        if (m->coherence == SIM_COHERENCE_PAGE && l->line > m->page_size)
            return sw_error_set(err, "%s:%d: key 'line': L%d line (%u) is longer than the page (%u)",
                                where, ln, i + 1, l->line, m->page_size);
    }
    if (m->nlevels == 0)
        return sw_error_set(err, "%s: a machine needs at least a section [L1]", where);
    {
        int c = m->nlevels - 1;
        if (m->level[c].line > 4096)
            return sw_error_set(err, "%s:%d: key 'line': the coherent level's line (%u) is over 4096 bytes; use coherence = page",
                                where, level_line[c], m->level[c].line);
        if (m->level[c].assoc > 64)
            return sw_error_set(err, "%s:%d: key 'assoc': the coherent level's associativity (%u) is over 64",
                                where, level_line[c], m->level[c].assoc);
    }
    if (m->coherence == SIM_COHERENCE_PAGE) {
        if (m->page_size > (1u << 16) || m->page_size < 256)
            return sw_error_set(err, "%s: key 'page_size': %u bytes; a page machine's pages are 256 B to 64 KB", where,
                                m->page_size);
        if (m->placement != SIM_PLACE_ROUND_ROBIN)
            return sw_error_set(err, "%s: key 'placement': page machines place homes round-robin (HLRC as the paper)",
                                where);
    }
    return 0;
}

int sim_machine_parse(const char *text, const char *file, sim_machine *m, sw_error *err)
{
    parse_state *ps = sw_calloc(1, sizeof *ps, err);
    if (!ps)
        return -1;
    memset(m, 0, sizeof *m);
    snprintf(m->path, sizeof m->path, "%s", file);
    ps->file = file;

    int rc = -1, lineno = 0, sec = -1, lev = -1, upgrade_set = 0;
    int level_line[SIM_MAX_LEVELS] = { 0 };
    const char *p = text;
    char buf[1024];
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        lineno++;
        if (n >= sizeof buf) {
            sw_error_set(err, "%s:%d: line longer than %zu characters", file, lineno, sizeof buf - 1);
            goto out;
        }
        memcpy(buf, p, n);
        buf[n] = 0;
        p += n + (nl ? 1 : 0);
        char *s = trim(buf);
        if (!*s || *s == '#' || *s == ';')
            continue;
        if (*s == '[') {
            char *e = strchr(s, ']');
            if (!e || trim(e + 1)[0]) {
                sw_error_set(err, "%s:%d: malformed section header '%s'", file, lineno, s);
                goto out;
            }
            *e = 0;
            char *name = trim(s + 1);
            sec = -1;
            lev = -1;
            if (name[0] == 'L' && name[1] >= '1' && name[1] <= '0' + SIM_MAX_LEVELS && !name[2]) {
                lev = name[1] - '1';
                if (lev != m->nlevels) {
                    sw_error_set(err, "%s:%d: section [%s]: levels must appear in order L1, L2, ... (expected [L%d])",
                                 file, lineno, name, m->nlevels + 1);
                    goto out;
                }
                m->nlevels++;
                level_line[lev] = lineno;
                sec = SEC_LEVEL;
            } else {
                for (int i = 0; i < SEC_N; i++)
                    if (i != SEC_LEVEL && !strcmp(name, section_names[i]))
                        sec = i;
                if (sec < 0) {
                    sw_error_set(err, "%s:%d: unknown section [%s] (expected machine, L1..L%d, latency, contention, svm, busy)",
                                 file, lineno, name, SIM_MAX_LEVELS);
                    goto out;
                }
                if (ps->sec_line[sec]) {
                    sw_error_set(err, "%s:%d: section [%s] repeated (first at line %d)", file, lineno, name,
                                 ps->sec_line[sec]);
                    goto out;
                }
                ps->sec_line[sec] = lineno;
            }
            continue;
        }
        char *eq = strchr(s, '=');
        if (!eq) {
            sw_error_set(err, "%s:%d: expected 'key = value', got '%s'", file, lineno, s);
            goto out;
        }
        *eq = 0;
        char *key = trim(s), *val = trim(eq + 1);
        /* Trailing comments: a ' #' or ' ;' after the value. */
        for (char *c = val; *c; c++)
            if ((*c == '#' || *c == ';') && c > val && isspace((unsigned char)c[-1])) {
                *c = 0;
                val = trim(val);
                break;
            }
        if (sec < 0) {
            sw_error_set(err, "%s:%d: key '%s': outside any section", file, lineno, key);
            goto out;
        }
        const key_spec *k = NULL;
        size_t ki = 0;
        for (ki = 0; ki < NKEYS; ki++)
            if (keys[ki].section == sec && !strcmp(keys[ki].name, key)) {
                k = &keys[ki];
                break;
            }
        const char *secname = sec == SEC_LEVEL ? (lev == 0 ? "L1" : lev == 1 ? "L2" : "L3") : section_names[sec];
        if (!k) {
            sw_error_set(err, "%s:%d: key '%s': unknown in section [%s]", file, lineno, key, secname);
            goto out;
        }
        int inst = sec == SEC_LEVEL ? lev + 1 : 0;
        if (ps->seen[inst][ki]) {
            sw_error_set(err, "%s:%d: key '%s': repeated (first at line %d)", file, lineno, key, ps->seen[inst][ki]);
            goto out;
        }
        if (!*val) {
            sw_error_set(err, "%s:%d: key '%s': empty value", file, lineno, key);
            goto out;
        }
        void *base = sec == SEC_LEVEL ? (void *)&m->level[lev] : (void *)m;
        if (set_value(k, base, val, file, lineno, err))
            goto out;
        if ((k->required == 2 && m->coherence != SIM_COHERENCE_PAGE) ||
            (k->required == 3 && m->coherence == SIM_COHERENCE_PAGE)) {
            sw_error_set(err, "%s:%d: key '%s': only for %s machines (coherence = %s; set coherence first)", file,
                         lineno, key, k->required == 2 ? "page" : "line", k->required == 2 ? "page" : "line");
            goto out;
        }
        ps->seen[inst][ki] = lineno;
        if (k->offset == M_OFF(lat.upgrade) && sec == SEC_LATENCY)
            upgrade_set = 1;
    }

    /* Missing keys: reported at the header of the section that should hold
     * them (or at the end of the file when the section is absent). */
    for (size_t ki = 0; ki < NKEYS; ki++) {
        const key_spec *k = &keys[ki];
        int need = k->required == 1 || (k->required == 2 && m->coherence == SIM_COHERENCE_PAGE) ||
                   (k->required == 3 && m->coherence == SIM_COHERENCE_LINE);
        if (!need)
            continue;
        if (k->section == SEC_LEVEL) {
            for (int l = 0; l < m->nlevels; l++)
                if (!ps->seen[l + 1][ki]) {
                    sw_error_set(err, "%s:%d: key '%s': missing in section [L%d]", file, level_line[l], k->name, l + 1);
                    goto out;
                }
        } else if (!ps->seen[0][ki]) {
            int at = ps->sec_line[k->section] ? ps->sec_line[k->section] : lineno;
            sw_error_set(err, "%s:%d: key '%s': missing in section [%s]%s", file, at, k->name,
                         section_names[k->section], ps->sec_line[k->section] ? "" : " (section absent)");
            goto out;
        }
    }
    if (!upgrade_set)
        m->lat.upgrade = m->coherence == SIM_COHERENCE_PAGE ? m->lat.local : m->lat.remote_2hop;
    if (m->coherence == SIM_COHERENCE_PAGE && ps->sec_line[SEC_CONTENTION]) {
        sw_error_set(err, "%s:%d: section [contention]: page machines model contention from the buses of [svm]", file,
                     ps->sec_line[SEC_CONTENTION]);
        goto out;
    }
    if (m->max_procs % m->procs_per_node) {
        sw_error_set(err, "%s:%d: key 'max_procs': %d is not a multiple of procs_per_node (%d)", file,
                     ps->seen[0][4], m->max_procs, m->procs_per_node);
        goto out;
    }
    if (validate(m, file, level_line, err))
        goto out;
    rc = 0;
out:
    sw_free(ps);
    return rc;
}

static int read_text(const char *path, char **out, sw_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len + 4096 + 1 > cap) {
            cap = cap ? cap * 2 : 8192;
            if (cap > (64u << 20)) {
                fclose(f);
                free(buf);
                return sw_error_set(err, "'%s': larger than 64 MB, not a machine file", path);
            }
            char *nb = realloc(buf, cap);
            if (!nb) {
                fclose(f);
                free(buf);
                return sw_error_set(err, "'%s': out of memory", path);
            }
            buf = nb;
        }
        size_t r = fread(buf + len, 1, cap - len - 1, f);
        len += r;
        if (r == 0)
            break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        return sw_error_set(err, "cannot read '%s'", path);
    }
    buf[len] = 0;
    if (memchr(buf, 0, len)) {
        free(buf);
        return sw_error_set(err, "'%s': contains NUL bytes, not a machine file", path);
    }
    *out = buf;
    return 0;
}

static int file_exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

int sim_machine_load(const char *name_or_path, sim_machine *m, sw_error *err)
{
    char path[1024];
    size_t n = strlen(name_or_path);
    if (!n)
        return sw_error_usage(err, "empty machine name");
    if (strchr(name_or_path, '/') || (n > 8 && !strcmp(name_or_path + n - 8, ".machine"))) {
        snprintf(path, sizeof path, "%s", name_or_path);
    } else {
        for (const char *c = name_or_path; *c; c++)
            if (!isalnum((unsigned char)*c) && *c != '-' && *c != '_' && *c != '.')
                return sw_error_usage(err, "machine name '%s': only letters, digits, '-', '_' and '.'", name_or_path);
        const char *env = getenv("SHEARBENCH_MACHINES");
        char cfg[900] = "";
        int found = 0;
        if (env && *env) {
            snprintf(path, sizeof path, "%s/%s.machine", env, name_or_path);
            found = file_exists(path);
        }
        if (!found) {
            snprintf(path, sizeof path, "machines/%s.machine", name_or_path);
            found = file_exists(path);
        }
        if (!found && sw_config_dir(cfg, sizeof cfg, NULL) == 0) {
            snprintf(path, sizeof path, "%s/machines/%s.machine", cfg, name_or_path);
            found = file_exists(path);
        }
        if (!found && !strcmp(name_or_path, "host"))
            return sw_error_usage(err, "no 'host' machine yet: run `shearbench probe` once, which writes %s/machines/host.machine",
                                  cfg[0] ? cfg : "the config directory");
        if (!found)
            return sw_error_usage(err, "unknown machine '%s' (no %s.machine in $SHEARBENCH_MACHINES, ./machines or %s/machines)",
                                  name_or_path, name_or_path, cfg[0] ? cfg : "the config directory");
    }
    char *text = NULL;
    if (read_text(path, &text, err))
        return -1;
    int rc = sim_machine_parse(text, path, m, err);
    free(text);
    return rc;
}

int sim_machine_override(sim_machine *m, uint64_t cache_size, uint32_t line, uint32_t assoc, sw_error *err)
{
    if (m->nlevels == 0)
        return sw_error_usage(err, "machine '%s' has no cache level to override", m->name);
    sim_level *l = &m->level[m->nlevels - 1];
    if (cache_size) {
        if (!is_pow2(cache_size))
            return sw_error_usage(err, "--cache-size %llu: not a power of two", (unsigned long long)cache_size);
        l->size = cache_size;
    }
    if (line) {
        if (!is_pow2(line) || line < 4)
            return sw_error_usage(err, "--line %u: not a power of two of at least 4 bytes", line);
        l->line = line;
        /* Filter levels above keep their lines unless longer than the new one. */
        for (int i = 0; i < m->nlevels - 1; i++)
            if (m->level[i].line > line)
                m->level[i].line = line;
    }
    if (assoc) {
        l->assoc = assoc;
    }
    int lines[SIM_MAX_LEVELS] = { 0 };
    sw_error e2;
    if (validate(m, m->path, lines, &e2))
        return sw_error_usage(err, "override of machine '%s' (cache %llu B, line %u B, %u-way): %s", m->name,
                              (unsigned long long)l->size, l->line, l->assoc, e2.msg);
    return 0;
}
