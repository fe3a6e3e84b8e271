/* spot.c: spot light with Mitsuba 3's conventions.
 *
 * cutoff_angle is the half angle of the cone; inside beam_width the intensity
 * is full, between beam_width and cutoff it falls off linearly in the angle:
 *   falloff(theta) = (cutoff - theta) / (cutoff - beam_width),
 * and it is zero beyond the cutoff.
 */
#include "../light.h"

int tr_spot_light_sample(const tr_light *l, vec3 p, tr_light_sample *out) {
    if (!tr_light_toward(l, p, l->position, out)) return 0;
    double cos_theta = -v3_dot(out->wi, l->direction);
    if (cos_theta <= l->cos_cutoff) return 0;
    double theta = acos(tr_clamp(cos_theta, -1.0, 1.0));
    double f = 1.0;
    if (theta > l->beam_width) f = (l->cutoff - theta) / (l->cutoff - l->beam_width);
    if (!(f > 0.0)) return 0;
    out->E = v3_scale(out->E, f);
    return 1;
}
