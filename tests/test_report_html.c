/*
 * The HTML report in a real browser (issue 5): headless Chromium (Debian's
 * `chromium`, installed by `make deps`) loads report.html from a tiny matrix
 * run and a checker script reports, from the rendered DOM, every table's
 * rows and size, whether every <img> decoded, every inline SVG's drawn
 * elements and size, and every script or resource error. A full-page
 * screenshot is kept as tests/artefacts/report.png (with the page next to
 * it, tests/artefacts/report.html).
 *
 * The checker runs in a copy of the page (check.html, the script inserted
 * right after <meta charset>), so the report itself stays script-free; the
 * screenshot is of the unmodified page. A missing or broken Chromium is a
 * failure with its reason, never a skip: make installs it.
 *
 * SW_CHROMIUM names another browser program; SW_ARTEFACTS another folder
 * for the artefacts.
 */
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "sw_image.h"
#include "sw_matrix.h"
#include "sw_report.h"
#include "sw_test.h"

#define CHROMIUM_TIMEOUT_S 60.0
#define MAX_ITEMS 64

/* The failed cell's reason: markup that would run a script or show a broken
 * image if the report did not escape it. */
static const char evil_reason[] = "crashed: <img src=x onerror=boom()> <script>boom()</script> & 'q'";

static int rm_one(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(p);
}

static void rm_rf(const char *dir)
{
    nftw(dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot open '%s': %s", path, strerror(errno));
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    assert_non_null(s);
    assert_int_equal(fread(s, 1, (size_t)n, f), (size_t)n);
    s[n] = '\0';
    fclose(f);
    if (len)
        *len = (size_t)n;
    return s;
}

static int count(const char *hay, const char *end, const char *needle)
{
    int n = 0;
    size_t k = strlen(needle);
    for (const char *p = hay; (p = strstr(p, needle)) && (!end || p < end); p += k)
        n++;
    return n;
}

/* What the page source says the browser must show. */
typedef struct page_src {
    int tables, rows[MAX_ITEMS], imgs, svgs;
} page_src;

static void scan_source(const char *html, page_src *ps)
{
    memset(ps, 0, sizeof *ps);
    for (const char *p = html; (p = strstr(p, "<table")); p++) {
        const char *end = strstr(p, "</table>");
        assert_non_null(end);
        assert_true(ps->tables < MAX_ITEMS);
        ps->rows[ps->tables++] = count(p, end, "<tr");
    }
    ps->imgs = count(html, NULL, "<img ");
    ps->svgs = count(html, NULL, "<svg");
}

/* What the checker saw in the rendered page (see checker_js). */
typedef struct page_dom {
    int found, tables, rows[MAX_ITEMS], cols[MAX_ITEMS];
    double tw[MAX_ITEMS], th[MAX_ITEMS];
    int imgs, img_ok[MAX_ITEMS], img_nw[MAX_ITEMS], img_nh[MAX_ITEMS];
    double iw[MAX_ITEMS], ih[MAX_ITEMS];
    int svgs, svg_shapes[MAX_ITEMS];
    double sw[MAX_ITEMS], sh[MAX_ITEMS];
    int evil_cells, height, ended;
    char errors[2048];
} page_dom;

/* Runs at load (images decoded by then: load waits for them) and appends its
 * findings as text lines to <pre id="sw-check">; errors are collected from
 * the start of <head> on, resource errors through the capturing listener. */
static const char checker_js[] =
    "<script>(function(){\n"
    "var errs=[];\n"
    "window.addEventListener('error',function(e){var t=e.target;\n"
    " if(t&&t!==window&&t.tagName)errs.push('resource '+t.tagName+' '+(t.src||t.href||'')\n"
    "  .slice(0,80)+' failed to load');\n"
    " else errs.push('script error: '+(e.message||'?')+' at line '+(e.lineno||0));},true);\n"
    "window.addEventListener('unhandledrejection',function(e){errs.push('unhandled rejection: '+e.reason);});\n"
    "window.addEventListener('load',function(){var o=[],i,r;\n"
    " try{\n"
    "  var ts=document.querySelectorAll('table');o.push('tables '+ts.length);\n"
    "  for(i=0;i<ts.length;i++){r=ts[i].getBoundingClientRect();\n"
    "   o.push('table '+i+' '+ts[i].rows.length+' '+(ts[i].rows.length?ts[i].rows[0].cells.length:0)\n"
    "    +' '+r.width.toFixed(1)+' '+r.height.toFixed(1));}\n"
    "  var im=document.images;o.push('imgs '+im.length);\n"
    "  for(i=0;i<im.length;i++){r=im[i].getBoundingClientRect();\n"
    "   o.push('img '+i+' '+(im[i].complete&&im[i].naturalWidth>0?1:0)+' '+im[i].naturalWidth+' '\n"
    "    +im[i].naturalHeight+' '+r.width.toFixed(1)+' '+r.height.toFixed(1));}\n"
    "  var sv=document.querySelectorAll('svg');o.push('svgs '+sv.length);\n"
    "  for(i=0;i<sv.length;i++){r=sv[i].getBoundingClientRect();\n"
    "   o.push('svg '+i+' '+sv[i].querySelectorAll('path,line,polyline,polygon,rect,circle,text,use').length\n"
    "    +' '+r.width.toFixed(1)+' '+r.height.toFixed(1));}\n"
    "  var want=EVIL,n=0,td=document.querySelectorAll('td');\n"
    "  for(i=0;i<td.length;i++)if(td[i].textContent===want)n++;\n"
    "  o.push('evil '+n);\n"
    "  o.push('height '+Math.ceil(document.documentElement.scrollHeight));\n"
    " }catch(x){errs.push('checker: '+x);}\n"
    " for(i=0;i<errs.length;i++)o.push('error '+String(errs[i]).replace(/\\s+/g,' '));\n"
    " o.push('end');\n"
    " var p=document.createElement('pre');p.id='sw-check';p.textContent=o.join('\\n');\n"
    " document.body.appendChild(p);});\n"
    "})();</script>\n";

/* s as a JavaScript string literal that is safe inside <script>. */
static void js_literal(const char *s, char *out, size_t n)
{
    size_t k = 0;
    out[k++] = '"';
    for (; *s && k + 8 < n; s++) {
        if (*s == '<' || *s == '>' || *s == '&' || *s == '"' || *s == '\\' || *s == '\'')
            k += (size_t)snprintf(out + k, n - k, "\\x%02x", (unsigned char)*s);
        else
            out[k++] = *s;
    }
    assert_false(*s);   /* did not fit */
    out[k++] = '"';
    out[k] = '\0';
}

/* Writes dir/check.html: the report with the checker after <meta charset>. */
static void write_checker_page(const char *html, const char *path)
{
    const char *at = strstr(html, "<meta charset=\"utf-8\">");
    if (at)
        at += strlen("<meta charset=\"utf-8\">");
    else if ((at = strstr(html, "<head>")))
        at += strlen("<head>");
    else
        fail_msg("report.html has no <head>: nowhere to insert the checker");
    char lit[512];
    js_literal(evil_reason, lit, sizeof lit);
    const char *ph = strstr(checker_js, "EVIL");
    FILE *f = fopen(path, "wb");
    if (!f)
        fail_msg("cannot write '%s': %s", path, strerror(errno));
    fwrite(html, 1, (size_t)(at - html), f);
    fwrite(checker_js, 1, (size_t)(ph - checker_js), f);
    fputs(lit, f);
    fputs(ph + 4, f);
    fputs(at, f);
    assert_int_equal(fclose(f), 0);
}

static double now_s(void)
{
    return (double)sw_now_ns() * 1e-9;
}

/* Runs the browser headless on url with extra arguments, stdout into
 * out_path and stderr into dir/chromium.err, its own process group killed
 * after timeout_s (and after it exits: helpers it left behind). HOME and the
 * XDG folders point into dir so nothing is written outside it. Fails the
 * test with the reason and stderr's tail unless it exits 0. Returns seconds. */
static double run_chromium(const char *dir, const char *url, const char *const *extra, int nextra,
                           const char *out_path)
{
    const char *prog = getenv("SW_CHROMIUM");
    if (!prog || !*prog)
        prog = "chromium";
    char profile[512], home[512], errp[512], udd[600];
    snprintf(profile, sizeof profile, "%s/profile", dir);
    snprintf(home, sizeof home, "%s/home", dir);
    snprintf(errp, sizeof errp, "%s/chromium.err", dir);
    snprintf(udd, sizeof udd, "--user-data-dir=%s", profile);
    rm_rf(profile);   /* a new empty profile each run */
    assert_int_equal(sw_mkdir_p(profile, NULL), 0);
    assert_int_equal(sw_mkdir_p(home, NULL), 0);

    const char *argv[32];
    int ac = 0;
    const char *fixed[] = { prog, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                            "--no-first-run", "--disable-background-networking", "--disable-component-update",
                            "--disable-sync", "--disable-extensions", "--disable-crash-reporter",
                            "--hide-scrollbars", "--mute-audio", udd };
    for (size_t i = 0; i < SW_ARRAY_LEN(fixed); i++)
        argv[ac++] = fixed[i];
    for (int i = 0; i < nextra; i++)
        argv[ac++] = extra[i];
    argv[ac++] = url;
    argv[ac] = NULL;
    assert_true(ac < 32);

    double t0 = now_s();
    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        setpgid(0, 0);
        int in = open("/dev/null", O_RDONLY);
        int out = open(out_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        int er = open(errp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (in < 0 || out < 0 || er < 0)
            _exit(126);
        dup2(in, 0);
        dup2(out, 1);
        dup2(er, 2);
        setenv("HOME", home, 1);
        setenv("XDG_CONFIG_HOME", home, 1);
        setenv("XDG_CACHE_HOME", home, 1);
        execvp(prog, (char *const *)argv);
        dprintf(2, "cannot start '%s': %s (Debian's chromium package; `make deps` installs it)\n", prog,
                strerror(errno));
        _exit(127);
    }
    setpgid(pid, pid);   /* also here: no race with the kill below */
    int status = 0, timed_out = 0;
    for (;;) {
        pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid)
            break;
        assert_true(w == 0);
        if (now_s() - t0 > CHROMIUM_TIMEOUT_S) {
            timed_out = 1;
            kill(-pid, SIGKILL);
            waitpid(pid, &status, 0);
            break;
        }
        nanosleep(&(struct timespec){ 0, 20 * 1000 * 1000 }, NULL);
    }
    kill(-pid, SIGKILL);   /* renderer/GPU helpers still in the group */
    double secs = now_s() - t0;

    if (timed_out || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        char *e = slurp(errp, NULL);
        size_t n = strlen(e);
        const char *tail = n > 1500 ? e + n - 1500 : e;
        char why[64];
        if (timed_out)
            snprintf(why, sizeof why, "killed after %.0f s", CHROMIUM_TIMEOUT_S);
        else if (WIFEXITED(status))
            snprintf(why, sizeof why, "exit status %d", WEXITSTATUS(status));
        else
            snprintf(why, sizeof why, "killed by signal %d", WTERMSIG(status));
        print_error("%s on %s: %s; its stderr ends:\n%s\n", prog, url, why, tail);
        free(e);
        fail_msg("headless %s could not render %s (%s)", prog, url, why);
    }
    return secs;
}

/* Decodes the few entities the DOM serializer writes in text. */
static void unescape_text(char *s)
{
    static const struct { const char *ent; char c; } ents[] = {
        { "&lt;", '<' }, { "&gt;", '>' }, { "&amp;", '&' }, { "&quot;", '"' }, { "&nbsp;", ' ' },
    };
    char *w = s;
    for (const char *r = s; *r;) {
        size_t i;
        for (i = 0; i < SW_ARRAY_LEN(ents); i++)
            if (!strncmp(r, ents[i].ent, strlen(ents[i].ent)))
                break;
        if (i < SW_ARRAY_LEN(ents)) {
            *w++ = ents[i].c;
            r += strlen(ents[i].ent);
        } else {
            *w++ = *r++;
        }
    }
    *w = '\0';
}

static void parse_dom(char *dom, page_dom *pd)
{
    memset(pd, 0, sizeof *pd);
    char *p = strstr(dom, "<pre id=\"sw-check\">");
    if (!p)
        return;
    p += strlen("<pre id=\"sw-check\">");
    char *end = strstr(p, "</pre>");
    if (!end)
        return;
    *end = '\0';
    unescape_text(p);
    pd->found = 1;
    char *save = NULL;
    for (char *ln = strtok_r(p, "\n", &save); ln; ln = strtok_r(NULL, "\n", &save)) {
        int i, a, b, c;
        double w, h;
        if (sscanf(ln, "table %d %d %d %lf %lf", &i, &a, &b, &w, &h) == 5 && i >= 0 && i < MAX_ITEMS) {
            pd->rows[i] = a, pd->cols[i] = b, pd->tw[i] = w, pd->th[i] = h;
        } else if (sscanf(ln, "img %d %d %d %d %lf %lf", &i, &a, &b, &c, &w, &h) == 6 && i >= 0 &&
                   i < MAX_ITEMS) {
            pd->img_ok[i] = a, pd->img_nw[i] = b, pd->img_nh[i] = c, pd->iw[i] = w, pd->ih[i] = h;
        } else if (sscanf(ln, "svg %d %d %lf %lf", &i, &a, &w, &h) == 4 && i >= 0 && i < MAX_ITEMS) {
            pd->svg_shapes[i] = a, pd->sw[i] = w, pd->sh[i] = h;
        } else if (!strncmp(ln, "error ", 6)) {
            size_t k = strlen(pd->errors);
            snprintf(pd->errors + k, sizeof pd->errors - k, "  %s\n", ln + 6);
        } else if (!strcmp(ln, "end")) {
            pd->ended = 1;
        } else {
            sscanf(ln, "tables %d", &pd->tables);
            sscanf(ln, "imgs %d", &pd->imgs);
            sscanf(ln, "svgs %d", &pd->svgs);
            sscanf(ln, "evil %d", &pd->evil_cells);
            sscanf(ln, "height %d", &pd->height);
        }
    }
}

static void copy_file(const char *from, const char *to)
{
    size_t n;
    char *data = slurp(from, &n);
    sw_error err = { { 0 }, 0 };
    if (sw_write_file_atomic(to, data, n, &err) != 0)
        fail_msg("artefact: %s", err.msg);
    free(data);
}

/* The temporary folder (matrix, report, profile, DOM, screenshot) is made
 * in setup and removed in teardown, which cmocka runs on failure too. */
static int make_tmp(void **state)
{
    char *dir = malloc(64);
    if (!dir)
        return -1;
    snprintf(dir, 64, "/tmp/sw_report_html_XXXXXX");
    if (!mkdtemp(dir)) {
        free(dir);
        return -1;
    }
    *state = dir;
    return 0;
}

static int remove_tmp(void **state)
{
    rm_rf(*state);
    free(*state);
    return 0;
}

static void test_report_in_chromium(void **state)
{
    const char *dir = *state;
    char mdir[512], in[600], out[600], html_path[700], check_path[700], url[800], p[800];
    snprintf(mdir, sizeof mdir, "%s/matrix", dir);
    snprintf(in, sizeof in, "%s/results.jsonl", mdir);
    snprintf(out, sizeof out, "%s/report", dir);
    snprintf(html_path, sizeof html_path, "%s/report.html", out);
    snprintf(check_path, sizeof check_path, "%s/check.html", out);

    /* a real tiny matrix run (its frames give the contact sheet, an <img>),
     * plus one failed cell whose reason is markup */
    sw_matrix m;
    sw_error err = { { 0 }, 0 };
    assert_int_equal(sw_matrix_parse_string(&m, "tiny.ini",
                                            "[matrix]\nname = tiny\ndatasets = checker-16\nvariants = serial, old, new\n"
                                            "threads = 1, 2\nframes = 2\nwarmup = 0\nreps = 1\nsize = 48\n",
                                            &err), 0);
    sw_matrix_run_opts mo = { .out_dir = mdir };
    sw_matrix_run_stats st;
    if (sw_matrix_run(&m, &mo, &st, &err) != SW_MATRIX_OK)
        fail_msg("matrix: %s", err.msg);
    assert_int_equal(st.ok, 5);
    sw_matrix_free(&m);
    FILE *f = fopen(in, "a");
    assert_non_null(f);
    fprintf(f, "{\"schema\":\"shearbench.result/1\",\"cell\":\"checker-16/old/P9\",\"status\":\"failed\","
               "\"reason\":\"%s\",\"config\":{\"dataset\":\"checker-16\",\"variant\":\"old\",\"threads\":9}}\n",
            evil_reason);
    fclose(f);

    const char *inputs[] = { in };
    sw_report_opts ro = { .out_dir = out };
    sw_report_summary sum;
    if (sw_report_build(inputs, 1, &ro, &sum, &err) != 0)
        fail_msg("report: %s", err.msg);
    assert_int_equal(sum.ok, 5);
    assert_int_equal(sum.failed, 1);
    if (sum.plots_skipped[0])   /* gnuplot-nox is in DEB_PACKAGES: the page must have its SVGs */
        fail_msg("plots skipped: %s", sum.plots_skipped);
    sw_report_summary_free(&sum);

    char *html = slurp(html_path, NULL);
    page_src ps;
    scan_source(html, &ps);
    /* speedup (2), breakdown (1) and failed cells (1); the plots and the
     * contact sheet */
    assert_true(ps.tables >= 4);
    assert_int_equal(ps.rows[ps.tables - 1], 2);
    assert_true(ps.svgs >= 2);
    assert_true(ps.imgs >= 1);
    write_checker_page(html, check_path);
    free(html);

    /* 1: the checker page, DOM dumped after load */
    char dom_path[700];
    snprintf(dom_path, sizeof dom_path, "%s/dom.html", dir);
    snprintf(url, sizeof url, "file://%s", check_path);
    const char *dump[] = { "--dump-dom", "--virtual-time-budget=5000", "--window-size=1280,2000" };
    double t_dom = run_chromium(dir, url, dump, (int)SW_ARRAY_LEN(dump), dom_path);
    char *dom = slurp(dom_path, NULL);
    page_dom pd;
    parse_dom(dom, &pd);
    if (!pd.found || !pd.ended)
        fail_msg("the checker's <pre id=\"sw-check\"> is %s in the DOM Chromium dumped (%zu bytes): the load "
                 "event did not run it to the end", pd.found ? "cut short" : "missing", strlen(dom));
    free(dom);

    if (pd.errors[0])
        fail_msg("errors while the page loaded:\n%s", pd.errors);
    if (pd.tables != ps.tables)
        fail_msg("%d tables in the source, %d rendered", ps.tables, pd.tables);
    for (int i = 0; i < ps.tables; i++) {
        if (pd.rows[i] != ps.rows[i] || pd.cols[i] < 2 || pd.tw[i] < 50 || pd.th[i] < 10 * pd.rows[i])
            fail_msg("table %d: %d rows in the source; rendered %d rows x %d columns, %.0f x %.0f px", i + 1,
                     ps.rows[i], pd.rows[i], pd.cols[i], pd.tw[i], pd.th[i]);
    }
    if (pd.imgs != ps.imgs)
        fail_msg("%d <img> in the source, %d in the page", ps.imgs, pd.imgs);
    for (int i = 0; i < pd.imgs; i++) {
        if (!pd.img_ok[i] || pd.img_nw[i] <= 0 || pd.img_nh[i] <= 0 || pd.iw[i] < 1 || pd.ih[i] < 1)
            fail_msg("image %d is broken: decoded %s, natural %d x %d, shown %.0f x %.0f px", i + 1,
                     pd.img_ok[i] ? "yes" : "no", pd.img_nw[i], pd.img_nh[i], pd.iw[i], pd.ih[i]);
    }
    if (pd.svgs != ps.svgs)
        fail_msg("%d <svg> in the source, %d in the page", ps.svgs, pd.svgs);
    for (int i = 0; i < pd.svgs; i++) {
        if (pd.svg_shapes[i] < 10 || pd.sw[i] < 100 || pd.sh[i] < 100)
            fail_msg("SVG %d: %d drawn elements, %.0f x %.0f px (a plot has axes, labels and curves)", i + 1,
                     pd.svg_shapes[i], pd.sw[i], pd.sh[i]);
    }
    if (pd.evil_cells != 1)
        fail_msg("the failed cell's reason shows as text in %d cells, expected 1 (escaping)", pd.evil_cells);
    assert_true(pd.height > 500);

    /* 2: the unmodified page, screenshot of its full height */
    int shot_h = pd.height < 16000 ? pd.height : 16000;
    char shot[700], size[64], shot_arg[800];
    snprintf(shot, sizeof shot, "%s/report.png", dir);
    snprintf(shot_arg, sizeof shot_arg, "--screenshot=%s", shot);
    snprintf(size, sizeof size, "--window-size=1280,%d", shot_h);
    snprintf(url, sizeof url, "file://%s", html_path);
    snprintf(p, sizeof p, "%s/shot.out", dir);
    const char *sargs[] = { shot_arg, size, "--virtual-time-budget=5000" };
    double t_shot = run_chromium(dir, url, sargs, (int)SW_ARRAY_LEN(sargs), p);
    sw_image im = SW_IMAGE_INIT;
    if (sw_image_read(shot, &im, &err) != 0)
        fail_msg("screenshot: %s", err.msg);
    assert_int_equal(im.width, 1280);
    assert_int_equal(im.height, shot_h);
    /* not a blank page: dark text and table rules, and colour from the plots
     * and the rendered frames */
    long dark = 0, colour = 0;
    for (int y = 0; y < im.height; y++)
        for (int x = 0; x < im.width; x++) {
            const float *q = sw_image_px(&im, x, y);
            float mx = q[0] > q[1] ? (q[0] > q[2] ? q[0] : q[2]) : (q[1] > q[2] ? q[1] : q[2]);
            float mn = q[0] < q[1] ? (q[0] < q[2] ? q[0] : q[2]) : (q[1] < q[2] ? q[1] : q[2]);
            dark += mx < 0.3f;
            colour += mx - mn > 0.25f;
        }
    sw_image_free(&im);
    if (dark < 2000 || colour < 500)
        fail_msg("the screenshot looks empty: %ld dark and %ld coloured pixels", dark, colour);

    const char *adir = getenv("SW_ARTEFACTS");
    if (!adir || !*adir)
        adir = "tests/artefacts";
    if (sw_mkdir_p(adir, &err) != 0)
        fail_msg("artefacts: %s", err.msg);
    snprintf(p, sizeof p, "%s/report.png", adir);
    copy_file(shot, p);
    snprintf(p, sizeof p, "%s/report.html", adir);
    copy_file(html_path, p);
    print_message("chromium: checker %.1f s, screenshot %.1f s; %d tables, %d images, %d SVGs; screenshot "
                  "1280x%d in %s/report.png\n", t_dom, t_shot, pd.tables, pd.imgs, pd.svgs, shot_h, adir);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test_setup_teardown(test_report_in_chromium, make_tmp, remove_tmp),
};

SW_TEST_MAIN("report_html", tests)
