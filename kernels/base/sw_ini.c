#include "sw_ini.h"

#include <ctype.h>
#include <ini.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_text.h"

#define INI_MORE '\x1f'

int sw_ini_fail(sw_ini *ini, const char *fmt, ...)
{
    char msg[SW_ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return sw_error_usage(ini->err, "%s:%d: %s", ini->path, ini->line, msg);
}

static int grow(char **p, size_t *cap, size_t need)
{
    if (need <= *cap)
        return 0;
    size_t nc = *cap ? *cap : 256;
    while (nc < need)
        nc *= 2;
    char *np = realloc(*p, nc);
    if (!np)
        return -1;
    *p = np;
    *cap = nc;
    return 0;
}

/* inih's scan for a section's ']': it stops at an inline comment (';'
 * after a blank) too. */
static const char *section_end(const char *s)
{
    int was_space = 0;
    while (*s && *s != ']' && !(was_space && *s == ';')) {
        was_space = isspace((unsigned char)*s);
        s++;
    }
    return *s == ']' ? s : NULL;
}

static void stop(sw_ini *ini)
{
    if (!ini->failed)
        ini->failed = ini->line > 0 ? ini->line : 1;
}

/* One line of the source, trimmed, into ini->buf; NULL at the end. */
static char *next_line(sw_ini *ini)
{
    const char *s = ini->src + ini->pos;
    if (!*s)
        return NULL;
    size_t n = strcspn(s, "\n");
    ini->pos += n + (s[n] == '\n');
    if (grow(&ini->buf, &ini->bufcap, n + 1) != 0) {
        sw_ini_fail(ini, "out of memory");
        stop(ini);
        return NULL;
    }
    memcpy(ini->buf, s, n);
    ini->buf[n] = '\0';
    ini->line++;
    char *l = ini->buf;
    if (ini->line == 1 && !memcmp(l, "\xEF\xBB\xBF", 3))
        l += 3;
    if (memchr(l, INI_MORE, strlen(l))) {
        sw_ini_fail(ini, "a control character (0x1f) in the line");
        stop(ini);
        return NULL;
    }
    l = sw_trim(l);
    ini->text = l;
    return l;
}

static char *reader(char *str, int num, void *stream)
{
    sw_ini *ini = stream;
    ini->rest = NULL;
    if (ini->failed)
        return NULL;
    char *l = next_line(ini);
    if (!l)
        return NULL;
    const char *end = l[0] == '[' ? section_end(l + 1) : NULL;
    if (end) {
        /* a section line: named here, and inih gets an empty section */
        size_t n = (size_t)(end - l - 1);
        if (grow(&ini->section, &ini->seccap, n + 1) != 0) {
            sw_ini_fail(ini, "out of memory");
            stop(ini);
            return NULL;
        }
        memcpy(ini->section, l + 1, n);
        ini->section[n] = '\0';
        char *tail = sw_trim((char *)end + 1);
        if (ini->on_section && ini->on_section(ini, ini->section, tail) != 0) {
            stop(ini);
            return NULL;
        }
        snprintf(str, (size_t)num, "[]");
        return str;
    }
    size_t len = strlen(l);
    if (len < (size_t)num - 1) {
        memcpy(str, l, len + 1);
        return str;
    }
    size_t k = (size_t)num - 2;     /* the part, the marker and the NUL fill str */
    memcpy(str, l, k);
    str[k] = INI_MORE;
    str[k + 1] = '\0';
    ini->rest = l + k;
    ini->rest_after_space = isspace((unsigned char)l[k - 1]) != 0;
    return str;
}

/* The whole value of the current line: inih's value, and when the line was
 * long the rest of it, cut at an inline comment (';' after a blank, as
 * inih does) and trimmed. *owned is what to free (NULL when nothing). */
static const char *full_value(sw_ini *ini, const char *value, char **owned)
{
    *owned = NULL;
    size_t n = strlen(value);
    if (!ini->rest || n == 0 || value[n - 1] != INI_MORE)
        return value;       /* short, or inih cut the part at a comment */
    const char *t = ini->rest;
    size_t m = 0;
    for (int sp = ini->rest_after_space; t[m] && !(sp && t[m] == ';'); m++)
        sp = isspace((unsigned char)t[m]) != 0;
    char *s = malloc(n + m);
    if (!s)
        return NULL;
    memcpy(s, value, n - 1);
    memcpy(s + n - 1, t, m);
    s[n - 1 + m] = '\0';
    char *v = sw_trim(s);
    memmove(s, v, strlen(v) + 1);
    *owned = s;
    return s;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    (void)section;      /* inih's copy: cut at 50 characters, and always "" here */
    sw_ini *ini = user;
    if (ini->failed)
        return 1;
    char *owned;
    const char *v = full_value(ini, value, &owned);
    if (!v) {
        sw_ini_fail(ini, "out of memory");
        stop(ini);
        return 1;
    }
    if (ini->on_key(ini, ini->section ? ini->section : "", name, v) != 0)
        stop(ini);
    free(owned);
    return 1;   /* a callback's failure is ours to report, not a syntax error */
}

/* The syntax error inih found on line `line`. */
static int syntax_error(sw_ini *ini, int line)
{
    const char *s = ini->src;
    for (int i = 1; i < line && *s; i++) {
        const char *nl = strchr(s, '\n');
        s = nl ? nl + 1 : s + strlen(s);
    }
    size_t n = strcspn(s, "\n");
    char text[96];
    if (line == 1 && !strncmp(s, "\xEF\xBB\xBF", 3))
        s += 3, n -= n >= 3 ? 3 : n;
    while (n > 0 && isspace((unsigned char)*s))
        s++, n--;
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        n--;
    if (n < sizeof text - 4)
        snprintf(text, sizeof text, "%.*s", (int)n, s);
    else
        snprintf(text, sizeof text, "%.*s...", (int)sizeof text - 4 - 1, s);
    ini->line = line;
    return sw_ini_fail(ini, "'%s': expected %s (syntax error)", text, s[0] == '[' ? "[section]" : "key = value");
}

int sw_ini_parse(sw_ini *ini, const char *text)
{
    ini->src = text;
    ini->pos = 0;
    ini->line = 0;
    ini->text = "";
    ini->failed = 0;
    ini->rest = NULL;
    ini->buf = ini->section = NULL;
    ini->bufcap = ini->seccap = 0;
    if (grow(&ini->section, &ini->seccap, 1) != 0)
        return sw_ini_fail(ini, "out of memory");
    ini->section[0] = '\0';
    int rc = ini_parse_stream(reader, ini, handler, ini);
    free(ini->buf);
    free(ini->section);
    ini->buf = ini->section = NULL;
    ini->text = "";
    if (rc > 0 && (!ini->failed || rc < ini->failed))
        return syntax_error(ini, rc);
    if (ini->failed)
        return -1;
    if (rc < 0)     /* inih's own allocation (not in a stack build) */
        return sw_ini_fail(ini, "out of memory (inih: %d)", rc);
    return 0;
}

int sw_ini_parse_file(sw_ini *ini, const char *what, size_t max)
{
    char *text;
    if (sw_read_text(ini->path, what, max, &text, NULL, ini->err) != 0)
        return -1;
    int rc = sw_ini_parse(ini, text);
    free(text);
    return rc;
}
