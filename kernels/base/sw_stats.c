#include "sw_stats.h"

#include <stdlib.h>
#include <string.h>

int sw_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

void sw_sort_doubles(double *v, int n)
{
    if (n > 1)
        qsort(v, (size_t)n, sizeof *v, sw_cmp_double);
}

double sw_quantile(const double *v, int n, double q)
{
    if (n <= 0)
        return 0;
    double *s = malloc((size_t)n * sizeof *s);
    if (!s)
        return v[0];
    memcpy(s, v, (size_t)n * sizeof *s);
    sw_sort_doubles(s, n);
    double pos = q * (n - 1);
    int i = (int)pos;
    double f = pos - i, r = i + 1 < n ? s[i] + f * (s[i + 1] - s[i]) : s[i];
    free(s);
    return r;
}

double sw_median(const double *v, int n)
{
    return sw_quantile(v, n, 0.5);
}
