/* rng.h: deterministic random numbers and stratified sample patterns.
 *
 * Every sample's random stream is a pure function of (pixel, sample index,
 * seed), never of the thread or tile that computes it, so an image does not
 * depend on the thread count or on the order tiles finish (smallpt seeds per
 * row; we seed per sample).
 *
 * Stratification: the N samples of a pixel are assigned to the cells of an
 * nx x ny grid (nx*ny = N) through a hashed permutation of [0, N) that differs
 * per pixel and per dimension pair, so pixel, lens and light jitter are each
 * stratified and decorrelated from one another.  Within its cell a 2-D sample
 * is placed as in Kensler's correlated multi-jittered pattern (2013, "Correlated
 * Multi-Jittered Sampling"; Mitsuba's multijitter sampler): the cell is cut into
 * ny columns and nx rows, and the sample of cell (i, j) takes column pi_y(j) and
 * row pi_x(i), one permutation of the rows and one of the columns per pixel and
 * dimension pair.  Each of the N vertical and each of the N horizontal strips of
 * width 1/N then holds exactly one sample (N-rooks in each 1-D projection) on top
 * of the one sample per cell, which helps wherever the integrand varies mostly
 * along one coordinate (a cosine lobe's elevation, a shadow edge).  The
 * permutations are Kensler's hashed ones (tr_permute).
 */
#ifndef TR_RNG_H
#define TR_RNG_H

#include <stdint.h>

static inline uint64_t tr_mix64(uint64_t z) {
    /* splitmix64 finaliser */
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

typedef struct {
    uint64_t state;
} tr_rng;

static inline tr_rng tr_rng_for_sample(uint64_t seed, uint64_t pixel, uint64_t sample) {
    tr_rng r;
    r.state = tr_mix64(tr_mix64(tr_mix64(seed) ^ pixel) ^ (sample * 0xD1B54A32D192ED03ull));
    return r;
}

/* PCG-style 64-bit LCG with an xorshift output permutation. */
static inline uint32_t tr_rng_u32(tr_rng *r) {
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ull + 1442695040888963407ull;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
}

/* The stream k numbers on, without forming them (k small: one LCG step each). */
static inline void tr_rng_skip(tr_rng *r, unsigned k) {
    for (unsigned i = 0; i < k; ++i) r->state = r->state * 6364136223846793005ull + 1442695040888963407ull;
}

/* Uniform double in [0, 1): 32 random bits are enough for sampling. */
static inline double tr_rng_1d(tr_rng *r) { return tr_rng_u32(r) * (1.0 / 4294967296.0); }

/* A bijection of [0, n) keyed by `key`: Kensler's hashed permutation (2013, "Correlated
 * Multi-Jittered Sampling", whose constants these are): an invertible hash on the next power of
 * two (xor, multiply by odd, xorshift of the bits within the mask), repeated until the value falls
 * inside [0, n) (it terminates: the hash permutes [0, 2^k) and n > 2^(k-1)), then turned by the key
 * modulo n.  Each step's xorshift reaches down from the mask's high bits, so every output bit
 * depends on every input bit and on the key; an earlier hash of ours lacked the short shifts and
 * the turn, and two keys' permutations of 16 samples shared their low bits up to a constant, which
 * correlated a pixel's dimensions with one another (a coupled 4-D integrand's variance over 16
 * stratified samples 1.8x that with the pairing shuffled; 0.93x with Mitsuba's multijitter). */
static inline uint32_t tr_permute(uint32_t i, uint32_t n, uint32_t key) {
    if (n <= 1) return 0;
#if defined(__GNUC__) || defined(__clang__)
    uint32_t w = 0xFFFFFFFFu >> __builtin_clz(n - 1); /* the mask of the next power of two */
#else
    uint32_t w = n - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
#endif
    do {
        i ^= key;
        i *= 0xE170893Du;
        i ^= key >> 16;
        i ^= (i & w) >> 4;
        i ^= key >> 8;
        i *= 0x0929EB3Fu;
        i ^= key >> 23;
        i ^= (i & w) >> 1;
        i *= 1u | key >> 27;
        i *= 0x6935FA69u;
        i ^= (i & w) >> 11;
        i *= 0x74DCB303u;
        i ^= (i & w) >> 2;
        i *= 0x9E501CC3u;
        i ^= (i & w) >> 2;
        i *= 0xC860A3DFu;
        i &= w;
        i ^= i >> 5;
    } while (i >= n);
    return (n & (n - 1)) == 0 ? (i + key) & w : (i + key % n) % n; /* a power of two: no division */
}

/* The stratified grid for n samples: nx = the largest divisor of n that is
 * <= sqrt(n), ny = n / nx (a prime n gives 1 x n strips). */
static inline void tr_strata(uint32_t n, uint32_t *nx, uint32_t *ny) {
    uint32_t best = 1;
    for (uint32_t d = 1; (uint64_t)d * d <= n; ++d)
        if (n % d == 0) best = d;
    *nx = best;
    *ny = n / best;
}

/* The 64-bit hash of dimension (or dimension pair) `dim` of a pixel's pattern: its low half
 * keys the samples' permutation into strata, its high half the 2-D pattern's row and column
 * permutations. */
static inline uint64_t tr_dim_hash(uint64_t pixel_key, uint32_t dim) {
    return tr_mix64(pixel_key ^ ((uint64_t)dim * 0x9E3779B97F4A7C15ull));
}
static inline uint32_t tr_dim_key(uint64_t pixel_key, uint32_t dim) { return (uint32_t)tr_dim_hash(pixel_key, dim); }

/* The stratum of sample `index` of `count` in dimension (pair) `dim`: a per-pixel, per-dimension
 * permutation of the samples. */
static inline uint32_t tr_stratum(uint32_t index, uint32_t count, uint64_t pixel_key, uint32_t dim) {
    if (count <= 1) return 0;
    return tr_permute(index < count ? index : index % count, count, tr_dim_key(pixel_key, dim));
}

/* The largest double below 1: where a sample's rounding would reach 1, it stays below. */
#define TR_ONE_MINUS_EPS 0x1.fffffffffffffp-1

/* A stratified 2-D point for sample `index` of `count` in dimension pair `dim`, in the
 * correlated multi-jittered arrangement above, on the nx x ny grid of tr_strata (passed in: an
 * integer division here cost a tenth of the sampling); inv_nx and inv_ny are 1 / nx and 1 / ny.
 * The stratum's row is floor((s + 1/2) / nx) computed in double, which is exact: s + 1/2 lies at
 * least 1/2 away from every multiple of nx, far more than the quotient's rounding (s < 2^32,
 * relative error 2^-53).  u = (i + (pi_y(j) + xi) / ny) / nx is formed as
 * (i ny + pi_y(j) + xi) / (nx ny): the sum is exact for count <= 2^21 (xi has 32 bits), and
 * the product rounds once. */
static inline void tr_sample_2d(uint32_t index, uint32_t count, uint32_t nx, uint32_t ny, double inv_nx,
                                double inv_ny, uint64_t pixel_key, uint32_t dim, tr_rng *rng, double *u, double *v) {
    if (count <= 1) {
        *u = tr_rng_1d(rng);
        *v = tr_rng_1d(rng);
        return;
    }
    uint64_t h = tr_dim_hash(pixel_key, dim);
    uint32_t s = tr_permute(index < count ? index : index % count, count, (uint32_t)h);
    uint32_t sy = (uint32_t)(((double)s + 0.5) * inv_nx), sx = s - sy * nx;
    uint32_t key = (uint32_t)(h >> 32);
    uint32_t col = tr_permute(sy, ny, key), row = tr_permute(sx, nx, key * 0x2C1B3C6Du + 0x297A2D39u);
    double inv_n = inv_nx * inv_ny;
    double uu = ((double)sx * ny + col + tr_rng_1d(rng)) * inv_n;
    double vv = ((double)sy * nx + row + tr_rng_1d(rng)) * inv_n;
    *u = uu < 1.0 ? uu : TR_ONE_MINUS_EPS;
    *v = vv < 1.0 ? vv : TR_ONE_MINUS_EPS;
}

/* A stratified 1-D number for sample `index` of `count` in dimension `dim`. */
static inline double tr_sample_1d(uint32_t index, uint32_t count, double inv_count, uint64_t pixel_key,
                                  uint32_t dim, tr_rng *rng) {
    uint32_t s = tr_stratum(index, count, pixel_key, dim);
    return (s + tr_rng_1d(rng)) * inv_count;
}

/* ---- Owen-scrambled Sobol' points (the `sobol` sampler) ----------------------------------
 * Each dimension pair of a pixel is the first two dimensions of Sobol's sequence, a
 * (0, 2)-sequence: any 2^k consecutive points aligned on a multiple of 2^k put exactly one
 * point in every elementary interval of area 2^-k (2^-a x 2^-(k-a) boxes), for every k and a,
 * so every spp stratifies, most of all a power of two.  Following Burley 2020 ("Practical
 * Hash-based Owen Scrambling", the construction of Cycles' Sobol-Burley sampler), the sample
 * index is shuffled by a nested uniform (Owen) scramble keyed per pixel and dimension pair,
 * which decorrelates the pairs from one another (the padding), and each coordinate is
 * Owen-scrambled with its own key, which randomises the points while keeping the net
 * property.  The scramble is a hash whose bit j depends only on the bits below it, applied
 * to the bit-reversed value: it flips each digit of the fixed-point number by a function of
 * the digits before it (Laine & Karras 2011; Vegdahl's improved constants).  The stream's
 * random numbers are drawn as the stratified sampler draws them (and fill in below the points'
 * 2^-32 resolution), so the unread numbers' skip stays exact. */
static inline uint32_t tr_reverse_bits(uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
    x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
    return (x >> 16) | (x << 16);
}

/* the scramble's hash, on the bit-reversed value (bit j depends only on the bits below it) */
static inline uint32_t tr_owen_hash_reversed(uint32_t x, uint32_t seed) {
    x ^= x * 0x3D20ADEAu;
    x += seed;
    x *= (seed >> 16) | 1u;
    x ^= x * 0x05526C56u;
    x ^= x * 0x53A22864u;
    return x;
}

static inline uint32_t tr_owen_scramble(uint32_t x, uint32_t seed) {
    return tr_reverse_bits(tr_owen_hash_reversed(tr_reverse_bits(x), seed));
}

/* Sobol's second dimension (the first is the bit-reversed index): the generator matrix of the
 * primitive polynomial x + 1, whose direction numbers are v_1 = 2^31, v_(k+1) = v_k ^ (v_k >> 1).
 * v_(k+1) has bit 31 - j set where the binomial C(k, j) is odd, that is (Lucas) where the bits of j
 * are a subset of k's; so bit 31 - j of the result is the parity of i's bits at the supersets of
 * j, which five shift-and-mask steps over the index bits form at once (the subset transform over
 * GF(2)); returned bit-reversed, as the scramble takes it (tr_sobol_2d).  With the reversal, the
 * same numbers as the loop over i's bits it replaces (checked on every i below 2^20 and 2^24 random
 * ones), without its data-dependent branches: 4.8 against 28.6 ns. */
static inline uint32_t tr_sobol_dim1_reversed(uint32_t i) {
    i ^= (i >> 1) & 0x55555555u;
    i ^= (i >> 2) & 0x33333333u;
    i ^= (i >> 4) & 0x0F0F0F0Fu;
    i ^= (i >> 8) & 0x00FF00FFu;
    i ^= (i >> 16) & 0x0000FFFFu;
    return i;
}

#define TR_INV_2POW32 (1.0 / 4294967296.0)

static inline void tr_sobol_2d(uint32_t index, uint64_t pixel_key, uint32_t dim, tr_rng *rng, double *u, double *v) {
    uint64_t h = tr_dim_hash(pixel_key, dim);
    uint32_t i = tr_owen_scramble(index, (uint32_t)h);
    uint32_t key = (uint32_t)(h >> 32);
    /* the scrambles of the bit-reversed index and of Sobol's second dimension, each formed
     * reversed, so that the reversals on either side of the hash cancel */
    uint32_t x = tr_reverse_bits(tr_owen_hash_reversed(i, key));
    uint32_t y = tr_reverse_bits(tr_owen_hash_reversed(tr_sobol_dim1_reversed(i), key * 0x2C1B3C6Du + 0x297A2D39u));
    double uu = (x + tr_rng_1d(rng)) * TR_INV_2POW32, vv = (y + tr_rng_1d(rng)) * TR_INV_2POW32;
    *u = uu < 1.0 ? uu : TR_ONE_MINUS_EPS;
    *v = vv < 1.0 ? vv : TR_ONE_MINUS_EPS;
}

/* one dimension: the scrambled van der Corput sequence of the shuffled index (a (0, 1)-sequence) */
static inline double tr_sobol_1d(uint32_t index, uint64_t pixel_key, uint32_t dim, tr_rng *rng) {
    uint64_t h = tr_dim_hash(pixel_key, dim);
    uint32_t i = tr_owen_scramble(index, (uint32_t)h);
    double u = (tr_reverse_bits(tr_owen_hash_reversed(i, (uint32_t)(h >> 32))) + tr_rng_1d(rng)) * TR_INV_2POW32;
    return u < 1.0 ? u : TR_ONE_MINUS_EPS;
}

#endif
