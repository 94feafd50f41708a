/*
 * sw_text — whole files into memory, and trimming: the one reader and the
 * one trim that every description parser (matrices, scenes, machines,
 * event sets, tuned stores, text volume headers) and the report writers use.
 *
 * Reading. A file is read to its end into one allocation that the caller
 * frees with free(); the buffer always ends with a NUL after the `len`
 * bytes read. `max` bounds it: a file larger than that (a wrong path, a
 * device, /dev/zero) is refused after reading max + 1 bytes, never read to
 * its end. Messages name the file with `what` ("scene", "event set",
 * "machine file", ...):
 *   cannot open WHAT 'PATH': REASON       (usage error when it is not there)
 *   WHAT 'PATH': larger than N bytes      (usage error)
 *   cannot read WHAT 'PATH': REASON
 *   WHAT 'PATH': binary data (NUL byte)   (sw_read_text only; usage error)
 * "Usage error" is sw_error_usage: the input is at fault (exit 2); the
 * others are failures (exit 1). After a failed open errno is fopen's, so a
 * caller can take a missing file as empty.
 */
#ifndef SW_TEXT_H
#define SW_TEXT_H

#include <stddef.h>

#include "sw_util.h"

/* Any bytes; *data (NUL-terminated after *len bytes) or -1 with err. */
int sw_read_file(const char *path, const char *what, size_t max, char **data, size_t *len, sw_error *err);
/* A text file: like sw_read_file, and a NUL byte in it is an error. len
 * may be NULL. */
int sw_read_text(const char *path, const char *what, size_t max, char **text, size_t *len, sw_error *err);

/* Cuts blanks (isspace: space, tab, CR, LF, VT, FF) off the end of s in
 * place and returns the first character that is not one. */
char *sw_trim(char *s);

#endif
