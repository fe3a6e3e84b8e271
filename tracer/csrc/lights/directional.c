/* directional.c: a distant light; `direction` is the direction the light
 * travels (Mitsuba's convention), so the shading point sees it at -direction. */
#include "../light.h"

int tr_directional_light_sample(const tr_light *l, vec3 p, tr_light_sample *out) {
    (void)p;
    out->wi = v3_neg(l->direction);
    out->dist = TR_INF;
    out->E = l->intensity;
    return 1;
}
