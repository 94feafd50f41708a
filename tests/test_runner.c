/* tests/run.sh itself, on made-up test programs (shell scripts printing
 * what cmocka and SW_TEST_MAIN print): skips counted apart and listed with
 * their reasons, per-program lines, the closing summary, the timeout, the
 * private HOME / XDG folders, and a program that writes into the user's
 * configuration folder failing the suite. The "user" is a made-up HOME, so
 * the real one is never at stake. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sw_test.h"
#include "sw_test_fs.h"
#include "sw_util.h"

static void put_script(const char *path, const char *body)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "#!/bin/sh\n%s", body);
    fclose(f);
    assert_int_equal(chmod(path, 0755), 0);
}

/* tests/run.sh with HOME = dir/home (and no XDG variables), programs given;
 * output in *out, exit status returned. */
static int run_suite(const char *dir, const char *progs, const char *extra_env, char **out)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "env -u XDG_CONFIG_HOME -u XDG_CACHE_HOME HOME='%s/home' %s tests/run.sh %s 2>&1",
             dir, extra_env, progs);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    size_t cap = 1 << 16, n = 0, got;
    char *buf = malloc(cap);
    assert_non_null(buf);
    while ((got = fread(buf + n, 1, cap - n - 1, p)) > 0)
        n += got;
    buf[n] = '\0';
    int st = pclose(p);
    *out = buf;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

static void setup_dir(char *dir)
{
    assert_non_null(mkdtemp(dir));
    char p[600];
    snprintf(p, sizeof p, "%s/home/.config/shearbench", dir);
    assert_int_equal(sw_mkdir_p(p, NULL), 0);
    snprintf(p, sizeof p, "%s/home/.cache", dir);
    assert_int_equal(sw_mkdir_p(p, NULL), 0);
}

static void counts_skips_with_reasons(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-runner-XXXXXX";
    setup_dir(dir);
    char ok[600], bare[600], progs[1300];
    snprintf(ok, sizeof ok, "%s/fake_ok", dir);
    snprintf(bare, sizeof bare, "%s/fake_bare", dir);
    /* three tests: one passes, one skips with a reason; the environment is
     * the program's own */
    put_script(ok, "case \"$HOME\" in */fake_ok) ;; *) echo \"suite fake: 3 tests, 1 failed\"; exit 1 ;; esac\n"
                   "case \"$XDG_CONFIG_HOME\" in \"$HOME\"/*) ;; *) echo \"suite fake: 3 tests, 1 failed\"; exit 1 ;; esac\n"
                   "echo '[ RUN      ] t_pass'; echo '[       OK ] t_pass'\n"
                   "echo '[ RUN      ] t_skip'; echo 'sw-skip t_skip: no such device here'\n"
                   "echo '[  SKIPPED ] t_skip'\n"
                   "echo '[ RUN      ] t_pass2'; echo '[       OK ] t_pass2'\n"
                   "echo '[  PASSED  ] 2 test(s).'; echo '[  SKIPPED ] 1 test(s), listed below:'\n"
                   "echo '[  SKIPPED ] t_skip'\n"
                   "echo 'suite fake: 3 tests, 0 failed'\n");
    put_script(bare, "echo '[ RUN      ] t_bare'; echo '[  SKIPPED ] t_bare'\n"
                     "echo 'suite bare: 1 tests, 0 failed'\n");
    snprintf(progs, sizeof progs, "'%s' '%s'", ok, bare);
    char *out;
    int rc = run_suite(dir, progs, "", &out);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "tests: 2 passed, 0 failed, 2 skipped\n"));
    assert_non_null(strstr(out, "  skipped: fake_ok t_skip: no such device here\n"));
    assert_non_null(strstr(out, "  skipped: fake_bare t_bare: no reason given\n"));
    assert_non_null(strstr(out, "  fake_ok: 2 passed, 0 failed, 1 skipped, "));
    assert_non_null(strstr(out, "all test programs: "));
    free(out);
    rm_rf(dir);
}

static void writing_the_user_config_fails(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-runner-XXXXXX";
    setup_dir(dir);
    char bad[600], body[1400];
    snprintf(bad, sizeof bad, "%s/fake_writer", dir);
    /* the absolute path of the "user's" folder, not $HOME (which is the
     * program's own): what a test that hard-codes ~ would do */
    snprintf(body, sizeof body,
             "echo '{}' > '%s/home/.config/shearbench/calib-host.json'\n"
             "echo '[ RUN      ] t'; echo '[       OK ] t'; echo 'suite writer: 1 tests, 0 failed'\n", dir);
    put_script(bad, body);
    char progs[700], *out, p[700];
    snprintf(progs, sizeof progs, "'%s'", bad);
    snprintf(p, sizeof p, "%s/home/.config/shearbench/calib-host.json", dir);
    /* as root: in a mount namespace (the file never reaches the folder);
     * SW_TEST_NO_NAMESPACE=1: the before/after comparison */
    for (int mode = 0; mode < 2; mode++) {
        int rc = run_suite(dir, progs, mode ? "SW_TEST_NO_NAMESPACE=1" : "", &out);
        assert_int_not_equal(rc, 0);
        assert_non_null(strstr(out, "FAILED: fake_writer wrote into the user's folders"));
        assert_non_null(strstr(out, "calib-host.json"));
        assert_non_null(strstr(out, "tests: 1 passed, 1 failed, 0 skipped\n"));
        free(out);
        if (geteuid() == 0 && mode == 0)
            assert_int_not_equal(access(p, F_OK), 0);
        unlink(p);
    }
    rm_rf(dir);
}

static void timeout_per_program(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-runner-XXXXXX";
    setup_dir(dir);
    char slow[600], progs[700], *out;
    snprintf(slow, sizeof slow, "%s/fake_slow", dir);
    put_script(slow, "sleep 30\necho 'suite slow: 1 tests, 0 failed'\n");
    snprintf(progs, sizeof progs, "'%s'", slow);
    int rc = run_suite(dir, progs, "SW_TEST_TIMEOUT=1", &out);
    assert_int_not_equal(rc, 0);
    assert_non_null(strstr(out, "FAILED: fake_slow timed out after 1 s"));
    assert_non_null(strstr(out, "tests: 0 passed, 1 failed, 0 skipped\n"));
    free(out);
    rm_rf(dir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(counts_skips_with_reasons),
    cmocka_unit_test(writing_the_user_config_fails),
    cmocka_unit_test(timeout_per_program),
};

SW_TEST_MAIN("runner", tests)
