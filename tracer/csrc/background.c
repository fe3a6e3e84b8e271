/* background.c: constant colour, the business card's sky, image environment map.
 *
 * sky:    color * (1 - d.z)^exponent for the unit direction d (the card uses
 *         (.7, .6, 1) and exponent 4).
 * envmap: an equirectangular (latitude-longitude) image with Blender's
 *         convention in our Z-up world: u = 0.5 - atan2(d.y, d.x) / (2 pi),
 *         v = 0.5 + asin(d.z) / pi (v = 1 is the zenith, the image's top row),
 *         after rotating d by -rotation about +Z; times strength.
 */
#include "background.h"

#include "texture.h"

vec3 tr_background_eval(const tr_scene *s, vec3 d) {
    const tr_background *bg = &s->background;
    switch (bg->type) {
        case TR_BG_CONSTANT: return bg->color;
        case TR_BG_SKY: {
            double base = 1.0 - d.z;
            return v3_scale(bg->color, pow(base > 0.0 ? base : 0.0, bg->exponent));
        }
        case TR_BG_ENVMAP: {
            if (bg->image < 0 || bg->image >= s->n_images) return v3(0, 0, 0);
            double c = cos(-bg->rotation), sn = sin(-bg->rotation);
            vec3 r = v3(c * d.x - sn * d.y, sn * d.x + c * d.y, d.z);
            double u = 0.5 - atan2(r.y, r.x) * (0.5 * TR_INV_PI);
            double v = 0.5 + asin(tr_clamp(r.z, -1.0, 1.0)) * TR_INV_PI;
            return v3_scale(tr_image_lookup(&s->images[bg->image], u, v, 0), bg->strength);
        }
        default: return v3(0, 0, 0);
    }
}
