/* bvh_traverse.h: near-first traversal of the wide BVH, four slabs at once.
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
 *     scaling the exit planes' 1/d and the ray's tmax by 1 + 2^-20 (pbrt-v4
 *     scales the exit distance by 1 + 2 gamma(3)); the product's four roundings
 *     (origin, difference, 1/d, the scaled 1/d) are 2^-22 at most;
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
    __m128 onear[3], ofar[3], inv[3], inv_far[3]; /* broadcast once per ray, not once per node */
#else
    float onear[3], ofar[3], inv[3], inv_far[3];
#endif
    int near_off[3], far_off[3];
    int valid; /* 0: the ray cannot be walked (tr_slab_ray_make); it hits nothing */
} tr_slab_ray;

/* A ray is walked only if its origin is finite in float and every axis has a
 * nonzero, non-NaN 1/d (a zero component's infinite 1/d is fine).  Then an
 * empty slot's infinite planes give infinite, never NaN, slab distances on
 * every axis, so every such ray misses them; a NaN or infinite origin or
 * direction, or a component so large that 1/d rounds to 0 (beyond about
 * 1e45), could see an empty slot as hit and follow its child index (-1): those
 * rays miss everything instead. */
static inline tr_slab_ray tr_slab_ray_make(vec3 o, vec3 d) {
    tr_slab_ray s;
    double oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
    s.valid = 1;
    for (int i = 0; i < 3; ++i) {
        float inv = (float)(1.0 / dd[i]);
        int neg = signbit(inv) != 0;
        /* entry = (near plane - onear) * inv: for inv > 0 a larger origin enters
         * earlier, for inv < 0 a smaller one; the exit the other way round */
        float onear = neg ? tr_float_down(oo[i]) : tr_float_up(oo[i]);
        float ofar = neg ? tr_float_up(oo[i]) : tr_float_down(oo[i]);
        float inv_far = inv * TR_SLAB_SCALE; /* the exit's margin, applied per axis */
        s.valid &= isfinite(onear) && isfinite(ofar) && inv != 0.0f && !isnan(inv);
#ifdef TR_BVH_SSE
        s.inv[i] = _mm_set1_ps(inv);
        s.inv_far[i] = _mm_set1_ps(inv_far);
        s.onear[i] = _mm_set1_ps(onear);
        s.ofar[i] = _mm_set1_ps(ofar);
#else
        s.inv[i] = inv;
        s.inv_far[i] = inv_far;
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

/* Slab test of one node's children: a bit per child hit within
 * [tmin, tmax] (tmax already scaled), their entry distances in tn.  The three
 * axes' distances are combined as a tree (two max/min deep, not four), which
 * shortens the chain the next node's load waits on. */
static inline int tr_bvh_node_hit(const tr_bvh_node *n, const tr_slab_ray *r, float tmin, float tmax,
                                  float tn_out[TR_BVH_WIDTH]) {
    const float *f = (const float *)n;
#ifdef TR_BVH_SSE
    int mask = 0;
    for (int g = 0; g < TR_BVH_WIDTH; g += 4) { /* four children per instruction */
#define TR_SLAB(a, o, inv, off) _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(f + r->off[a] + g), r->o[a]), r->inv[a])
        __m128 n0 = TR_SLAB(0, onear, inv, near_off), n1 = TR_SLAB(1, onear, inv, near_off);
        __m128 n2 = TR_SLAB(2, onear, inv, near_off);
        __m128 f0 = TR_SLAB(0, ofar, inv_far, far_off), f1 = TR_SLAB(1, ofar, inv_far, far_off);
        __m128 f2 = TR_SLAB(2, ofar, inv_far, far_off);
#undef TR_SLAB
        /* SSE's max/min return the second operand when either is NaN: the inner
         * (n2, tmin) pair is never NaN, so a NaN axis (origin on a plane it is
         * parallel to) drops out or takes its partner with it: a wider interval */
        __m128 tn = _mm_max_ps(_mm_max_ps(n0, n1), _mm_max_ps(n2, _mm_set1_ps(tmin)));
        __m128 tf = _mm_min_ps(_mm_min_ps(f0, f1), _mm_min_ps(f2, _mm_set1_ps(tmax)));
        _mm_storeu_ps(tn_out + g, tn);
        mask |= _mm_movemask_ps(_mm_cmple_ps(tn, tf)) << g;
    }
    return mask;
#else
    int mask = 0;
    for (int k = 0; k < TR_BVH_WIDTH; ++k) {
        float tn = tmin, tf = tmax;
        for (int a = 0; a < 3; ++a) {
            float t0 = (f[r->near_off[a] + k] - r->onear[a]) * r->inv[a];
            float t1 = (f[r->far_off[a] + k] - r->ofar[a]) * r->inv_far[a];
            tn = t0 > tn ? t0 : tn; /* a NaN t0 keeps tn */
            tf = t1 < tf ? t1 : tf;
        }
        tn_out[k] = tn;
        mask |= (tn <= tf) << k;
    }
    return mask;
#endif
}

/* A ray's walk through the tree: its slab form, its float interval, the item
 * (node or leaf) it visits next, and the far children waiting on its stack
 * with their entry distances. */
typedef struct {
    tr_slab_ray r;
    float tmin_f, tmax_f;
    int32_t idx, count; /* the item to visit next: a node (count 0) or a leaf's primitives */
    int sp, found;
    struct {
        int32_t idx, count;
        float t;
    } stack[TR_BVH_STACK];
} tr_bvh_walk;

/* Returns 0 for a ray that cannot be walked (it hits nothing). */
static inline int tr_bvh_walk_start(tr_bvh_walk *w, vec3 o, vec3 d, double tmin, double tmax) {
    w->r = tr_slab_ray_make(o, d);
    w->tmin_f = tr_float_down(tmin > 0.0 ? tmin : 0.0);
    w->tmax_f = tr_float_up(tmax) * TR_SLAB_SCALE;
    w->idx = 0; /* the root */
    w->count = 0;
    w->sp = 0;
    w->found = 0;
    return w->r.valid;
}

/* Start loading the item a walk visits next (the batch walks, which visit it a
 * turn later); leaf_data + first * leaf_stride is where a leaf's primitives
 * start (any address is safe: a prefetch never faults). */
static inline void tr_bvh_prefetch(const tr_bvh *bvh, int32_t idx, int32_t count, const char *leaf_data,
                                   size_t leaf_stride) {
#ifdef TR_BVH_SSE
    const char *c = count > 0 ? leaf_data + (size_t)idx * leaf_stride : (const char *)&bvh->nodes[idx];
    size_t bytes = count > 0 ? (size_t)count * leaf_stride : sizeof(tr_bvh_node);
    _mm_prefetch(c, _MM_HINT_T0);
    for (size_t line = 64; line < bytes && line < 256; line += 64) _mm_prefetch(c + line, _MM_HINT_T0);
#else
    (void)bvh, (void)idx, (void)count, (void)leaf_data, (void)leaf_stride;
#endif
}

/* One step of walk w: visit its item (a leaf: test its primitives, lowering
 * *tmax; a node: slab its children), then choose the next item: the nearest
 * child hit (the others pushed sorted far first; occlusion: in any order), or
 * the nearest pending entry that a closer hit has not ruled out.  Returns 0
 * when the walk is over.  batch (a constant): 0, one walk alone, which
 * prefetches the interior children it pushes; 1, one of the batch's walks,
 * which prefetches its next item (tr_bvh_traverse_many). */
static TR_ALWAYS_INLINE int tr_bvh_step(const tr_bvh *bvh, tr_bvh_walk *w, double *tmax, void *ctx, int any_hit,
                                        tr_bvh_leaf_fn leaf, int batch, const char *leaf_data, size_t leaf_stride) {
    if (w->count > 0) {
        if (leaf(ctx, w->idx, w->count, tmax)) {
            w->found = 1;
            if (any_hit) return 0;
            w->tmax_f = tr_float_up(*tmax) * TR_SLAB_SCALE;
        }
    } else {
        const tr_bvh_node *n = &bvh->nodes[w->idx];
        float tn[TR_BVH_WIDTH];
        int mask = tr_bvh_node_hit(n, &w->r, w->tmin_f, w->tmax_f, tn);
        if (mask) {
            int k = tr_ctz(mask);
            mask &= mask - 1;
            if (!mask) { /* one child hit: visit it, nothing to push */
                w->idx = n->child[k];
                w->count = n->count[k];
                if (batch) tr_bvh_prefetch(bvh, w->idx, w->count, leaf_data, leaf_stride);
                return 1;
            }
            int base = w->sp;
            for (;;) {
#ifdef TR_BVH_SSE
                if (!batch && n->count[k] == 0) { /* start loading the child while sorting */
                    const char *c = (const char *)&bvh->nodes[n->child[k]];
                    for (size_t line = 0; line < sizeof(tr_bvh_node); line += 64) _mm_prefetch(c + line, _MM_HINT_T0);
                }
#endif
                int j = w->sp++;
                if (!any_hit)
                    for (; j > base && w->stack[j - 1].t < tn[k]; --j) w->stack[j] = w->stack[j - 1];
                w->stack[j].idx = n->child[k];
                w->stack[j].count = n->count[k];
                w->stack[j].t = tn[k];
                if (!mask) break;
                k = tr_ctz(mask);
                mask &= mask - 1;
            }
        }
    }
    while (w->sp > 0 && w->stack[w->sp - 1].t > w->tmax_f) --w->sp;
    if (w->sp == 0) return 0;
    --w->sp;
    w->idx = w->stack[w->sp].idx;
    w->count = w->stack[w->sp].count;
    if (batch) tr_bvh_prefetch(bvh, w->idx, w->count, leaf_data, leaf_stride);
    return 1;
}

/* Walk the BVH with the ray o + t d, t in (tmin, *tmax); any_hit stops at the
 * first hit.  Returns 1 when the leaf callback reported a hit. */
static TR_ALWAYS_INLINE int tr_bvh_traverse(const tr_bvh *bvh, vec3 o, vec3 d, double tmin, double *tmax, int any_hit,
                                            tr_bvh_leaf_fn leaf, void *ctx) {
    tr_bvh_walk w;
    if (bvh->n_nodes == 0 || !tr_bvh_walk_start(&w, o, d, tmin, *tmax)) return 0;
    while (tr_bvh_step(bvh, &w, tmax, ctx, any_hit, leaf, 0, NULL, 0)) continue;
    return w.found;
}

/* ---- Many rays at once: the batch queries ----
 *
 * One ray's walk is a chain: the next node's address comes out of this node's
 * slab test, so the core waits on each load and each test in turn (on a 1M
 * triangle mesh, mostly on loads from the last-level cache).  A batch of
 * independent rays lets the waits overlap: TR_BVH_LANES rays walk side by
 * side, each taking one step (a node or a leaf) in turn, and each prefetches
 * the item it will visit next before the others take theirs, so its data is
 * in the first-level cache when its turn comes again (Kocberber et al. 2015,
 * "Asynchronous memory access chaining", for hash joins; the same idea).
 * Every ray takes exactly the steps tr_bvh_traverse takes, in the same order,
 * so the hits are the same bits: only the interleaving differs. */
#ifndef TR_BVH_LANES
#define TR_BVH_LANES 8
#endif

/* One ray of a batch: o, d, tmin in; tmax in and out (lowered by hits); found
 * out (1 when the leaf callback reported a hit); ctx is handed to the leaf. */
typedef struct {
    vec3 o, d;
    double tmin, tmax;
    void *ctx;
    int found;
} tr_bvh_query;

/* Start lane w on the next query that can be walked (the others: found = 0);
 * returns its index, or -1 when none is left. */
static inline int tr_bvh_lane_take(tr_bvh_walk *w, tr_bvh_query *q, int n, int *next) {
    while (*next < n) {
        int i = (*next)++;
        q[i].found = 0;
        if (tr_bvh_walk_start(w, q[i].o, q[i].d, q[i].tmin, q[i].tmax)) return i;
    }
    return -1;
}

/* tr_bvh_traverse for each of the n queries (each its own tmax, ctx and found);
 * leaf_data and leaf_stride locate a leaf's primitives for the prefetch
 * (tr_bvh_prefetch). */
static TR_ALWAYS_INLINE void tr_bvh_traverse_many(const tr_bvh *bvh, tr_bvh_query *q, int n, int any_hit,
                                                  tr_bvh_leaf_fn leaf, const char *leaf_data, size_t leaf_stride) {
    if (bvh->n_nodes == 0) {
        for (int i = 0; i < n; ++i) q[i].found = 0;
        return;
    }
    tr_bvh_walk lanes[TR_BVH_LANES];
    int who[TR_BVH_LANES]; /* the query each lane walks for, -1 when idle */
    int next = 0, busy = 0;
    for (int k = 0; k < TR_BVH_LANES; ++k)
        if ((who[k] = tr_bvh_lane_take(lanes + k, q, n, &next)) >= 0) ++busy;
    while (busy > 0) {
        for (int k = 0; k < TR_BVH_LANES; ++k) {
            if (who[k] < 0) continue;
            tr_bvh_query *qk = &q[who[k]];
            if (tr_bvh_step(bvh, &lanes[k], &qk->tmax, qk->ctx, any_hit, leaf, 1, leaf_data, leaf_stride)) continue;
            qk->found = lanes[k].found;
            if ((who[k] = tr_bvh_lane_take(lanes + k, q, n, &next)) < 0) --busy;
        }
    }
}

#endif
