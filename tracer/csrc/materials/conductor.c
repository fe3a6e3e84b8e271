/* conductor.c: Mitsuba's conductor and roughconductor.
 *
 * conductor        a perfect mirror, weight = specular_reflectance * F_conductor(eta, k)
 *                  (eta = 0, k = 1 is Mitsuba's "none": a 100 % mirror)
 * roughconductor   microfacets (GGX or Beckmann, microfacet.h): f = F(wi.h) D(h) G1(wi) G1(wo) /
 *                  (4 cos_i cos_o), Mitsuba's alpha, h sampled from the visible normals (Heitz 2018)
 *                  or, with that choice switched off, from D(h) cos(theta_h)
 */
#include "../bsdf.h"
#include "lobes.h"

/* Unpolarised Fresnel reflectance of a conductor with complex index eta + i k
 * (the standard closed form, e.g. pbrt's FrComplex), per channel. */
static double fresnel_conductor1(double ci, double eta, double k) {
    if (eta == 0.0 && k == 1.0) return 1.0;
    ci = tr_clamp(ci, 0.0, 1.0);
    double c2 = ci * ci, s2 = 1.0 - c2;
    double e2 = eta * eta, k2 = k * k;
    double t0 = e2 - k2 - s2;
    double a2b2 = sqrt(tr_fmax(t0 * t0 + 4.0 * e2 * k2, 0.0));
    double a = sqrt(tr_fmax(0.5 * (a2b2 + t0), 0.0));
    double t1 = a2b2 + c2, t2 = 2.0 * ci * a;
    double rs = (t1 - t2) / (t1 + t2);
    double t3 = c2 * a2b2 + s2 * s2, t4 = t2 * s2;
    double rp = rs * (t3 - t4) / (t3 + t4);
    return 0.5 * (rp + rs);
}

vec3 tr_fresnel_conductor(double ci, vec3 eta, vec3 k) {
    return v3(fresnel_conductor1(ci, eta.x, k.x), fresnel_conductor1(ci, eta.y, k.y),
              fresnel_conductor1(ci, eta.z, k.z));
}

/* ---- conductor ---- */

static int mirror_sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    (void)u0, (void)u1, (void)u2;
    vec3 lo = f->lo;
    if (lo.z <= 0.0) return 0;
    out->wi = tr_bsdf_to_world(f, v3(-lo.x, -lo.y, lo.z));
    out->pdf = 0.0;
    out->delta = 1;
    out->weight = v3_mul(f->m->specular, tr_fresnel_conductor(lo.z, f->m->eta, f->m->k));
    return 1;
}

/* Whitted: the one mirror branch */
static void mirror_branches(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo,
                            tr_bsdf_branches *out) {
    tr_bsdf_sample bs;
    out->n = 0;
    if (!tr_bsdf_draw_surface(sc, m, hit, wo, 0.0, 0.5, 0.5, &bs)) return;
    out->wi[0] = bs.wi;
    out->weight[0] = bs.weight;
    out->n = 1;
}

const tr_bsdf_kind tr_conductor_bsdf = {
    .name = "conductor", .lobe = TR_LOBE_GLOSSY, .sample = mirror_sample, .branches = mirror_branches, .reflects_only = tr_bsdf_always,
    .reads = 0,
};

/* ---- roughconductor ---- */

static vec3 rough_eval_local(const tr_material *m, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z <= 0.0) return v3(0, 0, 0);
    vec3 h = v3_normalize(v3_add(wo, wi));
    tr_microfacet d = tr_mf_of(m);
    double D = tr_mf_d(d, h);
    double G = tr_mf_g1(d, wo, h) * tr_mf_g1(d, wi, h);
    vec3 F = v3_mul(m->specular, tr_fresnel_conductor(v3_dot(wi, h), m->eta, m->k));
    return v3_scale(F, D * G / (4.0 * wo.z)); /* f cos_i = F D G / (4 cos_o) */
}

static double rough_pdf_local(const tr_material *m, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z <= 0.0) return 0.0;
    vec3 h = v3_normalize(v3_add(wo, wi));
    double dot = v3_dot(wo, h);
    if (dot <= 0.0) return 0.0;
    return tr_mf_pdf(tr_mf_of(m), wo, h) / (4.0 * dot);
}

static vec3 rough_eval(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    if (tr_bsdf_off_side(f, wi)) return v3(0, 0, 0);
    return rough_eval_local(f->m, f->lo, li);
}

static double rough_pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    (void)wi;
    return rough_pdf_local(f->m, f->lo, li);
}

static int rough_sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    (void)u0;
    vec3 lo = f->lo;
    if (lo.z <= 0.0) return 0;
    vec3 h = tr_mf_sample_visible(tr_mf_of(f->m), lo, u1, u2);
    double dot = v3_dot(lo, h);
    if (dot <= 0.0) return 0;
    vec3 li = v3_sub(v3_scale(h, 2.0 * dot), lo);
    if (li.z <= 0.0) return 0;
    out->wi = tr_bsdf_to_world(f, li);
    if (tr_bsdf_off_side(f, out->wi)) return 0;
    out->pdf = rough_pdf_local(f->m, lo, li);
    if (!(out->pdf > 0.0)) return 0;
    out->weight = v3_scale(rough_eval_local(f->m, lo, li), 1.0 / out->pdf);
    return 1;
}

const tr_bsdf_kind tr_rough_conductor_bsdf = {
    .name = "roughconductor", .lobe = TR_LOBE_GLOSSY, .eval = rough_eval, .pdf = rough_pdf, .sample = rough_sample,
    .reflects_only = tr_bsdf_always, .reads = TR_READS_U12,
};
