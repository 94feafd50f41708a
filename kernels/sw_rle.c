#include "sw_rle.h"

#include <string.h>

static void axis_free(sw_rle_axis *a)
{
    sw_free(a->run_off);
    sw_free(a->vox_off);
    sw_free(a->runs);
    sw_free(a->vox);
    sw_free(a->pair_off);
    sw_free(a->pairs);
    sw_free(a->slice_jmin);
    sw_free(a->slice_jmax);
    memset(a, 0, sizeof *a);
}

/* Stores voxel v at d in the packed format of sw_rle.h. */
static void vox_pack(uint8_t *d, const sw_voxel *v, int shaded)
{
    if (shaded) {
        d[0] = (uint8_t)(v->normal & 0xff);
        d[1] = (uint8_t)(v->normal >> 8);
        d[SW_VOX_SHADED_OPACITY] = v->opacity;
    } else {
        d[SW_VOX_SCALAR_OPACITY] = v->opacity;
        d[SW_VOX_SCALAR_SCALAR] = v->scalar;
    }
}

/* Scanline (j, k): n non-transparent voxels in nr runs, stored as ns runs of nstored voxels with gaps
 * shorter than gap merged, those of SW_RLE_MERGE_WINDOW or more only after a
 * stored run of mrun voxels or more (each run's voxels followed by SW_RLE_RUN_PAD
 * zeros, not counted in nstored). With `run` / `vox` non-NULL, also writes
 * the stored runs and packs their voxels (merged gaps and pads as the zeros
 * already there). */
static void scan_encode(const sw_voxel *p, size_t si, int ni, int gap, int mrun, int shaded, int vbytes, uint16_t *run,
                        uint8_t *vox, uint64_t *n, uint64_t *nr, uint64_t *ns, uint64_t *nstored)
{
    *n = *nr = *ns = *nstored = 0;
    int s0 = -1, s1 = -1;            /* the stored run being built: [s0, s1) */
    for (int i = 0; i < ni;) {
        while (i < ni && p[(size_t)i * si].opacity == 0)
            i++;
        if (i >= ni)
            break;
        const int start = i;
        while (i < ni && p[(size_t)i * si].opacity != 0)
            i++;
        *n += (uint64_t)(i - start);
        (*nr)++;
        if (s0 >= 0 && start - s1 < gap &&
            (start - s1 < SW_RLE_MERGE_WINDOW || s1 - s0 >= mrun)) {   /* merge across the gap */
            s1 = i;
        } else {
            if (s0 >= 0) {
                if (run) {
                    *run++ = (uint16_t)s0;
                    *run++ = (uint16_t)(s1 - s0);
                }
                (*ns)++;
                *nstored += (uint64_t)(s1 - s0);
            }
            s0 = start;
            s1 = i;
        }
        if (vox)
            for (int q = start; q < i; q++)
                vox_pack(vox + (size_t)(*nstored + *ns * SW_RLE_RUN_PAD + (uint64_t)(q - s0)) * (size_t)vbytes,
                         &p[(size_t)q * si], shaded);
    }
    if (s0 >= 0) {
        if (run) {
            *run++ = (uint16_t)s0;
            *run++ = (uint16_t)(s1 - s0);
        }
        (*ns)++;
        *nstored += (uint64_t)(s1 - s0);
    }
}

/* The intervals of the scanline pair with runs [ra, rae) and [rb, rbe) (see
 * SW_RLE_UNION_GAP) written to out, two numbers each; returns how many. */
static size_t pair_union(const uint16_t *ra, const uint16_t *rae, const uint16_t *rb, const uint16_t *rbe,
                         uint16_t *out)
{
    size_t n = 0;
    int xa, xb;
    while (sw_rle_union_next(&ra, rae, &rb, rbe, SW_RLE_UNION_GAP, &xa, &xb)) {
        out[2 * n] = (uint16_t)xa;
        out[2 * n + 1] = (uint16_t)(xb - 1);   /* <= ni - 1 + 1: fits 16 bits */
        n++;
    }
    return n;
}

/* Every slice's scanline pairs (j - 1, j), j = 0 .. nj, from the stored
 * runs: at most one interval per run of the two scanlines. */
static int pairs_build(sw_rle_axis *a, sw_error *err)
{
    const size_t nj = (size_t)a->nj, np = (size_t)a->nk * (nj + 1);
    if (a->nruns > UINT32_MAX / 2)   /* every run is in two pairs */
        return sw_error_set(err, "more than %u scanline-pair intervals along this axis", (unsigned)UINT32_MAX);
    a->pair_off = sw_malloc(np + 1, sizeof *a->pair_off, err);
    a->pairs = sw_malloc(a->nruns ? 4 * a->nruns : 1, sizeof *a->pairs, err);
    if (!a->pair_off || !a->pairs)
        return -1;
    size_t n = 0;
    for (size_t k = 0; k < (size_t)a->nk; k++)
        for (size_t j = 0; j <= nj; j++) {
            const uint16_t *r[2][2] = { { NULL, NULL }, { NULL, NULL } };
            for (int h = 0; h < 2; h++) {
                if ((h == 0 && j == 0) || (h == 1 && j == nj))
                    continue;
                const size_t scan = k * nj + j - 1 + (size_t)h;
                r[h][0] = a->runs + 2 * (size_t)a->run_off[scan];
                r[h][1] = a->runs + 2 * (size_t)a->run_off[scan + 1];
            }
            a->pair_off[k * (nj + 1) + j] = (uint32_t)n;
            n += pair_union(r[0][0], r[0][1], r[1][0], r[1][1], a->pairs + 2 * n);
        }
    a->pair_off[np] = (uint32_t)n;
    a->npairs = n;
    return 0;
}

/* Slices k0 .. k0 + kb - 1 of axis c (kb <= SW_RLE_GATHER) gathered into
 * buf, each slice's scanlines contiguous: voxel (i, j) of slice k0 + kk at
 * buf[(kk * nj + j) * ni + i]. Along an axis whose scanlines are strided in
 * the dense volume, the passes below read a slice this way instead of a
 * voxel a cache line: the reads follow the volume's stride-1 direction
 * (x), the writes a few sequential streams. */
#define SW_RLE_GATHER 16
static void slices_gather(sw_voxel *buf, const sw_voxel *dense, int k0, int kb, int ni, int nj, size_t si,
                          size_t sj, size_t sk)
{
    if (sj == 1) {              /* j along x: each row of j is contiguous */
        for (int kk = 0; kk < kb; kk++) {
            const sw_voxel *s = dense + (size_t)(k0 + kk) * sk;
            sw_voxel *d = buf + (size_t)kk * (size_t)nj * (size_t)ni;
            for (int i = 0; i < ni; i++)
                for (int j = 0; j < nj; j++)
                    d[(size_t)j * (size_t)ni + (size_t)i] = s[(size_t)i * si + (size_t)j];
        }
    } else {                    /* k along x: kb neighbouring slices share each line */
        const size_t plane = (size_t)nj * (size_t)ni;
        for (int j = 0; j < nj; j++)
            for (int i = 0; i < ni; i++) {
                const sw_voxel *s = dense + (size_t)k0 * sk + (size_t)j * sj + (size_t)i * si;
                sw_voxel *d = buf + (size_t)j * (size_t)ni + (size_t)i;
                for (int kk = 0; kk < kb; kk++)
                    d[(size_t)kk * plane] = s[(size_t)kk * sk];
            }
    }
}

/* Slice k's voxel (0, 0) and its scanline strides (*psi along i, *psj from
 * one scanline to the next): in the dense volume when its scanlines are
 * contiguous there, else in buf, refilled (slices_gather) when k leaves the
 * gathered block [*k0, *k0 + SW_RLE_GATHER). */
static const sw_voxel *slice_at(sw_voxel *buf, int *k0, const sw_voxel *dense, int k, int ni, int nj, int nk,
                                size_t si, size_t sj, size_t sk, size_t *psi, size_t *psj)
{
    if (!buf) {
        *psi = si;
        *psj = sj;
        return dense + (size_t)k * sk;
    }
    if (k < *k0 || k >= *k0 + SW_RLE_GATHER) {
        *k0 = k;
        slices_gather(buf, dense, k, SW_MIN(SW_RLE_GATHER, nk - k), ni, nj, si, sj, sk);
    }
    *psi = 1;
    *psj = (size_t)ni;
    return buf + (size_t)(k - *k0) * (size_t)nj * (size_t)ni;
}

/* Two passes over the scanlines: count each one's stored runs and voxels
 * (the offsets), then fill. Slices of an axis whose scanlines are strided
 * in the volume are read gathered (slice_at). */
static int axis_build(sw_rle_axis *a, int c, const sw_voxel *dense, const int dim[3], int shaded, int merge_gap,
                      int merge_run, sw_error *err)
{
    const int ia = sw_axis_i(c), ja = sw_axis_j(c);
    const int ni = dim[ia], nj = dim[ja], nk = dim[c];
    size_t stride[3] = { 1, (size_t)dim[0], (size_t)dim[0] * (size_t)dim[1] };
    const size_t si = stride[ia], sj = stride[ja], sk = stride[c];
    const size_t nscan = (size_t)nj * (size_t)nk;
    memset(a, 0, sizeof *a);
    a->axis = c;
    a->vbytes = SW_VOX_BYTES(shaded);
    a->ni = ni;
    a->nj = nj;
    a->nk = nk;
    a->merge_gap = merge_gap < 1 ? 1 : merge_gap;
    a->merge_run = merge_run < 0 ? 0 : merge_run;
    a->run_off = sw_malloc(nscan + 1, sizeof *a->run_off, err);
    a->vox_off = sw_malloc(nscan + 1, sizeof *a->vox_off, err);
    a->slice_jmin = sw_malloc((size_t)nk, sizeof(int), err);
    a->slice_jmax = sw_malloc((size_t)nk, sizeof(int), err);
    const int gather = si != 1;
    sw_voxel *buf = gather ? sw_malloc((size_t)SW_RLE_GATHER * (size_t)ni * (size_t)nj, sizeof *buf, err) : NULL;
    int k0 = -SW_RLE_GATHER;
    size_t psi, psj;
    if (!a->run_off || !a->vox_off || !a->slice_jmin || !a->slice_jmax || (gather && !buf))
        goto fail;
    if (merge_run == SW_RLE_MERGE_AXIS) {
        /* the axis's choice (sw_rle.h) by how many times its non-transparent
         * voxels merging every gap below the merge gap stores */
        uint64_t tv = 0, ts = 0;
        for (int k = 0; k < nk; k++) {
            const sw_voxel *slice = slice_at(buf, &k0, dense, k, ni, nj, nk, si, sj, sk, &psi, &psj);
            for (int j = 0; j < nj; j++) {
                uint64_t n, r, sr, stored;
                scan_encode(slice + (size_t)j * psj, psi, ni, a->merge_gap, 0, shaded, a->vbytes, NULL, NULL,
                            &n, &r, &sr, &stored);
                tv += n;
                ts += stored;
            }
        }
        a->merge_run = 0;
        if (100 * ts > SW_RLE_SPARSE_PCT * tv)
            a->merge_run = SW_RLE_MERGE_RUN;
        else if (100 * ts > SW_RLE_SHORT_PCT * tv && a->merge_gap > SW_RLE_MERGE_GAP_SHORT)
            a->merge_gap = SW_RLE_MERGE_GAP_SHORT;
    }
    uint64_t nr = 0, nvr = 0, nv = 0, nst = 0, ns = SW_RLE_VOX_FRONT;
    for (int k = 0; k < nk; k++) {
        a->slice_jmin[k] = nj;
        a->slice_jmax[k] = -1;
        const sw_voxel *slice = slice_at(buf, &k0, dense, k, ni, nj, nk, si, sj, sk, &psi, &psj);
        for (int j = 0; j < nj; j++) {
            const size_t scan = (size_t)k * (size_t)nj + (size_t)j;
            uint64_t n, r, sr, stored;
            scan_encode(slice + (size_t)j * psj, psi, ni, a->merge_gap, a->merge_run, shaded, a->vbytes, NULL, NULL,
                        &n, &r, &sr, &stored);
            const uint64_t slots = stored + sr * SW_RLE_RUN_PAD;   /* with the runs' pads */
            if (slots > UINT32_MAX - ns || sr > UINT32_MAX - nr) {
                sw_error_set(err, "more than %u stored voxels or runs along this axis: more than the encoding's "
                             "32-bit scanline offsets hold", (unsigned)UINT32_MAX);
                goto fail;
            }
            a->run_off[scan] = (uint32_t)nr;
            a->vox_off[scan] = (uint32_t)ns;
            nr += sr;
            nvr += r;
            nv += n;
            ns += slots;
            nst += stored;
            if (r > 0) {
                if (j < a->slice_jmin[k]) a->slice_jmin[k] = j;
                if (j > a->slice_jmax[k]) a->slice_jmax[k] = j;
            }
        }
    }
    a->run_off[nscan] = (uint32_t)nr;
    a->vox_off[nscan] = (uint32_t)ns;
    a->nruns = nr;
    a->nvruns = nvr;
    a->nvox = nv;
    a->nstored = nst;
    a->runs = sw_malloc(nr ? 2 * nr : 1, sizeof *a->runs, err);
    a->vox = sw_calloc(ns * (uint64_t)a->vbytes + SW_RLE_VOX_PAD, 1, err);
    if (!a->runs || !a->vox)
        goto fail;
    k0 = -SW_RLE_GATHER;
    for (int k = 0; k < nk; k++) {
        const sw_voxel *slice = slice_at(buf, &k0, dense, k, ni, nj, nk, si, sj, sk, &psi, &psj);
        for (int j = 0; j < nj; j++) {
            const size_t scan = (size_t)k * (size_t)nj + (size_t)j;
            uint64_t n, r, sr, stored;
            scan_encode(slice + (size_t)j * psj, psi, ni, a->merge_gap, a->merge_run, shaded, a->vbytes,
                        a->runs + 2 * (size_t)a->run_off[scan], a->vox + (size_t)a->vox_off[scan] * (size_t)a->vbytes,
                        &n, &r, &sr, &stored);
        }
    }
    sw_free(buf);
    buf = NULL;
    if (pairs_build(a, err) != 0)
        goto fail;
    return 0;
fail:
    sw_free(buf);
    axis_free(a);
    return -1;
}

int sw_rle_build(sw_rle_volume *r, const sw_voxel *dense, const int dim[3],
                 const double spacing[3], int shaded, int merge_gap, int merge_run, sw_error *err)
{
    memset(r, 0, sizeof *r);
    for (int a = 0; a < 3; a++) {
        if (dim[a] < 1)
            return sw_error_set(err, "cannot encode a volume with dimension %c = %d", "xyz"[a], dim[a]);
        r->dim[a] = dim[a];
        r->spacing[a] = spacing[a];
    }
    for (int c = 0; c < 3; c++) {
        if (axis_build(&r->axis[c], c, dense, dim, shaded, merge_gap, merge_run, err) != 0) {
            sw_rle_free(r);
            return sw_error_prefix(err, "run-length encoding along %c", "xyz"[c]);
        }
    }
    r->nonempty = r->axis[2].nvox;
    return 0;
}

void sw_rle_free(sw_rle_volume *r)
{
    for (int c = 0; c < 3; c++)
        axis_free(&r->axis[c]);
}

size_t sw_rle_axis_bytes(const sw_rle_axis *a)
{
    size_t nscan = (size_t)a->nj * (size_t)a->nk + 1;
    return nscan * 2 * sizeof(uint32_t) + a->nruns * 2 * sizeof(uint16_t) +
           (a->nstored + a->nruns * SW_RLE_RUN_PAD) * (size_t)a->vbytes +
           ((size_t)a->nk * ((size_t)a->nj + 1) + 1) * sizeof(uint32_t) + a->npairs * 2 * sizeof(uint16_t);
}

size_t sw_rle_bytes(const sw_rle_volume *r)
{
    size_t b = 0;
    for (int c = 0; c < 3; c++)
        b += sw_rle_axis_bytes(&r->axis[c]);
    return b;
}
