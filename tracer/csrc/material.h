/* material.h: the classic (Whitted-era) Phong and Blinn-Phong material, and the
 * optics every integrator shares: mirror reflection, Snell refraction with total
 * internal reflection, and Fresnel reflectance (Schlick or exact).
 *
 * The material is the lecture's "ambient + diffuse + specular terms" with
 * reflectivity kr and transmissivity kt for the recursive rays:
 *   ambient  = ka * base * La                    (La: the scene's ambient light)
 *   diffuse  = kd * base * E * max(0, n.l)       (E: the light's intensity at p)
 *   specular = ks * E * max(0, r.v)^shininess    (Phong; r = reflect(-l, n))
 *            = ks * E * max(0, n.h)^shininess    (Blinn-Phong; h = normalize(l + v))
 * This empirical model has no 1/pi and is not energy conserving; physically
 * based materials are a separate family (see docs/scene-format.md).
 */
#ifndef TR_MATERIAL_H
#define TR_MATERIAL_H

#include "scene.h"

/* Mirror reflection of the incident direction d about the unit normal n. */
static inline vec3 tr_reflect(vec3 d, vec3 n) { return v3_madd(d, n, -2.0 * v3_dot(d, n)); }

/* Snell refraction of the unit incident direction d through a surface whose
 * unit normal n faces the incident side (d.n < 0), with eta = n1 / n2.
 * Returns 0 on total internal reflection (1 - eta^2 (1 - cos_i^2) < 0). */
static inline int tr_refract(vec3 d, vec3 n, double eta, vec3 *out) {
    double cos_i = -v3_dot(d, n);
    double k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if (k < 0.0) return 0;
    *out = v3_normalize(v3_add(v3_scale(d, eta), v3_scale(n, eta * cos_i - sqrt(k))));
    return 1;
}

/* Unpolarised Fresnel reflectance of a dielectric interface n1 -> n2 (exact),
 * from the cosine of the incident angle.  1 at total internal reflection. */
static inline double tr_fresnel_dielectric(double cos_i, double n1, double n2) {
    cos_i = tr_clamp(cos_i, 0.0, 1.0);
    double eta = n1 / n2;
    double sin_t2 = eta * eta * (1.0 - cos_i * cos_i);
    if (sin_t2 >= 1.0) return 1.0;
    double cos_t = sqrt(1.0 - sin_t2);
    double rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    double rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    return 0.5 * (rs * rs + rp * rp);
}

/* Schlick's approximation, using the cosine on the optically thinner side so
 * it stays correct when leaving a dense medium.  1 at total internal reflection. */
static inline double tr_fresnel_schlick(double cos_i, double n1, double n2) {
    cos_i = tr_clamp(cos_i, 0.0, 1.0);
    double r0 = (n1 - n2) / (n1 + n2);
    r0 *= r0;
    double c = cos_i;
    if (n1 > n2) {
        double eta = n1 / n2;
        double sin_t2 = eta * eta * (1.0 - cos_i * cos_i);
        if (sin_t2 >= 1.0) return 1.0;
        c = sqrt(1.0 - sin_t2);
    }
    double m = 1.0 - c;
    return r0 + (1.0 - r0) * m * m * m * m * m;
}

/* Base colour (texture times nothing: kd and ka weight it in the shading). */
vec3 tr_material_base_color(const tr_scene *s, const tr_material *m, const tr_hit *hit);

/* Diffuse + specular response to one light of intensity E arriving from the
 * unit direction wi; n is the shading normal on the viewer's side, wo the unit
 * direction to the viewer. */
vec3 tr_phong_shade(const tr_material *m, vec3 base, vec3 n, vec3 wo, vec3 wi, vec3 E);

#endif
