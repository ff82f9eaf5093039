/* bench_fit.c: the growth exponent of a cost: least squares on log-log axes (bench.h). */
#include <math.h>

#include "bench/bench.h"

int bench_fit_loglog(const double *x, const double *y, int n, double *slope, double *coef,
                     double *r2)
{
    /* two passes (means first): the centred sums stay accurate when x spans decades */
    double sx = 0, sy = 0;
    int m = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(x[i]) && isfinite(y[i]) && x[i] > 0 && y[i] > 0) {
            sx += log(x[i]);
            sy += log(y[i]);
            m++;
        }
    if (m < 2) return -1;
    const double mx = sx / m, my = sy / m;
    double sxx = 0, sxy = 0, syy = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(x[i]) && isfinite(y[i]) && x[i] > 0 && y[i] > 0) {
            const double dx = log(x[i]) - mx, dy = log(y[i]) - my;
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
        }
    if (!(sxx > 0)) return -1;
    const double b = sxy / sxx;
    *slope = b;
    if (coef) *coef = exp(my - b * mx);
    if (r2) *r2 = syy > 0 ? (sxy * sxy) / (sxx * syy) : 1.0;
    return 0;
}
