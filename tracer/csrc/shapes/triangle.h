/* triangle.h: ray-triangle intersection, two ways (inline: the BVH leaves call
 * them for every candidate triangle).
 *
 * Möller–Trumbore (Möller & Trumbore 1997), the lecture's reference: solve
 * o + t d = (1 - u - v) p0 + u p1 + v p2 by Cramer's rule on
 * [-d, e1, e2] (t u v)^T = o - p0 with e1 = p1 - p0, e2 = p2 - p0.  No epsilon
 * on the determinant (an absolute epsilon is not scale invariant): det = 0 is a
 * miss, the range tests reject NaN.  Not watertight: u and v of two triangles
 * sharing an edge come from different operand orders, so a ray through the edge
 * can miss both.
 *
 * Watertight (Woop, Benthin and Wald 2013, the default): translate the vertices
 * to the ray origin, permute so the ray's largest direction component is z,
 * shear so the ray becomes the +z axis, and test the signs of the 2-D edge
 * functions U, V, W.  A shared edge's function is computed from the same two
 * transformed vertices in both triangles, so it is exactly negated between them
 * and a ray through the edge (or a vertex) hits at least one triangle.  Both
 * signs are accepted (no back-face culling); a triangle whose three edge
 * functions are all zero (a ray in its plane, or a degenerate triangle) misses.
 * All arithmetic is in double from float32 vertices; the watertight test reads
 * the vertex coordinates in the ray's permuted axis order straight from the
 * float arrays (no per-component branches).
 */
#ifndef TR_TRIANGLE_H
#define TR_TRIANGLE_H

#include "../core.h"

static inline int tr_triangle_intersect(vec3 o, vec3 d, vec3 p0, vec3 p1, vec3 p2, double tmin, double tmax,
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

/* The watertight test's per-ray set-up: the axis permutation (kz the largest
 * direction component), the shear, and the origin in permuted order. */
typedef struct {
    int kx, ky, kz;
    double sx, sy, sz;
    double ox, oy, oz;
} tr_watertight_ray;

static inline tr_watertight_ray tr_watertight_setup(vec3 o, vec3 d) {
    tr_watertight_ray w;
    double a[3] = {fabs(d.x), fabs(d.y), fabs(d.z)};
    int kz = a[0] > a[1] ? (a[0] > a[2] ? 0 : 2) : (a[1] > a[2] ? 1 : 2);
    int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
    double dd[3] = {d.x, d.y, d.z}, oo[3] = {o.x, o.y, o.z};
    if (dd[kz] < 0.0) { /* keep the winding: swap x and y */
        int tmp = kx;
        kx = ky;
        ky = tmp;
    }
    w.kx = kx;
    w.ky = ky;
    w.kz = kz;
    w.sx = dd[kx] / dd[kz];
    w.sy = dd[ky] / dd[kz];
    w.sz = 1.0 / dd[kz];
    w.ox = oo[kx];
    w.oy = oo[ky];
    w.oz = oo[kz];
    return w;
}

/* p0, p1, p2: the vertices' three float coordinates each. */
static inline int tr_triangle_intersect_watertight(const tr_watertight_ray *w, const float *p0, const float *p1,
                                                   const float *p2, double tmin, double tmax, double *t, double *b1,
                                                   double *b2) {
    /* translate to the origin, permute, shear */
    double az = p0[w->kz] - w->oz, bz = p1[w->kz] - w->oz, cz = p2[w->kz] - w->oz;
    double ax = (p0[w->kx] - w->ox) - w->sx * az, ay = (p0[w->ky] - w->oy) - w->sy * az;
    double bx = (p1[w->kx] - w->ox) - w->sx * bz, by = (p1[w->ky] - w->oy) - w->sy * bz;
    double cx = (p2[w->kx] - w->ox) - w->sx * cz, cy = (p2[w->ky] - w->oy) - w->sy * cz;
    double U = cx * by - cy * bx;
    double V = ax * cy - ay * cx;
    double W = bx * ay - by * ax;
    if ((U < 0.0 || V < 0.0 || W < 0.0) && (U > 0.0 || V > 0.0 || W > 0.0)) return 0;
    double det = U + V + W;
    if (det == 0.0) return 0;
    double T = w->sz * (U * az + V * bz + W * cz);
    double tt = T / det;
    if (!(tt > tmin && tt < tmax)) return 0;
    *t = tt;
    *b1 = V / det; /* weight of p1 */
    *b2 = W / det; /* weight of p2 */
    return 1;
}

#endif
