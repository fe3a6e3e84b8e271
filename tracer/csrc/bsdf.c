/* bsdf.c: the physically based materials' one interface (bsdf.h), in Mitsuba 3's conventions.
 *
 * Each kind is its own file, registered once in the table below:
 *   diffuse                       materials/diffuse.c
 *   conductor, roughconductor     materials/conductor.c
 *   dielectric                    materials/dielectric.c
 *   roughdielectric               materials/rough_dielectric.c
 *   thindielectric                materials/thin_dielectric.c
 *   plastic, roughplastic         materials/plastic.c
 *   principled, principledthin    materials/principled.c
 *   blender_principled            materials/blender_principled.c
 * Here, what wraps every kind alike: the mask's opacity, normal and bump maps (with the bump
 * terminator's shadowing), a blend of two materials, textured roughness and the shading frame.
 */
#include "bsdf.h"
#include "material.h"
#include "texture.h"
#include "materials/lobes.h" /* tr_plastic_commit */

#include <stdlib.h>

int tr_material_is_pbr(const tr_material *m) { return m->type >= TR_MAT_DIFFUSE; }

/* one line per kind, indexed by tr_material.type */
static const tr_bsdf_kind *const kinds[] = {
    [TR_MAT_DIFFUSE] = &tr_diffuse_bsdf,
    [TR_MAT_CONDUCTOR] = &tr_conductor_bsdf,
    [TR_MAT_DIELECTRIC] = &tr_dielectric_bsdf,
    [TR_MAT_ROUGH_CONDUCTOR] = &tr_rough_conductor_bsdf,
    [TR_MAT_ROUGH_DIELECTRIC] = &tr_rough_dielectric_bsdf,
    [TR_MAT_PLASTIC] = &tr_plastic_bsdf,
    [TR_MAT_ROUGH_PLASTIC] = &tr_rough_plastic_bsdf,
    [TR_MAT_PRINCIPLED] = &tr_principled_bsdf,
    [TR_MAT_PRINCIPLED_THIN] = &tr_principled_thin_bsdf,
    [TR_MAT_BLENDER_PRINCIPLED] = &tr_blender_principled_bsdf,
    [TR_MAT_THIN_DIELECTRIC] = &tr_thin_dielectric_bsdf,
};

const tr_bsdf_kind *tr_bsdf_kind_of(const tr_material *m) {
    if (m->type < 0 || m->type >= (int32_t)(sizeof kinds / sizeof kinds[0])) return NULL;
    return kinds[m->type]; /* NULL for the Phong materials and the blend */
}

int tr_bsdf_always(const tr_scene *sc, const tr_material *m) {
    (void)sc, (void)m;
    return 1;
}

int tr_bsdf_interface_sample(const tr_bsdf_frame *f, vec3 li, tr_lobes_eval eval, tr_lobes_pdf pdf, int bends,
                             tr_bsdf_sample *out) {
    vec3 lo = f->lo;
    out->wi = v3_normalize(tr_bsdf_to_world(f, li));
    if (tr_bsdf_off_interface(f, out->wi, li)) return 0;
    out->pdf = pdf(f->sc, f->m, f->hit, lo, li);
    if (!(out->pdf > 0.0)) return 0;
    out->weight = v3_scale(eval(f->sc, f->m, f->hit, lo, li, NULL), 1.0 / out->pdf);
    if (bends && lo.z * li.z < 0.0) out->eta = lo.z > 0.0 ? f->m->ior : 1.0 / f->m->ior;
    return 1;
}

int tr_bsdf_has_smooth(const tr_material *m) {
    if (m->type == TR_MAT_BLEND) return m->blend_smooth;
    const tr_bsdf_kind *k = tr_bsdf_kind_of(m);
    return k && k->eval; /* a density to weigh light samples by */
}

int tr_bsdf_branches_at(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, tr_bsdf_branches *out) {
    const tr_bsdf_kind *k = tr_bsdf_kind_of(m);
    out->n = 0;
    if (!k || !k->branches) return 0;
    k->branches(s, m, hit, wo, out);
    return out->n > 0;
}

int tr_material_reads_uv(const tr_scene *s, int32_t material) {
    if (material < 0 || material >= s->n_materials) return 1;
    const tr_material *m = &s->materials[material];
    const tr_bsdf_kind *kind = tr_bsdf_kind_of(m);
    if (kind && kind->reads_uv && kind->reads_uv(s, m)) return 1; /* its lobes' own frame or textures */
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
    if (m->type == TR_MAT_BLEND) /* u0 picks the part (and is rescaled for it); u1, u2 as the parts */
        return mask | TR_READS_U0 |
               ((tr_material_draw_reads(s, m->blend_a) | tr_material_draw_reads(s, m->blend_b)) & TR_READS_U12);
    const tr_bsdf_kind *kind = tr_bsdf_kind_of(m);
    return kind ? mask | kind->reads : TR_READS_ALL;
}

tr_status tr_material_commit(tr_material *m, const tr_material *done, int32_t n_done) {
    return tr_plastic_commit(m, done, n_done) ? TR_ERR_NOMEM : TR_OK;
}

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

/* The shading frame, turned to the viewer's side for two-sided materials.
 * Returns 0 when a one-sided material is seen from behind. */
static int local_frame(const tr_material *m, const tr_hit *hit, vec3 wo, vec3 *n, vec3 *s, vec3 *t) {
    vec3 nn = hit->ns;
    /* the interfaces and the principled materials are evaluated from either side as they are */
    const tr_bsdf_kind *kind = tr_bsdf_kind_of(m);
    int interface = kind && kind->interface;
    if (v3_dot(wo, hit->ng) < 0.0) {
        if (!m->two_sided && !interface) return 0;
        if (!interface) nn = v3_neg(nn);
    }
    *n = nn;
    /* anisotropic roughness is aligned with the texture tangent (Mitsuba's dp/du frame) */
    if (((m->alpha_v > 0.0 && m->alpha_v != m->alpha) || (kind && kind->tangent_frame)) && !v3_is_zero(hit->dpdu)) {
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

/* a mask's opacity at the hit (1 for unmasked materials) */
static double opacity(const tr_scene *sc, const tr_material *m, const tr_hit *hit);
double tr_bsdf_opacity(const tr_scene *sc, const tr_material *m, const tr_hit *hit) { return opacity(sc, m, hit); }
static double opacity(const tr_scene *sc, const tr_material *m, const tr_hit *hit) {
    if (m->opacity_texture < 0) return 1.0;
    vec3 c = tr_texture_eval_hit(sc, m->opacity_texture, hit);
    return tr_clamp(tr_luminance(c), 0.0, 1.0);
}

static vec3 bsdf_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi);
static int frame_at(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, tr_material *tmp,
                    tr_bsdf_frame *f);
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

/* one kind's eval; where split is given, its lobes' shares added to split[] (bsdf.h) */
static vec3 bsdf_eval_split(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi,
                            vec3 *split) {
    if (!split) return bsdf_eval(sc, m, hit, wo, wi);
    const tr_bsdf_kind *k = tr_bsdf_kind_of(m);
    tr_material tmp;
    tr_bsdf_frame f;
    if (!k || !k->eval || !frame_at(sc, m, hit, wo, &tmp, &f)) return v3(0, 0, 0);
    vec3 li = to_local(wi, f.s, f.t, f.n);
    if (k->eval_split) return k->eval_split(&f, wi, li, split);
    vec3 v = k->eval(&f, wi, li);
    int kind = v3_dot(wi, hit->ng) * v3_dot(wo, hit->ng) < 0.0 ? TR_LOBE_TRANSMISSION : k->lobe;
    split[kind] = v3_add(split[kind], v);
    return v;
}

/* the mask's opacity, the normal or bump map and a blend around the kinds' eval (split: NULL, or
 * the lobes' shares, zeroed by the caller) */
static vec3 material_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi,
                          vec3 *split) {
    double a = opacity(sc, m, hit);
    if (!(a > 0.0)) return v3(0, 0, 0);
    tr_hit ph;
    if (normal_mapped(sc, m, hit, wo, &ph)) {
        if (!same_side(wi, hit->ns, ph.ns)) return v3(0, 0, 0);
        a *= bump_shadowing(wi, hit->ns, ph.ns);
        hit = &ph;
    }
    vec3 f;
    if (m->type == TR_MAT_BLEND) {
        double w = blend_weight(sc, m, hit);
        vec3 sa[3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, sb[3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
        vec3 fa = w < 1.0 ? bsdf_eval_split(sc, &sc->materials[m->blend_a], hit, wo, wi, split ? sa : NULL) : v3(0, 0, 0);
        vec3 fb = w > 0.0 ? bsdf_eval_split(sc, &sc->materials[m->blend_b], hit, wo, wi, split ? sb : NULL) : v3(0, 0, 0);
        if (split)
            for (int k = 0; k < 3; ++k) split[k] = v3_add(v3_scale(sa[k], 1.0 - w), v3_scale(sb[k], w));
        f = v3_add(v3_scale(fa, 1.0 - w), v3_scale(fb, w));
    } else {
        f = bsdf_eval_split(sc, m, hit, wo, wi, split);
    }
    if (split)
        for (int k = 0; k < 3; ++k) split[k] = v3_scale(split[k], a);
    return v3_scale(f, a);
}

vec3 tr_bsdf_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi) {
    return material_eval(sc, m, hit, wo, wi, NULL);
}

vec3 tr_bsdf_eval_split(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi,
                        vec3 split[3]) {
    split[0] = split[1] = split[2] = v3(0, 0, 0);
    return material_eval(sc, m, hit, wo, wi, split);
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

/* the kind's view of the shading point: its roughness read, its frame; 0 when a one-sided
 * material is seen from behind */
static int frame_at(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, tr_material *tmp,
                    tr_bsdf_frame *f) {
    m = roughness_at(sc, m, hit, tmp);
    if (!local_frame(m, hit, wo, &f->n, &f->s, &f->t)) return 0;
    f->sc = sc;
    f->m = m;
    f->hit = hit;
    f->wo = wo;
    f->lo = to_local(wo, f->s, f->t, f->n);
    return 1;
}

static vec3 bsdf_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi) {
    const tr_bsdf_kind *k = tr_bsdf_kind_of(m);
    tr_material tmp;
    tr_bsdf_frame f;
    if (!k || !k->eval || !frame_at(sc, m, hit, wo, &tmp, &f)) return v3(0, 0, 0); /* delta lobes: no density */
    return k->eval(&f, wi, to_local(wi, f.s, f.t, f.n));
}

static double bsdf_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi) {
    const tr_bsdf_kind *k = tr_bsdf_kind_of(m);
    tr_material tmp;
    tr_bsdf_frame f;
    if (!k || !k->pdf || !frame_at(sc, m, hit, wo, &tmp, &f)) return 0.0;
    return k->pdf(&f, wi, to_local(wi, f.s, f.t, f.n));
}

void tr_bsdf_split_branches(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, double R,
                            tr_bsdf_branches *out) {
    out->n = 0;
    for (int branch = 0; branch < 2; ++branch) {
        if ((branch == 0 && !(R > 0.0)) || (branch == 1 && !(R < 1.0))) continue;
        tr_bsdf_sample bs;
        if (!tr_bsdf_draw_surface(sc, m, hit, wo, branch == 0 ? 0.0 : 1.0 - 1e-12, 0.5, 0.5, &bs)) continue;
        out->wi[out->n] = bs.wi;
        out->weight[out->n++] = v3_scale(bs.weight, branch == 0 ? R : 1.0 - R);
    }
}

int tr_bsdf_draw_surface(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, double u0,
                         double u1, double u2, tr_bsdf_sample *out) {
    const tr_bsdf_kind *k = tr_bsdf_kind_of(m);
    tr_material tmp;
    tr_bsdf_frame f;
    out->null = 0;
    if (!k || !frame_at(sc, m, hit, wo, &tmp, &f)) return 0;
    out->delta = 0;
    out->eta = 1.0;
    out->kind = TR_LOBE_GLOSSY; /* the diffuse lobe and refractions set theirs */
    return k->sample(&f, u0, u1, u2, out);
}
