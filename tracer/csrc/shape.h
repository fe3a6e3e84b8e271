/* shape.h: the verbs every shape kind implements, and the scene-level queries.
 *
 * A shape kind provides
 *   intersect: closest t in (ray.tmin, ray.tmax), filling hit->t, hit->prim and
 *              the barycentrics; returns 1 on a hit (and the caller shrinks tmax)
 *   surface:   for the one closest hit, the point, normals and uv
 *   bounds:    world-space box (planes are unbounded)
 * Dispatch is a switch over tr_shape_type in shape.c (a closed set the compiler
 * can inline); adding a kind (height fields, implicit surfaces) adds a case
 * there and a file in shapes/, and leaves the integrators untouched.
 */
#ifndef TR_SHAPE_H
#define TR_SHAPE_H

#include "scene.h"

int tr_plane_intersect(const tr_object *obj, const tr_ray *ray, tr_hit *hit);
void tr_plane_surface(const tr_object *obj, const tr_ray *ray, tr_hit *hit);

int tr_sphere_intersect(const tr_object *obj, const tr_ray *ray, tr_hit *hit);
void tr_sphere_surface(const tr_object *obj, const tr_ray *ray, tr_hit *hit);
void tr_sphere_bounds(const tr_object *obj, float bounds[6]);

/* Möller–Trumbore and the watertight test (shapes/triangle.h, inline). */
#include "shapes/triangle.h"

tr_status tr_mesh_commit(tr_mesh *mesh);
int tr_mesh_intersect(const tr_mesh *mesh, const tr_object *obj, const tr_ray *ray, tr_hit *hit,
                      int any_hit);
void tr_mesh_surface(const tr_mesh *mesh, const tr_object *obj, const tr_ray *ray, tr_hit *hit);
void tr_mesh_bounds(const tr_mesh *mesh, const tr_object *obj, float bounds[6]);

/* Ray-marched shapes (implicit.c): SDFs and height fields placed by a transform. */
int tr_implicit_intersect(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit);
void tr_implicit_surface(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit);
/* 1 if bounded (bounds filled), 0 if unbounded */
int tr_implicit_bounds(const tr_scene *s, const tr_object *obj, float bounds[6]);

/* Mitsuba's disk and cylinder (quadric.c), placed by a transform. */
int tr_quadric_intersect(const tr_object *obj, const tr_ray *ray, tr_hit *hit);
void tr_quadric_surface(const tr_object *obj, const tr_ray *ray, tr_hit *hit);
void tr_quadric_bounds(const tr_object *obj, float bounds[6]);

/* Scene queries (shape.c). */
int tr_intersect(const tr_scene *s, tr_ray *ray, tr_hit *hit);  /* closest hit, surface filled */
int tr_occluded(const tr_scene *s, const tr_ray *ray);          /* any hit in (tmin, tmax) */

#endif
