/* procedural.h: procedural functions shared by height fields and SDF displacement.
 *
 * value noise: hashed lattice values in [-1, 1], interpolated with the cubic
 *   smoothstep 3t^2 - 2t^3 (derivative at most 1.5), so one octave of frequency f
 *   changes by at most 3 f per unit length along an axis;
 * fbm: sum over octaves i of gain^i * noise(lacunarity^i * frequency * p);
 * sines: sin(f x) sin(f y) [sin(f z)].
 * The Lipschitz bounds the Python side computes for these follow from the same
 * facts (tracer/sdf.py, tracer/scene/pack.py).
 */
#ifndef TR_PROCEDURAL_H
#define TR_PROCEDURAL_H

#include <stdint.h>

#include "core.h"

static inline double tr_lattice(int64_t x, int64_t y, int64_t z, uint32_t seed) {
    uint64_t h = (uint64_t)x * 0x9E3779B97F4A7C15ull ^ (uint64_t)y * 0xC2B2AE3D27D4EB4Full ^
                 (uint64_t)z * 0x165667B19E3779F9ull ^ (uint64_t)seed * 0xD6E8FEB86659FD93ull;
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
    h *= 0xC4CEB9FE1A85EC53ull;
    h ^= h >> 33;
    return (double)(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

static inline double tr_smooth(double t) { return t * t * (3.0 - 2.0 * t); }

static inline double tr_value_noise3(double x, double y, double z, uint32_t seed) {
    double fx = floor(x), fy = floor(y), fz = floor(z);
    int64_t ix = (int64_t)fx, iy = (int64_t)fy, iz = (int64_t)fz;
    double u = tr_smooth(x - fx), v = tr_smooth(y - fy), w = tr_smooth(z - fz);
    double c[2][2][2];
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
            for (int k = 0; k < 2; ++k) c[a][b][k] = tr_lattice(ix + a, iy + b, iz + k, seed);
    double x00 = c[0][0][0] + u * (c[1][0][0] - c[0][0][0]);
    double x10 = c[0][1][0] + u * (c[1][1][0] - c[0][1][0]);
    double x01 = c[0][0][1] + u * (c[1][0][1] - c[0][0][1]);
    double x11 = c[0][1][1] + u * (c[1][1][1] - c[0][1][1]);
    double y0 = x00 + v * (x10 - x00), y1 = x01 + v * (x11 - x01);
    return y0 + w * (y1 - y0);
}

static inline double tr_fbm3(vec3 p, int octaves, double frequency, double gain, double lacunarity,
                             uint32_t seed) {
    double sum = 0.0, amp = 1.0, f = frequency;
    for (int i = 0; i < octaves; ++i) {
        sum += amp * tr_value_noise3(p.x * f, p.y * f, p.z * f, seed + (uint32_t)i * 7919u);
        amp *= gain;
        f *= lacunarity;
    }
    return sum;
}

/* tr_value_noise3 at z = 0, where w = 0 leaves only the z = 0 lattice layer: the same
 * value (y0 + 0 * (y1 - y0) = y0) from four hashes instead of eight. */
static inline double tr_value_noise2(double x, double y, uint32_t seed) {
    double fx = floor(x), fy = floor(y);
    int64_t ix = (int64_t)fx, iy = (int64_t)fy;
    double u = tr_smooth(x - fx), v = tr_smooth(y - fy);
    double c00 = tr_lattice(ix, iy, 0, seed), c10 = tr_lattice(ix + 1, iy, 0, seed);
    double c01 = tr_lattice(ix, iy + 1, 0, seed), c11 = tr_lattice(ix + 1, iy + 1, 0, seed);
    double x0 = c00 + u * (c10 - c00), x1 = c01 + u * (c11 - c01);
    return x0 + v * (x1 - x0);
}

/* tr_value_noise2 and its gradient (in lattice units): with u = s(x - floor x), s' = 6 t (1 - t),
 *   dn/dx = s'(tx) ((1 - v) (c10 - c00) + v (c11 - c01)),  dn/dy = s'(ty) (x1 - x0).
 * Its second derivatives are bounded: |n_xx|, |n_yy| <= max|s''| * 2 = 12 and
 * |n_xy| = |s'(tx) s'(ty) (c00 - c10 - c01 + c11)| <= 1.5 * 1.5 * 4 = 9, so (Gershgorin) the
 * Hessian's norm is at most 21 per unit lattice, and the gradient, continuous across lattice
 * lines, is 21-Lipschitz. */
static inline double tr_value_noise2_grad(double x, double y, uint32_t seed, double *gx, double *gy) {
    double fx = floor(x), fy = floor(y);
    int64_t ix = (int64_t)fx, iy = (int64_t)fy;
    double tx = x - fx, ty = y - fy;
    double u = tr_smooth(tx), v = tr_smooth(ty);
    double c00 = tr_lattice(ix, iy, 0, seed), c10 = tr_lattice(ix + 1, iy, 0, seed);
    double c01 = tr_lattice(ix, iy + 1, 0, seed), c11 = tr_lattice(ix + 1, iy + 1, 0, seed);
    double x0 = c00 + u * (c10 - c00), x1 = c01 + u * (c11 - c01);
    *gx = 6.0 * tx * (1.0 - tx) * ((1.0 - v) * (c10 - c00) + v * (c11 - c01));
    *gy = 6.0 * ty * (1.0 - ty) * (x1 - x0);
    return x0 + v * (x1 - x0);
}
#define TR_VALUE_NOISE2_HESSIAN 21.0

/* tr_fbm3 at z = 0 */
static inline double tr_fbm2(double x, double y, int octaves, double frequency, double gain,
                             double lacunarity, uint32_t seed) {
    double sum = 0.0, amp = 1.0, f = frequency;
    for (int i = 0; i < octaves; ++i) {
        sum += amp * tr_value_noise2(x * f, y * f, seed + (uint32_t)i * 7919u);
        amp *= gain;
        f *= lacunarity;
    }
    return sum;
}

/* tr_fbm2 and its gradient */
static inline double tr_fbm2_grad(double x, double y, int octaves, double frequency, double gain,
                                  double lacunarity, uint32_t seed, double *gx, double *gy) {
    double sum = 0.0, amp = 1.0, f = frequency;
    *gx = *gy = 0.0;
    for (int i = 0; i < octaves; ++i) {
        double dx, dy;
        sum += amp * tr_value_noise2_grad(x * f, y * f, seed + (uint32_t)i * 7919u, &dx, &dy);
        *gx += amp * f * dx;
        *gy += amp * f * dy;
        amp *= gain;
        f *= lacunarity;
    }
    return sum;
}

/* A bound on the norm of tr_fbm2's Hessian: each octave's 21 f^2 amp */
static inline double tr_fbm2_hessian_bound(int octaves, double frequency, double gain, double lacunarity) {
    double h = 0.0, amp = 1.0, f = frequency;
    for (int i = 0; i < octaves; ++i) {
        h += amp * TR_VALUE_NOISE2_HESSIAN * f * f;
        amp *= gain;
        f *= lacunarity;
    }
    return h;
}

#endif
