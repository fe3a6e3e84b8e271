/* facing_disk.c: a disk that turns to face whoever looks at it: Cycles' point light with
 * Soft Falloff (intern/cycles/kernel/light/point.h, the light's disk "oriented towards the
 * shading point").
 *
 * The disk of radius r about c, seen from a point o, lies in the plane through c whose normal
 * is n = (o - c) / |o - c|: a ray from o meets it at t = ((c - o) . n) / (d . n) = -|o - c| / (d . n)
 * when d . n < 0 and |o + t d - c| <= r.  Lit from a point p, it is the disk facing p, sampled
 * uniformly in area (as Cycles does), so a shading point at distance d on the axis receives
 * pi L r^2 / (d^2 + r^2) from radiance L where a sphere of that radius gives pi L r^2 / d^2:
 * the falloff stays finite as the light meets a surface.  It is one-sided toward o always, has no
 * texture coordinates, and its box is its sphere's.
 */
#include "../bsdf.h"
#include "../shape.h"

/* the unit normal toward o (any unit vector when o is the centre) */
static inline vec3 facing(const tr_object *obj, vec3 o, double *dist) {
    vec3 n = v3_sub(o, obj->center);
    *dist = v3_length(n);
    return *dist > 0.0 ? v3_scale(n, 1.0 / *dist) : v3(0, 0, 1);
}

static int facing_disk_intersect(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit,
                                 int any_hit) {
    (void)s, (void)any_hit;
    double dist;
    vec3 n = facing(obj, ray->o, &dist);
    double dn = v3_dot(ray->d, n);
    if (!(dn < 0.0)) return 0;
    double t = -dist / dn;
    if (!(t > ray->tmin && t < ray->tmax)) return 0;
    vec3 q = v3_sub(v3_madd(ray->o, ray->d, t), obj->center);
    q = v3_madd(q, n, -v3_dot(q, n)); /* in the plane */
    if (!(v3_dot(q, q) <= obj->radius * obj->radius)) return 0;
    hit->t = t;
    hit->prim = -1;
    hit->bu = hit->bv = 0.0;
    hit->dpdu = hit->dpdv = v3(0, 0, 0);
    return 1;
}

static void facing_disk_surface(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    (void)s;
    double dist;
    vec3 n = facing(obj, ray->o, &dist);
    vec3 q = v3_sub(v3_madd(ray->o, ray->d, hit->t), obj->center);
    hit->p = v3_add(obj->center, v3_madd(q, n, -v3_dot(q, n))); /* re-projected onto the plane */
    hit->err = 1e-15 * (v3_max_abs(obj->center) + obj->radius + dist);
    hit->ng = hit->ns = n;
    hit->u = hit->v = 0.0;
}

/* every disk it turns into lies in its ball */
static int facing_disk_bounds(const tr_scene *s, const tr_object *obj, float b[6]) {
    (void)s;
    tr_sphere_bounds(obj, b);
    return 1;
}

static tr_status facing_disk_emitter_commit(const tr_scene *s, const tr_object *o, tr_area_emitter *e) {
    (void)s;
    e->area = TR_PI * o->radius * o->radius;
    return TR_OK;
}

/* uniform on the disk facing ref: r = R sqrt(u1), the angle 2 pi u2 */
static void facing_disk_emitter_point(const tr_scene *s, const tr_area_emitter *e, vec3 ref, double u0, double u1,
                                      double u2, vec3 *p, vec3 *n, double *tu, double *tv) {
    (void)u0, (void)tu, (void)tv;
    const tr_object *o = &s->objects[e->object];
    double dist, sp, cp, r = o->radius * sqrt(u1);
    *n = facing(o, ref, &dist);
    vec3 a, b;
    tr_frame(*n, &a, &b);
    tr_sincos_turn(u2, &sp, &cp);
    *p = v3_add(o->center, v3_add(v3_scale(a, r * cp), v3_scale(b, r * sp)));
}

static void facing_disk_emitter_bound(const tr_scene *s, const tr_area_emitter *e, tr_light_bound *b) {
    const tr_object *o = &s->objects[e->object];
    b->c = o->center;
    b->r = o->radius;
}

const tr_shape_kind tr_facing_disk_shape = {
    .name = "facing_disk", .intersect = facing_disk_intersect, .surface = facing_disk_surface,
    .bounds = facing_disk_bounds, .emitter_commit = facing_disk_emitter_commit,
    .emitter_point = facing_disk_emitter_point, .emitter_bound = facing_disk_emitter_bound};
