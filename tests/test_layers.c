/* `make check-layers` (tests/check-layers.sh) on the tree and on temporary
 * copies of it: the tree passes; an include up the layer order, a header
 * name in two layers, an include of no file and a source in a folder that
 * is no layer each fail, naming the file and line. The layer order is the
 * Makefile's (make print-layers). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sw_test.h"
#include "sw_util.h"

static char layers[1024];

/* Runs cmd (stderr too); output in *out (caller frees), exit status back. */
static int run(const char *cmd, char **out)
{
    char full[8192];
    snprintf(full, sizeof full, "%s 2>&1", cmd);
    FILE *p = popen(full, "r");
    assert_non_null(p);
    size_t cap = 1 << 16, n = 0, got;
    char *buf = malloc(cap);
    assert_non_null(buf);
    while (n < cap - 1 && (got = fread(buf + n, 1, cap - n - 1, p)) > 0)
        n += got;
    buf[n] = '\0';
    int st = pclose(p);
    *out = buf;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

static int setup(void **state)
{
    (void)state;
    char *out;
    if (run("make -s --no-print-directory print-layers", &out) != 0) {
        fprintf(stderr, "make print-layers: %s\n", out);
        free(out);
        return -1;
    }
    out[strcspn(out, "\n")] = '\0';
    snprintf(layers, sizeof layers, "%s", out);
    free(out);
    return layers[0] ? 0 : -1;
}

/* A copy of the layer folders' top-level folders in a new temporary folder. */
static void copy_tree(char *dir)
{
    assert_non_null(mkdtemp(dir));
    char cmd[2048], *out;
    snprintf(cmd, sizeof cmd, "tops=$(for l in %s; do echo ${l%%%%/*}; done | sort -u); cp -r $tops '%s'/",
             layers, dir);
    int rc = run(cmd, &out);
    if (rc != 0)
        fail_msg("copy: %s", out);
    free(out);
}

static int check(const char *root, char **out)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "tests/check-layers.sh %s%s%s %s", root ? "--root '" : "", root ? root : "",
             root ? "'" : "", layers);
    return run(cmd, out);
}

static void append(const char *dir, const char *file, const char *text)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, file);
    FILE *f = fopen(p, "a");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* Lines in a file: the line an appended include lands on. */
static int lines_of(const char *dir, const char *file)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, file);
    FILE *f = fopen(p, "r");
    assert_non_null(f);
    int n = 0, c;
    while ((c = fgetc(f)) != EOF)
        n += c == '\n';
    fclose(f);
    return n;
}

static void remove_tree(const char *dir)
{
    char cmd[1100], *out;
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    run(cmd, &out);
    free(out);
}

static void the_tree_passes(void **state)
{
    (void)state;
    char *out;
    int rc = check(NULL, &out);
    if (rc != 0)
        fail_msg("check-layers on the tree (%d): %s", rc, out);
    assert_non_null(strstr(out, "every one down the order kernels/base < kernels"));
    free(out);
}

static void an_include_up_the_order_fails(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-layers-XXXXXX";
    copy_tree(dir);
    char *out;
    int rc = check(dir, &out);
    if (rc != 0)
        fail_msg("the untouched copy fails (%d): %s", rc, out);
    free(out);
    /* the renderer reaching up into the matrix runner */
    int line = lines_of(dir, "kernels/sw_view.h") + 1;
    append(dir, "kernels/sw_view.h", "#include \"sw_matrix.h\"\n");
    rc = check(dir, &out);
    assert_int_equal(rc, 1);
    char want[256];
    snprintf(want, sizeof want, "kernels/sw_view.h:%d: includes 'sw_matrix.h' of harness, a layer above kernels",
             line);
    if (!strstr(out, want))
        fail_msg("want '%s' in: %s", want, out);
    free(out);
    remove_tree(dir);
}

static void base_reaching_into_kernels_fails(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-layers-XXXXXX";
    copy_tree(dir);
    append(dir, "kernels/base/sw_util.c", "#include \"sw_render.h\"\n");
    char *out;
    assert_int_equal(check(dir, &out), 1);
    if (!strstr(out, "kernels/base/sw_util.c:") || !strstr(out, "'sw_render.h' of kernels, a layer above kernels/base"))
        fail_msg("%s", out);
    free(out);
    remove_tree(dir);
}

static void other_faults_fail(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-layers-XXXXXX";
    copy_tree(dir);
    char p[1024], *out;
    /* a header name in two layers, an include of nothing, a source in a
     * folder that is no layer */
    snprintf(p, sizeof p, "cp '%s/kernels/sw_view.h' '%s/reports/sw_view.h' && mkdir '%s/machines/extra' && "
             "echo 'int x;' > '%s/machines/extra/x.c'", dir, dir, dir, dir);
    assert_int_equal(run(p, &out), 0);
    free(out);
    append(dir, "datasets/sw_gen.c", "#include \"no_such_header.h\"\n");
    assert_int_equal(check(dir, &out), 1);
    if (!strstr(out, "header name 'sw_view.h' is in two layers: kernels and reports") ||
        !strstr(out, "datasets/sw_gen.c:") || !strstr(out, "'no_such_header.h': no header of that name") ||
        !strstr(out, "machines/extra/x.c: in folder 'machines/extra', which is no layer"))
        fail_msg("%s", out);
    free(out);
    remove_tree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_tree_passes),
        cmocka_unit_test(an_include_up_the_order_fails),
        cmocka_unit_test(base_reaching_into_kernels_fails),
        cmocka_unit_test(other_faults_fail),
    };
    int failed = cmocka_run_group_tests_name("layers", tests, setup, NULL);
    printf("suite layers: %zu tests, %d failed\n", sizeof tests / sizeof tests[0], failed);
    return failed ? 1 : 0;
}
