/*
 * fuzz_common — what the fuzz targets share (tests/fuzz/fuzz_*.c).
 *
 * Each target is a libFuzzer entry point, LLVMFuzzerTestOneInput, that hands
 * its input to the library function the command calls (the parser itself,
 * in this process: no subprocess). Parsers that take text get it from
 * memory; loaders that take a path get a file in a private folder of the
 * process on tmpfs (/dev/shm when present, else $TMPDIR), rewritten for every
 * input. Sizes are bounded (FUZZ_MAX_INPUT) so a target cannot allocate the
 * machine away, and a parse that succeeds is checked for the invariants its
 * header promises: a "success" into a bad object is a finding, reported by
 * FUZZ_REQUIRE as an abort (libFuzzer then keeps the input).
 *
 * Built two ways (Makefile): with clang -fsanitize=fuzzer,address,undefined
 * (`make fuzz-smoke`, `make fuzz TARGET=name`), and with any compiler
 * against driver.c, a main() that runs every file of the target's
 * corpus once (tests/fuzz/corpus/NAME), which `make test` runs.
 */
#ifndef FUZZ_COMMON_H
#define FUZZ_COMMON_H

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define FUZZ_MAX_INPUT (1u << 20)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

#define FUZZ_REQUIRE(cond, ...)                                                   \
    do {                                                                          \
        if (!(cond)) {                                                            \
            fprintf(stderr, "fuzz invariant broken at %s:%d: %s: ", __FILE__,     \
                    __LINE__, #cond);                                             \
            fprintf(stderr, __VA_ARGS__);                                         \
            fputc('\n', stderr);                                                  \
            abort();                                                              \
        }                                                                         \
    } while (0)

#include <ftw.h>

static char fuzz_dir_path[256];

static inline int fuzz_rm_one(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(p);
}

static inline void fuzz_dir_remove(void)
{
    nftw(fuzz_dir_path, fuzz_rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

/* The process's private folder on tmpfs, created on first use and removed
 * (with the files the target wrote there) when the process exits. */
static inline const char *fuzz_dir(void)
{
    char *dir = fuzz_dir_path;
    if (!dir[0]) {
        const char *base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
        snprintf(dir, sizeof fuzz_dir_path, "%s/shearbench-fuzz-%d", base, (int)getpid());
        if (mkdir(dir, 0700) != 0 && errno != EEXIST) {
            perror(dir);
            abort();
        }
        atexit(fuzz_dir_remove);
    }
    return dir;
}

/* dir/name with the given bytes (the file is replaced). */
static inline const char *fuzz_file(const char *name, const void *data, size_t n)
{
    static char path[4][512];
    static int k;
    char *p = path[k++ & 3];
    snprintf(p, sizeof path[0], "%s/%s", fuzz_dir(), name);
    FILE *f = fopen(p, "wb");
    if (!f || (n && fwrite(data, 1, n, f) != n) || fclose(f) != 0) {
        perror(p);
        abort();
    }
    return p;
}

/* A NUL-terminated copy of the input (caller frees). */
static inline char *fuzz_text(const uint8_t *data, size_t size)
{
    char *s = malloc(size + 1);
    if (!s)
        abort();
    memcpy(s, data, size);
    s[size] = '\0';
    return s;
}

/* Splits the input at its first "\n--8<--\n" into two parts (a header and
 * a data file, say): returns the first part's length; the second is
 * [*b, *b + *nb), empty without the mark. */
static inline size_t fuzz_split(const uint8_t *data, size_t size, const uint8_t **b, size_t *nb)
{
    static const char mark[] = "\n--8<--\n";
    const size_t m = sizeof mark - 1;
    for (size_t i = 0; i + m <= size; i++)
        if (!memcmp(data + i, mark, m)) {
            *b = data + i + m;
            *nb = size - i - m;
            return i + 1;               /* the header keeps its newline */
        }
    *b = data + size;
    *nb = 0;
    return size;
}

#endif
