/* spherical_triangle.c: solid angles of triangles and uniform directions in them
 * (spherical_triangle.h). */
#include "../spherical_triangle.h"

double tr_triangle_solid_angle(vec3 p, vec3 a, vec3 b, vec3 c) {
    vec3 x = v3_normalize(v3_sub(a, p)), y = v3_normalize(v3_sub(b, p)), z = v3_normalize(v3_sub(c, p));
    double num = fabs(v3_dot(x, v3_cross(y, z)));
    double den = 1.0 + v3_dot(x, y) + v3_dot(y, z) + v3_dot(z, x);
    double w = 2.0 * atan2(num, den);
    return isfinite(w) && w > 0.0 ? w : 0.0;
}

/* the angle between unit vectors, accurate near 0 and pi (pbrt-v4's AngleBetween) */
static double angle_between(vec3 u, vec3 v) {
    if (v3_dot(u, v) < 0.0) return TR_PI - 2.0 * asin(tr_fmin(1.0, 0.5 * v3_length(v3_add(u, v))));
    return 2.0 * asin(tr_fmin(1.0, 0.5 * v3_length(v3_sub(v, u))));
}

/* v's part orthogonal to the unit vector w, normalised */
static vec3 orthogonal(vec3 v, vec3 w) { return v3_normalize(v3_sub(v, v3_scale(w, v3_dot(v, w)))); }

int tr_spherical_triangle_sample(vec3 p, vec3 a0, vec3 b0, vec3 c0, double u1, double u2, vec3 *wi) {
    vec3 a = v3_normalize(v3_sub(a0, p)), b = v3_normalize(v3_sub(b0, p)), c = v3_normalize(v3_sub(c0, p));
    /* the great circles' normals through each edge */
    vec3 nab = v3_cross(a, b), nbc = v3_cross(b, c), nca = v3_cross(c, a);
    double lab = v3_length(nab), lbc = v3_length(nbc), lca = v3_length(nca);
    if (!(lab > 0.0 && lbc > 0.0 && lca > 0.0)) return 0;
    nab = v3_scale(nab, 1.0 / lab);
    nbc = v3_scale(nbc, 1.0 / lbc);
    nca = v3_scale(nca, 1.0 / lca);
    /* the interior angles at a, b, c; their sum less pi is the solid angle */
    double alpha = angle_between(nab, v3_neg(nca)), beta = angle_between(nbc, v3_neg(nab)),
           gamma = angle_between(nca, v3_neg(nbc));
    double area_pi = alpha + beta + gamma; /* Omega + pi */
    if (!(area_pi > TR_PI)) return 0;
    /* the sub-triangle a b' c' of area u1 Omega: where c' lies on the arc a c */
    double ap = TR_PI + u1 * (area_pi - TR_PI);
    double sa = sin(alpha), ca = cos(alpha), sp = sin(ap), cp = cos(ap);
    double sin_phi = sp * ca - cp * sa, cos_phi = cp * ca + sp * sa;
    double k1 = cos_phi + ca, k2 = sin_phi - sa * v3_dot(a, b);
    double den = (k2 * sin_phi + k1 * cos_phi) * sa;
    double cos_bp = den != 0.0 ? tr_clamp((k2 + (k2 * cos_phi - k1 * sin_phi) * ca) / den, -1.0, 1.0) : 1.0;
    double sin_bp = sqrt(tr_fmax(0.0, 1.0 - cos_bp * cos_bp));
    vec3 cprime = v3_add(v3_scale(a, cos_bp), v3_scale(orthogonal(c, a), sin_bp));
    /* then uniformly in cos along the arc from b to c' */
    double cos_t = 1.0 - u2 * (1.0 - v3_dot(cprime, b));
    double sin_t = sqrt(tr_fmax(0.0, 1.0 - cos_t * cos_t));
    vec3 d = v3_add(v3_scale(b, cos_t), v3_scale(orthogonal(cprime, b), sin_t));
    double n2 = v3_dot(d, d);
    if (!(n2 > 0.0) || !isfinite(n2)) return 0;
    *wi = v3_scale(d, 1.0 / sqrt(n2));
    return 1;
}
