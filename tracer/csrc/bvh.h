/* bvh.h: bounding volume hierarchy, built by binned SAH.
 *
 * One builder serves both levels: triangles inside a mesh and objects in the
 * scene.  It takes per-primitive boxes and returns nodes plus the primitive
 * order (leaves refer to contiguous ranges of that order).
 */
#ifndef TR_BVH_H
#define TR_BVH_H

#include "core.h"

typedef struct {
    float bmin[3], bmax[3];
    int32_t first; /* interior: index of the left child (right = first + 1); leaf: first primitive */
    int32_t count; /* 0 for interior nodes */
} tr_bvh_node;

typedef struct {
    tr_bvh_node *nodes;
    int32_t n_nodes;
    int32_t *order; /* order[i] = original primitive index of the i-th leaf slot */
    int64_t n_prims;
} tr_bvh;

/* boxes: 6 floats per primitive (min xyz, max xyz).  Degenerate (empty or
 * non-finite) boxes are kept but never hit. */
tr_status tr_bvh_build(tr_bvh *bvh, const float *boxes, int64_t n, int max_leaf);
void tr_bvh_free(tr_bvh *bvh);

/* Slab test of one node against a ray with precomputed inverse direction. */
typedef struct {
    double o[3], inv_d[3];
    int neg[3];
} tr_ray_slab;

static inline tr_ray_slab tr_ray_slab_make(const tr_ray *r) {
    tr_ray_slab s;
    double d[3] = {r->d.x, r->d.y, r->d.z};
    s.o[0] = r->o.x;
    s.o[1] = r->o.y;
    s.o[2] = r->o.z;
    for (int i = 0; i < 3; ++i) {
        /* 1/0 = inf makes the slab span everything or nothing; fmin/fmax below
         * drop the NaN of 0*inf when the origin lies on a slab plane. */
        s.inv_d[i] = 1.0 / d[i];
        s.neg[i] = s.inv_d[i] < 0.0;
    }
    return s;
}

/* Returns the entry distance, or +inf if the box is missed within [tmin, tmax]. */
static inline double tr_box_hit(const float *bmin, const float *bmax, const tr_ray_slab *s,
                                double tmin, double tmax) {
    for (int i = 0; i < 3; ++i) {
        double lo = s->neg[i] ? bmax[i] : bmin[i];
        double hi = s->neg[i] ? bmin[i] : bmax[i];
        double t0 = (lo - s->o[i]) * s->inv_d[i];
        double t1 = (hi - s->o[i]) * s->inv_d[i];
        /* a NaN (origin on the plane, direction 0) must not shrink the interval */
        if (t0 == t0) tmin = fmax(tmin, t0);
        if (t1 == t1) tmax = fmin(tmax, t1 + fabs(t1) * 1e-15); /* conservative far plane */
        if (tmin > tmax) return TR_INF;
    }
    return tmin;
}

#endif
