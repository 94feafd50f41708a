#include "sw_scene.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

/* Where a key is, for messages. */
typedef struct scene_ctx {
    const char *path;
    int line;
    const char *section, *key;
    sw_error *err;
    int lights_given;
} scene_ctx;

static int bad(scene_ctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int bad(scene_ctx *c, const char *fmt, ...)
{
    char why[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    return sw_error_usage(c->err, "%s:%d: %s.%s: %s", c->path, c->line, c->section, c->key, why);
}

static int parse_num(scene_ctx *c, const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v))
        return bad(c, "'%s' is not a number", s);
    if (v < lo || v > hi)
        return bad(c, "%s is outside [%g, %g]", s, lo, hi);
    *out = v;
    return 0;
}

static int parse_int(scene_ctx *c, const char *s, long lo, long hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno)
        return bad(c, "'%s' is not an integer", s);
    if (v < lo || v > hi)
        return bad(c, "%s is outside %ld..%ld", s, lo, hi);
    *out = (int)v;
    return 0;
}

static int parse_bool(scene_ctx *c, const char *s, int *out)
{
    if (!strcasecmp(s, "yes") || !strcasecmp(s, "on") || !strcasecmp(s, "true") || !strcmp(s, "1"))
        *out = 1;
    else if (!strcasecmp(s, "no") || !strcasecmp(s, "off") || !strcasecmp(s, "false") || !strcmp(s, "0"))
        *out = 0;
    else
        return bad(c, "'%s': expected yes or no", s);
    return 0;
}

/* Whitespace-separated numbers: exactly `min` or `max` of them. */
/* Values are split in a copy of their own length: a fixed buffer would cut
 * a long value and parse another one. */
static int parse_vec(scene_ctx *c, const char *s, int min, int max, double *out, int *n_out)
{
    char *buf = strdup(s);
    if (!buf)
        return bad(c, "out of memory");
    int n = 0, rc = 0;
    for (char *save, *tok = strtok_r(buf, " \t", &save); tok && !rc; tok = strtok_r(NULL, " \t", &save)) {
        if (n >= max) {
            rc = bad(c, "'%s': too many numbers", s);
            break;
        }
        char *end;
        errno = 0;
        out[n] = strtod(tok, &end);
        if (end == tok || *end || errno || !isfinite(out[n]))
            rc = bad(c, "'%s' is not a list of numbers", s);
        n++;
    }
    free(buf);
    if (rc)
        return rc;
    if (n != min && n != max)
        return bad(c, "'%s': expected %d or %d numbers", s, min, max);
    *n_out = n;
    return 0;
}

/* A colour: one number (grey, all three channels) or three, each in [0, 1]. */
static int parse_color(scene_ctx *c, const char *s, double out[3])
{
    double v[3];
    int n;
    if (parse_vec(c, s, 1, 3, v, &n))
        return -1;
    for (int i = 0; i < 3; i++) {
        out[i] = v[n == 1 ? 0 : i];
        if (!(out[i] >= 0 && out[i] <= 1))
            return bad(c, "'%s': each component must be in [0, 1]", s);
    }
    return 0;
}

/* "X:Y X:Y ...", X integers strictly increasing in 0..max, Y in [0, 1]. */
static int ramp_point(scene_ctx *c, const char *s, char *tok, int max, sw_ramp *t)
{
    if (t->n >= SW_RAMP_MAX_POINTS)
        return bad(c, "'%s': at most %d points", s, SW_RAMP_MAX_POINTS);
    char *colon = strchr(tok, ':'), *end;
    if (!colon)
        return bad(c, "point '%s': expected X:Y", tok);
    *colon = 0;
    errno = 0;
    long x = strtol(tok, &end, 10);
    if (end == tok || *end || errno || x < 0 || x > max)
        return bad(c, "point x '%s': expected an integer in 0..%d", tok, max);
    double y = strtod(colon + 1, &end);
    if (end == colon + 1 || *end || !(y >= 0 && y <= 1))
        return bad(c, "point y '%s': expected a number in [0, 1]", colon + 1);
    if (t->n > 0 && x <= t->x[t->n - 1])
        return bad(c, "'%s': x must increase from point to point", s);
    t->x[t->n] = (int)x;
    t->y[t->n] = (float)y;
    t->n++;
    return 0;
}

static int parse_ramp(scene_ctx *c, const char *s, int max, sw_ramp *r)
{
    char *buf = strdup(s);
    if (!buf)
        return bad(c, "out of memory");
    sw_ramp t;
    memset(&t, 0, sizeof t);
    int rc = 0;
    for (char *save, *tok = strtok_r(buf, " \t", &save); tok && !rc; tok = strtok_r(NULL, " \t", &save))
        rc = ramp_point(c, s, tok, max, &t);
    free(buf);
    if (rc)
        return rc;
    if (t.n == 0)
        return bad(c, "'%s': no points", s);
    *r = t;
    return 0;
}

static int set_key(scene_ctx *c, sw_scene *sc, const char *sec, const char *key, const char *val)
{
    sw_render_opts *o = &sc->render;
#define IS(s, k) (!strcmp(sec, s) && !strcmp(key, k))
    if (IS("scene", "description")) {
        if (strlen(val) >= sizeof sc->description)
            return bad(c, "%zu characters: at most %zu", strlen(val), sizeof sc->description - 1);
        snprintf(sc->description, sizeof sc->description, "%s", val);
    } else if (IS("dataset", "name")) {
        if (!*val || strlen(val) >= sizeof sc->dataset)
            return bad(c, "'%s': expected a catalog name or path", val);
        snprintf(sc->dataset, sizeof sc->dataset, "%s", val);
    } else if (IS("transfer", "scalar_ramp")) {
        return parse_ramp(c, val, 255, &o->scalar_ramp);
    } else if (IS("transfer", "gradient_ramp")) {
        return parse_ramp(c, val, SW_GRAD_MAX, &o->grad_ramp);
    } else if (IS("transfer", "min_voxel_opacity")) {
        return parse_num(c, val, 0, 0.999, &o->min_voxel_opacity);
    } else if (IS("transfer", "max_ray_opacity")) {
        return parse_num(c, val, 1e-6, 1, &o->max_ray_opacity);
    } else if (IS("color", "mode")) {
        if (!strcmp(val, "grey") || !strcmp(val, "gray"))
            o->rgb = 0;
        else if (!strcmp(val, "rgb"))
            o->rgb = 1;
        else
            return bad(c, "'%s': expected grey or rgb", val);
    } else if (IS("color", "ramp")) {
        if (parse_ramp(c, val, 255, &o->color_ramp[0]))
            return -1;
        o->color_ramp[1] = o->color_ramp[2] = o->color_ramp[0];
    } else if (IS("color", "red") || IS("color", "green") || IS("color", "blue")) {
        int ch = !strcmp(key, "red") ? 0 : !strcmp(key, "green") ? 1 : 2;
        return parse_ramp(c, val, 255, &o->color_ramp[ch]);
    } else if (IS("shading", "model")) {
        if (!strcmp(val, "phong"))
            o->shading = 1;
        else if (!strcmp(val, "none"))
            o->shading = 0;
        else
            return bad(c, "'%s': expected phong or none", val);
    } else if (IS("shading", "ambient")) {
        return parse_color(c, val, o->ambient);
    } else if (IS("shading", "diffuse")) {
        return parse_color(c, val, o->diffuse);
    } else if (IS("shading", "specular")) {
        if (!strcasecmp(val, "off") || !strcasecmp(val, "no")) {
            o->specular = 0;
            return 0;
        }
        o->specular = 1;
        return parse_color(c, val, o->specular_color);
    } else if (IS("shading", "shininess")) {
        return parse_num(c, val, 0, 1e4, &o->shininess);
    } else if (IS("shading", "light")) {
        if (!c->lights_given) {
            o->nlights = 0;
            c->lights_given = 1;
        }
        if (o->nlights >= SW_MAX_LIGHTS)
            return bad(c, "'%s': at most %d lights", val, SW_MAX_LIGHTS);
        double v[6];
        int n = 0;
        if (parse_vec(c, val, 3, 6, v, &n))
            return -1;
        if (!(fabs(v[0]) + fabs(v[1]) + fabs(v[2]) > 0))
            return bad(c, "'%s': the direction is zero", val);
        sw_light *l = &o->lights[o->nlights++];
        for (int i = 0; i < 3; i++) {
            l->dir[i] = v[i];
            l->color[i] = n == 6 ? v[3 + i] : 1.0;
            if (!(l->color[i] >= 0 && l->color[i] <= 1))
                return bad(c, "'%s': light colour components must be in [0, 1]", val);
        }
    } else if (IS("depth_cue", "enabled")) {
        return parse_bool(c, val, &o->depth_cue);
    } else if (IS("depth_cue", "front")) {
        return parse_num(c, val, 1e-6, 1e6, &o->dc_front);
    } else if (IS("depth_cue", "density")) {
        return parse_num(c, val, 0, 1e6, &o->dc_density);
    } else if (IS("view", "start")) {
        sw_error e2 = { { 0 }, 0 };
        if (strlen(val) >= sizeof sc->view_spec || sw_view_parse(&sc->view, val, &e2) != 0)
            return bad(c, "'%s': expected Y,X degrees (e.g. 130,-15) or an axis (+x, -y, ...)", val);
        snprintf(sc->view_spec, sizeof sc->view_spec, "%s", val);
    } else if (IS("view", "axis")) {
        if (strcmp(val, "y") && strcmp(val, "Y"))
            return bad(c, "'%s': the view path rotates about the vertical axis only (axis = y)", val);
    } else if (IS("view", "step")) {
        return parse_num(c, val, -360, 360, &sc->step);
    } else if (IS("view", "frames")) {
        return parse_int(c, val, 1, 100000, &sc->frames);
    } else if (IS("image", "size")) {
        int a, b;
        char extra;
        if (sscanf(val, "%d%c", &a, &extra) == 1)
            b = a;
        else if (sscanf(val, "%dx%d%c", &a, &b, &extra) != 2)
            return bad(c, "'%s': expected N or WxH", val);
        if (a < 1 || b < 1 || a > 16384 || b > 16384)
            return bad(c, "'%s': each side must be 1..16384", val);
        o->image_w = a;
        o->image_h = b;
    } else {
        static const char *const sections[] = { "scene", "dataset", "transfer", "color", "shading",
                                                "depth_cue", "view", "image" };
        for (size_t i = 0; i < SW_ARRAY_LEN(sections); i++)
            if (!strcmp(sec, sections[i]))
                return bad(c, "unknown key (the keys are listed in datasets/sw_scene.h)");
        return sw_error_usage(c->err, "%s:%d: [%s]: unknown section", c->path, c->line, sec);
    }
#undef IS
    return 0;
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    char *e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r'))
        *--e = 0;
    return s;
}

int sw_scene_parse(const char *path, const char *text, sw_scene *out, sw_error *err)
{
    memset(out, 0, sizeof *out);
    snprintf(out->path, sizeof out->path, "%s", path);
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    snprintf(out->name, sizeof out->name, "%s", base);
    size_t bl = strlen(out->name);
    if (bl > 6 && !strcmp(out->name + bl - 6, ".scene"))
        out->name[bl - 6] = 0;
    sw_render_opts_default(&out->render);
    snprintf(out->view_spec, sizeof out->view_spec, "130,-15");
    sw_view_parse(&out->view, out->view_spec, NULL);
    out->step = 3.0;
    out->frames = 1;
    scene_ctx c = { path, 0, "", "", err, 0 };
    char section[64] = "";
    const char *p = text;
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        c.line++;
        char buf[2048];
        if (len >= sizeof buf)
            return sw_error_usage(err, "%s:%d: line longer than %zu characters", path, c.line, sizeof buf - 1);
        memcpy(buf, p, len);
        buf[len] = 0;
        p += len + (nl ? 1 : 0);
        char *s = trim(buf);
        if (!*s || *s == '#' || *s == ';')
            continue;
        if (*s == '[') {
            char *e = strchr(s, ']');
            if (!e || e[1] || e - s - 1 < 1 || (size_t)(e - s - 1) >= sizeof section)
                return sw_error_usage(err, "%s:%d: '%s': expected [section]", path, c.line, s);
            memcpy(section, s + 1, (size_t)(e - s - 1));
            section[e - s - 1] = 0;
            continue;
        }
        char *eq = strchr(s, '=');
        if (!eq)
            return sw_error_usage(err, "%s:%d: '%s': expected key = value", path, c.line, s);
        *eq = 0;
        char *key = trim(s), *val = trim(eq + 1);
        if (!section[0])
            return sw_error_usage(err, "%s:%d: %s: key before any [section]", path, c.line, key);
        if (!*key)
            return sw_error_usage(err, "%s:%d: empty key", path, c.line);
        c.section = section;
        c.key = key;
        if (set_key(&c, out, section, key, val) != 0)
            return -1;
    }
    if (!out->dataset[0])
        return sw_error_usage(err, "%s: dataset.name: missing (every scene names its dataset)", path);
    if (sw_render_opts_check(&out->render, err) != 0)
        return sw_error_prefix(err, "%s", path);
    return 0;
}

static int is_file(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

int sw_scene_find(const char *spec, char *path, size_t n, sw_error *err)
{
    size_t sl = strlen(spec);
    if (!sl)
        return sw_error_usage(err, "--scene: empty name");
    if (strchr(spec, '/') || (sl > 6 && !strcmp(spec + sl - 6, ".scene"))) {
        if (!is_file(spec))
            return sw_error_usage(err, "scene '%s': no such file", spec);
        if ((size_t)snprintf(path, n, "%s", spec) >= n)
            return sw_error_usage(err, "scene '%s': path too long", spec);
        return 0;
    }
    char dirs[4][1024];
    int nd = 0;
    const char *env = getenv("SHEARBENCH_SCENES");
    if (env && *env)
        snprintf(dirs[nd++], sizeof dirs[0], "%.1000s", env);
    snprintf(dirs[nd++], sizeof dirs[0], "datasets/scenes");
    char exe[PATH_MAX];
    ssize_t el = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (el > 0) {
        exe[el] = 0;
        char *slash = strrchr(exe, '/');
        if (slash) {
            *slash = 0;   /* the binary's folder (build/), then its parent's */
            snprintf(dirs[nd++], sizeof dirs[0], "%.980s/../datasets/scenes", exe);
            snprintf(dirs[nd++], sizeof dirs[0], "%.980s/../../datasets/scenes", exe);
        }
    }
    char tried[2048] = "";
    for (int i = 0; i < nd; i++) {
        char cand[1024 + 300];
        snprintf(cand, sizeof cand, "%.1000s/%.256s.scene", dirs[i], spec);
        if (is_file(cand)) {
            if ((size_t)snprintf(path, n, "%s", cand) >= n)
                return sw_error_usage(err, "scene '%s': path too long", spec);
            return 0;
        }
        size_t tl = strlen(tried);
        if (tl + strlen(dirs[i]) + 3 < sizeof tried)
            snprintf(tried + tl, sizeof tried - tl, "%s%.1000s", tl ? ", " : "", dirs[i]);
    }
    return sw_error_usage(err, "scene '%.256s': not found (looked for %.256s.scene in %s)", spec, spec, tried);
}

int sw_scene_load(const char *spec, sw_scene *out, sw_error *err)
{
    char path[PATH_MAX];
    memset(out, 0, sizeof *out);
    if (sw_scene_find(spec, path, sizeof path, err) != 0)
        return -1;
    FILE *f = fopen(path, "rb");
    if (!f)
        return sw_error_set(err, "cannot open scene '%s': %s", path, strerror(errno));
    char *text = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len + 4096 + 1 > cap) {
            cap = cap ? 2 * cap : 8192;
            if (cap > (1u << 20)) {
                fclose(f);
                free(text);
                return sw_error_set(err, "scene '%s': larger than 1 MiB", path);
            }
            char *nt = realloc(text, cap);
            if (!nt) {
                fclose(f);
                free(text);
                return sw_error_set(err, "scene '%s': out of memory", path);
            }
            text = nt;
        }
        size_t got = fread(text + len, 1, cap - len - 1, f);
        len += got;
        if (got == 0)
            break;
    }
    int rerr = ferror(f);
    fclose(f);
    if (rerr) {
        free(text);
        return sw_error_set(err, "cannot read scene '%s'", path);
    }
    text[len] = 0;
    if (memchr(text, 0, len)) {
        free(text);
        return sw_error_usage(err, "scene '%s': binary data (NUL byte) in a text file", path);
    }
    int rc = sw_scene_parse(path, text, out, err);
    free(text);
    return rc;
}
