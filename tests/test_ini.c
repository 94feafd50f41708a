/* The one INI reader (kernels/base/sw_ini.h): lines longer than Debian's
 * 200-byte inih buffer arrive whole, with inih's inline-comment rule; line
 * numbers; whole section names; the first error wins, a syntax error or a
 * callback's; indented lines are plain lines; a byte-order mark is
 * skipped; 0x1f is refused. And the formats on it (machine files, scenes)
 * take long lines too. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sim_machine.h"
#include "sw_ini.h"
#include "sw_scene.h"
#include "sw_test.h"
#include "sw_text.h"

typedef struct seen {
    char log[16384];
    int fail_at;        /* a key on this line fails */
} seen;

static int on_key(sw_ini *ini, const char *section, const char *key, const char *value)
{
    seen *s = ini->user;
    size_t n = strlen(s->log);
    snprintf(s->log + n, sizeof s->log - n, "%d [%s] %s=%s\n", ini->line, section, key, value);
    if (ini->line == s->fail_at)
        return sw_ini_fail(ini, "key '%s': refused", key);
    return 0;
}

static int on_section(sw_ini *ini, const char *section, const char *tail)
{
    seen *s = ini->user;
    size_t n = strlen(s->log);
    snprintf(s->log + n, sizeof s->log - n, "%d section %s|%s\n", ini->line, section, tail);
    return 0;
}

static int parse(const char *text, seen *s, sw_error *err)
{
    sw_ini ini = { .path = "t.ini", .err = err, .user = s, .on_key = on_key, .on_section = on_section };
    return sw_ini_parse(&ini, text);
}

static void long_lines_arrive_whole(void **state)
{
    (void)state;
    char *text = malloc(8192), *want = malloc(8192), value[3001];
    assert_non_null(text);
    assert_non_null(want);
    for (int i = 0; i < 3000; i++)
        value[i] = (char)('a' + i % 26);
    value[3000] = '\0';
    value[250] = ' ';    /* a blank, then more: still the value */
    snprintf(text, 8192, "[s]\nk = %s   ; a comment ; more\nnext = 1\n", value);
    seen s = { "", 0 };
    sw_error err = { { 0 }, 0 };
    if (parse(text, &s, &err) != 0)
        fail_msg("%s", err.msg);
    snprintf(want, 8192, "1 section s|\n2 [s] k=%s\n3 [s] next=1\n", value);
    assert_string_equal(s.log, want);
    free(text);
    free(want);
}

static void sections_comments_and_lines(void **state)
{
    (void)state;
    char name[120];
    memset(name, 'n', 100);
    name[100] = '\0';
    char text[1024];
    snprintf(text, sizeof text, "\xEF\xBB\xBF# comment\n; another\n\n[%s]\n   indented = 2\nk: v ; c\n[t] ; c\nx=\n", name);
    seen s = { "", 0 };
    sw_error err = { { 0 }, 0 };
    if (parse(text, &s, &err) != 0)
        fail_msg("%s", err.msg);
    char want[1024];
    snprintf(want, sizeof want, "4 section %s|\n5 [%s] indented=2\n6 [%s] k=v\n7 section t|; c\n8 [t] x=\n", name,
             name, name);
    assert_string_equal(s.log, want);
}

static void the_first_error_wins(void **state)
{
    (void)state;
    seen s = { "", 3 };
    sw_error err = { { 0 }, 0 };
    /* the callback refuses line 3; line 5 has no '=' */
    assert_int_equal(parse("[s]\na = 1\nb = 2\nc = 3\nno equals sign\n", &s, &err), -1);
    assert_string_equal(err.msg, "t.ini:3: key 'b': refused");
    assert_int_equal(err.usage, 1);
    assert_null(strstr(s.log, "c=3"));    /* reading stopped at the failure */
    /* a syntax error before the refused line wins */
    seen s2 = { "", 4 };
    assert_int_equal(parse("[s]\nbroken\n[unclosed\nc = 3\n", &s2, &err), -1);
    assert_string_equal(err.msg, "t.ini:2: 'broken': expected key = value (syntax error)");
    seen s3 = { "", 0 };
    assert_int_equal(parse("[s]\na = 1\n[unclosed\n", &s3, &err), -1);
    assert_string_equal(err.msg, "t.ini:3: '[unclosed': expected [section] (syntax error)");
    seen s4 = { "", 0 };
    assert_int_equal(parse("[s]\na = 1\x1f\n", &s4, &err), -1);
    assert_string_equal(err.msg, "t.ini:2: a control character (0x1f) in the line");
}

static void files_through_the_one_reader(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-ini-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[600];
    snprintf(path, sizeof path, "%s/x.ini", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("[s]\nk = v\n", f);
    fputc('\0', f);
    fclose(f);
    seen s = { "", 0 };
    sw_error err = { { 0 }, 0 };
    sw_ini ini = { .path = path, .err = &err, .user = &s, .on_key = on_key };
    assert_int_equal(sw_ini_parse_file(&ini, "thing", 1024), -1);
    assert_non_null(strstr(err.msg, "thing '"));
    assert_non_null(strstr(err.msg, "binary data (NUL byte)"));
    assert_int_equal(sw_ini_parse_file(&ini, "thing", 4), -1);
    assert_non_null(strstr(err.msg, "larger than 4 bytes"));
    snprintf(path, sizeof path, "%s/none.ini", dir);
    assert_int_equal(sw_ini_parse_file(&ini, "thing", 1024), -1);
    assert_non_null(strstr(err.msg, "cannot open thing"));
    assert_int_equal(err.usage, 1);
    snprintf(path, sizeof path, "%s/x.ini", dir);
    remove(path);
    rmdir(dir);
}

/* A machine file and a scene with lines far over inih's 200 bytes. */
static void formats_take_long_lines(void **state)
{
    (void)state;
    char *text = malloc(16384);
    assert_non_null(text);
    char pad[1200];
    memset(pad, ' ', sizeof pad - 1);
    pad[sizeof pad - 1] = '\0';
    snprintf(text, 16384,
             "[machine]\nname = t\ndescription = a machine%s with a long line\nclock_mhz = %s100\n"
             "procs_per_node = 1\nmax_procs = 8\ncoherence = line\nplacement = first-touch\npage_size = 4K\n"
             "[L1]\nsize = 32K\nline = 32\nassoc = 2\nwrite_policy = back\nhit = 1\n"
             "[latency]\nlocal = 10\nremote_2hop = 20\nremote_3hop = 30\n"
             "[busy]\nvoxel = 1\npixel_warped = 1\nrun = 1\npixel_skipped = 1\n",
             "", pad);
    sim_machine m;
    sw_error err = { { 0 }, 0 };
    if (sim_machine_parse(text, "long.machine", &m, &err) != 0)
        fail_msg("%s", err.msg);
    assert_true(m.clock_mhz == 100);
    /* and the line of an error after a long line is right */
    snprintf(text, 16384, "[machine]\nname = t\nclock_mhz = %s100\nbogus = 1\n", pad);
    assert_int_equal(sim_machine_parse(text, "long.machine", &m, &err), -1);
    if (strncmp(err.msg, "long.machine:4: key 'bogus'", 27))
        fail_msg("%s", err.msg);

    sw_scene sc;
    snprintf(text, 16384, "[dataset]\nname = checker-16\n[view]\nstart = %s130,-15\nframes = 7%s\n", pad, pad);
    if (sw_scene_parse("long.scene", text, &sc, &err) != 0)
        fail_msg("%s", err.msg);
    assert_int_equal(sc.frames, 7);
    snprintf(text, 16384, "[dataset]\nname = checker-16\n[view]\nstart = %s130,-15\nframes = x\n", pad);
    assert_int_equal(sw_scene_parse("long.scene", text, &sc, &err), -1);
    assert_non_null(strstr(err.msg, "long.scene:5: view.frames"));
    free(text);
}

static void trim(void **state)
{
    (void)state;
    char a[] = " \t\r\v\f x y \r\n", b[] = "", c[] = "   ";
    assert_string_equal(sw_trim(a), "x y");
    assert_string_equal(sw_trim(b), "");
    assert_string_equal(sw_trim(c), "");
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(long_lines_arrive_whole),
    cmocka_unit_test(sections_comments_and_lines),
    cmocka_unit_test(the_first_error_wins),
    cmocka_unit_test(files_through_the_one_reader),
    cmocka_unit_test(formats_take_long_lines),
    cmocka_unit_test(trim),
};

SW_TEST_MAIN("ini", tests)
