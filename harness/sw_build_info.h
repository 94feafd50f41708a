/*
 * sw_build_info — which build a binary is: the provenance every record,
 * `probe`, `run`, `sim` and report header carries.
 *
 * The data object is generated (harness/build-info.sh, by the Makefile into
 * BUILD/build-info.c, rewritten only when its text changes) and rebuilt
 * whenever the commit, the dirty state, the compiler or the flags change;
 * every object of the build also depends on the build's flags stamp, so no
 * object carries flags it was not compiled with.
 *
 *   commit      full hash of HEAD, or "unknown" (no git; dirty_unavailable
 *               says why)
 *   dirty       1: the tree differed from the commit (tracked or untracked
 *               files, ignored ones not counted); 0: clean; -1: unknown
 *   dirty_hash  12 hex over the difference ("" when clean): two dirty
 *               builds of one commit are told apart
 *   compiler    "gcc 12.2.0" (the compiler of the build-info object, which
 *               the flags stamp ties to the whole build)
 *   flags       optimization, architecture, sanitizer and PGO flags
 *   full_flags  the compiler's version line and every flag of the build
 *   id          12 hex over all of the above: one build, one id
 */
#ifndef SW_BUILD_INFO_H
#define SW_BUILD_INFO_H

#include <stddef.h>

#include <jansson.h>

typedef struct sw_build_info {
    const char *commit;
    int dirty;
    const char *dirty_hash;
    const char *dirty_unavailable;
    const char *compiler;
    const char *flags;
    const char *full_flags;
    const char *id;
} sw_build_info;

#if defined(__clang__)
#define SW_BUILD_COMPILER "clang " __clang_version__
#elif defined(__GNUC__)
#define SW_BUILD_COMPILER "gcc " __VERSION__
#else
#define SW_BUILD_COMPILER "unknown compiler"
#endif

/* The generated object (BUILD/build-info.c). */
extern const sw_build_info sw_build_info_data;

/* This binary's build. */
const sw_build_info *sw_build_info_get(void);

/* {"id", "commit", "dirty": true|false|"unavailable:<reason>", "dirty_hash",
 * "compiler", "flags", "full_flags"}; NULL when out of memory. */
json_t *sw_build_info_json(const sw_build_info *b);

/* One line for people: "commit 920d9e533a58 (dirty 9d6975fed906), gcc 12.2.0,
 * -O2 -march=native; build c9ebafc67417". */
void sw_build_info_line(const sw_build_info *b, char *out, size_t n);

/* The same line from a record's host.build object (or, for records written
 * before it existed, from host.commit / compiler / build_flags); "" when the
 * record says nothing. *id gets the build id ("" when unknown). */
void sw_build_info_line_json(json_t *host, char *out, size_t n, char *id, size_t nid);

#endif
