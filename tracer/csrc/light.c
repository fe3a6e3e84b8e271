/* light.c: the lights' one interface (light.h): each kind's table, registered here once, and
 * what the point-like kinds share. */
#include "light.h"

/* one line per kind, indexed by tr_light.type */
static const tr_light_kind *const kinds[] = {
    [TR_LIGHT_POINT] = &tr_point_light,
    [TR_LIGHT_SPOT] = &tr_spot_light,
    [TR_LIGHT_DIRECTIONAL] = &tr_directional_light,
    [TR_LIGHT_RECT] = &tr_rect_light,
    [TR_LIGHT_SPHERE] = &tr_sphere_light,
    [TR_LIGHT_PROJECTOR] = &tr_projector_light,
};

const tr_light_kind *tr_light_kind_of(const tr_light *l) {
    if (l->type < 0 || l->type >= (int32_t)(sizeof kinds / sizeof kinds[0])) return NULL;
    return kinds[l->type];
}

int tr_light_sample_at(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    return tr_light_kind_of(l)->sample(s, l, p, u1, u2, out);
}

int tr_light_toward(const tr_light *l, vec3 p, vec3 pos, tr_light_sample *out) {
    vec3 to = v3_sub(pos, p);
    double d2 = v3_dot(to, to);
    if (!(d2 > 0.0) || !isfinite(d2)) return 0; /* shading point at the light itself */
    double d = sqrt(d2);
    out->wi = v3_scale(to, 1.0 / d);
    out->dist = d;
    out->E = l->inverse_square ? v3_scale(l->intensity, 1.0 / d2) : l->intensity;
    return 1;
}
