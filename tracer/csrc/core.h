/* core.h: vectors, rays and hit records shared by every part of the C core.
 *
 * The core works in double precision for rays, hit points and shading; mesh
 * vertices are stored as float32 (that is what PLY files and Blender hold) and
 * are promoted exactly to double when intersected.  World space is right-handed,
 * Z up, in metres (the scene format's convention).
 *
 * The C core knows nothing of Python: only the binding (module.c, probes.c, through
 * binding.h) includes Python.h.  Functions that can fail return a tr_status.
 */
#ifndef TR_CORE_H
#define TR_CORE_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#define TR_PI 3.14159265358979323846
#define TR_INV_PI 0.31830988618379067154
#define TR_INF HUGE_VAL

typedef enum {
    TR_OK = 0,
    TR_ERR_NOMEM = 1,
    TR_ERR_INVALID = 2,
    TR_ERR_CANCELLED = 3
} tr_status;

/* C99's fmax, fmin, fmaxf and fminf (a NaN argument yields the other), inline: without
 * -ffinite-math-only the compiler cannot use maxsd/minsd for them (their NaN rules differ)
 * and calls libm through the PLT, 140 call sites, several on every path vertex. */
static inline double tr_fmax(double a, double b) { return (a > b || b != b) ? a : b; }
static inline double tr_fmin(double a, double b) { return (a < b || b != b) ? a : b; }
static inline float tr_fmaxf(float a, float b) { return (a > b || b != b) ? a : b; }
static inline float tr_fminf(float a, float b) { return (a < b || b != b) ? a : b; }

/* sin(2 pi u) and cos(2 pi u) for u in [0, 1], the azimuth of every direction and disk
 * sample, without libm's general range reduction (5 % of a Cornell box render in
 * __sincos): 8u splits the turn into octants (q its integer part, f = 8u - q exact); the
 * angle b = g pi/4 from the nearest multiple of pi/2, g = f (q even) or 1 - f (q odd),
 * lies in [0, pi/4], where fdlibm's kernel polynomials (__kernel_sin, __kernel_cos:
 * degree 13 and 14, error below 2^-58 on |b| <= pi/4) give sin b and cos b; the octant
 * then swaps and signs them, through small tables rather than branches (u is random, a
 * branch on its octant mispredicts).  Within 3e-16 of the exact values (tests/test_pbr.py),
 * closer than sin(2 pi u) in double, whose argument alone rounds by up to 7e-16. */
static inline void tr_sincos_turn(double u, double *sin_out, double *cos_out) {
    static const double sign[4] = {1.0, 1.0, -1.0, -1.0};
    double x = 8.0 * u;
    int q = (int)x;
    double f = x - q;
    double g[2] = {f, 1.0 - f};
    double b = g[q & 1] * (TR_PI / 4.0), z = b * b;
    double sb = b + b * z * (-1.66666666666666324348e-01 +
                             z * (8.33333333332248946124e-03 +
                                  z * (-1.98412698298579493134e-04 +
                                       z * (2.75573137070700676789e-06 +
                                            z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
    double cb = 1.0 - 0.5 * z + z * z * (4.16666666666666019037e-02 +
                                         z * (-1.38888888888741095749e-03 +
                                              z * (2.48015872894767294178e-05 +
                                                   z * (-2.75573143513906633035e-07 +
                                                        z * (2.08757232129817482790e-09 +
                                                             z * -1.13596475577881948265e-11)))));
    /* the angle is k pi/2 + b (q even, k = q/2) or k pi/2 - b (q odd, k = (q+1)/2) */
    int k = ((q + 1) >> 1) & 3;
    double v[2] = {(q & 1) ? -sb : sb, cb};
    *sin_out = sign[k] * v[k & 1];
    *cos_out = sign[(k + 1) & 3] * v[(k & 1) ^ 1];
}

/* A float >= x and a float <= x, each within two ulps: round to nearest, then
 * step out by |f| 2^-23 (at least one ulp of f, and f is within half an ulp of
 * x) plus FLT_MIN (for f = 0).  Branch-free: with rays in random directions the
 * exact next-float's branches mispredicted half the time. */
static inline float tr_float_up(double x) {
    float f = (float)x;
    return f + (fabsf(f) * 0x1p-23f + FLT_MIN);
}
static inline float tr_float_down(double x) {
    float f = (float)x;
    return f - (fabsf(f) * 0x1p-23f + FLT_MIN);
}

typedef struct {
    double x, y, z;
} vec3;

static inline vec3 v3(double x, double y, double z) {
    vec3 r = {x, y, z};
    return r;
}
static inline vec3 v3_add(vec3 a, vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline vec3 v3_sub(vec3 a, vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline vec3 v3_mul(vec3 a, vec3 b) { return v3(a.x * b.x, a.y * b.y, a.z * b.z); }
static inline vec3 v3_scale(vec3 a, double s) { return v3(a.x * s, a.y * s, a.z * s); }
static inline vec3 v3_madd(vec3 a, vec3 b, double s) {
    return v3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s);
}
static inline vec3 v3_neg(vec3 a) { return v3(-a.x, -a.y, -a.z); }
static inline double v3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline vec3 v3_cross(vec3 a, vec3 b) {
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double v3_length(vec3 a) { return sqrt(v3_dot(a, a)); }
/* A zero vector stays zero (no NaN): callers treat a zero normal as "none". */
static inline vec3 v3_normalize(vec3 a) {
    double l = v3_length(a);
    return l > 0.0 ? v3_scale(a, 1.0 / l) : a;
}
static inline double v3_max_comp(vec3 a) { return tr_fmax(a.x, tr_fmax(a.y, a.z)); }
static inline double v3_max_abs(vec3 a) { return tr_fmax(fabs(a.x), tr_fmax(fabs(a.y), fabs(a.z))); }
static inline int v3_is_zero(vec3 a) { return a.x == 0.0 && a.y == 0.0 && a.z == 0.0; }
/* Rec. 709 / linear sRGB luminance (Cycles' and pbrt's weights; Mitsuba's principled keeps its own
 * CIE-derived 0.212671, 0.715160, 0.072169 in materials/principled.c) */
#define TR_LUM_R 0.2126
#define TR_LUM_G 0.7152
#define TR_LUM_B 0.0722
static inline double tr_luminance(vec3 c) { return TR_LUM_R * c.x + TR_LUM_G * c.y + TR_LUM_B * c.z; }
/* The first index k in [0, n) with cdf[k + 1] > x (cdf ascending, n + 1 entries, cdf[0] = 0):
 * the interval of a tabulated distribution that x falls in (n - 1 past the end). */
static inline int64_t tr_find_interval(const double *cdf, int64_t n, double x) {
    int64_t lo = 0, hi = n - 1;
    while (lo < hi) {
        int64_t mid = (lo + hi) / 2;
        if (cdf[mid + 1] <= x) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

static inline double tr_clamp(double x, double lo, double hi) {
    return x < lo ? lo : (x > hi ? hi : x);
}

/* Affine transform stored as the top 3x4 of a row-major 4x4 matrix. */
typedef struct {
    double m[12];
} tr_xform;

static inline vec3 xf_point(const tr_xform *t, vec3 p) {
    const double *m = t->m;
    return v3(m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3],
              m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
              m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]);
}
static inline vec3 xf_vector(const tr_xform *t, vec3 v) {
    const double *m = t->m;
    return v3(m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
              m[8] * v.x + m[9] * v.y + m[10] * v.z);
}
/* Normals transform with the inverse transpose: n_world = (M^-1)^T n_obj. */
static inline vec3 xf_normal_by_inverse(const tr_xform *inv, vec3 n) {
    const double *m = inv->m;
    return v3(m[0] * n.x + m[4] * n.y + m[8] * n.z, m[1] * n.x + m[5] * n.y + m[9] * n.z,
              m[2] * n.x + m[6] * n.y + m[10] * n.z);
}

/* A ray P(t) = o + t d, valid for tmin < t < tmax.  d need not be unit length
 * inside object space (instancing keeps t comparable across spaces). */
typedef struct {
    vec3 o, d;
    double tmin, tmax;
} tr_ray;

/* What a closest-hit query returns.  ng is the geometric normal, ns the shading
 * (interpolated) normal, both unit length and on the same side, pointing out of
 * the shape as the shape defines it (not flipped toward the ray). */
typedef struct {
    double t;
    vec3 p;
    vec3 ng, ns;
    double u, v;       /* surface parameterisation used by textures */
    double bu, bv;     /* barycentrics for triangles (0 for other shapes) */
    vec3 dpdu, dpdv;   /* dp/du, dp/dv in the world for meshes with texture coordinates, else 0 */
    vec3 tangent;      /* a mesh's interpolated vertex tangent in the world (normal maps), else 0 */
    double tangent_sign; /* its bitangent sign: the frame is (T, sign ns x T, ns) */
    vec3 dir;          /* the direction of the ray that made the hit (not unit length; nodes.c reads
                          the viewer's direction from it) */
    int32_t object;    /* index into the scene's object array */
    int32_t prim;      /* triangle index inside a mesh, -1 for other shapes */
    double err;        /* bound on the hit point's distance from the true surface (m):
                          rounding for analytic shapes, the residual for ray-marched ones */
    struct tr_shading *shading; /* the integrator's closure cache for this shading point (bsdf.h), or
                                   NULL: materials then compute their closure at every call */
} tr_hit;

/* Offset a spawned ray's origin off the surface along the geometric normal, on
 * the side the new ray leaves to.  Every hit carries an error bound `err`: the
 * rounding of the coordinates that made it (a few ulps of the triangle's
 * vertices, the sphere's centre and radius, through the object's transform), or
 * the residual of a ray march; the offset is four times that.  Its floor,
 * TR_OFFSET_REL |p| (about 45 ulps of the hit point's largest coordinate), covers
 * the rounding of p itself as the spawned ray is set up.  Both are relative, so a
 * scene scaled by 1e-8 or moved by 1e8 behaves as the same scene at scale 1 at the
 * origin (docs/robustness.md).  A floor of 1e-9 |p| (this code's until Dec 2026)
 * was 0.1 at 1e8 and let shadow rays start past the thin gap where a sphere
 * touches a plane. */
#define TR_OFFSET_REL 1e-14
#define TR_OFFSET_ABS 0.0
static inline vec3 tr_offset_origin(vec3 p, vec3 ng, vec3 dir, double err) {
    double eps = tr_fmax(TR_OFFSET_ABS + TR_OFFSET_REL * v3_max_abs(p), 4.0 * err);
    return v3_dot(ng, dir) >= 0.0 ? v3_madd(p, ng, eps) : v3_madd(p, ng, -eps);
}

#endif
