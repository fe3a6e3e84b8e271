/* sdf.c: signed distance functions (the lecture's "common implicit surfaces"),
 * their operations, and ray marching / sphere tracing of them.
 *
 * Primitives follow Inigo Quilez's distance functions (iquilezles.org, in our
 * Z-up frame: the lecture's y axis is our z).  Exact SDFs: sphere, box, round
 * box, torus, plane, capsule, cylinder, capped cone, hexagonal prism.  Bounds
 * (never larger than the true distance): the infinite cone, the ellipsoid
 * (|p/r| - 1) min(r) and the octahedron (|x|+|y|+|z| - s)/sqrt(3).
 */
#include <string.h>

#include "../procedural.h"
#include "../march.h"
#include "../sdf.h"

/* ---- primitives ---- */

static inline double len2(double x, double y) { return sqrt(x * x + y * y); }

static double sd_sphere(vec3 p, const double *a) { return v3_length(p) - a[0]; }

static double sd_box(vec3 p, const double *a) {
    double qx = fabs(p.x) - a[0], qy = fabs(p.y) - a[1], qz = fabs(p.z) - a[2];
    double out = v3_length(v3(tr_fmax(qx, 0), tr_fmax(qy, 0), tr_fmax(qz, 0)));
    return out + tr_fmin(tr_fmax(qx, tr_fmax(qy, qz)), 0.0);
}

/* Signed round box: equals the lecture's (unsigned) udRoundBox outside. */
static double sd_round_box(vec3 p, const double *a) { return sd_box(p, a) - a[3]; }

static double sd_torus(vec3 p, const double *a) { return len2(len2(p.x, p.y) - a[0], p.z) - a[1]; }

/* The lecture's sdCone: dot(c, (|p.xy|, p.z)) with c unit; apex at the origin. */
static double sd_cone(vec3 p, const double *a) { return a[0] * len2(p.x, p.y) + a[1] * p.z; }

static double sd_plane(vec3 p, const double *a) { return p.x * a[0] + p.y * a[1] + p.z * a[2] + a[3]; }

static double sd_capsule(vec3 p, const double *a) {
    vec3 A = v3(a[0], a[1], a[2]), B = v3(a[3], a[4], a[5]);
    vec3 pa = v3_sub(p, A), ba = v3_sub(B, A);
    double bb = v3_dot(ba, ba);
    double h = bb > 0 ? tr_clamp(v3_dot(pa, ba) / bb, 0.0, 1.0) : 0.0;
    return v3_length(v3_madd(pa, ba, -h)) - a[6];
}

static double sd_cylinder(vec3 p, const double *a) {
    double dx = len2(p.x, p.y) - a[0], dy = fabs(p.z) - a[1];
    return tr_fmin(tr_fmax(dx, dy), 0.0) + len2(tr_fmax(dx, 0), tr_fmax(dy, 0));
}

static double sd_capped_cone(vec3 p, const double *a) {
    double h = a[0], r1 = a[1], r2 = a[2];
    double qx = len2(p.x, p.y), qy = p.z;
    double k1x = r2, k1y = h, k2x = r2 - r1, k2y = 2.0 * h;
    double cax = qx - tr_fmin(qx, qy < 0.0 ? r1 : r2), cay = fabs(qy) - h;
    double k2k2 = k2x * k2x + k2y * k2y;
    double tt = tr_clamp(((k1x - qx) * k2x + (k1y - qy) * k2y) / k2k2, 0.0, 1.0);
    double cbx = qx - k1x + k2x * tt, cby = qy - k1y + k2y * tt;
    double s = (cbx < 0.0 && cay < 0.0) ? -1.0 : 1.0;
    return s * sqrt(tr_fmin(cax * cax + cay * cay, cbx * cbx + cby * cby));
}

static double sd_ellipsoid(vec3 p, const double *a) {
    double m = tr_fmin(a[0], tr_fmin(a[1], a[2]));
    return (v3_length(v3(p.x / a[0], p.y / a[1], p.z / a[2])) - 1.0) * m;
}

static double sd_octahedron(vec3 p, const double *a) {
    return (fabs(p.x) + fabs(p.y) + fabs(p.z) - a[0]) * 0.57735026918962576;
}

static double sd_hex_prism(vec3 p, const double *a) {
    const double kx = -0.8660254037844386, ky = 0.5, kz = 0.5773502691896258;
    double px = fabs(p.x), py = fabs(p.y), pz = fabs(p.z);
    double dd = 2.0 * tr_fmin(kx * px + ky * py, 0.0);
    px -= dd * kx;
    py -= dd * ky;
    double cx = tr_clamp(px, -kz * a[0], kz * a[0]);
    double dx = len2(px - cx, py - a[0]) * (py - a[0] < 0 ? -1.0 : 1.0);
    double dy = pz - a[1];
    return tr_fmin(tr_fmax(dx, dy), 0.0) + len2(tr_fmax(dx, 0), tr_fmax(dy, 0));
}

/* ---- the lecture's polynomial smooth min, and its mirror images ---- */

static inline double smin(double a, double b, double k) {
    if (k <= 0.0) return tr_fmin(a, b);
    double h = tr_clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
    return b + (a - b) * h - k * h * (1.0 - h); /* mix(b, a, h) - k h (1 - h) */
}
static inline double smax(double a, double b, double k) { return -smin(-a, -b, k); }

/* ---- domain operations ---- */

static inline double repeat_axis(double x, double c, double n) {
    if (c <= 0.0) return x;
    double k = round(x / c);
    if (n >= 0.0) k = tr_clamp(k, -n, n);
    return x - c * k;
}

static int param_count(int32_t op) {
    switch (op) {
        case TR_SD_SPHERE: return 1;
        case TR_SD_BOX: return 3;
        case TR_SD_ROUND_BOX: return 4;
        case TR_SD_TORUS: return 2;
        case TR_SD_CONE: return 2;
        case TR_SD_PLANE: return 4;
        case TR_SD_CAPSULE: return 7;
        case TR_SD_CYLINDER: return 2;
        case TR_SD_CAPPED_CONE: return 3;
        case TR_SD_ELLIPSOID: return 3;
        case TR_SD_OCTAHEDRON: return 1;
        case TR_SD_HEX_PRISM: return 2;
        case TR_OP_UNION: case TR_OP_SUBTRACT: case TR_OP_INTERSECT: return 0;
        case TR_OP_SMOOTH_UNION: case TR_OP_SMOOTH_SUBTRACT: case TR_OP_SMOOTH_INTERSECT: return 1;
        case TR_OP_PUSH_TRANSFORM: return 12;
        case TR_OP_PUSH_REPEAT: return 6;
        case TR_OP_PUSH_TWIST: case TR_OP_PUSH_BEND: return 1;
        case TR_OP_POP: return 1;
        case TR_OP_POP_TWIST: case TR_OP_POP_BEND: return 2;
        case TR_OP_DISPLACE: return 8;
        default: return -1;
    }
}

int tr_sdf_check(const tr_sdf *s) {
    int dsp = 0, psp = 0;
    if (s->n_ops <= 0) return -1;
    for (int32_t i = 0; i < s->n_ops; ++i) {
        int32_t op = s->ops[2 * i], off = s->ops[2 * i + 1];
        int n = param_count(op);
        if (n < 0 || off < 0 || off + n > s->n_params) return -1;
        for (int k = 0; k < n; ++k)
            if (!isfinite(s->params[off + k])) return -1;
        if (op < TR_OP_UNION) {
            if (++dsp > TR_SDF_STACK) return -1;
        } else if (op < TR_OP_PUSH_TRANSFORM) {
            if (--dsp < 1) return -1;
        } else if (op == TR_OP_POP || op == TR_OP_POP_TWIST || op == TR_OP_POP_BEND) {
            if (--psp < 0 || dsp < 1) return -1;
        } else if (op < TR_OP_DISPLACE) {
            if (++psp > TR_SDF_STACK) return -1;
        } else if (dsp < 1) {
            return -1;
        }
    }
    return (dsp == 1 && psp == 0) ? 0 : -1;
}

double tr_sdf_eval(const tr_sdf *s, vec3 p) {
    vec3 pstack[TR_SDF_STACK];
    double dstack[TR_SDF_STACK];
    int psp = 0, dsp = 0;
    vec3 q = p;
    for (int32_t i = 0; i < s->n_ops; ++i) {
        const double *a = s->params + s->ops[2 * i + 1];
        double y;
        switch (s->ops[2 * i]) {
            case TR_SD_SPHERE: dstack[dsp++] = sd_sphere(q, a); break;
            case TR_SD_BOX: dstack[dsp++] = sd_box(q, a); break;
            case TR_SD_ROUND_BOX: dstack[dsp++] = sd_round_box(q, a); break;
            case TR_SD_TORUS: dstack[dsp++] = sd_torus(q, a); break;
            case TR_SD_CONE: dstack[dsp++] = sd_cone(q, a); break;
            case TR_SD_PLANE: dstack[dsp++] = sd_plane(q, a); break;
            case TR_SD_CAPSULE: dstack[dsp++] = sd_capsule(q, a); break;
            case TR_SD_CYLINDER: dstack[dsp++] = sd_cylinder(q, a); break;
            case TR_SD_CAPPED_CONE: dstack[dsp++] = sd_capped_cone(q, a); break;
            case TR_SD_ELLIPSOID: dstack[dsp++] = sd_ellipsoid(q, a); break;
            case TR_SD_OCTAHEDRON: dstack[dsp++] = sd_octahedron(q, a); break;
            case TR_SD_HEX_PRISM: dstack[dsp++] = sd_hex_prism(q, a); break;
            case TR_OP_UNION:
                y = dstack[--dsp];
                dstack[dsp - 1] = tr_fmin(dstack[dsp - 1], y);
                break;
            case TR_OP_SUBTRACT:
                y = dstack[--dsp];
                dstack[dsp - 1] = tr_fmax(dstack[dsp - 1], -y);
                break;
            case TR_OP_INTERSECT:
                y = dstack[--dsp];
                dstack[dsp - 1] = tr_fmax(dstack[dsp - 1], y);
                break;
            case TR_OP_SMOOTH_UNION:
                y = dstack[--dsp];
                dstack[dsp - 1] = smin(dstack[dsp - 1], y, a[0]);
                break;
            case TR_OP_SMOOTH_SUBTRACT:
                y = dstack[--dsp];
                dstack[dsp - 1] = smax(dstack[dsp - 1], -y, a[0]);
                break;
            case TR_OP_SMOOTH_INTERSECT:
                y = dstack[--dsp];
                dstack[dsp - 1] = smax(dstack[dsp - 1], y, a[0]);
                break;
            case TR_OP_PUSH_TRANSFORM:
                pstack[psp++] = q;
                q = v3(a[0] * q.x + a[1] * q.y + a[2] * q.z + a[3], a[4] * q.x + a[5] * q.y + a[6] * q.z + a[7],
                       a[8] * q.x + a[9] * q.y + a[10] * q.z + a[11]);
                break;
            case TR_OP_PUSH_REPEAT:
                pstack[psp++] = q;
                q = v3(repeat_axis(q.x, a[0], a[3]), repeat_axis(q.y, a[1], a[4]), repeat_axis(q.z, a[2], a[5]));
                break;
            case TR_OP_PUSH_TWIST: {
                /* the lecture's opTwist about our up axis z: rotate (x, y) by k z */
                pstack[psp++] = q;
                double c = cos(a[0] * q.z), sn = sin(a[0] * q.z);
                q = v3(c * q.x - sn * q.y, sn * q.x + c * q.y, q.z);
                break;
            }
            case TR_OP_PUSH_BEND: {
                /* cheap bend: rotate (x, z) by k x, bending the x axis upward */
                pstack[psp++] = q;
                double c = cos(a[0] * q.x), sn = sin(a[0] * q.x);
                q = v3(c * q.x - sn * q.z, q.y, sn * q.x + c * q.z);
                break;
            }
            case TR_OP_POP:
                q = pstack[--psp];
                dstack[dsp - 1] *= a[0];
                break;
            case TR_OP_POP_TWIST:
            case TR_OP_POP_BEND: {
                /* Twist and bend stretch space by a rank-one term of size a = k rho, rho
                 * the distance to the rotation axis: the Jacobian's largest singular value
                 * is (a + sqrt(a^2 + 4)) / 2 for the twist (the term is orthogonal to the
                 * axis it varies along) and at most 1 + a for the bend.  rho is taken at
                 * the restored point plus |d|, which covers the ball a sphere-tracing step
                 * of d spans, so f / lambda is a distance bound everywhere. */
                q = pstack[--psp];
                if (a[1] != 0.0) {
                    double d = dstack[dsp - 1];
                    int twist = s->ops[2 * i] == TR_OP_POP_TWIST;
                    double rho = twist ? len2(q.x, q.y) : len2(q.x, q.z);
                    double am = fabs(a[0]) * (rho + fabs(d));
                    double lambda = twist ? 0.5 * (am + sqrt(am * am + 4.0)) : 1.0 + am;
                    dstack[dsp - 1] = d / lambda;
                }
                break;
            }
            case TR_OP_DISPLACE: {
                /* d + amplitude * f(p), divided by the Lipschitz bound 1 + amplitude L_f */
                double f = a[0] == 0.0
                               ? sin(a[2] * q.x) * sin(a[2] * q.y) * sin(a[2] * q.z)
                               : tr_fbm3(q, (int)a[3], a[2], a[4], a[5], (uint32_t)a[6]);
                dstack[dsp - 1] = (dstack[dsp - 1] + a[1] * f) * a[7];
                break;
            }
            default: break;
        }
    }
    return dstack[0];
}

vec3 tr_sdf_normal(const tr_sdf *s, vec3 p, double e) {
    vec3 n;
    if (s->normal_method == TR_NORMAL_TETRAHEDRAL) {
        /* four taps at the corners of a tetrahedron (Quilez), central-difference accuracy */
        double f1 = tr_sdf_eval(s, v3(p.x + e, p.y - e, p.z - e));
        double f2 = tr_sdf_eval(s, v3(p.x - e, p.y - e, p.z + e));
        double f3 = tr_sdf_eval(s, v3(p.x - e, p.y + e, p.z - e));
        double f4 = tr_sdf_eval(s, v3(p.x + e, p.y + e, p.z + e));
        n = v3(f1 - f2 - f3 + f4, -f1 - f2 + f3 + f4, -f1 + f2 - f3 + f4);
    } else {
        /* the lecture's six-tap central differences */
        n = v3(tr_sdf_eval(s, v3(p.x + e, p.y, p.z)) - tr_sdf_eval(s, v3(p.x - e, p.y, p.z)),
               tr_sdf_eval(s, v3(p.x, p.y + e, p.z)) - tr_sdf_eval(s, v3(p.x, p.y - e, p.z)),
               tr_sdf_eval(s, v3(p.x, p.y, p.z + e)) - tr_sdf_eval(s, v3(p.x, p.y, p.z - e)));
    }
    n = v3_normalize(n);
    return v3_is_zero(n) || !isfinite(n.x + n.y + n.z) ? v3(0, 0, 1) : n;
}

/* Sphere tracing (Hart 1996): t += f / |d| until f < eps(t).  A ray that starts
 * on the surface (a secondary ray) first walks off it until |f| > 2 eps, then
 * traces on whichever side it is (inside for refraction).  With omega > 1 the
 * step is over-relaxed and checked the way Keinert et al. (2014) do: if the
 * unbounding spheres at the two ends of a step do not overlap, the step went too
 * far; go back and continue with omega = 1. */
static double march_gap(const void *s, vec3 o, vec3 d, double t) {
    return tr_sdf_eval((const tr_sdf *)s, v3_madd(o, d, t));
}

static int sphere_trace(const tr_sdf *s, vec3 o, vec3 d, double t0, double t1, int at_origin,
                        double *t_hit, int64_t *evals) {
    double dl = v3_length(d);
    if (!(dl > 0.0)) return 0;
    double t = t0, omega = s->omega > 1.0 ? s->omega : 1.0;
    double f = tr_sdf_eval(s, v3_madd(o, d, t));
    int64_t n = 1;
    double thr = (s->epsilon_abs + s->epsilon_rel * t) * dl;
    int escaping = at_origin && fabs(f) < 2.0 * thr;
    double sign = f < 0.0 ? -1.0 : 1.0;
    double prev_step = 0.0, prev_f = 0.0;
    int found = 0;
    for (int32_t i = 0; i < s->max_steps && t <= t1; ++i) {
        if (i > 0) {
            f = tr_sdf_eval(s, v3_madd(o, d, t));
            ++n;
        }
        thr = (s->epsilon_abs + s->epsilon_rel * t) * dl;
        if (escaping) {
            if (fabs(f) > 2.0 * thr) {
                escaping = 0;
                sign = f < 0.0 ? -1.0 : 1.0;
            } else {
                t += tr_fmax(fabs(f), thr) / dl;
                continue;
            }
        }
        double fs = sign * f; /* > 0 on the side the ray started */
        if (omega > 1.0 && prev_step > 0.0 && prev_f + fabs(fs) < prev_step * dl) {
            /* the relaxed step overshot: back to the plain step, no more relaxation */
            t -= prev_step - prev_step / omega;
            omega = 1.0;
            prev_step = 0.0;
            continue;
        }
        if (fs < thr) {
            /* converged to within thr; refine with secant steps on the last two samples
             * (exact for a locally planar surface), so the hit does not lag by thr / cos */
            double tp = t - prev_step, fp = prev_f;
            if (!(prev_step > 0.0)) { /* converged at the first sample: make a second one */
                tp = t - 8.0 * thr / dl;
                fp = sign * tr_sdf_eval(s, v3_madd(o, d, tp));
                ++n;
            }
            *t_hit = tr_march_secant(march_gap, s, o, d, sign, tp, fp, t, fs, 0.05 * dl,
                                     4.0 * thr / dl, &n);
            found = 1;
            break;
        }
        double step = omega * fs / dl;
        prev_step = step;
        prev_f = fs;
        t += step;
    }
    if (evals) *evals += n;
    return found && *t_hit >= t0 && *t_hit <= t1;
}

/* The lecture's fixed-step ray marching: t += step until f changes sign; the
 * hit is the midpoint of the last step or, with interpolate, the root of the
 * line through the last two values. */
static int fixed_march(const tr_sdf *s, vec3 o, vec3 d, double t0, double t1, int at_origin,
                       double *t_hit, int64_t *evals) {
    double dl = v3_length(d);
    if (!(dl > 0.0) || !(s->step > 0.0)) return 0;
    double dt = s->step / dl;
    double t = t0;
    double f = tr_sdf_eval(s, v3_madd(o, d, t));
    int64_t n = 1;
    double thr = (s->epsilon_abs + s->epsilon_rel * t) * dl;
    /* leave the surface a ray starts on */
    int32_t i = 0;
    while (at_origin && fabs(f) < 2.0 * thr && i < s->max_steps && t <= t1) {
        t += dt;
        f = tr_sdf_eval(s, v3_madd(o, d, t));
        ++n;
        ++i;
    }
    double sign = f < 0.0 ? -1.0 : 1.0;
    double prev = sign * f;
    int found = 0;
    for (; i < s->max_steps && t < t1; ++i) {
        double tn = t + dt;
        double fn = sign * tr_sdf_eval(s, v3_madd(o, d, tn));
        ++n;
        if (fn <= 0.0) {
            *t_hit = s->interpolate ? t + dt * prev / (prev - fn) : tn - 0.5 * dt;
            found = 1;
            break;
        }
        t = tn;
        prev = fn;
    }
    if (evals) *evals += n;
    return found && *t_hit >= t0 && *t_hit <= t1;
}

int tr_sdf_march(const tr_sdf *s, vec3 o, vec3 d, double t0, double t1, int at_origin,
                 double *t_hit, int64_t *evals) {
    if (!(t1 > t0)) return 0;
    if (s->method == TR_MARCH_FIXED) return fixed_march(s, o, d, t0, t1, at_origin, t_hit, evals);
    return sphere_trace(s, o, d, t0, t1, at_origin, t_hit, evals);
}
