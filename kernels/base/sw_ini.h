/*
 * sw_ini — the one reader of INI files (matrices, scenes, machine files,
 * tuned stores): libinih parses, this layer adds what Debian's build of it
 * lacks and every format needs.
 *
 *   Lines of any length. Debian's inih reads into a 200-byte buffer on its
 *   stack (INI_MAX_LINE 200, no realloc): a longer line would reach it in
 *   pieces, each parsed as a line of its own ("syntax error" or "given
 *   twice" on the wrong line). The reader reads whole lines itself and hands
 *   inih one that fits: the line when it does, else its first part ended by
 *   the marker 0x1f, keeping the rest. inih still decides what the line is
 *   (comment, key = value, syntax error) from that part, which holds the
 *   line's start and any key; on_key gets the whole value back (the rest
 *   appended, cut at an inline comment as inih cuts, trimmed). A 0x1f in
 *   the input is refused.
 *   Line numbers. inih passes none to handlers in this build
 *   (INI_HANDLER_LINENO 0) but takes one line per reader call, so the
 *   reader counts them: ini->line is the line being handled.
 *   Sections. The reader reads "[name]" lines itself (inih keeps 50
 *   characters of a section name and does not report new sections in this
 *   build): on_section sees each one with its line, on_key gets the whole
 *   name.
 *   One error, the first. A callback that fails stops the reading; a
 *   syntax error inih found on an earlier line wins over it:
 *     FILE:LINE: 'TEXT': expected key = value (syntax error)
 *     FILE:LINE: 'TEXT': expected [section] (syntax error)
 *
 * The syntax is inih's: '#' or ';' starts a comment line, ';' after a blank
 * starts an inline comment, a key ends at the first '=' or ':', blanks
 * around keys and values do not count. Leading blanks never make a
 * continuation line (multi-line values are off: an indented line is a line
 * like any other), and a UTF-8 byte-order mark on the first line is skipped.
 *
 * Callbacks return 0, or -1 after setting ini->err (sw_ini_fail formats
 * "FILE:LINE: " before the reason; formats add "key 'K': " themselves).
 */
#ifndef SW_INI_H
#define SW_INI_H

#include <stddef.h>

#include "sw_util.h"

typedef struct sw_ini sw_ini;

struct sw_ini {
    /* set by the caller */
    const char *path;     /* names the file in messages */
    sw_error *err;
    void *user;
    int (*on_key)(sw_ini *ini, const char *section, const char *key, const char *value);
    /* optional: a "[name]" line; tail is what follows the ']' (trimmed,
     * usually ""); section "" until the first one */
    int (*on_section)(sw_ini *ini, const char *section, const char *tail);

    /* for the callbacks */
    int line;             /* the line being handled, from 1 */
    const char *text;     /* that line without its surrounding blanks */

    /* the reader's own */
    const char *src;
    size_t pos;
    char *buf, *section;
    size_t bufcap, seccap;
    const char *rest;     /* the part of a long line inih did not get, or NULL */
    int rest_after_space;
    int failed;           /* the line of the first failure, 0 while none */
};

/* Parses text (NUL-terminated). 0, or -1 with ini->err set. */
int sw_ini_parse(sw_ini *ini, const char *text);
/* Reads the file at ini->path (sw_read_text: `what` names it, at most max
 * bytes) and parses it. */
int sw_ini_parse_file(sw_ini *ini, const char *what, size_t max);

/* Sets ini->err to "PATH:LINE: " and the message; returns -1. */
int sw_ini_fail(sw_ini *ini, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
