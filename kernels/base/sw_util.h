/*
 * sw_util — small shared pieces: error reports, checked allocation, clocks.
 *
 * Errors: library code never prints or exits. A function that can fail takes
 * an `sw_error *` (may be NULL), fills it with a message that names the
 * subject (file, field, option) and the reason, and returns -1 (or NULL).
 * Only the command layer (harness/commands/) turns an error into a message on
 * stderr and an exit status (0 ok, 1 failure, 2 bad usage).
 */
#ifndef SW_UTIL_H
#define SW_UTIL_H

#include <stddef.h>
#include <stdint.h>

#define SW_ERROR_MAX 1024

typedef struct sw_error {
    char msg[SW_ERROR_MAX];
    int  usage;             /* 1: caused by bad usage (exit 2), 0: failure */
} sw_error;

/* Formats the message into err (when non-NULL); always returns -1. */
int sw_error_set(sw_error *err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
/* Like sw_error_set but marks the error as a usage error (exit status 2). */
int sw_error_usage(sw_error *err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
/* Prepends "prefix: " to an existing message. Returns -1. */
int sw_error_prefix(sw_error *err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* Allocation that reports failure through err; sizes are checked for
 * overflow (n * size). Memory is 64-byte aligned and zeroed for calloc. */
void *sw_malloc(size_t n, size_t size, sw_error *err);
void *sw_calloc(size_t n, size_t size, sw_error *err);
void  sw_free(void *p);

/* Multiplies a * b * c into *out; -1 when it overflows size_t. */
int sw_mul_overflow3(size_t a, size_t b, size_t c, size_t *out);

/* Monotonic clock in nanoseconds. */
uint64_t sw_now_ns(void);

/* FNV-1a 64-bit over a byte range, chainable through `h` (start with
 * SW_FNV_INIT). Used for dataset and image checksums. */
#define SW_FNV_INIT 0xcbf29ce484222325ULL
uint64_t sw_fnv1a(uint64_t h, const void *data, size_t n);

/* Writes `n` bytes to `path` atomically: a temporary file in the same
 * directory, fsync, rename. On failure nothing is left behind. */
int sw_write_file_atomic(const char *path, const void *data, size_t n, sw_error *err);
struct iovec;   /* <sys/uio.h> */
/* The same for a file made of several buffers, written one after the
 * other (e.g. a header and the data it describes). */
int sw_write_file_atomicv(const char *path, const struct iovec *parts, int nparts, sw_error *err);

/* mkdir -p; 0 or -1 with err. */
int sw_mkdir_p(const char *path, sw_error *err);

/* $XDG_CACHE_HOME/shearbench (or ~/.cache/shearbench), and the config
 * equivalent; created on demand. */
int sw_cache_dir(char *out, size_t n, sw_error *err);
int sw_config_dir(char *out, size_t n, sw_error *err);

#define SW_MIN(a, b) ((a) < (b) ? (a) : (b))
#define SW_MAX(a, b) ((a) > (b) ? (a) : (b))
#define SW_ARRAY_LEN(a) (sizeof(a) / sizeof((a)[0]))

#endif
