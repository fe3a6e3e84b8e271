/* area.c: area lights sampled for soft shadows, the business card's way.
 *
 * rect: the parallelogram corner + a edge_u + b edge_v, (a, b) uniform in
 *       [0, 1)^2 (the card jitters its light over a 1 x 1 square).
 * sphere: a point uniform on the disk of the sphere's radius facing the
 *       shading point (the sphere's silhouette as seen from afar).
 * Each sample then acts as a point light of the light's intensity.
 */
#include "../light.h"

static int rect_sample(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    (void)s;
    vec3 pos = v3_add(l->position, v3_add(v3_scale(l->edge_u, u1), v3_scale(l->edge_v, u2)));
    return tr_light_toward(l, p, pos, out);
}

static int sphere_sample(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    (void)s;
    vec3 axis = v3_normalize(v3_sub(p, l->position));
    if (v3_is_zero(axis)) return 0;
    vec3 a = fabs(axis.x) > 0.9 ? v3(0, 1, 0) : v3(1, 0, 0);
    vec3 t = v3_normalize(v3_cross(axis, a));
    vec3 b = v3_cross(axis, t);
    double r = l->radius * sqrt(u1), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    vec3 pos = v3_add(l->position, v3_add(v3_scale(t, r * cp), v3_scale(b, r * sp)));
    return tr_light_toward(l, p, pos, out);
}

/* lights with an extent: Whitted's, not the path tracer's (no bound, no reads) */
const tr_light_kind tr_rect_light = {.name = "rect", .sample = rect_sample};
const tr_light_kind tr_sphere_light = {.name = "sphere", .sample = sphere_sample};
