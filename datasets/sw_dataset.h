/*
 * sw_dataset — volumes by name or path: loaders, generators, resampler,
 * the dataset catalog and its on-disk cache.
 *
 * Every function that fills an `sw_volume *out` starts by zeroing it, so
 * sw_volume_free(out) is always safe, and on failure leaves it empty
 * (data NULL) with err naming the file, field or name and the reason.
 * On success `out` owns its data; the caller frees it with sw_volume_free.
 *
 * Voxel types kept from files (lossless conversions only, except where
 * stated):
 *   uint8                    -> SW_VOX_U8, range 0..255 (identity window,
 *                               so classification sees the raw density
 *                               exactly as VolPack does)
 *   int8, int16              -> U8 / U16 when no voxel is negative (lossless),
 *                               else SW_VOX_F32 (lossless; CT values below
 *                               zero stay what they are)
 *   uint16                   -> SW_VOX_U16
 *   int32, uint32, float64   -> SW_VOX_F32 (rounded to float)
 *   float32                  -> SW_VOX_F32
 * Non-uint8 volumes get range = data min..max. Float volumes holding NaN or
 * Inf are rejected with the count and the first voxel's coordinate.
 */
#ifndef SW_DATASET_H
#define SW_DATASET_H

#include <stddef.h>
#include <stdint.h>

#include "sw_volume.h"

/* Loads `spec`: a catalog name (see sw_dataset_list), or a path whose
 * extension picks the loader (.den, .den.gz, .nii, .nii.gz, .mhd, .mha,
 * .nhdr, .nrrd, a directory of 2D slices, a printf pattern of slices such
 * as "slices/img%03d.png", or a single 2D image). Fills name, source,
 * spacing, range, grad_scale and checksum. Derived catalog volumes come
 * from the cache when a valid copy is there (see below). */
int sw_dataset_load(const char *spec, sw_volume *out, sw_error *err);

/* ---- loaders (one per format); `path` names the file in messages ----
 *
 * Reading is bounded: a loader reads its header first (a text header at
 * most 1 MiB), checks it, and then reads exactly the bytes it implies, at
 * most SW_DS_MAX_DATA_BYTES of voxels. A data file must end where the
 * header says: fewer bytes is a truncated file, more is refused as trailing
 * data (.den, NIfTI, MetaImage and NRRD alike; none of our writers or the
 * shipped data leave bytes after the voxels, and a header that undercounts
 * would give another volume). gzip files are inflated as they are read and
 * must be whole: a stream without its CRC and length trailer is refused. A
 * data file named by a header (.mhd, .nhdr, a .hdr/.img pair) may be
 * absolute or climb with ../; the volume's source then shows the resolved
 * path, "header (data: /resolved/path)". */
#define SW_DS_MAX_DATA_BYTES ((size_t)8 << 30)

/* VolPack/SPLASH density file: 62-byte header (version, orig/extr/map
 * min/max/len triples of shorts, warps, map_length), then map_length 8-bit
 * voxels. Either byte order; gzip-compressed files are read transparently.
 * The header's map_len must be >= 1, match map_length, and match the bytes
 * that follow, exactly. Spacing 1. */
int sw_load_den(const char *path, sw_volume *out, sw_error *err);
/* NIfTI-1 single file (.nii, .nii.gz) through nifticlib. dim[0] 1..7, a
 * 3D volume (extra dims must be 1), vox_offset a whole number >= 352 (the
 * data follows the 348-byte header and the 4 extension bytes; nifticlib
 * would read a smaller one from 348), pixdim[1..3] as spacing (1 where the
 * file has 0 or garbage), scl_slope/scl_inter applied (-> float) when set. */
int sw_load_nifti(const char *path, sw_volume *out, sw_error *err);
/* MetaImage header (.mhd with ElementDataFile, or .mha with LOCAL data):
 * NDims 2|3, DimSize, ElementType MET_UCHAR|CHAR|USHORT|SHORT|UINT|INT|
 * FLOAT|DOUBLE, ElementSpacing, BinaryDataByteOrderMSB, HeaderSize. */
int sw_load_mhd(const char *path, sw_volume *out, sw_error *err);
/* NRRD (.nhdr detached or .nrrd attached): dimension 2|3, sizes, type,
 * spacings or space directions, endian, encoding raw|gzip, data file,
 * byte skip, line skip. */
int sw_load_nrrd(const char *path, sw_volume *out, sw_error *err);
/* 2D image stack through OpenImageIO: a directory (slices sorted by file
 * name; files with image extensions only), or a printf pattern with one
 * integer conversion (indices from 0 or 1 until the first missing file).
 * All slices must have the same size. Channel 0 of gray or gray+alpha
 * images, Rec. 709 luminance of RGB(A). 8-bit images -> U8, 16-bit ->
 * U16, others -> F32. Slice k is z = k. */
int sw_load_stack(const char *spec, sw_volume *out, sw_error *err);
/* Any file or stack by its extension/shape (what sw_dataset_load does for
 * a path). */
int sw_load_path(const char *path, sw_volume *out, sw_error *err);

/* Fails when a float volume holds NaN or Inf: message "WHAT: N voxels are
 * NaN or Inf (first at x=.. y=.. z=..)". 0 for non-float volumes. */
int sw_volume_check_finite(const sw_volume *v, const char *what, sw_error *err);

/* Writes one 8- or 16-bit grayscale slice (type U8 or U16) as an image file
 * through OpenImageIO (format from the extension). Used by tests and tools
 * to make stacks. */
int sw_stack_write_slice(const char *path, int width, int height, sw_voxel_type type,
                         const void *pixels, sw_error *err);

/* ---- generators ----
 * Values are chosen for the default classification (VolPack example ramps:
 * density 0->0, 24->1, 255->1; gradient magnitude 0->0, 5->0, 20->1,
 * 221->1; opacity = product; gradients by central differences, half the
 * difference of the two neighbours). */

/* The value of "on" voxels in solid, slab, voxel and checker volumes. */
#define SW_GEN_ON 200
/* The seed of noise-N volumes. */
#define SW_GEN_NOISE_SEED 0x5eedb0b5ULL

/* 3D Shepp-Logan head phantom: the 10 ellipsoids of Kak & Slaney
 * (Principles of Computerized Tomographic Imaging, 1988, p. 102), sampled at
 * voxel centres of [-1,1]^3. U16 voxels = 1000 x relative density (skull
 * 2000, brain 1020, ventricles 1000, small features 1030..1060), range
 * fixed to 0..2000 so classification sees skull 255 and brain ~130. */
int sw_gen_phantom(sw_volume *out, const int dim[3], sw_error *err);
/* All zero. */
int sw_gen_empty(sw_volume *out, const int dim[3], sw_error *err);
/* All SW_GEN_ON. It fills the whole grid, so central (one-sided at the
 * faces) differences give zero gradient everywhere: with the default
 * gradient ramp it classifies transparent; use a constant gradient ramp to
 * get a fully opaque volume. */
int sw_gen_solid(sw_volume *out, const int dim[3], sw_error *err);
/* One SW_GEN_ON voxel at (dim/2); zero elsewhere. Under central
 * differences its own gradient is zero and its neighbours have density 0,
 * so with the default ramps it classifies fully transparent: a hard case
 * for "almost empty", not a visible dot. */
int sw_gen_voxel(sw_volume *out, const int dim[3], sw_error *err);
/* 3D checkerboard: voxels with x+y+z even are SW_GEN_ON; the others are
 * 0 or 60 (60 where floor(x/2) is odd). Plain on/off alternation would
 * have zero central-difference gradient everywhere (both neighbours along
 * an axis are equal), so nothing would classify opaque; with the 0/60
 * off-voxels every on-voxel has |gradient| >= 30 (opaque) and every
 * off-voxel has gradient 0 or density 0 (transparent): runs of length 1
 * along every axis, the worst case for run-length encoding. */
int sw_gen_checker(sw_volume *out, const int dim[3], sw_error *err);
/* A plane z = dim[2]/2 .. +thickness-1 of SW_GEN_ON, thickness
 * max(1, min(3, dim[2])). Faces opaque, interior transparent. */
int sw_gen_slab(sw_volume *out, const int dim[3], sw_error *err);
/* Three nested ellipsoidal shells (radii 0.92, 0.64, 0.36 of the grid's
 * inscribed ellipsoid), walls 2 voxels thick along the shortest axis, empty
 * between them: the outer two of values 16 and 20 (translucent under the
 * default ramps), the inner one SW_GEN_ON (opaque). CT-like thin walls and
 * empty interiors, all visible: most scanlines hold a few short runs far
 * apart (the sparse case of the run-length encoding). */
int sw_gen_shell(sw_volume *out, const int dim[3], sw_error *err);
/* Uniform random U8 from a deterministic generator (splitmix64, `seed`). */
int sw_gen_noise(sw_volume *out, const int dim[3], uint64_t seed, sw_error *err);

/* ---- resampler ----
 * Trilinear resampling by factor[a] along each axis a (> 0; 2 doubles the
 * voxel count along that axis). Output dims = round(dim * factor) (>= 1);
 * output voxel j sits at input coordinate j / factor (clamped to the last
 * input voxel), so for integer up-sampling output voxel F*k is input voxel
 * k exactly. Down-sampling has no pre-filter. Integer volumes are rounded
 * to the nearest value. spacing /= factor.
 *
 * Gradient compensation: up-sampling by F stretches every feature over F
 * times as many voxels, so per-voxel gradient magnitudes shrink by F and
 * surfaces would fall below the gradient ramp. The output's grad_scale is
 * in->grad_scale * F; the classifier multiplies gradient magnitudes by
 * grad_scale before the ramp, which restores the original magnitudes.
 * With unequal factors no single scale is exact; the geometric mean of the
 * three factors is used. */
int sw_resample(const sw_volume *in, const double factor[3], sw_volume *out, sw_error *err);

/* ---- catalog ---- */

typedef enum sw_dataset_kind {
    SW_DS_FILE = 0,         /* a file shipped by a Debian package */
    SW_DS_RESAMPLED,        /* another entry resampled */
    SW_DS_PHANTOM,          /* Shepp-Logan generator */
    SW_DS_HARD,             /* hard-case generator, parametric size */
} sw_dataset_kind;

typedef struct sw_dataset_entry {
    const char *name;        /* "mri-brain-512", or "checker-N" for parametric */
    const char *description; /* one line */
    const char *origin;      /* where it comes from, in words */
    const char *package;     /* Debian package holding the file, or NULL */
    const char *path;        /* file (SW_DS_FILE), base entry name (RESAMPLED) */
    const char *alt_path;    /* a second place the file may be (e.g. .gz), or NULL */
    sw_dataset_kind kind;
    int factor;              /* RESAMPLED: up-sampling factor per axis */
    int dim[3];              /* expected dims; 0 for parametric entries */
    sw_voxel_type type;
    int parametric;          /* name ends in -N: N or XxYxZ, e.g. noise-64, slab-64x64x3 */
} sw_dataset_entry;

size_t sw_dataset_count(void);
const sw_dataset_entry *sw_dataset_get(size_t i);
/* Calls fn for each entry in catalog order; stops and returns fn's value
 * when it is non-zero; 0 after the last entry. */
int sw_dataset_list(int (*fn)(const sw_dataset_entry *e, void *ctx), void *ctx);
/* Looks up a catalog name, resolving parametric ones ("noise-32",
 * "phantom-ct-100", "slab-64x64x3"): 1 with *entry and dim_out set (dims
 * of the volume the name makes; dim_out may be NULL), 0 when the name is
 * not in the catalog, -1 with err when it names a parametric entry with a
 * bad size ("noise-0", "slab-1x2"). */
int sw_dataset_find(const char *name, const sw_dataset_entry **entry, int dim_out[3],
                    sw_error *err);

/* ---- cache of derived volumes ----
 * Resampled entries, and phantom/noise volumes with a dimension >= 256, are
 * kept under sw_cache_dir()/volumes as NAME-KEY.vol, KEY being an FNV-1a of
 * the source (source volume checksum, or generator name, version and dims)
 * and the parameters. File: a header (magic, version, key, type, dims,
 * spacing, range, grad_scale, data checksum, name, source) and the voxels;
 * written atomically. On read every header field and the data checksum are
 * checked; a file that fails is regenerated and rewritten, never used.
 * Filling generators (empty, solid, voxel, checker, slab) are not cached:
 * they are faster to regenerate than to read. A cache that cannot be
 * written does not fail the load. */
typedef enum sw_cache_state {
    SW_CACHE_NOT_DERIVED = 0,  /* not a cached kind of volume */
    SW_CACHE_MISS = 1,
    SW_CACHE_HIT = 2,          /* a file with the right key exists (not verified) */
} sw_cache_state;

/* Cache state and path of a catalog name; -1 with err on failure (unknown
 * name, source file missing). path may be NULL. */
int sw_dataset_cache_state(const char *name, char *path, size_t n, sw_error *err);

int sw_volume_cache_write(const char *path, const sw_volume *v, uint64_t key, sw_error *err);
/* Reads and verifies; -1 with err naming the path and the failed check. */
int sw_volume_cache_read(const char *path, uint64_t key, sw_volume *out, sw_error *err);

#endif
