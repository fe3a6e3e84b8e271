/* implicit.c: ray-marched shapes (SDFs, height fields) placed in the world.
 *
 * Like mesh instances, the ray is taken to the shape's local frame without
 * renormalising its direction, so t is shared with the world; the marchers
 * account for |d| themselves.  The ray is clipped to the local bounding box
 * first (when the shape is bounded).  The normal comes from the field's
 * gradient (central or tetrahedral differences, epsilon growing with t) and is
 * taken back to the world with the inverse transpose.
 */
#include "../shape.h"

static int clip_box(const float *b, vec3 o, vec3 d, double *t0, double *t1) {
    double oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
    for (int i = 0; i < 3; ++i) {
        if (dd[i] == 0.0) {
            if (oo[i] < b[i] || oo[i] > b[i + 3]) return 0;
            continue;
        }
        double inv = 1.0 / dd[i];
        double ta = (b[i] - oo[i]) * inv, tb = (b[i + 3] - oo[i]) * inv;
        if (ta > tb) {
            double tmp = ta;
            ta = tb;
            tb = tmp;
        }
        *t0 = tr_fmax(*t0, ta);
        *t1 = tr_fmin(*t1, tb);
        if (*t0 > *t1) return 0;
    }
    return 1;
}

static int tr_implicit_intersect(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    vec3 o = xf_point(&obj->to_object, ray->o), d = xf_vector(&obj->to_object, ray->d);
    double t0 = ray->tmin, t1 = ray->tmax, t = 0.0;
    int ok;
    if (obj->type == TR_SHAPE_SDF) {
        const tr_sdf *sdf = &s->sdfs[obj->mesh];
        if (sdf->bounded && !clip_box(sdf->bounds, o, d, &t0, &t1)) return 0;
        double dl = v3_length(d);
        if (dl > 0.0) t1 = tr_fmin(t1, t0 + sdf->max_distance / dl);
        int at_origin = t0 <= ray->tmin;
        ok = tr_sdf_march(sdf, o, d, t0, t1, at_origin, &t, NULL);
    } else {
        const tr_heightfield *hf = &s->heightfields[obj->mesh];
        if (!clip_box(hf->box, o, d, &t0, &t1)) return 0;
        int at_origin = t0 <= ray->tmin;
        ok = tr_heightfield_march(hf, o, d, t0, t1, at_origin, &t, NULL);
    }
    if (!ok || !(t > ray->tmin && t < ray->tmax)) return 0;
    hit->t = t;
    hit->prim = -1;
    hit->bu = hit->bv = 0.0;
    hit->dpdu = hit->dpdv = v3(0, 0, 0);
    return 1;
}

static void tr_implicit_surface(const tr_scene *s, const tr_object *obj, const tr_ray *ray, tr_hit *hit) {
    vec3 o = xf_point(&obj->to_object, ray->o), d = xf_vector(&obj->to_object, ray->d);
    vec3 pl = v3_madd(o, d, hit->t);
    double dist = hit->t * v3_length(ray->d); /* world distance along the ray */
    vec3 nl;
    double residual; /* |f| or |gap| at the hit: bounds the distance to the surface (local units) */
    if (obj->type == TR_SHAPE_SDF) {
        const tr_sdf *sdf = &s->sdfs[obj->mesh];
        double e = sdf->normal_eps_abs + sdf->normal_eps_rel * dist;
        nl = tr_sdf_normal(sdf, pl, e);
        /* at least the march's own threshold there */
        residual = tr_fmax(fabs(tr_sdf_eval(sdf, pl)), (sdf->epsilon_abs + sdf->epsilon_rel * hit->t) * v3_length(d));
    } else {
        const tr_heightfield *hf = &s->heightfields[obj->mesh];
        double e = hf->normal_eps + hf->normal_eps_rel * dist;
        nl = tr_heightfield_normal(hf, pl.x, pl.y, e);
        /* the vertical gap is at least the distance to the surface */
        residual = tr_fmax(fabs(pl.z - tr_heightfield_h(hf, pl.x, pl.y)),
                        hf->epsilon_abs + hf->epsilon_rel * hit->t * v3_length(d));
    }
    /* local -> world length along the ray (exact for similarity transforms) */
    double dl = v3_length(d);
    double to_world = dl > 0.0 ? v3_length(ray->d) / dl : 1.0;
    hit->err = residual * to_world * 1.01 + 1e-12 * dist;
    vec3 n = v3_normalize(xf_normal_by_inverse(&obj->to_object, nl));
    if (v3_is_zero(n) || !isfinite(n.x + n.y + n.z)) n = v3(0, 0, 1);
    hit->p = v3_madd(ray->o, ray->d, hit->t);
    hit->ng = hit->ns = n;
    hit->u = pl.x;
    hit->v = pl.y;
}

static int tr_implicit_bounds(const tr_scene *s, const tr_object *obj, float bounds[6]) {
    float b[6];
    if (obj->type == TR_SHAPE_SDF) {
        const tr_sdf *sdf = &s->sdfs[obj->mesh];
        if (!sdf->bounded) return 0;
        for (int i = 0; i < 6; ++i) b[i] = sdf->bounds[i];
    } else {
        for (int i = 0; i < 6; ++i) b[i] = s->heightfields[obj->mesh].box[i];
    }
    double lo[3] = {b[0], b[1], b[2]}, hi[3] = {b[3], b[4], b[5]};
    tr_placed_box_bounds(obj, lo, hi, 1, bounds);
    return 1;
}

static int implicit_intersect(const tr_scene *s, const tr_object *o, const tr_ray *r, tr_hit *h, int any_hit) {
    (void)any_hit;
    return tr_implicit_intersect(s, o, r, h);
}

/* an unbounded field (a plane among its primitives) has no box: tested one by one */
const tr_shape_kind tr_sdf_shape = {
    .name = "sdf", .intersect = implicit_intersect, .surface = tr_implicit_surface, .bounds = tr_implicit_bounds};
const tr_shape_kind tr_heightfield_shape = {
    .name = "heightfield", .intersect = implicit_intersect, .surface = tr_implicit_surface, .bounds = tr_implicit_bounds};
