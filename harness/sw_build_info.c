#include "sw_build_info.h"

#include <stdio.h>
#include <string.h>

const sw_build_info *sw_build_info_get(void)
{
    return &sw_build_info_data;
}

json_t *sw_build_info_json(const sw_build_info *b)
{
    json_t *dirty = b->dirty < 0 ? json_sprintf("unavailable:%s", b->dirty_unavailable[0] ? b->dirty_unavailable
                                                                                         : "unknown")
                                 : json_boolean(b->dirty);
    return json_pack("{s:s, s:s, s:o, s:s, s:s, s:s, s:s}", "id", b->id, "commit", b->commit, "dirty", dirty,
                     "dirty_hash", b->dirty_hash, "compiler", b->compiler, "flags", b->flags, "full_flags",
                     b->full_flags);
}

static void line(char *out, size_t n, const char *commit, const char *dirty, const char *compiler,
                 const char *flags, const char *id)
{
    snprintf(out, n, "commit %.12s%s, %s, %s%s%s", commit, dirty, compiler, flags[0] ? flags : "(default flags)",
             id[0] ? "; build " : "", id);
}

void sw_build_info_line(const sw_build_info *b, char *out, size_t n)
{
    char d[64];
    if (b->dirty > 0)
        snprintf(d, sizeof d, " (dirty %s)", b->dirty_hash);
    else if (b->dirty < 0)
        snprintf(d, sizeof d, " (dirty state unknown)");
    else
        d[0] = '\0';
    line(out, n, b->commit, d, b->compiler, b->flags, b->id);
}

static const char *jstr(json_t *o, const char *k)
{
    const char *s = json_string_value(json_object_get(o, k));
    return s ? s : "";
}

void sw_build_info_line_json(json_t *host, char *out, size_t n, char *id, size_t nid)
{
    json_t *b = json_object_get(host, "build");
    out[0] = '\0';
    if (id && nid)
        id[0] = '\0';
    if (json_is_object(b)) {
        json_t *dv = json_object_get(b, "dirty");
        char d[64] = "";
        if (json_is_true(dv))
            snprintf(d, sizeof d, " (dirty %.20s)", jstr(b, "dirty_hash"));
        else if (!json_is_false(dv))
            snprintf(d, sizeof d, " (dirty state unknown)");
        line(out, n, jstr(b, "commit"), d, jstr(b, "compiler"), jstr(b, "flags"), jstr(b, "id"));
        if (id && nid)
            snprintf(id, nid, "%s", jstr(b, "id"));
        return;
    }
    if (!json_is_object(host) || !*jstr(host, "commit"))
        return;
    /* a record from before build ids: commit, compiler and flags are all it has */
    line(out, n, jstr(host, "commit"), " (dirty state not recorded)", jstr(host, "compiler"),
         jstr(host, "build_flags"), "");
    if (id && nid)
        snprintf(id, nid, "%.12s/%s/%s", jstr(host, "commit"), jstr(host, "compiler"), jstr(host, "build_flags"));
}
