/* shape.h: the one interface every shape kind implements, and the scene-level queries.
 *
 * A shape kind (tr_shape_kind) provides
 *   intersect: closest t in (ray.tmin, ray.tmax), filling hit->t, hit->prim and
 *              the barycentrics; returns 1 on a hit (and the caller shrinks tmax)
 *   surface:   for the one closest hit, the point, normals, uv and error bound
 *   bounds:    the world-space box, returning 1; 0 (or no bounds at all) for an
 *              unbounded shape, which the scene tests one by one
 * A shape may depend on the ray's origin (the facing disk turns to it).
 * Each kind lives in its own file in shapes/ and is registered by one line in shape.c's
 * table (indexed by tr_object.type); adding a kind (height fields, implicit surfaces)
 * leaves the integrators untouched.
 */
#ifndef TR_SHAPE_H
#define TR_SHAPE_H

#include "alloc.h"
#include "scene.h"

typedef struct tr_shape_kind {
    const char *name; /* the scene format's name for it */
    int (*intersect)(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit, int any_hit);
    void (*surface)(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit);
    int (*bounds)(const tr_scene *s, const tr_object *obj, float bounds[6]); /* NULL or 0: unbounded */
    /* As an area emitter (all three NULL: the shape cannot emit, and the binding refuses its radiance):
     *   emitter_commit: e->area, the world-space area (a mesh: also e->n and e->cdf, its triangles'
     *                   cumulative area)
     *   emitter_point:  a point uniform in area for (u0, u1, u2), its outward normal and uv, for
     *                   the point ref it lights (only a shape that turns to it reads ref)
     *   emitter_bound:  where it sends light from and to, for the light choice: given b with the
     *                   sphere around the object's box and kind TR_LB_OMNI, a tighter sphere (b->c,
     *                   b->r) and, for a one-sided planar emitter, TR_LB_PLANE with b->axis and
     *                   b->plane_d (NULL: the box's sphere, omnidirectional) */
    tr_status (*emitter_commit)(const tr_scene *s, const tr_object *obj, tr_area_emitter *e);
    void (*emitter_point)(const tr_scene *s, const tr_area_emitter *e, vec3 ref, double u0, double u1, double u2,
                          vec3 *p, vec3 *n, double *tu, double *tv);
    void (*emitter_bound)(const tr_scene *s, const tr_area_emitter *e, tr_light_bound *b);
} tr_shape_kind;

/* the kind of an object's shape, NULL for a type no kind registers (the binding refuses those) */
const tr_shape_kind *tr_shape_kind_of(const tr_object *obj);

/* the kinds, each in its own file */
extern const tr_shape_kind tr_plane_shape;       /* shapes/plane.c */
extern const tr_shape_kind tr_sphere_shape;      /* shapes/sphere.c */
extern const tr_shape_kind tr_mesh_shape;        /* shapes/mesh.c */
extern const tr_shape_kind tr_sdf_shape;         /* shapes/implicit.c (sdf.c marches it) */
extern const tr_shape_kind tr_heightfield_shape; /* shapes/implicit.c (heightfield.c marches it) */
extern const tr_shape_kind tr_disk_shape;        /* shapes/quadric.c */
extern const tr_shape_kind tr_cylinder_shape;    /* shapes/quadric.c */
extern const tr_shape_kind tr_facing_disk_shape; /* shapes/facing_disk.c */


void tr_sphere_uv(const tr_object *obj, tr_hit *hit); /* uv, dp/du, dp/dv from hit->ng */
/* the box of the ball (center, radius), rounded outward (sphere.c; the facing disk's too) */
void tr_sphere_bounds(const tr_object *obj, float bounds[6]);
/* the world box of the object-space box [lo, hi] placed by obj->to_world: its eight corners'
 * bounds rounded to float and then `ulps` float steps outward (shape.c) */
void tr_placed_box_bounds(const tr_object *obj, const double lo[3], const double hi[3], int ulps, float bounds[6]);

/* Möller–Trumbore and the watertight test (shapes/triangle.h, inline). */
#include "shapes/triangle.h"

tr_status tr_mesh_commit(tr_mesh *mesh);
/* the mesh's box (mesh->bvh.lo, hi: what tr_mesh_commit's BVH would give), before it */
void tr_mesh_bounds_commit(tr_mesh *mesh);
/* a mesh no object walks on its own (each user is in the world mesh): no BVH, its faces in
 * their order (face_ids the identity) */
tr_status tr_mesh_commit_unindexed(tr_mesh *mesh);
/* The batch queries (tr_intersect_many) walk up to TR_BATCH rays side by side. */
#define TR_BATCH 64
/* tr_mesh_intersect for each of n <= TR_BATCH rays: found[i], and hits[i] as the single query fills it. */
void tr_mesh_intersect_many(const tr_mesh *mesh, const tr_object *obj, const tr_ray *rays, tr_hit *hits, int *found,
                            int n, int any_hit);

/* A flattened mesh object's vertex v in the world: to_world in double, rounded
 * to float (returned promoted, exactly).  The world mesh's build, tr_mesh_surface
 * and emitter sampling all call this, so all see the same bits; the build stores
 * them in m->world, so the hits and the emitter samples read them back. */
static inline vec3 tr_world_vertex(const tr_mesh *m, const tr_object *obj, uint32_t v) {
    if (m->world) { /* computed once by the world mesh's build, below */
        const float *w = m->world + 3 * (int64_t)v;
        return v3(w[0], w[1], w[2]);
    }
    const float *p = m->positions + 3 * (int64_t)v;
    vec3 w = xf_point(&obj->to_world, v3(p[0], p[1], p[2]));
    return v3((float)w.x, (float)w.y, (float)w.z);
}

/* A mesh emitter's triangle f in the world (mesh.c): for a flattened object the world mesh's rounded
 * vertices, so sampled points and areas are on the triangles rays hit. */
void tr_mesh_emitter_triangle(const tr_scene *s, const tr_object *obj, int64_t f, vec3 *a, vec3 *b, vec3 *c);

/* The world mesh (world_mesh.c; scene.h says what it holds). */
tr_status tr_world_mesh_build(tr_scene *s);
void tr_world_mesh_free(tr_world_mesh *w);
int64_t tr_world_mesh_bytes(const tr_world_mesh *w);
int tr_world_mesh_intersect(const tr_world_mesh *w, const tr_object *objects, tr_ray *ray, tr_hit *hit, int any_hit);
/* tr_world_mesh_intersect for each of n <= TR_BATCH rays (each ray's tmax lowered to its hit). */
void tr_world_mesh_intersect_many(const tr_world_mesh *w, const tr_object *objects, tr_ray *rays, tr_hit *hits,
                                  int *found, int n, int any_hit);

/* Ray-marched shapes (implicit.c): SDFs and height fields placed by a transform. */

/* Mitsuba's disk and cylinder (quadric.c), placed by a transform. */

/* Scene queries (shape.c). */
int tr_intersect(const tr_scene *s, tr_ray *ray, tr_hit *hit);  /* closest hit, surface filled */
/* The uv and dp/du, dp/dv of a closest hit whose object skipped them (obj->uv == 0): the batch
 * query API returns uv for every hit. */
void tr_hit_uv(const tr_scene *s, tr_hit *hit);
/* The closest hit a camera ray sees: objects hidden from the camera are passed through (up
 * to TR_CAMERA_PASSES of them; then a miss); hit->t is measured from ray's own origin. */
#define TR_CAMERA_PASSES 16
int tr_intersect_camera(const tr_scene *s, tr_ray *ray, tr_hit *hit);
/* Continue a ray on the far side of the light it hit (lights are transparent); integrators
 * allow TR_LIGHT_PASSES of these per path. */
#define TR_LIGHT_PASSES 64
void tr_pass_through(tr_ray *ray, const tr_hit *hit);
int tr_occluded(const tr_scene *s, const tr_ray *ray);          /* any hit in (tmin, tmax) */
/* tr_intersect and tr_occluded for n rays (any n), the same answers bit for bit: the rays'
 * walks through each mesh BVH are interleaved (bvh_traverse.h), which hides the memory
 * latency one walk waits on, except in runs of TR_BATCH rays from one origin (coherent:
 * their nodes stay in cache), which walk one at a time.  found[i] / occluded[i] per ray;
 * rays[i].tmax is lowered. */
void tr_intersect_many(const tr_scene *s, tr_ray *rays, tr_hit *hits, int *found, int64_t n);
void tr_occluded_many(const tr_scene *s, const tr_ray *rays, uint8_t *occluded, int64_t n);

#endif
