/* emitter.c: sampling lights for next-event estimation (emitter.h). */
#include "../emitter.h"

#include <stdlib.h>

#include "../background.h"
#include "../light.h"
#include "../shape.h"
#include "../texture.h"

static int is_delta_light(const tr_light *l) {
    return l->type == TR_LIGHT_POINT || l->type == TR_LIGHT_SPOT || l->type == TR_LIGHT_DIRECTIONAL ||
           l->type == TR_LIGHT_PROJECTOR;
}

int tr_has_environment(const tr_scene *s) {
    const tr_background *b = &s->background;
    if (b->type == TR_BG_CONSTANT) return !v3_is_zero(b->color);
    return b->type == TR_BG_ENVMAP && b->strength > 0.0;
}

int32_t tr_emitter_count(const tr_scene *s) { return s->n_sampled; }

vec3 tr_environment(const tr_scene *s, vec3 d) { return tr_background_eval(s, d); }
double tr_environment_pdf(const tr_scene *s, vec3 d) {
    int32_t n = tr_emitter_count(s);
    if (n <= 0) return 0.0;
    if (s->background.cdf) return tr_envmap_pdf(s, d) / n;
    return 1.0 / (4.0 * TR_PI * n);
}

/* A mesh emitter's vertex in the world: for a flattened object the world mesh's
 * rounded vertex, so sampled points and areas are on the triangles rays hit. */
static vec3 emitter_vertex(const tr_mesh *m, const tr_object *o, uint32_t v) {
    if (o->flat) return tr_world_vertex(m, o, v);
    const float *p = m->positions + 3 * (int64_t)v;
    return xf_point(&o->to_world, v3(p[0], p[1], p[2]));
}

/* a uniform point on an emitter's surface, with its outward normal and texture coordinates */
static void area_point(const tr_scene *s, const tr_area_emitter *e, double u0, double u1, double u2,
                       vec3 *p, vec3 *n, double *tu, double *tv) {
    const tr_object *o = &s->objects[e->object];
    *tu = *tv = 0.0;
    if (o->type == TR_SHAPE_SPHERE) {
        double z = 1.0 - 2.0 * u1, r = sqrt(tr_fmax(0.0, 1.0 - z * z)), sp, cp;
        tr_sincos_turn(u2, &sp, &cp);
        *n = v3(r * cp, r * sp, z);
        *p = v3_madd(o->center, *n, o->radius);
        return;
    }
    if (o->type == TR_SHAPE_DISK) {
        /* uniform on the unit disk, then placed: an affine map keeps the density uniform */
        double r = sqrt(u1), phi = 2.0 * TR_PI * u2, sp, cp;
        tr_sincos_turn(u2, &sp, &cp);
        *p = xf_point(&o->to_world, v3(r * cp, r * sp, 0.0));
        *n = v3_normalize(xf_normal_by_inverse(&o->to_object, v3(0, 0, 1)));
        *tu = r;
        *tv = 1.0 - phi * (0.5 * TR_INV_PI);
        return;
    }
    /* mesh: a triangle by area, then a uniform point in it */
    const tr_mesh *m = &s->meshes[o->mesh];
    double target = u0 * e->area;
    int64_t lo = 0, hi = e->n - 1;
    while (lo < hi) {
        int64_t mid = (lo + hi) / 2;
        if (e->cdf[mid] < target) lo = mid + 1;
        else hi = mid;
    }
    const uint32_t *tri = m->faces + 3 * lo;
    vec3 a = emitter_vertex(m, o, tri[0]), b = emitter_vertex(m, o, tri[1]), c = emitter_vertex(m, o, tri[2]);
    double su = sqrt(u1);
    double b0 = 1.0 - su, b1 = u2 * su;
    *p = v3_add(v3_add(v3_scale(a, b0), v3_scale(b, b1)), v3_scale(c, 1.0 - b0 - b1));
    *n = v3_normalize(v3_cross(v3_sub(b, a), v3_sub(c, a)));
    if (m->uvs) {
        const float *t0 = m->uvs + 2 * (int64_t)tri[0], *t1 = m->uvs + 2 * (int64_t)tri[1],
                    *t2 = m->uvs + 2 * (int64_t)tri[2];
        double b2 = 1.0 - b0 - b1;
        *tu = b0 * t0[0] + b1 * t1[0] + b2 * t2[0];
        *tv = b0 * t0[1] + b1 * t1[1] + b2 * t2[1];
    }
}

/* an emitter's radiance at a point of texture coordinates (u, v) */
static vec3 emitted(const tr_scene *s, const tr_object *o, double u, double v) {
    if (o->emit_texture < 0) return o->radiance;
    return v3_mul(o->radiance, tr_texture_eval(s, o->emit_texture, u, v));
}

int tr_emitter_sample_at(const tr_scene *s, vec3 p, double u0, double u1, double u2, tr_emitter_sample *out) {
    int32_t n = tr_emitter_count(s);
    if (n == 0) return 0;
    int32_t k = (int32_t)(u0 * n);
    if (k >= n) k = n - 1;
    double u_re = u0 * n - k; /* the selection variable, reused */
    double sel = 1.0 / n;
    /* delta lights first, then area emitters, then the environment */
    if (k < s->n_delta_lights) {
        const tr_light *l = &s->lights[s->delta_lights[k]];
        tr_light_sample ls;
        if (!tr_light_sample_at(s, l, p, u1, u2, &ls)) return 0; /* u: a sun's disk (the others ignore it) */
        out->wi = ls.wi;
        out->dist = ls.dist;
        out->L = v3_scale(ls.E, 1.0 / sel);
        out->pdf = 0.0;
        out->delta = 1;
        return 1;
    }
    k -= s->n_delta_lights;
    if (k < s->n_emitters) {
        const tr_area_emitter *e = &s->emitters[k];
        vec3 q, nq;
        double qu, qv;
        area_point(s, e, u_re, u1, u2, &q, &nq, &qu, &qv);
        vec3 to = v3_sub(q, p);
        double d2 = v3_dot(to, to);
        if (!(d2 > 0.0)) return 0;
        double d = sqrt(d2);
        vec3 wi = v3_scale(to, 1.0 / d);
        double cos_l = -v3_dot(nq, wi);
        if (cos_l <= 0.0) return 0; /* one-sided: the back of the emitter is dark */
        out->wi = wi;
        out->dist = d;
        out->L = emitted(s, &s->objects[e->object], qu, qv);
        out->pdf = sel * d2 / (cos_l * e->area);
        out->delta = 0;
        return 1;
    }
    /* the environment: an image by its importance table, a constant uniformly over the sphere */
    out->dist = TR_INF;
    out->delta = 0;
    if (s->background.cdf) {
        double pdf;
        if (!tr_envmap_sample(s, u1, u2, &out->wi, &pdf)) return 0;
        out->L = tr_environment(s, out->wi);
        out->pdf = sel * pdf;
        return 1;
    }
    double z = 1.0 - 2.0 * u1, r = sqrt(tr_fmax(0.0, 1.0 - z * z)), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    out->wi = v3(r * cp, r * sp, z);
    out->L = tr_environment(s, out->wi);
    out->pdf = sel / (4.0 * TR_PI);
    return 1;
}

vec3 tr_area_radiance(const tr_scene *s, const tr_hit *hit, vec3 d) {
    const tr_object *o = &s->objects[hit->object];
    if (o->emitter < 0) return v3(0, 0, 0);
    if (!(v3_dot(hit->ng, d) < 0.0)) return v3(0, 0, 0);
    return o->emit_texture < 0 ? o->radiance : v3_mul(o->radiance, tr_texture_eval_hit(s, o->emit_texture, hit));
}

double tr_area_pdf(const tr_scene *s, const tr_hit *hit, vec3 origin) {
    const tr_object *o = &s->objects[hit->object];
    if (o->emitter < 0) return 0.0;
    const tr_area_emitter *e = &s->emitters[o->emitter];
    vec3 to = v3_sub(hit->p, origin);
    double d2 = v3_dot(to, to);
    double cos_l = fabs(v3_dot(hit->ng, v3_normalize(to)));
    if (!(cos_l > 0.0)) return 0.0;
    return d2 / (cos_l * e->area * tr_emitter_count(s));
}

static double tri_area(vec3 a, vec3 b, vec3 c) { return 0.5 * v3_length(v3_cross(v3_sub(b, a), v3_sub(c, a))); }

int tr_emitter_sample_reads(const tr_scene *s) {
    int32_t n = tr_emitter_count(s);
    if (n == 0) return 0;
    if (n > 1) return TR_READS_ALL;
    if (s->n_delta_lights == 1) { /* a directional light with a disk reads u1, u2; the others none */
        const tr_light *l = &s->lights[s->delta_lights[0]];
        return l->type == TR_LIGHT_DIRECTIONAL && l->half_angle > 0.0 ? TR_READS_U12 : 0;
    }
    if (s->n_emitters == 1) { /* a mesh emitter's u0 picks its triangle */
        const tr_area_emitter *e = &s->emitters[0];
        return s->objects[e->object].type == TR_SHAPE_MESH && e->n > 1 ? TR_READS_ALL : TR_READS_U12;
    }
    return TR_READS_U12; /* the environment */
}

tr_status tr_emitters_commit(tr_scene *s) {
    s->delta_lights = malloc(sizeof(int32_t) * (size_t)(s->n_lights > 0 ? s->n_lights : 1));
    if (!s->delta_lights) return TR_ERR_NOMEM;
    s->n_delta_lights = 0;
    for (int32_t i = 0; i < s->n_lights; ++i)
        if (is_delta_light(&s->lights[i])) s->delta_lights[s->n_delta_lights++] = i;
    int32_t n = 0;
    for (int32_t i = 0; i < s->n_objects; ++i) {
        s->objects[i].emitter = -1;
        if (!v3_is_zero(s->objects[i].radiance)) ++n;
    }
    s->emitters = calloc((size_t)(n > 0 ? n : 1), sizeof(tr_area_emitter));
    if (!s->emitters) return TR_ERR_NOMEM;
    s->n_emitters = 0;
    for (int32_t i = 0; i < s->n_objects; ++i) {
        tr_object *o = &s->objects[i];
        if (v3_is_zero(o->radiance)) continue;
        tr_area_emitter *e = &s->emitters[s->n_emitters];
        e->object = i;
        if (o->type == TR_SHAPE_SPHERE) {
            e->area = 4.0 * TR_PI * o->radius * o->radius;
        } else if (o->type == TR_SHAPE_DISK) {
            /* pi |M e_x x M e_y|: the placed disk (an ellipse under a non-uniform scale) */
            e->area = TR_PI * v3_length(v3_cross(xf_vector(&o->to_world, v3(1, 0, 0)), xf_vector(&o->to_world, v3(0, 1, 0))));
        } else if (o->type == TR_SHAPE_MESH) {
            const tr_mesh *m = &s->meshes[o->mesh];
            e->n = m->n_faces;
            e->cdf = malloc(sizeof(double) * (size_t)(m->n_faces > 0 ? m->n_faces : 1));
            if (!e->cdf) return TR_ERR_NOMEM;
            double acc = 0.0;
            for (int64_t f = 0; f < m->n_faces; ++f) {
                const uint32_t *tri = m->faces + 3 * f;
                vec3 v[3];
                for (int j = 0; j < 3; ++j) v[j] = emitter_vertex(m, o, tri[j]);
                acc += tri_area(v[0], v[1], v[2]);
                e->cdf[f] = acc;
            }
            e->area = acc;
        } else {
            return TR_ERR_INVALID; /* the loader only lets spheres, disks and meshes emit */
        }
        if (!(e->area > 0.0)) return TR_ERR_INVALID;
        o->emitter = s->n_emitters++;
    }
    s->n_sampled = s->n_delta_lights + s->n_emitters + (tr_has_environment(s) ? 1 : 0);
    return TR_OK;
}
