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
tr_status tr_material_commit(tr_material *m);
void tr_material_free(tr_material *m);

vec3 tr_bsdf_eval(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi);
double tr_bsdf_pdf(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, vec3 wi);
int tr_bsdf_draw(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, double u0,
                   double u1, double u2, tr_bsdf_sample *out);
/* The surface's own lobes, a mask's opacity ignored (Whitted's deterministic branches). */
int tr_bsdf_draw_surface(const tr_scene *s, const tr_material *m, const tr_hit *hit, vec3 wo, double u0,
                         double u1, double u2, tr_bsdf_sample *out);

/* A mask's opacity at the hit (Mitsuba's mask; 1 for an unmasked material). */
double tr_bsdf_opacity(const tr_scene *s, const tr_material *m, const tr_hit *hit);

/* Building blocks (also probed by the tests). */
void tr_frame(vec3 n, vec3 *s, vec3 *t);
vec3 tr_fresnel_conductor(double cos_i, vec3 eta, vec3 k);
double tr_ggx_d(double cos_h, double alpha);
double tr_ggx_g1(double cos_v, double alpha);

#endif
