/* The findings of the paper as a report section (sw_report_paper.h). */
#include "sw_report_paper.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_report_extra.h"

/* ---- the report section ------------------------------------------------------------- */

int sw_report_paper_build(const char *const *inputs, int n, const char *out_dir, sw_report_paper *out,
                          sw_error *err)
{
    memset(out, 0, sizeof *out);
    sw_paper_eval e;
    if (sw_paper_evaluate(inputs, n, &e, err) != 0)
        return -1;
    sw_rx_buf md = { 0 }, html = { 0 }, term = { 0 };
    sw_rx_table csv = { 0 };
    int rc = 0;
    if (e.paper_records > 0) {
        sw_rx_printf(&md, "## Findings of the paper\n\n");
        sw_rx_printf(&md,
                     "Each finding of the paper with the test that decides it (reports/paper.md), the numbers "
                     "the records give, and the verdict: %d hold, %d do not hold, %d undecidable (of %d; %d "
                     "simulated records, %d from the paper recipes). Frame times are the mean simulated frame "
                     "over the steady frames (after the first `warmup`), each variant at its tuned chunk; "
                     "shares are of the steady frames' processor time.\n\n",
                     e.holds, e.not_holds, e.undecidable, e.n, e.records, e.paper_records);
        sw_rx_printf(&md, "| finding | figure | the paper | test | the records | verdict |\n"
                          "|:---|:---|:---|:---|:---|:---|\n");
        sw_rx_printf(&html, "<h2>Findings of the paper</h2>\n<p>%d hold, %d do not hold, %d undecidable (of %d).</p>\n"
                            "<table><tr><th>finding</th><th class=\"t\">figure</th><th class=\"t\">the paper</th>"
                            "<th class=\"t\">test</th><th class=\"t\">the records</th><th class=\"t\">verdict</th></tr>\n",
                     e.holds, e.not_holds, e.undecidable, e.n);
        sw_rx_printf(&term, "\nFindings of the paper: %d hold, %d do not hold, %d undecidable (of %d)\n", e.holds,
                     e.not_holds, e.undecidable, e.n);
        if (sw_rx_table_init_head(&csv, "id,figure,verdict,number,why,test", 0) != 0)
            rc = sw_error_set(err, "out of memory");
        for (int i = 0; i < e.n; i++) {
            const sw_paper_row *r = &e.rows[i];
            char verdict[900];
            snprintf(verdict, sizeof verdict, "%s%s%s", sw_paper_verdict_name(r->verdict), r->why[0] ? ": " : "",
                     r->why);
            sw_rx_printf(&md, "| %s | ", r->id);
            sw_rx_md(&md, r->figure);
            sw_rx_printf(&md, " | ");
            sw_rx_md(&md, r->sentence);
            sw_rx_printf(&md, " | ");
            sw_rx_md(&md, r->test);
            sw_rx_printf(&md, " | ");
            sw_rx_md(&md, r->number[0] ? r->number : "-");
            sw_rx_printf(&md, " | **%s**%s", sw_paper_verdict_name(r->verdict), r->why[0] ? ": " : "");
            sw_rx_md(&md, r->why);
            sw_rx_printf(&md, " |\n");
            const char *cells[6] = { r->id, r->figure, r->sentence, r->test, r->number[0] ? r->number : "-", verdict };
            sw_rx_printf(&html, "<tr>");
            for (int k = 0; k < 6; k++) {
                sw_rx_printf(&html, k ? "<td class=\"t\">" : "<td>");
                sw_rx_html(&html, cells[k]);
                sw_rx_printf(&html, "</td>");
            }
            sw_rx_printf(&html, "</tr>\n");
            sw_rx_printf(&term, "  %-22s %-13s %s\n", r->id, sw_paper_verdict_name(r->verdict),
                         r->number[0] ? r->number : "-");
            if (r->why[0])
                sw_rx_printf(&term, "  %-22s %-13s %s\n", "", "", r->why);
            const char *fields[6] = { r->id, r->figure, sw_paper_verdict_name(r->verdict), r->number, r->why, r->test };
            sw_rx_table_append(&csv);
            for (int k = 0; k < 6; k++)
                sw_rx_table_next(&csv, "%s", fields[k]);
        }
        sw_rx_printf(&md, "\n");
        sw_rx_printf(&html, "</table>\n");
        char path[1400];
        snprintf(path, sizeof path, "%s/findings.csv", out_dir);
        if (rc == 0)
            rc = sw_rx_write_csv(path, &csv, err);
        out->findings = e.n;
    }
    if (md.oom || html.oom || term.oom) {
        rc = sw_error_set(err, "out of memory");
    }
    sw_rx_table_free(&csv);
    sw_paper_eval_free(&e);
    out->md = md.s ? md.s : strdup("");
    out->html = html.s ? html.s : strdup("");
    out->term = term.s ? term.s : strdup("");
    if (!out->md || !out->html || !out->term) {
        sw_report_paper_free(out);
        return sw_error_set(err, "out of memory");
    }
    return rc;
}

void sw_report_paper_free(sw_report_paper *p)
{
    free(p->md);
    free(p->html);
    free(p->term);
    memset(p, 0, sizeof *p);
}
