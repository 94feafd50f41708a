/*
 * Test helpers shared by tests/test_*.c. Each test file is its own cmocka
 * program; tests/run.sh runs them all and prints the closing line
 * "tests: N passed, N failed".
 */
#ifndef SW_TEST_H
#define SW_TEST_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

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
