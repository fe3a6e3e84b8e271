/* sphere.c: ray-sphere intersection.
 *
 * The lecture's quadratic |o + t d - c|^2 - r^2 = 0, i.e. a t^2 + b t + c0 = 0
 * with a = d.d, b = 2 f.d, c0 = f.f - r^2 and f = o - c, solved in the
 * numerically stable form of Haines et al. (Ray Tracing Gems, ch. 7):
 *   - the discriminant from the distance l of the centre to the ray's line,
 *     b'^2 - a c0 = a (r - |l|)(r + |l|)   with b' = f.d, l = f - (b'/a) d,
 *     which does not cancel for small, distant spheres;
 *   - the roots t0 = c0 / q, t1 = q / a with q = -(b' + sign(b') sqrt(disc)),
 *     which do not cancel when one root is near zero, and c0 = (|f|-r)(|f|+r).
 * A ray starting inside the sphere hits the far root.  The normal is
 * (P - c) / r; the hit point is re-projected onto the sphere.  uv and dp/du, dp/dv are
 * Mitsuba's (in our v = 1 - v convention), computed only for a sphere whose material or
 * emission reads them (obj->uv): their atan2 and acos were 5 % of a render of diffuse spheres.
 */
#include "../shape.h"

static int tr_sphere_intersect(const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    double r = obj->radius;
    vec3 f = v3_sub(ray->o, obj->center);
    double a = v3_dot(ray->d, ray->d);
    if (!(a > 0.0)) return 0;
    double b = v3_dot(f, ray->d);
    vec3 l = v3_madd(f, ray->d, -b / a);
    double ll = v3_length(l);
    double disc = a * (r - ll) * (r + ll);
    if (!(disc >= 0.0)) return 0;
    double sq = sqrt(disc);
    double q = -(b + copysign(sq, b));
    double fl = v3_length(f);
    double c0 = (fl - r) * (fl + r);
    double t0, t1;
    if (q == 0.0) {
        t0 = t1 = 0.0; /* tangent ray whose origin is the point of tangency */
    } else {
        t0 = c0 / q;
        t1 = q / a;
    }
    if (t0 > t1) {
        double tmp = t0;
        t0 = t1;
        t1 = tmp;
    }
    double t = t0;
    if (!(t > ray->tmin && t < ray->tmax)) {
        t = t1;
        if (!(t > ray->tmin && t < ray->tmax)) return 0;
    }
    hit->t = t;
    hit->prim = -1;
    hit->bu = hit->bv = 0.0;
    hit->dpdu = hit->dpdv = v3(0, 0, 0);
    return 1;
}

static void tr_sphere_surface(const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    vec3 p = v3_madd(ray->o, ray->d, hit->t);
    vec3 rel = v3_sub(p, obj->center);
    double len = v3_length(rel);
    vec3 n = len > 0.0 ? v3_scale(rel, 1.0 / len) : v3(0, 0, 1);
    hit->p = v3_madd(obj->center, n, obj->radius);
    hit->err = 1e-15 * (v3_max_abs(obj->center) + obj->radius); /* after re-projection */
    hit->ng = hit->ns = n;
    if (obj->uv) tr_sphere_uv(obj, hit);
    else hit->u = hit->v = 0.0; /* dp/du, dp/dv are zero from the intersection */
}

void tr_sphere_uv(const tr_object *obj, tr_hit *hit) {
    vec3 n = hit->ng;
    /* Mitsuba's longitude/latitude parameterisation about +Z: u = phi / 2 pi with phi =
     * atan2(y, x) in [0, 2 pi), v = theta / pi (ours 1 - that), dp/du = 2 pi (-y, x, 0) */
    double phi = atan2(n.y, n.x);
    if (phi < 0.0) phi += 2.0 * TR_PI;
    hit->u = phi * (0.5 * TR_INV_PI);
    hit->v = 1.0 - acos(tr_clamp(n.z, -1.0, 1.0)) * TR_INV_PI;
    hit->dpdu = v3(-2.0 * TR_PI * obj->radius * n.y, 2.0 * TR_PI * obj->radius * n.x, 0.0);
    /* d p / d v for our v = 1 - theta / pi: -pi r (cos theta cos phi, cos theta sin phi, -sin theta) */
    double st = sqrt(tr_fmax(0.0, 1.0 - n.z * n.z)), cp = st > 0.0 ? n.x / st : 1.0, sp = st > 0.0 ? n.y / st : 0.0;
    hit->dpdv = v3_scale(v3(n.z * cp, n.z * sp, -st), -TR_PI * obj->radius);
}

void tr_sphere_bounds(const tr_object *obj, float bounds[6]) {
    double r = obj->radius;
    double c[3] = {obj->center.x, obj->center.y, obj->center.z};
    for (int i = 0; i < 3; ++i) {
        /* round outward so float bounds always contain the double sphere */
        bounds[i] = nextafterf((float)(c[i] - r), -HUGE_VALF);
        bounds[i + 3] = nextafterf((float)(c[i] + r), HUGE_VALF);
    }
}

static int sphere_intersect(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h, int any_hit) {
    (void)s, (void)any_hit;
    return tr_sphere_intersect(o, r, h);
}

static void sphere_surface(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h) {
    (void)s;
    tr_sphere_surface(o, r, h);
}

static int sphere_bounds(const tr_scene *s, const tr_object *o, float b[6]) {
    (void)s;
    tr_sphere_bounds(o, b);
    return 1;
}

/* ---- as an area emitter (lights/emitter.c also samples it by the cone it subtends) ---- */

static tr_status sphere_emitter_commit(const tr_scene *s, const tr_object *o, tr_area_emitter *e) {
    (void)s;
    e->area = 4.0 * TR_PI * o->radius * o->radius;
    return TR_OK;
}

/* uniform on the sphere: z uniform in [-1, 1] (Archimedes), the azimuth uniform */
static void sphere_emitter_point(const tr_scene *s, const tr_area_emitter *e, vec3 ref, double u0, double u1, double u2,
                                 vec3 *p, vec3 *n, double *tu, double *tv) {
    (void)ref;
    (void)u0, (void)tu, (void)tv;
    const tr_object *o = &s->objects[e->object];
    double z = 1.0 - 2.0 * u1, r = sqrt(tr_fmax(0.0, 1.0 - z * z)), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    *n = v3(r * cp, r * sp, z);
    *p = v3_madd(o->center, *n, o->radius);
}

static void sphere_emitter_bound(const tr_scene *s, const tr_area_emitter *e, tr_light_bound *b) {
    const tr_object *o = &s->objects[e->object];
    b->c = o->center;
    b->r = o->radius;
}

const tr_shape_kind tr_sphere_shape = {
    .name = "sphere", .intersect = sphere_intersect, .surface = sphere_surface, .bounds = sphere_bounds,
    .emitter_commit = sphere_emitter_commit, .emitter_point = sphere_emitter_point,
    .emitter_bound = sphere_emitter_bound};
