/* Small file helpers shared by the test programs (temp trees, whole files). */
#ifndef SW_TEST_FS_H
#define SW_TEST_FS_H

#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "sw_test.h"

static inline int sw_test_rm_one(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(p);
}

/* rm -r: a test's temporary tree. */
static inline void rm_rf(const char *dir)
{
    nftw(dir, sw_test_rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

/* A whole file as a NUL-terminated string (the test fails if unreadable). */
static inline char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot open '%s'", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    assert_non_null(s);
    assert_int_equal(fread(s, 1, (size_t)n, f), (size_t)n);
    s[n] = '\0';
    fclose(f);
    return s;
}

/* Occurrences of needle in hay, not overlapping. */
static inline int count(const char *hay, const char *needle)
{
    int n = 0;
    for (const char *p = hay; (p = strstr(p, needle)); p += strlen(needle))
        n++;
    return n;
}

#endif
