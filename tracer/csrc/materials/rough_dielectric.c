/* rough_dielectric.c: a rough dielectric interface (Walter et al. 2007, "Microfacet models
 * for refraction through rough surfaces"), Mitsuba 3's roughdielectric.
 *
 * With eta = int / ext seen from the viewer's side (1 / eta from inside) and the generalised
 * half vector h = normalize(lo + li (reflect ? 1 : eta)), turned to z > 0:
 *   reflection    f cos = specular_reflectance F D G / (4 |cos theta_o|)
 *   transmission  f cos = specular_transmittance (1 - F) |D G eta^2 (lo.h)(li.h)| /
 *                         (|cos theta_o| (lo.h + eta li.h)^2) / eta^2   (radiance scaling)
 * F = F(lo.h) the exact dielectric Fresnel term, G = G1(lo, h) G1(li, h).
 * Sampling: h from D(h) cos theta_h, reflect with probability F(lo.h), refract otherwise;
 * pdf = D cos theta_h (F / (4 |li.h|)  or  (1 - F) eta^2 |li.h| / (lo.h + eta li.h)^2).
 */
#include "../bsdf.h"
#include "lobes.h"

/* the side's eta and the generalised half vector (z >= 0); 0 if degenerate */
static int half_vector(const tr_material *m, vec3 lo, vec3 li, int *reflect, double *eta, vec3 *h) {
    if (lo.z == 0.0 || li.z == 0.0) return 0;
    *reflect = lo.z * li.z > 0.0;
    *eta = lo.z > 0.0 ? m->ior : 1.0 / m->ior;
    vec3 v = v3_add(lo, v3_scale(li, *reflect ? 1.0 : *eta));
    double n2 = v3_dot(v, v);
    if (!(n2 > 0.0)) return 0;
    *h = v3_scale(v, (v.z < 0.0 ? -1.0 : 1.0) / sqrt(n2));
    return 1;
}

static vec3 rough_dielectric_eval(const tr_material *m, vec3 lo, vec3 li) {
    int reflect;
    double eta;
    vec3 h;
    if (!half_vector(m, lo, li, &reflect, &eta, &h)) return v3(0, 0, 0);
    tr_microfacet d = tr_mf_of(m);
    double D = tr_mf_d(d, h);
    if (!(D > 0.0)) return v3(0, 0, 0);
    double F = tr_fresnel_signed(v3_dot(lo, h), m->ior);
    double G = tr_mf_g1(d, lo, h) * tr_mf_g1(d, li, h);
    if (reflect) return v3_scale(m->specular, F * D * G / (4.0 * fabs(lo.z)));
    double dl = v3_dot(lo, h), di = v3_dot(li, h), den = dl + eta * di;
    double inv_eta = 1.0 / eta;
    double v = (1.0 - F) * fabs(D * G * eta * eta * dl * di * inv_eta * inv_eta / (lo.z * den * den));
    return v3_scale(m->transmissivity, isfinite(v) ? v : 0.0);
}

static double rough_dielectric_pdf(const tr_material *m, vec3 lo, vec3 li) {
    int reflect;
    double eta;
    vec3 h;
    if (!half_vector(m, lo, li, &reflect, &eta, &h)) return 0.0;
    double dl = v3_dot(lo, h), di = v3_dot(li, h);
    /* the sampler only makes h on the viewer's side of lo and li on the side it says */
    if (!(dl * lo.z > 0.0) || !(di * li.z > 0.0)) return 0.0;
    tr_microfacet d = tr_mf_of(m);
    double pm = tr_mf_pdf(d, lo, h);
    double F = tr_fresnel_signed(dl, m->ior);
    if (reflect) return F * pm / (4.0 * fabs(di));
    double den = dl + eta * di;
    double p = (1.0 - F) * pm * eta * eta * fabs(di) / (den * den);
    return isfinite(p) ? p : 0.0;
}

static int rough_dielectric_sample(const tr_material *m, vec3 lo, double u0, double u1, double u2, vec3 *li) {
    tr_microfacet d = tr_mf_of(m);
    vec3 h = tr_mf_sample_visible(d, lo, u1, u2);
    double dl = v3_dot(lo, h);
    if (!(dl * lo.z > 0.0)) return 0;
    double F = tr_fresnel_signed(dl, m->ior);
    if (u0 < F) {
        *li = v3_sub(v3_scale(h, 2.0 * dl), lo);
        return li->z * lo.z > 0.0;
    }
    if (!tr_refract_mf(lo, h, m->ior, li)) return 0;
    return li->z * lo.z < 0.0;
}

/* ---- the kind (bsdf.h) ---- */

static vec3 eval(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    /* reflection stays on the viewer's side of the true surface, refraction crosses it */
    if (tr_bsdf_off_interface(f, wi, li)) return v3(0, 0, 0);
    return rough_dielectric_eval(f->m, f->lo, li);
}

static double pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    (void)wi;
    return rough_dielectric_pdf(f->m, f->lo, li);
}

static int sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    const tr_material *m = f->m;
    vec3 lo = f->lo, li;
    if (!rough_dielectric_sample(m, lo, u0, u1, u2, &li)) return 0;
    out->wi = v3_normalize(tr_bsdf_to_world(f, li));
    if (tr_bsdf_off_interface(f, out->wi, li)) return 0;
    out->pdf = rough_dielectric_pdf(m, lo, li);
    if (!(out->pdf > 0.0)) return 0;
    out->weight = v3_scale(rough_dielectric_eval(m, lo, li), 1.0 / out->pdf);
    if (lo.z * li.z < 0.0) {
        out->eta = lo.z > 0.0 ? m->ior : 1.0 / m->ior;
        out->kind = TR_LOBE_TRANSMISSION;
    }
    return 1;
}

const tr_bsdf_kind tr_rough_dielectric_bsdf = {
    .name = "roughdielectric", .lobe = TR_LOBE_GLOSSY, .eval = eval, .pdf = pdf, .sample = sample, .reads = TR_READS_ALL,
    .interface = 1,
};
