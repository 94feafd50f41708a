/* The paper's findings: figure, sentence, test and evaluator of each, and
 * evaluating them all (sw_report_paper.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sw_report_paper_int.h"

/* ---- the findings ---------------------------------------------------------------------- */

typedef struct finding {
    const char *id, *figure, *sentence, *test;
    void (*eval)(sw_paper_ctx *c);
    const char *undecidable;   /* always undecidable, why (NULL: evaluated) */
} finding;

#define OLD512 "old, mri-brain-512, "
static const finding table[] = {
    { "fig2", "Fig. 2, section 2",
      "[shear-warp is] almost 4-7 times faster than a functionally \"equivalent\" efficient ray-casting algorithm",
      "serial shear-warp against the reference ray caster on one machine", NULL,
      "a native comparison (`shearbench compare`), not in the simulated records" },
    { "fig4", "Fig. 4, section 3.4.1",
      "it does not obtain nearly as good self-relative speedup on multiprocessors as a ray caster",
      OLD512 "each of DASH, Challenge, simulator: efficiency S(P)/P at the machine's largest P (32; Challenge 16) "
             "below 0.75 and below its efficiency at P = 4", sw_paper_ev_fig4, NULL },
    { "fig5-dash", "Fig. 5, section 3.4.1",
      "About 50% of the execution time is spent in the memory system on DASH with 32 processors, compared with 18% "
      "on a single processor",
      OLD512 "DASH: memory-stall share of the steady frames' time 35-65% at P = 32 and 9-27% at P = 1", sw_paper_ev_fig5a,
      NULL },
    { "fig5-major", "Fig. 5, section 3.4.1",
      "It is clearly the time spent stalled on the memory system that dominates the decline in parallel "
      "performance ... The memory stall fraction is a little smaller on the other systems",
      OLD512 "at the largest P of DASH, Challenge and simulator: memory stall above sync + idle, and DASH's share the "
             "largest of the three", sw_paper_ev_fig5b, NULL },
    { "fig6-dash", "Fig. 6, section 3.4.1",
      "Speedups on the distributed-memory DASH are in all cases considerably smaller than on the centralized-memory "
      "Challenge",
      "old, the MRI heads 128, 256, 512 at P = 16: DASH's speedup at most 0.9 x the Challenge's", sw_paper_ev_fig6a, NULL },
    { "fig6-256", "Fig. 6, section 3.4.1",
      "the speedup on DASH is best for the intermediate 256^3 data set and degrades for the smaller and larger ones",
      "old on DASH at P = 32: the 256 head's speedup above the 128's and the 512's", sw_paper_ev_fig6b, NULL },
    { "s344-challenge", "Fig. 6, section 3.4.4",
      "On the centralized-memory Challenge, the difference in cost between communication and capacity misses is "
      "very small, so the differences across data set sizes are smaller as well",
      "old at P = 16: max/min speedup over the three MRI heads smaller on the Challenge than on DASH", sw_paper_ev_chal_sizes,
      NULL },
    { "fig7-classes", "Fig. 7, section 3.4.2", "Most of the cache misses are due to replacements and true sharing",
      OLD512 "simulator, steady frames, cold misses left out: capacity + conflict + true sharing at least 80% of the "
             "misses at every P = 2..32", sw_paper_ev_fig7a, NULL },
    { "fig7-true", "Fig. 7, section 3.4.2",
      "As the number of processors increases, true sharing misses dominate",
      OLD512 "simulator: true sharing's share of the non-cold steady misses rising from P = 2 to 32, the largest class "
             "at P = 32", sw_paper_ev_fig7b, NULL },
    { "fig7-capacity", "Fig. 7, section 3.4.2",
      "Capacity misses decrease, due to larger aggregate cache space for the same data set",
      OLD512 "simulator: capacity misses per reference lower at P = 32 than at P = 1", sw_paper_ev_fig7c, NULL },
    { "fig7-rate", "Fig. 7, section 3.4.2",
      "the overall miss rate does not increase very quickly with the number of processors",
      OLD512 "simulator: steady miss rate at P = 32 at most 2 x P = 1's", sw_paper_ev_fig7d, NULL },
    { "fig7-remote", "Fig. 7, section 3.4.2",
      "a much larger fraction of the misses are remote (not satisfied locally), and the misses undergo "
      "significantly greater contention",
      OLD512 "simulator: remote share of the misses higher at P = 32 than at P = 2, contention cycles a miss at least "
             "1.5 x P = 2's", sw_paper_ev_fig7e, NULL },
    { "s342-interface", "section 3.4.2",
      "the major source of inherent communication is at the interface between the compositing and warp phases",
      OLD512 "simulator, P = 32: more true-sharing misses in the warp (reading what others composited) than in the "
             "compositing", sw_paper_ev_interface, NULL },
    { "s342-remote-capacity", "section 3.4.2",
      "while the capacity miss rate decreases, more of the capacity misses are satisfied remotely",
      "capacity misses split by where they were served", NULL,
      "the records split misses by class and, apart, by where they were served, not both" },
    { "fig8-fall", "Fig. 8, section 3.4.3",
      "The true sharing miss rate as well as the cold and capacity miss rates drop quickly with increasing line "
      "size, at least up to 256 bytes",
      OLD512 "simulator, P = 32, lines 16..256 B (1 MB 4-way kept): true-sharing, cold and capacity misses per "
             "reference (all frames) lower at every doubling, at 256 B at most a quarter of 16 B's", sw_paper_ev_fig8a, NULL },
    { "fig8-false", "Fig. 8, section 3.4.3", "false sharing does not become a particularly major issue",
      OLD512 "simulator, P = 32: false sharing at most 20% of the misses at every line size", sw_paper_ev_fig8b, NULL },
    { "s343-dash-rate", "section 3.4.3",
      "DASH experiences a much higher miss rate than those systems [Challenge, simulator] in both uniprocessor and "
      "multiprocessor executions",
      OLD512 "the coherent cache's steady miss rate on DASH at least 1.5 x the Challenge's and the simulator's at "
             "P = 1 and P = 16", sw_paper_ev_dash_rate, NULL },
    { "s343-sim-dash", "section 3.4.3",
      "the speedups on the simulator being better than on DASH despite the faster processors modeled",
      OLD512 "speedup at P = 32 higher on the simulator than on DASH", sw_paper_ev_sim_vs_dash, NULL },
    { "fig9-p", "Fig. 9, section 3.4.4",
      "the size of the important working set of the parallel shear warp program is quite independent of the number "
      "of processors used",
      OLD512 "simulator, 64 B 4-way caches 1 KB-16 MB: the knee (records' rule) at P = 1..32 within a factor 2",
      sw_paper_ev_fig9a, NULL },
    { "fig9-n2", "Fig. 9, section 3.4.4",
      "[it] grows with the size of the data set ... roughly proportional to the size of a plane through the volume "
      "... proportional to n^2",
      "old, P = 32, the MRI heads 128, 256, 512, 640: the knee not smaller for a larger head, and growing as n^k "
      "with k in 1.5..2.5 (least squares over the four heads; n the volume's longest edge)", sw_paper_ev_fig9b, NULL },
    { "fig12-better", "Figs. 12, 13, section 5.1", "The new algorithm's speedups are better",
      "DASH and simulator, the three MRI heads: new/old of the steady frame time below 1 at every P = 8, 16, 32",
      sw_paper_ev_fig12a, NULL },
    { "fig12-larger", "Figs. 12, 13, section 5.1",
      "and especially so for larger data sets and larger number of processors",
      "DASH and simulator: old/new at P = 32 growing 128 < 256 < 512, and at 512 larger at P = 32 than at P = 8",
      sw_paper_ev_fig12b, NULL },
    { "fig14-stall", "Fig. 14, section 5.1",
      "major difference between the old and new parallel programs is in data access stall",
      "DASH and simulator, 512, P = 32: memory stall more than half of old's minus new's processor time a frame",
      sw_paper_ev_fig14a, NULL },
    { "fig14-overhead", "Fig. 14, section 5.1", "[data access stall] no longer dominates the overhead",
      "DASH and simulator, 512, P = 32: memory stall at most half of new's non-busy time", sw_paper_ev_fig14b, NULL },
    { "fig14-balance", "Fig. 14, section 5.1", "load balance is preserved in the new parallel shear warper as well",
      "DASH and simulator, 512, P = 32: new's sync + idle share at most old's + 5 points", sw_paper_ev_fig14c, NULL },
    { "fig15-ct", "Fig. 15, section 5.1", "the results are similar to the CT human head data sets as well",
      "phantom-ct-511 (511^3 CT head phantom) on DASH and the simulator: new/old below 1 at P = 8, 16, 32 and "
      "lower at 32 than at 8", sw_paper_ev_fig15, NULL },
    { "fig16-true", "Fig. 16, section 5.2",
      "the new algorithm greatly decreases the sharing misses, particularly true sharing misses",
      "simulator, 512, steady frames: new/old of true-sharing misses a frame at most 0.5 at P = 16 and 32",
      sw_paper_ev_fig16a, NULL },
    { "fig16-false", "Fig. 16, section 5.2", "False sharing misses are also reduced somewhat",
      "simulator, 512, steady frames: new/old of false-sharing misses a frame below 1 at P = 16 and 32", sw_paper_ev_fig16b,
      NULL },
    { "fig17-lines", "Fig. 17, section 5.3", "the new algorithm benefits even more from even longer cache lines",
      "simulator, 512, P = 32: steady miss rate at 256 B lines over 16 B lines lower for new than for old", sw_paper_ev_fig17,
      NULL },
    { "s54-capacity", "section 5.4", "the new program reduces not only communication but also capacity misses",
      "simulator, 512, P = 32: new/old of steady capacity misses a frame below 1", sw_paper_ev_capacity, NULL },
    { "fig18-p", "Fig. 18a, section 5.4",
      "unlike in the old program, the working set of the new program decreases (slowly) with increasing number of "
      "processors",
      "new, 512, simulator caches 1 KB-16 MB: the knee (records' rule) not larger at each doubling of P = 1..32, "
      "smaller at 32 than at 1", sw_paper_ev_fig18a, NULL },
    { "fig18-64k", "Fig. 18b, section 5.4",
      "Even for the data set as big as 512^3 voxels, the working set is as small as 64K bytes",
      "new, 512, P = 32: the knee in 32-128 KB", sw_paper_ev_fig18b, NULL },
    { "s54-tighter", "Figs. 9, 18, section 5.4", "the new program has tighter working sets than the old program",
      "P = 32, each MRI head: new's knee at most old's", sw_paper_ev_tighter, NULL },
    { "s54-dash-sizes", "Fig. 12, section 5.4",
      "unlike the old program, this program speeds up better on DASH for bigger data sets",
      "new on DASH at P = 32: speedup growing 128 < 256 < 512", sw_paper_ev_new_dash_sizes, NULL },
    { "s41-warp", "section 4.1",
      "even without stealing, the resulting load imbalance in warp does not hurt overall performance much",
      "new, simulator, 512, P = 32: the largest thread's warp minus the mean at most 5% of the frames' time",
      sw_paper_ev_warp_balance, NULL },
    { "s42-profiling", "section 4.2", "profiling adds 10% to 15% overhead to the compositing time for a frame",
      "new, simulator, 512, every frame profiled (step 15): (profile + partition) / compositing in 5-20% at P = 16 "
      "and 32", sw_paper_ev_s42, NULL },
    { "s43-serial", "section 4.3",
      "[a serial partition] increases the original compositing time by 50% compared with the old shear warper",
      "simulator, 512, step 15, P = 32: new-serialpart's compositing + profile + partition a frame at least 1.25 x "
      "old's compositing", sw_paper_ev_s43, NULL },
    { "s44-steal", "section 4.4",
      "[stealing single scanlines] resulted in a synchronization overhead for task stealing about 10 times higher "
      "than that in the original parallel algorithm",
      "simulator, 512, P = 32: new at steal chunk 1 against old (tuned): lock waits + queue references a frame at "
      "least 5 x old's", sw_paper_ev_s44, NULL },
    { "fig19-origin", "Fig. 19, section 5.5.1", "The new algorithm outperforms the old one significantly",
      "Origin2000, 512, P = 16: new/old at most 0.9", sw_paper_ev_fig19, NULL },
    { "fig20-svm", "Fig. 20, section 5.5.2",
      "the new algorithm substantially outperforms the old one on the SVM platform",
      "SVM, the 256 and 512 heads, P = 32: new/old at most 0.8", sw_paper_ev_fig20, NULL },
    { "s6-svm-vastly", "section 6",
      "vastly improved speedups on software page-based shared virtual memory platforms",
      "SVM, 512, P = 32: new's speedup at least 1.5 x old's", sw_paper_ev_svm_vastly, NULL },
    { "fig21-wait", "Fig. 21, section 5.5.2",
      "the old parallel program has extremely high data and barrier wait time",
      "SVM, old, 512, P = 32: data wait + barrier at least half the steady frames' time", sw_paper_ev_fig21a, NULL },
    { "fig21-barrier", "Fig. 21, section 5.5.2",
      "The barrier between the compositing and warp phases is very expensive, not due to the barrier operation "
      "itself or the computational load imbalance, but due to the contention induced by communication",
      "old, 512, P = 32: the barrier's share on SVM at least 2 x on the simulator (the same program and imbalance, "
      "cheap communication)", sw_paper_ev_fig21b, NULL },
    { "fig22-wait", "Fig. 22, section 5.5.2",
      "the new parallel shear warper greatly reduces communication and contention, resulting in less data and "
      "barrier wait time",
      "SVM, 512, P = 32: new/old of data wait a frame at most 0.5, new's barrier wait lower", sw_paper_ev_fig22a, NULL },
    { "fig22-lock", "Fig. 22, section 5.5.2", "Even though the lock overhead is a bit higher",
      "SVM, 512, P = 32: new's lock time a frame above old's", sw_paper_ev_fig22b, NULL },
    { "s1-order", "sections 1, 6",
      "The magnitude of the improvement increases as we move along these types of systems",
      "512, at each machine's P (Challenge, Origin2000 16; DASH, simulator, SVM 32): old/new increasing Challenge < "
      "DASH < simulator < Origin2000 < SVM", sw_paper_ev_order, NULL },
    { "s1-five", "sections 1, 6",
      "this new method performs substantially better on five very different types of shared address space "
      "platforms",
      "512, at each machine's P: new/old below 1 on all five", sw_paper_ev_five, NULL },
    { "goal-dsm", "goal",
      "[the project's goal] sim-dsm, P = 32: new/old <= 0.8",
      "simulator, 512, P = 32, both at their tuned chunks: new/old of the steady frame time at most 0.8",
      sw_paper_ev_goal_ratio, NULL },
    { "goal-idle", "goal", "[the project's goal] new's idle share <= old's + 5 points",
      "simulator, 512, P = 32: new's idle share of the steady frames' time at most old's + 5 points", sw_paper_ev_goal_idle,
      NULL },
};

int sw_paper_count(void)
{
    return (int)SW_ARRAY_LEN(table);
}

const char *sw_paper_id(int i)
{
    return i >= 0 && i < sw_paper_count() ? table[i].id : NULL;
}

const char *sw_paper_verdict_name(sw_paper_verdict v)
{
    return v == SW_PAPER_HOLDS ? "holds" : v == SW_PAPER_NOT ? "does not hold" : "undecidable";
}

int sw_paper_evaluate(const char *const *inputs, int n, sw_paper_eval *out, sw_error *err)
{
    memset(out, 0, sizeof *out);
    sw_paper_set s = { 0 };
    for (int i = 0; i < n; i++)
        if (sw_paper_load(inputs[i], &s, err) != 0) {
            free(s.r);
            return -1;
        }
    out->rows = calloc(SW_ARRAY_LEN(table), sizeof *out->rows);
    if (!out->rows) {
        free(s.r);
        return sw_error_set(err, "out of memory");
    }
    out->n = (int)SW_ARRAY_LEN(table);
    out->records = s.n;
    out->paper_records = s.paper;
    for (int i = 0; i < out->n; i++) {
        const finding *f = &table[i];
        sw_paper_row *o = &out->rows[i];
        o->id = f->id;
        o->figure = f->figure;
        o->sentence = f->sentence;
        o->test = f->test;
        if (f->undecidable) {
            o->verdict = SW_PAPER_UNDECIDABLE;
            snprintf(o->why, sizeof o->why, "%s", f->undecidable);
        } else {
            sw_paper_ctx c = { .s = &s, .o = o };
            f->eval(&c);
            if (c.nmiss) {
                /* the numbers of the records that are there would be half a test */
                o->verdict = SW_PAPER_UNDECIDABLE;
                o->number[0] = '\0';
                snprintf(o->why, sizeof o->why, "no record of %s", c.miss);
            } else if (!c.checked) {
                o->verdict = SW_PAPER_UNDECIDABLE;
                if (!o->why[0])
                    snprintf(o->why, sizeof o->why, "the records give nothing to test");
            } else {
                o->verdict = c.fail ? SW_PAPER_NOT : SW_PAPER_HOLDS;
                if (!c.fail)
                    o->why[0] = '\0';
            }
        }
        out->holds += o->verdict == SW_PAPER_HOLDS;
        out->not_holds += o->verdict == SW_PAPER_NOT;
        out->undecidable += o->verdict == SW_PAPER_UNDECIDABLE;
    }
    free(s.r);
    return 0;
}

void sw_paper_eval_free(sw_paper_eval *e)
{
    free(e->rows);
    memset(e, 0, sizeof *e);
}

const sw_paper_row *sw_paper_find(const sw_paper_eval *e, const char *id)
{
    for (int i = 0; i < e->n; i++)
        if (!strcmp(e->rows[i].id, id))
            return &e->rows[i];
    return NULL;
}
