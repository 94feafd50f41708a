#include "sw_text.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int sw_read_file(const char *path, const char *what, size_t max, char **data, size_t *len, sw_error *err)
{
    *data = NULL;
    if (len)
        *len = 0;
    FILE *f = fopen(path, "rb");
    if (!f) {
        int e = errno;
        if (e == ENOENT || e == ENOTDIR)
            sw_error_usage(err, "cannot open %s '%s': %s", what, path, strerror(e));
        else
            sw_error_set(err, "cannot open %s '%s': %s", what, path, strerror(e));
        errno = e;
        return -1;
    }
    char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n + 4096 + 1 > cap) {
            size_t nc = cap ? 2 * cap : 8192;
            if (nc > max + 2)
                nc = max + 2;    /* room for max + 1 bytes and the NUL */
            char *nb = realloc(buf, nc);
            if (!nb) {
                fclose(f);
                free(buf);
                return sw_error_set(err, "%s '%s': out of memory", what, path);
            }
            buf = nb;
            cap = nc;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (n > max) {
            fclose(f);
            free(buf);
            return sw_error_usage(err, "%s '%s': larger than %zu bytes", what, path, max);
        }
        if (got == 0)
            break;
    }
    int bad = ferror(f) ? errno : 0;
    fclose(f);
    if (bad || !buf) {
        free(buf);
        return sw_error_set(err, "cannot read %s '%s': %s", what, path, strerror(bad ? bad : EIO));
    }
    buf[n] = '\0';
    *data = buf;
    if (len)
        *len = n;
    return 0;
}

int sw_read_text(const char *path, const char *what, size_t max, char **text, size_t *len, sw_error *err)
{
    size_t n;
    if (sw_read_file(path, what, max, text, &n, err) != 0)
        return -1;
    if (memchr(*text, '\0', n)) {
        free(*text);
        *text = NULL;
        return sw_error_usage(err, "%s '%s': binary data (NUL byte)", what, path);
    }
    if (len)
        *len = n;
    return 0;
}

char *sw_trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
    return s;
}
