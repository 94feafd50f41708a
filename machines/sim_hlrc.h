/*
 * sim_hlrc — home-based lazy release consistency (Zhou, Iftode & Li 1996),
 * the shared virtual memory protocol of the paper's SVM platform (Jiang &
 * Singh 1997, section 5.5.2), for page machines (sim_machine.h, [svm]).
 * Internal to the simulator: sim_cache.c owns one and feeds it; the
 * scheduler reaches it through sim_cache.h (sim_release, sim_acquire,
 * sim_message).
 *
 * DESIGN.
 *
 * Nodes and homes. P processors form nodes of procs_per_node; inside a node
 * the hardware caches are coherent (sim_cache.c snoops the node's bus), so
 * the protocol's unit of sharing is the node. Every page has a home node,
 * page number modulo the node count (round-robin, as the paper). The home's
 * copy is the master: it is never invalidated, writes there need no twin,
 * and a page fault elsewhere fetches the whole page from it.
 *
 * Pages at a node. Per page: the nodes holding a valid copy, the nodes
 * holding a twin (a writable copy with a clean original to diff against),
 * per twin a bitmap of the words written since it was made, the processors
 * whose current interval wrote the page, and the time at which the home has
 * applied every diff sent to it so far.
 *
 * Intervals and vector time. Each processor's execution is cut into
 * intervals by its releases (lock release, barrier arrival, flag set, the
 * end of a run). An interval's write notices are the pages it wrote. Every
 * processor keeps a vector time vc[q] = the number of q's intervals it has
 * seen; a release closes the current interval (vc[p][p]++), an acquire
 * merges the releaser's vector time (lock: its last releaser's; barrier: all
 * arrivals'; flag: its setter's). Each node keeps the intervals whose
 * notices it has applied (its processors share its pages), so a notice is
 * applied once per node; notices of the node's own processors never
 * invalidate (the node's hardware already sees those writes).
 *
 * Release (processor p of node N). For every page in p's interval whose home
 * is not N and that has a twin at N: the diff (words that differ from the
 * twin = the words written) is made (page and twin read over N's memory bus,
 * diff_word cycles a page word), sent to the home, applied there
 * (apply_word cycles a diff word and the home's memory bus) and
 * acknowledged; the twin is dropped and the page is write-protected again.
 * The release waits for the acknowledgements (so the next acquirer's page
 * fault finds the home up to date; the home also stamps the page with the
 * time its last diff was applied and serves no fetch before it). If a node
 * mate already flushed the twin, p's notice remains and nothing is sent.
 *
 * Acquire (processor p of node N). Write notices of intervals not yet
 * applied at N invalidate N's copies of those pages (not at their home), one
 * `protect` each, and drop their lines from the caches of N's processors; a
 * page that still has a twin at N first sends its diff home. The next access
 * to an invalidated page faults.
 *
 * Accesses. A miss in a processor's last cache level on a page that N does
 * not hold (and is not its home) is a remote page fault: fault_trap, a
 * request message to the home, the home's handler (receive_overhead; it
 * waits for the page's pending diffs), the page sent back, and the copy
 * becomes valid at N. A write to a page without a twin at a non-home node is
 * a write fault: fault_trap and the twin, a copy of the page over N's memory
 * bus. Words written are marked in the twin's bitmap.
 *
 * Messages and contention. A message from node A to node B: send_overhead
 * on the sender, a DMA over A's memory bus and I/O bus (each held for
 * bytes at its own width and speed, both from the same start: the bus
 * bridge streams), network_latency (links are not contended), a DMA over
 * B's I/O and memory buses, receive_overhead. Buses are first-come
 * first-served servers (each has a next-free time); hardware line fills and
 * twins and diffs also hold the memory bus, so a barrier's or a lock's
 * messages queue behind page traffic on the nodes they cross. Arrival order
 * at a bus is the processors' simulated clocks, which run up to a scheduler
 * quantum apart (approximate within a quantum, as the cache model).
 * Messages between processors of one node cost `local` cycles.
 *
 * What is counted (sim_counts of the processor and phase): page_faults and
 * data_cycles (remote page fault time, queueing included), twins, diffs,
 * diff_bytes and diff_cycles (write faults, twin copies, diff creation,
 * application and acknowledgement), page_invals (write notices applied),
 * messages; and by segment of the address space (sim_page_seg,
 * sim_cache.h: one a traced buffer): faults, refetches (faults on a page the
 * node held before), their data wait and the invalidations.
 *
 * Simplifications (stated): the node memory holds every page a node uses
 * (no page replacement); the protocol handlers run without stealing the
 * home processors' cycles (their cost is latency and bus time); lock
 * grants, barrier and flag messages carry write notices in a fixed-size
 * header; a flag lives at the node of its last setter.
 */
#ifndef SIM_HLRC_H
#define SIM_HLRC_H

#include <stdint.h>

#include "sim_cache.h"
#include "sim_machine.h"
#include "sw_util.h"

typedef struct sim_hlrc sim_hlrc;

/* Called when node `node` loses its copy of `page` (an acquire applied a
 * write notice): the caches of its processors must drop the page's lines. */
typedef void (*sim_hlrc_drop_fn)(void *ctx, int node, uint64_t page);

sim_hlrc *sim_hlrc_create(const sim_machine *m, int nprocs, sim_hlrc_drop_fn drop, void *drop_ctx, sw_error *err);
void sim_hlrc_destroy(sim_hlrc *h);
/* Buses idle again (a new run whose clocks start from 0). */
void sim_hlrc_reset_time(sim_hlrc *h);

/* A miss of proc's last cache level on page `page` at time now: the cycles
 * of the page fault it needs (0 when its node holds the page). *fetched is
 * set to 1 when it needed one. */
uint32_t sim_hlrc_miss(sim_hlrc *h, int proc, uint64_t page, uint64_t now, sim_counts *c, int *fetched);
/* A write by proc to words w0..w1 (page word indices) of page: the cycles
 * of a write fault (0 when none was needed). */
uint32_t sim_hlrc_write(sim_hlrc *h, int proc, uint64_t page, uint32_t w0, uint32_t w1, uint64_t now,
                        sim_counts *c);
/* The memory bus of proc's node held for `bytes` from `now`: the cycles the
 * transfer waited (queueing only). */
uint32_t sim_hlrc_bus(sim_hlrc *h, int proc, uint32_t bytes, uint64_t now);

uint64_t sim_hlrc_release(sim_hlrc *h, int proc, uint64_t now, sim_counts *c);
uint64_t sim_hlrc_acquire(sim_hlrc *h, int proc, const uint32_t *vc, uint64_t now, sim_counts *c);
const uint32_t *sim_hlrc_vc(const sim_hlrc *h, int proc);
/* Arrival time at node `to` of a message of `bytes` payload sent by node
 * `from` at `now`; counted in *c when c is not NULL. */
uint64_t sim_hlrc_message(sim_hlrc *h, int from, int to, uint32_t bytes, uint64_t now, sim_counts *c);
int sim_hlrc_node(const sim_hlrc *h, int proc);
int sim_hlrc_nnodes(const sim_hlrc *h);
int sim_hlrc_failed(const sim_hlrc *h);
uint64_t sim_hlrc_memory_bytes(const sim_hlrc *h);
/* SIM_SEGS counts (sim_cache.h), since creation. */
const sim_page_seg *sim_hlrc_segments(const sim_hlrc *h);

#endif
