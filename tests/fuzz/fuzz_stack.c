/* 2D slice stacks through OpenImageIO (sw_load_stack). By the input's first
 * byte (mod 4):
 *   0, 1, 2  the rest is one slice file, written twice (s000, s001) as PGM,
 *            PNG or TIFF; the loader reads the pattern s%03d.EXT;
 *   3        the rest is the stack spec itself (a printf pattern or a folder
 *            name, at most SPEC_MAX bytes: past PATH_MAX, so the loader's
 *            path-length limits are inputs too), relative to a folder
 *            holding the valid PGM slices p000 p001 p003 (a gap at 2), the
 *            folder d (two slices), the empty folder e and the folder m (a
 *            2x2 and a 3x2 slice). */
#include <sys/stat.h>

#include "fuzz_volume.h"

#define SPEC_MAX 4400

static void slices(void)
{
    static int done;
    if (done)
        return;
    done = 1;
    static const unsigned char pgm[] = "P5 2 2 255\n\x01\x02\x03\x04";
    char p[600];
    fuzz_file("p000.pgm", pgm, sizeof pgm - 1);
    fuzz_file("p001.pgm", pgm, sizeof pgm - 1);
    fuzz_file("p003.pgm", pgm, sizeof pgm - 1);
    snprintf(p, sizeof p, "%s/d", fuzz_dir());
    mkdir(p, 0700);
    fuzz_file("d/a.pgm", pgm, sizeof pgm - 1);
    fuzz_file("d/b.pgm", pgm, sizeof pgm - 1);
    snprintf(p, sizeof p, "%s/e", fuzz_dir());
    mkdir(p, 0700);
    static const unsigned char wide[] = "P5 3 2 255\n\x01\x02\x03\x04\x05\x06";
    snprintf(p, sizeof p, "%s/m", fuzz_dir());
    mkdir(p, 0700);
    fuzz_file("m/a.pgm", pgm, sizeof pgm - 1);
    fuzz_file("m/b.pgm", wide, sizeof wide - 1);
}

static void load(const char *spec, int want_slices);

/* OpenImageIO loads its plugins on first use: once here, so no input's time
 * (and timeout) includes it. */
int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    slices();
    char spec[600];
    snprintf(spec, sizeof spec, "%s/d", fuzz_dir());
    load(spec, 2);
    return 0;
}

static void load(const char *spec, int want_slices)
{
    sw_volume v;
    sw_error err = { { 0 }, 0 };
    if (sw_load_stack(spec, &v, &err) == 0) {
        fuzz_check_volume(&v, "stack");
        FUZZ_REQUIRE(want_slices < 0 || v.dim[2] == want_slices, "stack: %d slices from %d files", v.dim[2],
                     want_slices);
        sw_volume_free(&v);
    } else {
        FUZZ_REQUIRE(err.msg[0], "stack: failed without a message");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > FUZZ_MAX_INPUT)
        return 0;
    static const char *const ext[3] = { "pgm", "png", "tif" };
    char name[32], spec[SPEC_MAX + 512];
    if (data[0] % 4 == 3) {
        slices();
        if (size - 1 > SPEC_MAX || memchr(data + 1, 0, size - 1))
            return 0;
        snprintf(spec, sizeof spec, "%s/%.*s", fuzz_dir(), (int)(size - 1), (const char *)data + 1);
        load(spec, -1);
        return 0;
    }
    const char *e = ext[data[0] % 4];
    for (int k = 0; k < 3; k++)
        for (int i = 0; i < 2; i++) {
            snprintf(name, sizeof name, "s%03d.%s", i, ext[k]);
            char p[600];
            snprintf(p, sizeof p, "%s/%s", fuzz_dir(), name);
            unlink(p);
        }
    for (int i = 0; i < 2; i++) {
        snprintf(name, sizeof name, "s%03d.%s", i, e);
        fuzz_file(name, data + 1, size - 1);
    }
    snprintf(spec, sizeof spec, "%s/s%%03d.%s", fuzz_dir(), e);
    load(spec, 2);
    return 0;
}
