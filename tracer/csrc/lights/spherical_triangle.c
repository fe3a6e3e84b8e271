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

/* v's part orthogonal to the unit vector w, normalised */
static vec3 orthogonal(vec3 v, vec3 w) { return v3_normalize(v3_sub(v, v3_scale(w, v3_dot(v, w)))); }

int tr_spherical_triangle_sample(vec3 p, vec3 a0, vec3 b0, vec3 c0, double omega, double u1, double u2,
                                 vec3 *wi) {
    if (!(omega > 0.0)) return 0;
    vec3 a = v3_normalize(v3_sub(a0, p)), b = v3_normalize(v3_sub(b0, p)), c = v3_normalize(v3_sub(c0, p));
    /* the great circles' normals through the edges at a */
    vec3 nab = v3_cross(a, b), nca = v3_cross(c, a);
    double lab = v3_length(nab), lca = v3_length(nca);
    if (!(lab > 0.0 && lca > 0.0)) return 0;
    nab = v3_scale(nab, 1.0 / lab);
    nca = v3_scale(nca, 1.0 / lca);
    /* the interior angle alpha at a, between the planes a b and a c, by its cosine and sine
     * (no angle needed: the sum of the three angles, less pi, is omega, given) */
    double ca = -v3_dot(nab, nca), sa = v3_length(v3_cross(nab, nca));
    /* the sub-triangle a b' c' of area u1 omega, where c' lies on the arc a c: its angles sum to
     * ap = pi + u1 omega, those at b' and c' to phi = ap - alpha */
    double sp = -sin(u1 * omega), cp = -cos(u1 * omega);       /* sin ap, cos ap */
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
