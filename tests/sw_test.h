/*
 * Test helpers shared by tests/test_*.c. Each test file is its own cmocka
 * program; tests/run.sh runs them all (each in its own HOME and XDG
 * folders, under a timeout) and prints the closing line
 * "tests: N passed, N failed, N skipped".
 *
 * A test that cannot run here skips with SW_SKIP("reason", ...): the reason
 * is printed ("sw-skip TEST: reason") for run.sh, which lists every skip
 * with it and counts skips apart from passes.
 */
#ifndef SW_TEST_H
#define SW_TEST_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

#define SW_SKIP(...)                                                           \
    do {                                                                       \
        printf("sw-skip %s: ", __func__);                                      \
        printf(__VA_ARGS__);                                                   \
        printf("\n");                                                          \
        fflush(stdout);                                                        \
        skip();                                                                \
    } while (0)

/* Runs a cmocka group and prints "suite NAME: N tests, F failed" for run.sh. */
#define SW_TEST_MAIN(name, tests)                                              \
    int main(void)                                                             \
    {                                                                          \
        int failed = cmocka_run_group_tests_name(name, tests, NULL, NULL);     \
        printf("suite %s: %zu tests, %d failed\n", name,                       \
               sizeof(tests) / sizeof((tests)[0]), failed);                    \
        return failed ? 1 : 0;                                                 \
    }

#endif
