/* plane.c: the infinite plane n.P + D = 0 (the lecture's ray-plane intersection).
 *
 * Substituting P(t) = o + t d gives t = -(D + o.n) / (d.n).  Rays parallel to
 * the plane (d.n = 0) never hit it, even when they lie in it.  The normal is
 * the constant n; the plane is two-sided for intersection.
 */
#include "../shape.h"

static int tr_plane_intersect(const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    double denom = v3_dot(ray->d, obj->normal);
    if (denom == 0.0) return 0;
    double t = -(obj->d + v3_dot(ray->o, obj->normal)) / denom;
    if (!(t > ray->tmin && t < ray->tmax)) return 0; /* also rejects NaN */
    hit->t = t;
    hit->prim = -1;
    hit->bu = hit->bv = 0.0;
    hit->dpdu = hit->dpdv = v3(0, 0, 0);
    return 1;
}

static void tr_plane_surface(const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    vec3 p = v3_madd(ray->o, ray->d, hit->t);
    /* project back onto the plane: removes the rounding of o + t d */
    p = v3_madd(p, obj->normal, -(v3_dot(p, obj->normal) + obj->d));
    hit->p = p;
    hit->err = 1e-15 * (fabs(obj->d) + v3_max_abs(p));
    hit->ng = hit->ns = obj->normal;
    vec3 q = v3_madd(p, obj->normal, obj->d); /* relative to the plane's origin -D n */
    hit->u = v3_dot(q, obj->tangent);
    hit->v = v3_dot(q, obj->bitangent);
}

static int plane_intersect(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h, int any_hit) {
    (void)s, (void)any_hit;
    return tr_plane_intersect(o, r, h);
}

static void plane_surface(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h) {
    (void)s;
    tr_plane_surface(o, r, h);
}

/* unbounded: no bounds, tested one by one */
const tr_shape_kind tr_plane_shape = {.name = "plane", .intersect = plane_intersect, .surface = plane_surface};
