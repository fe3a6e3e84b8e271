/* quadric.c: Mitsuba's disk and cylinder, placed by the object's transform.
 *
 * The ray goes to the shape's local frame (direction not renormalised, so t is the
 * world's), where
 *   disk      the unit disk z = 0, x^2 + y^2 <= 1: t = -o_z / d_z;
 *             uv = (r, phi / 2 pi) (Mitsuba's), normal +z
 *   cylinder  the open tube x^2 + y^2 = 1, 0 <= z <= 1 (no caps): the roots of
 *             (d_x^2 + d_y^2) t^2 + 2 (o_x d_x + o_y d_y) t + o_x^2 + o_y^2 - 1 = 0 in the
 *             stable form (q = -(b + sign(b) sqrt(disc)), t = c / q, q / a), the nearer one
 *             with 0 <= z <= 1 taken; uv = (phi / 2 pi, z), outward normal (x, y, 0)
 * with phi = atan2(y, x) in [0, 2 pi).  Our uv is (u, 1 - v) of Mitsuba's, dp/du is
 * Mitsuba's.  Normals go to the world by the inverse transpose; the hit point is
 * re-projected onto the local surface before it returns to the world.
 */
#include "../shape.h"

static inline double wrap_phi(double y, double x) {
    double phi = atan2(y, x);
    return phi < 0.0 ? phi + 2.0 * TR_PI : phi;
}

static int tr_quadric_intersect(const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    vec3 o = xf_point(&obj->to_object, ray->o), d = xf_vector(&obj->to_object, ray->d);
    double t;
    if (obj->type == TR_SHAPE_DISK) {
        if (d.z == 0.0) return 0;
        t = -o.z / d.z;
        if (!(t > ray->tmin && t < ray->tmax)) return 0;
        double x = o.x + t * d.x, y = o.y + t * d.y;
        if (!(x * x + y * y <= 1.0)) return 0;
    } else {
        double a = d.x * d.x + d.y * d.y;
        if (!(a > 0.0)) return 0;
        double b = o.x * d.x + o.y * d.y; /* half the linear coefficient */
        double c = o.x * o.x + o.y * o.y - 1.0;
        double disc = b * b - a * c;
        if (!(disc >= 0.0)) return 0;
        double q = -(b + copysign(sqrt(disc), b));
        double t0 = q != 0.0 ? c / q : 0.0, t1 = q / a;
        if (t0 > t1) {
            double tmp = t0;
            t0 = t1;
            t1 = tmp;
        }
        int found = 0;
        t = 0.0;
        for (int k = 0; k < 2 && !found; ++k) {
            double tk = k ? t1 : t0;
            if (!(tk > ray->tmin && tk < ray->tmax)) continue;
            double z = o.z + tk * d.z;
            if (z >= 0.0 && z <= 1.0) {
                t = tk;
                found = 1;
            }
        }
        if (!found) return 0;
    }
    hit->t = t;
    hit->prim = -1;
    hit->bu = hit->bv = 0.0;
    hit->dpdu = hit->dpdv = v3(0, 0, 0);
    return 1;
}

static void tr_quadric_surface(const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    vec3 o = xf_point(&obj->to_object, ray->o), d = xf_vector(&obj->to_object, ray->d);
    vec3 pl = v3_madd(o, d, hit->t);
    vec3 nl, du, dv;
    if (obj->type == TR_SHAPE_DISK) {
        pl.z = 0.0;
        double r = sqrt(pl.x * pl.x + pl.y * pl.y), phi = wrap_phi(pl.y, pl.x);
        double c = cos(phi), s = sin(phi);
        nl = v3(0, 0, 1);
        du = v3(c, s, 0.0);                                      /* d p / d r */
        dv = v3(-s, c, 0.0); /* Mitsuba's dp/dv (the tangential unit vector) */
        hit->u = r;
        hit->v = 1.0 - phi * (0.5 * TR_INV_PI);
    } else {
        double r = sqrt(pl.x * pl.x + pl.y * pl.y);
        if (r > 0.0) {
            pl.x /= r;
            pl.y /= r;
        }
        double phi = wrap_phi(pl.y, pl.x);
        nl = v3(pl.x, pl.y, 0.0);
        du = v3(-2.0 * TR_PI * pl.y, 2.0 * TR_PI * pl.x, 0.0);
        dv = v3(0.0, 0.0, 1.0);
        hit->u = phi * (0.5 * TR_INV_PI);
        hit->v = 1.0 - pl.z;
    }
    hit->p = xf_point(&obj->to_world, pl);
    hit->err = 1e-14 * (v3_max_abs(hit->p) + v3_max_abs(xf_vector(&obj->to_world, v3(1, 1, 1))));
    vec3 n = v3_normalize(xf_normal_by_inverse(&obj->to_object, nl));
    if (v3_is_zero(n) || !isfinite(n.x + n.y + n.z)) n = v3(0, 0, 1);
    hit->ng = hit->ns = n;
    hit->dpdu = xf_vector(&obj->to_world, du);
    hit->dpdv = v3_neg(xf_vector(&obj->to_world, dv)); /* our v runs the other way */
}

static void tr_quadric_bounds(const tr_object *obj, float bounds[6]) {
    double z1 = obj->type == TR_SHAPE_DISK ? 0.0 : 1.0;
    double lo[3] = {-1.0, -1.0, 0.0}, hi[3] = {1.0, 1.0, z1};
    tr_placed_box_bounds(obj, lo, hi, 2, bounds);
}

static int quadric_intersect(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h, int any_hit) {
    (void)s, (void)any_hit;
    return tr_quadric_intersect(o, r, h);
}

static void quadric_surface(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h) {
    (void)s;
    tr_quadric_surface(o, r, h);
}

static int quadric_bounds(const tr_scene *s, const tr_object *o, float b[6]) {
    (void)s;
    tr_quadric_bounds(o, b);
    return 1;
}

/* ---- the disk as an area emitter (the cylinder does not emit) ---- */

/* pi |M e_x x M e_y|: the placed disk (an ellipse under a non-uniform scale) */
static tr_status disk_emitter_commit(const tr_scene *s, const tr_object *o, tr_area_emitter *e) {
    (void)s;
    e->area = TR_PI * v3_length(v3_cross(xf_vector(&o->to_world, v3(1, 0, 0)), xf_vector(&o->to_world, v3(0, 1, 0))));
    return TR_OK;
}

/* uniform on the unit disk, then placed: an affine map keeps the density uniform */
static void disk_emitter_point(const tr_scene *s, const tr_area_emitter *e, vec3 ref, double u0, double u1, double u2,
                               vec3 *p, vec3 *n, double *tu, double *tv) {
    (void)ref;
    (void)u0;
    const tr_object *o = &s->objects[e->object];
    double r = sqrt(u1), phi = 2.0 * TR_PI * u2, sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    *p = xf_point(&o->to_world, v3(r * cp, r * sp, 0.0));
    *n = v3_normalize(xf_normal_by_inverse(&o->to_object, v3(0, 0, 1)));
    *tu = r;
    *tv = 1.0 - phi * (0.5 * TR_INV_PI);
}

/* one-sided and planar: it lights only the points in front of its plane */
static void disk_emitter_bound(const tr_scene *s, const tr_area_emitter *e, tr_light_bound *b) {
    const tr_object *o = &s->objects[e->object];
    b->axis = v3_normalize(xf_normal_by_inverse(&o->to_object, v3(0, 0, 1)));
    vec3 c0 = xf_point(&o->to_world, v3(0, 0, 0));
    double ext = tr_fmax(v3_length(xf_vector(&o->to_world, v3(1, 0, 0))), v3_length(xf_vector(&o->to_world, v3(0, 1, 0))));
    b->c = c0;
    b->r = ext * (1.0 + 1e-6);
    b->plane_d = v3_dot(b->axis, c0) - 1e-7 * tr_fmax(ext, v3_length(c0));
    b->kind = TR_LB_PLANE;
}

const tr_shape_kind tr_disk_shape = {
    .name = "disk", .intersect = quadric_intersect, .surface = quadric_surface, .bounds = quadric_bounds,
    .emitter_commit = disk_emitter_commit, .emitter_point = disk_emitter_point, .emitter_bound = disk_emitter_bound};
const tr_shape_kind tr_cylinder_shape = {
    .name = "cylinder", .intersect = quadric_intersect, .surface = quadric_surface, .bounds = quadric_bounds};
