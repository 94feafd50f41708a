/* The dataset catalog, sw_dataset_load, and the cache of derived volumes. */
#include "sw_dataset.h"
#include "sw_dataset_int.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#define VOLPACK_EXAMPLES "/usr/share/doc/libvolpack1-dev/examples/"
#define MRICRON_TEMPLATES "/usr/share/mricron/templates/"

/* Largest size a parametric name accepts per axis. */
#define SW_CAT_MAX_DIM 16384
/* Generators whose volumes are cached once a dimension reaches this. */
#define SW_CAT_CACHE_MIN_DIM 256
/* Bump when a generator or the resampler changes its output: old cache
 * files then no longer match any key. */
#define SW_CAT_GEN_VERSION 1

static const sw_dataset_entry catalog[] = {
    { "mri-brain-128", "MRI head, 8-bit (VolPack's example volume)",
      "libvolpack1-dev: examples/brainsmall.den", "libvolpack1-dev",
      VOLPACK_EXAMPLES "brainsmall.den", VOLPACK_EXAMPLES "brainsmall.den.gz",
      SW_DS_FILE, 1, { 128, 128, 84 }, SW_VOX_U8, 0 },
    { "mri-brain-256", "MRI head up-sampled x2 (the paper's 256^3-class size)",
      "mri-brain-128 resampled x2, trilinear (libvolpack1-dev)", "libvolpack1-dev",
      "mri-brain-128", NULL, SW_DS_RESAMPLED, 2, { 256, 256, 168 }, SW_VOX_U8, 0 },
    { "mri-brain-512", "MRI head up-sampled x4",
      "mri-brain-128 resampled x4, trilinear (libvolpack1-dev)", "libvolpack1-dev",
      "mri-brain-128", NULL, SW_DS_RESAMPLED, 4, { 512, 512, 336 }, SW_VOX_U8, 0 },
    { "mri-brain-640", "MRI head up-sampled x5",
      "mri-brain-128 resampled x5, trilinear (libvolpack1-dev)", "libvolpack1-dev",
      "mri-brain-128", NULL, SW_DS_RESAMPLED, 5, { 640, 640, 420 }, SW_VOX_U8, 0 },
    { "colin27", "Colin27 MRI template, 1 mm, 8-bit",
      "mricron-data: templates/ch2.nii.gz", "mricron-data",
      MRICRON_TEMPLATES "ch2.nii.gz", NULL, SW_DS_FILE, 1, { 181, 217, 181 }, SW_VOX_U8, 0 },
    { "colin27-hires", "Colin27 MRI template, 0.5 mm, 8-bit",
      "mricron-data: templates/ch2better.nii.gz", "mricron-data",
      MRICRON_TEMPLATES "ch2better.nii.gz", NULL, SW_DS_FILE, 1, { 301, 370, 316 }, SW_VOX_U8, 0 },
    { "phantom-ct-128", "3D Shepp-Logan CT head phantom", "generated (Kak & Slaney ellipsoids)",
      NULL, NULL, NULL, SW_DS_PHANTOM, 1, { 128, 128, 128 }, SW_VOX_U16, 0 },
    { "phantom-ct-256", "3D Shepp-Logan CT head phantom", "generated (Kak & Slaney ellipsoids)",
      NULL, NULL, NULL, SW_DS_PHANTOM, 1, { 256, 256, 256 }, SW_VOX_U16, 0 },
    { "phantom-ct-511", "3D Shepp-Logan CT head phantom (odd size)",
      "generated (Kak & Slaney ellipsoids)", NULL, NULL, NULL, SW_DS_PHANTOM, 1,
      { 511, 511, 511 }, SW_VOX_U16, 0 },
    { "phantom-ct-N", "3D Shepp-Logan CT head phantom at any size",
      "generated (Kak & Slaney ellipsoids)", NULL, NULL, NULL, SW_DS_PHANTOM, 1, { 0, 0, 0 },
      SW_VOX_U16, 1 },
    { "empty-N", "hard case: all voxels 0", "generated", NULL, "empty", NULL, SW_DS_HARD, 1,
      { 0, 0, 0 }, SW_VOX_U8, 1 },
    { "solid-N", "hard case: all voxels 200 (gradient only at the faces)", "generated", NULL,
      "solid", NULL, SW_DS_HARD, 1, { 0, 0, 0 }, SW_VOX_U8, 1 },
    { "voxel-N", "hard case: one voxel of 200 in the middle", "generated", NULL, "voxel", NULL,
      SW_DS_HARD, 1, { 0, 0, 0 }, SW_VOX_U8, 1 },
    { "checker-N", "hard case: voxel checkerboard (worst case for run-length encoding)",
      "generated", NULL, "checker", NULL, SW_DS_HARD, 1, { 0, 0, 0 }, SW_VOX_U8, 1 },
    { "slab-N", "hard case: a 3-voxel-thick plane of 200 across z", "generated", NULL, "slab",
      NULL, SW_DS_HARD, 1, { 0, 0, 0 }, SW_VOX_U8, 1 },
    { "noise-N", "hard case: uniform random voxels (fixed seed)", "generated", NULL, "noise",
      NULL, SW_DS_HARD, 1, { 0, 0, 0 }, SW_VOX_U8, 1 },
    { "shell-N", "sparse case: 3 nested thin shells, empty between them (CT-like)", "generated", NULL,
      "shell", NULL, SW_DS_HARD, 1, { 0, 0, 0 }, SW_VOX_U8, 1 },
};

size_t sw_dataset_count(void)
{
    return SW_ARRAY_LEN(catalog);
}

const sw_dataset_entry *sw_dataset_get(size_t i)
{
    return i < SW_ARRAY_LEN(catalog) ? &catalog[i] : NULL;
}

int sw_dataset_list(int (*fn)(const sw_dataset_entry *e, void *ctx), void *ctx)
{
    for (size_t i = 0; i < SW_ARRAY_LEN(catalog); i++) {
        int r = fn(&catalog[i], ctx);
        if (r)
            return r;
    }
    return 0;
}

/* "64" -> 64x64x64, "64x32x3" -> 64x32x3. */
static int parse_size(const char *name, const char *s, int dim[3], sw_error *err)
{
    long v[3];
    int k = 0;
    const char *p = s;
    while (k < 3) {
        char *end;
        if (*p < '0' || *p > '9')
            break;
        errno = 0;
        v[k] = strtol(p, &end, 10);
        if (errno)
            break;
        k++;
        p = end;
        if (*p != 'x')
            break;
        p++;
    }
    if (*p != '\0' || (k != 1 && k != 3))
        return sw_error_usage(err, "dataset '%s': bad size '%s' (use N or XxYxZ, e.g. 64 or "
                                   "64x64x3)", name, s);
    if (k == 1)
        v[1] = v[2] = v[0];
    for (int a = 0; a < 3; a++) {
        if (v[a] < 1 || v[a] > SW_CAT_MAX_DIM)
            return sw_error_usage(err, "dataset '%s': size %ld along %c must be 1..%d", name, v[a],
                                  "xyz"[a], SW_CAT_MAX_DIM);
        dim[a] = (int)v[a];
    }
    return 0;
}

int sw_dataset_find(const char *name, const sw_dataset_entry **entry, int dim_out[3],
                    sw_error *err)
{
    int dim[3];
    *entry = NULL;
    for (size_t i = 0; i < SW_ARRAY_LEN(catalog); i++)
        if (!catalog[i].parametric && !strcmp(name, catalog[i].name)) {
            *entry = &catalog[i];
            if (dim_out)
                memcpy(dim_out, catalog[i].dim, sizeof catalog[i].dim);
            return 1;
        }
    for (size_t i = 0; i < SW_ARRAY_LEN(catalog); i++) {
        if (!catalog[i].parametric)
            continue;
        size_t pl = strlen(catalog[i].name) - 1;     /* prefix up to and with '-' */
        if (strncmp(name, catalog[i].name, pl) != 0)
            continue;
        if (parse_size(name, name + pl, dim, err) != 0)
            return -1;
        *entry = &catalog[i];
        if (dim_out)
            memcpy(dim_out, dim, sizeof dim);
        return 1;
    }
    return 0;
}

/* ------------------------------------------------------------- cache file */

typedef struct cache_header {
    char magic[8];
    uint32_t version;
    uint32_t type;
    int32_t dim[3];
    uint32_t header_bytes;
    uint64_t key;
    uint64_t checksum;
    uint64_t data_bytes;
    double spacing[3];
    double range[2];
    double grad_scale;
    char name[128];
    char source[1024];
} cache_header;

/* The \r\n\032 tail catches text-mode and truncated-transfer damage, as in PNG. */
static const char cache_magic[8] = { 'S', 'W', 'V', 'O', 'L', '\r', '\n', '\032' };
#define CACHE_VERSION 1

static int read_all(int fd, void *p, size_t n)
{
    char *c = p;
    while (n > 0) {
        ssize_t r = read(fd, c, SW_MIN(n, (size_t)1 << 30));
        if (r < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        if (r == 0)
            return -1;
        c += r;
        n -= (size_t)r;
    }
    return 0;
}

/* Same protocol as sw_write_file_atomic (temporary in the same directory,
 * fsync, rename), but header and voxels go out in two writes: volumes run
 * to hundreds of MB and are not worth copying into one buffer. */
int sw_volume_cache_write(const char *path, const sw_volume *v, uint64_t key, sw_error *err)
{
    cache_header h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, cache_magic, sizeof h.magic);
    h.version = CACHE_VERSION;
    h.type = (uint32_t)v->type;
    for (int a = 0; a < 3; a++) {
        h.dim[a] = v->dim[a];
        h.spacing[a] = v->spacing[a];
    }
    h.header_bytes = sizeof h;
    h.key = key;
    h.checksum = v->checksum;
    h.data_bytes = sw_volume_voxels(v) * sw_voxel_size(v->type);
    h.range[0] = v->range[0];
    h.range[1] = v->range[1];
    h.grad_scale = v->grad_scale;
    snprintf(h.name, sizeof h.name, "%s", v->name);
    snprintf(h.source, sizeof h.source, "%s", v->source);

    struct iovec parts[2] = { { .iov_base = &h, .iov_len = sizeof h },
                              { .iov_base = v->data, .iov_len = (size_t)h.data_bytes } };
    return sw_write_file_atomicv(path, parts, 2, err);
}

int sw_volume_cache_read(const char *path, uint64_t key, sw_volume *out, sw_error *err)
{
    cache_header h;
    struct stat st;
    memset(out, 0, sizeof *out);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return sw_error_set(err, "cannot open '%s': %s", path, strerror(errno));
    int rc = -1;
    const char *bad = NULL;
    if (fstat(fd, &st) != 0 || read_all(fd, &h, sizeof h) != 0) {
        bad = "short header";
        goto done;
    }
    if (memcmp(h.magic, cache_magic, sizeof h.magic) != 0) { bad = "magic"; goto done; }
    if (h.version != CACHE_VERSION) { bad = "version"; goto done; }
    if (h.header_bytes != sizeof h) { bad = "header_bytes"; goto done; }
    if (h.key != key) { bad = "key"; goto done; }
    if (h.type > SW_VOX_F32) { bad = "type"; goto done; }
    size_t n;
    for (int a = 0; a < 3; a++)
        if (h.dim[a] < 1 || h.dim[a] > (1 << 20)) { bad = "dim"; goto done; }
    if (sw_mul_overflow3((size_t)h.dim[0], (size_t)h.dim[1], (size_t)h.dim[2], &n) ||
        h.data_bytes != (uint64_t)n * sw_voxel_size((sw_voxel_type)h.type)) {
        bad = "data_bytes";
        goto done;
    }
    if ((uint64_t)st.st_size != sizeof h + h.data_bytes) { bad = "file size"; goto done; }
    for (int a = 0; a < 3; a++)
        if (!(h.spacing[a] > 0) || !isfinite(h.spacing[a])) { bad = "spacing"; goto done; }
    if (!(h.grad_scale > 0) || !isfinite(h.grad_scale)) { bad = "grad_scale"; goto done; }
    if (!isfinite(h.range[0]) || !isfinite(h.range[1])) { bad = "range"; goto done; }
    if (!memchr(h.name, 0, sizeof h.name) || !memchr(h.source, 0, sizeof h.source)) {
        bad = "name";
        goto done;
    }
    int dim[3] = { h.dim[0], h.dim[1], h.dim[2] };
    if (sw_volume_alloc(out, dim, (sw_voxel_type)h.type, err) != 0) {
        sw_error_prefix(err, "'%s'", path);
        goto done;
    }
    if (read_all(fd, out->data, (size_t)h.data_bytes) != 0) { bad = "short data"; goto done; }
    for (int a = 0; a < 3; a++)
        out->spacing[a] = h.spacing[a];
    out->range[0] = h.range[0];
    out->range[1] = h.range[1];
    out->grad_scale = h.grad_scale;
    memcpy(out->name, h.name, sizeof out->name);
    memcpy(out->source, h.source, sizeof out->source);
    out->name[sizeof out->name - 1] = out->source[sizeof out->source - 1] = '\0';
    sw_volume_update_checksum(out);
    if (out->checksum != h.checksum) { bad = "data checksum"; goto done; }
    rc = 0;
done:
    close(fd);
    if (bad)
        sw_error_set(err, "cache file '%s' is invalid: %s check failed", path, bad);
    if (rc != 0)
        sw_volume_free(out);
    return rc;
}

/* ---------------------------------------------------------- keys, paths */

static uint64_t key_resample(uint64_t source_checksum, int factor)
{
    char s[128];
    snprintf(s, sizeof s, "resample-trilinear v%d|%016llx|x%d", SW_CAT_GEN_VERSION,
             (unsigned long long)source_checksum, factor);
    return sw_fnv1a(SW_FNV_INIT, s, strlen(s));
}

static uint64_t key_gen(const char *gen, const int dim[3])
{
    char s[128];
    snprintf(s, sizeof s, "gen-%s v%d|%dx%dx%d|seed %llx", gen, SW_CAT_GEN_VERSION, dim[0], dim[1],
             dim[2], (unsigned long long)SW_GEN_NOISE_SEED);
    return sw_fnv1a(SW_FNV_INIT, s, strlen(s));
}

static int gen_cacheable(const sw_dataset_entry *e, const int dim[3])
{
    int big = SW_MAX(dim[0], SW_MAX(dim[1], dim[2])) >= SW_CAT_CACHE_MIN_DIM;
    if (e->kind == SW_DS_PHANTOM)
        return big;
    return big && e->kind == SW_DS_HARD && !strcmp(e->path, "noise");
}

static int cache_path(const char *name, uint64_t key, char *out, size_t n, sw_error *err)
{
    char dir[4096];
    if (sw_cache_dir(dir, sizeof dir - 16, err) != 0)
        return -1;
    strcat(dir, "/volumes");
    if (sw_mkdir_p(dir, err) != 0)
        return -1;
    int w = snprintf(out, n, "%s/%s-%016llx.vol", dir, name, (unsigned long long)key);
    if (w < 0 || (size_t)w >= n)
        return sw_error_set(err, "cache path for '%s' too long", name);
    return 0;
}

/* ---------------------------------------------------------------- loading */

static int load_entry(const sw_dataset_entry *e, const char *name, const int dim[3],
                      sw_volume *out, sw_error *err);

static int load_file_entry(const sw_dataset_entry *e, sw_volume *out, sw_error *err)
{
    const char *path = e->path;
    if (access(path, R_OK) != 0 && e->alt_path && access(e->alt_path, R_OK) == 0)
        path = e->alt_path;
    if (access(path, R_OK) != 0)
        return sw_error_set(err, "dataset '%s' needs '%s' (%s) from the Debian package %s; "
                                 "install it with: apt-get install %s",
                            e->name, e->path, strerror(errno), e->package, e->package);
    if (sw_load_path(path, out, err) != 0)
        return sw_error_prefix(err, "dataset '%s'", e->name);
    snprintf(out->name, sizeof out->name, "%s", e->name);
    snprintf(out->source, sizeof out->source, "%s (Debian package %s)", path, e->package);
    return 0;
}

static int generate(const sw_dataset_entry *e, const int dim[3], sw_volume *out, sw_error *err)
{
    if (e->kind == SW_DS_PHANTOM)
        return sw_gen_phantom(out, dim, err);
    static const struct {
        const char *name;
        int (*fn)(sw_volume *, const int *, sw_error *);
    } gens[] = {
        { "empty", sw_gen_empty }, { "solid", sw_gen_solid }, { "voxel", sw_gen_voxel },
        { "checker", sw_gen_checker }, { "slab", sw_gen_slab }, { "shell", sw_gen_shell },
    };
    if (!strcmp(e->path, "noise"))
        return sw_gen_noise(out, dim, SW_GEN_NOISE_SEED, err);
    for (size_t i = 0; i < SW_ARRAY_LEN(gens); i++)
        if (!strcmp(e->path, gens[i].name))
            return gens[i].fn(out, dim, err);
    return sw_error_set(err, "dataset '%s': no generator '%s'", e->name, e->path);
}

/* Cache lookup around `make`: a valid cached copy is returned as is; a
 * missing or invalid one is rebuilt and rewritten (a failed write does not
 * fail the load: the volume in memory is correct). */
static int cached(const char *name, uint64_t key, sw_volume *out, sw_error *err,
                  int (*make)(const void *ctx, sw_volume *out, sw_error *err), const void *ctx)
{
    char path[4096];
    sw_error ignored;
    int have_path = cache_path(name, key, path, sizeof path, &ignored) == 0;
    if (have_path && sw_volume_cache_read(path, key, out, &ignored) == 0)
        return 0;
    if (make(ctx, out, err) != 0)
        return -1;
    snprintf(out->name, sizeof out->name, "%s", name);
    if (have_path)
        (void)sw_volume_cache_write(path, out, key, &ignored);
    return 0;
}

typedef struct resample_ctx {
    const sw_volume *base;
    int factor;
    const char *name;
} resample_ctx;

static int make_resampled(const void *vctx, sw_volume *out, sw_error *err)
{
    const resample_ctx *c = vctx;
    double f[3] = { c->factor, c->factor, c->factor };
    if (sw_resample(c->base, f, out, err) != 0)
        return sw_error_prefix(err, "dataset '%s'", c->name);
    return 0;
}

typedef struct gen_ctx {
    const sw_dataset_entry *e;
    const int *dim;
} gen_ctx;

static int make_generated(const void *vctx, sw_volume *out, sw_error *err)
{
    const gen_ctx *c = vctx;
    return generate(c->e, c->dim, out, err);
}

static int load_entry(const sw_dataset_entry *e, const char *name, const int dim[3],
                      sw_volume *out, sw_error *err)
{
    memset(out, 0, sizeof *out);
    switch (e->kind) {
    case SW_DS_FILE:
        return load_file_entry(e, out, err);
    case SW_DS_RESAMPLED: {
        const sw_dataset_entry *base;
        int bdim[3];
        sw_volume b;
        if (sw_dataset_find(e->path, &base, bdim, err) != 1)
            return sw_error_set(err, "dataset '%s': base '%s' missing from the catalog", name,
                                e->path);
        if (load_entry(base, e->path, bdim, &b, err) != 0)
            return -1;
        resample_ctx c = { &b, e->factor, name };
        int rc = cached(name, key_resample(b.checksum, e->factor), out, err, make_resampled, &c);
        sw_volume_free(&b);
        return rc;
    }
    case SW_DS_PHANTOM:
    case SW_DS_HARD: {
        gen_ctx c = { e, dim };
        int rc = gen_cacheable(e, dim)
                     ? cached(name, key_gen(e->kind == SW_DS_PHANTOM ? "phantom" : e->path, dim),
                              out, err, make_generated, &c)
                     : make_generated(&c, out, err);
        if (rc == 0)
            snprintf(out->name, sizeof out->name, "%s", name);
        else
            sw_error_prefix(err, "dataset '%s'", name);
        return rc;
    }
    }
    return sw_error_set(err, "dataset '%s': bad catalog entry", name);
}

int sw_dataset_load(const char *spec, sw_volume *out, sw_error *err)
{
    const sw_dataset_entry *e;
    int dim[3];
    struct stat st;
    memset(out, 0, sizeof *out);
    if (!spec || !*spec)
        return sw_error_usage(err, "empty dataset name");
    int f = sw_dataset_find(spec, &e, dim, err);
    if (f < 0)
        return -1;
    if (f == 1)
        return load_entry(e, spec, dim, out, err);
    if (strchr(spec, '%') || stat(spec, &st) == 0)
        return sw_load_path(spec, out, err);
    return sw_error_usage(err, "unknown dataset '%s': not a catalog name (see 'shearbench "
                               "datasets list') and no such file", spec);
}

int sw_dataset_cache_state(const char *name, char *path, size_t n, sw_error *err)
{
    const sw_dataset_entry *e;
    int dim[3];
    char buf[4096];
    uint64_t key;
    int f = sw_dataset_find(name, &e, dim, err);
    if (f < 0)
        return -1;
    if (f == 0)
        return sw_error_usage(err, "unknown dataset '%s'", name);
    if (path && n)
        path[0] = '\0';
    if (e->kind == SW_DS_FILE)
        return SW_CACHE_NOT_DERIVED;
    if (e->kind == SW_DS_RESAMPLED) {
        const sw_dataset_entry *base;
        int bdim[3];
        sw_volume b;
        if (sw_dataset_find(e->path, &base, bdim, err) != 1)
            return sw_error_set(err, "dataset '%s': base '%s' missing", name, e->path);
        if (load_entry(base, e->path, bdim, &b, err) != 0)
            return -1;
        key = key_resample(b.checksum, e->factor);
        sw_volume_free(&b);
    } else if (gen_cacheable(e, dim)) {
        key = key_gen(e->kind == SW_DS_PHANTOM ? "phantom" : e->path, dim);
    } else {
        return SW_CACHE_NOT_DERIVED;
    }
    if (cache_path(name, key, buf, sizeof buf, err) != 0)
        return -1;
    if (path)
        snprintf(path, n, "%s", buf);
    return access(buf, R_OK) == 0 ? SW_CACHE_HIT : SW_CACHE_MISS;
}
