/* principled.c: Mitsuba 3's `principled` BSDF (Burley, "Physically Based Shading at Disney",
 * 2012, and "Extending the Disney BRDF to a BSDF with Integrated Subsurface Scattering", 2015),
 * term for term as Mitsuba evaluates it, in the local shading frame (z = normal, not turned:
 * the viewer's side decides; lo toward the viewer, li toward the light).  eval returns
 * f cos theta_li.
 *
 * With brdf = (1 - metallic)(1 - spec_trans), bsdf = (1 - metallic) spec_trans, eta the
 * interior / exterior index and eta_p = eta seen from outside (1 / eta from inside):
 *   specular   F_p D G / (4 |cos_o|), h = normalize(lo + li), D and G Smith GGX with
 *              alpha_u = max(1e-3, r^2 / a), alpha_v = max(1e-3, r^2 a), a = sqrt(1 - 0.9 aniso);
 *              F_p = (1 - m)(1 - tint) F_d + m S(base) + (1 - m) tint S(c_tint R0(eta)) outside,
 *              bsdf F_d inside; F_d the exact dielectric Fresnel at lo.h, S(R0) Schlick's
 *              R0 + (1 - R0)(1 - cos)^5 (cos of the transmitted ray where eta_i < eta_t
 *              fails), c_tint = base / luminance(base)
 *   transmission  sqrt(base) bsdf |(1 - F_d) D G eta_p^2 (lo.h)(li.h) / (cos_o (lo.h + eta_p li.h)^2)|
 *              / eta_p^2 (radiance), h = normalize(lo + eta_p li)
 *   clearcoat  0.25 clearcoat S_0.04(lo.h) D_GTR1(h) G_cc |cos_i|, GTR1 alpha = lerp(0.1, 0.001,
 *              gloss), G_cc separable Smith GGX of alpha 0.25 (as Mitsuba: no 1 / (4 cos cos))
 *   diffuse    brdf base / pi |cos_i| lerp(f_d + f_retro, f_ss, flatness), outside only:
 *              f_d = (1 - F_o/2)(1 - F_i/2), F = (1 - cos)^5, R_r = 2 r (h.li)^2,
 *              f_retro = R_r (F_o + F_i + F_o F_i (R_r - 1)), f_ss Hanrahan-Krueger's
 *   sheen      sheen (1 - m) (1 - h.li)^5 lerp(1, c_tint, sheen_tint) |cos_i|, outside, with
 *              the diffuse lobe (brdf > 0)
 * Every microfacet lobe needs lo and li on the microfacet's sides the way Mitsuba's
 * mac_mic_compatibility does.  Sampling: the lobe is chosen in proportion to its estimated
 * albedo (lobe_odds; Mitsuba's odds give the specular lobe of a mostly diffuse surface half
 * the bounces) and the microfacet normal drawn from the visible normals, as Mitsuba does.
 */
#include "../bsdf.h"
#include "../microfacet.h"
#include "../texture.h"
#include "../warp.h"
#include "lobes.h"

/* the weights at a hit: the ones both models share, then principled's (metallic, clearcoat,
 * gloss) or principledthin's (eta, diff_trans, halved to Mitsuba's 0..1) */
typedef struct {
    vec3 base;
    double roughness, anisotropic, spec_trans, spec_tint, sheen, sheen_tint, flatness;
    double metallic, clearcoat, gloss; /* principled */
    double eta, diff_trans;            /* principledthin */
    int32_t dcos;                      /* the material's mf_dcos (TR_EST_VISIBLE off) */
    int32_t mitsuba_odds;              /* the scene's estimator_off has TR_EST_LOBE_ALBEDO */
} weights;

/* Mitsuba's luminance (linear sRGB primaries) */
static inline double luminance(vec3 c) { return 0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z; }

static double weight_at(const tr_scene *sc, int32_t tex, const tr_hit *hit) {
    return luminance(tr_texture_eval_hit(sc, tex, hit));
}

static weights weights_at(const tr_scene *sc, const tr_material *m, const tr_hit *hit) {
    const int32_t *t = m->principled;
    weights w = {0};
    w.dcos = m->mf_dcos;
    w.mitsuba_odds = (sc->estimator_off & TR_EST_LOBE_ALBEDO) != 0;
    w.base = tr_texture_eval_hit(sc, m->color_texture, hit);
    w.roughness = weight_at(sc, t[TR_PR_ROUGHNESS], hit);
    w.anisotropic = weight_at(sc, t[TR_PR_ANISOTROPIC], hit);
    w.spec_trans = weight_at(sc, t[TR_PR_SPEC_TRANS], hit);
    w.spec_tint = weight_at(sc, t[TR_PR_SPEC_TINT], hit);
    w.sheen = weight_at(sc, t[TR_PR_SHEEN], hit);
    w.sheen_tint = weight_at(sc, t[TR_PR_SHEEN_TINT], hit);
    w.flatness = weight_at(sc, t[TR_PR_FLATNESS], hit);
    if (m->type == TR_MAT_PRINCIPLED) {
        w.metallic = weight_at(sc, t[TR_PR_METALLIC], hit);
        w.clearcoat = weight_at(sc, t[TR_PR_CLEARCOAT], hit);
        w.gloss = weight_at(sc, t[TR_PR_CLEARCOAT_GLOSS], hit);
    } else {
        w.eta = weight_at(sc, t[TR_PR_ETA], hit);
        w.diff_trans = 0.5 * weight_at(sc, t[TR_PR_DIFF_TRANS], hit);
    }
    return w;
}

/* the weights at the hit, from the shading point's cache when the integrator keeps one (bsdf.h):
 * the ten or twelve texture lookups once per shading point, not in each of eval, pdf and sample */
_Static_assert(sizeof(weights) <= TR_CLOSURE_BYTES, "the weights fit a tr_shading slot");
static const weights *weights_of(const tr_scene *sc, const tr_material *m, const tr_hit *hit, weights *local) {
    int fresh = 1;
    weights *w = tr_closure_slot_for(hit, m, 0.0, 0, &fresh);
    if (!w) w = local;
    if (fresh) *w = weights_at(sc, m, hit);
    return w;
}

/* Mitsuba's calc_dist_params: GGX of roughness r and anisotropy a */
static tr_microfacet spec_distribution(const weights *w, double roughness) {
    double r2 = roughness * roughness, a = sqrt(1.0 - 0.9 * w->anisotropic);
    tr_microfacet d = {TR_MF_GGX, tr_fmax(1e-3, r2 / a), tr_fmax(1e-3, r2 * a), w->dcos};
    return d;
}

static inline double schlick_weight(double c) {
    double m = tr_clamp(1.0 - c, 0.0, 1.0);
    return m * m * m * m * m;
}

/* Schlick's Fresnel with R0 at the cosine ci on the microfacet (negative: from inside), using
 * the transmitted cosine where the ray goes into the optically thinner side */
static double schlick(double r0, double ci, double eta) {
    double eta_it = ci >= 0.0 ? eta : 1.0 / eta, eta_ti = 1.0 / eta_it;
    double ct2 = 1.0 - (1.0 - ci * ci) * eta_ti * eta_ti;
    double ct = sqrt(tr_fmax(ct2, 0.0));
    double s = eta_it > 1.0 ? schlick_weight(fabs(ci)) : schlick_weight(ct);
    return r0 + (1.0 - r0) * s;
}

static inline vec3 tint_color(vec3 base) {
    double lum = luminance(base);
    return lum > 0.0 ? v3_scale(base, 1.0 / lum) : v3(1, 1, 1);
}

/* lo and li on the sides of the microfacet m that reflection (or refraction) needs */
static int compatible(vec3 m, vec3 lo, vec3 li, int reflection) {
    double s = lo.z >= 0.0 ? 1.0 : -1.0;
    if (!(v3_dot(lo, m) * s > 0.0)) return 0;
    return reflection ? v3_dot(li, m) * s > 0.0 : v3_dot(li, m) * s < 0.0;
}

/* Smith's separable GGX G1 of the clearcoat (Mitsuba's smith_ggx1) */
static double smith_ggx1(vec3 v, vec3 h, double alpha) {
    if (v3_dot(v, h) * v.z <= 0.0) return 0.0;
    if (v.z == 1.0) return 1.0;
    double c2 = v.z * v.z, t2 = (1.0 - c2) / c2;
    return 2.0 / (1.0 + sqrt(1.0 + alpha * alpha * t2));
}

static double gtr1_d(vec3 h, double alpha) {
    double a2 = alpha * alpha, c = h.z;
    double r = (a2 - 1.0) / (TR_PI * log(a2) * (1.0 + (a2 - 1.0) * c * c));
    return r * c > 1e-20 ? r : 0.0;
}

static vec3 gtr1_sample(double alpha, double u1, double u2) {
    double a2 = alpha * alpha, sp, cp;
    tr_sincos_turn(u1, &sp, &cp);
    double c2 = (1.0 - pow(a2, 1.0 - u2)) / (1.0 - a2);
    double st = sqrt(tr_fmax(0.0, 1.0 - c2)), ct = sqrt(tr_fmax(0.0, c2));
    return v3(cp * st, sp * st, ct);
}

static inline double gloss_alpha(double g) { return 0.1 + (0.001 - 0.1) * g; }

/* the half vector of (lo, li), turned to +z (reflect: li on lo's side) */
static vec3 half_vector(vec3 lo, vec3 li, double eta_p, int reflect) {
    vec3 h = v3_normalize(v3_add(lo, v3_scale(li, reflect ? 1.0 : eta_p)));
    return h.z < 0.0 ? v3_neg(h) : h;
}

static vec3 principled_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li,
                            vec3 *split) {
    if (lo.z == 0.0) return v3(0, 0, 0);
    weights local;
    const weights *w = weights_of(sc, m, hit, &local);
    double brdf = (1.0 - w->metallic) * (1.0 - w->spec_trans), bsdf = (1.0 - w->metallic) * w->spec_trans;
    int reflect = lo.z * li.z > 0.0, refract = lo.z * li.z < 0.0;
    if (!reflect && !refract) return v3(0, 0, 0);
    int front = lo.z > 0.0;
    double eta = m->ior, eta_p = front ? eta : 1.0 / eta;
    vec3 h = half_vector(lo, li, eta_p, reflect);
    double lh = v3_dot(lo, h), F = tr_fresnel_signed(lh, eta);
    tr_microfacet d = spec_distribution(w, w->roughness);
    double D = tr_mf_d(d, h), G = tr_mf_g1(d, lo, h) * tr_mf_g1(d, li, h);
    double ci = fabs(li.z), co = fabs(lo.z);
    vec3 value = v3(0, 0, 0);
    if (reflect && compatible(h, lo, li, 1) && F > 0.0) {
        vec3 Fp;
        if (front) {
            vec3 tint = tint_color(w->base);
            double eta_it = lh >= 0.0 ? eta : 1.0 / eta, r0 = (eta_it - 1.0) / (eta_it + 1.0);
            r0 *= r0;
            vec3 sm = v3(schlick(w->base.x, lh, eta), schlick(w->base.y, lh, eta), schlick(w->base.z, lh, eta));
            vec3 st = v3(schlick(tint.x * r0, lh, eta), schlick(tint.y * r0, lh, eta), schlick(tint.z * r0, lh, eta));
            double fd = (1.0 - w->metallic) * (1.0 - w->spec_tint) * F;
            Fp = v3_add(v3(fd, fd, fd),
                        v3_add(v3_scale(sm, w->metallic), v3_scale(st, (1.0 - w->metallic) * w->spec_tint)));
        } else {
            Fp = v3(bsdf * F, bsdf * F, bsdf * F);
        }
        tr_lobe_add(&value, split, TR_LOBE_GLOSSY, v3_scale(Fp, D * G / (4.0 * co)));
    }
    if (refract && bsdf > 0.0 && compatible(h, lo, li, 0) && F < 1.0) {
        double hl = v3_dot(li, h), den = lh + eta_p * hl;
        double t = fabs((1.0 - F) * D * G * eta_p * eta_p * lh * hl / (lo.z * den * den)) / (eta_p * eta_p);
        tr_lobe_add(&value, split, TR_LOBE_TRANSMISSION, v3_scale(v3(sqrt(w->base.x), sqrt(w->base.y), sqrt(w->base.z)), bsdf * t));
    }
    if (!reflect || !front) return value;
    if (w->clearcoat > 0.0 && compatible(h, lo, li, 1)) {
        double Fcc = schlick(0.04, lh, eta);
        double Gcc = smith_ggx1(lo, h, 0.25) * smith_ggx1(li, h, 0.25);
        double c = 0.25 * w->clearcoat * Fcc * gtr1_d(h, gloss_alpha(w->gloss)) * Gcc * ci;
        tr_lobe_add(&value, split, TR_LOBE_GLOSSY, v3(c, c, c));
    }
    if (brdf > 0.0) {
        double Fo = schlick_weight(ci), Fi = schlick_weight(co); /* Mitsuba's o is our light side */
        double f_diff = (1.0 - 0.5 * Fi) * (1.0 - 0.5 * Fo);
        double cd = v3_dot(h, li), Rr = 2.0 * w->roughness * cd * cd;
        double f = f_diff + Rr * (Fo + Fi + Fo * Fi * (Rr - 1.0));
        if (w->flatness > 0.0) {
            double fss90 = 0.5 * Rr;
            double fss = (1.0 + (fss90 - 1.0) * Fo) * (1.0 + (fss90 - 1.0) * Fi);
            double f_ss = 1.25 * (fss * (1.0 / (ci + co) - 0.5) + 0.5);
            f += (f_ss - f) * w->flatness;
        }
        tr_lobe_add(&value, split, TR_LOBE_DIFFUSE, v3_scale(w->base, brdf * ci * TR_INV_PI * f));
        if (w->sheen > 0.0 && w->metallic < 1.0) {
            vec3 tint = tint_color(w->base);
            vec3 cs = v3_add(v3(1, 1, 1), v3_scale(v3_sub(tint, v3(1, 1, 1)), w->sheen_tint));
            tr_lobe_add(&value, split, TR_LOBE_DIFFUSE, v3_scale(cs, w->sheen * (1.0 - w->metallic) * schlick_weight(fabs(cd)) * ci));
        }
    }
    return value;
}

/* The lobe probabilities: diffuse, clearcoat, specular, transmission.  Outside, the three
 * sampling strategies (diffuse, clearcoat, the specular microfacet) are chosen in proportion to
 * an estimate of each lobe's albedo seen from lo (Fresnel-weighted, as Cycles and pbrt-v4
 * weigh their lobes), each lobe that is present at least TR_LOBE_FLOOR: a mostly diffuse
 * dielectric then spends a few percent of its bounces, not half (Mitsuba's odds, brdf :
 * clearcoat / 4 : 1), on its faint specular lobe.  The microfacet strategy's share is split
 * between reflection and transmission at the drawn microfacet h by Mitsuba's rule,
 * 1 - bsdf (1 - F(lo.h)) : bsdf (1 - F(lo.h)).  Inside: F and 1 - F.  The estimate reads only
 * lo and the weights, so sample and pdf agree exactly (the pdf is the mixture's: one-sample
 * MIS between the lobes, balance heuristic). */
#define TR_LOBE_FLOOR 0.05
static void lobe_odds(const weights *w, int front, double co, double eta, double F, double p[4]) {
    double bsdf = (1.0 - w->metallic) * w->spec_trans, brdf = (1.0 - w->metallic) * (1.0 - w->spec_trans);
    if (!front) {
        p[0] = p[1] = 0.0;
        p[2] = F;
        p[3] = 1.0 - F;
        return;
    }
    if (w->mitsuba_odds) { /* brdf : clearcoat / 4 : 1 - bsdf (1 - F) : bsdf (1 - F), normalised */
        double sum = brdf + 0.25 * w->clearcoat + 1.0;
        p[0] = brdf / sum;
        p[1] = 0.25 * w->clearcoat / sum;
        p[2] = (1.0 - bsdf * (1.0 - F)) / sum;
        p[3] = bsdf * (1.0 - F) / sum;
        return;
    }
    double Fd = tr_fresnel_signed(co, eta), sw = schlick_weight(co);
    double r0 = (eta - 1.0) / (eta + 1.0);
    r0 *= r0;
    double lb = luminance(w->base), tint = lb > 0.0 ? 1.0 : 0.0; /* luminance(c_tint) is 1 */
    double spec = (1.0 - w->metallic) * (1.0 - w->spec_tint) * Fd + w->metallic * (lb + (1.0 - lb) * sw) +
                  (1.0 - w->metallic) * w->spec_tint * (tint * r0 + (1.0 - tint * r0) * sw);
    vec3 sb = v3(sqrt(w->base.x), sqrt(w->base.y), sqrt(w->base.z));
    double est[3] = {brdf * lb + (1.0 - w->metallic) * w->sheen * (brdf > 0.0) * 0.1,
                     0.25 * w->clearcoat * (0.04 + 0.96 * sw),
                     spec + bsdf * (1.0 - Fd) * luminance(sb)};
    int present[3] = {brdf > 0.0, w->clearcoat > 0.0, 1};
    double sum = 0.0;
    for (int k = 0; k < 3; ++k) sum += est[k] = present[k] ? tr_fmax(est[k], 0.0) : 0.0;
    if (!(sum > 0.0)) { /* nothing reflects (a black base): Mitsuba's odds */
        est[0] = brdf;
        est[1] = 0.25 * w->clearcoat;
        est[2] = 1.0;
        sum = est[0] + est[1] + est[2];
    }
    double total = 0.0;
    for (int k = 0; k < 3; ++k) {
        est[k] = present[k] ? tr_fmax(est[k] / sum, TR_LOBE_FLOOR) : 0.0;
        total += est[k];
    }
    p[0] = est[0] / total;
    p[1] = est[1] / total;
    double pm = est[2] / total;
    p[2] = pm * (1.0 - bsdf * (1.0 - F));
    p[3] = pm * bsdf * (1.0 - F);
}

static double principled_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li) {
    if (lo.z == 0.0) return 0.0;
    weights local;
    const weights *w = weights_of(sc, m, hit, &local);
    int reflect = lo.z * li.z > 0.0, refract = lo.z * li.z < 0.0;
    if (!reflect && !refract) return 0.0;
    int front = lo.z > 0.0;
    double eta = m->ior, eta_p = front ? eta : 1.0 / eta;
    vec3 h = half_vector(lo, li, eta_p, reflect);
    double lh = v3_dot(lo, h), hl = v3_dot(li, h);
    double p[4];
    lobe_odds(w, front, fabs(lo.z), eta, tr_fresnel_signed(lh, eta), p);
    double dwh = reflect ? fabs(1.0 / (4.0 * hl)) : fabs(eta_p * eta_p * hl / ((lh + eta_p * hl) * (lh + eta_p * hl)));
    double pdf = 0.0;
    double Dh = tr_mf_pdf(spec_distribution(w, w->roughness), lo, h);
    if (reflect) {
        if (compatible(h, lo, li, 1)) {
            pdf += p[2] * Dh * dwh;
            if (p[1] > 0.0) pdf += p[1] * gtr1_d(h, gloss_alpha(w->gloss)) * h.z * dwh;
        }
        if (front) pdf += p[0] * fabs(li.z) * TR_INV_PI;
    } else if (p[3] > 0.0 && compatible(h, lo, li, 0)) {
        pdf += p[3] * Dh * dwh;
    }
    return pdf;
}

static int principled_sample(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, double u0,
                         double u1, double u2, vec3 *li, int *kind) {
    if (lo.z == 0.0) return 0;
    weights local;
    const weights *w = weights_of(sc, m, hit, &local);
    int front = lo.z > 0.0;
    double eta = m->ior;
    vec3 h = tr_mf_sample_visible(spec_distribution(w, w->roughness), lo, u1, u2);
    double p[4];
    lobe_odds(w, front, fabs(lo.z), eta, tr_fresnel_signed(v3_dot(lo, h), eta), p);
    *kind = u0 < p[0] ? TR_LOBE_DIFFUSE : u0 < p[0] + p[1] + p[2] ? TR_LOBE_GLOSSY : TR_LOBE_TRANSMISSION;
    if (u0 < p[0]) {
        *li = tr_cosine_hemisphere(u1, u2);
        return li->z > 0.0;
    }
    if (u0 < p[0] + p[1]) h = gtr1_sample(gloss_alpha(w->gloss), u1, u2);
    if (u0 < p[0] + p[1] + p[2]) {
        *li = v3_sub(v3_scale(h, 2.0 * v3_dot(lo, h)), lo);
        return lo.z * li->z > 0.0 && compatible(h, lo, *li, 1);
    }
    if (!tr_refract_mf(lo, h, eta, li)) return 0;
    return lo.z * li->z < 0.0 && compatible(h, lo, *li, 0);
}

/* ---- principledthin: Mitsuba's thin sheet, the same from both sides --------------------
 * In the frame turned to the viewer (lo.z > 0; li mirrored with it), ts = spec_trans,
 * td = diff_trans / 2, h = normalize(lo + (li.x, li.y, |li.z|)):
 *   reflection    ts F_t D G / (4 cos_o), F_t = lerp(F_d, S(c_tint R0(eta)), spec_tint)
 *   transmission  ts base (1 - F_d) D' G' / (4 cos_o), roughness (0.65 eta - 0.35) r
 *   diffuse       (1 - ts)(1 - td) base / pi |cos_i| lerp(f_d + f_retro, f_ss, flatness),
 *                 sheen (1 - ts)(1 - td) sheen (1 - h.li)^5 c_sheen |cos_i|
 *   translucency  (1 - ts) td base / pi |cos_i|
 * lobe odds ts / 2, ts / 2, (1 - ts)(1 - td), (1 - ts) td. */
static void thin_odds(const weights *w, double p[4]) {
    p[0] = 0.5 * w->spec_trans;
    p[1] = 0.5 * w->spec_trans;
    p[2] = (1.0 - w->spec_trans) * (1.0 - w->diff_trans);
    p[3] = (1.0 - w->spec_trans) * w->diff_trans;
    double s = p[0] + p[1] + p[2] + p[3];
    for (int k = 0; k < 4; ++k) p[k] = s > 0.0 ? p[k] / s : 0.0;
}

/* the viewer's side: both directions mirrored through the origin when lo is below */
static inline void thin_turn(vec3 *lo, vec3 *li) {
    if (lo->z < 0.0) {
        *lo = v3_neg(*lo);
        *li = v3_neg(*li);
    }
}

static vec3 principled_thin_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li,
                                 vec3 *split) {
    if (lo.z == 0.0) return v3(0, 0, 0);
    thin_turn(&lo, &li);
    weights local;
    const weights *w = weights_of(sc, m, hit, &local);
    int reflect = li.z > 0.0, refract = li.z < 0.0;
    vec3 lr = v3(li.x, li.y, fabs(li.z));
    vec3 h = v3_normalize(v3_add(lo, lr));
    double co = lo.z, ci = fabs(li.z);
    vec3 value = v3(0, 0, 0);
    if (w->spec_trans > 0.0) {
        double F = tr_fresnel_signed(v3_dot(lo, h), w->eta);
        if (reflect && compatible(h, lo, li, 1)) {
            tr_microfacet d = spec_distribution(w, w->roughness);
            double DG = tr_mf_d(d, h) * tr_mf_g1(d, lo, h) * tr_mf_g1(d, li, h);
            double r0 = (w->eta - 1.0) / (w->eta + 1.0);
            vec3 tint = tint_color(w->base), Ft;
            double lh = v3_dot(lo, h);
            Ft.x = F + (schlick(tint.x * r0 * r0, lh, w->eta) - F) * w->spec_tint;
            Ft.y = F + (schlick(tint.y * r0 * r0, lh, w->eta) - F) * w->spec_tint;
            Ft.z = F + (schlick(tint.z * r0 * r0, lh, w->eta) - F) * w->spec_tint;
            if (!(w->spec_tint > 0.0)) Ft = v3(F, F, F);
            tr_lobe_add(&value, split, TR_LOBE_GLOSSY, v3_scale(Ft, w->spec_trans * DG / (4.0 * co)));
        }
        if (refract && compatible(h, lo, li, 0)) {
            tr_microfacet d = spec_distribution(w, (0.65 * w->eta - 0.35) * w->roughness);
            double DG = tr_mf_d(d, h) * tr_mf_g1(d, lo, h) * tr_mf_g1(d, li, h);
            tr_lobe_add(&value, split, TR_LOBE_TRANSMISSION, v3_scale(w->base, w->spec_trans * (1.0 - F) * DG / (4.0 * co)));
        }
    }
    if (reflect && w->spec_trans < 1.0 && w->diff_trans < 1.0) {
        double Fo = schlick_weight(ci), Fi = schlick_weight(co);
        double f = (1.0 - 0.5 * Fi) * (1.0 - 0.5 * Fo);
        double cd = v3_dot(h, li), Rr = 2.0 * w->roughness * cd * cd;
        f += Rr * (Fo + Fi + Fo * Fi * (Rr - 1.0));
        if (w->flatness > 0.0) {
            double fss90 = 0.5 * Rr;
            double fss = (1.0 + (fss90 - 1.0) * Fo) * (1.0 + (fss90 - 1.0) * Fi);
            double f_ss = 1.25 * (fss * (1.0 / (ci + co) - 0.5) + 0.5);
            f += (f_ss - f) * w->flatness;
        }
        double k = (1.0 - w->spec_trans) * (1.0 - w->diff_trans);
        tr_lobe_add(&value, split, TR_LOBE_DIFFUSE, v3_scale(w->base, k * ci * TR_INV_PI * f));
        if (w->sheen > 0.0) {
            vec3 tint = tint_color(w->base);
            vec3 cs = v3_add(v3(1, 1, 1), v3_scale(v3_sub(tint, v3(1, 1, 1)), w->sheen_tint));
            tr_lobe_add(&value, split, TR_LOBE_DIFFUSE, v3_scale(cs, w->sheen * k * schlick_weight(fabs(cd)) * ci));
        }
    }
    if (refract && w->spec_trans < 1.0 && w->diff_trans > 0.0)
        tr_lobe_add(&value, split, TR_LOBE_DIFFUSE, v3_scale(w->base, (1.0 - w->spec_trans) * w->diff_trans * TR_INV_PI * ci));
    return value;
}

static double principled_thin_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li) {
    if (lo.z == 0.0) return 0.0;
    thin_turn(&lo, &li);
    weights local;
    const weights *w = weights_of(sc, m, hit, &local);
    double p[4];
    thin_odds(w, p);
    int reflect = li.z > 0.0, refract = li.z < 0.0;
    double pdf = 0.0;
    if (w->spec_trans > 0.0) {
        vec3 lr = v3(li.x, li.y, fabs(li.z));
        vec3 h = v3_normalize(v3_add(lo, lr));
        double dwh = fabs(1.0 / (4.0 * v3_dot(lr, h)));
        if (reflect && compatible(h, lo, li, 1))
            pdf += p[0] * tr_mf_pdf(spec_distribution(w, w->roughness), lo, h) * dwh;
        if (refract && compatible(h, lo, li, 0))
            pdf += p[1] * tr_mf_pdf(spec_distribution(w, (0.65 * w->eta - 0.35) * w->roughness), lo, h) * dwh;
    }
    if (reflect) pdf += p[2] * li.z * TR_INV_PI;
    if (refract) pdf += p[3] * -li.z * TR_INV_PI;
    return pdf;
}

static int principled_thin_sample(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, double u0,
                              double u1, double u2, vec3 *li, int *kind) {
    if (lo.z == 0.0) return 0;
    double s = lo.z < 0.0 ? -1.0 : 1.0;
    lo = v3_scale(lo, s);
    weights local;
    const weights *w = weights_of(sc, m, hit, &local);
    double p[4];
    thin_odds(w, p);
    /* translucency is a diffuse bounce, as Cycles labels it */
    *kind = u0 < p[0] ? TR_LOBE_GLOSSY : u0 < p[0] + p[1] ? TR_LOBE_TRANSMISSION : TR_LOBE_DIFFUSE;
    vec3 d;
    if (u0 < p[0] + p[1]) {
        int transmit = u0 >= p[0];
        vec3 h = tr_mf_sample_visible(
            spec_distribution(w, transmit ? (0.65 * w->eta - 0.35) * w->roughness : w->roughness), lo, u1, u2);
        d = v3_sub(v3_scale(h, 2.0 * v3_dot(lo, h)), lo);
        if (transmit) d.z = -d.z;
        if (transmit ? !(d.z < 0.0) : !(d.z > 0.0)) return 0;
        if (!compatible(h, lo, d, !transmit)) return 0;
    } else {
        d = tr_cosine_hemisphere(u1, u2);
        if (u0 >= p[0] + p[1] + p[2]) d.z = -d.z;
        if (d.z == 0.0) return 0;
    }
    *li = v3_scale(d, s);
    return 1;
}

/* ---- the kinds (bsdf.h) ---- */

static vec3 kind_eval(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    return tr_bsdf_interface_eval(f, wi, li, principled_eval);
}

static vec3 kind_eval_split(const tr_bsdf_frame *f, vec3 wi, vec3 li, vec3 *split) {
    return tr_bsdf_interface_split(f, wi, li, principled_eval, split);
}

static double kind_pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    return tr_bsdf_interface_pdf(f, wi, li, principled_pdf);
}

static int kind_sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    vec3 li;
    if (!principled_sample(f->sc, f->m, f->hit, f->lo, u0, u1, u2, &li, &out->kind)) return 0;
    return tr_bsdf_interface_sample(f, li, principled_eval, principled_pdf, 1, out);
}

static vec3 thin_kind_eval(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    return tr_bsdf_interface_eval(f, wi, li, principled_thin_eval);
}

static vec3 thin_kind_eval_split(const tr_bsdf_frame *f, vec3 wi, vec3 li, vec3 *split) {
    return tr_bsdf_interface_split(f, wi, li, principled_thin_eval, split);
}

static double thin_kind_pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    return tr_bsdf_interface_pdf(f, wi, li, principled_thin_pdf);
}

/* the thin sheet does not bend light */
static int thin_kind_sample(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out) {
    vec3 li;
    if (!principled_thin_sample(f->sc, f->m, f->hit, f->lo, u0, u1, u2, &li, &out->kind)) return 0;
    return tr_bsdf_interface_sample(f, li, principled_thin_eval, principled_thin_pdf, 0, out);
}

/* reflects only where its specular transmission is a constant zero */
static int reflects_only(const tr_scene *sc, const tr_material *m) {
    return tr_texture_is_zero(sc, m->principled[TR_PR_SPEC_TRANS]);
}

const tr_bsdf_kind tr_principled_bsdf = {
    .name = "principled", .eval = kind_eval, .eval_split = kind_eval_split, .pdf = kind_pdf, .sample = kind_sample,
    .reflects_only = reflects_only, .reads_uv = tr_bsdf_always, .reads = TR_READS_ALL,
    .interface = 1, .tangent_frame = 1,
};

const tr_bsdf_kind tr_principled_thin_bsdf = {
    .name = "principledthin", .eval = thin_kind_eval, .eval_split = thin_kind_eval_split, .pdf = thin_kind_pdf, .sample = thin_kind_sample,
    .reads_uv = tr_bsdf_always, .reads = TR_READS_ALL, .interface = 1, .tangent_frame = 1,
};
