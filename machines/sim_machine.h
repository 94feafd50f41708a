/*
 * sim_machine — machine descriptions for the memory-hierarchy simulator.
 *
 * A machine is a data file `machines/<name>.machine` (INI-like, parsed here
 * by hand so that every error can name file:line). Sections:
 *
 *   [machine]  name, description, clock_mhz, procs_per_node, max_procs,
 *              coherence = line | page, placement = round-robin | first-touch,
 *              page_size
 *   [L1] [L2] [L3]  size, line, assoc, write_policy = back | through, hit
 *   [latency]  local, remote_2hop, remote_3hop (line machines), upgrade
 *              (optional)
 *   [contention]  bus_occupancy, memory_occupancy (optional; all 0 = no
 *              contention model; line machines)
 *   [svm]      page machines only, all required: the home-based lazy
 *              release consistency protocol's platform (sim_hlrc.h):
 *              memory_bus_mb_s, memory_bus_width, io_bus_mb_s, io_bus_width
 *              (the node's buses: transfer cycles follow from them),
 *              fault_trap, send_overhead, receive_overhead, network_latency,
 *              protect (cycles), diff_word, apply_word (cycles per word),
 *              header (bytes of a protocol message without payload)
 *   [busy]     voxel, pixel_warped, run, pixel_skipped: cycles per work unit
 *              applied to the renderer's work counters
 *
 * Sizes take K/M/G suffixes (binary: 64K = 65536). Every key of a section
 * that is not marked optional is required. Unknown sections or keys, bad
 * values and missing keys are errors "file:line: key 'x': reason".
 *
 * The coherence level: the last cache level is the one whose misses are
 * classified; levels above it only filter latency. On a line machine a
 * directory keeps it coherent across all processors. On a page machine the
 * hardware keeps it coherent inside a node only (a snooping bus), and pages
 * are kept coherent between nodes in software (HLRC, sim_hlrc.h).
 */
#ifndef SIM_MACHINE_H
#define SIM_MACHINE_H

#include <stdint.h>

#include "sw_util.h"

#define SIM_MAX_PROCS  64
#define SIM_MAX_LEVELS 3

typedef enum { SIM_WRITE_BACK, SIM_WRITE_THROUGH } sim_write_policy;
typedef enum { SIM_COHERENCE_LINE, SIM_COHERENCE_PAGE } sim_coherence;
typedef enum { SIM_PLACE_ROUND_ROBIN, SIM_PLACE_FIRST_TOUCH } sim_placement;

typedef struct sim_level {
    uint64_t size;          /* bytes */
    uint32_t line;          /* bytes, power of two */
    uint32_t assoc;         /* ways; size / line / assoc sets, power of two */
    sim_write_policy write_policy;
    uint32_t hit;           /* cycles for a hit at this level */
} sim_level;

typedef struct sim_machine {
    char name[64];
    char description[256];
    char path[512];         /* file it was loaded from */
    double clock_mhz;
    int procs_per_node;
    int max_procs;
    sim_coherence coherence;
    sim_placement placement;
    uint32_t page_size;
    int nlevels;
    sim_level level[SIM_MAX_LEVELS];
    struct {
        uint32_t local, remote_2hop, remote_3hop, upgrade;
    } lat;
    struct {
        uint32_t bus_occupancy;     /* cycles a miss holds the one shared bus */
        uint32_t memory_occupancy;  /* cycles a miss holds its home node's memory */
    } contention;
    struct {                        /* page machines: the HLRC platform */
        double mem_bus_mb_s, io_bus_mb_s;
        uint32_t mem_bus_width, io_bus_width;   /* bytes per bus cycle */
        uint32_t fault_trap;        /* cycles: page fault exception, handler, protection change */
        uint32_t send_overhead;     /* cycles: a processor composes and posts a message */
        uint32_t receive_overhead;  /* cycles: interrupt and handler dispatch at the receiver */
        uint32_t network_latency;   /* cycles through the (uncontended) network */
        uint32_t protect;           /* cycles to change one page's protection (invalidation) */
        double diff_word;           /* cycles per page word to compare against its twin */
        double apply_word;          /* cycles per diff word to apply it at the home */
        uint32_t header;            /* bytes of a protocol message besides its payload */
    } svm;
    struct {
        double voxel, pixel_warped, run, pixel_skipped;
    } busy;
} sim_machine;

/* Loads a machine by name (looked up as <dir>/<name>.machine in
 * $SHEARBENCH_MACHINES, then ./machines, then <config dir>/machines) or by
 * path (anything containing '/' or ending in ".machine"). 0 or -1 with err. */
int sim_machine_load(const char *name_or_path, sim_machine *m, sw_error *err);

/* Parses machine text; `file` names it in error messages. */
int sim_machine_parse(const char *text, const char *file, sim_machine *m, sw_error *err);

/* Sweep overrides on the classified (last) cache level: 0 keeps the file's
 * value. Validates the result. */
int sim_machine_override(sim_machine *m, uint64_t cache_size, uint32_t line,
                         uint32_t assoc, sw_error *err);

/* The classified level (the last one; kept coherent by the directory on
 * line machines, inside nodes on page machines). */
int sim_machine_coherent_level(const sim_machine *m);

/* Parses "64K", "1M", "4096" into bytes; -1 on a bad value. */
int sim_parse_size(const char *s, uint64_t *out);

#endif
