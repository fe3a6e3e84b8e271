/* whitted.c: Whitted ray tracing, the lecture's trace(ray).
 *
 *   color trace(ray):
 *     hit = intersectScene(ray)
 *     if no hit: return background(ray)
 *     color = directIllumination(hit)
 *     if reflective:   color += c_refl  * trace(reflected ray)
 *     if transmissive: color += c_trans * trace(refracted ray)
 *     return color
 *
 * Stopping: at max_depth recursive bounces, and when a branch's contribution
 * (the product of the weights that led to it, max over RGB) is at most
 * min_contribution.  Refraction uses the material's ior against a surrounding
 * index of 1; the side is told by the geometric normal (entering when the ray
 * meets the outward normal).  With Fresnel enabled the transmissive weight kt
 * is split into kt F (added to reflection) and kt (1 - F); at total internal
 * reflection all of kt goes to the reflected ray, whatever the Fresnel mode.
 */
#include "../background.h"
#include "../bsdf.h"
#include "../emitter.h"
#include "../integrator.h"
#include "../material.h"
#include "../shape.h"

static vec3 shade(const tr_scene *s, tr_ray ray, const tr_hit *hitp, const tr_integrator_settings *set,
                  tr_sampler *smp, tr_aov *aov, int depth, vec3 weight);

static vec3 trace(const tr_scene *s, tr_ray ray, const tr_integrator_settings *set, tr_sampler *smp,
                  tr_aov *aov, int depth, vec3 weight) {
    tr_hit hit;
    vec3 through = v3(0, 0, 0); /* emission of the lights passed through on the way */
    for (int passes = 0;; ++passes) {
        if (!(depth == 0 ? tr_intersect_camera(s, &ray, &hit) : tr_intersect(s, &ray, &hit)))
            return depth == 0 && set->transparent ? through : v3_add(through, tr_background_eval(s, ray.d));
        if (!s->objects[hit.object].light) break;
        through = v3_add(through, tr_area_radiance(s, &hit, ray.d)); /* a light: on through it */
        if (passes >= TR_LIGHT_PASSES) return through;
        tr_pass_through(&ray, &hit);
    }
    if (depth == 0) tr_fill_aov(s, &hit, aov);
    return v3_add(through, shade(s, ray, &hit, set, smp, aov, depth, weight));
}

static vec3 shade(const tr_scene *s, tr_ray ray, const tr_hit *hitp, const tr_integrator_settings *set,
                  tr_sampler *smp, tr_aov *aov, int depth, vec3 weight) {
    tr_hit hit = *hitp;
    const tr_material *m = &s->materials[s->objects[hit.object].material];
    if (tr_material_is_pbr(m)) {
        /* physically based: emission, direct light on the smooth lobes, delta lobes recurse */
        vec3 wo = v3_neg(ray.d);
        vec3 color = v3_add(tr_area_radiance(s, &hit, ray.d), tr_direct_pbr(s, &hit, wo, smp, depth));
        /* the kind's deterministic branches (bsdf.h): a conductor's mirror, a dielectric's reflection
         * and refraction weighted by F and (1 - F) / eta^2, a smooth plastic's coat */
        tr_bsdf_branches br;
        if (depth >= set->max_depth || !tr_bsdf_branches_at(s, m, &hit, wo, &br)) return color;
        for (int branch = 0; branch < br.n; ++branch) {
            vec3 wi = br.wi[branch], w = br.weight[branch];
            vec3 ww = v3_mul(weight, w);
            if (!(v3_max_comp(ww) > set->min_contribution)) continue;
            tr_ray r;
            r.d = wi;
            r.o = tr_offset_origin(hit.p, hit.ng, r.d, hit.err);
            r.tmin = 0.0;
            r.tmax = TR_INF;
            color = v3_add(color, v3_mul(w, trace(s, r, set, smp, aov, depth + 1, ww)));
        }
        return color;
    }
    vec3 color = tr_direct_illumination(s, &hit, v3_neg(ray.d), 1, smp, depth == 0);
    if (depth >= set->max_depth) return color;

    vec3 kr = m->reflectivity, kt = m->transmissivity;
    if (v3_is_zero(kr) && v3_is_zero(kt)) return color;

    int entering = v3_dot(ray.d, hit.ng) < 0.0;
    vec3 n = entering ? hit.ns : v3_neg(hit.ns); /* shading normal on the incident side */
    vec3 d = ray.d;
    if (v3_dot(d, n) > 0.0) n = v3_neg(n);       /* interpolated normal facing away */
    vec3 refracted = v3(0, 0, 0);
    if (!v3_is_zero(kt)) {
        double n1 = entering ? 1.0 : m->ior, n2 = entering ? m->ior : 1.0;
        double cos_i = -v3_dot(d, n);
        if (!tr_refract(d, n, n1 / n2, &refracted)) {
            kr = v3_add(kr, kt); /* total internal reflection */
            kt = v3(0, 0, 0);
        } else if (m->fresnel != TR_FRESNEL_NONE) {
            double F = m->fresnel == TR_FRESNEL_EXACT ? tr_fresnel_dielectric(cos_i, n1, n2)
                                                      : tr_fresnel_schlick(cos_i, n1, n2);
            kr = v3_add(kr, v3_scale(kt, F));
            kt = v3_scale(kt, 1.0 - F);
        }
    }
    if (!v3_is_zero(kr)) {
        vec3 w = v3_mul(weight, kr);
        if (v3_max_comp(w) > set->min_contribution) {
            tr_ray r;
            r.d = v3_normalize(tr_reflect(d, n));
            r.o = tr_offset_origin(hit.p, hit.ng, r.d, hit.err);
            r.tmin = 0.0;
            r.tmax = TR_INF;
            color = v3_add(color, v3_mul(kr, trace(s, r, set, smp, aov, depth + 1, w)));
        }
    }
    if (!v3_is_zero(kt)) {
        vec3 w = v3_mul(weight, kt);
        if (v3_max_comp(w) > set->min_contribution) {
            tr_ray r;
            r.d = refracted;
            r.o = tr_offset_origin(hit.p, hit.ng, r.d, hit.err);
            r.tmin = 0.0;
            r.tmax = TR_INF;
            color = v3_add(color, v3_mul(kt, trace(s, r, set, smp, aov, depth + 1, w)));
        }
    }
    return color;
}

vec3 tr_whitted(const tr_scene *s, tr_ray ray, const tr_integrator_settings *set, tr_sampler *smp,
                tr_aov *aov) {
    return trace(s, ray, set, smp, aov, 0, v3(1, 1, 1));
}
