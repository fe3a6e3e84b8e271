/* raycast.c: ray casting (the lecture's first half): eye rays only.
 *
 *   for each pixel: compute the eye ray; find the closest intersection;
 *   shade depending on the lights and the normal (no shadows, no recursion).
 */
#include "../background.h"
#include "../integrator.h"
#include "../material.h"
#include "../shape.h"

void tr_fill_aov(const tr_scene *s, const tr_hit *hit, tr_aov *aov) {
    if (!aov) return;
    const tr_material *m = &s->materials[s->objects[hit->object].material];
    aov->depth = hit->t;
    aov->normal = hit->ns;
    aov->albedo = v3_scale(tr_material_base_color(s, m, hit), m->diffuse);
    aov->object = hit->object;
}

vec3 tr_raycast(const tr_scene *s, tr_ray ray, tr_sampler *smp, tr_aov *aov, int transparent) {
    tr_hit hit;
    for (int passes = 0;; ++passes) { /* lights are transparent: on through them */
        if (!tr_intersect_camera(s, &ray, &hit)) return transparent ? v3(0, 0, 0) : tr_background_eval(s, ray.d);
        if (!s->objects[hit.object].light || passes >= TR_LIGHT_PASSES) break;
        tr_pass_through(&ray, &hit);
    }
    tr_fill_aov(s, &hit, aov);
    return tr_direct_illumination(s, &hit, v3_neg(ray.d), 0, smp, 1);
}
