/* bvh_traverse.h: near-first traversal of the four-wide BVH, four slabs at once.
 *
 * The slab test (Kay and Kajiya 1986) runs in float, four children per
 * instruction (SSE2 where the compiler has it, the same arithmetic in plain C
 * otherwise), and is conservative: it never misses a box that the exact
 * double-precision ray hits, so the float test only ever costs a wasted visit,
 * never a hole.  Three errors are covered:
 *   - the origin rounded to float: each axis keeps two origins rounded outward,
 *     the one that makes the entry distance smaller (near) and the one that makes
 *     the exit distance larger (far), so the float ray's slab contains the
 *     exact ray's;
 *   - the rounding of (plane - origin) * (1/d): a few ulps relative, taken up by
 *     scaling the exit distance and the ray's tmax by 1 + 2^-20 (pbrt-v4 does the
 *     same with 1 + 2 gamma(3));
 *   - d = 0 on an axis: 1/d = inf and a slab gives +-inf; an origin exactly on a
 *     plane gives NaN, which the min/max operand order below drops (SSE's
 *     min/max return the second operand when either is NaN), so it does not
 *     constrain the interval.
 * An empty slot's box (lo = +inf, hi = -inf) gives entry +inf, exit -inf: a miss.
 *
 * Children that are hit are visited nearest entry first (the far ones wait on
 * a stack with their entry distance, and are dropped when a closer hit has
 * been found since); occlusion queries skip the sort.
 *
 * The leaf callback tests the primitives first .. first + count - 1 against
 * the ray, lowers *tmax to a closer hit and returns 1 when it found one.
 * Callers pass a static function, so the compiler inlines it here.
 */
#ifndef TR_BVH_TRAVERSE_H
#define TR_BVH_TRAVERSE_H

#include <float.h>
#include <stddef.h>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#include <xmmintrin.h>
#define TR_BVH_SSE 1
#endif

#define TR_SLAB_SCALE (1.0f + 0x1p-20f)
#define TR_BVH_STACK 256

#if defined(__GNUC__) || defined(__clang__)
#define TR_ALWAYS_INLINE inline __attribute__((always_inline))
static inline int tr_ctz(unsigned x) { return __builtin_ctz(x); }
#else
#define TR_ALWAYS_INLINE inline
static inline int tr_ctz(unsigned x) {
    int k = 0;
    while (!(x >> k & 1)) ++k;
    return k;
}
#endif

typedef int (*tr_bvh_leaf_fn)(void *ctx, int32_t first, int32_t count, double *tmax);

/* The ray as the slab test wants it; near_off/far_off locate an axis's near
 * and far planes in a node (lo and hi are adjacent arrays of the node). */
typedef struct {
#ifdef TR_BVH_SSE
    __m128 onear[3], ofar[3], inv[3]; /* broadcast once per ray, not once per node */
#else
    float onear[3], ofar[3], inv[3];
#endif
    int near_off[3], far_off[3];
} tr_slab_ray;

static inline tr_slab_ray tr_slab_ray_make(vec3 o, vec3 d) {
    tr_slab_ray s;
    double oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
    for (int i = 0; i < 3; ++i) {
        float inv = (float)(1.0 / dd[i]);
        int neg = signbit(inv) != 0;
        /* entry = (near plane - onear) * inv: for inv > 0 a larger origin enters
         * earlier, for inv < 0 a smaller one; the exit the other way round */
        float onear = neg ? tr_float_down(oo[i]) : tr_float_up(oo[i]);
        float ofar = neg ? tr_float_up(oo[i]) : tr_float_down(oo[i]);
#ifdef TR_BVH_SSE
        s.inv[i] = _mm_set1_ps(inv);
        s.onear[i] = _mm_set1_ps(onear);
        s.ofar[i] = _mm_set1_ps(ofar);
#else
        s.inv[i] = inv;
        s.onear[i] = onear;
        s.ofar[i] = ofar;
#endif
        int lo = (int)(offsetof(tr_bvh_node, lo[i]) / sizeof(float));
        int hi = (int)(offsetof(tr_bvh_node, hi[i]) / sizeof(float));
        s.near_off[i] = neg ? hi : lo;
        s.far_off[i] = neg ? lo : hi;
    }
    return s;
}

/* Slab test of one node's four children: a bit per child hit within
 * [tmin, tmax] (tmax already scaled), their entry distances in tn. */
static inline int tr_bvh_node_hit(const tr_bvh_node *n, const tr_slab_ray *r, float tmin, float tmax,
                                  float tn_out[TR_BVH_WIDTH]) {
    const float *f = (const float *)n;
#ifdef TR_BVH_SSE
    __m128 tn = _mm_set1_ps(tmin), tf = _mm_set1_ps(HUGE_VALF);
    for (int a = 0; a < 3; ++a) {
        __m128 t0 = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(f + r->near_off[a]), r->onear[a]), r->inv[a]);
        __m128 t1 = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(f + r->far_off[a]), r->ofar[a]), r->inv[a]);
        tn = _mm_max_ps(t0, tn); /* a NaN t0 yields tn */
        tf = _mm_min_ps(t1, tf);
    }
    tf = _mm_min_ps(_mm_mul_ps(tf, _mm_set1_ps(TR_SLAB_SCALE)), _mm_set1_ps(tmax));
    _mm_storeu_ps(tn_out, tn);
    return _mm_movemask_ps(_mm_cmple_ps(tn, tf));
#else
    float tn[TR_BVH_WIDTH], tf[TR_BVH_WIDTH];
    for (int k = 0; k < TR_BVH_WIDTH; ++k) {
        tn[k] = tmin;
        tf[k] = HUGE_VALF;
    }
    for (int a = 0; a < 3; ++a) {
        const float *nearp = f + r->near_off[a], *farp = f + r->far_off[a];
        for (int k = 0; k < TR_BVH_WIDTH; ++k) {
            float t0 = (nearp[k] - r->onear[a]) * r->inv[a];
            float t1 = (farp[k] - r->ofar[a]) * r->inv[a];
            tn[k] = t0 > tn[k] ? t0 : tn[k]; /* a NaN t0 keeps tn */
            tf[k] = t1 < tf[k] ? t1 : tf[k];
        }
    }
    int mask = 0;
    for (int k = 0; k < TR_BVH_WIDTH; ++k) {
        float fk = tf[k] * TR_SLAB_SCALE;
        fk = fk < tmax ? fk : tmax;
        tn_out[k] = tn[k];
        mask |= (tn[k] <= fk) << k;
    }
    return mask;
#endif
}

/* Walk the BVH with the ray o + t d, t in (tmin, *tmax); any_hit stops at the
 * first hit.  Returns 1 when the leaf callback reported a hit. */
static TR_ALWAYS_INLINE int tr_bvh_traverse(const tr_bvh *bvh, vec3 o, vec3 d, double tmin, double *tmax, int any_hit,
                                  tr_bvh_leaf_fn leaf, void *ctx) {
    if (bvh->n_nodes == 0) return 0;
    tr_slab_ray r = tr_slab_ray_make(o, d);
    float tmin_f = tr_float_down(tmin > 0.0 ? tmin : 0.0);
    float tmax_f = tr_float_up(*tmax) * TR_SLAB_SCALE;
    struct {
        int32_t idx, count;
        float t;
    } stack[TR_BVH_STACK];
    int sp = 0, found = 0;
    int32_t idx = 0, count = 0; /* the node or leaf being visited: the root first */
    for (;;) {
        if (count > 0) {
            if (leaf(ctx, idx, count, tmax)) {
                found = 1;
                if (any_hit) return 1;
                tmax_f = tr_float_up(*tmax) * TR_SLAB_SCALE;
            }
        } else {
            const tr_bvh_node *n = &bvh->nodes[idx];
            float tn[TR_BVH_WIDTH];
            int mask = tr_bvh_node_hit(n, &r, tmin_f, tmax_f, tn);
            if (mask) {
                int k = tr_ctz(mask);
                mask &= mask - 1;
                if (!mask) { /* one child hit: visit it, nothing to push */
                    idx = n->child[k];
                    count = n->count[k];
                    continue;
                }
                /* several: push them all sorted far first (occlusion: in any order),
                 * then visit the top one */
                int base = sp;
                for (;;) {
#ifdef TR_BVH_SSE
                    if (n->count[k] == 0) { /* start loading the child while sorting */
                        const char *c = (const char *)&bvh->nodes[n->child[k]];
                        _mm_prefetch(c, _MM_HINT_T0);
                        _mm_prefetch(c + 64, _MM_HINT_T0);
                    }
#endif
                    int j = sp++;
                    if (!any_hit)
                        for (; j > base && stack[j - 1].t < tn[k]; --j) stack[j] = stack[j - 1];
                    stack[j].idx = n->child[k];
                    stack[j].count = n->count[k];
                    stack[j].t = tn[k];
                    if (!mask) break;
                    k = tr_ctz(mask);
                    mask &= mask - 1;
                }
                --sp;
                idx = stack[sp].idx;
                count = stack[sp].count;
                continue;
            }
        }
        /* pop the nearest pending entry that a closer hit has not ruled out */
        while (sp > 0 && stack[sp - 1].t > tmax_f) --sp;
        if (sp == 0) break;
        --sp;
        idx = stack[sp].idx;
        count = stack[sp].count;
    }
    return found;
}

#endif
