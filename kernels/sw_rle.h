/*
 * sw_rle — the classified volume, run-length encoded three times, once per
 * principal axis (Lacroute & Levoy's shear-warp data structure).
 *
 * For principal axis c the slices are perpendicular to c; within a slice the
 * scanlines run along axis i = (c+1)%3 and are stacked along j = (c+2)%3
 * (cyclic, so each copy is a right-handed frame). Scanline (j, k) is stored
 * as its stored runs, each a (start, length) pair of 16-bit numbers in
 * increasing order, and the voxel data of each stored run, in order. A
 * stored run is a stretch of non-transparent voxels, or several of them
 * merged across the transparent gaps between them when each gap is shorter
 * than the merge gap (SW_RLE_MERGE_GAP): a merged gap is stored as zero
 * bytes, so within a stored run voxel i sits at index i - start and the
 * compositing loop reads any eight voxels of it with one load. (Start /
 * length rather than alternating lengths: the compositing loop needs run
 * positions, and this way it never walks the long transparent runs.)
 *
 * The merge gap is the per-gap layout choice, by cost: reading a gap's zeros
 * costs the compositing loop a vector per 8 voxels it covers, a break
 * between two stored runs costs it a window that straddles two runs (two
 * loads blended) and one more interval of the pair's pixel walk. Merge gap
 * 1 stores the non-transparent voxels only (every gap a break); a merge gap
 * of the scanline's length stores each scanline as one run from its first
 * non-transparent voxel to its last. An axis never
 * stores more than merge-gap times its non-transparent voxels (a merged gap
 * is shorter than the merge gap and follows a non-transparent voxel).
 *
 * With a merge run (SW_RLE_MERGE_RUN), a gap of a window's width
 * (SW_RLE_MERGE_WINDOW, 8) or more but shorter than the merge gap is merged
 * only after a stored run of at least merge-run voxels: between short runs
 * (the CT phantom's thin shells: along y, runs of ~3 voxels ~11 apart)
 * merging stores mostly zeros that every vector over them reads, converts
 * and gathers for nothing. Gaps shorter than a window are always merged
 * (below the merge gap), so stored runs stay at least min(merge gap, 8)
 * apart either way. Where most of what a frame reads is hidden behind
 * opaque pixels (the heads: colin27-hires has short runs too), the breaks
 * cost more intervals than the windows they save, so the renderer chooses
 * per axis copy (SW_RLE_MERGE_AXIS) by how many times its non-transparent
 * voxels merging every gap below the merge gap would store: more than 2
 * (more zeros than voxels: phantom-ct-511's three copies, 2.08-2.70), the
 * merge run; more than 1.5 (colin27-hires 1.87-1.95, phantom-ct-256
 * 1.67-1.85), merge gap 12 (gaps of 12-15 broken after any run); else
 * (the MRI heads 1.16-1.30) every gap below 16 merged. The choice depends on the classified volume only, so every
 * variant, thread count and build gets the same encoding (and any encoding
 * the same image).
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

/* Transparent gaps shorter than this are stored inside a run (above), those
 * of SW_RLE_MERGE_WINDOW or more only after a stored run of at least
 * SW_RLE_MERGE_RUN voxels. */
#define SW_RLE_MERGE_GAP 16
#define SW_RLE_MERGE_WINDOW 8
#define SW_RLE_MERGE_RUN 16
/* sw_rle_build's merge run: merge gap and merge run chosen per axis
 * (above), by the percentage of stored to non-transparent voxels that
 * merging every gap below the merge gap gives: above SW_RLE_SPARSE_PCT the
 * merge run, above SW_RLE_SHORT_PCT merge gap SW_RLE_MERGE_GAP_SHORT. */
#define SW_RLE_MERGE_AXIS (-1)
#define SW_RLE_SPARSE_PCT 200
#define SW_RLE_SHORT_PCT 150
#define SW_RLE_MERGE_GAP_SHORT 12

/* Zero voxels stored after each stored run's voxels. A read of eight
 * voxels at p from a run's own voxels, for any p in [start - 7, end - 1]
 * (any window that meets the run), stays in stored bytes whose lanes
 * outside the run are zeros: the seven before the run are the pad of the
 * run before it (or of an earlier scanline, or SW_RLE_VOX_FRONT), the
 * seven after it its own. Where the stored runs are at least 8 apart (the
 * merge gap SW_RLE_MERGE_GAP >= 8), such a window meets no other run, so the
 * compositing loop reads it with one unmasked load. */
#define SW_RLE_RUN_PAD 7

/* The pixel intervals of a pair of neighbouring scanlines (j - 1, j) of a
 * slice, as the grey compositing loop visits them: the union of the two
 * scanlines' stored runs, each widened by one voxel for the bilinear
 * footprint (a run [p, p + n) touches X in [p, p + n + 1)), joined where
 * they are closer than SW_RLE_UNION_GAP. Computed once with the encoding
 * instead of by a merge of the two run lists for every pair of every
 * frame. */
#define SW_RLE_UNION_GAP 8

/* Bytes of a stored voxel, and where its fields are. */
#define SW_VOX_BYTES(shaded) ((shaded) ? 3 : 2)
#define SW_VOX_SHADED_OPACITY 2     /* normal at 0, 1 */
#define SW_VOX_SCALAR_OPACITY 0
#define SW_VOX_SCALAR_SCALAR 1

typedef struct sw_rle_axis {
    int axis;                 /* c: the slice axis */
    int vbytes;               /* bytes a stored voxel: SW_VOX_BYTES(shaded) */
    int ni, nj, nk;
    uint32_t *run_off;        /* nj*nk + 1: first stored run of scanline k*nj + j (index into runs / 2) */
    uint32_t *vox_off;        /* nj*nk + 1: first stored voxel of scanline k*nj + j, each run's voxels
                                 followed by SW_RLE_RUN_PAD zeros (32 bits: 8
                                 bytes a scanline less of the stream the compositing loop reads;
                                 an axis of 2^32 or more stored voxels is refused, sw_rle_build) */
    uint16_t *runs;           /* 2 per stored run: start, length */
    uint8_t *vox;             /* nstored * vbytes + SW_RLE_VOX_PAD (zero): vector reads past a run stay inside */
    uint32_t *pair_off;       /* nk*(nj+1) + 1: first interval of pair (j - 1, j) of slice k at
                                 k*(nj+1) + j, j = 0 .. nj (index into pairs / 2) */
    uint16_t *pairs;          /* 2 per interval: its first and last pixel X (of the slice, before its offset) */
    uint64_t npairs;          /* intervals */
    int *slice_jmin, *slice_jmax; /* per slice: non-empty scanline range (jmin > jmax: empty) */
    uint64_t nruns;           /* stored runs */
    uint64_t nvruns, nvox;    /* runs of non-transparent voxels (the stored runs of merge gap 1), voxels */
    uint64_t nstored;         /* stored voxels: nvox plus the transparent ones of merged gaps (the
                                 runs' pads not counted: nruns * SW_RLE_RUN_PAD more) */
    int merge_gap;            /* the merge gap it was built with (>= 1; with SW_RLE_MERGE_AXIS the one chosen) */
    int merge_run;            /* and the merge run (0: every gap below the merge gap merged; with
                                 SW_RLE_MERGE_AXIS the one chosen, 0 or SW_RLE_MERGE_RUN) */
} sw_rle_axis;

typedef struct sw_rle_volume {
    int dim[3];
    double spacing[3];
    sw_rle_axis axis[3];
    uint64_t nonempty;        /* non-transparent voxels */
} sw_rle_volume;

/* Encodes a dense classified volume (sw_classify_volume) of dims `dim`,
 * keeping the fields a shaded (normal) or an unshaded (scalar) scene reads,
 * merging runs across gaps shorter than merge_gap voxels (SW_RLE_MERGE_GAP;
 * 0 or 1: none), those of SW_RLE_MERGE_WINDOW or more only after a stored
 * run of merge_run voxels or more (SW_RLE_MERGE_RUN; 0: always;
 * SW_RLE_MERGE_AXIS: merge gap and run chosen per axis, above). The
 * tests compare several: every layout renders the same bits. */
int  sw_rle_build(sw_rle_volume *r, const sw_voxel *dense, const int dim[3],
                  const double spacing[3], int shaded, int merge_gap, int merge_run, sw_error *err);
void sw_rle_free(sw_rle_volume *r);
/* Bytes one axis's encoding holds (scanline offsets, runs,
 * stored voxels with their pads, pair intervals), and all three axes'. */
size_t sw_rle_axis_bytes(const sw_rle_axis *a);
size_t sw_rle_bytes(const sw_rle_volume *r);

/* The next interval [*xa, *xb) of the union of two scanlines' stored runs
 * [*ra, rae) and [*rb, rbe), each widened by one voxel (a run [p, p + n)
 * touches X in [p, p + n + 1)), joined where closer than gap; moves the run
 * pointers past it. Returns 0 when both lists are done. */
static inline int sw_rle_union_next(const uint16_t **ra, const uint16_t *rae, const uint16_t **rb,
                                    const uint16_t *rbe, int gap, int *xa, int *xb)
{
    const uint16_t *a = *ra, *b = *rb;
    if (a >= rae && b >= rbe)
        return 0;
    int lo, hi;
    if (b >= rbe || (a < rae && a[0] <= b[0])) {
        lo = a[0]; hi = a[0] + a[1] + 1; a += 2;
    } else {
        lo = b[0]; hi = b[0] + b[1] + 1; b += 2;
    }
    for (;;) {
        if (a < rae && a[0] < hi + gap) {
            if (a[0] + a[1] + 1 > hi) hi = a[0] + a[1] + 1;
            a += 2;
        } else if (b < rbe && b[0] < hi + gap) {
            if (b[0] + b[1] + 1 > hi) hi = b[0] + b[1] + 1;
            b += 2;
        } else
            break;
    }
    *ra = a;
    *rb = b;
    *xa = lo;
    *xb = hi;
    return 1;
}

static inline int sw_axis_i(int c) { return (c + 1) % 3; }
static inline int sw_axis_j(int c) { return (c + 2) % 3; }

#endif
