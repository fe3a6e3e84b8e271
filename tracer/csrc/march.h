/* march.h: what ray marching of height fields and sphere tracing of implicit
 * surfaces share once a march has converged. */
#ifndef TR_MARCH_H
#define TR_MARCH_H

#include "core.h"

/* The signed gap to the surface at o + t d: the height above a height field, the
 * distance to an implicit surface. */
typedef double (*tr_march_gap)(const void *shape, vec3 o, vec3 d, double t);

/* Refine a converged march with up to two secant steps on the last two samples, so
 * the hit does not lag by thr / cos (exact where the surface is locally planar).
 * gs = sign * gap(t) and gp = sign * gap(tp), tp < t, are positive on the side the
 * ray started. A step is taken only while the secant slope exceeds min_slope (not too
 * grazing to extrapolate), its root lies in [tp, t + reach + gs / slope] and it
 * lowers |gap|. Adds the evaluations to *n and returns the refined t. */
static inline double tr_march_secant(tr_march_gap gap, const void *shape, vec3 o, vec3 d,
                                     double sign, double tp, double gp, double t, double gs,
                                     double min_slope, double reach, int64_t *n) {
    for (int k = 0; k < 2; ++k) {
        double slope = (gp - gs) / (t - tp); /* -d gap / dt along the ray */
        if (!(slope > min_slope)) break;
        double tn = t + gs / slope;
        if (!(tn >= tp && tn <= t + reach + gs / slope)) break;
        double gn = sign * gap(shape, o, d, tn);
        ++*n;
        if (!(fabs(gn) < fabs(gs))) break;
        tp = t;
        gp = gs;
        t = tn;
        gs = gn;
    }
    return t;
}

#endif
