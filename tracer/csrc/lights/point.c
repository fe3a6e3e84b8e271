/* point.c: point light at `position` (and the dispatch over light kinds). */
#include "../light.h"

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

int tr_point_light_sample(const tr_light *l, vec3 p, tr_light_sample *out) {
    return tr_light_toward(l, p, l->position, out);
}

int tr_light_sample_at(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    switch (l->type) {
        case TR_LIGHT_POINT: return tr_point_light_sample(l, p, out);
        case TR_LIGHT_SPOT: return tr_spot_light_sample(s, l, p, out);
        case TR_LIGHT_DIRECTIONAL: return tr_directional_light_sample(l, p, u1, u2, out);
        case TR_LIGHT_RECT: return tr_rect_light_sample(l, p, u1, u2, out);
        case TR_LIGHT_SPHERE: return tr_sphere_light_sample(l, p, u1, u2, out);
        case TR_LIGHT_PROJECTOR: return tr_projector_light_sample(s, l, p, out);
        default: return 0;
    }
}
