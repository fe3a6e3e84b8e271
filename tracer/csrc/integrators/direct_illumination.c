/* direct_illumination.c: the lecture's directIllumination(hit).
 *
 *   color = emission + ka * base * La
 *   for each light L, for each of its samples:
 *       cast a shadow ray toward the sample (whitted only)
 *       if not shadowed: color += diffuse + specular terms (material.h)
 *   and likewise one sample of each area emitter, its radiance / pdf as the light's intensity
 *
 * Surfaces are shaded two-sided: the normals are turned toward the viewer, and
 * a light behind the geometric surface contributes nothing.  Shadow rays treat
 * every surface as opaque (glass too, as Mitsuba's ray_test does).
 */
#include "../bsdf.h"
#include "../emitter.h"
#include "../integrator.h"
#include "../light.h"
#include "../material.h"
#include "../shape.h"

void tr_sampler_2d(tr_sampler *s, uint32_t dim, uint32_t sub, uint32_t subcount, double *u,
                   double *v) {
    if (s->independent) {
        *u = tr_rng_1d(&s->rng);
        *v = tr_rng_1d(&s->rng);
        return;
    }
    if (s->sobol) { /* the count x subcount points of one sequence */
        tr_sobol_2d(s->index * subcount + sub, s->pixel_key, dim, &s->rng, u, v);
        return;
    }
    if (subcount == 1) {
        tr_sample_2d(s->index, s->count, s->nx, s->ny, s->inv_nx, s->inv_ny, s->pixel_key, dim, &s->rng, u, v);
        return;
    }
    uint32_t n = s->count * subcount, nx, ny;
    tr_strata(n, &nx, &ny);
    tr_sample_2d(s->index * subcount + sub, n, nx, ny, 1.0 / nx, 1.0 / ny, s->pixel_key, dim, &s->rng, u, v);
}

vec3 tr_direct_illumination(const tr_scene *s, const tr_hit *hit, vec3 wo, int shadows,
                            tr_sampler *smp, int first_hit) {
    const tr_object *obj = &s->objects[hit->object];
    const tr_material *m = &s->materials[obj->material];
    vec3 base = tr_material_base_color(s, m, hit);
    vec3 ng = hit->ng, n = hit->ns;
    if (v3_dot(ng, wo) < 0.0) {
        ng = v3_neg(ng);
        n = v3_neg(n);
    }
    vec3 color = v3_add(m->emission, v3_scale(v3_mul(base, s->ambient), m->ambient));
    if (m->diffuse == 0.0 && v3_is_zero(m->specular)) return color;
    for (int32_t li = 0; li < s->n_lights; ++li) {
        const tr_light *l = &s->lights[li];
        int ns = l->samples > 0 ? l->samples : 1;
        int area = !tr_light_kind_of(l)->delta; /* an extent: average `samples` points of it */
        if (!area) ns = 1;
        vec3 sum = v3(0, 0, 0);
        for (int k = 0; k < ns; ++k) {
            double u1 = 0.5, u2 = 0.5;
            if (area) {
                if (first_hit) {
                    tr_sampler_2d(smp, 2 + (uint32_t)li, (uint32_t)k, (uint32_t)ns, &u1, &u2);
                } else {
                    u1 = tr_rng_1d(&smp->rng);
                    u2 = tr_rng_1d(&smp->rng);
                }
            }
            tr_light_sample ls;
            if (!tr_light_sample_at(s, l, hit->p, u1, u2, &ls)) continue;
            if (v3_dot(ng, ls.wi) <= 0.0) continue; /* light below the surface */
            if (shadows) {
                tr_ray sr;
                sr.o = tr_offset_origin(hit->p, ng, ls.wi, hit->err);
                sr.d = ls.wi;
                sr.tmin = 0.0;
                /* stop just short of the light sample; lights are not geometry */
                sr.tmax = isfinite(ls.dist) ? ls.dist * (1.0 - 1e-9) : TR_INF;
                if (tr_occluded(s, &sr)) continue;
            }
            sum = v3_add(sum, tr_phong_shade(m, base, n, wo, ls.wi, ls.E));
        }
        color = v3_add(color, v3_scale(sum, 1.0 / ns));
    }
    /* the physically based scene's area emitters (a Blender light with a radius or a size is
     * one), each sampled once like the jittered lights: its radiance over the sample's
     * solid-angle pdf is the intensity arriving, the E a point light of the same power gives
     * (I / r^2 = the emitter's radiance integrated over the solid angle it subtends) */
    for (int32_t e = 0; e < s->n_emitters; ++e) {
        double xi = tr_rng_1d(&smp->rng), u1, u2;
        if (first_hit) {
            tr_sampler_2d(smp, 2 + (uint32_t)(s->n_lights + e), 0, 1, &u1, &u2);
        } else {
            u1 = tr_rng_1d(&smp->rng);
            u2 = tr_rng_1d(&smp->rng);
        }
        tr_emitter_sample es;
        if (!tr_emitter_sample_light(s, s->n_delta_lights + e, hit->p, xi, u1, u2, &es)) continue;
        if (!(es.pdf > 0.0) || v3_dot(ng, es.wi) <= 0.0) continue;
        if (shadows) {
            tr_ray sr;
            sr.o = tr_offset_origin(hit->p, ng, es.wi, hit->err);
            sr.d = es.wi;
            sr.tmin = 0.0;
            sr.tmax = es.dist * (1.0 - 1e-7);
            if (tr_occluded(s, &sr)) continue;
        }
        color = v3_add(color, tr_phong_shade(m, base, n, wo, es.wi, v3_scale(es.L, 1.0 / es.pdf)));
    }
    return color;
}

/* Light k's sample at recursion depth `depth`: stratified (a 1-D number that picks a mesh
 * emitter's triangle, a 2-D point on it) for the first TR_PATH_STRATA depths, each light and
 * depth its own dimensions, above every dimension the others use; independent beyond, and
 * with the independent sampler (in the order xi, u1, u2). */
#define TR_DIRECT_PBR_DIM 0x40000000u
static void direct_pbr_numbers(tr_sampler *smp, int32_t k, int depth, double *xi, double *u1, double *u2) {
    if (smp->independent || depth >= TR_PATH_STRATA) {
        *xi = tr_rng_1d(&smp->rng);
        *u1 = tr_rng_1d(&smp->rng);
        *u2 = tr_rng_1d(&smp->rng);
        return;
    }
    uint32_t dim = TR_DIRECT_PBR_DIM + 2u * ((uint32_t)k * TR_PATH_STRATA + (uint32_t)depth);
    *xi = tr_sampler_1d(smp, dim);
    tr_sampler_2d(smp, dim + 1, 0, 1, u1, u2);
}

vec3 tr_direct_pbr(const tr_scene *s, const tr_hit *hit, vec3 wo, tr_sampler *smp, int depth) {
    const tr_material *m = &s->materials[s->objects[hit->object].material];
    if (!tr_bsdf_has_smooth(m)) return v3(0, 0, 0);
    /* the lights one by one, each sampled once (xi picks a mesh emitter's triangle) */
    int32_t n = tr_emitter_count(s);
    vec3 sum = v3(0, 0, 0);
    for (int32_t k = 0; k < n; ++k) {
        tr_emitter_sample es;
        double xi, u1, u2;
        direct_pbr_numbers(smp, k, depth, &xi, &u1, &u2);
        if (!tr_emitter_sample_light(s, k, hit->p, xi, u1, u2, &es)) continue;
        vec3 f = tr_bsdf_eval(s, m, hit, wo, es.wi);
        if (v3_is_zero(f) || v3_is_zero(es.L)) continue;
        tr_ray sr;
        sr.o = tr_offset_origin(hit->p, hit->ng, es.wi, hit->err);
        sr.d = es.wi;
        sr.tmin = 0.0;
        sr.tmax = isfinite(es.dist) ? es.dist * (1.0 - 1e-7) : TR_INF;
        if (tr_occluded(s, &sr)) continue;
        vec3 c = es.delta ? v3_mul(f, es.L) : v3_scale(v3_mul(f, es.L), 1.0 / es.pdf);
        sum = v3_add(sum, c);
    }
    return sum;
}
