/*
 * sw_render — one renderer context: the classified, run-length encoded
 * volume and the per-frame state (factorization, shading tables, the
 * intermediate image with its opaque-pixel skip links, the final image).
 *
 * A frame is: sw_render_begin_frame (serial set-up), then compositing of
 * intermediate rows in any partition (sw_composite_rows), then warping of
 * final pixels in any partition (sw_warp_band / sw_warp_rect). Every row is
 * composited by exactly one caller with the same arithmetic in the same slice
 * order, and every final pixel is computed from the same formula, so any
 * partition among threads gives a bit-identical image. The parallel variants
 * (kernels/sw_variants.c) only decide who does which rows and pixels.
 *
 * Thread safety: sw_composite_rows on disjoint row ranges, each with its own
 * sw_scratch, may run concurrently; so may warps of disjoint pixel sets once
 * the rows they read are complete.
 */
#ifndef SW_RENDER_H
#define SW_RENDER_H

#include <stdint.h>

#include "sw_classify.h"
#include "sw_rle.h"
#include "sw_view.h"
#include "sw_volume.h"

/* Work done compositing one intermediate row: the kernels' own counts,
 * the equivalent of the paper's basic-block counting. */
typedef struct sw_row_work {
    uint32_t runs;        /* runs walked (a dense scanline, sw_rle.h, is one) */
    uint32_t voxels;      /* stored voxels decoded (classified data read: a dense
                             scanline's transparent voxels inside its span too, sw_rle.h) */
    uint32_t pixels;      /* pixels composited (non-zero resampled opacity) */
    uint32_t skipped;     /* pixels jumped over through skip links (opaque) */
} sw_row_work;

/* Cost of a row in work units, for profiles and the busy-time model. The
 * weights are per unit of work and stated here: a composited pixel
 * (resample 4 voxels, over operator) = 4 units, a decoded voxel = 2 units,
 * a run = 1 unit, a skipped pixel = 1/2 unit (the skip links amortize the
 * jumps, but a row behind opaque pixels still walks its intervals and
 * links: the simulated machines charge a tenth of a composited pixel, and
 * at 0 the new variant's partition gave the threads of the dense middle
 * rows, where most pixels are skipped, too much: docs/parallel-variants.md),
 * plus 1 unit per row touched. */
static inline uint64_t sw_row_cost(const sw_row_work *w)
{
    return 4ull * w->pixels + 2ull * w->voxels + w->runs + w->skipped / 2 + 1;
}

/* A stored opacity q (0..255) is q * SW_OPAC_SCALE in every compositing
 * path: the table r->opac and the vector conversion compute the same
 * product. */
#define SW_OPAC_SCALE (1.0f / 255.0f)

/* Floats past a scanline's last voxel that the grey compositing loop may
 * read (it takes a vector of pixels at once; kept zero). */
#define SW_SCRATCH_PAD 8

/* Per-thread scratch for compositing (decoded scanlines, run cursors). */
typedef struct sw_scratch {
    float *alpha[2], *color[2];   /* per voxel scanline: (ni + 2) and (ni + 2) * 3, padded */
    float *zero;                  /* as long as color, always 0: a missing scanline */
    int cap;                      /* ni the buffers hold */
    void *trace;                  /* the simulator's per-processor context in
                                     its traced build of the kernels; unused natively */
} sw_scratch;

typedef struct sw_frame_stats {
    uint64_t runs, voxels, pixels, skipped;   /* summed over rows */
    uint64_t warp_pixels;
} sw_frame_stats;

struct sw_renderer;
typedef void (*sw_composite_fn)(struct sw_renderer *r, sw_scratch *s, int v0, int v1);
/* Warps as called by the variants (sw_warp_impl.h): the caller's scratch
 * carries the simulator's trace context; they return the final pixels
 * sampled from the intermediate image: the warp's work count, one unit a
 * pixel whatever the traversal (band or rectangle). A final pixel set to
 * zero without sampling (outside the composited rows' columns, outside the
 * footprint) is a store, not warp work: it counts no unit, and the
 * simulator charges it as the memory references it makes. */
typedef uint64_t (*sw_warp_band_fn)(struct sw_renderer *r, sw_scratch *s, int b0, int b1);
typedef uint64_t (*sw_warp_rect_fn)(struct sw_renderer *r, sw_scratch *s, int x0, int y0, int x1, int y1);
typedef uint64_t (*sw_warp_clear_fn)(struct sw_renderer *r, sw_scratch *s, int y0, int y1);

/* Zeros around the depth-cue factors along i: the grey loop reads eight
 * factors from any voxel p in -7 .. ni - 1 without a mask. */
#define SW_DC_FRONT 8

typedef struct sw_renderer {
    sw_render_opts opts;
    int dim[3];
    double spacing[3];
    sw_rle_volume rle;
    int nch;                      /* colour channels: 1 grey, 3 rgb */
    int pstride;                  /* floats per intermediate pixel: nch + 1 */
    /* tables */
    float opac[256];
    float ctab[256 * 3];          /* unshaded colour by scalar */
    float *shade;                 /* SW_NORMAL_COUNT * 3, per frame */
    double *normals;              /* sw_normal_table (shaded scenes) */
    /* per frame */
    sw_view view;
    sw_factor f;
    const sw_rle_axis *ax;
    int *slice_ix, *slice_iy;     /* per slice k */
    float *slice_w;               /* per slice: w_b1, w_b0, w_a1, w_a0 */
    float *dc_i, *dc_j, *dc_k;    /* depth-cue factors per index (when on); factor i of axis i at
                                     dc_i[SW_DC_FRONT + i], with SW_DC_FRONT zeros before and after */
    float dc_base;
    int row_lo, row_hi;           /* rows the non-transparent volume covers */
    float *inter;                 /* ih rows of iw pixels of pstride floats */
    int32_t *links;               /* ih rows of iw + 1 skip links */
    sw_row_work *work;            /* ih rows */
    int32_t *ext;                 /* ih rows: [lo, hi) of the pixels compositing may have
                                     made non-zero (2 per row); the rest of the row is 0 */
    size_t inter_cap, links_cap, rows_cap, ext_cap, slices_cap, idx_cap;
    sw_composite_fn composite;
    sw_warp_band_fn warp_band;    /* native unless the simulator installs its traced build */
    sw_warp_rect_fn warp_rect;
    sw_warp_clear_fn warp_clear;
    float *final;                 /* image_w * image_h RGBA (premultiplied) */
    uint64_t frame;               /* frames begun */
} sw_renderer;

/* The renderer's buffers that the compositing and warp loops reach through
 * their memory hooks (SW_TRACE_R / SW_TRACE_W in sw_composite_impl.h and
 * sw_warp_impl.h), each with its current size, in a fixed order: for axes
 * 0, 1, 2 the run-length streams (run_off, vox_off, runs, vox), then inter, links, ext and final, then for axes 0, 1, 2 the
 * scanline pairs' intervals (pair_off, pairs). Buffers not allocated yet
 * (NULL or 0 bytes) are left out. The simulator builds its address map
 * from this list (machines/sim_kernels.c: one fixed simulated address per
 * buffer, so the simulated layout does not depend on the host allocator)
 * and fails a run whose hooks reach memory outside it: a buffer the loops
 * come to read or write belongs here, beside the struct. The order is part
 * of the simulated layout (it numbers the regions): add at the end. */
#define SW_RENDERER_BUFFERS_MAX 32
typedef void (*sw_buffer_fn)(void *ctx, const char *name, const void *p, size_t bytes);
/* Calls fn once per buffer; returns how many. */
int sw_renderer_buffers(const sw_renderer *r, sw_buffer_fn fn, void *ctx);

/* The compositing function for an effect combination (sw_composite.c). */
sw_composite_fn sw_composite_select(int rgb, int shaded, int depth_cue);

/* The compositing loop's build-time constants as this binary was compiled
 * (sw_composite_impl.h; `make OPT='-O2 -DSW_ROW_BLOCK=4'` changes one):
 * voxels a decode prepares ahead (SW_DECODE_AHEAD), slices the row block
 * prefetches ahead (SW_PREFETCH_SLICES, 0: none), rows a block takes
 * (SW_ROW_BLOCK). They change no image but do change timings and the
 * simulator's schedule, so every record carries them (host.build.kernel,
 * harness/sw_build_info.h). */
typedef struct sw_kernel_consts {
    int decode_ahead, prefetch_slices, row_block;
} sw_kernel_consts;
const sw_kernel_consts *sw_kernel_consts_get(void);

/* Classifies and encodes `vol` with `opts`. */
int  sw_renderer_init(sw_renderer *r, const sw_volume *vol, const sw_render_opts *opts, sw_error *err);
void sw_renderer_free(sw_renderer *r);

/* Serial per-frame set-up: factorization, shade and depth-cue tables, slice
 * offsets, covered rows, buffers. */
int  sw_render_begin_frame(sw_renderer *r, const sw_view *view, sw_error *err);

int  sw_scratch_init(sw_scratch *s, const sw_renderer *r, sw_error *err);
void sw_scratch_free(sw_scratch *s);

/* Composites intermediate rows [v0, v1) (clears them first). */
static inline void sw_composite_rows(sw_renderer *r, sw_scratch *s, int v0, int v1)
{
    r->composite(r, s, v0, v1);
}

/* Warps the final pixels whose key lies in [b0, b1): a pixel's key is
 * floor(v) of its source (u, v), clamped to [row_lo - 2, row_hi]. Keys
 * row_lo - 1 .. row_hi - 1 make the composited footprint (key k reads
 * intermediate rows k and k + 1, so the band reads rows [b0, b1]); the keys
 * row_lo - 2 and row_hi are everything outside it, exactly zero. Any
 * partition of the keys gives every final pixel exactly one owner, at every
 * view (sw_warp_impl.h: the pixels of a key range are found exactly). */
void sw_warp_band(sw_renderer *r, int b0, int b1);
/* Warps the final pixels of the rectangle [x0, x1) x [y0, y1). */
void sw_warp_rect(sw_renderer *r, int x0, int y0, int x1, int y1);
/* Zeroes the pixels of final rows [y0, y1) outside the footprint (keys
 * row_lo - 2 and row_hi): with bands over keys row_lo - 1 .. row_hi - 1,
 * the whole image. Returns the pixels zeroed. */
uint64_t sw_warp_clear(sw_renderer *r, int y0, int y1);
/* Where two bands meet inside a final row, the row's pixels change owner
 * at a multiple of 16 pixels (256 bytes: no final-image line has two
 * writers, sw_warp_impl.h), so a band of keys [b0, b1) may take pixels of
 * the next keys: it reads rows [b0, b1 + sw_warp_snap_rows(r)) (at least
 * b1 + 1) of this frame's view. */
int sw_warp_snap_rows(const sw_renderer *r);

/* The same three through r's warp functions on the caller's scratch (what
 * the variants call, so the simulator can substitute its traced build). */
static inline uint64_t sw_warp_band_on(sw_renderer *r, sw_scratch *s, int b0, int b1)
{
    return r->warp_band(r, s, b0, b1);
}
static inline uint64_t sw_warp_rect_on(sw_renderer *r, sw_scratch *s, int x0, int y0, int x1, int y1)
{
    return r->warp_rect(r, s, x0, y0, x1, y1);
}
static inline uint64_t sw_warp_clear_on(sw_renderer *r, sw_scratch *s, int y0, int y1)
{
    return r->warp_clear(r, s, y0, y1);
}

/* The whole frame on one thread: composite the covered rows, warp all. */
void sw_render_frame_serial(sw_renderer *r, sw_scratch *s);

void sw_frame_stats_sum(const sw_renderer *r, sw_frame_stats *out);

/* Animation frame n: rotation about the vertical (eye y) axis by n * step
 * degrees, applied after the start view. */
void sw_view_for_frame(const sw_view *start, double step_deg, int n, sw_view *out);

#endif
