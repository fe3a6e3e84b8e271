/* path.c: unidirectional path tracing with next-event estimation and multiple
 * importance sampling (power heuristic), Russian roulette, and Mitsuba 3's meaning of
 * max_depth: 1 shows only emitters seen directly, 2 adds direct illumination, and so on
 * (the path stops once depth + 1 >= max_depth; a value < 0 means no limit).
 *
 * At every vertex: add the emission hit (MIS-weighted against the light sampling that
 * could have found it, unless the previous bounce was a delta lobe); if the material has
 * a smooth lobe, sample one light uniformly and add its contribution through a shadow
 * ray (MIS-weighted against BSDF sampling, unless the light is a delta light); sample
 * the BSDF to continue.  From rr_depth on, continue with probability
 * q = min(max(throughput) eta^2, 0.95) and divide by q (unbiased).
 *
 * Cycles' Light Paths settings (tr_integrator_settings): a path stops once it has taken more
 * bounces of one lobe kind (diffuse, glossy, transmission, transparent: tr_bsdf_sample.kind) than
 * that kind's limit (the vertex the last allowed bounce reaches is still lit); and a contribution
 * whose channel sum exceeds the clamp (clamp_direct for emission seen by the camera and light
 * reaching it after one bounce, NEE at the first hit included; clamp_indirect for the rest) is
 * scaled down to it, as Cycles clamps samples (biased: off by default).  With transparent_shadows
 * a shadow ray passes each mask it meets (up to the transparent bounce limit, else
 * TR_SHADOW_PASSES), its light scaled by 1 - opacity there, as Cycles' transparent shadows (the
 * expected value of passing with probability 1 - opacity, as a path does); otherwise a mask blocks
 * it, as in Mitsuba.
 *
 * Interiors (tr_object.absorption): a path that crosses the surface of an object with an absorbing
 * interior (a refraction, or a mask's transparent part) is inside it until it crosses that object's
 * surface again, and its throughput keeps exp(-sigma_a t) of each length t it travels there
 * (Beer-Lambert; Cycles' Volume Absorption); a shadow ray from inside keeps as much of its light, and
 * one that passes masks counts the interiors it crosses.  One interior at a time: entering a second
 * object inside the first leaves the first, and the camera starts outside every interior.
 */
#include "../bsdf.h"
#include "../emitter.h"
#include "../integrator.h"
#include "../shape.h"

/* Every bounce's light and BSDF samples and its Russian roulette come from the sampler: with
 * the stratified sampler each bounce's light choice, light point, lobe choice, BSDF direction and
 * roulette is a dimension of its own,
 * stratified over the pixel's samples and decorrelated from the others by its own permutation
 * (rng.h; the padding of Cycles' and Mitsuba's low-discrepancy samplers, each pair of
 * dimensions in the correlated multi-jittered arrangement; with Sobol' each a scrambled
 * sequence of its own), so direct light converges faster than with independent numbers.  The
 * dimensions, for the bounce at depth d: TR_PATH_DIM + 4 d + 0 (the light's u0), + 1 (its (u1, u2)),
 * + 2 (the BSDF's u0), + 3 (its (u1, u2)), and TR_PATH_RR_DIM + d (the roulette after it); from
 * depth TR_PATH_LD_DEPTH on (far past any path's length) independent numbers.  The independent
 * sampler draws the same numbers as the stratified one, in the same order. */
#define TR_PATH_DIM 64 /* below: the pixel, lens and classic lights' dimensions */
#define TR_PATH_RR_DIM 0x20000000u
#define TR_PATH_LD_DEPTH (1 << 26) /* TR_PATH_DIM + 4 d stays below TR_PATH_RR_DIM */

/* u0 (which light, which lobe) and (u1, u2) (where on it, which direction) of a bounce's light
 * (bsdf = 0) or BSDF (bsdf = 1) sample; each its own dimension (u0 the first of a pair).  reads
 * (TR_READS_U0, TR_READS_U12) says which the consumer reads: the others are not formed (their
 * hash and permutations are most of a stratified number's cost) and are left at 1/2, but their
 * random numbers are still drawn, so the stream, and every number after, is the same. */
static inline void bounce_3d(tr_sampler *smp, int64_t depth, int bsdf, int reads, double *u0, double *u1,
                             double *u2) {
    if (smp->independent || depth >= TR_PATH_LD_DEPTH) {
        *u0 = tr_rng_1d(&smp->rng);
        *u1 = tr_rng_1d(&smp->rng);
        *u2 = tr_rng_1d(&smp->rng);
        return;
    }
    uint32_t dim = TR_PATH_DIM + 4 * (uint32_t)depth + 2 * (uint32_t)bsdf;
    if (reads & TR_READS_U0) {
        *u0 = tr_sampler_1d(smp, dim);
    } else {
        tr_rng_skip(&smp->rng, 1); /* tr_sample_1d's one number */
        *u0 = 0.5;
    }
    if (reads & TR_READS_U12) {
        tr_sampler_2d(smp, dim + 1, 0, 1, u1, u2);
    } else {
        tr_rng_skip(&smp->rng, 2); /* tr_sample_2d's two */
        *u1 = *u2 = 0.5;
    }
}

#define TR_SHADOW_PASSES 64

/* exp(-sigma t) per channel (t may be infinite: a channel that does not absorb keeps 1) */
static inline double beer_lambert1(double sigma, double t) { return sigma > 0.0 ? exp(-sigma * t) : 1.0; }
static inline vec3 beer_lambert(vec3 sigma, double t) {
    return v3(beer_lambert1(sigma.x, t), beer_lambert1(sigma.y, t), beer_lambert1(sigma.z, t));
}

/* The interior a ray is in once it crosses the surface of `object` from the interior `inside`: the
 * object's own if it has one and the ray was not in it, none if it was; `inside` for an object
 * without one. */
static inline int32_t interior_across(const tr_scene *s, int32_t inside, int32_t object) {
    if (v3_is_zero(s->objects[object].absorption)) return inside;
    return inside == object ? -1 : object;
}

/* The interior a ray leaving the hit toward wi travels in (wo toward the viewer): across the
 * surface where wi is on the other side of it than wo (the sides tested only at an object with an
 * interior). */
static inline int32_t interior_toward(const tr_scene *s, int32_t inside, const tr_hit *hit, vec3 wo, vec3 wi) {
    if (v3_is_zero(s->objects[hit->object].absorption) || !(v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) < 0.0))
        return inside;
    return interior_across(s, inside, hit->object);
}

/* The fraction of a shadow ray's light that passes the masks on its way (0: something opaque), per
 * channel, and the interiors it crosses: it starts in the interior of object `inside` (-1: none). */
static vec3 shadow_transmittance(const tr_scene *s, const tr_ray *sr, int max_passes, int32_t inside) {
    tr_ray r = *sr;
    int finite = isfinite(r.tmax);
    vec3 end = finite ? v3_madd(r.o, r.d, r.tmax) : v3(0, 0, 0);
    vec3 T = v3(1, 1, 1);
    double len = v3_length(r.d);
    for (int pass = 0; pass <= max_passes; ++pass) {
        tr_hit hit;
        int got = tr_intersect(s, &r, &hit);
        if (inside >= 0) /* the way to the hit (or to the light) inside an absorbing interior */
            T = v3_mul(T, beer_lambert(s->objects[inside].absorption, (got ? hit.t : r.tmax) * len));
        if (!got) return T;
        const tr_object *obj = &s->objects[hit.object];
        if (!obj->light) {    /* lights cast no shadow (tr_occluded) */
            const tr_material *m = &s->materials[obj->material];
            if (m->opacity_texture < 0) return v3(0, 0, 0);
            T = v3_scale(T, 1.0 - tr_bsdf_opacity(s, m, &hit));
            if (!(v3_max_comp(T) > 0.0)) return v3(0, 0, 0);
            inside = interior_across(s, inside, hit.object);
        }
        r.o = tr_offset_origin(hit.p, hit.ng, r.d, hit.err);
        r.tmin = 0.0;
        r.tmax = finite ? v3_dot(v3_sub(end, r.o), r.d) / v3_dot(r.d, r.d) : TR_INF;
        if (finite && !(r.tmax > 0.0)) return T;
    }
    return v3(0, 0, 0);
}

/* the factor that scales c so its channel sum is at most `limit` (0: no clamp) */
static inline double clamp_scale(vec3 c, double limit) {
    if (limit > 0.0) {
        double sum = fabs(c.x) + fabs(c.y) + fabs(c.z);
        if (sum > limit) return limit / sum;
    }
    return 1.0;
}
static inline vec3 add_clamped(vec3 L, vec3 c, double limit) { return v3_add(L, v3_scale(c, clamp_scale(c, limit))); }

/* a / b per channel, 0 where b is 0 */
static inline vec3 v3_ratio(vec3 a, vec3 b) {
    return v3(b.x != 0.0 ? a.x / b.x : 0.0, b.y != 0.0 ? a.y / b.y : 0.0, b.z != 0.0 ? a.z / b.z : 0.0);
}

static inline double mis(double a, double b) {
    a *= a;
    b *= b;
    return a + b > 0.0 ? a / (a + b) : 0.0;
}

vec3 tr_path(const tr_scene *s, tr_ray ray, const tr_integrator_settings *set, tr_sampler *smp, tr_aov *aov) {
    vec3 L = v3(0, 0, 0), beta = v3(1, 1, 1);
    double prev_pdf = 0.0, eta2 = 1.0;
    int prev_delta = 1;
    int64_t max_depth = set->max_depth < 0 ? INT64_MAX : set->max_depth;
    vec3 mis_o = ray.o; /* where the path last scattered: emitter pdfs are measured from there */
    vec3 mis_n = v3(0, 0, 0); /* and the normal its light choice weighed lights by */
    int passes = 0;     /* lights passed through (they are transparent; no bounce) */
    int bounces[TR_LOBE_KINDS] = {0}; /* bounces taken of each lobe kind */
    tr_shading shading; /* the closures of this vertex's material, computed once (bsdf.h) */
    /* the light passes (tr_aov.split): the first hit's lobe shares of the sampled direction, and
     * L when the first hit's own light was added (L0) and once one bounce's was (L1) */
    int split = aov && aov->split, attributed = 0, have_L1 = 0;
    int32_t inside = -1; /* the object whose absorbing interior the path is in (-1: none) */
    vec3 share[3], L0 = v3(0, 0, 0), L1 = v3(0, 0, 0);
    for (int64_t depth = 0;; ++depth) {
        /* light arriving along this ray reaches the camera directly or after one bounce */
        double clamp_here = depth <= 1 ? set->clamp_direct : set->clamp_indirect;
        tr_hit hit;
        int got = depth == 0 ? tr_intersect_camera(s, &ray, &hit) : tr_intersect(s, &ray, &hit);
        if (inside >= 0) { /* Beer-Lambert along the way inside; an interior left open absorbs all */
            if (!got) break;
            beta = v3_mul(beta, beer_lambert(s->objects[inside].absorption, hit.t * v3_length(ray.d)));
            if (v3_is_zero(beta)) break;
        }
        if (!got) {
            if (tr_has_environment(s) && !(depth == 0 && (set->transparent || set->hide_emitters))) {
                double w = prev_delta ? 1.0 : mis(prev_pdf, tr_environment_pdf(s, mis_o, mis_n, ray.d));
                vec3 c = v3_scale(v3_mul(beta, tr_environment(s, ray.d)), w);
                L = add_clamped(L, c, clamp_here);
                if (depth == 0 && aov) aov->environment = v3_add(aov->environment, c);
            }
            break;
        }
        tr_shading_reset(&shading);
        hit.shading = &shading;
        const tr_object *obj = &s->objects[hit.object];
        if (depth == 0 && !obj->light) tr_fill_aov(s, &hit, aov);
        const tr_material *m = &s->materials[obj->material];
        vec3 Le = depth == 0 && set->hide_emitters ? v3(0, 0, 0) : tr_area_radiance(s, &hit, ray.d);
        if (!v3_is_zero(Le)) {
            double w = prev_delta ? 1.0 : mis(prev_pdf, tr_area_pdf(s, &hit, mis_o, mis_n));
            vec3 c = v3_scale(v3_mul(beta, Le), w);
            L = add_clamped(L, c, clamp_here);
            if (depth == 0 && aov) aov->emission = v3_add(aov->emission, c);
        }
        if (obj->light) { /* a light: on through it, the same bounce */
            if (++passes > TR_LIGHT_PASSES) break;
            tr_pass_through(&ray, &hit);
            --depth;
            continue;
        }
        if (depth == 1 && !have_L1) { /* the light one bounce brought is in */
            L1 = L;
            have_L1 = 1;
        }
        if (depth + 1 >= max_depth || !tr_material_is_pbr(m)) break;
        vec3 wo = v3_neg(ray.d);
        /* a reflecting surface's light choice skips lights behind it (emitter.h) */
        vec3 choice_n = tr_bsdf_facing_normal(s, m, &hit, wo);
        if (tr_bsdf_has_smooth(m)) {
            tr_emitter_sample es;
            double u0, u1, u2;
            bounce_3d(smp, depth, 0, s->light_reads, &u0, &u1, &u2);
            if (tr_emitter_sample_at(s, hit.p, choice_n, u0, u1, u2, &es)) {
                vec3 lobes[3];
                int split_here = split && depth == 0;
                vec3 f = split_here ? tr_bsdf_eval_split(s, m, &hit, wo, es.wi, lobes) : tr_bsdf_eval(s, m, &hit, wo, es.wi);
                if (!v3_is_zero(f) && !v3_is_zero(es.L)) {
                    tr_ray sr;
                    sr.o = tr_offset_origin(hit.p, hit.ng, es.wi, hit.err);
                    sr.d = es.wi;
                    sr.tmin = 0.0;
                    sr.tmax = isfinite(es.dist) ? es.dist * (1.0 - 1e-7) : TR_INF;
                    vec3 T = v3(1, 1, 1);
                    int32_t in = interior_toward(s, inside, &hit, wo, es.wi); /* where the shadow ray starts */
                    if (tr_occluded(s, &sr)) {
                        int limit = set->lobe_limit[TR_LOBE_TRANSPARENT];
                        T = set->transparent_shadows
                                ? shadow_transmittance(s, &sr, limit >= 0 && limit < TR_SHADOW_PASSES ? limit : TR_SHADOW_PASSES, in)
                                : v3(0, 0, 0);
                    } else if (in >= 0) {
                        T = beer_lambert(s->objects[in].absorption, es.dist);
                    }
                    if (v3_max_comp(T) > 0.0) {
                        /* light sampled here arrives after depth + 1 bounces */
                        double clamp_nee = depth == 0 ? set->clamp_direct : set->clamp_indirect;
                        vec3 Lt = v3_mul(es.L, T);
                        double k = es.delta ? 1.0 : mis(es.pdf, tr_bsdf_pdf(s, m, &hit, wo, es.wi)) / es.pdf;
                        vec3 c = v3_scale(v3_mul(beta, v3_mul(f, Lt)), k);
                        double cs = clamp_scale(c, clamp_nee);
                        L = v3_add(L, v3_scale(c, cs));
                        if (split_here)
                            for (int j = 0; j < 3; ++j)
                                aov->light[j][0] = v3_add(aov->light[j][0], v3_scale(v3_mul(beta, v3_mul(lobes[j], Lt)), k * cs));
                    }
                }
            }
        }
        tr_bsdf_sample bs;
        double u0, u1, u2;
        bounce_3d(smp, depth, 1, m->draw_reads, &u0, &u1, &u2);
        if (!tr_bsdf_draw(s, m, &hit, wo, u0, u1, u2, &bs)) break;
        if (split && depth == 0 && !bs.null) { /* the first hit's lobes share what follows */
            attributed = 1;
            L0 = L;
            if (bs.delta) {
                for (int j = 0; j < 3; ++j) share[j] = v3(0, 0, 0);
                if (bs.kind < 3) share[bs.kind] = v3(1, 1, 1);
            } else {
                vec3 lobes[3], f = tr_bsdf_eval_split(s, m, &hit, wo, bs.wi, lobes);
                for (int j = 0; j < 3; ++j) share[j] = v3_ratio(lobes[j], f);
            }
            /* the colour is the lobes' albedo as Cycles gives it, energy: a refraction's radiance
             * scaling 1 / eta^2 (bsdf.h) left out, so the transmission light passes carry it */
            for (int j = 0; j < 3; ++j)
                aov->color[j] = v3_add(aov->color[j], v3_scale(v3_mul(bs.weight, share[j]),
                                                               j == TR_LOBE_TRANSMISSION ? bs.eta * bs.eta : 1.0));
        }
        if (set->lobe_limit[bs.kind] >= 0 && ++bounces[bs.kind] > set->lobe_limit[bs.kind]) break;
        inside = interior_toward(s, inside, &hit, wo, bs.wi);
        beta = v3_mul(beta, bs.weight);
        if (v3_is_zero(beta) || !isfinite(beta.x + beta.y + beta.z)) break;
        prev_delta = bs.delta;
        prev_pdf = bs.pdf;
        eta2 *= bs.eta * bs.eta;
        ray.o = tr_offset_origin(hit.p, hit.ng, bs.wi, hit.err);
        ray.d = bs.wi;
        ray.tmin = 0.0;
        ray.tmax = TR_INF;
        mis_o = ray.o;
        mis_n = choice_n;
        if (depth + 1 >= set->rr_depth) {
            double q = tr_fmin(v3_max_comp(beta) * eta2, 0.95);
            double u = depth < TR_PATH_LD_DEPTH ? tr_sampler_1d(smp, TR_PATH_RR_DIM + (uint32_t)depth) : tr_rng_1d(&smp->rng);
            if (!(u < q)) break;
            beta = v3_scale(beta, 1.0 / q);
        }
    }
    if (attributed) {
        if (!have_L1) L1 = L;
        for (int j = 0; j < 3; ++j) {
            aov->light[j][0] = v3_add(aov->light[j][0], v3_mul(share[j], v3_sub(L1, L0)));
            aov->light[j][1] = v3_add(aov->light[j][1], v3_mul(share[j], v3_sub(L, L1)));
        }
    }
    return L;
}
