/* triangle.c: Möller–Trumbore ray-triangle intersection (Möller & Trumbore 1997).
 *
 * Solve o + t d = (1 - u - v) p0 + u p1 + v p2 by Cramer's rule on
 * [-d, e1, e2] (t u v)^T = o - p0 with e1 = p1 - p0, e2 = p2 - p0.
 * No epsilon on the determinant (an absolute epsilon is not scale invariant):
 * det = 0 (parallel rays, degenerate triangles) is a miss, and every other
 * case is decided by the range tests, which reject NaN.  The computation is
 * in double precision from float32 vertices.
 */
#include "../shape.h"

int tr_triangle_intersect(vec3 o, vec3 d, vec3 p0, vec3 p1, vec3 p2, double tmin, double tmax,
                          double *t, double *b1, double *b2) {
    vec3 e1 = v3_sub(p1, p0), e2 = v3_sub(p2, p0);
    vec3 pvec = v3_cross(d, e2);
    double det = v3_dot(e1, pvec);
    if (det == 0.0) return 0;
    double inv = 1.0 / det;
    vec3 tvec = v3_sub(o, p0);
    double u = v3_dot(tvec, pvec) * inv;
    if (!(u >= 0.0 && u <= 1.0)) return 0;
    vec3 qvec = v3_cross(tvec, e1);
    double v = v3_dot(d, qvec) * inv;
    if (!(v >= 0.0 && u + v <= 1.0)) return 0;
    double tt = v3_dot(e2, qvec) * inv;
    if (!(tt > tmin && tt < tmax)) return 0;
    *t = tt;
    *b1 = u;
    *b2 = v;
    return 1;
}
