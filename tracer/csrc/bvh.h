/* bvh.h: bounding volume hierarchy, built by binned SAH.
 *
 * One builder serves both levels: triangles inside a mesh and objects in the
 * scene.  It takes per-primitive boxes and returns nodes plus the primitive
 * order (leaves refer to contiguous ranges of that order).
 */
#ifndef TR_BVH_H
#define TR_BVH_H

#include "core.h"

/* An eight-wide node: the boxes of up to eight children side by side (structure
 * of arrays, lo[axis][child]) so one SIMD instruction slabs four of them (SSE;
 * two independent halves, which the core overlaps).  256 bytes, four cache
 * lines.  Eight-wide against four-wide (measured, one thread): primary rays on
 * a 1M-triangle mesh 1.10x, random 1.03x, diffuse 1.04x, the Cornell box render
 * 1.08x, the knot 1.05x; hits and images the same bits (the near-first order
 * finds the same closest hit), memory 61 -> 78 bytes a triangle (emptier nodes
 * near the leaves).  An empty slot has the empty box (lo = +inf, hi = -inf),
 * which every ray misses.  TR_BVH_WIDTH must be a multiple of four. */
#ifndef TR_BVH_WIDTH
#define TR_BVH_WIDTH 8
#endif
#if TR_BVH_WIDTH % 4 != 0
#error "TR_BVH_WIDTH must be a multiple of four (the slab test takes four children per instruction)"
#endif
typedef struct {
    float lo[3][TR_BVH_WIDTH], hi[3][TR_BVH_WIDTH];
    int32_t child[TR_BVH_WIDTH]; /* interior child: node index; leaf child: first primitive */
    int32_t count[TR_BVH_WIDTH]; /* 0: interior child; > 0: a leaf of that many primitives */
} tr_bvh_node;

typedef struct {
    tr_bvh_node *nodes; /* nodes[0] is the root (absent when there are no primitives) */
    int32_t n_nodes;
    int32_t *order; /* order[i] = original primitive index of the i-th leaf slot */
    int64_t n_prims;
    float lo[3], hi[3]; /* the bounds of every primitive (empty when none) */
} tr_bvh;

/* boxes: 6 floats per primitive (min xyz, max xyz).  Degenerate (empty or
 * non-finite) boxes are kept but never hit.  The binary SAH tree is built and
 * collapsed into the wide one (each node adopts the grandchildren of its
 * largest children until it holds TR_BVH_WIDTH). */
tr_status tr_bvh_build(tr_bvh *bvh, const float *boxes, int64_t n, int max_leaf);
void tr_bvh_free(tr_bvh *bvh);
/* Bytes held by the nodes and the order. */
int64_t tr_bvh_bytes(const tr_bvh *bvh);

#include "bvh_traverse.h"

#endif
