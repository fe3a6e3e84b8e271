/* lobes.h: the rough and coated materials' lobes in the local shading frame (z = normal;
 * lo points to the viewer, li to the light), wrapped as kinds (bsdf.h) in their own files.  eval returns f cos theta_i. */
#ifndef TR_LOBES_H
#define TR_LOBES_H

#include "../microfacet.h"
#include "../scene.h"

static inline tr_microfacet tr_mf_of(const tr_material *m) {
    tr_microfacet d = {m->distribution, m->alpha, m->alpha_v > 0.0 ? m->alpha_v : m->alpha, m->mf_dcos};
    return d;
}

/* rough_dielectric.c */
vec3 tr_rough_dielectric_eval(const tr_material *m, vec3 lo, vec3 li);
double tr_rough_dielectric_pdf(const tr_material *m, vec3 lo, vec3 li);
int tr_rough_dielectric_sample(const tr_material *m, vec3 lo, double u0, double u1, double u2, vec3 *li);

/* plastic.c: rho is the diffuse base's reflectance at the hit */
int tr_plastic_commit(tr_material *m); /* -1: no memory for the table */
vec3 tr_plastic_eval(const tr_material *m, vec3 rho, vec3 lo, vec3 li);
double tr_plastic_pdf(const tr_material *m, vec3 lo, vec3 li);
/* returns 0 for no sample; *delta is set for the smooth coat's mirror lobe (then *weight is
 * the lobe's weight and *pdf 0); *kind (TR_LOBE_*) says which lobe the sample took, as the
 * principled samplers' */
int tr_plastic_sample(const tr_material *m, vec3 rho, vec3 lo, double u0, double u1, double u2, vec3 *li,
                      vec3 *weight, double *pdf, int *delta, int *kind);

/* principled.c: Mitsuba's principled BSDF (its weights read from their textures at the hit) */
vec3 tr_principled_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li);
double tr_principled_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li);
int tr_principled_sample(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, double u0,
                         double u1, double u2, vec3 *li, int *kind);
vec3 tr_principled_thin_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li);
double tr_principled_thin_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li);
int tr_principled_thin_sample(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, double u0,
                              double u1, double u2, vec3 *li, int *kind);

/* blender_principled.c: Blender's Principled BSDF as Cycles renders it */
vec3 tr_blender_principled_eval(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li);
double tr_blender_principled_pdf(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, vec3 li);
int tr_blender_principled_sample(const tr_scene *sc, const tr_material *m, const tr_hit *hit, vec3 lo, double u0,
                                 double u1, double u2, vec3 *li, int *kind);

#endif
