/* bvh.c: binned surface-area-heuristic BVH builder.
 *
 * At each node the primitive centroids are binned into TR_BINS slabs along
 * each axis; the split plane minimising
 *     SAH = A(left) * N(left) + A(right) * N(right)
 * (in units of the traversal cost) is taken if it beats a leaf.  Primitives
 * whose centroids coincide are split by count.  Wald 2007, "On fast
 * construction of SAH-based bounding volume hierarchies".
 *
 * Built for speed as Wald describes it: the primitives' boxes move with them in one array
 * (partitioned in place, read in order), one pass bins all three axes, the children's
 * bounds come from their bins, empty bins cost nothing in the sweep, and a large subtree is
 * built on a thread of its own while a core is idle (POSIX threads where there are; the tree
 * is the same whichever thread builds what).
 * Define TR_BVH_SCALAR to build without SSE (the same tree, by the same float operations).
 */
#include "bvh.h"

#include "alloc.h"

#include <stdlib.h>
#include <string.h>

#define TR_BINS 16
#define TR_MAX_DEPTH 64

/* The nodes come from tr_alloc_large: on cache lines (a 256-byte node spans four,
 * which the walk prefetches), a large tree on huge pages. */

typedef struct {
    float bmin[3], bmax[3];
} aabb;

static double aabb_area(const aabb *b) {
    double dx = (double)b->bmax[0] - b->bmin[0], dy = (double)b->bmax[1] - b->bmin[1],
           dz = (double)b->bmax[2] - b->bmin[2];
    if (dx < 0 || dy < 0 || dz < 0) return 0.0;
    return dx * dy + dy * dz + dz * dx;
}

/* a node of the binary tree the builder makes before collapsing it */
typedef struct {
    float bmin[3], bmax[3];
    int32_t first; /* interior: index of the left child (right = first + 1); leaf: first primitive */
    int32_t count; /* 0 for interior nodes */
} bin_node;

/* a primitive as the builder moves it: its box (its index in the fourth lane of lo), so that
 * each node's passes read its primitives in order from one array of 32-byte records; with SSE a
 * box grows by two instructions.  Its centroid is (lo + hi) / 2, computed where it is needed
 * (the same float operations as a stored one); a primitive with an empty box (lo +inf, hi
 * -inf: it can never be hit) has a NaN centroid, which the growing minimum and maximum skip and
 * which falls in bin 0. */
typedef struct {
    _Alignas(16) float lo[4]; /* lo[3]: the primitive's index, its bits */
    float hi[4];              /* hi[3]: 0 */
} prim;

static inline int32_t prim_id(const prim *p) {
    int32_t id;
    memcpy(&id, &p->lo[3], sizeof id);
    return id;
}

#if defined(TR_BVH_SSE) && !defined(TR_BVH_SCALAR)
typedef __m128 v4f;
typedef struct {
    __m128 lo, hi;
} box4;
static inline void box4_empty(box4 *b) {
    b->lo = _mm_set1_ps(HUGE_VALF);
    b->hi = _mm_set1_ps(-HUGE_VALF);
}
/* min(x, acc): where x is NaN, acc (the SSE minimum returns its second operand) */
static inline void box4_grow_v(box4 *b, __m128 lo, __m128 hi) {
    b->lo = _mm_min_ps(lo, b->lo);
    b->hi = _mm_max_ps(hi, b->hi);
}
static inline void box4_union(box4 *b, const box4 *o) { box4_grow_v(b, o->lo, o->hi); }
static inline void box4_get(const box4 *b, aabb *out) {
    _Alignas(16) float lo[4], hi[4];
    _mm_store_ps(lo, b->lo);
    _mm_store_ps(hi, b->hi);
    memcpy(out->bmin, lo, sizeof out->bmin);
    memcpy(out->bmax, hi, sizeof out->bmax);
}
static inline __m128 prim_lo(const prim *p) { return _mm_load_ps(p->lo); }
static inline __m128 prim_hi(const prim *p) { return _mm_load_ps(p->hi); }
/* the centroid, its fourth lane 0 (not the index's bits, a denormal) */
static inline __m128 prim_centroid(__m128 lo, __m128 hi) {
    const __m128 xyz = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
    return _mm_mul_ps(_mm_add_ps(_mm_and_ps(lo, xyz), hi), _mm_set1_ps(0.5f));
}
/* the bin on each axis of a centroid: (c - lo) k truncated, clamped to the bins (a NaN
 * truncates to INT_MIN: bin 0) */
static inline void bins_of(__m128 c, __m128 lo, __m128 k, int out[4]) {
    _Alignas(16) int32_t b[4];
    _mm_store_si128((__m128i *)b, _mm_cvttps_epi32(_mm_mul_ps(_mm_sub_ps(c, lo), k)));
    for (int a = 0; a < 3; ++a) out[a] = b[a] < 0 ? 0 : (b[a] >= TR_BINS ? TR_BINS - 1 : b[a]);
}
#else
typedef struct {
    float lo[4], hi[4];
} box4;
typedef struct {
    float v[4];
} vec4f;
typedef vec4f v4f;
static inline void box4_empty(box4 *b) {
    for (int i = 0; i < 4; ++i) {
        b->lo[i] = HUGE_VALF;
        b->hi[i] = -HUGE_VALF;
    }
}
static inline void box4_grow_v(box4 *b, vec4f lo, vec4f hi) {
    for (int i = 0; i < 4; ++i) {
        b->lo[i] = lo.v[i] < b->lo[i] ? lo.v[i] : b->lo[i];
        b->hi[i] = hi.v[i] > b->hi[i] ? hi.v[i] : b->hi[i];
    }
}
static inline void box4_union(box4 *b, const box4 *o) {
    vec4f lo, hi;
    memcpy(lo.v, o->lo, sizeof lo.v);
    memcpy(hi.v, o->hi, sizeof hi.v);
    box4_grow_v(b, lo, hi);
}
static inline void box4_get(const box4 *b, aabb *out) {
    memcpy(out->bmin, b->lo, sizeof out->bmin);
    memcpy(out->bmax, b->hi, sizeof out->bmax);
}
static inline vec4f prim_lo(const prim *p) {
    vec4f v = {{p->lo[0], p->lo[1], p->lo[2], 0.0f}};
    return v;
}
static inline vec4f prim_hi(const prim *p) {
    vec4f v;
    memcpy(v.v, p->hi, sizeof v.v);
    return v;
}
static inline vec4f prim_centroid(vec4f lo, vec4f hi) {
    vec4f c;
    for (int i = 0; i < 4; ++i) c.v[i] = 0.5f * (lo.v[i] + hi.v[i]);
    return c;
}
#endif

typedef struct {
    prim *prims;
    bin_node *nodes;
    int max_leaf;
    int idle;        /* cores without work: a subtree may take one for a thread of its own */
} build_ctx;

static void make_leaf(build_ctx *c, int32_t node, int64_t begin, int64_t end, const aabb *b) {
    bin_node *n = &c->nodes[node];
    memcpy(n->bmin, b->bmin, sizeof n->bmin);
    memcpy(n->bmax, b->bmax, sizeof n->bmax);
    n->first = (int32_t)begin;
    n->count = (int32_t)(end - begin);
}

/* the bounds of prims [begin, end) and of their centroids */
static void prim_bounds(const prim *p, int64_t begin, int64_t end, box4 *bounds, box4 *cbounds) {
    box4_empty(bounds);
    box4_empty(cbounds);
    for (int64_t i = begin; i < end; ++i) {
        v4f lo = prim_lo(&p[i]), hi = prim_hi(&p[i]), c = prim_centroid(lo, hi);
        box4_grow_v(bounds, lo, hi);
        box4_grow_v(cbounds, c, c);
    }
}

/* Node `node` over prims [begin, end), whose box and centroids' box the caller has: one pass
 * bins the primitives on all three axes (their boxes and their centroids' boxes per bin), the
 * SAH sweep picks the split, one pass partitions; the children's two boxes are their bins'
 * unions (min and max are exact, so they equal a pass over the children's primitives).
 * The node's descendants take the indices from `next` on: a subtree over m primitives has at
 * most 2 m - 1 nodes, so the left child's descendants take [next + 2, next + 2 m_left) and the
 * right child's follow, and the numbering is the same whichever thread builds which subtree.
 * Returns the number of interior nodes made. */
static int64_t build_node(build_ctx *c, int32_t node, int64_t begin, int64_t end, int depth, const box4 *bounds4,
                          const box4 *cbounds4, int32_t next);

#if defined(__unix__) || defined(__APPLE__)
#include <pthread.h>
#include <unistd.h>
#define TR_BVH_THREADS 1
typedef struct {
    build_ctx *c;
    int32_t node, next;
    int64_t begin, end, interior;
    int depth;
    box4 bounds, cbounds;
} subtree_job;

static void *subtree_thread(void *arg) {
    subtree_job *j = arg;
    j->interior = build_node(j->c, j->node, j->begin, j->end, j->depth, &j->bounds, &j->cbounds, j->next);
    __atomic_add_fetch(&j->c->idle, 1, __ATOMIC_RELAXED); /* its core is free again */
    return NULL;
}
#endif

/* a subtree of fewer primitives is not worth a thread */
#define TR_BVH_THREAD_MIN 16384

static int64_t build_node(build_ctx *c, int32_t node, int64_t begin, int64_t end, int depth, const box4 *bounds4,
                          const box4 *cbounds4, int32_t next) {
    int64_t n = end - begin;
    aabb bounds, cbounds;
    box4_get(bounds4, &bounds);
    box4_get(cbounds4, &cbounds);
    if (n <= 1 || depth >= TR_MAX_DEPTH) {
        make_leaf(c, node, begin, end, &bounds);
        return 0;
    }
    prim *P = c->prims;
    _Alignas(16) float lo[4] = {0, 0, 0, 0}, k[4] = {0, 0, 0, 0};
    int live[3];
    for (int axis = 0; axis < 3; ++axis) {
        lo[axis] = cbounds.bmin[axis];
        float hi = cbounds.bmax[axis];
        live[axis] = hi > lo[axis];
        k[axis] = live[axis] ? (float)(TR_BINS * (1.0 - 1e-6) / ((double)hi - lo[axis])) : 0.0f;
    }
    box4 bin_box[3][TR_BINS], bin_cbox[3][TR_BINS];
    int64_t bin_count[3][TR_BINS];
    for (int axis = 0; axis < 3; ++axis)
        for (int b = 0; b < TR_BINS; ++b) {
            box4_empty(&bin_box[axis][b]);
            box4_empty(&bin_cbox[axis][b]);
            bin_count[axis][b] = 0;
        }
#if defined(TR_BVH_SSE) && !defined(TR_BVH_SCALAR)
    __m128 lo4 = _mm_load_ps(lo), k4 = _mm_load_ps(k);
#define TR_BINS_OF(c4, out) bins_of(c4, lo4, k4, out)
#else
#define TR_BINS_OF(c4, out)                                                                  \
    for (int a_ = 0; a_ < 3; ++a_) {                                                         \
        float t_ = ((c4).v[a_] - lo[a_]) * k[a_];                                            \
        (out)[a_] = t_ >= 0.0f ? (t_ < TR_BINS ? (int)t_ : TR_BINS - 1) : 0;                  \
    }
#endif
    for (int64_t i = begin; i < end; ++i) {
        const prim *p = &P[i];
        int b[4];
        v4f plo = prim_lo(p), phi = prim_hi(p), pc = prim_centroid(plo, phi);
        TR_BINS_OF(pc, b);
        for (int axis = 0; axis < 3; ++axis) {
            bin_count[axis][b[axis]]++;
            box4_grow_v(&bin_box[axis][b[axis]], plo, phi);
            box4_grow_v(&bin_cbox[axis][b[axis]], pc, pc);
        }
    }

    /* the binned SAH on each axis: sweep from the right, then from the left */
    double best_cost = TR_INF;
    int best_axis = -1, best_split = 0;
    for (int axis = 0; axis < 3; ++axis) {
        if (!live[axis]) continue;
        double right_area[TR_BINS];
        int64_t right_count[TR_BINS];
        box4 acc;
        aabb a;
        box4_empty(&acc);
        int64_t cnt = 0;
        /* an empty bin changes neither side: it repeats the last area, and its split the one
         * before it (an equal cost, which never beats it), so neither is computed */
        for (int b = TR_BINS - 1; b > 0; --b) {
            right_count[b] = cnt += bin_count[axis][b];
            if (bin_count[axis][b] == 0) {
                right_area[b] = b == TR_BINS - 1 ? 0.0 : right_area[b + 1];
                continue;
            }
            box4_union(&acc, &bin_box[axis][b]);
            box4_get(&acc, &a);
            right_area[b] = aabb_area(&a);
        }
        box4_empty(&acc);
        cnt = 0;
        for (int b = 0; b < TR_BINS - 1; ++b) {
            if (bin_count[axis][b] == 0) continue;
            box4_union(&acc, &bin_box[axis][b]);
            cnt += bin_count[axis][b];
            if (right_count[b + 1] == 0) continue;
            box4_get(&acc, &a);
            double cost = aabb_area(&a) * cnt + right_area[b + 1] * right_count[b + 1];
            if (cost < best_cost) {
                best_cost = cost;
                best_axis = axis;
                best_split = b + 1;
            }
        }
    }

    /* SAH of the leaf in the same units: intersect all n primitives. */
    double leaf_cost = aabb_area(&bounds) * (double)n;
    double travel = aabb_area(&bounds) * 1.0; /* a wide node's visit costs about one primitive test */
    int64_t mid = begin;
    box4 lb, lc, rb, rc;
    int by_count = best_axis < 0; /* all centroids coincide: split by count unless small enough */
    if (by_count) {
        if (n <= c->max_leaf) {
            make_leaf(c, node, begin, end, &bounds);
            return 0;
        }
    } else {
        if (n <= c->max_leaf && leaf_cost <= best_cost + travel) {
            make_leaf(c, node, begin, end, &bounds);
            return 0;
        }
        int a = best_axis;
        int64_t i = begin, j = end - 1;
        while (i <= j) {
            int b[4];
            TR_BINS_OF(prim_centroid(prim_lo(&P[i]), prim_hi(&P[i])), b);
            if (b[a] < best_split) {
                ++i;
            } else {
                prim t = P[i];
                P[i] = P[j];
                P[j] = t;
                --j;
            }
        }
        mid = i;
        by_count = mid == begin || mid == end; /* cannot happen (both sides counted), but be safe */
        if (!by_count) {
            box4_empty(&lb);
            box4_empty(&lc);
            box4_empty(&rb);
            box4_empty(&rc);
            for (int b = 0; b < TR_BINS; ++b) {
                box4_union(b < best_split ? &lb : &rb, &bin_box[a][b]);
                box4_union(b < best_split ? &lc : &rc, &bin_cbox[a][b]);
            }
        }
    }
#undef TR_BINS_OF
    if (by_count) {
        mid = begin + n / 2;
        prim_bounds(P, begin, mid, &lb, &lc);
        prim_bounds(P, mid, end, &rb, &rc);
    }

    int32_t left = next;
    bin_node *nd = &c->nodes[node];
    memcpy(nd->bmin, bounds.bmin, sizeof nd->bmin);
    memcpy(nd->bmax, bounds.bmax, sizeof nd->bmax);
    nd->first = left;
    nd->count = 0;
    int32_t next_left = next + 2, next_right = next + 2 * (int32_t)(mid - begin);
#ifdef TR_BVH_THREADS
    /* the right child on a thread of its own where a core is idle (the decrement takes it) */
    int take = 0;
    if (end - mid >= TR_BVH_THREAD_MIN && mid - begin >= TR_BVH_THREAD_MIN && __atomic_load_n(&c->idle, __ATOMIC_RELAXED) > 0) {
        take = __atomic_sub_fetch(&c->idle, 1, __ATOMIC_RELAXED) >= 0;
        if (!take) __atomic_add_fetch(&c->idle, 1, __ATOMIC_RELAXED); /* another took the last one */
    }
    if (take) {
        subtree_job j = {c, left + 1, next_right, mid, end, 0, depth + 1, rb, rc};
        pthread_t t;
        if (pthread_create(&t, NULL, subtree_thread, &j) == 0) {
            int64_t inner = build_node(c, left, begin, mid, depth + 1, &lb, &lc, next_left);
            __atomic_add_fetch(&c->idle, 1, __ATOMIC_RELAXED); /* waiting, this core is idle */
            pthread_join(t, NULL);
            __atomic_sub_fetch(&c->idle, 1, __ATOMIC_RELAXED);
            return 1 + inner + j.interior;
        }
        __atomic_add_fetch(&c->idle, 1, __ATOMIC_RELAXED);
    }
#endif
    return 1 + build_node(c, left, begin, mid, depth + 1, &lb, &lc, next_left) +
           build_node(c, left + 1, mid, end, depth + 1, &rb, &rc, next_right);
}

/* Slot k of a wide node: the binary node b's box (NULL: the empty box). */
static void set_slot(tr_bvh_node *w, int k, const bin_node *b, int32_t child, int32_t count) {
    for (int a = 0; a < 3; ++a) {
        w->lo[a][k] = b ? b->bmin[a] : HUGE_VALF;
        w->hi[a][k] = b ? b->bmax[a] : -HUGE_VALF;
    }
    w->child[k] = child;
    w->count[k] = count;
}

/* Collapse the binary interior node src into a wide node: open the child of
 * largest surface area until TR_BVH_WIDTH are held (or only leaves are left), then
 * collapse each interior child in turn.  Returns the wide node's index. */
static int32_t collapse(const bin_node *b, int32_t src, tr_bvh_node *out, int32_t *n_out) {
    int32_t me = (*n_out)++;
    int32_t kids[TR_BVH_WIDTH] = {b[src].first, b[src].first + 1};
    int nk = 2;
    while (nk < TR_BVH_WIDTH) {
        int best = -1;
        double best_area = -1.0;
        for (int i = 0; i < nk; ++i) {
            const bin_node *k = &b[kids[i]];
            if (k->count > 0) continue;
            aabb box;
            memcpy(box.bmin, k->bmin, sizeof box.bmin);
            memcpy(box.bmax, k->bmax, sizeof box.bmax);
            double a = aabb_area(&box);
            if (a > best_area) {
                best_area = a;
                best = i;
            }
        }
        if (best < 0) break;
        int32_t open = kids[best];
        kids[best] = b[open].first;
        kids[nk++] = b[open].first + 1;
    }
    for (int k = 0; k < TR_BVH_WIDTH; ++k) {
        if (k >= nk) {
            set_slot(&out[me], k, NULL, -1, 0);
            continue;
        }
        const bin_node *kn = &b[kids[k]];
        if (kn->count > 0) {
            set_slot(&out[me], k, kn, kn->first, kn->count);
        } else {
            int32_t child = collapse(b, kids[k], out, n_out);
            set_slot(&out[me], k, kn, child, 0);
        }
    }
    return me;
}

tr_status tr_bvh_build(tr_bvh *bvh, const float *boxes, int64_t n, int max_leaf) {
    memset(bvh, 0, sizeof *bvh);
    if (n < 0 || n > INT32_MAX / 2) return TR_ERR_INVALID;
    int64_t cap = n > 0 ? 2 * n : 1;
    build_ctx c;
    c.prims = tr_alloc_large(sizeof(prim) * (size_t)(n > 0 ? n : 1));   /* 16-byte aligned */
    int32_t *order = malloc(sizeof(int32_t) * (size_t)(n > 0 ? n : 1));
    c.nodes = malloc(sizeof(bin_node) * (size_t)cap);
    if (!c.prims || !order || !c.nodes) {
        tr_free_large(c.prims);
        free(order);
        free(c.nodes);
        return TR_ERR_NOMEM;
    }
    for (int64_t i = 0; i < n; ++i) {
        const float *b = boxes + 6 * i;
        prim *p = &c.prims[i];
        int ok = 1;
        for (int k = 0; k < 6; ++k) ok &= isfinite(b[k]) != 0;
        for (int k = 0; k < 3; ++k) ok &= b[k] <= b[k + 3];
        for (int k = 0; k < 3; ++k) {
            /* a primitive with a non-finite box can never be hit: empty box */
            p->lo[k] = ok ? b[k] : HUGE_VALF;
            p->hi[k] = ok ? b[k + 3] : -HUGE_VALF;
        }
        int32_t id = (int32_t)i;
        memcpy(&p->lo[3], &id, sizeof id);
        p->hi[3] = 0.0f;
    }
    c.max_leaf = max_leaf < 1 ? 1 : max_leaf;
    c.idle = 0;
#ifdef TR_BVH_THREADS
    {
        long cores = sysconf(_SC_NPROCESSORS_ONLN);
        c.idle = cores > 1 ? (int)(cores < 64 ? cores - 1 : 63) : 0;
    }
#endif
    box4 bounds, cbounds;
    prim_bounds(c.prims, 0, n, &bounds, &cbounds);
    int64_t interior = build_node(&c, 0, 0, n, 0, &bounds, &cbounds, 1);
    for (int64_t i = 0; i < n; ++i) order[i] = prim_id(&c.prims[i]);
    tr_free_large(c.prims);
    for (int i = 0; i < 3; ++i) {
        bvh->lo[i] = c.nodes[0].bmin[i];
        bvh->hi[i] = c.nodes[0].bmax[i];
    }
    bvh->order = order;
    bvh->n_prims = n;
    if (n > 0) {
        /* at most one wide node per binary interior node (and one for a leaf root) */
        bvh->nodes = tr_alloc_large(sizeof(tr_bvh_node) * (size_t)(interior + 1));
        if (!bvh->nodes) {
            free(c.nodes);
            tr_bvh_free(bvh);
            return TR_ERR_NOMEM;
        }
        if (c.nodes[0].count > 0 || interior == 0) {
            tr_bvh_node *root = &bvh->nodes[0];
            set_slot(root, 0, &c.nodes[0], c.nodes[0].first, c.nodes[0].count);
            for (int k = 1; k < TR_BVH_WIDTH; ++k) set_slot(root, k, NULL, -1, 0);
            bvh->n_nodes = 1;
        } else {
            collapse(c.nodes, 0, bvh->nodes, &bvh->n_nodes);
        }
        tr_bvh_node *shrunk = tr_alloc_large(sizeof(tr_bvh_node) * (size_t)bvh->n_nodes);
        if (shrunk) { /* else keep the larger block */
            memcpy(shrunk, bvh->nodes, sizeof(tr_bvh_node) * (size_t)bvh->n_nodes);
            tr_free_large(bvh->nodes);
            bvh->nodes = shrunk;
        }
    }
    free(c.nodes);
    return TR_OK;
}

void tr_bvh_free(tr_bvh *bvh) {
    tr_free_large(bvh->nodes);
    free(bvh->order);
    memset(bvh, 0, sizeof *bvh);
}

int64_t tr_bvh_bytes(const tr_bvh *bvh) {
    return (int64_t)bvh->n_nodes * (int64_t)sizeof(tr_bvh_node) + (bvh->order ? bvh->n_prims * 4 : 0);
}
