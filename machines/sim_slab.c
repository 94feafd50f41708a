/* sim_slab — host memory on 2 MB pages (see sim_slab.h). */
#include "sim_slab.h"

#include <stdint.h>
#include <sys/mman.h>

/* The slab's blocks: mapped anonymous memory (zeroed, touched lazily),
 * aligned to and asking for 2 MB pages. A block holds SLAB_BLOCK bytes or
 * one larger request. */
#define HUGE_PAGE ((size_t)2 << 20)
#define SLAB_BLOCK ((size_t)8 << 20)

static sim_block *block_map(size_t len)
{
    size_t span = len + HUGE_PAGE;
    unsigned char *p = mmap(NULL, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED)
        return NULL;
    unsigned char *a = (unsigned char *)(((uintptr_t)p + HUGE_PAGE - 1) & ~(uintptr_t)(HUGE_PAGE - 1));
    if (a > p)
        munmap(p, (size_t)(a - p));
    if (p + span > a + len)
        munmap(a + len, (size_t)(p + span - (a + len)));
#ifdef MADV_HUGEPAGE
    madvise(a, len, MADV_HUGEPAGE);     /* advice only: small pages otherwise */
#endif
    sim_block *b = (sim_block *)(void *)a;
    b->len = len;
    return b;
}

void *sim_slab_alloc(sim_slab *sl, size_t bytes)
{
    bytes = (bytes + 63) & ~(size_t)63;
    if (bytes > sl->left) {
        size_t len = bytes + 64 > SLAB_BLOCK ? (bytes + 64 + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1) : SLAB_BLOCK;
        sim_block *b = block_map(len);
        if (!b)
            return NULL;
        b->next = sl->blocks;
        sl->blocks = b;
        sl->at = (unsigned char *)b + 64;
        sl->left = len - 64;
    }
    void *p = sl->at;
    sl->at += bytes;
    sl->left -= bytes;
    return p;
}

void sim_slab_free(sim_slab *sl)
{
    while (sl->blocks) {
        sim_block *b = sl->blocks;
        sl->blocks = b->next;
        munmap(b, b->len);
    }
    sl->at = NULL;
    sl->left = 0;
}
