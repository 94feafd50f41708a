/*
 * sim_slab — host memory for the simulator's big, randomly probed state
 * (caches, shadows, line and directory chunks, working-set tags): blocks of
 * mapped anonymous memory aligned to and asking for 2 MB pages where the
 * host offers them (madvise MADV_HUGEPAGE; with 4 KB pages nearly every
 * probe of those tens of megabytes also walked the page table), carved in
 * 64-byte-aligned pieces and freed all at once. Host memory only: nothing
 * simulated depends on where a piece lies.
 */
#ifndef SIM_SLAB_H
#define SIM_SLAB_H

#include <stddef.h>

typedef struct sim_block {
    struct sim_block *next;
    size_t len;
} sim_block;

typedef struct sim_slab {
    sim_block *blocks;          /* every block, freed at the end */
    unsigned char *at;          /* the rest of the newest block */
    size_t left;
} sim_slab;

/* `bytes` of zeroed memory, 64-byte aligned; NULL when out of memory. */
void *sim_slab_alloc(sim_slab *sl, size_t bytes);
/* Frees every piece; the slab is empty (and usable) again. */
void sim_slab_free(sim_slab *sl);

#endif
