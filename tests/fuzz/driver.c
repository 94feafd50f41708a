/* A main() for the fuzz targets where libFuzzer is not linked in (any
 * compiler; `make test`): every file given, or of every folder given, goes
 * through LLVMFuzzerTestOneInput once. Without arguments the target runs its
 * own corpus, tests/fuzz/corpus/NAME (NAME: the program's name without
 * "fuzz_"), from the repository root. Prints the closing line tests/run.sh
 * reads, counting the corpus run as one test: "suite fuzz_NAME: 1 tests, 0
 * failed" (a finding aborts instead), after a line with the number of files. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz_common.h"

#pragma weak LLVMFuzzerInitialize

static int one(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        perror(path);
        return -1;
    }
    uint8_t *buf = malloc(FUZZ_MAX_INPUT + 1);
    size_t n = buf ? fread(buf, 1, FUZZ_MAX_INPUT + 1, f) : 0;
    fclose(f);
    if (!buf)
        return -1;
    LLVMFuzzerTestOneInput(buf, n);
    free(buf);
    return 0;
}

static int cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int run_dir(const char *dir, int *count)
{
    DIR *d = opendir(dir);
    if (!d) {
        perror(dir);
        return -1;
    }
    char **names = NULL;
    size_t n = 0;
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        if (de->d_name[0] == '.')
            continue;
        names = realloc(names, (n + 1) * sizeof *names);
        if (!names || !(names[n] = strdup(de->d_name)))
            return -1;
        n++;
    }
    closedir(d);
    qsort(names, n, sizeof *names, cmp);
    int rc = 0;
    for (size_t i = 0; i < n; i++) {
        char p[4096];
        snprintf(p, sizeof p, "%s/%s", dir, names[i]);
        struct stat sb;
        if (stat(p, &sb) == 0 && S_ISREG(sb.st_mode)) {
            if (one(p) != 0)
                rc = -1;
            (*count)++;
        }
        free(names[i]);
    }
    free(names);
    return rc;
}

int main(int argc, char **argv)
{
    if (LLVMFuzzerInitialize)
        LLVMFuzzerInitialize(&argc, &argv);
    const char *prog = strrchr(argv[0], '/') ? strrchr(argv[0], '/') + 1 : argv[0];
    const char *name = !strncmp(prog, "fuzz_", 5) ? prog + 5 : prog;
    int count = 0, rc = 0;
    if (argc < 2) {
        char dir[512];
        snprintf(dir, sizeof dir, "tests/fuzz/corpus/%s", name);
        rc = run_dir(dir, &count);
        if (count == 0) {
            fprintf(stderr, "%s: no corpus files in %s\n", prog, dir);
            rc = -1;
        }
    }
    for (int i = 1; i < argc; i++) {
        struct stat sb;
        if (stat(argv[i], &sb) == 0 && S_ISDIR(sb.st_mode))
            rc |= run_dir(argv[i], &count);
        else {
            rc |= one(argv[i]);
            count++;
        }
    }
    printf("fuzz_%s: %d corpus file%s, each through LLVMFuzzerTestOneInput once\n", name, count, count == 1 ? "" : "s");
    printf("suite fuzz_%s: 1 tests, %d failed\n", name, rc ? 1 : 0);
    return rc ? 1 : 0;
}
