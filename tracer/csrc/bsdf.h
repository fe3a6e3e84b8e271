/* bsdf.h: physically based materials, with sample / eval / pdf designed together.
 *
 * Conventions follow Mitsuba 3 (so the validation can compare like with like):
 *   eval(wo, wi) returns f(wo, wi) |cos theta_i|, the BSDF times the cosine (times a
 *   mask's opacity);
 *   sample returns wi, its pdf (solid angle) and weight = eval / pdf;
 *   radiance crossing a dielectric interface is scaled by 1 / eta^2;
 *   "diffuse" is rho / pi; one-sided materials are black from behind, two-sided ones
 *   (Mitsuba's twosided wrapper) mirror the lobe to the side the light arrives from.
 * Directions are unit vectors pointing away from the surface (wo toward the viewer).
 */
#ifndef TR_BSDF_H
#define TR_BSDF_H

#include "scene.h"

typedef struct {
    vec3 wi;
    vec3 weight; /* f cos / pdf (for delta lobes: the lobe's weight) */
    double pdf;  /* solid-angle pdf; 0 for delta lobes */
    int delta;   /* 1 for a specular (delta) lobe */
    double eta;  /* relative index crossed (1 for reflection): Russian roulette uses it */
    int null;    /* 1: a mask let the path through (wi = -wo, weight 1) */
    int kind;    /* TR_LOBE_* (scene.h): the lobe taken, for the path tracer's bounce limits */
} tr_bsdf_sample;

/* ---- the closure cache of one shading point ----
 * A material whose eval, pdf and sample start from the same per-point work (textures looked
 * up, layer weights, albedo tables: its closure) computes it once per shading point: the path
 * tracer gives each vertex a tr_shading (hit->shading) and the material keeps its closure there,
 * keyed by itself and the viewer's cosine (a layered material's weights depend on it; a blend
 * asks both of its materials at one point, hence two slots).  Next-event estimation's eval and
 * pdf and the bounce's sample then share one closure instead of computing it three or four
 * times.  Without a cache (hit->shading NULL: the probes, Whitted) every call computes it. */
#define TR_CLOSURE_BYTES 512
typedef struct {
    const void *material;
    double mu;
    int back, valid;
    _Alignas(16) unsigned char data[TR_CLOSURE_BYTES];
} tr_closure_slot;
typedef struct tr_shading {
    tr_closure_slot slot[2];
    int next;
} tr_shading;
static inline void tr_shading_reset(tr_shading *c) {
    c->slot[0].valid = c->slot[1].valid = 0;
    c->next = 0;
}
/* The room for material m's closure at this point for the cosine mu (and side), or NULL
 * without a cache; *fresh = 1 when the caller must compute it there. */
static inline void *tr_closure_slot_for(const tr_hit *hit, const void *m, double mu, int back, int *fresh) {
    tr_shading *c = hit->shading;
    if (!c) return NULL;
    for (int k = 0; k < 2; ++k) {
        tr_closure_slot *s = &c->slot[k];
        if (s->valid && s->material == m && s->mu == mu && s->back == back) {
            *fresh = 0;
            return s->data;
        }
    }
    tr_closure_slot *s = &c->slot[c->next];
    c->next ^= 1;
    s->material = m;
    s->mu = mu;
    s->back = back;
    s->valid = 1;
    *fresh = 1;
    return s->data;
}

/* ---- one kind of material: what every physically based material implements ----
 * Each kind lives in its own file under materials/ and is registered once, in bsdf.c's table;
 * bsdf.c wraps every kind alike in what is common to all (the mask's opacity, normal and bump
 * maps, a blend of two materials, textured roughness, the shading frame), so the integrators
 * call tr_bsdf_eval / pdf / draw and never branch on a material's kind.
 *
 * The kind sees one shading point in its local frame: */
typedef struct {
    const tr_scene *sc;
    const tr_material *m; /* its textured roughness already read at the hit */
    const tr_hit *hit;    /* hit->ng for the sides test */
    vec3 wo, lo;          /* toward the viewer: world and local (z = n) */
    vec3 s, t, n;         /* the frame: n the shading normal, turned to the viewer for two-sided kinds */
} tr_bsdf_frame;

static inline vec3 tr_bsdf_to_world(const tr_bsdf_frame *f, vec3 v) {
    return v3_add(v3_add(v3_scale(f->s, v.x), v3_scale(f->t, v.y)), v3_scale(f->n, v.z));
}
/* the sides tests against the true surface: a reflecting lobe needs wi on the viewer's side of
 * ng; an interface's reflection stays there and its refraction crosses it */
static inline int tr_bsdf_off_side(const tr_bsdf_frame *f, vec3 wi) {
    return v3_dot(wi, f->hit->ng) * v3_dot(f->wo, f->hit->ng) <= 0.0;
}
static inline int tr_bsdf_off_interface(const tr_bsdf_frame *f, vec3 wi, vec3 li) {
    return (v3_dot(wi, f->hit->ng) * v3_dot(f->wo, f->hit->ng) > 0.0) != (f->lo.z * li.z > 0.0);
}

/* A layered interface's lobes (principled, blender_principled) as functions of the local
 * directions; the kinds built on them share the sides test and the sample's bookkeeping below. */
/* A multi-lobe eval adds each lobe's term to the total and, where the caller asks for the split
 * (split non-NULL: the render passes' Diffuse / Glossy / Transmission, path.c), to its kind's. */
static inline void tr_lobe_add(vec3 *value, vec3 *split, int kind, vec3 term) {
    *value = v3_add(*value, term);
    if (split) split[kind] = v3_add(split[kind], term);
}
typedef vec3 (*tr_lobes_eval)(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li,
                              vec3 *split);
typedef double (*tr_lobes_pdf)(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li);
static inline vec3 tr_bsdf_interface_eval(const tr_bsdf_frame *f, vec3 wi, vec3 li, tr_lobes_eval eval) {
    return tr_bsdf_off_interface(f, wi, li) ? v3(0, 0, 0) : eval(f->sc, f->m, f->hit, f->lo, li, NULL);
}
static inline vec3 tr_bsdf_interface_split(const tr_bsdf_frame *f, vec3 wi, vec3 li, tr_lobes_eval eval,
                                           vec3 *split) {
    return tr_bsdf_off_interface(f, wi, li) ? v3(0, 0, 0) : eval(f->sc, f->m, f->hit, f->lo, li, split);
}
static inline double tr_bsdf_interface_pdf(const tr_bsdf_frame *f, vec3 wi, vec3 li, tr_lobes_pdf pdf) {
    return tr_bsdf_off_interface(f, wi, li) ? 0.0 : pdf(f->sc, f->m, f->hit, f->lo, li);
}
/* The sample toward li (local) that the lobes drew: its direction, the sides test, pdf and
 * weight = eval / pdf, and (bends: a refracting interface, not a thin sheet) the eta crossed. */
int tr_bsdf_interface_sample(const tr_bsdf_frame *f, vec3 li, tr_lobes_eval eval, tr_lobes_pdf pdf, int bends,
                             tr_bsdf_sample *out);

/* Whitted's deterministic branches of a kind without a smooth lobe (or a smooth plastic's
 * coat): up to two directions and weights */
typedef struct {
    int n;
    vec3 wi[2], weight[2];
} tr_bsdf_branches;

typedef struct {
    const char *name;
    /* f |cos theta_i| toward wi (world) = li (local); NULL: delta lobes only (no density, so
     * next-event estimation is not worth it: tr_bsdf_has_smooth) */
    vec3 (*eval)(const tr_bsdf_frame *f, vec3 wi, vec3 li);
    /* eval, each lobe's term also added to split[kind] (TR_LOBE_DIFFUSE, _GLOSSY, _TRANSMISSION);
     * NULL: the kind has one lobe, of kind `lobe` (TR_LOBE_TRANSMISSION where wi crosses the surface) */
    vec3 (*eval_split)(const tr_bsdf_frame *f, vec3 wi, vec3 li, vec3 *split);
    int lobe;
    /* the solid-angle density sample draws wi with; NULL with eval */
    double (*pdf)(const tr_bsdf_frame *f, vec3 wi, vec3 li);
    /* a direction by u0 (which lobe), u1, u2 (where in it): out->wi (world), weight, pdf, delta,
     * eta, kind (preset to TR_LOBE_GLOSSY, eta 1, delta 0); 0 for none */
    int (*sample)(const tr_bsdf_frame *f, double u0, double u1, double u2, tr_bsdf_sample *out);
    /* Whitted's branches (NULL: the kind's smooth lobes are lit directly, nothing recurses) */
    void (*branches)(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo, tr_bsdf_branches *out);
    /* 1 when the material never transmits (the light choice then bounds lights by the facing
     * hemisphere); NULL: it may */
    int (*reflects_only)(const tr_scene *sc, const tr_material *m);
    /* 1 when its lobes read the hit's uv or dp/du beyond the common textures; NULL: no */
    int (*reads_uv)(const tr_scene *sc, const tr_material *m);
    int reads;         /* which of sample's numbers it reads: TR_READS_U0 | TR_READS_U12 */
    int interface;     /* evaluated from either side as it is (not mirrored to the viewer's) */
    int tangent_frame; /* its frame follows dp/du (anisotropy, principled lobes) */
} tr_bsdf_kind;

extern const tr_bsdf_kind tr_diffuse_bsdf, tr_conductor_bsdf, tr_rough_conductor_bsdf, tr_dielectric_bsdf, tr_thin_dielectric_bsdf,
    tr_rough_dielectric_bsdf, tr_plastic_bsdf, tr_rough_plastic_bsdf, tr_principled_bsdf, tr_principled_thin_bsdf,
    tr_blender_principled_bsdf;

/* The kind of m (NULL for a blend, which bsdf.c composes from its two materials, and for the
 * classic Phong materials). */
const tr_bsdf_kind *tr_bsdf_kind_of(const tr_material *m);
/* a kind's reflects_only that always holds */
int tr_bsdf_always(const tr_scene *sc, const tr_material *m);

int tr_material_is_pbr(const tr_material *m);
/* Has a non-delta lobe: next-event estimation is worth it. */
int tr_bsdf_has_smooth(const tr_material *m);
/* The normal the light choice bounds lights by (emitter.h, tr_emitter_sample_at): at a surface
 * that only reflects (tr_material.reflect_only), the shading normal turned to the side a light
 * must be on to be reflected toward wo (a normal or bump map's frame included); else zero. */
vec3 tr_bsdf_facing_normal(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 wo);
/* Reads the hit's uv or dp/du, dp/dv: a texture that is not a constant (colour, roughness, mask,
 * blend weight, normal or bump map, principled weights), an anisotropic roughness or a principled
 * lobe (their frames follow dp/du); blends ask both of their materials. */
int tr_material_reads_uv(const tr_scene *s, int32_t material);
/* Which of tr_bsdf_draw's numbers (u0: which lobe, a mask's or a blend's choice; u1, u2: the
 * direction) a material reads: TR_READS_U0 | TR_READS_U12 (scene.h).  A Lambertian or a
 * rough conductor reads only u1, u2, a smooth dielectric only u0, a smooth conductor none. */
int tr_material_draw_reads(const tr_scene *s, int32_t material);
/* Precompute what a material's lobes need (the rough plastic's coat tables); once per scene. */
tr_status tr_material_commit(tr_material *m, const tr_material *done, int32_t n_done); /* done: the scene's
                                                                                     * materials before m */
void tr_material_free(tr_material *m);

vec3 tr_bsdf_eval(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi);
/* tr_bsdf_eval, and its split by lobe kind: split[TR_LOBE_DIFFUSE .. TR_LOBE_TRANSMISSION] (set,
 * not added to) sum to the returned value (the render passes, path.c) */
vec3 tr_bsdf_eval_split(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi,
                        vec3 split[3]);
double tr_bsdf_pdf(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi);
int tr_bsdf_draw(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, double u0,
                   double u1, double u2, tr_bsdf_sample *out);
/* The surface's own lobes, a mask's opacity ignored (Whitted's deterministic branches). */
int tr_bsdf_draw_surface(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, double u0,
                         double u1, double u2, tr_bsdf_sample *out);

/* Whitted's two branches of a kind whose sample reflects for u0 < R and transmits above (the
 * smooth dielectrics): each drawn once, weighted by R and 1 - R; a branch of weight 0 is left out. */
void tr_bsdf_split_branches(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, double R,
                            tr_bsdf_branches *out);

/* A mask's opacity at the hit (Mitsuba's mask; 1 for an unmasked material). */
double tr_bsdf_opacity(const tr_scene *s, const tr_material *m, const tr_hit *hit);

/* Whitted's branches at a material without smooth lobes (0: none; kind->branches) */
int tr_bsdf_branches_at(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, tr_bsdf_branches *out);

/* Building blocks (also probed by the tests). */
void tr_frame(vec3 n, vec3 *s, vec3 *t);
vec3 tr_fresnel_conductor(double cos_i, vec3 eta, vec3 k);

#endif
