/* spot.c: spot light with Mitsuba 3's conventions.
 *
 * cutoff_angle is the half angle of the cone; inside beam_width the intensity
 * is full, between beam_width and cutoff it falls off linearly in the angle:
 *   falloff(theta) = (cutoff - theta) / (cutoff - beam_width),
 * and it is zero beyond the cutoff.  Blender's (Cycles') edge instead, when asked:
 *   falloff = smoothstep((cos theta - cos cutoff) / ((1 - cos cutoff) blend)).
 *
 * A texture, if any, modulates it by its value at u = 1/2 + x / (2 z tan(cutoff)),
 * v = 1/2 + y / (2 z tan(cutoff)) (v = 0 the image's top row) for the local coordinates (x, y, z)
 * of the direction along the light's left, up and forward axes: Mitsuba's spot texture,
 * measured against its emitter.
 */
#include "../light.h"
#include "../texture.h"

static int sample(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    (void)u1, (void)u2;
    if (!tr_light_toward(l, p, l->position, out)) return 0;
    double cos_theta = -v3_dot(out->wi, l->direction);
    if (cos_theta <= l->cos_cutoff) return 0;
    double f = 1.0;
    if (l->cycles_edge) {
        f = tr_spot_smoothstep(cos_theta, l->cos_cutoff, l->blend);
    } else {
        double theta = acos(tr_clamp(cos_theta, -1.0, 1.0));
        if (theta > l->beam_width) f = (l->cutoff - theta) / (l->cutoff - l->beam_width);
    }
    if (!(f > 0.0)) return 0;
    out->E = v3_scale(out->E, f);
    if (l->texture >= 0) {
        vec3 d = v3_neg(out->wi);
        double z = v3_dot(d, l->direction), t = l->tan_half;
        double u = 0.5 + 0.5 * v3_dot(d, l->edge_u) / (z * t), v = 0.5 + 0.5 * v3_dot(d, l->edge_v) / (z * t);
        out->E = v3_mul(out->E, tr_texture_eval(s, l->texture, u, 1.0 - v));
    }
    return !v3_is_zero(out->E);
}

/* power 2 pi (1 - (cos cutoff + cos beam) / 2) I; it reaches the points inside its cone */
static void bound(const tr_light *l, double I, double R, tr_light_bound *b) {
    (void)R;
    b->kind = TR_LB_CONE;
    b->cos_cut = l->cos_cutoff;
    b->phi = 2.0 * TR_PI * (1.0 - 0.5 * (l->cos_cutoff + cos(l->beam_width))) * I;
}

const tr_light_kind tr_spot_light = {.name = "spot", .sample = sample, .delta = 1, .bound = bound};
