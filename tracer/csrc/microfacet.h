/* microfacet.h: the microfacet distributions of the rough materials, in Mitsuba 3's
 * conventions (its alpha, or alpha_u along the tangent s and alpha_v along t), all in the
 * local shading frame (z = normal); isotropic forms shown, the anisotropic ones replace
 * tan^2 theta / alpha^2 by (x^2 / alpha_u^2 + y^2 / alpha_v^2) / z^2.
 *
 *   GGX        D(m) = alpha^2 / (pi (cos^2 (alpha^2 - 1) + 1)^2)
 *              G1(v, m) = 2 / (1 + sqrt(1 + alpha^2 tan^2 theta_v))
 *   Beckmann   D(m) = exp(-tan^2 theta_m / alpha^2) / (pi alpha^2 cos^4 theta_m)
 *              G1: Walter et al.'s rational fit in a = 1 / (alpha tan theta_v), 1 from a >= 1.6
 * G1(v, m) is 0 unless v and m are on the same side of the surface as seen from v
 * (dot(v, m) cos theta_v > 0).  The materials draw m from the normals visible from the
 * viewer (tr_mf_sample_visible: GGX by Heitz 2018 in Dupuy & Benyoub's 2023 spherical-cap
 * form; Beckmann by Heitz & d'Eon 2014's slopes), tr_mf_sample draws from D cos.
 */
#ifndef TR_MICROFACET_H
#define TR_MICROFACET_H

#include "core.h"

enum { TR_MF_GGX = 0, TR_MF_BECKMANN = 1 };

typedef struct {
    int32_t type;
    double alpha;   /* alpha_u: roughness along the tangent s */
    double alpha_v; /* along t = n x s (alpha_v = alpha: isotropic) */
    int32_t dcos;   /* 1: tr_mf_sample_visible draws from D cos (TR_EST_VISIBLE off) */
} tr_microfacet;

double tr_mf_d(tr_microfacet d, vec3 m);
double tr_mf_g1(tr_microfacet d, vec3 v, vec3 m);
/* m drawn with density D(m) cos theta_m (its pdf: tr_mf_d(m) m.z) */
vec3 tr_mf_sample(tr_microfacet d, double u1, double u2);
/* m drawn for the viewer v (either side: v is turned to +z first) with density tr_mf_pdf, the
 * visible normals G1(v, m) max(0, v.m) D(m) / cos theta_v (Beckmann's with Smith's exact G1),
 * which leave out the normals facing away from v and make the weight f cos / pdf of a
 * reflection about G1(wi, m) F alone (dcos: D(m) cos theta_m) */
vec3 tr_mf_sample_visible(tr_microfacet d, vec3 v, double u1, double u2);
double tr_mf_pdf(tr_microfacet d, vec3 v, vec3 m);

/* Mitsuba's dielectric Fresnel term for the cosine on the side of wi (negative: inside),
 * eta = interior / exterior index: 1 at total internal reflection. */
double tr_fresnel_signed(double cos_i, double eta);
/* Refraction of wi (pointing away) through the microfacet m, eta = interior / exterior;
 * returns 0 at total internal reflection. */
int tr_refract_mf(vec3 wi, vec3 m, double eta, vec3 *out);

/* Directional albedo of the rough interface, integrated numerically over the visible
 * normals of wi (Mitsuba's eval_reflectance / eval_transmittance): the reflected energy
 * F G1, and the transmitted (1 - F) G1, for light arriving from wi. */
double tr_mf_reflectance(tr_microfacet d, vec3 wi, double eta);
double tr_mf_transmittance(tr_microfacet d, vec3 wi, double eta);

#endif
