/* point.c: a point light at `position`, radiating its intensity evenly in every direction. */
#include "../light.h"

static int sample(const tr_scene *s, const tr_light *l, vec3 p, double u1, double u2, tr_light_sample *out) {
    (void)s, (void)u1, (void)u2;
    return tr_light_toward(l, p, l->position, out);
}

/* power 4 pi I */
static void bound(const tr_light *l, double I, double R, tr_light_bound *b) {
    (void)l, (void)R;
    b->phi = 4.0 * TR_PI * I;
}

const tr_light_kind tr_point_light = {.name = "point", .sample = sample, .delta = 1, .bound = bound};
