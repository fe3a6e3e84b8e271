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

/* power I (the path tracer meets these as the emitting shapes the scene's compiler makes of them;
 * the bound only serves a light the choice would weigh) */
static void bound(const tr_light *l, double I, double R, tr_light_bound *b) {
    (void)l, (void)R;
    b->phi = I;
}

static int reads(const tr_light *l) {
    (void)l;
    return TR_READS_U12;
}

const tr_light_kind tr_rect_light = {"rect", rect_sample, bound, reads, 0, 1};
const tr_light_kind tr_sphere_light = {"sphere", sphere_sample, bound, reads, 0, 1};
