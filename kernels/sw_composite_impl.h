/*
 * The compositing loop, specialized per effect combination (VolPack's
 * dispatch table of compositing functions). Included by sw_composite.c once
 * per combination with these macros set:
 *   SW_FN       function name
 *   SW_NCH      colour channels: 1 (grey) or 3 (rgb)
 *   SW_SHADED   colour from the per-frame shade table by normal (else by scalar)
 *   SW_DEPTHCUE multiply colour by the depth-cue factor
 * Memory-reference hooks SW_TRACE_R/W(ptr, bytes) are empty in the native
 * build; the simulator's build defines them (machines/), so the same source
 * drives both. In scope wherever a hook is used: `s` (the sw_scratch of the
 * calling processor, whose `trace` field the simulator sets) and `r`.
 *
 * Per intermediate row v, slices front to back: the two voxel scanlines
 * j1 = v - iy (weight 1 - fy) and j0 = j1 - 1 (weight fy) are walked by
 * their stored runs (sw_rle.h). The pixels to visit are the union of the two
 * scanlines' stored runs, each widened by one for the bilinear footprint
 * (grey: intervals closer than SW_UNION_GAP pixels joined, as a vector
 * covers a short gap anyway), so long transparent gaps cost nothing; grey
 * takes them SW_VW pixels at a time under a lane mask, RGB pixel by pixel.
 * Either way opaque pixels are jumped over through path-compressed skip
 * links. Voxels are read only where a non-opaque pixel needs them, so runs
 * hidden behind opaque pixels are never read: with AVX2 the grey loop reads
 * them straight into registers, eight a vector (SW_RD); otherwise they are
 * decoded (opacity, premultiplied shaded colour) lazily into a small dense
 * buffer (SW_DECODE).
 */

#ifndef SW_TRACE_R
#define SW_TRACE_R(p, n) ((void)0)
#define SW_TRACE_W(p, n) ((void)0)
#endif

#ifndef SW_COMPOSITE_COMMON
#define SW_COMPOSITE_COMMON

#include <limits.h>
#include <stddef.h>
#if defined(__AVX__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

/* A voxel scanline being decoded: its next stored run and how far its
 * voxels are decoded into buf (voxel i at a[i + 1]; a[0] = 0 pads i = -1;
 * the decode that reaches ni zeros the pad after it). Runs are (start,
 * length) pairs; the transparent voxels of a merged gap decode to zeros like
 * the gaps between runs. A pair's reads never reach below the first voxel
 * its first decode wrote, so what earlier pairs left there needs no
 * clearing. */
typedef struct sw_cursor {
    const uint16_t *run, *run_end; /* runs after [pos, end) start at run + 2 */
    const uint8_t *vox;           /* first voxel of the current run (packed, sw_rle.h) */
    int pos, end;                 /* current run [pos, end); pos = end = ni past the last */
    int dec;                      /* voxels up to dec are decoded (transparent ones as 0) */
    float *a, *c;
    float dcb;                    /* depth-cue factor of the scanline (i = 0) */
    uint32_t runs, nvox;
} sw_cursor;

/* A voxel scanline read straight into registers (grey, AVX2): its current
 * stored run [lo, hi), whose voxel lo is at vx, and the runs after it, up
 * to run_end. Past the last run lo = hi = SW_RD_END. Before the first read
 * lo = SW_RD_START, hi = lo - SW_RLE_RUN_PAD (an empty run whose pad ends
 * where the first run's voxels begin, vx): the first read moves on to the
 * first run. */
typedef struct sw_rdcur {
    const uint16_t *run, *run_end;
    const uint8_t *vx;
    int lo, hi;
} sw_rdcur;
#define SW_RD_START (INT_MIN / 2)
#define SW_RD_END (INT_MAX / 2)

/* A voxel scanline of a pair as set up: its stored runs [rl, rle) (both
 * NULL outside the slice's non-empty scanlines), its voxels and its
 * depth-cue factor. */
typedef struct sw_scan {
    int j;
    const uint16_t *rl, *rle;
    const uint8_t *vx;
    float dcb;
    uint32_t nr;                  /* stored runs */
} sw_scan;

/* Same as floor() for finite values in int range, without a libm call. */
static inline int sw_ifloor(double x)
{
    int i = (int)x;
    return i - (x < (double)i);
}

#define SW_LIKELY(x) __builtin_expect(!!(x), 1)
#define SW_UNLIKELY(x) __builtin_expect(!!(x), 0)

static inline int32_t sw_skip_find(int32_t *lk, int32_t u)
{
    while (SW_UNLIKELY(lk[u] != u)) {
        int32_t nx = lk[lk[u]];
        lk[u] = nx;
        u = nx;
    }
    return u;
}

/* SW_VW lanes of floats (GCC vector extensions): 8 where the build has
 * AVX, 4 (SSE2, every x86-64) otherwise. Lane-wise IEEE operations give
 * the bits of the scalar expressions they mirror, so the width never shows
 * in an image. */
#if defined(__AVX__)
#define SW_VW 8
#else
#define SW_VW 4
#endif
typedef float sw_vf __attribute__((vector_size(4 * SW_VW)));
typedef int32_t sw_vi __attribute__((vector_size(4 * SW_VW)));
#if SW_VW == 8
/* lane numbers as a vector; shuffle indices as lists (__builtin_shufflevector,
 * GCC >= 12 and clang) */
#define SW_LANES { 0, 1, 2, 3, 4, 5, 6, 7 }
#define SW_EVEN 0, 2, 4, 6, 8, 10, 12, 14
#define SW_ODD 1, 3, 5, 7, 9, 11, 13, 15
#define SW_ZIP_LO 0, 8, 1, 9, 2, 10, 3, 11
#define SW_ZIP_HI 4, 12, 5, 13, 6, 14, 7, 15
#else
#define SW_LANES { 0, 1, 2, 3 }
#define SW_EVEN 0, 2, 4, 6
#define SW_ODD 1, 3, 5, 7
#define SW_ZIP_LO 0, 4, 1, 5
#define SW_ZIP_HI 2, 6, 3, 7
#endif
_Static_assert(SW_VW <= SW_SCRATCH_PAD, "the decode buffers' padding covers a vector");
_Static_assert(SW_VOX_SHADED_OPACITY == 2 && SW_VOX_SCALAR_OPACITY == 0 && SW_VOX_SCALAR_SCALAR == 1,
               "the vector decode reads a shaded voxel as normal (bits 0-15), opacity (16-23) and an "
               "unshaded one as opacity (bits 0-7), scalar (8-15)");

static inline sw_vf sw_vf_load(const float *p)
{
    sw_vf v;
    memcpy(&v, p, sizeof v);
    return v;
}

static inline sw_vf sw_vf_select(sw_vi m, sw_vf a, sw_vf b)   /* m ? a : b */
{
    return (sw_vf)(((sw_vi)a & m) | ((sw_vi)b & ~m));
}

static inline unsigned sw_vi_bits(sw_vi m)
{
#if defined(__AVX__)
    return (unsigned)_mm256_movemask_ps((__m256)m);
#elif defined(__SSE2__)
    return (unsigned)_mm_movemask_ps((__m128)m);
#else
    unsigned b = 0;
    for (int l = 0; l < SW_VW; l++)
        b |= (unsigned)(m[l] != 0) << l;
    return b;
#endif
}

#if defined(__AVX2__)
/* Lane 7 of a, lanes 0..6 of b. */
static inline __m256 sw_shift1r(__m256 a, __m256 b)
{
    return _mm256_castsi256_ps(
        _mm256_alignr_epi8(_mm256_castps_si256(b), _mm256_castps_si256(_mm256_permute2f128_ps(a, b, 0x21)), 12));
}
#endif

#endif /* SW_COMPOSITE_COMMON */

#define SW_CAT2(a, b) a##b
#define SW_CAT(a, b) SW_CAT2(a, b)
#define SW_DECODE SW_CAT(SW_FN, _decode)
#define SW_SCAN SW_CAT(SW_FN, _scan)
#define SW_PSTRIDE (SW_NCH + 1)
#define SW_VB SW_VOX_BYTES(SW_SHADED)
/* Voxels from X a decode prepares (at least a vector's worth, SW_VW + 1). */
#ifndef SW_DECODE_AHEAD
#define SW_DECODE_AHEAD 8
#endif
/* Slices ahead whose voxels the row block prefetches (0: none). */
#ifndef SW_PREFETCH_SLICES
#define SW_PREFETCH_SLICES 4
#endif
/* Voxel lines of a slice ahead prefetched at once; the rest go with its
 * rows' pairs. */
#ifndef SW_PREFETCH_BURST
#define SW_PREFETCH_BURST 16
#endif
#ifndef SW_ROW_BLOCK
#define SW_ROW_BLOCK 32
#endif
/* Grey: pixel intervals of a pair whose gap is shorter than this are
 * visited as one (the vectors cross the gap's zero-opacity pixels, masked
 * out); RGB visits pixel by pixel and joins only touching intervals. */
#define SW_UNION_GAP SW_RLE_UNION_GAP   /* the encoding's pair intervals (sw_rle.h) */
#if SW_NCH == 1
#define SW_UGAP SW_UNION_GAP
#else
#define SW_UGAP 1
#endif

/* Zeros voxels [p, q) of a decode buffer (grey: whole vectors, which may
 * run past q into what the decode writes next or what no read reaches;
 * the buffers are padded for it). */
#define SW_ZERO SW_CAT(SW_FN, _zero)
static inline void SW_ZERO(float *ca, float *cc, int p, int q)
{
#if SW_NCH == 1
    for (int i = p; i < q; i += SW_VW) {
        const sw_vf z = { 0 };
        memcpy(ca + i + 1, &z, sizeof z);
        memcpy(cc + i + 1, &z, sizeof z);
    }
#else
    for (int i = p; i < q; i++) {
        ca[i + 1] = 0.0f;
        for (int ch = 0; ch < SW_NCH; ch++)
            cc[(i + 1) * SW_NCH + ch] = 0.0f;
    }
#endif
}

/* Decodes voxels [max(dec, X - 1), min(X + SW_DECODE_AHEAD, ni)) of cursor
 * cu, transparent ones as zeros. The cursor is copied into locals (the
 * buffer stores could otherwise alias it and force reloads); the grey
 * shaded build reads the compact grey table. */
static inline __attribute__((always_inline)) void SW_DECODE(const sw_renderer *r, sw_scratch *s, sw_cursor *cu, int X, int ni)
{
    (void)s;                            /* used by the traced build's hooks */
    int p = cu->dec > X - 1 ? cu->dec : X - 1;
    if (p < 0)
        p = 0;
    const int t = X + SW_DECODE_AHEAD < ni ? X + SW_DECODE_AHEAD : ni;
    const uint16_t *run = cu->run, *const run_end = cu->run_end;
    const uint8_t *vox = cu->vox;
    int pos = cu->pos, end = cu->end;
    float *const ca = cu->a, *const cc = cu->c;
    const float dcb = cu->dcb;          /* 1 unless depth-cued */
    (void)dcb;
    const float *const opac = r->opac;
#if SW_SHADED
#if SW_NCH == 1
    const float *const ctab = r->shade + 3 * SW_NORMAL_COUNT;   /* grey copy, stride 1 */
#else
    const float *const ctab = r->shade;
#endif
#else
    const float *const ctab = r->ctab;
#endif
#if SW_DEPTHCUE
    const float *const dci = r->dc_i + SW_DC_FRONT;
#endif
    uint32_t nvox = 0;
    while (p < t) {
        while (end <= p) {              /* advance to the run ending after p */
            vox += (end - pos + SW_RLE_RUN_PAD) * SW_VB;   /* the run and its pad (sw_rle.h) */
            if (SW_UNLIKELY(run_end - run <= 2)) {
                run = run_end;
                pos = end = ni;
                break;
            }
            run += 2;
            pos = run[0];
            end = pos + run[1];
        }
        const int q0 = pos < t ? (p > pos ? p : pos) : t;
        SW_ZERO(ca, cc, p, q0);         /* the gap before the run (or to t) */
        if (q0 >= t) {
            p = t;
            break;
        }
        const int q = end < t ? end : t;
        const uint8_t *vx = vox + (q0 - pos) * SW_VB;
        SW_TRACE_R(vx, (size_t)(q - q0) * SW_VB);
        nvox += (uint32_t)(q - q0);
        for (int i = q0; i < q; i++, vx += SW_VB) {
#if SW_SHADED
            const float al = opac[vx[SW_VOX_SHADED_OPACITY]];
            const unsigned nrm = (unsigned)vx[0] | (unsigned)vx[1] << 8;
#if SW_NCH == 1
            const float *col = ctab + nrm;
#else
            const float *col = ctab + 3 * nrm;
#endif
#else
            const float al = opac[vx[SW_VOX_SCALAR_OPACITY]];
            const float *col = ctab + 3 * vx[SW_VOX_SCALAR_SCALAR];
#endif
#if SW_DEPTHCUE
            const float w = al * dcb * dci[i];
#else
            const float w = al;
#endif
            ca[i + 1] = al;
            for (int ch = 0; ch < SW_NCH; ch++)
                cc[(i + 1) * SW_NCH + ch] = w * col[ch];
        }
        p = q;
    }
    if (t == ni)
        SW_ZERO(ca, cc, ni, ni + SW_VW);   /* the pad past the scanline: an earlier
                                              frame's longer scanlines may have left data */
    cu->run = run;
    cu->vox = vox;
    cu->pos = pos;
    cu->end = end;
    cu->nvox += nvox;
    cu->dec = t;
}

#if SW_NCH == 1 && defined(__AVX2__)
#define SW_DIRECT 1
_Static_assert(SW_UGAP >= 7, "an interval's eight voxels before it are zeros (its first vector's X - 1 unread)");
#define SW_RAW8 SW_CAT(SW_FN, _raw8)
#define SW_CVT8 SW_CAT(SW_FN, _cvt8)
#define SW_RD SW_CAT(SW_FN, _rd)
#define SW_RD_EDGE SW_CAT(SW_FN, _rd_edge)

/* Eight stored voxels at src, one 32-bit lane each, as stored (shaded:
 * normal in bits 0-15, opacity in 16-23; unshaded: opacity in 0-7, scalar
 * in 8-15), the rest zero. */
static inline __attribute__((always_inline)) __m256i SW_RAW8(const uint8_t *src)
{
#if SW_SHADED
    /* eight 3-byte voxels (24 of the 32 bytes read) spread to one 32-bit
     * lane each: voxels 0-3 from bytes 0-11 in the low half, 4-7 from bytes
     * 12-23 in the high half */
    const __m256i raw = _mm256_loadu_si256((const __m256i *)(const void *)src);
    return _mm256_shuffle_epi8(
        _mm256_permutevar8x32_epi32(raw, _mm256_setr_epi32(0, 1, 2, 3, 3, 4, 5, 6)),
        _mm256_setr_epi8(0, 1, 2, -1, 3, 4, 5, -1, 6, 7, 8, -1, 9, 10, 11, -1, 0, 1, 2, -1, 3, 4, 5, -1, 6, 7, 8,
                         -1, 9, 10, 11, -1));
#else
    return _mm256_cvtepu16_epi32(_mm_loadu_si128((const __m128i *)(const void *)src));
#endif
}

/* Opacity and premultiplied colour of voxels p .. p + 7 from their raw
 * lanes v (SW_RAW8), eight lanes of the scalar decode's arithmetic: the
 * opacity as r->opac[q]'s own expression (float)q * SW_OPAC_SCALE
 * (sw_render.c) lane by lane instead of a table gather (make check-fp
 * compares it with the scalar loop's table reads), the colour through a
 * table gather. With
 * `masked`, lanes outside `live` must be zero in v (they convert to zero
 * opacity and colour: entry 0 of the table times 0) and their depth-cue
 * factors are not read (p may be -1 or reach past the scanline there). */
static inline __attribute__((always_inline)) void SW_CVT8(const sw_renderer *r, __m256i v, int p, float dcb,
                                                          __m256i live, int masked, __m256 *oa, __m256 *oc)
{
    (void)dcb;
    (void)p;
    (void)live;
    (void)masked;
#if SW_SHADED
    const float *const ctab = r->shade + 3 * SW_NORMAL_COUNT;
    const __m256 al = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_srli_epi32(v, 16)), _mm256_set1_ps(SW_OPAC_SCALE));
    const __m256i ci = _mm256_and_si256(v, _mm256_set1_epi32(0xffff));
#else
    const float *const ctab = r->ctab;
    const __m256 al = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(v, _mm256_set1_epi32(0xff))),
                                    _mm256_set1_ps(SW_OPAC_SCALE));
    const __m256i ci = _mm256_mullo_epi32(_mm256_srli_epi32(v, 8), _mm256_set1_epi32(3));
#endif
    const __m256 col = _mm256_i32gather_ps(ctab, ci, 4);
#if SW_DEPTHCUE
    /* unmasked, p may be -7 .. ni - 1: the factors outside the scanline are
     * the zeros around them (SW_DC_FRONT) */
    const float *const dci = r->dc_i + SW_DC_FRONT + p;
    const __m256 dc = masked ? _mm256_maskload_ps(dci, live) : _mm256_loadu_ps(dci);
    const __m256 w = _mm256_mul_ps(_mm256_mul_ps(al, _mm256_set1_ps(dcb)), dc);
#else
    const __m256 w = al;
#endif
    *oa = al;
    *oc = _mm256_mul_ps(w, col);
}

/* SW_RD's window where stored runs may be closer than 8 (merge gaps below
 * 8 only), so a window may meet the current run and the next: blends the lanes of every run the
 * window meets, each from its own load (the runs' voxels follow one another
 * in the encoding, not at their distance). */
static __attribute__((noinline)) void SW_RD_EDGE(const sw_renderer *r, sw_scratch *s, const sw_rdcur *c, float dcb,
                                                 int p, __m256 *oa, __m256 *oc, uint32_t *nvox)
{
    (void)s;                            /* used by the traced build's hooks */
    const __m256i lane = _mm256_add_epi32(_mm256_set1_epi32(p), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    __m256i v = _mm256_setzero_si256(), live = _mm256_setzero_si256();
    const uint16_t *run = c->run;
    const uint8_t *vx = c->vx;
    int lo = c->lo, hi = c->hi;
    for (;;) {
        const __m256i in = _mm256_andnot_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(lo), lane),
                                               _mm256_cmpgt_epi32(_mm256_set1_epi32(hi), lane));
        SW_TRACE_R(vx + (size_t)(SW_MAX(p, lo) - lo) * SW_VB, (size_t)(SW_MIN(p + 8, hi) - SW_MAX(p, lo)) * SW_VB);
        v = _mm256_or_si256(v, _mm256_and_si256(SW_RAW8(vx + (ptrdiff_t)(p - lo) * SW_VB), in));
        live = _mm256_or_si256(live, in);
        if (hi >= p + 8 || run >= c->run_end)
            break;
        vx += (size_t)(hi - lo + SW_RLE_RUN_PAD) * SW_VB;
        lo = run[0];
        hi = lo + run[1];
        run += 2;
        if (lo >= p + 8)
            break;
    }
    *nvox += (uint32_t)__builtin_popcount((unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(live)));
    SW_CVT8(r, v, p, dcb, live, 1, oa, oc);
}

/* Opacity and premultiplied colour of voxels p .. p + 7 of a scanline
 * (zeros outside its stored runs), lane for lane the decode's arithmetic.
 * Calls come with non-decreasing p for a cursor: the cursor moves past the
 * runs that end at or before p, and a window that meets its run is one
 * unmasked load from the run's voxels (the pads around a stored run are
 * zeros, sw_rle.h): with stored runs at least 8 apart (`close` 0: merge gap
 * >= 8) it meets no other run. */
static inline __attribute__((always_inline)) void SW_RD(const sw_renderer *r, sw_scratch *s, sw_rdcur *c, float dcb,
                                                        int p, int close, __m256 *oa, __m256 *oc, uint32_t *nvox)
{
    (void)s;                            /* used by the traced build's hooks */
    while (SW_UNLIKELY(c->hi <= p)) {
        if (c->run >= c->run_end) {
            c->lo = c->hi = SW_RD_END;
            break;
        }
        c->vx += (size_t)(c->hi - c->lo + SW_RLE_RUN_PAD) * SW_VB;   /* the run and its pad */
        c->lo = c->run[0];
        c->hi = c->lo + c->run[1];
        c->run += 2;
    }
    if (p + 8 <= c->lo) {               /* in a gap, or past the last run */
        *oa = *oc = _mm256_setzero_ps();
        return;
    }
    if (SW_UNLIKELY(close)) {
        /* (lanes of the next run as well, where it starts inside) */
        SW_RD_EDGE(r, s, c, dcb, p, oa, oc, nvox);
        return;
    }
    const int a = SW_MAX(p, c->lo), b = SW_MIN(p + 8, c->hi);
    SW_TRACE_R(c->vx + (size_t)(a - c->lo) * SW_VB, (size_t)(b - a) * SW_VB);
    *nvox += (uint32_t)(b - a);
    SW_CVT8(r, SW_RAW8(c->vx + (ptrdiff_t)(p - c->lo) * SW_VB), p, dcb, _mm256_setzero_si256(), 0, oa, oc);
}
#else
#define SW_DIRECT 0
#endif

/* Sets up scanline (j, k) of a pair: its stored runs, voxels and
 * depth-cue factor (no runs when j is outside the slice's [jmin, jmax]). */
static inline __attribute__((always_inline)) void SW_SCAN(const sw_renderer *r, sw_scratch *s, sw_scan *c, int k,
                                                          int j, int jmin, int jmax)
{
    (void)s;                            /* used by the traced build's hooks */
    const sw_rle_axis *ax = r->ax;
    c->j = j;
    c->dcb = 1.0f;
    if (j < jmin || j > jmax) {
        c->rl = c->rle = NULL;
        c->vx = NULL;
        c->nr = 0;
        return;
    }
    const size_t scan = (size_t)k * (size_t)ax->nj + (size_t)j;
    SW_TRACE_R(&ax->run_off[scan], 2 * sizeof *ax->run_off);
    SW_TRACE_R(&ax->vox_off[scan], 2 * sizeof *ax->vox_off);
    const uint32_t r0 = ax->run_off[scan], r1 = ax->run_off[scan + 1];
    c->rl = ax->runs + 2 * (size_t)r0;
    c->rle = ax->runs + 2 * (size_t)r1;
    c->nr = r1 - r0;
    c->vx = ax->vox + ax->vox_off[scan] * SW_VB;
#if SW_DEPTHCUE
    c->dcb = r->dc_base * r->dc_k[k] * r->dc_j[j];
#else
    (void)k;
#endif
}

static void SW_FN(sw_renderer *r, sw_scratch *s, int v0, int v1)
{
    const sw_factor *f = &r->f;
    const sw_rle_axis *ax = r->ax;
    const int iw = f->iw, ni = f->ni, nj = f->nj;
    const float maxop = (float)r->opts.max_ray_opacity;
    (void)ni;
#if SW_DIRECT
    const int close = ax->merge_gap < 8;   /* stored runs may be closer than a window (SW_RD) */
#endif
    /* Rows are taken in blocks of SW_ROW_BLOCK, slice-major within a
     * block: a voxel scanline serves two consecutive rows (j1 of row v is j0
     * of row v + 1), so its second use finds it in L1. Each row still sees
     * its slices front to back with the same arithmetic: the same bits. */
    for (int vb = v0; vb < v1; vb += SW_ROW_BLOCK) {
        const int nb = v1 - vb < SW_ROW_BLOCK ? v1 - vb : SW_ROW_BLOCK;
        sw_row_work wks[SW_ROW_BLOCK];
        int done[SW_ROW_BLOCK], ndone = 0;
        int32_t elo[SW_ROW_BLOCK], ehi[SW_ROW_BLOCK];   /* r->ext of the block's rows */
        float *rows[SW_ROW_BLOCK];
        int32_t *lks[SW_ROW_BLOCK];
        for (int b = 0; b < nb; b++) {
            const int v = vb + b;
            float *row = rows[b] = r->inter + (size_t)v * (size_t)iw * SW_PSTRIDE;
            int32_t *lk = lks[b] = r->links + (size_t)v * (size_t)(iw + 1);
            memset(&wks[b], 0, sizeof wks[b]);
            done[b] = 0;
            elo[b] = iw;
            ehi[b] = 0;
            memset(row, 0, (size_t)iw * SW_PSTRIDE * sizeof(float));
            int u = 0;
            for (sw_vi uv = (sw_vi)SW_LANES; u + SW_VW <= iw + 1; u += SW_VW, uv += SW_VW)
                memcpy(lk + u, &uv, sizeof uv);
            for (; u <= iw; u++)
                lk[u] = u;
            SW_TRACE_W(row, (size_t)iw * SW_PSTRIDE * sizeof(float));
            SW_TRACE_W(lk, (size_t)(iw + 1) * sizeof(int32_t));
        }
        for (int sidx = 0, k = f->k_first; sidx < f->nk && ndone < nb; sidx++, k += f->k_step) {
            const int iy = r->slice_iy[k];
            const int jmin = ax->slice_jmin[k], jmax = ax->slice_jmax[k];
            /* the voxel lines of a slice ahead still to prefetch: [pfv, pfe),
             * pfn of them with each row of this slice (spread over the pairs,
             * not one burst: a burst stalls on the full miss queue) */
            const char *pfv = NULL, *pfe = NULL;
            ptrdiff_t pfn = 0;
#if SW_PREFETCH_SLICES > 0
            if (sidx + SW_PREFETCH_SLICES < f->nk) {
                /* the block's scanlines of a slice ahead are contiguous in the
                 * encoded volume: ask for their voxels and runs now, so the
                 * reads there do not wait on memory (the pairs' own order
                 * defeats the hardware prefetchers) */
                const int kp = k + SW_PREFETCH_SLICES * f->k_step, iyp = r->slice_iy[kp];
                const int ja = SW_MAX(vb - iyp - 1, ax->slice_jmin[kp]), jb = SW_MIN(vb + nb - iyp, ax->slice_jmax[kp]);
                if (ja <= jb) {
                    const size_t sa = (size_t)kp * (size_t)nj + (size_t)ja, sb = (size_t)kp * (size_t)nj + (size_t)jb + 1;
                    const char *va = (const char *)(ax->vox + ax->vox_off[sa] * SW_VB),
                               *ve = (const char *)(ax->vox + ax->vox_off[sb] * SW_VB);
                    for (const char *vq = va + 64 * SW_PREFETCH_BURST; va < ve && va < vq; va += 64)
                        __builtin_prefetch(va, 0, 3);
                    pfv = va;
                    pfe = ve;
                    pfn = 64 * ((ve - va) / (64 * (nb + 1)) + 1);
                    const char *ra_ = (const char *)(ax->runs + 2 * ax->run_off[sa]), *re_ = (const char *)(ax->runs + 2 * ax->run_off[sb]);
                    for (; ra_ < re_; ra_ += 64)
                        __builtin_prefetch(ra_, 0, 3);
                }
                if (sidx + 2 * SW_PREFETCH_SLICES < f->nk) {
                    /* and, twice as far ahead, the scanline offsets and
                     * bounds the prefetch above and the pairs will read */
                    const int kq = k + 2 * SW_PREFETCH_SLICES * f->k_step;
                    const int jq = SW_MIN(SW_MAX(vb - r->slice_iy[kq] - 1, 0), nj - 1), jq2 = SW_MIN(jq + nb + 1, nj);
                    const size_t sq = (size_t)kq * (size_t)nj + (size_t)jq, sq2 = (size_t)kq * (size_t)nj + (size_t)jq2;
                    __builtin_prefetch(&ax->vox_off[sq], 0, 3);
                    __builtin_prefetch(&ax->vox_off[sq2], 0, 3);
                    __builtin_prefetch(&ax->run_off[sq], 0, 3);
                    __builtin_prefetch(&ax->run_off[sq2], 0, 3);
                    __builtin_prefetch(&ax->pair_off[(size_t)kq * (size_t)(nj + 1) + (size_t)jq], 0, 3);
                }
            }
#endif
            /* the block's rows that meet the slice's scanlines: j1 or j0 = v - iy - 1
             * in [jmin, jmax]; a scanline's set-up (runs, voxels, extent) serves
             * row b as j1 and row b + 1 as j0 */
            const int b_lo = SW_MAX(0, jmin + iy - vb), b_hi = SW_MIN(nb, jmax + iy + 2 - vb);
            sw_scan ring[2];            /* the pair's two set-ups; ring[last]: the last one made */
            int last = 0;
            ring[0].j = INT_MIN;
            for (int b = b_lo; b < b_hi; b++) {
                if (SW_UNLIKELY(pfv < pfe)) {
                    const char *const pq_ = pfe - pfv > pfn ? pfv + pfn : pfe;
                    do {
                        __builtin_prefetch(pfv, 0, 3);
                        pfv += 64;
                    } while (pfv < pq_);
                }
                if (SW_UNLIKELY(done[b]))
                    continue;
                const int v = vb + b;
                float *const row = rows[b];
                int32_t *const lk = lks[b];
                sw_row_work *const wk = &wks[b];
                const int j1 = v - iy, j0 = j1 - 1;
                /* the pair's intervals (sw_rle.h); skip the pair when all the
                 * pixels they span are already opaque, before any set-up */
                const size_t pq = (size_t)k * (size_t)(nj + 1) + (size_t)j1;
                SW_TRACE_R(&ax->pair_off[pq], 2 * sizeof *ax->pair_off);
                const uint16_t *iv = ax->pairs + 2 * (size_t)ax->pair_off[pq];
                const uint16_t *const ive = ax->pairs + 2 * (size_t)ax->pair_off[pq + 1];
                if (iv == ive)
                    continue;
                SW_TRACE_R(iv, (size_t)(ive - iv) * sizeof *iv);
                const int ix = r->slice_ix[k];
                const int xlo = iv[0], xhi = ive[-1] + 1;
                SW_TRACE_R(&lk[xlo + ix], sizeof(int32_t));
                /* u: the first clear pixel at or after some pixel before the
                 * next interval's start, carried from interval to interval
                 * (the walk below ends an interval with u found from at most
                 * SW_UGAP - 1 past its end, before the next interval's
                 * start), so where it is at or past an interval's start it is
                 * that interval's first clear pixel without a find of its
                 * own, and an interval it has passed is all opaque */
                int32_t u = sw_skip_find(lk, xlo + ix);
                if (u >= xhi + ix) {
                    /* (where the whole row is opaque, the row is done: a row
                     * that is, is first seen here, at its next pair with
                     * pixels to visit) */
                    if (SW_UNLIKELY(sw_skip_find(lk, 0) >= iw)) {
                        done[b] = 1;
                        ndone++;
                        continue;
                    }
                    wk->skipped += (uint32_t)(xhi - xlo);
                    continue;
                }
                /* the two scanlines (j0, j1; no runs when outside the slice's):
                 * j0 is the last row's j1 when that row was set up */
                const sw_scan *s0, *s1;
                if (ring[last].j == j0) {
                    s0 = &ring[last];
                    last ^= 1;
                } else {
                    SW_SCAN(r, s, &ring[0], k, j0, jmin, jmax);
                    s0 = &ring[0];
                    last = 1;
                }
                SW_SCAN(r, s, &ring[last], k, j1, jmin, jmax);
                s1 = &ring[last];
                const sw_scan *const sp[2] = { s0, s1 };
                /* the pair writes only pixels [xlo + ix, xhi + ix) (the grey
                 * loop's whole vectors past them store what was there) */
                elo[b] = SW_MIN(elo[b], xlo + ix);
                ehi[b] = SW_MAX(ehi[b], xhi + ix);
                const float *w = r->slice_w + 4 * k;
                const uint16_t *const rl[2] = { sp[0]->rl, sp[1]->rl }, *const rle[2] = { sp[0]->rle, sp[1]->rle };
                const uint8_t *const vx0[2] = { sp[0]->vx, sp[1]->vx };
                const float dcb[2] = { sp[0]->dcb, sp[1]->dcb };
                wk->runs += s0->nr + s1->nr;
                for (int h = 0; h < 2; h++)
                    if (rl[h])
                        SW_TRACE_R(rl[h], (size_t)(rle[h] - rl[h]) * sizeof *rl[h]);   /* the union walk reads them */
                const float wb1 = w[0], wb0 = w[1], wa1 = w[2], wa0 = w[3];
                uint32_t nvox = 0, npix = 0;    /* the pair's counts, added to wk at its end */
#if SW_DIRECT
                /* both scanlines read into registers (SW_RD), each vector's
                 * eight voxels kept for the next vector (kx: their first, the
                 * same for both: they are read at the same X) */
                sw_rdcur dr[2];
                int kx;
                __m256 ka[2], kc[2];
                for (int h = 0; h < 2; h++) {
                    dr[h].run = rl[h];
                    dr[h].run_end = rle[h];
                    dr[h].vx = vx0[h];
                    dr[h].lo = SW_RD_START;
                    dr[h].hi = SW_RD_START - SW_RLE_RUN_PAD;
                }
#else
                sw_cursor cu[2];                /* decode cursors */
                for (int h = 0; h < 2; h++) {
                    sw_cursor *c = &cu[h];
                    c->a = s->alpha[h];
                    c->c = s->color[h];
                    c->nvox = 0;
                    c->dcb = dcb[h];
                    c->dec = 0;
                    c->vox = vx0[h];
                    c->run = rl[h];
                    c->run_end = rle[h];
                    if (!rl[h]) {
                        c->a = s->zero;         /* never decoded: reads zeros */
                        c->c = s->zero;
                        c->dec = ni + 2;
                        c->pos = c->end = ni;
                    } else if (rl[h] == rle[h]) {
                        c->pos = c->end = ni;
                    } else {
                        c->pos = c->run[0];
                        c->end = c->pos + c->run[1];
                    }
                }
                const float *A = cu[0].a, *B = cu[1].a, *CA = cu[0].c, *CB = cu[1].c;
#endif
#if SW_NCH == 1
                /* the pair's intervals, computed with the encoding: the union of
                 * the two scanlines' stored runs, each widened by one voxel,
                 * joined where closer than SW_UGAP */
                for (; iv < ive; iv += 2) {
                    const int xa = iv[0], xb = iv[1] + 1;
#else
                /* walk the union of the two scanlines' stored runs, each widened
                 * by one voxel, joining touching intervals */
                const uint16_t *ra = rl[0], *rb = rl[1];
                int xa, xb;
                while (sw_rle_union_next(&ra, rle[0], &rb, rle[1], SW_UGAP, &xa, &xb)) {
#endif
                    /* the interval's pixels are skipped (opaque) but for those
                     * seen clear */
                    const int32_t ua = xa + ix, ue = xb + ix;
                    if (u < ua) {
                        SW_TRACE_R(&lk[ua], sizeof(int32_t));
                        u = sw_skip_find(lk, ua);
                    }
                    if (u >= ue) {              /* all opaque */
                        wk->skipped += (uint32_t)(ue - ua);
                        continue;
                    }
                    uint32_t seen = 0;
#if SW_DIRECT
                    /* voxels xa - 8 .. xa - 1 of both scanlines are zeros (the
                     * runs before the interval end at least SW_UGAP + 1 before
                     * it): kept as the vector before a start at xa, unread */
                    kx = xa - 8;
                    for (int h = 0; h < 2; h++)
                        ka[h] = kc[h] = _mm256_setzero_ps();
#endif
                    do {
#if SW_DIRECT
                        /* a pixel shortly after the last vector's end (or the
                         * interval's start): the vector starts there instead,
                         * right after the last one, and keeps its voxels (no
                         * read of the eight before); the pixels in between were
                         * skipped as opaque (masked out); unsigned: kx may be INT_MIN */
                        if ((unsigned)(u - ix) - (unsigned)kx - 8u < SW_VW && SW_LIKELY(kx + 8 + ix + SW_VW <= iw))
                            u = kx + 8 + ix;
                        else if (SW_LIKELY(u + SW_VW <= iw))
                            u--;        /* further on: the vector starts one before, at a
                                           skipped (opaque) pixel, so the voxel before
                                           the vector (lane 0's left one) is not needed */
#endif
                        const int X = u - ix;
#if SW_NCH == 1
                        if (SW_LIKELY(u + SW_VW <= iw)) {
                            /* pixels [u, u + SW_VW): those inside the interval,
                             * not opaque, with some opacity; per lane the scalar
                             * pixel's arithmetic below */
#if SW_DIRECT
                            sw_vf P[2], Q[2], PC[2], QC[2];
                            const int kept = kx == X - 8;
                            kx = X;
                            _Pragma("GCC unroll 2")
                            for (int h = 0; h < 2; h++) {
                                /* Q: voxels X .. X + 7; P: X - 1 .. X + 6, lane 0 the
                                 * last of the eight before: kept from the last vector
                                 * (zeros at an interval's start), else not needed
                                 * (lane 0 is a skipped pixel, masked out: above) */
                                __m256 qa, qc, ba, bc;
                                if (kept) {
                                    ba = ka[h];
                                    bc = kc[h];
                                } else {
                                    ba = bc = _mm256_setzero_ps();
                                }
                                SW_RD(r, s, &dr[h], dcb[h], X, close, &qa, &qc, &nvox);
                                ka[h] = qa;
                                kc[h] = qc;
                                Q[h] = (sw_vf)qa;
                                QC[h] = (sw_vf)qc;
                                P[h] = (sw_vf)sw_shift1r(ba, qa);
                                PC[h] = (sw_vf)sw_shift1r(bc, qc);
                            }
                            const sw_vf al = wb1 * Q[1] + wb0 * P[1] + wa1 * Q[0] + wa0 * P[0];
#else
                            const int need = SW_MIN(X + SW_VW, ni);
                            if (cu[0].dec < need)
                                SW_DECODE(r, s, &cu[0], X, ni);
                            if (cu[1].dec < need)
                                SW_DECODE(r, s, &cu[1], X, ni);
                            const sw_vf al = wb1 * sw_vf_load(B + X + 1) + wb0 * sw_vf_load(B + X) +
                                             wa1 * sw_vf_load(A + X + 1) + wa0 * sw_vf_load(A + X);
#endif
                            float *px = row + (size_t)u * 2;
                            SW_TRACE_R(px, 2 * SW_VW * sizeof(float));
                            const sw_vf lo = sw_vf_load(px), hi = sw_vf_load(px + SW_VW);
                            const sw_vf pa = __builtin_shufflevector(lo, hi, SW_ODD);
                            const sw_vi in = (sw_vi)SW_LANES < (ue - u), clear = pa < maxop;
                            const sw_vi m = in & clear & (al > 0.0f);
                            const unsigned bits = sw_vi_bits(m);
                            seen += (uint32_t)__builtin_popcount(sw_vi_bits(in & clear));
                            if (SW_LIKELY(bits)) {
#if SW_DIRECT
                                const sw_vf cl = wb1 * QC[1] + wb0 * PC[1] + wa1 * QC[0] + wa0 * PC[0];
#else
                                const sw_vf cl = wb1 * sw_vf_load(CB + X + 1) + wb0 * sw_vf_load(CB + X) +
                                                 wa1 * sw_vf_load(CA + X + 1) + wa0 * sw_vf_load(CA + X);
#endif
                                const sw_vf pc = __builtin_shufflevector(lo, hi, SW_EVEN);
                                const sw_vf t = 1.0f - pa;
                                sw_vf na_ = pa + t * al;
                                na_ = sw_vf_select(na_ > 1.0f, (sw_vf){ 0 } + 1.0f, na_);
                                const sw_vf nc = sw_vf_select(m, pc + t * cl, pc);
                                const sw_vf nal = sw_vf_select(m, na_, pa);
                                const sw_vf o0 = __builtin_shufflevector(nc, nal, SW_ZIP_LO);
                                const sw_vf o1 = __builtin_shufflevector(nc, nal, SW_ZIP_HI);
                                SW_TRACE_W(px, 2 * SW_VW * sizeof(float));
                                memcpy(px, &o0, sizeof o0);
                                memcpy(px + SW_VW, &o1, sizeof o1);
                                npix += (uint32_t)__builtin_popcount(bits);
                                /* a pixel turned opaque links past the opaque lanes
                                 * after it (those already opaque, those turned now):
                                 * shorter chains for the finds to walk */
#if SW_DIRECT
                                /* all lanes at once: each lane's next clear lane (8:
                                 * none) is the lowest of the clear lanes' bits above
                                 * it, found as a float's exponent; one masked store
                                 * (docs/renderer.md: faster than the lane loop) */
                                const sw_vi opq = m & (na_ >= maxop);
                                if (SW_UNLIKELY(sw_vi_bits(opq))) {
                                    const sw_vi stop = (sw_vi){ 0 } + (int32_t)(sw_vi_bits(clear & ~opq) | (1u << SW_VW));
                                    const sw_vi after = stop & ~((2 << (sw_vi)SW_LANES) - 1);
                                    const sw_vi low = after & -after;
                                    const sw_vi nxt = ((sw_vi)__builtin_convertvector(low, sw_vf) >> 23) - 127 + u;
                                    _mm256_maskstore_epi32(lk + u, (__m256i)opq, (__m256i)nxt);
                                }
#else
                                unsigned ob = bits & sw_vi_bits(na_ >= maxop);
                                if (SW_UNLIKELY(ob)) {
                                    const unsigned clr = (sw_vi_bits(clear) & ~ob) | (1u << SW_VW);
                                    do {
                                        const int l = __builtin_ctz(ob);
                                        lk[u + l] = u + __builtin_ctz(clr & (~1u << l));
                                        ob &= ob - 1;
                                    } while (ob);
                                }
#endif
                            }
                            u += SW_VW;
                            if (u >= ue)
                                break;          /* (u before the next interval: it finds its own) */
                            SW_TRACE_R(&lk[u], sizeof(int32_t));
                            u = sw_skip_find(lk, u);
                            continue;
                        }
                        /* the row's last few pixels: one at a time */
#endif
                        seen++;
#if SW_DIRECT
                        /* voxels X - 1 and X of both scanlines (lanes 0, 1) */
                        float A[2], B[2], CA[2], CB[2];
                        {
                            __m256 a_, c_;
                            float ta[8], tc[8];
                            SW_RD(r, s, &dr[0], dcb[0], X - 1, close, &a_, &c_, &nvox);
                            _mm256_storeu_ps(ta, a_);
                            _mm256_storeu_ps(tc, c_);
                            A[0] = ta[0]; A[1] = ta[1]; CA[0] = tc[0]; CA[1] = tc[1];
                            SW_RD(r, s, &dr[1], dcb[1], X - 1, close, &a_, &c_, &nvox);
                            _mm256_storeu_ps(ta, a_);
                            _mm256_storeu_ps(tc, c_);
                            B[0] = ta[0]; B[1] = ta[1]; CB[0] = tc[0]; CB[1] = tc[1];
                            kx = INT_MIN;
                        }
                        const int xo = X;           /* A[X - xo], A[X + 1 - xo]: voxels X - 1, X (as the decode buffer's A[X], A[X + 1]) */
#else
                        if (X >= cu[0].dec)
                            SW_DECODE(r, s, &cu[0], X, ni);
                        if (X >= cu[1].dec)
                            SW_DECODE(r, s, &cu[1], X, ni);
                        const int xo = 0;
#endif
                        const float al = wb1 * B[X + 1 - xo] + wb0 * B[X - xo] + wa1 * A[X + 1 - xo] + wa0 * A[X - xo];
                        if (al > 0.0f) {
                            float *px = row + (size_t)u * SW_PSTRIDE;
                            SW_TRACE_W(px, SW_PSTRIDE * sizeof(float));
                            const float t = 1.0f - px[SW_NCH];
                            for (int ch = 0; ch < SW_NCH; ch++) {
                                float cl = wb1 * CB[(X + 1 - xo) * SW_NCH + ch] + wb0 * CB[(X - xo) * SW_NCH + ch] +
                                           wa1 * CA[(X + 1 - xo) * SW_NCH + ch] + wa0 * CA[(X - xo) * SW_NCH + ch];
                                px[ch] += t * cl;
                            }
                            float na_ = px[SW_NCH] + t * al;
                            if (na_ > 1.0f)
                                na_ = 1.0f;
                            px[SW_NCH] = na_;
                            npix++;
                            if (na_ >= maxop)
                                lk[u] = u + 1;
                        }
                        SW_TRACE_R(&lk[u + 1], sizeof(int32_t));
                        u = sw_skip_find(lk, u + 1);
                    } while (u < ue);
                    wk->skipped += (uint32_t)(ue - ua) - seen;
                }
#if !SW_DIRECT
                nvox = cu[0].nvox + cu[1].nvox;
#endif
                wk->voxels += nvox;
                wk->pixels += npix;
            }
            for (; pfv < pfe; pfv += 64)
                __builtin_prefetch(pfv, 0, 3);
        }
        for (int b = 0; b < nb; b++) {
            r->work[vb + b] = wks[b];
            r->ext[2 * (vb + b)] = elo[b];
            r->ext[2 * (vb + b) + 1] = ehi[b];
        }
        SW_TRACE_W(&r->ext[2 * vb], 2 * (size_t)nb * sizeof(int32_t));
    }
}

#undef SW_DECODE
#undef SW_SCAN
#undef SW_ZERO
#undef SW_RAW8
#undef SW_CVT8
#undef SW_RD
#undef SW_RD_EDGE
#undef SW_DIRECT
#undef SW_PSTRIDE
#undef SW_VB
#undef SW_UGAP
