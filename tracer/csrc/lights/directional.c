/* directional.c: a distant light; `direction` is the direction the light
 * travels (Mitsuba's convention), so the shading point sees it at -direction.
 *
 * With an angular radius a > 0 (Blender's sun Angle / 2) it is a distant disk of
 * uniform radiance L = E / (pi sin^2 a), so that a surface facing it receives
 * irradiance E as before: a direction is drawn uniformly in the cone (pdf
 * 1 / (2 pi (1 - cos a))), and the sample carries L / pdf = E 2 (1 - cos a) / sin^2 a
 * (which tends to E as a -> 0).  Soft shadows follow from the shadow rays.  The disk
 * is reached by light sampling only (a mirror does not reflect it).
 */
#include "../bsdf.h"
#include "../light.h"

static int sample(const tr_scene *scene, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    (void)scene, (void)p;
    out->dist = TR_INF;
    if (!(l->half_angle > 0.0)) {
        out->wi = v3_neg(l->direction);
        out->E = l->intensity;
        return 1;
    }
    double ca = cos(l->half_angle), sa = sin(l->half_angle);
    double ct = 1.0 - u1 * (1.0 - ca), st = sqrt(tr_fmax(0.0, 1.0 - ct * ct)), sp, cp;
    tr_sincos_turn(u2, &sp, &cp);
    vec3 axis = v3_neg(l->direction), s, t;
    tr_frame(axis, &s, &t);
    out->wi = v3_normalize(v3_add(v3_scale(axis, ct), v3_add(v3_scale(s, st * cp), v3_scale(t, st * sp))));
    out->E = v3_scale(l->intensity, 2.0 * (1.0 - ca) / (sa * sa));
    return 1;
}

/* power pi R^2 E (what crosses the scene's bounding disk); it reaches everything with 4 pi E */
static void bound(const tr_light *l, double I, double R, tr_light_bound *b) {
    (void)l;
    b->kind = TR_LB_INFINITE;
    b->phi = TR_PI * R * R * I;
    b->imp = 4.0 * TR_PI * I;
}

/* a sun with a disk reads (u1, u2) for its direction */
static int reads(const tr_light *l) { return l->half_angle > 0.0 ? TR_READS_U12 : 0; }

const tr_light_kind tr_directional_light = {
    .name = "directional", .sample = sample, .delta = 1, .bound = bound, .reads = reads};
