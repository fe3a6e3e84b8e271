/* projector.c: a projector (Mitsuba 3's projector emitter, "a reversed perspective camera").
 *
 * From the light's position, a direction d with local coordinates (x, y, z) along its left,
 * up and forward axes lands at image point u = 1/2 - x / (2 z tan_half),
 * v = 1/2 - y / (2 z tan_half / aspect) (v = 0 the image's top row; nothing outside [0, 1]^2
 * or behind the light), and the light sends intensity
 *     I(d) = pi * irradiance(u, v) / cos^3(theta),   cos(theta) = z / |d|,
 * so that a plane one unit in front of it, facing it, receives pi * irradiance(u, v): both
 * the mapping and the scale were measured against Mitsuba 3.9's own projector
 * (tests/test_mitsuba_suite.py).  `intensity` multiplies (colour * scale).
 */
#include "../light.h"
#include "../texture.h"

static int sample(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    (void)u1, (void)u2;
    if (!tr_light_toward(l, p, l->position, out)) return 0;
    vec3 d = v3_neg(out->wi); /* light -> point, unit */
    double z = v3_dot(d, l->direction);
    if (!(z > 0.0)) return 0;
    double x = v3_dot(d, l->edge_u) / z, y = v3_dot(d, l->edge_v) / z;
    double u = 0.5 - 0.5 * x / l->tan_half, v = 0.5 - 0.5 * y * l->aspect / l->tan_half;
    if (!(u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0)) return 0;
    vec3 c = l->texture >= 0 ? tr_texture_eval(s, l->texture, u, 1.0 - v) : v3(1, 1, 1);
    out->E = v3_scale(v3_mul(out->E, c), TR_PI / (z * z * z));
    return !v3_is_zero(out->E);
}

/* power 4 asin(sin a sin b) I (a, b its half angles: the solid angle of its frustum); it reaches
 * the points inside the cone through the frustum's corners */
static void bound(const tr_light *l, double I, double R, tr_light_bound *b) {
    (void)R;
    double asp = l->aspect > 0.0 ? l->aspect : 1.0, a = atan(l->tan_half), c = atan(l->tan_half / asp);
    double t2 = l->tan_half * l->tan_half * (1.0 + 1.0 / (asp * asp)); /* the frustum's corner */
    b->kind = TR_LB_CONE;
    b->cos_cut = 1.0 / sqrt(1.0 + t2) - 1e-9;
    b->phi = 4.0 * asin(sin(a) * sin(c)) * I;
}

const tr_light_kind tr_projector_light = {.name = "projector", .sample = sample, .delta = 1, .bound = bound};
