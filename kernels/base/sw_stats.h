/*
 * sw_stats — order statistics over arrays of doubles: the one comparator,
 * quantiles and the median that timings, tuning, probes and reports share.
 *
 * Quantiles interpolate linearly between order statistics (the "type 7"
 * rule of R and NumPy's default): q = 0 is the minimum, q = 1 the maximum,
 * q = 0.5 the median (the mean of the two middle values for even n).
 */
#ifndef SW_STATS_H
#define SW_STATS_H

/* qsort comparator for doubles, ascending (NaN compares equal to anything:
 * callers keep NaN out). */
int sw_cmp_double(const void *a, const void *b);

/* Sorts v[0..n) ascending in place. */
void sw_sort_doubles(double *v, int n);

/* The q-quantile of v[0..n) (a sorted copy; v is left as it is); 0 when
 * n <= 0. Out of memory for the copy: v[0]. */
double sw_quantile(const double *v, int n, double q);
/* sw_quantile(v, n, 0.5). */
double sw_median(const double *v, int n);

#endif
