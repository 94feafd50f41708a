/* 2D image stacks: which files make the stack, in what order; pixels come
 * through the OpenImageIO shim (sw_stack_oiio.cc). */
#include "sw_dataset.h"
#include "sw_dataset_int.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

typedef struct stack_files {
    char **path;
    size_t n, cap;
} stack_files;

static void files_free(stack_files *f)
{
    for (size_t i = 0; i < f->n; i++)
        free(f->path[i]);
    free(f->path);
    f->path = NULL;
    f->n = f->cap = 0;
}

static int files_add(stack_files *f, const char *p, sw_error *err)
{
    if (f->n == f->cap) {
        size_t nc = f->cap ? f->cap * 2 : 64;
        char **np = realloc(f->path, nc * sizeof *np);
        if (!np)
            return sw_error_set(err, "out of memory listing slices");
        f->path = np;
        f->cap = nc;
    }
    f->path[f->n] = strdup(p);
    if (!f->path[f->n])
        return sw_error_set(err, "out of memory listing slices");
    f->n++;
    return 0;
}

static int is_image_name(const char *name)
{
    static const char *const exts[] = { ".png", ".tif", ".tiff", ".pgm", ".pnm", ".ppm", ".bmp",
                                        ".jpg", ".jpeg", ".exr", ".dpx", ".sgi", ".tga" };
    size_t n = strlen(name);
    if (name[0] == '.')
        return 0;
    for (size_t i = 0; i < SW_ARRAY_LEN(exts); i++) {
        size_t e = strlen(exts[i]);
        if (n > e && !strcasecmp(name + n - e, exts[i]))
            return 1;
    }
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int list_dir(const char *dir, stack_files *f, sw_error *err)
{
    DIR *d = opendir(dir);
    if (!d)
        return sw_error_set(err, "cannot open slice directory '%s': %s", dir, strerror(errno));
    struct dirent *e;
    char p[4096];
    int rc = 0;
    while ((e = readdir(d)) != NULL) {
        if (!is_image_name(e->d_name))
            continue;
        if (snprintf(p, sizeof p, "%s/%s", dir, e->d_name) >= (int)sizeof p) {
            rc = sw_error_set(err, "'%s': slice path too long", dir);
            break;
        }
        if (files_add(f, p, err) != 0) {
            rc = -1;
            break;
        }
    }
    closedir(d);
    if (rc == 0 && f->n == 0)
        rc = sw_error_set(err, "'%s': no image slices in the directory", dir);
    if (rc == 0)
        qsort(f->path, f->n, sizeof *f->path, cmp_str);
    return rc;
}

/* One integer conversion (%d, %03d, %i, %u), no other conversions but %%. */
static int check_pattern(const char *pat, sw_error *err)
{
    int conv = 0;
    for (const char *p = pat; *p; p++) {
        if (*p != '%')
            continue;
        if (p[1] == '%') {
            p++;
            continue;
        }
        p++;
        while (*p == '0' || *p == '-' || *p == '+' || *p == ' ')
            p++;
        while (*p >= '0' && *p <= '9')
            p++;
        if (*p != 'd' && *p != 'i' && *p != 'u')
            return sw_error_usage(err, "slice pattern '%s': only one integer conversion "
                                       "(like %%03d) is allowed", pat);
        conv++;
    }
    if (conv != 1)
        return sw_error_usage(err, "slice pattern '%s': needs exactly one integer conversion "
                                   "(like %%03d)", pat);
    return 0;
}

/* How far past the end of a pattern's run of slices we look for more, when
 * the conversion is in a directory name (in the file name, the directory
 * is listed instead, which finds every gap). */
#define PATTERN_LOOKAHEAD 1000

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
/* The slice paths of a printf pattern: a run of consecutive indices from 0
 * or 1. A gap (a later index whose file is there) is an error naming the
 * missing index and how many slices were found: loading the slices before
 * the gap only would be another volume. */
static int list_pattern(const char *pat, stack_files *f, sw_error *err)
{
    if (check_pattern(pat, err) != 0)
        return -1;
    char p[4096];
    struct stat st;
    int start = -1;
    for (int s = 0; s <= 1 && start < 0; s++) {
        snprintf(p, sizeof p, pat, s);
        if (stat(p, &st) == 0)
            start = s;
    }
    if (start < 0) {
        snprintf(p, sizeof p, pat, 0);
        return sw_error_set(err, "slice pattern '%s': no first slice ('%s' or index 1): %s", pat,
                            p, strerror(errno));
    }
    int end = start;
    for (;; end++) {
        if (snprintf(p, sizeof p, pat, end) >= (int)sizeof p)
            return sw_error_set(err, "slice pattern '%s': path too long", pat);
        if (stat(p, &st) != 0 || !S_ISREG(st.st_mode))
            break;
        if (files_add(f, p, err) != 0)
            return -1;
    }
    /* end is the first missing index: is any later one there? */
    long later = -1;
    const char *slash = strrchr(pat, '/'), *conv = strchr(pat, '%');
    while (conv && conv[1] == '%')
        conv = strchr(conv + 2, '%');
    if (conv && (!slash || conv > slash)) {
        char dir[4096];
        snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - pat) : 1, slash ? pat : ".");
        if (slash && slash == pat)
            snprintf(dir, sizeof dir, "/");
        DIR *d = opendir(dir);
        struct dirent *e;
        while (d && (e = readdir(d)) != NULL) {
            /* a name is slice k when printing k gives the name back */
            const char *q = e->d_name;
            while (*q && (*q < '0' || *q > '9'))
                q++;
            for (; *q; q++) {
                if (*q < '0' || *q > '9' || (q > e->d_name && q[-1] >= '0' && q[-1] <= '9'))
                    continue;
                long k = strtol(q, NULL, 10);
                if (k <= end || k > INT_MAX)
                    continue;
                char name[4096];
                snprintf(name, sizeof name, pat, (int)k);
                const char *base = strrchr(name, '/');
                if (!strcmp(base ? base + 1 : name, e->d_name) && (later < 0 || k < later))
                    later = k;
            }
        }
        if (d)
            closedir(d);
    } else {
        for (int i = end + 1; i <= end + PATTERN_LOOKAHEAD && later < 0; i++) {
            snprintf(p, sizeof p, pat, i);
            if (stat(p, &st) == 0)
                later = i;
        }
    }
    if (later >= 0) {
        snprintf(p, sizeof p, pat, end);
        char q[4096];
        snprintf(q, sizeof q, pat, (int)later);
        return sw_error_set(err, "slice pattern '%s': a gap: %zu slices from index %d, then '%s' "
                                 "(index %d) is missing but '%s' (index %ld) is there", pat, f->n,
                            start, p, end, q, later);
    }
    return 0;
}
#pragma GCC diagnostic pop

/* No image format we read packs one channel's samples into its file at a
 * ratio much over 1400:1 (deflate 1032:1, LZW about 1365:1); a header whose
 * pixels would need more is lying, and is refused before the volume is
 * allocated (a 19-byte PGM header can claim 65535 x 65535). */
#define STACK_MAX_RATIO 4096

int sw_load_stack(const char *spec, sw_volume *out, sw_error *err)
{
    stack_files f = { 0 };
    struct stat st;
    int rc = -1;
    memset(out, 0, sizeof *out);
    if (strchr(spec, '%')) {
        if (list_pattern(spec, &f, err) != 0)
            goto done;
    } else if (stat(spec, &st) == 0 && S_ISDIR(st.st_mode)) {
        if (list_dir(spec, &f, err) != 0)
            goto done;
    } else {
        if (files_add(&f, spec, err) != 0)
            goto done;
    }
    if (f.n > (size_t)(1 << 20)) {
        sw_error_set(err, "'%s': too many slices (%zu)", spec, f.n);
        goto done;
    }
    int w, h, bits;
    if (sw_stack_oiio_info(f.path[0], &w, &h, &bits, err) != 0)
        goto done;
    int dim[3] = { w, h, (int)f.n };
    sw_voxel_type t = bits == 8 ? SW_VOX_U8 : bits == 16 ? SW_VOX_U16 : SW_VOX_F32;
    {
        double files = 0, samples = (double)w * h * (bits / 8) * (double)f.n;
        for (size_t k = 0; k < f.n; k++)
            if (stat(f.path[k], &st) == 0)
                files += (double)st.st_size;
        if (samples > STACK_MAX_RATIO * files + 65536) {
            sw_error_set(err, "'%s': slice 0 ('%s') says %dx%d pixels of %d bits: %.0f bytes for "
                              "%zu slice%s, more than %d times the %.0f bytes of the file%s (no "
                              "image format packs that tight: a wrong header)", spec, f.path[0],
                         w, h, bits, samples, f.n, f.n == 1 ? "" : "s", STACK_MAX_RATIO, files,
                         f.n == 1 ? "" : "s");
            goto done;
        }
    }
    if (sw_volume_alloc(out, dim, t, err) != 0) {
        sw_error_prefix(err, "'%s'", spec);
        goto done;
    }
    size_t slice = (size_t)w * (size_t)h * sw_voxel_size(t);
    for (size_t k = 0; k < f.n; k++) {
        int w2, h2, b2;
        if (sw_stack_oiio_info(f.path[k], &w2, &h2, &b2, err) != 0)
            goto fail;
        if (w2 != w || h2 != h) {
            sw_error_set(err, "'%s': slice %zu is %dx%d, slice 0 ('%s') is %dx%d", f.path[k], k,
                         w2, h2, f.path[0], w, h);
            goto fail;
        }
        if (sw_stack_oiio_read(f.path[k], w, h, bits, (char *)out->data + k * slice, err) != 0)
            goto fail;
    }
    if (sw_volume_check_finite(out, spec, err) != 0)
        goto fail;
    if (t == SW_VOX_U8) {
        out->range[0] = 0;
        out->range[1] = 255;
    } else {
        sw_volume_update_range(out);
    }
    sw_ds_base_name(spec, out->name, sizeof out->name);
    snprintf(out->source, sizeof out->source, "%s (%zu slices)", spec, f.n);
    sw_volume_update_checksum(out);
    rc = 0;
    goto done;
fail:
    sw_volume_free(out);
done:
    files_free(&f);
    return rc;
}

int sw_stack_write_slice(const char *path, int width, int height, sw_voxel_type type,
                         const void *pixels, sw_error *err)
{
    if (type != SW_VOX_U8 && type != SW_VOX_U16)
        return sw_error_set(err, "'%s': slices are written as uint8 or uint16, not %s", path,
                            sw_voxel_type_name(type));
    if (width < 1 || height < 1)
        return sw_error_set(err, "'%s': slice size %dx%d must be positive", path, width, height);
    return sw_stack_oiio_write(path, width, height, type == SW_VOX_U8 ? 8 : 16, pixels, err);
}
