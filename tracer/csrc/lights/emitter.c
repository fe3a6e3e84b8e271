/* emitter.c: sampling lights for next-event estimation (emitter.h). */
#include "../emitter.h"

#include <stdlib.h>
#include <string.h>

#include "../background.h"
#include "../bsdf.h"
#include "../light.h"
#include "../light_tree.h"
#include "../shape.h"
#include "../spherical_triangle.h"
#include "../texture.h"

static int is_delta_light(const tr_light *l) {
    return tr_light_kind_of(l)->delta;
}

int tr_has_environment(const tr_scene *s) {
    const tr_background *b = &s->background;
    if (b->type == TR_BG_CONSTANT) return !v3_is_zero(b->color);
    return b->type == TR_BG_ENVMAP && b->strength > 0.0;
}

int32_t tr_emitter_count(const tr_scene *s) { return s->n_sampled; }

vec3 tr_environment(const tr_scene *s, vec3 d) { return tr_background_eval(s, d); }
double tr_environment_pdf(const tr_scene *s, vec3 p, vec3 n, vec3 d) {
    if (!tr_has_environment(s)) return 0.0;
    if (!(s->light_pmf[s->n_sampled - 1] > 0.0)) return 0.0; /* the environment is the last light */
    double sel = tr_light_choice(s, p, n, s->n_sampled - 1);
    return sel * (s->background.cdf ? tr_envmap_pdf(s, d) : 1.0 / (4.0 * TR_PI));
}

/* a uniform point on an emitter's surface, with its outward normal and texture coordinates */
static void area_point(const tr_scene *s, const tr_area_emitter *e, vec3 ref, double u0, double u1, double u2,
                       vec3 *p, vec3 *n, double *tu, double *tv) {
    *tu = *tv = 0.0;
    tr_shape_kind_of(&s->objects[e->object])->emitter_point(s, e, ref, u0, u1, u2, p, n, tu, tv);
}

/* the spot cone's factor on the radiance sent along w (from the emitting point), 1 without one */
static inline double spot_factor(const tr_object *o, vec3 w) {
    if (v3_is_zero(o->spot_axis)) return 1.0;
    return tr_spot_smoothstep(v3_dot(w, o->spot_axis), o->spot_cos_cutoff, o->spot_blend);
}

/* an emitter's radiance at a point of texture coordinates (u, v), sent along w */
static vec3 emitted(const tr_scene *s, const tr_object *o, double u, double v, vec3 w) {
    vec3 L = v3_scale(o->radiance, spot_factor(o, w));
    if (o->emit_texture < 0) return L;
    return v3_mul(L, tr_texture_eval(s, o->emit_texture, u, v));
}

/* ---- spheres: the cone of directions they subtend ----------------------------------------
 * Seen from p outside a sphere of centre c and radius r, the sphere fills the cone of half
 * angle theta_max about c - p, sin theta_max = r / |c - p|.  Directions are drawn uniformly in
 * that cone (pdf 1 / (2 pi (1 - cos theta_max)), solid angle) and mapped to the point of the
 * visible cap they hit (pbrt-v4, Sphere::Sample; Shirley, Wang & Zimmerman 1996): with
 * cos theta = 1 - u1 (1 - cos theta_max), the angle alpha at the centre between c -> p and the
 * point's normal has cos alpha = sin^2 theta / sin theta_max + cos theta
 * sqrt(1 - sin^2 theta / sin^2 theta_max).  1 - cos theta_max is formed as
 * sin^2 theta_max / (1 + cos theta_max), which keeps its digits for distant, small spheres
 * (pbrt switches to a Taylor series there). */
static inline int sees_sphere_cone(const tr_scene *s, const tr_object *o, vec3 p, double *d2) {
    if (o->type != TR_SHAPE_SPHERE || (s->estimator_off & TR_EST_SPHERE_CONE)) return 0;
    vec3 to = v3_sub(o->center, p);
    *d2 = v3_dot(to, to);
    return *d2 > o->radius * o->radius;
}

static inline double cone_one_minus_cos(double r2, double d2) {
    double sin2 = r2 / d2, cosm = sqrt(tr_fmax(0.0, 1.0 - sin2));
    return sin2 / (1.0 + cosm);
}

static int sphere_cone_point(const tr_object *o, vec3 p, double d2, double u1, double u2, vec3 *q, vec3 *nq,
                             double *pdf) {
    double r = o->radius, r2 = r * r;
    double sin2m = r2 / d2, sinm = sqrt(sin2m);
    double omc = cone_one_minus_cos(r2, d2);
    if (!(omc > 0.0)) return 0;
    double x = u1 * omc; /* 1 - cos theta */
    double cos_t = 1.0 - x, sin2_t = x * (2.0 - x);
    double cos_a = sin2_t / sinm + cos_t * sqrt(tr_fmax(0.0, 1.0 - sin2_t / sin2m));
    double sin_a = sqrt(tr_fmax(0.0, 1.0 - cos_a * cos_a)), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    vec3 z = v3_scale(v3_sub(o->center, p), 1.0 / sqrt(d2)), bx, by;
    tr_frame(z, &bx, &by);
    /* the normal points back toward p: -(sin a cos phi bx + sin a sin phi by + cos a z) */
    *nq = v3_neg(v3_add(v3_add(v3_scale(bx, sin_a * cp), v3_scale(by, sin_a * sp)), v3_scale(z, cos_a)));
    *q = v3_madd(o->center, *nq, r);
    *pdf = 1.0 / (2.0 * TR_PI * omc);
    return 1;
}

/* ---- small mesh emitters: the directions they cover ---------------------------------------
 * A mesh emitter of up to TR_SOLID_ANGLE_TRIS triangles (a Blender area light's quad, a
 * Cornell box's lamp) is sampled uniformly over the solid angle its triangles facing p
 * subtend: a triangle chosen in proportion to its solid angle Omega_i at p, a direction
 * uniformly in it (spherical_triangle.c), the point where that direction meets it; the pdf
 * is 1 / sum Omega_i for every point, so no 1 / d^2 or cosine at the light is left in the
 * estimate (pbrt-v4's Triangle::Sample; Urena et al. 2013 do the same for rectangles: sampling a
 * two-triangle rectangle that way instead was measured, Dec 2026, to give the same variance more
 * slowly, so a quad stays two spherical triangles).  Where a
 * facing triangle subtends less than TR_MIN_SPHERICAL_AREA, or all of them more than
 * TR_MAX_SPHERICAL_AREA, the emitter is sampled by area as larger meshes are; the choice is a
 * function of p alone, so sampling and the MIS pdf agree. */
#define TR_SOLID_ANGLE_TRIS 8

/* the entry of the n weights w (the positive ones) whose running sum x falls in, with the sum
 * before it in *acc; -1 if none is positive (x past the end, by rounding: the last positive) */
static int64_t pick_weighted(const double *w, int64_t n, double x, double *acc) {
    int64_t k = -1;
    *acc = 0.0;
    for (int64_t i = 0; i < n; ++i) {
        if (!(w[i] > 0.0)) continue;
        k = i;
        if (x < *acc + w[i]) return k;
        *acc += w[i];
    }
    if (k >= 0) *acc -= w[k];
    return k;
}

/* the solid angles w[f] at p of the emitter's triangles that face p, and their sum; 0 where
 * the emitter is sampled by area instead */
static double mesh_solid_angles(const tr_scene *s, const tr_area_emitter *e, vec3 p, double *w) {
    const tr_object *o = &s->objects[e->object];
    if (o->type != TR_SHAPE_MESH || e->n > TR_SOLID_ANGLE_TRIS || (s->estimator_off & TR_EST_SOLID_ANGLE)) return 0.0;
    double total = 0.0;
    for (int64_t f = 0; f < e->n; ++f) {
        vec3 a, b, c;
        tr_mesh_emitter_triangle(s, o, f, &a, &b, &c);
        w[f] = 0.0;
        if (!(v3_dot(v3_cross(v3_sub(b, a), v3_sub(c, a)), v3_sub(p, a)) > 0.0)) continue; /* its dark back */
        w[f] = tr_triangle_solid_angle(p, a, b, c);
        if (w[f] < TR_MIN_SPHERICAL_AREA) return 0.0;
        total += w[f];
    }
    return total > TR_MAX_SPHERICAL_AREA ? 0.0 : total;
}

/* a point of the emitter drawn uniformly in the solid angle `total` its triangles w subtend at p */
static int mesh_solid_angle_point(const tr_scene *s, const tr_area_emitter *e, vec3 p, const double *w, double total,
                                  double u0, double u1, double u2, vec3 *q, vec3 *nq, double *tu, double *tv) {
    const tr_object *o = &s->objects[e->object];
    double acc;
    (void)u0;                 /* u1 chooses the triangle and is reused within it, as area_point's */
    int64_t f = pick_weighted(w, e->n, u1 * total, &acc);
    if (f < 0) return 0;
    u1 = tr_clamp((u1 * total - acc) / w[f], 0.0, 1.0 - 0x1p-53);
    vec3 a, b, c, wi;
    tr_mesh_emitter_triangle(s, o, f, &a, &b, &c);
    if (!tr_spherical_triangle_sample(p, a, b, c, w[f], u1, u2, &wi)) return 0;
    vec3 ng = v3_cross(v3_sub(b, a), v3_sub(c, a));
    double den = v3_dot(ng, wi);
    if (den == 0.0) return 0;
    double t = v3_dot(ng, v3_sub(a, p)) / den;
    if (!(t > 0.0) || !isfinite(t)) return 0;
    *q = v3_madd(p, wi, t);
    *nq = v3_normalize(ng);
    const tr_mesh *m = &s->meshes[o->mesh];
    *tu = *tv = 0.0;
    if (m->uvs) { /* barycentric coordinates of q */
        double n2 = v3_dot(ng, ng);
        double b1 = v3_dot(v3_cross(v3_sub(*q, a), v3_sub(c, a)), ng) / n2;
        double b2 = v3_dot(v3_cross(v3_sub(b, a), v3_sub(*q, a)), ng) / n2;
        double b0 = 1.0 - b1 - b2;
        const uint32_t *tri = m->faces + 3 * f;
        const float *t0 = m->uvs + 2 * (int64_t)tri[0], *t1 = m->uvs + 2 * (int64_t)tri[1], *t2 = m->uvs + 2 * (int64_t)tri[2];
        *tu = b0 * t0[0] + b1 * t1[0] + b2 * t2[0];
        *tv = b0 * t0[1] + b1 * t1[1] + b2 * t2[1];
    }
    return 1;
}

/* One light, k of the n_sampled (delta lights, then area emitters, then the environment),
 * sampled at p without the selection's probability: pdf is the light's own solid-angle
 * density, and a delta light's L its arriving radiance over its pdf. */
int tr_emitter_sample_light(const tr_scene *s, int32_t k, vec3 p, double u0, double u1, double u2,
                            tr_emitter_sample *out) {
    if (k < s->n_delta_lights) {
        const tr_light *l = &s->lights[s->delta_lights[k]];
        tr_light_sample ls;
        if (!tr_light_sample_at(s, l, p, u1, u2, &ls)) return 0; /* u: a sun's disk (the others ignore it) */
        out->wi = ls.wi;
        out->dist = ls.dist;
        out->L = ls.E;
        out->pdf = 0.0;
        out->delta = 1;
        return 1;
    }
    k -= s->n_delta_lights;
    if (k < s->n_emitters) {
        const tr_area_emitter *e = &s->emitters[k];
        const tr_object *o = &s->objects[e->object];
        vec3 q, nq;
        double qu = 0.0, qv = 0.0, d2c, cone_pdf = 0.0, w[TR_SOLID_ANGLE_TRIS];
        int cone = sees_sphere_cone(s, o, p, &d2c);
        double solid = cone ? 0.0 : mesh_solid_angles(s, e, p, w);
        if (cone) {
            if (!sphere_cone_point(o, p, d2c, u1, u2, &q, &nq, &cone_pdf)) return 0;
        } else if (solid > 0.0) {
            if (!mesh_solid_angle_point(s, e, p, w, solid, u0, u1, u2, &q, &nq, &qu, &qv)) return 0;
            cone_pdf = 1.0 / solid;
            cone = 1;
        } else {
            area_point(s, e, p, u0, u1, u2, &q, &nq, &qu, &qv);
        }
        vec3 to = v3_sub(q, p);
        double d2 = v3_dot(to, to);
        if (!(d2 > 0.0)) return 0;
        double d = sqrt(d2);
        vec3 wi = v3_scale(to, 1.0 / d);
        double cos_l = -v3_dot(nq, wi);
        if (cos_l <= 0.0) return 0; /* one-sided: the back of the emitter is dark */
        out->wi = wi;
        out->dist = d;
        out->L = emitted(s, o, qu, qv, v3_neg(wi));
        out->pdf = cone ? cone_pdf : d2 / (cos_l * e->area);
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
        out->pdf = pdf;
        return 1;
    }
    double z = 1.0 - 2.0 * u1, r = sqrt(tr_fmax(0.0, 1.0 - z * z)), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    out->wi = v3(r * cp, r * sp, z);
    out->L = tr_environment(s, out->wi);
    out->pdf = 1.0 / (4.0 * TR_PI);
    return 1;
}

/* The path tracer's choice of light at p (tr_light_selection_commit below): each light's
 * probability w[k] / total; returns total (0: no light reaches p). */
static double choice_weights(const tr_scene *s, vec3 p, vec3 n, double *w);
static int take_env_share(double *w, int32_t env, double *total);

/* The shading normal the choice bounds by: none where the facing bound is switched off. */
static inline vec3 choice_normal(const tr_scene *s, vec3 n) {
    return (s->estimator_off & TR_EST_FACING) ? v3(0, 0, 0) : n;
}

/* spatial 2: the tree's weight at p (*tree) and the unbounded lights' (their imp; the environment
 * map's *env where it takes half of the choice); returns their total */
static double tree_top(const tr_scene *s, vec3 p, vec3 n, double *tree, double *env) {
    double total = *tree = tr_light_tree_weight(s, p, n);
    *env = 0.0;
    if (!isfinite(total)) { /* p at a point light: the tree alone */
        *tree = 1.0;
        return 1.0;
    }
    for (int32_t j = 0; j < s->n_light_top; ++j) {
        double w = s->light_bounds[s->light_top[j]].imp;
        if (s->light_top[j] == s->env_share) *env = w;
        total += w;
    }
    if (s->env_share >= 0) take_env_share(env, 0, &total);
    return total;
}

static inline double top_weight(const tr_scene *s, int32_t k, double env) {
    return k == s->env_share ? env : s->light_bounds[k].imp;
}

static int32_t choose_in_tree(const tr_scene *s, vec3 p, vec3 n, double u0, double *u_re, double *prob) {
    double wt, we, total = tree_top(s, p, n, &wt, &we);
    if (!(total > 0.0)) return -1;
    double x = u0 * total;
    if (x < wt) {
        double u = x / wt, pt;
        int32_t k = tr_light_tree_sample(s, p, n, &u, &pt);
        if (k < 0) return -1;
        *prob = wt / total * pt;
        *u_re = u;
        return k;
    }
    double acc = wt, at = wt;
    int32_t last = -1;
    for (int32_t j = 0; j < s->n_light_top; ++j) {
        int32_t k = s->light_top[j];
        double w = top_weight(s, k, we);
        if (!(w > 0.0)) continue;
        last = k;
        at = acc;
        if (x < acc + w) break;
        acc += w;
    }
    if (last < 0) return -1; /* (rounding put x past the tree's weight, and nothing else weighs) */
    double w = top_weight(s, last, we);
    *prob = w / total;
    *u_re = tr_clamp((x - at) / w, 0.0, 1.0 - 0x1p-53);
    return last;
}

int32_t tr_light_pick(const tr_scene *s, vec3 p, vec3 n, double u0, double *u_re, double *prob) {
    n = choice_normal(s, n);
    if (s->spatial == 2) return choose_in_tree(s, p, n, u0, u_re, prob);
    if (!s->spatial) { /* by power alone: the first k with cdf[k + 1] > u0 */
        const double *cdf = s->light_cdf;
        int32_t lo = (int32_t)tr_find_interval(cdf, s->n_sampled, u0);
        while (lo > 0 && !(s->light_pmf[lo] > 0.0)) --lo; /* u0 past the last light's rounded end */
        *prob = s->light_pmf[lo];
        *u_re = tr_clamp((u0 - cdf[lo]) / s->light_pmf[lo], 0.0, 1.0 - 0x1p-53);
        return lo;
    }
    double w[TR_SPATIAL_LIGHTS];
    double total = choice_weights(s, p, n, w);
    if (!(total > 0.0)) return -1;
    double x = u0 * total, acc;
    int32_t k = (int32_t)pick_weighted(w, s->n_sampled, x, &acc);
    if (k < 0) return -1;
    *prob = w[k] / total;
    *u_re = tr_clamp((x - acc) / w[k], 0.0, 1.0 - 0x1p-53);
    return k;
}

double tr_light_choice(const tr_scene *s, vec3 p, vec3 n, int32_t k) {
    if (k < 0 || k >= s->n_sampled) return 0.0;
    if (!s->spatial) return s->light_pmf[k];
    n = choice_normal(s, n);
    if (s->spatial == 2) {
        if (!(s->light_pmf[k] > 0.0)) return 0.0;
        double wt, we, total = tree_top(s, p, n, &wt, &we);
        if (!(total > 0.0)) return 0.0;
        if (s->light_bounds[k].kind == TR_LB_INFINITE) return top_weight(s, k, we) / total;
        return wt > 0.0 ? wt / total * tr_light_tree_prob(s, p, n, k) : 0.0;
    }
    double w[TR_SPATIAL_LIGHTS];
    double total = choice_weights(s, p, n, w);
    return total > 0.0 ? w[k] / total : 0.0;
}

int tr_emitter_sample_at(const tr_scene *s, vec3 p, vec3 n, double u0, double u1, double u2, tr_emitter_sample *out) {
    if (s->n_chosen == 0) return 0;
    /* the light is chosen by u1, stretched over the chosen light's share again for the point on
     * it (Mitsuba's and pbrt-v4's sample reuse): each light takes a strip of the stratified
     * (u1, u2) pattern, not a random subset of it as an independent u0 would give it */
    (void)u0;
    double u_re, sel;
    int32_t k = tr_light_pick(s, p, n, u1, &u_re, &sel);
    if (k < 0 || !(sel > 0.0)) return 0;
    if (!tr_emitter_sample_light(s, k, p, 0.5, u_re, u2, out)) return 0;
    if (out->delta) out->L = v3_scale(out->L, 1.0 / sel);
    else out->pdf *= sel;
    return 1;
}

vec3 tr_area_radiance(const tr_scene *s, const tr_hit *hit, vec3 d) {
    const tr_object *o = &s->objects[hit->object];
    if (o->emitter < 0) return v3(0, 0, 0);
    if (!(v3_dot(hit->ng, d) < 0.0)) return v3(0, 0, 0);
    vec3 L = v3_scale(o->radiance, spot_factor(o, v3_neg(d)));
    return o->emit_texture < 0 ? L : v3_mul(L, tr_texture_eval_hit(s, o->emit_texture, hit));
}

double tr_area_pdf(const tr_scene *s, const tr_hit *hit, vec3 origin, vec3 n) {
    const tr_object *o = &s->objects[hit->object];
    if (o->emitter < 0) return 0.0;
    const tr_area_emitter *e = &s->emitters[o->emitter];
    int32_t k = s->n_delta_lights + o->emitter;
    if (!(s->light_pmf[k] > 0.0)) return 0.0;
    double sel = tr_light_choice(s, origin, n, k);
    if (!(sel > 0.0)) return 0.0;
    double d2c;
    if (sees_sphere_cone(s, o, origin, &d2c))
        return sel / (2.0 * TR_PI * cone_one_minus_cos(o->radius * o->radius, d2c));
    double w[TR_SOLID_ANGLE_TRIS], solid = mesh_solid_angles(s, e, origin, w);
    if (solid > 0.0) return sel / solid;
    vec3 to = v3_sub(hit->p, origin);
    double d2 = v3_dot(to, to);
    double cos_l = fabs(v3_dot(hit->ng, v3_normalize(to)));
    if (!(cos_l > 0.0)) return 0.0;
    return sel * d2 / (cos_l * e->area);
}

int tr_emitter_sample_reads(const tr_scene *s) {
    if (s->n_chosen == 0) return 0;
    if (s->n_chosen > 1) return TR_READS_U12; /* u1 chooses the light (tr_emitter_sample_at) */
    int32_t k = 0;
    while (!(s->light_pmf[k] > 0.0)) ++k; /* the one light chosen */
    if (k < s->n_delta_lights) { /* a directional light with a disk reads u1, u2; the others none */
        const tr_light *l = &s->lights[s->delta_lights[k]];
        const tr_light_kind *kind = tr_light_kind_of(l);
        return kind->reads ? kind->reads(l) : 0;
    }
    k -= s->n_delta_lights;
    if (k < s->n_emitters) return TR_READS_U12; /* a mesh's triangle: by u1, reused (area_point) */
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
        const tr_shape_kind *kind = tr_shape_kind_of(o);
        s->failed_object = i; /* what a TR_ERR_INVALID below is about */
        if (!kind->emitter_commit) return TR_ERR_INVALID; /* the binding lets only emitting kinds emit */
        tr_status st = kind->emitter_commit(s, o, e);
        if (st != TR_OK) return st;
        if (!(e->area > 0.0)) return TR_ERR_INVALID;
        o->emitter = s->n_emitters++;
    }
    s->failed_object = -1;
    s->n_sampled = s->n_delta_lights + s->n_emitters + (tr_has_environment(s) ? 1 : 0);
    return TR_OK;
}

/* ---- which light: by estimated power, weighed at the shading point -------------------------
 * The path tracer picks one light per next-event estimate.  Each light has an estimate of the
 * power it sends into the scene (pbrt-v4's PowerLightSampler), the luminance of each colour,
 * with R the radius of the bounding sphere of the scene's bounded objects:
 *   point 4 pi I; spot 2 pi (1 - (cos cutoff + cos beam) / 2) I; projector 4 asin(sin a sin b) I
 *   (a, b its half angles); directional pi R^2 E; area pi A L (L a texture's mean, one-sided);
 *   image environment pi R^2 times the integral of its radiance over the sphere.
 * Up to TR_SPATIAL_LIGHTS lights, the choice at a point p weighs each light by the irradiance it
 * can send to p at normal incidence (times 4 pi, tr_light_bound.imp): a point or spot light
 * 4 pi I / d^2, an emitter 4 pi L A_p / d^2 with A_p its largest projected area (a sphere's
 * pi r^2, a planar emitter's A, a curved mesh's A / 4 as Cauchy's formula gives a convex
 * body's mean), d the distance to its bounding sphere's centre but no less than its radius; a
 * sun 4 pi E; an image environment pi times its radiance integrated over the sphere (4 pi x pi L
 * for a uniform one, its irradiance on a plane); and by 0 where the light cannot reach p: behind a
 * one-sided planar emitter, outside a spot's or projector's cone, inside an emitting sphere
 * (Conty & Kulla 2018's importance, and the leaves of Cycles' and pbrt-v4's light trees, without
 * their tree: every light is weighed).  With more lights, by a walk down the light tree
 * (light_tree.h), chosen beside the unbounded lights by its root's importance (TR_EST_LIGHT_TREE
 * off: by power alone).
 * A constant environment is not light-sampled (probability 0: BSDF sampling finds it, with
 * MIS weight 1), as Cycles does not sample a constant world: uniform directions over the
 * sphere only add noise to a surface's cosine-weighted or glossy sampling.  Whitted's direct
 * light still takes every light, the constant environment too (tr_emitter_sample_light).
 * At a surface that only reflects (tr_material.reflect_only), each bounded light's weight is
 * also times cos(max(0, theta - alpha)), the largest cosine any of its directions can make with
 * the shading normal turned toward the viewer (theta to its bounding sphere's centre, alpha the
 * sphere's angular radius): 0 for a light wholly behind the surface, whose light the BSDF would
 * weigh 0 (TR_EST_FACING off: not).
 * If no light has a positive estimate, every light is chosen uniformly; TR_EST_POWER_SELECT
 * off: uniformly always (Mitsuba's choice). */
static inline double lum(vec3 c) { return tr_luminance(v3(fabs(c.x), fabs(c.y), fabs(c.z))); }

/* The environment map's half of the choice (tr_light_selection_commit says why): its weight
 * w[env] becomes the others' sum, the total doubles; 0 (nothing changed) where the map or the
 * others weigh nothing. */
static int take_env_share(double *w, int32_t env, double *total) {
    double rest = *total - w[env];
    if (!(w[env] > 0.0 && rest > 0.0)) return 0;
    w[env] = rest;
    *total = 2.0 * rest;
    return 1;
}

static double choice_weights(const tr_scene *s, vec3 p, vec3 n, double *w) {
    double total = 0.0;
    for (int32_t k = 0; k < s->n_sampled; ++k) {
        w[k] = s->light_pmf[k] > 0.0 ? tr_light_importance(&s->light_bounds[k], p, n) : 0.0;
        total += w[k];
    }
    if (s->env_share >= 0 && isfinite(total)) take_env_share(w, s->env_share, &total);
    if (!isfinite(total)) { /* p at a point light: that light alone */
        total = 0.0;
        for (int32_t k = 0; k < s->n_sampled; ++k) {
            w[k] = isfinite(w[k]) ? 0.0 : 1.0;
            total += w[k];
        }
    }
    return total;
}

static double scene_radius(const tr_scene *s) {
    double lo[3] = {TR_INF, TR_INF, TR_INF}, hi[3] = {-TR_INF, -TR_INF, -TR_INF};
    for (int32_t i = 0; i < s->n_objects; ++i) {
        const float *b = s->objects[i].bounds;
        int ok = 1;
        for (int a = 0; a < 3; ++a) ok &= isfinite(b[a]) && isfinite(b[a + 3]) && b[a] <= b[a + 3];
        if (!ok || s->objects[i].type == TR_SHAPE_PLANE) continue;
        for (int a = 0; a < 3; ++a) {
            lo[a] = tr_fmin(lo[a], b[a]);
            hi[a] = tr_fmax(hi[a], b[a + 3]);
        }
    }
    if (!(lo[0] <= hi[0])) return 1.0;
    double r = 0.5 * sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                          (hi[2] - lo[2]) * (hi[2] - lo[2]));
    return r > 0.0 && isfinite(r) ? r : 1.0;
}

/* an emitter's mean radiance luminance: its texture's mean over a grid of 16 x 16 points */
static double mean_radiance(const tr_scene *s, const tr_object *o) {
    double L = lum(o->radiance);
    if (o->emit_texture < 0) return L;
    double acc = 0.0;
    for (int j = 0; j < 16; ++j)
        for (int i = 0; i < 16; ++i) acc += lum(v3_mul(o->radiance, tr_texture_eval(s, o->emit_texture, (i + 0.5) / 16, (j + 0.5) / 16)));
    return acc / 256.0;
}

/* A constant environment is left to BSDF sampling where other lights share the choice (Cycles'
 * choice: its uniform samples would take a share of the light choice from lights that need it
 * and break their stratification, and the BSDF's own samples find it well), but light-sampled,
 * as Mitsuba does, where it is the only light: then nothing loses a share, and multiple
 * importance sampling between the BSDF and the uniform sphere helps where the BSDF finds the
 * world rarely (a rough dielectric reflecting it with probability F: Mitsuba's bsdf_spheres under
 * a constant world, per-sample error 1.22x Mitsuba's left to BSDF sampling, 1.005x sampled). */
static int constant_light_sampled(const tr_scene *s) {
    return (s->estimator_off & TR_EST_CONSTANT_BSDF) || s->n_delta_lights + s->n_emitters == 0;
}

static tr_light_bound light_bound(const tr_scene *s, int32_t k, double R) {
    tr_light_bound b;
    memset(&b, 0, sizeof b);
    if (k < s->n_delta_lights) {
        const tr_light *l = &s->lights[s->delta_lights[k]];
        double I = lum(l->intensity);
        b.c = l->position;
        b.axis = l->direction;
        b.kind = TR_LB_OMNI;
        b.imp = 4.0 * TR_PI * I; /* 4 pi I / d^2 at distance d */
        tr_light_kind_of(l)->bound(l, I, R, &b); /* a delta kind's power and reach (lights/<kind>.c) */
        return b;
    }
    k -= s->n_delta_lights;
    if (k < s->n_emitters) {
        const tr_area_emitter *e = &s->emitters[k];
        const tr_object *o = &s->objects[e->object];
        double L = mean_radiance(s, o);
        if (!v3_is_zero(o->spot_axis)) /* a spot cone sends about its solid angle's share */
            L *= 0.5 * (1.0 - o->spot_cos_cutoff);
        b.phi = TR_PI * e->area * L;
        b.imp = 4.0 * TR_PI * L * 0.25 * e->area; /* a curved emitter's mean projected area A / 4 */
        b.kind = TR_LB_OMNI;
        const float *bb = o->bounds;
        vec3 lo = v3(bb[0], bb[1], bb[2]), hi = v3(bb[3], bb[4], bb[5]);
        b.c = v3_scale(v3_add(lo, hi), 0.5);
        b.r = 0.5 * v3_length(v3_sub(hi, lo)) * (1.0 + 1e-6);
        const tr_shape_kind *kind = tr_shape_kind_of(o);
        if (kind->emitter_bound) kind->emitter_bound(s, e, &b);
        if (b.kind == TR_LB_PLANE) b.imp = 4.0 * TR_PI * L * e->area; /* seen face on: all of A */
        if (!isfinite(b.r) || !isfinite(v3_dot(b.c, b.c))) { /* no usable bounds: the same weight everywhere */
            b.kind = TR_LB_INFINITE;
            b.imp /= R * R;
        }
        return b;
    }
    const tr_background *bg = &s->background;
    b.kind = TR_LB_INFINITE;
    if (!bg->cdf) { /* a constant: found by BSDF sampling, or (the only light, or switched off) its power */
        if (constant_light_sampled(s)) {
            double integral = 4.0 * TR_PI * lum(tr_environment(s, v3(0, 0, 1)));
            b.phi = TR_PI * R * R * integral;
            b.imp = TR_PI * integral;
        }
        return b;
    }
    /* row_cdf sums luminance x sin theta over the W x H cells of 2 pi^2 / (W H) (background.c) */
    double integral = bg->strength * bg->row_cdf[bg->cdf_h] * 2.0 * TR_PI * TR_PI / ((double)bg->cdf_w * bg->cdf_h);
    b.phi = TR_PI * R * R * integral;
    b.imp = TR_PI * integral;
    return b;
}

tr_status tr_light_selection_commit(tr_scene *s) {
    int32_t n = s->n_sampled;
    s->light_pmf = calloc((size_t)(n > 0 ? n : 1), sizeof(double));
    s->light_cdf = calloc((size_t)n + 1, sizeof(double));
    s->light_bounds = calloc((size_t)(n > 0 ? n : 1), sizeof(tr_light_bound));
    if (!s->light_pmf || !s->light_cdf || !s->light_bounds) return TR_ERR_NOMEM;
    double R = scene_radius(s), total = 0.0;
    int by_power = !(s->estimator_off & TR_EST_POWER_SELECT);
    int constant_env = tr_has_environment(s) && !s->background.cdf && !constant_light_sampled(s);
    for (int32_t k = 0; k < n; ++k) {
        tr_light_bound *b = &s->light_bounds[k];
        *b = light_bound(s, k, R);
        if (!(isfinite(b->phi) && b->phi > 0.0)) b->phi = 0.0;
        s->light_pmf[k] = by_power ? b->phi : 0.0;
        total += s->light_pmf[k];
    }
    if (!(total > 0.0) || !isfinite(total)) { /* nothing to weigh by: uniform (the constant apart) */
        by_power = 0;
        total = 0.0;
        for (int32_t k = 0; k < n; ++k) {
            s->light_pmf[k] = constant_env && k == n - 1 ? 0.0 : 1.0;
            total += s->light_pmf[k];
        }
    }
    /* An environment map takes half of the choice, the other lights share the rest by their
     * importance, as pbrt-v4's BVH light sampler gives its infinite lights a share against the
     * tree.  Power and importance estimate a light's mean contribution, but the variance-optimal
     * odds follow the root of each light's second moment: a point light's estimate is exact up to
     * its visibility, a map's samples spread over the whole sphere (half of them under any
     * surface's horizon, its cosine unweighted, its texels' colour) and are the noisiest per
     * sample, and more so under a stratified sampler, whose gain grows with a light's sample
     * count.  Measured on Mitsuba's bsdf_spheres scenes (an area light, a point light and a map):
     * relMSE at 16 spp 0.5-0.8x of the choice by importance alone; scenes without a map unchanged. */
    s->env_share = -1;
    int32_t env = s->n_delta_lights + s->n_emitters;
    if (by_power && env < n && s->background.cdf && !(s->estimator_off & TR_EST_ENV_SHARE) && n > 1 &&
        take_env_share(s->light_pmf, env, &total))
        s->env_share = env;
    s->n_chosen = 0;
    for (int32_t k = 0; k < n; ++k) {
        s->light_pmf[k] = total > 0.0 ? s->light_pmf[k] / total : 0.0;
        s->light_cdf[k + 1] = s->light_cdf[k] + s->light_pmf[k];
        s->n_chosen += s->light_pmf[k] > 0.0;
    }
    /* one light to choose: its odds are 1 wherever it can reach p, and where it cannot the
     * sample's own zero (the BSDF below the horizon, a one-sided emitter's back) skips its shadow
     * ray as the importance's zero did, so no importance is computed (2 % of a one-light render) */
    s->spatial = by_power && n <= TR_SPATIAL_LIGHTS && s->n_chosen > 1 ? 1 : 0;
    if (by_power && n > TR_SPATIAL_LIGHTS && !(s->estimator_off & TR_EST_LIGHT_TREE)) {
        s->light_top = malloc(sizeof(int32_t) * (size_t)n);
        if (!s->light_top) return TR_ERR_NOMEM;
        s->n_light_top = 0;
        for (int32_t k = 0; k < n; ++k)
            if (s->light_pmf[k] > 0.0 && s->light_bounds[k].kind == TR_LB_INFINITE) s->light_top[s->n_light_top++] = k;
        tr_status st = tr_light_tree_build(s);
        if (st != TR_OK) return st;
        s->spatial = 2;
    }
    return TR_OK;
}
