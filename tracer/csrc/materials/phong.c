/* phong.c: the Phong / Blinn-Phong local illumination model (material.h). */
#include "../material.h"
#include "../texture.h"

vec3 tr_material_base_color(const tr_scene *s, const tr_material *m, const tr_hit *hit) {
    return tr_texture_eval_hit(s, m->color_texture, hit);
}

vec3 tr_phong_shade(const tr_material *m, vec3 base, vec3 n, vec3 wo, vec3 wi, vec3 E) {
    double cos_l = v3_dot(n, wi);
    if (!(cos_l > 0.0)) return v3(0, 0, 0);
    vec3 c = v3_scale(v3_mul(base, E), m->diffuse * cos_l);
    if (!v3_is_zero(m->specular)) {
        double s;
        if (m->type == TR_MAT_BLINN_PHONG) {
            vec3 h = v3_normalize(v3_add(wi, wo));
            s = v3_dot(n, h);
        } else {
            vec3 r = tr_reflect(v3_neg(wi), n);
            s = v3_dot(r, wo);
        }
        if (s > 0.0) c = v3_add(c, v3_scale(v3_mul(m->specular, E), pow(s, m->shininess)));
    }
    return c;
}
