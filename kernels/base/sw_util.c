#include "sw_util.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

static int error_vset(sw_error *err, int usage, const char *fmt, va_list ap)
{
    if (err) {
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        err->usage = usage;
    }
    return -1;
}

int sw_error_set(sw_error *err, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    error_vset(err, 0, fmt, ap);
    va_end(ap);
    return -1;
}

int sw_error_usage(sw_error *err, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    error_vset(err, 1, fmt, ap);
    va_end(ap);
    return -1;
}

int sw_error_prefix(sw_error *err, const char *fmt, ...)
{
    if (!err)
        return -1;
    char prefix[SW_ERROR_MAX / 2], old[SW_ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    memcpy(old, err->msg, sizeof old);
    int n = snprintf(err->msg, sizeof err->msg, "%s: ", prefix);
    if (n > 0 && (size_t)n < sizeof err->msg)
        snprintf(err->msg + n, sizeof err->msg - (size_t)n, "%.*s", (int)(sizeof err->msg - (size_t)n - 1), old);
    return -1;
}

void *sw_malloc(size_t n, size_t size, sw_error *err)
{
    size_t bytes;
    if (size && n > SIZE_MAX / size)
        return sw_error_set(err, "allocation of %zu x %zu bytes overflows", n, size), NULL;
    bytes = n * size;
    if (bytes == 0)
        bytes = 1;
    bytes = (bytes + 63) & ~(size_t)63;
    void *p = aligned_alloc(64, bytes);
    if (!p)
        sw_error_set(err, "out of memory allocating %zu bytes", bytes);
    return p;
}

void *sw_calloc(size_t n, size_t size, sw_error *err)
{
    void *p = sw_malloc(n, size, err);
    if (p)
        memset(p, 0, (n * size) != 0 ? n * size : 1);
    return p;
}

void sw_free(void *p) { free(p); }

int sw_mul_overflow3(size_t a, size_t b, size_t c, size_t *out)
{
    size_t ab;
    if (__builtin_mul_overflow(a, b, &ab) || __builtin_mul_overflow(ab, c, out))
        return -1;
    return 0;
}

uint64_t sw_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

uint64_t sw_fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

int sw_write_file_atomicv(const char *path, const struct iovec *parts, int nparts, sw_error *err)
{
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp)
        return sw_error_set(err, "path too long: '%s'", path);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        return sw_error_set(err, "cannot create '%s': %s", tmp, strerror(errno));
    int e = 0;
    for (int i = 0; i < nparts && !e; i++) {
        const char *p = parts[i].iov_base;
        size_t left = parts[i].iov_len;
        while (left > 0) {
            ssize_t w = write(fd, p, SW_MIN(left, (size_t)1 << 30));
            if (w < 0 && errno == EINTR)
                continue;
            if (w < 0) {
                e = errno;
                break;
            }
            p += w;
            left -= (size_t)w;
        }
    }
    if (!e && fsync(fd) != 0)
        e = errno;
    if (close(fd) != 0 && !e)
        e = errno;
    if (e) {
        unlink(tmp);
        return sw_error_set(err, "cannot write '%s': %s", path, strerror(e));
    }
    if (rename(tmp, path) != 0) {
        e = errno;
        unlink(tmp);
        return sw_error_set(err, "cannot rename '%s' to '%s': %s", tmp, path, strerror(e));
    }
    return 0;
}

int sw_write_file_atomic(const char *path, const void *data, size_t n, sw_error *err)
{
    struct iovec one = { .iov_base = (void *)data, .iov_len = n };
    return sw_write_file_atomicv(path, &one, 1, err);
}

int sw_mkdir_p(const char *path, sw_error *err)
{
    char buf[4096];
    size_t len = strlen(path);
    if (len == 0 || len >= sizeof buf)
        return sw_error_set(err, "bad directory path '%s'", path);
    memcpy(buf, path, len + 1);
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0755) != 0 && errno != EEXIST)
            return sw_error_set(err, "cannot create directory '%s': %s", buf, strerror(errno));
        *p = '/';
    }
    if (mkdir(buf, 0755) != 0 && errno != EEXIST)
        return sw_error_set(err, "cannot create directory '%s': %s", buf, strerror(errno));
    return 0;
}

static int xdg_dir(char *out, size_t n, const char *var, const char *fallback, sw_error *err)
{
    const char *base = getenv(var);
    const char *home = getenv("HOME");
    int w;
    if (base && base[0] == '/')
        w = snprintf(out, n, "%s/shearbench", base);
    else if (home && home[0])
        w = snprintf(out, n, "%s/%s/shearbench", home, fallback);
    else
        w = snprintf(out, n, "/tmp/shearbench-%ld/%s", (long)getuid(), fallback);
    if (w < 0 || (size_t)w >= n)
        return sw_error_set(err, "%s path too long", var);
    return sw_mkdir_p(out, err);
}

int sw_cache_dir(char *out, size_t n, sw_error *err)
{
    return xdg_dir(out, n, "XDG_CACHE_HOME", ".cache", err);
}

int sw_config_dir(char *out, size_t n, sw_error *err)
{
    return xdg_dir(out, n, "XDG_CONFIG_HOME", ".config", err);
}
