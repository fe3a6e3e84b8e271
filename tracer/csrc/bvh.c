/* bvh.c: binned surface-area-heuristic BVH builder.
 *
 * At each node the primitive centroids are binned into TR_BINS slabs along
 * each axis; the split plane minimising
 *     SAH = A(left) * N(left) + A(right) * N(right)
 * (in units of the traversal cost) is taken if it beats a leaf.  Primitives
 * whose centroids coincide are split by count.  Wald 2007, "On fast
 * construction of SAH-based bounding volume hierarchies".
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

static void aabb_empty(aabb *b) {
    for (int i = 0; i < 3; ++i) {
        b->bmin[i] = HUGE_VALF;
        b->bmax[i] = -HUGE_VALF;
    }
}
/* plain comparisons, not fminf/fmaxf: the boxes are sanitised (no NaN), and
 * the libm calls cost a third of the build */
static void aabb_grow(aabb *b, const float *lo, const float *hi) {
    for (int i = 0; i < 3; ++i) {
        b->bmin[i] = lo[i] < b->bmin[i] ? lo[i] : b->bmin[i];
        b->bmax[i] = hi[i] > b->bmax[i] ? hi[i] : b->bmax[i];
    }
}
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

typedef struct {
    const float *boxes;  /* sanitised copy */
    float *centroids;    /* 3 per primitive */
    int32_t *order;
    bin_node *nodes;
    int32_t n_nodes;
    int max_leaf;
} build_ctx;

static void make_leaf(build_ctx *c, int32_t node, int64_t begin, int64_t end, const aabb *b) {
    bin_node *n = &c->nodes[node];
    memcpy(n->bmin, b->bmin, sizeof n->bmin);
    memcpy(n->bmax, b->bmax, sizeof n->bmax);
    n->first = (int32_t)begin;
    n->count = (int32_t)(end - begin);
}

static void build_node(build_ctx *c, int32_t node, int64_t begin, int64_t end, int depth) {
    aabb bounds, cbounds;
    aabb_empty(&bounds);
    aabb_empty(&cbounds);
    for (int64_t i = begin; i < end; ++i) {
        int32_t p = c->order[i];
        aabb_grow(&bounds, c->boxes + 6 * (int64_t)p, c->boxes + 6 * (int64_t)p + 3);
        aabb_grow(&cbounds, c->centroids + 3 * (int64_t)p, c->centroids + 3 * (int64_t)p);
    }
    int64_t n = end - begin;
    if (n <= 1 || depth >= TR_MAX_DEPTH) {
        make_leaf(c, node, begin, end, &bounds);
        return;
    }

    /* Evaluate binned SAH on all three axes. */
    double best_cost = TR_INF;
    int best_axis = -1, best_split = 0;
    for (int axis = 0; axis < 3; ++axis) {
        double lo = cbounds.bmin[axis], hi = cbounds.bmax[axis];
        if (!(hi > lo)) continue;
        double k = TR_BINS * (1.0 - 1e-6) / (hi - lo);
        aabb bin_box[TR_BINS];
        int64_t bin_count[TR_BINS] = {0};
        for (int b = 0; b < TR_BINS; ++b) aabb_empty(&bin_box[b]);
        for (int64_t i = begin; i < end; ++i) {
            int32_t p = c->order[i];
            int b = (int)((c->centroids[3 * (int64_t)p + axis] - lo) * k);
            b = b < 0 ? 0 : (b >= TR_BINS ? TR_BINS - 1 : b);
            bin_count[b]++;
            aabb_grow(&bin_box[b], c->boxes + 6 * (int64_t)p, c->boxes + 6 * (int64_t)p + 3);
        }
        /* sweep from the right, then from the left */
        double right_area[TR_BINS];
        int64_t right_count[TR_BINS];
        aabb acc;
        aabb_empty(&acc);
        int64_t cnt = 0;
        for (int b = TR_BINS - 1; b > 0; --b) {
            aabb_grow(&acc, bin_box[b].bmin, bin_box[b].bmax);
            cnt += bin_count[b];
            right_area[b] = aabb_area(&acc);
            right_count[b] = cnt;
        }
        aabb_empty(&acc);
        cnt = 0;
        for (int b = 0; b < TR_BINS - 1; ++b) {
            aabb_grow(&acc, bin_box[b].bmin, bin_box[b].bmax);
            cnt += bin_count[b];
            if (cnt == 0 || right_count[b + 1] == 0) continue;
            double cost = aabb_area(&acc) * cnt + right_area[b + 1] * right_count[b + 1];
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
    int64_t mid;
    if (best_axis < 0) {
        /* all centroids coincide: split by count unless small enough */
        if (n <= c->max_leaf) {
            make_leaf(c, node, begin, end, &bounds);
            return;
        }
        mid = begin + n / 2;
    } else {
        if (n <= c->max_leaf && leaf_cost <= best_cost + travel) {
            make_leaf(c, node, begin, end, &bounds);
            return;
        }
        double lo = cbounds.bmin[best_axis], hi = cbounds.bmax[best_axis];
        double k = TR_BINS * (1.0 - 1e-6) / (hi - lo);
        int64_t i = begin, j = end - 1;
        while (i <= j) {
            int32_t p = c->order[i];
            int b = (int)((c->centroids[3 * (int64_t)p + best_axis] - lo) * k);
            b = b < 0 ? 0 : (b >= TR_BINS ? TR_BINS - 1 : b);
            if (b < best_split) {
                ++i;
            } else {
                c->order[i] = c->order[j];
                c->order[j] = p;
                --j;
            }
        }
        mid = i;
        if (mid == begin || mid == end) mid = begin + n / 2; /* cannot happen, but be safe */
    }

    int32_t left = c->n_nodes;
    c->n_nodes += 2;
    bin_node *nd = &c->nodes[node];
    memcpy(nd->bmin, bounds.bmin, sizeof nd->bmin);
    memcpy(nd->bmax, bounds.bmax, sizeof nd->bmax);
    nd->first = left;
    nd->count = 0;
    build_node(c, left, begin, mid, depth + 1);
    build_node(c, left + 1, mid, end, depth + 1);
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
    float *clean = malloc(sizeof(float) * 6 * (size_t)(n > 0 ? n : 1));
    c.centroids = malloc(sizeof(float) * 3 * (size_t)(n > 0 ? n : 1));
    c.order = malloc(sizeof(int32_t) * (size_t)(n > 0 ? n : 1));
    c.nodes = malloc(sizeof(bin_node) * (size_t)cap);
    if (!clean || !c.centroids || !c.order || !c.nodes) {
        free(clean);
        free(c.centroids);
        free(c.order);
        free(c.nodes);
        return TR_ERR_NOMEM;
    }
    for (int64_t i = 0; i < n; ++i) {
        const float *b = boxes + 6 * i;
        int ok = 1;
        for (int k = 0; k < 6; ++k) ok &= isfinite(b[k]) != 0;
        for (int k = 0; k < 3; ++k) ok &= b[k] <= b[k + 3];
        for (int k = 0; k < 3; ++k) {
            /* a primitive with a non-finite box can never be hit: empty box */
            clean[6 * i + k] = ok ? b[k] : HUGE_VALF;
            clean[6 * i + k + 3] = ok ? b[k + 3] : -HUGE_VALF;
            c.centroids[3 * i + k] = ok ? 0.5f * (b[k] + b[k + 3]) : 0.0f;
        }
        c.order[i] = (int32_t)i;
    }
    c.boxes = clean;
    c.n_nodes = 1;
    c.max_leaf = max_leaf < 1 ? 1 : max_leaf;
    if (n == 0) {
        aabb e;
        aabb_empty(&e);
        make_leaf(&c, 0, 0, 0, &e);
    } else {
        build_node(&c, 0, 0, n, 0);
    }
    free(clean);
    free(c.centroids);
    for (int i = 0; i < 3; ++i) {
        bvh->lo[i] = c.nodes[0].bmin[i];
        bvh->hi[i] = c.nodes[0].bmax[i];
    }
    bvh->order = c.order;
    bvh->n_prims = n;
    if (n > 0) {
        /* at most one wide node per binary interior node (and one for a leaf root) */
        bvh->nodes = tr_alloc_large(sizeof(tr_bvh_node) * (size_t)c.n_nodes);
        if (!bvh->nodes) {
            free(c.nodes);
            tr_bvh_free(bvh);
            return TR_ERR_NOMEM;
        }
        if (c.nodes[0].count > 0 || c.n_nodes == 1) {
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
