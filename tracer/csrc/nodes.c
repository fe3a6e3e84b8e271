/* nodes.c: shader node programs evaluated at a shading point (nodes.h says what a row is).
 *
 * Each operation is the formula of Cycles' node of that name (intern/cycles/kernel/svm/): the
 * "safe" divisions, powers and logarithms that return 0 where the operation is undefined, the
 * checker's nudge of the coordinates off the cells' faces, the gradient's 0.999999 radius, the
 * ColorRamp's 256-entry table.  Floats travel as (f, f, f); a float input reads .x.
 */
#include "nodes.h"

#include "texture.h"

#include <string.h>

static inline vec3 splat(double f) { return v3(f, f, f); }
static inline double safe_divide(double a, double b) { return b != 0.0 ? a / b : 0.0; }
static inline double fract(double a) { return a - floor(a); }
static inline double wrapf(double a, double b, double c) {
    double range = b - c;
    return range != 0.0 ? a - range * floor((a - c) / range) : c;
}
static inline double smoothminf(double a, double b, double c) {
    if (c == 0.0) return fmin(a, b);
    double h = fmax(c - fabs(a - b), 0.0) / c;
    return fmin(a, b) - h * h * h * c * (1.0 / 6.0);
}
static inline double smoothstep(double e0, double e1, double x) {
    if (x <= e0) return 0.0;
    if (x >= e1) return 1.0;
    double t = (x - e0) / (e1 - e0);
    return t * t * (3.0 - 2.0 * t);
}
static inline double smootherstep(double e0, double e1, double x) {
    double t = tr_clamp(safe_divide(x - e0, e1 - e0), 0.0, 1.0);
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}
static inline double signf(double a) { return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); }

static double math(int op, double a, double b, double c) {
    switch (op) {
        case TR_MATH_ADD: return a + b;
        case TR_MATH_SUBTRACT: return a - b;
        case TR_MATH_MULTIPLY: return a * b;
        case TR_MATH_DIVIDE: return safe_divide(a, b);
        case TR_MATH_MULTIPLY_ADD: return a * b + c;
        case TR_MATH_POWER: return (a < 0.0 && b != floor(b)) ? 0.0 : pow(a, b);
        case TR_MATH_LOGARITHM: return (a <= 0.0 || b <= 0.0) ? 0.0 : safe_divide(log(a), log(b));
        case TR_MATH_SQRT: return a > 0.0 ? sqrt(a) : 0.0;
        case TR_MATH_INVERSE_SQRT: return a > 0.0 ? 1.0 / sqrt(a) : 0.0;
        case TR_MATH_ABSOLUTE: return fabs(a);
        case TR_MATH_EXPONENT: return exp(a);
        case TR_MATH_MINIMUM: return fmin(a, b);
        case TR_MATH_MAXIMUM: return fmax(a, b);
        case TR_MATH_LESS_THAN: return a < b ? 1.0 : 0.0;
        case TR_MATH_GREATER_THAN: return a > b ? 1.0 : 0.0;
        case TR_MATH_SIGN: return signf(a);
        case TR_MATH_COMPARE: return fabs(a - b) <= fmax(c, 1e-5) ? 1.0 : 0.0;
        case TR_MATH_SMOOTH_MIN: return smoothminf(a, b, c);
        case TR_MATH_SMOOTH_MAX: return -smoothminf(-a, -b, c);
        case TR_MATH_ROUND: return floor(a + 0.5);
        case TR_MATH_FLOOR: return floor(a);
        case TR_MATH_CEIL: return ceil(a);
        case TR_MATH_TRUNC: return trunc(a);
        case TR_MATH_FRACT: return fract(a);
        case TR_MATH_MODULO: return b != 0.0 ? fmod(a, b) : 0.0;
        case TR_MATH_FLOORED_MODULO: return b != 0.0 ? a - floor(a / b) * b : 0.0;
        case TR_MATH_WRAP: return wrapf(a, b, c);
        case TR_MATH_SNAP: return floor(safe_divide(a, b)) * b;
        case TR_MATH_PINGPONG: return b != 0.0 ? fabs(fract((a - b) / (b * 2.0)) * b * 2.0 - b) : 0.0;
        case TR_MATH_SINE: return sin(a);
        case TR_MATH_COSINE: return cos(a);
        case TR_MATH_TANGENT: return tan(a);
        case TR_MATH_ARCSINE: return asin(tr_clamp(a, -1.0, 1.0));
        case TR_MATH_ARCCOSINE: return acos(tr_clamp(a, -1.0, 1.0));
        case TR_MATH_ARCTANGENT: return atan(a);
        case TR_MATH_ARCTAN2: return atan2(a, b);
        case TR_MATH_SINH: return sinh(a);
        case TR_MATH_COSH: return cosh(a);
        case TR_MATH_TANH: return tanh(a);
        case TR_MATH_RADIANS: return a * (TR_PI / 180.0);
        case TR_MATH_DEGREES: return a * (180.0 / TR_PI);
        default: return 0.0;
    }
}

static inline vec3 per(vec3 a, vec3 b, double (*f)(double, double)) { return v3(f(a.x, b.x), f(a.y, b.y), f(a.z, b.z)); }
static double fmod_safe(double a, double b) { return b != 0.0 ? fmod(a, b) : 0.0; }
static double snap1(double a, double b) { return floor(safe_divide(a, b)) * b; }
static inline vec3 safe_normalize(vec3 a) {
    double l = v3_length(a);
    return l != 0.0 ? v3_scale(a, 1.0 / l) : v3(0, 0, 0);
}

static vec3 vector_math(int op, vec3 a, vec3 b, vec3 c) {
    switch (op) {
        case TR_VMATH_ADD: return v3_add(a, b);
        case TR_VMATH_SUBTRACT: return v3_sub(a, b);
        case TR_VMATH_MULTIPLY: return v3_mul(a, b);
        case TR_VMATH_DIVIDE: return per(a, b, safe_divide);
        case TR_VMATH_MULTIPLY_ADD: return v3_add(v3_mul(a, b), c);
        case TR_VMATH_CROSS: return v3_cross(a, b);
        case TR_VMATH_PROJECT: {
            double l2 = v3_dot(b, b);
            return l2 != 0.0 ? v3_scale(b, v3_dot(a, b) / l2) : v3(0, 0, 0);
        }
        case TR_VMATH_REFLECT: {
            vec3 n = safe_normalize(b);
            return v3_sub(a, v3_scale(n, 2.0 * v3_dot(n, a)));
        }
        case TR_VMATH_DOT: return splat(v3_dot(a, b));
        case TR_VMATH_DISTANCE: return splat(v3_length(v3_sub(a, b)));
        case TR_VMATH_LENGTH: return splat(v3_length(a));
        case TR_VMATH_SCALE: return v3_scale(a, c.x);
        case TR_VMATH_NORMALIZE: return safe_normalize(a);
        case TR_VMATH_SNAP: return per(a, b, snap1);
        case TR_VMATH_FLOOR: return v3(floor(a.x), floor(a.y), floor(a.z));
        case TR_VMATH_CEIL: return v3(ceil(a.x), ceil(a.y), ceil(a.z));
        case TR_VMATH_MODULO: return per(a, b, fmod_safe);
        case TR_VMATH_WRAP: return v3(wrapf(a.x, b.x, c.x), wrapf(a.y, b.y, c.y), wrapf(a.z, b.z, c.z));
        case TR_VMATH_FRACTION: return v3(fract(a.x), fract(a.y), fract(a.z));
        case TR_VMATH_ABSOLUTE: return v3(fabs(a.x), fabs(a.y), fabs(a.z));
        case TR_VMATH_MINIMUM: return per(a, b, fmin);
        case TR_VMATH_MAXIMUM: return per(a, b, fmax);
        case TR_VMATH_SINE: return v3(sin(a.x), sin(a.y), sin(a.z));
        case TR_VMATH_COSINE: return v3(cos(a.x), cos(a.y), cos(a.z));
        case TR_VMATH_TANGENT: return v3(tan(a.x), tan(a.y), tan(a.z));
        default: return v3(0, 0, 0);
    }
}

static vec3 rgb_to_hsv(vec3 c);
static vec3 hsv_to_rgb(vec3 hsv);

/* Cycles' svm_mix_hue, _saturation, _value and _color: the blend of whole colours in HSV */
static vec3 blend_hsv(int mode, double t, vec3 a, vec3 b) {
    double tm = 1.0 - t;
    vec3 h1 = rgb_to_hsv(a), h2 = rgb_to_hsv(b), c;
    switch (mode) {
        case TR_BLEND_HUE:
            if (h2.y == 0.0) return a;
            h1.x = h2.x;
            c = hsv_to_rgb(h1);
            return v3(tm * a.x + t * c.x, tm * a.y + t * c.y, tm * a.z + t * c.z);
        case TR_BLEND_SATURATION:
            if (h1.y == 0.0) return a;
            h1.y = tm * h1.y + t * h2.y;
            return hsv_to_rgb(h1);
        case TR_BLEND_VALUE:
            h1.z = tm * h1.z + t * h2.z;
            return hsv_to_rgb(h1);
        default: /* TR_BLEND_COLOR */
            if (h2.y == 0.0) return a;
            h1.x = h2.x;
            h1.y = h2.y;
            c = hsv_to_rgb(h1);
            return v3(tm * a.x + t * c.x, tm * a.y + t * c.y, tm * a.z + t * c.z);
    }
}

/* one channel of Cycles' svm_mix (a = Color1 / A, b = Color2 / B, t the factor, tm = 1 - t) */
static double blend1(int mode, double t, double a, double b) {
    double tm = 1.0 - t;
    switch (mode) {
        case TR_BLEND_MIX: return tm * a + t * b;
        case TR_BLEND_ADD: return a + t * b;
        case TR_BLEND_MULTIPLY: return a * (tm + t * b);
        case TR_BLEND_SUBTRACT: return a - t * b;
        case TR_BLEND_SCREEN: return 1.0 - (tm + t * (1.0 - b)) * (1.0 - a);
        case TR_BLEND_DIVIDE: return b != 0.0 ? tm * a + t * a / b : a;
        case TR_BLEND_DIFFERENCE: return tm * a + t * fabs(a - b);
        case TR_BLEND_EXCLUSION: return fmax(tm * a + t * (a + b - 2.0 * a * b), 0.0);
        case TR_BLEND_DARKEN: return tm * a + t * fmin(a, b);
        case TR_BLEND_LIGHTEN: return tm * a + t * fmax(a, b);
        case TR_BLEND_OVERLAY:
            return a < 0.5 ? a * (tm + 2.0 * t * b) : 1.0 - (tm + 2.0 * t * (1.0 - b)) * (1.0 - a);
        case TR_BLEND_DODGE: {
            if (a == 0.0) return a;
            double q = 1.0 - t * b;
            if (q <= 0.0) return 1.0;
            q = a / q;
            return q > 1.0 ? 1.0 : q;
        }
        case TR_BLEND_BURN: {
            double q = tm + t * b;
            if (q <= 0.0) return 0.0;
            q = 1.0 - (1.0 - a) / q;
            return q < 0.0 ? 0.0 : (q > 1.0 ? 1.0 : q);
        }
        case TR_BLEND_SOFT_LIGHT: {
            double scr = 1.0 - (1.0 - b) * (1.0 - a);
            return tm * a + t * ((1.0 - a) * b * a + a * scr);
        }
        case TR_BLEND_LINEAR_LIGHT: return a + t * (2.0 * b - 1.0);
        default: return a;
    }
}

/* Cycles' svm_checker: the point nudged off the cells' faces, the parity of its cell (1 where x's and
 * y's parities agree as z's is odd: on the plane z = 0, where they differ, as the uv checker's colour1) */
static double checker(vec3 p) {
    double x = (p.x + 0.000001) * 0.999999, y = (p.y + 0.000001) * 0.999999, z = (p.z + 0.000001) * 0.999999;
    if (!(fabs(x) < 2e9 && fabs(y) < 2e9 && fabs(z) < 2e9)) return 0.0;
    int xi = abs((int)floor(x)), yi = abs((int)floor(y)), zi = abs((int)floor(z));
    return ((xi % 2 == yi % 2) == (zi % 2)) ? 1.0 : 0.0;
}

static double gradient(int kind, vec3 p) {
    switch (kind) {
        case TR_GRADIENT_LINEAR: return p.x;
        case TR_GRADIENT_QUADRATIC: {
            double r = fmax(p.x, 0.0);
            return r * r;
        }
        case TR_GRADIENT_EASING: {
            double r = tr_clamp(p.x, 0.0, 1.0), t = r * r;
            return 3.0 * t - 2.0 * t * r;
        }
        case TR_GRADIENT_DIAGONAL: return (p.x + p.y) * 0.5;
        case TR_GRADIENT_RADIAL: return atan2(p.y, p.x) / (2.0 * TR_PI) + 0.5;
        case TR_GRADIENT_QUADRATIC_SPHERE: {
            double r = fmax(0.999999 - v3_length(p), 0.0);
            return r * r;
        }
        case TR_GRADIENT_SPHERICAL: return fmax(0.999999 - v3_length(p), 0.0);
        default: return 0.0;
    }
}

/* ---- Blender's Perlin noise (Cycles' kernel/svm/noise.h): a lattice of gradients hashed by
 * Jenkins' lookup3, blended by the quintic fade, scaled by 0.982 into about [-1, 1] ---- */
#define ROT(x, k) (((x) << (k)) | ((x) >> (32 - (k))))
static inline uint32_t lookup3_final(uint32_t a, uint32_t b, uint32_t c) {
    c ^= b; c -= ROT(b, 14);
    a ^= c; a -= ROT(c, 11);
    b ^= a; b -= ROT(a, 25);
    c ^= b; c -= ROT(b, 16);
    a ^= c; a -= ROT(c, 4);
    b ^= a; b -= ROT(a, 14);
    c ^= b; c -= ROT(b, 24);
    return c;
}
#undef ROT
static inline uint32_t hash_uint2(uint32_t kx, uint32_t ky) {
    uint32_t a = 0xdeadbeefu + (2u << 2) + 13u, b = a, c = a;
    b += ky;
    a += kx;
    return lookup3_final(a, b, c);
}
static inline uint32_t hash_uint3(uint32_t kx, uint32_t ky, uint32_t kz) {
    uint32_t a = 0xdeadbeefu + (3u << 2) + 13u, b = a, c = a;
    c += kz;
    b += ky;
    a += kx;
    return lookup3_final(a, b, c);
}
static inline uint32_t float_bits(float f) {
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}
static inline double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }
static inline double grad3(uint32_t hash, double x, double y, double z) {
    uint32_t h = hash & 15u;
    double u = h < 8 ? x : y, vt = (h == 12 || h == 14) ? x : z, v = h < 4 ? y : vt;
    return ((h & 1u) ? -u : u) + ((h & 2u) ? -v : v);
}
static inline double lerp(double a, double b, double t) { return (1.0 - t) * a + t * b; }

static double perlin3(double x, double y, double z) {
    double fx = floor(x), fy = floor(y), fz = floor(z);
    int32_t X = (int32_t)fx, Y = (int32_t)fy, Z = (int32_t)fz;
    x -= fx;
    y -= fy;
    z -= fz;
    double u = fade(x), v = fade(y), w = fade(z);
    uint32_t X0 = (uint32_t)X, Y0 = (uint32_t)Y, Z0 = (uint32_t)Z, X1 = X0 + 1u, Y1 = Y0 + 1u, Z1 = Z0 + 1u;
    double c0 = lerp(lerp(grad3(hash_uint3(X0, Y0, Z0), x, y, z), grad3(hash_uint3(X1, Y0, Z0), x - 1, y, z), u),
                     lerp(grad3(hash_uint3(X0, Y1, Z0), x, y - 1, z), grad3(hash_uint3(X1, Y1, Z0), x - 1, y - 1, z), u), v);
    double c1 = lerp(lerp(grad3(hash_uint3(X0, Y0, Z1), x, y, z - 1), grad3(hash_uint3(X1, Y0, Z1), x - 1, y, z - 1), u),
                     lerp(grad3(hash_uint3(X0, Y1, Z1), x, y - 1, z - 1), grad3(hash_uint3(X1, Y1, Z1), x - 1, y - 1, z - 1), u),
                     v);
    return lerp(c0, c1, w);
}

/* Cycles' snoise_3d: the point repeated every 100000 on each axis (float precision), the noise
 * scaled by 0.982 */
static double snoise3(vec3 p) {
    if (!(isfinite(p.x) && isfinite(p.y) && isfinite(p.z))) return 0.0;
    double corr = fabs(p.x) >= 1000000.0 ? 0.5 : 0.0;
    double r = perlin3(fmod(p.x, 100000.0) + corr, fmod(p.y, 100000.0) + corr, fmod(p.z, 100000.0) + corr);
    return isfinite(r) ? 0.982 * r : 0.0;
}

static double noise_fbm(vec3 p, double detail, double roughness, double lacunarity, int normalize) {
    double fscale = 1.0, amp = 1.0, maxamp = 0.0, sum = 0.0;
    int octaves = (int)detail;
    for (int i = 0; i <= octaves; ++i) {
        double t = snoise3(v3_scale(p, fscale));
        sum += t * amp;
        maxamp += amp;
        amp *= roughness;
        fscale *= lacunarity;
    }
    double rmd = detail - floor(detail);
    if (rmd != 0.0) {
        double t = snoise3(v3_scale(p, fscale)), sum2 = sum + t * amp;
        return normalize ? lerp(0.5 * sum / maxamp + 0.5, 0.5 * sum2 / (maxamp + amp) + 0.5, rmd) : lerp(sum, sum2, rmd);
    }
    return normalize ? 0.5 * sum / maxamp + 0.5 : sum;
}

/* Cycles' random_float3_offset: 100 + 100 hash_float2_to_float((seed, k)) for k = 0, 1, 2 */
static vec3 random_offset(float seed) {
    double o[3];
    for (int k = 0; k < 3; ++k) o[k] = 100.0 + 100.0 * (double)hash_uint2(float_bits(seed), float_bits((float)k)) / 4294967295.0;
    return v3(o[0], o[1], o[2]);
}

static vec3 noise_texture(const tr_node *n, vec3 co, double scale, double detail, double roughness, double distortion) {
    vec3 p = v3_scale(co, scale);
    detail = tr_clamp(detail, 0.0, 15.0);
    roughness = fmax(roughness, 0.0);
    double lacunarity = n->p[0];
    int normalize = n->p[1] != 0.0;
    if (distortion != 0.0)
        p = v3_add(p, v3(snoise3(v3_add(p, random_offset(0.0f))) * distortion,
                         snoise3(v3_add(p, random_offset(1.0f))) * distortion,
                         snoise3(v3_add(p, random_offset(2.0f))) * distortion));
    double value = noise_fbm(p, detail, roughness, lacunarity, normalize);
    if (n->sub != 1) return splat(value);
    return v3(value, noise_fbm(v3_add(p, random_offset(3.0f)), detail, roughness, lacunarity, normalize),
              noise_fbm(v3_add(p, random_offset(4.0f)), detail, roughness, lacunarity, normalize));
}

/* Cycles' hash_int3_to_float3: the PCG 3-D hash of an integer cell (Jarzynski and Olano 2020, on
 * signed integers as Cycles keeps it), each component over 2^31 - 1, in [0, 1] */
static vec3 hash_cell(int32_t cx, int32_t cy, int32_t cz) {
    uint32_t x = (uint32_t)cx * 1664525u + 1013904223u, y = (uint32_t)cy * 1664525u + 1013904223u,
             z = (uint32_t)cz * 1664525u + 1013904223u;
    x += y * z;
    y += z * x;
    z += x * y;
    x ^= (uint32_t)((int32_t)x >> 16); /* (an arithmetic shift, as of Cycles' signed ints) */
    y ^= (uint32_t)((int32_t)y >> 16);
    z ^= (uint32_t)((int32_t)z >> 16);
    x += y * z;
    y += z * x;
    z += x * y;
    const double m = 1.0 / 2147483648.0; /* 1 / (float)0x7FFFFFFF */
    return v3((double)(x & 0x7FFFFFFFu) * m, (double)(y & 0x7FFFFFFFu) * m, (double)(z & 0x7FFFFFFFu) * m);
}

static double metric_distance(int metric, vec3 a, vec3 b, double exponent) {
    vec3 d = v3_sub(a, b);
    switch (metric) {
        case TR_METRIC_MANHATTAN: return fabs(d.x) + fabs(d.y) + fabs(d.z);
        case TR_METRIC_CHEBYSHEV: return fmax(fabs(d.x), fmax(fabs(d.y), fabs(d.z)));
        case TR_METRIC_MINKOWSKI:
            return pow(pow(fabs(d.x), exponent) + pow(fabs(d.y), exponent) + pow(fabs(d.z), exponent), 1.0 / exponent);
        default: return v3_length(d);
    }
}

/* Cycles' voronoi_f1 (3-D): the nearest of the 27 cells' jittered points (each cell's jitter its
 * PCG hash), its distance, its cell's colour and its position (divided back by the scale, as the node's one octave gives it) */
static vec3 voronoi_f1(const tr_node *n, vec3 co, double scale, double randomness, double exponent) {
    vec3 p = v3_scale(co, scale);
    if (!(fabs(p.x) < 1e9 && fabs(p.y) < 1e9 && fabs(p.z) < 1e9)) return v3(0, 0, 0);
    vec3 cell = v3(floor(p.x), floor(p.y), floor(p.z)), local = v3_sub(p, cell);
    int32_t ix = (int32_t)cell.x, iy = (int32_t)cell.y, iz = (int32_t)cell.z;
    randomness = tr_clamp(randomness, 0.0, 1.0);
    int metric = (int)n->p[0];
    double best = HUGE_VAL;
    vec3 offset = v3(0, 0, 0), point = v3(0, 0, 0);
    for (int k = -1; k <= 1; ++k)
        for (int j = -1; j <= 1; ++j)
            for (int i = -1; i <= 1; ++i) {
                vec3 o = v3(i, j, k);
                vec3 q = v3_add(o, v3_scale(hash_cell(ix + i, iy + j, iz + k), randomness));
                double d = metric_distance(metric, q, local, exponent);
                if (d < best) {
                    best = d;
                    offset = o;
                    point = q;
                }
            }
    switch (n->sub) {
        case TR_VORONOI_COLOR: return hash_cell(ix + (int32_t)offset.x, iy + (int32_t)offset.y, iz + (int32_t)offset.z);
        case TR_VORONOI_POSITION: {
            vec3 pos = v3_add(point, cell);
            return scale != 0.0 ? v3_scale(pos, 1.0 / scale) : v3(0, 0, 0);
        }
        default: return splat(best);
    }
}

/* Cycles' svm_wave: bands along an axis (or the diagonal) or rings about one (or the origin), 20
 * units a period of the scaled point, shifted by the phase and by fBM noise, through a profile */
static double wave(const tr_node *n, vec3 co, double scale, double distortion, double detail, double dscale) {
    vec3 p = v3_scale(co, scale);
    p = v3((p.x + 0.000001) * 0.999999, (p.y + 0.000001) * 0.999999, (p.z + 0.000001) * 0.999999);
    int dir = (int)n->p[1];
    double t;
    if (n->p[0] == 0.0) {
        t = dir == 0 ? p.x * 20.0 : dir == 1 ? p.y * 20.0 : dir == 2 ? p.z * 20.0 : (p.x + p.y + p.z) * 10.0;
    } else {
        vec3 rp = dir == 0 ? v3(0, p.y, p.z) : dir == 1 ? v3(p.x, 0, p.z) : dir == 2 ? v3(p.x, p.y, 0) : p;
        t = v3_length(rp) * 20.0;
    }
    t += n->p[3];
    if (distortion != 0.0)
        t += distortion * (noise_fbm(v3_scale(p, dscale), tr_clamp(detail, 0.0, 15.0), fmax(n->p[2], 0.0), 2.0, 1) * 2.0 - 1.0);
    switch (n->sub) {
        case TR_WAVE_SAW: t /= 2.0 * TR_PI; return t - floor(t);
        case TR_WAVE_TRIANGLE: t /= 2.0 * TR_PI; return fabs(t - floor(t + 0.5)) * 2.0;
        default: return 0.5 + 0.5 * sin(t - 0.5 * TR_PI);
    }
}

/* Cycles' svm_magic: a chain of up to ten sines and cosines of the point's sums, each scaled by
 * the distortion, then divided by twice it and mirrored about 1/2 */
static vec3 magic(int depth, vec3 p, double d) {
    double x = sin((p.x + p.y + p.z) * 5.0), y = cos((-p.x + p.y - p.z) * 5.0), z = -cos((-p.x - p.y + p.z) * 5.0);
    if (depth > 0) {
        x *= d; y *= d; z *= d;
        y = -cos(x - y + z) * d;
        if (depth > 1) {
            x = cos(x - y - z) * d;
            if (depth > 2) {
                z = sin(-x - y - z) * d;
                if (depth > 3) {
                    x = -cos(-x + y - z) * d;
                    if (depth > 4) {
                        y = -sin(-x + y + z) * d;
                        if (depth > 5) {
                            y = -cos(-x + y + z) * d;
                            if (depth > 6) {
                                x = cos(x + y + z) * d;
                                if (depth > 7) {
                                    z = sin(x + y - z) * d;
                                    if (depth > 8) {
                                        x = -cos(-x - y + z) * d;
                                        if (depth > 9) y = -sin(x - y + z) * d;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    if (d != 0.0) {
        d *= 2.0;
        x /= d;
        y /= d;
        z /= d;
    }
    return v3(0.5 - x, 0.5 - y, 0.5 - z);
}

/* Cycles' brick_noise: an integer hash of the brick's number in [0, 1) */
static double brick_noise(uint32_t n) {
    n = (n + 1013u) & 0x7fffffffu;
    n = (n >> 13) ^ n;
    uint32_t nn = (n * (n * n * 60493u + 19990303u) + 1376312589u) & 0x7fffffffu;
    return 0.5 * ((double)nn / 1073741824.0);
}

/* Cycles' svm_brick and its node: rows of bricks (every offset_frequency-th row shifted by the
 * offset, every squash_frequency-th squashed), each tinted between the two colours by its hash and
 * the bias, the mortar within mortar size of a brick's edge (smoothed over its share) */
static vec3 brick(const tr_node *n, vec3 co, vec3 c1, vec3 c2, vec3 mortar_color) {
    const double *q = n->p;
    vec3 p = v3_scale(co, q[0]);
    double mortar_size = q[1], mortar_smooth = q[2], bias = q[3], width = q[4], height = q[5];
    double offset_amount = q[6], squash = q[8];
    int offset_freq = (int)q[7], squash_freq = (int)q[9];
    if (!(fabs(p.y / height) < 1e9 && fabs(p.x / width) < 1e9)) return v3(0, 0, 0); /* (and NaN, a 0 size) */
    int rownum = (int)floor(p.y / height);
    double offset = 0.0;
    if (offset_freq && squash_freq) {
        width *= (rownum % squash_freq) ? 1.0 : squash;
        offset = (rownum % offset_freq) ? 0.0 : width * offset_amount;
    }
    if (!(fabs((p.x + offset) / width) < 2e9)) return v3(0, 0, 0);
    int bricknum = (int)floor((p.x + offset) / width);
    double x = (p.x + offset) - width * bricknum, y = p.y - height * rownum;
    double tint = tr_clamp(brick_noise(((uint32_t)rownum << 16) + ((uint32_t)bricknum & 0xFFFFu)) + bias, 0.0, 1.0);
    double min_dist = fmin(fmin(x, y), fmin(width - x, height - y)), mortar;
    if (min_dist >= mortar_size) {
        mortar = 0.0;
    } else if (mortar_smooth == 0.0) {
        mortar = 1.0;
    } else {
        min_dist = 1.0 - min_dist / mortar_size;
        double t = min_dist / mortar_smooth;
        mortar = min_dist < mortar_smooth ? t * t * (3.0 - 2.0 * t) : 1.0;
    }
    if (n->sub == 1) return splat(mortar);
    vec3 col = c1;
    if (mortar != 1.0) col = v3_add(v3_scale(c1, 1.0 - tint), v3_scale(c2, tint));
    return v3_add(v3_scale(col, 1.0 - mortar), v3_scale(mortar_color, mortar));
}

/* Cycles' rgb_to_hsv and hsv_to_rgb (hue in [0, 1)) */
static vec3 rgb_to_hsv(vec3 c) {
    double mx = fmax(c.x, fmax(c.y, c.z)), mn = fmin(c.x, fmin(c.y, c.z)), d = mx - mn, h = 0.0;
    double s = mx != 0.0 ? d / mx : 0.0;
    if (s != 0.0) {
        vec3 q = v3((mx - c.x) / d, (mx - c.y) / d, (mx - c.z) / d);
        h = c.x == mx ? q.z - q.y : (c.y == mx ? 2.0 + q.x - q.z : 4.0 + q.y - q.x);
        h /= 6.0;
        if (h < 0.0) h += 1.0;
    }
    return v3(h, s, mx);
}
static vec3 hsv_to_rgb(vec3 hsv) {
    double h = hsv.x, s = hsv.y, v = hsv.z;
    if (s == 0.0 || !(h >= 0.0 && h <= 1.0)) return v3(v, v, v); /* (a NaN hue: grey) */
    if (h == 1.0) h = 0.0;
    h *= 6.0;
    double i = floor(h), f = h - i, p = v * (1.0 - s), q = v * (1.0 - s * f), t = v * (1.0 - s * (1.0 - f));
    switch ((int)i) {
        case 0: return v3(v, t, p);
        case 1: return v3(q, v, p);
        case 2: return v3(p, v, t);
        case 3: return v3(p, q, v);
        case 4: return v3(t, p, v);
        default: return v3(v, p, q);
    }
}
static vec3 hue_saturation(double hue, double sat, double val, double fac, vec3 in) {
    vec3 c = rgb_to_hsv(in);
    c.x = fract(c.x + hue + 0.5);
    c.y = tr_clamp(c.y * sat, 0.0, 1.0);
    c.z *= val;
    c = hsv_to_rgb(c);
    return v3(fmax(fac * c.x + (1.0 - fac) * in.x, 0.0), fmax(fac * c.y + (1.0 - fac) * in.y, 0.0),
              fmax(fac * c.z + (1.0 - fac) * in.z, 0.0));
}

static double map_range(const tr_node *n, double v, double a, double b, double c, double d) {
    double f;
    switch (n->sub) {
        case TR_RANGE_STEPPED: {
            double steps = n->p[1];
            f = safe_divide(v - a, b - a);
            f = steps > 0.0 ? floor(f * (steps + 1.0)) / steps : 0.0;
            break;
        }
        case TR_RANGE_SMOOTHSTEP: f = a > b ? 1.0 - smoothstep(b, a, v) : smoothstep(a, b, v); break;
        case TR_RANGE_SMOOTHERSTEP: f = a > b ? 1.0 - smootherstep(b, a, v) : smootherstep(a, b, v); break;
        default: f = safe_divide(v - a, b - a); break;
    }
    double r = c + f * (d - c);
    if (n->p[0] != 0.0 && (n->sub == TR_RANGE_LINEAR || n->sub == TR_RANGE_STEPPED))
        r = tr_clamp(r, fmin(c, d), fmax(c, d));
    return r;
}

/* Cycles' rgb_ramp_lookup over a ramp's or curves' table, in the data rows before row n (16 numbers
 * each, 4 RGBA entries): entry k's channel c */
#define ENTRY(n, k, c) ((n)[(k) / 4 - TR_NODE_RAMP_ROWS].p[4 * ((k) % 4) + (c)])
static double table_lookup(const tr_node *n, double f, int c, int interpolate, int extrapolate) {
    const int size = TR_NODE_RAMP_SIZE;
    if (!isfinite(f)) f = 0.0;
    if (extrapolate && (f < 0.0 || f > 1.0)) { /* on along the line of the first or last two entries */
        double t0 = f < 0.0 ? ENTRY(n, 0, c) : ENTRY(n, size - 1, c);
        double dy = t0 - (f < 0.0 ? ENTRY(n, 1, c) : ENTRY(n, size - 2, c));
        return t0 + dy * (f < 0.0 ? -f : f - 1.0) * (double)(size - 1);
    }
    f = tr_clamp(f, 0.0, 1.0) * (double)(size - 1);
    int i = (int)f;
    i = i < 0 ? 0 : (i > size - 1 ? size - 1 : i);
    double t = f - (double)i, v = ENTRY(n, i, c);
    if (interpolate && t > 0.0 && i + 1 < size) v = (1.0 - t) * v + t * ENTRY(n, i + 1, c);
    return v;
}
#undef ENTRY

static vec3 ramp(const tr_node *n, double f) {
    if (n->p[0] != 0.0) return splat(table_lookup(n, f, 3, n->sub != 0, 0));
    return v3(table_lookup(n, f, 0, n->sub != 0, 0), table_lookup(n, f, 1, n->sub != 0, 0),
              table_lookup(n, f, 2, n->sub != 0, 0));
}

/* Cycles' svm_node_curves: each channel of the colour, placed in the table's x range, through its
 * own column of the table, mixed with the colour by the factor */
static vec3 curves(const tr_node *n, double fac, vec3 c) {
    double lo = n->p[0], range = n->p[1] - n->p[0];
    int ext = n->p[2] != 0.0;
    double k = range != 0.0 ? 1.0 / range : 0.0;
    vec3 q = v3(table_lookup(n, (c.x - lo) * k, 0, 1, ext), table_lookup(n, (c.y - lo) * k, 1, 1, ext),
                table_lookup(n, (c.z - lo) * k, 2, 1, ext));
    return v3((1.0 - fac) * c.x + fac * q.x, (1.0 - fac) * c.y + fac * q.y, (1.0 - fac) * c.z + fac * q.z);
}

static vec3 input(const tr_scene *s, int kind, const tr_hit *hit) {
    switch (kind) {
        case TR_NODE_IN_UV: return v3(hit->u, hit->v, 0.0);
        case TR_NODE_IN_POSITION: return hit->p;
        case TR_NODE_IN_OBJECT:
            if (hit->object < 0 || hit->object >= s->n_objects) return hit->p;
            return xf_point(&s->objects[hit->object].to_object, hit->p);
        case TR_NODE_IN_NORMAL: return hit->ns;
        case TR_NODE_IN_INCOMING: return safe_normalize(v3_scale(hit->dir, -1.0));
        default: return v3(0, 0, 0);
    }
}

/* Cycles' fresnel_dielectric_cos: the unpolarised reflectance of a dielectric of relative index
 * eta at the cosine cosi (1 past the critical angle) */
static double fresnel_dielectric_cos(double cosi, double eta) {
    double c = fabs(cosi), g = eta * eta - 1.0 + c * c;
    if (g > 0.0) {
        g = sqrt(g);
        double A = (g - c) / (g + c), B = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
        return 0.5 * A * A * (1.0 + B * B);
    }
    return 1.0;
}

/* Cycles' shading normal and viewer direction: N turned toward the viewer on a back face (as
 * Cycles flips sd->N there), or the program's own normal as given; *back: the hit is a back face */
static vec3 facing_normal(const tr_node *n, vec3 given, const tr_hit *hit, vec3 wi, int *back) {
    *back = v3_dot(hit->ng, wi) < 0.0;
    if (n->p[0] != 0.0) return given;
    return *back ? v3_scale(hit->ns, -1.0) : hit->ns;
}

static double fresnel_node(const tr_node *n, double ior, vec3 given, const tr_hit *hit) {
    vec3 wi = safe_normalize(v3_scale(hit->dir, -1.0));
    int back;
    vec3 N = facing_normal(n, given, hit, wi, &back);
    double eta = fmax(ior, 1e-5);
    return fresnel_dielectric_cos(v3_dot(wi, N), back ? 1.0 / eta : eta);
}

static double layer_weight(const tr_node *n, double blend, vec3 given, const tr_hit *hit) {
    vec3 wi = safe_normalize(v3_scale(hit->dir, -1.0));
    int back;
    vec3 N = facing_normal(n, given, hit, wi, &back);
    if (n->sub == 0) {
        double eta = fmax(1.0 - blend, 1e-5);
        return fresnel_dielectric_cos(v3_dot(wi, N), back ? eta : 1.0 / eta);
    }
    double f = fabs(v3_dot(wi, N));
    if (blend != 0.5) {
        blend = tr_clamp(blend, 0.0, 1.0 - 1e-5);
        blend = blend < 0.5 ? 2.0 * blend : 0.5 / (1.0 - blend);
        f = pow(f, blend);
    }
    return 1.0 - f;
}

vec3 tr_nodes_eval(const tr_scene *s, int32_t first, int32_t count, const tr_hit *hit) {
    if (first < 0 || count <= 0 || count > TR_NODE_MAX_ROWS || first > s->n_nodes - count) return v3(0, 0, 0);
    vec3 r[TR_NODE_MAX_ROWS];
    const tr_node *prog = s->nodes + first;
    for (int32_t k = 0; k < count; ++k) {
        const tr_node *n = &prog[k];
        vec3 a = n->in[0] >= 0 ? r[n->in[0]] : v3(0, 0, 0), b = n->in[1] >= 0 ? r[n->in[1]] : v3(0, 0, 0),
             c = n->in[2] >= 0 ? r[n->in[2]] : v3(0, 0, 0);
        vec3 out;
        switch (n->op) {
            case TR_NODE_VALUE: out = v3(n->p[0], n->p[1], n->p[2]); break;
            case TR_NODE_INPUT: out = input(s, n->sub, hit); break;
            case TR_NODE_TEXTURE: out = tr_texture_eval_hit(s, n->texture, hit); break;
            case TR_NODE_IMAGE: out = tr_texture_eval(s, n->texture, a.x, a.y); break;
            case TR_NODE_MATH: {
                double f = math(n->sub, a.x, b.x, c.x);
                out = splat(n->p[0] != 0.0 ? tr_clamp(f, 0.0, 1.0) : f);
                break;
            }
            case TR_NODE_VECTOR_MATH: out = vector_math(n->sub, a, b, c); break;
            case TR_NODE_MIX: {
                double t = n->p[0] != 0.0 ? tr_clamp(a.x, 0.0, 1.0) : a.x;
                out = n->sub >= TR_BLEND_HUE ? blend_hsv(n->sub, t, b, c)
                                             : v3(blend1(n->sub, t, b.x, c.x), blend1(n->sub, t, b.y, c.y),
                                                  blend1(n->sub, t, b.z, c.z));
                if (n->p[1] != 0.0) out = v3(tr_clamp(out.x, 0.0, 1.0), tr_clamp(out.y, 0.0, 1.0), tr_clamp(out.z, 0.0, 1.0));
                break;
            }
            case TR_NODE_SEPARATE: out = splat(n->sub == 0 ? a.x : (n->sub == 1 ? a.y : a.z)); break;
            case TR_NODE_COMBINE: out = v3(a.x, b.x, c.x); break;
            case TR_NODE_MAP_RANGE:
                out = splat(map_range(n, a.x, b.x, c.x, r[n->in[3]].x, r[n->in[4]].x));
                break;
            case TR_NODE_CLAMP: {
                double lo = b.x, hi = c.x;
                if (n->sub == 1 && lo > hi) {
                    double t = lo;
                    lo = hi;
                    hi = t;
                }
                out = splat(fmin(fmax(a.x, lo), hi));
                break;
            }
            case TR_NODE_RAMP: out = ramp(n, a.x); break;
            case TR_NODE_CURVES: out = curves(n, a.x, b); break;
            case TR_NODE_BRICK: out = brick(n, a, b, c, r[n->in[3]]); break;
            case TR_NODE_HSV: out = hue_saturation(a.x, b.x, c.x, r[n->in[3]].x, r[n->in[4]]); break;
            case TR_NODE_TRANSFORM: {
                const double *m = n->p;
                vec3 v = v3(m[0] * a.x + m[1] * a.y + m[2] * a.z, m[4] * a.x + m[5] * a.y + m[6] * a.z,
                            m[8] * a.x + m[9] * a.y + m[10] * a.z);
                if (n->sub == TR_XFORM_POINT) v = v3_add(v, v3(m[3], m[7], m[11]));
                out = n->sub == TR_XFORM_NORMAL ? safe_normalize(v) : v;
                break;
            }
            case TR_NODE_CHECKER: {
                double f = checker(v3_scale(a, r[n->in[3]].x));
                out = n->sub == 1 ? splat(f) : (f == 1.0 ? b : c);
                break;
            }
            case TR_NODE_GRADIENT: out = splat(tr_clamp(gradient(n->sub, a), 0.0, 1.0)); break;
            case TR_NODE_RGB_TO_BW: out = splat(tr_luminance(a)); break;
            case TR_NODE_INVERT: {
                double t = a.x;
                out = v3(b.x + t * (1.0 - 2.0 * b.x), b.y + t * (1.0 - 2.0 * b.y), b.z + t * (1.0 - 2.0 * b.z));
                break;
            }
            case TR_NODE_NOISE:
                out = noise_texture(n, a, b.x, c.x, r[n->in[3]].x, r[n->in[4]].x);
                break;
            case TR_NODE_VORONOI: out = voronoi_f1(n, a, b.x, c.x, r[n->in[3]].x); break;
            case TR_NODE_WAVE: out = splat(wave(n, a, b.x, c.x, r[n->in[3]].x, r[n->in[4]].x)); break;
            case TR_NODE_MAGIC: {
                vec3 m = magic((int)n->p[0], v3_scale(a, b.x), c.x);
                out = n->sub == 1 ? splat((m.x + m.y + m.z) / 3.0) : m;
                break;
            }
            case TR_NODE_FRESNEL: out = splat(fresnel_node(n, a.x, b, hit)); break;
            case TR_NODE_LAYER_WEIGHT: out = splat(layer_weight(n, a.x, b, hit)); break;
            default: out = v3(0, 0, 0); break; /* TR_NODE_DATA */
        }
        r[k] = out;
    }
    return r[count - 1];
}

/* how many inputs each op reads (the rest are -1) */
static const int8_t n_inputs[TR_NODE_KINDS] = {
    [TR_NODE_DATA] = 0, [TR_NODE_VALUE] = 0, [TR_NODE_INPUT] = 0, [TR_NODE_TEXTURE] = 0, [TR_NODE_IMAGE] = 1,
    [TR_NODE_MATH] = 3, [TR_NODE_VECTOR_MATH] = 3, [TR_NODE_MIX] = 3, [TR_NODE_SEPARATE] = 1, [TR_NODE_COMBINE] = 3,
    [TR_NODE_MAP_RANGE] = 5, [TR_NODE_CLAMP] = 3, [TR_NODE_RAMP] = 1, [TR_NODE_TRANSFORM] = 1, [TR_NODE_CHECKER] = 4,
    [TR_NODE_GRADIENT] = 1, [TR_NODE_RGB_TO_BW] = 1, [TR_NODE_INVERT] = 2, [TR_NODE_NOISE] = 5,
    [TR_NODE_FRESNEL] = 2, [TR_NODE_LAYER_WEIGHT] = 2, [TR_NODE_VORONOI] = 4, [TR_NODE_WAVE] = 5, [TR_NODE_MAGIC] = 3, [TR_NODE_CURVES] = 2,
    [TR_NODE_BRICK] = 4, [TR_NODE_HSV] = 5};
static const int8_t n_subs[TR_NODE_KINDS] = {
    [TR_NODE_DATA] = 1, [TR_NODE_VALUE] = 1, [TR_NODE_INPUT] = TR_NODE_INPUTS, [TR_NODE_TEXTURE] = 1,
    [TR_NODE_IMAGE] = 1, [TR_NODE_MATH] = TR_MATH_KINDS, [TR_NODE_VECTOR_MATH] = TR_VMATH_KINDS,
    [TR_NODE_MIX] = TR_BLEND_KINDS, [TR_NODE_SEPARATE] = 3, [TR_NODE_COMBINE] = 1, [TR_NODE_MAP_RANGE] = TR_RANGE_KINDS,
    [TR_NODE_CLAMP] = 2, [TR_NODE_RAMP] = 2, [TR_NODE_TRANSFORM] = TR_XFORM_KINDS, [TR_NODE_CHECKER] = 2,
    [TR_NODE_GRADIENT] = TR_GRADIENT_KINDS, [TR_NODE_RGB_TO_BW] = 1, [TR_NODE_INVERT] = 1, [TR_NODE_NOISE] = 2,
    [TR_NODE_FRESNEL] = 1, [TR_NODE_LAYER_WEIGHT] = 2, [TR_NODE_VORONOI] = TR_VORONOI_OUTPUTS,
    [TR_NODE_WAVE] = TR_WAVE_PROFILES, [TR_NODE_MAGIC] = 2, [TR_NODE_CURVES] = 1,
    [TR_NODE_BRICK] = 2, [TR_NODE_HSV] = 1};

int32_t tr_nodes_check(const tr_node *nodes, int32_t first, int32_t count, const tr_texture *textures,
                       int32_t n_textures) {
    if (count <= 0 || count > TR_NODE_MAX_ROWS) return 1;
    const tr_node *prog = nodes + first;
    int32_t data_run = 0; /* data rows just before this one */
    for (int32_t k = 0; k < count; ++k) {
        const tr_node *n = &prog[k];
        if (n->op < 0 || n->op >= TR_NODE_KINDS || n->sub < 0 || n->sub >= n_subs[n->op]) return k + 1;
        /* a ramp's table: exactly its data rows before it, and data rows only there */
        if (n->op == TR_NODE_DATA) {
            if (++data_run > TR_NODE_RAMP_ROWS) return k + 1;
        } else {
            int owns = n->op == TR_NODE_RAMP || n->op == TR_NODE_CURVES; /* the ops with a table */
            if (owns != (data_run == TR_NODE_RAMP_ROWS) || (data_run > 0 && !owns)) return k + 1;
            data_run = 0;
        }
        for (int j = 0; j < 5; ++j) {
            int32_t in = n->in[j];
            if (j < n_inputs[n->op] ? !(in >= 0 && in < k && prog[in].op != TR_NODE_DATA) : in != -1) return k + 1;
        }
        if (n->op == TR_NODE_TEXTURE || n->op == TR_NODE_IMAGE) {
            if (n->texture < 0 || n->texture >= n_textures || textures[n->texture].type == TR_TEX_NODES) return k + 1;
            if (n->op == TR_NODE_IMAGE && textures[n->texture].type != TR_TEX_IMAGE) return k + 1;
        }
        for (int j = 0; j < 16; ++j)
            if (!isfinite(n->p[j])) return k + 1;
        if (n->op == TR_NODE_VORONOI && !(n->p[0] >= 0 && n->p[0] < TR_METRICS && n->p[0] == floor(n->p[0]))) return k + 1;
        if (n->op == TR_NODE_MAGIC && !(n->p[0] >= 0 && n->p[0] <= 10 && n->p[0] == floor(n->p[0]))) return k + 1;
        if (n->op == TR_NODE_WAVE && !((n->p[0] == 0.0 || n->p[0] == 1.0) && n->p[1] >= 0 && n->p[1] <= 3 &&
                                       n->p[1] == floor(n->p[1])))
            return k + 1;
    }
    if (data_run > 0) return count; /* a table with no ramp after it (the last row is data) */
    return 0;
}
