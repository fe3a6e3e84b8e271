/* pbr.c: the physically based materials (bsdf.h), in Mitsuba 3's conventions.
 *
 * diffuse          f = rho / pi, cosine-weighted sampling (pdf = cos / pi)
 * conductor        perfect mirror, weight = specular_reflectance * F_conductor(eta, k)
 *                  (eta = 0, k = 1 is Mitsuba's "none": a 100 % mirror)
 * dielectric       smooth glass: exact Fresnel F; reflect with probability F, refract
 *                  otherwise, transmitted radiance scaled by 1 / eta^2 (eta = int/ext)
 * roughconductor   microfacets (GGX or Beckmann, microfacet.h): f = F(wi.h) D(h) G1(wi) G1(wo) /
 *                  (4 cos_i cos_o), Mitsuba's alpha, h sampled from D(h) cos(theta_h)
 * roughdielectric  materials/rough_dielectric.c
 * plastic, roughplastic   materials/plastic.c
 * principled, principledthin   materials/principled.c
 * blender_principled   materials/blender_principled.c
 */
#include "../bsdf.h"
#include "../material.h"
#include "../texture.h"
#include "lobes.h"

#include <stdlib.h>

int tr_material_is_pbr(const tr_material *m) { return m->type >= TR_MAT_DIFFUSE; }

int tr_bsdf_has_smooth(const tr_material *m) {
    if (m->type == TR_MAT_BLEND) return m->blend_smooth;
    return m->type == TR_MAT_DIFFUSE || m->type == TR_MAT_ROUGH_CONDUCTOR || m->type == TR_MAT_ROUGH_DIELECTRIC ||
           m->type == TR_MAT_PLASTIC || m->type == TR_MAT_ROUGH_PLASTIC || m->type == TR_MAT_PRINCIPLED ||
           m->type == TR_MAT_PRINCIPLED_THIN || m->type == TR_MAT_BLENDER_PRINCIPLED;
}

int tr_material_reads_uv(const tr_scene *s, int32_t material) {
    if (material < 0 || material >= s->n_materials) return 1;
    const tr_material *m = &s->materials[material];
    if (m->type == TR_MAT_PRINCIPLED || m->type == TR_MAT_PRINCIPLED_THIN) return 1;
    if (m->type == TR_MAT_BLENDER_PRINCIPLED) /* isotropic: only its textures read uv */
        for (int k = 0; k < TR_BP_COUNT; ++k)
            if (tr_texture_reads_uv(s, m->principled[k])) return 1;
    if (m->alpha_v > 0.0 && m->alpha_v != m->alpha) return 1;
    if (tr_texture_reads_uv(s, m->color_texture) || tr_texture_reads_uv(s, m->alpha_texture) ||
        tr_texture_reads_uv(s, m->alpha_v_texture) || tr_texture_reads_uv(s, m->opacity_texture) ||
        tr_texture_reads_uv(s, m->normal_texture) || tr_texture_reads_uv(s, m->bump_texture))
        return 1;
    if (m->type == TR_MAT_BLEND) /* a blend's parts are never blends (checked when the scene is read) */
        return tr_texture_reads_uv(s, m->blend_weight) || tr_material_reads_uv(s, m->blend_a) ||
               tr_material_reads_uv(s, m->blend_b);
    return 0;
}

int tr_material_draw_reads(const tr_scene *s, int32_t material) {
    if (material < 0 || material >= s->n_materials) return TR_READS_ALL;
    const tr_material *m = &s->materials[material];
    int mask = m->opacity_texture >= 0 ? TR_READS_U0 : 0; /* the mask's pass-through choice */
    switch (m->type) {
        case TR_MAT_DIFFUSE:
        case TR_MAT_ROUGH_CONDUCTOR: return mask | TR_READS_U12;
        case TR_MAT_CONDUCTOR: return mask;
        case TR_MAT_DIELECTRIC: return mask | TR_READS_U0;
        case TR_MAT_BLEND: /* u0 picks the part (and is rescaled for it); u1, u2 as the parts */
            return mask | TR_READS_U0 | ((tr_material_draw_reads(s, m->blend_a) | tr_material_draw_reads(s, m->blend_b)) & TR_READS_U12);
        default: return TR_READS_ALL; /* plastics, rough dielectrics, principled: all three */
    }
}

tr_status tr_material_commit(tr_material *m) { return tr_plastic_commit(m) ? TR_ERR_NOMEM : TR_OK; }

void tr_material_free(tr_material *m) {
    free(m->ext_trans);
    m->ext_trans = NULL;
}

void tr_frame(vec3 n, vec3 *s, vec3 *t) {
    /* Duff et al. 2017, "Building an orthonormal basis, revisited" */
    double sign = copysign(1.0, n.z);
    double a = -1.0 / (sign + n.z), b = n.x * n.y * a;
    *s = v3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    *t = v3(b, sign + n.y * n.y * a, -n.y);
}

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

double tr_ggx_d(double ch, double alpha) {
    if (ch <= 0.0) return 0.0;
    double c2 = ch * ch, a2 = alpha * alpha;
    double t = c2 * (a2 - 1.0) + 1.0;
    return a2 / (TR_PI * t * t);
}

double tr_ggx_g1(double cv, double alpha) {
    if (cv <= 0.0) return 0.0;
    double c2 = cv * cv;
    double tan2 = (1.0 - c2) / c2;
    return 2.0 / (1.0 + sqrt(1.0 + alpha * alpha * tan2));
}

/* The shading frame, turned to the viewer's side for two-sided materials.
 * Returns 0 when a one-sided material is seen from behind. */
static int local_frame(const tr_material *m, const tr_hit *hit, vec3 wo, vec3 *n, vec3 *s, vec3 *t) {
    vec3 nn = hit->ns;
    /* the interfaces and the principled materials are evaluated from either side as they are */
    int interface = m->type == TR_MAT_DIELECTRIC || m->type == TR_MAT_ROUGH_DIELECTRIC || m->type >= TR_MAT_PRINCIPLED;
    if (v3_dot(wo, hit->ng) < 0.0) {
        if (!m->two_sided && !interface) return 0;
        if (!interface) nn = v3_neg(nn);
    }
    *n = nn;
    /* anisotropic roughness is aligned with the texture tangent (Mitsuba's dp/du frame) */
    if (((m->alpha_v > 0.0 && m->alpha_v != m->alpha) || m->type >= TR_MAT_PRINCIPLED) && !v3_is_zero(hit->dpdu)) {
        vec3 sp = v3_sub(hit->dpdu, v3_scale(nn, v3_dot(nn, hit->dpdu)));
        if (v3_dot(sp, sp) > 0.0) {
            *s = v3_normalize(sp);
            *t = v3_cross(nn, *s);
            return 1;
        }
    }
    tr_frame(nn, s, t);
    return 1;
}

static inline vec3 to_local(vec3 v, vec3 s, vec3 t, vec3 n) { return v3(v3_dot(v, s), v3_dot(v, t), v3_dot(v, n)); }
static inline vec3 to_world(vec3 v, vec3 s, vec3 t, vec3 n) {
    return v3_add(v3_add(v3_scale(s, v.x), v3_scale(t, v.y)), v3_scale(n, v.z));
}

static vec3 rough_conductor_eval(const tr_material *m, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z <= 0.0) return v3(0, 0, 0);
    vec3 h = v3_normalize(v3_add(wo, wi));
    tr_microfacet d = tr_mf_of(m);
    double D = tr_mf_d(d, h);
    double G = tr_mf_g1(d, wo, h) * tr_mf_g1(d, wi, h);
    vec3 F = v3_mul(m->specular, tr_fresnel_conductor(v3_dot(wi, h), m->eta, m->k));
    return v3_scale(F, D * G / (4.0 * wo.z)); /* f cos_i = F D G / (4 cos_o) */
}

static double rough_conductor_pdf(const tr_material *m, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z <= 0.0) return 0.0;
    vec3 h = v3_normalize(v3_add(wo, wi));
    double dot = v3_dot(wo, h);
    if (dot <= 0.0) return 0.0;
    return tr_mf_pdf(tr_mf_of(m), wo, h) / (4.0 * dot);
}

/* a mask's opacity at the hit (1 for unmasked materials) */
static double opacity(const tr_scene *sc, const tr_material *m, const tr_hit *hit);
double tr_bsdf_opacity(const tr_scene *sc, const tr_material *m, const tr_hit *hit) { return opacity(sc, m, hit); }
static double opacity(const tr_scene *sc, const tr_material *m, const tr_hit *hit) {
    if (m->opacity_texture < 0) return 1.0;
    vec3 c = tr_texture_eval_hit(sc, m->opacity_texture, hit);
    return tr_clamp(tr_luminance(c), 0.0, 1.0);
}

static vec3 bsdf_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi);
static double bsdf_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi);

/* a blend's weight of its second material at the hit */
static double blend_weight(const tr_scene *sc, const tr_material *m, const tr_hit *hit) {
    vec3 c = tr_texture_eval_hit(sc, m->blend_weight, hit);
    return tr_clamp(tr_luminance(c), 0.0, 1.0);
}

/* Mitsuba's normalmap: the shading normal from a tangent-space map, n' = normalize(s x + t y
 * + n z) with (x, y, z) = 2 c - 1 and the frame s = dp/du made orthogonal to n, t = n x s
 * (for a mesh with vertex tangents: s = the tangent made orthogonal, t = sign n x s);
 * the material is then evaluated about n', light must lie on the same side of n and n', and
 * the bump-terminator shadowing below attenuates it.  Returns 0 (hit untouched) for
 * materials without one. */
/* Mitsuba's bumpmap: the shading normal of the surface displaced by scale h(u, v) along n,
 * n' = normalize(dp/du' x dp/dv') with dp/du' = dp/du + n (scale dh/du - n.dp/du) (and v),
 * turned to the geometric normal's side. */
static int bump_normal(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 *np) {
    double gu, gv;
    if (v3_is_zero(hit->dpdu) || v3_is_zero(hit->dpdv)) return 0;
    if (!tr_texture_gradient(sc, m->bump_texture, hit, &gu, &gv)) return 0;
    vec3 n = hit->ns;
    vec3 du = v3_add(hit->dpdu, v3_scale(n, m->bump_scale * gu - v3_dot(n, hit->dpdu)));
    vec3 dv = v3_add(hit->dpdv, v3_scale(n, m->bump_scale * gv - v3_dot(n, hit->dpdv)));
    vec3 c = v3_cross(du, dv);
    if (!(v3_dot(c, c) > 0.0)) return 0;
    *np = v3_normalize(c);
    if (v3_dot(*np, hit->ng) < 0.0) *np = v3_neg(*np);
    return 1;
}

static int normal_mapped(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, tr_hit *out) {
    if (m->normal_texture < 0 && m->bump_texture < 0) return 0;
    vec3 n = hit->ns, np;
    if (m->bump_texture >= 0) {
        if (!bump_normal(sc, m, hit, &np)) return 0;
    } else {
        vec3 c = tr_texture_eval_hit(sc, m->normal_texture, hit);
        vec3 nl = v3(2.0 * c.x - 1.0, 2.0 * c.y - 1.0, 2.0 * c.z - 1.0);
        vec3 s, t;
        /* the frame: the mesh's vertex tangent with its bitangent sign (Blender's MikkTSpace,
         * as Cycles uses it) where the mesh has one, else dp/du (Mitsuba's) */
        int has_tangent = !v3_is_zero(hit->tangent);
        vec3 tan = has_tangent ? hit->tangent : hit->dpdu;
        vec3 sp = v3_sub(tan, v3_scale(n, v3_dot(n, tan)));
        if (v3_dot(sp, sp) > 0.0) {
            s = v3_normalize(sp);
            t = v3_scale(v3_cross(n, s), has_tangent ? hit->tangent_sign : 1.0);
        } else {
            tr_frame(n, &s, &t);
        }
        np = v3_add(v3_add(v3_scale(s, nl.x), v3_scale(t, nl.y)), v3_scale(n, nl.z));
        if (!(v3_dot(np, np) > 0.0)) return 0;
        np = v3_normalize(np);
    }
    /* a mapped normal facing away from the viewer is mirrored about n (its tangential part
     * negated), as Mitsuba 3.9 does (measured: its normalmap then shades with exactly that) */
    if (v3_dot(wo, np) <= 0.0) np = v3_sub(v3_scale(n, 2.0 * v3_dot(np, n)), np);
    *out = *hit;
    out->ns = np;
    /* the material sees only the mapped frame, as Mitsuba's nested BSDF does: its geometric
     * side tests use the mapped normal too (the light test against n is same_side) */
    out->ng = out->ns;
    return 1;
}

static inline int same_side(vec3 w, vec3 n, vec3 np) { return v3_dot(w, n) * v3_dot(w, np) > 0.0; }

vec3 tr_bsdf_facing_normal(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo) {
    if (!m->reflect_only) return v3(0, 0, 0);
    /* a reflecting lobe needs wi on wo's side of the frame's normal n' (the mapped one, or ns),
     * and tr_bsdf_eval's same_side puts wi on the same side of ns as of n': so on the side of ns
     * that wo is of n' */
    double side = v3_dot(wo, hit->ns);
    tr_hit ph;
    if (normal_mapped(sc, m, hit, wo, &ph)) side = v3_dot(wo, ph.ns);
    return side < 0.0 ? v3_neg(hit->ns) : hit->ns;
}

/* The bump-terminator shadowing of Estevez et al. ("A microfacet-based shadowing function to
 * solve the bump terminator problem", Ray Tracing Gems, 2019), as Mitsuba's normalmap applies
 * it to light arriving from w: Smith's GGX G1 at the angle of w to the true normal n, with
 * alpha^2 = tan^2(angle between n and the mapped n') / 8 (clamped to 1).  Measured against
 * Mitsuba 3.9's normalmap evaluation. */
static double bump_shadowing(vec3 w, vec3 n, vec3 np) {
    double cd = tr_fmin(fabs(v3_dot(np, n)), 1.0);
    double a2 = tr_clamp(0.125 * (1.0 - cd * cd) / (cd * cd), 0.0, 1.0);
    double ci = tr_fmax(fabs(v3_dot(w, n)), 1e-6);
    double t2 = (1.0 - ci * ci) / (ci * ci);
    return 2.0 / (1.0 + sqrt(1.0 + a2 * t2));
}

vec3 tr_bsdf_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi) {
    double a = opacity(sc, m, hit);
    if (!(a > 0.0)) return v3(0, 0, 0);
    tr_hit ph;
    if (normal_mapped(sc, m, hit, wo, &ph)) {
        if (!same_side(wi, hit->ns, ph.ns)) return v3(0, 0, 0);
        a *= bump_shadowing(wi, hit->ns, ph.ns);
        hit = &ph;
    }
    if (m->type == TR_MAT_BLEND) {
        double w = blend_weight(sc, m, hit);
        vec3 fa = w < 1.0 ? bsdf_eval(sc, &sc->materials[m->blend_a], hit, wo, wi) : v3(0, 0, 0);
        vec3 fb = w > 0.0 ? bsdf_eval(sc, &sc->materials[m->blend_b], hit, wo, wi) : v3(0, 0, 0);
        return v3_scale(v3_add(v3_scale(fa, 1.0 - w), v3_scale(fb, w)), a);
    }
    return v3_scale(bsdf_eval(sc, m, hit, wo, wi), a);
}

double tr_bsdf_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi) {
    double a = opacity(sc, m, hit);
    if (!(a > 0.0)) return 0.0;
    tr_hit ph;
    if (normal_mapped(sc, m, hit, wo, &ph)) {
        if (!same_side(wi, hit->ns, ph.ns)) return 0.0;
        hit = &ph;
    }
    if (m->type == TR_MAT_BLEND) {
        double w = blend_weight(sc, m, hit);
        double pa = w < 1.0 ? bsdf_pdf(sc, &sc->materials[m->blend_a], hit, wo, wi) : 0.0;
        double pb = w > 0.0 ? bsdf_pdf(sc, &sc->materials[m->blend_b], hit, wo, wi) : 0.0;
        return a * ((1.0 - w) * pa + w * pb);
    }
    return a * bsdf_pdf(sc, m, hit, wo, wi);
}

/* a blend: one of its materials chosen by the weight, then, for a smooth sample, the pdf and
 * weight of the mixture (so MIS sees the same density the next-event estimate uses) */
static int blend_draw(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, double u0, double u1,
                      double u2, tr_bsdf_sample *out) {
    double w = blend_weight(sc, m, hit);
    int second = u0 < w;
    double uu = second ? u0 / w : (u0 - w) / (1.0 - w);
    const tr_material *pick = &sc->materials[second ? m->blend_b : m->blend_a];
    if (!tr_bsdf_draw_surface(sc, pick, hit, wo, tr_clamp(uu, 0.0, 1.0 - 1e-16), u1, u2, out)) return 0;
    if (out->delta) return 1; /* the chosen delta lobe: its weight stands (the choice's odds cancel) */
    double pdf = (1.0 - w) * bsdf_pdf(sc, &sc->materials[m->blend_a], hit, wo, out->wi) +
                 w * bsdf_pdf(sc, &sc->materials[m->blend_b], hit, wo, out->wi);
    if (!(pdf > 0.0)) return 0;
    vec3 f = v3_add(v3_scale(bsdf_eval(sc, &sc->materials[m->blend_a], hit, wo, out->wi), 1.0 - w),
                    v3_scale(bsdf_eval(sc, &sc->materials[m->blend_b], hit, wo, out->wi), w));
    out->pdf = pdf;
    out->weight = v3_scale(f, 1.0 / pdf);
    return 1;
}

/* Mitsuba's mask: with probability 1 - opacity the path goes straight on (a "null" vertex:
 * weight 1, a delta lobe for MIS, and a vertex that counts against max_depth: all three as
 * Mitsuba 3 renders it); otherwise the material's own sample, its pdf times the opacity. */
int tr_bsdf_draw(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, double u0, double u1,
                 double u2, tr_bsdf_sample *out) {
    double a = opacity(sc, m, hit);
    if (a < 1.0 && u0 >= a) {
        out->wi = v3_neg(wo);
        out->weight = v3(1, 1, 1);
        out->pdf = 0.0;
        out->delta = 1;
        out->eta = 1.0;
        out->null = 1;
        out->kind = TR_LOBE_TRANSPARENT;
        return 1;
    }
    double uu = a < 1.0 ? u0 / a : u0;
    tr_hit ph;
    const tr_hit *h = normal_mapped(sc, m, hit, wo, &ph) ? &ph : hit;
    if (m->type == TR_MAT_BLEND ? !blend_draw(sc, m, h, wo, uu, u1, u2, out)
                                : !tr_bsdf_draw_surface(sc, m, h, wo, uu, u1, u2, out))
        return 0;
    if (h != hit) {
        if (!same_side(out->wi, hit->ns, h->ns)) return 0;
        out->weight = v3_scale(out->weight, bump_shadowing(out->wi, hit->ns, h->ns)); /* the pdf stays */
    }
    out->pdf *= a;
    return 1;
}

/* a material with textured roughness, its alphas read at the hit into a copy */
static const tr_material *roughness_at(const tr_scene *sc, const tr_material *m, const tr_hit *hit, tr_material *tmp) {
    if (m->alpha_texture < 0 && m->alpha_v_texture < 0) return m;
    *tmp = *m;
    if (m->alpha_texture >= 0) {
        vec3 c = tr_texture_eval_hit(sc, m->alpha_texture, hit);
        tmp->alpha = tr_clamp(tr_luminance(c), 1e-4, 1.0);
    }
    if (m->alpha_v_texture >= 0) {
        vec3 c = tr_texture_eval_hit(sc, m->alpha_v_texture, hit);
        tmp->alpha_v = tr_clamp(tr_luminance(c), 1e-4, 1.0);
    }
    return tmp;
}

static vec3 bsdf_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi) {
    tr_material tmp;
    m = roughness_at(sc, m, hit, &tmp);
    vec3 n, s, t;
    if (!local_frame(m, hit, wo, &n, &s, &t)) return v3(0, 0, 0);
    vec3 lo = to_local(wo, s, t, n), li = to_local(wi, s, t, n);
    switch (m->type) {
        case TR_MAT_DIFFUSE:
            if (lo.z <= 0.0 || li.z <= 0.0) return v3(0, 0, 0);
            /* geometric guard: light must arrive on the viewer's side of the true surface */
            if (v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) <= 0.0) return v3(0, 0, 0);
            return v3_scale(tr_texture_eval_hit(sc, m->color_texture, hit), li.z * TR_INV_PI);
        case TR_MAT_ROUGH_CONDUCTOR:
            if (v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) <= 0.0) return v3(0, 0, 0);
            return rough_conductor_eval(m, lo, li);
        case TR_MAT_ROUGH_DIELECTRIC:
            /* reflection stays on the viewer's side of the true surface, refraction crosses it */
            if ((v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return v3(0, 0, 0);
            return tr_rough_dielectric_eval(m, lo, li);
        case TR_MAT_PLASTIC:
        case TR_MAT_ROUGH_PLASTIC:
            if (v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) <= 0.0) return v3(0, 0, 0);
            return tr_plastic_eval(m, tr_texture_eval_hit(sc, m->color_texture, hit), lo, li);
        case TR_MAT_PRINCIPLED:
            if ((v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return v3(0, 0, 0);
            return tr_principled_eval(sc, m, hit, lo, li);
        case TR_MAT_PRINCIPLED_THIN:
            if ((v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return v3(0, 0, 0);
            return tr_principled_thin_eval(sc, m, hit, lo, li);
        case TR_MAT_BLENDER_PRINCIPLED:
            if ((v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return v3(0, 0, 0);
            return tr_blender_principled_eval(sc, m, hit, lo, li);
        default: return v3(0, 0, 0); /* delta lobes have no density */
    }
}

static double bsdf_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi) {
    tr_material tmp;
    m = roughness_at(sc, m, hit, &tmp);
    vec3 n, s, t;
    if (!local_frame(m, hit, wo, &n, &s, &t)) return 0.0;
    vec3 lo = to_local(wo, s, t, n), li = to_local(wi, s, t, n);
    switch (m->type) {
        case TR_MAT_DIFFUSE: return (lo.z > 0.0 && li.z > 0.0) ? li.z * TR_INV_PI : 0.0;
        case TR_MAT_ROUGH_CONDUCTOR: return rough_conductor_pdf(m, lo, li);
        case TR_MAT_ROUGH_DIELECTRIC: return tr_rough_dielectric_pdf(m, lo, li);
        case TR_MAT_PLASTIC:
        case TR_MAT_ROUGH_PLASTIC: return tr_plastic_pdf(m, lo, li);
        case TR_MAT_PRINCIPLED:
            if ((v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return 0.0;
            return tr_principled_pdf(sc, m, hit, lo, li);
        case TR_MAT_PRINCIPLED_THIN:
            if ((v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return 0.0;
            return tr_principled_thin_pdf(sc, m, hit, lo, li);
        case TR_MAT_BLENDER_PRINCIPLED:
            if ((v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return 0.0;
            return tr_blender_principled_pdf(sc, m, hit, lo, li);
        default: return 0.0;
    }
}

int tr_bsdf_draw_surface(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, double u0,
                         double u1, double u2, tr_bsdf_sample *out) {
    vec3 n, s, t;
    tr_material tmp;
    m = roughness_at(sc, m, hit, &tmp);
    out->null = 0;
    if (!local_frame(m, hit, wo, &n, &s, &t)) return 0;
    vec3 lo = to_local(wo, s, t, n);
    out->delta = 0;
    out->eta = 1.0;
    out->kind = m->type == TR_MAT_DIFFUSE ? TR_LOBE_DIFFUSE : TR_LOBE_GLOSSY; /* refractions set it below */
    switch (m->type) {
        case TR_MAT_DIFFUSE: {
            if (lo.z <= 0.0) return 0;
            /* cosine-weighted hemisphere: Malley's method, the unit disk's polar map lifted to the hemisphere */
            double r = sqrt(u1), sp, cp;
            tr_sincos_turn(u2, &sp, &cp);
            vec3 li = v3(r * cp, r * sp, sqrt(tr_fmax(0.0, 1.0 - u1)));
            out->wi = to_world(li, s, t, n);
            out->pdf = li.z * TR_INV_PI;
            if (!(out->pdf > 0.0) || v3_dot(out->wi, hit->ng) * v3_dot(wo, hit->ng) <= 0.0) return 0;
            out->weight = tr_texture_eval_hit(sc, m->color_texture, hit);
            return 1;
        }
        case TR_MAT_CONDUCTOR: {
            if (lo.z <= 0.0) return 0;
            out->wi = to_world(v3(-lo.x, -lo.y, lo.z), s, t, n);
            out->pdf = 0.0;
            out->delta = 1;
            out->weight = v3_mul(m->specular, tr_fresnel_conductor(lo.z, m->eta, m->k));
            return 1;
        }
        case TR_MAT_DIELECTRIC: {
            double ci = lo.z;
            int entering = ci > 0.0;
            double eta = entering ? m->ior : 1.0 / m->ior; /* eta_t / eta_i */
            double ac = fabs(ci);
            double F = tr_fresnel_dielectric(ac, entering ? 1.0 : m->ior, entering ? m->ior : 1.0);
            out->delta = 1;
            out->pdf = 0.0;
            if (u0 < F) {
                out->wi = to_world(v3(-lo.x, -lo.y, lo.z), s, t, n);
                out->weight = m->specular; /* specular_reflectance */
                return 1;
            }
            /* refraction: Snell in the local frame, normal on the incident side */
            double inv = 1.0 / eta;
            double st2 = inv * inv * (1.0 - ac * ac);
            double ct = sqrt(tr_fmax(0.0, 1.0 - st2));
            vec3 li = v3(-inv * lo.x, -inv * lo.y, entering ? -ct : ct);
            out->wi = v3_normalize(to_world(li, s, t, n));
            out->weight = v3_scale(m->transmissivity, inv * inv); /* radiance scales by 1 / eta^2 */
            out->eta = eta;
            out->kind = TR_LOBE_TRANSMISSION;
            return 1;
        }
        case TR_MAT_ROUGH_DIELECTRIC: {
            vec3 li;
            if (!tr_rough_dielectric_sample(m, lo, u0, u1, u2, &li)) return 0;
            out->wi = v3_normalize(to_world(li, s, t, n));
            if ((v3_dot(out->wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return 0;
            out->pdf = tr_rough_dielectric_pdf(m, lo, li);
            if (!(out->pdf > 0.0)) return 0;
            out->weight = v3_scale(tr_rough_dielectric_eval(m, lo, li), 1.0 / out->pdf);
            if (lo.z * li.z < 0.0) {
                out->eta = lo.z > 0.0 ? m->ior : 1.0 / m->ior;
                out->kind = TR_LOBE_TRANSMISSION;
            }
            return 1;
        }
        case TR_MAT_PLASTIC:
        case TR_MAT_ROUGH_PLASTIC: {
            vec3 li;
            vec3 rho = tr_texture_eval_hit(sc, m->color_texture, hit);
            if (!tr_plastic_sample(m, rho, lo, u0, u1, u2, &li, &out->weight, &out->pdf, &out->delta, &out->kind))
                return 0;
            out->wi = to_world(li, s, t, n);
            if (v3_dot(out->wi, hit->ng) * v3_dot(wo, hit->ng) <= 0.0) return 0;
            return 1;
        }
        case TR_MAT_PRINCIPLED:
        case TR_MAT_PRINCIPLED_THIN: {
            vec3 li;
            int thin = m->type == TR_MAT_PRINCIPLED_THIN;
            if (!(thin ? tr_principled_thin_sample : tr_principled_sample)(sc, m, hit, lo, u0, u1, u2, &li, &out->kind))
                return 0;
            out->wi = v3_normalize(to_world(li, s, t, n));
            if ((v3_dot(out->wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return 0;
            out->pdf = (thin ? tr_principled_thin_pdf : tr_principled_pdf)(sc, m, hit, lo, li);
            if (!(out->pdf > 0.0)) return 0;
            out->weight = v3_scale((thin ? tr_principled_thin_eval : tr_principled_eval)(sc, m, hit, lo, li), 1.0 / out->pdf);
            /* the thin sheet does not bend light */
            if (!thin && lo.z * li.z < 0.0) out->eta = lo.z > 0.0 ? m->ior : 1.0 / m->ior;
            return 1;
        }
        case TR_MAT_BLENDER_PRINCIPLED: {
            vec3 li;
            if (!tr_blender_principled_sample(sc, m, hit, lo, u0, u1, u2, &li, &out->kind)) return 0;
            out->wi = v3_normalize(to_world(li, s, t, n));
            if ((v3_dot(out->wi, hit->ng) * v3_dot(wo, hit->ng) > 0.0) != (lo.z * li.z > 0.0)) return 0;
            out->pdf = tr_blender_principled_pdf(sc, m, hit, lo, li);
            if (!(out->pdf > 0.0)) return 0;
            out->weight = v3_scale(tr_blender_principled_eval(sc, m, hit, lo, li), 1.0 / out->pdf);
            if (lo.z * li.z < 0.0) out->eta = lo.z > 0.0 ? m->ior : 1.0 / m->ior;
            return 1;
        }
        case TR_MAT_ROUGH_CONDUCTOR: {
            if (lo.z <= 0.0) return 0;
            vec3 h = tr_mf_sample_visible(tr_mf_of(m), lo, u1, u2);
            double dot = v3_dot(lo, h);
            if (dot <= 0.0) return 0;
            vec3 li = v3_sub(v3_scale(h, 2.0 * dot), lo);
            if (li.z <= 0.0) return 0;
            out->wi = to_world(li, s, t, n);
            if (v3_dot(out->wi, hit->ng) * v3_dot(wo, hit->ng) <= 0.0) return 0;
            out->pdf = rough_conductor_pdf(m, lo, li);
            if (!(out->pdf > 0.0)) return 0;
            out->weight = v3_scale(rough_conductor_eval(m, lo, li), 1.0 / out->pdf);
            return 1;
        }
        default: return 0;
    }
}
