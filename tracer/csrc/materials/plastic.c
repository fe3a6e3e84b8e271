/* plastic.c: a diffuse base under a dielectric coat, Mitsuba 3's plastic and roughplastic.
 *
 * plastic (smooth coat, eta = int / ext):
 *   mirror lobe     weight specular_reflectance F(cos theta_o)  (a delta lobe)
 *   diffuse lobe    f cos = rho' (1 - F(cos theta_o)) (1 - F(cos theta_i)) cos theta_i / (pi eta^2),
 *                   rho' = rho / (1 - F_dr rho) (nonlinear) or rho / (1 - F_dr) (linear),
 *                   F_dr the coat's diffuse Fresnel reflectance seen from inside
 *                   (d'Eon and Irving's fit at 1 / eta)
 *   sampling        mirror with probability p = F w / (F w + (1 - F)(1 - w)), w Mitsuba's
 *                   specular sampling weight mean(specular) / (mean(rho) + mean(specular))
 * roughplastic (microfacet coat, alpha):
 *   specular lobe   specular_reflectance F(lo.h) D G / (4 cos theta_o)
 *   diffuse lobe    as above with T(cos theta_o) T(cos theta_i) for (1 - F)(1 - F), T the
 *                   coat's directional transmittance, and F_dr its internal reflectance
 *                   2 mean(R_int(mu) mu) over Mitsuba's 64 mu; both integrated numerically
 *                   from the microfacet model (microfacet.c) when the scene is built, by
 *                   Mitsuba's own rule (GGX and Beckmann), so the tables are Mitsuba's to its float32
 *   sampling        specular with probability (1 - T) w against T (1 - w), pdf the mixture
 */
#include "../bsdf.h"
#include "../material.h"
#include "../texture.h"
#include "../warp.h"
#include "lobes.h"

#include <stdlib.h>
#include <string.h>

/* d'Eon and Irving's fit of the hemispherical Fresnel reflectance (as in Mitsuba) */
static double fresnel_diffuse_reflectance(double eta) {
    if (eta < 1.0) return -1.4399 * eta * eta + 0.7099 * eta + 0.6681 + 0.0636 / eta;
    double i1 = 1.0 / eta, i2 = i1 * i1, i3 = i2 * i1, i4 = i3 * i1, i5 = i4 * i1;
    return 0.919317 - 3.4793 * i1 + 6.75335 * i2 - 7.80989 * i3 + 4.98554 * i4 - 1.36881 * i5;
}

static double table(const tr_material *m, double cos_theta) {
    if (!m->ext_trans) return 1.0;
    double x = tr_clamp(cos_theta, 0.0, 1.0) * (TR_ROUGH_TABLE - 1);
    int i = (int)x;
    if (i > TR_ROUGH_TABLE - 2) i = TR_ROUGH_TABLE - 2;
    double f = x - i;
    return m->ext_trans[i] * (1.0 - f) + m->ext_trans[i + 1] * f;
}

/* whether two rough coats have the same tables (their only inputs: the microfacet model and eta) */
static int same_coat(const tr_material *a, const tr_material *b) {
    return a->type == TR_MAT_ROUGH_PLASTIC && b->type == TR_MAT_ROUGH_PLASTIC && b->ext_trans &&
           a->distribution == b->distribution && a->alpha == b->alpha && a->alpha_v == b->alpha_v &&
           a->mf_dcos == b->mf_dcos && a->ior == b->ior;
}

int tr_plastic_commit(tr_material *m, const tr_material *done, int32_t n_done) {
    if (m->type == TR_MAT_PLASTIC) {
        m->fdr = fresnel_diffuse_reflectance(1.0 / m->ior);
        return 0;
    }
    if (m->type != TR_MAT_ROUGH_PLASTIC) return 0;
    free(m->ext_trans);
    m->ext_trans = malloc(sizeof(double) * TR_ROUGH_TABLE);
    if (!m->ext_trans) return -1;
    /* a scene of many rough-plastic objects (a script's thousand spheres) shares a few coats: each
     * table is integrated once (its 64 directions of 32^2 to 128^2 nodes took 0.2 s a material) */
    for (int32_t j = 0; j < n_done; ++j)
        if (&done[j] != m && same_coat(m, &done[j])) {
            memcpy(m->ext_trans, done[j].ext_trans, sizeof(double) * TR_ROUGH_TABLE);
            m->fdr = done[j].fdr;
            return 0;
        }
    tr_microfacet d = tr_mf_of(m);
    double acc = 0.0;
    for (int i = 0; i < TR_ROUGH_TABLE; ++i) {
        double mu = tr_fmax(1e-6, (double)i / (TR_ROUGH_TABLE - 1));
        vec3 wi = v3(sqrt(tr_fmax(0.0, 1.0 - mu * mu)), 0.0, mu);
        m->ext_trans[i] = tr_mf_transmittance(d, wi, m->ior);
        acc += tr_mf_reflectance(d, wi, 1.0 / m->ior) * mu;
    }
    m->fdr = 2.0 * acc / TR_ROUGH_TABLE;
    return 0;
}

static vec3 base(const tr_material *m, vec3 rho) {
    vec3 r;
    r.x = rho.x / (1.0 - (m->nonlinear ? rho.x * m->fdr : m->fdr));
    r.y = rho.y / (1.0 - (m->nonlinear ? rho.y * m->fdr : m->fdr));
    r.z = rho.z / (1.0 - (m->nonlinear ? rho.z * m->fdr : m->fdr));
    return r;
}

/* the coat's transmittance toward a direction of cosine c */
static double coat_t(const tr_material *m, double c) {
    return m->type == TR_MAT_PLASTIC ? 1.0 - tr_fresnel_signed(c, m->ior) : table(m, c);
}

static double prob_specular(const tr_material *m, double co) {
    double t = coat_t(m, co);
    double ps = (1.0 - t) * m->spec_weight, pd = t * (1.0 - m->spec_weight);
    return ps + pd > 0.0 ? ps / (ps + pd) : 0.0;
}

static vec3 plastic_eval(const tr_material *m, vec3 rho, vec3 lo, vec3 li, vec3 *split) {
    if (!(lo.z > 0.0) || !(li.z > 0.0)) return v3(0, 0, 0);
    double inv_eta2 = 1.0 / (m->ior * m->ior);
    vec3 f = v3(0, 0, 0);
    tr_lobe_add(&f, split, TR_LOBE_DIFFUSE,
                v3_scale(base(m, rho), TR_INV_PI * inv_eta2 * coat_t(m, lo.z) * coat_t(m, li.z) * li.z));
    if (m->type == TR_MAT_ROUGH_PLASTIC) {
        vec3 h = v3_normalize(v3_add(lo, li));
        tr_microfacet d = tr_mf_of(m);
        double s = tr_fresnel_signed(v3_dot(lo, h), m->ior) * tr_mf_d(d, h) * tr_mf_g1(d, lo, h) *
                   tr_mf_g1(d, li, h) / (4.0 * lo.z);
        tr_lobe_add(&f, split, TR_LOBE_GLOSSY, v3_scale(m->specular, s));
    }
    return f;
}

static double plastic_pdf(const tr_material *m, vec3 lo, vec3 li) {
    if (!(lo.z > 0.0) || !(li.z > 0.0)) return 0.0;
    double ps = prob_specular(m, lo.z);
    double p = (1.0 - ps) * li.z * TR_INV_PI;
    if (m->type == TR_MAT_ROUGH_PLASTIC) {
        vec3 h = v3_normalize(v3_add(lo, li));
        double dl = v3_dot(li, h);
        if (dl > 0.0) p += ps * tr_mf_pdf(tr_mf_of(m), lo, h) / (4.0 * dl);
    }
    return p;
}

static int plastic_sample(const tr_material *m, vec3 rho, vec3 lo, double u0, double u1, double u2, vec3 *li,
                      vec3 *weight, double *pdf, int *delta, int *kind) {
    if (!(lo.z > 0.0)) return 0;
    double ps = prob_specular(m, lo.z);
    *delta = 0;
    *kind = u0 < ps ? TR_LOBE_GLOSSY : TR_LOBE_DIFFUSE;
    if (u0 < ps) {
        if (m->type == TR_MAT_PLASTIC) {
            *li = v3(-lo.x, -lo.y, lo.z);
            *weight = v3_scale(m->specular, tr_fresnel_signed(lo.z, m->ior) / ps);
            *pdf = 0.0;
            *delta = 1;
            return 1;
        }
        vec3 h = tr_mf_sample_visible(tr_mf_of(m), lo, u1, u2);
        double dl = v3_dot(lo, h);
        if (!(dl > 0.0)) return 0;
        *li = v3_sub(v3_scale(h, 2.0 * dl), lo);
    } else {
        *li = tr_cosine_hemisphere(u1, u2);
    }
    if (!(li->z > 0.0)) return 0;
    *pdf = plastic_pdf(m, lo, *li);
    if (!(*pdf > 0.0)) return 0;
    *weight = v3_scale(plastic_eval(m, rho, lo, *li, NULL), 1.0 / *pdf);
    return 1;
}

/* ---- the kinds (bsdf.h) ---- */

static vec3 eval(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    if (tr_bsdf_off_side(f, wi)) return v3(0, 0, 0);
    return plastic_eval(f->m, tr_texture_eval_hit(f->sc, f->m->color_texture, f->hit), f->lo, li, NULL);
}

static vec3 eval_split(const tr_bsdf_frame *f, vec3 wi, vec3 li, vec3 *split) {
    if (tr_bsdf_off_side(f, wi)) return v3(0, 0, 0);
    return plastic_eval(f->m, tr_texture_eval_hit(f->sc, f->m->color_texture, f->hit), f->lo, li, split);
}

static double pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    (void)wi;
    return plastic_pdf(f->m, f->lo, li);
}

static int sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    vec3 li;
    vec3 rho = tr_texture_eval_hit(f->sc, f->m->color_texture, f->hit);
    if (!plastic_sample(f->m, rho, f->lo, u0, u1, u2, &li, &out->weight, &out->pdf, &out->delta, &out->kind))
        return 0;
    out->wi = tr_bsdf_to_world(f, li);
    if (tr_bsdf_off_side(f, out->wi)) return 0;
    return 1;
}

/* Whitted at the smooth plastic: its coat's mirror, weighted by the specular F (the diffuse
 * base is lit directly) */
static void coat_branches(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo,
                          tr_bsdf_branches *out) {
    (void)sc;
    out->n = 0;
    vec3 n = v3_dot(wo, hit->ns) >= 0.0 ? hit->ns : v3_neg(hit->ns);
    double c = v3_dot(wo, n);
    if (!(c > 0.0) || (!m->two_sided && v3_dot(wo, hit->ng) < 0.0)) return;
    out->wi[0] = v3_sub(v3_scale(n, 2.0 * c), wo);
    out->weight[0] = v3_scale(m->specular, tr_fresnel_dielectric(c, 1.0, m->ior));
    out->n = 1;
}

const tr_bsdf_kind tr_plastic_bsdf = {
    .name = "plastic", .eval = eval, .eval_split = eval_split, .pdf = pdf, .sample = sample, .branches = coat_branches,
    .reflects_only = tr_bsdf_always, .reads = TR_READS_ALL,
};

const tr_bsdf_kind tr_rough_plastic_bsdf = {
    .name = "roughplastic", .eval = eval, .eval_split = eval_split, .pdf = pdf, .sample = sample, .reflects_only = tr_bsdf_always,
    .reads = TR_READS_ALL,
};
