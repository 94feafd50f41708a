/*
 * sw_rle — the classified volume, run-length encoded three times, once per
 * principal axis (Lacroute & Levoy's shear-warp data structure).
 *
 * For principal axis c the slices are perpendicular to c; within a slice the
 * scanlines run along axis i = (c+1)%3 and are stacked along j = (c+2)%3
 * (cyclic, so each copy is a right-handed frame). Scanline (j, k) is stored
 * as its runs of non-transparent voxels, each a (start, length) pair of
 * 16-bit numbers in increasing order — the transparent runs are the gaps
 * between them — and the voxel data of its non-transparent voxels only, in
 * order. (Start/length rather than alternating lengths: the compositing loop
 * needs run positions, and this way it never walks the transparent runs.)
 *
 * A scanline's voxels are stored one of two ways, chosen per scanline:
 *   dense:  every voxel from its first non-transparent one (scan_lo) to its
 *           last (scan_hi - 1), transparent ones as zero bytes, so voxel i
 *           is stored at index i - scan_lo: the compositing loop reads a
 *           voxel without walking the runs to find it;
 *   sparse: its non-transparent voxels only, in order.
 * Dense when the span scan_hi - scan_lo is at most SW_RLE_DENSE_FACTOR
 * times the scanline's non-transparent voxels (MRI heads: 98-100% of the
 * non-empty scanlines, 1.3-1.4 times the voxels; hollow shells such as the
 * CT phantom stay mostly sparse, 1.2 times), so an axis never stores more
 * than that factor times its non-transparent voxels. (Factor 3 rather than
 * 2: 0.97 of the frame time on mri-brain-256, 0.92 on colin27-hires, the
 * phantom unchanged.) A scanline is dense exactly when it stores as many
 * voxels as its span (sw_rle_scan_dense; a scanline of one run is both).
 * The runs are kept for every scanline either way.
 *
 * The voxels are packed to the bytes a scene reads (SW_VOX_BYTES): shaded
 * scenes colour by normal and never read the scalar, unshaded ones colour by
 * scalar and never read the normal, so a stored voxel is
 *   shaded:   normal (16 bits, little-endian), opacity   — 3 bytes
 *   unshaded: opacity, scalar                            — 2 bytes
 * instead of the classified sw_voxel's 4: the stream the compositing loop
 * waits on is a quarter (shaded) or half (unshaded) smaller.
 */
#ifndef SW_RLE_H
#define SW_RLE_H

#include <stddef.h>
#include <stdint.h>

#include "sw_classify.h"

/* Bytes allocated past the last voxel, zeroed: a 32-byte vector read that
 * starts at any voxel stays inside. And voxels of zeros before the first
 * scanline's (vox_off[0]): a read of eight voxels that ends inside a
 * scanline stays inside too. */
#define SW_RLE_VOX_PAD 32
#define SW_RLE_VOX_FRONT 8

/* Largest span / non-transparent voxels ratio of a dense scanline. */
#define SW_RLE_DENSE_FACTOR 3

/* Bytes of a stored voxel, and where its fields are. */
#define SW_VOX_BYTES(shaded) ((shaded) ? 3 : 2)
#define SW_VOX_SHADED_OPACITY 2     /* normal at 0, 1 */
#define SW_VOX_SCALAR_OPACITY 0
#define SW_VOX_SCALAR_SCALAR 1

typedef struct sw_rle_axis {
    int axis;                 /* c: the slice axis */
    int vbytes;               /* bytes a stored voxel: SW_VOX_BYTES(shaded) */
    int ni, nj, nk;
    uint32_t *run_off;        /* nj*nk + 1: first run of scanline k*nj + j (index into runs / 2) */
    uint32_t *vox_off;        /* nj*nk + 1: first stored voxel of scanline k*nj + j (32 bits: 8
                                 bytes a scanline less of the stream the compositing loop reads;
                                 an axis of 2^32 or more stored voxels is refused, sw_rle_build) */
    uint16_t *runs;           /* 2 per run: start, length */
    uint8_t *vox;             /* nstored * vbytes + SW_RLE_VOX_PAD (zero): vector reads past a run stay inside */
    int *slice_jmin, *slice_jmax; /* per slice: non-empty scanline range (jmin > jmax: empty) */
    uint16_t *scan_lo, *scan_hi;  /* per scanline: first non-transparent voxel, last + 1 (0, 0: none) */
    uint64_t nruns, nvox;     /* non-transparent runs, voxels */
    uint64_t nstored;         /* stored voxels: nvox plus the transparent ones inside dense scanlines */
    uint64_t ndense;          /* scanlines of two or more runs stored dense (one run is both layouts) */
} sw_rle_axis;

/* Whether scanline `scan` (k * nj + j) is stored dense. */
static inline int sw_rle_scan_dense(const sw_rle_axis *a, size_t scan)
{
    return a->vox_off[scan + 1] - a->vox_off[scan] == (uint32_t)(a->scan_hi[scan] - a->scan_lo[scan]);
}

typedef struct sw_rle_volume {
    int dim[3];
    double spacing[3];
    sw_rle_axis axis[3];
    uint64_t nonempty;        /* non-transparent voxels */
} sw_rle_volume;

/* Encodes a dense classified volume (sw_classify_volume) of dims `dim`,
 * keeping the fields a shaded (normal) or an unshaded (scalar) scene reads;
 * scanlines whose span is at most dense_factor times their non-transparent
 * voxels are stored dense (SW_RLE_DENSE_FACTOR; 0: none, which the tests
 * use to compare the two layouts). */
int  sw_rle_build(sw_rle_volume *r, const sw_voxel *dense, const int dim[3],
                  const double spacing[3], int shaded, int dense_factor, sw_error *err);
void sw_rle_free(sw_rle_volume *r);
size_t sw_rle_bytes(const sw_rle_volume *r);

static inline int sw_axis_i(int c) { return (c + 1) % 3; }
static inline int sw_axis_j(int c) { return (c + 2) % 3; }

#endif
