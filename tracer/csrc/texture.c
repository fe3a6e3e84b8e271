/* texture.c: procedural checker and image textures.
 *
 * Checker: colour1 where floor(u') + floor(v') is odd, colour0 where even,
 * with (u', v') = (u, v) * scale + offset.  Images hold linear RGB (the loader
 * decodes sRGB files), are sampled bilinearly and repeat outside [0, 1).
 */
#include "texture.h"

vec3 tr_image_lookup(const tr_image *img, double u, double v, int wrap_v) {
    if (!img->pixels || img->width <= 0 || img->height <= 0) return v3(0, 0, 0);
    double x = u * img->width - 0.5, y = (1.0 - v) * img->height - 0.5;
    if (!isfinite(x) || !isfinite(y)) return v3(0, 0, 0);
    double fx = floor(x), fy = floor(y);
    double ax = x - fx, ay = y - fy;
    int64_t w = img->width, h = img->height;
    int64_t x0 = (int64_t)fmod(fx, (double)w), y0 = (int64_t)fmod(fy, (double)h);
    if (x0 < 0) x0 += w;
    if (y0 < 0) y0 += h;
    int64_t x1 = (x0 + 1) % w, y1 = (y0 + 1) % h;
    if (!wrap_v) {
        /* latitude does not wrap: clamp rows at the poles */
        y0 = fy < 0 ? 0 : (fy >= h - 1 ? h - 1 : (int64_t)fy);
        y1 = fy + 1 < 0 ? 0 : (fy + 1 >= h - 1 ? h - 1 : (int64_t)fy + 1);
    }
    const float *p00 = img->pixels + 3 * (y0 * w + x0), *p10 = img->pixels + 3 * (y0 * w + x1),
                *p01 = img->pixels + 3 * (y1 * w + x0), *p11 = img->pixels + 3 * (y1 * w + x1);
    double c[3];
    for (int k = 0; k < 3; ++k)
        c[k] = (1 - ay) * ((1 - ax) * p00[k] + ax * p10[k]) + ay * ((1 - ax) * p01[k] + ax * p11[k]);
    return v3(c[0], c[1], c[2]);
}

vec3 tr_texture_eval(const tr_scene *s, int32_t texture, double u, double v) {
    if (texture < 0 || texture >= s->n_textures) return v3(1, 1, 1);
    const tr_texture *t = &s->textures[texture];
    double uu = u * t->scale_u + t->offset_u, vv = v * t->scale_v + t->offset_v;
    switch (t->type) {
        case TR_TEX_CONSTANT: return t->color0;
        case TR_TEX_CHECKER: {
            double f = floor(uu) + floor(vv);
            if (!isfinite(f)) return t->color0;
            return fmod(fabs(f), 2.0) == 1.0 ? t->color1 : t->color0;
        }
        case TR_TEX_IMAGE: return tr_image_lookup(&s->images[t->image], uu, vv, 1);
        default: return v3(0, 0, 0);
    }
}
